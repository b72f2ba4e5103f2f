"""Sub-block lattices and dyadic (octree) tilings.

Sub-blocks: a block split ``(nx, ny, nz)`` ways, indexed with axis 0 varying
fastest.  Dyadic tilings: integer cubes whose size is a power of two and whose
origin is a multiple of that size on every axis, so that two cells are either
disjoint or nested.  Everything here is sort- and key-based: memory follows
the number of cells or blocks, never the volume of the box they sit in.
"""

from __future__ import annotations

import numbers

import numpy as np

from geoml_math._numeric import FLOAT, INDEX
from geoml_math._typing import ArrayLike, BoolArray, FloatArray, IntArray
from geoml_math._validation import as_bool_mask, as_int
from geoml_math.geometry._cell_keys import (
    INT64_MAX,
    by_size,
    is_member,
    level_keys,
    shifted,
)

__all__ = [
    "sub_block_index",
    "unit_sub_grid",
    "trilinear_weights",
    "dyadic_overlaps",
    "dyadic_complement",
    "grow",
]

#: Corners of the unit cube in VTK hexahedron order.
_HEX_CORNERS = np.array(
    [
        [0, 0, 0],
        [1, 0, 0],
        [1, 1, 0],
        [0, 1, 0],
        [0, 0, 1],
        [1, 0, 1],
        [1, 1, 1],
        [0, 1, 1],
    ],
    dtype=INDEX,
)
#: The eight children of a cube, in sub_block_index((2, 2, 2)) order.
_CHILDREN = np.array(
    [[i, j, k] for k in (0, 1) for j in (0, 1) for i in (0, 1)], dtype=INDEX
)


# --------------------------------------------------------------------------
# sub-blocks
# --------------------------------------------------------------------------


def _discretization(discretization) -> tuple[int, int, int]:
    """(nx, ny, nz) positive ints; a scalar means the same on all three axes."""
    if isinstance(discretization, numbers.Integral) and not isinstance(
        discretization, bool
    ):
        n = as_int(discretization, "discretization", minimum=1)
        return n, n, n
    if isinstance(discretization, np.ndarray) and discretization.ndim == 0:
        return _discretization(discretization.item())
    if isinstance(discretization, (str, bytes)) or discretization is None:
        raise TypeError(
            "discretization must be an int or a sequence of three ints, got "
            f"{type(discretization).__name__}"
        )
    try:
        items = list(discretization)
    except TypeError:
        raise TypeError(
            "discretization must be an int or a sequence of three ints, got "
            f"{discretization!r}"
        ) from None
    if len(items) != 3:
        raise ValueError(
            f"discretization must hold three counts (nx, ny, nz), got {len(items)}"
        )
    out = []
    for axis, value in enumerate(items):
        if isinstance(value, np.generic):
            value = value.item()
        out.append(as_int(value, f"discretization[{axis}]", minimum=1))
    return out[0], out[1], out[2]


def sub_block_index(discretization: int | ArrayLike) -> IntArray:
    """Which sub-block sits where, as integer counts along each axis.

    Parameters
    ----------
    discretization : int or (3,) sequence of int
        Sub-blocks per axis ``(nx, ny, nz)``, each at least 1; a single int
        means the same count on all three axes.

    Returns
    -------
    index : (nx * ny * nz, 3) ndarray of int64
        Row ``i + nx * (j + ny * k)`` is ``(i, j, k)``: axis 0 varies fastest.

    See Also
    --------
    unit_sub_grid : The same layout as offsets from the block centre.

    Examples
    --------
    >>> sub_block_index((2, 2, 1))
    array([[0, 0, 0],
           [1, 0, 0],
           [0, 1, 0],
           [1, 1, 0]])
    """
    n = _discretization(discretization)
    return np.indices(n, dtype=INDEX).reshape(3, -1, order="F").T.copy()


def unit_sub_grid(discretization: int | ArrayLike) -> FloatArray:
    """Sub-block offsets from a block's centre, as fractions of its size.

    Parameters
    ----------
    discretization : int or (3,) sequence of int
        As in :func:`sub_block_index`.

    Returns
    -------
    offsets : (nx * ny * nz, 3) ndarray of float64
        ``(index - (n - 1) / 2) / n`` per axis, rows as in
        :func:`sub_block_index`.  They average to zero, and the sub-blocks
        of size ``1 / n`` centred on them tile the block
        ``[-1/2, 1/2]^3`` exactly.

    Examples
    --------
    >>> unit_sub_grid((2, 1, 1))
    array([[-0.25,  0.  ,  0.  ],
           [ 0.25,  0.  ,  0.  ]])
    """
    n = np.asarray(_discretization(discretization), dtype=FLOAT)
    return (sub_block_index(discretization) - (n - 1.0) / 2.0) / n


def trilinear_weights(discretization: int | ArrayLike) -> FloatArray:
    """What each of a block's eight corners is worth at each sub-block centre.

    Parameters
    ----------
    discretization : int or (3,) sequence of int
        As in :func:`sub_block_index`.

    Returns
    -------
    weights : (nx * ny * nz, 8) ndarray of float64
        Trilinear weights at the sub-block centres (``unit_sub_grid + 0.5``,
        in [0, 1]); columns are the corners in VTK hexahedron order
        (0,0,0), (1,0,0), (1,1,0), (0,1,0), (0,0,1), (1,0,1), (1,1,1),
        (0,1,1).  Each row sums to 1 and each column averages to 1/8.

    Examples
    --------
    One sub-block sits at the centre, where every corner counts an eighth:

    >>> trilinear_weights(1)
    array([[0.125, 0.125, 0.125, 0.125, 0.125, 0.125, 0.125, 0.125]])
    >>> trilinear_weights((2, 1, 1))
    array([[0.1875, 0.0625, 0.0625, 0.1875, 0.1875, 0.0625, 0.0625, 0.1875],
           [0.0625, 0.1875, 0.1875, 0.0625, 0.0625, 0.1875, 0.1875, 0.0625]])
    """
    u = unit_sub_grid(discretization) + 0.5  # (m, 3) in [0, 1]
    # factor per (sub-block, corner, axis): u where the corner is 1, else 1 - u
    factors = np.where(
        _HEX_CORNERS[None, :, :] == 1, u[:, None, :], 1.0 - u[:, None, :]
    )
    return factors.prod(axis=2)


# --------------------------------------------------------------------------
# dyadic tilings
# --------------------------------------------------------------------------


def _as_int_array(x, name: str) -> np.ndarray:
    if isinstance(x, (str, bytes)) or x is None:
        raise TypeError(f"{name} must be an integer array, got {type(x).__name__}")
    try:
        arr = np.asarray(x)
    except (ValueError, TypeError) as exc:
        raise ValueError(f"{name} could not be read as an array: {exc}") from None
    if arr.size == 0 and arr.dtype == FLOAT:
        arr = arr.astype(INDEX)  # np.asarray([]) is float64
    if arr.dtype == bool or not np.issubdtype(arr.dtype, np.integer):
        raise TypeError(f"{name} must hold integers, got dtype {arr.dtype}")
    if arr.dtype == np.uint64 and arr.size and int(arr.max()) > INT64_MAX:
        raise ValueError(f"{name} holds values beyond int64")
    return arr.astype(INDEX, copy=False)


def _is_power_of_two(x: np.ndarray) -> np.ndarray:
    return (x > 0) & ((x & (x - 1)) == 0)


def _as_cells(origin, size) -> tuple[np.ndarray, np.ndarray]:
    """Check a dyadic cell list: (n, 3) int64 origins, (n,) int64 sizes."""
    org = _as_int_array(origin, "origin")
    if org.size == 0 and org.ndim == 1:
        org = org.reshape(0, 3)
    if org.ndim != 2 or org.shape[1] != 3:
        raise ValueError(f"origin must be an (n, 3) array, got shape {org.shape}")
    siz = _as_int_array(size, "size")
    if siz.ndim != 1 or siz.shape[0] != org.shape[0]:
        raise ValueError(
            f"size must be an ({org.shape[0]},) array matching origin, got shape "
            f"{siz.shape}"
        )
    bad = ~_is_power_of_two(siz)
    if bad.any():
        row = int(np.flatnonzero(bad)[0])
        raise ValueError(
            f"size must hold powers of two, but row {row} is {int(siz[row])}"
        )
    if org.shape[0]:
        # sizes are powers of two: a multiple has no bits below the size's
        bad = ((org & (siz[:, None] - 1)) != 0).any(axis=1)
        if bad.any():
            row = int(np.flatnonzero(bad)[0])
            raise ValueError(
                f"origin must be a multiple of its cell's size, but row {row} is "
                f"{org[row].tolist()} with size {int(siz[row])}"
            )
    return org, siz


def _run(ss: np.ndarray, s) -> tuple[int, int]:
    """Where the cells of size ``s`` sit among sizes sorted ascending."""
    return (
        int(np.searchsorted(ss, s, side="left")),
        int(np.searchsorted(ss, s, side="right")),
    )


def _check_box(shape, coarsest, org, siz) -> tuple[np.ndarray, int]:
    """dyadic_complement's box and coarsest size, checked against its cells."""
    if isinstance(coarsest, np.integer):
        coarsest = coarsest.item()
    top = as_int(coarsest, "coarsest", minimum=1)
    if top & (top - 1):
        raise ValueError(f"coarsest must be a power of two, got {top}")
    box = _as_int_array(shape, "shape")
    if box.shape != (3,):
        raise ValueError(f"shape must be a (3,) array, got shape {box.shape}")
    if (box <= 0).any() or (box % top != 0).any():
        raise ValueError(
            f"shape must be a positive multiple of coarsest ({top}) on every axis, "
            f"got {box.tolist()}"
        )
    if org.shape[0]:
        # org > box - size, not org + size > box: the sum of an origin and a
        # size near 2**62 each wraps round int64.
        outside = (org < 0).any(axis=1) | (org > box - siz[:, None]).any(axis=1)
        if outside.any():
            row = int(np.flatnonzero(outside)[0])
            raise ValueError(
                f"every cell must lie inside the box [0, {box.tolist()}), but row "
                f"{row} has origin {org[row].tolist()} and size {int(siz[row])}"
            )
    n_top = box // top
    if int(n_top[0]) * int(n_top[1]) * int(n_top[2]) > 10**9:
        raise ValueError(
            f"the grid of coarsest cubes would hold {n_top.tolist()} cubes: "
            "raise coarsest"
        )
    return box, top


def _holding(cols, ss, lo, hi, k_top: int) -> dict[int, tuple[np.ndarray, ...]]:
    """Level ``k`` -> the distinct level-``k`` cubes holding a smaller cell.

    Bottom up: each level's set from the one beneath and the cells of size
    ``2**(k - 1)``.  The sets shrink as they climb, so levels above the data
    cost next to nothing.
    """
    held = {}
    if ss.size:
        below = None
        for k in range(int(ss[0]).bit_length(), k_top + 1):
            a, b = _run(ss, 1 << (k - 1))
            parts = [shifted(cols, k, a, b)]
            if below is not None:
                parts.append(tuple(c >> 1 for c in below))
            merged = tuple(np.concatenate([p[i] for p in parts]) for i in range(3))
            (keys,) = level_keys([merged], lo, hi, k)
            first = np.unique(keys, return_index=True)[1]
            below = held[k] = tuple(c[first] for c in merged)
    return held


def dyadic_overlaps(origin: ArrayLike, size: ArrayLike) -> IntArray:
    """The cells of a dyadic tiling that sit inside a larger one.

    Parameters
    ----------
    origin : (n, 3) array_like of int
        Cell origins, each a multiple of its cell's size on every axis.
    size : (n,) array_like of int
        Cell sizes, powers of two.

    Returns
    -------
    offending : (k,) ndarray of int64
        Ascending indices of the cells contained in some strictly larger
        present cell; empty when the tiling is sound.

    Raises
    ------
    ValueError
        If a size is not a positive power of two or an origin is not a
        multiple of its size (the message names the first bad row).
    TypeError
        If origin or size do not hold integers.

    See Also
    --------
    dyadic_complement : The cells missing from a tiling.

    Notes
    -----
    Aligned cells are disjoint or nested, so cell ``i`` overlaps iff for
    some present size ``s > size[i]`` its ancestor ``origin[i] // s * s`` is
    the origin of a present cell of size ``s``.  Each present size costs one
    packed-key lookup (sort and binary search) over the smaller cells:
    ``O(n log n)`` per distinct size, whatever the box.  A cell listed twice
    at the same size is not reported: neither copy is larger than the other.

    Examples
    --------
    A cube of size 2 at the origin and a unit cell inside it:

    >>> dyadic_overlaps([[0, 0, 0], [1, 1, 0], [2, 0, 0]], [2, 1, 2])
    array([1])
    """
    org, siz = _as_cells(origin, size)
    offending = np.zeros(org.shape[0], dtype=bool)
    if org.shape[0] == 0:
        return np.flatnonzero(offending).astype(INDEX)
    order, cols, ss = by_size(org, siz)
    lo = np.array([c.min() for c in cols])
    hi = np.array([(c + ss - 1).max() for c in cols])
    for s in np.unique(ss)[1:]:
        k = int(s).bit_length() - 1
        n_small, stop = _run(ss, s)
        ka, kp = level_keys(
            [shifted(cols, k, 0, n_small), shifted(cols, k, n_small, stop)], lo, hi, k
        )
        offending[order[:n_small][is_member(ka, kp)]] = True
    return np.flatnonzero(offending).astype(INDEX)


def dyadic_complement(
    origin: ArrayLike, size: ArrayLike, shape: ArrayLike, coarsest: int
) -> tuple[IntArray, IntArray]:
    """The gaps of a dyadic tiling, as the largest aligned cells that fit.

    Parameters
    ----------
    origin : (n, 3) array_like of int
        The present cells, as in :func:`dyadic_overlaps`, all inside the box
        and already checked not to overlap (a nested pair is read as
        coverage).
    size : (n,) array_like of int
        Their sizes, powers of two.
    shape : (3,) array_like of int
        The box to fill, ``[0, shape)``, in cells; each axis a positive
        multiple of ``coarsest``.
    coarsest : int
        The largest gap size to emit, a power of two; the walk starts on the
        grid of cubes this size.

    Returns
    -------
    gap_origin : (m, 3) ndarray of int64
        Origins of the cells that complete the tiling; (0, 3) when it already
        is one.  Order is not part of the contract.
    gap_size : (m,) ndarray of int64
        Their sizes, powers of two no larger than ``coarsest``.

    Raises
    ------
    ValueError
        For cells as in :func:`dyadic_overlaps`, a cell reaching outside the
        box, a shape that is not a positive multiple of ``coarsest``, a
        ``coarsest`` that is not a positive power of two, or a grid of more
        than 1e9 coarsest cubes (raise ``coarsest``).

    See Also
    --------
    dyadic_overlaps : Checks the present cells do not overlap.

    Notes
    -----
    The walk goes top down, one level at a time.  A candidate cube that is a
    present cell, or sits inside one, is covered; one holding a present
    descendant splits into its eight children; one holding nothing is
    emitted as a gap.  Only the children of split cubes are candidates at the
    next level.  Which cubes hold a descendant is worked out first, bottom
    up: the distinct ancestors at each level of the cells below it, each
    level's set built from the one beneath and shrinking as it climbs.  The
    work is a sort per level of sets no larger than the ``n`` present cells
    (far smaller above the finest levels), plus the coarsest grid itself; it
    never follows the box's volume, and levels above the data are nearly
    free.  Memory holds those ancestor sets, at most ``n`` rows per level.
    A gap is never one of eight siblings that could have been their parent,
    because a parent is only split when it holds a present cell.

    Examples
    --------
    One unit cell in the corner of a 2 x 2 x 2 box leaves seven unit gaps;
    the same cell in a 4 x 2 x 2 box also leaves the other half whole:

    >>> o, s = dyadic_complement([[0, 0, 0]], [1], (2, 2, 2), 2)
    >>> len(s), int(s.sum())
    (7, 7)
    >>> o, s = dyadic_complement([[0, 0, 0]], [1], (4, 2, 2), 2)
    >>> sorted(s.tolist())
    [1, 1, 1, 1, 1, 1, 1, 2]
    """
    org, siz = _as_cells(origin, size)
    box, top = _check_box(shape, coarsest, org, siz)
    _, cols, ss = by_size(org, siz)
    lo = np.zeros(3, dtype=INDEX)
    hi = box - 1
    k_top = top.bit_length() - 1
    # candidates as level coordinates: the cube's origin is (x, y, z) << k
    cand = tuple(np.ascontiguousarray(c) for c in sub_block_index(tuple(box // top)).T)

    # At the top, a candidate may be a present cell or sit inside a larger one.
    for t in np.unique(ss[ss >= top]):
        kt = int(t).bit_length() - 1
        a, b = _run(ss, t)
        kc, kp = level_keys(
            [shifted(cand, kt - k_top), shifted(cols, kt, a, b)], lo, hi, kt
        )
        keep = ~is_member(kc, kp)
        cand = tuple(c[keep] for c in cand)

    held = _holding(cols, ss, lo, hi, k_top)
    gap_cols: list[tuple[np.ndarray, ...]] = []
    gap_k: list[np.ndarray] = []
    k = k_top
    while cand[0].size:
        if k < k_top:
            # Below the top a split cube was not covered, so a child can only
            # be covered by being a present cell itself.
            a, b = _run(ss, 1 << k)
            if b > a:
                kc, kp = level_keys([cand, shifted(cols, k, a, b)], lo, hi, k)
                keep = ~is_member(kc, kp)
                cand = tuple(c[keep] for c in cand)
        if k not in held:  # no present cell is smaller than this level
            gap_cols.append(tuple(c << k for c in cand))
            gap_k.append(np.full(cand[0].size, k, dtype=INDEX))
            break
        kc, ka = level_keys([cand, held.pop(k)], lo, hi, k)
        split = is_member(kc, ka)
        gap_cols.append(tuple(c[~split] << k for c in cand))
        gap_k.append(np.full(int((~split).sum()), k, dtype=INDEX))
        cand = tuple(
            ((c[split] << 1)[:, None] + _CHILDREN[None, :, axis]).ravel()
            for axis, c in enumerate(cand)
        )
        k -= 1

    if not gap_cols:
        return np.zeros((0, 3), dtype=INDEX), np.zeros(0, dtype=INDEX)
    gap_origin = np.stack(
        [np.concatenate([g[axis] for g in gap_cols]) for axis in range(3)], axis=1
    ).astype(INDEX, copy=False)
    gap_size = np.left_shift(1, np.concatenate(gap_k)).astype(INDEX, copy=False)
    return gap_origin, gap_size


# --------------------------------------------------------------------------
# growing a mask through shared corners
# --------------------------------------------------------------------------


def grow(corners: ArrayLike, marked: ArrayLike, rings: int) -> BoolArray:
    """Add rings of neighbouring blocks, through the corners blocks share.

    Parameters
    ----------
    corners : (n, k) array_like of int
        Corner (node) ids of each block; blocks sharing an id are
        neighbours.  Ids are labels only: any integers, however large or
        sparse (no value is reserved for padding).
    marked : (n,) array_like of bool
        The blocks to grow from.
    rings : int
        Rings to add, at least 0.

    Returns
    -------
    mask : (n,) ndarray of bool
        ``marked`` plus every block within ``rings`` corner-sharing steps of
        a marked block.  With ``rings=0`` it is a new array equal to
        ``marked`` (never the input itself).

    Raises
    ------
    TypeError
        If corners does not hold integers or marked is not boolean.
    ValueError
        On a shape mismatch or a negative ``rings``.

    Notes
    -----
    The ids are replaced once by their rank among the distinct ids (one
    sort; skipped when the ids already span fewer than ``4 n k`` values),
    so each ring is a scatter and a gather over the ``n k`` corner slots:
    memory follows the blocks given, never the range of the ids or the
    volume of the lattice they come from.

    Examples
    --------
    Four blocks in a row, neighbours through shared node ids:

    >>> corners = [[0, 1], [1, 2], [2, 3], [3, 4]]
    >>> grow(corners, [True, False, False, False], 1)
    array([ True,  True, False, False])
    >>> grow(corners, [True, False, False, False], 2)
    array([ True,  True,  True, False])
    """
    ids = _as_int_array(corners, "corners")
    if ids.ndim != 2:
        raise ValueError(f"corners must be an (n, k) array, got shape {ids.shape}")
    mask = as_bool_mask(np.asarray(marked), "marked", size=ids.shape[0])
    if isinstance(rings, np.integer):
        rings = rings.item()
    rings = as_int(rings, "rings", minimum=0)
    out = mask.copy()
    if rings == 0 or ids.size == 0 or not out.any():
        return out
    lo, hi = int(ids.min()), int(ids.max())
    if hi - lo < 4 * ids.size:
        # compact ids (a lattice's own node numbers): offsets are slots, and
        # the table below is no longer than a few times the corner array
        slot = ids - lo
        n_ids = hi - lo + 1
    else:
        _, slot = np.unique(ids, return_inverse=True)
        slot = slot.reshape(ids.shape)
        n_ids = int(slot.max()) + 1
    # rows contiguous whatever the input's order (a Fortran-ordered corner
    # array too), so each row's k bools can be read as one word below
    slot = np.ascontiguousarray(slot)
    # a row of k bools is k contiguous bytes: for k = 1, 2, 4 or 8 "any" is
    # one unsigned integer per row being non-zero
    word = {1: np.uint8, 2: np.uint16, 4: np.uint32, 8: np.uint64}.get(ids.shape[1])
    hot = np.zeros(n_ids, dtype=bool)
    frontier = out
    for _ in range(rings):
        hot[slot[frontier]] = True
        touched = hot[slot]
        if word is not None:
            new = touched.view(word).reshape(-1) != 0
        else:
            new = touched.any(axis=1)
        frontier = new & ~out
        if not frontier.any():
            break
        out = new
    return out
