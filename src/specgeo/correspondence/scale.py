"""Scale-free matching: every step of the pipeline works on **unit-area** copies of the bases.

Scaling a surface by ``s`` multiplies its area A by s², its eigenvalues by s⁻², its
B-orthonormal eigenfunctions by s⁻¹ and its mass matrix by s².  Functional-map energies mix
terms of different homogeneity — the descriptor term ``‖C A − D‖²`` is scale-free for unit
B-norm descriptors, but the multiplication operators ``Φᵀ B diag(d) Φ`` then scale as A^{-1/2},
so a weight tuned at area 1 is effectively divided by A in TOSCA units (A ≈ 2·10⁴).  Rather
than give every term its own rescaling, the pipeline rescales the inputs once:

    λ̂ = A·λ,    Φ̂ = √A·Φ,    B̂ = B / A

— the exact basis of the same surface scaled to unit area (Φ̂ᵀ B̂ Φ̂ = Φᵀ B Φ = I), so every
default (weights, times, energies, k) is stated for shapes of unit area and point maps do
not depend on the units of the input.
"""

from __future__ import annotations

import numpy as np

from ..errors import InputError
from ..spectrum.basis import Basis


def basis_area(basis: Basis) -> float:
    """The surface area ``1ᵀ B 1`` of the basis's mass matrix."""
    area = float(basis.mass.sum())
    if not np.isfinite(area) or area <= 0:
        raise InputError(f"the basis has a non-positive or non-finite total mass {area}")
    return area


def unit_area(basis: Basis) -> Basis:
    """The basis of the same surface scaled to unit area (module docstring): ``λ·A``,
    ``√A·Φ``, ``B/A``.

    Parameters
    ----------
    basis : Basis

    Returns
    -------
    Basis
        The original area is kept in ``info["area"]``.

    Raises
    ------
    InputError
        If the total mass is not positive and finite.
    """
    area = basis_area(basis)
    return Basis(basis.eigenvalues * area, basis.eigenvectors * np.sqrt(area),
                 basis.mass / area, {**basis.info, "area": area})
