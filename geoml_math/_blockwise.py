"""Point-wise queries on Dask arrays, mapped block by block.

A dask array of coordinates, ``(n, d)`` and chunked along the points, goes
through the same NumPy kernel a block at a time and comes back as a lazy
dask array: nothing is computed until the caller asks.  What the blocks need
(a mesh, an interpolator's recipe, a fitted model: the *payload*) enters the
graph once, as a single key every block task depends on, so the scheduler
sends it to each worker once instead of pickling it into every block's task.

This module knows no caller: each public function keeps its dask path beside
its NumPy path and hands :func:`map_points` a module-level kernel and its
payload.  It imports only the floor (``_lazy``), and dask inside the
functions.  Dask is an optional extra (``pip install 'geoml-math[dask]'``):
:func:`is_dask_array` recognises a dask array without importing dask at all,
so ``import geoml_math.geometry`` stays light and NumPy in, NumPy out is
untouched.

Validation splits in two: what the array's metadata tells (number of
dimensions and columns, dtype) is checked at once, at the door
(:func:`check_coordinates`), with the NumPy messages; what only its values
tell (NaN, coordinates outside a grid) is checked by the NumPy kernel on each
block and raised when the result is computed.  A block's ``ValueError`` is
re-raised in the terms of the whole array: the rows it names are counted
from the array's first row, and the shape it names is the array's, so the
message reads as the NumPy function's would on the whole array.  One thing a
block cannot know is what other blocks hold: where a message counts bad rows
(cubic convolution's "k of n queries lie outside the grid"), it counts those
of the block that raised, and says so when the array has more than one block.
"""

from __future__ import annotations

import re
import sys
import threading
from collections.abc import Callable
from typing import Any

import numpy as np

from geoml_math._lazy import require

__all__ = [
    "PAYLOAD_PREFIX",
    "is_dask_array",
    "dask_modules",
    "check_coordinates",
    "map_points",
    "PerProcess",
]

_EXTRA = "dask"
#: Key name prefix of the one graph key holding a payload.
PAYLOAD_PREFIX = "geoml-payload-"


class PerProcess:
    """A payload whose costly part is made on first use, once per process.

    Subclasses call ``PerProcess.__init__(self)`` and define ``make()`` (an
    engine, an interpolator built from the payload's arrays); ``built()``
    returns its result, made at most once per process, under a lock since a
    threaded worker runs several blocks at once.  Pickling leaves it behind:
    a worker receives the arrays and makes its own.
    """

    def __init__(self) -> None:
        self._built = None
        self._lock = threading.Lock()

    def __getstate__(self):
        state = self.__dict__.copy()
        state["_built"] = None
        del state["_lock"]
        return state

    def __setstate__(self, state):
        self.__dict__.update(state)
        self._lock = threading.Lock()

    def make(self) -> Any:
        """The costly part; subclasses define it."""
        raise NotImplementedError

    def built(self) -> Any:
        """What ``make()`` returns, made on this process's first call."""
        if self._built is None:
            with self._lock:
                if self._built is None:
                    self._built = self.make()
        return self._built


def is_dask_array(x: object) -> bool:
    """Whether ``x`` is a dask array, without importing dask.

    A dask array can only exist once ``dask.array`` has been imported, so
    when it has not been, the answer is False at no cost.
    """
    module = sys.modules.get("dask.array")
    if module is None or not type(x).__module__.startswith("dask"):
        return False
    return isinstance(x, module.Array)


def dask_modules(feature: str) -> tuple[Any, Any]:
    """``(dask, dask.array)``, or an ImportError naming ``feature``."""
    dask = require("dask", feature, _EXTRA)
    da = require("dask.array", feature, _EXTRA)
    return dask, da


def check_coordinates(coords: Any, name: str, dims: tuple[int, ...]) -> Any:
    """A dask (n, d) array of real numbers, rechunked to whole rows."""
    if coords.ndim != 2 or int(coords.shape[1]) not in dims:
        want = " or ".join(f"(n, {d})" for d in dims)
        raise ValueError(f"{name} must be a {want} array, got shape {coords.shape}")
    dtype = coords.dtype
    if dtype.kind not in "biufc":
        raise TypeError(f"{name} must hold numbers, got dtype {dtype}")
    if dtype.kind == "c":
        raise TypeError(f"{name} must hold real numbers, got dtype {dtype}")
    if len(coords.chunks[1]) != 1:
        coords = coords.rechunk({1: -1})
    return coords


def _ship(payload, feature, layout=None):
    """The payload as one graph key (a Delayed every block depends on).

    The key holds ``(payload, layout)``: ``layout``, the coordinates' row
    chunks and shape, is what a block needs to name its rows in the whole
    array's terms, carried once with the payload rather than in every
    block's task.
    """
    dask, _ = dask_modules(feature)
    from dask.base import tokenize

    name = f"{PAYLOAD_PREFIX}{type(payload).__name__}-{tokenize(payload, layout)}"
    return dask.delayed((payload, layout), name=name, traverse=False)


def _block_ids(coords):
    """Each block's index, as a blockwise argument costing a few bytes a task.

    ``map_blocks(block_id=...)`` would do, but wraps every task in a
    keyword-passing layer several times the size; ``None`` (no index, the
    errors then name the block's rows) if this dask lacks the class.
    """
    try:
        from dask.layers import ArrayBlockIdDep
    except ImportError:  # pragma: no cover - a dask without it
        return None
    return ArrayBlockIdDep(coords.chunks)


def _apply(block, shipped, index=None, *, kernel):
    """``kernel(payload, block)``; a ValueError in the terms of the whole array.

    ``shipped`` is ``(payload, layout)``, ``layout`` the array's ``(row
    chunks, shape)``; ``index`` the block's index (its first entry the row
    block; not named ``block_id``, which would make ``map_blocks`` pass it
    its costly way).  Without them the error passes as raised.
    """
    payload, layout = shipped
    try:
        return kernel(payload, block)
    except ValueError as exc:
        known = layout is not None and index is not None
        if known and type(exc) is ValueError and len(exc.args) == 1:
            # the same exception (type and traceback), in the array's terms
            message = _in_array_terms(str(exc), block.shape, layout, index[0])
            exc.args = (message,)
        raise


_ROW = re.compile(r"\brow (\d+)\b")
_COUNT = re.compile(r"\b(\d+) of (\d+) queries\b")


def _in_array_terms(message, block_shape, layout, index):
    """Block ``index``'s error message as the NumPy function's on the array.

    ``row k`` becomes the array's row (the block's first row plus ``k``),
    ``shape <block shape>`` the array's shape, and ``c of <block rows>
    queries`` ``c of <array rows> queries``, with a note that ``c`` counts
    this block's rows only when there are other blocks.  With unknown chunk
    sizes the block's place is unknown: the message says the rows and shape
    are the block's instead.
    """
    chunks, shape = layout
    if any(np.isnan(n) for n in chunks[:index]) or any(np.isnan(n) for n in shape):
        return (
            f"{message} [rows and shape are those of a block of the array, whose "
            "chunk sizes are unknown]"
        )
    start = int(sum(chunks[:index]))
    rows = block_shape[0]
    stop = start + rows
    shape = tuple(int(n) for n in shape)
    out = _ROW.sub(lambda m: f"row {start + int(m.group(1))}", message)
    out = out.replace(f"shape {tuple(block_shape)}", f"shape {shape}")
    counted = _COUNT.search(out)
    if counted and int(counted.group(2)) == rows:
        out = _COUNT.sub(lambda m: f"{m.group(1)} of {shape[0]} queries", out, 1)
        if len(chunks) > 1:
            note = f"counted in rows {start} to {stop - 1} only, the block that raised"
            out = f"{out} [{note}]"
    return out


def map_points(
    kernel: Callable[[Any, np.ndarray], np.ndarray],
    coordinates: Any,
    payload: Any,
    *,
    dtype: Any,
    columns: int | None = None,
    feature: str = "map_points",
) -> Any:
    """Map ``kernel(payload, block)`` over the row blocks of ``coordinates``.

    Parameters
    ----------
    kernel : callable
        ``kernel(payload, block) -> (k,)`` or ``(k, columns)`` ndarray for a
        ``(k, d)`` NumPy block; a module-level function, so it pickles by
        reference.  A ``ValueError`` it raises reaches the caller with the
        rows and shape it names turned into the whole array's (see the
        module docstring).
    coordinates : (n, d) dask.array.Array
        Chunked along the rows; the columns must be one chunk (as
        :func:`check_coordinates` leaves them).
    payload : object
        What every block needs (mesh arrays, an interpolator, a model);
        entered in the graph once, as a single key.
    dtype : numpy.dtype
        The dtype of the result.
    columns : int, optional
        Columns of the result; None for a ``(n,)`` result.
    feature : str
        Named in the ImportError when dask is missing.

    Returns
    -------
    result : (n,) or (n, columns) dask.array.Array
        Lazy, chunked along the rows like ``coordinates``.
    """
    coords = coordinates
    _, da = dask_modules(feature)
    shipped = _ship(payload, feature, (tuple(coords.chunks[0]), tuple(coords.shape)))
    ids = _block_ids(coords)
    dtype = np.dtype(dtype)
    if columns is None:  # (n,): the coordinates' column axis dropped
        shape = {"drop_axis": 1, "meta": np.empty((0,), dtype=dtype)}
    else:
        columns = int(columns)
        shape = {
            "chunks": (coords.chunks[0], (columns,)),
            "meta": np.empty((0, columns), dtype=dtype),
        }
    return da.map_blocks(
        _apply, coords, shipped, ids, kernel=kernel, dtype=dtype, **shape
    )
