"""Headless visualisation: software-rasterized mesh renders, comparisons and map pictures,
plots (spectra, Weyl's law, rate–distortion, error curves) and a self-contained HTML viewer.

Everything returns a :class:`matplotlib.figure.Figure` on an Agg canvas (no pyplot, no
display needed) and writes a PNG when given a path.
"""

from .compare import map_texture, render_comparison, render_map_transfer
from .curves import plot_cumulative_error, plot_curves, plot_rate_distortion, plot_weyl
from .html import html_viewer
from .plots import plot_spectrum
from .render import (AUTO_VIEWS, is_planar, map_indices, position_colors, pushed_values, render,
                     render_gallery, render_map, transferred_colors)

__all__ = ["render", "render_gallery", "render_map", "position_colors", "transferred_colors",
           "map_indices", "pushed_values",
           "plot_spectrum", "is_planar", "AUTO_VIEWS", "render_comparison", "render_map_transfer",
           "map_texture", "plot_curves", "plot_weyl", "plot_rate_distortion",
           "plot_cumulative_error", "html_viewer"]
