"""Sub-block lattices, dyadic tilings and growing masks through corners."""

from __future__ import annotations

import itertools
import tracemalloc

import numpy as np
import pytest
from hypothesis import assume, given
from hypothesis import strategies as st
from numpy.testing import assert_allclose, assert_array_equal

from geoml_math.geometry import (
    dyadic_complement,
    dyadic_overlaps,
    grow,
    sub_block_index,
    trilinear_weights,
    unit_sub_grid,
)

DISCRETIZATIONS = [(1, 1, 1), (2, 2, 2), (3, 1, 2), (4, 5, 3), (1, 7, 1)]
VTK_CORNERS = np.array(
    [
        [0, 0, 0],
        [1, 0, 0],
        [1, 1, 0],
        [0, 1, 0],
        [0, 0, 1],
        [1, 0, 1],
        [1, 1, 1],
        [0, 1, 1],
    ]
)


def _read_only(x, dtype=None):
    arr = np.array(x, dtype=dtype)
    arr.flags.writeable = False
    return arr


# --------------------------------------------------------------------------
# sub_block_index, unit_sub_grid, trilinear_weights
# --------------------------------------------------------------------------


def test_sub_block_index_varies_fastest_along_axis_0():
    idx = sub_block_index((2, 3, 2))
    assert idx.dtype == np.int64
    assert idx.shape == (12, 3)
    assert_array_equal(idx[:4], [[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0]])
    i, j, k = idx.T
    assert_array_equal(i + 2 * (j + 3 * k), np.arange(12))


@pytest.mark.parametrize("disc", DISCRETIZATIONS)
def test_sub_block_index_lists_every_sub_block_once(disc):
    idx = sub_block_index(disc)
    assert len({tuple(r) for r in idx.tolist()}) == np.prod(disc) == len(idx)
    assert_array_equal(idx.min(axis=0), 0)
    assert_array_equal(idx.max(axis=0), np.array(disc) - 1)


def test_a_single_count_means_all_three_axes():
    assert_array_equal(sub_block_index(3), sub_block_index((3, 3, 3)))
    assert_array_equal(sub_block_index(np.int32(2)), sub_block_index((2, 2, 2)))


@pytest.mark.parametrize(
    ("disc", "error", "match"),
    [
        (0, ValueError, "at least 1"),
        ((2, 0, 2), ValueError, r"discretization\[1\] must be at least 1"),
        ((2, 2), ValueError, "three counts"),
        ((2, 2.5, 2), TypeError, r"discretization\[1\] must be an integer"),
        (True, TypeError, "discretization"),
        ("222", TypeError, "discretization"),
    ],
)
def test_sub_block_index_rejects_bad_discretizations(disc, error, match):
    with pytest.raises(error, match=match):
        sub_block_index(disc)


def test_unit_sub_grid_is_index_minus_half_span_over_n():
    got = unit_sub_grid((4, 1, 2))
    assert_allclose(got[:4, 0], [-0.375, -0.125, 0.125, 0.375])
    assert_allclose(got[:, 1], 0.0)
    assert_allclose(np.unique(got[:, 2]), [-0.25, 0.25])


@pytest.mark.parametrize("disc", DISCRETIZATIONS)
def test_sub_block_offsets_average_to_zero(disc):
    assert_allclose(unit_sub_grid(disc).mean(axis=0), 0.0, atol=1e-15)


@pytest.mark.parametrize("disc", DISCRETIZATIONS)
def test_sub_blocks_tile_the_block(disc):
    n = np.array(disc)
    centres = unit_sub_grid(disc)
    lo, hi = centres - 0.5 / n, centres + 0.5 / n
    # every sub-block inside the unit block, their volumes summing to it
    assert (lo >= -0.5 - 1e-15).all() and (hi <= 0.5 + 1e-15).all()
    assert np.prod(1.0 / n) * len(centres) == pytest.approx(1.0)
    # and no two overlap: integer cells of a common refinement are hit once
    cells = np.rint((centres + 0.5) * n - 0.5).astype(int)
    assert len({tuple(c) for c in cells.tolist()}) == len(cells)


@pytest.mark.parametrize("disc", DISCRETIZATIONS)
def test_trilinear_weights_sum_to_one_at_every_sub_block(disc):
    w = trilinear_weights(disc)
    assert w.shape == (np.prod(disc), 8)
    assert (w >= 0).all()
    assert_allclose(w.sum(axis=1), 1.0, atol=1e-15)


@pytest.mark.parametrize("disc", DISCRETIZATIONS)
def test_trilinear_weights_average_to_an_eighth_per_corner(disc):
    assert_allclose(trilinear_weights(disc).mean(axis=0), 0.125, atol=1e-15)


def test_trilinear_weights_follow_vtk_corner_order():
    # with 2 x 2 x 2 sub-blocks, corner c weighs most at the sub-block in it
    w = trilinear_weights(2)
    best = sub_block_index(2)[np.argmax(w, axis=0)]
    assert_array_equal(best, VTK_CORNERS)


def test_trilinear_weights_reproduce_a_trilinear_field():
    def field(p):
        x, y, z = np.asarray(p, dtype=float).T
        return 1 + 2 * x - 3 * y + 0.5 * z + x * y - 2 * y * z + 4 * x * y * z

    disc = (3, 4, 2)
    at = unit_sub_grid(disc) + 0.5
    assert_allclose(trilinear_weights(disc) @ field(VTK_CORNERS), field(at))


def test_trilinear_weights_match_vtk_hexahedron_interpolation():
    vtk = pytest.importorskip("vtk")
    disc = (3, 2, 4)
    at = unit_sub_grid(disc) + 0.5
    want = []
    for p in at:
        w = [0.0] * 8
        vtk.vtkHexahedron.InterpolationFunctions(p.tolist(), w)
        want.append(w)
    assert_allclose(trilinear_weights(disc), want, atol=1e-15)


# --------------------------------------------------------------------------
# random octrees
# --------------------------------------------------------------------------


def _octree(seed, n_top, coarsest, p_split, p_keep):
    """Leaves of a random octree over a grid of coarsest cubes, some dropped."""
    rng = np.random.default_rng(seed)
    cells = sub_block_index(tuple(n_top)) * coarsest
    sizes = np.full(len(cells), coarsest)
    leaves_o, leaves_s = [], []
    while len(cells):
        split = (sizes > 1) & (rng.random(len(cells)) < p_split)
        leaves_o.append(cells[~split])
        leaves_s.append(sizes[~split])
        half = sizes[split] // 2
        cells = (
            cells[split][:, None, :] + half[:, None, None] * sub_block_index(2)[None]
        ).reshape(-1, 3)
        sizes = np.repeat(half, 8)
    origin = np.concatenate(leaves_o)
    size = np.concatenate(leaves_s)
    keep = rng.random(len(size)) < p_keep
    return origin[keep].astype(np.int64), size[keep].astype(np.int64)


OCTREES = st.builds(
    _octree,
    seed=st.integers(0, 2**32 - 1),
    n_top=st.tuples(st.integers(1, 3), st.integers(1, 3), st.integers(1, 2)),
    coarsest=st.sampled_from([1, 2, 4, 8]),
    p_split=st.floats(0.0, 0.8),
    p_keep=st.floats(0.0, 1.0),
)
TREE_CASES = st.tuples(
    st.integers(0, 2**32 - 1),
    st.tuples(st.integers(1, 3), st.integers(1, 3), st.integers(1, 2)),
    st.sampled_from([1, 2, 4, 8]),
    st.floats(0.0, 0.8),
    st.floats(0.0, 1.0),
)


def _paint(origin, size, shape):
    """How many cells cover each voxel of the box: brute force."""
    count = np.zeros(shape, dtype=int)
    for (x, y, z), s in zip(origin.tolist(), size.tolist()):
        count[x : x + s, y : y + s, z : z + s] += 1
    return count


def _contains(big_o, big_s, small_o, small_s):
    return big_s > small_s and all(
        b <= s and s + small_s <= b + big_s for b, s in zip(big_o, small_o)
    )


# --------------------------------------------------------------------------
# dyadic_overlaps
# --------------------------------------------------------------------------


def test_a_sound_tiling_has_no_overlaps():
    origin, size = _octree(0, (2, 2, 2), 8, 0.6, 1.0)
    got = dyadic_overlaps(origin, size)
    assert got.dtype == np.int64
    assert got.shape == (0,)


def test_a_cell_inside_a_larger_one_is_reported():
    origin = [[0, 0, 0], [1, 1, 0], [2, 0, 0], [6, 6, 6]]
    assert_array_equal(dyadic_overlaps(origin, [2, 1, 2, 2]), [1])


def test_a_cell_inside_a_grandparent_is_reported_without_the_parent():
    origin = [[0, 0, 0], [3, 3, 3], [4, 4, 4]]
    assert_array_equal(dyadic_overlaps(origin, [4, 1, 1]), [1])


def test_overlap_indices_are_ascending_whatever_the_input_order():
    origin, size = _octree(1, (2, 2, 1), 8, 0.7, 1.0)
    assert (size < 8).sum() > 10
    # one extra cube over the first coarsest cell: every smaller cell in it offends
    origin = np.concatenate([origin, [[0, 0, 0]]])
    size = np.concatenate([size, [8]])
    order = np.random.default_rng(5).permutation(len(size))
    origin, size = origin[order], size[order]
    want = [i for i in range(len(size)) if size[i] < 8 and (origin[i] < 8).all()]
    got = dyadic_overlaps(origin, size)
    assert len(got) > 10
    assert_array_equal(got, want)


def test_a_cell_listed_twice_at_one_size_is_not_reported():
    assert dyadic_overlaps([[0, 0, 0], [0, 0, 0]], [2, 2]).size == 0


SMALL_TREE_CASES = st.tuples(
    st.integers(0, 2**32 - 1),
    st.tuples(st.integers(1, 3), st.integers(1, 3), st.integers(1, 2)),
    st.sampled_from([1, 2, 4]),
    st.floats(0.0, 0.6),
    st.floats(0.0, 1.0),
)


@given(case=SMALL_TREE_CASES, extra=st.integers(0, 6), seed=st.integers(0, 2**32 - 1))
def test_dyadic_overlaps_agrees_with_pairwise_containment(case, extra, seed):
    origin, size = _octree(*case)
    # sprinkle in aligned cells that may land inside others
    rng = np.random.default_rng(seed)
    s = 2 ** rng.integers(0, 4, extra)
    o = rng.integers(0, 6, (extra, 3)) * s[:, None]
    origin, size = np.concatenate([origin, o]), np.concatenate([size, s])
    # brute force over all pairs: j strictly larger than i and i inside j
    lo_i, hi_i = origin[:, None, :], (origin + size[:, None])[:, None, :]
    lo_j, hi_j = origin[None, :, :], (origin + size[:, None])[None, :, :]
    inside = (lo_j <= lo_i).all(axis=2) & (hi_i <= hi_j).all(axis=2)
    inside &= size[None, :] > size[:, None]
    assert_array_equal(
        dyadic_overlaps(origin, size), np.flatnonzero(inside.any(axis=1))
    )


def test_dyadic_overlaps_handles_negative_origins():
    assert_array_equal(dyadic_overlaps([[-4, -4, 0], [-3, -1, 2]], [4, 1]), [1])


def test_dyadic_overlaps_handles_coordinates_too_spread_to_pack():
    # spans of 2**45 on every axis cannot be packed into one int64 key
    far = 2**45
    origin = [
        [0, 0, 0],
        [1, 1, 1],
        [far, -far, far],
        [far + 1, -far, far],
        [far, far, -far],
    ]
    assert_array_equal(dyadic_overlaps(origin, [2, 1, 2, 1, 1]), [1, 3])


def test_dyadic_overlaps_does_not_write_into_its_inputs():
    origin = _read_only([[0, 0, 0], [1, 1, 1]], dtype=np.int64)
    size = _read_only([2, 1], dtype=np.int64)
    assert_array_equal(dyadic_overlaps(origin, size), [1])


@pytest.mark.parametrize(
    ("origin", "size", "error", "match"),
    [
        ([[0, 0, 0], [0, 0, 3]], [1, 3], ValueError, "powers of two, but row 1 is 3"),
        ([[0, 0, 0], [0, 0, 0]], [1, 0], ValueError, "powers of two, but row 1 is 0"),
        (
            [[0, 0, 0], [0, 2, 1]],
            [1, 2],
            ValueError,
            r"row 1 is \[0, 2, 1\] with size 2",
        ),
        ([[0.0, 0, 0]], [1], TypeError, "origin must hold integers"),
        ([[0, 0, 0]], [1.0], TypeError, "size must hold integers"),
        ([[0, 0]], [1], ValueError, r"origin must be an \(n, 3\)"),
        ([[0, 0, 0]], [1, 1], ValueError, r"size must be an \(1,\)"),
    ],
)
def test_dyadic_overlaps_rejects_bad_cells(origin, size, error, match):
    with pytest.raises(error, match=match):
        dyadic_overlaps(origin, size)


# --------------------------------------------------------------------------
# dyadic_complement
# --------------------------------------------------------------------------


def _check_completes(origin, size, shape, coarsest):
    gap_o, gap_s = dyadic_complement(origin, size, shape, coarsest)
    assert gap_o.dtype == np.int64 and gap_s.dtype == np.int64
    assert gap_o.shape == (len(gap_s), 3)
    union_o = np.concatenate([origin, gap_o])
    union_s = np.concatenate([size, gap_s])
    # the union tiles the box: volume, no nesting, every voxel covered once
    assert int((union_s.astype(object) ** 3).sum()) == int(np.prod(shape))
    assert dyadic_overlaps(union_o, union_s).size == 0
    assert (_paint(union_o, union_s, shape) == 1).all()
    return gap_o, gap_s


def test_an_empty_tiling_is_completed_by_the_coarsest_cubes():
    gap_o, gap_s = dyadic_complement(np.zeros((0, 3), dtype=np.int64), [], (8, 4, 4), 4)
    assert_array_equal(gap_s, [4, 4])
    assert sorted(gap_o.tolist()) == [[0, 0, 0], [4, 0, 0]]


def test_a_complete_tiling_leaves_empty_int64_arrays():
    origin, size = _octree(2, (2, 1, 1), 4, 0.5, 1.0)
    gap_o, gap_s = dyadic_complement(origin, size, (8, 4, 4), 4)
    assert gap_o.shape == (0, 3) and gap_s.shape == (0,)
    assert gap_o.dtype == np.int64 and gap_s.dtype == np.int64


def test_one_unit_cell_leaves_seven_gaps_per_level():
    gap_o, gap_s = _check_completes(np.array([[5, 2, 6]]), np.array([1]), (8, 8, 8), 8)
    assert sorted(gap_s.tolist()) == [1] * 7 + [2] * 7 + [4] * 7


def test_a_present_cell_larger_than_coarsest_covers_its_cubes():
    gap_o, gap_s = _check_completes(np.array([[0, 0, 0]]), np.array([4]), (8, 4, 4), 2)
    assert_array_equal(gap_s, [2] * 8)
    assert (gap_o[:, 0] >= 4).all()


def test_a_nested_pair_is_read_as_coverage():
    gap_o, gap_s = dyadic_complement([[0, 0, 0], [1, 1, 1]], [2, 1], (4, 2, 2), 2)
    assert_array_equal(gap_o, [[2, 0, 0]])
    assert_array_equal(gap_s, [2])


@given(tree=OCTREES)
def test_complement_and_present_cells_tile_the_box(tree):
    # the trees span at most 3 x 3 x 2 cubes of 8: complete them in a box that
    # also holds empty room beyond them, with a coarsest that may differ
    origin, size = tree
    for coarsest in (8, 16):
        _check_completes(origin, size, (32, 48, 16), coarsest)


@given(case=TREE_CASES)
def test_complement_emits_the_largest_aligned_cells(case):
    origin, size = _octree(*case)
    n_top, coarsest = np.array(case[1]), case[2]
    shape = tuple(n_top * coarsest)
    gap_o, gap_s = _check_completes(origin, size, shape, coarsest)
    assert (gap_s <= coarsest).all() and (gap_s >= 1).all()
    assert (gap_o % gap_s[:, None] == 0).all()
    # a gap below coarsest exists only because its parent held a present cell
    for o, s in zip(gap_o.tolist(), gap_s.tolist()):
        if s < coarsest:
            p = np.array(o) // (2 * s) * (2 * s)
            assert any(
                (p <= po).all() and (po + ps <= p + 2 * s).all()
                for po, ps in zip(origin, size)
            )
    # so never eight sibling gaps that could have been their parent
    small = gap_s < coarsest
    parents = np.c_[gap_o[small] // (2 * gap_s[small, None]), gap_s[small]]
    if len(parents):
        _, counts = np.unique(parents, axis=0, return_counts=True)
        assert counts.max() < 8


@pytest.mark.parametrize("side", [2**20, 2**22])
def test_complement_work_follows_the_cells_not_the_box_volume(side):
    # a box of 2**60 voxels or more with three unit cells: a walk over the
    # volume would never end (2**22 also packs keys past int64 at fine levels)
    origin = np.array([[0, 0, 0], [side - 1, 5, 7], [12345, 67890, 13579]])
    gap_o, gap_s = dyadic_complement(origin, [1, 1, 1], (side, side, side), side)
    assert len(gap_s) <= 3 * 7 * side.bit_length()
    total = int((gap_s.astype(object) ** 3).sum()) + 3
    assert total == side**3
    assert (
        dyadic_overlaps(np.concatenate([origin, gap_o]), np.r_[[1, 1, 1], gap_s]).size
        == 0
    )


def test_dyadic_complement_does_not_write_into_its_inputs():
    origin = _read_only([[0, 0, 0]], dtype=np.int64)
    size = _read_only([1], dtype=np.int64)
    shape = _read_only([2, 2, 2], dtype=np.int64)
    gap_o, gap_s = dyadic_complement(origin, size, shape, 2)
    assert len(gap_s) == 7


@pytest.mark.parametrize(
    ("origin", "size", "shape", "coarsest", "error", "match"),
    [
        ([[0, 0, 0]], [1], (4, 4, 6), 4, ValueError, "multiple of coarsest"),
        ([[0, 0, 0]], [1], (4, 4, 0), 4, ValueError, "multiple of coarsest"),
        ([[0, 0, 0]], [1], (6, 6, 6), 3, ValueError, "power of two, got 3"),
        ([[0, 0, 0]], [1], (4, 4, 4), 0, ValueError, "coarsest must be at least 1"),
        ([[0, 0, 0]], [1], (4, 4, 4), 2.0, TypeError, "coarsest"),
        ([[0, 0, 0]], [1], (4, 4), 2, ValueError, r"shape must be a \(3,\)"),
        ([[4, 0, 0]], [4], (4, 4, 4), 4, ValueError, "row 0 has origin"),
        ([[0, 0, 0], [-2, 0, 0]], [1, 2], (4, 4, 4), 4, ValueError, "row 1"),
        ([[0, 0, 0], [0, 0, 1]], [1, 2], (4, 4, 4), 4, ValueError, "multiple"),
        ([[0, 0, 0]], [1], (2048, 2048, 2048), 1, ValueError, "raise coarsest"),
    ],
)
def test_dyadic_complement_rejects_bad_input(
    origin, size, shape, coarsest, error, match
):
    with pytest.raises(error, match=match):
        dyadic_complement(origin, size, shape, coarsest)


# --------------------------------------------------------------------------
# grow
# --------------------------------------------------------------------------


def _block_grid(nx, ny, nz):
    """Corner node ids of an nx x ny x nz grid of blocks, and block indices."""
    ijk = sub_block_index((nx, ny, nz))
    node = ijk[:, None, :] + VTK_CORNERS[None, :, :]
    ids = node[..., 0] + (nx + 1) * (node[..., 1] + (ny + 1) * node[..., 2])
    return ids, ijk


def _brute_force_ring(corners, marked):
    sets = [set(row) for row in corners.tolist()]
    out = marked.copy()
    for i, j in itertools.product(range(len(sets)), repeat=2):
        if marked[j] and sets[i] & sets[j]:
            out[i] = True
    return out


@pytest.mark.parametrize("seed", [0, 1, 2])
def test_one_ring_marks_every_block_sharing_a_corner(seed):
    corners, _ = _block_grid(5, 4, 3)
    marked = np.random.default_rng(seed).random(len(corners)) < 0.08
    assert_array_equal(grow(corners, marked, 1), _brute_force_ring(corners, marked))


@pytest.mark.parametrize("k", [1, 2, 3, 4, 5, 8, 9])
def test_one_ring_matches_brute_force_for_any_corner_count(k):
    rng = np.random.default_rng(k)
    corners = rng.integers(0, 120, size=(60, k))
    marked = rng.random(60) < 0.1
    assert_array_equal(grow(corners, marked, 1), _brute_force_ring(corners, marked))


@pytest.mark.parametrize("rings", [1, 2, 3])
def test_rings_reach_blocks_within_that_many_steps_on_a_regular_grid(rings):
    corners, ijk = _block_grid(9, 8, 7)
    marked = np.zeros(len(corners), dtype=bool)
    centre = np.flatnonzero((ijk == [4, 4, 3]).all(axis=1))[0]
    marked[centre] = True
    within = np.abs(ijk - ijk[centre]).max(axis=1) <= rings
    assert_array_equal(grow(corners, marked, rings), within)


def test_two_rings_are_one_ring_twice():
    corners, _ = _block_grid(6, 6, 6)
    marked = np.random.default_rng(3).random(len(corners)) < 0.02
    assert_array_equal(
        grow(corners, marked, 2), grow(corners, grow(corners, marked, 1), 1)
    )


def test_zero_rings_returns_a_copy_of_the_mask():
    corners, _ = _block_grid(3, 3, 3)
    marked = _read_only(np.arange(27) % 5 == 0)
    got = grow(corners, marked, 0)
    assert_array_equal(got, marked)
    assert got is not marked and got.flags.writeable


def test_blocks_that_share_only_faces_or_nothing_are_kept_apart():
    # two separate pairs of blocks: growth stays inside a pair
    corners = np.array([[0, 1, 2, 3], [2, 3, 4, 5], [10, 11, 12, 13], [12, 13, 14, 15]])
    assert_array_equal(
        grow(corners, [True, False, False, False], 5), [True, True, False, False]
    )


def test_grow_stays_sparse_for_huge_corner_ids():
    # Corner ids near 1e12 stand for a base lattice of ~1e12 nodes.  Any dense
    # array indexed by id would need ~1e12 bytes: the test would die with a
    # MemoryError.  tracemalloc (which NumPy reports its buffers to) bounds the
    # peak to a small multiple of the corner array itself.
    corners, _ = _block_grid(40, 40, 40)
    rng = np.random.default_rng(4)
    unique = np.unique(corners)
    sparse_ids = np.sort(rng.choice(10**12, size=len(unique), replace=False)) + 10**12
    huge = sparse_ids[np.searchsorted(unique, corners)]
    marked = rng.random(len(corners)) < 0.01
    want = grow(corners, marked, 2)
    tracemalloc.start()
    try:
        got = grow(huge, marked, 2)
        _, peak = tracemalloc.get_traced_memory()
    finally:
        tracemalloc.stop()
    assert_array_equal(got, want)
    assert peak < 8 * huge.nbytes


def test_grow_does_not_write_into_its_inputs():
    corners, _ = _block_grid(3, 3, 1)
    corners = _read_only(corners)
    marked = _read_only(np.eye(1, 9, 4, dtype=bool)[0])
    assert grow(corners, marked, 1).all()
    assert marked.sum() == 1


@pytest.mark.parametrize(
    ("corners", "marked", "rings", "error", "match"),
    [
        ([[0.0, 1.0]], [True], 1, TypeError, "corners must hold integers"),
        ([0, 1], [True], 1, ValueError, r"corners must be an \(n, k\)"),
        ([[0, 1]], [True, False], 1, ValueError, r"marked must be a \(1,\)"),
        ([[0, 1]], [1], 1, TypeError, "marked must be a boolean"),
        ([[0, 1]], [True], -1, ValueError, "rings must be at least 0"),
        ([[0, 1]], [True], 1.5, TypeError, "rings must be an integer"),
    ],
)
def test_grow_rejects_bad_input(corners, marked, rings, error, match):
    with pytest.raises(error, match=match):
        grow(corners, marked, rings)


@given(
    query=st.lists(st.integers(-5, 30), max_size=25),
    table=st.lists(st.integers(-5, 30), max_size=40),
)
def test_key_membership_agrees_with_numpy_isin_whichever_side_is_sorted(query, table):
    from geoml_math.geometry._cell_keys import is_member

    q, t = np.array(query, dtype=np.int64), np.array(table, dtype=np.int64)
    assert_array_equal(is_member(q, t), np.isin(q, t))


@given(case=SMALL_TREE_CASES)
def test_overlaps_of_two_far_apart_copies_are_each_copys_own(case):
    # 2**45 apart on every axis: the keys no longer pack into one int64, so
    # this runs the rank-based keys against the packed ones
    origin, size = _octree(*case)
    nested = np.concatenate([origin, [[0, 0, 0]]]), np.concatenate([size, [8]])
    near = dyadic_overlaps(*nested)
    far = nested[0] + np.array([2**45, -(2**45), 2**45])
    both = dyadic_overlaps(np.concatenate([nested[0], far]), np.tile(nested[1], 2))
    assert_array_equal(both, np.r_[near, near + len(nested[1])])


@given(case=SMALL_TREE_CASES)
def test_complement_in_a_huge_box_adds_only_whole_cubes_around_the_small_one(case):
    # The tree fits in a 16-cube at the corner.  In a 2**22 box (keys past
    # int64 at fine levels) the gaps inside that cube are the small box's
    # gaps, and outside it seven per level up to the box.
    origin, size = _octree(*case)
    keep = (origin + size[:, None] <= 16).all(axis=1)
    origin, size = origin[keep], size[keep]
    assume(len(size) > 0)  # (an empty tree is one gap the size of the box)
    small_o, small_s = dyadic_complement(origin, size, (16, 16, 16), 16)
    big = 2**22
    big_o, big_s = dyadic_complement(origin, size, (big, big, big), big)
    inside = (big_o < 16).all(axis=1)
    assert sorted(map(tuple, np.c_[big_o[inside], big_s[inside]].tolist())) == sorted(
        map(tuple, np.c_[small_o, small_s].tolist())
    )
    assert sorted(big_s[~inside].tolist()) == sorted(
        [2**k for k in range(4, 22) for _ in range(7)]
    )


@pytest.mark.parametrize("k", [2, 8])
def test_grow_takes_a_fortran_ordered_corner_array(k):
    rng = np.random.default_rng(k)
    corners = rng.integers(0, 40, (60, k))
    marked = rng.random(60) < 0.1
    expected = grow(corners, marked, 2)
    np.testing.assert_array_equal(grow(np.asfortranarray(corners), marked, 2), expected)
    np.testing.assert_array_equal(
        grow(np.asfortranarray(corners) + 10**12, marked, 2), expected
    )
