"""Real-data matching benchmark: specgeo's default ``match`` vs pyFM with pyFM's own defaults,
in one process.

    python benchmarks/matching.py [--samples 300] [--only NAME,...] [--out matching_results.json]
                                  [--docs docs/correspondence.md]

Pairs (``PAIRS`` whole shapes, ``PARTIAL_PAIRS`` part → full; ground truth source → target
known for every one):

* FAUST registrations (``../shared/data/faust``, file index = 10·subject + pose, one template
  so the truth is the identity) within and across subjects, at native scale (≈ 1 m), scaled
  by 100 and by 0.01, and with the target remeshed (quadric decimation to 3 500 vertices, a
  manifold result — at 3 000 one non-manifold edge made heat geodesics negative, and
  registrations 36, 45 and 49 give a non-manifold edge at 3 500; the truth of a source
  vertex is the coarse vertex its target vertex collapsed into);
* TOSCA-like units: the SGA18 lion (``selfsymm/lion09``) → pyFM's ``lion-00`` (the same
  5 000-vertex connectivity, another pose; identity truth) scaled by 100 to area ≈ 5·10³;
  TOSCA wolf0 (area 2·10⁴) → a rigidly moved, renumbered copy (an exact isometry); TOSCA
  cat10 (10 008 vertices, open, area 1.9·10⁴) → a moved, renumbered copy at half the size
  with every 8th face split at its barycentre (identity truth on the shared vertices);
  homer (``selfsymm``, area 7·10³) → its QEM decimation to 3 500 vertices;
* a 15k-vertex pair: ``selfsymm/177`` (12 543 vertices) → a moved copy ×50 with every 8th
  face split (15 679 vertices);
* the generated tube figures (``specgeo.datasets.tube_poses``, identity truth);
* parts (SHREC'16 style): FAUST registrations with a geodesic ball around a hand cut off,
  the body above a horizontal plane cut off, eight geodesic holes punched (the cuts of
  ``benchmarks/partial_matching.py``), or only the body below its median height kept, each
  scaled to the target's area and matched to another registration (identity truth
  restricted to the part); two SHREC'16 partial shapes (TOSCA units) → their null shape with
  the shipped truth (the shipped symmetric truth gives the error up to symmetry).

Each loader returns ``(source mesh, target mesh, truth, mirrored truth S∘T* or None)``.

specgeo: what ``specgeo match SRC TGT`` does by default.  Whole shapes:
``eigenbasis(cotan_laplacian(m), 100)`` per shape, then ``match(bs, bt, method="zoomout",
source_mesh=…, target_mesh=…)`` with every default (unit-area bases, WKS fit with the
orientation term, the better of one-sided and bijective ZoomOut on 1 000 farthest-point
samples, k 20 → 100).  When SRC looks like a part of TGT (area ratio below 0.8 and a
boundary, :func:`~specgeo.correspondence.partial.is_partial_pair`, as the CLI decides):
``match_partial(part, full, 100)`` with its defaults.  pyFM: ``TriMesh(v, f).process(k=200,
intrinsic=False)``, ``FunctionalMapping(target, source)``, ``preprocess()``, ``fit()``,
``zoomout_refine()`` and ``get_p2p()``, all with pyFM's defaults (WKS, 100 descriptors,
K = 50, 10 ZoomOut iterations).  Seconds include the eigenbases for both.

Errors: mean normalized geodesic error (heat-method geodesics, ≈ 1 % accurate; exact ones
for the targets in ``EXACT_GEODESICS``) on
``--samples`` random source vertices; the error up to the target's left–right symmetry is
the pointwise minimum of the errors against T* and S∘T*.  S: for FAUST, the template's
mirror (x → −x, rigid ICP alignment of the mirror, nearest neighbours; residual ≈ one edge);
for the tubes, the z → −z mirror; for SHREC'16, the shipped symmetric truth; otherwise
specgeo's own orientation-reversing self-map
(:func:`specgeo.correspondence.symmetry.reflection_symmetry`).  Each record keeps the
1-minute load average after the pair (the machine is shared).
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

from specgeo.correspondence.partial import is_partial_pair, match_partial, submesh  # noqa: E402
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
    return ms, coarse, collapse, sym[collapse]


def decimated_copy(path: Path, vertices: int = 3500):
    """A shape at its native units → its QEM decimation (the truth of a vertex: the coarse
    vertex it collapsed into); symmetry: specgeo's own."""
    from specgeo.processing.simplification import qem_decimate

    ms = read_mesh(path)
    coarse, collapse = qem_decimate(ms, vertices)
    return ms, coarse, collapse, None


def lion():
    ms = scaled(read_mesh(DATA / "selfsymm" / "lion09.off"), 100.0)
    mt = scaled(read_mesh(DATA / "pyfm_cat_lion" / "lion-00.off"), 100.0)
    return ms, mt, np.arange(ms.n_vertices), None


def moved(m: Mesh, seed: int = 0, scale: float = 1.0):
    """``m`` rotated, scaled, translated and renumbered: (the copy, the source vertex of
    each copy vertex)."""
    rng = np.random.default_rng(seed)
    perm = rng.permutation(m.n_vertices)               # target vertex j = source vertex perm[j]
    q, _ = np.linalg.qr(rng.standard_normal((3, 3)))
    q *= np.sign(np.linalg.det(q))                     # a rotation, not a reflection
    return Mesh(scale * m.vertices[perm] @ q.T + 10.0, np.argsort(perm)[m.faces]), perm


def wolf_isometry():
    m = read_mesh(DATA / "tosca" / "wolf0.off")
    mt, perm = moved(m)
    return m, mt, np.argsort(perm), None


def split_faces(m: Mesh, every: int = 8) -> Mesh:
    """Every ``every``-th face split into three at its barycentre (a locally remeshed copy
    whose first ``n`` vertices are those of ``m``)."""
    F = m.faces
    pick = np.arange(0, len(F), every)
    centre = m.n_vertices + np.arange(len(pick))
    a, b, c = F[pick].T
    faces = np.vstack([np.delete(F, pick, axis=0),
                       np.c_[a, b, centre], np.c_[b, c, centre], np.c_[c, a, centre]])
    return Mesh(np.vstack([m.vertices, m.vertices[F[pick]].mean(axis=1)]), faces)


def split_moved_copy(path: Path, scale: float, every: int = 8):
    """A shape at its native units → a rigidly moved, renumbered copy in other units with
    every ``every``-th face split at its barycentre (identity truth on the shared vertices)."""
    ms = read_mesh(path)
    mt, perm = moved(split_faces(ms, every), seed=1, scale=scale)
    return ms, mt, np.argsort(perm)[:ms.n_vertices], None


def tubes():
    from specgeo.datasets import tube_poses

    ms, mt = tube_poses(2, count=24, seed=3)
    sym = cKDTree(mt.vertices).query(mt.vertices * [1.0, 1.0, -1.0])[1]
    return ms, mt, np.arange(ms.n_vertices), sym


def faust_part(kind: str, a: int, b: int):
    """A part of FAUST registration ``a`` (``kind`` of ``benchmarks/partial_matching.py``:
    a geodesic ball around a hand removed, the body above a plane removed, eight geodesic
    holes; or ``"half"``, the body below its median height) → registration ``b``; identity
    truth restricted to the part."""
    from partial_matching import faust_cut

    ms, mt = (read_mesh(FAUST / f"tr_reg_{i:03d}.off") for i in (a, b))
    ms = scaled(ms, np.sqrt(mt.area / ms.area))       # a part's area ratio = what it keeps
    if kind == "half":                                 # below the median height
        part, kept = submesh(ms, ms.vertices[:, 1] < np.median(ms.vertices[:, 1]))
    else:
        part, kept = faust_cut(kind, ms)
    return part, mt, kept, faust_symmetry()[kept]


def shrec_part(kind: str, cls: str, i: int):
    """A SHREC'16 partial shape (TOSCA units) → its null shape, with the shipped truth."""
    from partial_matching import shrec_pair

    part, full, truths, _ = shrec_pair(kind, cls, i)
    return part, full, truths[0], truths[1]       # the truth and its symmetric version


PAIRS = {
    "faust 10→13 (within)": lambda: faust(10, 13),
    "faust 21→24 (within)": lambda: faust(21, 24),
    "faust 40→47 (within)": lambda: faust(40, 47),
    "faust 00→10 (across)": lambda: faust(0, 10),
    "faust 13→21 (across)": lambda: faust(13, 21),
    "faust 21→49 (across)": lambda: faust(21, 49),
    "faust 36→45 (across)": lambda: faust(36, 45),
    "faust 24→36 (across)": lambda: faust(24, 36),
    "faust 10→13 ×100": lambda: faust(10, 13, 100.0),
    "faust 00→10 ×100": lambda: faust(0, 10, 100.0),
    "faust 13→21 ×0.01": lambda: faust(13, 21, 0.01),
    "faust 10→13 remeshed target": lambda: faust_remeshed(10, 13),
    "faust 49→21 remeshed target": lambda: faust_remeshed(49, 21),
    "lion09→lion-00 ×100 (TOSCA units)": lion,
    "wolf0 → moved copy (TOSCA units)": wolf_isometry,
    "cat10 → split, moved copy ×0.5 (TOSCA units)":
        lambda: split_moved_copy(DATA / "tosca" / "cat10.off", 0.5),
    "homer → decimated (native units)": lambda: decimated_copy(DATA / "selfsymm" / "homer.off"),
    "177 → split, moved copy ×50 (15.7k)":
        lambda: split_moved_copy(DATA / "selfsymm" / "177.off", 50.0),
    "tube poses 0→1": tubes,
}
#: part → full pairs (SHREC'16 style), matched by the default ``match`` of the CLI, which
#: switches to partial functional maps (:func:`specgeo.correspondence.partial.is_partial_pair`)
PARTIAL_PAIRS = {
    "faust part: ball cut 17→00": lambda: faust_part("ball", 17, 0),
    "faust part: plane cut 24→00": lambda: faust_part("plane", 24, 0),
    "faust part: 8 holes 24→00": lambda: faust_part("holes", 24, 0),
    "faust part: lower half (plane) 17→24": lambda: faust_part("half", 17, 24),
    "shrec16 cuts horse 1 (TOSCA units)": lambda: shrec_part("cuts", "horse", 1),
    "shrec16 holes michael 1 (TOSCA units)": lambda: shrec_part("holes", "michael", 1),
}
#: targets measured with exact (MMP) geodesics: on the decimated FAUST mesh, with its thin
#: triangles, heat-method distances from some sources go negative (down to −0.95 of √area)
EXACT_GEODESICS = {"faust 10→13 remeshed target", "faust 49→21 remeshed target",
                   "homer → decimated (native units)"}


def run_specgeo(ms, mt):
    """The default ``specgeo match SRC TGT``: whole shapes by
    :func:`~specgeo.correspondence.pipeline.match` on k = 100 eigenbases, or, when SRC is a
    part of TGT (:func:`~specgeo.correspondence.partial.is_partial_pair`, as the CLI
    decides), :func:`~specgeo.correspondence.partial.match_partial` with its defaults."""
    t0 = time.perf_counter()
    if is_partial_pair(ms, mt):
        r = match_partial(ms, mt, 100)
        return r.pointmap.indices, time.perf_counter() - t0, {"partial": True, **r.info}
    bs, bt = (eigenbasis(cotan_laplacian(m), 100) for m in (ms, mt))
    r = match(bs, bt, method="zoomout", source_mesh=ms, target_mesh=mt)
    return r.pointmap.indices, time.perf_counter() - t0, {"partial": False, **r.info}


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


def errors(rows, truth, mirror, pred, x):
    """Errors against T* and, pointwise, the smaller of those against T* and S∘T*."""
    e = rows.errors(truth[x], pred[x])
    return e, np.minimum(e, rows.errors(mirror[x], pred[x]))


def summary(records) -> dict:
    """Mean errors and total seconds over all pairs, the whole-shape pairs and the part →
    full pairs (``PARTIAL_PAIRS``, whichever path the default took)."""
    groups = {"all": records, "whole": [r for r in records if not r["part"]],
              "partial": [r for r in records if r["part"]]}
    out = {}
    for name, rs in groups.items():
        if not rs:
            continue
        out[name] = {"pairs": len(rs), **{lib: {
            "error": float(np.mean([r[lib]["error"] for r in rs])),
            "error_sym": float(np.mean([r[lib]["error_sym"] for r in rs])),
            "seconds": float(sum(r[lib]["seconds"] for r in rs))} for lib in ("specgeo", "pyfm")}}
        out[name]["time_ratio"] = out[name]["specgeo"]["seconds"] / out[name]["pyfm"]["seconds"]
    return out


def table(records) -> str:
    lines = ["| pair | vertices | specgeo path | specgeo error | up to symmetry | s | "
             "pyFM error | up to symmetry | s |", "|---|---|---|---|---|---|---|---|---|"]
    for r in records:
        lines.append(f"| {r['pair']} | {r['n_source']}→{r['n_target']} | "
                     f"{'partial' if r['partial'] else 'whole'} | "
                     f"{r['specgeo']['error']:.4f} | {r['specgeo']['error_sym']:.4f} | "
                     f"{r['specgeo']['seconds']:.1f} | {r['pyfm']['error']:.4f} | "
                     f"{r['pyfm']['error_sym']:.4f} | {r['pyfm']['seconds']:.1f} |")
    labels = {"whole": "whole shapes", "partial": "parts", "all": "all"}
    for name, g in summary(records).items():
        lines.append(f"| **mean / total, {labels[name]} ({g['pairs']} pairs)** | | | "
                     f"**{g['specgeo']['error']:.4f}** | {g['specgeo']['error_sym']:.4f} | "
                     f"{g['specgeo']['seconds']:.0f} | **{g['pyfm']['error']:.4f}** | "
                     f"{g['pyfm']['error_sym']:.4f} | {g['pyfm']['seconds']:.0f} |")
    worse = [r["pair"] for r in records if r["specgeo"]["error"] > r["pyfm"]["error"] + 1e-4]
    ratios = ", ".join(f"{labels[n]} {g['time_ratio']:.2f}" for n, g in summary(records).items())
    lines += ["", f"Time ratio specgeo / pyFM: {ratios}. "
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
        ms, mt, truth, mirror = load()
        truth = np.asarray(truth)
        if mirror is None:
            mirror = reflection_symmetry(mt, eigenbasis(cotan_laplacian(mt), 100)).indices[truth]
        x = np.sort(np.random.default_rng(0).choice(ms.n_vertices, min(args.samples,
                                                                         ms.n_vertices),
                                                    replace=False))
        rows = _GeodesicRows(mt, "exact" if name in EXACT_GEODESICS else "heat")
        rec = {"pair": name, "n_source": ms.n_vertices, "n_target": mt.n_vertices}
        pred, secs, info = run_specgeo(ms, mt)
        e, es = errors(rows, truth, np.asarray(mirror), pred, x)
        rec["part"], rec["partial"] = name in PARTIAL_PAIRS, info["partial"]
        rec["specgeo"] = {"error": float(e.mean()), "error_sym": float(es.mean()),
                          "seconds": secs, "refine_energies": info.get("refine_energies")}
        pred, secs = run_pyfm(ms, mt)
        e, es = errors(rows, truth, np.asarray(mirror), pred, x)
        rec["pyfm"] = {"error": float(e.mean()), "error_sym": float(es.mean()), "seconds": secs}
        rec["load_average"] = os.getloadavg()[0]
        records.append(rec)
        print(f"{name}: specgeo {rec['specgeo']['error']:.4f} ({rec['specgeo']['error_sym']:.4f}) "
              f"{rec['specgeo']['seconds']:.1f} s | pyFM {rec['pyfm']['error']:.4f} "
              f"({rec['pyfm']['error_sym']:.4f}) {rec['pyfm']['seconds']:.1f} s "
              f"[load {rec['load_average']:.1f}]", flush=True)
    md = (f"{len(records)} pairs, {args.samples} sampled source vertices, heat-method "
          "geodesics (exact for the decimated targets); seconds per pair include both "
          "eigenbases.\n\n" + table(records))
    print("\n" + md)
    args.out.write_text(json.dumps({"samples": args.samples, "records": records,
                                    "summary": summary(records),
                                    "machine": platform.platform(), "markdown": md}, indent=1))
    if args.docs is not None:
        text = args.docs.read_text()
        head, rest = text.split(START)
        _, tail = rest.split(END)
        args.docs.write_text(f"{head}{START}\n{md}\n{END}{tail}")


if __name__ == "__main__":
    main()
