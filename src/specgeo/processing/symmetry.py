"""Intrinsic symmetry from the sign patterns of the GPS embedding (Ovsjanikov, Sun & Guibas
2008, "Global intrinsic symmetries of shapes"; references §7; [Zhong] §3.2).

An intrinsic symmetry T (an isometry of the shape onto itself) commutes with the
Laplace–Beltrami operator, so every eigenfunction of a simple (non-repeated) eigenvalue is
either even or odd under it: ``φ_i ∘ T = s_i φ_i`` with ``s_i = ±1``.  In the global point
signature ``GPS(x) = (φ_i(x)/√λ_i)_i`` the symmetry becomes the reflection
``S = diag(s)``: ``GPS(T(x)) = S·GPS(x)``.  So

1. keep the eigenfunctions whose eigenvalue is simple (relative gap to both neighbours
   ≥ ``min_gap``); the first ``k_search`` of them are searched, the first ``check`` score;
2. search sign vectors s by beam search, one eigenfunction at a time (keeping the ``beam``
   best non-trivial prefixes; the all-plus prefix, the identity, is always kept but never
   returned).  The candidate map is ``T(x) = argmin_y ‖S·φ(x) − φ(y)‖`` on sample points
   (a k-d tree over all y); its score is how far it is from carrying each checked
   eigenfunction to ±itself: ``mean_i |corr(φ_i∘T, φ_i) − t_i| / 2`` with the target
   ``t_i = s_i`` for the searched eigenfunctions and ``±1`` (the nearer) for the others;
3. each of the best ``candidates`` sign maps (nearest neighbours in the signed GPS) is
   refined by spectral ICP on the sample points — Procrustes fit of an orthogonal C with
   ``Φ[T] ≈ Φ C``, then ``T`` = nearest neighbours of ``Φ C`` — and the smallest final
   residual wins, among the maps that are not the identity (trace C ≤ k_refine − 2); the
   map of every vertex comes from the winner's C.

Measured on FAUST (docs/processing.md): scoring by the plain nearest-neighbour distance of
the reflected GPS (the paper's criterion) prefers flipping one high eigenfunction, hence the
consistency score of step 2; the refinement of step 3 brings the mean geodesic error on
tr_reg_000 from 0.03 to 0.02 (of √area).  Poses that break the isometry — eigenfunctions
beyond the tenth no longer even or odd — can fail (tr_reg_024).
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from scipy.linalg import orthogonal_procrustes
from scipy.spatial import cKDTree

from .._deprecation import deprecated_signature
from ..errors import InputError, SpectrumError
from ..filters import gps
from ..kernels.truncated import embedding, zero_modes
from ..mesh.core import Mesh
from ..operators.cotangent import cotan_laplacian
from ..spectrum import Basis, eigenbasis
from ._common import check_k


@dataclass(frozen=True)
class Symmetry:
    """A detected intrinsic symmetry.

    Attributes
    ----------
    map : (n,) ndarray of int
        The vertex map T (an involution up to the discretization).
    signs : ndarray
        The sign of each selected eigenfunction.
    indices : ndarray
        Their indices in the basis.
    score : float
        The score of the sign vector (0 = the reflected GPS embedding falls exactly on
        itself).
    """

    map: np.ndarray
    signs: np.ndarray
    indices: np.ndarray
    score: float


@deprecated_signature(renamed={"dims": "count"})
def simple_eigenvalues(basis: Basis, count: int, min_gap: float = 0.02) -> np.ndarray:
    """Indices of up to ``count`` non-zero eigenvalues whose relative gap to both neighbours
    is at least ``min_gap`` (their eigenfunctions are even or odd under a symmetry)."""
    lam = basis.eigenvalues
    nz = zero_modes(basis)
    gap = np.diff(lam) / np.maximum(lam[1:], 1e-300)
    ok = np.ones(len(lam), bool)
    ok[:nz] = False
    ok[:-1] &= gap >= min_gap
    ok[1:] &= gap >= min_gap
    ok[-1] = False                                     # its upper neighbour is unknown
    return np.flatnonzero(ok)[:count]


def _gps(basis: Basis, idx: np.ndarray) -> np.ndarray:
    return embedding(basis, gps())[:, idx]


def _score(e: np.ndarray, w: np.ndarray, pts: np.ndarray, tree: cKDTree, signs: np.ndarray):
    """Consistency of the map ``T = NN(S·e)`` on the sample points: each checked
    eigenfunction should be carried to ±itself, ``corr(φ_i∘T, φ_i) = s_i`` (the sign for the
    searched ones, either sign for the others); returns ``mean |corr − target| / 2`` ∈ [0, 1]."""
    d = len(signs)
    T = tree.query(e[pts, :d] * signs)[1]
    a, b = e[T], e[pts]
    corr = np.einsum("pi,p,pi->i", a, w, b) / np.sqrt(np.einsum("pi,p,pi->i", a, w, a)
                                                     * np.einsum("pi,p,pi->i", b, w, b))
    target = np.r_[signs, np.where(corr[d:] < 0, -1.0, 1.0)]
    return float(np.abs(corr - target).mean() / 2)


def sign_candidates(basis: Basis, k_search: int = 12, *, check: int = 30, beam: int = 8,
                    sample: int = 1000, min_gap: float = 0.02, seed: int = 0):
    """Non-trivial sign vectors ranked by score (step 2 of the module docstring).

    The first ``k_search`` simple eigenfunctions are searched; the first ``check`` simple ones
    (≥ k_search) score a candidate.  Returns ``(indices, [(score, signs), …])``: the eigenpair
    indices searched and up to ``beam`` candidates, best first."""
    k_search = check_k(k_search, "k_search")
    simple = simple_eigenvalues(basis, max(k_search, check_k(check, "check")), min_gap)
    if len(simple) < 2:
        raise SpectrumError(f"only {len(simple)} simple eigenvalues (min_gap={min_gap}); compute "
                         "more eigenpairs or lower min_gap")
    idx = simple[:k_search]
    e = basis.eigenvectors[:, simple] * np.sqrt(float(basis.mass.sum()))
    rng = np.random.default_rng(seed)
    pts = rng.choice(basis.n, size=min(check_k(sample, "sample"), basis.n), replace=False)
    w = np.asarray(basis.mass.sum(axis=1)).ravel()[pts]
    keep = [np.zeros(0)]                               # the all-plus prefix comes first
    for d in range(1, len(idx) + 1):
        tree = cKDTree(e[:, :d])
        scored = [(_score(e, w, pts, tree, np.r_[prefix, s]), np.r_[prefix, s])
                  for j, prefix in enumerate(keep) for s in (1.0, -1.0)
                  if not (j == 0 and s > 0)]           # all-plus: re-added below
        scored.sort(key=lambda t: t[0])
        best = scored[:beam]
        keep = [np.ones(d)] + [sv for _, sv in best]
    return idx, best


def _icp(phi: np.ndarray, T: np.ndarray, rounds: int, pts: np.ndarray):
    """Spectral ICP of a self-map on the sample points ``pts``: C = argmin_{orthogonal}
    ‖Φ[T] − Φ C‖, T = NN of Φ C; then T for every vertex from the last C.  Returns T, C and
    the relative RMS residual of the last nearest-neighbour step on the sample."""
    tree = cKDTree(phi)
    Tp = T[pts]
    for _ in range(rounds):
        C, _ = orthogonal_procrustes(phi[pts], phi[Tp])
        d, Tp = tree.query(phi[pts] @ C)
    return tree.query(phi @ C)[1], C, float(np.sqrt((d**2).mean() / (phi[pts]**2).sum(1).mean()))


@deprecated_signature(renamed={"dims": "k_search", "refine_k": "k_refine",
                               "random_state": "seed"})
def intrinsic_symmetry(mesh_or_basis, k_search: int = 8, *, k: int = 60, check: int = 16,
                       candidates: int = 4, refine: int = 4, k_refine: int = 20, beam: int = 8,
                       sample: int = 1000, min_gap: float = 0.05,
                       seed: int = 0) -> Symmetry:
    """The best non-trivial intrinsic symmetry of a shape (module docstring; Ovsjanikov, Sun &
    Guibas, "Global intrinsic symmetries of shapes", SGP 2008).

    Parameters
    ----------
    mesh_or_basis : Mesh or Basis
        A Mesh (``k`` cotangent eigenpairs are computed) or a Basis.
    k_search : int
        Simple eigenfunctions whose signs are searched.
    k : int
        Eigenpairs computed for a Mesh.
    check : int
        Simple eigenfunctions that score a candidate.
    candidates : int
        Best sign vectors refined.
    refine : int
        Rounds of spectral ICP per candidate (0: the plain sign map of the best candidate).
    k_refine : int
        Non-constant eigenfunctions of the ICP.
    beam, sample, min_gap : int, int, float
        Beam width, vertices sampled for scoring, relative gap that makes an eigenvalue
        simple.
    seed : int

    Returns
    -------
    Symmetry
        The candidate with the smallest ICP residual among those whose C is not the identity
        in disguise (at least one eigenfunction flipped: ``trace C ≤ k_refine − 2``).

    Raises
    ------
    InputError
        If every candidate refines to the identity.
    SpectrumError
        With fewer than two simple eigenvalues.
    """
    if isinstance(mesh_or_basis, Basis):
        basis = mesh_or_basis
    elif isinstance(mesh_or_basis, Mesh):
        basis = eigenbasis(cotan_laplacian(mesh_or_basis), check_k(k))
    else:
        raise TypeError(f"expected a Mesh or a Basis, got {type(mesh_or_basis).__name__}")
    idx, cands = sign_candidates(basis, k_search, check=check, beam=max(beam, candidates),
                                 sample=sample, min_gap=min_gap, seed=seed)
    g = _gps(basis, idx)
    tree = cKDTree(g)
    maps = [(tree.query(g * signs)[1], signs, score)
            for score, signs in cands[:check_k(candidates, "candidates")]]
    if not refine:
        T, signs, score = maps[0]
        return Symmetry(T, signs, idx, score)
    nz = zero_modes(basis)
    stop = min(basis.k, nz + check_k(k_refine, "k_refine"))
    phi = basis.eigenvectors[:, nz:stop]
    pts = np.random.default_rng(seed).choice(basis.n, min(sample, basis.n), replace=False)
    best = None
    for T0, signs, score in maps:
        T, C, resid = _icp(phi, T0, check_k(refine, "refine"), pts)
        if np.trace(C) <= phi.shape[1] - 2 and (best is None or resid < best[0]):
            best = (resid, Symmetry(T, signs, idx, score))
    if best is None:
        raise InputError("every candidate refined to the identity: no intrinsic symmetry found")
    return best[1]


@deprecated_signature(keyword_only=("axis", "iterations", "candidates"))
def mirror_consensus(meshes, *, axis: int = 0, iterations: int = 10,
                     candidates: int = 3) -> np.ndarray:
    """The extrinsic left–right map shared by registrations of one template (FAUST-like data
    that ship no symmetry map): a reference for evaluating :func:`intrinsic_symmetry`.

    Each shape is mirrored across its ``axis`` coordinate and rigidly aligned to itself by ICP
    (``iterations`` rounds, Kabsch on the best 80 % of the nearest-neighbour pairs); σ(i) is
    the vertex j, among the ``candidates`` nearest to the mirrored vertex i in each shape,
    that minimizes the median over the shapes of ``‖mirror(X_s)_i − X_s(j)‖`` — a consensus
    that the asymmetric poses of a few shapes cannot bias.

    Parameters
    ----------
    meshes : sequence of Mesh
        Registrations with the same vertex count.
    axis : int
    iterations, candidates : int

    Returns
    -------
    (n,) ndarray of int

    Raises
    ------
    InputError
        If the vertex counts differ.
    """
    meshes = list(meshes)
    if not meshes or any(not isinstance(m, Mesh) for m in meshes):
        raise TypeError("mirror_consensus takes a non-empty sequence of Meshes")
    if any(m.n_vertices != meshes[0].n_vertices for m in meshes):
        raise InputError("the registrations must have the same number of vertices")
    flip = np.ones(3)
    flip[axis] = -1.0
    Xs, cands = [], []
    for m in meshes:
        V = m.vertices
        tree, M = cKDTree(V), V * flip
        X = M
        for _ in range(check_k(iterations, "iterations")):
            d, nn = tree.query(X)
            keep = d <= np.quantile(d, 0.8)
            a, b = M[keep], V[nn[keep]]
            u, _, wt = np.linalg.svd((a - a.mean(0)).T @ (b - b.mean(0)))
            r = u @ np.diag([1.0, 1.0, np.sign(np.linalg.det(u @ wt))]) @ wt
            X = (M - a.mean(0)) @ r + b.mean(0)
        Xs.append(X)
        cands.append(tree.query(X, k=check_k(candidates, "candidates"))[1].reshape(len(V), -1))
    c = np.concatenate(cands, axis=1)                         # (n, candidates · shapes)
    cost = np.median([np.linalg.norm(X[:, None, :] - m.vertices[c], axis=-1)
                      for X, m in zip(Xs, meshes)], axis=0)
    return c[np.arange(len(c)), cost.argmin(1)]


__all__ = ["Symmetry", "simple_eigenvalues", "sign_candidates", "intrinsic_symmetry",
           "mirror_consensus"]
