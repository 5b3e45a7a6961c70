"""Laplacians of point clouds and non-manifold meshes (references §1, [Patanè]).

``method="robust"`` -- the tufted intrinsic-Delaunay Laplacian of Sharp & Crane 2020 ("A
Laplacian for Nonmanifold Triangle Meshes", SGP), package ``robust-laplacian``: each point's
``n_neighbors`` nearest neighbours are projected on a PCA tangent plane and triangulated
locally, the union of those triangles is made intrinsic-Delaunay on its tufted cover, and the
cotangent stiffness / lumped mass of that cover are returned.  ``mollify_factor`` (relative to
the mean edge length) is the intrinsic mollification that removes near-degenerate triangles.
:func:`robust_mesh_laplacian` does the same for a (possibly non-manifold) triangle mesh; on a
manifold Delaunay mesh it reduces to the cotangent stiffness with barycentric mass.

``method="belkin"`` -- the heat-kernel ("PCD") Laplacian of Belkin, Sun & Wang 2009
("Constructing Laplace operator from point clouds in ℝᵈ", SODA)::

    (L̃f)(p_i) = 1/(4πt²) Σ_j A_j exp(−‖p_i − p_j‖²/4t) (f(p_i) − f(p_j))

with ``A_j`` the area of the cell of ``p_j``.  In the symmetric weak form of specgeo::

    L_ij = −A_i A_j exp(−‖p_i − p_j‖²/4t) / (4πt²)   (i ≠ j),   L_ii = −Σ_j L_ij,
    B    = diag(A_i),                                  L̃ = B⁻¹L

so ``1/(4πt)·exp(−r²/4t)`` is the Euclidean heat kernel of the plane and ``B⁻¹L`` approximates
``(I − e^{tΔ})/t``: its eigenvalues approach ``(1 − e^{−λt})/t ≈ λ(1 − λt/2)``, a bias of order
``λt`` on top of the sampling error.  Choices made here:

* **areas** ``A_i``: the lumped (Voronoi-like) mass of the robust Laplacian above, i.e. the
  areas of the local tangent-plane Delaunay triangulation around each point (on 5 000 random
  points of the unit sphere they agree with the exact spherical Voronoi areas to 13 % on
  average per point, and sum to the area within 0.2 %); pass ``areas=`` to override;
* **t** (default): ``t = d̄²/8`` with ``d̄`` the mean distance to the ``n_neighbors``-th
  nearest neighbour, i.e. the kernel's standard deviation ``√(2t)`` is ``d̄/2`` and about
  ``n_neighbors/2`` points fall inside the kernel's effective area ``4πt``;
* **neighbourhood**: all points within ``R = 6√t`` (weights below ``e⁻⁹ ≈ 1.2·10⁻⁴`` are
  dropped; that truncates the kernel's second moment by ``10·e⁻⁹ ≈ 0.1 %``).  A plain k-NN cut
  at the kernel scale would truncate ~10 % of it and bias every eigenvalue low.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from scipy.spatial import cKDTree

from ..errors import OperatorError
from ..mesh.core import Mesh, PointCloud, _as_points
from .base import Operator

POINTCLOUD_METHODS = ("robust", "belkin")


def _robust():
    try:
        import robust_laplacian
    except ImportError as exc:  # pragma: no cover - a core dependency
        raise OperatorError("the 'robust-laplacian' package is required "
                            "(pip install robust-laplacian)") from exc
    return robust_laplacian


def _points(points) -> np.ndarray:
    if isinstance(points, (PointCloud, Mesh)):
        return np.asarray(points.vertices)
    return np.asarray(_as_points(points, "points"))


def pointcloud_laplacian(points, *, method: str = "robust", n_neighbors: int = 30,
                         t: float | None = None, mollify_factor: float = 1e-5,
                         areas=None) -> Operator:
    """Laplacian :class:`Operator` of a point cloud (an (n, 3) array or a :class:`PointCloud`).

    ``method="robust"`` (Sharp & Crane 2020) or ``"belkin"`` (Belkin, Sun & Wang 2009); see the
    module docstring for the formulas and the defaults of ``t`` and ``areas`` (Belkin only).
    The mass is diagonal (``mass_kind="lumped"``).

    Parameters
    ----------
    points : array_like, shape (n, 3), or PointCloud or Mesh
        The points (a mesh's faces are ignored).
    method : {"robust", "belkin"}, default "robust"
        The tufted intrinsic-Delaunay Laplacian (N. Sharp, K. Crane, *A Laplacian for
        nonmanifold triangle meshes*, SGP 2020) or the heat-kernel point-cloud Laplacian
        (M. Belkin, J. Sun, Y. Wang, *Constructing Laplace operator from point clouds in
        ℝᵈ*, SODA 2009).
    n_neighbors : int, default 30
        Neighbours per point, in [3, n − 1] (local triangulation; Belkin: the default t).
    t : float, optional
        Belkin only: the kernel time, in squared units; default ``d̄²/8`` with ``d̄`` the
        mean distance to the ``n_neighbors``-th neighbour.
    mollify_factor : float, default 1e-5
        Intrinsic mollification, relative to the mean edge length.
    areas : array_like, shape (n,), optional
        Belkin only: the point areas ``A_i``; default the robust Laplacian's lumped mass.

    Returns
    -------
    Operator
        ``L`` and the diagonal mass; Neumann.

    Raises
    ------
    OperatorError
        An unknown method, ``n_neighbors`` out of range, or a bad ``t`` or ``areas``.

    Example
    -------
    >>> from specgeo.datasets import icosphere
    >>> op = pointcloud_laplacian(icosphere(3).vertices, method="belkin")
    """
    if method not in POINTCLOUD_METHODS:
        raise OperatorError(f"method must be one of {POINTCLOUD_METHODS}, got {method!r}")
    p = _points(points)
    n = len(p)
    if n_neighbors < 3 or n_neighbors >= n:
        raise OperatorError(f"n_neighbors must be in [3, {n - 1}] for {n} points, "
                            f"got {n_neighbors}")
    params = {"n_neighbors": int(n_neighbors), "mollify_factor": float(mollify_factor)}
    if method == "robust":
        L, M = _robust().point_cloud_laplacian(p, mollify_factor, n_neighbors)
        return Operator(L, M, "robust", "lumped", "neumann", None, params)

    if areas is None:
        _, M = _robust().point_cloud_laplacian(p, mollify_factor, n_neighbors)
        a = M.diagonal()
    else:
        a = np.asarray(areas, dtype=np.float64)
        if a.shape != (n,) or not np.isfinite(a).all() or (a <= 0).any():
            raise OperatorError(f"areas must be a positive finite array of shape ({n},)")
    tree = cKDTree(p)
    if t is None:
        d, _ = tree.query(p, n_neighbors + 1)
        t = float(np.mean(d[:, -1]) ** 2 / 8.0)
    if not t > 0:
        raise OperatorError(f"t must be > 0, got {t}")
    dist = tree.sparse_distance_matrix(tree, 6.0 * np.sqrt(t), output_type="coo_matrix")
    off = dist.row != dist.col
    i, j, r = dist.row[off], dist.col[off], dist.data[off]
    w = a[i] * a[j] * np.exp(-r**2 / (4.0 * t)) / (4.0 * np.pi * t**2)
    W = sp.coo_matrix((w, (i, j)), shape=(n, n)).tocsr()
    W = 0.5 * (W + W.T)  # exactly symmetric despite rounding in the distances
    L = sp.diags(np.asarray(W.sum(axis=1)).ravel()) - W
    params.update(t=t, user_areas=areas is not None)
    return Operator(L.tocsr(), sp.diags(a).tocsr(), "belkin", "lumped", "neumann", None, params)


def robust_mesh_laplacian(mesh: Mesh, mollify_factor: float = 1e-5) -> Operator:
    """Tufted intrinsic-Delaunay Laplacian of a triangle mesh (Sharp & Crane 2020).

    Works on non-manifold and badly triangulated meshes; Neumann condition, lumped mass.
    Unreferenced vertices are constrained (they have no mass).

    Parameters
    ----------
    mesh : Mesh
        An embedded triangle mesh with at least one face.
    mollify_factor : float, default 1e-5
        Intrinsic mollification, relative to the mean edge length.

    Returns
    -------
    Operator
        ``kind="robust"``, lumped mass.

    Raises
    ------
    OperatorError
        A mesh with only an intrinsic metric or without faces.
    """
    if mesh.face_lengths is not None:
        raise OperatorError("robust_mesh_laplacian needs an embedded mesh (it has face_lengths)")
    if mesh.n_faces == 0:
        raise OperatorError("mesh has no faces")
    L, M = _robust().mesh_laplacian(np.asarray(mesh.vertices), np.asarray(mesh.faces),
                                    mollify_factor)
    if not mesh.referenced.all():  # the package puts 1 on their diagonal; specgeo uses 0
        keep = sp.diags(mesh.referenced.astype(np.float64))
        L, M = keep @ L @ keep, keep @ M @ keep
        L.eliminate_zeros(), M.eliminate_zeros()
    return Operator(L, M, "robust", "lumped", "neumann", ~mesh.referenced,
                    {"mollify_factor": float(mollify_factor)})
