"""The reports of many layers in one batch are each layer's own.

:func:`geoml_math.validate.layer_reports` validates every layer of a
surface in one pass (geometry/_layered.py); each report must be bit for bit
:func:`~geoml_math.validate.validate` of that layer alone.  Checked on every
multi-layer fixture, on generated layers (vertices shared across layers,
copies straddling a rounding boundary, degenerate and twinned faces, mine-grid
offsets) and on layers too wide for the batch's lattice.
"""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from geoml_math._loading import layer_meshes, load_surface
from geoml_math.geometry._weld import layers_fit, weld_groups, weld_groups_by_block
from geoml_math.validate import layer_reports, validate
from tests.conftest import FIXTURES

DXF = sorted(FIXTURES.glob("*/*.dxf"))
OPTIONS = {"area_ratio": 1e-5, "min_angle": 1e-3, "min_edge": None}


def _same(a, b):
    assert a.to_json() == b.to_json()
    np.testing.assert_array_equal(a.sliver_faces, b.sliver_faces)
    assert a.sliver_faces.dtype == b.sliver_faces.dtype
    if a.crossing_pairs is None:
        assert b.crossing_pairs is None
    else:
        np.testing.assert_array_equal(a.crossing_pairs, b.crossing_pairs)
        assert a.crossing_pairs.shape == b.crossing_pairs.shape
    np.testing.assert_array_equal(a.box, b.box)


def _check(points, triangles, layers, precision=6, intersections=True, **kw):
    options = {**OPTIONS, **kw, "precision": precision}
    options["intersections"] = intersections
    if options["min_edge"] is None:
        options["min_edge"] = 10.0 ** (1 - precision)
    batch = layer_reports(points, triangles, layers, **options)

    class Loaded:  # what layer_meshes reads
        pass

    loaded = Loaded()
    loaded.points, loaded.triangles, loaded.layers = points, triangles, layers
    alone = {n: validate(p, t, **options) for n, p, t in layer_meshes(loaded)}
    assert list(batch) == list(alone)
    for name in alone:
        _same(batch[name], alone[name])
    return batch


@pytest.mark.parametrize("path", DXF, ids=lambda p: p.name)
def test_every_fixture_layer_is_its_own_report(path):
    loaded = load_surface(path)
    _check(loaded.points, loaded.triangles, loaded.layers)


def test_layers_without_the_crossing_check_and_at_other_precisions():
    loaded = load_surface(FIXTURES / "real" / "3dface.dxf")
    for precision in (0, 3, 9):
        _check(
            loaded.points,
            loaded.triangles,
            loaded.layers,
            precision=precision,
            intersections=False,
        )


def test_many_one_face_layers():
    n = 500
    x = np.arange(n, dtype=float)
    pts = np.zeros((3 * n, 3))
    pts[0::3, 0], pts[1::3, 0], pts[2::3, 0] = x, x + 1, x
    pts[2::3, 1] = 1.0
    tri = np.arange(3 * n).reshape(n, 3)
    found = _check(pts, tri, np.array([f"L{i}" for i in range(n)]))
    assert list(found)[:2] == ["L0", "L1"] and len(found) == n


def test_a_layer_beyond_the_lattice_goes_alone():
    # 1e12 at 6 places does not pack into the numbering keys: that layer is
    # validated on its own, the others in the batch.
    big = np.array([[1e12, 0, 0], [1e12 + 1, 0, 0], [1e12, 1, 0]])
    small = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0.0]])
    pts = np.vstack([small, big])
    tri = np.array([[0, 1, 2], [4, 5, 6], [1, 3, 2]])
    lo, hi = pts.min(axis=0, keepdims=True), pts.max(axis=0, keepdims=True)
    assert not layers_fit(lo, hi, np.array([7]), 6).any()
    _check(pts, tri, np.array(["a", "big", "a"]))


# Coordinates on a coarse grid, with copies a hair either side of a rounding
# boundary (0.4999995 at 6 places) so that welding has work to do.
_STEP = st.sampled_from([0.0, 1.0, 0.5, 0.4999995 - 1e-9, 0.4999995 + 1e-9, 2.0])


@st.composite
def _layered_meshes(draw):
    n = draw(st.integers(3, 24))
    coords = draw(st.lists(st.tuples(_STEP, _STEP, _STEP), min_size=n, max_size=n))
    offset = draw(st.sampled_from([0.0, 588210.5, -1234.25]))
    pts = np.asarray(coords, dtype=float) + offset
    m = draw(st.integers(1, 30))
    rows = st.lists(st.integers(0, n - 1), min_size=3, max_size=3)
    tri = np.asarray(draw(st.lists(rows, min_size=m, max_size=m)), dtype=np.int64)
    k = draw(st.integers(1, 4))
    layers = np.asarray(
        draw(st.lists(st.sampled_from("abcd"[:k]), min_size=m, max_size=m))
    )
    return pts, tri, layers, draw(st.sampled_from([0, 3, 6]))


@given(_layered_meshes(), st.booleans())
def test_generated_layers_are_each_their_own_report(mesh, intersections):
    pts, tri, layers, precision = mesh
    _check(pts, tri, layers, precision=precision, intersections=intersections)


@given(_layered_meshes())
def test_the_block_weld_is_each_blocks_weld(mesh):
    pts, _, _, precision = mesh
    cut = np.unique(np.r_[0, pts.shape[0] // 3, pts.shape[0] // 2, pts.shape[0]])
    group, first, vstarts = weld_groups_by_block(pts, cut, precision)
    for k in range(cut.size - 1):
        s, e = cut[k], cut[k + 1]
        g, f = weld_groups(pts[s:e], precision)
        np.testing.assert_array_equal(group[s:e] - vstarts[k], g)
        np.testing.assert_array_equal(first[vstarts[k] : vstarts[k + 1]] - s, f)


def test_each_layers_crossing_search_has_the_budget():
    """Issue 16: the per-layer batch searched without the budget (a layer of
    millions of crossing pairs was found and kept whole)."""
    twins = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], dtype=float)
    tetra = np.array([[5, 0, 0], [6, 0, 0], [5, 1, 0], [5, 0, 1]], dtype=float)
    points = np.vstack([twins, tetra])
    triangles = np.vstack(
        [np.tile([0, 1, 2], (10, 1)), [[3, 5, 4], [3, 4, 6], [3, 6, 5], [4, 5, 6]]]
    )
    layers = np.array(["twins"] * 10 + ["tetra"] * 4)
    batch = _check(
        points, triangles, layers, max_crossing_pairs=5, listed_crossing_pairs=3
    )
    stopped, whole = batch["twins"], batch["tetra"]
    assert stopped.crossing_search_complete is False
    assert 5 < stopped.self_intersections <= 45  # a lower bound of C(10, 2)
    assert stopped.crossing_pairs.shape == (3, 2)
    assert all(c.volume is None for c in stopped.components)
    assert whole.crossing_search_complete is True
    assert whole.self_intersections == 0
    assert whole.components[0].volume == pytest.approx(1 / 6)
