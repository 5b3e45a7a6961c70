"""Spectrum-free filtering by Krylov projection: ``g(L̃) f ≈ ‖f‖_B V_m g(T_m) e₁``
([Patanè] §5.5.1 and Table 2; Saad 1992; Gallopoulos & Saad 1992).

Lanczos in the B-inner product builds a B-orthonormal basis ``V_m`` of
``span{f, L̃f, …, L̃^{m−1}f}`` — ``L̃ = B⁻¹L`` is self-adjoint for ``⟨x, y⟩_B = xᵀBy``, so
the projected matrix ``T_m = V_mᵀ L V_m`` is symmetric tridiagonal — and
``g(T_m)`` is evaluated through the eigendecomposition of the small ``T_m`` (all the
filters of a bank, all times of a heat bank, from the same space).  Each step costs one
product with ``L`` and one mass solve (a division for a diagonal mass, a solve with the one
Cholesky factor of a consistent mass); the basis is fully re-orthogonalized (twice,
classical Gram–Schmidt), so m stays small and the Ritz values are clean.

Stopping rule: Saad's a posteriori estimate of the error relative to ``‖f‖_B max|g|``,
``β_{m+1} |e_mᵀ g(T_m) e₁| / max|g|`` (max over 0 and the Ritz values), checked every few
steps for every filter; it is asymptotically exact once the iteration converges
superlinearly (for the heat filter after about ``√(t λ_max)`` steps), but not a bound.
For heat it is checked along the whole trajectory up to t (:func:`krylov_heat`).  A
breakdown (``β = 0``: f lies in an invariant subspace, e.g. a constant) ends the iteration
with the exact result.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla

from ..errors import ConvergenceError
from ..filters import heat
from ..linalg import single_blas_thread
from ..operators.free import FreeOperator, free_operator
from .chebyshev import check_filter

#: steps between two convergence checks
CHECK_EVERY = 4
#: default cap on the Krylov dimension
MAX_DIM = 1000


def _projected(g, theta: np.ndarray, S: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``g(T_m) e₁`` (m, q) from the eigendecomposition ``T_m = S diag(θ) Sᵀ``, and the
    scale ``max |g|`` over 0 and the Ritz values (q,)."""
    gt = g(np.maximum(theta, 0.0)).reshape(len(theta), -1)   # Ritz values ≥ 0 up to round-off
    scale = np.maximum(np.abs(np.vstack([gt, g(np.zeros(1)).reshape(1, -1)])).max(axis=0),
                       1e-300)
    return S @ (gt * S[0][:, None]), scale


def _lanczos_filter(A: FreeOperator, g, u: np.ndarray, tol: float, maxiter: int,
                    check) -> np.ndarray:
    """``g(L̃) u`` for one free-vertex vector ``u`` (m,): (m, q) values, q = 1 for a single
    filter; the iteration stops when Saad's estimate for every filter of ``check`` is below
    ``tol``."""
    norm = np.sqrt(float(u @ (A.B @ u)))
    q = g.size or 1
    if norm == 0.0:
        return np.zeros((len(u), q))
    dim = min(maxiter, A.size)
    # rows of V (C order: the products with V[:m] stay contiguous), grown by doubling
    V = np.empty((min(dim + 1, 64), A.size))
    BV = np.empty_like(V)
    V[0] = u / norm
    BV[0] = A.B @ V[0]
    alpha, beta = np.zeros(dim), np.zeros(dim)
    for j in range(dim):
        Lv = A.L @ V[j]
        w, Bw = A.solve_mass(Lv), Lv                 # w = L̃ v_j, B w = L v_j
        for _ in range(2):                          # B-orthogonalize against V[:j+1]
            h = V[:j + 1] @ Bw
            w = w - h @ V[:j + 1]
            Bw = Bw - h @ BV[:j + 1]
            alpha[j] += h[j]
        beta[j] = np.sqrt(max(float(w @ Bw), 0.0))
        m = j + 1
        breakdown = beta[j] <= 1e-14 * max(abs(alpha[:m]).max(), 1e-300)
        if breakdown or m % CHECK_EVERY == 0 or m == dim:
            theta, S = sla.eigh_tridiagonal(alpha[:m], beta[:m - 1])
            y, scale = _projected(check, theta, S)
            estimate = 0.0 if breakdown else (beta[j] * np.abs(y[-1]) / scale).max()
            if estimate <= tol:
                y = y if check is g else _projected(g, theta, S)[0]
                return norm * (y.T @ V[:m]).T
        if m < dim:
            if m == len(V):
                V, BV = (np.concatenate([X, np.empty((min(len(X), dim + 1 - len(X)), A.size))])
                         for X in (V, BV))
            V[m], BV[m] = w / beta[j], Bw / beta[j]
    raise ConvergenceError(
        f"Krylov projection of filter {g.name!r} did not reach tol={tol:g} in {dim} steps "
        f"(error estimate {estimate:.2g}); raise maxiter, or use method 'pade' for heat")


def _check_args(g, tol, maxiter):
    if not 0 < tol < 1:
        raise ValueError(f"tol must be in (0, 1), got {tol}")
    if int(maxiter) != maxiter or maxiter < 1:
        raise ValueError(f"maxiter must be a positive integer, got {maxiter}")
    g = check_filter(g)
    if g.complex_valued:
        raise ValueError(f"the Krylov evaluator takes real filters; {g.name!r} is complex "
                         "(use method 'chebyshev' or a Basis)")
    return g


def _run(op, g, f, tol, maxiter, check) -> np.ndarray:
    A = free_operator(op)
    f = np.asarray(f, dtype=np.float64)
    u = A.gather(f)
    # one BLAS thread: the products with the thin basis gain nothing from threads, and
    # spinning idle threads slow the sparse products (as in specgeo.spectrum.eigen)
    with single_blas_thread():
        out = np.stack([_lanczos_filter(A, g, u[:, c], tol, int(maxiter), check)
                        for c in range(u.shape[1])], axis=1)        # (m, c, q)
    return A.scatter(out if g.is_bank else out[..., 0], f.shape, g.size)


def krylov_apply(op, g, f, tol: float = 1e-10, maxiter: int = MAX_DIM) -> np.ndarray:
    """``g(L̃) f`` by Lanczos projection in the B-inner product (see the module docstring).

    ``f`` (n,) or (n, c): one Krylov space per column, serving every filter of a bank (a
    trailing axis of q).  ``tol`` bounds the estimated error relative to ``‖f‖_B max|g|``;
    ``g`` must be smooth on the spectrum (not singular at 0), and the estimate can be
    fooled while g(T_m) underflows (the space has not reached the part of the spectrum
    where g lives) — :func:`krylov_heat` guards against that for heat.  The basis takes
    2·m·n floats for a Krylov dimension m ≤ ``maxiter``.  Zero at constrained vertices.

    Parameters
    ----------
    op : Operator or FreeOperator
        The operator (L, B).
    g : SpectralFilter or callable
        A real filter smooth on the spectrum, or a bank.
    f : array_like, shape (n,) or (n, c)
        The function(s) to filter.
    tol : float, default 1e-10
        Relative error bound, in (0, 1).
    maxiter : int, default 1000
        Largest Krylov dimension.

    Returns
    -------
    numpy.ndarray
        ``g(L̃) f``, the shape of ``f`` (plus a trailing axis of q for a bank).

    Raises
    ------
    ValueError
        ``tol`` or ``maxiter`` out of range, or a complex filter.
    """
    g = _check_args(g, tol, maxiter)
    return _run(op, g, f, tol, maxiter, g)


def krylov_heat(op, f, t, tol: float = 1e-10, maxiter: int = MAX_DIM) -> np.ndarray:
    """``exp(−t L̃) f`` by Lanczos projection: ``t`` a time or a 1-D array of times (a trailing
    axis), all from the same Krylov space.

    The stopping test covers the whole trajectory ``exp(−τL̃) f`` for τ from
    ``10⁻⁸ max t`` to ``max t`` (3 times per decade, and the requested ones): at large t
    alone, ``exp(−tT_m) e₁`` underflows to 0 before the Krylov space has found the slow
    modes, and the estimate would report convergence after a few steps; at smaller τ
    the unresolved modes show.

    Parameters
    ----------
    op : Operator or FreeOperator
        The operator (L, B).
    f : array_like, shape (n,) or (n, c)
        The initial function(s).
    t : float or array_like, shape (q,)
        Time(s), finite and > 0, in squared mesh units.
    tol : float, default 1e-10
        Relative error bound, in (0, 1).
    maxiter : int, default 1000
        Largest Krylov dimension.

    Returns
    -------
    numpy.ndarray
        ``exp(−t L̃) f``, the shape of ``f`` (plus a trailing axis of q for an array of
        times).

    Raises
    ------
    ValueError
        A time not finite and positive, or ``tol``/``maxiter`` out of range.
    """
    g = _check_args(heat(t), tol, maxiter)
    ts = np.atleast_1d(g.params["t"])
    trajectory = np.union1d(ts, ts.max() * np.logspace(-8, 0, 25))
    return _run(op, g, f, tol, maxiter, heat(trajectory))


__all__ = ["krylov_apply", "krylov_heat"]
