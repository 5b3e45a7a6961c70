"""Coordinates of a FAUST body from its eigenpairs (``specgeo.inverse.embedding_from_eigenpairs``)
against eigenvalues alone (``specgeo.inverse.isospectralize``), from the same template.

Target: tr_reg_017 (6 890 vertices, metres); its first k FEM eigenpairs are known, with the
shared FAUST connectivity.  Templates: tr_reg_000 (another subject in another pose), and the
target's own low-pass shape ``Φ_c Φ_cᵀ B X`` from its first c = 30 spectral coefficients
("eigenpairs plus a few known coordinate coefficients").  Reports the mean per-vertex error
after rigid alignment (Kabsch), the mean relative edge-length error of the recovered metric
and the time.  The machine is shared: times are indicative.

    python benchmarks/embedding_faust.py [K ...]        (default 10 30)
"""

import sys
import time
import warnings
from pathlib import Path

import numpy as np

from specgeo.errors import SpecgeoWarning
from specgeo.inverse import embedding_from_eigenpairs, isospectralize
from specgeo.inverse.learned_hearing import rigid_align
from specgeo.inverse.metric import edge_lengths
from specgeo.mesh import Mesh, read_mesh
from specgeo.operators import cotan_laplacian
from specgeo.spectrum import eigenbasis

FAUST = Path(__file__).resolve().parents[1] / ".." / "shared" / "data" / "faust"
ks = [int(a) for a in sys.argv[1:]] or [10, 30]
truth = read_mesh(FAUST / "tr_reg_017.off")
op = cotan_laplacian(truth, mass="fem")
basis = eigenbasis(op, max(max(ks), 30))
true_lengths = edge_lengths(truth)
low = basis.eigenvectors[:, :30]
templates = {"tr_reg_000": read_mesh(FAUST / "tr_reg_000.off"),
             "low-pass c = 30": Mesh(low @ (low.T @ (op.mass @ truth.vertices)), truth.faces)}


def vertex_error(X):
    return float(np.linalg.norm(rigid_align(X, truth.vertices) - truth.vertices, axis=1).mean())


print("| template | k | method | mean vertex error (m) | mean edge-length error | s |")
print("|---|---|---|---|---|---|")
for name, template in templates.items():
    print(f"| {name} | – | start | {vertex_error(template.vertices):.4f} | "
          f"{np.mean(np.abs(edge_lengths(template) / true_lengths - 1)):.3g} | |", flush=True)
    for k in ks:
        lam, phi = basis.eigenvalues[:k], basis.eigenvectors[:, :k]
        t0 = time.perf_counter()
        with warnings.catch_warnings(record=True) as caught:
            warnings.simplefilter("always", SpecgeoWarning)
            res = embedding_from_eigenpairs(template, lam, phi)
        seconds = time.perf_counter() - t0
        flag = " (warned: lengths not embedded)" if caught else ""
        print(f"| {name} | {k} | eigenpairs{flag} | {vertex_error(res.mesh.vertices):.4f} | "
              f"{np.mean(np.abs(res.lengths / true_lengths - 1)):.3g} | {seconds:.0f} |",
              flush=True)
        t0 = time.perf_counter()
        iso = isospectralize(template, lam, k=k, steps=40)
        print(f"| {name} | {k} | eigenvalues alone | {vertex_error(iso.mesh.vertices):.4f} | "
              f"{np.mean(np.abs(edge_lengths(iso.mesh) / true_lengths - 1)):.3g} | "
              f"{time.perf_counter() - t0:.0f} |", flush=True)
