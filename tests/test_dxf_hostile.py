"""Hostile DXF files: claims multiplied out before anything is expanded or
allocated, and lies refused with the file and the entity named."""

from __future__ import annotations

import time

import pytest
from geoml_math.adapters import _dxf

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
    path = _fan(tmp_path / "fan.dxf", 100, 4)  # 1.01e8 mesh entities claimed
    start = time.process_time()
    message = (
        r"fan\.dxf: INSERTs bring in more than 1000000 mesh entities .*"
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
    with pytest.raises(ValueError, match="more than 39 mesh entities"):
        _dxf.read_dxf(path, max_inserted=39)
    assert len(_dxf.read_dxf(path, max_inserted=40).triangles) == 40


def test_the_limit_counts_the_whole_file_and_the_cli_names_its_flag(tmp_path):
    from geoml_math.cli import error_text

    path = _fan(tmp_path / "fan.dxf", 10, 3)  # 1111 entities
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
    with pytest.raises(ValueError, match=r"more than 1000000 mesh entities .*'T'"):
        _dxf.read_dxf(path)


def test_a_minsert_inside_a_block_is_multiplied_out(tmp_path):
    doc = ezdxf.new("R2013")
    _tri_block(doc, "T")
    doc.blocks.new("G").add_blockref("T", (0, 0)).grid(size=(3, 4), spacing=(10, 10))
    doc.modelspace().add_blockref("G", (0, 0)).grid(size=(2, 1), spacing=(100, 100))
    path = tmp_path / "grid.dxf"
    doc.saveas(path)
    assert len(_dxf.read_dxf(path).triangles) == 24
    with pytest.raises(ValueError, match="more than 23 mesh entities"):
        _dxf.read_dxf(path, max_inserted=23)
