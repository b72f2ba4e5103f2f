"""Distance from points to a triangulated surface, through libigl.

libigl's ``point_mesh_squared_distance`` builds an AABB tree over the
triangles and answers the exact nearest point of the surface for each query,
in double precision.  The caller centres mesh and queries first when the
coordinates are far from the origin for their spread.
"""

from __future__ import annotations

import numpy as np

from geoml_math._lazy import foreign_errors, require

__all__ = ["point_mesh_distance"]


def point_mesh_distance(
    queries: np.ndarray, points: np.ndarray, triangles: np.ndarray
) -> np.ndarray:
    """Distance from each query to the nearest point of the triangles.

    Parameters
    ----------
    queries : (k, 3) ndarray of float64
        Locations.
    points : (n, 3) ndarray of float64
        Mesh vertices.
    triangles : (m, 3) ndarray of int64
        Vertex indices, ``m >= 1``.

    Returns
    -------
    distance : (k,) ndarray of float64
        Non-negative (a squared distance rounded below zero reads 0).

    Examples
    --------
    >>> pts = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], dtype=float)
    >>> point_mesh_distance(np.array([[0.25, 0.25, 2.0]]), pts, np.array([[0, 1, 2]]))
    array([2.])
    """
    igl = require("igl", "hausdorff")
    with foreign_errors("libigl's point_mesh_squared_distance"):
        sq, _, _ = igl.point_mesh_squared_distance(
            np.ascontiguousarray(queries, dtype=np.float64),
            np.ascontiguousarray(points, dtype=np.float64),
            np.ascontiguousarray(triangles, dtype=np.int64),
        )
    return np.sqrt(np.maximum(np.asarray(sq, dtype=np.float64), 0.0))
