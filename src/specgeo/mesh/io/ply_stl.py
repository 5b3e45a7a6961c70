"""PLY and STL, read through trimesh (``process=False``) and written as binary; the
conversions to and from ``trimesh.Trimesh``."""

from __future__ import annotations

from pathlib import Path

import numpy as np

from ...errors import MeshFormatError
from ..core import Mesh
from ._common import _build, _check_cells, _decode, _finite_rows, _one_line


def _read_trimesh(path: Path, data: bytes, ext: str) -> Mesh:
    import io

    import trimesh

    if ext == "stl":
        binary = len(data) >= 84 and len(data) == 84 + 50 * int.from_bytes(data[80:84], "little")
        if not binary:
            if not data.lstrip()[:5].lower() == b"solid":
                raise MeshFormatError(path, "not an STL file: neither binary (the size does not "
                                            "match the triangle count) nor ASCII ('solid ...')")
            _decode(path, data)
    try:
        tm = trimesh.load_mesh(io.BytesIO(data), file_type=ext, process=False,
                               maintain_order=True)
    except Exception as e:  # trimesh raises anything from ValueError to IndexError
        raise MeshFormatError(path, f"cannot parse {ext.upper()}: {_one_line(e)}") from None
    if isinstance(tm, (list, tuple)) or not hasattr(tm, "vertices"):
        raise MeshFormatError(path, f"{ext.upper()} file holds no single mesh")
    v = np.asarray(tm.vertices, dtype=np.float64).reshape(-1, 3)
    f = np.asarray(getattr(tm, "faces", np.zeros((0, 3))), dtype=np.int64).reshape(-1, 3)
    if len(v) == 0:
        raise MeshFormatError(path, f"{ext.upper()} file holds no vertices")
    _finite_rows(path, v, lambda i: None)
    _check_cells(path, f, len(v), lambda i: None)
    if ext == "stl":  # a triangle soup: merge exactly equal vertices, by first appearance
        order = np.lexsort(v.T[::-1])
        sv = v[order]
        new = np.r_[True, (sv[1:] != sv[:-1]).any(axis=1)]
        group = np.empty(len(v), dtype=np.int64)
        group[order] = np.cumsum(new) - 1
        first = order[new]                     # lowest original index of each group
        rank = np.empty(len(first), dtype=np.int64)
        rank[np.argsort(first)] = np.arange(len(first))
        v, f = v[np.sort(first)], rank[group][f]
        keep = (f[:, 0] != f[:, 1]) & (f[:, 1] != f[:, 2]) & (f[:, 2] != f[:, 0])
        f = f[keep]
    return _build(path, Mesh, v, f)


def _write_ply(path: Path, mesh: Mesh) -> None:
    v = np.ascontiguousarray(mesh.vertices, dtype="<f8")
    f = mesh.faces
    head = ("ply\nformat binary_little_endian 1.0\ncomment written by specgeo\n"
            f"element vertex {len(v)}\nproperty double x\nproperty double y\nproperty double z\n"
            f"element face {len(f)}\nproperty list uchar int vertex_indices\nend_header\n")
    rec = np.zeros(len(f), dtype=[("n", "u1"), ("i", "<i4", (3,))])
    rec["n"], rec["i"] = 3, f
    with open(path, "wb") as fh:
        fh.write(head.encode("ascii"))
        fh.write(v.tobytes())
        fh.write(rec.tobytes())


def _write_stl(path: Path, mesh: Mesh) -> None:
    tri = mesh.vertices[mesh.faces]
    rec = np.zeros(len(tri), dtype=[("n", "<f4", (3,)), ("v", "<f4", (3, 3)), ("a", "<u2")])
    rec["n"], rec["v"] = mesh.face_normals, tri
    with open(path, "wb") as fh:
        fh.write(b"binary STL written by specgeo".ljust(80, b" "))
        fh.write(np.uint32(len(tri)).tobytes())
        fh.write(rec.tobytes())


def from_trimesh(tm) -> Mesh:
    """A :class:`Mesh` from a ``trimesh.Trimesh`` (same vertex order).

    Parameters
    ----------
    tm : trimesh.Trimesh
        The triangle mesh.

    Returns
    -------
    Mesh
        Its vertices and faces.

    Raises
    ------
    MeshError
        Geometry that does not make a valid mesh.
    """
    return Mesh(np.asarray(tm.vertices), np.asarray(tm.faces))


def to_trimesh(mesh: Mesh):
    """A ``trimesh.Trimesh`` of ``mesh`` (``process=False``: nothing merged or reordered).

    Parameters
    ----------
    mesh : Mesh
        The triangle mesh.

    Returns
    -------
    trimesh.Trimesh
        Copies of its vertices and faces.
    """
    import trimesh

    return trimesh.Trimesh(vertices=np.array(mesh.vertices), faces=np.array(mesh.faces),
                           process=False)
