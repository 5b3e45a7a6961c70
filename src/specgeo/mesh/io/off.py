"""OFF (Object File Format): a strict reader with line-numbered errors, and an exact writer."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from ...errors import MeshFormatError
from ..core import Mesh
from ._common import (_build, _check_cells, _data_lines, _fan, _fan_block, _parse_ints,
                      _parse_vertex_block, _write_rows)


_OFF_HEADER = re.compile(r"(ST)?C?N?OFF")


def _parse_face_block(path, block, linenos, nv):
    """OFF face lines ``k i1 .. ik [colour]`` -> fan triangles (validated)."""
    if not block:
        return np.zeros((0, 3), dtype=np.int64)
    arr = None
    try:
        arr = np.loadtxt(block, dtype=np.int64, ndmin=2, comments=None)
    except ValueError:
        pass
    if arr is not None and arr.shape[1] >= 4 and (arr[:, 0] == arr[:, 0][0]).all() \
            and 3 <= arr[0, 0] <= arr.shape[1] - 1:
        k = int(arr[0, 0])
        polys = arr[:, 1:k + 1]
        _check_cells(path, polys, nv, lambda i: linenos[i])
        return _fan_block(polys)
    polys = []
    for ln, no in zip(block, linenos):
        tok = ln.split()
        k = _parse_ints(path, tok[:1], no, "face line")[0]
        if k < 3:
            raise MeshFormatError(path, f"face with {k} vertices (at least 3 needed)", no)
        if len(tok) < k + 1:
            raise MeshFormatError(path, f"face line announces {k} vertices but lists "
                                        f"{len(tok) - 1}", no)
        idx = _parse_ints(path, tok[1:k + 1], no, "face line")
        _check_cells(path, np.array([idx]), nv, lambda i: no)
        polys.append(idx)
    tris, _ = _fan(polys)
    return tris


def _read_off(path: Path, text: str) -> Mesh:
    lines, keep = _data_lines(text)
    lineno = lambda k: keep[k] + 1  # noqa: E731
    head = lines[0].split()
    if not _OFF_HEADER.fullmatch(head[0]):
        raise MeshFormatError(path, f"missing or garbled OFF header (first line is "
                                    f"{lines[0].strip()[:40]!r})", lineno(0))
    if len(head) > 1 and head[1].upper() == "BINARY":
        raise MeshFormatError(path, "binary OFF is not supported", lineno(0))
    if len(head) > 1:  # counts on the header line
        counts, cline, body = head[1:], lineno(0), 1
    elif len(lines) > 1:
        counts, cline, body = lines[1].split(), lineno(1), 2
    else:
        raise MeshFormatError(path, "truncated: no counts line after the header", lineno(0))
    if len(counts) not in (2, 3):
        raise MeshFormatError(path, f"counts line must hold 'n_vertices n_faces [n_edges]', got "
                                    f"{len(counts)} values", cline)
    nv, nf = _parse_ints(path, counts, cline, "counts line")[:2]
    if nv < 0 or nf < 0:
        raise MeshFormatError(path, f"negative count in counts line ({nv} {nf})", cline)
    end = body + nv + nf
    if len(lines) < end:
        have_v = min(nv, len(lines) - body)
        have_f = max(0, len(lines) - body - nv)
        raise MeshFormatError(path, f"truncated: the header announces {nv} vertices and {nf} "
                                    f"faces, the file holds {have_v} vertex and {have_f} face "
                                    f"lines", keep[-1] + 1)
    if len(lines) > end:
        raise MeshFormatError(path, f"wrong counts: {len(lines) - end} unexpected line(s) after "
                                    f"the {nv} vertices and {nf} faces the header announces",
                              lineno(end))
    exact = 3 if head[0] == "OFF" else 0
    v = _parse_vertex_block(path, lines[body:body + nv], [k + 1 for k in keep[body:body + nv]],
                            exact)
    fl = [k + 1 for k in keep[body + nv:end]]
    f = _parse_face_block(path, lines[body + nv:end], fl, nv)
    return _build(path, Mesh, v, f)


def _write_off(path: Path, mesh) -> None:
    v = mesh.vertices
    f = getattr(mesh, "faces", np.zeros((0, 3), dtype=np.int64))
    with open(path, "w", newline="\n") as fh:
        fh.write(f"OFF\n{len(v)} {len(f)} 0\n")
        _write_rows(fh, v, "%.17g %.17g %.17g\n")
        _write_rows(fh, f, "3 %d %d %d\n")
