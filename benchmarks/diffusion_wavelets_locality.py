"""Locality of diffusion wavelets: the local factorization (pivoted-QR column choice,
Löwdin orthonormalization) against the Householder QR (Coifman & Maggioni, ACHA 2006).

Per level j and method: the dimension n_{j+1}, the median number of entries above ε of the
unit vectors √w·φ (sparsity at the precision ε) and the median RMS graph-geodesic radius
about each function's largest entry (localization), for the scaling functions Φ_{j+1} and
the wavelets Ψ_j; and the time (median of ``REPEATS``, methods interleaved) on an
icosphere, the generated tube figure and FAUST tr_reg_000 decimated to 1 500 vertices.

    python benchmarks/diffusion_wavelets_locality.py [REPEATS]
"""

import sys
import time
from pathlib import Path

import numpy as np
import scipy.sparse as sp
from scipy.sparse.csgraph import dijkstra

from specgeo.datasets import icosphere, tube_figure
from specgeo.mesh import read_mesh
from specgeo.processing.simplification import qem_decimate
from specgeo.wavelets.diffusion import METHODS, diffusion_operator, diffusion_wavelets

EPS = 1e-6
REPEATS = int(sys.argv[1]) if len(sys.argv) > 1 else 3
FAUST = Path(__file__).resolve().parents[1] / ".." / "shared" / "data" / "faust"


def geodesics(mesh):
    e = mesh.edges
    length = np.linalg.norm(mesh.vertices[e[:, 0]] - mesh.vertices[e[:, 1]], axis=1)
    n = mesh.n_vertices
    return dijkstra(sp.coo_matrix((length, (e[:, 0], e[:, 1])), shape=(n, n)).tocsr(),
                    directed=False)


def measures(bases, w, dist):
    """(median entries above ε, median RMS geodesic radius) of the columns."""
    if bases.shape[1] == 0:
        return np.nan, np.nan
    u2 = w[:, None] * bases**2
    d = dist[np.argmax(u2, axis=0)].T                             # (n, q)
    nnz = np.count_nonzero(u2 > EPS**2, axis=0)
    return float(np.median(nnz)), float(np.median(np.sqrt((d**2 * u2).sum(0) / u2.sum(0))))


shapes = {"icosphere(3)": icosphere(3), "tube figure (count=16)": tube_figure(count=16),
          "FAUST tr_reg_000, 1 500 v": qem_decimate(read_mesh(FAUST / "tr_reg_000.off"),
                                                     1500)[0]}
for name, mesh in shapes.items():
    S, w = diffusion_operator(mesh, "heat")
    dist = geodesics(mesh)
    times = {m: [] for m in METHODS}
    for _ in range(REPEATS):
        for m in METHODS:
            t0 = time.perf_counter()
            tree = diffusion_wavelets(S, w, eps=EPS, method=m)
            times[m].append(time.perf_counter() - t0)
            if m == "local":
                local = tree
            else:
                house = tree
    print(f"\n### {name}: {mesh.n_vertices} vertices, diameter {np.max(dist):.3g}; tree time "
          + ", ".join(f"{m} {np.median(t):.2f} s" for m, t in times.items())
          + f" (median of {REPEATS})")
    print(f"dimensions local {local.dimensions}\ndimensions householder {house.dimensions}")
    print("| j | n_j+1 | Φ nnz local | Φ nnz HH | Φ radius local | Φ radius HH | Ψ count | "
          "Ψ nnz local | Ψ nnz HH | Ψ radius local | Ψ radius HH |")
    print("|---|---|---|---|---|---|---|---|---|---|---|")
    for j in range(min(local.levels, house.levels)):
        phi = [measures(t.scaling[j + 1], w, dist) for t in (local, house)]
        psi = [measures(t.wavelets[j], w, dist) for t in (local, house)]
        print(f"| {j} | {local.dimensions[j + 1]} | {phi[0][0]:.0f} | {phi[1][0]:.0f} | "
              f"{phi[0][1]:.3g} | {phi[1][1]:.3g} | {local.wavelets[j].shape[1]} | "
              f"{psi[0][0]:.0f} | {psi[1][0]:.0f} | {psi[0][1]:.3g} | {psi[1][1]:.3g} |")
    total = {m: sum(np.count_nonzero(w[:, None] * b**2 > EPS**2)
                    for b in (*t.wavelets, t.scaling[-1]))
             for m, t in (("local", local), ("householder", house))}
    print(f"entries above ε in the whole orthonormal basis (Ψ_0…Ψ_J−1, Φ_J), of n² = "
          f"{mesh.n_vertices**2}: " + ", ".join(f"{m} {v} ({v / mesh.n_vertices**2:.1%})"
                                              for m, v in total.items()))
