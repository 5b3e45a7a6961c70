"""Band filters: the wave-kernel (log-normal) band-pass and the ideal low- and band-pass."""

from __future__ import annotations

import numpy as np

from .base import ZERO_TOL, SpectralFilter, _scales


def wave(e, sigma: float) -> SpectralFilter:
    """Wave-kernel (log-normal) filter ``exp(−(e − log λ)² / 2σ²)`` (M. Aubry,
    U. Schlickewei, D. Cremers, *The wave kernel signature: a quantum mechanical approach to
    shape analysis*, ICCV Workshops 2011), for one energy or a bank of energies; 0 at λ = 0.

    Parameters
    ----------
    e : float or array_like, shape (q,)
        Log-energies ``e = log λ`` at the band centres.
    sigma : float
        Band width in log λ, > 0.

    Returns
    -------
    SpectralFilter
        A bank of q filters when the scales are a (q,) array, else one filter.

    Raises
    ------
    ValueError
        ``sigma ≤ 0``, or energies that are not a number or a non-empty 1-D array.
    """
    es, q = _scales(e)
    if not sigma > 0:
        raise ValueError(f"sigma must be positive, got {sigma}")

    def g(lam):
        loglam = np.log(np.maximum(lam, ZERO_TOL))
        d = loglam[:, None] - es[None, :] if q else loglam - es
        out = np.exp(-d * d / (2.0 * sigma * sigma))
        out[lam <= ZERO_TOL] = 0.0
        return out
    return SpectralFilter(g, "wave", {"e": es, "sigma": float(sigma)}, q)


def lowpass(k: int | None = None, cutoff: float | None = None) -> SpectralFilter:
    """Ideal low-pass: keep the first ``k`` eigenpairs (rank filter, needs a spectrum) or
    the eigenvalues ``λ ≤ cutoff``.

    Parameters
    ----------
    k : int, optional
        Number of eigenpairs kept, ≥ 1 (a rank filter: ``F = 1`` on the first k entries).
    cutoff : float, optional
        Largest eigenvalue kept, ≥ 0 (``F(λ) = 1`` for ``λ ≤ cutoff``, else 0).

    Returns
    -------
    SpectralFilter
        One filter.

    Raises
    ------
    ValueError
        Neither or both of ``k`` and ``cutoff``, or either one out of range.
    """
    if k is not None and cutoff is None:
        if int(k) != k or k < 1:
            raise ValueError(f"k must be a positive integer, got {k}")
        rank = int(k)
        return SpectralFilter(lambda lam: (np.arange(len(lam)) < rank).astype(float),
                              "lowpass", {"k": rank}, rank=rank)
    if cutoff is not None and k is None:
        if not cutoff >= 0:
            raise ValueError(f"cutoff must be ≥ 0, got {cutoff}")
        return SpectralFilter(lambda lam: (lam <= cutoff).astype(float), "lowpass",
                              {"cutoff": float(cutoff)})
    raise ValueError("lowpass needs exactly one of k (a rank) and cutoff (an eigenvalue)")


def bandpass(low: float, high: float) -> SpectralFilter:
    """Ideal band-pass: 1 for ``low ≤ λ ≤ high``, else 0.

    Parameters
    ----------
    low, high : float
        The band's eigenvalue bounds, ``0 ≤ low ≤ high``.

    Returns
    -------
    SpectralFilter
        One filter.

    Raises
    ------
    ValueError
        Bounds not ordered as ``0 ≤ low ≤ high``.
    """
    if not 0 <= low <= high:
        raise ValueError(f"need 0 ≤ low ≤ high, got low={low}, high={high}")
    return SpectralFilter(lambda lam: ((lam >= low) & (lam <= high)).astype(float),
                          "bandpass", {"low": float(low), "high": float(high)})
