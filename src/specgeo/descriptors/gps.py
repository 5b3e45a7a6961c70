"""Global point signature (Rustamov 2007; references §5).

``GPS(x) = (φ_i(x) / √λ_i)_{i ≥ 2}``.  With all eigenpairs,
``GPS(x)·GPS(y) = Σ_{i ≥ 2} φ_i(x) φ_i(y) / λ_i = G(x, y)``, the Green's function of the
Laplace–Beltrami operator on mean-zero functions: ``u = ∫ G(·, y) f(y) dB(y)`` solves
``L u = B f`` with ``∫ u dB = 0`` for every ``f`` with ``∫ f dB = 0``.  Eigenvectors are
defined up to sign (and rotation inside repeated eigenvalues), so only such products, not
the coordinates, are intrinsic.
"""

from __future__ import annotations

import numpy as np

from ..errors import InputError
from ..filters import gps as gps_filter
from ..kernels.truncated import embedding
from ..spectrum.basis import Basis
from .filter_bank import first_mode


def gps(basis: Basis, k: int | None = None) -> np.ndarray:
    """Global point signature ``GPS(x) = (φ_i(x)/√λ_i)_{i ≥ 2}`` (Rustamov 2007,
    "Laplace–Beltrami eigenfunctions for deformation invariant shape representation",
    SGP 2007).

    Parameters
    ----------
    basis : Basis
        The eigenpairs; the zero modes are skipped.
    k : int, optional
        Number of coordinates (default: every non-constant eigenpair of the basis).

    Returns
    -------
    (n, k) ndarray

    Raises
    ------
    InputError
        If ``k`` is not in ``[1, non-constant eigenpairs]``.
    SpectrumError
        If the basis holds only zero modes.
    """
    start = first_mode(basis, exclude_constant=True)
    coords = embedding(basis, gps_filter(), start=start)
    if k is None:
        return coords
    if int(k) != k or not 1 <= k <= coords.shape[1]:
        raise InputError(f"k must be an integer in [1, {coords.shape[1]}] (non-constant "
                         f"eigenpairs of the basis), got {k}")
    return coords[:, :int(k)]


__all__ = ["gps"]
