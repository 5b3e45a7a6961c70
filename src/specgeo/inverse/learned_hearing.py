"""Shape from spectrum, data-driven (Marin, Rampini, Castellani, Rodolà, Ovsjanikov, Melzi,
"Instant recovery of shape from spectrum via latent space connections", 3DV 2020).

A family of shapes with one connectivity (vertex i of every shape is the same point) is
learned by an autoencoder, and its latent space is connected to the first K non-zero
Laplace–Beltrami eigenvalues by two small networks::

    E : X ↦ z      point-wise MLP on (centred vertex, its mean-shape position) over a fixed
                   vertex subset, max- and mean-pooled (PointNet-style)
    D : z ↦ X      MLP to the coefficients of the family's leading principal displacement
                   modes: X = X̄ + Σ_j c_j(z) U_j (every vertex; the family's connectivity)
    π : λ ↦ z      MLP on the normalised spectrum  ŝ_i = (log λ_i − m_i)/σ_i
    ρ : z ↦ λ      MLP back to ŝ

trained jointly on (the shape terms divided by the mean shape's error and ŝ standardised,
so 1 means "no better than the family mean")::

    ‖D(E(X)) − X‖²  +  ‖ρ(E(X)) − ŝ(X)‖²  +  ‖π(ŝ(X)) − sg(E(X))‖²  [+ c·‖D(π(ŝ(X))) − X‖²]

(sg: stop-gradient — π follows the code; letting the third term pull E towards π made the
code collapse to a constant on a small family).  The bracketed recovery term (weight
``cycle``, 0 gives the paper's three terms) trains the
path actually used for recovery end to end.  Recovery from eigenvalues alone is instant:
``X = D(π(ŝ))``; the *latent refinement* of the paper then minimises ``‖ρ(z) − ŝ‖²`` over
z from ``π(ŝ)`` (a few L-BFGS steps on a 16-dimensional problem), with no eigensolve.

Style/pose transfer through the spectrum (the Eurographics 2022 tutorial on inverse
spectral geometry, Marin et al.'s application)::

    v* = argmin_v ‖ŝ(X_style) − ρ(v)‖² + w‖v − E(X_pose)‖²,     X = D(v*)

keeps the latent code close to the pose donor's while its predicted spectrum moves to the
style donor's — the spectrum is nearly blind to pose (isometries keep it) and sensitive to
body shape, so the result takes the pose of one and the shape of the other.  The output
has the family's connectivity, so it is also a dense correspondence to the pose donor.

Eigenvalues come from :func:`specgeo.operators.cotan_laplacian` and
:func:`specgeo.spectrum.eigenbasis` (by default FEM mass, Neumann — the defaults of
``specgeo spectrum``).  Models are saved as a folder holding ``config.json`` (connectivity,
K, normalisation, architecture) and ``weights.pt`` (a state dict of tensors, read back with
``torch.load(..., weights_only=True)``: no pickled objects).
"""

from __future__ import annotations

import json
import sys
import time
import warnings
from dataclasses import dataclass, field
from itertools import pairwise
from pathlib import Path

import numpy as np
import torch
from scipy.spatial.distance import directed_hausdorff

from ..errors import InputError, MeshError, SpecgeoWarning, SpectrumError
from ..io_safety import atomic_path, atomic_write
from ..linalg import single_blas_thread
from ..mesh.core import Mesh
from ..operators import cotan_laplacian
from ..spectrum import eigenbasis

FORMAT = "specgeo-hearing-1"
_ZERO_TOL = 1e-6  # an eigenvalue below this fraction of the K-th one counts as a zero mode
_FAR = 10.0  # standard deviations of log λ_i beyond which a spectrum is out of the family


# --------------------------------------------------------------------------- data

def shared_faces(meshes) -> np.ndarray:
    """The one face array of a family; raises :class:`MeshError` naming the first mesh
    whose vertex count or faces differ from the first mesh's."""
    meshes = list(meshes)
    if len(meshes) < 2:
        raise MeshError(f"a shape family needs at least 2 meshes, got {len(meshes)}")
    first = meshes[0]
    for i, m in enumerate(meshes[1:], 1):
        if m.n_vertices != first.n_vertices or not np.array_equal(m.faces, first.faces):
            raise MeshError(f"mesh {i} does not share the connectivity of mesh 0 "
                            f"({m.n_vertices} vs {first.n_vertices} vertices, "
                            f"{m.n_faces} vs {first.n_faces} faces"
                            f"{'' if m.n_faces != first.n_faces else ', different faces'})")
    return np.asarray(first.faces)


def family_spectra(vertices, faces, k: int, *, mass: str = "fem",
                   boundary: str = "neumann", progress: bool = False) -> tuple[np.ndarray, int]:
    """First k non-zero eigenvalues of each shape (``vertices``: (N, n, 3)) with the zero
    modes of the first shape's spectrum counted in front: returns ((N, n_zero + k)
    eigenvalues, n_zero)."""
    bar = _bar(len(vertices), "spectra", progress)
    rows, n_zero = [], None
    for v in vertices:
        with single_blas_thread():  # a small dense solve is slower threaded
            op = cotan_laplacian(Mesh(v, faces), mass=mass, boundary=boundary)
            if n_zero is None:
                lam = eigenbasis(op, k + 1).eigenvalues
                n_zero = int(np.sum(lam <= _ZERO_TOL * lam[-1]))
                if n_zero > 1:
                    lam = eigenbasis(op, n_zero + k).eigenvalues
            else:
                lam = eigenbasis(op, n_zero + k).eigenvalues
        rows.append(lam[:n_zero + k])
        if bar is not None:
            bar.update(1)
    if bar is not None:
        bar.close()
    return np.array(rows), n_zero


def interpolate_pairs(vertices, count: int, seed: int = 0) -> np.ndarray:
    """``count`` new shapes ``(1 − t)X_a + tX_b`` in coordinate space, (a, b) random distinct
    members of ``vertices`` (N, n, 3), t uniform in [0, 1] (augmentation of a small family)."""
    vertices = np.asarray(vertices, dtype=np.float64)
    rng = np.random.default_rng(seed)
    out = np.empty((count, *vertices.shape[1:]))
    for j in range(count):
        a, b = rng.choice(len(vertices), 2, replace=False)
        t = rng.uniform()
        out[j] = (1 - t) * vertices[a] + t * vertices[b]
    return out


# --------------------------------------------------------------------------- the model

def _mlp(sizes, last_linear: bool = True) -> torch.nn.Sequential:
    layers = []
    for i, (a, b) in enumerate(pairwise(sizes)):
        layers.append(torch.nn.Linear(a, b))
        if i < len(sizes) - 2 or not last_linear:
            layers.append(torch.nn.ReLU())
    return torch.nn.Sequential(*layers)


class SpectralAutoencoder(torch.nn.Module):
    """E, D, π, ρ of the module docstring, with the family's normalisation as buffers.

    ``config`` (JSON-serialisable) holds ``n_vertices``, ``k``, ``latent``, ``width``,
    ``encoder_points`` and ``faces``; the buffers ``template`` (the family's mean
    normalised shape), ``scale`` (coordinates are ``(X − centroid)/scale``),
    ``spec_mean``/``spec_std`` (of log λ) and ``sample`` (the vertices the encoder sees)
    travel in the state dict.
    """

    def __init__(self, config: dict):
        super().__init__()
        self.config = dict(config)
        n, k, d, w = (int(config[key]) for key in ("n_vertices", "k", "latent", "width"))
        self.points = _mlp([6, 32, 64, w], last_linear=False)
        self.head = _mlp([2 * w, w, d])
        m = int(config["modes"])
        self.decoder = _mlp([d, w, 2 * w, m])
        self.pi = _mlp([k, w // 2, w // 2, d])
        self.rho = _mlp([d, w // 2, w // 2, k])
        self.register_buffer("template", torch.zeros(n, 3, dtype=torch.float32))
        self.register_buffer("basis", torch.zeros(m, n, 3, dtype=torch.float32))
        self.register_buffer("scale", torch.ones((), dtype=torch.float32))
        self.register_buffer("spec_mean", torch.zeros(k, dtype=torch.float32))
        self.register_buffer("spec_std", torch.ones(k, dtype=torch.float32))
        self.register_buffer("sample", torch.arange(min(n, int(config["encoder_points"]))))

    # tensors in the normalised frame ------------------------------------------------
    def encode(self, Y: torch.Tensor) -> torch.Tensor:
        """(B, n, 3) normalised shapes → (B, latent)."""
        T = self.template[self.sample].expand(len(Y), -1, -1)
        f = self.points(torch.cat([Y[:, self.sample], T], dim=2))
        return self.head(torch.cat([f.max(dim=1).values, f.mean(dim=1)], dim=1))

    def decode(self, z: torch.Tensor) -> torch.Tensor:
        """(B, latent) → (B, n, 3) normalised shapes."""
        return self.template + torch.einsum("bm,mnc->bnc", self.decoder(z), self.basis)

    # numpy in, numpy out ------------------------------------------------------------
    @property
    def faces(self) -> np.ndarray:
        return np.asarray(self.config["faces"], dtype=np.int64)

    @property
    def n_zero(self) -> int:
        return int(self.config["n_zero"])

    @property
    def mean_shape(self) -> np.ndarray:
        """(n, 3) the family's mean shape (centred, in the family's units)."""
        return self.to_vertices(self.template)

    def normalise_shapes(self, vertices) -> torch.Tensor:
        X = torch.as_tensor(np.array(vertices, dtype=np.float64)).reshape(
            -1, int(self.config["n_vertices"]), 3)
        return ((X - X.mean(dim=1, keepdim=True)) / self.scale.double()).float()

    def to_vertices(self, Y: torch.Tensor) -> np.ndarray:
        return Y.detach().double().numpy() * float(self.scale)

    def normalise_spectra(self, eigenvalues) -> torch.Tensor:
        """ŝ of (B, ≥ n_zero + k) eigenvalues (zero modes first, as the family's spectra):
        raises :class:`SpectrumError` if too few, not ascending, or the zero modes are not
        where the model expects them; eigenvalues past n_zero + k are ignored."""
        lam = np.atleast_2d(np.asarray(eigenvalues, dtype=np.float64))
        need, k = self.n_zero + int(self.config["k"]), int(self.config["k"])
        if lam.ndim != 2 or lam.shape[1] < need:
            raise SpectrumError(f"the model needs {need} eigenvalues ({self.n_zero} zero "
                                f"mode(s) then {k} non-zero ones), got {lam.shape[-1]}")
        lam = lam[:, :need]
        if not np.isfinite(lam).all() or (np.diff(lam, axis=1) < 0).any():
            raise SpectrumError("eigenvalues must be finite and ascending")
        top = lam[:, -1:]
        if (np.abs(lam[:, :self.n_zero]) > _ZERO_TOL * top).any() or \
                (lam[:, self.n_zero:] <= _ZERO_TOL * top).any():
            raise SpectrumError(f"expected {self.n_zero} zero eigenvalue(s) first, then "
                                f"positive ones (the model was trained on spectra with the "
                                f"zero mode included); got {lam[0, :self.n_zero + 1].tolist()}…")
        s = torch.as_tensor(np.log(lam[:, self.n_zero:]), dtype=torch.float32)
        s = (s - self.spec_mean) / self.spec_std
        far = float(s.abs().max())
        if far > _FAR:
            warnings.warn(f"the spectrum lies {far:.0f} standard deviations from the training "
                          f"family's (a different scale or shape class?): the result is an "
                          f"extrapolation", SpecgeoWarning, stacklevel=3)
        return s

    def to_eigenvalues(self, s: torch.Tensor) -> np.ndarray:
        return np.exp((s * self.spec_std + self.spec_mean).detach().double().numpy())


@dataclass
class HearingFit:
    """Outcome of :func:`train_hearing`: the model, per-epoch loss terms (``history``:
    ``reconstruction``, ``spectrum``, ``latent``, ``recovery``, ``total``), the training
    shapes' eigenvalues and the seconds spent on spectra and on training."""

    model: SpectralAutoencoder
    history: dict = field(default_factory=dict)
    eigenvalues: np.ndarray | None = None
    seconds_spectra: float = 0.0
    seconds_training: float = 0.0


def train_hearing(meshes, k: int = 20, *, eigenvalues=None, augment: int = 0,
                  latent: int = 16, width: int = 256, encoder_points: int = 512,
                  modes: int = 64,
                  epochs: int = 300, batch: int = 16, lr: float = 1e-3,
                  cycle: float = 1.0, mass: str = "fem", boundary: str = "neumann",
                  seed: int = 0, threads: int = 1, progress: bool = False) -> HearingFit:
    """Train E, D, π, ρ (module docstring) on a family of shapes with one connectivity.

    Parameters
    ----------
    meshes : sequence of :class:`Mesh` sharing one face array (checked).
    k : number of non-zero eigenvalues the model hears.
    eigenvalues : optional precomputed (N, ≥ n_zero + k) spectra of ``meshes`` (zero modes
        first); computed with ``cotan_laplacian(mass, boundary)`` + ``eigenbasis`` if None.
    augment : number of extra shapes interpolated between random pairs in coordinate space
        (:func:`interpolate_pairs`), each with its own computed spectrum.
    latent, width, encoder_points : latent size, hidden width, number of vertices (a fixed
        random subset) the point-wise encoder pools over.
    modes : number of principal displacement modes of the training shapes the decoder
        combines (at most the number of shapes).
    epochs, batch, lr : Adam with cosine-decayed step size.
    cycle : weight of the end-to-end recovery term ‖D(π(ŝ)) − X‖² (0: the paper's loss).
    seed : seeds the augmentation, the encoder's vertex subset and the initial weights.
    threads : torch threads while training (the previous setting is restored; on a
        loaded machine one thread was 18× faster per step than two, measured).
    progress : tqdm bars on stderr.

    Returns
    -------
    HearingFit

    Raises
    ------
    MeshError : the meshes do not share one connectivity.
    InputError : bad sizes.
    """
    meshes = list(meshes)
    faces = shared_faces(meshes)
    if k < 1 or latent < 1 or width < 8 or epochs < 1 or batch < 1 or augment < 0:
        raise InputError("k, latent, epochs, batch must be ≥ 1, width ≥ 8, augment ≥ 0")
    V = np.stack([m.vertices for m in meshes]).astype(np.float64)
    t0 = time.perf_counter()
    if eigenvalues is None:
        lam, n_zero = family_spectra(V, faces, k, mass=mass, boundary=boundary,
                                     progress=progress)
    else:
        lam = np.asarray(eigenvalues, dtype=np.float64)
        if lam.shape[0] != len(V):
            raise InputError(f"{lam.shape[0]} spectra for {len(V)} meshes")
        n_zero = int((lam[0] <= _ZERO_TOL * lam[0, -1]).sum())
        lam = lam[:, :n_zero + k]
    if augment:
        Va = interpolate_pairs(V, augment, seed)
        la, _ = family_spectra(Va, faces, k, mass=mass, boundary=boundary, progress=progress)
        V, lam = np.concatenate([V, Va]), np.concatenate([lam, la[:, :n_zero + k]])
    t_spec = time.perf_counter() - t0
    if lam.shape[1] < n_zero + k:
        raise InputError(f"need {n_zero + k} eigenvalues per shape, got {lam.shape[1]}")

    rng = np.random.default_rng(seed)
    n = V.shape[1]
    config = {"format": FORMAT, "n_vertices": n, "k": int(k), "n_zero": n_zero,
              "latent": int(latent), "width": int(width),
              "encoder_points": int(min(encoder_points, n)),
              "modes": int(min(modes, len(V))), "mass": mass,
              "boundary": boundary, "faces": faces.tolist()}
    before = torch.get_num_threads()
    torch.set_num_threads(max(1, int(threads)))
    try:
        torch.manual_seed(seed)
        model = SpectralAutoencoder(config)
        Xc = V - V.mean(axis=1, keepdims=True)
        scale = float(np.sqrt((Xc ** 2).sum(axis=2).mean()))
        model.scale.fill_(scale)
        model.sample.copy_(torch.as_tensor(np.sort(rng.choice(n, config["encoder_points"],
                                                               replace=False))))
        Y = model.normalise_shapes(V)
        model.template.copy_(Y.mean(dim=0))
        model.basis.copy_(_principal_modes(Y - model.template, config["modes"]))
        logs = np.log(lam[:, n_zero:])
        model.spec_mean.copy_(torch.as_tensor(logs.mean(axis=0)))
        model.spec_std.copy_(torch.as_tensor(np.maximum(logs.std(axis=0), 1e-6)))
        S = model.normalise_spectra(lam)
        history = _fit(model, Y, S, epochs, batch, lr, cycle, seed, progress)
    finally:
        torch.set_num_threads(before)
    model.eval()
    return HearingFit(model, history, lam, t_spec, time.perf_counter() - t0 - t_spec)


def _principal_modes(D: torch.Tensor, m: int) -> torch.Tensor:
    """The m leading principal directions of the displacements D (N, n, 3), each scaled by
    its standard deviation over the family (so the decoder's outputs are O(1))."""
    _, sv, Vt = torch.linalg.svd(D.reshape(len(D), -1).double(), full_matrices=False)
    return ((sv[:m, None] / np.sqrt(len(D))) * Vt[:m]).reshape(m, -1, 3).float()


def _losses(model, Y, S, base):
    z = model.encode(Y)
    rec = ((model.decode(z) - Y) ** 2).mean() / base
    spec = ((model.rho(z) - S) ** 2).mean()
    zp = model.pi(S)
    zt = z.detach()  # π follows the code; pulling E towards π would let the code collapse
    lat = ((zp - zt) ** 2).mean()
    recov = ((model.decode(zp) - Y) ** 2).mean() / base
    return rec, spec, lat, recov


def _fit(model, Y, S, epochs, batch, lr, cycle, seed, progress) -> dict:
    opt = torch.optim.Adam(model.parameters(), lr=lr)
    sched = torch.optim.lr_scheduler.CosineAnnealingLR(opt, epochs, eta_min=lr * 1e-2)
    base = ((Y - model.template) ** 2).mean().clamp_min(1e-12)  # the mean shape's error
    gen = torch.Generator().manual_seed(seed)
    keys = ("reconstruction", "spectrum", "latent", "recovery", "total")
    history = {key: [] for key in keys}
    bar = _bar(epochs, "hear-train", progress)
    for _ in range(epochs):
        model.train()
        sums = np.zeros(5)
        for idx in torch.randperm(len(Y), generator=gen).split(batch):
            terms = _losses(model, Y[idx], S[idx], base)
            loss = terms[0] + terms[1] + terms[2] + cycle * terms[3]
            opt.zero_grad()
            loss.backward()
            opt.step()
            sums += len(idx) * np.array([float(t.detach()) for t in (*terms, loss)])
        sched.step()
        for key, v in zip(keys, sums / len(Y)):
            history[key].append(float(v))
        if bar is not None:
            bar.update(1)
            bar.set_postfix(rec=f"{history['reconstruction'][-1]:.3f}",
                            recov=f"{history['recovery'][-1]:.3f}")
    if bar is not None:
        bar.close()
    return {key: np.array(v) for key, v in history.items()}


def _bar(total: int, desc: str, enabled: bool):
    if not enabled:
        return None
    from tqdm import tqdm
    return tqdm(total=total, file=sys.stderr, desc=desc, leave=False)


# --------------------------------------------------------------------------- recovery

@dataclass
class Recovery:
    """Outcome of :func:`recover_shape`: the shape(s), the latent code(s), the relative
    misfit ``‖ρ(z) − ŝ‖²/K`` of the predicted spectrum before and after refinement, and
    the eigenvalues ρ predicts for the result."""

    vertices: np.ndarray
    faces: np.ndarray
    latent: np.ndarray
    misfit_initial: np.ndarray
    misfit: np.ndarray
    predicted_eigenvalues: np.ndarray
    seconds: float

    @property
    def meshes(self) -> list[Mesh]:
        return [Mesh(v, self.faces) for v in self.vertices]


def _refine(model, z0, objective, steps):
    z = z0.detach().clone().requires_grad_(True)
    if steps <= 0:
        return z.detach()
    opt = torch.optim.LBFGS([z], lr=1.0, max_iter=int(steps), line_search_fn="strong_wolfe")

    def closure():
        opt.zero_grad()
        value = objective(z)
        value.backward()
        return value

    opt.step(closure)
    return z.detach()


def recover_shape(model: SpectralAutoencoder, eigenvalues, refine: int = 0) -> Recovery:
    """Shape(s) from eigenvalues alone: ``X = D(π(ŝ))``, optionally with the latent
    refinement ``min_z ‖ρ(z) − ŝ‖²`` from ``π(ŝ)`` (``refine`` L-BFGS iterations).

    Parameters
    ----------
    model : a trained :class:`SpectralAutoencoder`.
    eigenvalues : (m,) or (B, m) spectra, zero mode(s) included, m ≥ n_zero + k (extra
        eigenvalues are ignored).
    refine : L-BFGS iterations of the latent refinement (0: instant recovery).

    Returns
    -------
    Recovery : vertices (B, n, 3), centred at the origin, in the family's frame.

    Raises
    ------
    SpectrumError : too few eigenvalues, or not a spectrum like the family's.
    """
    t0 = time.perf_counter()
    model.eval()
    S = model.normalise_spectra(eigenvalues)
    with torch.no_grad():
        z0 = model.pi(S)
        m0 = ((model.rho(z0) - S) ** 2).mean(dim=1)
    with torch.enable_grad():
        z = _refine(model, z0, lambda v: ((model.rho(v) - S) ** 2).sum(), refine)
    with torch.no_grad():
        s = model.rho(z)
        Y = model.decode(z)
    return Recovery(model.to_vertices(Y), model.faces, z.numpy().astype(np.float64),
                    m0.double().numpy(), ((s - S) ** 2).mean(dim=1).double().numpy(),
                    model.to_eigenvalues(s), time.perf_counter() - t0)


@dataclass
class Transfer:
    """Outcome of :func:`transfer_style`: the shape with the pose donor's latent prior and
    the style donor's spectrum, the latent codes, and ``‖ρ(v) − ŝ_style‖²/K`` at the pose
    donor's code (``misfit_initial``) and at the result (``misfit``)."""

    mesh: Mesh
    latent: np.ndarray
    pose_latent: np.ndarray
    misfit_initial: float
    misfit: float


def transfer_style(model: SpectralAutoencoder, pose, style_eigenvalues, weight: float = 1.0,
                   steps: int = 50) -> Transfer:
    """Pose of one shape, spectrum (body shape) of another, through the latent space::

        v* = argmin_v ‖ŝ_style − ρ(v)‖² + w·‖v − E(X_pose)‖²/σ_z²,   X = D(v*)

    (σ_z² the mean squared entry of E(X_pose), so ``weight`` is scale-free).

    Parameters
    ----------
    model : a trained :class:`SpectralAutoencoder`.
    pose : the pose donor, a :class:`Mesh` or (n, 3) vertices with the family's connectivity.
    style_eigenvalues : the style donor's spectrum (zero mode(s) first, ≥ n_zero + k values).
    weight : w; large keeps the pose donor, 0 is pure recovery from the style spectrum.
    steps : L-BFGS iterations.

    Returns
    -------
    Transfer

    Raises
    ------
    SpectrumError : a spectrum the model cannot read; MeshError : wrong vertex count.
    """
    if weight < 0:
        raise InputError(f"weight must be ≥ 0, got {weight}")
    model.eval()
    X = pose.vertices if isinstance(pose, Mesh) else np.asarray(pose, dtype=np.float64)
    if X.shape != (int(model.config["n_vertices"]), 3):
        raise MeshError(f"the pose donor must have the family's {model.config['n_vertices']} "
                        f"vertices, got {X.shape[0]}")
    S = model.normalise_spectra(style_eigenvalues)
    with torch.no_grad():
        zp = model.encode(model.normalise_shapes(X))
        sigma2 = (zp ** 2).mean().clamp_min(1e-12)
        m0 = float(((model.rho(zp) - S) ** 2).mean())

    def objective(v):
        return ((model.rho(v) - S) ** 2).sum() + weight * ((v - zp) ** 2).sum() / sigma2

    with torch.enable_grad():
        v = _refine(model, zp, objective, steps)
    with torch.no_grad():
        m1 = float(((model.rho(v) - S) ** 2).mean())
        Y = model.decode(v)
    return Transfer(Mesh(model.to_vertices(Y)[0], model.faces), v.numpy()[0].astype(float),
                    zp.numpy()[0].astype(float), m0, m1)


# --------------------------------------------------------------------------- files

def save_hearing_model(model: SpectralAutoencoder, folder) -> Path:
    """Write ``folder/config.json`` and ``folder/weights.pt`` (tensors only); returns the
    folder."""
    folder = Path(folder)
    folder.mkdir(parents=True, exist_ok=True)
    # each file replaced atomically; the config last, so a killed save never pairs a new
    # config with old weights of another shape
    with atomic_path(folder / "weights.pt") as tmp:
        torch.save({key: t.detach().clone() for key, t in model.state_dict().items()}, tmp)
    with atomic_write(folder / "config.json", "w") as fh:
        fh.write(json.dumps(model.config))
    return folder


_SIZES = ("n_vertices", "k", "latent", "width", "modes", "encoder_points")


def _check_config(config: dict, cfg_path: Path, weights_bytes: int) -> None:
    """A model config checked before anything is allocated: sizes are positive integers,
    the faces index the vertices, and the weights file is large enough to hold the buffers
    the sizes imply (a crafted config cannot make the loader allocate more than that)."""
    sizes = {key: config.get(key) for key in (*_SIZES, "n_zero")}
    if not all(isinstance(v, int) and not isinstance(v, bool) for v in sizes.values()) or \
            min(sizes[key] for key in _SIZES) < 1 or sizes["n_zero"] < 0:
        raise InputError(f"{cfg_path}: {', '.join(_SIZES)} must be positive integers and "
                         "n_zero a non-negative one")
    n, m = sizes["n_vertices"], sizes["modes"]
    if 4 * 3 * n * (m + 1) > weights_bytes:
        raise InputError(f"{cfg_path}: {n} vertices × {m} modes need more weights than "
                         f"{cfg_path.parent / 'weights.pt'} holds ({weights_bytes} bytes)")
    faces = np.asarray(config.get("faces", []))
    if faces.ndim != 2 or faces.shape[1:] != (3,) or faces.dtype.kind not in "iu" or \
            faces.min() < 0 or faces.max() >= n:
        raise InputError(f"{cfg_path}: faces must be triples of vertex indices below {n}")


def load_hearing_model(folder) -> SpectralAutoencoder:
    """Read a folder written by :func:`save_hearing_model` (``weights_only=True``).

    Raises
    ------
    InputError : not a specgeo hearing model (missing files, wrong format, mismatched
        weights).
    """
    folder = Path(folder)
    cfg_path, w_path = folder / "config.json", folder / "weights.pt"
    if not cfg_path.is_file() or not w_path.is_file():
        raise InputError(f"{folder}: not a hearing model (needs config.json and weights.pt)")
    try:
        config = json.loads(cfg_path.read_text())
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise InputError(f"{cfg_path}: not a JSON config ({exc})") from exc
    if not isinstance(config, dict) or config.get("format") != FORMAT:
        raise InputError(f"{cfg_path}: not a {FORMAT} config")
    _check_config(config, cfg_path, w_path.stat().st_size)
    model = SpectralAutoencoder(config)
    try:
        model.load_state_dict(torch.load(w_path, weights_only=True, map_location="cpu"))
    except (RuntimeError, KeyError, TypeError) as exc:
        raise InputError(f"{w_path}: weights do not match the config: {exc}") from exc
    return model.eval()


# --------------------------------------------------------------------------- measures

def rigid_align(a, b) -> np.ndarray:
    """``a`` (n, 3) moved onto ``b`` (n, 3) by the rotation and translation minimising
    Σ‖R a_i + t − b_i‖² (vertex i ↔ vertex i; Kabsch, W. Kabsch, "A solution for the best
    rotation to relate two sets of vectors", Acta Cryst. A 1976; no reflection)."""
    a, b = np.asarray(a, dtype=np.float64), np.asarray(b, dtype=np.float64)
    ca, cb = a.mean(axis=0), b.mean(axis=0)
    U, _, Vt = np.linalg.svd((a - ca).T @ (b - cb))
    D = np.diag([1.0, 1.0, np.sign(np.linalg.det(U @ Vt))])
    return (a - ca) @ (U @ D @ Vt) + cb


def aligned_vertex_error(a, b) -> float:
    """Mean per-vertex distance ‖a_i − b_i‖ after :func:`rigid_align` of a onto b."""
    return float(np.linalg.norm(rigid_align(a, b) - np.asarray(b), axis=1).mean())


def aligned_hausdorff3(a, b) -> float:
    """Symmetric Hausdorff distance between the vertex sets after :func:`rigid_align`."""
    p, q = rigid_align(a, b), np.asarray(b, dtype=np.float64)
    return float(max(directed_hausdorff(p, q)[0], directed_hausdorff(q, p)[0]))
