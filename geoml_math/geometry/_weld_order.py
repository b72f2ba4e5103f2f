"""Welding's numbering: groups in order of their first point, rounded.

Step 4 of the fast path: the welded vertices are numbered as
:func:`~geoml_math.geometry._weld_reference.weld_groups_reference` numbers
them, lexicographically by the rounded value of each group's first point,
ties by that point, with one packed sort by rounded x and stable refinements
of the tied runs only.
"""

from __future__ import annotations

import numpy as np

from geoml_math._numeric import INDEX
from geoml_math.geometry._sorting import (
    bits_for,
    packed_order,
    run_starts,
    sort_packed,
)
from geoml_math.geometry._weld_bins import POINT_CHUNK


def scaled_rint(x: np.ndarray, precision: int, shift=None) -> np.ndarray:
    """``rint`` of the coordinates in units of the last place (as np.round),
    minus ``shift`` (the minimum's) when given; in one new array."""
    if precision >= 0:
        out = np.multiply(x, 10.0**precision)
    else:
        out = np.divide(x, 10.0 ** (-precision))
    np.rint(out, out=out)
    if shift is not None:
        out -= shift
    return out


def _dense_rank(values: np.ndarray) -> np.ndarray:
    """Dense rank (0 for the smallest) of non-negative int64 values."""
    order, sv = packed_order(values, bits_for(int(values.max()) + 1))
    rank = np.empty(values.shape[0], dtype=INDEX)
    rank[order] = np.cumsum(run_starts(sv), dtype=INDEX) - 1
    return rank


def _refine(order: np.ndarray, skey: np.ndarray, values):
    """Break ties of a stable order by one more key, stably, in place.

    ``order`` lists items by ``skey`` (its sorted keys, non-negative int64);
    ``values(items)`` gives the next key of those items (non-negative int64).
    Only the tied runs are touched: each is reordered by the new key, with
    one packed sort of (run, value), or of (run, dense rank of the value)
    when the values are too wide to pack. Returns the tied positions, their
    refined sorted keys and whether those hold the values themselves (a
    difference of 1 is then a difference of one unit), or None when nothing
    was tied.
    """
    eq = skey[1:] == skey[:-1]
    if not eq.any():
        return None
    in_tie = np.empty(skey.shape[0], dtype=bool)
    in_tie[:-1] = eq
    in_tie[-1] = False
    in_tie[1:] |= eq
    pos = np.flatnonzero(in_tie)
    sub = order[pos]
    run = np.cumsum(run_starts(skey[pos]), dtype=INDEX) - 1
    runb = bits_for(int(run[-1]) + 1)
    v = values(sub)
    vb = bits_for(int(v.max()) + 1)
    exact = runb + vb + bits_for(pos.size) <= 63
    if not exact:
        v = _dense_rank(v)
        vb = bits_for(int(v.max()) + 1)
    run <<= vb
    run |= v
    perm, k2 = packed_order(run, runb + vb)
    order[pos] = sub[perm]
    return pos, k2, exact


def x_keys(points, first, qlo0, ib, precision):
    """Packed (rounded x - its minimum, item) keys, sorted: one np.sort."""
    ng = points.shape[0] if first is None else first.shape[0]
    key = np.empty(ng, dtype=INDEX)
    for s in range(0, ng, POINT_CHUNK):
        e = min(ng, s + POINT_CHUNK)
        x = points[s:e, 0] if first is None else np.take(points[:, 0], first[s:e])
        k = scaled_rint(x, precision, qlo0).astype(INDEX)
        k <<= ib
        k |= np.arange(s, e, dtype=INDEX)
        key[s:e] = k
    order, key = sort_packed(key, ib)
    return order, key


def touching(skey: np.ndarray) -> np.ndarray:
    """Over sorted keys: in a run of equal keys next to a run one unit away.

    A point whose rounded x (the key) is alone in its run and two or more
    units from its neighbours' is at least one unit from every other point
    in x: nothing welds to it. So are the points of a run that touches no
    other and that the next coordinate separates likewise (``break_ties``
    with ``near``). Conservative where a key packs a run above its value: a
    difference of 1 across runs also counts.
    """
    step = np.flatnonzero(skey[1:] - skey[:-1] == 1)
    if step.size == 0:  # the usual case: nothing one unit away
        return np.zeros(skey.shape[0], dtype=bool)
    run = np.cumsum(run_starts(skey), dtype=INDEX) - 1
    touched = np.zeros(int(run[-1]) + 1, dtype=bool)
    touched[run[step]] = True
    touched[run[step + 1]] = True
    return touched[run]


def break_ties(order, key, points, first, qlo, precision, near=None):
    """MSD: break ties in rounded x by y, then the remaining ties by z.

    Only tied runs are touched, so distinct x costs nothing more. ``order``
    (items sorted by x, stably) is refined in place and returned.

    ``near``, when given, is a bool over the sorted positions, True for the
    items whose run of equal rounded x touches another (:func:`touching`);
    it is extended in place to every item that may have another within one
    unit in every rounded coordinate: in a run of equal rounded (x, y) that
    touches another run of its x, and so on, and the items whose rounded
    values are equal. The rest are vertices of their own. (Refining only
    permutes items within a run, and the marks are per run, so they stay
    with their items.)
    """
    d = points.shape[1]
    positions = None  # the tied positions being refined (None: all)
    cur_order, cur_key = order, key
    for a in range(1, d):

        def values(items, a=a):
            rows = items if first is None else np.take(first, items)
            v = scaled_rint(np.take(points[:, a], rows), precision, qlo[a])
            return v.astype(INDEX)

        refined = _refine(cur_order, cur_key, values)
        if refined is None:
            return order
        if positions is not None:
            order[positions] = cur_order
        p, k2, exact = refined
        positions = p if positions is None else positions[p]
        cur_order, cur_key = order[positions], k2
        if near is not None and not exact:
            near[positions] = True
        elif near is not None:
            t = touching(k2)
            if t.any():
                near[positions[t]] = True
    if near is not None and positions is not None:  # equal rounded values
        tie = np.flatnonzero(cur_key[1:] == cur_key[:-1])
        near[positions[tie]] = True
        near[positions[tie + 1]] = True
    return order


def rounding_fits(lo, hi, ng, precision):
    """(qlo, ib) when rounded keys pack with ``ng`` item numbers, else None."""
    qlo = scaled_rint(lo, precision)
    qhi = scaled_rint(hi, precision)
    if np.abs(np.concatenate([qlo, qhi])).max() >= 2.0**52:
        return None
    ib = bits_for(ng)
    if bits_for(int(qhi[0] - qlo[0]) + 1) + ib > 63:  # pragma: no cover
        return None
    return qlo, ib


def rounded_order(points, first, lo, hi, precision):
    """Order of the groups (first points ``points[first]``, ascending) by the
    rounded value of their first point, lexicographically, ties by first.

    ``first`` None means every point is a group of its own.
    """
    d = points.shape[1]
    ng = points.shape[0] if first is None else first.shape[0]
    fits = rounding_fits(lo, hi, ng, precision)
    if fits is None:
        sel = points if first is None else points[first]
        rounded = np.round(sel, precision)
        return np.lexsort(tuple(rounded[:, a] for a in range(d - 1, -1, -1)))
    qlo, ib = fits
    order, key = x_keys(points, first, qlo[0], ib, precision)
    return break_ties(order, key, points, first, qlo, precision)
