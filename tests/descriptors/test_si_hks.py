import numpy as np
import pytest

from specgeo.datasets import rectangle
from specgeo.descriptors import hks, si_hks
from specgeo.descriptors.si_hks import DEFAULT_TAU
from specgeo.mesh import Mesh
from specgeo.operators import cotan_laplacian
from specgeo.spectrum import eigenbasis


def _basis(mesh, s=1.0, k=40):
    return eigenbasis(cotan_laplacian(Mesh(s * mesh.vertices, mesh.faces)), k, method="dense")


def _dlog_hks(basis):
    return np.diff(np.log(hks(basis, 2.0**DEFAULT_TAU, exclude_constant=False)), axis=1)


@pytest.mark.parametrize("s", [2.0, 4.0, 0.5**0.5])
def test_scale_invariance_for_whole_sample_shifts(bumpy_sphere, s):
    # s·M shifts log HKS by 2 log₂ s octaves = m samples (m = 32, 64, −16) plus a constant
    # that the τ-difference removes.  Linear and circular shifts then differ only in the m
    # samples that wrap around, which are samples of the outer m of either signal, so
    # | |DFT x| − |DFT y| | ≤ |DFT(x − y)| ≤ ‖x − y‖₁ ≤ m (ε₁ + ε₂), ε the largest
    # |Δ log HKS| in the outer m samples (the "boundary effect"); plus rounding.
    b1, b2 = _basis(bumpy_sphere), _basis(bumpy_sphere, s)
    m = int(round(abs(2 * np.log2(s)) * 16))
    eps = sum(np.abs(np.concatenate([d[:, :m], d[:, -m:]], axis=1)).max()
              for d in (_dlog_hks(b1), _dlog_hks(b2)))
    d1, d2 = si_hks(b1), si_hks(b2)
    err = np.abs(d2 - d1).max()
    assert err <= m * eps + 1e-9 * np.abs(d1).max()
    assert err <= 1e-5 * np.abs(d1).max()  # measured ≈ 3e-7 relative
    # the plain HKS at the same times is far from invariant (≈ 1 − s⁻²)
    t = 2.0 ** DEFAULT_TAU[::40]
    assert np.abs(hks(b2, t) - hks(b1, t)).max() > 0.3 * np.abs(hks(b1, t)).max()


def test_scale_invariance_for_a_fractional_shift(bumpy_sphere):
    # s = 1.5 shifts by 18.7 samples: not a whole sample, but Δ log HKS varies on the scale
    # of octaves (16 samples), so it is well resolved and the DFT shift theorem still
    # holds to aliasing level — measured 2e-7 relative; 1e-5 bounds it
    d1, d2 = si_hks(_basis(bumpy_sphere)), si_hks(_basis(bumpy_sphere, 1.5))
    assert np.abs(d2 - d1).max() <= 1e-5 * np.abs(d1).max()


def test_is_the_dft_magnitude_of_the_log_derivative(bumpy_sphere):
    # direct definition with an explicit DFT sum (no FFT) on a short grid
    b = _basis(bumpy_sphere, k=20)
    tau = np.arange(-6.0, 4.0, 0.25)
    d = np.diff(np.log(hks(b, 2.0**tau, exclude_constant=False)), axis=1)
    j = np.arange(d.shape[1])
    dft = np.stack([np.abs(d @ np.exp(-2j * np.pi * f * j / len(j))) for f in range(4)], 1)
    np.testing.assert_allclose(si_hks(b, log_t=tau, n_freq=4), dft, rtol=1e-10, atol=1e-12)


def test_rejects_bad_input(bumpy_sphere):
    b = _basis(bumpy_sphere, k=10)
    for kw in (dict(alpha=1.0), dict(log_t=[0.0, 1.0, 3.0]), dict(log_t=[0.0, 1.0]),
               dict(n_freq=0), dict(log_t=np.arange(10.0), n_freq=6)):
        with pytest.raises(ValueError):
            si_hks(b, **kw)
    dirichlet = eigenbasis(cotan_laplacian(rectangle(1.0, 1.0, 8), boundary="dirichlet"), 10,
                           method="dense")
    with pytest.raises(ValueError, match="vanishes"):
        si_hks(dirichlet)  # no constant mode: the HKS underflows to 0 at large t
