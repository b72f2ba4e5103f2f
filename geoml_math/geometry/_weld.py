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
other (``_within_reach``): points in neighbouring bins can be nearly ``2h``
apart, and uniting every occupied neighbour would chain points 0.51 units
apart into one vertex however far the chain runs.  So the welded vertices
are exactly the connected components of "within ``h`` in every coordinate",
which keeps both promises; and since no two welded vertices are then within
``h`` of each other, welding again changes nothing.  Up to rounding: the bins
are computed in float64 up to ``2**31`` bins from the anchor, so a pair whose
distance is within about ``3e-7 h`` of exactly ``h`` may fall either way
(the reference, comparing coordinates directly, may decide it otherwise).
``_weld_groups_reference`` computes those components plainly (a k-d tree);
``weld_groups`` gives the same answer with a few packed-key sorts (see the
comment above it).
"""

from __future__ import annotations

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from geoml_math._numeric import DEFAULT_PRECISION, INDEX, MAX_PRECISION, weld_radius
from geoml_math._validation import as_int, as_mesh

__all__ = ["weld", "weld_groups"]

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


def check_precision(precision) -> int:
    precision = as_int(precision, "precision")
    if abs(precision) > MAX_PRECISION:
        raise ValueError(
            f"precision must be from {-MAX_PRECISION} to {MAX_PRECISION} decimal "
            f"places, got {precision}"
        )
    return precision


def _anchor(lo: np.ndarray, h: float) -> np.ndarray:
    """Where the lattice starts: a multiple of ``2**30 h`` below the minimum.

    Not the minimum itself: welding can remove the minimum point (it joins a
    group whose first point lies elsewhere), and a lattice that moved with it
    would bin the welded points differently, so welding twice could merge
    more than welding once. Anchored on a coarse fixed grid, the bins of the
    points that remain do not change, and weld is idempotent.
    """
    coarse = h * 2.0**30
    return (np.floor(lo / coarse) - 1.0) * coarse


def _weld_groups_reference(points: np.ndarray, precision: int = DEFAULT_PRECISION):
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
    h = _check_span(points, precision)[2]
    from scipy.spatial import cKDTree

    pairs = cKDTree(points).query_pairs(h, p=np.inf, output_type="ndarray")
    graph = coo_matrix(
        (np.ones(len(pairs), dtype=np.int8), (pairs[:, 0], pairs[:, 1])), shape=(n, n)
    )
    _, comp_of_point = connected_components(graph, directed=False)
    comp_of_point = comp_of_point.astype(INDEX)

    # First input point of each component.
    n_comp = int(comp_of_point.max()) + 1
    first = np.zeros(n_comp, dtype=INDEX)
    first[comp_of_point[::-1]] = np.arange(n - 1, -1, -1, dtype=INDEX)

    # Output order: lexicographic (x, then y, then z) by the rounded value of
    # each group's first point, ties by that point's input position.
    rounded = np.round(points[first], precision)
    order = np.lexsort((first,) + tuple(rounded[:, a] for a in range(d - 1, -1, -1)))
    rank = np.empty(n_comp, dtype=INDEX)
    rank[order] = np.arange(n_comp, dtype=INDEX)
    return rank[comp_of_point], first[order]


# ---------------------------------------------------------------------------
# Fast path.  The same rule as the reference (points within h in every
# coordinate weld, transitively), on a lattice of bins of side h, organised
# around NumPy's
# vectorized ``np.sort`` of int64 keys carrying the row index in their low
# bits: a stable argsort at the price of a sort, several times cheaper than
# ``np.argsort``.
#
# 1. Points -> bins.  One packed sort by a hash of the bin groups the points
#    into occupied bins ("cells"); adjacent equal hashes whose bins differ
#    (a collision) are split exactly.
# 2. Most cells have no occupied neighbour.  A cell whose coarse block
#    (1024 bins a side) holds no other cell, and which is not on the block's
#    rim, has all 26 neighbours inside that empty block: it is a vertex of its
#    own.  One packed sort of the cells by a hash of their block finds them
#    (a collision only makes more candidates, never fewer).
# 3. The remaining candidates (block rims, crowded blocks) look up their 13
#    forward neighbours among themselves only: a neighbour of a candidate is a
#    candidate, since a lone interior cell's neighbours all lie in its block.
# 4. Groups are numbered as the reference does: lexicographically by the
#    rounded value of their first point, ties by that point, with stable
#    least-significant-key-first packed sorts.
# ---------------------------------------------------------------------------

_MIX = np.array(
    [0x9E3779B97F4A7C15, 0xC2B2AE3D27D4EB4F, 0x165667B19E3779F9], dtype=np.uint64
)
_BLOCK_BITS = 10
_BLOCK_MASK = (1 << _BLOCK_BITS) - 1


def _hash(bins: np.ndarray) -> np.ndarray:
    """Multiply-add hash of integer rows (n, d) as uint64; wraps by design.

    Only the top bits are used (they mix every input bit). Collisions cost
    time, never correctness: every use checks the bins themselves.
    """
    u = bins.view(np.uint64)
    h = u[:, 0] * _MIX[0]
    for a in range(1, bins.shape[1]):
        h += u[:, a] * _MIX[a]
    return h


def _bits(n: int) -> int:
    return max(1, int(n - 1).bit_length())


def packed_order(key: np.ndarray, key_bits: int):
    """Stable argsort of non-negative int64 keys below ``2**key_bits``.

    Returns ``(order, sorted_keys)``.
    """
    n = key.shape[0]
    ib = _bits(n)
    if key_bits + ib <= 63:
        s = (key << ib) | np.arange(n, dtype=INDEX)
        s.sort()
        order = s & ((1 << ib) - 1)
        s >>= ib
        return order, s
    order = np.argsort(key, kind="stable")
    return order, key[order]


def _top_bits(h: np.ndarray, bits: int) -> np.ndarray:
    """The top ``bits`` bits of uint64 hashes as non-negative int64."""
    return (h >> np.uint64(64 - bits)).astype(INDEX)


def _run_starts(sorted_keys: np.ndarray) -> np.ndarray:
    start = np.empty(sorted_keys.shape[0], dtype=bool)
    if start.size:
        start[0] = True
        np.not_equal(sorted_keys[1:], sorted_keys[:-1], out=start[1:])
    return start


def _cells(bins: np.ndarray):
    """(cell of each point, number of cells): points sharing a bin."""
    n = bins.shape[0]
    hb = 63 - _bits(n)
    order, skey = packed_order(_top_bits(_hash(bins), hb), hb)
    start = _run_starts(skey)
    sbins = np.take(bins, order, axis=0)
    differ = sbins[1:, 0] != sbins[:-1, 0]
    for a in range(1, bins.shape[1]):
        differ |= sbins[1:, a] != sbins[:-1, a]
    mixed = differ
    mixed &= ~start[1:]
    if mixed.any():
        # Hash collision: split the runs concerned by their exact bins.
        run = np.cumsum(start) - 1
        bad_run = np.zeros(int(run[-1]) + 1, dtype=bool)
        bad_run[run[1:][mixed]] = True
        pos = np.flatnonzero(bad_run[run])
        sub = np.lexsort(tuple(sbins[pos].T[::-1]) + (run[pos],))
        pos = pos[sub]
        fresh = np.ones(pos.size, dtype=bool)
        fresh[1:] = (run[pos][1:] != run[pos][:-1]) | (
            sbins[pos][1:] != sbins[pos][:-1]
        ).any(axis=1)
        # Reorder the sorted sequence so that each exact cell is contiguous.
        keep = np.ones(n, dtype=bool)
        keep[pos] = False
        new_order = np.concatenate([order[keep], order[pos]])
        new_start = np.concatenate([start[keep], fresh])
        # A kept position whose run lost its head now starts itself.
        kept_pos = np.flatnonzero(keep)
        head = np.ones(kept_pos.size, dtype=bool)
        head[1:] = run[kept_pos][1:] != run[kept_pos][:-1]
        new_start[: kept_pos.size] = head
        order, start = new_order, new_start
    cell_sorted = np.cumsum(start, dtype=INDEX) - 1
    cell = np.empty(n, dtype=INDEX)
    cell[order] = cell_sorted
    return cell, int(cell_sorted[-1]) + 1, order[start]


def _candidates(cell_bins: np.ndarray) -> np.ndarray:
    """Cells that may have an occupied neighbour (a superset; see step 2)."""
    g = cell_bins.shape[0]
    low = cell_bins & _BLOCK_MASK
    rim = ((low == 0) | (low == _BLOCK_MASK)).any(axis=1)
    hb = 63 - _bits(g)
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


def _neighbour_pairs(cand_bins: np.ndarray):
    """Pairs (i, j) of candidate rows whose bins are neighbours, or None.

    None if two candidates' 64-bit hashes collide (never seen; the caller
    then falls back to the reference).
    """
    k, d = cand_bins.shape
    h = _hash(np.ascontiguousarray(cand_bins)).view(INDEX)
    order = np.argsort(h)
    sh = h[order]
    if k > 1 and (sh[1:] == sh[:-1]).any():
        return None
    offsets = _FORWARD if d == 3 else np.unique(_FORWARD[:, :d], axis=0)
    offsets = offsets[(offsets != 0).any(axis=1)]
    rows, cols = [], []
    for off in offsets:
        target = cand_bins + off
        th = _hash(target).view(INDEX)
        pos = np.minimum(np.searchsorted(sh, th), k - 1)
        hit = order[pos]
        ok = (sh[pos] == th) & (cand_bins[hit] == target).all(axis=1)
        if ok.any():
            rows.append(np.flatnonzero(ok))
            cols.append(hit[ok])
    if not rows:
        return np.zeros(0, INDEX), np.zeros(0, INDEX)
    return np.concatenate(rows), np.concatenate(cols)


_PAIR_BLOCK = 1 << 20  # point pairs compared at once
_TREE_WORK = 1 << 12  # above this many point pairs, a k-d tree per cell pair


def _within_reach(points, cell, a, b, cell_bins, h):
    """Which neighbouring cells ``a[i]``, ``b[i]`` hold a point each within
    ``h`` of the other in every coordinate: the pairs that weld.

    Neighbouring bins alone do not decide it: their points can be up to
    ``2h`` apart, and uniting such bins would chain points that are never
    within ``h`` of each other.  Per axis, the least distance between the
    two cells' points is the gap between their coordinate ranges; where the
    bins differ along one axis only, or both cells hold one point, that test
    is exact (along an axis where the bins agree every pair is within ``h``).
    The rest (diagonal neighbours with several points in a cell) compare
    their point pairs.
    """
    g = cell_bins.shape[0]
    involved = np.zeros(g, dtype=bool)
    involved[a] = True
    involved[b] = True
    rows = np.flatnonzero(involved[cell])
    rows = rows[np.argsort(cell[rows], kind="stable")]
    pts = np.take(points, rows, axis=0)
    start = np.flatnonzero(_run_starts(cell[rows]))
    count = np.diff(np.append(start, rows.size))
    slot = np.empty(g, dtype=INDEX)
    slot[cell[rows][start]] = np.arange(start.size, dtype=INDEX)
    lo = np.minimum.reduceat(pts, start, axis=0)
    hi = np.maximum.reduceat(pts, start, axis=0)
    sa, sb = slot[a], slot[b]
    gap = np.maximum(lo[sa] - hi[sb], lo[sb] - hi[sa])
    ok = (gap <= h).all(axis=1)
    axes = (cell_bins[a] != cell_bins[b]).sum(axis=1)
    unsure = np.flatnonzero(ok & (axes > 1) & ((count[sa] > 1) | (count[sb] > 1)))
    if unsure.size:
        # Cells the sure links already join need no point pairs (in a dense
        # cloud that is nearly all of them): leave those unsure links in.
        sure = ok.copy()
        sure[unsure] = False
        k = start.size
        graph = coo_matrix(
            (np.ones(int(sure.sum()), dtype=np.int8), (sa[sure], sb[sure])),
            shape=(k, k),
        )
        _, comp = connected_components(graph, directed=False)
        rest = unsure[comp[sa[unsure]] != comp[sb[unsure]]]
        if rest.size:
            ok[rest] = _any_pair_within(pts, start, count, sa[rest], sb[rest], h)
    return ok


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

    ``points.min(axis=0)`` runs an inner loop of length d per row; viewing
    whole blocks of rows as one long row lets NumPy vectorize instead.
    """
    n, d = points.shape
    m = (n // block) * block
    if m == 0 or not points.flags.c_contiguous:
        return points.min(axis=0), points.max(axis=0)
    wide = points[:m].reshape(-1, block * d)
    lo = wide.min(axis=0).reshape(block, d).min(axis=0)
    hi = wide.max(axis=0).reshape(block, d).max(axis=0)
    if m < n:
        lo = np.minimum(lo, points[m:].min(axis=0))
        hi = np.maximum(hi, points[m:].max(axis=0))
    return lo, hi


def _check_span(points: np.ndarray, precision: int):
    """(minimum corner, maximum corner, h, lattice anchor).

    ValueError if the bins would overflow int64.
    """
    h = weld_radius(precision)
    lo, hi = _column_range(points)
    anchor = _anchor(lo, h)
    if ((hi - anchor) / h >= 2.0**62).any():
        raise ValueError(
            f"precision={precision} is too fine for coordinates spanning "
            f"{(hi - lo).max():g}: the bins would overflow 64-bit integers; use "
            "a smaller precision"
        )
    return lo, hi, h, anchor


_CHUNK = 1 << 15


def _crowded_points(points: np.ndarray, lo: np.ndarray, h: float) -> np.ndarray:
    """Ascending indices of the points that are not alone (step 2, on points).

    A point alone in its block and off the block's rim has no other point
    within 1024 bins: it is a welded vertex of its own. The per-point
    arithmetic runs in cache-sized chunks into one packed key per point
    (block hash above, row index below), then one sort.
    """
    n, d = points.shape
    ib = _bits(n)
    one = np.uint64(1)
    key = np.empty(n, dtype=INDEX)
    rim = np.empty(n, dtype=bool)
    clear = ~np.uint64((1 << ib) - 1)
    # One contiguous row per axis (the points' block transposed once), so
    # that the arithmetic below runs on contiguous vectors.
    buf = np.empty((d, min(n, _CHUNK)), dtype=points.dtype)
    lo_col = lo[:, None]
    for s in range(0, n, _CHUNK):
        e = min(n, s + _CHUNK)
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
    key.sort()
    order = key & ((1 << ib) - 1)
    key >>= ib
    same = np.flatnonzero(key[1:] == key[:-1])
    rim[order[same]] = True
    rim[order[same + 1]] = True
    return np.flatnonzero(rim)


def _looks_like_a_soup(points: np.ndarray, lo: np.ndarray, h: float) -> bool:
    """Whether a quarter or more of the first points repeat an earlier bin.

    A speed choice only (both paths give the same answer): an STL file or a
    pyvista.Cylinder lists every corner of every triangle, so its first few
    thousand points are already full of copies.
    """
    head = points[:_CHUNK]
    if head.shape[0] < 64:
        return False
    b = ((head - lo) / h).astype(INDEX)
    k = np.sort(_hash(b))
    return bool(np.count_nonzero(k[1:] == k[:-1]) * 4 >= head.shape[0])


def _first_of_rest(points, rest, lo, h) -> np.ndarray:
    """For the points ``rest``, the lowest input index of their welded vertex."""
    sel = points if rest.size == points.shape[0] else np.take(points, rest, axis=0)
    bins = sel - lo
    bins /= h
    bins = bins.astype(INDEX)  # non-negative, so truncation is floor
    cell, g, head = _cells(bins)
    cell_bins = np.take(bins, head, axis=0)
    comp = np.arange(g, dtype=INDEX)
    cand = _candidates(cell_bins)
    if cand.size > 1:
        pairs = _neighbour_pairs(cell_bins[cand])
        if pairs is None:  # pragma: no cover - a 64-bit hash collision
            return None
        r, c = pairs
        if r.size:
            reach = _within_reach(sel, cell, cand[r], cand[c], cell_bins, h)
            r, c = r[reach], c[reach]
        if r.size:
            k = cand.size
            graph = coo_matrix((np.ones(r.size, dtype=np.int8), (r, c)), shape=(k, k))
            _, lab = connected_components(graph, directed=False)
            # Each candidate joins its component's lowest-numbered cell.
            low = np.full(int(lab.max()) + 1, g, dtype=INDEX)
            np.minimum.at(low, lab, cand)
            comp[cand] = low[lab]
    grp = comp[cell]
    # Lowest input index per group: the last write of a reversed scatter wins.
    first = np.empty(g, dtype=INDEX)
    first[grp[::-1]] = rest[::-1]
    return first[grp]


def _exact_copies(points: np.ndarray):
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
    ib = _bits(n)
    shift = np.uint64(64 - (63 - ib))
    key = np.empty(n, dtype=INDEX)
    for s in range(0, n, _CHUNK):
        e = min(n, s + _CHUNK)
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
    key.sort()
    order = key & ((1 << ib) - 1)
    key >>= ib
    start = _run_starts(key)
    del key
    heads = order[start]
    rep = np.empty(n, dtype=INDEX)
    rep[order] = np.take(heads, np.cumsum(start, dtype=INDEX) - 1)
    del order, start, heads
    for s in range(0, n, _CHUNK):
        e = min(n, s + _CHUNK)
        r = rep[s:e]
        differ = np.take(points, r, axis=0) != points[s:e]
        if differ.any():  # a hash collision: keep those points as distinct
            bad = differ.any(axis=1)
            r[bad] = np.arange(s, e, dtype=INDEX)[bad]
    is_head = rep == np.arange(n, dtype=INDEX)
    distinct = np.flatnonzero(is_head)
    compact = np.cumsum(is_head, dtype=INDEX) - 1
    return distinct, np.take(compact, rep)


def representatives(points: np.ndarray, precision: int):
    """(rep or None for the identity, lo, hi); see weld_representatives."""
    n = points.shape[0]
    lo, hi, h, anchor = _check_span(points, precision)
    if n < 2:
        return None, lo, hi
    soup = _looks_like_a_soup(points, anchor, h)
    if soup:
        # Most points have exact copies (an STL file): weld the distinct ones.
        distinct, inv = _exact_copies(np.ascontiguousarray(points))
        if distinct.size < n:
            sub = np.take(points, distinct, axis=0)
            soup = sub.shape[0] > 1 and _looks_like_a_soup(sub, anchor, h)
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
        rest = _crowded_points(points, anchor, h)
    if rest.size == 0:
        return None
    rep_rest = _first_of_rest(points, rest, anchor, h)
    if rep_rest is None:  # pragma: no cover - a 64-bit hash collision
        group, first = _weld_groups_reference(points, precision)
        return first[group]
    if (rep_rest == rest).all():
        return None
    rep = np.arange(n, dtype=INDEX)
    rep[rest] = rep_rest
    return rep


def weld_representatives(points: np.ndarray, precision: int = DEFAULT_PRECISION):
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


def _scaled(x: np.ndarray, precision: int) -> np.ndarray:
    """``rint`` of the coordinates in units of the last place (as np.round)."""
    if precision >= 0:
        return np.rint(x * 10.0**precision)
    return np.rint(x / 10.0 ** (-precision))


def _dense_rank(values: np.ndarray) -> np.ndarray:
    """Dense rank (0 for the smallest) of non-negative int64 values."""
    order, sv = packed_order(values, _bits(int(values.max()) + 1))
    rank = np.empty(values.shape[0], dtype=INDEX)
    rank[order] = np.cumsum(_run_starts(sv), dtype=INDEX) - 1
    return rank


def _refine(order: np.ndarray, skey: np.ndarray, values):
    """Break ties of a stable order by one more key, stably, in place.

    ``order`` lists items by ``skey`` (its sorted keys, non-negative int64);
    ``values(items)`` gives the next key of those items. Only the tied runs
    are touched: each is reordered by the dense rank of the new key, with one
    packed sort of (run, rank). Returns the refined sorted keys of the tied
    positions and those positions, or None when nothing was tied.
    """
    tie = np.flatnonzero(skey[1:] == skey[:-1])
    if tie.size == 0:
        return None
    in_tie = np.zeros(skey.shape[0], dtype=bool)
    in_tie[tie] = True
    in_tie[tie + 1] = True
    pos = np.flatnonzero(in_tie)
    sub = order[pos]
    run = np.cumsum(_run_starts(skey[pos]), dtype=INDEX) - 1
    rank = _dense_rank(values(sub))
    rb = _bits(int(rank.max()) + 1)
    perm, k2 = packed_order((run << rb) | rank, _bits(int(run[-1]) + 1) + rb)
    order[pos] = sub[perm]
    return pos, k2


def _x_keys(points, first, qlo0, ib, precision):
    """Packed (rounded x - its minimum, item) keys, sorted: one np.sort."""
    ng = points.shape[0] if first is None else first.shape[0]
    key = np.empty(ng, dtype=INDEX)
    for s in range(0, ng, _CHUNK):
        e = min(ng, s + _CHUNK)
        x = points[s:e, 0] if first is None else np.take(points[:, 0], first[s:e])
        k = _scaled(x, precision)
        k -= qlo0
        k = k.astype(INDEX)
        k <<= ib
        k |= np.arange(s, e, dtype=INDEX)
        key[s:e] = k
    key.sort()
    order = key & ((1 << ib) - 1)
    key >>= ib
    return order, key


def _break_ties(order, key, points, first, qlo, precision):
    """MSD: break ties in rounded x by y, then the remaining ties by z.

    Only tied runs are touched, so distinct x costs nothing more. ``order``
    (items sorted by x, stably) is refined in place and returned.
    """
    d = points.shape[1]
    positions = None  # the tied positions being refined (None: all)
    cur_order, cur_key = order, key
    for a in range(1, d):

        def values(items, a=a):
            rows = items if first is None else np.take(first, items)
            return (_scaled(np.take(points[:, a], rows), precision) - qlo[a]).astype(
                INDEX
            )

        refined = _refine(cur_order, cur_key, values)
        if refined is None:
            break
        if positions is not None:
            order[positions] = cur_order
        p, k2 = refined
        positions = p if positions is None else positions[p]
        cur_order, cur_key = order[positions], k2
    return order


def _rounding_fits(lo, hi, ng, precision):
    """(qlo, ib) when rounded keys pack with ``ng`` item numbers, else None."""
    qlo = _scaled(lo, precision)
    qhi = _scaled(hi, precision)
    if np.abs(np.concatenate([qlo, qhi])).max() >= 2.0**52:
        return None
    ib = _bits(ng)
    if _bits(int(qhi[0] - qlo[0]) + 1) + ib > 63:  # pragma: no cover
        return None
    return qlo, ib


def _rounded_order(points, first, lo, hi, precision):
    """Order of the groups (first points ``points[first]``, ascending) by the
    rounded value of their first point, lexicographically, ties by first.

    ``first`` None means every point is a group of its own.
    """
    d = points.shape[1]
    ng = points.shape[0] if first is None else first.shape[0]
    fits = _rounding_fits(lo, hi, ng, precision)
    if fits is None:
        sel = points if first is None else points[first]
        rounded = np.round(sel, precision)
        return np.lexsort(tuple(rounded[:, a] for a in range(d - 1, -1, -1)))
    qlo, ib = fits
    order, key = _x_keys(points, first, qlo[0], ib, precision)
    return _break_ties(order, key, points, first, qlo, precision)


def _weld_groups_one_sort(points, lo, hi, h, anchor, precision):
    """weld_groups for points that are mostly vertices of their own.

    The sort by rounded x that numbers the groups also finds most lone
    points: a point whose rounded x is two or more units from both of its
    neighbours in that order is at least one unit (two bins) from every
    other point in x, so nothing welds to it. Only the rest go through the
    block test and the exact path. None when the keys do not pack.
    """
    n = points.shape[0]
    fits = _rounding_fits(lo, hi, n, precision)
    if fits is None:
        return None
    qlo, ib = fits
    order, key = _x_keys(points, None, qlo[0], ib, precision)
    gap = key[1:] - key[:-1] >= 2
    near = np.zeros(n, dtype=bool)
    near[1:] |= ~gap
    near[:-1] |= ~gap
    cand = np.sort(order[near])
    rep_rest = None
    if cand.size > 1:
        sub = _crowded_points(np.take(points, cand, axis=0), anchor, h)
        rest = cand[sub]
        if rest.size:
            rep_rest = _first_of_rest(points, rest, anchor, h)
            if rep_rest is None:  # pragma: no cover - a 64-bit hash collision
                return _weld_groups_reference(points, precision)
            if (rep_rest == rest).all():
                rep_rest = None
    if rep_rest is None:  # every point a vertex of its own
        order = _break_ties(order, key, points, None, qlo, precision)
        group = np.empty(n, dtype=INDEX)
        group[order] = np.arange(n, dtype=INDEX)
        return group, order
    rep = np.arange(n, dtype=INDEX)
    rep[rest] = rep_rest
    is_first = rep == np.arange(n, dtype=INDEX)
    first = np.flatnonzero(is_first)
    compact = np.cumsum(is_first, dtype=INDEX) - 1
    keep = np.take(is_first, order)
    gorder = np.take(compact, order[keep])  # groups, stably by x
    gorder = _break_ties(gorder, key[keep], points, first, qlo, precision)
    ng = first.size
    rank = np.empty(ng, dtype=INDEX)
    rank[gorder] = np.arange(ng, dtype=INDEX)
    return np.take(rank, np.take(compact, rep)), np.take(first, gorder)


def weld_groups(points: np.ndarray, precision: int = DEFAULT_PRECISION):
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


def _weld_groups(points, precision, dedupe=True):
    """weld_groups; ``dedupe=False`` for points known to hold no exact copies."""
    n = points.shape[0]
    if n == 0:
        return np.zeros(0, dtype=INDEX), np.zeros(0, dtype=INDEX)
    lo, hi, h, anchor = _check_span(points, precision)
    soup = n > 1 and _looks_like_a_soup(points, anchor, h)
    if soup and dedupe:
        # Most points have exact copies (an STL file): weld the distinct ones.
        distinct, inv = _exact_copies(np.ascontiguousarray(points))
        if distinct.size < n:
            group, first = _weld_groups(
                np.take(points, distinct, axis=0), precision, dedupe=False
            )
            return np.take(group, inv), np.take(distinct, first)
    if n > 1 and points.shape[1] > 1 and not soup:
        out = _weld_groups_one_sort(points, lo, hi, h, anchor, precision)
        if out is not None:
            return out
    rep, lo, hi = representatives(points, precision)
    if rep is None:  # every point a vertex of its own
        order = _rounded_order(points, None, lo, hi, precision)
        group = np.empty(n, dtype=INDEX)
        group[order] = np.arange(n, dtype=INDEX)
        return group, order
    is_first = rep == np.arange(n, dtype=INDEX)
    first = np.flatnonzero(is_first)
    compact = np.cumsum(is_first, dtype=INDEX) - 1
    ng = first.size
    order = _rounded_order(points, first, lo, hi, precision)
    rank = np.empty(ng, dtype=INDEX)
    rank[order] = np.arange(ng, dtype=INDEX)
    return np.take(rank, np.take(compact, rep)), np.take(first, order)


def weld(points, triangles, precision=DEFAULT_PRECISION):
    """Merges vertices sitting at the same place, remapping the triangles.

    Whether a surface is closed is a question about its edges, and an edge is
    only shared if the triangles meeting along it say so with the same two
    indices. Plenty of meshes are closed in space while indexing every
    triangle's corners separately (``pyvista.Cylinder`` is one), and welding is
    what lets the seams be seen for what they are.

    Parameters
    ----------
    points : (n, 3) array_like
        Vertex coordinates.
    triangles : (m, 3) array_like of int
        Vertex indices.
    precision : int, default 6
        Decimal places the coordinates are matched to.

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
    pts, tri = as_mesh(points, triangles)
    group, first = weld_groups(pts, precision)
    return np.take(pts, first, axis=0), np.take(group, tri)


# Old names, kept until their callers in geometry/_sheet.py and plot.py switch
# (issue 13): check_precision is the name.
_check_precision = check_precision
