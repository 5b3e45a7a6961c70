"""Vertex samples on which ZoomOut and ICP fit their maps (the full map is computed once,
at the end): Euclidean farthest-point sampling of the embedding, or, without coordinates,
area-weighted random vertices."""

from __future__ import annotations

import numpy as np

from ..errors import InputError


def farthest_point_samples(points, count: int, start: int = 0) -> np.ndarray:
    """``count`` row indices of ``points`` (n, d) by farthest-point sampling (Gonzalez 1985,
    "Clustering to minimize the maximum intercluster distance"): from ``start``, repeatedly
    the point farthest (Euclidean) from those chosen; O(n·count), invariant to scaling and
    rigid motions of the points.  ``count ≥ n`` returns every index."""
    p = np.asarray(points, dtype=np.float64)
    n = len(p)
    if count >= n:
        return np.arange(n)
    if count < 1 or not 0 <= start < n:
        raise InputError(f"count must be ≥ 1 and start in [0, {n}), got {count}, {start}")
    columns = [np.ascontiguousarray(c) for c in p.T]      # one pass per coordinate: 4× faster

    def squared_distances(c):                               # than (p − c) row by row
        d = np.square(columns[0] - c[0])
        for col, cj in zip(columns[1:], c[1:]):
            d += np.square(col - cj)
        return d

    out = np.empty(count, np.int64)
    out[0] = start
    dist = squared_distances(p[start])
    for i in range(1, count):
        out[i] = int(np.argmax(dist))
        np.minimum(dist, squared_distances(p[out[i]]), out=dist)
    return np.sort(out)


def area_weighted_samples(mass, count: int, seed: int = 0) -> np.ndarray:
    """``count`` distinct vertices drawn with probability proportional to their lumped area
    (row sums of the mass matrix B); every vertex when ``count ≥ n``."""
    w = np.asarray(mass.sum(axis=1)).ravel()
    n = len(w)
    if count >= n:
        return np.arange(n)
    return np.sort(np.random.default_rng(seed).choice(n, count, replace=False, p=w / w.sum()))
