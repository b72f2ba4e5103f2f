"""Hostile input to geoml_math.rbf and geoml_math.interpolate (issue 16).

NaN and inf at the door, frames too small or too large for float64, and
grids or step counts beyond the documented work budgets: each is a clear
ValueError or TypeError naming the argument, never a NaN, a hang or a
foreign exception type.
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest
import tensorflow as tf

from geoml_math.rbf import HermiteRBF, field, solve_hermite

pytestmark = pytest.mark.tf

RNG = np.random.default_rng(16)
PTS = RNG.random((12, 3))
VALS = np.sin(3.0 * PTS).sum(axis=1)
GC = RNG.random((4, 3))
GRADS = RNG.normal(size=(4, 3))
QUERY = RNG.random((5, 3))


def _t(x):
    return tf.constant(x, tf.float64)


def _poisoned(arr, row, bad):
    out = np.array(arr, dtype=np.float64)
    out.reshape(out.shape[0], -1)[row, 0] = bad
    return out


def _fit_and_probe(s=1.0, basis="cubic", grads=True, query=QUERY, g_scale=None):
    """solve_hermite then field, on the module's data scaled by s."""
    c = _t(PTS * s)
    g_scale = 1.0 / s if g_scale is None else g_scale
    gc, g = (_t(GC * s), _t(GRADS * g_scale)) if grads else (None, None)
    alpha, beta, drift = solve_hermite(c, _t(VALS), gc, g, basis=basis)
    return field(_t(query * s), c, alpha, gc, beta, drift, basis=basis)


@pytest.fixture(scope="module")
def weights():
    return solve_hermite(_t(PTS), _t(VALS), _t(GC), _t(GRADS))


@pytest.fixture(scope="module")
def sphere():
    unit = RNG.normal(size=(40, 3))
    unit /= np.linalg.norm(unit, axis=1)[:, None]
    return unit


# ------------------------------------------- non-finite input, at the door
@pytest.mark.parametrize("bad", [np.nan, np.inf, -np.inf])
@pytest.mark.parametrize(
    "name, row",
    [("centres", 3), ("values", 5), ("gradient_centres", 1), ("gradients", 2)],
)
def test_solve_hermite_refuses_nan_and_inf_naming_the_argument_and_row(name, row, bad):
    args = {"centres": PTS, "values": VALS, "gradient_centres": GC, "gradients": GRADS}
    args[name] = _poisoned(args[name], row, bad)
    what = "entry" if name == "values" else "row"
    with pytest.raises(ValueError, match=rf"^{name} must be finite, but {what} {row} "):
        solve_hermite(**{k: _t(v) for k, v in args.items()})


@pytest.mark.parametrize(
    "name, row",
    [("u", 2), ("centres", 0), ("alpha", 4), ("gradient_centres", 3), ("beta", 1)],
)
def test_field_refuses_nan_and_inf_naming_the_argument_and_row(weights, name, row):
    alpha, beta, drift = weights
    args = {
        "u": QUERY,
        "centres": PTS,
        "alpha": alpha.numpy(),
        "gradient_centres": GC,
        "beta": beta.numpy(),
        "drift": drift.numpy(),
    }
    args[name] = _poisoned(args[name], row, np.nan)
    what = "entry" if name == "alpha" else "row"
    with pytest.raises(ValueError, match=rf"^{name} must be finite, but {what} {row} "):
        field(**{k: _t(v) for k, v in args.items()})


def test_field_refuses_a_non_finite_drift(weights):
    alpha, beta, drift = weights
    bad = _t(_poisoned(drift.numpy(), 0, np.inf))
    with pytest.raises(ValueError, match="drift must be finite, but entry 0 is inf"):
        field(_t(QUERY), _t(PTS), alpha, _t(GC), beta, bad)


def test_non_finite_input_inside_tf_function_fails_when_the_graph_runs():
    @tf.function(autograph=False)
    def fit_and_probe(c, v):
        alpha, _, drift = solve_hermite(c, v)
        return field(c, c, alpha, None, None, drift)[0]

    good = fit_and_probe(_t(PTS), _t(VALS))
    np.testing.assert_allclose(good.numpy(), VALS, atol=1e-9)
    with pytest.raises(tf.errors.InvalidArgumentError, match="values must be finite"):
        fit_and_probe(_t(PTS), _t(_poisoned(VALS, 3, np.nan)))
    with pytest.raises(tf.errors.InvalidArgumentError, match="centres must be finite"):
        fit_and_probe(_t(_poisoned(PTS, 3, np.inf)), _t(VALS))


# ------------------------------------------------------ the frame's extent
@pytest.mark.parametrize("s", [1e-40, 1e-10, 1e-5, 1e5, 1e10, 1e40])
@pytest.mark.parametrize(
    "basis, grads", [("cubic", True), ("thin_plate", False), ("linear", False)]
)
def test_solve_hermite_gives_the_same_field_in_any_frame_inside_the_limits(
    s, basis, grads
):
    # the polyharmonic interpolant is scale invariant; LU alone failed on
    # it from an extent of 1e-10 (errors of order the data, with a warning
    # blaming duplicate centres), equilibrated it holds to rounding
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        value, gradient = _fit_and_probe(s, basis, grads)
    ref_value, ref_gradient = _fit_and_probe(1.0, basis, grads)
    np.testing.assert_allclose(value.numpy(), ref_value.numpy(), atol=1e-11)
    np.testing.assert_allclose(
        gradient.numpy() * s, ref_gradient.numpy(), atol=1e-9, rtol=1e-9
    )


@pytest.mark.parametrize("s", [1e-310, 1e-200, 1e-60, 1e60, 1e200, 1e308])
def test_solve_hermite_refuses_a_frame_too_small_or_too_large_for_float64(s):
    # 1e-310 is subnormal, which TensorFlow flushes to zero: this fit gave
    # NaN, and without gradients a constant, silently
    with pytest.raises(ValueError, match=r"span .* frames of extent 1e-50 to 1e\+50"):
        _fit_and_probe(s, g_scale=1.0)
    with pytest.raises(ValueError, match="span"):
        _fit_and_probe(s, grads=False)


def test_coordinates_far_from_the_origin_are_refused_too():
    with pytest.raises(ValueError, match=r"reach 1e\+200 from the origin"):
        solve_hermite(_t(PTS + 1e200), _t(VALS))


def test_a_tiny_frame_inside_tf_function_fails_when_the_graph_runs():
    fit = tf.function(lambda c, v: solve_hermite(c, v)[0], autograph=False)
    with pytest.raises(tf.errors.InvalidArgumentError, match="frames of extent"):
        fit(_t(PTS * 1e-60), _t(VALS))


def test_field_far_beyond_float64_is_a_value_error(weights):
    alpha, beta, drift = weights
    far = _t([[0.5, 0.5, 0.5], [1e120, 0.0, 0.0]])
    with pytest.raises(ValueError, match=r"field: the value is not finite at row 1"):
        field(far, _t(PTS), alpha, _t(GC), beta, drift)
    traced = tf.function(field, autograph=False)
    with pytest.raises(tf.errors.InvalidArgumentError, match="is not finite"):
        traced(far, _t(PTS), alpha, _t(GC), beta, drift)


def test_a_single_centre_has_extent_zero_and_is_accepted():
    alpha, beta, drift = solve_hermite(
        _t([[2.0, 3.0, 4.0]]), _t([0.0]), _t([[2.0, 3.0, 4.0]]), _t([[0.0, 0.0, 1.0]])
    )
    value, _ = field(
        _t([[2.0, 3.0, 5.0]]),
        _t([[2.0, 3.0, 4.0]]),
        alpha,
        _t([[2.0, 3.0, 4.0]]),
        beta,
        drift,
    )
    assert np.isfinite(value.numpy()).all()


# ---------------------------------------- HermiteRBF at extreme coordinates
@pytest.mark.parametrize("basis", ["cubic", "linear"])
@pytest.mark.parametrize("s", [1e-310, 1e-200, 1e200, 1e307])
def test_hermite_rbf_at_tiny_and_huge_coordinates_is_the_unit_fit_scaled(
    sphere, basis, s
):
    # at 1e-310 the field came back 0 everywhere (its weights subnormal,
    # flushed by TensorFlow); the linear basis lost its off-surface points
    # below 1e-154 and overflowed above 1e154 (|normal| squared)
    q = np.array([[0.0, 0.0, 0.0], [0.0, 0.0, 2.0], [0.3, -0.2, 0.9]])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        unit_fit = HermiteRBF(sphere, normals=sphere, basis=basis)
        scaled = HermiteRBF(sphere * s, normals=sphere, basis=basis)
    np.testing.assert_allclose(scaled(q * s) / s, unit_fit(q), rtol=1e-9, atol=1e-9)
    grad = scaled.gradient(q * s)
    np.testing.assert_allclose(grad, unit_fit.gradient(q), rtol=1e-8, atol=1e-8)


def test_hermite_rbf_refuses_points_whose_span_overflows(sphere):
    with pytest.raises(
        ValueError,
        match=r"points \(transformed, if a transform is given\) span more than float64",
    ):
        HermiteRBF(sphere * 1e308, normals=sphere)


def test_hermite_rbf_far_query_is_a_value_error_naming_the_row(sphere):
    rbf = HermiteRBF(sphere, normals=sphere)
    x = [[0.0, 0.0, 0.0], [0.0, 0.0, 0.0], [1e200, 0.0, 0.0]]
    with pytest.raises(ValueError, match="x row 2 is .* the field overflows float64"):
        rbf(x)
    with pytest.raises(ValueError, match="x row 2"):
        rbf.evaluate(x)


# ---------------------------------------------- HermiteRBF's other inputs
@pytest.mark.parametrize(
    "offset, error, message",
    [
        (np.nan, ValueError, "offset must be finite"),
        (np.inf, ValueError, "offset must be finite"),
        (-0.1, ValueError, "offset must be positive"),
        (0.0, ValueError, "offset must be positive"),
        ("0.1", TypeError, "offset must be a real number"),
        ([0.1], TypeError, "offset must be a real number"),
        (True, TypeError, "offset must be a real number"),
    ],
)
def test_hermite_rbf_refuses_a_bad_offset(sphere, offset, error, message):
    with pytest.raises(error, match=message):
        HermiteRBF(sphere, normals=sphere, basis="thin_plate", offset=offset)


def test_a_numpy_scalar_offset_is_the_same_as_a_python_float(sphere):
    q = RNG.normal(size=(6, 3))
    fields = [
        HermiteRBF(sphere, normals=sphere, basis="thin_plate", offset=o)(q)
        for o in (0.1, np.float64(0.1), np.float32(0.1))
    ]
    np.testing.assert_array_equal(fields[0], fields[1])
    # float32(0.1) is another number, 1.5e-9 from 0.1: the same field to that
    np.testing.assert_allclose(fields[0], fields[2], atol=1e-7)


@pytest.mark.parametrize(
    "kwargs, message",
    [
        ({"points": _poisoned(PTS, 2, np.nan)}, "points must be finite, but row 2"),
        ({"values": _poisoned(VALS, 1, np.inf)}, "values must be finite"),
        ({"normals": _poisoned(PTS, 4, np.inf)}, "normals must be finite"),
        ({"transform": _poisoned(np.eye(3), 0, np.nan)}, "transform must be finite"),
        (
            {"transform": lambda x: x * np.inf},
            r"transform must give finite coordinates, but maps row 0",
        ),
        ({"max_error": np.nan}, "max_error must be finite"),
    ],
)
def test_hermite_rbf_refuses_non_finite_constructor_input(kwargs, message):
    args = {"points": PTS, "values": VALS, "normals": False}
    args.update(kwargs)
    with pytest.raises(ValueError, match=message):
        HermiteRBF(**args)


def test_hermite_rbf_refuses_non_finite_query_points(sphere):
    rbf = HermiteRBF(sphere, normals=sphere)
    for method in (rbf, rbf.evaluate, rbf.gradient, rbf.to_working):
        with pytest.raises(ValueError, match="x must be finite, but row 1"):
            method([[0.0, 0.0, 0.0], [np.nan, 0.0, 0.0]])


def test_hermite_rbf_refuses_an_absurd_offset(sphere):
    # 1e308 put the off-surface points beyond float64: LinAlgError from lstsq
    with pytest.raises(ValueError, match="offset must be at most 1e\\+06 times"):
        HermiteRBF(sphere, normals=sphere, basis="linear", offset=1e308)


def test_normals_near_the_top_of_float64_are_directions(sphere):
    # an OverflowError from the scaling of the data, before; normals are now
    # rescaled to unit length first, so 1e308-long ones give the unit field
    plain = HermiteRBF(sphere, normals=sphere)
    huge = HermiteRBF(sphere, normals=sphere * 1e308)
    np.testing.assert_allclose(huge(QUERY), plain(QUERY), atol=1e-9)


@pytest.mark.parametrize("factor", [1e-200, 1e200])
def test_a_scaled_identity_transform_is_not_singular(sphere, factor):
    # the determinant test was not scale-free: 1e-200 I and 1e200 I were
    # refused as "singular"
    plain = HermiteRBF(sphere, normals=sphere)
    scaled = HermiteRBF(sphere, normals=sphere, transform=np.eye(3) * factor)
    np.testing.assert_allclose(scaled(QUERY), plain(QUERY), atol=1e-9)


def test_a_least_squares_failure_is_a_value_error_naming_the_system(monkeypatch):
    import scipy.linalg

    from geoml_math.rbf import _dense

    def fails(*args, **kwargs):
        raise np.linalg.LinAlgError("SVD did not converge in Linear Least Squares")

    monkeypatch.setattr(scipy.linalg, "lstsq", fails)
    singular = lambda: np.zeros((2, 2))  # noqa: E731
    with pytest.warns(UserWarning, match="least squares"):
        with pytest.raises(ValueError, match="the system could not be solved: SVD"):
            _dense.solve_dense(singular, np.ones(2), what="the system")
    with pytest.warns(UserWarning), pytest.raises(ValueError) as info:
        _dense.solve_dense(singular, np.ones(2))
    assert type(info.value) is ValueError  # not numpy's LinAlgError


# ------------------------------------------------ the contour's work budget
@pytest.fixture(scope="module")
def sphere_fit(sphere):
    return HermiteRBF(sphere, normals=sphere)


def test_contour_refuses_a_grid_beyond_its_node_budget(sphere_fit):
    # 1e5 nodes an axis: 1e15 evaluations, which ran until killed
    huge = [np.linspace(-1.5, 1.5, 100_000)] * 3
    with pytest.raises(
        ValueError,
        match=r"grid has 1,000,000,000,000,000 nodes .* above the budget of "
        r"134,217,728 .* pass max_nodes=1000000000000000",
    ):
        sphere_fit.contour(huge)
    flat = [np.linspace(-1.5, 1.5, 20_000)] * 2
    with pytest.raises(ValueError, match="max_nodes="):
        HermiteRBF(PTS[:, :2], VALS, normals=False).contour(flat)


def test_contour_max_nodes_asks_for_more_or_for_less(sphere_fit):
    axes = [np.linspace(-1.5, 1.5, 9)] * 3
    mesh = sphere_fit.contour(axes, max_nodes=729)
    assert mesh.closed
    with pytest.raises(ValueError, match="grid has 729 nodes"):
        sphere_fit.contour(axes, max_nodes=728)
    with pytest.raises(ValueError, match="grid has 729 nodes"):
        sphere_fit.contour(axes, chunk=4, max_nodes=728)


@pytest.mark.parametrize(
    "max_nodes, error", [(0, ValueError), (1.5e9, TypeError), (True, TypeError)]
)
def test_contour_refuses_a_bad_max_nodes(sphere_fit, max_nodes, error):
    with pytest.raises(error, match="max_nodes"):
        sphere_fit.contour([np.linspace(-1.5, 1.5, 5)] * 3, max_nodes=max_nodes)


def test_contour_refuses_a_chunk_that_cuts_too_many_blocks(sphere_fit):
    axes = [np.linspace(-1.5, 1.5, 301)] * 3
    with pytest.raises(ValueError, match=r"chunk=1 cuts the grid into 27,000,000 "):
        sphere_fit.contour(axes, chunk=1)


@pytest.mark.parametrize(
    "chunk, error",
    [(0, ValueError), (-3, ValueError), (1e12, TypeError), ("8", TypeError)],
)
def test_contour_refuses_a_bad_chunk(sphere_fit, chunk, error):
    with pytest.raises(error, match="chunk"):
        sphere_fit.contour([np.linspace(-1.5, 1.5, 5)] * 3, chunk=chunk)


def test_a_chunk_larger_than_the_grid_is_one_block(sphere_fit):
    axes = [np.linspace(-1.5, 1.5, 9)] * 3
    one = sphere_fit.contour(axes, chunk=10**12)
    assert one.closed and len(one.triangles) > 0


def test_complex_normals_or_transform_are_a_type_error(sphere):
    # a complex array passed np.number and was cast with a ComplexWarning
    with pytest.raises(TypeError, match="normals must hold real numbers"):
        HermiteRBF(sphere, normals=sphere.astype(complex))
    with pytest.raises(TypeError, match="transform must be a"):
        HermiteRBF(sphere, normals=sphere, transform=np.eye(3, dtype=complex))


def test_duplicates_whose_normals_differ_near_the_top_of_float64_are_refused(sphere):
    # comparing the copies' gradients overflowed (a RuntimeWarning, an error
    # under the suite's filters); the difference is a conflict all the same
    pts = np.vstack([sphere, sphere[:1]])
    nrm = np.vstack([sphere, -sphere[:1]]) * 1e308
    with pytest.raises(ValueError, match="duplicates"):
        HermiteRBF(pts, normals=nrm)
