"""Where the precompute of :class:`specgeo.distances.HeatGeodesicSolver` spends its time, stage
by stage, next to potpourri3d's whole precompute (``MeshHeatMethodDistanceSolver(V, F)`` at
its defaults), at >= 40k vertices.

The stages are the constructor's own steps, timed one by one in the order it runs them
(intrinsic Delaunay flips — of the double on a mesh with boundary —, cotangent operator
(folded from the double: with its gradient), gradient and divergence matrices, the AMD
ordering shared by the two factorizations (cvxopt backend only), the grounded Poisson
factorization, the heat-time check, the heat-step factorization, the capacitance matrix of
``boundary="average"``); "total" is one call of the constructor.  All timings are medians of
``--repeats`` rounds, each round running specgeo's stages, specgeo's constructor and
potpourri3d's constructor one after the other, so that all three see the same load; the two
constructors are also timed in process CPU time ("(CPU)": what a shared machine's load
does not inflate; run with ``OPENBLAS_NUM_THREADS=1`` so that it is one core's time).

``--backend`` is the constructor's Cholesky backend (``"auto"``: cvxopt when installed,
:func:`specgeo.linalg.factorize` with ``solves="few"``); the capacitance stage runs only with
``--boundary average`` (the default ``"neumann"`` has no Dirichlet half).

Meshes: icosphere(6) (40 962 vertices, closed) and the TOSCA cat subdivided once and jittered
(40 016 vertices, open; :func:`geodesics.big_non_delaunay`).

    python benchmarks/geodesics_stages.py                      # both meshes, 3 rounds
    python benchmarks/geodesics_stages.py --backend cholespy   # the slower-to-factorize one
"""

from __future__ import annotations

import argparse
import json
import platform
import time
from pathlib import Path

import numpy as np

from specgeo.datasets import icosphere
from specgeo.distances import HeatGeodesicSolver
from specgeo.distances._solvers import GroundedLaplacian
from specgeo.distances.heat_geodesic import (
    CAPACITANCE_MAX, _Capacitance, _folded, _usable_times, face_gradient,
)
from specgeo.linalg import amd_ordering, choose_backend, factorize, restrict_ordering
from specgeo.mesh import delaunay_double, intrinsic_delaunay
from specgeo.operators.cotangent import cotan_laplacian

try:
    from geodesics import DATA, big_non_delaunay
except ImportError:  # run from the repository root
    from benchmarks.geodesics import DATA, big_non_delaunay

STAGES = ("intrinsic Delaunay", "cotan operator", "gradient + divergence",
          "AMD ordering", "Poisson factorization", "heat-time check", "heat factorization",
          "capacitance (Dirichlet half)", "total", "pp3d total", "total (CPU)",
          "pp3d total (CPU)")


def stage_times(mesh, backend="auto", boundary_condition="neumann") -> dict:
    """Seconds per stage of the default solver's precompute (same steps as its constructor)."""
    out = {}
    tic = time.perf_counter

    def timed(name, fn):
        t0 = tic()
        value = fn()
        out[name] = tic() - t0
        return value

    boundary = mesh.boundary_vertices
    if len(boundary):      # the double, its folded operator and gradient (one helper)
        idt, fold = timed("intrinsic Delaunay", lambda: delaunay_double(mesh))
        op, grad, areas = timed("cotan operator",
                                lambda: _folded(idt, fold, mesh.n_vertices, "lumped"))
        timed("gradient + divergence", lambda: grad.T.multiply(np.repeat(areas, 2)).tocsr())
    else:
        idt = timed("intrinsic Delaunay", lambda: intrinsic_delaunay(mesh, warn=False))
        op = timed("cotan operator", lambda: cotan_laplacian(idt, mass="lumped"))
        timed("gradient + divergence", lambda: face_gradient(idt).T.multiply(
            np.repeat(idt.face_areas, 2)).tocsr())
    t = idt.mean_edge_length ** 2
    heat = (op.mass + t * op.stiffness).tocsr()
    backend = choose_backend(backend, spd=True, solves="few")
    order = timed("AMD ordering", lambda: amd_ordering(heat)) if backend == "cvxopt" else None
    if order is None:
        out["AMD ordering"] = 0.0
    poisson = timed("Poisson factorization",
                    lambda: GroundedLaplacian(op, backend=backend, ordering=order))
    timed("heat-time check", lambda: _usable_times(op, poisson))
    free = ~op.constrained
    interior = free.copy()
    interior[boundary] = False
    v = np.flatnonzero(free)
    fac = timed("heat factorization", lambda: factorize(
        heat[v][:, v].tocsc(), spd=True, backend=backend,
        ordering=None if order is None else restrict_ordering(order, v)))
    bnd = np.flatnonzero(free & ~interior)
    if boundary_condition == "average" and 0 < len(bnd) <= CAPACITANCE_MAX * np.sqrt(len(v)):
        timed("capacitance (Dirichlet half)",
              lambda: _Capacitance(fac, v, np.flatnonzero(interior), bnd))
    else:
        out["capacitance (Dirichlet half)"] = 0.0
    return out


def main():
    import potpourri3d as pp3d

    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--backend", default="auto", help="Cholesky backend of the solver")
    ap.add_argument("--boundary", default="neumann", help="boundary condition of the heat step")
    ap.add_argument("--out", default=str(Path(__file__).with_name(
        "geodesics_stages_results.json")))
    args = ap.parse_args()
    meshes = [("icosphere(6)", icosphere(6))]
    if (DATA / "tosca/cat10.off").exists():
        meshes.append(("cat10 subdivided + jitter", big_non_delaunay()))
    rows = []
    print("| mesh | n | " + " | ".join(STAGES) + " |")
    print("| --- | ---: | " + " | ".join("---:" for _ in STAGES) + " |")
    for name, mesh in meshes:
        runs = []
        for _ in range(args.repeats):
            times = stage_times(mesh, args.backend, args.boundary)
            for name_, build in (("total", lambda: HeatGeodesicSolver(
                    mesh, boundary=args.boundary, backend=args.backend)),
                    ("pp3d total", lambda: pp3d.MeshHeatMethodDistanceSolver(
                        mesh.vertices, mesh.faces))):
                t0, c0 = time.perf_counter(), time.process_time()
                build()
                times[name_] = time.perf_counter() - t0
                times[name_ + " (CPU)"] = time.process_time() - c0
            runs.append(times)
        med = {s: float(np.median([r[s] for r in runs])) for s in STAGES}
        rows.append({"mesh": name, "n": mesh.n_vertices,
                     "n_boundary": int(len(mesh.boundary_vertices)), "median_s": med,
                     "runs_s": runs})
        print(f"| {name} | {mesh.n_vertices} | "
              + " | ".join(f"{med[s]:.3f}" for s in STAGES) + " |", flush=True)
    out = {"machine": {"python": platform.python_version(), "processor": platform.processor(),
                       "cpus": __import__("os").cpu_count()},
           "args": vars(args), "rows": rows}
    Path(args.out).write_text(json.dumps(out, indent=1))
    print(f"written {args.out}")


if __name__ == "__main__":
    main()
