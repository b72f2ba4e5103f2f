"""STL files, binary and ASCII, read and written (geoml_math.adapters._stl)."""

from __future__ import annotations

import struct

import numpy as np
import pytest
from geoml_math.adapters._files import read_mesh, write_mesh
from hypothesis import given, settings
from hypothesis import strategies as st

from tests._meshes import icosphere, read_only
from tests.conftest import FIXTURES

REAL = FIXTURES / "real"
STL_FIXTURES = sorted(
    p.name for p in REAL.iterdir() if p.suffix.lower() == ".stl"
)  # fmt: skip

_RECORD = np.dtype([("n", "<f4", (3,)), ("c", "<f4", (3, 3)), ("a", "<u2")])
#: Two triangles sharing an edge, and a third apart.
_CORNERS = np.array(
    [
        [[0, 0, 0], [1, 0, 0], [0, 1, 0]],
        [[1, 0, 0], [1, 1, 0], [0, 1, 0]],
        [[5, 5, 5], [6, 5, 5], [5, 6, 5]],
    ],
    dtype=float,
)


def _binary(corners, *, header=b"binary", count=None) -> bytes:
    records = np.zeros(len(corners), dtype=_RECORD)
    records["c"] = corners
    records["n"] = [0, 0, 1]
    count = len(corners) if count is None else count
    return header.ljust(80, b" ")[:80] + struct.pack("<I", count) + records.tobytes()


def _facet(corners, normal="0 0 1") -> list[str]:
    return [
        f"  facet normal {normal}",
        "    outer loop",
        *(f"      vertex {x} {y} {z}" for x, y, z in corners),
        "    endloop",
        "  endfacet",
    ]


def _ascii(*solids, newline="\n") -> bytes:
    """Each solid a list of facets, each facet three corners (numbers or text)."""
    lines = []
    for k, facets in enumerate(solids):
        lines.append(f"solid part {k}")
        for corners in facets:
            lines += _facet(corners)
        lines.append(f"endsolid part {k}")
    return (newline.join(lines) + newline).encode("ascii")


def _cut_before_last(word: bytes) -> bytes:
    """The three-facet ASCII file cut just before its last ``word``."""
    data = _ascii(_CORNERS)
    return data[: data.rindex(word)]


def _write(tmp_path, name, data: bytes):
    path = tmp_path / name
    path.write_bytes(data)
    return path


def _read_error(tmp_path, data, match, name="bad.stl") -> str:
    with pytest.raises(ValueError, match=match) as info:
        read_mesh(_write(tmp_path, name, data))
    assert name in str(info.value)
    return str(info.value)


@pytest.mark.parametrize("name", STL_FIXTURES)
def test_every_stl_fixture_reads_three_points_a_triangle_as_trimesh_reads_it(name):
    trimesh = pytest.importorskip("trimesh")
    points, triangles = read_mesh(REAL / name)
    m = len(triangles)
    assert points.shape == (3 * m, 3)
    np.testing.assert_array_equal(triangles, np.arange(3 * m).reshape(m, 3))
    # per corner: trimesh 4.6 merges STL vertices even with process=False
    theirs = trimesh.load(str(REAL / name), process=False, force="mesh")
    corners = np.asarray(theirs.vertices)[np.asarray(theirs.faces)]
    np.testing.assert_array_equal(points[triangles], corners)


def test_the_multibody_fixture_keeps_both_solids_unwelded_in_file_order():
    points, triangles = read_mesh(REAL / "multibody.stl")
    assert points.shape == (96, 3) and triangles.shape == (32, 3)
    # the first corner of solid bodyB, and the last of solid bodyA
    assert points[0].tolist() == [-0.440789347, -0.528135696, 0.0626728809]
    assert len(np.unique(points, axis=0)) == 20


def test_several_ascii_solids_read_as_one_mesh_in_file_order(tmp_path):
    data = _ascii(_CORNERS[:2], [], _CORNERS[2:])
    points, triangles = read_mesh(_write(tmp_path, "three.stl", data))
    np.testing.assert_array_equal(points, _CORNERS.reshape(-1, 3))
    assert triangles.tolist() == [[0, 1, 2], [3, 4, 5], [6, 7, 8]]


@pytest.mark.parametrize("newline", ["\r\n", "\r"])
def test_crlf_and_cr_line_ends_read_as_lf_does(tmp_path, newline):
    data = _ascii(_CORNERS[:2], _CORNERS[2:], newline=newline)
    points, _ = read_mesh(_write(tmp_path, "crlf.stl", data))
    np.testing.assert_array_equal(points, _CORNERS.reshape(-1, 3))


def test_keywords_in_any_case_and_facets_split_over_lines_any_way(tmp_path):
    text = (
        "SOLID Upper Case\nFACET NORMAL 0 0 1 OUTER LOOP\nVERTEX 0 0 0 VERTEX 1 0 0\n"
        "\tvertex 0 1 0\n endloop endfacet\nENDSOLID\n"
    )
    points, _ = read_mesh(_write(tmp_path, "u.stl", text.encode()))
    np.testing.assert_array_equal(points, _CORNERS[0])


def test_ascii_decimals_read_as_python_float_reads_them(tmp_path):
    rng = np.random.default_rng(3)
    values = rng.uniform(-1, 1, (4, 3, 3)) * 10.0 ** rng.integers(-300, 300, (4, 3, 3))
    text = [[[f"{v:.20e}" for v in corner] for corner in f] for f in values]
    text[0][0] = ["6641874.70655", "1.5E-014", "-.5"]
    points, _ = read_mesh(_write(tmp_path, "d.stl", _ascii(text)))
    expected = [[float(v) for v in corner] for f in text for corner in f]
    assert points.view(np.int64).tolist() == np.array(expected).view(np.int64).tolist()


def test_binary_float32_corners_are_converted_exactly(tmp_path):
    corners = (_CORNERS + 6.6e6 + 0.25).astype(np.float32)
    points, _ = read_mesh(_write(tmp_path, "f.stl", _binary(corners)))
    np.testing.assert_array_equal(points, corners.astype(np.float64).reshape(-1, 3))


def test_a_binary_stl_whose_header_starts_with_solid_is_read_as_binary(tmp_path):
    data = _binary(_CORNERS, header=b"solid written by a careless exporter")
    points, _ = read_mesh(_write(tmp_path, "s.stl", data))
    np.testing.assert_array_equal(points, _CORNERS.reshape(-1, 3))


@pytest.mark.parametrize("where", ["ascii", "binary"])
def test_a_nan_corner_is_an_error_never_dropped(tmp_path, where):
    corners = _CORNERS.copy()
    corners[1, 2, 0] = np.nan
    if where == "ascii":
        message = _read_error(tmp_path, _ascii(corners), r"line 13: .*'nan'")
    else:
        message = _read_error(tmp_path, _binary(corners), "facet 1 .*nan")
    assert "never dropped" in message


def test_an_overflowing_corner_is_an_error_naming_the_line(tmp_path):
    text = [[["0", "0", "0"], ["1", "0", "0"], ["0", "1e400", "0"]]]
    _read_error(tmp_path, _ascii(text), r"line 6: .*'1e400' is not finite")


def test_a_corner_of_1e308_is_read(tmp_path):
    text = [[["0", "0", "0"], ["1e308", "0", "0"], ["0", "-1e308", "0"]]]
    points, _ = read_mesh(_write(tmp_path, "big.stl", _ascii(text)))
    assert points[1, 0] == 1e308 and points[2, 1] == -1e308


@pytest.mark.parametrize("normal", ["1e400 0 0", "nan nan nan", "-inf 1e999 0"])
def test_an_extreme_or_nan_normal_is_ignored(tmp_path, normal):
    text = "\n".join(["solid n", *_facet(_CORNERS[0], normal), "endsolid n"])
    points, _ = read_mesh(_write(tmp_path, "n.stl", text.encode()))
    np.testing.assert_array_equal(points, _CORNERS[0])


@pytest.mark.parametrize(
    ("normal", "message"),
    [
        ("0 0 x", r"line 2: expected a number, got 'x'"),
        ("0 0 1e5e5", r"line 2: '1e5e5' is not a number"),
        ("0 0", r"line 3: expected a number, got 'outer'"),
        ("0 0 1 1", r"line 2: expected 'outer', got '1'"),
    ],
)
def test_a_malformed_normal_is_an_error_naming_the_line(tmp_path, normal, message):
    text = "\n".join(["solid n", *_facet(_CORNERS[0], normal), "endsolid n"])
    _read_error(tmp_path, text.encode(), message)


@pytest.mark.parametrize(
    ("corners", "message"),
    [
        (4, r"line 7: expected 'endloop', got 'vertex' \(.*exactly three"),
        (2, r"line 6: expected 'vertex', got 'endloop' \(.*exactly three"),
    ],
)
def test_a_facet_of_other_than_three_vertices_is_an_error(tmp_path, corners, message):
    facet = [[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0]][:corners]
    _read_error(tmp_path, _ascii([facet]), message)


@pytest.mark.parametrize(
    ("data", "message"),
    [
        (_cut_before_last(b"vertex"), r"line 20: expected 'vertex', got the end of"),
        (_cut_before_last(b"endfacet"), r"line 22: expected 'endfacet', got the end"),
        (_ascii(_CORNERS).rsplit(b"endsolid", 1)[0], "has no 'endsolid'"),
        (_ascii(_CORNERS) + b"junk\n", r"line 24: expected 'solid', got 'junk'"),
        (_ascii(_CORNERS).replace(b"endsolid", b"solid"), "line 23: 'solid' inside"),
        (b"solid a\nendsolid a\nendsolid a\n", "line 3: 'endsolid' with no solid"),
        (
            _ascii(_CORNERS).replace(b"1.0 0.0 0.0", b"1 0 0 0", 1),
            "line 5: expected 'vertex', got '0'",
        ),
        (_ascii(_CORNERS).replace(b"1.0 0.0 0.0", b"1 0.0.5 0", 1), "line 5: '0.0.5'"),
        (
            _ascii(_CORNERS).replace(b"5.0 6.0 5.0", b"5 6", 1),
            "line 21: expected a number",
        ),
        (_ascii(_CORNERS).replace(b"loop", b"lop", 1), "line 3: expected 'loop'"),
    ],
)
def test_a_broken_ascii_stl_gets_an_error_naming_the_line(tmp_path, data, message):
    _read_error(tmp_path, data, message)


@pytest.mark.parametrize("cut", [1, 49, 50, 51])
def test_a_truncated_binary_stl_names_the_facet_and_both_sizes(tmp_path, cut):
    data = _binary(_CORNERS)[:-cut]
    where = {1: "inside facet 2", 49: "inside facet 2", 50: "after facet 1"}
    where = where.get(cut, "inside facet 1")
    message = _read_error(tmp_path, data, f"truncated binary STL.* ends {where}")
    assert "says 3 facets (234 bytes)" in message
    assert f"has {234 - cut} bytes" in message


@pytest.mark.parametrize("count", [0, 2, 7, 2**32 - 1])
def test_a_binary_count_that_lies_about_the_size_is_refused(tmp_path, count):
    message = _read_error(tmp_path, _binary(_CORNERS, count=count), f"says {count} ")
    assert "234 bytes" in message


def test_a_short_file_that_is_neither_kind_is_an_error(tmp_path):
    _read_error(tmp_path, b"not an stl file", "too short for a binary STL")


def test_stl_is_written_as_binary_records_without_trimesh(tmp_path):
    pts, tri = icosphere(1)
    pts = pts.astype(np.float32).astype(np.float64)
    out = write_mesh(tmp_path / "b.stl", *read_only(pts, tri))
    data = out.read_bytes()
    assert data[:21] == b"written by geoml-math"
    assert len(data) == 84 + 50 * len(tri)
    assert struct.unpack("<I", data[80:84]) == (len(tri),)
    records = np.frombuffer(data, _RECORD, offset=84)
    np.testing.assert_array_equal(records["c"], pts[tri])
    assert (records["a"] == 0).all()
    np.testing.assert_allclose(np.linalg.norm(records["n"], axis=1), 1, rtol=1e-6)
    outward = np.einsum("ij,ij->i", records["n"], pts[tri].mean(axis=1))
    assert (outward > 0).all()


def test_a_written_stl_reads_back_in_trimesh_the_same(tmp_path):
    trimesh = pytest.importorskip("trimesh")
    pts, tri = icosphere(1, centre=(6.6e6, 5.9e5, 100.0))
    for name, p in [("b.stl", pts.astype(np.float32).astype(float)), ("a.stl", pts)]:
        out = write_mesh(tmp_path / name, p, tri)
        theirs = trimesh.load(str(out), process=False, force="mesh")
        corners = np.asarray(theirs.vertices)[np.asarray(theirs.faces)]
        np.testing.assert_array_equal(corners, p[tri])


_COORD = st.floats(allow_nan=False, allow_infinity=False, width=64) | st.floats(
    allow_nan=False, allow_infinity=False, width=32
)


@settings(max_examples=40, deadline=None)
@given(st.lists(st.tuples(*[_COORD] * 9), min_size=1, max_size=5))
def test_write_then_read_gives_every_corner_back_bit_for_bit(tmp_path_factory, rows):
    corners = np.array(rows, dtype=float).reshape(-1, 3)
    tri = np.arange(len(corners)).reshape(-1, 3)
    out = write_mesh(tmp_path_factory.mktemp("h") / "h.stl", corners, tri)
    points, triangles = read_mesh(out)
    np.testing.assert_array_equal(points[triangles], corners[tri])


def test_a_solid_name_may_hold_any_words_even_keywords(tmp_path):
    data = _ascii(_CORNERS[:1]).replace(
        b"solid part 0\n", b"solid endsolid facet 1 2\n", 1
    )
    data = data.replace(b"endsolid part 0", b"endsolid solid vertex")
    points, _ = read_mesh(_write(tmp_path, "names.stl", data))
    np.testing.assert_array_equal(points, _CORNERS[0])


def test_an_error_in_a_later_solid_names_its_own_line(tmp_path):
    head, tail = _ascii(_CORNERS[:1], _CORNERS[1:]).split(b"endsolid part 0")
    data = head + b"endsolid part 0" + tail.replace(b"outer", b"inner", 1)
    _read_error(tmp_path, data, r"line 12: expected 'outer', got 'inner'")
    data = _ascii(_CORNERS[:1], _CORNERS[1:]).replace(b"1.0 1.0 0.0", b"1 1 nan")
    _read_error(tmp_path, data, r"line 14: the corner coordinate 'nan'")
