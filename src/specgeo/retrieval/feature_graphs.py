"""Bag of feature graphs (Zhong, [Zhong] §5.3.2–5.3.3; references §9).

Instead of integrating word frequencies over every point (Shape Google), a few feature
points ``F`` — here the local maxima of the HKS at one time over ``rings``-ring
neighbourhoods (Sun, Ovsjanikov, Guibas 2009) — are soft-assigned to a vocabulary, and
each word ``W_i`` gets the weighted heat-kernel graph on the features

    ``G_i(x, y) = θ_i(x) θ_i(y) h_t(x, y)``,   ``x, y ∈ F``,

whose six largest eigenvalues ``S_i(M)`` summarize it; ``d(M₁, M₂) = Σ_i ‖S_i(M₁) − S_i(M₂)‖``.
``G_i = D_i H D_i`` with ``D_i = diag(θ_i)`` and ``H`` positive semi-definite, so the
eigenvalues are real and ≥ 0; a shape with fewer than six features pads with zeros.
Multiplying ``h_t`` by the area and taking ``t`` relative to ``1/λ₂`` (as the index does)
makes the descriptor scale invariant.
"""

from __future__ import annotations

import numpy as np
import scipy.sparse as sp

from .._deprecation import deprecated_signature
from ..errors import InputError

N_EIG = 6


def hks_extrema(adjacency, values, rings: int = 2, max_features: int = 50) -> np.ndarray:
    """Vertices whose value exceeds that of every other vertex within ``rings`` rings,
    the ``max_features`` largest first."""
    A = sp.csr_matrix(adjacency)
    v = np.asarray(values, dtype=np.float64)
    if A.shape != (len(v), len(v)) or v.ndim != 1 or not np.isfinite(v).all():
        raise InputError("adjacency must be (n, n) and values a finite (n,) array")
    if int(rings) != rings or rings < 1 or int(max_features) != max_features or max_features < 1:
        raise InputError(f"rings and max_features must be positive integers, got {rings}, "
                         f"{max_features}")
    hood = (A + sp.eye(len(v), format="csr")).astype(bool)
    reach = hood
    for _ in range(int(rings) - 1):
        reach = (reach @ hood).astype(bool)
    reach = (reach - sp.eye(len(v), format="csr").astype(bool)).tocsr()
    reach.eliminate_zeros()
    rows = np.repeat(np.arange(len(v)), np.diff(reach.indptr))
    best = np.full(len(v), -np.inf)
    np.maximum.at(best, rows, v[reach.indices])
    peaks = np.flatnonzero(v > best)
    return peaks[np.argsort(-v[peaks], kind="stable")][: int(max_features)]


@deprecated_signature(renamed={"n_eig": "k"})
def feature_graph_spectra(theta, heat, k: int = N_EIG) -> np.ndarray:
    """``S`` (V, k): the ``k`` largest eigenvalues (descending) of each
    ``G_i = diag(θ_i) H diag(θ_i)``, from the (|F|, V) soft assignment ``theta`` of the
    features and their (|F|, |F|) heat kernel ``heat``."""
    th = np.asarray(theta, dtype=np.float64)
    H = np.asarray(heat, dtype=np.float64)
    if th.ndim != 2 or H.shape != (len(th), len(th)):
        raise InputError(f"theta must be (f, V) and heat (f, f); got {th.shape}, {H.shape}")
    if not (np.isfinite(th).all() and np.isfinite(H).all()):
        raise InputError("theta and heat must be finite")
    if np.abs(H - H.T).max() > 1e-10 * max(np.abs(H).max(), 1e-300):
        raise InputError("the heat kernel matrix must be symmetric")
    G = th.T[:, :, None] * H[None] * th.T[:, None, :]          # (V, f, f)
    ev = np.linalg.eigvalsh(0.5 * (G + G.transpose(0, 2, 1)))[:, ::-1]
    out = np.zeros((th.shape[1], int(k)))
    m = min(int(k), len(th))
    out[:, :m] = ev[:, :m]
    return out


def distance(S1, S2) -> float:
    """``Σ_i ‖S_i(M₁) − S_i(M₂)‖₂`` over the words (rows)."""
    a, b = np.asarray(S1, dtype=np.float64), np.asarray(S2, dtype=np.float64)
    if a.shape != b.shape or a.ndim != 2:
        raise InputError(f"descriptors must be equal (V, k) arrays, got {a.shape}, {b.shape}")
    return float(np.linalg.norm(a - b, axis=1).sum())


__all__ = ["hks_extrema", "feature_graph_spectra", "distance", "N_EIG"]
