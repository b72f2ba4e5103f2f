"""Comparison helpers for tests of code that makes or mends surfaces.

Two triangulations describe the same surface when they hold the same
triangles in space, however their vertices are numbered and their triangles
ordered.  :func:`assert_same_surface` checks exactly that, as
``numpy.testing`` checks arrays.
"""

from __future__ import annotations

import numpy as np

# Modules, not names, so that assert_same_surface is this module's one
# public name (tests/test_api.py).
from geoml_math import _numeric, _typing, _validation
from geoml_math.geometry import _weld

__all__ = ["assert_same_surface"]


def _lex_less(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Row by row, whether ``a`` comes before ``b`` lexicographically."""
    return (a[:, 0] < b[:, 0]) | (
        (a[:, 0] == b[:, 0])
        & ((a[:, 1] < b[:, 1]) | ((a[:, 1] == b[:, 1]) & (a[:, 2] < b[:, 2])))
    )


def _canonical(triangles: np.ndarray, oriented: bool) -> np.ndarray:
    """Each row as the least of its three cyclic rotations (sorted if unoriented).

    The least rotation, not the one starting at the smallest index: a
    degenerate row such as ``(0, 0, 1)`` has two rotations starting at 0, and
    only the lexicographic minimum names all three rotations alike.
    """
    if not oriented:
        return np.sort(triangles, axis=1)
    best = triangles
    for shift in (1, 2):
        turned = np.roll(triangles, -shift, axis=1)
        best = np.where(_lex_less(turned, best)[:, None], turned, best)
    return best


def _multiset_difference(a: np.ndarray, b: np.ndarray):
    """Rows of ``a`` not matched by rows of ``b``, counting repeats."""
    both = np.concatenate([a, b])
    uniq, inv, counts = np.unique(both, axis=0, return_inverse=True, return_counts=True)
    inv = inv.reshape(-1)
    ca = np.bincount(inv[: len(a)], minlength=len(uniq))
    cb = np.bincount(inv[len(a) :], minlength=len(uniq))
    extra_a = np.repeat(uniq, np.maximum(ca - cb, 0), axis=0)
    extra_b = np.repeat(uniq, np.maximum(cb - ca, 0), axis=0)
    return extra_a, extra_b


def assert_same_surface(
    points_a: _typing.ArrayLike,
    triangles_a: _typing.ArrayLike,
    points_b: _typing.ArrayLike,
    triangles_b: _typing.ArrayLike,
    *,
    tolerance: float = 1e-6,
    oriented: bool = True,
    max_report: int = 5,
) -> None:
    """Assert that two triangulations hold the same triangles in space.

    Vertex numbering, unused vertices, triangle order and which corner a
    triangle starts at are ignored; the triangles' corner positions, how
    many times each triangle occurs and (unless ``oriented=False``) which
    way round each is wound are compared.

    Parameters
    ----------
    points_a : (n, 3) array_like
        Vertex coordinates of the first surface.
    triangles_a : (m, 3) array_like of int
        Its vertex indices.
    points_b : (p, 3) array_like
        Vertex coordinates of the second surface.
    triangles_b : (q, 3) array_like of int
        Its vertex indices.
    tolerance : float, default 1e-6
        Corners this close in every coordinate are the same place
        (absolute, in the coordinates' units). Keyword only.
    oriented : bool, default True
        When False, a triangle matches its reverse: only the surfaces'
        shape is compared, not their winding. Keyword only.
    max_report : int, default 5
        How many unmatched triangles of each surface the message lists.

    Raises
    ------
    AssertionError
        When a triangle of one surface has no counterpart in the other; the
        message gives the counts and the corners of the first unmatched
        triangles of each.
    ValueError
        On a bad mesh or option, or a ``tolerance`` too small for the
        coordinates' span to be compared in 64-bit integers.

    See Also
    --------
    geoml_math.geometry.weld

    Notes
    -----
    The corners of both surfaces are welded together by the rule of
    :func:`~geoml_math.geometry.weld`, with the lattice spacing set so that
    corners within ``tolerance`` in every coordinate are one place and
    corners more than twice ``tolerance`` apart in some coordinate never
    are (unless a chain of close corners links them). Each triangle is then
    a triple of shared place numbers, taken as the lexicographically least
    of its three cyclic rotations (sorted when ``oriented=False``), and the
    two multisets of triples must be equal.  So a triangle matches any
    rotation of itself, a degenerate one too (two corners on one place,
    given by one index or by two vertices that weld), but not its reverse;
    a degenerate triangle is its own reverse.

    Examples
    --------
    A square drawn with its vertices and triangles in another order:

    >>> from geoml_math.testing import assert_same_surface
    >>> a = [[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]]
    >>> b = [[1, 1, 0], [0, 1, 0], [0, 0, 0], [1, 0, 0]]
    >>> assert_same_surface(a, [[0, 1, 2], [0, 2, 3]], b, [[0, 1, 2], [3, 0, 2]])

    Flipping a triangle makes them differ, unless orientation is ignored:

    >>> assert_same_surface(a, [[0, 1, 2], [0, 2, 3]], b, [[0, 1, 2], [3, 2, 0]])
    ... # doctest: +ELLIPSIS
    Traceback (most recent call last):
    ...
    AssertionError: surfaces differ: 1 of 2 triangles of a have no match in b ...
    >>> assert_same_surface(a, [[0, 1, 2], [0, 2, 3]], b, [[0, 1, 2], [3, 2, 0]],
    ...                     oriented=False)
    """
    tolerance = _validation.as_float(tolerance, "tolerance", positive=True)
    if not isinstance(oriented, (bool, np.bool_)):
        raise TypeError(f"oriented must be True or False, got {oriented!r}")
    pa, ta = _validation.as_mesh(points_a, triangles_a, points_name="points_a",
                                 triangles_name="triangles_a")  # fmt: skip
    pb, tb = _validation.as_mesh(points_b, triangles_b, points_name="points_b",
                                 triangles_name="triangles_b")  # fmt: skip
    both = np.concatenate([pa, pb])
    if len(both):
        centre = both.mean(axis=0)
        # weld_groups at precision 0 welds within 0.5 units: scale so 0.5
        # units are ``tolerance``.
        with np.errstate(over="ignore", invalid="ignore"):
            scaled = (both - centre) * (0.5 / tolerance)
        group = None
        if np.isfinite(scaled).all():
            try:
                group, _ = _weld.weld_groups(scaled, 0)
            except ValueError:  # the lattice would overflow int64
                pass
        if group is None:
            span = float((both.max(axis=0) - both.min(axis=0)).max())
            raise ValueError(
                f"tolerance={tolerance!r} is too small for coordinates spanning "
                f"{span:g}: corners cannot be compared that finely in 64-bit "
                "integers; give a larger tolerance"
            ) from None
    else:
        group = np.zeros(0, dtype=_numeric.INDEX)
    ca = _canonical(group[: len(pa)][ta], oriented)
    cb = _canonical(group[len(pa) :][tb], oriented)
    if len(ca) == len(cb) and np.array_equal(
        ca[np.lexsort(ca.T[::-1])], cb[np.lexsort(cb.T[::-1])]
    ):
        return
    extra_a, extra_b = _multiset_difference(ca, cb)
    # Report corners in each surface's own coordinates.
    first_point = np.full(int(group.max()) + 1, -1, dtype=_numeric.INDEX)
    first_point[group[::-1]] = np.arange(len(group) - 1, -1, -1)

    def corners(rows):
        return [both[first_point[r]].tolist() for r in rows[:max_report]]

    lines = [
        f"surfaces differ: {len(extra_a)} of {len(ta)} triangles of a have no "
        f"match in b and {len(extra_b)} of {len(tb)} triangles of b have no "
        f"match in a (tolerance={tolerance:g}, oriented={bool(oriented)})"
    ]
    if len(extra_a):
        lines.append(f"first unmatched in a: {corners(extra_a)}")
    if len(extra_b):
        lines.append(f"first unmatched in b: {corners(extra_b)}")
    raise AssertionError("\n".join(lines))
