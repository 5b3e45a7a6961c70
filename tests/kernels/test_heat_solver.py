"""The factorization-keeping backward-Euler heat solver: dense oracles on small meshes,
eigenvector amplification factors, Dirichlet vertices held, reuse across right-hand sides."""

import numpy as np
import pytest
import scipy.linalg as sla

from specgeo.datasets import icosphere, rectangle
from specgeo.kernels import backward_euler
from specgeo.kernels.heat_solver import HeatSolver, ImplicitHeatStep, heat_solve
from specgeo.operators import cotan_laplacian
from specgeo.spectrum import eigenbasis

from _meshes import irregular_patch


def dense_flow(L, M, t, steps, f):
    """((M + (t/s) L)⁻¹ M)^s f with dense LAPACK solves (the oracle)."""
    A = M + (t / steps) * L
    for _ in range(steps):
        f = np.linalg.solve(A, M @ f)
    return f


@pytest.mark.parametrize("mass", ["fem", "lumped"])
def test_matches_the_dense_oracle_and_is_reused_across_right_hand_sides(mass):
    op = cotan_laplacian(irregular_patch(120), mass=mass)       # open patch, Neumann
    rng = np.random.default_rng(0)
    f = rng.standard_normal((op.n, 3))
    solver = HeatSolver(op, t=0.01, steps=4)
    want = dense_flow(op.stiffness.toarray(), op.mass.toarray(), 0.01, 4, f)
    # a sparse Cholesky against LAPACK on a well-conditioned SPD system: ~1e-14 relative
    assert np.allclose(solver(f), want, rtol=0, atol=1e-12 * np.abs(want).max())
    for j in range(3):                                           # one column at a time
        assert np.allclose(solver(f[:, j]), want[:, j], rtol=0, atol=1e-12)
    assert np.array_equal(heat_solve(op, f, 0.01, 4), solver(f))
    assert np.array_equal(backward_euler(op, f, 0.01, steps=4), solver(f))


def test_eigenvectors_are_damped_by_the_backward_euler_factor():
    op = cotan_laplacian(icosphere(2), mass="fem")
    basis = eigenbasis(op, 12)
    for m in (1, 5):
        solver = HeatSolver(op, 0.05, steps=m)
        for i in (3, 11):
            phi, lam = basis.eigenvectors[:, i], basis.eigenvalues[i]
            # exact up to the eigensolver's residual (~1e-12)
            assert np.allclose(solver(phi), (1 + 0.05 * lam / m) ** (-m) * phi, atol=1e-10)


def test_lumped_mass_of_a_fem_operator_is_the_lumped_operator():
    mesh = irregular_patch(90, seed=3)
    f = np.random.default_rng(1).standard_normal(mesh.n_vertices)
    got = HeatSolver(cotan_laplacian(mesh, mass="fem"), 0.02, 3, lumped=True)(f)
    want = HeatSolver(cotan_laplacian(mesh, mass="lumped"), 0.02, 3)(f)
    assert np.allclose(got, want, rtol=0, atol=1e-13)


def test_constrained_vertices_are_zero_and_the_free_block_is_the_oracle():
    op = cotan_laplacian(rectangle(n=10), mass="lumped", boundary="dirichlet")
    free = op.free
    f = np.random.default_rng(2).standard_normal(op.n)
    got = HeatSolver(op, 0.03, 2)(f)
    L, M = op.stiffness.toarray()[np.ix_(free, free)], op.mass.toarray()[np.ix_(free, free)]
    assert np.all(got[op.constrained] == 0)
    assert np.allclose(got[free], dense_flow(L, M, 0.03, 2, f[free]), atol=1e-12)


def test_implicit_step_holds_prescribed_vertices():
    op = cotan_laplacian(irregular_patch(100, seed=4), mass="lumped")
    L, M = op.stiffness.toarray(), op.mass.toarray()
    fixed = np.arange(0, op.n, 7)
    free = np.setdiff1d(np.arange(op.n), fixed)
    v = np.random.default_rng(3).standard_normal((op.n, 2))
    out = ImplicitHeatStep(op.stiffness, op.mass, 0.1, free)(v)
    A = M + 0.1 * L
    rhs = (M @ v)[free] - A[np.ix_(free, fixed)] @ v[fixed]
    assert np.array_equal(out[fixed], v[fixed])
    assert np.allclose(out[free], sla.solve(A[np.ix_(free, free)], rhs), atol=1e-12)
    # the full system solved with v_d as data satisfies every free row of (M + τL) v' = M v
    assert np.allclose((A @ out)[free], (M @ v)[free], atol=1e-12)


@pytest.mark.parametrize("kw, match", [(dict(t=0.0), "t must be finite and positive"),
                                       (dict(t=np.inf), "t must be finite and positive"),
                                       (dict(t=1.0, steps=0), "steps must be a positive"),
                                       (dict(t=1.0, steps=1.5), "steps must be a positive")])
def test_bad_parameters_are_refused(kw, match):
    with pytest.raises(ValueError, match=match):
        HeatSolver(cotan_laplacian(icosphere(1)), **kw)
