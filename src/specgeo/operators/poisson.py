"""Harmonic and Poisson solves ``Δf = g`` with Dirichlet values and Neumann fluxes.

With ``Δ = div ∇`` (so ``Δx² = 2``) and the stiffness ``L`` of an :class:`Operator`, the weak
form of ``Δf = g`` in Ω, ``f = f_D`` on the Dirichlet vertices, ``∂f/∂n = h`` (outward
normal derivative) on the rest of the boundary is::

    L f = −B g + N h,          (N h)_i = ∫_∂Ω h φ_i ds

and ``N h`` is assembled on boundary edges with ``h`` linear along each edge.  The matrix of
the free vertices is factorized once (Cholesky) and reused for any number of right-hand sides.
Without Dirichlet vertices the problem is determined up to a constant per connected
component: the right-hand side must integrate to zero there, and the solution returned has
zero mean (w.r.t. B) on each component.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components

from ..errors import OperatorError
from ..linalg import factorize
from ..mesh.core import Mesh
from .base import Operator


def boundary_load(mesh: Mesh, flux) -> np.ndarray:
    """``(N h)_i = ∫_∂Ω h φ_i ds`` for a flux ``h`` given per vertex (linear along each
    boundary edge) or per boundary edge (constant on it, in the order of
    ``mesh.boundary_edges``; use this where the flux jumps, e.g. at corners).

    Parameters
    ----------
    mesh : Mesh
        A triangle mesh with a boundary.
    flux : array_like, shape (n,) or (e,)
        The outward normal derivative h, per vertex or per boundary edge.

    Returns
    -------
    numpy.ndarray, shape (n,)
        The load ``N h`` (0 at interior vertices), in units of h times length.

    Raises
    ------
    OperatorError
        A flux with neither one value per vertex nor one per boundary edge.
    """
    h = np.asarray(flux, dtype=np.float64)
    e = mesh.boundary_edges
    ln = np.linalg.norm(mesh.vertices[e[:, 0]] - mesh.vertices[e[:, 1]], axis=1)
    if h.ndim and len(h) == mesh.n_vertices:
        ha, hb = h[e[:, 0]], h[e[:, 1]]
    elif h.ndim and len(h) == len(e):
        ha = hb = h
    else:
        raise OperatorError(f"neumann_flux must have one value per vertex ({mesh.n_vertices}) "
                            f"or per boundary edge ({len(e)}), got shape {h.shape}")
    ln = ln.reshape((-1,) + (1,) * (h.ndim - 1))
    out = np.zeros((mesh.n_vertices,) + h.shape[1:])
    np.add.at(out, e[:, 0], ln * (2 * ha + hb) / 6)
    np.add.at(out, e[:, 1], ln * (ha + 2 * hb) / 6)
    return out


class PoissonSolver:
    """Factorizes ``L`` on the non-Dirichlet vertices once; :meth:`solve` for many problems.

    Parameters
    ----------
    op : Operator (its ``constrained`` vertices are treated as Dirichlet vertices with value 0
        unless listed in ``dirichlet``).
    dirichlet : indices of vertices with prescribed values (``None``: only ``op.constrained``).
    mesh : needed only for Neumann fluxes (boundary edge lengths).

    Example
    -------
    >>> solver = PoissonSolver(op, dirichlet=mesh.boundary_vertices)
    >>> f = solver.solve(g=np.full(n, 4.0), dirichlet_values=exact[mesh.boundary_vertices])
    """

    def __init__(self, op: Operator, dirichlet=None, mesh: Mesh | None = None):
        self.op, self.mesh, n = op, mesh, op.n
        fixed = op.constrained.copy()
        if dirichlet is not None:
            d = np.asarray(dirichlet, dtype=np.int64).ravel()
            if d.size and (d.min() < 0 or d.max() >= n):
                raise OperatorError(f"Dirichlet vertex index out of range [0, {n})")
            fixed[d] = True
        self.dirichlet = np.flatnonzero(fixed)
        self.free = np.flatnonzero(~fixed)
        lff = op.stiffness[self.free][:, self.free]
        self._lfd = op.stiffness[self.free][:, self.dirichlet]
        # components of the free graph that touch no Dirichlet vertex: pin one vertex each
        reach = (abs(op.stiffness) + sp.identity(n)).tocsr()
        _, lab = connected_components(reach, directed=False)
        anchored = np.zeros(lab.max() + 1, bool)
        anchored[lab[self.dirichlet]] = True
        self._floating = [np.flatnonzero((lab == c) & ~fixed) for c in range(lab.max() + 1)
                          if not anchored[c] and np.any((lab == c) & ~fixed)]
        pins = np.array([c[0] for c in self._floating], dtype=np.int64)
        self._pin_local = np.searchsorted(self.free, pins)
        if len(pins):
            pinned = np.zeros(len(self.free))
            pinned[self._pin_local] = 1.0
            lff = lff + sp.diags(pinned) * max(1.0, abs(lff.diagonal()).max())
        self._fac = factorize(lff.tocsc(), spd=True)

    def solve(self, g=None, dirichlet_values=None, neumann_flux=None) -> np.ndarray:
        """Solve ``Δf = g`` (see module docstring); arrays may be (n,) or (n, c) for c problems.

        ``dirichlet_values`` has one row per Dirichlet vertex (in the order of
        ``self.dirichlet``, sorted) or one per vertex; ``neumann_flux`` one per vertex or
        per boundary edge (see :func:`boundary_load`).
        """
        n = self.op.n
        shapes = [np.shape(a)[1:] for a in (g, neumann_flux, dirichlet_values) if a is not None]
        tail = shapes[0] if shapes else ()
        rhs = np.zeros((n,) + tail)
        if g is not None:
            rhs -= self.op.mass @ np.broadcast_to(np.asarray(g, float), (n,) + tail)
        if neumann_flux is not None:
            if self.mesh is None:
                raise OperatorError("Neumann fluxes need the mesh: PoissonSolver(op, mesh=...)")
            rhs += boundary_load(self.mesh, neumann_flux)
        fd = np.zeros((len(self.dirichlet),) + tail)
        if dirichlet_values is not None:
            dv = np.asarray(dirichlet_values, float)
            fd = dv[self.dirichlet] if dv.ndim and len(dv) == n else np.broadcast_to(dv, fd.shape)
        b = rhs[self.free] - self._lfd @ fd
        for comp, pin in zip(self._floating, self._pin_local):
            local = np.searchsorted(self.free, comp)
            total = b[local].sum(axis=0)
            scale = np.abs(b[local]).sum(axis=0) + 1e-300
            if np.any(np.abs(total) > 1e-8 * scale):
                raise OperatorError(
                    "pure Neumann problem without a solution: the right-hand side must "
                    f"integrate to 0 on each component (got {np.max(np.abs(total)):.3g} on the "
                    f"component of vertex {comp[0]}); add Dirichlet vertices or fix g/h")
            b[pin] = 0.0
        f = np.zeros((n,) + tail)
        f[self.free] = self._fac.solve(b)
        f[self.dirichlet] = fd
        for comp in self._floating:  # zero B-mean on each floating component
            w = np.asarray(self.op.mass[comp][:, comp].sum(axis=1)).ravel()
            mean = (w @ f[comp]) / w.sum()
            f[comp] = f[comp] - mean
        return f


def solve_poisson(op: Operator, g=None, *, dirichlet=None, dirichlet_values=None,
                  neumann_flux=None, mesh: Mesh | None = None) -> np.ndarray:
    """One-shot :class:`PoissonSolver` solve of ``Δf = g`` (weak form
    ``L f = −B g + N h``); ``g = 0`` gives the harmonic extension.

    Parameters
    ----------
    op : Operator
        The operator (L, B); its constrained vertices are Dirichlet vertices with value 0
        unless listed in ``dirichlet``.
    g : array_like, shape (n,), optional
        The right-hand side; default 0.
    dirichlet : array_like of int, optional
        Vertices with prescribed values.
    dirichlet_values : array_like, optional
        Their values (one per ``dirichlet`` vertex); default 0.
    neumann_flux : array_like, optional
        Outward normal derivative on the other boundary vertices (:func:`boundary_load`).
    mesh : Mesh, optional
        Needed for ``neumann_flux`` (boundary edge lengths).

    Returns
    -------
    numpy.ndarray, shape (n,)
        f.  Without Dirichlet vertices f is determined up to a constant per component (see
        the module docstring for the one returned).

    Raises
    ------
    OperatorError
        A Dirichlet index out of range, a flux without ``mesh`` or of the wrong size, or a
        problem without Dirichlet vertices whose data do not integrate to zero on each
        component.
    """
    return PoissonSolver(op, dirichlet, mesh).solve(g, dirichlet_values, neumann_flux)
