"""geoml_math.rbf's TensorFlow core: solve_hermite and field."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
import tensorflow as tf

from geoml_math.rbf import HermiteRBF, field, solve_hermite

pytestmark = pytest.mark.tf

MINE = np.array([5.5e5, 6.0e6, 1.2e3])
RADIUS = 50.0


def fibonacci_sphere(n):
    """n unit vectors spread evenly over the sphere."""
    i = np.arange(n) + 0.5
    polar = np.arccos(1.0 - 2.0 * i / n)
    azim = np.pi * (1.0 + 5.0**0.5) * i
    return np.column_stack(
        [np.cos(azim) * np.sin(polar), np.sin(azim) * np.sin(polar), np.cos(polar)]
    )


@pytest.fixture(scope="module")
def unit():
    return fibonacci_sphere(300)


@pytest.fixture(scope="module")
def mine_sphere(unit):
    return HermiteRBF(MINE + RADIUS * unit, normals=unit)


def test_singular_system_in_solve_hermite_warns_and_never_gives_nan():
    c = tf.constant([[0.0, 0.0], [0.0, 0.0], [1.0, 0.0], [0.0, 1.0]], tf.float64)
    v = tf.constant([0.0, 1.0, 1.0, 2.0], tf.float64)
    with pytest.warns(UserWarning, match="least squares.*Duplicate centres"):
        alpha, _, drift = solve_hermite(c, v)
    value, _ = field(c, c, alpha, None, None, drift)
    assert np.isfinite(value.numpy()).all()
    # the least-squares answer: the two copies, asked for 0 and 1, get the
    # mean, the other centres their values, with weights of the data's size
    np.testing.assert_allclose(value.numpy(), [0.5, 0.5, 1.0, 2.0], atol=1e-12)
    assert np.abs(alpha.numpy()).max() < 1e-6


def duplicated_centre(same_value=True):
    """15 random centres and a copy of the first; the reviewer's case."""
    rng = np.random.default_rng(4)
    p = rng.normal(size=(15, 3))
    v = rng.normal(size=15)
    copy = v[0] if same_value else v[0] + 1.0
    # of extent 1, where solve_hermite's equilibration is the identity: LU
    # then returns the huge finite weights the residual check must catch
    p = p / np.ptp(p, axis=0).max()
    return np.vstack([p, p[:1]]), np.append(v, copy)


def test_near_singular_solve_with_huge_finite_weights_warns_and_falls_back():
    # LU returns finite weights of 1e15 here, which miss the centres by 10
    c, v = duplicated_centre()
    with pytest.warns(UserWarning, match="residual.*least squares"):
        alpha, _, drift = solve_hermite(c, v)
    value, _ = field(c, c, alpha, None, None, drift)
    assert np.abs(value.numpy() - v).max() < 1e-8
    assert np.abs(alpha.numpy()).max() < 1e3


def test_near_singular_solve_falls_back_inside_tf_function_too():
    @tf.function
    def fit_and_evaluate(c, v):
        alpha, _, drift = solve_hermite(c, v)
        return alpha, field(c, c, alpha, None, None, drift)[0]

    c, v = duplicated_centre()
    # silently there: a traced graph cannot raise a Python warning at run time
    alpha, value = fit_and_evaluate(tf.constant(c), tf.constant(v))
    assert np.abs(value.numpy() - v).max() < 1e-8
    assert np.abs(alpha.numpy()).max() < 1e3
    # conflicting copies (1e15 off before): least squares splits the difference
    c, v = duplicated_centre(same_value=False)
    alpha, value = fit_and_evaluate(tf.constant(c), tf.constant(v))
    np.testing.assert_allclose(value.numpy()[[0, -1]], v[0] + 0.5, atol=1e-9)
    np.testing.assert_allclose(value.numpy()[1:-1], v[1:-1], atol=1e-9)


def test_a_well_posed_solve_does_not_warn():
    rng = np.random.default_rng(13)
    c = rng.uniform(size=(60, 3))
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        alpha, _, drift = solve_hermite(c, np.sin(3.0 * c[:, 0]))
    value, _ = field(c, c, alpha, None, None, drift)
    np.testing.assert_allclose(value.numpy(), np.sin(3.0 * c[:, 0]), atol=1e-10)


def tight_clusters(spread=1e-4, n=150):
    """Gradients on centres in ten tight clusters: ill-conditioned, regular."""
    rng = np.random.default_rng(0)
    middles = rng.random((10, 3))
    p = middles[rng.integers(0, 10, n)] + rng.normal(scale=spread, size=(n, 3))
    return p, 3.0 * np.cos(3.0 * p)


@pytest.mark.parametrize("traced", [False, True])
def test_tight_clusters_keep_the_direct_solve(traced):
    # LU leaves a residual of about 1e-5 of the data here and fits to that;
    # least squares would fit 100x worse (the reviewer's case, smaller).
    p, g = tight_clusters()
    c, zero = tf.constant(p), tf.constant(np.zeros(len(p)))

    def fit(c, zero, g):
        alpha, beta, drift = solve_hermite(c, zero, c, g)
        return field(c, c, alpha, c, beta, drift)

    run = tf.function(fit) if traced else fit
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        value, gradient = run(c, zero, tf.constant(g))
    assert np.abs(value.numpy()).max() < 1e-4
    assert np.abs(gradient.numpy() - g).max() < 1e-3


# --------------------------------------------------------------- validation
SHAPES = np.random.default_rng(14).normal(size=(15, 3))


@pytest.mark.parametrize(
    "args, message",
    [
        ((SHAPES, np.zeros(5)), r"values must be \(15,\).*got shape \(5,\)"),
        ((SHAPES, np.zeros((15, 1))), r"values must be \(15,\).*\(15, 1\)"),
        (
            (SHAPES, np.zeros(15), SHAPES, np.zeros((15, 2))),
            r"gradients must be \(n, d\) = \(15, 3\).*got shape \(15, 2\)",
        ),
        (
            (SHAPES, np.zeros(15), SHAPES[:, :2], np.zeros((15, 2))),
            r"gradient_centres must be \(m, 3\).*got shape \(15, 2\)",
        ),
        (
            (SHAPES, np.zeros(15), SHAPES[:4], np.zeros((5, 3))),
            r"gradients must be \(m, d\) = \(4, 3\).*got shape \(5, 3\)",
        ),
        ((SHAPES[0], np.zeros(1)), r"centres must be an \(n, d\).*\(3,\)"),
    ],
)
def test_solve_hermite_refuses_mismatched_shapes_naming_the_argument(args, message):
    with warnings.catch_warnings():
        warnings.simplefilter("error")  # no misleading least-squares warning
        with pytest.raises(ValueError, match=message):
            solve_hermite(*args)


@pytest.mark.parametrize(
    "args, message",
    [
        (
            (np.zeros((2, 2)), SHAPES, np.zeros(15), None, None, np.zeros(4)),
            r"u must be \(q, 3\).*got shape \(2, 2\)",
        ),
        (
            (np.zeros((2, 3)), SHAPES, np.zeros(14), None, None, np.zeros(4)),
            r"alpha must be \(15,\).*got shape \(14,\)",
        ),
        (
            (np.zeros((2, 3)), SHAPES, np.zeros(15), None, None, np.zeros(3)),
            r"drift must be \(4,\).*got shape \(3,\)",
        ),
        (
            (
                np.zeros((2, 3)),
                SHAPES,
                np.zeros(15),
                SHAPES,
                np.zeros((14, 3)),
                [0] * 4,
            ),
            r"beta must be \(n, d\) = \(15, 3\).*got shape \(14, 3\)",
        ),
        (
            (
                np.zeros((2, 3)),
                SHAPES,
                np.zeros(15),
                SHAPES[:3],
                np.zeros((3, 2)),
                [0] * 4,
            ),
            r"beta must be \(m, d\) = \(3, 3\).*got shape \(3, 2\)",
        ),
    ],
)
def test_field_refuses_mismatched_shapes_naming_the_argument(args, message):
    with pytest.raises(ValueError, match=message):
        field(*args)


def test_static_shapes_are_checked_while_tracing():
    traced = tf.function(lambda c, v: solve_hermite(c, v))
    with pytest.raises(ValueError, match=r"values must be \(15,\)"):
        traced(tf.constant(SHAPES), tf.zeros(5, tf.float64))
    # unknown dimensions pass the trace and solve as usual
    loose = tf.function(
        solve_hermite,
        input_signature=[
            tf.TensorSpec([None, 3], tf.float64),
            tf.TensorSpec([None], tf.float64),
        ],
    )
    v = SHAPES @ [1.0, 2.0, 3.0] + 4.0
    np.testing.assert_allclose(loose(SHAPES, v)[2].numpy(), [4, 1, 2, 3], atol=1e-9)


def test_float32_inputs_are_cast_to_float64():
    c32 = tf.constant(SHAPES, tf.float32)
    v32 = tf.constant(SHAPES[:, 0] ** 2, tf.float32)
    alpha, _, drift = solve_hermite(c32, v32)
    assert alpha.dtype == tf.float64 and drift.dtype == tf.float64
    c64 = tf.cast(c32, tf.float64)
    expected, _, _ = solve_hermite(c64, tf.cast(v32, tf.float64))
    np.testing.assert_allclose(alpha.numpy(), expected.numpy(), rtol=0, atol=0)
    value, grad = field(c32[:2], c32, alpha, None, None, drift)
    assert value.dtype == tf.float64 and grad.dtype == tf.float64
    np.testing.assert_allclose(value.numpy(), v32.numpy()[:2], atol=1e-9)


def test_non_real_inputs_raise_a_type_error_naming_the_argument():
    with pytest.raises(TypeError, match="values must .*dtype bool"):
        solve_hermite(SHAPES, tf.constant(SHAPES[:, 0] > 0))
    with pytest.raises(TypeError, match="centres must hold real numbers"):
        solve_hermite(SHAPES > 0, np.zeros(15))
    with pytest.raises(TypeError, match="u must .*complex"):
        field(SHAPES.astype(complex), SHAPES, np.zeros(15), None, None, np.zeros(4))


def test_gradients_with_a_basis_other_than_cubic_raise():
    c = tf.constant(np.eye(3), tf.float64)
    with pytest.raises(ValueError, match="need basis 'cubic'"):
        solve_hermite(c, tf.zeros(3, tf.float64), c, c, basis="thin_plate")


# --------------------------------------------------------------- TensorFlow core
def test_solve_hermite_and_field_agree_with_hermite_rbf(mine_sphere, unit):
    w = mine_sphere.to_working(MINE + RADIUS * unit)
    locations, vectors = mine_sphere.working_gradients
    alpha, beta, drift = solve_hermite(w, tf.zeros(300, tf.float64), locations, vectors)
    probe = MINE + np.random.default_rng(11).normal(scale=40.0, size=(30, 3))
    value, _ = field(mine_sphere.to_working(probe), w, alpha, locations, beta, drift)
    np.testing.assert_allclose(value.numpy(), mine_sphere(probe), atol=1e-8 * RADIUS)


def test_solve_hermite_and_field_run_inside_tf_function(unit):
    c = tf.constant(unit[:40], tf.float64)

    def fit_and_evaluate(centres):
        alpha, beta, drift = solve_hermite(
            centres, tf.zeros(40, tf.float64), centres, centres
        )
        return field(2.0 * centres, centres, alpha, centres, beta, drift)

    eager = fit_and_evaluate(c)
    traced = tf.function(fit_and_evaluate)(c)
    np.testing.assert_allclose(traced[0].numpy(), eager[0].numpy(), atol=1e-12)
    np.testing.assert_allclose(traced[1].numpy(), eager[1].numpy(), atol=1e-12)
    assert (eager[0].numpy() > 0).all()


def test_gradient_through_solve_and_field_matches_finite_differences():
    rng = np.random.default_rng(12)
    base = rng.normal(size=(8, 3))
    normals = base / np.linalg.norm(base, axis=1, keepdims=True)
    u = tf.constant(rng.normal(size=(5, 3)), tf.float64)

    def loss(centres):
        alpha, beta, drift = solve_hermite(
            centres, tf.zeros(8, tf.float64), centres, tf.constant(normals)
        )
        value, grad = field(u, centres, alpha, centres, beta, drift)
        return tf.reduce_sum(value**2) + tf.reduce_sum(grad)

    loss = tf.function(loss)
    c = tf.Variable(base)
    with tf.GradientTape() as tape:
        out = loss(c)
    autodiff = tape.gradient(out, c).numpy()
    h = 1e-6
    fd = np.zeros_like(base)
    for i in range(3):
        for j in range(3):
            step = np.zeros_like(base)
            step[i, j] = h
            fd[i, j] = (
                loss(tf.constant(base + step)) - loss(tf.constant(base - step))
            ) / (2 * h)
    assert np.isfinite(autodiff).all()
    np.testing.assert_allclose(
        autodiff[:3], fd[:3], rtol=1e-4, atol=1e-5 * np.abs(fd).max()
    )


def test_hessian_block_is_finite_at_coincident_gradient_centres():
    c = tf.constant([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0, 0, 1.0]])
    c = tf.cast(c, tf.float64)
    g = tf.constant([[0.0, 0.0, 1.0], [0.0, 0.0, 1.0]], tf.float64)
    alpha, beta, drift = solve_hermite(c, tf.zeros(4, tf.float64), c[:2], g)
    value, grad = field(c[:2], c, alpha, c[:2], beta, drift)
    np.testing.assert_allclose(grad.numpy(), g.numpy(), atol=1e-10)
    assert np.isfinite(beta.numpy()).all()
