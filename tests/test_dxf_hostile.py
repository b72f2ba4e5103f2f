"""Hostile DXF files: claims multiplied out before anything is expanded or
allocated, and lies refused with the file and the entity named."""

from __future__ import annotations

import re
import time

import numpy as np
import pytest
from geoml_math.adapters import _dxf, write_dxf

ezdxf = pytest.importorskip("ezdxf")


def _tri_block(doc, name, inserts=()):
    block = doc.blocks.new(name)
    block.add_3dface([(0, 0, 0), (1, 0, 0), (0, 1, 0)])
    for other in inserts:
        block.add_blockref(other, (0, 0))


def _fan(path, width, levels):
    """Block L0 inserting L1 ``width`` times, ..., each block one 3DFACE."""
    doc = ezdxf.new("R2013")
    _tri_block(doc, f"L{levels}")
    for level in reversed(range(levels)):
        _tri_block(doc, f"L{level}", [f"L{level + 1}"] * width)
    doc.modelspace().add_blockref("L0", (0, 0))
    doc.saveas(path)
    return path


# --- INSERT fan-outs and MINSERTs: refused up front ------------------------------


def test_a_wide_fan_out_is_refused_before_it_is_expanded(tmp_path):
    path = _fan(tmp_path / "fan.dxf", 100, 4)  # 1.01e8 faces claimed
    start = time.process_time()
    message = (
        r"fan\.dxf: INSERTs bring in more than 1000000 faces .*"
        r"read with max_inserted raised, or inserts=False"
    )
    with pytest.raises(ValueError, match=message):
        _dxf.read_dxf(path, max_inserted=1_000_000)
    # not a timing assertion on the machine's speed: expanding would take
    # minutes, so anything under a minute means nothing was expanded
    assert time.process_time() - start < 60


def test_a_fan_out_within_the_limit_is_read_whole(tmp_path):
    path = _fan(tmp_path / "fan.dxf", 3, 3)
    mesh = _dxf.read_dxf(path)
    assert len(mesh.triangles) == 1 + 3 + 9 + 27
    with pytest.raises(ValueError, match="more than 39 faces"):
        _dxf.read_dxf(path, max_inserted=39)
    assert len(_dxf.read_dxf(path, max_inserted=40).triangles) == 40


def test_the_limit_counts_the_whole_file_and_the_cli_names_its_flag(tmp_path):
    from geoml_math.cli import error_text

    path = _fan(tmp_path / "fan.dxf", 10, 3)  # 1111 faces
    with pytest.raises(ValueError) as info:
        _dxf.read_dxf(path, max_inserted=1000)
    assert "run with --max-inserted raised" in error_text(info.value)


def test_a_shared_block_still_meets_the_depth_limit(tmp_path):
    # B0 -> B1 -> B2 and B0 -> B2: B2 is counted once (memoised) but the
    # chain through B1 is the deeper one
    doc = ezdxf.new("R2013")
    _tri_block(doc, "B2")
    _tri_block(doc, "B1", ["B2"])
    _tri_block(doc, "B0", ["B2", "B1"])
    doc.modelspace().add_blockref("B0", (0, 0))
    path = tmp_path / "deep.dxf"
    doc.saveas(path)
    assert len(_dxf.read_dxf(path).triangles) == 4
    with pytest.raises(ValueError, match=r"INSERTs nest 3 deep .*max_insert_depth"):
        _dxf.read_dxf(path, max_insert_depth=2)


def test_a_cycle_is_refused_by_the_count(tmp_path):
    doc = ezdxf.new("R2013")
    _tri_block(doc, "A")
    _tri_block(doc, "B", ["A"])
    doc.blocks.get("A").add_blockref("B", (0, 0))
    doc.modelspace().add_blockref("A", (0, 0))
    path = tmp_path / "cycle.dxf"
    doc.saveas(path)
    with pytest.raises(
        ValueError, match=r"inserts the block into itself \('A' -> 'B' -> 'A'\)"
    ):
        _dxf.read_dxf(path)


@pytest.mark.parametrize("rows, cols", [(10000, 10000), (1, 2000000)])
def test_a_huge_minsert_is_refused_up_front(tmp_path, rows, cols):
    doc = ezdxf.new("R2013")
    _tri_block(doc, "T")
    doc.modelspace().add_blockref("T", (0, 0)).grid(size=(rows, cols), spacing=(10, 10))
    path = tmp_path / "minsert.dxf"
    doc.saveas(path)
    with pytest.raises(ValueError, match=r"more than 1000000 faces .*'T'"):
        _dxf.read_dxf(path)


def test_a_big_mesh_inserted_many_times_is_refused_by_its_faces(tmp_path, monkeypatch):
    # one entity of 1000 faces, a MINSERT of 1000 x 1000 copies: 1e6
    # entities passed an entity count, 1e9 faces do not (refused up front,
    # the fast path declining before it expands anything)
    from geoml_math.adapters import _dxf_fast

    def never(*args, **kwargs):
        raise AssertionError("expanded")

    doc = ezdxf.new("R2000")
    strip = np.arange(1002)
    mesh = doc.blocks.new("BIG").add_mesh()
    with mesh.edit_data() as data:
        data.vertices = np.c_[strip // 2, strip % 2, np.zeros(1002)].tolist()
        data.faces = [(i, i + 1, i + 2) for i in range(1000)]
    doc.modelspace().add_blockref("BIG", (0, 0)).grid(size=(1000, 1000), spacing=(1, 1))
    path = tmp_path / "big.dxf"
    doc.saveas(path)
    monkeypatch.setattr(_dxf_fast, "expand", never)
    assert _dxf_fast.read_fast(path, path.read_bytes()) is None
    start = time.process_time()
    with pytest.raises(ValueError, match=r"more than 1000000 faces .*'BIG'"):
        _dxf.read_dxf(path)
    assert time.process_time() - start < 60  # nothing expanded (see above)


def test_a_minsert_inside_a_block_is_multiplied_out(tmp_path):
    doc = ezdxf.new("R2013")
    _tri_block(doc, "T")
    doc.blocks.new("G").add_blockref("T", (0, 0)).grid(size=(3, 4), spacing=(10, 10))
    doc.modelspace().add_blockref("G", (0, 0)).grid(size=(2, 1), spacing=(100, 100))
    path = tmp_path / "grid.dxf"
    doc.saveas(path)
    assert len(_dxf.read_dxf(path).triangles) == 24
    with pytest.raises(ValueError, match="more than 23 faces"):
        _dxf.read_dxf(path, max_inserted=23)


# --- MESH face sizes that lie ------------------------------------------------------


def _mesh_lie(path, first_size):
    """write_dxf's two-triangle MESH with its first face size tag rewritten."""
    pts = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 1]], dtype=float)
    write_dxf(path, pts, [[0, 1, 2], [1, 3, 2]], entity="mesh", dxfversion="R2000")
    text = path.read_bytes()
    m = re.compile(rb"\n 90\n\s*3\r?\n").search(text, text.find(b"\n 93\n"))
    path.write_bytes(text[: m.start()] + b"\n 90\n%d\n" % first_size + text[m.end() :])
    return path


def _ezdxf_path_only(monkeypatch):
    monkeypatch.setattr(_dxf, "read_tags", lambda *a, **k: None)


@pytest.mark.parametrize("route", ["auto", "ezdxf"])
def test_a_face_size_of_2_to_the_31_is_refused_without_allocating(
    tmp_path, monkeypatch, route
):
    if route == "ezdxf":
        _ezdxf_path_only(monkeypatch)
    path = _mesh_lie(tmp_path / "lie.dxf", 2**31 - 1)
    message = (
        r"lie\.dxf: MESH #\w+ on layer '0': face 0's size tag \(group code 90\) "
        r"claims 2147483647 corners but 7 follow: the entity is corrupt"
    )
    with pytest.raises(ValueError, match=message):
        _dxf.read_dxf(path)


@pytest.mark.parametrize("route", ["auto", "ezdxf"])
@pytest.mark.parametrize("size", [0, 2])
def test_a_face_size_below_3_is_refused(tmp_path, monkeypatch, route, size):
    if route == "ezdxf":
        _ezdxf_path_only(monkeypatch)
    path = _mesh_lie(tmp_path / "lie.dxf", size)
    message = (
        rf"lie\.dxf: MESH #\w+ on layer '0': face 0's size tag \(group code 90\) "
        rf"is {size}, where a face has 3 corners or more"
    )
    with pytest.raises(ValueError, match=message):
        _dxf.read_dxf(path)


def test_sizes_not_adding_up_to_the_count_are_refused(tmp_path, monkeypatch):
    _ezdxf_path_only(monkeypatch)
    pts = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 1]], dtype=float)
    path = tmp_path / "count.dxf"
    write_dxf(path, pts, [[0, 1, 2], [1, 3, 2]], entity="mesh", dxfversion="R2000")
    text = path.read_bytes()
    at = text.find(b"\n 93\n")
    end = text.index(b"\n", at + 5)
    assert text[at + 5 : end].strip() == b"8"
    path.write_bytes(text[: at + 5] + b"9" + text[end:])
    message = (
        r"count\.dxf: MESH #\w+ on layer '0': its face list \(group code 93\) "
        r"counts 9 items but 8 follow"
    )
    with pytest.raises(ValueError, match=message):
        _dxf.read_dxf(path)


def test_a_binary_mesh_with_a_short_face_is_refused(tmp_path):
    doc = ezdxf.new("R2013")
    mesh = doc.modelspace().add_mesh()
    with mesh.edit_data() as data:
        data.vertices = [(0, 0, 0), (1, 0, 0), (0, 1, 0), (1, 1, 0)]
        data.faces = [(0, 1, 2), (1, 3)]
    path = tmp_path / "short.dxf"
    doc.saveas(path, fmt="bin")
    with pytest.raises(
        ValueError, match=r"short\.dxf: MESH #\w+ .*: face 1 has 2 corners"
    ):
        _dxf.read_dxf(path)


def test_an_honest_mesh_reads_on_both_paths(tmp_path, monkeypatch):
    path = _mesh_lie(tmp_path / "ok.dxf", 3)
    fast = _dxf.read_dxf(path).triangles.tolist()
    _ezdxf_path_only(monkeypatch)
    assert _dxf.read_dxf(path).triangles.tolist() == fast == [[0, 1, 2], [1, 3, 2]]


@pytest.mark.parametrize(
    "route",
    [
        "auto",
        "ezdxf",
    ],
)
def test_a_face_size_of_1_that_cuts_the_list_exactly_is_refused(
    tmp_path, monkeypatch, route
):
    # sizes 1 [0], 1 [2], 3 [1, 3, 2]: the 8 tags cut into faces exactly
    if route == "ezdxf":
        _ezdxf_path_only(monkeypatch)
    path = _mesh_lie(tmp_path / "lie.dxf", 1)
    with pytest.raises(ValueError, match=r"face 0's size tag .* is 1, where"):
        _dxf.read_dxf(path)


# --- POLYLINE vertices without three coordinates -----------------------------------


@pytest.mark.parametrize("entity", ["polyface", "polymesh"])
def test_a_vertex_without_three_coordinates_names_the_file_and_entity(tmp_path, entity):
    # the fuzz suite's mutation: a VERTEX's group code 20 changed to 19, so
    # its location is no point; ezdxf's recovering loader keeps the VERTEX
    pts = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 1]], dtype=float)
    path = tmp_path / "vertex.dxf"
    write_dxf(path, pts, [[0, 1, 2], [1, 3, 2]], entity="polyface", dxfversion="R2013")
    if entity == "polymesh":
        doc = ezdxf.new("R2013")
        grid = doc.modelspace().add_polymesh(size=(2, 2), dxfattribs={"layer": "g"})
        for i, p in enumerate([(0, 0, 0), (1, 0, 0), (0, 1, 0), (1, 1, 1)]):
            grid.set_mesh_vertex((i // 2, i % 2), p)
        doc.saveas(path)
    lines = path.read_text().split("\n")
    at = next(
        k for k in range(lines.index("VERTEX"), len(lines)) if lines[k].strip() == "20"
    )
    lines[at] = " 19"
    path.write_text("\n".join(lines))
    message = (
        rf"vertex\.dxf: {entity.upper()} #\w+ on layer '\w+': vertex 0 "
        r"\(VERTEX #\w+\) has no location, where a vertex has 3 coordinates"
    )
    with pytest.raises(ValueError, match=message):
        _dxf.read_dxf(path)


def test_what_ezdxf_logs_while_recovering_is_not_printed_beside_the_error():
    # with no logging configured, Python's last-resort handler printed
    # ezdxf's "recovered invalid integer value ..." to stderr
    import logging

    from geoml_math.adapters._ezdxf import ezdxf_module

    ezdxf_module()
    handlers = logging.getLogger("ezdxf").handlers
    assert any(isinstance(h, logging.NullHandler) for h in handlers)


# --- the fast reader on the same files ---------------------------------------------


def test_the_fast_path_declines_a_fan_out_before_expanding_anything(
    tmp_path, monkeypatch
):
    from geoml_math.adapters import _dxf_fast
    from geoml_math.adapters._dxf_fast import read_fast

    def never(*args, **kwargs):
        raise AssertionError("expanded")

    monkeypatch.setattr(_dxf_fast, "expand", never)
    wide = _fan(tmp_path / "wide.dxf", 100, 4)
    assert read_fast(wide, wide.read_bytes(), max_inserted=1_000_000) is None
    doc = ezdxf.new("R2000")
    _tri_block(doc, "T")
    ref = doc.modelspace().add_blockref("T", (0, 0))
    ref.grid(size=(10_000, 10_000), spacing=(1, 1))
    grid = tmp_path / "grid.dxf"
    doc.saveas(grid)
    assert read_fast(grid, grid.read_bytes()) is None


def test_the_fast_path_reads_a_fan_out_within_the_limit_as_ezdxf_does(tmp_path):
    from tests.test_dxf_fast import compare

    path = _fan(tmp_path / "fan.dxf", 3, 3)
    assert compare(path) == "fast"
    assert compare(path, max_inserted=39) == "declined"
    assert compare(path, max_inserted=40) == "fast"
