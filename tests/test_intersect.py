"""Self-intersections: crossing_pairs on constructed meshes with the crossings
at known places, its invariances, and libigl's exact routine as a peer."""

from __future__ import annotations

import hashlib
from fractions import Fraction
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from geoml_math.geometry import _intersect
from geoml_math.geometry._intersect import crossing_pairs
from geoml_math.geometry._weld import weld_representatives
from tests._meshes import box, grid_sheet, icosphere, load_fixture, read_only, soup

REAL = sorted(
    p
    for p in (Path(__file__).parent.parent / "fixtures" / "real").iterdir()
    if p.suffix != ".md"
)
MINE_GRID = np.array([5.5e5, 6.0e6, 1.2e3])
OFFSETS = [np.zeros(3), MINE_GRID]


def pairs(points, triangles, **kw):
    return crossing_pairs(points, triangles, **kw).tolist()


def two_boxes(offset=0.0):
    """A unit box and one shifted by half a unit along the diagonal."""
    p1, t1 = box()
    p2, t2 = box((0.5, 0.5, 0.5), (1.5, 1.5, 1.5))
    return np.vstack([p1, p2]) + offset, np.vstack([t1, t2 + 8])


# Two triangles crossing like the links of a chain.
LINKS = (
    np.array(
        [[0, 0, 0], [2, 0, 0], [0, 2, 0], [0.5, 0.5, -1], [0.5, 0.5, 1], [3, 3, 0]]
    ),
    np.array([[0, 1, 2], [3, 4, 5]]),
)


# ---------------------------------------------------------------------------
# Constructed meshes
# ---------------------------------------------------------------------------


@pytest.mark.parametrize("offset", OFFSETS, ids=["origin", "mine-grid"])
def test_two_interpenetrating_boxes_cross_where_their_faces_pass(offset):
    points, triangles = two_boxes(offset)
    found = crossing_pairs(points, triangles)
    # The three faces of the first box through (1, 1, 1) meet the three of
    # the second through (0.5, 0.5, 0.5): each pair of perpendicular faces
    # (one per box) in a segment, two triangles each.
    assert found.shape == (18, 2)
    assert (found[:, 0] < 12).all() and (found[:, 1] >= 12).all()
    assert found.tolist() == sorted(found.tolist())
    assert found.tolist() == pairs(*two_boxes())


@pytest.mark.parametrize("offset", OFFSETS, ids=["origin", "mine-grid"])
def test_a_fin_through_one_triangle_of_a_square_crosses_that_triangle_only(offset):
    points = np.array(
        [
            [0, 0, 0],
            [1, 0, 0],
            [1, 1, 0],
            [0, 1, 0],
            [0.8, 0.1, -1],
            [0.8, 0.5, -1],
            [0.8, 0.3, 1],
        ]
    )
    triangles = [[0, 1, 2], [0, 2, 3], [4, 5, 6]]
    assert pairs(points + offset, triangles) == [[0, 2]]


@pytest.mark.parametrize("offset", OFFSETS, ids=["origin", "mine-grid"])
def test_two_triangles_crossing_like_chain_links(offset):
    assert pairs(LINKS[0] + offset, LINKS[1]) == [[0, 1]]


def test_sharing_a_vertex_and_crossing_elsewhere_counts():
    points = np.array([[0, 0, 0], [2, 0, 0], [0, 2, 0], [1, 1, -1], [1, 1, 1]], float)
    assert pairs(points, [[0, 1, 2], [0, 3, 4]]) == [[0, 1]]


def test_sharing_only_a_vertex_does_not_count():
    points = np.array([[0, 0, 0], [2, 0, 0], [0, 2, 0], [-1, -1, 1], [-1, 1, 1]], float)
    assert pairs(points, [[0, 1, 2], [0, 3, 4]]) == []


def test_sharing_a_vertex_with_an_edge_along_the_others_edge_counts():
    # A T-junction: the edge 0-3 runs along part of the edge 0-2.
    points = np.array([[0, 0, 0], [1, 0, 0], [0, 0, 2], [0, 0, 1], [0, 1, 1]], float)
    assert pairs(points, [[0, 1, 2], [0, 3, 4]]) == [[0, 1]]


@pytest.mark.parametrize(
    ("third", "expected"),
    [
        ((0.5, 0.5, 0.0), [[0, 1]]),  # folded flat onto the first
        ((0.5, -1.0, 0.0), []),  # a flat quad: the other side of the edge
        ((0.5, 0.5, 1.0), []),  # a hinge
        ((0.5, 0.5, -1e-12), []),  # nearly folded, but not in the plane
    ],
    ids=["folded", "flat-quad", "hinge", "nearly-folded"],
)
@pytest.mark.parametrize("offset", OFFSETS, ids=["origin", "mine-grid"])
def test_sharing_an_edge_counts_only_when_folded_onto_each_other(
    third, expected, offset
):
    points = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], third], float)
    if offset.any() and third[2] == -1e-12:
        pytest.skip("-1e-12 is below the resolution at z = 1200")
    # Either winding of the second triangle.
    for second in ([1, 0, 3], [0, 1, 3]):
        assert pairs(points + offset, [[0, 1, 2], second]) == expected


@pytest.mark.parametrize("offset", OFFSETS, ids=["origin", "mine-grid"])
def test_coplanar_overlapping_triangles_cross(offset):
    points = np.array(
        [[0, 0, 0], [2, 0, 0], [0, 2, 0], [0.5, 0.5, 0], [3, 0.5, 0], [0.5, 3, 0]],
        float,
    )
    assert pairs(points + offset, [[0, 1, 2], [3, 4, 5]]) == [[0, 1]]
    apart = points.copy()
    apart[3:, 0] += 5
    assert pairs(apart + offset, [[0, 1, 2], [3, 4, 5]]) == []


def test_one_triangle_inside_another_in_their_plane_crosses():
    points = np.array(
        [[0, 0, 0], [4, 0, 0], [0, 4, 0], [1, 1, 0], [2, 1, 0], [1, 2, 0]], float
    )
    assert pairs(points, [[0, 1, 2], [3, 4, 5]]) == [[0, 1]]


def test_a_vertex_touching_a_face_counts_and_one_ulp_above_does_not():
    z = MINE_GRID[2]
    points = np.array(
        [[0, 0, z], [4, 0, z], [0, 4, z], [1, 1, z], [2, 1, z + 1], [1, 2, z + 1]]
    )
    points[:, :2] += MINE_GRID[:2]
    triangles = [[0, 1, 2], [3, 4, 5]]
    assert pairs(points, triangles) == [[0, 1]]
    points[3, 2] = np.nextafter(z, np.inf)
    assert pairs(points, triangles) == []


def test_an_inclined_touch_at_mine_grid_coordinates_is_decided_exactly():
    # The plane x + y = const through three exactly representable points,
    # and a fourth point exactly on it (and one unit in the last place off).
    x0, y0, z0 = MINE_GRID
    points = np.array(
        [
            [x0, y0, z0],
            [x0 + 4, y0 - 4, z0],
            [x0, y0, z0 + 4],
            [x0 + 1, y0 - 1, z0 + 1],  # on the first triangle's plane, inside
            [x0 + 3, y0, z0 + 1],
            [x0 + 1, y0 + 2, z0 + 2],
        ]
    )
    triangles = [[0, 1, 2], [3, 4, 5]]
    assert pairs(points, triangles) == [[0, 1]]
    points[3, 0] = np.nextafter(points[3, 0], np.inf)  # now off, on the far side
    assert pairs(points, triangles) == []


@pytest.mark.parametrize("offset", OFFSETS, ids=["origin", "mine-grid"])
def test_two_boxes_touching_along_an_edge_do_not_cross(offset):
    p1, t1 = box()
    p2, t2 = box((1, 1, 0), (2, 2, 1))  # shares the edge x = y = 1
    points, triangles = np.vstack([p1, p2]) + offset, np.vstack([t1, t2 + 8])
    assert pairs(points, triangles) == []
    # So does the soup of the same triangles: copies weld to one vertex.
    assert pairs(*soup(points, triangles)) == []


@pytest.mark.parametrize("offset", OFFSETS, ids=["origin", "mine-grid"])
@pytest.mark.parametrize("mesh", ["box", "icosphere"])
def test_a_clean_closed_surface_has_no_crossings(mesh, offset):
    points, triangles = box() if mesh == "box" else icosphere(3)
    assert pairs(points + offset, triangles) == []
    assert pairs(*soup(points + offset, triangles)) == []


def test_copies_within_the_weld_radius_count_as_shared():
    points, triangles = soup(*box())
    points += np.random.default_rng(0).uniform(-4e-7, 4e-7, points.shape)
    assert pairs(points, triangles) == []
    # Unwelded (precision 9: copies 1e-7 apart are separate vertices) the
    # neighbours overlap or touch.
    assert len(pairs(points, triangles, precision=9)) > 0


def test_the_same_triangle_twice_crosses_in_either_winding():
    points = LINKS[0]
    assert pairs(points, [[0, 1, 2], [0, 1, 2]]) == [[0, 1]]
    assert pairs(points, [[0, 1, 2], [2, 1, 0]]) == [[0, 1]]


def test_triangles_without_area_take_part_in_no_pair():
    points = np.vstack([LINKS[0], [[0.5, 0.5, -1], [0.5, 0.5, 0], [0.5, 0.5, 1]]])
    # 2 repeats a vertex, 3 has three collinear corners; both pierce face 0.
    triangles = [[0, 1, 2], [3, 4, 5], [3, 4, 4], [6, 7, 8]]
    assert pairs(points, triangles) == [[0, 1]]


def test_empty_and_single_triangle_meshes_have_no_pairs():
    assert crossing_pairs(np.zeros((0, 3)), np.zeros((0, 3), int)).shape == (0, 2)
    assert crossing_pairs(LINKS[0], [[0, 1, 2]]).dtype == np.int64


def test_small_chunks_on_threads_give_the_same_pairs(monkeypatch):
    points, triangles = _crossing_mesh()
    sphere, faces = icosphere(2, radius=0.6, centre=(1.0, 1.0, 1.0))
    points, triangles = (
        np.vstack([points, sphere]),
        np.vstack([triangles, faces + len(points)]),
    )
    whole = pairs(points, triangles)
    assert len(whole) > 50
    monkeypatch.setattr(_intersect, "_PAIR_CHUNK", 97)
    assert pairs(points, triangles) == whole


def test_read_only_input_is_accepted_and_not_written():
    points, triangles = read_only(*two_boxes())
    assert len(pairs(points, triangles)) == 18


@pytest.mark.parametrize(
    ("kwargs", "error", "match"),
    [
        ({"points": np.zeros((3, 2))}, ValueError, "points must be a"),
        ({"triangles": [[0, 1, 9]]}, ValueError, "index vertex 9"),
        ({"precision": 1.5}, TypeError, "precision"),
    ],
)
def test_bad_input_is_named(kwargs, error, match):
    args = {"points": LINKS[0], "triangles": LINKS[1], **kwargs}
    with pytest.raises(error, match=match):
        crossing_pairs(args.pop("points"), args.pop("triangles"), **args)


# ---------------------------------------------------------------------------
# Invariances
# ---------------------------------------------------------------------------


def _crossing_mesh():
    """Two interpenetrating boxes, a folded neighbour and a piercing fin."""
    points, triangles = two_boxes()
    extra = np.array([[0.3, 0.3, 0], [0.7, 0.1, 0], [0.5, 0.5, -0.5], [0.5, 0.5, 0.5]])
    points = np.vstack([points, extra])
    n = len(points) - 4
    triangles = np.vstack([triangles, [[0, 1, n], [n + 1, n + 2, n + 3]]])
    return points, triangles


def test_the_crossing_mesh_has_crossings_of_each_kind():
    found = pairs(*_crossing_mesh())
    assert [0, 24] in found and len(found) > 18


@settings(max_examples=15, deadline=None)
@given(st.randoms(use_true_random=False))
def test_pairs_follow_a_permutation_of_triangles_and_corners(rnd):
    points, triangles = _crossing_mesh()
    expected = {tuple(p) for p in pairs(points, triangles)}
    perm = list(range(len(triangles)))
    rnd.shuffle(perm)
    perm = np.array(perm)
    shuffled = triangles[perm]
    # Turn each triangle's corners (keeping its winding) by a random amount.
    turn = np.array([rnd.randrange(3) for _ in perm])
    shuffled = np.take_along_axis(shuffled, (np.arange(3) + turn[:, None]) % 3, axis=1)
    got = {tuple(sorted(perm[p])) for p in pairs(points, shuffled)}
    assert got == expected


@settings(max_examples=15, deadline=None)
@given(st.randoms(use_true_random=False), st.booleans())
def test_pairs_do_not_depend_on_vertex_numbering_or_copies(rnd, offset):
    points, triangles = _crossing_mesh()
    points = points + (MINE_GRID if offset else 0)
    expected = pairs(points, triangles)
    order = list(range(len(points)))
    rnd.shuffle(order)
    order = np.array(order)
    relabel = np.argsort(order)  # new index of each old vertex
    assert pairs(points[order], relabel[triangles]) == expected
    assert pairs(*soup(points, triangles)) == expected


# ---------------------------------------------------------------------------
# libigl's exact routine as a peer
# ---------------------------------------------------------------------------


def _igl_pairs(points, triangles):
    """libigl's pairs on the same welded triangles (its predicates are exact;
    it does not weld, so it is given the welded indices), those without area
    left out as crossing_pairs leaves them out.  libigl has the routine from
    2.6.1 on; at the 2.6.0 floor the comparisons skip."""
    predicates = pytest.importorskip("igl.predicates")
    welded = np.take(weld_representatives(points, 6), triangles)
    keep = np.flatnonzero(_has_area(points, welded))
    _, found, _ = predicates.find_self_intersections(
        np.ascontiguousarray(points), np.ascontiguousarray(welded[keep])
    )
    found = np.sort(keep[found], axis=1)
    return {tuple(p) for p in found.tolist()}, welded


def _has_area(points, welded):
    cross = np.cross(
        points[welded[:, 1]] - points[welded[:, 0]],
        points[welded[:, 2]] - points[welded[:, 0]],
    )
    distinct = (welded[:, 0] != welded[:, 1]) & (welded[:, 1] != welded[:, 2])
    return distinct & (welded[:, 0] != welded[:, 2]) & (np.abs(cross).max(axis=1) > 0)


def _exact(v):
    return [Fraction(x) for x in v]


def _same_direction_edge(a, b):
    edges = {(a[k], a[(k + 1) % 3]) for k in range(3)}
    return any((b[k], b[(k + 1) % 3]) in edges for k in range(3))


def _edges_overlap_beyond_a_shared_vertex(points, a, b):
    """The two triangles share one vertex and an edge of one from it runs
    along an edge of the other (a T-junction), decided in exact arithmetic."""
    (v,) = set(a.tolist()) & set(b.tolist())
    pv = _exact(points[v])
    for p in set(a.tolist()) - {v}:
        for q in set(b.tolist()) - {v}:
            d1 = [x - y for x, y in zip(_exact(points[p]), pv, strict=True)]
            d2 = [x - y for x, y in zip(_exact(points[q]), pv, strict=True)]
            cross = [
                d1[1] * d2[2] - d1[2] * d2[1],
                d1[2] * d2[0] - d1[0] * d2[2],
                d1[0] * d2[1] - d1[1] * d2[0],
            ]
            if not any(cross) and sum(x * y for x, y in zip(d1, d2, strict=True)) > 0:
                return True
    return False


def _assert_agrees_with_libigl(points, triangles):
    mine = {tuple(p) for p in pairs(points, triangles)}
    theirs, welded = _igl_pairs(points, triangles)
    for i, j in sorted(theirs - mine):
        # libigl takes a shared edge for one only when the two triangles run
        # it in opposite directions; otherwise its general test reports the
        # contact along the shared edge itself.
        assert _same_direction_edge(welded[i], welded[j]), (i, j)
    for i, j in sorted(mine - theirs):
        # libigl's shared-vertex test misses contact along collinear edges.
        assert _edges_overlap_beyond_a_shared_vertex(points, welded[i], welded[j]), (
            i,
            j,
        )
    return mine, theirs


@pytest.mark.parametrize("offset", OFFSETS, ids=["origin", "mine-grid"])
@pytest.mark.parametrize(
    "build",
    [two_boxes, _crossing_mesh, lambda: LINKS, lambda: icosphere(2)],
    ids=["two-boxes", "crossing-mesh", "links", "icosphere"],
)
def test_constructed_meshes_agree_with_libigl(build, offset):
    points, triangles = build()
    mine, theirs = _assert_agrees_with_libigl(points + offset, triangles)
    assert mine == theirs


def _terrain(k=40, crumpled=True):
    """A grid sheet on a hill (1 m cells, boxes touching along the grid
    planes), with a disc pushed 1.5 m east and crumpled half a metre."""
    points, triangles = grid_sheet(
        k,
        k,
        lambda x, y: (
            10.0 * np.exp(-((x - k / 2) ** 2 + (y - k / 3) ** 2) / (0.1 * k * k))
        ),
    )
    if crumpled:
        x, y = points[:, 0].copy(), points[:, 1].copy()
        disc = np.hypot(x - k / 2, y - k / 2) < k / 5
        points[disc, 0] += 1.5
        points[disc, 2] += 0.5 * (((x + y) % 2) * 2 - 1)[disc]
    return points, triangles


@pytest.mark.parametrize("offset", OFFSETS, ids=["origin", "mine-grid"])
@pytest.mark.parametrize("crumpled", [False, True])
def test_a_terrain_grid_agrees_with_libigl(crumpled, offset):
    points, triangles = _terrain(crumpled=crumpled)
    mine, theirs = _assert_agrees_with_libigl(points + offset, triangles)
    assert mine == theirs
    assert (len(mine) > 20) == crumpled


@pytest.mark.parametrize("offset", OFFSETS, ids=["origin", "mine-grid"])
@pytest.mark.parametrize("path", REAL, ids=[p.name for p in REAL])
def test_real_fixtures_agree_with_libigl_but_where_the_definitions_differ(path, offset):
    points, triangles = load_fixture(path)
    points = points + offset - (points.min(axis=0) if offset.any() else 0)
    _assert_agrees_with_libigl(points, triangles)


# Pairs found on the fixtures (reviewed: see the two differences above), as
# (count, first 16 hex digits of the SHA-256 of the int64 pair array): those
# of the implementation before the flat-star and touching-box rejections
# (commit 2cbe8f9), which these must leave exactly as they were; the same at
# the origin and at mine-grid coordinates.
EXPECTED_PAIRS = {
    "gebco7510_49cl.stl": (1, "9f6f53004260e501"),
    "joined_tetrahedra.obj": (1, "761b59d486d929d4"),
    "not_convex.obj": (156, "caf27c4bff9d00ba"),
    "shafts_small.dxf": (51, "0a9288454e6a3a06"),
    "soup.stl": (1248, "602df5a1a63e1fc5"),
    "teapot.stl": (56, "1688da4857a7d0df"),
    "wallhole.obj": (50, "992ac18d3e826ecb"),
}
_NO_PAIRS = (0, hashlib.sha256(b"").hexdigest()[:16])


@pytest.mark.parametrize("path", REAL, ids=[p.name for p in REAL])
def test_real_fixture_counts(path):
    points, triangles = load_fixture(path)
    for shifted in (points, points + MINE_GRID - points.min(axis=0)):
        found = crossing_pairs(shifted, triangles)
        digest = hashlib.sha256(found.astype(np.int64).tobytes()).hexdigest()[:16]
        assert (len(found), digest) == EXPECTED_PAIRS.get(path.name, _NO_PAIRS)


# ---------------------------------------------------------------------------
# The budget (issue 16: 8,000 copies of one triangle cross in 32 million
# pairs, which took 42 s to find and more to list)
# ---------------------------------------------------------------------------


def _copies(n, offset=0.0):
    """``n`` copies of one triangle: each pair crosses (n (n - 1) / 2)."""
    points = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], float) + offset
    return points, np.tile([0, 1, 2], (n, 1))


@pytest.mark.parametrize("offset", OFFSETS, ids=["origin", "mine-grid"])
def test_crossing_pairs_budget_stops_past_max_pairs_with_true_pairs(
    monkeypatch, offset
):
    monkeypatch.setattr(_intersect, "_PAIR_CHUNK", 1024)  # many small chunks
    points, triangles = _copies(600, offset)  # 179,700 pairs
    found = crossing_pairs(points, triangles, max_pairs=100)
    assert 100 < found.shape[0] < 600 * 599 // 2
    # every row is a crossing pair (all are here), once, i < j, sorted
    assert (found[:, 0] < found[:, 1]).all()
    assert (found >= 0).all() and (found < 600).all()
    assert np.unique(found, axis=0).tolist() == found.tolist()


@pytest.mark.parametrize("offset", OFFSETS, ids=["origin", "mine-grid"])
def test_crossing_pairs_twins_cross_in_either_winding_and_welded(offset):
    """Twins are accepted before the narrow phase: the same answer."""
    points = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1e-8, 0, 0]]) + offset
    tri = [[0, 1, 2], [2, 1, 0], [3, 1, 2], [1, 0, 2]]
    assert pairs(points, tri) == [[0, 1], [0, 2], [0, 3], [1, 2], [1, 3], [2, 3]]
    # unwelded (precision 9), 3 is its own vertex: [3, 1, 2] shares an edge
    # with the others and lies folded onto them in their plane
    assert pairs(points, tri, precision=9) == pairs(points, tri)


def test_crossing_pairs_budget_not_reached_gives_every_pair():
    points, triangles = _copies(40)
    every = crossing_pairs(points, triangles)
    assert every.shape[0] == 40 * 39 // 2
    for budget in (every.shape[0], every.shape[0] + 1, 10**9):
        np.testing.assert_array_equal(
            crossing_pairs(points, triangles, max_pairs=budget), every
        )
    # one short of the count: more than the budget come back, a lower bound
    assert crossing_pairs(points, triangles, max_pairs=779).shape[0] > 779


def test_crossing_pairs_budget_of_zero_stops_at_the_first_found():
    assert pairs(*LINKS, max_pairs=0) == [[0, 1]]
    assert pairs(*box(), max_pairs=0) == []


@pytest.mark.parametrize(
    ("value", "error"),
    [(-1, ValueError), (1.5, TypeError), (True, TypeError), ("10", TypeError)],
)
def test_crossing_pairs_budget_refuses_what_is_not_a_count(value, error):
    with pytest.raises(error, match="max_pairs"):
        crossing_pairs(*LINKS, max_pairs=value)
