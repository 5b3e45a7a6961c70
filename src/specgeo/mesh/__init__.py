"""Mesh types, file I/O, diagnostics and repair."""

from .core import Mesh, PointCloud, TetMesh
from .intrinsic import check_metric, delaunay_double, intrinsic_delaunay
from .io import from_trimesh, read_mesh, read_points, to_trimesh, write_mesh
from .repair import RepairResult, orient_faces, partial_shape, repair
from .report import MeshReport, TetMeshReport, format_report, report
from .tetrahedralize import tetrahedralize

__all__ = ["Mesh", "PointCloud", "TetMesh", "read_mesh", "write_mesh", "read_points",
           "from_trimesh", "to_trimesh", "report", "MeshReport", "TetMeshReport",
           "format_report", "repair", "RepairResult", "orient_faces", "partial_shape",
           "tetrahedralize",
           "intrinsic_delaunay", "delaunay_double", "check_metric"]
