"""Welding's lattice: bins of side ``h`` and the links between them.

The fast path of :func:`~geoml_math.geometry._weld.weld_groups` (see
``_weld.py`` for the contract).  The same rule as the reference (points
within ``h`` in every coordinate weld, transitively), on a lattice of bins of
side ``h``, organised around packed-key sorts (``_sorting.py``):

1. Points -> bins.  One packed sort by a hash of the bin groups the points
   into occupied bins ("cells"); adjacent equal hashes whose bins differ
   (a collision) are split exactly.
2. Most cells have no occupied neighbour.  A cell whose coarse block
   (1024 bins a side) holds no other cell, and which is not on the block's
   rim, has all 26 neighbours inside that empty block: it is a vertex of its
   own.  One packed sort of the cells by a hash of their block finds them
   (a collision only makes more candidates, never fewer).
3. The remaining candidates (block rims, crowded blocks) look up their 13
   forward neighbours among themselves only: a neighbour of a candidate is a
   candidate, since a lone interior cell's neighbours all lie in its block.
   Neighbouring cells are linked only where a point of each is within ``h``
   of the other (:func:`_welded_cells`).

Numbering the groups (step 4) is ``_weld_order.py``'s business.
"""

from __future__ import annotations

import numpy as np

from geoml_math._numeric import INDEX, weld_radius
from geoml_math._triangles import linked_components
from geoml_math.geometry._sorting import (
    bits_for,
    packed_order,
    run_starts,
    sort_packed,
)

# Half of the 26 neighbour offsets: the other half is the same pairs reversed.
_FORWARD = np.array(
    [
        (i, j, k)
        for i in (-1, 0, 1)
        for j in (-1, 0, 1)
        for k in (-1, 0, 1)
        if (i, j, k) > (0, 0, 0)
    ],
    dtype=INDEX,
)


def lattice_anchor(lo: np.ndarray, h: float) -> np.ndarray:
    """Where the lattice starts: a multiple of ``2**30 h`` below the minimum.

    Not the minimum itself: welding can remove the minimum point (it joins a
    group whose first point lies elsewhere), and a lattice that moved with it
    would bin the welded points differently, so welding twice could merge
    more than welding once. Anchored on a coarse fixed grid, the bins of the
    points that remain do not change, and weld is idempotent.
    """
    coarse = h * 2.0**30
    return (np.floor(lo / coarse) - 1.0) * coarse


_MIX = np.array(
    [0x9E3779B97F4A7C15, 0xC2B2AE3D27D4EB4F, 0x165667B19E3779F9], dtype=np.uint64
)

_BLOCK_BITS = 10

_BLOCK_MASK = (1 << _BLOCK_BITS) - 1


def _hash(bins: np.ndarray) -> np.ndarray:
    """Multiply-add hash of integer rows (n, d) as uint64; wraps by design.

    Only the top bits are used (they mix every input bit). Collisions cost
    time, never correctness: every use checks the bins themselves. Linear
    (wrapping): the hash of ``bins + offset`` is the hash of ``bins`` plus
    the hash of ``offset``, which ``_neighbour_pairs`` relies on.
    """
    u = bins.view(np.uint64)
    h = u[:, 0] * _MIX[0]
    for a in range(1, bins.shape[1]):
        h += u[:, a] * _MIX[a]
    return h


def _top_bits(h: np.ndarray, bits: int) -> np.ndarray:
    """The top ``bits`` bits of uint64 hashes as non-negative int64."""
    return (h >> np.uint64(64 - bits)).astype(INDEX)


def _cells(bins: np.ndarray):
    """Points sharing a bin: ``(g, head, by_cell)``, the number of cells,
    each cell's first point, and ``(rows, their cells)``: the points grouped
    by cell (cells ascending, points ascending within a cell)."""
    n = bins.shape[0]
    hb = 63 - bits_for(n)
    order, skey = packed_order(_top_bits(_hash(bins), hb), hb)
    start = run_starts(skey)
    mixed = np.zeros(n - 1, dtype=bool)
    for a in range(bins.shape[1]):  # column by column: 1-D gathers
        c = np.take(bins[:, a], order)
        mixed |= c[1:] != c[:-1]
    mixed &= ~start[1:]
    if mixed.any():  # a hash collision
        order, start = split_mixed_runs(order, start, bins, mixed)
    cell_sorted = np.cumsum(start, dtype=INDEX) - 1
    return int(cell_sorted[-1]) + 1, order[start], (order, cell_sorted)


def split_mixed_runs(order, start, rows, mixed):
    """Split runs of equal hashes whose rows differ: ``(order, start)``.

    ``order`` lists the items in runs (``start`` True where a run begins,
    items ascending within a run); ``mixed[i]`` says that sorted items ``i``
    and ``i + 1`` lie in one run but their ``rows`` (``(n, d)``, in item
    order) differ: a hash collision. Each run concerned is sorted by its
    exact rows, stably, so that every run of the result holds equal rows,
    items still ascending within it (the runs split off go to the end).
    """
    n = order.shape[0]
    run = np.cumsum(start) - 1
    bad_run = np.zeros(int(run[-1]) + 1, dtype=bool)
    bad_run[run[1:][mixed]] = True
    pos = np.flatnonzero(bad_run[run])
    sub_rows = np.take(rows, order[pos], axis=0)
    sub = np.lexsort(tuple(sub_rows.T[::-1]) + (run[pos],))
    pos, sub_rows = pos[sub], sub_rows[sub]
    fresh = np.ones(pos.size, dtype=bool)
    fresh[1:] = (run[pos][1:] != run[pos][:-1]) | (sub_rows[1:] != sub_rows[:-1]).any(
        axis=1
    )
    # Reorder the sorted sequence so that each exact run is contiguous.
    keep = np.ones(n, dtype=bool)
    keep[pos] = False
    new_order = np.concatenate([order[keep], order[pos]])
    new_start = np.concatenate([start[keep], fresh])
    # A kept position whose run lost its head now starts itself.
    kept_pos = np.flatnonzero(keep)
    head = np.ones(kept_pos.size, dtype=bool)
    head[1:] = run[kept_pos][1:] != run[kept_pos][:-1]
    new_start[: kept_pos.size] = head
    return new_order, new_start


def _candidates(cell_bins: np.ndarray) -> np.ndarray:
    """Cells that may have an occupied neighbour (a superset; see step 2)."""
    g = cell_bins.shape[0]
    low = cell_bins & _BLOCK_MASK
    rim = ((low == 0) | (low == _BLOCK_MASK)).any(axis=1)
    hb = 63 - bits_for(g)
    blocks = np.ascontiguousarray(cell_bins >> _BLOCK_BITS)
    order, skey = packed_order(_top_bits(_hash(blocks), hb), hb)
    alone_sorted = np.ones(g + 1, dtype=bool)
    if g > 1:
        same = skey[1:] == skey[:-1]
        alone_sorted[1:-1] &= ~same
        alone_sorted[:-2] &= ~same
    crowded = np.empty(g, dtype=bool)
    crowded[order] = ~alone_sorted[:g]
    return np.flatnonzero(rim | crowded)


#: Up to this many candidate cells, their neighbour pairs are found by
#: comparing every pair (the same pairs, each once, as the offset lookups).
_FEW_CELLS = 48


def _neighbour_pairs(cand_bins: np.ndarray):
    """Pairs (i, j) of candidate rows whose bins are neighbours, and along
    how many axes their bins differ; or None.

    None if two candidates' 64-bit hashes collide (never seen; the caller
    then falls back to the reference).
    """
    k, d = cand_bins.shape
    if k <= _FEW_CELLS:  # every pair compared: cheaper than 13 lookups
        gap = np.abs(cand_bins[:, None, :] - cand_bins[None, :, :]).max(axis=2)
        i, j = np.nonzero(np.triu(gap <= 1, 1))
        differ = (cand_bins[i] != cand_bins[j]).sum(axis=1)
        return i.astype(INDEX, copy=False), j.astype(INDEX, copy=False), differ
    h = _hash(np.ascontiguousarray(cand_bins))
    order = np.argsort(h)
    sh = h[order]
    if k > 1 and (sh[1:] == sh[:-1]).any():
        return None
    offsets = _FORWARD if d == 3 else np.unique(_FORWARD[:, :d], axis=0)
    offsets = offsets[(offsets != 0).any(axis=1)]
    # The hash is linear (wrapping): the hash of bins + offset is the hash of
    # the bins plus the hash of the offset, so the targets' hashes are the
    # sorted hashes shifted (still sorted but for one wrap). They are looked
    # up in buckets by their top bits (about two buckets per cell, ``start``
    # the first sorted cell of each), a few gathers in nearly sorted order
    # rather than a binary search; the bins are compared on hits only.
    top = np.uint64(64 - (bits_for(k) + 1))
    slots = (sh >> top).astype(INDEX)
    fill = np.bincount(slots, minlength=1 << (bits_for(k) + 1))
    start = np.cumsum(fill) - fill
    columns = [np.ascontiguousarray(cand_bins[:, a]) for a in range(d)]
    rows: list[np.ndarray] = []
    cols: list[np.ndarray] = []
    axes: list[np.ndarray] = []
    target = np.empty_like(sh)
    for off, step in zip(offsets, _hash(offsets)):
        np.add(sh, step, out=target)  # wraps like the hash
        np.right_shift(target, top, out=slots, casting="unsafe")
        left = fill[slots]
        item = np.flatnonzero(left)  # sorted cells whose bucket is occupied
        pos, left, want = start[slots[item]], left[item], target[item]
        while item.size:
            hit = sh[pos] == want
            if hit.any():
                a, b = order[item[hit]], order[pos[hit]]
                ok = columns[0][b] == columns[0][a] + off[0]
                for c, o in zip(columns[1:], off[1:]):
                    ok &= c[b] == c[a] + o
                rows.append(a[ok])
                cols.append(b[ok])
                axes.append(np.full(rows[-1].size, np.count_nonzero(off)))
            more = np.flatnonzero((left > 1) & ~hit)  # probe the next slot
            item, want = item[more], want[more]
            pos, left = pos[more] + 1, left[more] - 1
    if not rows:
        return np.zeros(0, INDEX), np.zeros(0, INDEX), np.zeros(0, INDEX)
    return np.concatenate(rows), np.concatenate(cols), np.concatenate(axes)


_PAIR_BLOCK = 1 << 20  # point pairs compared at once

_TREE_WORK = 1 << 12  # above this many point pairs, a k-d tree per cell pair


def _welded_cells(points, by_cell, a, b, axes, h):
    """The components of the neighbouring cells ``a[i]``, ``b[i]`` (bins
    differing along ``axes[i]`` axes) that hold a point each within ``h`` of
    the other in every coordinate: ``(cells, label)``, the cells concerned
    (ascending) and a component number for each.

    Neighbouring bins alone do not decide it: their points can be up to
    ``2h`` apart, and uniting such bins would chain points that are never
    within ``h`` of each other.  Per axis, the least distance between the
    two cells' points is the gap between their coordinate ranges; where the
    bins differ along one axis only, or both cells hold one point, that test
    is exact (along an axis where the bins agree every pair is within ``h``).
    The rest (diagonal neighbours with several points in a cell) compare
    their point pairs, unless the sure links already join them.
    """
    order, cell_sorted = by_cell
    involved = np.zeros(int(cell_sorted[-1]) + 1, dtype=bool)
    involved[a] = True
    involved[b] = True
    keep = involved[cell_sorted]
    rows, cells = order[keep], cell_sorted[keep]  # grouped by cell
    start = np.flatnonzero(run_starts(cells))
    count = np.diff(np.append(start, rows.size))
    slot = np.empty(involved.size, dtype=INDEX)
    slot[cells[start]] = np.arange(start.size, dtype=INDEX)
    sa, sb = slot[a], slot[b]
    ok = np.ones(a.size, dtype=bool)
    columns = []
    for axis in range(points.shape[1]):  # column by column: 1-D gathers
        c = np.take(points[:, axis], rows)
        columns.append(c)
        lo = np.minimum.reduceat(c, start)
        hi = np.maximum.reduceat(c, start)
        ok &= np.maximum(lo[sa] - hi[sb], lo[sb] - hi[sa]) <= h
    unsure = np.flatnonzero(ok & (axes > 1) & ((count[sa] > 1) | (count[sb] > 1)))
    sure = ok
    if unsure.size:
        sure = ok.copy()
        sure[unsure] = False
    _, comp = linked_components(sa[sure], sb[sure], start.size)
    # Unsure links between cells the sure links already join need no point
    # pairs (in a dense cloud that is nearly all of them).
    rest = unsure[comp[sa[unsure]] != comp[sb[unsure]]]
    if rest.size:
        pts = np.column_stack(columns)
        rest = rest[_any_pair_within(pts, start, count, sa[rest], sb[rest], h)]
    if rest.size:  # join the components these links bridge
        _, join = linked_components(comp[sa[rest]], comp[sb[rest]], int(comp.max()) + 1)
        comp = join[comp]
    return cells[start], comp


def _any_pair_within(pts, start, count, sa, sb, h):
    """For each pair of cells (slots ``sa``, ``sb``): some point of one within
    ``h`` of some point of the other in every coordinate."""
    out = np.zeros(sa.size, dtype=bool)
    na, nb = count[sa], count[sb]
    work = na * nb
    big = work > _TREE_WORK
    if big.any():
        from scipy.spatial import cKDTree

        reach = np.nextafter(h, np.inf)
    for i in np.flatnonzero(big):  # a crowded pair of cells: nearest neighbours
        pa = pts[start[sa[i]] : start[sa[i]] + na[i]]
        pb = pts[start[sb[i]] : start[sb[i]] + nb[i]]
        near, _ = cKDTree(pa).query(pb, k=1, p=np.inf, distance_upper_bound=reach)
        out[i] = bool((near <= h).any())
    small = np.flatnonzero(~big)
    ends = np.cumsum(work[small])
    lo = 0
    while lo < small.size:  # every point pair, in blocks of bounded size
        base = ends[lo - 1] if lo else 0
        hi = max(lo + 1, int(np.searchsorted(ends, base + _PAIR_BLOCK, "right")))
        idx = small[lo:hi]
        w = work[idx]
        pair = np.repeat(np.arange(idx.size), w)
        k = np.arange(int(w.sum()), dtype=INDEX) - np.repeat(np.cumsum(w) - w, w)
        ia = start[sa[idx]][pair] + k // nb[idx][pair]
        ib = start[sb[idx]][pair] + k % nb[idx][pair]
        near = (np.abs(pts[ia] - pts[ib]) <= h).all(axis=1)
        out[idx] = np.bincount(pair[near], minlength=idx.size) > 0
        lo = hi
    return out


def _column_range(points: np.ndarray, block: int = 1024):
    """Per-column minimum and maximum of an (n, d) array.

    ``points.min(axis=0)`` runs an inner loop of length d per row (a
    millisecond for 30,000 points); viewing whole blocks of rows as one long
    row lets NumPy vectorize instead, and the rest goes column by column.
    """
    n, d = points.shape
    m = (n // block) * block if points.flags.c_contiguous else 0
    if m < n:
        rest = points[m:]
        lo = np.array([rest[:, a].min() for a in range(d)])
        hi = np.array([rest[:, a].max() for a in range(d)])
    if m == 0:
        return lo, hi
    wide = points[:m].reshape(-1, block * d)
    wlo = wide.min(axis=0).reshape(block, d).min(axis=0)
    whi = wide.max(axis=0).reshape(block, d).max(axis=0)
    if m == n:
        return wlo, whi
    return np.minimum(lo, wlo), np.maximum(hi, whi)


def check_span(points: np.ndarray, precision: int):
    """(minimum corner, maximum corner, h, lattice anchor).

    ValueError if the bins would overflow int64.
    """
    h = weld_radius(precision)
    lo, hi = _column_range(points)
    # a span near the top of float64 overflows on the way: inf compares as
    # too wide, without NumPy's warning
    with np.errstate(over="ignore", invalid="ignore"):
        anchor = lattice_anchor(lo, h)
        too_wide = bool(((hi - anchor) / h >= 2.0**62).any())
        span = float((hi - lo).max()) if len(lo) else 0.0
    if too_wide:
        what = f"spanning {span:g}" if np.isfinite(span) else "spanning beyond 1.8e308"
        raise ValueError(
            f"precision={precision} is too fine for coordinates {what}: the bins "
            "would overflow 64-bit integers; use a smaller precision"
        )
    big = float(max(np.abs(lo).max(), np.abs(hi).max())) if len(lo) else 0.0
    if precision > 0 and big > np.finfo(np.float64).max / 10.0**precision:
        # the rounding keys (coordinates in units of the last place,
        # _weld_order.scaled_rint) would overflow: float64 holds no such
        # place there anyway (its spacing at 1e308 is about 2e292)
        raise ValueError(
            f"precision={precision} is too fine for coordinates of magnitude "
            f"{big:g}: their last place (1e-{precision}) is far below what float64 "
            "holds there; use a smaller (or negative) precision"
        )
    return lo, hi, h, anchor


POINT_CHUNK = 1 << 15


def crowded_points(points: np.ndarray, lo: np.ndarray, h: float) -> np.ndarray:
    """Ascending indices of the points that are not alone (step 2, on points).

    A point alone in its block and off the block's rim has no other point
    within 1024 bins: it is a welded vertex of its own. The per-point
    arithmetic runs in cache-sized chunks into one packed key per point
    (block hash above, row index below), then one sort.
    """
    n, d = points.shape
    ib = bits_for(n)
    one = np.uint64(1)
    key = np.empty(n, dtype=INDEX)
    rim = np.empty(n, dtype=bool)
    clear = ~np.uint64((1 << ib) - 1)
    # One contiguous row per axis (the points' block transposed once), so
    # that the arithmetic below runs on contiguous vectors.
    buf = np.empty((d, min(n, POINT_CHUNK)), dtype=points.dtype)
    lo_col = lo[:, None]
    for s in range(0, n, POINT_CHUNK):
        e = min(n, s + POINT_CHUNK)
        t = np.subtract(points[s:e].T, lo_col, out=buf[:, : e - s])
        t /= h
        b = t.astype(INDEX)  # t >= 0, so truncation is floor
        # On the rim: low bits 0 or 1023, i.e. (low + 1) mod 1024 below 2.
        low = b + 1
        low &= _BLOCK_MASK - 1
        r = low[0] == 0
        for a in range(1, d):
            r |= low[a] == 0
        rim[s:e] = r
        b >>= _BLOCK_BITS
        u = b.view(np.uint64)  # the hash of _hash, on rows
        k = u[0] * _MIX[0]
        for a in range(1, d):
            u[a] *= _MIX[a]
            k += u[a]
        k >>= one  # top 63 bits, then clear the index bits and put the index
        k &= clear
        k = k.view(INDEX)
        k |= np.arange(s, e, dtype=INDEX)
        key[s:e] = k
    order, key = sort_packed(key, ib)
    same = np.flatnonzero(key[1:] == key[:-1])
    rim[order[same]] = True
    rim[order[same + 1]] = True
    return np.flatnonzero(rim)


#: Points looked at to tell a soup (``soup_kind``): enough to see an STL
#: file's copies, few enough to cost little at ten thousand points.
SOUP_HEAD = 4096


def soup_kind(points: np.ndarray, lo: np.ndarray, h: float) -> tuple[bool, bool]:
    """``(soup, exact)``: whether a quarter or more of the first points
    repeat an earlier bin, and whether most of those repeats are exact copies.

    A speed choice only (every path gives the same answer): an STL file or a
    pyvista.Cylinder lists every corner of every triangle, so its first few
    thousand points are already full of copies, bit for bit (``exact``:
    weld the distinct points, :func:`exact_copies`); copies moved by a
    rounding error share their bin without being equal (group the points
    into cells straight away).
    """
    head = points[:SOUP_HEAD]
    if head.shape[0] < 64:
        return False, False
    b = ((head - lo) / h).astype(INDEX)
    ib = bits_for(head.shape[0])
    k = _top_bits(_hash(b), 63 - ib) << ib
    k |= np.arange(head.shape[0], dtype=INDEX)
    order, k = sort_packed(k, ib)  # a collision only miscounts: a speed choice
    same = np.flatnonzero(k[1:] == k[:-1])
    if same.size * 4 < head.shape[0]:
        return False, False
    a, c = order[same], order[same + 1]
    equal = head[a, 0] == head[c, 0]  # column by column: (k, 3).all(axis=1)
    for axis in range(1, head.shape[1]):  # is slow in NumPy
        equal &= head[a, axis] == head[c, axis]
    return True, bool(np.count_nonzero(equal) * 2 >= same.size)


def first_of_rest(points, rest, lo, h) -> np.ndarray | None:
    """For the points ``rest``, the lowest input index of their welded vertex
    (None on a hash collision, see :func:`first_of_bins`)."""
    sel = points if rest.size == points.shape[0] else np.take(points, rest, axis=0)
    bins = sel - lo
    bins /= h
    bins = bins.astype(INDEX)  # non-negative, so truncation is floor
    return first_of_bins(sel, bins, rest, h)


def first_of_bins(sel, bins, rest, h) -> np.ndarray | None:
    """:func:`first_of_rest` of the points ``sel`` (rows ``rest`` of the
    input) in their ``bins`` ((k, d) int64); None on a hash collision."""
    g, head, by_cell = _cells(bins)
    cell_bins = np.take(bins, head, axis=0)
    comp = np.arange(g, dtype=INDEX)
    cand = _candidates(cell_bins)
    if cand.size > 1:
        pairs = _neighbour_pairs(cell_bins[cand])
        if pairs is None:  # pragma: no cover - a 64-bit hash collision
            return None
        r, c, axes = pairs
        if r.size:
            cells, lab = _welded_cells(sel, by_cell, cand[r], cand[c], axes, h)
            # Each cell joins its component's lowest-numbered cell.
            low = np.full(int(lab.max()) + 1, g, dtype=INDEX)
            np.minimum.at(low, lab, cells)
            comp[cells] = low[lab]
    # Lowest input index per group: a cell's first point is its lowest.
    low = np.full(g, np.iinfo(INDEX).max, dtype=INDEX)
    np.minimum.at(low, comp, np.take(rest, head))
    order, cell_sorted = by_cell
    first = np.empty(rest.size, dtype=INDEX)
    first[order] = np.take(low, np.take(comp, cell_sorted))
    return first


def exact_copies(points: np.ndarray):
    """(distinct, inv): the points that repeat no earlier point exactly.

    ``distinct`` (ascending input indices) keeps the first of every set of
    bit-identical points, ``points[distinct[inv]] == points``. One packed
    sort of a hash of the coordinates' bits; a hash collision is caught by
    comparing the coordinates and only leaves a copy among the distinct
    points (harmless: welding merges it). Since copies share a bin, welding
    the distinct points and mapping back through ``inv`` is the weld of all,
    with the same first points (each copy maps to an earlier one).
    """
    n, d = points.shape
    ib = bits_for(n)
    shift = np.uint64(64 - (63 - ib))
    key = np.empty(n, dtype=INDEX)
    for s in range(0, n, POINT_CHUNK):
        e = min(n, s + POINT_CHUNK)
        u = points[s:e].view(np.uint64)
        k = u[:, 0] * _MIX[0]
        for a in range(1, d):
            k += u[:, a] * _MIX[a]
        k ^= k >> np.uint64(29)
        k *= _MIX[1]
        k >>= shift
        k = k.view(INDEX)
        k <<= ib
        k |= np.arange(s, e, dtype=INDEX)
        key[s:e] = k
    order, key = sort_packed(key, ib)
    start = run_starts(key)
    del key
    heads = order[start]
    rep = np.empty(n, dtype=INDEX)
    rep[order] = np.take(heads, np.cumsum(start, dtype=INDEX) - 1)
    del order, start, heads
    for s in range(0, n, POINT_CHUNK):
        e = min(n, s + POINT_CHUNK)
        r = rep[s:e]
        differ = np.take(points, r, axis=0) != points[s:e]
        if differ.any():  # a hash collision: keep those points as distinct
            bad = differ.any(axis=1)
            r[bad] = np.arange(s, e, dtype=INDEX)[bad]
    _, distinct, compact = group_heads(rep)
    return distinct, np.take(compact, rep)


def group_heads(rep: np.ndarray):
    """The groups of a representative map (``rep[i]`` the first point of
    point ``i``'s group): ``(is_first, first, compact)``, whether each point
    heads its group, the heads in ascending order, and the number among the
    heads of each head (``compact[rep]``: each point's group)."""
    is_first = rep == np.arange(rep.shape[0], dtype=INDEX)
    return is_first, np.flatnonzero(is_first), np.cumsum(is_first, dtype=INDEX) - 1
