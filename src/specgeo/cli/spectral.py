"""Commands on one shape's spectrum: ``info``, ``spectrum``, ``render``, ``demo``."""

from __future__ import annotations

import sys
import time
from pathlib import Path

import click
import numpy as np

from ._app import (_emit, _operator_options, _Progress, build_operator, cache_option, main,
                   to_json, writes)


@main.command()
@click.argument("mesh", type=click.Path(dir_okay=False))
@click.option("--json", "as_json", is_flag=True, help="print the report as JSON")
def info(mesh, as_json):
    """Mesh report: counts, area, boundaries, components, defects."""
    from ..mesh import read_mesh, report, format_report

    rep = report(read_mesh(mesh))
    _emit({"file": str(mesh), **rep.to_dict()}, as_json, f"{mesh}\n{format_report(rep)}")


@main.command()
@writes({"out": ".npz"}, inputs=("mesh",))
@click.argument("mesh", type=click.Path(dir_okay=False))
@click.option("-k", "k", type=click.IntRange(1), default=50, show_default=True,
              help="number of eigenpairs")
@_operator_options
@click.option("--method", type=click.Choice(["auto", "lanczos", "arpack", "dense"]), default="auto",
              show_default=True)
@click.option("--out", type=click.Path(dir_okay=False), help="write eigenvalues/eigenvectors (.npz)")
@cache_option
@click.option("--volume", is_flag=True,
              help="spectrum of the solid a closed surface bounds: tetrahedralize it (TetGen, "
                   "the 'volume' extra) and use the tet FEM Laplacian")
@click.option("--json", "as_json", is_flag=True)
def spectrum(mesh, k, laplacian, mass, boundary, method, out, cache, volume, as_json):
    """First K Laplace–Beltrami eigenvalues (and eigenvectors with --out)."""
    from ..mesh import Mesh, read_mesh
    from ..spectrum import eigenbasis

    if volume and laplacian != "cotan":
        raise click.UsageError("--volume uses the tetrahedral FEM Laplacian; "
                               f"--laplacian {laplacian} does not apply")
    t0 = time.perf_counter()
    shape = read_mesh(mesh)
    t_read = time.perf_counter() - t0
    if volume and isinstance(shape, Mesh):
        from ..mesh.tetrahedralize import tetrahedralize

        with _Progress("tetrahedralize", not as_json):
            try:
                shape = tetrahedralize(shape)
            except ImportError as exc:  # the optional 'volume' extra is missing
                raise click.ClickException(str(exc)) from exc
        laplacian = "tet"
    t_tet = time.perf_counter() - t0 - t_read
    with _Progress("operator", not as_json):
        op = build_operator(shape, laplacian, mass, boundary)
    t_op = time.perf_counter() - t0 - t_read - t_tet
    bar = not as_json and sys.stderr.isatty()  # a per-iteration tqdm bar, else start/end lines
    with _Progress(f"eigenbasis k={k}", not as_json and not bar):
        basis = eigenbasis(op, k, method=method, cache=cache, progress=bar)
    seconds = time.perf_counter() - t0
    res = basis.residuals(op)
    if out:
        out = basis.save(out)
    result = {"file": str(mesh), "n_vertices": int(op.n), "k": k, "laplacian": laplacian,
              "mass": op.mass_kind, "boundary": op.boundary,
              "eigenvalues": basis.eigenvalues.tolist(), "n_zero": basis.info["n_zero"],
              "max_residual": float(res.max()),
              "orthonormality_error": basis.orthonormality_error(), "seconds": seconds,
              "timings": {"read": t_read, "operator": t_op, "solve": basis.info.get("seconds")},
              "method": basis.info.get("method"), "cache": basis.info.get("cache"),
              "out": str(out) if out else None}
    if volume:
        result.update(volume=True, n_tets=int(shape.n_tets))
        result["timings"]["tetrahedralize"] = t_tet
    lines = [f"{mesh}: n={op.n}, k={k}, {laplacian}/{op.mass_kind}/{op.boundary}",
             *(f"  λ[{i}] = {v:.10g}" for i, v in enumerate(basis.eigenvalues)),
             f"zero modes: {basis.info['n_zero']}   max residual: {res.max():.2e}   "
             f"time: {seconds:.2f} s (solve {basis.info.get('seconds', 0):.2f} s)"]
    if out:
        lines.append(f"wrote {out}")
    _emit(result, as_json, "\n".join(lines))


@main.command()
@writes({"out": "file"}, inputs=("mesh", "values"))
@click.argument("mesh", type=click.Path(dir_okay=False))
@click.option("--eigenfunction", "eig", type=click.IntRange(0),
              help="render eigenfunction I (0 = the constant mode)")
@click.option("--values", type=click.Path(dir_okay=False), help="per-vertex values (.npy)")
@_operator_options
@cache_option
@click.option("--out", type=click.Path(dir_okay=False), required=True,
              help="PNG file, or .html for the interactive viewer")
@click.option("--json", "as_json", is_flag=True)
def render(mesh, eig, values, laplacian, mass, boundary, cache, out, as_json):
    """Render an eigenfunction or a per-vertex function on the surface to a PNG, or to an
    interactive HTML viewer when OUT ends in .html (with --eigenfunction I, every
    eigenfunction up to I is a selectable field, at most the 16 last)."""
    from ..mesh import read_mesh
    from ..spectrum import eigenbasis
    from ..viz import html_viewer
    from ..viz import render as render_png

    if (eig is None) == (values is None):
        raise click.UsageError("give exactly one of --eigenfunction I or --values FILE.npy")
    shape = read_mesh(mesh)
    if eig is not None:
        basis = eigenbasis(build_operator(shape, laplacian, mass, boundary), eig + 1,
                           cache=cache)
        vals, title = basis.eigenvectors[:, eig], f"φ_{eig}  λ = {basis.eigenvalues[eig]:.6g}"
        fields = {f"φ_{i}  λ = {basis.eigenvalues[i]:.6g}": basis.eigenvectors[:, i]
                  for i in range(eig, max(-1, eig - 16), -1)}
    else:
        vals, title = np.load(values, allow_pickle=False), Path(values).name
        fields = {title: vals}
    if str(out).lower().endswith(".html"):
        html_viewer(shape, fields, out, title=f"{Path(mesh).name}: {title}")
    else:
        render_png(shape, vals, out, title=title)
    _emit({"out": str(out), "title": title, "fields": list(fields)}, as_json, f"wrote {out}")


@main.command()
@writes({"out": "folder"})
@click.option("--out", type=click.Path(file_okay=False), default="specgeo-demo",
              show_default=True, help="folder for the pictures")
@click.option("-k", "k", type=click.IntRange(2), default=25, show_default=True)
@click.option("--json", "as_json", is_flag=True)
def demo(out, k, as_json):
    """Spectra of generated shapes against their analytic values, with pictures."""
    from ..demo import run_demo

    result = run_demo(Path(out), k=k, echo=None if as_json else click.echo)
    if as_json:
        click.echo(to_json(result))

