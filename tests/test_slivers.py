"""sliver_faces and drop_slivers (geometry/_slivers.py).

Each reason is tested at a known place, on constructed meshes at the origin
and at mine-grid coordinates; the repairs are judged by the library's edge
counts and by areas and volumes computed here.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from geoml_math.adapters import read_mesh
from hypothesis import given, settings
from hypothesis import strategies as st

from geoml_math.geometry import (
    area,
    drop_degenerate_faces,
    edge_defects,
    open_edges,
    signed_volume,
)
from geoml_math.geometry._slivers import drop_slivers, sliver_faces
from tests._meshes import box, grid_sheet, icosphere, read_only

MINE = np.array([5.5e5, 6.0e6, 1.2e3])
OFFSETS = pytest.mark.parametrize("offset", [np.zeros(3), MINE], ids=["origin", "mine"])
REAL = Path(__file__).resolve().parents[1] / "fixtures" / "real"


def reasons(s, i):
    """The names of the masks true at triangle i."""
    return {k for k, v in s._asdict().items() if v[i]}


def with_face(points, triangles, corners):
    """Append a triangle on new corners; return the mesh and its index."""
    k = len(points)
    p = np.vstack([points, corners])
    return p, np.vstack([triangles, [[k, k + 1, k + 2]]]), len(triangles)


# --------------------------------------------------------------------------
# sliver_faces
# --------------------------------------------------------------------------
@OFFSETS
def test_a_clean_icosphere_has_no_slivers(offset):
    p, t = icosphere(3, radius=10.0)
    s = sliver_faces(p + offset, t)
    assert not any(v.any() for v in s)


@OFFSETS
def test_a_1e_9_m_sliver_on_a_10_m_face_is_found(offset):
    p, t = box(hi=(10, 10, 10))
    corners = [[0, 20, 0], [10, 20, 0], [5, 20 + 1e-9, 0]]
    p, t, i = with_face(p, t, corners)
    s = sliver_faces(p + offset, t)
    assert np.flatnonzero(s.sliver).tolist() == [i]
    assert {"sliver", "flat", "sharp", "cap"} <= reasons(s, i)
    assert "needle" not in reasons(s, i)


@OFFSETS
def test_three_distinct_corners_in_a_line_are_collinear_not_degenerate(offset):
    p, t = box()
    corners = [[0.1, 3.0, 0.3], [0.2, 3.0, 0.3], [0.7, 3.0, 0.3]]  # not exact
    p, t, i = with_face(p, t, corners)
    s = sliver_faces(p + offset, t)
    assert np.flatnonzero(s.collinear).tolist() == [i]
    assert reasons(s, i) == {"sliver", "collinear", "flat", "sharp", "cap"}


@OFFSETS
def test_two_corners_on_one_welded_vertex_are_degenerate_not_a_sliver(offset):
    p, t = box()
    p, t, i = with_face(p, t, [[0, 3, 0], [1, 3, 0], [1, 3, 1e-8]])
    assert not sliver_faces(p + offset, t).sliver.any()
    t = np.vstack([t, [[0, 0, 1]]])
    assert not sliver_faces(p + offset, t).sliver.any()


@OFFSETS
def test_a_needle_is_sharp_and_flat_with_its_short_edge_on_two_close_corners(offset):
    p, t = box()
    corners = [[0, 3, 0], [1000, 3, 0], [1000, 3.001, 0]]
    p, t, i = with_face(p, t, corners)
    s = sliver_faces(p + offset, t)
    assert reasons(s, i) == {"sliver", "flat", "sharp", "needle"}


@OFFSETS
def test_a_tiny_well_shaped_face_is_short_only(offset):
    p, t = box()
    corners = [[0, 3, 0], [5e-6, 3, 0], [2.5e-6, 3 + 4e-6, 0]]
    p, t, i = with_face(p, t, corners)
    s = sliver_faces(p + offset, t)
    assert reasons(s, i) == {"sliver", "short"}
    assert not sliver_faces(p + offset, t, min_edge=1e-6).sliver.any()
    # The default follows the precision: ten units of its last place.
    assert not sliver_faces(p + offset, t, precision=7).sliver.any()


def test_each_threshold_is_configurable_and_zero_turns_it_off():
    p, t = box()
    corners = [[0, 3, 0], [1, 3, 0], [0.5, 3.001, 0]]  # ratio 5e-4, 0.11 degrees
    p, t, i = with_face(p, t, corners)
    assert not sliver_faces(p, t).sliver.any()
    assert reasons(sliver_faces(p, t, area_ratio=1e-3), i) == {"sliver", "flat", "cap"}
    assert reasons(sliver_faces(p, t, min_angle=0.2), i) == {"sliver", "sharp", "cap"}
    s = sliver_faces(p, t, area_ratio=0, min_angle=0, min_edge=0)
    assert not s.sliver.any()


@pytest.mark.parametrize(
    ("kwargs", "error", "match"),
    [
        ({"area_ratio": -1.0}, ValueError, "area_ratio must not be negative"),
        ({"min_angle": 61.0}, ValueError, "min_angle must be at most 60"),
        ({"min_angle": float("nan")}, ValueError, "min_angle must be finite"),
        ({"min_edge": "1"}, TypeError, "min_edge must be a real number"),
        ({"precision": 6.5}, TypeError, "precision must be an integer"),
    ],
)
@pytest.mark.parametrize("fn", [sliver_faces, drop_slivers])
def test_bad_thresholds_are_refused_naming_them(fn, kwargs, error, match):
    with pytest.raises(error, match=match):
        fn(*box(), **kwargs)


def test_no_triangles_no_slivers():
    p, _ = box()
    s = sliver_faces(p, np.zeros((0, 3), dtype=np.int64))
    assert all(v.shape == (0,) for v in s)


def test_the_real_fixtures_with_slivers_have_them_where_expected():
    # wallhole.obj: caps on T-junctions of a wall; 7_8ths_cube.stl: a face
    # whose third corner is 1e-5 off the 56 m diagonal of the top.
    p, t = read_mesh(REAL / "wallhole.obj")
    s = sliver_faces(p, t)
    assert s.collinear.sum() == 11 and (s.sliver == s.collinear).all()
    p, t = read_mesh(REAL / "7_8ths_cube.stl")
    s = sliver_faces(p, t)
    assert s.sliver.sum() == 1 and s.cap.sum() == 1 and not s.collinear.any()


# --------------------------------------------------------------------------
# drop_slivers
# --------------------------------------------------------------------------
def t_junction_cap(points, triangles, face, corner=0):
    """Split ``face`` at a new point on its edge ``corner -> corner + 1``
    and close the gap with the collinear cap ``(u, v, w)``: a zero-area
    triangle in a strip, the neighbour across (u, v) untouched."""
    u, v, x = triangles[face, [corner, (corner + 1) % 3, (corner + 2) % 3]]
    k = len(points)
    p = np.vstack([points, (points[u] + points[v]) / 2])
    t = np.vstack([triangles, [[u, k, x], [k, v, x], [u, v, k]]])
    return p, np.delete(t, face, axis=0), len(t) - 2


@OFFSETS
def test_a_collinear_cap_in_a_strip_goes_by_splitting_its_neighbour(offset):
    p, t = grid_sheet(4, 3)
    p, t, cap = t_junction_cap(p + offset, t, face=4, corner=2)
    assert sliver_faces(p, t).collinear.tolist() == [False] * cap + [True]
    before = edge_defects(p, t)
    out = drop_slivers(p, t)
    assert out.split == 1 and out.collapsed == 0 and out.dropped == 1
    assert len(out.triangles) == len(t)
    assert not sliver_faces(p, out.triangles).sliver.any()
    assert edge_defects(p, out.triangles) == before
    assert area(p, out.triangles) == pytest.approx(area(p, t), rel=1e-12)


@OFFSETS
def test_a_closed_body_stays_closed_and_keeps_its_volume(offset):
    p, t = icosphere(2)
    p, t, _ = t_junction_cap(p + offset, t, face=17, corner=1)
    assert edge_defects(p, t) == (0, 0)
    out = drop_slivers(p, t)
    assert out.split == 1
    assert edge_defects(p, out.triangles) == (0, 0)
    assert signed_volume(p, out.triangles) == pytest.approx(signed_volume(p, t))
    assert not sliver_faces(p, out.triangles).sliver.any()


@OFFSETS
def test_a_needle_pair_is_collapsed_without_opening_an_edge(offset):
    # Split an interior edge of a 10 m grid 2e-6 m from one end: two needles,
    # one either side, on the short edge.
    p, t = grid_sheet(4, 3)
    p = p * 10 + offset
    t = t.copy()
    f = 4
    u, v, x = t[f]
    g = next(i for i in range(len(t)) if i != f and {u, v} <= set(t[i]))
    y = next(c for c in t[g] if c not in (u, v))
    w = len(p)
    p = np.vstack([p, p[u] + 2e-6 * (p[v] - p[u]) / np.linalg.norm(p[v] - p[u])])
    faces = [[u, w, x], [w, v, x], [w, u, y], [v, w, y]]
    t = np.vstack([np.delete(t, [f, g], axis=0), faces])
    s = sliver_faces(p, t)
    assert s.needle.sum() == 2
    before = edge_defects(p, t)
    out = drop_slivers(p, t)
    assert out.collapsed == 1 and len(out.triangles) == len(t) - 2
    assert edge_defects(p, out.triangles) == before
    assert not sliver_faces(p, out.triangles).sliver.any()
    assert area(p, out.triangles) == pytest.approx(area(p, t), rel=1e-9)


def test_a_cap_on_an_open_edge_is_dropped_and_no_edge_opens_but_the_outline():
    p, t = grid_sheet(4, 3)
    # A cap on the bottom outline (y = 0), its third corner 1e-9 inside.
    k = len(p)
    p = np.vstack([p, [[1.5, 1e-9, 0.0]]])
    t = t.copy()
    f = next(i for i in range(len(t)) if {1, 2} <= set(t[i]))
    u, v = (1, 2)
    rest = [c for c in t[f] if c not in (u, v)][0]
    t = np.vstack([np.delete(t, f, axis=0), [[u, k, rest], [k, v, rest], [u, v, k]]])
    out = drop_slivers(p, t)
    assert out.split == 0 and out.dropped == 1
    assert open_edges(p, out.triangles) == open_edges(p, t) + 1  # through k
    assert not sliver_faces(p, out.triangles).sliver.any()


def test_a_clean_mesh_comes_back_as_it_was():
    p, t = icosphere(2)
    out = drop_slivers(p, t)
    assert out.points is p
    np.testing.assert_array_equal(out.triangles, t)
    np.testing.assert_array_equal(out.source, np.arange(len(t)))
    assert (out.split, out.collapsed, out.dropped) == (0, 0, 0)


def test_inputs_are_never_written_into():
    p, t = grid_sheet(4, 3)
    p, t, _ = t_junction_cap(p, t, face=4, corner=2)
    rp, rt = read_only(p, t)
    out = drop_slivers(rp, rt)
    assert out.split == 1
    np.testing.assert_array_equal(rt, t)


def test_the_real_fixtures_lose_their_slivers_and_open_nothing():
    for name in ("wallhole.obj", "7_8ths_cube.stl"):
        p, t = drop_degenerate_faces(*read_mesh(REAL / name))
        out = drop_slivers(p, t)
        assert not sliver_faces(p, out.triangles).sliver.any()
        assert edge_defects(p, out.triangles) == edge_defects(p, t) == (0, 0)
        vol = signed_volume(p, t)
        assert signed_volume(p, out.triangles) == pytest.approx(vol, rel=1e-12)


@settings(max_examples=20, deadline=None)
@given(
    st.integers(0, 79),
    st.integers(0, 2),
    st.integers(1, 3),
    st.booleans(),
)
def test_no_edge_opens_and_no_area_is_lost_wherever_the_caps_are(
    face, corner, n_caps, offset
):
    p, t = icosphere(1)
    p = p + (MINE if offset else 0)
    for k in range(n_caps):  # caps on distinct original faces (deleted below)
        p, t, _ = t_junction_cap(p, t, face=(face + 7 * k) % (80 - k), corner=corner)
    before = edge_defects(p, t)
    out = drop_slivers(p, t)
    assert out.split >= 1
    after = edge_defects(p, out.triangles)
    assert after[0] <= before[0] and after[1] <= before[1]
    assert area(p, out.triangles) == pytest.approx(area(p, t), rel=1e-9)


def test_without_welding_two_corners_a_hair_apart_make_a_sliver_not_a_degenerate():
    p, t = box()
    p, t, i = with_face(p, t, [[0, 3, 0], [1, 3, 0], [1, 3, 1e-8]])
    assert not sliver_faces(p, t).sliver.any()
    s = sliver_faces(p, t, precision=None)
    assert np.flatnonzero(s.sliver).tolist() == [i]
    assert {"short", "needle"} <= reasons(s, i)
