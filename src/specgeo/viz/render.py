"""Headless rendering of triangle meshes and functions on them.

A small vectorized software rasterizer (orthographic camera, z-buffer, supersampling)
produces one RGBA image per view; matplotlib only composes the images, the colour bar and
the titles on a :class:`~matplotlib.figure.Figure` drawn by the Agg canvas — pyplot is
never imported, so this works without a display and leaves no global state.

Per-vertex values are interpolated linearly inside each triangle (per pixel), per-face
values colour whole triangles.  Shading is Lambert from a headlight,
``colour · (0.35 + 0.65·|n·v|)``, with smoothly interpolated vertex normals.  The z-buffer
gives an exact visibility order for any surface (open, non-convex, inconsistently oriented),
so no back-face culling is done: both sides of an open surface are shown.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
from scipy.spatial import cKDTree
from matplotlib import colormaps
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.cm import ScalarMappable
from matplotlib.colors import Normalize
from matplotlib.figure import Figure

from .._deprecation import deprecated_signature
from ..errors import IndexRangeError, InputError
from ..io_safety import atomic_path

__all__ = ["render", "render_gallery"]

#: views (elevation°, azimuth°) of ``views="auto"``: front three-quarter, back, top.
AUTO_VIEWS = [(20.0, -60.0), (20.0, 120.0), (75.0, -90.0)]
TOP_VIEW = (90.0, -90.0)  # x to the right, y up
_GREY = np.array([0.78, 0.78, 0.78])
_EDGE = np.array([0.12, 0.12, 0.12])
_SS = 2  # supersampling factor per axis (anti-aliasing)
_MARGIN = 0.92  # fraction of the view the mesh fills
_CHUNK = 1 << 22  # candidate (triangle, pixel) pairs rasterized at a time


# ----------------------------------------------------------------------------- camera
def _camera(elevation: float, azimuth: float) -> np.ndarray:
    """Rows: screen right, screen up, towards the viewer (matplotlib's elev/azim convention)."""
    el, az = np.radians(elevation), np.radians(azimuth)
    toward = [np.cos(el) * np.cos(az), np.cos(el) * np.sin(az), np.sin(el)]
    right = [-np.sin(az), np.cos(az), 0.0]
    up = [-np.sin(el) * np.cos(az), -np.sin(el) * np.sin(az), np.cos(el)]
    return np.array([right, up, toward])


def is_planar(mesh) -> bool:
    """Whether all vertices share one z coordinate (a planar domain, drawn from the top).

    Parameters
    ----------
    mesh : Mesh

    Returns
    -------
    bool
    """
    v = np.asarray(mesh.vertices)
    if len(v) == 0:
        return True
    diag = float(np.linalg.norm(np.ptp(v, axis=0)))
    return float(np.ptp(v[:, 2])) <= 1e-9 * max(diag, 1e-300)


def _resolve_views(mesh, views) -> list[tuple[float, float]]:
    if isinstance(views, str):
        if views != "auto":
            raise InputError(f"views must be 'auto', an int or a list of (elevation, "
                             f"azimuth), got {views!r}")
        return [TOP_VIEW] if is_planar(mesh) else list(AUTO_VIEWS)
    if isinstance(views, (int, np.integer)):
        if views < 1:
            raise InputError(f"views must be >= 1, got {views}")
        if views == 1 and is_planar(mesh):
            return [TOP_VIEW]
        return [(20.0, -60.0 + 360.0 * i / views) for i in range(views)]
    if len(views) == 2 and all(np.isscalar(a) for a in views):  # one (elev, azim) pair
        views = [views]
    out = [tuple(float(a) for a in v) for v in views]
    if not out or any(len(v) != 2 for v in out):
        raise InputError("views must be a non-empty list of (elevation, azimuth) pairs")
    return out


# ------------------------------------------------------------------------- rasterizer
def _rasterize(xy: np.ndarray, depth: np.ndarray, faces: np.ndarray, W: int, H: int):
    """Z-buffer scan conversion of triangles in pixel coordinates (pixel centres at +0.5).

    Every triangle tests the pixel centres of its bounding box (enumerated flat, in chunks
    of :data:`_CHUNK` candidates); the nearest (largest camera z) covering triangle wins.
    Returns ``fid`` (H·W,) the visible face per pixel (-1: background) and ``b1``, ``b2``
    its barycentric coordinates at the pixel centre (w.r.t. corners 1 and 2).
    """
    tri = xy[faces]  # (m, 3, 2)
    p0, e1, e2 = tri[:, 0], tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]
    D = e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0]
    tmin = np.minimum(np.minimum(tri[:, 0], tri[:, 1]), tri[:, 2])
    tmax = np.maximum(np.maximum(tri[:, 0], tri[:, 1]), tri[:, 2])
    lo = np.maximum(np.ceil(tmin - 0.5), 0).astype(np.int64)
    hi = np.minimum(np.floor(tmax - 0.5), [W - 1, H - 1]).astype(np.int64)
    wh = np.maximum(hi - lo + 1, 0)
    cnt = wh[:, 0] * wh[:, 1]
    ids = np.flatnonzero((cnt > 0) & (np.abs(D) > 1e-12))
    # per-triangle coefficients: for the pixel (x0 + r, y0 + q) of the box,
    # b1 = (r + ox)·a1 − (q + oy)·c1 and b2 = (q + oy)·a2 − (r + ox)·c2
    inv = 1.0 / D[ids]
    ox = lo[ids, 0] + 0.5 - p0[ids, 0]
    oy = lo[ids, 1] + 0.5 - p0[ids, 1]
    a1, c1 = e2[ids, 1] * inv, e2[ids, 0] * inv
    a2, c2 = e1[ids, 0] * inv, e1[ids, 1] * inv
    w, cnt = wh[ids, 0], cnt[ids]
    corner = lo[ids, 1] * W + lo[ids, 0]
    dz = depth[faces[ids]]
    z0, z1, z2 = dz[:, 0], dz[:, 1] - dz[:, 0], dz[:, 2] - dz[:, 0]

    zbuf = np.full(W * H, -np.inf)
    fid = np.full(W * H, -1, dtype=np.int64)
    b1buf, b2buf = np.zeros(W * H), np.zeros(W * H)
    csum = np.cumsum(cnt)
    start, eps = 0, 1e-9
    while start < len(ids):
        base = csum[start - 1] if start else 0
        stop = max(int(np.searchsorted(csum, base + _CHUNK, side="right")), start + 1)
        c = cnt[start:stop]
        rep = np.repeat(np.arange(start, stop), c)
        k = np.arange(int(c.sum())) - np.repeat(csum[start:stop] - c - base, c)
        q, r = np.divmod(k, w[rep])
        dx, dy = r + ox[rep], q + oy[rep]
        b1 = dx * a1[rep] - dy * c1[rep]
        b2 = dy * a2[rep] - dx * c2[rep]
        inside = (b1 >= -eps) & (b2 >= -eps) & (b1 + b2 <= 1 + eps)
        rep, b1, b2 = rep[inside], b1[inside], b2[inside]
        pix = corner[rep] + q[inside] * W + r[inside]
        z = z0[rep] + b1 * z1[rep] + b2 * z2[rep]
        np.maximum.at(zbuf, pix, z)
        win = z >= zbuf[pix]  # monotone z-buffer: later chunks overwrite only if nearer
        pw = pix[win]
        fid[pw], b1buf[pw], b2buf[pw] = ids[rep[win]], b1[win], b2[win]
        start = stop
    return fid, b1buf, b2buf


def _project(mesh, view):
    """Camera rotation, camera coordinates of the vertices, and the 2D box of the used ones."""
    R = _camera(*view)
    V = np.asarray(mesh.vertices)
    P = np.einsum("ij,kj->ik", V, R)
    used = np.zeros(len(V), dtype=bool)
    used[np.asarray(mesh.faces)] = True
    Pu = P[used, :2] if used.any() else P[:, :2]
    if len(Pu) == 0:
        return R, P, np.zeros(2), np.ones(2)
    lo, hi = Pu.min(axis=0), Pu.max(axis=0)
    pad = 0.5 * np.maximum(1e-9 * max(float(np.abs(Pu).max()), 1e-300) - (hi - lo), 0)
    return R, P, lo - pad, hi + pad


def _auto_size(mesh, views, size, width):
    """(W, H) per view: ``size`` if given, else ``width`` wide, as high as the views need."""
    if size is not None:
        return int(size[0]), int(size[1])
    aspect = 0.0
    for v in views:
        lo, hi = _project(mesh, v)[2:]
        aspect = max(aspect, float((hi - lo)[1] / (hi - lo)[0]))
    return width, int(round(width * min(max(aspect, 0.35), 1.25)))


def _view_image(mesh, values, per_face: bool, view, W: int, H: int, cmap, norm,
                shading, edges: bool, colors=None) -> np.ndarray:
    """(H, W, 4) float RGBA image (transparent background) of one view."""
    faces = np.asarray(mesh.faces)
    if len(faces) == 0:
        return np.zeros((H, W, 4))
    R, P, lo, hi = _project(mesh, view)
    sw, sh = W * _SS, H * _SS
    scale = _MARGIN * min(sw / (hi - lo)[0], sh / (hi - lo)[1])
    mid = 0.5 * (lo + hi)
    xy = np.column_stack([(P[:, 0] - mid[0]) * scale + sw / 2,
                          sh / 2 - (P[:, 1] - mid[1]) * scale])
    fid, b1, b2 = _rasterize(xy, P[:, 2], faces, sw, sh)

    m = fid >= 0
    f, b1, b2 = fid[m], b1[m], b2[m]
    bary = np.column_stack([1 - b1 - b2, b1, b2])
    corners = faces[f]
    if colors is not None:
        rgb = np.einsum("pic,pi->pc", colors[corners], bary)
    elif values is None:
        rgb = np.broadcast_to(_GREY, (len(f), 3)).copy()
    else:
        val = values[f] if per_face else np.einsum("pi,pi->p", values[corners], bary)
        rgb = cmap(norm(val))[:, :3]
    if shading:
        fn = np.abs(np.asarray(mesh.face_normals) @ R[2])[f]
        if shading != "flat":
            n = np.einsum("pic,pi->pc", np.asarray(mesh.vertex_normals)[corners], bary)
            ln = np.linalg.norm(n, axis=1)
            ok = ln > 1e-3  # vertex normals cancel on inconsistently oriented meshes
            fn[ok] = np.abs(n[ok] @ R[2]) / ln[ok]
        rgb *= (0.35 + 0.65 * np.minimum(fn, 1.0))[:, None]
    if edges:  # distance (px) to the nearest edge = barycentric × altitude
        tri = xy[corners]
        elen = np.linalg.norm(tri[:, [2, 0, 1]] - tri[:, [1, 2, 0]], axis=2)
        e1, e2 = tri[:, 1] - tri[:, 0], tri[:, 2] - tri[:, 0]
        area2 = np.abs(e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0])
        dist = (bary * area2[:, None] / np.maximum(elen, 1e-12)).min(axis=1)
        a = np.clip(1.4 - dist / (0.6 * _SS), 0, 1)[:, None]
        rgb = (1 - a) * rgb + a * _EDGE

    img = np.zeros((sh * sw, 4))
    img[m, :3], img[m, 3] = rgb, 1.0
    img = img.reshape(H, _SS, W, _SS, 4)  # premultiplied average of the subpixels
    img = sum(img[:, i, :, j] for i in range(_SS) for j in range(_SS)) / _SS**2
    alpha = img[..., 3:]
    img[..., :3] = np.divide(img[..., :3], alpha, out=np.ones_like(img[..., :3]),
                             where=alpha > 0)
    return img


# ------------------------------------------------------------------------ values, colours
def _check_values(mesh, values):
    """Validated float array and whether it is per face (length n: per vertex wins)."""
    if values is None:
        return None, False
    vals = np.asarray(values, dtype=np.float64)
    if vals.ndim == 2 and vals.shape[1] == 1:
        vals = vals[:, 0]
    n, m = len(mesh.vertices), len(mesh.faces)
    if vals.ndim != 1 or len(vals) not in (n, m):
        raise InputError(f"values must have shape ({n},) (one per vertex) or ({m},) (one per "
                         f"face), got {vals.shape}")
    nan = np.isnan(vals)
    if nan.any():
        raise InputError(f"values contain {int(nan.sum())} NaN(s) (first at index "
                         f"{int(np.flatnonzero(nan)[0])})")
    inf = ~np.isfinite(vals)
    if inf.any():
        raise InputError(f"values contain {int(inf.sum())} infinite entries (first at index "
                         f"{int(np.flatnonzero(inf)[0])})")
    return vals, len(vals) != n


def _colours(vals, cmap, vmin, vmax, symmetric=False):
    """(colormap, Normalize): diverging and centred on 0 for signed data, unless overridden."""
    lo, hi = (float(vals.min()), float(vals.max())) if vals is not None and len(vals) else (0, 1)
    signed = lo < 0 < hi
    if cmap is None:
        cmap = "coolwarm" if signed or symmetric else "viridis"
    if (signed or symmetric) and vmin is None and vmax is None:
        a = max(abs(lo), abs(hi))
        lo, hi = -a, a
    lo = lo if vmin is None else float(vmin)
    hi = hi if vmax is None else float(vmax)
    if hi < lo:
        raise InputError(f"vmin = {lo} is larger than vmax = {hi}")
    if hi == lo:  # constant data
        d = max(abs(lo), 1.0) * 1e-6
        lo, hi = lo - d, hi + d
    return (colormaps[cmap] if isinstance(cmap, str) else cmap), Normalize(lo, hi)


def _save(fig: Figure, path, dpi):
    if path is not None:
        path = Path(path)
        Path(path).parent.mkdir(parents=True, exist_ok=True)
        with atomic_path(path) as tmp:
            fig.savefig(tmp, dpi=dpi)


# ----------------------------------------------------------------------------- public
def render(mesh, values=None, path=None, *, views="auto", cmap=None, vmin=None, vmax=None,
           title=None, colorbar=True, size=None, shading=True, edges=False,
           dpi=100, colors=None) -> Figure:
    """Render a mesh, optionally coloured by a function, from one or several views.

    Parameters
    ----------
    mesh
        A :class:`~specgeo.mesh.Mesh` (anything with ``vertices`` (n, 3), ``faces`` (m, 3),
        ``face_normals`` and ``vertex_normals``).  Intrinsic ``face_lengths`` are ignored:
        the vertex positions are drawn.
    values
        ``None`` (grey), (n,) per-vertex values (interpolated inside triangles) or (m,)
        per-face values.  If n == m they are taken as per-vertex.
    path
        If given, the figure is also written there as a PNG.
    views
        ``"auto"`` — one top view for a planar mesh (all z equal), otherwise
        :data:`AUTO_VIEWS` (front, back, top); an int k — k views around the z axis at 20°
        elevation; or a list of ``(elevation, azimuth)`` pairs in degrees.
    cmap, vmin, vmax
        Colour map (default ``"coolwarm"`` centred on 0 when the values have both signs,
        ``"viridis"`` otherwise) and its range (default: the data's).
    title, colorbar
        Figure title; one shared colour bar at the right (only when ``values`` is given).
    size
        (width, height) in pixels of each view; default 400 wide and as high as the
        views' aspect needs (400 for a round shape, less for a flat rectangle).
    shading
        ``True`` (smooth Lambert headlight), ``"flat"`` (per-face normals) or ``False``.
    edges
        Draw the triangle edges.
    dpi
        Resolution of the figure (the pixel sizes above are at this dpi).
    colors
        Instead of ``values``: (n, 3) RGB colours in [0, 1] per vertex, interpolated inside
        triangles (no colour bar) — e.g. colours transferred through a correspondence.

    Returns
    -------
    matplotlib.figure.Figure
        Attached to an Agg canvas (``fig.canvas.print_png`` etc. work headless).
    """
    vals, per_face = _check_values(mesh, values)
    if colors is not None:
        colors = np.asarray(colors, dtype=np.float64)
        if vals is not None or colors.shape != (len(mesh.vertices), 3):
            raise InputError(f"colors must be ({len(mesh.vertices)}, 3) RGB per vertex, "
                             "and not given together with values")
        if not (np.isfinite(colors).all() and colors.min() >= 0 and colors.max() <= 1):
            raise InputError("colors must be finite RGB values in [0, 1]")
        colorbar = False
    vlist = _resolve_views(mesh, views)
    cm, norm = _colours(vals, cmap, vmin, vmax)
    W, H = _auto_size(mesh, vlist, size, 400)
    top = 34 if title else 0
    bar = 90 if colorbar and vals is not None else 0
    FW, FH = len(vlist) * W + bar, H + top
    fig = Figure(figsize=(FW / dpi, FH / dpi), dpi=dpi)
    FigureCanvasAgg(fig)
    for i, view in enumerate(vlist):
        ax = fig.add_axes((i * W / FW, 0, W / FW, H / FH))
        ax.imshow(_view_image(mesh, vals, per_face, view, W, H, cm, norm, shading, edges,
                              colors),
                  interpolation="nearest", aspect="auto")
        ax.set_axis_off()
    if bar:
        cax = fig.add_axes((len(vlist) * W / FW + 12 / FW, 0.1 * H / FH, 16 / FW, 0.8 * H / FH))
        fig.colorbar(ScalarMappable(norm=norm, cmap=cm), cax=cax)
        cax.tick_params(labelsize=9)
    if title:
        fig.text(0.5, 1 - 0.5 * top / FH, title, ha="center", va="center", fontsize=13)
    _save(fig, path, dpi)
    return fig


def position_colors(mesh) -> np.ndarray:
    """RGB colours from the vertex positions (the bounding box mapped to the unit cube): the
    picture of a map is the target coloured by ``position_colors(source)`` carried through it.

    Parameters
    ----------
    mesh : Mesh

    Returns
    -------
    (n, 3) ndarray
    """
    v = np.asarray(mesh.vertices, dtype=np.float64)
    lo, hi = v.min(axis=0), v.max(axis=0)
    return 0.1 + 0.8 * (v - lo) / np.where(hi > lo, hi - lo, 1.0)


def map_indices(pointmap, n_source: int, n_target: int) -> np.ndarray:
    """The target vertex of each source vertex of a map **source → target**, checked.

    Parameters
    ----------
    pointmap : PointMap or (n_source,) array_like of int
        A :class:`~specgeo.correspondence.PointMap` (as ``match(source, target).pointmap``)
        or an array with ``pointmap[i]`` = the target vertex of source vertex i.
    n_source, n_target : int
        The vertex counts of the two meshes.

    Returns
    -------
    (n_source,) ndarray of int64

    Raises
    ------
    InputError
        If the map does not have one index in ``[0, n_target)`` per source vertex, or a
        PointMap goes to a different number of vertices.
    """
    if hasattr(pointmap, "n_target") and pointmap.n_target != n_target:
        raise InputError(f"the point map goes to {pointmap.n_target} vertices, the target "
                         f"mesh has {n_target}")
    idx = np.asarray(getattr(pointmap, "indices", pointmap))
    if idx.shape != (n_source,) or (idx.size and idx.dtype.kind not in "iu"):
        raise InputError(f"need one integer target index per source vertex ({n_source}), "
                         f"got shape {idx.shape}")
    idx = idx.astype(np.int64)
    if idx.size and (idx.min() < 0 or idx.max() >= n_target):
        raise InputError(f"need one target index in [0, {n_target}) per source vertex")
    return idx


def pushed_values(values, pointmap, target_mesh) -> np.ndarray:
    """Per-vertex values carried to the target through a map source → target: each target
    vertex gets the mean of the source vertices mapped onto it, and a vertex that nothing maps
    to takes the value of the nearest target vertex that has one (``f ∘ T⁻¹`` for a bijection
    T).

    Parameters
    ----------
    values : (n_source,) or (n_source, c) array_like
        The values on the source.
    pointmap : PointMap or array_like
        The map source → target (:func:`map_indices`).
    target_mesh : Mesh

    Returns
    -------
    (n_target,) or (n_target, c) ndarray

    Raises
    ------
    InputError
        If the map does not fit (:func:`map_indices`).
    """
    vals = np.asarray(values, dtype=np.float64)
    n = len(target_mesh.vertices)
    idx = map_indices(pointmap, len(vals), n)
    cols = vals.reshape(len(vals), -1)
    count = np.bincount(idx, minlength=n)
    out = np.stack([np.bincount(idx, cols[:, c], minlength=n) for c in range(cols.shape[1])], 1)
    hit = count > 0
    out[hit] /= count[hit, None]
    if not hit.all():
        v = np.asarray(target_mesh.vertices)
        _, near = cKDTree(v[hit]).query(v[~hit])
        out[~hit] = out[hit][near]
    return out.reshape((n,) + vals.shape[1:])


@deprecated_signature(renamed={"source_to_target": "pointmap"})
def transferred_colors(source_colors, pointmap, target_mesh) -> np.ndarray:
    """Colours of the target vertices through a map source → target: :func:`pushed_values` of
    the source colours.

    Parameters
    ----------
    source_colors : (n_source, 3) array_like
        E.g. :func:`position_colors` of the source.
    pointmap : PointMap or array_like
        The map source → target (:func:`map_indices`).
    target_mesh : Mesh

    Returns
    -------
    (n_target, 3) ndarray
    """
    return pushed_values(source_colors, pointmap, target_mesh)


@deprecated_signature(renamed={"source_to_target": "pointmap"})
def render_map(source_mesh, target_mesh, pointmap, path=None, *, views="auto",
               title=None, size=None, dpi=100) -> Figure:
    """A correspondence as transferred colours: the source coloured by position
    (:func:`position_colors`) beside the target coloured through the map
    (:func:`transferred_colors`); one view each.

    Parameters
    ----------
    source_mesh, target_mesh : Mesh
    pointmap : PointMap or array_like
        The map **source → target** (as ``match(source, target).pointmap``); an array has
        ``pointmap[i]`` = the target vertex of source vertex i (:func:`map_indices`).
    path : str or Path, optional
        PNG to write.
    views : ``"auto"`` or list of (elevation, azimuth)
        The first view of each mesh is drawn.
    title : str, optional
    size : (width, height), optional
        Pixels per panel (default 400 wide).
    dpi : int

    Returns
    -------
    Figure

    Raises
    ------
    InputError
        If the map does not fit the meshes.
    """
    col = position_colors(source_mesh)
    views_s, views_t = _resolve_views(source_mesh, views), _resolve_views(target_mesh, views)
    W, H = _auto_size(source_mesh, views_s[:1], size, 400)
    top = 34 if title else 0
    FW, FH = 2 * W, H + top
    fig = Figure(figsize=(FW / dpi, FH / dpi), dpi=dpi)
    FigureCanvasAgg(fig)
    pairs = ((source_mesh, col, views_s[0]),
             (target_mesh, transferred_colors(col, pointmap, target_mesh), views_t[0]))
    for i, (mesh, c, view) in enumerate(pairs):
        ax = fig.add_axes((i * W / FW, 0, W / FW, H / FH))
        ax.imshow(_view_image(mesh, None, False, view, W, H, None, None, True, False, c),
                  interpolation="nearest", aspect="auto")
        ax.set_axis_off()
    if title:
        fig.text(0.5, 1 - 0.5 * top / FH, title, ha="center", va="center", fontsize=13)
    _save(fig, path, dpi)
    return fig


def render_gallery(mesh, basis_or_matrix, indices, path=None, *, labels=None, ncols=4,
                   view=None, size=None, cmap="coolwarm", shading=True,
                   dpi=100) -> Figure:
    """A grid of single-view renders of several functions (e.g. eigenfunctions).

    Parameters
    ----------
    mesh : Mesh
    basis_or_matrix : Basis or (n, c) / (m, c) array_like
        A Basis-like object (``.eigenvectors`` (n, k), optional ``.eigenvalues``) or an array
        of per-vertex or per-face functions.
    indices : sequence of int
        Panel j shows column ``indices[j]`` with its own colour range, symmetric about 0.
    path : str or Path, optional
        PNG to write.
    labels : sequence of str, optional
        Panel titles (default ``"φ_i, λ=…"``, ``"column i"`` for a plain array).
    ncols : int
        Panels per row.
    view : (elevation, azimuth), optional
        Default: the top view for planar meshes, else the first automatic view.
    size : (width, height), optional
        Pixels per panel (default 300 wide, height from the view's aspect).
    cmap, shading, dpi
        Colour map, Lambert shading, resolution.

    Returns
    -------
    Figure

    Raises
    ------
    IndexRangeError
        If an index is not a column of ``basis_or_matrix``.
    InputError
        On values that do not fit the mesh.
    """
    vecs = np.asarray(getattr(basis_or_matrix, "eigenvectors", basis_or_matrix), dtype=float)
    lams = getattr(basis_or_matrix, "eigenvalues", None)
    if vecs.ndim == 1:
        vecs = vecs[:, None]
    idx = [int(i) for i in np.atleast_1d(indices)]
    if not idx:
        raise InputError("indices is empty")
    bad = [i for i in idx if not -vecs.shape[1] <= i < vecs.shape[1]]
    if bad:
        raise IndexRangeError(f"indices {bad} out of range for {vecs.shape[1]} functions")
    if labels is not None and len(labels) != len(idx):
        raise InputError(f"{len(labels)} labels for {len(idx)} indices")
    view = tuple(view) if view is not None else (TOP_VIEW if is_planar(mesh) else AUTO_VIEWS[0])
    W, H = _auto_size(mesh, [view], size, 300)
    ncols = max(1, min(int(ncols), len(idx)))
    nrows = -(-len(idx) // ncols)
    top = 26
    FW, FH = ncols * W, nrows * (H + top)
    fig = Figure(figsize=(FW / dpi, FH / dpi), dpi=dpi)
    FigureCanvasAgg(fig)
    for j, i in enumerate(idx):
        vals, per_face = _check_values(mesh, vecs[:, i])
        cm, norm = _colours(vals, cmap, None, None, symmetric=True)
        r, c = divmod(j, ncols)
        y0 = FH - (r + 1) * (H + top)
        ax = fig.add_axes((c * W / FW, y0 / FH, W / FW, H / FH))
        ax.imshow(_view_image(mesh, vals, per_face, view, W, H, cm, norm, shading, False),
                  interpolation="nearest", aspect="auto")
        ax.set_axis_off()
        if labels is not None:
            text = str(labels[j])
        elif lams is not None:
            text = f"φ$_{{{i % vecs.shape[1]}}}$, λ={float(np.asarray(lams)[i]):.4g}"
        else:
            text = f"column {i}"
        fig.text((c + 0.5) * W / FW, (y0 + H + top / 2) / FH, text, ha="center",
                 va="center", fontsize=11)
    _save(fig, path, dpi)
    return fig
