"""geoml_math.testing.assert_same_surface."""

from __future__ import annotations

import numpy as np
import pytest
from _meshes import box, icosphere, read_only, soup
from hypothesis import assume, given, settings
from hypothesis import strategies as st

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


# --- which corner a triangle starts at ---------------------------------------


@pytest.mark.parametrize(
    ("a", "b"),
    [([0, 0, 1], [0, 1, 0]), ([0, 0, 1], [1, 0, 0]), ([0, 1, 0], [1, 0, 0])],
)
def test_a_degenerate_triangle_matches_its_rotations(a, b):
    p = [[0, 0, 0], [1, 0, 0], [0, 1, 0]]
    assert_same_surface(p, [a], p, [b])
    assert_same_surface(p, [b], p, [a])


def test_a_triangle_degenerate_after_the_weld_matches_its_rotations():
    p = [[0, 0, 0], [0, 0, 0], [1, 0, 0]]  # two distinct vertices, one place
    for b in ([1, 2, 0], [2, 0, 1]):
        assert_same_surface(p, [[0, 1, 2]], p, [b])
    p = [[0, 0, 0], [1e-9, 0, 0], [1, 0, 0]]  # within tolerance
    assert_same_surface(p, [[0, 1, 2]], p, [[1, 2, 0]])


def test_a_tolerance_too_small_is_refused_naming_tolerance():
    p, t = box((7.1e6, 5.3e5, 300), (7.1e6 + 10, 5.3e5 + 10, 310))
    for tolerance in (1e-300, 5e-324):
        with pytest.raises(ValueError, match=f"tolerance={tolerance!r} is too small"):
            assert_same_surface(p, t, p, t, tolerance=tolerance)
    with pytest.raises(ValueError) as info:
        assert_same_surface(p, t, p, t, tolerance=1e-300)
    assert "precision" not in str(info.value)


_CORNERS = st.lists(
    st.tuples(*[st.integers(0, 3)] * 3), min_size=1, max_size=8
)  # a small lattice: repeats are distinct vertices at one place


@st.composite
def _surfaces(draw):
    """A random surface, and the same one renumbered, reordered and rotated."""
    points = np.array(draw(_CORNERS), dtype=float)
    n = len(points)
    corner = st.integers(0, n - 1)
    triangles = np.array(
        draw(st.lists(st.tuples(corner, corner, corner), min_size=1, max_size=10)),
        dtype=np.int64,
    ).reshape(-1, 3)
    m = len(triangles)
    vertex_order = np.array(draw(st.permutations(range(n))), dtype=np.int64)
    triangle_order = np.array(draw(st.permutations(range(m))), dtype=np.int64)
    shifts = np.array(draw(st.lists(st.integers(0, 2), min_size=m, max_size=m)))
    rotated = np.stack([np.roll(row, -k) for row, k in zip(triangles, shifts)])
    renumber = np.argsort(vertex_order)  # old index -> new index
    same = renumber[rotated][triangle_order]
    return points, triangles, points[vertex_order], same


@settings(max_examples=300, deadline=None)
@given(_surfaces())
def test_renumbered_reordered_rotated_is_the_same_surface(case):
    points, triangles, points_b, triangles_b = case
    assert_same_surface(points, triangles, points_b, triangles_b)
    assert_same_surface(points_b, triangles_b, points, triangles)


@settings(max_examples=300, deadline=None)
@given(_surfaces(), st.data())
def test_a_reversed_triangle_is_another_surface(case, data):
    points, triangles, points_b, triangles_b = case
    corners = points_b[triangles_b]  # (m, 3, 3)
    distinct = (
        (corners[:, 0] != corners[:, 1]).any(axis=1)
        & (corners[:, 1] != corners[:, 2]).any(axis=1)
        & (corners[:, 2] != corners[:, 0]).any(axis=1)
    )
    assume(distinct.any())  # a degenerate triangle is its own reverse
    k = data.draw(st.sampled_from(np.flatnonzero(distinct).tolist()))
    flipped = triangles_b.copy()
    flipped[k] = flipped[k, ::-1]
    with pytest.raises(AssertionError, match="have no match"):
        assert_same_surface(points, triangles, points_b, flipped)
    assert_same_surface(points, triangles, points_b, flipped, oriented=False)
