"""drop_degenerate_faces and split_touching_edges.

Edge counts, pieces and volumes are computed here independently, in a few
NumPy lines, so that the repairs are not judged by code they share.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from geoml_math.geometry import drop_degenerate_faces, split_touching_edges, weld
from tests._meshes import box, grid_sheet, icosphere, read_only, soup

OFFSET = np.array([6e6, 6e6, 1e3])
REAL = Path(__file__).resolve().parents[1] / "fixtures" / "real"


# --------------------------------------------------------------------------
# Independent measures
# --------------------------------------------------------------------------
def counts_on_indices(triangles):
    """(open, reversed) edges of triangles taken as indexed: no welding."""
    t = np.asarray(triangles, dtype=np.int64).reshape(-1, 3)
    src, dst = t.reshape(-1), np.roll(t, -1, axis=1).reshape(-1)
    und = np.unique(np.sort(np.column_stack([src, dst]), axis=1), axis=0,
                    return_counts=True)[1]  # fmt: skip
    dire = np.unique(np.column_stack([src, dst]), axis=0, return_counts=True)[1]
    return int((und == 1).sum()), int((dire > 1).sum())


def welded_counts(points, triangles):
    """(open, reversed) edges after welding (geoml_math.weld)."""
    return counts_on_indices(weld(points, triangles)[1])


def pieces_on_indices(triangles):
    """Label triangles by pieces connected through shared vertex indices."""
    t = np.asarray(triangles, dtype=np.int64)
    m = len(t)
    n = int(t.max()) + 1
    rows = np.repeat(np.arange(m), 3)
    graph = coo_matrix((np.ones(3 * m), (rows, m + t.reshape(-1))),
                       shape=(m + n, m + n))  # fmt: skip
    _, label = connected_components(graph, directed=False)
    _, label = np.unique(label[:m], return_inverse=True)
    return label


def volume(points, triangles):
    p = np.asarray(points, dtype=float)
    t = np.asarray(triangles)
    q = p - p[t.reshape(-1)].mean(axis=0)
    return float(
        np.einsum("ij,ij->i", q[t[:, 0]], np.cross(q[t[:, 1]], q[t[:, 2]])).sum() / 6
    )


def welded_triples(points, triangles):
    """Sorted multiset of the welded vertex sets of the triangles."""
    _, t = weld(points, triangles)
    s = np.sort(t, axis=1)
    return s[np.lexsort(s.T[::-1])]


def is_subsequence(sub, seq):
    it = iter(map(tuple, np.asarray(seq)))
    return all(any(row == x for x in it) for row in map(tuple, np.asarray(sub)))


def cube_grid(n):
    """A closed, outward cube [0, n]^3 with each face an n x n grid of quads."""
    p, t = grid_sheet(n + 1, n + 1)  # z = 0, wound +z
    x, y = p[:, 0], p[:, 1]
    zero, full = np.zeros_like(x), np.full_like(x, n)
    faces = [
        (np.column_stack([x, y, full]), t),  # top, +z
        (np.column_stack([y, x, zero]), t),  # bottom, -z (x, y swapped)
        (np.column_stack([x, zero, y]), t),  # front, -y
        (np.column_stack([x, full, y]), t[:, ::-1]),  # back, +y
        (np.column_stack([full, x, y]), t),  # right, +x
        (np.column_stack([zero, y, x]), t),  # left, -x
    ]
    pts = np.vstack([f[0] for f in faces])
    tri = np.vstack([f[1] + i * len(p) for i, f in enumerate(faces)])
    return weld(pts, tri)


def fin(points, a, b, tip):
    """A zero-thickness fin on edge (a, b): a triangle and its reverse."""
    k = len(points)
    return np.vstack([points, [tip]]), np.array([[a, b, k], [b, a, k]])


# --------------------------------------------------------------------------
# The meshes the helpers and tests stand on
# --------------------------------------------------------------------------
def test_the_box_and_grid_cube_are_closed_consistent_and_outward():
    for p, t in (box(), cube_grid(4)):
        assert welded_counts(p, t) == (0, 0)
        assert volume(p, t) > 0
    assert volume(*cube_grid(4)) == pytest.approx(64.0)


def test_counts_on_indices_sees_an_open_and_a_reversed_edge():
    p, t = box()
    assert counts_on_indices(t[1:]) == (3, 0)
    assert counts_on_indices(np.vstack([t[:1, ::-1], t[1:]])) == (0, 3)


# --------------------------------------------------------------------------
# drop_degenerate_faces
# --------------------------------------------------------------------------
@pytest.mark.parametrize("where", ["hanging off an edge", "lying on a face"])
def test_a_zero_thickness_flap_is_dropped_whole(where):
    p, t = box()
    if where == "hanging off an edge":
        p2, flap = fin(p, 0, 1, [0.5, -1.0, 0.0])
    else:  # on the bottom face, across the diagonal the box does not use
        p2, flap = p, np.array([[0, 1, 3], [0, 3, 1]])
    tri = np.vstack([t[:5], flap, t[5:]])
    out_p, out_t = drop_degenerate_faces(p2, tri)
    np.testing.assert_array_equal(out_t, t)
    assert welded_counts(out_p, out_t) == (0, 0)


def test_a_flap_kept_once_as_trimesh_keeps_it_would_open_the_surface():
    # Why copies are not simply deduplicated: trimesh's unique_faces keeps one
    # copy of the fin, which leaves two open edges and a non-manifold edge.
    trimesh = pytest.importorskip("trimesh")
    p, t = box()
    p2, flap = fin(p, 0, 1, [0.5, -1.0, 0.0])
    tri = np.vstack([t, flap])
    mesh = trimesh.Trimesh(p2, tri, process=False)
    assert counts_on_indices(tri[mesh.unique_faces()])[0] == 2
    assert counts_on_indices(drop_degenerate_faces(p2, tri)[1]) == (0, 0)


@pytest.mark.parametrize("copy", ["same way round", "reversed"])
def test_a_wall_recorded_twice_keeps_one_copy_and_no_open_edge(copy):
    p, t = box()
    wall = t[8:10] if copy == "same way round" else t[8:10, ::-1]
    out_p, out_t = drop_degenerate_faces(p, np.vstack([t, wall]))
    np.testing.assert_array_equal(out_t, t)
    assert welded_counts(out_p, out_t) == (0, 0)


def test_the_first_input_copy_of_a_twin_group_is_the_one_given_back():
    p, t = box()
    tri = np.vstack([t[:8], t[8:9, [1, 2, 0]], t[8:]])  # a rotated copy first
    out = drop_degenerate_faces(p, tri)[1]
    np.testing.assert_array_equal(out, np.vstack([t[:8], t[8:9, [1, 2, 0]], t[9:]]))


def test_a_wall_recorded_three_times_keeps_one_copy():
    p, t = box()
    out = drop_degenerate_faces(p, np.vstack([t, t[2:4], t[2:4, ::-1]]))[1]
    np.testing.assert_array_equal(out, t)


@pytest.mark.parametrize("width", [1, 3, 5])
@pytest.mark.parametrize("copy", ["same way round", "reversed"])
def test_a_doubled_patch_several_faces_wide_comes_back_without_a_hole(width, copy):
    p, t = cube_grid(9)
    centre = p[t].mean(axis=1)
    lo, hi = (9 - width) / 2, (9 + width) / 2
    patch = np.flatnonzero(
        (centre[:, 2] == 9)
        & (centre[:, 0] > lo) & (centre[:, 0] < hi)
        & (centre[:, 1] > lo) & (centre[:, 1] < hi)
    )  # fmt: skip
    assert len(patch) == 2 * width**2
    doubled = t[patch] if copy == "same way round" else t[patch, ::-1]
    out_p, out_t = drop_degenerate_faces(p, np.vstack([t, doubled]))
    np.testing.assert_array_equal(out_t, t)
    assert welded_counts(out_p, out_t) == (0, 0)


def test_two_boxes_sharing_a_face_lose_the_wall_between_them():
    a, ta = box()
    b, tb = a * [-1, 1, 1] + [2, 0, 0], ta[:, ::-1]  # A mirrored in x = 1
    p, t = np.vstack([a, b]), np.vstack([ta, tb + 8])
    assert welded_counts(p, t) == (0, 10)  # every edge of the wall, twice
    out_p, out_t = drop_degenerate_faces(p, t)
    assert len(out_t) == 20
    assert welded_counts(out_p, out_t) == (0, 0)
    assert volume(out_p, out_t) == pytest.approx(2.0)


def test_a_doubled_closed_shell_is_all_twins_and_goes_entirely():
    # No face is single, so no edge is ever left on exactly one face.
    p, t = box()
    assert len(drop_degenerate_faces(p, np.vstack([t, t[:, ::-1]]))[1]) == 0


def test_two_corners_on_one_welded_vertex_make_a_face_degenerate():
    p, t = box()
    p2 = np.vstack([p, p[1] + [4e-7, 0, 0]])  # welds to vertex 1 at precision 6
    tri = np.vstack([t, [[1, 8, 5]], [[0, 0, 4]]])
    np.testing.assert_array_equal(drop_degenerate_faces(p2, tri)[1], t)
    # At a finer precision the two are distinct places and the sliver stays.
    assert len(drop_degenerate_faces(p2, tri, precision=9)[1]) == 13


def test_collinear_but_distinct_corners_stay_where_trimesh_drops_them():
    trimesh = pytest.importorskip("trimesh")
    p = np.array([[0, 0, 0], [1, 0, 0], [2, 0, 0], [0, 1, 0]], dtype=float)
    tri = np.array([[0, 1, 2], [0, 2, 3]])
    np.testing.assert_array_equal(drop_degenerate_faces(p, tri)[1], tri)
    mesh = trimesh.Trimesh(p, tri, process=False)
    assert mesh.nondegenerate_faces().tolist() == [False, True]


def test_points_come_back_untouched_as_the_very_array():
    p, t = box()
    p2, flap = fin(p, 0, 1, [0.5, -1.0, 0.0])
    before = p2.copy()
    out_p, _ = drop_degenerate_faces(p2, np.vstack([t, flap]))
    assert out_p is p2
    np.testing.assert_array_equal(out_p, before)


def test_unwelded_input_is_judged_welded_and_answered_on_its_own_indices():
    p, t = box()
    sp, stri = soup(p, np.vstack([t, t[8:10]]))  # every corner its own vertex
    out_p, out_t = drop_degenerate_faces(sp, stri)
    assert out_p is sp
    np.testing.assert_array_equal(out_t, stri[:12])
    assert counts_on_indices(out_t)[0] == 36  # still unwelded: all open
    assert welded_counts(out_p, out_t) == (0, 0)


def test_unused_vertices_stay_in_place():
    p, t = box()
    p2, flap = fin(p, 0, 1, [0.5, -1.0, 0.0])
    out_p, out_t = drop_degenerate_faces(p2, np.vstack([t, flap]))
    assert len(out_p) == 9 and out_t.max() == 7


def test_a_level_set_pinched_at_a_cell_corner_reads_closed_and_consistent():
    measure = pytest.importorskip("skimage.measure")
    x, y, z = np.mgrid[-10:11, -10:11, -10:11].astype(float)
    # Two spheres of radius 5 touching at the grid node (0, 0, 0).
    field = (
        np.minimum(
            np.sqrt((x - 5) ** 2 + y**2 + z**2), np.sqrt((x + 5) ** 2 + y**2 + z**2)
        )
        - 5.0
    )
    verts, faces, _, _ = measure.marching_cubes(field, 0.0)
    verts = verts.astype(float)
    before = welded_counts(verts, faces)
    assert before[1] > 0  # the pinch's slivers read as a winding failure
    out_p, out_t = drop_degenerate_faces(verts, faces)
    assert out_p is verts
    assert len(out_t) < len(faces)
    assert welded_counts(out_p, out_t) == (0, 0)
    assert volume(out_p, out_t) == pytest.approx(volume(verts, faces), rel=1e-12)


@st.composite
def doubled_spheres(draw):
    """An icosphere with faces recorded again, anywhere, either way round."""
    p, t = icosphere(1)
    m = len(t)
    doubled = draw(st.lists(st.integers(0, m - 1), min_size=1, max_size=m - 1,
                            unique=True))  # fmt: skip
    flip = draw(st.lists(st.booleans(), min_size=len(doubled),
                         max_size=len(doubled)))  # fmt: skip
    copies = np.where(np.array(flip)[:, None], t[doubled, ::-1], t[doubled])
    tri = np.vstack([t, copies])
    perm = draw(st.permutations(range(len(tri))))
    return p, tri[list(perm)]


@given(doubled_spheres())
def test_doubled_faces_of_a_closed_surface_match_trimesh_unique_faces(mesh):
    trimesh = pytest.importorskip("trimesh")
    p, tri = mesh
    keep = trimesh.Trimesh(p, tri, process=False).unique_faces()
    np.testing.assert_array_equal(drop_degenerate_faces(p, tri)[1], tri[keep])


@st.composite
def dirty_boxes(draw):
    """A box with fins, doubled walls and degenerate slivers, shuffled."""
    p, t = box()
    parts = [t]
    pts = [p]
    k = 8
    for a, b in draw(st.lists(st.sampled_from([(0, 1), (1, 2), (2, 6), (4, 7)]),
                              max_size=3)):  # fmt: skip
        pts.append([(p[a] + p[b]) / 2 + [0.3, -1.1, 0.7]])
        parts.append(np.array([[a, b, k], [b, a, k]]))
        k += 1
    walls = draw(st.lists(st.integers(0, 11), max_size=4, unique=True))
    parts.append(t[walls, ::-1])
    parts.append(np.array(draw(st.lists(st.sampled_from([[0, 0, 1], [3, 5, 3],
                                                         [6, 6, 6]]),
                                        max_size=3))).reshape(-1, 3))  # fmt: skip
    tri = np.vstack(parts).astype(np.int64)
    perm = np.array(draw(st.permutations(range(len(tri)))), dtype=np.int64)
    return np.vstack(pts), tri, perm


@given(dirty_boxes())
def test_dropping_is_unchanged_by_triangle_order_but_for_order(mesh):
    p, tri, perm = mesh
    ref_t = drop_degenerate_faces(p, tri)[1]
    out_t = drop_degenerate_faces(p, tri[perm])[1]
    np.testing.assert_array_equal(welded_triples(p, out_t), welded_triples(p, ref_t))
    assert is_subsequence(out_t, tri[perm])


def test_a_fin_on_the_rim_of_a_doubled_wall_comes_back_with_the_wall():
    # The rule of CONVENTIONS.md, followed to the letter: with the wall's
    # copies waiting, the fin's base edge is on one face of the surface as it
    # stands, so the same pass gives back both the wall and the fin.
    p, t = box()
    p2, flap = fin(p, 0, 1, [0.5, -1.0, 0.0])
    tri = np.vstack([t, flap, t[:1, ::-1]])
    out_t = drop_degenerate_faces(p2, tri)[1]
    np.testing.assert_array_equal(out_t, tri[:13])
    # Without the doubled wall the fin goes whole.
    np.testing.assert_array_equal(drop_degenerate_faces(p2, tri[:14])[1], t)


@given(dirty_boxes(), st.randoms(use_true_random=False))
def test_dropping_is_unchanged_by_vertex_relabelling(mesh, rnd):
    p, tri, _ = mesh
    new_of_old = np.array(rnd.sample(range(len(p)), len(p)))
    relabelled = np.empty_like(p)
    relabelled[new_of_old] = p
    out_t = drop_degenerate_faces(relabelled, new_of_old[tri])[1]
    np.testing.assert_array_equal(out_t, new_of_old[drop_degenerate_faces(p, tri)[1]])


@given(dirty_boxes())
def test_dropping_is_unchanged_by_a_mine_grid_offset(mesh):
    p, tri, _ = mesh
    np.testing.assert_array_equal(
        drop_degenerate_faces(p + OFFSET, tri)[1], drop_degenerate_faces(p, tri)[1]
    )


def test_the_twin_key_for_meshes_too_large_to_pack_finds_the_same_twins(
    monkeypatch,
):
    from geoml_math.geometry import _repair

    p, t = cube_grid(6)
    p2, flap = fin(p, int(t[0, 0]), int(t[0, 1]), [-1.0, -1.0, -1.0])
    tri = np.vstack([t, t[40:60, ::-1], flap, [[3, 3, 4]], t[7:9]])
    ref = drop_degenerate_faces(p2, tri)[1]
    monkeypatch.setattr(_repair, "_TRIPLE_KEY_LIMIT", 0)
    np.testing.assert_array_equal(drop_degenerate_faces(p2, tri)[1], ref)
    np.testing.assert_array_equal(ref, t)


def test_drop_degenerate_faces_accepts_read_only_inputs_and_leaves_them():
    p, t = box()
    p2, flap = fin(p, 0, 1, [0.5, -1.0, 0.0])
    rp, rt = read_only(p2, np.vstack([t, flap]))
    out_p, out_t = drop_degenerate_faces(rp, rt)
    np.testing.assert_array_equal(out_t, t)
    np.testing.assert_array_equal(rt[12:], flap)


def test_drop_degenerate_faces_of_no_triangles_is_no_triangles():
    p, _ = box()
    out_p, out_t = drop_degenerate_faces(p, np.zeros((0, 3), dtype=np.int64))
    assert out_p is p and out_t.shape == (0, 3)


# --------------------------------------------------------------------------
# split_touching_edges
# --------------------------------------------------------------------------
def two_cubes(shift=(1.0, 1.0, 0.0), second_inward=False, first_inward=False):
    a, ta = box()
    b, tb = box(np.array(shift), np.array(shift) + 1)
    ta = ta[:, ::-1] if first_inward else ta
    tb = tb[:, ::-1] if second_inward else tb
    return np.vstack([a, b]), np.vstack([ta, tb + 8])


def test_two_cubes_sharing_one_edge_share_it_on_four_alternating_triangles():
    p, t = two_cubes()
    _, wt = weld(p, t)
    assert counts_on_indices(wt) == (0, 2)  # the edge walked twice each way
    assert len(np.unique(wt)) == 14


def test_two_cubes_sharing_one_edge_become_two_closed_pieces_of_volume_one():
    p, t = two_cubes()
    out_p, out_t = split_touching_edges(p, t)
    label = pieces_on_indices(out_t)
    assert label.max() + 1 == 2
    for k in range(2):
        piece = out_t[label == k]
        assert counts_on_indices(piece) == (0, 0)
        assert volume(out_p, piece) == pytest.approx(1.0, rel=1e-12)
    assert counts_on_indices(out_t) == (0, 0)


def test_split_returns_the_welded_vertices_then_copies_sitting_on_them():
    p, t = two_cubes()
    wp, wt = weld(p, t)
    out_p, out_t = split_touching_edges(p, t)
    np.testing.assert_array_equal(out_p[: len(wp)], wp)
    assert len(out_p) == len(wp) + 2
    # The copies sit exactly on the shared edge's ends, in ascending order.
    ends = [int(np.flatnonzero((wp == c).all(axis=1))[0]) for c in out_p[len(wp) :]]
    assert np.array_equal(wp[ends], [[1, 1, 0], [1, 1, 1]])
    assert ends == sorted(ends)
    # Triangle order kept: every triangle still has its own corners.
    np.testing.assert_array_equal(out_p[out_t], p[t])


@pytest.mark.parametrize("first", ["cube at the origin", "shifted cube"])
def test_the_piece_with_the_lowest_triangle_keeps_the_original_vertices(first):
    p, t = two_cubes()
    if first == "shifted cube":
        t = np.vstack([t[12:], t[:12]])
    g = len(weld(p, t)[0])
    out_p, out_t = split_touching_edges(p, t)
    assert out_t[:12].max() < g  # the piece holding triangle 0 keeps them
    copies = np.unique(out_t[12:][out_t[12:] >= g])
    np.testing.assert_array_equal(copies, [g, g + 1])  # the other gets both


def test_pieces_after_splitting_share_no_vertex_and_can_be_moved_apart():
    p, t = two_cubes()
    out_p, out_t = split_touching_edges(p, t)
    label = pieces_on_indices(out_t)
    used = [np.unique(out_t[label == k]) for k in range(2)]
    assert len(np.intersect1d(*used)) == 0
    moved = out_p.copy()
    moved[used[1]] += [1e-3, 0, 0]
    assert welded_counts(moved, out_t) == (0, 0)


def test_moved_apart_pieces_read_as_two_closed_components_to_the_library():
    from geoml_math.geometry import components, edge_defects

    p, t = two_cubes()
    assert edge_defects(p, t) == (0, 2)
    out_p, out_t = split_touching_edges(p, t)
    label = pieces_on_indices(out_t)
    moved = out_p.copy()
    moved[np.unique(out_t[label == 1])] += [0.0, 0.0, 1e-3]
    count, _ = components(moved, out_t)
    assert count == 2
    assert edge_defects(moved, out_t) == (0, 0)


def test_a_body_touching_an_end_of_a_split_edge_alone_gets_its_own_copy_there():
    p, t = two_cubes()
    # A small tetrahedron in the cell x > 1, y < 1, z > 1 with one corner on
    # the shared edge's top end (1, 1, 1): it touches both cubes only there.
    tet = np.array([[1, 1, 1], [1.5, 0.5, 1.2], [1.2, 0.5, 1.5], [1.5, 0.8, 1.5]])
    tt = np.array([[0, 1, 2], [0, 2, 3], [0, 3, 1], [1, 3, 2]]) + 16
    if volume(tet, tt - 16) < 0:
        tt = tt[:, ::-1]
    p2, t2 = np.vstack([p, tet]), np.vstack([t, tt])
    out_p, out_t = split_touching_edges(p2, t2)
    assert len(out_p) == 14 + 3 + 3  # welded, tetrahedron's own, copies
    copied = out_p[17:]
    assert (copied == [1, 1, 1]).all(axis=1).sum() == 2
    assert (copied == [1, 1, 0]).all(axis=1).sum() == 1
    assert pieces_on_indices(out_t).max() + 1 == 3


def test_split_touching_edges_of_no_triangles_returns_them():
    p, _ = box()
    empty = np.zeros((0, 3), dtype=np.int64)
    out = split_touching_edges(p, empty)
    assert out[0] is p and out[1] is empty


def test_an_unwelded_pair_of_cubes_is_split_as_if_welded():
    p, t = two_cubes()
    sp, stri = soup(p, t)
    out_p, out_t = split_touching_edges(sp, stri)
    assert len(out_p) == 16
    assert pieces_on_indices(out_t).max() + 1 == 2
    assert counts_on_indices(out_t) == (0, 0)


def test_cubes_touching_along_an_edge_at_mine_grid_coordinates_split_the_same():
    p, t = two_cubes()
    ref_p, ref_t = split_touching_edges(p, t)
    out_p, out_t = split_touching_edges(p + OFFSET, t)
    np.testing.assert_array_equal(out_t, ref_t)
    np.testing.assert_array_equal(out_p, ref_p + OFFSET)


def test_two_cubes_sharing_a_single_vertex_only_come_back_as_given():
    p, t = two_cubes(shift=(1.0, 1.0, 1.0))
    out = split_touching_edges(p, t)
    assert out[0] is p and out[1] is t


def test_nothing_to_split_returns_the_very_arrays_given():
    p, t = icosphere(2)
    out = split_touching_edges(p, t)
    assert out[0] is p and out[1] is t


def test_nothing_to_split_in_lists_returns_equal_arrays():
    p, t = box()
    out_p, out_t = split_touching_edges(p.tolist(), t.tolist())
    np.testing.assert_array_equal(out_p, p)
    np.testing.assert_array_equal(out_t, t)


@pytest.mark.parametrize("inward", ["first", "second"])
def test_four_triangles_that_do_not_alternate_are_left(inward):
    p, t = two_cubes(first_inward=inward == "first", second_inward=inward == "second")
    out = split_touching_edges(p, t)
    assert out[0] is p and out[1] is t


def test_four_sheets_on_one_edge_walking_it_the_same_way_are_left():
    p = np.array([[0, 0, 0], [0, 0, 1], [1, 0, 0], [0, 1, 0], [-1, 0, 0],
                  [0, -1, 0]], dtype=float)  # fmt: skip
    t = np.array([[0, 1, 2], [0, 1, 3], [0, 1, 4], [0, 1, 5]])
    out = split_touching_edges(p, t)
    assert out[0] is p and out[1] is t


@pytest.mark.parametrize("extra", [1, 3])
def test_an_edge_on_three_or_six_triangles_is_left(extra):
    p, t = box()
    tips = [[0.5, -1.0, -0.5], [0.5, -1.0, 0.5], [0.5, -0.5, -1.0]][:extra]
    p2 = np.vstack([p, tips])
    fins = np.array([[0, 1, 8 + k] if k % 2 else [1, 0, 8 + k] for k in range(extra)])
    out = split_touching_edges(p2, np.vstack([t, fins]))
    assert out[0] is p2


def test_four_alternating_sheets_are_paired_across_the_wedges_behind_them():
    # Four half-planes on the z axis at 0, 90, 180 and 270 degrees walking
    # it up, down, up, down: a backward one pairs with the next one
    # counter-clockwise.
    p = np.array([[0, 0, 0], [0, 0, 1], [1, 0, 0], [0, 1, 0], [-1, 0, 0],
                  [0, -1, 0]], dtype=float)  # fmt: skip
    t = np.array([[0, 1, 2], [1, 0, 3], [0, 1, 4], [1, 0, 5]])
    out_p, out_t = split_touching_edges(p, t)
    label = pieces_on_indices(out_t)
    assert label[1] == label[2] and label[3] == label[0] and label[0] != label[1]
    assert len(out_p) == 8


def test_cubes_wound_inward_pair_across_the_outside_and_are_not_split():
    # Their winding calls the space between them inside: each triangle pairs
    # with the other cube's, the fan at each end of the edge is one piece,
    # and there is no copy to make.
    p, t = two_cubes(first_inward=True, second_inward=True)
    out = split_touching_edges(p, t)
    assert out[0] is p and out[1] is t


def cubes_sharing_a_face(same_diagonal=True, offset=(0.0, 0.0, 0.0)):
    """Two unit cubes on the face x = 1, each with its own copy of it, wound
    oppositely (both outward); with ``same_diagonal`` the copies are
    triangulated alike (coincident triangles), else across each other."""
    a, ta = box()
    b, tb = box((1.0, 0.0, 0.0), (2.0, 1.0, 1.0))
    if same_diagonal:  # the left face (x = 1) split along (1,0,0)-(1,1,1)
        tb = tb.copy()
        tb[10:] = [[0, 4, 7], [0, 7, 3]]
    return np.vstack([a, b]) + offset, np.vstack([ta, tb + 8])


@pytest.mark.parametrize("same_diagonal", [True, False])
@pytest.mark.parametrize("offset", [(0.0, 0.0, 0.0), tuple(OFFSET)])
def test_two_cubes_sharing_a_face_come_back_as_the_very_arrays_given(
    same_diagonal, offset
):
    # Nothing alternates around the square's edges (two of the four
    # triangles on each coincide), so nothing is split, welded or reordered.
    p, t = cubes_sharing_a_face(same_diagonal, offset)
    assert volume(p, t[:12]) == pytest.approx(1.0)
    assert volume(p, t[12:]) == pytest.approx(1.0)
    out = split_touching_edges(p, t)
    assert out[0] is p and out[1] is t


def test_coincident_faces_within_rounding_are_a_tie_too():
    p, t = cubes_sharing_a_face(True, tuple(OFFSET))
    p = p.copy()
    p[8:] += 1e-9 * np.random.default_rng(1).standard_normal((8, 3))  # welds
    out = split_touching_edges(p, t)
    assert out[0] is p and out[1] is t


@settings(max_examples=30, deadline=None)
@given(st.randoms(use_true_random=False), st.booleans())
def test_a_tie_never_splits_and_the_split_never_depends_on_face_order(rnd, offset):
    # Cubes A and B share a face (coincident copies: a tie on every edge of
    # it); C touches B along the edge x = 2, y = 1: that edge alternates.
    p, t = cubes_sharing_a_face(True)
    c, tc = box((2.0, 1.0, 0.0), (3.0, 2.0, 1.0))
    p, t = np.vstack([p, c]), np.vstack([t, tc + 16])
    if offset:
        p = p + OFFSET
    perm = np.array(rnd.sample(range(len(t)), len(t)))
    ref_p, ref_t = split_touching_edges(p, t)
    out_p, out_t = split_touching_edges(p, t[perm])
    g = len(weld(p, t)[0])
    assert len(ref_p) == len(out_p) == g + 2  # the ends of B and C's edge
    np.testing.assert_array_equal(ref_p[g:] - (OFFSET if offset else 0),
                                  [[2, 1, 0], [2, 1, 1]])  # fmt: skip
    ref_t = ref_t[perm]
    pairs = np.unique(np.column_stack([ref_t.reshape(-1), out_t.reshape(-1)]), axis=0)
    assert len(np.unique(pairs[:, 0])) == len(pairs) == len(np.unique(pairs[:, 1]))
    np.testing.assert_array_equal(ref_p[pairs[:, 0]], out_p[pairs[:, 1]])
    # C comes apart from A and B; A and B stay as one piece (no vertex copied
    # on their shared square).
    label = pieces_on_indices(out_t)
    c_rows = np.flatnonzero(perm >= 24)
    assert len(np.intersect1d(out_t[c_rows], np.delete(out_t, c_rows, axis=0))) == 0
    assert len(np.unique(label)) == 2


def test_split_touching_edges_accepts_read_only_inputs():
    p, t = two_cubes()
    rp, rt = read_only(p, t)
    out_p, out_t = split_touching_edges(rp, rt)
    assert pieces_on_indices(out_t).max() + 1 == 2
    np.testing.assert_array_equal(rt, t)


# Checkerboard cells touch only along edges: one cube per piece after splitting.
_CELLS = [(i, j, k) for i in range(3) for j in range(3) for k in range(2)
          if (i + j + k) % 2 == 0]  # fmt: skip


def checkerboard(cells):
    parts = [box(c, np.add(c, 1)) for c in cells]
    p = np.vstack([q for q, _ in parts])
    t = np.vstack([tt + 8 * i for i, (_, tt) in enumerate(parts)])
    return p, t


@given(
    st.lists(st.sampled_from(_CELLS), min_size=2, unique=True),
    st.randoms(use_true_random=False),
    st.booleans(),
)
def test_cubes_touching_along_edges_come_apart_into_closed_unit_pieces(
    cells, rnd, offset
):
    p, t = checkerboard(cells)
    perm = np.array(rnd.sample(range(len(t)), len(t)))
    t = t[perm]
    if offset:
        p = p + OFFSET
    out_p, out_t = split_touching_edges(p, t)
    label = pieces_on_indices(out_t)
    assert label.max() + 1 == len(cells)
    for k in range(len(cells)):
        piece = out_t[label == k]
        assert len(piece) == 12
        assert counts_on_indices(piece) == (0, 0)
        assert volume(out_p, piece) == pytest.approx(1.0, rel=1e-9)
    np.testing.assert_array_equal(out_p[out_t], p[t])


@given(
    st.lists(st.sampled_from(_CELLS), min_size=2, unique=True),
    st.randoms(use_true_random=False),
)
def test_splitting_is_unchanged_by_triangle_order_but_for_labels(cells, rnd):
    p, t = checkerboard(cells)
    perm = np.array(rnd.sample(range(len(t)), len(t)))
    ref_p, ref_t = split_touching_edges(p, t)
    out_p, out_t = split_touching_edges(p, t[perm])
    ref_t = ref_t[perm]
    assert len(out_p) == len(ref_p)
    # A one-to-one relabelling of vertices takes one answer to the other.
    pairs = np.unique(np.column_stack([ref_t.reshape(-1), out_t.reshape(-1)]), axis=0)
    assert len(np.unique(pairs[:, 0])) == len(pairs) == len(np.unique(pairs[:, 1]))
    np.testing.assert_array_equal(ref_p[pairs[:, 0]], out_p[pairs[:, 1]])


# --------------------------------------------------------------------------
# Bad input, for both
# --------------------------------------------------------------------------
REPAIRS = [drop_degenerate_faces, split_touching_edges]
_P, _T = box()


@pytest.mark.parametrize("repair", REPAIRS)
@pytest.mark.parametrize(
    ("points", "triangles", "error", "match"),
    [
        (_P[:, :2], _T, ValueError, r"points must be a \(n, 3\).*\(8, 2\)"),
        (np.where(np.arange(24).reshape(8, 3) == 4, np.nan, _P), _T, ValueError,
         "points must be finite.*row 1"),
        (_P, _T + 1, ValueError, "index vertex 8 but points has 8 rows"),
        (_P, _T - 1, ValueError, "negative index -1"),
        (_P, _T.astype(float), TypeError, "integer vertex indices"),
        (_P, _T[:, :2], ValueError, r"triangles must be an \(m, 3\)"),
        ("points", _T, TypeError, "points must be array-like"),
    ],
)  # fmt: skip
def test_bad_input_is_refused_naming_the_argument(
    repair, points, triangles, error, match
):
    with pytest.raises(error, match=match):
        repair(points, triangles)


@pytest.mark.parametrize("repair", REPAIRS)
@pytest.mark.parametrize("precision", [6.0, "6", True])
def test_a_precision_that_is_not_an_integer_is_a_type_error(repair, precision):
    with pytest.raises(TypeError, match="precision must be an integer"):
        repair(_P, _T, precision=precision)


# --------------------------------------------------------------------------
# Real files (fixtures/real, sources in SOURCES.md), read with trimesh as
# stored (process=False: every corner its own vertex where the format says so)
# --------------------------------------------------------------------------
def load_real(name):
    trimesh = pytest.importorskip("trimesh")
    mesh = trimesh.load(REAL / name, process=False, force="mesh")
    return np.asarray(mesh.vertices, dtype=float), np.asarray(mesh.faces)


def test_shared_stl_two_cubes_on_one_edge_split_into_two_unit_bodies():
    p, t = load_real("shared.STL")
    assert welded_counts(p, t) == (0, 2)
    out_p, out_t = split_touching_edges(*drop_degenerate_faces(p, t))
    label = pieces_on_indices(out_t)
    assert len(out_p) == 16 and label.max() + 1 == 2
    for k in range(2):
        assert counts_on_indices(out_t[label == k]) == (0, 0)
        assert volume(out_p, out_t[label == k]) == pytest.approx(1.0, rel=1e-9)


def test_joined_tetrahedra_lose_their_shared_base_and_read_as_one_body():
    # Two tetrahedra on one base, listed once per tetrahedron either way round.
    p, t = load_real("joined_tetrahedra.obj")
    assert welded_counts(p, t) == (0, 6)
    out_p, out_t = drop_degenerate_faces(p, t)
    assert len(out_t) == 6
    assert welded_counts(out_p, out_t) == (0, 0)
    assert volume(out_p, out_t) == pytest.approx(volume(p, t), rel=1e-12)


def test_wallhole_obj_reads_closed_and_consistent_after_dropping():
    p, t = load_real("wallhole.obj")
    assert welded_counts(p, t) == (0, 2)
    out_p, out_t = drop_degenerate_faces(p, t)
    assert out_p is p and len(out_t) == len(t) - 2
    assert welded_counts(out_p, out_t) == (0, 0)


def _clean_step_by_step(pts, tri, precision=6):
    """clean_surface's repairs as the public functions make them, each
    welding for itself (what clean_surface did before it welded once)."""
    from geoml_math.geometry._orient import orientation
    from geoml_math.geometry._slivers import drop_slivers

    _, t1 = drop_degenerate_faces(pts, tri, precision)
    p2, t2 = split_touching_edges(pts, t1, precision)
    if p2 is not pts:  # the split path welds anew in clean_surface too
        return None
    t3 = orientation(pts, t1, precision=precision).triangles
    return drop_slivers(pts, t3, precision=precision).triangles


@pytest.mark.parametrize(
    "name", ["cube_one_flipped.obj", "cube_inward.obj", "cube_hole.obj"]
)
def test_clean_on_one_weld_repairs_as_the_steps_do(name):
    from geoml_math.adapters._files import read_mesh

    from geoml_math._report import clean_surface

    pts, tri = read_mesh(Path(__file__).parents[1] / "fixtures/constructed" / name)
    for p, t in ((pts, tri), soup(pts, tri)):
        expected = _clean_step_by_step(p, t)
        _, out, kept, _ = clean_surface(p, t)
        np.testing.assert_array_equal(out, expected)
        assert kept.shape == (out.shape[0],)


@given(st.integers(0, 2**32 - 1))
@settings(max_examples=20, deadline=None)
def test_clean_on_one_weld_repairs_random_sheets_as_the_steps_do(seed):
    from geoml_math._report import clean_surface

    rng = np.random.default_rng(seed)
    pts, tri = grid_sheet(5, 4)
    tri = tri[rng.permutation(len(tri))]
    flip = rng.random(len(tri)) < 0.3
    tri[flip] = tri[flip][:, ::-1]
    tri = np.vstack([tri, tri[:2], [[0, 0, 1]]])  # twins and a degenerate face
    _, out, _, _ = clean_surface(pts, tri)
    np.testing.assert_array_equal(out, _clean_step_by_step(pts, tri))
