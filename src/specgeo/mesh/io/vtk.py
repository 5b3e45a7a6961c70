"""Legacy ASCII VTK: POLYDATA and UNSTRUCTURED_GRID surfaces and tetrahedral meshes."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ...errors import MeshFormatError
from ..core import Mesh, TetMesh
from ._common import _build, _check_cells, _fan_block, _finite_rows, _parse_ints, _write_rows


class _Tokens:
    """Whitespace tokens of a line range, consumed in blocks, with line numbers for errors."""

    def __init__(self, path, lines):
        self.path, self.lines, self.i = path, lines, 0

    def next_line(self):
        while self.i < len(self.lines):
            self.i += 1
            tok = self.lines[self.i - 1].split()
            if tok:
                return tok, self.i
        return None, len(self.lines)

    def take(self, n: int, what: str):
        """The next ``n`` tokens (must end on a line end); returns (tokens, line of token k)."""
        lines, start = self.lines, self.i
        toks: list[str] = []
        guess = 0
        while len(toks) < n and self.i < len(lines):
            if not guess:  # tokens per line, from the first non-blank line of the block
                guess = len(lines[self.i].split())
                if not guess:
                    self.i += 1
                    continue
            step = max(1, (n - len(toks)) // guess)
            t = " ".join(lines[self.i:self.i + step]).split()
            if len(toks) + len(t) <= n:
                toks += t
                self.i += step
                continue
            while len(toks) < n and self.i < len(lines):  # overshoot: go line by line
                t = lines[self.i].split()
                self.i += 1
                toks += t
            if len(toks) > n:
                raise MeshFormatError(self.path, f"wrong counts: {what} has more values than "
                                                 f"its header says ({n})", self.i)
        if len(toks) < n:
            raise MeshFormatError(self.path, f"truncated: {what} needs {n} values, the file "
                                             f"ends after {len(toks)}", len(lines))

        def line_of(k: int) -> int:  # only called on errors: rescan the block
            seen = 0
            for j in range(start, self.i):
                seen += len(lines[j].split())
                if seen > k:
                    return j + 1
            return self.i
        return toks, line_of

    def numbers(self, n, what, dtype):
        toks, line_of = self.take(n, what)
        try:
            return np.array(toks, dtype=dtype), line_of
        except ValueError:
            conv = float if dtype is np.float64 else int
            for k, t in enumerate(toks):
                try:
                    conv(t)
                except ValueError:
                    kind = "a number" if conv is float else "an integer"
                    raise MeshFormatError(self.path, f"{what}: {t!r} is not {kind}",
                                          line_of(k)) from None
            raise  # pragma: no cover


def _vtk_cells(path, ints, line_of, n, what):
    """Split a VTK cell list ``k i1..ik k i1..`` into blocks ``(cells (r, k), line_of_row)``."""
    if n and ints[0] >= 0 and len(ints) == n * (ints[0] + 1) and \
            (ints[:: ints[0] + 1] == ints[0]).all():  # uniform fast path
        k = int(ints[0])
        return [(ints.reshape(n, k + 1)[:, 1:], lambda i: line_of(i * (k + 1)))]
    blocks, p = [], 0
    for _ in range(n):
        if p >= len(ints):
            raise MeshFormatError(path, f"wrong counts: {what} lists fewer than {n} cells",
                                  line_of(len(ints) - 1))
        k = int(ints[p])
        if k < 1 or p + 1 + k > len(ints):
            raise MeshFormatError(path, f"{what}: bad cell size {k}", line_of(p))
        blocks.append((ints[None, p + 1:p + 1 + k], lambda i, q=p: line_of(q)))
        p += k + 1
    if p != len(ints):
        raise MeshFormatError(path, f"wrong counts: {what} size {len(ints)} does not match its "
                                    f"{n} cells", line_of(p))
    return blocks


def _select(blocks, mask):
    """The rows of the concatenated blocks where ``mask`` holds, as blocks again."""
    out, off = [], 0
    for arr, lo in blocks:
        sub = mask[off:off + len(arr)]
        off += len(arr)
        if sub.all():
            out.append((arr, lo))
        elif sub.any():
            rows = np.flatnonzero(sub)
            out.append((arr[rows], lambda i, rows=rows, lo=lo: lo(rows[i])))
    return out


def _surface_from_blocks(path, v, blocks, allow_tets: bool):
    """Validate polygon blocks; 4-vertex blocks that span volume become a TetMesh."""
    for arr, lo in blocks:
        if arr.shape[1] < 3:
            raise MeshFormatError(path, f"polygon with {arr.shape[1]} vertices (at least 3 "
                                        f"needed)", lo(0))
        _check_cells(path, arr, len(v), lo, "polygon")
    if not blocks:
        return _build(path, Mesh, v, np.zeros((0, 3), dtype=np.int64))
    if allow_tets and all(a.shape[1] == 4 for a, _ in blocks):
        cells = np.concatenate([a for a, _ in blocks])
        if _looks_like_tets(v, cells):
            return _build(path, TetMesh, v, cells)  # LaPy stores tets as 4-vertex POLYGONS
    return _build(path, Mesh, v, np.concatenate([_fan_block(a) for a, _ in blocks]))


def _strip_triangles(blocks):
    out = []
    for arr, lo in blocks:
        for r, c in enumerate(arr):
            j = np.arange(len(c) - 2)
            t = np.stack([c[j], c[j + 1], c[j + 2]], axis=1)
            t[1::2] = t[1::2][:, [1, 0, 2]]  # every other strip triangle is reversed
            out.append((t, lambda i, r=r, lo=lo: lo(r)))
    return out


def _read_vtk(path: Path, text: str):
    lines = text.splitlines()
    if not lines[0].lower().startswith("# vtk datafile version"):
        raise MeshFormatError(path, "missing or garbled VTK header (expected '# vtk DataFile "
                                    "Version ...')", 1)
    if len(lines) < 4:
        raise MeshFormatError(path, "truncated VTK header", len(lines))
    fmt = lines[2].strip().upper()
    if fmt != "ASCII":
        raise MeshFormatError(path, "binary VTK is not supported" if fmt == "BINARY" else
                              f"expected ASCII or BINARY, got {fmt[:20]!r}", 3)
    st = _Tokens(path, lines)
    st.i = 3
    tok, no = st.next_line()
    if not tok or tok[0].upper() != "DATASET" or len(tok) < 2:
        raise MeshFormatError(path, "expected a DATASET line", no)
    kind = tok[1].upper()
    if kind not in ("POLYDATA", "UNSTRUCTURED_GRID"):
        raise MeshFormatError(path, f"unsupported VTK dataset {kind[:30]}", no)
    v, polys, cells, types = None, [], None, None
    while True:
        tok, no = st.next_line()
        if tok is None:
            break
        key = tok[0].upper()
        if key in ("POINT_DATA", "CELL_DATA", "FIELD", "METADATA"):
            break  # attributes follow; they carry no geometry
        if key not in ("POINTS", "POLYGONS", "TRIANGLE_STRIPS", "VERTICES", "LINES", "CELLS",
                       "CELL_TYPES"):
            raise MeshFormatError(path, f"unexpected VTK keyword {tok[0][:20]!r}", no)
        need = 1 if key in ("POINTS", "CELL_TYPES") else 2
        if len(tok) < need + 1:
            raise MeshFormatError(path, f"garbled {key} line (counts missing)", no)
        cnt = _parse_ints(path, tok[1:need + 1], no, f"{key} line")
        if min(cnt) < 0:
            raise MeshFormatError(path, f"negative count in {key} line", no)
        if key == "POINTS":
            x, line_of = st.numbers(3 * cnt[0], "POINTS", np.float64)
            v = x.reshape(-1, 3)
            _finite_rows(path, v, lambda i: line_of(3 * i))
        elif key == "CELL_TYPES":
            types, line_of_type = st.numbers(cnt[0], key, np.int64)
        else:
            ints, line_of = st.numbers(cnt[1], key, np.int64)
            blocks = _vtk_cells(path, ints, line_of, cnt[0], key)
            if key == "CELLS":
                cells = blocks
            elif key == "POLYGONS":
                polys += blocks
            elif key == "TRIANGLE_STRIPS":
                polys += _strip_triangles(blocks)
    if v is None:
        raise MeshFormatError(path, "no POINTS section")
    if kind == "POLYDATA":
        return _surface_from_blocks(path, v, polys, allow_tets=True)
    if cells is None or types is None:
        raise MeshFormatError(path, "UNSTRUCTURED_GRID needs CELLS and CELL_TYPES")
    n_cells = sum(len(a) for a, _ in cells)
    if len(types) != n_cells:
        raise MeshFormatError(path, f"wrong counts: {len(types)} CELL_TYPES for {n_cells} "
                                    f"CELLS")
    bad = ~np.isin(types, (1, 2, 3, 4, 5, 7, 9, 10))
    if bad.any():
        i = int(np.flatnonzero(bad)[0])
        raise MeshFormatError(path, f"unsupported VTK cell type {types[i]} (only vertices, "
                                    f"lines, triangles, polygons, quads and tetrahedra)",
                              line_of_type(i))
    sizes = np.concatenate([np.full(len(a), a.shape[1]) for a, _ in cells]) if cells else \
        np.zeros(0, int)
    expect = {5: 3, 9: 4, 10: 4}
    for t, k in expect.items():
        wrong = (types == t) & (sizes != k)
        if wrong.any():
            i = int(np.flatnonzero(wrong)[0])
            raise MeshFormatError(path, f"cell {i} of type {t} has {sizes[i]} vertices, "
                                        f"expected {k}", line_of_type(i))
    if (types == 10).any():  # a volume mesh; lower-dimensional cells are ignored
        tets = _select(cells, types == 10)
        for arr, lo in tets:
            _check_cells(path, arr, len(v), lo, "tet")
        return _build(path, TetMesh, v, np.concatenate([a for a, _ in tets]))
    return _surface_from_blocks(path, v, _select(cells, np.isin(types, (5, 7, 9))),
                                allow_tets=False)


def _looks_like_tets(v: np.ndarray, cells: np.ndarray) -> bool:
    """4-vertex polygons are tetrahedra when they span volume (quads are ~planar)."""
    p = v[cells]
    vol = np.abs(np.einsum("mi,mi->m", np.cross(p[:, 1] - p[:, 0], p[:, 2] - p[:, 0]),
                           p[:, 3] - p[:, 0])) / 6
    d = np.linalg.norm(p[:, :, None] - p[:, None, :], axis=-1).max(axis=(1, 2))
    return bool(np.median(vol / np.maximum(d, 1e-300) ** 3) > 1e-3)


def _write_vtk(path: Path, mesh) -> None:
    with open(path, "w", newline="\n") as fh:
        fh.write("# vtk DataFile Version 3.0\nwritten by specgeo\nASCII\n")
        if isinstance(mesh, TetMesh):
            t = mesh.tets
            fh.write(f"DATASET UNSTRUCTURED_GRID\nPOINTS {mesh.n_vertices} double\n")
            _write_rows(fh, mesh.vertices, "%.17g %.17g %.17g\n")
            fh.write(f"CELLS {len(t)} {5 * len(t)}\n")
            _write_rows(fh, t, "4 %d %d %d %d\n")
            fh.write(f"CELL_TYPES {len(t)}\n")
            fh.write("10\n" * len(t))
        else:
            f = getattr(mesh, "faces", np.zeros((0, 3), dtype=np.int64))
            fh.write(f"DATASET POLYDATA\nPOINTS {mesh.n_vertices} double\n")
            _write_rows(fh, mesh.vertices, "%.17g %.17g %.17g\n")
            if len(f):
                fh.write(f"POLYGONS {len(f)} {4 * len(f)}\n")
                _write_rows(fh, f, "3 %d %d %d\n")
