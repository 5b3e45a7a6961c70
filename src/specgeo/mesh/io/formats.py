"""The mesh-format dispatch: :func:`read_mesh` and :func:`write_mesh` choose the reader or
writer of the file's extension."""

from __future__ import annotations

from pathlib import Path

from ...errors import MeshFormatError
from ...io_safety import atomic_path
from ..core import Mesh, PointCloud, TetMesh
from ._common import _decode, _ext, _read_bytes, _write_rows
from .obj import _read_obj, _write_obj
from .off import _read_off, _write_off
from .ply_stl import _read_trimesh, _write_ply, _write_stl
from .vtk import _read_vtk, _write_vtk


MESH_FORMATS = ("off", "obj", "ply", "stl", "vtk")
POINT_FORMATS = ("xyz", "txt", "pts", "asc", "csv")


def read_mesh(path) -> Mesh | TetMesh:
    """Read a triangle mesh (OFF, OBJ, PLY, STL, VTK) or a tetrahedral mesh (VTK).

    The vertex order of the file is kept; polygons become triangle fans.

    Parameters
    ----------
    path : str or Path
        The file; the format follows its extension (.off .obj .ply .stl .vtk).

    Returns
    -------
    Mesh or TetMesh
        The mesh (a TetMesh for a VTK file of tetrahedra).

    Raises
    ------
    MeshFormatError
        An unsupported extension or a malformed or unreadable file (file, problem, line).
    MeshError
        Geometry that does not make a valid mesh (non-finite coordinates, bad indices).
    """
    path = Path(path)
    ext = _ext(path)
    if ext not in MESH_FORMATS:
        raise MeshFormatError(path, f"unsupported mesh format {path.suffix!r} (supported: "
                                    f"{', '.join('.' + e for e in MESH_FORMATS)})")
    data = _read_bytes(path)
    if ext in ("ply", "stl"):
        return _read_trimesh(path, data, ext)
    text = _decode(path, data)
    return {"off": _read_off, "obj": _read_obj, "vtk": _read_vtk}[ext](path, text)


def write_mesh(path, mesh) -> None:
    """Write ``mesh`` to ``path``; the format follows the extension (.off .obj .ply .stl .vtk).

    A :class:`TetMesh` can only be written as .vtk; a :class:`PointCloud` as .off, .vtk or
    .xyz.  Coordinates are written exactly (``%.17g`` / float64), except STL (float32).
    The file is replaced atomically (:func:`specgeo.io_safety.atomic_path`): an interrupted
    write leaves the previous file intact.

    Parameters
    ----------
    path : str or Path
        The output file.
    mesh : Mesh, TetMesh or PointCloud
        What to write.

    Raises
    ------
    MeshFormatError
        An unsupported extension, or one that cannot store this kind of mesh.
    TypeError
        ``mesh`` is not a Mesh, TetMesh or PointCloud.
    """
    path = Path(path)
    ext = _ext(path)
    if isinstance(mesh, TetMesh) and ext != "vtk":
        raise MeshFormatError(path, f"a TetMesh cannot be stored as .{ext}; use .vtk (or write "
                                    f"mesh.boundary_mesh())")
    if isinstance(mesh, PointCloud):
        if ext in POINT_FORMATS:
            with atomic_path(path) as tmp, open(tmp, "w", newline="\n") as fh:
                _write_rows(fh, mesh.points, "%.17g %.17g %.17g\n")
            return
        if ext not in ("off", "vtk"):
            raise MeshFormatError(path, f"a PointCloud cannot be stored as .{ext}")
    elif not isinstance(mesh, (Mesh, TetMesh)):
        raise TypeError(f"expected Mesh, TetMesh or PointCloud, got {type(mesh).__name__}")
    writers = {"off": _write_off, "obj": _write_obj, "ply": _write_ply, "stl": _write_stl,
               "vtk": _write_vtk}
    if ext not in writers:
        raise MeshFormatError(path, f"unsupported mesh format {path.suffix!r} (supported: "
                                    f"{', '.join('.' + e for e in MESH_FORMATS)})")
    with atomic_path(path) as tmp:  # the old file survives any interruption
        writers[ext](tmp, mesh)
