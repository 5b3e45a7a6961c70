"""Time stepping for the heat equation: the low-order comparison methods of [Patanè], Table 2.

* :func:`backward_euler` — m implicit steps ``(B + (t/m) L) F_k = B F_{k−1}``, ``F₀ = f``
  (Desbrun et al. 1999; Crane et al. 2013 use one step): unconditionally stable, first
  order (error ``O(t²/m)`` for smooth f); it damps every mode less than the exact flow,
  ``(1 + tλ/m)^{−m} ≥ e^{−tλ}``, and iterated at a fixed step it smooths f towards a
  constant;
* :func:`taylor` — first-order Taylor ``B F = (B − t L) f``, i.e. ``F = (I − tL̃) f``: one mass
  solve, error ``(t²/2) L̃² f + O(t³)``, valid only for ``t λ ≪ 1`` over the spectrum of f
  (modes with ``tλ > 2`` are amplified, not damped).

Both take one time or a 1-D array of times (a trailing axis) and (n,) or (n, c) functions,
and work on the free vertices (zero at constrained ones).
"""

from __future__ import annotations

import numpy as np

from ..operators.free import free_operator
from .heat_solver import HeatSolver, _steps


def _times(t) -> tuple[np.ndarray, int | None]:
    ts = np.asarray(t, dtype=np.float64)
    if ts.ndim > 1 or ts.size == 0:
        raise ValueError(f"t must be a number or a non-empty 1-D array, got shape {ts.shape}")
    if not (np.isfinite(ts).all() and (ts > 0).all()):
        raise ValueError(f"t must be finite and positive, got {t}")
    return np.atleast_1d(ts), (None if ts.ndim == 0 else ts.size)


def backward_euler(op, f, t, steps: int = 1) -> np.ndarray:
    """``F(t)`` after ``steps`` backward-Euler steps of size ``t/steps``:
    ``(B + (t/steps) L) F_k = B F_{k−1}`` — one factorization per time
    (:class:`~specgeo.kernels.heat_solver.HeatSolver`; build one yourself to reuse it
    for many functions; M. Desbrun, M. Meyer, P. Schröder, A. H. Barr, *Implicit fairing of
    irregular meshes using diffusion and curvature flow*, SIGGRAPH 1999).

    Parameters
    ----------
    op : Operator or FreeOperator
        The operator (L, B).
    f : array_like, shape (n,) or (n, c)
        The initial function(s).
    t : float or array_like, shape (q,)
        Time(s), finite and > 0, in squared mesh units.
    steps : int, default 1
        Number of implicit steps per time.

    Returns
    -------
    numpy.ndarray
        ``F(t)``, the shape of ``f`` (plus a trailing axis of q for an array of times);
        zero at constrained vertices.

    Raises
    ------
    ValueError
        Times that are not finite and positive (or not a number or 1-D array).
    InputError
        ``steps`` not a positive integer.
    """
    steps = _steps(steps)
    A = free_operator(op)
    ts, bank = _times(t)
    f = np.asarray(f, dtype=np.float64)
    u = A.gather(f)
    out = np.empty(u.shape + (len(ts),))
    for i, ti in enumerate(ts):
        out[..., i] = HeatSolver(A, ti, steps).apply_free(u)
    return A.scatter(out if bank else out[..., 0], f.shape, bank)


def taylor(op, f, t) -> np.ndarray:
    """First-order Taylor ``B F = (B − t L) f``: ``F = f − t L̃ f`` (one mass solve for all
    times); valid only for ``tλ ≪ 1`` over the spectrum of f.

    Parameters
    ----------
    op : Operator or FreeOperator
        The operator (L, B).
    f : array_like, shape (n,) or (n, c)
        The initial function(s).
    t : float or array_like, shape (q,)
        Time(s), finite and > 0, in squared mesh units.

    Returns
    -------
    numpy.ndarray
        ``F(t)``, the shape of ``f`` (plus a trailing axis of q for an array of times);
        zero at constrained vertices.

    Raises
    ------
    ValueError
        Times that are not finite and positive (or not a number or 1-D array).
    """
    A = free_operator(op)
    ts, bank = _times(t)
    f = np.asarray(f, dtype=np.float64)
    u = A.gather(f)
    out = u[..., None] - A.apply(u)[..., None] * ts
    return A.scatter(out if bank else out[..., 0], f.shape, bank)


__all__ = ["backward_euler", "taylor"]
