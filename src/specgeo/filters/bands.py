"""Band filters: the wave-kernel (log-normal) band-pass and the ideal low- and band-pass."""

from __future__ import annotations

import numpy as np

from .base import ZERO_TOL, SpectralFilter, _scales


def wave(e, sigma: float) -> SpectralFilter:
    """Wave-kernel (log-normal) filter ``exp(−(e − log λ)² / 2σ²)`` (Aubry et al. 2011), for
    one energy or a bank of energies; 0 at λ = 0."""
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
    the eigenvalues ``λ ≤ cutoff``."""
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
    """Ideal band-pass: 1 for ``low ≤ λ ≤ high``, else 0."""
    if not 0 <= low <= high:
        raise ValueError(f"need 0 ≤ low ≤ high, got low={low}, high={high}")
    return SpectralFilter(lambda lam: ((lam >= low) & (lam <= high)).astype(float),
                          "bandpass", {"low": float(low), "high": float(high)})
