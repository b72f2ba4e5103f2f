"""DXF mesh entities written as text, without an ezdxf entity per face.

ezdxf writes the document around the entities (HEADER, TABLES, BLOCKS,
OBJECTS: :func:`skeleton`), with its handle seed moved past the handles the
entities take; the ENTITIES section is formatted here with NumPy, never a
Python object per tag: every coordinate as a plain decimal that reads back
as the same float64 (15 significant digits where they do, else 16 or 17;
``repr`` for the rare value outside 1e-8..1e14), each distinct point
formatted once, integers and hex handles digit by digit, each record cut
out of a matrix of text columns in one masked copy, a chunk of records at a
time.  The tags are those ezdxf writes for the same entity and DXF version
(3DFACE; MESH; POLYFACE as a POLYLINE with its VERTEX records and a SEQEND).
"""

from __future__ import annotations

import io
from collections.abc import Iterable, Iterator, Sequence
from typing import Any

import numpy as np

from geoml_math._numeric import FLOAT

__all__ = [
    "VERSIONS",
    "check_version",
    "check_layer_names",
    "skeleton",
    "entities",
    "handles_needed",
    "float_column",
    "int_column",
    "records",
]

#: The DXF versions written, by name and by $ACADVER.
VERSIONS = {
    "R12": "AC1009",
    "R2000": "AC1015",
    "R2004": "AC1018",
    "R2007": "AC1021",
    "R2010": "AC1024",
    "R2013": "AC1027",
    "R2018": "AC1032",
}


def check_version(dxfversion: str, kinds: Iterable[str]) -> str:
    """``dxfversion`` as a name ezdxf takes; ValueError naming it if it is
    none of :data:`VERSIONS` (or their ``AC10xx`` codes), or R12 with MESH."""
    codes = {v: k for k, v in VERSIONS.items()}
    if not isinstance(dxfversion, str) or (
        dxfversion.upper() not in VERSIONS and dxfversion.upper() not in codes
    ):
        raise ValueError(
            f"dxfversion must be one of {', '.join(map(repr, VERSIONS))} (or "
            f"their $ACADVER codes AC1009..AC1032), got {dxfversion!r}"
        )
    name = codes.get(dxfversion.upper(), dxfversion.upper())
    if name == "R12" and "mesh" in kinds:
        raise ValueError(
            "dxfversion 'R12' has no MESH entity (MESH needs R2000 or later): "
            "write entity='3dface' or 'polyface', or dxfversion='R2000' or later"
        )
    return name


def check_layer_names(names: Iterable[object]) -> None:
    """ValueError for a layer name that is not a non-empty string of
    printable characters ezdxf takes (a line break would inject tags)."""
    from ._ezdxf import ezdxf_module

    ezdxf_module()
    from ezdxf.lldxf.validator import is_valid_layer_name

    for name in names:
        if not isinstance(name, str) or not name:
            raise ValueError(f"layers must be non-empty strings, got {name!r}")
        if any(ord(c) < 32 or ord(c) == 127 for c in name):
            raise ValueError(
                f"layers: {name!r} holds a control character (a line break "
                "or the like), which no DXF layer name may hold"
            )
        if not is_valid_layer_name(name):
            raise ValueError(
                f"layers: {name!r} is not a valid DXF layer name (it may not "
                'hold any of <>/\\":;?*|=`)'
            )


def skeleton(
    dxfversion: str, layers: Iterable[str], handles: int
) -> tuple[str, str, int, str, str]:
    """ezdxf's text of an empty document holding ``layers`` whose handle
    seed is ``handles`` past its own; returns ``(head, tail, first handle,
    modelspace owner handle, encoding)``, the entities going between head
    and tail."""
    from ._ezdxf import ezdxf_module

    ezdxf = ezdxf_module()

    doc = ezdxf.new(dxfversion)
    for layer in layers:
        if layer not in doc.layers:
            doc.layers.add(layer)
    first = int(str(doc.entitydb.handles), 16)
    doc.entitydb.handles.reset(f"{first + handles:X}")
    owner = doc.modelspace().layout_key
    stream = io.StringIO()
    doc.write(stream)
    text = stream.getvalue()
    marker = "  0\nSECTION\n  2\nENTITIES\n"
    at = text.index(marker) + len(marker)
    return text[:at], text[at:], first, owner, doc.output_encoding


# --------------------------------------------------------------------------
# Text with NumPy: columns of (n, w) bytes, zero where a row's text is
# shorter; records cut out of them in one masked copy
# --------------------------------------------------------------------------

_P10 = 10.0 ** np.arange(23)
_L10 = np.longdouble(10) ** np.arange(19)
_EXTENDED = np.finfo(np.longdouble).nmant >= 63
#: x87 extended in 16 bytes, little-endian: the 64-bit mantissa first
_BITS = (
    _EXTENDED
    and np.dtype(np.longdouble).itemsize == 16
    and int(np.ones(1, dtype=np.longdouble).view(np.uint64)[0]) == 1 << 63
)
_CHUNK = 1 << 17  # records formatted at a time
_HEX = np.frombuffer(b"0123456789ABCDEF", dtype=np.uint8)
_U = np.uint64
_U10 = np.array([10**k for k in range(20)], dtype=np.uint64)


def _decimals(a: np.ndarray):
    """``|a|`` as ``mant / 10**frac`` (``1 <= frac <= 18``) that ``float()``
    and the fast reader read back as exactly ``a``; and the rows left to
    ``repr`` (``0 < |a| < 1e-4``, ``|a| >= 1e14``, or no such decimal).

    15 significant digits first: a mantissa below 2**53 and one division
    by an exact power of ten, checked in float64 (correctly rounded, as
    ``float()`` rounds the text).  Then 17: the mantissa from extended
    precision, checked as the reader parses it (an extended quotient
    exactly halfway between two float64s fails the check, so what passes is
    ``float()``'s rounding).
    """
    a = np.abs(a)
    mant = np.zeros(len(a), dtype=np.uint64)
    frac = np.ones(len(a), dtype=np.int64)
    zero = a == 0
    with np.errstate(divide="ignore"):
        exp = np.floor(np.log10(np.where(zero, 1.0, a))).astype(np.int64)
    todo = np.flatnonzero(~zero & (exp >= -4) & (exp < 14))
    for digits in (15, 17) if _EXTENDED else (15,):
        if todo.size == 0:
            break
        f = np.clip(digits - 1 - exp[todo], 1, 18)
        x = a[todo]
        if digits == 15:
            if not _short(x[:256], f[:256]).any():  # a sheet of full digits
                continue
            m = np.rint(x * _P10[f])
            ok = _short(x, f, m)
        else:
            p = _L10[f]
            m = np.rint(x.astype(np.longdouble) * p)
            ok = m < 1e18
            m[~ok] = 0
            back = m / p
            ok &= (back.astype(FLOAT) == x) & ~_halfway(back)
        hit = todo[ok]
        mant[hit], frac[hit] = m[ok].astype(np.uint64), f[ok]
        todo = todo[~ok]
    return mant, frac, np.flatnonzero(~zero & (mant == 0))


def _short(x, f, m=None) -> np.ndarray:
    """Whether ``x`` is ``m / 10**f`` read back exactly, ``m = rint(x *
    10**f)`` below 2**53 (Clinger's fast path: one correct rounding)."""
    m = np.rint(x * _P10[f]) if m is None else m
    return (m < 2**53) & (m / _P10[f] == x)


def _halfway(q: np.ndarray) -> np.ndarray:
    """Extended-precision ``q`` lying exactly halfway between two float64s
    (its low 11 mantissa bits 10000000000), where rounding it to float64
    may differ from rounding the exact quotient once."""
    if _BITS:
        return (q.view(np.uint64)[::2] & _U(0x7FF)) == _U(0x400)
    r = q.astype(FLOAT)
    toward = np.where(q > r, np.inf, -np.inf)
    half = (r.astype(np.longdouble) + np.nextafter(r, toward)) / 2
    return (q != r) & (q == half)


def _eight(v: np.ndarray) -> np.ndarray:
    """(n, 8) ASCII digits of ``v < 10**8`` (uint64), zero padded: all
    eight at once in the bytes of one uint64 (two groups of four, then
    pairs, then digits, each split by a multiply and a shift)."""
    hi = v // _U(10000)
    m = hi | ((v - hi * _U(10000)) << _U(32))
    top = ((m * _U(10486)) >> _U(20)) & _U(0x0000007F0000007F)  # // 100
    m = top | ((m - _U(100) * top) << _U(16))
    top = ((m * _U(103)) >> _U(10)) & _U(0x000F000F000F000F)  # // 10
    m = top | ((m - _U(10) * top) << _U(8))
    m += _U(0x3030303030303030)
    return m.view(np.uint8).reshape(-1, 8)


def _decimal_digits(v: np.ndarray, width: int) -> np.ndarray:
    """(n, width) ASCII digits of ``v < 10**min(width, 24)``, zero padded."""
    v = v.astype(np.uint64)
    groups = []
    for _ in range(-(-width // 8)):
        rest = v // _U(10**8)
        groups.append(_eight(v - rest * _U(10**8)))
        v = rest
    got = np.concatenate(groups[::-1], axis=1) if len(groups) > 1 else groups[0]
    return got[:, got.shape[1] - width :]


def int_column(v: np.ndarray, base: int = 10) -> np.ndarray:
    """Unsigned integers (below 10**18) as a text column (n, w): decimal,
    or upper-case hex for ``base=16``."""
    v = np.asarray(v).astype(np.uint64)
    width = len(np.base_repr(int(v.max(initial=0)), base))
    if base == 16:
        shifts = np.arange(4 * (width - 1), -1, -4, dtype=np.uint64)
        text = _HEX[(v[:, None] >> shifts) & _U(15)]
    else:
        text = _decimal_digits(v, width)
    lead = _U(base) ** np.arange(width - 1, 0, -1, dtype=np.uint64)
    text[:, : width - 1][v[:, None] < lead] = 0  # no leading zeros
    return text


def float_column(x: np.ndarray) -> list:
    """float64 as text that reads back exactly, as record parts (text
    columns and bytes): plain decimals from :func:`_decimals` (``-12.5``,
    ``6600000.0``, ``0.0``; trailing zeros gone, a digit kept on each side
    of the dot), ``repr`` for the rare value they leave."""
    mant, frac, odd = _decimals(x)
    lo, hi = int(frac.min(initial=1)), int(frac.max(initial=1))
    cut = _U10[lo] if lo == hi else _U10[frac]  # one power: a faster division
    whole = mant // cut
    part = mant - whole * cut
    rows = np.flatnonzero(part)
    keep = np.ones(len(x), dtype=np.int64)
    keep[rows] = frac[rows]
    while rows.size:  # trailing zeros go
        rows = rows[part[rows] % _U(10) == 0]
        part[rows] //= _U(10)
        keep[rows] -= 1
    wf = int(keep.max(initial=1))
    wi = len(str(int(whole.max(initial=0))))
    digits = _decimal_digits(whole, wi)
    lead = _U10[np.arange(wi - 1, 0, -1)]
    digits[:, : wi - 1][whole[:, None] < lead] = 0
    tail = _decimal_digits(part * _U10[wf - keep], wf)
    tail[np.arange(wf) >= keep[:, None]] = 0
    neg = np.signbit(x)
    parts = [digits, b".", tail]
    if neg.any():
        parts.insert(0, np.where(neg, np.uint8(45), np.uint8(0))[:, None])
    if odd.size == 0:
        return parts
    out = _matrix(len(x), parts)
    texts = [repr(v).encode("ascii") for v in x[odd].tolist()]
    out = np.pad(out, ((0, 0), (0, max(0, max(map(len, texts)) - out.shape[1]))))
    for i, t in zip(odd.tolist(), texts):
        out[i] = 0
        out[i, : len(t)] = np.frombuffer(t, dtype=np.uint8)
    return [out]


def _matrix(n: int, parts) -> np.ndarray:
    """The record parts side by side, (n, w): bytes (the same in every
    record), text columns (n, w), or lists of them."""
    flat, mats = list(parts), []
    while flat:
        p = flat.pop(0)
        if isinstance(p, list):
            flat[:0] = p
        elif isinstance(p, bytes):
            mats.append(np.broadcast_to(np.frombuffer(p, dtype=np.uint8), (n, len(p))))
        else:
            mats.append(p)
    return np.concatenate(mats, axis=1)


def records(n: int, parts: Sequence[Any]) -> bytes:
    """``n`` records, each the concatenation of ``parts`` (bytes the same in
    every record, text columns (n, w), or lists of them), zero bytes left
    out."""
    mat = _matrix(n, parts)
    return mat[mat != 0].tobytes()


# --------------------------------------------------------------------------
# Entities
# --------------------------------------------------------------------------


def _entity_head(kind, layer, r12, owner, sub, encoding) -> tuple[bytes, bytes]:
    """The tags of an entity before its handle, and after it."""
    if r12:
        after = f"\n  8\n{layer}\n"
    else:
        after = f"\n330\n{owner}\n100\nAcDbEntity\n  8\n{layer}\n"
        after += f"100\n{sub}\n" if sub else ""
    return f"  0\n{kind}\n  5\n".encode(), after.encode(encoding, errors="dxfreplace")


def handles_needed(kind: str, n_points: int, n_tri: int) -> int:
    """The handles a group of ``n_tri`` triangles on ``n_points`` takes."""
    if kind == "3dface":
        return n_tri
    if kind == "mesh":
        return 1
    return n_points + n_tri + 2  # POLYLINE, its VERTEXes, SEQEND


def entities(
    kind: str,
    points: np.ndarray,
    tris: np.ndarray,
    layer: str,
    r12: bool,
    owner: str,
    handle: int,
    encoding: str = "utf8",
) -> Iterator[bytes]:
    """The ENTITIES text of one group, as chunks of bytes: ``tris`` (m, 3)
    indexing ``points``, as 3DFACEs, one MESH or one POLYFACE, handles from
    ``handle`` on."""
    if kind == "3dface":
        return _faces(points, tris, layer, r12, owner, handle, encoding)
    if kind == "mesh":
        return _mesh(points, tris, layer, owner, handle, encoding)
    return _polyface(points, tris, layer, r12, owner, handle, encoding)


def _xyz(points) -> list[list]:
    return [float_column(np.ascontiguousarray(points[:, k])) for k in range(3)]


def _point_parts(cols, rows, codes=(10, 20, 30)):
    tags = [f" {c}\n".encode() for c in codes]
    return [p for t, c in zip(tags, cols) for p in (t, _rows(c, rows), b"\n")]


def _rows(parts: list, rows) -> list:
    return [p if isinstance(p, bytes) else p[rows] for p in parts]


def _faces(points, tris, layer, r12, owner, handle, encoding):
    before, after = _entity_head("3DFACE", layer, r12, owner, "AcDbFace", encoding)
    cols = _xyz(points)
    for lo in range(0, len(tris), _CHUNK):
        t = tris[lo : lo + _CHUNK]
        parts = [before, int_column(np.arange(handle + lo, handle + lo + len(t)), 16)]
        parts.append(after)
        for k, corner in enumerate((0, 1, 2, 2)):  # the fourth repeats the third
            parts += _point_parts(cols, t[:, corner], (10 + k, 20 + k, 30 + k))
        yield records(len(t), parts)


def _mesh(points, tris, layer, owner, handle, encoding):
    before, after = _entity_head("MESH", layer, False, owner, "AcDbSubDMesh", encoding)
    yield before + f"{handle:X}".encode() + after
    yield f" 71\n2\n 72\n0\n 91\n0\n 92\n{len(points)}\n".encode()
    for lo in range(0, len(points), _CHUNK):
        chunk = points[lo : lo + _CHUNK]
        yield records(len(chunk), _point_parts(_xyz(chunk), slice(None)))
    yield f" 93\n{4 * len(tris)}\n".encode()
    for lo in range(0, len(tris), _CHUNK):
        t = tris[lo : lo + _CHUNK]
        a, b, c = (int_column(t[:, k]) for k in range(3))
        parts = [b" 90\n3\n 90\n", a, b"\n 90\n", b, b"\n 90\n", c, b"\n"]
        yield records(len(t), parts)
    yield b" 94\n0\n 95\n0\n 90\n0\n"


def _polyface(points, tris, layer, r12, owner, handle, encoding):
    n, m = len(points), len(tris)
    me = f"{handle:X}"
    before, after = _entity_head(
        "POLYLINE", layer, r12, owner, "AcDbPolyFaceMesh", encoding
    )
    yield before + me.encode() + after
    yield b" 66\n1\n 10\n0.0\n 20\n0.0\n 30\n0.0\n 70\n64\n"
    yield f" 71\n{n}\n 72\n{m}\n".encode()
    vsub = "" if r12 else "AcDbVertex\n100\nAcDbPolyFaceMeshVertex"
    before, after = _entity_head("VERTEX", layer, r12, owner, vsub, encoding)
    for lo in range(0, n, _CHUNK):
        cols = _xyz(points[lo : lo + _CHUNK])
        k = len(points[lo : lo + _CHUNK])
        parts = [
            before,
            int_column(np.arange(handle + 1 + lo, handle + 1 + lo + k), 16),
        ]
        parts += [after, *_point_parts(cols, slice(None)), b" 70\n192\n"]
        yield records(k, parts)
    fsub = "" if r12 else "AcDbFaceRecord"
    before, after = _entity_head("VERTEX", layer, r12, owner, fsub, encoding)
    after += b" 10\n0.0\n 20\n0.0\n 30\n0.0\n 70\n128\n"
    first = handle + 1 + n
    for lo in range(0, m, _CHUNK):
        t = tris[lo : lo + _CHUNK] + 1
        k = len(t)
        parts = [before, int_column(np.arange(first + lo, first + lo + k), 16), after]
        for j in range(3):
            parts += [f" {71 + j}\n".encode(), int_column(t[:, j]), b"\n"]
        yield records(k, parts)
    before, after = _entity_head("SEQEND", layer, r12, me, "", encoding)
    yield before + f"{first + m:X}".encode() + after
