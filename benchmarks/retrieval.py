"""Retrieval benchmarks (docs/retrieval.md).

    python benchmarks/retrieval.py speed   [--size small|large] [--k 50]
    python benchmarks/retrieval.py quality [--size small|large]
    python benchmarks/retrieval.py real    [--data ../shared/data]

``speed``: shapes per minute, serial and on a local Dask cluster of 1 and 2 workers, against
LaPy's ``compute_shapedna`` run serially on the same meshes.  Each specgeo run builds a fresh
index (read, repair, cotangent/FEM operator, k eigenpairs, atomic write of the shape file,
ShapeDNA); the Dask runs include starting the cluster.  LaPy runs ``TriaMesh`` +
``compute_shapedna(k)`` (LU, its default, and CHOLMOD).

``quality``: mAP and NN of every method per robustness category on the generated collection
(CSV per method and precision–recall plots in docs/retrieval/).

``real``: FAUST (labels: subjects), camel frames, TOSCA / pyFM cats, lions and the wolf from
the shared data folder: statistics, distance matrices and precision–recall plots.
"""

from __future__ import annotations

import argparse
import json
import platform
import tempfile
import time
from pathlib import Path

from specgeo.datasets.collection import write_collection
from specgeo.mesh import read_mesh
from specgeo.retrieval import build_index


def _specgeo(folder, k, workers):
    with tempfile.TemporaryDirectory() as out:
        t0 = time.perf_counter()
        idx = build_index(folder, out, method="shapedna", workers=workers, k=k)
        return time.perf_counter() - t0, len(idx.names)


def _lapy(meshes, k, cholmod):
    from lapy import TriaMesh
    from lapy.shapedna import compute_shapedna

    t0 = time.perf_counter()
    for m in meshes:
        compute_shapedna(TriaMesh(m.vertices, m.faces), k=k, use_cholmod=cholmod)
    return time.perf_counter() - t0, len(meshes)


VARIANTS = {"ShapeDNA": ("shapedna", None), "GPS D2": ("gps", None),
            "BoW SI-HKS": ("bow", None), "BoW HKS": ("bow", {"descriptor": "hks"}),
            "SS-BoW SI-HKS": ("bow", {"spatial": True, "size": 16}),
            "BoW SI-HKS 64-bit codes": ("bow", {"bits": 64}), "BoFG SI-HKS": ("bofg", None)}
DOCS = Path(__file__).resolve().parents[1] / "docs" / "retrieval"


def _evaluate(idx, labels, categories, tag):
    from specgeo.retrieval.evaluation import (by_category, evaluate, plot_distance_matrix,
                                              plot_precision_recall, write_csv)

    DOCS.mkdir(parents=True, exist_ok=True)
    lab = idx.labels(labels)
    table, curves = {}, {}
    for name, (method, params) in VARIANTS.items():
        t0 = time.perf_counter()
        D = idx.distance_matrix(method, params)
        res = by_category(D, lab, categories) if categories else {"all": evaluate(D, lab)}
        slug = name.lower().replace(" ", "-")
        write_csv(DOCS / f"{tag}-{slug}.csv", res)
        table[name] = {c: dict(map=round(r["map"], 3), nn=round(r["nn"], 3),
                               ft=round(r["first_tier"], 3), st=round(r["second_tier"], 3),
                               dcg=round(r["dcg"], 3)) for c, r in res.items()}
        curves[name] = res["all"]
        print(f"{name:26s} {time.perf_counter() - t0:6.1f} s  " + "  ".join(
            f"{c}: {v['map']:.2f}/{v['nn']:.2f}" for c, v in table[name].items()), flush=True)
        if name in ("ShapeDNA", "BoW SI-HKS"):
            plot_distance_matrix(D, lab, DOCS / f"{tag}-{slug}-distances.png",
                                 title=f"{name} distances ({tag})")
    plot_precision_recall(curves, DOCS / f"{tag}-precision-recall.png",
                          title=f"precision-recall ({tag})")
    return table


def quality(a):
    from specgeo.retrieval.labels import labels_for

    with tempfile.TemporaryDirectory() as folder, tempfile.TemporaryDirectory() as out:
        write_collection(folder, a.size)
        t0 = time.perf_counter()
        idx = build_index(folder, out, method="shapedna", k=100)
        print(f"indexed {len(idx.names)} shapes in {time.perf_counter() - t0:.1f} s")
        csv_path = Path(folder) / "labels.csv"
        table = _evaluate(idx, csv_path, labels_for(idx.names, csv_path, field="category"),
                          f"generated-{a.size}")
    Path(f"benchmarks/retrieval_quality_{a.size}.json").write_text(json.dumps(table, indent=1))


def real(a):
    data = Path(a.data)
    files = (sorted((data / "faust").glob("tr_reg_*.off"))
             + sorted((data / "camel_gallop").glob("*.off"))
             + [data / "tosca" / "cat10.off", data / "tosca" / "wolf0.off",
                data / "pyfm_cat_lion" / "cat-00.off", data / "pyfm_cat_lion" / "lion-00.off",
                data / "selfsymm" / "lion09.off"])
    label = {"cat10": "cat", "cat-00": "cat", "wolf0": "wolf", "lion-00": "lion",
             "lion09": "lion"}
    with tempfile.TemporaryDirectory() as tmp, tempfile.TemporaryDirectory() as out:
        lst, lab = Path(tmp) / "list.txt", Path(tmp) / "labels.csv"
        lst.write_text("\n".join(str(f) for f in files) + "\n")
        def cls(stem):  # FAUST tr_reg_0XY: subject X
            return label.get(stem) or ("camel" if "camel" in stem else f"faust-subject-{stem[-2]}")
        lab.write_text("file,label\n" + "".join(f"{f.stem},{cls(f.stem)}\n" for f in files))
        t0 = time.perf_counter()
        idx = build_index(lst, out, method="shapedna", k=100)
        print(f"indexed {len(idx.names)} shapes in {time.perf_counter() - t0:.1f} s; "
              f"failed: {idx.failed}")
        table = _evaluate(idx, lab, None, "real")
    Path("benchmarks/retrieval_quality_real.json").write_text(json.dumps(table, indent=1))


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("mode", choices=("speed", "quality", "real"))
    ap.add_argument("--size", default="small", choices=("small", "large"))
    ap.add_argument("--k", type=int, default=50)
    ap.add_argument("--data", default=str(Path(__file__).resolve().parents[2] / "shared" / "data"))
    ap.add_argument("--out", default="benchmarks/retrieval_results.json")
    a = ap.parse_args()
    if a.mode != "speed":
        return (quality if a.mode == "quality" else real)(a)
    with tempfile.TemporaryDirectory() as folder:
        items = write_collection(folder, a.size)
        meshes = [read_mesh(p) for p in sorted(Path(folder).glob("*.off"))]
        nv = [m.n_vertices for m in meshes]
        rows = {}
        for name, run in (("specgeo serial", lambda: _specgeo(folder, a.k, None)),
                          ("specgeo dask 1 worker", lambda: _specgeo(folder, a.k, 1)),
                          ("specgeo dask 2 workers", lambda: _specgeo(folder, a.k, 2)),
                          ("lapy compute_shapedna (LU)", lambda: _lapy(meshes, a.k, False)),
                          ("lapy compute_shapedna (CHOLMOD)", lambda: _lapy(meshes, a.k, True))):
            sec, n = run()
            rows[name] = dict(seconds=round(sec, 2), shapes=n, per_minute=round(60 * n / sec, 1))
            print(f"{name:34s} {n:4d} shapes {sec:7.2f} s {60 * n / sec:8.1f} shapes/min",
                  flush=True)
    result = dict(size=a.size, k=a.k, shapes=len(items), vertices=[min(nv), max(nv)],
                  machine=f"{platform.processor() or platform.machine()}, "
                          f"{__import__('os').cpu_count()} cores (shared)", runs=rows)
    Path(a.out).write_text(json.dumps(result, indent=1))


if __name__ == "__main__":
    main()
