"""TensorFlow helpers in everyday use (implementation of :mod:`geoml_math.tf`).

The public names are listed once, in :mod:`geoml_math.tf`.
"""

from __future__ import annotations

import logging
import sys
from collections.abc import Callable, Sequence
from types import FrameType
from typing import Any

import numpy as np
import tensorflow as tf

from geoml_math._typing import ArrayLike
from geoml_math.tf._tensors import as_float64, finite_checked, is_eager

_OWN_PREFIX = "geoml_math"
_NOTICE = "triggered tf.function retracing"


def _traced_function_module(record_frame_limit: int = 40) -> str | None:
    """The ``__module__`` of the Python function whose retracing is reported.

    TensorFlow's notice names the function only by its repr, so the filter
    looks up the caller's frame (``called_with_tracing(..., function_name,
    ...)``) that is logging it, which holds the function object itself.
    """
    frame: FrameType | None = sys._getframe(1)
    for _ in range(record_frame_limit):
        if frame is None:
            return None
        if frame.f_code.co_name == "called_with_tracing":
            fn = frame.f_locals.get("function_name")
            fn = getattr(fn, "__func__", fn)  # bound methods
            module = getattr(fn, "__module__", None)
            return module if isinstance(module, str) else None
        frame = frame.f_back
    return None


class _RetracingFilter(logging.Filter):
    """Drops TensorFlow's retracing notice for functions defined in geoml_math."""

    def filter(self, record: logging.LogRecord) -> bool:
        try:
            message = record.getMessage()
        except (TypeError, ValueError):  # a malformed record is not ours to judge
            return True
        if _NOTICE not in message:
            return True
        module = _traced_function_module()
        return not (module is not None and module.startswith(_OWN_PREFIX))


_FILTER = _RetracingFilter()


def silence_retracing_notices(silence: bool = True) -> None:
    """Whether to drop TensorFlow's retracing notice for geoml-math's own graphs.

    On by default: installed when :mod:`geoml_math.tf` is first imported.
    Call it with False to hear them, which is worth doing if a prediction
    seems to be spending its time compiling rather than computing.

    Parameters
    ----------
    silence : bool
        True to drop the notices, False to let them through.

    Notes
    -----
    The notice is the warning TensorFlow logs ("N out of the last M calls to
    <function> triggered tf.function retracing") on its ``tensorflow``
    logger. The filter drops it only when the retraced Python function was
    defined in a ``geoml_math`` module; notices about anyone else's functions
    always pass. Calling this repeatedly never installs a second filter.

    Examples
    --------
    >>> silence_retracing_notices(False)
    >>> silence_retracing_notices(True)
    >>> silence_retracing_notices(True)  # idempotent
    """
    if not isinstance(silence, (bool, np.bool_)):
        raise TypeError(f"silence must be a bool, got {type(silence).__name__}")
    logger = tf.get_logger()
    # remove every copy first, so repeated calls never stack filters
    while _FILTER in logger.filters:
        logger.removeFilter(_FILTER)
    if silence:
        logger.addFilter(_FILTER)


def pairwise_dist(
    mat_a: ArrayLike | tf.Tensor, mat_b: ArrayLike | tf.Tensor
) -> tf.Tensor:
    """Distances between every row of ``mat_a`` and every row of ``mat_b``.

    Parameters
    ----------
    mat_a : (m, d) array_like or tf.Tensor, float64
        First set of points.
    mat_b : (n, d) array_like or tf.Tensor, float64
        Second set of points.

    Returns
    -------
    dist : (m, n) tf.Tensor, float64
        ``dist[i, j] = |mat_a[i] - mat_b[j]|``.

    Notes
    -----
    Computed as ``sqrt(max(|a|^2 - 2 a.b + |b|^2, 0))``: one matrix product,
    so it is fast and traceable; the clamp at zero absorbs the rounding that
    can make the expansion slightly negative for coincident points. The
    expansion loses relative accuracy for points far apart from the origin
    compared with their separation: centre the points first when that
    matters. The gradient at exactly coincident points is not finite.

    Eagerly, NaN or inf in either matrix is a ValueError naming it, and so
    are coordinates whose squares overflow float64 (beyond about 1e154);
    in a traced graph the inputs are checked by
    :func:`tf.debugging.assert_all_finite` when the graph runs.

    Examples
    --------
    >>> pairwise_dist([[0.0, 0.0], [3.0, 4.0]], [[0.0, 0.0]]).numpy().ravel()
    array([0., 5.])
    """
    a = as_float64(mat_a, "mat_a")
    b = as_float64(mat_b, "mat_b")
    if a.shape.rank != 2 or b.shape.rank != 2:
        raise ValueError(
            f"mat_a and mat_b must be rank 2, got shapes {a.shape} and {b.shape}"
        )
    if a.shape[1] is not None and b.shape[1] is not None and a.shape[1] != b.shape[1]:
        raise ValueError(
            "mat_a and mat_b must have the same number of columns, got "
            f"shapes {a.shape} and {b.shape}"
        )
    a = finite_checked(a, "mat_a")
    b = finite_checked(b, "mat_b")
    sq_a = tf.reduce_sum(a * a, axis=1, keepdims=True)
    sq_b = tf.reduce_sum(b * b, axis=1, keepdims=True)
    sq = sq_a - 2.0 * tf.matmul(a, b, transpose_b=True) + tf.transpose(sq_b)
    dist = tf.sqrt(tf.maximum(sq, 0.0))
    if is_eager(dist) and not np.isfinite(dist.numpy()).all():
        big = max(float(tf.reduce_max(tf.abs(a))), float(tf.reduce_max(tf.abs(b))))
        raise ValueError(
            "pairwise_dist: the squared distances overflow float64 (coordinates "
            f"of mat_a and mat_b reach {big:.3g}; squares must stay below "
            "1.8e308): centre or scale the points first"
        )
    return dist


def training_step(
    optimizer: Any,
    loss: Callable[[], tf.Tensor],
    variables: tf.Variable | Sequence[tf.Variable],
) -> tf.Tensor:
    """Take one gradient step of ``optimizer`` on ``loss``.

    Parameters
    ----------
    optimizer : tf.keras.optimizers.Optimizer
        Anything with ``apply_gradients(pairs)``.
    loss : callable
        Called with no arguments; returns the scalar loss, computed from
        ``variables``. It is called exactly once, under a ``GradientTape``.
    variables : tf.Variable or sequence of tf.Variable
        The variables to update (Keras variables too); anything else, a
        tensor included, is a TypeError.

    Returns
    -------
    loss_value : () tf.Tensor
        The loss before the step.

    Notes
    -----
    A variable the loss does not depend on gets no update (its gradient is
    None and it is left out of ``apply_gradients``). Works eagerly and
    inside ``tf.function``.

    Examples
    --------
    >>> v = tf.Variable(3.0, dtype=tf.float64)
    >>> opt = tf.keras.optimizers.SGD(learning_rate=0.25)
    >>> float(training_step(opt, lambda: v**2, [v]))
    9.0
    >>> float(v.numpy())  # 3 - 0.25 * 6
    1.5
    """
    if not callable(loss):
        raise TypeError(
            f"loss must be a callable taking no arguments, got {type(loss).__name__}"
        )
    if not hasattr(optimizer, "apply_gradients"):
        raise TypeError(
            "optimizer must have an apply_gradients method, got "
            f"{type(optimizer).__name__}"
        )
    if isinstance(variables, (tf.Variable, tf.Tensor)):
        variables = [variables]
    if isinstance(variables, (str, bytes)) or not hasattr(variables, "__iter__"):
        raise TypeError(
            "variables must be a tf.Variable or a sequence of them, got "
            f"{type(variables).__name__}"
        )
    variables = list(variables)
    for i, v in enumerate(variables):
        # a Keras 3 variable is no tf.Variable, but assigns like one
        if not (isinstance(v, tf.Variable) or hasattr(v, "assign_sub")):
            raise TypeError(
                f"variables[{i}] must be a tf.Variable, got {type(v).__name__}"
            )
    with tf.GradientTape() as tape:
        value = loss()
    grads = tape.gradient(value, variables)
    pairs = [(g, v) for g, v in zip(grads, variables) if g is not None]
    if pairs:
        optimizer.apply_gradients(pairs)
    return value


def ensure_rank_2(x: ArrayLike | tf.Tensor) -> tf.Tensor:
    """A rank-1 tensor as a column; a rank-2 tensor unchanged.

    Parameters
    ----------
    x : (n,) or (n, k) array_like or tf.Tensor

    Returns
    -------
    x2 : (n, 1) or (n, k) tf.Tensor
        ``x[:, None]`` for rank 1, else ``x`` itself (dtype kept).

    Examples
    --------
    >>> ensure_rank_2([1.0, 2.0]).shape
    TensorShape([2, 1])
    """
    if isinstance(x, (str, bytes)) or x is None:
        raise TypeError(f"x must be array-like, got {type(x).__name__}")
    x = tf.convert_to_tensor(x)
    rank = x.shape.rank
    if rank == 1:
        return x[:, None]
    if rank == 2:
        return x
    raise ValueError(f"x must be rank 1 or 2, got shape {x.shape}")


def batched_dataset(
    y_data: ArrayLike | tf.Tensor, batch_size: int, shuffle: bool = True
) -> tf.data.Dataset:
    """A ``tf.data`` pipeline of (row, index) batches over ``y_data``.

    Parameters
    ----------
    y_data : (n, ...) array_like or tf.Tensor
        The rows to serve (float data is served as float64).
    batch_size : int
        Rows per batch; the last batch may be smaller.
    shuffle : bool
        If True, rows are shuffled with a buffer of n (a full, uniform
        shuffle, redone every epoch).

    Returns
    -------
    dataset : tf.data.Dataset
        Yields ``(rows, index)``: ``rows`` of shape (b, ...) and ``index``
        (b,) int64, the rows' positions in ``y_data``.

    Examples
    --------
    >>> ds = batched_dataset([[1.0], [2.0], [3.0]], 2, shuffle=False)
    >>> [i.numpy().tolist() for _, i in ds]
    [[0, 1], [2]]
    """
    if isinstance(y_data, (str, bytes)) or y_data is None:
        raise TypeError(f"y_data must be array-like, got {type(y_data).__name__}")
    if isinstance(batch_size, (bool, np.bool_)) or not isinstance(
        batch_size, (int, np.integer)
    ):
        raise TypeError(f"batch_size must be an int, got {type(batch_size).__name__}")
    if batch_size < 1:
        raise ValueError(f"batch_size must be at least 1, got {batch_size}")
    if not isinstance(y_data, (tf.Tensor, tf.Variable)):
        arr = np.asarray(y_data)
        if np.issubdtype(arr.dtype, np.floating):
            arr = arr.astype(np.float64, copy=False)
        y_data = arr
    y = tf.convert_to_tensor(y_data)
    if y.shape.rank is None or y.shape.rank < 1:
        raise ValueError(f"y_data must have at least one axis, got shape {y.shape}")
    n = y.shape[0]
    if n is None:
        n = tf.shape(y, out_type=tf.int64)[0]
    index = tf.range(n, dtype=tf.int64)
    ds = tf.data.Dataset.from_tensor_slices((y, index))
    if shuffle:
        ds = ds.shuffle(buffer_size=tf.cast(tf.maximum(n, 1), tf.int64))
    return ds.batch(int(batch_size))
