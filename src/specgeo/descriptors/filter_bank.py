"""The generic spectral point descriptor ``desc_g(x) = Σ_i g(λ_i) φ_i(x)²`` (references §3,
§5): the diagonal of the kernel of a filter (bank) ``g``.

HKS, WKS and the learned descriptors of Litman & Bronstein (2014) are this diagonal for a
particular bank of filters; every descriptor of :mod:`specgeo.descriptors` is built on it.
"""

from __future__ import annotations

import numpy as np

from .._deprecation import deprecated_signature
from ..errors import SpectrumError
from ..kernels.truncated import diagonal, zero_modes
from ..spectrum.basis import Basis


def check_basis(basis) -> Basis:
    if not isinstance(basis, Basis):
        raise TypeError(f"descriptors need a Basis, got {type(basis).__name__}")
    return basis


def first_mode(basis: Basis, exclude_constant: bool) -> int:
    """Index of the first eigenpair used: the number of zero modes (constant eigenfunctions,
    one per connected component of a Neumann problem) when they are excluded, else 0."""
    start = zero_modes(check_basis(basis)) if exclude_constant else 0
    if start >= basis.k:
        raise SpectrumError(f"the basis holds only zero modes ({basis.k}); compute more eigenpairs")
    return start


@deprecated_signature(keyword_only=("exclude_constant",))
def spectral_descriptor(basis: Basis, g, *, exclude_constant: bool = True) -> np.ndarray:
    """The diagonal of a spectral filter, ``desc_g(x) = Σ_{i ≥ start} g(λ_i) φ_i(x)²``.

    Parameters
    ----------
    basis : Basis
        The eigenpairs.
    g : SpectralFilter or callable
        One filter ``g(λ)`` or a bank of q filters (:class:`~specgeo.filters.SpectralFilter`).
    exclude_constant : bool
        Skip the zero modes (``start = zero_modes(basis)``), else start at 0.

    Returns
    -------
    (n,) or (n, q) ndarray

    Raises
    ------
    SpectrumError
        If ``exclude_constant`` leaves no eigenpair.
    """
    return diagonal(basis, g, start=first_mode(basis, exclude_constant))


__all__ = ["spectral_descriptor", "first_mode", "check_basis"]
