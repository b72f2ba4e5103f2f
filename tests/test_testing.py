"""geoml_math.testing.assert_same_surface."""

from __future__ import annotations

import numpy as np
import pytest
from _meshes import box, icosphere, read_only, soup

import geoml_math.testing
from geoml_math.geometry import weld
from geoml_math.testing import assert_same_surface


def _shuffled(points, triangles, seed=0):
    rng = np.random.default_rng(seed)
    perm = rng.permutation(len(points))
    t = np.argsort(perm)[triangles][rng.permutation(len(triangles))]
    return points[perm], np.roll(t, 1, axis=1)


def test_the_public_names_are_listed():
    assert geoml_math.testing.__all__ == ["assert_same_surface"]


def test_a_surface_equals_itself_reordered():
    p, t = icosphere(2)
    assert_same_surface(p, t, *_shuffled(p, t))


def test_a_soup_equals_its_welded_mesh():
    p, t = box()
    assert_same_surface(p, t, *soup(p, t))
    assert_same_surface(*weld(*soup(p, t)), p, t)


def test_unused_vertices_are_ignored():
    p, t = box()
    assert_same_surface(p, t, np.vstack([p, [[9.0, 9, 9]]]), t)


def test_a_flipped_triangle_differs():
    p, t = box()
    flipped = t.copy()
    flipped[3] = flipped[3, ::-1]
    with pytest.raises(AssertionError, match="1 of 12 triangles of a have no match"):
        assert_same_surface(p, t, p, flipped)


def test_orientation_can_be_ignored():
    p, t = box()
    assert_same_surface(p, t, p, t[:, ::-1], oriented=False)


def test_a_missing_triangle_differs_and_is_reported():
    p, t = box()
    with pytest.raises(AssertionError, match=r"first unmatched in a: \[\[\["):
        assert_same_surface(p, t, p, t[1:])


def test_a_repeated_triangle_is_counted():
    p, t = box()
    with pytest.raises(AssertionError, match="surfaces differ"):
        assert_same_surface(p, t, p, np.vstack([t, t[:1]]))


def test_a_moved_vertex_differs_beyond_tolerance_only():
    p, t = box((6e6, 6e6, 0), (6e6 + 1, 6e6 + 1, 1))
    q = p.copy()
    q[0, 0] += 1e-7
    assert_same_surface(p, t, q, t, tolerance=1e-6)
    with pytest.raises(AssertionError):
        assert_same_surface(p, t, q, t, tolerance=1e-8)


def test_empty_surfaces_are_the_same():
    empty = np.zeros((0, 3), int)
    assert_same_surface(np.zeros((0, 3)), empty, np.eye(3), empty)


@pytest.mark.parametrize(
    ("kwargs", "exc", "match"),
    [
        ({"tolerance": 0.0}, ValueError, "tolerance"),
        ({"tolerance": "x"}, TypeError, "tolerance"),
        ({"oriented": "yes"}, TypeError, "oriented"),
    ],
)
def test_bad_options_are_refused(kwargs, exc, match):
    p, t = box()
    with pytest.raises(exc, match=match):
        assert_same_surface(p, t, p, t, **kwargs)


def test_bad_meshes_are_refused_naming_the_argument():
    p, t = box()
    with pytest.raises(ValueError, match="triangles_b index vertex 8"):
        assert_same_surface(p, t, p[:8], t + 1)
    with pytest.raises(ValueError, match="points_a"):
        assert_same_surface(p[:, :2], t, p, t)


def test_read_only_inputs_are_left_alone():
    p, t = read_only(*box())
    assert_same_surface(p, t, p, t)
