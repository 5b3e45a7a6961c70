"""The ``match`` command: a dense correspondence between two shapes, with its evaluation."""

from __future__ import annotations

import time
import warnings
from pathlib import Path

import click
import numpy as np

from ..errors import InputError, SpecgeoWarning
from ..io_safety import atomic_write
from ._app import (_emit, _operator_options, _Progress, build_operator, cache_option, main,
                   render_path, writes)


def _landmarks(path, n_source: int, n_target: int) -> np.ndarray:
    """A landmark file: one ``source_vertex target_vertex`` pair per line (0-based)."""
    try:
        lm = np.loadtxt(path, ndmin=2)
    except ValueError as exc:
        raise InputError(f"{path}: not a list of vertex index pairs ({exc})") from None
    if lm.ndim != 2 or lm.shape[1] != 2 or not np.all(lm == np.round(lm)):
        raise InputError(f"{path}: each line must hold two integer vertex indices")
    lm = lm.astype(np.int64)
    for col, n, name in ((0, n_source, "source"), (1, n_target, "target")):
        bad = np.flatnonzero((lm[:, col] < 0) | (lm[:, col] >= n))
        if len(bad):
            raise InputError(f"{path}, line {bad[0] + 1}: {name} vertex {lm[bad[0], col]} is "
                             f"out of range [0, {n})")
    return lm


def _matchable(mesh, path):
    """The checks and the one repair ``match`` makes before matching a shape.

    A functional map needs one connected manifold surface, every vertex on it: several
    components would each get their own constant eigenfunction and be matched by chance,
    and a non-manifold edge has no orientation.  Those are one-line errors.  Faces oriented
    inconsistently are re-oriented (closed surfaces outward) with a warning, since the
    orientation term compares the two shapes' normals."""
    import warnings

    from ..errors import MeshError, SpecgeoWarning
    from ..mesh import Mesh
    from ..mesh.repair import orient_faces

    if not isinstance(mesh, Mesh) or mesh.faces.shape[1] != 3:
        raise MeshError(f"{path}: match needs a triangle mesh")
    if not mesh.referenced.all():
        raise MeshError(f"{path}: {int((~mesh.referenced).sum())} vertices belong to no face "
                        "(remove them, e.g. with `specgeo repair`)")
    if mesh.n_components != 1:
        raise MeshError(f"{path}: {mesh.n_components} connected components; match needs one "
                        "connected surface (match the components separately)")
    bad = int((mesh.edge_face_counts > 2).sum())
    if bad:
        raise MeshError(f"{path}: {bad} non-manifold edges (shared by more than two faces); "
                        "repair the mesh first, e.g. with `specgeo repair`")
    fixed, flipped = orient_faces(mesh)
    if flipped:
        warnings.warn(f"{path}: re-oriented {flipped} of {mesh.n_faces} faces consistently "
                      "(closed surfaces outward)", SpecgeoWarning, stacklevel=2)
    return fixed


def _symmetry(spec, mesh, basis, n: int):
    """The target's self-symmetry for ``error_up_to_symmetry``: a map file, ``"auto"`` (the
    orientation-reversing functional map, :mod:`specgeo.correspondence.symmetry`) or
    ``"none"``."""
    from ..correspondence import PointMap
    from ..correspondence.symmetry import reflection_symmetry

    if spec == "none":
        return None
    if spec == "auto":
        return reflection_symmetry(mesh, basis)
    return PointMap.load(spec, n, n)


def _ground_truth(gt, n_source: int, n_target: int):
    from ..correspondence import PointMap

    if gt == "identity":
        if n_source != n_target:
            raise InputError(f"--gt identity needs equal vertex counts; the source has "
                             f"{n_source} and the target {n_target}")
        return PointMap.identity(n_source)
    return PointMap.load(gt, n_source, n_target)


@main.command()
@writes({"out": "file", "render": "render", "region": "file"},
        inputs=("src", "tgt", "landmarks", "gt"))
@click.argument("src", type=click.Path(dir_okay=False))
@click.argument("tgt", type=click.Path(dir_okay=False))
@click.option("--method", type=click.Choice(["zoomout", "fmap", "icp", "hks", "wks", "hkc"]),
              default="zoomout", show_default=True)
@click.option("-k", "k", type=click.IntRange(3), default=100, show_default=True,
              help="eigenpairs of the final map")
@click.option("--k-init", type=click.IntRange(2), default=20, show_default=True,
              help="size of the functional map fitted to descriptors")
@click.option("--landmarks", type=click.Path(dir_okay=False),
              help="pairs 'source target' of vertex indices, one per line")
@click.option("--gt", help="ground truth: 'identity' or a map file (one target index per "
                           "source vertex)")
@click.option("--samples", type=click.IntRange(1), default=500, show_default=True,
              help="source vertices on which the geodesic error is evaluated")
@click.option("--geodesic", type=click.Choice(["exact", "heat"]), default="exact",
              show_default=True, help="geodesics of the evaluation")
@click.option("--symmetry", default="auto", show_default=True,
              help="self-symmetry of TGT for error_up_to_symmetry (with --gt): 'auto' (the "
                   "orientation-reversing functional map), 'none', or a map file")
@click.option("--refine", type=click.Choice(["best", "bijective", "plain"]), default="best",
              show_default=True, help="ZoomOut variant: bijective (Ren et al. 2021), plain "
                                      "(Melzi et al. 2019), or the lower-energy of both")
@_operator_options
@cache_option
@click.option("--out", type=click.Path(dir_okay=False), required=True,
              help="map file: one 0-based target index per source vertex")
@click.option("--render", type=click.Path(),
              help="PNG of the colours of SRC carried to TGT through the map")
@click.option("--partial/--no-partial", default=None,
              help="SRC is a part of TGT: partial functional maps (default: automatic when "
                   "area(SRC)/area(TGT) < 0.8 and SRC has a boundary)")
@click.option("--region", type=click.Path(dir_okay=False),
              help="partial matches: .npy file of the region of TGT that SRC covers, one "
                   "value in [0, 1] per TGT vertex")
@click.option("--json", "as_json", is_flag=True)
def match(src, tgt, method, k, k_init, landmarks, gt, samples, geodesic, symmetry, refine,
          laplacian, mass, boundary, cache, out, render, as_json, partial, region):
    """Dense correspondence SRC → TGT; with --gt, its geodesic error (also up to the
    target's intrinsic symmetry), hit rate and CMC.  Shapes may be in any units: matching
    works on unit-area copies, the map is reported on the original vertices.  A part SRC of
    a full shape TGT is matched by partial functional maps (--partial, or automatic)."""
    from ..correspondence import evaluation as ev
    from ..correspondence.pipeline import match as run_match
    from ..mesh import read_mesh
    from ..spectrum import eigenbasis

    t0 = time.perf_counter()
    shapes = [_matchable(read_mesh(path), path) for path in (src, tgt)]
    n_s, n_t = (len(m.vertices) for m in shapes)
    truth = _ground_truth(gt, n_s, n_t) if gt else None
    lm = _landmarks(landmarks, n_s, n_t) if landmarks else None
    if k > min(n_s, n_t) - 1:
        raise InputError(f"-k {k} is larger than the smaller mesh allows ({min(n_s, n_t) - 1})")
    partial_report = _partial_mode(partial, region, shapes)
    if partial_report["partial"]:
        if lm is not None:
            raise InputError("--landmarks are not used by partial matching (SRC is a part of "
                             "TGT); drop them or add --no-partial")
        method, result = "partial", _match_partial(shapes, k, k_init, laplacian, mass, boundary,
                                                   region, partial_report, as_json)
        target_basis = None                     # computed below only if the symmetry needs it
    else:
        bases = []
        for name, shape in zip(("source", "target"), shapes):
            with _Progress(f"{name} eigenbasis k={k}", not as_json):
                bases.append(eigenbasis(build_operator(shape, laplacian, mass, boundary), k,
                                        cache=cache))
        with _Progress(f"matching ({method})", not as_json):
            result = run_match(bases[0], bases[1], method=method, k=k, k_init=k_init, landmarks=lm,
                               source_mesh=shapes[0], target_mesh=shapes[1], refine=refine)
        target_basis = bases[1]
    result.pointmap.save(out)
    report = {"source": str(src), "target": str(tgt), "method": method, "k": k,
              "out": str(out), "seconds_matching": result.seconds, **partial_report,
              **{key: result.info[key] for key in ("areas", "refine", "refine_energies",
                                                   "orientation_weight") if key in result.info}}
    lines = [f"{src} → {tgt}: {method}, k={k}, {result.seconds:.2f} s; wrote {out}"]
    if truth is not None:
        rng = np.random.default_rng(0)
        x = np.sort(rng.choice(n_s, min(samples, n_s), replace=False))
        with _Progress(f"geodesic errors ({geodesic}, {len(x)} points)", not as_json):
            err = ev.geodesic_errors(shapes[1], result.pointmap, truth, x, geodesic=geodesic)
        with _Progress(f"symmetry of the target ({symmetry})", not as_json):
            if target_basis is None and symmetry == "auto":
                target_basis = eigenbasis(build_operator(shapes[1], laplacian, mass, boundary),
                                          k, cache=cache)
            sym = _symmetry(symmetry, shapes[1], target_basis, n_t)
        if sym is not None:
            # errors against the mirrored truth S∘T*: their pointwise minimum with the
            # errors against T* is the error up to the symmetry; a map closer to S∘T* than
            # to T* on average is a left–right flip
            err_mirror = ev.geodesic_errors(shapes[1], result.pointmap, truth.then(sym), x,
                                            geodesic=geodesic)
            report.update(error_up_to_symmetry=float(np.minimum(err, err_mirror).mean()),
                          flipped=bool(err_mirror.mean() < err.mean()), symmetry=symmetry)
        ranks = ev.match_ranks(result.source_features, result.target_features, truth, x,
                               metric=result.metric)
        th, curve = ev.cumulative_curve(err)
        report.update(mean_geodesic_error=float(err.mean()),
                      median_geodesic_error=float(np.median(err)),
                      hit_rate=ev.hit_rate(err), cmc=ev.cmc(ranks, n_t),
                      exact_matches=float(np.mean(result.pointmap.indices[x] == truth.indices[x])),
                      n_samples=len(x), geodesic=geodesic,
                      cumulative_curve={"thresholds": th.tolist(), "fraction": curve.tolist()})
        lines.append(f"mean geodesic error {err.mean():.4f}, median {np.median(err):.4f}, "
                     f"hit rate (0.25) {report['hit_rate']:.3f}, CMC (1%) {report['cmc']:.3f} "
                     f"on {len(x)} points")
        if sym is not None:
            lines.append(f"mean geodesic error up to the target's symmetry "
                         f"{report['error_up_to_symmetry']:.4f}"
                         + (" — the map is flipped left–right" if report["flipped"] else ""))
    if render:
        from ..viz import render_map

        picture = render_path(render, f"{Path(src).stem}_to_{Path(tgt).stem}_{method}.png")
        render_map(shapes[0], shapes[1], result.pointmap, picture,
                   title=f"{method}: colours of {Path(src).name} carried to {Path(tgt).name}")
        # the deprecated folder form kept its list; a file is reported like every command's
        report["render"] = [str(picture)] if picture != Path(render) else str(picture)
        lines.append(f"wrote {picture}")
    report["seconds"] = time.perf_counter() - t0
    _emit(report, as_json, "\n".join(lines))


def _partial_mode(partial, region, shapes) -> dict:
    """``--partial`` / ``--no-partial`` / automatic (:func:`~specgeo.correspondence.partial.
    is_partial_pair`): the JSON keys ``partial`` and ``area_ratio``."""
    from ..correspondence.partial import AUTO_PARTIAL_RATIO, area_ratio, is_partial_pair

    use = is_partial_pair(*shapes) if partial is None else partial
    ratio = float(shapes[0].area / shapes[1].area)
    if partial is None and not use and ratio > 1 / AUTO_PARTIAL_RATIO and \
            len(shapes[0].boundary_edges) > 0:
        warnings.warn(f"SRC has a boundary and {ratio:.3g}× the area of TGT: matched as whole "
                      "shapes; if SRC is a part of TGT, give both in the same units (a partial "
                      "match needs their area ratio) and add --partial", SpecgeoWarning,
                      stacklevel=2)
    if region and not use:
        raise InputError("--region is the region of a partial match: add --partial (SRC "
                         "must be a part of TGT)")
    if use:
        area_ratio(*shapes)                      # a "part" larger than TGT: one-line error
    return {"partial": bool(use), "area_ratio": ratio}


def _match_partial(shapes, k, k_init, laplacian, mass, boundary, region, report, as_json):
    """Part SRC → full TGT by :func:`~specgeo.correspondence.partial.match_partial` (k_init:
    its own default unless --k-init is given); writes ``--region`` and adds its keys."""
    from click.core import ParameterSource

    from ..correspondence.partial import match_partial

    ctx = click.get_current_context()
    kw = {} if ctx.get_parameter_source("k_init") == ParameterSource.DEFAULT else \
        {"k_init": min(k_init, k)}
    with _Progress(f"partial matching k={k}", not as_json):
        result = match_partial(shapes[0], shapes[1], k, **kw,
                               operator=lambda m: build_operator(m, laplacian, mass, boundary))
    report.update(rank=result.rank, region_area_ratio=result.info["region_area"])
    if region:
        with atomic_write(region) as fh:         # the name as given, no ".npy" appended
            np.save(fh, result.region)
        report["region"] = str(region)
    return result


def _eigen_grid(text: str):
    """``--n-eig``: ``HI`` or ``LO..HI`` (the [Study] grid from 3 to HI, from LO on)."""
    from ..correspondence.study import eigen_counts

    lo, _, hi = text.partition("..") if ".." in text else ("3", "", text)
    try:
        lo, hi = int(lo), int(hi)
    except ValueError:
        raise click.BadParameter(f"expected N or LO..HI, got {text!r}") from None
    if not 3 <= lo <= hi:
        raise click.BadParameter(f"need 3 ≤ LO ≤ HI, got {text!r}")
    grid = eigen_counts(hi)
    return grid[grid >= lo]


@main.command()
@writes({"out": "folder"})
@click.argument("folder", type=click.Path(exists=True, file_okay=False))
@click.option("--gt", default="identity", show_default=True,
              help="'identity' or a folder of map files <source>__<target>.txt")
@click.option("--descriptors", default="hks,wks", show_default=True,
              help="comma-separated subset of hks, wks")
@click.option("-k", "k", default="3..1000", show_default=True,
              help="numbers of eigenfunctions: HI or LO..HI (fine steps 3…25, log beyond)")
@click.option("--n-eig", "n_eig", hidden=True, deprecated="use -k")
@click.option("--samples", type=click.IntRange(1), default=500, show_default=True,
              help="source vertices evaluated per pair")
@click.option("--geodesic", type=click.Choice(["heat", "exact"]), default="heat",
              show_default=True)
@cache_option
@click.option("--out", type=click.Path(file_okay=False), required=True)
@click.option("--json", "as_json", is_flag=True)
def study(folder, gt, descriptors, k, n_eig, samples, geodesic, cache, out, as_json):
    """The eigenfunction-count study of [Study]: dense HKS/WKS matching of every ordered
    pair for Ñ eigenfunctions, hit rate (geodesic error 0.25) and CMC (1 %) vs Ñ."""
    from ..correspondence.study import run_study

    if n_eig is not None:                       # the deprecated spelling of -k
        k = n_eig
    names = tuple(d.strip() for d in descriptors.split(",") if d.strip())
    progress = None if as_json else (
        lambda done, total, msg: click.echo(f"[{done}/{total}] {msg}", err=True))
    res = run_study(folder, out, gt=gt, descriptors=names, k=_eigen_grid(k),
                    samples=samples, progress=progress, geodesic=geodesic, cache=cache)
    lines = [f"{len(res['names'])} shapes, Ñ = {res['n_eig'][0]} … {res['n_eig'][-1]}"]
    for d, s in res["summary"].items():
        best = int(np.argmax(s["hit_rate"]))
        lines.append(f"  {d}: best hit rate {s['hit_rate'][best]:.3f} at Ñ = "
                     f"{res['n_eig'][best]}, CMC(1%) at the largest Ñ {s['cmc'][-1]:.3f}")
    lines.append(f"wrote {len(res['files'])} files to {out}")
    _emit(res, as_json, "\n".join(lines))
