"""The eigenfunction-count study of [Study] on a generated class and on FAUST.

    python examples/eigenfunction_count_study.py [--faust DIR] [--shapes N] [--samples S]
                                                 [--n-eig NMAX] [--out FOLDER]

1. A generated near-isometric class: 5 poses of the tube figure
   (:func:`specgeo.datasets.tube_poses`, count = 24: 1 322 vertices, identity ground truth),
   written as OFF files to ``OUT/tubes/`` and studied up to the bases' cap (n − 2).
2. FAUST (``--faust``, default ``../shared/data/faust`` when present): the first ``--shapes``
   registrations of a fixed list mixing subjects and poses (tr_reg_000 subject 0 pose 0,
   tr_reg_010 s1 p0, tr_reg_017 s1 p7, tr_reg_024 s2 p4, tr_reg_031 s3 p1, tr_reg_046 s4 p6;
   file index = 10·subject + pose), linked into ``OUT/faust/``; identity ground truth (one
   template).

Each run writes CSV tables, study.json and the PNG plots of
:func:`specgeo.correspondence.study.run_study` into ``OUT/<name>/out``.  Runs single-threaded
BLAS (set before numpy loads) so that it shares a machine politely; eigenbases are cached in
``OUT/cache``.  Timings of the documented runs are in docs/correspondence.md.
"""

import os

os.environ.setdefault("OMP_NUM_THREADS", "1")
os.environ.setdefault("OPENBLAS_NUM_THREADS", "1")

import argparse  # noqa: E402
import time  # noqa: E402
from pathlib import Path  # noqa: E402

from specgeo.correspondence.study import run_study  # noqa: E402
from specgeo.datasets import tube_poses  # noqa: E402
from specgeo.mesh import write_mesh  # noqa: E402

FAUST = ("tr_reg_000", "tr_reg_010", "tr_reg_017", "tr_reg_024", "tr_reg_031", "tr_reg_046")
DEFAULT_FAUST = Path(__file__).resolve().parents[2] / "shared" / "data" / "faust"


def report(name: str, result: dict) -> None:
    grid = result["n_eig"]
    print(f"\n== {name}: {len(result['names'])} shapes, {result['samples']} samples, "
          f"{result['seconds']['total']:.0f} s "
          f"(bases {result['seconds']['bases']:.0f} s, "
          f"matching {result['seconds']['matching']:.0f} s)")
    for d, s in result["summary"].items():
        for key in ("hit_rate", "cmc"):
            vals = " ".join(f"{n}:{v:.2f}" for n, v in zip(grid, s[key]))
            print(f"{d.upper()} {key:8s} {vals}")
    print("files:", Path(result["files"]["summary.csv"]).parent)


T0 = time.perf_counter()


def progress(done, total, message, t0=T0):
    print(f"  [{done}/{total}] {message}  {time.perf_counter() - t0:.0f} s", flush=True)


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--faust", type=Path, default=DEFAULT_FAUST if DEFAULT_FAUST.is_dir() else None)
    ap.add_argument("--shapes", type=int, default=4, help="FAUST shapes (≤ 6)")
    ap.add_argument("--samples", type=int, default=300)
    ap.add_argument("--n-eig", type=int, default=1000)
    ap.add_argument("--out", type=Path, default=Path("study_results"))
    ap.add_argument("--skip-tubes", action="store_true")
    args = ap.parse_args()
    cache = args.out / "cache"

    if not args.skip_tubes:
        tubes = args.out / "tubes"
        tubes.mkdir(parents=True, exist_ok=True)
        for i, m in enumerate(tube_poses(5, count=24, seed=0)):
            write_mesh(tubes / f"tube_pose{i}.off", m)
        report("tube figures", run_study(tubes, tubes / "out", k=args.n_eig,
                                         samples=args.samples, progress=progress, cache=cache))
    if args.faust is not None:
        faust = args.out / "faust"
        faust.mkdir(parents=True, exist_ok=True)
        for name in FAUST[:args.shapes]:
            link = faust / f"{name}.off"
            if not link.exists():
                link.symlink_to((args.faust / f"{name}.off").resolve())
        report("FAUST", run_study(faust, faust / "out", k=args.n_eig, samples=args.samples,
                                  progress=progress, cache=cache))


if __name__ == "__main__":
    main()
