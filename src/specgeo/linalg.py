"""Sparse factorizations shared by the solvers.

:func:`factorize` returns a reusable solver for a sparse symmetric matrix.  For symmetric
positive definite matrices it uses a supernodal Cholesky factorization (CHOLMOD; Chen,
Davis, Hager & Rajamanickam, "Algorithm 887: CHOLMOD, supernodal sparse Cholesky
factorization and update/downdate", ACM TOMS 35, 2008) through one of two wheels:

* ``"cholespy"`` (the default for SPD matrices): CHOLMOD's default analysis, which tries
  AMD and then METIS nested dissection on matrices with a high fill and keeps the ordering
  with the sparser factor — the fastest *solves*, paid for by a slow analysis;
* ``"cvxopt"`` (``cvxopt.cholmod``, the ``solves="few"`` choice when cvxopt is installed):
  AMD only, with an optimized BLAS for the supernodes — about 3× faster to *factorize*, solves
  about 1.4× slower (one right-hand side) to 3× slower (eight), so it wins when a
  factorization serves a few solves (the heat method's two factorizations).

Otherwise, or when no CHOLMOD wheel is installed, SciPy's SuperLU with the
``MMD_AT_PLUS_A`` ordering, which is the right fill-reducing ordering for a symmetric pattern
(the default COLAMD ordering is several times slower on mesh matrices).

Measured (thread CPU time, one BLAS thread, quiet machine; ``L + 0.01·(4π/A)·B`` of
icospheres, FEM mass):

==================  ============  =============  ============  =============
backend             40k factor    40k one solve  160k factor   160k one solve
==================  ============  =============  ============  =============
cholespy 2.2        0.533 s       6.3 ms         3.41 s        28.6 ms
cvxopt 1.3.3        0.169 s       8.8 ms         1.08 s        48.7 ms
==================  ============  =============  ============  =============

:func:`inertia` counts the negative eigenvalues of a sparse symmetric matrix from an
``LDLᵀ`` factorization (Sylvester's law of inertia), which is what spectrum slicing needs.
"""

from __future__ import annotations

import functools
import importlib.util
import threading

import numpy as np
import scipy.sparse as sp
import scipy.sparse.linalg as spla
from threadpoolctl import ThreadpoolController

from .errors import ConvergenceError

try:  # pragma: no cover - import guard
    import cholespy
except ImportError:  # pragma: no cover
    cholespy = None

BACKENDS = ("cholespy", "cvxopt", "superlu")
#: what ``backend="auto"`` prefers for an SPD matrix, by the expected number of solves
#: (see the module docstring), the first one installed; SuperLU otherwise
SPD_PREFERENCE = {"many": ("cholespy", "cvxopt"), "few": ("cvxopt", "cholespy")}
_INSTALLED = {"cholespy": cholespy is not None,
              "cvxopt": importlib.util.find_spec("cvxopt") is not None, "superlu": True}


#: cvxopt's CHOLMOD options are one global dict: held while they are changed and used
_CVXOPT_OPTIONS = threading.Lock()


def _cvxopt():
    """The cvxopt module with its ``amd`` and ``cholmod`` parts, imported on first use (it
    is needed only by the ``"cvxopt"`` backend)."""
    import cvxopt
    import cvxopt.amd
    import cvxopt.cholmod

    return cvxopt


class Factorization:
    """A factorized sparse matrix ``A``; ``solve(b)`` accepts (n,) or (n, k) right-hand sides.

    Parameters
    ----------
    matrix : sparse (n, n) matrix
        Symmetric (only its lower triangle is read by ``"cvxopt"``); finite.
    backend : str
        ``"auto"``, or one of :data:`BACKENDS` (see :func:`factorize`).
    spd : bool
        Whether the matrix is symmetric positive definite (a Cholesky factorization).
    pivot_threshold : float
        SuperLU's ``diag_pivot_thresh`` (see :func:`factorize`).
    solves : str
        ``"many"`` or ``"few"``: which SPD backend ``"auto"`` prefers (see
        :data:`SPD_PREFERENCE`).
    ordering : (n,) int array, optional
        A fill-reducing permutation to use instead of computing one (``"cvxopt"`` only, e.g.
        :func:`amd_ordering` of a matrix with the same pattern, shared by several
        factorizations); the other backends compute their own.

    Attributes
    ----------
    backend : str
        The backend used (``"auto"`` resolved).
    shape : (int, int)

    Raises
    ------
    ValueError
        a matrix that is not square or not finite, an unknown backend or ``solves``, a
        Cholesky backend with ``spd=False``, or a matrix that is not positive definite.
    ImportError
        a backend that is not installed.
    """

    def __init__(self, matrix, backend: str = "auto", spd: bool = True,
                 pivot_threshold: float = 1.0, solves: str = "many", ordering=None):
        a = sp.csc_matrix(matrix, dtype=np.float64)
        if a.shape[0] != a.shape[1]:
            raise ValueError(f"matrix must be square, got {a.shape}")
        if not np.isfinite(a.data).all():
            raise ValueError("matrix has non-finite entries")
        self.shape = a.shape
        self.backend = backend = choose_backend(backend, spd=spd, solves=solves)
        if backend == "cvxopt":
            self._factor = _cvxopt_cholesky(a, ordering)
        elif backend == "cholespy":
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
        if self.backend == "cvxopt":
            cvxopt = _cvxopt()
            x = cvxopt.matrix(b if b.ndim == 2 else b[:, None])     # a column-major copy
            cvxopt.cholmod.solve(self._factor, x)                    # in place
            x = np.array(x)
            return x if b.ndim == 2 else x[:, 0]
        rhs = np.ascontiguousarray(b if b.ndim == 2 else b[:, None])
        x = np.empty_like(rhs)
        self._chol.solve(rhs, x)
        return x if b.ndim == 2 else x[:, 0]

    __call__ = solve


def choose_backend(backend: str = "auto", *, spd: bool = True, solves: str = "many") -> str:
    """The backend :func:`factorize` runs for these arguments (``"auto"`` resolved).

    Parameters
    ----------
    backend : str
        ``"auto"`` or one of :data:`BACKENDS`.
    spd : bool
        The matrix is symmetric positive definite.
    solves : str
        ``"many"`` or ``"few"`` (see :data:`SPD_PREFERENCE`).

    Returns
    -------
    str
        One of :data:`BACKENDS`, installed.

    Raises
    ------
    ValueError
        an unknown ``backend`` or ``solves``, or a Cholesky backend with ``spd=False``.
    ImportError
        a backend that is not installed.
    """
    if solves not in SPD_PREFERENCE:
        raise ValueError(f"solves must be one of {tuple(SPD_PREFERENCE)}, got {solves!r}")
    if backend == "auto":
        return next((b for b in SPD_PREFERENCE[solves] if _INSTALLED[b]),
                    "superlu") if spd else "superlu"
    if backend not in BACKENDS:
        raise ValueError(f"backend must be one of {BACKENDS}, got {backend!r}")
    if not _INSTALLED[backend]:
        raise ImportError(f"backend {backend!r} requested but {backend} is not installed")
    if backend != "superlu" and not spd:
        raise ValueError(f"backend {backend!r} is a Cholesky factorization: it needs "
                         "spd=True (use 'superlu' for indefinite matrices)")
    return backend


def _cvxopt_lower(a: sp.spmatrix):
    """The lower triangle of ``a`` as a ``cvxopt.spmatrix``."""
    low = sp.tril(a, format="coo")
    cvxopt = _cvxopt()
    return cvxopt.spmatrix(cvxopt.matrix(low.data), cvxopt.matrix(low.row.astype(np.int64)),
                           cvxopt.matrix(low.col.astype(np.int64)), a.shape)


def amd_ordering(matrix) -> np.ndarray:
    """The approximate minimum degree ordering of a symmetric sparse pattern (Amestoy, Davis
    & Duff, "An approximate minimum degree ordering algorithm", SIAM J. Matrix Anal. Appl.
    17, 1996), through ``cvxopt.amd``: the ordering CHOLMOD computes for ``"cvxopt"``, to
    compute once and pass to several factorizations (``ordering=``) of matrices with this
    pattern, or a sub-pattern (:func:`restrict_ordering`).

    Parameters
    ----------
    matrix : sparse (n, n) matrix
        Symmetric; its lower triangle is read.

    Returns
    -------
    (n,) int64 array
        The permutation p: factorize ``A[p][:, p]``.

    Raises
    ------
    ImportError
        cvxopt is not installed.
    """
    if not _INSTALLED["cvxopt"]:
        raise ImportError("amd_ordering needs cvxopt (pip install cvxopt)")
    return np.array(_cvxopt().amd.order(_cvxopt_lower(sp.csc_matrix(matrix))),
                    dtype=np.int64).ravel()


def restrict_ordering(ordering, keep) -> np.ndarray:
    """The ordering of the principal submatrix ``A[keep][:, keep]`` induced by an ordering
    of ``A``: the kept indices in the order ``ordering`` eliminates them (deleting rows and
    columns of a sparse Cholesky factorization adds no fill).

    Parameters
    ----------
    ordering : (n,) int array
        A permutation of ``range(n)``.
    keep : (r,) int array
        Increasing indices of the kept rows and columns.

    Returns
    -------
    (r,) int64 array
        A permutation of ``range(r)``.
    """
    rank = np.empty(len(ordering), np.int64)
    rank[np.asarray(ordering)] = np.arange(len(ordering))
    return np.argsort(rank[np.asarray(keep)], kind="stable").astype(np.int64)


def _cvxopt_cholesky(a: sp.csc_matrix, ordering=None):
    """CHOLMOD's supernodal ``P A Pᵀ = L Lᵀ`` of the lower triangle of ``a`` through
    ``cvxopt.cholmod``: its own AMD ordering, or ``ordering`` (CHOLMOD then tries only that:
    ``nmethods = 1``; cvxopt's options are global, so they are restored at once, under a lock
    that other threads' analyses here wait for)."""
    cvxopt, spm = _cvxopt(), _cvxopt_lower(a)
    cholmod = cvxopt.cholmod
    if ordering is None:
        with _CVXOPT_OPTIONS:
            factor = cholmod.symbolic(spm)
    else:
        perm = np.asarray(ordering, dtype=np.int64)
        if perm.shape != (a.shape[0],) or not np.array_equal(np.sort(perm),
                                                             np.arange(a.shape[0])):
            raise ValueError(f"ordering must be a permutation of range({a.shape[0]})")
        with _CVXOPT_OPTIONS:
            saved = dict(cholmod.options)
            cholmod.options["nmethods"] = 1
            try:
                factor = cholmod.symbolic(spm, p=cvxopt.matrix(perm))
            finally:
                cholmod.options.clear()
                cholmod.options.update(saved)
    try:
        cholmod.numeric(spm, factor)
    except ArithmeticError as exc:       # cvxopt reports the failed column only
        raise ValueError(f"Matrix is not positive definite! (CHOLMOD: column {exc})") from None
    return factor


def factorize(matrix, backend: str = "auto", spd: bool = True,
              pivot_threshold: float = 1.0, solves: str = "many",
              ordering=None) -> Factorization:
    """Factorize a sparse square matrix once for many solves (see :class:`Factorization`).

    Parameters
    ----------
    matrix : sparse (n, n) matrix
        Symmetric, finite.
    backend : str
        ``"cholespy"`` or ``"cvxopt"`` (CHOLMOD Cholesky, ``spd=True`` only; see the module
        docstring), ``"superlu"`` (LU, any matrix), or ``"auto"``: for ``spd=True`` the
        first installed of :data:`SPD_PREFERENCE` ``[solves]``, else SuperLU.
    spd : bool
        The matrix is symmetric positive definite.
    pivot_threshold : float
        SuperLU's ``diag_pivot_thresh``: a diagonal pivot is kept when it is at least this
        fraction of the largest entry of its column.  1.0 is partial pivoting; a small value
        keeps the symmetric fill-reducing order (for symmetric indefinite matrices: measured
        on a 10k-vertex ``L − σB``, 0.001 gives 3.4× less fill and a 5.6× faster
        factorization than 1.0, with solve residuals of 2e-10).
    solves : str
        ``"many"`` (default: cholespy first, the faster solves) or ``"few"`` (cvxopt first,
        the faster factorization) for ``backend="auto"``.
    ordering : (n,) int array, optional
        A precomputed fill-reducing permutation, used by ``"cvxopt"`` (see
        :func:`amd_ordering`); the other backends compute their own.

    Returns
    -------
    Factorization
        ``.solve(b)`` for (n,) or (n, k) ``b``; ``.backend`` says which backend ran.

    Raises
    ------
    ValueError, ImportError
        as :class:`Factorization` says.
    """
    return Factorization(matrix, backend=backend, spd=spd, pivot_threshold=pivot_threshold,
                         solves=solves, ordering=ordering)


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
