"""Isospectralization (Cosmo, Panine, Rampini, Ovsjanikov, Bronstein, Rodolà, CVPR 2019).

Deform a mesh so that its first k eigenvalues match target values μ (references §10)::

    min_C  Σ_i w_i ((λ_i(X) − μ_i)/μ_i)² / Σ_i w_i  +  ρ(X),      X = X₀ + G C

with the eigenvalues and their gradients from :mod:`specgeo.inverse.spectra`, by SciPy's
L-BFGS-B (default) or Adam.  The displacement lives in a smooth basis G, grown
coarse-to-fine (``modes``, a continuation: each stage starts where the last ended):

* **planar drums** (all z equal; Dirichlet by default, "hear the shape of a drum"):
  the Fourier modes of each boundary loop in its arc length, continued inside by the
  harmonic extension ``X_I = −L_II⁻¹ L_IB X_B`` with the cotangent weights of the
  initial mesh (a fixed linear map that keeps the triangulation valid for moderate
  deformations; :func:`planar_deformation_basis`).
  ρ = ``smooth``·ℓ∫κ² ds (scale-free discrete bending of the outline, ``n³Σ‖Δ²x‖²/ℓ²``)
  + ``barrier``·mean max(0, 1 − A_f/(0.1·A_f⁰))² (triangles may shrink to 10 % of their
  initial area before being pushed back; flipped ones are penalized hardest).
* **surfaces** (Neumann or closed): the first Laplace–Beltrami eigenvectors of the
  initial mesh (:func:`surface_deformation_basis`).  ρ = ``smooth``·Σ‖(L₀X)_i‖²/b_i
  relative to its initial value (bending, with the Laplacian L₀ of the initial mesh)
  + ``volume``·(V/V₀ − 1)² (enclosed volume, closed meshes only).

Why a basis and not every vertex (``modes=0``, Cosmo et al.'s raw problem, also
available): high-frequency boundary wiggles barely move the first eigenvalues, so with
free vertices the optimizer matches the spectrum to 0.5 % with jagged outlines far from
the target (measured on a 217-vertex disk → Mickey); the continuation also helps with the
local minima, which remain (an ear of Mickey may land in the wrong place; [Tutorial]).

``rescale=True`` first scales the mesh by the least-squares factor s that best matches
μ (eigenvalues scale as s⁻²), leaving the optimizer the shape alone.
"""

from __future__ import annotations

import sys
import time
from dataclasses import dataclass, field

import numpy as np
import torch
from scipy.optimize import minimize_scalar
from scipy.spatial.distance import directed_hausdorff

from .._deprecation import deprecated_signature
from ..errors import InputError, MeshError, OperatorError, SpectrumError
from ..linalg import factorize, single_blas_thread
from ..mesh.core import Mesh
from ..operators import cotan_laplacian
from ..spectrum import eigenbasis
from .optim import OPTIMIZERS, minimize
from .spectra import SpectralProblem


@dataclass
class IsospectralResult:
    """Outcome of :func:`isospectralize`.

    Attributes
    ----------
    mesh : Mesh
        The deformed mesh (same faces).
    eigenvalues : numpy.ndarray, shape (k,)
        Its first k eigenvalues λ_i.
    target : numpy.ndarray, shape (k,)
        The target eigenvalues μ_i.
    initial_eigenvalues : numpy.ndarray, shape (k,)
        The eigenvalues of the starting (rescaled) mesh.
    history : dict
        Per step: ``loss``, ``misfit`` (the eigenvalue term) and ``max_rel_error`` =
        max_i |λ_i − μ_i|/μ_i.
    snapshots : list of numpy.ndarray
        Vertex positions at ``snapshot_steps`` (the initial, rescaled mesh first, the final
        one last).
    snapshot_steps : list of int
        The iterations of the snapshots.
    seconds : float
        Wall-clock time of the optimization.
    """

    mesh: Mesh
    eigenvalues: np.ndarray
    target: np.ndarray
    initial_eigenvalues: np.ndarray
    history: dict = field(default_factory=dict)
    snapshots: list = field(default_factory=list)
    snapshot_steps: list = field(default_factory=list)
    seconds: float = 0.0

    @property
    def relative_error(self) -> np.ndarray:
        """|λ_i − μ_i|/μ_i (0 for the zero modes, which are not fitted)."""
        return _relative(self.eigenvalues, self.target)

    @property
    def initial_relative_error(self) -> np.ndarray:
        return _relative(self.initial_eigenvalues, self.target)


def _relative(lam, mu):
    pos = mu > 1e-9 * mu.max()
    return np.where(pos, np.abs(lam - mu) / np.where(pos, mu, 1.0), 0.0)


def is_planar(mesh: Mesh) -> bool:
    z = mesh.vertices[:, 2]
    return bool(np.ptp(z) <= 1e-12 * max(1.0, float(np.abs(mesh.vertices).max())))


def _signed_areas(X: torch.Tensor, faces: np.ndarray) -> torch.Tensor:
    p = X[faces]
    e1, e2 = p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]
    return 0.5 * (e1[:, 0] * e2[:, 1] - e1[:, 1] * e2[:, 0])


def _volume(X: torch.Tensor, faces: np.ndarray) -> torch.Tensor:
    p = X[faces]
    return (p[:, 0] * torch.linalg.cross(p[:, 1], p[:, 2])).sum() / 6


@deprecated_signature(keyword_only=("modes",))
def planar_deformation_basis(mesh: Mesh, *, modes: int | None = None) -> np.ndarray:
    """(n, r) displacement basis of a planar mesh: boundary displacements (each loop's
    Fourier modes up to frequency ``modes`` in its arc length, ordered by frequency; or
    every boundary vertex when None) continued inside by the harmonic extension
    ``−L_II⁻¹ L_IB`` of the mesh's cotangent Laplacian.

    Parameters
    ----------
    mesh : Mesh
        A planar mesh (z constant) with at least one boundary loop.
    modes : int, optional
        Highest Fourier frequency per boundary loop: ``r = loops · (2·modes + 1)`` columns
        (``cos mθ`` for m = 0…modes, ``sin mθ`` for m = 1…modes, θ the normalized arc
        length); None: one column per boundary vertex.

    Returns
    -------
    numpy.ndarray, shape (n, r)
        The basis, columns ordered by frequency; harmonic (``L G = 0``) at interior
        vertices.
    """
    loops = mesh.boundary_loops
    bnd = np.concatenate(loops)
    cols, freq = [], []
    start = 0
    for lp in loops:
        p = mesh.vertices[lp, :2]
        s = np.concatenate([[0], np.cumsum(np.linalg.norm(np.roll(p, -1, 0) - p, axis=1))])
        theta = 2 * np.pi * s[:-1] / s[-1]
        if modes is None:
            block, f = np.eye(len(lp)), np.zeros(len(lp))
        else:
            m = np.arange(int(modes) + 1)
            block = np.hstack([np.cos(np.outer(theta, m)), np.sin(np.outer(theta, m[1:]))])
            f = np.concatenate([m, m[1:]])
        full = np.zeros((len(bnd), block.shape[1]))
        full[start:start + len(lp)] = block
        start += len(lp)
        cols.append(full), freq.append(f)
    G_b = np.hstack(cols)[:, np.argsort(np.concatenate(freq), kind="stable")]
    inner = np.setdiff1d(np.arange(mesh.n_vertices), bnd)
    L = cotan_laplacian(mesh).stiffness.tocsr()
    G = np.zeros((mesh.n_vertices, G_b.shape[1]))
    G[bnd] = G_b
    G[inner] = -factorize(L[inner][:, inner]).solve(L[inner][:, bnd] @ G_b)
    return G


@deprecated_signature(keyword_only=("modes",))
def surface_deformation_basis(mesh: Mesh, *, modes: int | None = None) -> np.ndarray:
    """(n, r) displacement basis of a surface: its first ``modes`` Laplace–Beltrami
    eigenvectors (smooth, ordered by frequency), or the identity when None.

    Parameters
    ----------
    mesh : Mesh
        A triangle mesh.
    modes : int, optional
        Number of eigenvectors (cotangent Laplacian, lumped mass), r = modes; None: the
        identity, r = n (every vertex free).

    Returns
    -------
    numpy.ndarray, shape (n, r)
        The basis.
    """
    if modes is None:
        return np.eye(mesh.n_vertices)
    return eigenbasis(cotan_laplacian(mesh, mass="lumped"), int(modes)).eigenvectors


class _Model:
    """Positions ``X = X₀ + G C`` (C the unknowns, (r, d)) and the regularizer ρ(X)."""

    def __init__(self, mesh: Mesh, planar: bool, G: np.ndarray, smooth, barrier, volume):
        self.planar, self.faces = planar, np.array(mesh.faces)  # writable: torch indexes
        self.X0 = torch.from_numpy(mesh.vertices[:, :2].copy() if planar else
                                   mesh.vertices.copy())
        self.G = torch.from_numpy(np.ascontiguousarray(G))
        self.smooth, self.barrier, self.volume = smooth, barrier, volume
        if planar:
            self.loops = [torch.from_numpy(np.asarray(lp)) for lp in mesh.boundary_loops]
            sa = _signed_areas(self.X0, self.faces)
            self.orient = float(torch.sign(sa.sum()))
            self.area0 = sa * self.orient
        else:
            op = cotan_laplacian(mesh, mass="lumped")
            Ls = op.stiffness.tocoo()
            idx = torch.from_numpy(np.vstack([Ls.row, Ls.col]).astype(np.int64))
            self.L0 = torch.sparse_coo_tensor(idx, torch.from_numpy(Ls.data), Ls.shape,
                                              check_invariants=False)
            self.b = torch.from_numpy(op.mass.diagonal().copy())
            self.closed = len(mesh.boundary_edges) == 0
            self.vol0 = float(_volume(self.X0, self.faces)) if self.closed else 1.0
            self.bend0 = float(self._bend(self.X0)) or 1.0

    def _bend(self, X):
        LX = self.L0 @ X
        return ((LX * LX).sum(1) / self.b).sum()

    def positions(self, C: torch.Tensor) -> torch.Tensor:
        return self.X0 + self.G[:, :C.shape[0]] @ C

    def regularizer(self, X: torch.Tensor) -> torch.Tensor:
        reg = X.new_zeros(())
        if not self.planar:
            if self.smooth:
                reg = reg + self.smooth * self._bend(X) / self.bend0
            if self.closed and self.volume:
                reg = reg + self.volume * (_volume(X, self.faces) / self.vol0 - 1) ** 2
            return reg
        if self.smooth:
            for lp in self.loops:
                p = X[lp]
                ell = torch.linalg.norm(torch.roll(p, -1, 0) - p, dim=1).sum()
                d2 = torch.roll(p, -1, 0) - 2 * p + torch.roll(p, 1, 0)
                reg = reg + self.smooth * len(lp) ** 3 * (d2 * d2).sum() / ell**2
        rel = _signed_areas(X, self.faces) * self.orient / (0.1 * self.area0)
        return reg + self.barrier * (torch.relu(1 - rel) ** 2).mean()


def _progress(total: int, enabled: bool):
    if not enabled:
        return None
    try:
        from tqdm import tqdm
    except ImportError:  # pragma: no cover - tqdm is optional
        return None
    return tqdm(total=total, file=sys.stderr, desc="isospectralize", leave=False)


@dataclass(frozen=True)
class IsospectralOptions:
    """The options of :func:`isospectralize`, gathered to be built once and reused:
    ``isospectralize(mesh, mu, options=opts)``.

    Attributes
    ----------
    boundary, mass, weights, modes, steps, optimizer, lr, smooth, barrier, volume, rescale,
    jitter, seed, snapshot_every, method, progress, callback
        The keywords of :func:`isospectralize`, with the same meanings and defaults
        (``boundary=None``, ``mass="fem"``, ``steps=60``, ``optimizer="lbfgs"``,
        ``barrier=1e-3``, ``volume=1e-2``, ``jitter=1e-3``, ``seed=0``, …); validated when
        :func:`isospectralize` runs.
    """

    boundary: str | None = None
    mass: str = "fem"
    weights: object = None
    modes: object = None
    steps: int = 60
    optimizer: str = "lbfgs"
    lr: float | None = None
    smooth: float = 0.0
    barrier: float = 1e-3
    volume: float = 1e-2
    rescale: bool = True
    jitter: float = 1e-3
    seed: int | None = 0
    snapshot_every: int | None = None
    method: str = "auto"
    progress: bool = False
    callback: object = None


def _is_default(value, default) -> bool:
    return value is default or (isinstance(value, (bool, int, float, str))
                                and type(value) is type(default) and value == default)


def _options(options: IsospectralOptions | None, keywords: dict) -> IsospectralOptions:
    """The options object from ``options=`` or from the individual keywords (not both)."""
    if options is None:
        return IsospectralOptions(**keywords)
    if not isinstance(options, IsospectralOptions):
        raise TypeError(f"options must be an IsospectralOptions, got {type(options).__name__}")
    defaults = IsospectralOptions()
    given = [n for n, v in keywords.items() if not _is_default(v, getattr(defaults, n))]
    if given:
        raise TypeError(f"pass either options= or the keywords {given}, not both")
    return options


def _stages(mesh: Mesh, opts: IsospectralOptions) -> tuple[bool, str, list[int]]:
    """``(planar, boundary, stages)``: the kind of mesh, its boundary condition and the
    deformation-basis sizes of the continuation, validated."""
    if opts.optimizer not in OPTIMIZERS:
        raise InputError(f"optimizer must be one of {OPTIMIZERS}, got {opts.optimizer!r}")
    if not (isinstance(opts.steps, (int, np.integer)) and opts.steps >= 0):
        raise InputError(f"steps must be a non-negative integer, got {opts.steps!r}")
    planar = is_planar(mesh)
    has_boundary = len(mesh.boundary_edges) > 0
    boundary = opts.boundary
    if boundary is None:
        boundary = "dirichlet" if planar else "neumann"
    if boundary not in ("dirichlet", "neumann"):
        raise InputError(f"boundary must be 'dirichlet' or 'neumann', got {boundary!r}")
    if planar and not has_boundary:
        raise MeshError("a planar mesh must have a boundary")
    if boundary == "dirichlet" and not has_boundary:
        raise OperatorError("Dirichlet condition requested on a closed mesh")
    modes = opts.modes
    if modes is None:
        modes = (2, 4, 8, 16) if planar else (10, 25, 50)
    stages = [int(m) for m in np.atleast_1d(modes)]
    if any(m < 0 for m in stages) or (0 in stages and len(stages) > 1):
        raise InputError(f"modes must be positive (ascending) or a single 0, got {modes}")
    return planar, boundary, stages


def _target(target, k, mass: str, boundary: str) -> np.ndarray:
    """The first k target eigenvalues μ (from a Mesh: computed), validated."""
    if isinstance(target, Mesh):
        if k is None:
            raise InputError("k is required when the target is a mesh")
        with single_blas_thread():
            target = eigenbasis(cotan_laplacian(target, mass=mass, boundary=boundary),
                                k).eigenvalues
    mu = np.asarray(target, dtype=np.float64).ravel()
    k = len(mu) if k is None else int(k)
    if not (1 <= k <= len(mu)) or not np.isfinite(mu).all() or (np.diff(mu[:k]) < 0).any():
        raise SpectrumError("target must be finite ascending eigenvalues with at least k entries")
    mu = mu[:k]
    if (mu < 0).any():
        raise SpectrumError("target eigenvalues must be ≥ 0")
    return mu


def _misfit_weights(weights, mu: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """``(w, use)``: the weights of the misfit, zero on the zero modes ``~use``."""
    k = len(mu)
    use = mu > 1e-9 * mu.max()  # zero modes carry no shape information
    if use.sum() == 0:
        raise SpectrumError("the target has no positive eigenvalue")
    w = np.ones(k) if weights is None else np.asarray(weights, dtype=np.float64).ravel()
    if w.shape != (k,) or (w < 0).any() or not np.isfinite(w).all() or w[use].sum() <= 0:
        raise InputError(f"weights must be (k,) = ({k},) non-negative, not all zero")
    return np.where(use, w, 0.0), use


def _rescaled(mesh: Mesh, problem: SpectralProblem, mu, use) -> Mesh:
    """The mesh scaled by the least-squares factor s with ``λ/s² ≈ μ``."""
    with single_blas_thread():
        lam0 = eigenbasis(problem.operator(mesh.vertices), len(mu)).eigenvalues
    r = lam0[use] / mu[use]
    s = float(np.sqrt(np.sum(r * r) / np.sum(r)))
    return Mesh(mesh.vertices * s, mesh.faces)


class _Recorder:
    """The history, snapshots, callback and progress bar of one run."""

    def __init__(self, mu, use, every: int, callback, bar):
        self.mu, self.use, self.every, self.callback, self.bar = mu, use, every, callback, bar
        self.hist = {"loss": [], "misfit": [], "max_rel_error": [], "eigenvalues": [],
                     "stage": []}
        self.snaps, self.snap_steps, self.latest = [], [], {}

    def __call__(self, stage, loss, state):
        misfit, lam, X = state
        hist, mu, use = self.hist, self.mu, self.use
        it = len(hist["loss"])
        self.latest["X"] = X
        hist["loss"].append(loss), hist["misfit"].append(misfit), hist["eigenvalues"].append(lam)
        hist["max_rel_error"].append(float((np.abs(lam - mu)[use] / mu[use]).max()))
        hist["stage"].append(stage)
        if it % self.every == 0:
            self.snaps.append(X), self.snap_steps.append(it)
        if self.callback is not None:
            self.callback(it, loss, lam)
        if self.bar is not None:
            self.bar.update(1)
            self.bar.set_postfix(misfit=f"{misfit:.2e}",
                                 max_err=f"{hist['max_rel_error'][-1]:.2%}")

    def finish(self) -> None:
        if self.bar is not None:
            self.bar.close()
        if self.snap_steps[-1] != len(self.hist["loss"]) - 1:
            self.snaps.append(self.latest["X"]), self.snap_steps.append(len(self.hist["loss"]) - 1)


def _objective(problem: SpectralProblem, model: _Model, mu, w, k: int, method: str):
    """``(c, r) ↦ (loss, gradient, (misfit, λ, X))`` for coefficients of r basis columns."""
    mu_t, w_t = torch.from_numpy(mu), torch.from_numpy(w / w.sum())
    d = model.X0.shape[1]

    def value_and_grad(c: np.ndarray, r: int):
        C = torch.from_numpy(c.reshape(r, d)).requires_grad_(True)
        X = model.positions(C)
        lam = problem.eigenvalues(X, k, method=method)
        misfit = (w_t * ((lam - mu_t) / torch.where(mu_t > 0, mu_t, 1.0)) ** 2).sum()
        loss = misfit + model.regularizer(X)
        loss.backward()
        return float(loss.detach()), C.grad.numpy().ravel().copy(), \
            (float(misfit.detach()), lam.detach().numpy().copy(), X.detach().numpy().copy())
    return value_and_grad


def isospectralize(mesh: Mesh, target, k: int | None = None, *, boundary: str | None = None,
                   mass: str = "fem", weights=None, modes=None, steps: int = 60,
                   optimizer: str = "lbfgs", lr: float | None = None, smooth: float = 0.0,
                   barrier: float = 1e-3, volume: float = 1e-2, rescale: bool = True,
                   jitter: float = 1e-3, seed: int | None = 0,
                   snapshot_every: int | None = None, method: str = "auto",
                   progress: bool = False, callback=None,
                   options: IsospectralOptions | None = None) -> IsospectralResult:
    """Deform ``mesh`` so that its first eigenvalues match ``target`` (module docstring).

    Parameters
    ----------
    mesh : planar drum (z constant) or surface.
    target : (k,) target eigenvalues μ, ascending, or a :class:`Mesh` (then its first k
        eigenvalues under the same boundary condition and mass are the target).  Zero
        modes (Neumann, closed) are left out of the misfit.
    k : number of eigenvalues (default: all of ``target``; required for a Mesh target).
    boundary : ``"dirichlet"`` (default for planar drums) or ``"neumann"`` (default for
        surfaces; a closed surface has no boundary to constrain).
    weights : (k,) w_i (default 1: every relative error counts the same).
    modes : size of the smooth deformation basis — boundary Fourier frequencies (planar)
        or Laplace–Beltrami eigenvectors (surfaces), see :func:`planar_deformation_basis`
        and :func:`surface_deformation_basis`; a sequence runs a coarse-to-fine
        continuation, ``steps`` iterations per stage, each warm-started from the last;
        None (default): (2, 4, 8, 16) for drums, (10, 25, 50) for surfaces;
        0 → every vertex free (the raw problem of Cosmo et al.).
    steps, optimizer, lr : iterations per stage; ``"lbfgs"`` (SciPy's L-BFGS-B) or
        ``"adam"`` with step size ``lr`` (default 2e-3 of the mesh diameter).
    smooth, barrier, volume : regularizer weights (see module docstring).
    jitter, seed : the first stage starts from random coefficients of standard deviation
        ``jitter``·diameter (seeded): a symmetric start (a disk) has repeated eigenvalues,
        whose cluster-tied derivative (:mod:`~specgeo.inverse.spectra`) is symmetric too
        and would never break the symmetry.
    snapshot_every : keep the positions every that many iterations (default: 8 per stage).
    method : eigenvalue route of :meth:`SpectralProblem.eigenvalues`.
    progress : show a tqdm progress bar on stderr (if tqdm is installed).
    callback : called as ``callback(iteration, loss, eigenvalues)`` at every iterate.
    options : all of the above as one :class:`IsospectralOptions` (then leave the
        individual keywords at their defaults).
    """
    opts = _options(options, dict(
        boundary=boundary, mass=mass, weights=weights, modes=modes, steps=steps,
        optimizer=optimizer, lr=lr, smooth=smooth, barrier=barrier, volume=volume,
        rescale=rescale, jitter=jitter, seed=seed, snapshot_every=snapshot_every,
        method=method, progress=progress, callback=callback))
    planar, boundary, stages = _stages(mesh, opts)
    mu = _target(target, k, opts.mass, boundary)
    k = len(mu)
    w, use = _misfit_weights(opts.weights, mu)
    problem = (SpectralProblem.dirichlet(mesh, opts.mass) if boundary == "dirichlet" else
               SpectralProblem(mesh, mass=opts.mass))
    if opts.rescale:
        mesh = _rescaled(mesh, problem, mu, use)
    top = None if stages == [0] else stages[-1]
    G = (planar_deformation_basis(mesh, modes=top) if planar else
         surface_deformation_basis(mesh, modes=top))
    model = _Model(mesh, planar, G, opts.smooth, opts.barrier, opts.volume)
    loops = len(mesh.boundary_loops)
    width = [G.shape[1]] if top is None else [loops * (2 * m + 1) if planar else m
                                              for m in stages]
    diam = float(np.linalg.norm(np.ptp(mesh.vertices, axis=0)))
    lr = 2e-3 * diam if opts.lr is None else opts.lr
    if not (np.isfinite(opts.jitter) and opts.jitter >= 0):
        raise InputError(f"jitter must be ≥ 0, got {opts.jitter}")
    steps = opts.steps
    value_and_grad = _objective(problem, model, mu, w, k, opts.method)
    rec = _Recorder(mu, use, opts.snapshot_every or max(1, steps // 8), opts.callback,
                    _progress(steps * len(width), opts.progress))
    t0 = time.perf_counter()
    d = model.X0.shape[1]
    c = opts.jitter * diam * np.random.default_rng(opts.seed).standard_normal((width[0], d))
    for stage, r in enumerate(width):
        c = np.vstack([c, np.zeros((r - len(c), d))]).ravel()
        c = minimize(lambda z: value_and_grad(z, r), c, steps, opts.optimizer, lr,
                     lambda it, loss, state: rec(stage, loss, state)
                     if it > 0 or stage == 0 else None).reshape(r, d)
    rec.finish()
    final = rec.snaps[-1]
    verts = final if final.shape[1] == 3 else np.column_stack([final, np.zeros(len(final))])
    hist = rec.hist
    return IsospectralResult(Mesh(verts, mesh.faces), hist["eigenvalues"][-1], mu,
                             hist["eigenvalues"][0], {key: np.array(v) for key, v in hist.items()},
                             rec.snaps, rec.snap_steps, time.perf_counter() - t0)


def aligned_hausdorff(a, b, n_angles: int = 360) -> tuple[float, np.ndarray]:
    """Hausdorff distance between closed outlines a (p, 2) and b (q, 2) after the best
    rigid motion with reflection: centroids superposed, then the rotation (grid of
    ``n_angles`` plus a local refinement) and mirror minimizing it.  Both are first
    resampled at 400 points evenly spaced in arc length.

    Parameters
    ----------
    a, b : array_like, shapes (p, 2) and (q, 2)
        Closed outlines, vertices in order (extra columns, e.g. z, are dropped).
    n_angles : int, default 360
        Rotations of the initial grid, before a bounded scalar refinement around the best.

    Returns
    -------
    distance : float
        The symmetric Hausdorff distance after the motion, in outline units.
    moved : numpy.ndarray, shape (400, 2)
        The resampled ``a`` moved onto ``b``.
    """
    a, b = (_resample_closed(np.asarray(x, dtype=np.float64)[:, :2]) for x in (a, b))
    a = a - _polygon_centroid(a)
    b0 = _polygon_centroid(b)
    b = b - b0

    def dist(theta, mirror):
        c, s = np.cos(theta), np.sin(theta)
        p = (a * [1, -1] if mirror else a) @ np.array([[c, s], [-s, c]])
        return max(directed_hausdorff(p, b)[0], directed_hausdorff(b, p)[0]), p

    grid = 2 * np.pi * np.arange(n_angles) / n_angles
    best = min((dist(t, m)[0], t, m) for m in (False, True) for t in grid)
    res = minimize_scalar(lambda t: dist(t, best[2])[0],
                          bounds=(best[1] - 2 * np.pi / n_angles, best[1] + 2 * np.pi / n_angles),
                          method="bounded")
    d, p = dist(res.x, best[2]) if res.fun < best[0] else dist(best[1], best[2])
    return float(d), p + b0


def _polygon_centroid(p: np.ndarray) -> np.ndarray:
    q = np.roll(p, -1, axis=0)
    cross = p[:, 0] * q[:, 1] - q[:, 0] * p[:, 1]
    return ((p + q) * cross[:, None]).sum(0) / (3 * cross.sum())


def _resample_closed(p: np.ndarray, n: int = 400) -> np.ndarray:
    q = np.vstack([p, p[:1]])
    s = np.concatenate([[0], np.cumsum(np.linalg.norm(np.diff(q, axis=0), axis=1))])
    t = np.linspace(0, s[-1], n, endpoint=False)
    return np.column_stack([np.interp(t, s, q[:, 0]), np.interp(t, s, q[:, 1])])
