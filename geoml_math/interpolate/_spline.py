"""Piecewise-cubic Hermite splines over batches of knots (private).

Tensors are [N, B]: N knots down axis 0, B independent splines across axis 1.
"""

from __future__ import annotations

from typing import TypeAlias

import numpy as np
import tensorflow as tf

from geoml_math._typing import ArrayLike
from geoml_math.tf._tensors import as_float64, finite_checked, is_eager, safe_div
from geoml_math.tf._tensors import no_autograph as _no_autograph

__all__ = ["CubicSpline", "MonotonicCubicSpline", "MAX_STEPS"]

#: What the methods take: arrays or tensors, float64 inside.
Tensorish: TypeAlias = "ArrayLike | tf.Tensor"


def _check_knots(x, y, new, new_name: str):
    """Validate knots and queries; return [N, B] tensors and a squeeze flag."""
    x = as_float64(x, "x")
    y = as_float64(y, "y")
    new = as_float64(new, new_name)
    ranks = (x.shape.rank, y.shape.rank, new.shape.rank)
    if ranks == (1, 1, 1):
        x, y, new = x[:, None], y[:, None], new[:, None]
        squeeze = True
    elif ranks == (2, 2, 2):
        squeeze = False
    else:
        raise ValueError(
            f"x, y and {new_name} must all be [N, B], [N, B], [M, B] (or all "
            f"rank 1), got shapes {x.shape}, {y.shape} and {new.shape}"
        )
    if not x.shape.is_compatible_with(y.shape):
        raise ValueError(
            f"x and y must have the same shape, got {x.shape} and {y.shape}"
        )
    if x.shape[0] is not None and x.shape[0] < 2:
        raise ValueError(f"x must hold at least 2 knots, got shape {x.shape}")
    if (
        x.shape[1] is not None
        and new.shape[1] is not None
        and x.shape[1] != new.shape[1]
    ):
        raise ValueError(
            f"{new_name} must have the batch size of x ({x.shape[1]}), got "
            f"shape {new.shape}"
        )
    if is_eager(x, y, new):
        xv, yv = x.numpy(), y.numpy()
        if not (np.isfinite(xv).all() and np.isfinite(yv).all()):
            raise ValueError("x and y must be finite")
        if (xv[1:] < xv[:-1]).any():  # no difference taken: it may overflow
            raise ValueError("x must be sorted (non-decreasing) along axis 0")
        finite_checked(new, new_name)
    return x, y, new, squeeze


def _secants(x, y):
    """Interval widths h [N-1, B] and secants d, 0 on zero-width intervals."""
    h = x[1:] - x[:-1]
    d = safe_div(y[1:] - y[:-1], h)
    return h, d


def _hermite_table(x, y, m):
    """Per-interval coefficients, [B, N-1, 6]: x_k, h_k and c0..c3.

    On interval k the cubic is ``c0 + c1 s + c2 s^2 + c3 s^3`` with
    ``s = t - x_k``; a zero-width interval gets c2 = c3 = 0.
    """
    h, d = _secants(x, y)
    m0, m1 = m[:-1], m[1:]
    c2 = safe_div(3.0 * d - 2.0 * m0 - m1, h)
    c3 = safe_div(m0 + m1 - 2.0 * d, h * h)
    table = tf.stack([x[:-1], h, y[:-1], m0, c2, c3], axis=-1)  # [N-1, B, 6]
    return tf.transpose(table, [1, 0, 2])


def _locate(knots, new):
    """Interval index k [B, M] with knots[k] <= new < knots[k+1], clamped."""
    kt = tf.transpose(knots)
    nt = tf.transpose(new)
    k = tf.searchsorted(kt, nt, side="right", out_type=tf.int32) - 1
    n_int = tf.shape(knots, out_type=tf.int32)[0] - 1
    return tf.clip_by_value(k, 0, n_int - 1)


def _horner(coef, s):
    """Value and derivative of the cubic with coefficients ``coef[..., 2:6]``."""
    c0, c1, c2, c3 = coef[..., 2], coef[..., 3], coef[..., 4], coef[..., 5]
    value = c0 + s * (c1 + s * (c2 + s * c3))
    slope = c1 + s * (2.0 * c2 + s * (3.0 * c3))
    return value, slope


def _evaluate(table, k, new):
    """Spline value and slope at ``new`` [B, M] given the gathered intervals.

    Beyond the first and last knots the spline continues as the straight
    line with the end knot's slope, written as ``P(s_c) + P'(s_c) (s - s_c)``
    with s clamped into the interval, so one formula serves everywhere and
    its gradient is the right one.
    """
    coef = tf.gather(table, k, batch_dims=1)  # [B, M, 6]
    s = new - coef[..., 0]
    s_c = tf.clip_by_value(s, tf.zeros_like(s), coef[..., 1])
    value, slope = _horner(coef, s_c)
    return value + slope * (s - s_c), slope


def _monotone_bracket(coef, target):
    """The leftmost increasing piece of each cubic that crosses ``target``.

    ``coef`` is [B, M, 6] (x_k, h, c0..c3); the cubic goes from ``y_k <=
    target`` at s = 0 to ``y_{k+1} >= target`` at s = h. Its critical
    points (roots of the quadratic P') split [0, h] into monotone pieces;
    the first piece whose right end is at or above ``target`` starts below
    it, so it holds a root on which P is increasing. Returns (a, b) in s.
    Where the cubic overshoots between monotone knots, this is what keeps
    the answer a true root rather than the foot of a hump.
    """
    h = coef[..., 1]
    c1, c2, c3 = coef[..., 3], coef[..., 4], coef[..., 5]
    disc = c2 * c2 - 3.0 * c1 * c3
    real = disc >= 0.0
    root = tf.sqrt(tf.maximum(disc, 0.0))
    q = -(c2 + tf.where(c2 >= 0.0, root, -root))
    r1 = safe_div(q, 3.0 * c3)
    r2 = safe_div(c1, q)
    zero = tf.zeros_like(h)
    r1 = tf.where(real, tf.clip_by_value(r1, zero, h), h)
    r2 = tf.where(real, tf.clip_by_value(r2, zero, h), h)
    p1, p2 = tf.minimum(r1, r2), tf.maximum(r1, r2)
    g1 = _horner(coef, p1)[0] - target
    g2 = _horner(coef, p2)[0] - target
    a = tf.where(g1 >= 0.0, zero, tf.where(g2 >= 0.0, p1, p2))
    b = tf.where(g1 >= 0.0, p1, tf.where(g2 >= 0.0, p2, h))
    return a, b


def _safeguarded_newton(coef, target, t, a, b, iterations: int):
    """Newton iterations kept inside the sign-change bracket [a, b] (in s).

    Each step is a Horner pass over the gathered coefficients. The step
    solves the local quadratic model (second-order Newton, exact to
    O(step**3) on a cubic), so a root next to a hump converges as fast as
    any other; a step that would leave the bracket, or that goes the wrong
    way, is replaced by bisection. Runs as one ``tf.while_loop`` so the
    graph stays small whatever ``iterations`` is.
    """
    c2, c3 = coef[..., 4], coef[..., 5]

    def body(i, t, a, b):
        g, gp = _horner(coef, t)
        g = g - target
        a = tf.where(g < 0.0, t, a)
        b = tf.where(g > 0.0, t, b)
        gpp = 2.0 * c2 + 6.0 * c3 * t
        disc = gp * gp - 2.0 * g * gpp
        step = tf.where(
            disc >= 0.0,
            safe_div(-2.0 * g, gp + tf.sqrt(tf.maximum(disc, 0.0))),
            -safe_div(g, gp),
        )
        tn = t + step
        ok = (tn >= a) & (tn <= b) & ((step * g < 0.0) | tf.equal(g, 0.0))
        return i + 1, tf.where(ok, tn, 0.5 * (a + b)), a, b

    if iterations == 0:
        return t, a, b
    _, t, a, b = tf.while_loop(
        lambda i, *_: i < iterations,
        body,
        (tf.constant(0), t, a, b),
    )
    return t, a, b


#: The most Newton steps :meth:`CubicSpline.invert` takes unless asked for
#: more (``max_steps=``): three reach the rounding floor on monotone knots,
#: eight on overshooting ones, and every step beyond changes nothing.
MAX_STEPS = 1000


def _finite_or_raise(out, table, k, name, squeeze, beyond):
    """Eagerly, a ValueError when ``out`` [B, M] (a result at the queries
    ``name`` [M, B]) is not finite, saying where and why: the cubic of its
    interval ``k`` [B, M] of ``table`` already overflows float64 (knots too
    steep or too large), or else ``beyond`` (the query's own reason).  Inside
    ``tf.function`` nothing is checked (the values are not at hand)."""
    if not is_eager(out):
        return
    arr = out.numpy()
    bad = ~np.isfinite(arr)
    if not bad.any():
        return
    b, i = (int(v) for v in np.argwhere(bad)[0])
    at = f"{name} at [{i}]" if squeeze else f"{name} at [{i}, {b}]"
    kk = int(k.numpy()[b, i])
    coef = table.numpy()[b, kk]
    column = "" if squeeze else f" of column {b}"
    if not np.isfinite(coef[2:]).all():
        raise ValueError(
            f"{at}: the spline between knots {kk} and {kk + 1}{column} "
            "overflows float64 (its slope or curvature there is not a finite "
            "number: y knots near the top of float64, or knots nearly at one x "
            "with y values apart); scale y down, or x up"
        )
    raise ValueError(f"{at}: {beyond}")


def _is_int(x) -> bool:
    return isinstance(x, (int, np.integer)) and not isinstance(x, (bool, np.bool_))


def _check_steps(steps, max_steps) -> int:
    if not _is_int(max_steps):
        raise TypeError(f"max_steps must be an int, got {type(max_steps).__name__}")
    if not _is_int(steps):
        raise TypeError(f"steps must be an int, got {type(steps).__name__}")
    if steps < 1:
        raise ValueError(f"steps must be at least 1, got {steps}")
    if steps > max_steps:
        raise ValueError(
            f"steps must be at most max_steps={max_steps} (the work budget; "
            f"12 already reach the rounding floor), got {steps}: pass "
            f"max_steps={steps} to ask for that many"
        )
    return int(steps)


class _CubicSpline:
    """Cubic Hermite interpolation; subclasses choose the knot slopes."""

    def _slopes(self, x, y):
        raise NotImplementedError  # pragma: no cover

    @_no_autograph
    def interpolate(
        self, x: Tensorish, y: Tensorish, xnew: Tensorish, grad: bool = False
    ) -> tf.Tensor:
        """Optimized cubic spline interpolation.

        Parameters
        ----------
        x : [N, B] array_like or tf.Tensor, float64
            Knot x-coordinates, sorted (non-decreasing) down each column.
        y : [N, B] array_like or tf.Tensor, float64
            Knot y-coordinates.
        xnew : [M, B] array_like or tf.Tensor, float64
            New x-coordinates to interpolate at; column b is evaluated on
            spline b.
        grad : bool
            If True, also return the derivative dy/dx at ``xnew``.

        Returns
        -------
        ynew : [M, B] tf.Tensor
            The spline at ``xnew``. Rank-1 ``x``, ``y``, ``xnew`` (one
            spline) give rank-1 results.
        dydx : [M, B] tf.Tensor
            Only with ``grad=True``, returned as ``(ynew, dydx)``.

        Notes
        -----
        Beyond the end knots the spline continues linearly with the end
        slope. Everything is float64 and differentiable with respect to
        ``x``, ``y`` and ``xnew``, and runs inside ``tf.function``.

        Eagerly, a NaN or inf in ``x``, ``y`` or ``xnew`` is a ValueError (the
        query's names its first bad row), and so is a result that overflows
        float64 from finite input (y knots near the top of float64, a secant
        steeper than float64 holds, xnew so far beyond the end knots that the
        end slope carries the line past it): the message names the query
        and, where the knots are the cause, the interval. Inside
        ``tf.function`` nothing is checked: a NaN query gives NaN in its own
        entry only, a NaN knot NaN across its column (spline).
        """
        x, y, xnew, squeeze = _check_knots(x, y, xnew, "xnew")
        table = _hermite_table(x, y, self._slopes(x, y))
        k = _locate(x, xnew)
        value, slope = _evaluate(table, k, tf.transpose(xnew))
        for out, what in ((value, "value"), (slope, "slope"))[: 1 + bool(grad)]:
            _finite_or_raise(
                out, table, k, "xnew", squeeze,
                f"the spline's {what} there overflows float64 (y knots near "
                "its top, or xnew so far beyond the end knots that the end "
                "slope carries the line past it)",
            )  # fmt: skip
        value, slope = tf.transpose(value), tf.transpose(slope)
        if squeeze:
            value, slope = value[:, 0], slope[:, 0]
        return (value, slope) if grad else value

    @_no_autograph
    def interpolate_d1(self, x: Tensorish, y: Tensorish, xnew: Tensorish) -> tf.Tensor:
        """The derivative dy/dx of the spline at ``xnew``.

        Parameters
        ----------
        x, y : [N, B] array_like or tf.Tensor, float64
            Knots, as in :meth:`interpolate`.
        xnew : [M, B] array_like or tf.Tensor, float64
            Where to evaluate.

        Returns
        -------
        dydx : [M, B] tf.Tensor
            The slope; the end slopes beyond the end knots.
        """
        return self.interpolate(x, y, xnew, grad=True)[1]

    @_no_autograph
    def invert(
        self,
        x: Tensorish,
        y: Tensorish,
        ynew: Tensorish,
        steps: int = 12,
        *,
        max_steps: int = MAX_STEPS,
    ) -> tf.Tensor:
        """Solves interpolate(x, y, t) == ynew for t.

        Interpolating the knots the other way round, ``interpolate(y, x,
        ynew)``, is the obvious inverse and is not one: the inverse of a
        cubic is not a cubic, so the two curves meet at the knots and part
        between them. This solves the actual polynomial instead, by Newton
        from that same swapped-spline estimate, which converges
        quadratically because the estimate is already close.

        Parameters
        ----------
        x : [N, B] array_like or tf.Tensor, float64
            Knot coordinates, with x sorted and y monotone in it.
        y : [N, B] array_like or tf.Tensor, float64
            Knot coordinates, increasing or decreasing down each column.
        ynew : [M, B] array_like or tf.Tensor, float64
            Values to invert.
        steps : int
            Newton iterations (at least 1; a bool is refused). Each is a
            Horner pass over values already gathered (no search, no
            gather), so the default is generous on purpose.
        max_steps : int
            The work budget: more ``steps`` than this (1000 by default,
            ``MAX_STEPS``) is a ValueError; raise it to ask for more.

        Returns
        -------
        t : [M, B] tf.Tensor
            Shaped like ``ynew``.

        Notes
        -----
        The interval is located once, in y: for monotone knots, ynew between
        ``y[k]`` and ``y[k+1]`` has a root of the cubic on ``[x[k], x[k+1]]``
        (the cubic takes both end values there), so no step needs to search
        again. Where the cubic overshoots between monotone knots it is not
        monotone on that interval and may take ynew up to three times; its
        critical points (the roots of the quadratic f') split the interval,
        and the bracket is the leftmost piece on which f rises through ynew,
        so the answer is a true root, and a well-posed one. Each step keeps
        that bracket as a sign-change interval and takes the Newton step of
        the local quadratic model (exact to third order on a cubic, so a root
        next to a hump converges like any other) when it stays inside, else
        the bisection point: the iterate never wanders where the spline is
        nearly flat. On six samples of lognormal data (sigma 3, normal-score
        knots, 11 to 161 knots) with :class:`MonotonicCubicSpline` the worst
        error in t is 4e-3 after two steps and 7e-12, the rounding floor,
        from three on; :class:`CubicSpline`, whose cubics overshoot wildly on
        such data, reaches a residual of 3e-15 by eight. Twelve is generous.

        The last correction is taken from a detached iterate, so the
        derivative reported is the implicit one, ``dt/dynew = 1/f'(t)``
        (and ``-(df/dtheta)/f'(t)`` for the knots), rather than whatever
        differentiating the unrolled iteration would produce. Where
        ``f'(t) = 0`` (a flat run) the derivative reported is 0.

        Outside the range of the y-knots the linear extrapolation is
        inverted exactly; with a zero end slope the end knot is returned.
        Non-finite knots and values are refused eagerly and propagate inside
        ``tf.function``, as in :meth:`interpolate`; so is (eagerly) a ynew so
        far beyond the knots that its extrapolated t overflows float64.
        Accuracy is limited by the map, not by the iteration: where it
        compresses by a factor s, a residual at machine precision comes back
        magnified by 1/s.
        """
        steps = _check_steps(steps, max_steps)
        x, y, ynew, squeeze = _check_knots(x, y, ynew, "ynew")
        if is_eager(y):
            yv = y.numpy()  # compared, not subtracted: a difference may overflow
            down, up = yv[1:] < yv[:-1], yv[1:] > yv[:-1]
            if (down.any(axis=0) & up.any(axis=0)).any():
                raise ValueError("y must be monotone down each column to invert")
        # make every column increasing: both slope rules are odd in y
        sign = tf.where(
            y[-1] >= y[0],
            tf.constant(1.0, tf.float64),
            tf.constant(-1.0, tf.float64),
        )
        y = y * sign
        yn = tf.transpose(ynew * sign)  # [B, M]
        k = _locate(y, ynew * sign)

        forward = _hermite_table(x, y, self._slopes(x, y))
        swapped = _hermite_table(y, x, self._slopes(y, x))
        coef = tf.gather(forward, k, batch_dims=1)  # [B, M, 6]
        coef_d = tf.stop_gradient(coef)
        yn_d = tf.stop_gradient(yn)

        # swapped-spline estimate, clamped into the bracket
        est = tf.gather(tf.stop_gradient(swapped), k, batch_dims=1)
        sig = tf.clip_by_value(yn_d - est[..., 0], tf.zeros_like(yn_d), est[..., 1])
        t0 = est[..., 2] + sig * (est[..., 3] + sig * (est[..., 4] + sig * est[..., 5]))
        x_k = coef_d[..., 0]
        a, b = _monotone_bracket(coef_d, yn_d)
        t = tf.clip_by_value(t0 - x_k, a, b)
        t, a, b = _safeguarded_newton(coef_d, yn_d, t, a, b, steps - 1)
        t = t + x_k
        a = a + x_k
        b = b + x_k

        # last correction from the detached iterate: implicit derivative
        t_d = tf.stop_gradient(t)
        g, gp = _horner(coef, t_d - coef[..., 0])
        t = t_d - safe_div(g - yn, gp)
        t = tf.clip_by_value(t, a, b)

        # linear extrapolation beyond the y-range, inverted exactly
        m = self._slopes(x, y)
        below = yn < tf.transpose(y[:1])
        above = yn > tf.transpose(y[-1:])
        t_lo = tf.transpose(x[:1]) + safe_div(
            yn - tf.transpose(y[:1]), tf.transpose(m[:1])
        )
        t_hi = tf.transpose(x[-1:]) + safe_div(
            yn - tf.transpose(y[-1:]), tf.transpose(m[-1:])
        )
        t = tf.where(below, t_lo, tf.where(above, t_hi, t))
        # finite ynew so far beyond the knots that the extrapolated t
        # overflows float64, or knots whose cubic does: no number answers
        _finite_or_raise(
            t, forward, k, "ynew", squeeze,
            "it lies so far beyond the y-knots that its inverse on the linear "
            "extrapolation overflows float64",
        )  # fmt: skip
        t = tf.transpose(t)
        return t[:, 0] if squeeze else t


class CubicSpline(_CubicSpline):
    """Cubic spline with knot slopes from the neighbouring secants.

    Each interior knot's slope is the average of the two neighbouring
    secants, each weighted by the width of the opposite interval (the slope
    of the parabola through the three knots); the end slopes are the end
    secants, and the spline continues linearly beyond the end knots.
    Tensors are [N, B]: knots by batch, B independent splines.

    Notes
    -----
    A zero-width interval (a repeated knot) has its secant taken as 0, so
    repeated knots and flat runs give finite values and gradients. The
    spline is C1, not C2: it is local (a knot moves only its neighbouring
    intervals) and needs no linear solve, which is what makes it cheap and
    batched. It agrees with ``scipy.interpolate.CubicHermiteSpline`` given
    the same knot slopes.

    Examples
    --------
    >>> s = CubicSpline()
    >>> x = [0.0, 1.0, 2.0, 3.0]
    >>> y = [0.0, 1.0, 4.0, 9.0]
    >>> s.interpolate(x, y, [1.5, 4.0]).numpy()  # 4.0 extrapolates: 9 + 5
    array([ 2.25, 14.  ])
    >>> float(s.invert(x, y, [2.25])[0])
    1.5
    """

    def _slopes(self, x, y):
        h, d = _secants(x, y)
        inner = safe_div(h[1:] * d[:-1] + h[:-1] * d[1:], h[:-1] + h[1:])
        return tf.concat([d[:1], inner, d[-1:]], axis=0)


class MonotonicCubicSpline(CubicSpline):
    """Implementation of the monotonic spline algorithm by Steffen (1990).

    Monotone knots, increasing or decreasing, give a monotone spline that
    never leaves the range of its neighbouring knots: each interior slope is
    ``(sign(d0) + sign(d1)) * min(|d0|, |d1|, |p| / 2)`` with d0, d1 the
    neighbouring secants and p the parabola slope :class:`CubicSpline`
    uses; a knot at a local extremum gets slope 0. End slopes are the end
    secants, which stay inside Steffen's monotonicity bounds.

    References
    ----------
    M. Steffen, "A simple method for monotonic interpolation in one
    dimension", Astronomy and Astrophysics 239, 443-450 (1990).

    Examples
    --------
    >>> s = MonotonicCubicSpline()
    >>> y = s.interpolate([0.0, 1.0, 2.0, 3.0], [0.0, 0.0, 1.0, 1.0],
    ...                   [0.5, 2.5]).numpy()
    >>> bool(y[0] == 0.0), bool(y[1] == 1.0)
    (True, True)
    """

    def _slopes(self, x, y):
        h, d = _secants(x, y)
        p = safe_div(h[1:] * d[:-1] + h[:-1] * d[1:], h[:-1] + h[1:])
        d0, d1 = d[:-1], d[1:]
        inner = (tf.sign(d0) + tf.sign(d1)) * tf.minimum(
            tf.minimum(tf.abs(d0), tf.abs(d1)), 0.5 * tf.abs(p)
        )
        return tf.concat([d[:1], inner, d[-1:]], axis=0)
