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
    "box_spread",
    "unit_frame",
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


def unit_frame(points: np.ndarray) -> tuple[np.ndarray, float]:
    """Points in a frame where products of their coordinates stay in range.

    Parameters
    ----------
    points : (n, d) ndarray of float64
        Finite.

    Returns
    -------
    points : (n, d) ndarray of float64
        The input itself when it lies within ``2**SAFE_EXPONENT`` of the
        origin and spreads at least ``2**-SAFE_EXPONENT`` (or not at all), so
        that ordinary coordinates give bit-for-bit the answers they always
        did.  Otherwise a copy centred on the box's centre and multiplied by
        ``scale``, which brings the spread into [0.5, 1) (near 2**-31 for a
        subnormal spread, near 2**24 for one beyond 2**1000).
    scale : float
        A power of two (1.0 when the input came back): lengths in the frame
        are ``scale`` times the true ones, areas ``scale**2`` and volumes
        ``scale**3`` times, exactly, save for coordinates that were already
        below the frame's resolution.

    Examples
    --------
    >>> pts, s = unit_frame(np.array([[1e300, 0.0], [-1e300, 4e299]]))
    >>> float(np.abs(pts).max()) < 1.0, s == 2.0**-997
    (True, True)
    >>> unit_frame(np.array([[6e6, 1.0]]))[1]
    1.0
    """
    if points.size == 0:
        return points, 1.0
    reach = float(np.abs(points).max())
    centre, spread = box_spread(points)
    big = 2.0**SAFE_EXPONENT
    if reach <= big and (spread == 0.0 or spread >= 1.0 / big):
        return points, 1.0
    # A power of two bringing the spread into [0.5, 1), within 2**+-1000 so
    # that the scale and its inverse are both normal floats (a subnormal
    # spread then lands near 2**-31, far inside the safe range).
    k = 0 if spread == 0.0 else min(max(-math.frexp(spread)[1], -1000), 1000)
    scale = math.ldexp(1.0, k)
    return (points - centre) * scale, scale
