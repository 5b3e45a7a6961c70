"""A ground-truth-free score of a point map from a part (or a shape) into a full shape, to
choose between candidate maps.

An isometry preserves geodesic distances, so the mean relative distortion of the pairwise
distances of farthest-point samples (:func:`geodesic_distortion`),
``mean_{i<j} |d_M(x_i, x_j) − d_N(T x_i, T x_j)| / d_M(x_i, x_j)``, is 0 for the true map of an
isometric pair and grows with every fold, tear or shift (the criterion of Bronstein,
Bronstein & Kimmel, "Generalized multidimensional scaling: a framework for
isometry-invariant partial surface matching", PNAS 103(5), 2006, evaluated on a given map).
Measured on SHREC'16 ``cuts_michael_1`` (mean normalized geodesic error → score, maps of
densified landmarks): the first landmark hypothesis 0.287 → 0.148, the second 0.035 →
0.057, the true map 0.048; on ``cuts_centaur_1`` 0.002 → 0.004.

The score cannot tell a map from its composition with an intrinsic symmetry (a left–right
flip): it is intrinsic.  :func:`~specgeo.correspondence.orientation.landmark_orientation`
can.  It is a ratio of lengths, free of the shapes' units.
"""

from __future__ import annotations

import numpy as np
from scipy.sparse.csgraph import dijkstra

from ..errors import InputError
from ..mesh import Mesh
from .registration import edge_graph
from .sampling import farthest_point_samples


def geodesic_distortion(part: Mesh, full: Mesh, indices, *, n_samples: int = 100,
                        samples=None) -> float:
    """Mean relative distortion of edge-graph geodesic distances under a point map,
    ``mean_{i<j} |d_M(x_i, x_j) − d_N(T x_i, T x_j)| / d_M(x_i, x_j)`` over farthest-point
    samples x_i of the part (module docstring).

    Parameters
    ----------
    part, full : Mesh
        the source (part) and the target (full shape), in the same units.
    indices : array_like (n_part,) of int
        the map: full-shape vertex of each part vertex.
    n_samples : int
        farthest-point samples of the part (ignored when ``samples`` is given).
    samples : array_like of int, optional
        the part vertices to use (so that several maps are scored on the same ones).

    Returns
    -------
    float ≥ 0: 0 for a map that preserves all sampled distances, 1 for a constant map, ∞ for
    a map that sends two samples of one part component to different components of the full
    shape (sample pairs in different part components are left out).

    Raises
    ------
    InputError
        if ``indices`` has not one entry per part vertex, or fewer than two samples.
    """
    T = np.asarray(indices, dtype=np.int64)
    if T.shape != (part.n_vertices,) or T.min() < 0 or T.max() >= full.n_vertices:
        raise InputError(f"the map needs one full-shape vertex (0 … {full.n_vertices - 1}) per "
                         f"part vertex ({part.n_vertices}), got shape {T.shape}")
    S = (farthest_point_samples(part.vertices, min(n_samples, part.n_vertices))
         if samples is None else np.asarray(samples, dtype=np.int64))
    if len(S) < 2:
        raise InputError(f"need at least two samples, got {len(S)}")
    d_part = dijkstra(edge_graph(part), indices=S)[:, S]
    d_full = dijkstra(edge_graph(full), indices=T[S])[:, T[S]]
    i, j = np.triu_indices(len(S), 1)
    ok = np.isfinite(d_part[i, j]) & (d_part[i, j] > 0)     # pairs in one part component
    if not ok.any():
        return 0.0
    return float(np.mean(np.abs(d_part[i, j] - d_full[i, j])[ok] / d_part[i, j][ok]))

