"""Keys' cubic convolution kernel: the weights and nodes of one axis (private).

A query at ``u`` grid steps from an axis's first node is a stencil of four
weights on four consecutive nodes, Keys' boundary rule folded in; a grid's
interpolant is the product of its axes' stencils (:mod:`._matrix`).
"""

from __future__ import annotations

import tensorflow as tf

__all__ = ["XLA_MIN_QUERIES", "use_xla", "axis_stencil"]

#: Queries from which the kernels run fused by XLA. XLA compiles once per
#: query count (about a second), which pays off only on large batches; below
#: this, and whenever the count is unknown while tracing, plain ops run.
XLA_MIN_QUERIES = 65536


def use_xla(t: tf.Tensor) -> bool:
    m = t.shape[0]
    return m is not None and m >= XLA_MIN_QUERIES


def _keys_weights(t, derivative: bool):
    """Keys' a = -1/2 weights (m, 4) for nodes i-1..i+2 at offset t in [0, 1]."""
    t2 = t * t
    if derivative:
        w = [
            0.5 * (-3.0 * t2 + 4.0 * t - 1.0),
            0.5 * (9.0 * t2 - 10.0 * t),
            0.5 * (-9.0 * t2 + 8.0 * t + 1.0),
            0.5 * (3.0 * t2 - 2.0 * t),
        ]
    else:
        t3 = t2 * t
        w = [
            0.5 * (-t3 + 2.0 * t2 - t),
            0.5 * (3.0 * t3 - 5.0 * t2 + 2.0),
            0.5 * (-3.0 * t3 + 4.0 * t2 + t),
            0.5 * (t3 - t2),
        ]
    return w


def _axis_stencil_eager(u, n: int, step: float, derivative: bool):
    """Weights (m, 4) and node indices (m, 4) along one axis.

    ``u`` is the position in grid steps from the first node, already inside
    [0, n - 1]. The interval is ``i = clip(floor(u), 0, n - 2)``, so the last
    node is the right end of the last interval. Keys' virtual nodes beyond
    the ends, ``f(-1) = 3 f0 - 3 f1 + f2`` and ``f(n) = 3 f(n-1) - 3 f(n-2) +
    f(n-3)``, are folded into the three real nodes they stand for, which are
    already in the stencil; the emptied slot keeps weight 0.
    """
    i = tf.clip_by_value(tf.floor(u), 0.0, float(n - 2))
    t = u - i
    w0, w1, w2, w3 = _keys_weights(t, derivative)
    first = tf.equal(i, 0.0)
    last = tf.equal(i, float(n - 2))
    zero = tf.zeros_like(t)
    w1, w2, w3, w0 = (
        tf.where(first, w1 + 3.0 * w0, w1),
        tf.where(first, w2 - 3.0 * w0, w2),
        tf.where(first, w3 + w0, w3),
        tf.where(first, zero, w0),
    )
    w2, w1, w0, w3 = (
        tf.where(last, w2 + 3.0 * w3, w2),
        tf.where(last, w1 - 3.0 * w3, w1),
        tf.where(last, w0 + w3, w0),
        tf.where(last, zero, w3),
    )
    ramp = tf.range(4, dtype=tf.int64)[None, :]
    if n >= 4:
        # slide the border stencils so the four nodes are always the window
        # start..start+3: distinct, contiguous along the axis
        first_w = [w1, w2, w3, zero]
        last_w = [zero, w0, w1, w2]
        w0, w1, w2, w3 = (
            tf.where(first, f, tf.where(last, g, w))
            for f, g, w in zip(first_w, last_w, [w0, w1, w2, w3])
        )
        start = tf.clip_by_value(tf.cast(i, tf.int64) - 1, 0, n - 4)
        index = start[:, None] + ramp
    else:  # three nodes: the emptied slot repeats a node with weight 0
        index = tf.clip_by_value(tf.cast(i, tf.int64)[:, None] - 1 + ramp, 0, n - 1)
    weights = tf.stack([w0, w1, w2, w3], axis=1)
    if derivative:
        weights = weights / step
    return weights, index


_axis_stencil_xla = tf.function(
    _axis_stencil_eager, jit_compile=True, reduce_retracing=True
)


def axis_stencil(
    u: tf.Tensor, n: int, step: float, derivative: bool
) -> tuple[tf.Tensor, tf.Tensor]:
    """:func:`_axis_stencil_eager`, fused by XLA (one trace per axis setup)."""
    if use_xla(u):
        return _axis_stencil_xla(u, int(n), float(step), bool(derivative))
    return _axis_stencil_eager(u, int(n), float(step), bool(derivative))
