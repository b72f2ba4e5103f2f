"""OFF files (OFF, COFF, NOFF, STOFF, ... ASCII): vertices and faces in order.

Every vertex line becomes a point, in the file's order (unused ones too), and
every face its triangles, in the file's order, a polygon split in place as a
fan from its first corner.  The text is read with NumPy (the helpers of
:mod:`._text`), and every error names the file and the line.
"""

from __future__ import annotations

import re
from pathlib import Path

import numpy as np

from geoml_math._numeric import FLOAT, INDEX

from ._text import (
    _SPACE,
    _bad_token,
    _blank_comments,
    _line_number,
    _list_items,
    _not_count,
    _num,
    _numbers,
    _polygons,
    _Tokens,
    _whole,
)

_OFF_KEYWORD = re.compile(rb"(?:ST)?C?N?OFF", re.I)


def _read_off(path: Path) -> tuple[np.ndarray, np.ndarray]:
    """An OFF file: its vertex lines in order and its faces fanned in order."""
    data = path.read_bytes()
    if data.startswith(b"\xef\xbb\xbf"):
        data = data[3:]
    a = _blank_comments(np.frombuffer(data + b"\n", dtype=np.uint8))
    tokens = _Tokens(a)
    starts, first, count = tokens.starts, tokens.first, tokens.count
    if len(starts) == 0:
        raise ValueError(f"{path}: holds no OFF data (only comments or blanks)")

    def line(row: int) -> str:
        return f"line {_line_number(data, int(starts[first[row]]))}"

    def token(i: int) -> bytes:
        stop = starts[i] + 1
        while stop < len(a) and not _SPACE[a[stop]]:
            stop += 1
        return a[starts[i] : stop].tobytes()

    row = 0
    keyword = token(0)
    if keyword[:1].isalpha() or keyword[-3:].upper() == b"OFF":
        if not _OFF_KEYWORD.fullmatch(keyword):
            raise ValueError(
                f"{path}: {line(0)}: the header {keyword.decode('ascii', 'replace')!r}"
                " is not a 3-D OFF keyword (OFF, COFF, NOFF, STOFF, ...)"
            )
        if count[0] > 1 and token(1).upper() == b"BINARY":
            raise ValueError(f"{path}: binary OFF files are not supported")
        if count[0] == 1:
            row = 1
        else:  # the counts follow the keyword on its line
            first = first.copy()
            count = count.copy()
            first[0] += 1
            count[0] -= 1
    if row >= len(first):
        raise ValueError(f"{path}: the OFF header is not followed by a counts line")
    c0 = int(starts[first[row]])
    c1 = int(starts[first[row + 1]]) if row + 1 < len(first) else len(a)
    sizes = _numbers(a[c0:c1], int(count[row]), FLOAT)
    sizes = None if sizes is None or sizes.size < 2 else _whole(sizes)
    if sizes is None or (sizes < 0).any():
        text = a[c0:c1].tobytes().decode("ascii", "replace").strip()
        raise ValueError(
            f"{path}: {line(row)}: expected the counts 'vertices faces edges', "
            f"got {text!r}"
        )
    n_v, n_f = int(sizes[0]), int(sizes[1])
    if row + 1 + n_v + n_f > len(first):
        raise ValueError(
            f"{path}: the counts line promises {n_v} vertices and {n_f} faces, "
            f"but only {len(first) - row - 1} lines follow it"
        )
    v_rows = np.arange(row + 1, row + 1 + n_v)
    f_rows = np.arange(row + 1 + n_v, row + 1 + n_v + n_f)

    def numbers(rows: np.ndarray, integer: bool) -> np.ndarray:
        """All numbers on ``rows`` (consecutive lines), one array."""
        if rows.size == 0:
            return np.zeros(0, dtype=INDEX if integer else FLOAT)
        lo = int(starts[first[rows[0]]])
        hi = int(starts[first[rows[-1] + 1]]) if rows[-1] + 1 < len(first) else len(a)
        total = int(count[rows].sum())
        got = _numbers(a[lo:hi], total, INDEX) if integer else None
        if got is None:
            got = _numbers(a[lo:hi], total, FLOAT)
        if got is None:
            at, bad = _bad_token(a[lo:hi].tobytes())
            number = _line_number(data, lo + at)
            raise ValueError(f"{path}: line {number}: {bad!r} is not a number")
        return got

    short = count[v_rows] < 3
    if short.any():
        r = int(v_rows[np.argmax(short)])
        raise ValueError(f"{path}: {line(r)}: a vertex needs three coordinates")
    values = numbers(v_rows, integer=False)
    offset = np.cumsum(count[v_rows]) - count[v_rows]
    points = values[offset[:, None] + np.arange(3)].astype(FLOAT)

    values = numbers(f_rows, integer=True)
    offset = np.cumsum(count[f_rows]) - count[f_rows]
    corners_per_face = _whole(values[offset]) if values.size else values.astype(INDEX)
    if corners_per_face is None or (corners_per_face < 0).any():
        bad = _not_count(values[offset])
        raise ValueError(
            f"{path}: {line(int(f_rows[bad]))}: a face must start with its "
            f"number of corners, got {_num(values[offset][bad])}"
        )
    lacking = count[f_rows] - 1 < corners_per_face
    if lacking.any():
        i = int(np.argmax(lacking))
        raise ValueError(
            f"{path}: {line(int(f_rows[i]))}: the face has {corners_per_face[i]} "
            f"corners but lists {count[f_rows][i] - 1} numbers after the count"
        )
    items = _list_items(offset + 1, corners_per_face, 1)
    corners = _whole(values[items])
    if corners is None:
        j = _not_count(np.abs(values[items]))
        i = int(np.searchsorted(np.cumsum(corners_per_face), j, side="right"))
        raise ValueError(
            f"{path}: {line(int(f_rows[i]))}: the vertex index "
            f"{_num(values[items][j])} is not a whole number"
        )
    triangles = _polygons(
        path, corners_per_face, corners, n_v, lambda i: line(int(f_rows[i]))
    )
    return points, triangles
