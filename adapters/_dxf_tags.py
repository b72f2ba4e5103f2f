"""The tag stream of an ASCII DXF file, and its numbers, read with NumPy.

The bytes of the file are scanned with NumPy, never a Python object per tag:
one newline scan splits the lines, the group codes are parsed in groups of
equal width (:func:`_parse_codes`), and every numeric value of the file is
parsed in masked passes (:func:`parse_floats`), rounded exactly as Python's
``float()`` rounds it.  :func:`scan_tags` gives the tag stream (or None for
what it does not read: a lone CR line ending, a group code that is not a
plain unsigned integer, no EOF tag); :func:`check_values` refuses a value
that does not parse as a number where the group code says there is one
(``6641874.7O655``, ``0x1p3``), naming the file, the line and the text.
"""

from __future__ import annotations

import math
import re

import numpy as np

from geoml_math._numeric import FLOAT, INDEX

__all__ = [
    "Tags",
    "Window",
    "scan_tags",
    "parse_floats",
    "parse_ints",
    "check_values",
    "where32",
    "FLOAT_CODES",
    "INT_CODES",
]

WINDOW = 40  # the widest value parsed by NumPy; wider ones go to float()
_MAX_DIGITS = 15  # below 2**53: the mantissa is exact in float64
#: 16 to 19 digits (what repr writes at mine-grid coordinates) go through
#: x87 extended precision where NumPy has it (a 64-bit mantissa).
_LONG_DIGITS = 19 if np.finfo(np.longdouble).nmant >= 63 else _MAX_DIGITS
_POW10 = 10.0 ** np.arange(23)

#: The group codes whose values are floating-point numbers.
FLOAT_CODES = np.zeros(1072, dtype=bool)
for _lo, _hi in ((10, 60), (110, 150), (210, 240), (460, 470), (1010, 1060)):
    FLOAT_CODES[_lo:_hi] = True

#: The group codes whose values are integers (ezdxf also takes a float there).
INT_CODES = np.zeros(1072, dtype=bool)
for _lo, _hi in (
    (60, 80),
    (90, 100),
    (160, 180),
    (270, 300),
    (370, 390),
    (400, 410),
    (420, 430),
    (440, 460),
    (1060, 1072),
):
    INT_CODES[_lo:_hi] = True

_NUMBER = re.compile(rb"[ \t]*[+-]?(?:\d+\.?\d*|\.\d+)(?:[eE][+-]?\d+)?[ \t]*")
_NONFINITE = re.compile(rb"[ \t]*[+-]?(?:nan|inf|infinity)[ \t]*", re.I)


class Window:
    """The bytes ``buf`` seen ``WINDOW`` at a time from each offset, zeros
    past the end, without a padded copy of the file: ``window[rows, :k]``
    gathers the first ``k`` bytes from each of the offsets ``rows``."""

    def __init__(self, buf: np.ndarray):
        n = len(buf)
        self.last = n - WINDOW  # the plain view's last row
        view = np.lib.stride_tricks.sliding_window_view
        self.view = view(buf, WINDOW) if n >= WINDOW else None
        self.lo = max(n - WINDOW, 0)
        tail = np.zeros(2 * WINDOW, dtype=np.uint8)
        tail[: n - self.lo] = buf[self.lo :]
        self.tail = view(tail, WINDOW)

    def __getitem__(self, key):
        rows, cols = key
        if self.view is None:
            return self.tail[rows - self.lo, cols]
        near = rows > self.last
        if not near.any():
            return self.view[rows, cols]
        out = self.view[np.minimum(rows, self.last), cols]
        out[near] = self.tail[rows[near] - self.lo, cols]
        return out


class Tags:
    """The tag stream of an ASCII DXF file, up to its EOF tag.

    Attributes
    ----------
    code : (t,) int64
        The group code of each tag.
    start, width : (t,) int64
        Where each tag's value line starts (byte offset) and its length
        without the line break.
    window : Window
        The file's bytes seen 40 at a time from each offset (zeros past
        the end): ``window[start, :k]`` gathers the values' first k bytes.
    """

    def __init__(self, buf, window, code, start, width):
        self.buf, self.window = buf, window
        self.code, self.start, self.width = code, start, width
        self.int_rows = self.int_values = None  # set by check_values

    def line(self, i: int) -> int:
        """The 1-based line number of tag ``i``'s value."""
        return 2 * int(i) + 2

    def text(self, i: int) -> bytes:
        s = int(self.start[i])
        return self.buf[s : s + int(self.width[i])].tobytes()

    def keys(self, rows: np.ndarray, size: int = 8) -> np.ndarray:
        """The values of ``rows`` as ``S{size}`` (longer ones cut: check
        their width), spaces around a code-0 value kept."""
        if rows.size == 0:
            return np.zeros(0, dtype=f"S{size}")
        m = self.window[self.start[rows], :size].copy()
        m[np.arange(size) >= self.width[rows][:, None]] = 0
        return m.view(f"S{size}").ravel()


def _parse_codes(win, start, width) -> np.ndarray | None:
    """Group codes: digits, spaces before them allowed; None if any is not."""
    code = np.empty(len(start), dtype=np.int32)
    counts = np.bincount(width, minlength=1)
    if counts[0] or len(counts) > 9:
        return None
    for k in np.flatnonzero(counts).tolist():
        rows = np.flatnonzero(width == k) if len(np.flatnonzero(counts)) > 1 else None
        m = win[start if rows is None else start[rows], :k]
        value = np.zeros(len(m), dtype=np.int32)
        digit = None
        for j in range(k):
            d = m[:, j] - np.uint8(48)
            now = d < 10
            if j == k - 1:
                ok = now.all()
            else:
                ok = (now | (d == np.uint8(240))).all()  # 240: a space
            if digit is not None:
                ok = ok and not (digit & ~now).any()  # no space after a digit
            if not ok:
                return None
            value *= 10
            value += np.where(now, d, 0)
            digit = now
        if rows is None:
            code[:] = value
        else:
            code[rows] = value
    return code


def scan_tags(content: bytes) -> Tags | None:
    """The tags of ASCII DXF ``content`` up to its EOF tag, or None.

    None for a lone CR line ending, a group code that is not a plain
    unsigned integer, or no ``0 EOF`` tag.
    """
    crlf = b"\r" in content
    if crlf and content.count(b"\r") != content.count(b"\r\n"):
        return None
    buf = np.frombuffer(content, dtype=np.uint8)
    win = Window(buf)
    ends = _line_ends(buf)
    if ends.dtype != np.int32 and _longest(ends) >= 2**31:
        return None  # a line of 2 GB: widths are int32
    n = len(ends) // 2
    if n == 0:
        return None
    code_end, value_end = ends[0 : 2 * n : 2], ends[1 : 2 * n : 2]
    code = np.empty(n, dtype=np.int32)
    step = 1 << 22  # tags at a time: the codes' scratch arrays stay small
    for lo in range(0, n, step):
        hi = min(lo + step, n)
        start = np.empty(hi - lo, dtype=ends.dtype)
        if lo == 0:
            start[0] = 0
            np.add(value_end[: hi - 1], 1, out=start[1:])
        else:
            np.add(value_end[lo - 1 : hi - 1], 1, out=start)
        cw = code_end[lo:hi] - start
        if crlf:  # the CR of a CRLF is no part of the line
            cw -= buf[np.clip(code_end[lo:hi] - 1, 0, len(buf) - 1)] == 13
        part = _parse_codes(win, start, cw)
        if part is None:
            return None
        code[lo:hi] = part
    value_start = code_end + 1
    vw = np.subtract(value_end, value_start, dtype=np.int32)  # a line < 2 GB
    if crlf:
        vw -= buf[np.clip(value_end - 1, 0, len(buf) - 1)] == 13
    del code_end, value_end, ends
    zero = np.flatnonzero((code == 0) & (vw >= 3))
    vals = win[value_start[zero], :8]
    # a code-0 value is stripped (ezdxf does): find "EOF" at any padding
    eof = zero[_stripped_equal(vals, vw[zero], b"EOF")]
    if eof.size == 0:
        return None
    t = int(eof[0]) + 1
    return Tags(buf, win, code[:t], value_start[:t], vw[:t])


def where32(mask: np.ndarray) -> np.ndarray:
    """``np.flatnonzero(mask)`` as int32 where that holds the indices (a
    4M block at a time: never an int64 index of the whole mask)."""
    if len(mask) >= 2**31:
        return np.flatnonzero(mask)
    step = 1 << 22
    parts = [
        np.flatnonzero(mask[lo : lo + step]).astype(np.int32) + np.int32(lo)
        for lo in range(0, len(mask), step)
    ]
    return np.concatenate(parts) if parts else np.zeros(0, dtype=np.int32)


def _longest(ends: np.ndarray) -> int:
    """The longest gap between line breaks, 4M at a time."""
    step = 1 << 22
    return max(
        int(np.diff(ends[lo : lo + step + 1]).max(initial=0))
        for lo in range(0, max(len(ends) - 1, 1), step)
    )


def _line_ends(buf: np.ndarray) -> np.ndarray:
    """The offsets of the line breaks of ``buf`` (and its end, if it does
    not end in one): int32 below 2 GB, found 32 MB at a time so that no
    mask or int64 index of the whole file is ever held."""
    small = len(buf) < 2**31 - WINDOW  # byte offsets in half the memory
    step = 1 << 25
    parts = []
    for lo in range(0, len(buf), step):
        at = np.flatnonzero(buf[lo : lo + step] == 10)
        at += lo
        parts.append(at.astype(np.int32) if small else at)
    ends = np.concatenate(parts) if parts else np.zeros(0, dtype=np.int32)
    if ends.size == 0 or ends[-1] != len(buf) - 1:  # no final line break
        ends = np.append(ends, np.array([len(buf)], dtype=ends.dtype))
    return ends


def _stripped_equal(m: np.ndarray, width: np.ndarray, word: bytes) -> np.ndarray:
    """Rows of ``m`` (values of ``width`` bytes) equal to ``word`` once
    surrounding spaces go; exact equality for the common unpadded case."""
    k = len(word)
    ok = width == k
    ok &= (m[:, :k] == np.frombuffer(word, np.uint8)).all(axis=1)
    last = np.clip(width - 1, 0, m.shape[1] - 1)
    padded = (m[:, 0] == 32) | (m[np.arange(len(m)), last] == 32)
    odd = np.flatnonzero(padded & (width != k) & (width < m.shape[1]))
    for i in odd:  # padded: rare, one at a time
        ok[i] = m[i, : width[i]].tobytes().strip() == word
    return ok


# --------------------------------------------------------------------------
# Numbers
# --------------------------------------------------------------------------


def parse_floats(tags: Tags, rows: np.ndarray, out: np.ndarray | None = None):
    """The values of tags ``rows`` as float64, as Python's ``float()`` reads
    them.

    Returns ``(values, nonfinite, bad)``: ``values`` (one per row; or
    ``out``, one per tag, with the rows' values written in); ``nonfinite``
    is True when some value is spelled ``nan`` or ``inf``; ``bad`` is the
    first row (tag number) whose value is not a number, or -1.  Plain
    decimals of up to 15 digits are parsed with NumPy (the digits as an
    exact integer, divided by an exact power of ten: one correctly rounded
    operation, Clinger's fast path), a million at a time; any other
    spelling goes through ``float()`` after a strict check.
    """
    values = np.empty(len(rows), dtype=FLOAT) if out is None else out
    at = np.arange(len(rows)) if out is None else rows  # where row i goes
    parts: list[np.ndarray] = []
    step = 1 << 20
    chunk = np.empty(min(step, len(rows)), dtype=FLOAT)
    for lo in range(0, len(rows), step):
        hi = min(lo + step, len(rows))
        parts.append(lo + _parse_chunk(tags, rows[lo:hi], chunk[: hi - lo]))
        values[at[lo:hi]] = chunk[: hi - lo]
    slow = np.concatenate(parts) if parts else np.zeros(0, dtype=INDEX)
    nonfinite, bad = False, -1
    for i in slow.tolist():
        text = tags.text(int(rows[i]))
        if _NUMBER.fullmatch(text):
            values[at[i]] = float(text)
            nonfinite |= not math.isfinite(values[at[i]])  # 1e999
        elif _NONFINITE.fullmatch(text):
            values[at[i]] = float(text)
            nonfinite = True
        else:
            bad = int(rows[i])
            break
    return values, nonfinite, bad


def _parse_chunk(tags: Tags, rows: np.ndarray, out: np.ndarray) -> np.ndarray:
    """Parse tags ``rows`` into ``out``; the positions left for ``float()``."""
    start, width = tags.start[rows], tags.width[rows]
    cols = int(min(width.max(initial=1), WINDOW))
    m = tags.window[start, :cols]
    dot = (m == 46) & (np.arange(cols) < width[:, None])
    p = np.where(dot.any(axis=1), dot.argmax(axis=1), width)
    sign = (m[:, 0] == 45) | (m[:, 0] == 43)
    # a value's shape: its width, where its dot is, whether it has a sign
    shape = (width * WINDOW + p) * 2 + sign
    shape[(width == 0) | (width >= WINDOW)] = 0
    counts = np.bincount(shape, minlength=1)
    left = [np.flatnonzero(shape == 0)] if counts[0] else []
    counts[0] = 0
    keys = np.flatnonzero(counts)
    for key in keys.tolist():
        sub = np.flatnonzero(shape == key) if len(keys) > 1 else np.arange(len(m))
        (k, pos), signed = divmod(key // 2, WINDOW), key % 2
        digits = [j for j in range(signed, k) if j != pos]
        frac = k - pos - 1 if pos < k else 0
        if not digits or len(digits) > _LONG_DIGITS:
            left.append(sub)
            continue
        mm = m[sub]
        if len(digits) > _MAX_DIGITS:
            left.append(_parse_long(mm, sub, digits, frac, signed, out))
            continue
        val = np.zeros(len(sub), dtype=FLOAT)
        bad = np.zeros(len(sub), dtype=bool)
        for j in digits:  # Horner: exact, every partial sum below 2**53
            d = mm[:, j] - np.uint8(48)
            bad |= d > 9
            val *= 10.0
            val += d
        if frac:
            val /= _POW10[frac]
        if signed:
            neg = mm[:, 0] == 45
            np.negative(val, out=val, where=neg)
        out[sub] = val
        if bad.any():
            left.append(sub[bad])
    return np.concatenate(left) if left else np.zeros(0, dtype=INDEX)


def _parse_long(mm, sub, digits, frac, signed, out) -> np.ndarray:
    """16 to 19 digits: the mantissa exact in uint64, divided by an exact
    power of ten in extended precision, then rounded to float64.  That second
    rounding can differ from one correct rounding only when the extended
    quotient lies exactly halfway between two float64s: those rows, and any
    with a non-digit, are returned for ``float()``."""
    val = np.zeros(len(sub), dtype=np.uint64)
    bad = np.zeros(len(sub), dtype=bool)
    for j in digits:
        d = mm[:, j] - np.uint8(48)
        bad |= d > 9
        val *= np.uint64(10)
        val += d
    q = val.astype(np.longdouble)
    if frac:
        q /= np.longdouble(10) ** frac  # exact: 10**19 < 2**64
    r = q.astype(FLOAT)
    toward = np.where(q > r, np.inf, -np.inf)
    half = (r.astype(np.longdouble) + np.nextafter(r, toward)) / 2
    bad |= (q != r) & (q == half)
    if signed:
        np.negative(r, out=r, where=mm[:, 0] == 45)
    out[sub] = r
    return sub[bad]


def check_values(path, tags: Tags) -> tuple[np.ndarray, bool]:
    """Parse every numeric value of ``tags``; ValueError naming the file,
    the line and the text of the first that is not a number.

    Integer group codes are held to the same rule (ezdxf reads a float
    there too), and ``nan`` or ``inf`` is not an integer.  Returns each
    tag's floating-point value (nan for a tag whose code is not a float
    code), and whether any of them is spelled ``nan`` or ``inf``.
    """
    code = tags.code
    big = code >= len(FLOAT_CODES)
    if big.any():
        code = np.minimum(code, len(FLOAT_CODES) - 1)
    rows = where32(FLOAT_CODES[code])
    fval = np.full(len(code), np.nan)
    fval, nonfinite, bad = parse_floats(tags, rows, out=fval)
    del rows
    irows = where32(INT_CODES[code])
    ivalues, _, ibad = parse_floats(tags, irows)
    tags.int_rows, tags.int_values = irows, ivalues  # for parse_ints
    odd = np.flatnonzero(~np.isfinite(ivalues))
    if odd.size:
        ibad = min(int(irows[odd[0]]), ibad) if ibad >= 0 else int(irows[odd[0]])
    if ibad >= 0 and (bad < 0 or ibad < bad):
        bad = ibad
    if bad >= 0:
        text = tags.text(bad).decode("latin-1")
        raise ValueError(
            f"{path}: line {tags.line(bad)}: group code {int(tags.code[bad])} "
            f"holds {text!r}, which is not a number"
        )
    return fval, nonfinite


def parse_ints(tags: Tags, rows: np.ndarray) -> np.ndarray | None:
    """The integers of tags ``rows`` (ezdxf's ``int()``, or ``int(float())``
    where that fails), or None if one is not a whole number."""
    if rows.size == 0:
        return np.zeros(0, dtype=INDEX)
    known = getattr(tags, "int_rows", None)
    if known is not None and known.size:  # parsed by check_values already
        at = np.minimum(np.searchsorted(known, rows), len(known) - 1)
        if (known[at] == rows).all():
            v = tags.int_values[at]
            if not ((v == np.floor(v)) & (np.abs(v) < 2**53)).all():
                return None
            return v.astype(INDEX)
    start, width = tags.start[rows], tags.width[rows]
    if width.min() < 1 or width.max() > 18:
        return None
    out = np.empty(len(rows), dtype=INDEX)
    for k in np.flatnonzero(np.bincount(width)).tolist():
        sel = np.flatnonzero(width == k)
        m = tags.window[start[sel], :k]
        d = m - np.uint8(48)
        digit = d < 10
        space = m == 32
        minus = m == 45
        lead = space | minus
        # spaces, at most one '-' just before the digits, digits to the end
        if not (digit | lead).all() or not digit[:, -1].all():
            return None
        if (np.maximum.accumulate(digit, axis=1) != digit).any():
            return None
        if (minus.sum(axis=1) > 1).any():
            return None
        first = digit.argmax(axis=1)
        if (minus & (np.arange(k) != (first - 1)[:, None])).any():
            return None
        d = np.where(digit, d, 0).astype(INDEX)
        val = d @ (10 ** np.arange(k - 1, -1, -1, dtype=INDEX))
        out[sel] = np.where(minus.any(axis=1), -val, val)
    return out
