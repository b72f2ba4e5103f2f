"""weld: which vertices are one place (CONVENTIONS.md, Triangulated surfaces)."""

from __future__ import annotations

import numpy as np
import pytest
from _meshes import box, icosphere, read_only, soup
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

import geoml_math.geometry._weld_bins as weld_bins
from geoml_math.geometry import open_edges, weld
from geoml_math.geometry._edges import count_edge_defects
from geoml_math.geometry._weld import weld_groups, weld_representatives
from geoml_math.geometry._weld_reference import weld_groups_reference


def _jitter_across_boundaries(points, triangles, decimals=6):
    """A soup whose copies of each vertex straddle a rounding boundary."""
    # Move every vertex onto a rounding boundary at ``decimals`` places
    # (x.xxxxxx5), then give its copies +/- 1 % of a unit so that rounding
    # sends them different ways: 1e-9 apart at 6 decimals.
    unit = 10.0**-decimals
    p = np.floor(points / unit) * unit + unit / 2
    sp, st_ = soup(p, triangles)
    sign = np.where(np.arange(len(sp)) % 2 == 0, 1.0, -1.0)[:, None]
    return sp + sign * unit / 100, st_


def test_a_soup_welds_back_to_the_box_it_came_from():
    p, t = box()
    sp, st_ = soup(p, t)
    wp, wt = weld(sp, st_)
    assert len(wp) == 8
    np.testing.assert_array_equal(wp[wt], sp[st_])


def test_welded_vertices_come_back_sorted_lexicographically():
    p, t = icosphere(2)
    wp, _ = weld(*soup(p, t))
    keys = np.round(wp, 6)
    order = np.lexsort(keys.T[::-1])
    np.testing.assert_array_equal(order, np.arange(len(wp)))


def test_triangles_keep_their_order():
    p, t = box()
    sp, st_ = soup(p, t)
    wp, wt = weld(sp, st_)
    # Each output triangle is the input triangle in the same row.
    np.testing.assert_array_equal(wp[wt], p[t])


def test_copies_straddling_a_rounding_boundary_weld():
    pts = np.array([[0.4999995 - 1e-9, 0, 0], [0.4999995 + 1e-9, 0, 0]])
    assert np.round(pts[0, 0], 6) != np.round(pts[1, 0], 6)
    wp, _ = weld(pts, np.zeros((0, 3), dtype=int))
    assert len(wp) == 1


def test_points_more_than_one_unit_apart_never_weld():
    pts = np.array([[0.0, 0, 0], [1.0e-6 * 1.01, 0, 0]])
    wp, _ = weld(pts, np.zeros((0, 3), dtype=int))
    assert len(wp) == 2


def test_a_chain_of_close_neighbours_is_one_vertex():
    # Each 0.4 units from the next: transitively one place.
    x = np.arange(6) * 0.4e-6
    pts = np.column_stack([x, np.zeros(6), np.zeros(6)])
    wp, _ = weld(pts, np.zeros((0, 3), dtype=int))
    assert len(wp) == 1


def _components_within_half_a_unit(points, precision):
    """The contract by brute force: points within half a unit in every
    coordinate are linked, a vertex is a connected component; each point is
    labelled by the lowest input index of its component."""
    h = 0.5 * 10.0**-precision
    near = (np.abs(points[:, None, :] - points[None, :, :]) <= h).all(axis=2)
    label = np.arange(len(points))
    while True:  # each point takes its neighbours' lowest label, to a fixed point
        new = np.where(near, label[None, :], len(points)).min(axis=1)
        if (new == label).all():
            return label
        label = new


@pytest.mark.parametrize("precision", [0, 2, 6])
@pytest.mark.parametrize("direction", [(1, 0, 0), (1, 1, 0), (1, 1, 1)])
def test_a_chain_of_points_just_over_half_a_unit_apart_does_not_weld(
    precision, direction
):
    # Neighbouring bins, but no two points within half a unit: uniting
    # neighbouring bins would make all forty one vertex, 20 units long.
    h = 0.5 * 10.0**-precision
    steps = np.arange(40)[:, None] * 1.02 * h * np.array(direction, float)
    pts = np.array([7.1e6, 5.3e6, 300.0]) + steps
    wp, _ = weld(pts, np.zeros((0, 3), dtype=int), precision)
    assert len(wp) == 40
    assert len(weld_groups_reference(pts, precision)[1]) == 40


@given(
    st.integers(1, 40),
    st.integers(1, 3),
    st.sampled_from([0.3, 0.45, 0.55, 0.7, 1.2]),
    st.sampled_from([0.0, 7.1e6]),
    st.sampled_from([0, 3, 6]),
    st.integers(0, 2**32 - 1),
)
def test_welded_vertices_are_the_components_of_within_half_a_unit(
    n, d, step, offset, precision, seed
):
    # Pair distances are multiples of the step, at least 10 % away from h,
    # so rounding cannot decide a pair; several points share bins.
    h = 0.5 * 10.0**-precision
    rng = np.random.default_rng(seed)
    pts = offset + rng.integers(0, 8, (n, d)) * step * h
    expected = _components_within_half_a_unit(pts, precision)
    np.testing.assert_array_equal(weld_representatives(pts, precision), expected)
    group, first = weld_groups(pts, precision)
    np.testing.assert_array_equal(first[group], expected)
    ref_group, ref_first = weld_groups_reference(pts, precision)
    np.testing.assert_array_equal(ref_first[ref_group], expected)


def test_crowded_neighbouring_bins_are_judged_point_by_point(monkeypatch):
    # Diagonal neighbour bins (side h = 0.5 at precision 0): each axis alone
    # has a pair within h (0.45 apart), but no one pair is within h on both.
    lone = np.array([[0.45, 0.05, 0.0], [0.05, 0.45, 0.0], [0.9, 0.9, 0.0]])
    # Many points per bin, diagonal neighbours everywhere.
    rng = np.random.default_rng(7)
    dense = rng.integers(0, 10, (400, 3)) * 0.3 * 0.5e-6
    # in one block, in many, and through the k-d tree
    for block, tree in ((1 << 20, 1 << 12), (16, 1 << 12), (1, 0)):
        monkeypatch.setattr(weld_bins, "_PAIR_BLOCK", block)
        monkeypatch.setattr(weld_bins, "_TREE_WORK", tree)
        np.testing.assert_array_equal(weld_representatives(lone, 0), [0, 0, 2])
        expected = _components_within_half_a_unit(dense, 6)
        np.testing.assert_array_equal(weld_representatives(dense, 6), expected)


def test_weld_never_moves_coordinates():
    p, t = _jitter_across_boundaries(*icosphere(2, centre=(6e6, 6e6, 1e3)))
    wp, _ = weld(p, t)
    # Every output vertex is bit-for-bit one of the inputs (the first of its group).
    group, first = weld_groups(p, 6)
    np.testing.assert_array_equal(wp, p[first])
    assert (
        first == np.array([np.flatnonzero(group == g)[0] for g in range(len(first))])
    ).all()


def test_the_representative_is_the_first_point_in_input_order():
    pts = np.array([[1.0, 0, 0], [0.0, 0, 0], [1.0 + 1e-9, 0, 0], [0.0 - 1e-9, 0, 0]])
    wp, _ = weld(pts, np.zeros((0, 3), dtype=int))
    np.testing.assert_array_equal(wp, pts[[1, 0]])


def test_unused_points_are_kept_and_welded_like_the_rest():
    pts = np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0], [5, 5, 5], [5, 5, 5 + 1e-9]])
    wp, wt = weld(pts, [[0, 1, 2]])
    assert len(wp) == 4
    np.testing.assert_array_equal(wp[wt], pts[[[0, 1, 2]]][0][None])


def test_copies_1e9_apart_on_a_closed_mesh_leave_no_open_edge():
    p, t = _jitter_across_boundaries(*icosphere(2))
    assert open_edges(p, t) == 0


def test_trimesh_merge_vertices_splits_copies_across_a_rounding_boundary():
    """What geoml-math does better: trimesh rounds, so the seam opens."""
    trimesh = pytest.importorskip("trimesh")
    # trimesh merges to 8 decimals (tol.merge = 1e-8): straddle those.
    p, t = _jitter_across_boundaries(*icosphere(2), decimals=8)
    m = trimesh.Trimesh(p, t, process=False)
    m.merge_vertices()
    assert not m.is_watertight
    assert open_edges(p, t, precision=8) == 0


def test_libigl_remove_duplicate_vertices_splits_copies_across_a_boundary():
    igl = pytest.importorskip("igl")
    p, t = _jitter_across_boundaries(*icosphere(2))
    # libigl rounds to a grid of epsilon: with epsilon one unit of the 6th place
    # the copies fall in different cells.
    sv, _, _, sf = igl.remove_duplicate_vertices(p, t, 1e-6)
    # Count libigl's own edges, without welding them again.
    n_open, _ = count_edge_defects(np.asarray(sf, dtype=np.int64), len(sv))
    assert n_open > 0
    assert len(sv) > len(weld(p, t)[0]) == len(icosphere(2)[0])


@given(
    arrays(
        np.float64,
        st.tuples(st.integers(1, 40), st.just(3)),
        elements=st.sampled_from([0.0, 1e-6, 2e-6, 5e-7, 4.9e-7, 1.0, 6e6]),
    ),
    st.integers(4, 7),
)
def test_weld_is_idempotent(points, precision):
    tri = np.zeros((0, 3), dtype=np.int64)
    once, _ = weld(points, tri, precision)
    twice, _ = weld(once, tri, precision)
    np.testing.assert_array_equal(once, twice)


@given(
    st.integers(1, 60),
    st.sampled_from([1e-6, 5e-7, 3e-7, 1.0]),
    st.sampled_from([0.0, 1e-9, 3e-7]),
    st.sampled_from([0.0, 6e6]),
    st.integers(0, 2**32 - 1),
    st.integers(1, 3),
)
def test_fast_weld_matches_the_reference_twin(n, step, jitter, offset, seed, d):
    rng = np.random.default_rng(seed)
    pts = rng.integers(0, 4, (n, d)) * step + offset
    pts = pts + jitter * rng.standard_normal((n, d))
    group, first = weld_groups(pts, 6)
    ref_group, ref_first = weld_groups_reference(pts, 6)
    np.testing.assert_array_equal(group, ref_group)
    np.testing.assert_array_equal(first, ref_first)
    rep = weld_representatives(pts, 6)
    np.testing.assert_array_equal(rep, first[group])


def test_fast_weld_survives_hash_collisions(monkeypatch):
    """Collisions cost time, never correctness: force them and compare."""
    rng = np.random.default_rng(3)
    pts = rng.integers(0, 5, (300, 3)) * 1e-6 + rng.choice([0, 1e-9, 3e-7], (300, 3))
    expected = weld_groups_reference(pts, 6)
    original = weld_bins._hash
    monkeypatch.setattr(weld_bins, "_hash", lambda b: original(b) & np.uint64(1))
    group, first = weld_groups(pts, 6)
    np.testing.assert_array_equal(group, expected[0])
    np.testing.assert_array_equal(first, expected[1])


def test_weld_of_no_points_is_empty():
    wp, wt = weld(np.zeros((0, 3)), np.zeros((0, 3), dtype=int))
    assert wp.shape == (0, 3) and wt.shape == (0, 3)


def test_weld_does_not_write_into_read_only_inputs():
    p, t = read_only(*soup(*box()))
    before = p.copy(), t.copy()
    weld(p, t)
    np.testing.assert_array_equal(p, before[0])
    np.testing.assert_array_equal(t, before[1])


@pytest.mark.parametrize(
    ("points", "triangles", "exc", "match"),
    [
        (np.zeros((3, 2)), [[0, 1, 2]], ValueError, "points"),
        ([[0, 0, np.nan], [1, 0, 0], [0, 1, 0]], [[0, 1, 2]], ValueError, "finite"),
        ([[0, 0, np.inf], [1, 0, 0], [0, 1, 0]], [[0, 1, 2]], ValueError, "finite"),
        (np.eye(3), [[0, 1, 3]], ValueError, "triangles index vertex 3"),
        (np.eye(3), [[0, -1, 2]], ValueError, "negative"),
        (np.eye(3), [[0.0, 1.0, 2.0]], TypeError, "triangles must hold integer"),
        (np.eye(3), [[0, 1]], ValueError, "triangles must be an"),
        ("abc", [[0, 1, 2]], TypeError, "points"),
    ],
)
def test_bad_input_is_refused_naming_the_argument(points, triangles, exc, match):
    with pytest.raises(exc, match=match):
        weld(points, triangles)


@pytest.mark.parametrize("precision", [1.5, "6", True])
def test_precision_must_be_an_integer(precision):
    with pytest.raises(TypeError, match="precision"):
        weld(np.eye(3), [[0, 1, 2]], precision)


@pytest.mark.parametrize("precision", [101, -101, 400, -400])
def test_precision_out_of_range_is_refused_naming_it(precision):
    pts, tri = np.eye(3), [[0, 1, 2]]
    with pytest.raises(
        ValueError, match=f"precision must be from -100 to 100.*{precision}"
    ):
        weld(pts, tri, precision)
    with pytest.raises(ValueError, match="precision must be from"):
        open_edges(pts, tri, precision)


def test_too_fine_a_precision_for_the_span_is_refused():
    with pytest.raises(ValueError, match="precision=15 is too fine"):
        weld(np.array([[0.0, 0, 0], [1e6, 0, 0], [0, 1, 0]]), [[0, 1, 2]], 15)


@given(
    arrays(np.int64, st.tuples(st.integers(1, 60), st.just(3)),
           elements=st.integers(0, 4)),
)  # fmt: skip
def test_few_cells_pair_up_as_the_offset_lookups_do(bins):
    cells = np.unique(bins, axis=0)
    few = weld_bins._neighbour_pairs(cells)
    saved = weld_bins._FEW_CELLS
    weld_bins._FEW_CELLS = 0
    try:
        looked_up = weld_bins._neighbour_pairs(cells)
    finally:
        weld_bins._FEW_CELLS = saved
    pairs = {frozenset(p) for p in zip(*(a.tolist() for a in few[:2]))}
    assert len(pairs) == few[0].size  # each pair once
    assert pairs == {frozenset(p) for p in zip(*(a.tolist() for a in looked_up[:2]))}
    # and the same count of axes along which each pair's bins differ
    for i, j, axes in (few, looked_up):
        np.testing.assert_array_equal(axes, (cells[i] != cells[j]).sum(axis=1))


@given(
    st.integers(2, 150),
    st.sampled_from([0.3, 0.55, 1.0, 1.5, 2.0]),
    st.sampled_from([0.0, 1e-9, 2e-7]),
    st.sampled_from([0.0, 6e6]),
    st.integers(0, 2**32 - 1),
)
def test_points_on_shared_grid_planes_weld_as_the_reference(
    n, step, jitter, offset, seed
):
    # Marching-cubes vertices: two coordinates of each on the sampling
    # grid, so many points share a rounded x (and y); the lone-point test on
    # rounded values must look within those ties, one unit apart or equal.
    rng = np.random.default_rng(seed)
    unit = 1e-6
    grid = rng.integers(0, 4, (n, 3)) * step * unit
    free = rng.integers(0, 3, n)
    grid[np.arange(n), free] += rng.uniform(0, 4 * step * unit, n)
    pts = offset + grid + jitter * rng.standard_normal((n, 3))
    group, first = weld_groups(pts, 6)
    ref_group, ref_first = weld_groups_reference(pts, 6)
    np.testing.assert_array_equal(group, ref_group)
    np.testing.assert_array_equal(first, ref_first)


def test_ties_too_wide_to_pack_still_find_their_neighbours():
    # One rounded x for all, y spread over 1e7 m at 6 decimals (2**43 units):
    # the tie-breaking keys fall back to ranks, which say nothing of which
    # points are one unit apart, so all of them take the exact path.
    rng = np.random.default_rng(7)
    y = np.sort(rng.uniform(-5e6, 5e6, 2000))
    y[1::2] = y[::2] + rng.choice([3e-7, 8e-7], 1000)  # pairs, within h or not
    pts = np.column_stack([np.full(2000, 12.5), y, np.zeros(2000)])
    group, first = weld_groups(pts, 6)
    ref_group, ref_first = weld_groups_reference(pts, 6)
    np.testing.assert_array_equal(group, ref_group)
    np.testing.assert_array_equal(first, ref_first)
    assert 1000 < len(first) < 2000


@pytest.mark.parametrize("axis", [1, 2])
def test_copies_across_a_boundary_within_a_tie_of_rounded_x_weld(axis):
    # All points share x (and, for z, y): each pair's copies straddle a
    # rounding boundary of the tied-run's next coordinate, one unit apart
    # rounded and 2e-8 apart in fact; the pairs are three units apart.
    k = np.arange(0, 300, 3)
    value = (k + 0.5) * 1e-6
    pts = np.zeros((2 * k.size, 3)) + [6e6, 6e6, 1e3]
    pts[0::2, axis] += value - 1e-8
    pts[1::2, axis] += value + 1e-8
    group, first = weld_groups(pts, 6)
    assert len(first) == k.size
    np.testing.assert_array_equal(group[0::2], group[1::2])
    ref_group, ref_first = weld_groups_reference(pts, 6)
    np.testing.assert_array_equal(group, ref_group)
    np.testing.assert_array_equal(first, ref_first)


def test_a_soup_survives_hash_collisions(monkeypatch):
    """Every hash equal (exact copies, cells, blocks): same answer."""
    p, t = icosphere(2)
    sp, _ = soup(p, t)
    expected = weld_groups_reference(sp, 6)
    monkeypatch.setattr(weld_bins, "_MIX", np.zeros(3, dtype=np.uint64))
    distinct, inv = weld_bins.exact_copies(sp)
    np.testing.assert_array_equal(sp[distinct[inv]], sp)
    group, first = weld_groups(sp, 6)
    np.testing.assert_array_equal(group, expected[0])
    np.testing.assert_array_equal(first, expected[1])


def test_weld_takes_a_whole_mesh():
    trimesh = pytest.importorskip("trimesh")
    p, t = icosphere(2)
    sp, st_ = soup(p, t)
    expected = weld(sp, st_)
    for mesh in ((sp, st_), trimesh.Trimesh(sp, st_, process=False)):
        wp, wt = weld(mesh)
        np.testing.assert_array_equal(wp, expected[0])
        np.testing.assert_array_equal(wt, expected[1])
    wp, _ = weld((sp, st_), precision=0)
    assert len(wp) < len(expected[0])


def test_weld_of_a_mesh_with_precision_by_position_is_refused():
    trimesh = pytest.importorskip("trimesh")
    with pytest.raises(TypeError, match="by keyword"):
        weld(trimesh.Trimesh(*box(), process=False), 6)
    with pytest.raises(TypeError, match="triangles is missing"):
        weld(np.zeros((3, 3)))
