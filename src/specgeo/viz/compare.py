"""Side-by-side pictures: before/after geometry, and functions carried by a vertex map.

Built on :func:`specgeo.viz.render.render` (one view per panel, no colour bar), the panels
are composed on one headless Figure.  Each panel is framed on its own mesh.
"""

from __future__ import annotations

import warnings
from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from .._deprecation import deprecated_signature
from ..errors import InputError
from ..io_safety import atomic_path
from .render import AUTO_VIEWS, TOP_VIEW, is_planar, pushed_values, render

__all__ = ["render_comparison", "render_map_transfer", "map_texture"]


def _panel(mesh, values, view, size, cmap, vmin, vmax) -> np.ndarray:
    fig = render(mesh, values, views=[view], size=size, colorbar=False, cmap=cmap,
                 vmin=vmin, vmax=vmax)
    fig.canvas.draw()
    return np.asarray(fig.canvas.buffer_rgba())


def render_comparison(meshes, path=None, *, labels=None, values=None, view=None,
                      size=(320, 320), cmap=None, vmin=None, vmax=None, title=None,
                      dpi=100) -> Figure:
    """Meshes side by side from one camera direction (e.g. before/after smoothing).

    Parameters
    ----------
    meshes : sequence of Mesh
        The panels, left to right.
    path : str or Path, optional
        PNG to write.
    labels : sequence of str, optional
        One caption per mesh.
    values : sequence, optional
        ``None`` (grey shaded) or one per-vertex/per-face array (or None) per mesh, drawn
        with one shared colour range (``vmin``/``vmax``, default: over all arrays).
    view : (elevation, azimuth), optional
        Default: the top view for planar meshes, else the first automatic view.
    size : (width, height)
        Pixels per panel.
    cmap, vmin, vmax, title, dpi
        Colour map, colour range, figure title and resolution.

    Returns
    -------
    Figure

    Raises
    ------
    InputError
        If ``labels`` or ``values`` do not have one entry per mesh.
    """
    meshes = list(meshes)
    if not meshes:
        raise InputError("no mesh given")
    if labels is not None and len(labels) != len(meshes):
        raise InputError(f"{len(labels)} labels for {len(meshes)} meshes")
    vals = [None] * len(meshes) if values is None else list(values)
    if len(vals) != len(meshes):
        raise InputError(f"{len(vals)} value arrays for {len(meshes)} meshes")
    given = [np.asarray(v, float) for v in vals if v is not None]
    if given:
        lo = min(float(v.min()) for v in given) if vmin is None else vmin
        hi = max(float(v.max()) for v in given) if vmax is None else vmax
    else:
        lo, hi = vmin, vmax
    if view is None:
        view = TOP_VIEW if all(is_planar(m) for m in meshes) else AUTO_VIEWS[0]
    panels = [_panel(m, v, tuple(view), size, cmap, lo, hi) for m, v in zip(meshes, vals)]
    W, H = size
    top = 30 if labels is not None else 0
    head = 34 if title else 0
    FW, FH = W * len(panels), H + top + head
    fig = Figure(figsize=(FW / dpi, FH / dpi), dpi=dpi)
    FigureCanvasAgg(fig)
    for i, img in enumerate(panels):
        ax = fig.add_axes((i * W / FW, 0, W / FW, H / FH))
        ax.imshow(img, interpolation="nearest", aspect="auto")
        ax.set_axis_off()
        if labels is not None:
            fig.text((i + 0.5) * W / FW, (H + top / 2) / FH, str(labels[i]), ha="center",
                     va="center", fontsize=11)
    if title:
        fig.text(0.5, 1 - 0.5 * head / FH, title, ha="center", va="center", fontsize=13)
    if path is not None:
        Path(path).parent.mkdir(parents=True, exist_ok=True)
        with atomic_path(path) as tmp:
            fig.savefig(tmp, dpi=dpi)
    return fig


@deprecated_signature(keyword_only=("frequency",))
def map_texture(mesh, *, frequency: float = 2.0) -> np.ndarray:
    """A smooth per-vertex pattern that makes a vertex map visible: the sum over the three
    axes of ``sin(2π f (x_c − min_c) / extent_c)``.

    Parameters
    ----------
    mesh : Mesh
    frequency : float
        Periods ``f`` across each axis' extent.

    Returns
    -------
    (n,) ndarray
    """
    v = np.asarray(mesh.vertices, float)
    ext = np.maximum(np.ptp(v, axis=0), 1e-300)
    return np.sin(2 * np.pi * frequency * (v - v.min(axis=0)) / ext).sum(axis=1)


@deprecated_signature(renamed={"source": "source_mesh", "target": "target_mesh",
                               "point_map": "pointmap"})
def render_map_transfer(source_mesh, target_mesh, pointmap, path=None, *, function=None,
                        view=None, size=(320, 320), cmap="viridis",
                        labels=("source", "target"), title=None, dpi=100) -> Figure:
    """A function on the source and its transfer to the target through a vertex map, side
    by side, one colour range.

    Parameters
    ----------
    source_mesh, target_mesh : Mesh
        The two shapes.
    pointmap : PointMap
        The map **source → target**, as :func:`render_map` takes it (e.g.
        ``match(source, target).pointmap``); the function is carried by
        :func:`~specgeo.viz.render.pushed_values` (``f ∘ T⁻¹`` for a bijection).  A plain
        index array is still read in the old direction, ``pointmap[i]`` = the source vertex
        of target vertex i (``f[pointmap]``), with a ``DeprecationWarning``; from the next
        release it will mean source → target like a PointMap.
    path : str or Path, optional
        PNG to write.
    function : (n_source,) array, optional
        Default :func:`map_texture` of the source.
    view, size, cmap, labels, title, dpi
        As for :func:`render_comparison`.

    Returns
    -------
    Figure

    Raises
    ------
    InputError
        If the function or the map does not fit the meshes.
    """
    source, target = source_mesh, target_mesh
    f = map_texture(source) if function is None else np.asarray(function, float)
    if f.shape != (source.n_vertices,):
        raise InputError(f"function must have one value per source vertex ({source.n_vertices})")
    if hasattr(pointmap, "indices"):
        g = pushed_values(f, pointmap, target)
    else:
        warnings.warn("render_map_transfer: a plain index array is read as the old map "
                      "target → source; pass a PointMap source → target (plain arrays will "
                      "mean source → target, as in render_map, from the next release)",
                      DeprecationWarning, stacklevel=3)
        pm = np.asarray(pointmap)
        if pm.shape != (target.n_vertices,) or pm.dtype.kind not in "iu":
            raise InputError(f"point_map must be ({target.n_vertices},) source vertex indices")
        if len(pm) and (pm.min() < 0 or pm.max() >= source.n_vertices):
            raise InputError(f"point_map has indices outside [0, {source.n_vertices})")
        g = f[pm]
    return render_comparison([source, target], path, labels=labels, values=[f, g],
                             view=view, size=size, cmap=cmap, title=title, dpi=dpi)
