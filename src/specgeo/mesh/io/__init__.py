"""Reading and writing meshes: OFF, OBJ, PLY, STL and legacy ASCII VTK.

:func:`read_mesh` returns a :class:`Mesh` (or a :class:`TetMesh` for tetrahedral VTK files),
keeping the vertex order of the file; polygons are triangulated as fans.  OFF, OBJ and VTK
are read by small strict parsers of our own, PLY and STL through trimesh (``process=False``).
Every malformed file raises :class:`MeshFormatError` naming the file, the problem and, where
there is one, the 1-based line.  Writers use ``%.17g`` (text) or float64 (binary PLY), so a
write/read round trip reproduces the coordinates bit for bit (STL excepted: it is float32).

The package holds one module per format family (:mod:`.off`, :mod:`.obj`, :mod:`.ply_stl`,
:mod:`.vtk`, :mod:`.points`), the shared validated parsing helpers (:mod:`._common`) and the
extension dispatch (:mod:`.formats`).
"""

from .formats import MESH_FORMATS, read_mesh, write_mesh
from .ply_stl import from_trimesh, to_trimesh
from .points import read_points

__all__ = ["read_mesh", "write_mesh", "read_points", "from_trimesh", "to_trimesh",
           "MESH_FORMATS"]
