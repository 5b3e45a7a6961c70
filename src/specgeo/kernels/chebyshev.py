"""Spectrum-free filtering by Chebyshev polynomials: ``g(L̃) f ≈ p_m(L̃) f`` with no eigenpairs
(references §3; Hammond, Vandergheynst & Gribonval 2011, spectral graph wavelets; PyGSP).

On ``[0, λ_max]`` the filter is expanded in shifted Chebyshev polynomials,
``g(λ) ≈ c₀/2 + Σ_{j=1}^m c_j T_j(2λ/λ_max − 1)``, and ``p_m(L̃) f`` is built by the
three-term recurrence ``T_{j+1} = 2A T_j − T_{j−1}``, ``A = 2L̃/λ_max − I``: one product
``L̃ v = B⁻¹(L v)`` per degree (a division for a diagonal mass, a solve with the one Cholesky
factor of a consistent FEM mass), and ONE recurrence for all the filters of a bank.

Error bound: ``L̃`` is self-adjoint in the B-inner product, so
``‖g(L̃)f − p_m(L̃)f‖_B ≤ max_{[0, λ_max]} |g − p_m| · ‖f‖_B ≤ Σ_{j>m} |c_j| · ‖f‖_B``;
:func:`chebyshev_order` picks the smallest m whose coefficient tail is below
``tol · max|g|``.

Stability caveat ([Patanè], "numerical stability"): the degree needed grows with the
variation of g over the spectrum.  For the heat filter it grows like ``√(t λ_max)``
(``λ_max ~ 1/h²`` for edge length h), so large ``t λ_max`` is slow but stays accurate —
the recurrence is stable because ``|T_j| ≤ 1`` on ``[−1, 1]``; filters that are singular or
discontinuous on the spectrum (``biharmonic``, ``commute_time``, ``bandpass``) have no
convergent expansion: an order from ``tol`` is refused (:class:`ConvergenceError`) and only
an explicit ``order`` is accepted; orders above ``WARN_ORDER`` draw a
:class:`~specgeo.errors.SpecgeoWarning`.  Use the rational (``"pade"``) or Krylov evaluators for
heat, a :class:`~specgeo.spectrum.Basis` for singular filters.
"""

from __future__ import annotations

import warnings

import numpy as np
import scipy.fft
import scipy.linalg as sla
import scipy.sparse.linalg as spla

from ..errors import ConvergenceError, SpecgeoWarning
from ..filters import SpectralFilter
from ..operators.free import FreeOperator, free_operator

#: :func:`lambda_max` returns the Lanczos estimate times ``1 + LMAX_MARGIN``
LMAX_MARGIN = 0.01
#: the largest order :func:`chebyshev_order` will choose before giving up
MAX_ORDER = 5000
#: orders above this draw a :class:`SpecgeoWarning` (heat: t·λ_max ≳ 6·10⁴ at tol 1e-8)
WARN_ORDER = 1000
_DENSE_BELOW = 16  # free vertices under which lambda_max uses a dense solver


def check_filter(g) -> SpectralFilter:
    """``g`` as a :class:`SpectralFilter`; rank filters (``lowpass(k=…)``) are refused since
    they need a spectrum.

    Parameters
    ----------
    g : SpectralFilter or callable
        The filter.

    Returns
    -------
    SpectralFilter
        ``g`` wrapped.

    Raises
    ------
    ValueError
        A rank filter.
    """
    g = SpectralFilter.wrap(g)
    if g.rank is not None:
        raise ValueError(f"filter {g.name!r} keeps the first {g.rank} eigenpairs whatever their "
                         "eigenvalues: it needs a Basis (or lowpass(cutoff=…) instead)")
    return g


def lambda_max(op, margin: float = LMAX_MARGIN, tol: float = 1e-4) -> float:
    """A safe upper estimate of the largest eigenvalue of ``L φ = λ B φ`` (free vertices).

    Lanczos (ARPACK ``eigsh(L, M=B, which="LA")``, relative residual ``tol``) returns a Ritz
    value, which never exceeds the true λ_max and is within ~1e-5 of it at the default
    ``tol`` (measured on icospheres and rectangles, lumped and FEM mass); it is multiplied
    by ``1 + margin`` (1 % by default), so the estimate overshoots by about 1 %.

    Parameters
    ----------
    op : Operator or FreeOperator
        The operator (L, B).
    margin : float, default 0.01
        Relative safety margin, ≥ 0.
    tol : float, default 1e-4
        Relative residual of the Lanczos iteration.

    Returns
    -------
    float
        ``λ_max (1 + margin)``, in inverse squared mesh units.

    Raises
    ------
    ValueError
        ``margin < 0``, or no positive eigenvalue.
    """
    if not margin >= 0:
        raise ValueError(f"margin must be ≥ 0, got {margin}")
    A = free_operator(op)
    if A.size <= _DENSE_BELOW:
        top = sla.eigh(A.L.toarray(), A.B.toarray(), eigvals_only=True)[-1]
    else:
        minv = spla.LinearOperator(A.L.shape, matvec=A.solve_mass, dtype=np.float64)
        start = np.random.default_rng(0).standard_normal(A.size)   # deterministic
        top = spla.eigsh(A.L, k=1, M=A.B, Minv=minv, which="LA", tol=tol, v0=start,
                         return_eigenvectors=False)[0]
    if not top > 0:
        raise ValueError("the operator has no positive eigenvalue (zero stiffness?)")
    return float(top) * (1.0 + margin)


def _check_lmax(lmax) -> float:
    if not (np.isfinite(lmax) and lmax > 0):
        raise ValueError(f"lmax must be finite and positive, got {lmax}")
    return float(lmax)


def _interpolate(g: SpectralFilter, lmax: float, nodes: int):
    """Chebyshev coefficients (nodes, q) of the interpolant at ``nodes`` first-kind nodes,
    and max |g| over those nodes per filter (q,)."""
    x = np.cos(np.pi * (np.arange(nodes) + 0.5) / nodes)
    values = g(0.5 * lmax * (x + 1.0)).reshape(nodes, -1)
    return scipy.fft.dct(values, type=2, axis=0) / nodes, np.abs(values).max(axis=0)


def chebyshev_coefficients(g, lmax: float, order: int) -> np.ndarray:
    """Coefficients ``c₀ … c_order`` of the Chebyshev series of ``g`` on ``[0, lmax]``: the
    expansion is ``c₀/2 + Σ_j c_j T_j(2λ/lmax − 1)``, whose uniform error is at most
    ``Σ_{j>order} |c_j|``.  Computed by a type-II DCT of g at ``max(4(order + 1), 64)``
    Chebyshev nodes of the first kind, so ``c_j`` is off only by the (aliased) coefficients
    beyond ``3·order``.

    Parameters
    ----------
    g : SpectralFilter or callable
        The filter, or a bank of q filters (not a rank filter).
    lmax : float
        The interval's upper end, finite and > 0.
    order : int
        The highest degree, ≥ 0.

    Returns
    -------
    numpy.ndarray
        Shape (order + 1,), or (order + 1, q) for a bank of q filters (c₀ not halved).

    Raises
    ------
    ValueError
        ``lmax`` or ``order`` out of range, or a rank filter.
    """
    lmax = _check_lmax(lmax)
    if int(order) != order or order < 0:
        raise ValueError(f"order must be a non-negative integer, got {order}")
    g = check_filter(g)
    c, _ = _interpolate(g, lmax, max(4 * (int(order) + 1), 64))
    c = c[:int(order) + 1]
    return c if g.is_bank else c[:, 0]


def chebyshev_order(g, lmax: float, tol: float = 1e-8, max_order: int = MAX_ORDER) -> int:
    """The smallest order m whose tail ``Σ_{j>m} |c_j|`` is at most ``tol · max|g|`` on
    ``[0, lmax]`` (for every filter of a bank), which bounds the uniform error of the
    degree-m expansion.

    Coefficients are computed on 64, 128, … nodes until m is at most half the nodes (the
    aliasing error on ``c_j``, j ≤ m, is then below the tail beyond that half).  Warns
    (:class:`SpecgeoWarning`) above ``WARN_ORDER``; raises :class:`ConvergenceError` if m
    would exceed ``max_order``: the filter is not smooth enough on ``[0, lmax]`` (singular
    or discontinuous filters), or ``tol`` is too small.

    Parameters
    ----------
    g : SpectralFilter or callable
        The filter, or a bank.
    lmax : float
        The interval's upper end, finite and > 0.
    tol : float, default 1e-8
        Relative tail bound, in [1e-15, 1).
    max_order : int, default 5000
        The largest order allowed.

    Returns
    -------
    int
        The order m.

    Raises
    ------
    ValueError
        ``tol`` or ``lmax`` out of range, or a rank filter.
    ConvergenceError
        m would exceed ``max_order``.
    """
    if not 1e-15 <= tol < 1:
        raise ValueError(f"tol must be in [1e-15, 1), got {tol}")
    g = check_filter(g)
    lmax = _check_lmax(lmax)
    nodes = 64
    while True:
        c, scale = _interpolate(g, lmax, nodes)
        c = np.abs(c)
        c[0] *= 0.5  # the constant term enters as c₀/2
        scale = np.where(scale > 0, scale, 1.0)
        # tail[m] = Σ_{j>m} |c_j| per filter; the order is the first m where all are ≤ tol
        tail = np.cumsum(c[::-1], axis=0)[::-1] - c
        ok = np.all(tail <= tol * scale, axis=1)
        m = int(np.argmax(ok)) if ok.any() else nodes
        if m <= nodes // 2:
            if m > max_order:
                break
            if m > WARN_ORDER:
                warnings.warn(f"filter {g.name!r} needs a Chebyshev order of {m} for tol={tol:g} "
                              f"on [0, {lmax:.4g}]: one operator product per degree (heat at "
                              "large t·λ_max is cheaper by method 'pade')", SpecgeoWarning,
                              stacklevel=2)
            return m
        if nodes // 2 > max_order:
            break
        nodes *= 2
    raise ConvergenceError(
        f"filter {g.name!r} needs a Chebyshev order above max_order={max_order} for "
        f"tol={tol:g} on [0, {lmax:.4g}]: it is singular, discontinuous or too steep there "
        "(heat at large t·λ_max: use method 'pade' or 'krylov'; singular filters: a Basis), "
        "or pass an explicit order")


class ChebyshevFilter:
    """``g(L̃)`` by a Chebyshev expansion of fixed order, reusable for many functions.

    Holds the free-vertex operator (and the mass factorization), ``lmax``, ``order`` and
    ``coefficients`` ((order + 1,) or (order + 1, q), with c₀ already halved).
    ``order=None`` picks it from ``tol`` (:func:`chebyshev_order`); ``lmax=None`` estimates
    it (:func:`lambda_max`).  Eigenvalues above ``lmax`` are outside the approximation
    interval, where the expansion diverges: give an upper bound.

    Parameters
    ----------
    op : Operator or FreeOperator
        The operator (L, B).
    g : SpectralFilter or callable
        The filter, or a bank of q filters (not a rank filter).
    order : int, optional
        The expansion order; default chosen from ``tol`` (:func:`chebyshev_order`).
    tol : float, default 1e-8
        Uniform error bound relative to max|g| on ``[0, lmax]``, when ``order`` is None.
    lmax : float, optional
        An upper bound of the spectrum; default :func:`lambda_max`.

    Raises
    ------
    ValueError
        A rank filter, or a bad ``tol`` or ``lmax``.
    ConvergenceError
        No order up to ``MAX_ORDER`` reaches ``tol``.

    Example
    -------
    >>> from specgeo.filters import heat
    >>> smooth = ChebyshevFilter(op, heat([0.01, 0.1]))
    >>> smooth(f)                    # (n, 2): f at t = 0.01 and 0.1
    """

    def __init__(self, op, g, order: int | None = None, tol: float = 1e-8,
                 lmax: float | None = None):
        self.g = check_filter(g)
        self.operator = free_operator(op)
        self.lmax = lambda_max(self.operator) if lmax is None else _check_lmax(lmax)
        self.order = int(chebyshev_order(self.g, self.lmax, tol) if order is None else order)
        self.coefficients = chebyshev_coefficients(self.g, self.lmax, self.order)
        self.coefficients[0] *= 0.5

    def __call__(self, f) -> np.ndarray:
        """``p(L̃) f`` for (n,) or (n, c) ``f``: same shape, plus a trailing bank axis.

        Complex ``f`` is filtered as its real and imaginary parts (``p(L̃)`` is linear over
        the reals); a complex filter gives complex results."""
        f = np.asarray(f)
        if np.iscomplexobj(f):
            return self(f.real) + 1j * self(f.imag)
        A = self.operator
        f = f.astype(np.float64, copy=False)
        u = A.gather(f)                                          # (m, c)
        c = self.coefficients.reshape(self.order + 1, -1)        # (order + 1, q)
        out = u[..., None] * c[0]                                # (m, c, q)
        scale = 2.0 / self.lmax
        prev, cur = None, u                                      # T_{j−1} u, T_j u
        for j in range(1, self.order + 1):
            step = scale * A.apply(cur) - cur                    # A T_j u
            prev, cur = cur, (step if j == 1 else 2.0 * step - prev)
            out += cur[..., None] * c[j]
        return A.scatter(out if self.g.is_bank else out[..., 0], f.shape, self.g.size)


def chebyshev_apply(op, g, f, order: int | None = None, tol: float = 1e-8,
                    lmax: float | None = None) -> np.ndarray:
    """``g(L̃) f`` by a Chebyshev expansion (see the module docstring; D. K. Hammond,
    P. Vandergheynst, R. Gribonval, *Wavelets on graphs via spectral graph theory*, Applied
    and Computational Harmonic Analysis 2011).

    Parameters
    ----------
    op : Operator or FreeOperator
        The operator (L, B).
    g : SpectralFilter or callable
        The filter, or a bank of q filters (not a rank filter).
    f : array_like, shape (n,) or (n, c)
        The function(s).
    order : int, optional
        The expansion order; default chosen from ``tol`` (:func:`chebyshev_order`).
    tol : float, default 1e-8
        Uniform error bound relative to max|g| on ``[0, lmax]``, when ``order`` is None.
    lmax : float, optional
        An upper bound of the spectrum; default :func:`lambda_max`.

    Returns
    -------
    numpy.ndarray
        ``g(L̃) f``, the shape of ``f`` (a bank of q filters adds a trailing axis of q);
        zero at constrained vertices.

    Raises
    ------
    ValueError
        A rank filter, or a bad ``tol`` or ``lmax``.
    ConvergenceError
        No order up to ``MAX_ORDER`` reaches ``tol``.
    """
    return ChebyshevFilter(op, g, order=order, tol=tol, lmax=lmax)(f)


__all__ = ["FreeOperator", "lambda_max", "chebyshev_coefficients", "chebyshev_order",
           "ChebyshevFilter", "chebyshev_apply", "check_filter"]
