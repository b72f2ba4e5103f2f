"""Cell declustering: one vote per cell, split among the samples in it.

The contract (CONVENTIONS.md): on lattice ``k`` of ``origins`` a sample's
weight is one over the number of samples sharing its cell, the cells being
keyed by ``floor((x - x_min + cell * k / origins) / cell)`` with ``x_min`` the
coordinates' minimum corner; the weights are averaged over the lattices and
scaled to sum to the number of samples.  Anchoring the lattices at the data
rather than at coordinate 0 is what makes the answer independent of where the
origin is (geoML's lattice starts at 0, so the same samples moved to mine-grid
coordinates chose another cell).

Each lattice costs one pass over the samples: floor, pack the integer cell
coordinates into one int64 key, ``bincount``.  The automatic cell sweeps
``n_sizes`` sizes, so at the defaults that is 96 passes and nothing else of
any size.

A dask array of coordinates takes the same formula (:func:`_indices`,
:func:`_pack`), the same sizes (:func:`sweep_sizes`) and the same choice
among them (:class:`_Choice`), with the counting spread over the blocks:
per-block count tables merged in a tree, then a block-wise pass for the
weights, the tables in the graph once.  (The module is some 680
lines, long because both paths live here beside the formula they share.)
"""

from __future__ import annotations

import math

import numpy as np

from geoml_math._blockwise import check_coordinates, dask_modules, is_dask_array
from geoml_math._numeric import FLOAT, FLOAT_MAX, INDEX
from geoml_math._typing import ArrayLike, FloatArray
from geoml_math._validation import as_float, as_int, as_points

__all__ = ["declustering_weights", "cell_size_sweep", "sweep_sizes", "check_values"]

# Keys are counted with ``bincount`` while the lattice has at most this many
# cells per sample (plus a floor for tiny samples); a finer given cell falls
# back to sorting the keys.
_DENSE_CELLS_PER_SAMPLE = 8
_DENSE_CELLS_FLOOR = 1 << 16
# On dask every block of every lattice holds a count table, so dense ones are
# also kept to this many cells (8 MB); finer lattices count sorted
# (key, count) pairs per block, merged.
_DASK_DENSE_CELLS = 1 << 20
# Lattices with this many cells or more cannot pack their keys into int64.
_PACKABLE = 2.0**62
# Departures within this fraction of the values' magnitude are ties.
_TIE = 1e-12
#: Most shifted lattices and most candidate cell sizes declustering takes.
MAX_ORIGINS = 1000
MAX_SIZES = 1000


def check_values(values: ArrayLike, n: int) -> FloatArray:
    """``values`` as a float64 ``(n,)`` array, one per location, or raise."""
    if isinstance(values, (str, bytes)):
        raise TypeError(f"values must be array-like, got {type(values).__name__}")
    try:
        arr = np.asarray(values)
    except (ValueError, TypeError) as exc:
        raise ValueError(f"values could not be read as an array: {exc}") from None
    if arr.dtype == object or not (
        np.issubdtype(arr.dtype, np.number) or arr.dtype == bool
    ):
        raise TypeError(f"values must hold numbers, got dtype {arr.dtype}")
    if np.issubdtype(arr.dtype, np.complexfloating):
        raise TypeError(f"values must hold real numbers, got dtype {arr.dtype}")
    if arr.ndim != 1 or arr.shape[0] != n:
        raise ValueError(
            f"values must be a ({n},) array, one per location, got shape {arr.shape}"
        )
    return arr.astype(FLOAT, copy=False)


# ------------------------------------------------------------ the lattices
def _layout(span, cell):
    """Cells in a lattice (a float) and the strides packing its keys.

    Cell indices run from 0 to ``floor(span / cell + 1)`` per axis; the
    strides are the mixed-radix packing into one int64, valid (and filled)
    only when the lattice has fewer than ``2**62`` cells.
    """
    extent = np.floor(span / cell + 1.0).astype(INDEX) + 1
    total = float(np.prod(extent.astype(FLOAT)))
    strides = np.ones(span.size, dtype=INDEX)
    if total < _PACKABLE:
        strides[1:] = np.cumprod(extent[:-1])
    return total, strides


def _indices(shifted, cell, origins, buf):
    """The integer cell coordinates ``(d, n)`` on each lattice in turn.

    ``shifted`` is ``(d, n)``, the coordinates less their minimum corner;
    ``buf`` a float buffer of its shape.  Lattice ``k`` is the contract's
    ``floor((x - x_min + cell * k / origins) / cell)``.
    """
    for k in range(origins):
        np.add(shifted, cell * k / origins, out=buf)
        np.divide(buf, cell, out=buf)
        # Everything is >= 0 (the coordinates less their minimum, plus a
        # non-negative shift), so truncation is the floor.
        yield buf.astype(INDEX)


def _pack(idx, strides):
    """One int64 key per column of ``idx`` (which it overwrites)."""
    key = idx[0]
    for axis in range(1, idx.shape[0]):
        idx[axis] *= strides[axis]
        key += idx[axis]
    return key


class _Lattices:
    """The shifted lattices of one cell size over fixed coordinates.

    ``shifted`` is ``(d, n)``: the coordinates minus their minimum corner,
    one contiguous row per axis.
    """

    def __init__(self, shifted: np.ndarray, span: np.ndarray, origins: int):
        self.shifted = shifted
        self.span = span
        self.origins = origins
        self.n = shifted.shape[1]
        self._buf = np.empty_like(shifted)

    def weights(self, cell: float) -> np.ndarray:
        """Raw weights: the mean over the lattices of 1 / count, shape (n,)."""
        n = self.n
        total, strides = _layout(self.span, cell)
        dense = total <= max(_DENSE_CELLS_PER_SAMPLE * n, _DENSE_CELLS_FLOOR)
        packable = total < _PACKABLE
        acc = np.zeros(n, dtype=FLOAT)
        shifted, buf = self.shifted, self._buf
        if float(self.span.max()) + cell > FLOAT_MAX / 4.0:
            # Coordinates spread near the largest float64 would overflow when
            # shifted by a fraction of a cell: an eighth of both gives the
            # same indices (a power of two scales exactly).
            shifted, cell = shifted * 0.125, cell * 0.125
        for idx in _indices(shifted, cell, self.origins, buf):
            if packable:
                key = _pack(idx, strides)
                if dense:
                    count = np.bincount(key, minlength=int(total))
                    if total < n:
                        with np.errstate(divide="ignore"):
                            acc += (1.0 / count)[key]
                    else:
                        acc += 1.0 / count[key]
                    continue
                _, inverse, count = np.unique(
                    key, return_inverse=True, return_counts=True
                )
            else:
                _, inverse, count = np.unique(
                    idx, axis=1, return_inverse=True, return_counts=True
                )
            acc += 1.0 / count[inverse.reshape(-1)]
        acc /= self.origins
        return acc


# --------------------------------------------------------------- the sweep
def sweep_sizes(span: np.ndarray, n: int, n_sizes: int) -> FloatArray:
    """The cell sides the automatic choice tries, ``(n_sizes,)`` float64.

    ``geomspace(max(L / n**(1/d), L / 1000), L, n_sizes)``, ``L`` the
    largest of the ``(d,)`` ``span`` (positive) of ``n`` samples.
    """
    length = float(span.max())
    smallest = max(length / n ** (1.0 / span.size), length * 1e-3)
    return np.geomspace(smallest, length, n_sizes)


class _Choice:
    """The size whose declustered mean departs furthest from the naive one.

    Sizes are offered in sweep order; a later one must beat the best so far
    by more than rounding (``_TIE`` of the values' largest magnitude), so
    ties go to the first.
    """

    def __init__(self, first_size, naive, largest):
        self.cell = float(first_size)
        self.naive = naive
        self.tie = _TIE * max(float(largest), np.finfo(FLOAT).tiny)
        self._best = -np.inf

    def offer(self, size, mean) -> bool:
        """Whether ``size``, of declustered mean ``mean``, is the new best."""
        departure = abs(mean - self.naive)
        if departure > self._best + self.tie:
            self.cell, self._best = float(size), departure
            return True
        return False


def _value_scale(values: np.ndarray, n: int | None = None) -> float:
    """A power of two bringing finite values so large that their sum could
    overflow (beyond ``FLOAT_MAX / 4n``) to at most 1; 1.0 otherwise.  The
    declustered means are taken on the scaled values and scaled back: the
    choice of cell, which compares them relative to the largest value, is
    the same."""
    largest = float(np.abs(values).max()) if values.size else 0.0
    n = values.size if n is None else n
    if largest <= FLOAT_MAX / (4.0 * max(n, 1)):
        return 1.0
    return math.ldexp(1.0, -math.frexp(largest)[1])


def _sweep(coords, values, origins, n_sizes):
    """``(size, declustered mean, raw weights)`` for each swept size.

    ``coords`` and ``values`` are finite-valued samples; nothing is yielded
    when they have no span.
    """
    scale = _value_scale(values)
    if scale != 1.0:
        values = values * scale
    n = coords.shape[0]
    lo = coords.min(axis=0)
    span = coords.max(axis=0) - lo
    if not float(span.max()) > 0:
        return
    lattices = _Lattices(np.ascontiguousarray((coords - lo).T), span, origins)
    for size in sweep_sizes(span, n, n_sizes):
        w = lattices.weights(float(size))
        # einsum, not BLAS: a threaded ddot costs more than it saves here.
        mean = float(np.einsum("i,i->", w, values)) / float(w.sum())
        yield float(size), mean / scale, w


def cell_size_sweep(
    coords: np.ndarray, values: np.ndarray, origins: int, n_sizes: int
) -> tuple[FloatArray, FloatArray]:
    """The cell sizes the automatic choice sweeps, and their declustered means.

    Parameters
    ----------
    coords : (n, d) ndarray of float64
    values : (n,) ndarray of float64
        Checked (``as_points``, :func:`check_values`); values not finite
        take no part, as in :func:`declustering_weights`.
    origins, n_sizes : int
        As in :func:`declustering_weights`, checked.

    Returns
    -------
    sizes, means : (n_sizes,) ndarray of float64
        The sizes ``declustering_weights`` tries, smallest first, and the
        weighted mean of the finite values at each, as it computes them;
        both empty when fewer than two values are finite or their samples
        are all in one place (there is no sweep).
    """
    finite = np.isfinite(values)
    sizes, means = [], []
    if np.count_nonzero(finite) >= 2:
        for size, mean, _ in _sweep(coords[finite], values[finite], origins, n_sizes):
            sizes.append(size)
            means.append(mean)
    return np.array(sizes, dtype=FLOAT), np.array(means, dtype=FLOAT)


def _choose_cell(coords, values, origins, n_sizes):
    """The chosen size over finite-valued samples, and its raw weights.

    Returns ``(0.0, None)`` when the samples have no span.
    """
    choice, best = None, None
    for size, mean, w in _sweep(coords, values, origins, n_sizes):
        if choice is None:
            scale = _value_scale(values)
            naive = float((values * scale).mean()) / scale
            choice = _Choice(size, naive, np.abs(values).max())
        if choice.offer(size, mean):
            best = w
    if choice is None:
        return 0.0, None
    return choice.cell, best


def declustering_weights(
    coordinates: ArrayLike,
    values: ArrayLike | None = None,
    cell: float | None = None,
    origins: int = 4,
    n_sizes: int = 24,
) -> tuple[FloatArray, float]:
    """Cell-declustering weights, one per location.

    Samples are rarely laid down evenly: drilling follows the ore, so the
    interesting ground is crowded and the rest is sparse.  Cell declustering
    lays a lattice over the data and splits one vote among the samples
    sharing a cell, so a crowded cell speaks once rather than twenty times.

    Parameters
    ----------
    coordinates : (n, d) array_like or dask.array.Array
        Sample locations, ``d`` of 1, 2 or 3.  A dask array (chunked along
        the samples) gives the weights back as a lazy dask array: the
        per-cell counts are a reduction over the blocks, the weights a
        second block-wise pass (needs the ``dask`` extra).
    values : (n,) array_like, optional
        Sample values, needed only to choose ``cell`` automatically.  NaN (and
        infinite) values are ignored for that choice.
    cell : float, optional
        Cell side, positive.  Chosen automatically when absent, which needs
        ``values``.  When given, ``values`` plays no part (it is still
        checked: one real number per location, NaN allowed).
    origins : int
        How many shifted lattices to average the weights over (1 to
        ``MAX_ORIGINS``, 1000: each is another pass over the samples).
        Where the lattice starts is arbitrary and on a small sample it moves
        the answer.
    n_sizes : int
        Cell sides tried when choosing one (1 to ``MAX_SIZES``, 1000).

    Returns
    -------
    weights : (n,) ndarray of float64
        Summing to ``n``, so that evenly spread samples come back at one
        apiece.
    cell : float
        The size used, whether given or chosen; 0.0 when none was given and
        there was nothing to choose from (see Notes).

    Raises
    ------
    ValueError
        If neither ``cell`` nor ``values`` is given, an argument has the
        wrong shape or value, or the coordinates span more than float64
        holds (1e308 apart).  Every other finite coordinate is supported:
        spread near 1e308, the cells are found on an eighth of the
        coordinates and the cell (the same cells, exactly).

    See Also
    --------
    concave_hull : The region the samples cover, at a length scale.

    Notes
    -----
    On lattice ``k = 0 .. origins - 1`` the cell of a sample at ``x`` is
    ``floor((x - x_min + cell * k / origins) / cell)``, with ``x_min`` the
    coordinates' minimum corner, so moving every sample by the same amount
    (to mine-grid coordinates, say) changes nothing.  A sample's weight on a
    lattice is one over the count in its cell; the weights are averaged over
    the lattices and scaled to sum to ``n``.  (GSLIB's declus instead scales
    each lattice's weights to sum to one before averaging, and starts its
    lattices 0.01 units below the minimum.)

    The automatic choice follows declus: sweep the cell sizes
    ``geomspace(max(L / n**(1/d), L / 1000), L, n_sizes)``, ``L`` the
    largest axis span, and keep the one whose declustered mean departs
    furthest, in absolute value, from the naive mean.  A later size must beat
    the best so far by more than rounding (1e-12 of the largest value), so
    ties go to the first.  Samples whose value is not finite take no part in
    the choice: the cell is the one the finite-valued samples alone would
    choose (their corner, span, count, lattices and means).  The returned
    weights are then laid over every location, NaN-valued or not, on
    lattices anchored at the corner of all of them.

    With fewer than two locations, zero span, or (when choosing) fewer than
    two finite values or finite-valued samples all in one place, every
    weight is one and the cell is the one given, or 0.0.

    References
    ----------
    Deutsch, C. V., & Journel, A. G. (1998). GSLIB: Geostatistical Software
    Library and User's Guide (2nd ed.). Oxford University Press.

    Examples
    --------
    Four samples crowded into one cell and two alone: the crowd shares a vote.

    >>> import numpy as np
    >>> xy = [[0.1, 0.1], [0.2, 0.1], [0.1, 0.2], [0.2, 0.2],
    ...       [3.5, 0.5], [0.5, 3.5]]
    >>> w, cell = declustering_weights(xy, cell=1.0, origins=1)
    >>> w.round(3).tolist(), cell
    ([0.5, 0.5, 0.5, 0.5, 2.0, 2.0], 1.0)
    >>> float(w.sum())
    6.0
    """
    lazy = is_dask_array(coordinates)
    if lazy:
        coords = _dask_coordinates(coordinates)
    else:
        coords = as_points(coordinates, "coordinates", dims=(1, 2, 3))
    n = int(coords.shape[0])
    origins = as_int(origins, "origins", minimum=1, maximum=MAX_ORIGINS)
    n_sizes = as_int(n_sizes, "n_sizes", minimum=1, maximum=MAX_SIZES)
    if cell is not None:
        cell = as_float(cell, "cell", positive=True)
    elif values is None:
        raise ValueError(
            "declustering_weights needs a cell, or values to choose one by: "
            "give cell=<side> or values=<one per location>"
        )
    if lazy:
        return _dask_weights(coords, values, cell, origins, n_sizes)
    vals = None if values is None else check_values(values, n)

    ones = np.ones(n, dtype=FLOAT)
    given = 0.0 if cell is None else cell
    if n < 2:
        return ones, given
    lo = coords.min(axis=0)
    with np.errstate(over="ignore"):  # an overflowing spread is refused next
        span = coords.max(axis=0) - lo
    if not np.isfinite(span).all():
        raise ValueError(
            "coordinates span more than float64 holds (the largest spread "
            f"overflows: min {lo.tolist()}, max {coords.max(axis=0).tolist()})"
        )
    length = float(span.max())
    if not length > 0:
        return ones, given
    if cell is not None and length / cell >= 2.0**62:
        raise ValueError(
            f"cell {cell} is too small for coordinates spread over {length}: "
            "more than 2**62 cells along an axis cannot be numbered"
        )

    raw = None
    if cell is None:
        assert vals is not None  # values choose the cell when it is not given
        finite = np.isfinite(vals)
        if np.count_nonzero(finite) < 2:
            return ones, 0.0
        if finite.all():
            cell, raw = _choose_cell(coords, vals, origins, n_sizes)
        else:
            cell, _ = _choose_cell(coords[finite], vals[finite], origins, n_sizes)
        if cell == 0.0:
            return ones, 0.0
    if raw is None:
        shifted = np.ascontiguousarray((coords - lo).T)
        raw = _Lattices(shifted, span, origins).weights(cell)
    raw *= n / raw.sum()
    return raw, float(cell)


# ------------------------------------------------------------ the dask path
def _dask_coordinates(coordinates):
    """Dask coordinates checked at the door, float64, of known length."""
    coords = check_coordinates(coordinates, "coordinates", (1, 2, 3)).astype(FLOAT)
    if np.isnan(coords.shape[0]):
        raise ValueError(
            "coordinates has unknown chunk sizes; call compute_chunk_sizes() first"
        )
    return coords


def _dask_values(da, values, coords):
    n = int(coords.shape[0])
    if is_dask_array(values):
        vals = values
    else:
        vals = da.from_array(check_values(values, n), chunks=(coords.chunks[0],))
    if vals.ndim != 1 or vals.shape[0] != n:
        raise ValueError(
            f"values must be a ({n},) array, one per location, got shape {vals.shape}"
        )
    if vals.dtype.kind not in "biuf":
        raise TypeError(f"values must hold real numbers, got dtype {vals.dtype}")
    return vals.astype(FLOAT).rechunk((coords.chunks[0],))


def _dask_weights(coords, values, cell, origins, n_sizes):
    """The weights of checked dask coordinates: ``(lazy (n,) array, cell)``.

    One pass for the corner and span (and the finite-valued samples' own,
    their count, sum and largest magnitude), so the lattices are keyed
    globally; then the sweep, all sizes in one compute; then, lazily, the
    weights.
    """
    dask, da = dask_modules("declustering_weights on a dask array")
    n = int(coords.shape[0])
    vals = None if cell is not None else _dask_values(da, values, coords)
    ones = da.ones(n, chunks=coords.chunks[0], dtype=FLOAT)
    given = 0.0 if cell is None else cell
    if n < 2:
        return ones, given
    if vals is None:
        lo, hi = dask.compute(coords.min(axis=0), coords.max(axis=0))
    else:
        finite = da.isfinite(vals)
        nan_rows = ~finite[:, None]
        lo, hi, n_finite, lo_f, hi_f, sums, vmax = dask.compute(
            coords.min(axis=0),
            coords.max(axis=0),
            finite.sum(),
            da.where(nan_rows, np.inf, coords).min(axis=0),
            da.where(nan_rows, -np.inf, coords).max(axis=0),
            _block_sums(da.where(finite, vals, 0.0)),
            abs(da.where(finite, vals, 0.0)).max(),
        )
        scale = _value_scale(np.array([vmax]), n)
        if scale != 1.0:  # values near 1e308: their sums again, scaled
            vals = vals * scale
            (sums,) = dask.compute(_block_sums(da.where(finite, vals, 0.0)))
        with np.errstate(over="ignore"):
            vsum = float(np.sum(sums))  # of the scaled values
    span = hi - lo
    if not float(span.max()) > 0:
        return ones, given
    if cell is None:
        n_finite = int(n_finite)
        if n_finite < 2:
            return ones, 0.0
        stats = (lo_f, hi_f - lo_f, n_finite, vsum / n_finite / scale, vmax)
        cell = _dask_choose_cell(
            dask, coords, vals, finite, stats, origins, n_sizes, scale
        )
        if cell == 0.0:
            return ones, 0.0
    plan = _plan(lo, span, cell, origins, n)
    tables = _count_tables(dask, coords, None, plan, n)
    weights = da.map_blocks(
        _weights_block,
        coords,
        tables,
        drop_axis=1,
        dtype=FLOAT,
        meta=np.empty((0,), dtype=FLOAT),
    )
    return weights, float(cell)


def _dask_choose_cell(dask, coords, vals, finite, stats, origins, n_sizes, scale):
    """The NumPy sweep and choice over the finite-valued samples, as reductions.

    ``stats`` is their ``(corner, span, count, naive mean, largest |value|)``;
    ``vals`` are the values times ``scale`` (:func:`_value_scale`).
    """
    lo, span, n, naive, vmax = stats
    if not float(span.max()) > 0:
        return 0.0
    sizes = sweep_sizes(span, n, n_sizes)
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
    choice = _Choice(sizes[0], naive, vmax)
    for size, (wv, w) in zip(sizes, sums):
        choice.offer(size, wv / w / scale)
    return choice.cell


def _plan(lo, span, cell, origins, n):
    """``(lo, cell, origins, strides, total, dense)``: one lattice's keying."""
    total, strides = _layout(span, cell)
    if not total < _PACKABLE:
        raise ValueError(
            f"cell {cell!r} is too fine for the coordinates' span "
            f"{span.tolist()}: the lattice has {total:.3g} cells, more than a "
            "dask declustering can key (2**62); give a larger cell"
        )
    dense = total <= min(
        _DASK_DENSE_CELLS, max(_DENSE_CELLS_PER_SAMPLE * n, _DENSE_CELLS_FLOOR)
    )
    return (lo, float(cell), origins, strides, int(total), dense)


def _block_keys(block, plan):
    """The packed keys of a ``(m, d)`` block on each lattice in turn."""
    lo, cell, origins, strides, total, dense = plan
    shifted = (np.asarray(block, dtype=FLOAT) - lo).T
    for idx in _indices(shifted, cell, origins, np.empty(shifted.shape)):
        yield _pack(idx, strides)


def _block_counts(block, mask, plan):
    """Per-lattice counts of one block: dense bincounts or (keys, counts)."""
    total, dense = plan[4], plan[5]
    if mask is not None:
        block = block[mask]
    out = []
    for key in _block_keys(block, plan):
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
    """The per-cell counts of every lattice of one cell size, and the scale.

    The final scale to sum ``n`` divides by the occupied cells (what the raw
    weights sum to, exactly) rather than by their float sum, so it needs no
    third pass and may differ from the NumPy weights in the last bit.
    """

    def __init__(self, plan, tables, n):
        self.plan = plan
        self.tables = tables
        origins, dense = plan[2], plan[5]
        occupied = sum(int(np.count_nonzero(t)) if dense else len(t[0]) for t in tables)
        # the raw weights sum to the occupied cells over the lattices
        self.scale = n / (occupied / origins) if occupied else 1.0

    def raw(self, block, mask=None):
        """Mean over the lattices of 1 / count, per row, as the NumPy path."""
        origins, dense = self.plan[2], self.plan[5]
        if mask is not None:
            block = block[mask]
        acc = np.zeros(len(block), dtype=FLOAT)
        for table, key in zip(self.tables, _block_keys(block, self.plan)):
            if dense:
                count = table[key]
            else:
                count = table[1][np.searchsorted(table[0], key)]
            acc += 1.0 / count
        acc /= origins
        return acc


def _weights_block(block, tables):
    return tables.raw(block) * tables.scale


def _block_sums(x):
    """The (nblocks,) sums of a 1-D dask array's blocks (summed by the caller:
    a sum overflowing float64 comes back inf, without NumPy's warning)."""
    return x.map_blocks(_quiet_sum, chunks=((1,) * x.numblocks[0],), dtype=FLOAT)


def _quiet_sum(block):
    with np.errstate(over="ignore", invalid="ignore"):
        return np.array([np.sum(block)], dtype=FLOAT)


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
