"""Spectral distances of any filter (references §3, §6; [Patanè] "spectral distances").

For a filter ``g`` (any :class:`~specgeo.filters.SpectralFilter` or callable)::

    d_g(p, q)² = Σ_i g(λ_i)² (φ_i(p) − φ_i(q))² = ‖K_g(p, ·) − K_g(q, ·)‖²_B

with ``K_g(p, ·) = Σ_i g(λ_i) φ_i(p) φ_i = g(L̃) δ_p`` and ``δ_p = B⁻¹ e_p`` the unit-mass
Dirac at vertex p.  ``diffusion(t)`` gives the diffusion distance (Coifman & Lafon 2006),
``biharmonic()`` the biharmonic distance (Lipman, Rustamov & Funkhouser 2010),
``commute_time()`` the commute-time distance.  The constant eigenfunction cancels in
``φ(p) − φ(q)``; the truncated path skips it explicitly.

Three evaluations, chosen by ``method``:

``"truncated"`` (a :class:`~specgeo.spectrum.Basis`)
    Euclidean distances of the spectral embedding ``x ↦ (g(λ_i) φ_i(x))_i``.  Exact with all
    n eigenpairs; with k < n the error is the filter's energy beyond λ_k ([Patanè]: slowly
    decaying filters need 300…1000 eigenpairs for 10 % accuracy).
``"spectrum_free"`` (an :class:`~specgeo.operators.Operator`)
    ``d(p, q) = ‖K_g(δ_p − δ_q)‖_B`` ([Patanè]) with ``K_g = g(L̃)`` applied by
    :func:`specgeo.kernels.apply_filter` (polynomial / rational, no eigenpairs).  Filters
    singular at λ = 0 are deflated: ``g(L̃) = (L̃⁺)^m (λ^m g)(L̃)`` with Green's-function
    solves for ``L̃⁺`` (see :func:`singular_order`).
``"green"`` (an Operator; the filters ``λ⁻¹`` and ``λ^{-1/2}``)
    exact, through the Green's function ``G = Σ_{λ>0} λ⁻¹ φ φᵀ`` of sparse solves with one
    factorization of ``L``: biharmonic ``d(p, q) = ‖G (e_p − e_q)‖_B`` (``K_g e_p = G e_p``),
    commute time ``d(p, q)² = G(p,p) + G(q,q) − 2 G(p,q)`` (Lipman et al. 2010).
    ``"auto"`` picks it for :func:`~specgeo.filters.biharmonic`, ``commute_time`` and
    ``gps``, whose singularity at 0 no polynomial approximates.

Cost.  Between given points (``targets`` given) the operator paths need one filter
application (or solve) per distinct point.  One-to-all distances (``targets=None``) need
``K_g e_q`` for *every* vertex q (``‖K_g e_q‖_B`` is the diagonal of ``K_{g²}``): n filter
applications or solves, done in blocks of ``block`` columns — [Patanè]'s ``O(r n τ(n))``.  On
large meshes prefer a truncated Basis when the filter decays, or pairwise targets.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial.distance import cdist

from ..filters import SpectralFilter, biharmonic, commute_time, diffusion
from ..kernels import truncated
from ..operators.base import Operator
from ..sources import check_free
from ..spectrum.basis import Basis
from ._solvers import GroundedLaplacian, dirac_solver

METHODS = ("auto", "truncated", "spectrum_free", "green")
#: filters evaluated exactly by the Green's function, and the power of λ they are
_GREEN = {"biharmonic": -1.0, "commute_time": -0.5, "gps": -0.5}
#: columns per block in one-to-all operator evaluations
BLOCK = 256


def _indices(points, n: int, what: str) -> np.ndarray:
    p = np.asarray(points)
    if p.dtype.kind not in "iu" or p.ndim > 1:
        raise ValueError(f"{what} must be vertex indices (an int or a 1-D int array), got "
                         f"dtype {p.dtype}, shape {p.shape}")
    p = np.atleast_1d(p).astype(np.int64)
    if len(p) == 0:
        raise ValueError(f"{what} is empty")
    bad = (p < 0) | (p >= n)
    if bad.any():
        raise IndexError(f"{what}: vertex index out of range [0, {n}): {p[bad][:5]}")
    return p


def _method(source, g: SpectralFilter, method: str) -> str:
    if method not in METHODS:
        raise ValueError(f"method must be one of {METHODS}, got {method!r}")
    if isinstance(source, Basis):
        if method not in ("auto", "truncated"):
            raise ValueError(f"method {method!r} needs an Operator, got a Basis")
        return "truncated"
    if not isinstance(source, Operator):
        raise TypeError(f"source must be a Basis or an Operator, got {type(source).__name__}")
    if method == "truncated":
        raise ValueError("method 'truncated' needs a Basis, got an Operator")
    exact = _GREEN.get(g.name) is not None and g.params.get("power") == _GREEN[g.name]
    if method == "green" and not exact:
        raise ValueError(f"method 'green' evaluates only the filters {sorted(_GREEN)}, "
                         f"got {g.name!r}")
    if method == "auto":
        return "green" if exact else "spectrum_free"
    return method


def spectral_distance(source, g, sources, targets=None, method: str = "auto",
                      block: int = BLOCK) -> np.ndarray:
    """Spectral distances ``d_g`` of filter ``g`` (see module docstring).

    Parameters
    ----------
    source : Basis (truncated) or Operator (spectrum-free / Green's function)
    g : SpectralFilter or callable ``g(λ)`` (a single filter, not a bank)
    sources : int or 1-D int array of vertices
    targets : int, 1-D int array, or None for all vertices
    method : ``"auto"``, ``"truncated"``, ``"spectrum_free"`` or ``"green"``
    block : columns per block of operator applications (memory ``n × block``)

    Returns
    -------
    array of shape ``shape(sources) + shape(targets)``, ``targets=None`` counting as (n,):
    ``(len(sources), n)`` one-to-all, ``(len(sources), len(targets))`` pairwise, a float for
    two scalars.

    Example
    -------
    >>> d = spectral_distance(basis, diffusion(0.1), [0, 5])          # (2, n)
    >>> d = spectral_distance(op, biharmonic(), 0, targets=[1, 2, 3])  # (3,), exact
    """
    g = SpectralFilter.wrap(g)
    if g.is_bank:
        raise ValueError(f"spectral_distance takes a single filter; index the bank {g.name!r}")
    how = _method(source, g, method)
    if int(block) != block or block < 1:
        raise ValueError(f"block must be a positive integer, got {block}")
    n = source.n
    s = _indices(sources, n, "sources")
    check_free(source, s, "sources")
    t = np.arange(n) if targets is None else _indices(targets, n, "targets")
    shape = np.shape(sources) + ((n,) if targets is None else np.shape(targets))
    if how == "truncated":
        emb = truncated.embedding(source, g, start=truncated.zero_modes(source))
        d = cdist(emb[s], emb[t])
    elif how == "green":
        grounded = GroundedLaplacian(source)
        rows = lambda pts: grounded.green(_units(n, pts))  # noqa: E731  G e_p = K_{λ⁻¹} e_p
        d = (_kernel_form(rows, s, t, block) if _GREEN[g.name] == -0.5
             else _difference_form(rows, source.mass, s, t, block))
    else:
        d = _difference_form(_filter_rows(source, g), source.mass, s, t, block)
    d = d.reshape(shape)
    return d[()] if d.ndim == 0 else d


def _units(n: int, points) -> np.ndarray:
    """(n, len(points)) columns e_p."""
    e = np.zeros((n, len(points)))
    e[points, np.arange(len(points))] = 1.0
    return e


def singular_order(g: SpectralFilter, lam_max: float) -> int:
    """The number m of Green's-function factors to split off a filter singular at 0.

    Parameters
    ----------
    g : SpectralFilter
    lam_max : float, the top of the spectrum (g is probed at 1e-10, 1e-8, 1e-6 × lam_max)

    Returns
    -------
    int
        the smallest m ≤ 4 with ``h(s) = s^m g(s)`` bounded as s → 0 and, if ``h`` tends
        to 0 like a fractional power ``s^α``, one more (so that ``h`` is C¹ and its
        Chebyshev series converges fast); 0 for a filter finite at 0.

    Raises
    ------
    ValueError
        g grows faster than ``λ⁻⁴`` at 0.
    """
    s = lam_max * np.array([1e-10, 1e-8, 1e-6])
    with np.errstate(all="ignore"):
        values = np.abs(np.asarray(g(s), dtype=np.float64))
    for m in range(5):
        h = values * s**m
        if np.isfinite(h).all() and h[0] <= 10.0 * h[2] + 1e-300:
            if h[1] > 0 and h[0] > 0:
                alpha = np.log(h[1] / h[0]) / np.log(100.0)
                if alpha > 1e-3 and abs(alpha - round(alpha)) > 1e-3:
                    m += 1
            return m
    raise ValueError(f"filter {g.name!r} is singular at 0 beyond λ⁻⁴: no spectrum-free "
                     "evaluation; use a truncated Basis")


def _filter_rows(op: Operator, g: SpectralFilter):
    """``points ↦ K_g e_p = g(L̃) B⁻¹ e_p`` as (n, len(points)) columns, spectrum-free.

    A filter singular at λ = 0 (e.g. ``λ^{−3/2}``, ``(λ log(1+λ))^{−1/2}``, ``λ⁻¹e^{−λ}``
    of the Laplacian-kernel survey) is deflated: ``g(L̃) = (L̃⁺)^m h(L̃)`` on the functions
    orthogonal to the constants, with ``h(λ) = λ^m g(λ)`` bounded (:func:`singular_order`)
    and evaluated by Chebyshev, and ``L̃⁺ f = G B f`` m Green's-function solves with one
    factorization of L.  The constant mode, where g is undefined, cancels in ``δ_p − δ_q``."""
    from .. import kernels  # lazily: the spectrum-free evaluators live there
    from ..filters import SpectralFilter as Filter
    from ..kernels.chebyshev import FreeOperator, lambda_max

    if not hasattr(kernels, "apply_filter"):
        raise NotImplementedError("spectrum-free spectral distances need "
                                  "specgeo.kernels.apply_filter, which is not available")
    dirac = dirac_solver(op)
    top = lambda_max(FreeOperator(op))
    m = singular_order(g, top)
    if m == 0:
        return lambda pts: kernels.apply_filter(op, g, dirac(pts))
    with np.errstate(all="ignore"):
        at_zero = float(np.asarray(g(np.array([1e-12 * top])))[0] * (1e-12 * top)**m)

    def h(lam):
        lam = np.asarray(lam, dtype=np.float64)
        with np.errstate(all="ignore"):
            out = np.where(lam > 1e-12 * top, lam**m * g(np.maximum(lam, 1e-300)), at_zero)
        return out
    smooth = Filter(h, f"{g.name}·λ^{m}", dict(g.params))
    grounded = GroundedLaplacian(op)

    def rows(pts):
        x = kernels.apply_filter(op, smooth, dirac(pts), method="chebyshev")
        for _ in range(m):
            x = grounded.green(op.mass @ x)                # L̃⁺ x = G B x
        return x
    return rows


def _difference_form(rows, mass, s, t, block) -> np.ndarray:
    """``‖r_p − r_q‖_B`` for the columns ``r_p = rows([p])`` (p in s, q in t)."""
    rs = rows(s)
    out = np.empty((len(s), len(t)))
    for c in range(0, len(t), block):
        rt = rows(t[c:c + block])
        for i in range(len(s)):
            z = rt - rs[:, i:i + 1]
            out[i, c:c + block] = np.einsum("nq,nq->q", z, mass @ z)
    return np.sqrt(np.maximum(out, 0.0))  # ≥ 0 up to rounding


def _kernel_form(rows, s, t, block) -> np.ndarray:
    """``√(K(p,p) + K(q,q) − 2K(p,q))`` for a symmetric kernel with columns ``rows``."""
    ks = rows(s)                                   # (n, len(s))
    diag = lambda pts: rows(pts)[pts, np.arange(len(pts))]  # noqa: E731
    ktt = np.concatenate([diag(t[c:c + block]) for c in range(0, len(t), block)])
    d2 = ks[s, np.arange(len(s))][:, None] + ktt[None, :] - 2.0 * ks[t].T
    return np.sqrt(np.maximum(d2, 0.0))  # ≥ 0 up to rounding (K is positive semi-definite)


def diffusion_distance(source, t, sources, targets=None, method: str = "auto") -> np.ndarray:
    """Diffusion distance ``d_t² = Σ e^{−2tλ_i} (φ_i(p) − φ_i(q))²`` (R. R. Coifman,
    S. Lafon, *Diffusion maps*, Applied and Computational Harmonic Analysis 2006); see
    :func:`spectral_distance`.

    Parameters
    ----------
    source : Basis or Operator
        Eigenpairs (truncated sum) or the operator (spectrum-free / Green's function).
    t : float
        The diffusion time, > 0, in squared mesh units.
    sources : int or array_like of int
        Source vertices.
    targets : int or array_like of int, optional
        Target vertices; default every vertex.
    method : {"auto", "truncated", "spectrum_free", "green"}, default "auto"
        The evaluator (:func:`spectral_distance`).

    Returns
    -------
    numpy.ndarray or float
        Shape ``shape(sources) + shape(targets)``, ``targets=None`` counting as (n,).

    Raises
    ------
    ValueError
        Points that are not vertex indices, or a method that does not fit ``source``.
    IndexError
        A vertex index out of range.
    """
    return spectral_distance(source, diffusion(t), sources, targets, method)


def biharmonic_distance(source, sources, targets=None, method: str = "auto") -> np.ndarray:
    """Biharmonic distance ``d² = Σ_{λ>0} λ_i⁻² (φ_i(p) − φ_i(q))²`` (Y. Lipman,
    R. M. Rustamov, T. A. Funkhouser, *Biharmonic distance*, ACM TOG 2010); exact by
    Green's-function solves on an Operator (see :func:`spectral_distance`).

    Parameters
    ----------
    source : Basis or Operator
        Eigenpairs (truncated sum) or the operator (spectrum-free / Green's function).
    sources : int or array_like of int
        Source vertices.
    targets : int or array_like of int, optional
        Target vertices; default every vertex.
    method : {"auto", "truncated", "spectrum_free", "green"}, default "auto"
        The evaluator (:func:`spectral_distance`).

    Returns
    -------
    numpy.ndarray or float
        Shape ``shape(sources) + shape(targets)``, ``targets=None`` counting as (n,).

    Raises
    ------
    ValueError
        Points that are not vertex indices, or a method that does not fit ``source``.
    IndexError
        A vertex index out of range.
    """
    return spectral_distance(source, biharmonic(), sources, targets, method)


def commute_time_distance(source, sources, targets=None, method: str = "auto") -> np.ndarray:
    """Commute-time distance ``d² = Σ_{λ>0} λ_i⁻¹ (φ_i(p) − φ_i(q))²`` (the effective
    resistance of the cotangent network); exact by Green's-function solves on an Operator
    (see :func:`spectral_distance`).

    Parameters
    ----------
    source : Basis or Operator
        Eigenpairs (truncated sum) or the operator (spectrum-free / Green's function).
    sources : int or array_like of int
        Source vertices.
    targets : int or array_like of int, optional
        Target vertices; default every vertex.
    method : {"auto", "truncated", "spectrum_free", "green"}, default "auto"
        The evaluator (:func:`spectral_distance`).

    Returns
    -------
    numpy.ndarray or float
        Shape ``shape(sources) + shape(targets)``, ``targets=None`` counting as (n,).

    Raises
    ------
    ValueError
        Points that are not vertex indices, or a method that does not fit ``source``.
    IndexError
        A vertex index out of range.
    """
    return spectral_distance(source, commute_time(), sources, targets, method)
