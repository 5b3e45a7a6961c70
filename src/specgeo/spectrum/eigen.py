"""The first k eigenpairs of an :class:`~specgeo.operators.Operator` (references §2).

``L φ = λ B φ`` is solved on the free (unconstrained) vertices by shift-invert Lanczos over
one sparse Cholesky factorization of ``L − σB`` with ``σ < 0`` (so the matrix is positive
definite): the block, thick-restart solver of :mod:`specgeo.spectrum.lanczos` by default, or
ARPACK (``method="arpack"``), or densely for small problems (the test oracle).  With a
shift ``σ > 0`` inside the spectrum the k eigenpairs nearest σ are returned, over an LU
factorization of the indefinite ``L − σB`` (bands of eigenpairs: :mod:`.band`).

Conventions of the returned :class:`Basis`:

* eigenvalues ascending; ``Φᵀ B Φ = I``;
* **zero modes**: an eigenvalue with ``|λ| ≤ zero_tol · 4π/A`` (A = total mass, i.e. the
  area of a surface; ``4π/A`` is the Weyl spacing of its spectrum) is reported in
  ``info["n_zero"]``, its raw value kept in ``info["zero_raw"]``, and clamped to 0;
  a Neumann problem has one zero mode per connected component;
* **sign rule**: each eigenvector is flipped so that its entry of largest magnitude is
  positive (entries within 1e-6 relative of the maximum count as ties, the lowest vertex
  index wins), which makes the output deterministic;
* constrained vertices (Dirichlet boundary, unreferenced) hold zeros.
"""

from __future__ import annotations

import sys
import time

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp
import scipy.sparse.linalg as spla

from ..errors import ConvergenceError, InputError
from ..linalg import factorize, single_blas_thread
from ..operators.base import Operator
from .basis import Basis
from .lanczos import block_lanczos

# auto solves densely up to DENSE_LIMIT free vertices, and up to DENSE_WHEN_WIDE when 3k
# exceeds them (too many pairs for the block Lanczos' basis; ARPACK is slower there).
# Measured (thread CPU, one BLAS thread): tube figures of 922 / 1 322 / 1 822 vertices,
# k = 50: dense 0.16 / 0.41 / 0.94 s, Lanczos 0.07 / 0.06 / 0.11 s; k = 200: dense 0.25 /
# 0.53 / 1.22 s, Lanczos 0.23 / 0.27 / 0.36 s; a 642-vertex icosphere, k = 30: 0.047 vs
# 0.046 s, k = 200: 0.107 vs 0.135 s
DENSE_LIMIT = 800
DENSE_WHEN_WIDE = 3000
METHODS = ("auto", "lanczos", "arpack", "dense")


def default_shift(mass) -> float:
    """``σ = −0.01 · 4π / A``: a hundredth of the Weyl spacing below zero.

    The shift-invert target of the eigensolver: Weyl's law ``λ_i ≈ 4π i / A`` spaces the
    eigenvalues of a surface of area A by about 4π/A, so σ sits just below the zero mode
    and ``L − σB`` stays positive definite.

    Parameters
    ----------
    mass : sparse matrix, shape (n, n)
        The mass matrix B; ``A = Σ B_ij`` is the total area.

    Returns
    -------
    float
        σ, in inverse squared mesh units (negative).
    """
    return -0.01 * 4 * np.pi / float(mass.sum())


def fix_signs(vectors: np.ndarray, out: np.ndarray | None = None) -> np.ndarray:
    """Flip columns so the entry of largest magnitude is positive (ties: lowest index).

    Entries within a relative 1e-6 of a column's largest magnitude count as tied, so the
    choice is stable under round-off.

    Parameters
    ----------
    vectors : numpy.ndarray, shape (n, k)
        The eigenvectors, as columns.
    out : numpy.ndarray, shape (n, k), optional
        Where to write the result (``vectors`` itself flips in place); default a copy.

    Returns
    -------
    numpy.ndarray, shape (n, k)
        The sign-fixed columns (``out``).
    """
    out = vectors.copy() if out is None else out
    for c in range(vectors.shape[1]):  # column by column: no (n, k) temporaries
        a = np.abs(vectors[:, c])
        first = int(np.argmax(a >= a.max() * (1 - 1e-6)))
        if vectors[first, c] < 0:
            np.negative(vectors[:, c], out=out[:, c])
        elif out is not vectors:
            out[:, c] = vectors[:, c]
    return out


def _solve_dense(L, B, k, sigma=None):
    if sigma is None:
        return sla.eigh(L.toarray(), B.toarray(), subset_by_index=(0, k - 1))
    vals, vecs = sla.eigh(L.toarray(), B.toarray())
    near = nearest(vals, sigma, k)
    return vals[near], vecs[:, near]


def nearest(vals: np.ndarray, sigma: float, k: int) -> np.ndarray:
    """Indices of the ``k`` entries of ``vals`` nearest ``sigma``, ascending in value."""
    return np.sort(np.argsort(np.abs(vals - sigma), kind="stable")[:k])


def is_interior(sigma: float | None) -> bool:
    """Whether the shift may lie inside the spectrum (``σ > 0``): ``L − σB`` is indefinite
    and is factorized by LU instead of Cholesky."""
    return sigma is not None and sigma > 0


def guard_size(k: int, n: int) -> int:
    """Eigenpairs computed beyond the k requested (then discarded).

    Lanczos can miss a copy of an exactly repeated eigenvalue (symmetric shapes) when the
    cluster straddles the k-th eigenvalue: measured on an icosphere, k = 36 cut a 5-fold
    cluster and ARPACK returned λ₃₇ in place of the fifth copy.  Computing a guard band of
    ``max(10, k/20)`` extra eigenpairs moves that edge past the eigenvalues returned.
    """
    return max(0, min(max(10, k // 20), n - 2 - k))


def _factorize_shifted(L, B, sigma, backend):
    try:
        if is_interior(sigma):  # indefinite: LU that keeps the symmetric order
            return factorize((L - sigma * B).tocsc(), backend=backend, spd=False,
                             pivot_threshold=1e-3)
        return factorize((L - sigma * B).tocsc(), backend=backend, spd=True)
    except RuntimeError as exc:  # SuperLU: "Factor is exactly singular"
        raise ConvergenceError(f"L − σB is singular at σ = {sigma:.6g} ({exc}): σ is an "
                               "eigenvalue; move it slightly") from None


def _progress_bar(enabled: bool, k: int, method: str):
    """A tqdm bar on stderr counting the solves (one per iteration), shown only once a solve
    has run for 2 s; ``None`` when disabled."""
    if not enabled:
        return None
    from tqdm import tqdm
    return tqdm(desc=f"eigenbasis k={k} ({method})", unit="solve", file=sys.stderr,
                delay=2.0, leave=False, dynamic_ncols=True)


class _CountedSolve:
    """``solve`` that counts its right-hand sides (``count``, ``calls``) and advances the
    progress bar ``bar`` (if any) by as many."""

    def __init__(self, solve, bar=None):
        self.solve, self.bar, self.count, self.calls = solve, bar, 0, 0

    def __call__(self, x):
        out = self.solve(x)
        m = 1 if np.ndim(x) == 1 else x.shape[1]
        self.count, self.calls = self.count + m, self.calls + 1
        if self.bar is not None:
            self.bar.update(m)
        return out


def _solve_arpack(L, B, k, sigma, tol, maxiter, ncv, backend, solves):
    n = L.shape[0]
    want = k + guard_size(k, n)
    solves.solve = _factorize_shifted(L, B, sigma, backend).solve
    op_inv = spla.LinearOperator((n, n), matvec=solves, dtype=np.float64)
    try:
        vals, vecs = spla.eigsh(L, k=want, M=B, sigma=sigma, which="LM", OPinv=op_inv,
                                tol=tol, maxiter=maxiter, ncv=None if ncv is None else
                                max(ncv, want + 2))
    except spla.ArpackNoConvergence as exc:
        raise ConvergenceError(
            f"shift-invert Lanczos did not converge: {len(exc.eigenvalues)} of {want} eigenpairs "
            f"after maxiter={maxiter} restarts (n={n}, σ={sigma:.3g}); raise maxiter or ncv, "
            "or check the operator (NaN entries, indefinite mass)") from None
    order = np.argsort(np.abs(vals - sigma), kind="stable")[:k]
    return vals[order], vecs[:, order]


def _solve_iterative(L, B, k, method, sigma, tol, maxiter, ncv, backend, solves):
    """ARPACK or block Lanczos; ``solves`` (a :class:`_CountedSolve`) gets the factor's
    solve and counts the right-hand sides."""
    bar = solves.bar
    if method == "arpack":
        return _solve_arpack(L, B, k, sigma, tol, maxiter, ncv, backend, solves)
    solves.solve = _factorize_shifted(L, B, sigma, backend).solve
    # a guard band as for ARPACK (see guard_size): inside the spectrum the k-th nearest
    # eigenvalue can cut a cluster on either side, so the band is computed to full accuracy;
    # below it the band's Ritz pairs need only converge to GUARD_SLACK × tol (fewer solves),
    # enough for every copy of a cluster cut at k to appear (icospheres, k = 15 … 120)
    guard = guard_size(k, L.shape[0])
    want, guard = (k + guard, 0) if is_interior(sigma) else (k, guard)
    converged = None if bar is None else (lambda c: bar.set_postfix(converged=f"{c}/{want}"))
    # one BLAS thread: the blocks are thin, and idle OpenBLAS threads spinning on the second
    # core slow the sparse products down by more than threading gains
    with single_blas_thread():
        vals, vecs, _ = block_lanczos(L, B, want, sigma, solves,
                                      tol=tol or 1e-9, max_restarts=maxiter, guard=guard,
                                      callback=converged)
    return vals[:k], vecs[:, :k]


def eigenbasis(op: Operator, k: int, *, method: str = "auto", sigma: float | None = None,
               tol: float = 0.0, maxiter: int = 1000, ncv: int | None = None,
               zero_tol: float = 1e-6, backend: str = "auto", cache=None,
               progress: bool = False) -> Basis:
    """The first ``k`` eigenpairs of ``op`` as a :class:`Basis` (see module docstring).

    Parameters
    ----------
    method : ``"auto"`` (dense up to 800 free vertices, or 3000 when k exceeds a third of
        them; else ``"lanczos"``, whose block
        and basis sizes follow :data:`specgeo.spectrum.lanczos.SETTINGS`: measured in
        benchmarks/README.md to be at least as fast as ARPACK for every k from 20 to 500),
        ``"lanczos"`` (block Lanczos, :mod:`~specgeo.spectrum.lanczos`; ARPACK when
        3k exceeds the free vertices), ``"arpack"`` (SciPy's eigsh), ``"dense"``.
    sigma : shift of the shift-invert transform (default :func:`default_shift`).  The
        ``k`` eigenpairs **nearest σ** are returned (ascending): the first k for the
        default σ < 0; for σ > 0 (inside the spectrum) ``L − σB`` is indefinite and is
        factorized by LU (SuperLU), and the pairs lie on both sides of σ.  For all the
        eigenpairs of a value or index band use :func:`~specgeo.spectrum.eigen_band` /
        :func:`~specgeo.spectrum.eigen_range`.
    tol, maxiter, ncv : ARPACK controls (tol=0 means machine precision); for ``"lanczos"``
        tol is the relative residual ‖Ty − θy‖_B/θ (default 1e-9 when tol=0, which gives
        eigenvalues to ~1e-12 relative and backward errors ≲ 1e-10, measured on TOSCA and
        icosphere meshes; 1e-10 costs 10–20 % more solves for accuracy no peer reports).
    backend : factorization backend, ``"auto"``, ``"cholespy"`` or ``"superlu"``.
    cache : a folder (str/Path) for the on-disk cache, or ``None`` (no cache).
        See :mod:`specgeo.spectrum.cache`.
    progress : show a per-iteration tqdm bar on stderr (solves done; converged pairs for
        ``"lanczos"``) once the solve has run for 2 s.

    Example
    -------
    >>> from specgeo.datasets import icosphere
    >>> from specgeo.operators import cotan_laplacian
    >>> basis = eigenbasis(cotan_laplacian(icosphere(3)), k=16)
    >>> basis.eigenvalues[:4].round(2)      # ≈ 0, 2, 2, 2
    """
    if method not in METHODS:
        raise ValueError(f"method must be one of {METHODS}, got {method!r}")
    free = op.free
    if not 1 <= k <= len(free):
        raise InputError(f"k must be in [1, {len(free)}] (the number of free vertices), got {k}")
    if cache is not None:
        from .cache import cached_eigenbasis
        params = dict(method=method, sigma=sigma, tol=tol, ncv=ncv, zero_tol=zero_tol)
        return cached_eigenbasis(cache, op, k, params,
                                 lambda: eigenbasis(op, k, method=method, sigma=sigma, tol=tol,
                                                    ncv=ncv, zero_tol=zero_tol, maxiter=maxiter,
                                                    backend=backend, progress=progress))
    L, B = op.restricted()
    if not (np.isfinite(L.data).all() and np.isfinite(B.data).all()):
        raise ValueError("operator has non-finite entries")
    if method == "auto":
        wide = 3 * k > len(free)
        method = ("dense" if len(free) <= (DENSE_WHEN_WIDE if wide else DENSE_LIMIT)
                  else "lanczos")
    if method == "lanczos" and 3 * k > len(free):
        method = "arpack"  # the block basis needs room: about 2.5 k vectors
    if method == "arpack" and k >= len(free) - 2:
        method = "dense"  # ARPACK needs k < n - 1
    t0 = time.perf_counter()
    if method == "dense":
        vals, vecs = _solve_dense(L, B, k, sigma)
        sigma_used, n_solves, solve_calls = sigma, 0, 0
    else:
        sigma_used = default_shift(B) if sigma is None else float(sigma)
        L, B = sp.csr_matrix(L), sp.csr_matrix(B)
        solves = _CountedSolve(None, _progress_bar(progress, k, method))
        try:
            vals, vecs = _solve_iterative(L, B, k, method, sigma_used, tol, maxiter, ncv,
                                          backend, solves)
        finally:
            if solves.bar is not None:
                solves.bar.close()
        n_solves, solve_calls = solves.count, solves.calls
    seconds = time.perf_counter() - t0
    order = np.argsort(vals)
    if np.any(order != np.arange(k)):
        vals, vecs = vals[order], vecs[:, order]
    # every solver returns B-orthonormal vectors up to round-off; re-orthonormalize only if
    # that round-off is visible (it can be, inside near-degenerate clusters)
    gram = vecs.T @ (B @ vecs)
    if np.abs(gram - np.eye(k)).max() > 1e-13:
        vecs = _b_orthonormalize(vecs, gram)
    zero_scale = 4 * np.pi / float(B.sum())
    zero = np.abs(vals) <= zero_tol * zero_scale
    zero_raw = vals[zero].tolist()
    vals = np.where(zero, 0.0, vals)
    fix_signs(vecs, out=vecs)
    if len(free) == op.n:
        full = vecs
    else:
        full = np.zeros((op.n, k))
        full[free] = vecs
        del vecs
    info = dict(method=method, sigma=sigma_used, seconds=seconds, n_solves=n_solves,
                solve_calls=solve_calls, n_zero=int(zero.sum()),
                zero_raw=zero_raw, zero_tol=zero_tol * zero_scale, kind=op.kind,
                mass_kind=op.mass_kind, boundary=op.boundary,
                n_constrained=int(op.constrained.sum()))
    basis = Basis(vals, full, op.mass, info)
    basis.info["max_residual"] = float(basis.residuals(op).max())
    return basis


def _b_orthonormalize(vecs: np.ndarray, gram: np.ndarray) -> np.ndarray:
    """Symmetric (Löwdin) re-orthonormalization ``Φ G^{-1/2}``, G = ΦᵀBΦ ≈ I."""
    w, u = np.linalg.eigh(0.5 * (gram + gram.T))
    if w.min() <= 0:
        raise ConvergenceError("eigenvectors are linearly dependent (Gram matrix singular)")
    return vecs @ (u @ np.diag(w**-0.5) @ u.T)
