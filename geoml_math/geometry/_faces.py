"""Measures of a triangulation's faces: normals, area, volume, projection.

None of these weld: they read the triangles as indexed.  Every one is a
handful of vectorized passes over the corners.  (Splitting faces of more
corners into triangles is ``_fans``.)
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from geoml_math._numeric import FLOAT, SINGLE_VALUED_TOLERANCE, unit_frame
from geoml_math._triangles import (
    triangle_areas,
    vertex_cross_sums,
    volume_determinants,
)
from geoml_math._typing import ArrayLike, FloatArray, MeshLike
from geoml_math._validation import (
    as_float,
    as_points,
    check_representable,
    check_spread,
)
from geoml_math.adapters._convert import mesh_pair

__all__ = [
    "vertex_normals",
    "area",
    "single_valued",
    "signed_volume",
    "bounding_box",
]


def _in_frame(
    points: np.ndarray, triangles: np.ndarray
) -> tuple[np.ndarray, float, np.ndarray]:
    """``(frame, scale, corners)``: the points in ``unit_frame``'s units (the
    points themselves when ordinary) and those to check the spread on.  Only
    the vertices used set a frame (and are checked): one no triangle uses,
    at 1e308, neither refuses a measure nor shrinks the mesh to nothing (it
    is set to the frame's origin)."""
    frame, scale, _ = unit_frame(points)
    if frame is points:
        return points, 1.0, points
    used = np.zeros(points.shape[0], dtype=bool)
    used[triangles.reshape(-1)] = True
    corners = points[used]
    _, scale, origin = unit_frame(corners)
    with np.errstate(over="ignore", invalid="ignore"):
        frame = (points - origin) * scale
    frame[~used] = 0.0
    return frame, scale, corners


def _corners(
    points: np.ndarray, triangles: np.ndarray
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    return (
        np.take(points, triangles[:, 0], axis=0),
        np.take(points, triangles[:, 1], axis=0),
        np.take(points, triangles[:, 2], axis=0),
    )


def vertex_normals(
    points: ArrayLike | MeshLike, triangles: ArrayLike | None = None
) -> FloatArray:
    """The unit normal at each vertex, from the triangles meeting there.

    A DXF file carries no normals and a surface keeps one per vertex, as
    marching cubes hands them over. The cross product of a triangle's edges
    has twice the triangle's area for its length, so summing the face
    normals before normalizing weights each one by its area, which keeps a
    large face from being outvoted by the slivers around it.

    Parameters
    ----------
    points : (n, 3) array_like, or a mesh
        Vertex coordinates; or the whole surface (a Trimesh, a PolyData, a
        ``read_dxf`` result, a ``(points, triangles)`` tuple), no triangles.
    triangles : (m, 3) array_like of int, optional
        Vertex indices; left out when ``points`` is a whole mesh.

    Returns
    -------
    normals : (n, 3) ndarray of float64
        Unit vectors, one per vertex, on the side the triangles' winding
        faces (counter-clockwise seen from the front). A vertex no triangle
        uses, or whose triangles' normals cancel, gets the zero vector.

    Raises
    ------
    ValueError
        A bad shape, NaN or infinite coordinates, or an index out of range.
        Every finite coordinate is supported, 1e308 and subnormals included:
        the cross products are taken in units scaled by a power of two
        (``_numeric.unit_frame``), and a sum whose squares underflow is
        normalized from its largest component: only a vertex whose triangles
        are all some 1e-160 times smaller than the points' spread gets no
        normal.

    See Also
    --------
    weld, point_normals

    Notes
    -----
    No welding: an unwelded mesh gives each copy of a vertex the normal of
    its own triangles only. Weld first for smooth normals.

    Examples
    --------
    A square in the plane z = 0, wound counter-clockwise, faces up; the
    unused vertex 4 gets no normal:

    >>> from geoml_math.geometry import vertex_normals
    >>> n = vertex_normals(
    ...     [[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [5, 5, 5]],
    ...     [[0, 1, 2], [0, 2, 3]])
    >>> n.tolist()[0], n.tolist()[4]
    ([0.0, 0.0, 1.0], [0.0, 0.0, 0.0])
    """
    pts, tri = mesh_pair(points, triangles)
    # The triangles are checked (mesh_pair): the per-vertex sums may skip it.
    normals = vertex_cross_sums(_in_frame(pts, tri)[0], tri)
    # Normalize in place, dividing the whole array at once (no boolean
    # gathers unless some vertex has no normal).
    length = np.einsum("ij,ij->i", normals, normals)
    np.sqrt(length, out=length)
    ok = length > 0
    if ok.all():
        normals /= length[:, None]
    else:  # unused, or the squares underflowed
        length[~ok] = 1.0
        normals /= length[:, None]
        normals[~ok] = _rescaled_units(normals[~ok])
    return normals


def _rescaled_units(v: np.ndarray) -> np.ndarray:
    """Unit vectors of rows whose squares underflowed (zero rows stay 0)."""
    big = np.abs(v).max(axis=1)
    nonzero = big > 0
    v = v[nonzero] / big[nonzero, None]  # largest component 1: squares fit
    out = np.zeros((nonzero.size, v.shape[1]), dtype=FLOAT)
    out[nonzero] = v / np.sqrt(np.einsum("ij,ij->i", v, v))[:, None]
    return out


def area(points: ArrayLike | MeshLike, triangles: ArrayLike | None = None) -> float:
    """The surface area of a triangulation.

    Meaningful whether or not the surface closes, unlike its volume.

    Parameters
    ----------
    points : (n, 3) array_like, or a mesh
        Vertex coordinates; or the whole surface (a Trimesh, a PolyData, a
        ``read_dxf`` result, a ``(points, triangles)`` tuple), no triangles.
    triangles : (m, 3) array_like of int, optional
        Vertex indices; left out when ``points`` is a whole mesh.

    Returns
    -------
    area : float
        The sum of the triangles' areas; 0.0 with no triangles.

    Raises
    ------
    ValueError
        A bad shape, NaN or infinite coordinates, an index out of range, or
        points spread so far that the area overflows float64: the farthest
        coordinate at most 1.34e154 from the centre of the points' box (its
        square must fit; only the vertices the triangles use count once the
        points reach beyond 1.6e60), and the sum itself at most 1.8e308.

    See Also
    --------
    signed_volume

    Notes
    -----
    Does not weld: a triangle listed twice counts twice. Each area is half
    the length of ``(p1 - p0) x (p2 - p0)``; the differences are taken
    before anything else, so mine-grid coordinates cost no accuracy.

    Examples
    --------
    >>> from geoml_math.geometry import area
    >>> area([[0, 0, 0], [2, 0, 0], [0, 3, 0]], [[0, 1, 2]])
    3.0
    """
    return _measure(
        points, triangles, 2, "area", lambda p, t: float(triangle_areas(p, t).sum())
    )


def single_valued(
    points: ArrayLike | MeshLike,
    triangles: ArrayLike | None = None,
    tolerance: float = SINGLE_VALUED_TOLERANCE,
) -> bool:
    """Whether a surface stands at one height over each (x, y).

    True where every triangle projects onto the ground the same way round.
    A fold or an overhang turns some of them over, and a closed body turns
    its whole underside over, so both are caught. Triangles standing
    vertically project to nothing at all and are allowed: a cliff is single
    valued everywhere except along the line of its face.

    Parameters
    ----------
    points : (n, 3) array_like, or a mesh
        Vertex coordinates; or the whole surface (a Trimesh, a PolyData, a
        ``read_dxf`` result, a ``(points, triangles)`` tuple), no triangles.
    triangles : (m, 3) array_like of int, optional
        Vertex indices; left out when ``points`` is a whole mesh.
    tolerance : float, default 1e-9
        Projected areas this much smaller than the largest count as nothing.

    Returns
    -------
    single_valued : bool
        False only when some triangles project counter-clockwise and others
        clockwise, both by more than ``tolerance`` times the largest
        projected area. True for a mesh with no triangles.

    Raises
    ------
    ValueError
        A bad shape, NaN or infinite coordinates, an index out of range, or
        a negative or non-finite ``tolerance``. Every finite coordinate is
        supported: the projected areas are compared in units scaled by a
        power of two.

    See Also
    --------
    sheet_interpolator, open_edges

    Notes
    -----
    The projected signed area (twice it) of a triangle is
    ``(x1 - x0) (y2 - y0) - (x2 - x0) (y1 - y0)``. Either winding is
    accepted as long as it is the same throughout: a sheet wound downward
    is still single valued. Does not weld.

    Examples
    --------
    A flat square is single valued:

    >>> from geoml_math.geometry import single_valued
    >>> pts = [[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0],
    ...        [1, 0, 1], [0.5, 0.5, 1]]
    >>> single_valued(pts, [[0, 1, 2], [0, 2, 3]])
    True

    A vertical wall above the edge (0, 1) projects to nothing and is allowed;
    a triangle folded back over the first is not:

    >>> single_valued(pts, [[0, 1, 2], [0, 2, 3], [0, 1, 4]])
    True
    >>> single_valued(pts, [[0, 1, 2], [2, 1, 5]])
    False
    """
    tolerance = as_float(tolerance, "tolerance", nonnegative=True)
    pts, tri = mesh_pair(points, triangles)
    if tri.shape[0] == 0:
        return True
    p0, p1, p2 = _corners(_in_frame(pts[:, :2], tri)[0], tri)
    u = p1 - p0
    v = p2 - p0
    signed = u[:, 0] * v[:, 1] - v[:, 0] * u[:, 1]
    limit = tolerance * float(np.abs(signed).max())
    return not (bool((signed > limit).any()) and bool((signed < -limit).any()))


def signed_volume(
    points: ArrayLike | MeshLike, triangles: ArrayLike | None = None
) -> float:
    """The volume a closed surface encloses, negative if it is wound inwards.

    Each triangle forms a tetrahedron with a fixed point, whose signed
    volume is a sixth of the determinant of its corners; over a closed
    surface those add up to what it encloses, wherever the point happens to
    be. The point is the vertices' own centre rather than the origin, whose
    tetrahedra at mine-grid coordinates are vast and cancel one another down
    to the answer within rounding. The sign is the useful part: it says
    which way the triangles face taken together.

    Parameters
    ----------
    points : (n, 3) array_like, or a mesh
        Vertex coordinates; or the whole surface (a Trimesh, a PolyData, a
        ``read_dxf`` result, a ``(points, triangles)`` tuple), no triangles.
    triangles : (m, 3) array_like of int, optional
        Vertex indices, of a closed surface; left out when ``points`` is a
        whole mesh.

    Returns
    -------
    volume : float
        Positive where the triangles face outwards, negative where they face
        in; 0.0 with no triangles. Meaningless for a surface that is not
        closed.

    Raises
    ------
    ValueError
        A bad shape, NaN or infinite coordinates, an index out of range, or
        points spread so far that the volume overflows float64: the farthest
        coordinate at most 5.64e102 from the centre of the points' box (its
        cube must fit; only the vertices the triangles use count once the
        points reach beyond 1.6e60), and the sum itself at most 1.8e308.

    See Also
    --------
    open_edges, reversed_edges

    Notes
    -----
    The centre is the mean of all the points given, used or not (for
    coordinates rescaled to fit float64, a point within the box of those
    used). Does not weld.

    Examples
    --------
    A unit cube far out on a mine grid, wound outwards and then inwards:

    >>> import numpy as np
    >>> from geoml_math.geometry import signed_volume
    >>> pts = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0],
    ...                 [0, 0, 1], [1, 0, 1], [1, 1, 1], [0, 1, 1]], float)
    >>> tri = np.array([[0, 2, 1], [0, 3, 2], [4, 5, 6], [4, 6, 7],
    ...                 [0, 1, 5], [0, 5, 4], [2, 3, 7], [2, 7, 6],
    ...                 [1, 2, 6], [1, 6, 5], [3, 0, 4], [3, 4, 7]])
    >>> signed_volume(pts + [6e6, 6e6, 1e3], tri)
    1.0
    >>> signed_volume(pts, tri[:, ::-1])
    -1.0
    """
    return _measure(points, triangles, 3, "signed volume", _volume)


def _volume(points: np.ndarray, triangles: np.ndarray) -> float:
    det = volume_determinants(points, triangles, points.mean(axis=0))
    return float(det.sum() / 6.0)


def _measure(
    points: ArrayLike | MeshLike,
    triangles: ArrayLike | None,
    power: int,
    what: str,
    kernel: Callable[[np.ndarray, np.ndarray], float],
) -> float:
    """``kernel(points, triangles)``, a sum over the triangles growing with
    the points' spread to ``power``, in ``_in_frame``'s units and checked:
    0.0 with no triangles."""
    pts, tri = mesh_pair(points, triangles)
    if tri.shape[0] == 0:
        return 0.0
    frame, scale, corners = _in_frame(pts, tri)
    check_spread(corners, "points", power=power, what=what)
    value = kernel(frame, tri)
    for _ in range(power):  # (scale**power could underflow)
        value /= scale
    return check_representable(value, corners, "points", what=what)


def bounding_box(points: ArrayLike) -> tuple[FloatArray, float]:
    """Computes a point set's bounding box and its diagonal.

    Parameters
    ----------
    points : (n, d) array_like
        A set of coordinates, ``d`` of 1, 2 or 3, at least one row.

    Returns
    -------
    bbox : (2, d) ndarray of float64
        The minimum (row 0) and maximum (row 1) in each direction.
    d : float
        The box's diagonal length.

    Raises
    ------
    ValueError
        No points (an empty set has no box), NaN or infinite coordinates, or
        a diagonal beyond the largest float64 (1.8e308; e.g. coordinates
        from -1e308 to 1e308). The box itself is exact for every finite
        input.

    Examples
    --------
    >>> from geoml_math.geometry import bounding_box
    >>> box, d = bounding_box([[0, 0, 0], [3, 4, 12], [1, 1, 1]])
    >>> box.tolist(), d
    ([[0.0, 0.0, 0.0], [3.0, 4.0, 12.0]], 13.0)
    """
    pts = as_points(points, "points", dims=(1, 2, 3), min_rows=1)
    box = np.stack([pts.min(axis=0), pts.max(axis=0)])
    frame, scale, _ = unit_frame(box)  # the box itself unless it over/underflows
    d = float(np.linalg.norm(frame[1] - frame[0])) / scale
    return box, check_representable(d, pts, "points", what="bounding-box diagonal")
