"""Differentiable Laplace–Beltrami eigenvalues (PyTorch): λ(X) as a function of positions.

:class:`SpectralProblem` fixes a triangulation, a mass kind and a boundary condition and
assembles, in torch, the cotangent stiffness and the mass of :mod:`specgeo.operators` as
triplet values ``(rows, cols, values)`` that depend differentiably on the vertex
positions X (n×2 or n×3) and, optionally, on a potential v (the Hamiltonian
``L + B_v`` of :mod:`specgeo.operators.hamiltonian`, Rampini et al. 2019).
:meth:`SpectralProblem.eigenvalues` returns the first k eigenvalues of ``Lφ = λBφ`` on
the free vertices by one of two routes:

* ``"dense"`` — ``B = CCᵀ`` (Cholesky), ``eigvalsh(C⁻¹LC⁻ᵀ)`` with torch's autograd;
  O(n³), for small meshes and as an independent check;
* ``"sparse"`` — :func:`specgeo.eigenbasis` in the forward pass and the analytic
  eigenvalue derivative in the backward pass (Hellmann–Feynman; references §10)::

      ∂λ_i = φ_iᵀ (∂L − λ_i ∂B) φ_i        (φ_i B-normalized)

  i.e. ``∂λ_i/∂L_rc = φ_i[r]φ_i[c]`` and ``∂λ_i/∂B_rc = −λ_i φ_i[r]φ_i[c]`` per triplet.

A repeated eigenvalue is not differentiable, only symmetric functions of its cluster are
(the sum, the mean).  The sparse route replaces the incoming gradient by its mean over
each cluster (|λ_i − λ_j| ≤ ``cluster_tol``·λ_j): the result is the derivative of the
loss with every cluster's eigenvalues tied to their mean — independent of the arbitrary
eigenvectors chosen inside the cluster, and exact for the cluster sums.  The dense route
returns torch's ``V diag(g) Vᵀ``, finite but basis-dependent inside a cluster.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
import torch

from ..errors import InputError
from ..linalg import single_blas_thread
from ..mesh.core import Mesh
from ..operators.base import Operator
from ..spectrum import eigenbasis

MASSES = ("fem", "lumped")
METHODS = ("auto", "dense", "sparse")
DENSE_LIMIT = 200  # free vertices; above, the sparse route is faster (measured: equal at 170)


def _pairs(faces: np.ndarray, same: bool) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """Corner pairs (a, b) of every face, a == b or a != b: rows, cols and corner indices."""
    a, b = np.meshgrid(np.arange(3), np.arange(3), indexing="ij")
    keep = (a == b) if same else (a != b)
    a, b = a[keep], b[keep]
    return faces[:, a].ravel(), faces[:, b].ravel(), np.stack([a, b])


class SpectralProblem:
    """Fixed connectivity + mass kind + boundary condition → differentiable spectra.

    Parameters
    ----------
    faces : (m, 3) int, or a :class:`~specgeo.mesh.Mesh` (its faces and vertex count).
    n_vertices : required when ``faces`` is an array.
    mass : ``"fem"`` (consistent) or ``"lumped"`` (barycentric).
    constrained : (n,) bool, vertices held at zero (Dirichlet); see :meth:`dirichlet`.
    """

    def __init__(self, faces, n_vertices: int | None = None, *, mass: str = "fem",
                 constrained=None):
        if isinstance(faces, Mesh):
            n_vertices, faces = faces.n_vertices, faces.faces
        f = np.array(faces, dtype=np.int64)  # a writable copy (torch indexes with it)
        if n_vertices is None:
            raise InputError("n_vertices is required when faces is an array")
        if (f.ndim != 2 or f.shape[1] != 3 or f.min(initial=0) < 0
                or f.max(initial=0) >= n_vertices):
            raise InputError(f"faces must be (m, 3) indices in [0, {n_vertices})")
        if mass not in MASSES:
            raise InputError(f"mass must be one of {MASSES}, got {mass!r}")
        self.faces, self.n, self.mass = f, int(n_vertices), mass
        c = np.zeros(self.n, bool) if constrained is None else np.asarray(constrained, bool)
        if c.shape != (self.n,):
            raise InputError(f"constrained must be a boolean array of shape ({self.n},)")
        referenced = np.zeros(self.n, bool)
        referenced[f.ravel()] = True
        self.constrained = c | ~referenced
        self.free = np.flatnonzero(~self.constrained)
        index = -np.ones(self.n, dtype=np.int64)
        index[self.free] = np.arange(len(self.free))
        # stiffness triplets: the half-edge opposite corner k joins corners k+1, k+2; its
        # weight cot_k/2 enters −w at (i,j), (j,i) and +w at (i,i), (j,j): L·1 = 0 exactly
        i = np.concatenate([f[:, 1], f[:, 2], f[:, 0]])
        j = np.concatenate([f[:, 2], f[:, 0], f[:, 1]])
        self._stiff = self._keep(index, np.concatenate([i, j, i, j]), np.concatenate([j, i, i, j]))
        self._same = _pairs(f, True)
        self._other = _pairs(f, False)
        self._mass_diag = self._keep(index, *self._same[:2])
        self._mass_off = self._keep(index, *self._other[:2])
        if mass == "lumped":  # diagonal mass: no off-diagonal triplets
            self._mass_off = (np.zeros_like(self._mass_off[0]), self._mass_off[1][:0],
                              self._mass_off[2][:0])

    @staticmethod
    def _keep(index, rows, cols):
        """(mask of triplets between free vertices, their free-block rows, cols)."""
        ok = (index[rows] >= 0) & (index[cols] >= 0)
        return ok, index[rows[ok]], index[cols[ok]]

    @classmethod
    def dirichlet(cls, mesh: Mesh, mass: str = "fem") -> SpectralProblem:
        """Boundary vertices of ``mesh`` held at zero."""
        c = np.zeros(mesh.n_vertices, bool)
        c[mesh.boundary_vertices] = True
        if not c.any():
            raise InputError("Dirichlet condition on a closed mesh (no boundary vertices)")
        return cls(mesh, mass=mass, constrained=c)

    @property
    def n_free(self) -> int:
        return len(self.free)

    # ------------------------------------------------------------------ assembly
    def _geometry(self, X: torch.Tensor):
        if X.ndim != 2 or X.shape != (self.n, X.shape[1]) or X.shape[1] not in (2, 3):
            raise InputError(f"positions must be a ({self.n}, 2|3) tensor, got {tuple(X.shape)}")
        v = X[self.faces]  # (m, 3, d)
        e = torch.stack([v[:, 2] - v[:, 1], v[:, 0] - v[:, 2], v[:, 1] - v[:, 0]], dim=1)
        sq = (e * e).sum(-1)  # (m, 3) squared length opposite each corner
        a, b, c = sq.unbind(1)
        s = 2 * (a * b + b * c + c * a) - (a * a + b * b + c * c)  # 16 A²
        area = 0.25 * torch.sqrt(torch.clamp(s, min=1e-300))
        cot = torch.stack([b + c - a, c + a - b, a + b - c], dim=1) / (4 * area[:, None])
        return area, cot

    def triplets(self, X: torch.Tensor, potential: torch.Tensor | None = None):
        """(L rows, L cols, L values, B rows, B cols, B values) of the free block, torch,
        differentiable in X and ``potential``; duplicates sum (COO convention)."""
        area, cot = self._geometry(X)
        w = 0.5 * torch.cat([cot[:, 0], cot[:, 1], cot[:, 2]])
        lv = torch.cat([-w, -w, w, w])[torch.from_numpy(self._stiff[0])]
        m = len(self.faces)
        if self.mass == "fem":
            diag = (area / 6).repeat_interleave(3)
            off = (area / 12).repeat_interleave(6)
        else:
            diag, off = (area / 3).repeat_interleave(3), area.new_zeros(6 * m)
        if potential is not None:
            d, o = self._potential_mass(area, potential)
            lv = torch.cat([lv, d[torch.from_numpy(self._mass_diag[0])],
                            o[torch.from_numpy(self._mass_off[0])]])
        bv = torch.cat([diag[torch.from_numpy(self._mass_diag[0])],
                        off[torch.from_numpy(self._mass_off[0])]])
        rb = np.concatenate([self._mass_diag[1], self._mass_off[1]])
        cb = np.concatenate([self._mass_diag[2], self._mass_off[2]])
        rl, cl = self._stiff[1], self._stiff[2]
        if potential is not None:
            rl, cl = np.concatenate([rl, rb]), np.concatenate([cl, cb])
        return rl, cl, lv, rb, cb, bv

    def _potential_mass(self, area, v):
        """Per-face-corner-pair values of ``B_v`` (see operators.hamiltonian): consistent
        ``∫ v φ_a φ_b`` for fem, ``diag(b·v)`` for lumped."""
        if v.shape != (self.n,):
            raise InputError(f"potential must have shape ({self.n},), got {tuple(v.shape)}")
        vf = v[self.faces]  # (m, 3)
        total = vf.sum(1, keepdim=True)
        if self.mass == "lumped":
            return (area[:, None] / 3 * vf).reshape(-1), area.new_zeros(6 * len(area))
        a, b = (torch.from_numpy(x) for x in self._other[2])
        va, vb = vf[:, a], vf[:, b]
        diag = area[:, None] * (vf / 10 + (total - vf) / 30)
        off = area[:, None] * ((va + vb) / 30 + (total - va - vb) / 60)
        return diag.reshape(-1), off.reshape(-1)

    def matrices(self, X: torch.Tensor, potential: torch.Tensor | None = None):
        """Dense (L, B) free blocks as torch tensors (for small problems and tests)."""
        rl, cl, lv, rb, cb, bv = self.triplets(X, potential)
        nf = self.n_free
        L = lv.new_zeros(nf, nf).index_put((torch.from_numpy(rl), torch.from_numpy(cl)), lv,
                                           accumulate=True)
        B = bv.new_zeros(nf, nf).index_put((torch.from_numpy(rb), torch.from_numpy(cb)), bv,
                                           accumulate=True)
        return L, B

    def operator(self, X, potential=None) -> Operator:
        """The free block as a numpy :class:`~specgeo.operators.Operator` (no gradient)."""
        rl, cl, lv, rb, cb, bv = self.triplets(
            torch.tensor(np.asarray(X, dtype=np.float64)),  # a copy: X may be read-only
            None if potential is None else torch.tensor(np.asarray(potential, dtype=np.float64)))
        return _operator(rl, cl, lv.detach().numpy(), rb, cb, bv.detach().numpy(), self.n_free,
                         self.mass)

    # --------------------------------------------------------------- eigenvalues
    def eigenvalues(self, X: torch.Tensor, k: int, *, potential: torch.Tensor | None = None,
                    method: str = "auto", cluster_tol: float = 1e-8) -> torch.Tensor:
        """The first ``k`` eigenvalues (ascending, with multiplicity) as a differentiable
        torch tensor; ``method``: ``"auto"`` (dense up to 200 free vertices), ``"dense"``,
        ``"sparse"`` (see the module docstring)."""
        if method not in METHODS:
            raise InputError(f"method must be one of {METHODS}, got {method!r}")
        if not 1 <= k <= self.n_free - 2:
            raise InputError(f"k must be in [1, {self.n_free - 2}], got {k}")
        if method == "auto":
            method = "dense" if self.n_free <= DENSE_LIMIT else "sparse"
        if method == "dense":
            L, B = self.matrices(X, potential)
            C = torch.linalg.cholesky(B)
            M = torch.linalg.solve_triangular(C, L, upper=False)
            M = torch.linalg.solve_triangular(C, M.T, upper=False)
            return torch.linalg.eigvalsh(0.5 * (M + M.T))[:k]
        rl, cl, lv, rb, cb, bv = self.triplets(X, potential)
        return _SparseEigenvalues.apply(lv, bv, (rl, cl, rb, cb, self.n_free, self.mass), k,
                                        float(cluster_tol))


def _operator(rl, cl, lv, rb, cb, bv, n, mass) -> Operator:
    L = sp.coo_matrix((lv, (rl, cl)), shape=(n, n)).tocsr()
    B = sp.coo_matrix((bv, (rb, cb)), shape=(n, n)).tocsr()
    return Operator(L, B, "cotan", mass)


def cluster_mean(g: np.ndarray, lam: np.ndarray, tol: float) -> np.ndarray:
    """Replace ``g`` by its mean over each cluster of (ascending) eigenvalues that are within
    ``tol`` relative of their neighbour (the derivative of cluster-tied eigenvalues).

    Parameters
    ----------
    g : (k, ...) ndarray
        One row per eigenvalue (e.g. a gradient).
    lam : (k,) ndarray
        Ascending eigenvalues.
    tol : float
        Relative gap below which neighbours belong to one cluster.

    Returns
    -------
    ndarray
        The shape of ``g``.
    """
    scale = np.maximum(np.abs(lam[1:]), np.abs(lam[:-1]))
    new = np.concatenate([[True], np.abs(np.diff(lam)) > tol * np.where(scale > 0, scale, 1)])
    label = np.cumsum(new) - 1
    sums = np.bincount(label, weights=g)
    return (sums / np.bincount(label))[label]


class _SparseEigenvalues(torch.autograd.Function):
    """Forward: specgeo.eigenbasis; backward: ∂λ_i = φ_iᵀ(∂L − λ_i ∂B)φ_i per triplet."""

    @staticmethod
    def forward(ctx, lv, bv, pattern, k, cluster_tol):
        rl, cl, rb, cb, n, mass = pattern
        op = _operator(rl, cl, lv.detach().numpy(), rb, cb, bv.detach().numpy(), n, mass)
        with single_blas_thread():  # small dense solves: threads only spin
            basis = eigenbasis(op, k)
        ctx.pattern, ctx.tol = pattern, cluster_tol
        ctx.lam, ctx.phi = basis.eigenvalues, basis.eigenvectors
        return torch.from_numpy(basis.eigenvalues.copy()).to(lv.dtype)

    @staticmethod
    def backward(ctx, grad):
        rl, cl, rb, cb, _, _ = ctx.pattern
        g = cluster_mean(grad.detach().numpy().astype(np.float64), ctx.lam, ctx.tol)
        phi = ctx.phi
        gl = np.einsum("tk,tk,k->t", phi[rl], phi[cl], g)
        gb = -np.einsum("tk,tk,k->t", phi[rb], phi[cb], g * ctx.lam)
        return torch.from_numpy(gl), torch.from_numpy(gb), None, None, None
