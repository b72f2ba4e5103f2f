"""Mesh files other than DXF (OBJ, PLY, STL, OFF), and safe output.

Reading keeps the file's own vertices and faces, so nothing is merged or
reordered behind the caller's back.  OBJ, PLY and OFF are parsed here: every
vertex of the file becomes a point, in the file's order (unused ones too),
and every face its triangles, in the file's order, a polygon split in place
as a fan from its first corner (trimesh's loaders split an OBJ by material
and copy the vertices of each part, and put the triangles of a PLY or OFF
file's polygons after all of its triangles).  STL goes through trimesh
without processing (``process=False``): an STL file stores every triangle's
corners separately, so its vertices come back unwelded (three per triangle);
welding is the business of the functions that need it.

The text formats are read with NumPy, not line by line in Python: the bytes
are split into tokens and lines once, and all numbers of a kind are parsed in
one call.  An OBJ file with anything unusual (a continued line, odd
whitespace) goes through a plain line-by-line reader, which gives the same
result, errors included.

Writing keeps every coordinate to the last bit of its float64: OBJ and OFF
are written here with the shortest decimal that reads back as the same
float64 (Python's ``repr``), PLY binary with float64 coordinates, and STL
binary when float32 holds the coordinates exactly, else ASCII with every
digit.  The file goes to a temporary file in the destination's directory
which is then renamed over the destination (:func:`os.replace`), so an
interrupted or failed write leaves either the old file or nothing, never half
a file, and the file a mesh was read from is never overwritten.
"""

from __future__ import annotations

import contextlib
import io
import os
import re
import tempfile
import warnings
from collections.abc import Callable, Iterator
from pathlib import Path

import numpy as np

from geoml_math._numeric import FLOAT, INDEX
from geoml_math._validation import as_mesh, check_choice

__all__ = [
    "MESH_FORMATS",
    "mesh_format",
    "read_mesh",
    "write_mesh",
    "atomic_output",
    "check_not_source",
]

#: Formats read and written by :func:`read_mesh` / :func:`write_mesh`, by
#: lower-case file suffix.
MESH_FORMATS = ("obj", "ply", "stl", "off")


def mesh_format(path, format=None) -> str:
    """The lower-case format name of ``path``: its suffix unless given.

    Parameters
    ----------
    path : str or os.PathLike
        The file.
    format : str, optional
        One of ``"obj"``, ``"ply"``, ``"stl"``, ``"off"`` or ``"dxf"``,
        overriding the suffix.

    Returns
    -------
    format : str

    Examples
    --------
    >>> mesh_format("pit/shell.STL")
    'stl'
    >>> mesh_format("shell.txt", "obj")
    'obj'
    """
    choices = (*MESH_FORMATS, "dxf")
    if format is not None:
        return check_choice(str(format).lower(), "format", choices)
    suffix = Path(path).suffix.lower().lstrip(".")
    if suffix not in choices:
        listed = ", ".join(f".{c}" for c in choices)
        raise ValueError(
            f"{os.fspath(path)}: cannot tell the mesh format from the suffix "
            f"{Path(path).suffix!r}; expected one of {listed} (or pass format=)"
        )
    return suffix


def read_mesh(path, *, format=None) -> tuple[np.ndarray, np.ndarray]:
    """Read an OBJ, PLY, STL or OFF file as ``(points, triangles)``.

    Parameters
    ----------
    path : str or os.PathLike
        The file.
    format : str, optional
        ``"obj"``, ``"ply"``, ``"stl"`` or ``"off"``; by default the suffix.

    Returns
    -------
    points : (n, 3) ndarray of float64
        The file's vertices in the file's order, none merged or dropped (an
        STL file has three per triangle).  For OBJ, one point per ``v`` line,
        its first three numbers (a weight or colour after them is ignored);
        for PLY, the ``x``, ``y`` and ``z`` of the ``vertex`` element as
        their declared type holds them (``float`` is float32), other
        properties ignored; for OFF, the first three numbers of each vertex
        line (colours or normals after them are ignored).
    triangles : (m, 3) ndarray of int64
        Indices into ``points``.  For OBJ, PLY and OFF, the faces in the
        file's order, a polygon split in place as a fan: the face
        ``a b c d ...`` gives ``(a, b, c), (a, c, d), ...``.

    Raises
    ------
    FileNotFoundError
        If there is no such file.
    ValueError
        If the file is empty, cannot be parsed, holds no triangle, a face
        with fewer than three corners, non-finite coordinates or a face
        index with no vertex; the message names the file (and the line for
        OBJ and OFF, the face for PLY).

    See Also
    --------
    write_mesh, geoml_math.adapters._dxf.read_dxf

    Notes
    -----
    OBJ: only ``v`` and ``f`` lines are used: an ``f`` corner may be ``a``,
    ``a/t``, ``a//n`` or ``a/t/n`` (only ``a`` is kept), positive indices
    count from 1 and negative ones back from the last ``v`` line above the
    face.  ``usemtl``, ``mtllib``, ``g``, ``o``, ``s``, ``vt``, ``vn``, lines
    and curves are ignored, text from ``#`` to the end of a line is a
    comment, a line ending with ``\\`` (outside a comment) continues on the
    next, and a UTF-8 byte-order mark is skipped.  A face index with no
    vertex (0, beyond the last ``v`` line, or negative beyond the first)
    raises ValueError naming the line.

    PLY: ASCII, binary little- and big-endian.  The ``vertex`` element needs
    scalar ``x``, ``y`` and ``z`` properties (of any type, among any others);
    the ``face`` element a list property ``vertex_indices`` (or
    ``vertex_index``) of integers counting from 0.  Other elements and
    properties are skipped.  An ASCII file is read one element row a line
    (as every writer writes it) or, failing that, as one stream of numbers.

    OFF: an optional header keyword (``OFF``, ``COFF``, ``NOFF``, ``STOFF``,
    ...; ``4OFF``, ``nOFF`` and binary OFF are refused), a line
    ``vertices faces [edges]``, one vertex a line (numbers after the first
    three are ignored) and one face a line: its corner count, the corners
    counting from 0, and optionally a colour.  Text from ``#`` to the end of
    a line is a comment; blank lines are skipped.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> d = pathlib.Path(tempfile.mkdtemp())
    >>> text = "v 0 0 0\\nv 1 0 0\\nv 0 1 0\\nv 9 9 9\\nf 1 2 3\\n"
    >>> _ = (d / "t.obj").write_text(text)
    >>> points, triangles = read_mesh(d / "t.obj")
    >>> points.shape, triangles.tolist()
    ((4, 3), [[0, 1, 2]])

    Materials, groups and objects neither copy vertices nor reorder faces:

    >>> text = "v 0 0 0\\nv 1 0 0\\nv 0 1 0\\nv 1 1 0\\nusemtl a\\nf 1 2 3\\n"
    >>> text += "usemtl b\\nf 2 4 3\\nusemtl a\\nf -1 -3 -4 -2\\n"
    >>> _ = (d / "m.obj").write_text(text)
    >>> points, triangles = read_mesh(d / "m.obj")
    >>> points.shape, triangles.tolist()
    ((4, 3), [[0, 1, 2], [1, 3, 2], [3, 1, 0], [3, 0, 2]])

    An OFF file's quad stays where it is, fanned in place:

    >>> text = "OFF\\n5 3 0\\n0 0 0\\n1 0 0\\n1 1 0\\n0 1 0\\n2 2 0\\n"
    >>> text += "3 0 1 2\\n4 0 1 2 3\\n3 1 4 2\\n"
    >>> _ = (d / "q.off").write_text(text)
    >>> read_mesh(d / "q.off")[1].tolist()
    [[0, 1, 2], [0, 1, 2], [0, 2, 3], [1, 4, 2]]
    """
    path = Path(path)
    fmt = mesh_format(path, format)
    if fmt == "dxf":
        raise ValueError(f"{path}: read DXF files with read_dxf, not read_mesh")
    if not path.is_file():
        raise FileNotFoundError(f"{path}: no such file")
    if path.stat().st_size == 0:
        raise ValueError(f"{path}: the file is empty (0 bytes)")
    if fmt == "obj":
        points, triangles = _read_obj(path)
    elif fmt == "ply":
        points, triangles = _read_ply(path)
    elif fmt == "off":
        points, triangles = _read_off(path)
    else:
        points, triangles = _read_trimesh(path, fmt)
    if len(triangles) == 0:
        raise ValueError(f"{path}: holds no triangles (read as {fmt.upper()})")
    try:
        points, triangles = as_mesh(points, triangles)
    except ValueError as exc:
        raise ValueError(f"{path}: {exc}") from None
    return points, triangles


def _read_trimesh(path: Path, fmt: str) -> tuple[np.ndarray, np.ndarray]:
    """STL through trimesh, unprocessed."""
    import trimesh

    try:
        mesh = trimesh.load(str(path), file_type=fmt, process=False, force="mesh")
    except Exception as exc:  # trimesh raises many kinds on bad input
        raise ValueError(
            f"{path}: could not be read as {fmt.upper()} ({type(exc).__name__}: {exc})"
        ) from exc
    points = getattr(mesh, "vertices", None)
    faces = getattr(mesh, "faces", None)
    if points is None or faces is None or len(faces) == 0:
        return np.zeros((0, 3), dtype=FLOAT), np.zeros((0, 3), dtype=INDEX)
    return np.array(points, dtype=FLOAT), np.array(faces, dtype=INDEX)


# -- text scanning shared by OBJ, OFF and ASCII PLY ---------------------------

#: ASCII whitespace, as ``bytes.split`` and ``np.fromstring(sep=" ")`` see it.
_SPACE = np.zeros(256, dtype=bool)
_SPACE[[9, 10, 11, 12, 13, 32]] = True

#: Characters Python's ``str.split`` or ``str.splitlines`` treats as
#: whitespace or a line break beyond space, tab, CR and LF.  An OBJ file
#: holding one goes through the line-by-line reader, which decodes the text.
_ODD_SPACE = (
    "\x0b\x0c\x1c\x1d\x1e\x1f\x85\xa0\u1680\u2000\u2001\u2002\u2003\u2004"
    "\u2005\u2006\u2007\u2008\u2009\u200a\u2028\u2029\u202f\u205f\u3000"
)
_ODD_BYTES = [c.encode("ascii") for c in _ODD_SPACE if ord(c) < 128]
_ODD_UNICODE = re.compile("[" + "".join(c for c in _ODD_SPACE if ord(c) >= 128) + "]")


def _byte_set(chars: bytes) -> np.ndarray:
    table = np.zeros(256, dtype=bool)
    table[list(chars)] = True
    return table


#: What the fast OBJ reader lets through in ``v`` and ``f`` lines.
_DECIMAL = _byte_set(b"0123456789+-.eE \t\r\n")
_INTEGER = _byte_set(b"0123456789+- \t\r\n")


class _Tokens:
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
        space = _SPACE[a]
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


def _ranges(size: int, lo: np.ndarray, hi: np.ndarray) -> np.ndarray:
    """A boolean mask of ``size`` bytes, true in the disjoint ``[lo, hi)``."""
    step = np.zeros(size + 1, dtype=np.int8)
    step[lo] = 1
    step[hi] -= 1
    return np.cumsum(step[:-1], dtype=np.int8).view(bool)


def _blank_comments(a: np.ndarray) -> np.ndarray:
    """``a`` with every ``#`` and the rest of its line made spaces (a copy)."""
    a = a.copy()
    hashes = np.flatnonzero(a == 35)
    if hashes.size:
        breaks = np.flatnonzero((a == 10) | (a == 13))
        line = np.searchsorted(breaks, hashes)
        keep = np.ones(len(line), dtype=bool)
        np.not_equal(line[1:], line[:-1], out=keep[1:])
        ends = np.append(breaks, len(a))[line[keep]]
        a[_ranges(len(a), hashes[keep], ends)] = 32
    return a


def _numbers(text, count: int, dtype) -> np.ndarray | None:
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


def _bad_token(text: bytes) -> tuple[int, str]:
    """The byte offset and text of the first token of ``text`` that is not a
    number (or of the first token, if each is one on its own)."""
    for match in re.finditer(rb"\S+", text):
        if not _NUMBER.fullmatch(match.group()):
            return match.start(), match.group().decode("ascii", "replace")
    match = re.search(rb"\S+", text)
    return (
        (match.start(), match.group().decode("ascii", "replace")) if match else (0, "")
    )


def _whole(values: np.ndarray) -> np.ndarray | None:
    """``values`` as int64 when every one is a whole number, else None."""
    if values.dtype.kind in "iu":
        return values.astype(INDEX, copy=False)
    with np.errstate(invalid="ignore"):
        whole = values.astype(INDEX)
    return whole if np.array_equal(whole, values) else None


def _not_count(values: np.ndarray) -> int:
    """The first of ``values`` that is not a whole number from 0 up."""
    with np.errstate(invalid="ignore"):
        whole = values.astype(INDEX)
    return int(np.argmax((whole != values) | (whole < 0)))


def _fan_rows(counts: np.ndarray) -> np.ndarray:
    """Indices into the corners of faces with ``counts`` corners each (all
    corners one after another) of their fan triangles, face by face: the face
    ``a b c d ...`` gives ``(a, b, c), (a, c, d), ...``."""
    counts = np.asarray(counts, dtype=INDEX)
    starts = np.cumsum(counts) - counts  # each face's first corner
    if counts.size and (counts == counts[0]).all():
        k = int(counts[0])
        step = np.arange(1, k - 1)
        rows = np.empty((len(counts), k - 2, 3), dtype=INDEX)
        rows[:, :, 0] = starts[:, None]
        rows[:, :, 1] = starts[:, None] + step
        rows[:, :, 2] = starts[:, None] + step + 1
        return rows.reshape(-1, 3)
    fans = counts - 2
    tri_face = np.repeat(np.arange(len(counts)), fans)
    step = np.arange(len(tri_face)) - np.repeat(np.cumsum(fans) - fans, fans) + 1
    first = starts[tri_face]
    return np.column_stack([first, first + step, first + step + 1])


def _polygons(
    path, counts: np.ndarray, corners: np.ndarray, n_points: int, where: Callable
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
    return corners[_fan_rows(counts)]


def _list_items(pos: np.ndarray, k: np.ndarray, step: int) -> np.ndarray:
    """Positions of the items of lists starting at ``pos`` with ``k`` items
    of ``step`` units each, all lists one after another."""
    if k.size and (k == k[0]).all():
        return (pos[:, None] + step * np.arange(int(k[0]))).ravel()
    total = int(k.sum())
    within = np.arange(total) - np.repeat(np.cumsum(k) - k, k)
    return np.repeat(pos, k) + step * within


def _num(x) -> str:
    """A number as the file would write it: ``3``, ``1.5``."""
    x = float(x)
    return str(int(x)) if x.is_integer() and abs(x) < 1e16 else repr(x)


def _line_number(data: bytes, offset: int) -> int:
    return data.count(b"\n", 0, offset) + 1


# -- OBJ ----------------------------------------------------------------------


def _read_obj(path: Path) -> tuple[np.ndarray, np.ndarray]:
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
    coords = _table(v_text, int(is_v.sum()), FLOAT)
    if coords is None or coords.shape[1] < 3:
        return None
    faces = _face_skeleton(f_text + b"\n", int(is_f.sum()))
    if faces is None:
        f = np.frombuffer(f_text + b"\n", dtype=np.uint8).copy()
        f[np.concatenate([[0], np.flatnonzero(f == 10)[:-1] + 1])] = 32  # the "f"
        if not _strip_slashes(f):
            return None
        table = _table(f.tobytes(), int(is_f.sum()), INDEX)
        if table is None or table.shape[1] < 3:
            return None
        faces = table.ravel(), np.full(len(table), table.shape[1], dtype=INDEX)
    written, counts = faces
    above = np.cumsum(is_v)[is_f]
    index, bad, _, _ = _obj_corners(written, counts, above, len(coords))
    if bad.any():
        return None
    return np.ascontiguousarray(coords[:, :3]), index[_fan_rows(counts)]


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
    numbers = _numbers(text.translate(_FACE_NUMBERS), per_corner * corners, INDEX)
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


def _table(text: bytes, rows: int, dtype) -> np.ndarray | None:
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
    f[_ranges(len(f), slashes[first], stop[first])] = 32
    return True


def _obj_tokens(data: bytes) -> tuple[np.ndarray, np.ndarray] | None:
    """An OBJ file split into tokens and lines with NumPy: all ``v`` lines'
    numbers parsed in one call and all ``f`` lines' corners in another,
    whatever their counts, comments blanked and continued lines joined."""
    a = np.frombuffer(data + b"\n", dtype=np.uint8)
    if b"#" in data:
        a = _blank_comments(a)
    if (a == 92).any():
        a = a.copy() if not a.flags.writeable else a
        if not _join_continued(a):
            return None
    tokens = _Tokens(a)
    head = tokens.starts[tokens.first]  # each line's first token
    after = _SPACE[a[np.minimum(head + 1, len(a) - 1)]]
    is_v = (a[head] == ord("v")) & after
    is_f = (a[head] == ord("f")) & after
    ends = tokens.line_end(np.arange(len(head)), len(a) - 1) + 1

    def words(rows: np.ndarray) -> np.ndarray:
        # the rows' bytes after the keyword, each with its line break
        return a[_ranges(len(a), head[rows] + 1, ends[rows])]

    v_count = tokens.count[is_v] - 1
    f_count = tokens.count[is_f] - 1
    if (v_count < 3).any() or (f_count < 3).any():
        return None
    v_text = words(is_v)
    if not _DECIMAL[v_text].all():
        return None
    coords = _numbers(v_text, int(v_count.sum()), FLOAT)
    if coords is None:
        return None
    offset = np.cumsum(v_count) - v_count
    points = coords[offset[:, None] + np.arange(3)]
    f_text = words(is_f)
    if not _strip_slashes(f_text) or not _INTEGER[f_text].all():
        return None
    written = _numbers(f_text, int(f_count.sum()), INDEX)
    if written is None:
        return None
    above = np.cumsum(is_v)[is_f]
    index, bad, _, _ = _obj_corners(written, f_count, above, len(points))
    if bad.any():
        return None
    return points, index[_fan_rows(f_count)]


def _join_continued(a: np.ndarray) -> bool:
    """Join, in place, every line ending with a backslash (before any
    whitespace) to the next, as :func:`_obj_lines` does; False, leaving
    ``a`` as it was, when some backslash is not the end of its line."""
    slashes = np.flatnonzero(a == 92)
    breaks = np.flatnonzero((a == 10) | (a == 13))
    if slashes.size == 0:
        return True
    ends = np.append(breaks, len(a))[np.searchsorted(breaks, slashes)]
    solid = np.cumsum(~_SPACE[a], dtype=np.int64)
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
                bad = next(w for w in words[1:] if not _is_int(w.partition("/")[0]))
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
            if not all(_is_float(x) for x in xyz):
                raise ValueError(
                    f"{path}: line {number}: the coordinates {' '.join(xyz)!r} "
                    "are not numbers"
                ) from None
        raise
    return points, _fan(path, corners, counts, above, f_lines, len(points))


def _is_int(word: str) -> bool:
    try:
        int(word)
    except ValueError:
        return False
    return True


def _is_float(word: str) -> bool:
    try:
        float(word)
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
    return index[_fan_rows(counts)]


# -- OFF ----------------------------------------------------------------------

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


# -- PLY ----------------------------------------------------------------------

_PLY_TYPES = {
    "char": "i1",
    "int8": "i1",
    "uchar": "u1",
    "uint8": "u1",
    "short": "i2",
    "int16": "i2",
    "ushort": "u2",
    "uint16": "u2",
    "int": "i4",
    "int32": "i4",
    "uint": "u4",
    "uint32": "u4",
    "int64": "i8",
    "uint64": "u8",
    "float": "f4",
    "float32": "f4",
    "double": "f8",
    "float64": "f8",
}

_PLY_END = re.compile(rb"^end_header[ \t\r]*(?:\n|$)", re.M)


class _Element:
    """One PLY element: its name, row count and properties.

    ``props`` holds ``(name, count_type, type)`` per property, in order:
    ``count_type`` is None for a scalar and the list-length dtype for a list.
    """

    def __init__(self, name: str, count: int):
        self.name = name
        self.count = count
        self.props: list[tuple[str, np.dtype | None, np.dtype]] = []

    def find(self, names) -> tuple[str, np.dtype | None, np.dtype] | None:
        by_name = {p[0]: p for p in self.props}
        return next((by_name[n] for n in names if n in by_name), None)


def _ply_header(path, data: bytes) -> tuple[str, list[_Element], int]:
    """The PLY format, elements and the byte offset where the data begins."""
    if not re.match(rb"ply[ \t\r]*\n", data):
        raise ValueError(f"{path}: could not be read as PLY (no 'ply' first line)")
    end = _PLY_END.search(data)
    if end is None:
        raise ValueError(f"{path}: could not be read as PLY (no 'end_header' line)")
    fmt = None
    elements: list[_Element] = []
    header = data[: end.start()].decode("ascii", errors="replace").splitlines()
    for number, text in enumerate(header[1:], start=2):
        words = text.split()
        if not words or words[0] in ("comment", "obj_info"):
            continue
        bad = f"{path}: could not be read as PLY (header line {number}: {text!r})"
        if words[0] == "format":
            if len(words) != 3 or words[1] not in (
                "ascii",
                "binary_little_endian",
                "binary_big_endian",
            ):
                raise ValueError(bad)
            fmt = words[1]
        elif words[0] == "element":
            if len(words) != 3 or not words[2].isdigit():
                raise ValueError(bad)
            elements.append(_Element(words[1], int(words[2])))
        elif words[0] == "property" and elements:
            order = ">" if fmt == "binary_big_endian" else "<"
            if len(words) == 5 and words[1] == "list":
                count_type = _PLY_TYPES.get(words[2])
                item_type = _PLY_TYPES.get(words[3])
                if count_type is None or item_type is None or count_type[0] == "f":
                    raise ValueError(bad)
                elements[-1].props.append(
                    (
                        words[4],
                        np.dtype(order + count_type),
                        np.dtype(order + item_type),
                    )
                )
            elif len(words) == 3 and words[1] in _PLY_TYPES:
                elements[-1].props.append(
                    (words[2], None, np.dtype(order + _PLY_TYPES[words[1]]))
                )
            else:
                raise ValueError(bad)
        else:
            raise ValueError(bad)
    if fmt is None:
        raise ValueError(f"{path}: could not be read as PLY (no 'format' line)")
    return fmt, elements, end.end()


def _read_ply(path: Path) -> tuple[np.ndarray, np.ndarray]:
    """A PLY file: its vertex rows in order and its faces fanned in order."""
    data = path.read_bytes()
    fmt, elements, body = _ply_header(path, data)
    vertex = next((e for e in elements if e.name == "vertex"), None)
    if vertex is None:
        raise ValueError(f"{path}: could not be read as PLY (no vertex element)")
    xyz = [vertex.find([c]) for c in "xyz"]
    if any(p is None or p[1] is not None for p in xyz):
        raise ValueError(
            f"{path}: could not be read as PLY (the vertex element needs "
            "scalar x, y and z properties)"
        )
    face = next((e for e in elements if e.name == "face"), None)
    corner_prop = None
    if face is not None:
        corner_prop = face.find(["vertex_indices", "vertex_index"])
        if corner_prop is None or corner_prop[1] is None:
            raise ValueError(
                f"{path}: could not be read as PLY (the face element needs a "
                "list property vertex_indices or vertex_index)"
            )
        if corner_prop[2].kind not in "iu":
            raise ValueError(
                f"{path}: could not be read as PLY (face vertex indices of type "
                f"{corner_prop[2]}, not integers)"
            )
    wanted = [e for e in (vertex, face) if e is not None]
    last = max(elements.index(e) for e in wanted)
    reader = _PlyAscii if fmt == "ascii" else _PlyBinary
    rows = reader(path, data, body, fmt).read(elements[: last + 1])

    values, pos, _ = rows[elements.index(vertex)]
    with np.errstate(invalid="ignore", over="ignore"):  # NaN: as_mesh words it
        points = np.column_stack(
            [values.scalar(pos[p[0]], p[2]).astype(FLOAT) for p in xyz]
        )
    if face is None or face.count == 0:
        return points, np.zeros((0, 3), dtype=INDEX)
    values, pos, lengths = rows[elements.index(face)]
    name, count_type, item_type = corner_prop
    counts = lengths[name]
    corners = values.items(pos[name], counts, count_type, item_type)

    def where(i: int) -> str:
        return f"face {i} (counted from 0)"

    return points, _polygons(path, counts, corners, len(points), where)


class _Strided:
    """The positions ``start, start + stride, ...`` of ``n`` rows alike."""

    def __init__(self, start: int, stride: int, n: int):
        self.start, self.stride, self.n = start, stride, n

    def __add__(self, offset: int) -> _Strided:
        return _Strided(self.start + offset, self.stride, self.n)


def _at(pos) -> np.ndarray:
    """Positions as an array."""
    if isinstance(pos, _Strided):
        return pos.start + pos.stride * np.arange(pos.n, dtype=INDEX)
    return pos


class _PlyData:
    """The body of a PLY file, walked one element after another.

    An element's rows come back as ``(values, pos, lengths)``: ``pos`` maps
    each property to where it lies in each row (for a list, where its length
    lies), ``lengths`` each list property to its rows' list lengths, and
    ``values`` reads what lies there.  Positions count bytes (binary) or
    tokens (ASCII).
    """

    def __init__(self, path, data: bytes, body: int, fmt: str):
        self.path = path
        self.data = data
        self.body = body
        self.fmt = fmt

    def size(self, dtype: np.dtype) -> int:
        raise NotImplementedError

    def walk(self, element: _Element, start: int, limit: int, values):
        """Positions and list lengths of ``element``'s rows from ``start``:
        one layout for all rows when the first row's fits all, else row by
        row.  Returns ``(pos, lengths, end)``."""
        n = element.count
        props = element.props
        pos: dict[str, np.ndarray] = {}
        lengths: dict[str, np.ndarray] = {}
        if n == 0:
            for name, count_type, _ in props:
                pos[name] = np.zeros(0, dtype=INDEX)
                if count_type is not None:
                    lengths[name] = np.zeros(0, dtype=INDEX)
            return pos, lengths, start
        least = sum(self.size(c if c is not None else t) for _, c, t in props)
        if start + n * least > limit:  # even with every list empty
            raise self.truncated(element)
        # the first row's layout
        cursor = start
        offsets, first_lengths = [], {}
        for name, count_type, item_type in props:
            offsets.append(cursor - start)
            if count_type is None:
                cursor += self.size(item_type)
                continue
            k = int(values.counts(np.array([cursor]), count_type, element, 0)[0])
            first_lengths[name] = k
            cursor += self.size(count_type) + k * self.size(item_type)
        stride = cursor - start
        if start + n * stride <= limit:
            for (name, count_type, _), offset in zip(props, offsets):
                pos[name] = _Strided(start + offset, stride, n)
                if count_type is not None:
                    lengths[name] = values.counts(pos[name], count_type, element)
            if all((lengths[n_] == k).all() for n_, k in first_lengths.items()):
                return pos, lengths, start + n * stride
        return self.walk_rows(element, start, limit, values)

    def walk_rows(self, element: _Element, start: int, limit: int, values):
        """:meth:`walk` one row at a time, for lists of differing lengths."""
        props = element.props
        sizes = [
            (self.size(c) if c is not None else 0, self.size(t)) for _, c, t in props
        ]
        at: list[list[int]] = [[] for _ in props]
        ks: list[list[int]] = [[] for _ in props]
        one = values.count_reader(limit, element)
        cursor = start
        if len(props) == 1 and props[0][1] == np.dtype("u1") and self.fmt != "ascii":
            # the usual face element, a list alone: a tight loop
            data, step = self.data, sizes[0][1]
            at_, ks_ = at[0], ks[0]
            try:
                for _ in range(element.count):
                    at_.append(cursor)
                    k = data[cursor]
                    ks_.append(k)
                    cursor += 1 + k * step
            except IndexError:
                raise self.truncated(element) from None
            props = []
        for row in range(element.count if props else 0):
            for j, (_, count_type, _) in enumerate(props):
                at[j].append(cursor)
                count_size, item_size = sizes[j]
                if count_type is None:
                    cursor += item_size
                else:
                    k = one(cursor, count_type, row)
                    ks[j].append(k)
                    cursor += count_size + k * item_size
        if cursor > limit:
            raise self.truncated(element)
        props = element.props
        pos = {p[0]: np.array(at[j], dtype=INDEX) for j, p in enumerate(props)}
        lengths = {
            p[0]: np.array(ks[j], dtype=INDEX)
            for j, p in enumerate(props)
            if p[1] is not None
        }
        return pos, lengths, cursor

    def truncated(self, element: _Element) -> ValueError:
        return ValueError(
            f"{self.path}: could not be read as PLY (the data ends inside the "
            f"{element.name!r} element)"
        )

    def bad_length(self, element: _Element, row: int, got) -> ValueError:
        return ValueError(
            f"{self.path}: could not be read as PLY ({element.name} {row}: "
            f"the list length {_num(got)} is not a count)"
        )


class _BinaryValues:
    """Reads numbers of any type at byte offsets of a binary PLY body."""

    def __init__(self, owner: _PlyBinary):
        self.owner = owner
        self.raw = np.frombuffer(owner.data, dtype=np.uint8)

    def gather(self, pos, dtype: np.dtype) -> np.ndarray:
        """The ``dtype`` numbers at byte offsets ``pos`` (a view when strided)."""
        size = dtype.itemsize
        if isinstance(pos, _Strided):
            last = pos.start + (pos.n - 1) * pos.stride
            if pos.n and (pos.start < 0 or last + size > len(self.raw)):
                raise self.early()
            return np.ndarray(
                (pos.n,), dtype, self.raw, offset=pos.start, strides=(pos.stride,)
            )
        if pos.size and (pos.min() < 0 or pos.max() + size > len(self.raw)):
            raise self.early()
        if size == 1:
            return self.raw[pos].view(dtype)
        out = np.empty(len(pos), dtype=dtype)
        residue = pos % size
        for r in range(size) if pos.size else ():
            sel = residue == r
            if r == residue[0] and sel.all():
                sel = slice(None)
            elif not sel.any():
                continue
            view = np.frombuffer(
                self.raw, dtype=dtype, count=(len(self.raw) - r) // size, offset=r
            )
            out[sel] = view[(pos[sel] - r) // size]
            if isinstance(sel, slice):
                break
        return out

    def early(self) -> ValueError:
        return ValueError(
            f"{self.owner.path}: could not be read as PLY (the data ends early)"
        )

    def counts(self, pos, count_type, element, row=None) -> np.ndarray:
        k = self.gather(pos, count_type).astype(INDEX)
        if (k < 0).any():
            i = int(np.argmax(k < 0))
            raise self.owner.bad_length(element, i if row is None else row, k[i])
        return k

    def count_reader(self, limit: int, element: _Element):
        owner = self.owner
        data = owner.data
        order = "big" if owner.fmt == "binary_big_endian" else "little"

        def one(cursor: int, count_type: np.dtype, row: int) -> int:
            size = count_type.itemsize
            if cursor + size > limit:
                raise owner.truncated(element)
            if size == 1 and count_type.kind == "u":
                return data[cursor]
            k = int.from_bytes(
                data[cursor : cursor + size], order, signed=count_type.kind == "i"
            )
            if k < 0:
                raise owner.bad_length(element, row, k)
            return k

        return one

    def scalar(self, pos: np.ndarray, dtype: np.dtype) -> np.ndarray:
        return self.gather(pos, dtype).astype(dtype.newbyteorder("="))

    def items(self, pos, k, count_type, item_type) -> np.ndarray:
        size = item_type.itemsize
        pos = pos + count_type.itemsize
        if isinstance(pos, _Strided) and k.size and (k == k[0]).all():
            last = pos.start + (pos.n - 1) * pos.stride + int(k[0]) * size
            if pos.start < 0 or last > len(self.raw):
                raise self.early()
            view = np.ndarray(
                (pos.n, int(k[0])),
                item_type,
                self.raw,
                offset=pos.start,
                strides=(pos.stride, size),
            )
            return view.astype(INDEX).ravel()
        return self.gather(_list_items(_at(pos), k, size), item_type).astype(INDEX)


class _PlyBinary(_PlyData):
    def size(self, dtype: np.dtype) -> int:
        return dtype.itemsize

    def read(self, elements: list[_Element]):
        values = _BinaryValues(self)
        cursor = self.body
        out = []
        for element in elements:
            pos, lengths, cursor = self.walk(element, cursor, len(self.data), values)
            out.append((values, pos, lengths))
        return out


class _TokenValues:
    """Reads the numbers of an ASCII PLY body (parsed once) by token number."""

    def __init__(self, owner: _PlyAscii, values: np.ndarray):
        self.owner = owner
        self.values = values

    def counts(self, pos, count_type, element, row=None) -> np.ndarray:
        pos = _at(pos)
        if pos.size and pos.max() >= len(self.values):
            raise self.owner.truncated(element)
        k = _whole(self.values[pos])
        if k is None or (k < 0).any():
            got = self.values[pos]
            i = _not_count(got)
            raise self.owner.bad_length(element, i if row is None else row, got[i])
        return k

    def count_reader(self, limit: int, element: _Element):
        values = self.values

        def one(cursor: int, count_type: np.dtype, row: int) -> int:
            if cursor >= limit:
                raise self.owner.truncated(element)
            k = values[cursor]
            if k < 0 or k != int(k):
                raise self.owner.bad_length(element, row, k)
            return int(k)

        return one

    def scalar(self, pos: np.ndarray, dtype: np.dtype) -> np.ndarray:
        # the number as the declared type holds it: float is float32
        with np.errstate(invalid="ignore", over="ignore"):
            return self.values[_at(pos)].astype(dtype.newbyteorder("="))

    def items(self, pos, k, count_type, item_type) -> np.ndarray:
        got = self.values[_list_items(_at(pos) + 1, k, 1)]
        whole = _whole(got)
        if whole is None:
            j = _not_count(np.abs(got))
            raise ValueError(
                f"{self.owner.path}: could not be read as PLY (the vertex index "
                f"{_num(got[j])} is not a whole number)"
            )
        return whole


class _PlyAscii(_PlyData):
    def size(self, dtype: np.dtype) -> int:
        return 1

    def read(self, elements: list[_Element]):
        a = np.frombuffer(self.data, dtype=np.uint8, offset=self.body)
        self.a = a
        self.tokens = tokens = _Tokens(a)
        out = []
        row = 0  # the next element's first line, while rows are lines
        token = 0  # the next element's first token
        stream = None  # every number from ``token`` on, once rows are not lines
        for element in elements:
            got = self.by_lines(element, row) if stream is None else None
            if got is not None:
                out.append(got)
                row += element.count
                token = (
                    int(tokens.first[row])
                    if row < len(tokens.first)
                    else len(tokens.starts)
                )
                continue
            if stream is None:
                stream = _TokenValues(self, self.numbers(token, len(tokens.starts)))
                base = token
            pos, lengths, end = self.walk(
                element, token - base, len(stream.values), stream
            )
            out.append((stream, pos, lengths))
            token = base + end
        return out

    def numbers(self, lo: int, hi: int, integer: bool = False) -> np.ndarray:
        """The numbers of tokens ``lo`` to ``hi``, parsed in one call."""
        starts = self.tokens.starts
        b0 = int(starts[lo]) if lo < len(starts) else len(self.a)
        b1 = int(starts[hi]) if hi < len(starts) else len(self.a)
        text = self.a[b0:b1]
        got = _numbers(text, hi - lo, INDEX) if integer else None
        if got is None:
            got = _numbers(text, hi - lo, FLOAT)
        if got is None:
            at, bad = _bad_token(text.tobytes())
            number = _line_number(self.data, self.body + b0 + at)
            raise ValueError(
                f"{self.path}: could not be read as PLY (line {number}: "
                f"{bad!r} is not a number)"
            )
        return got

    def by_lines(self, element: _Element, row: int):
        """``element`` read one row a line from line ``row`` (of those holding
        tokens), all rows at once; None if its rows are not its lines."""
        tokens = self.tokens
        n = element.count
        if row + n > len(tokens.first):
            return None
        first = tokens.first[row : row + n]
        lo = int(first[0]) if n else 0
        hi = (
            int(tokens.first[row + n])
            if row + n < len(tokens.first)
            else len(tokens.starts)
        )
        if n == 0:
            lo = hi
        integer = all(t.kind in "iu" for _, _, t in element.props)
        values = _TokenValues(self, self.numbers(lo, hi, integer))
        cursor = first - lo
        end = cursor + tokens.count[row : row + n]
        pos: dict[str, np.ndarray] = {}
        lengths: dict[str, np.ndarray] = {}
        for name, count_type, _ in element.props:
            pos[name] = cursor
            if count_type is None:
                cursor = cursor + 1
                continue
            if (cursor >= end).any():
                return None
            k = _whole(values.values[cursor])
            if k is None or (k < 0).any():
                return None
            lengths[name] = k
            cursor = cursor + 1 + k
        if not np.array_equal(cursor, end):
            return None
        return values, pos, lengths


def check_not_source(path, source) -> None:
    """Refuse to write ``path`` when it is the file ``source`` was read from."""
    if source is None:
        return
    out, src = Path(path), Path(source)
    same = out.resolve() == src.resolve()
    if not same and out.exists() and src.exists():
        same = os.path.samefile(out, src)
    if same:
        raise ValueError(
            f"{out}: refusing to overwrite the input file; write to another path"
        )


@contextlib.contextmanager
def atomic_output(path, *, source=None) -> Iterator[Path]:
    """Yield a temporary path beside ``path``; rename it over ``path`` on success.

    Parameters
    ----------
    path : str or os.PathLike
        The destination.
    source : str or os.PathLike, optional
        The file the data was read from, which must not be overwritten.

    Yields
    ------
    tmp : pathlib.Path
        Write here.  It is removed if the block raises, and renamed to
        ``path`` (atomically, :func:`os.replace`) if it does not.
    """
    path = Path(path)
    check_not_source(path, source)
    directory = path.parent if str(path.parent) else Path(".")
    if not directory.is_dir():
        raise FileNotFoundError(f"{path}: the directory {directory} does not exist")
    fd, tmp = tempfile.mkstemp(
        prefix=f".{path.name}.", suffix=".part" + path.suffix, dir=directory
    )
    os.close(fd)
    tmp = Path(tmp)
    # mkstemp makes the file private (0600); give the output the permissions
    # a plain open() would: those of the file it replaces, else the umask's.
    try:
        mode = path.stat().st_mode & 0o7777
    except FileNotFoundError:
        umask = os.umask(0)
        os.umask(umask)
        mode = 0o666 & ~umask
    os.chmod(tmp, mode)
    try:
        yield tmp
        os.replace(tmp, path)
    finally:
        if tmp.exists():
            tmp.unlink()


def write_mesh(path, points, triangles, *, format=None, source=None) -> Path:
    """Write ``(points, triangles)`` as OBJ, PLY, STL or OFF, atomically.

    Parameters
    ----------
    path : str or os.PathLike
        The destination; replaced only once the whole file is written.
    points : (n, 3) array_like
        Vertex coordinates, written in order (STL stores corners per triangle)
        so that reading the file back gives the same float64 values, bit for
        bit.  OBJ and OFF are text with the shortest decimal that reads back
        as the same float64 (``repr``, up to 17 significant digits); PLY is
        binary with float64 coordinates; STL binary when float32 holds the
        coordinates exactly, else ASCII with every digit (binary STL is
        float32: half-metre steps at mine-grid coordinates).
    triangles : (m, 3) array_like of int
        Vertex indices.
    format : str, optional
        ``"obj"``, ``"ply"``, ``"stl"`` or ``"off"``; by default the suffix.
    source : str or os.PathLike, optional
        The file the mesh was read from: writing over it raises ValueError.

    Returns
    -------
    path : pathlib.Path

    See Also
    --------
    read_mesh, geoml_math.adapters._dxf.write_dxf

    Examples
    --------
    >>> import tempfile, pathlib
    >>> out = pathlib.Path(tempfile.mkdtemp()) / "tri.ply"
    >>> _ = write_mesh(out, [[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[0, 1, 2]])
    >>> read_mesh(out)[1].tolist()
    [[0, 1, 2]]
    """
    points, triangles = as_mesh(points, triangles)
    fmt = mesh_format(path, format)
    if fmt == "dxf":
        raise ValueError(f"{os.fspath(path)}: write DXF files with write_dxf")
    with atomic_output(path, source=source) as tmp:
        with open(tmp, "wb") as stream:
            if fmt == "ply":
                _write_ply(stream, points, triangles)
            elif fmt == "obj":
                _write_obj(stream, points, triangles)
            elif fmt == "off":
                _write_off(stream, points, triangles)
            else:
                _write_stl(stream, points, triangles)
    return Path(path)


def _write_ply(stream, points: np.ndarray, triangles: np.ndarray) -> None:
    """Binary little-endian PLY with float64 vertices (trimesh writes float32)."""
    header = (
        "ply\nformat binary_little_endian 1.0\ncomment written by geoml-math\n"
        f"element vertex {points.shape[0]}\n"
        "property double x\nproperty double y\nproperty double z\n"
        f"element face {triangles.shape[0]}\n"
        "property list uchar int vertex_indices\nend_header\n"
    )
    stream.write(header.encode("ascii"))
    stream.write(np.ascontiguousarray(points, dtype="<f8").tobytes())
    face = np.zeros(triangles.shape[0], dtype=[("n", "u1"), ("i", "<i4", (3,))])
    face["n"] = 3
    face["i"] = triangles
    stream.write(face.tobytes())


def _rows(prefix: str, rows: np.ndarray, chunk: int = 1 << 16) -> Iterator[bytes]:
    """``prefix`` and the row's values, one row a line, in encoded chunks.

    Floats are written as ``repr`` writes them: the shortest decimal that
    reads back as the same float64.
    """
    for start in range(0, len(rows), chunk):
        block = rows[start : start + chunk].tolist()
        text = "".join(prefix + " ".join(map(repr, row)) + "\n" for row in block)
        yield text.encode("ascii")


def _write_obj(stream, points: np.ndarray, triangles: np.ndarray) -> None:
    """OBJ ``v`` lines with every digit and ``f`` lines counting from 1."""
    stream.write(b"# written by geoml-math\n")
    stream.writelines(_rows("v ", points))
    stream.writelines(_rows("f ", triangles + 1))


def _write_off(stream, points: np.ndarray, triangles: np.ndarray) -> None:
    """OFF with every digit (trimesh writes ten decimals)."""
    stream.write(f"OFF\n{points.shape[0]} {triangles.shape[0]} 0\n".encode("ascii"))
    stream.writelines(_rows("", points))
    stream.writelines(_rows("3 ", triangles))


def _write_stl(stream, points: np.ndarray, triangles: np.ndarray) -> None:
    import trimesh

    mesh = trimesh.Trimesh(
        vertices=points, faces=triangles, process=False, validate=False
    )
    if not np.array_equal(points.astype(np.float32), points):
        # Binary STL is float32: 0.5 m steps at mine-grid coordinates.
        # Such coordinates go out as ASCII STL, which trimesh writes with
        # str(), the shortest decimal that reads back as the same float64.
        stream.write(trimesh.exchange.stl.export_stl_ascii(mesh).encode("ascii"))
        return
    mesh.export(file_obj=stream, file_type="stl")
