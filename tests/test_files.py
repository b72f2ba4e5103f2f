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
