"""Bag of feature graphs: HKS maxima on a known chain, spectra of weighted kernels."""

import numpy as np
import pytest
import scipy.sparse as sp

from specgeo.datasets.collection import shape
from specgeo.descriptors import hks
from specgeo.operators import cotan_laplacian
from specgeo.retrieval.feature_graphs import distance, feature_graph_spectra, hks_extrema
from specgeo.spectrum import eigenbasis


def _chain(n):
    e = np.arange(n - 1)
    a = sp.coo_matrix((np.ones(n - 1), (e, e + 1)), shape=(n, n))
    return (a + a.T).tocsr()


def test_extrema_on_a_chain():
    v = np.array([0, 3, 1, 2, 5, 0, 4.0])
    # 1 ring: 1 (3 > 0, 1), 4 (5 > 2, 0), 6 (4 > 0), largest first
    np.testing.assert_array_equal(hks_extrema(_chain(7), v, rings=1), [4, 6, 1])
    # 2 rings: 6 sees the 5 at vertex 4 and is no longer a peak
    np.testing.assert_array_equal(hks_extrema(_chain(7), v, rings=2), [4, 1])
    np.testing.assert_array_equal(hks_extrema(_chain(7), v, rings=1, max_features=2), [4, 6])
    # a plateau is no strict maximum
    assert len(hks_extrema(_chain(3), np.ones(3), rings=1)) == 0


def test_extrema_find_the_tips_of_a_tube():
    """At a small time the HKS is largest where the Gaussian curvature is: the two caps."""
    m = shape("capsule", 0, 0.1)
    basis = eigenbasis(cotan_laplacian(m), 40)
    peaks = hks_extrema(m.adjacency, hks(basis, t=[0.1 / basis.eigenvalues[1]])[:, 0])
    ends = {0, m.n_vertices - 1}                       # the two pole vertices
    d = np.linalg.norm(m.vertices[peaks[:2], None] - m.vertices[list(ends)][None], axis=2)
    assert d.min(axis=1).max() < 0.25                  # both top peaks sit on a cap (r = 0.2)


def test_spectra_known_answers():
    rng = np.random.default_rng(0)
    A = rng.normal(size=(8, 8))
    H = A @ A.T                                        # symmetric PSD "heat kernel"
    top = np.linalg.eigvalsh(H)[::-1][:6]
    # word 0: θ ≡ 0.5 → G = H/4; word 1: one feature → rank one θ² H₀₀
    theta = np.zeros((8, 2))
    theta[:, 0] = 0.5
    theta[3, 1] = 0.8
    S = feature_graph_spectra(theta, H)
    np.testing.assert_allclose(S[0], top / 4, rtol=1e-12)
    np.testing.assert_allclose(S[1], [0.64 * H[3, 3], 0, 0, 0, 0, 0], atol=1e-12 * H.max())
    # fewer features than eigenvalues: zero padding
    S3 = feature_graph_spectra(np.ones((3, 1)), H[:3, :3])
    np.testing.assert_allclose(S3[0, :3], np.linalg.eigvalsh(H[:3, :3])[::-1], rtol=1e-12)
    np.testing.assert_array_equal(S3[0, 3:], 0)
    assert distance(S, S) == 0.0
    assert distance(np.zeros((2, 2)), np.array([[3.0, 4.0], [0.0, 1.0]])) == pytest.approx(6.0)


def test_validation():
    with pytest.raises(ValueError, match="symmetric"):
        feature_graph_spectra(np.ones((2, 1)), np.array([[1.0, 2.0], [0.0, 1.0]]))
    with pytest.raises(ValueError, match="theta must be"):
        feature_graph_spectra(np.ones((3, 1)), np.eye(2))
    with pytest.raises(ValueError, match="rings"):
        hks_extrema(_chain(3), np.arange(3.0), rings=0)
