"""Packed-key sorts: a stable argsort at the price of one ``np.sort``.

Welding and the edge table sort int64 keys carrying the row index in their
low bits: NumPy's vectorized ``np.sort`` of those is several times cheaper
than ``np.argsort``, and stable, since the index breaks ties.
"""

from __future__ import annotations

import numpy as np

from geoml_math._numeric import INDEX


def bits_for(n: int) -> int:
    """Bits that hold the numbers ``0 .. n - 1`` (at least one)."""
    return max(1, int(n - 1).bit_length())


def packed_order(key: np.ndarray, key_bits: int):
    """Stable argsort of non-negative int64 keys below ``2**key_bits``.

    Returns ``(order, sorted_keys)``.
    """
    n = key.shape[0]
    ib = bits_for(n)
    if key_bits + ib <= 63:
        return sort_packed((key << ib) | np.arange(n, dtype=INDEX), ib)
    order = np.argsort(key, kind="stable")
    return order, key[order]


def sort_packed(packed: np.ndarray, ib: int):
    """Sort keys carrying their row number in the low ``ib`` bits, in place.

    Returns ``(order, sorted_keys)``: the row numbers in key order (stable,
    the rows breaking ties) and the keys with the rows shifted out, in the
    same (now sorted) array.
    """
    packed.sort()
    order = packed & ((1 << ib) - 1)
    packed >>= ib
    return order, packed


def run_starts(sorted_keys: np.ndarray) -> np.ndarray:
    """(n,) bool: True where a run of equal sorted keys starts."""
    start = np.empty(sorted_keys.shape[0], dtype=bool)
    if start.size:
        start[0] = True
        np.not_equal(sorted_keys[1:], sorted_keys[:-1], out=start[1:])
    return start


def inverse_permutation(order: np.ndarray) -> np.ndarray:
    """``rank`` with ``rank[order] == arange(len(order))``: where each item went."""
    rank = np.empty(order.shape[0], dtype=INDEX)
    rank[order] = np.arange(order.shape[0], dtype=INDEX)
    return rank
