"""Thick-restart block shift-invert Lanczos for ``L x = λ B x`` (the default eigensolver).

Why not plain ARPACK: at n = 40k, k = 200 ARPACK spends ~85 % of its time in its own
vector-at-a-time (BLAS-2) re-orthogonalization, and only ~15 % in the ~700 triangular solves.
This solver works on blocks of ``b`` vectors instead, so that

* every solve is a multi-right-hand-side solve with the one Cholesky factor of ``L − σB``
  (3–4× cheaper per vector than single solves),
* the full re-orthogonalization (classical block Gram–Schmidt, twice) and the Rayleigh–Ritz
  step are BLAS-3 matrix products that use every core,
* repeated eigenvalues of multiplicity up to ``b`` are found reliably (a single-vector
  Krylov space contains only one direction of an exact eigenspace); higher ones through
  the re-orthogonalization and restarts, which the guard band gives time to act.

Algorithm (Saad, *Numerical Methods for Large Eigenvalue Problems*, §6.2 and §8.3;
Stewart's Krylov–Schur restart): with ``T = (L − σB)⁻¹B``, self-adjoint in the B-inner
product, grow a B-orthonormal block Krylov basis ``Q`` with ``T Q = Q H + Q₊ R Eᵀ``; the
eigenpairs ``(θ, s)`` of the projected ``H`` give Ritz pairs ``λ = σ + 1/θ``, ``y = Q s``
with residual ``‖T y − θ y‖_B = ‖R s_last‖`` at no extra cost.  Every few blocks
(:func:`_check_interval`) the Ritz pairs are checked; the solver stops once the first k
satisfy ``‖T y − θ y‖_B ≤ tol·|θ|`` and the ``guard`` pairs after them a looser
``GUARD_SLACK·tol``.  When the basis is full, keep the best ``p`` Ritz vectors and the
residual block (a thick restart) and go on.

The k pairs found are those of largest ``|θ| = 1/|λ − σ|``: the k eigenvalues nearest σ.
With σ below the spectrum (the default) they are the k smallest; with σ inside it (an
indefinite ``L − σB``, factorized by LU) they lie on both sides of σ (band by band
slicing, :func:`specgeo.spectrum.eigen_band`).
"""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla
from scipy.linalg.blas import dgemm as _dgemm

from ..errors import ConvergenceError

ROWS = 4096  # row-chunk size for in-place basis updates
# The guard band's Ritz pairs converge to GUARD_SLACK × tol, not tol: on icospheres (every
# k from 15 to 120, clusters of 5 to 15 copies cut at k) that finds every copy with b = 4,
# as tol itself does, at 20–30 % fewer solves (cat10: k = 20, 108 instead of 132; k = 100,
# 472 instead of 600); 1000 × tol missed copies at k = 45 and 47 (2 562 vertices)
GUARD_SLACK = 100.0

# Block size b and basis size by k: (k below which, b, multiple, blocks), the basis holding
# max(multiple · p, p + blocks · b) vectors, p = k + guard + max(10, k/10) the Ritz vectors
# kept at a restart.  Chosen from wall-time measurements of interleaved runs (one BLAS
# thread) on TOSCA cat10 (10k vertices), FAUST (6.9k), icospheres of 10k, 41k and 164k,
# k = 20 … 500 (benchmarks/README.md, "What changed in the solver" and "Tuning the block
# basis below k = 80"): b = 4 is fastest below k = 80 (fewer solves: at k = 20, 92 instead
# of 128 on cat10 and 108 instead of 176 on the icosphere), b = 8 above.  Below k = 80 a
# basis of p + 8 blocks (72 vectors at k = 20) instead of the former max(2.2 p, p + 16 b)
# (104) is 5–14 % faster on the 41k and 164k icospheres at k = 20 and 50, within 0–4 % on
# the 7k–10k meshes, and holds 31 % fewer vectors (the peak memory at k = 20 was above
# ARPACK's, whose basis is 2k + 1); a basis of 1.6 p instead of 2.2 p costs ≤ 10 % at
# k = 200, saves 27 % of the basis memory and is fastest at k = 500.  Smaller blocks still
# found every copy of the 5- and 9-fold eigenvalues of icospheres (b = 2 … 6, k = 20 … 79,
# against ARPACK): the full re-orthogonalization and restarts recover them.
SETTINGS = ((80, 4, 1.0, 8), (160, 8, 2.2, 16), (None, 8, 1.6, 16))


def settings(k: int) -> tuple[int, float, int]:
    """(block size, basis multiple, basis blocks) of :data:`SETTINGS` for k eigenpairs."""
    return next((b, f, m) for below, b, f, m in SETTINGS if below is None or k < below)


def _b_orthonormalize(w: np.ndarray, B, bw: np.ndarray | None = None
                      ) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``w = q r`` with ``qᵀ B q = I``, r upper triangular (Cholesky QR, twice for accuracy).

    ``bw`` is ``B w`` if the caller has it (to round-off: the first pass only needs the Gram
    matrix approximately, the second recomputes ``B q`` exactly).  Returns ``(q, r, B q)``.
    """
    r_total = np.eye(w.shape[1])
    bw = B @ w if bw is None else bw
    for step in range(2):
        if step == 1:
            bw = B @ w
        g = w.T @ bw
        try:
            r = sla.cholesky(0.5 * (g + g.T), lower=False)
        except np.linalg.LinAlgError:
            raise ConvergenceError("block Lanczos: the Krylov block lost rank") from None
        d = np.abs(np.diag(r))
        if d.min() <= 1e-10 * d.max():
            raise ConvergenceError("block Lanczos: the Krylov block lost rank")
        r_inv = sla.solve_triangular(r, np.eye(len(r)), lower=False)  # tiny inverse
        w, bw = w @ r_inv, bw @ r_inv
        r_total = r @ r_total
    return w, r_total, bw


def _check_interval(j: int, n: int, b: int) -> int:
    """Blocks between two convergence checks of a basis of j vectors.

    A check (the eigendecomposition of the j × j projected matrix: LAPACK's ``syevd``
    measured at ~5e-10·j³ s, one thread) is made about as often as it costs a quarter of
    the block steps in between (each ~4·n·j·b flops of re-orthogonalization at ~15 GFlop/s,
    plus the solve), so the basis stops growing within a few blocks of convergence instead
    of at the end of the restart cycle.
    """
    return max(1, int(np.ceil(8 * j * j / (n * b))))


def block_lanczos(L, B, k: int, sigma: float, solve, *, block: int | None = None,
                  basis_size: int | None = None, keep: int | None = None, tol: float = 1e-9,
                  max_restarts: int = 50, seed: int = 0, guard: int = 0, callback=None):
    """The ``k`` eigenpairs of ``L x = λ B x`` nearest σ (see module docstring).

    ``solve(X)`` applies ``(L − σB)⁻¹`` to an (n, b) block; ``callback(n_converged)``, if
    given, is called after each Rayleigh–Ritz step.  ``guard`` more pairs must converge as
    well, to ``GUARD_SLACK · tol`` (a guard band: a copy of a repeated eigenvalue cut at k
    could otherwise be missing from the basis while the first k Ritz pairs have converged).
    Returns (λ ordered by distance to σ (k,), B-orthonormal vectors (n, k), number of
    restarts).
    """
    n = L.shape[0]
    b, multiple, blocks = settings(k)
    b = block or b
    p = keep or min(k + guard + max(10, k // 10), n // 3)  # the guard band kept as well
    cap = basis_size or int(min(n - b, max(multiple * p, p + blocks * b)))
    cap = p + b * max(2, (cap - p) // b)  # restarts keep p columns, then whole blocks
    if cap + b > n:
        raise ConvergenceError(f"block Lanczos: basis of {cap + b} vectors exceeds n = {n}")
    rng = np.random.default_rng(seed)
    Q = np.empty((n, cap), order="F")
    H = np.zeros((cap, cap))
    Q[:, :b], _, bq = _b_orthonormalize(rng.standard_normal((n, b)), B)
    j, cur, local, since_check = b, (0, b), 0, 0
    for restart in range(max_restarts + 1):
        while True:
            s, e = cur
            w = solve(bq)  # bq = B Q[:, s:e], kept from the block's orthonormalization
            coef = np.zeros((j, e - s))
            # the block recurrence (projection on the previous and current blocks), then one
            # full re-orthogonalization pass: "twice is enough" (Giraud et al. 2005); three
            # products with B per block in all (the last pass's B w is exact to round-off)
            w = np.asfortranarray(w)
            for start in (local, 0):
                bw = B @ w
                c = Q[:, start:j].T @ bw
                # w −= Q c in place (no n × b temporary)
                w = _dgemm(-1.0, Q[:, start:j], c, beta=1.0, c=w, overwrite_c=True)
                coef[start:] += c
            H[:j, s:e] = coef
            w, r, bq = _b_orthonormalize(w, B, bw)
            full = j + (e - s) > cap
            since_check += 1
            if full or (j >= p and since_check >= _check_interval(j, n, b)):
                since_check = 0
                theta, S = np.linalg.eigh(0.5 * (H[:j, :j] + H[:j, :j].T))
                order = np.argsort(-np.abs(theta), kind="stable")  # largest |θ| ↔ λ nearest σ
                theta, S = theta[order], S[:, order]
                resid = np.linalg.norm(r @ S[s:e], axis=0)
                converged = resid[:k] <= tol * np.abs(theta[:k])
                guarded = resid[k:k + guard] <= GUARD_SLACK * tol * np.abs(theta[k:k + guard])
                if callback is not None:
                    callback(int(converged.sum()))
                if np.all(converged) and np.all(guarded):
                    vecs = Q[:, :j] @ S[:, :k]
                    return sigma + 1.0 / theta[:k], vecs, restart
            if full:
                break
            Q[:, j:j + b], H[j:j + b, s:e] = w, r
            cur, local, j = (j, j + b), s, j + b
        # thick restart: p Ritz vectors + the residual block (in row chunks: no n×p temporary)
        for r0 in range(0, n, ROWS):
            Q[r0:r0 + ROWS, :p] = Q[r0:r0 + ROWS, :j] @ S[:, :p]
        H[:] = 0.0
        H[np.arange(p), np.arange(p)] = theta[:p]
        Q[:, p:p + b] = w
        H[p:p + b, :p] = r @ S[s:e, :p]
        cur, local, j = (p, p + b), 0, p + b
    raise ConvergenceError(
        f"block Lanczos did not converge: {int(converged.sum())} "
        f"of {k} eigenpairs after {max_restarts} restarts (basis {cap}, block {b})")
