"""One-to-all heat-method geodesics: specgeo vs potpourri3d, with exact references.

Methods, all with the heat time t = h² (h the mean edge length; potpourri3d's ``t_coef=1``):

* ``specgeo``       :class:`specgeo.distances.HeatGeodesicSolver` at its defaults: the whole
                    method on the intrinsic Delaunay triangulation, lumped mass, boundary
                    "neumann", CHOLMOD through cvxopt (``backend="auto"``, one AMD ordering
                    for both factorizations)
* ``specgeo-cholespy`` the same with ``backend="cholespy"`` (CHOLMOD's default analysis:
                    slower to factorize, faster solves)
* ``specgeo-plain`` the same as ``specgeo`` with ``intrinsic=False`` (the input triangulation)
* ``pp3d``          ``potpourri3d.MeshHeatMethodDistanceSolver(V, F)`` at its defaults
                    (``use_robust=True``: intrinsic Delaunay, mollified)
* ``pp3d-plain``    the same with ``use_robust=False``

Meshes: icospheres (``--sizes``); with ``--data`` the shared meshes and hard copies of them
made here (``hard_copies``: an independent remesh at half the vertices by quadric
decimation, 30 % random edge flips of the embedding, Gaussian noise of 0.2 h along the
normals, a copy scaled by 1e4), and a ≥ 40k-vertex non-Delaunay mesh (the TOSCA cat
subdivided once and jittered); ``--large``: only the meshes of ≥ 40k vertices (icospheres 6
and up, the jittered cat).  Measured per mesh: precompute (constructor) and per-query time
(one source, distinct sources per run), medians of ``--repeats`` rounds, each round running
every method once, one after the other (interleaved, so that all see the same load of a
shared machine); the precompute also in process CPU time (``precompute_cpu_s``, which the
load inflates less; run with ``OPENBLAS_NUM_THREADS=1`` to keep it one core's time); peak
resident-memory increase of the constructor plus one query (kernel high-water mark VmHWM,
reset through /proc/self/clear_refs); mean relative error against exact polyhedral geodesics
(pygeodesic, meshes up to ``--exact-limit`` vertices), averaged over the first
``--error-sources`` sources, and, on icospheres, against great-circle distances.

With ``--others`` (accuracy only, written to ``geodesics_others.json``): every other mesh of
the shared data that exact geodesics accept (manifold, no pinch vertex), from vertex n/3 and
2n/3 and, on meshes with boundary, from two boundary vertices (the first and the middle one
of ``Mesh.boundary_vertices``; on holes_horse_shape_1 also vertex 10), for specgeo at its
defaults (``boundary="average"``), specgeo with ``boundary="neumann"`` and potpourri3d; then
the same for the hard copies of three open meshes (``OPEN_COPIES``).

    python benchmarks/geodesics.py --quick                       # icospheres 3-4 + FAUST
    python benchmarks/geodesics.py --sizes 6 --data              # docs/accuracy.md, geodesics
    python benchmarks/geodesics.py --sizes 6 --large --out benchmarks/geodesics_large.json
    python benchmarks/geodesics.py --others                      # the other shared meshes
"""

from __future__ import annotations

import argparse
import gc
import json
import platform
import time
from pathlib import Path

import numpy as np

from specgeo.datasets import icosphere
from specgeo.distances import ExactGeodesics, HeatGeodesicSolver, exact_geodesic
from specgeo.errors import MeshError
from specgeo.mesh import Mesh, read_mesh, repair

DATA = Path(__file__).resolve().parents[2] / "shared" / "data"
MESHES = ("faust/tr_reg_000.off", "camel_gallop/camel-gallop-03.off", "tosca/cat10.off",
          "tosca/wolf0.off")


def methods():
    import potpourri3d as pp3d

    def ours(intrinsic):
        return lambda mesh: HeatGeodesicSolver(mesh, m=1.0, intrinsic=intrinsic)

    def peer(robust):
        return lambda mesh: pp3d.MeshHeatMethodDistanceSolver(
            mesh.vertices, mesh.faces, t_coef=1.0, use_robust=robust).compute_distance

    yield "specgeo", ours(True)
    yield "specgeo-cholespy", lambda mesh: HeatGeodesicSolver(mesh, m=1.0, backend="cholespy")
    yield "specgeo-plain", ours(False)
    yield "pp3d", peer(True)
    yield "pp3d-plain", peer(False)


def random_flips(mesh, fraction, seed=0):
    """Flip a random ``fraction`` of the interior edges of the embedding (one flip per face,
    skipping flips that would duplicate an edge): a non-Delaunay mesh of nearly the same
    surface, with obtuse and sliver triangles."""
    rng = np.random.default_rng(seed)
    f = np.array(mesh.faces)
    he = np.concatenate([f[:, [1, 2]], f[:, [2, 0]], f[:, [0, 1]]])
    opp = {}
    for s, (a, b) in enumerate(he.tolist()):
        opp[(a, b)] = s
    existing = {frozenset(e) for e in he.tolist()}
    used = np.zeros(len(f), bool)
    m = len(f)
    for s in rng.permutation(len(he))[: int(fraction * len(he) / 2)]:
        a, b = he[s]
        t = opp.get((b, a))
        fi, k, gi = s % m, s // m, None if t is None else t % m
        if t is None or used[fi] or used[gi]:
            continue
        j = t // m
        p, q = f[fi, k], f[gi, j]
        if p == q or frozenset((p, q)) in existing:
            continue
        b_, c_ = f[fi, (k + 1) % 3], f[fi, (k + 2) % 3]
        f[fi], f[gi] = [p, b_, q], [q, c_, p]
        existing.add(frozenset((p, q)))
        used[fi] = used[gi] = True
    return Mesh(mesh.vertices, f)


def hard_copies(name, mesh):
    """(name, mesh) pairs: the copies described in the module docstring."""
    import fast_simplification

    rng = np.random.default_rng(1)
    h = mesh.mean_edge_length
    v, f = fast_simplification.simplify(np.array(mesh.vertices), np.array(mesh.faces), 0.5)
    remesh = repair(Mesh(v, f), keep="largest").mesh       # duplicate faces, slivers of zero area
    if (remesh.edge_face_counts <= 2).all():               # exact geodesics need a manifold
        yield f"{name} remesh 50 %", remesh
    yield f"{name} 30 % flipped", random_flips(mesh, 0.3)
    noise = 0.2 * h * rng.standard_normal((mesh.n_vertices, 1)) * mesh.vertex_normals
    yield f"{name} noisy 0.2h", Mesh(mesh.vertices + noise, mesh.faces)
    yield f"{name} ×1e4", Mesh(1e4 * mesh.vertices, mesh.faces)


def big_non_delaunay():
    """The TOSCA cat subdivided once (40 032 vertices), jittered by 0.15 of its edge length."""
    import trimesh

    cat = read_mesh(DATA / "tosca/cat10.off")
    v, f = trimesh.remesh.subdivide(np.array(cat.vertices), np.array(cat.faces))
    rng = np.random.default_rng(2)
    return Mesh(v + 0.15 * cat.mean_edge_length / 2 * rng.standard_normal(v.shape), f)


OTHERS = ("selfsymm/*.off", "pyfm_cat_lion/*.off", "shrec16_partial/cuts/*.off",
          "shrec16_partial/holes/*.off", "lapy/*.off")
#: open meshes whose hard copies (``hard_copies``) ``--others`` measures too
OPEN_COPIES = ("alien.off", "holes_horse_shape_1.off", "cuts_centaur_shape_1.off")


def other_sources(name, mesh):
    """The sources of ``--others`` (see the module docstring), boundary ones flagged."""
    n, bnd = mesh.n_vertices, mesh.boundary_vertices
    out = [n // 3, 2 * n // 3]
    if len(bnd):
        out += [int(bnd[0]), int(bnd[len(bnd) // 2])]
    if name == "holes/holes_horse_shape_1":
        out.append(10)
    return [(s, bool(np.isin(s, bnd))) for s in out]


def other_meshes():
    """(name, mesh) of ``--others``: the meshes, then hard copies of the open ones."""
    paths = [path for pattern in OTHERS for path in sorted(DATA.glob(pattern))]
    for path in paths:
        yield f"{path.parent.name}/{path.stem}", read_mesh(path)
    for path in paths:
        if path.name in OPEN_COPIES:
            yield from hard_copies(f"{path.parent.name}/{path.stem}", read_mesh(path))


def bench_others():
    """Rows of ``--others``: mean relative error against exact geodesics per source."""
    import potpourri3d as pp3d

    rows = []
    for name, mesh in other_meshes():
        try:
            exact_solver = ExactGeodesics(mesh)
        except MeshError as exc:          # non-manifold or pinched: no exact reference
            print(f"skipped {name}: {exc}")
            continue
        solvers = {"specgeo": HeatGeodesicSolver(mesh),
                   "specgeo-neumann": HeatGeodesicSolver(mesh, boundary="neumann"),
                   "pp3d": pp3d.MeshHeatMethodDistanceSolver(
                       mesh.vertices, mesh.faces).compute_distance}
        for src, on_boundary in other_sources(name, mesh):
            exact = exact_solver(src)
            row = {"mesh": name, "n": mesh.n_vertices,
                   "boundary_loops": len(mesh.boundary_loops), "source": src,
                   "boundary_source": on_boundary}
            row.update({k: mean_relative_error(np.asarray(f(src)), exact)
                        for k, f in solvers.items()})
            rows.append(row)
            print(f"| {row['mesh']} | {row['n']} | {row['boundary_loops']} | {src}"
                  f"{' (b)' if on_boundary else ''} | {100 * row['specgeo']:.2f} % | "
                  f"{100 * row['specgeo-neumann']:.2f} % | {100 * row['pp3d']:.2f} % | "
                  f"{row['specgeo'] / row['pp3d']:.3f} |", flush=True)
    return rows


def _status_kb(field: str) -> int:
    for line in Path("/proc/self/status").read_text().splitlines():
        if line.startswith(field + ":"):
            return int(line.split()[1])
    raise KeyError(field)


def peak_mb(fn):
    """(result, peak RSS increase in MB) of ``fn()``, from the reset kernel high-water mark."""
    gc.collect()
    try:
        Path("/proc/self/clear_refs").write_text("5")
    except OSError:  # pragma: no cover - not Linux
        return fn(), float("nan")
    before = _status_kb("VmRSS")
    out = fn()
    return out, (_status_kb("VmHWM") - before) / 1024.0


def mean_relative_error(d, ref):
    k = ref > 0
    return float(np.mean(np.abs(d[k] - ref[k]) / ref[k]))


def bench_mesh(name, mesh, repeats, exact_limit, analytic, error_sources):
    n = mesh.n_vertices
    sources = [int(s) for s in np.linspace(0, n - 1, max(repeats, error_sources) + 1)[:-1]]
    exact = ([exact_geodesic(mesh, s) for s in sources[:error_sources]]
             if n <= exact_limit else None)
    sphere = (np.arccos(np.clip(mesh.vertices @ mesh.vertices[sources[0]], -1, 1))
              if analytic else None)
    builders = dict(methods())
    first, mem = {}, {}
    for method, build in builders.items():
        first[method], mem[method] = peak_mb(lambda: np.asarray(build(mesh)(sources[0])))
    pre, cpu, query, dist = ({m: [] for m in builders} for _ in range(4))
    for s in sources:                               # one round: every method once
        for method, build in builders.items():
            t0, c0 = time.perf_counter(), time.process_time()
            solve = build(mesh)
            pre[method].append(time.perf_counter() - t0)
            cpu[method].append(time.process_time() - c0)
            t0 = time.perf_counter()
            dist[method].append(np.asarray(solve(s)))
            query[method].append(time.perf_counter() - t0)
    rows = []
    for method in builders:
        err = (None if exact is None else float(np.mean(
            [mean_relative_error(d, e) for d, e in zip(dist[method], exact)])))
        row = {"mesh": name, "n": n, "method": method,
               "precompute_s": float(np.median(pre[method])),
               "precompute_cpu_s": float(np.median(cpu[method])),
               "query_ms": 1e3 * float(np.median(query[method])), "peak_mb": mem[method],
               "err_exact": err, "err_analytic": None if sphere is None else
               mean_relative_error(first[method], sphere)}
        rows.append(row)
        fmt = lambda x: "-" if x is None else f"{100 * x:.2f} %"  # noqa: E731
        print(f"| {name} | {n} | {method} | {row['precompute_s']:.3f} | "
              f"{row['precompute_cpu_s']:.3f} | {row['query_ms']:.1f} | {row['peak_mb']:.0f} | "
              f"{fmt(row['err_exact'])} | {fmt(row['err_analytic'])} |", flush=True)
    return rows


def main():
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--sizes", default="4,5,6,7", help="icosphere subdivisions")
    ap.add_argument("--data", action="store_true", help=f"also the shared meshes {MESHES}")
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--exact-limit", type=int, default=41000)
    ap.add_argument("--error-sources", type=int, default=3,
                    help="sources averaged for the error against exact geodesics")
    ap.add_argument("--no-copies", action="store_true", help="skip the hard copies")
    ap.add_argument("--quick", action="store_true", help="icospheres 3,4 and FAUST only")
    ap.add_argument("--large", action="store_true",
                    help="only the meshes of >= 40k vertices (icospheres of --sizes >= 6, "
                         "the jittered 40k cat)")
    ap.add_argument("--others", action="store_true",
                    help="accuracy on the other shared meshes only (geodesics_others.json)")
    ap.add_argument("--out", default=None, help="result file (default: beside this script)")
    args = ap.parse_args()
    machine = {"python": platform.python_version(), "processor": platform.processor(),
               "cpus": __import__("os").cpu_count()}
    if args.others:
        print("| mesh | n | boundary loops | source | specgeo | specgeo neumann | pp3d | ratio |")
        print("| --- | ---: | ---: | --- | ---: | ---: | ---: | ---: |")
        out = Path(args.out or Path(__file__).with_name("geodesics_others.json"))
        out.write_text(json.dumps({"machine": machine, "rows": bench_others()}, indent=1))
        print(f"written {out}")
        return
    args.out = args.out or str(Path(__file__).with_name("geodesics_results.json"))
    sizes = [3, 4] if args.quick else [int(s) for s in args.sizes.split(",")]
    if args.large:
        sizes = [s for s in sizes if s >= 6]
    meshes = [(f"icosphere({s})", lambda s=s: icosphere(s), True) for s in sizes]
    if args.large and (DATA / "tosca/cat10.off").exists():
        meshes.append(("cat10 subdivided + jitter", big_non_delaunay, False))
    elif args.data or args.quick:
        names = MESHES[:1] if args.quick else MESHES
        for m in names:
            if (DATA / m).exists():
                short = m.split("/")[-1].removesuffix(".off")
                meshes.append((short, lambda m=m: read_mesh(DATA / m), False))
                if not (args.quick or args.no_copies):
                    meshes += [(c, lambda c=c, mesh=mesh: mesh, False)
                               for c, mesh in hard_copies(short, read_mesh(DATA / m))]
        if not args.quick and (DATA / "tosca/cat10.off").exists():
            meshes.append(("cat10 subdivided + jitter", big_non_delaunay, False))
    print("| mesh | n | method | precompute s | precompute CPU s | query ms | peak MB | "
          "err exact | err analytic |")
    print("| --- | --- | --- | --- | --- | --- | --- | --- | --- |")
    rows = []
    for name, load, analytic in meshes:
        mesh = load()
        rows += bench_mesh(name, mesh, args.repeats, args.exact_limit, analytic,
                           1 if mesh.n_vertices > 20000 else args.error_sources)
    out = {"machine": machine, "args": vars(args), "rows": rows}
    Path(args.out).write_text(json.dumps(out, indent=1))
    print(f"written {args.out}")


if __name__ == "__main__":
    main()
