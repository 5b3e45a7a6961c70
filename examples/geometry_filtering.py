"""Geometry filtering and smoothing pictures ([Zhong] Fig. 3.1; [Tutorial] "Laplacian
smoothing"), and Weyl's law for a real shape.

* ``filtering.png`` — the lion (selfsymm/lion09) low-passed, with low frequencies enhanced
  and with a band exaggerated (300 eigenpairs, the band beyond them kept);
* ``smoothing.png`` — a noisy sphere smoothed by the explicit umbrella, Taubin, implicit and
  diffusion (automatic scale) smoothers, with the curvature-noise measure and the volume
  change of each;
* ``weyl_lion.png`` — N(λ) of the lion against A·λ/4π.

    python examples/geometry_filtering.py [OUT_DIR]
"""

import sys
from pathlib import Path

import numpy as np

from specgeo import Mesh, cotan_laplacian, eigenbasis, read_mesh
from specgeo.datasets import icosphere
from specgeo.filters import lowpass
from specgeo.processing import (curvature_noise, diffusion_smoothing, enhance, exaggerate,
                                filter_geometry, implicit_smoothing, laplacian_smoothing,
                                taubin_smoothing, volume)
from specgeo.viz.compare import render_comparison
from specgeo.viz.curves import plot_weyl

DATA = Path(__file__).resolve().parents[2] / "shared" / "data"
out = Path(sys.argv[1] if len(sys.argv) > 1 else ".")
out.mkdir(parents=True, exist_ok=True)

lion = read_mesh(DATA / "selfsymm" / "lion09.off")
basis = eigenbasis(cotan_laplacian(lion), 300)
lam = basis.eigenvalues
shapes = [lion, filter_geometry(lion, lowpass(k=40), basis=basis),
          filter_geometry(lion, enhance(lam[20], 2.0), basis=basis),
          filter_geometry(lion, exaggerate(lam[40], lam[200], 3.0), basis=basis)]
upright = [Mesh(np.column_stack([m.vertices[:, 0], -m.vertices[:, 2], m.vertices[:, 1]]),
                m.faces) for m in shapes]                      # the lion is y-up
render_comparison(upright, out / "filtering.png", view=(10, -60), size=(260, 260),
                  labels=["original", "low-pass k = 40", "enhance λ_c = λ₂₀, ×2",
                          "exaggerate λ₄₀…λ₂₀₀, ×3"])
plot_weyl(lam, lion.area, out / "weyl_lion.png",
          title=f"lion09: N(λ) vs Weyl (area {lion.area:.3f})")

clean = icosphere(4)
noisy = Mesh(clean.vertices * (1 + 0.01 * np.random.default_rng(0).standard_normal(
    (clean.n_vertices, 1))), clean.faces)
results = {"noisy": noisy, "umbrella ×10": laplacian_smoothing(noisy, alpha=0.5, iterations=10),
           "Taubin ×20": taubin_smoothing(noisy, iterations=20),
           "implicit t=1e-2": implicit_smoothing(noisy, 1e-2),
           "diffusion (auto t)": diffusion_smoothing(noisy)}
print("| smoother | curvature noise | volume change |")
print("|---|---|---|")
for name, m in results.items():
    print(f"| {name} | {curvature_noise(m):.3f} | {volume(m) / volume(noisy) - 1:+.2%} |")
render_comparison(list(results.values()), out / "smoothing.png", labels=list(results),
                  size=(220, 220), view=(30, -60),
                  values=[np.linalg.norm(m.vertices, axis=1) for m in results.values()])
print(f"wrote {out}/filtering.png, smoothing.png, weyl_lion.png")
