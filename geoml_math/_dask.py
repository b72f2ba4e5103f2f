"""The dask paths still gathered here, on :mod:`geoml_math._blockwise`.

The generic block map (:func:`map_points`, payload shipping, error
translation, :func:`is_dask_array`) lives in :mod:`geoml_math._blockwise`;
each module's dask path moves beside its NumPy path, and this module goes
when none is left here.
"""

from __future__ import annotations

import threading

import numpy as np

from geoml_math._blockwise import (
    PAYLOAD_PREFIX,
    check_coordinates,
    dask_modules,
    is_dask_array,
    map_points,
)
from geoml_math._numeric import FLOAT, INDEX

__all__ = [
    "PAYLOAD_PREFIX",
    "is_dask_array",
    "map_points",
    "map_sheet_elevation",
    "map_rbf",
    "map_interpolate",
    "declustering_weights",
]


# ------------------------------------------------------------ sheet_elevation
class _Sheet:
    """A sheet interpolator that pickles (matplotlib's does not).

    Holds the arrays the interpolator was built from and rebuilds it, once
    per process, on first use after unpickling.  The rebuilt interpolator
    is built from the same arrays by the same code, so it answers alike.
    """

    def __init__(self, interpolator):
        from matplotlib.tri import LinearTriInterpolator

        if type(interpolator) is not LinearTriInterpolator:
            raise TypeError(
                "a dask sheet_elevation needs the LinearTriInterpolator "
                f"sheet_interpolator returns, got {type(interpolator).__name__}"
            )
        own = interpolator._triangulation
        finder = interpolator._trifinder
        search = getattr(finder, "_triangulation", own)
        self._state = {
            "own": _tri_state(own),
            "search": _tri_state(search),
            "z": np.asarray(interpolator._z, dtype=FLOAT),
            "trapezoid": type(finder).__name__ == "TrapezoidMapTriFinder",
            "origin": getattr(interpolator, "_geoml_origin", None),
        }
        self._built = interpolator
        self._lock = threading.Lock()

    def __getstate__(self):
        return self._state

    def __setstate__(self, state):
        self._state = state
        self._built = None
        self._lock = threading.Lock()

    @property
    def interpolator(self):
        if self._built is None:
            with self._lock:
                if self._built is None:
                    self._built = self._rebuild()
        return self._built

    def _rebuild(self):
        from matplotlib.tri import LinearTriInterpolator, TrapezoidMapTriFinder

        s = self._state
        own = _tri_from_state(s["own"])
        finder = (
            TrapezoidMapTriFinder(_tri_from_state(s["search"]))
            if s["trapezoid"]
            else None
        )
        interp = LinearTriInterpolator(own, s["z"], trifinder=finder)
        if s["origin"] is not None:
            interp._geoml_origin = s["origin"]
        return interp


def _tri_state(t):
    mask = t.mask
    return (
        np.asarray(t.x),
        np.asarray(t.y),
        np.asarray(t.triangles),
        None if mask is None else np.asarray(mask),
    )


def _tri_from_state(state):
    from matplotlib.tri import Triangulation

    x, y, triangles, mask = state
    return Triangulation(x, y, triangles, mask=mask)


def _sheet_block(payload, block):
    from geoml_math.geometry._sheet import sheet_elevation

    return sheet_elevation(payload.interpolator, block)


def map_sheet_elevation(interpolator, coordinates):
    """:func:`geoml_math.geometry.sheet_elevation` for a dask array.

    Parameters
    ----------
    interpolator : matplotlib.tri.LinearTriInterpolator
        From :func:`geoml_math.geometry.sheet_interpolator`.
    coordinates : (n, 2) or (n, 3) dask.array.Array
        Locations; only the first two columns are read.

    Returns
    -------
    elevation : (n,) dask.array.Array of float64
        Lazy; NaN where the sheet does not reach.
    """
    from matplotlib.tri import TriInterpolator

    if not isinstance(interpolator, TriInterpolator):
        raise TypeError(
            "interpolator must be a matplotlib.tri.LinearTriInterpolator from "
            f"sheet_interpolator, got {type(interpolator).__name__}"
        )
    query = check_coordinates(coordinates, "coordinates", (2, 3))
    return map_points(
        _sheet_block,
        query,
        _Sheet(interpolator),
        dtype=FLOAT,
        feature="sheet_elevation on a dask array",
    )


# ----------------------------------------------------------------- HermiteRBF
_RBF_WHAT = ("value", "gradient", "evaluate")


def _rbf_block(payload, block):
    model, what, budget = payload
    if what == "value":
        return model(block, memory_budget=budget)
    value, gradient = model.evaluate(block, memory_budget=budget)
    if what == "gradient":
        return gradient
    return np.concatenate([value[:, None], gradient], axis=1)


def map_rbf(model, coordinates, what="value", *, memory_budget=None):
    """A fitted HermiteRBF evaluated over a dask array of locations.

    Parameters
    ----------
    model : HermiteRBF
        Fitted; pickled into the graph once (its weights and centres).
    coordinates : (n, d) dask.array.Array
        Locations in the caller's frame.
    what : {"value", "gradient", "evaluate"}
        ``model(x)``, ``model.gradient(x)`` or ``model.evaluate(x)``.
    memory_budget : int, optional
        Bytes per evaluation chunk inside a block; the model's by default.

    Returns
    -------
    (n,) dask array, (n, d) dask array, or a pair of them for "evaluate"
        Lazy float64; "evaluate" computes value and gradient in one pass
        per block.
    """
    from geoml_math._validation import check_choice
    from geoml_math.rbf import HermiteRBF

    if not isinstance(model, HermiteRBF):
        raise TypeError(f"model must be a HermiteRBF, got {type(model).__name__}")
    what = check_choice(what, "what", _RBF_WHAT)
    d = model._d
    query = check_coordinates(coordinates, "x", (d,))
    payload = (model, what, memory_budget)
    feature = "HermiteRBF on a dask array"
    if what == "value":
        return map_points(_rbf_block, query, payload, dtype=FLOAT, feature=feature)
    if what == "gradient":
        return map_points(
            _rbf_block, query, payload, dtype=FLOAT, columns=d, feature=feature
        )
    both = map_points(
        _rbf_block, query, payload, dtype=FLOAT, columns=d + 1, feature=feature
    )
    return both[:, 0], both[:, 1:]


# ---------------------------------------------------------- cubic convolution
def _interp_block(payload, block):
    interp, values = payload
    return np.asarray(interp.interpolate(values, block).numpy(), dtype=FLOAT)


def map_interpolate(interp, values, coordinates):
    """A cubic convolution interpolator's ``interpolate`` over a dask array.

    Parameters
    ----------
    interp : cubic convolution interpolator
        ``CubicConv1D``, ``CubicConv2DSeparable``, ``CubicConv3DSeparable``,
        ``CubicConv2DFull`` or ``CubicConvND``: the grid.
    values : (full_size,) or (full_size, c) array_like or tf.Tensor
        Node values in Fortran order; entered in the graph once.
    coordinates : (m, d) dask.array.Array
        Query locations, inside the grid (checked per block, raised when
        computed, naming the array's row; the count of queries outside is
        the raising block's, as the message says when there are others).

    Returns
    -------
    (m,) or (m, c) dask.array.Array of float64
        Lazy NumPy blocks (not tensors).
    """
    from geoml_math.interpolate._cubic_conv import _Interpolator

    if not isinstance(interp, _Interpolator):
        raise TypeError(
            f"interp must be a cubic convolution interpolator, got "
            f"{type(interp).__name__}"
        )
    vals = values.numpy() if hasattr(values, "numpy") else np.asarray(values)
    # the interpolator's own check, at the door rather than per block
    vals = np.asarray(interp._check_values(vals).numpy(), dtype=FLOAT)
    d = interp.ndim
    if d == 1 and coordinates.ndim == 1:
        coordinates = coordinates[:, None]
    query = check_coordinates(coordinates, "coordinates", (d,))
    feature = "cubic convolution on a dask array"
    columns = None if vals.ndim == 1 else vals.shape[1]
    return map_points(
        _interp_block,
        query,
        (interp, vals),
        dtype=FLOAT,
        columns=columns,
        feature=feature,
    )


# ------------------------------------------------------- declustering_weights
#: Lattices with at most this many cells (and at most 8 per sample, as in
#: the NumPy path) are counted with a dense bincount per block, summed; finer
#: ones with sorted (key, count) pairs per block, merged.  Every block of
#: every lattice holds a table that size, so it is kept small (8 MB).
_DENSE_TABLE = 1 << 20


def _lattice_plan(span, cell):
    """Packing of a lattice's integer cell coordinates into one int64 key.

    The same packing as the NumPy path (cells per axis from the span).
    """
    extent = np.floor(span / cell + 1.0).astype(INDEX) + 1
    total = float(np.prod(extent.astype(FLOAT)))
    if not total < 2.0**62:
        raise ValueError(
            f"cell {cell!r} is too fine for the coordinates' span "
            f"{span.tolist()}: the lattice has {total:.3g} cells, more than a "
            "dask declustering can key (2**62); give a larger cell"
        )
    strides = np.ones(span.size, dtype=INDEX)
    strides[1:] = np.cumprod(extent[:-1])
    return int(total), strides


def _cell_keys(block, lo, cell, k, origins, strides):
    """Packed cell keys (m,) of a (m, d) block on lattice k: the NumPy formula."""
    buf = (np.asarray(block, dtype=FLOAT) - lo).T
    buf = buf + cell * k / origins
    buf = buf / cell
    idx = buf.astype(INDEX)
    key = idx[0].copy()
    for axis in range(1, idx.shape[0]):
        key += idx[axis] * strides[axis]
    return key


def _block_counts(block, mask, plan):
    """Per-lattice counts of one block: dense bincounts or (keys, counts)."""
    lo, cell, origins, strides, total, dense = plan
    if mask is not None:
        block = block[mask]
    out = []
    for k in range(origins):
        key = _cell_keys(block, lo, cell, k, origins, strides)
        if dense:
            out.append(np.bincount(key, minlength=total))
        else:
            keys, counts = np.unique(key, return_counts=True)
            out.append((keys, counts.astype(INDEX)))
    return out


def _merge_counts(a, b, dense):
    if dense:
        return [x + y for x, y in zip(a, b)]
    out = []
    for (ka, ca), (kb, cb) in zip(a, b):
        keys, inverse = np.unique(np.concatenate([ka, kb]), return_inverse=True)
        counts = np.bincount(
            inverse.reshape(-1), weights=np.concatenate([ca, cb]), minlength=len(keys)
        )
        out.append((keys, counts.astype(INDEX)))
    return out


class _Tables:
    """The per-cell counts of every lattice of one cell size, and the scale."""

    def __init__(self, plan, tables, n):
        self.plan = plan
        self.tables = tables
        lo, cell, origins, strides, total, dense = plan
        occupied = sum(int(np.count_nonzero(t)) if dense else len(t[0]) for t in tables)
        # the raw weights sum to the occupied cells over the lattices
        self.scale = n / (occupied / origins) if occupied else 1.0

    def raw(self, block, mask=None):
        """Mean over the lattices of 1 / count, per row, as the NumPy path."""
        lo, cell, origins, strides, total, dense = self.plan
        if mask is not None:
            block = block[mask]
        acc = np.zeros(len(block), dtype=FLOAT)
        for k, table in enumerate(self.tables):
            key = _cell_keys(block, lo, cell, k, origins, strides)
            if dense:
                count = table[key]
            else:
                count = table[1][np.searchsorted(table[0], key)]
            acc += 1.0 / count
        acc /= origins
        return acc


def _weights_block(block, tables):
    return tables.raw(block) * tables.scale


def _sums_block(block, vals, mask, tables):
    """(sum of w v, sum of w) over the finite-valued rows of a block."""
    w = tables.raw(block, mask)
    v = vals[mask]
    return np.array([float(np.einsum("i,i->", w, v)), float(w.sum())])


def _count_tables(dask, coords, mask, plan, n):
    """A Delayed _Tables: per-block counts, merged in a binary tree."""
    blocks = coords.to_delayed().ravel()
    masks = [None] * len(blocks) if mask is None else mask.to_delayed().ravel()
    parts = [
        dask.delayed(_block_counts, pure=True)(b, m, plan)
        for b, m in zip(blocks, masks)
    ]
    dense = plan[-1]
    while len(parts) > 1:
        merged = [
            dask.delayed(_merge_counts, pure=True)(a, b, dense)
            for a, b in zip(parts[::2], parts[1::2])
        ]
        if len(parts) % 2:
            merged.append(parts[-1])
        parts = merged
    return dask.delayed(_Tables, pure=True)(plan, parts[0], n)


def _plan(lo, span, cell, origins, n):
    total, strides = _lattice_plan(span, cell)
    dense = total <= min(_DENSE_TABLE, max(8 * n, 1 << 16))
    return (lo, float(cell), origins, strides, total, dense)


def declustering_weights(coordinates, values=None, cell=None, origins=4, n_sizes=24):
    """:func:`geoml_math.geometry.declustering_weights` for dask coordinates.

    The coordinates' minimum corner and span are computed first (one pass),
    so the lattices are keyed globally.  Per-cell counts are then a
    reduction (per block a bincount of the packed keys, or sorted unique
    keys for lattices of more than 2**20 cells, merged in a tree) and the
    weights a second, lazy block-wise pass with the count tables in the
    graph once.  Without ``cell`` the sweep over ``n_sizes`` sizes is
    computed the same way (all sizes in one compute: the counts, then the
    declustered means) before the weights.  Returns ``(weights, cell)``: a
    lazy ``(n,)`` dask array and a float.

    The weights are the NumPy path's raw weights, bit for bit; the final
    scale to sum ``n`` divides by the occupied cells (what the raw weights
    sum to, exactly) rather than by their float sum, so it needs no third
    pass and may differ from the NumPy weights in the last bit.  A count
    table holds one entry per occupied cell (at most ``n``) and goes to
    every worker: the memory bound of this design.
    """
    from geoml_math._validation import as_float, as_int

    feature = "declustering_weights on a dask array"
    dask, da = dask_modules(feature)
    coords = check_coordinates(coordinates, "coordinates", (1, 2, 3)).astype(FLOAT)
    n, d = coords.shape
    if np.isnan(n):
        raise ValueError(
            "coordinates has unknown chunk sizes; call compute_chunk_sizes() first"
        )
    n, d = int(n), int(d)
    origins = as_int(origins, "origins", minimum=1)
    n_sizes = as_int(n_sizes, "n_sizes", minimum=1)
    if cell is not None:
        cell = as_float(cell, "cell", positive=True)
    elif values is None:
        raise ValueError(
            "declustering_weights needs a cell, or values to choose one by: "
            "give cell=<side> or values=<one per location>"
        )
    vals = None
    if cell is None:
        vals = _dask_values(da, values, coords)
    ones = da.ones(n, chunks=coords.chunks[0], dtype=FLOAT)
    given = 0.0 if cell is None else cell
    if n < 2:
        return ones, given
    if vals is None:
        lo, hi = dask.compute(coords.min(axis=0), coords.max(axis=0))
    else:
        finite = da.isfinite(vals)
        nan_rows = ~finite[:, None]
        lo, hi, n_finite, lo_f, hi_f, vsum, vmax = dask.compute(
            coords.min(axis=0),
            coords.max(axis=0),
            finite.sum(),
            da.where(nan_rows, np.inf, coords).min(axis=0),
            da.where(nan_rows, -np.inf, coords).max(axis=0),
            da.where(finite, vals, 0.0).sum(),
            abs(da.where(finite, vals, 0.0)).max(),
        )
    span = hi - lo
    if not float(span.max()) > 0:
        return ones, given
    if cell is None:
        n_finite = int(n_finite)
        if n_finite < 2:
            return ones, 0.0
        cell = _choose_cell(
            dask,
            coords,
            vals,
            finite,
            lo_f,
            hi_f,
            n_finite,
            vsum,
            vmax,
            origins,
            n_sizes,
        )
        if cell == 0.0:
            return ones, 0.0
    plan = _plan(lo, span, cell, origins, n)
    tables = _count_tables(dask, coords, None, plan, n)
    return (
        da.map_blocks(
            _weights_block,
            coords,
            tables,
            drop_axis=1,
            dtype=FLOAT,
            meta=np.empty((0,), dtype=FLOAT),
        ),
        float(cell),
    )


def _dask_values(da, values, coords):
    n = int(coords.shape[0])
    if is_dask_array(values):
        vals = values
    else:
        from geoml_math.geometry._declus import _check_values

        vals = da.from_array(_check_values(values, n), chunks=(coords.chunks[0],))
    if vals.ndim != 1 or vals.shape[0] != n:
        raise ValueError(
            f"values must be a ({n},) array, one per location, got shape {vals.shape}"
        )
    if vals.dtype.kind not in "biuf":
        raise TypeError(f"values must hold real numbers, got dtype {vals.dtype}")
    return vals.astype(FLOAT).rechunk((coords.chunks[0],))


def _choose_cell(dask, coords, vals, finite, lo, hi, n, vsum, vmax, origins, n_sizes):
    """The NumPy sweep over the finite-valued samples, as dask reductions."""
    from geoml_math.geometry._declus import _TIE

    d = coords.shape[1]
    span = hi - lo
    length = float(span.max())
    if not length > 0:
        return 0.0
    smallest = max(length / n ** (1.0 / d), length * 1e-3)
    sizes = np.geomspace(smallest, length, n_sizes)
    naive = vsum / n
    blocks = coords.to_delayed().ravel()
    vblocks = vals.to_delayed().ravel()
    mblocks = finite.to_delayed().ravel()
    sums = []
    for size in sizes:
        plan = _plan(lo, span, float(size), origins, n)
        tables = _count_tables(dask, coords, finite, plan, n)
        parts = [
            dask.delayed(_sums_block, pure=True)(b, v, m, tables)
            for b, v, m in zip(blocks, vblocks, mblocks)
        ]
        sums.append(dask.delayed(sum)(parts))
    (sums,) = dask.compute(sums)
    tie = _TIE * max(float(vmax), np.finfo(FLOAT).tiny)
    best_cell, best_dep = float(sizes[0]), -np.inf
    for size, (wv, w) in zip(sizes, sums):
        dep = abs(wv / w - naive)
        if dep > best_dep + tie:
            best_cell, best_dep = float(size), dep
    return best_cell
