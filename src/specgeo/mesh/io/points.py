"""Point clouds: x y z text files, point-only PLY, or the vertices of any mesh file."""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from ...errors import MeshFormatError
from ..core import PointCloud
from ._common import _build, _data_lines, _decode, _ext, _finite_rows, _one_line, \
    _parse_vertex_block, _read_bytes
from .formats import MESH_FORMATS, POINT_FORMATS, read_mesh


def read_points(path) -> PointCloud:
    """Read a point cloud: ``.xyz``/``.txt``/``.pts``/``.asc``/``.csv`` text (x y z per line,
    extra columns ignored, '#' comments) or the vertices of any mesh file.

    Parameters
    ----------
    path : str or Path
        The file; a first line of column names is skipped.

    Returns
    -------
    PointCloud
        The points, in file order.

    Raises
    ------
    MeshFormatError
        An unsupported extension, no points, or a malformed or unreadable file.
    """
    path = Path(path)
    ext = _ext(path)
    if ext in POINT_FORMATS:
        text = _decode(path, _read_bytes(path))
        if ext == "csv" or "," in text:
            text = text.replace(",", " ")
        lines, keep = _data_lines(text)
        first = lines[0].split()
        try:
            [float(t) for t in first]
        except ValueError:  # a header row (e.g. "x y z") is allowed on the first line
            if re.fullmatch(r"[A-Za-z_]\w*", first[0]):
                lines, keep = lines[1:], keep[1:]
        if not lines:
            raise MeshFormatError(path, "no points in file")
        return PointCloud(_parse_vertex_block(path, lines, [k + 1 for k in keep], 0, "point"))
    if ext in MESH_FORMATS:
        if ext == "ply":  # point-only PLY files are common
            import io

            import trimesh
            data = _read_bytes(path)
            try:
                tm = trimesh.load(io.BytesIO(data), file_type="ply", process=False)
            except Exception as e:
                raise MeshFormatError(path, f"cannot parse PLY: {_one_line(e)}") from None
            v = np.asarray(getattr(tm, "vertices", np.zeros((0, 3))), dtype=np.float64)
            if len(v) == 0:
                raise MeshFormatError(path, "PLY file holds no vertices")
            _finite_rows(path, v.reshape(-1, 3), lambda i: None)
            return _build(path, PointCloud, v)
        return PointCloud(read_mesh(path).vertices)
    raise MeshFormatError(path, f"unsupported point-cloud format {path.suffix!r}")
