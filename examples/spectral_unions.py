"""Spectral unions of partial shapes (after Moschella et al., Eurographics 2022).

Cuts a shape into p parts (geodesic Voronoi cells, :func:`geodesic_cells`), estimates the
spectrum of their union from the parts alone (Dirichlet–Neumann bracketing,
:func:`union_spectrum`) and compares it with the true spectrum of the whole and with two
baselines (the sum-of-areas Weyl law, the largest part's spectrum); then scales a template
(another pose, in millimetres) to the union spectrum, localizes every part on it
(Hamiltonian spectrum alignment) and joins them (:func:`join_parts`).  Prints the tables of
docs/inverse.md and writes a PNG: the joined parts on the templates and the spectra.

* an articulated tube figure (specgeo.datasets.tube_poses): parts of pose 1, template pose 2;
* FAUST (../shared/data, if there): spectra on five bodies; parts of ``tr_reg_010``
  (subject 1, pose 0) localized on ``tr_reg_013`` (the same subject, pose 3).  The body is
  left–right symmetric and so are spectra: IoU is also given up to the mirror map (the
  template connectivity's reflection, measured on the standing ``tr_reg_000``).

    python examples/spectral_unions.py [OUT.png]
"""

import sys
from pathlib import Path

import numpy as np
import torch
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.figure import Figure
from scipy.spatial import cKDTree

from specgeo import Mesh, read_mesh
from specgeo.datasets import tube_poses
from specgeo.inverse import (cut_parts, geodesic_cells, join_parts, region_iou,
                             union_spectrum)
from specgeo.inverse.unions import _spectrum
from specgeo.operators import mass_matrix
from specgeo.viz import render

torch.set_num_threads(1)
torch.manual_seed(0)
K = 30
DATA = Path(__file__).resolve().parents[2] / "shared" / "data" / "faust"


def relative_error(estimate, truth):
    return float(np.mean(np.abs(estimate[1:] / truth[1:] - 1)))


def spectra_rows(name, full, counts):
    truth = _spectrum(full, K, "neumann", "lumped")
    for p in counts:
        parts = [m for m, _ in cut_parts(full, geodesic_cells(full, p))]
        u = union_spectrum(parts, K)
        largest = _spectrum(max(parts, key=lambda m: m.area), K, "neumann", "lumped")
        inside = bool(np.all(u.lower <= truth * (1 + 1e-9)) and np.all(truth <= u.upper * (1 + 1e-9)))
        print(f"| {name} | {p} | {relative_error(u.eigenvalues, truth):.3f} | "
              f"{relative_error(u.weyl, truth):.3f} | {relative_error(largest, truth):.3f} | "
              f"{relative_error(u.lower, truth):.3f} | {relative_error(u.upper, truth):.3f} | "
              f"{'yes' if inside else 'NO'} |", flush=True)


def localization(name, full, template, p, mirror=None):
    cut = cut_parts(full, geodesic_cells(full, p))
    parts = [m for m, _ in cut]
    joined = join_parts(template, parts, union=union_spectrum(parts, K))
    b = mass_matrix(joined.template, "lumped").diagonal()
    true_scale = np.sqrt(full.area / template.area)
    for i, (part, used) in enumerate(cut):
        truth = np.zeros(full.n_vertices, bool)
        truth[used] = True
        iou = region_iou(joined.memberships[i], truth, b)
        joint = region_iou(joined.regions[i], truth, b)
        line = (f"| {name} | {i} | {part.area / full.area:.1%} | {iou:.3f} | {joint:.3f} |")
        if mirror is not None:
            line += (f" {max(iou, region_iou(joined.memberships[i], truth[mirror], b)):.3f} | "
                     f"{max(joint, region_iou(joined.regions[i], truth[mirror], b)):.3f} |")
        print(line, flush=True)
    print(f"{name}: scale {joined.scale:.4g} (area ratio gives {true_scale:.4g}), "
          f"{joined.seconds:.0f} s", flush=True)
    return joined, parts, _spectrum(full, K, "neumann", "lumped")


bodies = {n: read_mesh(DATA / f"tr_reg_{n}.off") for n in ("000", "010", "013", "021", "032", "043")
          if (DATA / f"tr_reg_{n}.off").exists()}
print("| shape | part | area | IoU | IoU joined | IoU up to mirror | joined, up to mirror |"
      "\n|---|---|---|---|---|---|---|")
small = tube_poses(3, count=16)
cases = [("tube", *localization("tube", small[1], Mesh(small[2].vertices * 1e3, small[2].faces), 3),
          small[1])]
if {"000", "010", "013"} <= set(bodies):
    rest = bodies["000"]
    centre = np.median(rest.vertices[:, 0])
    mirror = cKDTree(rest.vertices).query(rest.vertices * [-1, 1, 1] + [2 * centre, 0, 0])[1]
    template = Mesh(bodies["013"].vertices * 1e3, bodies["013"].faces)
    cases.append(("FAUST", *localization("FAUST", bodies["010"], template, 3, mirror),
                  bodies["010"]))
else:
    print(f"{DATA} not found: FAUST skipped")

print("\n| shape | parts | union estimate | Weyl, Σ areas | largest part | merged Neumann | "
      "merged Dirichlet | bounds hold |\n|---|---|---|---|---|---|---|---|")
tubes = tube_poses(3, count=40)
spectra_rows(f"tube ({tubes[1].n_vertices} v)", tubes[1], (2, 3, 4, 6))
for n in ("010", "021", "032", "043"):
    if n in bodies:
        spectra_rows(f"FAUST {n}", bodies[n], (2, 3, 4, 6))

fig = Figure(figsize=(5 * len(cases), 8), dpi=100)
FigureCanvasAgg(fig)
axes = fig.subplots(2, len(cases), squeeze=False)
for col, (name, joined, parts, truth, full) in enumerate(cases):
    view = [(10, -90)] if full.n_vertices > 5000 else [(60, -90)]
    f = render(joined.template, joined.labels.astype(float), views=view, size=(420, 360),
               title=f"{name}: joined parts on the template (blue: none)", cmap="tab10", vmin=-1, vmax=9,
               colorbar=False)
    f.canvas.draw()
    axes[0, col].imshow(np.asarray(f.canvas.buffer_rgba()))
    axes[0, col].set_axis_off()
    ax = axes[1, col]
    j = np.arange(1, K + 1)
    ax.plot(j, truth, "k-", lw=2, label="true (whole shape)")
    ax.plot(j, joined.union.eigenvalues, "r--o", ms=3, label="union estimate")
    ax.plot(j, joined.union.weyl, "b:", label="Weyl, Σ areas")
    ax.fill_between(j, joined.union.lower, joined.union.upper, color="r", alpha=0.12,
                    label="Neumann / Dirichlet bounds")
    for i, part in enumerate(parts):
        ax.plot(j, _spectrum(part, K, "neumann", "lumped"), lw=0.8, color=f"C{i + 1}",
                label=f"part {i} (Neumann)")
    ax.set_ylim(0, 1.3 * truth[-1])
    ax.set_xlabel("j")
    ax.set_ylabel("λ_j")
    ax.set_title(f"{name}: spectra of {len(parts)} parts and their union")
    ax.legend(fontsize=7, loc="upper left")
fig.tight_layout()
out = sys.argv[1] if len(sys.argv) > 1 else "spectral_unions.png"
fig.savefig(out)
print(f"wrote {out}")
