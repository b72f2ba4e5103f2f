"""geoml_math.validate: the report of one surface, as a value.

Constructed meshes with each defect at a known place; a volume only where it
means something, and then the same wherever the reference point or unused
vertices are; the JSON valid against the shipped schema.
"""

from __future__ import annotations

import dataclasses
import json

import numpy as np
import pytest
from _meshes import box, read_only
from schema_check import check_schema, load_schema

from geoml_math.geometry._edges import edge_valence_counts
from geoml_math.validate import (
    DEFECT_CODES,
    NO_VOLUME_REASONS,
    SCHEMA_VERSION,
    WARNING_CODES,
    SurfaceReport,
    validate,
)
from tests.conftest import FIXTURES

MINE = np.array([588210.5, 6641871.25, 33.0])


def _two_boxes_and_a_sheet():
    """An outward unit cube, an inward 2 x 1 x 1 box, a flat open square."""
    a_pts, a_tri = box()
    b_pts, b_tri = box(lo=(3, 0, 0), hi=(5, 1, 1))
    sheet = np.array([[0, 0, 5], [1, 0, 5], [1, 1, 5], [0, 1, 5]], float)
    pts = np.vstack([a_pts, b_pts, sheet])
    tri = np.vstack([a_tri, b_tri[:, ::-1] + 8, [[16, 17, 18], [16, 18, 19]]])
    return pts, tri


def test_each_component_has_its_volume_or_says_why_not():
    r = validate(*read_only(*_two_boxes_and_a_sheet()))
    got = [(c.triangles, c.volume, c.outward, c.no_volume) for c in r.components]
    assert got == [
        (12, pytest.approx(1.0), True, ()),
        (12, pytest.approx(2.0), False, ()),
        (2, None, None, ("open",)),
    ]
    assert r.components[1].signed_volume == pytest.approx(-2.0)
    # Not every component is a body: no total, and why.
    assert r.volume is None and r.signed_volume is None
    assert r.no_volume == ("open",)
    assert r.inward_components == 1
    assert [d.code for d in r.defects()] == ["inward_components"]


def test_a_flipped_triangle_takes_the_volume_away():
    pts, tri = box()
    tri[4] = tri[4, ::-1]
    r = validate(pts, tri)
    assert r.closed and r.reversed_edges == 3
    assert r.volume is None
    assert r.components[0].no_volume == ("inconsistent_winding",)
    assert not r.components[0].consistently_wound


def test_two_cubes_on_one_edge_are_non_manifold_and_have_no_volume():
    p, t = box()
    q, u = box((1.0, 1.0, 0.0), (2.0, 2.0, 1.0))
    r = validate(np.vstack([p, q]), np.vstack([t, u + 8]))
    assert r.edge_valence == {"3": 0, "4": 1, "5+": 0}
    assert r.touching_edges == 1
    assert r.volume is None and "non_manifold" in r.no_volume


def test_the_shaft_has_no_volume_wherever_it_lies():
    """Issue 14: its 'signed volume' moved from 29.8 to 113.4 m3 with the
    reference point; with 63 reversed edges it is no volume at all."""
    from geoml_math.adapters._dxf import read_dxf

    mesh = read_dxf(FIXTURES / "real" / "shafts_small.dxf")
    r = validate(mesh.points, mesh.triangles)
    assert r.closed and r.reversed_edges == 63
    assert r.volume is None
    assert r.no_volume == ("non_manifold", "inconsistent_winding", "self_intersecting")
    assert r.self_intersections == 51


def test_unused_vertices_shift_nothing():
    pts, tri = box(lo=MINE, hi=MINE + [2.0, 3.0, 4.0])
    far = np.vstack([pts, MINE + [900.0, -700.0, 50.0], [0.0, 0.0, 0.0]])
    a, b = validate(pts, tri), validate(far, tri)
    assert b.vertices == a.vertices + 2
    assert (b.volume, b.area) == (a.volume, a.area)  # bit for bit
    assert a.volume == pytest.approx(24.0, rel=1e-12)
    np.testing.assert_array_equal(a.box, b.box)


@pytest.mark.parametrize("offset", [(0.0, 0.0, 0.0), (5.5e5, 6.0e6, 1.2e3)])
def test_volume_and_area_are_right_at_mine_grid_coordinates(offset):
    pts, tri = box(hi=(2.0, 3.0, 4.0))
    r = validate(pts + offset, tri)
    assert r.volume == pytest.approx(24.0, rel=1e-12)
    assert r.area == pytest.approx(52.0, rel=1e-12)


def test_slivers_are_counted_apart_from_degenerate_faces():
    """Issue 14: a zero-area face with three distinct collinear corners and a
    1e-9 m sliver were 'no defects'."""
    pts = np.array(
        [[0, 0, 0], [10, 0, 0], [5, 8, 0], [5, -1e-9, 0], [20, 0, 0], [0, 0, 0]],
        float,
    )
    tri = [[0, 1, 2], [0, 3, 1], [0, 1, 4], [0, 5, 2]]  # the last: degenerate
    r = validate(pts, tri)
    assert r.sliver_faces.tolist() == [1, 2]
    assert r.degenerate_faces == 1
    codes = {d.code: d.count for d in r.defects()}
    assert codes["sliver_faces"] == 2 and codes["degenerate_faces"] == 1
    # Thresholds are the caller's: with every test off only the collinear
    # face is left (zero area within rounding is always a sliver).
    off = validate(pts, tri, area_ratio=0, min_angle=0, min_edge=0)
    assert off.sliver_faces.tolist() == [2]


@pytest.mark.parametrize(
    "name", ["shafts_small.dxf", "3dface.dxf", "joined_tetrahedra.obj", "wallhole.obj"]
)
def test_edge_valence_is_the_geometrys_count(name):
    from geoml_math.adapters._dxf import read_dxf
    from geoml_math.adapters._files import read_mesh

    path = FIXTURES / "real" / name
    if name.endswith(".dxf"):
        pts, tri = read_dxf(path)[:3:2]
    else:
        pts, tri = read_mesh(path)
    v = edge_valence_counts(pts, tri)
    assert validate(pts, tri).edge_valence == {
        "3": v.on_3,
        "4": v.on_4,
        "5+": v.on_5_or_more,
    }


def test_an_empty_surface_is_the_defect_no_triangles():
    r = validate(np.zeros((0, 3)), np.zeros((0, 3), dtype=int))
    assert [d.code for d in r.defects()] == ["no_triangles"]
    assert r.volume is None and r.no_volume == ("no_triangles",)
    assert r.to_json()["bounding_box"] == {"min": None, "max": None, "diagonal": 0.0}


def test_the_report_is_a_frozen_value():
    r = validate(*box())
    with pytest.raises(dataclasses.FrozenInstanceError):
        r.triangles = 3
    assert isinstance(r, SurfaceReport)


@pytest.mark.parametrize(
    ("kwargs", "error", "match"),
    [
        ({"precision": 2.5}, TypeError, "precision"),
        ({"precision": 400}, ValueError, "precision"),
        ({"min_angle": -1}, ValueError, "min_angle"),
    ],
)
def test_bad_arguments_are_refused_by_name(kwargs, error, match):
    with pytest.raises(error, match=match):
        validate(*box(), **kwargs)


def test_a_triangle_index_out_of_range_is_refused():
    pts, tri = box()
    tri[3, 1] = 99
    with pytest.raises(ValueError, match="99"):
        validate(pts, tri)


# --- the JSON and its schema ---------------------------------------------------


def test_every_defect_code_and_reason_is_in_the_schema():
    schema = load_schema()
    codes = schema["$defs"]["defect"]["properties"]["code"]["enum"]
    assert codes == [*DEFECT_CODES, "no_triangles", *WARNING_CODES]
    reasons = schema["$defs"]["no_volume"]["items"]["enum"]
    assert reasons == [*NO_VOLUME_REASONS, "no_triangles"]
    assert schema["properties"]["schema_version"]["const"] == SCHEMA_VERSION


@pytest.mark.parametrize(
    "build", [_two_boxes_and_a_sheet, box], ids=["boxes_and_sheet", "cube"]
)
def test_a_report_is_valid_json_of_the_schema(build):
    report = json.loads(json.dumps(validate(*build()).to_json()))
    check_schema(report, load_schema()["$defs"]["report"], load_schema())


def test_the_schema_check_refuses_what_the_schema_does_not_allow():
    schema = load_schema()
    report = validate(*box()).to_json()
    for bad in (
        {**report, "volume": "1.0"},  # a string
        {**report, "no_volume": ["leaky"]},  # not a reason code
        {k: v for k, v in report.items() if k != "area"},  # missing
        {**report, "surprise": 1},  # not in the schema
    ):
        with pytest.raises(AssertionError):
            check_schema(bad, schema["$defs"]["report"], schema)


# --------------------------------------------------------------------------
# validate_file and progress
# --------------------------------------------------------------------------


def _same_report(a, b):
    """Two reports equal field by field (floats bit for bit)."""
    assert a.to_json() == b.to_json()
    np.testing.assert_array_equal(a.sliver_faces, b.sliver_faces)


@pytest.mark.parametrize(
    "name", ["constructed/sheet_two_layers.dxf", "real/3dface.dxf", "real/104.dxf"]
)
def test_validate_file_is_validate_on_the_file_and_on_each_layer(name):
    from geoml_math._loading import layer_meshes, load_surface
    from geoml_math.validate import validate_file

    path = FIXTURES / name
    found = validate_file(path, intersections=True)
    loaded = load_surface(path)
    assert (found.file, found.format) == (str(path), "dxf")
    assert found.entities == loaded.entity_counts
    _same_report(found.report, validate(loaded.points, loaded.triangles))
    expected = {n: validate(p, t) for n, p, t in layer_meshes(loaded)}
    assert list(found.layers) == list(expected)
    for n in expected:
        _same_report(found.layers[n], expected[n])


def test_validate_file_of_a_file_without_layers():
    from geoml_math.validate import validate_file

    found = validate_file(FIXTURES / "constructed" / "cube_hole.obj", precision=5)
    assert found.format == "obj" and found.layers is None and found.entities is None
    assert found.report.open_edges > 0


def test_a_file_report_survives_pickling():
    import pickle

    from geoml_math.validate import FileReport, validate_file

    found = validate_file(FIXTURES / "constructed" / "sheet_two_layers.dxf")
    back = pickle.loads(pickle.dumps(found))
    assert isinstance(back, FileReport)
    assert (back.file, back.format, back.entities) == (
        found.file,
        found.format,
        found.entities,
    )
    _same_report(back.report, found.report)
    assert list(back.layers) == list(found.layers)
    for n in found.layers:
        _same_report(back.layers[n], found.layers[n])
    # The function itself pickles by reference (for process pools, Dask).
    assert pickle.loads(pickle.dumps(validate_file)) is validate_file
    with pytest.raises(dataclasses.FrozenInstanceError):
        found.file = "other"


def test_validate_file_checks_its_options_before_reading():
    from geoml_math.validate import validate_file

    missing = FIXTURES / "no_such_file.dxf"
    with pytest.raises(ValueError, match="precision"):
        validate_file(missing, precision=101)
    with pytest.raises(ValueError, match="min_angle"):
        validate_file(missing, min_angle=90)
    with pytest.raises(FileNotFoundError):
        validate_file(missing)


def test_validate_file_passes_the_insert_bounds(tmp_path):
    from test_loading import _nested_inserts

    from geoml_math.validate import validate_file

    path = tmp_path / "deep.dxf"
    _nested_inserts(path, 4)
    assert validate_file(path).report.triangles == 1
    with pytest.raises(ValueError, match="INSERT"):
        validate_file(path, max_insert_depth=2)


def test_validate_reports_its_phases_in_order():
    from geoml_math.validate import PHASES

    calls = []
    validate(*box(), progress=lambda *a: calls.append(a))
    n = len(PHASES)
    assert calls == [(p, i, n) for i, p in enumerate(PHASES)] + [(PHASES[-1], n, n)]


def test_validate_file_reports_reading_checking_and_layers():
    from geoml_math.validate import PHASES, validate_file

    calls = []
    validate_file(
        FIXTURES / "constructed" / "sheet_two_layers.dxf",
        progress=lambda *a: calls.append(a),
    )
    stages = list(dict.fromkeys(c[0] for c in calls))
    assert set(PHASES) <= set(stages)
    assert stages.index("weld") < stages.index("layers")
    assert calls[-1][0] == "layers" and calls[-1][1] == calls[-1][2]


def test_a_one_layer_file_on_every_point_shares_the_files_report(tmp_path):
    from geoml_math.adapters import write_dxf

    from geoml_math.validate import validate_file

    pts, tri = box()
    whole = tmp_path / "box.dxf"
    write_dxf(whole, pts, tri, entity="mesh", layers="ore")
    found = validate_file(whole)
    assert found.layers["ore"] is found.report
    _same_report(found.report, validate(pts, tri))
    # An unused vertex: the layer (the points its triangles use) is not the
    # file, and is validated on its own.
    spare = tmp_path / "spare.dxf"
    write_dxf(spare, np.vstack([pts, [[0.5, 0.5, 0.5]]]), tri, entity="mesh")
    found = validate_file(spare)
    assert found.report.vertices == 9 and found.layers["0"].vertices == 8
    _same_report(found.layers["0"], validate(pts, tri))


# --- the crossing search's budget (issue 16) ----------------------------------


def _cube_and_copies(copies):
    """A unit cube (no crossing) and, far off, ``copies`` copies of one
    triangle: every pair of them crosses."""
    pts, tri = box()
    tri_pts = np.array([[10, 10, 10], [11, 10, 10], [10, 11, 10]], float)
    return np.vstack([pts, tri_pts]), np.vstack([tri, np.tile([8, 9, 10], (copies, 1))])


def test_crossing_pairs_budget_stopped_is_at_least_and_takes_every_volume():
    pts, tri = _cube_and_copies(200)  # 19,900 pairs
    r = validate(pts, tri, max_crossing_pairs=50)
    assert r.crossing_search_complete is False
    assert 50 < r.self_intersections <= 19_900  # here one chunk held them all
    assert r.crossing_pairs.shape == (min(r.self_intersections, 1000), 2)
    assert (r.crossing_pairs >= 12).all()  # all among the copies
    # the cube had no pair found, but may have had one: no volume, and why
    cube, copies = r.components
    assert cube.self_intersecting is None and cube.volume is None
    assert cube.no_volume == ("crossing_search_stopped",)
    assert copies.self_intersecting is True and copies.volume is None
    assert r.volume is None and "crossing_search_stopped" in r.no_volume
    (d,) = [d for d in r.defects() if d.code == "self_intersections"]
    assert d.count == r.self_intersections
    assert d.message == f"at least {r.self_intersections:,} pairs of crossing triangles"
    data = json.loads(json.dumps(r.to_json()))
    check_schema(data, load_schema()["$defs"]["report"], load_schema())
    assert data["crossing_search_complete"] is False
    assert data["per_component"][0]["no_volume"] == ["crossing_search_stopped"]


def test_crossing_pairs_budget_listing_keeps_the_first_and_counts_all():
    pts, tri = _cube_and_copies(60)  # 1,770 pairs
    every = validate(pts, tri, listed_crossing_pairs=None)
    assert every.self_intersections == every.crossing_pairs.shape[0] == 1770
    r = validate(pts, tri)  # the default lists 1,000
    assert r.crossing_search_complete is True and r.self_intersections == 1770
    np.testing.assert_array_equal(r.crossing_pairs, every.crossing_pairs[:1000])
    r = validate(pts, tri, listed_crossing_pairs=3)
    assert r.crossing_pairs.tolist() == [[12, 13], [12, 14], [12, 15]]
    assert r.to_json()["crossing_pairs"] == [[12, 13], [12, 14], [12, 15]]
    assert r.to_json()["self_intersections"] == 1770
    # the cube's volume stands: the search ran to its end and found none there
    assert r.components[0].volume == pytest.approx(1.0)
    assert r.components[0].self_intersecting is False


def test_crossing_pairs_budget_not_reached_or_not_looked_for():
    pts, tri = _cube_and_copies(5)
    r = validate(pts, tri, max_crossing_pairs=10)  # exactly 10 pairs: complete
    assert r.crossing_search_complete is True and r.self_intersections == 10
    assert r.components[0].volume == pytest.approx(1.0)
    r = validate(pts, tri, intersections=False)
    assert r.crossing_pairs is None and r.self_intersections is None
    assert r.crossing_search_complete is None
    assert r.to_json()["crossing_search_complete"] is None


@pytest.mark.parametrize(
    ("kwargs", "error"),
    [
        ({"max_crossing_pairs": -1}, ValueError),
        ({"max_crossing_pairs": 2.0}, TypeError),
        ({"listed_crossing_pairs": -5}, ValueError),
        ({"listed_crossing_pairs": True}, TypeError),
    ],
)
def test_crossing_pairs_budget_refuses_what_is_not_a_count(kwargs, error):
    from geoml_math.validate import validate_file

    (name,) = kwargs
    with pytest.raises(error, match=name):
        validate(*box(), **kwargs)
    with pytest.raises(error, match=name):  # before reading
        validate_file(FIXTURES / "no_such_file.dxf", **kwargs)


# --- a triangle soup: a warning (issue 19) ------------------------------------


def _loose_triangles(n, offset=0.0):
    """``n`` separate triangles, 2 units apart along x: they share nothing
    and cross nothing."""
    base = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], float)
    pts = np.vstack([base + [2.0 * k, 0, 0] for k in range(n)]) + offset
    return pts, np.arange(3 * n).reshape(n, 3)


def _with_boxes(pts, tri, boxes):
    for k in range(boxes):
        b_pts, b_tri = box(lo=(0, 5 + 2 * k, 0), hi=(1, 6 + 2 * k, 1))
        tri = np.vstack([tri, b_tri + len(pts)])
        pts = np.vstack([pts, b_pts])
    return pts, tri


@pytest.mark.parametrize("offset", [0.0, MINE], ids=["origin", "mine-grid"])
def test_a_soup_of_100_separate_triangles_is_a_warning_not_a_defect(offset):
    r = validate(*_loose_triangles(100, offset))
    assert r.single_triangle_components == 100 and r.soup
    assert r.defects() == ()  # no defect: no crossing, nothing non-manifold
    (w,) = r.warnings()
    assert (w.code, w.count) == ("triangle_soup", 100)
    assert w.message == (
        "a triangle soup: 100 of 100 components are single triangles, "
        "sharing no vertex once welded"
    )
    assert r.defects(strict=True) == (w,)
    data = json.loads(json.dumps(r.to_json()))
    assert data["soup"] is True and data["single_triangle_components"] == 100
    check_schema(data, load_schema()["$defs"]["report"], load_schema())


def test_a_closed_body_or_a_sheet_of_pairs_is_no_soup():
    r = validate(*box())
    assert not r.soup and r.single_triangle_components == 0 and r.warnings() == ()
    pts, tri = _loose_triangles(40)  # 20 two-triangle pieces: 3dface.dxf's kind
    tri = tri.reshape(20, 6)[:, [0, 1, 2, 1, 3, 2]].reshape(40, 3)
    r = validate(pts, tri)
    assert len(r.components) == 20 and r.single_triangle_components == 0
    assert not r.soup


@pytest.mark.parametrize(
    ("singles", "boxes", "soup"),
    [(10, 9, True), (10, 10, False), (9, 0, False), (11, 10, True)],
    ids=["10-of-19", "10-of-20", "9-alone", "11-of-21"],
)
def test_a_soup_is_more_than_half_single_triangles_and_at_least_10(
    singles, boxes, soup
):
    from geoml_math.validate import SOUP_MIN_SINGLES, SOUP_SHARE

    assert (SOUP_SHARE, SOUP_MIN_SINGLES) == (0.5, 10)
    r = validate(*_with_boxes(*_loose_triangles(singles), boxes))
    assert len(r.components) == singles + boxes
    assert r.soup is soup and bool(r.warnings()) is soup
