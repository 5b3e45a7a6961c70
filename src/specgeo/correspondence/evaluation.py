"""Evaluating correspondences ([Study] §IV; Princeton protocol, Kim et al. 2011).

* **geodesic error** of a point map ``T: X → Y`` against the truth ``T*``:
  ``e(x) = d_Y(T(x), T*(x)) / √area(Y)`` with exact polyhedral geodesics (pygeodesic, MMP)
  or, for speed, heat-method geodesics; optionally up to a known symmetry ``S`` of Y
  (``min(e, d_Y(T(x), S(T*(x))))`` — a left–right flip is then not an error);
* the **cumulative curve** (fraction of points with error ≤ ε for ε ∈ [0, 0.25]) and the
  **hit rate** at 0.25 (fraction of true positives: a match is true if ``e ≤ 0.25``);
* the **CMC** (cumulative match characteristic): for each point, the rank of its true
  match among all target vertices ordered by feature distance; CMC(r) = fraction of points
  whose true match is among the best ``r·n_Y`` candidates ([Study]: r = 1 %);
* the **eigenfunction error** ([Study] eq. 29) ``e(φ_i, φ̃_i) = mean_k ||φ_i(x_k)| − |φ̃_i(T*(x_k))||``;
* map quality: coverage, bijectivity against a reverse map, and edge-stretch smoothness.
"""

from __future__ import annotations

import numpy as np
from scipy.spatial.distance import cdist

from .._deprecation import deprecated_signature
from ..errors import InputError
from .maps import PointMap

THRESHOLDS = np.linspace(0.0, 0.25, 26)


def _check_pair(predicted: PointMap, truth: PointMap):
    if predicted.n_source != truth.n_source or predicted.n_target != truth.n_target:
        raise InputError(f"predicted {predicted} and ground truth {truth} differ in size")


def geodesic_errors(target_mesh, predicted: PointMap, truth: PointMap, samples=None, *,
                    symmetry: PointMap | None = None, geodesic: str = "exact") -> np.ndarray:
    """Normalized geodesic errors ``d_Y(T(x), T*(x)) / √area(Y)`` (the protocol of Kim, Lipman
    & Funkhouser, "Blended intrinsic maps", SIGGRAPH 2011).

    One single-source geodesic is computed per distinct true target vertex.

    Parameters
    ----------
    target_mesh : Mesh
        Y.
    predicted, truth : PointMap
        The map X → Y and the ground truth.
    samples : array_like of int, optional
        Source vertices evaluated (default all).
    symmetry : PointMap, optional
        A map Y → Y: the error is then the smaller of the errors to ``T*(x)`` and to its
        symmetric image.
    geodesic : ``"exact"`` or ``"heat"``
        pygeodesic's MMP, or the heat method (~1 % accurate and far faster).

    Returns
    -------
    (len(samples),) ndarray

    Raises
    ------
    InputError
        If the maps differ in size or do not point into the target mesh, or on another
        ``geodesic``.
    """
    from ..distances import ExactGeodesics, HeatGeodesicSolver

    _check_pair(predicted, truth)
    if predicted.n_target != target_mesh.n_vertices:
        raise InputError(f"the maps point into {predicted.n_target} vertices, the target mesh "
                         f"has {target_mesh.n_vertices}")
    x = np.arange(predicted.n_source) if samples is None else np.asarray(samples, np.int64)
    truths = [truth.indices[x]]
    if symmetry is not None:
        truths.append(symmetry.indices[truth.indices[x]])
    if geodesic == "exact":
        exact = ExactGeodesics(target_mesh)
        dist = lambda s, to: exact([s], to)  # noqa: E731  (MMP stops at the targets)
    elif geodesic == "heat":
        # one query per distinct true vertex: the backend with the faster solves
        solver = HeatGeodesicSolver(target_mesh, backend="cholespy")
        dist = lambda s, to: solver([s])[to]  # noqa: E731
    else:
        raise InputError(f"geodesic must be 'exact' or 'heat', got {geodesic!r}")
    pred = predicted.indices[x]
    err = np.full(len(x), np.inf)
    for t in truths:
        err[pred == t] = 0.0
        wrong = pred != t
        for s in np.unique(t[wrong]):
            sel = wrong & (t == s)
            err[sel] = np.minimum(err[sel], dist(s, pred[sel]))
    return err / np.sqrt(target_mesh.face_areas.sum())


def cumulative_curve(errors, thresholds=THRESHOLDS) -> tuple[np.ndarray, np.ndarray]:
    """The cumulative error curve: the fraction of points with error ≤ each threshold.

    Parameters
    ----------
    errors : array_like
    thresholds : array_like
        Default 0 … 0.25 in 26 steps.

    Returns
    -------
    thresholds, fractions : ndarray
    """
    e = np.asarray(errors, dtype=np.float64)
    th = np.asarray(thresholds, dtype=np.float64)
    return th, (e[:, None] <= th[None, :]).mean(axis=0)


@deprecated_signature(keyword_only=("threshold",))
def hit_rate(errors, *, threshold: float = 0.25) -> float:
    """Fraction of matches within a normalized geodesic error.

    Parameters
    ----------
    errors : array_like
    threshold : float

    Returns
    -------
    float
    """
    return float(np.mean(np.asarray(errors) <= threshold))


def match_ranks(source_features, target_features, truth: PointMap, samples=None, *,
                metric="euclidean", chunk: int = 512) -> np.ndarray:
    """For each sample x, the number of target vertices strictly closer in feature space than
    its true match ``T*(x)`` (0 = the true match is the nearest).

    Parameters
    ----------
    source_features, target_features : (n_X, q) and (n_Y, q) array_like
    truth : PointMap
        The ground truth X → Y.
    samples : array_like of int, optional
        Source vertices evaluated (default all).
    metric : str or callable
        A :func:`scipy.spatial.distance.cdist` metric name or a callable
        ``(F_x (c, q), F_Y (n, q)) → (c, n)`` distances (e.g. the [Study] feature distances).
    chunk : int
        Samples per distance block.

    Returns
    -------
    (len(samples),) ndarray of int

    Raises
    ------
    InputError
        If the features do not have one row per vertex.
    """
    fx = np.asarray(source_features, dtype=np.float64)
    fy = np.asarray(target_features, dtype=np.float64)
    fx, fy = (fx[:, None] if fx.ndim == 1 else fx), (fy[:, None] if fy.ndim == 1 else fy)
    if fx.shape[0] != truth.n_source or fy.shape[0] != truth.n_target:
        raise InputError("features must have one row per vertex of each shape")
    x = np.arange(truth.n_source) if samples is None else np.asarray(samples, np.int64)
    dist = metric if callable(metric) else (lambda a, b: cdist(a, b, metric))
    ranks = np.empty(len(x), np.int64)
    for c in range(0, len(x), chunk):
        xs = x[c:c + chunk]
        d = dist(fx[xs], fy)
        ranks[c:c + chunk] = (d < d[np.arange(len(xs)), truth.indices[xs]][:, None]).sum(axis=1)
    return ranks


@deprecated_signature(keyword_only=("fraction",))
def cmc(ranks, n_target: int, *, fraction: float = 0.01) -> float:
    """Cumulative match characteristic: the share of points whose true match is among the best
    ``max(1, round(fraction·n_target))`` candidates.

    Parameters
    ----------
    ranks : array_like of int
        From :func:`match_ranks`.
    n_target : int
    fraction : float
        In (0, 1].

    Returns
    -------
    float

    Raises
    ------
    InputError
        If ``fraction`` is outside (0, 1].
    """
    if not 0 < fraction <= 1:
        raise InputError(f"fraction must be in (0, 1], got {fraction}")
    return float(np.mean(np.asarray(ranks) < max(1, round(fraction * n_target))))


def cmc_curve(ranks, n_target: int, fractions=None) -> tuple[np.ndarray, np.ndarray]:
    """The CMC at each of several fractions.

    Parameters
    ----------
    ranks : array_like of int
    n_target : int
    fractions : array_like, optional
        Default 0.1 % … 10 % (30 log-spaced values).

    Returns
    -------
    fractions, cmc : ndarray
    """
    fr = np.geomspace(1e-3, 0.1, 30) if fractions is None else np.asarray(fractions, float)
    return fr, np.array([cmc(ranks, n_target, fraction=f) for f in fr])


def eigenfunction_errors(source_basis, target_basis, truth: PointMap, k: int | None = None):
    """The eigenfunction transfer errors of [Study] eq. 29,
    ``e_i = mean_x ||φ_i(x)| − |φ̃_i(T*(x))||`` (sign-free; eigenfunctions B-normalized on
    each shape).

    Parameters
    ----------
    source_basis, target_basis : Basis
    truth : PointMap
        The ground truth source → target.
    k : int, optional
        Eigenfunctions compared (default: the smaller basis).

    Returns
    -------
    (k,) ndarray

    Raises
    ------
    InputError
        If ``k`` exceeds a basis.
    """
    k = min(source_basis.k, target_basis.k) if k is None else k
    if k > min(source_basis.k, target_basis.k):
        raise InputError(f"k = {k} exceeds the bases ({source_basis.k}, {target_basis.k})")
    a = np.abs(source_basis.eigenvectors[:, :k])
    b = np.abs(target_basis.eigenvectors[truth.indices, :k])
    return np.abs(a - b).mean(axis=0)


def coverage(T: PointMap) -> float:
    """Share of target vertices hit by the map (1 for a surjection).

    Parameters
    ----------
    T : PointMap

    Returns
    -------
    float
    """
    return len(np.unique(T.indices)) / T.n_target


def bijectivity(T: PointMap, reverse: PointMap) -> float:
    """Share of source vertices x with ``reverse(T(x)) = x``.

    Parameters
    ----------
    T : PointMap
        X → Y.
    reverse : PointMap
        Y → X.

    Returns
    -------
    float

    Raises
    ------
    InputError
        If ``reverse`` does not go Y → X.
    """
    if reverse.n_source != T.n_target or reverse.n_target != T.n_source:
        raise InputError(f"{reverse} is not a reverse of {T}")
    return float(np.mean(reverse.indices[T.indices] == np.arange(T.n_source)))


def edge_stretch(source_mesh, target_mesh, T: PointMap) -> float:
    """Smoothness of a map: the median over source edges (i, j) of ``|T(i)T(j)| / |ij|``
    (Euclidean in the target, scaled by √(area_X / area_Y)); 1 for an isometry, large for a
    map that tears neighbourhoods apart.

    Parameters
    ----------
    source_mesh, target_mesh : Mesh
    T : PointMap
        source → target.

    Returns
    -------
    float
    """
    e = source_mesh.edges
    dx = np.linalg.norm(source_mesh.vertices[e[:, 0]] - source_mesh.vertices[e[:, 1]], axis=1)
    y = target_mesh.vertices[T.indices]
    dy = np.linalg.norm(y[e[:, 0]] - y[e[:, 1]], axis=1)
    scale = np.sqrt(source_mesh.face_areas.sum() / target_mesh.face_areas.sum())
    return float(np.median(dy * scale / dx))


@deprecated_signature(keyword_only=("threshold",))
def region_iou(membership, truth, weights=None, *, threshold: float = 0.5) -> float:
    """Intersection over union of ``membership > threshold`` and the boolean ``truth``, each
    vertex counted with its weight.

    Parameters
    ----------
    membership : (n,) array_like
        Soft membership (e.g. :attr:`LocalizationResult.membership`).
    truth : (n,) array_like of bool
    weights : (n,) array_like, optional
        Vertex weights, e.g. vertex areas (default 1).
    threshold : float
        Membership above it counts as in the region.

    Returns
    -------
    float
        In [0, 1].

    Raises
    ------
    InputError
        If the arrays differ in shape.
    """
    a = np.asarray(membership, dtype=np.float64) > threshold
    b = np.asarray(truth, dtype=bool)
    if a.shape != b.shape:
        raise InputError(f"membership and truth must have the same shape, got {a.shape}, "
                         f"{b.shape}")
    w = np.ones(a.shape) if weights is None else np.asarray(weights, dtype=np.float64)
    union = float(w[a | b].sum())
    return float(w[a & b].sum()) / union if union > 0 else 1.0
