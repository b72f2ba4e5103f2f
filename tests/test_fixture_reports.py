"""Every fixture checked by the CLI against its reviewed expected report."""

from __future__ import annotations

import json
import math

import numpy as np
import pytest
from geoml_math.adapters._dxf import read_dxf, write_dxf
from schema_check import check_schema, load_schema

from fixtures.expected.make_expected import fixture_files
from geoml_math.cli import main
from tests.conftest import FIXTURES, ROOT

EXPECTED = FIXTURES / "expected"
FILES = sorted(p.as_posix() for p in fixture_files())


def _same(actual, expected, where=""):
    """Equal, floats to 1e-9 relative (1e-9 absolute near zero)."""
    if isinstance(expected, dict):
        assert set(actual) == set(expected), where
        for key in expected:
            _same(actual[key], expected[key], f"{where}.{key}")
    elif isinstance(expected, list):
        assert len(actual) == len(expected), where
        for i, (a, e) in enumerate(zip(actual, expected)):
            _same(a, e, f"{where}[{i}]")
    elif isinstance(expected, float) and not isinstance(expected, bool):
        assert math.isclose(actual, expected, rel_tol=1e-9, abs_tol=1e-9), (
            f"{where}: {actual} != {expected}"
        )
    else:
        assert actual == expected, f"{where}: {actual!r} != {expected!r}"


def test_every_fixture_has_an_expected_report():
    names = {f"{f.rsplit('/', 1)[1]}.json" for f in FILES}
    have = {p.name for p in EXPECTED.glob("*.json")}
    assert names == have


@pytest.mark.parametrize("fixture", FILES)
def test_every_expected_report_is_valid_against_the_schema(fixture):
    schema = load_schema()
    entry = json.loads((EXPECTED / f"{fixture.rsplit('/', 1)[1]}.json").read_text())
    entry.pop("exit_status")
    check_schema(entry, schema["$defs"]["file"], schema)


@pytest.mark.parametrize("fixture", FILES)
def test_check_reports_what_was_reviewed(capsys, fixture):
    status = main(["check", "--json", "--quiet", str(ROOT / fixture)])
    entry = json.loads(capsys.readouterr().out)["files"][0]
    expected = json.loads((EXPECTED / f"{fixture.rsplit('/', 1)[1]}.json").read_text())
    assert status == expected.pop("exit_status")
    assert entry.pop("file").endswith(expected.pop("file"))
    _same(entry, expected, fixture)


# Spot checks of the reviewed numbers against fixtures/real/SOURCES.md, so a
# regenerated expected file cannot quietly change them.
SOURCES_MEASURED = {
    # file: (welded vertices, triangles, open edges)
    "shafts_small.dxf": (155, 343, 0),
    "Fault.dxf": (51, 73, 27),
    "F2.dxf": (105, 168, 40),
    "104.dxf": (24, 44, 0),
    "uncommon.dxf": (64, 114, 8),
    "3dface.dxf": (138, 80, 130),
    "gebco7510_49cl.stl": (1558, 3108, 0),
    "gebco7510_55cl.stl": (2523, 4998, 50),
    "teapot.stl": (480, 894, 64),
    "busted.STL": (1941, 3878, 0),
}


@pytest.mark.parametrize("name", sorted(SOURCES_MEASURED))
def test_expected_reports_agree_with_sources_md(name):
    report = json.loads((EXPECTED / f"{name}.json").read_text())["report"]
    got = (report["welded_vertices"], report["triangles"], report["open_edges"])
    assert got == SOURCES_MEASURED[name]


def test_the_polyface_solid_is_minus_3_as_sources_md_measured():
    report = json.loads((EXPECTED / "104.dxf.json").read_text())["report"]
    assert report["signed_volume"] == pytest.approx(-3.0)
    assert report["volume"] == pytest.approx(3.0)
    assert report["inward_components"] == 1


def test_the_shaft_has_no_volume_and_says_why():
    """Its 63 reversed edges and edges on 3 and 4 triangles make any signed
    volume depend on the reference point (29.8 to 113.4 m3 in issue 14)."""
    report = json.loads((EXPECTED / "shafts_small.dxf.json").read_text())["report"]
    assert report["closed"] and report["reversed_edges"] == 63
    assert report["volume"] is None and report["signed_volume"] is None
    assert report["no_volume"] == [
        "non_manifold",
        "inconsistent_winding",
        "self_intersecting",
    ]
    assert report["edge_valence"] == {"3": 23, "4": 20, "5+": 0}


def _compare(capsys, a, b, tolerance="1"):
    status = main(
        ["compare", "--json", "--quiet", str(a), str(b), "--tolerance", tolerance]
    )
    return status, json.loads(capsys.readouterr().out)


@pytest.mark.parametrize("name", ["Fault.dxf", "104.dxf", "shafts_small.dxf"])
def test_compare_of_a_real_fixture_with_itself_is_zero(capsys, name):
    path = FIXTURES / "real" / name
    status, data = _compare(capsys, path, path, tolerance="1e-6")
    assert status == 0
    assert data["hausdorff"] < 1e-6
    assert data["area_difference"] == 0.0
    # a volume difference only between bodies: 104.dxf is one, the fault is
    # open and the shaft inconsistently wound and non-manifold
    if name == "104.dxf":
        assert data["volume_difference"] == 0.0
    else:
        assert data["volume_difference"] is None
        assert data["no_volume_difference"] == ["new", "reference"]


@pytest.mark.parametrize("name", ["Fault.dxf", "shafts_small.dxf"])
def test_compare_with_a_shifted_copy_equals_the_shift(capsys, tmp_path, name):
    path = FIXTURES / "real" / name
    mesh = read_dxf(path)
    shift = np.array([1.5, -2.0, 0.5])
    moved = write_dxf(tmp_path / name, mesh.points + shift, mesh.triangles)
    status, data = _compare(capsys, moved, path, tolerance="10")
    assert status == 0
    assert data["hausdorff"] == pytest.approx(np.linalg.norm(shift), rel=1e-6)
    assert data["area_difference"] == pytest.approx(0.0, abs=1e-6 * data["new"]["area"])
    status, _ = _compare(capsys, moved, path, tolerance="1")
    assert status == 1


# What `clean` cannot repair on each fixture (the rest clean to no defect),
# and why (issue 14): touching edges and what they leave reversed, because
# vertices are never moved; flaps (edges on three triangles); and crossing
# triangles, which only a remesh would remove.
LEFT_AFTER_CLEAN = {
    # the end discs at z = 33 and 43 are triangulated twice, differently:
    # their triangles overlap in one plane (41 pairs), and the rings they
    # share are edges on three triangles
    "shafts_small.dxf": ["reversed_edges", "edges_on_3_faces", "self_intersections"],
    # twelve edges where pieces touch without alternating round the edge
    "not_convex.obj": ["reversed_edges", "touching_edges", "self_intersections"],
    # two boxes sharing an edge: split, yet still touching in space
    "shared.STL": ["reversed_edges", "touching_edges"],
    "cubes_touching.obj": ["reversed_edges", "touching_edges"],
    # a soup of random triangles; the teapot's parts (body, spout, handle)
    # pass through one another; wallhole's non-convex polygons (a wall
    # around a hole, 6 to 11 corners) fan into triangles that overlap
    "soup.stl": ["self_intersections"],
    "teapot.stl": ["self_intersections"],
    "wallhole.obj": ["self_intersections"],
}


@pytest.mark.parametrize("fixture", FILES)
def test_clean_leaves_only_what_it_cannot_repair(capsys, tmp_path, fixture):
    name = fixture.rsplit("/", 1)[1]
    out = tmp_path / f"clean.{'obj' if name.endswith('.dxf') else 'ply'}"
    status = main(["clean", "-q", str(ROOT / fixture), "-o", str(out)])
    left = LEFT_AFTER_CLEAN.get(name, [])
    assert status == (1 if left else 0)
    main(["check", "--json", "-q", str(out)])
    entry = json.loads(capsys.readouterr().out)["files"][0]
    assert [d["code"] for d in entry["defects"]] == left
