"""No exception type of a third-party engine escapes a public function.

manifold3d 3.x reports a mesh it cannot build in ``Manifold.status()``; 4.0
raises ``manifold3d.ManifoldError`` instead.  Both must end in the library's
own ``ValueError``.  The behaviour of the version not installed is pinned with
a fake module of the same shape, so both are tested whichever is present.
Every other engine (embree, libigl, VTK) is made to fail with an error class
of its own, which must arrive as a ``RuntimeError`` with the engine's error
chained as its cause.
"""

from __future__ import annotations

import builtins
import enum
import types

import numpy as np
import pytest

from geoml_math.geometry import inside_solid
from tests._meshes import box

QUERIES = np.array([[0.5, 0.5, 0.5], [2.0, 2.0, 2.0]])


class Error(enum.Enum):
    """manifold3d's status enum, as both versions spell it."""

    NoError = 0
    NotManifold = 2


class ManifoldError(Exception):
    """manifold3d 4.x's exception: the status member in ``code``."""

    def __init__(self, message, code):
        super().__init__(message)
        self.code = code


def _closed(triangles):
    """Every directed edge once and its reverse once: closed and oriented."""
    edges = np.concatenate(
        [triangles[:, [0, 1]], triangles[:, [1, 2]], triangles[:, [2, 0]]]
    )
    forward = {tuple(e) for e in edges.tolist()}
    return len(forward) == len(edges) and all((b, a) in forward for a, b in forward)


def fake_manifold3d(version: int) -> types.ModuleType:
    """A stand-in for manifold3d 3.x (status) or 4.x (raises)."""
    module = types.ModuleType("manifold3d")

    class Mesh64:
        def __init__(self, vert_properties, tri_verts):
            self.triangles = np.asarray(tri_verts, dtype=np.int64)

    class Manifold:
        def __init__(self, mesh):
            self._status = (
                Error.NoError if _closed(mesh.triangles) else Error.NotManifold
            )
            if version >= 4 and self._status is not Error.NoError:
                raise ManifoldError("Not manifold", self._status)

        def status(self):
            return self._status

    module.Mesh64 = Mesh64
    module.Manifold = Manifold
    module.Error = Error
    if version >= 4:
        module.ManifoldError = ManifoldError
    return module


def open_box():
    points, triangles = box()
    return points, triangles[1:]


@pytest.mark.parametrize("version", [3, 4])
def test_check_refuses_an_open_body_with_a_value_error_on_either_manifold3d(
    monkeypatch, version
):
    monkeypatch.setitem(
        __import__("sys").modules, "manifold3d", fake_manifold3d(version)
    )
    with pytest.raises(ValueError, match="not a closed manifold.*'NotManifold'"):
        inside_solid(open_box(), QUERIES, check=True)


@pytest.mark.parametrize("version", [3, 4])
def test_check_accepts_a_closed_body_on_either_manifold3d(monkeypatch, version):
    monkeypatch.setitem(
        __import__("sys").modules, "manifold3d", fake_manifold3d(version)
    )
    np.testing.assert_array_equal(
        inside_solid(box(), QUERIES, check=True), [True, False]
    )


def test_check_refuses_an_open_body_with_a_value_error_on_the_installed_manifold3d():
    pytest.importorskip("manifold3d")
    with pytest.raises(ValueError, match="not a closed manifold.*'NotManifold'"):
        inside_solid(open_box(), QUERIES, check=True)


def test_a_manifold3d_error_without_a_code_still_becomes_a_value_error(monkeypatch):
    module = fake_manifold3d(4)

    class Bare(Exception):
        pass

    def refuse(mesh):
        raise Bare("Not manifold")

    module.ManifoldError = Bare
    module.Manifold = refuse
    monkeypatch.setitem(__import__("sys").modules, "manifold3d", module)
    with pytest.raises(ValueError, match="'NotManifold'"):
        inside_solid(box(), QUERIES, check=True)


class EngineError(Exception):
    """An error class of the engine's own, as pybind11 or VTK define them."""


EngineError.__module__ = "some_engine"


def _raise(*args, **kwargs):
    raise EngineError("the engine fell over")


def _break(monkeypatch, method):
    if method == "embree":
        rtcore = pytest.importorskip("embreex.rtcore_scene")
        monkeypatch.setattr(rtcore, "EmbreeScene", _raise)
    elif method in ("fast_winding_number", "winding_number"):
        igl = pytest.importorskip("igl")
        monkeypatch.setattr(igl, method, _raise)
    elif method == "vtk":
        modeling = pytest.importorskip("vtkmodules.vtkFiltersModeling")
        monkeypatch.setattr(modeling, "vtkSelectEnclosedPoints", _raise)
    else:  # manifold3d, for check=True
        manifold3d = pytest.importorskip("manifold3d")
        monkeypatch.setattr(manifold3d, "Manifold", _raise)


@pytest.mark.parametrize(
    "method, check",
    [
        ("embree", False),
        ("fast_winding_number", False),
        ("winding_number", False),
        ("vtk", False),
        ("manifold3d", True),
    ],
)
def test_an_engine_error_type_never_escapes_inside_solid(monkeypatch, method, check):
    _break(monkeypatch, method)
    kwargs = {"check": True} if check else {"method": method}
    with pytest.raises(Exception) as caught:
        inside_solid(box(), QUERIES, **kwargs)
    error = caught.value
    assert getattr(builtins, type(error).__name__, None) is type(error), type(error)
    assert isinstance(error, RuntimeError)
    assert isinstance(error.__cause__, EngineError)
    assert "the engine fell over" in str(error)


def test_python_errors_from_an_engine_pass_through_unchanged(monkeypatch):
    igl = pytest.importorskip("igl")

    def bad(*args):
        raise MemoryError("no room")

    monkeypatch.setattr(igl, "winding_number", bad)
    with pytest.raises(MemoryError, match="no room"):
        inside_solid(box(), QUERIES, method="winding_number")
