"""Shape from eigenvalues *and* eigenfunctions: recovering the metric (edge lengths).

The cotangent operator with the consistent FEM mass is a function of the squared edge lengths
``s_e`` alone (an intrinsic metric).  Per face with squared lengths ``s_k`` opposite corner k,
area ``A`` (Heron) and ``cot θ_k = (s_i + s_j − s_k)/(4A)``::

    K_f = Σ_k ½ cot θ_k (e_i − e_j)(e_i − e_j)ᵀ,      M_f = A/12 (𝟙𝟙ᵀ + I)

Given eigenpairs ``L Φ = B Φ Λ`` with ``Φᵀ B Φ = I``:

* the **full** spectrum (k = n) determines the operator, ``B = Φ^{-T} Φ^{-1}`` and
  ``L = Φ^{-T} Λ Φ^{-1}``, and the metric in closed form, by two *linear* solves
  (:func:`metric_from_operator`): the face areas from the mass entries
  (``B_ij = Σ_{f∋ij} A_f/12``, ``B_ii = Σ_{f∋i} A_f/6``), then, with the areas known, the
  squared lengths from the cotangent weights, which are linear in them:
  ``−L_ij = Σ_{f∋ij} (s_i + s_j − s_ij)/(8 A_f)`` (with Heron's formula for the areas added,
  as this system alone can be singular — one null direction on a flat lattice sheet);
* a **truncated** set (k < n) is fitted by Gauss–Newton (:func:`metric_from_eigenpairs`,
  ``scipy.optimize.least_squares`` with the analytic sparse Jacobian) on the log squared
  lengths, residuals ``(L(s)Φ − B(s)ΦΛ)/(λ + λ₁)`` column-wise and ``ΦᵀB(s)Φ − I``, from a
  uniform metric of the right area (``A = 1/φ₀²`` for the constant mode φ₀).

This is the inverse problem of the EG 2022 tutorial "Inverse computational spectral geometry"
(Rodolà, Cosmo, Ovsjanikov, Rampini, Melzi, Marin) posed with the eigenfunctions known, in
contrast to isospectralization from eigenvalues alone (Cosmo, Panine, Rampini, Ovsjanikov,
Bronstein & Rodolà, "Isospectralization, or how to hear shape, style, and correspondence",
CVPR 2019; :func:`specgeo.inverse.isospectralize`).  Coordinates follow from the lengths up to
rigid motion where an embedding exists; the metric is what the spectrum determines.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from scipy.optimize import least_squares

from ..errors import ConvergenceError, InputError, SpectrumError
from ..mesh.core import Mesh


def face_edges(mesh: Mesh) -> np.ndarray:
    """(m, 3) index into ``mesh.edges`` of the edge opposite each corner of each face."""
    return mesh._edge_index[1].reshape(3, mesh.n_faces).T


def edge_lengths(mesh: Mesh) -> np.ndarray:
    """(E,) lengths of ``mesh.edges`` (from the embedding or the intrinsic ``face_lengths``)."""
    out = np.empty(len(mesh.edges))
    out[face_edges(mesh).ravel()] = np.sqrt(mesh.squared_edge_lengths.ravel())
    return out


def with_edge_lengths(mesh: Mesh, lengths) -> Mesh:
    """The mesh's connectivity with the intrinsic metric given by (E,) edge lengths."""
    lengths = np.asarray(lengths, dtype=np.float64)
    if lengths.shape != (len(mesh.edges),):
        raise InputError(f"need {len(mesh.edges)} edge lengths, got shape {lengths.shape}")
    return Mesh(mesh.vertices, mesh.faces, face_lengths=lengths[face_edges(mesh)])


def _check_connectivity(mesh: Mesh) -> None:
    if not isinstance(mesh, Mesh):
        raise TypeError(f"expected a Mesh (the connectivity), got {type(mesh).__name__}")
    if (mesh.edge_face_counts > 2).any():
        raise InputError("the connectivity has non-manifold edges")


def metric_from_operator(mesh: Mesh, stiffness, mass) -> np.ndarray:
    """Edge lengths (E,) whose cotangent stiffness and FEM mass are ``stiffness`` and ``mass``.

    Parameters
    ----------
    mesh : the connectivity (its own coordinates are not used).
    stiffness, mass : (n, n) matrices (sparse or dense) on that connectivity: the cotangent
        stiffness and the consistent FEM mass (a lumped mass has n entries for ~2n face
        areas and does not determine them).

    Returns
    -------
    (E,) lengths of ``mesh.edges``.

    Raises
    ------
    ValueError
        When the recovered areas or squared lengths are not positive (the matrices are not a
        cotangent/FEM pair of any metric on this connectivity).
    """
    _check_connectivity(mesh)
    L, B = sp.csr_matrix(stiffness), sp.csr_matrix(mass)
    n, m, edges, fe = mesh.n_vertices, mesh.n_faces, mesh.edges, face_edges(mesh)
    ne = len(edges)
    # areas: B_ij = Σ A_f / 12 over the faces of edge ij, B_ii = Σ A_f / 6 over those of i
    rows = np.concatenate([fe.ravel(), ne + mesh.faces.ravel()])
    cols = np.tile(np.repeat(np.arange(m), 3), 2)
    vals = np.concatenate([np.full(3 * m, 1 / 12), np.full(3 * m, 1 / 6)])
    system = sp.csr_matrix((vals, (rows, cols)), shape=(ne + n, m))
    rhs = np.concatenate([np.asarray(B[edges[:, 0], edges[:, 1]]).ravel(), B.diagonal()])
    normal = (system.T @ system).tocsc()
    area = spla.spsolve(normal, system.T @ rhs)
    if not (np.isfinite(area).all() and (area > 0).all()):
        raise InputError("the mass matrix gives non-positive face areas: not an FEM mass of "
                         "this connectivity")
    # squared lengths: −L_e = Σ_f (s_i + s_j − s_e) / (8 A_f), e opposite corner k of f
    r, c, v = [], [], []
    for k in range(3):
        i, j = (k + 1) % 3, (k + 2) % 3
        for col, sign in ((fe[:, i], 1.0), (fe[:, j], 1.0), (fe[:, k], -1.0)):
            r.append(fe[:, k])
            c.append(col)
            v.append(sign / (8.0 * area))
    cot_system = sp.csr_matrix((np.concatenate(v), (np.concatenate(r), np.concatenate(c))),
                               shape=(ne, ne))
    weights = -np.asarray(L[edges[:, 0], edges[:, 1]]).ravel()
    squared = _squared_lengths(cot_system, weights, fe, area)
    if not (np.isfinite(squared).all() and (squared > 0).all()):
        raise InputError("the stiffness matrix gives non-positive squared edge lengths: not a "
                         "cotangent matrix of this connectivity")
    return np.sqrt(squared)


def _squared_lengths(cot_system, weights, fe, area) -> np.ndarray:
    """Squared lengths solving the cotangent equations and Heron's ``16A_f² = 2(ab + bc + ca)
    − (a² + b² + c²)`` together (the cotangent system alone can be singular, e.g. one null
    direction on a flat lattice sheet): minimum-norm least squares, then Gauss–Newton."""
    scale = float(np.abs(weights).max()) or 1.0
    target = 16.0 * area**2
    m = len(area)

    def residual(x):
        a, b, c = x[fe].T
        heron = 2 * (a * b + b * c + c * a) - (a * a + b * b + c * c)
        return np.concatenate([(cot_system @ x - weights) / scale, (heron - target) / target])

    def jacobian(x):
        sq = x[fe]
        d = 2.0 * (sq.sum(axis=1, keepdims=True) - 2.0 * sq) / target[:, None]   # ∂/∂s_q
        heron = sp.csr_matrix((d.ravel(), (np.repeat(np.arange(m), 3), fe.ravel())),
                              shape=(m, cot_system.shape[1]))
        return sp.vstack([cot_system / scale, heron]).tocsr()

    start = spla.lsqr(cot_system, weights, atol=1e-14, btol=1e-14, iter_lim=20000)[0]
    fit = least_squares(residual, start, jac=jacobian, method="trf", tr_solver="lsmr",
                        xtol=1e-15, ftol=1e-15, gtol=1e-15, max_nfev=50)
    return fit.x


@dataclass
class MetricResult:
    """Edge lengths recovered from eigenpairs.

    Attributes
    ----------
    lengths : (E,) recovered lengths of ``mesh.edges``.
    k : the number of eigenpairs used.
    method : ``"closed form"`` (k = n) or ``"gauss-newton"``.
    cost : final ½‖residual‖² (0 for the closed form).
    iterations : Jacobian evaluations (0 for the closed form).
    """

    lengths: np.ndarray
    k: int
    method: str
    cost: float = 0.0
    iterations: int = 0


class _Residual:
    """Residuals and sparse Jacobian of the Gauss–Newton fit (module docstring), in the log
    squared edge lengths ``u``."""

    def __init__(self, mesh: Mesh, lam: np.ndarray, phi: np.ndarray, damping: float, u0):
        self.faces, self.fe = mesh.faces, face_edges(mesh)
        self.n, self.ne, self.k = mesh.n_vertices, len(mesh.edges), len(lam)
        self.lam, self.phi = lam, phi
        positive = lam[lam > 1e-12 * max(lam.max(), 1e-300)]
        self.scale = 1.0 / (lam + (positive.min() if len(positive) else 1.0))
        self.damping, self.u0 = damping, u0
        self.upper = np.triu_indices(self.k)
        self.pf = phi[self.faces]                                   # (m, 3, k)

    def _geometry(self, u):
        s = np.exp(u)[self.fe]
        a, b, c = s.T
        area = 0.25 * np.sqrt(np.maximum(2 * (a * b + b * c + c * a) - (a * a + b * b + c * c),
                                         1e-300))
        cot = (s.sum(axis=1, keepdims=True) - 2 * s) / (4 * area[:, None])
        return s, area, cot

    @staticmethod
    def _pairs(k):
        return (k + 1) % 3, (k + 2) % 3

    def _local(self, cot, area):
        """(m, 3, 3) face stiffness K_f and mass M_f."""
        K = np.zeros((len(area), 3, 3))
        for k in range(3):
            i, j = self._pairs(k)
            h = 0.5 * cot[:, k]
            K[:, i, i] += h
            K[:, j, j] += h
            K[:, i, j] -= h
            K[:, j, i] -= h
        M = area[:, None, None] * (np.ones((3, 3)) + np.eye(3))[None] / 12.0
        return K, M

    def __call__(self, u):
        s, area, cot = self._geometry(u)
        K, M = self._local(cot, area)
        KP = np.einsum("mab,mbk->mak", K, self.pf)
        MP = np.einsum("mab,mbk->mak", M, self.pf)
        r1 = np.zeros((self.n, self.k))
        np.add.at(r1, self.faces, (KP - MP * self.lam[None, None, :]) * self.scale)
        gram = np.einsum("mak,mal->kl", self.pf, MP) - np.eye(self.k)
        return np.concatenate([r1.ravel(), gram[self.upper],
                               self.damping * (u - self.u0)])

    def jacobian(self, u):
        s, area, cot = self._geometry(u)
        rows, cols, vals = [], [], []
        kk = np.arange(self.k)
        J_gram = np.zeros((len(self.upper[0]), self.ne))
        for q in range(3):                                          # derivative in s_q (·s_q)
            dcot = ((1.0 - 2.0 * (np.arange(3)[None, :] == q)) - cot * cot[:, q:q + 1]) \
                / (4.0 * area[:, None]) * s[:, q:q + 1]
            darea = 0.25 * cot[:, q] * s[:, q]
            dK, dM = self._local(dcot, darea)
            block = (np.einsum("mab,mbk->mak", dK, self.pf)
                     - np.einsum("mab,mbk->mak", dM, self.pf) * self.lam) * self.scale  # (m,3,k)
            r = (self.faces[:, :, None] * self.k + kk[None, None, :])
            rows.append(r.ravel())
            cols.append(np.broadcast_to(self.fe[:, q, None, None], r.shape).ravel())
            vals.append(block.ravel())
            dgram = np.einsum("mak,mab,mbl->mkl", self.pf, dM, self.pf)[:, self.upper[0],
                                                                      self.upper[1]]
            np.add.at(J_gram.T, self.fe[:, q], dgram)
        J1 = sp.csr_matrix((np.concatenate(vals), (np.concatenate(rows), np.concatenate(cols))),
                           shape=(self.n * self.k, self.ne))
        return sp.vstack([J1, sp.csr_matrix(J_gram),
                          self.damping * sp.identity(self.ne, format="csr")]).tocsr()


def metric_from_eigenpairs(mesh: Mesh, eigenvalues, eigenvectors, *, initial=None,
                           damping: float = 1e-6, max_nfev: int = 200) -> MetricResult:
    """Edge lengths from eigenvalues and B-orthonormal eigenvectors (module docstring).

    Parameters
    ----------
    mesh : the connectivity the eigenvectors live on (its coordinates are not used).
    eigenvalues : (k,) Neumann eigenvalues, ascending, ``λ₀ = 0`` included.
    eigenvectors : (n, k) eigenvectors, orthonormal in the unknown FEM mass.
    initial : (E,) starting edge lengths for k < n (default: all equal, with the total area
        ``1/φ₀²`` of the constant mode).
    damping : weight of ``‖log s − log s₀‖`` (Levenberg-style regularization towards the
        start; it decides the directions the k eigenpairs do not see).
    max_nfev : Gauss–Newton budget.

    Returns
    -------
    :class:`MetricResult`.

    Raises
    ------
    ValueError
        For mismatched shapes, unsorted or negative eigenvalues, or (k = n) eigenvectors that
        are not those of a cotangent/FEM pair on this connectivity.
    ConvergenceError
        When the Gauss–Newton fit fails.
    """
    _check_connectivity(mesh)
    lam = np.asarray(eigenvalues, dtype=np.float64)
    phi = np.asarray(eigenvectors, dtype=np.float64)
    n = mesh.n_vertices
    if lam.ndim != 1 or phi.shape != (n, len(lam)):
        raise InputError(f"need (k,) eigenvalues and ({n}, k) eigenvectors, got {lam.shape} "
                         f"and {phi.shape}")
    if not (np.isfinite(lam).all() and np.isfinite(phi).all()):
        raise InputError("eigenpairs must be finite")
    if np.any(np.diff(lam) < -1e-9 * max(1.0, np.abs(lam).max())) or lam[0] < -1e-8 * lam.max():
        raise SpectrumError("eigenvalues must be non-negative and ascending")
    k = len(lam)
    if k == n:
        inv = np.linalg.inv(phi)
        lengths = metric_from_operator(mesh, inv.T @ (lam[:, None] * inv), inv.T @ inv)
        return MetricResult(lengths, k, "closed form")
    if initial is None:
        area = 1.0 / np.mean(phi[:, 0]) ** 2
        side = np.sqrt(4.0 * area / (np.sqrt(3.0) * mesh.n_faces))
        initial = np.full(len(mesh.edges), side)
    initial = np.asarray(initial, dtype=np.float64)
    if initial.shape != (len(mesh.edges),) or not (initial > 0).all():
        raise InputError(f"initial must be {len(mesh.edges)} positive edge lengths")
    u0 = 2.0 * np.log(initial)
    problem = _Residual(mesh, lam, phi, damping, u0)
    fit = least_squares(problem, u0, jac=problem.jacobian, method="trf", tr_solver="lsmr",
                        max_nfev=max_nfev, xtol=1e-12, ftol=1e-12, gtol=1e-12)
    if not np.isfinite(fit.x).all():
        raise ConvergenceError("the Gauss–Newton metric fit diverged")
    return MetricResult(np.exp(0.5 * fit.x), k, "gauss-newton", float(fit.cost), int(fit.njev))
