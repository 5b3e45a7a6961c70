"""Heat kernel signature (Sun, Ovsjanikov & Guibas 2009; [Study] eq. 24; references §5).

``HKS(x, t) = Σ_{i ≥ 2} e^{−λ_i t} φ_i(x)²`` — the diagonal of the heat kernel, without the
constant eigenfunction φ₁ by default.  Default times: ``n`` values log-spaced from
``t₁ = 4 ln10 / λ_k`` to ``t_n = 4 ln10 / λ₂`` (λ₂ the first non-zero eigenvalue, λ_k the
largest one of the basis).

Scaled HKS divides each column by the heat trace of the eigenpairs used,
``Σ_{i ≥ start} e^{−λ_i t}`` (:func:`heat_trace`; pyFM's ``HKS(..., scaled=True)`` on the same
eigenpairs: the full trace with ``exclude_constant=False``, the trace without the zero modes
by default).  It is ``∫_M HKS(·, t)`` in the continuum, and exactly ``1ᵀ B HKS(·, t)`` for a
diagonal (lumped) mass, where ``1ᵀ B φ_i² = φ_iᵀ B φ_i = 1``; with the consistent FEM mass
the quadrature ``1ᵀ B φ_i²`` differs from 1 by the interpolation error of φ_i² (large for the
high modes: 12 % for the trace at t = 0.01 on a 162-vertex sphere).  Scaling the shape by
``s`` (``λ → λ/s²``, ``φ → φ/s``) gives ``HKS_s(x, s²t) = s⁻² HKS(x, t)`` while the trace is
unchanged, so ``area · HKS`` (scaled or not) is the scale-invariant quantity.
"""

from __future__ import annotations

import numpy as np

from .._deprecation import deprecated_signature
from ..errors import InputError, SpectrumError
from ..filters import heat
from ..spectrum.basis import Basis
from .filter_bank import check_basis, first_mode, spectral_descriptor

LN10_4 = 4.0 * np.log(10.0)


@deprecated_signature(renamed={"n": "n_times"})
def hks_times(eigenvalues, n_times: int = 100) -> np.ndarray:
    """The default HKS times: ``n_times`` values log-spaced in
    ``[4 ln10 / λ_max, 4 ln10 / λ_min⁺]`` (λ_min⁺ the smallest positive eigenvalue),
    ascending (Sun, Ovsjanikov & Guibas 2009).

    Parameters
    ----------
    eigenvalues : array_like
        The spectrum.
    n_times : int
        Number of times (≥ 1).

    Returns
    -------
    (n_times,) ndarray

    Raises
    ------
    InputError
        If ``n_times`` is not a positive integer.
    SpectrumError
        Without a positive eigenvalue, or with a single one and ``n_times > 1``.
    """
    lam = np.asarray(eigenvalues, dtype=np.float64)
    n = n_times
    if int(n) != n or n < 1:
        raise InputError(f"n_times must be a positive integer, got {n}")
    pos = lam[lam > 0]
    if len(pos) == 0:
        raise SpectrumError("no positive eigenvalue: cannot choose heat times")
    lo, hi = pos.min(), pos.max()
    if n > 1 and not hi > lo:
        raise SpectrumError(f"one distinct positive eigenvalue ({lo:g}) gives no time range; "
                         "compute more eigenpairs or pass t")
    return np.geomspace(LN10_4 / hi, LN10_4 / lo, int(n))


@deprecated_signature(renamed={"times": "t"}, keyword_only=("exclude_constant",))
def heat_trace(basis: Basis, t, *, exclude_constant: bool = True) -> np.ndarray:
    """The heat trace ``Σ_{i ≥ start} e^{−λ_i t}``: the integral of the HKS with the same
    ``exclude_constant`` (exactly ``1ᵀ B HKS`` for a lumped mass; module docstring).

    Parameters
    ----------
    basis : Basis
        The eigenpairs.
    t : float or (q,) array_like
        Heat times.
    exclude_constant : bool
        Skip the zero modes.

    Returns
    -------
    (q,) ndarray
    """
    start = first_mode(basis, exclude_constant)
    return heat(np.atleast_1d(t))(basis.eigenvalues[start:]).sum(axis=0)


@deprecated_signature(renamed={"times": "t"},
                      keyword_only=("n_times", "scaled", "exclude_constant"))
def hks(basis: Basis, t=None, *, n_times: int = 100, scaled: bool = False,
        exclude_constant: bool = True) -> np.ndarray:
    """Heat kernel signature ``HKS(x, t) = Σ_i e^{−λ_i t} φ_i(x)²`` (Sun, Ovsjanikov &
    Guibas, "A concise and provably informative multi-scale signature based on heat
    diffusion", SGP 2009); see the module docstring.

    Parameters
    ----------
    basis : Basis
        The eigenpairs.
    t : float or (q,) array_like, optional
        Heat times (default: :func:`hks_times` of the basis eigenvalues).
    n_times : int
        Number of default times.
    scaled : bool
        Divide each column by :func:`heat_trace` (scaled HKS).
    exclude_constant : bool
        Skip the zero modes.

    Returns
    -------
    (n, q) ndarray
        Column j is ``HKS(·, t_j)``.

    Raises
    ------
    InputError
        If ``scaled`` and the heat trace underflows to 0 (times too large).
    """
    t = hks_times(check_basis(basis).eigenvalues, n_times) if t is None else np.atleast_1d(
        np.asarray(t, dtype=np.float64))
    out = spectral_descriptor(basis, heat(t), exclude_constant=exclude_constant)
    if scaled:
        trace = heat_trace(basis, t, exclude_constant=exclude_constant)
        if not trace.all():
            raise InputError(f"the heat trace underflows to 0 at t = {t[trace == 0][:3]}: "
                             "times too large for scaling")
        out /= trace
    return out


__all__ = ["hks", "hks_times", "heat_trace"]
