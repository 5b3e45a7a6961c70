"""Approximate eigenbasis by a reduced, locally supported function space.

After Nasikun, Brandt & Hildebrandt, *Fast Approximation of Laplace–Beltrami Eigenproblems*
(Computer Graphics Forum 37(5), SGP 2018), with an optional refinement by subspace iteration:

1. **Sampling**: m ≪ n vertices by Poisson-disk sampling (random-order dart throwing over the
   vertices with a :class:`scipy.spatial.cKDTree`): a vertex becomes a sample unless an
   earlier sample lies within ``r``.  ``r = 0.835·sqrt(A/m)`` (A the total mass, i.e. the
   area) gives about m samples, since random sequential packing covers ~55 % of the plane
   with the disks of radius r/2; r is rescaled and the sampling redone (at most twice) when
   the count is off by more than 10 %.
2. **Basis**: ``w_j(x) = ψ(|x − s_j| / ρ)`` with the compactly supported
   ``ψ(t) = (1 − t²)³`` (t < 1), ``ρ = radius_factor · sqrt(A/m)``, normalized to a
   partition of unity, ``u_j = w_j / Σ_i w_i``: the n×m prolongation ``U`` is sparse (about
   ``π radius_factor²`` ≈ 28 entries per row at the default 3) and contains the constants
   exactly, so the zero mode of a closed or Neumann problem is reproduced exactly.
   A partition of unity of radial functions reproduces constants but not linear functions,
   so its gradients carry an error that does *not* vanish as m grows at fixed overlap; a
   larger ``radius_factor`` lowers that floor, while ρ must stay small enough to resolve the
   k-th eigenfunction (measured on a 40k icosphere, k = 200: max eigenvalue error 1.1e-2,
   1.8e-3, 1.4e-3 for radius_factor 2, 3, 4 at m = 5k; 8.7e-3, 9.1e-4, 1.5e-4 at m = 10k).
   The cost grows with both (nnz(U) ∝ radius_factor²).
3. **Reduced problem**: ``(Uᵀ L U) x = λ (Uᵀ B U) x``, m×m sparse, solved by
   :func:`~specgeo.spectrum.eigenbasis` (dense below 800 samples, shift-invert Lanczos
   above); ``Φ = U X`` is B-orthonormal because X is ``UᵀBU``-orthonormal.  By the min–max
   principle (the space is a subspace of the mesh's), each approximate eigenvalue is ≥ the
   mesh eigenvalue of the same index.
4. **Refinement** (``refine_iterations ≥ 1``): factor ``L − σB`` once (σ < 0, as
   :func:`eigenbasis`), then repeat ``Y = (L − σB)⁻¹ B Y`` on a block of
   ``p = k + max(10, k/2)`` Ritz vectors of the reduced problem, each followed by a
   Rayleigh–Ritz step with (L, B).  Each iteration contracts the eigenvector error of pair i
   by about ``(λ_i − σ)/(λ_{p+1} − σ)`` (squared for the eigenvalue); measured: one
   iteration divides the eigenvalue error by ~15–30, two by ~100.  The cost is the
   factorization that the exact solver also needs plus p solves per iteration, so a refined
   basis is only ~2× faster than :func:`eigenbasis` (docs/accuracy.md, "Approximate mode").

Departures from the paper and its reference implementation (``a-nasikun/FastSpectrum``):

* distances are Euclidean in a k-d tree ball; the reference grows each support by Dijkstra
  over mesh edges (Euclidean distance to the sample, but only through vertices inside the
  ball), which keeps supports from jumping between nearby sheets of a surface.  On shapes
  with parts closer than ρ (thin plates, touching fingers) this implementation couples them
  and becomes less accurate; choose more samples there.
* the radial profile is the Wendland-like ``(1 − t²)³`` instead of the reference's cubic
  ``1 − 3t² + 2t³``; both have zero slope at the centre and at the support radius
  (``(1 − t²)³`` is C² there as well).
* the reduced problem uses the operator's own mass (any of specgeo's mass kinds); the
  reference uses the barycentric (lumped) mass.
* vertices a support does not reach (possible only far from every sample: isolated
  components) get the nearest sample's function with weight 1, so U has no zero row.
* the refinement step is not part of the 2018 method; it is plain subspace iteration with
  Rayleigh–Ritz (Saad, *Numerical Methods for Large Eigenvalue Problems*, §5.2) started from
  the reduced solution -- the idea the same authors develop, with a hierarchy of such
  spaces, in their later hierarchical subspace iteration method (Nasikun & Hildebrandt,
  ACM TOG 2022).  It makes the result converge to the exact eigenbasis.
* samples are Poisson-disk only (the reference also offers farthest-point and random
  sampling); ``seed`` fixes the dart-throwing order.
"""

from __future__ import annotations

import time

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp
from scipy.spatial import cKDTree
from threadpoolctl import threadpool_limits

from ..errors import ConvergenceError
from ..linalg import factorize
from ..operators.base import Operator
from .basis import Basis
from .eigen import default_shift, eigenbasis, fix_signs

DEFAULT_RADIUS_FACTOR = 3.0
PACKING = 0.835  # r = PACKING·sqrt(A/m) gives ≈ m Poisson-disk samples (random packing)


def default_samples(k: int, n: int) -> int:
    """``max(5 k, 200)`` samples, at most n/2 (see docs/accuracy.md, "Approximate mode")."""
    return int(min(max(5 * k, 200), n // 2))


def poisson_disk_samples(points: np.ndarray, m: int, area: float, *, seed: int = 0,
                         tree: cKDTree | None = None) -> tuple[np.ndarray, float]:
    """About ``m`` indices of ``points`` no two closer than r, and r (see module docstring)."""
    n = len(points)
    if m >= n:
        return np.arange(n), 0.0
    tree = tree or cKDTree(points)
    order = np.random.default_rng(seed).permutation(n)
    r = PACKING * np.sqrt(area / m)
    chosen: list = []
    for attempt in range(3):
        if attempt:
            r *= np.sqrt(len(chosen) / m)  # density ∝ 1/r²
        blocked = np.zeros(n, bool)
        chosen = []
        for i in order:
            if blocked[i]:
                continue
            chosen.append(i)
            blocked[tree.query_ball_point(points[i], r)] = True
        if abs(len(chosen) - m) <= 0.1 * m:
            break
    return np.sort(np.array(chosen, dtype=np.int64)), float(r)


def prolongation(points: np.ndarray, samples: np.ndarray, rho: float,
                 tree: cKDTree | None = None) -> sp.csr_matrix:
    """n×m partition-of-unity matrix ``U_ij = w_j(x_i) / Σ_l w_l(x_i)``, ``w = (1 − (d/ρ)²)³``."""
    n, m = len(points), len(samples)
    tree = tree or cKDTree(points)
    pairs = tree.sparse_distance_matrix(cKDTree(points[samples]), rho, output_type="ndarray")
    t2 = (pairs["v"] / rho) ** 2
    w = (1.0 - t2) ** 3
    keep = w > 0
    rows, cols, w = pairs["i"][keep], pairs["j"][keep], w[keep]
    total = np.bincount(rows, w, minlength=n)
    lost = np.flatnonzero(total <= 0)
    if len(lost):  # out of every support: the nearest sample's function
        _, near = cKDTree(points[samples]).query(points[lost])
        rows = np.concatenate([rows, lost])
        cols = np.concatenate([cols, near])
        w = np.concatenate([w, np.ones(len(lost))])
        total[lost] = 1.0
    return sp.csr_matrix((w / total[rows], (rows, cols)), shape=(n, m))


def _solve_deflated(Lr, Br, p: int, radius_factor: float):
    """Dense reduced solve that drops the null directions of a (near-)singular ``UᵀBU``.

    Supports as large as the shape (few samples, large radius_factor) make the partition of
    unity numerically dependent; the eigenproblem is then solved on the range of ``UᵀBU``.
    """
    w, v = np.linalg.eigh(Br.toarray())
    keep = w > 1e-12 * w.max()
    if keep.sum() < p:
        raise ValueError(f"the reduced basis has only {int(keep.sum())} independent functions "
                         f"for {p} eigenpairs: use more samples or a smaller radius_factor "
                         f"(now {radius_factor})")
    t = v[:, keep] / np.sqrt(w[keep])
    a = t.T @ (Lr @ t)
    vals, s = sla.eigh(0.5 * (a + a.T), subset_by_index=(0, p - 1))
    return vals, t @ s


def _rayleigh_ritz(L, B, Y: np.ndarray):
    """Ritz pairs of (L, B) on span(Y), ascending, vectors B-orthonormal."""
    ly, by = L @ Y, B @ Y
    a, g = Y.T @ ly, Y.T @ by
    try:
        vals, s = sla.eigh(0.5 * (a + a.T), 0.5 * (g + g.T))
    except np.linalg.LinAlgError:
        raise ConvergenceError("subspace iteration: the block lost rank") from None
    return vals, Y @ s


def approximate_eigenbasis(op: Operator, k: int, *, mesh_vertices, n_samples: int | None = None,
                           radius_factor: float = DEFAULT_RADIUS_FACTOR,
                           refine_iterations: int = 0, seed: int = 0, zero_tol: float = 1e-6,
                           backend: str = "auto") -> Basis:
    """Approximate first ``k`` eigenpairs of ``op`` (see module docstring).

    Parameters
    ----------
    op : the operator (stiffness, mass, constraints).
    k : number of eigenpairs.
    mesh_vertices : (n, 3) vertex positions (used for sampling and the basis supports only;
        for a mesh with an intrinsic metric, e.g. the flat torus, pass coordinates whose
        distances reflect that metric).
    n_samples : m, the reduced dimension (default :func:`default_samples`: 5 k, ≥ 200);
        must exceed k.  The Poisson-disk sampler returns m within about ±10 %.
    radius_factor : support radius ρ in units of ``sqrt(A/m)`` (default 3: about 28
        supports overlap at each vertex).  Larger is more accurate and slower (module
        docstring, step 2).
    refine_iterations : 0 (pure reduced solve, no factorization of the full matrix), or the
        number of subspace-iteration steps with a factorization of ``L − σB``.
    seed : seed of the sampling order.

    Returns a :class:`Basis` with the conventions of :func:`eigenbasis` (ascending, B-
    orthonormal, zero modes clamped, sign rule, zeros at constrained vertices) and
    ``info["method"] == "approximate"``.

    Example
    -------
    >>> from specgeo.datasets import icosphere
    >>> from specgeo.operators import cotan_laplacian
    >>> mesh = icosphere(5)
    >>> basis = approximate_eigenbasis(cotan_laplacian(mesh), 50, mesh_vertices=mesh.vertices)
    """
    t_start = time.perf_counter()
    pts_all = np.asarray(mesh_vertices, dtype=np.float64)
    if pts_all.ndim != 2 or pts_all.shape[0] != op.n:
        raise ValueError(f"mesh_vertices must be (n, d) with n = {op.n} (the operator's size), "
                         f"got {pts_all.shape}")
    if refine_iterations < 0:
        raise ValueError(f"refine_iterations must be ≥ 0, got {refine_iterations}")
    if radius_factor <= 0:
        raise ValueError(f"radius_factor must be > 0, got {radius_factor}")
    free = op.free
    nf = len(free)
    if not 1 <= k < nf:
        raise ValueError(f"k must be in [1, {nf - 1}] (below the number of free vertices), "
                         f"got {k}")
    m_req = default_samples(k, nf) if n_samples is None else int(n_samples)
    if not k < m_req <= nf:
        raise ValueError(f"n_samples must be in ({k}, {nf}] (more than k), got {m_req}")
    L, B = op.restricted()
    L, B = sp.csr_matrix(L), sp.csr_matrix(B)
    pts = pts_all[free]
    area = float(B.sum())
    timings = {}

    t0 = time.perf_counter()
    tree = cKDTree(pts)
    samples, r_sample = poisson_disk_samples(pts, m_req, area, seed=seed, tree=tree)
    if len(samples) <= k:  # the sampler came out short of k + 1: add the farthest vertices
        dist, _ = cKDTree(pts[samples]).query(pts)
        extra = np.argsort(-dist, kind="stable")[:m_req - len(samples)]
        samples = np.sort(np.concatenate([samples, extra]))
    m = len(samples)
    rho = radius_factor * np.sqrt(area / m)
    timings["sampling"] = time.perf_counter() - t0
    t0 = time.perf_counter()
    U = prolongation(pts, samples, rho, tree)
    timings["basis"] = time.perf_counter() - t0

    t0 = time.perf_counter()
    Ut = U.T.tocsr()
    Lr, Br = (Ut @ L @ U).tocsr(), (Ut @ B @ U).tocsr()
    p = min(m - 1, k + max(10, k // 2)) if refine_iterations else min(m - 1, k)
    try:
        reduced = eigenbasis(Operator(Lr, Br, op.kind, op.mass_kind, op.boundary), p,
                             zero_tol=zero_tol, backend=backend)
        vals, x = reduced.eigenvalues, reduced.eigenvectors
    except (np.linalg.LinAlgError, ConvergenceError):
        vals, x = _solve_deflated(Lr, Br, p, radius_factor)
    vecs = U @ x
    timings["reduced"] = time.perf_counter() - t0

    sigma = None
    if refine_iterations:
        t0 = time.perf_counter()
        sigma = default_shift(B)
        fac = factorize((L - sigma * B).tocsc(), backend=backend, spd=True)
        timings["factorization"] = time.perf_counter() - t0
        t0 = time.perf_counter()
        for _ in range(refine_iterations):
            # one BLAS thread for the triangular solves (as in eigen.py), all for Rayleigh–Ritz
            with threadpool_limits(1, user_api="blas"):
                vecs = fac.solve(np.ascontiguousarray(B @ vecs))
            vals, vecs = _rayleigh_ritz(L, B, vecs)
        timings["refine"] = time.perf_counter() - t0
    vals, vecs = vals[:k], vecs[:, :k]

    zero_scale = 4 * np.pi / area
    zero = np.abs(vals) <= zero_tol * zero_scale
    zero_raw = vals[zero].tolist()
    vals = np.where(zero, 0.0, vals)
    full = np.zeros((op.n, k))
    full[free] = fix_signs(vecs)
    info = dict(method="approximate", seconds=time.perf_counter() - t_start, timings=timings,
                n_samples=m, n_samples_requested=m_req, radius_factor=float(radius_factor),
                support_radius=float(rho), sample_radius=r_sample,
                nnz_per_row=U.nnz / max(1, U.shape[0]), refine_iterations=int(refine_iterations),
                subspace=int(p), sigma=sigma, seed=int(seed), n_zero=int(zero.sum()),
                zero_raw=zero_raw, zero_tol=zero_tol * zero_scale, kind=op.kind,
                mass_kind=op.mass_kind, boundary=op.boundary,
                n_constrained=int(op.constrained.sum()),
                reference="Nasikun, Brandt, Hildebrandt 2018 (SGP)")
    basis = Basis(vals, full, op.mass, info)
    basis.info["max_residual"] = float(basis.residuals(op)[~zero].max()) \
        if (~zero).any() else 0.0
    return basis
