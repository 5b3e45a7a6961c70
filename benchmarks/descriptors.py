"""A full 100-scale HKS (and WKS) on a large mesh: specgeo vs pyFM, side by side.

Two measurements per mesh, in one process, medians of ``--repeats`` runs (round robin):

* **descriptor only** — the same eigenpairs (specgeo's) handed to ``specgeo.descriptors.hks``
  / ``wks`` and to pyFM's ``HKS_functions.HKS`` / ``WKS_functions.WKS`` with the same times
  and energies (the outputs are compared: they must agree to 1e-10 relative);
* **end to end** — from vertex / face arrays to the (n, 100) HKS: specgeo
  (``cotan_laplacian`` + ``eigenbasis`` + ``hks``) vs pyFM (``TriMesh.process`` +
  ``mesh_HKS``), both with k eigenpairs and lumped mass (pyFM's discretization).

Peak memory is the resident-set high-water mark increase of the call (see eigenbasis.py).
Run ``python benchmarks/descriptors.py --help``; ``--quick`` uses a 10k sphere.
"""

from __future__ import annotations

import argparse
import json
import statistics
import sys
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from eigenbasis import peak_memory, timed  # noqa: E402

from specgeo import descriptors as D  # noqa: E402
from specgeo.datasets import icosphere  # noqa: E402
from specgeo.mesh import Mesh  # noqa: E402
from specgeo.operators import cotan_laplacian  # noqa: E402
from specgeo.spectrum import eigenbasis  # noqa: E402


def specgeo_end_to_end(v, f, k, n_times):
    """pyFM's ``mesh_HKS`` convention: scaled, constant eigenfunction included."""
    basis = eigenbasis(cotan_laplacian(Mesh(v, f), mass="lumped"), k)
    return D.hks(basis, n_times=n_times, scaled=True, exclude_constant=False)


def pyfm_end_to_end(v, f, k, n_times):
    from pyFM.mesh import TriMesh
    from pyFM.signatures.HKS_functions import mesh_HKS
    mesh = TriMesh(v, f).process(k=k, intrinsic=False, verbose=False)
    return mesh_HKS(mesh, n_times, k=k)


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__.split("\n")[0])
    ap.add_argument("--subdiv", type=int, nargs="+", default=[7], help="icosphere levels "
                    "(7: 163 842 vertices; 6: 40 962)")
    ap.add_argument("-k", type=int, default=196, help="196 = spherical-harmonic degrees ≤ 13 "
                    "(a k inside an eigenspace makes the two libraries' HKS differ legitimately)")
    ap.add_argument("--n-times", type=int, default=100)
    ap.add_argument("--repeats", type=int, default=3)
    ap.add_argument("--quick", action="store_true", help="icosphere(5), k = 100, 2 repeats")
    ap.add_argument("--out", default=str(Path(__file__).with_name("descriptors_results.json")))
    a = ap.parse_args(argv)
    if a.quick:
        a.subdiv, a.k, a.repeats = [5], 100, 2
    from pyFM.signatures.HKS_functions import HKS
    from pyFM.signatures.WKS_functions import WKS

    rows = []
    for s in a.subdiv:
        m = icosphere(s)
        v, f = m.vertices, m.faces
        basis = eigenbasis(cotan_laplacian(m, mass="lumped"), a.k)
        times = D.hks_times(basis.eigenvalues, a.n_times)
        energies, sigma = D.wks_energies(basis.eigenvalues, a.n_times)
        lam, phi = basis.eigenvalues[1:], basis.eigenvectors[:, 1:]
        cases = {
            "hks/specgeo": lambda: D.hks(basis, times),
            "hks/pyfm": lambda: HKS(lam, phi, times),
            "wks/specgeo": lambda: D.wks(basis, energies, sigma=sigma),
            "wks/pyfm": lambda: WKS(lam, phi, energies, sigma, scaled=True),
            "end-to-end/specgeo": lambda: specgeo_end_to_end(v, f, a.k, a.n_times),
            "end-to-end/pyfm": lambda: pyfm_end_to_end(v, f, a.k, a.n_times),
        }
        runs = {name: [] for name in cases}
        outputs = {}
        for _ in range(a.repeats):
            for name, fn in cases.items():
                outputs[name], sec = timed(fn)
                runs[name].append(sec)
        peaks = {name: peak_memory(fn) for name, fn in cases.items()}
        for kind in ("hks", "wks", "end-to-end"):
            ref = outputs[f"{kind}/pyfm"]
            diff = float(np.abs(outputs[f"{kind}/specgeo"] - ref).max() / np.abs(ref).max())
            t = {lib: statistics.median(runs[f"{kind}/{lib}"]) for lib in ("specgeo", "pyfm")}
            mem = {lib: (peaks[f"{kind}/{lib}"] or (float("nan"),))[0] / 2**20
                   for lib in ("specgeo", "pyfm")}
            rows.append(dict(n=m.n_vertices, k=a.k, case=kind, specgeo_s=t["specgeo"],
                             pyfm_s=t["pyfm"], ratio=t["pyfm"] / t["specgeo"],
                             specgeo_mb=mem["specgeo"], pyfm_mb=mem["pyfm"], max_rel_diff=diff))
            print(f"n={m.n_vertices:7d} k={a.k} {kind:11s} specgeo {t['specgeo']:8.3f} s "
                  f"pyFM {t['pyfm']:8.3f} s  ratio {t['pyfm'] / t['specgeo']:5.2f}×  "
                  f"peak {mem['specgeo']:7.0f} / {mem['pyfm']:7.0f} MB  diff {diff:.1e}",
                  flush=True)
    Path(a.out).write_text(json.dumps({"repeats": a.repeats, "rows": rows}, indent=2))


if __name__ == "__main__":
    main()
