"""The files of a retrieval index: atomic JSON and ``.npz`` writes, ``.npz`` files that carry
the SHA-256 of their arrays (verified on reading), the list of a collection's meshes, and the
validation of ``index.json`` (every key present, no shape file outside ``shapes/``)."""

from __future__ import annotations

import hashlib
import json
import re
import zipfile
from pathlib import Path

import numpy as np

from ..errors import IndexFormatError
from ..io_safety import atomic_write

FORMAT, RECORD_FORMAT, DESCRIPTOR_FORMAT = ("specgeo-index-1", "specgeo-shape-record-1",
                                            "specgeo-descriptors-1")
MESH_SUFFIXES = (".off", ".obj", ".ply", ".stl", ".vtk")
METHODS = ("shapedna", "gps", "bow", "bofg")


def _write_json(path: Path, obj) -> None:
    with atomic_write(path, "w") as fh:
        json.dump(obj, fh, indent=1, allow_nan=False)


def _write_npz(path: Path, **arrays) -> None:
    with atomic_write(path) as fh:
        np.savez(fh, **arrays)


def arrays_sha256(arrays: dict) -> str:
    """SHA-256 of named arrays: name, dtype, shape and bytes of each, in name order."""
    h = hashlib.sha256()
    for name in sorted(arrays):
        a = np.ascontiguousarray(arrays[name])
        h.update(f"{name}:{a.dtype.str}:{a.shape};".encode())
        h.update(a.tobytes())
    return h.hexdigest()


#: what np.load / zipfile raise on a damaged .npz
_UNREADABLE = (OSError, ValueError, KeyError, EOFError, zipfile.BadZipFile, json.JSONDecodeError)


def _read_checked(path: Path, what: str) -> dict:
    """All arrays of an ``.npz`` written with a ``checksum`` member, verified.

    Raises :class:`IndexFormatError` naming the file when it cannot be read or its arrays
    do not match their checksum."""
    try:
        with open(path, "rb") as fh, np.load(fh, allow_pickle=False) as z:
            arrays = {k: z[k] for k in z.files}
    except _UNREADABLE as exc:
        raise IndexFormatError(f"{path}: unreadable {what} ({type(exc).__name__}: {exc})") \
            from None
    stored = str(arrays.pop("checksum", ""))
    if stored != arrays_sha256(arrays):
        raise IndexFormatError(f"{path}: {what} fails its checksum (tampered or corrupt)")
    return arrays


def _write_checked(path: Path, **arrays) -> None:
    _write_npz(path, checksum=np.array(arrays_sha256(arrays)), **arrays)


def list_meshes(folder_or_list) -> list[tuple[str, Path]]:
    """``(name, path)`` of the meshes of a folder (recursive, by suffix, sorted) or of a list
    file (one path per line, relative to the list file; ``#`` starts a comment)."""
    src = Path(folder_or_list)
    if src.is_dir():
        return [(p.relative_to(src).as_posix(), p) for p in sorted(src.rglob("*"))
                if p.is_file() and p.suffix.lower() in MESH_SUFFIXES]
    if not src.is_file():
        raise FileNotFoundError(f"{src}: no such folder or list file")
    out = []
    for line in src.read_text().splitlines():
        line = line.split("#", 1)[0].strip()
        if line:
            p = Path(line)
            out.append((line, p if p.is_absolute() else src.parent / p))
    if len({n for n, _ in out}) != len(out):
        raise IndexFormatError(f"{src}: a mesh is listed twice")
    return out


def _slug(name: str) -> str:
    safe = re.sub(r"[^A-Za-z0-9._-]+", "_", name)[-80:]
    return f"{safe}-{hashlib.sha1(name.encode()).hexdigest()[:8]}"


_INDEX_KEYS = ("format", "method", "basis", "params", "entries")


_ENTRY_KEYS = ("name", "file", "sha256", "status", "error")
_SHAPE_FILE = re.compile(r"[A-Za-z0-9._-]+\.npz")


def _validated(f: Path) -> dict:
    """The content of an ``index.json``, checked: every key present, every shape file a
    plain name inside ``shapes/`` (no path can leave the index)."""
    try:
        info = json.loads(f.read_text())
    except (UnicodeDecodeError, json.JSONDecodeError) as exc:
        raise IndexFormatError(f"{f}: not valid JSON ({exc})") from None
    if not isinstance(info, dict) or info.get("format") != FORMAT:
        raise IndexFormatError(f"{f}: not a specgeo index file (format {FORMAT!r} expected)")
    missing = [k for k in _INDEX_KEYS if k not in info]
    if missing:
        raise IndexFormatError(f"{f}: missing key(s) {', '.join(missing)}")
    basis = info["basis"]
    if (not isinstance(basis, dict) or not isinstance(basis.get("k"), int)
            or not isinstance(basis.get("mass"), str)):
        raise IndexFormatError(f"{f}: 'basis' must hold an integer k and a mass name")
    if info["method"] not in METHODS or not isinstance(info["params"], dict):
        raise IndexFormatError(f"{f}: unknown method {info['method']!r} or bad 'params'")
    if not isinstance(info["entries"], list):
        raise IndexFormatError(f"{f}: 'entries' must be a list")
    for i, e in enumerate(info["entries"]):
        if not isinstance(e, dict) or [k for k in _ENTRY_KEYS if k not in e]:
            raise IndexFormatError(f"{f}: entry {i} lacks one of {', '.join(_ENTRY_KEYS)}")
        if not (isinstance(e["file"], str) and _SHAPE_FILE.fullmatch(e["file"])
                and e["file"] not in (".npz", "..npz")):
            raise IndexFormatError(f"{f}: entry {i} names the shape file {e['file']!r}, "
                                   "which is not a plain file name inside shapes/")
    return info
