"""Correspondence-free partial-shape localization by Hamiltonian spectrum alignment
(Rampini, Tallini, Ovsjanikov, Bronstein, Rodolà, 3DV 2019; references §10).

Given a full shape and a part of it (or only the part's first k eigenvalues μ), find a
step potential ``v = τ(1 − m)``, a membership ``m ∈ [0, 1]`` per vertex, such that the
Hamiltonian ``H = L + B_v`` of the full shape (:mod:`specgeo.operators.hamiltonian`) has
the eigenvalues μ.  A high potential outside the region R = {m ≈ 1} confines the low
eigenfunctions to R with ψ → 0 on ∂R (the penetration depth is O(τ^{-1/2})), so μ are the
part's **Dirichlet** eigenvalues.  Discretely, the Dirichlet problem of a part mesh holds
its boundary vertices at zero, so R matches the part's *interior* vertices (measured on a
642-vertex blob, lumped mass, τ = 100μ_k: eigenvalues within 0.3 %, against 22 % for R =
all the part's vertices).  The part is then R plus its one-ring, which adds the part's
boundary vertices back: the membership of the part is the smooth one-ring dilation
``m̄_i = 1 − Π_{j ∈ i ∪ N(i)} (1 − m_j)`` (a soft "or").  m minimizes::

    Σ_i ((λ_i(H) − μ_i)/μ_i)²/k  +  a·((∫(m + m̄)/2 − A_P)/A_P)²  +  s·(mᵀLm)·h̄/(2√(πA_P))

(eigenvalue misfit; area of the part — the part's faces lie between those of R and of
its dilation, so the mean of the two linearly interpolated areas estimates it (measured:
within 0.1 %, where either alone errs by 9 %) — with A_P the part mesh's area or its
two-term Weyl estimate; Dirichlet energy of m, which for a sharp region is about its
perimeter over the edge length h̄, normalized by the perimeter of a disk of area A_P)
by Adam projected on the box [0, 1]ⁿ (Rampini et al. write m = σ(ω) instead; the box
keeps the inside potential exactly 0, which a sigmoid never reaches), with the eigenvalue
gradients of :mod:`specgeo.inverse.spectra`.

The landscape has many local minima (a per-vertex membership can match 20 eigenvalues to
a fraction of a percent with a jagged region anywhere), so the start matters more than the
optimizer: the candidates — geodesic balls of area A_P around farthest-point seeds and
the level sets {φ_j ≥ c}, {φ_j ≤ c} of area A_P of the first eigenfunctions (the caps of
elongated shapes) — are scored by their eigenvalue misfit (the regularizers would favour
short perimeters over spectra), the best one is refined by projected Adam, and
the iterate of least loss is returned.  The spectrum cannot tell symmetric regions apart
(the left and the right arm of a body): IoU should be judged up to the shape's symmetries.
"""

from __future__ import annotations

import time
from dataclasses import dataclass, field

import numpy as np
import scipy.sparse as sp
import torch
from scipy.sparse.csgraph import dijkstra

from .._deprecation import deprecated_signature
from ..errors import InputError
from ..linalg import single_blas_thread
from ..mesh.core import Mesh
from ..operators import cotan_laplacian
from ..spectrum import eigenbasis
from .hearing import weyl_invariants
from .optim import minimize
from .spectra import SpectralProblem


@dataclass
class LocalizationResult:
    """Outcome of :func:`localize`.

    Attributes
    ----------
    membership : (n,) ndarray
        In [0, 1], 1 = in the part (m̄, the optimized m dilated by one ring, module
        docstring).
    potential : (n,) ndarray
        v = τ(1 − m), τ the ``strength``.
    eigenvalues, target : ndarray
        The Hamiltonian's eigenvalues and the part's spectrum they were fitted to.
    area : float
        The part's area used by the area term.
    history : dict
        Per-iteration values of the refinement.
    starts : list
        Each candidate start's misfit.
    seconds : float
        Wall time.
    """

    membership: np.ndarray
    potential: np.ndarray
    eigenvalues: np.ndarray
    target: np.ndarray
    area: float
    history: dict = field(default_factory=dict)
    starts: list = field(default_factory=list)
    seconds: float = 0.0

    @property
    def region(self) -> np.ndarray:
        """Boolean mask ``membership > 1/2``."""
        return self.membership > 0.5


def _edge_graph(mesh: Mesh) -> sp.csr_matrix:
    e = mesh.edges
    w = np.linalg.norm(mesh.vertices[e[:, 0]] - mesh.vertices[e[:, 1]], axis=1)
    g = sp.coo_matrix((w, (e[:, 0], e[:, 1])), shape=(mesh.n_vertices,) * 2)
    return (g + g.T).tocsr()


def _balls(mesh: Mesh, b: np.ndarray, area: float, n: int) -> list[np.ndarray]:
    """Geodesic (edge-graph) balls of the given area around n farthest-point seeds."""
    graph = _edge_graph(mesh)
    far = dijkstra(graph, indices=int(np.argmax(np.linalg.norm(
        mesh.vertices - mesh.vertices.mean(0), axis=1))))
    seeds, out, nearest = [], [], np.full(mesh.n_vertices, np.inf)
    for _ in range(n):
        s = int(np.argmax(np.where(np.isfinite(far), far, -1))) if not seeds else \
            int(np.argmax(np.where(np.isfinite(nearest), nearest, -1)))
        d = dijkstra(graph, indices=s)
        nearest = np.minimum(nearest, d)
        order = np.argsort(d)
        inside = np.zeros(mesh.n_vertices, bool)
        inside[order[:int(np.searchsorted(np.cumsum(b[order]), area)) + 1]] = True
        seeds.append(s), out.append(inside)
    return out


@deprecated_signature(renamed={"tau": "strength"})
def localize(full: Mesh, part, k: int = 20, *, area: float | None = None,
             mass: str = "lumped", strength: float | None = None, area_weight: float = 1.0,
             smooth: float = 1e-3, n_balls: int = 32, modes: int = 20, steps: int = 60,
             lr: float = 0.02, init=None, method: str = "auto") -> LocalizationResult:
    """Find the region of ``full`` whose Dirichlet spectrum matches ``part`` (module
    docstring).

    Parameters
    ----------
    full : the full shape (a surface; Neumann on any boundary it has).
    part : the partial shape as a :class:`Mesh` (its first k Dirichlet eigenvalues and
        its area are used) or its first k Dirichlet eigenvalues μ.
    k : number of eigenvalues matched.
    area : the part's area (default: the part mesh's, or the Weyl estimate from μ).
    mass : ``"lumped"`` (default) or ``"fem"``, for both shapes.
    strength : potential height τ (default 100·μ_k), as in
        :func:`~specgeo.operators.hamiltonian`.
    area_weight, smooth : regularizer weights (module docstring).
    n_balls, modes : the candidate regions: geodesic balls around ``n_balls``
        farthest-point seeds and the two level sets of each of the first ``modes``
        non-constant eigenfunctions, all of area A_P.
    steps, lr : projected-Adam iterations and step size of the refinement.
    init : optional (n,) initial membership in [0, 1], replacing the candidates.
    method : eigenvalue route of :meth:`SpectralProblem.eigenvalues`.
    """
    t0 = time.perf_counter()
    if isinstance(part, Mesh):
        with single_blas_thread():
            mu = eigenbasis(cotan_laplacian(part, mass=mass, boundary="dirichlet"),
                            k).eigenvalues
        area = part.area if area is None else area
    else:
        mu = np.sort(np.asarray(part, dtype=np.float64).ravel())[:k]
        if len(mu) < k or not np.isfinite(mu).all() or (mu <= 0).any():
            raise InputError(f"part must be a Mesh or ≥ k = {k} positive eigenvalues")
        area = weyl_invariants(mu, "dirichlet").area if area is None else area
    if not (np.isfinite(area) and 0 < area < full.area):
        raise InputError(f"the part's area must lie in (0, {full.area:.4g}), got {area}")
    tau = 100 * float(mu[-1]) if strength is None else float(strength)
    if not (np.isfinite(tau) and tau > mu[-1]):
        raise InputError(f"strength must exceed the largest target eigenvalue {mu[-1]:.4g}")
    for name, val in (("n_balls", n_balls), ("modes", modes)):
        if not (isinstance(val, (int, np.integer)) and val >= 1):
            raise InputError(f"{name} must be a positive integer, got {val!r}")
    problem = SpectralProblem(full, mass=mass)
    X = torch.from_numpy(full.vertices.copy())
    op = cotan_laplacian(full, mass="lumped")
    b = op.mass.diagonal().copy()
    L, ring = (_torch_sparse(a) for a in (op.stiffness, full.adjacency + sp.eye(full.n_vertices)))
    b_t, mu_t = torch.from_numpy(b), torch.from_numpy(mu)
    dirichlet_scale = full.mean_edge_length / (2 * np.sqrt(np.pi * area))

    def objective(m: torch.Tensor):
        dilated = 1 - torch.exp(ring @ torch.log(torch.clamp(1 - m, min=1e-12)))
        lam = problem.eigenvalues(X, k, potential=tau * (1 - m), method=method)
        misfit = (((lam - mu_t) / mu_t) ** 2).mean()
        loss = (misfit + area_weight * ((b_t @ (m + dilated) / 2 - area) / area) ** 2
                + smooth * dirichlet_scale * (m @ (L @ m)))
        return loss, misfit, lam, dilated

    def value_and_grad(x: np.ndarray):
        m = torch.from_numpy(x).requires_grad_(True)
        loss, misfit, lam, dilated = objective(m)
        loss.backward()
        state = (float(misfit.detach()), lam.detach().numpy().copy(), x.copy(),
                 dilated.detach().numpy().copy())
        return float(loss.detach()), m.grad.numpy().copy(), state

    if init is not None:
        start = np.asarray(init, dtype=np.float64)
        if start.shape != (full.n_vertices,) or (start < 0).any() or (start > 1).any():
            raise InputError(f"init must be (n,) = ({full.n_vertices},) in [0, 1]")
        scores = []
    else:
        with single_blas_thread():
            phi = eigenbasis(op, modes + 1).eigenvectors
        regions = _balls(full, b, area, n_balls) + _level_sets(phi, b, area)
        with torch.no_grad():
            scores = [float(objective(torch.from_numpy(r.astype(float)))[1]) for r in regions]
        start = regions[int(np.argmin(scores))].astype(float)
    hist = {"loss": [], "misfit": [], "eigenvalues": []}
    best = {}

    def record(it, loss, state):
        hist["loss"].append(loss), hist["misfit"].append(state[0])
        hist["eigenvalues"].append(state[1])
        if loss < best.get("loss", np.inf):
            best.update(loss=loss, state=state)

    minimize(value_and_grad, start, steps, "adam", lr, record, bounds=(0.0, 1.0))
    misfit, lam, m, dilated = best["state"]
    return LocalizationResult(dilated, tau * (1 - m), lam, mu, float(area),
                              {key: np.array(v) for key, v in hist.items()}, scores,
                              time.perf_counter() - t0)


def _level_sets(phi: np.ndarray, b: np.ndarray, area: float) -> list[np.ndarray]:
    """{φ_j ≥ c} and {φ_j ≤ c'} of area ``area`` for each non-constant column of φ."""
    out = []
    for f in (s * phi[:, j] for j in range(1, phi.shape[1]) for s in (1, -1)):
        order = np.argsort(-f)
        inside = np.zeros(len(f), bool)
        inside[order[:int(np.searchsorted(np.cumsum(b[order]), area)) + 1]] = True
        out.append(inside)
    return out


def _torch_sparse(a) -> torch.Tensor:
    a = sp.coo_matrix(a)
    idx = torch.from_numpy(np.vstack([a.row, a.col]).astype(np.int64))
    return torch.sparse_coo_tensor(idx, torch.from_numpy(a.data.astype(np.float64)), a.shape,
                                   check_invariants=False)
