"""OFF files (OFF, COFF, NOFF, STOFF, ... ASCII): vertices and faces in order.

Every vertex line becomes a point, in the file's order (unused ones too), and
every face its triangles, in the file's order, a polygon split in place as a
fan from its first corner.  The text is read with NumPy (the helpers of
:mod:`._text`), and every error names the file and the line.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import BinaryIO

import numpy as np

from geoml_math._numeric import FLOAT, INDEX

from ._text import (
    SPACE,
    Tokens,
    as_whole,
    as_written,
    bad_token,
    blank_comments,
    encoded_lines,
    fan_polygons,
    first_not_count,
    line_number,
    list_items,
    parse_numbers,
)

_OFF_KEYWORD = re.compile(rb"(?:ST)?C?N?OFF", re.I)


def read_off(path: Path) -> tuple[np.ndarray, np.ndarray]:
    """An OFF file: its vertex lines in order and its faces fanned in order."""
    data = path.read_bytes()
    if data.startswith(b"\xef\xbb\xbf"):
        data = data[3:]
    a = blank_comments(np.frombuffer(data + b"\n", dtype=np.uint8))
    tokens = Tokens(a)
    if len(tokens.starts) == 0:
        raise ValueError(f"{path}: holds no OFF data (only comments or blanks)")
    text = _OffLines(path, data, a, tokens)
    row = text.after_keyword()
    n_v, n_f = text.sizes(row)
    v_rows = np.arange(row + 1, row + 1 + n_v)
    f_rows = np.arange(row + 1 + n_v, row + 1 + n_v + n_f)
    return text.vertices(v_rows), text.faces(f_rows, n_v)


class _OffLines:
    """The lines of an OFF file that hold tokens, read a block at a time.

    ``first`` and ``count`` are each such line's first token and how many it
    holds (:class:`._text.Tokens`); a keyword sharing the counts' line is
    taken off that line by :meth:`after_keyword`.
    """

    def __init__(self, path: Path, data: bytes, a: np.ndarray, tokens: Tokens):
        self.path, self.data, self.a = path, data, a
        self.starts, self.first, self.count = tokens.starts, tokens.first, tokens.count

    def line(self, row: int) -> str:
        return f"line {line_number(self.data, int(self.starts[self.first[row]]))}"

    def token(self, i: int) -> bytes:
        a, starts = self.a, self.starts
        stop = starts[i] + 1
        while stop < len(a) and not SPACE[a[stop]]:
            stop += 1
        return a[starts[i] : stop].tobytes()

    def after_keyword(self) -> int:
        """The row of the counts line, once an optional keyword is checked."""
        path, row = self.path, 0
        keyword = self.token(0)
        if keyword[:1].isalpha() or keyword[-3:].upper() == b"OFF":
            if not _OFF_KEYWORD.fullmatch(keyword):
                raise ValueError(
                    f"{path}: {self.line(0)}: the header "
                    f"{keyword.decode('ascii', 'replace')!r}"
                    " is not a 3-D OFF keyword (OFF, COFF, NOFF, STOFF, ...)"
                )
            if self.count[0] > 1 and self.token(1).upper() == b"BINARY":
                raise ValueError(f"{path}: binary OFF files are not supported")
            if self.count[0] == 1:
                row = 1
            else:  # the counts follow the keyword on its line
                self.first = self.first.copy()
                self.count = self.count.copy()
                self.first[0] += 1
                self.count[0] -= 1
        if row >= len(self.first):
            raise ValueError(f"{path}: the OFF header is not followed by a counts line")
        return row

    def sizes(self, row: int) -> tuple[int, int]:
        """The vertex and face counts of the counts line ``row``."""
        a, starts, first, path = self.a, self.starts, self.first, self.path
        c0 = int(starts[first[row]])
        c1 = int(starts[first[row + 1]]) if row + 1 < len(first) else len(a)
        sizes = parse_numbers(a[c0:c1], int(self.count[row]), FLOAT)
        sizes = None if sizes is None or sizes.size < 2 else as_whole(sizes)
        if sizes is None or (sizes < 0).any():
            text = a[c0:c1].tobytes().decode("ascii", "replace").strip()
            raise ValueError(
                f"{path}: {self.line(row)}: expected the counts 'vertices faces "
                f"edges', got {text!r}"
            )
        n_v, n_f = int(sizes[0]), int(sizes[1])
        if row + 1 + n_v + n_f > len(first):
            raise ValueError(
                f"{path}: the counts line promises {n_v} vertices and {n_f} faces, "
                f"but only {len(first) - row - 1} lines follow it"
            )
        return n_v, n_f

    def numbers(self, rows: np.ndarray, integer: bool) -> np.ndarray:
        """All numbers on ``rows`` (consecutive lines), one array."""
        a, starts, first, count = self.a, self.starts, self.first, self.count
        if rows.size == 0:
            return np.zeros(0, dtype=INDEX if integer else FLOAT)
        lo = int(starts[first[rows[0]]])
        hi = int(starts[first[rows[-1] + 1]]) if rows[-1] + 1 < len(first) else len(a)
        total = int(count[rows].sum())
        got = parse_numbers(a[lo:hi], total, INDEX) if integer else None
        if got is None:
            got = parse_numbers(a[lo:hi], total, FLOAT)
        if got is None:
            at, bad = bad_token(a[lo:hi].tobytes())
            number = line_number(self.data, lo + at)
            raise ValueError(f"{self.path}: line {number}: {bad!r} is not a number")
        return got

    def vertices(self, v_rows: np.ndarray) -> np.ndarray:
        """(n, 3) float64: the first three numbers of each vertex line."""
        count = self.count
        short = count[v_rows] < 3
        if short.any():
            r = int(v_rows[np.argmax(short)])
            raise ValueError(
                f"{self.path}: {self.line(r)}: a vertex needs three coordinates"
            )
        values = self.numbers(v_rows, integer=False)
        offset = np.cumsum(count[v_rows]) - count[v_rows]
        return values[offset[:, None] + np.arange(3)].astype(FLOAT)

    def faces(self, f_rows: np.ndarray, n_v: int) -> np.ndarray:
        """The face lines' triangles, each polygon fanned in place."""
        path, count, line = self.path, self.count, self.line
        values = self.numbers(f_rows, integer=True)
        offset = np.cumsum(count[f_rows]) - count[f_rows]
        corners_per_face = (
            as_whole(values[offset]) if values.size else values.astype(INDEX)
        )
        if corners_per_face is None or (corners_per_face < 0).any():
            bad = first_not_count(values[offset])
            raise ValueError(
                f"{path}: {line(int(f_rows[bad]))}: a face must start with its "
                f"number of corners, got {as_written(values[offset][bad])}"
            )
        lacking = count[f_rows] - 1 < corners_per_face
        if lacking.any():
            i = int(np.argmax(lacking))
            raise ValueError(
                f"{path}: {line(int(f_rows[i]))}: the face has "
                f"{corners_per_face[i]} corners but lists {count[f_rows][i] - 1} "
                "numbers after the count"
            )
        items = list_items(offset + 1, corners_per_face, 1)
        corners = as_whole(values[items])
        if corners is None:
            j = first_not_count(np.abs(values[items]))
            i = int(np.searchsorted(np.cumsum(corners_per_face), j, side="right"))
            raise ValueError(
                f"{path}: {line(int(f_rows[i]))}: the vertex index "
                f"{as_written(values[items][j])} is not a whole number"
            )
        return fan_polygons(
            path, corners_per_face, corners, n_v, lambda i: line(int(f_rows[i]))
        )


def write_off(stream: BinaryIO, points: np.ndarray, triangles: np.ndarray) -> None:
    """OFF with every digit (trimesh writes ten decimals)."""
    stream.write(f"OFF\n{points.shape[0]} {triangles.shape[0]} 0\n".encode("ascii"))
    stream.writelines(encoded_lines("", points))
    stream.writelines(encoded_lines("3 ", triangles))
