"""Helpers shared by the processing modules: coordinates in, meshes out, default bases."""

from __future__ import annotations

import numpy as np

from ..errors import InputError
from ..mesh.core import Mesh
from ..operators.cotangent import cotan_laplacian
from ..sources import constrained_vertices
from ..spectrum import Basis, eigenbasis


def coordinates(shape, n: int | None = None) -> np.ndarray:
    """(n, 3) float coordinates of a :class:`Mesh` or an array, validated."""
    x = np.asarray(shape.vertices if isinstance(shape, Mesh) else shape, dtype=np.float64)
    if x.ndim != 2 or x.shape[1] != 3:
        raise InputError(f"coordinates must be (n, 3), got {x.shape}")
    if n is not None and len(x) != n:
        raise InputError(f"coordinates have {len(x)} rows, the basis/mesh has {n} vertices")
    if not np.isfinite(x).all():
        raise InputError("coordinates contain non-finite values")
    return x


def like(shape, vertices: np.ndarray, source=None):
    """``vertices`` as a Mesh with the faces of ``shape`` when it is a Mesh, else the array.

    With ``source`` (the Basis or Operator that produced them), the vertices outside its
    free set -- unreferenced, only in degenerate faces, on a Dirichlet boundary: every
    function of the basis vanishes there -- keep the coordinates of ``shape`` instead of
    the meaningless filtered value (0, or a multiple of the input)."""
    if source is not None:
        fixed = constrained_vertices(source, dirichlet=True)
        if fixed.any():
            vertices = np.array(vertices, dtype=np.float64)
            vertices[fixed] = coordinates(shape)[fixed]
    return Mesh(vertices, shape.faces) if isinstance(shape, Mesh) else vertices


def basis_of(mesh, k: int, basis: Basis | None = None) -> Basis:
    """``basis`` (checked against the mesh size and truncated to k), or the first k eigenpairs
    of the cotangent Laplacian of ``mesh`` (FEM mass)."""
    if basis is None:
        if not isinstance(mesh, Mesh):
            raise TypeError("a Basis is needed when the shape is given as an array")
        return eigenbasis(cotan_laplacian(mesh), k)
    if not isinstance(basis, Basis):
        raise TypeError(f"basis must be a Basis, got {type(basis).__name__}")
    n = mesh.n_vertices if isinstance(mesh, Mesh) else len(mesh)
    if basis.n != n:
        raise InputError(f"basis has {basis.n} vertices, the shape has {n}")
    if k > basis.k:
        raise InputError(f"k = {k} exceeds the {basis.k} eigenpairs of the basis")
    return basis.truncate(k) if k < basis.k else basis


def check_k(k, name: str = "k", low: int = 1) -> int:
    if isinstance(k, bool) or int(k) != k or k < low:
        raise InputError(f"{name} must be an integer ≥ {low}, got {k!r}")
    return int(k)
