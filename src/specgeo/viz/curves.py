"""Curve plots (pyplot-free, headless: Figure + Agg canvas): Weyl's law, rate–distortion,
cumulative error curves, and any family of (x, y) curves."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from ..errors import InputError
from ..io_safety import atomic_path

__all__ = ["plot_curves", "plot_weyl", "plot_rate_distortion", "plot_cumulative_error"]

_MARKERS = "os^Dvx+*"


def _figure(size, dpi):
    fig = Figure(figsize=size, dpi=dpi)
    FigureCanvasAgg(fig)
    return fig, fig.add_subplot(1, 1, 1)


def _finish(fig, ax, path, dpi, title, xlabel, ylabel, legend):
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.grid(True, which="both", alpha=0.3)
    if title:
        ax.set_title(title)
    if legend:
        ax.legend(fontsize=9)
    fig.tight_layout()
    if path is not None:
        Path(path).parent.mkdir(parents=True, exist_ok=True)
        with atomic_path(path) as tmp:
            fig.savefig(tmp, dpi=dpi)
    return fig


def _xy(label, xy):
    x, y = (np.asarray(a, dtype=np.float64).ravel() for a in xy)
    if len(x) != len(y) or len(x) == 0:
        raise InputError(f"curve {label!r}: x and y must be non-empty and of equal length, "
                         f"got {len(x)} and {len(y)}")
    if not (np.isfinite(x).all() and np.isfinite(y).all()):
        raise InputError(f"curve {label!r} has non-finite values")
    return x, y


def plot_curves(curves: dict, path=None, *, xlabel="x", ylabel="y", logx=False, logy=False,
                title=None, size=(6.5, 4.2), dpi=100) -> Figure:
    """Line plot of ``{label: (x, y)}`` curves (markers at the data points).

    Parameters
    ----------
    curves : dict
        ``{label: (x, y)}``.
    path : str or Path, optional
        PNG to write.
    xlabel, ylabel : str
    logx, logy : bool
        Logarithmic axes.
    title : str, optional
    size : (width, height)
        Inches.
    dpi : int

    Returns
    -------
    Figure

    Raises
    ------
    InputError
        On an empty dict or curves whose x and y differ in length.
    """
    if not curves:
        raise InputError("no curve given")
    fig, ax = _figure(size, dpi)
    for j, (label, xy) in enumerate(curves.items()):
        x, y = _xy(label, xy)
        ax.plot(x, y, marker=_MARKERS[j % len(_MARKERS)], ms=4, lw=1.2, label=str(label))
    if logx:
        ax.set_xscale("log")
    if logy:
        ax.set_yscale("log")
    return _finish(fig, ax, path, dpi, title, xlabel, ylabel, len(curves) > 1)


def plot_weyl(eigenvalues, area: float, path=None, *, title=None, size=(6.5, 4.2),
              dpi=100) -> Figure:
    """Weyl's law: the counting function ``N(λ) = #{λ_i ≤ λ}`` (a step curve) against its
    asymptote ``A λ / 4π`` for a surface of area A (Weyl 1911).

    Parameters
    ----------
    eigenvalues : array_like
    area : float
        The surface area A (> 0).
    path : str or Path, optional
        PNG to write.
    title : str, optional
    size : (width, height)
        Inches.
    dpi : int

    Returns
    -------
    Figure

    Raises
    ------
    InputError
        On non-finite eigenvalues or a non-positive area.
    """
    lam = np.sort(np.asarray(getattr(eigenvalues, "eigenvalues", eigenvalues), float).ravel())
    if lam.size == 0 or not np.isfinite(lam).all():
        raise InputError("eigenvalues must be a non-empty finite array")
    if not (np.isfinite(area) and area > 0):
        raise InputError(f"area must be finite and positive, got {area}")
    fig, ax = _figure(size, dpi)
    ax.step(lam, np.arange(1, len(lam) + 1), where="post", lw=1.4, label="N(λ)")
    grid = np.linspace(0.0, float(lam[-1]), 200)
    ax.plot(grid, area * grid / (4 * np.pi), "k--", lw=1.2, label="A·λ/4π")
    return _finish(fig, ax, path, dpi, title, "eigenvalue λ", "count", True)


def plot_rate_distortion(curves: dict, path=None, *, ylabel="RMS error / diagonal",
                         title=None, size=(6.5, 4.2), dpi=100) -> Figure:
    """Rate–distortion curves, the error on a log axis.

    Parameters
    ----------
    curves : dict
        ``{label: (bits per vertex, error)}``.
    path : str or Path, optional
        PNG to write.
    ylabel : str
    title : str, optional
    size : (width, height)
        Inches.
    dpi : int

    Returns
    -------
    Figure
    """
    return plot_curves(curves, path, xlabel="bits per vertex", ylabel=ylabel, logy=True,
                       title=title, size=size, dpi=dpi)


def plot_cumulative_error(errors: dict, path=None, *, xlabel="normalized geodesic error",
                          max_error=None, title=None, size=(6.5, 4.2), dpi=100) -> Figure:
    """Cumulative error curves: the fraction of points whose error is at most ε, for ε from 0
    to ``max_error``.

    Parameters
    ----------
    errors : dict
        ``{label: per-point errors}``.
    path : str or Path, optional
        PNG to write.
    xlabel : str
    max_error : float, optional
        Default: the largest error.
    title : str, optional
    size : (width, height)
        Inches.
    dpi : int

    Returns
    -------
    Figure

    Raises
    ------
    InputError
        On an empty dict or non-finite errors.
    """
    if not errors:
        raise InputError("no error array given")
    arrays = {}
    for label, e in errors.items():
        e = np.sort(np.asarray(e, dtype=np.float64).ravel())
        if e.size == 0 or not np.isfinite(e).all() or e[0] < 0:
            raise InputError(f"errors {label!r} must be a non-empty array of finite values ≥ 0")
        arrays[label] = e
    top = max(float(e[-1]) for e in arrays.values()) if max_error is None else float(max_error)
    eps = np.linspace(0.0, top if top > 0 else 1.0, 201)
    fig, ax = _figure(size, dpi)
    for label, e in arrays.items():
        ax.plot(eps, np.searchsorted(e, eps, side="right") / len(e), lw=1.5,
                label=f"{label} (mean {e.mean():.3g})")
    ax.set_ylim(0, 1.02)
    return _finish(fig, ax, path, dpi, title, xlabel, "fraction of points", True)
