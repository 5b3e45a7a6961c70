"""The Padé–Chebyshev rational heat evaluator (references §4; [Patanè], table 2).

``exp(−x) ≈ r(x) = α₀ + Σ_{i=1}^r α_i/(x − θ_i)`` is the (near-)best uniform type (r, r)
approximation on ``[0, ∞)`` (Cody, Meinardus & Varga 1969), computed by the
Carathéodory–Fejér method of Trefethen, Weideman & Schmelzer ("Talbot quadratures and
rational approximations", BIT 46, 2006, fig. 4.1).  Its error is
``E_r ≈ 2·9.28903^{−r−½}`` (Halphen's constant): E_4 = 8.65e−5, E_7 = 1.09e−7,
E_10 = 1.36e−10.  ``α₀ = r(∞) = 1 − r(0)`` (the errors at both ends balance) is ±E_r.  The
poles avoid ``[0, ∞)``: conjugate pairs on a curve opening towards ``+Re`` (for r = 7 from
−2.42 ± 2.39i to 2.58 ± 7.48i) plus, for odd r, one negative real pole (−2.94 for r = 7).

``L̃ = B⁻¹L`` is self-adjoint in the B inner product with spectrum in ``[0, ∞)``, so with
``(tL̃ − θ)⁻¹ = (tL − θB)⁻¹B``

    exp(−tL̃) f ≈ α₀ f + Σ_i g_i,    (tL − θ_i B) g_i = α_i B f,

and ``‖exp(−tL̃) f − r(tL̃) f‖_B ≤ E_r ‖f‖_B`` for every t ≥ 0: no step size, no dependence
on ``‖tL̃‖``.  Since L, B and f are real, the pole θ̄ with residue ᾱ gives ``conj(g)``, so
only the poles with Im θ > 0 are solved, each contributing ``2·Re g`` (one complex sparse
LU, SuperLU); a real pole θ < 0 gives the SPD system ``tL + |θ|B`` (Cholesky), contributing
``g``.  The evaluation runs on the free vertices (``op.restricted()``) and returns zeros on
constrained (Dirichlet) vertices.
"""

from __future__ import annotations

import functools
import math
import numbers
from collections.abc import Callable

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from ..errors import ConvergenceError, OperatorError
from ..linalg import factorize, single_blas_thread
from ..operators.base import Operator

#: the degrees r for which the CF coefficients are accurate in double precision
CF_DEGREES = range(1, 15)

# TWS 2006, fig. 4.1: Chebyshev coefficients kept, FFT points, scale of the map x ↦ t
_K, _NF, _SCALE = 75, 1024, 9.0


def _check_degree(r) -> int:
    if isinstance(r, bool) or not isinstance(r, numbers.Integral) or r not in CF_DEGREES:
        raise ValueError(f"the rational degree r must be an integer in [{CF_DEGREES.start}, "
                         f"{CF_DEGREES.stop - 1}], got {r!r}")
    return int(r)


@functools.cache
def _cf(r: int):
    # exp(−x) on [0, ∞) transplanted to t ∈ [−1, 1] by x = 9(1 − t)/(1 + t), sampled at
    # t = Re w on the roots of unity w (Chebyshev points twice over); F(−1) = e^{−∞} = 0
    w = np.exp(2j * np.pi * np.arange(_NF) / _NF)
    t = w.real
    with np.errstate(divide="ignore"):
        F = np.exp(_SCALE * (t - 1) / (t + 1))
    c = np.fft.fft(F).real / _NF                # F = c₀ + Σ_k c_k (w^k + w^{−k})
    f = np.polyval(c[_K::-1], w)               # its analytic part Σ_{k≤K} c_k w^k
    U, S, Vh = np.linalg.svd(sla.hankel(c[1:_K + 1]))
    s, u, v = S[r], U[::-1, r], Vh[r]          # σ_{r+1} ≈ E_r/2 and its singular vectors
    pad = np.zeros(_NF - _K)
    blaschke = np.fft.fft(np.r_[u, pad]) / np.fft.fft(np.r_[v, pad])
    rt = f - s * w**_K * blaschke              # the extended function r̃ on the circle
    roots = np.roots(v)
    q = roots[np.abs(roots) > 1]               # the r poles of r̃ outside the unit disk
    if len(q) != r:
        raise ConvergenceError(f"CF: {len(q)} poles outside the unit disk, expected {r}")
    num = (np.fft.fft(rt * np.polyval(np.poly(q), w)) / _NF).real[r::-1]  # numerator of r̃
    dq = q[:, None] - q[None, :]
    np.fill_diagonal(dq, 1.0)
    res_w = np.polyval(num, q) / dq.prod(axis=1)  # residues of r̃ at q
    z = _SCALE * ((q - 1) / (q + 1)) ** 2      # poles of the approximant of e^z on (−∞, 0]
    res_z = 4 * res_w * z / (q**2 - 1)         # residues there (times dz/dw)
    theta, alpha = -z, -res_z                  # e^{−x} = e^{z} at z = −x

    # enforce the exact conjugate symmetry of a real rational function
    real = np.abs(theta.imag) <= 1e-8 * np.abs(theta)
    up = ~real & (theta.imag > 0)
    if up.sum() != r // 2 or real.sum() != r % 2 or np.any(theta[real].real >= 0):
        raise ConvergenceError("CF: the poles are not conjugate pairs plus one negative real")
    order = np.argsort(theta[up].real)
    th_up, al_up = theta[up][order], alpha[up][order]
    theta = np.r_[np.column_stack([th_up, th_up.conj()]).ravel(), theta[real].real]
    alpha = np.r_[np.column_stack([al_up, al_up.conj()]).ravel(), alpha[real].real]
    # the constant balances the errors at x = 0 and x = ∞: 1 − r(0) = α₀ = r(∞)
    alpha0 = float(0.5 * (1 + np.sum(alpha / theta).real))
    for a in (alpha, theta):
        a.setflags(write=False)
    return alpha0, alpha, theta


def cf_exp_coefficients(r: int) -> tuple[float, np.ndarray, np.ndarray]:
    """``(α₀, α, θ)`` with ``exp(−x) ≈ α₀ + Σ_i α_i/(x − θ_i)`` uniformly on ``[0, ∞)``.

    The Carathéodory–Fejér approximation (Trefethen, Weideman & Schmelzer 2006) of type
    (r, r), 1 ≤ r ≤ 14, with error within 2 % of the best one for r ≤ 12 (rounding
    dominates beyond: 1.9e−13 at r = 13, 3e−14 at r = 14).  ``α`` and ``θ`` are complex
    (r,) read-only arrays ordered as conjugate pairs ``θ₁, θ̄₁, θ₂, θ̄₂, …`` followed, for
    odd r, by the real pole θ < 0.  Cached per r.
    """
    return _cf(_check_degree(r))


def _check_time(t) -> float:
    if not isinstance(t, numbers.Real) or not math.isfinite(t) or t < 0:
        raise ValueError(f"the diffusion time t must be a finite real number ≥ 0, got {t!r}")
    return float(t)


def _conjugate_half(alpha, theta):
    """One pole of each conjugate pair (weight 2) and the real poles (weight 1)."""
    alpha = np.asarray(alpha, dtype=np.complex128).ravel()
    theta = np.asarray(theta, dtype=np.complex128).ravel()
    if alpha.shape != theta.shape or not np.all(np.isfinite(alpha) & np.isfinite(theta)):
        raise ValueError("α and θ must be finite arrays of equal length")
    up, lo, re = theta.imag > 0, theta.imag < 0, theta.imag == 0
    iu, il = np.argsort(theta[up]), np.argsort(theta[lo].conj())
    if not (np.array_equal(theta[up][iu], theta[lo].conj()[il])
            and np.array_equal(alpha[up][iu], alpha[lo].conj()[il])
            and np.all(alpha[re].imag == 0)):
        raise ValueError("the poles and residues must come in exact conjugate pairs (plus real "
                         "ones with real residues) for the result to be real")
    if np.any(theta[re].real >= 0):
        raise ValueError("a real pole θ ≥ 0 lies on the spectrum [0, ∞) of tL̃")
    weight = np.r_[np.full(up.sum(), 2.0), np.ones(re.sum())]
    return weight, np.r_[alpha[up], alpha[re]], np.r_[theta[up], theta[re]]


class PartialFractionHeat:
    """``exp(−tL̃) f ≈ α₀ f + Σ_i α_i (tL − θ_i B)⁻¹ B f`` for one time t ≥ 0, with the
    factorizations of ``tL − θ_i B`` (one per conjugate pair or real pole) kept, so that
    every call reuses them.  The poles θ must avoid ``[0, ∞)`` and be conjugate-symmetric.

    ``__call__(f)`` takes (n,) or (n, c) real functions and returns the same shape, zero
    on ``op.constrained`` (values of f there are ignored).  t = 0 returns f exactly.
    """

    op: Operator
    t: float
    alpha0: float
    _free: np.ndarray
    _mass: sp.csr_matrix
    #: (weight, residue, ``h ↦ (tL − θB)⁻¹ h``) per conjugate pair or real pole
    _terms: list[tuple[float, complex, Callable[[np.ndarray], np.ndarray]]]

    def __init__(self, op: Operator, t: float, alpha0: float, alpha, theta):
        if not isinstance(op, Operator):
            raise TypeError(f"op must be an Operator, got {type(op).__name__}")
        if not isinstance(alpha0, numbers.Real) or not np.isfinite(alpha0):
            raise ValueError(f"α₀ must be a finite real number, got {alpha0!r}")
        weight, half_alpha, half_theta = _conjugate_half(alpha, theta)
        self.op, self.t, self.alpha0 = op, _check_time(t), float(alpha0)
        self._free = op.free
        if len(self._free) == 0:
            raise OperatorError("the operator has no free vertices")
        L, B = op.restricted()
        self._mass = B
        # SuperLU's complex kernels call BLAS on small supernodes: on a shared 2-core
        # machine spinning OpenBLAS threads made splu up to 100× slower (10k vertices:
        # 0.30–0.41 s on one thread, 0.6–55 s on two)
        with single_blas_thread():
            self._terms = [] if self.t == 0 else [
                (w, a.real if th.imag == 0 else a, self._solver(L, B, th))
                for w, a, th in zip(weight, half_alpha, half_theta)]

    @property
    def n_solves(self) -> int:
        """Factorizations held: one per conjugate pair or real pole (none at t = 0)."""
        return len(self._terms)

    def _solver(self, L, B, theta: complex) -> Callable[[np.ndarray], np.ndarray]:
        """``h ↦ (tL − θB)⁻¹ h``, factorized once."""
        if theta.imag == 0:                    # tL + |θ|B: SPD
            return factorize(self.t * L - theta.real * B, spd=True).solve
        a = sp.csc_matrix(self.t * L - theta * B, dtype=np.complex128)
        return spla.splu(a, permc_spec="MMD_AT_PLUS_A", options=dict(SymmetricMode=True)).solve

    def __call__(self, f) -> np.ndarray:
        f = np.asarray(f)
        if f.ndim not in (1, 2) or f.shape[0] != self.op.n or f.dtype.kind not in "biuf":
            raise ValueError(f"f must be a real (n,) or (n, c) array with n = {self.op.n}, "
                             f"got {f.dtype} {f.shape}")
        f = f.astype(np.float64)
        ff = f[self._free]
        if not np.all(np.isfinite(ff)):
            raise ValueError("f has non-finite values on free vertices")
        out = np.zeros_like(f)
        if self.t == 0:
            out[self._free] = ff
            return out
        bf = self._mass @ ff
        acc = self.alpha0 * ff
        with single_blas_thread():  # SuperLU solves: one BLAS thread (see __init__)
            for w, a, solve in self._terms:
                acc += w * np.real(solve(a * bf))
        out[self._free] = acc
        return out


class RationalHeat(PartialFractionHeat):
    """``exp(−tL̃)`` by the CF rational approximation of degree r (:func:`cf_exp_coefficients`),
    ``‖error‖_B ≤ E_r ‖f‖_B``; ⌈r/2⌉ sparse factorizations, reused by every call."""

    def __init__(self, op: Operator, t: float, r: int = 7):
        self.r = _check_degree(r)
        super().__init__(op, t, *cf_exp_coefficients(self.r))


def heat_over_times(make, f, t) -> np.ndarray:
    """``make(t_j)(f)`` for a scalar t (no extra axis) or a 1-D array of times (a trailing
    bank axis: (n, q) or (n, c, q)); ``make`` builds a :class:`PartialFractionHeat`."""
    ts = np.asarray(t)
    if ts.ndim > 1 or ts.size == 0 or ts.dtype.kind not in "iuf":
        raise ValueError(f"t must be a real scalar or a non-empty 1-D array, got {t!r}")
    if ts.ndim == 0:
        return make(ts.item())(f)
    return np.stack([make(s)(f) for s in ts.tolist()], axis=-1)


def rational_heat(op: Operator, f, t, r: int = 7) -> np.ndarray:
    """``exp(−t B⁻¹L) f`` by the degree-r CF rational approximation (see module docstring).

    f is (n,) or (n, c); t a scalar or a 1-D array of q times (then a trailing axis of
    length q).  Zero on constrained vertices.  Error ≤ E_r·‖f‖_B in the B-norm for every
    t (E_7 = 1.09e−7)."""
    _check_degree(r)
    return heat_over_times(lambda s: RationalHeat(op, s, r), f, t)
