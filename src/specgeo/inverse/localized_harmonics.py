"""Localized manifold harmonics (Melzi, Rodolà, Castellani, Bronstein 2018).

A basis Ψ (n×k) concentrated on a region R (membership u ∈ [0, 1]) and orthogonal to a
given global basis Φ::

    min_Ψ  tr(Ψᵀ L Ψ) + μ tr(Ψᵀ V Ψ)    s.t.  Ψᵀ B Ψ = I,  Φᵀ B Ψ = 0,

with the lumped potential ``V = diag(B·1 ⊙ (1 − u))``: the Hamiltonian ``H = L + μV`` of
:mod:`specgeo.operators.hamiltonian` with a step potential outside R.  (Melzi et al. weigh
the orthogonality by a penalty μ_⊥; this is its μ_⊥ → ∞ limit, exact orthogonality.)

The constrained minimizers are the lowest eigenvectors of ``(A, B)`` with
``A = ΠᵀHΠ + c·BΦΦᵀB`` and ``Π = I − ΦΦᵀB``: Π removes span(Φ), and the rank-k term gives
the Φ directions the eigenvalue c, chosen far above the spectrum kept.  Densely for small
problems; otherwise shift-invert Lanczos (ARPACK), solving ``A − σB = (H − σB) + UCUᵀ``
(U = [BΦ, HΦ]) with one sparse Cholesky factorization and the Woodbury identity.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from ..errors import InputError
from ..linalg import factorize, single_blas_thread
from ..operators.base import Operator
from ..spectrum import Basis, fix_signs
from ..spectrum.eigen import DENSE_LIMIT, default_shift

METHODS = ("auto", "dense", "arpack")


def _membership(region, n: int) -> np.ndarray:
    u = np.asarray(region, dtype=np.float64).ravel()
    if u.shape != (n,) or not np.isfinite(u).all() or (u < 0).any() or (u > 1).any():
        raise InputError(f"region must be (n,) = ({n},) with values in [0, 1] "
                         "(a boolean mask or a membership)")
    return u


def localized_harmonics(op: Operator, region, k: int, basis=None, *, strength=None,
                        method: str = "auto") -> Basis:
    """The first ``k`` localized manifold harmonics of ``op`` on ``region`` (module docstring).

    Parameters
    ----------
    op : the full shape's operator (L, B); constrained vertices stay zero.
    region : (n,) bool mask or membership in [0, 1] (1 inside the region).
    basis : a :class:`~specgeo.spectrum.Basis` or (n, k_g) B-orthonormal array Φ to be
        orthogonal to, or None (then these are the Hamiltonian's eigenvectors).
    strength : μ; default ``100 · 4πk / A_R`` (A_R = ∫u), a hundred times the Weyl
        estimate of the k-th eigenvalue of the region, so the energy outside is ~1 %.
    method : ``"auto"`` (dense up to 1500 free vertices), ``"dense"``, ``"arpack"``.

    Returns
    -------
    Basis with ``info["strength"]``, ``info["orthogonality"]`` = max |ΦᵀBΨ| and
    ``info["outside"]`` = per-function energy ``Σ b(1−u)ψ²`` off the region.
    """
    if method not in METHODS:
        raise InputError(f"method must be one of {METHODS}, got {method!r}")
    n = op.n
    u = _membership(region, n)
    free = op.free
    L, B = op.restricted()
    b = np.asarray(B.sum(axis=1)).ravel()
    area = float(b @ u[free])
    if area <= 0:
        raise InputError("the region is empty (no free vertex with positive membership)")
    phi = np.zeros((len(free), 0)) if basis is None else \
        np.asarray(getattr(basis, "eigenvectors", basis), dtype=np.float64)
    if basis is not None:
        if phi.ndim != 2 or phi.shape[0] != n:
            raise InputError(f"basis must have {n} rows, got shape {phi.shape}")
        phi = phi[free]
    if not 1 <= k <= len(free) - phi.shape[1] - 2:
        raise InputError(f"k must be in [1, {len(free) - phi.shape[1] - 2}], got {k}")
    mu = 100 * 4 * np.pi * k / area if strength is None else float(strength)
    if not (np.isfinite(mu) and mu > 0):
        raise InputError(f"strength must be positive, got {strength}")
    H = (L + sp.diags(mu * b * (1 - u[free]))).tocsr()
    X, Y = B @ phi, H @ phi
    G = phi.T @ Y
    c = 10 * (mu + float(np.abs(np.diag(G)).max(initial=0.0)))  # far above λ_k < μ
    if method == "auto":
        method = "dense" if len(free) <= DENSE_LIMIT else "arpack"
    with single_blas_thread():  # measured: 2 spinning threads are 30× slower
        if method == "dense":
            P = np.eye(len(free)) - phi @ X.T
            A = P.T @ H.toarray() @ P + c * X @ X.T
            vals, vecs = sla.eigh(0.5 * (A + A.T), B.toarray(), subset_by_index=(0, k - 1))
        else:
            vals, vecs = _arpack(H, B, X, Y, G, c, k)
    fix_signs(vecs, out=vecs)
    full = np.zeros((n, k))
    full[free] = vecs
    info = dict(method=method, strength=mu, region_area=area,
                orthogonality=float(np.abs(X.T @ vecs).max(initial=0.0)),
                outside=(b * (1 - u[free])) @ vecs**2)
    return Basis(vals, full, op.mass, info)


def _arpack(H, B, X, Y, G, c, k):
    """Lowest k eigenpairs of (A, B), A = H − XYᵀ − YXᵀ + X(G + cI)Xᵀ, by shift-invert."""
    n, kg = X.shape
    sigma = default_shift(B)
    fac = factorize((H - sigma * B).tocsc())
    U = np.hstack([X, Y])
    C = np.block([[G + c * np.eye(kg), -np.eye(kg)], [-np.eye(kg), np.zeros((kg, kg))]])
    minv_u = fac.solve(U) if kg else U
    if kg:
        cinv = np.block([[np.zeros((kg, kg)), -np.eye(kg)], [-np.eye(kg), -(G + c * np.eye(kg))]])
        small = np.linalg.inv(cinv + U.T @ minv_u)

    def solve(x):
        y = fac.solve(x)
        return y - minv_u @ (small @ (U.T @ y)) if kg else y

    def matvec(x):
        return H @ x + U @ (C @ (U.T @ x))

    A = spla.LinearOperator((n, n), matvec=matvec, dtype=np.float64)
    Ainv = spla.LinearOperator((n, n), matvec=solve, dtype=np.float64)
    vals, vecs = spla.eigsh(A, k=k, M=B, sigma=sigma, which="LM", OPinv=Ainv)
    order = np.argsort(vals)
    return vals[order], vecs[:, order]
