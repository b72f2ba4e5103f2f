"""Consistent winding: every manifold edge walked once each way, bodies outward.

A triangle's winding says which side of it is outside. Two triangles sharing
an edge agree when they walk it in opposite directions; where they do not,
:func:`~geoml_math.geometry.reversed_edges` counts the edge, an
inside/outside test reads a hole, and a signed volume is not a volume (it
moves with the reference point). :func:`orient_consistently` flips the
fewest triangles that make every *manifold* edge (one on exactly two
triangles) agree, piece by piece, and then turns each closed piece outward.

Everything is vectorized: the pieces and a breadth-first tree of each come
from SciPy's compressed sparse graph routines, and the flip of every face
relative to its piece's first face is an exclusive-or along the tree,
accumulated by pointer jumping (``log2`` of the tree's depth passes).
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from geoml_math._numeric import DEFAULT_PRECISION, INDEX
from geoml_math._triangles import (
    degenerate_triangles,
    linked_components,
    volume_determinants,
)
from geoml_math._typing import ArrayLike, BoolArray, IntArray, MeshLike
from geoml_math.adapters._convert import mesh_pair
from geoml_math.geometry._edges import edge_table
from geoml_math.geometry._weld import check_precision, weld_representatives

__all__ = ["Orientation", "orientation", "orient_consistently"]


class Orientation(NamedTuple):
    """What :func:`orientation` found and did; ``m`` triangles, ``p`` pieces.

    A *piece* is a set of non-degenerate triangles connected through manifold
    edges (welded edges on exactly two triangles); an edge on one, three or
    more triangles does not connect. A degenerate triangle (two corners on
    one welded vertex) is in no piece.
    """

    #: (m, 3) int64: the triangles, each flipped one as ``(t0, t2, t1)``.
    triangles: np.ndarray
    #: (m,) bool: which triangles were flipped.
    flipped: np.ndarray
    #: (m,) int64: the piece of each triangle, ``0 .. p - 1`` in the order of
    #: each piece's first triangle; -1 for a degenerate one.
    piece: np.ndarray
    #: (p,) bool: the piece can be wound consistently (False for a Moebius
    #: strip or anything holding one): every manifold edge inside it agrees.
    consistent: np.ndarray
    #: (p,) bool: closed and consistent: each edge of the piece's triangles
    #: is walked exactly twice by them, once each way, after orientation.
    closed: np.ndarray
    #: (p,) float64: signed volume of each closed piece as it comes out,
    #: centred on a corner of the piece (NaN for a piece that is not closed).
    volume: np.ndarray


def orient_consistently(
    points: ArrayLike | MeshLike,
    triangles: ArrayLike | None = None,
    *,
    precision: int | None = DEFAULT_PRECISION,
    outward: bool = True,
) -> tuple[IntArray, BoolArray]:
    """Wind every piece of a surface consistently, closed pieces outward.

    Parameters
    ----------
    points : (n, 3) array_like, or a mesh
        Vertex coordinates; or the whole surface (a Trimesh, a PolyData, a
        ``read_dxf`` result, a ``(points, triangles)`` tuple), no triangles.
    triangles : (m, 3) array_like of int, optional
        Vertex indices; left out when ``points`` is a whole mesh.
    precision : int or None, default 6
        Decimal places the coordinates are welded to, as in :func:`weld`,
        to decide which triangles share an edge. None reads the indices as
        given: how to orient the output of :func:`split_touching_edges`,
        whose copies sit exactly on their originals and would weld back.
    outward : bool, default True
        Turn each closed, consistently wound piece so that its signed
        volume is positive.

    Returns
    -------
    triangles : (m, 3) ndarray of int64
        A new array: the triangles in their order, each flipped one written
        ``(t0, t2, t1)``; indices unchanged (nothing is welded or dropped).
    flipped : (m,) ndarray of bool
        Which triangles were flipped.

    See Also
    --------
    orientation : the same, with the pieces and what was found in each.
    reversed_edges, signed_volume

    Notes
    -----
    Triangles are connected through manifold edges: welded edges on exactly
    two non-degenerate triangles. Each connected piece is walked breadth
    first from its first triangle, each triangle wound to agree with the one
    it was reached from; of that winding and its reverse, the one flipping
    fewer triangles is kept (the first triangle's, on a tie). On a piece
    that can be wound consistently (orientable) this makes every manifold
    edge agree, whatever the order of the triangles. A piece that cannot
    (a Moebius strip, or a surface holding one) keeps the breadth-first
    winding, where some manifold edges still disagree; it is reported
    inconsistent by :func:`orientation` and never turned outward.

    Then each piece whose every edge is walked exactly twice by the piece's
    own triangles, once each way (closed), is flipped whole if its signed
    volume, centred on a corner of the piece, is negative. A closed piece
    of zero volume is left. Edges on three or more triangles (touching
    bodies, fins) separate pieces, so two cubes sharing an edge are two
    closed pieces, each turned outward on its own; an edge of such a kind
    keeps whatever winding its pieces give it. A degenerate triangle is
    never flipped. The arrays given are never written into.

    Examples
    --------
    A unit cube with one triangle flipped, and then all of them (inward):

    >>> import numpy as np
    >>> from geoml_math.geometry import reversed_edges, signed_volume
    >>> pts = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0],
    ...                 [0, 0, 1], [1, 0, 1], [1, 1, 1], [0, 1, 1]], float)
    >>> tri = np.array([[0, 2, 1], [0, 3, 2], [4, 5, 6], [4, 6, 7],
    ...                 [0, 1, 5], [0, 5, 4], [2, 3, 7], [2, 7, 6],
    ...                 [1, 2, 6], [1, 6, 5], [3, 0, 4], [3, 4, 7]])
    >>> bad = tri.copy()
    >>> bad[4] = bad[4, ::-1]
    >>> out, flipped = orient_consistently(pts, bad)
    >>> np.flatnonzero(flipped).tolist(), reversed_edges(pts, out)
    ([4], 0)
    >>> out, flipped = orient_consistently(pts, tri[:, ::-1])
    >>> int(flipped.sum()), signed_volume(pts, out)
    (12, 1.0)
    """
    out = orientation(points, triangles, precision=precision, outward=outward)
    return out.triangles, out.flipped


def orientation(
    points: ArrayLike | MeshLike,
    triangles: ArrayLike | None = None,
    *,
    precision: int | None = DEFAULT_PRECISION,
    outward: bool = True,
) -> Orientation:
    """:func:`orient_consistently`, with what it found in each piece.

    Parameters
    ----------
    points, triangles, precision, outward
        As for :func:`orient_consistently`.

    Returns
    -------
    Orientation
        ``triangles`` and ``flipped`` as :func:`orient_consistently` returns
        them, and per piece (see :class:`Orientation`) ``piece``,
        ``consistent``, ``closed`` and ``volume``.

    Examples
    --------
    Two unit cubes sharing an edge are two closed pieces; the second is
    wound inward and gets turned:

    >>> import numpy as np
    >>> pts = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0],
    ...                 [0, 0, 1], [1, 0, 1], [1, 1, 1], [0, 1, 1]], float)
    >>> tri = np.array([[0, 2, 1], [0, 3, 2], [4, 5, 6], [4, 6, 7],
    ...                 [0, 1, 5], [0, 5, 4], [2, 3, 7], [2, 7, 6],
    ...                 [1, 2, 6], [1, 6, 5], [3, 0, 4], [3, 4, 7]])
    >>> o = orientation(np.vstack([pts, pts + [1, 1, 0]]),
    ...                 np.vstack([tri, tri[:, ::-1] + 8]))
    >>> o.closed.tolist(), o.volume.tolist(), int(o.flipped.sum())
    ([True, True], [1.0, 1.0], 12)
    """
    if precision is not None:
        precision = check_precision(precision)
    outward = bool(outward)
    pts, tri = mesh_pair(points, triangles)
    n = pts.shape[0]
    welded = tri
    if n and precision is not None:
        welded = np.take(weld_representatives(pts, precision), tri)
    return orientation_of(pts, tri, welded, outward)


def orientation_of(pts, tri, welded, outward) -> Orientation:
    """:func:`orientation` of checked arguments, ``welded`` the triangles on
    the first point of each welded vertex (``weld_representatives``)."""
    m, n = tri.shape[0], pts.shape[0]
    live = np.flatnonzero(~degenerate_triangles(welded))
    table = edge_table(welded[live], n)
    h1, h2 = _manifold_pairs(table)
    f1, f2 = h1 // 3, h2 // 3
    count, label = _pieces(f1, f2, live.size)
    flip = _breadth_first_flips(f1, f2, table.forward[h1] == table.forward[h2], label)
    # Of each piece's winding and its reverse, the one with fewer flips.
    n_flip = np.bincount(label, weights=flip, minlength=count)
    size = np.bincount(label, minlength=count)
    flip ^= (2 * n_flip > size)[label]

    walk = table.forward ^ np.repeat(flip, 3)  # direction after the flips
    conflict = walk[h1] == walk[h2]
    consistent = np.bincount(label[f1], weights=conflict, minlength=count) == 0
    closed = consistent & _closed(table, walk, label, count)

    flipped = np.zeros(m, dtype=bool)
    flipped[live] = flip
    out = tri.copy()
    out[flipped] = tri[flipped][:, [0, 2, 1]]
    piece = np.full(m, -1, dtype=INDEX)
    piece[live] = label
    volume = np.full(count, np.nan)
    if closed.any():
        inside = np.flatnonzero(closed[label])
        vol = _piece_volumes(pts, out[live[inside]], label[inside], count)
        volume[closed] = vol[closed]
        if outward:
            turn = closed & (volume < 0)
            volume[turn] = -volume[turn]
            turn_face = np.zeros(m, dtype=bool)
            turn_face[live] = turn[label]
            flipped ^= turn_face
            out[turn_face] = out[turn_face][:, [0, 2, 1]]
    return Orientation(out, flipped, piece, consistent, closed, volume)


def _manifold_pairs(table):
    """The two half-edges ``(h1, h2)``, ``h1 < h2``, on each manifold edge."""
    edge = table.edge
    h = np.arange(edge.size, dtype=INDEX)
    lowest = np.empty(table.edge_count.size, dtype=INDEX)
    lowest[edge[::-1]] = h[::-1]  # the last write, the lowest half-edge, wins
    highest = np.empty_like(lowest)
    highest[edge] = h
    two = table.edge_count == 2
    return lowest[two], highest[two]


def _pieces(f1, f2, k):
    """(count, label) of the k faces joined by the pairs, numbered in the
    order of each piece's first face."""
    count, label = linked_components(f1, f2, k)
    first = np.empty(count, dtype=INDEX)
    first[label[::-1]] = np.arange(k - 1, -1, -1, dtype=INDEX)
    rank = np.empty(count, dtype=INDEX)
    rank[np.argsort(first)] = np.arange(count, dtype=INDEX)
    return int(count), rank[label].astype(INDEX, copy=False)


def _breadth_first_flips(f1, f2, same_way, label):
    """(k,) bool: flip each face to agree with the one a breadth-first walk
    of its piece, from the piece's first face, reached it from.

    The walk is one ``breadth_first_tree`` from an extra node joined to
    each piece's first face; the tree keeps the weight of each edge it
    takes, which says whether the two faces walk their edge the same way
    (weights 1 and 4, so two faces sharing several edges read "same way" if
    any of them does). A face's flip relative to its piece's first is the
    exclusive-or along its path in the tree, found by pointer jumping.
    """
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import breadth_first_tree

    k = label.size
    if k == 0:
        return np.zeros(0, dtype=bool)
    root = np.flatnonzero(np.r_[True, label[1:] > np.maximum.accumulate(label)[:-1]])
    top = k  # the extra node
    a = np.concatenate([f1, np.full(root.size, top, dtype=INDEX)])
    b = np.concatenate([f2, root])
    weight = np.concatenate([np.where(same_way, 4.0, 1.0), np.ones(root.size)])
    graph = coo_matrix((weight, (a, b)), shape=(k + 1, k + 1)).tocsr()
    tree = breadth_first_tree(graph, top, directed=False)
    parent = np.repeat(np.arange(k + 1, dtype=INDEX), np.diff(tree.indptr))
    anc = np.full(k + 1, top, dtype=INDEX)
    anc[tree.indices] = parent
    par = np.zeros(k + 1, dtype=bool)
    par[tree.indices] = tree.data >= 4.0
    while True:
        far = anc != top
        if not far.any():
            break
        par ^= par[anc] & far
        anc = np.where(far, anc[anc], top)
    return par[:k]


def _closed(table, walk, label, count):
    """(count,) bool: every edge of the piece's faces is walked exactly twice
    by them, the two ways different (``walk``, the direction after flips).

    An edge on one face opens its piece; an edge on two faces joins one
    piece to itself (checked by the caller); only the half-edges of edges on
    three or more faces are sorted by piece.
    """
    closed = np.ones(count, dtype=bool)
    on = table.edge_count[table.edge]
    closed[label[np.flatnonzero(on == 1) // 3]] = False
    many = np.flatnonzero(on >= 3)
    if many.size:
        key = (label[many // 3] * table.edge_count.size + table.edge[many]) * 2
        key += walk[many]
        key.sort()
        group = key >> 1
        start = np.flatnonzero(np.r_[True, group[1:] != group[:-1]])
        size = np.diff(np.append(start, key.size))
        good = size == 2
        good[good] &= key[start[good]] != key[start[good] + 1]
        closed[group[start[~good]] // table.edge_count.size] = False
    return closed


def _piece_volumes(points, triangles, label, count):
    """(count,) signed volume of each piece, each on a corner of its first
    triangle (any point near the piece keeps mine-grid coordinates exact
    enough; over a closed piece the sum does not depend on it)."""
    first = np.zeros(count, dtype=INDEX)  # (pieces with no face: unused)
    first[label[::-1]] = np.arange(label.size - 1, -1, -1, dtype=INDEX)
    centre = np.take(points, triangles[first, 0], axis=0)
    det = volume_determinants(points, triangles, np.take(centre, label, axis=0))
    return np.bincount(label, weights=det, minlength=count) / 6.0
