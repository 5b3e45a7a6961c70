"""Wavefront OBJ: a fast path for plain files, a strict statement parser for the rest, and a
writer whose closing line lets the reader detect truncation."""

from __future__ import annotations

import re
import warnings
from pathlib import Path

import numpy as np

from ...errors import MeshFormatError, SpecgeoWarning
from ..core import Mesh
from ._common import _build, _fan, _fan_block, _parse_ints, _parse_vertex_block, _write_rows


_OBJ_IGNORED = {"vt", "vn", "vp", "g", "o", "s", "usemtl", "mtllib", "l", "p", "mg", "lod",
                "usemap", "maplib", "shadow_obj", "trace_obj", "bevel", "c_interp", "d_interp",
                "cstype", "deg", "bmat", "step", "curv", "curv2", "surf", "parm", "trim", "hole",
                "scrv", "sp", "end", "con", "call", "csh", "ctech", "stech"}


_OBJ_FAST_PREFIXES = {"v ", "f ", "vt", "vn", "g ", "o ", "s ", "us", "mt", ""}


def _read_obj_fast(text: str):
    """(v, f) for plain files ('v x y z', 'f i j k' with positive indices), else None."""
    lines = text.splitlines()
    if not {ln[:2] for ln in lines if not ln.startswith("#")} <= _OBJ_FAST_PREFIXES:
        return None
    vl = [ln[2:] for ln in lines if ln.startswith("v ")]
    fl = [ln[2:] for ln in lines if ln.startswith("f ")]
    if not vl or any("#" in ln for ln in vl) or any("#" in ln or "/" in ln for ln in fl):
        return None
    try:
        v = np.loadtxt(vl, dtype=np.float64, ndmin=2, comments=None)
        f = np.loadtxt(fl, dtype=np.int64, ndmin=2, comments=None) if fl else \
            np.zeros((0, 3), dtype=np.int64)
    except ValueError:
        return None
    if v.shape[1] < 3 or f.shape[1] < 3 or not np.isfinite(v[:, :3]).all():
        return None
    if len(f) and (f.min() < 1 or f.max() > len(v)):
        return None
    s = np.sort(f, axis=1)
    if (s[:, 1:] == s[:, :-1]).any():
        return None
    return v[:, :3], _fan_block(f - 1)


#: first line of the OBJ files specgeo writes; such a file must end with the closing line
_OBJ_HEAD = "# written by specgeo; closing line: # end: <vertices> vertices, <faces> faces"
_OBJ_TAIL = re.compile(r"# end: (\d+) vertices, (\d+) faces\s*\Z")


def _check_obj_end(path: Path, text: str, mesh: Mesh) -> Mesh:
    """Truncation: OBJ has no counts, so a file cut at a line break reads as a smaller mesh.
    Files written by specgeo (:data:`_OBJ_HEAD`) carry counts on a closing line, checked
    here (missing or wrong → :class:`MeshFormatError`); any other file whose last line is a
    ``v``/``f`` statement without a final newline gets a :class:`SpecgeoWarning` (such files
    are valid, but so is a file cut in the middle of a number)."""
    if text.startswith(_OBJ_HEAD):
        end = _OBJ_TAIL.search(text[-200:])
        if end is None:
            raise MeshFormatError(path, "truncated: the closing '# end: …' line that specgeo "
                                        "writes is missing", text.count("\n") + 1)
        nv, nf = int(end[1]), int(end[2])
        if (nv, nf) != (mesh.n_vertices, mesh.n_faces):
            raise MeshFormatError(path, f"truncated or edited: the closing line announces {nv} "
                                        f"vertices and {nf} faces, the file holds "
                                        f"{mesh.n_vertices} and {mesh.n_faces}",
                                  text.count("\n") + 1)
    elif not text.endswith("\n") and text.rsplit("\n", 1)[-1].lstrip()[:2] in ("v ", "f "):
        warnings.warn(f"{path}: the last line has no final newline; the file may be "
                      "truncated", SpecgeoWarning, stacklevel=4)
    return mesh


def _read_obj(path: Path, text: str) -> Mesh:
    return _check_obj_end(path, text, _parse_obj(path, text))


def _parse_obj(path: Path, text: str) -> Mesh:
    fast = _read_obj_fast(text)
    if fast is not None:
        return _build(path, Mesh, *fast)
    verts, vlines, polys, flines = [], [], [], []
    for i, ln in enumerate(text.splitlines()):
        tok = ln.split("#", 1)[0].split()
        if not tok:
            continue
        key, no = tok[0], i + 1
        if key == "v":
            if len(tok) < 4:
                raise MeshFormatError(path, f"vertex with {len(tok) - 1} coordinates "
                                            f"(3 needed)", no)
            verts.append(tok[1:4])
            vlines.append(no)
        elif key == "f":
            if len(tok) < 4:
                raise MeshFormatError(path, f"face with {len(tok) - 1} vertices (at least 3 "
                                            f"needed)", no)
            idx = _parse_ints(path, [t.split("/", 1)[0] for t in tok[1:]], no, "face")
            nv = len(verts)
            if 0 in idx:
                raise MeshFormatError(path, "face index 0 (OBJ indices are 1-based)", no)
            idx = [j - 1 if j > 0 else nv + j for j in idx]  # negative: relative to the end
            if min(idx) < 0:
                raise MeshFormatError(path, "negative face index refers before the first "
                                            "vertex", no)
            polys.append(idx)
            flines.append(no)
        elif key not in _OBJ_IGNORED:
            raise MeshFormatError(path, f"unknown OBJ statement {key[:20]!r}", no)
    if not verts:
        raise MeshFormatError(path, "no vertices ('v' lines) found")
    v = _parse_vertex_block(path, [" ".join(t) for t in verts], vlines, 3)
    if not polys:
        return _build(path, Mesh, v, np.zeros((0, 3), dtype=np.int64))
    for idx, no in zip(polys, flines):
        if max(idx) >= len(v):
            raise MeshFormatError(path, f"face index {max(idx) + 1} out of range (the file has "
                                        f"{len(v)} vertices)", no)
        if len(set(idx)) != len(idx):
            raise MeshFormatError(path, "face repeats a vertex index", no)
    tris, _ = _fan(polys)
    return _build(path, Mesh, v, tris)


def _write_obj(path: Path, mesh: Mesh) -> None:
    with open(path, "w", newline="\n") as fh:
        fh.write(_OBJ_HEAD + "\n")
        _write_rows(fh, mesh.vertices, "v %.17g %.17g %.17g\n")
        _write_rows(fh, mesh.faces + 1, "f %d %d %d\n")
        fh.write(f"# end: {mesh.n_vertices} vertices, {mesh.n_faces} faces\n")
