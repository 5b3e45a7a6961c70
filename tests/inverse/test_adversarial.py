"""Universal spectral adversarial attacks (Rampini et al. 2021) on tiny generated classes:
the perturbation lies in span(Φ_k) and has the RMS size ‖α‖_F, the canonical eigenfunction
signs do not depend on the solver, everything is scale-invariant, the attack beats random
perturbations of the same size (classifier and ShapeDNA retrieval), bad input is refused."""

import sys

import numpy as np
import pytest

from specgeo import Mesh, cotan_laplacian, eigenbasis
from specgeo.datasets.collection import shape
from specgeo.errors import InputError, MissingDependencyError
from specgeo.retrieval import shapedna

H = 0.2  # 40–250 vertices per shape


def test_missing_torch_is_a_missing_dependency_error(monkeypatch):
    import specgeo.inverse as inverse

    monkeypatch.delitem(sys.modules, "specgeo.inverse.adversarial", raising=False)
    monkeypatch.setitem(sys.modules, "torch", None)
    with pytest.raises(MissingDependencyError, match=r"specgeo\[torch\]"):
        inverse.universal_attack  # noqa: B018 (the attribute access imports the module)


torch = pytest.importorskip("torch")

from specgeo.inverse.adversarial import (  # noqa: E402 (after the torch skip)
    ShapeDNARetrieval,
    attack_success,
    perturb,
    perturbation_basis,
    random_coefficients,
    random_success,
    relative_displacement,
    success_curve,
    train_classifier,
    universal_attack,
)

CLASSES = ("capsule", "carrot", "strip")


def _shapes(poses, seed=1, classes=CLASSES):
    meshes = [shape(c, p, H, jitter=0.3, seed=seed) for c in classes for p in poses]
    return meshes, [c for c in classes for _ in poses]


@pytest.fixture(scope="module")
def trained():
    meshes, labels = _shapes(range(4))
    return train_classifier(meshes, labels, epochs=60, width=32, seed=0), meshes, labels


def test_perturbation_lies_in_the_eigenbasis_and_has_size_alpha():
    mesh = shape("capsule", 1, H)
    k = 8
    alpha = random_coefficients(k, 0.07, seed=3)
    moved = perturb(mesh, alpha)
    d = moved.vertices - mesh.vertices
    basis = eigenbasis(cotan_laplacian(mesh), k + 1)
    phi, B = basis.eigenvectors[:, 1:], basis.mass
    residual = d - phi @ (phi.T @ (B @ d))
    # measured 1e-13 relative: the solver's B-orthonormality (a wrong basis, e.g. the
    # eigenvectors without the area factor or from another mesh, gives O(1))
    assert np.abs(residual).max() < 1e-11 * np.abs(d).max()
    assert relative_displacement(mesh, moved) == pytest.approx(0.07, rel=1e-12)
    assert np.linalg.norm(alpha) == pytest.approx(0.07, rel=1e-14)
    # a mode outside the first k is orthogonal to the displacement
    extra = eigenbasis(cotan_laplacian(mesh), k + 2).eigenvectors[:, -1]
    assert abs(extra @ (B @ d[:, 0])) < 1e-10 * np.linalg.norm(d)


def test_canonical_signs_do_not_depend_on_vertex_order_or_position():
    mesh = shape("carrot", 2, H)
    perm = np.random.default_rng(0).permutation(mesh.n_vertices)
    inverse = np.argsort(perm)
    shuffled = Mesh(mesh.vertices[perm] + [5.0, -2.0, 1.0], inverse[mesh.faces])
    a = perturbation_basis(mesh, 10)
    b = perturbation_basis(shuffled, 10)[inverse]
    assert np.abs(a - b).max() < 1e-8 * np.abs(a).max()


def test_scaling_by_1e3_scales_the_displacement_and_keeps_the_success_rate(trained):
    clf, meshes, labels = trained
    big = [Mesh(1e3 * m.vertices, m.faces) for m in meshes]
    a, b = perturbation_basis(meshes[0], 6), perturbation_basis(big[0], 6)
    assert np.abs(b - 1e3 * a).max() < 1e-9 * np.abs(b).max()
    alpha = random_coefficients(6, 0.1, seed=1)
    assert relative_displacement(big[0], perturb(big[0], alpha, b)) == pytest.approx(0.1,
                                                                                     rel=1e-9)
    att = universal_attack(clf, meshes, labels, k=6, epsilon=0.2, steps=15)
    assert att.success_rate > 0
    assert attack_success(clf, big, labels, att.alpha) == att.success_rate
    assert clf.predict([perturb(m, att.alpha) for m in big]) == \
        clf.predict([perturb(m, att.alpha) for m in meshes])


def test_zero_budget_changes_nothing(trained):
    clf, meshes, labels = trained
    att = universal_attack(clf, meshes, labels, k=6, epsilon=0.0, steps=10)
    assert np.array_equal(att.alpha, np.zeros((6, 3)))
    assert att.success_rate == 0.0 and not att.fooled.any()
    assert np.array_equal(perturb(meshes[0], att.alpha).vertices, meshes[0].vertices)


def test_attack_respects_the_budget_and_beats_random_perturbations(trained):
    clf, meshes, labels = trained
    assert clf.train_accuracy == 1.0
    eps, k = 0.2, 8
    att = universal_attack(clf, meshes, labels, k=k, epsilon=eps, steps=40)
    assert np.linalg.norm(att.alpha) <= eps * (1 + 1e-12)
    for m in meshes:
        assert relative_displacement(m, perturb(m, att.alpha)) <= eps * (1 + 1e-9)
    rnd = random_success(clf, meshes, labels, k=k, epsilon=eps, trials=10)
    assert att.success_rate >= 0.5
    assert att.success_rate > rnd.max()
    assert att.fooled.sum() == round(att.success_rate * att.correct.sum())
    assert att.history and max(att.history) == att.success_rate


def test_success_curve_grows_with_the_budget(trained):
    clf, meshes, labels = trained
    held, held_labels = _shapes(range(4, 6), seed=2)
    curve = success_curve(clf, meshes, labels, held, held_labels, [0.0, 0.2], k=8, steps=30,
                          trials=3)
    assert curve.train[0] == 0.0 and curve.random_train[0] == 0.0 and curve.test[0] == 0.0
    assert curve.train[1] > curve.random_train[1]
    assert curve.alphas.shape == (2, 8, 3)


def test_shapedna_descriptor_and_attack():
    tubes = ("capsule", "spindle", "dumbbell")  # close under ShapeDNA: attackable in 12 steps
    gallery, yg = _shapes(range(2), classes=tubes)
    queries, yq = _shapes(range(2, 4), classes=tubes)
    dna = ShapeDNARetrieval(gallery, yg, k=12)
    m = queries[0]
    d = dna.descriptor(dna.prepare(m), torch.tensor(m.vertices)).detach().numpy()
    ref = shapedna.compute(m, 12, reweight=True)
    assert np.abs(d - ref).max() < 1e-9 * np.abs(ref).max()
    assert dna.predict(queries) == list(yq)
    att = universal_attack(dna, queries, yq, k=8, epsilon=0.12, steps=12)
    rnd = random_success(dna, queries, yq, k=8, epsilon=0.12, trials=10)
    assert att.success_rate > rnd.max()
    assert np.linalg.norm(att.alpha) <= 0.12 * (1 + 1e-12)


def test_bad_input_raises_specgeo_errors(trained):
    clf, meshes, labels = trained
    m = meshes[0]
    with pytest.raises(InputError, match="k must be"):
        perturbation_basis(m, 0)
    with pytest.raises(InputError, match="k must be"):
        perturbation_basis(m, m.n_vertices)
    with pytest.raises(InputError, match="Mesh"):
        perturbation_basis(m.vertices, 4)
    with pytest.raises(InputError, match=r"\(k, 3\)"):
        perturb(m, np.zeros((4, 2)))
    with pytest.raises(InputError, match="finite"):
        perturb(m, np.full((4, 3), np.nan))
    with pytest.raises(InputError, match="basis must be"):
        perturb(m, np.zeros((4, 3)), basis=np.zeros((m.n_vertices, 5)))
    with pytest.raises(InputError, match="epsilon"):
        universal_attack(clf, meshes, labels, k=4, epsilon=-0.1)
    with pytest.raises(InputError, match="epsilon"):
        random_coefficients(4, np.inf)
    with pytest.raises(InputError, match="not among"):
        universal_attack(clf, meshes, ["torus"] * len(meshes), k=4, epsilon=0.1)
    with pytest.raises(InputError, match="labels for"):
        attack_success(clf, meshes, labels[:-1], np.zeros((4, 3)))
    with pytest.raises(InputError, match="bases for"):
        universal_attack(clf, meshes, labels, k=4, epsilon=0.1, bases=[np.zeros((3, 4))])
    with pytest.raises(InputError, match="two classes"):
        train_classifier(meshes[:2], labels[:2])
    with pytest.raises(InputError, match="vertex counts"):
        relative_displacement(meshes[0], meshes[-1])
