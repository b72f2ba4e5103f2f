"""The field of a partition-of-unity Hermite fit: patches blended, value and gradient.

What :func:`geoml_math.rbf._partition.fit_partition` returns. Queries are
taken in Morton order, in blocks of ``2**16``; a block's points are
counting-sorted into cells of about 16, so a patch finds the points inside
its support as runs of cells (no tree, no Python lists), and answers them at
once, value and gradient together, with its
:class:`~geoml_math.rbf._np_field.CubicField`. A block asks only the patches
whose supports reach its bounding box.

Where the time goes (CPU, one thread, torus fits with normals, 1e6 random
points in the box unless said): with a 1e4-point fit (400 patches of 25-242
points, 3.9 per point) the value takes 2.0 s, the patch kernels 49%, the
candidate search 15%, the Morton sort 15%, the cells 6%, weights and sums
9%; value and gradient 3.1 s, the kernels 54% and the sums 17% (the
gradient's eight per point against two). The 128^3 grid with a 1e5-point
fit (4,411 patches, 7.2 per node, of median 25 points): 5.5 s, the kernels
49%, the candidate search 25%, sums 9%, Morton 7%, weights 5%. With a
1e6-point fit (47,405 patches) the blocks meet 48,013 patch fragments of
median 4 points, and Python's cost per fragment rules: 10 s, the candidate
search about half, the kernels a quarter.
"""

from __future__ import annotations

import numpy as np

from geoml_math._cores import usable_cores
from geoml_math.rbf._dense import one_blas_thread
from geoml_math.rbf._np_field import CubicField

__all__ = [
    "PartitionFit",
    "box_counts",
    "coarse_field",
    "morton_order",
    "patch_field",
    "wendland_weight",
]

# Queries per block (a KD-tree each), and bytes of one patch's (rows x
# centres) slab.
_BLOCK_ROWS = 2**16
_SLAB_BYTES = 32 * 2**20
# From this many queries BLAS is held to one thread (threadpoolctl, 0.2 ms).
_ONE_THREAD_ROWS = 4096


def _spread_bits(bits, d):
    """Table of ``i`` -> ``i``'s bits spaced ``d`` apart (bit b to bit b d)."""
    i = np.arange(2**bits, dtype=np.int64)
    out = np.zeros_like(i)
    for bit in range(bits):
        out |= ((i >> bit) & 1) << (bit * d)
    return out


def morton_order(x, bits=10):
    """The rows of x in Morton (Z-curve) order over their bounding box, (q,).

    The key interleaves the cells' bits through a table of each axis's bits
    spread ``d`` apart: one gather per axis rather than ``bits * d`` passes.
    """
    lo = x.min(axis=0)
    span = float((x.max(axis=0) - lo).max()) or 1.0
    with np.errstate(invalid="ignore"):  # a NaN row's cell: any, in range
        cells = ((x - lo) / span * 2**bits).astype(np.int64)
    np.clip(cells, 0, 2**bits - 1, out=cells)
    d = x.shape[1]
    spread = _spread_bits(bits, d)
    key = spread[cells[:, 0]]
    for k in range(1, d):
        key |= spread[cells[:, k]] << k
    return np.argsort(key, kind="stable")


def wendland_weight(u):
    """Wendland's C2 product weight on the unit cube and its gradient.

    Parameters
    ----------
    u : (q, d) ndarray
        Points in a support's frame, inside where every ``|u_k| < 1``.

    Returns
    -------
    w : (q,) ndarray
        ``prod_k (1 - |u_k|)^4 (4 |u_k| + 1)``, zero outside.
    dw : (q, d) ndarray
        Its gradient in ``u``.
    """
    u = np.asarray(u, dtype=np.float64)
    w, dw = wendland_columns(np.minimum(np.abs(u.T), 1.0) * np.sign(u.T))
    return w, dw.T


def wendland_columns(ut, need_gradient=True):
    """:func:`wendland_weight` of points given as columns, ``ut`` (d, q).

    The coordinates must lie in [-1, 1]. Returns ``w`` (q,) and ``dw`` (d, q),
    each axis a contiguous row (the form the partition's blocks use); ``dw``
    is None without ``need_gradient`` (``w`` the same to the last bit).
    """
    t = np.abs(ut)
    one = 1.0 - t
    one3 = one * one
    one3 *= one
    psi = one3 * one
    t *= 4.0
    t += 1.0
    psi *= t
    d = len(ut)
    if not need_gradient:
        w = psi[0].copy()
        for k in range(1, d):
            w *= psi[k]
        return w, None
    dpsi = one3
    dpsi *= ut
    dpsi *= -20.0  # psi'(|u|) sign(u)
    # the product of the other axes' factors, by prefix and suffix products
    before = np.ones_like(psi)
    after = np.ones_like(psi)
    for k in range(1, d):
        np.multiply(before[k - 1], psi[k - 1], out=before[k])
        np.multiply(after[d - k], psi[d - k], out=after[d - 1 - k])
    w = before[-1] * psi[-1]
    dpsi *= before
    dpsi *= after
    return w, dpsi


def patch_field(u, patch, basis, need_gradient=True):
    """One patch's field and gradient at points u of its frame.

    Parameters
    ----------
    u : (q, d) ndarray
    patch : tuple
        ``(centres, alpha, gradient_centres, beta, drift, same)`` as
        :func:`~geoml_math.rbf._partition.fit_partition` stores it.
    basis : str
    need_gradient : bool

    Returns
    -------
    value : (q,) ndarray
    gradient : (q, d) ndarray or None
        In the patch's frame (divide by its support half-width for the
        working frame's).

    Notes
    -----
    The cubic kernel is :class:`~geoml_math.rbf._np_field.CubicField` (built
    here for one call; :class:`PartitionFit` keeps one per patch).
    """
    x, alpha, y, beta, drift, same = patch
    if basis != "cubic":
        return _offsurface_field(u, x, alpha, drift, basis, need_gradient)
    return CubicField(x, alpha, y, beta, drift, same)(u, need_gradient)


def coarse_field(x, patch, basis, need_gradient=True, kernel=None, n_threads=None):
    """A patch tuple's field at many points of its own frame, in slabs.

    ``kernel``: the patch's CubicField when the caller keeps one (cubic
    basis); the cubic field runs in ``n_threads`` threads, the others in
    row slabs of about 32 MB of distances.
    """
    if basis == "cubic":
        kernel = kernel or CubicField(*patch)
        return kernel.in_threads(x, need_gradient, n_threads)
    rows = max(1, _SLAB_BYTES // (8 * 6 * max(len(patch[0]), 1)))
    value = np.empty(len(x))
    grad = np.empty_like(x) if need_gradient else None
    for s in range(0, len(x), rows):
        v, g = patch_field(x[s : s + rows], patch, basis, need_gradient)
        value[s : s + rows] = v
        if need_gradient:
            grad[s : s + rows] = g
    return value, grad


def _offsurface_field(u, x, alpha, drift, basis, need_gradient):
    """Value and gradient of a thin-plate or linear patch (values only)."""
    from scipy.spatial.distance import cdist

    r = cdist(u, x)
    with np.errstate(divide="ignore", invalid="ignore"):
        if basis == "thin_plate":
            logr = np.where(r > 0, np.log(r), 0.0)
            value = (r * r * logr) @ alpha
            k = (2.0 * logr + 1.0) * alpha  # grad r^2 log r = (2 log r + 1)(u - x)
            k[r == 0] = 0.0
        else:
            value = r @ alpha
            k = np.where(r > 0, alpha / r, 0.0)
    value += drift[0] + u @ drift[1:]
    if not need_gradient:
        return value, None
    grad = k.sum(axis=1)[:, None] * u - k @ x + drift[1:]
    return value, grad


def box_counts(start, g, d, first, last):
    """Points in each box of cells ``first..last`` (inclusive), (p,) ints.

    ``start`` is the cells' counting-sort offsets (``g**d + 1``); the counts
    come from their summed-area table, ``2**d`` lookups a box.
    """
    table = np.zeros((g + 1,) * d, dtype=np.int64)
    counts = np.diff(start).reshape((g,) * d)
    table[(slice(1, None),) * d] = counts
    for k in range(d):
        np.cumsum(table, axis=k, out=table)
    total = np.zeros(len(first), dtype=np.int64)
    for corner in range(2**d):
        pick = [(corner >> k) & 1 for k in range(d)]
        at = tuple(np.where(pick[k], last[:, k] + 1, first[:, k]) for k in range(d))
        sign = -1 if (d - sum(pick)) % 2 else 1
        total += sign * table[at]
    return total


class PartitionFit:
    """A fitted partition of unity: leaves, supports and patch weights.

    Attributes: ``leaf_centres`` (p, d), ``leaf_halves`` (p,), ``supports``
    (p,) the supports' half-widths, ``patches`` the p patch tuples (see
    :func:`patch_field`), ``basis``; ``members`` the value and gradient rows
    each patch was fitted to; ``coarse`` the coarse level's patch tuple (in
    the working frame, added to the blend everywhere) or None. All in the
    working frame.
    """

    def __init__(
        self, leaf_centres, leaf_halves, supports, patches, basis, members, coarse=None
    ):
        self.leaf_centres = leaf_centres
        self.coarse = coarse
        self.leaf_halves = leaf_halves
        self.supports = supports
        self.patches = patches
        self.basis = basis
        self.members = members
        self.d = leaf_centres.shape[1]

    @property
    def n_patches(self):
        """How many patches the field blends."""
        return len(self.patches)

    def __repr__(self):
        sizes = [len(p[0]) for p in self.patches]
        return (
            f"PartitionFit(d={self.d}, basis={self.basis!r}, patches={self.n_patches}, "
            f"values per patch {min(sizes)}-{max(sizes)})"
        )

    def evaluate(self, x):
        """The field at working points x, (q,)."""
        return self.evaluate_with_gradient(x, need_gradient=False)[0]

    def gradient(self, x):
        """The field's gradient at working points x, (q, d)."""
        return self.evaluate_with_gradient(x)[1]

    def evaluate_with_gradient(self, x, need_gradient=True, n_threads=None):
        """Value (q,) and gradient (q, d) (None without need_gradient) at x.

        The points are taken in Morton order, in blocks of ``2**16`` rows, so
        that a block is a compact piece of space and few patches touch it;
        blocks run in ``n_threads`` threads (the usable cores by default),
        NumPy, SciPy's distances and BLAS releasing the interpreter's lock.
        """
        x = np.asarray(x, dtype=np.float64).reshape(-1, self.d)
        if self.basis == "cubic":
            self._fields()  # built once, before the threads share them
        if len(x) < _ONE_THREAD_ROWS:
            value, grad = self._evaluate(x, need_gradient, n_threads)
        else:  # the threads here are the parallelism: BLAS's own would compete
            with one_blas_thread():
                value, grad = self._evaluate(x, need_gradient, n_threads)
        if self.coarse is not None:
            self._add_coarse(x, value, grad, n_threads)
        return value, grad

    def _add_coarse(self, x, value, grad, n_threads):
        """The coarse level's field (and gradient) added in place."""
        need = grad is not None
        kernel = None
        if self.basis == "cubic":
            kernel = self.__dict__.get("_coarse_kernel")
            if kernel is None:
                kernel = self._coarse_kernel = CubicField(*self.coarse)
        f, gf = coarse_field(x, self.coarse, self.basis, need, kernel, n_threads)
        value += f
        if need:
            grad += gf

    def _evaluate(self, x, need_gradient, n_threads):
        q = len(x)
        value = np.empty(q)
        grad = np.empty((q, self.d)) if need_gradient else None
        if q <= _BLOCK_ROWS:
            v, g = self._block(x, need_gradient)
            value[:] = v
            if need_gradient:
                grad[:] = g
            return value, grad
        order = morton_order(x)
        starts = range(0, q, _BLOCK_ROWS)

        def run(s):
            rows = order[s : s + _BLOCK_ROWS]
            v, g = self._block(x[rows], need_gradient)
            value[rows] = v
            if need_gradient:
                grad[rows] = g

        if n_threads is None:
            n_threads = usable_cores()
        if n_threads == 1:
            for s in starts:
                run(s)
        else:
            from concurrent.futures import ThreadPoolExecutor

            with ThreadPoolExecutor(n_threads) as pool:
                list(pool.map(run, starts))
        return value, grad

    def _block(self, x, need_gradient):
        """Value and gradient at one block of working points."""
        q, d = x.shape
        if not q:
            return np.empty(0), np.empty((0, d)) if need_gradient else None
        order, runs = self._cells(x)
        xt = np.ascontiguousarray(x[order].T)  # (d, q), the cells' order
        # rows: sum w, sum w f, then sum grad w, sum (grad w f + w grad f)
        acc = np.zeros((2 + 2 * d if need_gradient else 2, q))
        for i, idx, ut in self._touching(xt, runs):
            w, dw = wendland_columns(ut, need_gradient)
            f, gf = self._patch(ut.T, i, need_gradient)
            acc[0, idx] += w
            acc[1, idx] += w * f
            if need_gradient:
                h = self.supports[i]
                dw /= h
                acc[2 : 2 + d, idx] += dw
                dw *= f
                gf *= (w / h)[:, None]
                dw += gf.T
                acc[2 + d :, idx] += dw
        value_s = np.empty(q)
        grad_s = np.empty((d, q)) if need_gradient else None
        covered = acc[0] > 0
        value_s[covered] = acc[1, covered] / acc[0, covered]
        if need_gradient:
            grad_s[:, covered] = (
                acc[2 + d :, covered] - value_s[covered] * acc[2 : 2 + d, covered]
            ) / acc[0, covered]
        value = np.empty(q)
        value[order] = value_s
        grad = None
        if need_gradient:
            grad = np.empty((q, d))
            grad[order] = grad_s.T
        if not covered.all():
            self._outside(
                x, np.isin(np.arange(q), order[~covered]), value, grad, need_gradient
            )
        return value, grad

    def _cells(self, x):
        """The block's points sorted into a grid of cells of about 16 points.

        Returns ``order`` (q,), the rows in cell order (a counting sort), and
        ``(lo, step, g, start)``: the grid's corner, cell size, cells per axis
        and the first sorted row of each cell (``start[-1] = q``).
        """
        q, d = x.shape
        lo, hi = x.min(axis=0), x.max(axis=0)
        g = max(1, int(round((q / 16.0) ** (1.0 / d))))
        step = (hi - lo) / g
        step[step == 0] = 1.0
        cell = np.clip(((x - lo) / step).astype(np.int64), 0, g - 1)
        key = np.ravel_multi_index(tuple(cell.T), (g,) * d)
        order = np.argsort(key, kind="stable")
        start = np.zeros(g**d + 1, dtype=np.int64)
        np.cumsum(np.bincount(key, minlength=g**d), out=start[1:])
        return order, (lo, hi, step, g, start)

    def _touching(self, xt, runs):
        """(patch, sorted rows strictly inside its support, their u as columns).

        A support box covers runs of consecutive cells along the last axis,
        whose points are contiguous in the cells' order, so each patch
        gathers its candidates with a few vectorised range operations and
        keeps those with every ``|u_k| < 1`` (where its weight is positive).
        """
        lo, hi, step, g, start = runs
        d = len(xt)
        reach = self.supports[:, None]
        centres = self.leaf_centres
        near = np.flatnonzero(
            ((centres + reach > lo) & (centres - reach < hi)).all(axis=1)
        )
        first = ((centres[near] - reach[near] - lo) / step).astype(np.int64)
        last = ((centres[near] + reach[near] - lo) / step).astype(np.int64)
        np.clip(first, 0, g - 1, out=first)
        np.clip(last, 0, g - 1, out=last)
        # patches whose cell box holds no point, skipped before the loop
        # (most of them, with many small patches: a block's bounding box
        # reaches far more supports than its points do)
        some = box_counts(start, g, d, first, last) > 0
        near, first, last = near[some], first[some], last[some]
        strides = g ** np.arange(d - 1, -1, -1)
        for i, c0, c1 in zip(near, first, last):
            # the runs: every cell of the leading axes, the last axis c0..c1
            base = np.zeros(1, dtype=np.int64)
            for k in range(d - 1):
                span = np.arange(c0[k], c1[k] + 1) * strides[k]
                base = (base[:, None] + span[None, :]).reshape(-1)
            begin = start[base + c0[-1]]
            length = start[base + c1[-1] + 1] - begin
            total = int(length.sum())
            if not total:
                continue
            idx = np.repeat(begin - np.cumsum(length) + length, length)
            idx += np.arange(total)
            c, h = centres[i], self.supports[i]
            inside = np.abs(xt[0, idx] - c[0]) < h
            for k in range(1, d):
                inside &= np.abs(xt[k, idx] - c[k]) < h
            idx = idx[inside]
            if len(idx):
                ut = xt[:, idx]
                ut -= c[:, None]
                ut /= h
                yield i, idx, ut

    def _patch(self, u, i, need_gradient):
        """Patch i's field (and gradient, in its frame) at u, in row slabs."""
        if self.basis == "cubic":
            return self._fields()[i](u, need_gradient)
        patch = self.patches[i]
        rows = max(1, _SLAB_BYTES // (8 * 6 * max(len(patch[0]), 1)))
        if len(u) <= rows:
            return patch_field(u, patch, self.basis, need_gradient)
        value = np.empty(len(u))
        grad = np.empty_like(u) if need_gradient else None
        for s in range(0, len(u), rows):
            v, g = patch_field(u[s : s + rows], patch, self.basis, need_gradient)
            value[s : s + rows] = v
            if need_gradient:
                grad[s : s + rows] = g
        return value, grad

    def _fields(self):
        """The patches' cubic kernels (CubicField), built at the first call."""
        fields = self.__dict__.get("_kernels")
        if fields is None:
            # many short calls: the last slab unpadded (the blocks decide the bits)
            fields = [CubicField(*patch, row_stable=False) for patch in self.patches]
            self._kernels = fields
        return fields

    def _outside(self, x, mask, value, grad, need_gradient):
        """Points beyond every support: the nearest patch's own field."""
        from scipy.spatial import cKDTree

        rows = np.flatnonzero(mask)
        k = min(16, self.n_patches)
        _, cand = cKDTree(self.leaf_centres).query(x[rows], k=[k] if k == 1 else k)
        cand = cand.reshape(len(rows), -1)
        gap = np.abs(x[rows, None, :] - self.leaf_centres[cand]).max(axis=2)
        best = cand[np.arange(len(rows)), np.argmin(gap / self.supports[cand], axis=1)]
        for i in np.unique(best):
            sel = rows[best == i]
            h = self.supports[i]
            f, gf = self._patch((x[sel] - self.leaf_centres[i]) / h, i, need_gradient)
            value[sel] = f
            if need_gradient:
                grad[sel] = gf / h
