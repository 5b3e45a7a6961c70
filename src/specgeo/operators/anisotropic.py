"""Anisotropic Laplace–Beltrami operator ``Δ_D f = div(D ∇f)`` (Andreux, Rodolà, Aubry,
Cremers 2014, "Anisotropic Laplace-Beltrami operators for shape analysis", ECCV-W NORDIA;
references §1, [Patanè]).

In the principal-curvature frame of each face::

    D = diag(ψ_α(κ_min), ψ_α(κ_max)),     ψ_α(s) = 1 / (1 + α|s|)

i.e. ``D_f = ψ_α(κ_min) d_min d_minᵀ + ψ_α(κ_max) d_max d_maxᵀ`` (a 3×3 tensor acting on the
face plane); diffusion is slowed across strongly curved directions.  ``α`` has the units of a
length (``α|κ|`` is dimensionless).  The stiffness is the linear-FEM form with the
piecewise-constant gradients ``∇φ_a = n × e_a / 2A`` (``e_a`` the edge opposite corner a)::

    L_ij = Σ_faces A_f (∇φ_i)ᵀ D_f (∇φ_j)

which for ``D = I`` (``α = 0``) is exactly the cotangent stiffness.

Principal curvatures and directions per face follow Rusinkiewicz 2004 ("Estimating curvatures
and their derivatives on triangle meshes", 3DPVT): in an orthonormal frame (u, v) of the face
plane, the shape operator ``S`` (symmetric 2×2) is the least-squares fit of
``S [e·u, e·v]ᵀ = [Δn·u, Δn·v]ᵀ`` over the three edges, ``Δn`` the difference of the vertex
normals along the edge.  Its eigenpairs are ``κ_min ≤ κ_max`` and ``d_min``, ``d_max``
(sign: κ > 0 on a sphere with outward normals; only ``|κ|`` enters D).
"""

from __future__ import annotations

import warnings

import numpy as np
import scipy.sparse as sp

from ..errors import OperatorError, SpecgeoWarning
from ..mesh.core import Mesh
from .base import Operator
from .cotangent import _valid_faces, check_surface, surface_constraints, mass_matrix


def principal_curvatures(mesh: Mesh, normals=None):
    """Per-face principal curvatures and directions (S. Rusinkiewicz, *Estimating curvatures
    and their derivatives on triangle meshes*, 3DPVT 2004; see module docstring).

    Parameters
    ----------
    mesh : Mesh
        An embedded triangle mesh (no intrinsic ``face_lengths``).
    normals : array_like, shape (n, 3), optional
        Vertex normals; default ``mesh.vertex_normals``.

    Returns
    -------
    k_min, k_max : numpy.ndarray, shape (m,)
        Principal curvatures ``κ_min ≤ κ_max`` per face, in inverse mesh units (> 0 on a
        sphere with outward normals).
    d_min, d_max : numpy.ndarray, shape (m, 3)
        The unit principal directions, in the face plane.

    Raises
    ------
    OperatorError
        A mesh with only an intrinsic metric, or normals of the wrong shape.
    """
    if mesh.face_lengths is not None:
        raise OperatorError("curvature needs an embedded mesh (this one has face_lengths)")
    nv = mesh.vertex_normals if normals is None else np.asarray(normals, dtype=np.float64)
    if nv.shape != mesh.vertices.shape:
        raise OperatorError(f"normals must have shape {mesh.vertices.shape}, got {nv.shape}")
    x = mesh.vertices[mesh.faces]                      # (m, 3, 3)
    nf = mesh.face_normals
    nc = nv[mesh.faces]                                # (m, 3, 3) corner normals
    nc = nc * np.where(np.einsum("mci,mi->mc", nc, nf) < 0, -1.0, 1.0)[:, :, None]
    e = x[:, [2, 0, 1]] - x[:, [1, 2, 0]]              # edge opposite each corner
    dn = nc[:, [2, 0, 1]] - nc[:, [1, 2, 0]]
    u = e[:, 2] / np.maximum(np.linalg.norm(e[:, 2], axis=1), 1e-300)[:, None]
    v = np.cross(nf, u)
    eu, ev = np.einsum("mei,mi->me", e, u), np.einsum("mei,mi->me", e, v)
    z = np.zeros_like(eu)
    A = np.concatenate([np.stack([eu, ev, z], -1), np.stack([z, eu, ev], -1)], axis=1)  # (m,6,3)
    rhs = np.concatenate([np.einsum("mei,mi->me", dn, u), np.einsum("mei,mi->me", dn, v)], 1)
    AtA = np.einsum("mki,mkj->mij", A, A)
    tr = np.trace(AtA, axis1=1, axis2=2) / 3.0
    bad = ~(np.linalg.det(AtA) > 1e-12 * tr**3)        # degenerate faces: report κ = 0
    AtA[bad] = np.eye(3)
    abc = np.linalg.solve(AtA, np.einsum("mki,mk->mi", A, rhs)[..., None])[..., 0]
    abc[bad] = 0.0
    S = np.stack([abc[:, [0, 1]], abc[:, [1, 2]]], axis=1)
    k, w = np.linalg.eigh(S)                           # ascending: k_min, k_max
    d = w[:, 0, :, None] * u[:, None, :] + w[:, 1, :, None] * v[:, None, :]   # (m, 2, 3)
    return k[:, 0], k[:, 1], d[:, 0], d[:, 1]


def anisotropic_stiffness(mesh: Mesh, alpha: float, normals=None) -> sp.csr_matrix:
    """Stiffness ``Σ_f A_f ∇φ_iᵀ D_f ∇φ_j`` of the anisotropic operator (module docstring).

    Parameters
    ----------
    mesh : Mesh
        An embedded triangle mesh.
    alpha : float
        The anisotropy α ≥ 0, a length: ``D_f = Σ ψ_α(κ) d dᵀ``, ``ψ_α(s) = 1/(1 + α|s|)``.
    normals : array_like, shape (n, 3), optional
        Vertex normals for the curvature estimate (:func:`principal_curvatures`).

    Returns
    -------
    scipy.sparse.csr_matrix, shape (n, n)
        The symmetric PSD stiffness, with ``L·1 = 0`` exactly.
    """
    ok = _valid_faces(mesh)
    kmin, kmax, dmin, dmax = principal_curvatures(mesh, normals)
    psi = lambda s: 1.0 / (1.0 + alpha * np.abs(s))  # noqa: E731
    D = (psi(kmin)[:, None, None] * dmin[:, :, None] * dmin[:, None, :]
         + psi(kmax)[:, None, None] * dmax[:, :, None] * dmax[:, None, :])
    x = mesh.vertices[mesh.faces]
    e = x[:, [2, 0, 1]] - x[:, [1, 2, 0]]
    g = np.cross(mesh.face_normals[:, None, :], e)     # 2A ∇φ_a, (m, 3, 3)
    area = np.where(ok, mesh.face_areas, 1.0)
    local = np.einsum("mai,mij,mbj->mab", g, D, g) / (4.0 * area)[:, None, None]
    local[~ok] = 0.0
    f = mesh.faces
    n = mesh.n_vertices
    rows, cols = np.repeat(f, 3, axis=1).ravel(), np.tile(f, (1, 3)).ravel()
    L = sp.coo_matrix((local.ravel(), (rows, cols)), shape=(n, n)).tocsr()
    L = 0.5 * (L + L.T)
    # exact L·1 = 0: rebuild the diagonal from the off-diagonal entries
    off = L - sp.diags(L.diagonal())
    return (off - sp.diags(np.asarray(off.sum(axis=1)).ravel())).tocsr()


def anisotropic_laplacian(mesh: Mesh, alpha: float = 1.0, mass: str = "fem",
                          boundary: str = "neumann", normals=None) -> Operator:
    """Anisotropic Laplace–Beltrami :class:`Operator` (``kind="anisotropic"``; module docstring).

    ``D_f`` is positive definite on the face plane for every α ≥ 0, so the stiffness, a sum
    of element Gram matrices, is always PSD (M. Andreux, E. Rodolà, M. Aubry, D. Cremers,
    *Anisotropic Laplace–Beltrami operators for shape analysis*, ECCV Workshops 2014).

    Parameters
    ----------
    mesh : Mesh
        An embedded triangle mesh.
    alpha : float, default 1.0
        The anisotropy α ≥ 0, a length (0 gives the cotangent operator).
    mass : {"fem", "lumped", "voronoi", "average"}, default "fem"
        The mass kind (:data:`~specgeo.operators.MASS_KINDS`).
    boundary : {"neumann", "dirichlet"}, default "neumann"
        The boundary condition.
    normals : array_like, shape (n, 3), optional
        Vertex normals for the curvature estimate.

    Returns
    -------
    Operator
        ``kind="anisotropic"``, with ``alpha`` in its params.

    Raises
    ------
    OperatorError
        ``alpha < 0``, a bad ``mass`` or ``boundary``, a mesh without faces or with only an
        intrinsic metric, bad normals, or Dirichlet on a closed mesh.
    """
    if not alpha >= 0:
        raise OperatorError(f"alpha must be ≥ 0, got {alpha}")
    check_surface(mesh, boundary)
    stiff = anisotropic_stiffness(mesh, float(alpha), normals)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore", SpecgeoWarning)  # already warned by the stiffness
        m = mass_matrix(mesh, mass)
    constrained = surface_constraints(mesh, m, boundary)
    return Operator(stiff, m, "anisotropic", mass, boundary, constrained,
                    {"alpha": float(alpha), "user_normals": normals is not None})
