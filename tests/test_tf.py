"""Tests for geoml_math.tf."""

from __future__ import annotations

import logging

import numpy as np
import pytest
import tensorflow as tf

from geoml_math.tf import (
    _helpers,
    batched_dataset,
    ensure_rank_2,
    pairwise_dist,
    silence_retracing_notices,
    training_step,
)

pytestmark = pytest.mark.tf


class _Capture(logging.Handler):
    def __init__(self):
        super().__init__()
        self.messages = []

    def emit(self, record):
        self.messages.append(record.getMessage())


_FRESH = iter(range(10**6))


def _retrace_six_times(module):
    """Trace a fresh tf.function six times (TF warns from the fifth)."""

    def fn(x):
        return x * 2.0

    fn.__module__ = module
    # TF counts retracing per code object: give each call its own
    fn.__code__ = fn.__code__.replace(co_name=f"fn_{next(_FRESH)}")
    f = tf.function(fn)
    logger = tf.get_logger()
    cap = _Capture()
    logger.addHandler(cap)
    try:
        for n in range(1, 7):
            f(tf.zeros([n], tf.float64))
    finally:
        logger.removeHandler(cap)
    return [m for m in cap.messages if "retracing" in m]


@pytest.fixture
def restore_silence():
    yield
    silence_retracing_notices(True)


def test_the_filter_is_installed_on_import():
    assert tf.get_logger().filters.count(_helpers._FILTER) == 1


def test_retracing_notices_about_geoml_functions_are_dropped():
    assert _retrace_six_times("geoml_math.interpolate._spline") == []


def test_retracing_notices_about_other_functions_pass(restore_silence):
    assert len(_retrace_six_times("user_model")) >= 1


def test_silence_false_lets_geoml_notices_through(restore_silence):
    silence_retracing_notices(False)
    assert tf.get_logger().filters.count(_helpers._FILTER) == 0
    assert len(_retrace_six_times("geoml_math.rbf._model")) >= 1


def test_silence_is_idempotent(restore_silence):
    for _ in range(3):
        silence_retracing_notices(True)
    assert tf.get_logger().filters.count(_helpers._FILTER) == 1


def test_silence_rejects_a_non_bool():
    with pytest.raises(TypeError, match="silence must be a bool"):
        silence_retracing_notices("yes")


def test_pairwise_dist_matches_scipy():
    from scipy.spatial.distance import cdist

    rng = np.random.default_rng(0)
    a, b = rng.normal(size=(7, 3)), rng.normal(size=(5, 3))
    np.testing.assert_allclose(pairwise_dist(a, b).numpy(), cdist(a, b), atol=1e-12)


def test_pairwise_dist_of_coincident_points_is_zero_not_nan():
    a = np.array([[1e3 + 0.1, 2e3 + 0.3, -7.7]])
    d = pairwise_dist(a, a).numpy()
    assert d.dtype == np.float64 and d[0, 0] == 0.0


def test_pairwise_dist_rejects_mismatched_columns():
    with pytest.raises(ValueError, match="same number of columns"):
        pairwise_dist(np.zeros((2, 3)), np.zeros((2, 2)))


def test_pairwise_dist_rejects_float32_tensors():
    with pytest.raises(TypeError, match="float64"):
        pairwise_dist(tf.zeros((2, 3), tf.float32), np.zeros((2, 3)))


def test_pairwise_dist_runs_inside_tf_function():
    f = tf.function(pairwise_dist)
    a = tf.constant([[0.0, 0.0], [3.0, 4.0]], tf.float64)
    np.testing.assert_allclose(f(a, a).numpy(), [[0.0, 5.0], [5.0, 0.0]])


def test_training_step_takes_one_gradient_step_and_returns_the_loss():
    v = tf.Variable([1.0, -2.0], dtype=tf.float64)
    opt = tf.keras.optimizers.SGD(learning_rate=0.1)
    value = training_step(opt, lambda: tf.reduce_sum(v**2), [v])
    assert float(value) == pytest.approx(5.0)
    np.testing.assert_allclose(v.numpy(), [1.0 - 0.2, -2.0 + 0.4])


def test_training_step_leaves_unused_variables_alone():
    v = tf.Variable(1.0, dtype=tf.float64)
    w = tf.Variable(7.0, dtype=tf.float64)
    training_step(tf.keras.optimizers.SGD(learning_rate=0.5), lambda: v * v, [v, w])
    assert float(w.numpy()) == 7.0 and float(v.numpy()) == 0.0


def test_training_step_rejects_a_loss_that_is_not_callable():
    v = tf.Variable(1.0, dtype=tf.float64)
    with pytest.raises(TypeError, match="loss must be a callable"):
        training_step(tf.keras.optimizers.SGD(), v * v, [v])


@pytest.mark.parametrize(
    ("shape", "expected"), [((4,), (4, 1)), ((4, 2), (4, 2)), ((0,), (0, 1))]
)
def test_ensure_rank_2_turns_rank_1_into_a_column(shape, expected):
    x = np.arange(int(np.prod(shape)), dtype=np.float64).reshape(shape)
    out = ensure_rank_2(x)
    assert tuple(out.shape) == expected
    np.testing.assert_array_equal(out.numpy().ravel(), x.ravel())


def test_ensure_rank_2_rejects_rank_3():
    with pytest.raises(ValueError, match="rank 1 or 2"):
        ensure_rank_2(np.zeros((2, 2, 2)))


def test_batched_dataset_serves_every_row_once_with_its_int64_index():
    y = np.arange(10.0)[:, None] * [1.0, 10.0]
    rows, index = [], []
    for r, i in batched_dataset(y, 3, shuffle=True):
        assert i.dtype == tf.int64 and r.dtype == tf.float64
        rows.append(r.numpy())
        index.append(i.numpy())
    rows, index = np.concatenate(rows), np.concatenate(index)
    assert sorted(index.tolist()) == list(range(10))
    np.testing.assert_array_equal(rows, y[index])


def test_batched_dataset_keeps_order_without_shuffle():
    batches = [i.numpy().tolist() for _, i in batched_dataset(np.zeros(5), 2, False)]
    assert batches == [[0, 1], [2, 3], [4]]


def test_batched_dataset_shuffles_when_asked():
    orders = {
        tuple(np.concatenate([i.numpy() for _, i in batched_dataset(np.zeros(50), 50)]))
        for _ in range(3)
    }
    assert orders != {tuple(range(50))}


def test_batched_dataset_rejects_a_zero_batch():
    with pytest.raises(ValueError, match="batch_size must be at least 1"):
        batched_dataset(np.zeros(3), 0)


@pytest.mark.parametrize("variables", [[1.0], np.zeros(3), [[]], b"x", 3])
def test_training_step_refuses_what_is_not_a_variable(variables):
    # an AttributeError from TensorFlow's tape, before
    opt = tf.keras.optimizers.SGD()
    with pytest.raises(TypeError, match="variables"):
        training_step(opt, lambda: tf.constant(1.0, tf.float64), variables)


def test_training_step_takes_a_keras_variable():
    import keras

    v = keras.Variable(3.0, dtype="float64")
    training_step(tf.keras.optimizers.SGD(learning_rate=0.25), lambda: v * v, [v])
    assert float(v.numpy()) == 1.5


@pytest.mark.parametrize("which", ["mat_a", "mat_b"])
@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_pairwise_dist_refuses_non_finite_points_naming_the_matrix(which, bad):
    a = np.zeros((2, 3))
    b = np.ones((3, 3))
    (a if which == "mat_a" else b)[1, 2] = bad
    with pytest.raises(ValueError, match=rf"{which} must be finite, but row 1"):
        pairwise_dist(a, b)


def test_pairwise_dist_whose_squares_overflow_is_a_value_error():
    a = np.array([[1e308, 0.0, 0.0]])
    b = np.array([[-1e308, 0.0, 0.0]])
    with pytest.raises(ValueError, match="overflow float64"):
        pairwise_dist(a, b)
    # Below the limit the answer is finite and right.
    d = pairwise_dist(a * 1e-160, b * 1e-160).numpy()
    assert np.isfinite(d).all() and d[0, 0] == pytest.approx(2e148, rel=1e-12)
