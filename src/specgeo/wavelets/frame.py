"""Spectral wavelet frames: a scaling function and a bank of dilated wavelet kernels.

A frame (Hammond, Vandergheynst & Gribonval 2011, "Wavelets on graphs via spectral graph
theory", §4–§8; [Zhong] §4.4.2–4.4.3) is the bank of J + 1 filters

    h(λ),  g(t_1 λ), …, g(t_J λ)        (scaling function first, t_1 > … > t_J)

with a wavelet kernel ``g`` (``g(0) = 0``, band-pass) and a low-pass ``h`` (``h(0) > 0``)
covering the eigenvalues near 0 that the wavelets miss.  Its frame bounds are the extrema of

    G(λ) = h(λ)² + Σ_j g(t_j λ)²,      A = min G,  B = max G   over λ ∈ [0, λ_max],

so that ``A ‖f‖² ≤ ‖W f‖² ≤ B ‖f‖²`` ([Zhong] eq. 4.4.18); the transform is invertible
when ``A > 0``.

Hammond's design (the SGWT toolbox defaults) is used for every kernel: with
``λ_min = λ_max / K`` (``K = 20``) the scales are log-spaced from ``t_1 = x₂/λ_min`` down to
``t_J = x₁/λ_max``, ``[x₁, x₂] = [1, 2]`` being the pass band of the kernel (the cubic part of
the abspline kernel; the Mexican hat ``x² e^{−x²}`` peaks at ``x = 1``), and
``h(λ) = γ exp(−(λ / (0.6 λ_min))⁴)`` with ``γ`` the largest value of the wavelets.
"""

from __future__ import annotations

import numpy as np
from scipy.optimize import minimize_scalar

from ..filters import SpectralFilter, abspline, mexican_hat
from ..kernels.chebyshev import lambda_max
from ..operators.base import Operator
from ..spectrum.basis import Basis

KERNELS = ("mexican_hat", "abspline")

#: points of each of the two grids (uniform and geometric) of :func:`extrema`
GRID = 4097
#: the geometric grid of :func:`extrema` starts at this fraction of the interval
GEOMETRIC_FROM = 1e-8


def _kernel(kernel) -> SpectralFilter:
    if isinstance(kernel, str):
        if kernel not in KERNELS:
            raise ValueError(f"kernel must be one of {KERNELS} or a SpectralFilter, got {kernel!r}")
        return mexican_hat(1.0) if kernel == "mexican_hat" else abspline()
    g = SpectralFilter.wrap(kernel)
    if g.is_bank or g.rank is not None:
        raise ValueError(f"the wavelet kernel must be a single λ-defined filter, got {g!r}")
    return g


def extrema(function, hi: float) -> tuple[float, float, float, float]:
    """``(min, argmin, max, argmax)`` of a scalar function of λ on ``[0, hi]``.

    Evaluated on a uniform and a geometric grid (``GRID`` points each, the geometric one
    from ``GEOMETRIC_FROM·hi``), then each extremum refined by bounded Brent search between
    the grid neighbours of the best grid point.  Exact to rounding for an extremum whose
    basin spans several grid spacings (``hi/4096`` uniformly, 0.45 % relative near 0); the
    refined value is never worse than the grid value.

    Parameters
    ----------
    function : callable
        ``λ ↦ value``, vectorized over a 1-D array of λ.
    hi : float
        The interval's upper end, finite and > 0.

    Returns
    -------
    tuple of float
        ``(min, argmin, max, argmax)``.

    Raises
    ------
    ValueError
        ``hi`` not finite and positive.
    """
    if not (np.isfinite(hi) and hi > 0):
        raise ValueError(f"the interval end must be finite and positive, got {hi}")
    x = np.union1d(np.linspace(0.0, hi, GRID), np.geomspace(GEOMETRIC_FROM * hi, hi, GRID))
    y = np.asarray(function(x), dtype=np.float64)
    out = []
    for sign in (1.0, -1.0):
        i = int(np.argmin(sign * y))
        lo_, hi_ = x[max(i - 1, 0)], x[min(i + 1, len(x) - 1)]
        res = minimize_scalar(lambda s: sign * float(function(np.array([s]))[0]),
                              bounds=(lo_, hi_), method="bounded",
                              options={"xatol": 1e-14 * hi})
        best = (res.x, sign * res.fun) if res.fun < sign * y[i] else (x[i], y[i])
        out += [float(best[1]), float(best[0])]
    return out[0], out[1], out[2], out[3]


def _lmax(lmax) -> float:
    if isinstance(lmax, Basis):
        return float(lmax.eigenvalues.max())
    if isinstance(lmax, Operator):
        return float(lambda_max(lmax))
    value = float(lmax)
    if not (np.isfinite(value) and value > 0):
        raise ValueError(f"lmax must be finite and positive, got {lmax}")
    return value


class WaveletFrame:
    """A scaling function ``h`` and wavelets ``g(t_j λ)`` designed for ``[0, lmax]``.

    Parameters
    ----------
    kernel : "mexican_hat", "abspline" or SpectralFilter
        The wavelet kernel ``g`` at scale 1 (a single λ-defined filter).
    scaling : SpectralFilter or callable
        The scaling function ``h`` (a single λ-defined filter).
    scales : array_like, shape (J,)
        The wavelet scales ``t_j`` > 0.
    lmax : float, Basis or Operator
        The spectrum's upper end (a Basis: its largest eigenvalue; an Operator:
        :func:`~specgeo.kernels.chebyshev.lambda_max`).

    Raises
    ------
    ValueError
        An unknown or bank/rank kernel or scaling function, bad scales, or a bad ``lmax``.

    Attributes
    ----------
    kernel : SpectralFilter   the wavelet kernel ``g`` at scale 1
    scaling : SpectralFilter  the scaling function ``h``
    scales : (J,) array       ``t_1 > … > t_J``
    lmax : float              the upper end of the spectrum the frame was designed for
    filter : SpectralFilter   the bank of J + 1 filters ``[h, g(t_1·), …, g(t_J·)]``
    """

    def __init__(self, kernel, scaling, scales, lmax: float):
        self.kernel = _kernel(kernel)
        self.scaling = SpectralFilter.wrap(scaling)
        if self.scaling.is_bank or self.scaling.rank is not None:
            raise ValueError(f"the scaling function must be a single λ-defined filter, "
                             f"got {self.scaling!r}")
        t = np.atleast_1d(np.asarray(scales, dtype=np.float64))
        if t.ndim != 1 or len(t) == 0 or not np.all(np.isfinite(t) & (t > 0)):
            raise ValueError(f"scales must be a non-empty 1-D array of positive numbers, "
                             f"got {scales}")
        self.scales = t
        self.lmax = _lmax(lmax)
        self.wavelets = self.kernel.bank(t)
        h, w = self.scaling, self.wavelets
        self.filter = SpectralFilter(lambda lam: np.column_stack([h(lam), w(lam)]),
                                     "wavelet-frame", {"kernel": self.kernel.name, "scales": t,
                                                       "lmax": self.lmax}, size=len(t) + 1)

    @property
    def size(self) -> int:
        """J + 1: the scaling function and the J wavelets."""
        return self.filter.size

    def G(self, eigenvalues) -> np.ndarray:
        """``G(λ) = h(λ)² + Σ_j g(t_j λ)²`` (the frame operator ``W*W = G(L̃)``)."""
        return np.square(self.filter(eigenvalues)).sum(axis=1)

    def __repr__(self) -> str:
        return (f"WaveletFrame({self.kernel.name}, J={len(self.scales)}, "
                f"scales={np.array2string(self.scales, precision=3)}, lmax={self.lmax:.4g})")


def wavelet_bank(lmax, n_scales: int = 4, kernel="mexican_hat", lpfactor: float = 20.0,
                 band: tuple[float, float] = (1.0, 2.0), scaling_width: float = 0.6,
                 gamma: float | None = None) -> WaveletFrame:
    """Hammond's frame design for the spectrum ``[0, lmax]`` (see the module docstring).

    Parameters
    ----------
    lmax : float, Basis or Operator
        Upper end of the spectrum: a number, the largest eigenvalue of a Basis (the
        truncated transform sees only those), or ``lambda_max(op)`` of an Operator (needs
        :mod:`specgeo.kernels.chebyshev`).
    n_scales : int
        J, the number of wavelet scales.
    kernel : "mexican_hat", "abspline" or a SpectralFilter
        The wavelet kernel ``g`` at scale 1: [Zhong]'s ``x² e^{−x²}``, Hammond's
        :func:`abspline`, or any single filter.
    lpfactor : float
        K in ``λ_min = lmax / K``, the lower end covered by wavelets.
    band : (x₁, x₂)
        Scales run from ``t_1 = x₂/λ_min`` down to ``t_J = x₁/λ_max``.
    scaling_width : float
        ``h(λ) = γ exp(−(λ / (scaling_width·λ_min))⁴)``.
    gamma : float or None
        ``h(0)``; by default the largest value of the wavelets on ``[0, lmax]``.

    Example::

        frame = wavelet_bank(basis, n_scales=4)
        c = wavelet_transform(basis, frame, f)          # (n, 5)
    """
    lm = _lmax(lmax)
    if int(n_scales) != n_scales or n_scales < 1:
        raise ValueError(f"n_scales must be a positive integer, got {n_scales}")
    if not lpfactor > 1:
        raise ValueError(f"lpfactor must be > 1, got {lpfactor}")
    x1, x2 = (float(b) for b in band)
    if not 0 < x1 <= x2:
        raise ValueError(f"band must be (x1, x2) with 0 < x1 ≤ x2, got {band}")
    if not scaling_width > 0:
        raise ValueError(f"scaling_width must be positive, got {scaling_width}")
    lmin = lm / lpfactor
    scales = np.geomspace(x2 / lmin, x1 / lm, int(n_scales))
    g = _kernel(kernel)
    if gamma is None:
        bank = g.bank(scales)
        gamma = extrema(lambda lam: bank(lam).max(axis=1), lm)[2]
    if not (np.isfinite(gamma) and gamma > 0):
        raise ValueError(f"gamma (h(0)) must be finite and positive, got {gamma}")
    width, gam = scaling_width * lmin, float(gamma)
    h = SpectralFilter(lambda lam: gam * np.exp(-((lam / width) ** 4)), "scaling",
                       {"gamma": gam, "width": width})
    return WaveletFrame(g, h, scales, lm)


def frame_bounds(frame: WaveletFrame, over=None) -> tuple[float, float]:
    """Frame bounds ``(A, B)``: the extrema of ``G(λ) = h(λ)² + Σ_j g(t_j λ)²``.

    ``over`` is ``None`` (the interval ``[0, frame.lmax]``), a number (``[0, over]``) —
    both by :func:`extrema`, exact to rounding for extrema wider than ``over/4096`` — or a
    Basis: the exact bounds of the transform on it, the extrema of G over its eigenvalues
    (attained by the eigenvectors: ``‖W φ_i‖² = G(λ_i)``).

    Parameters
    ----------
    frame : WaveletFrame
        The frame.
    over : None, float or Basis, optional
        Where to take the extrema (above).

    Returns
    -------
    tuple of float
        ``(A, B)``, with ``A ‖f‖² ≤ ‖W f‖² ≤ B ‖f‖²``.
    """
    if isinstance(over, Basis):
        values = frame.G(over.eigenvalues)
        return float(values.min()), float(values.max())
    hi = frame.lmax if over is None else float(over)
    lo, _, high, _ = extrema(frame.G, hi)
    return lo, high
