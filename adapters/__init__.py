"""Where third-party libraries and file formats are spoken.

Installed as :mod:`geoml_math.adapters`. The public modules call these; these
never import the public modules (they may share the private helpers of the
floor below them: ``geoml_math._validation``, ``geoml_math._numeric``,
``geoml_math._triangles``). Every heavy import
happens inside the function that needs it, so importing this package is
cheap.

Reading and writing files:

* :func:`read_dxf` / :func:`write_dxf`: DXF 3DFACE, MESH, POLYFACE and
  POLYMESH entities (ASCII DXF read by a vectorised scanner, ezdxf for what
  it declines), the file's own vertices in the file's own order.
* :func:`read_mesh` / :func:`write_mesh`: OBJ, PLY, STL and OFF, never
  merging or reordering anything behind the caller's back (all four read
  here in file order, polygons fanned in place, STL three points per
  triangle; coordinates written so that they round-trip).

Converting meshes:

* :func:`to_arrays`: a ``pyvista.PolyData``, a ``trimesh.Trimesh`` or a
  ``(points, triangles)`` pair to validated float64 / int64 arrays.
* :func:`to_trimesh`, :func:`to_polydata`: the other way.
"""

from ._convert import to_arrays, to_polydata, to_trimesh
from ._dxf import DxfMesh, read_dxf, write_dxf
from ._files import read_mesh, write_mesh

__all__ = [
    "DxfMesh",
    "read_dxf",
    "write_dxf",
    "read_mesh",
    "write_mesh",
    "to_arrays",
    "to_trimesh",
    "to_polydata",
]
