"""A single-valued sheet asked its elevation, through matplotlib.tri.

matplotlib is spoken in ``adapters/_mpl_tri.py``, which builds the
interpolator from a recipe of arrays (:class:`SheetRecipe`) that pickles, so
a dask array of locations is answered block by block with the recipe in the
graph once and the interpolator rebuilt once per worker process.  matplotlib
is imported only when a sheet is built or asked: ``import
geoml_math.geometry`` does not load it.
"""

from __future__ import annotations

import numpy as np

from geoml_math._blockwise import check_coordinates, is_dask_array, map_points
from geoml_math._numeric import (
    DEFAULT_PRECISION,
    FLOAT,
    FLOAT_MAX,
    SINGLE_VALUED_TOLERANCE,
    box_spread,
    reach,
)
from geoml_math._typing import ArrayLike, FloatArray, MeshLike
from geoml_math._validation import as_points
from geoml_math.adapters._convert import mesh_pair
from geoml_math.adapters._mpl_tri import (
    SheetInterpolator,
    SheetRecipe,
    is_tri_interpolator,
)
from geoml_math.geometry._weld import check_precision, weld_groups

__all__ = ["sheet_interpolator", "sheet_elevation"]

#: Attribute of the interpolator holding its recipe, whose ``origin`` is the
#: (x, y) its triangulation is centred on: sheet_elevation subtracts it from
#: the locations asked.
_RECIPE = "_geoml_sheet"


def sheet_interpolator(
    points: ArrayLike | MeshLike,
    triangles: ArrayLike | None = None,
    *,
    precision: int = DEFAULT_PRECISION,
) -> SheetInterpolator:
    """Prepares a sheet to be asked its elevation.

    The sheet must be single valued: checking that is the caller's
    business, and :func:`open_edges` is what tells a sheet from a body.
    matplotlib takes a folded triangulation without complaint, answering
    with whichever of its sheets it happens to find.

    Parameters
    ----------
    points : (n, 3) array_like, or a mesh
        Vertex coordinates; or the whole surface (a Trimesh, a PolyData, a
        ``read_dxf`` result, a ``(points, triangles)`` tuple), no triangles.
    triangles : (m, 3) array_like of int, optional
        Vertex indices, at least one triangle; left out when ``points`` is a
        whole mesh.
    precision : int, default 6
        Decimal places the (x, y) locations are welded to when finding which
        triangle a location falls in, as in :func:`weld`. Keyword only.

    Returns
    -------
    interpolator : matplotlib.tri.LinearTriInterpolator
        To be handed to :func:`sheet_elevation`. Its triangulation is
        centred on the points' mean (x, y), so it keeps full resolution at
        mine-grid coordinates; :func:`sheet_elevation` accounts for that.

    Raises
    ------
    ValueError
        No triangles, no triangle with a projected area, a projection
        matplotlib cannot search (triangles overlapping in plan: the sheet
        is folded; see :func:`single_valued`), or coordinates whose
        interpolation planes overflow float64: with ``s`` the largest
        half-side of the points' (x, y) box and ``z`` the largest height in
        magnitude, ``s**2 * max(z, 1)`` at most 2.2e307 (an eighth of the
        largest float64). Welding at ``precision`` bounds ``s`` first, near
        ``1e18 / 10**precision``.

    See Also
    --------
    sheet_elevation, single_valued

    Notes
    -----
    Triangles standing vertically (projected area within 1e-9 of the
    largest) are masked: a cliff has no elevation along the line of its
    face, and its top and bottom edges lie over one another in plan, which
    matplotlib's trapezoid-map search refuses. That search is built on the
    (x, y) locations welded to ``precision``, so the two edges of a cliff
    are one line in plan; the heights are still read from each triangle's
    own corners, so the sheet steps cleanly at the cliff.

    Examples
    --------
    >>> from geoml_math.geometry import sheet_interpolator, sheet_elevation
    >>> f = sheet_interpolator([[0, 0, 0], [2, 0, 2], [0, 2, 0]], [[0, 1, 2]])
    >>> sheet_elevation(f, [[0.5, 0.5], [3.0, 3.0]]).tolist()
    [0.5, nan]
    """
    precision = check_precision(precision)
    pts, tri = mesh_pair(points, triangles, allow_empty=False)
    _check_plane_products(pts)
    with np.errstate(over="ignore"):
        origin = pts[:, :2].mean(axis=0)
    if not np.isfinite(origin).all():  # coordinates near 1e308: the box's
        origin = box_spread(pts[:, :2])[0]
    xy = pts[:, :2] - origin

    # The search: (x, y) welded, so a cliff's top and bottom edges coincide.
    group, first = weld_groups(xy, precision)
    wxy = xy[first]
    wtri = group[tri]
    a, b, c = wxy[wtri[:, 0]], wxy[wtri[:, 1]], wxy[wtri[:, 2]]
    u, v = b - a, c - a
    twice = np.abs(u[:, 0] * v[:, 1] - u[:, 1] * v[:, 0])
    flat = twice <= SINGLE_VALUED_TOLERANCE * float(twice.max())
    if flat.all():
        raise ValueError(
            f"triangles ({tri.shape[0]} of them) all stand vertically: the "
            "sheet has no projected area to interpolate over"
        )
    # The heights: each triangle's own corners.
    recipe = SheetRecipe(xy, tri, pts[:, 2].copy(), wxy, wtri, flat, origin)
    try:
        interpolator = recipe.built()
    except RuntimeError as exc:
        raise ValueError(
            f"matplotlib cannot search this sheet ({exc}): triangles overlap "
            "in plan, so it is not single valued (see single_valued)"
        ) from None
    setattr(interpolator, _RECIPE, recipe)
    return interpolator


def _check_plane_products(pts: np.ndarray) -> None:
    """Refuse coordinates whose plane coefficients overflow float64.

    matplotlib takes each plane's normal (products of the corners' (x, y)
    and height differences) and its dot product with a corner: terms of
    about ``s * s * |z|``, with ``s`` the (x, y) spread and ``z`` the heights
    as given (not centred).
    """
    limit = FLOAT_MAX / 8.0
    z = reach(pts[:, 2])
    r = reach(pts[:, :2])  # the spread is at most the reach
    if r * r * max(z, 1.0) <= limit:  # (float products: inf, never an error)
        return
    _, s = box_spread(pts[:, :2])
    if s * s * max(z, 1.0) > limit:
        raise ValueError(
            "points spread too far for a sheet's interpolation planes: their "
            f"(x, y) lie up to {s:.3g} from the centre of their box and their "
            f"heights reach {z:.3g}, and the planes take products of the "
            f"(x, y) spread squared and the heights, which must stay within "
            f"{limit:.3g}"
        )


def sheet_elevation(
    interpolator: SheetInterpolator, coordinates: ArrayLike
) -> FloatArray:
    """The sheet's height over each location, NaN past its edge.

    Parameters
    ----------
    interpolator : matplotlib.tri.LinearTriInterpolator
        From :func:`sheet_interpolator` (any matplotlib ``TriInterpolator``
        is accepted).
    coordinates : (n, 2) or (n, 3) array_like or dask.array.Array
        Locations; only the first two columns are read.  A dask array
        (chunked along the locations) gives a lazy dask array back, mapped
        block by block with the sheet's recipe in the graph once (needs the
        ``dask`` extra, and an interpolator from :func:`sheet_interpolator`).

    Returns
    -------
    elevation : (n,) ndarray of float64
        One height per location, NaN where the sheet does not reach (a lazy
        dask array for dask locations).

    See Also
    --------
    sheet_interpolator

    Examples
    --------
    >>> from geoml_math.geometry import sheet_interpolator, sheet_elevation
    >>> f = sheet_interpolator([[0, 0, 1], [1, 0, 1], [0, 1, 1]], [[0, 1, 2]])
    >>> sheet_elevation(f, [[0.25, 0.25, 99.0], [2.0, 0.0, 0.0]]).tolist()
    [1.0, nan]
    """
    if not is_tri_interpolator(interpolator):
        raise TypeError(
            "interpolator must be a matplotlib.tri.LinearTriInterpolator from "
            f"sheet_interpolator, got {type(interpolator).__name__}"
        )
    recipe = getattr(interpolator, _RECIPE, None)
    if is_dask_array(coordinates):  # a lazy dask array back, block by block
        if recipe is None:
            raise TypeError(
                "a dask sheet_elevation needs the LinearTriInterpolator "
                "sheet_interpolator returns (it carries the arrays workers "
                f"rebuild it from), got another {type(interpolator).__name__}"
            )
        query = check_coordinates(coordinates, "coordinates", (2, 3))
        feature = "sheet_elevation on a dask array"
        return map_points(_sheet_block, query, recipe, dtype=FLOAT, feature=feature)
    origin = None if recipe is None else recipe.origin
    return _elevation(interpolator, origin, coordinates)


def _elevation(interpolator, origin, coordinates):
    """Heights at the locations (checked here), less ``origin`` if there is one."""
    xy = as_points(coordinates, "coordinates", dims=(2, 3))[:, :2]
    if origin is not None:
        # No finite location overflows here: a sheet spread little enough
        # to be accepted has its origin within about 1e154 of zero.
        xy = xy - origin
    z = interpolator(xy[:, 0], xy[:, 1])
    return np.ma.filled(np.ma.asarray(z, dtype=FLOAT), np.nan)


def _sheet_block(recipe, block):
    """One dask block's heights, on the interpolator rebuilt once per process."""
    return _elevation(recipe.built(), recipe.origin, block)
