"""PLY files (ASCII and binary, either byte order): header and body parsing.

The header gives the elements and their properties (:func:`_ply_header`);
the body is walked one element after another (:class:`_PlyBinary`,
:class:`_PlyAscii`).  Every ``vertex`` row becomes a point, in the file's
order (unused ones too), and every ``face`` row its triangles, in the file's
order, a polygon split in place as a fan from its first corner.  Every error
names the file and the header line, data line or face at fault.
"""

from __future__ import annotations

import re
from pathlib import Path
from typing import BinaryIO, Literal

import numpy as np

from geoml_math._numeric import FLOAT, INDEX

from ._text import (
    Tokens,
    as_whole,
    as_written,
    bad_token,
    fan_polygons,
    first_not_count,
    line_number,
    list_items,
    parse_numbers,
)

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


def read_ply(path: Path) -> tuple[np.ndarray, np.ndarray]:
    """A PLY file: its vertex rows in order and its faces fanned in order."""
    data = path.read_bytes()
    fmt, elements, body = _ply_header(path, data)
    vertex = next((e for e in elements if e.name == "vertex"), None)
    if vertex is None:
        raise ValueError(f"{path}: could not be read as PLY (no vertex element)")
    found = [vertex.find([c]) for c in "xyz"]
    xyz = [p for p in found if p is not None and p[1] is None]
    if len(xyz) < 3:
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
    assert corner_prop is not None  # checked with the header
    name, count_type, item_type = corner_prop
    counts = lengths[name]
    corners = values.items(pos[name], counts, count_type, item_type)

    def where(i: int) -> str:
        return f"face {i} (counted from 0)"

    return points, fan_polygons(path, counts, corners, len(points), where)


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
        pos: dict[str, np.ndarray | _Strided] = {}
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
            f"the list length {as_written(got)} is not a count)"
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
        order: Literal["big", "little"] = (
            "big" if owner.fmt == "binary_big_endian" else "little"
        )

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
        return self.gather(list_items(_at(pos), k, size), item_type).astype(INDEX)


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
        k = as_whole(self.values[pos])
        if k is None or (k < 0).any():
            got = self.values[pos]
            i = first_not_count(got)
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
        got = self.values[list_items(_at(pos) + 1, k, 1)]
        whole = as_whole(got)
        if whole is None:
            j = first_not_count(np.abs(got))
            raise ValueError(
                f"{self.owner.path}: could not be read as PLY (the vertex index "
                f"{as_written(got[j])} is not a whole number)"
            )
        return whole


class _PlyAscii(_PlyData):
    def size(self, dtype: np.dtype) -> int:
        return 1

    def read(self, elements: list[_Element]):
        a = np.frombuffer(self.data, dtype=np.uint8, offset=self.body)
        self.a = a
        self.tokens = tokens = Tokens(a)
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
        got = parse_numbers(text, hi - lo, INDEX) if integer else None
        if got is None:
            got = parse_numbers(text, hi - lo, FLOAT)
        if got is None:
            at, bad = bad_token(text.tobytes())
            number = line_number(self.data, self.body + b0 + at)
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
            k = as_whole(values.values[cursor])
            if k is None or (k < 0).any():
                return None
            lengths[name] = k
            cursor = cursor + 1 + k
        if not np.array_equal(cursor, end):
            return None
        return values, pos, lengths


def write_ply(stream: BinaryIO, points: np.ndarray, triangles: np.ndarray) -> None:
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
