"""Numeric policy: dtypes and tolerances, in one place.

* Coordinates are float64 and face indices int64 everywhere in the core.
* ``precision`` (``weld`` and every function that welds) counts decimal
  places: ``precision=6`` matches coordinates to a micrometre when they are
  metres.  Points within half a unit of the last place
  (``0.5 * 10**-precision``) in every coordinate weld even when they straddle a
  rounding boundary; points more than one unit apart in some coordinate never
  weld unless a chain of such neighbours links them.
* Single-precision engines (embree, libigl's fast winding number) see
  coordinates centred on the mesh's own bounding-box centre, so mine-grid
  coordinates (6e6 m) keep their resolution.
* Every finite float64 coordinate is accepted.  Measures whose products of
  coordinates would over- or underflow float64 (cross products, determinants,
  squared lengths) work on :func:`unit_frame`'s copy, centred and scaled by a
  power of two (an exact change of units), and scale the answer back; an
  answer that float64 cannot hold is refused (``_validation.check_spread``).
"""

from __future__ import annotations

import math

import numpy as np

__all__ = [
    "FLOAT",
    "INDEX",
    "DEFAULT_PRECISION",
    "SINGLE_VALUED_TOLERANCE",
    "weld_radius",
    "MAX_PRECISION",
    "FLOAT_MAX",
    "SAFE_EXPONENT",
    "reach",
    "box_spread",
    "unit_frame",
    "frame_scale",
    "rounding_singular_values",
]

#: dtype of every coordinate array the core hands back.
FLOAT = np.float64
#: dtype of every index array the core hands back.
INDEX = np.int64
#: Decimal places coordinates are matched to when welding.
DEFAULT_PRECISION = 6
#: Largest magnitude of ``precision``: the decimal places welding accepts.
#: Beyond it half a unit of the last place over- or underflows the arithmetic
#: of the bins, and no coordinate in float64 carries such places anyway.
MAX_PRECISION = 100
#: Projected areas this much smaller than the largest count as flat.
SINGLE_VALUED_TOLERANCE = 1e-9


def weld_radius(precision: int) -> float:
    """Half a unit of the last decimal place: points this close always weld."""
    return 0.5 * 10.0 ** (-precision)


#: The largest finite float64.
FLOAT_MAX = float(np.finfo(FLOAT).max)
#: Coordinates within ``2**SAFE_EXPONENT`` of the origin whose spread is at
#: least ``2**-SAFE_EXPONENT`` (or nil) are used as given: their products of
#: up to four factors neither overflow nor reach the subnormals.
SAFE_EXPONENT = 200


def reach(points: np.ndarray) -> float:
    """The largest coordinate magnitude (0.0 with none): a bound on the
    spread, from two flat reductions (many times cheaper than per-column
    ones on an ``(n, 3)`` array)."""
    if points.size == 0:
        return 0.0
    return max(float(-points.min()), float(points.max()), 0.0)


def box_spread(points: np.ndarray) -> tuple[np.ndarray, float]:
    """The centre of a point set's box and its largest half-side.

    Both are computed without overflow for every finite input (halves
    first): ``(lo + hi) / 2`` and ``(hi - lo) / 2`` of ``[-1e308, 1e308]``
    are 0 and 1e308.

    Parameters
    ----------
    points : (n, d) ndarray of float64
        Finite, at least one row.

    Returns
    -------
    centre : (d,) ndarray of float64
    spread : float
        ``max((hi - lo) / 2)`` over the columns: how far the farthest
        coordinate lies from the box's centre.

    Examples
    --------
    >>> centre, spread = box_spread(np.array([[-1e308, 0.0], [1e308, 1.0]]))
    >>> centre.tolist(), spread
    ([0.0, 0.5], 1e+308)
    """
    lo = points.min(axis=0)
    hi = points.max(axis=0)
    return lo * 0.5 + hi * 0.5, float((hi * 0.5 - lo * 0.5).max())


def unit_frame(
    points: np.ndarray, safe_exponent: int = SAFE_EXPONENT
) -> tuple[np.ndarray, float, np.ndarray]:
    """Points in a frame where products of their coordinates stay in range.

    Parameters
    ----------
    points : (n, d) ndarray of float64
        Finite.
    safe_exponent : int
        The range left alone, as in :func:`frame_scale`: the default suits
        products of up to four coordinates; a kernel taking more (the cubes
        of covariances, six) asks for less.

    Returns
    -------
    points : (n, d) ndarray of float64
        The input itself when it lies within ``2**safe_exponent`` of the
        origin and spreads at least ``2**-safe_exponent`` (or not at all), so
        that ordinary coordinates give bit-for-bit the answers they always
        did.  Otherwise a copy centred on the box's centre and multiplied by
        ``scale``, which brings the spread into [0.5, 1) (near 2**-31 for a
        subnormal spread, near 2**24 for one beyond 2**1000).
    scale : float
        A power of two (1.0 when the input came back): lengths in the frame
        are ``scale`` times the true ones, areas ``scale**2`` and volumes
        ``scale**3`` times, exactly, save for coordinates that were already
        below the frame's resolution.
    origin : (d,) ndarray of float64
        What was subtracted (zeros when the input came back): other
        coordinates ``q`` go into the same frame as ``(q - origin) * scale``.

    Examples
    --------
    >>> pts, s, origin = unit_frame(np.array([[1e300, 0.0], [-1e300, 4e299]]))
    >>> float(np.abs(pts).max()) < 1.0, s == 2.0**-997, origin.tolist()
    (True, True, [0.0, 2e+299])
    >>> unit_frame(np.array([[6e6, 1.0]]))[1]
    1.0
    """
    if points.size == 0:
        return points, 1.0, np.zeros(points.shape[1:], dtype=FLOAT)
    big = 2.0**safe_exponent
    r = reach(points)
    if 1.0 / big <= r <= big:
        # No spread lies outside the safe range here, but for a body within
        # 2**-e of a plane x = c (c != 0) yet smaller than 2**-e across:
        # degenerate to float64's resolution anyway, and left as it is.
        return points, 1.0, np.zeros(points.shape[1], dtype=FLOAT)
    centre, spread = box_spread(points)
    scale = frame_scale(spread, safe_exponent)
    if r <= big and scale == 1.0:
        return points, 1.0, np.zeros_like(centre)
    return (points - centre) * scale, scale, centre


def frame_scale(spread: float, safe_exponent: int = SAFE_EXPONENT) -> float:
    """The power of two :func:`unit_frame` scales a spread by.

    Parameters
    ----------
    spread : float
        Finite, not negative (:func:`box_spread`).
    safe_exponent : int
        Spreads within ``2**-safe_exponent`` to ``2**safe_exponent`` (and
        nil ones) keep their units; a single-precision engine asks for less
        than the default (float32 holds products only to about 2**127).

    Returns
    -------
    scale : float
        1.0, or the power of two bringing the spread into [0.5, 1): within
        ``2**+-1000``, so that the scale and its inverse are normal floats (a
        subnormal spread then lands near 2**-31, one beyond 2**1000 near
        2**24, both far inside the safe range).

    Examples
    --------
    >>> frame_scale(6e6), frame_scale(1e300) == 2.0**-997, frame_scale(0.0)
    (1.0, True, 1.0)
    """
    if spread == 0.0 or 2.0**-safe_exponent <= spread <= 2.0**safe_exponent:
        return 1.0
    k = min(max(-math.frexp(spread)[1], -1000), 1000)
    return math.ldexp(1.0, k)


def rounding_singular_values(
    centred: np.ndarray, scale: float
) -> tuple[np.ndarray, float]:
    """Singular values of centred coordinates, and the rounding among them.

    Parameters
    ----------
    centred : (n, d) ndarray of float64
        Coordinates less their mean.
    scale : float
        The largest coordinate magnitude before centring (in the same
        units): the coordinates are only known to ``eps * scale`` each.

    Returns
    -------
    s : (min(n, d),) ndarray of float64
        The singular values, largest first.
    tol : float
        ``max(n, d) * eps * (s[0] + sqrt(n) * scale)``: singular values below
        it are rounding, not spread (inf, never a warning, where it
        overflows).

    Examples
    --------
    >>> s, tol = rounding_singular_values(np.array([[-1.0, 0.0], [1.0, 0.0]]), 1.0)
    >>> s.tolist(), bool(s[1] > tol)
    ([1.4142135623730951, 0.0], False)
    """
    n, d = centred.shape
    s = np.linalg.svd(centred, compute_uv=False)
    eps = float(np.finfo(FLOAT).eps)
    return s, max(n, d) * eps * (float(s[0]) + math.sqrt(n) * float(scale))
