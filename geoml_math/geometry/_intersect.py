"""Self-intersections: the pairs of triangles of a mesh that cross.

A broad phase on a uniform grid of cells finds the pairs whose bounding boxes
overlap; exact rejections settle most (``_stars``: neighbours around a flat
vertex star; ``_touch``: boxes that only touch; one certified plane test) and
an exact narrow phase (``_tritri``) decides the rest.  All run on whole
arrays, chunked to bound memory; nothing loops over triangles in Python.
"""

from __future__ import annotations

import itertools
from collections import deque
from concurrent.futures import ThreadPoolExecutor

import numpy as np
from numpy.typing import ArrayLike, NDArray

from geoml_math._cores import usable_cores
from geoml_math._numeric import DEFAULT_PRECISION, INDEX
from geoml_math._stars import flat_stars, share_a_flat_star, star_ids
from geoml_math._touch import boxes_and_faces, touch_apart
from geoml_math._tritri import may_cross, pairs_cross, triangle_frames
from geoml_math._validation import as_int, as_mesh
from geoml_math.geometry._weld import check_precision, weld_representatives

__all__: list[str] = []  # crossing_pairs is package-internal (the report's)

# Candidate pairs decided per chunk (bounds the memory of the narrow phase).
_PAIR_CHUNK = 1 << 18  # about the size that stays in cache
# Most (triangle, cell) records per triangle before the cells are made larger.
_RECORDS_PER_TRIANGLE = 6
# The grid's cell side over the median box size: 2 puts nearly every box in
# at most two cells per axis (about 3 records a triangle on a surface) at the
# price of a few more pairs per cell than a side of 1 (6 records).
_CELL_SIDE = 2.0


def crossing_pairs(
    points: ArrayLike,
    triangles: ArrayLike,
    *,
    precision: int = DEFAULT_PRECISION,
    max_pairs: int | None = None,
) -> NDArray[np.int64]:
    """The pairs of triangles that cross each other.

    Parameters
    ----------
    points : (n, 3) array_like of float
    triangles : (m, 3) array_like of int
    precision : int, optional
        Decimal places vertices are welded to (see :func:`weld`): copies of a
        vertex count as one shared vertex.
    max_pairs : int, optional
        A budget: stop the search as soon as more than ``max_pairs`` pairs
        are found (None: find them all).  The pairs found so far are
        returned, sorted, and there are then more than ``max_pairs`` of
        them: a lower bound on the number of crossing pairs, which need not
        be those of the lowest triangle numbers.  At most ``max_pairs`` pairs
        returned means the search was complete.  8,000 copies of one
        triangle cross in 32 million pairs (about a minute and 0.5 GB to
        list); the search stops after a few chunks of ``2**18`` candidates
        instead.

    Returns
    -------
    pairs : (k, 2) ndarray of int64
        Rows ``(i, j)``, ``i < j``, sorted lexicographically, of triangles
        that meet somewhere other than what they share: sharing no welded
        vertex and touching or crossing anywhere; sharing one vertex and
        meeting elsewhere too; sharing an edge and meeting off it (folded
        onto each other, overlapping in one plane).  Two copies of one
        triangle (the same three welded vertices, either winding) overlap
        everywhere and count.  Triangles that only touch along a shared edge,
        or at a shared vertex, do not.

    Raises
    ------
    ValueError
        If the mesh or ``precision`` is invalid, or ``max_pairs`` negative.
    TypeError
        If ``max_pairs`` is not an integer (or None).

    See Also
    --------
    weld : which vertices are one.

    Notes
    -----
    Triangles without area take part in no pair: those repeating a welded
    vertex (the degenerate faces) and those whose three corners are
    collinear (decided exactly).  A segment has no sides, and these faces are
    reported, and removed by ``clean``, as degenerate faces and slivers.

    The coordinates are centred on the bounding-box centre of the vertices
    the triangles use, in float64, and every decision is then the exact sign
    of an orientation determinant (``orient3d``, or ``orient2d`` in a
    coordinate plane for coplanar triangles): computed in floating point,
    certified by Shewchuk's static error bound, and recomputed in exact
    integer arithmetic on the few rows the bound cannot certify (touching,
    coplanar neighbours).  So the answer is exact for the centred
    coordinates, at mine-grid offsets too; centring itself is exact wherever
    the span of the coordinates is small beside their offset (Sterbenz), and
    otherwise rounds by at most half a unit in the last place of the largest
    coordinate.  A floating-point test with a tolerance would instead call
    the many exactly coplanar neighbours of a flat bench crossing or not by
    chance; exact signs are what libigl's and CGAL's predicates give too.

    The triangles are numbered along a Morton curve of their first corners
    and the vertices in the order the triangles reach them, so that the
    gathers of neighbours stay in cache.  The broad phase registers each
    triangle's box in the cells of a uniform grid (side about twice the
    median box size, made larger while the records would exceed a few per
    triangle) and takes each pair of records in a cell once, in the cell
    holding the lowest corner of the two boxes' overlap.  Three exact
    rejections then settle nearly every candidate before the narrow phase
    (on a surface, nearly all are neighbours):

    * the two share a vertex whose star is flat, i.e. projects one to one
      onto a coordinate plane (module ``_stars``): then they meet only in
      what they share.  This settles the neighbours sharing a vertex or an
      edge everywhere but at the surface's boundary, its non-manifold
      edges, folds and sharp corners;
    * their boxes only touch, in a plane, line or point where the corners
      on the touching faces show they cannot meet other than in a shared
      vertex (module ``_touch``): the neighbours of a regular grid;
    * one certified plane test: the corners of one that it does not share
      lie all strictly on one side of the other's plane.

    Twins (two triangles on the same three welded vertices) cross without
    a test: the narrow phase's exact arithmetic would settle every one of
    their coplanar corners, about ten times the cost of another pair.

    The rest go to the exact narrow phase (module ``_tritri``), which
    reduces every case to closed segment-triangle tests.  Candidates are
    generated and decided in chunks of about 2**18 pairs of records, on a
    thread per core, which bounds the memory.

    References
    ----------
    .. [Shewchuk1997] J. R. Shewchuk, "Adaptive precision floating-point
       arithmetic and fast robust geometric predicates", Discrete &
       Computational Geometry 18 (1997) 305-363.

    Examples
    --------
    Two triangles crossing like the links of a chain, and a third far away:

    >>> pts = [[0, 0, 0], [2, 0, 0], [0, 2, 0],
    ...        [0.5, 0.5, -1], [0.5, 0.5, 1], [3, 3, 0],
    ...        [9, 9, 9], [10, 9, 9], [9, 10, 9]]
    >>> crossing_pairs(pts, [[0, 1, 2], [3, 4, 5], [6, 7, 8]]).tolist()
    [[0, 1]]

    With a budget of no pair, the search stops at the first one found:

    >>> crossing_pairs(pts, [[0, 1, 2], [3, 4, 5], [6, 7, 8]], max_pairs=0).tolist()
    [[0, 1]]
    """
    pts, tri = as_mesh(points, triangles)
    precision = check_precision(precision)
    if max_pairs is not None:
        max_pairs = as_int(max_pairs, "max_pairs", minimum=0)
    none = np.zeros((0, 2), dtype=INDEX)
    if tri.shape[0] < 2:
        return none
    # The order needs no weld (copies of a corner lie within the weld radius).
    order, rep = _side_by_side(
        lambda: _spatial_order(pts, tri), lambda: weld_representatives(pts, precision)
    )
    centred, welded = _local_vertices(pts, np.take(rep, np.take(tri, order, axis=0)))
    corners = np.take(centred, welded, axis=0)  # (m, 3, 3)
    frames, flat = triangle_frames(corners)
    keep = np.flatnonzero(~flat)
    if keep.size < 2:
        return none
    if keep.size < flat.size:
        corners, frames = corners[keep], frames[keep]
        welded, order = welded[keep], order[keep]

    def stars():
        axis = frames[:, 6].astype(INDEX)
        flat = flat_stars(centred, welded, frames[:, :3], frames[:, 3:6], axis)
        return star_ids(welded, flat)

    def grid():
        lo, hi, faces = boxes_and_faces(corners)
        records = _records(*_cells(lo, hi))
        return lo, hi, faces, records, _spans(records)

    ids, (lo, hi, faces, records, spans) = _side_by_side(stars, grid)
    corner_set = np.sort(welded, axis=1)  # a twin: the same three vertices

    def twins(i, j):
        same = np.take(corner_set, i, axis=0) == np.take(corner_set, j, axis=0)
        return same.all(axis=1)

    def decide(span):
        i, j = _cell_pairs(records, *span)
        live = np.flatnonzero(~share_a_flat_star(ids, i, j))
        i, j = np.take(i, live), np.take(j, live)
        live = np.flatnonzero(_boxes_overlap(lo, hi, i, j))
        i, j = np.take(i, live), np.take(j, live)
        live = np.flatnonzero(~touch_apart(lo, hi, faces, welded, i, j))
        i, j = np.take(i, live), np.take(j, live)
        twin = twins(i, j)  # they cross (pairs_cross would say so, slowly)
        ti, tj = i[twin], j[twin]
        live = np.flatnonzero(~twin)
        i, j = np.take(i, live), np.take(j, live)
        live = np.flatnonzero(may_cross(corners, frames, lo, hi, welded, i, j))
        i, j = np.take(i, live), np.take(j, live)
        hit = pairs_cross(centred, welded, frames, i, j)
        return np.stack([np.r_[ti, i[hit]], np.r_[tj, j[hit]]])

    found = _found_pairs(_in_threads(decide, spans), max_pairs)
    if not found:
        return none
    pairs = np.take(order, np.concatenate(found, axis=1).T)
    pairs.sort(axis=1)
    return pairs[np.lexsort((pairs[:, 1], pairs[:, 0]))]


def _found_pairs(decided, max_pairs):
    """The non-empty (2, k) results of ``decided`` (an iterator of the
    chunks' pairs, in order), stopped once more than ``max_pairs`` are in
    (its remaining chunks cancelled)."""
    found, total = [], 0
    for f in decided:
        if f.shape[1]:
            found.append(f)
            total += f.shape[1]
            if max_pairs is not None and total > max_pairs:
                decided.close()
                break
    return found


def _spatial_order(points, triangles):
    """An order of the triangles along a Morton curve of their first
    corners (a grid of up to 2**14 cells a side), so that the gathers of
    neighbours stay in cache."""
    m = triangles.shape[0]
    first = np.take(points, triangles[:, 0], axis=0)
    low = first.min(axis=0)
    span = float((first.max(axis=0) - low).max())
    ib = max(1, (m - 1).bit_length())
    bits = min(14, (63 - ib) // 3)
    if span > 0:
        cell = np.floor((first - low) * ((2**bits - 1) / span)).astype(INDEX)
        np.clip(cell, 0, 2**bits - 1, out=cell)
    else:
        cell = np.zeros((m, 3), dtype=INDEX)
    key = _morton(cell.T)
    key <<= ib
    key |= np.arange(m, dtype=INDEX)
    key.sort()
    key &= (1 << ib) - 1
    return key


def _local_vertices(points, welded):
    """The vertices the triangles use, numbered as the triangles reach
    them (neighbours get near numbers) and centred on their bounding box,
    with the triangles renumbered."""
    flat = welded.reshape(-1)
    where = np.empty(points.shape[0], dtype=INDEX)
    where[flat] = np.arange(flat.size, dtype=INDEX)
    first = np.flatnonzero(np.take(where, flat) == np.arange(flat.size))
    used = np.take(flat, first)  # each used vertex once, in order of reach
    number = np.empty(points.shape[0], dtype=INDEX)
    number[used] = np.arange(used.size, dtype=INDEX)
    local = np.take(points, used, axis=0)
    local -= 0.5 * (local.min(axis=0) + local.max(axis=0))
    return local, np.take(number, welded)


def _boxes_overlap(lo, hi, i, j):
    """(k,) bool: the closed boxes of ``i`` and ``j`` overlap."""
    ok = np.ones(i.shape[0], dtype=bool)
    for x in range(3):
        ok &= np.take(lo[x], i) <= np.take(hi[x], j)
        ok &= np.take(lo[x], j) <= np.take(hi[x], i)
    return ok


def _side_by_side(first, second):
    """``(first(), second())``, the first on another thread when there are
    two cores or more (NumPy releases the GIL in its loops)."""
    if usable_cores() < 2:
        return first(), second()
    with ThreadPoolExecutor(1) as pool:
        job = pool.submit(first)
        other = second()
        return job.result(), other


def _in_threads(fn, items):
    """``fn`` of each item, yielded in order, computed on a thread per core
    (NumPy releases the GIL in its loops), with no more than two items per
    thread in flight so that memory stays bounded.  Closing the generator
    cancels the items not yet started (and waits for those running)."""
    threads = usable_cores()
    items = iter(items)
    head = list(itertools.islice(items, 2))
    if threads < 2 or len(head) < 2:  # one chunk: no pool
        for item in itertools.chain(head, items):
            yield fn(item)
        return
    items = itertools.chain(head, items)
    pending = deque()
    with ThreadPoolExecutor(threads) as pool:
        try:
            for item in items:
                pending.append(pool.submit(fn, item))
                if len(pending) >= 2 * threads:
                    yield pending.popleft().result()
            while pending:
                yield pending.popleft().result()
        finally:
            for job in pending:
                job.cancel()


def _cells(lo, hi):
    """Each box's lowest cell and its number of cells along each axis
    ((3, m) int64), on a grid whose cells are made larger until the boxes
    cover no more than a few cells each."""
    m = lo.shape[1]
    origin = lo.min(axis=1, keepdims=True)
    span = float((hi.max(axis=1, keepdims=True) - origin).max())
    size = _CELL_SIDE * float(np.median((hi - lo).max(axis=0)))
    # No more than 2**20 cells along an axis: the keys pack into 63 bits.
    size = max(size, span * 2.0**-20, np.finfo(float).tiny)
    while True:
        first = np.floor((lo - origin) / size).astype(INDEX)
        width = np.floor((hi - origin) / size).astype(INDEX)
        width -= first
        width += 1
        count = width[0] * width[1] * width[2]
        if count.sum() <= _RECORDS_PER_TRIANGLE * m + 1024:
            return first, width, count
        size *= 2.0


def _records(first, width, count):
    """(triangle, low-corner bits) of every cell each box covers, sorted by
    the cells' Morton keys, and the keys.

    Bit ``a`` says the cell is the box's lowest along axis ``a``.  Boxes at
    most two cells wide (nearly all) are expanded by the eight offsets,
    keying each from the box's lowest cell and the one above it per axis;
    the rest cell by cell.
    """
    small = (width[0] <= 2) & (width[1] <= 2) & (width[2] <= 2)
    spread = [[_spread(first[a]), _spread(first[a] + 1)] for a in range(3)]
    tris, keys, bits = [], [], []
    for off in np.ndindex(2, 2, 2):
        sel = small.copy()
        for a in range(3):
            if off[a]:
                sel &= width[a] == 2
        sel = np.flatnonzero(sel)
        key = np.take(spread[0][off[0]], sel)
        key |= np.take(spread[1][off[1]], sel) << 1
        key |= np.take(spread[2][off[2]], sel) << 2
        tris.append(sel)
        keys.append(key)
        bits.append(
            np.full(sel.size, (1 - off[0]) + 2 * (1 - off[1]) + 4 * (1 - off[2]))
        )
    big = np.flatnonzero(~small)
    if big.size:
        tri, key, bit = _cell_by_cell(first[:, big], width[:, big], np.take(count, big))
        tris.append(np.take(big, tri))
        keys.append(key)
        bits.append(bit)
    key, tri = np.concatenate(keys), np.concatenate(tris)
    bits = np.concatenate(bits).astype(np.int8)
    tb = max(1, int(first.shape[1] - 1).bit_length())
    kb = 3 * max(1, int((first + width).max()).bit_length())
    if kb + tb + 3 <= 63:  # sort one packed key: cell, triangle, bits
        key <<= tb + 3
        key |= tri << 3
        key |= bits
        key.sort()
        bits = (key & 7).astype(np.int8)
        tri = (key >> 3) & ((1 << tb) - 1)
        key >>= tb + 3
        return tri, key, bits
    order = np.argsort(key)
    return np.take(tri, order), np.take(key, order), np.take(bits, order)


def _cell_by_cell(first, width, count):
    """_records' (triangle, key, bits) of boxes of any width, unsorted."""
    m = first.shape[1]
    tri = np.repeat(np.arange(m, dtype=INDEX), count)
    step = np.arange(tri.size, dtype=INDEX)
    step -= np.repeat(np.cumsum(count) - count, count)
    key = np.zeros(tri.size, dtype=INDEX)
    bits = np.zeros(tri.size, dtype=np.int8)
    for a in range(3):
        w = np.take(width[a], tri)
        off = step % w if a < 2 else step
        if a < 2:
            step //= w
        bits += (off == 0) * np.int8(1 << a)
        off += np.take(first[a], tri)
        key |= _spread(off) << a
    return tri, key, bits


def _spread(x):
    """The bits of ``x`` (int64 below ``2**21``) two places apart: one axis
    of a Morton key."""
    x = x & 0x1FFFFF
    x = (x | (x << 32)) & 0x1F00000000FFFF
    x = (x | (x << 16)) & 0x1F0000FF0000FF
    x = (x | (x << 8)) & 0x100F00F00F00F00F
    x = (x | (x << 4)) & 0x10C30C30C30C30C3
    x = (x | (x << 2)) & 0x1249249249249249
    return x


def _morton(cell):
    """(r,) int64 Morton keys of (3, r) cell coordinates below ``2**21``."""
    return _spread(cell[0]) | (_spread(cell[1]) << 1) | (_spread(cell[2]) << 2)


def _spans(records):
    """Ranges ``(a, b)`` of the sorted records whose pairs with later records
    of their cells number about ``_PAIR_CHUNK``: the chunks decided."""
    tri, key, _ = records
    r = tri.size
    if r < 2:
        return []
    start = np.flatnonzero(np.r_[True, key[1:] != key[:-1]])
    group_end = np.repeat(np.r_[start[1:], r], np.diff(np.r_[start, r]))
    partners = group_end - np.arange(r) - 1  # later records in the same cell
    total = np.cumsum(partners)
    cuts = np.searchsorted(total, np.arange(_PAIR_CHUNK, int(total[-1]), _PAIR_CHUNK))
    return [
        (a, b, partners[a:b])
        for a, b in zip(np.r_[0, cuts], np.r_[cuts, r], strict=True)
        if partners[a:b].any()
    ]


def _cell_pairs(records, a, b, n):
    """``(i, j)`` (int64) of the records ``a .. b`` and the ``n`` later
    records of their cells, each pair of triangles once: in the cell holding
    the low corner of their boxes' overlap (bits of both records)."""
    tri, _, bits = records
    small = np.int32 if tri.size + int(n.sum()) < 2**31 else INDEX  # fewer bytes
    left = np.repeat(np.arange(a, b, dtype=small), n)
    right = left + 1
    right += np.arange(left.size, dtype=small)
    right -= np.repeat((np.cumsum(n) - n).astype(small), n)
    ok = np.flatnonzero((np.take(bits, left) | np.take(bits, right)) == 7)
    return np.take(tri, np.take(left, ok)), np.take(tri, np.take(right, ok))
