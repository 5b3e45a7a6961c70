"""Heat-kernel tensor feature matching ([Zhong] §5.1, Zhong's thesis; references §8).

Direction convention as in :mod:`specgeo.correspondence.maps`: every map here goes
**source → target** (``indices[x] = T(x)``); feature pairs are ``(source vertex, target
vertex)`` rows.

**Tensor matching** (§5.1, Duchenne et al. 2011 on diffusion triangles).  Between feature
points, ``d_t = √(−4t log ĥ_t)`` with the normalized kernel
``ĥ_t(x, y) = h_t(x, y)/√(h_t(x, x) h_t(y, y))`` — Varadhan's formula: ``ĥ_t ≈ 4πt h_t`` and
``d_t →`` the geodesic distance as t → 0 (1 % median error at t = 4 ln10/λ₆₀ on the tube
figures), while ĥ ≤ 1 keeps it defined at every t; the paper's constant factor cancels in
the angles.  Each triple of features is a triangle with angle vector θ; a tuple of three
candidate matches ``((i₁,i₂), (j₁,j₂), (k₁,k₂))`` without conflicts gets the potential
``τ = exp(−‖θ_{i₁j₁k₁} − θ_{i₂j₂k₂}‖² / σ)`` (eq. 5.1.5, σ = the mean distance as in the
paper), only for triangles whose three kernels ĥ reach ``ε_h`` (default 1e-3: far values
of a truncated kernel are ripples).  ``64·N₁`` source triples are drawn at random and each
is paired with its nearest target triples in angle space (all orderings, k-d tree).  The
score ``Σ τ X_a X_b X_c`` (eq. 5.1.6) is maximized over soft assignments whose rows sum to
1 by the power iteration with ℓ1-normalized rows, ``X ← X ∘ ∇score(X)`` row-normalized —
by the Baum–Eagon inequality no step decreases the score — then discretized by the
Hungarian algorithm.  The **two-level hierarchy**: cluster centres are the local extrema of
the first two non-constant eigenfunctions (duplicates within ``spacing·√area`` dropped),
matched by the same tensor iteration; every centre pair scoring at least 80 % of the best
one of its row is allowed, each feature joins the centre of largest heat kernel, and the
feature tensor is restricted to candidate pairs in allowed clusters (the search-space
reduction of §5.1.2; here one restricted tensor rather than one per cluster).  The upper
level is skipped when it has fewer than 3 centres or no valid centre triangle (collinear
centres, as on a tube), as the paper allows.

Evaluation: :func:`~specgeo.correspondence.registration_evaluation.feature_error`
(eq. 5.1.8).
"""

from __future__ import annotations

from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp
from scipy.optimize import linear_sum_assignment
from scipy.sparse.csgraph import dijkstra
from scipy.spatial import cKDTree

from .._deprecation import deprecated_signature
from ..descriptors import hks
from ..descriptors.hks import LN10_4
from ..errors import IndexRangeError, InputError, SpectrumError
from ..filters import heat
from ..kernels.truncated import kernel_rows, zero_modes
from ..mesh.core import Mesh
from ..spectrum.basis import Basis
from .geodesic_sampling import edge_graph
from .heat_registration import default_time


def heat_kernel_distance(basis: Basis, points, t: float) -> tuple[np.ndarray, np.ndarray]:
    """``(d_t, ĥ_t)`` between ``points`` (P, P): the normalized kernel
    ``ĥ_t(x, y) = h_t(x, y) / √(h_t(x, x) h_t(y, y))`` (≤ 1 for the positive semi-definite
    heat kernel, ≈ ``4πt h_t`` as t → 0) and ``d_t = √(−4t log ĥ_t)`` (module docstring).

    Parameters
    ----------
    basis : Basis
        The eigenbasis (truncated heat kernel).
    points : array_like of int, shape (P,)
        Vertex indices.
    t : float
        Heat time, > 0, in squared mesh units.

    Returns
    -------
    d : numpy.ndarray, shape (P, P)
        ``d_t``, in mesh units (≈ the geodesic distance, Varadhan), 0 on the diagonal.
    h : numpy.ndarray, shape (P, P)
        ``ĥ_t``, in [0, 1].
    """
    p = np.asarray(points, np.int64)
    h = kernel_rows(basis, heat(float(t)), p)[:, p]
    h = 0.5 * (h + h.T)
    diag = np.sqrt(np.diag(h))
    h = np.clip(h / np.outer(diag, diag), 0.0, 1.0)
    with np.errstate(divide="ignore"):
        d = np.sqrt(-4 * t * np.log(np.maximum(h, 1e-300)))
    np.fill_diagonal(d, 0.0)
    return d, h


def _angles(d: np.ndarray, tri: np.ndarray, h: np.ndarray, eps: float):
    """Angle vectors (m, 3) of the triangles ``tri`` (m, 3) with side lengths from ``d``, and
    which are valid (a proper triangle, all three heat kernels ≥ eps)."""
    i, j, k = tri.T
    a, b, c = d[j, k], d[i, k], d[i, j]                # sides opposite i, j, k
    with np.errstate(divide="ignore", invalid="ignore"):
        cos = np.stack([(b * b + c * c - a * a) / (2 * b * c),
                        (a * a + c * c - b * b) / (2 * a * c),
                        (a * a + b * b - c * c) / (2 * a * b)], axis=1)
    ok = ((a + b > c) & (a + c > b) & (b + c > a) & (h[j, k] >= eps) & (h[i, k] >= eps)
          & (h[i, j] >= eps) & np.isfinite(cos).all(axis=1))
    return np.arccos(np.clip(np.nan_to_num(cos), -1, 1)), ok


@dataclass
class TensorProblem:
    """The sparse third-order tensor: entries ``(a, b, c)`` over candidate matches
    ``a = i₁·N₂ + i₂`` with values τ (eq. 5.1.5).

    Attributes
    ----------
    entries : numpy.ndarray of int, shape (E, 3)
        The flat match indices of each entry.
    values : numpy.ndarray, shape (E,)
        τ, the affinity of each entry.
    shape : tuple of int
        ``(N₁, N₂)``, the shape of an assignment X.
    """
    entries: np.ndarray
    values: np.ndarray
    shape: tuple

    def score(self, X: np.ndarray) -> float:
        """``Σ τ X_a X_b X_c`` (eq. 5.1.6)."""
        x = X.ravel()
        a, b, c = self.entries.T
        return float((self.values * x[a] * x[b] * x[c]).sum())

    def gradient(self, X: np.ndarray) -> np.ndarray:
        """``∂score/∂X`` (N₁, N₂)."""
        x = X.ravel()
        a, b, c = self.entries.T
        v = self.values
        g = (np.bincount(a, v * x[b] * x[c], x.size) + np.bincount(b, v * x[a] * x[c], x.size)
             + np.bincount(c, v * x[a] * x[b], x.size))
        return g.reshape(self.shape)


@deprecated_signature(renamed={"n_neighbours": "n_neighbors"})
def build_tensor(source_distances, target_distances, source_kernel, target_kernel, *,
                 candidates=None, n_triangles: int | None = None, n_neighbors: int = 8,
                 eps: float = 1e-3, seed: int = 0, max_target_triangles: int = 200_000
                 ) -> TensorProblem:
    """The heat kernel tensor from (N₁, N₁) and (N₂, N₂) feature distances ``d_t`` and
    normalized kernels (:func:`heat_kernel_distance`); ``candidates`` (N₁, N₂) bool
    restricts the matches (default all).

    Parameters
    ----------
    source_distances, target_distances : numpy.ndarray, shapes (N₁, N₁) and (N₂, N₂)
        Heat kernel distances ``d_t`` between the features.
    source_kernel, target_kernel : numpy.ndarray, same shapes
        Normalized heat kernels ``ĥ_t``.
    candidates : array_like of bool, shape (N₁, N₂), optional
        Allowed matches; default all.
    n_triangles : int, optional
        Random source triangles; default ``64·N₁``.
    n_neighbors : int, default 8
        Target triangles kept per source triangle (nearest in triangle angles).
    eps : float, default 1e-3
        Triangles with a normalized kernel below ``eps`` are discarded.
    seed : int, default 0
        Seed of the random triangles.
    max_target_triangles : int, default 200000
        Cap on the target triangles (a random subset beyond it).

    Returns
    -------
    TensorProblem
        The sparse affinity tensor.

    Raises
    ------
    InputError
        Fewer than 3 features per shape, ``candidates`` of the wrong shape, no valid
        triangle, or no entry left by the candidate restriction.
    """
    n1, n2 = len(source_distances), len(target_distances)
    if n1 < 3 or n2 < 3:
        raise InputError(f"tensor matching needs at least 3 features per shape, got {n1}, {n2}")
    allowed = np.ones((n1, n2), bool) if candidates is None else np.asarray(candidates, bool)
    if allowed.shape != (n1, n2):
        raise InputError(f"candidates must be ({n1}, {n2}), got {allowed.shape}")
    rng = np.random.default_rng(seed)
    m = 64 * n1 if n_triangles is None else int(n_triangles)
    src = np.array([rng.choice(n1, 3, replace=False) for _ in range(m)])
    tgt = np.array(np.meshgrid(*[np.arange(n2)] * 3, indexing="ij")).reshape(3, -1).T
    tgt = tgt[(tgt[:, 0] != tgt[:, 1]) & (tgt[:, 0] != tgt[:, 2]) & (tgt[:, 1] != tgt[:, 2])]
    if len(tgt) > max_target_triangles:
        tgt = tgt[rng.choice(len(tgt), max_target_triangles, replace=False)]
    th_s, ok_s = _angles(np.asarray(source_distances), src, np.asarray(source_kernel), eps)
    th_t, ok_t = _angles(np.asarray(target_distances), tgt, np.asarray(target_kernel), eps)
    src, th_s, tgt, th_t = src[ok_s], th_s[ok_s], tgt[ok_t], th_t[ok_t]
    if len(src) == 0 or len(tgt) == 0:
        raise InputError("no valid triangle: the heat kernels between features are below eps "
                         "(raise t or lower eps)")
    dist, nn = cKDTree(th_t).query(th_s, k=min(n_neighbors, len(tgt)))
    dist, nn = dist.reshape(len(src), -1), nn.reshape(len(src), -1)
    pairs_s = np.repeat(src, nn.shape[1], axis=0)                # (m·k, 3) source features
    pairs_t = tgt[nn.ravel()]                                    # (m·k, 3) target features
    keep = allowed[pairs_s, pairs_t].all(axis=1)
    d = dist.ravel()[keep]
    if not keep.any():
        raise InputError("no tensor entry survives the candidate restriction")
    sigma = d.mean() if d.mean() > 0 else 1.0
    entries = pairs_s[keep] * n2 + pairs_t[keep]
    return TensorProblem(entries, np.exp(-d ** 2 / sigma), (n1, n2))


@deprecated_signature(keyword_only=("iterations", "tol", "init"))
def power_iteration(tensor: TensorProblem, *, iterations: int = 100, tol: float = 1e-10,
                    init=None) -> tuple[np.ndarray, list[float]]:
    """Maximize ``score(X)`` over row-stochastic X by ``X ← X ∘ ∇score(X)`` with ℓ1 row
    normalization (Baum–Eagon: the score never decreases).

    Parameters
    ----------
    tensor : TensorProblem
        The affinity tensor.
    iterations : int, default 100
        Maximum number of iterations.
    tol : float, default 1e-10
        Stop when no entry of X changes by more than ``tol``.
    init : array_like, shape (N₁, N₂), optional
        A non-negative start; default uniform.

    Returns
    -------
    X : numpy.ndarray, shape (N₁, N₂)
        The row-stochastic soft assignment.
    scores : list of float
        The score before the first and after each iteration.

    Raises
    ------
    InputError
        ``init`` of the wrong shape or negative.
    """
    X = np.ones(tensor.shape) if init is None else np.array(init, dtype=np.float64)
    if X.shape != tensor.shape or (X < 0).any():
        raise InputError(f"init must be a non-negative {tensor.shape} array")

    def normalize(Y):
        s = Y.sum(axis=1, keepdims=True)
        return np.where(s > 0, Y / np.where(s > 0, s, 1.0), 0.0)

    X = normalize(X)
    history = [tensor.score(X)]
    for _ in range(iterations):
        new = normalize(X * tensor.gradient(X))
        done = np.abs(new - X).max() <= tol
        X = new
        history.append(tensor.score(X))
        if done:
            break
    return X, history


@dataclass
class FeatureMatch:
    """Matched features (the result of :func:`match_features`).

    Attributes
    ----------
    pairs : numpy.ndarray of int, shape (p, 2)
        (source vertex, target vertex) rows.
    confidence : numpy.ndarray, shape (p,)
        Their soft assignment values.
    info : dict
        Time, tensor size, iterations, score, centres.
    """
    pairs: np.ndarray
    confidence: np.ndarray
    info: dict = field(default_factory=dict)


@deprecated_signature(keyword_only=("rings",))
def local_extrema(mesh: Mesh, f, *, rings: int = 2) -> np.ndarray:
    """Vertices where ``f`` is strictly larger, or strictly smaller, than at every other
    vertex of their ``rings``-ring neighbourhood.

    Parameters
    ----------
    mesh : Mesh
        The mesh (its adjacency).
    f : array_like, shape (n,)
        A function on the vertices.
    rings : int, default 2
        Neighbourhood size.

    Returns
    -------
    numpy.ndarray of int
        The strict local maxima and minima.
    """
    f = np.asarray(f, dtype=np.float64)
    A = (mesh.adjacency + sp.eye(mesh.n_vertices)).tocsr()
    R = A
    for _ in range(rings - 1):
        R = (R @ A).tocsr()
    R = R.tocoo()
    off = R.row != R.col
    r, c = R.row[off], R.col[off]
    hi = np.full(mesh.n_vertices, -np.inf)
    lo = np.full(mesh.n_vertices, np.inf)
    np.maximum.at(hi, r, f[c])
    np.minimum.at(lo, r, f[c])
    return np.flatnonzero((f > hi) | (f < lo))


@deprecated_signature(keyword_only=("rings", "count"))
def hks_features(mesh: Mesh, basis: Basis, t: float | None = None, *, rings: int = 2,
                 count: int | None = None) -> np.ndarray:
    """Feature points: local maxima of ``HKS(·, t)`` over ``rings``-ring neighbourhoods (the
    paper's HKS features), strongest first, at most ``count``.

    Parameters
    ----------
    mesh : Mesh
        The mesh.
    basis : Basis
        Its eigenbasis.
    t : float, optional
        The HKS time; default :func:`default_time` of the basis.
    rings : int, default 2
        Neighbourhood size of the maxima.
    count : int, optional
        Most features returned; default all.

    Returns
    -------
    numpy.ndarray of int
        The feature vertices, largest HKS first (maxima above the median HKS only).
    """
    t = default_time(basis) if t is None else float(t)
    f = hks(basis, [t])[:, 0]
    ext = local_extrema(mesh, f, rings=rings)
    ext = ext[f[ext] > np.median(f)]                                # maxima, not minima
    return ext[np.argsort(-f[ext])][:count]


def _assign(X: np.ndarray, min_confidence: float):
    rows, cols = linear_sum_assignment(-X)
    keep = X[rows, cols] > min_confidence
    return rows[keep], cols[keep], X[rows, cols][keep]


def _centres(mesh: Mesh, basis: Basis, radius: float) -> np.ndarray:
    """Local extrema of φ₂, φ₃ (the first two non-constant eigenfunctions), duplicates
    closer than ``radius`` (edge geodesics) dropped."""
    z = zero_modes(basis)
    if basis.k < z + 2:
        raise SpectrumError("the hierarchy needs two non-constant eigenfunctions")
    phi = basis.eigenvectors
    cand = np.concatenate([local_extrema(mesh, phi[:, z], rings=2),
                           local_extrema(mesh, phi[:, z + 1], rings=2)])
    mag = np.maximum(np.abs(phi[cand, z]) / np.abs(phi[:, z]).max(),
                     np.abs(phi[cand, z + 1]) / np.abs(phi[:, z + 1]).max())
    g = edge_graph(mesh)
    kept = []
    for v in cand[np.argsort(-mag, kind="stable")]:
        if not kept or dijkstra(g, indices=int(v), limit=radius)[kept].min() > radius:
            kept.append(int(v))
    return np.array(kept, np.int64)


def _upper_level(source_basis, target_basis, cs, ct, fs, ft, t, options, iterations):
    """Allowed feature pairs (N₁, N₂) from matching the cluster centres ``cs``, ``ct``, or
    None when the upper level has to be skipped (fewer than 3 centres, or no valid centre
    triangle — e.g. collinear centres along a tube)."""
    if min(len(cs), len(ct)) < 3:
        return None
    (dcs, hcs), (dct, hct) = (heat_kernel_distance(source_basis, cs, t),
                              heat_kernel_distance(target_basis, ct, t))
    try:
        up = build_tensor(dcs, dct, hcs, hct, **options)
    except ValueError:
        return None
    Xc, _ = power_iteration(up, iterations=iterations)
    ok = Xc >= 0.8 * Xc.max(axis=1, keepdims=True)
    ok[Xc.max(axis=1) == 0] = True                         # a centre in no triangle
    cl_s = np.argmax(kernel_rows(source_basis, heat(t), cs)[:, fs], axis=0)
    cl_t = np.argmax(kernel_rows(target_basis, heat(t), ct)[:, ft], axis=0)
    return ok[cl_s[:, None], cl_t[None, :]]


@deprecated_signature(renamed={"n_neighbours": "n_neighbors"})
def match_features(source_basis: Basis, target_basis: Basis, source_features, target_features,
                   *, t: float | None = None, hierarchy: bool = False, source_mesh=None,
                   target_mesh=None, t_centres: float | None = None, spacing: float = 0.15,
                   n_neighbors: int = 8,
                   eps: float = 1e-3, iterations: int = 100, min_confidence: float = 0.0,
                   seed: int = 0) -> FeatureMatch:
    """Heat kernel tensor matching **source → target** of the feature vertices (module
    docstring; M. Zhong, *Harmonic Shape Analysis: From Fourier to Wavelets*, §5.1).

    Triangles of source features are compared with triangles of target features through
    their heat kernel distances; the leading eigenvector of the resulting sparse
    third-order affinity tensor (power iteration) is rounded to a one-to-one assignment.

    Parameters
    ----------
    source_basis, target_basis : Basis
        Eigenbases of the two shapes.
    source_features, target_features : array_like of int, shapes (N₁,) and (N₂,)
        Distinct feature vertices of each shape, at least 3 each.
    t : float, optional
        Heat time, > 0; default ``4 ln10 / λ_k`` of the source basis (the shortest time
        the basis resolves, [Study]'s t₁).
    hierarchy : bool, default False
        Add the upper level of cluster centres, whose matches restrict the candidate
        feature matches (needs ``source_mesh`` and ``target_mesh``).
    source_mesh, target_mesh : Mesh, optional
        The meshes, for ``hierarchy=True``.
    t_centres : float, optional
        Heat time of the centres; default 16 t (four times the diffusion length, the
        centres being far apart).
    spacing : float, default 0.15
        Minimum distance between centres, as a fraction of √area.
    n_neighbors : int, default 8
        Target triangles kept per source triangle (nearest in triangle angles).
    eps : float, default 1e-3
        Triangles whose normalized heat kernels between features fall below ``eps`` are
        discarded.
    iterations : int, default 100
        Maximum number of power iterations.
    min_confidence : float, default 0.0
        Pairs of soft assignment value ``≤ min_confidence`` are dropped (outliers).
    seed : int, default 0
        Seed of the random source triangles.

    Returns
    -------
    FeatureMatch
        ``pairs`` (p, 2) of (source vertex, target vertex), their ``confidence`` (p,) and
        ``info`` (time, tensor size, iterations, score, centres).

    Raises
    ------
    InputError
        Repeated features, fewer than 3 per shape, ``t ≤ 0``, ``hierarchy=True`` without
        meshes, or no valid triangle (raise ``t`` or lower ``eps``).
    IndexRangeError
        A feature vertex out of range.
    """
    fs, ft = np.asarray(source_features, np.int64), np.asarray(target_features, np.int64)
    for f, b, name in ((fs, source_basis, "source"), (ft, target_basis, "target")):
        if f.ndim != 1 or len(np.unique(f)) != len(f):
            raise InputError(f"{name}_features must be distinct vertex indices")
        if len(f) and (f.min() < 0 or f.max() >= b.n):
            raise IndexRangeError(f"a {name} feature is out of range [0, {b.n})")
    t = LN10_4 / source_basis.eigenvalues[-1] if t is None else float(t)
    if not t > 0:
        raise InputError(f"t must be positive, got {t}")
    ds, hs = heat_kernel_distance(source_basis, fs, t)
    dt, ht = heat_kernel_distance(target_basis, ft, t)
    info = {"t": t, "n_source": len(fs), "n_target": len(ft)}
    allowed = None
    if hierarchy:
        if not (isinstance(source_mesh, Mesh) and isinstance(target_mesh, Mesh)):
            raise InputError("hierarchy=True needs source_mesh and target_mesh")
        cs = _centres(source_mesh, source_basis, spacing * np.sqrt(source_mesh.area))
        ct = _centres(target_mesh, target_basis, spacing * np.sqrt(target_mesh.area))
        tc = 16 * t if t_centres is None else float(t_centres)
        allowed = _upper_level(source_basis, target_basis, cs, ct, fs, ft, tc,
                               dict(n_neighbors=n_neighbors, eps=eps, seed=seed), iterations)
        info.update(centres=(len(cs), len(ct)),
                    candidates=None if allowed is None else int(allowed.sum()))
    tensor = build_tensor(ds, dt, hs, ht, candidates=allowed, n_neighbors=n_neighbors,
                          eps=eps, seed=seed)
    X, history = power_iteration(tensor, iterations=iterations,
                                 init=None if allowed is None else allowed.astype(float))
    rows, cols, conf = _assign(X, min_confidence)
    info.update(entries=len(tensor.values), iterations=len(history) - 1, score=history[-1])
    return FeatureMatch(np.column_stack([fs[rows], ft[cols]]), conf, info)
