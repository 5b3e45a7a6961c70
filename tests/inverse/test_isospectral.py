"""Isospectralization: hear the drum (2D) and deform a surface (3D)."""

import numpy as np
import pytest

torch = pytest.importorskip("torch")

from specgeo import Mesh, cotan_laplacian, eigenbasis  # noqa: E402
from specgeo.datasets import disk, icosphere  # noqa: E402
from specgeo.datasets.drums import star_drum  # noqa: E402
from specgeo.inverse.isospectral import (aligned_hausdorff, isospectralize,  # noqa: E402
                                         planar_deformation_basis)


def egg(t):
    return 1 + 0.2 * np.cos(2 * t) + 0.1 * np.cos(3 * t)


def test_hear_the_drum_small():
    # a disk (127 vertices) deformed until its first 20 Dirichlet eigenvalues are those of
    # an egg-shaped drum of the same resolution: 20 % → < 1 % max relative error
    # (measured 0.55 %) and the outline is recovered up to a rigid motion: aligned
    # Hausdorff distance 9 % → < 4 % of the diameter (measured 1.7 %; 1.0–1.8 % at 169–217
    # vertices).  Gradients that were wrong, or a fit that matched the spectrum with a
    # wrong outline, fail one of the two.
    src, tgt = disk(1.0, 6), star_drum(egg, 6)
    mu = eigenbasis(cotan_laplacian(tgt, boundary="dirichlet"), 20).eigenvalues
    res = isospectralize(src, mu, modes=(2, 4, 6), steps=25)
    assert res.initial_relative_error.max() > 0.15
    assert res.relative_error.max() < 0.01
    outline = tgt.vertices[tgt.boundary_loops[0], :2]
    diam = np.linalg.norm(np.ptp(outline, axis=0))
    before, _ = aligned_hausdorff(src.vertices[src.boundary_loops[0], :2]
                                  * np.sqrt(tgt.area / src.area), outline)
    after, _ = aligned_hausdorff(res.mesh.vertices[res.mesh.boundary_loops[0], :2], outline)
    assert before / diam > 0.08 and after / diam < 0.04
    # the record: monotone enough, snapshots from the start to the end, planar output
    assert res.history["misfit"][-1] < 1e-3 * res.history["misfit"][0]
    assert res.snapshot_steps[0] == 0 and res.snapshot_steps[-1] == len(res.history["loss"]) - 1
    assert np.allclose(res.mesh.vertices[:, 2], 0)


def test_surface_misfit_reduction():
    # an icosphere (162 vertices) toward a bent ellipsoid of the same connectivity,
    # 10 Neumann eigenvalues: misfit reduction ≥ 90 % asked, 99.9 % measured
    src = icosphere(2)
    v = src.vertices * [1.5, 1.0, 0.7]
    v[:, 0] += 0.3 * v[:, 1] ** 2
    mu = eigenbasis(cotan_laplacian(Mesh(v, src.faces)), 11).eigenvalues  # with the 0
    res = isospectralize(src, mu, modes=(10,), steps=20)
    h = res.history["misfit"]
    assert 1 - h[-1] / h[0] >= 0.9
    assert res.relative_error[1:].max() < 0.5 * res.initial_relative_error[1:].max()


def test_adam_runs_and_target_mesh():
    src, tgt = disk(1.0, 4), star_drum(egg, 4)
    res = isospectralize(src, tgt, k=8, modes=(2,), steps=15, optimizer="adam", lr=0.01)
    assert len(res.history["loss"]) == 16
    assert res.history["misfit"][-1] < res.history["misfit"][0]


def test_planar_basis_is_harmonic_and_fourier():
    mesh = disk(1.0, 5)
    G = planar_deformation_basis(mesh, modes=3)
    assert G.shape == (mesh.n_vertices, 7)
    L = cotan_laplacian(mesh).stiffness
    inner = np.setdiff1d(np.arange(mesh.n_vertices), mesh.boundary_vertices)
    assert np.abs((L @ G)[inner]).max() < 1e-10  # harmonic inside
    assert np.allclose(G[:, 0], 1)  # frequency 0: a translation


def test_aligned_hausdorff_is_rigid_invariant():
    t = 2 * np.pi * np.arange(200) / 200
    a = np.column_stack([egg(t) * np.cos(t), egg(t) * np.sin(t)])
    c, s = np.cos(1.1), np.sin(1.1)
    b = (a * [1, -1]) @ np.array([[c, s], [-s, c]]) + [3.0, -2.0]  # mirrored, turned, moved
    d, moved = aligned_hausdorff(a, b)
    assert d < 0.02 * np.ptp(a[:, 0])  # resampling error only (400 points)
    assert aligned_hausdorff(a, 1.2 * a)[0] > 0.1


def test_validation():
    src = disk(1.0, 4)
    with pytest.raises(ValueError, match="optimizer"):
        isospectralize(src, np.arange(1.0, 6), optimizer="sgd")
    with pytest.raises(ValueError, match="ascending"):
        isospectralize(src, np.arange(6.0, 1, -1))
    with pytest.raises(ValueError, match="k is required"):
        isospectralize(src, star_drum(egg, 4))
    with pytest.raises(ValueError, match="closed mesh"):
        isospectralize(icosphere(1), np.arange(1.0, 6), boundary="dirichlet")
    with pytest.raises(ValueError, match="weights"):
        isospectralize(src, np.arange(1.0, 6), weights=-np.ones(5))
    with pytest.raises(ValueError, match="modes"):
        isospectralize(src, np.arange(1.0, 6), modes=(0, 2))


def test_options_object_is_the_keywords():
    # IsospectralOptions carries the same options: an identical run, iterate for iterate
    from specgeo.inverse.isospectral import IsospectralOptions
    src, tgt = disk(1.0, 4), star_drum(egg, 4)
    a = isospectralize(src, tgt, k=6, modes=(2,), steps=5, optimizer="adam", lr=0.01)
    opts = IsospectralOptions(modes=(2,), steps=5, optimizer="adam", lr=0.01)
    b = isospectralize(src, tgt, k=6, options=opts)
    assert np.array_equal(a.history["loss"], b.history["loss"])
    assert np.array_equal(a.mesh.vertices, b.mesh.vertices)
    with pytest.raises(TypeError, match="not both"):
        isospectralize(src, tgt, k=6, steps=3, options=opts)
