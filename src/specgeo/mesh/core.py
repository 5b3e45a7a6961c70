"""Core shape types: :class:`Mesh` (triangles), :class:`PointCloud`, :class:`TetMesh`.

Each is a small immutable container around numpy arrays, validated on construction
(finite coordinates, face indices in range, no repeated index inside one face).  Derived
quantities are computed lazily, once.  Validation never modifies data: problems that a
valid array can still have (degenerate faces, duplicate vertices, non-manifold edges…) are
reported by :func:`specgeo.mesh.report` and fixed, explicitly, by :func:`specgeo.mesh.repair`.
"""

from __future__ import annotations

from functools import cached_property

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components

from ..errors import MeshError


def _as_points(points, what: str) -> np.ndarray:
    pts = np.asarray(points, dtype=np.float64)
    if pts.ndim != 2 or pts.shape[1] not in (2, 3):
        raise MeshError(f"{what} must have shape (n, 3) (or (n, 2)), got {pts.shape}")
    if pts.shape[1] == 2:  # planar input lies in z = 0
        pts = np.hstack([pts, np.zeros((len(pts), 1))])
    bad = ~np.isfinite(pts).all(axis=1)
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise MeshError(f"{what}: {int(bad.sum())} vertex/vertices with non-finite "
                        f"coordinates, first is vertex {i} = {pts[i].tolist()}")
    pts = np.ascontiguousarray(pts)
    pts.setflags(write=False)
    return pts


def _as_cells(cells, n_vertices: int, arity: int, what: str) -> np.ndarray:
    arr = np.asarray(cells)
    if arr.size == 0:
        arr = arr.reshape(0, arity)
    if arr.ndim != 2 or arr.shape[1] != arity:
        raise MeshError(f"{what} must have shape (m, {arity}), got {arr.shape}")
    if not np.issubdtype(arr.dtype, np.integer):
        if not np.all(np.isfinite(arr)) or np.any(arr != np.round(arr)):
            raise MeshError(f"{what} must hold integer vertex indices")
    arr = np.ascontiguousarray(arr, dtype=np.int64)
    out = (arr < 0) | (arr >= n_vertices)
    if out.any():
        c = int(np.flatnonzero(out.any(axis=1))[0])
        raise MeshError(f"{what[:-1]} {c} = {arr[c].tolist()} has a vertex index out of "
                        f"range [0, {n_vertices})")
    rep = np.zeros(len(arr), bool)
    for i in range(arity):                   # every pair of corners (no row sort)
        for j in range(i + 1, arity):
            rep |= arr[:, i] == arr[:, j]
    if rep.any():
        c = int(np.flatnonzero(rep)[0])
        raise MeshError(f"{what[:-1]} {c} = {arr[c].tolist()} repeats a vertex index")
    arr.setflags(write=False)
    return arr


class PointCloud:
    """A set of points in R³ (``points`` (n, 3) float64), optionally with normals.

    Parameters
    ----------
    points : array_like, shape (n, 3) or (n, 2)
        Finite coordinates; (n, 2) points are lifted to z = 0.
    normals : array_like, shape (n, 3), optional
        One normal per point.

    Raises
    ------
    MeshError
        Points or normals of the wrong shape or not finite, or normals of another length.
    """

    def __init__(self, points, normals=None):
        self.points = _as_points(points, "points")
        self.normals = None if normals is None else _as_points(normals, "normals")
        if self.normals is not None and len(self.normals) != len(self.points):
            raise MeshError("normals and points differ in length")

    @property
    def n_vertices(self) -> int:
        return len(self.points)

    vertices = property(lambda self: self.points)

    def __repr__(self) -> str:
        return f"PointCloud(n_vertices={self.n_vertices})"


class Mesh:
    """A triangle mesh: ``vertices`` (n, 3) float64 and ``faces`` (m, 3) int64.

    Parameters
    ----------
    vertices, faces
        Arrays (or anything numpy converts).  (n, 2) vertices are lifted to z = 0.
    face_lengths
        Optional intrinsic metric: (m, 3) edge lengths, entry ``[f, i]`` the length of the
        edge of face ``f`` opposite its ``i``-th corner.  When given it replaces the
        embedding for every intrinsic quantity (areas, angles, operators); the vertices are
        then only used for display.  This represents surfaces with no isometric embedding in
        R³, e.g. the flat torus, or intrinsic triangulations.
    """

    def __init__(self, vertices, faces, face_lengths=None):
        self.vertices = _as_points(vertices, "vertices")
        self.faces = _as_cells(faces, len(self.vertices), 3, "faces")
        if face_lengths is not None:
            fl = np.asarray(face_lengths, dtype=np.float64)
            if fl.shape != self.faces.shape or not np.isfinite(fl).all() or (fl < 0).any():
                raise MeshError("face_lengths must be finite, non-negative, shape (m, 3)")
            fl = fl.copy()
            fl.setflags(write=False)
        self.face_lengths = None if face_lengths is None else fl

    # ------------------------------------------------------------------ sizes
    @property
    def n_vertices(self) -> int:
        return len(self.vertices)

    @property
    def n_faces(self) -> int:
        return len(self.faces)

    def __repr__(self) -> str:
        return f"Mesh(n_vertices={self.n_vertices}, n_faces={self.n_faces})"

    # ------------------------------------------------------------- intrinsic
    @cached_property
    def squared_edge_lengths(self) -> np.ndarray:
        """(m, 3): squared length of the edge opposite each corner of each face."""
        if self.face_lengths is not None:
            return self.face_lengths**2
        v = self.vertices[self.faces]  # (m, 3 corners, 3)
        e = np.stack([v[:, 2] - v[:, 1], v[:, 0] - v[:, 2], v[:, 1] - v[:, 0]], axis=1)
        return np.einsum("mij,mij->mi", e, e)

    @cached_property
    def face_areas(self) -> np.ndarray:
        """(m,) triangle areas (Heron's formula in the stable squared-length form)."""
        a, b, c = self.squared_edge_lengths.T
        s = 2 * (a * b + b * c + c * a) - (a * a + b * b + c * c)
        return 0.25 * np.sqrt(np.maximum(s, 0.0))

    @property
    def area(self) -> float:
        return float(self.face_areas.sum())

    @cached_property
    def mean_edge_length(self) -> float:
        e = self.edges
        if self.face_lengths is None:
            return float(np.linalg.norm(self.vertices[e[:, 0]] - self.vertices[e[:, 1]],
                                        axis=1).mean()) if len(e) else 0.0
        # each edge once: the mean of its face-side lengths (equal on a consistent metric)
        _, inverse, counts = self._edge_index
        per_edge = np.bincount(inverse, np.sqrt(self.squared_edge_lengths.T.ravel())) / counts
        return float(per_edge.mean())

    # ----------------------------------------------------------- topology
    @cached_property
    def _half_edges(self) -> np.ndarray:
        f = self.faces
        return np.concatenate([f[:, [1, 2]], f[:, [2, 0]], f[:, [0, 1]]])  # (3m, 2)

    @cached_property
    def _edge_index(self):
        """(unique undirected edges (E, 2), inverse index of each half-edge, face count per edge)."""
        he = np.sort(self._half_edges, axis=1)
        n = max(self.n_vertices, 1)
        if n < 2**31:  # fast path: one int64 key per edge (same order as a row-wise unique)
            key, inverse, counts = np.unique(he[:, 0] * n + he[:, 1], return_inverse=True,
                                             return_counts=True)
            return np.stack([key // n, key % n], axis=1), inverse.ravel(), counts
        edges, inverse, counts = np.unique(he, axis=0, return_inverse=True, return_counts=True)
        return edges, inverse.ravel(), counts

    @property
    def edges(self) -> np.ndarray:
        """(E, 2) unique undirected edges, sorted."""
        return self._edge_index[0]

    @property
    def edge_face_counts(self) -> np.ndarray:
        """(E,) number of faces incident to each edge (1 = boundary, >2 = non-manifold)."""
        return self._edge_index[2]

    @cached_property
    def boundary_edges(self) -> np.ndarray:
        """(b, 2) boundary half-edges, oriented as in their face."""
        _, inv, counts = self._edge_index
        return self._half_edges[counts[inv] == 1]

    @cached_property
    def boundary_vertices(self) -> np.ndarray:
        """Sorted indices of vertices on a boundary edge."""
        return np.unique(self.boundary_edges)

    @cached_property
    def boundary_loops(self) -> list[np.ndarray]:
        """Boundary loops as vertex index arrays (following face orientation where possible)."""
        be = self.boundary_edges
        if len(be) == 0:
            return []
        nxt: dict[int, list[int]] = {}
        for a, b in be.tolist():
            nxt.setdefault(a, []).append(b)
        loops, used = [], set()
        for a, b in be.tolist():
            if (a, b) in used:
                continue
            loop, cur, prev = [a], b, a
            used.add((a, b))
            while cur != a:
                loop.append(cur)
                cands = [c for c in nxt.get(cur, []) if (cur, c) not in used]
                if not cands:  # open chain at a non-manifold vertex: stop here
                    break
                prev, cur = cur, cands[0]
                used.add((prev, cur))
            loops.append(np.array(loop, dtype=np.int64))
        return loops

    @cached_property
    def adjacency(self) -> sp.csr_matrix:
        """(n, n) symmetric 0/1 vertex adjacency of the edge graph."""
        e = self.edges
        n = self.n_vertices
        a = sp.coo_matrix((np.ones(len(e)), (e[:, 0], e[:, 1])), shape=(n, n))
        return (a + a.T).tocsr()

    @cached_property
    def referenced(self) -> np.ndarray:
        """(n,) bool: vertex appears in at least one face."""
        mask = np.zeros(self.n_vertices, dtype=bool)
        mask[self.faces.ravel()] = True
        return mask

    @cached_property
    def component_labels(self) -> np.ndarray:
        """(n,) connected-component label of each referenced vertex (-1 if unreferenced)."""
        _, labels = connected_components(self.adjacency, directed=False)
        labels = labels.astype(np.int64)
        labels[~self.referenced] = -1
        # relabel 0..c-1 in order of first appearance
        ref = labels[labels >= 0]
        _, first = np.unique(ref, return_index=True)
        order = np.unique(ref)[np.argsort(first)]
        remap = np.full(labels.max() + 2 if len(labels) else 1, -1)
        remap[order] = np.arange(len(order))
        return np.where(labels >= 0, remap[labels], -1)

    @property
    def n_components(self) -> int:
        return int(self.component_labels.max() + 1) if self.n_faces else 0

    @property
    def euler_characteristic(self) -> int:
        return int(self.referenced.sum()) - len(self.edges) + self.n_faces

    @cached_property
    def face_normals(self) -> np.ndarray:
        """(m, 3) unit normals (zero for degenerate faces) of the embedding."""
        v = self.vertices[self.faces]
        nrm = np.cross(v[:, 1] - v[:, 0], v[:, 2] - v[:, 0])
        ln = np.linalg.norm(nrm, axis=1, keepdims=True)
        return np.divide(nrm, ln, out=np.zeros_like(nrm), where=ln > 0)

    @cached_property
    def vertex_normals(self) -> np.ndarray:
        """(n, 3) area-weighted unit vertex normals."""
        v = self.vertices[self.faces]
        nrm = np.cross(v[:, 1] - v[:, 0], v[:, 2] - v[:, 0])
        out = np.zeros_like(self.vertices)
        for c in range(3):
            np.add.at(out, self.faces[:, c], nrm)
        ln = np.linalg.norm(out, axis=1, keepdims=True)
        return np.divide(out, ln, out=np.zeros_like(out), where=ln > 0)


class TetMesh:
    """A tetrahedral mesh: ``vertices`` (n, 3) float64 and ``tets`` (m, 4) int64.

    Parameters
    ----------
    vertices : array_like, shape (n, 3)
        Finite coordinates.
    tets : array_like of int, shape (m, 4)
        Vertex indices of each tetrahedron, in range and distinct within a tet.

    Raises
    ------
    MeshError
        Arrays of the wrong shape, non-finite coordinates, non-integer, out-of-range or
        repeated indices.
    """

    def __init__(self, vertices, tets):
        self.vertices = _as_points(vertices, "vertices")
        self.tets = _as_cells(tets, len(self.vertices), 4, "tets")

    @property
    def n_vertices(self) -> int:
        return len(self.vertices)

    @property
    def n_tets(self) -> int:
        return len(self.tets)

    def __repr__(self) -> str:
        return f"TetMesh(n_vertices={self.n_vertices}, n_tets={self.n_tets})"

    @cached_property
    def signed_volumes(self) -> np.ndarray:
        """(m,) signed volumes (positive for positively oriented tets)."""
        v = self.vertices[self.tets]
        return np.einsum("mi,mi->m", np.cross(v[:, 1] - v[:, 0], v[:, 2] - v[:, 0]),
                         v[:, 3] - v[:, 0]) / 6.0

    @property
    def volume(self) -> float:
        return float(np.abs(self.signed_volumes).sum())

    @cached_property
    def boundary_faces(self) -> np.ndarray:
        """(b, 3) triangles that belong to exactly one tet (the boundary surface)."""
        t = self.tets
        tri = np.concatenate([t[:, [1, 2, 3]], t[:, [0, 3, 2]], t[:, [0, 1, 3]], t[:, [0, 2, 1]]])
        # orient outward for positively oriented tets, flip those of negative ones
        neg = np.tile(self.signed_volumes < 0, 4)
        tri[neg] = tri[neg][:, [0, 2, 1]]
        key = np.sort(tri, axis=1)
        _, inv, counts = np.unique(key, axis=0, return_inverse=True, return_counts=True)
        return tri[counts[inv.ravel()] == 1]

    @cached_property
    def boundary_vertices(self) -> np.ndarray:
        return np.unique(self.boundary_faces)

    def boundary_mesh(self) -> Mesh:
        """The boundary surface as a :class:`Mesh` over the same vertex array."""
        return Mesh(self.vertices, self.boundary_faces)
