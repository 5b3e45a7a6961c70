"""Heat-kernel registration ([Zhong] §5.2, Zhong's thesis; references §8).

Direction convention as in :mod:`specgeo.correspondence.maps`: every map here goes
**source → target** (``indices[x] = T(x)``); feature pairs are ``(source vertex, target
vertex)`` rows.

**Registration** (§5.2, after the heat kernel coordinates of [31]).  With feature pairs
``(c_i, c'_i)`` every vertex gets heat kernel coordinates (eq. 5.2.1)
``HKC(x) = (h_t(x, c_1), …, h_t(x, c_z))``, compared in distance form
``√(−4t log ĥ_t)`` with the normalized kernel ĥ defined below (Varadhan: ≈ the geodesic
distance to each feature, so that every feature weighs alike; raw or log values are
dominated by the nearest or the farthest features, and measured 2–4 times worse on the tube
figures).  Matches spread from the features through the 1-ring graph: a
heap pops the unmatched source vertex of largest raw ``‖HKC‖`` (nearest the features) next
to the matched region, and its match is the target vertex nearest in HKC space among the
closed 1-rings of its matched neighbours' images (eq. 5.2.2).  The **hierarchical** version
runs this coarse to fine on nested vertex samples (geodesic farthest-point samples seeded
with the features, ``n_{l+1} = n_l / ratio``, the paper's d = 4; the graph of a level joins
samples whose geodesic Voronoi cells touch, so a sample stands for its cell ``K(t)`` of the
full mesh): a level inherits the previous level's matches, each new match is refined inside
the cell of the chosen target sample, and matches of high score ``exp(−‖ΔHKC‖²)``
(eq. 5.2.3) at least ``spacing·√area`` from every feature are added as features for the
next level (feature expansion).  Geodesics for sampling and spacing are shortest paths along
edges (Dijkstra).

Evaluation: :func:`~specgeo.correspondence.registration_evaluation.geodesic_distortion`
(eq. 5.2.4).
"""

from __future__ import annotations

import heapq
import time
from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import dijkstra

from ..errors import IndexRangeError, InputError, MeshError
from ..filters import heat
from ..kernels.truncated import diagonal, kernel_rows
from ..mesh.core import Mesh
from ..spectrum.basis import Basis
from .geodesic_sampling import _hierarchy, _Level, _rings, edge_graph
from .maps import PointMap


@dataclass
class Registration:
    """The result of :func:`register`: the point map **source → target**, the final feature
    pairs (p, 2) (source vertex, target vertex), each source vertex's match score
    ``exp(−‖HKC_S(x) − HKC_T(T(x))‖²)`` (eq. 5.2.3), and per-level information.

    Attributes
    ----------
    pointmap : PointMap
        The dense map source → target.
    features : numpy.ndarray of int, shape (p, 2)
        The final feature pairs (the given ones and those added by feature expansion).
    scores : numpy.ndarray, shape (n_source,)
        Each source vertex's match score, in (0, 1].
    levels : list of dict
        Per level: ``level``, ``samples``, ``features``, ``seconds``.
    """
    pointmap: PointMap
    features: np.ndarray
    scores: np.ndarray
    levels: list = field(default_factory=list)


def heat_kernel_coordinates_distance(basis: Basis, anchors, t: float):
    """Heat kernel coordinates in distance form, ``√(−4t log ĥ_t(x, c_i))`` (n, z) with the
    normalized kernel ĥ of :func:`heat_kernel_distance`, and the raw magnitudes
    ``‖HKC(x)‖`` (n,) that order the propagation (full heat kernel, constant mode
    included; values a truncated kernel leaves at zero or below saturate the coordinate).

    Parameters
    ----------
    basis : Basis
        The eigenbasis.
    anchors : array_like of int, shape (z,)
        The feature vertices c_i.
    t : float
        Heat time, > 0.

    Returns
    -------
    coordinates : numpy.ndarray, shape (n, z)
        ``√(−4t log ĥ_t(x, c_i))``, in mesh units.
    magnitudes : numpy.ndarray, shape (n,)
        ``‖HKC(x)‖`` of the raw kernel values.
    """
    a = np.asarray(anchors, np.int64)
    rows = kernel_rows(basis, heat(float(t)), a)                         # (z, n)
    diag = np.sqrt(diagonal(basis, heat(float(t))))
    h = np.clip(rows / (diag[a][:, None] * diag[None, :]), 1e-300, 1.0)
    return np.sqrt(-4 * t * np.log(h)).T, np.linalg.norm(rows, axis=0)


def default_time(basis: Basis) -> float:
    """``t = 0.03 · area``: a diffusion length ``√(4t) ≈ 0.35 √area``, far enough for every
    vertex to feel several features, short enough for the coordinates not to saturate at
    the uniform ``1/area`` (measured best on the tube figures, 0.3 for area 9.2).

    Parameters
    ----------
    basis : Basis
        The eigenbasis (its mass sums to the area).

    Returns
    -------
    float
        t, in squared mesh units.
    """
    return 0.03 * float(basis.mass.sum())


def _check_features(pairs, ns: int, nt: int) -> np.ndarray:
    p = np.asarray(pairs)
    if p.ndim != 2 or p.shape[1] != 2 or p.dtype.kind not in "iu" or len(p) < 1:
        raise InputError("feature pairs must be a (p, 2) integer array of (source, target) "
                         "vertices")
    for col, n, name in ((0, ns, "source"), (1, nt, "target")):
        if p[:, col].min() < 0 or p[:, col].max() >= n:
            raise IndexRangeError(f"a {name} feature is out of range [0, {n})")
    if len(np.unique(p[:, 0])) != len(p):
        raise InputError("a source vertex appears in two feature pairs")
    return p.astype(np.int64)


def _propagate(hs, ht, magnitude, seeds: dict, level_s: _Level, level_t: _Level,
               n_source: int):
    """Grow matches from ``seeds`` over the samples of ``level_s`` (module docstring)."""
    match = np.full(n_source, -1, dtype=np.int64)
    for s, t in seeds.items():
        match[s] = t
    prio = -magnitude                                  # large heat kernels (near features) first
    heap = [(prio[v], int(v)) for s in seeds for v in _rings(level_s.graph, s) if match[v] < 0]
    heapq.heapify(heap)
    gt = level_t.graph
    while heap:
        _, s = heapq.heappop(heap)
        if match[s] >= 0:
            continue
        nbrs = _rings(level_s.graph, s)
        cells = np.unique(level_t.cell[match[nbrs[match[nbrs] >= 0]]])
        cand = np.unique(np.concatenate([cells] + [_rings(gt, c) for c in cells]))
        best = cand[np.argmin(((ht[cand] - hs[s]) ** 2).sum(axis=1))]
        inside = _rings(level_t.members, best)            # the cell K(best) of the full mesh
        match[s] = inside[np.argmin(((ht[inside] - hs[s]) ** 2).sum(axis=1))]
        for v in nbrs:
            if match[v] < 0:
                heapq.heappush(heap, (prio[v], int(v)))
    return match


def _expand(features: np.ndarray, candidates: np.ndarray, matches: np.ndarray, score,
            graph: sp.csr_matrix, radius: float) -> np.ndarray:
    """Add (candidate, match) pairs in decreasing score, each farther than ``radius`` (edge
    geodesics on the source) from every feature so far."""
    dist = dijkstra(graph, indices=features[:, 0], min_only=True, limit=radius)
    new = []
    for s in candidates[np.argsort(-score[candidates], kind="stable")]:
        if dist[s] > radius:
            new.append((s, matches[s]))
            dist = np.minimum(dist, dijkstra(graph, indices=int(s), limit=radius))
    return np.vstack([features] + ([np.array(new, np.int64)] if new else []))


def register(source_mesh: Mesh, source_basis: Basis, target_mesh: Mesh, target_basis: Basis,
             features, *, levels: int = 3, ratio: float = 4.0, t: float | None = None,
             spacing: float = 0.15, min_score_quantile: float = 0.5) -> Registration:
    """Dense registration **source → target** from a few feature pairs (module docstring).

    Every vertex is matched by heat kernel coordinates ``HKC(x) = (h_t(x, c_i))_i`` in the
    distance form ``√(−4t log ĥ_t)``, propagated from the features through the 1-ring
    graph, coarse to fine when ``levels > 1`` (M. Zhong, *Harmonic Shape Analysis: From
    Fourier to Wavelets*, §5.2, eq. 5.2.1–5.2.3).

    Parameters
    ----------
    source_mesh, target_mesh : Mesh
        The two shapes; each one connected component without unreferenced vertices.
    source_basis, target_basis : Basis
        Their eigenbases (``n`` equal to the mesh's vertex count); the heat kernel is the
        truncated expansion ``Σ_i e^{−tλ_i} φ_i(x) φ_i(y)``.
    features : array_like of int, shape (p, 2)
        ``(source vertex, target vertex)`` pairs, p ≥ 1, each source vertex once (a few
        well-spread pairs; at least 3 to tell the sides of a shape apart).
    levels : int, default 3
        Number of hierarchy levels; 1 is the single-level method.
    ratio : float, default 4.0
        Size ratio ``n_l / n_{l+1}`` between consecutive levels (the paper's d), > 1.
    t : float, optional
        Heat time, > 0, in squared mesh units; default :func:`default_time` of the source
        basis (``0.03 · area``).
    spacing : float, default 0.15
        Minimum edge-geodesic distance between features, as a fraction of √area(source).
    min_score_quantile : float, default 0.5
        In [0, 1): the quantile of a level's scores ``exp(−‖ΔHKC‖²)`` a match must exceed
        to become a feature of the next level.

    Returns
    -------
    Registration
        The point map source → target, the final feature pairs, the per-vertex scores and
        per-level information.

    Raises
    ------
    TypeError
        A mesh or basis of the wrong type.
    InputError
        Vertex counts of mesh and basis differ, or an option is out of range.
    IndexRangeError
        A feature vertex out of range.
    MeshError
        A mesh with several components or unreferenced vertices, or a level graph the
        propagation cannot cover.
    """
    for m, b, name in ((source_mesh, source_basis, "source"),
                       (target_mesh, target_basis, "target")):
        if not isinstance(m, Mesh) or not isinstance(b, Basis):
            raise TypeError(f"{name}: expected a Mesh and a Basis")
        if m.n_vertices != b.n:
            raise InputError(f"the {name} mesh has {m.n_vertices} vertices, its basis {b.n}")
        if m.n_components != 1 or not m.referenced.all():
            raise MeshError(f"the {name} mesh must be one connected component without "
                            "unreferenced vertices")
    if int(levels) != levels or levels < 1:
        raise InputError(f"levels must be a positive integer, got {levels}")
    if not ratio > 1:
        raise InputError(f"ratio must exceed 1, got {ratio}")
    if not (spacing > 0 and 0 <= min_score_quantile < 1):
        raise InputError("spacing must be positive and min_score_quantile in [0, 1)")
    feats = _check_features(features, source_mesh.n_vertices, target_mesh.n_vertices)
    t = default_time(source_basis) if t is None else float(t)
    if not t > 0:
        raise InputError(f"t must be positive, got {t}")
    ns = source_mesh.n_vertices
    hier_s = _hierarchy(source_mesh, levels, ratio, feats[:, 0])
    hier_t = _hierarchy(target_mesh, levels, ratio, feats[:, 1])
    graph_s = edge_graph(source_mesh)
    radius = spacing * np.sqrt(source_mesh.area)
    seeds = {int(s): int(v) for s, v in feats}
    info = []
    for lvl in range(levels - 1, -1, -1):
        t0 = time.perf_counter()
        hs, magnitude = heat_kernel_coordinates_distance(source_basis, feats[:, 0], t)
        ht, _ = heat_kernel_coordinates_distance(target_basis, feats[:, 1], t)
        seeds.update({int(s): int(v) for s, v in feats})
        match = _propagate(hs, ht, magnitude, seeds, hier_s[lvl], hier_t[lvl], ns)
        done = hier_s[lvl].samples
        if (match[done] < 0).any():
            raise MeshError("registration did not reach every vertex (disconnected level "
                            "graph)")
        score = np.zeros(ns)
        score[done] = np.exp(-((hs[done] - ht[match[done]]) ** 2).sum(axis=1))
        info.append({"level": lvl, "samples": len(done), "features": len(feats),
                     "seconds": time.perf_counter() - t0})
        if lvl == 0:
            break
        seeds = {int(s): int(match[s]) for s in done}
        good = done[score[done] > np.quantile(score[done], min_score_quantile)]
        feats = _expand(feats, np.setdiff1d(good, feats[:, 0]), match, score, graph_s, radius)
    return Registration(PointMap(match, target_mesh.n_vertices), feats, score, info)
