"""Inside/outside through VTK's vtkSelectEnclosedPoints (via pyvista).

VTK casts rays and counts the crossings, so the answer does not depend on the
winding.  The caller centres mesh and queries first; the surface is not
re-checked here for closure (``inside_solid(check=True)`` does that with
manifold3d).
"""

from __future__ import annotations

import numpy as np

from geoml_math._lazy import foreign_errors, require

__all__ = ["inside_by_vtk"]

#: VTK's intersection tolerance, as a fraction of the surface's bounding box.
TOLERANCE = 1e-6


def inside_by_vtk(
    points: np.ndarray, triangles: np.ndarray, queries: np.ndarray
) -> np.ndarray:
    """Whether each query is inside the closed surface, asking VTK.

    Parameters
    ----------
    points : (n, 3) ndarray of float64
        Centred mesh vertices.
    triangles : (m, 3) ndarray of int64
    queries : (k, 3) ndarray of float64
        Centred locations.

    Returns
    -------
    inside : (k,) ndarray of bool
    """
    pv = require("pyvista", "inside_solid(method='vtk')", "vtk")
    modeling = require(
        "vtkmodules.vtkFiltersModeling", "inside_solid(method='vtk')", "vtk"
    )
    if queries.shape[0] == 0:
        return np.zeros(0, dtype=bool)
    with foreign_errors("VTK's vtkSelectEnclosedPoints"):
        surface = pv.PolyData.from_regular_faces(
            np.ascontiguousarray(points, dtype=np.float64), triangles
        )
        cloud = pv.PolyData(np.ascontiguousarray(queries, dtype=np.float64))
        select = modeling.vtkSelectEnclosedPoints()
        select.SetInputData(cloud)
        select.SetSurfaceData(surface)
        select.SetTolerance(TOLERANCE)
        select.CheckSurfaceOff()
        select.Update()
        out = pv.wrap(select.GetOutput())
        return np.asarray(out.point_data["SelectedPoints"]).astype(bool)
