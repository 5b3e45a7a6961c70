"""Simplification: the collapse engine's incremental Laplacian against the library's cotangent
operator, valid coarse meshes, exact zero change for no simplification, and the spectral
variant keeping the low eigenvalues closer than QEM at three sizes (small mesh; FAUST in
benchmarks/simplification.py)."""

import numpy as np
import pytest

from specgeo import Mesh, cotan_laplacian, eigenbasis
from specgeo.datasets import icosphere
from specgeo.operators import cotan_stiffness
from specgeo.processing import qem_decimate, spectral_decimate, spectrum_change
from specgeo.processing.simplification import _Collapser


@pytest.fixture(scope="module")
def ellipsoid():
    m = icosphere(2)                                       # 162 vertices
    return Mesh(m.vertices * [1.0, 1.3, 0.8], m.faces)


def test_incremental_laplacian_matches_the_cotangent_operator(ellipsoid):
    op = cotan_laplacian(ellipsoid, mass="lumped")
    b = eigenbasis(op, 6)
    st = _Collapser(ellipsoid, b.eigenvectors[:, 1:], b.eigenvalues[1:], op.mass.diagonal())
    # on the fine mesh L F = M F Λ, so every vertex error starts at zero (solver accuracy)
    assert st.err.max() < 1e-18
    done = 0
    for a, c in ellipsoid.edges.tolist():
        if done == 25:
            break
        if st.version[a] < 0 or st.version[c] < 0 or c not in st.neighbours(a):
            continue
        r = st.evaluate(a, c)
        if r is not None:
            st.collapse(a, c, r)
            done += 1
    alive = np.flatnonzero(st.version >= 0)
    L = cotan_stiffness(Mesh(st.V, st.faces[st.face_alive]))
    # after 25 collapses the cached (L F) rows equal the rebuilt operator's (rounding only)
    np.testing.assert_allclose(st.LF[alive], (L @ st.F)[alive], atol=1e-10)
    np.testing.assert_allclose(st.M.sum(), op.mass.sum(), rtol=1e-13)   # mass is conserved


def test_coarse_meshes_are_valid(ellipsoid):
    pytest.importorskip("fast_simplification")
    for coarse, mapping in (spectral_decimate(ellipsoid, 80, k=8), qem_decimate(ellipsoid, 80)):
        assert abs(coarse.n_vertices - 80) <= 2
        assert np.all(coarse.edge_face_counts == 2) and coarse.euler_characteristic == 2
        assert mapping.shape == (162,) and set(np.unique(mapping)) == set(range(coarse.n_vertices))


def test_no_simplification_changes_nothing(ellipsoid):
    c = spectrum_change(ellipsoid, ellipsoid, np.arange(162), k=10)
    np.testing.assert_allclose(c["relative_error"], 0, atol=1e-12)
    np.testing.assert_allclose(c["angles"], 0, atol=1e-6)     # arccos near 1: √eps


def test_spectral_variant_keeps_the_low_spectrum_closer(ellipsoid):
    # measured mean relative error of λ_2..λ_11, QEM vs spectral: 120 v: 0.023 vs 0.013,
    # 90 v: 0.041 vs 0.029, 60 v: 0.083 vs 0.066
    pytest.importorskip("fast_simplification")
    sizes = [120, 90, 60]
    for (s, ms), t in zip(spectral_decimate(ellipsoid, sizes, k=10), sizes):
        q, mq = result = qem_decimate(ellipsoid, t)
        assert result.mesh is q and result.mapping is mq
        es = spectrum_change(ellipsoid, s, ms, k=10)["relative_error"].mean()
        eq = spectrum_change(ellipsoid, q, mq, k=10)["relative_error"].mean()
        assert es < eq


def test_input_checks(ellipsoid):
    with pytest.raises(ValueError, match="below"):
        spectral_decimate(ellipsoid, 500)
    with pytest.raises(ValueError, match="mapping"):
        spectrum_change(ellipsoid, ellipsoid, np.zeros(5, int))
