"""Wave kernel signature (Aubry, Schlickewei & Cremers 2011; [Study] eq. 25; references §5).

``WKS(x, e) = C_e Σ_{i ≥ 2} φ_i(x)² exp(−(e − log λ_i)² / 2σ²)``,
``C_e = (Σ_{i ≥ 2} exp(−(e − log λ_i)² / 2σ²))⁻¹``, so ``∫_M WKS(·, e) dB = 1``.

Default energies (pyFM's ``auto_WKS``, the recipe of Aubry et al.): with
``e_min = log λ₂``, ``e_max = log λ_k`` (λ₂ the first non-zero eigenvalue) and ``q`` energies,
``σ = variance · (e_max − e_min) / q`` and the energies are ``q`` values evenly spaced in
``[e_min + 2σ, e_max − 2σ]``.  The wave filter vanishes at λ = 0, so the constant
eigenfunctions never contribute.
"""

from __future__ import annotations

import numpy as np

from .._deprecation import deprecated_signature
from ..errors import InputError, SpectrumError
from ..filters import wave
from ..spectrum.basis import Basis
from .filter_bank import check_basis, spectral_descriptor


def _log_range(eigenvalues) -> tuple[float, float]:
    lam = np.asarray(eigenvalues, dtype=np.float64)
    pos = lam[lam > 0]
    if len(pos) < 2 or not pos.max() > pos.min():
        raise SpectrumError("the WKS needs at least two distinct positive eigenvalues")
    return float(np.log(pos.min())), float(np.log(pos.max()))


@deprecated_signature(renamed={"n": "n_energies"}, keyword_only=("variance",))
def wks_energies(eigenvalues, n_energies: int = 100, *,
                 variance: float = 7.0) -> tuple[np.ndarray, float]:
    """The default WKS energies and width for these eigenvalues (see module docstring).

    Parameters
    ----------
    eigenvalues : array_like
        The spectrum (at least two distinct positive eigenvalues).
    n_energies : int
        Number of energies.
    variance : float
        The width factor, in ``(0, n_energies / 4)``.

    Returns
    -------
    energies : (n_energies,) ndarray
    sigma : float

    Raises
    ------
    InputError
        On a bad count or variance.
    SpectrumError
        With fewer than two distinct positive eigenvalues.
    """
    n = n_energies
    if int(n) != n or n < 1:
        raise InputError(f"n_energies must be a positive integer, got {n}")
    if not 0 < variance < n / 4:
        raise InputError(f"variance must be in (0, n/4) = (0, {n / 4:g}) so that the energy "
                         f"range [e_min + 2σ, e_max − 2σ] is not empty, got {variance}")
    e_min, e_max = _log_range(eigenvalues)
    sigma = variance * (e_max - e_min) / n
    return np.linspace(e_min + 2 * sigma, e_max - 2 * sigma, int(n)), sigma


@deprecated_signature(keyword_only=("n_energies", "sigma", "variance"))
def wks(basis: Basis, energies=None, *, n_energies: int = 100, sigma: float | None = None,
        variance: float = 7.0) -> np.ndarray:
    """Wave kernel signature (Aubry, Schlickewei & Cremers, "The wave kernel signature: a
    quantum mechanical approach to shape analysis", ICCV Workshops 2011); see the module
    docstring.

    Parameters
    ----------
    basis : Basis
        The eigenpairs.
    energies : (q,) array_like, optional
        Log-energies (default :func:`wks_energies`).
    n_energies : int
        Number of default energies.
    sigma : float, optional
        Width, replacing the default ``variance · (log λ_k − log λ₂) / q``.
    variance : float
        The default width factor.

    Returns
    -------
    (n, q) ndarray
        Column j is ``WKS(·, e_j)``.

    Raises
    ------
    InputError
        On non-finite energies, or energies so far from the spectrum that the
        normalization is infinite.
    """
    e_min, e_max = _log_range(check_basis(basis).eigenvalues)
    if energies is None:
        e, s = wks_energies(basis.eigenvalues, n_energies, variance=variance)
    else:
        e = np.atleast_1d(np.asarray(energies, dtype=np.float64))
        if e.ndim != 1 or not np.isfinite(e).all():
            raise InputError("energies must be a finite 1-D array")
        s = variance * (e_max - e_min) / len(e)
    s = s if sigma is None else float(sigma)
    g = wave(e, s)
    norm = g(basis.eigenvalues).sum(axis=0)
    if not norm.all():
        raise InputError(f"C_e is infinite: energies {e[norm == 0][:3]} lie too far from the "
                         f"log-spectrum [{e_min:.3g}, {e_max:.3g}] for σ = {s:.3g}")
    return spectral_descriptor(basis, g) / norm


__all__ = ["wks", "wks_energies"]
