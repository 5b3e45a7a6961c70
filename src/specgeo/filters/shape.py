"""Filters for shapes (geometry filtering, :mod:`specgeo.processing.filtering`; Vallet &
Lévy, "Spectral geometry processing with manifold harmonics", Eurographics 2008): each is 1
at λ = 0, so the centroid (the constant harmonic) stays in place."""

from __future__ import annotations

import numpy as np

from .base import ZERO_TOL, SpectralFilter


def _positive(**kw):
    for name, v in kw.items():
        if not (np.isfinite(v) and v > 0):
            raise ValueError(f"{name} must be finite and positive, got {v}")


def _order(order) -> int:
    if isinstance(order, bool) or int(order) != order or order < 1:
        raise ValueError(f"order must be an integer ≥ 1, got {order!r}")
    return int(order)


def smooth_lowpass(cutoff: float, order: int = 2) -> SpectralFilter:
    """Butterworth low-pass ``F(λ) = 1 / (1 + (λ/λ_c)^{2p})``: smooth, so every evaluator
    converges on it (an ideal step has Gibbs ringing in polynomial evaluators).

    Parameters
    ----------
    cutoff : float
        λ_c, where ``F = 1/2``; finite and > 0.
    order : int, default 2
        p ≥ 1: the steepness of the transition.

    Returns
    -------
    SpectralFilter
        One filter.

    Raises
    ------
    ValueError
        ``cutoff`` not finite and positive, or ``order`` not an integer ≥ 1.
    """
    _positive(cutoff=cutoff)
    p = _order(order)
    return SpectralFilter(lambda lam: 1.0 / (1.0 + (lam / cutoff) ** (2 * p)),
                          "smooth_lowpass", {"cutoff": float(cutoff), "order": p})


def enhance(cutoff: float, gain: float = 2.0) -> SpectralFilter:
    """Low-frequency enhancement ``F(λ) = 1 + (gain − 1)·(λ/λ_c)·e^{1 − λ/λ_c}``: 1 at λ = 0 and
    for λ ≫ λ_c, ``gain`` at λ = λ_c — the large features around frequency λ_c are
    amplified, the centroid and the fine details are kept.

    Parameters
    ----------
    cutoff : float
        λ_c, the frequency of largest gain; finite and > 0.
    gain : float, default 2.0
        ``F(λ_c)``, finite and > 0 (below 1: an attenuation).

    Returns
    -------
    SpectralFilter
        One filter.

    Raises
    ------
    ValueError
        ``cutoff`` or ``gain`` not finite and positive.
    """
    _positive(cutoff=cutoff, gain=gain)
    return SpectralFilter(lambda lam: 1.0 + (gain - 1.0) * (lam / cutoff)
                          * np.exp(1.0 - lam / cutoff),
                          "enhance", {"cutoff": float(cutoff), "gain": float(gain)})


def exaggerate(low: float, high: float, gain: float = 2.0) -> SpectralFilter:
    """Band exaggeration ``F = 1 + (gain − 1)·w(λ)`` with ``w`` a raised-cosine window in
    log λ, 0 outside ``[low, high]`` and 1 at their geometric mean (C¹ smooth):
    ``w = (1 − cos 2πs)/2``, ``s = (log λ − log low) / (log high − log low)``.

    Parameters
    ----------
    low, high : float
        The band, ``0 < low < high`` (eigenvalues).
    gain : float, default 2.0
        ``F`` at the band's geometric mean, finite and > 0.

    Returns
    -------
    SpectralFilter
        One filter.

    Raises
    ------
    ValueError
        A bound or ``gain`` not finite and positive, or ``low ≥ high``.
    """
    _positive(low=low, high=high, gain=gain)
    if not high > low:
        raise ValueError(f"need low < high, got low={low}, high={high}")
    a, b = np.log(low), np.log(high)

    def g(lam):
        s = (np.log(np.maximum(lam, ZERO_TOL)) - a) / (b - a)
        w = np.where((s >= 0) & (s <= 1), 0.5 - 0.5 * np.cos(2 * np.pi * np.clip(s, 0, 1)), 0.0)
        return 1.0 + (gain - 1.0) * w
    return SpectralFilter(g, "exaggerate", {"low": float(low), "high": float(high),
                                            "gain": float(gain)})
