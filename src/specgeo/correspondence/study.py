"""The eigenfunction-count study of [Study] (Moeller et al., "On the correspondence quality
of HKS and WKS as a function of the number of eigenfunctions"): :func:`run_study`.

For a folder of meshes with ground truth, every ordered pair (X, Y) is matched densely by
nearest neighbours of HKS or WKS with [Study]'s feature distances (eq. 27, 28;
:func:`specgeo.correspondence.pipeline.match` with ``method="hks"|"wks"``, ``k = Ñ``) for
each Ñ of a grid from 3 to 1000 eigenfunctions (every Ñ up to 25, then log-spaced; capped
at what the bases hold), and scored by

* the **hit rate**: share of matches within normalized geodesic error 0.25 (Princeton
  protocol, errors ``d_Y(T(x), T*(x)) / √area(Y)``);
* the **CMC at 1 %**: share of points whose true match is among the 1 % of target vertices
  nearest in feature space (:func:`~specgeo.correspondence.evaluation.match_ranks` and
  :func:`~specgeo.correspondence.evaluation.cmc`);

plus the eigenfunction errors of eq. 29 for the first 25 eigenfunctions
(:func:`~specgeo.correspondence.evaluation.eigenfunction_errors`).  Each shape's eigenbasis
is computed once at the largest Ñ and truncated.

Both scores are evaluated on a fixed random subset of ``samples`` source vertices (the same
vertex indices on every shape of a given vertex count, drawn once from ``seed``): the
nearest neighbour of a sample is searched over *all* target vertices, so its match is
exactly the dense map's, and only the averages are over the subset (500 samples: a
binomial standard error below 2.3 %).  The map of one sample costs a full row of feature
distances, so this is what makes a FAUST-size study feasible.  Geodesic errors need one
single-source geodesic per distinct true target of a sample; these rows are computed once
per target shape and reused for every Ñ and descriptor, by the heat method (default, about
1 % accurate, which moves a 0.25 threshold decision only for points within 1 % of it) or
exactly (pygeodesic, ``geodesic="exact"``).

Outputs in ``out``: ``per_pair.csv`` (descriptor, source, target, n_eig, hit_rate, cmc),
``summary.csv`` (per descriptor and Ñ: mean, standard deviation, min and max over the
pairs), ``eigenfunction_errors.csv`` (source, target, i, error), ``study.json`` (the
returned dict) and ``hit_rate.png``, ``cmc.png``, ``eigenfunction_errors.png`` (log Ñ axis;
mean curves with the per-pair curves faint behind).
"""

from __future__ import annotations

import csv
import json
import time
from pathlib import Path

import numpy as np

from .._deprecation import deprecated_signature
from ..distances.exact import exact_geodesic
from ..distances.heat_geodesic import HeatGeodesicSolver
from ..errors import InputError
from ..io_safety import atomic_path, atomic_write
from ..mesh import read_mesh
from ..operators import cotan_laplacian
from ..spectrum import eigenbasis
from .evaluation import cmc, eigenfunction_errors
from .maps import PointMap
from .pipeline import descriptor_features

MESH_SUFFIXES = (".off", ".obj", ".ply", ".stl")
DESCRIPTORS = ("hks", "wks")
#: the eigenfunction-error plot covers the first 25 eigenfunctions ([Study] fig. 4–5)
N_EIGENFUNCTION_ERRORS = 25


@deprecated_signature(keyword_only=("fine", "per_decade"))
def eigen_counts(n_max: int = 1000, *, fine: int = 25, per_decade: int = 10) -> np.ndarray:
    """The Ñ grid: every integer from 3 to ``fine``, then about ``per_decade`` log-spaced
    values per decade up to ``n_max`` (always included).

    Parameters
    ----------
    n_max : int, default 1000
        The largest count, ≥ 3.
    fine : int, default 25
        Every integer from 3 up to this one is included.
    per_decade : int, default 10
        Log-spaced values per decade above ``fine``.

    Returns
    -------
    numpy.ndarray of int, ascending
        The grid.

    Raises
    ------
    InputError
        ``n_max`` not an integer ≥ 3.
    """
    if int(n_max) != n_max or n_max < 3:
        raise InputError(f"the largest number of eigenfunctions must be an integer ≥ 3, "
                         f"got {n_max}")
    small = np.arange(3, min(fine, n_max) + 1)
    if n_max <= fine:
        return small
    count = max(2, int(np.ceil(per_decade * np.log10(n_max / fine))) + 1)
    big = np.unique(np.round(np.geomspace(fine, n_max, count)).astype(int))
    return np.unique(np.concatenate([small, big]))


def load_collection(folder) -> tuple[list[str], list]:
    """The meshes of ``folder`` (files ending in .off/.obj/.ply/.stl, sorted by name).

    Parameters
    ----------
    folder : str or Path
        A folder of at least two mesh files.

    Returns
    -------
    names : list of str
        The file stems.
    meshes : list of Mesh
        The meshes, in the same order.

    Raises
    ------
    InputError
        ``folder`` is not a folder or holds fewer than two meshes.
    MeshFormatError
        A file that cannot be read.
    """
    folder = Path(folder)
    if not folder.is_dir():
        raise InputError(f"{folder} is not a folder")
    files = sorted(p for p in folder.iterdir() if p.suffix.lower() in MESH_SUFFIXES)
    if len(files) < 2:
        raise InputError(f"{folder} holds {len(files)} mesh file(s); the study needs at least 2")
    return [p.stem for p in files], [read_mesh(p) for p in files]


def _truths(gt, names, meshes) -> dict:
    """Ground-truth maps for every ordered pair: the identity, or ``gt`` a folder of map
    files ``<source>__<target>.txt`` (one 0-based target vertex per source vertex)."""
    out = {}
    for i, (a, ma) in enumerate(zip(names, meshes)):
        for j, (b, mb) in enumerate(zip(names, meshes)):
            if i == j:
                continue
            if gt == "identity":
                if ma.n_vertices != mb.n_vertices:
                    raise InputError(f"gt='identity' needs equal vertex counts: {a} has "
                                     f"{ma.n_vertices}, {b} has {mb.n_vertices}")
                out[i, j] = PointMap.identity(ma.n_vertices)
            else:
                path = Path(gt) / f"{a}__{b}.txt"
                if not path.is_file():
                    raise InputError(f"ground truth {path} is missing (gt is 'identity' or a "
                                     "folder of <source>__<target>.txt map files)")
                out[i, j] = PointMap.load(path, ma.n_vertices, mb.n_vertices)
    return out


class _GeodesicRows:
    """Single-source geodesic rows on one mesh, computed on demand and kept."""

    def __init__(self, mesh, method: str):
        self.mesh, self.rows = mesh, {}
        if method == "heat":
            solver = HeatGeodesicSolver(mesh, backend="cholespy")   # many rows: fast solves
            self.solve = lambda s: solver([s])
        elif method == "exact":
            self.solve = lambda s: exact_geodesic(mesh, [s])
        else:
            raise InputError(f"geodesic must be 'heat' or 'exact', got {method!r}")
        self.scale = 1.0 / np.sqrt(mesh.face_areas.sum())

    def prefetch(self, vertices) -> None:
        """Compute the normalized rows ``d(v, ·) / √area`` of ``vertices`` not yet known."""
        for v in np.unique(vertices):
            if int(v) not in self.rows:
                self.rows[int(v)] = (self.solve(int(v)) * self.scale).astype(np.float32)

    def errors(self, truth_vertices, predicted) -> np.ndarray:
        """Normalized geodesic errors ``d(pred, truth) / √area`` (one row per truth vertex)."""
        self.prefetch(truth_vertices)
        return np.array([self.rows[int(s)][p] for s, p in zip(truth_vertices, predicted)])


@deprecated_signature(renamed={"n_eig": "k"})
def pair_scores(source, target, truth: PointMap, kind: str, k: int, samples, rows,
                n_descriptors: int = 100) -> tuple[float, float, np.ndarray, np.ndarray]:
    """``(hit rate at 0.25, CMC at 1 %, predicted targets, ranks)`` of the [Study] matching
    by ``kind`` with ``k`` eigenfunctions, at the source vertices ``samples``.

    The predicted targets are those of ``pipeline.match(source, target, method=kind, k=k)`` at
    the samples and the ranks those of ``evaluation.match_ranks``: both come from one row of
    feature distances per sample (``rows`` a :class:`_GeodesicRows` of the target).

    Parameters
    ----------
    source, target : Basis
        The eigenbases of the two shapes.
    truth : PointMap
        The ground-truth map source → target.
    kind : str
        The descriptor, ``"hks"`` or ``"wks"``.
    k : int
        Eigenfunctions used.
    samples : numpy.ndarray of int
        The evaluated source vertices.
    rows : _GeodesicRows
        Geodesic distances on the target, normalized by √area.
    n_descriptors : int, default 100
        Descriptor dimensions.

    Returns
    -------
    tuple
        ``(hit rate at 0.25, CMC at 1 %, predicted targets, ranks)``.
    """
    fs, ft, metric = descriptor_features(source, target, kind, k, n_descriptors)
    d = metric(fs[samples], ft)                                    # (n_samples, n_target)
    true = truth.indices[samples]
    predicted = np.argmin(d, axis=1)
    ranks = (d < d[np.arange(len(samples)), true][:, None]).sum(axis=1)
    errors = rows.errors(true, predicted)
    return float(np.mean(errors <= 0.25)), cmc(ranks, target.n), predicted, ranks


def _sample_sets(meshes, samples, seed) -> list[np.ndarray]:
    """The evaluated source vertices of each shape: the same draw for equal vertex counts."""
    draws = {}
    for m in meshes:
        n = m.n_vertices
        if n not in draws:
            rng = np.random.default_rng(seed)
            draws[n] = (np.arange(n) if samples is None or samples >= n
                        else np.sort(rng.choice(n, int(samples), replace=False)))
    return [draws[m.n_vertices] for m in meshes]


def _write_csv(path: Path, header, rows) -> None:
    with atomic_write(path, "w", newline="") as f:
        w = csv.writer(f)
        w.writerow(header)
        w.writerows(rows)


def _plot(path: Path, x, curves: dict, per_pair: dict, ylabel: str, xlabel: str,
          title: str, logx: bool = True) -> None:
    from matplotlib.figure import Figure

    fig = Figure(figsize=(6.4, 4.2), dpi=110)
    ax = fig.add_subplot()
    for c, (name, y) in enumerate(curves.items()):
        colour = f"C{c}"
        for yy in per_pair.get(name, []):
            ax.plot(x, yy, color=colour, alpha=0.15, linewidth=0.8)
        ax.plot(x, y, color=colour, linewidth=2.2, marker="o", markersize=2.5,
                label=f"{name} (mean)")
    if logx:
        ax.set_xscale("log")
    ax.set_xlabel(xlabel)
    ax.set_ylabel(ylabel)
    ax.set_title(title, fontsize=10)
    ax.grid(True, which="both", alpha=0.3)
    ax.legend(loc="best", fontsize=8)
    fig.tight_layout()
    with atomic_path(path) as tmp:
        fig.savefig(tmp)


def _check_request(descriptors, samples, k):
    """The validated descriptors and the explicit Ñ sequence (None for a single maximum)."""
    descriptors = tuple(descriptors)
    if not descriptors or any(d not in DESCRIPTORS for d in descriptors):
        raise InputError(f"descriptors must be a non-empty subset of {DESCRIPTORS}, got "
                         f"{descriptors}")
    if samples is not None and (int(samples) != samples or samples < 1):
        raise InputError(f"samples must be a positive integer or None, got {samples}")
    request = None
    if k is not None and np.ndim(k) == 0:
        eigen_counts(k)                                             # validates k
    elif k is not None:
        request = np.asarray(k)
        if request.dtype.kind not in "iu" or request.ndim != 1 or len(request) == 0 or \
                request.min() < 3 or not (np.diff(request) > 0).all():
            raise InputError("k must be an integer ≥ 3 or an increasing sequence of them")
    return descriptors, request


def _eigen_grid(k, request, cap: int) -> np.ndarray:
    """The Ñ grid, capped at what the bases hold."""
    if request is None:
        return eigen_counts(min(1000 if k is None else int(k), cap))
    grid = request[request <= cap]
    if len(grid) == 0:
        raise InputError(f"every requested Ñ exceeds what the bases hold ({cap})")
    return grid


def _score_pairs(names, meshes, bases, truths, descriptors, grid, sample_sets, geodesic,
                 n_descriptors, progress) -> dict:
    """Hit rates and CMC for every ordered pair, descriptor and Ñ, and the eigenfunction
    errors: ``scores``, ``per_pair``, ``ef_rows``, ``ef`` and the geodesic/matching times."""
    k = int(grid[-1])
    rows = {}
    per_pair, ef_rows, ef = [], [], []
    scores = {(d, i, j): ([], []) for d in descriptors for (i, j) in truths}
    t_match = t_geo = 0.0
    for done, (i, j) in enumerate(sorted(truths), start=1):
        if j not in rows:
            rows[j] = _GeodesicRows(meshes[j], geodesic)
        t0 = time.perf_counter()
        rows[j].prefetch(truths[i, j].indices[sample_sets[i]])
        t_geo += time.perf_counter() - t0
        t0 = time.perf_counter()
        for d in descriptors:
            for n in grid:
                hr, c, *_ = pair_scores(bases[i], bases[j], truths[i, j], d, int(n),
                                        sample_sets[i], rows[j], n_descriptors)
                scores[d, i, j][0].append(hr)
                scores[d, i, j][1].append(c)
                per_pair.append((d, names[i], names[j], int(n), hr, c))
        t_match += time.perf_counter() - t0
        ne = min(N_EIGENFUNCTION_ERRORS, k)
        errs = eigenfunction_errors(bases[i], bases[j], truths[i, j], ne)
        ef.append(errs)
        ef_rows += [(names[i], names[j], q + 1, float(e)) for q, e in enumerate(errs)]
        if progress is not None:
            progress(done, len(truths), f"{names[i]} → {names[j]}")
    return dict(scores=scores, per_pair=per_pair, ef_rows=ef_rows, ef=np.array(ef),
                geodesics=t_geo, matching=t_match)


def _summarize(scores, truths, descriptors, grid):
    """Per descriptor the mean and spread over the pairs of the hit rate and CMC per Ñ:
    ``(summary, summary_rows, pairs_of)`` with ``pairs_of(d, 0 | 1)`` the per-pair curves."""
    pairs_of = lambda d, q: [scores[d, i, j][q] for (i, j) in sorted(truths)]  # noqa: E731
    summary, summary_rows = {}, []
    for d in descriptors:
        hr, cm = np.array(pairs_of(d, 0)), np.array(pairs_of(d, 1))        # (pairs, Ñ)
        summary[d] = {"hit_rate": hr.mean(axis=0).tolist(), "cmc": cm.mean(axis=0).tolist(),
                      "hit_rate_std": hr.std(axis=0).tolist(), "cmc_std": cm.std(axis=0).tolist()}
        summary_rows += [(d, int(n), hr[:, q].mean(), hr[:, q].std(), hr[:, q].min(),
                          hr[:, q].max(), cm[:, q].mean(), cm[:, q].std(), cm[:, q].min(),
                          cm[:, q].max()) for q, n in enumerate(grid)]
    return summary, summary_rows, pairs_of


def _write_report(out: Path, grid, descriptors, summary, summary_rows, pairs_of, computed,
                  subtitle: str, n_pairs: int) -> dict:
    """The CSV tables and the three plots; returns their paths (and study.json's)."""
    files = {name: out / name for name in ("per_pair.csv", "summary.csv",
                                           "eigenfunction_errors.csv", "study.json",
                                           "hit_rate.png", "cmc.png",
                                           "eigenfunction_errors.png")}
    ef = computed["ef"]                                                  # (pairs, 25)
    _write_csv(files["per_pair.csv"], ("descriptor", "source", "target", "n_eig", "hit_rate",
                                       "cmc"), computed["per_pair"])
    _write_csv(files["summary.csv"], ("descriptor", "n_eig", "hit_rate_mean", "hit_rate_std",
                                      "hit_rate_min", "hit_rate_max", "cmc_mean", "cmc_std",
                                      "cmc_min", "cmc_max"), summary_rows)
    _write_csv(files["eigenfunction_errors.csv"], ("source", "target", "i", "error"),
               computed["ef_rows"])
    _plot(files["hit_rate.png"], grid, {d.upper(): summary[d]["hit_rate"] for d in descriptors},
          {d.upper(): pairs_of(d, 0) for d in descriptors}, "hit rate (geodesic error ≤ 0.25)",
          "number of eigenfunctions Ñ", f"Hit rate vs Ñ — {subtitle}")
    _plot(files["cmc.png"], grid, {d.upper(): summary[d]["cmc"] for d in descriptors},
          {d.upper(): pairs_of(d, 1) for d in descriptors}, "CMC at 1 %",
          "number of eigenfunctions Ñ", f"CMC (1 %) vs Ñ — {subtitle}")
    _plot(files["eigenfunction_errors.png"], np.arange(1, ef.shape[1] + 1),
          {"e(φ_i, φ̃_i)": ef.mean(axis=0)}, {"e(φ_i, φ̃_i)": list(ef)},
          "eigenfunction error (eq. 29)", "eigenfunction index i",
          f"Eigenfunction errors — {n_pairs} ordered pairs", logx=False)
    return files


@deprecated_signature(renamed={"n_eig": "k"},
                      keyword_only=("gt", "descriptors", "k", "samples", "progress"))
def run_study(folder, out, *, gt="identity", descriptors=DESCRIPTORS, k=None, samples=500,
              progress=None, geodesic: str = "heat", seed: int = 0,
              n_descriptors: int = 100, cache=None) -> dict:
    """Run the [Study] study on the meshes of ``folder`` and write its tables and plots to
    ``out`` (module docstring).

    Parameters
    ----------
    gt : ``"identity"`` (equal vertex counts, vertex i ↔ vertex i) or a folder of map files
        ``<source>__<target>.txt``.
    descriptors : a subset of ``("hks", "wks")``.
    k : the largest Ñ (default 1000) or an explicit increasing sequence of Ñ ≥ 3; capped
        at what the bases can hold (n − 2 eigenpairs of the smallest mesh).
    samples : evaluated source vertices per shape (None: all).
    progress : ``callable(done, total, message)`` called after each pair.
    geodesic : ``"heat"`` or ``"exact"`` geodesics for the errors.
    cache : eigenbasis cache folder (:func:`specgeo.spectrum.eigenbasis`).

    Returns a dict with ``n_eig`` (the grid), ``names``, ``summary`` ({descriptor: {"hit_rate":
    mean per Ñ, "cmc": …}}), ``pairs`` (per-pair rows), ``eigenfunction_errors``,
    ``seconds`` per stage and ``files`` (paths written).
    """
    t_start = time.perf_counter()
    descriptors, request = _check_request(descriptors, samples, k)
    names, meshes = load_collection(folder)
    truths = _truths(gt, names, meshes)
    grid = _eigen_grid(k, request, min(m.n_vertices for m in meshes) - 2)
    k = int(grid[-1])
    out = Path(out)
    out.mkdir(parents=True, exist_ok=True)

    t0 = time.perf_counter()
    bases = [eigenbasis(cotan_laplacian(m), k, cache=cache) for m in meshes]
    t_bases = time.perf_counter() - t0
    sample_sets = _sample_sets(meshes, samples, seed)
    computed = _score_pairs(names, meshes, bases, truths, descriptors, grid, sample_sets,
                            geodesic, n_descriptors, progress)
    summary, summary_rows, pairs_of = _summarize(computed["scores"], truths, descriptors, grid)
    subtitle = f"{len(meshes)} shapes, {len(truths)} ordered pairs, {len(sample_sets[0])} samples"
    files = _write_report(out, grid, descriptors, summary, summary_rows, pairs_of, computed,
                          subtitle, len(truths))
    result = {
        "names": names, "n_eig": grid.tolist(), "descriptors": list(descriptors),
        "samples": len(sample_sets[0]), "geodesic": geodesic, "summary": summary,
        "pairs": [dict(zip(("descriptor", "source", "target", "n_eig", "hit_rate", "cmc"), r))
                  for r in computed["per_pair"]],
        "eigenfunction_errors": computed["ef"].tolist(),
        "seconds": {"bases": t_bases, "geodesics": computed["geodesics"],
                    "matching": computed["matching"], "total": time.perf_counter() - t_start},
        "files": {k_: str(v) for k_, v in files.items()},
    }
    with atomic_write(files["study.json"], "w") as fh:
        fh.write(json.dumps(result, indent=1))
    return result


__all__ = ["run_study", "eigen_counts", "load_collection", "pair_scores"]
