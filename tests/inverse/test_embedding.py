"""Coordinates from eigenvalues and eigenfunctions (the metric, then its embedding nearest a
template), checked against the true vertices of a bumpy sphere after rigid alignment."""

import numpy as np
import pytest

from specgeo.datasets import icosphere
from specgeo.errors import SpecgeoWarning
from specgeo.inverse import embedding_from_eigenpairs, embedding_from_metric
from specgeo.inverse.learned_hearing import rigid_align
from specgeo.inverse.metric import edge_lengths
from specgeo.mesh import Mesh
from specgeo.operators import cotan_laplacian
from specgeo.spectrum import eigenbasis


@pytest.fixture(scope="module")
def bumpy():
    """Radius 1 + 0.15(xy + sin 2z) on icosphere(2) (162 vertices); the template is the unit
    sphere on the same connectivity (mean vertex error 0.099 after alignment)."""
    sphere = icosphere(2)
    x, y, z = sphere.vertices.T
    truth = Mesh(sphere.vertices * (1 + 0.15 * (x * y + np.sin(2 * z)))[:, None], sphere.faces)
    return sphere, truth, eigenbasis(cotan_laplacian(truth, mass="fem"), 10, method="dense")


def _error(X, truth):
    return float(np.linalg.norm(rigid_align(X, truth.vertices) - truth.vertices, axis=1).mean())


def test_exact_lengths_embed_to_the_true_vertices(bumpy):
    """The unit sphere is in the basin: distance geometry recovers the shape (measured 4e-13),
    and the same shape moved and scaled by 1e-3 (the fit is scale-free)."""
    sphere, truth, _ = bumpy
    res = embedding_from_metric(sphere, edge_lengths(truth))
    assert _error(res.mesh.vertices, truth) < 1e-8 and res.length_error < 1e-8
    small = Mesh(1e-3 * truth.vertices + 5.0, truth.faces)
    res = embedding_from_metric(Mesh(1e-3 * sphere.vertices, sphere.faces), edge_lengths(small))
    assert _error(res.mesh.vertices, small) < 1e-11


def test_eigenpairs_give_the_coordinates(bumpy):
    """k = 10 eigenpairs determine the metric, hence the vertices (measured 1.4e-10 mean
    error)."""
    sphere, truth, basis = bumpy
    res = embedding_from_eigenpairs(sphere, basis.eigenvalues, basis.eigenvectors)
    assert res.metric is not None and res.metric.k == 10
    assert _error(res.mesh.vertices, truth) < 1e-7
    np.testing.assert_array_equal(res.mesh.faces, truth.faces)


def test_lengths_that_do_not_embed_are_reported(bumpy):
    """One edge 3× longer breaks the triangle inequality of its faces: no embedding has
    these lengths, and the misfit is reported with a warning, not as a success."""
    sphere, truth, _ = bumpy
    broken = edge_lengths(truth)
    broken[0] *= 3.0
    with pytest.warns(SpecgeoWarning, match="not embedded"):
        res = embedding_from_metric(sphere, broken, max_nfev=30)
    assert res.length_error > 0.1


def test_bad_input(bumpy):
    sphere, truth, basis = bumpy
    lengths = edge_lengths(truth)
    with pytest.raises(ValueError, match="edge lengths"):
        embedding_from_metric(sphere, lengths[:-1])
    with pytest.raises(ValueError, match="positive"):
        embedding_from_metric(sphere, -lengths)
    with pytest.raises(ValueError, match="initial"):
        embedding_from_metric(sphere, lengths, initial=np.zeros((3, 3)))
    with pytest.raises(TypeError, match="Mesh"):
        embedding_from_metric(sphere.vertices, lengths)
    with pytest.raises(ValueError, match="eigenvectors"):
        embedding_from_eigenpairs(sphere, basis.eigenvalues, basis.eigenvectors[:-1])
