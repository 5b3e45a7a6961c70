"""Spread-spectrum watermarking in the mesh spectrum (Ohbuchi, Takahashi, Miyazawa & Mukaiyama
2001/2002, "Watermarking 3D polygonal meshes in the mesh spectral domain"; references §7).

The coordinates are expanded in the combinatorial-Laplacian basis of the connectivity
(orthonormal, rebuilt by the detector from the faces; see
:func:`~specgeo.processing.compression.combinatorial_basis`).  Each bit ``b_j ∈ {0, 1}``,
as a symbol ``a_j = ±1``, is spread over ``r`` consecutive coefficients of the band
``[start, stop)`` (``r = (stop − start) // n_bits``) and the three coordinates, with a
pseudo-random chip sequence ``p ∈ {±1}`` drawn from ``key``::

    embed    X̂'_{i,c} = X̂_{i,c} + α a_j p_{i,c}            (i in the chips of bit j)
    detect   q_j = Σ_{i,c} (X̂''_{i,c} − X̂_{i,c}) p_{i,c},   b_j = [q_j > 0]

The detector is *non-blind*: it needs the original shape (Ohbuchi's scheme).  Because the
basis is orthonormal, the embedding moves the vertices by exactly
``RMS = α √(3 r n_bits / n)``, and additive i.i.d. noise of deviation σ per coordinate
flips a bit with probability ``Φ(−α √(3r) / σ)`` — the numbers the tests check.  Low
bands survive smoothing, which damps high frequencies; the measured robustness is in
docs/processing.md.  Attacks that change the connectivity (remeshing, simplification) are
out of scope.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from ..errors import InputError
from ..mesh.core import Mesh
from ..spectrum import Basis
from ._common import check_k, coordinates
from .compression import combinatorial_basis


def _layout(mesh: Mesh, n_bits: int, band, basis: Basis | None):
    if not isinstance(mesh, Mesh):
        raise TypeError(f"expected a Mesh, got {type(mesh).__name__}")
    n_bits = check_k(n_bits, "number of bits")
    start, stop = (1, min(mesh.n_vertices, 1 + 8 * n_bits)) if band is None else band
    start, stop = check_k(start, "band start", low=0), check_k(stop, "band stop")
    r = (stop - start) // n_bits
    if r < 1 or stop > mesh.n_vertices:
        raise InputError(f"band [{start}, {stop}) cannot carry {n_bits} bits on a mesh of "
                         f"{mesh.n_vertices} vertices (need at least one coefficient per bit)")
    basis = combinatorial_basis(mesh, stop) if basis is None else basis
    if basis.n != mesh.n_vertices or basis.k < stop:
        raise InputError(f"the basis must hold {stop} eigenpairs on {mesh.n_vertices} vertices")
    return n_bits, start, r, basis


def _chips(key: int, n_bits: int, r: int) -> np.ndarray:
    return np.random.default_rng(key).choice([-1.0, 1.0], size=(n_bits * r, 3))


class Detection(NamedTuple):
    """The result of :func:`detect_watermark` (unpacks as ``bits, q = …``).

    Attributes
    ----------
    bits : (n_bits,) ndarray of int
        The detected bits.
    correlation : (n_bits,) ndarray
        ``q_j`` of each bit, as a length.
    """

    bits: np.ndarray
    correlation: np.ndarray


def embed_watermark(mesh: Mesh, bits, *, key: int = 0, strength: float = 1e-3, band=None,
                    basis: Basis | None = None) -> Mesh:
    """A mesh with bits embedded in its spectral coefficients (module docstring) (Ohbuchi,
    Takahashi, Miyazawa & Mukaiyama, "Watermarking 3D polygonal meshes in the mesh spectral
    domain", Graphics Interface 2001).

    Parameters
    ----------
    mesh : Mesh
    bits : sequence of 0/1
    key : int
        The seed of the spreading sequence.
    strength : float
        α relative to the bounding-box diagonal.
    band : (start, stop), optional
        Coefficient indices (default ``(1, 1 + 8·n_bits)``, after the centroid coefficient).
    basis : Basis, optional
        Default: the combinatorial basis of the mesh.

    Returns
    -------
    Mesh

    Raises
    ------
    InputError
        On bits that are not 0/1, a band too small for them, or a non-positive strength.
    """
    b = np.asarray(bits)
    if b.ndim != 1 or not np.isin(b, (0, 1)).all():
        raise InputError("bits must be a 1-D sequence of 0s and 1s")
    if not (np.isfinite(strength) and strength > 0):
        raise InputError(f"strength must be finite and positive, got {strength}")
    n_bits, start, r, basis = _layout(mesh, len(b), band, basis)
    alpha = strength * float(np.linalg.norm(np.ptp(mesh.vertices, axis=0)))
    delta = np.zeros((basis.k, 3))
    symbols = np.repeat(2.0 * b - 1.0, r)[:, None]
    delta[start:start + n_bits * r] = alpha * symbols * _chips(key, n_bits, r)
    return Mesh(mesh.vertices + basis.synthesize(delta), mesh.faces)


def detect_watermark(original: Mesh, suspect, n_bits: int, *, key: int = 0, band=None,
                     basis: Basis | None = None) -> Detection:
    """The bits hidden in ``suspect`` and the correlation of each (Ohbuchi, Takahashi,
    Miyazawa & Mukaiyama, "Watermarking 3D polygonal meshes in the mesh spectral domain",
    Graphics Interface 2001).

    Parameters
    ----------
    original : Mesh
        The unmarked mesh.
    suspect : Mesh or (n, 3) array_like
        Coordinates on the connectivity of ``original``.
    n_bits : int
    key, band, basis
        As for :func:`embed_watermark`.

    Returns
    -------
    Detection
        ``(bits, correlation)``: the (n_bits,) detected bits and each one's correlation
        ``q_j``, as a length (divide by ``3rα`` for 1 = intact).
    """
    n_bits, start, r, basis = _layout(original, n_bits, band, basis)
    x = coordinates(suspect, original.n_vertices)
    d = basis.project(x - original.vertices)[start:start + n_bits * r]
    q = (d * _chips(key, n_bits, r)).reshape(n_bits, r * 3).sum(axis=1)
    return Detection((q > 0).astype(np.int64), q)


def bit_error_rate(a, b) -> float:
    """Fraction of differing bits between two equal-length bit sequences.

    Parameters
    ----------
    a, b : array_like of 0/1

    Returns
    -------
    float

    Raises
    ------
    InputError
        If the lengths differ.
    """
    a, b = np.asarray(a), np.asarray(b)
    if a.shape != b.shape or a.ndim != 1:
        raise InputError(f"bit sequences must be 1-D and equal in length, got {a.shape}, {b.shape}")
    return float(np.mean(a != b))


__all__ = ["embed_watermark", "detect_watermark", "bit_error_rate"]
