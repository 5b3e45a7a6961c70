import numpy as np
import pytest
from scipy.spatial.distance import cdist

from specgeo.descriptors import (heat_trace, hks, hks_distance, hks_times, pairwise,
                                 trapezoid_weights, wks, wks_distance, wks_energies)
from specgeo.descriptors import feature_distances
from specgeo.spectrum import eigenbasis


def test_trapezoid_weights():
    x = np.array([0.0, 1.0, 3.0])
    np.testing.assert_array_equal(trapezoid_weights(x), [0.5, 1.5, 1.0])
    # exact for linear functions: ∫₀³ (2x + 1) dx = 12
    assert trapezoid_weights(x) @ (2 * x + 1) == pytest.approx(12.0, rel=1e-15)
    for bad in ([1.0], [0.0, 0.0, 1.0], [[0.0, 1.0]]):
        with pytest.raises(ValueError):
            trapezoid_weights(bad)


def test_hks_distance_known_values():
    # normalized signatures constant in t: the integrand is the constant (c₁ − c₂)², so
    # d = |c₁ − c₂| √(log t_q − log t₁) exactly (the trapezoid rule is exact)
    t = np.geomspace(0.01, 10.0, 7)
    tr = np.array([5.0, 4.0, 3.0, 2.0, 1.5, 1.2, 1.0])
    a = np.outer([1.0, 3.0], tr)
    b = np.outer([0.5, 1.0, 3.0], tr)
    expected = np.abs(np.array([1.0, 3.0])[:, None] - [0.5, 1.0, 3.0]) * np.sqrt(np.log(1000))
    np.testing.assert_allclose(hks_distance(a, b, t, tr), expected, rtol=1e-14, atol=1e-15)
    # two times (log t = 0, 1), differences (3, 4): d² = (3² + 4²)/2
    d = hks_distance([[3.0, 4.0]], [[0.0, 0.0]], [1.0, np.e], [1.0, 1.0])
    assert d[0, 0] == pytest.approx(np.sqrt(12.5), rel=1e-15)
    # each shape divided by its own traces
    d = hks_distance([[2.0, 2.0]], [[3.0, 3.0]], [1.0, np.e], [2.0, 2.0], [1.0, 1.0])
    assert d[0, 0] == pytest.approx(2.0, rel=1e-15)


def test_wks_distance_known_values():
    e = np.array([0.0, 1.0, 3.0])
    # terms |a − b|/(a + b) = 0, 1/2, 1 (the 0/0 term is 0): trapezoid 0.25 + 1.5
    d = wks_distance([[1.0, 1.0, 1.0]], [[1.0, 3.0, 0.0]], e)
    assert d[0, 0] == pytest.approx(1.75, rel=1e-15)
    d = wks_distance([[0.0, 2.0, 3.0]], [[0.0, 2.0, 3.0], [0.0, 6.0, 9.0]], e)
    np.testing.assert_allclose(d, [[0.0, 0.5 * 1.5 + 0.5 * 1.0]], rtol=1e-15)  # 0, ½, ½
    with pytest.raises(ValueError, match="non-negative"):
        wks_distance([[1.0, -1.0, 1.0]], [[1.0, 1.0, 1.0]], e)


@pytest.fixture(scope="module")
def signatures(sphere_op):
    b = eigenbasis(sphere_op, 30)
    t = hks_times(b.eigenvalues)
    e, sigma = wks_energies(b.eigenvalues)
    return b, t, hks(b, t), e, wks(b, e, sigma=sigma)


def test_zero_on_identical_inputs_and_symmetric(signatures):
    b, t, h, e, w = signatures
    tr = heat_trace(b, t)
    dh = hks_distance(h, h, t, tr)
    dw = wks_distance(w, w, e)
    for d in (dh, dw):
        assert np.all(np.diag(d) == 0.0)  # direct differences, no ‖x‖² − 2xy cancellation
        np.testing.assert_allclose(d, d.T, rtol=1e-14, atol=0)
        assert d[~np.eye(len(d), dtype=bool)].min() > 0
    # swapping the shapes transposes the matrix (traces swapped with them)
    np.testing.assert_allclose(hks_distance(h[:5], h[5:20], t, tr, 2 * tr),
                               hks_distance(h[5:20], h[:5], t, 2 * tr, tr).T, rtol=1e-14)


def test_pairwise_chunks_and_nearest(signatures, monkeypatch):
    b, t, h, e, w = signatures
    full = wks_distance(w, w[::-1], e)
    np.testing.assert_allclose(full, cdist(w, w[::-1], "canberra", w=trapezoid_weights(e)),
                               rtol=1e-15)
    monkeypatch.setattr(feature_distances, "BLOCK_ENTRIES", 500)  # chunks of 3 rows
    np.testing.assert_array_equal(wks_distance(w, w[::-1], e), full)
    idx, dist = wks_distance(w, w[::-1], e, n_neighbors=3)
    np.testing.assert_array_equal(idx, np.argsort(full, axis=1)[:, :3])
    np.testing.assert_array_equal(dist, np.sort(full, axis=1)[:, :3])
    # each vertex's nearest neighbour in its own (reversed) copy is itself
    i, _ = pairwise(h, h[::-1], n_neighbors=1)
    np.testing.assert_array_equal(i[:, 0], np.arange(b.n)[::-1])
    with pytest.raises(ValueError):
        pairwise(h, h[:, :3])
    with pytest.raises(ValueError):
        pairwise(h, h, n_neighbors=0)
    with pytest.raises(ValueError, match="finite"):
        pairwise(np.full((2, 3), np.nan), h[:, :3])


def test_hks_distance_rejects_bad_input(signatures):
    b, t, h, e, w = signatures
    tr = heat_trace(b, t)
    with pytest.raises(ValueError):
        hks_distance(h, h[:, :-1], t, tr)
    with pytest.raises(ValueError):
        hks_distance(h, h, t, -tr)
    with pytest.raises(ValueError):
        hks_distance(h, h, -t, tr)
