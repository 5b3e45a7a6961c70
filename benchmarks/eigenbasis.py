"""Whole build + solve of the first k Laplace–Beltrami eigenpairs: specgeo vs its peers.

Every method starts from the same vertex / face arrays and is timed from there to the
eigenpairs (mesh object, operator assembly, factorization, eigensolver), in one process,
on the same meshes:

========================  =================================================================
``specgeo``               ``cotan_laplacian(Mesh(v, f), mass="fem")`` + ``eigenbasis(op, k)``
``specgeo-lumped``        the same with ``mass="lumped"`` (the discretization of pyfmaps and,
                          up to intrinsic Delaunay flips + mollification, robust-laplacian)
``specgeo-arpack``        ``mass="fem"``, ``eigenbasis(..., method="arpack")`` (reference)
``lapy-lu``               ``Solver(TriaMesh(v, f), lump=False).eigs(k, sigma)`` (SuperLU)
``lapy-cholmod``          the same with ``use_cholmod=True`` (CHOLMOD through cholespy)
``pyfmaps``               ``TriMesh(v, f).process(k=k, intrinsic=False)``
``robust-eigsh``          ``robust_laplacian.mesh_laplacian`` + ``eigsh(L, k, M, sigma)``
                          (SciPy's default SuperLU factorization)
``robust-eigsh-cholespy`` the same eigsh with ``OPinv`` from a cholespy (CHOLMOD) factor
========================  =================================================================

σ is the scale-aware shift ``−0.01·4π/A`` (A = total area; ``−0.01`` on the unit sphere)
for every method except pyfmaps, whose ``process`` hard-codes ``σ = −0.01``.

Reported per (mesh, k, method): median wall time of ``--repeats`` runs (glibc's default
allocator, as a user has it), peak memory from one more run in a forked child (increase of
the resident set over its value before the call: the kernel's high-water mark ``VmHWM``
after resetting it through ``/proc/self/clear_refs``, cross-checked by a 5 ms psutil
sampler, with a fixed mmap threshold: see :func:`peak_memory`; optionally the tracemalloc
peak from one extra, untimed run), the speed
ratio ``t(fastest peer) / t(method)`` (> 1: faster than every peer), and accuracy:

* ``err_analytic``: icospheres only, max relative error of eigenvalues 1 … k−1 against the
  exact ``l(l+1)`` of the unit sphere (discretization + solver error; a missed copy of a
  repeated eigenvalue shows up here);
* ``diff_ref``: max relative difference of eigenvalues 1 … k−1 to specgeo's with the same
  mass matrix (``specgeo`` for FEM mass, ``specgeo-lumped`` for lumped mass);
* ``backward_err``: max over the k pairs of ``‖Lφ − λMφ‖ / ((‖L‖∞ + |λ|‖M‖∞)‖φ‖)`` with the
  method's own matrices (solver accuracy; computed outside the timed region).

Repeats run round robin (repeat r of every method, then r + 1).  The machine may be shared:
each run records the cores used by *other* processes meanwhile ("other load"); with
``--idle-wait`` a run first waits for the machine to go quiet, and with ``--retries`` a run
disturbed by more than ``--max-other-load`` cores is discarded and redone (multi-threaded
BLAS slows down up to 10× when another process takes a core).

Run ``python benchmarks/eigenbasis.py --help``; results go to ``--out`` (JSON) and a
Markdown table on stdout.  See benchmarks/README.md for the recorded numbers.
"""

from __future__ import annotations

import argparse
import ctypes
import gc
import json
import os
import platform
import re
import statistics
import sys
import threading
import time
import tracemalloc
import warnings
from pathlib import Path

import numpy as np
import psutil
import scipy
import scipy.sparse as sp
import scipy.sparse.linalg as spla

import specgeo
from specgeo.datasets import icosphere
from specgeo.datasets.analytic import sphere_eigenvalues
from specgeo.mesh import Mesh, read_mesh
from specgeo.operators import cotan_laplacian
from specgeo.spectrum import eigenbasis

REPO = Path(__file__).resolve().parents[1]
DATA = REPO.parent / "shared" / "data"
# the largest meshes of ../shared/data (selfsymm/177 12 543 V, tosca/cat10 10 008 V,
# pyfm cat-00 7 207 V; every FAUST registration has 6 890 V)
DEFAULT_DATA = ("selfsymm/177.off", "tosca/cat10.off", "pyfm_cat_lion/cat-00.off",
                "faust/tr_reg_000.off")
PEERS = ("lapy-lu", "lapy-cholmod", "pyfmaps", "robust-eigsh", "robust-eigsh-cholespy")
OURS = ("specgeo", "specgeo-lumped", "specgeo-arpack", "specgeo-lanczos")
METHODS = OURS + PEERS
MASS = {"specgeo": "fem", "specgeo-lumped": "lumped", "specgeo-arpack": "fem", "specgeo-lanczos": "fem",
        "lapy-lu": "fem", "lapy-cholmod": "fem", "pyfmaps": "lumped",
        "robust-eigsh": "lumped*", "robust-eigsh-cholespy": "lumped*"}
REF = {"fem": "specgeo", "lumped": "specgeo-lumped", "lumped*": "specgeo-lumped"}


# ---------------------------------------------------------------------------- memory
_libc = ctypes.CDLL("libc.so.6") if sys.platform.startswith("linux") else None


def _release():
    gc.collect()
    if _libc is not None:
        _libc.malloc_trim(0)


def _rss() -> int:
    return psutil.Process().memory_info().rss


def _reset_hwm() -> bool:
    try:
        with open("/proc/self/clear_refs", "w") as fh:
            fh.write("5")
        return True
    except OSError:
        return False


def _hwm() -> int:
    with open("/proc/self/status") as fh:
        return int(re.search(r"VmHWM:\s+(\d+)", fh.read()).group(1)) * 1024


class _Sampler(threading.Thread):
    """Peak RSS, polled every ``dt`` seconds."""

    def __init__(self, dt=0.005):
        super().__init__(daemon=True)
        self.dt, self.peak, self._halt = dt, _rss(), threading.Event()
        self._proc = psutil.Process()

    def run(self):
        while not self._halt.is_set():
            self.peak = max(self.peak, self._proc.memory_info().rss)
            self._halt.wait(self.dt)

    def stop(self):
        self._halt.set()
        self.join()
        self.peak = max(self.peak, _rss())
        return self.peak


def timed(fn):
    """Run ``fn()``; return (result, wall seconds).  The allocator is glibc's default, as
    a user's is: the memory is measured in a separate run (:func:`peak_memory`)."""
    _release()
    t0 = time.perf_counter()
    out = fn()
    return out, time.perf_counter() - t0


def peak_memory(fn) -> tuple[float, float] | None:
    """Peak RSS increase of one run of ``fn()`` in a forked child: (high-water mark
    ``VmHWM`` after a reset through ``/proc/self/clear_refs``, 5 ms sampler), bytes.

    The child fixes glibc's mmap threshold (``M_MMAP_THRESHOLD = -3``) at 128 KiB: the
    allocator otherwise raises it after each free of a large block, and the run then reuses
    already-resident heap pages, which hides its memory from an RSS measurement.  A fixed
    threshold maps and faults in every large temporary afresh, which slows some methods
    down by up to 1.8× (measured: specgeo's block Lanczos, cat10 k = 50, 0.35 → 0.63 s;
    lapy unchanged), so the timed runs (:func:`timed`) keep the default allocator.
    ``None`` where ``fork`` is missing or the child failed.
    """
    if not hasattr(os, "fork"):
        return None
    read, write = os.pipe()
    pid = os.fork()
    if pid == 0:  # the child: measure, report through the pipe, exit without cleanup
        code = 1
        try:
            os.close(read)
            if _libc is not None:
                _libc.mallopt(-3, 128 * 1024)
            _release()
            base = _rss()
            hwm_ok = _reset_hwm()
            sampler = _Sampler()
            sampler.start()
            fn()
            sampled = sampler.stop()
            hwm = _hwm() if hwm_ok else sampled
            os.write(write, json.dumps([max(0, hwm - base), max(0, sampled - base)]).encode())
            code = 0
        finally:
            os._exit(code)
    os.close(write)
    with os.fdopen(read) as fh:
        text = fh.read()
    _, status = os.waitpid(pid, 0)
    return tuple(json.loads(text)) if status == 0 and text else None


def traced_peak(fn) -> int:
    _release()
    tracemalloc.start()
    try:
        fn()
        return tracemalloc.get_traced_memory()[1]
    finally:
        tracemalloc.stop()


# ---------------------------------------------------------------------------- methods
def shift(area: float) -> float:
    return -0.01 * 4 * np.pi / area


def mesh_area(v, f) -> float:
    return float(0.5 * np.linalg.norm(np.cross(v[f[:, 1]] - v[f[:, 0]],
                                               v[f[:, 2]] - v[f[:, 0]]), axis=1).sum())


def run_specgeo(v, f, k, mass="fem", solver="auto"):
    op = cotan_laplacian(Mesh(v, f), mass=mass)
    basis = eigenbasis(op, k, method=solver)
    return dict(vals=basis.eigenvalues, vecs=basis.eigenvectors, L=op.stiffness, M=op.mass,
                info=basis.info["method"], n_solves=basis.info["n_solves"],
                solve_calls=basis.info["solve_calls"])


def run_lapy(v, f, k, sigma, cholmod):
    from lapy import Solver, TriaMesh
    solver = Solver(TriaMesh(v, f), lump=False, use_cholmod=cholmod)
    vals, vecs = solver.eigs(k, sigma=sigma)
    return dict(vals=vals, vecs=vecs, L=solver.stiffness, M=solver.mass,
                info="eigsh+" + ("cholespy" if cholmod else "splu"))


def run_pyfmaps(v, f, k):
    from pyFM.mesh import TriMesh
    mesh = TriMesh(v, f).process(k=k, intrinsic=False, verbose=False)
    return dict(vals=mesh.eigenvalues, vecs=mesh.eigenvectors, L=mesh.stiffness, M=mesh.mass,
                info="eigsh+splu")


class _CholespyInv:
    def __init__(self, a):
        import cholespy
        a = sp.csr_matrix(a)  # symmetric: CSR arrays = CSC arrays; cholespy copies CSR input
        a.sum_duplicates()
        a.sort_indices()
        self.n = a.shape[0]
        self.chol = cholespy.CholeskySolverD(self.n, a.indptr.astype(np.int32),
                                             a.indices.astype(np.int32), a.data,
                                             cholespy.MatrixType.CSR)

    def __call__(self, b):
        b = np.ascontiguousarray(b, dtype=np.float64)
        x = np.empty_like(b)
        self.chol.solve(b, x)
        return x


def run_robust(v, f, k, cholespy):
    import robust_laplacian
    L, M = robust_laplacian.mesh_laplacian(v, f)
    sigma = shift(float(M.sum()))
    kw = {}
    if cholespy:
        inv = _CholespyInv(L - sigma * M)
        kw["OPinv"] = spla.LinearOperator(L.shape, matvec=inv, dtype=np.float64)
    vals, vecs = spla.eigsh(L, k, M, sigma=sigma, which="LM", **kw)
    order = np.argsort(vals)
    return dict(vals=vals[order], vecs=vecs[:, order], L=L, M=M,
                info="eigsh+" + ("cholespy" if cholespy else "splu"))


def make_call(method, v, f, k, sigma):
    return {
        "specgeo": lambda: run_specgeo(v, f, k, "fem"),
        "specgeo-lumped": lambda: run_specgeo(v, f, k, "lumped"),
        "specgeo-arpack": lambda: run_specgeo(v, f, k, "fem", "arpack"),
        "specgeo-lanczos": lambda: run_specgeo(v, f, k, "fem", "lanczos"),
        "lapy-lu": lambda: run_lapy(v, f, k, sigma, False),
        "lapy-cholmod": lambda: run_lapy(v, f, k, sigma, True),
        "pyfmaps": lambda: run_pyfmaps(v, f, k),
        "robust-eigsh": lambda: run_robust(v, f, k, False),
        "robust-eigsh-cholespy": lambda: run_robust(v, f, k, True),
    }[method]


# ---------------------------------------------------------------------------- the floor
def floor_parts(v, f, sigma, repeats=3) -> dict:
    """What a shift-invert solve cannot avoid: one CHOLMOD factorization of ``L − σM``
    (FEM matrices) and its solves, timed alone (medians of CPU time of this thread, which
    on a shared machine is steadier than wall time; equal to it on a quiet one with one
    BLAS thread): seconds per factorization and per right-hand side, for single solves and
    for blocks of 4 and 8 (the Lanczos blocks)."""
    import cholespy  # noqa: F401
    from specgeo.linalg import factorize
    op = cotan_laplacian(Mesh(v, f), mass="fem")
    a = (op.stiffness - sigma * op.mass).tocsc()
    t_fac = []
    for _ in range(repeats):
        t0 = time.thread_time()
        fac = factorize(a)
        t_fac.append(time.thread_time() - t0)
    per_rhs = {}
    rng = np.random.default_rng(0)
    for b in (1, 4, 8):
        x = rng.standard_normal((a.shape[0], b))
        ts = []
        for _ in range(2 * repeats):
            t0 = time.thread_time()
            fac.solve(x)
            ts.append((time.thread_time() - t0) / b)
        per_rhs[b] = statistics.median(ts)
    return dict(factor_s=statistics.median(t_fac), solve1_s=per_rhs[1], solve4_s=per_rhs[4],
                solve8_s=per_rhs[8],
                L=op.stiffness, M=op.mass)


def arpack_solves(L, M, k, sigma) -> int:
    """Solves of ``eigsh(L, k, M, sigma, which="LM")`` at its defaults (what lapy, pyfmaps
    and the robust-laplacian runs call; the iteration does not depend on how the solves
    are done), counted in one untimed run with a CHOLMOD ``OPinv``."""
    inv, count = _CholespyInv(L - sigma * M), [0]

    def solve(b):
        count[0] += 1
        return inv(b)

    spla.eigsh(L, k, M, sigma=sigma, which="LM",
               OPinv=spla.LinearOperator(L.shape, matvec=solve, dtype=np.float64))
    return count[0]


# ---------------------------------------------------------------------------- accuracy
def backward_error(L, M, vals, vecs) -> float:
    L, M = sp.csr_matrix(L), sp.csr_matrix(M)
    r = L @ vecs - (M @ vecs) * vals
    norm = lambda m: float(abs(m).sum(axis=1).max())  # noqa: E731
    den = (norm(L) + np.abs(vals) * norm(M)) * np.linalg.norm(vecs, axis=0)
    return float((np.linalg.norm(r, axis=0) / den).max())


def rel_err(vals, ref) -> float:
    """max_i |λ_i − ref_i| / |ref_i| over i = 1 … k−1 (the zero mode i = 0 left out)."""
    vals, ref = np.sort(np.asarray(vals))[1:], np.asarray(ref)[1:]
    return float(np.max(np.abs(vals - ref) / np.abs(ref)))


# ---------------------------------------------------------------------------- driver
def load_meshes(sizes, data):
    meshes = []
    for s in sizes:
        m = icosphere(s)
        meshes.append((f"icosphere({s})", np.array(m.vertices), np.array(m.faces), True))
    for rel in data:
        m = read_mesh(DATA / rel)
        meshes.append((Path(rel).stem, np.array(m.vertices), np.array(m.faces), False))
    return meshes


def fmt(x, spec):
    return "–" if x is None else format(x, spec)


def markdown(rows) -> str:
    head = ("| mesh | n | k | method | solver | median s | cpu s | floor s | × floor | runs "
            "| peak MB | tracemalloc MB | ratio | cpu ratio | err analytic | diff vs specgeo | backward err "
            "| other load |")
    out = [head, "|---|---:|---:|---|---|---:|---:|---:|---:|---:|---:|---:|---:|---:|---:|"
                 "---:|---:|---:|"]
    for r in rows:
        if r.get("skipped"):
            out.append(f"| {r['mesh']} | {r['n']} | {r['k']} | {r['method']} | – | "
                       f"skipped: {r['skipped']} | | | | | | | | | | | | |")
            continue
        ratio = r.get("ratio")
        ratio_s = "–" if ratio is None else (f"**{ratio:.2f}**" if r["method"] in OURS
                                             else f"{ratio:.2f}")
        out.append(
            f"| {r['mesh']} | {r['n']} | {r['k']} | {r['method']} | {r['solver']} "
            f"| {r['median_s']:.2f} | {r['median_cpu_s']:.2f} | {fmt(r.get('floor_s'), '.2f')} "
            f"| {fmt(r.get('over_floor'), '.1f')} | {r['runs']} | {fmt(r.get('peak_mb'), '.0f')} "
            f"| {fmt(r.get('tracemalloc_mb'), '.0f')} | {ratio_s} "
            f"| {fmt(r.get('cpu_ratio'), '.2f')} "
            f"| {fmt(r.get('err_analytic'), '.2e')} | {fmt(r.get('diff_ref'), '.1e')} "
            f"| {fmt(r.get('backward_err'), '.1e')} | {statistics.mean(r['load']):.1f} |")
    return "\n".join(out)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0],
                                 formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("--sizes", default="5,6,7", help="icosphere subdivision levels (5,6,7 ="
                    " 10k, 40k, 160k vertices); empty for none")
    ap.add_argument("--k", default="50,100,200")
    ap.add_argument("--methods", default=",".join(m for m in METHODS if m != "specgeo-arpack"),
                    help=f"comma list of {', '.join(METHODS)}")
    ap.add_argument("--data", nargs="?", const=",".join(DEFAULT_DATA), default="",
                    help="meshes of ../shared/data (paths relative to it, comma list); the "
                    "flag alone means the largest ones: " + ", ".join(DEFAULT_DATA))
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--budget", type=float, default=60.0, help="a case whose first run takes"
                    " longer than this many seconds is not repeated (except --full methods)")
    ap.add_argument("--skip-over", type=float, default=400.0, help="skip a peer whose "
                    "predicted time (its time on the previous mesh × (n/n_prev)^1.5) "
                    "exceeds this many seconds")
    ap.add_argument("--full", default="specgeo,fastest", help="methods always repeated "
                    "--repeats times; 'fastest' = the fastest peer of the previous mesh")
    ap.add_argument("--tracemalloc", type=int, default=0, metavar="N",
                    help="one extra untimed run under tracemalloc for meshes of at most N "
                    "vertices (0: none)")
    ap.add_argument("--idle-load", type=float, default=0.3, help="before each run, wait "
                    "until other processes use fewer cores than this (shared machines)")
    ap.add_argument("--idle-wait", type=float, default=0.0, help="... but at most this many"
                    " seconds (0: do not wait)")
    ap.add_argument("--max-other-load", type=float, default=0.3, help="a run during which "
                    "other processes used more cores than this is discarded and redone ...")
    ap.add_argument("--retries", type=int, default=0, help="... at most this many times")
    ap.add_argument("--no-memory", action="store_true", help="skip the extra run that "
                    "measures each method's peak memory")
    ap.add_argument("--no-floor", action="store_true", help="do not time the floor (one "
                    "factorization + the solves each method needs)")
    ap.add_argument("--out", default=str(Path(__file__).with_name("eigenbasis_results.json")))
    args = ap.parse_args(argv)

    sizes = [int(s) for s in args.sizes.split(",") if s.strip()]
    ks = [int(k) for k in args.k.split(",")]
    methods = [m.strip() for m in args.methods.split(",") if m.strip()]
    bad = set(methods) - set(METHODS)
    if bad:
        ap.error(f"unknown methods {sorted(bad)}; choose from {METHODS}")
    data = [d.strip() for d in args.data.split(",") if d.strip()]
    full = set(args.full.split(","))
    warnings.simplefilter("ignore")

    import cholespy  # noqa: F401  (versions)
    import lapy
    import robust_laplacian  # noqa: F401
    from threadpoolctl import threadpool_info
    env = dict(python=platform.python_version(), machine=platform.machine(),
               cpu=_cpu_name(), cores=os.cpu_count(),
               mem_gb=round(psutil.virtual_memory().total / 2**30, 1),
               numpy=np.__version__, scipy=scipy.__version__,
               specgeo=specgeo.__version__ if hasattr(specgeo, "__version__") else "?",
               lapy=lapy.__version__, pyfmaps=_version("pyfmaps"),
               robust_laplacian=_version("robust_laplacian"), cholespy=_version("cholespy"),
               blas=[(i.get("internal_api"), i.get("version"), i.get("num_threads"))
                     for i in threadpool_info()],
               hwm_reset=_reset_hwm(), git=_git_state())
    print(json.dumps(env), file=sys.stderr, flush=True)

    rows = []
    last_time = {}  # (method, k) -> (n, seconds) on the previous mesh
    for name, v, f, is_sphere in load_meshes(sizes, data):
        n, area = len(v), mesh_area(v, f)
        sigma = shift(area)
        for k in ks:
            prev_fastest = min((m for m in PEERS if (m, k) in last_time),
                               key=lambda m: last_time[(m, k)][1], default=None)
            case, active = {}, []
            for method in methods:
                row = dict(mesh=name, n=n, k=k, method=method, mass=MASS[method], times=[],
                           cpu_s=[], load=[])
                case[method] = row
                rows.append(row)
                protected = method == prev_fastest and "fastest" in full
                if (method, k) in last_time and method not in OURS and not protected:
                    n0, t0 = last_time[(method, k)]
                    pred = t0 * (n / n0) ** 1.5
                    if pred > args.skip_over:
                        row["skipped"] = f"predicted {pred:.0f} s > {args.skip_over:.0f} s"
                        print(f"{name} k={k} {method}: {row['skipped']}", file=sys.stderr,
                              flush=True)
                        continue
                active.append(method)
            results = {}
            # round robin: repeat r of every method, then repeat r + 1, so that a change of
            # the machine's load (it may be shared) hits every method alike
            for rep in range(args.repeats):
                for method in list(active):
                    row = case[method]
                    always = (method in full or (method in OURS and "specgeo" in full)
                              or (method == prev_fastest and "fastest" in full))
                    if rep > 0 and row["times"][-1] > args.budget and not always:
                        continue  # too slow to repeat
                    for attempt in range(args.retries + 1):
                        wait_idle(args.idle_load, args.idle_wait)
                        other = OtherLoad().start()
                        cpu0 = time.thread_time()  # this thread only
                        try:
                            res, t = timed(make_call(method, v, f, k, sigma))
                        except Exception as exc:  # a peer failing is a result, too
                            res = exc
                            break
                        load0 = other.stop()
                        cpu = time.thread_time() - cpu0
                        if load0 <= args.max_other_load or attempt == args.retries:
                            break
                        row.setdefault("discarded", []).append(round(t, 3))
                        print(f"{name} k={k} {method}: run discarded ({t:.2f} s, other "
                              f"processes used {load0:.2f} cores)", file=sys.stderr,
                              flush=True)
                        res = None  # a discarded run: free its basis before the retry
                    if isinstance(res, Exception):
                        row["skipped"] = f"failed: {type(res).__name__}: {res}"[:160]
                        active.remove(method)
                        continue
                    row["cpu_s"].append(cpu)
                    row["times"].append(t)
                    row["load"].append(load0)
                    if method not in results:
                        results[method] = _summarize(res, is_sphere, k)
                    del res
                    print(f"{name} k={k} {method} run {rep + 1}: {t:.2f} s "
                          f"(cpu {row['cpu_s'][-1]:.2f} s, other load {load0:.2f})",
                          file=sys.stderr, flush=True)
            for method in active:
                row = case[method]
                if not row["times"]:
                    continue
                row.update(results[method])
                row.update(median_s=statistics.median(row["times"]), runs=len(row["times"]),
                           median_cpu_s=statistics.median(row["cpu_s"]))
                if not args.no_memory:  # one more run, in a child process
                    peak = peak_memory(make_call(method, v, f, k, sigma))
                    if peak is not None:
                        row.update(peak_mb=peak[0] / 2**20, peak_sampled_mb=peak[1] / 2**20)
                if n <= args.tracemalloc:
                    row["tracemalloc_mb"] = traced_peak(make_call(method, v, f, k, sigma)) \
                        / 2**20
                last_time[(method, k)] = (n, row["median_s"])
            # ratios and same-discretization differences, once the case is complete
            done = {m: r for m, r in case.items() if "median_s" in r}
            if not args.no_floor and done:
                _add_floor(done, v, f, k, sigma)
            peers = [r for m, r in done.items() if m in PEERS]
            if peers:
                best = min(peers, key=lambda r: r["median_s"])
                best_cpu = min(peers, key=lambda r: r["median_cpu_s"])
                for r in done.values():
                    r["ratio"] = best["median_s"] / r["median_s"]
                    r["fastest_peer"] = best["method"]
                    r["cpu_ratio"] = best_cpu["median_cpu_s"] / r["median_cpu_s"]
            for r in done.values():
                ref = done.get(REF[r["mass"]])
                if ref is not None and ref is not r:
                    r["diff_ref"] = rel_err(r["eigenvalues"], ref["eigenvalues"])
            _save(args.out, env, rows)
    _save(args.out, env, rows)
    print(markdown(rows))


def _add_floor(done, v, f, k, sigma):
    """``floor_s`` = factorization + (number of solves) × (seconds per right-hand side at
    the method's block size), and ``over_floor`` = median time / floor, for every row."""
    parts = floor_parts(v, f, sigma)
    peer_solves = None
    for r in done.values():
        if "n_solves" in r:  # specgeo: counted by eigenbasis
            n_solves, block = r["n_solves"], r["n_solves"] / max(1, r["solve_calls"])
        else:  # ARPACK peers: counted in an untimed run with the same parameters
            if peer_solves is None:
                peer_solves = arpack_solves(parts["L"], parts["M"], k, sigma)
            n_solves, block = peer_solves, 1
        per = parts[f"solve{max(b for b in (1, 4, 8) if b <= block)}_s"]
        r.update(floor_s=parts["factor_s"] + n_solves * per, n_solves=n_solves,
                 factor_s=parts["factor_s"], solve_per_rhs_s=per)
        r["over_floor"] = r["median_cpu_s"] / r["floor_s"]  # CPU time over the CPU floor


def _summarize(res, is_sphere, k) -> dict:
    vals = np.sort(np.asarray(res["vals"], dtype=float))
    out = dict(solver=res["info"], eigenvalues=vals.tolist(),
               backward_err=backward_error(res["L"], res["M"], res["vals"], res["vecs"]))
    if is_sphere:
        out["err_analytic"] = rel_err(vals, sphere_eigenvalues(k))
    if "n_solves" in res:
        out.update(n_solves=res["n_solves"], solve_calls=res["solve_calls"])
    return out


class OtherLoad:
    """Cores used by *other* processes between start() and stop(): system busy CPU time
    minus this process's CPU time, over wall time (the machine may be shared)."""

    @staticmethod
    def _busy():
        c = psutil.cpu_times()
        return sum(c) - c.idle - getattr(c, "iowait", 0.0) - getattr(c, "guest", 0.0) \
            - getattr(c, "guest_nice", 0.0)

    @staticmethod
    def _own():
        c = psutil.Process().cpu_times()
        return c.user + c.system

    def start(self):
        self.t, self.busy, self.own = time.monotonic(), self._busy(), self._own()
        return self

    def stop(self) -> float:
        dt = time.monotonic() - self.t
        return max(0.0, (self._busy() - self.busy) - (self._own() - self.own)) / max(dt, 1e-9)


def wait_idle(max_load, max_wait):
    """Wait (at most ``max_wait`` s) until other processes use less than ``max_load``
    cores (measured over 2 s windows)."""
    t0 = time.monotonic()
    while time.monotonic() - t0 < max_wait:
        probe = OtherLoad().start()
        time.sleep(2.0)
        if probe.stop() < max_load:
            return


def _git_state() -> str:
    """``commit`` of the repository, ``+dirty`` when src/ has uncommitted changes."""
    import subprocess
    try:
        head = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=REPO,
                              capture_output=True, text=True, check=True).stdout.strip()
        dirty = subprocess.run(["git", "status", "--porcelain", "--", "src"], cwd=REPO,
                               capture_output=True, text=True, check=True).stdout.strip()
        return head + ("+dirty" if dirty else "")
    except (OSError, subprocess.CalledProcessError):
        return "?"


def _version(dist: str) -> str:
    from importlib.metadata import PackageNotFoundError, version
    try:
        return version(dist)
    except PackageNotFoundError:
        return "?"


def _cpu_name() -> str:
    try:
        with open("/proc/cpuinfo") as fh:
            for line in fh:
                if line.startswith("model name"):
                    return line.split(":", 1)[1].strip()
    except OSError:
        pass
    return platform.processor()


def _save(path, env, rows):
    slim = [{k: v for k, v in r.items() if k != "eigenvalues"}
            for r in rows]
    Path(path).write_text(json.dumps(dict(env=env, rows=slim), indent=1))


if __name__ == "__main__":
    main()
