"""geoml_math._loading: a surface read from any file, split into layers.

The reader the commands and :func:`geoml_math.validate.validate_file` share:
what read_dxf and read_mesh give, the entity counts, the INSERT bounds handed
through, and the layers split as the one-layer-at-a-time definition does.
"""

from __future__ import annotations

import numpy as np
import pytest
from geoml_math.adapters import read_dxf, write_dxf
from geoml_math.adapters._files import read_mesh

from geoml_math._loading import Loaded, layer_meshes, layer_names, load_surface
from tests.conftest import FIXTURES

DXF = sorted(FIXTURES.glob("*/*.dxf"))


def _meshes_by_definition(loaded):
    """The layers as the CLI first split them: one mask per layer."""
    names, first = np.unique(loaded.layers, return_index=True)
    for name in names[np.argsort(first)]:
        tri = loaded.triangles[loaded.layers == name]
        used, local = np.unique(tri, return_inverse=True)
        yield str(name), loaded.points[used], local.reshape(-1, 3)


@pytest.mark.parametrize("path", DXF, ids=lambda p: p.name)
def test_a_dxf_file_is_read_dxf_with_its_counts(path):
    loaded = load_surface(path)
    mesh = read_dxf(path)
    assert loaded.format == "dxf" and loaded.path == path
    np.testing.assert_array_equal(loaded.points, mesh.points)
    np.testing.assert_array_equal(loaded.triangles, mesh.triangles)
    np.testing.assert_array_equal(loaded.layers, mesh.triangle_layers)
    np.testing.assert_array_equal(loaded.entities, mesh.triangle_entity_types)
    assert loaded.dxf_version == mesh.dxf_version
    faces = sum(c["faces"] for c in loaded.entity_counts.values())
    assert faces == len(mesh.entity_types)
    assert list(loaded.entity_counts) == list(dict.fromkeys(mesh.entity_types))


@pytest.mark.parametrize("path", DXF, ids=lambda p: p.name)
def test_layers_split_as_one_mask_per_layer(path):
    loaded = load_surface(path)
    mine = list(layer_meshes(loaded))
    expected = list(_meshes_by_definition(loaded))
    assert [n for n, _, _ in mine] == [n for n, _, _ in expected]
    for (_, p, t), (_, q, s) in zip(mine, expected):
        np.testing.assert_array_equal(p, q)
        np.testing.assert_array_equal(t, s)


def test_layer_names_are_in_order_of_first_triangle():
    names, of = layer_names(np.array(["z", "a", "z", "m", "a"]))
    assert names.tolist() == ["z", "a", "m"]
    assert of.tolist() == [0, 1, 0, 2, 1]


def test_the_entity_counts_count_entities_and_faces(tmp_path):
    out = tmp_path / "two.dxf"
    pts = [[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0]]
    write_dxf(out, pts, [[0, 1, 2], [1, 3, 2]], entity="3dface")
    loaded = load_surface(out)
    assert loaded.entity_counts == {"3DFACE": {"entities": 2, "faces": 2}}


def test_other_formats_have_no_layers(tmp_path):
    path = FIXTURES / "real" / "not_convex.obj"
    loaded = load_surface(path)
    points, triangles = read_mesh(path)
    np.testing.assert_array_equal(loaded.points, points)
    np.testing.assert_array_equal(loaded.triangles, triangles)
    assert loaded.format == "obj"
    assert (loaded.layers, loaded.entities, loaded.entity_counts) == (None,) * 3
    assert loaded.dxf_version is None
    with pytest.raises(ValueError, match="DXF files only"):
        load_surface(path, layers=["0"])


def _nested_inserts(path, depth):
    """A triangle in a block INSERTed through ``depth`` nested blocks."""
    import ezdxf

    doc = ezdxf.new("R2000")
    inner = doc.blocks.new("B0")
    inner.add_3dface([(0, 0, 0), (1, 0, 0), (0, 1, 0)])
    for k in range(1, depth):
        doc.blocks.new(f"B{k}").add_blockref(f"B{k - 1}", (0, 0, 0))
    doc.modelspace().add_blockref(f"B{depth - 1}", (0, 0, 0))
    doc.saveas(path)


def test_the_insert_bounds_reach_the_reader(tmp_path):
    path = tmp_path / "deep.dxf"
    _nested_inserts(path, 5)
    assert load_surface(path).triangles.shape == (1, 3)
    with pytest.raises(ValueError, match="INSERT"):
        load_surface(path, max_insert_depth=2)
    with pytest.raises(ValueError, match="INSERT"):
        load_surface(path, max_inserted=0)


def test_loaded_holds_what_it_is_given():
    pts, tri = np.zeros((3, 3)), np.array([[0, 1, 2]])
    m = Loaded("a.stl", "stl", pts, tri, None, None, None)
    assert m.points is pts and m.triangles is tri and m.dxf_version is None
