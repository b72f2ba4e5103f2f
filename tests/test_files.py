"""OBJ, PLY, STL and OFF files (geoml_math.adapters._files)."""

from __future__ import annotations

import re
import struct

import numpy as np
import pytest
from geoml_math.adapters._files import (
    atomic_output,
    mesh_format,
    read_mesh,
    write_mesh,
)
from hypothesis import given
from hypothesis import strategies as st

from tests._meshes import box, icosphere, read_only
from tests.conftest import FIXTURES

REAL = FIXTURES / "real"


def test_an_obj_keeps_its_own_vertices_in_the_order_of_its_v_lines():
    points, triangles = read_mesh(REAL / "joined_tetrahedra.obj")
    assert points.shape == (5, 3)
    np.testing.assert_allclose(points[0], [1, 0, 0])
    np.testing.assert_allclose(points[4], [0, 0, -1])
    assert triangles.shape == (8, 3)
    assert triangles[0].tolist() == [3, 0, 1]  # f 4//1 1//1 2//1


def test_an_unwelded_obj_is_not_welded_behind_the_callers_back():
    points, triangles = read_mesh(REAL / "not_convex.obj")
    assert points.shape == (288, 3)
    assert triangles.shape == (96, 3)


def test_a_binary_stl_gives_three_vertices_per_triangle():
    points, triangles = read_mesh(REAL / "soup.stl")
    assert points.shape == (300, 3)
    assert triangles.tolist() == np.arange(300).reshape(100, 3).tolist()


def test_a_ply_keeps_its_5096_stored_vertices():
    points, triangles = read_mesh(REAL / "featuretype.ply")
    assert points.shape == (5096, 3)
    assert triangles.shape == (3476, 3)


def test_obj_polygons_are_split_into_66_triangles():
    points, triangles = read_mesh(REAL / "wallhole.obj")
    assert points.shape == (92, 3)
    assert triangles.shape == (66, 3)


@pytest.mark.parametrize("fmt", ["obj", "ply", "off"])
def test_an_indexed_format_round_trips_vertices_and_triangles(tmp_path, fmt):
    pts, tri = icosphere(1, centre=(6e6, 6e6, 100.0))
    out = write_mesh(tmp_path / f"s.{fmt}", *read_only(pts, tri))
    back_pts, back_tri = read_mesh(out)
    np.testing.assert_allclose(back_pts, pts, rtol=0, atol=1e-6)
    np.testing.assert_array_equal(back_tri, tri)


def test_a_ply_keeps_mine_grid_coordinates_to_the_last_bit(tmp_path):
    pts, tri = icosphere(1, centre=(6e6, 6e6, 100.0))
    back_pts, _ = read_mesh(write_mesh(tmp_path / "s.ply", pts, tri))
    np.testing.assert_array_equal(back_pts, pts)


def test_an_stl_at_mine_grid_coordinates_is_not_rounded_to_float32(tmp_path):
    pts, tri = icosphere(1, centre=(6e6, 6e6, 100.0))
    back_pts, back_tri = read_mesh(write_mesh(tmp_path / "s.stl", pts, tri))
    np.testing.assert_allclose(back_pts[back_tri], pts[tri], rtol=0, atol=1e-7)


def test_an_stl_round_trip_keeps_every_triangles_corners(tmp_path):
    pts, tri = box(lo=(1, 2, 3), hi=(2, 4, 6))
    back_pts, back_tri = read_mesh(write_mesh(tmp_path / "b.stl", pts, tri))
    np.testing.assert_allclose(back_pts[back_tri], pts[tri])


def test_format_keyword_overrides_the_suffix(tmp_path):
    pts, tri = box()
    out = write_mesh(tmp_path / "b.mesh", pts, tri, format="ply")
    assert read_mesh(out, format="ply")[1].shape == (12, 3)


def test_an_unknown_suffix_lists_the_known_ones(tmp_path):
    with pytest.raises(ValueError, match=r"\.obj, \.ply, \.stl, \.off, \.dxf"):
        mesh_format(tmp_path / "b.xyz")


@pytest.mark.parametrize(
    ("name", "data", "message"),
    [
        ("e.stl", b"", "empty"),
        ("g.ply", b"ply\nformat nonsense\n", "could not be read as PLY"),
        ("n.obj", b"# no geometry\n", "holds no triangles"),
        ("bad.obj", b"v 0 0 0\nv 1 0 nan\nv 0 1 0\nf 1 2 3\n", "must be finite"),
    ],
)
def test_a_bad_file_gets_a_clear_error_naming_it(tmp_path, name, data, message):
    path = tmp_path / name
    path.write_bytes(data)
    with pytest.raises(ValueError, match=message) as info:
        read_mesh(path)
    assert name in str(info.value)


def test_a_missing_file_is_file_not_found(tmp_path):
    with pytest.raises(FileNotFoundError, match="gone.obj"):
        read_mesh(tmp_path / "gone.obj")


def test_writing_refuses_to_overwrite_the_source(tmp_path):
    src = write_mesh(tmp_path / "b.obj", *box())
    before = src.read_bytes()
    with pytest.raises(ValueError, match="refusing to overwrite the input"):
        write_mesh(tmp_path / "." / "b.obj", *box(), source=src)
    assert src.read_bytes() == before


def test_a_failed_write_leaves_no_partial_file(tmp_path):
    out = tmp_path / "o.ply"
    with pytest.raises(RuntimeError, match="interrupted"):
        with atomic_output(out) as tmp:
            tmp.write_text("half a mesh")
            raise RuntimeError("interrupted")
    assert list(tmp_path.iterdir()) == []


def test_an_atomic_write_replaces_the_old_file_only_when_done(tmp_path):
    out = tmp_path / "o.ply"
    out.write_text("old")
    with atomic_output(out) as tmp:
        tmp.write_text("new")
        assert out.read_text() == "old"
    assert out.read_text() == "new"
    assert [p.name for p in tmp_path.iterdir()] == ["o.ply"]


def test_a_written_file_gets_the_permissions_open_would_give(tmp_path):
    import os

    from geoml_math.adapters import write_mesh

    umask = os.umask(0o022)
    try:
        out = write_mesh(tmp_path / "box.obj", *_box_for_mode())
    finally:
        os.umask(umask)
    assert (out.stat().st_mode & 0o777) == 0o644


def _box_for_mode():
    import numpy as np

    points = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], float)
    return points, np.array([[0, 1, 2]])


# OBJ read line by line: every v line, every face, in the file's order.

_TETRAHEDRON = "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 0 0 1\n"


def _read_obj_text(tmp_path, text, name="m.obj"):
    path = tmp_path / name
    path.write_bytes(text.encode("utf-8") if isinstance(text, str) else text)
    return read_mesh(path)


def test_an_obj_with_two_materials_keeps_its_four_vertices_and_face_order(tmp_path):
    text = _TETRAHEDRON + "usemtl a\nf 1 3 2\nf 1 2 4\nusemtl b\nf 2 3 4\nf 1 4 3\n"
    points, triangles = _read_obj_text(tmp_path, text)
    np.testing.assert_array_equal(points, [[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]])
    np.testing.assert_array_equal(
        triangles, [[0, 2, 1], [0, 1, 3], [1, 2, 3], [0, 3, 2]]
    )
    assert points.dtype == np.float64 and triangles.dtype == np.int64


def test_obj_faces_interleaved_between_materials_stay_in_file_order(tmp_path):
    text = (
        "mtllib nothere.mtl\n"
        "v 0 0 0\nv 1 0 0\nv 9 9 9\nv 0 1 0\nv 1 1 0\n"
        "usemtl a\nf 1 2 4\n"
        "usemtl b\nf 2 5 4\n"
        "usemtl a\nf 4 5 1\n"
        "usemtl b\nf 5 2 1\n"
    )
    points, triangles = _read_obj_text(tmp_path, text)
    # the unused vertex 9 9 9 is kept, in its place
    np.testing.assert_array_equal(
        points, [[0, 0, 0], [1, 0, 0], [9, 9, 9], [0, 1, 0], [1, 1, 0]]
    )
    np.testing.assert_array_equal(
        triangles, [[0, 1, 3], [1, 4, 3], [3, 4, 0], [4, 1, 0]]
    )


def test_obj_objects_groups_and_smoothing_neither_copy_nor_reorder(tmp_path):
    text = (
        "v 0 0 0\nv 1 0 0\nv 0 1 0\n"
        "o A\ng top\ns 1\nv 5 5 5\nv 6 5 5\nv 5 6 5\nf 4 5 6\n"
        "o B\ng bottom\ns off\nf 1 2 3\n"
        "g top\ns 2\nf 3 2 5\n"
    )
    points, triangles = _read_obj_text(tmp_path, text)
    np.testing.assert_array_equal(
        points,
        [[0, 0, 0], [1, 0, 0], [0, 1, 0], [5, 5, 5], [6, 5, 5], [5, 6, 5]],
    )
    np.testing.assert_array_equal(triangles, [[3, 4, 5], [0, 1, 2], [2, 1, 4]])


def test_obj_negative_indices_count_back_from_the_last_v_line_above(tmp_path):
    text = (
        "v 0 0 0\nv 1 0 0\nv 0 1 0\n"
        "f -3 -2 -1\n"  # 0 1 2
        "v 0 0 1\nv 1 1 1\n"
        "f -1 -2 -5\n"  # 4 3 0
        "f 2 -1 -3/1/1\n"  # 1 4 2
        "f -4//2 3 -2\n"  # 1 2 3
    )
    points, triangles = _read_obj_text(tmp_path, text)
    assert points.shape == (5, 3)
    np.testing.assert_array_equal(
        triangles, [[0, 1, 2], [4, 3, 0], [1, 4, 2], [1, 2, 3]]
    )


def test_obj_corner_forms_polygons_comments_and_continuations(tmp_path):
    text = (
        "# a comment line \\\n"
        "v 0 0 0 1\n"  # a weight, ignored
        "v 1 0 0 0.5 0.5 0.5\n"  # a colour, ignored
        "v 1 1 0   # inline comment\r\n"
        "v 0 \\\n  1 \\\n 0\n"  # one v line continued over three
        "vt 0 0\nvn 0 0 1\n"
        "v 0.5 1.5 0\n"
        "f 1/1/1 2/1/1 3/1/1\n"
        "f 1//1 3//1 4//1\n"
        "f 1/1 2/1 \\\n 3/1 5/1 4/1\n"  # a pentagon fanned from its first corner
        "l 1 2\np 3\n"
    )
    points, triangles = _read_obj_text(tmp_path, text)
    np.testing.assert_array_equal(
        points, [[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [0.5, 1.5, 0]]
    )
    np.testing.assert_array_equal(
        triangles,
        [[0, 1, 2], [0, 2, 3], [0, 1, 2], [0, 2, 4], [0, 4, 3]],
    )


def test_an_obj_starting_with_a_byte_order_mark_is_read(tmp_path):
    text = "\ufeffv 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n"
    points, triangles = _read_obj_text(tmp_path, text)
    np.testing.assert_array_equal(points, [[0, 0, 0], [1, 0, 0], [0, 1, 0]])
    np.testing.assert_array_equal(triangles, [[0, 1, 2]])


@pytest.mark.parametrize(
    ("body", "message"),
    [
        ("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 7\n", "line 4: vertex index 7"),
        ("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 0 1 2\n", "line 4: vertex index 0 "),
        ("v 0 0 0\nv 1 0 0\nf -3 -2 -1\nv 0 1 0\n", "line 3: vertex index -3 "),
        ("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2\n", "line 4: a face needs at least"),
        ("v 0 0 0\nv 1 0\nv 0 1 0\nf 1 2 3\n", "line 2: a v line needs three"),
        ("v 0 0 0\nv 1 x 0\nv 0 1 0\nf 1 2 3\n", "line 2: the coordinates '1 x 0'"),
        ("v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 a 3\n", "line 4: 'a' is not a vertex"),
    ],
)
def test_a_bad_obj_line_is_named_in_the_error(tmp_path, body, message):
    with pytest.raises(ValueError, match=message) as info:
        _read_obj_text(tmp_path, body, name="bad.obj")
    assert "bad.obj" in str(info.value)


def _mine_grid_points():
    """Coordinates at 7.1e6 m whose last bits (0.93 nm at 7.1e6) all matter."""
    rng = np.random.default_rng(7)
    x = 7.1e6 + np.arange(6) * np.spacing(7.1e6)  # steps of one ulp, 0.93 nm
    y = 7.1e6 + rng.random(6)  # random mantissa bits
    z = np.array([0.1 + 0.2, 1e-9 / 3, -1.2345678901234567e-12, 0.0, -0.0, 5e-324])
    return np.column_stack([x, y, z])


@pytest.mark.parametrize("fmt", ["obj", "ply", "stl", "off"])
def test_every_written_format_round_trips_coordinates_exactly(tmp_path, fmt):
    pts = _mine_grid_points()
    assert len(np.unique(pts[:, 0])) == 6  # the sub-nanometre steps are there
    tri = np.array([[0, 1, 2], [2, 1, 3], [3, 4, 5], [5, 0, 3]])
    out = write_mesh(tmp_path / f"g.{fmt}", *read_only(pts, tri))
    back_pts, back_tri = read_mesh(out)
    if fmt == "stl":  # corners stored per triangle
        np.testing.assert_array_equal(back_pts[back_tri], pts[tri])
    else:
        np.testing.assert_array_equal(back_pts, pts)
        np.testing.assert_array_equal(back_tri, tri)
    assert [p.name for p in tmp_path.iterdir()] == [f"g.{fmt}"]


def test_an_obj_is_written_with_the_shortest_exact_decimals(tmp_path):
    pts = np.array([[7.1e6 + np.spacing(7.1e6), 0.1, 1.0], [1, 0, 0], [0, 1, 0]])
    out = write_mesh(tmp_path / "t.obj", pts, [[0, 1, 2]])
    lines = out.read_text().splitlines()
    assert "v 7100000.000000001 0.1 1.0" in lines
    assert lines[-1] == "f 1 2 3"


# PLY and OFF read here: every vertex, every face in the file's order, each
# polygon fanned in place.  One mesh, written by hand in each format: a
# triangle, a quad, a pentagon and a triangle, interleaved, and an unused
# vertex (4) in the middle.

_POLY_POINTS = np.array(
    [
        [0, 0, 0],
        [1, 0, 0],
        [1, 1, 0],
        [0, 1, 0],
        [9, 9, 9],  # used by no face
        [2, 0, 0],
        [2, 1, 0],
        [3, 0.5, 0.25],
    ]
)
_POLY_FACES = [[1, 5, 2], [0, 1, 2, 3], [1, 5, 7, 6, 2], [2, 6, 3]]
# each polygon fanned from its first corner, where it stands in the file
_POLY_TRIANGLES = [
    [1, 5, 2],
    [0, 1, 2],
    [0, 2, 3],
    [1, 5, 7],
    [1, 7, 6],
    [1, 6, 2],
    [2, 6, 3],
]


def _check_poly(points, triangles):
    np.testing.assert_array_equal(points, _POLY_POINTS)
    np.testing.assert_array_equal(triangles, _POLY_TRIANGLES)
    assert points.dtype == np.float64 and triangles.dtype == np.int64


def _write(tmp_path, name, data):
    path = tmp_path / name
    path.write_bytes(data.encode("ascii") if isinstance(data, str) else data)
    return path


_OFF_TEXT = """\
# an OFF file with comments, colours and polygons
OFF
# vertices, faces, edges
8 4 0

0 0 0   255 0 0 255
1 0 0   255 0 0 255  # a comment after a vertex
1 1 0   0 255 0 255
0 1 0   0 255 0 255
9 9 9   0 0 255 255
2 0 0   0 0 255 255
2 1 0   0 0 0 255
3 0.5 0.25 0 0 0 255
3 1 5 2
4 0 1 2 3   0.5 0.5 0.5 1.0
5 1 5 7 6 2 # a pentagon
3 2 6 3 255 0 0
"""


def test_an_off_keeps_its_faces_in_file_order_each_polygon_fanned_in_place(tmp_path):
    _check_poly(*read_mesh(_write(tmp_path, "p.off", _OFF_TEXT)))


@pytest.mark.parametrize(
    "change",
    [
        lambda t: t.replace("OFF\n", "", 1),  # no header keyword
        lambda t: t.replace("OFF\n# vertices, faces, edges\n8 4 0", "COFF 8 4 0"),
        lambda t: t.replace("\n", "\r\n"),
        lambda t: t.replace(" ", "\t"),
        lambda t: t.replace("8 4 0", "8 4"),
    ],
)
def test_off_header_variants_line_endings_and_tabs(tmp_path, change):
    _check_poly(*read_mesh(_write(tmp_path, "v.off", change(_OFF_TEXT))))


def test_an_all_triangle_off_reads_as_trimesh_reads_it(tmp_path):
    trimesh = pytest.importorskip("trimesh")
    pts, tri = icosphere(2, centre=(6e6, 6e6, 100.0))
    path = tmp_path / "s.off"
    path.write_text(trimesh.exchange.off.export_off(trimesh.Trimesh(pts, tri)))
    mesh = trimesh.load(str(path), process=False, force="mesh")
    points, triangles = read_mesh(path)
    np.testing.assert_array_equal(points, mesh.vertices)
    np.testing.assert_array_equal(triangles, mesh.faces)


@pytest.mark.parametrize(
    ("text", "message"),
    [
        ("4OFF\n3 1 0\n0 0 0 0\n1 0 0 0\n0 1 0 0\n3 0 1 2\n", "not a 3-D OFF"),
        ("OFF BINARY\n3 1 0\n", "binary OFF"),
        ("OFF\n# nothing else\n", "not followed by a counts line"),
        ("OFF\n3 x 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n", "line 2: expected the counts"),
        ("OFF\n3 2 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n", "promises 3 vertices and 2"),
        ("OFF\n3 1 0\n0 0 0\n1 0\n0 1 0\n3 0 1 2\n", "line 4: a vertex needs three"),
        ("OFF\n3 1 0\n0 0 0\n1 zero 0\n0 1 0\n3 0 1 2\n", "line 4: 'zero' is not"),
        ("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 3\n", "line 6: vertex index 3"),
        ("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 -1 2\n", "line 6: vertex index -1"),
        ("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n2 0 1\n", "line 6: a face needs at least"),
        ("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n4 0 1 2\n", "line 6: the face has 4"),
        ("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1.5 2\n", "line 6: the vertex index"),
        ("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n2.5 0 1 2\n", "line 6: a face must start"),
        ("OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n1e95 0 1 2\n", "got 1e\\+95"),
        ("OFF\n3 0 0\n0 0 0\n1 0 0\n0 1 0\n", "holds no triangles"),
        ("# only a comment\n", "holds no OFF data"),
    ],
)
def test_a_bad_off_gets_an_error_naming_the_file_and_line(tmp_path, text, message):
    with pytest.raises(ValueError, match=message) as info:
        read_mesh(_write(tmp_path, "bad.off", text))
    assert "bad.off" in str(info.value)


def _ply_header(fmt, vertex_props, face_props, n_v=8, n_f=4, extra=""):
    lines = ["ply", f"format {fmt} 1.0", "comment written by hand"]
    lines += [f"element vertex {n_v}", *(f"property {p}" for p in vertex_props)]
    lines += [extra] if extra else []
    lines += [f"element face {n_f}", *(f"property {p}" for p in face_props)]
    return ("\n".join(lines) + "\nend_header\n").encode("ascii")


def test_an_ascii_ply_keeps_its_faces_in_file_order_and_skips_colours(tmp_path):
    header = _ply_header(
        "ascii",
        ["uchar red", "float x", "float y", "float z", "uchar green", "float nx"],
        ["list uchar int vertex_indices"],
    )
    rows = [f"7 {x!r} {y!r} {z!r} 8 -1.5" for x, y, z in _POLY_POINTS.tolist()]
    rows += [f"{len(f)} " + " ".join(map(str, f)) for f in _POLY_FACES]
    _check_poly(
        *read_mesh(_write(tmp_path, "a.ply", header + "\n".join(rows).encode()))
    )


def test_an_ascii_ply_with_rows_across_lines_is_read_as_a_stream(tmp_path):
    header = _ply_header("ascii", ["float x", "float y", "float z"],
                         ["list uchar uint vertex_index"])  # fmt: skip
    coords = " ".join(repr(v) for v in _POLY_POINTS.ravel().tolist())
    faces = "\n".join(" ".join(map(str, [len(f), *f])) for f in _POLY_FACES)
    body = coords + "\n" + faces.replace(" 7 ", "\n 7\n")  # rows not lines
    _check_poly(*read_mesh(_write(tmp_path, "s.ply", header + body.encode())))


def _binary_ply_body(order, face_prefix=b"", face_suffix=b"", count="B", index="i"):
    """Vertices as double x, uchar red, float y, int quality, double z;
    faces as ``face_prefix``, the list, ``face_suffix``."""
    body = b""
    for k, (x, y, z) in enumerate(_POLY_POINTS.tolist()):
        body += struct.pack(order + "dBfid", x, 200 + k, y, -k, z)
    for f in _POLY_FACES:
        body += face_prefix + struct.pack(f"{order}{count}{len(f)}{index}", len(f), *f)
        body += face_suffix
    return body


_BINARY_VERTEX = ["double x", "uchar red", "float y", "int quality", "double z"]


@pytest.mark.parametrize("order", ["<", ">"])
def test_a_binary_ply_keeps_its_faces_in_file_order(tmp_path, order):
    fmt = {"<": "binary_little_endian", ">": "binary_big_endian"}[order]
    header = _ply_header(
        fmt,
        _BINARY_VERTEX,
        ["uchar flags", "list uchar int vertex_indices", "float weight"],
    )
    body = _binary_ply_body(order, b"\x07", struct.pack(order + "f", 0.5))
    _check_poly(*read_mesh(_write(tmp_path, "b.ply", header + body)))


def test_a_binary_ply_with_int_counts_uint_indices_and_other_elements(tmp_path):
    header = _ply_header(
        "binary_little_endian",
        _BINARY_VERTEX,
        ["list int uint vertex_index", "list uchar float texcoord"],
        extra="element material 2\nproperty uchar ambient_red\nproperty float power",
    )
    material = struct.pack("<BfBf", 1, 2.0, 3, 4.0)
    texcoord = struct.pack("<B4f", 4, 0, 0, 1, 1)
    body = _binary_ply_body("<", count="i", index="I")
    n_v = 8 * struct.calcsize("<dBfid")
    faces = body[n_v:]
    rebuilt = b""
    for f in _POLY_FACES:
        size = struct.calcsize(f"<i{len(f)}I")
        rebuilt += faces[:size] + texcoord
        faces = faces[size:]
    edge = b"element edge 1\nproperty int vertex1\nproperty int vertex2\n"
    header = header.replace(b"end_header", edge + b"end_header")
    data = header + body[:n_v] + material + rebuilt + struct.pack("<ii", 0, 1)
    _check_poly(*read_mesh(_write(tmp_path, "m.ply", data)))


def test_a_binary_ply_of_quads_alone_is_fanned_in_place(tmp_path):
    header = _ply_header(
        "binary_little_endian",
        ["float x", "float y", "float z"],
        ["list uchar int vertex_indices"],
        n_v=6,
        n_f=2,
    )
    pts = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [2, 0, 0], [2, 1, 0]])
    faces = np.zeros(2, dtype=[("n", "u1"), ("i", "<i4", (4,))])
    faces["n"] = 4
    faces["i"] = [[0, 1, 2, 3], [1, 4, 5, 2]]
    data = header + pts.astype("<f4").tobytes() + faces.tobytes()
    points, triangles = read_mesh(_write(tmp_path, "q.ply", data))
    np.testing.assert_array_equal(points, pts)
    np.testing.assert_array_equal(
        triangles, [[0, 1, 2], [0, 2, 3], [1, 4, 5], [1, 5, 2]]
    )


@pytest.mark.parametrize("encoding", ["ascii", "binary_little_endian"])
def test_an_all_triangle_ply_reads_as_trimesh_reads_it(tmp_path, encoding):
    trimesh = pytest.importorskip("trimesh")
    pts, tri = icosphere(2, centre=(6e6, 6e6, 100.0))
    mesh = trimesh.Trimesh(pts, tri, process=False)
    mesh.visual.vertex_colors = [10, 20, 30, 255]
    path = tmp_path / "s.ply"
    path.write_bytes(trimesh.exchange.ply.export_ply(mesh, encoding=encoding))
    theirs = trimesh.load(str(path), process=False, force="mesh")
    points, triangles = read_mesh(path)
    assert len(points) == _ply_vertex_count(path) == len(pts)
    _same_corners(points, triangles, theirs)


def test_the_real_ply_fixture_reads_as_trimesh_reads_it():
    trimesh = pytest.importorskip("trimesh")
    theirs = trimesh.load(str(REAL / "featuretype.ply"), process=False, force="mesh")
    points, triangles = read_mesh(REAL / "featuretype.ply")
    assert len(points) == _ply_vertex_count(REAL / "featuretype.ply") == 5096
    _same_corners(points, triangles, theirs)  # float32 as declared


def _ply_vertex_count(path) -> int:
    """The vertex count a PLY file's header declares."""
    header = path.read_bytes().split(b"end_header", 1)[0].decode("ascii")
    return int(re.search(r"element vertex (\d+)", header).group(1))


def _same_corners(points, triangles, theirs):
    """Our triangles are trimesh's, corner by corner, in the same order.

    Compared per corner because trimesh 4.6 (the floor) drops vertices no
    face uses even with ``process=False``, where 5.x keeps them: what every
    version agrees on is each triangle's coordinates, in the file's order.
    Where trimesh kept every vertex, the vertices themselves must match too.
    """
    corners = np.asarray(theirs.vertices)[np.asarray(theirs.faces)]
    np.testing.assert_array_equal(points[triangles], corners)
    if len(theirs.vertices) == len(points):
        np.testing.assert_array_equal(points, theirs.vertices)
        np.testing.assert_array_equal(triangles, theirs.faces)


_GOOD_ASCII = (
    "ply\nformat ascii 1.0\nelement vertex 3\nproperty float x\nproperty float y\n"
    "property float z\nelement face 1\nproperty list uchar int vertex_indices\n"
    "end_header\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n"
)


@pytest.mark.parametrize(
    ("data", "message"),
    [
        (b"plx\nformat ascii 1.0\n", "no 'ply' first line"),
        (b"ply\nformat ascii 1.0\nelement vertex 3\n", "no 'end_header'"),
        (_GOOD_ASCII.replace("format ascii 1.0\n", ""), "no 'format' line"),
        (_GOOD_ASCII.replace("ascii", "utf8"), "header line 2"),
        (_GOOD_ASCII.replace("float z", "quad z"), "header line 6"),
        (_GOOD_ASCII.replace("float z", "float w"), "scalar x, y and z"),
        (_GOOD_ASCII.replace("vertex_indices", "corners"), "list property vertex_"),
        (_GOOD_ASCII.replace("uchar int", "uchar float"), "not integers"),
        (_GOOD_ASCII.replace("element vertex", "element point"), "no vertex element"),
        (_GOOD_ASCII.replace("3 0 1 2", "3 0 1 3"), "face 0 .*vertex index 3"),
        (_GOOD_ASCII.replace("3 0 1 2", "2 0 1"), "face 0 .*at least three"),
        (_GOOD_ASCII.replace("3 0 1 2", "3 0 1"), "ends inside the 'face'"),
        (_GOOD_ASCII.replace("3 0 1 2", "3 0 x 2"), "line 13: 'x' is not a number"),
        (_GOOD_ASCII.replace("3 0 1 2", "3 0 1.5 2"), "1.5 is not a whole"),
        (_GOOD_ASCII.replace("3 0 1 2", "-3 0 1 2"), "list length -3"),
        (_GOOD_ASCII.replace("face 1", "face 0"), "holds no triangles"),
    ],
)
def test_a_bad_ply_gets_an_error_naming_the_file(tmp_path, data, message):
    with pytest.raises(ValueError, match=message) as info:
        read_mesh(_write(tmp_path, "bad.ply", data))
    assert "bad.ply" in str(info.value)


@pytest.mark.parametrize("cut", [1, 5, 20])
def test_a_truncated_binary_ply_gets_an_error_naming_the_file(tmp_path, cut):
    header = _ply_header(
        "binary_little_endian", _BINARY_VERTEX, ["list uchar int vertex_indices"]
    )
    data = header + _binary_ply_body("<")
    with pytest.raises(ValueError, match="could not be read as PLY") as info:
        read_mesh(_write(tmp_path, "cut.ply", data[:-cut]))
    assert "cut.ply" in str(info.value)


# OBJ: the fast readers (whole tables, or tokens) give what the line-by-line
# reader gives, or step aside for it.


def test_obj_text_beyond_space_tab_cr_and_lf_is_left_to_the_general_reader():
    from geoml_math.adapters._obj import _ODD_SPACE

    odd = set()
    for code in range(0x110000):
        c = chr(code)
        if c in " \t\r\n":
            continue
        if c.isspace() or len(f"a{c}b".splitlines()) > 1:
            odd.add(c)
    assert odd == set(_ODD_SPACE)


@pytest.mark.parametrize(
    "text",
    [
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3\n",
        "v 0 0 0\r\nv 1 0 0\r\nv 0 1 0\r\nvn 0 0 1\r\nf 1//1 2//1 3//1\r\n",
        "# header\nv 0 0 0 1\nv 1 0 0 1\nv 0 1 0 1\nv 1 1 0 1\nf -4/1 -3/2 -1/3 -2/4\n",
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nf 1 2 3\nf 1 2 4 3 # a quad\n",
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nv 1 1 0\nf 1 2 \\\n 4 3\n  f 1 2 3\n",
    ],
)
def test_the_fast_obj_reader_reads_the_usual_files(text):
    from geoml_math.adapters._obj import _obj_fast, _obj_general

    data = text.encode("ascii")
    fast = _obj_fast(data)
    assert fast is not None
    general = _obj_general("m.obj", data)
    for ours, theirs in zip(fast, general):
        assert ours.dtype == theirs.dtype
        np.testing.assert_array_equal(ours, theirs)


@pytest.mark.parametrize(
    "text",
    [
        "v 0 0 0\nv 1 0 0\x0b\nv 0 1 0\nf 1 2 3\n",  # a vertical tab splits lines
        "v 0 0 0\nv 1\u00a00 0\nv 0 1 0\nf 1 2 3\n",  # a no-break space splits words
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2\\ 3\n",  # a backslash mid-line
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 3x\n",
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 99999999999999999999\n",
        "v 0 0 0\nv 1 0 0\nv 0 1 0 extra words\nf 1 2 3\n",
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 /2 3\n",
        "v 0 0 0\nv 1 0 0\nv 0 1 0\nf# 1 2 3\n",  # a face with no corners
    ],
)
def test_an_unusual_obj_is_left_to_the_general_reader(tmp_path, text):
    from geoml_math.adapters._obj import _obj_fast, _obj_general

    data = text.encode("utf-8")
    assert _obj_fast(data) is None
    try:
        expected = _obj_general("m.obj", data)
    except ValueError as exc:
        with pytest.raises(ValueError, match="m.obj: line 4"):
            raise exc
        with pytest.raises(ValueError, match="line 4"):
            _read_obj_text(tmp_path, data)
    else:
        for ours, theirs in zip(_read_obj_text(tmp_path, data), expected):
            np.testing.assert_array_equal(ours, theirs)


_FLOAT_TEXT = st.one_of(
    st.floats(allow_nan=False, allow_infinity=False).map(repr),
    st.floats(-1e7, 1e7).map(lambda x: f"{x:.6f}"),
    st.floats(-1e7, 1e7).map(lambda x: f"{x:.17E}"),
    st.integers(-(10**6), 10**6).map(str),
    st.sampled_from(["-0", ".5", "5.", "+1e-3", "1e400", "-.25E+2"]),
)
_SEP = st.sampled_from([" ", " ", " ", "  ", "\t", " \t "])


_OTHER_LINES = ["vt 0.5 0.5", "vn 0 0 1", "usemtl rock", "g top", "o A", "s 1",
                "mtllib a.mtl", "l 1 2", ""]  # fmt: skip
_CORNER_FORMS = ["{}", "{}/1", "{}//2", "{}/3/4"]


@st.composite
def _obj_text(draw):
    """OBJ text, whether it holds nothing the general reader refuses, and
    whether it is tidy: single spaces, one corner form, as many numbers on
    every v line, no indenting, continuation or comment after a statement
    (which the table reader must then read)."""
    tidy = draw(st.booleans())
    forms = [draw(st.sampled_from(_CORNER_FORMS))] if tidy else _CORNER_FORMS
    v_size = draw(st.integers(3, 6))
    lines, n_v, clean = [], 0, True
    for _ in range(draw(st.integers(1, 25))):
        kinds = "vvvvffffco" + ("" if tidy else "xb")
        kind = draw(st.sampled_from(kinds if n_v else "vvco"))
        sep = " " if tidy else draw(_SEP)
        if kind == "v":
            size = v_size if tidy else draw(st.integers(3, 6))
            numbers = draw(st.lists(_FLOAT_TEXT, min_size=size, max_size=size))
            line = "v" + sep + sep.join(numbers)
            n_v += 1
        elif kind == "f":
            corners = []
            for _ in range(draw(st.integers(3, 6))):
                if draw(st.integers(0, 30)) == 0:
                    index, clean = draw(st.sampled_from([0, n_v + 1, -n_v - 1])), False
                elif draw(st.booleans()):
                    index = draw(st.integers(1, n_v))
                else:
                    index = -draw(st.integers(1, n_v))
                corners.append(draw(st.sampled_from(forms)).format(index))
            line = "f" + sep + sep.join(corners)
        elif kind == "c":
            comments = ["# a comment", "#", "#  v 1 2 3"] + ([] if tidy else ["# \\"])
            line = draw(st.sampled_from(comments))
        elif kind == "o":
            line = draw(st.sampled_from(_OTHER_LINES + ([] if tidy else ["   "])))
        elif kind == "b":  # something the general reader refuses
            bad = ["v 1 2", "f 1 2", "v 1 x 3", "f 1 a 2", "v", "f#1 2 3", "v 1-2 3"]
            line = draw(st.sampled_from(bad))
            clean = False
        else:  # "x": inline comment or a continuation
            line = draw(
                st.sampled_from(["v 1 2 3 # tail", "v 1 \\\n 2 3", "f 1 1 \\\n1"])
            )
            n_v += line.startswith("v")
        if not tidy and draw(st.integers(0, 4)) == 0:
            line = draw(st.sampled_from([" ", "\t"])) + line
        if not tidy and draw(st.integers(0, 5)) == 0:
            line += draw(st.sampled_from([" ", "\t", " # note", "  #"]))
        lines.append(line)
    end = draw(st.sampled_from(["\n", "\r\n"]))
    text = end.join(lines) + draw(st.sampled_from([end, ""]))
    if draw(st.integers(0, 9)) == 0:
        text = "\ufeff" + text
    return text, clean, tidy


@given(_obj_text())
def test_the_fast_obj_readers_give_what_the_general_one_gives(case):
    from geoml_math.adapters._obj import (
        _obj_fast,
        _obj_general,
        _obj_table,
        _obj_tokens,
    )

    text, clean, tidy = case
    data = text.encode("utf-8")
    bare = data.removeprefix(b"\xef\xbb\xbf")
    fast, table, tokens = _obj_fast(data), _obj_table(bare), _obj_tokens(bare)
    try:
        general = _obj_general("m.obj", data)
    except ValueError:
        assert fast is None and table is None and tokens is None
        assert not clean
        return
    for got in (fast, table, tokens):
        if got is None:
            continue
        for ours, theirs in zip(got, general):
            assert ours.dtype == theirs.dtype and ours.shape == theirs.shape
            assert ours.tobytes() == theirs.tobytes()  # bit for bit, -0.0 too
    if clean:
        assert fast is not None and tokens is not None
        assert table is not None or not tidy


def test_a_huge_obj_index_is_a_value_error_naming_the_line(tmp_path):
    text = "v 0 0 0\nv 1 0 0\nv 0 1 0\nf 1 2 99999999999999999999\n"
    with pytest.raises(ValueError, match=r"m.obj: line 4: vertex index 9{20} "):
        _read_obj_text(tmp_path, text)
