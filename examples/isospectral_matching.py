"""Isospectralization induces isometry ([Tutorial]; Cosmo et al. 2019): matching before/after.

A bumpy closed surface S and a non-isometric deformation T of it (anisotropic stretch and
a bend; same connectivity, so the ground-truth map is the identity).  S, rescaled to T's
spectrum, is deformed in its 10 smoothest Laplace–Beltrami modes until its first 30
Neumann eigenvalues are T's; before (the rescaled S) and after are matched to T by WKS
nearest neighbours, a functional map, ICP and ZoomOut (:func:`specgeo.correspondence.match`);
prints the misfit reduction, the Procrustes distance to T and the mean geodesic errors
(normalized by √area) side by side.  Measured: WKS 0.45 → 0.16, functional map
0.23 → 0.059, ICP 0.060 → 0.059, ZoomOut 0.035 → 0.061 (Procrustes distance 0.28 →
0.15): isospectralization makes the descriptor-driven maps much better and the refined
ones no better — ZoomOut on the original pair is already better than any map after.
The descriptor maps are sensitive: the same pair with another random jitter gave
0.25 → 0.16 (WKS) and 0.087 → 0.059 (functional map).

    python examples/isospectral_matching.py
"""

import numpy as np
import torch
from scipy.linalg import orthogonal_procrustes
from threadpoolctl import threadpool_limits

from specgeo import Mesh, cotan_laplacian, eigenbasis
from specgeo.correspondence import PointMap, evaluation, match
from specgeo.datasets import icosphere
from specgeo.inverse.isospectral import isospectralize

torch.set_num_threads(1)
base = icosphere(4)
v = base.vertices
bumps = np.array([[1, 0, 0], [-0.5, 0.8, 0.3], [-0.3, -0.6, 0.75], [0, 0, -1.0]])
bumps /= np.linalg.norm(bumps, axis=1)[:, None]
r = 1 + sum(a * np.exp(-((v - c) ** 2).sum(1) / 0.25) for a, c in zip([0.6, 0.4, 0.3, 0.2], bumps))
S = Mesh(v * r[:, None], base.faces)
w = S.vertices * [1.4, 1.0, 0.7]
w[:, 0] += 0.3 * w[:, 1] ** 2
T = Mesh(w, base.faces)
K = 30

with threadpool_limits(1, user_api="blas"):
    mu = eigenbasis(cotan_laplacian(T), K + 1).eigenvalues
    res = isospectralize(S, mu, modes=(10,), steps=40, progress=True)
    h = res.history["misfit"]
    print(f"isospectralization: {S.n_vertices} vertices, {len(h) - 1} iterations, "
          f"{res.seconds:.0f} s; misfit {h[0]:.2e} → {h[-1]:.2e} "
          f"({1 - h[-1] / h[0]:.1%} reduction), max |λ−μ|/μ "
          f"{res.initial_relative_error.max():.1%} → {res.relative_error.max():.2%}")
    truth = PointMap(np.arange(S.n_vertices), T.n_vertices)
    bt = eigenbasis(cotan_laplacian(T), 60)
    samples = np.random.default_rng(0).choice(S.n_vertices, 300, replace=False)
    before = Mesh(res.snapshots[0], S.faces)  # S rescaled to T's spectrum
    for name, src in (("before", before), ("isospectralized", res.mesh)):
        A, B = src.vertices - src.vertices.mean(0), T.vertices - T.vertices.mean(0)
        R = orthogonal_procrustes(A, B)[0]
        dist = np.linalg.norm(A @ R - B) / np.linalg.norm(B)
        print(f"  {name}: Procrustes distance to T {dist:.3f}")
        bs = eigenbasis(cotan_laplacian(src), 60)
        for method in ("wks", "fmap", "icp", "zoomout"):
            m = match(bs, bt, method=method, k=60)
            err = evaluation.geodesic_errors(T, m.pointmap, truth, samples, geodesic="heat")
            print(f"    {method:8s} mean geodesic error {err.mean():.4f} "
                  f"(hit rate at 0.05: {(err < 0.05).mean():.0%})")
