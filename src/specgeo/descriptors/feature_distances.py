"""Feature distances between point descriptors ([Study] eq. 27–28; references §5).

* HKS (eq. 27): ``d(x, y)² = ∫ ((HKS₁(x, t) − HKS₂(y, t)) / ∫_M HKS(·, t))² d log t``.
  [Study] writes one normalizer ``∫_M HKS(·, t)``; between two shapes each descriptor is
  divided by its own (``traces1``, ``traces2``, e.g. :func:`~specgeo.descriptors.heat_trace`,
  which equals ``∫_M HKS(·, t) dB`` exactly); ``traces2`` defaults to ``traces1``.
* WKS (eq. 28): ``d(x, y) = ∫ |WKS₁(x, e) − WKS₂(y, e)| / (WKS₁(x, e) + WKS₂(y, e)) de``,
  a term with both signatures 0 counting 0.

The integrals are trapezoid rules on the given grids, so both distances are weighted scipy
metrics (Minkowski p = 2 and Canberra) evaluated by :func:`pairwise`, row chunk by row
chunk: a full (n₁, n₂) matrix costs only its own memory (10k × 10k float64: 800 MB), and
``n_neighbors=…`` returns the nearest neighbours without ever holding it.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial.distance import cdist

from .._deprecation import deprecated_signature
from ..errors import InputError

#: entries of one distance block (row chunk × n₂): 2²³ float64 = 64 MB
BLOCK_ENTRIES = 1 << 23


def trapezoid_weights(x) -> np.ndarray:
    """Weights ``w`` with ``Σ_j w_j f(x_j)`` the trapezoid rule for ``∫ f dx``.

    Parameters
    ----------
    x : (q,) array_like
        A finite, strictly increasing grid of at least two points.

    Returns
    -------
    (q,) ndarray

    Raises
    ------
    InputError
        On any other grid.
    """
    x = np.asarray(x, dtype=np.float64)
    if x.ndim != 1 or len(x) < 2 or not np.isfinite(x).all() or not (np.diff(x) > 0).all():
        raise InputError("the integration grid must be a finite, strictly increasing 1-D "
                         "array of at least two values")
    dx = np.diff(x)
    return 0.5 * (np.concatenate([dx, [0.0]]) + np.concatenate([[0.0], dx]))


def _features(x, q: int, name: str) -> np.ndarray:
    a = np.asarray(x, dtype=np.float64)
    if a.ndim != 2 or a.shape[1] != q:
        raise InputError(f"{name} must be (n, {q}) (one column per grid value), got {a.shape}")
    if not np.isfinite(a).all():
        raise InputError(f"{name} has non-finite entries")
    return a


@deprecated_signature(renamed={"k": "n_neighbors"}, keyword_only=("n_neighbors",))
def pairwise(X, Y, metric: str = "euclidean", *, n_neighbors: int | None = None, **kwds):
    """Distances between the rows of X and Y by ``scipy.spatial.distance.cdist``, in row
    chunks of at most :data:`BLOCK_ENTRIES` entries.

    Parameters
    ----------
    X, Y : (n₁, d) and (n₂, d) array_like
        Finite feature rows.
    metric : str
        A ``cdist`` metric; ``**kwds`` are its keywords (e.g. ``w``).
    n_neighbors : int, optional
        Return only the nearest rows of Y for each row of X, in ``[1, n₂]``.

    Returns
    -------
    (n₁, n₂) ndarray, or (indices, distances)
        The full matrix (rows are X, as ``cdist``), or with ``n_neighbors = k`` two
        (n₁, k) arrays sorted by distance.

    Raises
    ------
    InputError
        On mismatched or non-finite rows, or a bad ``n_neighbors``.
    """
    k = n_neighbors
    X, Y = np.asarray(X, dtype=np.float64), np.asarray(Y, dtype=np.float64)
    if X.ndim != 2 or Y.ndim != 2 or X.shape[1] != Y.shape[1]:
        raise InputError(f"X and Y must be (n₁, d) and (n₂, d), got {X.shape} and {Y.shape}")
    if not (np.isfinite(X).all() and np.isfinite(Y).all()):
        raise InputError("X and Y must be finite")
    n1, n2 = len(X), len(Y)
    if k is not None and (int(k) != k or not 1 <= k <= n2):
        raise InputError(f"n_neighbors must be an integer in [1, {n2}], got {k}")
    rows = max(1, BLOCK_ENTRIES // max(n2, 1))
    out = (np.empty((n1, n2)) if k is None else
           (np.empty((n1, int(k)), dtype=np.int64), np.empty((n1, int(k)))))
    for s in range(0, n1, rows):
        block = cdist(X[s:s + rows], Y, metric, **kwds)
        if k is None:
            out[s:s + rows] = block
            continue
        idx = np.argpartition(block, int(k) - 1, axis=1)[:, :int(k)]
        d = np.take_along_axis(block, idx, axis=1)
        order = np.argsort(d, axis=1)
        out[0][s:s + rows] = np.take_along_axis(idx, order, axis=1)
        out[1][s:s + rows] = np.take_along_axis(d, order, axis=1)
    return out


@deprecated_signature(renamed={"k": "n_neighbors", "times": "t"}, keyword_only=("n_neighbors",))
def hks_distance(hks1, hks2, t, traces1, traces2=None, *, n_neighbors: int | None = None):
    """The HKS feature distance of [Study] eq. 27 (module docstring).

    Parameters
    ----------
    hks1, hks2 : (n₁, q) and (n₂, q) array_like
        HKS rows sampled at the heat times ``t``.
    t : (q,) array_like
        The positive heat times.
    traces1, traces2 : (q,) array_like
        Each descriptor's normalizer ∫_M HKS(·, t) (e.g. :func:`heat_trace`); ``traces2``
        defaults to ``traces1``.
    n_neighbors : int, optional
        As for :func:`pairwise`.

    Returns
    -------
    (n₁, n₂) ndarray, or (indices, distances)
        As :func:`pairwise`.

    Raises
    ------
    InputError
        On non-positive times or traces, or features that do not fit them.
    """
    t = np.asarray(t, dtype=np.float64)
    if t.ndim != 1 or not (t > 0).all():
        raise InputError("t must be a 1-D array of positive times")
    w = trapezoid_weights(np.log(t))
    q = len(t)
    tr1 = _features(np.reshape(traces1, (1, -1)), q, "traces1")[0]
    tr2 = tr1 if traces2 is None else _features(np.reshape(traces2, (1, -1)), q, "traces2")[0]
    if not ((tr1 > 0).all() and (tr2 > 0).all()):
        raise InputError("traces must be positive")
    a, b = _features(hks1, q, "hks1") / tr1, _features(hks2, q, "hks2") / tr2
    return pairwise(a, b, "minkowski", n_neighbors=n_neighbors, p=2, w=w)


@deprecated_signature(renamed={"k": "n_neighbors"}, keyword_only=("n_neighbors",))
def wks_distance(wks1, wks2, energies, *, n_neighbors: int | None = None):
    """The WKS feature distance of [Study] eq. 28 (module docstring).

    Parameters
    ----------
    wks1, wks2 : (n₁, q) and (n₂, q) array_like
        Non-negative WKS rows sampled at ``energies``.
    energies : (q,) array_like
        The increasing log-energy grid.
    n_neighbors : int, optional
        As for :func:`pairwise`.

    Returns
    -------
    (n₁, n₂) ndarray, or (indices, distances)
        As :func:`pairwise`.

    Raises
    ------
    InputError
        On negative values or features that do not fit the grid.
    """
    w = trapezoid_weights(energies)
    a, b = _features(wks1, len(w), "wks1"), _features(wks2, len(w), "wks2")
    if (a < 0).any() or (b < 0).any():
        raise InputError("WKS values must be non-negative")
    return pairwise(a, b, "canberra", n_neighbors=n_neighbors, w=w)


__all__ = ["hks_distance", "wks_distance", "pairwise", "trapezoid_weights", "BLOCK_ENTRIES"]
