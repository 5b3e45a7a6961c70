"""Evaluating spectral filters ``g(L̃) f`` and heat diffusion (references §3–4).

* :mod:`.truncated` — through the first k eigenpairs of a :class:`~specgeo.spectrum.Basis`;
* spectrum-free, on an :class:`~specgeo.operators.Operator`: :mod:`.chebyshev` (polynomial,
  any smooth filter), :mod:`.krylov` (Lanczos projection), :mod:`.rational` (Padé–Chebyshev,
  heat), :mod:`.stepping` (backward Euler, Taylor: the low-order baselines);
* :mod:`.heat_solver` — :class:`HeatSolver`, backward-Euler heat flow with its factorization
  kept for many right-hand sides (and the one-shot :func:`heat_solve`);
* :mod:`.heat` — ``heat_diffuse``, ``heat_kernel``, ``optimal_diffusion_scale`` over all of
  them;
* :mod:`.multiresolution` — the heat kernel on a hierarchy of simplified meshes (Vaxman et al.
  2010).

:func:`apply_filter` picks the evaluator from the source.
"""

from ..filters import SpectralFilter
from ..operators.base import Operator
from ..spectrum.basis import Basis
from . import truncated
from .chebyshev import (ChebyshevFilter, chebyshev_apply, chebyshev_coefficients,
                        chebyshev_order, lambda_max)
from .heat import ScaleCurve, heat_diffuse, heat_kernel, optimal_diffusion_scale
from .heat_solver import HeatSolver, heat_solve
from .krylov import krylov_apply, krylov_heat
from .multiresolution import MultiresolutionHeatKernel
from .stepping import backward_euler, taylor

FILTER_METHODS = ("auto", "truncated", "chebyshev", "krylov", "pade")


def _heat_times(g):
    """The times of a :func:`~specgeo.filters.heat` / ``diffusion`` filter, else ``None``."""
    if getattr(g, "name", None) in ("heat", "diffusion") and "t" in getattr(g, "params", {}):
        return g.params["t"]
    return None


def apply_filter(source, g, f, method: str = "auto", **opts):
    """``g(L̃) f`` by the evaluator suited to ``source``.

    * a :class:`~specgeo.spectrum.Basis`: ``"truncated"`` (:func:`truncated.apply`,
      ``Φ g(Λ) Φᵀ B f``);
    * an :class:`~specgeo.operators.Operator`: ``"auto"`` is ``"pade"`` for heat/diffusion
      filters (rational, any t) and ``"chebyshev"`` otherwise; ``"krylov"`` on request;
      ``"pade"`` accepts heat/diffusion filters only.

    Parameters
    ----------
    source : Basis or Operator
        Eigenpairs (truncated evaluation) or the operator (spectrum-free evaluation).
    g : SpectralFilter or callable
        The filter ``g(λ)``, or a bank of q filters.
    f : array_like, shape (n,) or (n, c)
        The function(s) to filter.
    method : {"auto", "truncated", "chebyshev", "krylov", "pade"}, default "auto"
        The evaluator (see above).
    **opts
        Passed to the evaluator (e.g. ``tol``, ``order``).

    Returns
    -------
    numpy.ndarray
        ``g(L̃) f``, the shape of ``f`` (a bank adds a trailing axis of size q; complex for a
        complex filter).

    Raises
    ------
    TypeError
        ``source`` is neither a Basis nor an Operator.
    ValueError
        An unknown method, or a method that does not fit ``source`` or ``g``.
    """
    if method not in FILTER_METHODS:
        raise ValueError(f"method must be one of {FILTER_METHODS}, got {method!r}")
    if isinstance(source, Basis):
        if method not in ("auto", "truncated"):
            raise ValueError(f"method {method!r} needs an Operator, not a Basis")
        return truncated.apply(source, g, f, **opts)
    if not isinstance(source, Operator):
        raise TypeError(f"source must be a Basis or an Operator, got {type(source).__name__}")
    if method == "truncated":
        raise ValueError("method 'truncated' needs a Basis (eigenpairs), not an Operator")
    g = SpectralFilter.wrap(g)
    times = _heat_times(g)
    if method == "auto":
        method = "pade" if times is not None else "chebyshev"
    if method == "pade":
        if times is None:
            raise ValueError(f"method 'pade' evaluates heat filters only, got {g.name!r}")
        return heat_diffuse(source, f, times, method="pade", **opts)
    run = chebyshev_apply if method == "chebyshev" else krylov_apply
    return run(source, g, f, **opts)


__all__ = ["truncated", "apply_filter", "heat_diffuse", "heat_kernel", "optimal_diffusion_scale",
           "ScaleCurve", "lambda_max", "chebyshev_coefficients", "chebyshev_order",
           "chebyshev_apply", "ChebyshevFilter", "krylov_apply", "krylov_heat",
           "backward_euler", "taylor", "FILTER_METHODS", "MultiresolutionHeatKernel",
           "HeatSolver", "heat_solve"]
