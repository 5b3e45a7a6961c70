"""Planar drums: polygonal domains meshed with triangles, and the Gordon–Webb–Wolpert pair.

* :func:`polygon_mesh` triangulates a polygon with holes: the boundary is split into
  segments of length ≤ h (the corners stay vertices), the inside is filled with a
  near-equilateral lattice of spacing h kept 0.6 h away from the boundary, everything is
  Delaunay-triangulated (``scipy.spatial.Delaunay``) and the triangles whose centroid lies
  outside are dropped.  A boundary sampled at spacing ≤ h with no inner point closer than
  h/2 makes every boundary segment a Gabriel edge, so the triangulation conforms to the
  polygon; the function checks it and raises :class:`~specgeo.errors.MeshError` if not.
* :func:`gww_drums` — the two isospectral, non-congruent drums of Gordon, Webb and Wolpert
  (1992), each a union of 7 right isosceles triangles of unit legs (area 7/2, perimeter
  6 + 3√2 for both), with the vertex coordinates of Driscoll (1997) and Moler (2012).
  ``tiles=True`` meshes each triangle by the same uniform subdivision: the transplantation
  proof of Buser–Conway–Doyle–Semmler (1994) then applies to the finite-element problem
  itself, so the two discrete Dirichlet spectra are *equal* to round-off at every
  resolution.  ``tiles=False`` meshes the polygons independently with
  :func:`polygon_mesh`; their spectra agree only up to the discretization error.
  Both drums also share the eigenvalue 5π² of the half-square tile (its first Dirichlet
  mode, odd under the three edge reflections, continued by reflection).
* :func:`mickey` and :func:`star_polygon` — smooth target outlines for "hearing the shape
  of a drum" (Cosmo et al. 2019); :func:`annulus` — a domain with a hole.
"""

from __future__ import annotations

import numpy as np
from matplotlib.path import Path
from scipy.spatial import Delaunay

from ..errors import MeshError
from ..mesh.core import Mesh
from .primitives import _ccw, disk

#: Vertex coordinates of the Gordon–Webb–Wolpert drums (Driscoll 1997 / Moler 2012, unit legs).
GWW_POLYGONS = (
    np.array([[0, 0], [1, 0], [1, 1], [2, 1], [3, 2], [2, 2], [2, 3], [0, 1]], dtype=float),
    np.array([[1, 0], [1, 1], [2, 1], [3, 2], [2, 3], [2, 2], [0, 2], [0, 1]], dtype=float),
)
#: Their decomposition into 7 half-squares of the "union-jack" reflection tiling.
GWW_TILES = (
    np.array([[[0, 0], [1, 0], [0, 1]], [[1, 1], [0, 1], [1, 0]], [[1, 1], [1, 2], [0, 1]],
              [[1, 1], [2, 1], [1, 2]], [[2, 2], [1, 2], [2, 1]], [[2, 2], [2, 3], [1, 2]],
              [[2, 2], [2, 1], [3, 2]]], dtype=float),
    np.array([[[1, 1], [0, 1], [1, 0]], [[1, 1], [1, 2], [0, 1]], [[0, 2], [0, 1], [1, 2]],
              [[1, 1], [2, 1], [1, 2]], [[2, 2], [1, 2], [2, 1]], [[2, 2], [2, 1], [3, 2]],
              [[2, 2], [3, 2], [2, 3]]], dtype=float),
)


def _closed_polygon(poly, what: str) -> np.ndarray:
    p = np.asarray(poly, dtype=np.float64)
    if p.ndim != 2 or p.shape[1] != 2 or len(p) < 3 or not np.isfinite(p).all():
        raise ValueError(f"{what} must be a finite (p, 2) array with p ≥ 3, got shape {p.shape}")
    if np.allclose(p[0], p[-1]):
        p = p[:-1]
    seg = np.linalg.norm(np.roll(p, -1, axis=0) - p, axis=1)
    if (seg <= 1e-12 * seg.max()).any():
        raise ValueError(f"{what} has a repeated vertex (zero-length side)")
    return p


def _resample(poly: np.ndarray, h: float) -> np.ndarray:
    """Split every side into ceil(length / h) equal segments (corners kept)."""
    nxt = np.roll(poly, -1, axis=0)
    parts = []
    for a, b in zip(poly, nxt):
        m = max(1, int(np.ceil(np.linalg.norm(b - a) / h - 1e-9)))
        parts.append(a + np.arange(m)[:, None] / m * (b - a))
    return np.vstack(parts)


def _distance_to_loops(points: np.ndarray, loops: list[np.ndarray]) -> np.ndarray:
    """Distance from each point to the nearest boundary segment."""
    a = np.vstack(loops)
    b = np.vstack([np.roll(lp, -1, axis=0) for lp in loops])
    d = b - a
    out = np.full(len(points), np.inf)
    for s in range(0, len(a), 256):  # segment chunks: bounded (points × 256) temporaries
        aa, dd = a[s:s + 256], d[s:s + 256]
        rel = points[:, None, :] - aa[None]
        t = np.clip(np.einsum("psk,sk->ps", rel, dd) / np.einsum("sk,sk->s", dd, dd), 0, 1)
        out = np.minimum(out, np.linalg.norm(rel - t[..., None] * dd[None], axis=2).min(axis=1))
    return out


def _inside(points: np.ndarray, outline: np.ndarray, holes: list[np.ndarray]) -> np.ndarray:
    mask = Path(outline).contains_points(points)
    for hole in holes:
        mask &= ~Path(hole).contains_points(points)
    return mask


def polygon_mesh(outline, holes=(), h: float | None = None) -> Mesh:
    """Triangulate the polygon ``outline`` (p, 2) minus the polygons ``holes``.

    ``h`` is the target edge length (default: 1/30 of the outline's bounding-box diagonal).
    The vertices lie in z = 0; the first ones are the boundary samples, outline first,
    in the polygons' order.

    Parameters
    ----------
    outline : array_like, shape (p, 2)
        The outer polygon, p ≥ 3 (a repeated closing vertex is dropped).
    holes : sequence of array_like, shape (q, 2)
        Polygons removed from the inside.
    h : float, optional
        Target edge length; default 1/30 of the outline's bounding-box diagonal.

    Returns
    -------
    Mesh
        The planar mesh (z = 0).

    Raises
    ------
    ValueError
        A polygon that is not a finite (p, 2) array with p ≥ 3, or with a zero-length side.
    MeshError
        The result does not conform to the boundary (a side thinner than about h: use a
        smaller h).

    Example
    -------
    >>> m = polygon_mesh([[0, 0], [2, 0], [2, 1], [0, 1]], h=0.1)
    >>> round(m.area, 12)
    2.0
    """
    outline = _closed_polygon(outline, "outline")
    holes = [_closed_polygon(q, f"hole {i}") for i, q in enumerate(holes)]
    if h is None:
        h = float(np.linalg.norm(np.ptp(outline, axis=0))) / 30
    if not (np.isfinite(h) and h > 0):
        raise ValueError(f"h must be a positive number, got {h}")
    loops = [_resample(q, h) for q in [outline, *holes]]
    lo, hi = outline.min(axis=0), outline.max(axis=0)
    dy = h * np.sqrt(3) / 2
    rows = [np.arange(lo[0] + (j % 2) * h / 2, hi[0] + h, h)
            for j in range(int(np.ceil((hi[1] - lo[1]) / dy)) + 1)]
    pts = np.vstack([np.column_stack([x, np.full(len(x), lo[1] + j * dy)])
                     for j, x in enumerate(rows)])
    pts = pts[_inside(pts, outline, holes)]
    pts = pts[_distance_to_loops(pts, loops) >= 0.6 * h]
    p = np.vstack([*loops, pts])
    tri = Delaunay(p).simplices
    e1, e2 = p[tri[:, 1]] - p[tri[:, 0]], p[tri[:, 2]] - p[tri[:, 0]]
    flat = np.abs(e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0]) <= 1e-9 * h * h  # collinear
    tri = tri[~flat & _inside(p[tri].mean(axis=1), outline, holes)]  # samples on a side
    mesh = Mesh(p, _ccw(p, tri))
    want = {tuple(sorted(e)) for off, lp in zip(np.cumsum([0] + [len(q) for q in loops]), loops)
            for e in zip(off + np.arange(len(lp)), off + (np.arange(len(lp)) + 1) % len(lp))}
    got = {tuple(sorted(e)) for e in mesh.boundary_edges.tolist()}
    if got != want or not mesh.referenced.all():
        raise MeshError(f"the triangulation does not conform to the polygon at h={h:g} "
                        f"({len(got ^ want)} boundary edges differ); use a smaller h")
    return mesh


def _tile_mesh(n: int):
    """Uniform subdivision of the triangle (0,0),(1,0),(0,1) into n² triangles:
    barycentric grid points (i, j), i + j ≤ n, and their faces."""
    idx = -np.ones((n + 1, n + 1), dtype=np.int64)
    ij = np.array([(i, j) for j in range(n + 1) for i in range(n + 1 - j)])
    idx[ij[:, 0], ij[:, 1]] = np.arange(len(ij))
    faces = [(idx[i, j], idx[i + 1, j], idx[i, j + 1]) for j in range(n) for i in range(n - j)]
    faces += [(idx[i + 1, j], idx[i + 1, j + 1], idx[i, j + 1])
              for j in range(n - 1) for i in range(n - 1 - j)]
    return ij / n, np.array(faces)


def tiled_mesh(tiles, n: int) -> Mesh:
    """Union of triangles (t, 3, 2), each meshed by the same uniform n-subdivision mapped
    affinely from corner 0 (the right angle for half-squares); shared nodes are merged."""
    tiles = np.asarray(tiles, dtype=np.float64)
    if tiles.ndim != 3 or tiles.shape[1:] != (3, 2):
        raise ValueError(f"tiles must have shape (t, 3, 2), got {tiles.shape}")
    if not (isinstance(n, (int, np.integer)) and n >= 1):
        raise ValueError(f"n must be a positive integer, got {n!r}")
    uv, faces = _tile_mesh(int(n))
    pts = np.vstack([t[0] + uv[:, :1] * (t[1] - t[0]) + uv[:, 1:] * (t[2] - t[0]) for t in tiles])
    key = np.round(pts * n * 8).astype(np.int64)  # nodes lie on a 1/n grid: exact merge
    _, first, inv = np.unique(key, axis=0, return_index=True, return_inverse=True)
    f = inv.ravel()[np.vstack([faces + s * len(uv) for s in range(len(tiles))])]
    p = pts[first]
    return Mesh(p, _ccw(p, f))


def gww_drums(n: int = 8, tiles: bool = True) -> tuple[Mesh, Mesh]:
    """The two Gordon–Webb–Wolpert drums (see the module docstring).

    ``tiles=True``: every half-square subdivided into n² triangles (7n² per drum);
    ``tiles=False``: each polygon meshed by :func:`polygon_mesh` with ``h = 1/n``.

    Parameters
    ----------
    n : int, default 8
        Resolution, ≥ 1.
    tiles : bool, default True
        Tile-congruent meshes (above) or independent polygon meshes.

    Returns
    -------
    tuple of Mesh
        The two planar drums (z = 0); the continuous domains are isospectral (C. Gordon,
        D. Webb, S. Wolpert, *One cannot hear the shape of a drum*, Bull. AMS 1992).

    Raises
    ------
    ValueError
        ``n`` not a positive integer.
    """
    if not (isinstance(n, (int, np.integer)) and n >= 1):
        raise ValueError(f"n must be a positive integer, got {n!r}")
    if tiles:
        return tiled_mesh(GWW_TILES[0], n), tiled_mesh(GWW_TILES[1], n)
    return polygon_mesh(GWW_POLYGONS[0], h=1.0 / n), polygon_mesh(GWW_POLYGONS[1], h=1.0 / n)


def star_polygon(radius, n: int = 256) -> np.ndarray:
    """The star-shaped outline ``r(θ)·(cos θ, sin θ)`` at ``n`` angles; ``radius`` is a
    callable r(θ) > 0 (vectorized)."""
    if n < 3:
        raise ValueError(f"n must be ≥ 3, got {n}")
    t = 2 * np.pi * np.arange(n) / n
    r = np.asarray(radius(t), dtype=np.float64) * np.ones(n)
    if not (np.isfinite(r).all() and (r > 0).all()):
        raise ValueError("radius(θ) must be finite and positive")
    return np.column_stack([r * np.cos(t), r * np.sin(t)])


def mickey_radius(ears: float = 0.55, width: float = 0.32):
    """``r(θ) = 1 + ears·Σ_e exp(−(θ − θ_e)²/width²)``, ears at θ_e = 45° and 135°
    (angles wrapped): the unit circle with two smooth ears, a Mickey-like outline."""
    def radius(t):
        t = np.asarray(t, dtype=np.float64)
        out = np.ones_like(t)
        for te in (np.pi / 4, 3 * np.pi / 4):
            d = np.angle(np.exp(1j * (t - te)))
            out += ears * np.exp(-(d / width) ** 2)
        return out
    return radius


def mickey(n: int = 256, ears: float = 0.55, width: float = 0.32) -> np.ndarray:
    """The Mickey-like outline of :func:`mickey_radius` at ``n`` angles.

    Parameters
    ----------
    n : int, default 256
        Number of outline vertices, ≥ 3.
    ears, width : float
        As for :func:`mickey_radius` (defaults 0.55, 0.32).

    Returns
    -------
    numpy.ndarray, shape (n, 2)
        The outline.
    """
    return star_polygon(mickey_radius(ears, width), n)


def star_drum(radius, rings: int = 20) -> Mesh:
    """The star-shaped domain ``{ρ < r(θ)}``: :func:`~specgeo.datasets.disk` with every
    vertex (ρ, θ) moved to (ρ·r(θ), θ) — the same connectivity as the disk, so a disk
    can be deformed into it exactly (isospectralization tests).

    Parameters
    ----------
    radius : callable
        ``r(θ) > 0``, vectorized over an array of angles.
    rings : int, default 20
        Rings of the underlying disk.

    Returns
    -------
    Mesh
        The planar domain (z = 0).

    Raises
    ------
    ValueError
        ``r(θ)`` not finite and positive.
    """
    base = disk(1.0, rings)
    p = base.vertices[:, :2]
    theta = np.arctan2(p[:, 1], p[:, 0])
    r = np.asarray(radius(theta), dtype=np.float64) * np.ones(len(p))
    if not (np.isfinite(r).all() and (r > 0).all()):
        raise ValueError("radius(θ) must be finite and positive")
    return Mesh(p * r[:, None], base.faces)


def annulus(outer: float = 1.0, inner: float = 0.5, h: float | None = None) -> Mesh:
    """The annulus ``inner < |x| < outer`` (χ = 0); boundary polygons of side ≈ h.

    Parameters
    ----------
    outer, inner : float, default 1.0, 0.5
        The radii, ``0 < inner < outer``.
    h : float, optional
        Target edge length; default ``outer / 20``.

    Returns
    -------
    Mesh
        The planar annulus (z = 0).

    Raises
    ------
    ValueError
        Radii not ordered as ``0 < inner < outer``.
    MeshError
        A mesh that does not conform to the boundary (:func:`polygon_mesh`).
    """
    if not 0 < inner < outer:
        raise ValueError(f"need 0 < inner < outer, got inner={inner}, outer={outer}")
    h = outer / 20 if h is None else h
    def circle(r):
        return star_polygon(lambda t: r + 0 * t, max(12, int(np.ceil(2 * np.pi * r / h))))
    return polygon_mesh(circle(outer), [circle(inner)], h=h)
