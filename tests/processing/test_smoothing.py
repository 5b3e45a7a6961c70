"""Smoothing: explicit, Taubin, implicit and diffusion smoothers against their defining
formulas, noise reduction with volume kept on a noisy sphere, stability for large steps and
the documented boundary behaviour."""

import numpy as np
import pytest

from specgeo import Mesh, cotan_laplacian, eigenbasis
from specgeo.datasets import disk, icosphere
from specgeo.processing import (curvature_noise, diffusion_smoothing, implicit_smoothing,
                                laplacian_smoothing, mean_curvature, taubin_smoothing, volume)


@pytest.fixture(scope="module")
def noisy_sphere():
    m = icosphere(3)                                  # 642 vertices
    r = 1 + 0.02 * np.random.default_rng(0).standard_normal((m.n_vertices, 1))
    return m, Mesh(m.vertices * r, m.faces)


def test_measures_on_the_sphere():
    m = icosphere(3, radius=2.0)
    # |H| = 1/r = 0.5 with the mixed Voronoi mass; vertices on the sphere, so the cotangent
    # formula is off by O(h²) only: 3.5e-5 relative at 642 vertices (measured)
    np.testing.assert_allclose(mean_curvature(m), 0.5, rtol=1e-4)
    assert curvature_noise(m) < 1e-4
    # inscribed polyhedron: volume below the ball's by O(h²), 1% at 642 vertices
    assert volume(m) == pytest.approx(4 / 3 * np.pi * 8, rel=0.01)


def test_explicit_step_is_the_umbrella_average(noisy_sphere):
    _, m = noisy_sphere
    out = laplacian_smoothing(m, alpha=0.3).vertices
    adj = m.adjacency
    for i in (0, 17, 300):
        nb = adj[i].indices
        expected = m.vertices[i] + 0.3 * (m.vertices[nb].mean(0) - m.vertices[i])
        np.testing.assert_allclose(out[i], expected, atol=1e-14)


def test_smoothing_reduces_noise_keeping_volume(noisy_sphere):
    clean, m = noisy_sphere
    n0, v0 = curvature_noise(m), volume(m)
    assert n0 > 0.5                                   # 2% radial noise
    # Taubin λ/μ: the pass band 1/λ + 1/μ = 0.11 leaves the low frequencies, hence the volume,
    # nearly untouched — measured +0.9%; the stated tolerance is 2%
    t = taubin_smoothing(m, iterations=10)
    assert curvature_noise(t) < n0 / 2
    assert abs(volume(t) / v0 - 1) < 0.02
    # umbrella/cotangent explicit and implicit smoothing shrink; preserve_volume rescales exactly
    for out in (laplacian_smoothing(m, alpha=0.5, iterations=5, preserve_volume=True),
                laplacian_smoothing(m, alpha=0.5, iterations=5, weights="cotan", preserve_volume=True),
                implicit_smoothing(m, 0.01, iterations=3, preserve_volume=True)):
        assert curvature_noise(out) < n0 / 2
        assert volume(out) == pytest.approx(v0, rel=1e-12)
    shrunk = laplacian_smoothing(m, alpha=0.5, iterations=5)
    assert volume(shrunk) < 0.95 * v0                 # the shrinkage that rescaling undoes


@pytest.mark.parametrize("t", [1e-3, 1.0, 1e6])
def test_implicit_step_is_the_resolvent(t):
    # (B + tL)⁻¹ B X = Φ diag(1/(1 + tλ)) Φᵀ B X: a contraction for every t > 0 (stable)
    m = icosphere(2)
    x = m.vertices + 0.05 * np.random.default_rng(1).standard_normal(m.vertices.shape)
    m = Mesh(x, m.faces)
    op = cotan_laplacian(m, mass="lumped")
    full = eigenbasis(op, m.n_vertices, method="dense")
    oracle = full.synthesize(full.project(x) / (1 + t * full.eigenvalues)[:, None])
    out = implicit_smoothing(m, t, op=op, boundary="free").vertices
    np.testing.assert_allclose(out, oracle, atol=1e-9)
    centroid = (op.mass @ x).sum(0) / op.mass.sum()
    assert np.isfinite(out).all()
    assert np.abs(out - centroid).max() <= np.abs(x - centroid).max()
    if t == 1e6:      # infinitely large steps collapse a closed shape onto its centroid
        assert np.abs(out - centroid).max() < 1e-5


def test_boundary_is_kept_or_free():
    d = disk(rings=8)
    rng = np.random.default_rng(2)
    m = Mesh(d.vertices + np.array([0, 0, 0.05]) * rng.standard_normal((d.n_vertices, 1)), d.faces)
    b = m.boundary_vertices
    for fn in (lambda **kw: laplacian_smoothing(m, alpha=0.5, iterations=3, **kw),
               lambda **kw: taubin_smoothing(m, iterations=3, **kw),
               lambda **kw: implicit_smoothing(m, 0.01, **kw)):
        np.testing.assert_array_equal(fn().vertices[b], m.vertices[b])
        assert np.abs(fn(boundary="free").vertices[b] - m.vertices[b]).max() > 1e-4
    with pytest.raises(ValueError, match="closed mesh"):
        laplacian_smoothing(m, preserve_volume=True)


def test_diffusion_smoothing_basis_and_krylov_agree(noisy_sphere):
    _, m = noisy_sphere
    op = cotan_laplacian(m)
    t = 1e-2
    krylov = diffusion_smoothing(m, t, op=op).vertices
    full = eigenbasis(op, m.n_vertices, method="dense")
    # complete basis: exp(−tL̃)X exactly; Krylov's a-posteriori tolerance is 1e-10·‖X‖_B
    np.testing.assert_allclose(diffusion_smoothing(m, t, basis=full).vertices, krylov,
                               atol=1e-8)
    assert curvature_noise(Mesh(krylov, m.faces)) < curvature_noise(m) / 2


def test_diffusion_smoothing_automatic_scale(noisy_sphere):
    heat = pytest.importorskip("specgeo.kernels.heat")
    if not hasattr(heat, "optimal_diffusion_scale"):
        pytest.skip("specgeo.kernels.heat.optimal_diffusion_scale not available yet")
    _, m = noisy_sphere
    out = diffusion_smoothing(m)
    assert curvature_noise(out) < curvature_noise(m)


def test_parameter_checks(noisy_sphere):
    _, m = noisy_sphere
    with pytest.raises(ValueError, match="alpha"):
        laplacian_smoothing(m, alpha=1.5)
    with pytest.raises(ValueError, match="mu"):
        taubin_smoothing(m, lam=0.5, mu=-0.4)
    with pytest.raises(ValueError, match="weights"):
        laplacian_smoothing(m, weights="fancy")
    with pytest.raises(ValueError, match="positive"):
        implicit_smoothing(m, -1.0)
    with pytest.raises(ValueError, match="boundary"):
        implicit_smoothing(m, 1.0, boundary="glued")
