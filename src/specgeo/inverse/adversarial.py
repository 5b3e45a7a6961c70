"""Universal spectral adversarial attacks (Rampini, Pestarini, Cosmo, Melzi, Rodolà,
"Universal Spectral Adversarial Attacks for Deformable Shapes", CVPR 2021).

A perturbation written in vertex coordinates needs a correspondence to be applied to
another shape; written in each shape's own low-frequency Laplace–Beltrami eigenbasis it
does not, so one set of coefficients can be *universal*: shared by every shape, it moves
each one by a smooth displacement of the same spectral content.  Here the displacement of
a shape X (area A, B-orthonormal eigenfunctions φ_1 … φ_k after the constant ones) is::

    D = A · Φ_k α,      α ∈ R^{k×3}  (one coefficient per eigenfunction and axis),

so ``D`` lies in span(Φ_k) and its area-weighted RMS length relative to the shape's size
√A is exactly ``‖α‖_F`` (``Φᵀ B Φ = I`` gives ``∫|D|² = A²‖α‖²``): the budget
``‖α‖_F ≤ ε`` means "RMS displacement at most ε·√A" on every shape, at every scale.
Eigenfunctions are defined up to sign; each φ_i is oriented so that its third moment
``∫ φ_i³`` is non-negative (an intrinsic rule, so poses of one shape agree), which makes
the same α mean the same deformation on shapes whose eigenfunctions correspond.  The
axes of α are the coordinate axes: shapes are assumed to be in a common orientation (as
the registered, aligned shapes of the paper).

The universal α is found by projected gradient descent (Adam, then rescaling into the
ball ``‖α‖_F ≤ ε``) on the mean clipped margin of the attacked model over a training set::

    min_α  (1/|S|) Σ_{s∈S} max(m_s(X_s + A_s Φ_s α), −κ)

with m_s > 0 when shape s is classified correctly (the universal-perturbation objective
of Moosavi-Dezfooli et al., "Universal adversarial perturbations", CVPR 2017, restricted
to the spectral subspace as in Rampini et al.; S: the shapes correct before the attack).
Two attacked models:

* :class:`ShapeClassifier` — a PointNet-style network (Qi et al., "PointNet: deep learning
  on point sets for 3D classification and segmentation", CVPR 2017) on the vertices,
  centred and divided by √A; margin ``z_y − max_{j≠y} z_j`` of its logits;
* :class:`ShapeDNARetrieval` — nearest-neighbour classification by ShapeDNA distance
  (Reuter, Wolter, Peinecke, "Laplace–Beltrami spectra as 'Shape-DNA' of surfaces and
  solids", CAD 2006) to a labelled gallery; margin ``(d_other − d_same)/(d_other + d_same)``
  of the nearest gallery shapes of another and of the own class, differentiated through
  the eigenvalues (:class:`~specgeo.inverse.spectra.SpectralProblem`).

Rampini et al. put the universal perturbation on the Laplacian eigenvalues and decode the
perturbed spectrum to geometry with a learned shape-from-spectrum model (Marin et al.,
3DV 2020); this module perturbs in the low-frequency eigenbasis instead (no decoder, no
fixed-connectivity family), which keeps the two properties the attack rests on: one
perturbation for every shape, and no correspondence needed to apply it.
"""

from __future__ import annotations

import time
from dataclasses import dataclass

import numpy as np
import torch

from ..errors import InputError
from ..mesh.core import Mesh
from ..operators import cotan_laplacian, mass_matrix
from ..retrieval import shapedna as dna
from ..spectrum import eigenbasis
from .spectra import SpectralProblem

# ------------------------------------------------------------------ the perturbation


def _check_mesh(mesh) -> Mesh:
    if not isinstance(mesh, Mesh):
        raise InputError(f"expected a specgeo Mesh, got {type(mesh).__name__}")
    return mesh


def perturbation_basis(mesh: Mesh, k: int, *, mass: str = "fem") -> np.ndarray:
    """The (n, k) matrix ``A·Φ_k`` that maps coefficients α (k, 3) to a displacement.

    Parameters
    ----------
    mesh : the shape (a :class:`~specgeo.mesh.Mesh`).
    k : number of eigenfunctions after the constant (zero-eigenvalue) ones.
    mass : mass matrix of :func:`~specgeo.operators.cotan_laplacian` (``"fem"``, ...).

    Returns
    -------
    (n, k) array ``A·φ_i`` (A the area, ``Φᵀ B Φ = I``), each φ_i oriented so that
    ``Σ_v w_v φ_i(v)³ ≥ 0`` (w the lumped vertex areas).  ``basis @ α`` has area-weighted
    RMS length ``‖α‖_F·√A``.

    Raises
    ------
    InputError : k < 1, or more eigenfunctions than the mesh has after its zero modes.
    """
    mesh = _check_mesh(mesh)
    n_zero = mesh.n_components
    if not (isinstance(k, (int, np.integer)) and 1 <= k <= mesh.n_vertices - n_zero - 1):
        raise InputError(f"k must be in [1, {mesh.n_vertices - n_zero - 1}] for a mesh of "
                         f"{mesh.n_vertices} vertices and {n_zero} component(s), got {k}")
    count = n_zero + int(k)
    # ARPACK's shift-invert for a few pairs; the full dense solve only for tiny meshes
    basis = eigenbasis(cotan_laplacian(mesh, mass=mass), count,
                       method="arpack" if 2 * count < mesh.n_vertices else "dense")
    phi = basis.eigenvectors[:, n_zero:]
    return mesh.area * phi * _signs(mesh, phi, np.asarray(basis.mass.sum(axis=1)).ravel())


def _signs(mesh: Mesh, phi: np.ndarray, weights: np.ndarray) -> np.ndarray:
    """±1 per eigenfunction: its largest moment against the centred monomials of degree
    1 and 2 of the √A-normalised coordinates made positive."""
    X = mesh.vertices - weights @ mesh.vertices / weights.sum()
    X = X / np.sqrt(mesh.area)
    i, j = np.triu_indices(3)
    mono = np.hstack([X, X[:, i] * X[:, j]])
    mono -= weights @ mono / weights.sum()
    moments = (weights[:, None] * mono).T @ phi  # (9, k)
    pick = moments[np.abs(moments).argmax(axis=0), np.arange(phi.shape[1])]
    return np.where(pick < 0, -1.0, 1.0)


def _check_alpha(alpha, k: int | None = None) -> np.ndarray:
    a = np.asarray(alpha, dtype=np.float64)
    if a.ndim != 2 or a.shape[1] != 3 or (k is not None and a.shape[0] != k):
        want = f"({k}, 3)" if k is not None else "(k, 3)"
        raise InputError(f"coefficients must be a {want} array, got shape {a.shape}")
    if not np.isfinite(a).all():
        raise InputError("coefficients must be finite")
    return a


def perturb(mesh: Mesh, alpha, basis=None, *, mass: str = "fem") -> Mesh:
    """The shape displaced by ``A·Φ_k α`` (same faces).

    Parameters
    ----------
    mesh : the shape.
    alpha : (k, 3) spectral coefficients; ``‖α‖_F`` is the relative RMS displacement.
    basis : its :func:`perturbation_basis` (computed when None).
    mass : mass kind when the basis is computed here.

    Returns
    -------
    A new :class:`~specgeo.mesh.Mesh` with vertices ``X + basis @ α``.

    Raises
    ------
    InputError : α not a finite (k, 3) array, or a basis of the wrong shape.
    """
    mesh = _check_mesh(mesh)
    a = _check_alpha(alpha)
    if basis is None:
        basis = perturbation_basis(mesh, len(a), mass=mass)
    basis = np.asarray(basis, dtype=np.float64)
    if basis.shape != (mesh.n_vertices, len(a)):
        raise InputError(f"basis must be ({mesh.n_vertices}, {len(a)}), got {basis.shape}")
    return Mesh(mesh.vertices + basis @ a, mesh.faces)


def relative_displacement(mesh: Mesh, perturbed: Mesh, *, mass: str = "fem") -> float:
    """Area-weighted RMS displacement relative to the shape's size:
    ``sqrt(tr(Dᵀ B D) / A) / √A`` with D = perturbed − original vertices and B, A the
    original's mass matrix and area (equal to ``‖α‖_F`` for :func:`perturb`).

    Parameters
    ----------
    mesh, perturbed : Mesh
        The original and the displaced shape (same vertex count and order).
    mass : str
        Mass kind of the original's mass matrix B.

    Raises
    ------
    InputError : the two meshes do not share the vertex count.
    """
    mesh, perturbed = _check_mesh(mesh), _check_mesh(perturbed)
    if perturbed.n_vertices != mesh.n_vertices:
        raise InputError(f"vertex counts differ: {mesh.n_vertices} and {perturbed.n_vertices}")
    d = perturbed.vertices - mesh.vertices
    B = mass_matrix(mesh, mass)
    return float(np.sqrt(max(np.einsum("ij,ij->", d, B @ d), 0.0)) / mesh.area)


def random_coefficients(k: int, epsilon: float, *, seed: int = 0) -> np.ndarray:
    """Coefficients drawn uniformly on the sphere ``‖α‖_F = ε`` in R^{k×3} (the random
    spectral perturbation of a given size, the attack's baseline).

    Parameters
    ----------
    k : int
        Number of eigenfunctions (rows of α).
    epsilon : float
        The Frobenius norm ε ≥ 0 of α: the RMS displacement relative to √area.
    seed : int
        Seed of NumPy's generator.

    Returns
    -------
    (k, 3) float array with ``‖α‖_F = ε``.
    """
    _check_budget(k, epsilon)
    g = np.random.default_rng(seed).normal(size=(int(k), 3))
    return float(epsilon) * g / np.linalg.norm(g)


def _check_budget(k, epsilon) -> None:
    if not (isinstance(k, (int, np.integer)) and k >= 1):
        raise InputError(f"k must be a positive integer, got {k!r}")
    if not (np.isfinite(epsilon) and epsilon >= 0):
        raise InputError(f"epsilon must be a finite non-negative number, got {epsilon!r}")


# ------------------------------------------------------------------ attacked models
def _area_weights(X: torch.Tensor, faces: torch.Tensor):
    """Lumped vertex areas (a third of the incident faces') and the total area, in torch."""
    v = X[faces]
    area = 0.5 * torch.linalg.norm(torch.cross(v[:, 1] - v[:, 0], v[:, 2] - v[:, 0], dim=1),
                                   dim=1)
    w = torch.zeros(len(X), dtype=X.dtype).index_add_(0, faces.reshape(-1),
                                                      (area / 3).repeat_interleave(3))
    return w, area.sum()


class PointNet(torch.nn.Module):
    """Per-vertex MLP on the centred, √A-normalised coordinates, max- and area-weighted
    mean-pooled, then an MLP to the class logits (scale- and translation-invariant)."""

    def __init__(self, n_classes: int, width: int = 64):
        super().__init__()
        self.points = torch.nn.Sequential(
            torch.nn.Linear(3, width), torch.nn.ReLU(),
            torch.nn.Linear(width, 2 * width), torch.nn.ReLU())
        self.head = torch.nn.Sequential(
            torch.nn.Linear(4 * width, width), torch.nn.ReLU(),
            torch.nn.Linear(width, n_classes))

    def forward(self, X: torch.Tensor, faces: torch.Tensor) -> torch.Tensor:
        w, A = _area_weights(X, faces)
        c = (w[:, None] * X).sum(0) / A
        f = self.points(((X - c) / torch.sqrt(A)).float())
        pooled = torch.cat([f.max(0).values, (w.float()[:, None] * f).sum(0) / A.float()])
        return self.head(pooled)


class ShapeClassifier:
    """A trained :class:`PointNet` with its class names (see :func:`train_classifier`).

    ``default_confidence`` is the margin (in logits) the attack pushes fooled shapes to.

    Parameters
    ----------
    model : PointNet
        The trained network (put in evaluation mode).
    classes : sequence of str
        Class names, in the order of the network's outputs.
    train_accuracy : float
        Accuracy on the training shapes.
    """

    default_confidence = 0.5

    def __init__(self, model: PointNet, classes, train_accuracy: float):
        self.model = model.eval()
        self.classes = tuple(classes)
        self.train_accuracy = float(train_accuracy)

    def prepare(self, mesh: Mesh):
        """What :meth:`margin` needs of a mesh besides its positions: the faces."""
        return torch.tensor(np.asarray(mesh.faces, dtype=np.int64))

    def margin(self, faces: torch.Tensor, X: torch.Tensor, label: int) -> torch.Tensor:
        """Logit margin ``z_label − max_{j≠label} z_j`` at positions X (> 0: correct)."""
        z = self.model(X, faces)
        other = torch.cat([z[:label], z[label + 1:]]).max()
        return (z[label] - other).double()

    def predict(self, meshes) -> list[str]:
        """Class name of each mesh."""
        with torch.no_grad():
            return [self.classes[int(self.model(torch.tensor(m.vertices),
                                                self.prepare(m)).argmax())] for m in meshes]


def _labels(labels, classes, count: int) -> list[int]:
    labels = list(labels)
    if len(labels) != count:
        raise InputError(f"{len(labels)} labels for {count} shapes")
    unknown = sorted({str(c) for c in labels} - set(classes))
    if unknown:
        raise InputError(f"labels {unknown} are not among the model's classes {classes}")
    return [classes.index(str(c)) for c in labels]


def train_classifier(meshes, labels, *, epochs: int = 150, width: int = 64, lr: float = 3e-3,
                     batch: int = 8, seed: int = 0) -> ShapeClassifier:
    """Train a :class:`PointNet` shape classifier (cross-entropy, Adam, cosine schedule).

    Parameters
    ----------
    meshes : training shapes (any vertex counts and connectivities).
    labels : their class names (at least two distinct).
    epochs, width, lr, batch : training length, network width, learning rate, shapes per
        gradient step.
    seed : torch seed of the initialisation and of the shuffling.

    Returns
    -------
    :class:`ShapeClassifier` (its ``train_accuracy`` measured after training).

    Raises
    ------
    InputError : fewer than two classes, label count not the shape count, non-positive
        sizes.
    """
    meshes = [_check_mesh(m) for m in meshes]
    classes = tuple(sorted({str(c) for c in labels}))
    if len(classes) < 2:
        raise InputError(f"a classifier needs at least two classes, got {classes}")
    if min(epochs, width, batch) < 1 or not lr > 0:
        raise InputError("epochs, width, batch must be ≥ 1 and lr > 0")
    y = _labels(labels, classes, len(meshes))
    torch.manual_seed(seed)
    model = PointNet(len(classes), width)
    data = [(torch.tensor(m.vertices), torch.tensor(np.asarray(m.faces, np.int64)))
            for m in meshes]
    target = torch.as_tensor(y)
    opt = torch.optim.Adam(model.parameters(), lr=lr)
    sched = torch.optim.lr_scheduler.CosineAnnealingLR(opt, epochs, eta_min=lr * 1e-2)
    gen = torch.Generator().manual_seed(seed)
    for _ in range(epochs):
        for idx in torch.randperm(len(data), generator=gen).split(batch):
            logits = torch.stack([model(*data[i]) for i in idx])
            loss = torch.nn.functional.cross_entropy(logits, target[idx])
            opt.zero_grad()
            loss.backward()
            opt.step()
        sched.step()
    with torch.no_grad():
        pred = torch.stack([model(*d).argmax() for d in data])
    return ShapeClassifier(model, classes, float((pred == target).double().mean()))


class ShapeDNARetrieval:
    """Nearest-neighbour classification by ShapeDNA distance to a labelled gallery
    (:func:`specgeo.retrieval.shapedna.compute`: area-normalised, optionally reweighted
    eigenvalues, Euclidean distance).  Queries must not be gallery members.

    ``default_confidence`` is the relative margin the attack pushes fooled shapes to.

    Parameters
    ----------
    gallery : sequence of Mesh
        The labelled shapes.
    labels : sequence of str
        Their classes (at least two distinct).
    k : int
        Number of eigenvalues of the ShapeDNA.
    reweight : bool
        Reweight the eigenvalues by 1/i as :func:`specgeo.retrieval.shapedna.compute` does.
    mass : str
        Mass kind of the eigenproblems.
    """

    default_confidence = 0.05

    def __init__(self, gallery, labels, *, k: int = 50, reweight: bool = True,
                 mass: str = "fem"):
        gallery = [_check_mesh(m) for m in gallery]
        self.classes = tuple(sorted({str(c) for c in labels}))
        if len(self.classes) < 2:
            raise InputError(f"a retrieval gallery needs at least two classes, got {self.classes}")
        self.gallery_labels = np.array(_labels(labels, self.classes, len(gallery)))
        self.k, self.reweight, self.mass = int(k), bool(reweight), mass
        self.descriptors = torch.as_tensor(np.array(
            [dna.compute(m, self.k, reweight=self.reweight, mass=mass) for m in gallery]))

    def prepare(self, mesh: Mesh):
        """The mesh's differentiable eigenproblem, zero-mode count and faces."""
        return (SpectralProblem(mesh, mass=self.mass), mesh.n_components,
                torch.tensor(np.asarray(mesh.faces, dtype=np.int64)))

    def descriptor(self, prepared, X: torch.Tensor) -> torch.Tensor:
        """ShapeDNA of positions X as a differentiable tensor (equal to
        :func:`specgeo.retrieval.shapedna.compute` of the mesh)."""
        problem, n_zero, faces = prepared
        lam = problem.eigenvalues(X, n_zero + self.k)[n_zero:]
        d = lam * _area_weights(X, faces)[1]
        return d / torch.arange(1, self.k + 1, dtype=d.dtype) if self.reweight else d

    def margin(self, prepared, X: torch.Tensor, label: int) -> torch.Tensor:
        """Relative margin ``(d_other − d_same)/(d_other + d_same)`` of the nearest gallery
        shapes of another class and of ``label`` (> 0: retrieved correctly)."""
        dist = torch.linalg.norm(self.descriptors - self.descriptor(prepared, X), dim=1)
        same = self.gallery_labels == label
        d_same, d_other = dist[same].min(), dist[~same].min()
        return (d_other - d_same) / (d_other + d_same)

    def predict(self, meshes) -> list[str]:
        """Class of the nearest gallery shape of each mesh."""
        out = []
        with torch.no_grad():
            for m in meshes:
                d = self.descriptor(self.prepare(m), torch.tensor(m.vertices))
                dist = torch.linalg.norm(self.descriptors - d, dim=1)
                out.append(self.classes[int(self.gallery_labels[int(dist.argmin())])])
        return out


# ------------------------------------------------------------------ the attack
@dataclass(frozen=True)
class UniversalAttack:
    """A universal spectral perturbation and how well it fools the training shapes.

    Attributes
    ----------
    alpha : (k, 3) coefficients, ``‖α‖_F ≤ epsilon``.
    k, epsilon : eigenfunctions used and the budget (relative RMS displacement).
    success_rate : fraction of the correctly classified training shapes that α fools.
    correct : (N,) bool, training shapes classified correctly before the attack.
    fooled : (N,) bool, correct shapes misclassified after it.
    history : success rate on the training shapes after each step.
    seconds : wall time of the optimisation.
    """

    alpha: np.ndarray
    k: int
    epsilon: float
    success_rate: float
    correct: np.ndarray
    fooled: np.ndarray
    history: tuple
    seconds: float


def _prepared(model, meshes, labels, k, bases):
    meshes = [_check_mesh(m) for m in meshes]
    if not meshes:
        raise InputError("no shape given")
    y = _labels(labels, model.classes, len(meshes))
    if bases is None:
        bases = [perturbation_basis(m, k) for m in meshes]
    if len(bases) != len(meshes):
        raise InputError(f"{len(bases)} bases for {len(meshes)} shapes")
    out = []
    for m, b, label in zip(meshes, bases, y):
        b = np.asarray(b, dtype=np.float64)
        if b.shape != (m.n_vertices, k):
            raise InputError(f"a basis must be ({m.n_vertices}, {k}), got {b.shape}")
        out.append((model.prepare(m), torch.tensor(m.vertices), torch.as_tensor(b), label))
    return out


def _margins(model, shapes, alpha: torch.Tensor) -> torch.Tensor:
    return torch.stack([model.margin(ctx, X + b @ alpha, y) for ctx, X, b, y in shapes])


def _success(model, shapes, alpha, correct) -> tuple[float, np.ndarray]:
    with torch.no_grad():
        m = _margins(model, shapes, torch.as_tensor(np.asarray(alpha, np.float64))).numpy()
    fooled = correct & (m < 0)
    return float(fooled.sum() / max(correct.sum(), 1)), fooled


def _correct(model, shapes) -> np.ndarray:
    with torch.no_grad():
        return _margins(model, shapes, torch.zeros(shapes[0][2].shape[1], 3,
                                                   dtype=torch.float64)).numpy() > 0


def universal_attack(model, meshes, labels, *, k: int = 20, epsilon: float = 0.05,
                     steps: int = 100, lr: float | None = None,
                     confidence: float | None = None, seed: int = 0,
                     bases=None) -> UniversalAttack:
    """One spectral perturbation α that misclassifies as many training shapes as possible.

    Projected Adam on ``(1/|S|) Σ_s max(m_s(X_s + A_s Φ_s α), −κ)`` subject to
    ``‖α‖_F ≤ ε`` (module docstring); the iterate with the highest training success rate
    (then the lowest loss) is returned.

    Parameters
    ----------
    model : a :class:`ShapeClassifier` or a :class:`ShapeDNARetrieval`.
    meshes, labels : training shapes and their true class names.
    k : eigenfunctions of the perturbation.
    epsilon : budget, the RMS displacement relative to √area (0 returns α = 0).
    steps : Adam steps.
    lr : Adam step size (default ε/20).
    confidence : κ, the margin past the decision boundary beyond which a fooled shape stops
        pulling (default ``model.default_confidence``).
    seed : start point, a random α of norm ε/10.
    bases : precomputed :func:`perturbation_basis` of each mesh (reused across budgets).

    Returns
    -------
    :class:`UniversalAttack`.

    Raises
    ------
    InputError : bad k, ε, steps, labels or bases; no training shape classified correctly.
    """
    _check_budget(k, epsilon)
    if steps < 0:
        raise InputError(f"steps must be ≥ 0, got {steps}")
    kappa = float(model.default_confidence if confidence is None else confidence)
    t0 = time.perf_counter()
    shapes = _prepared(model, meshes, labels, k, bases)
    correct = _correct(model, shapes)
    if not correct.any():
        raise InputError("no training shape is classified correctly: nothing to attack")
    attacked = [s for s, c in zip(shapes, correct) if c]
    alpha = torch.tensor(random_coefficients(k, 0.1 * epsilon, seed=seed), requires_grad=True)
    opt = torch.optim.Adam([alpha], lr=epsilon / 20 if lr is None else lr)
    best, best_key, history = alpha.detach().clone(), (-1.0, np.inf), []
    for step in range(steps + 1 if epsilon > 0 else 0):
        m = _margins(model, attacked, alpha)
        loss = torch.clamp(m, min=-kappa).mean()
        rate, value = float((m.detach() < 0).double().mean()), float(loss.detach())
        if step:
            history.append(rate)
        if (rate, -value) > (best_key[0], -best_key[1]):
            best, best_key = alpha.detach().clone(), (rate, value)
        if step == steps:
            break
        opt.zero_grad()
        loss.backward()
        opt.step()
        with torch.no_grad():
            norm = torch.linalg.norm(alpha)
            if norm > epsilon:
                alpha.mul_(epsilon / norm)
    a = best.numpy() if epsilon > 0 else np.zeros((k, 3))
    rate, fooled = _success(model, shapes, a, correct)
    return UniversalAttack(a, int(k), float(epsilon), rate, correct, fooled, tuple(history),
                           time.perf_counter() - t0)


def attack_success(model, meshes, labels, alpha, *, bases=None) -> float:
    """Fraction of the correctly classified ``meshes`` that the coefficients ``alpha``
    (k, 3) misclassify (transfer of a universal attack to other shapes).

    Parameters
    ----------
    model : ShapeClassifier or ShapeDNARetrieval
        The model attacked.
    meshes : sequence of Mesh
        The shapes, each perturbed by ``perturb(mesh, alpha)``.
    labels : sequence of str
        Their true classes.
    alpha : (k, 3) array
        The universal coefficients (e.g. ``UniversalAttack.alpha``).
    bases : sequence of (n_i, k) arrays, optional
        Precomputed :func:`perturbation_basis` of each mesh.

    Raises
    ------
    InputError : bad α, labels or bases; no shape classified correctly.
    """
    a = _check_alpha(alpha)
    shapes = _prepared(model, meshes, labels, len(a), bases)
    correct = _correct(model, shapes)
    if not correct.any():
        raise InputError("no shape is classified correctly: success rate undefined")
    return _success(model, shapes, a, correct)[0]


def random_success(model, meshes, labels, *, k: int, epsilon: float, trials: int = 10,
                   seed: int = 0, bases=None) -> np.ndarray:
    """Success rates of ``trials`` random universal perturbations ``‖α‖_F = ε``
    (:func:`random_coefficients`, seeds ``seed … seed + trials − 1``): the baseline an
    attack of the same size must beat.

    Parameters
    ----------
    model, meshes, labels, bases
        As in :func:`attack_success`.
    k : int
        Number of eigenfunctions of the perturbations.
    epsilon : float
        Their size ``‖α‖_F``.
    trials : int
        Number of random perturbations.
    seed : int
        Seed of the first one.

    Returns
    -------
    (trials,) float array of success rates.

    Raises
    ------
    InputError : bad k, ε, trials, labels or bases; no shape classified correctly.
    """
    _check_budget(k, epsilon)
    if trials < 1:
        raise InputError(f"trials must be ≥ 1, got {trials}")
    shapes = _prepared(model, meshes, labels, k, bases)
    correct = _correct(model, shapes)
    if not correct.any():
        raise InputError("no shape is classified correctly: success rate undefined")
    return np.array([_success(model, shapes, random_coefficients(k, epsilon, seed=seed + t),
                              correct)[0] for t in range(trials)])


@dataclass(frozen=True)
class AttackCurve:
    """Success rate versus budget: for each ε, the universal attack on the training
    shapes, its transfer to held-out shapes and the mean of random perturbations of the
    same size on both.

    Attributes
    ----------
    epsilons : (E,) budgets (relative RMS displacement).
    train, test : (E,) success rates of the attack on the training / held-out shapes.
    random_train, random_test : (E,) mean success of random α with ``‖α‖_F = ε``.
    alphas : (E, k, 3) the attacks.
    seconds : (E,) optimisation times.
    """

    epsilons: np.ndarray
    train: np.ndarray
    test: np.ndarray
    random_train: np.ndarray
    random_test: np.ndarray
    alphas: np.ndarray
    seconds: np.ndarray


def success_curve(model, train, train_labels, test, test_labels, epsilons, *, k: int = 20,
                  steps: int = 100, trials: int = 10, seed: int = 0) -> AttackCurve:
    """:func:`universal_attack` at each budget, evaluated on held-out shapes and against
    :func:`random_success` (the bases are computed once).

    Parameters
    ----------
    model : ShapeClassifier or ShapeDNARetrieval
        The model attacked.
    train, train_labels : sequence of Mesh, sequence of str
        The shapes the attack is optimised on, and their classes.
    test, test_labels : sequence of Mesh, sequence of str
        Held-out shapes (transfer), and their classes.
    epsilons : sequence of float
        The budgets ``‖α‖_F ≤ ε``.
    k, steps : int
        Eigenfunctions and optimisation steps of :func:`universal_attack`.
    trials, seed : int
        Random perturbations per budget and the first seed (:func:`random_success`).

    Returns
    -------
    AttackCurve

    Raises
    ------
    InputError : as :func:`universal_attack`.
    """
    train, test = list(train), list(test)
    tb = [perturbation_basis(m, k) for m in train]
    hb = [perturbation_basis(m, k) for m in test]
    rows = []
    for eps in epsilons:
        att = universal_attack(model, train, train_labels, k=k, epsilon=float(eps),
                               steps=steps, seed=seed, bases=tb)
        rows.append((att.success_rate,
                     attack_success(model, test, test_labels, att.alpha, bases=hb),
                     random_success(model, train, train_labels, k=k, epsilon=float(eps),
                                    trials=trials, seed=seed, bases=tb).mean(),
                     random_success(model, test, test_labels, k=k, epsilon=float(eps),
                                    trials=trials, seed=seed, bases=hb).mean(),
                     att.alpha, att.seconds))
    cols = list(zip(*rows))
    return AttackCurve(np.asarray(epsilons, float), *(np.array(c) for c in cols[:4]),
                       np.array(cols[4]), np.array(cols[5]))


__all__ = ["perturbation_basis", "perturb", "relative_displacement", "random_coefficients",
           "PointNet", "ShapeClassifier", "train_classifier", "ShapeDNARetrieval",
           "UniversalAttack", "universal_attack", "attack_success", "random_success",
           "AttackCurve", "success_curve"]
