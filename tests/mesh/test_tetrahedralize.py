"""Solids meshed from their surface by TetGen, checked against analytic Neumann spectra.

Linear FEM eigenvalues converge as O(h²) (Strang & Fix, *An Analysis of the Finite Element
Method*, 1973, ch. 6) and, with the consistent mass, from above; on top of that the ball's
inscribed polyhedron (icosphere) has a radius deficit O(h²).  So each check asserts both an
error bound read from the measured table in docs/accuracy.md (with ~1.5× headroom for
TetGen version differences) and the convergence order when h halves.
"""

import numpy as np
import pytest
from scipy.special import spherical_jn

from specgeo.datasets import icosphere
from specgeo.datasets.volumes import ball_eigenvalues, cube_eigenvalues, cube_surface
from specgeo.descriptors.hks import heat_trace, hks
from specgeo.errors import MeshError
from specgeo.mesh import Mesh
from specgeo.operators import tet_laplacian
from specgeo.retrieval import shapedna
from specgeo.spectrum import eigenbasis

pytest.importorskip("tetgen")
from specgeo.mesh.tetrahedralize import tetrahedralize  # noqa: E402

K = 15  # non-zero eigenvalues compared: ball l ≤ 3 (+ the first radial mode)


def _rel_errors(tm, exact):
    lam = eigenbasis(tet_laplacian(tm), len(exact)).eigenvalues
    assert abs(lam[0]) < 1e-8 * lam[1]
    return lam, np.abs(lam[1:] - exact[1:]) / exact[1:]


def test_ball_bessel_zeros():
    # tabulated zeros (Abramowitz & Stegun, Table 10.6): j_1' 2.0815760, j_2' 3.3420937,
    # j_0' = −j_1: 4.4934095; Dirichlet j_0: π, j_1: 4.4934095
    nz = np.sqrt(ball_eigenvalues(10))
    np.testing.assert_allclose(nz[[1, 4, 9]], [2.0815760, 3.3420937, 4.4934095], atol=1e-7)
    assert list(np.round(nz[1:9], 6)) == [2.081576] * 3 + [3.342094] * 5  # 2l + 1
    dz = np.sqrt(ball_eigenvalues(4, "dirichlet", radius=2.0)) * 2.0
    np.testing.assert_allclose(dz, [np.pi] + [4.4934095] * 3, atol=1e-7)


@pytest.fixture(scope="module")
def fine_ball():
    return tetrahedralize(icosphere(3))  # h ≈ 0.13: 3 500 vertices, 18 700 tets


def test_ball_neumann_spectrum_converges(fine_ball):
    exact = ball_eigenvalues(K + 1)
    coarse, fine = tetrahedralize(icosphere(2)), fine_ball
    assert abs(fine.volume - 4 / 3 * np.pi) < 0.01 * 4 / 3 * np.pi
    _, e2 = _rel_errors(coarse, exact)
    lam, e3 = _rel_errors(fine, exact)
    assert e3.max() < 0.06                      # measured 5.3 % (first 30)
    assert e2.max() / e3.max() > 3.0            # O(h²): 4 when h halves, measured 4.2
    # the multiplicities 3, 5 of l = 1, 2 survive as tight clusters
    assert np.ptp(lam[1:4]) < 0.01 * lam[1] and np.ptp(lam[4:9]) < 0.02 * lam[4]


@pytest.mark.parametrize("scale", [1.0, 1e-3, 1e4])
def test_cube_neumann_spectrum(scale):
    exact = cube_eigenvalues(K + 1, size=scale)
    s = cube_surface(8)
    tm = tetrahedralize(Mesh(scale * s.vertices, s.faces))
    assert tm.volume == pytest.approx(scale**3, rel=1e-12)  # the surface is kept exactly
    assert tm.boundary_mesh().area == pytest.approx(6 * scale**2, rel=1e-12)
    lam, err = _rel_errors(tm, exact)
    assert err.max() < 0.12                     # measured 10.9 % (first 30), 2.5 % at n = 16
    assert (lam[1:] > exact[1:] * (1 - 1e-9)).all()  # conforming FEM, exact domain: from above


def test_volumetric_shapedna_and_heat_trace(fine_ball):
    """ShapeDNA with V^(2/3) normalization is scale-invariant and near the ball's; the heat
    trace Σ e^{−λt} matches the analytic one.  To first order its relative error is
    t·δλ₁ at large t (λ₁ ≈ 4.33 off by ≈ 0.8 %: 3.5 % at t = 1), so rtol = 5 %."""
    small, big = (tetrahedralize(icosphere(2, radius=r)) for r in (1e-3, 10.0))
    dna_small = shapedna.compute(small, k=K, normalize="volume")
    dna_big = shapedna.compute(big, k=K, normalize="volume")
    np.testing.assert_allclose(dna_small, dna_big, rtol=0.02)  # TetGen's Steiner points differ
    exact = ball_eigenvalues(K + 1)[1:] * (4 / 3 * np.pi) ** (2 / 3)
    fine_dna = shapedna.compute(fine_ball, k=K, normalize="volume")
    assert np.abs(fine_dna / exact - 1).max() < 0.06
    basis = eigenbasis(tet_laplacian(fine_ball), 60)
    t = np.array([0.2, 0.5, 1.0])  # e^{−λ₆₀·0.2} ≈ 1e-6: the truncation is negligible
    truth = np.exp(-np.outer(t, ball_eigenvalues(400)[1:])).sum(axis=1)
    np.testing.assert_allclose(heat_trace(basis, t), truth, rtol=0.05)
    # volumetric HKS at the centre: only the radial (l = 0) modes j_0(kr), j_0'(k) = 0, are
    # non-zero there, ∫_ball j_0(kr)² = 4π(1/2 − sin 2k/4k)/k², so
    # K_t(0, 0) = 1/V + Σ_k e^{−k²t} k² / (4π(1/2 − sin 2k/4k)); measured 0.9 %, 0.5 % off
    k = np.sqrt(ball_eigenvalues(400)[1:])
    radial = k[np.abs(spherical_jn(0, k, derivative=True)) < 1e-10]
    centre = np.argmin(np.linalg.norm(fine_ball.vertices, axis=1))   # 0.006 from the origin
    for time in (0.1, 0.2):
        exact = 1 / (4 / 3 * np.pi) + np.sum(
            np.exp(-radial**2 * time) * radial**2
            / (4 * np.pi * (0.5 - np.sin(2 * radial) / (4 * radial))))
        value = hks(basis, t=[time], exclude_constant=False)[centre, 0]
        assert value == pytest.approx(exact, rel=0.02)


def test_bad_surfaces():
    ball = icosphere(2)
    with pytest.raises(MeshError, match="not closed"):
        tetrahedralize(Mesh(ball.vertices, ball.faces[1:]))
    shifted = Mesh(ball.vertices + [0.5, 0, 0], ball.faces)
    overlapping = Mesh(np.vstack([ball.vertices, shifted.vertices]),
                       np.vstack([ball.faces, shifted.faces + ball.n_vertices]))
    with pytest.raises(MeshError, match="TetGen could not mesh"):
        tetrahedralize(overlapping)  # self-intersecting: TetGen aborts, the caller survives
    with pytest.raises(ValueError, match="edge_length"):
        tetrahedralize(ball, edge_length=0.0)


def test_no_files_left_behind(tmp_path, monkeypatch):
    """TetGen writes diagnostic files into the working directory on bad input; they must
    stay in the child's temporary folder."""
    monkeypatch.chdir(tmp_path)
    ball = icosphere(1)
    shifted = Mesh(ball.vertices + [0.5, 0, 0], ball.faces)
    with pytest.raises(MeshError):
        tetrahedralize(Mesh(np.vstack([ball.vertices, shifted.vertices]),
                            np.vstack([ball.faces, shifted.faces + ball.n_vertices])))
    tetrahedralize(ball)
    assert list(tmp_path.iterdir()) == []
