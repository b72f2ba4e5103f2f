"""The float64 tensor converter and small TensorFlow helpers (private).

:func:`as_float64` is the one door through which :mod:`geoml_math.tf`,
:mod:`geoml_math.interpolate` and :mod:`geoml_math.rbf` take arrays and
tensors; it imports nothing of the library, so each of them can use it.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any, TypeVar

import numpy as np
import tensorflow as tf

from geoml_math._typing import ArrayLike

__all__ = ["as_float64", "finite_checked", "safe_div", "is_eager", "no_autograph"]

_F64 = tf.float64

_F = TypeVar("_F", bound=Callable[..., Any])


def as_float64(x: ArrayLike | tf.Tensor, name: str, *, cast: bool = False) -> tf.Tensor:
    """``x`` as a float64 tensor; what cannot be float64 is a TypeError.

    One rule: a float64 tensor passes as it is, and NumPy arrays, numbers
    and sequences of real numbers are converted (integers become float64).
    ``cast`` decides what a tensor of another dtype is.

    Parameters
    ----------
    x : array_like or tf.Tensor or tf.Variable
        What to convert.
    name : str
        The argument's name, for the error messages.
    cast : bool
        False (:mod:`geoml_math.tf`, :mod:`geoml_math.interpolate`): a tensor
        must already be float64, so that a float32 model is told rather
        than silently promoted; NumPy booleans are read as 0 and 1. True
        (:mod:`geoml_math.rbf`): float and integer tensors are cast up to
        float64 (exactly, so gradients flow through the cast), booleans are
        refused as tensors and as arrays, and a sequence NumPy cannot read
        (e.g. a list of symbolic tensors inside ``tf.function``) is given
        to TensorFlow to convert.

    Returns
    -------
    tf.Tensor
        float64.

    Raises
    ------
    TypeError
        Strings, bytes, None, complex numbers or objects (both rules); a
        tensor of another dtype (``cast=False``) or not real (``cast=True``).
    ValueError
        ``cast=False``: a sequence NumPy cannot read as an array (ragged).

    Examples
    --------
    >>> as_float64([1, 2], "x").dtype
    tf.float64
    >>> as_float64(tf.constant([1.5], tf.float32), "x", cast=True).dtype
    tf.float64
    """
    if isinstance(x, (tf.Tensor, tf.Variable)):
        return _tensor_as_float64(x, name, cast)
    if isinstance(x, (str, bytes)) or x is None:
        raise TypeError(f"{name} must be array-like, got {type(x).__name__}")
    arr: np.ndarray | None
    try:
        arr = np.asarray(x)
    except (ValueError, TypeError) as exc:
        if not cast:
            raise ValueError(f"{name} could not be read as an array: {exc}") from None
        arr = None
    if cast and (arr is None or arr.dtype == object):
        return _converted_by_tensorflow(x, name)
    assert arr is not None  # read, since a failed read raised or converted
    if arr.dtype.kind not in ("fiu" if cast else "fiub"):
        note = " (float64; float32 and integers are cast)" if cast else ""
        raise TypeError(f"{name} must hold real numbers{note}, got dtype {arr.dtype}")
    return tf.convert_to_tensor(arr.astype(np.float64, copy=False))


def _tensor_as_float64(x, name: str, cast: bool) -> tf.Tensor:
    dtype = x.dtype
    if dtype == _F64:
        return tf.convert_to_tensor(x)
    if not cast:
        raise TypeError(f"{name} must be float64, got {dtype.name}")
    if dtype.is_floating or dtype.is_integer:
        return tf.cast(x, _F64)
    raise TypeError(
        f"{name} must be a float64 tensor (other real dtypes are cast), got "
        f"dtype {dtype.name}"
    )


def _converted_by_tensorflow(x, name: str) -> tf.Tensor:
    try:
        return tf.convert_to_tensor(x, _F64)
    except (TypeError, ValueError) as exc:
        raise TypeError(
            f"{name} must be a float64 tensor or array, got "
            f"{type(x).__name__}: {str(exc).splitlines()[0]}"
        ) from None


def finite_checked(t: tf.Tensor, name: str) -> tf.Tensor:
    """``t`` itself when every entry is finite; else an error naming ``name``.

    Eagerly (values at hand) a NaN or inf is a ValueError naming the argument
    and its first bad row (entry, for a vector). While tracing, ``t`` comes
    back through :func:`tf.debugging.assert_all_finite`, so a non-finite
    entry is an ``InvalidArgumentError`` carrying the same name when the graph
    runs (XLA, ``jit_compile=True``, drops the check: there NaN propagates).

    Examples
    --------
    >>> finite_checked(tf.constant([[1.0, float("nan")]], tf.float64), "u")
    Traceback (most recent call last):
    ...
    ValueError: u must be finite, but row 0 is [1.0, nan]
    """
    if not is_eager(t):
        return tf.debugging.assert_all_finite(t, f"{name} must be finite")
    arr = t.numpy()
    ok = np.isfinite(arr)
    if ok.all():
        return t
    if arr.ndim == 0:
        raise ValueError(f"{name} must be finite, got {float(arr)!r}")
    bad = int(np.argwhere(~ok)[0][0])
    what = "entry" if arr.ndim == 1 else "row"
    raise ValueError(f"{name} must be finite, but {what} {bad} is {arr[bad].tolist()}")


def safe_div(num: tf.Tensor, den: tf.Tensor) -> tf.Tensor:
    """``num / den``, and 0 where ``den == 0``, with finite gradients there.

    The denominator is replaced before dividing (the double ``where``), so
    the unselected branch never holds an inf or NaN that would poison the
    gradient.
    """
    ok = tf.not_equal(den, 0.0)
    den_safe = tf.where(ok, den, tf.ones_like(den))
    return tf.where(ok, num / den_safe, tf.zeros_like(num / den_safe))


def is_eager(*tensors: Any) -> bool:
    """True when the tensors hold values we can inspect now (not tracing)."""
    return tf.executing_eagerly() and all(
        not isinstance(t, tf.Tensor) or hasattr(t, "numpy") for t in tensors
    )


def no_autograph(fn: _F) -> _F:
    """Keep AutoGraph out of a function made of TensorFlow ops only.

    Our code has no Python control flow on tensors, so converting it buys
    nothing and costs seconds at the first trace inside ``tf.function``.
    """
    return tf.autograph.experimental.do_not_convert(fn)
