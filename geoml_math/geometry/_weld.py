"""Welding: which vertices are one place.

The contract (CONVENTIONS.md): points within half a unit of the last decimal
place (``h = 0.5 * 10**-precision``) in every coordinate weld, even across a
rounding boundary and transitively; points more than one unit apart in some
coordinate never weld unless such a chain links them.

Rounding alone breaks the first promise (two copies 1e-9 apart either side of
a boundary round apart).  Instead the coordinates are binned on a lattice of
side ``h``, anchored on a coarse fixed grid (multiples of ``2**30 h``) just
below the points' minimum corner.  Two points in one bin are within ``h`` in
every coordinate, so they weld; two points within ``h`` of each other fall in
the same or in neighbouring bins (26-neighbourhood).  Neighbouring bins are
united only where some point of one is within ``h`` of some point of the
other (``_weld_bins._welded_cells``): points in neighbouring bins can be nearly ``2h``
apart, and uniting every occupied neighbour would chain points 0.51 units
apart into one vertex however far the chain runs.  So the welded vertices
are exactly the connected components of "within ``h`` in every coordinate",
which keeps both promises; and since no two welded vertices are then within
``h`` of each other, welding again changes nothing.  Up to rounding: the bins
are computed in float64 up to ``2**31`` bins from the anchor, so a pair whose
distance is within about ``3e-7 h`` of exactly ``h`` may fall either way
(the reference, comparing coordinates directly, may decide it otherwise).
``_weld_reference.weld_groups_reference`` computes those components plainly
(a k-d tree); ``weld_groups`` gives the same answer with a few packed-key
sorts: the lattice in ``_weld_bins.py``, the numbering in ``_weld_order.py``.
"""

from __future__ import annotations

import numpy as np

from geoml_math._numeric import DEFAULT_PRECISION, INDEX, MAX_PRECISION, weld_radius
from geoml_math._typing import ArrayLike, FloatArray, IntArray, MeshLike
from geoml_math._validation import as_int
from geoml_math.adapters._convert import mesh_pair
from geoml_math.geometry._sorting import inverse_permutation
from geoml_math.geometry._weld_bins import (
    check_span,
    crowded_points,
    exact_copies,
    first_of_bins,
    first_of_rest,
    group_heads,
    lattice_anchor,
    soup_kind,
)
from geoml_math.geometry._weld_order import (
    break_ties,
    rounded_order,
    rounding_fits,
    scaled_rint,
    touching,
    x_keys,
)
from geoml_math.geometry._weld_reference import weld_groups_reference

__all__ = ["weld", "weld_groups"]


def check_precision(precision: object) -> int:
    precision = as_int(precision, "precision")
    if abs(precision) > MAX_PRECISION:
        raise ValueError(
            f"precision must be from {-MAX_PRECISION} to {MAX_PRECISION} decimal "
            f"places, got {precision}"
        )
    return precision


def representatives(points: np.ndarray, precision: int):
    """(rep or None for the identity, lo, hi); see weld_representatives."""
    n = points.shape[0]
    lo, hi, h, anchor = check_span(points, precision)
    if n < 2:
        return None, lo, hi
    soup, exact = soup_kind(points, anchor, h)
    if exact:
        # Most points have exact copies (an STL file): weld the distinct ones.
        distinct, inv = exact_copies(np.ascontiguousarray(points))
        if distinct.size < n:
            sub = np.take(points, distinct, axis=0)
            soup = sub.shape[0] > 1 and soup_kind(sub, anchor, h)[0]
            rep_sub = _representatives_of(sub, anchor, h, precision, soup)
            if rep_sub is not None:
                distinct = np.take(distinct, rep_sub)
            return np.take(distinct, inv), lo, hi
    return _representatives_of(points, anchor, h, precision, soup), lo, hi


def _representatives_of(points, anchor, h, precision, soup):
    """rep or None for the identity; ``soup``: whether most points have copies."""
    n = points.shape[0]
    if n < 2:
        return None
    if soup:
        # Most points have copies: finding the lone ones would be a wasted
        # sort; group them all into cells straight away.
        rest = np.arange(n, dtype=INDEX)
    else:
        rest = crowded_points(points, anchor, h)
    if rest.size == 0:
        return None
    rep_rest = first_of_rest(points, rest, anchor, h)
    if rep_rest is None:  # pragma: no cover - a 64-bit hash collision
        group, first = weld_groups_reference(points, precision)
        return first[group]
    if (rep_rest == rest).all():
        return None
    if rest.size == n:  # every point was looked at
        return rep_rest
    rep = np.arange(n, dtype=INDEX)
    rep[rest] = rep_rest
    return rep


def weld_representatives(
    points: np.ndarray, precision: int = DEFAULT_PRECISION
) -> IntArray:
    """The first point of each point's welded vertex: the unordered weld.

    Private, for code that only needs to know which points are one vertex
    (edge counts, components) and not :func:`weld`'s output order.

    Parameters
    ----------
    points : (n, d) ndarray of float64
        Already validated (finite), ``d`` of 1, 2 or 3.
    precision : int
        Decimal places.

    Returns
    -------
    rep : (n,) ndarray of int64
        ``rep[i]`` is the lowest input index among the points welded with
        point ``i``, so ``rep[rep] == rep`` and ``rep <= arange(n)``. Use
        ``rep[triangles]`` as welded triangles indexing ``n`` vertices (the
        unused ones are harmless to counting).

    Notes
    -----
    Exactly the grouping of :func:`weld_groups`, which is built on it.
    """
    n = points.shape[0]
    if n == 0:
        return np.zeros(0, dtype=INDEX)
    rep, _, _ = representatives(points, precision)
    return np.arange(n, dtype=INDEX) if rep is None else rep


def _weld_groups_one_sort(points, lo, hi, h, anchor, precision):
    """weld_groups for points that are mostly vertices of their own.

    The sorts by rounded value that number the groups also find most lone
    points: a point whose rounded x is two or more units from every other
    point's is at least one unit (two bins) from every other point in x, so
    nothing welds to it; where rounded x ties (the vertices of a marching-
    cubes surface share grid values), the same test on rounded y within the
    tie, then z (``_weld_order.break_ties`` with ``near``). Only the rest go
    through the block test and the exact path. None when the keys do not
    pack.
    """
    n = points.shape[0]
    fits = rounding_fits(lo, hi, n, precision)
    if fits is None:
        return None
    qlo, ib = fits
    order, key = x_keys(points, None, qlo[0], ib, precision)
    near = touching(key)
    order = break_ties(order, key, points, None, qlo, precision, near)
    cand = np.sort(order[near])
    rep_rest = None
    if cand.size > 1:
        sub = crowded_points(np.take(points, cand, axis=0), anchor, h)
        rest = cand[sub]
        if rest.size:
            rep_rest = first_of_rest(points, rest, anchor, h)
            if rep_rest is None:  # pragma: no cover - a 64-bit hash collision
                return weld_groups_reference(points, precision)
            if (rep_rest == rest).all():
                rep_rest = None
    if rep_rest is None:  # every point a vertex of its own
        return inverse_permutation(order), order
    rep = np.arange(n, dtype=INDEX)
    rep[rest] = rep_rest
    is_first, first, compact = group_heads(rep)
    gorder = np.take(compact, order[np.take(is_first, order)])  # heads, in order
    return _numbered(rep, first, compact, gorder)


def _numbered(rep, first, compact, order):
    """(group, first) of weld_groups from the groups of ``rep`` (see
    ``group_heads``) and their output ``order``."""
    group = np.take(inverse_permutation(order), np.take(compact, rep))
    return group, np.take(first, order)


def weld_groups(
    points: np.ndarray, precision: int = DEFAULT_PRECISION
) -> tuple[IntArray, IntArray]:
    """Group validated points into welded vertices.

    Parameters
    ----------
    points : (n, d) ndarray of float64
        Already validated (finite), ``d`` of 1, 2 or 3.
    precision : int
        Decimal places.

    Returns
    -------
    group : (n,) ndarray of int64
        The welded vertex of each point, numbered in the output order of
        :func:`weld` (lexicographic by the rounded value of each group's first
        point, ties by that point's input position).
    first : (g,) ndarray of int64
        The input index of each welded vertex's first point.

    See Also
    --------
    weld_representatives : the same grouping, unnumbered and cheaper.

    Notes
    -----
    Bins of side ``h = 0.5 * 10**-precision`` (see the module docstring for
    their anchor); the points of a bin weld, and a bin is united with an
    occupied neighbour (26-neighbourhood) where a point of each is within
    ``h`` of the other in every coordinate, transitively. See the module
    docstring for why that is the contract, and the comment above for how it
    is made fast: in the common case one sort of packed int64 keys (by
    rounded x, which both numbers the groups and shows most points to be
    alone), no per-point Python.
    """
    return _weld_groups(points, precision)


def _weld_groups(points, precision, span=None):
    """weld_groups; ``span``, ``check_span`` of the points, for the distinct
    points of a soup (the same corners): no exact copies among them."""
    n = points.shape[0]
    if n == 0:
        return np.zeros(0, dtype=INDEX), np.zeros(0, dtype=INDEX)
    lo, hi, h, anchor = check_span(points, precision) if span is None else span
    soup, exact = soup_kind(points, anchor, h) if n > 1 else (False, False)
    if exact and span is None:
        # Most points have exact copies (an STL file): weld the distinct ones.
        distinct, inv = exact_copies(np.ascontiguousarray(points))
        if distinct.size < n:
            group, first = _weld_groups(
                np.take(points, distinct, axis=0), precision, (lo, hi, h, anchor)
            )
            return np.take(group, inv), np.take(distinct, first)
    if n > 1 and points.shape[1] > 1 and not soup:
        out = _weld_groups_one_sort(points, lo, hi, h, anchor, precision)
        if out is not None:
            return out
    rep = _representatives_of(points, anchor, h, precision, soup) if n > 1 else None
    if rep is None:  # every point a vertex of its own
        order = rounded_order(points, None, lo, hi, precision)
        return inverse_permutation(order), order
    _, first, compact = group_heads(rep)
    heads = np.take(points, first, axis=0)  # one gather, not one per key
    order = rounded_order(heads, None, lo, hi, precision)
    return _numbered(rep, first, compact, order)


def weld(
    points: ArrayLike | MeshLike,
    triangles: ArrayLike | None = None,
    precision: int = DEFAULT_PRECISION,
) -> tuple[FloatArray, IntArray]:
    """Merges vertices sitting at the same place, remapping the triangles.

    Whether a surface is closed is a question about its edges, and an edge is
    only shared if the triangles meeting along it say so with the same two
    indices. Plenty of meshes are closed in space while indexing every
    triangle's corners separately (``pyvista.Cylinder`` is one), and welding is
    what lets the seams be seen for what they are.

    Parameters
    ----------
    points : (n, 3) array_like, or a mesh
        Vertex coordinates; or the whole surface (a Trimesh, a PolyData, a
        ``read_dxf`` result, a ``(points, triangles)`` tuple), no triangles.
    triangles : (m, 3) array_like of int, optional
        Vertex indices; left out when ``points`` is a whole mesh.
    precision : int, default 6
        Decimal places the coordinates are matched to (by keyword when
        ``points`` is a whole mesh).

    Returns
    -------
    points : (g, 3) ndarray of float64
        The distinct vertices, ``g <= n``, sorted lexicographically by their
        rounded value. Each is one of the original points (the first in input
        order of those it stands for), never a rounded value.
    triangles : (m, 3) ndarray of int64
        The triangles, in their original order, indexing the new points.

    See Also
    --------
    drop_degenerate_faces, edge_defects

    Notes
    -----
    Points within half a unit of the last place (``0.5 * 10**-precision``) in
    every coordinate weld even where they straddle a rounding boundary, and
    transitively; points more than one unit apart in some coordinate never
    weld unless a chain of such neighbours links them. Rounding, as trimesh
    and libigl do, splits a vertex whose copies straddle a boundary.

    Points that no triangle uses are kept, and welded like the rest.

    Examples
    --------
    Two copies of a corner a nanometre apart either side of a rounding
    boundary are one vertex:

    >>> import numpy as np
    >>> from geoml_math.geometry import weld
    >>> pts = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0],
    ...                 [0.4999995 - 1e-9, 0, 0], [0.4999995 + 1e-9, 0, 0]])
    >>> p, t = weld(pts, [[0, 1, 2], [3, 1, 2], [4, 1, 2]])
    >>> len(p), t.tolist()
    (4, [[0, 3, 1], [2, 3, 1], [2, 3, 1]])
    """
    precision = check_precision(precision)
    pts, tri = mesh_pair(points, triangles)
    group, first = weld_groups(pts, precision)
    return np.take(pts, first, axis=0), np.take(group, tri)


def layers_fit(lo, hi, sizes, precision) -> np.ndarray:
    """(L,) bool: the blocks of points (corners ``lo``, ``hi``, ``sizes``
    points) :func:`weld_groups_by_block` welds as :func:`weld_groups` would.

    Those whose lattice does not overflow (:func:`check_span` would raise) and
    whose rounded coordinates pack into the keys that number the groups
    (``rounding_fits``), conservatively; the rest the caller welds alone.
    """
    h = weld_radius(precision)
    span_ok = ((hi - lattice_anchor(lo, h)) / h < 2.0**62).all(axis=1)
    qlo, qhi = scaled_rint(lo, precision), scaled_rint(hi, precision)
    small = (np.abs(qlo) < 2.0**52).all(axis=1) & (np.abs(qhi) < 2.0**52).all(axis=1)
    with np.errstate(invalid="ignore", over="ignore"):
        keys = (qhi[:, 0] - qlo[:, 0] + 1.0) * np.maximum(sizes, 2) < 2.0**61
    return span_ok & small & keys


def weld_groups_by_block(points: np.ndarray, starts: np.ndarray, precision: int):
    """:func:`weld_groups` of each block of points on its own, in one pass.

    Parameters
    ----------
    points : (n, d) ndarray of float64
        Validated points, block after block.
    starts : (L + 1,) ndarray of int64
        Block ``k`` is ``points[starts[k]:starts[k + 1]]`` (none empty), each
        one for which :func:`layers_fit` holds.
    precision : int
        Decimal places.

    Returns
    -------
    group : (n,) ndarray of int64
        The welded vertex of each point: block ``k``'s vertices are numbered
        ``vertex_starts[k]`` onwards, in :func:`weld_groups` order for that
        block alone.
    first : (g,) ndarray of int64
        The (global) index of each welded vertex's first point.
    vertex_starts : (L + 1,) ndarray of int64
        Where each block's vertices start.

    Notes
    -----
    No point welds to a point of another block, and each block's answer is
    bit for bit its own :func:`weld_groups`: its points are binned on its
    own lattice anchor (the same float64 arithmetic), the lattices are then
    moved apart along x, in whole lattice blocks and two bins or more from
    each other, so that no two blocks' bins are neighbours, and the groups
    are numbered by block, then by rounded first point, then by index.
    """
    n, d = points.shape
    n_blocks = starts.size - 1
    h = weld_radius(precision)
    block = np.repeat(np.arange(n_blocks, dtype=INDEX), np.diff(starts))
    lo = np.minimum.reduceat(points, starts[:-1], axis=0)
    bins = points - lattice_anchor(lo, h)[block]
    bins /= h
    bins = bins.astype(INDEX)  # non-negative, so truncation is floor
    bmin = np.minimum.reduceat(bins[:, 0], starts[:-1])
    bmax = np.maximum.reduceat(bins[:, 0], starts[:-1])
    base = (bmin >> 10) << 10
    width = (((bmax - base + 2) >> 10) + 1) << 10
    if float(width.astype(float).sum()) >= 2.0**61:  # split: each half fits
        return _halves(points, starts, precision)
    shift = np.cumsum(width) - width - base
    bins[:, 0] += shift[block]
    rep = first_of_bins(points, bins, np.arange(n, dtype=INDEX), h)
    if rep is None:  # pragma: no cover - a 64-bit hash collision
        return _one_by_one(points, starts, precision)
    _, first, compact = group_heads(rep)
    keys = [scaled_rint(np.take(points[:, a], first), precision) for a in range(d)]
    order = np.lexsort((first, *keys[::-1], block[first]))
    group, first = _numbered(rep, first, compact, order)
    vertex_starts = np.searchsorted(block[first], np.arange(n_blocks + 1))
    return group, first, vertex_starts.astype(INDEX)


def _halves(points, starts, precision):
    """weld_groups_by_block of the first and second halves of the blocks."""
    k = (starts.size - 1) // 2
    if k == 0:  # pragma: no cover - one block always fits
        return _one_by_one(points, starts, precision)
    a, b = starts[: k + 1], starts[k:] - starts[k]
    ga, fa, va = weld_groups_by_block(points[: starts[k]], a, precision)
    gb, fb, vb = weld_groups_by_block(points[starts[k] :], b, precision)
    return (
        np.concatenate([ga, gb + fa.size]),
        np.concatenate([fa, fb + starts[k]]),
        np.concatenate([va, vb[1:] + fa.size]),
    )


def _one_by_one(points, starts, precision):  # pragma: no cover - see callers
    """weld_groups_by_block, block by block."""
    out_g, out_f, vs = [], [], [0]
    for s, e in zip(starts[:-1], starts[1:]):
        g, f = weld_groups(points[s:e], precision)
        out_g.append(g + vs[-1])
        out_f.append(f + s)
        vs.append(vs[-1] + f.size)
    return np.concatenate(out_g), np.concatenate(out_f), np.asarray(vs, dtype=INDEX)
