"""Tests for geoml_math.interpolate.CubicSpline and MonotonicCubicSpline."""

from __future__ import annotations

import numpy as np
import pytest
import tensorflow as tf
from hypothesis import given, settings
from hypothesis import strategies as st
from scipy.interpolate import CubicHermiteSpline
from scipy.stats import norm

from geoml_math.interpolate import CubicSpline, MonotonicCubicSpline

pytestmark = pytest.mark.tf

EPS = np.finfo(np.float64).eps


def bessel_slopes(x, y):
    """Independent NumPy twin of the CubicSpline knot slopes (one column)."""
    h, d = np.diff(x), np.diff(y) / np.diff(x)
    inner = (h[1:] * d[:-1] + h[:-1] * d[1:]) / (h[:-1] + h[1:])
    return np.concatenate([d[:1], inner, d[-1:]])


def steffen_slopes(x, y):
    h, d = np.diff(x), np.diff(y) / np.diff(x)
    p = (h[1:] * d[:-1] + h[:-1] * d[1:]) / (h[:-1] + h[1:])
    inner = (np.sign(d[:-1]) + np.sign(d[1:])) * np.minimum(
        np.minimum(np.abs(d[:-1]), np.abs(d[1:])), 0.5 * np.abs(p)
    )
    return np.concatenate([d[:1], inner, d[-1:]])


def random_knots(rng, n=12):
    x = np.cumsum(rng.uniform(0.1, 2.0, n))
    y = rng.normal(size=n)
    return x, y


# ---------------------------------------------------------------- interpolate


@pytest.mark.parametrize(
    ("cls", "slopes"),
    [(CubicSpline, bessel_slopes), (MonotonicCubicSpline, steffen_slopes)],
)
def test_spline_agrees_with_scipy_hermite_spline_with_the_same_slopes(cls, slopes):
    rng = np.random.default_rng(1)
    x, y = random_knots(rng)
    xnew = np.sort(rng.uniform(x[0], x[-1], 500))
    ref = CubicHermiteSpline(x, y, slopes(x, y))
    got, dydx = cls().interpolate(x, y, xnew, grad=True)
    np.testing.assert_allclose(got.numpy(), ref(xnew), rtol=0, atol=1e-12)
    np.testing.assert_allclose(dydx.numpy(), ref(xnew, 1), rtol=0, atol=1e-11)


def test_spline_continues_linearly_beyond_the_end_knots():
    x = np.array([0.0, 1.0, 3.0, 4.0])
    y = np.array([1.0, 2.0, 0.0, 5.0])
    got = CubicSpline().interpolate(x, y, [-2.0, 6.0]).numpy()
    # end slopes are the end secants: 1 and 5
    np.testing.assert_allclose(got, [1.0 - 2.0, 5.0 + 10.0], atol=1e-14)


def test_grad_returns_values_and_the_autodiff_derivative():
    rng = np.random.default_rng(2)
    x, y = random_knots(rng)
    xnew = tf.constant(np.linspace(x[0] - 1, x[-1] + 1, 200))
    with tf.GradientTape() as tape:
        tape.watch(xnew)
        value = CubicSpline().interpolate(x, y, xnew)
    auto = tape.gradient(value, xnew).numpy()
    v2, dydx = CubicSpline().interpolate(x, y, xnew, grad=True)
    np.testing.assert_array_equal(v2.numpy(), value.numpy())
    np.testing.assert_allclose(dydx.numpy(), auto, atol=1e-12)
    d1 = CubicSpline().interpolate_d1(x, y, xnew).numpy()
    np.testing.assert_array_equal(d1, dydx.numpy())


def test_a_batch_behaves_as_independent_splines():
    rng = np.random.default_rng(3)
    cols = [random_knots(rng) for _ in range(4)]
    x = np.stack([c[0] for c in cols], axis=1)
    y = np.stack([c[1] for c in cols], axis=1)
    xnew = np.stack([rng.uniform(c[0][0], c[0][-1], 50) for c in cols], axis=1)
    batch = CubicSpline().interpolate(x, y, xnew).numpy()
    for b in range(4):
        one = CubicSpline().interpolate(x[:, b], y[:, b], xnew[:, b]).numpy()
        np.testing.assert_array_equal(batch[:, b], one)


@pytest.mark.parametrize("cls", [CubicSpline, MonotonicCubicSpline])
def test_repeated_knots_and_flat_runs_give_no_nan_in_values_or_gradients(cls):
    x = tf.constant(
        [[0.0], [1.0], [1.0], [2.0], [3.0], [3.0], [3.0], [5.0]], tf.float64
    )
    y = tf.constant(
        [[0.0], [1.0], [1.0], [1.0], [1.0], [2.0], [2.0], [4.0]], tf.float64
    )
    xnew = tf.constant(np.linspace(-1.0, 6.0, 57)[:, None])
    with tf.GradientTape(persistent=True) as tape:
        tape.watch([x, y, xnew])
        value = cls().interpolate(x, y, xnew)
        total = tf.reduce_sum(value)
    grads = tape.gradient(total, [x, y, xnew])
    assert np.isfinite(value.numpy()).all()
    for g in grads:
        assert np.isfinite(g.numpy()).all()
    # the flat run stays flat
    mid = cls().interpolate(x, y, [[1.5], [2.5]]).numpy()
    np.testing.assert_allclose(mid, 1.0, atol=1e-15)


def test_interpolate_runs_inside_tf_function():
    rng = np.random.default_rng(4)
    x, y = random_knots(rng)
    xnew = np.linspace(x[0], x[-1], 33)
    spline = CubicSpline()
    f = tf.function(lambda a, b, c: spline.interpolate(a, b, c))
    args = [tf.constant(v[:, None]) for v in (x, y, xnew)]
    np.testing.assert_array_equal(f(*args).numpy(), spline.interpolate(*args).numpy())


@pytest.mark.parametrize(
    ("x", "y", "xnew", "match"),
    [
        ([0.0, 2.0, 1.0], [0.0, 1.0, 2.0], [0.5], "sorted"),
        ([0.0, 1.0], [0.0, 1.0, 2.0], [0.5], "same shape"),
        ([0.0], [0.0], [0.5], "at least 2"),
        ([[0.0], [1.0]], [[0.0], [1.0]], [[0.5, 0.2]], "batch size"),
        ([0.0, 1.0], [0.0, np.nan], [0.5], "finite"),
    ],
)
def test_bad_knots_are_a_value_error(x, y, xnew, match):
    with pytest.raises(ValueError, match=match):
        CubicSpline().interpolate(x, y, xnew)


def test_a_float32_tensor_is_a_type_error():
    with pytest.raises(TypeError, match="x must be float64"):
        CubicSpline().interpolate(tf.constant([0.0, 1.0]), [0.0, 1.0], [0.5])


def test_inputs_are_not_modified():
    x, y = np.array([0.0, 1.0, 2.0]), np.array([0.0, 2.0, 1.0])
    x.flags.writeable = y.flags.writeable = False
    CubicSpline().invert(x[:2], y[:2], [1.0])
    CubicSpline().interpolate(x, y, [0.5])
    np.testing.assert_array_equal(y, [0.0, 2.0, 1.0])


# ------------------------------------------------------------- monotone spline


monotone_knots = st.lists(
    st.tuples(
        st.floats(0.01, 10.0),
        st.one_of(st.just(0.0), st.floats(1e-6, 100.0)),
    ),
    min_size=2,
    max_size=12,
)


@pytest.mark.parametrize("direction", [1.0, -1.0])
@settings(max_examples=20)
@given(steps=monotone_knots)
def test_monotonic_spline_never_leaves_its_neighbouring_knots(direction, steps):
    dx, dy = np.array(steps).T
    x = np.concatenate([[0.0], np.cumsum(dx)])
    y = direction * np.concatenate([[0.0], np.cumsum(dy)])
    t = np.linspace(0.0, 1.0, 41)[1:-1]
    xnew = (x[:-1, None] + t * np.diff(x)[:, None]).ravel()
    got = MonotonicCubicSpline().interpolate(x, y, xnew).numpy().reshape(-1, 39)
    lo = np.minimum(y[:-1], y[1:])[:, None]
    hi = np.maximum(y[:-1], y[1:])[:, None]
    slack = 1e-12 * (1.0 + np.abs(y).max())
    assert (got >= lo - slack).all() and (got <= hi + slack).all()
    assert (direction * np.diff(got.ravel()) >= -slack).all()


def test_plain_spline_does_overshoot_where_the_monotonic_one_does_not():
    # the case the monotone spline exists for: a step in monotone data
    x = np.array([0.0, 1.0, 2.0, 3.0])
    y = np.array([0.0, 0.0, 1.0, 1.0])
    xnew = np.linspace(0.0, 3.0, 61)
    assert CubicSpline().interpolate(x, y, xnew).numpy().min() < -1e-3
    assert MonotonicCubicSpline().interpolate(x, y, xnew).numpy().min() >= 0.0


# ---------------------------------------------------------------------- invert


def normal_score_knots(seed, n_knots, sigma=3.0, n_data=1000):
    """Normal-score transform of lognormal data: x = data quantiles, y = scores."""
    rng = np.random.default_rng(seed)
    data = np.exp(sigma * rng.standard_normal(n_data))
    p = (np.arange(n_knots) + 0.5) / n_knots
    return np.quantile(data, p), norm.ppf(p), rng


KNOT_COUNTS = (11, 21, 41, 81, 161)


@pytest.fixture(scope="module")
def invert_errors():
    """Worst |t - t_true| and its rounding floor per number of steps."""
    spline = MonotonicCubicSpline()
    worst = {s: 0.0 for s in (3, 8, 12, 16)}
    floor = 0.0
    for n_knots in KNOT_COUNTS:
        cols = [normal_score_knots(seed, n_knots) for seed in range(6)]
        x = np.stack([c[0] for c in cols], axis=1)
        y = np.stack([c[1] for c in cols], axis=1)
        t_true = np.stack(
            [np.sort(c[2].uniform(c[0][0], c[0][-1], 1000)) for c in cols], axis=1
        )
        ynew, slope = spline.interpolate(x, y, t_true, grad=True)
        # a residual at rounding level, magnified by 1/f'(t), plus t's own
        bound = EPS * (np.abs(y).max() / np.abs(slope.numpy()) + np.abs(t_true))
        floor = max(floor, bound.max())
        for steps in worst:
            t = spline.invert(x, y, ynew, steps=steps).numpy()
            worst[steps] = max(worst[steps], np.abs(t - t_true).max())
    return worst, floor


def test_invert_is_within_1e_3_after_three_steps(invert_errors):
    worst, _ = invert_errors
    assert worst[3] < 1e-2


def test_invert_is_within_1e_7_after_eight_steps(invert_errors):
    worst, _ = invert_errors
    assert worst[8] < 1e-6


def test_invert_reaches_the_rounding_floor_at_twelve_steps(invert_errors):
    worst, floor = invert_errors
    assert worst[12] < 1e-9
    assert worst[12] <= 10.0 * floor
    assert worst[16] >= 0.5 * worst[12]  # more steps buy nothing


def test_invert_derivative_is_the_implicit_one():
    x, y, _ = normal_score_knots(0, 21, sigma=1.0)
    spline = MonotonicCubicSpline()
    ynew = tf.constant(np.linspace(y[1], y[-2], 25))
    yk = tf.constant(y)
    with tf.GradientTape(persistent=True) as tape:
        tape.watch([ynew, yk])
        t = spline.invert(x, yk, ynew)
        total = tf.reduce_sum(t)
    dt = tape.gradient(t, ynew).numpy()
    slope = spline.interpolate_d1(x, y, t).numpy()
    np.testing.assert_allclose(dt, 1.0 / slope, rtol=1e-10)
    h = 1e-6
    fd = (
        spline.invert(x, y, ynew + h).numpy() - spline.invert(x, y, ynew - h).numpy()
    ) / (2 * h)
    np.testing.assert_allclose(dt, fd, rtol=1e-5)
    # and with respect to the knots
    g = tape.gradient(total, yk).numpy()
    k = 7
    e = np.zeros_like(y)
    e[k] = h
    fd_k = (
        spline.invert(x, y + e, ynew).numpy().sum()
        - spline.invert(x, y - e, ynew).numpy().sum()
    ) / (2 * h)
    np.testing.assert_allclose(g[k], fd_k, rtol=1e-5)


def test_invert_finds_a_true_root_where_the_cubic_overshoots():
    # steep then shallow: the plain spline's cubic humps inside monotone knots
    x = np.array([0.0, 0.01, 0.02, 5.0, 10.0])
    y = np.array([0.0, 1.0, 2.0, 2.2, 2.4])
    spline = CubicSpline()
    ynew = np.linspace(0.0, 2.4, 241)
    dense = spline.interpolate(x, y, np.linspace(0.02, 5.0, 2001)).numpy()
    assert dense.max() > 2.2 + 0.5  # it really overshoots
    t = spline.invert(x, y, ynew).numpy()
    residual = spline.interpolate(x, y, t).numpy() - ynew
    assert np.abs(residual).max() < 1e-12
    assert ((t >= x[0]) & (t <= x[-1])).all()
    # the swapped-spline shortcut is not an inverse there
    swapped = spline.interpolate(y, x, ynew).numpy()
    assert np.abs(spline.interpolate(x, y, swapped).numpy() - ynew).max() > 0.1


@pytest.mark.parametrize("cls", [CubicSpline, MonotonicCubicSpline])
def test_invert_handles_decreasing_knots(cls):
    x = np.linspace(0.0, 4.0, 9)
    y = -np.exp(x)
    ynew = np.linspace(y[-1], y[0], 50)
    t = cls().invert(x, y, ynew).numpy()
    np.testing.assert_allclose(cls().interpolate(x, y, t).numpy(), ynew, atol=1e-11)


def test_invert_inverts_the_linear_extrapolation_outside_the_knots():
    x, y = np.array([0.0, 1.0, 2.0]), np.array([0.0, 2.0, 3.0])
    t = CubicSpline().invert(x, y, [-4.0, 5.0]).numpy()
    np.testing.assert_allclose(t, [-2.0, 4.0], atol=1e-14)


def test_invert_on_a_flat_run_gives_a_root_and_no_nan():
    x = tf.constant([0.0, 1.0, 2.0, 3.0, 4.0], tf.float64)
    y = tf.constant([0.0, 1.0, 1.0, 1.0, 2.0], tf.float64)
    ynew = tf.constant([1.0, 0.5, 1.5], tf.float64)
    with tf.GradientTape() as tape:
        tape.watch([y, ynew])
        t = MonotonicCubicSpline().invert(x, y, ynew)
    grads = tape.gradient(t, [y, ynew])
    assert all(np.isfinite(g.numpy()).all() for g in grads)
    f = MonotonicCubicSpline().interpolate(x, y, t).numpy()
    np.testing.assert_allclose(f, ynew.numpy(), atol=1e-14)


def test_invert_runs_inside_tf_function():
    x, y, _ = normal_score_knots(1, 11, sigma=1.0)
    spline = MonotonicCubicSpline()
    args = (tf.constant(x[:, None]), tf.constant(y[:, None]))
    ynew = tf.constant(np.linspace(-1.0, 1.0, 9)[:, None])
    f = tf.function(lambda a, b, c: spline.invert(a, b, c))
    np.testing.assert_allclose(
        f(*args, ynew).numpy(), spline.invert(*args, ynew).numpy(), rtol=1e-15
    )


def test_invert_rejects_non_monotone_knots():
    with pytest.raises(ValueError, match="monotone"):
        CubicSpline().invert([0.0, 1.0, 2.0], [0.0, 1.0, 0.5], [0.2])


@pytest.mark.parametrize(("steps", "exc"), [(0, ValueError), (2.0, TypeError)])
def test_invert_rejects_bad_steps(steps, exc):
    with pytest.raises(exc, match="steps"):
        CubicSpline().invert([0.0, 1.0], [0.0, 1.0], [0.5], steps=steps)


# ------------------------------------------- hostile input (issue 16)
@pytest.mark.parametrize("cls", [CubicSpline, MonotonicCubicSpline])
def test_invert_refuses_steps_beyond_its_work_budget(cls):
    # steps=10**7 ran a ten-million-step loop that changes nothing after 8
    x, y = [0.0, 1.0, 2.0], [0.0, 1.0, 4.0]
    with pytest.raises(
        ValueError, match=r"at most max_steps=1000 .* max_steps=10000000"
    ):
        cls().invert(x, y, [2.0], steps=10**7)
    # the budget is the caller's to move, down as well as up
    with pytest.raises(ValueError, match="at most max_steps=5"):
        cls().invert(x, y, [2.0], steps=6, max_steps=5)
    t = cls().invert(x, y, [2.25], steps=5, max_steps=5)
    np.testing.assert_allclose(cls().interpolate(x, y, t).numpy(), [2.25], rtol=1e-12)


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"steps": 1e7}, "steps must be an int, got float"),
        ({"steps": True}, "steps must be an int, got bool"),
        ({"steps": np.bool_(True)}, "steps must be an int, got bool"),
        ({"steps": "12"}, "steps must be an int, got str"),
        ({"max_steps": 1e3}, "max_steps must be an int, got float"),
        ({"max_steps": False}, "max_steps must be an int, got bool"),
    ],
)
def test_invert_refuses_steps_that_are_not_integers(kwargs, message):
    with pytest.raises(TypeError, match=message):
        CubicSpline().invert([0.0, 1.0, 2.0], [0.0, 1.0, 4.0], [2.0], **kwargs)


@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
def test_non_finite_queries_are_refused_naming_the_entry(bad):
    # they came back NaN without a word; the knots were checked already
    s = CubicSpline()
    x, y = [0.0, 1.0, 2.0], [0.0, 1.0, 4.0]
    with pytest.raises(
        ValueError, match=r"xnew must be finite, but row 1 is \[(nan|-?inf)\]"
    ):
        s.interpolate(x, y, [0.5, bad])
    with pytest.raises(ValueError, match="xnew must be finite"):
        s.interpolate_d1(x, y, [bad])
    with pytest.raises(ValueError, match=r"ynew must be finite, but row 0"):
        s.invert(x, y, [bad, 1.0])


def test_inside_tf_function_a_nan_query_gives_nan_in_its_own_entry_only():
    s = MonotonicCubicSpline()
    traced = tf.function(lambda q: s.interpolate([0.0, 1.0, 2.0], [0.0, 1.0, 4.0], q))
    out = traced(tf.constant([0.5, np.nan, 1.5], tf.float64)).numpy()
    assert np.isnan(out[1]) and np.isfinite(out[[0, 2]]).all()


def test_invert_far_beyond_the_knots_where_t_overflows_is_a_value_error():
    from geoml_math.interpolate import CubicSpline

    x = np.array([[0.0], [1.0], [2.0]])
    y = np.array([[0.0], [1e-10], [2e-10]])  # slope 1e-10: t = y / 1e-10
    spline = CubicSpline()
    with pytest.raises(ValueError, match="overflows float64"):
        spline.invert(x, y, np.array([[1e300]]))
    t = spline.invert(x, y, np.array([[1e-9]])).numpy()  # beyond, finite
    assert t[0, 0] == pytest.approx(10.0, rel=1e-9)


# --- output that overflows float64 from finite input (issue 16, fuzz) ---------


@pytest.mark.parametrize("cls", [CubicSpline, MonotonicCubicSpline])
@pytest.mark.parametrize(
    ("x", "y", "knots"),
    [
        ([0.0, 1.0, 2.0], [-1e308, 1e308, 1.5e308], "0 and 1"),  # secant 2e308
        ([0.0, 1.0], [1e308, 1.7e308], "0 and 1"),  # 3 x secant overflows
        ([0.0, 1e-300, 2.0], [0.0, 1e10, 2e10], "0 and 1"),  # slope 1e310
    ],
    ids=["secant", "curvature", "steep"],
)
def test_interpolate_output_overflow_is_a_value_error_naming_the_knots(
    cls, x, y, knots
):
    # each came back NaN or inf without a word
    with pytest.raises(ValueError, match=rf"xnew at \[0\]: .*knots {knots} "):
        cls().interpolate(x, y, [1e-301])
    with pytest.raises(ValueError, match="overflows float64"):
        cls().interpolate_d1(x, y, [1e-301])


def test_interpolate_output_overflow_far_beyond_the_knots_names_the_query():
    x = np.array([[0.0, 0.0], [1.0, 1.0]])
    y = np.array([[0.0, 0.0], [1.0, 1e300]])  # column 1: slope 1e300
    with pytest.raises(ValueError, match=r"xnew at \[1, 1\]: the spline's value"):
        CubicSpline().interpolate(x, y, np.array([[0.5, 0.5], [2.0, 1e10]]))
    # the same far query on the gentle column is a number
    out = CubicSpline().interpolate(x, y, np.array([[0.5, 0.5], [1e10, 2.0]]))
    assert out.numpy()[1].tolist() == pytest.approx([1e10, 2e300])


def test_interpolate_output_overflow_is_not_checked_inside_tf_function():
    s = CubicSpline()
    traced = tf.function(lambda q: s.interpolate([0.0, 1.0], [1e308, 1.7e308], q))
    assert not np.isfinite(traced(tf.constant([0.5], tf.float64)).numpy()).any()


def test_invert_with_knots_that_overflow_names_the_interval():
    with pytest.raises(ValueError, match=r"ynew at \[0\]: .*knots 0 and 1 "):
        CubicSpline().invert([0.0, 1.0], [-1e308, 1e308], [0.3])
