"""Mesh arguments in and out: pyvista, trimesh and ``(points, triangles)`` pairs.

A *mesh argument* (``inside_solid(mesh, ...)``) may be a ``pyvista.PolyData``,
a ``trimesh.Trimesh`` or a ``(points, triangles)`` pair.  :func:`to_arrays`
turns any of them into checked float64 / int64 arrays, which is all the core
ever sees; :func:`to_trimesh` and :func:`to_polydata` go the other way.

Nothing here merges vertices, drops faces or reorders anything: the arrays that
come out index the same vertices in the same order as the object that went in
(trimesh objects are built with ``process=False`` for that reason).
"""

from __future__ import annotations

from typing import Any, cast

import numpy as np

from geoml_math._lazy import require
from geoml_math._typing import ArrayLike, FloatArray, IntArray, MeshLike
from geoml_math._validation import as_mesh

__all__ = ["to_arrays", "mesh_pair", "to_trimesh", "to_polydata"]

_KINDS = (
    "a pyvista.PolyData, a trimesh.Trimesh, a mesh read_dxf returned "
    "or a (points, triangles) pair"
)


def _module_of(obj) -> str:
    return type(obj).__module__.split(".", 1)[0]


def _polydata_arrays(mesh, name: str):
    """Vertices and triangles of a PolyData, triangulating other polygons."""
    pv = require("pyvista", f"reading {name} as a pyvista mesh", "vtk")
    if not isinstance(mesh, pv.PolyData):
        raise TypeError(
            f"{name} must be {_KINDS}; got a {type(mesh).__name__} "
            "(extract its surface first, e.g. with .extract_surface())"
        )
    # VTK's own counts: pyvista's ``n_faces`` raises in 0.43-0.46 and changed
    # meaning after, so it is not asked.
    if mesh.GetNumberOfStrips() or (
        mesh.GetNumberOfPolys() and not mesh.is_all_triangles
    ):
        # vtkTriangleFilter: splits polygons and strips, keeps the points.
        mesh = mesh.triangulate()
    points = np.asarray(mesh.points)
    if mesh.GetNumberOfPolys():
        triangles = np.asarray(mesh.regular_faces)
    else:
        triangles = np.zeros((0, 3), dtype=np.int64)
    return points, triangles


def to_arrays(
    mesh: MeshLike, name: str = "mesh", *, allow_empty: bool = False
) -> tuple[FloatArray, IntArray]:
    """Read a mesh argument as checked vertex and triangle arrays.

    Parameters
    ----------
    mesh : pyvista.PolyData or trimesh.Trimesh or (points, triangles) pair
        The surface; a pair is ``(points, triangles)`` with points
        ``(n, 3)`` and triangles ``(m, 3)`` integer indices.  A PolyData
        whose faces are not all triangles (quads, polygons, triangle strips)
        is triangulated by VTK's triangle filter; its lines and vertices are
        ignored.
    name : str
        The argument's name, used in error messages.
    allow_empty : bool
        When False (the default) a mesh with no triangles raises ``ValueError``.

    Returns
    -------
    points : (n, 3) ndarray of float64
        The vertices, in the order the mesh holds them (never merged).  May be
        the caller's own array: treat it as read-only.
    triangles : (m, 3) ndarray of int64
        Vertex indices of each triangle, checked to lie in ``[0, n)``.

    Raises
    ------
    TypeError
        If ``mesh`` is none of the accepted kinds.
    ValueError
        If the arrays have the wrong shape, hold NaN or infinite coordinates or
        out-of-range indices, or (unless ``allow_empty``) there are no
        triangles.

    Examples
    --------
    >>> pts, tri = to_arrays(([[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[0, 1, 2]]))
    >>> pts.dtype, tri.dtype, tri.shape
    (dtype('float64'), dtype('int64'), (1, 3))
    """
    obj: Any = mesh  # told apart by what it is, below
    if _is_read_mesh(obj):
        points, triangles = obj.points, obj.triangles
    elif isinstance(obj, (tuple, list)):
        if len(obj) != 2:
            raise ValueError(
                f"{name} must be {_KINDS}; got a {type(obj).__name__} of "
                f"length {len(obj)}"
            )
        points, triangles = obj
    elif _module_of(obj) == "trimesh" and hasattr(obj, "faces"):
        points, triangles = np.asarray(obj.vertices), np.asarray(obj.faces)
    elif _module_of(obj) in ("pyvista", "vtkmodules"):
        if _module_of(obj) == "vtkmodules":
            pv = require("pyvista", f"reading {name} as a VTK mesh", "vtk")
            obj = pv.wrap(obj)
        points, triangles = _polydata_arrays(obj, name)
    else:
        raise TypeError(f"{name} must be {_KINDS}; got a {type(obj).__name__}")
    return as_mesh(
        points,
        triangles,
        points_name=f"{name} points",
        triangles_name=f"{name} triangles",
        allow_empty=allow_empty,
    )


def _is_read_mesh(obj) -> bool:
    """A reader's named tuple (``DxfMesh``): it has points and triangles."""
    fields = getattr(type(obj), "_fields", ())
    return "points" in fields and "triangles" in fields


def _is_mesh_object(obj) -> bool:
    if isinstance(obj, np.ndarray):  # trimesh's TrackedArray among them
        return False
    return _is_read_mesh(obj) or _module_of(obj) in ("trimesh", "pyvista", "vtkmodules")


def mesh_pair(
    points: ArrayLike | MeshLike,
    triangles: ArrayLike | None = None,
    *,
    allow_empty: bool = True,
) -> tuple[FloatArray, IntArray]:
    """The checked arrays of a public function's ``(points, triangles)``.

    Every public function whose first parameters are ``points, triangles``
    takes either the two arrays or one whole mesh as ``points`` with
    ``triangles`` left out: a ``trimesh.Trimesh``, a ``pyvista.PolyData``, a
    ``DxfMesh`` from ``read_dxf`` or a ``(points, triangles)`` tuple.

    Parameters
    ----------
    points : (n, 3) array_like or mesh
        The vertices, or the whole mesh.
    triangles : (m, 3) array_like of int, optional
        The vertex indices; left out (None) when ``points`` is a mesh.
    allow_empty : bool
        When False, a mesh with no triangles raises ``ValueError``.

    Returns
    -------
    points : (n, 3) ndarray of float64
        In the mesh's own order, never merged; may be the caller's array.
    triangles : (m, 3) ndarray of int64

    Raises
    ------
    TypeError
        If ``triangles`` is left out and ``points`` is no mesh, or a mesh is
        given together with ``triangles`` (a further positional argument
        landed in ``triangles``: pass it by keyword).

    Examples
    --------
    >>> pts, tri = mesh_pair(([[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[0, 1, 2]]))
    >>> tri.tolist()
    [[0, 1, 2]]
    """
    if triangles is None:
        if not (_is_mesh_object(points) or isinstance(points, tuple)):
            raise TypeError(
                "triangles is missing: pass the (points, triangles) arrays, or "
                f"one whole mesh as points ({_KINDS}); got points as a "
                f"{type(points).__name__} and no triangles"
            )
        return to_arrays(cast("MeshLike", points), "mesh", allow_empty=allow_empty)
    if _is_mesh_object(points):
        raise TypeError(
            f"points is a whole mesh (a {type(points).__name__}), so triangles "
            f"must be left out; got triangles as a {type(triangles).__name__} "
            "(a further argument given by position lands there: pass it by "
            "keyword)"
        )
    return as_mesh(cast("ArrayLike", points), triangles, allow_empty=allow_empty)


def to_trimesh(points: ArrayLike | MeshLike, triangles: ArrayLike | None = None) -> Any:
    """Build a ``trimesh.Trimesh`` that holds exactly these arrays.

    Parameters
    ----------
    points : (n, 3) array_like, or a mesh
        Vertex coordinates; or the whole surface (a Trimesh, a PolyData, a
        ``read_dxf`` result, a ``(points, triangles)`` tuple), no triangles.
    triangles : (m, 3) array_like of int, optional
        Vertex indices; left out when ``points`` is a whole mesh.

    Returns
    -------
    mesh : trimesh.Trimesh
        Built with ``process=False``: no vertex is merged and no face dropped,
        so ``mesh.vertices`` and ``mesh.faces`` equal the arrays given.

    Examples
    --------
    >>> m = to_trimesh([[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[0, 1, 2]])
    >>> m.vertices.shape, m.faces.shape
    ((3, 3), (1, 3))
    """
    pts, tri = mesh_pair(points, triangles)
    trimesh = require("trimesh", "to_trimesh")
    return trimesh.Trimesh(vertices=pts, faces=tri, process=False, validate=False)


def to_polydata(
    points: ArrayLike | MeshLike, triangles: ArrayLike | None = None
) -> Any:
    """Build a ``pyvista.PolyData`` of these triangles.

    Parameters
    ----------
    points : (n, 3) array_like, or a mesh
        Vertex coordinates; or the whole surface (a Trimesh, a PolyData, a
        ``read_dxf`` result, a ``(points, triangles)`` tuple), no triangles.
    triangles : (m, 3) array_like of int, optional
        Vertex indices; left out when ``points`` is a whole mesh.

    Returns
    -------
    mesh : pyvista.PolyData
        The points in the same order (float64) and one triangle cell per row.

    Examples
    --------
    >>> m = to_polydata([[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[0, 1, 2]])
    >>> m.n_points, m.n_cells
    (3, 1)
    """
    pts, tri = mesh_pair(points, triangles)
    pv = require("pyvista", "to_polydata", "vtk")
    if tri.shape[0] == 0:
        return pv.PolyData(pts.copy())
    return pv.PolyData.from_regular_faces(pts.copy(), tri)
