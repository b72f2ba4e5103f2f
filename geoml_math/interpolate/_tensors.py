"""Small TensorFlow helpers shared by the interpolators (private)."""

from __future__ import annotations

import numpy as np
import tensorflow as tf


def as_float64(x, name: str) -> tf.Tensor:
    """``x`` as a float64 tensor; a tensor of another dtype is a TypeError.

    NumPy arrays and sequences of numbers are converted (integers become
    float64); TensorFlow tensors must already be float64, so that a float32
    model is told rather than silently promoted.
    """
    if isinstance(x, (str, bytes)) or x is None:
        raise TypeError(f"{name} must be array-like, got {type(x).__name__}")
    if isinstance(x, (tf.Tensor, tf.Variable)):
        if x.dtype != tf.float64:
            raise TypeError(f"{name} must be float64, got {x.dtype.name}")
        return tf.convert_to_tensor(x)
    try:
        arr = np.asarray(x)
    except (ValueError, TypeError) as exc:
        raise ValueError(f"{name} could not be read as an array: {exc}") from None
    if arr.dtype == object or not (
        np.issubdtype(arr.dtype, np.number) or arr.dtype == bool
    ):
        raise TypeError(f"{name} must hold real numbers, got dtype {arr.dtype}")
    if np.issubdtype(arr.dtype, np.complexfloating):
        raise TypeError(f"{name} must hold real numbers, got dtype {arr.dtype}")
    return tf.convert_to_tensor(arr.astype(np.float64, copy=False))


def safe_div(num: tf.Tensor, den: tf.Tensor) -> tf.Tensor:
    """``num / den``, and 0 where ``den == 0``, with finite gradients there.

    The denominator is replaced before dividing (the double ``where``), so
    the unselected branch never holds an inf or NaN that would poison the
    gradient.
    """
    ok = tf.not_equal(den, 0.0)
    den_safe = tf.where(ok, den, tf.ones_like(den))
    return tf.where(ok, num / den_safe, tf.zeros_like(num / den_safe))


def is_eager(*tensors) -> bool:
    """True when the tensors hold values we can inspect now (not tracing)."""
    return tf.executing_eagerly() and all(
        not isinstance(t, tf.Tensor) or hasattr(t, "numpy") for t in tensors
    )


def no_autograph(fn):
    """Keep AutoGraph out of a function made of TensorFlow ops only.

    Our code has no Python control flow on tensors, so converting it buys
    nothing and costs seconds at the first trace inside ``tf.function``.
    """
    return tf.autograph.experimental.do_not_convert(fn)
