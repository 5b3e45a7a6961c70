"""Spectral geometry compression (Karni & Gotsman 2000) and high-pass quantization of
differential coordinates (Sorkine, Cohen-Or & Toledo 2003; references §7).

**Karni–Gotsman.**  The coordinates ``X`` (n, 3) are expanded in the eigenvectors of the
*combinatorial* Laplacian ``L = D − A`` (B = I), which depends on the connectivity alone —
so the decoder rebuilds the very same basis from the faces, with no geometry.  Only the first
k coefficients ``X̂ = Φ_kᵀ X`` are kept, each quantized uniformly to b bits; the decoded
shape is ``Φ_k X̂_q``.  Since Φ is orthonormal, the vertex error is
``‖X − X'‖²_F = ‖(I − Φ_kΦ_kᵀ)X‖²_F + ‖X̂ − X̂_q‖²_F`` (truncation plus quantization).

Coefficients decay with their index, so they are quantized per band (indices ``[0, 1)``,
``[1, 2)``, ``[2, 4)``, ``[4, 8)``, … per coordinate), each band on its own ``[lo, hi]``
grid of ``2^b − 1`` steps.  The first band holds the centroid coefficient alone; its grid is
one point, so it is kept exactly.

The basis must be reproducible: eigenvectors of a repeated eigenvalue (symmetric
connectivity) are only defined up to a rotation, so each cluster of equal eigenvalues is put
in a canonical form (greedy pivoted QR of its rows, see :func:`combinatorial_basis`) and each
vector gets the library's sign rule.

**File format** (little-endian), version 1::

    "SGKG"  u8 version  u8 bits  u16 0  u32 n_vertices  u32 n_faces  u32 k  u32 len(faces)
    xz(u32 faces, (m, 3))  f64 ranges (bands, 3, 2)  packed b-bit coefficients (k, 3)
    u32 CRC-32 of all the preceding bytes

The connectivity block is the faces compressed by LZMA (xz, preset 9e): about 21 bits per
face, which dominates the file at low geometry rates — a dedicated connectivity coder
(Edgebreaker, at most 2 bits per face) is not part of this format.  A file that fails any
check raises :class:`CompressedFormatError` (a :class:`~specgeo.errors.MeshFormatError`)
naming the problem.

**High-pass quantization** (:func:`highpass_quantization`): quantize ``δ = L_u X``
(``L_u = I − D⁻¹A``) instead of X, plus a few anchor vertices; the decoder solves the
least-squares system ``[L_u; I_A] X = [δ_q; X_A]``.  The error then lies mostly in the low
frequencies, which the eye forgives ([Zhong] §3.1).
"""

from __future__ import annotations

import lzma
import struct
import zlib
from typing import NamedTuple
from pathlib import Path

import numpy as np
import scipy.sparse as sp

from .._deprecation import deprecated_signature
from ..errors import CompressedFormatError, InputError, MeshError
from ..io_safety import atomic_write
from ..linalg import factorize
from ..mesh.core import Mesh
from ..operators.graph import graph_laplacian
from ..spectrum import Basis, eigenbasis
from ._common import check_k, coordinates

MAGIC = b"SGKG"
VERSION = 1
_HEAD = struct.Struct("<4sBBHIIII")
MAX_BITS = 32
#: largest accepted LZMA expansion of the connectivity block (decoded bytes / stored bytes).
#: Measured: 3.9–5.0 on TOSCA, FAUST and camel meshes, 7.2 on an icosphere, 12.0 on a
#: row-major regular grid; a crafted block of repeated faces reaches 6 400.
MAX_FACE_RATIO = 64
#: default bound on the working memory of :func:`decode` (bytes), see :func:`decode_memory`
MAX_MEMORY = 4 * 2**30
#: memory limit of the LZMA decoder (its dictionary; the encoder's is at most 64 MiB)
LZMA_MEMLIMIT = 80 * 2**20
#: eigenvalues closer than this (relative to the largest one computed) form one cluster
CLUSTER_TOL = 1e-8


# ------------------------------------------------------------------------- the basis
def _canonical(vectors: np.ndarray) -> np.ndarray:
    """A canonical orthonormal basis of span(vectors) (n, m): greedy pivoted QR of the rows
    —
    pivot the vertex whose row is longest (ties within 1e-6: the lowest index), take the
    direction of that row, deflate; each new vector is positive at its pivot."""
    A = vectors.T.copy()                                   # (m, n)
    Q = np.empty((A.shape[0], A.shape[0]))
    for s in range(A.shape[0]):
        norms = np.einsum("ij,ij->j", A, A)
        j = int(np.argmax(norms >= norms.max() * (1 - 1e-6)))
        q = A[:, j] / np.sqrt(norms[j])
        Q[:, s] = q
        A -= np.outer(q, q @ A)
    return vectors @ Q


@deprecated_signature(keyword_only=("method",))
def combinatorial_basis(mesh: Mesh, k: int, *, method: str = "auto") -> Basis:
    """The first k eigenpairs of the combinatorial Laplacian ``D − A`` of the mesh
    connectivity,
    reproducible: canonical inside clusters of equal eigenvalues, so the eigensolver
    ``method`` of :func:`~specgeo.spectrum.eigenbasis` does not matter.

    Parameters
    ----------
    mesh : Mesh
    k : int
        Eigenpairs, in ``[1, n]``.
    method : str
        The eigensolver (:func:`~specgeo.spectrum.eigenbasis`).

    Returns
    -------
    Basis

    Raises
    ------
    InputError
        If ``k`` is out of range.
    MeshError
        If the mesh has unreferenced vertices (no connectivity to encode them).
    """
    if not mesh.referenced.all():
        raise MeshError(f"{int((~mesh.referenced).sum())} vertices are in no face; remove them "
                        "first (specgeo.mesh.repair): the connectivity cannot place them")
    n = mesh.n_vertices
    k = check_k(k)
    if k > n:
        raise InputError(f"k = {k} exceeds the {n} vertices")
    op = graph_laplacian(mesh)
    guard = max(8, k // 10)
    while True:
        want = min(n, k + guard)
        basis = eigenbasis(op, want, method=method)
        lam, phi = basis.eigenvalues, basis.eigenvectors.copy()
        tol = CLUSTER_TOL * max(float(lam[-1]), 1.0)
        starts = np.flatnonzero(np.r_[True, np.diff(lam) > tol])
        stops = np.r_[starts[1:], want]
        last = int(np.searchsorted(starts, k - 1, side="right") - 1)
        if stops[last] < want or want == n:
            break
        guard *= 2                                          # the k-th cluster is cut off
    for a, b in zip(starts[:last + 1], stops[:last + 1]):
        if b - a > 1:
            phi[:, a:b] = _canonical(phi[:, a:b])
    return Basis(lam[:k], phi[:, :k], op.mass, {**basis.info, "canonical_clusters": True})


# ---------------------------------------------------------------- quantization, bits
def _bands(k: int) -> np.ndarray:
    """Band edges 0, 1, 2, 4, 8, …, k."""
    e = [0, 1]
    while e[-1] < k:
        e.append(min(2 * e[-1], k))
    return np.array(e)


def _check_bits(bits) -> int:
    b = check_k(bits, "bits")
    if b > MAX_BITS:
        raise InputError(f"bits must be ≤ {MAX_BITS}, got {b}")
    return b


def _grid(values: np.ndarray, bits: int, edges: np.ndarray):
    """Per-band, per-column ranges (bands, c, 2) and the b-bit integers of ``values`` (k,
    c)."""
    ranges = np.stack([np.stack([values[a:b].min(0), values[a:b].max(0)], -1)
                       for a, b in zip(edges[:-1], edges[1:])])
    return ranges, _quantize(values, bits, edges, ranges)


def _steps(bits, edges, ranges):
    """lo and step per row (k, c) from the band ranges."""
    reps = np.diff(edges)
    lo = np.repeat(ranges[..., 0], reps, axis=0)
    step = np.repeat(ranges[..., 1] - ranges[..., 0], reps, axis=0) / (2.0**bits - 1)
    return lo, step


def _quantize(values, bits, edges, ranges):
    lo, step = _steps(bits, edges, ranges)
    q = np.divide(values - lo, step, out=np.zeros_like(values), where=step > 0)
    return np.clip(np.rint(q), 0, 2**bits - 1).astype(np.uint64)


def _dequantize(q, bits, edges, ranges):
    lo, step = _steps(bits, edges, ranges)
    return lo + q * step


def _pack(q: np.ndarray, bits: int) -> bytes:
    b = ((q.ravel()[:, None] >> np.arange(bits, dtype=np.uint64)) & np.uint64(1)).astype(np.uint8)
    return np.packbits(b.ravel(), bitorder="little").tobytes()


def _unpack(data: bytes, count: int, bits: int) -> np.ndarray:
    b = np.unpackbits(np.frombuffer(data, np.uint8), bitorder="little", count=count * bits)
    return (b.reshape(count, bits).astype(np.uint64) << np.arange(bits, dtype=np.uint64)).sum(1)


def quantize_coordinates(vertices, bits: int) -> np.ndarray:
    """Plain coordinate quantization: each axis on a uniform ``2^b − 1``-step grid over the
    bounding box (the baseline of the rate–distortion comparison, ``3b`` bits per vertex).

    Parameters
    ----------
    vertices : (n, 3) array_like
    bits : int

    Returns
    -------
    (n, 3) ndarray
        The dequantized coordinates.
    """
    x = coordinates(vertices)
    bits = _check_bits(bits)
    edges = np.array([0, len(x)])
    ranges, q = _grid(x, bits, edges)
    return _dequantize(q, bits, edges, ranges)


# -------------------------------------------------------------------- encode, decode
def encode(mesh: Mesh, k: int, bits: int, basis: Basis | None = None) -> bytes:
    """The Karni–Gotsman byte string of a mesh (Karni & Gotsman, "Spectral compression of
    mesh geometry", SIGGRAPH 2000): the faces and k spectral coefficients of
    the coordinates quantized to ``bits`` bits.

    Parameters
    ----------
    mesh : Mesh
    k : int
        Coefficients kept.
    bits : int
        Bits per coefficient, in [1, 32].
    basis : Basis, optional
        :func:`combinatorial_basis` of the mesh (computed if not given).

    Returns
    -------
    bytes

    Raises
    ------
    InputError
        On ``k`` or ``bits`` out of range.
    """
    if not isinstance(mesh, Mesh):
        raise TypeError(f"expected a Mesh, got {type(mesh).__name__}")
    bits, k = _check_bits(bits), check_k(k)
    basis = combinatorial_basis(mesh, k) if basis is None else basis.truncate(k)
    coef = basis.project(mesh.vertices)                    # B = I: Φᵀ X
    edges = _bands(k)
    ranges, q = _grid(coef, bits, edges)
    faces = _deflate(mesh.faces.astype("<u4").tobytes())
    body = (_HEAD.pack(MAGIC, VERSION, bits, 0, mesh.n_vertices, mesh.n_faces, k, len(faces))
            + faces + ranges.astype("<f8").tobytes() + _pack(q, bits))
    return body + struct.pack("<I", zlib.crc32(body))


def _deflate(raw: bytes) -> bytes:
    """xz (LZMA2, preset 9e) with the dictionary no larger than the data: the same bytes
    out as the 64 MiB preset dictionary, but the decoder allocates only what it needs."""
    dict_size = min(max(len(raw), 4096), 64 * 2**20)
    return lzma.compress(raw, filters=[{"id": lzma.FILTER_LZMA2, "dict_size": dict_size,
                                        "preset": 9 | lzma.PRESET_EXTREME}])


def _fail(source, problem):
    raise CompressedFormatError(source, problem)


def decode_memory(n: int, m: int, k: int) -> int:
    """Estimated peak working memory (bytes) of decoding n vertices, m faces and k
    coefficients: the faces (u32 and int64), the vertices, and the eigensolver (dense
    ``8n²`` twice below the dense limit, else about four blocks of ``k + guard``
    vectors)."""
    guard = max(8, k // 10)
    solver = 16 * n * n if n <= 1500 else 32 * n * (k + 2 * guard)
    return 36 * m + 48 * n + solver


def _inflate(block: bytes, size: int, source) -> bytes:
    """LZMA-decode ``block`` to exactly ``size`` bytes, never producing more than size +
    1."""
    dec = lzma.LZMADecompressor(memlimit=LZMA_MEMLIMIT)  # bounds the dictionary, too
    try:
        out = dec.decompress(block, max_length=size + 1)
    except lzma.LZMAError as exc:
        _fail(source, f"connectivity block does not decompress ({exc})")
    if len(out) != size or not dec.eof or dec.unused_data:
        _fail(source, f"connectivity block does not match the header ({len(out)}"
                      f"{'+' if len(out) > size else ''} bytes for {size // 12} faces, "
                      f"{'complete' if dec.eof else 'incomplete'} stream)")
    return out


@deprecated_signature(keyword_only=("source", "max_memory"))
def decode(data: bytes, *, source="<bytes>", max_memory: int = MAX_MEMORY) -> Mesh:
    """The Mesh encoded in ``data`` (the basis is rebuilt from the connectivity).

    Hostile input is refused before any allocation it controls: the magic, version and
    CRC-32; every header count against the file size (the byte length is exact) and the
    format's limits (1 ≤ bits ≤ 32, 1 ≤ k ≤ n ≤ 3m — every vertex is in a face —, an LZMA
    expansion of at most :data:`MAX_FACE_RATIO`, a working memory :func:`decode_memory` ≤
    ``max_memory``); LZMA is decoded with a bounded output size.

    Parameters
    ----------
    data : bytes
    source : str
        The name used in error messages (a file name).
    max_memory : int
        Bytes of working memory the decoder may use.

    Returns
    -------
    Mesh

    Raises
    ------
    CompressedFormatError
        For every input that is not a decodable file; never another exception type.
    """
    data = bytes(data)
    if len(data) < _HEAD.size + 4 or data[:4] != MAGIC:
        _fail(source, "not a specgeo compressed-geometry file (bad magic)")
    magic, version, bits, _, n, m, k, flen = _HEAD.unpack_from(data)
    if version != VERSION:
        _fail(source, f"unsupported version {version} (this reader knows {VERSION})")
    if struct.unpack("<I", data[-4:])[0] != zlib.crc32(data[:-4]):
        _fail(source, "checksum mismatch: the file is corrupt or truncated")
    if not (1 <= bits <= MAX_BITS and 1 <= k <= n <= 3 * m and flen >= 1):
        _fail(source, f"invalid header (bits={bits}, k={k}, n={n}, faces={m}, "
                      f"connectivity={flen} bytes)")
    edges = _bands(k)
    nr = (len(edges) - 1) * 6 * 8
    nq = -(-3 * k * bits // 8)
    if len(data) != _HEAD.size + flen + nr + nq + 4:
        _fail(source, f"length {len(data)} does not match the header")
    if 12 * m > MAX_FACE_RATIO * flen:
        _fail(source, f"{m} faces cannot come from a {flen}-byte connectivity block (LZMA "
                      f"expansion {12 * m / flen:.0f} > {MAX_FACE_RATIO})")
    need = decode_memory(n, m, k)
    if need > max_memory:
        _fail(source, f"decoding {n} vertices, {m} faces, k={k} needs about "
                      f"{need / 2**30:.1f} GiB, more than max_memory = "
                      f"{max_memory / 2**30:.1f} GiB")
    pos = _HEAD.size
    faces = np.frombuffer(_inflate(data[pos:pos + flen], 12 * m, source), "<u4")
    if faces.max() >= n or np.count_nonzero(np.bincount(faces, minlength=n)) != n:
        _fail(source, "connectivity block does not match the header (a face index out of "
                      f"range, or a vertex of the {n} in no face)")
    pos += flen
    ranges = np.frombuffer(data[pos:pos + nr], "<f8").reshape(-1, 3, 2)
    if not (np.isfinite(ranges).all() and (ranges[..., 0] <= ranges[..., 1]).all()):
        _fail(source, "coefficient ranges are not finite, ascending pairs")
    q = _unpack(data[pos + nr:pos + nr + nq], 3 * k, bits).reshape(k, 3)
    try:
        skeleton = Mesh(np.zeros((n, 3)), faces.reshape(m, 3).astype(np.int64))
        basis = combinatorial_basis(skeleton, k)
        with np.errstate(over="ignore", invalid="ignore"):
            vertices = basis.synthesize(_dequantize(q, bits, edges, ranges))
        return Mesh(vertices, skeleton.faces)
    except (ValueError, RuntimeError, ArithmeticError) as exc:  # MeshError, ConvergenceError
        _fail(source, f"invalid connectivity or coefficients: {type(exc).__name__}: {exc}")


def compress(mesh: Mesh, path, k: int, bits: int = 8, basis: Basis | None = None) -> int:
    """Write the Karni–Gotsman encoding of a mesh to a file (atomically).

    Parameters
    ----------
    mesh : Mesh
    path : str or Path
    k : int
        Coefficients kept.
    bits : int
        Bits per coefficient.
    basis : Basis, optional
        As in :func:`encode`.

    Returns
    -------
    int
        The file size in bytes.

    Raises
    ------
    InputError
        As :func:`encode`.
    """
    data = encode(mesh, k, bits, basis)
    path = Path(path)
    path.parent.mkdir(parents=True, exist_ok=True)
    with atomic_write(path) as fh:
        fh.write(data)
    return len(data)


@deprecated_signature(keyword_only=("max_memory",))
def decompress(path, *, max_memory: int = MAX_MEMORY) -> Mesh:
    """Read a file written by :func:`compress`.

    Parameters
    ----------
    path : str or Path
    max_memory : int
        As in :func:`decode`.

    Returns
    -------
    Mesh

    Raises
    ------
    CompressedFormatError
        For a file that cannot be decoded (or read).
    """
    path = Path(path)
    try:
        data = path.read_bytes()
    except OSError as exc:
        raise CompressedFormatError(path, f"cannot read ({exc.strerror})") from None
    return decode(data, source=path, max_memory=max_memory)


def geometry_bits(k: int, bits: int) -> int:
    """Bits of the geometry part of a file (band ranges + coefficients), connectivity and
    header excluded — the rate of rate–distortion curves."""
    return (len(_bands(k)) - 1) * 6 * 64 + 8 * -(-3 * k * bits // 8)


# ------------------------------------------------------------------------ error metrics
def visual_error(mesh: Mesh, vertices) -> float:
    """Karni–Gotsman's visual metric (Karni & Gotsman, "Spectral compression of mesh
    geometry", SIGGRAPH 2000): ``(‖X − X'‖ + ‖GL(X) − GL(X')‖) / (2√n · d)`` with
    ``GL(v)_i = v_i − Σ_j w_ij v_j / Σ_j w_ij``, ``w_ij = 1/‖v_i − v_j‖`` on the original
    mesh, d its bounding-box diagonal: geometric plus smoothness (normal) error.

    Parameters
    ----------
    mesh : Mesh
        The original.
    vertices : (n, 3) array_like
        The decoded coordinates.

    Returns
    -------
    float
    """
    x, y = mesh.vertices, coordinates(vertices, mesh.n_vertices)
    e = mesh.edges
    w = 1.0 / np.maximum(np.linalg.norm(x[e[:, 0]] - x[e[:, 1]], axis=1), 1e-300)
    W = sp.coo_matrix((np.r_[w, w], (np.r_[e[:, 0], e[:, 1]], np.r_[e[:, 1], e[:, 0]])),
                      shape=(mesh.n_vertices,) * 2).tocsr()
    s = np.asarray(W.sum(axis=1)).ravel()
    gl = lambda v: v - (W @ v) / s[:, None]  # noqa: E731
    d = float(np.linalg.norm(np.ptp(x, axis=0)))
    return float((np.linalg.norm(x - y) + np.linalg.norm(gl(x) - gl(y)))
                 / (2 * np.sqrt(len(x)) * d))


def rms_error(mesh: Mesh, vertices) -> float:
    """RMS vertex distance over the bounding-box diagonal of the mesh.

    Parameters
    ----------
    mesh : Mesh
        The original.
    vertices : (n, 3) array_like
        The decoded coordinates.

    Returns
    -------
    float
    """
    x, y = mesh.vertices, coordinates(vertices, mesh.n_vertices)
    d = float(np.linalg.norm(np.ptp(x, axis=0)))
    return float(np.sqrt(np.mean(np.sum((x - y) ** 2, axis=1))) / d)


def rate_distortion(mesh: Mesh, ks, bits, basis: Basis | None = None) -> dict:
    """Rate–distortion of Karni–Gotsman coding for every (k, b) pair of ``ks × bits``, and
    of
    plain b-bit coordinate quantization for every b.

    Parameters
    ----------
    mesh : Mesh
    ks, bits : sequence of int
    basis : Basis, optional
        Decoding is done in memory on it (default: the combinatorial basis with max(ks)
        eigenpairs) — the same numbers as through a file.

    Returns
    -------
    dict
        ``{"spectral": rows, "plain": rows}``, each row a dict with ``k`` (n for plain),
        ``bits``, ``bpv`` (geometry bits per vertex), ``rms`` (:func:`rms_error`) and
        ``visual`` (:func:`visual_error`).

    Raises
    ------
    InputError
        On a size out of range.
    """
    ks = sorted(check_k(k) for k in np.atleast_1d(ks))
    bl = [_check_bits(b) for b in np.atleast_1d(bits)]
    basis = combinatorial_basis(mesh, ks[-1]) if basis is None else basis
    n = mesh.n_vertices
    coef = basis.project(mesh.vertices)
    spectral = []
    for k in ks:
        edges = _bands(k)
        for b in bl:
            ranges, q = _grid(coef[:k], b, edges)
            y = basis.eigenvectors[:, :k] @ _dequantize(q, b, edges, ranges)
            spectral.append(dict(k=k, bits=b, bpv=geometry_bits(k, b) / n,
                                 rms=rms_error(mesh, y), visual=visual_error(mesh, y)))
    plain = []
    for b in bl:
        y = quantize_coordinates(mesh.vertices, b)
        plain.append(dict(k=n, bits=b, bpv=3.0 * b, rms=rms_error(mesh, y),
                          visual=visual_error(mesh, y)))
    return {"spectral": spectral, "plain": plain}


# ------------------------------------------------------------- high-pass quantization
def farthest_points(vertices, count: int, start: int = 0) -> np.ndarray:
    """``count`` vertex indices by farthest-point sampling (Euclidean), from ``start``."""
    x = coordinates(vertices)
    count = check_k(count, "count")
    if count > len(x):
        raise InputError(f"count = {count} exceeds the {len(x)} vertices")
    idx = [int(start)]
    d = np.linalg.norm(x - x[start], axis=1)
    for _ in range(count - 1):
        idx.append(int(np.argmax(d)))
        d = np.minimum(d, np.linalg.norm(x - x[idx[-1]], axis=1))
    return np.array(idx)


class Quantized(NamedTuple):
    """The result of :func:`highpass_quantization` (unpacks as ``vertices, bpv = …``).

    Attributes
    ----------
    vertices : (n, 3) ndarray
        The decoded coordinates.
    rate : float
        Bits per vertex.
    """

    vertices: np.ndarray
    rate: float


@deprecated_signature(keyword_only=("anchors",))
def highpass_quantization(mesh: Mesh, bits: int, *, anchors: int = 16) -> Quantized:
    """High-pass quantization (Sorkine, Cohen-Or & Toledo, "High-pass quantization for mesh
    encoding", SGP 2003): quantize the differential coordinates ``δ = L_u X`` to b bits
    (per-axis grid over their range), store ``anchors`` farthest-point anchor vertices at b
    bits too, and decode by least squares ``(L_uᵀL_u + I_Aᵀ I_A) X = L_uᵀ δ_q + I_Aᵀ X_A``.

    Parameters
    ----------
    mesh : Mesh
    bits : int
    anchors : int
        Anchor vertices.

    Returns
    -------
    Quantized
        ``(vertices, rate)``: the decoded (n, 3) coordinates and the bits per vertex,
        ``3b (n + anchors) / n`` plus the two range tables.

    Raises
    ------
    MeshError
        If the mesh has unreferenced vertices.
    """
    if not isinstance(mesh, Mesh):
        raise TypeError(f"expected a Mesh, got {type(mesh).__name__}")
    bits = _check_bits(bits)
    op = graph_laplacian(mesh)
    if op.constrained.any():
        raise MeshError("every vertex must be in a face (specgeo.mesh.repair)")
    Lu = (sp.diags(1.0 / op.stiffness.diagonal()) @ op.stiffness).tocsr()
    a = farthest_points(mesh.vertices, anchors)
    delta_q = quantize_coordinates(Lu @ mesh.vertices, bits)
    anchor_q = quantize_coordinates(mesh.vertices[a], bits)
    Ia = sp.coo_matrix((np.ones(len(a)), (np.arange(len(a)), a)),
                       shape=(len(a), mesh.n_vertices)).tocsr()
    normal = (Lu.T @ Lu + Ia.T @ Ia).tocsc()
    x = factorize(normal).solve(Lu.T @ delta_q + Ia.T @ anchor_q)
    n = mesh.n_vertices
    return Quantized(x, (3.0 * bits * (n + len(a)) + 2 * 6 * 64) / n)


__all__ = ["CompressedFormatError", "combinatorial_basis", "quantize_coordinates", "encode",
           "decode", "compress", "decompress", "geometry_bits", "visual_error", "rms_error",
           "rate_distortion", "farthest_points", "highpass_quantization", "MAGIC", "VERSION"]
