"""The Hermite RBF system in TensorFlow: assembly, solve and evaluation.

Two twins of one system.  ``solve_hermite`` and ``field``, here, are
written in TensorFlow so that they can sit inside a traced graph and be
differentiated with respect to the centres; :mod:`geoml_math.rbf._dense` is
the NumPy / LAPACK twin :class:`~geoml_math.rbf.HermiteRBF` fits with, because
LAPACK's symmetric indefinite solver (``?sysv``) has no TensorFlow
counterpart.  The tests check that the two give the same weights.
:class:`~geoml_math.rbf.HermiteRBF` evaluates through ``compiled_field``, one
traced ``field`` per kind of model.

Kernel, for a value centre ``x`` and a gradient centre ``y``, with
``delta = u - x`` and ``r = |delta|``:

* value basis ``phi(r)``: ``r**3`` (cubic), ``r**2 log r`` (thin_plate) or
  ``r`` (linear);
* gradient basis (cubic only) ``d phi(|u - y|) / dy = -3 r (u - y)``, so that
  ``beta`` is the weight of the derivative with respect to the gradient centre;
* its gradient in ``u``, the Hessian block, ``-3 (delta delta^T / r + r I)``,
  whose limit at ``r = 0`` is ``0``.

The drift is ``[1, x, y(, z)]``; the system is symmetric and indefinite.
"""

from __future__ import annotations

import warnings
from collections.abc import Callable
from typing import Any, TypeAlias

import numpy as np
import tensorflow as tf
from numpy.typing import ArrayLike, NDArray

from geoml_math._warnings import GeomlWarning
from geoml_math.rbf._tf_door import (
    centres_checked,
    check_pairing,
    check_shape,
    equilibration,
    frame_checked,
    result_checked,
    rhs_scale,
    vectors_checked,
)
from geoml_math.tf._tensors import as_float64, finite_checked, no_autograph

__all__ = ["solve_hermite", "field", "compiled_field", "field_in_chunks"]

_DT = tf.float64
#: What the functional core takes: float64 tensors (or arrays, converted).
TensorLike: TypeAlias = tf.Tensor | ArrayLike


# --------------------------------------------------------------------------
# TensorFlow kernels.  Every square root and division is guarded with the
# "double where" so that r = 0 gives finite values and finite gradients.
# --------------------------------------------------------------------------
def _safe(d2):
    """(r, 1/r) from squared distances, both 0 where d2 == 0."""
    pos = d2 > 0
    safe = tf.where(pos, d2, tf.ones_like(d2))
    root = tf.sqrt(safe)
    zero = tf.zeros_like(d2)
    return tf.where(pos, root, zero), tf.where(pos, 1.0 / root, zero), safe, pos


def _phi_and_g(d2, basis):
    """phi(r) and g(r) with grad_u phi(|u - x|) = g(r) (u - x)."""
    r, inv_r, safe, pos = _safe(d2)
    if basis == "cubic":
        return r * d2, 3.0 * r
    if basis == "thin_plate":
        log2 = tf.math.log(safe)  # log r**2, 0 where d2 == 0
        return 0.5 * d2 * log2, tf.where(pos, log2 + 1.0, tf.zeros_like(d2))
    return r, inv_r


def _sq_dist(u, c):
    """Squared distances (q, n), summed one coordinate at a time.

    Explicit differences rather than |u|^2 - 2 u.c + |c|^2: a query on a
    centre gets exactly 0, which the linear kernel needs to reproduce values.
    """
    d = c.shape[-1] if c.shape[-1] is not None else u.shape[-1]
    total = None
    for a in range(int(d)):
        diff = u[:, a : a + 1] - c[None, :, a]
        total = diff * diff if total is None else total + diff * diff
    return total


def _field(u, centres, alpha, gradient_centres, beta, drift, basis, need_gradient):
    """Value (q,) and, if asked, gradient (q, d) at u; no (q, n, d) temporaries."""
    d2 = _sq_dist(u, centres)
    phi, g = _phi_and_g(d2, basis)
    value = tf.linalg.matvec(phi, alpha) + drift[0] + tf.linalg.matvec(u, drift[1:])
    grad = None
    if need_gradient:
        ga = g * alpha[None, :]
        # sum_i g_i alpha_i (u - x_i)
        grad = u * tf.reduce_sum(ga, axis=1, keepdims=True) - tf.matmul(ga, centres)
        grad = grad + drift[None, 1:]
    if beta is not None:
        if gradient_centres is centres:
            d2y = d2
        else:
            d2y = _sq_dist(u, gradient_centres)
        ry, inv_ry, _, _ = _safe(d2y)
        # beta_j . (u - y_j), as a product: linear in delta, so exact enough.
        bd = (
            tf.matmul(u, beta, transpose_b=True)
            - tf.reduce_sum(gradient_centres * beta, axis=1)[None, :]
        )
        value = value - 3.0 * tf.reduce_sum(ry * bd, axis=1)
        if need_gradient:
            s = bd * inv_ry
            grad = grad - 3.0 * (
                u * tf.reduce_sum(s, axis=1, keepdims=True)
                - tf.matmul(s, gradient_centres)
                + tf.matmul(ry, beta)
            )
    return value, grad


@no_autograph
def field(
    u: TensorLike,
    centres: TensorLike,
    alpha: TensorLike,
    gradient_centres: TensorLike | None,
    beta: TensorLike | None,
    drift: TensorLike,
    basis: str = "cubic",
) -> tuple[tf.Tensor, tf.Tensor]:
    """Value and gradient of an interpolant at u, given its weights.

    The functional core :class:`HermiteRBF` evaluates through, exposed for a
    fault network: it runs inside ``tf.function`` and is differentiable with
    respect to every argument.

    Parameters
    ----------
    u : (q, d) float64 tensor
        Where to evaluate, in the frame of the centres.
    centres : (n, d) float64 tensor
        The value centres.
    alpha : (n,) float64 tensor
        Their weights.
    gradient_centres : (m, d) float64 tensor or None
        The gradient centres; None without gradient constraints.
    beta : (m, d) float64 tensor or None
        Their weights, as returned by :func:`solve_hermite`.
    drift : (d + 1,) float64 tensor
        Coefficients of ``[1, x, y(, z)]``.
    basis : {"cubic", "thin_plate", "linear"}
        As in :class:`HermiteRBF`; gradient centres need "cubic".

    Returns
    -------
    value : (q,) float64 tensor
    gradient : (q, d) float64 tensor

    Raises
    ------
    ValueError
        For a shape that does not fit the centres' (n, d): u not (q, d),
        alpha not (n,), gradient_centres and beta not (m, d) alike, drift not
        (d + 1,); the message names the argument and the shape seen. Only
        static shapes are checked, so inside ``tf.function`` dimensions the
        trace does not know pass here. Eagerly also: a NaN or inf in any
        argument (the message names it and its first bad row); centres
        outside the frame solve_hermite accepts (see there); a value or
        gradient that is not finite, as at a u so far from the centres that
        ``r**3`` overflows (about 5e102 frame units), naming u's first bad row.
    tf.errors.InvalidArgumentError
        Inside ``tf.function``, the same checks at run time, through
        ``tf.debugging.assert_all_finite`` and ``tf.debugging.Assert``; under
        XLA (``jit_compile=True``) TensorFlow drops them, and a NaN propagates
        to the value and gradient of every query (a NaN in u: its row only).
    TypeError
        For an argument that is not real numbers. Float64 is the dtype of the
        module; float32 and integer inputs are cast to it.

    See Also
    --------
    solve_hermite : The weights.

    Examples
    --------
    >>> import tensorflow as tf
    >>> c = tf.constant([[0.0], [1.0], [2.0]], tf.float64)
    >>> a, b, p = solve_hermite(c, tf.constant([0.0, 1.0, 2.0], tf.float64))
    >>> value, grad = field(tf.constant([[0.5]], tf.float64), c, a, None, b, p)
    >>> round(float(value[0]), 12), round(float(grad[0, 0]), 12)
    (0.5, 1.0)
    """
    check_pairing(basis, gradient_centres, beta, "beta", "gradient centres")
    same = gradient_centres is centres
    centres, n, d = centres_checked(centres)
    u = as_float64(u, "u", cast=True)
    check_shape(u, "u", (None, d), f"(q, {d}), with d = {d} as the centres")
    alpha = as_float64(alpha, "alpha", cast=True)
    check_shape(
        alpha, "alpha", (n,), f"({'n' if n is None else n},), one weight per centre"
    )
    drift = as_float64(drift, "drift", cast=True)
    check_shape(
        drift, "drift", (d + 1,), f"({d + 1},), the coefficients of [1, x, ...]"
    )
    if gradient_centres is not None:
        gradient_centres, beta = vectors_checked(
            centres, n, d, None if same else gradient_centres, beta, "beta"
        )
    u, centres, alpha, drift = (
        finite_checked(t, k)
        for t, k in ((u, "u"), (centres, "centres"), (alpha, "alpha"), (drift, "drift"))
    )
    if gradient_centres is not None:
        beta = finite_checked(beta, "beta")
        gradient_centres = (
            centres if same else finite_checked(gradient_centres, "gradient_centres")
        )
    frame_checked(centres, None if same else gradient_centres, "field")
    value, grad = _field(u, centres, alpha, gradient_centres, beta, drift, basis, True)
    why = "u too far from the centres for float64, or weights too large"
    return (
        result_checked(value, "the value", "field", why),
        result_checked(grad, "the gradient", "field", why),
    )


def _tf_matrix(centres, gradient_centres, basis):
    """The symmetric system matrix, assembled with TensorFlow."""
    n = tf.shape(centres)[0]
    d = centres.shape[-1]
    one = tf.ones([n, 1], _DT)
    delta = centres[:, None, :] - centres[None, :, :]
    d2 = tf.reduce_sum(delta * delta, axis=-1)
    phi, _ = _phi_and_g(d2, basis)
    p_v = tf.concat([one, centres], axis=1)  # (n, d + 1)
    if gradient_centres is None:
        top = tf.concat([phi, p_v], axis=1)
        k = tf.shape(p_v)[1]
        bottom = tf.concat([tf.transpose(p_v), tf.zeros([k, k], _DT)], axis=1)
        return tf.concat([top, bottom], axis=0)
    m = tf.shape(gradient_centres)[0]
    # value rows against gradient centres: -3 r (x - y)
    dvg = centres[:, None, :] - gradient_centres[None, :, :]
    rvg, _, _, _ = _safe(tf.reduce_sum(dvg * dvg, axis=-1))
    a_vg = tf.reshape(-3.0 * rvg[:, :, None] * dvg, [n, m * d])
    # gradient rows against gradient centres: -3 (dd^T / r + r I)
    dgg = gradient_centres[:, None, :] - gradient_centres[None, :, :]
    rgg, inv_rgg, _, _ = _safe(tf.reduce_sum(dgg * dgg, axis=-1))
    outer = dgg[:, :, :, None] * dgg[:, :, None, :] * inv_rgg[:, :, None, None]
    eye = tf.eye(d, dtype=_DT)[None, None]
    hess = -3.0 * (outer + rgg[:, :, None, None] * eye)  # (m, m, d, d)
    a_gg = tf.reshape(tf.transpose(hess, [0, 2, 1, 3]), [m * d, m * d])
    p_g = tf.tile(
        tf.concat([tf.zeros([d, 1], _DT), tf.eye(d, dtype=_DT)], axis=1), [m, 1]
    )  # (m d, d + 1)
    k = d + 1
    top = tf.concat([phi, a_vg, p_v], axis=1)
    mid = tf.concat([tf.transpose(a_vg), a_gg, p_g], axis=1)
    bottom = tf.concat(
        [tf.transpose(p_v), tf.transpose(p_g), tf.zeros([k, k], _DT)], axis=1
    )
    return tf.concat([top, mid, bottom], axis=0)


@no_autograph
def solve_hermite(
    centres: TensorLike,
    values: TensorLike,
    gradient_centres: TensorLike | None = None,
    gradients: TensorLike | None = None,
    basis: str = "cubic",
) -> tuple[tf.Tensor, tf.Tensor | None, tf.Tensor]:
    """The interpolant's weights, as tensors, for centres given as tensors.

    The same symmetric system :class:`HermiteRBF` solves, assembled and solved
    in TensorFlow so that it can sit inside a traced graph and be
    differentiated with respect to the centres. Dense, so for centres in the
    hundreds.

    Parameters
    ----------
    centres : (n, d) float64 tensor
        In the frame the weights will be used in.
    values : (n,) float64 tensor
    gradient_centres, gradients : (m, d) float64 tensors, optional
        Locations and the gradient constraints at them, or None for values
        alone.
    basis : {"cubic", "thin_plate", "linear"}
        As in :class:`HermiteRBF`; gradient constraints need "cubic".

    Returns
    -------
    alpha : (n,) float64 tensor
    beta : (m, d) float64 tensor, or None without gradients
    drift : (d + 1,) float64 tensor
        Coefficients of ``[1, x, y(, z)]``.

    Raises
    ------
    ValueError
        For gradients with a basis other than "cubic", only one of
        ``gradient_centres`` and ``gradients``, or a shape that does not fit
        the centres' (n, d): values not (n,), gradient_centres and gradients
        not (m, d) alike. The message names the argument and the shape seen.
        Shapes are checked before anything is assembled, as far as they are
        known statically (all of them eagerly; inside ``tf.function``, what
        the trace knows). Eagerly also: a NaN or inf in centres, values,
        gradient_centres or gradients, naming the argument and its first bad
        row; a frame float64 cannot carry, i.e. centres (with the gradient
        centres) whose extent, their largest coordinate range, is outside
        1e-50 to 1e50 (0, a single centre, passes), or a
        coordinate beyond 1e50 in magnitude (a 1e-310 fit gave NaN: TensorFlow
        flushes subnormal numbers to zero); and weights that overflow.
    tf.errors.InvalidArgumentError
        Inside ``tf.function``, the same checks at run time (assertions that
        XLA, ``jit_compile=True``, drops: there a NaN input gives NaN weights).
    TypeError
        For an argument that is not real numbers. Float64 is the dtype of the
        module; float32 and integer inputs are cast to it.

    See Also
    --------
    field : Evaluate the interpolant.
    HermiteRBF : The same fit with checks, thinning and contouring.

    Notes
    -----
    The matrix is solved by LU with partial pivoting (TensorFlow has no
    symmetric indefinite solver), and the answer is checked: it is kept when
    it is finite and its residual ``max|A x - b|`` is at most
    ``RESIDUAL_TOLERANCE`` (1e-3) times ``max|b|``, which tight clusters of
    centres stay well within. Otherwise, as with duplicate centres, where LU
    returns finite but huge weights that do not reproduce the data, the
    minimum-norm least-squares solution (``tf.linalg.pinv``) is computed too
    and whichever leaves the smaller residual is returned; for a consistent
    singular system (duplicates with equal values) that is least squares,
    which still passes through every centre.

    The system is solved equilibrated: its rows and columns are scaled by
    powers of two (exactly, rounding nothing) so that it is the system of a
    frame of extent about 1 with data of size about 1, whatever the frame;
    the polyharmonic interpolant does not depend on the frame's scale, and
    measured over extents 1e-40 to 1e40 the field is the unit frame's to
    1e-13 (LU on the raw system failed from an extent of 1e-10 down).

    Run eagerly, the fallback issues a :class:`~geoml_math.GeomlWarning`
    saying why. Inside
    ``tf.function`` the same check chooses the branch with ``tf.cond`` at run
    time, where no Python warning can be raised: the fallback is silent
    there (compare ``field`` at the centres with the values to detect it).
    Also inside ``tf.function``, a matrix with an exactly zero LU pivot makes
    ``tf.linalg.solve`` raise ``InvalidArgumentError`` at run time, which a
    graph cannot catch; eagerly that error is caught and falls back too.

    Examples
    --------
    >>> import tensorflow as tf
    >>> c = tf.constant([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]], tf.float64)
    >>> alpha, beta, drift = solve_hermite(c, tf.constant([0.0, 1.0, 2.0], tf.float64))
    >>> [round(float(v), 12) + 0.0 for v in drift]
    [0.0, 1.0, 2.0]
    """
    check_pairing(
        basis,
        gradient_centres,
        gradients,
        "gradients",
        "gradient constraints",
        "; HermiteRBF turns normals into off-surface points for them",
    )
    same = gradient_centres is centres
    centres, n_static, d = centres_checked(centres)
    values = as_float64(values, "values", cast=True)
    check_shape(
        values,
        "values",
        (n_static,),
        f"({'n' if n_static is None else n_static},), one value per centre",
    )
    n = tf.shape(centres)[0]
    centres = finite_checked(centres, "centres")
    rhs = [finite_checked(values, "values")]
    m = None
    if gradients is not None:
        gradient_centres, gradients = vectors_checked(
            centres,
            n_static,
            d,
            None if same else gradient_centres,
            gradients,
            "gradients",
        )
        if not same:
            gradient_centres = finite_checked(gradient_centres, "gradient_centres")
        rhs.append(tf.reshape(finite_checked(gradients, "gradients"), [-1]))
        m = tf.shape(gradient_centres)[0]
    extent = frame_checked(centres, gradient_centres, "solve_hermite")
    rhs.append(tf.zeros([d + 1], _DT))
    # the system of a frame of extent ~1 and data of size ~1, exactly
    scale = equilibration(extent, basis, n, m, d)[:, None]
    b = scale * tf.concat(rhs, axis=0)[:, None]
    b_size = rhs_scale(b)
    a = scale * _tf_matrix(centres, gradient_centres, basis) * tf.transpose(scale)
    x = (scale * _tf_solve(a, b / b_size) * b_size)[:, 0]
    x = result_checked(
        x,
        "the weights",
        "solve_hermite",
        "the values or gradients are too large or too small for the centres' extent",
    )
    alpha = x[:n]
    beta = None
    if gradients is not None:
        beta = tf.reshape(x[n : n + m * d], [m, d])
    return alpha, beta, x[-(d + 1) :]


#: The largest residual ``max|A x - b| / max|b|`` a direct solve may leave
#: before least squares is tried: far above what tight clusters of centres
#: leave (1e-6 to 1e-4), far below a singular system's (order 1).
RESIDUAL_TOLERANCE = 1e-3


def _residual(a, b, x):
    """max|A x - b| / max|b| (0 for b = 0 and x = 0; NaN for a non-finite x)."""
    res = tf.reduce_max(tf.abs(tf.matmul(a, x) - b))
    scale = tf.reduce_max(tf.abs(b))
    positive = scale > 0
    return tf.where(positive, res / tf.where(positive, scale, tf.ones_like(scale)), res)


def _accepted(a, b, x):
    """Whether the direct solution is finite and reproduces the system."""
    x = tf.stop_gradient(x)
    res = _residual(tf.stop_gradient(a), tf.stop_gradient(b), x)
    return tf.reduce_all(tf.math.is_finite(x)) & (res <= RESIDUAL_TOLERANCE), res


def _least_squares(a, b):
    return tf.linalg.pinv(a) @ b


def _tf_solve(a, b):
    """LU solve, checked by its residual; least squares (pinv) if it does better.

    LU with partial pivoting is backward stable, so on a singular matrix it
    returns huge finite weights whose backward error ``|A x - b| / (|A||x|)``
    is still about 1e-17; what gives them away is the residual against the
    right-hand side, which rounding in ``A x`` makes as large as ``b`` once
    the weights are ``1 / eps`` times the data (duplicate centres: 3.9 times
    ``max|b|``).  An ill-conditioned but regular system (tight clusters of
    centres) leaves far less (1e-6 to 1e-4 of ``max|b|`` measured) and its LU
    answer is still the better one.  So a direct solution is kept when it is
    finite and ``max|A x - b| <= RESIDUAL_TOLERANCE * max|b|``; otherwise
    the minimum-norm least-squares solution is computed too and the one with
    the smaller residual is returned.
    """
    if tf.executing_eagerly():
        try:
            x = tf.linalg.solve(a, b)
            ok, res = _accepted(a, b, x)
            if bool(ok):
                return x
            if not bool(tf.reduce_all(tf.math.is_finite(x))):
                reason = "the solution was not finite"
            else:
                reason = (
                    f"its residual is {float(res):.1e} of the right-hand side, "
                    f"above {RESIDUAL_TOLERANCE:.0e}"
                )
        except tf.errors.InvalidArgumentError as exc:
            x, res, reason = None, None, str(exc).splitlines()[0]
        y = _least_squares(a, b)
        if x is not None and bool(tf.reduce_all(tf.math.is_finite(x))):
            _, res_y = _accepted(a, b, y)
            if not bool(res_y < res):  # LU is as good as it gets
                return x
        warnings.warn(
            f"solve_hermite: the system could not be solved directly ({reason}); "
            "falling back to least squares. Duplicate centres, or coplanar "
            "centres with a linear drift and no gradients, make it singular.",
            GeomlWarning,
            stacklevel=3,
        )
        return y
    # Traced: no Python warning can be raised at run time, so the fallback is
    # silent; tf.cond runs only the branch taken, so the pinv costs nothing
    # when the direct solve is accepted.
    x = tf.linalg.solve(a, b)
    ok, res = _accepted(a, b, x)

    def fallback():
        y = _least_squares(a, b)
        _, res_y = _accepted(a, b, y)
        lu_better = tf.reduce_all(tf.math.is_finite(x)) & ~(res_y < res)
        return tf.where(lu_better, x, y)

    return tf.cond(ok, lambda: x, fallback)


_COMPILED: dict[tuple[str, bool | str, bool, int], Callable[..., Any]] = {}


def compiled_field(
    basis: str, has_grad: bool | str, need_gradient: bool, d: int
) -> Callable[..., Any]:
    """One traced evaluator per (basis, gradients?, need_gradient, d).

    ``has_grad`` is False, True, or "same" when the gradient centres are the
    value centres (their distances are then computed once). The evaluator
    takes ``(u, centres, alpha, gradient_centres, beta, drift)`` tensors and
    returns ``(value, gradient)``, the gradient (0, d) when not asked for.
    """
    key = (basis, has_grad, need_gradient, d)
    known = _COMPILED.get(key)
    if known is not None:
        return known
    spec = [
        tf.TensorSpec([None, d], _DT),
        tf.TensorSpec([None, d], _DT),
        tf.TensorSpec([None], _DT),
    ]
    if has_grad:
        spec += [tf.TensorSpec([None, d], _DT), tf.TensorSpec([None, d], _DT)]
        spec += [tf.TensorSpec([d + 1], _DT)]

        same = has_grad == "same"

        @tf.function(input_signature=spec, reduce_retracing=True)
        def fn(u, c, a, gc, b, p):
            v, g = _field(u, c, a, c if same else gc, b, p, basis, need_gradient)
            return v, (g if need_gradient else tf.zeros([0, d], _DT))

    else:
        spec += [tf.TensorSpec([d + 1], _DT)]

        @tf.function(input_signature=spec, reduce_retracing=True)
        def fn0(u, c, a, p):
            v, g = _field(u, c, a, None, None, p, basis, need_gradient)
            return v, (g if need_gradient else tf.zeros([0, d], _DT))

        def fn(u, c, a, gc, b, p):
            return fn0(u, c, a, p)

    _COMPILED[key] = fn
    return fn


def field_in_chunks(
    fn: Callable[..., Any],
    w: NDArray[np.float64],
    tensors: tuple[Any, ...],
    rows: int,
    need_gradient: bool,
) -> tuple[NDArray[np.float64], NDArray[np.float64] | None]:
    """A :func:`compiled_field` evaluator over working points w, ``rows`` a chunk.

    ``tensors`` are its ``(centres, alpha, gradient_centres, beta, drift)``;
    returns the value (q,) and the gradient (q, d), or None without it.
    """
    q, d = w.shape
    value = np.empty(q)
    grad = np.empty((q, d)) if need_gradient else None
    for s in range(0, q, rows):
        v, g = fn(tf.constant(w[s : s + rows], _DT), *tensors)
        value[s : s + rows] = v.numpy()
        if grad is not None:
            grad[s : s + rows] = g.numpy()
    return value, grad
