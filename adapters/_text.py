"""Vectorised text scanning shared by the OBJ, OFF and ASCII PLY readers.

Nothing here reads a file: these are the NumPy pieces the readers in
:mod:`._obj`, :mod:`._off` and :mod:`._ply` share.  The bytes of a file are
split into tokens and lines once (:class:`Tokens`), all numbers of a kind
are parsed in one call (:func:`parse_numbers`), and faces are split in place
as fans from their first corner, in the file's order (:func:`fan_polygons`,
with ``geoml_math._triangles.fan_rows``).  When something is wrong the helpers say where
(:func:`bad_token`, :func:`line_number`), so that every error the readers
raise names the file and the line (or face) at fault.
"""

from __future__ import annotations

import re
import warnings
from collections.abc import Callable, Iterator
from typing import Any

import numpy as np

from geoml_math._numeric import INDEX
from geoml_math._triangles import fan_rows

#: ASCII whitespace, as ``bytes.split`` and ``np.fromstring(sep=" ")`` see it.
SPACE = np.zeros(256, dtype=bool)
SPACE[[9, 10, 11, 12, 13, 32]] = True


def byte_set(chars: bytes) -> np.ndarray:
    table = np.zeros(256, dtype=bool)
    table[list(chars)] = True
    return table


class Tokens:
    """Where the tokens of ASCII text lie, and the lines that hold them.

    A token is a run of bytes other than ASCII whitespace; lines end at LF or
    CR (so CRLF leaves a blank line, and blank lines hold no token).

    Attributes
    ----------
    starts : (t,) int64
        The byte offset of every token.
    first, count : (r,) int64
        For every line holding a token, in order: its first token's number
        and how many tokens it holds.
    breaks : (b,) int64
        The byte offset of every LF and CR.
    line : (r,) int64
        For every line holding a token, how many breaks come before it.
    """

    def __init__(self, a: np.ndarray):
        space = SPACE[a]
        head = ~space
        head[1:] &= space[:-1]
        self.starts = np.flatnonzero(head)
        self.breaks = np.flatnonzero((a == 10) | (a == 13))
        line = np.searchsorted(self.breaks, self.starts)
        new = np.ones(len(line), dtype=bool)
        np.not_equal(line[1:], line[:-1], out=new[1:])
        self.first = np.flatnonzero(new)
        self.count = np.diff(self.first, append=len(self.starts))
        self.line = line[self.first]

    def line_end(self, rows: np.ndarray, size: int) -> np.ndarray:
        """The byte offset of the break ending each row's line (or ``size``)."""
        return np.append(self.breaks, size)[self.line[rows]]


def range_mask(size: int, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """A boolean mask of ``size`` bytes, true in the disjoint ``[lo, hi)``."""
    step = np.zeros(size + 1, dtype=np.int8)
    step[lo] = 1
    step[hi] -= 1
    return np.cumsum(step[:-1], dtype=np.int8).view(bool)


def blank_comments(a: np.ndarray) -> np.ndarray:
    """``a`` with every ``#`` and the rest of its line made spaces (a copy)."""
    a = a.copy()
    hashes = np.flatnonzero(a == 35)
    if hashes.size:
        breaks = np.flatnonzero((a == 10) | (a == 13))
        line = np.searchsorted(breaks, hashes)
        keep = np.ones(len(line), dtype=bool)
        np.not_equal(line[1:], line[:-1], out=keep[1:])
        ends = np.append(breaks, len(a))[line[keep]]
        a[range_mask(len(a), hashes[keep], ends)] = 32
    return a


def parse_numbers(
    text: bytes | np.ndarray, count: int, dtype: Any
) -> np.ndarray | None:
    """The ``count`` whitespace-separated numbers of ``text`` as ``dtype``,
    or None if it holds anything else or another count of them."""
    if count == 0:  # fromstring reads whitespace alone as [-1]
        return np.zeros(0, dtype=dtype)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        try:
            values = np.fromstring(bytes(text), dtype=dtype, sep=" ")
        except ValueError:
            return None
    return values if values.size == count else None


_NUMBER = re.compile(
    rb"[+-]?(?:(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?|nan|inf|infinity)", re.I
)


def bad_token(text: bytes) -> tuple[int, str]:
    """The byte offset and text of the first token of ``text`` that is not a
    number (or of the first token, if each is one on its own)."""
    for match in re.finditer(rb"\S+", text):
        if not _NUMBER.fullmatch(match.group()):
            return match.start(), match.group().decode("ascii", "replace")
    first = re.search(rb"\S+", text)
    return (
        (first.start(), first.group().decode("ascii", "replace")) if first else (0, "")
    )


def as_whole(values: np.ndarray) -> np.ndarray | None:
    """``values`` as int64 when every one is a whole number, else None."""
    if values.dtype.kind in "iu":
        return values.astype(INDEX, copy=False)
    with np.errstate(invalid="ignore"):
        whole = values.astype(INDEX)
    return whole if np.array_equal(whole, values) else None


def first_not_count(values: np.ndarray) -> int:
    """The first of ``values`` that is not a whole number from 0 up."""
    with np.errstate(invalid="ignore"):
        whole = values.astype(INDEX)
    return int(np.argmax((whole != values) | (whole < 0)))


def fan_polygons(
    path: object,
    counts: np.ndarray,
    corners: np.ndarray,
    n_points: int,
    where: Callable,
) -> np.ndarray:
    """Faces of ``counts`` corners (0-based, all in one array) as fans, in
    order; a face with fewer than three corners or a corner with no vertex
    raises ValueError naming the file and ``where(face number)``."""
    short = counts < 3
    if short.any():
        i = int(np.argmax(short))
        raise ValueError(
            f"{path}: {where(i)}: a face needs at least three corners, "
            f"got {int(counts[i])}"
        )
    bad = (corners < 0) | (corners >= n_points)
    if bad.any():
        j = int(np.argmax(bad))
        i = int(np.searchsorted(np.cumsum(counts), j, side="right"))
        raise ValueError(
            f"{path}: {where(i)}: vertex index {int(corners[j])} refers to no "
            f"vertex ({n_points} in the file, counted from 0)"
        )
    if counts.size and (counts == 3).all():
        return corners.reshape(-1, 3)
    return corners[fan_rows(counts)]


def list_items(pos: np.ndarray, k: np.ndarray, step: int) -> np.ndarray:
    """Positions of the items of lists starting at ``pos`` with ``k`` items
    of ``step`` units each, all lists one after another."""
    if k.size and (k == k[0]).all():
        return (pos[:, None] + step * np.arange(int(k[0]))).ravel()
    total = int(k.sum())
    within = np.arange(total) - np.repeat(np.cumsum(k) - k, k)
    return np.repeat(pos, k) + step * within


def as_written(x: float) -> str:
    """A number as the file would write it: ``3``, ``1.5``."""
    x = float(x)
    return str(int(x)) if x.is_integer() and abs(x) < 1e16 else repr(x)


def line_number(data: bytes, offset: int) -> int:
    return data.count(b"\n", 0, offset) + 1


def encoded_lines(
    prefix: str, rows: np.ndarray, chunk: int = 1 << 16
) -> Iterator[bytes]:
    """``prefix`` and the row's values, one row a line, in encoded chunks.

    Floats are written as ``repr`` writes them: the shortest decimal that
    reads back as the same float64.
    """
    for start in range(0, len(rows), chunk):
        block = rows[start : start + chunk].tolist()
        text = "".join(prefix + " ".join(map(repr, row)) + "\n" for row in block)
        yield text.encode("ascii")
