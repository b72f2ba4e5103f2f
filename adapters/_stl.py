"""STL files, binary and ASCII: every facet's three corners, in file order.

An STL file stores each triangle's corners on their own, so the points come
back three per triangle, facet after facet, never merged (welding is the
business of the functions that need it), and triangle ``k`` is
``(3k, 3k + 1, 3k + 2)``.  Both kinds are read with NumPy: a binary file as
one structured array over its 50-byte records, an ASCII file as one pass of
tokens whose numbers are parsed in one call
(:func:`._text.parse_numbers`).  Normals are read and ignored.  Every error
names the file and the line (ASCII) or the facet (binary) at fault.

Writing is binary (float32, 50 bytes a facet) when float32 holds every
coordinate exactly, else ASCII with the shortest decimal that reads back as
the same float64, so that a file written here reads back bit for bit.
"""

from __future__ import annotations

from collections.abc import Iterator
from pathlib import Path
from typing import BinaryIO

import numpy as np

from geoml_math._numeric import FLOAT, INDEX

from ._text import (
    SPACE,
    bad_token,
    byte_set,
    line_number,
    parse_numbers,
    range_mask,
)

__all__ = ["read_stl", "write_stl"]

#: One binary facet: its normal, its three corners and the attribute count.
_RECORD = np.dtype(
    [("normal", "<f4", (3,)), ("corners", "<f4", (3, 3)), ("attribute", "<u2")]
)
_HEADER = 84  # 80 bytes of text, then the facet count as uint32

#: The 21 tokens of one ASCII facet; None where a number stands.
_FACET = (
    (b"facet", b"normal", None, None, None, b"outer", b"loop")
    + (b"vertex", None, None, None) * 3
    + (b"endloop", b"endfacet")
)
#: Where each keyword stands in a facet.
_WORD_AT = {
    w: np.array([i for i, x in enumerate(_FACET) if x == w])
    for w in sorted({w for w in _FACET if w is not None})
}
#: Where a number stands in a facet: the normal's three, then the corners'.
_NUMBER_AT = np.array([i for i, w in enumerate(_FACET) if w is None])
#: How a number may start (``nan`` and ``inf`` parse, then are refused).
_NUMBER_START = byte_set(b"0123456789+-.nNiI")
_BOM = b"\xef\xbb\xbf"


def read_stl(path: Path) -> tuple[np.ndarray, np.ndarray]:
    """A binary or ASCII STL file's corners, three per facet, in file order.

    Parameters
    ----------
    path : pathlib.Path
        The file (not empty).

    Returns
    -------
    points : (3 m, 3) ndarray of float64
        Facet ``k``'s corners are rows ``3k, 3k + 1, 3k + 2``, as the file
        lists them: a binary file's float32 values converted exactly, an
        ASCII file's decimals as Python's ``float()`` parses them.
    triangles : (m, 3) ndarray of int64
        ``[[0, 1, 2], [3, 4, 5], ...]``.

    Raises
    ------
    ValueError
        Naming the file and the line (ASCII) or the facet, counted from 0
        (binary), and the text seen: a truncated file, a binary header whose
        facet count does not match the file's size, a facet with other than
        three vertices or out of the ``facet ... endfacet`` grammar, a value
        that does not parse, or a corner coordinate that is NaN or infinite
        (``1e400`` overflows to infinity).  Such a facet is never dropped.

    Notes
    -----
    A file is binary when its size is exactly ``84 + 50 n`` bytes for the
    count ``n`` in bytes 80-84 of its header, even if it starts with
    ``solid``; else ASCII if it starts with ``solid`` (after an optional
    UTF-8 byte-order mark and whitespace) and holds no NUL byte; else binary,
    and then the size must match the count.

    ASCII: any number of ``solid ... endsolid`` blocks, one after the other,
    each ``solid`` and ``endsolid`` on a line of its own with its name (any
    text, not checked) after it.  Between them, facets of the 21 tokens
    ``facet normal nx ny nz outer loop vertex x y z vertex x y z vertex x y z
    endloop endfacet``, split over lines in any way (one statement a line is
    usual).  Keywords match in any case; numbers are decimals as Python
    writes them (``1``, ``-2.5``, ``1.5E-014``), CR, LF and CRLF line ends
    alike.  The normal must parse as three numbers, but its values are
    ignored, however large or NaN: the corners alone define the facet.
    """
    data = path.read_bytes()
    if _looks_ascii(data):
        corners = _read_ascii(path, data)
    else:
        corners = _read_binary(path, data)
    m = corners.shape[0]
    return corners.reshape(3 * m, 3), np.arange(3 * m, dtype=INDEX).reshape(m, 3)


def _binary_count(data: bytes) -> int | None:
    """The header's facet count when it matches the size, else None."""
    if len(data) < _HEADER:
        return None
    n = int.from_bytes(data[80:84], "little")
    return n if len(data) == _HEADER + _RECORD.itemsize * n else None


def _looks_ascii(data: bytes) -> bool:
    if _binary_count(data) is not None:
        return False
    head = data[3:4099] if data.startswith(_BOM) else data[:4096]
    return head.lstrip()[:5].lower() == b"solid" and b"\0" not in data


def _read_binary(path: Path, data: bytes) -> np.ndarray:
    """(m, 3, 3) float64: the corners of a binary STL's facets."""
    size, record = len(data), _RECORD.itemsize
    if size < _HEADER:
        raise ValueError(
            f"{path}: {size} bytes is too short for a binary STL (its header "
            "alone is 84 bytes), and it does not start with 'solid' as an "
            "ASCII STL does"
        )
    n = int.from_bytes(data[80:84], "little")
    if _binary_count(data) is None:
        whole, extra = divmod(size - _HEADER, record)
        promised = f"the header says {n} facets ({_HEADER + record * n} bytes)"
        if whole < n:
            where = f"inside facet {whole}" if extra else f"after facet {whole - 1}"
            raise ValueError(
                f"{path}: truncated binary STL: {promised}, but the file has "
                f"{size} bytes and ends {where} (counted from 0)"
            )
        raise ValueError(
            f"{path}: {promised}, but the file has {size} bytes, room for "
            f"{whole} facets"
            + (f" and {extra} bytes more" if extra else "")
            + "; refusing to guess which is right"
        )
    corners = np.frombuffer(data, _RECORD, count=n, offset=_HEADER)["corners"]
    corners = corners.astype(FLOAT)
    bad = ~np.isfinite(corners).all(axis=(1, 2))
    if bad.any():
        k = int(np.argmax(bad))
        value = corners[k][~np.isfinite(corners[k])][0]
        raise ValueError(
            f"{path}: facet {k} (counted from 0, at byte {_HEADER + record * k}): "
            f"a corner coordinate is {value} (not finite); a facet with a NaN "
            "or infinite corner is refused, never dropped"
        )
    return corners


def _read_ascii(path: Path, data: bytes) -> np.ndarray:
    """(m, 3, 3) float64: the corners of an ASCII STL's facets."""
    if data.startswith(_BOM):
        data = data[3:]
    text = _AsciiStl(path, data)
    body = text.facet_tokens()
    numbers = body.reshape(-1, len(_FACET))[:, _NUMBER_AT].ravel()
    values = text.parse(numbers).reshape(-1, 4, 3)
    corners = values[:, 1:]
    bad = ~np.isfinite(corners)
    if bad.any():
        j = int(np.argmax(bad.reshape(len(corners), 9).any(axis=1)))
        c = int(np.argmax(bad[j].ravel()))
        token = int(numbers.reshape(-1, 12)[j, 3 + c])
        raise ValueError(
            f"{path}: {text.where(token)}: the corner coordinate "
            f"{text.token(token)!r} is not finite (NaN, or infinite: beyond "
            f"float64's {np.finfo(FLOAT).max:.6g}); a facet with a NaN or "
            "infinite corner is refused, never dropped"
        )
    return np.ascontiguousarray(corners)


class _AsciiStl:
    """The tokens of an ASCII STL file and its ``solid`` blocks.

    ``starts`` and ``stops`` bound every token (``a[starts[i]:stops[i]]``,
    a token being a run of bytes other than ASCII whitespace).  ``heads``
    are the tokens ``solid`` and ``endsolid`` that begin a line, in order,
    ``kinds`` says which (1 and 2) and ``head_stops`` where each such line's
    tokens end (its name is the rest of the line).
    """

    def __init__(self, path: Path, data: bytes):
        self.path, self.data = path, data
        self.a = a = np.frombuffer(data + b"\n", dtype=np.uint8)
        space = SPACE[a]
        change = np.flatnonzero(space[1:] != space[:-1]) + 1
        if not space[0]:
            change = np.concatenate([[0], change])
        self.starts, self.stops = change[0::2], change[1::2]
        self._find_heads()

    def _find_heads(self) -> None:
        a, starts, stops = self.a, self.starts, self.stops
        length, first = stops - starts, a[starts] | 0x20
        maybe = np.flatnonzero(
            ((length == 5) & (first == ord("s")))
            | ((length == 8) & (first == ord("e")))
        )
        kinds = np.zeros(len(maybe), dtype=np.int8)
        kinds[self.is_word(maybe, b"solid")] = 1
        kinds[self.is_word(maybe, b"endsolid")] = 2
        heads, kinds = maybe[kinds > 0], kinds[kinds > 0]
        breaks = np.flatnonzero((a == 10) | (a == 13))
        before = np.searchsorted(breaks, starts[heads])
        gap = np.searchsorted(breaks, stops[np.maximum(heads - 1, 0)])
        on_own_line = (heads == 0) | (before > gap)
        heads, kinds = heads[on_own_line], kinds[on_own_line]
        line_end = np.append(breaks, len(a))[before[on_own_line]]
        self.heads, self.kinds = heads, kinds
        self.head_stops = np.searchsorted(starts, line_end)

    def is_word(self, idx: np.ndarray, word: bytes) -> np.ndarray:
        """Whether the tokens ``idx`` are ``word``, in any case."""
        a, starts = self.a, self.starts[idx]
        ok = self.stops[idx] - starts == len(word)
        last = len(a) - 1
        for j, char in enumerate(word):
            ok &= (a[np.minimum(starts + j, last)] | 0x20) == char
        return ok

    def token(self, i: int) -> str | None:
        """The text of token ``i``; None past the last (the end of the file)."""
        if i >= len(self.starts):
            return None
        text = self.a[self.starts[i] : self.stops[i]].tobytes()
        return text.decode("utf-8", "replace")

    def where(self, i: int) -> str:
        offset = int(self.starts[i]) if i < len(self.starts) else len(self.data)
        return f"line {line_number(self.data, offset)}"

    def facet_tokens(self) -> np.ndarray:
        """The index of every facet token, in order, 21 a facet; the earliest
        departure from the grammar raises ValueError naming its line."""
        n = len(self.starts)
        errors = [self._header_error()]
        end = errors[0][0] if errors[0] else n  # read up to a misplaced head
        ok = self.heads < end
        heads, stops = self.heads[ok], self.head_stops[ok]
        opens = stops[0::2]  # where each solid's facets start, and end:
        closes = np.append(heads[1::2], end)[: len(opens)]
        outside_lo = np.concatenate([[0], stops[1::2]])[: len(heads) // 2 + 1]
        outside_hi = np.append(heads[0::2], end)[: len(outside_lo)]
        errors.append(self._outside_error(outside_lo, outside_hi))
        sizes = closes - opens
        body = np.flatnonzero(range_mask(n, opens, closes))
        if (sizes % len(_FACET) == 0).all():
            errors.append(self._aligned_error(body.reshape(-1, len(_FACET))))
        else:
            pos = np.arange(len(body)) - np.repeat(np.cumsum(sizes) - sizes, sizes)
            errors.append(self._grammar_error(body, pos % len(_FACET)))
            errors.append(self._unfinished_error(closes, sizes))
        if len(heads) % 2 and errors[0] is None:
            opened = self.where(int(heads[-1]))
            errors.append((n, f"the solid opened on {opened} has no 'endsolid'"))
        found = [e for e in errors if e is not None]
        if found:
            at, message = min(found, key=lambda e: e[0])
            if at == n:
                message += " (the file is truncated?)"
            raise ValueError(f"{self.path}: {self.where(at)}: {message}")
        return body

    def _header_error(self) -> tuple[int, str] | None:
        """``solid`` and ``endsolid`` lines that do not alternate."""
        kinds = self.kinds
        wrong = kinds != np.arange(len(kinds)) % 2 + 1
        if not wrong.any():
            return None
        i = int(np.argmax(wrong))
        at = int(self.heads[i])
        if kinds[i] == 1:
            opened = self.where(int(self.heads[i - 1]))
            return at, f"'solid' inside the solid opened on {opened} (no 'endsolid')"
        return at, "'endsolid' with no solid open"

    def _outside_error(self, lo, hi) -> tuple[int, str] | None:
        """Tokens before the first ``solid``, between solids or after."""
        stray = hi > lo
        if not stray.any():
            return None
        at = int(lo[np.argmax(stray)])
        if at == len(self.starts):  # nothing at all
            return at, "expected 'solid', got the end of the file"
        return at, f"expected 'solid', got {self.token(at)!r}"

    def _aligned_error(self, facets: np.ndarray) -> tuple[int, str] | None:
        """The first token of ``facets`` (m, 21) not what the grammar wants."""
        bad = np.zeros(facets.shape, dtype=bool)
        for p, word in enumerate(_FACET):
            column = facets[:, p]
            if word is None:
                bad[:, p] = ~_NUMBER_START[self.a[self.starts[column]]]
            else:
                bad[:, p] = ~self.is_word(column, word)
        if not bad.any():
            return None
        k = int(np.argmax(bad.ravel()))
        at = int(facets.ravel()[k])
        return at, _expected(k % len(_FACET), self.token(at))

    def _grammar_error(self, body, pos) -> tuple[int, str] | None:
        """The first token ``body`` not what the grammar wants at ``pos``."""
        bad = np.zeros(len(body), dtype=bool)
        for word, at in _WORD_AT.items():
            here = np.flatnonzero(np.isin(pos, at))
            bad[here] = ~self.is_word(body[here], word)
        numbers = np.flatnonzero(np.isin(pos, _NUMBER_AT))
        bad[numbers] = ~_NUMBER_START[self.a[self.starts[body[numbers]]]]
        if not bad.any():
            return None
        k = int(np.argmax(bad))
        return int(body[k]), _expected(int(pos[k]), self.token(int(body[k])))

    def _unfinished_error(self, closes, sizes) -> tuple[int, str]:
        """The first solid whose last facet is cut short by its end."""
        short = sizes % len(_FACET) != 0
        k = int(np.argmax(short))
        at = int(closes[k])
        return at, _expected(int(sizes[k] % len(_FACET)), self.token(at))

    def parse(self, numbers: np.ndarray) -> np.ndarray:
        """The tokens ``numbers`` (in order) parsed as float64, in one call."""
        run = np.ones(len(numbers), dtype=bool)  # runs of adjacent tokens
        np.not_equal(numbers[1:], numbers[:-1] + 1, out=run[1:])
        first, last = numbers[run], numbers[np.append(run[1:], True)]
        # each run's bytes and the space after it (whitespace within a run)
        keep = range_mask(len(self.a), self.starts[first], self.stops[last] + 1)
        text = self.a[keep]
        values = parse_numbers(text, len(numbers), FLOAT)
        if values is not None:
            return values
        offset, seen = bad_token(text.tobytes())
        line = line_number(self.data, int(np.flatnonzero(keep)[offset]))
        raise ValueError(f"{self.path}: line {line}: {seen!r} is not a number")


def _expected(pos: int, seen: str | None) -> str:
    """What the facet grammar wants at ``pos``, and what it got (None: the
    end of the file)."""
    want = _FACET[pos]
    what = "a number" if want is None else repr(want.decode())
    got = "the end of the file" if seen is None else repr(seen)
    message = f"expected {what}, got {got}"
    if want in (b"vertex", b"endloop") and str(seen).lower() in ("vertex", "endloop"):
        message += " (a facet has exactly three vertices)"
    return message


def write_stl(stream: BinaryIO, points: np.ndarray, triangles: np.ndarray) -> None:
    """Binary STL when float32 holds every coordinate exactly, else ASCII.

    Parameters
    ----------
    stream : binary file object
    points : (n, 3) ndarray of float64
    triangles : (m, 3) ndarray of int64

    Notes
    -----
    Binary STL is float32, half-metre steps at mine-grid coordinates; ASCII
    STL is written with ``repr``, the shortest decimal that reads back as
    the same float64.  The normals are the unit normals of the corners as
    written (zero for a degenerate facet); the binary header is
    ``written by geoml-math`` and every attribute count 0.
    """
    corners = points[triangles]
    normals = _unit_normals(corners)
    with np.errstate(over="ignore"):  # beyond float32: inf, so ASCII
        single = corners.astype(np.float32)
    if np.array_equal(single, corners):
        records = np.zeros(len(triangles), dtype=_RECORD)
        records["normal"] = normals
        records["corners"] = corners
        stream.write(b"written by geoml-math".ljust(80, b" "))
        stream.write(np.uint32(len(triangles)).astype("<u4").tobytes())
        stream.write(records.tobytes())
        return
    stream.writelines(_ascii_lines(normals, corners))


def _unit_normals(corners: np.ndarray) -> np.ndarray:
    """(m, 3): each facet's unit normal, zero where it has none."""
    with np.errstate(all="ignore"):
        cross = np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])
        normals = cross / np.linalg.norm(cross, axis=1, keepdims=True)
    normals[~np.isfinite(normals).all(axis=1)] = 0.0
    return normals


def _ascii_lines(normals, corners, chunk: int = 1 << 15) -> Iterator[bytes]:
    """An ASCII STL of one solid, in encoded chunks of facets."""
    yield b"solid geoml-math\n"
    for start in range(0, len(corners), chunk):
        rows = np.concatenate(
            [
                normals[start : start + chunk],
                corners[start : start + chunk].reshape(-1, 9),
            ],
            axis=1,
        ).tolist()
        yield "".join(
            "facet normal {!r} {!r} {!r}\n outer loop\n"
            "  vertex {!r} {!r} {!r}\n  vertex {!r} {!r} {!r}\n"
            "  vertex {!r} {!r} {!r}\n endloop\nendfacet\n".format(*row)
            for row in rows
        ).encode("ascii")
    yield b"endsolid geoml-math\n"
