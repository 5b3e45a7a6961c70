"""Convolutional Wasserstein distances and barycenters (Solomon, de Goes, Peyré, Cuturi,
Butscher, Nguyen, Du & Guibas 2015, "Convolutional Wasserstein distances", SIGGRAPH).

Entropy-regularized optimal transport with the Gibbs kernel ``exp(−d²/γ)`` replaced by the
heat kernel (Varadhan: ``K_t ≈ (4πt)⁻¹ exp(−d²/4t)`` on a surface, so ``γ = 4t``).  With
``a`` the vertex areas (``B·1``) and densities ``μ₀, μ₁`` (``aᵀμ = 1``), Sinkhorn's scalings

    v ← μ₀ / H(w),   w ← μ₁ / H(v),      H(f) = exp(−tL̃) f   (``∫ K_t(·, y) f(y) dy``)

give the coupling ``π_ij = v_i K_ij w_j a_i a_j`` and (Solomon et al. eq. 9, here with the
kernel's 2-D normalization removed)

    W²_γ = γ aᵀ[μ₀ ln v + μ₁ ln w] + γ ln(4πt) = ⟨π, d²⟩ − γ H(π)

the transport cost minus γ times the coupling's entropy.  That entropic bias does not
vanish for ``μ₀ = μ₁``; the debiased *Sinkhorn divergence* (Feydy et al. 2019)
``W²_γ(μ₀, μ₁) − ½ W²_γ(μ₀, μ₀) − ½ W²_γ(μ₁, μ₁)`` removes it — exactly for translated
distributions on a flat domain, where it equals the squared translation.

``H`` is applied by one of:

``"euler"``  ``((A + (t/s)L)⁻¹ A)^s`` — s backward-Euler steps with one prefactored Cholesky
    factorization (A = diag(a); Solomon et al. take s = 1), by
    :class:`~specgeo.kernels.heat_solver.HeatSolver` with the lumped mass.  One step decays like
    ``exp(−r/√t)`` rather than ``exp(−r²/4t)``, so the cost it implies is not quite ``d²``;
    s steps converge to the heat kernel, the error falling like 1/s.  Measured on a
    1358-vertex rectangle, Gaussian bumps (σ = 0.05) 0.3 apart, t = 8h², against "expm":
    27 % (s = 1), 9.7 % (4), 2.7 % (16), 0.7 % (64), 0.17 % (256).
``"expm"``   ``exp(−tL̃) f`` to double precision (``scipy.sparse.linalg.expm_multiply`` on
    ``A^{-1/2} L A^{-1/2}``; cost grows with ``t ‖L̃‖ ∝ t / h²``; about 20× slower than
    s = 16 above, and within 2 % of the true distance 0.3 over the meshes and times tried).

The rational (Padé–Chebyshev) heat is not offered: its absolute error (≈1e−7 ‖f‖) makes the
far tail of the kernel negative, and Sinkhorn divides by it.

The time t sets the entropic blur ``√(4t)`` and must also resolve the transport on the mesh:
the discrete heat kernel is Gaussian only for distances ``r ≪ t/h`` (a lattice random walk
beyond that), so too small a t underestimates distances (−9 % at t = 2h² on a flat torus).
"""

from __future__ import annotations

import warnings
from dataclasses import dataclass

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from ..errors import ConvergenceError, SpecgeoWarning
from ..kernels.heat_solver import HeatSolver
from ..mesh.core import Mesh
from ..operators.base import Operator
from ..operators.cotangent import cotan_laplacian

HEAT = ("euler", "expm")
STEPS = 16          #: default backward-Euler substeps (see module docstring)
T_FACTOR = 8.0      #: default t = T_FACTOR · A / n


@dataclass(frozen=True)
class SinkhornResult:
    """Scalings ``v, w`` (n,), the estimate ``W²_γ`` (``cost``), iterations, final error
    ``‖a (v H(w) − μ₀)‖₁`` of the first marginal (the second is exact), ``t`` and ``γ``."""

    v: np.ndarray
    w: np.ndarray
    cost: float
    iterations: int
    marginal_error: float
    t: float
    gamma: float


class _Heat:
    """``f ↦ exp(−tL̃) f`` (approximately, see module docstring), lumped areas ``a``."""

    def __init__(self, source, t, heat: str, steps: int):
        if isinstance(source, Mesh):
            source = cotan_laplacian(source, mass="lumped")
        if not isinstance(source, Operator):
            raise TypeError(f"source must be a Mesh or an Operator, got {type(source).__name__}")
        if source.constrained.any():
            raise ValueError("convolutional Wasserstein needs an operator without constrained "
                             "(Dirichlet or unreferenced) vertices: heat must keep its mass")
        if heat not in HEAT:
            raise ValueError(f"heat must be one of {HEAT}, got {heat!r}")
        if int(steps) != steps or steps < 1:
            raise ValueError(f"steps must be a positive integer, got {steps}")
        self.a = np.asarray(source.mass.sum(axis=1)).ravel()
        self.t = T_FACTOR * float(self.a.sum()) / len(self.a) if t is None else float(t)
        if not (np.isfinite(self.t) and self.t > 0):
            raise ValueError(f"t must be finite and positive, got {t}")
        if heat == "euler":
            self._flow = HeatSolver(source, self.t, steps, lumped=True).apply_free
        else:
            r = 1.0 / np.sqrt(self.a)
            sym = (-self.t * (sp.diags(r) @ source.stiffness @ sp.diags(r))).tocsr()
            self._flow = lambda f: r[:, None] * spla.expm_multiply(sym, f / r[:, None])

    def __call__(self, f: np.ndarray) -> np.ndarray:
        return self._flow(f.reshape(len(self.a), -1)).reshape(f.shape)


def _density(heat: _Heat, mu, name: str) -> np.ndarray:
    mu = np.asarray(mu, dtype=np.float64)
    if mu.shape != heat.a.shape:
        raise ValueError(f"{name} must be one density value per vertex, shape {heat.a.shape}, "
                         f"got {mu.shape}")
    if not np.isfinite(mu).all() or (mu < 0).any() or heat.a @ mu <= 0:
        raise ValueError(f"{name} must be finite, non-negative and not all zero")
    return mu / (heat.a @ mu)


def _divide(mu, k, what):
    """``μ / k`` where μ > 0 (0 elsewhere), refusing a kernel that vanished there."""
    need = mu > 0
    if not (k[need] > 0).all() or not np.isfinite(k).all():
        raise ConvergenceError(f"heat kernel {what} underflowed or lost positivity where the "
                               "density is positive: increase t")
    return np.divide(mu, k, out=np.zeros_like(mu), where=need)


def _sinkhorn(heat: _Heat, mu0, mu1, iters: int, tol: float) -> SinkhornResult:
    a = heat.a
    v, w = np.ones_like(mu0), np.ones_like(mu1)
    err = np.inf
    for it in range(1, iters + 1):
        hw = heat(w)
        err = float(a @ np.abs(v * hw - mu0)) if it > 1 else np.inf
        if err <= tol:
            break
        v = _divide(mu0, hw, "H(w)")
        w = _divide(mu1, heat(v), "H(v)")
    else:
        raise ConvergenceError(f"Sinkhorn did not reach tol={tol} in {iters} iterations "
                               f"(marginal error {err:.3g}); increase iters or t")
    gamma = 4.0 * heat.t
    log = lambda mu, x: np.log(x, out=np.zeros_like(x), where=mu > 0)  # noqa: E731
    cost = gamma * (a @ (mu0 * log(mu0, v) + mu1 * log(mu1, w)) + np.log(4 * np.pi * heat.t))
    return SinkhornResult(v, w, float(cost), it - 1, err, heat.t, gamma)


def sinkhorn(source, mu0, mu1, t: float | None = None, iters: int = 5000, tol: float = 1e-9,
             heat: str = "euler", steps: int = STEPS) -> SinkhornResult:
    """Solomon et al.'s Sinkhorn iterations (Algorithm 1) between densities ``mu0, mu1``.

    Parameters
    ----------
    source : Mesh (lumped cotangent operator) or Operator (its stiffness and lumped areas)
    mu0, mu1 : (n,) non-negative densities per vertex (normalized to ``aᵀμ = 1``)
    t : heat time (``γ = 4t``); default ``8 A / n`` (A/n the mean vertex area, ≈ 0.87 h² on a
        regular mesh)
    iters, tol : iteration limit and tolerance on ``‖a (v H(w) − μ₀)‖₁``
    heat, steps : heat evaluation (``"expm"`` or ``"euler"`` with ``steps`` substeps)

    Raises :class:`~specgeo.errors.ConvergenceError` when the tolerance is not reached or the
    kernel underflows (t too small for the distances involved).
    """
    h = _Heat(source, t, heat, steps)
    return _sinkhorn(h, _density(h, mu0, "mu0"), _density(h, mu1, "mu1"), iters, tol)


def wasserstein_distance(source, mu0, mu1, t: float | None = None, iters: int = 5000,
                         tol: float = 1e-9, debias: bool = True, heat: str = "euler",
                         steps: int = STEPS) -> float:
    """Convolutional 2-Wasserstein distance ``√W²`` between densities ``mu0`` and ``mu1``.

    ``debias=True`` returns the Sinkhorn divergence (module docstring; 0 for equal inputs),
    ``False`` Solomon et al.'s ``W²_γ`` with its entropic bias ``−γH(π)``.  An estimate
    below 0 (possible without debiasing) gives 0 with a
    :class:`~specgeo.errors.SpecgeoWarning` (J. Solomon et al., *Convolutional Wasserstein
    distances*, ACM TOG 2015).

    Parameters
    ----------
    source : Mesh or Operator
        A mesh (its lumped cotangent operator) or an operator (its stiffness and lumped
        areas a).
    mu0, mu1 : array_like, shape (n,)
        Non-negative densities per vertex (normalized to ``aᵀμ = 1``).
    t : float, optional
        Heat time (``γ = 4t``), in squared mesh units; default ``8 A / n``.
    iters : int, default 5000
        Iteration limit.
    tol : float, default 1e-9
        Tolerance (on ``‖a (v H(w) − μ₀)‖₁``, as in :func:`sinkhorn`).
    debias : bool, default True
        Return the Sinkhorn divergence ``W²_γ(μ₀, μ₁) − (W²_γ(μ₀, μ₀) + W²_γ(μ₁, μ₁))/2``.
    heat : {"euler", "expm"}, default "euler"
        The heat evaluation; ``"euler"`` with ``steps`` backward-Euler substeps.
    steps : int
        Substeps of the ``"euler"`` heat.

    Returns
    -------
    float
        ``√W²``, in mesh units.

    Raises
    ------
    ConvergenceError
        The tolerance is not reached or the heat kernel underflows (t too small).
    ValueError
        A density that is negative, non-finite, of the wrong shape or of zero mass.

    Example
    -------
    >>> w = wasserstein_distance(mesh, bump_a, bump_b, t=4 * mesh.mean_edge_length ** 2)
    """
    h = _Heat(source, t, heat, steps)
    m0, m1 = _density(h, mu0, "mu0"), _density(h, mu1, "mu1")
    w2 = _sinkhorn(h, m0, m1, iters, tol).cost
    if debias:
        w2 -= 0.5 * (_sinkhorn(h, m0, m0, iters, tol).cost + _sinkhorn(h, m1, m1, iters, tol).cost)
    if w2 < 0:
        warnings.warn(f"the Wasserstein estimate W² = {w2:.3g} is negative (entropic bias); "
                      "returning 0", SpecgeoWarning, stacklevel=2)
    return float(np.sqrt(max(w2, 0.0)))


def wasserstein_barycenter(source, densities, weights=None, t: float | None = None,
                           iters: int = 2000, tol: float = 1e-9, heat: str = "euler",
                           steps: int = STEPS) -> np.ndarray:
    """Entropic Wasserstein barycenter ``argmin_μ Σ_i α_i W²_γ(μ, μ_i)`` (Solomon et al.
    2015, Algorithm 2) of (q, n) densities with weights α (default uniform, summing to 1);
    returns the (n,) barycenter density (``aᵀμ = 1``).

    Iterates until the barycenter's relative change is below ``tol`` (L1 w.r.t. ``a``).

    Parameters
    ----------
    source : Mesh or Operator
        A mesh (its lumped cotangent operator) or an operator (its stiffness and lumped
        areas a).
    densities : array_like, shape (q, n)
        Non-negative densities per vertex (each normalized to ``aᵀμ = 1``).
    weights : array_like, shape (q,), optional
        α, non-negative, summing to 1; default uniform.
    t : float, optional
        Heat time (``γ = 4t``), in squared mesh units; default ``8 A / n``.
    iters : int, default 2000
        Iteration limit.
    tol : float, default 1e-9
        Tolerance (the barycenter's relative L1 change).
    heat : {"euler", "expm"}, default "euler"
        The heat evaluation; ``"euler"`` with ``steps`` backward-Euler substeps.
    steps : int
        Substeps of the ``"euler"`` heat.

    Returns
    -------
    numpy.ndarray, shape (n,)
        The barycenter density, ``aᵀμ = 1``.

    Raises
    ------
    ConvergenceError
        The tolerance is not reached in ``iters`` iterations or the heat kernel underflows.
    ValueError
        Bad densities or weights.
    """
    h = _Heat(source, t, heat, steps)
    mus = np.atleast_2d(np.asarray(densities, dtype=np.float64))
    mus = np.stack([_density(h, m, f"densities[{i}]") for i, m in enumerate(mus)], axis=1)
    q = mus.shape[1]
    alpha = np.full(q, 1.0 / q) if weights is None else np.asarray(weights, dtype=np.float64)
    if alpha.shape != (q,) or (alpha < 0).any() or not np.isclose(alpha.sum(), 1.0):
        raise ValueError(f"weights must be {q} non-negative numbers summing to 1, got {weights}")
    v, w = np.ones_like(mus), np.ones_like(mus)
    mu = np.ones(len(h.a))
    for _ in range(iters):
        w = _divide(mus, h(v), "H(v)")
        d = v * h(w)
        if not (d > 0).all():
            raise ConvergenceError("heat kernel underflowed in the barycenter: increase t")
        new = np.exp(np.log(d) @ alpha)
        v = v * new[:, None] / d
        change = h.a @ np.abs(new - mu) / (h.a @ new)
        mu = new
        if change <= tol:
            return mu / (h.a @ mu)
    raise ConvergenceError(f"barycenter did not reach tol={tol} in {iters} iterations "
                           f"(relative change {change:.3g}); increase iters or t")
