"""Intrinsic Delaunay triangulations by edge flips on edge lengths.

Fisher, Springborn, Bobenko & Schröder, "An algorithm for the construction of intrinsic
Delaunay triangulations with applications to digital geometry processing" (Computing 81,
2007): an interior edge ``bc`` shared by the triangles ``abc`` and ``dcb`` is *Delaunay* when
the angles α (at a) and β (at d) facing it satisfy ``cot α + cot β ≥ 0`` (α + β ≤ π).  A
non-Delaunay edge is *flipped* intrinsically: the two triangles are laid out in the plane
(b at the origin, c on the x axis, a above, d below) and the edge is replaced by the other
diagonal ``ad`` with length ``|a − d|`` of that layout.  Flipping until every interior edge is
Delaunay terminates and yields the intrinsic Delaunay triangulation of the same polyhedral
metric: same vertices, same surface (areas, geodesics), but a cotangent Laplacian with
non-negative weights (an M-matrix heat step, a discrete maximum principle).

The flips run in rounds of *independent* flips, vectorised with numpy: every non-Delaunay
candidate edge gets a rank (most violated first) and an edge flips in this round when it has
the best rank among the candidates of both its triangles, so no two flips of a round touch the
same triangle.  Only the four edges around a flipped quad are re-examined in the next round.

Mollification (Sharp & Crane, "A Laplacian for nonmanifold triangle meshes", SGP 2020):
before flipping, every edge length is increased by the same ``δ = max(0, max over corners
(ε − (l_j + l_k − l_i)))`` with ``ε = mollify_factor · h̄`` (h̄ the mean edge length), so each
triangle satisfies the triangle inequality with margin ε; ``δ = 0`` (nothing changes) unless a
triangle is degenerate to within ε.

Edges that never flip: boundary edges, non-manifold edges (more than two faces) and edges
between inconsistently oriented faces; an edge is also kept when its flip would create an
edge that already exists (the result would no longer be a simplicial complex, which
:class:`~specgeo.mesh.Mesh` requires).  The triangulation is then Delaunay everywhere else; a
:class:`~specgeo.errors.SpecgeoWarning` says how many interior edges stayed non-Delaunay.
The boundary edges, and the non-manifold edges of an embedded mesh, flip on the *double* of
the surface (:func:`delaunay_double`, the tufted cover of Sharp & Crane 2020), which is what
the heat method runs on for meshes with boundary or non-manifold edges.
"""

from __future__ import annotations

import warnings

import numpy as np

from ..errors import MeshError, SpecgeoWarning
from .core import Mesh

#: an interior edge is flipped when its cotangent sum is below ``-DELAUNAY_TOL`` (cotangents
#: are dimensionless; the tolerance keeps co-circular quads, e.g. of a regular grid, as they are)
DELAUNAY_TOL = 1e-10

#: rings of faces around the edges to check that :func:`delaunay_double` flips first
REGION_RINGS = 2

_NEXT = np.array([1, 2, 0])
_PREV = np.array([2, 0, 1])


def check_metric(mesh: Mesh) -> None:
    """Check that the squared edge lengths of ``mesh`` are finite and not all zero (the
    metric every intrinsic quantity is computed from) and that some face has an area.

    Parameters
    ----------
    mesh : Mesh
        The triangulation (its ``face_lengths`` when present, else its vertex positions).

    Raises
    ------
    MeshError
        all vertices coincident (mean edge length 0), or coordinates so large (or so small)
        that squared lengths overflow (underflow) in double precision.
    """
    if mesh.n_faces == 0:
        raise MeshError("mesh has no faces")
    with np.errstate(over="ignore", under="ignore"):
        sq = mesh.squared_edge_lengths
    # finite squared lengths ⇔ a finite mean edge length; some positive ⇔ a positive one
    # (checked on sq: the mean itself needs the unique edges, a sort)
    if not np.isfinite(sq).all():
        raise MeshError("edge lengths overflow in double precision: rescale the mesh, e.g. "
                        "to unit area, before computing with it")
    if not (sq > 0).any():
        if mesh.face_lengths is None and np.ptp(mesh.vertices[mesh.referenced], axis=0).any():
            raise MeshError("squared edge lengths underflow to 0 in double precision "
                            "(coordinates too small): rescale the mesh, e.g. to unit area")
        raise MeshError("all edges have zero length (coincident vertices): the mesh has no "
                        "metric to compute with")
    if not (mesh.face_areas > 0).any():
        raise MeshError(f"every face has zero area (mean edge length "
                        f"{mesh.mean_edge_length:.3g}; squared lengths may underflow): rescale "
                        "the mesh, e.g. to unit area")


def _areas(l: np.ndarray) -> np.ndarray:
    """Triangle areas from (…, 3) edge lengths (Heron, stable squared-length form)."""
    a, b, c = (l**2).T
    return 0.25 * np.sqrt(np.maximum(2 * (a * b + b * c + c * a) - (a * a + b * b + c * c), 0))


def _corner_cots(l: np.ndarray, area: np.ndarray) -> np.ndarray:
    """(m, 3) cotangent of the angle at every corner of every triangle (rows of edge
    lengths ``l``, ``l[:, i]`` opposite corner i; ``area`` (m,))."""
    a, b, c = l, l[:, _NEXT], l[:, _PREV]
    return (b * b + c * c - a * a) / (4.0 * np.maximum(area, 1e-300))[:, None]


def mollify(face_lengths: np.ndarray, mean_edge_length: float,
            mollify_factor: float = 1e-5) -> tuple[np.ndarray, float]:
    """Intrinsic mollification (Sharp & Crane 2020): ``(l + δ, δ)``, see the module docstring."""
    eps = mollify_factor * mean_edge_length
    l = face_lengths
    slack = l[:, _NEXT] + l[:, _PREV] - l                     # l_j + l_k − l_i per corner
    delta = float(max(0.0, (eps - slack).max()))
    return (l + delta if delta > 0 else l), delta


def flip_to_delaunay(faces, face_lengths, n_vertices: int, max_rounds: int = 100_000, *,
                     edge_ids=None, check=None):
    """Flip the edges of a triangulation given by edge lengths until it is intrinsic Delaunay.

    Parameters
    ----------
    faces : (m, 3) int
    face_lengths : (m, 3) float, ``[f, i]`` the length of the edge opposite corner i of f
        (every triangle must satisfy the triangle inequality; see :func:`mollify`)
    n_vertices : int
    max_rounds : safety bound on the number of flip rounds (never reached: the flip algorithm
        terminates, Fisher et al. 2007, Thm. 2)
    edge_ids : (m, 3) int, optional
        ``[f, i]`` the edge opposite corner i of f, for a triangulation whose edges are not
        determined by their end points (the double of :func:`delaunay_double`, where an edge
        and its mirror copy can join the same two boundary vertices).  By default edges are
        the vertex pairs and a flip that would create an existing pair is kept (the result
        stays simplicial); with ``edge_ids`` such flips are done, and only a flip that would
        join a vertex to itself, or whose quad has two sides glued to each other, is kept.
    check : (m, 3) bool, optional
        the corners whose opposite edge may be non-Delaunay (default all): the other edges
        are examined only once a flip next to them has changed their quad

    Returns
    -------
    faces, face_lengths : the flipped triangulation, same number of faces, same vertices
    n_flips : int, number of flips done
    n_kept : int, interior manifold edges left non-Delaunay (their flip would duplicate an edge)
    edge_ids : (m, 3) int, only when ``edge_ids`` is given: the edges of the flipped faces, a
        flipped edge keeping its id
    """
    F, L, n_flips, n_kept, FE, keys, _ = _flip(faces, face_lengths, n_vertices, max_rounds,
                                               edge_ids, check)
    if edge_ids is None:
        return F, L, n_flips, n_kept
    return F, L, n_flips, n_kept, keys[FE]


def _flip(faces, face_lengths, n_vertices, max_rounds, edge_ids, check, index=None):
    """:func:`flip_to_delaunay`, also returning the flipped triangulation's edges: ``FE``
    (m, 3), the edge id opposite each corner; per edge id its key (``min·n + max`` of its
    vertex pair, or the given id with ``edge_ids``) and its face count.  ``index``: the
    input mesh's ``Mesh._edge_index`` when known (the same edges, not sorted again)."""
    F = np.array(faces, dtype=np.int64)
    L = np.array(face_lengths, dtype=np.float64)
    m = len(F)
    n = max(int(n_vertices), 1)
    # half-edge s = 3f + k is the edge of f opposite corner k, from F[f,k+1] to F[f,k+2]
    tail, head = F[:, _NEXT].ravel(), F[:, _PREV].ravel()
    simplicial = edge_ids is None
    if simplicial and index is not None:                       # k-major half-edges there
        key, edge_of, counts = (index[0][:, 0] * n + index[0][:, 1],
                                index[1].reshape(3, m).T, index[2])
    elif simplicial:
        key_he = np.minimum(tail, head) * n + np.maximum(tail, head)
        key, edge_of, counts = np.unique(key_he, return_inverse=True, return_counts=True)
    else:
        given, edge_of, counts = np.unique(np.asarray(edge_ids, np.int64).ravel(),
                                           return_inverse=True, return_counts=True)
    edge_of = edge_of.ravel()
    E = len(counts)
    FE = edge_of.reshape(m, 3)                                 # edge id opposite each corner
    order = np.argsort(edge_of, kind="stable")
    start = np.concatenate([[0], np.cumsum(counts)[:-1]])
    slots = np.full((E, 2), -1, dtype=np.int64)
    slots[:, 0] = order[start]
    two = counts == 2
    slots[two, 1] = order[start[two] + 1]
    s0, s1 = slots[two, 0], slots[two, 1]
    flippable = np.zeros(E, bool)
    flippable[two] = ((tail[s0] == head[s1]) & (head[s0] == tail[s1]) if simplicial else  # opposite
                      s0 // 3 != s1 // 3)                # orientation; edge_ids: as the caller glues
    if check is not None:
        checked = np.zeros(E, bool)
        checked[edge_of[np.asarray(check, bool).ravel()]] = True
        flippable_now = flippable & checked
    else:
        flippable_now = flippable
    cand = np.flatnonzero(flippable_now)
    # face areas and the cotangent facing each half-edge, kept up to date per flip
    A = _areas(L)
    cot = _corner_cots(L, A).ravel()
    skey = np.sort(key) if simplicial else None                # the existing edges, sorted
    n_flips = 0
    for _ in range(max_rounds):
        if len(cand) == 0:
            break
        sa, sb = slots[cand, 0], slots[cand, 1]
        cot_sum = cot[sa] + cot[sb]
        bad = np.flatnonzero(cot_sum < -DELAUNAY_TOL)          # only these can flip
        cand, sa, sb, cot_sum = cand[bad], sa[bad], sb[bad], cot_sum[bad]
        f, k, g, j = sa // 3, sa % 3, sb // 3, sb % 3
        a, d = F[f, k], F[g, j]
        new_key = np.minimum(a, d) * n + np.maximum(a, d)
        if simplicial:
            pos = np.minimum(np.searchsorted(skey, new_key), E - 1)
            blocked = (a == d) | (skey[pos] == new_key)
        else:   # a Δ-complex: only a face with a repeated vertex or a self-glued quad
            blocked = (a == d) | (d == F[f, _NEXT[k]]) | (d == F[f, _PREV[k]]) | (f == g)
        viol = np.flatnonzero(~blocked)
        if len(viol) == 0:
            break
        # independent set: best-ranked candidate of both its faces; one flip per new edge
        rank = np.empty(len(viol), np.int64)
        rank[np.argsort(cot_sum[viol], kind="stable")] = np.arange(len(viol))
        best = np.full(m, len(viol), np.int64)
        np.minimum.at(best, f[viol], rank)
        np.minimum.at(best, g[viol], rank)
        sel = viol[(best[f[viol]] == rank) & (best[g[viol]] == rank)]
        _, first = np.unique(new_key[sel], return_index=True)
        sel = sel[np.sort(first)]
        e = cand[sel]
        f, k, g, j = f[sel], k[sel], g[sel], j[sel]
        a, d = a[sel], d[sel]
        k1, k2, j1, j2 = _NEXT[k], _PREV[k], _NEXT[j], _PREV[j]
        b, c = F[f, k1], F[f, k2]
        l_bc, l_ca, l_ab = L[f, k], L[f, k1], L[f, k2]
        l_bd, l_dc = L[g, j1], L[g, j2]
        # layout: b = (0, 0), c = (l_bc, 0), a above the x axis, d below it
        xa = (l_ab**2 - l_ca**2 + l_bc**2) / (2 * l_bc)
        xd = (l_bd**2 - l_dc**2 + l_bc**2) / (2 * l_bc)
        ya, yd = 2 * A[f] / l_bc, -2 * A[g] / l_bc
        l_ad = np.hypot(xa - xd, ya - yd)
        e_ca, e_ab, e_bd, e_dc = FE[f, k1], FE[f, k2], FE[g, j1], FE[g, j2]
        # re-point the outer edges' half-edge slots (computed before any write)
        moves = [(e_bd, 3 * g + j1, 3 * f), (e_ab, 3 * f + k2, 3 * f + 2),
                 (e_ca, 3 * f + k1, 3 * g), (e_dc, 3 * g + j2, 3 * g + 2)]
        cols = [(slots[x, 0] != old).astype(np.int64) for x, old, _ in moves]
        for (x, _, new), col in zip(moves, cols):
            slots[x, col] = new
        slots[e, 0], slots[e, 1] = 3 * f + 1, 3 * g + 1
        # f' = (a, b, d), g' = (d, c, a); lengths/edges opposite each corner
        F[f] = np.stack([a, b, d], axis=1)
        F[g] = np.stack([d, c, a], axis=1)
        L[f] = np.stack([l_bd, l_ad, l_ab], axis=1)
        L[g] = np.stack([l_ca, l_ad, l_dc], axis=1)
        FE[f] = np.stack([e_bd, e, e_ab], axis=1)
        FE[g] = np.stack([e_ca, e, e_dc], axis=1)
        A[f], A[g] = _areas(L[f]), _areas(L[g])
        cot.reshape(m, 3)[f] = _corner_cots(L[f], A[f])
        cot.reshape(m, 3)[g] = _corner_cots(L[g], A[g])
        if simplicial:
            skey = np.delete(skey, np.searchsorted(skey, key[e]))
            added = np.sort(new_key[sel])
            skey = np.insert(skey, np.searchsorted(skey, added), added)
            key[e] = new_key[sel]
        n_flips += len(e)
        # next round: the unflipped violators and the outer edges of the flipped quads
        mark = np.zeros(E, bool)
        mark[cand[viol]] = True
        mark[e] = False
        for x in (e_ca, e_ab, e_bd, e_dc):
            mark[x] = True
        cand = np.flatnonzero(mark & flippable)
    else:  # pragma: no cover - the flip algorithm terminates
        raise RuntimeError("intrinsic Delaunay flips did not terminate")
    # interior manifold edges still non-Delaunay (blocked flips)
    allc = np.flatnonzero(flippable)
    sa, sb = slots[allc, 0], slots[allc, 1]
    cs = cot[sa] + cot[sb]
    n_kept = int((cs < -DELAUNAY_TOL).sum())
    return F, L, n_flips, n_kept, FE, key if simplicial else given, counts


def intrinsic_delaunay(mesh: Mesh, mollify_factor: float = 1e-5, *, warn: bool = True) -> Mesh:
    """The intrinsic Delaunay triangulation of ``mesh`` (Fisher et al. 2007), mollified
    (Sharp & Crane 2020); see the module docstring.

    Parameters
    ----------
    mesh : Mesh
        embedded, or intrinsic (``face_lengths``); any number of components and boundaries.
        Non-manifold edges are kept as they are (see the module docstring).
    mollify_factor : float
        ε relative to the mean edge length (scale-invariant); 0 disables mollification.
    warn : bool
        warn when interior edges stay non-Delaunay because their flip would duplicate an
        edge (it happens at a few degree-3 vertices of real meshes: 1 edge of 30 000 on the
        TOSCA cat10 remesh); the operators built on the result call this with ``warn=False``.

    Returns
    -------
    Mesh
        same ``vertices`` (for display only), flipped ``faces`` and their ``face_lengths``;
        its cotangent weights are non-negative on every interior flippable edge.  The same
        polyhedral surface: total area, boundary edges and the lengths of unflipped edges are
        unchanged (up to the mollification δ, 0 on non-degenerate meshes).

    Raises
    ------
    MeshError
        the mesh has no usable metric (see :func:`check_metric`).

    Example
    -------
    >>> from specgeo.datasets import icosphere
    >>> idt = intrinsic_delaunay(icosphere(2))
    >>> idt.face_lengths.shape
    (320, 3)
    """
    if not isinstance(mesh, Mesh):
        raise TypeError(f"mesh must be a Mesh, got {type(mesh).__name__}")
    if not (np.isfinite(mollify_factor) and mollify_factor >= 0):
        raise ValueError(f"mollify_factor must be finite and >= 0, got {mollify_factor}")
    check_metric(mesh)
    h = mesh.mean_edge_length
    lengths, _ = mollify(np.sqrt(mesh.squared_edge_lengths), h, mollify_factor)
    small = mesh.n_vertices < 2**31                  # Mesh._edge_index's one-key form
    faces, lengths, _, kept, edge_of, keys, counts = _flip(
        mesh.faces, lengths, mesh.n_vertices, 100_000, None, None,
        mesh._edge_index if small else None)
    if kept and warn:
        warnings.warn(f"{kept} interior edge(s) stay non-Delaunay: flipping them would "
                      "duplicate an existing edge", SpecgeoWarning, stacklevel=2)
    flat = Mesh(mesh.vertices, faces, face_lengths=lengths)
    if small:                        # the flips know the edges: no second edge index
        order = np.argsort(keys)
        rank = np.empty_like(order)
        rank[order] = np.arange(len(order))
        n = max(mesh.n_vertices, 1)
        flat.__dict__["_edge_index"] = (                 # Mesh._edge_index, cached
            np.stack([keys[order] // n, keys[order] % n], axis=1), rank[edge_of.T.ravel()],
            counts[order])
    return flat


def delaunay_double(mesh: Mesh, mollify_factor: float = 1e-5) -> tuple[Mesh, np.ndarray]:
    """The intrinsic Delaunay triangulation of the *double* of a surface with boundary: the
    mesh and a mirror copy of it (faces reversed) glued along the boundary edges, a closed
    surface on which the boundary edges are interior and flip like any other edge (and the
    non-manifold edges too, glued as below).

    Functions on the mesh are the mirror-symmetric functions on the double, and the
    Neumann problem on the mesh is the closed problem on the double restricted to them: with
    ``P`` the 2n × n copy matrix of ``fold``, ``½ Pᵀ L P`` and ``½ Pᵀ B P`` are the cotangent
    stiffness and mass of the mesh on an intrinsic triangulation that is Delaunay at the
    boundary too.  This is the tufted cover of Sharp & Crane ("A Laplacian for nonmanifold
    triangle meshes", SGP 2020) of a manifold mesh, on which geometry-central's (and
    potpourri3d's) robust heat method runs: a flipped boundary edge joins a vertex to its
    mirror image.  The mesh is flipped first (:func:`intrinsic_delaunay`); then only a region
    of the double is flipped: the faces within two rings of the boundary edges, of the glued
    non-manifold edges and of the edges that flip had to keep, with the edges given by their
    sides (``edge_ids`` of :func:`flip_to_delaunay`, so that two edges may join the same
    vertices) and the region's border held fixed; the region grows (by 2, 5, 11 … rings)
    until its border edges are Delaunay too, so the result is the flip algorithm's on the
    whole double.  Every vertex
    has its own mirror copy, and the flips take a face's vertices from one side of the quad,
    so a face may hold a vertex on one sheet and its neighbour's copy on the other: only
    ``fold`` of the faces is meaningful, and only per-face quantities (areas, gradients, the
    folded matrices) of the double.  Kept: a flip that would repeat a vertex in a face (a
    self-loop of the tufted cover, at a vertex left with degree 2 by an earlier flip; 6 edges
    of 240 000 on the 40k-vertex jittered cat of benchmarks/geodesics.py) and inconsistently
    oriented edges.

    Non-manifold edges of an embedded mesh are glued as in the tufted cover: the faces
    around such an edge are ordered by the angle of their third vertex about it, and each
    side of a face (its copy on one sheet) is glued to the facing side of the next face, so
    that these edges flip too and ``½ Pᵀ L P`` is robust_laplacian's tufted Laplacian
    (tested on a three-page book and on two tetrahedra sharing an edge).  Kept instead: the
    non-manifold edges of an intrinsic mesh (``face_lengths``: no embedding to order the
    faces by) and those whose order is ambiguous (two faces at one angle, a degenerate face).

    Parameters
    ----------
    mesh : Mesh
        embedded or intrinsic, with or without boundary.
    mollify_factor : float
        as for :func:`intrinsic_delaunay`.

    Returns
    -------
    double : Mesh
        2n vertices (vertex i and its mirror copy n + i at the same position), 2m faces
        with ``face_lengths``, area twice the mesh's.
    fold : (2n,) int
        the vertex of ``mesh`` each vertex of ``double`` copies (``i mod n``).

    Raises
    ------
    MeshError
        the mesh has no usable metric (see :func:`check_metric`).
    """
    # flipping the mesh first leaves only the flips at the boundary to the double, which
    # reaches the same Delaunay triangulation (Fisher et al. 2007, Thm. 2)
    flat = intrinsic_delaunay(mesh, mollify_factor, warn=False)
    lengths = np.sqrt(flat.squared_edge_lengths)
    n, m, faces = flat.n_vertices, flat.n_faces, flat.faces
    _, inverse, counts = flat._edge_index
    edge = inverse.reshape(3, m).T                       # edge opposite each corner
    on_boundary = counts[edge] == 1
    cot = _corner_cots(lengths, _areas(lengths))
    cot_sum = np.bincount(edge.ravel(), cot.ravel(), minlength=len(counts))
    # to check: the boundary edges and the edges the simplicial flips had to keep
    check = on_boundary | ((cot_sum[edge] < -DELAUNAY_TOL) & (counts[edge] == 2))
    tufts = None if mesh.face_lengths is not None else _tufted_sides(
        flat.vertices, faces, edge, counts, base=2 * len(counts) + 6 * m)
    if tufts is not None:                                # and the glued non-manifold ones
        check |= tufts[0] >= 0
    back = [0, 2, 1]                                     # reversed corner order
    double_faces = np.concatenate([faces, n + faces[:, back]])
    double_lengths = np.concatenate([lengths, lengths[:, back]])
    near = np.zeros(n, bool)
    near[faces[check.any(axis=1)]] = True
    rings = REGION_RINGS
    while near.any():
        for _ in range(rings):                           # grow the region by `rings` rings
            near[faces[near[faces].any(axis=1)]] = True
        region = np.flatnonzero(near[faces].any(axis=1))
        flipped = _flip_double_region(n, faces, lengths, edge, counts, region, check, cot,
                                      cot_sum, tufts)
        if flipped is not None:
            double_faces[region], double_faces[m + region] = flipped[0]
            double_lengths[region], double_lengths[m + region] = flipped[1]
            break
        rings = 2 * rings + 1
    fold = np.concatenate([np.arange(n), np.arange(n)])
    return Mesh(mesh.vertices[fold], double_faces, face_lengths=double_lengths), fold


def _tufted_sides(vertices, faces, edge, counts, base):
    """The gluing of the tufted cover (Sharp & Crane 2020) around the non-manifold edges:
    ``(front, back)`` (m, 3) ids of the edge each side of a face (its copy on the front or
    the back sheet of the double) is glued along, −1 away from non-manifold edges; ``None``
    if there are none.  The faces around an edge are ordered by the angle of their third
    vertex about it (in the embedding), and each side is glued to the facing side of the
    next face: one edge per wedge, ids ``base + …``.  The two glued sides face each other
    across their wedge, so they run in opposite directions along the edge, as a flip
    needs.  An edge whose order is ambiguous (a degenerate face, two faces at one angle) is
    left unglued (−1: kept as it is)."""
    corner = counts[edge] > 2
    if not corner.any():
        return None
    f, k = np.nonzero(corner)
    a, b, c = faces[f, _NEXT[k]], faces[f, _PREV[k]], faces[f, k]
    lo = np.minimum(a, b)
    d = vertices[np.maximum(a, b)] - vertices[lo]
    length = np.linalg.norm(d, axis=1)
    d /= np.maximum(length, 1e-300)[:, None]
    ray = vertices[c] - vertices[lo]
    ray -= np.einsum("ij,ij->i", ray, d)[:, None] * d       # the face's direction off the edge
    size = np.linalg.norm(ray, axis=1)
    # +1 when the front side (the face's normal) faces increasing angle
    normal = np.cross(vertices[b] - vertices[a], vertices[c] - vertices[a])
    facing = np.einsum("ij,ij->i", normal, np.cross(d, ray))
    ids = edge[f, k]
    group = np.argsort(ids, kind="stable")
    _, start, count = np.unique(ids[group], return_index=True, return_counts=True)
    u = np.repeat(ray[group[start]] / size[group[start], None], count, axis=0)
    w = np.cross(d[group], u)
    theta = np.mod(np.arctan2(np.einsum("ij,ij->i", ray[group], w),
                              np.einsum("ij,ij->i", ray[group], u)), 2 * np.pi)
    member = np.repeat(np.arange(len(start)), count)
    order = group[np.lexsort((theta, member))]              # by edge, then by angle
    theta = np.sort(theta + 4 * np.pi * member) - 4 * np.pi * member
    nxt = np.arange(len(order)) + 1
    last = np.repeat(start + count - 1, count)
    nxt[np.arange(len(order)) == last] = np.repeat(start, count)[np.arange(len(order)) == last]
    gap = np.mod(theta[nxt] - theta, 2 * np.pi)
    scale = np.linalg.norm(normal, axis=1)
    sound = ((size[order] > 1e-9 * length[order]) & (gap > 1e-9)
             & (np.abs(facing[order]) > 1e-9 * scale[order] * size[order]))
    ok = np.repeat(np.minimum.reduceat(sound, start), count).astype(bool)
    front = np.full(faces.shape, -1, np.int64)
    back = np.full(faces.shape, -1, np.int64)
    wedge = base + np.arange(len(order))
    here, there = order[ok], order[nxt][ok]
    up = facing[here] > 0                                   # this face's side facing the next
    down = facing[there] > 0                                # the next face's side facing back
    for sel, side in ((up, front), (~up, back)):
        side[f[here[sel]], k[here[sel]]] = wedge[ok][sel]
    for sel, side in ((down, back), (~down, front)):
        side[f[there[sel]], k[there[sel]]] = wedge[ok][sel]
    return front, back


def _flip_double_region(n, faces, lengths, edge, counts, region, check, cot, cot_sum,
                        tufts=None):
    """Flip the double of the faces ``region`` (both sheets) to Delaunay, its border edges
    (one face in the region) held fixed; ``None`` if a border edge ends non-Delaunay (the
    flips reached the border: retry with a larger region), else ``(front, back)`` faces and
    lengths of the region.  ``n`` vertices; ``cot`` (m, 3) and ``cot_sum`` (per edge) are the
    mesh's; ``tufts`` the gluing of :func:`_tufted_sides` (non-manifold edges whose faces are
    all in the region flip as glued there; without it they are kept)."""
    E, back = len(counts), [0, 2, 1]
    e = edge[region]
    r = len(region)
    inside = np.bincount(e.ravel(), minlength=E)[e]
    border = (inside == 1) & (counts[e] == 2)
    # sides that never flip get an id of their own: non-manifold edges (unless glued as in
    # the tufted cover), edges between inconsistently oriented faces (both sides run the
    # same way), and the region's border
    tail, head = faces[:, _NEXT], faces[:, _PREV]
    turn = np.bincount(edge.ravel(), np.sign(head - tail).ravel(), minlength=E)
    glued = (np.zeros(e.shape, bool) if tufts is None else
             (tufts[0][region] >= 0) & (inside == counts[e]))
    fixed = (border | (counts[e] > 2) | ((counts[e] == 2) & (turn[e] != 0))) & ~glued
    own = 2 * E + np.arange(3 * r).reshape(r, 3)
    front_ids = np.where(fixed, own, e)
    back_ids = np.where(fixed, own + 3 * r, np.where(counts[e] == 1, e, e + E))
    if tufts is not None:
        front_ids = np.where(glued, tufts[0][region], front_ids)
        back_ids = np.where(glued, tufts[1][region], back_ids)
    F, L, _, _, ids = flip_to_delaunay(
        np.concatenate([faces[region], n + faces[region][:, back]]),
        np.concatenate([lengths[region], lengths[region][:, back]]), 2 * n,
        edge_ids=np.concatenate([front_ids, back_ids[:, back]]),
        check=np.concatenate([check[region], check[region][:, back]]))
    # a border edge's sum: the outside corner's cotangent (unchanged) + the new inside one
    now = _corner_cots(L, _areas(L))
    own_ids = (ids >= 2 * E) & (ids < 2 * E + 6 * r)       # not the tufted cover's wedges
    on_border = np.zeros_like(own_ids)
    on_border[own_ids] = np.concatenate([border.ravel(), border.ravel()])[ids[own_ids] - 2 * E]
    e_b = np.concatenate([e.ravel(), e.ravel()])[ids[on_border] - 2 * E]
    outside = cot_sum - np.bincount(e.ravel(), cot[region].ravel(), minlength=E)
    if (outside[e_b] + now[on_border] < -DELAUNAY_TOL).any():
        return None
    return (F[:r], F[r:]), (L[:r], L[r:])
