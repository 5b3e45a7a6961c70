"""Inverse powers ``λ^{−p}`` (0 at λ = 0): the biharmonic, commute-time and GPS filters."""

from __future__ import annotations

import numpy as np

from .base import ZERO_TOL, SpectralFilter


def _inverse_power(p: float, name: str) -> SpectralFilter:
    def g(lam):
        out = np.zeros_like(lam)
        nz = lam > ZERO_TOL
        out[nz] = lam[nz] ** (-p)
        return out
    return SpectralFilter(g, name, {"power": -p})


def biharmonic() -> SpectralFilter:
    """Biharmonic filter ``λ⁻¹`` (Lipman et al. 2010): ``d² = Σ λ_i⁻² (φ_i(p) − φ_i(q))²``;
    0 at λ = 0."""
    return _inverse_power(1.0, "biharmonic")


def commute_time() -> SpectralFilter:
    """Commute-time filter ``λ^{-1/2}``: ``d² = Σ λ_i⁻¹ (φ_i(p) − φ_i(q))²``; 0 at λ = 0."""
    return _inverse_power(0.5, "commute_time")


def gps() -> SpectralFilter:
    """Global point signature filter ``λ^{-1/2}`` (Rustamov 2007); 0 at λ = 0."""
    return _inverse_power(0.5, "gps")
