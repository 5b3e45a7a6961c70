"""Eigensolver behaviour: oracle agreement, conventions, failures, persistence, cache."""

import warnings

import numpy as np
import pytest

from specgeo.datasets import disk, icosphere
from specgeo.errors import ConvergenceError, SpecgeoWarning
from specgeo.mesh.core import Mesh
from specgeo.operators import cotan_laplacian, graph_laplacian
from specgeo.spectrum import Basis, eigenbasis, fix_signs
from specgeo.spectrum.lanczos import settings


@pytest.fixture(scope="module")
def op():
    return cotan_laplacian(icosphere(3), mass="fem")  # 642 vertices


@pytest.mark.parametrize("method", ["arpack", "lanczos"])
def test_iterative_solvers_match_dense_oracle(op, method):
    dense = eigenbasis(op, 40, method="dense")
    lanczos = eigenbasis(op, 40, method=method)
    assert lanczos.info["method"] == method
    assert np.allclose(lanczos.eigenvalues, dense.eigenvalues, rtol=1e-10, atol=1e-10)
    # eigenspaces agree: projecting one basis on the other preserves norms (clusters of 2l+1)
    c = lanczos.eigenvectors.T @ (op.mass @ dense.eigenvectors)
    assert np.allclose(np.abs(np.linalg.svd(c[:36, :36], compute_uv=False)), 1, atol=1e-8)


@pytest.mark.parametrize("method", ["arpack", "lanczos"])
def test_no_copy_of_a_repeated_eigenvalue_is_missed(method):
    # k = 36 ends inside the 5-fold cluster of l = 5 on this icosphere; plain ARPACK with
    # k = 36 returned λ₃₇ instead of its fifth copy (the guard band fixes it)
    op = cotan_laplacian(icosphere(4, radius=2.0), mass="average")
    dense = eigenbasis(op, 40, method="dense").eigenvalues[:36]
    assert np.allclose(eigenbasis(op, 36, method=method).eigenvalues, dense, rtol=1e-10)


@pytest.mark.parametrize("k", [23, 45, 47])
def test_block_lanczos_guard_band_finds_every_copy(k):
    # FEM icosphere(4): clusters of 9 (l = 4, λ₁₇…λ₂₅) and 13 (l = 6, λ₃₇…λ₄₉) copies cut at
    # k; without the guard band the block Lanczos (b = 4) returned λ₅₀ for a copy at k = 45
    # and 47 (error 0.5 % of λ₂), and at k = 23 with the early convergence check
    op = cotan_laplacian(icosphere(4), mass="fem")
    dense = eigenbasis(op, 50, method="dense").eigenvalues[:k]
    assert np.allclose(eigenbasis(op, k, method="lanczos").eigenvalues, dense, rtol=1e-9,
                       atol=1e-12)


@pytest.mark.parametrize("method", ["arpack", "lanczos"])
def test_basis_is_orthonormal_with_tiny_residuals(op, method):
    b = eigenbasis(op, 30, method=method)
    assert b.orthonormality_error() < 1e-12
    # backward error (Basis.residuals): ARPACK to machine precision; the block Lanczos stops
    # at a Ritz residual of 1e-9, i.e. a backward error ~1e-10 (the goal: 1e-8)
    assert b.info["max_residual"] < (1e-12 if method == "arpack" else 1e-9)
    assert np.all(np.diff(b.eigenvalues) >= 0)


def test_sign_rule_is_deterministic(op):
    b1 = eigenbasis(op, 10, method="arpack")
    b2 = eigenbasis(op, 10, method="arpack", sigma=-0.5)
    v = b1.eigenvectors
    idx = np.argmax(np.abs(v) >= np.abs(v).max(axis=0) * (1 - 1e-6), axis=0)
    assert np.all(v[idx, np.arange(10)] > 0)
    # non-degenerate eigenvector (the constant mode) identical whatever the shift
    assert np.allclose(b1.eigenvectors[:, 0], b2.eigenvectors[:, 0], atol=1e-10)
    assert np.array_equal(fix_signs(-v), fix_signs(v))


def test_one_zero_mode_per_component():
    a, b = icosphere(2), icosphere(2)
    m = Mesh(np.vstack([a.vertices, b.vertices + [3, 0, 0]]),
             np.vstack([a.faces, b.faces + a.n_vertices]))
    basis = eigenbasis(cotan_laplacian(m), 5)
    assert basis.info["n_zero"] == 2
    assert basis.eigenvalues[2] > 1.5
    g = eigenbasis(graph_laplacian(m), 3)
    assert g.info["n_zero"] == 2


def test_dirichlet_eigenvectors_vanish_on_boundary():
    d = disk(1, 10)
    b = eigenbasis(cotan_laplacian(d, boundary="dirichlet"), 5)
    assert b.info["n_zero"] == 0
    assert np.all(b.eigenvectors[d.boundary_vertices] == 0)
    assert b.eigenvalues[0] == pytest.approx(2.4048255577**2, rel=0.02)


def test_unreferenced_vertex_gets_zero_eigenvector_entries():
    m = icosphere(2)
    mesh = Mesh(np.vstack([m.vertices, [[9.0, 9, 9]]]), m.faces)
    b = eigenbasis(cotan_laplacian(mesh), 4)
    assert b.info["n_zero"] == 1 and np.all(b.eigenvectors[-1] == 0)
    ref = eigenbasis(cotan_laplacian(m), 4)
    assert np.allclose(b.eigenvalues, ref.eigenvalues, rtol=1e-10)


def test_non_convergence_is_an_error_not_a_hang():
    op = cotan_laplacian(icosphere(4))
    with pytest.raises(ConvergenceError, match="did not converge"):
        eigenbasis(op, 60, method="arpack", maxiter=1, ncv=62)
    with pytest.raises(ConvergenceError, match="block Lanczos did not converge"):
        eigenbasis(op, 60, method="lanczos", maxiter=2, tol=1e-30)


def test_bad_k():
    op = cotan_laplacian(icosphere(1))
    with pytest.raises(ValueError, match="k must be in"):
        eigenbasis(op, 0)
    with pytest.raises(ValueError, match="k must be in"):
        eigenbasis(op, 1000)


def test_save_load_roundtrip(tmp_path, op):
    b = eigenbasis(op, 8)
    path = b.save(tmp_path / "basis.npz")
    c = Basis.load(path)
    assert np.array_equal(c.eigenvalues, b.eigenvalues)
    assert np.array_equal(c.eigenvectors, b.eigenvectors)
    assert abs(c.mass - b.mass).max() == 0
    assert c.info["method"] == b.info["method"]
    with np.load(path, allow_pickle=False) as z:  # the documented keys
        assert z["eigenvalues"].shape == (8,) and z["eigenvectors"].shape == (op.n, 8)
    np.savez(tmp_path / "other.npz", x=np.ones(3))
    with pytest.raises(ValueError, match="not a specgeo basis"):
        Basis.load(tmp_path / "other.npz")


def test_to_arrays_from_arrays_roundtrip(op):
    # the plain-array form shared by Basis.save and the retrieval shape files: exact, and
    # without mass_shape (shape files) the square mass of the eigenvectors' rows
    b = eigenbasis(op, 6)
    arrays = b.to_arrays()
    assert sorted(arrays) == ["eigenvalues", "eigenvectors", "mass_data", "mass_indices",
                              "mass_indptr"]
    c = Basis.from_arrays(arrays, {"n_zero": 1})
    assert np.array_equal(c.eigenvectors, b.eigenvectors) and c.info == {"n_zero": 1}
    assert c.mass.shape == (op.n, op.n) and abs(c.mass - b.mass).max() == 0


def test_project_synthesize_truncate(op):
    b = eigenbasis(op, 20)
    f = b.eigenvectors @ np.arange(20.0)
    assert np.allclose(b.project(f), np.arange(20.0), atol=1e-10)
    assert np.allclose(b.synthesize(b.project(f)), f, atol=1e-10)
    assert b.truncate(5).k == 5


def test_cache_hit_miss_and_corruption(tmp_path, op):
    first = eigenbasis(op, 6, cache=tmp_path)
    assert first.info["cache"] == "miss"
    files = list(tmp_path.glob("*.npz"))
    assert len(files) == 1 and not list(tmp_path.glob(".tmp-*"))
    second = eigenbasis(op, 6, cache=tmp_path)
    assert second.info["cache"] == "hit"
    assert np.array_equal(first.eigenvectors, second.eigenvectors)
    # different parameters, different entry
    eigenbasis(op, 7, cache=tmp_path)
    assert len(list(tmp_path.glob("*.npz"))) == 2
    # truncated file: detected, warned, rebuilt
    data = files[0].read_bytes()
    files[0].write_bytes(data[: len(data) // 2])
    with pytest.warns(SpecgeoWarning, match="corrupt cache entry"):
        third = eigenbasis(op, 6, cache=tmp_path)
    assert third.info["cache"] == "miss"
    assert np.allclose(third.eigenvalues, first.eigenvalues)
    # a valid file whose content was altered: content hash mismatch, rebuilt
    b = Basis.load(files[0])
    b.eigenvalues[1] += 1.0
    b.save(files[0])
    with pytest.warns(SpecgeoWarning, match="hash mismatch"):
        fourth = eigenbasis(op, 6, cache=tmp_path)
    assert np.allclose(fourth.eigenvalues, first.eigenvalues)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        assert eigenbasis(op, 6, cache=tmp_path).info["cache"] == "hit"


def test_duplicate_vertex_seam_is_reported_and_repaired():
    from specgeo.mesh import repair, report

    m = icosphere(3)
    n = m.n_vertices
    faces = m.faces.copy()
    around = np.flatnonzero((faces == 0).any(axis=1))[:3]  # half the fan of vertex 0
    faces[around] = np.where(faces[around] == 0, n, faces[around])
    cut = Mesh(np.vstack([m.vertices, m.vertices[:1]]), faces)
    assert report(cut).n_duplicate_vertices == 1
    fixed = repair(cut)
    assert fixed.mesh.n_vertices == n and fixed.old_to_new[n] == fixed.old_to_new[0]
    ref = eigenbasis(cotan_laplacian(m), 10).eigenvalues
    assert np.allclose(eigenbasis(cotan_laplacian(fixed.mesh), 10).eigenvalues, ref, rtol=1e-12)
    # unrepaired, the cut mesh is still a valid operator (one component, a pinch)
    assert eigenbasis(cotan_laplacian(cut), 10).info["n_zero"] == 1


@pytest.mark.parametrize("method", ["arpack", "lanczos"])
def test_progress_bar_and_solve_counts(op, method, capsys):
    quiet = eigenbasis(op, 20, method=method)
    shown = eigenbasis(op, 20, method=method, progress=True)
    assert np.allclose(quiet.eigenvalues, shown.eigenvalues, rtol=1e-12, atol=1e-12)
    assert shown.info["n_solves"] > 20 and quiet.info["n_solves"] > 20
    if method == "lanczos":  # seeded; block solves of b right-hand sides
        b = settings(20)[0]
        assert shown.info["n_solves"] == quiet.info["n_solves"] == b * shown.info["solve_calls"]
    assert capsys.readouterr().out == ""  # the bar (shown after 2 s) goes to stderr only
    assert eigenbasis(op, 20, method="dense").info["n_solves"] == 0


def test_dirichlet_backward_error_counts_the_free_rows_only():
    # the rows of the fixed boundary vertices hold the reaction L φ at the constraint, not a
    # residual: over every row the error read 3.7e-3 on a holed SHREC'16 horse, 1e-15 over
    # the free rows; here the same split on a disk
    op = cotan_laplacian(disk(1, 10), boundary="dirichlet")
    b = eigenbasis(op, 10, method="arpack")
    assert b.info["max_residual"] < 1e-12
    assert b.residuals(op.stiffness).max() > 1e-6       # all rows: the constraint reactions
