"""Hamiltonian partial localization (Rampini et al. 2019)."""

import numpy as np
import pytest

torch = pytest.importorskip("torch")

from specgeo import Mesh, cotan_laplacian, eigenbasis  # noqa: E402
from specgeo.datasets import icosphere  # noqa: E402
from specgeo.inverse import partial_shape, region_iou  # noqa: E402
from specgeo.inverse.localization import localize  # noqa: E402
from specgeo.inverse.spectra import SpectralProblem  # noqa: E402
from specgeo.operators import mass_matrix  # noqa: E402


def pear(subdivisions=3):
    """An egg-like closed surface, thin at −x: its two ends are spectrally distinct."""
    v = icosphere(subdivisions).vertices
    s = 1 + 0.4 * v[:, 0]
    return Mesh(np.column_stack([1.6 * v[:, 0], v[:, 1] * s, v[:, 2] * s]),
                icosphere(subdivisions).faces)


def thin_end(full, fraction):
    b = mass_matrix(full, "lumped").diagonal()
    order = np.argsort(full.vertices[:, 0])
    keep = order[:np.searchsorted(np.cumsum(b[order]), fraction * b.sum())]
    part, index = partial_shape(full, keep)
    truth = np.zeros(full.n_vertices, bool)
    truth[index] = True
    return part, truth, b


def test_partial_shape_and_iou():
    full = icosphere(2)
    part, index = partial_shape(full, full.vertices[:, 2] > 0)
    assert np.allclose(part.vertices, full.vertices[index])
    assert 0.35 < part.area / full.area < 0.5 and len(part.boundary_loops) == 1  # z > 0: 38 %
    truth = full.vertices[:, 2] > 0
    assert region_iou(truth.astype(float), truth) == 1.0
    assert region_iou(~truth, truth) == 0.0
    with pytest.raises(ValueError, match="no face"):
        partial_shape(full, [0, 1])


def test_hamiltonian_of_the_interior_matches_the_parts_dirichlet_spectrum():
    # the forward model the method rests on: a step potential τ = 100 μ_k off the part's
    # interior vertices reproduces the part's Dirichlet eigenvalues (measured 0.5 % max;
    # 22 % if the part's boundary vertices are counted inside)
    full = pear()
    part, truth, _ = thin_end(full, 0.4)
    mu = eigenbasis(cotan_laplacian(part, mass="lumped", boundary="dirichlet"), 15).eigenvalues
    inner = truth.copy()
    _, index = partial_shape(full, truth)
    inner[index[part.boundary_vertices]] = False
    prob = SpectralProblem(full, mass="lumped")
    lam = prob.eigenvalues(torch.from_numpy(full.vertices.copy()), 15,
                           potential=torch.from_numpy(100 * mu[-1] * (1.0 - inner))).numpy()
    assert np.abs(lam / mu - 1).max() < 0.02


def test_localize_generated_part():
    # the thin 40 % of a 642-vertex pear, from the part mesh alone: IoU ≥ 0.8 asked
    # (measured 0.91; the best candidate region already gives 0.91, the refinement brings
    # the misfit from 1e-2 to 3e-4)
    full = pear()
    part, truth, b = thin_end(full, 0.4)
    res = localize(full, part, k=20, n_balls=16, modes=10, steps=30)
    assert region_iou(res.membership, truth, b) >= 0.8
    assert res.membership.min() >= 0 and res.membership.max() <= 1
    assert res.history["misfit"].min() < 0.1 * max(res.starts)


def test_localize_validation():
    full = pear(2)
    part, _, _ = thin_end(full, 0.4)
    with pytest.raises(ValueError, match="area"):
        localize(full, part, k=5, area=10 * full.area)
    with pytest.raises(ValueError, match="positive eigenvalues"):
        localize(full, [1.0, 2.0], k=5)
    with pytest.raises(ValueError, match="strength"):
        localize(full, part, k=5, strength=1e-3)
    with pytest.raises(ValueError, match="init"):
        localize(full, part, k=5, init=np.ones(3))


def test_localize_is_the_function_on_every_import():
    """The package attribute is the function, not the submodule, however often it is imported
    (a lazy ``__getattr__`` named like its submodule used to return the module the second time)."""
    from specgeo.inverse import localize as first
    from specgeo.inverse import localize as second
    assert callable(first) and first is second and first.__name__ == "localize"
