"""Diffusion wavelets (Coifman & Maggioni, "Diffusion wavelets", Applied and Computational
Harmonic Analysis 21(1), 2006).

A diffusion operator ``T`` (self-adjoint, spectrum in ``[0, 1]``) and its dyadic powers
``T, T², T⁴, …, T^{2^j}`` have ranges of decreasing numerical rank.  Starting from the
vertex (delta) basis ``Φ₀``, level j keeps an orthonormal basis ``Φ_{j+1}`` of the range of
``A_j = [T^{2^j}]_{Φ_j}`` to precision ε, ``n_{j+1} = #{|μ(A_j)| > ε}`` functions::

    Φ_{j+1} = Φ_j Q̃,        [T^{2^{j+1}}]_{Φ_{j+1}} = (Q̃ᵀ A_j)(Q̃ᵀ A_j)ᵀ

so the scaling spaces are nested, ``V_{j+1} = span Φ_{j+1} ⊂ V_j``, and the wavelets
``Ψ_j = Φ_j Q̃⊥`` are an orthonormal basis of ``V_j ⊖ V_{j+1}``: together with the last
scaling basis they form an orthonormal basis of all functions,
``f = Σ_j Ψ_j Ψ_jᵀ f + Φ_J Φ_Jᵀ f``.  Each level introduces an error ≤ ε·√n_j in the
compressed power (so ≤ (2^j − 1)·ε·√n in ``[T^{2^j}]`` after j levels: squaring doubles
earlier errors).  How Q̃ and Q̃⊥ are chosen decides how *localized* the functions are
(``method``):

* ``"local"`` (default; the locality that the paper's local, pivoted Gram–Schmidt is for,
  here by dense factorizations): the n_{j+1} columns of ``A_j`` that a column-pivoted QR
  ``A_j Π = Q R`` picks first (greedy largest residual: spread-out bumps of the diffusion
  at scale 2^j), orthonormalized symmetrically, ``Q̃ = U Vᵀ`` for ``A_j Π̃ = U Σ Vᵀ``
  (Löwdin, "On the non-orthogonality problem connected with the use of atomic wave
  functions in the theory of molecules and crystals", J. Chem. Phys. 1950: the orthonormal
  set nearest the columns, so localized columns stay localized; a full-rank level keeps
  its basis); ``Q̃⊥`` the same construction on the columns of the complement projector
  ``I − Q̃Q̃ᵀ``;
* ``"householder"``: ``Q̃ = Q[:, :n_{j+1}]``, ``Q̃⊥ = Q[:, n_{j+1}:]`` of the Householder QR
  (``n_{j+1} = #{|R_ii| > ε}``): spaces of the same dimensions (to a few), but
  Gram–Schmidt of hundreds of overlapping columns and an unstructured complement spread
  the functions over the shape.

On a mesh functions are compared in the inner product of the lumped mass ``w`` (vertex
areas); with ``S = W^{1/2} T W^{-1/2}`` symmetric, the bases are computed for ``S`` and
returned as vertex functions ``W^{-1/2}·(…)``, orthonormal in ``⟨f, g⟩ = Σ w f g``.  Two
operators (:func:`diffusion_operator`): the heat semigroup ``exp(−t L̃)`` (lumped cotangent
Laplacian), or the lazy normalized random walk ``(I + D^{-1/2} A D^{-1/2})/2`` of the
mesh graph (weights = degrees).  The factorizations are dense (O(n³) for the first level):
the functions are localized, but stored as dense arrays, without the paper's sparse
arithmetic; use meshes up to a few thousand vertices.
"""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
import scipy.linalg as sla

from ..mesh.core import Mesh
from ..operators import cotan_laplacian

KINDS = ("heat", "random_walk")
#: how each level's bases are factored (:func:`diffusion_wavelets`)
METHODS = ("local", "householder")
#: at most this many levels (T^{2^40}) when ``levels`` is not given
MAX_LEVELS = 40


def diffusion_operator(mesh: Mesh, kind: str = "heat", t: float | None = None):
    """A symmetric diffusion matrix ``S`` (dense, spectrum in [0, 1]) and vertex weights ``w``.

    Parameters
    ----------
    mesh : a triangle mesh.
    kind : ``"heat"``: ``S = exp(−t W^{-1/2} L W^{-1/2})`` (``W`` the lumped mass, ``L`` the
        cotangent stiffness), so ``T = W^{-1/2} S W^{1/2} = exp(−t W⁻¹L)``; ``"random_walk"``:
        ``S = (I + D^{-1/2} A D^{-1/2}) / 2`` for the vertex adjacency ``A`` (degrees ``D``),
        the lazy walk ``T = (I + D⁻¹A)/2``.
    t : heat time (default: the squared mean edge length, one "step" of diffusion).

    Returns
    -------
    (S (n, n) ndarray, w (n,) ndarray).

    Raises
    ------
    ValueError
        For an unknown kind or a non-positive t.
    """
    if kind not in KINDS:
        raise ValueError(f"kind must be one of {KINDS}, got {kind!r}")
    if kind == "random_walk":
        A = mesh.adjacency.astype(np.float64)
        d = np.asarray(A.sum(axis=1)).ravel()
        s = 1.0 / np.sqrt(d)
        return 0.5 * (np.eye(mesh.n_vertices) + (s[:, None] * A.toarray()) * s[None, :]), d
    t = mesh.mean_edge_length ** 2 if t is None else float(t)
    if not (np.isfinite(t) and t > 0):
        raise ValueError(f"t must be finite and positive, got {t}")
    op = cotan_laplacian(mesh, mass="lumped")
    w = op.mass.diagonal()
    s = 1.0 / np.sqrt(w)
    lam, U = np.linalg.eigh((s[:, None] * op.stiffness.toarray()) * s[None, :])
    return (U * np.exp(-t * np.maximum(lam, 0.0))) @ U.T, w


@dataclass
class DiffusionWavelets:
    """The diffusion wavelet tree of :func:`diffusion_wavelets`.

    Attributes
    ----------
    scaling : list of (n, n_j) arrays, ``Φ_0 = W^{-1/2}`` (vertex deltas) … ``Φ_J``.
    wavelets : list of (n, n_j − n_{j+1}) arrays ``Ψ_0 … Ψ_{J−1}``.
    powers : list of (n_j, n_j) arrays ``[T^{2^j}]_{Φ_j}`` (compressed dyadic powers).
    weights : (n,) vertex weights ``w`` of the inner product.
    eps : the QR precision.
    """

    scaling: list
    wavelets: list
    powers: list
    weights: np.ndarray
    eps: float

    @property
    def levels(self) -> int:
        return len(self.wavelets)

    @property
    def dimensions(self) -> list[int]:
        """``[n_0, n_1, …, n_J]``: the dimension of each scaling space."""
        return [b.shape[1] for b in self.scaling]

    def inner(self, basis: np.ndarray, f: np.ndarray) -> np.ndarray:
        """``basisᵀ W f``: coefficients of ``f`` (n,) or (n, c) on an orthonormal basis."""
        wf = self.weights * f if f.ndim == 1 else self.weights[:, None] * f
        return basis.T @ wf

    def decompose(self, f) -> list[np.ndarray]:
        """Coefficients ``[Ψ_0ᵀWf, …, Ψ_{J−1}ᵀWf, Φ_JᵀWf]`` of (n,) ``f``."""
        f = np.asarray(f, dtype=np.float64)
        if f.shape != self.weights.shape:
            raise ValueError(f"f must be ({len(self.weights)},), got {f.shape}")
        return [self.inner(b, f) for b in (*self.wavelets, self.scaling[-1])]

    def reconstruct(self, coefficients) -> np.ndarray:
        """``Σ_j Ψ_j c_j + Φ_J c_J``, the inverse of :meth:`decompose`."""
        if len(coefficients) != self.levels + 1:
            raise ValueError(f"need {self.levels + 1} coefficient arrays, got {len(coefficients)}")
        return sum(b @ c for b, c in zip((*self.wavelets, self.scaling[-1]), coefficients))

    def apply_power(self, j: int, f) -> np.ndarray:
        """``T^{2^j} f`` through the compressed representation ``Φ_j [T^{2^j}]_{Φ_j} Φ_jᵀ W f``."""
        if not 0 <= j < len(self.powers):
            raise ValueError(f"j must be in [0, {len(self.powers)}), got {j}")
        phi = self.scaling[j]
        return phi @ (self.powers[j] @ self.inner(phi, np.asarray(f, dtype=np.float64)))


def _localized_basis(A: np.ndarray, rank: int) -> np.ndarray:
    """Orthonormal basis of the span of ``rank`` columns of A chosen by column-pivoted QR
    (``A Π = Q R``, greedy largest residual norm), orthonormalized symmetrically: the polar
    factor ``U Vᵀ`` of ``C = A Π[:, :rank] = U Σ Vᵀ``, the orthonormal set nearest the
    columns (Löwdin), which keeps localized columns localized.  The chosen columns keep
    their order, so a full-rank level keeps its basis (the polar factor of a positive
    definite matrix is the identity)."""
    piv = sla.qr(A, mode="r", pivoting=True)[1]
    U, _, Vt = np.linalg.svd(A[:, np.sort(piv[:rank])], full_matrices=False)
    return U @ Vt


def diffusion_wavelets(S, weights, eps: float = 1e-6, levels: int | None = None,
                       min_dimension: int = 1, method: str = "local") -> DiffusionWavelets:
    """Diffusion wavelets of a symmetric diffusion matrix (module docstring).

    Parameters
    ----------
    S : (n, n) symmetric matrix with spectrum in [0, 1] (:func:`diffusion_operator`).
    weights : (n,) positive vertex weights ``w`` (inner product ``Σ w f g``).
    eps : QR precision: columns with ``|R_ii| ≤ eps`` are dropped.
    levels : the number of levels J (default: until the dimension reaches
        ``min_dimension``, at most ``MAX_LEVELS``).
    min_dimension : stop when a scaling space is this small.
    method : ``"local"`` (the paper's): the wavelets are the pivoted QR of the columns of
        the complement projector ``I − Q̃Q̃ᵀ``, localized like the scaling functions;
        ``"householder"``: the trailing columns ``Q[:, n_{j+1}:]`` of the scaling QR, an
        orthonormal but spatially unstructured basis of the same space ``V_j ⊖ V_{j+1}``.

    Returns
    -------
    :class:`DiffusionWavelets`.

    Raises
    ------
    ValueError
        For a non-square or asymmetric S, weights of the wrong shape or not positive,
        ``eps`` outside (0, 1), a spectrum outside [0, 1] (beyond ``eps``) or an unknown
        method.
    """
    S = np.asarray(S, dtype=np.float64)
    w = np.asarray(weights, dtype=np.float64)
    n = len(w)
    if S.shape != (n, n):
        raise ValueError(f"S must be ({n}, {n}) for {n} weights, got {S.shape}")
    if w.ndim != 1 or not (np.isfinite(w).all() and (w > 0).all()):
        raise ValueError("weights must be a finite, positive 1-D array")
    if not 0 < eps < 1:
        raise ValueError(f"eps must be in (0, 1), got {eps}")
    if method not in METHODS:
        raise ValueError(f"method must be one of {METHODS}, got {method!r}")
    if not np.allclose(S, S.T, atol=1e-12 * max(1.0, np.abs(S).max())):
        raise ValueError("S must be symmetric (a self-adjoint diffusion operator)")
    top = sla.eigvalsh(S, subset_by_index=[n - 1, n - 1])[0]
    bottom = sla.eigvalsh(S, subset_by_index=[0, 0])[0]
    if top > 1 + 1e-8 or bottom < -eps:
        raise ValueError(f"the spectrum of S must lie in [0, 1], got [{bottom:.3g}, {top:.3g}]")
    phi = np.diag(1.0 / np.sqrt(w))              # Φ_0: orthonormal deltas in ⟨·,·⟩_w
    scaling, wavelets, powers = [phi], [], [S]
    A = S
    target = MAX_LEVELS if levels is None else int(levels)
    while len(wavelets) < target and A.shape[0] > min_dimension:
        if method == "householder":
            Q, R, _ = sla.qr(A, pivoting=True)
            rank = max(1, int(np.count_nonzero(np.abs(np.diag(R)) > eps)))
            keep, complement = Q[:, :rank], Q[:, rank:]
        else:
            rank = max(1, int(np.count_nonzero(np.abs(sla.eigvalsh(A)) > eps)))
            keep = _localized_basis(A, rank)
            complement = _localized_basis(np.eye(len(A)) - keep @ keep.T, len(A) - rank)
        wavelets.append(phi @ complement)
        phi = phi @ keep
        half = keep.T @ A                        # [T^{2^j}] from Φ_j to Φ_{j+1}
        A = half @ half.T                        # [T^{2^{j+1}}]_{Φ_{j+1}}
        A = 0.5 * (A + A.T)
        scaling.append(phi)
        powers.append(A)
    return DiffusionWavelets(scaling, wavelets, powers, w, float(eps))
