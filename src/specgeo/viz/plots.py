"""Plots of spectra (pyplot-free, headless: Figure + Agg canvas)."""

from __future__ import annotations

from pathlib import Path

import numpy as np
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure

from ..errors import InputError
from ..io_safety import atomic_path

__all__ = ["plot_spectrum"]


def _spectra(eigenvalues) -> dict[str, np.ndarray]:
    """Normalise the input to ``{label: (k,) float array}``."""
    if isinstance(eigenvalues, dict):
        items = eigenvalues.items()
    else:
        items = [("computed", eigenvalues)]
    out = {}
    for label, lam in items:
        arr = np.asarray(getattr(lam, "eigenvalues", lam), dtype=np.float64).ravel()
        if arr.size == 0:
            raise InputError(f"spectrum {label!r} is empty")
        out[str(label)] = arr
    if not out:
        raise InputError("no spectrum given")
    return out


def plot_spectrum(eigenvalues, path=None, *, reference=None, title=None,
                  size=(7.0, 4.5), dpi=100) -> Figure:
    """Eigenvalue λ_i against its index i for one or several spectra.

    Parameters
    ----------
    eigenvalues
        An array (or Basis-like object with ``.eigenvalues``), or a dict ``{label: array}``
        of several spectra to compare.
    path
        If given, the figure is written there as a PNG.
    reference
        Optional exact (analytic) eigenvalues, drawn as a dashed black curve.  A second
        panel then shows the relative error ``|λ_i − ref_i| / |ref_i|`` (log scale) of each
        spectrum over the common indices; indices where ``ref_i = 0`` are left out.
    title
        Figure title.
    size, dpi
        Figure size in inches and resolution.
    """
    spectra = _spectra(eigenvalues)
    ref = None if reference is None else np.asarray(reference, dtype=np.float64).ravel()
    fig = Figure(figsize=(size[0], size[1] * (1.6 if ref is not None else 1.0)), dpi=dpi)
    FigureCanvasAgg(fig)
    axes = fig.subplots(2 if ref is not None else 1, 1, sharex=True, squeeze=False)[:, 0]
    ax = axes[0]
    markers = "os^Dvx+*"
    for j, (label, lam) in enumerate(spectra.items()):
        ax.plot(np.arange(len(lam)), lam, marker=markers[j % len(markers)], ms=3.5,
                lw=0.8, label=label)
    if ref is not None:
        ax.plot(np.arange(len(ref)), ref, "k--", lw=1.2, label="reference")
        err_ax = axes[1]
        for j, (label, lam) in enumerate(spectra.items()):
            k = min(len(lam), len(ref))
            i = np.flatnonzero(ref[:k] != 0)
            rel = np.abs(lam[i] - ref[i]) / np.abs(ref[i])
            err_ax.semilogy(i, np.maximum(rel, 1e-16), marker=markers[j % len(markers)],
                            ms=3.5, lw=0.8, label=label)
        err_ax.set_ylabel("relative error")
        err_ax.grid(True, which="both", alpha=0.3)
    ax.set_ylabel("eigenvalue λ")
    ax.grid(True, alpha=0.3)
    if len(spectra) > 1 or ref is not None:
        ax.legend(fontsize=9)
    axes[-1].set_xlabel("index i")
    if title:
        ax.set_title(title)
    fig.tight_layout()
    if path is not None:
        Path(path).parent.mkdir(parents=True, exist_ok=True)
        with atomic_path(path) as tmp:
            fig.savefig(tmp, dpi=dpi)
    return fig
