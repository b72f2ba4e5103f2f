"""Rotations and angles: azimuth, dip and rake in degrees.

World coordinates are x east, y north, z up.  A rotation matrix's rows are the
local axes written in world coordinates and it is applied as ``local @ R``:

* row 1 points along the azimuth (clockwise from north, +y) and plunges by
  the dip (positive dip points downward);
* row 0 is horizontal at azimuth + 90 when the rake is 0, and a positive rake
  tilts it downward about row 1;
* row 2 is ``row 0 x row 1``, the upward normal of the plane.

In terms of the elementary right-handed rotations about the world axes,
``R = (Rz(-azimuth) @ Rx(-dip) @ Ry(rake)).T``: the azimuth turns about z,
the dip about the turned x axis and the rake about the twice-turned y axis
(an intrinsic z-x-y sequence).  CONVENTIONS.md writes this product as
"Rz Ry Rx", naming the azimuth, dip and rake factors in that order.
"""

from __future__ import annotations

import numpy as np

from geoml_math._numeric import FLOAT, FLOAT_MAX, unit_frame
from geoml_math._typing import ArrayLike, FloatArray
from geoml_math._validation import as_points

#: azimuth, dip and rake, each a float or an array for a stack of matrices.
Angles = tuple[float | FloatArray, float | FloatArray, float | FloatArray]

__all__ = [
    "rotation_matrix",
    "rotation_matrix_from_points",
    "azimuth_from_xy",
    "dip_from_vec",
    "angles_from_rotation_matrix",
    "vector_product",
]

#: Largest departure of ``R @ R.T`` from the identity accepted as a rotation.
_ORTHONORMAL_TOLERANCE = 1e-6
#: Below this horizontal length of rows 0 and 2 (cos dip), the dip is 90 and
#: azimuth and rake turn about the same axis: the rake is then set to 0.
_GIMBAL_TOLERANCE = 1e-12


def _as_real_array(x, name: str) -> np.ndarray:
    """A finite real scalar or array, as float64 (0-d for a scalar)."""
    if isinstance(x, (str, bytes)) or x is None:
        raise TypeError(f"{name} must be a number or an array, got {type(x).__name__}")
    if isinstance(x, bool):
        raise TypeError(f"{name} must be a real number, got {x!r}")
    try:
        arr = np.asarray(x)
    except (ValueError, TypeError) as exc:
        raise ValueError(f"{name} could not be read as an array: {exc}") from None
    if (
        arr.dtype == object
        or arr.dtype == bool
        or not np.issubdtype(arr.dtype, np.number)
        or np.issubdtype(arr.dtype, np.complexfloating)
    ):
        raise TypeError(f"{name} must hold real numbers, got dtype {arr.dtype}")
    arr = arr.astype(FLOAT, copy=False)
    if not np.isfinite(arr).all():
        raise ValueError(f"{name} must be finite, got {arr.tolist()}")
    return arr


def _scalar_or_array(arr: np.ndarray) -> float | FloatArray:
    """A Python float for a 0-d result, else the array."""
    if arr.ndim == 0:
        return float(arr)
    return arr


def _wrap_degrees(deg: np.ndarray) -> np.ndarray:
    """Angles wrapped to [0, 360), never 360 itself and never -0."""
    out = np.mod(deg, 360.0)
    out = np.where(out >= 360.0, 0.0, out)
    return out + 0.0  # turns -0.0 into 0.0


def rotation_matrix(
    azimuth: ArrayLike = 0.0, dip: ArrayLike = 0.0, rake: ArrayLike = 0.0
) -> FloatArray:
    """The rotation whose rows are the local axes of a plane and a line in it.

    Parameters
    ----------
    azimuth : float or array_like
        Direction of row 1 in degrees, clockwise from north (+y).
    dip : float or array_like
        Plunge of row 1 in degrees, positive downward.
    rake : float or array_like
        Turn of row 0 about row 1 in degrees, positive tilting row 0 downward.

    Returns
    -------
    rotmat : (3, 3) ndarray or (..., 3, 3) ndarray
        Rows are the local axes in world coordinates (x east, y north, z up);
        apply as ``local @ rotmat``.  Arrays of angles broadcast together and
        give one matrix per element: (n,) angles give an (n, 3, 3) stack.

    See Also
    --------
    angles_from_rotation_matrix : The inverse, within the canonical ranges.

    Notes
    -----
    ``rotmat = (Rz(-azimuth) @ Rx(-dip) @ Ry(rake)).T`` with ``Ra(t)`` the
    right-handed (counter-clockwise) rotation by ``t`` about world axis ``a``:
    the azimuth turns about z, the dip about the turned x axis and the rake
    about the twice-turned y axis.  Row 1 is
    ``(sin az cos dip, cos az cos dip, -sin dip)``; row 2, the normal of the
    plane, has ``z = cos(dip) cos(rake)``, so it points up whenever
    ``|dip| < 90`` and ``|rake| < 90``.

    Examples
    --------
    Azimuth 90 points row 1 east and row 0 south:

    >>> rotation_matrix(90, 0, 0).round(12) + 0.0
    array([[ 0., -1.,  0.],
           [ 1.,  0.,  0.],
           [ 0.,  0.,  1.]])

    A dip of 30 plunges row 1 thirty degrees down, row 0 stays horizontal:

    >>> rotation_matrix(0, 30, 0).round(3) + 0.0
    array([[ 1.   ,  0.   ,  0.   ],
           [ 0.   ,  0.866, -0.5  ],
           [ 0.   ,  0.5  ,  0.866]])
    """
    az = _as_real_array(azimuth, "azimuth")
    dp = _as_real_array(dip, "dip")
    rk = _as_real_array(rake, "rake")
    try:
        az, dp, rk = np.broadcast_arrays(az, dp, rk)
    except ValueError:
        raise ValueError(
            "azimuth, dip and rake must broadcast together, got shapes "
            f"{az.shape}, {dp.shape} and {rk.shape}"
        ) from None
    a = np.deg2rad(az)
    d = np.deg2rad(dp)
    r = np.deg2rad(rk)
    sa, ca = np.sin(a), np.cos(a)
    sd, cd = np.sin(d), np.cos(d)
    sr, cr = np.sin(r), np.cos(r)
    out = np.empty(az.shape + (3, 3), dtype=FLOAT)
    # row 0: the strike direction, tilted by the rake about row 1
    out[..., 0, 0] = ca * cr - sa * sd * sr
    out[..., 0, 1] = -sa * cr - ca * sd * sr
    out[..., 0, 2] = -cd * sr
    # row 1: along the azimuth, plunging by the dip
    out[..., 1, 0] = sa * cd
    out[..., 1, 1] = ca * cd
    out[..., 1, 2] = -sd
    # row 2: row 0 x row 1, the upward normal
    out[..., 2, 0] = ca * sr + sa * sd * cr
    out[..., 2, 1] = -sa * sr + ca * sd * cr
    out[..., 2, 2] = cd * cr
    return out


def angles_from_rotation_matrix(
    rotmat: ArrayLike,
) -> Angles | float | FloatArray:
    """Azimuth, dip and rake of a rotation matrix.

    Parameters
    ----------
    rotmat : (3, 3) or (2, 2) array_like, or a stack (..., 3, 3) / (..., 2, 2)
        A rotation whose rows are local axes, as :func:`rotation_matrix`
        builds.  A 3 x 3 matrix must be orthonormal and right-handed (within
        1e-6).

    Returns
    -------
    azimuth, dip, rake : float, or (...) ndarrays for a stack
        Degrees: azimuth in [0, 360), dip in [0, 90], rake in [-90, 90].
        A 2 x 2 matrix gives the azimuth alone, read from its second row
        (a float, or an array for a stack).

    Raises
    ------
    ValueError
        If the array is not (..., 3, 3) or (..., 2, 2), is not finite, or a
        3 x 3 matrix is not a proper rotation (an entry beyond 1 in
        magnitude is refused before any product is taken, so no size of
        entry overflows).

    See Also
    --------
    rotation_matrix : The forward map.

    Notes
    -----
    Azimuth and dip are read from row 1, the rake from the rotation left
    after undoing azimuth and dip.  The canonical ranges hold a quarter of
    all rotations; the rest are brought into them by a half-turn about one
    local axis, which keeps the plane and the line and only reverses the
    sense of two axes:

    * a negative dip (row 1 pointing up) is folded: dip and rake negated and
      the azimuth turned by 180, a half-turn about row 2 (rows 0 and 1
      reversed);
    * a rake beyond +-90 (row 2 pointing down, an overturned plane) is
      brought back by 180, a half-turn about row 1 (rows 0 and 2 reversed).

    So ``rotation_matrix(*angles_from_rotation_matrix(R))`` is ``R`` itself
    for every matrix built from angles inside the canonical ranges, and ``R``
    with the signs of two of its rows reversed otherwise.

    At dip 90 (row 1 vertical) azimuth and rake turn about the same axis and
    only their sum is defined: the rake is then reported as 0 and the
    azimuth absorbs the whole turn, read from row 0.  Near dip 90 the split
    between azimuth and rake is ill-conditioned, but the matrix the angles
    rebuild stays accurate to rounding.

    Examples
    --------
    >>> az, dip, rake = angles_from_rotation_matrix(rotation_matrix(120, 30, -10))
    >>> round(az, 9), round(dip, 9), round(rake, 9)
    (120.0, 30.0, -10.0)

    A negative dip is folded:

    >>> az, dip, rake = angles_from_rotation_matrix(rotation_matrix(10, -30, 5))
    >>> round(az, 9), round(dip, 9), round(rake, 9)
    (190.0, 30.0, -5.0)

    >>> round(angles_from_rotation_matrix([[0.0, -1.0], [1.0, 0.0]]), 9)
    90.0
    """
    m = _as_real_array(rotmat, "rotmat")
    if m.ndim < 2 or m.shape[-2:] not in ((3, 3), (2, 2)):
        raise ValueError(
            "rotmat must be a (3, 3) or (2, 2) matrix or a stack of them, got "
            f"shape {m.shape}"
        )
    if m.shape[-1] == 2:
        return azimuth_from_xy(m[..., 1, 0], m[..., 1, 1])
    # one contiguous (3, 3, ...) copy: every entry below is a flat array
    c = np.ascontiguousarray(np.moveaxis(m, (-2, -1), (0, 1)))
    _check_entries(c)
    (x0, y0, z0), (x1, y1, z1), (x2, y2, z2) = c
    err = np.zeros(x0.shape)
    for gram_minus_identity in (
        x0 * x0 + y0 * y0 + z0 * z0 - 1.0,
        x1 * x1 + y1 * y1 + z1 * z1 - 1.0,
        x2 * x2 + y2 * y2 + z2 * z2 - 1.0,
        x0 * x1 + y0 * y1 + z0 * z1,
        x0 * x2 + y0 * y2 + z0 * z2,
        x1 * x2 + y1 * y2 + z1 * z2,
    ):
        err = np.maximum(err, np.abs(gram_minus_identity))
    # determinant: row 2 . (row 0 x row 1)
    det = x2 * (y0 * z1 - z0 * y1) + y2 * (z0 * x1 - x0 * z1) + z2 * (x0 * y1 - y0 * x1)
    bad = (err > _ORTHONORMAL_TOLERANCE) | (det <= 0)
    if np.any(bad):
        raise _not_a_rotation(
            bad, f"|R R^T - I| = {np.max(err[bad]):.3g}, det = {det[bad].flat[0]:.6g}"
        )
    # cos(dip) >= 0 from rows 0 and 2 (their z are -cos d sin r, cos d cos r)
    cd = np.hypot(z0, z2)
    dip = np.arctan2(-z1, cd)
    gimbal = cd < _GIMBAL_TOLERANCE
    safe = np.where(gimbal, 1.0, cd)
    cr = np.where(gimbal, 1.0, z2 / safe)
    sr = np.where(gimbal, 0.0, -z0 / safe)
    rake = np.arctan2(sr, cr)
    # cos(rake) row 0 + sin(rake) row 2 is the horizontal strike vector
    # (cos az, -sin az, 0), well conditioned at every dip.
    az = np.arctan2(-(cr * y0 + sr * y2), cr * x0 + sr * x2)
    az, dip, rake = np.rad2deg(az), np.rad2deg(dip), np.rad2deg(rake)
    folded = dip < 0
    dip = np.where(folded, -dip, dip)
    rake = np.where(folded, -rake, rake)
    az = np.where(folded, az + 180.0, az)
    rake = np.where(rake > 90.0, rake - 180.0, rake)
    rake = np.where(rake < -90.0, rake + 180.0, rake)
    az = _wrap_degrees(az)
    dip = np.clip(dip, 0.0, 90.0) + 0.0
    rake = rake + 0.0
    return _scalar_or_array(az), _scalar_or_array(dip), _scalar_or_array(rake)


def _check_entries(c: np.ndarray) -> None:
    """Refuse (3, 3, ...) matrices with an entry beyond 1: no rotation has
    one, and their squares could overflow the orthonormality test."""
    size = np.abs(c).max(axis=(0, 1))
    bad = size > 1.0 + _ORTHONORMAL_TOLERANCE
    if np.any(bad):
        raise _not_a_rotation(
            bad,
            f"it holds an entry of magnitude {float(size[bad].flat[0]):.6g}, "
            "and a rotation's entries lie within [-1, 1]",
        )


def _not_a_rotation(bad: np.ndarray, why: str) -> ValueError:
    """The error for the matrices flagged in ``bad``, naming the first."""
    first = np.unravel_index(int(np.flatnonzero(bad)[0]), bad.shape)
    where = f" (matrix {tuple(int(i) for i in first)})" if bad.ndim else ""
    return ValueError(
        "rotmat must be a proper rotation (orthonormal within "
        f"{_ORTHONORMAL_TOLERANCE:g}, determinant +1){where}: {why}"
    )


def azimuth_from_xy(x: ArrayLike, y: ArrayLike) -> float | FloatArray:
    """Azimuth of a horizontal direction, clockwise from north.

    Parameters
    ----------
    x, y : float or array_like
        East and north components; arrays broadcast together.

    Returns
    -------
    azimuth : float or ndarray
        ``90 - atan2(y, x)`` in degrees, wrapped to [0, 360); one per element
        for arrays.  ``(0, 0)`` gives 90.

    Examples
    --------
    >>> azimuth_from_xy(0, 1), azimuth_from_xy(1, 0), azimuth_from_xy(-1, 0)
    (0.0, 90.0, 270.0)
    >>> azimuth_from_xy([0, 0, -1], [-1, 0, 1])
    array([180.,  90., 315.])
    """
    xa = _as_real_array(x, "x")
    ya = _as_real_array(y, "y")
    try:
        xa, ya = np.broadcast_arrays(xa, ya)
    except ValueError:
        raise ValueError(
            f"x and y must broadcast together, got shapes {xa.shape} and {ya.shape}"
        ) from None
    return _scalar_or_array(_wrap_degrees(90.0 - np.rad2deg(np.arctan2(ya, xa))))


def dip_from_vec(vec: ArrayLike) -> float | FloatArray:
    """Plunge of a vector below the horizontal.

    Parameters
    ----------
    vec : (3,) or (n, 3) array_like
        One vector, or one per row.

    Returns
    -------
    dip : float or (n,) ndarray
        ``-atan2(z, horizontal length)`` in degrees, in [-90, 90]: positive
        for a vector pointing down.  The zero vector gives 0.

    Raises
    ------
    ValueError
        For any other shape: (3,) and (n, 3) are the only ones accepted.

    Examples
    --------
    >>> dip_from_vec([0, 1, -1]), dip_from_vec([1, 0, 0])
    (45.0, 0.0)
    >>> dip_from_vec([[0, 0, 1], [3, 4, 0]])
    array([-90.,   0.])
    """
    v = _as_real_array(vec, "vec")
    if not (v.shape == (3,) or (v.ndim == 2 and v.shape[1] == 3)):
        raise ValueError(f"vec must be a (3,) or (n, 3) array, got shape {v.shape}")
    # dip is scale-free: a vector near the top of float64 is halved by a
    # power of two (exact) so that hypot does not overflow (fuzz seed 4).
    big = np.abs(v).max(axis=-1, keepdims=True) > 2.0**1000
    v = np.where(big, v * 2.0**-64, v)
    horizontal = np.hypot(v[..., 0], v[..., 1])
    dip = -np.rad2deg(np.arctan2(v[..., 2], horizontal)) + 0.0
    return _scalar_or_array(dip)


def rotation_matrix_from_points(points: ArrayLike) -> FloatArray:
    """The principal axes of a point cloud, as a rotation matrix.

    Parameters
    ----------
    points : (n, 3) array_like
        At least three points.

    Returns
    -------
    rotmat : (3, 3) ndarray
        Orthonormal and right-handed.  Row 1 is the direction of most spread,
        row 0 the second and row 2 the least (the normal of a best-fit
        plane): the principal axes in the order 2nd, 1st, 3rd.

    Raises
    ------
    ValueError
        If points is not (n, 3) with n >= 3, or not finite. Every finite
        coordinate is supported (1e308 and subnormals included): the axes
        are taken in units scaled by a power of two, which they do not
        depend on.

    See Also
    --------
    angles_from_rotation_matrix : Its azimuth, dip and rake.

    Notes
    -----
    The axes are the right singular vectors of the centred points (no
    scikit-learn).  Each axis is defined up to sign; each row is signed so its
    largest-magnitude entry is positive (the first of equal magnitudes), and
    row 1 is then negated where needed to make the frame right-handed.  Where
    two spreads are equal (a disc, a sphere, collinear points) the axes
    sharing them are any orthonormal pair the SVD returns.

    Examples
    --------
    Points spread most along north, then east, flat in z:

    >>> pts = [[0, -2, 0], [0, 2, 0], [-1, 0, 0], [1, 0, 0]]
    >>> rotation_matrix_from_points(pts).round(12) + 0.0
    array([[1., 0., 0.],
           [0., 1., 0.],
           [0., 0., 1.]])
    """
    pts = as_points(points, "points", min_rows=3)
    frame = unit_frame(pts)[0]
    centred = frame - frame.mean(axis=0)
    try:
        _, _, vt = np.linalg.svd(centred, full_matrices=True)
    except np.linalg.LinAlgError as exc:  # pragma: no cover - finite input
        raise ValueError(f"points have no principal axes: {exc}") from None
    axes = vt[[1, 0, 2]].copy()
    biggest = np.argmax(np.abs(axes), axis=1)
    signs = np.sign(axes[np.arange(3), biggest])
    axes *= signs[:, None]
    if np.linalg.det(axes) < 0:
        axes[1] = -axes[1]
    return axes


def vector_product(vec1: ArrayLike, vec2: ArrayLike) -> FloatArray:
    """Cross product of vectors, one pair per row.

    Parameters
    ----------
    vec1, vec2 : (3,) or (n, 3) array_like
        Broadcast against each other: a (3,) vector pairs with every row.

    Returns
    -------
    product : (3,) or (n, 3) ndarray
        ``vec1 x vec2``.

    Raises
    ------
    ValueError
        If either is not (3,) or (n, 3), the row counts differ, or a product
        would overflow float64: the largest component of a row of ``vec1``
        times that of the paired row of ``vec2`` must stay within 9e307 (half
        the largest float64, as each component is a difference of two such
        products).

    Examples
    --------
    >>> vector_product([1, 0, 0], [0, 1, 0])
    array([0., 0., 1.])
    >>> vector_product([[1, 0, 0], [0, 1, 0]], [0, 0, 1])
    array([[ 0., -1.,  0.],
           [ 1.,  0.,  0.]])
    """
    a = _as_real_array(vec1, "vec1")
    b = _as_real_array(vec2, "vec2")
    for arr, name in ((a, "vec1"), (b, "vec2")):
        if not (arr.shape == (3,) or (arr.ndim == 2 and arr.shape[1] == 3)):
            raise ValueError(
                f"{name} must be a (3,) or (n, 3) array, got shape {arr.shape}"
            )
    if a.ndim == 2 and b.ndim == 2 and a.shape[0] != b.shape[0]:
        raise ValueError(
            f"vec1 and vec2 must have the same number of rows, got shapes "
            f"{a.shape} and {b.shape}"
        )
    _check_products(a, b)
    out = np.empty(np.broadcast_shapes(a.shape, b.shape), dtype=FLOAT)
    out[..., 0] = a[..., 1] * b[..., 2] - a[..., 2] * b[..., 1]
    out[..., 1] = a[..., 2] * b[..., 0] - a[..., 0] * b[..., 2]
    out[..., 2] = a[..., 0] * b[..., 1] - a[..., 1] * b[..., 0]
    return out


def _check_products(a: np.ndarray, b: np.ndarray) -> None:
    """Refuse rows whose cross product could overflow float64."""
    with np.errstate(over="ignore"):
        bound = np.abs(a).max(axis=-1) * np.abs(b).max(axis=-1)
    bad = np.atleast_1d(bound > 0.5 * FLOAT_MAX)
    if bad.any():
        row = int(np.flatnonzero(bad)[0])
        ra = float(np.abs(a if a.ndim == 1 else a[row]).max())
        rb = float(np.abs(b if b.ndim == 1 else b[row]).max())
        raise ValueError(
            f"vec1 and vec2 are too large to multiply: in row {row} their "
            f"largest components are {ra:.3g} and {rb:.3g}, whose product "
            f"must stay within {0.5 * FLOAT_MAX:.3g} for the cross product to "
            "fit float64"
        )
