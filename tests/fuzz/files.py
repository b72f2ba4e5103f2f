"""Mutated and hostile files for the readers and the command.

*Mutated* files start from a valid one (written by the library, or a small
fixture) and are damaged one to three times: truncated, bits flipped, lines
swapped, dropped or doubled, a count that lies (off by one, or a huge
claim), a number that does not parse (``6641874.7O655``, ``0x1p3``,
``1_0``, ...) or an extreme one, control characters, mixed line endings, a
byte-order mark, invalid UTF-8, the file twice.  Nothing is known of the
answer: a mutated file is read or refused, and where it is read a second
reader must read the same (ezdxf's path against the fast DXF path; trimesh
for STL, OBJ, PLY and OFF where it answers the same question).

*Hostile* files are built with a known answer: a block that INSERTs itself,
chains of INSERTs 1 to 40 deep, fan-outs that claim 10**2 to 10**8 faces,
MINSERT grids, a MESH face that claims more corners than follow, many
layers, layer names holding terminal control sequences, a coordinate
written ``6641874.7O655`` (must be an error: read as any number it is a
silent repair), several solids in one STL, NaN and 1e400 corners, lying
counts in PLY, OFF and binary STL headers, OBJ indices 0, negative, far out
of range.  Their expected outcome is a number of triangles, or an error.

The oracle for a reader: a ValueError / TypeError whose message names the
file, or arrays that are finite, index in range, agree with the expected
count and with the second reader; never a hang, never another exception,
never the file changed.  For the command, :mod:`tests.fuzz.cli`.
"""

from __future__ import annotations

import os
import re
from dataclasses import dataclass
from functools import cache
from pathlib import Path
from typing import Any

import numpy as np

from tests.fuzz.core import Case, Outcome, classify_exception, file_digest, guarded

ROOT = Path(__file__).resolve().parents[2]
FIXTURES = ROOT / "fixtures"
FORMATS = ("dxf", "stl", "obj", "ply", "off")

BAD_NUMBERS = (
    b"6641874.7O655",
    b"0x1p3",
    b"1_0",
    b"1_000.5",
    b"1,5",
    b"1.2.3",
    b"--1",
    b"+-1",
    b"1e",
    b"e5",
    b".",
    b"-",
    "\u0661\u0662".encode(),  # Arabic-Indic digits, which float() reads
    b"1.0\x00",
    b"0b101",
    b"12 34",
    b"1e999",
    b"nan",
    b"-inf",
)
EXTREME_NUMBERS = (
    b"1e308",
    b"-1e308",
    b"1.7976931348623157e308",
    b"1e-320",
    b"4.9e-324",
    b"-0.0",
    b"123456789012345678901234567890",
)
CONTROL = (
    b"\x1b]0;pwned\x07",
    b"\x1b[31mRED\x1b[0m",
    b"\x00",
    b"\x7f",
    b"\xc2\x9b31m",
    b"\x08\x08",
    b"\r",
)


# --- bases: valid files ----------------------------------------------------------


def _pyramid(shift=0.0):
    pts = np.array(
        [[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [0.5, 0.5, 1]], dtype=float
    )
    tri = np.array([[0, 2, 1], [0, 3, 2], [0, 1, 4], [1, 2, 4], [2, 3, 4], [3, 0, 4]])
    return pts * 10.0 + shift, tri


@cache
def bases(fmt: str) -> tuple[bytes, ...]:
    """Valid files of ``fmt``: written by the library, and small fixtures."""
    import tempfile

    from geoml_math.adapters import write_dxf, write_mesh

    out = []
    with tempfile.TemporaryDirectory() as tmp:
        tmp = Path(tmp)
        for k, shift in enumerate((0.0, 6641874.712345)):
            pts, tri = _pyramid(shift)
            if fmt == "dxf":
                for entity, version in (
                    ("3dface", "R12"),
                    ("mesh", "R2000"),
                    ("polyface", "R2013"),
                    ("3dface", "R2018"),
                ):
                    layers = np.array(["A", "B", "A", "B", "C", "C"])
                    path = tmp / f"{k}{entity}{version}.dxf"
                    write_dxf(
                        path, pts, tri, entity=entity, layers=layers, dxfversion=version
                    )
                    out.append(path.read_bytes())
            else:
                path = write_mesh(tmp / f"{k}.{fmt}", pts, tri)
                out.append(path.read_bytes())
    out += [p.read_bytes() for p in _fixture_bases(fmt)]
    out += list(_hand_written(fmt))
    return tuple(out)


def _fixture_bases(fmt):
    names = {
        "dxf": [
            "constructed/pyramid_mesh.dxf",
            "constructed/sheet_two_layers.dxf",
            "real/Fault.dxf",
        ],
        "stl": [
            "real/7_8ths_cube.stl",
            "real/shared.STL",
            "real/multibody.stl",
            "real/soup.stl",
        ],
        "obj": [
            "constructed/cube_hole.obj",
            "real/joined_tetrahedra.obj",
            "constructed/cubes_touching.obj",
        ],
        "ply": [],
        "off": [],
    }[fmt]
    return [FIXTURES / n for n in names if (FIXTURES / n).is_file()]


def _hand_written(fmt):
    if fmt == "ply":
        yield (
            b"ply\nformat ascii 1.0\ncomment a quad and a triangle\nelement vertex 5\n"
            b"property float x\nproperty float y\nproperty float z\n"
            b"element face 2\nproperty list uchar int vertex_indices\nend_header\n"
            b"0 0 0\n1 0 0\n1 1 0\n0 1 0\n0.5 0.5 1\n4 0 1 2 3\n3 0 1 4\n"
        )
        yield (
            b"ply\nformat binary_big_endian 1.0\nelement vertex 3\n"
            b"property double x\nproperty double y\nproperty double z\n"
            b"element face 1\nproperty list uchar int vertex_indices\nend_header\n"
            + np.array([0, 0, 0, 1, 0, 0, 0, 1, 0], dtype=">f8").tobytes()
            + b"\x03"
            + np.array([0, 1, 2], dtype=">i4").tobytes()
        )
    elif fmt == "off":
        yield (
            b"OFF\n# a comment\n5 2 0\n0 0 0\n1 0 0\n1 1 0\n0 1 0\n0.5 0.5 1\n"
            b"4 0 1 2 3\n3 0 1 4\n"
        )
    elif fmt == "obj":
        yield (
            b"# slashes, a polygon, negative indices\n"
            b"v 0 0 0\nv 1 0 0\nv 1 1 0\nv 0 1 0\n"
            b"vt 0 0\nvn 0 0 1\nf 1/1/1 2/1/1 3/1/1 4/1/1\nf -4 -2 -1\n"
        )
    elif fmt == "stl":
        yield (
            b"solid a\nfacet normal 0 0 1\nouter loop\nvertex 0 0 0\nvertex 1 0 0\n"
            b"vertex 0 1 0\nendloop\nendfacet\nendsolid a\n"
            b"solid b\nfacet normal 0 0 1\n"
            b"outer loop\nvertex 0 0 1\nvertex 1 0 1\nvertex 0 1 1\nendloop\nendfacet\n"
            b"endsolid b\n"
        )


# --- mutators -------------------------------------------------------------------------

_INT = re.compile(rb"(?<![\w.\-])\d+(?![\w.])")
_FLOAT = re.compile(rb"-?\d+\.\d+(?:[eE][-+]?\d+)?")


def _replace_match(data: bytes, pattern, rng, choices) -> tuple[bytes, str]:
    hits = [m for _, m in zip(range(5000), pattern.finditer(data))]
    if not hits:
        return data, "nothing to replace"
    m = rng.choice(hits)
    new = choices(m.group()) if callable(choices) else rng.choice(choices)
    return data[: m.start()] + new + data[
        m.end() :
    ], f"{m.group()[:20]!r}->{new[:24]!r}"


def _lie(rng):
    def choose(old: bytes) -> bytes:
        n = int(old)
        return str(
            rng.choice([n + 1, n - 1, 0, n * 1000, 2**31 - 1, 2**32, 10**12, 10**30])
        ).encode()

    return choose


def mutate(data: bytes, rng) -> tuple[bytes, str]:
    """One random damage to ``data`` and its description."""
    how = rng.choice(
        (
            "truncate", "flip", "swap", "drop", "double", "lie", "lie", "bad_number",
            "bad_number", "extreme", "control", "endings", "encoding", "twice", "empty",
            "binary_count",
        )
    )  # fmt: skip
    lines = data.split(b"\n")
    if how == "truncate":
        k = rng.randrange(len(data) + 1)
        return data[:k], f"truncated at byte {k}"
    if how == "flip":
        b = bytearray(data)
        for _ in range(rng.randint(1, 3)):
            if b:
                j = rng.randrange(len(b))
                b[j] ^= 1 << rng.randrange(8)
        return bytes(b), "bits flipped"
    if how in ("swap", "drop", "double") and len(lines) > 2:
        i, j = rng.randrange(len(lines)), rng.randrange(len(lines))
        if how == "swap":
            lines[i], lines[j] = lines[j], lines[i]
        elif how == "drop":
            del lines[i : i + rng.choice((1, 2))]
        else:
            lines[i:i] = lines[i : i + rng.choice((1, 2))]
        return b"\n".join(lines), f"lines {how} at {i}"
    if how == "lie":
        out, what = _replace_match(data, _INT, rng, _lie(rng))
        return out, f"count lies {what}"
    if how == "bad_number":
        out, what = _replace_match(data, _FLOAT, rng, BAD_NUMBERS)
        return out, f"bad number {what}"
    if how == "extreme":
        out, what = _replace_match(data, _FLOAT, rng, EXTREME_NUMBERS)
        return out, f"extreme number {what}"
    if how == "control":
        j = rng.randrange(len(data) + 1)
        c = rng.choice(CONTROL)
        return data[:j] + c + data[j:], f"control {c!r} at {j}"
    if how == "endings":
        kind = rng.choice(("crlf", "cr", "mixed"))
        if kind == "crlf":
            return data.replace(b"\n", b"\r\n"), "CRLF endings"
        if kind == "cr":
            return data.replace(b"\n", b"\r"), "CR endings"
        return b"".join(
            line + rng.choice((b"\n", b"\r\n", b"\r")) for line in lines
        ), "mixed endings"
    if how == "encoding":
        kind = rng.choice(("bom", "invalid", "utf16"))
        if kind == "bom":
            return b"\xef\xbb\xbf" + data, "UTF-8 BOM"
        if kind == "invalid":
            j = rng.randrange(len(data) + 1)
            return data[:j] + b"\xff\xfe\xc3" + data[j:], "invalid UTF-8"
        try:
            return data.decode("latin-1").encode("utf-16"), "UTF-16"
        except UnicodeError:
            return data, "UTF-16 (not encodable)"
    if how == "twice":
        return data + data, "the file twice"
    if how == "empty":
        return rng.choice((b"", b"   \n\n", b"\x00" * 100, data[:1])), "empty or nearly"
    if how == "binary_count" and len(data) >= 84:  # a binary STL's facet count lies
        n = rng.choice(
            [0, 1, 2**32 - 1, 10**6, int.from_bytes(data[80:84], "little") + 1]
        )
        return data[:80] + n.to_bytes(4, "little") + data[84:], f"binary count {n}"
    return data, f"{how}: not applicable"


# --- targets ------------------------------------------------------------------


@dataclass
class FileTarget:
    """A reader (or the command) over generated files."""

    name: str
    group: str
    make: Any  # (rng, index, workdir) -> Case
    run: Any  # (case, timeout) -> Outcome
    weight: float = 1.0


def read_file(path: Path, fmt: str):
    """The library's reader for ``fmt``: ``(points, triangles)``."""
    if fmt == "dxf":
        from geoml_math.adapters import read_dxf

        mesh = read_dxf(path)
        return mesh.points, mesh.triangles
    from geoml_math.adapters import read_mesh

    return read_mesh(path, format=fmt)


def judge_read(case: Case, timeout: float) -> Outcome:
    """The reader's oracle on one file (see the module docstring)."""
    path, fmt = case.files[0], case.payload["format"]
    expect = case.payload.get("expect")  # triangles, "error", or None
    either = isinstance(expect, tuple)  # ("count_or_error", n): a limit's edge
    if either:
        expect = expect[1]
    before = file_digest(path)
    result, exc, fired = guarded(lambda: _read_twice(path, fmt), timeout)
    if file_digest(path) != before:
        return Outcome("mutated", f"{path.name} changed by reading it")
    if exc is not None or fired:
        outcome = classify_exception(exc, fired)
        if outcome.kind == "error" and not _names(exc, path):
            return Outcome("unclear", f"does not name the file: {outcome.detail}")
        if outcome.kind == "error" and isinstance(expect, int) and not either:
            return Outcome(
                "wrong", f"expected {expect} triangles, got {outcome.detail}"
            )
        return outcome
    (points, triangles), second = result
    if expect == "error":
        return Outcome(
            "wrong", f"read {len(triangles)} triangles where an error was due"
        )
    problem = _check_arrays(points, triangles)
    if problem:
        return Outcome("wrong", problem)
    if isinstance(expect, int) and len(triangles) != expect:
        return Outcome(
            "wrong", f"read {len(triangles)} triangles, the file holds {expect}"
        )
    if second:
        return Outcome("wrong", second)
    return Outcome("valid", f"{len(triangles)} triangles")


def _names(exc, path: Path) -> bool:
    text = str(exc)
    return os.fspath(path) in text or path.name in text


def _check_arrays(points, triangles) -> str | None:
    if not (
        isinstance(points, np.ndarray) and points.ndim == 2 and points.shape[1] == 3
    ):
        return f"points are not (n, 3): {getattr(points, 'shape', type(points))}"
    if points.dtype != np.float64 or triangles.dtype != np.int64:
        return f"dtypes {points.dtype}, {triangles.dtype}"
    if not np.isfinite(points).all():
        return "non-finite points read without a word"
    if triangles.ndim != 2 or triangles.shape[1] != 3:
        return f"triangles are not (m, 3): {triangles.shape}"
    if triangles.size and (triangles.min() < 0 or triangles.max() >= len(points)):
        lo, hi = triangles.min(), triangles.max()
        return f"triangles index {lo}..{hi} of {len(points)} points"
    return None


def _read_twice(path: Path, fmt: str):
    """The library's reading, and what a second reader says about it (None
    when they agree or there is none)."""
    if fmt == "dxf":
        return _dxf_both(path)
    arrays = read_file(path, fmt)
    return arrays, _trimesh_disagrees(path, fmt, *arrays)


def _dxf_both(path: Path):
    from unittest import mock

    from geoml_math.adapters import _dxf

    calls = []
    real = _dxf.read_tags

    def spy(*args, **kwargs):
        out = real(*args, **kwargs)
        calls.append(out is not None)
        return out

    with mock.patch.object(_dxf, "read_tags", spy):
        fast = _dxf.read_dxf(path)
    arrays = fast.points, fast.triangles
    if not (calls and calls[0]):
        return arrays, None  # declined: ezdxf read it, there is no second opinion
    with mock.patch.object(_dxf, "read_tags", lambda *a, **k: None):
        try:
            slow = _dxf.read_dxf(path)
        except ValueError as exc:
            return arrays, f"the fast path read it, the ezdxf path refused: {exc}"
    for name in (
        "points",
        "triangles",
        "triangle_face",
        "layers",
        "entity_types",
        "handles",
    ):
        a, b = getattr(fast, name), getattr(slow, name)
        if a.dtype != b.dtype or not np.array_equal(a, b):
            return arrays, f"the fast and ezdxf paths disagree on {name}"
    return arrays, None


def _canonical(corners: np.ndarray) -> np.ndarray:
    """(m, 3, 3) triangle corners, each rotated to start at its smallest
    corner (winding kept) and the triangles sorted."""
    if len(corners) == 0:
        return corners.reshape(0, 9)
    first = [min(range(3), key=lambda k: tuple(c[k])) for c in corners.tolist()]
    rolled = np.stack([np.roll(c, -f, axis=0) for c, f in zip(corners, first)])
    flat = rolled.reshape(len(rolled), 9)
    return flat[np.lexsort(flat.T[::-1])]


def _trimesh_disagrees(path: Path, fmt: str, points, triangles) -> str | None:
    import logging

    import trimesh

    logging.getLogger("trimesh").setLevel(logging.CRITICAL)
    if len(triangles) > 20000:
        return None
    try:
        mesh = trimesh.load_mesh(path, file_type=fmt, process=False)
        theirs = np.asarray(mesh.vertices, dtype=float)[np.asarray(mesh.faces)]
    except Exception:
        return None
    ours = points[triangles]
    if len(theirs) != len(ours):
        return (
            None
            if fmt in ("ply", "off", "obj")
            else (f"trimesh reads {len(theirs)} triangles, we read {len(ours)}")
        )
    exact = fmt == "ply"  # PLY floats are float32 in both: equal to the bit
    if _equal(_canonical(ours), _canonical(theirs), exact):
        return None
    if fmt != "stl":  # a polygon split along another diagonal: same corners
        a = np.sort(ours.reshape(-1, 3).view([("", float)] * 3).ravel())
        b = np.sort(theirs.reshape(-1, 3).view([("", float)] * 3).ravel())
        if _equal(a.view(float), b.view(float), exact):
            return None
    return "trimesh reads other triangle corners"


def _equal(a, b, exact) -> bool:
    if a.shape != b.shape:
        return False
    return bool(
        np.array_equal(a, b) if exact else np.allclose(a, b, rtol=1e-12, atol=0)
    )


def _mutated_case(fmt):
    def make(rng, index, workdir: Path) -> Case:
        data = rng.choice(bases(fmt))
        notes = []
        for _ in range(rng.choice((1, 1, 2, 3))):
            data, what = mutate(data, rng)
            notes.append(what)
        path = workdir / f"m{index}.{fmt}"
        path.write_bytes(data)
        return Case(
            f"read.{fmt}.mutated",
            index,
            "; ".join(notes),
            payload={"format": fmt},
            files=[path],
        )

    return make


def targets() -> list[FileTarget]:
    from tests.fuzz import cli, hostile

    out = [
        FileTarget(
            f"read.{fmt}.mutated",
            "files",
            _mutated_case(fmt),
            judge_read,
            weight=3.0 if fmt == "dxf" else 2.0,
        )
        for fmt in FORMATS
    ]
    out += [
        FileTarget(f"read.{name}", "files", make, judge_read, weight=1.0)
        for name, make in hostile.generators().items()
    ]
    return out + cli.targets()
