"""Welding's reference: the contract read literally, for the tests.

Slower and simpler than :func:`~geoml_math.geometry._weld.weld_groups`, with
the same answer (up to the rounding of the bins, see ``_weld.py``); the fast
path falls back to it on a 64-bit hash collision.
"""

from __future__ import annotations

import numpy as np

from geoml_math._numeric import DEFAULT_PRECISION, INDEX
from geoml_math._triangles import linked_components
from geoml_math.geometry._sorting import inverse_permutation
from geoml_math.geometry._weld_bins import check_span


def weld_groups_reference(points: np.ndarray, precision: int = DEFAULT_PRECISION):
    """Reference twin of :func:`weld_groups`: slower, simpler, same answer.

    The contract read literally: every pair of points within ``h`` in every
    coordinate (a k-d tree in the maximum norm) is an edge, and the welded
    vertices are the connected components.  Kept for the tests to
    cross-check the fast path, and as its fallback.

    Parameters
    ----------
    points : (n, d) ndarray of float64
        Already validated.
    precision : int
        Decimal places.

    Returns
    -------
    group : (n,) ndarray of int64
        The welded vertex of each point, numbered in the output order of
        :func:`weld` (lexicographic by the rounded value of each group's first
        point).
    first : (g,) ndarray of int64
        The input index of each welded vertex's first point.
    """
    n, d = points.shape
    if n == 0:
        return np.zeros(0, dtype=INDEX), np.zeros(0, dtype=INDEX)
    h = check_span(points, precision)[2]
    from scipy.spatial import cKDTree

    pairs = cKDTree(points).query_pairs(h, p=np.inf, output_type="ndarray")
    _, comp_of_point = linked_components(pairs[:, 0], pairs[:, 1], n)
    comp_of_point = comp_of_point.astype(INDEX)

    # First input point of each component.
    n_comp = int(comp_of_point.max()) + 1
    first = np.zeros(n_comp, dtype=INDEX)
    first[comp_of_point[::-1]] = np.arange(n - 1, -1, -1, dtype=INDEX)

    # Output order: lexicographic (x, then y, then z) by the rounded value of
    # each group's first point, ties by that point's input position.
    rounded = np.round(points[first], precision)
    order = np.lexsort((first,) + tuple(rounded[:, a] for a in range(d - 1, -1, -1)))
    return inverse_permutation(order)[comp_of_point], first[order]
