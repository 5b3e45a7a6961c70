"""Diffusion wavelets (Coifman & Maggioni 2006): orthonormal nested bases, exact
reconstruction, compressed dyadic powers within their ε bound, and dimensions that follow the
numerical rank #{μ^{2^j} > ε} of the powers — for both factorizations; the local one keeps
the vertex deltas at a full-rank level and is better localized than the Householder one."""

import numpy as np
import pytest

from specgeo.datasets import bent_sheet, icosphere
from specgeo.wavelets.diffusion import METHODS, diffusion_operator, diffusion_wavelets

EPS = 1e-6


@pytest.fixture(scope="module", params=[(kind, method) for kind in ("heat", "random_walk")
                                        for method in METHODS], ids=str)
def tree(request):
    kind, method = request.param
    mesh = icosphere(2) if kind == "heat" else bent_sheet(n=12)
    S, w = diffusion_operator(mesh, kind)
    return S, w, diffusion_wavelets(S, w, eps=EPS, method=method)


def _gram(w, a, b):
    return a.T @ (w[:, None] * b)


def test_bases_orthonormal_nested_and_complementary(tree):
    S, w, dw = tree
    assert dw.dimensions[-1] == 1 and dw.levels >= 5
    for j in range(dw.levels):
        phi, nxt, psi = dw.scaling[j], dw.scaling[j + 1], dw.wavelets[j]
        assert psi.shape[1] == phi.shape[1] - nxt.shape[1]
        for basis in (phi, psi):
            np.testing.assert_allclose(_gram(w, basis, basis), np.eye(basis.shape[1]), atol=1e-10)
        assert np.abs(_gram(w, psi, nxt)).max(initial=0) < 1e-10  # Ψ_j ⊥ V_{j+1}
        inside = phi @ _gram(w, phi, nxt)                          # V_{j+1} ⊂ V_j
        assert np.abs(inside - nxt).max() < 1e-10 * np.abs(nxt).max()
        for k in range(j):
            assert np.abs(_gram(w, dw.wavelets[k], psi)).max(initial=0) < 1e-10


def test_dimensions_follow_the_numerical_rank(tree):
    S, w, dw = tree
    mu = np.linalg.eigvalsh(S)
    for j, n_next in enumerate(dw.dimensions[1:]):
        count = int(np.count_nonzero(mu ** (2.0**j) > EPS))
        assert abs(n_next - count) <= max(2, 0.05 * count), (j, n_next, count)


def test_reconstruction_and_compressed_powers(tree):
    S, w, dw = tree
    n = len(w)
    f = np.random.default_rng(0).standard_normal(n)
    norm = lambda x: np.sqrt(np.sum(w * x * x))  # noqa: E731
    np.testing.assert_allclose(dw.reconstruct(dw.decompose(f)), f, atol=1e-12 * np.abs(f).max())
    power = np.eye(n)
    for j in range(min(dw.levels, 8)):
        power = S if j == 0 else power @ power                  # S^{2^j}
        exact = (power @ (np.sqrt(w) * f)) / np.sqrt(w)          # T^{2^j} f
        # each level drops singular values ≤ ε and squaring doubles earlier errors
        assert norm(dw.apply_power(j, f) - exact) <= (2**j) * EPS * np.sqrt(n) * norm(f)


def test_smooth_functions_live_on_coarse_levels(tree):
    """An eigenfunction with μ^{2^j} = m ≫ ε lies in V_{j+1} up to ~ε/m."""
    S, w, dw = tree
    mu, U = np.linalg.eigh(S)
    j = int(np.argmax(np.array(dw.dimensions[1:]) < len(w) / 2))  # first compressed level
    i = np.flatnonzero(mu ** (2.0**j) > 1e-2)[0]               # the roughest such mode
    f = U[:, i] / np.sqrt(w)
    phi = dw.scaling[j + 1]
    residual = f - phi @ _gram(w, phi, f[:, None])[:, 0]
    assert np.sqrt(np.sum(w * residual**2)) < 1e3 * EPS        # measured 2e-8 (heat), 4e-9 (walk)


def test_local_bases_keep_the_deltas_at_a_full_rank_level():
    """At t₀ = h² the first power has full numerical rank, and the polar factor of the
    (positive definite) columns of S is the identity: V_1 = V_0 with the same delta basis."""
    S, w = diffusion_operator(icosphere(2), "heat")
    dw = diffusion_wavelets(S, w, eps=EPS, levels=2)
    assert dw.dimensions[:2] == [len(w), len(w)] and dw.wavelets[0].shape[1] == 0
    np.testing.assert_allclose(dw.scaling[1], dw.scaling[0], atol=1e-12)


def _median_spread(mesh, w, bases):
    """Median RMS Euclidean radius of each (vertex) function about its largest entry."""
    energy = w[:, None] * bases**2
    peaks = mesh.vertices[np.argmax(energy, axis=0)]                       # (q, 3)
    d2 = ((mesh.vertices[:, None, :] - peaks[None]) ** 2).sum(axis=2)       # (n, q)
    return float(np.median(np.sqrt((d2 * energy).sum(axis=0) / energy.sum(axis=0))))


def test_local_bases_are_better_localized_than_householder():
    """icosphere(2) (radius 1; a delocalized function has spread ≈ √2): measured median
    spreads of Φ_2, Φ_3 = 0.09, 0.53 (local) vs 0.99, 1.40 (Householder) and of Ψ_1, Ψ_2 =
    0.22, 0.39 vs 0.23, 1.20."""
    mesh = icosphere(2)
    S, w = diffusion_operator(mesh, "heat")
    local, house = (diffusion_wavelets(S, w, eps=EPS, levels=4, method=m)
                    for m in ("local", "householder"))
    assert local.dimensions == house.dimensions
    for j in (2, 3):
        assert _median_spread(mesh, w, local.scaling[j]) < 0.6 * _median_spread(
            mesh, w, house.scaling[j])
    assert _median_spread(mesh, w, local.wavelets[2]) < 0.6 * _median_spread(
        mesh, w, house.wavelets[2])
    # the Householder wavelets beyond the first compressed level are spread over the sphere
    assert _median_spread(mesh, w, house.wavelets[2]) > 1.0


def test_bad_input():
    S, w = diffusion_operator(icosphere(1), "heat")
    with pytest.raises(ValueError, match="symmetric"):
        diffusion_wavelets(S + np.triu(np.full_like(S, 1e-3), 1), w)
    with pytest.raises(ValueError, match=r"\[0, 1\]"):
        diffusion_wavelets(2.0 * S, w)
    with pytest.raises(ValueError, match="weights"):
        diffusion_wavelets(S, -w)
    with pytest.raises(ValueError, match="method"):
        diffusion_wavelets(S, w, method="sparse")
    with pytest.raises(ValueError, match="kind"):
        diffusion_operator(icosphere(1), "wave")
