"""The truncated spectral evaluator: a :class:`~specgeo.filters.SpectralFilter` applied
through the first k eigenpairs of a :class:`~specgeo.spectrum.Basis` (references §3).

With ``Φ`` the (n, k) eigenvectors, ``Λ`` the eigenvalues and ``B`` the mass matrix:

* ``apply``       ``g(L̃) f = Φ g(Λ) Φᵀ B f``
* ``kernel_rows`` ``K_g(p, ·) = Σ_i g(λ_i) φ_i(p) φ_i(·)`` — with ``g = heat(t)`` the heat
  kernel, which integrates to 1 (``∫ K_t(p, y) dB(y) = 1``) on a closed mesh
* ``kernel``      the full (n, n) matrix of ``K_g(x, y)`` (small meshes)
* ``diagonal``    ``K_g(x, x) = Σ_i g(λ_i) φ_i(x)²`` (HKS, WKS… are diagonals)
* ``embedding``   ``x ↦ (g(λ_i) φ_i(x))_i``

Exact (to rounding) when the basis holds all n eigenpairs; otherwise the error is the
filter's mass beyond λ_k, which is why small heat times need spectrum-free evaluators
(:mod:`specgeo.kernels`).  A bank of q filters adds a trailing axis of length q.

``start`` skips the leading eigenpairs: ``start=basis_zero_modes(basis)`` drops the constant
eigenfunctions, as descriptors do by default.
"""

from __future__ import annotations

import numpy as np

from ..filters import SpectralFilter
from ..spectrum.basis import Basis

#: the largest n for which :func:`kernel` builds a dense (n, n) matrix
DENSE_KERNEL_LIMIT = 20000


def zero_modes(basis: Basis) -> int:
    """The number of leading zero eigenvalues (constant eigenfunctions, one per component
    of a Neumann problem); the eigensolver clamps them to exactly 0.

    Parameters
    ----------
    basis : Basis
        The eigenbasis (its ``info["n_zero"]`` when recorded, else the count of exact 0s).

    Returns
    -------
    int
        The number of zero modes.
    """
    return int(basis.info.get("n_zero", np.count_nonzero(basis.eigenvalues == 0.0)))


def _parts(basis: Basis, g, start: int):
    if not isinstance(basis, Basis):
        raise TypeError(f"the truncated evaluator needs a Basis, got {type(basis).__name__}")
    if not 0 <= start < basis.k:
        raise ValueError(f"start must be in [0, {basis.k}), got {start}")
    g = SpectralFilter.wrap(g)
    lam = basis.eigenvalues[start:]
    return g, basis.eigenvectors[:, start:], g(lam)


def _points(basis: Basis, points) -> np.ndarray:
    p = np.atleast_1d(np.asarray(points))
    if p.dtype.kind not in "iu" or p.ndim != 1:
        raise ValueError("points must be vertex indices (an int or a 1-D int array)")
    if len(p) and (p.min() < 0 or p.max() >= basis.n):
        raise IndexError(f"vertex index out of range [0, {basis.n}): {p[(p < 0) | (p >= basis.n)][:5]}")
    return p


def apply(basis: Basis, g, f, start: int = 0) -> np.ndarray:
    """``g(L̃) f = Φ g(Λ) Φᵀ B f`` for (n,) or (n, c) functions ``f``.

    Parameters
    ----------
    basis : Basis
        The eigenpairs (Φ, Λ) and the mass B.
    g : SpectralFilter or callable
        The filter ``g(λ)``, or a bank of q.
    start : int, default 0
        Leave out the first ``start`` eigenpairs (e.g. :func:`zero_modes`), in [0, k).
    f : array_like, shape (n,) or (n, c)
        The function(s), real or complex.

    Returns
    -------
    numpy.ndarray
        (n,) / (n, c) for a single filter, (n, q) / (n, c, q) for a bank of q; complex
        when the filter (e.g. :func:`~specgeo.filters.schrodinger`) or ``f`` is.

    Raises
    ------
    TypeError
        ``basis`` is not a Basis.
    ValueError
        ``start`` out of range, or ``f`` of the wrong shape.
    """
    g, phi, w = _parts(basis, g, start)
    f = np.asarray(f)
    f = f.astype(np.complex128 if np.iscomplexobj(f) else np.float64, copy=False)
    if f.shape[0] != basis.n or f.ndim > 2:
        raise ValueError(f"f must be (n,) or (n, c) with n = {basis.n}, got {f.shape}")
    coef = phi.T @ (basis.mass @ f)                      # (k,) or (k, c)
    if not g.is_bank:
        return phi @ (w.reshape(w.shape + (1,) * (coef.ndim - 1)) * coef)
    scaled = coef[..., None] * (w if coef.ndim == 1 else w[:, None, :])  # (k, [c,] q)
    return np.tensordot(phi, scaled, axes=(1, 0))


def kernel_rows(basis: Basis, g, points, start: int = 0) -> np.ndarray:
    """Rows ``K_g(p, ·)`` for vertex indices ``points``: (len(points), n), or
    (len(points), n, q) for a bank; a scalar ``points`` gives (n,) / (n, q).

    Parameters
    ----------
    basis : Basis
        The eigenpairs (Φ, Λ) and the mass B.
    g : SpectralFilter or callable
        The filter ``g(λ)``, or a bank of q.
    start : int, default 0
        Leave out the first ``start`` eigenpairs (e.g. :func:`zero_modes`), in [0, k).
    points : int or array_like of int, shape (P,)
        Vertex indices.

    Returns
    -------
    numpy.ndarray
        ``K_g(p, x) = Σ_i g(λ_i) φ_i(p) φ_i(x)``, shapes as above.

    Raises
    ------
    TypeError
        ``basis`` is not a Basis.
    ValueError
        ``start`` out of range, or ``points`` not integer indices.
    IndexError
        A vertex index out of range.
    """
    g, phi, w = _parts(basis, g, start)
    p = _points(basis, points)
    left = phi[p]                                         # (P, k)
    if g.is_bank:
        out = np.einsum("pk,nk,kq->pnq", left, phi, w, optimize=True)
    else:
        out = (left * w) @ phi.T
    return out[0] if np.ndim(points) == 0 else out


def kernel(basis: Basis, g, start: int = 0) -> np.ndarray:
    """The dense (n, n) matrix ``K_g(x, y) = Σ_i g(λ_i) φ_i(x) φ_i(y)`` (single filters,
    n ≤ DENSE_KERNEL_LIMIT = 20 000).

    Parameters
    ----------
    basis : Basis
        The eigenpairs (Φ, Λ) and the mass B.
    g : SpectralFilter or callable
        The filter ``g(λ)`` (one filter).
    start : int, default 0
        Leave out the first ``start`` eigenpairs (e.g. :func:`zero_modes`), in [0, k).

    Returns
    -------
    numpy.ndarray, shape (n, n)
        The symmetric kernel matrix.

    Raises
    ------
    TypeError
        ``basis`` is not a Basis.
    ValueError
        ``start`` out of range, a bank, or n above the limit (use :func:`kernel_rows`).
    """
    g, phi, w = _parts(basis, g, start)
    if g.is_bank:
        raise ValueError("kernel() takes a single filter; index the bank (g[j])")
    if basis.n > DENSE_KERNEL_LIMIT:
        raise ValueError(f"a dense kernel of {basis.n} vertices is too large; use "
                         "kernel_rows() or apply()")
    return (phi * w) @ phi.T


def diagonal(basis: Basis, g, start: int = 0) -> np.ndarray:
    """``K_g(x, x) = Σ_i g(λ_i) φ_i(x)²``: (n,), or (n, q) for a bank.

    Parameters
    ----------
    basis : Basis
        The eigenpairs (Φ, Λ) and the mass B.
    g : SpectralFilter or callable
        The filter ``g(λ)``, or a bank of q.
    start : int, default 0
        Leave out the first ``start`` eigenpairs (e.g. :func:`zero_modes`), in [0, k).

    Returns
    -------
    numpy.ndarray, shape (n,) or (n, q)
        The kernel's diagonal (for heat: the heat kernel signature at time t).

    Raises
    ------
    TypeError
        ``basis`` is not a Basis.
    ValueError
        ``start`` out of range.
    """
    g, phi, w = _parts(basis, g, start)
    return (phi * phi) @ w


def embedding(basis: Basis, g, start: int = 0) -> np.ndarray:
    """``x ↦ (g(λ_i) φ_i(x))_i`` as an (n, k − start) array (single filters); Euclidean
    distances in it are the spectral distances of ``g``.

    Parameters
    ----------
    basis : Basis
        The eigenpairs (Φ, Λ) and the mass B.
    g : SpectralFilter or callable
        The filter ``g(λ)`` (one filter).
    start : int, default 0
        Leave out the first ``start`` eigenpairs (e.g. :func:`zero_modes`), in [0, k).

    Returns
    -------
    numpy.ndarray, shape (n, k − start)
        The embedding coordinates.

    Raises
    ------
    TypeError
        ``basis`` is not a Basis.
    ValueError
        ``start`` out of range, or a bank.
    """
    g, phi, w = _parts(basis, g, start)
    if g.is_bank:
        raise ValueError("embedding() takes a single filter; index the bank (g[j])")
    return phi * w
