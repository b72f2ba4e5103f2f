"""What solve_hermite and field take: shapes, finite numbers, a frame float64 holds.

The shape checks name the argument and the shape seen (statically known
dimensions only, so that a trace passes what it does not know); the
finiteness checks are :func:`geoml_math.tf._tensors.finite_checked`. Both
functions take coordinates in the caller's frame. The kernels are powers of the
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

from geoml_math.rbf._basis import check_basis
from geoml_math.tf._tensors import as_float64, is_eager

__all__ = [
    "check_pairing",
    "check_shape",
    "centres_checked",
    "vectors_checked",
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

_LN2 = 0.6931471805599453

# the power of the distance each basis scales with
_DEGREE = {"cubic": 3.0, "thin_plate": 2.0, "linear": 1.0}


def check_pairing(basis, gradient_centres, weights, name, what, note=""):
    """The basis known, gradient centres and ``name`` together, and then cubic."""
    check_basis(basis)
    if (gradient_centres is None) != (weights is None):
        raise ValueError(
            f"gradient_centres and {name} must be given together, or both None"
        )
    if weights is not None and basis != "cubic":
        raise ValueError(
            f"{what} need basis 'cubic' (r**3), got {basis!r}: the thin-plate "
            f"and linear bases are not twice differentiable at 0{note}"
        )


def shape_str(shape):
    dims = ["None" if s is None else str(s) for s in shape.as_list()]
    return "(" + ", ".join(dims) + ("," if len(dims) == 1 else "") + ")"


def check_shape(t, name, want, what):
    """Refuse a static shape that cannot be ``want`` (ints, None = any).

    Only what is known statically is checked: eagerly every dimension, inside
    ``tf.function`` those the trace knows; a rank unknown at trace time passes.
    """
    shape = t.shape
    if shape.rank is None:
        return
    ok = shape.rank == len(want) and all(
        w is None or s is None or s == w for s, w in zip(shape.as_list(), want)
    )
    if not ok:
        raise ValueError(f"{name} must be {what}, got shape {shape_str(shape)}")


def centres_checked(centres, name="centres"):
    """centres as an (n, d) float64 tensor with d known statically; (t, n, d)."""
    centres = as_float64(centres, name, cast=True)
    if centres.shape.rank != 2 or centres.shape[-1] is None:
        seen = "unknown" if centres.shape.rank is None else shape_str(centres.shape)
        raise ValueError(
            f"{name} must be an (n, d) tensor with d known, got shape {seen}"
        )
    return centres, centres.shape[0], int(centres.shape[-1])


def pair_checked(locations, weights, d, loc_name, w_name):
    """(m, d) locations and (m, d) vectors on them, shapes checked."""
    locations = as_float64(locations, loc_name, cast=True)
    check_shape(
        locations, loc_name, (None, d), f"(m, {d}), with d = {d} as the centres"
    )
    m = locations.shape[0] if locations.shape.rank == 2 else None
    weights = as_float64(weights, w_name, cast=True)
    check_shape(
        weights,
        w_name,
        (m, d),
        f"(m, d) = ({'m' if m is None else m}, {d}), one row per row of {loc_name}",
    )
    return locations, weights


def vectors_checked(centres, n, d, locations, vectors, name):
    """``(gradient_centres, vectors)`` checked: ``vectors`` (m, d), one row per
    gradient centre; ``locations`` None when the gradient centres are the
    centres themselves (``n`` rows, maybe unknown)."""
    if locations is not None:
        return pair_checked(locations, vectors, d, "gradient_centres", name)
    vectors = as_float64(vectors, name, cast=True)
    rows = "n" if n is None else n
    check_shape(
        vectors,
        name,
        (n, d),
        f"(n, d) = ({rows}, {d}), one row per centre (gradient_centres is centres)",
    )
    return centres, vectors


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
