"""Commands that filter one shape's spectrum: ``descriptors``, ``heat``, ``distance``."""

from __future__ import annotations

import time
from pathlib import Path

import click
import numpy as np

from ..errors import InputError
from ..io_safety import atomic_write
from ._app import (_emit, _operator_options, _Progress, build_operator, cache_option, main,
                   writes)

DESCRIPTORS = ("hks", "wks", "si-hks", "gps")
HEAT_METHODS = ("truncated", "chebyshev", "pade", "krylov")
DISTANCES = ("geodesic", "biharmonic", "diffusion", "commute")


def _vertex(shape, v: int, op=None) -> int:
    """``v`` if it is a vertex of ``shape`` and (given ``op``) has mass in ``op``."""
    from ..sources import check_free

    if not 0 <= v < len(shape.vertices):
        raise InputError(f"--source {v} is not a vertex index (the mesh has "
                         f"{len(shape.vertices)} vertices)")
    if op is not None:
        check_free(op, v, "--source")
    return v


def _save(out, values) -> Path:
    out = Path(out)
    out = out if out.suffix == ".npy" else out.with_name(out.name + ".npy")
    with atomic_write(out) as fh:
        np.save(fh, np.asarray(values, dtype=np.float64))
    return out


def _load(mesh, laplacian, mass, boundary, k, as_json, cache=None, source=None):
    """Mesh, operator and (when ``k``) its first k eigenpairs, with progress on stderr;
    ``source`` is checked to be a free vertex before any eigensolve."""
    from ..mesh import read_mesh
    from ..spectrum import eigenbasis

    shape = read_mesh(mesh)
    op = build_operator(shape, laplacian, mass, boundary)
    if source is not None:
        _vertex(shape, source, op)
    if not k:
        return shape, op, None
    if k > op.n:
        raise InputError(f"-k {k} exceeds the number of vertices ({op.n})")
    with _Progress(f"eigenbasis k={k}", not as_json):
        basis = eigenbasis(op, k, cache=cache)
    return shape, op, basis


def _picture(shape, values, render, title):
    from ..viz import render as render_png, render_gallery

    if render is None:
        return None
    if values.ndim == 1:
        render_png(shape, values, render, title=title)
    else:
        cols = np.unique(np.linspace(0, values.shape[1] - 1, min(4, values.shape[1])).astype(int))
        render_gallery(shape, values, list(cols), render, cmap="viridis",
                       labels=[f"{title} [{c}]" for c in cols])
    return str(render)


@main.command()
@writes({"out": ".npy", "render": "file"}, inputs=("mesh",))
@click.argument("mesh", type=click.Path(dir_okay=False))
@click.option("--kind", type=click.Choice(DESCRIPTORS), default="hks", show_default=True)
@click.option("-k", "k", type=click.IntRange(3), default=100, show_default=True,
              help="number of eigenpairs")
@click.option("--scales", type=click.IntRange(1), default=None,
              help="times (hks), energies (wks), frequencies (si-hks) or components (gps); "
                   "default 100, 100, 6 and k−1")
@_operator_options
@cache_option
@click.option("--out", type=click.Path(dir_okay=False), required=True, help="(n, q) array (.npy)")
@click.option("--render", type=click.Path(dir_okay=False), help="PNG of four of the columns")
@click.option("--json", "as_json", is_flag=True)
def descriptors(mesh, kind, k, scales, laplacian, mass, boundary, cache, out, render, as_json):
    """Point descriptors (HKS, WKS, SI-HKS, GPS), one row per vertex."""
    from .. import descriptors as D

    t0 = time.perf_counter()
    shape, _, basis = _load(mesh, laplacian, mass, boundary, k, as_json, cache)
    if kind == "hks":
        values = D.hks(basis, n_times=scales or 100)
    elif kind == "wks":
        values = D.wks(basis, n_energies=scales or 100)
    elif kind == "si-hks":
        values = D.si_hks(basis, n_freq=scales or 6)
    else:
        values = D.gps(basis, k=None if scales is None else scales + 1)
    path = _save(out, values)
    picture = _picture(shape, values, render, kind.upper())
    result = {"file": str(mesh), "kind": kind, "k": k, "shape": list(values.shape),
              "out": str(path), "render": picture, "seconds": time.perf_counter() - t0}
    _emit(result, as_json, f"{kind}: {values.shape[0]} vertices × {values.shape[1]} → {path}")


@main.command()
@writes({"out": ".npy", "render": "file"}, inputs=("mesh",))
@click.argument("mesh", type=click.Path(dir_okay=False))
@click.option("--source", type=click.IntRange(0), required=True, help="source vertex")
@click.option("--t", "t", type=click.FloatRange(0, min_open=True), required=True,
              help="diffusion time")
@click.option("--method", type=click.Choice(HEAT_METHODS), default="pade", show_default=True)
@click.option("-k", "k", type=click.IntRange(2), default=200, show_default=True,
              help="eigenpairs of the truncated method")
@_operator_options
@cache_option
@click.option("--out", type=click.Path(dir_okay=False), required=True, help="(n,) array (.npy)")
@click.option("--render", type=click.Path(dir_okay=False), help="PNG of the kernel")
@click.option("--json", "as_json", is_flag=True)
def heat(mesh, source, t, method, k, laplacian, mass, boundary, cache, out, render, as_json):
    """The heat kernel K_t(source, ·) on the surface."""
    from ..kernels import heat_kernel

    t0 = time.perf_counter()
    shape, op, basis = _load(mesh, laplacian, mass, boundary,
                             k if method == "truncated" else 0, as_json, cache, source=source)
    values = heat_kernel(basis if method == "truncated" else op, _vertex(shape, source, op), t,
                         method=method)
    path = _save(out, values)
    picture = _picture(shape, values, render, f"K_t(v{source}, ·), t = {t:g}")
    total = float(values @ (op.mass @ np.ones(op.n)))
    result = {"file": str(mesh), "source": source, "t": t, "method": method,
              "integral": total, "max": float(values.max()), "out": str(path),
              "render": picture, "seconds": time.perf_counter() - t0}
    _emit(result, as_json, f"K_t(v{source}, ·) at t = {t:g} by {method}: ∫ = {total:.6f} → {path}")


@main.command()
@writes({"out": ".npy", "render": "file"}, inputs=("mesh",))
@click.argument("mesh", type=click.Path(dir_okay=False))
@click.option("--source", type=click.IntRange(0), required=True, help="source vertex")
@click.option("--kind", type=click.Choice(DISTANCES), default="geodesic", show_default=True)
@click.option("--t", "t", type=click.FloatRange(0, min_open=True),
              help="diffusion time (diffusion); time-step factor m of t = m·h² (geodesic)")
@click.option("-k", "k", type=click.IntRange(2), default=200, show_default=True,
              help="eigenpairs of the spectral distances")
@_operator_options
@cache_option
@click.option("--out", type=click.Path(dir_okay=False), required=True, help="(n,) array (.npy)")
@click.option("--render", type=click.Path(dir_okay=False), help="PNG of the distance")
@click.option("--json", "as_json", is_flag=True)
def distance(mesh, source, kind, t, k, laplacian, mass, boundary, cache, out, render, as_json):
    """Distances from one vertex to all: heat geodesics or a spectral distance."""
    from .. import distances as dist
    from .. import filters as F

    t0 = time.perf_counter()
    if kind == "diffusion" and t is None:
        raise click.UsageError("--kind diffusion needs --t")
    shape, op, basis = _load(mesh, laplacian, mass, boundary,
                             0 if kind == "geodesic" else k, as_json, cache, source=source)
    if kind == "geodesic":
        values = dist.heat_geodesic(shape, [source], m=1.0 if t is None else t)
    else:
        g = {"biharmonic": F.biharmonic, "commute": F.commute_time,
             "diffusion": lambda: F.diffusion(t)}[kind]()
        values = dist.spectral_distance(basis, g, [source])[0]
    path = _save(out, values)
    picture = _picture(shape, values, render, f"{kind} distance from v{source}")
    result = {"file": str(mesh), "source": source, "kind": kind, "max": float(values.max()),
              "out": str(path), "render": picture, "seconds": time.perf_counter() - t0}
    _emit(result, as_json, f"{kind} distance from v{source}: max {values.max():.6g} → {path}")
