"""Shape from eigenvalues *and* eigenfunctions versus eigenvalues alone.

Truth: a bumpy sphere (icosphere with 162 vertices, radius 1 + 0.15·(smooth bumps)); known:
its first k FEM eigenpairs.  The connectivity is known too, the geometry is not.

* eigenpairs → metric (``specgeo.inverse.metric.metric_from_eigenpairs``): Gauss–Newton on the
  edge lengths from an equilateral start; also with 0.1 % relative noise on Φ;
* eigenvalues alone → isospectralization (Cosmo et al. 2019, ``specgeo.inverse.isospectralize``,
  torch extra) from the unit sphere on the same connectivity.

Reports the mean relative edge-length error (and time) against k; writes a PNG of the curves.

Then the coordinates (``specgeo.inverse.embedding_from_eigenpairs``: that metric embedded
nearest a template) against isospectralization from the same template, mean per-vertex
error after rigid alignment (Kabsch), on the bumpy sphere (template: the unit sphere) and
on the generated tube figure bent at its two joints (232 vertices; template: the straight
rest pose, a near-isometric start that the eigenvalues barely tell apart).  Writes
OUT_coordinates.png (error against k) and OUT_poses.png (the tube: truth, template and both
recoveries at k = 30, coloured by the per-vertex error).

    python examples/shape_from_eigenpairs.py [OUT.png]
"""

import sys
import time
from pathlib import Path

import numpy as np

from specgeo.datasets import articulate, icosphere, tube_figure
from specgeo.inverse import embedding_from_eigenpairs, isospectralize
from specgeo.inverse.learned_hearing import rigid_align
from specgeo.inverse.metric import edge_lengths, metric_from_eigenpairs
from specgeo.mesh import Mesh
from specgeo.operators import cotan_laplacian
from specgeo.spectrum import eigenbasis
from specgeo.viz import plot_curves, render_comparison

out = sys.argv[1] if len(sys.argv) > 1 else "shape_from_eigenpairs.png"
sphere = icosphere(2)
x, y, z = sphere.vertices.T
truth = Mesh(sphere.vertices * (1 + 0.15 * (x * y + np.sin(2 * z)))[:, None], sphere.faces)
true_len = edge_lengths(truth)
basis = eigenbasis(cotan_laplacian(truth, mass="fem"), 41, method="dense")
rng = np.random.default_rng(0)
err = lambda lengths: float(np.mean(np.abs(lengths / true_len - 1)))  # noqa: E731
start = metric_from_eigenpairs(truth, basis.eigenvalues[:1], basis.eigenvectors[:, :1],
                               max_nfev=1).lengths                  # the equilateral start
print(f"equilateral start: {err(start):.3g}; unit sphere start: {err(edge_lengths(sphere)):.3g}")
ks = [3, 4, 5, 10, 20, 40]
rows = {"eigenpairs": [], "eigenpairs, 0.1 % noise on Φ": [],
        "eigenvalues alone (isospectralization)": []}
print("| k | eigenpairs | s | eigenpairs, 0.1 % noise | eigenvalues alone (isospectralization) "
      "| s | max eigenvalue error |")
print("|---|---|---|---|---|---|---|")
for k in ks:
    lam, phi = basis.eigenvalues[:k], basis.eigenvectors[:, :k]
    t0 = time.perf_counter()
    exact = err(metric_from_eigenpairs(truth, lam, phi).lengths)
    t_pairs = time.perf_counter() - t0
    noisy_phi = phi * (1 + 1e-3 * rng.standard_normal(phi.shape))
    noisy = err(metric_from_eigenpairs(truth, lam, noisy_phi).lengths)
    t0 = time.perf_counter()
    iso = isospectralize(sphere, lam, k=k, steps=40)
    t_iso = time.perf_counter() - t0
    alone = err(edge_lengths(iso.mesh))
    for key, v in zip(rows, (exact, noisy, alone)):
        rows[key].append(max(v, 1e-16))
    print(f"| {k} | {exact:.2e} | {t_pairs:.2f} | {noisy:.2e} | {alone:.2e} | {t_iso:.1f} | "
          f"{iso.relative_error.max():.1e} |")
plot_curves({key: (ks, v) for key, v in rows.items()}, out,
            xlabel="k (eigenpairs / eigenvalues known)",
            ylabel="mean relative edge-length error", logy=True,
            title="recovering the metric of a bumpy sphere (162 vertices)")
print(f"wrote {out}")


# ---------------------------------------------------------------- the coordinates
def vertex_error(X, target):
    return np.linalg.norm(rigid_align(X, target.vertices) - target.vertices, axis=1)


rest = tube_figure(count=10)
cases = {"bumpy sphere": (truth, sphere),
         "bent tube": (articulate(rest, angles=(0.6, -0.5)), rest)}
coordinate_curves, recovered = {}, {}
print("\n| shape | k | eigenpairs → coordinates | s | eigenvalues alone "
      "(isospectralization) | s |")
print("|---|---|---|---|---|---|")
for name, (target, template) in cases.items():
    n = target.n_vertices
    full = eigenbasis(cotan_laplacian(target, mass="fem"), n, method="dense")
    print(f"| {name} | start | {vertex_error(template.vertices, target).mean():.2e} | | | |")
    ks_c = [4, 10, 30, 100, n]
    pairs, alone = [], []
    for k in ks_c:
        lam, phi = full.eigenvalues[:k], full.eigenvectors[:, :k]
        t0 = time.perf_counter()
        res = embedding_from_eigenpairs(template, lam, phi)
        t_pairs = time.perf_counter() - t0
        pairs.append(max(vertex_error(res.mesh.vertices, target).mean(), 1e-16))
        iso_cell = "–", "–"
        if k <= 30:
            t0 = time.perf_counter()
            iso = isospectralize(template, lam, k=k, steps=40)
            alone.append(vertex_error(iso.mesh.vertices, target).mean())
            iso_cell = f"{alone[-1]:.2e}", f"{time.perf_counter() - t0:.1f}"
            recovered[name, k] = res.mesh, iso.mesh
        print(f"| {name} | {k} | {pairs[-1]:.2e} | {t_pairs:.2f} | {iso_cell[0]} | "
              f"{iso_cell[1]} |")
    coordinate_curves[f"{name}: eigenpairs"] = (ks_c, pairs)
    coordinate_curves[f"{name}: eigenvalues alone"] = (ks_c[:len(alone)], alone)
stem = Path(out).with_suffix("")
plot_curves(coordinate_curves, f"{stem}_coordinates.png",
            xlabel="k (eigenpairs / eigenvalues known)",
            ylabel="mean vertex error after rigid alignment", logx=True, logy=True,
            title="recovering the coordinates from a template")
target, template = cases["bent tube"]
pair_mesh, iso_mesh = recovered["bent tube", 30]
shown = [target, template, pair_mesh, iso_mesh]
errors = [np.zeros(target.n_vertices)] + [vertex_error(m.vertices, target) for m in shown[1:]]
aligned = [target] + [Mesh(rigid_align(m.vertices, target.vertices), m.faces) for m in shown[1:]]
render_comparison(aligned, f"{stem}_poses.png", values=errors, cmap="viridis", view=(90, -90),
                  labels=["truth (bent)", f"template (mean error {errors[1].mean():.2f})",
                          f"eigenpairs, k = 30 ({errors[2].mean():.1e})",
                          f"eigenvalues alone, k = 30 ({errors[3].mean():.2f})"],
                  title="tube figure: coordinates from the spectrum (colour: vertex error)")
print(f"wrote {stem}_coordinates.png, {stem}_poses.png")
