"""Point maps, functional maps, their conversions, and refinement on an exact isometry.

The pair is a bumpy (asymmetric) sphere and the same surface with its vertices permuted
and rigidly moved: the ground-truth map is the permutation, the shapes are exactly
isometric, and their eigenvalues are simple, so the true functional map is a ±1 diagonal.
"""

import numpy as np
import pytest

import specgeo as sg
from specgeo.correspondence import fmap as fmap_module
from specgeo.correspondence import FunctionalMap, PointMap, fit_functional_map, icp, zoomout
from specgeo.correspondence.refine import best_zoomout
from specgeo.correspondence.sampling import farthest_point_samples
from specgeo.datasets import icosphere
from specgeo.errors import InputError
from specgeo.filters import heat
from specgeo.kernels import truncated


def bumpy_sphere(subdiv=3, seed=3):
    m = icosphere(subdiv)
    v = m.vertices
    x, y, z = v.T          # no symmetry: every monomial parity class is broken
    r = 1 + 0.15 * x * y + 0.2 * z * z * x + 0.1 * y ** 3 + 0.12 * z + 0.1 * x * z
    return sg.Mesh(v * r[:, None], m.faces)


@pytest.fixture(scope="module")
def pair():
    X = bumpy_sphere()
    rng = np.random.default_rng(0)
    perm = rng.permutation(X.n_vertices)           # Y vertex j is X vertex perm[j]
    inv = np.argsort(perm)
    q, _ = np.linalg.qr(rng.standard_normal((3, 3)))
    Y = sg.Mesh(X.vertices[perm] @ q.T + 0.3, inv[X.faces])
    bx = sg.eigenbasis(sg.cotan_laplacian(X), 60)
    by = sg.eigenbasis(sg.cotan_laplacian(Y), 60)
    return X, Y, bx, by, PointMap(perm, X.n_vertices)   # truth: Y → X


def test_ground_truth_functional_map_is_diagonal_and_orthogonal(pair):
    X, Y, bx, by, truth = pair
    C = truth.to_functional(by.truncate(20), bx.truncate(20))   # Y→X point map → FM X→Y
    assert C.C.shape == (20, 20)
    # exact isometry with simple eigenvalues: C = diag(±1) up to the eigensolver's accuracy
    assert C.orthogonality_error() < 1e-6
    assert C.off_diagonal_energy() < 1e-6
    assert np.allclose(np.abs(np.diag(C.C)), 1, atol=1e-6)


def test_conversions_round_trip(pair):
    X, Y, bx, by, truth = pair
    C = truth.to_functional(by.truncate(30), bx.truncate(30))
    back = C.to_pointmap(bx, by)                                 # FM X→Y → point map Y→X
    assert back == truth
    assert truth.then(truth.inverse()) == PointMap.identity(Y.n_vertices)
    assert np.allclose(C.then(C.inverse()).C, np.eye(30), atol=1e-8)


def test_zoomout_and_icp_recover_the_map_from_a_rough_start(pair):
    X, Y, bx, by, truth = pair
    C = truth.to_functional(by.truncate(6), bx.truncate(6))
    noisy = FunctionalMap(C.C + 0.15 * np.random.default_rng(1).standard_normal(C.C.shape))
    assert np.mean(noisy.to_pointmap(bx, by).indices == truth.indices) < 0.9
    refined = zoomout(noisy, bx, by, k=40)
    C40, T = refined                                   # a named tuple: unpacks as before
    assert refined.fmap is C40 and refined.pointmap is T and C40.C.shape == (40, 40)
    assert np.mean(T.indices == truth.indices) > 0.99
    _, T = icp(FunctionalMap(C.C[:6, :6] + 0.05), bx, by)
    assert np.mean(T.indices == truth.indices) > 0.5


def test_descriptor_fmap_then_zoomout_finds_the_isometry(pair):
    X, Y, bx, by, truth = pair
    ts = np.geomspace(0.01, 1.0, 20)
    dx = truncated.diagonal(bx, heat(ts), start=1)
    dy = truncated.diagonal(by, heat(ts), start=1)
    for wc in (0.0, 0.1):
        C = fit_functional_map(bx, by, dx, dy, k=12, commutativity_weight=wc)
        _, T = zoomout(C, bx, by, k=50)
        assert np.mean(T.indices == truth.indices) > 0.98, wc


def test_commutativity_solution_equals_the_dense_normal_equations(monkeypatch):
    # E(C) is a convex quadratic in vec(C): its minimizer solves H vec(C) = r with H built
    # from Kronecker products; CG must reach it (tolerance 1e-6 relative: CG rtol = 1e-12
    # of the initial gradient on a well-conditioned 64-unknown problem).
    from specgeo.correspondence.fmap import _coefficients
    from specgeo.correspondence.scale import unit_area
    X = bumpy_sphere(2)
    b = sg.eigenbasis(sg.cotan_laplacian(X), 15)
    d = truncated.diagonal(b, heat(np.geomspace(0.05, 1, 8)), start=1)
    d2 = d * (1 + 0.05 * np.random.default_rng(0).random(d.shape))
    k, wd, wl, wc = 8, 1.0, 0.1, 0.5
    kw = dict(k=k, descriptor_weight=wd, laplacian_weight=wl, commutativity_weight=wc,
              n_commutativity=None, tol=1e-12)
    dense = fit_functional_map(b, b, d, d2, **kw).C
    monkeypatch.setattr(fmap_module, "DENSE_LIMIT", 0)           # force the CG path
    C = fit_functional_map(b, b, d, d2, **kw).C
    b = unit_area(b)                      # the fit works on the unit-area basis
    A, dx = _coefficients(b, k, d)
    D, dy = _coefficients(b, k, d2)
    lam = b.eigenvalues[:k] / b.eigenvalues[k - 1]
    phi, I = b.eigenvectors[:, :k], np.eye(k)
    # row-major vec: vec(C X) = (I ⊗ Xᵀ) vec C, vec(Y C) = (Y ⊗ I) vec C; column j of
    # C A − D is C a_j − d_j, i.e. (I ⊗ a_jᵀ) vec C − d_j
    rows = [np.sqrt(wd) * np.vstack([np.kron(I, A[:, [j]].T) for j in range(A.shape[1])]),
            np.sqrt(wl) * (np.kron(I, np.diag(lam)) - np.kron(np.diag(lam), I))]
    rhs = np.sqrt(wd) * D.T.ravel()
    for j in range(dx.shape[1]):
        Mx = phi.T @ (b.mass @ (phi * dx[:, [j]]))
        My = phi.T @ (b.mass @ (phi * dy[:, [j]]))
        Mx, My = (Mx + Mx.T) / 2, (My + My.T) / 2      # the symmetrized operators
        rows.append(np.sqrt(wc) * (np.kron(I, Mx.T) - np.kron(My, I)))
    H = np.vstack(rows)
    r = np.concatenate([rhs, np.zeros(H.shape[0] - len(rhs))])
    ref = np.linalg.lstsq(H, r, rcond=None)[0].reshape(k, k)
    assert np.abs(C - ref).max() <= 1e-6 * np.abs(ref).max()
    assert np.abs(dense - ref).max() <= 1e-10 * np.abs(ref).max()


def test_bad_maps_are_rejected(tmp_path):
    with pytest.raises(ValueError, match="out of range"):
        PointMap([0, 5], 3)
    with pytest.raises(ValueError, match="bijection"):
        PointMap([0, 0, 1], 3).inverse()
    f = tmp_path / "map.txt"
    f.write_text("0\n1\n2\n")
    with pytest.raises(ValueError, match="4 vertices"):
        PointMap.load(f, 4, 3)
    f.write_text("0\n7\n2\n")
    with pytest.raises(ValueError, match="out of range"):
        PointMap.load(f, 3, 3)
    f.write_text("0\n1.5\n2\n")
    with pytest.raises(ValueError, match="line 2"):
        PointMap.load(f, 3, 3)
    with pytest.raises(ValueError):
        FunctionalMap(np.full((2, 2), np.nan))


def test_maps_between_shapes_of_different_areas(pair):
    """A copy scaled by 1.7 (area × 2.89): the identity must survive the conversions, ICP
    and ZoomOut (B-orthonormal eigenfunctions scale as 1/√area)."""
    X, Y, bx, by, truth = pair
    Z = sg.Mesh(1.7 * X.vertices, X.faces)
    bz = sg.eigenbasis(sg.cotan_laplacian(Z), 60)
    ident = PointMap.identity(X.n_vertices)
    C = ident.to_functional(bz.truncate(20), bx.truncate(20))       # FM X → Z
    assert np.allclose(np.abs(np.diag(C.C)), 1.7, rtol=1e-6)       # √(A_Z / A_X)
    assert C.to_pointmap(bx, bz) == ident
    noisy = FunctionalMap(C.C[:6, :6] + 0.05 * np.random.default_rng(3).standard_normal((6, 6)))
    assert np.mean(icp(noisy, bx, bz)[1].indices == ident.indices) > 0.9
    assert np.mean(zoomout(noisy, bx, bz, k=40)[1].indices == ident.indices) > 0.99


# ---- best_zoomout: the variants scored on their point maps, only the winner finished;
# oracle: each variant run on its own by zoomout (the same iterations)
@pytest.fixture(scope="module")
def start(pair):
    X, Y, bx, by, truth = pair
    C = truth.to_functional(by.truncate(8), bx.truncate(8))
    noisy = FunctionalMap(C.C + 0.15 * np.random.default_rng(1).standard_normal(C.C.shape))
    samples = (farthest_point_samples(X.vertices, 300), farthest_point_samples(Y.vertices, 300))
    return noisy, samples


def _same_refinement(a, b):
    return (np.array_equal(a.pointmap.indices, b.pointmap.indices)
            and np.allclose(a.fmap.C, b.fmap.C, rtol=0, atol=1e-12))


@pytest.mark.parametrize("use_samples", [True, False])
def test_best_zoomout_finishes_the_lower_scored_variant(pair, start, use_samples):
    X, Y, bx, by, truth = pair
    noisy, samples = start
    samples = samples if use_samples else None
    alone = {mode: zoomout(noisy, bx, by, k=30, samples=samples, bijective=mode == "bijective")
             for mode in ("plain", "bijective")}
    for values, winner in (((0.0, 1.0), "plain"), ((1.0, 0.0), "bijective")):
        given = iter(values)                 # scores in the order of modes, whatever the map
        won, scores = best_zoomout(noisy, bx, by, 30, lambda C: next(given), samples=samples)
        assert scores == dict(zip(("plain", "bijective"), values))
        assert _same_refinement(won, alone[winner])
        assert np.mean(won.pointmap.indices == truth.indices) > 0.99


def test_best_zoomout_scores_the_dense_point_map_at_the_initial_size(pair, start):
    """The score sees the (k_0, k_0) B-projection of the dense dual point map: on this exact
    isometry, recovered exactly, the true ±1-diagonal map."""
    X, Y, bx, by, truth = pair
    noisy, samples = start
    seen = []
    best_zoomout(noisy, bx, by, 30, lambda C: seen.append(C) or 0.0, samples=samples,
                 modes=("plain",))
    assert len(seen) == 1 and seen[0].shape == (8, 8)
    np.testing.assert_allclose(seen[0], truth.to_functional(by.truncate(8), bx.truncate(8)).C,
                               atol=1e-6)


def test_best_zoomout_with_one_mode_is_zoomout(pair, start):
    X, Y, bx, by, truth = pair
    noisy, samples = start
    won, scores = best_zoomout(noisy, bx, by, 25, lambda C: 1.0, samples=samples,
                               modes=("bijective",))
    assert scores == {"bijective": 1.0}
    assert _same_refinement(won, zoomout(noisy, bx, by, k=25, samples=samples, bijective=True))


@pytest.mark.parametrize("modes", [(), ("plain", "icp"), ("both",)])
def test_best_zoomout_bad_modes(pair, start, modes):
    X, Y, bx, by, truth = pair
    with pytest.raises(InputError, match="modes"):
        best_zoomout(start[0], bx, by, 25, lambda C: 0.0, modes=modes)
