"""Backward-Euler heat flow with the factorization kept: build once, solve for many
right-hand sides (the pattern of potpourri3d's ``MeshHeatMethodDistanceSolver``: a solver
object that holds its factorizations, plus a one-shot function that builds one and calls it).

One implicit step of size τ solves (Desbrun, Meyer, Schröder & Barr, "Implicit fairing of
irregular meshes using diffusion and curvature flow", SIGGRAPH 1999)

    (M + τ L) v' = M v                                    on the free vertices,

with ``M`` the mass matrix (the operator's ``B``, or its lumped ``diag(B·1)``).  Values at the
other vertices are held: zero for an :class:`~specgeo.operators.Operator`'s constrained
vertices (:class:`HeatSolver`), or whatever the caller passes for prescribed (Dirichlet)
vertices (:class:`ImplicitHeatStep`: ``(M + τL)_ff v'_f = (M v)_f − (M + τL)_fd v_d``).
``s`` steps of size ``t/s`` damp the eigenmode ``λ`` by ``(1 + tλ/s)^{−s}``, which tends to
the heat flow's ``e^{−tλ}`` as s grows (first order in t/s).

Users: :func:`specgeo.kernels.stepping.backward_euler`, the ``"euler"`` heat of
:mod:`specgeo.distances.wasserstein` (Solomon et al. 2015 prefactor exactly this matrix) and
:func:`specgeo.processing.smoothing.implicit_smoothing`.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from ..errors import HeatTimeError, InputError
from ..linalg import factorize
from ..operators.free import free_operator



def _positive_time(t) -> float:
    t = float(t)
    if not (np.isfinite(t) and t > 0):
        raise HeatTimeError(f"t must be finite and positive, got {t}")
    return t


def _steps(steps) -> int:
    if int(steps) != steps or steps < 1:
        raise InputError(f"steps must be a positive integer, got {steps}")
    return int(steps)


class ImplicitHeatStep:
    """One backward-Euler step ``(M + τL) v' = M v`` on the vertices ``free``, the other
    vertices held at their current values; ``M + τL`` restricted to ``free`` is factorized
    once (Cholesky) and reused by every call.

    Parameters
    ----------
    stiffness, mass : (n, n) sparse matrices ``L`` and ``M``.
    tau : float
        The step size τ > 0.
    free : (m,) int array, optional
        The vertices solved for (default all); the others keep their values.

    Raises
    ------
    HeatTimeError
        when τ is not finite and positive.
    """

    def __init__(self, stiffness, mass, tau: float, free=None):
        self.tau = _positive_time(tau)
        self.mass = mass
        n = mass.shape[0]
        system = (mass + self.tau * stiffness).tocsr()
        if free is None or len(free) == n:
            self.free, self._fixed, self._coupling = None, None, None
            self._fac = factorize(system.tocsc())
        else:
            self.free = np.asarray(free, dtype=np.int64)
            self._fixed = np.setdiff1d(np.arange(n), self.free)
            rows = system[self.free]
            self._coupling = rows[:, self._fixed]
            self._fac = factorize(rows[:, self.free])

    def __call__(self, v: np.ndarray) -> np.ndarray:
        """``v'`` from ``v`` ((n,) or (n, c)); rows outside ``free`` are copied from ``v``."""
        if self.free is None:
            return self._fac.solve(self.mass @ v)
        out = np.array(v, dtype=np.float64)
        rhs = (self.mass @ v)[self.free] - self._coupling @ v[self._fixed]
        out[self.free] = self._fac.solve(rhs)
        return out


class HeatSolver:
    """``f ↦ ((M + (t/s) L)⁻¹ M)^s f``, the backward-Euler heat flow of an
    :class:`~specgeo.operators.Operator` on its free vertices (zero at constrained ones),
    with the one factorization of ``M + (t/s) L`` kept for every right-hand side.

    Parameters
    ----------
    op : Operator or :class:`~specgeo.operators.free.FreeOperator`
    t : float
        The time t > 0.
    steps : int
        The number s of implicit steps of size t/s (default 1, as in Crane et al.'s heat
        method; see the module docstring for the error).
    lumped : bool
        Step with the operator's B (default) or, if true, with ``diag(B_ff·1)``, the row
        sums of B restricted to the free vertices (for an operator without constrained
        vertices, the vertex areas).

    Raises
    ------
    HeatTimeError
        for a non-positive or non-finite t.
    InputError
        for a non-integer or non-positive ``steps``.

    Example
    -------
    >>> solver = HeatSolver(cotan_laplacian(mesh), t=1e-3, steps=4)
    >>> F, G = solver(f), solver(g)                 # one factorization, two solves
    """

    def __init__(self, op, t: float, steps: int = 1, *, lumped: bool = False):
        self.operator = free_operator(op)
        self.t, self.steps = _positive_time(t), _steps(steps)
        A = self.operator
        M = sp.diags(np.asarray(A.B.sum(axis=1)).ravel()) if lumped else A.B
        self._step = ImplicitHeatStep(A.L, M, self.t / self.steps)

    def apply_free(self, u: np.ndarray) -> np.ndarray:
        """The flow of free-vertex values ``u`` ((m,) or (m, c)), unchecked: for inner loops
        (Sinkhorn iterations) that call it thousands of times."""
        for _ in range(self.steps):
            u = self._step(u)
        return u

    def __call__(self, f) -> np.ndarray:
        """``F(t)`` for (n,) or (n, c) functions ``f`` (entering through
        :meth:`~specgeo.operators.free.FreeOperator.gather`), zero at constrained vertices."""
        f = np.asarray(f, dtype=np.float64)
        A = self.operator
        return A.scatter(self.apply_free(A.gather(f)), f.shape, None)


def heat_solve(op, f, t: float, steps: int = 1, *, lumped: bool = False) -> np.ndarray:
    """One-shot :class:`HeatSolver`: ``HeatSolver(op, t, steps, lumped=lumped)(f)``.

    Parameters
    ----------
    op : Operator or FreeOperator
        The operator (L, B).
    f : array_like, shape (n,) or (n, c)
        The initial function(s).
    t : float
        The time t > 0, in squared mesh units.
    steps : int, default 1
        The number s of implicit steps of size t/s.
    lumped : bool, default False
        Step with ``diag(B_ff·1)`` instead of B (:class:`HeatSolver`).

    Returns
    -------
    numpy.ndarray
        ``((B + (t/s) L)⁻¹ B)^s f``, the shape of ``f`` (zero at constrained vertices).

    Raises
    ------
    HeatTimeError
        ``t`` not finite and positive.
    InputError
        ``steps`` not a positive integer.
    """
    return HeatSolver(op, t, steps, lumped=lumped)(f)


__all__ = ["HeatSolver", "ImplicitHeatStep", "heat_solve"]
