"""Helpers shared by the mesh-format readers and writers: strict text decoding, validated
vertex and cell blocks, fan triangulation and fast row writing."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from ...errors import MeshError, MeshFormatError


def _one_line(e) -> str:
    s = " ".join(str(e).split())
    return s if len(s) <= 200 else s[:197] + "..."


def _ext(path: Path) -> str:
    return path.suffix.lower().lstrip(".")


def _read_bytes(path: Path) -> bytes:
    if not path.exists():
        raise MeshFormatError(path, "no such file")
    if path.is_dir():
        raise MeshFormatError(path, "is a directory, not a file")
    data = path.read_bytes()
    if not data.strip():
        raise MeshFormatError(path, "empty file")
    return data


def _decode(path: Path, data: bytes) -> str:
    """Strict UTF-8 text; binary content is reported with the line where it starts."""
    try:
        text = data.decode("utf-8-sig")
    except UnicodeDecodeError as e:
        line = data[: e.start].count(b"\n") + 1
        raise MeshFormatError(path, f"binary or undecodable content (byte 0x{data[e.start]:02x} "
                                    f"at offset {e.start}); expected a text file", line) from None
    nul = text.find("\x00")
    if nul >= 0:
        raise MeshFormatError(path, "binary content (NUL byte); expected a text file",
                              text.count("\n", 0, nul) + 1)
    return text


def _data_lines(text: str, comment: str = "#"):
    """Non-blank lines with comments removed, and their 1-based line numbers."""
    lines = text.splitlines()
    if comment in text:
        lines = [ln.split(comment, 1)[0] for ln in lines]
    keep = [i for i, ln in enumerate(lines) if ln and not ln.isspace()]
    return [lines[i] for i in keep], keep


def _finite_rows(path, v: np.ndarray, lineno) -> None:
    bad = ~np.isfinite(v).all(axis=1)
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise MeshFormatError(path, f"vertex {i} has a non-finite coordinate {v[i].tolist()}",
                              lineno(i))


def _check_cells(path, cells: np.ndarray, n_vertices: int, lineno, what="face") -> None:
    """Indices in range and not repeated within a cell; ``lineno(row)`` gives the line."""
    if cells.size == 0:
        return
    neg = (cells < 0).any(axis=1)
    if neg.any():
        i = int(np.flatnonzero(neg)[0])
        raise MeshFormatError(path, f"{what} {i} has a negative vertex index "
                                    f"{cells[i].tolist()}", lineno(i))
    out = (cells >= n_vertices).any(axis=1)
    if out.any():
        i = int(np.flatnonzero(out)[0])
        raise MeshFormatError(path, f"{what} {i} = {cells[i].tolist()} has a vertex index out "
                                    f"of range [0, {n_vertices})", lineno(i))
    s = np.sort(cells, axis=1)
    rep = (s[:, 1:] == s[:, :-1]).any(axis=1)
    if rep.any():
        i = int(np.flatnonzero(rep)[0])
        raise MeshFormatError(path, f"{what} {i} = {cells[i].tolist()} repeats a vertex index",
                              lineno(i))


def _fan(polys: list[list[int]]) -> tuple[np.ndarray, np.ndarray]:
    """Fan-triangulate polygons; returns (triangles, index of the polygon of each triangle)."""
    k = np.fromiter((len(p) for p in polys), dtype=np.int64, count=len(polys))
    if len(polys) and (k == 3).all():
        return np.array(polys, dtype=np.int64).reshape(-1, 3), np.arange(len(polys))
    flat = np.fromiter((i for p in polys for i in p), dtype=np.int64, count=int(k.sum()))
    start = np.concatenate([[0], np.cumsum(k)[:-1]])
    owner = np.repeat(np.arange(len(polys)), k - 2)
    j = np.arange(len(owner)) - np.repeat(np.cumsum(k - 2) - (k - 2), k - 2)  # 0..k-3
    s = start[owner]
    tris = np.stack([flat[s], flat[s + j + 1], flat[s + j + 2]], axis=1)
    return tris, owner


def _fan_block(cells: np.ndarray) -> np.ndarray:
    """Fan-triangulate an (n, k) block of k-gons into (n (k-2), 3) triangles."""
    k = cells.shape[1]
    if k == 3:
        return cells
    j = np.arange(k - 2)
    return np.stack([np.repeat(cells[:, :1], k - 2, 1), cells[:, j + 1], cells[:, j + 2]],
                    axis=2).reshape(-1, 3)


def _write_rows(fh, arr: np.ndarray, rowfmt: str, chunk: int = 65536) -> None:
    """Write ``rowfmt % row`` for every row (much faster than np.savetxt)."""
    for i in range(0, len(arr), chunk):
        block = arr[i:i + chunk]
        fh.write((rowfmt * len(block)) % tuple(block.ravel().tolist()))


def _build(path, factory, *args):
    try:
        return factory(*args)
    except MeshFormatError:
        raise
    except MeshError as e:
        raise MeshFormatError(path, str(e)) from None


def _parse_ints(path, tokens, lineno, what):
    try:
        return [int(t) for t in tokens]
    except ValueError:
        bad = next(t for t in tokens if not re.fullmatch(r"[+-]?\d+", t))
        raise MeshFormatError(path, f"{what}: {bad!r} is not an integer", lineno) from None


def _parse_vertex_block(path, block, linenos, ncols_exact, what="vertex"):
    """Parse lines of numbers into an (n, 3) float array (first 3 columns)."""
    if not block:
        return np.zeros((0, 3))
    try:
        arr = np.loadtxt(block, dtype=np.float64, ndmin=2, comments=None)
        ok = arr.shape[1] == ncols_exact if ncols_exact else arr.shape[1] >= 3
    except ValueError:
        ok = False
    if not ok:  # slow path, line by line: precise errors, ragged rows allowed if not exact
        rows = []
        for ln, no in zip(block, linenos):
            tok = ln.split()
            if (ncols_exact and len(tok) != ncols_exact) or len(tok) < 3:
                exp = ncols_exact if ncols_exact else "at least 3"
                raise MeshFormatError(path, f"{what} line has {len(tok)} values, expected {exp}",
                                      no)
            for t in tok:
                try:
                    float(t)
                except ValueError:
                    raise MeshFormatError(path, f"{what} line: {t!r} is not a number",
                                          no) from None
            rows.append([float(t) for t in tok[:3]])
        arr = np.array(rows, dtype=np.float64)
    v = arr[:, :3]
    _finite_rows(path, v, lambda i: linenos[i])
    return v
