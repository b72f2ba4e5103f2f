"""Argument checks shared by every public function.

Each public function validates at the door with these and then works on plain
float64 / int64 arrays.  ``TypeError`` is raised for the wrong kind of thing
(a string where an array belongs, floats where indices belong), ``ValueError``
for the wrong value (a bad shape, NaN, an index out of range).  Every message
names the argument and the shape or value that was seen.

Every finite coordinate is accepted at the door; a measure whose answer
float64 cannot hold (the area of points spread over 1e200) is refused by
:func:`check_spread` before the work and :func:`check_representable` after
it, naming the argument, the spread seen and the limit.

Nothing here copies unless NumPy has to: callers must treat the returned
arrays as read-only, which the tests enforce by passing read-only inputs.
"""

from __future__ import annotations

import numbers
from collections.abc import Iterable
from typing import Any

import numpy as np

from geoml_math._numeric import FLOAT, FLOAT_MAX, INDEX, box_spread, reach
from geoml_math._typing import ArrayLike
from geoml_math._warnings import warn_caller

__all__ = [
    "as_points",
    "as_triangles",
    "as_mesh",
    "as_vector",
    "as_int",
    "as_float",
    "as_bool_mask",
    "check_choice",
    "check_spread",
    "check_representable",
    "SPREAD_LIMITS",
]

#: The largest spread (:func:`geoml_math._numeric.box_spread`) whose square
#: and cube float64 holds: the limits of areas and volumes.
SPREAD_LIMITS = {1: FLOAT_MAX, 2: FLOAT_MAX**0.5, 3: FLOAT_MAX ** (1.0 / 3.0)}
_POWER_WORDS = {1: "length", 2: "square", 3: "cube"}


def _describe(x) -> str:
    """A short description of what a caller passed, for error messages."""
    shape = getattr(x, "shape", None)
    if shape is not None:
        return f"shape {tuple(shape)}"
    return f"a {type(x).__name__}"


def _to_array(x, name: str) -> np.ndarray:
    if isinstance(x, (str, bytes)) or x is None:
        raise TypeError(f"{name} must be array-like, got {type(x).__name__}")
    try:
        arr = np.asarray(x)
    except (ValueError, TypeError) as exc:  # ragged sequences
        raise ValueError(f"{name} could not be read as an array: {exc}") from None
    return arr


def _check_numeric(arr: np.ndarray, name: str) -> None:
    if arr.dtype == object or not (
        np.issubdtype(arr.dtype, np.number) or arr.dtype == bool
    ):
        raise TypeError(f"{name} must hold numbers, got dtype {arr.dtype}")
    if np.issubdtype(arr.dtype, np.complexfloating):
        raise TypeError(f"{name} must hold real numbers, got dtype {arr.dtype}")


def as_points(
    points: ArrayLike,
    name: str = "points",
    *,
    dims: Iterable[int] = (3,),
    min_rows: int = 0,
) -> np.ndarray:
    """Check a coordinate array and return it as float64 ``(n, d)``.

    Parameters
    ----------
    points : array_like
        The coordinates.
    name : str
        The argument's name, for messages.
    dims : iterable of int
        The accepted numbers of columns.
    min_rows : int
        The fewest rows accepted.

    Returns
    -------
    points : (n, d) ndarray of float64
        Not a copy when the input already was float64; never write into it.
    """
    dims = tuple(dims)
    arr = _to_array(points, name)
    _check_numeric(arr, name)
    if arr.ndim != 2 or arr.shape[1] not in dims:
        want = " or ".join(f"(n, {d})" for d in dims)
        raise ValueError(f"{name} must be a {want} array, got {_describe(arr)}")
    if arr.shape[0] < min_rows:
        raise ValueError(f"{name} needs at least {min_rows} rows, got {_describe(arr)}")
    source = arr.dtype
    arr = arr.astype(FLOAT, copy=False)
    if not np.isfinite(arr).all():
        bad = int(np.flatnonzero(~np.isfinite(arr).all(axis=1))[0])
        raise ValueError(
            f"{name} must be finite, but row {bad} is {arr[bad].tolist()} "
            f"({_describe(arr)})"
        )
    if source.kind == "f" and source.itemsize < 8:
        _warn_if_rounded(arr, source, name)
    return arr


#: A float32 (or float16) coordinate array warns when its rounding at its
#: largest coordinate exceeds this fraction of its extent: the coordinates are
#: far from the origin for their size, as at mine-grid coordinates.
ROUNDING_WARN_FRACTION = 1e-6


def _warn_if_rounded(arr: np.ndarray, dtype: np.dtype, name: str) -> None:
    """Warn when narrow floats cannot hold these coordinates to the body's scale."""
    if arr.size == 0:
        return
    largest = float(np.abs(arr).max())
    error = float(np.spacing(dtype.type(largest))) / 2
    extent = float((arr.max(axis=0) - arr.min(axis=0)).max())
    if error > ROUNDING_WARN_FRACTION * extent:
        warn_caller(
            f"{name} is {dtype.name}: at coordinates up to {largest:,.6g} its "
            f"values are rounded by up to {error:.3g} (the points span "
            f"{extent:,.6g}); pass float64 coordinates, or centre them before "
            f"converting to {dtype.name}"
        )


def as_triangles(
    triangles: ArrayLike,
    n_points: int,
    name: str = "triangles",
    *,
    corners: int = 3,
) -> np.ndarray:
    """Check a face-index array and return it as int64 ``(m, corners)``.

    Parameters
    ----------
    triangles : array_like
        Vertex indices, one row per face.
    n_points : int
        How many vertices the indices may address.
    name : str
        The argument's name, for messages.
    corners : int
        Indices per row: 3 for triangles, 2 for segments.

    Returns
    -------
    triangles : (m, corners) ndarray of int64
    """
    arr = _to_array(triangles, name)
    if arr.size == 0 and arr.ndim <= 2 and arr.dtype == FLOAT:
        # ``np.asarray([])`` is float64: an empty list is still no faces.
        arr = arr.astype(INDEX)
    if arr.dtype == bool or not np.issubdtype(arr.dtype, np.integer):
        raise TypeError(
            f"{name} must hold integer vertex indices, got dtype {arr.dtype}"
        )
    if arr.size == 0 and arr.ndim == 1:
        arr = arr.reshape(0, corners)
    if arr.ndim != 2 or arr.shape[1] != corners:
        raise ValueError(
            f"{name} must be an (m, {corners}) array, got {_describe(arr)}"
        )
    arr = arr.astype(INDEX, copy=False)
    if arr.size:
        lo = int(arr.min())
        if lo < 0:
            row = int(np.flatnonzero((arr < 0).any(axis=1))[0])
            raise ValueError(
                f"{name} hold negative index {lo} (first at row {row}); "
                "indices count from 0"
            )
        hi = int(arr.max())
        if hi >= n_points:
            raise ValueError(f"{name} index vertex {hi} but points has {n_points} rows")
    return arr


def as_mesh(
    points: ArrayLike,
    triangles: ArrayLike,
    *,
    points_name: str = "points",
    triangles_name: str = "triangles",
    allow_empty: bool = True,
) -> tuple[np.ndarray, np.ndarray]:
    """Check a ``(points, triangles)`` pair.

    Parameters
    ----------
    points : (n, 3) array_like
    triangles : (m, 3) array_like of int
    allow_empty : bool
        When False, a mesh with no triangles raises ``ValueError``.

    Returns
    -------
    points : (n, 3) ndarray of float64
    triangles : (m, 3) ndarray of int64
    """
    pts = as_points(points, points_name)
    tri = as_triangles(triangles, pts.shape[0], triangles_name)
    if not allow_empty and tri.shape[0] == 0:
        raise ValueError(
            f"{triangles_name} is empty ({_describe(tri)}): this needs a mesh "
            "with at least one triangle"
        )
    return pts, tri


def as_vector(x: Any, name: str, *, size: int | None = None) -> np.ndarray:
    """Check a 1-D float vector, optionally of a given length."""
    arr = _to_array(x, name)
    _check_numeric(arr, name)
    if arr.ndim != 1 or (size is not None and arr.shape[0] != size):
        want = f"({size},)" if size is not None else "1-D"
        raise ValueError(f"{name} must be a {want} array, got {_describe(arr)}")
    arr = arr.astype(FLOAT, copy=False)
    if not np.isfinite(arr).all():
        raise ValueError(f"{name} must be finite, got {arr.tolist()}")
    return arr


def as_int(
    x: Any, name: str, *, minimum: int | None = None, maximum: int | None = None
) -> int:
    """Check an integer scalar (bools refused) and return it as ``int``."""
    if isinstance(x, bool) or not isinstance(x, numbers.Integral):
        raise TypeError(f"{name} must be an integer, got {x!r}")
    x = int(x)
    if minimum is not None and x < minimum:
        raise ValueError(f"{name} must be at least {minimum}, got {x}")
    if maximum is not None and x > maximum:
        raise ValueError(f"{name} must be at most {maximum}, got {x}")
    return x


def as_float(
    x: Any,
    name: str,
    *,
    positive: bool = False,
    nonnegative: bool = False,
) -> float:
    """Check a finite real scalar and return it as ``float``."""
    if isinstance(x, bool) or not isinstance(x, numbers.Real):
        raise TypeError(f"{name} must be a real number, got {x!r}")
    x = float(x)
    if not np.isfinite(x):
        raise ValueError(f"{name} must be finite, got {x}")
    if positive and not x > 0:
        raise ValueError(f"{name} must be positive, got {x}")
    if nonnegative and x < 0:
        raise ValueError(f"{name} must not be negative, got {x}")
    return x


def as_bool_mask(x: Any, name: str, *, size: int | None = None) -> np.ndarray:
    """Check a 1-D boolean mask."""
    arr = _to_array(x, name)
    if arr.dtype != bool:
        raise TypeError(f"{name} must be a boolean array, got dtype {arr.dtype}")
    if arr.ndim != 1 or (size is not None and arr.shape[0] != size):
        want = f"({size},)" if size is not None else "1-D"
        raise ValueError(f"{name} must be a {want} array, got {_describe(arr)}")
    return arr


def check_choice(value: Any, name: str, choices: Iterable[str]) -> str:
    """Check a string option against a closed set; the error lists the set."""
    choices = tuple(choices)
    if not isinstance(value, str) or value not in choices:
        listed = ", ".join(repr(c) for c in choices)
        raise ValueError(f"{name} must be one of {listed}, got {value!r}")
    return value


def _spread_of(points: np.ndarray) -> float:
    return box_spread(points)[1] if points.size else 0.0


def check_spread(points: np.ndarray, name: str, *, power: int, what: str) -> None:
    """Refuse coordinates spread so far that a measure of them overflows.

    Parameters
    ----------
    points : (n, d) ndarray of float64
        Checked coordinates (finite).
    name : str
        The argument's name, for messages.
    power : {1, 2, 3}
        What the measure grows with: 1 a length, 2 an area, 3 a volume.
    what : str
        The measure, for messages ("area", "signed volume").

    Raises
    ------
    ValueError
        When ``spread ** power`` exceeds the largest float64 (1.8e308): a
        spread beyond 1.34e154 for an area, 5.64e102 for a volume.
    """
    limit = SPREAD_LIMITS[power]
    if reach(points) <= limit:  # the spread is at most the reach
        return
    spread = _spread_of(points)
    if spread > limit:
        raise ValueError(
            f"{name} spread too far for their {what}: the farthest coordinate "
            f"lies {spread:.3g} from the centre of their box, and the {what} "
            f"grows with its {_POWER_WORDS[power]}, which float64 holds only "
            f"up to a spread of {limit:.3g}"
        )


def check_representable(
    value: float, points: np.ndarray, name: str, *, what: str
) -> float:
    """Refuse a computed measure that overflowed float64; return it otherwise.

    Parameters
    ----------
    value : float or ndarray
        The measure, computed without warnings (``np.errstate``).
    points : (n, d) ndarray of float64
        The coordinates it was computed from, for the message.
    name : str
        Their argument's name.
    what : str
        The measure, for messages.

    Raises
    ------
    ValueError
        When ``value`` holds anything but finite numbers.
    """
    if np.isfinite(value).all():
        return value
    raise ValueError(
        f"the {what} of {name} overflows float64 (beyond {FLOAT_MAX:.3g}): "
        f"the farthest coordinate lies {_spread_of(points):.3g} from the centre "
        "of their box"
    )
