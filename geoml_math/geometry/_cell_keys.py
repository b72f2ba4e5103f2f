"""Keys for the cells of a dyadic tiling, and membership among them.

A cell of size ``2**k`` with origin ``o`` is the level-``k`` cube ``o >> k``;
:func:`level_keys` packs such cubes into int64 keys equal iff the cubes are,
and :func:`is_member` tests keys against a table by sort and binary search, so
that no level ever costs the volume of the box.
"""

from __future__ import annotations

import numpy as np

from geoml_math._numeric import INDEX

__all__ = ["INT64_MAX", "level_keys", "is_member", "by_size", "shifted"]

#: The largest key: packings that would pass it fall back to ranks.
INT64_MAX = np.iinfo(np.int64).max


def level_keys(blocks, lo: np.ndarray, hi: np.ndarray, k: int) -> list[np.ndarray]:
    """int64 keys, equal iff the cells are equal, for cells of size ``2**k``.

    ``blocks`` are (x, y, z) column triples of level-``k`` coordinates (unit
    coordinates shifted right by ``k``); ``lo`` and ``hi`` bound the unit
    coordinates of everything that will be compared.  Keys are the mixed-radix
    packing over the level's range when it fits in int64, the usual case;
    otherwise the packing of per-axis ranks.
    """
    lo_k = [int(v) >> k for v in lo]
    span = [(int(h) >> k) - lk + 1 for h, lk in zip(hi, lo_k)]
    if span[0] * span[1] * span[2] <= INT64_MAX:
        return [
            (x - lo_k[0]) + span[0] * ((y - lo_k[1]) + span[1] * (z - lo_k[2]))
            for x, y, z in blocks
        ]
    # Too spread to pack: replace each axis by the rank of its value among
    # the values that occur, then the (x, y) pair by its rank likewise; every
    # rank is below the number of rows, so the final packing always fits.
    sizes = [cols[0].size for cols in blocks]
    ranks = []
    for axis in range(3):
        values = np.concatenate([cols[axis] for cols in blocks])
        ranks.append(np.unique(values, return_inverse=True)[1].reshape(-1))
    rx, ry, rz = (r.astype(INDEX) for r in ranks)
    if rx.size == 0:
        return [np.zeros(0, dtype=INDEX) for _ in blocks]
    pair = rx + (int(rx.max()) + 1) * ry
    rxy = np.unique(pair, return_inverse=True)[1].reshape(-1).astype(INDEX)
    keys = rxy + (int(rxy.max()) + 1) * rz
    return np.split(keys, np.cumsum(sizes)[:-1])


def is_member(query: np.ndarray, table: np.ndarray) -> np.ndarray:
    """``np.isin(query, table)`` for int64 keys, by sort and binary search.

    The smaller of the two is sorted and the larger searched into it, so a
    handful of candidates against a million cells costs one pass, not a sort
    of the million.
    """
    if table.size == 0 or query.size == 0:
        return np.zeros(query.shape, dtype=bool)
    if table.size <= query.size:
        table = np.sort(table)
        pos = np.searchsorted(table, query)
        pos[pos == table.size] = table.size - 1
        return table[pos] == query
    order = np.argsort(query, kind="stable")
    keys = query[order]
    pos = np.searchsorted(keys, table)
    inside = pos < keys.size
    pos = pos[inside]
    found = np.zeros(keys.size, dtype=bool)
    found[pos[keys[pos] == table[inside]]] = True
    # searchsorted finds the first of a run of equal keys: spread to the run
    found = found[np.searchsorted(keys, keys)]
    out = np.empty(query.size, dtype=bool)
    out[order] = found
    return out


def by_size(org: np.ndarray, siz: np.ndarray):
    """Cells sorted by size: the order, three origin columns and the sizes.

    With sizes ascending, the cells smaller than ``s`` are a prefix and the
    cells of size ``s`` a slice, so no level needs a boolean mask.
    """
    order = np.argsort(siz, kind="stable")
    cols = tuple(np.ascontiguousarray(org[order, i]) for i in range(3))
    return order, cols, siz[order]


def shifted(cols, k: int, start: int = 0, stop: int | None = None):
    """Rows ``start:stop`` of origin columns as level-``k`` coordinates."""
    return tuple(c[start:stop] >> k for c in cols)
