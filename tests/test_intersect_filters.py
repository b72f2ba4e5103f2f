"""The exact rejections in front of the crossing test (flat vertex stars,
boxes that only touch) on constructed cases with the answer known, and
crossing_pairs against the narrow phase run on every pair (no broad phase,
no rejection) over random meshes full of degenerate contacts."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from geoml_math._stars import flat_stars, share_a_flat_star, star_ids
from geoml_math._touch import boxes_and_faces, touch_apart
from geoml_math._tritri import pairs_cross, triangle_frames
from geoml_math.geometry._intersect import crossing_pairs
from geoml_math.geometry._weld import weld_representatives
from tests._meshes import grid_sheet

MINE_GRID = np.array([5.5e5, 6.0e6, 1.2e3])


def _stars(points, triangles):
    points = np.asarray(points, dtype=float)
    triangles = np.asarray(triangles, dtype=np.int64)
    frames, flat = triangle_frames(points[triangles])
    assert not flat.any()
    return flat_stars(
        points, triangles, frames[:, :3], frames[:, 3:6], frames[:, 6].astype(int)
    )


def _umbrella(angles, radius=1.0, z=None):
    """A closed star: vertex 0 at the origin, a triangle (0, k, k + 1) per
    wedge between the rim vertices at ``angles`` (radians, in order)."""
    angles = np.asarray(angles, dtype=float)
    radius = np.broadcast_to(radius, angles.shape)
    rim = np.column_stack(
        [
            radius * np.cos(angles),
            radius * np.sin(angles),
            np.broadcast_to(0.0 if z is None else z, angles.shape),
        ]
    )
    k = np.arange(1, angles.size + 1)
    triangles = np.column_stack([np.zeros(angles.size, int), k, np.roll(k, -1)])
    return np.vstack([[0.0, 0.0, 0.0], rim]), triangles


def test_a_closed_umbrella_is_flat_and_its_rim_is_not():
    points, triangles = _umbrella(np.linspace(0, 2 * np.pi, 7)[:-1])
    assert _stars(points, triangles).tolist() == [True] + [False] * 6


def test_an_umbrella_is_flat_in_any_axis_and_either_winding():
    points, triangles = _umbrella(np.linspace(0, 2 * np.pi, 9)[:-1], z=0.3)
    for perm in ([0, 1, 2], [2, 0, 1], [1, 2, 0]):
        for tri in (triangles, triangles[:, ::-1]):
            assert _stars(points[:, perm], tri)[0]


def _octahedron(subdivisions=0):
    """A closed outward octahedron, its faces split in four ``subdivisions``
    times and the new vertices pushed out to the unit sphere."""
    points = np.vstack([np.eye(3), -np.eye(3)])
    triangles = np.array([[0, 1, 2], [1, 3, 2], [3, 4, 2], [4, 0, 2],
                          [1, 0, 5], [3, 1, 5], [4, 3, 5], [0, 4, 5]])  # fmt: skip
    for _ in range(subdivisions):
        edges = np.sort(triangles[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2), axis=1)
        unique, mid = np.unique(edges, axis=0, return_inverse=True)
        middle = points[unique].mean(axis=1)
        middle /= np.linalg.norm(middle, axis=1, keepdims=True)
        m = mid.reshape(-1, 3) + len(points)
        points = np.vstack([points, middle])
        a, b, c = triangles.T
        ab, bc, ca = m.T
        triangles = np.vstack(
            [
                np.column_stack(t)
                for t in ([a, ab, ca], [ab, b, bc], [ca, bc, c], [ab, bc, ca])
            ]
        )
    return points, triangles


def test_every_vertex_of_a_closed_convex_surface_is_flat():
    # Each octahedron corner's star is flat along its axis; after splitting
    # the faces every vertex's is, in some axis.
    points, triangles = _octahedron()
    assert _stars(points * [1.0, 2.0, 3.0], triangles).all()
    assert _stars(*_octahedron(3)).all()


def test_a_star_going_around_twice_is_not_flat():
    # Six wedges of 120 degrees: the rim winds twice around the centre (its
    # rim vertices at distinct radii and heights, so none coincide).
    angles = np.arange(6) * 2 * np.pi / 3
    radius = np.array([1.0, 1.0, 1.0, 2.0, 2.0, 2.0])
    points, triangles = _umbrella(angles, radius, z=np.arange(6) * 0.1)
    assert not _stars(points, triangles)[0]
    # The double cover overlaps itself, so pairs of it do cross.
    assert len(crossing_pairs(points, triangles)) > 0


def test_a_folded_star_is_not_flat():
    # Wedge 2 folded back over wedge 1 (its rim vertex moved behind).
    angles = np.linspace(0, 2 * np.pi, 7)[:-1]
    points, triangles = _umbrella(angles, z=np.array([0, 0, 0.5, 0, 0, 0]))
    assert _stars(points, triangles)[0]
    points[3, :2] = [np.cos(0.5), np.sin(0.5)]  # now between vertices 1 and 2
    assert not _stars(points, triangles)[0]


def test_an_edge_with_three_triangles_makes_its_ends_not_flat():
    points, triangles = _umbrella(np.linspace(0, 2 * np.pi, 7)[:-1])
    points = np.vstack([points, [[0.5, 0.3, 1.0]]])
    triangles = np.vstack([triangles, [[0, 1, 7]]])  # a fin on edge 0-1
    assert not _stars(points, triangles)[0]


def test_a_star_seen_edge_on_in_every_axis_is_not_flat():
    # A cube corner: its three faces' normals are the three axes.
    from tests._meshes import box

    points, triangles = box()
    assert not _stars(points, triangles).any()


def test_a_star_within_rounding_of_a_fold_is_left_to_the_exact_test():
    points, triangles = _umbrella(np.linspace(0, 2 * np.pi, 7)[:-1], z=0.25)
    points += MINE_GRID
    assert _stars(points, triangles)[0]
    # Rim vertex 2 on the ray of vertex 1 from the centre, and one unit in
    # the last place either side: no certified wedge, so not settled here,
    # and crossing_pairs gives the exact answer of the full test.
    ray = points[1, :2] - MINE_GRID[:2]
    for step in (-1, 0, 1):
        moved = points.copy()
        moved[2, :2] = MINE_GRID[:2] + 2 * ray
        moved[2, 1] = moved[2, 1] + step * np.spacing(moved[2, 1])
        expected = every_pair(moved, triangles)
        assert crossing_pairs(moved, triangles).tolist() == [list(p) for p in expected]


def test_star_ids_match_only_on_a_shared_flat_vertex():
    triangles = np.array([[0, 1, 2], [0, 2, 3], [4, 5, 6]])
    flat = np.array([True, False, True, True, False, False, False])
    ids = star_ids(triangles, flat)
    i, j = np.array([0, 0, 1]), np.array([1, 2, 2])
    # 0 and 1 share the flat vertex 0 (and 2); 2 shares nothing.
    assert share_a_flat_star(ids, i, j).tolist() == [True, False, False]
    flat[0] = False  # still the flat vertex 2
    assert share_a_flat_star(star_ids(triangles, flat), i, j).tolist() == [
        True,
        False,
        False,
    ]
    flat[2] = False
    assert not share_a_flat_star(star_ids(triangles, flat), i, j).any()


def _touching(a, b):
    corners = np.array([a, b], dtype=float)
    lo, hi, faces = boxes_and_faces(corners)
    triangles = np.array([[0, 1, 2], [3, 4, 5]])
    return bool(touch_apart(lo, hi, faces, triangles, np.array([0]), np.array([1]))[0])


def test_boxes_touching_in_a_plane_are_settled_by_the_corners_on_it():
    # Each with a single corner on x = 1, at different points: apart.
    tip = [[0, 0, 0], [1, 0.5, 0], [0, 1, 0]]
    assert _touching(tip, [[1, 0.2, 0.5], [2, 0, 0], [2, 1, -0.5]])
    edge = [[0, 0, 0], [1, 0, 0], [1, 1, 0]]  # an edge on x = 1
    # A single corner on x = 1, on that edge: they meet there; unsettled.
    assert not _touching(edge, [[1, 0.5, 0], [2, 0, 1], [2, 1, -1]])
    # Two edges in the plane: unsettled.
    assert not _touching(edge, [[1, 0.5, 0.5], [1, 0.5, -0.5], [2, 0.5, 0]])
    # Boxes overlapping in volume: unsettled.
    assert not _touching(edge, [[0.5, 0, -1], [0.5, 0.5, 1], [2, 0, 0]])


def test_boxes_touching_along_a_line_need_a_corner_on_both_faces():
    a = [[0, 0, 0], [1, 0, 0], [1, 1, 0]]  # x high: corners 1, 2; y high: 2
    # b's box meets a's along x = 1, y = 1, where b has no corner: apart.
    assert _touching(a, [[1, 2, 0], [2, 1, 0], [2, 2, 1]])
    # b's corner 0 on both of its faces, a's corner 2 on both of its: single
    # points each, so they meet at most where a vertex of both lies.
    assert _touching(a, [[1, 1, 0], [2, 1, 0], [2, 2, 1]])


def test_a_vertex_touching_an_edge_across_touching_boxes_is_found():
    # The boxes touch in the plane x = 1, where the tip of the second lies
    # on the edge of the first: a crossing pair (they share no vertex).
    points = [[0, 0, 0], [1, 0, 0], [1, 1, 0], [1, 0.5, 0], [2, 0, 1], [2, 1, -1]]
    for offset in (0.0, 1.0):
        shifted = np.array(points) + offset * MINE_GRID
        assert crossing_pairs(shifted, [[0, 1, 2], [3, 4, 5]]).tolist() == [[0, 1]]
        shifted[3, 1] = 1.0 + offset * MINE_GRID[1]  # now on a's corner 2
        assert crossing_pairs(shifted, [[0, 1, 2], [3, 4, 5]]).tolist() == []


# ---------------------------------------------------------------------------
# Against the narrow phase on every pair
# ---------------------------------------------------------------------------


def every_pair(points, triangles, precision=6):
    """crossing_pairs' answer by brute force: the exact narrow phase on every
    pair of triangles with area, on the same welded, centred coordinates."""
    points = np.asarray(points, dtype=float)
    welded = weld_representatives(points, precision)[np.asarray(triangles)]
    used = points[np.unique(welded)]
    centred = points - 0.5 * (used.min(axis=0) + used.max(axis=0))
    frames, flat = triangle_frames(centred[welded])
    keep = np.flatnonzero(~flat)
    i, j = np.triu_indices(keep.size, 1)
    hit = pairs_cross(centred, welded[keep], frames[keep], i, j)
    return sorted(zip(keep[i[hit]].tolist(), keep[j[hit]].tolist(), strict=True))


def _random_mesh(seed, kind):
    rng = np.random.default_rng(seed)
    if kind == "lattice soup":  # many coplanar, collinear, coincident corners
        n = int(rng.integers(4, 24))
        points = rng.integers(0, 4, (n, 3)).astype(float)
        return points, rng.integers(0, n, (int(rng.integers(2, 30)), 3))
    if kind == "near-coplanar":
        n = int(rng.integers(4, 24))
        points = rng.random((n, 3))
        points[:, 2] = rng.choice([0.0, 1e-12, -1e-12, 1e-9], n)
        return points, rng.integers(0, n, (int(rng.integers(2, 30)), 3))
    if kind == "crumpled grid":  # flat stars, folds, touching boxes
        k = int(rng.integers(3, 7))
        points, triangles = grid_sheet(k, k, lambda x, y: rng.integers(-1, 2, x.shape))
        points[:, :2] += rng.integers(-1, 2, (len(points), 2)) * rng.choice([0.5, 1])
        return points, triangles
    if kind == "shared-vertex fans":  # stars around vertex 0, some broken
        n = int(rng.integers(5, 12))
        points = rng.integers(-2, 3, (n, 3)).astype(float)
        m = int(rng.integers(3, 14))
        fan = np.column_stack(
            [np.zeros(m, int), rng.integers(1, n, m), rng.integers(1, n, m)]
        )
        return points, fan
    points, triangles = _octahedron(2)  # a closed surface, dented and doubled
    points[rng.integers(0, len(points), 3)] *= rng.choice([0.1, 0.9, 1.5, -1.0])
    extra = triangles[rng.integers(0, len(triangles), 2)]
    return points, np.vstack([triangles, extra[:, ::-1]])


KINDS = [
    "lattice soup",
    "near-coplanar",
    "crumpled grid",
    "shared-vertex fans",
    "dented sphere",
]


@settings(max_examples=30, deadline=None)
@given(st.integers(0, 2**32 - 1), st.sampled_from(KINDS), st.sampled_from([0.0, 1.0]))
def test_crossing_pairs_equal_the_narrow_phase_on_every_pair(seed, kind, offset):
    points, triangles = _random_mesh(seed, kind)
    points = points + offset * MINE_GRID
    expected = every_pair(points, triangles)
    assert crossing_pairs(points, triangles).tolist() == [list(p) for p in expected]


@pytest.mark.parametrize("crumpled", [False, True])
def test_a_crumpled_terrain_equals_the_narrow_phase_on_every_pair(crumpled):
    rng = np.random.default_rng(7)
    points, triangles = grid_sheet(
        12, 12, lambda x, y: 0.05 * (x - 6) ** 2 + 0.03 * y * y
    )
    if crumpled:
        disc = np.hypot(points[:, 0] - 6, points[:, 1] - 6) < 3
        points[disc, 0] += 1.5
        points[disc, 2] += rng.choice([-0.5, 0.5], disc.sum())
    for offset in (0.0, 1.0):
        shifted = points + offset * MINE_GRID
        found = crossing_pairs(shifted, triangles).tolist()
        assert found == [list(p) for p in every_pair(shifted, triangles)]
        assert (len(found) > 0) == crumpled
