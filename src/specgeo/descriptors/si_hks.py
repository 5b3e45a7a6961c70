"""Scale-invariant heat kernel signature (Bronstein & Kokkinos 2010; references §5).

Sample ``t = α^τ`` on a uniform grid of τ, take ``h(τ) = log HKS(x, α^τ)``, its discrete
derivative ``ḣ(τ_j) = h(τ_{j+1}) − h(τ_j)``, and keep the magnitudes of the ``n_freq`` lowest
frequencies (DC included) of its discrete Fourier transform.

Why it is scale invariant: scaling the shape by ``s`` gives ``HKS_s(x, t) = s⁻² HKS(x, t/s²)``,
i.e. ``h_s(τ) = h(τ − 2 log_α s) − 2 log s``.  The derivative removes the constant and the
shift in τ leaves ``|DFT|`` unchanged, exactly when the shift is a whole number of samples
and ``ḣ`` vanishes at both ends of the window (no wrap-around).  This holds when the window
reaches past ``1/λ_k`` (where the truncated HKS is flat) and past ``1/λ₂`` (where it tends
to the constant term ``1/A``) — which is why the constant eigenfunction is *kept* here:
without it ``log HKS → −λ₂ t`` and the derivative grows without bound.

The default grid follows the spectrum, not the units: 640 samples in steps of 1/16 from
``τ₀ = log_α(10⁻²/λ_k)`` (λ_k the largest eigenvalue of the basis), i.e. with α = 2 forty
octaves of t from ``10⁻²/λ_k`` up, which has ḣ ≈ 0 at both ends whenever
``λ_k/λ₂ ≲ 3·10⁸``.  Scaling the shape then scales every sampled time with it, so the
descriptor is invariant exactly (not only for whole-sample shifts), at any size of the
shape; an earlier fixed grid (t from 6·10⁻⁸ to 6·10⁴) silently failed for shapes far from
unit area.  A given ``log_t`` grid is used as it is.
"""

from __future__ import annotations

import numpy as np

from .._deprecation import deprecated_signature
from ..errors import InputError, SpectrumError
from ..spectrum.basis import Basis
from .hks import hks

#: the default τ grid relative to its start τ₀ (see the module docstring)
DEFAULT_TAU = np.arange(0.0, 40.0, 1.0 / 16.0)
#: the default grid starts at t = DEFAULT_START / λ_k
DEFAULT_START = 1e-2


def default_tau(basis: Basis, alpha: float = 2.0) -> np.ndarray:
    """The default τ grid of a basis: :data:`DEFAULT_TAU` shifted to ``log_α(10⁻²/λ_k)``."""
    top = float(np.max(basis.eigenvalues))
    if not top > 0:
        raise SpectrumError("the SI-HKS default grid needs a positive eigenvalue")
    return DEFAULT_TAU + np.log(DEFAULT_START / top) / np.log(alpha)


@deprecated_signature(renamed={"tau": "log_t"}, keyword_only=("alpha", "log_t", "n_freq"))
def si_hks(basis: Basis, *, alpha: float = 2.0, log_t=None, n_freq: int = 6) -> np.ndarray:
    """Scale-invariant HKS ``|DFT_τ(Δ_τ log HKS(x, α^τ))|`` at the lowest ``n_freq``
    frequencies (Bronstein & Kokkinos, "Scale-invariant heat kernel signatures for
    non-rigid shape recognition", CVPR 2010); the HKS keeps the constant modes.

    Parameters
    ----------
    basis : Basis
        The eigenpairs.
    alpha : float
        The log base (> 1): ``t = α^τ``.
    log_t : (m,) array_like, optional
        The uniform, increasing grid of τ = log_α t (default :func:`default_tau`, module
        docstring).
    n_freq : int
        Number of frequencies kept, in ``[1, m // 2]``.

    Returns
    -------
    (n, n_freq) ndarray

    Raises
    ------
    InputError
        On ``alpha ≤ 1``, a non-uniform or too short grid, a bad ``n_freq``, or an HKS
        that vanishes (log undefined).
    """
    if not (np.isfinite(alpha) and alpha > 1):
        raise InputError(f"alpha must be a finite number > 1, got {alpha}")
    tau = default_tau(basis, alpha) if log_t is None else np.asarray(log_t, dtype=np.float64)
    if tau.ndim != 1 or len(tau) < 3:
        raise InputError("log_t must be a 1-D grid of at least 3 values")
    step = np.diff(tau)
    if not (step[0] > 0 and np.allclose(step, step[0], rtol=1e-9, atol=0)):
        raise InputError("log_t must be increasing and uniformly spaced (the DFT needs it)")
    n_bins = len(tau) // 2  # rfft of the len(tau) − 1 differences has ⌊(len−1)/2⌋ + 1 bins
    if int(n_freq) != n_freq or not 1 <= n_freq <= n_bins:
        raise InputError(f"n_freq must be an integer in [1, {n_bins}], got {n_freq}")
    h = hks(basis, t=alpha**tau, exclude_constant=False)
    if not (h > 0).all():
        raise InputError("the HKS vanishes at some vertex and time (a basis without zero "
                         "modes, e.g. Dirichlet, or times too large): log HKS is undefined")
    return np.abs(np.fft.rfft(np.diff(np.log(h), axis=1), axis=1))[:, :int(n_freq)]


__all__ = ["si_hks", "default_tau", "DEFAULT_TAU"]
