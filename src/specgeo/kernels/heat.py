"""Heat diffusion ``F(t) = exp(−t L̃) f`` and the heat kernel ``K_t(p, ·)`` by any evaluator
(references §4; [Patanè] §5.5 and Table 2).

==============  ======================================================  =================
method          scheme                                                  source
==============  ======================================================  =================
``truncated``   ``Σ_{i≤k} e^{−λ_i t} ⟨f, φ_i⟩_B φ_i`` (fails at small t)  Basis
``pade``        Padé–Chebyshev rational, r solves (:mod:`.rational`)     Operator
``chebyshev``   Chebyshev polynomial of L̃ (:mod:`.chebyshev`)            Operator
``krylov``      Lanczos projection in the B-inner product (:mod:`.krylov`)  Operator
``euler``       backward Euler ``(B + tL/m) F_k = B F_{k−1}`` (:mod:`.stepping`)  Operator
``taylor``      first-order Taylor ``B F = (B − tL) f`` (:mod:`.stepping`)  Operator
==============  ======================================================  =================

``method="auto"`` is ``"truncated"`` on a :class:`~specgeo.spectrum.Basis` and ``"pade"``
on an :class:`~specgeo.operators.Operator` (error < 1e-5 at any t for r ≥ 5, [Patanè]).
Times: one ``t`` or a 1-D array (a trailing axis); functions: (n,) or (n, c).

Heat times against the spectrum.  The operator evaluators act on ``f − P₀f`` only, with
``P₀f`` the B-mean of f on each component without Dirichlet vertices (the λ = 0 modes,
which ``exp(−tL̃)`` keeps exactly): so ``t·λ₂ ≫ 1`` gives the exact limit ``P₀f``, where
undeflated Chebyshev and Krylov returned zeros and Padé lost the mass.  The truncated sum
resolves only ``t ≥ 7/λ_k`` (``e^{−tλ_k} ≤ 10⁻³``); below it a
:class:`~specgeo.errors.SpecgeoWarning` names that bound (the kernel misses its high
frequencies: at t → 0 it is not the Dirac).
"""

from __future__ import annotations

import warnings
from collections.abc import Callable
from typing import NamedTuple

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components

from ..errors import SpecgeoWarning
from ..filters import heat
from ..operators.base import Operator
from ..operators.free import FreeOperator
from ..sources import check_free
from ..spectrum.basis import Basis
from . import truncated
from .chebyshev import chebyshev_apply, lambda_max
from .krylov import krylov_heat
from .rational import rational_heat
from .stepping import backward_euler, taylor

OPERATOR_METHODS = ("pade", "chebyshev", "krylov", "euler", "taylor")
METHODS = ("auto", "truncated") + OPERATOR_METHODS


def _method(source, method: str) -> str:
    if method not in METHODS:
        raise ValueError(f"method must be one of {METHODS}, got {method!r}")
    if isinstance(source, Basis):
        if method not in ("auto", "truncated"):
            raise ValueError(f"method {method!r} needs an Operator, not a Basis")
        return "truncated"
    if not isinstance(source, (Operator, FreeOperator)):
        raise TypeError(f"source must be a Basis or an Operator, got {type(source).__name__}")
    if method == "truncated":
        raise ValueError("method 'truncated' needs a Basis (eigenpairs), not an Operator")
    return "pade" if method == "auto" else method


#: the truncated heat sum resolves t ≥ TRUNCATED_RESOLVED / λ_k (e^{−7} ≈ 1e-3)
TRUNCATED_RESOLVED = 7.0


def _check_truncated_times(basis: Basis, t, stacklevel: int = 3) -> None:
    low = TRUNCATED_RESOLVED / max(float(basis.eigenvalues[-1]), 1e-300)
    if np.min(t) < low:
        warnings.warn(f"heat time t = {np.min(t):.3g} is below the range the {basis.k} "
                      f"eigenpairs resolve (t ≥ 7/λ_k = {low:.3g}): the truncated kernel "
                      "misses its high frequencies; use more eigenpairs or a spectrum-free "
                      "method (method='pade' on the Operator)", SpecgeoWarning,
                      stacklevel=stacklevel)


def _constant_part(op: Operator, f: np.ndarray) -> np.ndarray:
    """``P₀f``: the B-mean of f on each connected component without constrained vertices
    (0 elsewhere) -- the part of f in the kernel of L, kept by ``exp(−tL̃)``."""
    n = op.n
    graph = abs(op.stiffness) + sp.identity(n, format="csr")
    _, lab = connected_components(graph, directed=False)
    anchored = np.zeros(lab.max() + 1, bool)
    anchored[lab[op.constrained]] = True
    w = np.asarray(op.mass.sum(axis=1)).ravel()                    # B·1
    w = np.where(anchored[lab] | op.constrained, 0.0, w)
    area = np.bincount(lab, w, minlength=lab.max() + 1)
    fw = f * w.reshape((-1,) + (1,) * (f.ndim - 1))
    sums = np.stack([np.bincount(lab, col, minlength=len(area))
                     for col in fw.reshape(n, -1).T], axis=1)       # (components, c)
    mean = np.divide(sums, area[:, None], out=np.zeros_like(sums), where=area[:, None] > 0)
    out = mean[lab] * (w > 0)[:, None]
    return out.reshape(f.shape)


def _diffuse(source, f, t, method: str, opts: dict) -> np.ndarray:
    if method == "truncated":
        return truncated.apply(source, heat(t), f, **opts)
    op = source.op if isinstance(source, FreeOperator) else source
    f = np.asarray(f, dtype=np.float64)
    const = _constant_part(op, f)
    rest = _diffuse_operator(source, f - const, t, method, opts)
    return rest + (const[..., None] if np.ndim(t) else const)


def _diffuse_operator(source, f, t, method: str, opts: dict) -> np.ndarray:
    if method == "pade":
        op = source.op if isinstance(source, FreeOperator) else source
        return rational_heat(op, f, t, **opts)
    if method == "chebyshev":
        return chebyshev_apply(source, heat(t), f, **opts)
    steppers: dict[str, Callable[..., np.ndarray]] = {
        "krylov": krylov_heat, "euler": backward_euler, "taylor": taylor}
    return steppers[method](source, f, t, **opts)


def heat_diffuse(source, f, t, method: str = "auto", **opts) -> np.ndarray:
    """``F(t) = exp(−t L̃) f``, the solution of ``(∂_t + Δ) F = 0``, ``F(0) = f``.

    Parameters
    ----------
    source : Basis or Operator
    f : (n,) or (n, c) functions
    t : a time or a 1-D array of q times
    method : see the module table; ``opts`` go to the evaluator (``start`` for truncated,
        ``r`` for pade, ``tol``/``order``/``lmax`` for chebyshev, ``tol``/``maxiter`` for
        krylov, ``steps`` for euler).

    Returns (n,) / (n, c), or (n, q) / (n, c, q) for q times; zero at constrained vertices.

    Example
    -------
    >>> F = heat_diffuse(cotan_laplacian(icosphere(3)), f, [1e-3, 1e-2, 1e-1])   # (n, 3)
    """
    method = _method(source, method)
    if method == "truncated":
        _check_truncated_times(source, t)
    return _diffuse(source, f, t, method, opts)


def _points(n: int, p) -> np.ndarray:
    pts = np.atleast_1d(np.asarray(p))
    if pts.dtype.kind not in "iu" or pts.ndim != 1 or len(pts) == 0:
        raise ValueError("p must be a vertex index or a non-empty 1-D array of indices")
    if pts.min() < 0 or pts.max() >= n:
        raise IndexError(f"vertex index out of range [0, {n}): {pts[(pts < 0) | (pts >= n)][:5]}")
    return pts


def heat_kernel(source, p, t, method: str = "auto", **opts) -> np.ndarray:
    """The heat kernel ``K_t(p, ·) = Σ_i e^{−λ_i t} φ_i(p) φ_i(·)`` as a function of its second
    argument: ``exp(−t L̃) B⁻¹ e_p`` spectrum-free (one extra mass solve), or the truncated
    sum on a Basis.

    It is symmetric (``K_t(p, q) = K_t(q, p)``) and, on a closed mesh (Neumann),
    integrates to one: ``Σ_x (B K_t(p, ·))_x = 1``; under a scaling of the surface by α,
    ``K_{α²t}(αM) = α⁻² K_t(M)`` (units of 1/area).  Zero at and from constrained vertices.

    Parameters
    ----------
    source : Basis or Operator
        Eigenpairs (truncated sum) or the operator (spectrum-free).
    p : int or array_like of int, shape (P,)
        Source vertices.
    t : float or array_like, shape (q,)
        Time(s), finite and > 0, in squared mesh units.
    method : str, default "auto"
        An evaluator of the module table (``"truncated"``, ``"pade"``, ``"chebyshev"``,
        ``"krylov"``, ``"euler"``, ``"taylor"``).
    **opts
        Passed to the evaluator.

    Returns
    -------
    numpy.ndarray
        ``p`` an index → (n,) or (n, q) for q times; an array of P indices → (n, P) or
        (n, P, q); in units of 1/area.

    Raises
    ------
    SourceError
        A constrained ``p`` (unreferenced, or Dirichlet boundary): the kernel from it is
        identically zero.
    ValueError
        ``p`` not vertex indices, an unknown method, or bad times.
    IndexError
        A vertex index out of range.
    """
    method = _method(source, method)
    check_free(source, _points(source.n, p), "heat kernel sources")
    if method == "truncated":
        _check_truncated_times(source, t)
        rows = truncated.kernel_rows(source, heat(t), _points(source.n, p), **opts)
        return rows[0] if np.ndim(p) == 0 else np.moveaxis(rows, 0, 1)
    A = source if isinstance(source, FreeOperator) else FreeOperator(source)
    pts = _points(A.n, p)
    where = np.full(A.n, -1)
    where[A.free] = np.arange(A.size)
    impulse = np.zeros((A.size, len(pts)))
    free_p = where[pts] >= 0
    impulse[where[pts[free_p]], np.flatnonzero(free_p)] = 1.0
    start = np.zeros((A.n, len(pts)))
    start[A.free] = A.solve_mass(impulse)                  # B⁻¹ e_p on the free vertices
    out = _diffuse(A, start, t, method, opts)
    return out[:, 0] if np.ndim(p) == 0 else out


class ScaleCurve(NamedTuple):
    """The diffusion curve of :func:`optimal_diffusion_scale`, one entry per time.

    Attributes
    ----------
    times : numpy.ndarray, shape (q,)
        The sampled times, increasing.
    residual : numpy.ndarray, shape (q,)
        ``‖F(t) − f‖_B``.
    energy : numpy.ndarray, shape (q,)
        ``‖F(t)‖_B``.
    curvature : numpy.ndarray, shape (q,)
        Curvature of the normalized curve; −inf where not searched.
    """
    times: np.ndarray
    residual: np.ndarray      # ‖F(t) − f‖_B
    energy: np.ndarray        # ‖F(t)‖_B
    curvature: np.ndarray     # of the normalized curve; −inf where not searched


def optimal_diffusion_scale(source, f, times=None, method: str = "auto", num: int = 40,
                            **opts) -> tuple[float, ScaleCurve]:
    """The diffusive-smoothing scale at the corner of the curve
    ``ε(t) = (‖F(t) − f‖_B, ‖F(t)‖_B)`` (residual vs energy; [Patanè] "diffusive smoothing:
    optimal scale", the L-curve corner of Hansen & O'Leary 1993).

    The curve is sampled at ``times`` (default: ``num`` log-spaced times from
    ``0.1/λ_max`` — the fastest mode barely damped — to ``10·A/4π``, A the area — every mode
    gone), normalized to the unit square (residual / its maximum, energy mapped from
    [min, max] to [0, 1]), and the corner is the point of maximum curvature, computed by
    finite differences in ``log t``.  Two guards keep it on the noise-removal corner:
    points where the curve barely moves (speed below 1 % of its maximum, where the
    curvature is round-off) are skipped, and so is the part where more than half of the
    removable energy is gone (there diffusion erases the signal itself; this assumes the
    signal is stronger than the noise).  Measured on noisy functions on a sphere (SNR 1 to
    50), the corner is within a factor 4 of the time minimizing the error to the clean
    signal, and slightly before it.

    (G. Patanè, *Laplacian Spectral Kernels and Distances for Geometry Processing and Shape
    Analysis*, Computer Graphics Forum 2016; P. C. Hansen, D. P. O'Leary, *The use of the
    L-curve in the regularization of discrete ill-posed problems*, SIAM J. Sci. Comput.
    1993.)

    Parameters
    ----------
    source : Basis or Operator
        Eigenpairs or the operator.
    f : array_like, shape (n,) or (n, c)
        One function or c functions — e.g. vertex coordinates — sharing one scale (the
        norms then sum over the columns).
    times : array_like, shape (q,), optional
        At least 5 increasing positive times; default ``num`` log-spaced times (above).
    method : str, default "auto"
        The heat evaluator (:func:`heat_diffuse`).
    num : int, default 40
        Number of default times, ≥ 5.
    **opts
        Passed to the evaluator.

    Returns
    -------
    t : float
        The corner time.
    curve : ScaleCurve
        The sampled curve.

    Raises
    ------
    ValueError
        ``f`` not (n,) or (n, c), ``num`` < 5, or ``times`` not at least 5 increasing
        positive times.
    """
    f = np.asarray(f, dtype=np.float64)
    if f.ndim not in (1, 2):
        raise ValueError(f"f must be (n,) or (n, c), got shape {f.shape}")
    f = f.reshape(len(f), -1)
    method = _method(source, method)
    if isinstance(source, Basis):
        mass, top = source.mass, float(source.eigenvalues[-1])
    else:
        source = source if isinstance(source, FreeOperator) else FreeOperator(source)
        mass, top = source.op.mass, lambda_max(source)
    area = float(mass.sum())
    if times is None:
        if int(num) != num or num < 5:
            raise ValueError(f"num must be an integer ≥ 5, got {num}")
        times = np.geomspace(0.1 / top, 10 * area / (4 * np.pi), int(num))
    times = np.asarray(times, dtype=np.float64)
    if times.ndim != 1 or len(times) < 5 or np.any(np.diff(times) <= 0) or times[0] <= 0:
        raise ValueError("times must be at least 5 increasing positive times")
    F = _diffuse(source, f, times, method, opts)                  # (n, c, q)

    def norm(a):                                # ‖·‖_B over the vertices and the c columns
        ba = (mass @ a.reshape(len(a), -1)).reshape(a.shape)
        return np.sqrt(np.maximum(np.einsum("icq,icq->q", a, ba), 0.0))
    residual, energy = norm(F - f[..., None]), norm(F)
    span = energy.max() - energy.min()
    if residual.max() <= 1e-10 * energy.max() or span <= 1e-10 * energy.max():
        raise ValueError("the diffusion curve is flat: f is (nearly) constant, or the times "
                         "do not span the smoothing")
    x, y = residual / residual.max(), (energy - energy.min()) / span
    s = np.log(times)
    dx, dy = np.gradient(x, s), np.gradient(y, s)
    ddx, ddy = np.gradient(dx, s), np.gradient(dy, s)
    speed = np.hypot(dx, dy)
    # the corner turns clockwise (right, then down): the signed curvature is negative there
    curvature = -(dx * ddy - dy * ddx) / np.maximum(speed, 1e-300) ** 3
    curvature[(speed < 0.01 * speed.max()) | (y < 0.5)] = -np.inf
    if not np.isfinite(curvature).any():
        raise ValueError("no corner on the diffusion curve before half of the energy is "
                         "gone: give earlier times")
    t = float(times[int(np.argmax(curvature))])
    return t, ScaleCurve(times, residual, energy, curvature)


__all__ = ["heat_diffuse", "heat_kernel", "optimal_diffusion_scale", "ScaleCurve", "METHODS"]
