"""Wavelet kernels: the Mexican hat ``(tλ)² e^{−(tλ)²}`` and Hammond's abspline (the two
kernels of :func:`specgeo.wavelets.wavelet_bank`)."""

from __future__ import annotations

import numpy as np

from .base import SpectralFilter, _outer, _positive, _scales


def mexican_hat(t) -> SpectralFilter:
    """Mexican-hat wavelet kernel ``g(tλ) = (tλ)² exp(−(tλ)²)`` (M. Zhong, *Harmonic Shape
    Analysis: From Fourier to Wavelets*, §4.4), one scale or a bank of scales; peaks at
    ``λ = 1/t``, 0 at λ = 0.

    Parameters
    ----------
    t : float or array_like, shape (q,)
        Scale(s), finite and > 0, in squared mesh units.

    Returns
    -------
    SpectralFilter
        A bank of q filters when the scales are a (q,) array, else one filter.

    Raises
    ------
    ValueError
        A scale that is not finite and positive.
    """
    ts, q = _scales(t)
    _positive("t", ts)

    def g(lam):
        x = _outer(lam, ts)
        return x * x * np.exp(-x * x)
    return SpectralFilter(g, "mexican_hat", {"t": ts}, q)


def abspline(alpha: float = 2.0, beta: float = 2.0, x1: float = 1.0,
             x2: float = 2.0) -> SpectralFilter:
    """Hammond's wavelet kernel (2011, §8.1): ``x^α x₁^{−α}`` below ``x₁``, ``x^{−β} x₂^β``
    above ``x₂`` and the cubic ``s(x)`` in between matching both pieces' values and slopes
    (``s = −5 + 11x − 6x² + x³`` for the defaults); a single filter at scale 1 (D. K.
    Hammond, P. Vandergheynst, R. Gribonval, *Wavelets on graphs via spectral graph theory*,
    Applied and Computational Harmonic Analysis 2011).

    Parameters
    ----------
    alpha : float, default 2.0
        Exponent of the rise below ``x1``, > 0.
    beta : float, default 2.0
        Exponent of the decay above ``x2``, > 0.
    x1, x2 : float, default 1.0, 2.0
        The ends of the cubic piece, ``0 < x1 < x2``.

    Returns
    -------
    SpectralFilter
        One filter.

    Raises
    ------
    ValueError
        A parameter out of range.
    """
    if not (alpha > 0 and beta > 0 and 0 < x1 < x2):
        raise ValueError(f"abspline needs alpha > 0, beta > 0 and 0 < x1 < x2, got "
                         f"alpha={alpha}, beta={beta}, x1={x1}, x2={x2}")
    # s(x) = Σ c_k x^k with s(x₁) = 1, s(x₂) = 1, s'(x₁) = α/x₁, s'(x₂) = −β/x₂
    rows = [[1, x1, x1**2, x1**3], [1, x2, x2**2, x2**3],
            [0, 1, 2 * x1, 3 * x1**2], [0, 1, 2 * x2, 3 * x2**2]]
    c = np.linalg.solve(np.array(rows, float), [1.0, 1.0, alpha / x1, -beta / x2])

    def g(lam):
        lam = np.asarray(lam, dtype=np.float64)
        low, high = lam < x1, lam > x2
        out = np.polynomial.polynomial.polyval(lam, c)
        out[low] = (lam[low] / x1) ** alpha
        out[high] = (x2 / lam[high]) ** beta
        return out
    return SpectralFilter(g, "abspline", {"alpha": float(alpha), "beta": float(beta),
                                          "x1": float(x1), "x2": float(x2)})
