"""Procedural shapes with analytic Laplace–Beltrami spectra.

Every function returns a :class:`~specgeo.mesh.Mesh` built from scratch (no data files);
:mod:`specgeo.datasets.analytic` gives the matching exact eigenvalues.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial import Delaunay

from ..mesh.core import Mesh


def icosahedron() -> Mesh:
    """The regular icosahedron inscribed in the unit sphere (12 vertices, 20 faces)."""
    p = (1 + 5**0.5) / 2
    v = np.array([[-1, p, 0], [1, p, 0], [-1, -p, 0], [1, -p, 0], [0, -1, p], [0, 1, p],
                  [0, -1, -p], [0, 1, -p], [p, 0, -1], [p, 0, 1], [-p, 0, -1], [-p, 0, 1]],
                 dtype=float)
    f = np.array([[0, 11, 5], [0, 5, 1], [0, 1, 7], [0, 7, 10], [0, 10, 11], [1, 5, 9],
                  [5, 11, 4], [11, 10, 2], [10, 7, 6], [7, 1, 8], [3, 9, 4], [3, 4, 2],
                  [3, 2, 6], [3, 6, 8], [3, 8, 9], [4, 9, 5], [2, 4, 11], [6, 2, 10],
                  [8, 6, 7], [9, 8, 1]])
    return Mesh(v / np.linalg.norm(v, axis=1, keepdims=True), f)


def icosphere(subdivisions: int = 4, radius: float = 1.0) -> Mesh:
    """Loop-subdivided icosahedron projected on a sphere: ``10·4^s + 2`` vertices.

    s = 5, 6, 7 give 10 242, 40 962 and 163 842 vertices.

    Parameters
    ----------
    subdivisions : int, default 4
        s, the number of 1-to-4 subdivisions.
    radius : float, default 1.0
        The sphere's radius.

    Returns
    -------
    Mesh
        The closed sphere mesh (spectrum :func:`sphere_eigenvalues`).
    """
    mesh = icosahedron()
    v, f = mesh.vertices.copy(), mesh.faces.copy()
    for _ in range(subdivisions):
        e = np.sort(np.concatenate([f[:, [0, 1]], f[:, [1, 2]], f[:, [2, 0]]]), axis=1)
        edges, inv = np.unique(e, axis=0, return_inverse=True)
        mid = len(v) + inv.ravel().reshape(3, -1).T  # (m, 3): midpoints of edges 01, 12, 20
        v = np.vstack([v, 0.5 * (v[edges[:, 0]] + v[edges[:, 1]])])
        a, b, c = f.T
        ab, bc, ca = mid.T
        f = np.concatenate([np.stack([a, ab, ca], 1), np.stack([b, bc, ab], 1),
                            np.stack([c, ca, bc], 1), np.stack([ab, bc, ca], 1)])
        v /= np.linalg.norm(v, axis=1, keepdims=True)
    return Mesh(radius * v, f)


def _hex_rows(length: float, height: float, n: int, periodic: bool):
    """Row layout of a triangular lattice: spacing h along x, rows ≈ h√3/2 apart."""
    h = length / (n if periodic else n - 1)
    rows = max(2, int(round(height / (h * np.sqrt(3) / 2))))
    rows += rows % 2 if periodic else 0  # periodic lattices need an even row count
    return h, rows, height / (rows if periodic else rows)


def rectangle(a: float = 1.0, b: float = 1.0, n: int = 96) -> Mesh:
    """The planar rectangle ``[0,a]×[0,b]`` triangulated by a near-equilateral lattice.

    ``n`` vertices along the bottom edge; odd rows are shifted by half a spacing and closed
    by a vertex on each side (n = 96 gives about 10 500 vertices).  Near-equilateral
    triangles make linear FEM accurate and isotropic (a grid split along one diagonal errs
    three times more on the diagonal modes).

    Parameters
    ----------
    a, b : float, default 1.0
        The side lengths.
    n : int, default 96
        Vertices along the bottom edge.

    Returns
    -------
    Mesh
        The planar rectangle (z = 0; spectrum :func:`rectangle_eigenvalues`).
    """
    h, rows, hy = _hex_rows(a, b, n, periodic=False)
    pts = []
    for j in range(rows + 1):
        xs = (np.linspace(0, a, n) if j % 2 == 0
              else np.concatenate([[0.0], (np.arange(n - 1) + 0.5) * h, [a]]))
        pts.append(np.column_stack([xs, np.full(len(xs), j * hy)]))
    p = np.vstack(pts)
    return Mesh(p, _ccw(p, Delaunay(p).simplices))


def flat_torus(a: float = 1.0, b: float = 1.0, n: int = 96) -> Mesh:
    """The flat torus ``ℝ²/(aℤ × bℤ)`` on a periodic near-equilateral lattice, n per row.

    The flat metric has no isometric embedding in ℝ³, so the mesh carries it intrinsically
    (``Mesh.face_lengths``); its vertices are a ring torus, for display only.

    Parameters
    ----------
    a, b : float, default 1.0
        The periods.
    n : int, default 96
        Vertices per lattice row.

    Returns
    -------
    Mesh
        The closed torus with its intrinsic flat metric (spectrum
        :func:`flat_torus_eigenvalues`).
    """
    h, rows, hy = _hex_rows(a, b, n, periodic=True)
    i, j = (x.ravel() for x in np.meshgrid(np.arange(n), np.arange(rows), indexing="xy"))
    idx = lambda di, dj: ((j + dj) % rows) * n + (i + di) % n  # noqa: E731
    even = j % 2 == 0
    # (even row: the next row is shifted right; odd row: shifted left)
    up = np.where(even[:, None], np.stack([idx(0, 0), idx(1, 0), idx(0, 1)], 1),
                  np.stack([idx(0, 0), idx(1, 0), idx(1, 1)], 1))
    down = np.where(even[:, None], np.stack([idx(1, 0), idx(1, 1), idx(0, 1)], 1),
                    np.stack([idx(0, 0), idx(1, 1), idx(0, 1)], 1))
    f = np.concatenate([up, down])
    xy = np.column_stack([(i + 0.5 * (j % 2)) * h, j * hy])
    d = xy[np.roll(f, -1, axis=1)] - xy[np.roll(f, 1, axis=1)]  # edge opposite each corner
    d -= np.round(d / [a, b]) * [a, b]  # unwrap across the periodic seams
    u, w = 2 * np.pi * xy[:, 0] / a, 2 * np.pi * xy[:, 1] / b
    big, small = max(a, 2 * b) / (2 * np.pi), b / (2 * np.pi)
    xyz = np.column_stack([(big + small * np.cos(w)) * np.cos(u),
                           (big + small * np.cos(w)) * np.sin(u), small * np.sin(w)])
    return Mesh(xyz, f, face_lengths=np.linalg.norm(d, axis=2))


def _ccw(p: np.ndarray, tri: np.ndarray) -> np.ndarray:
    """Orient planar triangles counter-clockwise."""
    e1, e2 = p[tri[:, 1]] - p[tri[:, 0]], p[tri[:, 2]] - p[tri[:, 0]]
    cw = e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0] < 0
    tri = tri.copy()
    tri[cw] = tri[cw][:, [0, 2, 1]]
    return tri


def disk(radius: float = 1.0, rings: int = 40) -> Mesh:
    """The disk of the given radius: concentric rings of 6·r points, Delaunay-triangulated.

    ``1 + 3·rings·(rings+1)`` vertices (rings = 57 gives 9 919); the boundary is a regular
    polygon of ``6·rings`` sides inscribed in the circle.

    Parameters
    ----------
    radius : float, default 1.0
        The disk's radius.
    rings : int, default 40
        Number of rings around the centre.

    Returns
    -------
    Mesh
        The planar disk (z = 0; spectrum :func:`disk_eigenvalues`).
    """
    pts = [np.zeros((1, 2))]
    for r in range(1, rings + 1):
        t = 2 * np.pi * (np.arange(6 * r) + 0.5 * (r % 2)) / (6 * r)
        pts.append(r / rings * np.column_stack([np.cos(t), np.sin(t)]))
    p = radius * np.vstack(pts)
    return Mesh(p, _ccw(p, Delaunay(p).simplices))
