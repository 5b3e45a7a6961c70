"""Sparse factorizations shared by the solvers.

:func:`factorize` returns a reusable solver for a sparse symmetric matrix.  For symmetric
positive definite matrices it uses a supernodal Cholesky factorization (CHOLMOD, through the
``cholespy`` wheel); otherwise, or when ``cholespy`` is unavailable, SciPy's SuperLU with the
``MMD_AT_PLUS_A`` ordering, which is the right fill-reducing ordering for a symmetric pattern
(the default COLAMD ordering is several times slower on mesh matrices).

:func:`inertia` counts the negative eigenvalues of a sparse symmetric matrix from an
``LDLᵀ`` factorization (Sylvester's law of inertia), which is what spectrum slicing needs.
"""

from __future__ import annotations

import functools

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from threadpoolctl import ThreadpoolController

from .errors import ConvergenceError

try:  # pragma: no cover - import guard
    import cholespy
except ImportError:  # pragma: no cover
    cholespy = None

BACKENDS = ("cholespy", "superlu")


class Factorization:
    """A factorized sparse matrix ``A``; ``solve(b)`` accepts (n,) or (n, k) right-hand sides."""

    def __init__(self, matrix, backend: str = "auto", spd: bool = True,
                 pivot_threshold: float = 1.0):
        a = sp.csc_matrix(matrix, dtype=np.float64)
        if a.shape[0] != a.shape[1]:
            raise ValueError(f"matrix must be square, got {a.shape}")
        self.shape = a.shape
        if backend == "auto":
            backend = "cholespy" if (spd and cholespy is not None) else "superlu"
        if backend not in BACKENDS:
            raise ValueError(f"backend must be one of {BACKENDS}, got {backend!r}")
        self.backend = backend
        if backend == "cholespy":
            if cholespy is None:
                raise ImportError("backend 'cholespy' requested but cholespy is not installed")
            # CHOLMOD reads the lower triangle only: passing just that saves ~17 % of the
            # factorization time (the full matrix is transposed and copied otherwise)
            a = sp.tril(a, format="csc")
            a.sort_indices()
            self._chol = cholespy.CholeskySolverD(
                a.shape[0], a.indptr.astype(np.int32), a.indices.astype(np.int32),
                a.data, cholespy.MatrixType.CSC)
        else:
            self._lu = spla.splu(a, permc_spec="MMD_AT_PLUS_A",
                                 diag_pivot_thresh=pivot_threshold,
                                 options=dict(SymmetricMode=True))

    def solve(self, b) -> np.ndarray:
        b = np.asarray(b, dtype=np.float64)
        if self.backend == "superlu":
            return self._lu.solve(b)
        rhs = np.ascontiguousarray(b if b.ndim == 2 else b[:, None])
        x = np.empty_like(rhs)
        self._chol.solve(rhs, x)
        return x if b.ndim == 2 else x[:, 0]

    __call__ = solve


def factorize(matrix, backend: str = "auto", spd: bool = True,
              pivot_threshold: float = 1.0) -> Factorization:
    """Factorize a sparse square matrix once for many solves (see :class:`Factorization`).

    ``pivot_threshold`` is SuperLU's ``diag_pivot_thresh``: a diagonal pivot is kept when
    it is at least this fraction of the largest entry of its column.  1.0 is partial
    pivoting; a small value keeps the symmetric fill-reducing order (for symmetric
    indefinite matrices: measured on a 10k-vertex ``L − σB``, 0.001 gives 3.4× less fill
    and a 5.6× faster factorization than 1.0, with solve residuals of 2e-10).
    """
    return Factorization(matrix, backend=backend, spd=spd, pivot_threshold=pivot_threshold)


def inertia(matrix) -> int:
    """The number of negative eigenvalues of a sparse symmetric matrix ``A``.

    Sylvester's law of inertia: ``P A Pᵀ = L D Lᵀ`` (L unit lower triangular, D diagonal)
    has as many negative entries in D as A has negative eigenvalues.  The ``LDLᵀ`` is
    SuperLU's LU in symmetric mode with diagonal pivoting only (``diag_pivot_thresh=0``,
    the ``MMD_AT_PLUS_A`` ordering on both sides), so that ``U = D Lᵀ`` and
    ``D = diag(U)``.  For ``A = L − σB`` (B positive definite) the count is the number of
    generalized eigenvalues ``λ < σ``, the spectrum-slicing count of Ericsson & Ruhe, "The
    spectral transformation Lanczos method for the numerical solution of large sparse
    generalized symmetric eigenvalue problems", Math. Comp. 35 (1980).

    Without off-diagonal pivoting the factorization of an indefinite matrix can lose
    accuracy when a pivot is tiny; callers that slice a spectrum check the count against
    the eigenvalues they find (:func:`specgeo.spectrum.eigen_band`).

    Parameters
    ----------
    matrix : sparse symmetric (n, n) matrix.

    Returns
    -------
    int : the number of negative eigenvalues.

    Raises
    ------
    ConvergenceError
        when SuperLU had to pivot off the diagonal (no ``LDLᵀ``), a pivot is exactly zero
        (A singular: move the shift), or a pivot is not finite.
    """
    a = sp.csc_matrix(matrix, dtype=np.float64)
    try:
        lu = spla.splu(a, permc_spec="MMD_AT_PLUS_A", diag_pivot_thresh=0.0,
                       options=dict(SymmetricMode=True))
    except RuntimeError as exc:  # "Factor is exactly singular"
        raise ConvergenceError(f"inertia: the matrix is singular ({exc}); move the shift "
                               "off the eigenvalue") from None
    d = lu.U.diagonal()
    if not np.array_equal(lu.perm_r, lu.perm_c) or not np.all(np.isfinite(d)) \
            or np.any(d == 0):
        raise ConvergenceError("inertia: no LDLᵀ without off-diagonal pivoting (a zero or "
                               "non-finite pivot); move the shift")
    return int(np.count_nonzero(d < 0))


@functools.cache
def _blas_controller() -> ThreadpoolController:
    return ThreadpoolController()  # inspecting the loaded BLAS libraries costs ~1 ms: once


def single_blas_thread():
    """A context manager that limits BLAS to one thread (threadpoolctl), in ~50 µs.

    For thin dense products and small dense solves, where idle BLAS threads only spin on
    the other cores (and slow the sparse products running beside them).

    Returns
    -------
    contextlib.AbstractContextManager
        Restores the previous thread counts on exit.
    """
    return _blas_controller().limit(limits=1, user_api="blas")
