"""Partial shapes matched to full shapes: partial functional maps vs the full pipeline.

    python benchmarks/partial_matching.py [--samples 500] [--quick] [--out partial_results.json]
                                          [--methods partial,pfm,full,pyfm]
                                          [--reuse OLD.json] [--docs docs/correspondence.md]
    python benchmarks/partial_matching.py --from RESULTS.json [--docs docs/correspondence.md]

Pairs (part → full):

* **SHREC'16 partial** (``../shared/data/shrec16_partial``): the cuts and holes shapes of
  centaur, horse and michael (TOSCA units) matched to their null shape; ground truth from the
  barycentric files (the vertex of largest weight of each ground-truth triangle).  The
  SHREC'16 protocol accepts the symmetric solution (``.baryc_gt_sym``), so the table's error
  is the smaller of the mean errors against the two truths, taken per map (whole-map, not
  per point); the error against the plain truth is in the JSON.
* **FAUST cuts** (``../shared/data/faust``): a part cut from one registration matched to
  another (identity ground truth restricted to the part): a geodesic ball of radius
  0.35·√area removed around a hand, the body above a horizontal plane removed (head and
  shoulders), and eight holes of radius 0.06·√area punched at farthest-point samples; the
  source registration is first scaled to the target's area (FAUST subjects differ by up to
  12 % in area, and a part's area ratio should be the fraction of the body it keeps).  FAUST
  ships no symmetry; the error up to the left–right symmetry uses the mirror map of
  ``benchmarks/matching.py`` (in the JSON).

Methods (``--methods``, default all): ``partial`` —
:func:`specgeo.correspondence.partial.match_partial` with its defaults (geodesically
consistent landmarks), both shapes as given (native units); ``pfm`` — the same with
``init="pfm"`` (the partial functional map from descriptors, k_init = 30, then partial
ZoomOut to k = 100); ``pyfm`` — pyFM with its own defaults (``run_pyfm`` of
``benchmarks/matching.py``: WKS, ``fit``, ``zoomout_refine``), native units; ``full`` — the current full
pipeline :func:`specgeo.correspondence.pipeline.match` (ZoomOut, k = 100, its defaults) on the
two shapes scaled by 1/√area(full) (its best case: the pipeline at native TOSCA units is
worse, issue 11).  Errors: normalized geodesic error (heat-method geodesics on the full shape,
divided by √area(full)) on ``--samples`` random part vertices.  Region IoU: the estimated
region (η ≥ ½) against the true one (FAUST: the kept vertices; SHREC: full vertices within two
part edge lengths of a ground-truth point; the better of truth and symmetric truth).
Seconds include the eigenbases.  ``--reuse OLD.json`` copies the columns of the methods not
run (errors, seconds, region IoU of PFM) from the rows of the same pairs in an earlier results
file, and says so in the JSON's ``reused`` entry (pyFM takes ≈ 100 s a pair).  ``--from
RESULTS.json`` runs nothing: it prints the table of a results file (and rewrites the docs
table with ``--docs``).
"""

from __future__ import annotations

import os

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse  # noqa: E402
import json  # noqa: E402
import platform  # noqa: E402
import sys  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402
from scipy.spatial import cKDTree  # noqa: E402

import specgeo as sg  # noqa: E402
from specgeo.correspondence.partial import match_partial, submesh  # noqa: E402
from specgeo.correspondence.pipeline import match  # noqa: E402
from specgeo.distances import HeatGeodesicSolver  # noqa: E402
from specgeo.correspondence.evaluation import region_iou  # noqa: E402
from specgeo.mesh import read_mesh  # noqa: E402

sys.path.insert(0, str(Path(__file__).parent))
from matching import run_pyfm, symmetry_map  # noqa: E402

DATA = Path(__file__).resolve().parents[1] / ".." / "shared" / "data"
SHREC = [(kind, cls, i) for kind in ("cuts", "holes") for cls in ("centaur", "horse", "michael")
         for i in (1, 2)]
FAUST = [("ball", 17, 0), ("plane", 24, 0), ("holes", 0, 17), ("ball", 0, 24),
         ("plane", 17, 24), ("holes", 24, 0)]
START, END = "<!-- partial-benchmark:start -->", "<!-- partial-benchmark:end -->"


class Errors:
    """Normalized heat-method geodesic errors on one full shape, one solve per true vertex."""

    def __init__(self, mesh):
        self.solver, self.norm, self.rows = HeatGeodesicSolver(mesh), np.sqrt(mesh.area), {}

    def __call__(self, truth, predicted) -> np.ndarray:
        out = np.empty(len(truth))
        for j, (t, p) in enumerate(zip(truth, predicted)):
            if t not in self.rows:
                self.rows[t] = self.solver([t])
            out[j] = self.rows[t][p]
        return out / self.norm


def shrec_pair(kind, cls, i):
    stem = DATA / "shrec16_partial" / kind / f"{kind}_{cls}_shape_{i}"
    part, full = read_mesh(f"{stem}.off"), read_mesh(DATA / "shrec16_partial" / "null" / f"{cls}.off")
    truths, regions = [], []
    for suffix in ("baryc_gt", "baryc_gt_sym"):
        g = np.loadtxt(f"{stem}.{suffix}")
        tri, w = full.faces[g[:, 0].astype(int) - 1], g[:, 1:]
        truths.append(tri[np.arange(len(tri)), np.argmax(w, axis=1)])
        points = np.einsum("nk,nkd->nd", w, full.vertices[tri])
        d, _ = cKDTree(points).query(full.vertices)
        regions.append(d <= 2 * part.mean_edge_length)
    return part, full, truths, regions


def faust_cut(kind: str, mesh):
    v, area = mesh.vertices, mesh.area
    if kind == "ball":                      # the hand with the largest x, radius 0.35·√area
        d = HeatGeodesicSolver(mesh)([int(np.argmax(v[:, 0]))])
        keep = d > 0.35 * np.sqrt(area)
    elif kind == "plane":                   # head and shoulders off
        keep = v[:, 1] < np.quantile(v[:, 1], 0.8)
    else:                                   # eight punched holes at farthest-point samples
        seeds = [0]
        solver = HeatGeodesicSolver(mesh)
        dmin = solver([0])
        for _ in range(7):
            seeds.append(int(np.argmax(dmin)))
            dmin = np.minimum(dmin, solver([seeds[-1]]))
        keep = np.ones(mesh.n_vertices, bool)
        for s in seeds:
            keep &= solver([s]) > 0.06 * np.sqrt(area)
    return submesh(mesh, keep)


def run_pair(name, part, full, truths, regions, samples, methods, sym=None):
    rng = np.random.default_rng(0)
    x = np.sort(rng.choice(part.n_vertices, min(samples, part.n_vertices), replace=False))
    errors = Errors(full)
    row = {"pair": name, "part_vertices": part.n_vertices, "full_vertices": full.n_vertices,
           "true_area_ratio": part.area / full.area}
    maps = {}
    for method in methods:
        t0 = time.perf_counter()
        if method in ("partial", "pfm"):
            res = match_partial(part, full, init="landmarks" if method == "partial" else "pfm")
            maps[method] = res.pointmap.indices
            prefix = "" if method == "partial" else "pfm_"
            row[prefix + "region_iou"] = max(region_iou(res.region, r) for r in regions)
            row[prefix + "region_area_ratio"] = res.info["region_area"]
            row[prefix + "init"] = res.info["init"]
            if method == "partial":
                row["estimated_area_ratio"] = res.area_ratio
                row["rank"] = res.rank
                row["landmarks"] = res.info.get("landmarks", 0)
        elif method == "full":
            s = 1 / np.sqrt(full.area)
            bases = [sg.eigenbasis(sg.cotan_laplacian(sg.Mesh(m.vertices * s, m.faces)), 100)
                     for m in (part, full)]
            maps[method] = match(bases[0], bases[1], method="zoomout", k=100).pointmap.indices
        else:
            maps[method] = run_pyfm(part, full)[0]
        row[f"{method}_seconds"] = time.perf_counter() - t0
    for method, pm in maps.items():
        errs = [errors(t[x], pm[x]) for t in truths]
        if sym is not None:
            errs.append(errors(sym[truths[0][x]], pm[x]))
            row[f"{method}_error_up_to_symmetry"] = float(np.minimum(errs[0], errs[1]).mean())
        row[f"{method}_error_truth"] = float(errs[0].mean())
        row[f"{method}_error"] = float(min(e.mean() for e in errs[:len(truths)]))
    return row


COLUMNS = {"partial": "partial (landmarks)", "pfm": "partial (PFM init)",
           "full": "full pipeline", "pyfm": "pyFM defaults"}


def table(rows) -> str:
    methods = [m for m in COLUMNS if any(f"{m}_error" in r for r in rows)]

    def cell(r, key, fmt):
        return format(r[key], fmt) if key in r else "–"

    head = ("| pair (part → full) | part / full vertices | area ratio | "
            + " | ".join(f"{COLUMNS[m]}: error" for m in methods)
            + " | region IoU | " + " | ".join(f"{m} s" for m in methods) + " |\n"
            + "|---|---:|---:|" + "---:|" * (2 * len(methods) + 1) + "\n")
    lines = [f"| {r['pair']} | {r['part_vertices']} / {r['full_vertices']} | "
             f"{r['true_area_ratio']:.2f} | "
             + " | ".join(cell(r, f"{m}_error", ".3f") for m in methods)
             + f" | {cell(r, 'region_iou', '.2f')} | "
             + " | ".join(cell(r, f"{m}_seconds", ".1f") for m in methods) + " |"
             for r in rows]
    for group in ("shrec", "faust"):
        sub = [r for r in rows if r["pair"].startswith(group)]
        if not sub:
            continue

        def mean(key, fmt):
            vals = [r[key] for r in sub if key in r]
            return format(np.mean(vals), fmt) if vals else "–"
        lines.append(f"| **mean, {group.upper()} ({len(sub)} pairs)** | | | "
                     + " | ".join(f"**{mean(f'{m}_error', '.3f')}**" for m in methods)
                     + f" | {mean('region_iou', '.2f')} | "
                     + " | ".join(mean(f"{m}_seconds", ".1f") for m in methods) + " |")
    return head + "\n".join(lines) + "\n"


def reuse_columns(rows, path, methods) -> dict:
    """Copy into ``rows`` the keys of the methods not in ``methods`` (``pfm_…``, ``pyfm_…``,
    ``full_…``) from the rows of the same pairs in the results file ``path``; returns
    ``{"file": path, "methods": [...], "pairs": n}`` for the JSON."""
    old = {r["pair"]: r for r in json.loads(Path(path).read_text())["rows"]}
    others = [m for m in COLUMNS if m not in methods and m != "partial"]
    pairs = 0
    for row in rows:
        source = old.get(row["pair"], {})
        copied = {k: v for k, v in source.items() if any(k.startswith(m + "_") for m in others)}
        row.update(copied)
        pairs += bool(copied)
    return {"file": str(path), "methods": others, "pairs": pairs}


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--samples", type=int, default=500)
    ap.add_argument("--quick", action="store_true", help="two SHREC and two FAUST pairs")
    ap.add_argument("--only", help="comma-separated substrings of the pair names to run")
    ap.add_argument("--methods", default="partial,pfm,full,pyfm",
                    help="comma-separated subset of " + ",".join(COLUMNS))
    ap.add_argument("--out", default=str(Path(__file__).parent / "partial_results.json"))
    ap.add_argument("--docs", help="rewrite the table between the markers of this file")
    ap.add_argument("--reuse", help="results JSON to copy the methods not run from")
    ap.add_argument("--from", dest="source", help="results JSON to tabulate; runs nothing")
    args = ap.parse_args()
    if args.source:
        text = table(json.loads(Path(args.source).read_text())["rows"])
        print(text)
        if args.docs:
            write_docs(args.docs, text)
        return
    shrec = SHREC[::5] if args.quick else SHREC
    faust = FAUST[:2] if args.quick else FAUST
    methods = args.methods.split(",")
    if not set(methods) <= set(COLUMNS):
        ap.error(f"--methods must be a subset of {','.join(COLUMNS)}")
    rows = []

    def wanted(name):
        return not args.only or any(part in name for part in args.only.split(","))

    for kind, cls, i in shrec:
        name = f"shrec {kind}_{cls}_{i}"
        if not wanted(name):
            continue
        rows.append(run_pair(name, *shrec_pair(kind, cls, i), args.samples, methods))
        print(json.dumps(rows[-1]), flush=True)
    meshes = {j: read_mesh(DATA / "faust" / f"tr_reg_{j:03d}.off") for j in (0, 17, 24)}
    sym, _ = symmetry_map(meshes[0])
    for kind, a, b in faust:
        name = f"faust {kind} {a:03d}→{b:03d}"
        if not wanted(name):
            continue
        # FAUST subjects differ in area (1.77–1.98): the source is scaled to the target's
        # area first, so that the part's area ratio is the fraction of the body it keeps
        source = sg.Mesh(meshes[a].vertices * np.sqrt(meshes[b].area / meshes[a].area),
                         meshes[a].faces)
        part, kept = faust_cut(kind, source)
        truth = kept                                   # identity: part vertex ↦ its index
        region = np.zeros(meshes[b].n_vertices, bool)
        region[kept] = True
        rows.append(run_pair(name, part, meshes[b], [truth], [region], args.samples,
                              methods, sym))
        print(json.dumps(rows[-1]), flush=True)
    reused = reuse_columns(rows, args.reuse, methods) if args.reuse else {}
    text = table(rows)
    print(text)
    Path(args.out).write_text(json.dumps({
        "rows": rows, "samples": args.samples, "machine": platform.processor() or platform.machine(),
        "note": "2 CPU cores shared with other jobs; one BLAS thread", "reused": reused},
        indent=1))
    if args.docs:
        write_docs(args.docs, text)


def write_docs(path, text):
    """Replace the table between the partial-benchmark markers of ``path`` by ``text``."""
    doc = Path(path).read_text()
    a, b = doc.index(START) + len(START), doc.index(END)
    Path(path).write_text(doc[:a] + "\n" + text + doc[b:])


if __name__ == "__main__":
    main()
