"""Commands that process geometry: ``filter``, ``compress``, ``decompress``."""

from __future__ import annotations

import time

import click

from ..errors import InputError
from ._app import _emit, _Progress, cache_option, main, require_finite, writes


@main.command("filter")
@writes({"out": "file", "render": "file"}, inputs=("mesh",))
@click.argument("mesh", type=click.Path(dir_okay=False))
@click.option("--lowpass", "lowpass_k", type=click.IntRange(1),
              help="keep the first K manifold harmonics")
@click.option("--smooth-lowpass", type=click.FloatRange(0, min_open=True), metavar="LC",
              help="Butterworth low-pass with cutoff eigenvalue LC (any evaluator)")
@click.option("--enhance", type=click.FloatRange(0, min_open=True), metavar="LC",
              help="amplify the features around eigenvalue LC by --gain")
@click.option("--exaggerate", type=(float, float), metavar="LO HI",
              help="amplify the band [LO, HI] of eigenvalues by --gain")
@click.option("--gain", type=click.FloatRange(0, min_open=True), default=2.0,
              show_default=True)
@click.option("-k", "k", type=click.IntRange(1), help="eigenpairs of the truncated evaluator "
              "(default: K of --lowpass, else 200)")
@click.option("--method", type=click.Choice(["truncated", "chebyshev"]), default="truncated",
              show_default=True)
@cache_option
@click.option("--out", type=click.Path(dir_okay=False), required=True, help="filtered mesh")
@click.option("--render", type=click.Path(dir_okay=False), help="before/after PNG")
@click.option("--json", "as_json", is_flag=True)
def filter_(mesh, lowpass_k, smooth_lowpass, enhance, exaggerate, gain, k, method, cache, out,
            render, as_json):
    """Filter the geometry of MESH in the manifold harmonic basis ([Zhong] ch. 3)."""
    from .. import filters as F
    from ..mesh import read_mesh, write_mesh
    from ..operators import cotan_laplacian
    from ..processing import filtering as P
    from ..spectrum import eigenbasis

    chosen = [x is not None for x in (lowpass_k, smooth_lowpass, enhance, exaggerate)]
    if sum(chosen) != 1:
        raise click.UsageError("give exactly one of --lowpass, --smooth-lowpass, --enhance, "
                               "--exaggerate")
    if lowpass_k is not None:
        g = F.lowpass(k=lowpass_k)
        if method == "chebyshev":
            raise click.UsageError("--lowpass K is defined by rank; use --smooth-lowpass "
                                   "with --method chebyshev")
    elif smooth_lowpass is not None:
        g = P.smooth_lowpass(smooth_lowpass)
    elif enhance is not None:
        g = P.enhance(enhance, gain)
    else:
        g = P.exaggerate(*exaggerate, gain)
    t0 = time.perf_counter()
    shape = read_mesh(mesh)
    if method == "truncated" and k is None and g.rank is None:
        k = 200
    if k is not None and k > shape.n_vertices:
        raise InputError(f"-k {k} exceeds the number of vertices ({shape.n_vertices})")
    basis = None
    if method == "truncated":   # the cotangent basis filter_geometry would compute, cached
        size = k if k is not None else g.rank
        with _Progress(f"eigenbasis k={size}", not as_json):
            basis = eigenbasis(cotan_laplacian(shape), size, cache=cache)
    with _Progress(f"filtering ({g.name}, {method})", not as_json):
        result = P.filter_geometry(shape, g, basis=basis, k=k, method=method)
    write_mesh(out, result)
    if render:
        from ..viz.compare import render_comparison
        render_comparison([shape, result], render, labels=["input", g.name])
    moved = float(((result.vertices - shape.vertices) ** 2).sum(axis=1).mean() ** 0.5)
    params = {key: getattr(v, "tolist", lambda: v)() for key, v in g.params.items()}
    _emit({"file": str(mesh), "filter": g.name, "params": params,
           "method": method, "k": k, "rms_displacement": moved, "out": str(out),
           "render": str(render) if render else None, "seconds": time.perf_counter() - t0},
          as_json, f"{mesh}: {g.name} ({method}) → {out}; RMS displacement {moved:.4g}")


@main.command()
@writes({"out": "file"}, inputs=("mesh",))
@click.argument("mesh", type=click.Path(dir_okay=False))
@click.option("-k", "k", type=click.IntRange(1), required=True,
              help="spectral coefficients kept (of the combinatorial Laplacian)")
@click.option("--bits", type=click.IntRange(1, 32), default=8, show_default=True,
              help="quantization of each coefficient")
@click.option("--out", type=click.Path(dir_okay=False), required=True)
@click.option("--json", "as_json", is_flag=True)
def compress(mesh, k, bits, out, as_json):
    """Karni–Gotsman spectral compression: connectivity + k quantized coefficients."""
    from ..mesh import read_mesh
    from ..processing import compression as C

    t0 = time.perf_counter()
    shape = read_mesh(mesh)
    if k > shape.n_vertices:
        raise InputError(f"-k {k} exceeds the number of vertices ({shape.n_vertices})")
    with _Progress(f"encoding k={k}, {bits} bits", not as_json):
        basis = C.combinatorial_basis(shape, k)
    # the decoder's result, computed in memory on the same basis (no second eigensolve);
    # a non-finite error (degenerate mesh) fails before anything is written
    err = C.rate_distortion(shape, [k], [bits], basis)["spectral"][0]["rms"]
    require_finite(rms_error=err)
    size = C.compress(shape, out, k, bits, basis)
    bpv = 8 * size / shape.n_vertices
    _emit({"file": str(mesh), "k": k, "bits": bits, "bytes": size, "bits_per_vertex": bpv,
           "rms_error": err, "out": str(out), "seconds": time.perf_counter() - t0}, as_json,
          f"{mesh} → {out}: {size} bytes ({bpv:.2f} bits/vertex), RMS error {err:.4g}")


@main.command()
@writes({"out": "file"}, inputs=("file",))
@click.argument("file", type=click.Path(dir_okay=False))
@click.option("--out", type=click.Path(dir_okay=False), required=True, help="decoded mesh")
@click.option("--json", "as_json", is_flag=True)
def decompress(file, out, as_json):
    """Decode a file written by ``specgeo compress`` (the basis is rebuilt from the
    connectivity alone)."""
    from ..mesh import write_mesh
    from ..processing import compression as C

    mesh = C.decompress(file)
    write_mesh(out, mesh)
    _emit({"file": str(file), "n_vertices": mesh.n_vertices, "n_faces": mesh.n_faces,
           "out": str(out)}, as_json, f"{file} → {out}: {mesh.n_vertices} vertices")
