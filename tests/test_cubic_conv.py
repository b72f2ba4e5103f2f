"""Tests for the cubic convolution interpolators of geoml_math.interpolate."""

from __future__ import annotations

import numpy as np
import pytest
import tensorflow as tf

from geoml_math.interpolate import (
    CubicConv1D,
    CubicConv2DFull,
    CubicConv2DSeparable,
    CubicConv3DSeparable,
    CubicConvND,
)

pytestmark = pytest.mark.tf

SEPARABLE = {1: CubicConv1D, 2: CubicConv2DSeparable, 3: CubicConv3DSeparable}


def axes_for(d):
    """Uneven per-axis step, origin away from 0, few nodes (border-heavy)."""
    sizes = (7, 5, 4, 3)[:d]
    return [100.0 * k + 0.5 * (k + 1) * np.arange(n) for k, n in enumerate(sizes)]


def node_coords(axes):
    mesh = np.meshgrid(*axes, indexing="ij")
    return np.stack([m.ravel(order="F") for m in mesh], axis=1)


def quadratic(p, axes):
    """A full quadratic (cross terms included) and its gradient."""
    c = np.array([a[0] + 0.37 * (a[-1] - a[0]) for a in axes])
    q = p - c
    d = p.shape[1]
    A = np.arange(1.0, d * d + 1).reshape(d, d) / d
    A = A + A.T
    b = np.linspace(-1.0, 2.0, d)
    value = 3.0 + q @ b + 0.5 * np.einsum("ni,ij,nj->n", q, A, q)
    return value, b + q @ A


def queries(axes, rng, n=200):
    """Random points, points in the border intervals, and every node."""
    lo = np.array([a[0] for a in axes])
    hi = np.array([a[-1] for a in axes])
    step = np.array([a[1] - a[0] for a in axes])
    inner = rng.uniform(lo, hi, (n, len(axes)))
    first = lo + rng.uniform(0, 1, (n // 4, len(axes))) * step
    last = hi - rng.uniform(0, 1, (n // 4, len(axes))) * step
    return np.concatenate([inner, first, last, node_coords(axes), hi[None, :]])


def dense(mat):
    w, i = mat.weights.numpy(), mat.index.numpy()
    out = np.zeros((w.shape[0], mat.full_size))
    np.add.at(out, (np.repeat(np.arange(w.shape[0]), w.shape[1]), i.ravel()), w.ravel())
    return out


CLASSES = [
    (CubicConv1D, 1),
    (CubicConv2DSeparable, 2),
    (CubicConv3DSeparable, 3),
    (CubicConv2DFull, 2),
    (CubicConvND, 2),
    (CubicConvND, 3),
    (CubicConvND, 4),
]


@pytest.mark.parametrize(("cls", "d"), CLASSES)
def test_quadratics_are_reproduced_everywhere_including_the_border(cls, d):
    axes = axes_for(d)
    f = cls(axes)
    p = queries(axes, np.random.default_rng(d))
    values, _ = quadratic(node_coords(axes), axes)
    got = f.interpolate(values, p).numpy()
    np.testing.assert_allclose(got, quadratic(p, axes)[0], rtol=0, atol=1e-9)


@pytest.mark.parametrize(("cls", "d"), CLASSES)
def test_derivatives_are_per_coordinate_unit_and_exact_for_quadratics(cls, d):
    axes = axes_for(d)
    f = cls(axes)
    p = queries(axes, np.random.default_rng(10 + d), n=80)
    values, _ = quadratic(node_coords(axes), axes)
    grad = quadratic(p, axes)[1]
    for ax in range(d):
        got = f.make_interpolation_matrix(p, derivative=ax).matmul(values).numpy()
        np.testing.assert_allclose(got, grad[:, ax], rtol=0, atol=1e-8)


def keys_kernel(s):
    s = np.abs(s)
    return np.where(
        s <= 1,
        1.5 * s**3 - 2.5 * s**2 + 1,
        np.where(s < 2, -0.5 * s**3 + 2.5 * s**2 - 4 * s + 2, 0.0),
    )


def test_interior_values_are_keys_kernel_sums():
    axis = np.linspace(0.0, 9.0, 10)
    rng = np.random.default_rng(5)
    v = rng.normal(size=10)
    x = rng.uniform(1.0, 8.0, 50)  # stencils entirely inside the grid
    ref = (v[None, :] * keys_kernel(x[:, None] - axis[None, :])).sum(axis=1)
    np.testing.assert_allclose(CubicConv1D([axis]).interpolate(v, x), ref, atol=1e-14)


def test_the_border_uses_keys_virtual_nodes():
    axis = np.arange(5.0)
    v = np.array([1.0, -2.0, 0.5, 3.0, 1.0])
    virtual = 3 * v[0] - 3 * v[1] + v[2]
    ext = np.concatenate([[virtual], v])
    x = np.array([0.3, 0.75])
    ref = (ext[None, :] * keys_kernel(x[:, None] - np.arange(-1.0, 5.0))).sum(axis=1)
    np.testing.assert_allclose(CubicConv1D([axis]).interpolate(v, x), ref, atol=1e-14)


@pytest.mark.parametrize("derivative", [-1, 0, 1])
def test_2d_full_is_the_2d_separable_interpolant(derivative):
    axes = axes_for(2)
    p = queries(axes, np.random.default_rng(7))
    full = CubicConv2DFull(axes).make_interpolation_matrix(p, derivative)
    sep = CubicConv2DSeparable(axes).make_interpolation_matrix(p, derivative)
    assert full.weights.shape[1] == 16
    np.testing.assert_allclose(dense(full), dense(sep), atol=1e-13)
    v = np.random.default_rng(8).normal(size=full.full_size)
    np.testing.assert_allclose(full.matmul(v), sep.matmul(v), atol=1e-12)


@pytest.mark.parametrize("d", [1, 2, 3])
@pytest.mark.parametrize("derivative", [-1, 0])
def test_nd_equals_the_separable_classes(d, derivative):
    axes = axes_for(d)
    p = queries(axes, np.random.default_rng(20 + d), n=60)
    v = np.random.default_rng(9).normal(size=(int(np.prod([len(a) for a in axes])), 2))
    nd = CubicConvND(axes).make_interpolation_matrix(p, derivative)
    sep = SEPARABLE[d](axes).make_interpolation_matrix(p, derivative)
    assert nd.weights.shape[1] == 4**d and sep.weights.shape[1] == 4**d
    np.testing.assert_allclose(nd.matmul(v), sep.matmul(v), atol=1e-12)
    np.testing.assert_allclose(dense(nd), dense(sep), atol=1e-13)


def test_matrix_rows_are_sparse_weights_and_in_range_indices():
    axes = axes_for(3)
    mat = CubicConv3DSeparable(axes).make_interpolation_matrix(
        queries(axes, np.random.default_rng(1), n=30)
    )
    assert mat.index.dtype == tf.int64 and mat.weights.dtype == tf.float64
    idx = mat.index.numpy()
    assert idx.min() >= 0 and idx.max() < mat.full_size == 7 * 5 * 4
    np.testing.assert_allclose(mat.weights.numpy().sum(axis=1), 1.0, atol=1e-13)


def test_matmul_power_raises_each_weight():
    axes = axes_for(2)
    mat = CubicConv2DSeparable(axes).make_interpolation_matrix(
        queries(axes, np.random.default_rng(2), n=30)
    )
    v = np.random.default_rng(3).uniform(size=mat.full_size)
    np.testing.assert_allclose(
        mat.matmul(v, power=2.0), dense(mat) ** 2 @ v, atol=1e-13
    )
    full = CubicConv2DFull(axes).make_interpolation_matrix(
        queries(axes, np.random.default_rng(2), n=30)
    )
    np.testing.assert_allclose(
        full.matmul(v, power=2.0), dense(mat) ** 2 @ v, atol=1e-13
    )


def test_outer_product_of_1d_matrices_is_the_2d_matrix_in_fortran_order():
    axes = axes_for(2)
    p = queries(axes, np.random.default_rng(4), n=30)
    mx = CubicConv1D([axes[0]]).make_interpolation_matrix(p[:, 0])
    my = CubicConv1D([axes[1]]).make_interpolation_matrix(p[:, 1])
    both = mx.outer_product(my)
    sep = CubicConv2DSeparable(axes).make_interpolation_matrix(p)
    assert both.full_size == 7 * 5
    np.testing.assert_allclose(dense(both), dense(sep), atol=1e-14)


def test_separable_matrices_store_factors_not_4_to_the_d_products():
    # 1e6 queries on a 200**3 grid: the factors need 8 d * 4 bytes per query
    axis = np.arange(200.0)
    f = CubicConv3DSeparable([axis, axis, axis])
    p = np.random.default_rng(0).uniform(0, 199, (20000, 3))
    mat = f.make_interpolation_matrix(p)
    stored = sum(w.numpy().nbytes + i.numpy().nbytes for w, i in mat._factors)
    assert mat.full_size == 200**3
    assert stored / len(p) <= 3 * 4 * 16  # 192 bytes, not 64 * 16 = 1024


def test_interpolate_gradient_takes_one_direction_per_point_or_one_for_all():
    axes = axes_for(3)
    f = CubicConv3DSeparable(axes)
    p = queries(axes, np.random.default_rng(6), n=40)
    values, _ = quadratic(node_coords(axes), axes)
    grad = quadratic(p, axes)[1]
    dirs = np.random.default_rng(7).normal(size=p.shape)
    got = f.interpolate_gradient(values, p, dirs).numpy()
    np.testing.assert_allclose(got, (grad * dirs).sum(axis=1), atol=1e-8)
    one = f.interpolate_gradient(values, p, [0.0, 0.0, 2.0]).numpy()
    np.testing.assert_allclose(one, 2.0 * grad[:, 2], atol=1e-8)


def test_several_value_columns_interpolate_independently():
    axes = axes_for(2)
    f = CubicConv2DSeparable(axes)
    p = queries(axes, np.random.default_rng(8), n=20)
    v = np.random.default_rng(9).normal(size=(35, 3))
    both = f.interpolate(v, p).numpy()
    for c in range(3):
        np.testing.assert_allclose(both[:, c], f.interpolate(v[:, c], p), atol=1e-14)


@pytest.mark.parametrize(("cls", "d"), [(CubicConv3DSeparable, 3), (CubicConvND, 2)])
def test_gradients_with_respect_to_values_are_the_matrix_columns(cls, d):
    axes = axes_for(d)
    f = cls(axes)
    p = queries(axes, np.random.default_rng(11), n=20)
    v = tf.Variable(np.random.default_rng(12).normal(size=f.full_size))
    with tf.GradientTape() as tape:
        total = tf.reduce_sum(f.interpolate(v, p))
    g = tf.convert_to_tensor(tape.gradient(total, v)).numpy()
    np.testing.assert_allclose(g, dense(f.make_interpolation_matrix(p)).sum(axis=0))


def test_interpolation_is_traceable_inside_tf_function():
    axes = axes_for(3)
    f = CubicConv3DSeparable(axes)
    p = queries(axes, np.random.default_rng(13), n=20)
    v = np.random.default_rng(14).normal(size=f.full_size)
    traced = tf.function(lambda vals, pts: f.interpolate(vals, pts))
    np.testing.assert_allclose(
        traced(tf.constant(v), tf.constant(p)).numpy(), f.interpolate(v, p).numpy()
    )


def test_a_query_outside_the_grid_is_a_value_error():
    axis = np.linspace(0.0, 4.0, 5)
    f = CubicConv2DSeparable([axis, axis])
    with pytest.raises(ValueError, match=r"1 of 2 queries lie outside the grid") as e:
        f.interpolate(np.zeros(25), [[1.0, 1.0], [1.0, 4.01]])
    # plain numbers, not NumPy reprs
    assert "row 1, axis 1, value 4.01, grid spans [0.0, 4.0]" in str(e.value)


def test_a_query_outside_the_grid_fails_inside_tf_function_too():
    axis = np.linspace(0.0, 4.0, 5)
    f = CubicConv1D([axis])
    traced = tf.function(lambda pts: f.interpolate(tf.constant(axis), pts))
    with pytest.raises(tf.errors.InvalidArgumentError, match="outside the grid"):
        traced(tf.constant([[-0.5]], tf.float64))


def test_a_query_on_the_edge_within_rounding_is_inside():
    axis = 6e6 + np.linspace(0.0, 4.0, 5)
    got = CubicConv1D([axis]).interpolate(axis - 6e6, [axis[-1] + 1e-9]).numpy()
    np.testing.assert_allclose(got, [4.0], atol=1e-8)


def test_a_grid_object_with_a_grid_attribute_is_accepted():
    class Grid:
        grid = (np.linspace(0.0, 1.0, 4), np.linspace(0.0, 2.0, 3))

    assert CubicConv2DSeparable(Grid()).shape == (4, 3)


@pytest.mark.parametrize(
    ("grid", "exc", "match"),
    [
        ([np.array([0.0, 1.0, 3.0, 4.0])], ValueError, "evenly spaced"),
        ([np.array([0.0, 1.0])], ValueError, "at least 3 nodes"),
        ([np.array([3.0, 2.0, 1.0])], ValueError, "increasing"),
        ([np.zeros((3, 3))], ValueError, "1-D"),
        ([["a", "b", "c"]], TypeError, "real numbers"),
    ],
)
def test_bad_grids_are_rejected(grid, exc, match):
    with pytest.raises(exc, match=match):
        CubicConv1D(grid)


def test_the_number_of_axes_must_match_the_class():
    with pytest.raises(ValueError, match="grid must have 3 axes, got 2"):
        CubicConv3DSeparable([np.arange(4.0), np.arange(4.0)])


@pytest.mark.parametrize(("derivative", "exc"), [(2, ValueError), (0.0, TypeError)])
def test_bad_derivative_is_rejected(derivative, exc):
    f = CubicConv2DSeparable([np.arange(4.0), np.arange(4.0)])
    with pytest.raises(exc, match="derivative"):
        f.make_interpolation_matrix([[1.0, 1.0]], derivative)


def test_values_of_the_wrong_length_are_rejected():
    f = CubicConv2DSeparable([np.arange(4.0), np.arange(4.0)])
    with pytest.raises(ValueError, match=r"values must be \(16,\)"):
        f.interpolate(np.zeros(15), [[1.0, 1.0]])


def test_inputs_are_not_modified():
    axis = np.arange(5.0)
    v, p = axis**2, np.array([[0.5], [3.5]])
    v.flags.writeable = p.flags.writeable = False
    CubicConv1D([axis]).interpolate(v, p)
    np.testing.assert_array_equal(v, axis**2)


def test_the_xla_kernels_for_large_batches_match_the_plain_ones():
    from geoml_math.interpolate import _keys, _matrix

    axes = axes_for(3)
    f = CubicConv3DSeparable(axes)
    rng = np.random.default_rng(15)
    lo = np.array([a[0] for a in axes])
    hi = np.array([a[-1] for a in axes])
    p = rng.uniform(lo, hi, (_keys.XLA_MIN_QUERIES, 3))
    v = tf.constant(rng.normal(size=f.full_size))
    mat = f.make_interpolation_matrix(p)  # XLA stencils and product
    ws = [w for w, _ in mat._factors]
    ids = [i for _, i in mat._factors]
    plain = _matrix._separable_apply_eager(v, ws, ids, f.shape, False).numpy()
    np.testing.assert_allclose(mat.matmul(v).numpy(), plain, atol=1e-13)
    np.testing.assert_allclose(
        f.interpolate(v, p[:100]).numpy(), plain[:100], atol=1e-13
    )


# ------------------------------------------- hostile input (issue 16)
@pytest.mark.parametrize(
    "power, error, message",
    [
        (np.nan, ValueError, "whole number from 1"),
        (0.5, ValueError, "fractional power is NaN"),
        (0, ValueError, "whole number from 1"),
        (-1, ValueError, "whole number from 1"),
        (-1e308, ValueError, "whole number from 1"),
        ([], TypeError, "power must be a number, got list"),
        ("2", TypeError, "power must be a number, got str"),
        (True, TypeError, "power must be a number, got bool"),
    ],
)
@pytest.mark.parametrize("cls", [CubicConv2DSeparable, CubicConv2DFull, CubicConvND])
def test_matmul_refuses_a_power_that_is_not_a_whole_number_from_one(
    cls, power, error, message
):
    # NaN and negative powers gave NaN or inf; a list, TensorFlow's own
    # InvalidArgumentError from Pow
    axes = [np.linspace(0.0, 4.0, 5)] * 2
    mat = cls(axes).make_interpolation_matrix([[1.5, 2.5]])
    with pytest.raises(error, match=message):
        mat.matmul(np.zeros(25), power=power)


def test_matmul_takes_integral_powers_of_any_numeric_type():
    axes = [np.linspace(0.0, 4.0, 5)] * 2
    mat = CubicConv2DSeparable(axes).make_interpolation_matrix([[1.5, 2.5]])
    v = np.arange(25.0)
    ref = mat.matmul(v, power=2.0).numpy()
    for p in (2, np.int64(2), np.float32(2.0)):
        np.testing.assert_array_equal(mat.matmul(v, power=p).numpy(), ref)


def test_interpolate_gradient_refuses_non_finite_directions():
    axes = [np.linspace(0.0, 4.0, 5)] * 2
    f = CubicConv2DSeparable(axes)
    with pytest.raises(ValueError, match=r"directions must be finite, but row 1"):
        f.interpolate_gradient(
            np.zeros(25), [[1.0, 1.0]] * 2, [[1.0, 0.0], [np.nan, 0.0]]
        )


def test_a_nan_node_value_reaches_only_the_queries_whose_stencil_holds_it():
    axis = np.linspace(0.0, 9.0, 10)
    f = CubicConv1D([axis])
    v = np.zeros(10)
    v[7] = np.nan
    out = f.interpolate(v, [0.5, 4.5, 5.5, 8.5]).numpy()
    # stencils: nodes 0-3, 3-6, 4-7, 6-9
    assert np.isfinite(out[:2]).all() and np.isnan(out[2:]).all()


def test_non_finite_coordinates_fail_inside_tf_function_too():
    f = CubicConv1D([np.linspace(0.0, 4.0, 5)])
    traced = tf.function(lambda q: f.interpolate(np.arange(5.0), q), autograph=False)
    with pytest.raises(
        tf.errors.InvalidArgumentError, match="coordinates must be finite"
    ):
        traced(tf.constant([[1.0], [np.nan]], tf.float64))
