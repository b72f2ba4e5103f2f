"""Generalized winding numbers through libigl.

The winding number of a closed surface counts, with sign, how many times the
surface wraps a location: +1 inside a body wound outward, -1 inside one wound
inward, 0 outside, 0 in a cavity that faces into the hollow, and +-2 where
two shells overlap or a cavity faces the wrong way.  ``inside_by_winding``
answers "inside" for an odd rounded ``|w|``: the parity of the crossings a
ray from the location makes, which is what the ray engines (Embree, VTK)
count, so every engine agrees on every closed mesh however each of its
shells is wound.

* :func:`fast_winding_number` is libigl's Barnes-Hut approximation (Barill et
  al. 2018).  Its tree is built in single precision (float), so the caller
  centres mesh and queries first; far from the surface it is accurate to a few
  thousandths, close to it only approximately.
* :func:`winding_number` is libigl's exact sum of solid angles (Jacobson et al.
  2013) in double precision: O(queries x triangles), the reference the faster
  engines are tested against, not an engine for a million points.
"""

from __future__ import annotations

import numpy as np

from geoml_math._lazy import foreign_errors, require

__all__ = ["fast_winding_number", "winding_number", "inside_by_winding"]


def _igl(feature: str):
    return require("igl", feature)


def _args(points, triangles, queries):
    return (
        np.ascontiguousarray(points, dtype=np.float64),
        np.ascontiguousarray(triangles, dtype=np.int64),
        np.ascontiguousarray(queries, dtype=np.float64),
    )


def fast_winding_number(
    points: np.ndarray, triangles: np.ndarray, queries: np.ndarray
) -> np.ndarray:
    """libigl's fast (approximate, single-precision) winding number.

    Parameters
    ----------
    points : (n, 3) ndarray of float64
        Mesh vertices, centred on the mesh's bounding-box centre.
    triangles : (m, 3) ndarray of int64
    queries : (k, 3) ndarray of float64
        Locations, centred on the same centre.

    Returns
    -------
    w : (k,) ndarray of float64
    """
    igl = _igl("inside_solid(method='fast_winding_number')")
    with foreign_errors("libigl's fast_winding_number"):
        w = igl.fast_winding_number(*_args(points, triangles, queries))
    return np.asarray(w)


def winding_number(
    points: np.ndarray, triangles: np.ndarray, queries: np.ndarray
) -> np.ndarray:
    """libigl's exact winding number, in double precision.

    Parameters
    ----------
    points : (n, 3) ndarray of float64
    triangles : (m, 3) ndarray of int64
    queries : (k, 3) ndarray of float64

    Returns
    -------
    w : (k,) ndarray of float64
    """
    igl = _igl("inside_solid(method='winding_number')")
    if queries.shape[0] == 0:
        return np.zeros(0)
    with foreign_errors("libigl's winding_number"):
        w = igl.winding_number(*_args(points, triangles, queries))
    return np.asarray(w)


def inside_by_winding(
    points: np.ndarray,
    triangles: np.ndarray,
    queries: np.ndarray,
    *,
    exact: bool = False,
) -> np.ndarray:
    """Whether the winding number at each query rounds to an odd number.

    On a closed surface that is the parity of the crossings of any ray from
    the query (a valid solid gives 0 or +-1, so this is ``|w| > 0.5``
    there); where shells overlap, or a cavity faces outward, ``w`` is +-2
    and the location is outside, as a ray engine says.

    Parameters
    ----------
    points : (n, 3) ndarray of float64
        Centred mesh vertices.
    triangles : (m, 3) ndarray of int64
    queries : (k, 3) ndarray of float64
        Centred locations.
    exact : bool
        Use the exact winding number instead of the fast approximation.

    Returns
    -------
    inside : (k,) ndarray of bool
    """
    engine = winding_number if exact else fast_winding_number
    turns = np.rint(np.abs(engine(points, triangles, queries)))
    return np.fmod(turns, 2.0) == 1.0
