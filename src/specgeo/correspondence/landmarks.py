"""Geodesically consistent sparse matches between a part and a full shape, and the dense map
they span — the initialization of partial matching.

Descriptors alone rarely find the right region for a part: on two SHREC'16 partial shapes
(michael cut 2, horse holes 2) the nearest wave-kernel-signature neighbour of an interior part
sample is within 0.05·√area of its true image for 50 % and 14 % of the samples, one of its
ten nearest descriptor candidates for 74 % and 32 %. Which candidate is right is decided by
geodesic distances, which a cut leaves almost unchanged, by spectral matching (Leordeanu &
Hebert, "A spectral technique for correspondence problems using pairwise constraints",
ICCV 2005):

1. ``n_samples`` farthest-point samples x_i of the part, taken at least ``band`` away from
   its boundary (descriptors are most distorted near the cut), and for each its
   ``n_candidates`` nearest descriptor neighbours y among ``n_pool`` farthest-point samples
   of the full shape: the candidate assignments a = (x_a, y_a).
2. The affinity of two assignments with different part points,
   ``A_ab = exp(−(d_M(x_a, x_b) − d_N(y_a, y_b))² / (2σ²))`` (d the edge-graph geodesic
   distances, Dijkstra), 0 between assignments that share a part point or whose full-shape
   points are closer than ``separation``. The principal eigenvector of A scores the
   assignments. They are accepted greedily, best first, while the score exceeds
   ``min_score`` × the best and the assignment conflicts with none already taken.
3. **Pruning**: while some landmark's median distortion
   ``median_b |d_M(x_a, x_b) − d_N(y_a, y_b)|`` exceeds ``tolerance``, the landmarks whose
   median distortion exceeds max(tolerance, median of the medians) are dropped.

The dense map (:func:`landmark_pointmap`) sends each part vertex to the full-shape vertex
whose vector of geodesic distances to the landmarks is nearest (a landmark-based distance
embedding). Measured on the SHREC'16 cuts (mean normalized geodesic error, four pairs): raw
distances 0.009–0.016; proximities ``exp(−d/τ)``, τ = 0.2, 0.016–0.034; either followed by
partial ZoomOut 0.009–0.060 (ZoomOut's spectral nearest neighbours near the cut are the
less accurate); docs/correspondence.md has the table.

:func:`landmark_hypotheses` repeats steps 2–3 away from the landmarks already found (a small
part can fit several regions of the full shape consistently), and :func:`densify_landmarks`
adds farthest-point samples of the part at their images under the dense map, which anchors
the embedding between the sparse landmarks (SHREC'16 mean error 0.086 → 0.061).

All lengths are in the units of the shapes. :func:`~specgeo.correspondence.partial.
match_partial` calls this on shapes scaled to area(full) = 1, so the defaults are fractions of
√area(full).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.sparse.csgraph import dijkstra
from scipy.sparse.linalg import eigsh

from ..errors import InputError, PartialShapeError
from ..mesh import Mesh
from .maps import nearest_rows
from .registration import edge_graph
from .sampling import farthest_point_samples


@dataclass
class Landmarks:
    """Sparse matches part → full and their geodesic distance fields.

    Attributes
    ----------
    part, full : ndarray (L,)
        matched vertex indices on the part and on the full shape.
    part_distances : ndarray (L, n_part)
        edge-graph geodesic distance from each part landmark to every part vertex.
    full_distances : ndarray (L, n_full)
        the same on the full shape from each matched full-shape vertex.
    distortion : ndarray (L,)
        median |d_M − d_N| of each landmark to the others.
    """

    part: np.ndarray
    full: np.ndarray
    part_distances: np.ndarray
    full_distances: np.ndarray
    distortion: np.ndarray


def spectral_matching(affinity, first, second, *, min_score: float = 0.1,
                      conflict=None) -> np.ndarray:
    """Spectral matching (Leordeanu & Hebert, ICCV 2005): the assignments chosen greedily by
    the principal eigenvector of their pairwise affinity.

    Parameters
    ----------
    affinity : ndarray (a, a)
        symmetric, non-negative affinities of the candidate assignments (0 on the diagonal
        and between assignments that cannot both hold).
    first : ndarray (a,)
        the source element of each assignment. At most one assignment is taken per
        source element.
    second : ndarray (a,)
        the target element of each assignment. At most one assignment is taken per
        target element.
    min_score : float
        assignments are taken while their eigenvector entry is at least this fraction of
        the largest.
    conflict : ndarray (a, a) of bool, optional
        further pairs of assignments that exclude each other (e.g. nearby targets).

    Returns
    -------
    ndarray of int
        the indices of the chosen assignments, in the order they were taken (best first).

    Raises
    ------
    InputError
        if the affinity is not a square matrix matching ``first`` and ``second``.
    """
    A = np.asarray(affinity, dtype=np.float64)
    first, second = np.asarray(first), np.asarray(second)
    if A.ndim != 2 or A.shape[0] != A.shape[1] or not len(first) == len(second) == len(A):
        raise InputError(f"affinity {A.shape} must be square, one row per assignment "
                         f"({len(first)}, {len(second)})")
    if len(A) == 0:
        return np.zeros(0, np.int64)
    if len(A) < 3:
        score = A.sum(axis=1) + 1e-300
    else:
        score = np.abs(eigsh(A, 1, which="LA", v0=np.ones(len(A)))[1][:, 0])
    alive = np.ones(len(A), bool)
    chosen = []
    while alive.any():
        a = int(np.argmax(np.where(alive, score, -1.0)))
        if score[a] < min_score * score.max():
            break
        chosen.append(a)
        alive &= (first != first[a]) & (second != second[a])
        if conflict is not None:
            alive &= ~conflict[a]
    return np.asarray(chosen, np.int64)


def _excess(dist_part, dist_full, detour: float):
    """The distortion of part distances against full-shape distances: a part distance may
    exceed the full one (a path around a hole), so that excess counts ``detour`` times less
    than a shortfall."""
    d = dist_part - dist_full
    return np.where(d > 0, d / detour, -d)


def _prune(dist_part: np.ndarray, dist_full: np.ndarray, tolerance: float,
           minimum: int, detour: float) -> np.ndarray:
    """Indices of the landmarks kept by the pruning rule of the module docstring."""
    keep = np.arange(len(dist_part))
    while len(keep) > minimum:
        d = _excess(dist_part[np.ix_(keep, keep)], dist_full[np.ix_(keep, keep)], detour)
        med = np.median(d, axis=1)
        if med.max() <= tolerance:
            break
        drop = med > max(tolerance, np.median(med))
        if len(keep) - drop.sum() < minimum:
            drop = med > np.sort(med)[minimum - 1]
        keep = keep[~drop]
    return keep


def consistent_landmarks(part: Mesh, full: Mesh, part_descriptors, full_descriptors, *,
                         n_samples: int = 50, n_candidates: int = 10, n_pool: int = 1000,
                         band: float = 0.08, sigma: float = 0.05, separation: float = 0.02,
                         tolerance: float = 0.03, detour: float = 1.0,
                         min_landmarks: int = 4) -> Landmarks:
    """Sparse geodesically consistent matches part → full (module docstring, steps 1–3): the
    first hypothesis of :func:`landmark_hypotheses`.

    Parameters
    ----------
    part, full : Mesh
        the part and the full shape, in the same units.
    part_descriptors, full_descriptors : ndarray (n_part, q), (n_full, q)
        per-vertex descriptors, comparable between the shapes.
    n_samples : int
        part vertices to match (farthest-point samples beyond ``band`` from the boundary).
    n_candidates : int
        nearest descriptor candidates per part sample.
    n_pool : int
        farthest-point samples of the full shape that the candidates are taken from.
    band : float
        geodesic distance from the part's boundary within which no sample is taken (if fewer
        than ``n_samples`` vertices lie beyond it, the band is halved until enough do).
    sigma : float
        tolerance of the distance agreement in the affinity.
    separation : float
        two landmarks on the full shape closer than this conflict.
    tolerance : float
        the pruning's largest accepted median distortion.
    detour : float
        a part distance longer than the full shape's (a geodesic around a hole) is divided
        by this before it enters the affinity and the pruning (1: symmetric).
    min_landmarks : int
        the pruning keeps at least this many.

    Returns
    -------
    Landmarks

    Raises
    ------
    PartialShapeError
        if fewer than ``min_landmarks`` consistent matches are found.
    """
    return landmark_hypotheses(part, full, part_descriptors, full_descriptors, n_hypotheses=1,
                               n_samples=n_samples, n_candidates=n_candidates, n_pool=n_pool,
                               band=band, sigma=sigma, separation=separation,
                               tolerance=tolerance, detour=detour,
                               min_landmarks=min_landmarks)[0]


def landmark_hypotheses(part: Mesh, full: Mesh, part_descriptors, full_descriptors, *,
                        n_hypotheses: int = 4, suppression: float = 0.1, n_samples: int = 50,
                        n_candidates: int = 10, n_pool: int = 1000, band: float = 0.08,
                        sigma: float = 0.05, separation: float = 0.02, tolerance: float = 0.03,
                        detour: float = 1.0, min_landmarks: int = 4) -> list[Landmarks]:
    """Several geodesically consistent landmark sets, each from a different region of the
    full shape: the first is the spectral matching of all candidate assignments (module
    docstring, steps 1–3); each further one repeats it without the assignments whose
    full-shape point lies within ``suppression`` of a landmark of an earlier set.

    A small part (a limb) can fit several regions of the full shape consistently, and the
    principal eigenvector picks one of them: on SHREC'16 ``cuts_michael_1`` (a leg, 13 % of
    the area) the first set maps at mean error 0.288 and the second at 0.068.  Which to keep
    is decided by :func:`~specgeo.correspondence.partial.match_partial` from intrinsic scores
    of their dense maps (:mod:`.map_scores`).

    Parameters
    ----------
    part, full : Mesh
        the part and the full shape, in the same units.
    part_descriptors, full_descriptors : ndarray (n_part, q), (n_full, q)
        per-vertex descriptors, comparable between the shapes.
    n_hypotheses : int
        the most landmark sets returned (fewer when the candidates run out).
    suppression : float
        geodesic radius on the full shape around the landmarks of earlier sets in which
        later sets take no landmark.
    n_samples, n_candidates, n_pool, band, sigma, separation, tolerance, detour, min_landmarks
        as in :func:`consistent_landmarks`.

    Returns
    -------
    list of Landmarks, the spectral-matching solution first.

    Raises
    ------
    PartialShapeError
        if the first set has fewer than ``min_landmarks`` consistent matches.
    InputError
        if ``n_hypotheses`` < 1 or ``suppression`` is negative.
    """
    if n_hypotheses < 1 or not suppression >= 0:
        raise InputError(f"need n_hypotheses ≥ 1 and suppression ≥ 0, got {n_hypotheses}, "
                         f"{suppression}")
    dm = np.asarray(part_descriptors, dtype=np.float64)
    dn = np.asarray(full_descriptors, dtype=np.float64)
    graph_m, graph_n = edge_graph(part), edge_graph(full)
    if len(part.boundary_edges):
        to_boundary = dijkstra(graph_m, indices=part.boundary_vertices, min_only=True)
        while np.count_nonzero(to_boundary > band) < n_samples and band > 1e-6:
            band /= 2
        inner = np.flatnonzero(to_boundary > band)
    else:
        inner = np.arange(part.n_vertices)
    X = inner[farthest_point_samples(part.vertices[inner], n_samples)]
    pool = farthest_point_samples(full.vertices, n_pool)
    m = min(n_candidates, len(pool))
    d2 = (np.einsum("xq,xq->x", dm[X], dm[X])[:, None] - 2 * dm[X] @ dn[pool].T
          + np.einsum("yq,yq->y", dn[pool], dn[pool])[None, :])
    cand = pool[np.argsort(d2, axis=1)[:, :m]]
    first, second = np.repeat(np.arange(len(X)), m), cand.ravel()
    targets, which = np.unique(second, return_inverse=True)
    dist_m = dijkstra(graph_m, indices=X)                          # (len X, n_part)
    dist_n = dijkstra(graph_n, indices=targets)                    # (len targets, n_full)
    pair_m = dist_m[:, X][np.ix_(first, first)]
    pair_n = dist_n[:, targets][np.ix_(which, which)]
    close = pair_n < separation
    affinity = np.exp(-_excess(pair_m, pair_n, detour) ** 2 / (2 * sigma ** 2))
    affinity[(first[:, None] == first[None, :]) | close] = 0.0
    alive = np.ones(len(first), bool)
    sets = []
    while len(sets) < n_hypotheses and alive.sum() >= min_landmarks:
        live = np.flatnonzero(alive)
        chosen = live[spectral_matching(affinity[np.ix_(live, live)], first[live], which[live],
                                        conflict=close[np.ix_(live, live)])]
        if len(chosen) < min_landmarks:
            break
        keep = chosen[_prune(pair_m[np.ix_(chosen, chosen)], pair_n[np.ix_(chosen, chosen)],
                             tolerance, min_landmarks, detour)]
        distortion = np.median(_excess(pair_m[np.ix_(keep, keep)], pair_n[np.ix_(keep, keep)],
                                       detour), axis=1)
        sets.append(Landmarks(X[first[keep]], second[keep], dist_m[first[keep]],
                              dist_n[which[keep]], distortion))
        alive &= ~(dist_n[which[keep]][:, second] < suppression).any(axis=0)
    if not sets:
        raise PartialShapeError(f"fewer than {min_landmarks} geodesically consistent matches "
                                "between the part and the full shape")
    return sets


def landmark_pointmap(landmarks: Landmarks, tau: float | None = None,
                      candidates=None) -> np.ndarray:
    """The dense map part → full spanned by landmarks: each part vertex x goes to the
    full-shape vertex y whose distances to the landmarks are nearest,
    ``argmin_y Σ_l (d_M(x, l) − d_N(y, T(l)))²``, or with ``tau`` their proximities
    ``exp(−d/τ)`` (weight on the nearby landmarks).

    Parameters
    ----------
    landmarks : Landmarks
    tau : float, optional
        the proximity length (units of the shapes); default: raw distances.
    candidates : array of full-shape vertex indices, optional
        the vertices the part may map to (default all).

    Returns
    -------
    ndarray (n_part,) of full-shape vertex indices.

    Raises
    ------
    InputError
        if ``tau`` is not positive.
    """
    if tau is not None and not tau > 0:
        raise InputError(f"tau must be positive, got {tau}")
    fm, fn = landmarks.part_distances.T, landmarks.full_distances.T
    if tau is not None:
        fm, fn = np.exp(-fm / tau), np.exp(-fn / tau)
    cand = np.arange(fn.shape[0]) if candidates is None else np.asarray(candidates, np.int64)
    return cand[nearest_rows(fm, fn[cand])]


def densify_landmarks(part: Mesh, full: Mesh, landmarks: Landmarks, indices, *,
                      count: int) -> Landmarks:
    """The landmarks plus new ones taken from a dense map: the farthest-point samples x of the
    part (``count`` of them, those already landmarks left out) matched to their images
    ``indices[x]``, with their distance fields.

    A few consistent landmarks (10–30) span a coarse distance embedding: with the true
    images of 15 or 40 well-spread part samples it maps the FAUST and holed SHREC'16 parts
    at mean error 0.04–0.09, with the landmarks of spectral matching at 0.06–0.15.  Each new
    landmark sits where :func:`landmark_pointmap` already put it, but its distance field
    anchors the map of the vertices around it; two rounds (40, then 80 samples) take the
    mean error of the 12 SHREC'16 pairs from 0.086 to 0.061 and of 6 FAUST cuts from 0.130
    to 0.102 (docs/correspondence.md).

    Parameters
    ----------
    part, full : Mesh
        the part and the full shape, in the units of ``landmarks``.
    landmarks : Landmarks
        the current landmarks.
    indices : array_like (n_part,) of int
        the dense map part → full (full-shape vertex of each part vertex).
    count : int
        farthest-point samples of the part to add (before removing existing landmarks).

    Returns
    -------
    Landmarks — the old ones first; ``distortion`` recomputed over all.

    Raises
    ------
    InputError
        if ``indices`` has not one entry per part vertex or ``count`` < 1.
    """
    T = np.asarray(indices, dtype=np.int64)
    if T.shape != (part.n_vertices,) or count < 1:
        raise InputError(f"need one image per part vertex ({part.n_vertices}) and count ≥ 1, "
                         f"got {T.shape}, {count}")
    new = np.setdiff1d(farthest_point_samples(part.vertices, count), landmarks.part)
    x = np.r_[landmarks.part, new]
    y = np.r_[landmarks.full, T[new]]
    dist_m = np.vstack([landmarks.part_distances, dijkstra(edge_graph(part), indices=new)])
    dist_n = np.vstack([landmarks.full_distances, dijkstra(edge_graph(full), indices=T[new])])
    distortion = np.median(np.abs(dist_m[:, x] - dist_n[:, y]), axis=1)
    return Landmarks(x, y, dist_m, dist_n, distortion)
