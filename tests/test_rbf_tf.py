"""geoml_math.rbf's TensorFlow core: solve_hermite and field."""

from __future__ import annotations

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
