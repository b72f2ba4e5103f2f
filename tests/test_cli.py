"""The geoml-math command line (geoml_math.cli), run in-process."""

from __future__ import annotations

import json
import os
import subprocess
import sys

import numpy as np
import pytest
from geoml_math.adapters._dxf import read_dxf, write_dxf
from geoml_math.adapters._files import read_mesh, write_mesh

from geoml_math.cli import envelope, main
from tests._meshes import box, icosphere
from tests.conftest import FIXTURES

REAL = FIXTURES / "real"
BUILT = FIXTURES / "constructed"


def run(capsys, *argv):
    status = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return status, out, err


def check_json(capsys, *argv):
    status, out, _ = run(capsys, "check", "--json", *argv)
    return status, json.loads(out)


# --- check -------------------------------------------------------------------


def test_check_exits_0_on_a_surface_without_defects(capsys):
    status, out, _ = run(capsys, "check", REAL / "Fault.dxf")
    assert status == 0
    assert "no defects found" in out


def test_check_exits_1_when_defects_are_found(capsys):
    status, out, _ = run(capsys, "check", BUILT / "cube_one_flipped.obj")
    assert status == 1
    assert "DEFECTS: 3 reversed edges" in out


@pytest.mark.parametrize(
    ("name", "data"),
    [("empty.dxf", b""), ("garbage.dxf", bytes(range(256))), ("e.stl", b"")],
)
def test_check_exits_2_on_an_unreadable_file_and_says_why(capsys, tmp_path, name, data):
    path = tmp_path / name
    path.write_bytes(data)
    status, _, err = run(capsys, "check", path)
    assert status == 2
    assert f"{name}: ERROR" in err


def test_check_exits_2_on_a_missing_file(capsys, tmp_path):
    status, _, err = run(capsys, "check", tmp_path / "gone.dxf")
    assert status == 2 and "no such file" in err


def test_a_usage_error_exits_2(capsys):
    assert run(capsys, "check")[0] == 2


def _negative_mesh_index_dxf(tmp_path):
    """A MESH whose first face's first index is -5 (ezdxf: OverflowError)."""
    path = write_dxf(tmp_path / "neg.dxf", *box(), entity="mesh")
    lines = path.read_text().splitlines()
    i = next(k for k in range(len(lines)) if lines[k].strip() == "93")
    lines[i + 5] = "-5"  # 93, count, 90, size, 90, first index
    path.write_text("\n".join(lines) + "\n")
    return path


def _argv(command, path, tmp_path):
    if command == "check":
        return ["check", path]
    if command == "clean":
        return ["clean", path, "-o", tmp_path / "out.obj"]
    return ["compare", path, REAL / "Fault.dxf", "--tolerance", "1"]


@pytest.mark.parametrize("command", ["check", "clean", "compare"])
def test_a_mesh_face_index_ezdxf_overflows_on_exits_2_in_one_line(
    capsys, tmp_path, command
):
    path = _negative_mesh_index_dxf(tmp_path)
    status, _, err = run(capsys, *_argv(command, path, tmp_path))
    assert status == 2
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1
    assert "neg.dxf" in err and "MESH #" in err and "vertex -5" in err


@pytest.mark.parametrize("command", ["check", "clean", "compare"])
@pytest.mark.parametrize("value", ["400", "-400", "101", "-101", "1e9", "1.5"])
def test_a_precision_out_of_range_is_a_usage_error(capsys, tmp_path, command, value):
    argv = _argv(command, REAL / "Fault.dxf", tmp_path)
    status, out, err = run(capsys, *argv, f"--precision={value}")
    assert status == 2 and out == ""
    assert "Traceback" not in err
    assert "argument --precision" in err and value in err
    assert not (tmp_path / "out.obj").exists()


@pytest.mark.parametrize(
    ("value", "status", "message"),
    [
        # Half a unit of 1e100 m: the whole fault welds to one point, which
        # is a defect, not a usage error.
        ("-100", 1, None),
        ("0", 0, None),
        # Accepted by the parser, refused by weld for these coordinates.
        ("100", 2, "precision=100 is too fine"),
    ],
)
def test_a_precision_at_the_ends_of_its_range_is_accepted(
    capsys, value, status, message
):
    got, _, err = run(capsys, "check", "-q", REAL / "Fault.dxf", "--precision", value)
    assert got == status
    assert "argument --precision" not in err and "Traceback" not in err
    if message:
        assert message in err and len(err.strip().splitlines()) == 1


@pytest.mark.parametrize(
    ("command", "function"),
    [
        ("check", "validate"),
        ("clean", "clean_surface"),
        ("compare", "compare_surfaces"),
    ],
)
def test_a_value_error_from_the_library_exits_2_in_one_line(
    capsys, tmp_path, monkeypatch, command, function
):
    import geoml_math._report
    import geoml_math.validate

    def refuse(*args, **kwargs):
        raise ValueError("precision must be from -100 to 100 decimal places, got 400")

    home = geoml_math.validate if function == "validate" else geoml_math._report
    monkeypatch.setattr(home, function, refuse)
    status, _, err = run(capsys, *_argv(command, REAL / "Fault.dxf", tmp_path))
    assert status == 2
    assert "Traceback" not in err and len(err.strip().splitlines()) == 1
    assert "precision must be" in err


@pytest.mark.parametrize("command", ["check", "clean", "compare"])
def test_an_internal_error_exits_2_not_1_and_shows_its_traceback(
    capsys, tmp_path, monkeypatch, command
):
    import geoml_math._loading
    import geoml_math.validate

    def broken(*args, **kwargs):
        raise OverflowError("a reader bug")

    # the one reader of every command (validate_file's for check)
    monkeypatch.setattr(geoml_math._loading, "load_surface", broken)
    monkeypatch.setattr(geoml_math.validate, "load_surface", broken)
    status, _, err = run(capsys, *_argv(command, REAL / "Fault.dxf", tmp_path))
    assert status == 2  # 1 would read as "defects found"
    assert "Traceback" in err and "OverflowError: a reader bug" in err
    assert f"geoml-math {command}: INTERNAL ERROR" in err


def test_help_exits_0_and_says_how_clean_orients(capsys):
    status, out, _ = run(capsys, "clean", "--help")
    assert status == 0
    assert "signed volume" in out and "flipped" in out


def test_the_main_job_prints_what_a_geologist_reads(capsys):
    status, out, _ = run(capsys, "check", REAL / "shafts_small.dxf")
    assert status == 1
    for words in (
        "343 3DFACE on 1 layer",
        "twinned face groups  10",
        "reversed edges       63",
        "x 588,210.672 .. 588,215.404",
        "y 6,641,871.382 .. 6,641,877.377",
        "DEFECTS:",
    ):
        assert words in out


def test_check_json_reports_every_layer_and_the_layers_add_up(capsys):
    status, data = check_json(capsys, BUILT / "sheet_two_layers.dxf")
    entry = data["files"][0]
    assert status == 1 and data["defects_found"]
    assert list(entry["layers"]) == ["topography", "fault"]
    layers = [v["report"] for v in entry["layers"].values()]
    assert sum(r["triangles"] for r in layers) == entry["report"]["triangles"]
    assert entry["layers"]["fault"]["defects"] == []
    assert entry["layers"]["topography"]["report"]["degenerate_faces"] == 1


def test_the_table_has_a_row_per_layer(capsys):
    _, out, _ = run(capsys, "check", BUILT / "sheet_two_layers.dxf")
    assert "per layer:" in out
    assert any(line.split()[:2] == ["fault", "8"] for line in out.splitlines())


def test_layer_option_checks_only_that_layer(capsys):
    status, data = check_json(
        capsys, "--layer", "FAULT", BUILT / "sheet_two_layers.dxf"
    )
    assert status == 0
    assert data["files"][0]["report"]["triangles"] == 8


def test_require_closed_makes_open_edges_a_defect(capsys):
    assert run(capsys, "check", BUILT / "cube_hole.obj")[0] == 0
    status, data = check_json(capsys, "--require-closed", BUILT / "cube_hole.obj")
    assert status == 1
    assert data["files"][0]["defects"] == [
        {"code": "open_edges", "count": 3, "message": "3 open edges"}
    ]


def test_several_files_are_checked_one_after_another(capsys):
    status, data = check_json(capsys, REAL / "Fault.dxf", BUILT / "cube_inward.obj")
    assert status == 1
    assert [[d["code"] for d in e["defects"]] for e in data["files"]] == [
        [],
        ["inward_components"],
    ]
    assert data["files"][1]["defects"][0]["message"] == (
        "1 closed component wound inward"
    )


def test_one_unreadable_file_among_several_still_reports_the_others(capsys, tmp_path):
    bad = tmp_path / "bad.obj"
    bad.write_text("nonsense\n")
    status, data = check_json(capsys, REAL / "Fault.dxf", bad)
    assert status == 2
    assert "error" in data["files"][1] and "report" in data["files"][0]


def test_check_does_not_import_tensorflow():
    code = (
        "import sys; from geoml_math.cli import main; "
        f"s = main(['check', '-q', {str(REAL / 'Fault.dxf')!r}]); "
        "bad = [m for m in ('tensorflow', 'pyvista', 'vtk', 'skimage') "
        "if m in sys.modules]; print(s, bad)"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True
    ).stdout
    assert out.strip().splitlines()[-1] == "0 []"


def test_the_console_script_points_at_main():
    from importlib.metadata import entry_points

    (script,) = entry_points(group="console_scripts", name="geoml-math")
    assert script.value == "geoml_math.cli:main"
    assert script.load() is main


# --- clean -------------------------------------------------------------------


def test_clean_orients_an_inward_polyface_and_keeps_it_a_polyface(capsys, tmp_path):
    out = tmp_path / "104.dxf"
    status, text, _ = run(capsys, "clean", REAL / "104.dxf", "-o", out)
    assert status == 0
    assert "flipped 44 triangles in 1 piece;" in text
    src, back = read_dxf(REAL / "104.dxf"), read_dxf(out)
    assert set(back.entity_types.tolist()) == {"POLYFACE"}
    np.testing.assert_array_equal(back.points, src.points)
    np.testing.assert_array_equal(back.triangles, src.triangles[:, [0, 2, 1]])
    assert run(capsys, "check", out)[0] == 0


def test_clean_keeps_a_mesh_a_mesh_with_its_vertices_in_order(capsys, tmp_path):
    src = tmp_path / "m.dxf"
    pts, tri = box(lo=(6e6, 6e6, 0), hi=(6e6 + 2, 6e6 + 3, 4))
    pts = np.concatenate([pts, [[1.0, 2.0, 3.0]]])  # an unused vertex
    write_dxf(src, pts, tri[:, [0, 2, 1]], entity="mesh", layers="stope")
    out = tmp_path / "clean.dxf"
    assert run(capsys, "clean", src, "-o", out)[0] == 0
    back = read_dxf(out)
    assert set(back.entity_types.tolist()) == {"MESH"}
    assert set(back.layers.tolist()) == {"stope"}
    np.testing.assert_array_equal(back.points, pts)
    np.testing.assert_array_equal(back.triangles, tri)


def test_clean_drops_twinned_and_degenerate_faces_of_a_3dface_sheet(capsys, tmp_path):
    out = tmp_path / "sheet.dxf"
    status, text, _ = run(capsys, "clean", BUILT / "sheet_two_layers.dxf", "-o", out)
    assert status == 0
    back = read_dxf(out)
    assert set(back.entity_types.tolist()) == {"3DFACE"}
    assert back.triangles.shape == (12 + 8, 3)
    assert sorted(set(back.layers.tolist())) == ["fault", "topography"]
    assert run(capsys, "check", out)[0] == 0


def test_clean_splits_touching_edges_by_appending_vertex_copies(capsys, tmp_path):
    out = tmp_path / "split.obj"
    status, text, _ = run(capsys, "clean", BUILT / "cubes_touching.obj", "-o", out)
    # The pieces still touch in space: a check of OUT welds them again, so
    # the touching edge remains, and clean says so and why (exit 1).
    assert status == 1
    assert "1 touching edge (on 4 faces): two pieces meet along the edge" in text
    src_pts, src_tri = read_mesh(BUILT / "cubes_touching.obj")
    pts, tri = read_mesh(out)
    assert pts.shape == (16 + 2, 3)
    np.testing.assert_array_equal(pts[:16], src_pts)
    assert "copied 2 vertices" in text
    # the copies sit exactly on vertices of the input: nothing moved
    assert {tuple(p) for p in pts[16:]} <= {tuple(p) for p in src_pts}


def test_clean_never_adds_geometry(capsys, tmp_path):
    out = tmp_path / "c.obj"
    # 1: 50 pairs of crossing triangles remain (clean moves no vertex)
    assert run(capsys, "clean", REAL / "wallhole.obj", "-o", out)[0] == 1
    src_pts, src_tri = read_mesh(REAL / "wallhole.obj")
    pts, tri = read_mesh(out)
    assert tri.shape[0] <= src_tri.shape[0]
    # Every corner is a vertex of the input: nothing added, nothing moved.
    # (A sliver cap is removed by an edge flip with its neighbour, issue 14,
    # so the triangles themselves may be new ones on the old vertices.)
    assert {tuple(p) for p in pts[tri.reshape(-1)]} <= {tuple(p) for p in src_pts}


@pytest.mark.parametrize(
    ("option", "value"), [("--min-triangles", "2"), ("--min-area", "0.1")]
)
def test_clean_drops_components_below_a_size(capsys, tmp_path, option, value):
    pts, tri = box()
    speck = np.array([[5, 5, 5], [5.01, 5, 5], [5, 5.01, 5]])
    src = write_mesh(
        tmp_path / "s.ply", np.concatenate([pts, speck]), np.vstack([tri, [8, 9, 10]])
    )
    out = tmp_path / "o.ply"
    status, text, _ = run(capsys, "clean", src, "-o", out, option, value)
    assert status == 0
    assert read_mesh(out)[1].shape == (12, 3)
    assert "dropped 1 triangles in 1 small components" in text


def test_clean_refuses_to_overwrite_its_input(capsys, tmp_path):
    src = write_mesh(tmp_path / "b.obj", *box())
    before = src.read_bytes()
    status, _, err = run(capsys, "clean", src, "-o", src)
    assert status == 2 and "refusing to overwrite" in err
    assert src.read_bytes() == before


@pytest.mark.parametrize("name", ["empty.dxf", "cut.dxf"])
def test_clean_of_a_malformed_file_leaves_no_output_behind(capsys, tmp_path, name):
    src = tmp_path / name
    data = (REAL / "Fault.dxf").read_bytes()
    src.write_bytes(b"" if name == "empty.dxf" else data[: len(data) // 2])
    out = tmp_path / "out" / "o.dxf"
    out.parent.mkdir()
    status, _, err = run(capsys, "clean", src, "-o", out)
    assert status == 2 and name in err
    assert list(out.parent.iterdir()) == []


def test_clean_writes_another_format_when_told(capsys, tmp_path):
    out = tmp_path / "shafts.ply"
    # 1: flaps (edges on three triangles) remain, which clean cannot repair.
    assert run(capsys, "clean", REAL / "shafts_small.dxf", "-o", out)[0] == 1
    pts, tri = read_mesh(out)
    assert tri.shape == (324, 3)


def test_clean_writes_another_entity_when_told(capsys, tmp_path):
    out = tmp_path / "f.dxf"
    args = ("clean", REAL / "Fault.dxf", "-o", out, "--entity", "mesh")
    assert run(capsys, *args)[0] == 0
    back = read_dxf(out)
    assert set(back.entity_types.tolist()) == {"MESH"}
    assert back.triangles.shape == (73, 3)


def test_clean_quiet_prints_nothing(capsys, tmp_path):
    status, out, err = run(
        capsys, "clean", "-q", REAL / "Fault.dxf", "-o", tmp_path / "f.obj"
    )
    assert status == 0 and out == "" and err == ""


def test_clean_prints_before_and_after_counts(capsys, tmp_path):
    _, out, _ = run(
        capsys, "clean", REAL / "shafts_small.dxf", "-o", tmp_path / "s.dxf"
    )
    row = next(line for line in out.splitlines() if "twinned face groups" in line)
    assert row.split()[-2:] == ["10", "0"]


# --- compare -----------------------------------------------------------------


def test_compare_of_a_mesh_with_itself_is_zero(capsys):
    path = BUILT / "pyramid_mesh.dxf"
    status, out, _ = run(capsys, "compare", path, path, "--tolerance", "1e-9", "--json")
    data = json.loads(out)
    assert status == 0
    assert data["hausdorff"] < 1e-9
    assert data["area_difference"] == 0 and data["volume_difference"] == 0


@pytest.mark.parametrize("shift", [(0.25, 0, 0), (0, -0.1, 0.2)])
def test_compare_with_a_shifted_box_equals_the_shift(capsys, tmp_path, shift):
    pts, tri = box(lo=(6e6, 6e6, 100), hi=(6e6 + 1, 6e6 + 1, 101))
    a = write_mesh(tmp_path / "a.ply", pts, tri)
    b = write_mesh(tmp_path / "b.ply", pts + shift, tri)
    status, out, _ = run(capsys, "compare", a, b, "--tolerance", "1", "--json")
    data = json.loads(out)
    assert status == 0
    assert data["hausdorff"] == pytest.approx(np.linalg.norm(shift), abs=1e-9)
    assert data["volume_difference"] == pytest.approx(0, abs=1e-9)


def test_compare_with_a_shifted_sphere_is_the_shift_to_sampling_accuracy(
    capsys, tmp_path
):
    pts, tri = icosphere(3, radius=10.0)
    a = write_mesh(tmp_path / "a.ply", pts, tri)
    b = write_mesh(tmp_path / "b.ply", pts + [0.5, 0, 0], tri)
    _, out, _ = run(capsys, "compare", a, b, "--tolerance", "1", "--json")
    assert json.loads(out)["hausdorff"] == pytest.approx(0.5, rel=2e-3)


def test_compare_exits_1_beyond_the_tolerance(capsys, tmp_path):
    pts, tri = box()
    a = write_mesh(tmp_path / "a.obj", pts, tri)
    b = write_mesh(tmp_path / "b.obj", pts + [0, 0, 0.3], tri)
    status, out, _ = run(capsys, "compare", a, b, "--tolerance", "0.1")
    assert status == 1
    assert "BEYOND TOLERANCE" in out


def test_compare_exits_1_when_the_volume_differs_beyond_its_tolerance(capsys, tmp_path):
    pts, tri = box()
    a = write_mesh(tmp_path / "a.obj", pts, tri)
    b = write_mesh(tmp_path / "b.obj", pts * [1, 1, 1.01], tri)
    args = ("compare", a, b, "--tolerance", "0.1")
    assert run(capsys, *args)[0] == 0
    assert run(capsys, *args, "--volume-rtol", "0.001")[0] == 1


def test_compare_exits_2_when_a_file_cannot_be_read(capsys, tmp_path):
    bad = tmp_path / "bad.stl"
    bad.write_bytes(b"")
    status, _, err = run(capsys, "compare", bad, REAL / "soup.stl", "--tolerance", "1")
    assert status == 2 and "bad.stl" in err


# --- progress ----------------------------------------------------------------


def test_no_progress_bar_on_a_small_file_check(capsys):
    _, _, err = run(capsys, "check", REAL / "shafts_small.dxf")
    assert err == ""


# --- the report and the repair behind the commands ---------------------------

from hypothesis import given, settings  # noqa: E402
from hypothesis import strategies as st  # noqa: E402

from geoml_math._report import clean_surface, surface_report  # noqa: E402
from tests._meshes import read_only  # noqa: E402

_COUNTS = (
    "welded_vertices",
    "open_edges",
    "reversed_edges",
    "degenerate_faces",
    "twinned_face_groups",
    "touching_edges",
    "components",
    "closed_components",
    "inward_components",
)


def _defective_mesh():
    """Two boxes (one inward), a flipped triangle, a twin, a degenerate face."""
    a_pts, a_tri = box()
    b_pts, b_tri = box(lo=(3, 0, 0), hi=(4, 2, 1))
    pts = np.concatenate([a_pts, b_pts])
    tri = np.concatenate([a_tri, b_tri[:, [0, 2, 1]] + 8])
    tri[0] = tri[0, [0, 2, 1]]
    tri = np.vstack([tri, tri[5], [1, 1, 2]])
    return pts, tri


@settings(max_examples=15)
@given(st.randoms(use_true_random=False), st.booleans())
def test_the_report_ignores_triangle_order_vertex_labels_and_mine_grid_offsets(
    rnd, offset
):
    pts, tri = _defective_mesh()
    base = surface_report(pts, tri)
    perm_t = list(range(len(tri)))
    rnd.shuffle(perm_t)
    perm_v = list(range(len(pts)))
    rnd.shuffle(perm_v)
    inverse = np.argsort(perm_v)
    moved = pts[perm_v] + ((6e6, 6e6, 500.0) if offset else (0, 0, 0))
    other = surface_report(moved, inverse[tri[perm_t]])
    assert {k: other[k] for k in _COUNTS} == {k: base[k] for k in _COUNTS}
    assert other["area"] == pytest.approx(base["area"], rel=1e-9)
    assert other["signed_volume"] == pytest.approx(base["signed_volume"], abs=1e-6)


def test_the_report_counts_each_constructed_defect():
    r = surface_report(*read_only(*_defective_mesh()))
    assert {k: r[k] for k in _COUNTS} == {
        "welded_vertices": 16,  # two boxes apart, 8 corners each
        # the degenerate face [1, 1, 2]'s self-edge (1, 1) is on it alone
        "open_edges": 1,
        # the flipped triangle walks its 3 edges as its neighbours do, and
        # the twin walks the 3 of the face it copies
        "reversed_edges": 6,
        "degenerate_faces": 1,
        "twinned_face_groups": 1,
        # edge {1, 2}: triangle 0, its neighbour, and the degenerate face
        # walking it both ways, four uses
        "touching_edges": 1,
        "components": 2,
        "closed_components": 1,  # the inward box; the first is not closed
        "inward_components": 1,
    }


def test_clean_surface_leaves_its_inputs_alone_and_is_idempotent():
    pts, tri = read_only(*_defective_mesh())
    p1, t1, kept, steps = clean_surface(pts, tri)
    # the first box's flipped triangle is rewound, the inward box turned
    assert (steps["flipped_triangles"], steps["flipped_components"]) == (13, 2)
    p2, t2, kept2, steps2 = clean_surface(p1, t1)
    np.testing.assert_array_equal(t2, t1)
    np.testing.assert_array_equal(kept2, np.arange(len(t1)))
    assert not any(steps2.values())


def test_clean_surface_says_where_every_kept_triangle_came_from():
    pts, tri = _defective_mesh()
    _, out_tri, kept, _ = clean_surface(pts, tri, orient=False)
    np.testing.assert_array_equal(out_tri, tri[kept])
    assert np.all(np.diff(kept) > 0)


def test_check_counts_entities_and_their_faces(capsys):
    status, data = check_json(capsys, REAL / "uncommon.dxf")
    assert data["files"][0]["entities"] == {
        "MESH": {"entities": 1, "faces": 54},
        "POLYFACE": {"entities": 1, "faces": 3},
    }
    _, out, _ = run(capsys, "check", REAL / "uncommon.dxf")
    assert "1 MESH (54 faces), 1 POLYFACE (3 faces) on 1 layer" in out


def test_check_plot_draws_the_defects_to_a_png(capsys, tmp_path):
    out = tmp_path / "fault.png"
    status, _, _ = run(capsys, "check", "-q", REAL / "Fault.dxf", "--plot", out)
    assert status == 0
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert not list(tmp_path.glob(".*.part*"))


def test_check_plot_reads_the_file_once_and_reports_as_without(capsys, tmp_path):
    # the picture is drawn from the mesh the report is of, not a second read
    from unittest import mock

    import geoml_math.adapters._dxf as dxf

    calls = []
    fault = REAL / "Fault.dxf"
    original = dxf.read_dxf

    def counting(*args, **kwargs):
        calls.append(args[0])
        return original(*args, **kwargs)

    with mock.patch.object(dxf, "read_dxf", counting):
        status, out, _ = run(
            capsys, "check", "--json", fault, "--plot", tmp_path / "f.png"
        )
    assert status == 0 and len(calls) == 1
    plotted = json.loads(out)["files"][0]
    assert plotted.pop("plot") == str(tmp_path / "f.png")
    _, plain, _ = run(capsys, "check", "--json", fault)
    assert json.loads(plain)["files"][0] == plotted


def test_check_plot_refuses_several_files(capsys, tmp_path):
    out = tmp_path / "two.png"
    fault = REAL / "Fault.dxf"
    status, _, err = run(capsys, "check", "-q", fault, fault, "--plot", out)
    assert status == 2
    assert "one FILE only" in err
    assert not out.exists()


# --- issue 14: the JSON's schema, conventions, clean and compare -----------------

from schema_check import check_schema, load_schema  # noqa: E402


def test_check_json_is_valid_against_the_shipped_schema(capsys, tmp_path):
    bad = tmp_path / "bad.obj"
    bad.write_text("nonsense\n")
    files = (REAL / "shafts_small.dxf", BUILT / "sheet_two_layers.dxf", bad)
    status, data = check_json(capsys, *files)
    assert status == 2
    schema = load_schema()
    check_schema(data, schema, schema)
    assert data["schema_version"] == 1 and data["command"] == "check"
    assert data["summary"] == {
        "files": 3,
        "with_defects": 2,
        "unreadable": 1,
        "with_warnings": 0,  # a field added (the soup warning's)
    }


def test_compare_json_is_valid_against_the_shipped_schema(capsys):
    path = REAL / "104.dxf"
    argv = ("compare", "--json", path, path, "--tolerance", "1e-9")
    status, out, _ = run(capsys, *argv)
    data = json.loads(out)
    schema = load_schema()
    check_schema(data, schema, schema)
    assert status == 0 and data["command"] == "compare"


@pytest.mark.parametrize("volume_rtol", [False, True])
def test_compare_json_gives_one_document_on_an_error(capsys, tmp_path, volume_rtol):
    # a file that does not parse, or a volume asked of a sheet: exit 2, the
    # error on stderr and, for the script reading stdout, a valid document
    bad = tmp_path / "bad.dxf"
    bad.write_text("0\nSECTION\n2\nENTITIES\n0\n3DFACE\n10\n1.0O\n")
    sheet = REAL / "shafts_small.dxf"
    new, extra = (sheet, ["--volume-rtol", "0.1"]) if volume_rtol else (bad, [])
    argv = ("compare", "--json", new, sheet, "--tolerance", "1", *extra)
    status, out, err = run(capsys, *argv)
    data = json.loads(out)
    schema = load_schema()
    check_schema(data, schema, schema)
    assert status == 2 and data["command"] == "compare"
    assert set(data) - set(envelope("compare")) == {
        "new_file",
        "reference_file",
        "error",
    }
    assert data["new_file"] == str(new) and data["error"] in err
    assert ("volume" if volume_rtol else "bad.dxf") in data["error"]


def test_version_is_printed_by_the_command_and_by_python_m(capsys):
    from geoml_math import __version__

    status, out, _ = run(capsys, "--version")
    assert (status, out.strip()) == (0, f"geoml-math {__version__}")
    done = subprocess.run(
        [sys.executable, "-m", "geoml_math", "--version"],
        capture_output=True,
        text=True,
        check=False,
    )
    assert (done.returncode, done.stdout.strip()) == (0, f"geoml-math {__version__}")


@pytest.mark.parametrize("value", ["-1", "nan", "inf", "-inf", "one"])
@pytest.mark.parametrize("option", ["--tolerance", "--area-rtol", "--volume-rtol"])
def test_compare_refuses_a_tolerance_not_finite_and_not_negative(capsys, option, value):
    path = REAL / "104.dxf"
    argv = ["compare", path, path, f"{option}={value}"]
    if option != "--tolerance":
        argv.append("--tolerance=1")
    status, out, err = run(capsys, *argv)
    assert status == 2 and out == ""
    assert f"argument {option}" in err and "usage:" in err


def test_compare_gives_no_volume_difference_for_open_sheets(capsys, tmp_path):
    path = REAL / "Fault.dxf"
    status, out, _ = run(capsys, "compare", path, path, "--tolerance", "1e-6")
    assert status == 0
    assert "volume difference    none: no volume for the new and reference" in out
    status, _, err = run(
        capsys, "compare", path, path, "--tolerance", "1", "--volume-rtol", "0.1"
    )
    assert status == 2 and "no volume to compare" in err


def test_compare_gives_deviations_both_ways_and_where_the_largest_is(capsys, tmp_path):
    pts, tri = box(hi=(10.0, 10.0, 10.0))
    moved = pts.copy()
    moved[6] += [0.0, 0.0, 0.5]  # one corner lifted: the farthest place
    ref = write_mesh(tmp_path / "ref.ply", pts, tri)
    new = write_mesh(tmp_path / "new.ply", moved, tri)
    argv = ("compare", "--json", "--samples", "2000", new, ref, "--tolerance", "1")
    status, out, _ = run(capsys, *argv)
    dev = json.loads(out)["deviation"]
    assert status == 0
    assert dev["new_to_reference"]["max"] == pytest.approx(0.5, rel=1e-9)
    assert dev["new_to_reference"]["max_at"] == pytest.approx(moved[6].tolist())
    for way in dev.values():
        assert 0 <= way["mean"] <= way["p95"] <= way["max"]
    # where on the reference: a point of its surface (a face of the box)
    at = np.array(dev["reference_to_new"]["max_at"])
    assert np.all((at >= 0) & (at <= 10)) and np.any((at == 0) | (at == 10))


@pytest.mark.parametrize("command", ["check", "clean", "compare"])
def test_quiet_prints_nothing_but_the_status_tells(capsys, tmp_path, command):
    argv = {
        "check": ("check", "-q", BUILT / "cube_one_flipped.obj"),
        "clean": ("clean", "-q", REAL / "shafts_small.dxf", "-o", tmp_path / "s.obj"),
        "compare": ("compare", "-q", REAL / "104.dxf", BUILT / "cube_inward.obj"),
    }[command]
    if command == "compare":
        argv += ("--tolerance", "0")
    status, out, err = run(capsys, *argv)
    assert status == 1 and out == "" and err == ""


def test_many_files_each_reported_an_unreadable_one_skipped_then_a_summary(
    capsys, tmp_path
):
    bad = tmp_path / "bad.obj"
    bad.write_text("nonsense\n")
    status, out, err = run(capsys, "check", REAL / "Fault.dxf", bad, REAL / "104.dxf")
    assert status == 2
    assert f"{bad}: ERROR" in err
    assert out.index("Fault.dxf") < out.index("104.dxf")
    assert out.rstrip().splitlines()[-1] == (
        "3 files checked: 1 with defects, 1 without, 1 unreadable"
    )


def test_check_gives_a_volume_only_for_a_body_and_says_why_not(capsys):
    _, out, _ = run(capsys, "check", REAL / "shafts_small.dxf")
    row = next(line for line in out.splitlines() if line.split()[:1] == ["volume"])
    assert row.split()[:2] == ["volume", "none"]
    assert row.split(None, 2)[2] == (
        "non-manifold, inconsistently wound, self-intersecting"
    )
    assert "positive: faces outward" not in out
    _, out, _ = run(capsys, "check", REAL / "104.dxf")
    assert "volume               3.000           cubic units; wound inward" in out


def test_the_table_json_and_picture_count_the_same_non_manifold_edges(capsys, tmp_path):
    status, data = check_json(capsys, REAL / "shafts_small.dxf")
    assert data["files"][0]["report"]["edge_valence"] == {"3": 23, "4": 20, "5+": 0}
    _, out, _ = run(capsys, "check", REAL / "shafts_small.dxf")
    for words in ("edges on 3 faces     23", "touching edges       20"):
        assert words in out
    from geoml_math.plot import plot_defects

    mesh = read_dxf(REAL / "shafts_small.dxf")
    ax = plot_defects(mesh.points, mesh.triangles).axes[0]
    kinds = ("edges_on_3_faces", "touching_edges", "edges_on_5_or_more_faces")
    drawn = {c.get_gid(): c for c in ax.collections}
    assert [len(drawn[k]._segments3d) for k in kinds] == [23, 20, 0]


@pytest.mark.parametrize(
    "path",
    [BUILT / "cube_one_flipped.obj", REAL / "uncommon.dxf", REAL / "multibody.stl"],
)
def test_clean_winds_every_piece_consistently(capsys, tmp_path, path):
    """Issue 14: clean left 3, 1 and 12 reversed edges on these."""
    out = tmp_path / "c.ply"
    status, text, _ = run(capsys, "clean", path, "-o", out)
    assert status == 0 and "no defects left" in text
    status, data = check_json(capsys, out)
    assert status == 0 and data["files"][0]["report"]["reversed_edges"] == 0


def test_clean_gives_the_flipped_cube_its_volume_back(capsys, tmp_path):
    out = tmp_path / "c.obj"
    assert run(capsys, "clean", BUILT / "cube_one_flipped.obj", "-o", out)[0] == 0
    _, data = check_json(capsys, out)
    assert data["files"][0]["report"]["volume"] == pytest.approx(1.0, rel=1e-12)


def test_clean_removes_slivers(capsys, tmp_path):
    """Issue 14: a zero-area face with collinear corners and a 1e-9 m sliver
    were 'no defects'; check now finds them and clean removes them."""
    pts = np.array([[0, 0, 0], [10, 0, 0], [5, 8, 0], [5, -1e-9, 0]], float)
    src = write_mesh(tmp_path / "s.ply", pts, np.array([[0, 1, 2], [0, 3, 1]]))
    status, data = check_json(capsys, src)
    assert status == 1
    assert [d["code"] for d in data["files"][0]["defects"]] == ["sliver_faces"]
    out = tmp_path / "o.ply"
    status, text, _ = run(capsys, "clean", src, "-o", out)
    # the sliver is a cap: its neighbour is split across the long edge (an
    # edge flip), so no hole opens and nothing moves
    assert status == 0 and "split 1 caps into their neighbours" in text
    status, data = check_json(capsys, out)
    assert status == 0 and data["files"][0]["report"]["sliver_faces"] == 0
    assert data["files"][0]["report"]["area"] == pytest.approx(40.0, rel=1e-9)


def test_clean_exits_1_and_says_what_remains_and_why(capsys, tmp_path):
    out = tmp_path / "s.obj"
    status, text, _ = run(capsys, "clean", REAL / "shafts_small.dxf", "-o", out)
    assert status == 1
    still = text.split("STILL:")[1].strip().splitlines()
    assert [line.split(":")[0].strip() for line in still] == [
        "22 reversed edges",
        "22 edges on 3 faces",
        "41 pairs of crossing triangles",
    ]
    # the summary's vertex counts are of the vertices the triangles use
    row = next(line for line in text.splitlines() if "vertices used" in line)
    assert row.split()[-2:] == ["155", "155"]


@pytest.mark.parametrize(("flag", "acadver"), [("R12", "AC1009"), ("R2018", "AC1032")])
def test_clean_writes_the_dxf_version_asked_for(capsys, tmp_path, flag, acadver):
    import ezdxf

    out = tmp_path / "f.dxf"
    argv = ("clean", REAL / "Fault.dxf", "-o", out, "--dxf-version", flag)
    assert run(capsys, *argv)[0] == 0
    assert ezdxf.readfile(out).dxfversion == acadver
    assert read_dxf(out).triangles.shape == (73, 3)


def test_sliver_thresholds_are_the_callers(capsys, tmp_path):
    pts = np.array([[0, 0, 0], [10, 0, 0], [5, 8, 0], [5, -1e-3, 0]], float)
    src = write_mesh(tmp_path / "s.ply", pts, np.array([[0, 1, 2], [0, 3, 1]]))
    assert check_json(capsys, src)[0] == 0  # 1e-3 m high: no sliver by default
    status, data = check_json(capsys, src, "--sliver-area-ratio", "1e-3")
    assert status == 1 and data["files"][0]["report"]["sliver_face_ids"] == [1]
    status, _, err = run(capsys, "check", src, "--sliver-min-angle", "-1")
    assert status == 2 and "argument --sliver-min-angle" in err


def test_check_can_skip_the_crossing_test(capsys):
    _, data = check_json(capsys, "--no-intersections", REAL / "shafts_small.dxf")
    report = data["files"][0]["report"]
    assert report["self_intersections"] is None and report["crossing_pairs"] is None
    assert "self_intersecting" not in report["no_volume"]


def _fan_dxf(path, fan, levels):
    """A block of one triangle inserted ``fan`` times per level, ``levels``
    deep, all at (1, 1) from the one above: copies piled on one another
    (issue 16's 20**3 fan: 8,421 faces, 32 million crossing pairs)."""
    import ezdxf

    doc = ezdxf.new("R2010")
    for level in range(levels, -1, -1):
        block = doc.blocks.new(f"L{level}")
        block.add_3dface([(0, 0, 0), (1, 0, 0), (0, 1, 0)])
        for _ in range(fan if level < levels else 0):
            block.add_blockref(f"L{level + 1}", (1, 1))
    doc.modelspace().add_blockref("L0", (0, 0))
    doc.saveas(path)
    return path


def test_crossing_pairs_budget_check_says_at_least_and_lists_the_first(
    capsys, tmp_path
):
    path = _fan_dxf(tmp_path / "fan.dxf", 10, 2)  # 1 + 10 + 100 faces
    every = 45 + 4950  # the copies of each level cross each other
    status, data = check_json(capsys, path)
    report = data["files"][0]["report"]
    assert status == 1 and report["self_intersections"] == every
    assert report["crossing_search_complete"] is True
    assert len(report["crossing_pairs"]) == 1000  # the first thousand
    status, data = check_json(
        capsys, "--max-crossing-pairs", "100", "--list-crossing-pairs", "2", path
    )
    report = data["files"][0]["report"]
    assert status == 1 and report["crossing_search_complete"] is False
    assert 100 < report["self_intersections"] <= every
    assert len(report["crossing_pairs"]) == 2
    assert report["volume"] is None
    message = data["files"][0]["defects"][-1]["message"]
    assert message.startswith("at least ") and message.endswith("crossing triangles")
    status, out, _ = run(capsys, "check", "--max-crossing-pairs", "100", path)
    (row,) = [line for line in out.splitlines() if "self-intersections" in line]
    assert f"at least {report['self_intersections']:,}" in row
    assert "--max-crossing-pairs" in row


@pytest.mark.parametrize("flag", ["--max-crossing-pairs", "--list-crossing-pairs"])
@pytest.mark.parametrize("value", ["-1", "1.5", "nan", "100000001"])
def test_crossing_pairs_budget_flags_are_checked_at_parse_time(capsys, flag, value):
    status, _, err = run(capsys, "check", flag, value, REAL / "no_such.dxf")
    assert status == 2 and flag in err and "no_such" not in err


def test_a_quoted_glob_is_expanded_and_a_pattern_matching_nothing_reported(capsys):
    pattern = str(BUILT / "cube_*.obj")
    status, data = check_json(capsys, pattern, str(BUILT / "no_such_*.obj"))
    names = [e["file"].rsplit("/", 1)[-1] for e in data["files"]]
    assert names == [
        "cube_hole.obj",
        "cube_inward.obj",
        "cube_one_flipped.obj",
        "no_such_*.obj",
    ]
    assert status == 2 and "error" in data["files"][-1]


@pytest.mark.parametrize(
    "fixture, version",
    [("real/shafts_small.dxf", "AC1009"), ("real/uncommon.dxf", "AC1032")],
)
def test_clean_writes_the_dxf_version_it_read(tmp_path, fixture, version):
    from geoml_math.adapters import read_dxf

    source = FIXTURES / fixture
    assert read_dxf(source).dxf_version == version
    out = tmp_path / "clean.dxf"
    main(["clean", str(source), "-o", str(out), "-q"])
    assert read_dxf(out).dxf_version == version


def test_clean_writes_another_dxf_version_when_asked(tmp_path):
    from geoml_math.adapters import read_dxf

    out = tmp_path / "clean.dxf"
    source = REAL / "shafts_small.dxf"
    main(["clean", str(source), "-o", str(out), "-q", "--dxf-version", "R2018"])
    assert read_dxf(out).dxf_version == "AC1032"


@pytest.mark.parametrize(
    "option, value",
    [
        ("--samples", "1e9"),
        ("--samples", "20000000"),
        ("--samples", "-3"),
        ("--seed", "-1"),
        ("--seed", "x"),
    ],
)
def test_compare_refuses_counts_out_of_range_at_parse_time(capsys, option, value):
    path = REAL / "104.dxf"
    status, out, err = run(
        capsys, "compare", path, path, "--tolerance=1", f"{option}={value}"
    )
    assert status == 2 and out == ""
    assert f"argument {option}" in err and "Traceback" not in err


def test_clean_refuses_a_negative_triangle_count(capsys, tmp_path):
    args = ("clean", REAL / "104.dxf", "-o", tmp_path / "o.dxf", "--min-triangles=-1")
    status, _, err = run(capsys, *args)
    assert status == 2 and "argument --min-triangles" in err


# --- hostile text and signals (issue 16) ---------------------------------------


def _dxf_with_layers(path, names):
    from geoml_math.adapters import write_dxf

    pts = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0]], dtype=float)
    tri = np.array([[0, 1, 2], [1, 3, 2]])
    write_dxf(path, pts, tri, entity="3dface", layers=np.array(names))
    return path


def test_control_characters_from_a_file_never_reach_the_terminal(capsys, tmp_path):
    # write_dxf refuses control characters, so the hostile name is put in
    # the file's text by hand, as another program might have written it
    path = _dxf_with_layers(tmp_path / "evil.dxf", ["ZONEA", "ZONEB"])
    text = path.read_text(encoding="utf-8").replace("ZONEA", "Z\x1b]0;owned\x07A")
    path.write_text(text, encoding="utf-8")
    status, out, err = run(capsys, "check", path)
    assert status in (0, 1)
    assert "\x1b" not in out + err and "\x07" not in out + err
    assert "Z\\x1b]0;owned\\x07A" in out


def test_a_non_ascii_name_on_an_ascii_terminal_is_written_escaped(tmp_path):
    import subprocess
    import sys

    path = tmp_path / "gruvområde.stl"
    path.write_bytes((REAL / "7_8ths_cube.stl").read_bytes())
    done = subprocess.run(
        [sys.executable, "-m", "geoml_math", "check", str(path)],
        capture_output=True,
        env={**os.environ, "PYTHONIOENCODING": "ascii"},
        check=False,
    )
    assert done.returncode in (0, 1), done.stderr.decode("ascii", "replace")
    assert b"gruvomr\\xe5de.stl" in done.stdout
    assert b"INTERNAL ERROR" not in done.stderr


def test_ctrl_c_is_one_line_and_leaves_no_partial_output(capsys, tmp_path, monkeypatch):
    from geoml_math.adapters._files import atomic_output

    from geoml_math import cli

    out = tmp_path / "o.stl"

    def interrupted(args):
        with atomic_output(out) as tmp:
            tmp.write_text("half")
            raise KeyboardInterrupt

    monkeypatch.setattr(cli, "_cmd_clean", interrupted)
    status, _, err = run(capsys, "clean", REAL / "7_8ths_cube.stl", "-o", out)
    assert status == 130
    assert err.strip() == "geoml-math clean: stopped by Ctrl-C"
    assert list(tmp_path.iterdir()) == []


def test_sigterm_stops_the_command_and_removes_its_temporary(
    capsys, tmp_path, monkeypatch
):
    import signal
    import time

    from geoml_math.adapters._files import atomic_output

    from geoml_math import cli

    out = tmp_path / "o.stl"
    before = signal.getsignal(signal.SIGTERM)

    def terminated(args):
        with atomic_output(out) as tmp:
            tmp.write_text("half")
            os.kill(os.getpid(), signal.SIGTERM)
            time.sleep(5)  # the handler raises before this ends
        return 0

    monkeypatch.setattr(cli, "_cmd_clean", terminated)
    status, _, err = run(capsys, "clean", REAL / "7_8ths_cube.stl", "-o", out)
    assert status == 143
    assert "stopped by SIGTERM" in err
    assert list(tmp_path.iterdir()) == []
    assert signal.getsignal(signal.SIGTERM) is before


@pytest.mark.parametrize(
    "ini",
    [
        b"[core]\nthis is not = an ini [file\n\x00",
        "[core]\ntest_files = x\n".encode("utf-16"),
    ],
    ids=["malformed", "utf-16"],
)
def test_an_ezdxf_ini_in_the_working_directory_changes_nothing(tmp_path, ini):
    import subprocess
    import sys

    (tmp_path / "ezdxf.ini").write_bytes(ini)
    out = tmp_path / "clean.dxf"
    source = REAL / "Fault.dxf"
    done = subprocess.run(
        [sys.executable, "-m", "geoml_math", "clean", str(source), "-o", str(out)],
        capture_output=True,
        cwd=tmp_path,
        check=False,
    )
    assert done.returncode == 0, done.stderr.decode("utf-8", "replace")
    assert b"Traceback" not in done.stderr
    assert read_dxf(out).triangles.shape == read_dxf(source).triangles.shape


# --- every option checked at parse time (issue 16) -----------------------------

from geoml_math._cli_parser import build_parser  # noqa: E402

#: A usage line for each command, its files never read: a refused option is
#: reported before anything is opened (a missing file would say so instead).
_BASE = {
    "check": ["check", "missing.dxf"],
    "clean": ["clean", "missing.dxf", "-o", "out.dxf"],
    "compare": ["compare", "missing.dxf", "missing.dxf", "--tolerance", "1"],
}


def _options_taking_values():
    """(command, option) for every option that takes a value of a type."""
    parser = build_parser()
    commands = next(a for a in parser._actions if a.dest == "command").choices
    for name, sub in commands.items():
        for action in sub._actions:
            if action.option_strings and action.type is not None:
                yield name, action


def _numeric_options():
    return [
        (name, a.option_strings[-1])
        for name, a in _options_taking_values()
        if a.type.__name__ != "_path"
    ]


def _refused(capsys, argv) -> str:
    status, out, err = run(capsys, *argv)
    assert status == 2 and out == "", argv
    assert "Traceback" not in err and "usage:" in err, err
    return err


def test_every_option_with_a_value_is_checked_by_a_parser_of_ours():
    # a bare ``type=float`` or ``type=int`` takes nan, inf or -5: refused
    kinds = {a.type.__name__ for _, a in _options_taking_values()}
    assert kinds <= {
        "_path",
        "_precision",
        "_tolerance",
        "_jobs",
        "parse",
    }, kinds


@pytest.mark.parametrize(("command", "option"), _numeric_options())
@pytest.mark.parametrize("value", ["nan", "1e999", "ten"])
def test_a_number_not_finite_or_not_a_number_is_a_usage_error(
    capsys, command, option, value
):
    err = _refused(capsys, [*_BASE[command], f"{option}={value}"])
    assert option in err


@pytest.mark.parametrize(
    ("command", "option"),
    [(c, o) for c, o in _numeric_options() if o != "--precision"],  # -100..100
)
def test_a_negative_number_is_a_usage_error(capsys, command, option):
    err = _refused(capsys, [*_BASE[command], f"{option}=-1"])
    assert option in err


@pytest.mark.parametrize(
    ("command", "option", "value"),
    [
        ("check", "--precision", "101"),
        ("check", "--sliver-min-angle", "60.5"),
        ("clean", "--sliver-area-ratio", "2"),
        ("check", "--jobs", "65"),
        ("check", "--max-insert-depth", "101"),
        ("clean", "--max-inserted", "100000001"),
        ("compare", "--samples", "10000001"),
    ],
)
def test_a_number_past_its_bound_is_a_usage_error(capsys, command, option, value):
    err = _refused(capsys, [*_BASE[command], f"{option}={value}"])
    assert option in err and ("at most" in err or "between" in err)


@pytest.mark.parametrize(
    ("option", "value"),
    [("--jobs", "1e9"), ("--max-inserted", "10000000000"), ("--samples", "1e9")],
)
def test_a_number_past_its_memory_bound_is_refused_before_any_work(
    capsys, option, value
):
    command = "compare" if option == "--samples" else "check"
    err = _refused(capsys, [*_BASE[command], option, value])
    assert option in err


@pytest.mark.parametrize("value", ["0", "auto", "AUTO"])
def test_jobs_0_or_auto_is_one_per_usable_core(value):
    from geoml_math._cores import usable_cores

    args = build_parser().parse_args(["check", "--jobs", value, "f.dxf"])
    assert args.jobs == usable_cores()


@pytest.mark.parametrize(
    "argv",
    [
        ["check", "pit\0.dxf"],
        ["check", "ok.dxf", "--plot", "p\0.png"],
        ["clean", "pit\0.dxf", "-o", "out.dxf"],
        ["clean", "pit.dxf", "-o", "out\0.dxf"],
        ["compare", "a\0.dxf", "b.dxf", "--tolerance", "1"],
        ["compare", "a.dxf", "b\0.dxf", "--tolerance", "1"],
    ],
)
def test_a_path_holding_a_nul_byte_is_a_usage_error_naming_the_argument(capsys, argv):
    err = _refused(capsys, argv)
    assert "cannot hold a NUL byte" in err
    named = {
        "pit\0.dxf": "FILE",
        "p\0.png": "--plot",
        "out\0.dxf": "-o/--output",
        "a\0.dxf": "NEW",
        "b\0.dxf": "REFERENCE",
    }
    bad = next(a for a in argv if "\0" in a)
    expected = "IN" if argv[0] == "clean" and bad == "pit\0.dxf" else named[bad]
    assert f"argument {expected}:" in err


def _insert_chain(path, deep):
    """A DXF whose modelspace INSERTs a chain of ``deep`` nested blocks,
    each holding one triangle."""
    import ezdxf

    doc = ezdxf.new("R2010")
    for i in reversed(range(deep)):
        block = doc.blocks.new(f"B{i}")
        block.add_3dface([(0, 0, 0), (1, 0, 0), (0, 1, 0)])
        if i + 1 < deep:
            block.add_blockref(f"B{i + 1}", (1, 1))
    doc.modelspace().add_blockref("B0", (0, 0))
    doc.saveas(path)
    return path


def test_the_insert_limits_are_flags_and_their_error_names_them(capsys, tmp_path):
    path = _insert_chain(tmp_path / "deep.dxf", 5)
    status, _, err = run(capsys, "check", "-q", path, "--max-insert-depth", "4")
    assert status == 2 and len(err.strip().splitlines()) == 1
    assert "past the limit of 4; run with --max-insert-depth raised" in err
    assert run(capsys, "check", "-q", path, "--max-insert-depth", "5")[0] != 2
    status, _, err = run(capsys, "check", "-q", path, "--max-inserted", "3")
    assert status == 2 and "run with --max-inserted raised" in err
    out = tmp_path / "out.dxf"
    status, _, err = run(capsys, "clean", path, "-o", out, "--max-inserted", "3")
    assert status == 2 and "--max-inserted" in err and not out.exists()
    argv = ("compare", path, path, "--tolerance", "1", "--max-insert-depth", "2")
    status, _, err = run(capsys, *argv)
    assert status == 2 and "--max-insert-depth" in err


def _special_output(tmp_path, kind):
    if kind == "fifo":
        os.mkfifo(tmp_path / "out.obj")
        return tmp_path / "out.obj"
    if kind == "directory":
        (tmp_path / "out.obj").mkdir()
        return tmp_path / "out.obj"
    if kind == "name too long":
        return tmp_path / ("a" * 260 + ".obj")
    return tmp_path / "missing" / "out.obj"


@pytest.mark.parametrize("kind", ["fifo", "directory", "name too long", "no folder"])
def test_an_output_no_file_can_be_written_to_is_one_line_exit_2(capsys, tmp_path, kind):
    out = _special_output(tmp_path, kind)
    before = sorted(p.name for p in tmp_path.iterdir())
    status, stdout, err = run(capsys, "clean", REAL / "104.dxf", "-o", out)
    assert status == 2 and stdout == ""
    assert err.startswith("geoml-math clean: ERROR: ") and err.count("\n") == 1
    assert sorted(p.name for p in tmp_path.iterdir()) == before  # no temporary


def test_an_output_through_a_symlink_is_written_to_its_target(capsys, tmp_path):
    (tmp_path / "link.obj").symlink_to(tmp_path / "target.obj")
    status, _, _ = run(
        capsys, "clean", "-q", REAL / "104.dxf", "-o", tmp_path / "link.obj"
    )
    assert status == 0 and (tmp_path / "link.obj").is_symlink()
    assert read_mesh(tmp_path / "target.obj")[1].shape == (44, 3)


# --- the check table sized to its content (issue 19) ---------------------------

MINE_GRID = np.array([588200.0, 6641870.0, 300.0])


def _huge_inward_body_dxf(tmp_path):
    """A sphere of radius 1,600 m wound inward at mine-grid coordinates (1,280
    triangles, 17 billion cubic metres: a value wider than the old 16-column
    field) on layer "ore", and a unit box on layer "waste"."""
    sphere, faces = icosphere(3, radius=1600.0, centre=MINE_GRID)
    cube, cube_faces = box(MINE_GRID + 3000, MINE_GRID + 3001)
    points = np.vstack([sphere, cube])
    triangles = np.vstack([faces[:, ::-1], cube_faces + len(sphere)])
    layers = ["ore"] * len(faces) + ["waste"] * len(cube_faces)
    return write_dxf(tmp_path / "huge.dxf", points, triangles, layers=layers)


def _cells(line):
    """(start, end, text) of each cell of a table line (cells are two or
    more spaces apart)."""
    import re

    return [(m.start(), m.end(), m.group()) for m in re.finditer(r"\S+(?: \S+)*", line)]


def test_check_table_columns_hold_a_huge_volume_apart_from_its_note(capsys, tmp_path):
    path = _huge_inward_body_dxf(tmp_path)
    status, out, _ = run(capsys, "check", path)
    lines = out.splitlines()
    rows = lines[1 : lines.index("  per component:")]
    noted = {}
    for line in rows:
        name, rest = line[:23], line[23:]
        value, _, note = rest.partition("  ")
        if note.strip():  # two spaces at least between a value and its note
            noted[name.strip()] = (value, len(line) - len(note.lstrip()))
    assert len({start for _, start in noted.values()}) == 1  # one note column
    import trimesh

    volume, _ = noted["volume"]
    sphere = trimesh.creation.icosphere(subdivisions=3, radius=1600.0)
    assert volume == f"{sphere.volume + 1:,.3f}"  # the sphere's and the box's
    assert len(volume) > 16  # wider than the old field
    assert noted["vertices"][1] == noted["volume"][1]
    assert rows[0].split() == ["vertices", "3,876", "650", "distinct", "once", "welded"]
    (triangles,) = [line for line in rows if line.startswith("  triangles ")]
    assert triangles.split() == ["triangles", "1,292"]
    assert any("1,280 triangles" in line for line in lines)  # per component
    assert status == 1  # wound inward


def test_check_per_layer_table_columns_line_up(capsys, tmp_path):
    path = _huge_inward_body_dxf(tmp_path)
    _, out, _ = run(capsys, "check", path)
    lines = out.splitlines()
    table = lines[lines.index("  per layer:") + 1 :]
    table = table[: next(i for i, line in enumerate(table) if not line.strip())]
    header, *rows = (_cells(line) for line in table)
    assert [c[2] for c in header][:2] == ["layer", "triangles"]
    assert [len(r) for r in rows] == [len(header)] * 2
    left = {"layer", "closed"}
    for k, (start, end, name) in enumerate(header):
        for row in rows:
            edge = (row[k][0] == start) if name in left else (row[k][1] == end)
            assert edge, (name, row[k])
    ore = {h[2]: c[2] for h, c in zip(header, rows[0], strict=True)}
    assert ore["triangles"] == "1,280"
    assert ore["volume"] == "17,009,626,386.813"  # the sphere: 17 billion m3
    assert [c[2] for c in rows[1]][-3:] == ["yes", "6.000", "1.000"]  # the box


# --- a triangle soup: a warning, exit 0 unless --strict (issue 19) -------------


def _soup_stl(tmp_path, n=100):
    """``n`` separate triangles, 2 units apart: they share and cross nothing."""
    base = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], float)
    pts = np.vstack([base + [2.0 * k, 0, 0] for k in range(n)])
    path = tmp_path / "soup.stl"
    write_mesh(path, pts, np.arange(3 * n).reshape(n, 3))
    return path


def test_a_soup_check_warns_exits_0_and_never_says_no_defects(capsys, tmp_path):
    path = _soup_stl(tmp_path)
    status, out, _ = run(capsys, "check", path)
    assert status == 0
    assert "no defects found" not in out
    assert "WARNING: a triangle soup: 100 of 100 components are single triangles" in out
    (row,) = [line for line in out.splitlines() if line.startswith("  components ")]
    assert row.split()[:2] == ["components", "100"]
    assert row.endswith("100 single triangles: a triangle soup")
    assert out.splitlines()[-1].endswith("; 1 with warnings")
    status, data = check_json(capsys, path)
    entry = data["files"][0]
    assert status == 0 and entry["defects"] == [] and not data["defects_found"]
    assert entry["warnings"] == [
        {
            "code": "triangle_soup",
            "count": 100,
            "message": "a triangle soup: 100 of 100 components are single "
            "triangles, sharing no vertex once welded",
        }
    ]
    assert entry["report"]["soup"] is True
    assert data["summary"]["with_warnings"] == 1


def test_a_soup_check_with_strict_is_a_defect(capsys, tmp_path):
    path = _soup_stl(tmp_path)
    status, data = check_json(capsys, "--strict", path)
    entry = data["files"][0]
    assert status == 1 and data["defects_found"]
    assert [d["code"] for d in entry["defects"]] == ["triangle_soup"]
    status, out, _ = run(capsys, "check", "--strict", path)
    assert status == 1
    assert "DEFECTS: a triangle soup: 100 of 100" in out
    assert "WARNING" not in out  # said once, as a defect


def test_a_closed_body_has_no_soup_warning(capsys, tmp_path):
    path = tmp_path / "box.stl"
    write_mesh(path, *box())
    for extra in ([], ["--strict"]):
        status, out, _ = run(capsys, "check", *extra, path)
        assert status == 0 and "no defects found" in out and "WARNING" not in out
    status, data = check_json(capsys, path)
    assert data["files"][0]["warnings"] == [] and not data["files"][0]["report"]["soup"]
    assert data["summary"]["with_warnings"] == 0
