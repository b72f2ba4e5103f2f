"""OBJ files: the ``v`` lines in order and the ``f`` lines' triangles in order.

Every ``v`` line becomes a point, in the file's order (unused ones too), and
every ``f`` line its triangles, in the file's order, a polygon split in place
as a fan from its first corner; materials, groups and texture or normal
indices are ignored, never used to split or copy anything.  The usual file is
read with NumPy (:func:`_obj_table`, :func:`_obj_tokens`); one with anything
unusual (a continued line, odd whitespace) goes through a plain line-by-line
reader (:func:`_obj_general`), which gives the same result, errors included.
Every error names the file and the line.
"""

from __future__ import annotations

import io
import re
import warnings
from collections.abc import Iterator
from pathlib import Path
from typing import BinaryIO

import numpy as np

from geoml_math._numeric import FLOAT, INDEX
from geoml_math._triangles import fan_rows

from ._text import (
    SPACE,
    Tokens,
    blank_comments,
    byte_set,
    encoded_lines,
    parse_numbers,
    range_mask,
)

#: Characters Python's ``str.split`` or ``str.splitlines`` treats as
#: whitespace or a line break beyond space, tab, CR and LF.  An OBJ file
#: holding one goes through the line-by-line reader, which decodes the text.
_ODD_SPACE = (
    "\x0b\x0c\x1c\x1d\x1e\x1f\x85\xa0\u1680\u2000\u2001\u2002\u2003\u2004"
    "\u2005\u2006\u2007\u2008\u2009\u200a\u2028\u2029\u202f\u205f\u3000"
)
_ODD_BYTES = [c.encode("ascii") for c in _ODD_SPACE if ord(c) < 128]
_ODD_UNICODE = re.compile("[" + "".join(c for c in _ODD_SPACE if ord(c) >= 128) + "]")

#: What the fast OBJ reader lets through in ``v`` and ``f`` lines.
_DECIMAL = byte_set(b"0123456789+-.eE \t\r\n")
_INTEGER = byte_set(b"0123456789+- \t\r\n")


def read_obj(path: Path) -> tuple[np.ndarray, np.ndarray]:
    """The ``v`` lines in order and the ``f`` lines' triangles in order."""
    data = path.read_bytes()
    fast = _obj_fast(data)
    if fast is not None:
        return fast
    return _obj_general(path, data)


def _obj_fast(data: bytes) -> tuple[np.ndarray, np.ndarray] | None:
    """An OBJ file read with NumPy, or None when it holds anything unusual.

    Whatever this returns is what :func:`_obj_general` returns; None (the
    general reader then does the reading, and words any error) for
    whitespace other than space, tab, CR and LF, a ``v`` or ``f`` line with
    anything but numbers, too few of them, or a face index with no vertex.
    """
    if data.startswith(b"\xef\xbb\xbf"):
        data = data[3:]
    if any(c in data for c in _ODD_BYTES):
        return None
    if not data.isascii() and _ODD_UNICODE.search(data.decode("utf-8", "replace")):
        return None
    got = _obj_table(data)
    return got if got is not None else _obj_tokens(data)


def _obj_table(data: bytes) -> tuple[np.ndarray, np.ndarray] | None:
    """The common OBJ file: its ``v`` lines read as one table
    (:func:`numpy.loadtxt`, which checks every row's length) and its ``f``
    lines' numbers parsed in one call.

    None unless every ``v`` line has as many numbers as every other, the
    faces are written the usual way (:func:`_face_skeleton`) or all have as
    many corners, and no line is indented, continued, ends in a comment or
    ends with a lone CR; :func:`_obj_tokens` reads the rest.
    """
    if b"\\" in data or (b"\r" in data and data.count(b"\r") != data.count(b"\r\n")):
        return None
    n = len(data)
    w = np.empty(n + 2, dtype=np.uint8)  # the text, with two line breaks after
    w[:n] = np.frombuffer(data, dtype=np.uint8)
    w[n:] = 10
    breaks = np.flatnonzero(w[:n] == 10)
    lo = np.concatenate([[0], breaks + 1])  # each line is w[lo:hi]
    hi = np.append(breaks, n)
    c0, c1 = w[lo], w[lo + 1]
    if ((c0 == 32) | (c0 == 9)).any():
        return None
    keyword = (c0 == ord("v")) | (c0 == ord("f"))
    spaced = (c1 == 32) | (c1 == 9)
    if (keyword & ~spaced & ((c1 == 10) | (c1 == 13) | (c1 == ord("#")))).any():
        return None  # a bare "v" or "f": the general reader words the error
    is_v = (c0 == ord("v")) & spaced
    is_f = (c0 == ord("f")) & spaced
    w[lo[is_v]] = 32
    v_text, f_text = _line_runs(w, lo, hi, is_v), _line_runs(w, lo, hi, is_f)
    if v_text is None or f_text is None or b"#" in v_text or b"#" in f_text:
        return None
    coords = _number_table(v_text, int(is_v.sum()), FLOAT)
    if coords is None or coords.shape[1] < 3:
        return None
    faces = _face_skeleton(f_text + b"\n", int(is_f.sum()))
    if faces is None:
        f = np.frombuffer(f_text + b"\n", dtype=np.uint8).copy()
        f[np.concatenate([[0], np.flatnonzero(f == 10)[:-1] + 1])] = 32  # the "f"
        if not _strip_slashes(f):
            return None
        table = _number_table(f.tobytes(), int(is_f.sum()), INDEX)
        if table is None or table.shape[1] < 3:
            return None
        faces = table.ravel(), np.full(len(table), table.shape[1], dtype=INDEX)
    written, counts = faces
    above = np.cumsum(is_v)[is_f]
    index, bad, _, _ = _obj_corners(written, counts, above, len(coords))
    if bad.any():
        return None
    return np.ascontiguousarray(coords[:, :3]), index[fan_rows(counts)]


_DIGITS = b"0123456789+-"
_FACE_NUMBERS = bytes.maketrans(b"f/", b"  ")


def _face_skeleton(text: bytes, n_faces: int):
    """``f`` lines (each ending with a line break) written the usual way:
    one space between corners and every corner in one form, ``a``,
    ``a/t``, ``a//n`` or ``a/t/n``.  Returns the corners as written and the
    corner count of each face, or None for anything else.

    The check is on the text with its digits and signs deleted, which must
    be ``f`` and the corners' slashes, line by line; then every number is
    parsed in one call and the corners are every first, second or third.
    """
    if n_faces == 0:
        return np.zeros(0, dtype=INDEX), np.zeros(0, dtype=INDEX)
    if b"\t" in text or b"  " in text or b" \n" in text or b" \r" in text:
        return None
    for sign in (b"-", b"+"):  # a sign only at the start of a number
        if sign in text and (
            text.count(sign) != text.count(b" " + sign) + text.count(b"/" + sign)
        ):
            return None
    if b"\r" in text:
        text = text.replace(b"\r\n", b"\n")
    skeleton = text.translate(None, _DIGITS)
    words = skeleton[: skeleton.index(b"\n")].split(b" ")
    form = words[1] if len(words) > 1 else None
    if form not in (b"", b"/", b"//"):
        return None
    if skeleton.replace(b" " + form if form else b" ", b"") != b"f\n" * n_faces:
        return None
    lines = np.flatnonzero(np.frombuffer(skeleton, dtype=np.uint8) == 10)
    width = np.diff(lines, prepend=-1) - 1  # each line's skeleton, "f" and all
    counts = (width - 1) // (1 + len(form))
    if (counts < 3).any():
        return None
    corners = int(counts.sum())
    per_corner = {b"": 1, b"/": 2}.get(form)
    if form == b"//":
        doubled = text.count(b"//")
        per_corner = 2 if doubled == corners else 3 if doubled == 0 else None
    if per_corner is None:
        return None
    numbers = parse_numbers(text.translate(_FACE_NUMBERS), per_corner * corners, INDEX)
    if numbers is None:
        return None
    return numbers[::per_corner], counts.astype(INDEX)


def _line_runs(w, lo, hi, rows) -> bytes | None:
    """The text of the lines ``rows`` (a mask), runs of consecutive lines
    joined by line breaks; None when there are very many runs."""
    idx = np.flatnonzero(rows)
    if idx.size == 0:
        return b""
    new = np.ones(len(idx), dtype=bool)
    np.not_equal(np.diff(idx), 1, out=new[1:])
    starts = lo[idx[new]]
    stops = hi[idx[np.append(new[1:], True)]]
    if len(starts) > 10_000:
        return None
    return b"\n".join(w[a:b].tobytes() for a, b in zip(starts.tolist(), stops.tolist()))


def _number_table(text: bytes, rows: int, dtype) -> np.ndarray | None:
    """``text`` as a ``(rows, k)`` table of numbers, or None when it is not
    one (or holds anything but plain numbers of ``dtype``)."""
    if rows == 0:
        return np.zeros((0, 3), dtype=dtype)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        try:
            table = np.loadtxt(
                io.BytesIO(text),
                dtype=dtype,
                comments=None,
                ndmin=2,
                encoding="latin-1",
            )
        except (ValueError, OverflowError, TypeError, Warning):
            return None
    return table if table.shape[0] == rows else None


def _strip_slashes(f: np.ndarray) -> bool:
    """Blank, in place, every OBJ corner's ``/t/n`` part (``f`` ending with
    whitespace); False when some corner starts with a slash."""
    slashes = np.flatnonzero(f == ord("/"))
    if slashes.size == 0:
        return True
    space = (f == 32) | (f == 9) | (f == 10) | (f == 13)
    start = ~space
    start[1:] &= space[:-1]
    if (f[start] == ord("/")).any():  # a corner with no vertex index
        return False
    gaps = np.flatnonzero(space)
    stop = gaps[np.searchsorted(gaps, slashes)]
    first = np.ones(len(stop), dtype=bool)
    np.not_equal(stop[1:], stop[:-1], out=first[1:])
    f[range_mask(len(f), slashes[first], stop[first])] = 32
    return True


def _obj_tokens(data: bytes) -> tuple[np.ndarray, np.ndarray] | None:
    """An OBJ file split into tokens and lines with NumPy: all ``v`` lines'
    numbers parsed in one call and all ``f`` lines' corners in another,
    whatever their counts, comments blanked and continued lines joined."""
    a = np.frombuffer(data + b"\n", dtype=np.uint8)
    if b"#" in data:
        a = blank_comments(a)
    if (a == 92).any():
        a = a.copy() if not a.flags.writeable else a
        if not _join_continued(a):
            return None
    tokens = Tokens(a)
    head = tokens.starts[tokens.first]  # each line's first token
    after = SPACE[a[np.minimum(head + 1, len(a) - 1)]]
    is_v = (a[head] == ord("v")) & after
    is_f = (a[head] == ord("f")) & after
    ends = tokens.line_end(np.arange(len(head)), len(a) - 1) + 1

    def words(rows: np.ndarray) -> np.ndarray:
        # the rows' bytes after the keyword, each with its line break
        return a[range_mask(len(a), head[rows] + 1, ends[rows])]

    v_count = tokens.count[is_v] - 1
    f_count = tokens.count[is_f] - 1
    if (v_count < 3).any() or (f_count < 3).any():
        return None
    v_text = words(is_v)
    if not _DECIMAL[v_text].all():
        return None
    coords = parse_numbers(v_text, int(v_count.sum()), FLOAT)
    if coords is None:
        return None
    offset = np.cumsum(v_count) - v_count
    points = coords[offset[:, None] + np.arange(3)]
    f_text = words(is_f)
    if not _strip_slashes(f_text) or not _INTEGER[f_text].all():
        return None
    written = parse_numbers(f_text, int(f_count.sum()), INDEX)
    if written is None:
        return None
    above = np.cumsum(is_v)[is_f]
    index, bad, _, _ = _obj_corners(written, f_count, above, len(points))
    if bad.any():
        return None
    return points, index[fan_rows(f_count)]


def _join_continued(a: np.ndarray) -> bool:
    """Join, in place, every line ending with a backslash (before any
    whitespace) to the next, as :func:`_obj_lines` does; False, leaving
    ``a`` as it was, when some backslash is not the end of its line."""
    slashes = np.flatnonzero(a == 92)
    breaks = np.flatnonzero((a == 10) | (a == 13))
    if slashes.size == 0:
        return True
    ends = np.append(breaks, len(a))[np.searchsorted(breaks, slashes)]
    solid = np.cumsum(~SPACE[a], dtype=np.int64)
    if (solid[ends - 1] != solid[slashes]).any():
        return False
    ends = ends[ends < len(a)]
    crlf = ends[(a[ends] == 13) & (a[np.minimum(ends + 1, len(a) - 1)] == 10)]
    a[slashes] = 32
    a[ends] = 32
    a[crlf + 1] = 32
    return True


def _obj_lines(text: str) -> Iterator[tuple[int, list[str]]]:
    """``(line number, words)`` of every OBJ statement, comments removed.

    A line whose text before any ``#`` ends with a backslash continues on the
    next line (a backslash inside a comment does not); the statement is
    numbered by its first line.
    """
    words: list[str] = []
    start = 0
    for number, line in enumerate(text.splitlines(), start=1):
        if "#" in line:
            line = line.split("#", 1)[0]
        if not words:
            start = number
        if "\\" in line:
            stripped = line.rstrip()
            if stripped.endswith("\\"):
                words.extend(stripped[:-1].split())
                continue
        words.extend(line.split())
        if words:
            yield start, words
        words = []
    if words:
        yield start, words


def _obj_general(path, data: bytes) -> tuple[np.ndarray, np.ndarray]:
    """An OBJ file read line by line: the reader of record."""
    # utf-8-sig drops a byte-order mark; names in other encodings only
    # matter on lines that are ignored.
    text = data.decode("utf-8-sig", errors="replace")
    coords: list[list[str]] = []
    v_lines: list[int] = []
    corners: list[int] = []  # every face's corners as written, one list
    counts: list[int] = []  # corners per face
    above: list[int] = []  # v lines above each face
    f_lines: list[int] = []
    for number, words in _obj_lines(text):
        keyword = words[0]
        if keyword == "v":
            if len(words) < 4:
                raise ValueError(
                    f"{path}: line {number}: a v line needs three coordinates, "
                    f"got {' '.join(words)!r}"
                )
            coords.append(words[1:4])
            v_lines.append(number)
        elif keyword == "f":
            if len(words) < 4:
                raise ValueError(
                    f"{path}: line {number}: a face needs at least three "
                    f"corners, got {' '.join(words)!r}"
                )
            try:
                corners.extend([int(w.partition("/")[0]) for w in words[1:]])
            except ValueError:
                bad = next(
                    w for w in words[1:] if not _reads_as(int, w.partition("/")[0])
                )
                raise ValueError(
                    f"{path}: line {number}: {bad!r} is not a vertex index"
                ) from None
            counts.append(len(words) - 1)
            above.append(len(coords))
            f_lines.append(number)
    try:
        points = np.array(coords, dtype=FLOAT).reshape(-1, 3)
    except ValueError:
        for number, xyz in zip(v_lines, coords):
            if not all(_reads_as(float, x) for x in xyz):
                raise ValueError(
                    f"{path}: line {number}: the coordinates {' '.join(xyz)!r} "
                    "are not numbers"
                ) from None
        raise
    return points, _fan(path, corners, counts, above, f_lines, len(points))


def _reads_as(kind, word: str) -> bool:
    """Whether ``kind(word)`` (``int`` or ``float``) reads ``word``."""
    try:
        kind(word)
    except ValueError:
        return False
    return True


def _obj_corners(written, counts, above, n_points):
    """OBJ face corners as written (from 1, or negative from the last v line
    above the face) as 0-based ``index``, with the mask of those with no
    vertex, each corner's face and the v lines above it."""
    face = np.repeat(np.arange(len(counts)), counts)
    seen = np.asarray(above, dtype=INDEX)[face]
    index = np.where(written > 0, written - 1, seen + written)
    bad = (written == 0) | (index < 0) | (index >= n_points)
    return index, bad, face, seen


def _fan(path, corners, counts, above, f_lines, n_points) -> np.ndarray:
    """OBJ face corners (from 1, or negative from the last v line above) as
    0-based triangles, each polygon fanned from its first corner, in order."""
    try:
        written = np.array(corners, dtype=INDEX)
    except OverflowError:  # an index beyond int64 has no vertex either
        limit = np.iinfo(INDEX).max
        k = next(i for i, c in enumerate(corners) if abs(c) > limit)
        number = f_lines[int(np.searchsorted(np.cumsum(counts), k, side="right"))]
        raise ValueError(
            f"{path}: line {number}: vertex index {corners[k]} refers to no "
            f"vertex ({n_points} in the file)"
        ) from None
    counts = np.array(counts, dtype=INDEX)
    index, bad, face, seen = _obj_corners(written, counts, above, n_points)
    if bad.any():
        k = int(np.argmax(bad))
        number = f_lines[face[k]]
        raise ValueError(
            f"{path}: line {number}: vertex index {int(written[k])} refers to no "
            f"vertex ({int(seen[k])} v lines above it, {n_points} in the file)"
        )
    return index[fan_rows(counts)]


def write_obj(stream: BinaryIO, points: np.ndarray, triangles: np.ndarray) -> None:
    """OBJ ``v`` lines with every digit and ``f`` lines counting from 1."""
    stream.write(b"# written by geoml-math\n")
    stream.writelines(encoded_lines("v ", points))
    stream.writelines(encoded_lines("f ", triangles + 1))
