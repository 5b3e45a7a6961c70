"""Linear-FEM (cotangent) Laplace–Beltrami operator on triangle meshes, and mass matrices.

Stiffness (Pinkall & Polthier 1993; references §1)::

    L_ij = −(cot α_ij + cot β_ij) / 2   (interior edge; one term on a boundary edge)
    L_ii = −Σ_j L_ij

computed from squared edge lengths only (``cot α = (b² + c² − a²) / 4A``), so an intrinsic
metric (``Mesh.face_lengths``) works as well as an embedding.  Masses:

* ``"lumped"``  -- barycentric: a third of each incident triangle's area ([Study]'s Ω);
* ``"voronoi"`` -- mixed Voronoi areas (Meyer, Desbrun, Schröder, Barr 2003), obtuse
  triangles split A/2 at the obtuse corner and A/4 at the others;
* ``"fem"``     -- consistent linear-FEM mass, A/6 on the diagonal and A/12 off it
  (Reuter et al. 2006, the ShapeDNA choice);
* ``"average"``   -- the average of ``"fem"`` and ``"lumped"``.  Consistent mass errs high and
  lumped mass low by nearly the same amount at second order; their mean cancels most of
  that error (measured in ``benchmarks/mass_accuracy.py``, see docs/accuracy.md).

``intrinsic=True`` first replaces the mesh by its intrinsic Delaunay triangulation
(:func:`specgeo.mesh.intrinsic_delaunay`; Fisher, Springborn, Bobenko & Schröder 2007): the
same surface and vertices, but non-negative cotangent weights, which cures the obtuse and
sliver triangles of remeshed scans.

Degenerate (zero-area) faces have undefined angles; they contribute nothing to either
matrix and a :class:`~specgeo.errors.SpecgeoWarning` says how many there were
(:func:`specgeo.mesh.repair` removes them).
"""

from __future__ import annotations

import warnings

import numpy as np
import scipy.sparse as sp

from ..errors import OperatorError, SpecgeoWarning
from ..mesh.core import Mesh
from ..mesh.intrinsic import check_metric, intrinsic_delaunay
from .base import Operator

MASS_KINDS = ("lumped", "voronoi", "fem", "average")


def _valid_faces(mesh: Mesh) -> np.ndarray:
    """Boolean mask of non-degenerate faces, warning about the others."""
    sq = mesh.squared_edge_lengths
    scale = sq.max(axis=1)
    ok = mesh.face_areas > 1e-12 * scale
    if not ok.all():
        bad = np.flatnonzero(~ok)
        warnings.warn(f"{len(bad)} degenerate (zero-area) face(s), first is face {bad[0]}; "
                      "they are ignored by the operator (specgeo.mesh.repair removes them)",
                      SpecgeoWarning, stacklevel=3)
    return ok


def _face_cotangents(mesh: Mesh, ok: np.ndarray) -> np.ndarray:
    """(m, 3) cotangent of the angle at each corner (0 on degenerate faces)."""
    a, b, c = mesh.squared_edge_lengths.T
    area4 = 4.0 * np.where(ok, mesh.face_areas, 1.0)
    cot = np.stack([b + c - a, c + a - b, a + b - c], axis=1) / area4[:, None]
    cot[~ok] = 0.0
    return cot


def cotan_stiffness(mesh: Mesh) -> sp.csr_matrix:
    """Cotangent stiffness matrix ``L`` (n×n, symmetric PSD for Delaunay meshes, ``L·1 = 0``).

    ``L_ij = −(cot α_ij + cot β_ij)/2`` (U. Pinkall, K. Polthier, *Computing discrete
    minimal surfaces and their conjugates*, Experimental Mathematics 1993), from squared
    edge lengths only; degenerate faces contribute nothing (with a SpecgeoWarning).

    Parameters
    ----------
    mesh : Mesh
        A triangle mesh (embedded, or with an intrinsic metric ``face_lengths``).

    Returns
    -------
    scipy.sparse.csr_matrix, shape (n, n)
        L, dimensionless (the cotangents are scale-free).
    """
    ok = _valid_faces(mesh)
    cot = _face_cotangents(mesh, ok)
    f = mesh.faces
    # the edge opposite corner k joins corners k+1 and k+2
    i = np.concatenate([f[:, 1], f[:, 2], f[:, 0]])
    j = np.concatenate([f[:, 2], f[:, 0], f[:, 1]])
    w = 0.5 * np.concatenate([cot[:, 0], cot[:, 1], cot[:, 2]])
    n = mesh.n_vertices
    off = sp.coo_matrix((-w, (i, j)), shape=(n, n))
    off = off + off.T
    diag = -np.asarray(off.sum(axis=1)).ravel()
    return (off + sp.diags(diag)).tocsr()


def mass_matrix(mesh: Mesh, kind: str = "fem") -> sp.csr_matrix:
    """Mass matrix of the given ``kind`` (see module docstring).

    Parameters
    ----------
    mesh : Mesh
        A triangle mesh.
    kind : {"fem", "lumped", "voronoi", "average"}, default "fem"
        Consistent linear-FEM mass (A/6 diagonal, A/12 off it), barycentric lumped (A/3 per
        corner), mixed Voronoi areas (Meyer et al. 2003), or the mean of fem and lumped.

    Returns
    -------
    scipy.sparse.csr_matrix, shape (n, n)
        B, in squared mesh units (its entries sum to the area); diagonal except for
        ``"fem"`` and ``"average"``.

    Raises
    ------
    OperatorError
        An unknown ``kind``.
    """
    if kind not in MASS_KINDS:
        raise OperatorError(f"mass must be one of {MASS_KINDS}, got {kind!r}")
    ok = _valid_faces(mesh)
    area = np.where(ok, mesh.face_areas, 0.0)
    f = mesh.faces
    n = mesh.n_vertices
    if kind == "average":
        return (0.5 * (mass_matrix(mesh, "fem") + mass_matrix(mesh, "lumped"))).tocsr()
    if kind == "lumped":
        return sp.diags(np.bincount(f.ravel(), np.repeat(area / 3.0, 3), minlength=n)).tocsr()
    if kind == "voronoi":
        return sp.diags(np.bincount(f.ravel(), _voronoi_corner_areas(mesh, ok).ravel(),
                                    minlength=n)).tocsr()
    a, b = (corner.ravel() for corner in np.meshgrid(np.arange(3), np.arange(3), indexing="ij"))
    w = area[:, None] * np.where(a == b, 1 / 6, 1 / 12)[None, :]
    return sp.coo_matrix((w.ravel(), (f[:, a].ravel(), f[:, b].ravel())), shape=(n, n)).tocsr()


def _voronoi_corner_areas(mesh: Mesh, ok: np.ndarray) -> np.ndarray:
    """(m, 3) mixed Voronoi area of each corner (Meyer et al. 2003, fig. 4)."""
    sq = mesh.squared_edge_lengths
    cot = _face_cotangents(mesh, ok)
    area = np.where(ok, mesh.face_areas, 0.0)
    # corner k: (|e_{k,k+1}|² cot θ_{k+2} + |e_{k,k+2}|² cot θ_{k+1}) / 8
    # |e_{k,k+1}| is opposite corner k+2.
    r1, r2 = [1, 2, 0], [2, 0, 1]
    vor = (sq[:, r2] * cot[:, r2] + sq[:, r1] * cot[:, r1]) / 8.0
    obtuse = cot < 0
    any_obtuse = obtuse.any(axis=1, keepdims=True)
    out = np.where(any_obtuse, np.where(obtuse, area[:, None] / 2, area[:, None] / 4),
                   vor)
    return out


def cotan_laplacian(mesh: Mesh, mass: str = "fem", boundary: str = "neumann",
                    intrinsic: bool = False) -> Operator:
    """The cotangent Laplace–Beltrami :class:`Operator` of a triangle mesh.

    ``boundary="neumann"`` is the natural condition of the FEM assembly; ``"dirichlet"``
    constrains the boundary vertices to zero (raises :class:`OperatorError` on a closed mesh).
    Vertices without mass (unreferenced, or only in degenerate faces) are constrained as
    well, so the mass stays non-singular on the free vertices.  ``intrinsic=True`` assembles
    both matrices on :func:`~specgeo.mesh.intrinsic_delaunay` of the mesh (same vertices;
    recorded in ``params``).

    Parameters
    ----------
    mesh : Mesh
        A triangle mesh with at least one face.
    mass : {"fem", "lumped", "voronoi", "average"}, default "fem"
        The mass matrix kind (:func:`mass_matrix`).
    boundary : {"neumann", "dirichlet"}, default "neumann"
        The boundary condition.
    intrinsic : bool, default False
        Assemble on the intrinsic Delaunay triangulation (M. Fisher, B. Springborn,
        P. Schröder, A. I. Bobenko, *An algorithm for the construction of intrinsic Delaunay
        triangulations with applications to digital geometry processing*, Computing 2007).

    Returns
    -------
    Operator
        Stiffness L (:func:`cotan_stiffness`), mass B and the constrained vertices.

    Raises
    ------
    OperatorError
        bad ``mass``/``boundary``, a mesh without faces or Dirichlet on a closed mesh.
    MeshError
        a mesh without usable metric (zero or non-finite edge lengths).

    Example
    -------
    >>> from specgeo.datasets import icosphere
    >>> op = cotan_laplacian(icosphere(3), mass="fem")
    """
    check_surface(mesh, boundary)
    if intrinsic:
        mesh = intrinsic_delaunay(mesh, warn=False)
    stiff = cotan_stiffness(mesh)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SpecgeoWarning)  # already warned by the stiffness
        m = mass_matrix(mesh, mass)
    return Operator(stiff, m, "cotan", mass, boundary, surface_constraints(mesh, m, boundary),
                    {"intrinsic": True} if intrinsic else {})


def check_surface(mesh: Mesh, boundary: str) -> None:
    """Validate the arguments every surface operator shares."""
    if boundary not in ("neumann", "dirichlet"):
        raise OperatorError(f"boundary must be 'neumann' or 'dirichlet', got {boundary!r}")
    if mesh.n_faces == 0:
        raise OperatorError("mesh has no faces")
    check_metric(mesh)
    if boundary == "dirichlet" and len(mesh.boundary_vertices) == 0:
        raise OperatorError("Dirichlet boundary condition requested on a closed mesh "
                            "(it has no boundary vertices)")


def surface_constraints(mesh: Mesh, mass, boundary: str) -> np.ndarray:
    """Vertices fixed to zero: those without mass (unreferenced, or in degenerate faces
    only) and, for ``boundary="dirichlet"``, the boundary vertices."""
    constrained = np.asarray(mass.sum(axis=1)).ravel() <= 0
    if boundary == "dirichlet":
        constrained[mesh.boundary_vertices] = True
    return constrained
