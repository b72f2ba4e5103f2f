"""The vectorised DXF reader (adapters/_dxf_fast.py) against the ezdxf path.

Both paths of ``read_dxf`` run on every DXF fixture, on files ezdxf writes
for each mesh entity type and DXF version (and the same files with CRLF line
endings, unpadded and padded group codes), and on mutated copies of them
(truncated, bytes flipped, lines swapped, pairs dropped or doubled, counts
that lie).  Their arrays must be identical, dtype included, or the fast path
must have declined.  The mutations are a seeded sample here; set
``GEOML_DXF_FUZZ=5000`` (say) for a long run.
"""

from __future__ import annotations

import os
import random
from contextlib import contextmanager
from pathlib import Path
from unittest import mock

import numpy as np
import pytest
from geoml_math.adapters import _dxf
from geoml_math.adapters._dxf_fast import read_fast

from tests.conftest import FIXTURES

SHARED = Path("/work/shared/fixtures/real")
FIXTURE_FILES = sorted(
    {
        p.resolve()
        for d in (FIXTURES / "real", FIXTURES / "constructed", SHARED)
        if d.is_dir()
        for p in d.glob("*.dxf")
    }
)
FIELDS = ("points", "triangles", "triangle_face", "layers", "entity_types", "handles")


@contextmanager
def _ezdxf_only():
    with mock.patch.object(_dxf, "read_tags", lambda *a, **k: None):
        yield


def _outcome(fn):
    try:
        return fn(), None
    except ValueError as exc:
        return None, str(exc)


def _same(a, b) -> bool:
    arrays = [(getattr(a, k), getattr(b, k)) for k in FIELDS]
    arrays += [(a.faces.indices, b.faces.indices), (a.faces.offsets, b.faces.offsets)]
    return all(x.dtype == y.dtype and np.array_equal(x, y) for x, y in arrays)


def compare(path: Path, **kw) -> str:
    """``"fast"`` when the fast path read ``path`` as ezdxf does, ``"declined"``
    when it left the file to ezdxf (which then read it or refused it),
    ``"error"`` when the file was refused before ezdxf (a value that is not a
    number); an AssertionError when the paths disagree."""
    calls = []
    real = _dxf.read_tags

    def spy(*args, **kwargs):
        out = real(*args, **kwargs)
        calls.append(out is not None)
        return out

    with mock.patch.object(_dxf, "read_tags", spy):
        full, full_err = _outcome(lambda: _dxf.read_dxf(path, **kw))
    with _ezdxf_only():
        slow, slow_err = _outcome(lambda: _dxf.read_dxf(path, **kw))
    if calls and calls[0]:
        assert slow_err is None, f"{path}: fast path read it, ezdxf said {slow_err}"
        assert _same(full, slow), f"{path}: the paths disagree"
        return "fast"
    if full_err is not None and "which is not a number" in full_err:
        return "error"
    assert (full_err is None) == (slow_err is None), (full_err, slow_err)
    if full is not None:
        assert _same(full, slow)
    return "declined"


# --- fixtures and generated files -------------------------------------------


@pytest.mark.parametrize("path", FIXTURE_FILES, ids=lambda p: p.name)
def test_both_paths_agree_on_every_fixture(path):
    compare(path)


def test_the_fast_path_reads_the_plain_mesh_fixtures():
    fast = {p.name for p in FIXTURE_FILES if read_fast(p, p.read_bytes())}
    assert {"shafts_small.dxf", "Fault.dxf", "3dface.dxf", "104.dxf"} <= fast


def test_layers_and_inserts_keywords_agree(tmp_path):
    path = FIXTURES / "constructed" / "sheet_two_layers.dxf"
    mesh = _dxf.read_dxf(path)
    for layer in sorted(set(mesh.layers.tolist())):
        assert compare(path, layers=[layer.upper()]) == "fast"
    assert compare(FIXTURES / "real" / "uncommon.dxf", inserts=False) in (
        "fast",
        "declined",
    )


def _coords(rng, n):
    base = np.array([5.9e5, 6.6e6, 120.0])
    pts = base + rng.uniform(-500, 500, (n, 3))
    pts[::7] = np.round(pts[::7], 2)  # some short decimals, some integers
    pts[::11] = np.round(pts[::11])
    pts[3::13] *= -1
    return pts


def _write(path, kind, version, seed=0):
    import ezdxf

    rng = np.random.default_rng(seed)
    doc = ezdxf.new(version)
    msp = doc.modelspace()
    for layer_no in range(2):
        layer = f"L{layer_no} pit"
        pts = _coords(rng, 12)
        faces = [tuple(rng.choice(12, 3, replace=False).tolist()) for _ in range(6)]
        faces.append((0, 1, 2, 3))
        if kind == "3dface":
            for f in faces:
                corners = [pts[i].tolist() for i in f]
                msp.add_3dface(corners, dxfattribs={"layer": layer})
        elif kind == "mesh":
            mesh = msp.add_mesh(dxfattribs={"layer": layer})
            with mesh.edit_data() as data:
                data.vertices = pts.tolist()
                data.faces = faces
        elif kind == "polyface":
            pf = msp.add_polyface(dxfattribs={"layer": layer})
            pf.append_faces([[pts[i].tolist() for i in f] for f in faces])
        else:
            pm = msp.add_polymesh(size=(3, 4), dxfattribs={"layer": layer})
            for i in range(3):
                for j in range(4):
                    pm.set_mesh_vertex((i, j), pts[i * 4 + j].tolist())
        msp.add_line((0, 0), (1, 1))  # other entities in between
    doc.saveas(path)
    return path


KINDS = ("3dface", "mesh", "polyface", "polymesh")
VERSIONS = ("R12", "R2000", "R2013", "R2018")
CASES = [(k, v) for k in KINDS for v in VERSIONS if not (k == "mesh" and v == "R12")]


@pytest.mark.parametrize("kind,version", CASES)
def test_the_fast_path_reads_what_ezdxf_writes(tmp_path, kind, version):
    path = _write(tmp_path / f"{kind}.dxf", kind, version)
    assert compare(path) == "fast"


def _recode(text: str, how: str) -> str:
    lines = text.split("\n")
    if how == "crlf":
        return "\r\n".join(lines)
    codes = range(0, len(lines) - 1, 2)
    for i in codes:
        c = lines[i].strip()
        lines[i] = c if how == "unpadded" else c.rjust(3 if len(c) < 3 else 4)
    return "\n".join(lines)


@pytest.mark.parametrize("how", ["crlf", "unpadded", "padded"])
@pytest.mark.parametrize("kind", KINDS)
def test_line_endings_and_code_padding_change_nothing(tmp_path, how, kind):
    src = _write(tmp_path / "a.dxf", kind, "R2013", seed=3)
    path = tmp_path / "b.dxf"
    path.write_bytes(_recode(src.read_text(), how).encode())
    assert compare(path) == "fast"
    np.testing.assert_array_equal(_dxf.read_dxf(path).points, _dxf.read_dxf(src).points)


def test_floats_round_as_python_float_does(tmp_path):
    rng = np.random.default_rng(7)
    values = np.concatenate(
        [
            rng.uniform(-1e7, 1e7, 3000),
            rng.uniform(-1, 1, 1000) * 10.0 ** rng.integers(-30, 30, 1000),
        ]
    )
    texts = [repr(float(v)) for v in values] + [f"{v:.6f}" for v in values[:1500]]
    texts += ["-0.0", "0", "+5", ".5", "5.", "-.25", "1e5", "1E-3", "  7.5", "0.1"]
    texts += ["123456789012345678.5", "0.30000000000000004", "9007199254740993"]
    # halfway between two float64s: ties to even, as float() rounds them
    texts += ["9007199254740995", "-4503599627370497.5", "18014398509481989"]
    texts += ["1" * 15, "9" * 15 + ".5", "0." + "0" * 20 + "1", "-" + "7" * 16]
    texts = texts[: len(texts) // 12 * 12]
    body = "".join(
        "  0\n3DFACE\n  8\n0\n"
        + "".join(
            f" {10 * (1 + j % 3) + j // 3}\n{texts[12 * i + j]}\n" for j in range(12)
        )
        for i in range(len(texts) // 12)
    )
    path = tmp_path / "floats.dxf"
    path.write_text(f"  0\nSECTION\n  2\nENTITIES\n{body}  0\nENDSEC\n  0\nEOF\n")
    assert compare(path) == "fast"
    want = np.array([float(t) for t in texts]).reshape(-1, 4, 3)
    got = _dxf.read_dxf(path).points
    assert got.shape == (want.shape[0] * 4, 3)  # no fourth corner repeats
    assert np.array_equal(got, want.reshape(-1, 3))
    assert np.array_equal(np.signbit(got), np.signbit(want.reshape(-1, 3)))


# --- values that do not parse, faces that lie -------------------------------

BAD_VALUES = ["6641874.7O655", "0x1p3", "1_000.5", "1.5.2", "", "12,5", "--1"]


@pytest.mark.parametrize("text", BAD_VALUES)
@pytest.mark.parametrize("kind", ["3dface", "mesh", "insert"])
def test_a_value_that_is_not_a_number_names_file_line_and_text(tmp_path, kind, text):
    import ezdxf

    doc = ezdxf.new("R2013")
    msp = doc.modelspace()
    tri = [(1.25, 2.5, 3.0), (4.0, 5.0, 6.0), (7.0, 8.5, 9.0)]
    if kind == "mesh":
        mesh = msp.add_mesh()
        with mesh.edit_data() as data:
            data.vertices = tri
            data.faces = [(0, 1, 2)]
    else:
        block = doc.blocks.new("B") if kind == "insert" else msp
        block.add_3dface(tri)
        if kind == "insert":  # a structure the fast path leaves to ezdxf
            msp.add_blockref("B", (0, 0))
    path = tmp_path / "bad.dxf"
    doc.saveas(path)
    lines = path.read_text().split("\n")
    at = lines.index("8.5")
    lines[at] = text
    path.write_text("\n".join(lines))
    message = rf"bad\.dxf: line {at + 1}: group code \d+ holds {text!r}, which is"
    with pytest.raises(ValueError, match=message):
        _dxf.read_dxf(path)


def _mesh_with_sizes(path, last_size):
    import ezdxf

    doc = ezdxf.new("R2013")
    mesh = doc.modelspace().add_mesh(dxfattribs={"layer": "ore"})
    with mesh.edit_data() as data:
        data.vertices = [(0, 0, 0), (1, 0, 0), (0, 1, 0), (1, 1, 0)]
        data.faces = [(0, 1, 2), (1, 3, 2)]
    doc.saveas(path)
    lines = path.read_text().split("\n")
    k = lines.index(" 93")
    assert lines[k + 11] == "3"  # the second face's size tag
    lines[k + 11] = str(last_size)
    path.write_text("\n".join(lines))
    return path


@pytest.mark.parametrize("claim", [4, 100])
def test_a_mesh_face_claiming_more_corners_than_follow_names_the_mesh(tmp_path, claim):
    path = _mesh_with_sizes(tmp_path / "lie.dxf", claim)
    assert read_fast(path, path.read_bytes()) is None
    assert compare(path) == "declined"
    message = rf"lie\.dxf: MESH #\w+ on layer 'ore': face 1's size tag .* {claim} "
    with pytest.raises(ValueError, match=message + "corners but 3 follow"):
        _dxf.read_dxf(path)


def test_an_honest_face_size_is_read(tmp_path):
    path = _mesh_with_sizes(tmp_path / "ok.dxf", 3)
    assert compare(path) == "fast"


# --- mutated files ------------------------------------------------------------


def _mutate(data: bytes, rng: random.Random) -> bytes:
    lines = data.split(b"\n")
    how = rng.choice(["truncate", "flip", "swap", "drop", "double", "count", "digit"])
    i = rng.randrange(len(lines) - 1)
    if how == "truncate":
        return b"\n".join(lines[:i] + [b"  0", b"EOF", b""])
    if how == "flip":
        b = bytearray(data)
        j = rng.randrange(len(b))
        b[j] ^= 1 << rng.randrange(7)
        return bytes(b)
    if how == "swap":
        j = rng.randrange(len(lines) - 1)
        lines[i], lines[j] = lines[j], lines[i]
    elif how == "drop":
        i -= i % 2
        del lines[i : i + 2]
    elif how == "double":
        i -= i % 2
        lines[i:i] = lines[i : i + 2]
    elif how == "count":  # a count or an index that lies
        ints = [k for k in range(1, len(lines), 2) if lines[k].strip().isdigit()]
        if ints:
            k = rng.choice(ints)
            lines[k] = b"%d" % (int(lines[k]) + rng.choice([-2, -1, 1, 2, 50]))
    else:  # a digit changed inside a number
        nums = [k for k in range(1, len(lines), 2) if b"." in lines[k]]
        if nums:
            k = rng.choice(nums)
            s = bytearray(lines[k])
            s[rng.randrange(len(s))] = ord(rng.choice("0123456789.-eO "))
            lines[k] = bytes(s)
    return b"\n".join(lines)


def _bases(tmp_path):
    out = [_write(tmp_path / f"{k}.dxf", k, "R2000", seed=5) for k in KINDS]
    out.append(FIXTURES / "constructed" / "sheet_two_layers.dxf")
    return [p.read_bytes() for p in out]


def test_mutated_files_never_read_differently(tmp_path):
    """Identical arrays, or the fast path declined: never a file read fast
    that ezdxf refuses, wherever the damage lies (a broken table, a layout
    pointing at the wrong object, the section structure)."""
    _fuzz(tmp_path, _bases(tmp_path), 20261220)


def _fuzz(tmp_path, bases: list[bytes], seed: int) -> None:
    """``GEOML_DXF_FUZZ`` (30) mutated copies of ``bases`` through
    :func:`compare`: identical arrays or a decline, and some read fast."""
    n = int(os.environ.get("GEOML_DXF_FUZZ", "30"))
    rng = random.Random(seed)
    seen = {"fast": 0, "declined": 0, "error": 0}
    for t in range(n):
        data = _mutate(rng.choice(bases), rng)
        path = tmp_path / f"m{t % 4}.dxf"
        path.write_bytes(data)
        try:
            seen[compare(path)] += 1
        except AssertionError as exc:
            raise AssertionError(f"mutation {t}: {exc}") from None
    assert seen["fast"] > 0
    print(seen)


@pytest.mark.parametrize(
    "old,new",
    [
        (b"100\nAcDbLinetypeTableRecord\n", b""),  # a record's subclass gone
        (b"  2\n*Model_Space\n", b""),  # the modelspace block unnamed
    ],
)
def test_damage_outside_the_entities_declines(tmp_path, old, new):
    data = _write(tmp_path / "a.dxf", "3dface", "R2000", seed=5).read_bytes()
    assert old in data
    path = tmp_path / "b.dxf"
    path.write_bytes(data.replace(old, new, 1))
    assert read_fast(path, path.read_bytes()) is None
    assert compare(path) == "declined"


@pytest.mark.parametrize(
    ("handle", "fast"),
    [
        (b"420.0", False),  # no hex number: ezdxf makes up another handle
        (b"g1", False),
        (b"0", False),  # ezdxf refuses the file
        (b"-1", False),  # int(..., 16) takes it; this reader does not guess
        (b"0x1f", False),
        (b"00", True),
        (b"1f", True),
        (b"FFFFFFFFFFFFFFFF", True),
    ],
)
@pytest.mark.parametrize("kind", ["3dface", "mesh", "polyface"])
def test_a_handle_ezdxf_would_not_keep_declines(tmp_path, kind, handle, fast):
    """Fuzz seed 4, read.dxf.mutated[51]: a 3DFACE whose handle line was
    swapped with a coordinate (``5 / 420.0``) read as handle ``420.0`` on the
    fast path and ``38`` (made up) through ezdxf."""
    data = _write(tmp_path / "a.dxf", kind, "R2000", seed=2).read_bytes()
    at = data.index(b"\n  5\n", data.index(b"ENTITIES")) + 5
    end = data.index(b"\n", at)
    path = tmp_path / "b.dxf"
    path.write_bytes(data[:at] + handle + data[end:])
    assert compare(path) == ("fast" if fast else "declined")


@pytest.mark.parametrize("version", ["R12", "R2013"])
@pytest.mark.parametrize("kind", ["3dface", "mesh", "polyface"])
def test_what_write_dxf_writes_reads_fast_and_exactly(tmp_path, kind, version):
    if kind == "mesh" and version == "R12":
        return
    rng = np.random.default_rng(4)
    pts = _coords(rng, 300) + rng.uniform(0, 1e-3, (300, 3))  # 17 digits
    pts[:5] = [[0.0, -0.0, 1e-300], [0.1, 5.0, -5.0], [1e14, 2.0**53, 1 / 3]] + [
        [1e-4, -9.99e-5, 123.0]
    ] * 2
    tri = np.array([rng.choice(300, 3, replace=False) for _ in range(500)])
    path = _dxf.write_dxf(tmp_path / "w.dxf", pts, tri, entity=kind, dxfversion=version)
    assert compare(path) == "fast"
    got = _dxf.read_dxf(path).points
    want = pts[tri].reshape(-1, 3) if kind == "3dface" else pts
    assert np.array_equal(got, want) and np.array_equal(
        np.signbit(got), np.signbit(want)
    )


# --- INSERTs of mesh blocks -----------------------------------------------------


def _block_content(block, kind, rng, layer):
    """A few mesh entities of ``kind`` in ``block`` (a block or modelspace)."""
    pts = rng.uniform(-50, 50, (12, 3)).round(3)
    faces = [tuple(rng.choice(12, 3, replace=False).tolist()) for _ in range(4)]
    faces.append((0, 1, 2, 3))
    attribs = {"layer": layer}
    if kind == "3dface":
        for f in faces:
            block.add_3dface([pts[i].tolist() for i in f], dxfattribs=attribs)
        # a quad whose fourth corner is a hair off its third: a quad in the
        # file, perhaps a triangle once scaled (ezdxf compares after)
        c = pts[[4, 5, 6, 6]].copy()
        c[3, 0] += 1e-12
        block.add_3dface(c.tolist(), dxfattribs=attribs)
    elif kind == "mesh":
        mesh = block.add_mesh(dxfattribs=attribs)
        with mesh.edit_data() as data:
            data.vertices = pts.tolist()
            data.faces = faces
    elif kind == "polyface":
        pf = block.add_polyface(dxfattribs=attribs)
        pf.append_faces([[pts[i].tolist() for i in f] for f in faces])
    else:
        pm = block.add_polymesh(size=(3, 4), dxfattribs=attribs)
        for i in range(3):
            for j in range(4):
                pm.set_mesh_vertex((i, j), pts[i * 4 + j].tolist())


PLACEMENTS = {
    "plain": {},
    "rotated": {"rotation": 33.3},
    "scaled": {"xscale": 2.5, "yscale": 2.5, "zscale": 2.5},
    "mirrored": {"xscale": -1.5, "yscale": 1.5, "zscale": 1.5, "rotation": 190.0},
    "nonuniform": {"xscale": 2.0, "yscale": 0.5, "zscale": 3.0},
    "extruded": {"extrusion": (0.3, -0.4, 0.866), "rotation": 12.0},
    "skewed": {"xscale": 2.0, "yscale": 0.5, "zscale": 1.0, "rotation": 30.0},
}


def _write_inserts(
    path, version, kinds, *, depth=1, place="rotated", grid=None, spacing=(7.25, 11.5)
):
    """A file whose modelspace INSERTs blocks of mesh entities: ``depth``
    blocks nested (each inserting the next, plus its own entities), a
    MINSERT grid ``(rows, cols)`` at the top if asked, a block base point,
    mesh entities in modelspace around the INSERTs."""
    import ezdxf

    rng = np.random.default_rng(len(kinds) + depth)
    doc = ezdxf.new(version)
    msp = doc.modelspace()
    names = [f"B{k}" for k in range(depth)]
    for k, name in enumerate(names):
        block = doc.blocks.new(name, base_point=(1.5 * k, -2.0, 0.25))
        for j, kind in enumerate(kinds):
            _block_content(block, kind, rng, "0" if j == 0 else f"in{k}")
        if k + 1 < depth:
            inner = "extruded" if place == "skewed" else place  # tilted inside
            attribs = {**PLACEMENTS[inner], "layer": "ignored"}
            block.add_blockref(names[k + 1], (3.0, 4.0 + k, -1.0), dxfattribs=attribs)
    _block_content(msp, kinds[0], rng, "top")
    attribs = dict(PLACEMENTS[place])
    ref = msp.add_blockref(names[0], (5.9e5, 6.6e6, 120.5), dxfattribs=attribs)
    if grid is not None:
        ref.grid(size=grid, spacing=spacing)
    msp.add_line((0, 0), (1, 1))
    msp.add_blockref(names[-1], (-10.0, 3.0, 0.0), dxfattribs={"zscale": 4.0})
    _block_content(msp, kinds[-1], rng, "top")
    doc.saveas(path)
    return path


BLOCK_KINDS = [("3dface",), ("mesh",), ("polyface",), ("polymesh",)]
BLOCK_KINDS.append(("3dface", "mesh", "polyface", "polymesh"))


@pytest.mark.parametrize("kinds", BLOCK_KINDS, ids="+".join)
@pytest.mark.parametrize("version", ["R12", "R2000", "R2018"])
def test_inserts_of_each_mesh_kind_read_fast(tmp_path, version, kinds):
    if version == "R12" and "mesh" in kinds:
        kinds = tuple(k for k in kinds if k != "mesh") or ("3dface",)
    path = _write_inserts(tmp_path / "i.dxf", version, kinds)
    assert compare(path) == "fast"
    if kinds == ("3dface",):  # the hair-off quad: a triangle at 5.9e5 only
        sizes = _dxf.read_dxf(path).faces.sizes
        assert sizes[4:6].tolist() == [4, 4] and sizes[10:12].tolist() == [4, 3]


@pytest.mark.parametrize("place", sorted(PLACEMENTS))
@pytest.mark.parametrize("depth", [1, 2, 3])
def test_nested_and_placed_inserts_read_as_ezdxf_expands_them(tmp_path, depth, place):
    kinds = ("3dface", "mesh", "polyface")
    path = _write_inserts(tmp_path / "i.dxf", "R2013", kinds, depth=depth, place=place)
    got = compare(path)
    # ezdxf cannot re-express a tilted INSERT inside a non-uniformly scaled
    # one as an INSERT (it expands it in place): the fast path leaves that
    assert got == ("declined" if place == "skewed" and depth > 1 else "fast")


@pytest.mark.parametrize(
    "place,spacing",
    [("plain", (7.25, 11.5)), ("rotated", (7.25, 11.5)), ("extruded", (-3.0, 0.5))],
)
def test_minsert_grids_read_fast(tmp_path, place, spacing):
    kinds = ("3dface", "polymesh")
    path = _write_inserts(
        tmp_path / "i.dxf",
        "R2000",
        kinds,
        depth=2,
        place=place,
        grid=(3, 4),
        spacing=spacing,
    )
    assert compare(path) == "fast"
    mesh = _dxf.read_dxf(path)
    assert (mesh.handles == "").sum() > 12 * len(kinds)


@pytest.mark.parametrize("spacing", [(0.0, 5.0), (4.0, 0.0), (0.0, 0.0)])
def test_minsert_grids_with_a_zero_spacing_agree(tmp_path, spacing):
    path = _write_inserts(
        tmp_path / "i.dxf", "R2000", ("3dface",), grid=(3, 2), spacing=spacing
    )
    assert compare(path) == "fast"


@pytest.mark.parametrize("scale", [0.0, 1e-300, 1e300])
def test_degenerate_and_huge_scales_agree_or_decline(tmp_path, scale):
    import ezdxf

    doc = ezdxf.new("R2000")
    inner, outer = doc.blocks.new("IN"), doc.blocks.new("OUT")
    _block_content(inner, "3dface", np.random.default_rng(6), "0")
    _block_content(outer, "polyface", np.random.default_rng(7), "0")
    outer.add_blockref("IN", (1, 2, 3), dxfattribs={"rotation": 45.0})
    attribs = {"xscale": scale, "yscale": 1.0, "zscale": scale}
    doc.modelspace().add_blockref("OUT", (5, 6, 7), dxfattribs=attribs)
    path = tmp_path / "s.dxf"
    doc.saveas(path)
    compare(path)


def test_inserts_on_wanted_layers_and_inserts_false(tmp_path):
    path = _write_inserts(tmp_path / "i.dxf", "R2013", ("3dface", "mesh"), depth=2)
    for layers in (["0"], ["IN1"], ["top"], ["ignored"], ["in0", "TOP"]):
        compare(path, layers=layers)
    assert compare(path, layers=["in1"]) == "fast"
    assert compare(path, inserts=False) == "fast"


def _errors_agree(path, **kw):
    """Both paths refuse ``path`` with the same message (the fast one by
    declining)."""
    assert read_fast(path, path.read_bytes(), **kw) is None
    with pytest.raises(ValueError) as fast:
        _dxf.read_dxf(path, **kw)
    with _ezdxf_only(), pytest.raises(ValueError) as slow:
        _dxf.read_dxf(path, **kw)
    assert str(fast.value) == str(slow.value)
    return str(fast.value)


def test_insert_limits_give_the_ezdxf_paths_errors(tmp_path):
    path = _write_inserts(tmp_path / "i.dxf", "R2013", ("3dface",), depth=3)
    assert "nest 3 deep" in _errors_agree(path, max_insert_depth=2)
    assert compare(path, max_insert_depth=3) == "fast"
    assert "more than 20" in _errors_agree(path, max_inserted=20)
    grid = _write_inserts(tmp_path / "g.dxf", "R2013", ("3dface",), grid=(30, 30))
    assert "more than 5000" in _errors_agree(grid, max_inserted=5000)


@pytest.mark.parametrize("kind", ["3dface", "mesh", "polyface", "polymesh"])
def test_the_insert_limit_counts_faces_alike_on_both_paths(tmp_path, kind):
    # a MINSERT of 2 x 3 copies of a block: max_inserted counts each copy's
    # faces (a MESH its faces, a POLYFACE or POLYMESH its vertex records),
    # not its entities, and the fast path declines exactly where the ezdxf
    # path refuses
    import ezdxf

    doc = ezdxf.new("R2000")
    block = doc.blocks.new("T")
    _block_content(block, kind, np.random.default_rng(3), "0")
    first = next(iter(block))
    per_copy = {
        "3dface": len(block),  # one face per 3DFACE
        "mesh": 5,  # _block_content's five faces, one entity
        "polyface": len(getattr(first, "vertices", ())),  # vertices and faces
        "polymesh": 3 * 4,
    }[kind]
    assert per_copy > 1
    doc.modelspace().add_blockref("T", (0, 0)).grid(size=(2, 3), spacing=(100, 100))
    path = tmp_path / f"{kind}.dxf"
    doc.saveas(path)
    most = 6 * per_copy
    assert f"more than {most - 1} faces" in _errors_agree(path, max_inserted=most - 1)
    assert compare(path, max_inserted=most) == "fast"


def test_a_block_inserting_itself_gives_the_ezdxf_paths_error(tmp_path):
    import ezdxf

    doc = ezdxf.new("R2000")
    a, b = doc.blocks.new("A"), doc.blocks.new("B")
    _block_content(a, "3dface", np.random.default_rng(1), "0")
    a.add_blockref("B", (1, 0, 0))
    b.add_blockref("A", (0, 1, 0))
    doc.modelspace().add_blockref("A", (0, 0, 0))
    path = tmp_path / "loop.dxf"
    doc.saveas(path)
    assert "inserts the block into itself" in _errors_agree(path)


DECLINED = ["attrib", "anonymous", "line", "polyline", "missing", "xref", "twin"]
DECLINED.append("Twin")


@pytest.mark.parametrize("what", DECLINED)
def test_what_the_fast_path_does_not_model_declines(tmp_path, what):
    import ezdxf

    doc = ezdxf.new("R2013")
    name = "*U7" if what == "anonymous" else "B"
    block = doc.blocks.new(name)
    _block_content(block, "3dface", np.random.default_rng(2), "0")
    if what == "line":
        block.add_line((0, 0), (1, 1))
    if what == "polyline":  # a POLYLINE, but no mesh
        block.add_polyline2d([(0, 0), (1, 1), (2, 0)])
    if what.lower() == "twin":  # a second block of the same name, but for case
        _block_content(doc.blocks.new("TWIN"), "mesh", np.random.default_rng(4), "0")
    if what == "xref":
        block.block.dxf.flags |= 4
    ref = doc.modelspace().add_blockref("Nope" if what == "missing" else name, (1, 2))
    if what == "attrib":
        ref.add_attrib("TAG", "text")
    _block_content(doc.modelspace(), "mesh", np.random.default_rng(3), "top")
    path = tmp_path / "odd.dxf"
    doc.saveas(path)
    if what.lower() == "twin":
        twin = b"\nB\n" if what == "twin" else b"\nb\n"
        path.write_bytes(path.read_bytes().replace(b"\nTWIN\n", twin))
    assert read_fast(path, path.read_bytes()) is None
    assert compare(path) == "declined"


def test_mutated_insert_files_never_read_differently(tmp_path):
    """The mutation run of ``test_mutated_files_never_read_differently`` on
    files of nested INSERTs and MINSERT grids, R12 and R2000."""
    kinds = ("3dface", "polyface", "polymesh")
    bases = [
        _write_inserts(tmp_path / "a.dxf", "R12", kinds, depth=2, place="extruded"),
        _write_inserts(tmp_path / "b.dxf", "R2000", ("mesh",) + kinds, depth=3),
        _write_inserts(tmp_path / "c.dxf", "R2000", kinds[:1], grid=(2, 3)),
    ]
    _fuzz(tmp_path, [p.read_bytes() for p in bases], 20261221)
