"""Intrinsic left–right symmetry of FAUST bodies from GPS sign patterns.

FAUST ships no symmetry map; the reference is a consensus over 20 registrations (subjects 1
and 2, all poses; they share one template): each shape mirrored and rigidly aligned to
itself, σ(i) the vertex minimizing the median mirrored distance
(:func:`specgeo.processing.symmetry.mirror_consensus`).  For each shape, prints the mean
exact geodesic error (pygeodesic, 40 random vertices) of the detected map over √area;
writes the cumulative error curves (``symmetry_errors.png``) and the map of tr_reg_000 as a
transferred texture (``symmetry_map.png``).

    python examples/symmetry_faust.py [OUT_DIR] [N_SHAPES]
"""

import sys
import time
from pathlib import Path

import numpy as np
from pygeodesic.geodesic import PyGeodesicAlgorithmExact

from specgeo import Mesh, cotan_laplacian, eigenbasis, read_mesh
from specgeo.correspondence import PointMap
from specgeo.processing import intrinsic_symmetry
from specgeo.processing.symmetry import mirror_consensus
from specgeo.viz.compare import render_map_transfer
from specgeo.viz.curves import plot_cumulative_error

DATA = Path(__file__).resolve().parents[2] / "shared" / "data" / "faust"
out = Path(sys.argv[1] if len(sys.argv) > 1 else ".")
out.mkdir(parents=True, exist_ok=True)
count = int(sys.argv[2]) if len(sys.argv) > 2 else 12
names = sorted(p.stem for p in DATA.glob("tr_reg_*.off"))
sigma = mirror_consensus([read_mesh(DATA / f"tr_reg_0{i}.off") for i in range(10, 30)])
errors = {}
print("| shape | mean error / √A | median | seconds |")
print("|---|---|---|---|")
for name in names[:count]:
    mesh = read_mesh(DATA / f"{name}.off")
    t0 = time.perf_counter()
    s = intrinsic_symmetry(eigenbasis(cotan_laplacian(mesh), 40))
    sec = time.perf_counter() - t0
    geo = PyGeodesicAlgorithmExact(mesh.vertices, mesh.faces)
    pts = np.random.default_rng(0).choice(mesh.n_vertices, 40, replace=False)
    e = np.array([geo.geodesicDistance(int(sigma[p]), int(s.map[p]))[0] for p in pts])
    errors[name] = e / np.sqrt(mesh.area)
    print(f"| {name} | {errors[name].mean():.3f} | {np.median(errors[name]):.3f} | {sec:.1f} |")
    if name == "tr_reg_000":
        v = mesh.vertices
        up = Mesh(np.column_stack([v[:, 0], -v[:, 2], v[:, 1]]), mesh.faces)
        render_map_transfer(up, up, PointMap(s.map, up.n_vertices), out / "symmetry_map.png", view=(10, -90),
                            function=np.sin(12 * v[:, 0]) + v[:, 1],
                            labels=("a function f", "f ∘ T (T the detected symmetry)"),
                            size=(260, 340))
ok = sum(e.mean() < 0.05 for e in errors.values())
print(f"{ok} of {len(errors)} shapes below 0.05")
plot_cumulative_error({k: v for k, v in list(errors.items())[:6]}, out / "symmetry_errors.png",
                      max_error=0.2, title="FAUST left–right map: geodesic error / √area")
print(f"wrote {out / 'symmetry_errors.png'} and {out / 'symmetry_map.png'}")
