"""Tests for geoml_math.adapters._convert: mesh arguments to arrays and back."""

from __future__ import annotations

import numpy as np
import pytest
import trimesh
from geoml_math.adapters._convert import to_arrays, to_polydata, to_trimesh

from tests._meshes import box, read_only, soup

pv = pytest.importorskip("pyvista")


def polydata(points, triangles):
    faces = np.column_stack([np.full(len(triangles), 3), triangles]).ravel()
    return pv.PolyData(np.asarray(points, dtype=float), faces=faces)


@pytest.mark.parametrize(
    "wrap",
    [
        lambda p, t: (p, t),
        lambda p, t: [p.tolist(), t.tolist()],
        lambda p, t: trimesh.Trimesh(p, t, process=False),
        polydata,
    ],
    ids=["tuple", "list", "trimesh", "polydata"],
)
def test_every_kind_of_mesh_gives_the_same_arrays(wrap):
    points, triangles = soup(*box())  # 36 unwelded corners: must stay 36
    p, t = to_arrays(wrap(points, triangles))
    assert p.dtype == np.float64 and t.dtype == np.int64
    np.testing.assert_array_equal(p, points)
    np.testing.assert_array_equal(t, triangles)


def test_polydata_quads_are_triangulated_on_the_same_points():
    points, _ = box()
    quads = np.array(
        [
            [0, 3, 2, 1],
            [4, 5, 6, 7],
            [0, 1, 5, 4],
            [2, 3, 7, 6],
            [1, 2, 6, 5],
            [3, 0, 4, 7],
        ]
    )
    mesh = pv.PolyData(points, faces=np.column_stack([np.full(6, 4), quads]).ravel())
    p, t = to_arrays(mesh)
    np.testing.assert_array_equal(p, points)
    assert t.shape == (12, 3)
    # every triangle lies within one quad of the original
    quad_sets = [set(q) for q in quads.tolist()]
    assert all(any(set(tr) <= q for q in quad_sets) for tr in t.tolist())


def test_polydata_triangle_strips_are_triangulated():
    points = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0], [0, 2, 0.0]])
    mesh = pv.PolyData(points, strips=np.array([5, 0, 1, 2, 3, 4]))
    p, t = to_arrays(mesh)
    np.testing.assert_array_equal(p, points)
    assert t.shape == (3, 3)


def test_to_trimesh_keeps_unwelded_vertices_and_face_order():
    points, triangles = soup(*box())
    m = to_trimesh(points, triangles)
    assert isinstance(m, trimesh.Trimesh)
    np.testing.assert_array_equal(m.vertices, points)
    np.testing.assert_array_equal(m.faces, triangles)


def test_to_polydata_round_trips_through_to_arrays():
    points, triangles = soup(*box())
    m = to_polydata(points, triangles)
    assert isinstance(m, pv.PolyData) and m.n_cells == 12
    p, t = to_arrays(m)
    np.testing.assert_array_equal(p, points)
    np.testing.assert_array_equal(t, triangles)


def test_read_only_inputs_are_accepted_and_unmodified():
    points, triangles = read_only(*box())
    before = points.copy(), triangles.copy()
    to_trimesh(points, triangles)
    to_polydata(points, triangles)
    p, t = to_arrays((points, triangles))
    np.testing.assert_array_equal(points, before[0])
    np.testing.assert_array_equal(triangles, before[1])


def test_empty_mesh_is_refused_naming_the_argument():
    with pytest.raises(ValueError, match="body triangles is empty"):
        to_arrays((np.zeros((3, 3)), np.zeros((0, 3), dtype=int)), "body")


def test_empty_mesh_is_allowed_when_asked():
    p, t = to_arrays((np.zeros((3, 3)), []), allow_empty=True)
    assert p.shape == (3, 3) and t.shape == (0, 3)


def test_polydata_without_faces_is_an_empty_mesh():
    with pytest.raises(ValueError, match="mesh triangles is empty"):
        to_arrays(pv.PolyData(np.random.default_rng(0).random((5, 3))))


@pytest.mark.parametrize(
    ("mesh", "error", "match"),
    [
        ("cube.stl", TypeError, "mesh must be a pyvista.PolyData"),
        (np.zeros((8, 3)), TypeError, "mesh must be a pyvista.PolyData"),
        ((np.zeros((3, 3)), [[0, 1, 2]], None), ValueError, "length 3"),
        (
            (np.zeros((3, 2)), [[0, 1, 2]]),
            ValueError,
            r"points must be a \(n, 3\)",
        ),
        (([[0, 0, np.nan], [1, 0, 0], [0, 1, 0]], [[0, 1, 2]]), ValueError, "finite"),
        (
            (np.zeros((3, 3)), [[0, 1, 3]]),
            ValueError,
            "index vertex 3 but points",
        ),
        ((np.zeros((3, 3)), [[0, -1, 2]]), ValueError, "negative index"),
        ((np.zeros((3, 3)), [[0.0, 1.0, 2.0]]), TypeError, "integer vertex indices"),
    ],
    ids=["string", "bare-array", "triple", "2d", "nan", "range", "negative", "float"],
)
def test_bad_meshes_raise_naming_the_argument(mesh, error, match):
    with pytest.raises(error, match=match):
        to_arrays(mesh)


def test_non_polydata_pyvista_objects_are_refused():
    grid = pv.ImageData(dimensions=(2, 2, 2)).cast_to_unstructured_grid()
    with pytest.raises(TypeError, match="extract its surface"):
        to_arrays(grid)


def test_a_bare_vtk_polydata_is_read_like_a_pyvista_one():
    points, triangles = box()
    from vtkmodules.vtkCommonDataModel import vtkPolyData

    bare = vtkPolyData()  # no pyvista wrapper
    bare.ShallowCopy(polydata(points, triangles))
    p, t = to_arrays(bare)
    np.testing.assert_array_equal(p, points)
    np.testing.assert_array_equal(t, triangles)
