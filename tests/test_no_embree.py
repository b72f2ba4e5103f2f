"""inside_solid where embreex does not import (no wheel for Linux on ARM).

embreex is hidden by putting ``None`` in ``sys.modules`` for it and its
submodules, which makes every ``import`` of them raise ImportError: once in
this process (monkeypatched, undone after each test), and once in a fresh
interpreter that never imported it.
"""

from __future__ import annotations

import subprocess
import sys
import warnings

import numpy as np
import pytest
from geoml_math.adapters import _embree, _winding

from geoml_math.geometry import _inside, inside_solid
from tests._meshes import box, icosphere

HIDDEN = ("embreex", "embreex.rtcore_scene", "embreex.mesh_construction")
MINE = np.array([5.5e5, 6.0e6, 1.2e3])


@pytest.fixture
def no_embree(monkeypatch):
    for name in HIDDEN:
        monkeypatch.setitem(sys.modules, name, None)
    assert not _embree.available()


def nested_spheres():
    """A unit sphere with a cavity of radius 0.5, wound the same way."""
    outer, t_outer = icosphere(3, radius=1.0)
    inner, t_inner = icosphere(2, radius=0.5)
    return np.concatenate([outer, inner]), np.concatenate(
        [t_outer, t_inner + len(outer)]
    )


def queries(n=20000, seed=0):
    return np.random.default_rng(seed).uniform(-1.2, 1.2, (n, 3))


def test_embreex_is_available_in_this_environment():
    assert _embree.available()
    assert _inside.default_method() == "embree"


@pytest.mark.parametrize("offset", [np.zeros(3), MINE], ids=["origin", "mine-grid"])
def test_default_falls_back_to_winding_and_gives_the_embree_answer(offset, monkeypatch):
    points, triangles = nested_spheres()
    q = queries()
    expected = inside_solid((points + offset, triangles), q + offset, method="embree")
    assert 0 < expected.sum() < q.shape[0]
    for name in HIDDEN:
        monkeypatch.setitem(sys.modules, name, None)
    assert _inside.default_method() == _inside.FALLBACK
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # the fallback is silent
        got = inside_solid((points + offset, triangles), q + offset)
    np.testing.assert_array_equal(got, expected)


def test_fallback_is_exact_near_the_surface(no_embree):
    """Just inside and outside each face centre and edge midpoint."""
    points, triangles = icosphere(3)
    corners = points[triangles]
    normals = np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    sites = np.concatenate([corners.mean(axis=1), corners[:, :2].mean(axis=1)])
    normals = np.concatenate([normals, normals])
    q = np.concatenate([sites - 1e-6 * normals, sites + 1e-6 * normals])
    want = np.repeat([True, False], len(sites))
    np.testing.assert_array_equal(inside_solid((points, triangles), q), want)


def test_a_doubtful_fast_value_is_computed_again_exactly(no_embree, monkeypatch):
    """Fast values pushed 0.3 off a whole number (as its approximation can be
    near a dense surface) are recomputed exactly, and only those."""
    points, triangles = icosphere(3)
    q = queries(4000, seed=3)
    want = inside_solid((points, triangles), q, method="winding_number")
    in_box = ((q >= points.min(axis=0)) & (q <= points.max(axis=0))).all(axis=1)
    fast = _winding.fast_winding_number
    exact = _winding.winding_number
    asked = []

    def spoiled(p, t, x):
        w = fast(p, t, x)
        w[::3] += np.where(w[::3] > 0.5, -0.3, 0.3)  # each would round wrong
        return w

    def counting(p, t, x):
        asked.append(x.shape[0])
        return exact(p, t, x)

    monkeypatch.setattr(_winding, "fast_winding_number", spoiled)
    monkeypatch.setattr(_winding, "winding_number", counting)
    np.testing.assert_array_equal(inside_solid((points, triangles), q), want)
    assert asked == [len(range(0, int(in_box.sum()), 3))]


def test_fallback_asks_the_exact_engine_only_where_the_fast_one_is_doubtful(
    no_embree, monkeypatch
):
    points, triangles = icosphere(3)
    asked = []
    exact = _winding.winding_number

    def counting(p, t, q):
        asked.append(q.shape[0])
        return exact(p, t, q)

    monkeypatch.setattr(_winding, "winding_number", counting)
    q = queries(5000, seed=1) * 0.7  # none within 0.05 of the surface
    q = q[np.abs(np.linalg.norm(q, axis=1) - 0.99) > 0.05]
    inside_solid((points, triangles), q)
    assert sum(asked) == 0


def test_explicit_embree_names_the_extra(no_embree):
    with pytest.raises(ImportError, match=r"pip install 'geoml-math\[embree\]'"):
        inside_solid(box(), [[0.5, 0.5, 0.5]], method="embree")
    # also when no location is in the box (no engine would be built)
    with pytest.raises(
        ImportError, match="wheels only for Linux and Windows on x86-64"
    ):
        inside_solid(box(), [[5.0, 5.0, 5.0]], method="embree")


def test_cross_check_needs_embree(no_embree):
    with pytest.raises(ImportError, match=r"cross_check=True.*geoml-math\[embree\]"):
        inside_solid(box(), [[0.5, 0.5, 0.5]], cross_check=True)


@pytest.mark.parametrize("method", ["fast_winding_number", "winding_number"])
def test_the_other_engines_still_answer(no_embree, method):
    got = inside_solid(box(), [[0.5, 0.5, 0.5], [2, 2, 2]], method=method)
    np.testing.assert_array_equal(got, [True, False])


def test_a_fresh_interpreter_without_embreex_gives_the_embree_answer():
    points, triangles = nested_spheres()
    q = queries(3000, seed=2) + MINE
    expected = inside_solid((points + MINE, triangles), q, method="embree")
    code = (
        "import sys, numpy as np\n"
        f"for name in {HIDDEN!r}: sys.modules[name] = None\n"
        "from geoml_math.geometry import inside_solid\n"
        "from tests.test_no_embree import nested_spheres, queries, MINE\n"
        "p, t = nested_spheres()\n"
        "got = inside_solid((p + MINE, t), queries(3000, seed=2) + MINE)\n"
        "sys.stdout.write(''.join('1' if g else '0' for g in got))\n"
    )
    out = subprocess.run(
        [sys.executable, "-W", "error", "-c", code],
        capture_output=True,
        text=True,
        check=True,
    )
    got = np.array([c == "1" for c in out.stdout])
    np.testing.assert_array_equal(got, expected)
