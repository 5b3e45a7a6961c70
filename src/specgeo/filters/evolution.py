"""Evolution filters: heat ``e^{−tλ}`` (and its distance name, diffusion) and the
Schrödinger propagator ``e^{−iλt}``."""

from __future__ import annotations

import numpy as np

from .base import SpectralFilter, _outer, _positive, _scales


def heat(t) -> SpectralFilter:
    """Heat filter ``g(λ) = exp(−tλ)`` (one time or a bank of times): ``g(L̃) f`` solves the
    heat equation ``∂u/∂t = −L̃u`` from ``u(0) = f``.

    Parameters
    ----------
    t : float or array_like, shape (q,)
        Time(s), finite and > 0, in squared mesh units.

    Returns
    -------
    SpectralFilter
        A bank of q filters when the scales are a (q,) array, else one filter.

    Raises
    ------
    ValueError
        A time that is not finite and positive.
    """
    ts, q = _scales(t)
    _positive("t", ts)
    return SpectralFilter(lambda lam: np.exp(-_outer(lam, ts)), "heat", {"t": ts}, q)


def diffusion(t) -> SpectralFilter:
    """Diffusion-distance filter ``exp(−tλ)`` (R. R. Coifman, S. Lafon, *Diffusion maps*,
    Applied and Computational Harmonic Analysis 2006): as :func:`heat`, named for
    distances, where ``d_t² = Σ e^{−2tλ_i} (φ_i(p) − φ_i(q))²``.

    Parameters
    ----------
    t : float or array_like, shape (q,)
        Time(s), finite and > 0, in squared mesh units.

    Returns
    -------
    SpectralFilter
        A bank of q filters when the scales are a (q,) array, else one filter.

    Raises
    ------
    ValueError
        A time that is not finite and positive.
    """
    f = heat(t)
    f.name = "diffusion"
    return f


def schrodinger(t) -> SpectralFilter:
    """Schrödinger evolution ``g(λ) = exp(−iλt)`` (complex; one time or a bank of times).

    ``ψ(t) = g(L̃) ψ(0)`` solves ``i ∂ψ/∂t = L̃ψ`` (the free Schrödinger equation on the
    surface, ħ = 2m = 1); ``|g| = 1``, so the evolution is unitary in the B-inner product,
    ``‖ψ(t)‖_B = ‖ψ(0)‖_B``, and ``g(−t) = ḡ(t)`` runs it backwards (Aubry, Schlickewei &
    Cremers, "The wave kernel signature: a quantum mechanical approach to shape analysis",
    ICCV Workshops 2011, build the WKS from these states).  Evaluated by the truncated
    evaluator or by Chebyshev (Tal-Ezer & Kosloff, "An accurate and efficient scheme for
    propagating the time dependent Schrödinger equation", J. Chem. Phys. 81, 1984), whose
    order grows like ``t·λ_max/2``.

    Parameters
    ----------
    t : float or array_like, shape (q,)
        Time(s), any finite real (negative: backwards).

    Returns
    -------
    SpectralFilter
        A complex-valued filter (a bank of q when ``t`` is an array).

    Raises
    ------
    ValueError
        A time that is not finite.
    """
    ts, q = _scales(t)
    if not np.all(np.isfinite(ts)):
        raise ValueError(f"t must be finite, got {ts}")
    return SpectralFilter(lambda lam: np.exp(-1j * _outer(lam, ts)), "schrodinger", {"t": ts},
                          q, complex_valued=True)
