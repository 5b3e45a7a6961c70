"""The spectral manifold wavelet transform, its adjoint and its inverse.

With a :class:`~specgeo.wavelets.frame.WaveletFrame` of J + 1 filters ``g_0 = h``,
``g_j = g(t_j ·)`` ([Zhong] §4.4; Hammond, Vandergheynst & Gribonval 2011 §4–§7)::

    forward   W f  = [h(L̃) f, g(t_1 L̃) f, …, g(t_J L̃) f]          (n, J+1), scaling first
    adjoint   W* c = Σ_j g_j(L̃) c_j
    inverse   (W*W) f = W* c,   W*W = G(L̃),  G = h² + Σ_j g(t_j ·)²   ([Zhong] eq. 4.4.19)

Every ``g(L̃) = g(B⁻¹L)`` is self-adjoint in the mass inner product ``⟨u, v⟩_B = uᵀBv``, so
``W*`` is the adjoint of ``W`` for ``⟨c, d⟩ = Σ_j ⟨c_j, d_j⟩_B`` and ``G(L̃)`` is B-self-adjoint,
positive definite when the lower frame bound A is positive: the inverse runs conjugate
gradients in the B-inner product (scipy's ``cg`` on ``B G(L̃) f = B W*c`` preconditioned by
``B⁻¹``, whose Krylov spaces are exactly those of B-inner-product CG on ``G(L̃)``).

``source`` is a :class:`~specgeo.spectrum.Basis` (``method="truncated"``: exact when it
holds all n eigenpairs) or an :class:`~specgeo.operators.Operator` (``method="chebyshev"``,
spectrum-free, by :class:`specgeo.kernels.chebyshev.ChebyshevFilter` on ``[0, frame.lmax]``,
so ``frame.lmax`` must bound the spectrum: build the frame with ``wavelet_bank(op)``;
``chebyshev={"tol": …}`` or ``{"order": …}`` sets its accuracy).  The Mexican hat frame
needs order ≈ 180 for tol 1e-8 (icosphere, λ_max ≈ 1100); Hammond's abspline kernel is only
C¹, its expansion converges like m⁻², so tolerances below ~1e-5 need an explicit order
(Hammond et al. use m = 50).  Functions are (n,) or (n, m); coefficients carry the frame
axis last: (n, J+1) or (n, m, J+1).
"""

from __future__ import annotations

import numpy as np
import scipy.sparse.linalg as spla

from ..errors import ConvergenceError
from ..filters import SpectralFilter
from ..kernels import apply_filter
from ..kernels.chebyshev import ChebyshevFilter
from ..linalg import factorize
from ..operators.base import Operator
from ..spectrum.basis import Basis
from .frame import WaveletFrame, frame_bounds

METHODS = ("auto", "truncated", "chebyshev")
SOLVERS = ("cg", "exact")


class Evaluator:
    """``g(L̃)`` for the frame bank (or one filter ``g`` of it) on a Basis or an Operator,
    prepared once: the filter values on the eigenvalues, or a fixed-order Chebyshev
    expansion with its mass factorization (shared by all the products of a CG solve)."""

    def __init__(self, source, frame: WaveletFrame, method: str = "auto",
                 chebyshev: dict | None = None, g=None):
        if not isinstance(frame, WaveletFrame):
            raise TypeError(f"frame must be a WaveletFrame (see wavelet_bank), got "
                            f"{type(frame).__name__}")
        if method not in METHODS:
            raise ValueError(f"method must be one of {METHODS}, got {method!r}")
        if not isinstance(source, (Basis, Operator)):
            raise TypeError(f"source must be a Basis or an Operator, got {type(source).__name__}")
        if method == "auto":
            method = "truncated" if isinstance(source, Basis) else "chebyshev"
        need = Basis if method == "truncated" else Operator
        if not isinstance(source, need):
            raise TypeError(f"method={method!r} needs a {need.__name__}, got "
                            f"{type(source).__name__}")
        self.source, self.frame, self.method, self.n = source, frame, method, source.n
        self.g = frame.filter if g is None else g
        if method == "truncated":
            if chebyshev:
                raise ValueError("chebyshev options need method='chebyshev' (an Operator)")
            self.weights = self.g(source.eigenvalues)                 # (k,) or (k, q)
        else:
            self.chebyshev = ChebyshevFilter(source, self.g, lmax=frame.lmax,
                                             **(chebyshev or {}))

    def apply(self, f) -> np.ndarray:
        """``g(L̃) f``: (n[, m]) → (n[, m], q) for the bank, (n[, m]) for one filter."""
        if self.method == "truncated":
            return apply_filter(self.source, self.g, f)
        return self.chebyshev(f)

    def adjoint(self, c) -> np.ndarray:
        """``Σ_j g_j(L̃) c_j``: (n[, m], q) → (n[, m])."""
        n, q = self.n, self.frame.size
        if self.method == "truncated":
            b = self.source
            coef = (b.eigenvectors.T @ (b.mass @ c.reshape(n, -1))).reshape((b.k,) + c.shape[1:])
            w = self.weights if c.ndim == 2 else self.weights[:, None, :]
            return b.synthesize((coef * w).sum(axis=-1))
        # one recurrence for the m·q columns: out[:, i, j] = g_j(L̃) c_i, keep the i = j terms
        out = self.chebyshev(c.reshape(n, -1)).reshape(n, -1, q, q)
        return np.einsum("nmjj->nm", out).reshape(c.shape[:-1])

    def gram(self):
        """The frame operator ``W*W`` as a function ``f ↦ G(L̃) f``: ``Φ G(Λ) Φᵀ B f`` on a
        Basis; with Chebyshev the exact square ``Σ_j p_j(L̃)²`` of the forward polynomials,
        itself a Chebyshev series of twice the order (``T_a T_b = (T_{a+b} + T_{|a−b|})/2``,
        interpolated exactly at 2m + 1 nodes): one recurrence instead of J + 2."""
        if self.method == "truncated":
            b, G = self.source, np.square(self.weights).sum(axis=1)
            return lambda f: b.synthesize(G * b.project(f))
        cheb = self.chebyshev
        coef, lmax = cheb.coefficients.reshape(cheb.order + 1, -1), cheb.lmax

        def square(lam):
            p = np.polynomial.chebyshev.chebval(2.0 * lam / lmax - 1.0, coef)   # (q, k)
            return np.square(p).sum(axis=0)
        return ChebyshevFilter(cheb.operator, SpectralFilter(square, "frame-operator"),
                               order=2 * cheb.order, lmax=lmax)


def _functions(n: int, f, name: str = "f") -> np.ndarray:
    f = np.asarray(f, dtype=np.float64)
    if f.ndim not in (1, 2) or f.shape[0] != n:
        raise ValueError(f"{name} must be (n,) or (n, m) with n = {n}, got {f.shape}")
    if not np.isfinite(f).all():
        raise ValueError(f"{name} contains NaN or infinite values")
    return f


def _coefficients(n: int, frame: WaveletFrame, c) -> np.ndarray:
    c = np.asarray(c, dtype=np.float64)
    if c.ndim not in (2, 3) or c.shape[0] != n or c.shape[-1] != frame.size:
        raise ValueError(f"coefficients must be (n, {frame.size}) or (n, m, {frame.size}) "
                         f"with n = {n}, got {c.shape}")
    if not np.isfinite(c).all():
        raise ValueError("coefficients contain NaN or infinite values")
    return c


def wavelet_transform(source, frame: WaveletFrame, f, method: str = "auto",
                      chebyshev: dict | None = None) -> np.ndarray:
    """``W f = [h(L̃) f, g(t_1 L̃) f, …, g(t_J L̃) f]``: (n, J+1), or (n, m, J+1) for (n, m) ``f``.

    The spectral graph wavelet transform (D. K. Hammond, P. Vandergheynst, R. Gribonval,
    *Wavelets on graphs via spectral graph theory*, Applied and Computational Harmonic
    Analysis 2011).

    Parameters
    ----------
    source : Basis or Operator
        Eigenpairs (truncated) or the operator (Chebyshev).
    frame : WaveletFrame
        The frame (:func:`~specgeo.wavelets.wavelet_bank`).
    f : array_like, shape (n,) or (n, m)
        The function(s), finite.
    method : {"auto", "truncated", "chebyshev"}, default "auto"
        The evaluator; "auto" is truncated on a Basis, Chebyshev on an Operator.
    chebyshev : dict, optional
        Options of the Chebyshev evaluator (``order``, ``tol``).

    Returns
    -------
    numpy.ndarray, shape (n, J+1) or (n, m, J+1)
        The coefficients, the scaling function's first.

    Raises
    ------
    TypeError
        ``frame`` is not a WaveletFrame, or ``source`` does not fit the method.
    ValueError
        An unknown method, Chebyshev options with a Basis, or input of the wrong shape or
        not finite.
    """
    ev = Evaluator(source, frame, method, chebyshev)
    return ev.apply(_functions(ev.n, f))


def adjoint_wavelet_transform(source, frame: WaveletFrame, c, method: str = "auto",
                              chebyshev: dict | None = None) -> np.ndarray:
    """``W* c = Σ_j g_j(L̃) c_j`` (the B-inner-product adjoint): (n,) or (n, m).

    Parameters
    ----------
    source : Basis or Operator
        Eigenpairs (truncated) or the operator (Chebyshev).
    frame : WaveletFrame
        The frame (:func:`~specgeo.wavelets.wavelet_bank`).
    c : array_like, shape (n, J+1) or (n, m, J+1)
        Coefficients, finite.
    method : {"auto", "truncated", "chebyshev"}, default "auto"
        The evaluator; "auto" is truncated on a Basis, Chebyshev on an Operator.
    chebyshev : dict, optional
        Options of the Chebyshev evaluator (``order``, ``tol``).

    Returns
    -------
    numpy.ndarray, shape (n,) or (n, m)
        ``W* c``.

    Raises
    ------
    TypeError
        ``frame`` is not a WaveletFrame, or ``source`` does not fit the method.
    ValueError
        An unknown method, Chebyshev options with a Basis, or input of the wrong shape or
        not finite.
    """
    ev = Evaluator(source, frame, method, chebyshev)
    return ev.adjoint(_coefficients(ev.n, frame, c))


class MassSolver:
    """``B⁻¹`` on the vertices that carry mass (the free ones of an Operator)."""

    def __init__(self, source):
        mass = source.mass.tocsr()
        self.free = (source.free if isinstance(source, Operator)
                     else np.flatnonzero(mass.diagonal() > 0))
        self.mass = mass[self.free][:, self.free]
        diag = self.mass.diagonal()
        if self.mass.nnz == np.count_nonzero(diag):
            self.solve = lambda b: b / (diag if b.ndim == 1 else diag[:, None])
        else:
            self.solve = factorize(self.mass.tocsc()).solve

    def embed(self, x, n: int) -> np.ndarray:
        """Free-vertex values as a full (n, …) array, zero elsewhere."""
        out = np.zeros((n,) + x.shape[1:])
        out[self.free] = x
        return out


def inverse_wavelet_transform(source, frame: WaveletFrame, c, method: str = "auto",
                              solver: str = "cg", tol: float = 1e-10,
                              maxiter: int | None = None,
                              chebyshev: dict | None = None) -> np.ndarray:
    """``f`` solving ``(W*W) f = W* c``, the least-squares (pseudo-)inverse of ``W``.

    ``solver="cg"``: conjugate gradients in the B-inner product on ``G(L̃) f = W*c`` (any
    source), stopping at ``‖B(W*c − G(L̃)f)‖ ≤ tol ‖B W*c‖``; the error is then at most
    ``(B/A)·cond(B)^{1/2}·tol`` relative.  With Chebyshev, ``W*W = Σ_j p_j(L̃)²`` for the
    same polynomials as the forward transform, so a Chebyshev ``W f`` is inverted to the CG
    tolerance whatever the expansion's accuracy.  ``solver="exact"``: on a Basis,
    ``f = Φ G(Λ)⁻¹ Φᵀ B W*c`` — the exact inverse with a full basis, the inverse on the span
    of Φ otherwise.

    Parameters
    ----------
    source : Basis or Operator
        Eigenpairs (truncated) or the operator (Chebyshev).
    frame : WaveletFrame
        The frame (:func:`~specgeo.wavelets.wavelet_bank`).
    c : array_like, shape (n, J+1) or (n, m, J+1)
        Coefficients, finite.
    method : {"auto", "truncated", "chebyshev"}, default "auto"
        The evaluator; "auto" is truncated on a Basis, Chebyshev on an Operator.
    solver : {"cg", "exact"}, default "cg"
        Conjugate gradients, or the exact spectral inverse (Basis only).
    tol : float, default 1e-10
        Relative residual of CG, > 0.
    maxiter : int, optional
        CG iteration limit (SciPy's default when None).
    chebyshev : dict, optional
        Options of the Chebyshev evaluator (``order``, ``tol``).

    Returns
    -------
    numpy.ndarray, shape (n,) or (n, m)
        The reconstructed function(s).

    Raises
    ------
    TypeError
        ``frame`` is not a WaveletFrame, or ``source`` does not fit the method.
    ValueError
        An unknown method, Chebyshev options with a Basis, or input of the wrong shape or
        not finite.
        Also: an unknown solver, ``tol ≤ 0``, or a lower frame bound that is not
        positive.
    ConvergenceError
        CG does not converge.
    """
    if solver not in SOLVERS:
        raise ValueError(f"solver must be one of {SOLVERS}, got {solver!r}")
    if not tol > 0:
        raise ValueError(f"tol must be positive, got {tol}")
    ev = Evaluator(source, frame, method, chebyshev)
    c = _coefficients(ev.n, frame, c)
    over = source if ev.method == "truncated" else None
    lower = frame_bounds(frame, over)[0]
    if not lower > 0:
        where = "the basis eigenvalues" if over is not None else f"[0, {frame.lmax:.4g}]"
        raise ValueError(f"the frame is not invertible: its lower bound A = {lower:.3g} on "
                         f"{where} (add a scaling function or more scales)")
    rhs = ev.adjoint(c)
    if solver == "exact":
        if ev.method != "truncated":
            raise ValueError("solver='exact' needs a Basis (G(Λ)⁻¹ on its eigenvalues)")
        G = frame.G(source.eigenvalues)
        coef = source.project(rhs)
        return source.synthesize(coef / (G if coef.ndim == 1 else G[:, None]))
    n, mass, gram = ev.n, MassSolver(source), ev.gram()
    nf = len(mass.free)

    def frame_operator(x):
        return mass.mass @ gram(mass.embed(np.ravel(x), n))[mass.free]

    A = spla.LinearOperator((nf, nf), matvec=frame_operator, dtype=np.float64)
    M = spla.LinearOperator((nf, nf), matvec=lambda r: mass.solve(np.ravel(r)),
                            dtype=np.float64)
    columns = rhs.reshape(n, -1)
    out = np.empty_like(columns)
    for i in range(columns.shape[1]):
        x, info = spla.cg(A, mass.mass @ columns[mass.free, i], rtol=tol, atol=0.0,
                          maxiter=maxiter, M=M)
        if info != 0:
            raise ConvergenceError(f"conjugate gradients did not reach tol = {tol:g} in "
                                   f"{info} iterations (column {i})")
        out[:, i] = mass.embed(x, n)
    return out.reshape(rhs.shape)
