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
"""

from __future__ import annotations

import numpy as np

from geoml_math._numeric import FLOAT, INDEX
from geoml_math._validation import as_float, as_int, as_points

__all__ = ["declustering_weights"]

# Keys are counted with ``bincount`` while the lattice has at most this many
# cells per sample (plus a floor for tiny samples); a finer given cell falls
# back to sorting the keys.
_DENSE_CELLS_PER_SAMPLE = 8
_DENSE_CELLS_FLOOR = 1 << 16
# Departures within this fraction of the values' magnitude are ties.
_TIE = 1e-12


def _check_values(values, n: int) -> np.ndarray:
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
        d, n = self.shifted.shape
        # Cells per axis: indices run from 0 to floor(span / cell + 1).
        extent = np.floor(self.span / cell + 1.0).astype(INDEX) + 1
        total = float(np.prod(extent.astype(FLOAT)))
        dense = total <= max(_DENSE_CELLS_PER_SAMPLE * n, _DENSE_CELLS_FLOOR)
        packable = total < 2.0**62
        strides = np.ones(d, dtype=INDEX)
        if packable:
            strides[1:] = np.cumprod(extent[:-1])
        acc = np.zeros(n, dtype=FLOAT)
        buf = self._buf
        for k in range(self.origins):
            np.add(self.shifted, cell * k / self.origins, out=buf)
            np.divide(buf, cell, out=buf)
            # Everything is >= 0 (the coordinates less their minimum, plus a
            # non-negative shift), so truncation is the floor.
            idx = buf.astype(INDEX)
            if packable:
                key = idx[0]
                for axis in range(1, d):
                    idx[axis] *= strides[axis]
                    key += idx[axis]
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


def _choose_cell(coords, values, origins, n_sizes):
    """The swept size whose declustered mean departs most from the naive one.

    ``coords`` and ``values`` are the finite-valued samples alone.  Returns
    the size and its raw weights, or ``(0.0, None)`` when the samples have
    no span.
    """
    n, d = coords.shape
    lo = coords.min(axis=0)
    span = coords.max(axis=0) - lo
    length = float(span.max())
    if not length > 0:
        return 0.0, None
    shifted = np.ascontiguousarray((coords - lo).T)
    lattices = _Lattices(shifted, span, origins)
    smallest = max(length / n ** (1.0 / d), length * 1e-3)
    sizes = np.geomspace(smallest, length, n_sizes)
    naive = values.mean()
    tie = _TIE * max(float(np.abs(values).max()), np.finfo(FLOAT).tiny)
    best_cell, best_dep, best_w = float(sizes[0]), -np.inf, None
    for size in sizes:
        w = lattices.weights(float(size))
        # einsum, not BLAS: a threaded ddot costs more than it saves here.
        dep = abs(float(np.einsum("i,i->", w, values)) / float(w.sum()) - naive)
        if dep > best_dep + tie:
            best_cell, best_dep, best_w = float(size), dep, w
    return best_cell, best_w


def declustering_weights(coordinates, values=None, cell=None, origins=4, n_sizes=24):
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
        ``values``.  When given, ``values`` is ignored.
    origins : int
        How many shifted lattices to average the weights over (at least 1).
        Where the lattice starts is arbitrary and on a small sample it moves
        the answer.
    n_sizes : int
        Cell sides tried when choosing one (at least 1).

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
        If neither ``cell`` nor ``values`` is given, or an argument has the
        wrong shape or value.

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
    from geoml_math._dask import is_dask_array

    if is_dask_array(coordinates):
        from geoml_math import _dask

        return _dask.declustering_weights(coordinates, values, cell, origins, n_sizes)
    coords = as_points(coordinates, "coordinates", dims=(1, 2, 3))
    n, d = coords.shape
    origins = as_int(origins, "origins", minimum=1)
    n_sizes = as_int(n_sizes, "n_sizes", minimum=1)
    if cell is not None:
        cell = as_float(cell, "cell", positive=True)
    elif values is None:
        raise ValueError(
            "declustering_weights needs a cell, or values to choose one by: "
            "give cell=<side> or values=<one per location>"
        )
    vals = None if cell is not None else _check_values(values, n)

    ones = np.ones(n, dtype=FLOAT)
    given = 0.0 if cell is None else cell
    if n < 2:
        return ones, given
    lo = coords.min(axis=0)
    span = coords.max(axis=0) - lo
    length = float(span.max())
    if not length > 0:
        return ones, given

    raw = None
    if cell is None:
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
