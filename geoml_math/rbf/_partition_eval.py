"""The field of a partition-of-unity Hermite fit: patches blended, value and gradient.

What :func:`geoml_math.rbf._partition.fit_partition` returns. A query block
asks only the patches whose supports hold some of its points (a Chebyshev
KD-tree of the block finds them), and each patch answers its points at once,
value and gradient together: the distances to its centres once, then matrix
products (the kernels of :mod:`geoml_math.rbf._tf_system`'s notes, written
out for NumPy).
"""

from __future__ import annotations

import numpy as np

from geoml_math._cores import usable_cores

__all__ = ["PartitionFit", "morton_order", "patch_field", "wendland_weight"]

# Queries per block (a KD-tree each), and bytes of one patch's (rows x
# centres) slab.
_BLOCK_ROWS = 2**16
_SLAB_BYTES = 32 * 2**20


def morton_order(x, bits=10):
    """The rows of x in Morton (Z-curve) order over their bounding box, (q,)."""
    lo = x.min(axis=0)
    span = float((x.max(axis=0) - lo).max()) or 1.0
    cells = np.minimum(((x - lo) / span * 2**bits).astype(np.int64), 2**bits - 1)
    key = np.zeros(len(x), dtype=np.int64)
    d = x.shape[1]
    for bit in range(bits):
        for k in range(d):
            key |= ((cells[:, k] >> bit) & 1) << (bit * d + k)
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
    t = np.minimum(np.abs(u), 1.0)
    one = 1.0 - t
    one3 = one * one * one
    psi = one3 * one * (4.0 * t + 1.0)
    dpsi = -20.0 * u * one3  # psi'(|u|) sign(u)
    d = u.shape[1]
    # the product of the other axes' factors, by prefix and suffix products
    before = np.ones_like(u)
    after = np.ones_like(u)
    for k in range(1, d):
        before[:, k] = before[:, k - 1] * psi[:, k - 1]
        after[:, d - 1 - k] = after[:, d - k] * psi[:, d - k]
    w = before[:, -1] * psi[:, -1]
    dw = dpsi * before * after
    return w, dw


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
    With ``t_j = (u - y_j) . beta_j`` (one matrix product) the cubic value is
    ``sum_i alpha_i r_i^3 - 3 sum_j r_j t_j`` and its gradient
    ``sum_i 3 alpha_i r_i (u - x_i) - 3 sum_j (t_j / r_j (u - y_j) + r_j
    beta_j)``: each sum over centres is a row sum or a product with the
    centres, so every (rows x centres) array is read a few times only. A
    ratio ``t_j / r_j`` is taken with ``r_j`` at least 1e-7 (the frame is of
    size 1), where ``|t_j| <= r_j |beta_j|`` keeps the term below 1e-7.
    """
    from scipy.spatial.distance import cdist

    x, alpha, y, beta, drift, same = patch
    if basis != "cubic":
        return _offsurface_field(u, x, alpha, drift, basis, need_gradient)
    r = cdist(u, x)
    ry = None if y is None else (r if same else cdist(u, y))
    tmp = r * r
    tmp *= alpha
    t3 = None
    if y is not None:
        b3 = 3.0 * beta
        # 3 t_j in one product: [u, 1] @ [3 beta_j, -3 y_j . beta_j]
        lift = np.column_stack([b3, -np.einsum("ij,ij->i", y, b3)])
        t3 = np.column_stack([u, np.ones(len(u))]) @ lift.T
        if same:
            tmp -= t3
    value = np.einsum("ij,ij->i", r, tmp)
    if y is not None and not same:
        value -= np.einsum("ij,ij->i", ry, t3)
    value += drift[0] + u @ drift[1:]
    if not need_gradient:
        return value, None
    k = np.multiply(r, 3.0 * alpha, out=tmp)  # grad r^3 = 3 r (u - x)
    grad = np.zeros_like(u)
    if y is not None:
        np.divide(t3, np.maximum(ry, 1e-7), out=t3)
        if same:
            k -= t3
        else:
            grad -= t3.sum(axis=1)[:, None] * u - t3 @ y
        grad -= ry @ b3
    grad += k.sum(axis=1)[:, None] * u
    grad -= k @ x
    grad += drift[1:]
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


class PartitionFit:
    """A fitted partition of unity: leaves, supports and patch weights.

    Attributes: ``leaf_centres`` (p, d), ``leaf_halves`` (p,), ``supports``
    (p,) the supports' half-widths, ``patches`` the p patch tuples (see
    :func:`patch_field`), ``basis``; ``members`` the value and gradient rows
    each patch was fitted to. All in the working frame.
    """

    def __init__(self, leaf_centres, leaf_halves, supports, patches, basis, members):
        self.leaf_centres = leaf_centres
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
        # columns: sum w, sum w f, then sum grad w, sum (grad w f + w grad f)
        acc = np.zeros((q, 2 + 2 * d if need_gradient else 2))
        for i, rows in self._touching(x):
            h = self.supports[i]
            u = (x[rows] - self.leaf_centres[i]) / h
            w, dw = wendland_weight(u)
            keep = w > 0
            if not keep.all():
                rows, u, w, dw = rows[keep], u[keep], w[keep], dw[keep]
            f, gf = self._patch(u, i, need_gradient)
            part = np.empty((len(rows), acc.shape[1]))
            part[:, 0] = w
            part[:, 1] = w * f
            if need_gradient:
                dw /= h
                part[:, 2 : 2 + d] = dw
                part[:, 2 + d :] = dw * f[:, None] + w[:, None] * (gf / h)
            acc[rows] += part
        covered = acc[:, 0] > 0
        value = np.empty(q)
        value[covered] = acc[covered, 1] / acc[covered, 0]
        grad = None
        if need_gradient:
            grad = np.empty((q, d))
            grad[covered] = (
                acc[covered, 2 + d :] - value[covered, None] * acc[covered, 2 : 2 + d]
            ) / acc[covered, :1]
        if not covered.all():
            self._outside(x, ~covered, value, grad, need_gradient)
        return value, grad

    def _touching(self, x):
        """(patch, rows of x inside its support) for every patch holding some."""
        from scipy.spatial import cKDTree

        if not len(x):
            return
        lo, hi = x.min(axis=0), x.max(axis=0)
        reach = self.supports[:, None]
        near = np.flatnonzero(
            ((self.leaf_centres + reach >= lo) & (self.leaf_centres - reach <= hi)).all(
                axis=1
            )
        )
        tree = cKDTree(x, balanced_tree=False, compact_nodes=False)
        hits = tree.query_ball_point(
            self.leaf_centres[near], self.supports[near], p=np.inf, return_sorted=True
        )
        for i, rows in zip(near, hits):
            if rows:
                yield i, np.asarray(rows, dtype=np.int64)

    def _patch(self, u, i, need_gradient):
        """Patch i's field (and gradient, in its frame) at u, in row slabs."""
        patch = self.patches[i]
        cols = len(patch[0]) + (0 if patch[2] is None else len(patch[2]))
        rows = max(1, _SLAB_BYTES // (8 * 6 * max(cols, 1)))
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
