"""The free-vertex operator ``L̃ = B⁻¹L``: an :class:`~specgeo.operators.Operator` restricted to
its unconstrained vertices, the one restriction shared by every spectrum-free evaluator
(:mod:`specgeo.kernels`) and by the heat solver (:mod:`specgeo.kernels.heat_solver`).

Functions enter through :meth:`FreeOperator.gather` (the B-orthogonal projection onto
functions vanishing at the constrained vertices) and leave through
:meth:`FreeOperator.scatter` (zero at the constrained vertices).
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from ..linalg import Factorization, factorize
from .base import Operator


class FreeOperator:
    """``L̃ = B⁻¹L`` on the free vertices of an :class:`Operator`, with the mass solve prepared
    once (a division for a diagonal mass; otherwise one Cholesky factorization, made on the
    first mass solve, so that a caller who never solves with B, such as the backward-Euler
    heat solver, does not pay for it).

    Shared by the spectrum-free evaluators.  A full function ``f`` enters as the B-orthogonal
    projection ``u`` onto functions vanishing at the constrained vertices,
    ``B_ff u = (B f)_f`` — so a result agrees with the truncated evaluator
    ``Φ g(Λ) Φᵀ B f`` with a complete basis; for a function that is already zero there (or a
    diagonal mass) ``u`` is just ``f`` on the free vertices.

    Parameters
    ----------
    op : Operator
        The operator (L, B) and its constrained vertices.

    Raises
    ------
    TypeError
        ``op`` is not an Operator.
    ValueError
        No free vertex, non-finite entries, or a diagonal mass with a non-positive entry.
    """

    def __init__(self, op: Operator):
        if not isinstance(op, Operator):
            raise TypeError(f"expected an Operator, got {type(op).__name__}")
        self.op = op
        self.free = op.free
        if len(self.free) == 0:
            raise ValueError("the operator has no free vertex")
        L, B = op.restricted()
        if not (np.isfinite(L.data).all() and np.isfinite(B.data).all()):
            raise ValueError("operator has non-finite entries")
        self.L, self.B = sp.csr_matrix(L), sp.csr_matrix(B)
        self.constrained = len(self.free) < op.n
        if op.mass_is_diagonal:
            d = self.B.diagonal()
            if not (d > 0).all():
                raise ValueError("the mass matrix has non-positive diagonal entries on free "
                                 "vertices")
            self._inv_mass = 1.0 / d
        else:
            self._inv_mass = None
        self._fac: Factorization | None = None

    @property
    def n(self) -> int:
        return self.op.n

    @property
    def size(self) -> int:
        """The number of free vertices."""
        return len(self.free)

    def solve_mass(self, x: np.ndarray) -> np.ndarray:
        """``B⁻¹ x`` (free vertices; (m,) or (m, c))."""
        if self._inv_mass is None:
            if self._fac is None:
                self._fac = factorize(self.B.tocsc())
            return self._fac.solve(x)
        return x * (self._inv_mass if x.ndim == 1 else self._inv_mass[:, None])

    def apply(self, x: np.ndarray) -> np.ndarray:
        """``L̃ x = B⁻¹ L x`` (free vertices)."""
        return self.solve_mass(self.L @ x)

    def inner(self, x: np.ndarray, y: np.ndarray) -> np.ndarray:
        """Column-wise B-inner products ``xᵀ B y`` of (m, c) arrays → (c,)."""
        return np.einsum("ic,ic->c", x, self.B @ y)

    def gather(self, f) -> np.ndarray:
        """The free part ``u`` (m, c) of (n,) or (n, c) functions (see the class docstring)."""
        f = np.asarray(f, dtype=np.float64)
        if f.ndim not in (1, 2) or f.shape[0] != self.n:
            raise ValueError(f"f must be (n,) or (n, c) with n = {self.n}, got {f.shape}")
        if not np.isfinite(f).all():
            raise ValueError("f has non-finite values")
        f2 = f.reshape(self.n, -1)
        u = f2[self.free]
        if self.constrained and self._inv_mass is None:
            fixed = np.flatnonzero(self.op.constrained)
            coupling = self.op.mass[self.free][:, fixed] @ f2[fixed]
            if np.any(coupling):
                u = u + self.solve_mass(coupling)
        return u

    def scatter(self, y: np.ndarray, f_shape: tuple, bank: int | None) -> np.ndarray:
        """Free-vertex results ``y`` (m, c[, q]) as full arrays shaped like ``f`` (plus the
        bank axis), zero at constrained vertices."""
        tail = tuple(f_shape[1:]) + (() if bank is None else (bank,))
        out = np.zeros((self.n,) + tail, dtype=y.dtype)
        out[self.free] = y.reshape((self.size,) + tail)
        return out


def free_operator(op) -> FreeOperator:
    """``op`` itself when it already is a :class:`FreeOperator`, else ``FreeOperator(op)``
    (the evaluators accept either, so a caller can prepare the mass solve once).

    Parameters
    ----------
    op : Operator or FreeOperator
        The operator.

    Returns
    -------
    FreeOperator
        The prepared free-vertex operator.
    """
    return op if isinstance(op, FreeOperator) else FreeOperator(op)


__all__ = ["FreeOperator", "free_operator"]
