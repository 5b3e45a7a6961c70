"""Does one coefficient set α mean the same deformation on different poses?  A check of the
eigenfunction sign rule of specgeo.inverse.adversarial on the FAUST registrations in
../shared/data/faust (one connectivity, vertex i the same body point in every pose, ~1 m).

    python examples/spectral_attack_faust.py

For the first K = 20 non-constant eigenfunctions of tr_reg_000 and of every other
registration, the B-inner product ⟨φ_i^0, φ_i^j⟩ (a cosine, the vertices corresponding) is
measured.  Eigenfunctions that correspond (|cos| > 0.8) should get the same sign: the
fraction that do is printed for the canonical rule and for the eigensolver's raw signs,
with the displacement correlation of one universal α between the pose pairs.  Also checks
on copies scaled by 1e-3 and 1e4 that the perturbation basis scales exactly with the shape.
"""

import time
from pathlib import Path

import numpy as np

from specgeo import Mesh, cotan_laplacian, eigenbasis, read_mesh
from specgeo.inverse.adversarial import perturbation_basis, random_coefficients

DATA = Path(__file__).resolve().parents[2] / "shared" / "data" / "faust"
K = 20


def main():
    files = sorted(DATA.glob("tr_reg_*.off"))
    meshes = [read_mesh(f) for f in files]
    t0 = time.perf_counter()
    canon = [perturbation_basis(m, K) / m.area for m in meshes]  # B-orthonormal, signed
    print(f"{len(meshes)} registrations, {meshes[0].n_vertices} vertices; bases in "
          f"{time.perf_counter() - t0:.0f} s")
    op0 = cotan_laplacian(meshes[0])
    B = op0.mass
    raw = [eigenbasis(cotan_laplacian(m), K + 1, method="arpack").eigenvectors[:, 1:]
           for m in meshes]
    stats = {"canonical": [], "solver": []}
    for name, bases in (("canonical", canon), ("solver", raw)):
        for b in bases[1:]:
            cos = np.einsum("vi,vi->i", bases[0], B @ b)
            match = np.abs(cos) > 0.8
            stats[name].append((match.sum(), (cos[match] > 0).sum()))
    for name, rows in stats.items():
        m, agree = np.array(rows).sum(axis=0)
        print(f"{name:9s} signs: {agree}/{m} corresponding eigenfunction pairs agree "
              f"({agree / m:.3f}); {m / (K * (len(meshes) - 1)):.3f} of the pairs correspond")
    # one universal α on every pose: correlation of the displacement fields with pose 0's
    alpha = random_coefficients(K, 0.05, seed=0)
    for name, bases in (("canonical", canon), ("solver", raw)):
        d = [(b * m.area) @ alpha for b, m in zip(bases, meshes)]
        corr = [np.corrcoef(d[0].ravel(), x.ravel())[0, 1] for x in d[1:]]
        print(f"{name:9s} signs: displacement correlation with pose 0, median "
              f"{np.median(corr):.3f} (min {np.min(corr):.3f})")
    # scale: the basis is A·Φ, so it scales like the shape
    for s in (1e-3, 1e4):
        scaled = perturbation_basis(Mesh(s * meshes[0].vertices, meshes[0].faces), K)
        ref = canon[0] * meshes[0].area
        print(f"scale {s:g}: max |basis(sX) − s·basis(X)| / max|s·basis| = "
              f"{np.abs(scaled - s * ref).max() / np.abs(s * ref).max():.1e}")


if __name__ == "__main__":
    main()
