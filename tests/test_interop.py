"""One surface, five ways to pass it: the same answer from each (issue 19).

Every public function whose first parameters are ``points, triangles`` also
takes one whole mesh as ``points`` with ``triangles`` left out: a
``trimesh.Trimesh``, a ``pyvista.PolyData``, the ``DxfMesh`` ``read_dxf``
returns, or a ``(points, triangles)`` tuple.  The functions are discovered
(the ``__all__`` of each public module, plus the converted private-module
functions named below), so a new one joins these tests without an edit.

Float32 coordinates far from the origin for their extent (a mine grid at
6.6e6 m, where float32 steps are half a metre) warn, with a GeomlWarning that
says how far off they may be and names the caller's line; the same body
centred does not, and float64 never does.
"""

from __future__ import annotations

import dataclasses
import importlib
import inspect
import math
import re
import warnings
from pathlib import Path

import numpy as np
import pytest
from geoml_math.adapters import read_dxf, read_mesh, write_dxf, write_mesh

from geoml_math import GeomlWarning
from geoml_math.geometry import sheet_elevation

trimesh = pytest.importorskip("trimesh")

FIXTURES = Path(__file__).resolve().parents[1] / "fixtures"
#: A closed square pyramid at mine-grid coordinates (6 vertices, 6 faces).
BODY = FIXTURES / "constructed" / "pyramid_mesh.dxf"
#: A single-valued 3DFACE sheet, for the functions that need a sheet.
SHEET = FIXTURES / "real" / "3dface.dxf"

#: Public modules whose ``__all__`` is searched.  (``rbf`` takes no meshes.)
PUBLIC_MODULES = [
    "geoml_math.geometry",
    "geoml_math.validate",
    "geoml_math.plot",
    "geoml_math.testing",
    "geoml_math.adapters",
]
#: Converted functions outside a public ``__all__`` (private modules'
#: public names, used by the documented API).
ALSO = [
    ("geoml_math.geometry._slivers", "sliver_faces"),
    ("geoml_math.geometry._slivers", "drop_slivers"),
    ("geoml_math.geometry._orient", "orientation"),
    ("geoml_math.geometry._orient", "orient_consistently"),
    ("geoml_math.validate", "layer_reports"),
]
#: Drawn, so slow: their own test (tests/conftest.py's SLOW_TESTS).
PICTURES = {"plot_defects"}

#: Functions another helper converts in this round; strict, so each leaves
#: this list once it takes a mesh.
NOT_YET: dict[str, str] = {}


def _discover() -> dict[str, object]:
    found = {}
    for modname in PUBLIC_MODULES:
        mod = importlib.import_module(modname)
        for name in mod.__all__:
            fn = getattr(mod, name)
            if inspect.isfunction(fn) and _takes_points_triangles(fn):
                found[name] = fn
    for modname, name in ALSO:
        fn = getattr(importlib.import_module(modname), name, None)
        if fn is not None:
            found[name] = fn
    return found


def _takes_points_triangles(fn) -> bool:
    names = list(inspect.signature(fn).parameters)[:2]
    return names == ["points", "triangles"]


FUNCTIONS = _discover()


def _fixture_of(name: str) -> Path:
    return SHEET if name == "sheet_interpolator" else BODY


def _extra(name: str, mesh) -> dict:
    """Arguments beyond the mesh, by keyword."""
    if name == "layer_reports":
        return {"layers": np.asarray(mesh.layers)[mesh.triangle_face]}
    if name == "plot_defects":
        return {"intersections": False}
    return {}


def _plain(x, name: str = ""):
    """An answer as nested plain values, equal exactly when the answers are."""
    if isinstance(x, np.ndarray):
        return ("array", x.dtype.kind, x.shape, _plain(x.tolist()))
    if isinstance(x, np.generic):
        return _plain(x.item())
    if isinstance(x, float):
        return "nan" if math.isnan(x) else x
    if isinstance(x, (bool, int, str, type(None))):
        return x
    if hasattr(x, "_asdict"):  # a NamedTuple
        return (type(x).__name__, _plain(x._asdict()))
    if dataclasses.is_dataclass(x) and not isinstance(x, type):
        fields = {f.name: getattr(x, f.name) for f in dataclasses.fields(x)}
        return (type(x).__name__, _plain(fields))
    if isinstance(x, dict):
        return {k: _plain(v) for k, v in x.items()}
    if isinstance(x, (tuple, list)):
        return [_plain(v) for v in x]
    if type(x).__name__ == "Figure":
        texts = [t.get_text() for t in x.findobj(lambda a: hasattr(a, "get_text"))]
        import matplotlib.pyplot as plt

        plt.close(x)
        return ("Figure", texts)
    if type(x).__name__ == "Trimesh":
        return (
            "Trimesh",
            _plain(x.vertices.view(np.ndarray)),
            _plain(x.faces.view(np.ndarray)),
        )
    if type(x).__name__ == "PolyData":
        return ("PolyData", _plain(np.asarray(x.points)), _plain(x.regular_faces))
    if type(x).__name__ == "LinearTriInterpolator":
        probe = read_dxf(SHEET).points[::7, :2]
        return ("sheet", _plain(sheet_elevation(x, probe)))
    raise TypeError(f"no plain form for a {type(x).__name__} answer")


def _forms(mesh) -> dict:
    """The one mesh as each accepted kind, triangles left out."""
    pts, tri = mesh.points, mesh.triangles
    forms = {
        "DxfMesh": mesh,
        "Trimesh": trimesh.Trimesh(vertices=pts, faces=tri, process=False),
        "tuple": (pts, tri),
    }
    try:
        import pyvista as pv
    except ImportError:
        pass
    else:
        forms["PolyData"] = pv.PolyData.from_regular_faces(pts.copy(), tri)
    return forms


def _params(names):
    """One parameter per name; strict xfails for NOT_YET."""
    return [
        pytest.param(
            n,
            marks=pytest.mark.xfail(strict=True, reason=NOT_YET[n])
            if n in NOT_YET
            else (),
        )
        for n in sorted(names)
    ]


FAST = _params(set(FUNCTIONS) - PICTURES)


def _same_from_every_form(name: str, kinds=None) -> None:
    fn = FUNCTIONS[name]
    mesh = read_dxf(_fixture_of(name))
    kw = _extra(name, mesh)
    want = _plain(fn(mesh.points, mesh.triangles, **kw))
    forms = _forms(mesh)
    for kind, form in forms.items():
        if kinds is None or kind in kinds:
            assert _plain(fn(form, **kw)) == want, f"{name} of a {kind}"
    if "PolyData" not in forms:
        pytest.skip("pyvista is not installed (the other forms agreed)")


def test_the_discovery_finds_the_mesh_functions():
    assert {
        "area",
        "vertex_normals",
        "signed_volume",
        "single_valued",
        "weld",
        "edge_defects",
        "open_edges",
        "reversed_edges",
        "components",
        "drop_degenerate_faces",
        "split_touching_edges",
        "sheet_interpolator",
        "validate",
        "plot_defects",
        "sliver_faces",
        "orientation",
    } <= set(FUNCTIONS)


@pytest.mark.parametrize("name", FAST)
def test_every_mesh_form_gives_the_arrays_answer(name):
    _same_from_every_form(name)


@pytest.mark.parametrize("name", _params(PICTURES))
def test_a_picture_of_a_mesh_is_the_picture_of_its_arrays(name):
    # Two of the forms (a drawing costs seconds); the door is the one the
    # other functions share, tested above with all five.
    _same_from_every_form(name, kinds=("DxfMesh", "PolyData"))


@pytest.mark.parametrize("name", FAST)
def test_a_mesh_with_triangles_too_is_a_type_error(name):
    fn = FUNCTIONS[name]
    mesh = read_dxf(_fixture_of(name))
    for kind, form in _forms(mesh).items():
        if kind == "tuple":
            continue  # a tuple of arrays is points to numpy: as_points judges
        with pytest.raises(TypeError, match="whole mesh.*triangles must be left out"):
            fn(form, mesh.triangles, **_extra(name, mesh))


@pytest.mark.parametrize("name", FAST)
def test_plain_points_without_triangles_is_a_type_error_naming_them(name):
    fn = FUNCTIONS[name]
    mesh = read_dxf(_fixture_of(name))
    with pytest.raises(TypeError, match="triangles is missing"):
        fn(mesh.points, **_extra(name, mesh))


def _mine_grid(points: np.ndarray, centred: bool = False) -> np.ndarray:
    """The body moved to a mine grid (6.6e6 m north), or centred, as float32."""
    shifted = points - points.mean(axis=0)
    if not centred:
        shifted = shifted + [512_000.0, 6_600_000.0, 350.0]
    return shifted.astype(np.float32)


def _geoml_warnings(fn, *args, **kw) -> list[warnings.WarningMessage]:
    with warnings.catch_warnings(record=True) as seen:
        warnings.simplefilter("always")
        fn(*args, **kw)
    return [w for w in seen if issubclass(w.category, GeomlWarning)]


def _check_rounding_warnings(seen, name: str) -> None:
    assert seen, f"{name}: float32 at 6.6e6 m gave no GeomlWarning"
    for w in seen:
        text = str(w.message)
        # float32 steps at 6.6e6 are 0.5 m: rounded by up to a quarter metre
        assert "float32" in text and re.search(r"rounded by up to 0\.25\b", text), text
        assert Path(w.filename).resolve() == Path(__file__).resolve(), (
            f"{name}: the warning names {w.filename}:{w.lineno}, not the caller"
        )


@pytest.mark.parametrize("name", FAST)
def test_float32_at_mine_grid_coordinates_warns_how_far_off(name):
    fn = FUNCTIONS[name]
    mesh = read_dxf(_fixture_of(name))
    kw = _extra(name, mesh)
    far = _mine_grid(mesh.points)
    _check_rounding_warnings(_geoml_warnings(fn, far, mesh.triangles, **kw), name)
    pv = pytest.importorskip("pyvista")
    poly = pv.PolyData.from_regular_faces(far, mesh.triangles)
    assert np.asarray(poly.points).dtype == np.float32
    _check_rounding_warnings(_geoml_warnings(fn, poly, **kw), name)


@pytest.mark.parametrize("name", FAST)
def test_centred_float32_and_any_float64_do_not_warn(name):
    fn = FUNCTIONS[name]
    mesh = read_dxf(_fixture_of(name))
    kw = _extra(name, mesh)
    centred = _mine_grid(mesh.points, centred=True)
    assert _geoml_warnings(fn, centred, mesh.triangles, **kw) == []
    far64 = _mine_grid(mesh.points).astype(np.float64)
    assert _geoml_warnings(fn, far64, mesh.triangles, **kw) == []
    assert _geoml_warnings(fn, mesh, **kw) == []  # the fixture: a mine grid


# --- the functions that take the mesh as one argument already -------------


def test_inside_solid_gives_one_answer_for_every_mesh_form():
    from geoml_math.geometry import inside_solid

    mesh = read_dxf(BODY)
    centre = mesh.points[np.unique(mesh.triangles)].mean(axis=0)  # one unused
    queries = centre + np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 1e3], [1e3, 0.0, 0.0]])
    want = inside_solid((mesh.points, mesh.triangles), queries)
    assert want.tolist() == [True, False, False]
    for kind, form in _forms(mesh).items():
        assert inside_solid(form, queries).tolist() == want.tolist(), kind


def test_inside_solid_of_a_float32_polydata_at_mine_grid_warns():
    pv = pytest.importorskip("pyvista")
    from geoml_math.geometry import inside_solid

    mesh = read_dxf(BODY)
    poly = pv.PolyData.from_regular_faces(_mine_grid(mesh.points), mesh.triangles)
    query = np.array([[512_000.0, 6_600_000.0, 350.0]])
    _check_rounding_warnings(_geoml_warnings(inside_solid, poly, query), "inside_solid")


def test_write_mesh_writes_a_trimesh_as_its_arrays(tmp_path):
    mesh = read_dxf(BODY)
    tm = trimesh.Trimesh(vertices=mesh.points, faces=mesh.triangles, process=False)
    write_mesh(tmp_path / "arrays.ply", mesh.points, mesh.triangles)
    write_mesh(tmp_path / "mesh.ply", tm)
    assert (tmp_path / "arrays.ply").read_bytes() == (
        tmp_path / "mesh.ply"
    ).read_bytes()
    pts, tri = read_mesh(tmp_path / "mesh.ply")
    assert np.array_equal(pts, mesh.points) and np.array_equal(tri, mesh.triangles)
    with pytest.raises(TypeError, match="triangles"):
        write_mesh(tmp_path / "bad.ply", tm, mesh.triangles)


def test_write_dxf_writes_a_dxf_mesh_as_its_arrays(tmp_path):
    mesh = read_dxf(BODY)
    write_dxf(tmp_path / "arrays.dxf", mesh.points, mesh.triangles)
    write_dxf(tmp_path / "mesh.dxf", mesh)
    again = read_dxf(tmp_path / "mesh.dxf")
    assert np.array_equal(again.triangles, read_dxf(tmp_path / "arrays.dxf").triangles)
    assert np.array_equal(again.points, read_dxf(tmp_path / "arrays.dxf").points)
    with pytest.raises(TypeError, match="triangles must be left out"):
        write_dxf(tmp_path / "bad.dxf", mesh, mesh.triangles)
