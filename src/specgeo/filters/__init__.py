"""Spectral filters ``g(λ)``: the one idea behind kernels, descriptors, distances and wavelets.

Everything in specgeo that "filters the spectrum" (references §3) takes a
:class:`SpectralFilter`::

    operator     g(L̃) f        = Φ g(Λ) Φᵀ B f
    kernel       K_g(x, y)     = Σ_i g(λ_i) φ_i(x) φ_i(y)
    descriptor   desc_g(x)     = Σ_i g(λ_i) φ_i(x)²
    distance     d_g(p, q)²    = Σ_i g(λ_i)² (φ_i(p) − φ_i(q))²
    embedding    x ↦ (g(λ_i) φ_i(x))_i

A filter may be a *bank* of ``q`` filters (one per scale, energy or band): it then maps
``(k,)`` eigenvalues to a ``(k, q)`` array.  Filters are evaluated on eigenvalues by the
truncated evaluator and on the interval ``[0, λ_max]`` by the spectrum-free ones, so a
filter must be defined for every λ ≥ 0; filters singular at 0 (``λ^{-p}``) are 0 there,
which drops the constant (null-space) eigenfunctions.

Example::

    g = heat([0.01, 0.1, 1.0])      # a bank of three heat filters
    g(np.array([0.0, 2.0]))         # → (2, 3) array

The filters live one family per module (as in PyGSP): :mod:`.base` (the type),
:mod:`.evolution` (heat, diffusion, Schrödinger), :mod:`.inverse_power` (biharmonic,
commute time, GPS), :mod:`.bands` (wave, low-pass, band-pass), :mod:`.wavelets` (Mexican
hat, abspline) and :mod:`.shape` (the geometry-filtering presets).
"""

from .bands import bandpass, lowpass, wave
from .base import ZERO_TOL, SpectralFilter
from .evolution import diffusion, heat, schrodinger
from .inverse_power import biharmonic, commute_time, gps
from .shape import enhance, exaggerate, smooth_lowpass
from .wavelets import abspline, mexican_hat

__all__ = ["SpectralFilter", "heat", "diffusion", "biharmonic", "commute_time", "gps", "wave",
           "mexican_hat", "lowpass", "bandpass", "schrodinger", "ZERO_TOL", "abspline",
           "smooth_lowpass", "enhance", "exaggerate"]
