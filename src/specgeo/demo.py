"""``specgeo demo``: the pipeline on generated shapes whose answers are known exactly.

1. Spectra: for a unit sphere, a flat torus, a Neumann rectangle and a Dirichlet disk, the
   first k eigenvalues with the consistent-FEM and the averaged mass beside the analytic
   values; the first eigenfunctions and the spectra as PNG files.
2. Filters: the heat kernel signature of an articulated tube figure at three times, and
   heat-method geodesics on the unit sphere against the exact great-circle distance.
3. Correspondence: a rest pose and a bent pose of the tube figure matched by functional
   maps and ZoomOut, scored against the known identity map, with a colour-transfer picture.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np

from . import datasets as ds
from .operators import cotan_laplacian
from .spectrum import eigenbasis

TOP = (70.0, -90.0)  # a view from above the plane in which the tube figures bend


def demo_shapes():
    """(name, mesh, boundary, exact eigenvalue function of k) for the demo."""
    return [
        ("sphere", ds.icosphere(4), "neumann", ds.sphere_eigenvalues),
        ("flat torus", ds.flat_torus(1.0, 1.0, 60), "neumann", ds.flat_torus_eigenvalues),
        ("rectangle 2x1", ds.rectangle(2.0, 1.0, 90), "neumann",
         lambda k: ds.rectangle_eigenvalues(k, 2.0, 1.0)),
        ("disk", ds.disk(1.0, 30), "dirichlet",
         lambda k: ds.disk_eigenvalues(k, boundary="dirichlet")),
    ]


def run_demo(out: Path, k: int = 25, echo=print) -> dict:
    """Run the demo, write pictures into ``out``, return the numbers as a dict."""
    from .viz import plot_spectrum, render_gallery

    out.mkdir(parents=True, exist_ok=True)
    say = echo or (lambda *_: None)
    results = {"out": str(out), "shapes": []}
    for name, mesh, boundary, exact_fn in demo_shapes():
        exact = exact_fn(k)
        computed = {m: eigenbasis(cotan_laplacian(mesh, mass=m, boundary=boundary), k)
                    for m in ("fem", "average")}
        rel = {m: _relative_error(b.eigenvalues, exact) for m, b in computed.items()}
        say(f"\n{name}: {mesh.n_vertices} vertices, {boundary} boundary, first {k} eigenvalues")
        say(f"{'i':>3} {'analytic':>12} {'FEM mass':>12} {'rel.err':>9} "
            f"{'averaged':>12} {'rel.err':>9}")
        for i in range(k):
            say(f"{i:>3} {exact[i]:12.6f} {computed['fem'].eigenvalues[i]:12.6f} "
                f"{_cell(rel['fem'][i])} {computed['average'].eigenvalues[i]:12.6f} "
                f"{_cell(rel['average'][i])}")
        slug = name.replace(" ", "_")
        basis = computed["fem"]
        gallery = out / f"{slug}_eigenfunctions.png"
        render_gallery(mesh, basis, list(range(min(8, k))), gallery,
                       labels=[f"φ{i}  λ={basis.eigenvalues[i]:.3f}" for i in range(min(8, k))])
        spectrum_png = out / f"{slug}_spectrum.png"
        plot_spectrum({"FEM mass": basis.eigenvalues,
                       "averaged mass": computed["average"].eigenvalues}, spectrum_png,
                      reference=exact, title=f"{name}: computed vs analytic")
        say(f"max relative error: FEM {np.nanmax(rel['fem']):.2e}, "
            f"averaged {np.nanmax(rel['average']):.2e}; wrote {gallery.name}, {spectrum_png.name}")
        results["shapes"].append({
            "name": name, "n_vertices": mesh.n_vertices, "boundary": boundary,
            "analytic": exact.tolist(),
            "eigenvalues": {m: b.eigenvalues.tolist() for m, b in computed.items()},
            "max_relative_error": {m: float(np.nanmax(r)) for m, r in rel.items()},
            "pictures": [str(gallery), str(spectrum_png)]})
    results["filters"] = _filters_demo(out, say)
    results["matching"] = _matching_demo(out, say)
    say(f"\npictures in {out.resolve()}")
    return results


def _filters_demo(out: Path, say) -> dict:
    """HKS on a tube figure; heat geodesics on the unit sphere vs great circles."""
    from .descriptors import hks, hks_times
    from .distances import heat_geodesic
    from .viz import render, render_gallery

    tube = ds.articulate(ds.tube_figure(count=32), angles=(0.7, -0.6))
    basis = eigenbasis(cotan_laplacian(tube), 100)
    times = hks_times(basis.eigenvalues, 100)[[10, 50, 90]]
    desc = hks(basis, times)
    hks_png = out / "tube_hks.png"
    render_gallery(tube, desc, [0, 1, 2], hks_png, cmap="viridis", ncols=3, view=TOP,
                   labels=[f"HKS  t = {t:.3g}" for t in times])
    sphere = ds.icosphere(5)
    d = heat_geodesic(sphere, [0])
    exact = np.arccos(np.clip(sphere.vertices @ sphere.vertices[0], -1.0, 1.0))
    rel = float(np.mean(np.abs(d[1:] - exact[1:]) / exact[1:]))
    geo_png = out / "sphere_heat_geodesic.png"
    render(sphere, d, geo_png, title=f"heat geodesics from vertex 0 "
                                     f"(mean error vs great circles {100 * rel:.2f} %)")
    say(f"\nfilters: HKS of a tube figure at t = {', '.join(f'{t:.3g}' for t in times)} "
        f"→ {hks_png.name}")
    say(f"heat geodesics on the unit sphere ({sphere.n_vertices} vertices): mean relative "
        f"error {100 * rel:.2f} % against great circles → {geo_png.name}")
    return {"hks_times": times.tolist(), "heat_geodesic_mean_relative_error": rel,
            "pictures": [str(hks_png), str(geo_png)]}


def _matching_demo(out: Path, say) -> dict:
    """Rest and bent pose of the tube figure: WKS, functional map, ZoomOut vs the truth."""
    from .correspondence import PointMap, evaluation
    from .correspondence.pipeline import match
    from .viz import render_map

    rest = ds.tube_figure(count=32)
    bent = ds.articulate(rest, angles=(0.7, -0.6))
    bases = [eigenbasis(cotan_laplacian(m), 60) for m in (rest, bent)]
    truth = PointMap.identity(rest.n_vertices)
    samples = np.arange(0, rest.n_vertices, 10)
    say(f"\nmatching a rest and a bent pose ({rest.n_vertices} vertices, truth = identity); "
        "normalized geodesic error on every 10th vertex")
    rows = {}
    for method in ("wks", "fmap", "zoomout"):
        r = match(bases[0], bases[1], method=method, k=60)
        err = evaluation.geodesic_errors(bent, r.pointmap, truth, samples)
        rows[method] = {"mean_geodesic_error": float(err.mean()),
                        "hit_rate": evaluation.hit_rate(err), "seconds": r.seconds}
        say(f"  {method:8s} mean error {err.mean():.4f}   hit rate (0.25) "
            f"{evaluation.hit_rate(err):.3f}   {r.seconds:.2f} s")
    png = out / "tube_zoomout_map.png"
    render_map(rest, bent, r.pointmap, png, views=[TOP],
               title="ZoomOut: colours carried from the rest pose to the bent pose")
    say(f"  → {png.name}")
    return {"methods": rows, "pictures": [str(png)]}


def _cell(relative_error: float) -> str:
    """A relative error for the table; "—" where none is defined (an exact value of 0)."""
    return f"{'—':>9}" if np.isnan(relative_error) else f"{relative_error:9.2e}"


def _relative_error(values, exact) -> np.ndarray:
    """|λ − λ*| / λ*, and NaN where the exact value is 0 (the constant mode)."""
    with np.errstate(divide="ignore", invalid="ignore"):
        return np.where(exact > 0, np.abs(values - exact) / np.where(exact > 0, exact, 1), np.nan)
