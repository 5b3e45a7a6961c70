"""The multi-resolution heat kernel: large times on simplified meshes, prolonged back.

Vaxman, Ben-Chen & Gotsman, "A multi-resolution approach to heat kernels on discrete
surfaces" (ACM Transactions on Graphics 29(4), SIGGRAPH 2010): the heat kernel ``K_t`` is
smooth at the length scale ``√t``, so for large t it needs far fewer degrees of freedom than
the surface has vertices.  They compute it on a hierarchy of simplified meshes and move to a
coarser level as t grows.  :class:`MultiresolutionHeatKernel` does this:

1. a hierarchy ``M₀ ⊃ M₁ ⊃ …`` by quadric-error decimation
   (:func:`~specgeo.processing.simplification.qem_decimate`), each level ``ratio`` times
   smaller, each with a prolongation ``P_ℓ`` (n × n_ℓ) to the fine mesh: every fine vertex
   is projected onto the nearest coarse face and interpolated barycentrically (rows of ``P``
   are non-negative and sum to 1);
2. for a time t, the coarsest level whose mean edge length is at most ``resolution·√t``;
3. there the coarse kernel ``K_ℓ = exp(−t L̃_ℓ) B_ℓ⁻¹`` is applied spectrum-free (the
   Padé–Chebyshev rational heat evaluator on the coarse cotangent operator, no eigenpairs;
   the paper builds it by repeated squaring ``K_{2t} = K_t B K_t`` instead), and the fine
   kernel is ``K(x, y) ≈ (P K_ℓ Pᵀ)(x, y)``: a row ``K(p, ·)`` is
   ``P exp(−t L̃_ℓ) B_ℓ⁻¹ P[p]ᵀ``;
4. times too small for any coarse level are done on the fine mesh, spectrum-free
   (:func:`~specgeo.kernels.heat.heat_kernel`, Padé–Chebyshev).

The interpolation error is O((h_ℓ²/t)·K), so ``resolution`` trades accuracy for speed; the
measured error-versus-speed-up table is in docs/filters.md.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp
from scipy.spatial import cKDTree

from ..mesh.core import Mesh
from ..operators.cotangent import cotan_laplacian
from ..operators.free import FreeOperator
from .heat import heat_diffuse, heat_kernel

#: default: a level may be used at time t when its mean edge length is ≤ RESOLUTION·√t
RESOLUTION = 0.5


def prolongation(fine: Mesh, coarse: Mesh, candidates: int = 12) -> sp.csr_matrix:
    """(n_fine, n_coarse) barycentric interpolation from ``coarse`` to ``fine``.

    Each fine vertex is projected on the planes of the ``candidates`` coarse faces with the
    nearest centroids (``scipy.spatial.cKDTree``); the face whose barycentric coordinates are
    the least negative is used, coordinates clipped to ≥ 0 and renormalized, so rows are
    non-negative, sum to 1 and constants are reproduced exactly.
    """
    faces = coarse.faces
    centroids = coarse.vertices[faces].mean(axis=1)
    k = min(int(candidates), len(faces))
    _, cf = cKDTree(centroids).query(fine.vertices, k=k)
    cf = cf.reshape(fine.n_vertices, k)                          # (n, k) candidate faces
    tri = coarse.vertices[faces[cf]]                             # (n, k, 3, 3)
    a, e1, e2 = tri[..., 0, :], tri[..., 1, :] - tri[..., 0, :], tri[..., 2, :] - tri[..., 0, :]
    d = fine.vertices[:, None, :] - a
    g11, g12, g22 = (np.einsum("nwi,nwi->nw", u, v) for u, v in ((e1, e1), (e1, e2), (e2, e2)))
    r1, r2 = np.einsum("nwi,nwi->nw", d, e1), np.einsum("nwi,nwi->nw", d, e2)
    det = np.maximum(g11 * g22 - g12 * g12, 1e-300)
    b1, b2 = (g22 * r1 - g12 * r2) / det, (g11 * r2 - g12 * r1) / det
    bary = np.stack([1.0 - b1 - b2, b1, b2], axis=-1)            # (n, k, 3)
    best = np.argmax(bary.min(axis=-1), axis=1)
    rows = np.arange(fine.n_vertices)
    w = np.clip(bary[rows, best], 0.0, None)
    w /= w.sum(axis=1, keepdims=True)
    cols = faces[cf[rows, best]]
    return sp.csr_matrix((w.ravel(), (np.repeat(rows, 3), cols.ravel())),
                         shape=(fine.n_vertices, coarse.n_vertices))


class MultiresolutionHeatKernel:
    """Heat kernel rows of a fine mesh from a hierarchy of simplified meshes (module
    docstring).

    Parameters
    ----------
    mesh : the fine triangle mesh (Neumann boundary on open meshes).
    ratio : vertex-count ratio between consecutive levels (> 1).
    min_vertices : the coarsest level has at least this many vertices.
    resolution : a level serves time t when its mean edge length is ≤ ``resolution·√t``.
    mass : mass matrix of every level's cotangent operator (``"fem"`` or ``"lumped"``…).

    Raises
    ------
    ValueError
        For ``ratio <= 1``, ``resolution <= 0`` or ``min_vertices`` below 4.

    Example
    -------
    >>> mr = MultiresolutionHeatKernel(mesh)
    >>> rows = mr.kernel_rows([0, 10], t=0.05)     # (n, 2), like heat_kernel(op, [0, 10], t)
    """

    def __init__(self, mesh: Mesh, ratio: float = 4.0, min_vertices: int = 200,
                 resolution: float = RESOLUTION, mass: str = "fem"):
        from ..processing.simplification import qem_decimate

        if not isinstance(mesh, Mesh):
            raise TypeError(f"expected a Mesh, got {type(mesh).__name__}")
        if not ratio > 1:
            raise ValueError(f"ratio must be > 1, got {ratio}")
        if not resolution > 0:
            raise ValueError(f"resolution must be positive, got {resolution}")
        if int(min_vertices) != min_vertices or min_vertices < 4:
            raise ValueError(f"min_vertices must be an integer ≥ 4, got {min_vertices}")
        self.mesh, self.resolution, self.mass = mesh, float(resolution), mass
        self.operator = cotan_laplacian(mesh, mass=mass)
        self.levels: list[tuple[Mesh, sp.csr_matrix]] = []   # (coarse mesh, prolongation)
        self.level_operators = []
        current = mesh
        while current.n_vertices / ratio >= min_vertices:
            coarse, _ = qem_decimate(current, int(current.n_vertices / ratio))
            self.levels.append((coarse, prolongation(mesh, coarse)))
            self.level_operators.append(FreeOperator(cotan_laplacian(coarse, mass=mass)))
            current = coarse

    @property
    def edge_lengths(self) -> list[float]:
        """Mean edge length of the fine mesh and of each coarse level."""
        return [self.mesh.mean_edge_length] + [m.mean_edge_length for m, _ in self.levels]

    def level(self, t: float) -> int:
        """0 for the fine mesh, ℓ ≥ 1 for the coarsest level usable at time t (mean edge length
        ≤ ``resolution·√t``)."""
        if not (np.isfinite(t) and t > 0):
            raise ValueError(f"t must be finite and positive, got {t}")
        ok = [i for i, h in enumerate(self.edge_lengths) if h <= self.resolution * np.sqrt(t)]
        return max(ok, default=0)

    def kernel_rows(self, points, t: float) -> np.ndarray:
        """``K_t(p, ·)`` on the fine mesh for vertex indices ``points``: (n,) for one index,
        (n, P) for P of them (the layout of :func:`~specgeo.kernels.heat.heat_kernel`)."""
        level = self.level(t)
        if level == 0:
            return heat_kernel(self.operator, points, t)
        p, n = np.atleast_1d(np.asarray(points)), self.mesh.n_vertices
        if p.dtype.kind not in "iu" or p.ndim != 1 or (len(p) and (p.min() < 0 or p.max() >= n)):
            raise IndexError(f"points must be vertex indices in [0, {n})")
        P, coarse = self.levels[level - 1][1], self.level_operators[level - 1]
        impulses = coarse.solve_mass(P[p].T.toarray())           # B_ℓ⁻¹ P[p]ᵀ, (n_ℓ, P)
        rows = P @ heat_diffuse(coarse.op, impulses, t, method="pade")   # (n, P)
        return rows[:, 0] if np.ndim(points) == 0 else rows
