"""Transfer between two shapes with one connectivity (vertex i ↔ vertex i): pose transfer and
detail coating by exchanging MHT bands (references §7; [Zhong] Fig. 3.2; Lévy 2006).

With a basis ``Φ`` on the common connectivity and ``P_k = Φ_k Φ_kᵀ B`` the projector on its
first k harmonics, the result takes its low band (first k coefficients) from ``low`` and its
high band from ``high``::

    R = P_k X_low + (I − P_k) X_high = X_high + P_k (X_low − X_high)

* **pose transfer** — ``low`` = the pose donor, ``high`` = the shape whose identity (details)
  is kept, k ≈ 5 (Lévy 2006): the basis is that of the detail shape by default;
* **detail coating** — ``low`` = the base shape, ``high`` = the detail donor, k larger (the
  base keeps its shape up to frequency λ_k): the basis is that of the base by default.

Both are the same band exchange; they differ in the roles and the defaults.
"""

from __future__ import annotations

import numpy as np

from .._deprecation import deprecated_signature
from ..errors import InputError
from ..mesh.core import Mesh
from ..spectrum import Basis
from ._common import basis_of, check_k, coordinates


def _pair(a, b) -> tuple[Mesh, Mesh]:
    for s in (a, b):
        if not isinstance(s, Mesh):
            raise TypeError(f"expected two Meshes, got {type(s).__name__}")
    if a.n_vertices != b.n_vertices or not np.array_equal(a.faces, b.faces):
        raise InputError("the two shapes must share one connectivity (same vertex count and "
                         "the same face array)")
    return a, b


def band_exchange(low: Mesh, high: Mesh, k: int, basis: Basis | None = None) -> Mesh:
    """``X_high + P_k (X_low − X_high)``: the first k coefficients of ``low``, the others of
    ``high`` (Lévy, "Laplace–Beltrami eigenfunctions towards an algorithm that understands
    geometry", SMI 2006).

    Parameters
    ----------
    low, high : Mesh
        Same connectivity.
    k : int
    basis : Basis, optional
        Default: the cotangent eigenbasis of ``high``.

    Returns
    -------
    Mesh
    """
    _pair(low, high)
    b = basis_of(high, check_k(k), basis)
    d = coordinates(low, b.n) - high.vertices
    return Mesh(high.vertices + b.synthesize(b.project(d)), high.faces)


def pose_transfer(pose: Mesh, shape: Mesh, k: int = 5, basis: Basis | None = None) -> Mesh:
    """``shape`` in the pose of ``pose``: its first k coefficients replaced by those of
    ``pose`` (Lévy, "Laplace–Beltrami eigenfunctions towards an algorithm that understands
    geometry", SMI 2006).

    Parameters
    ----------
    pose, shape : Mesh
        Same connectivity.
    k : int
    basis : Basis, optional
        Default: the cotangent eigenbasis of ``shape``.

    Returns
    -------
    Mesh
    """
    return band_exchange(pose, shape, k, basis)


def detail_coating(base: Mesh, detail: Mesh, k: int = 50, basis: Basis | None = None) -> Mesh:
    """``base`` coated with the details of ``detail``: the coefficients beyond the first k
    taken
    from ``detail`` (Lévy, "Laplace–Beltrami eigenfunctions towards an algorithm that
    understands geometry", SMI 2006).

    Parameters
    ----------
    base, detail : Mesh
        Same connectivity.
    k : int
    basis : Basis, optional
        Default: the cotangent eigenbasis of ``base``.

    Returns
    -------
    Mesh
    """
    _pair(base, detail)
    return band_exchange(base, detail, k, basis_of(base, check_k(k), basis))


@deprecated_signature(keyword_only=("high",))
def band_distance(a, b, k: int, basis: Basis, *, high: bool = False) -> float:
    """RMS distance ``‖P_k (X_a − X_b)‖_B / √A`` between the low bands of two shapes (or
    between their high bands ``(I − P_k)``), a length.

    Parameters
    ----------
    a, b : Mesh or (n, 3) array_like
    k : int
    basis : Basis
    high : bool
        Compare the high bands.

    Returns
    -------
    float
    """
    basis = basis_of(a, check_k(k), basis)
    d = coordinates(a, basis.n) - coordinates(b, basis.n)
    low = basis.synthesize(basis.project(d))
    r = d - low if high else low
    return float(np.sqrt(np.einsum("ic,ic->", r, basis.mass @ r) / basis.mass.sum()))


__all__ = ["band_exchange", "pose_transfer", "detail_coating", "band_distance"]
