"""GPS D2 histograms (Rustamov 2007, "Laplace–Beltrami eigenfunctions for deformation
invariant shape representation"; references §9).

The global point signature ``GPS(x) = (φ_i(x)/√λ_i)_{i≥2}`` embeds the surface in ℝ^d;
Euclidean distances in it are invariant to isometries and to the sign of each φ_i, and the
embedding is scale invariant (``φ → φ/s``, ``√λ → √λ/s``).  The shape descriptor is the
distribution of GPS distances between random surface points ("D2"), split by where the
points lie: the GPS domain is cut into ``shells`` spherical shells of equal width in
``[0, r_max]`` (points beyond ``r_max`` go to the last shell), and one histogram of
``bins`` bins on ``[0, 2 r_max]`` is kept per unordered pair of shells, normalized by the
total number of pairs — ``shells(shells+1)/2 × bins`` numbers.

Points are vertices drawn without replacement with probability proportional to their area
(``B·1``), from a fixed seed, so the descriptor is deterministic.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial.distance import pdist

from ..descriptors import gps
from ..errors import InputError

#: default ``r_max``: GPS norms of unit-area shapes with d = 15 lie mostly below this
#: (measured on the generated collection: median 0.60, 97th percentile 1.08)
R_MAX = 1.1
METRICS = ("l1", "l2", "chi2")


def d2_histograms(basis, d: int = 15, n_samples: int = 600, shells: int = 4, bins: int = 32,
                  r_max: float = R_MAX, seed: int = 0) -> np.ndarray:
    """The (shells(shells+1)/2, bins) GPS D2 histograms of a shape (module docstring)."""
    for name, v in (("d", d), ("n_samples", n_samples), ("shells", shells), ("bins", bins)):
        if int(v) != v or v < (2 if name == "n_samples" else 1):
            raise InputError(f"{name} must be a positive integer (n_samples ≥ 2), got {v}")
    if not (np.isfinite(r_max) and r_max > 0):
        raise InputError(f"r_max must be positive, got {r_max}")
    g = gps(basis, k=d)
    area = np.asarray(basis.mass.sum(axis=1)).ravel()
    if (area < 0).any() or not area.sum() > 0:
        raise InputError("vertex areas (row sums of the mass matrix) must be non-negative")
    rng = np.random.default_rng(seed)
    n = min(int(n_samples), int(np.count_nonzero(area)))
    pick = rng.choice(len(area), size=n, replace=False, p=area / area.sum())
    pts = g[pick]
    shell = np.minimum((np.linalg.norm(pts, axis=1) / r_max * shells).astype(int), shells - 1)
    i, j = np.triu_indices(n, 1)
    a, b = np.minimum(shell[i], shell[j]), np.maximum(shell[i], shell[j])
    pair = a * shells - a * (a - 1) // 2 + (b - a)  # index of (a ≤ b) in the upper triangle
    dist = np.minimum(pdist(pts) / (2 * r_max) * bins, bins - 1).astype(int)
    hist = np.bincount(pair * bins + dist, minlength=shells * (shells + 1) // 2 * bins)
    return hist.reshape(-1, bins) / len(i)


def distance(h1, h2, metric: str = "l1") -> float:
    """Distance between two histogram sets: ``l1`` (Σ|a − b|), ``l2`` or ``chi2``
    (``½ Σ (a − b)²/(a + b)``, empty bins skipped)."""
    if metric not in METRICS:
        raise InputError(f"metric must be one of {METRICS}, got {metric!r}")
    a, b = np.asarray(h1, dtype=np.float64).ravel(), np.asarray(h2, dtype=np.float64).ravel()
    if a.shape != b.shape:
        raise InputError(f"histogram shapes differ: {np.shape(h1)} and {np.shape(h2)}")
    if metric == "l1":
        return float(np.abs(a - b).sum())
    if metric == "l2":
        return float(np.linalg.norm(a - b))
    s = a + b
    nz = s > 0
    return float(0.5 * ((a[nz] - b[nz]) ** 2 / s[nz]).sum())


__all__ = ["d2_histograms", "distance", "R_MAX", "METRICS"]
