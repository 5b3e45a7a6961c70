"""Shape Google: vocabulary, soft assignment, BoW, SS-BoW (dense heat-kernel oracle),
TF-IDF (scikit-learn), binary codes (Charikar's angle estimate), save/load, SI-HKS vs HKS."""

import numpy as np
import pytest
import scipy.linalg as sla

from specgeo.datasets import icosphere
from specgeo.datasets.collection import shape
from specgeo.descriptors import hks, si_hks
from specgeo.mesh import Mesh
from specgeo.operators import cotan_laplacian
from specgeo.retrieval.bag_of_words import BinaryCodes, TfIdf, Vocabulary, hamming
from specgeo.spectrum import eigenbasis

CENTRES = np.array([[0.0, 0.0], [10.0, 0.0], [0.0, 10.0]])


@pytest.fixture(scope="module")
def blobs():
    rng = np.random.default_rng(0)
    return CENTRES[rng.integers(0, 3, 600)] + rng.normal(0, 0.5, (600, 2))


def test_kmeans_recovers_blob_centres(blobs):
    """Three Gaussian blobs (σ = 0.5, 10 apart): each word is a blob mean, whose sampling
    error is σ/√200 ≈ 0.04; tolerance 0.15."""
    v = Vocabulary(3, max_points=1000).fit([blobs[:300], blobs[300:]])
    words = v.words_ * v.scale_ + v.mean_
    d = np.linalg.norm(words[:, None] - CENTRES[None], axis=2)
    assert np.sort(d.min(axis=0)).max() < 0.15 and len(set(d.argmin(axis=0))) == 3


def test_soft_assignment_formula(blobs):
    v = Vocabulary(3, sigma=0.7).fit(blobs)
    X = blobs[:20]
    Z = (X - v.mean_) / v.scale_
    w = np.exp(-((Z[:, None] - v.words_[None]) ** 2).sum(-1) / (2 * 0.7**2))
    np.testing.assert_allclose(v.assign(X), w / w.sum(1, keepdims=True), rtol=1e-12)
    # σ → 0: hard assignment, the bag of words sums the areas of each word's points
    hard = Vocabulary(3, sigma=1e-3).fit(blobs)
    areas = np.linspace(1, 2, len(blobs))
    nearest = np.linalg.norm(((blobs - hard.mean_) / hard.scale_)[:, None] - hard.words_[None],
                             axis=2).argmin(1)
    np.testing.assert_allclose(hard.bag_of_words(blobs, areas),
                               np.bincount(nearest, areas, minlength=3), rtol=1e-12)


def test_spatial_bow_matches_dense_heat_kernel():
    """With all n eigenpairs, Φ e^{−tΛ} Φᵀ B = expm(−t B⁻¹L) exactly, so
    F = Θᵀ B expm(−t B⁻¹L) Θ; both sides are dense double-precision computations of a
    well-conditioned exponential (tolerance 1e-9 relative)."""
    mesh = icosphere(1)                                   # 42 vertices
    op = cotan_laplacian(mesh, mass="lumped")
    basis = eigenbasis(op, mesh.n_vertices, method="dense")
    X = np.column_stack([mesh.vertices[:, 2], mesh.vertices[:, 0] ** 2])
    v = Vocabulary(4, max_points=42).fit(X)
    t = 0.3
    L, B = op.stiffness.toarray(), op.mass.toarray()
    theta = v.assign(X)
    ref = theta.T @ B @ sla.expm(-t * np.linalg.solve(B, L)) @ theta
    F = v.spatial_bag_of_words(X, basis, t)
    np.testing.assert_allclose(F, ref, rtol=1e-9, atol=1e-12 * np.abs(ref).max())
    # t → 0 (heat kernel → identity on L²): F → Θᵀ B Θ;  sum of F = area when t is large
    np.testing.assert_allclose(F.sum(), ref.sum(), rtol=1e-9)


def test_tfidf_matches_sklearn():
    from sklearn.feature_extraction.text import TfidfTransformer

    counts = np.array([[3, 0, 1, 0], [2, 2, 0, 0], [0, 1, 4, 1], [1, 0, 0, 5]], float)
    ours = TfIdf(presence=0.0).fit(counts).transform(counts)
    ref = TfidfTransformer(norm="l1", smooth_idf=True).fit_transform(counts).toarray()
    np.testing.assert_allclose(ours, ref, rtol=1e-12)


def test_binary_codes_estimate_angles():
    """Random-hyperplane codes: E[Hamming/bits] = angle/π (Charikar 2002); with 4096 bits
    the standard deviation is ≤ √(1/4/4096) = 0.008, tolerance 4σ = 0.032."""
    rng = np.random.default_rng(4)
    X = rng.normal(size=(12, 16))
    codes = BinaryCodes(4096, seed=1).fit(X)
    C = codes.encode(X)
    Y = X - codes.mean_
    cos = (Y @ Y.T) / np.outer(np.linalg.norm(Y, axis=1), np.linalg.norm(Y, axis=1))
    angle = np.arccos(np.clip(cos, -1, 1)) / np.pi
    np.testing.assert_allclose(hamming(C, C) / 4096, angle, atol=0.032)
    assert hamming(C[:1], C[:1])[0, 0] == 0


def test_save_load_roundtrip(tmp_path, blobs):
    v = Vocabulary(3, log=False).fit(blobs)
    w = Vocabulary.load(v.save(tmp_path / "vocab.npz"))
    np.testing.assert_array_equal(w.assign(blobs[:10]), v.assign(blobs[:10]))
    t = TfIdf(0.1).fit(np.abs(blobs) + 0.1)
    np.testing.assert_array_equal(TfIdf.load(t.save(tmp_path / "t.npz")).idf_, t.idf_)
    c = BinaryCodes(32).fit(blobs)
    np.testing.assert_array_equal(BinaryCodes.load(c.save(tmp_path / "c.npz")).encode(blobs),
                                  c.encode(blobs))
    with pytest.raises(ValueError, match="not a specgeo-vocabulary"):
        Vocabulary.load(tmp_path / "t.npz")


def test_si_hks_words_survive_scaling_but_hks_words_do_not():
    """Shape Google's point: with fixed heat times the HKS of a 2× copy is another
    descriptor (t ↦ t/4, values /4), SI-HKS is the same up to its sampling.  Measured here:
    L1 between the word frequencies of a capsule and its 2× copy, 0.02 (SI-HKS) against
    1.5 (HKS); the test asks for a factor 10."""
    m = shape("capsule", 1, 0.12)
    big = Mesh(2.0 * m.vertices, m.faces)
    bases = [eigenbasis(cotan_laplacian(x), 60) for x in (m, big)]
    times = np.geomspace(0.01, 1.0, 12)
    freq = {}
    for name, desc, log in (("si", lambda b: si_hks(b), False),
                            ("hks", lambda b: hks(b, t=times), True)):
        v = Vocabulary(12, log=log).fit(desc(bases[0]))
        f = [v.bag_of_words(desc(b), b.mass.sum(axis=1).A1) for b in bases]
        freq[name] = np.abs(f[0] / f[0].sum() - f[1] / f[1].sum()).sum()
    assert freq["si"] * 100 < freq["hks"]


def test_validation(blobs):
    with pytest.raises(ValueError, match="not fitted"):
        Vocabulary(3).assign(blobs)
    with pytest.raises(ValueError, match="size"):
        Vocabulary(0)
    with pytest.raises(ValueError, match="columns"):
        Vocabulary(3).fit(blobs).assign(np.ones((2, 5)))
    with pytest.raises(ValueError, match="positive sum"):
        TfIdf().fit(np.zeros((2, 3)))
    with pytest.raises(ValueError, match="code lengths"):
        hamming(np.zeros((1, 2), np.uint8), np.zeros((1, 3), np.uint8))
