"""The coordinate frame solve_hermite and field can work in, and its scaling.

Both take coordinates in the caller's frame. The kernels are powers of the
distance (``r**3``, ``r**2 log r``, ``r``), so a frame whose extent is far
from 1 makes the blocks of the system differ by ``extent**3`` and more: LU
fails on it below about 1e-5 and its weights over- or underflow further out.
Here are the limits of the frame (:data:`EXTENT_LIMITS`), checked eagerly as
a ValueError and traced as assertions, and the diagonal scaling by powers of
two that makes the system the one of a frame of extent about 1 (exactly:
multiplying by a power of two rounds nothing), so that inside the limits the
weights are as accurate as in the unit frame.
"""

from __future__ import annotations

import numpy as np
import tensorflow as tf

from geoml_math.tf._tensors import is_eager

__all__ = [
    "EXTENT_LIMITS",
    "frame_checked",
    "equilibration",
    "rhs_scale",
    "result_checked",
]

_DT = tf.float64

#: The extents (largest coordinate range of the centres and gradient
#: centres, a single centre's 0 excepted) and the largest coordinate
#: magnitude solve_hermite and field accept: inside them ``r**3`` and the
#: weights stay well within float64 (normal numbers: TensorFlow flushes
#: subnormals to zero); beyond them, fit in a frame of moderate size, e.g.
#: ``HermiteRBF.to_working``'s ``(x - mean) / extent``.
EXTENT_LIMITS = (1e-50, 1e50)

# the power of the distance each basis scales with
_LN2 = 0.6931471805599453

_DEGREE = {"cubic": 3.0, "thin_plate": 2.0, "linear": 1.0}


def _extent_and_size(centres, gradient_centres):
    pts = (
        centres
        if gradient_centres is None
        else tf.concat([centres, gradient_centres], axis=0)
    )
    pts = tf.stop_gradient(pts)
    lo = tf.reduce_min(pts, axis=0)
    hi = tf.reduce_max(pts, axis=0)
    extent = tf.reduce_max(hi - lo)
    size = tf.reduce_max(tf.maximum(tf.abs(lo), tf.abs(hi)))
    return extent, size


def frame_checked(centres, gradient_centres, who):
    """The centres' extent (a scalar tensor, no gradient), checked.

    Eagerly an extent outside :data:`EXTENT_LIMITS` (0 passes) or a
    coordinate beyond its upper limit is a ValueError; while tracing, the
    same test is an assertion that fails when the graph runs. ``centres``
    may be empty (then the extent is 0).
    """
    lo_lim, hi_lim = EXTENT_LIMITS
    if centres.shape.rank == 2 and centres.shape[0] == 0:
        return tf.constant(0.0, _DT)
    eager = is_eager(centres, gradient_centres)
    if eager:  # in NumPy: TensorFlow's kernels flush subnormals to zero
        pts = centres.numpy()
        if gradient_centres is not None:
            pts = np.concatenate([pts, gradient_centres.numpy()])
        extent = float(np.ptp(pts, axis=0).max())
        size = float(np.abs(pts).max())
    else:
        extent, size = _extent_and_size(centres, gradient_centres)
    what = "centres" if gradient_centres is None else "centres and gradient_centres"
    advice = (
        f"{who} works in frames of extent {lo_lim:.0e} to {hi_lim:.0e} with "
        f"coordinates within +-{hi_lim:.0e}, where r**3 and the weights stay "
        "within float64: give the coordinates in a frame of moderate size, "
        "e.g. HermiteRBF.to_working's (x - mean) / extent"
    )
    if eager:
        if not (extent == 0.0 or lo_lim <= extent <= hi_lim) or not size <= hi_lim:
            raise ValueError(
                f"the {what} span {extent:.3g} (largest coordinate range) and "
                f"reach {size:.3g} from the origin; {advice}"
            )
        return tf.constant(extent, _DT)
    ok = ((extent == 0.0) | ((extent >= lo_lim) & (extent <= hi_lim))) & (
        size <= hi_lim
    )
    check = tf.debugging.Assert(ok, [f"{who}: the {what} span", extent, advice])
    with tf.control_dependencies([check]):
        return tf.identity(extent)


def _power_of_two(exponent):
    return tf.pow(
        tf.constant(2.0, _DT), tf.clip_by_value(tf.round(exponent), -1000.0, 1000.0)
    )


def equilibration(extent, basis, n, m, d):
    """The diagonal D (N,) with D A D the system of a frame of extent ~1.

    With ``s`` the extent as a power of two and ``k`` the basis's degree,
    the blocks of A scale as ``s**k`` (values), ``s**(k-1)`` (values against
    gradients), ``s**(k-2)`` (gradients), 1 and ``s`` (drift); the unknowns
    alpha, beta, the constant and the slopes are scaled by ``s**(-k/2)``,
    ``s**(1-k/2)``, ``s**(k/2)`` and ``s**(k/2-1)``, rounded to powers of
    two. ``n`` and ``m`` may be tensors.
    """
    k = _DEGREE[basis]
    e = tf.round(_log2(extent))
    parts = [tf.fill([n], _power_of_two(-0.5 * k * e))]
    if m is not None:
        parts.append(tf.fill([m * d], _power_of_two((1.0 - 0.5 * k) * e)))
    parts.append(tf.reshape(_power_of_two(0.5 * k * e), [1]))
    parts.append(tf.fill([d], _power_of_two((0.5 * k - 1.0) * e)))
    return tf.concat(parts, axis=0)


def _log2(x):
    positive = x > 0.0
    safe = tf.where(positive, x, tf.ones_like(x))
    return tf.where(positive, tf.math.log(safe) / _LN2, tf.zeros_like(x))


def rhs_scale(b):
    """A power of two near ``max|b|`` (1 for b = 0), to divide b by."""
    return _power_of_two(_log2(tf.reduce_max(tf.abs(tf.stop_gradient(b)))))


def result_checked(t, name, who, why):
    """An output ``t`` of ``who`` checked finite: a ValueError naming its
    first bad row eagerly, ``tf.debugging.assert_all_finite`` while tracing."""
    message = f"{who}: {name} is not finite ({why})"
    if not is_eager(t):
        return tf.debugging.assert_all_finite(t, message)
    ok = tf.math.is_finite(t)
    if bool(tf.reduce_all(ok)):
        return t
    arr = ok.numpy()
    good = arr.reshape(arr.shape[0], -1).all(axis=1) if arr.ndim > 1 else arr
    row = int((~good).nonzero()[0][0])
    raise ValueError(f"{who}: {name} is not finite at row {row} ({why})")
