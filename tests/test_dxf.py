"""DXF reading and writing (geoml_math.adapters._dxf)."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from geoml_math.adapters._dxf import Faces, fan, read_dxf, write_dxf
from hypothesis import given
from hypothesis import strategies as st

from tests._meshes import box, read_only
from tests.conftest import FIXTURES

REAL = FIXTURES / "real"


def _new_doc():
    import ezdxf

    return ezdxf.new("R2010")


def _save(doc, path):
    doc.saveas(path)
    return path


def _mesh_dxf(path, vertices, faces, layer="ore"):
    doc = _new_doc()
    mesh = doc.modelspace().add_mesh(dxfattribs={"layer": layer})
    with mesh.edit_data() as data:
        data.vertices = vertices
        data.faces = faces
    return _save(doc, path)


PYRAMID_V = [(0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0), (0.5, 0.5, 1)]
PYRAMID_F = [(0, 3, 2, 1), (0, 1, 4), (1, 2, 4), (2, 3, 4), (3, 0, 4)]


# --- 3DFACE -----------------------------------------------------------------


def test_shafts_small_reads_every_corner_of_its_343_triangles_unmerged():
    mesh = read_dxf(REAL / "shafts_small.dxf")
    assert mesh.points.shape == (1029, 3)
    assert mesh.triangles.tolist() == np.arange(1029).reshape(343, 3).tolist()
    assert set(mesh.layers.tolist()) == {"Baron schakt"}
    assert set(mesh.entity_types.tolist()) == {"3DFACE"}


def test_3dface_corners_come_back_in_file_order():
    import ezdxf

    doc = ezdxf.readfile(REAL / "Fault.dxf")
    faces = list(doc.modelspace().query("3DFACE"))
    expected = np.array(
        [[tuple(f.dxf.get(f"vtx{i}")) for i in range(3)] for f in faces]
    )
    mesh = read_dxf(REAL / "Fault.dxf")
    np.testing.assert_array_equal(mesh.points, expected.reshape(-1, 3))


def test_a_quad_3dface_keeps_four_corners_and_fans_into_two_triangles(tmp_path):
    doc = _new_doc()
    doc.modelspace().add_3dface([(0, 0, 0), (1, 0, 0), (1, 1, 0), (0, 1, 0)])
    mesh = read_dxf(_save(doc, tmp_path / "quad.dxf"))
    assert mesh.points.shape == (4, 3)
    assert mesh.faces[0] == (0, 1, 2, 3)
    assert mesh.triangles.tolist() == [[0, 1, 2], [0, 2, 3]]
    assert mesh.triangle_face.tolist() == [0, 0]


def test_a_repeated_fourth_corner_makes_a_triangle(tmp_path):
    doc = _new_doc()
    doc.modelspace().add_3dface([(0, 0, 0), (1, 0, 0), (1, 1, 0), (1, 1, 0)])
    mesh = read_dxf(_save(doc, tmp_path / "tri.dxf"))
    assert mesh.points.shape == (3, 3)
    assert mesh.triangles.tolist() == [[0, 1, 2]]


@pytest.mark.parametrize("flags", [1, 5, 15])
def test_invisible_edge_flags_do_not_change_the_geometry(tmp_path, flags):
    corners = [(0, 0, 0), (2, 0, 0), (2, 1, 1), (0, 1, 1)]
    plain, hidden = _new_doc(), _new_doc()
    plain.modelspace().add_3dface(corners)
    hidden.modelspace().add_3dface(corners, dxfattribs={"invisible_edges": flags})
    a = read_dxf(_save(plain, tmp_path / "a.dxf"))
    b = read_dxf(_save(hidden, tmp_path / "b.dxf"))
    np.testing.assert_array_equal(a.points, b.points)
    np.testing.assert_array_equal(a.triangles, b.triangles)


def test_3dface_example_has_the_80_triangles_sources_md_counted():
    mesh = read_dxf(REAL / "3dface.dxf")
    assert len(mesh.faces) == 44
    assert mesh.triangles.shape == (80, 3)
    assert mesh.points.shape == (168, 3)  # 36 four-corner faces, 8 triangles


# --- MESH, POLYFACE, POLYMESH -----------------------------------------------


def test_a_mesh_entity_keeps_its_vertices_and_faces_of_any_length(tmp_path):
    mesh = read_dxf(_mesh_dxf(tmp_path / "m.dxf", PYRAMID_V, PYRAMID_F))
    np.testing.assert_array_equal(mesh.points, np.array(PYRAMID_V, dtype=float))
    assert list(mesh.faces) == PYRAMID_F
    assert mesh.triangles.tolist()[:3] == [[0, 3, 2], [0, 2, 1], [0, 1, 4]]
    assert mesh.triangles.shape == (6, 3)
    assert mesh.layers.tolist() == ["ore"] * 5


def test_a_pentagon_mesh_face_fans_from_its_first_corner(tmp_path):
    ring = [(np.cos(a), np.sin(a), 0.0) for a in np.linspace(0, 2 * np.pi, 6)[:-1]]
    mesh = read_dxf(_mesh_dxf(tmp_path / "p.dxf", ring, [(4, 3, 2, 1, 0)]))
    assert mesh.triangles.tolist() == [[4, 3, 2], [4, 2, 1], [4, 1, 0]]


def test_the_allplan_polyface_has_24_vertices_and_44_triangles():
    mesh = read_dxf(REAL / "104.dxf")
    assert mesh.points.shape == (24, 3)
    assert len(mesh.faces) == 32
    assert mesh.triangles.shape == (44, 3)
    assert set(mesh.entity_types.tolist()) == {"POLYFACE"}


def test_uncommon_reads_its_mesh_and_both_polyfaces_in_file_order():
    mesh = read_dxf(REAL / "uncommon.dxf")
    assert mesh.points.shape == (56 + 8 + 8, 3)
    assert mesh.entity_types.tolist() == ["MESH"] * 54 + ["POLYFACE"] * 3
    assert mesh.triangles.shape == (114, 3)


def test_a_polymesh_grid_gives_quads_between_its_rows(tmp_path):
    doc = _new_doc()
    pm = doc.modelspace().add_polymesh(size=(3, 4))
    for i in range(3):
        for j in range(4):
            pm.set_mesh_vertex((i, j), (j, i, i * j))
    mesh = read_dxf(_save(doc, tmp_path / "pm.dxf"))
    assert mesh.points.shape == (12, 3)
    assert len(mesh.faces) == 6
    assert mesh.faces[0] == (0, 1, 5, 4)
    assert mesh.triangles.shape == (12, 3)
    assert set(mesh.entity_types.tolist()) == {"POLYMESH"}


def test_a_polymesh_closed_in_n_wraps_around(tmp_path):
    doc = _new_doc()
    pm = doc.modelspace().add_polymesh(size=(2, 4), dxfattribs={"n_close": True})
    for i in range(2):
        for j in range(4):
            a = j * np.pi / 2
            pm.set_mesh_vertex((i, j), (np.cos(a), np.sin(a), i))
    pm.close(m_close=False, n_close=True)
    mesh = read_dxf(_save(doc, tmp_path / "tube.dxf"))
    assert len(mesh.faces) == 4
    assert mesh.faces[-1] == (3, 0, 4, 7)


# --- layers and inserts ----------------------------------------------------


def _two_layer_doc():
    doc = _new_doc()
    msp = doc.modelspace()
    msp.add_3dface([(0, 0, 0), (1, 0, 0), (0, 1, 0)], dxfattribs={"layer": "Ore"})
    msp.add_3dface([(0, 0, 5), (1, 0, 5), (0, 1, 5)], dxfattribs={"layer": "waste"})
    msp.add_line((0, 0), (1, 1), dxfattribs={"layer": "Ore"})
    return doc


def test_each_face_carries_its_layer(tmp_path):
    mesh = read_dxf(_save(_two_layer_doc(), tmp_path / "l.dxf"))
    assert mesh.layers.tolist() == ["Ore", "waste"]
    assert mesh.triangle_layers.tolist() == ["Ore", "waste"]


def test_layers_keyword_reads_only_those_layers_ignoring_case(tmp_path):
    mesh = read_dxf(_save(_two_layer_doc(), tmp_path / "l.dxf"), layers=["ORE"])
    assert mesh.layers.tolist() == ["Ore"]
    assert mesh.points[:, 2].tolist() == [0, 0, 0]


def test_asking_for_a_layer_without_mesh_entities_names_the_file(tmp_path):
    path = _save(_two_layer_doc(), tmp_path / "l.dxf")
    with pytest.raises(ValueError, match=r"l\.dxf: holds no mesh entity.*on layers"):
        read_dxf(path, layers="granite")


def test_inserts_are_expanded_into_their_blocks_faces(tmp_path):
    doc = _new_doc()
    block = doc.blocks.new("PANEL")
    block.add_3dface([(0, 0, 0), (1, 0, 0), (0, 1, 0)])
    doc.modelspace().add_blockref("PANEL", (10, 20, 30))
    path = _save(doc, tmp_path / "ins.dxf")
    mesh = read_dxf(path)
    np.testing.assert_allclose(mesh.points[0], [10, 20, 30])
    with pytest.raises(ValueError, match="holds no mesh entity"):
        read_dxf(path, inserts=False)


# --- the fan ---------------------------------------------------------------


@given(st.lists(st.integers(3, 8), min_size=1, max_size=25), st.integers(0, 2**32 - 1))
def test_the_adapter_fan_equals_geometry_fan_triangulation(sizes, seed):
    from geoml_math.geometry import fan_triangulation

    offsets = np.concatenate([[0], np.cumsum(sizes)])
    indices = np.random.default_rng(seed).permutation(int(offsets[-1]))
    faces = Faces(indices, offsets)
    expected = fan_triangulation([indices[a:b] for a, b in zip(offsets, offsets[1:])])
    np.testing.assert_array_equal(fan(faces)[0], expected)


def test_no_faces_fan_into_a_0_by_3_array():
    tri, face = fan(Faces([], [0]))
    assert tri.shape == (0, 3) and face.shape == (0,)


# --- writing and round trips -------------------------------------------------


@pytest.mark.parametrize("entity", ["mesh", "polyface"])
def test_a_mesh_or_polyface_round_trip_returns_its_own_vertices_in_order(
    tmp_path, entity
):
    src = read_dxf(_mesh_dxf(tmp_path / "m.dxf", PYRAMID_V, PYRAMID_F))
    out = write_dxf(tmp_path / "o.dxf", src.points, src.triangles, entity=entity)
    back = read_dxf(out)
    np.testing.assert_array_equal(back.points, src.points)
    np.testing.assert_array_equal(back.triangles, src.triangles)
    assert set(back.entity_types.tolist()) == {entity.upper()}


def test_the_allplan_polyface_round_trips_exactly(tmp_path):
    src = read_dxf(REAL / "104.dxf")
    back = read_dxf(
        write_dxf(tmp_path / "o.dxf", src.points, src.triangles, entity="polyface")
    )
    np.testing.assert_array_equal(back.points, src.points)
    np.testing.assert_array_equal(back.triangles, src.triangles)


def test_unused_vertices_survive_a_single_mesh_round_trip(tmp_path):
    pts = np.array([[0, 0, 0], [9, 9, 9], [1, 0, 0], [0, 1, 0]], dtype=float)
    back = read_dxf(write_dxf(tmp_path / "o.dxf", pts, [[0, 2, 3]], entity="mesh"))
    np.testing.assert_array_equal(back.points, pts)


def test_3dface_writing_gives_each_triangle_its_corners(tmp_path):
    pts, tri = box()
    back = read_dxf(write_dxf(tmp_path / "box.dxf", *read_only(pts, tri)))
    np.testing.assert_array_equal(back.points, pts[tri].reshape(-1, 3))
    assert back.triangles.shape == (12, 3)


def test_writing_keeps_each_triangles_layer_and_entity(tmp_path):
    pts, tri = box()
    layers = ["a"] * 6 + ["b"] * 6
    kinds = ["mesh"] * 6 + ["3dface"] * 6
    back = read_dxf(
        write_dxf(tmp_path / "o.dxf", pts, tri, entity=kinds, layers=layers)
    )
    assert back.triangle_layers.tolist() == layers
    assert back.triangle_entity_types.tolist() == [k.upper() for k in kinds]
    np.testing.assert_array_equal(back.points[back.triangles], pts[tri])


@given(
    st.integers(4, 30).flatmap(
        lambda n: st.tuples(
            st.lists(
                st.tuples(*[st.floats(-1e6, 1e6, allow_nan=False)] * 3),
                min_size=n,
                max_size=n,
            ),
            st.lists(st.tuples(*[st.integers(0, n - 1)] * 3), min_size=1, max_size=20),
        )
    )
)
def test_any_mesh_round_trips_through_a_mesh_entity(data):
    import tempfile
    from pathlib import Path

    pts, tri = np.array(data[0], dtype=float), np.array(data[1])
    with tempfile.TemporaryDirectory() as d:
        back = read_dxf(write_dxf(Path(d) / "h.dxf", pts, tri, entity="mesh"))
    np.testing.assert_array_equal(back.points, pts)
    np.testing.assert_array_equal(back.triangles, tri)


def test_writing_refuses_to_overwrite_the_file_it_read(tmp_path):
    src = _mesh_dxf(tmp_path / "m.dxf", PYRAMID_V, PYRAMID_F)
    before = src.read_bytes()
    mesh = read_dxf(src)
    with pytest.raises(ValueError, match="refusing to overwrite the input"):
        write_dxf(src, mesh.points, mesh.triangles, source=src)
    assert src.read_bytes() == before


def test_a_failed_write_leaves_the_old_file_and_no_temporary(tmp_path, monkeypatch):
    from geoml_math.adapters import _dxf

    out = tmp_path / "o.dxf"
    out.write_text("old")

    def broken(*args, **kwargs):
        raise OSError("disk full")

    monkeypatch.setattr(_dxf, "entities", broken)  # fails mid-write
    pts, tri = box()
    with pytest.raises(OSError, match="disk full"):
        write_dxf(out, pts, tri)
    assert out.read_text() == "old"
    assert [p.name for p in tmp_path.iterdir()] == ["o.dxf"]


def test_an_unknown_entity_type_lists_the_choices(tmp_path):
    pts, tri = box()
    with pytest.raises(ValueError, match="'3dface', 'mesh', 'polyface'"):
        write_dxf(tmp_path / "o.dxf", pts, tri, entity="solid")


def test_a_polyface_beyond_32767_vertices_is_refused(tmp_path):
    pts = np.zeros((32768, 3))
    with pytest.raises(ValueError, match="at most 32767"):
        write_dxf(tmp_path / "o.dxf", pts, [[0, 1, 32767]], entity="polyface")
    assert not list(tmp_path.iterdir())


# --- malformed files -------------------------------------------------------


def _truncate(path, fraction=0.6):
    data = path.read_bytes()
    path.write_bytes(data[: int(len(data) * fraction)])
    return path


def _replace_once(path, old, new):
    text = path.read_text()
    assert old in text
    path.write_text(text.replace(old, new, 1))
    return path


def _nan_3dface(tmp_path):
    doc = _new_doc()
    doc.modelspace().add_3dface([(0, 0, 0), (1, 0, 0), (0, 1, 0)])
    path = _save(doc, tmp_path / "nan.dxf")
    text = path.read_text().splitlines()
    i = text.index("3DFACE")
    j = next(k for k in range(i, len(text)) if text[k].strip() == "20")
    text[j + 1] = "nan"
    path.write_text("\n".join(text) + "\n")
    return path


def _missing_vertex(tmp_path):
    path = _mesh_dxf(tmp_path / "miss.dxf", PYRAMID_V, [(0, 1, 4), (1, 2, 4)])
    text = path.read_text().splitlines()
    i = next(k for k in range(len(text)) if text[k].strip() == "93")
    text[i + 7] = "7"  # 93, count, 90, size, 90, first, 90, second
    path.write_text("\n".join(text) + "\n")
    return path


def _negative_mesh_index(tmp_path, value="-5"):
    """A MESH whose second face's second index is ``value`` (ezdxf: overflow)."""
    path = _mesh_dxf(tmp_path / "neg.dxf", PYRAMID_V, [(0, 1, 4), (1, 2, 4)])
    text = path.read_text().splitlines()
    i = next(k for k in range(len(text)) if text[k].strip() == "93")
    # 93, count, then per face 90 size and three 90 index pairs (8 lines)
    assert text[i + 15].strip() == "2"
    text[i + 15] = value
    path.write_text("\n".join(text) + "\n")
    return path


def _claims_more(tmp_path):
    path = _mesh_dxf(tmp_path / "claims.dxf", PYRAMID_V, PYRAMID_F)
    text = path.read_text().splitlines()
    i = next(
        k
        for k in range(len(text) - 1)
        if text[k].strip() == "92" and text[k + 1] == "5"
    )
    text[i + 1] = "8"
    path.write_text("\n".join(text) + "\n")
    return path


def _write(path, data):
    if isinstance(data, bytes):
        path.write_bytes(data)
    else:
        path.write_text(data)
    return path


MALFORMED = {
    "empty": (lambda d: _write(d / "e.dxf", b""), "empty"),
    "blank": (lambda d: _write(d / "b.dxf", "\n \n"), "empty"),
    "binary": (lambda d: _write(d / "x.dxf", bytes(range(256)) * 8), "binary data"),
    "text": (
        lambda d: _write(d / "t.dxf", "hello, this is not a drawing\n"),
        "not a DXF file",
    ),
    "truncated": (
        lambda d: _truncate(_save(_two_layer_doc(), d / "cut.dxf")),
        "truncated",
    ),
    "no mesh": (
        lambda d: _save(_line_only(), d / "lines.dxf"),
        "holds no mesh entity.*LINE",
    ),
    "nan corner": (_nan_3dface, "3DFACE #.*not finite"),
    "missing vertex": (_missing_vertex, "face 0 indexes vertex 7 but .* holds 5"),
    "claims more": (_claims_more, "claims 8 vertices but holds 5"),
    "negative mesh index": (
        _negative_mesh_index,
        r"MESH #\w+ on layer 'ore': face 1 indexes vertex -5 but .* holds 5",
    ),
}


def _line_only():
    doc = _new_doc()
    doc.modelspace().add_line((0, 0), (1, 1))
    return doc


@pytest.mark.parametrize("case", sorted(MALFORMED))
def test_a_malformed_file_gets_a_clear_error_naming_it(tmp_path, case):
    make, message = MALFORMED[case]
    path = make(tmp_path)
    with pytest.raises(ValueError, match=message) as info:
        read_dxf(path)
    assert path.name in str(info.value)


def test_a_missing_file_is_file_not_found(tmp_path):
    with pytest.raises(FileNotFoundError, match="nowhere.dxf"):
        read_dxf(tmp_path / "nowhere.dxf")


def test_a_binary_dxf_is_read(tmp_path):
    doc = _new_doc()
    doc.modelspace().add_3dface([(0, 0, 0), (1, 0, 0), (0, 1, 0)])
    path = tmp_path / "bin.dxf"
    doc.saveas(path, fmt="bin")
    assert read_dxf(path).triangles.tolist() == [[0, 1, 2]]


def test_progress_is_reported_while_reading():
    calls = []
    read_dxf(REAL / "Fault.dxf", progress=lambda *a: calls.append(a))
    assert calls[-1] == ("entities", calls[-1][2], calls[-1][2])


def test_faces_behave_as_a_sequence_of_tuples():
    faces = Faces([0, 1, 2, 3, 4, 5, 6], [0, 4, 7])
    assert list(faces) == [(0, 1, 2, 3), (4, 5, 6)]
    assert faces[1:] == [(4, 5, 6)]
    assert faces.sizes.tolist() == [4, 3]
    with pytest.raises(IndexError, match="face 2 out of range"):
        faces[2]


def test_a_section_without_endsec_is_read_by_the_recovering_loader(tmp_path):
    data = (REAL / "Fault.dxf").read_bytes().replace(b"ENDSEC", b"", 1)
    path = tmp_path / "noendsec.dxf"
    path.write_bytes(data)
    assert read_dxf(path).triangles.shape == (73, 3)


def test_an_insert_ezdxf_cannot_expand_is_a_clear_error(tmp_path, monkeypatch):
    import ezdxf.entities

    # PANEL holds an INSERT, so both paths ask ezdxf to expand it (the fast
    # path does not ask of a block of mesh entities alone, which has nothing
    # to re-express)
    doc = _new_doc()
    doc.blocks.new("LEAF").add_3dface([(0, 0, 1), (1, 0, 1), (0, 1, 1)])
    block = doc.blocks.new("PANEL")
    block.add_3dface([(0, 0, 0), (1, 0, 0), (0, 1, 0)])
    block.add_blockref("LEAF", (0, 0, 0))
    doc.modelspace().add_blockref("PANEL", (10, 20, 30))
    path = _save(doc, tmp_path / "ins.dxf")

    def refuse(self):
        raise ezdxf.DXFTypeError("non-uniform scaling")

    monkeypatch.setattr(ezdxf.entities.Insert, "virtual_entities", refuse)
    with pytest.raises(ValueError, match=r"ins\.dxf: INSERT #.* block 'PANEL'"):
        read_dxf(path)


def _edit_104(tmp_path, name, nth, value):
    """104.dxf with the ``nth`` non-zero group-71 value set to ``value``."""
    lines = (REAL / "104.dxf").read_text(errors="surrogateescape").splitlines()
    hits = [k for k in range(1, len(lines)) if lines[k - 1] == " 71" and int(lines[k])]
    lines[hits[nth]] = f"    {value}"
    path = tmp_path / name
    path.write_text("\n".join(lines) + "\n", errors="surrogateescape")
    return path


def test_a_polyface_face_indexing_a_missing_vertex_is_a_clear_error(tmp_path):
    path = _edit_104(tmp_path, "bad104.dxf", 1, 99)  # a face record's corner
    with pytest.raises(ValueError, match=r"bad104\.dxf: POLYFACE .* vertex 98 .* 24"):
        read_dxf(path)


def test_a_polyface_claiming_more_vertices_than_it_holds_is_a_clear_error(tmp_path):
    path = _edit_104(tmp_path, "claims104.dxf", 0, 99)  # the POLYLINE's count
    with pytest.raises(ValueError, match="claims 99 vertices but holds 24"):
        read_dxf(path)


@pytest.mark.parametrize("value", ["-5", "-1", str(2**64)])
def test_a_mesh_face_index_ezdxf_overflows_on_is_a_clear_error(tmp_path, value):
    # ezdxf stores MESH face indices unsigned and raises OverflowError while
    # loading; read_dxf names the file and the entity instead.
    path = _negative_mesh_index(tmp_path, value)
    with pytest.raises(ValueError, match=r"neg\.dxf: MESH #\w+ on layer 'ore'") as info:
        read_dxf(path)
    assert f"face 1 indexes vertex {value} " in str(info.value)


# --- the text writer ----------------------------------------------------------

WRITE_VERSIONS = ["R12", "R2000", "R2013", "R2018"]


def _mine_mesh(seed=0, n=40):
    rng = np.random.default_rng(seed)
    pts = np.array([5.9e5, 6.6e6, 100.0]) + rng.uniform(-50, 50, (n, 3))
    pts[0] = [-0.0, 1e-300, 1 / 3]
    tri = np.array([rng.choice(n, 3, replace=False) for _ in range(60)])
    return pts, tri


@pytest.mark.parametrize("version", WRITE_VERSIONS)
@pytest.mark.parametrize("entity", ["3dface", "mesh", "polyface"])
def test_ezdxf_reads_back_every_coordinate_of_what_is_written(
    tmp_path, entity, version
):
    import ezdxf

    pts, tri = _mine_mesh()
    out = tmp_path / "w.dxf"
    if entity == "mesh" and version == "R12":
        with pytest.raises(ValueError, match="dxfversion 'R12' has no MESH"):
            write_dxf(out, pts, tri, entity=entity, dxfversion=version)
        assert not list(tmp_path.iterdir())
        return
    write_dxf(out, pts, tri, entity=entity, layers="pit 1", dxfversion=version)
    doc = ezdxf.readfile(out)  # the plain loader: no recovery needed
    assert doc.dxfversion == {"R12": "AC1009", "R2000": "AC1015"}.get(
        version, doc.dxfversion
    )
    assert not doc.audit().has_errors
    msp = doc.modelspace()
    if entity == "3dface":
        got = np.array([[f.dxf.get(f"vtx{i}") for i in range(3)] for f in msp])
        np.testing.assert_array_equal(got, pts[tri])
    elif entity == "mesh":
        (mesh,) = msp
        np.testing.assert_array_equal(np.array(mesh.vertices), pts)
        assert [list(f) for f in mesh.faces] == tri.tolist()
    else:
        (poly,) = msp
        verts, faces = poly.indexed_faces()
        np.testing.assert_array_equal([v.dxf.location for v in verts], pts)
        assert [list(f.indices) for f in faces] == tri.tolist()
    back = read_dxf(out)
    want = pts[tri].reshape(-1, 3) if entity == "3dface" else pts
    np.testing.assert_array_equal(back.points, want)
    assert np.array_equal(np.signbit(back.points), np.signbit(want))  # -0.0
    assert set(back.layers.tolist()) == {"pit 1"}


def test_handles_are_unique_and_below_the_seed(tmp_path):
    import ezdxf

    pts, tri = _mine_mesh(1)
    out = tmp_path / "h.dxf"
    kinds = np.array(["3dface", "mesh", "polyface"] * 20)
    write_dxf(out, pts, tri, entity=kinds, layers=np.array(["a", "b"] * 30))
    doc = ezdxf.readfile(out)
    handles = [int(h, 16) for h in doc.entitydb.keys()]
    assert len(handles) == len(set(handles))
    assert max(handles) < int(doc.header["$HANDSEED"], 16)
    mesh = read_dxf(out)
    assert sorted(set(mesh.entity_types.tolist())) == ["3DFACE", "MESH", "POLYFACE"]
    assert mesh.triangles.shape == (60, 3)


@pytest.mark.parametrize("bad", ["R13", "", None, 2013, "AC9999", "r20l3"])
def test_an_unknown_dxf_version_is_a_value_error_naming_it(tmp_path, bad):
    pts, tri = _mine_mesh()
    with pytest.raises(ValueError, match=r"dxfversion must be one of .*got"):
        write_dxf(tmp_path / "v.dxf", pts, tri, dxfversion=bad)
    assert not list(tmp_path.iterdir())


def test_acadver_codes_and_lower_case_names_are_taken(tmp_path):
    import ezdxf

    pts, tri = _mine_mesh()
    write_dxf(tmp_path / "a.dxf", pts, tri, dxfversion="AC1009")
    write_dxf(tmp_path / "b.dxf", pts, tri, dxfversion="r2018")
    assert ezdxf.readfile(tmp_path / "a.dxf").dxfversion == "AC1009"
    assert ezdxf.readfile(tmp_path / "b.dxf").dxfversion == "AC1032"


@pytest.mark.parametrize(
    "name", ["ore\n  0\nLINE", "a\rb", "tab\there", "bell\x07", "a<b", "", 5]
)
def test_a_layer_name_that_would_break_the_file_is_a_value_error(tmp_path, name):
    pts, tri = _mine_mesh()
    with pytest.raises(ValueError, match="layers"):
        write_dxf(tmp_path / "l.dxf", pts, tri, layers=name)
    assert not list(tmp_path.iterdir())


def test_a_non_ascii_layer_name_round_trips(tmp_path):
    pts, tri = _mine_mesh()
    for version in ("R12", "R2018"):
        out = tmp_path / f"{version}.dxf"
        write_dxf(out, pts, tri, layers="malm ö", dxfversion=version)
        assert set(read_dxf(out).layers.tolist()) == {"malm ö"}


def test_a_percent_sign_in_a_layer_name_is_written_as_is(tmp_path):
    pts, tri = _mine_mesh()
    write_dxf(tmp_path / "p.dxf", pts, tri, layers="50% ore %s", entity="polyface")
    assert set(read_dxf(tmp_path / "p.dxf").layers.tolist()) == {"50% ore %s"}


def _wkb_polygons(g: bytes) -> list:
    """The rings of a WKB Polygon Z or PolyhedralSurface/TIN Z, as (k, 3)."""
    import struct

    order = "<" if g[0] == 1 else ">"
    kind = (struct.unpack(order + "I", g[1:5])[0] & 0x0FFFFFFF) % 1000
    at, out = 5, []
    parts = 1
    if kind in (15, 16):
        parts = struct.unpack(order + "I", g[at : at + 4])[0]
        at += 4
    for _ in range(parts):
        if kind in (15, 16):
            at += 5
        at += 4  # one ring
        k = struct.unpack(order + "I", g[at : at + 4])[0]
        at += 4
        out.append(np.frombuffer(g[at : at + 24 * k], dtype=order + "f8").reshape(k, 3))
        at += 24 * k
    return out


@pytest.mark.parametrize("version", ["R12", "R2018"])
@pytest.mark.parametrize("entity", ["3dface", "polyface"])
def test_gdal_reads_back_every_coordinate_of_what_is_written(tmp_path, entity, version):
    """GDAL's DXF driver (through pyogrio) as the second reader; it has no
    MESH.  Skipped where pyogrio is not installed."""
    raw = pytest.importorskip("pyogrio.raw")
    pts, tri = _mine_mesh(2)
    out = tmp_path / "g.dxf"
    write_dxf(out, pts, tri, entity=entity, dxfversion=version)
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # GDAL: "non closed ring"
        geometry = raw.read(out)[2]
    rings = [r for g in geometry for r in _wkb_polygons(g)]
    np.testing.assert_array_equal(np.array([r[:3] for r in rings]), pts[tri])


# --- INSERTs: recursion, depth, fan-out, MINSERT -----------------------------


def _tri_block(doc, name, inserts=()):
    block = doc.blocks.new(name)
    block.add_3dface([(0, 0, 0), (1, 0, 0), (0, 1, 0)])
    for other in inserts:
        block.add_blockref(other, (1, 1))
    return block


def test_a_block_inserting_itself_is_an_error_not_a_hang(tmp_path):
    for cycle in (["A"], ["A", "B"], ["A", "B", "C"]):
        doc = _new_doc()
        for name in cycle:
            _tri_block(doc, name)
        for i, name in enumerate(cycle):  # each inserts the next, the last the first
            doc.blocks.get(name).add_blockref(cycle[(i + 1) % len(cycle)], (0, 0))
        doc.modelspace().add_blockref("A", (0, 0))
        path = _save(doc, tmp_path / "self.dxf")
        with pytest.raises(ValueError, match=r"self\.dxf: INSERT .*inserts the block"):
            read_dxf(path)
        with pytest.raises(ValueError, match="holds no mesh entity"):
            read_dxf(path, inserts=False)


@pytest.mark.parametrize("deep", [17, 20, 31])
def test_a_deep_chain_of_inserts_is_read_whole(tmp_path, deep):
    doc = _new_doc()
    names = [f"B{i}" for i in range(deep)]
    for i in reversed(range(deep)):
        _tri_block(doc, names[i], names[i + 1 : i + 2])
    doc.modelspace().add_blockref("B0", (0, 0))
    doc.modelspace().add_3dface([(5, 5, 5), (6, 5, 5), (5, 6, 5)])
    mesh = read_dxf(_save(doc, tmp_path / "deep.dxf"))
    assert mesh.triangles.shape == (deep + 1, 3)


def test_a_chain_past_the_depth_limit_is_an_error_naming_it(tmp_path):
    doc = _new_doc()
    names = [f"B{i}" for i in range(40)]
    for i in reversed(range(40)):
        _tri_block(doc, names[i], names[i + 1 : i + 2])
    doc.modelspace().add_blockref("B0", (0, 0))
    path = _save(doc, tmp_path / "deeper.dxf")
    with pytest.raises(ValueError, match=r"nest 33 deep .* limit of 32.*max_insert"):
        read_dxf(path)
    assert read_dxf(path, max_insert_depth=40).triangles.shape == (40, 3)


def test_a_wide_fan_out_of_inserts_is_bounded(tmp_path):
    doc = _new_doc()
    _tri_block(doc, "L3")
    for level in (2, 1, 0):  # 10 x 10 x 10 copies of L3's face, and theirs
        _tri_block(doc, f"L{level}", [f"L{level + 1}"] * 10)
    doc.modelspace().add_blockref("L0", (0, 0))
    path = _save(doc, tmp_path / "fan.dxf")
    with pytest.raises(ValueError, match=r"more than 500 faces .*max_inserted"):
        read_dxf(path, max_inserted=500)
    assert read_dxf(path).triangles.shape == (1 + 10 + 100 + 1000, 3)


def test_a_minsert_brings_in_every_row_and_column(tmp_path):
    doc = _new_doc()
    _tri_block(doc, "T")
    doc.modelspace().add_blockref("T", (0, 0)).grid(size=(3, 3), spacing=(10, 10))
    mesh = read_dxf(_save(doc, tmp_path / "minsert.dxf"))
    assert mesh.triangles.shape == (9, 3)
    corners = mesh.points[mesh.triangles[:, 0]]
    assert sorted(map(tuple, corners[:, :2].tolist())) == [
        (float(x), float(y)) for x in (0, 10, 20) for y in (0, 10, 20)
    ]


@pytest.mark.parametrize("bad", [-1, 1.5, "3", True])
def test_insert_limits_must_be_counts(tmp_path, bad):
    with pytest.raises((TypeError, ValueError), match="max_insert_depth"):
        read_dxf(REAL / "Fault.dxf", max_insert_depth=bad)


def test_a_truncated_binary_dxf_is_a_value_error_naming_it(tmp_path):
    doc = _new_doc()
    doc.modelspace().add_3dface([(0, 0, 0), (1, 0, 0), (0, 1, 0)])
    doc.saveas(tmp_path / "b.dxf", fmt="bin")
    data = (tmp_path / "b.dxf").read_bytes()
    for cut in range(30, len(data), max(1, len(data) // 60)):
        (tmp_path / "cut.dxf").write_bytes(data[:cut])
        with pytest.raises(ValueError, match=r"cut\.dxf"):
            read_dxf(tmp_path / "cut.dxf")


# --- numbers as text, with NumPy ---------------------------------------------


def _text_of(values):
    from geoml_math.adapters._dxf_write import float_column, records

    return records(len(values), [float_column(values), b"\n"]).decode().split("\n")[:-1]


def test_every_float_written_reads_back_as_itself():
    rng = np.random.default_rng(11)
    values = np.concatenate(
        [
            rng.uniform(-1e7, 1e7, 20000),
            rng.uniform(-1, 1, 20000) * 10.0 ** rng.integers(-30, 30, 20000),
            np.round(rng.uniform(-1e6, 1e6, 5000), 3),
            [0.0, -0.0, 1e-300, 5e-324, 1 / 3, 0.1, -5.0, 1e14, 2.0**53, 1e300],
            [9.999999999999999e13, 1e-4, 9.99e-5, 6600000.0, 0.5, -1e-8],
        ]
    )
    texts = _text_of(values)
    back = np.array([float(t) for t in texts])
    assert np.array_equal(back, values)
    assert np.array_equal(np.signbit(back), np.signbit(values))
    short = dict(zip(values[-15:].tolist(), texts[-15:]))
    assert (
        short[0.1] == "0.1"
        and short[-5.0] == "-5.0"
        and short[6600000.0] == ("6600000.0")
    )
    assert short[-1e-8] == repr(-1e-8)  # outside 1e-4..1e14: repr


@given(st.lists(st.floats(allow_nan=False, allow_infinity=False), min_size=1))
def test_floats_written_read_back_exactly_hypothesis(values):
    values = np.array(values, dtype=float)
    back = np.array([float(t) for t in _text_of(values)])
    assert np.array_equal(back, values)
    assert np.array_equal(np.signbit(back), np.signbit(values))


def test_integers_and_handles_as_text():
    from geoml_math.adapters._dxf_write import int_column, records

    v = np.array([0, 9, 10, 255, 12345678, 10**17 + 5])
    assert records(6, [int_column(v), b"\n"]) == b"0\n9\n10\n255\n12345678\n%d\n" % (
        10**17 + 5
    )
    want = "".join(f"{i:X}\n" for i in v.tolist()).encode()
    assert records(6, [int_column(v, 16), b"\n"]) == want
