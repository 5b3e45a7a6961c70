"""Scale-invariant Laplace–Beltrami operator (Aflalo, Kimmel, Raviv 2013, "Scale invariant
geometry for nonrigid shapes", SIAM J. Imaging Sci. 6(3); references §1).

The metric is rescaled by the Gaussian curvature, ``g̃ = |K| g``.  Under ``x ↦ s·x`` we have
``K ↦ K/s²`` and ``g ↦ s² g``, so ``g̃`` -- and everything built from it -- is unchanged.  In
2D the Dirichlet energy is conformally invariant, hence::

    L̃ = (1/|K|) Δ_g,    stiffness  L  = cotangent stiffness (unchanged),
                         mass       B̃ = ∫ |K|_ε φ_i φ_j

Discretely, per vertex, ``K_i = δ_i / A_i`` with the angle defect ``δ_i = 2π − Σ θ`` and the
barycentric area ``A_i``; both the defect and ``K_i A_i`` are scale-free, so the spectrum is
exactly scale invariant.  Boundary vertices have no angle defect of Gaussian type (theirs is
geodesic curvature of the boundary); they take the area-weighted mean curvature
``Σ_j A_j K_j / Σ_j A_j`` of their interior neighbours (repeated ring by ring where a boundary
vertex has none).

Regularization: ``|K|`` vanishes on flat and cylindrical parts, where ``g̃`` would collapse, so
it is floored, ``|K|_ε = max(|K_i|, ε·K̄)`` with ``K̄ = Σ A_i|K_i| / Σ A_i`` the area-weighted
mean absolute curvature (itself ∝ 1/s², so the floor keeps the exact invariance).  A floor rather
than ``|K| + ε`` leaves surfaces of nearly constant ``|K|`` untouched: a sphere of any radius
gets the metric of the unit sphere and the spectrum ``l(l+1)``.  Masses: ``"lumped"``
``B̃ = diag(A_i |K|_ε,i)`` (``= |δ_i|`` where not floored) or ``"fem"``, the consistent
``∫ |K|_ε φ_i φ_j`` with ``|K|_ε`` linearly interpolated
(:func:`~specgeo.operators.potential_mass`).
"""

from __future__ import annotations

import warnings

import numpy as np
import scipy.sparse as sp

from ..errors import OperatorError, SpecgeoWarning
from ..mesh.core import Mesh
from .base import Operator
from .cotangent import _valid_faces, check_surface, surface_constraints, cotan_stiffness
from .hamiltonian import potential_mass

SI_MASS_KINDS = ("lumped", "fem")


def angle_defects(mesh: Mesh) -> np.ndarray:
    """(n,) ``2π − Σ θ`` at interior vertices, ``π − Σ θ`` at boundary ones (0 if unreferenced).

    Parameters
    ----------
    mesh : Mesh
        A triangle mesh (embedded or intrinsic; angles from squared edge lengths).

    Returns
    -------
    numpy.ndarray, shape (n,)
        The angle defects, in radians (they sum to 2π χ on a closed mesh, Gauss–Bonnet).
    """
    ok = _valid_faces(mesh)
    sq = mesh.squared_edge_lengths
    a4 = 4.0 * mesh.face_areas
    # corner k: cot θ = (sq_{k+1} + sq_{k+2} − sq_k) / 4A  ⇒  θ = atan2(4A, ·)
    theta = np.arctan2(a4[:, None], sq[:, [1, 2, 0]] + sq[:, [2, 0, 1]] - sq)
    theta[~ok] = 0.0
    total = np.bincount(mesh.faces.ravel(), theta.ravel(), minlength=mesh.n_vertices)
    full = np.where(mesh.referenced, 2 * np.pi, 0.0)
    full[mesh.boundary_vertices] = np.pi
    return full - total


def gaussian_curvature(mesh: Mesh) -> np.ndarray:
    """(n,) per-vertex Gaussian curvature ``δ_i / A_i`` (boundary: from the interior, see above).

    Parameters
    ----------
    mesh : Mesh
        A triangle mesh.

    Returns
    -------
    numpy.ndarray, shape (n,)
        K, in inverse squared mesh units (1/r² on a sphere of radius r); boundary vertices
        take the area-weighted mean of their interior neighbours, ring by ring.
    """
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SpecgeoWarning)
        area = np.bincount(mesh.faces.ravel(), np.repeat(mesh.face_areas / 3.0, 3),
                           minlength=mesh.n_vertices)
        delta = angle_defects(mesh)
    interior = mesh.referenced.copy()
    interior[mesh.boundary_vertices] = False
    K = np.divide(delta, area, out=np.zeros_like(area), where=interior & (area > 0))
    done = interior & (area > 0)
    todo = mesh.referenced & ~done
    while todo.any():  # boundary vertices, ring by ring inwards-out
        w = np.where(done, area, 0.0)
        num, den = mesh.adjacency @ (w * K), mesh.adjacency @ w
        new = todo & (den > 0)
        if not new.any():
            break
        K[new] = num[new] / den[new]
        done, todo = done | new, todo & ~new
    return K


def scale_invariant_laplacian(mesh: Mesh, eps: float = 0.1, mass: str = "lumped",
                              boundary: str = "neumann") -> Operator:
    """Scale-invariant Laplacian :class:`Operator` (``kind="scale_invariant"``).

    Cotangent stiffness with the curvature-weighted mass ``B̃ = ∫ |K|_ε φ_i φ_j`` (Y. Aflalo,
    R. Kimmel, D. Raviv, *Scale invariant geometry for nonrigid shapes*, SIAM J. Imaging
    Sciences 2013; module docstring).

    Parameters
    ----------
    mesh : Mesh
        A triangle mesh, not flat.
    eps : float, default 0.1
        The floor ``|K|_ε = max(|K|, ε·K̄)``, relative to the area-weighted mean K̄; > 0.
    mass : {"lumped", "fem"}, default "lumped"
        ``diag(A_i |K|_ε,i)`` or the consistent ``∫ |K|_ε φ_i φ_j``.
    boundary : {"neumann", "dirichlet"}, default "neumann"
        The boundary condition.

    Returns
    -------
    Operator
        ``kind="scale_invariant"``; its spectrum is invariant under ``x ↦ s·x``.

    Raises
    ------
    OperatorError
        A bad ``mass``, ``eps`` or ``boundary``, a mesh without faces, or a flat mesh (no
        curvature: the scale-invariant metric is degenerate).
    """
    if mass not in SI_MASS_KINDS:
        raise OperatorError(f"mass must be one of {SI_MASS_KINDS}, got {mass!r}")
    if not eps > 0:
        raise OperatorError(f"eps must be > 0, got {eps}")
    check_surface(mesh, boundary)
    stiff = cotan_stiffness(mesh)
    K = np.abs(gaussian_curvature(mesh))
    area = np.bincount(mesh.faces.ravel(), np.repeat(mesh.face_areas / 3.0, 3),
                       minlength=mesh.n_vertices)
    total = float(np.sum(K * area))  # ≈ Σ|δ_i|, scale-free
    if not total > 1e-8:
        raise OperatorError("the mesh is flat (total absolute Gaussian curvature "
                            f"{total:.3g}): the scale-invariant metric |K|·g is degenerate")
    kbar = total / float(area.sum())
    k_eps = np.where(mesh.referenced, np.maximum(K, eps * kbar), 0.0)
    if mass == "lumped":
        m = sp.diags(area * k_eps).tocsr()
    else:
        with warnings.catch_warnings():
            warnings.simplefilter("ignore", SpecgeoWarning)
            m = potential_mass(mesh, k_eps)
    constrained = surface_constraints(mesh, m, boundary)
    return Operator(stiff, m, "scale_invariant", mass, boundary, constrained,
                    {"eps": float(eps)})
