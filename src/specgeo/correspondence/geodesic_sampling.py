"""Geodesic vertex samples on the edge graph for the hierarchical registration of
:mod:`.heat_registration`: farthest-point samples, their Voronoi cells and the graph of
touching cells.  Geodesics are shortest paths along edges (Dijkstra)."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import dijkstra

from .._deprecation import deprecated_signature
from ..errors import IndexRangeError, InputError, MeshError
from ..mesh.core import Mesh


def edge_graph(mesh: Mesh) -> sp.csr_matrix:
    """The (n, n) symmetric edge graph weighted by edge lengths.

    Parameters
    ----------
    mesh : Mesh
        An embedded triangle mesh.

    Returns
    -------
    scipy.sparse.csr_matrix, shape (n, n)
        ``G_ij = ‖x_i − x_j‖`` for every edge ij (Dijkstra on it gives edge geodesics).
    """
    e = mesh.edges
    w = np.linalg.norm(mesh.vertices[e[:, 0]] - mesh.vertices[e[:, 1]], axis=1)
    n = mesh.n_vertices
    g = sp.coo_matrix((w, (e[:, 0], e[:, 1])), shape=(n, n))
    return (g + g.T).tocsr()


@deprecated_signature(keyword_only=("seeds",))
def farthest_points(mesh: Mesh, count: int, *, seeds=None) -> np.ndarray:
    """``count`` vertices by geodesic (edge-graph) farthest-point sampling: the ``seeds``
    (default vertex 0) first, then repeatedly the vertex farthest from those chosen.  Any
    prefix of the result is itself a farthest-point sample (nested levels).

    Parameters
    ----------
    mesh : Mesh
        An embedded triangle mesh.
    count : int
        Number of samples, in [number of seeds, n].
    seeds : int or array_like of int, optional
        The first samples (deduplicated); default vertex 0.

    Returns
    -------
    numpy.ndarray of int64, shape (count,)
        The sampled vertices, seeds first.

    Raises
    ------
    InputError
        ``count`` out of range.
    IndexRangeError
        A seed out of range.
    MeshError
        The mesh is disconnected and a component has no seed.
    """
    n = mesh.n_vertices
    seeds = np.unique(np.atleast_1d(0 if seeds is None else np.asarray(seeds, np.int64)))
    if not 1 <= count <= n or len(seeds) > count:
        raise InputError(f"count must be in [{len(seeds)}, {n}], got {count}")
    if seeds.min() < 0 or seeds.max() >= n:
        raise IndexRangeError(f"seed vertex out of range [0, {n})")
    g = edge_graph(mesh)
    dist = dijkstra(g, indices=seeds, min_only=True)
    out = list(seeds)
    while len(out) < count:
        v = int(np.argmax(dist))
        if not np.isfinite(dist[v]):
            raise MeshError("the mesh is disconnected: seed every component")
        out.append(v)
        dist = np.minimum(dist, dijkstra(g, indices=v, limit=dist[v]))
    return np.array(out, dtype=np.int64)


def _rings(adjacency: sp.csr_matrix, v: int) -> np.ndarray:
    return adjacency.indices[adjacency.indptr[v]:adjacency.indptr[v + 1]]


@dataclass
class _Level:
    """Samples of one level: ``cell[v]`` = the sample whose Voronoi cell holds vertex v,
    ``graph`` joins samples with touching cells (vertex indices of the full mesh)."""
    samples: np.ndarray
    cell: np.ndarray
    graph: sp.csr_matrix
    members: sp.csr_matrix          # row c: the vertices of the cell of sample c

    @classmethod
    def build(cls, mesh: Mesh, graph: sp.csr_matrix, samples: np.ndarray) -> _Level:
        n = mesh.n_vertices
        if len(samples) == n:
            cell, adj = np.arange(n), (mesh.adjacency > 0).astype(np.int8).tocsr()
        else:
            _, _, cell = dijkstra(graph, indices=samples, min_only=True,
                                  return_predecessors=True)
            e = mesh.edges
            a, b = cell[e[:, 0]], cell[e[:, 1]]
            cross = a != b
            adj = sp.coo_matrix((np.ones(cross.sum()), (a[cross], b[cross])), shape=(n, n))
            adj = ((adj + adj.T) > 0).astype(np.int8).tocsr()
        members = sp.csr_matrix((np.ones(n), (cell, np.arange(n))), shape=(n, n))
        return cls(np.asarray(samples), cell, adj, members)


def _hierarchy(mesh: Mesh, levels: int, ratio: float, seeds) -> list[_Level]:
    g = edge_graph(mesh)
    n = mesh.n_vertices
    sizes = [n] + [max(len(np.unique(seeds)) + 1, int(round(n / ratio ** l)))
                   for l in range(1, levels)]
    order = farthest_points(mesh, sizes[1], seeds=seeds) if levels > 1 else np.arange(n)
    return [_Level.build(mesh, g, np.arange(n) if l == 0 else order[:sizes[l]])
            for l in range(levels)]
