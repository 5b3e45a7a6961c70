"""Spectrum slicing: every eigenpair in a value band ``[lo, hi)`` or an index range.

High eigenpairs (indices 500–1000, say) are too many to reach from the bottom of the
spectrum with one shift-invert run: the Lanczos basis would hold all the eigenpairs below
them.  Instead the band is cut into slices of at most ``slice_size`` eigenvalues and each
slice is solved with its own shift at its centre (Ericsson & Ruhe, "The spectral
transformation Lanczos method for the numerical solution of large sparse generalized
symmetric eigenvalue problems", Math. Comp. 35, 1980; Grimes, Lewis & Simon, "A shifted
block Lanczos algorithm for solving sparse symmetric generalized eigenproblems", SIAM J.
Matrix Anal. Appl. 15, 1994):

* the number of eigenvalues below a value σ is the number of negative pivots of an
  ``LDLᵀ`` factorization of ``L − σB`` (:func:`specgeo.linalg.inertia`, Sylvester's law
  of inertia), so each slice knows how many eigenpairs it holds;
* the m eigenvalues of a slice ``[a, b)`` are exactly the m nearest its centre
  ``(a + b)/2``, which :func:`~specgeo.spectrum.eigenbasis` computes with ``sigma`` there;
* the eigenvalues found in each slice are checked against its count: a missed or extra
  eigenpair raises :class:`~specgeo.errors.ConvergenceError` instead of a silent gap;
* eigenvectors of different slices are B-orthogonal only up to (solver tolerance)/(gap)
  (measured: 4e-10 at a slice edge on a 10k-vertex sphere), so the slices are joined by one
  Rayleigh–Ritz step on their union, which makes ``Φᵀ B Φ = I`` to round-off.
"""

from __future__ import annotations

import numpy as np
import scipy.linalg as sla
import scipy.sparse as sp

from ..errors import ConvergenceError
from ..linalg import inertia
from ..operators.base import Operator
from .basis import Basis
from .eigen import eigenbasis, fix_signs

SLICE_SIZE = 150


def _counter(op: Operator):
    """``N(σ)``: the number of eigenvalues ``< σ`` of ``L φ = λ B φ`` (free vertices)."""
    L, B = op.restricted()
    L, B = sp.csc_matrix(L), sp.csc_matrix(B)
    memo: dict[float, int] = {}

    def count(sigma: float) -> int:
        if sigma < 0:  # L is positive semidefinite: L − σB is positive definite
            return 0
        if sigma not in memo:
            memo[sigma] = inertia(L - sigma * B)
        return memo[sigma]

    return count, float(B.sum())


def _slices(count, lo: float, hi: float, slice_size: int) -> list[tuple[float, float, int]]:
    """Cut ``[lo, hi)`` at value midpoints until each piece holds ≤ slice_size eigenvalues."""
    m = count(hi) - count(lo)
    if m <= slice_size or hi - lo <= 1e-12 * max(abs(hi), abs(lo)):
        return [(lo, hi, m)] if m else []
    mid = 0.5 * (lo + hi)
    return _slices(count, lo, mid, slice_size) + _slices(count, mid, hi, slice_size)


def eigen_band(op: Operator, lo: float, hi: float, *, slice_size: int = SLICE_SIZE,
               method: str = "auto", tol: float = 0.0, backend: str = "auto") -> Basis:
    """Every eigenpair of ``op`` with ``lo ≤ λ < hi`` (see module docstring).

    Parameters
    ----------
    op : the operator (its free vertices).
    lo, hi : the value band, ``lo < hi``.
    slice_size : most eigenvalues solved with one shift (one factorization).
    method, tol, backend : passed to :func:`~specgeo.spectrum.eigenbasis` for each slice.

    Returns
    -------
    Basis
        eigenvalues ascending, ``Φᵀ B Φ = I``; ``info["first_index"]`` is the index of the
        first returned eigenvalue in the whole spectrum (0 = the lowest),
        ``info["slices"]`` the (lo, hi, count, shift) of each slice.

    Raises
    ------
    ValueError
        for a band that is empty or not finite.
    ConvergenceError
        when a slice's eigenvalues disagree with its inertia count, or a slice edge is an
        eigenvalue (singular ``L − σB``).

    Example
    -------
    >>> from specgeo.datasets import icosphere
    >>> from specgeo.operators import cotan_laplacian
    >>> band = eigen_band(cotan_laplacian(icosphere(3)), 19.0, 32.0)  # l = 4 and l = 5
    >>> band.k, band.info["first_index"]
    (20, 16)
    """
    if not (np.isfinite(lo) and np.isfinite(hi) and lo < hi):
        raise ValueError(f"need finite lo < hi, got [{lo}, {hi})")
    count, _ = _counter(op)
    first = count(lo)
    parts, report = [], []
    for a, b, m in _slices(count, float(lo), float(hi), slice_size):
        centre = 0.5 * (a + b)
        basis = eigenbasis(op, min(m, len(op.free)), method=method, sigma=centre, tol=tol,
                           backend=backend, zero_tol=0.0)
        vals = basis.eigenvalues
        inside = (vals >= a) & (vals < b)
        if inside.sum() != m:
            raise ConvergenceError(
                f"eigen_band: slice [{a:.6g}, {b:.6g}) holds {m} eigenvalues by inertia but "
                f"{int(inside.sum())} were found there; move the band edges or lower "
                "slice_size")
        parts.append((vals[inside], basis.eigenvectors[:, inside]))
        report.append((a, b, m, centre))
    n = op.n
    vals = np.concatenate([p[0] for p in parts]) if parts else np.zeros(0)
    vecs = np.hstack([p[1] for p in parts]) if parts else np.zeros((n, 0))
    if len(parts) > 1:
        vals, vecs = _rayleigh_ritz(op, vecs)
    info = dict(method="band", lo=float(lo), hi=float(hi), first_index=first, slices=report,
                kind=op.kind, mass_kind=op.mass_kind, boundary=op.boundary)
    out = Basis(vals, vecs, op.mass, info)
    if out.k:
        out.info["max_residual"] = float(out.residuals(op).max())
    return out


def _rayleigh_ritz(op: Operator, vecs: np.ndarray):
    """Ritz pairs of ``L y = λ B y`` on span(vecs): ``H s = λ G s`` with ``G = ΦᵀBΦ``,
    ``H = ΦᵀLΦ`` (B-orthonormal, ascending, sign rule of :func:`fix_signs`)."""
    gram = vecs.T @ (op.mass @ vecs)
    proj = vecs.T @ (op.stiffness @ vecs)
    vals, s = sla.eigh(0.5 * (proj + proj.T), 0.5 * (gram + gram.T))
    out = vecs @ s
    return vals, fix_signs(out, out=out)


def eigen_range(op: Operator, start: int, stop: int, **kwargs) -> Basis:
    """The eigenpairs of indices ``start … stop − 1`` (0 = the lowest) of ``op``.

    The value band is bracketed by Weyl's law ``λ_i ≈ 4π i / A`` (A = total mass) and
    corrected with inertia counts until ``N(lo) ≤ start`` and ``N(hi) ≥ stop``; then
    :func:`eigen_band` solves it and the requested indices are kept.

    Parameters
    ----------
    op : the operator.
    start, stop : index range, ``0 ≤ start < stop ≤`` number of free vertices.
    **kwargs : passed to :func:`eigen_band`.

    Returns
    -------
    Basis
        ``stop − start`` eigenpairs, ``info["first_index"] == start``.

    Raises
    ------
    ValueError
        for an empty or out-of-range index range.
    ConvergenceError
        as :func:`eigen_band`.

    Example
    -------
    >>> from specgeo.datasets import icosphere
    >>> from specgeo.operators import cotan_laplacian
    >>> eigen_range(cotan_laplacian(icosphere(4)), 500, 1000).k
    500
    """
    nfree = len(op.free)
    if not 0 <= start < stop <= nfree:
        raise ValueError(f"need 0 ≤ start < stop ≤ {nfree}, got {start}, {stop}")
    count, mass = _counter(op)
    weyl = 4 * np.pi / mass
    lo = -weyl if start == 0 else 0.9 * weyl * start
    while count(lo) > start:
        lo *= 0.7
    hi = 1.1 * weyl * stop
    while count(hi) < stop:
        hi *= 1.3
    band = eigen_band(op, lo, hi, **kwargs)
    offset = start - band.info["first_index"]
    keep = slice(offset, offset + stop - start)
    info = dict(band.info, first_index=start, lo=lo, hi=hi)
    out = Basis(band.eigenvalues[keep], band.eigenvectors[:, keep], op.mass, info)
    out.info["max_residual"] = float(out.residuals(op).max())
    return out
