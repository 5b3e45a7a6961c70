"""The manifold harmonic transform (MHT; Vallet & Lévy 2008; references §7).

With a B-orthonormal basis ``Φ`` (``ΦᵀBΦ = I``)::

    analysis   f̂_i = ⟨f, φ_i⟩_B = φ_iᵀ B f
    synthesis  f   = Σ_i f̂_i φ_i
    Parseval   ⟨f, g⟩_B = Σ_i f̂_i ĝ_i          (exact with all n eigenpairs)

A vector field (the coordinates of a shape) is three scalar fields side by side: (n, 3) in,
(k, 3) coefficients out.  With k < n eigenpairs ``Φ Φᵀ B`` is the B-orthogonal projector on
the first k harmonics, so the reconstruction from the first k coefficients is the best
approximation in the B-norm by k harmonics (k = 3, 20, 50, … as in [Zhong], Fig. 3.1).
"""

from __future__ import annotations

import numpy as np

from ..errors import InputError
from ..spectrum import Basis
from ._common import basis_of, check_k, coordinates, like


def _field(basis: Basis, f) -> np.ndarray:
    if not isinstance(basis, Basis):
        raise TypeError(f"expected a Basis, got {type(basis).__name__}")
    f = np.asarray(f, dtype=np.float64)
    if f.ndim not in (1, 2) or f.shape[0] != basis.n:
        raise InputError(f"f must be (n,) or (n, c) with n = {basis.n}, got {f.shape}")
    if not np.isfinite(f).all():
        raise InputError("f contains non-finite values")
    return f


def analysis(basis: Basis, f) -> np.ndarray:
    """MHT coefficients ``f̂ = Φᵀ B f`` (the manifold harmonic transform; Vallet & Lévy,
    "Spectral geometry processing with manifold harmonics", Eurographics 2008).

    Parameters
    ----------
    basis : Basis
    f : (n,) or (n, c) array_like

    Returns
    -------
    (k,) or (k, c) ndarray
    """
    return basis.project(_field(basis, f))


def synthesis(basis: Basis, coefficients, k: int | None = None) -> np.ndarray:
    """Inverse MHT ``Σ_{i<k} f̂_i φ_i``.

    Parameters
    ----------
    basis : Basis
    coefficients : (k,) or (k, c) array_like
    k : int, optional
        Coefficients used (default: all).

    Returns
    -------
    (n,) or (n, c) ndarray

    Raises
    ------
    InputError
        If the coefficients do not fit the basis or ``k`` is out of range.
    """
    c = np.asarray(coefficients, dtype=np.float64)
    if c.ndim not in (1, 2) or c.shape[0] != basis.k:
        raise InputError(f"coefficients must be (k,) or (k, c) with k = {basis.k}, got {c.shape}")
    k = basis.k if k is None else check_k(k)
    if k > basis.k:
        raise InputError(f"k = {k} exceeds the {basis.k} eigenpairs of the basis")
    return basis.eigenvectors[:, :k] @ c[:k]


def band_energy(basis: Basis, f, bands=None) -> np.ndarray:
    """Energy ``Σ_{i∈band} |f̂_i|²`` per band (summed over the c components of a field).
    The total is ``‖P_k f‖²_B``, which equals ``‖f‖²_B`` when the basis is complete (Parseval).

    Parameters
    ----------
    basis : Basis
    f : (n,) or (n, c) array_like
    bands : None, int or sequence of int
        ``None``: one value per eigenpair (k,); an int b: b bands of (nearly) equal index
        width; a sequence of increasing index edges ``[e₀ = 0, …, e_b = k]``.

    Returns
    -------
    ndarray
        One energy per band.

    Raises
    ------
    InputError
        On bad band edges.
    """
    coef = analysis(basis, f).reshape(basis.k, -1)
    per = np.einsum("ic,ic->i", coef, coef)
    if bands is None:
        return per
    if np.isscalar(bands):
        b = check_k(bands, "bands")
        if b > basis.k:
            raise InputError(f"{b} bands for {basis.k} eigenpairs")
        edges = np.linspace(0, basis.k, b + 1).round().astype(int)
    else:
        edges = np.asarray(bands)
        if (edges.ndim != 1 or len(edges) < 2 or edges.dtype.kind not in "iu" or edges[0] != 0
                or edges[-1] != basis.k or np.any(np.diff(edges) <= 0)):
            raise InputError(f"bands must be increasing integer edges from 0 to {basis.k}, "
                             f"got {bands!r}")
    return np.add.reduceat(per, edges[:-1])


def reconstruct(shape, k: int, basis: Basis | None = None):
    """The shape rebuilt from the first ``k`` MHT coefficients of its coordinates,
    ``X_k = Φ_k Φ_kᵀ B X``.

    Parameters
    ----------
    shape : Mesh or (n, 3) array_like
    k : int
    basis : Basis, optional
        Default: the cotangent (FEM mass) eigenbasis of the mesh.

    Returns
    -------
    Mesh or (n, 3) ndarray
        A Mesh with the same faces if ``shape`` is a Mesh.

    Raises
    ------
    InputError
        If ``k`` exceeds the basis or the basis does not fit the shape.
    """
    k = check_k(k)
    b = basis_of(shape, k, basis)
    x = coordinates(shape, b.n)
    return like(shape, b.synthesize(b.project(x)), b)


def reconstruction_error(shape, ks, basis: Basis) -> np.ndarray:
    """RMS error ``‖X − X_k‖_B / √A`` (a length; A = total mass) of the reconstruction from
    the
    first k coefficients, for each k of ``ks``; zero, to rounding, with a complete basis.

    Parameters
    ----------
    shape : Mesh or (n, 3) array_like
    ks : sequence of int
    basis : Basis

    Returns
    -------
    (len(ks),) ndarray

    Raises
    ------
    InputError
        If a k exceeds the basis or the basis does not fit the shape.
    """
    x = coordinates(shape, basis.n)
    ks = [check_k(k) for k in np.atleast_1d(ks)]
    if max(ks) > basis.k:
        raise InputError(f"k = {max(ks)} exceeds the {basis.k} eigenpairs of the basis")
    coef = basis.project(x)
    area = float(basis.mass.sum())
    out = np.empty(len(ks))
    for j, k in enumerate(ks):
        r = x - basis.eigenvectors[:, :k] @ coef[:k]
        out[j] = np.sqrt(max(float(np.einsum("ic,ic->", r, basis.mass @ r)), 0.0) / area)
    return out


__all__ = ["analysis", "synthesis", "band_energy", "reconstruct", "reconstruction_error"]
