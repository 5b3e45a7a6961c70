"""Linear-FEM Laplacian of a tetrahedral (volumetric) mesh (references §1, [Patanè]).

Per tet with vertices ``x_0..x_3`` and signed volume ``V``,
``6V = (x_1−x_0)·((x_2−x_0)×(x_3−x_0))``, the barycentric gradients are ``∇λ_a = c_a / 6V``
with ``c_1 = (x_2−x_0)×(x_3−x_0)``, ``c_2 = (x_3−x_0)×(x_1−x_0)``, ``c_3 = (x_1−x_0)×(x_2−x_0)``,
``c_0 = −c_1−c_2−c_3``, so::

    L_ab = ∫ ∇λ_a·∇λ_b = |V| ∇λ_a·∇λ_b = c_a·c_b / (36 |V|)

which depends on ``V²`` and ``|V|`` only: inverted (negatively oriented) tets are handled
without reorienting.  Off the diagonal this is the volumetric cotangent formula
(Tong et al. 2003, Liao et al. 2009)::

    L_ij = −(1/6) Σ_tets l_k cot θ_k,     L_ii = −Σ_j L_ij

``l_k`` the length of the edge opposite ij in the tet and ``θ_k`` the dihedral angle at that
edge.  Masses: consistent ``"fem"`` (``|V|/10`` diagonal, ``|V|/20`` off it; Reuter et al.
2006/2009, LaPy's default) or ``"lumped"`` (``|V|/4`` per vertex).  Neumann is the natural
condition (the "volumetric HKS" of Raviv et al. 2010); Dirichlet constrains
:attr:`TetMesh.boundary_vertices`.  Degenerate (zero-volume) tets are ignored with a
:class:`~specgeo.errors.SpecgeoWarning`.
"""

from __future__ import annotations

import warnings

import numpy as np
import scipy.sparse as sp

from ..errors import OperatorError, SpecgeoWarning
from ..mesh.core import TetMesh
from .base import Operator

TET_MASS_KINDS = ("fem", "lumped")


def _tet_gradients(tm: TetMesh):
    """((m, 4, 3) vectors ``c_a = 6V ∇λ_a``, (m,) |V| with degenerate tets set to 0)."""
    x = tm.vertices[tm.tets]
    e1, e2, e3 = x[:, 1] - x[:, 0], x[:, 2] - x[:, 0], x[:, 3] - x[:, 0]
    c = np.stack([np.cross(e2, e3), np.cross(e3, e1), np.cross(e1, e2)], axis=1)
    c = np.concatenate([-c.sum(axis=1, keepdims=True), c], axis=1)
    vol = np.abs(tm.signed_volumes)
    scale = np.einsum("mi,mi->m", e1, e1) + np.einsum("mi,mi->m", e2, e2) + \
        np.einsum("mi,mi->m", e3, e3)
    ok = vol > 1e-12 * scale**1.5
    if not ok.all():
        bad = np.flatnonzero(~ok)
        warnings.warn(f"{len(bad)} degenerate (zero-volume) tet(s), first is tet {bad[0]}; "
                      "they are ignored by the operator", SpecgeoWarning, stacklevel=3)
    return c, np.where(ok, vol, 0.0), ok


def _assemble(tets: np.ndarray, local: np.ndarray, n: int) -> sp.csr_matrix:
    """Sum (m, 4, 4) element matrices into an n×n CSR matrix."""
    rows = np.repeat(tets, 4, axis=1).ravel()
    cols = np.tile(tets, (1, 4)).ravel()
    return sp.coo_matrix((local.ravel(), (rows, cols)), shape=(n, n)).tocsr()


def tet_stiffness(tm: TetMesh) -> sp.csr_matrix:
    """Linear-FEM stiffness ``∫∇φ_i·∇φ_j`` of a tet mesh (symmetric PSD, ``L·1 = 0``).

    Parameters
    ----------
    tm : TetMesh
        The tetrahedral mesh; zero-volume tets are ignored (with a SpecgeoWarning).

    Returns
    -------
    scipy.sparse.csr_matrix, shape (n, n)
        L, in mesh units (``c_a·c_b / 36|V|`` per tet).
    """
    c, vol, ok = _tet_gradients(tm)
    local = np.einsum("mai,mbi->mab", c, c) / (36.0 * np.where(ok, vol, 1.0))[:, None, None]
    local[~ok] = 0.0
    L = _assemble(tm.tets, local, tm.n_vertices)
    return 0.5 * (L + L.T)  # exact symmetry (the element matrices are, up to rounding)


def tet_mass(tm: TetMesh, kind: str = "fem") -> sp.csr_matrix:
    """Mass matrix of a tet mesh: ``"fem"`` (|V|/10, |V|/20) or ``"lumped"`` (|V|/4).

    Parameters
    ----------
    tm : TetMesh
        The tetrahedral mesh.
    kind : {"fem", "lumped"}, default "fem"
        Consistent (|V|/10 diagonal, |V|/20 off it, per tet) or lumped (|V|/4 per vertex).

    Returns
    -------
    scipy.sparse.csr_matrix, shape (n, n)
        B, in cubed mesh units (its entries sum to the volume).

    Raises
    ------
    OperatorError
        An unknown ``kind``.
    """
    if kind not in TET_MASS_KINDS:
        raise OperatorError(f"mass must be one of {TET_MASS_KINDS}, got {kind!r}")
    vol = np.abs(tm.signed_volumes)
    n = tm.n_vertices
    if kind == "lumped":
        return sp.diags(np.bincount(tm.tets.ravel(), np.repeat(vol / 4.0, 4),
                                    minlength=n)).tocsr()
    pattern = np.full((4, 4), 1 / 20) + np.eye(4) * (1 / 10 - 1 / 20)
    return _assemble(tm.tets, vol[:, None, None] * pattern[None], n)


def tet_laplacian(tetmesh: TetMesh, mass: str = "fem", boundary: str = "neumann") -> Operator:
    """The linear-FEM Laplacian :class:`Operator` (``kind="tet"``) of a tetrahedral mesh.

    ``boundary="dirichlet"`` constrains the vertices of the boundary surface; vertices that no
    tet references are always constrained.

    Parameters
    ----------
    tetmesh : TetMesh
        The tetrahedral mesh, at least one tet.
    mass : {"fem", "lumped"}, default "fem"
        The mass kind (:func:`tet_mass`).
    boundary : {"neumann", "dirichlet"}, default "neumann"
        The boundary condition.

    Returns
    -------
    Operator
        :func:`tet_stiffness`, :func:`tet_mass`, ``kind="tet"``.

    Raises
    ------
    OperatorError
        Not a TetMesh, a bad ``mass`` or ``boundary``, or no tets.

    Example
    -------
    >>> from specgeo.datasets.volumes import tet_cube
    >>> op = tet_laplacian(tet_cube(8), boundary="dirichlet")
    """
    if not isinstance(tetmesh, TetMesh):
        raise OperatorError(f"tet_laplacian needs a TetMesh, got {type(tetmesh).__name__}")
    if boundary not in ("neumann", "dirichlet"):
        raise OperatorError(f"boundary must be 'neumann' or 'dirichlet', got {boundary!r}")
    if tetmesh.n_tets == 0:
        raise OperatorError("tet mesh has no tets")
    stiff = tet_stiffness(tetmesh)
    m = tet_mass(tetmesh, mass)
    constrained = np.ones(tetmesh.n_vertices, bool)
    constrained[tetmesh.tets.ravel()] = False
    if boundary == "dirichlet":
        constrained[tetmesh.boundary_vertices] = True
    return Operator(stiff, m, "tet", mass, boundary, constrained)
