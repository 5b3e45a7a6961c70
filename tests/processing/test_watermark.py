"""Spectral watermarking: exact recovery, the embedding distortion given by Parseval, the
analytic bit-error rate under white noise, and survival of mild smoothing."""

import numpy as np
import pytest
from scipy.stats import norm

from specgeo.datasets import icosphere
from specgeo.processing import (bit_error_rate, detect_watermark, embed_watermark,
                                laplacian_smoothing)
from specgeo.processing.compression import combinatorial_basis

BITS = np.random.default_rng(5).integers(0, 2, 16)


@pytest.fixture(scope="module")
def marked():
    m = icosphere(3)
    basis = combinatorial_basis(m, 1 + 8 * 16)
    return m, basis, embed_watermark(m, BITS, key=11, strength=1e-3, basis=basis)


def test_exact_recovery_and_distortion(marked):
    m, basis, w = marked
    found = detect_watermark(m, w, 16, key=11, basis=basis)
    bits, q = found                                    # a named tuple
    assert found.bits is bits and found.correlation is q
    np.testing.assert_array_equal(bits, BITS)
    alpha = 1e-3 * np.linalg.norm(np.ptp(m.vertices, axis=0))
    r = 8                                                    # coefficients per bit
    # orthonormal basis: q_j = ±3rα exactly, and RMS displacement = α √(3 r n_bits / n)
    np.testing.assert_allclose(np.abs(q), 3 * r * alpha, rtol=1e-10)
    rms = np.sqrt(((w.vertices - m.vertices) ** 2).sum() / m.n_vertices)
    assert rms == pytest.approx(alpha * np.sqrt(3 * r * 16 / m.n_vertices), rel=1e-10)
    _, q_wrong = detect_watermark(m, w, 16, key=12, basis=basis)
    assert np.abs(q_wrong).mean() < 0.5 * 3 * r * alpha       # another key sees noise


def test_bit_error_rate_under_white_noise(marked):
    m, basis, w = marked
    alpha = 1e-3 * np.linalg.norm(np.ptp(m.vertices, axis=0))
    rng = np.random.default_rng(0)
    # q_j = ±3rα + N(0, 3r σ²): P(flip) = Φ(−α √(3r)/σ).  σ = α√24/5: Φ(−5) = 3e-7, so 400 bits
    # decode cleanly; σ = α√24: Φ(−1) = 0.159, the measured rate within 3.5 binomial deviations
    for sigma, p in ((alpha * np.sqrt(24) / 5, norm.cdf(-5)), (alpha * np.sqrt(24), norm.cdf(-1))):
        errors = [bit_error_rate(detect_watermark(
            m, w.vertices + sigma * rng.standard_normal(w.vertices.shape), 16, key=11,
            basis=basis)[0], BITS) for _ in range(25)]
        assert abs(np.mean(errors) - p) < 3.5 * np.sqrt(p * (1 - p) / 400) + 1e-12


def test_survives_mild_smoothing(marked):
    m, basis, w = marked
    # two umbrella steps (α = 0.5) damp the band [1, 129) of the 642-vertex sphere by < 30%;
    # measured: no bit error up to 3 iterations
    smooth = laplacian_smoothing(w, alpha=0.5, iterations=2)
    assert bit_error_rate(detect_watermark(m, smooth, 16, key=11, basis=basis)[0], BITS) == 0


def test_input_checks(marked):
    m, basis, _ = marked
    with pytest.raises(ValueError, match="0s and 1s"):
        embed_watermark(m, [0, 2, 1], basis=basis)
    with pytest.raises(ValueError, match="cannot carry"):
        embed_watermark(m, BITS, band=(1, 10), basis=basis)
    with pytest.raises(ValueError, match="positive"):
        embed_watermark(m, BITS, strength=0.0, basis=basis)
    with pytest.raises(ValueError, match="equal in length"):
        bit_error_rate([0, 1], [0, 1, 1])
    with pytest.raises(ValueError, match="rows"):
        detect_watermark(m, m.vertices[:10], 16, basis=basis)
