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
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "FLOAT",
    "INDEX",
    "DEFAULT_PRECISION",
    "SINGLE_VALUED_TOLERANCE",
    "weld_radius",
    "MAX_PRECISION",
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
