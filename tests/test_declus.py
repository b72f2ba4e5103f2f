"""declustering_weights: one vote per cell, anchored at the data."""

from __future__ import annotations

import contextlib
import io

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from hypothesis.extra.numpy import arrays

from geoml_math.geometry import declustering_weights
from tests._meshes import read_only


def clustered(n=400, d=2, seed=0):
    """Sparse background with low values plus a dense cluster of high ones."""
    rng = np.random.default_rng(seed)
    n_bg = n // 2
    bg = rng.uniform(0.0, 100.0, (n_bg, d))
    cl = rng.normal(60.0, 3.0, (n - n_bg, d))
    values = np.r_[rng.normal(1.0, 0.2, n_bg), rng.normal(3.0, 0.2, n - n_bg)]
    return np.vstack([bg, cl]), values


def lattice(shape, spacing=1.0):
    axes = [np.arange(m) * spacing for m in shape]
    return np.stack(np.meshgrid(*axes, indexing="ij"), axis=-1).reshape(-1, len(shape))


def sweep(coords, values, origins=4, n_sizes=24):
    """The documented sweep, rebuilt from the given-cell path."""
    n, d = coords.shape
    length = (coords.max(axis=0) - coords.min(axis=0)).max()
    sizes = np.geomspace(max(length / n ** (1 / d), length * 1e-3), length, n_sizes)
    means = np.array(
        [
            declustering_weights(coords, cell=c, origins=origins)[0]
            @ values
            / len(values)
            for c in sizes
        ]
    )
    return sizes, means


# --- the promises -----------------------------------------------------------


@given(
    coords=arrays(
        np.float64,
        st.tuples(st.integers(2, 40), st.sampled_from([2, 3])),
        elements=st.floats(-1e3, 1e3),
    ),
    cell=st.floats(0.01, 500.0),
    origins=st.integers(1, 5),
)
def test_weights_sum_to_the_number_of_samples(coords, cell, origins):
    w, used = declustering_weights(coords, cell=cell, origins=origins)
    assert w.shape == (len(coords),)
    assert (w > 0).all()
    np.testing.assert_allclose(w.sum(), len(coords), rtol=1e-12)
    assert used == cell


@pytest.mark.parametrize("d", [2, 3])
def test_automatic_weights_sum_to_the_number_of_samples(d):
    coords, values = clustered(300, d)
    w, cell = declustering_weights(coords, values)
    np.testing.assert_allclose(w.sum(), 300, rtol=1e-12)
    assert cell > 0


@pytest.mark.parametrize("shape", [(6, 5), (4, 3, 5)])
@pytest.mark.parametrize("cell", [0.5, 0.25, 0.125])
@pytest.mark.parametrize("origins", [1, 4])
def test_a_regular_lattice_gets_equal_weights(shape, cell, origins):
    # The spacing 0.5 is a whole number of cells, so no lattice shares a cell.
    points = lattice(shape, spacing=0.5) + 7.25
    w, _ = declustering_weights(points, cell=cell, origins=origins)
    np.testing.assert_array_equal(w, np.ones(len(points)))


@pytest.mark.parametrize("shape", [(6, 4), (4, 2, 6)])
def test_a_regular_lattice_gets_equal_weights_in_cells_of_several(shape):
    # Cells of 2 x spacing on one lattice: every cell holds 2^d samples.
    points = lattice(shape, spacing=1.0)
    w, _ = declustering_weights(points, cell=2.0, origins=1)
    np.testing.assert_allclose(w, 1.0, rtol=1e-12)


def test_a_crowded_cluster_shares_one_vote():
    sparse = lattice((5, 5), spacing=1.0)
    crowd = 1.5 + np.random.default_rng(3).uniform(-0.1, 0.1, (9, 2))
    points = np.vstack([sparse, crowd])
    w, _ = declustering_weights(points, cell=1.0, origins=1)
    # 24 samples alone in their cell, and cell [1, 2)^2 shared by the sparse
    # sample (1, 1) and the crowd of 9: raw weights 1 and 1/10, sum 25.
    expected = np.ones(34)
    expected[[6] + list(range(25, 34))] = 0.1
    np.testing.assert_allclose(w, expected * 34 / 25, rtol=1e-12)


def test_a_crowded_cluster_shares_about_one_vote_on_shifted_lattices():
    sparse = lattice((8, 8), spacing=1.0)
    # Lattice boundaries fall at multiples of 0.25: the crowd straddles none.
    crowd = np.array([4.625, 4.625]) + np.random.default_rng(4).uniform(
        -0.05, 0.05, (40, 2)
    )
    points = np.vstack([sparse, crowd])
    w, _ = declustering_weights(points, cell=1.0, origins=4)
    crowd_w = w[64:]
    np.testing.assert_allclose(crowd_w, crowd_w[0], rtol=1e-12)
    # The crowd together weighs about one sparse sample, not forty.
    assert 0.5 * np.median(w[:64]) < crowd_w.sum() < 1.5 * np.median(w[:64])


@pytest.mark.parametrize("d", [2, 3])
def test_the_automatic_cell_is_the_swept_size_departing_most(d):
    coords, values = clustered(300, d, seed=d)
    w, cell = declustering_weights(coords, values)
    sizes, means = sweep(coords, values)
    departure = np.abs(means - values.mean())
    assert cell == pytest.approx(sizes[np.argmax(departure)], rel=1e-12)
    np.testing.assert_allclose(
        w, declustering_weights(coords, cell=cell)[0], rtol=1e-12
    )


def test_clustered_high_values_are_voted_down():
    coords, values = clustered(400, 2)
    w, cell = declustering_weights(coords, values)
    # Half the samples sit in a cluster of high values covering ~1 % of the
    # area: declustering pulls the mean most of the way to the background's.
    assert w @ values / len(values) < 0.5 * (values.mean() + 1.0)
    assert 1.0 < cell < 100.0


def test_clustered_low_values_are_voted_up():
    coords, values = clustered(400, 2)
    w, _ = declustering_weights(coords, -values)
    assert w @ -values / len(values) > 0.5 * (-values.mean() - 1.0)


@pytest.mark.parametrize("d", [2, 3])
def test_moving_the_samples_to_mine_grid_coordinates_changes_nothing(d):
    coords, values = clustered(300, d, seed=7)
    w0, c0 = declustering_weights(coords, values)
    w1, c1 = declustering_weights(coords + np.r_[6.0e6, 7.1e6, 350.0][:d], values)
    assert c1 == pytest.approx(c0, rel=1e-9)
    np.testing.assert_allclose(w1, w0, rtol=1e-9)


def test_permuting_the_samples_permutes_the_weights():
    coords, values = clustered(200, 3, seed=2)
    order = np.random.default_rng(0).permutation(200)
    w0, c0 = declustering_weights(coords, values)
    w1, c1 = declustering_weights(coords[order], values[order])
    assert c1 == c0
    np.testing.assert_allclose(w1, w0[order], rtol=1e-12)


def test_nan_values_are_ignored_for_the_cell_choice():
    coords, values = clustered(300, 2, seed=5)
    # Unassayed samples, some outside the assayed ones' box.
    extra = np.random.default_rng(6).uniform(-20.0, 120.0, (60, 2))
    both = np.vstack([coords, extra])
    with_nan = np.r_[values, np.full(60, np.nan)]
    w, cell = declustering_weights(both, with_nan)
    _, alone = declustering_weights(coords, values)
    assert cell == alone
    assert np.isfinite(w).all()
    np.testing.assert_allclose(w.sum(), 360, rtol=1e-12)
    np.testing.assert_allclose(w, declustering_weights(both, cell=cell)[0], rtol=1e-12)


def test_finite_values_all_in_one_place_give_unit_weights():
    coords = np.array([[0.0, 0.0], [0.0, 0.0], [5.0, 1.0]])
    w, cell = declustering_weights(coords, [1.0, 2.0, np.nan])
    np.testing.assert_array_equal(w, np.ones(3))
    assert cell == 0.0


def test_infinite_values_are_ignored_like_nan():
    coords, values = clustered(200, 2, seed=8)
    a, b = values.copy(), values.copy()
    a[::7], b[::7] = np.nan, np.inf
    assert declustering_weights(coords, a)[1] == declustering_weights(coords, b)[1]


def test_with_a_cell_given_values_are_ignored():
    coords, values = clustered(200, 2)
    w0, _ = declustering_weights(coords, cell=5.0)
    w1, c1 = declustering_weights(coords, np.full(200, np.nan), cell=5.0)
    np.testing.assert_array_equal(w0, w1)
    assert c1 == 5.0


@pytest.mark.parametrize(
    ("coords", "values", "cell", "expect_cell"),
    [
        ([[1.0, 2.0]], [3.0], None, 0.0),
        ([[1.0, 2.0]], None, 4.0, 4.0),
        ([[1.0, 2.0, 3.0]] * 5, np.arange(5.0), None, 0.0),
        ([[1.0, 2.0, 3.0]] * 5, None, 2.5, 2.5),
        ([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]], [1.0, np.nan, np.nan], None, 0.0),
        (np.zeros((0, 3)), np.zeros(0), None, 0.0),
    ],
    ids=["one-location", "one-location-cell", "zero-span", "zero-span-cell",
         "one-finite-value", "empty"],
)  # fmt: skip
def test_nothing_to_decluster_gives_unit_weights(coords, values, cell, expect_cell):
    w, used = declustering_weights(coords, values, cell=cell)
    np.testing.assert_array_equal(w, np.ones(len(coords)))
    assert used == expect_cell
    assert type(used) is float


def test_the_cell_comes_back_as_a_python_float():
    coords, values = clustered(100, 2)
    assert type(declustering_weights(coords, values)[1]) is float
    assert type(declustering_weights(coords, cell=np.float32(2.0))[1]) is float
    assert type(declustering_weights(coords, cell=3)[1]) is float


@pytest.mark.parametrize("d", [2, 3])
def test_a_cell_too_fine_to_count_densely_gives_the_same_weights(d):
    # Far-apart pairs and triples: a lattice of ~1e6 (2-D) or ~1e18 (3-D,
    # past int64 packing) cells, counted by sorting instead of bincount.
    cell = 1.0 if d == 2 else 1e-6
    span = 1000.0 if d == 2 else 1e6
    a = np.zeros(d)
    points = np.array(
        [a, a + 0.1 * cell, a + span, a + span + 0.1 * cell, a + span + 0.2 * cell]
    )
    w, _ = declustering_weights(points, cell=cell, origins=1)
    np.testing.assert_allclose(w, np.r_[0.5, 0.5, 1 / 3, 1 / 3, 1 / 3] * 5 / 2)


def test_one_dimensional_samples_are_declustered():
    x = np.r_[np.arange(10.0), 4.0 + np.linspace(0.1, 0.4, 4)][:, None]
    w, _ = declustering_weights(x, cell=1.0, origins=1)
    np.testing.assert_allclose(w[4], w[10:])
    np.testing.assert_allclose(w.sum(), 14)


def test_inputs_are_not_modified():
    coords, values = clustered(150, 3)
    c, v = read_only(coords, values)
    w, _ = declustering_weights(c, v)
    np.testing.assert_array_equal(c, coords)
    np.testing.assert_array_equal(v, values)
    assert w.flags.writeable


# --- errors -----------------------------------------------------------------


def test_no_cell_and_no_values_raise():
    with pytest.raises(ValueError, match="needs a cell, or values"):
        declustering_weights([[0.0, 0.0], [1.0, 1.0]])


@pytest.mark.parametrize(
    ("kwargs", "error", "match"),
    [
        ({"coordinates": [[0.0, 0.0, 0.0, 0.0]], "cell": 1.0}, ValueError,
         r"coordinates must be .*got shape \(1, 4\)"),
        ({"coordinates": [[0.0, np.nan]], "cell": 1.0}, ValueError, "finite"),
        ({"coordinates": "abc", "cell": 1.0}, TypeError, "coordinates"),
        ({"coordinates": [[0.0, 0.0]], "cell": -1.0}, ValueError, "must be positive"),
        ({"coordinates": [[0.0, 0.0]], "cell": 0.0}, ValueError, "must be positive"),
        ({"coordinates": [[0.0, 0.0]], "cell": "1"}, TypeError, "cell must be a real"),
        ({"coordinates": [[0.0, 0.0]], "cell": 1.0, "origins": 0}, ValueError,
         "origins must be at least 1"),
        ({"coordinates": [[0.0, 0.0]], "cell": 1.0, "origins": 2.0}, TypeError,
         "origins must be an integer"),
        ({"coordinates": [[0.0, 0.0]], "values": [1.0], "n_sizes": 0}, ValueError,
         "n_sizes must be at least 1"),
        ({"coordinates": [[0.0, 0.0], [1.0, 1.0]], "values": [1.0]}, ValueError,
         r"values must be a \(2,\) array"),
        ({"coordinates": [[0.0, 0.0]], "values": "a"}, TypeError, "values must be"),
        ({"coordinates": [[0.0, 0.0]], "values": [[1.0]]}, ValueError,
         r"values must be a \(1,\) array"),
    ],
)  # fmt: skip
def test_bad_arguments_raise(kwargs, error, match):
    with pytest.raises(error, match=match):
        declustering_weights(**kwargs)


# --- against GSLIB's declus (geostatspy's line-by-line port) -----------------


@pytest.fixture(scope="module")
def gslib():
    gs = pytest.importorskip("geostatspy.geostats")
    pd = pytest.importorskip("pandas")

    def declus(xy, v, noff, cell):
        """GSLIB's weights at one cell size."""
        df = pd.DataFrame({"X": xy[:, 0], "Y": xy[:, 1], "V": v})
        sink = io.StringIO()
        # geostatspy sizes its cell array for cmin and can index one past its
        # end (a 1-based leftover of the Fortran) when a sample sits in the
        # last row and column; a much smaller cmin makes the array big enough.
        # With ncell=1 it returns the weights at the last size, cmax.
        with contextlib.redirect_stdout(sink), contextlib.redirect_stderr(sink):
            w, _, _ = gs.declus(df, "X", "Y", "V", 0, noff, 1, cell / 64, cell)
        return np.asarray(w)

    return declus


def gslib_safe_data(n=300, seed=0):
    """Points at 0.05 + 0.1 m (and one at the corner): with cells of 1.6 no
    sample lies within GSLIB's 0.01 origin nudge of a cell boundary, on any
    of the 4 lattices shifted by 0.4."""
    rng = np.random.default_rng(seed)
    m = np.vstack(
        [rng.integers(0, 200, (n // 2, 2)), rng.integers(120, 135, (n // 2, 2))]
    )
    xy = np.vstack([[0.0, 0.0], 0.05 + 0.1 * m])
    v = np.r_[0.0, rng.normal(1.0, 0.1, n // 2), rng.normal(3.0, 0.1, n // 2)]
    return xy, v


def test_one_lattice_matches_gslib_declus_exactly(gslib):
    xy, v = gslib_safe_data()
    w_gs = gslib(xy, v, noff=1, cell=1.6)
    w, _ = declustering_weights(xy, cell=1.6, origins=1)
    np.testing.assert_allclose(w, w_gs, rtol=1e-12)


def test_four_lattices_differ_from_gslib_only_by_its_per_lattice_scaling(gslib):
    xy, v = gslib_safe_data()
    w_gs = gslib(xy, v, noff=4, cell=1.6)
    w, _ = declustering_weights(xy, cell=1.6, origins=4)
    # The partitions are the same; GSLIB scales each lattice's weights to sum
    # to one before averaging, we average the raw 1 / count.  The lattices
    # hold nearly the same number of occupied cells, so the two nearly agree.
    assert not np.allclose(w, w_gs, rtol=1e-9)
    np.testing.assert_allclose(w, w_gs, rtol=0.02)
    assert w @ v / len(v) == pytest.approx(w_gs @ v / len(v), rel=0.01)


def test_the_declustered_means_follow_gslib_over_the_same_sweep(gslib):
    coords, values = clustered(300, 2, seed=11)
    sizes, means = sweep(coords, values)
    means_gs = np.array(
        [gslib(coords, values, noff=4, cell=c) @ values / 300 for c in sizes]
    )
    # GSLIB's lattices start 0.01 below the minimum and are scaled one by
    # one.  Below a quarter of the span that moves the curve by about 1 % of
    # the departure; at cells near the span, where the shifted lattices hold
    # very different numbers of cells, by up to 10 %.
    gap = np.abs(means - values.mean()).max()
    small = sizes <= sizes[-1] / 4
    np.testing.assert_allclose(means[small], means_gs[small], atol=0.02 * gap)
    assert np.abs(means - means_gs).max() < 0.15 * gap
    _, cell = declustering_weights(coords, values)
    best_gs = sizes[np.argmax(np.abs(means_gs - values.mean()))]
    assert cell == pytest.approx(best_gs, rel=1e-12)


# --- hostile arguments (issue 16) ----------------------------------------------


@pytest.mark.parametrize("name", ["origins", "n_sizes"])
@pytest.mark.parametrize("value", [1001, 10**5, 10**12])
def test_lattice_counts_beyond_the_work_budget_are_refused(name, value):
    coords, values = clustered(50)
    with pytest.raises(ValueError, match=rf"{name} must be at most 1000, got {value}"):
        declustering_weights(coords, values, **{name: value})


def test_a_given_cell_still_checks_the_values_it_ignores():
    coords, values = clustered(50)
    with pytest.raises(ValueError, match=r"values must be a \(50,\) array"):
        declustering_weights(coords, values[:5], cell=1.0)
    with pytest.raises(TypeError, match="values must be array-like"):
        declustering_weights(coords, "abc", cell=1.0)
    nan_values = np.full(50, np.nan)
    w, cell = declustering_weights(coords, nan_values, cell=1.0)
    np.testing.assert_array_equal(w, declustering_weights(coords, cell=1.0)[0])


def test_coordinates_too_spread_for_a_cell_are_a_value_error():
    coords = np.array([[1e308, 0.0], [0.0, 1e308], [1.0, 1.0]])
    with pytest.raises(ValueError, match="too small for coordinates spread"):
        declustering_weights(coords, cell=1.0)
    with pytest.raises(ValueError, match="span more than float64 holds"):
        declustering_weights(np.array([[-1e308, 0.0], [1e308, 0.0]]), cell=1.0)
