"""OBJ, PLY, STL and OFF files (geoml_math.adapters._files)."""

from __future__ import annotations

import numpy as np
import pytest
from geoml_math.adapters._files import (
    atomic_output,
    mesh_format,
    read_mesh,
    write_mesh,
)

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
