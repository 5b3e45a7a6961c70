"""Mesh diagnostics: sizes, geometry, topology and defects, in one vectorised pass.

:func:`report` returns a frozen :class:`MeshReport` (or :class:`TetMeshReport`);
``to_dict()`` gives plain JSON-friendly values and :func:`format_report` a readable text.
Nothing here loops over faces in Python; the cost is a few sorts of the 3m half-edges.
"""

from __future__ import annotations

import dataclasses
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import connected_components, minimum_spanning_tree

from .core import Mesh, TetMesh

__all__ = ["MeshReport", "TetMeshReport", "report", "format_report"]

DEGENERATE_RTOL = 1e-12  # a face is degenerate when area <= DEGENERATE_RTOL * bbox_diagonal**2


# ------------------------------------------------------------ shared helpers
def _bbox(v: np.ndarray):
    if len(v) == 0:
        z = (0.0, 0.0, 0.0)
        return z, z, 0.0
    lo, hi = v.min(axis=0), v.max(axis=0)
    return tuple(map(float, lo)), tuple(map(float, hi)), float(np.linalg.norm(hi - lo))


def degenerate_faces(mesh: Mesh) -> np.ndarray:
    """(m,) bool: face area <= 1e-12 * bbox_diagonal² (zero-area faces always)."""
    diag = _bbox(mesh.vertices)[2]
    return mesh.face_areas <= DEGENERATE_RTOL * diag**2


def row_keys(a: np.ndarray) -> np.ndarray | None:
    """One int64 per row of a non-negative int array, order-preserving; None if too large."""
    if len(a) == 0 or not np.issubdtype(a.dtype, np.integer) or a.min() < 0:
        return None
    base = int(a.max()) + 1
    if base ** a.shape[1] >= 2**62:
        return None
    key = np.zeros(len(a), dtype=np.int64)
    for c in range(a.shape[1]):
        key = key * base + a[:, c]
    return key


def duplicate_rows(a: np.ndarray) -> np.ndarray:
    """(n,) bool: row equals an earlier row (for float rows -0.0 == 0.0)."""
    dup = np.zeros(len(a), dtype=bool)
    if len(a) < 2:
        return dup
    key = row_keys(a)
    if key is not None:
        order = np.argsort(key, kind="stable")
        same = key[order[1:]] == key[order[:-1]]
    else:  # lexicographic sort of the rows (stable: the first copy comes first)
        order = np.lexsort(a.T[::-1])
        s = a[order]
        same = (s[1:] == s[:-1]).all(axis=1)
    dup[order[1:][same]] = True
    return dup


def duplicate_faces(faces: np.ndarray) -> np.ndarray:
    """(m,) bool: face has the same vertex set as an earlier face."""
    return duplicate_rows(np.sort(faces, axis=1))


def _corners_of_half_edges(m: int):
    """Corner ids (c*m + i) at the start and end of each half-edge (row j*m + i)."""
    h = np.arange(3 * m)
    j, fi = h // m, h % m
    return ((j + 1) % 3) * m + fi, ((j + 2) % 3) * m + fi


def corner_fans(mesh: Mesh) -> np.ndarray:
    """(3m,) fan label of each corner (id c*m + i, corner c of face i).

    Corners at one vertex are in one fan when their faces are linked around that vertex by
    shared edges (of any multiplicity).  Labels are unique across vertices.
    """
    m = mesh.n_faces
    if m == 0:
        return np.zeros(0, dtype=np.int64)
    he = mesh._half_edges          # row j*m + i: edge of face i opposite its corner j
    inv = mesh._edge_index[1]
    ca, cb = _corners_of_half_edges(m)
    lo_first = he[:, 0] < he[:, 1]
    c_lo, c_hi = np.where(lo_first, ca, cb), np.where(lo_first, cb, ca)
    order = np.argsort(inv, kind="stable")
    same = inv[order[1:]] == inv[order[:-1]]
    a, b = order[:-1][same], order[1:][same]  # consecutive half-edges of one edge
    rows = np.concatenate([c_lo[a], c_hi[a]])
    cols = np.concatenate([c_lo[b], c_hi[b]])
    g = sp.coo_matrix((np.ones(len(rows), dtype=np.int8), (rows, cols)), shape=(3 * m, 3 * m))
    return connected_components(g, directed=False)[1].astype(np.int64)


def vertex_fan_counts(mesh: Mesh, fans: np.ndarray | None = None) -> np.ndarray:
    """(n,) number of fans around each vertex: 1 if manifold, 0 if unreferenced, more at
    pinch (bow-tie) vertices."""
    m, n = mesh.n_faces, mesh.n_vertices
    if m == 0:
        return np.zeros(n, dtype=np.int64)
    lab = corner_fans(mesh) if fans is None else fans
    first = np.full(lab.max() + 1, 3 * m)
    np.minimum.at(first, lab, np.arange(3 * m))
    return np.bincount(mesh.faces.T.ravel()[first], minlength=n)  # corner c*m+i -> f[i, c]


def boundary_loop_lengths(mesh: Mesh, fans: np.ndarray | None = None) -> list[int]:
    """Edge counts (= vertex counts) of the boundary loops, longest first.

    Loops are traced through fans, so two loops touching at a pinch vertex stay separate.
    """
    m = mesh.n_faces
    if m == 0:
        return []
    _, inv, counts = mesh._edge_index
    hb = np.flatnonzero(counts[inv] == 1)
    if len(hb) == 0:
        return []
    lab = corner_fans(mesh) if fans is None else fans
    ca, cb = _corners_of_half_edges(m)
    k = int(lab.max()) + 1
    g = sp.coo_matrix((np.ones(len(hb)), (lab[ca[hb]], lab[cb[hb]])), shape=(k, k))
    comp = connected_components(g, directed=False)[1]
    sizes = np.bincount(comp[lab[ca[hb]]])
    return sorted(map(int, sizes[sizes > 0]), reverse=True)


def orientation_solve(mesh: Mesh):
    """Consistent orientation over manifold edges, per patch of manifold face adjacency.

    Returns ``(flip, patch, n_conflicts)``: which faces to flip, the patch label of each face,
    and the number of manifold edges still inconsistent afterwards (> 0 only on
    non-orientable patches).  Per patch the choice flips the fewer faces, except that a closed
    orientable patch is oriented to enclose positive signed volume.
    """
    f, m = mesh.faces, mesh.n_faces
    if m == 0:
        return np.zeros(0, bool), np.zeros(0, np.int64), 0
    he = mesh._half_edges
    _, inv, counts = mesh._edge_index
    hface = np.tile(np.arange(m), 3)
    h = np.flatnonzero(counts[inv] == 2)
    h = h[np.argsort(inv[h], kind="stable")]
    a, b = h[0::2], h[1::2]
    fa, fb = hface[a], hface[b]
    same = he[a, 0] == he[b, 0]  # same direction: the two faces disagree
    g = sp.coo_matrix((np.ones(len(fa)), (fa, fb)), shape=(m, m)).tocsr()
    n_patch, patch = connected_components(g, directed=False)
    # spanning forest of the patches, then parity along it by a double-cover labelling
    forest = minimum_spanning_tree(g.astype(bool).astype(np.float64)).tocoo()
    ti, tj = forest.row.astype(np.int64), forest.col.astype(np.int64)
    key = np.minimum(fa, fb) * m + np.maximum(fa, fb)
    ukey, first = np.unique(key, return_index=True)
    tsame = same[first[np.searchsorted(ukey, np.minimum(ti, tj) * m + np.maximum(ti, tj))]]
    r = np.concatenate([ti, ti + m])
    c = np.concatenate([np.where(tsame, tj + m, tj), np.where(tsame, tj, tj + m)])
    _, lab = connected_components(sp.coo_matrix((np.ones(len(r)), (r, c)), shape=(2 * m, 2 * m)),
                                  directed=False)
    root = np.full(n_patch, m)
    np.minimum.at(root, patch, np.arange(m))
    flip = lab[:m] != lab[root[patch]]
    size = np.bincount(patch, minlength=n_patch)
    nflip = np.bincount(patch, weights=flip, minlength=n_patch)
    flip ^= (nflip > size / 2)[patch]
    bad = same ^ flip[fa] ^ flip[fb]
    conflicts = np.bincount(patch[fa[bad]], minlength=n_patch)
    # closed orientable patches: positive enclosed volume
    v = mesh.vertices[f]
    vol = np.einsum("ij,ij->i", v[:, 0], np.cross(v[:, 1], v[:, 2])) / 6 * np.where(flip, -1, 1)
    open_face = (counts[inv].reshape(3, m) != 2).any(axis=0)
    closed = (np.bincount(patch, weights=open_face, minlength=n_patch) == 0) & (conflicts == 0)
    pvol = np.bincount(patch, weights=vol, minlength=n_patch)
    flip ^= (closed & (pvol < 0))[patch]
    return flip, patch.astype(np.int64), int(conflicts.sum())


# ------------------------------------------------------------------ reports
@dataclass(frozen=True)
class MeshReport:
    """Diagnostics of a triangle :class:`Mesh` (see :func:`report` for the definitions).

    Attributes
    ----------
    n_vertices, n_faces, n_edges : int
        Element counts.
    area : float
        Total face area, in squared mesh units.
    bbox_min, bbox_max : tuple of float
        Corners of the axis-aligned bounding box.
    bbox_diagonal, mean_edge_length : float
        Lengths, in mesh units.
    n_boundary_edges, n_boundary_loops : int
        Boundary counts.
    boundary_loop_lengths : tuple of int
        Edges per boundary loop.
    n_components : int
        Edge-connected components.
    component_sizes : tuple of int
        Vertices per component.
    euler_characteristic : int
        ``V − E + F``.
    genus : int or None
        For closed, connected, orientable manifolds only.
    n_unreferenced_vertices, n_duplicate_vertices, n_degenerate_faces, n_duplicate_faces : int
        Defect counts.
    n_nonmanifold_edges, n_nonmanifold_vertices, n_repeated_directed_edges : int
        Topological defect counts.
    is_oriented, is_orientable, is_closed, is_manifold : bool
        Topological flags.
    signed_volume : float or None
        Enclosed volume, for closed oriented meshes only.
    """

    n_vertices: int
    n_faces: int
    n_edges: int
    area: float
    bbox_min: tuple
    bbox_max: tuple
    bbox_diagonal: float
    mean_edge_length: float
    n_boundary_edges: int
    n_boundary_loops: int
    boundary_loop_lengths: tuple
    n_components: int
    component_sizes: tuple
    euler_characteristic: int
    genus: int | None
    n_unreferenced_vertices: int
    n_duplicate_vertices: int
    n_degenerate_faces: int
    n_duplicate_faces: int
    n_nonmanifold_edges: int
    n_nonmanifold_vertices: int
    n_repeated_directed_edges: int
    is_oriented: bool
    is_orientable: bool
    is_closed: bool
    is_manifold: bool
    signed_volume: float | None

    def to_dict(self) -> dict:
        """Plain Python values (lists for tuples), ready for ``json.dumps``."""
        return {k: list(v) if isinstance(v, tuple) else v
                for k, v in dataclasses.asdict(self).items()}


@dataclass(frozen=True)
class TetMeshReport:
    """Diagnostics of a :class:`TetMesh` (see :func:`report`).

    Attributes
    ----------
    n_vertices, n_tets : int
        Element counts.
    volume : float
        Total volume, in cubed mesh units.
    bbox_min, bbox_max : tuple of float
        Corners of the axis-aligned bounding box.
    bbox_diagonal, mean_edge_length : float
        Lengths, in mesh units.
    n_inverted_tets, n_degenerate_tets, n_duplicate_tets : int
        Tets of negative signed volume, of volume ≤ 1e-12·bbox_diagonal³, and repeating
        an earlier tet's vertex set.
    n_boundary_faces, n_boundary_vertices, n_unreferenced_vertices, n_components : int
        Counts of the boundary surface and of the connectivity.
    is_oriented : bool
        Every tet has positive signed volume.
    """

    n_vertices: int
    n_tets: int
    volume: float
    bbox_min: tuple
    bbox_max: tuple
    bbox_diagonal: float
    mean_edge_length: float
    n_inverted_tets: int
    n_degenerate_tets: int
    n_duplicate_tets: int
    n_boundary_faces: int
    n_boundary_vertices: int
    n_unreferenced_vertices: int
    n_components: int
    is_oriented: bool

    to_dict = MeshReport.to_dict


def _mesh_report(mesh: Mesh) -> MeshReport:
    v, f, m = mesh.vertices, mesh.faces, mesh.n_faces
    bmin, bmax, diag = _bbox(v)
    counts = mesh.edge_face_counts
    he = mesh._half_edges
    n_rep = int(duplicate_rows(he).sum()) if m else 0
    nm_edges = int((counts > 2).sum())
    fans = corner_fans(mesh)
    nm_verts = int((vertex_fan_counts(mesh, fans) > 1).sum())
    loops = boundary_loop_lengths(mesh, fans)
    labels = mesh.component_labels
    comp = np.bincount(labels[labels >= 0]) if m else np.zeros(0, int)
    closed = m > 0 and not (counts == 1).any()
    manifold = nm_edges == 0 and nm_verts == 0
    oriented = n_rep == 0
    _, _, conflicts = orientation_solve(mesh)
    chi = mesh.euler_characteristic
    genus = None
    if closed and manifold and len(comp) == 1 and conflicts == 0 and chi % 2 == 0:
        genus = (2 - chi) // 2
    volume = None
    if closed and oriented:
        t = v[f]
        volume = float(np.einsum("ij,ij->", t[:, 0], np.cross(t[:, 1], t[:, 2])) / 6)
    return MeshReport(
        n_vertices=mesh.n_vertices, n_faces=m, n_edges=len(mesh.edges), area=mesh.area,
        bbox_min=bmin, bbox_max=bmax, bbox_diagonal=diag,
        mean_edge_length=mesh.mean_edge_length,
        n_boundary_edges=int((counts == 1).sum()), n_boundary_loops=len(loops),
        boundary_loop_lengths=tuple(loops), n_components=len(comp),
        component_sizes=tuple(sorted(map(int, comp), reverse=True)),
        euler_characteristic=chi, genus=genus,
        n_unreferenced_vertices=int((~mesh.referenced).sum()),
        n_duplicate_vertices=int(duplicate_rows(v + 0.0).sum()),
        n_degenerate_faces=int(degenerate_faces(mesh).sum()),
        n_duplicate_faces=int(duplicate_faces(f).sum()),
        n_nonmanifold_edges=nm_edges, n_nonmanifold_vertices=nm_verts,
        n_repeated_directed_edges=n_rep, is_oriented=oriented, is_orientable=conflicts == 0,
        is_closed=closed, is_manifold=manifold, signed_volume=volume)


def _tet_report(tm: TetMesh) -> TetMeshReport:
    v, t = tm.vertices, tm.tets
    bmin, bmax, diag = _bbox(v)
    sv = tm.signed_volumes
    e = np.sort(np.concatenate([t[:, p] for p in ([0, 1], [0, 2], [0, 3], [1, 2], [1, 3],
                                                   [2, 3])]), axis=1)
    e = np.unique(e, axis=0) if len(e) else e.reshape(0, 2)
    ref = np.zeros(len(v), dtype=bool)
    ref[t.ravel()] = True
    n = len(v)
    if len(e):
        g = sp.coo_matrix((np.ones(len(e)), (e[:, 0], e[:, 1])), shape=(n, n))
        _, lab = connected_components(g, directed=False)
        n_comp = len(np.unique(lab[ref]))
    else:
        n_comp = 0
    return TetMeshReport(
        n_vertices=n, n_tets=tm.n_tets, volume=tm.volume, bbox_min=bmin, bbox_max=bmax,
        bbox_diagonal=diag,
        mean_edge_length=float(np.linalg.norm(v[e[:, 0]] - v[e[:, 1]], axis=1).mean())
        if len(e) else 0.0,
        n_inverted_tets=int((sv < 0).sum()),
        n_degenerate_tets=int((np.abs(sv) <= DEGENERATE_RTOL * diag**3).sum()),
        n_duplicate_tets=int(duplicate_rows(np.sort(t, axis=1)).sum()),
        n_boundary_faces=len(tm.boundary_faces), n_boundary_vertices=len(tm.boundary_vertices),
        n_unreferenced_vertices=int((~ref).sum()), n_components=n_comp,
        is_oriented=bool((sv > 0).all()))


def report(mesh) -> MeshReport | TetMeshReport:
    """Diagnose a :class:`Mesh` (-> :class:`MeshReport`) or :class:`TetMesh`.

    Definitions: duplicate vertices have exactly equal coordinates as an earlier vertex;
    degenerate faces have area <= 1e-12·bbox_diagonal²; duplicate faces repeat the vertex set
    of an earlier face; non-manifold edges have more than two faces; a non-manifold vertex has
    incident faces forming more than one edge-connected fan (pinch / bow-tie).  ``is_oriented``
    means no directed edge is used twice (so every interior manifold edge is traversed in
    opposite directions); ``is_orientable`` that such an orientation exists over the manifold
    edges.  ``genus`` is given for closed, connected, orientable manifolds and
    ``signed_volume`` for closed oriented meshes.

    Parameters
    ----------
    mesh : Mesh or TetMesh
        The mesh to diagnose.

    Returns
    -------
    MeshReport or TetMeshReport
        The diagnostics.

    Raises
    ------
    TypeError
        ``mesh`` is neither a Mesh nor a TetMesh.
    """
    if isinstance(mesh, TetMesh):
        return _tet_report(mesh)
    if isinstance(mesh, Mesh):
        return _mesh_report(mesh)
    raise TypeError(f"report() expects a Mesh or TetMesh, got {type(mesh).__name__}")


def format_report(rep) -> str:
    """Human-readable multi-line text of a :class:`MeshReport` / :class:`TetMeshReport`.

    Parameters
    ----------
    rep : MeshReport or TetMeshReport
        The report.

    Returns
    -------
    str
        A title line and one ``name  value`` line per field (floats to 6 digits, long
        tuples cut after 10 items).
    """
    def fmt(x):
        if isinstance(x, float):
            return f"{x:.6g}"
        if isinstance(x, (tuple, list)):
            items = [fmt(i) for i in x]
            if len(items) > 10:
                items = items[:10] + [f"... ({len(x)} in all)"]
            return "(" + ", ".join(items) + ")"
        return "-" if x is None else str(x)

    d = rep.to_dict()
    w = max(map(len, d))
    title = "Tetrahedral mesh report" if isinstance(rep, TetMeshReport) else "Mesh report"
    return "\n".join([title] + [f"  {k.replace('_', ' '):<{w}}  {fmt(v)}" for k, v in d.items()])
