"""Sparse solves shared by the distances: ``L`` grounded on closed components (with its
Green's function) and unit-mass Diracs ``δ_p = B⁻¹ e_p``.

On a connected component with no constrained vertex (a closed or Neumann surface) ``L`` has
the constants in its kernel: ``L x = b`` is solvable iff ``b`` sums to 0 there, and the
solution is unique up to a constant.  Fixing ``x = 0`` at one vertex of each such *floating*
component and deleting its row and column leaves a symmetric positive definite matrix,
factorized once (Cholesky, :func:`specgeo.linalg.factorize`); no penalty or shift is added.

The Green's function ``G = Σ_{λ_i > 0} λ_i⁻¹ φ_i φ_iᵀ`` (B-orthonormal eigenpairs of
``L φ = λ B φ``) is ``G = P L⁺ Pᵀ`` where ``P f = f − 1_c (1_cᵀ B f) / |c|`` removes the
B-mean on each floating component c: ``L G = I − B 1 1ᵀ / A`` and ``1ᵀ B G = 0``.  On a
component touching constrained (Dirichlet) vertices ``G = L_ff⁻¹`` there.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components

from ..errors import OperatorError
from ..linalg import factorize, restrict_ordering
from ..operators.base import Operator

#: right-hand sides whose sum on a floating component exceeds this fraction of their
#: absolute sum are rejected as incompatible
COMPATIBILITY_RTOL = 1e-8


class GroundedLaplacian:
    """``L`` of an :class:`Operator` factorized with one pinned vertex per floating
    component; :meth:`solve` for compatible right-hand sides, :meth:`green` for ``G b``.

    Attributes
    ----------
    labels : (n,) int     connected component of each vertex (−1 on constrained vertices)
    floating : (c,) int   labels of the components without constrained vertices
    pins : (c,) int       the vertex fixed to 0 on each of them (its lowest index)

    ``backend`` and ``solves`` choose the Cholesky backend (:func:`specgeo.linalg.factorize`);
    ``ordering``, a fill-reducing permutation of all n vertices (e.g. computed once for
    another matrix of the same pattern), is restricted to the factorized vertices and used
    where the backend takes one.
    """

    def __init__(self, op: Operator, backend: str = "auto", solves: str = "many",
                 ordering=None):
        n = op.n
        graph = abs(op.stiffness).tocsr()
        graph.eliminate_zeros()
        _, lab = connected_components(graph + sp.identity(n, format="csr"), directed=False)
        anchored = np.zeros(lab.max() + 1, bool)
        anchored[lab[op.constrained]] = True
        self.labels = np.where(op.constrained, -1, lab)
        free = np.flatnonzero(~op.constrained)
        self.floating = np.setdiff1d(np.unique(lab[free]), np.flatnonzero(anchored))
        on = free[np.isin(lab[free], self.floating)]
        row = np.searchsorted(self.floating, lab[on])
        #: (c, n) indicator of the floating components
        self._S = sp.csr_matrix((np.ones(len(on)), (row, on)), shape=(len(self.floating), n))
        self.pins = np.array([on[row == j].min() for j in range(len(self.floating))],
                             dtype=np.int64)
        keep = ~op.constrained
        keep[self.pins] = False
        self._keep = np.flatnonzero(keep)
        self._fac = factorize(op.stiffness[self._keep][:, self._keep].tocsc(), spd=True,
                              backend=backend, solves=solves,
                              ordering=None if ordering is None else
                              restrict_ordering(ordering, self._keep))
        self._w = np.asarray(op.mass.sum(axis=1)).ravel()          # B·1
        self._area = self._S @ self._w                              # mass per component

    def solve(self, b) -> np.ndarray:
        """The solution of ``L x = b`` with ``x = 0`` at the pins and constrained vertices;
        ``b`` (n,) or (n, k) must sum to 0 on every floating component."""
        b = np.asarray(b, dtype=np.float64)
        sums, scale = self._S @ b, self._S @ np.abs(b)
        if np.any(np.abs(sums) > COMPATIBILITY_RTOL * scale + 1e-300):
            raise OperatorError("L x = b has no solution: b must sum to 0 on each closed "
                                f"component (largest sum {np.abs(sums).max():.3g})")
        x = np.zeros_like(b)
        x[self._keep] = self._fac.solve(b[self._keep])
        return x

    def green(self, b) -> np.ndarray:
        """``G b = P L⁺ Pᵀ b`` (see module docstring) for (n,) or (n, k) ``b``."""
        b = np.asarray(b, dtype=np.float64)
        w = self._w.reshape((-1,) + (1,) * (b.ndim - 1))
        area = self._area.reshape((-1,) + (1,) * (b.ndim - 1))
        b = b - w * (self._S.T @ ((self._S @ b) / area))             # Pᵀ b
        b[self.labels < 0] = 0.0
        x = self.solve(b)
        return x - self._S.T @ ((self._S @ (w * x)) / area)          # P x


def dirac_solver(op: Operator):
    """``points ↦ (n, len(points))`` columns ``δ_p = B⁻¹ e_p``: the unit-mass Dirac at p, as
    a function (``∫ δ_p dB = 1``); 0 at constrained vertices, where functions vanish."""
    free, n = op.free, op.n
    _, b = op.restricted()
    if op.mass_is_diagonal:
        inv = 1.0 / b.diagonal()
        solve = lambda r: r * inv[:, None]  # noqa: E731
    else:
        solve = factorize(sp.csc_matrix(b), spd=True).solve
    index = np.full(n, -1)
    index[free] = np.arange(len(free))

    def dirac(points) -> np.ndarray:
        points = np.asarray(points)
        on = index[points] >= 0
        rhs = np.zeros((len(free), len(points)))
        rhs[index[points[on]], np.flatnonzero(on)] = 1.0
        out = np.zeros((n, len(points)))
        out[free] = solve(rhs)
        return out
    return dirac
