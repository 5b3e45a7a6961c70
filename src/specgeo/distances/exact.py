"""Exact polyhedral geodesic distances, the reference for evaluation (references §6).

Through ``pygeodesic`` (Kirsanov's implementation of the exact MMP algorithm, Mitchell,
Mount & Papadimitriou 1987, with the Surazhsky et al. 2005 improvements): the length of the
shortest path *on the surface* of the triangle mesh, not along edges.

pygeodesic crashes (segmentation fault) on non-manifold edges and does not propagate across
pinch vertices, so both are rejected with a :class:`~specgeo.errors.MeshError` (see
:func:`specgeo.mesh.repair`); there is no approximate fallback.  Vertices on no face are at
distance ``inf``, as are vertices of components without a source.
"""

from __future__ import annotations

import numpy as np

from ..errors import MeshError
from ..mesh.core import Mesh
from ..mesh.report import vertex_fan_counts


class ExactGeodesics:
    """pygeodesic on the referenced vertices of a checked mesh, built once for many queries:
    ``ExactGeodesics(mesh)(sources, targets=None)`` as :func:`exact_geodesic`.

    Parameters
    ----------
    mesh : Mesh
        An embedded manifold triangle mesh with faces.

    Raises
    ------
    MeshError
        An intrinsic-metric mesh, no faces, a non-manifold edge or pinch vertex, or a
        pygeodesic failure.
    ValueError
        Points that are not vertex indices, or a source on no face.
    IndexError
        A vertex index out of range.
    """

    def __init__(self, mesh: Mesh):
        if not isinstance(mesh, Mesh):
            raise TypeError(f"mesh must be a Mesh, got {type(mesh).__name__}")
        if mesh.face_lengths is not None:
            raise MeshError("exact geodesics need vertex positions; this mesh has an "
                            "intrinsic metric (face_lengths)")
        if mesh.n_faces == 0:
            raise MeshError("mesh has no faces")
        bad_edges = int((mesh.edge_face_counts > 2).sum())
        pinch = int((vertex_fan_counts(mesh) > 1).sum())
        if bad_edges or pinch:
            raise MeshError(f"exact geodesics need a manifold mesh: {bad_edges} non-manifold "
                            f"edge(s), {pinch} pinch vertex/vertices (specgeo.mesh.repair "
                            "removes duplicate faces)")
        import pygeodesic.geodesic as geodesic

        self.n = mesh.n_vertices
        self.kept = np.flatnonzero(mesh.referenced)
        self.local = np.full(self.n, -1, dtype=np.int64)
        self.local[self.kept] = np.arange(len(self.kept))
        self._alg = geodesic.PyGeodesicAlgorithmExact(
            np.ascontiguousarray(mesh.vertices[self.kept]),
            np.ascontiguousarray(self.local[mesh.faces], dtype=np.int32))

    def indices(self, points, what: str) -> np.ndarray:
        p = np.asarray(points)
        if p.dtype.kind not in "iu" or p.ndim > 1 or p.size == 0:
            raise ValueError(f"{what} must be one or more vertex indices (an int or a "
                             f"non-empty 1-D int array), got dtype {p.dtype}, shape {p.shape}")
        p = np.atleast_1d(p).astype(np.int64)
        if p.min() < 0 or p.max() >= self.n:
            raise IndexError(f"{what}: vertex index out of range [0, {self.n}): "
                             f"{p[(p < 0) | (p >= self.n)][:5]}")
        return p

    def distances(self, sources: np.ndarray, targets: np.ndarray) -> np.ndarray:
        """Distances from the nearest source to each target (global indices)."""
        s = self.local[sources]
        if (s < 0).any():
            raise ValueError(f"sources {sources[s < 0][:5]} are on no face")
        t = self.local[targets]
        out = np.full(len(targets), np.inf)
        on = t >= 0
        d, _ = self._alg.geodesicDistances(s.astype(np.int32), t[on].astype(np.int32))
        if d is None:
            raise MeshError("pygeodesic failed on this mesh")
        out[on] = d
        return out

    def __call__(self, sources, targets=None) -> np.ndarray:
        s = self.indices(sources, "sources")
        t = np.arange(self.n) if targets is None else self.indices(targets, "targets")
        d = self.distances(s, t)
        return d[0] if targets is not None and np.ndim(targets) == 0 else d


def exact_geodesic(mesh: Mesh, sources, targets=None) -> np.ndarray:
    """Exact geodesic distance from the nearest of ``sources`` to every vertex (or to each of
    ``targets``): an (n,) or (len(targets),) array (a float for a scalar target).

    Example
    -------
    >>> d = exact_geodesic(mesh, [0, 17])   # distance to the nearer of vertices 0 and 17

    The exact polyhedral distance (MMP window propagation, J. S. B. Mitchell, D. M. Mount,
    C. H. Papadimitriou, *The discrete geodesic problem*, SIAM J. Computing 1987; the
    ``pygeodesic`` package), in mesh units; ``inf`` at unreferenced vertices.

    Parameters
    ----------
    mesh : Mesh
        An embedded manifold triangle mesh with faces.
    sources : int or array_like of int
        Source vertices.
    targets : int or array_like of int, optional
        Target vertices; default every vertex.

    Returns
    -------
    numpy.ndarray or float
        (n,), (len(targets),), or a float for a scalar target.

    Raises
    ------
    MeshError
        An intrinsic-metric mesh, no faces, a non-manifold edge or pinch vertex, or a
        pygeodesic failure.
    ValueError
        Points that are not vertex indices, or a source on no face.
    IndexError
        A vertex index out of range.
    """
    return ExactGeodesics(mesh)(sources, targets)


def geodesic_matrix(mesh: Mesh, points) -> np.ndarray:
    """The symmetric (P, P) matrix of exact geodesic distances between ``points``.

    One MMP propagation per point; the two computed values of each pair (equal up to
    rounding) are averaged and the diagonal is 0.  Correspondence errors are usually
    reported divided by ``√mesh.area``.

    Parameters
    ----------
    mesh : Mesh
        An embedded manifold triangle mesh with faces.
    points : array_like of int, shape (P,)
        Vertex indices.

    Returns
    -------
    numpy.ndarray, shape (P, P)
        The distances, in mesh units.

    Raises
    ------
    MeshError
        An intrinsic-metric mesh, no faces, a non-manifold edge or pinch vertex, or a
        pygeodesic failure.
    ValueError
        Points that are not vertex indices, or a source on no face.
    IndexError
        A vertex index out of range.
    """
    ex = ExactGeodesics(mesh)
    p = ex.indices(points, "points")
    d = np.stack([ex.distances(p[i:i + 1], p) for i in range(len(p))])
    d = 0.5 * (d + d.T)
    np.fill_diagonal(d, 0.0)
    return d
