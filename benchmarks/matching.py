"""Real-data matching benchmark: specgeo's default ``match`` vs pyFM with pyFM's own defaults,
in one process.

    python benchmarks/matching.py [--samples 300] [--only NAME,...] [--out matching_results.json]
                                  [--docs docs/correspondence.md]

Pairs (``PAIRS``; ground truth source → target known for every one):

* FAUST registrations (``../shared/data/faust``, file index = 10·subject + pose, one template
  so the truth is the identity) within and across subjects, at native scale (≈ 1 m), scaled
  by 100 and by 0.01, and with the target remeshed (quadric decimation to 3 500 vertices, a
  manifold result — at 3 000 one non-manifold edge made heat geodesics negative; the
  truth of a source vertex is the coarse vertex its target vertex collapsed into);
* TOSCA-like units: the SGA18 lion (``selfsymm/lion09``) → pyFM's ``lion-00`` (the same
  5 000-vertex connectivity, another pose; identity truth) scaled by 100 to area ≈ 5·10³,
  and TOSCA wolf0 (area 2·10⁴) → a rigidly moved, renumbered copy (an exact isometry);
* the generated tube figures (``specgeo.datasets.tube_poses``, identity truth).

``PARTIAL_PAIRS`` is the hook for part → full pairs (SHREC'16 style); each entry is a loader
returning ``(source mesh, target mesh, truth indices, target symmetry or None)`` like the
others, and the runner takes it as it is.

specgeo: ``eigenbasis(cotan_laplacian(m), 100)`` per shape, then
``match(bs, bt, method="zoomout", source_mesh=…, target_mesh=…)`` with every default (unit-area
bases, WKS fit with the orientation term, the better of one-sided and bijective ZoomOut on
1 000 farthest-point samples, k 20 → 100).  pyFM: ``TriMesh(v, f).process(k=200,
intrinsic=False)``, ``FunctionalMapping(target, source)``, ``preprocess()``, ``fit()``,
``zoomout_refine()`` and ``get_p2p()``, all with pyFM's defaults (WKS, 100 descriptors,
K = 50, 10 ZoomOut iterations).  Seconds include the eigenbases for both.

Errors: mean normalized geodesic error (heat-method geodesics, ≈ 1 % accurate; exact ones
for the targets in ``EXACT_GEODESICS``) on
``--samples`` random source vertices; the error up to the target's left–right symmetry is
the pointwise minimum of the errors against T* and S∘T*.  S: for FAUST, the template's
mirror (x → −x, rigid ICP alignment of the mirror, nearest neighbours; residual ≈ one edge);
for the tubes, the z → −z mirror; otherwise specgeo's own orientation-reversing self-map
(:func:`specgeo.correspondence.symmetry.reflection_symmetry`).
"""

from __future__ import annotations

import os

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse  # noqa: E402
import json  # noqa: E402
import platform  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

import numpy as np  # noqa: E402
from scipy.spatial import cKDTree  # noqa: E402

from specgeo.correspondence.pipeline import match  # noqa: E402
from specgeo.correspondence.study import _GeodesicRows  # noqa: E402
from specgeo.correspondence.symmetry import reflection_symmetry  # noqa: E402
from specgeo.mesh import Mesh, read_mesh  # noqa: E402
from specgeo.operators import cotan_laplacian  # noqa: E402
from specgeo.spectrum import eigenbasis  # noqa: E402

DATA = Path(__file__).resolve().parents[2] / "shared" / "data"
FAUST = DATA / "faust"
START, END = "<!-- matching-benchmark:start -->", "<!-- matching-benchmark:end -->"


def symmetry_map(mesh, rounds: int = 20) -> tuple[np.ndarray, float]:
    """Left–right symmetry of the FAUST template (module docstring): (map, mean residual)."""
    v = mesh.vertices
    tree = cKDTree(v)
    w = v * np.array([-1.0, 1.0, 1.0])
    for _ in range(rounds):
        _, s = tree.query(w)
        a, b = w - w.mean(axis=0), v[s] - v[s].mean(axis=0)
        U, _, Vt = np.linalg.svd(a.T @ b)
        if np.linalg.det(U @ Vt) < 0:
            U[:, -1] *= -1
        w = a @ (U @ Vt) + v[s].mean(axis=0)
    d, s = tree.query(w)
    return s, float(d.mean())


_FAUST_SYM = {}


def faust_symmetry():
    if not _FAUST_SYM:
        _FAUST_SYM["map"] = symmetry_map(read_mesh(FAUST / "tr_reg_000.off"))[0]
    return _FAUST_SYM["map"]


def scaled(m: Mesh, s: float) -> Mesh:
    return Mesh(s * m.vertices, m.faces)


def faust(a: int, b: int, scale: float = 1.0):
    ms, mt = (scaled(read_mesh(FAUST / f"tr_reg_{i:03d}.off"), scale) for i in (a, b))
    return ms, mt, np.arange(ms.n_vertices), faust_symmetry()


def faust_remeshed(a: int, b: int, vertices: int = 3500):
    from specgeo.processing.simplification import qem_decimate

    ms, fine = (read_mesh(FAUST / f"tr_reg_{i:03d}.off") for i in (a, b))
    coarse, collapse = qem_decimate(fine, vertices)
    # the template's symmetry carried to the coarse mesh through the nearest fine vertices
    near_fine = cKDTree(fine.vertices).query(coarse.vertices)[1]
    sym = collapse[faust_symmetry()[near_fine]]
    return ms, coarse, collapse, sym


def lion():
    ms = scaled(read_mesh(DATA / "selfsymm" / "lion09.off"), 100.0)
    mt = scaled(read_mesh(DATA / "pyfm_cat_lion" / "lion-00.off"), 100.0)
    return ms, mt, np.arange(ms.n_vertices), None


def wolf_isometry():
    m = read_mesh(DATA / "tosca" / "wolf0.off")
    rng = np.random.default_rng(0)
    perm = rng.permutation(m.n_vertices)               # target vertex j = source vertex perm[j]
    q, _ = np.linalg.qr(rng.standard_normal((3, 3)))
    q *= np.sign(np.linalg.det(q))                     # a rotation, not a reflection
    mt = Mesh(m.vertices[perm] @ q.T + 10.0, np.argsort(perm)[m.faces])
    return m, mt, np.argsort(perm), None


def tubes():
    from specgeo.datasets import tube_poses

    ms, mt = tube_poses(2, count=24, seed=3)
    sym = cKDTree(mt.vertices).query(mt.vertices * [1.0, 1.0, -1.0])[1]
    return ms, mt, np.arange(ms.n_vertices), sym


PAIRS = {
    "faust 10→13 (within)": lambda: faust(10, 13),
    "faust 21→24 (within)": lambda: faust(21, 24),
    "faust 00→10 (across)": lambda: faust(0, 10),
    "faust 13→21 (across)": lambda: faust(13, 21),
    "faust 21→49 (across)": lambda: faust(21, 49),
    "faust 36→45 (across)": lambda: faust(36, 45),
    "faust 10→13 ×100": lambda: faust(10, 13, 100.0),
    "faust 00→10 ×100": lambda: faust(0, 10, 100.0),
    "faust 13→21 ×0.01": lambda: faust(13, 21, 0.01),
    "faust 10→13 remeshed target": lambda: faust_remeshed(10, 13),
    "lion09→lion-00 ×100 (TOSCA units)": lion,
    "wolf0 → moved copy (TOSCA units)": wolf_isometry,
    "tube poses 0→1": tubes,
}
#: part → full pairs, added by the partial-matching benchmark (same loader contract)
PARTIAL_PAIRS: dict = {}
#: targets measured with exact (MMP) geodesics: on the decimated FAUST mesh, with its thin
#: triangles, heat-method distances from some sources go negative (down to −0.95 of √area)
EXACT_GEODESICS = {"faust 10→13 remeshed target"}


def run_specgeo(ms, mt):
    t0 = time.perf_counter()
    bs, bt = (eigenbasis(cotan_laplacian(m), 100) for m in (ms, mt))
    r = match(bs, bt, method="zoomout", source_mesh=ms, target_mesh=mt)
    return r.pointmap.indices, time.perf_counter() - t0, r.info


def run_pyfm(ms, mt):
    from pyFM.functional import FunctionalMapping
    from pyFM.mesh import TriMesh

    t0 = time.perf_counter()
    tm_s, tm_t = (TriMesh(m.vertices, m.faces).process(k=200, intrinsic=False)
                  for m in (ms, mt))
    model = FunctionalMapping(tm_t, tm_s)            # mesh1 = target, mesh2 = source
    model.preprocess()
    model.fit()
    FM = model.zoomout_refine()
    p2p = model.get_p2p(FM=FM)                       # source (mesh2) → target (mesh1)
    return np.asarray(p2p), time.perf_counter() - t0


def errors(rows, truth, sym, pred, x):
    t, p = truth[x], pred[x]
    e = rows.errors(t, p)
    if sym is None:
        return e, e
    return e, np.minimum(e, rows.errors(sym[t], p))


def table(records) -> str:
    lines = ["| pair | vertices | specgeo error | up to symmetry | s | pyFM error | "
             "up to symmetry | s |", "|---|---|---|---|---|---|---|---|"]
    for r in records:
        lines.append(f"| {r['pair']} | {r['n_source']}→{r['n_target']} | "
                     f"{r['specgeo']['error']:.4f} | {r['specgeo']['error_sym']:.4f} | "
                     f"{r['specgeo']['seconds']:.1f} | {r['pyfm']['error']:.4f} | "
                     f"{r['pyfm']['error_sym']:.4f} | {r['pyfm']['seconds']:.1f} |")
    mean = {lib: {f: float(np.mean([r[lib][f] for r in records])) for f in
                  ("error", "error_sym")} for lib in ("specgeo", "pyfm")}
    total = {lib: float(sum(r[lib]["seconds"] for r in records)) for lib in ("specgeo", "pyfm")}
    worse = [r["pair"] for r in records if r["specgeo"]["error"] > r["pyfm"]["error"] + 1e-4]
    lines.append(f"| **mean / total** | | **{mean['specgeo']['error']:.4f}** | "
                 f"{mean['specgeo']['error_sym']:.4f} | {total['specgeo']:.0f} | "
                 f"**{mean['pyfm']['error']:.4f}** | {mean['pyfm']['error_sym']:.4f} | "
                 f"{total['pyfm']:.0f} |")
    lines += ["", f"Time ratio specgeo / pyFM: {total['specgeo'] / total['pyfm']:.2f}. "
              f"Pairs where specgeo is worse than pyFM: {', '.join(worse) or 'none'}."]
    return "\n".join(lines)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--samples", type=int, default=300)
    ap.add_argument("--only", default=None, help="comma-separated pair names (substrings)")
    ap.add_argument("--out", type=Path, default=Path(__file__).with_name("matching_results.json"))
    ap.add_argument("--docs", type=Path, default=None,
                    help="markdown file whose benchmark section (between the markers) is rewritten")
    args = ap.parse_args()
    pairs = {**PAIRS, **PARTIAL_PAIRS}
    if args.only:
        keys = [k.strip() for k in args.only.split(",")]
        pairs = {n: f for n, f in pairs.items() if any(k in n for k in keys)}
    records = []
    for name, load in pairs.items():
        ms, mt, truth, sym = load()
        truth = np.asarray(truth)
        if sym is None:
            sym = reflection_symmetry(mt, eigenbasis(cotan_laplacian(mt), 100)).indices
        x = np.sort(np.random.default_rng(0).choice(ms.n_vertices, min(args.samples,
                                                                         ms.n_vertices),
                                                    replace=False))
        rows = _GeodesicRows(mt, "exact" if name in EXACT_GEODESICS else "heat")
        rec = {"pair": name, "n_source": ms.n_vertices, "n_target": mt.n_vertices}
        pred, secs, info = run_specgeo(ms, mt)
        e, es = errors(rows, truth, sym, pred, x)
        rec["specgeo"] = {"error": float(e.mean()), "error_sym": float(es.mean()),
                          "seconds": secs, "refine_energies": info.get("refine_energies")}
        pred, secs = run_pyfm(ms, mt)
        e, es = errors(rows, truth, sym, pred, x)
        rec["pyfm"] = {"error": float(e.mean()), "error_sym": float(es.mean()), "seconds": secs}
        records.append(rec)
        print(f"{name}: specgeo {rec['specgeo']['error']:.4f} ({rec['specgeo']['error_sym']:.4f}) "
              f"{rec['specgeo']['seconds']:.1f} s | pyFM {rec['pyfm']['error']:.4f} "
              f"({rec['pyfm']['error_sym']:.4f}) {rec['pyfm']['seconds']:.1f} s", flush=True)
    md = (f"{len(records)} pairs, {args.samples} sampled source vertices, heat-method "
          "geodesics (exact for the remeshed target); seconds per pair include both "
          "eigenbases.\n\n" + table(records))
    print("\n" + md)
    args.out.write_text(json.dumps({"samples": args.samples, "records": records,
                                    "machine": platform.platform(), "markdown": md}, indent=1))
    if args.docs is not None:
        text = args.docs.read_text()
        head, rest = text.split(START)
        _, tail = rest.split(END)
        args.docs.write_text(f"{head}{START}\n{md}\n{END}{tail}")


if __name__ == "__main__":
    main()
