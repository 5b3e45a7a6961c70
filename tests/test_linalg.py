"""specgeo.linalg.factorize: every backend solves the same SPD systems to rounding.

Known answers: ``x`` drawn first and ``b = A x`` formed, on the FEM-mass ``L + 0.01·(4π/A)·B``
of an icosphere (the heat-method matrix family, condition number ~1e3) and on a tridiagonal
matrix small enough for a dense solve.  The tolerance 1e-9 is ~1e6 machine epsilons: a
backward-stable Cholesky solve has a relative forward error of a small multiple of
cond(A)·eps ≈ 1e-13 here.
"""

import numpy as np
import pytest
import scipy.sparse as sp

from specgeo.datasets import icosphere
from specgeo.linalg import BACKENDS, amd_ordering, factorize, restrict_ordering
from specgeo.operators import cotan_laplacian

pytest.importorskip("cvxopt")


@pytest.fixture(scope="module")
def heat_matrix():
    op = cotan_laplacian(icosphere(3), mass="fem")
    area = op.mass.sum()
    return (op.stiffness + 0.01 * (4 * np.pi / area) * op.mass).tocsc()


@pytest.mark.parametrize("backend", BACKENDS)
def test_backends_solve_one_and_many_right_hand_sides(heat_matrix, backend):
    rng = np.random.default_rng(0)
    x = rng.standard_normal((heat_matrix.shape[0], 5))
    fac = factorize(heat_matrix, backend=backend)
    assert fac.backend == backend
    many = fac.solve(heat_matrix @ x)
    one = fac.solve(heat_matrix @ x[:, 0])
    assert many.shape == x.shape and one.shape == x[:, 0].shape
    assert np.linalg.norm(many - x) <= 1e-9 * np.linalg.norm(x)
    np.testing.assert_allclose(one, many[:, 0], rtol=0, atol=1e-12 * np.abs(x).max())
    strided = fac.solve(np.asfortranarray(heat_matrix @ x)[:, ::2])     # views are copied right
    np.testing.assert_allclose(strided, many[:, ::2], rtol=0, atol=1e-12 * np.abs(x).max())


def test_backends_agree_with_a_dense_solve():
    n = 40
    a = sp.diags([-np.ones(n - 1), 2.5 * np.ones(n), -np.ones(n - 1)], [-1, 0, 1],
                 format="csc")
    b = np.cos(np.arange(n))
    dense = np.linalg.solve(a.toarray(), b)
    for backend in BACKENDS:
        np.testing.assert_allclose(factorize(a, backend=backend).solve(b), dense,
                                   rtol=1e-13, atol=1e-13)


def test_cvxopt_reads_only_the_lower_triangle(heat_matrix):
    # an arbitrary upper triangle must not change the cvxopt factorization (CHOLMOD uplo='L')
    low = sp.tril(heat_matrix, format="csc")
    b = np.linspace(-1.0, 1.0, heat_matrix.shape[0])
    ref = factorize(heat_matrix, backend="cholespy").solve(b)
    np.testing.assert_allclose(factorize(low, backend="cvxopt").solve(b), ref,
                               rtol=1e-9, atol=1e-12 * np.abs(ref).max())


def test_auto_prefers_by_the_number_of_solves(heat_matrix):
    assert factorize(heat_matrix).backend == "cholespy"
    assert factorize(heat_matrix, solves="few").backend == "cvxopt"
    assert factorize(heat_matrix, spd=False).backend == "superlu"


def test_bad_input_is_refused(heat_matrix):
    indefinite = sp.csc_matrix(np.array([[1.0, 2.0], [2.0, 1.0]]))
    for backend in ("cholespy", "cvxopt"):
        with pytest.raises(ValueError, match="not positive definite"):
            factorize(indefinite, backend=backend)
        with pytest.raises(ValueError, match="spd=True"):
            factorize(heat_matrix, backend=backend, spd=False)
    nan = heat_matrix.copy()
    nan.data[0] = np.nan
    with pytest.raises(ValueError, match="non-finite"):
        factorize(nan, backend="cvxopt")
    with pytest.raises(ValueError, match="solves"):
        factorize(heat_matrix, solves="some")
    with pytest.raises(ValueError, match="backend"):
        factorize(heat_matrix, backend="pardiso")


def test_a_shared_ordering_restricted_to_a_submatrix(heat_matrix):
    """One AMD ordering of A serves A and its principal submatrices (rows of pinned or
    constrained vertices deleted): same solutions as CHOLMOD's own ordering."""
    order = amd_ordering(heat_matrix)
    n = heat_matrix.shape[0]
    assert np.array_equal(np.sort(order), np.arange(n))
    keep = np.setdiff1d(np.arange(n), [0, 17, n - 1])
    sub_order = restrict_ordering(order, keep)
    assert np.array_equal(np.sort(sub_order), np.arange(len(keep)))
    # the kept vertices are eliminated in the order `order` eliminates them
    assert np.array_equal(keep[sub_order], order[np.isin(order, keep)])
    sub = heat_matrix[keep][:, keep]
    b = np.sin(np.arange(len(keep)))
    ref = factorize(sub, backend="cholespy").solve(b)
    for o, a, rhs, r in ((order, heat_matrix, heat_matrix @ np.ones(n), np.ones(n)),
                         (sub_order, sub, b, ref)):
        x = factorize(a, backend="cvxopt", ordering=o).solve(rhs)
        assert np.linalg.norm(x - r) <= 1e-9 * np.linalg.norm(r)
    with pytest.raises(ValueError, match="permutation"):
        factorize(heat_matrix, backend="cvxopt", ordering=order[:-1])


def test_without_cvxopt_few_solves_falls_back_to_cholespy(heat_matrix, monkeypatch):
    import specgeo.linalg as linalg
    from specgeo.distances import HeatGeodesicSolver

    monkeypatch.setitem(linalg._INSTALLED, "cvxopt", False)
    assert factorize(heat_matrix, solves="few").backend == "cholespy"
    solver = HeatGeodesicSolver(icosphere(2))
    assert solver._heat[0].backend == solver._poisson._fac.backend == "cholespy"
    with pytest.raises(ImportError, match="not installed"):
        factorize(heat_matrix, backend="cvxopt")


def test_a_given_ordering_leaves_cvxopt_options_as_they_were(heat_matrix):
    import cvxopt.cholmod

    before = dict(cvxopt.cholmod.options)
    factorize(heat_matrix, backend="cvxopt", ordering=amd_ordering(heat_matrix))
    assert cvxopt.cholmod.options == before
