"""The surface measures on real files (fixtures/real, numbers in SOURCES.md).

STL/OBJ/PLY files are read with ``trimesh.load(path, process=False,
force='mesh')``, which keeps STL's unwelded corners: our measures weld for
themselves. DXF files are read here in a few lines (3DFACE entities, and the
3DFACEs of POLYLINE polyface meshes); the full DXF adapter lives elsewhere.

Where our numbers differ from SOURCES.md's trimesh measure, it is for a reason
of definition, noted on the row:

* ``reversed``: trimesh's ``is_winding_consistent`` only looks at manifold
  edges (two faces); we count every directed edge walked twice the same way,
  so an edge shared by three or four faces (non-manifold) and a duplicated
  face count too.
* ``components``: ours connect through shared vertices (the spec's rule), so
  they are SOURCES' "vertex-connected components", not its "bodies" (faces
  joined through manifold edges).
* ``volume``: one signed sum over the whole file: the sum of SOURCES' per-body
  volumes where every body is closed.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest

from geoml_math.geometry import (
    area,
    components,
    edge_defects,
    sheet_elevation,
    sheet_interpolator,
    signed_volume,
    single_valued,
)

REAL = Path(__file__).resolve().parents[1] / "fixtures" / "real"


def _read_dxf(path):
    """Triangle soup of a DXF's 3DFACEs (quads split 0-1-2 / 0-2-3)."""
    ezdxf = pytest.importorskip("ezdxf")
    corners = []

    def take(face):
        v = [tuple(face.dxf.get(f"vtx{i}")) for i in range(4)]
        corners.append(v[:3])
        if v[3] != v[2]:
            corners.append([v[0], v[2], v[3]])

    for entity in ezdxf.readfile(path).modelspace():
        if entity.dxftype() == "3DFACE":
            take(entity)
        elif entity.dxftype() == "POLYLINE" and entity.is_poly_face_mesh:
            for face in entity.virtual_entities():
                take(face)
    points = np.array(corners, dtype=float).reshape(-1, 3)
    return points, np.arange(len(points), dtype=np.int64).reshape(-1, 3)


def _read(name):
    path = REAL / name
    if path.suffix.lower() == ".dxf":
        return _read_dxf(path)
    trimesh = pytest.importorskip("trimesh")
    m = trimesh.load(path, process=False, force="mesh")
    return np.asarray(m.vertices, dtype=float), np.asarray(m.faces, dtype=np.int64)


# name: (triangles, open, reversed, components, volume or None, why they differ)
EXPECTED = {
    "shafts_small.dxf": (343, 0, 63, 1, None, "43 non-manifold edges, 10 dup faces"),
    "Fault.dxf": (73, 27, 0, 1, None, ""),
    "F2.dxf": (168, 40, 0, 1, None, ""),
    "104.dxf": (44, 0, 0, 1, -3.0, ""),
    "3dface.dxf": (80, 130, 22, 44, None, "30 degenerate faces, 14 non-manifold"),
    "gebco7510_49cl.stl": (3108, 0, 0, 2, -16489452575.012, ""),
    "gebco7510_55cl.stl": (4998, 50, 0, 1, None, ""),
    "wallhole.obj": (66, 0, 2, 1, 1066.667, "1 non-manifold edge; bodies 2"),
    "joined_tetrahedra.obj": (8, 0, 6, 1, None, "3 edges shared by 4 faces"),
    "multibody.stl": (32, 0, 12, 2, None, "trimesh: winding inconsistent too"),
    "shared.STL": (24, 0, 2, 1, 2.0, "cubes share an edge (4 faces); bodies 2"),
    "not_convex.obj": (96, 0, 24, 1, None, "12 non-manifold edges; bodies 10"),
    "7_8ths_cube.stl": (24, 0, 0, 1, 55999.996, ""),
    "soup.stl": (100, 300, 0, 100, None, ""),
    "busted.STL": (3878, 0, 0, 1, 526.449, ""),
    "teapot.stl": (894, 64, 0, 3, None, ""),
    "featuretype.ply": (3476, 0, 0, 1, 11.628, ""),
}


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_real_file_edge_counts(name):
    n_tri, n_open, n_rev, _, _, _ = EXPECTED[name]
    p, t = _read(name)
    assert len(t) == n_tri
    assert edge_defects(p, t) == (n_open, n_rev)


@pytest.mark.parametrize("name", sorted(EXPECTED))
def test_real_file_components(name):
    count, labels = components(*_read(name))
    assert count == EXPECTED[name][3]
    assert sorted(set(labels.tolist())) == list(range(count))


@pytest.mark.parametrize("name", sorted(n for n, e in EXPECTED.items() if e[4]))
def test_real_file_volume_and_its_sign(name):
    volume = EXPECTED[name][4]
    assert signed_volume(*_read(name)) == pytest.approx(volume, abs=5e-4)


@pytest.mark.parametrize("name", sorted(n for n in EXPECTED if not n.endswith(".dxf")))
def test_our_open_edges_are_trimeshs_boundary_edges(name):
    trimesh = pytest.importorskip("trimesh")
    p, t = _read(name)
    m = trimesh.Trimesh(p, t, process=False)
    m.merge_vertices()
    boundary = int((np.bincount(m.edges_unique_inverse) == 1).sum())
    assert edge_defects(p, t)[0] == boundary
    assert area(p, t) == pytest.approx(m.area, rel=1e-12)


@pytest.mark.parametrize(
    "name",
    ["7_8ths_cube.stl", "busted.STL", "featuretype.ply", "gebco7510_49cl.stl"],
)
def test_watertight_files_agree_with_trimesh(name):
    trimesh = pytest.importorskip("trimesh")
    p, t = _read(name)
    m = trimesh.Trimesh(p, t, process=False)
    m.merge_vertices()
    assert m.is_watertight and m.is_winding_consistent
    assert edge_defects(p, t) == (0, 0)
    assert signed_volume(p, t) == pytest.approx(m.volume, rel=1e-9)


def test_a_closed_body_that_trimesh_calls_not_watertight():
    """shared.STL: no open edge (closed) but a non-manifold edge, which is
    what trimesh's watertightness refuses and our reversed count reports."""
    trimesh = pytest.importorskip("trimesh")
    p, t = _read("shared.STL")
    m = trimesh.Trimesh(p, t, process=False)
    m.merge_vertices()
    assert not m.is_watertight
    assert edge_defects(p, t) == (0, 2)


def test_counts_agree_with_libigl_on_a_real_open_surface():
    igl = pytest.importorskip("igl")
    trimesh = pytest.importorskip("trimesh")
    p, t = _read("teapot.stl")
    m = trimesh.Trimesh(p, t, process=False)
    m.merge_vertices()
    faces = np.asarray(m.faces, dtype=np.int64)
    assert len(igl.boundary_facets(faces)[0]) == edge_defects(p, t)[0] == 64
    assert len(np.unique(igl.vertex_components(faces))) == components(p, t)[0]


@pytest.mark.parametrize(
    ("name", "expected"),
    [("Fault.dxf", True), ("F2.dxf", True), ("gebco7510_49cl.stl", False)],
)
def test_real_sheets_are_single_valued_and_bodies_are_not(name, expected):
    assert single_valued(*_read(name)) is expected


def test_a_real_fault_surface_is_its_own_elevation_at_its_vertices():
    p, t = _read("Fault.dxf")  # X ~5.5e5, Y ~7.8e6
    f = sheet_interpolator(p, t)
    np.testing.assert_allclose(sheet_elevation(f, p), p[:, 2], atol=1e-6)
    assert np.isnan(sheet_elevation(f, [[0.0, 0.0]])).all()
