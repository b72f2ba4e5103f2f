"""The cubic Hermite field in NumPy: value and gradient from a few matrix products.

What :class:`~geoml_math.rbf.HermiteRBF` (dense fit, cubic basis) and every
patch of the partition of unity (:mod:`geoml_math.rbf._partition_eval`)
evaluate with. The kernel is that of :mod:`geoml_math.rbf._tf_system`'s notes:
for a centre ``z_i`` carrying a value weight ``a_i`` and a gradient weight
``b_i`` (either may be zero), with ``r_i = |u - z_i|`` and
``t_i = 3 (u - z_i) . b_i``,

* value ``sum_i a_i r_i^3 - r_i t_i = sum_i r_i C_i``, ``C_i = a_i r_i^2 - t_i``;
* gradient ``sum_i k_i (u - z_i) - 3 r_i b_i``, ``k_i = (3 a_i r_i^2 - t_i) / r_i``.

``r_i^2 = |u|^2 - 2 u . z_i + |z_i|^2``, ``C_i`` and ``3 a_i r_i^2 - t_i``
are linear in the lifted query ``[u, |u|^2, 1]``, so one matrix product of
a ``(3 K + 1, d + 2)`` matrix fixed at the fit with the lifted queries as
columns gives all three (and the drift), and one product of a
``(d + 1, 2 K)`` matrix with ``[r ; k]`` gives the gradient's sums. Beside
it an elementwise square root, one column dot and one division: about five
passes over a (centres x queries) slab against the
fifteen of distances, powers and separate products, in slabs sized for the
cache. The distances from the expansion carry an absolute error of about
``sqrt(eps)`` times the frame's size near a centre (1e-8 in a frame of size
1), which reaches the gradient there through ``r_i b_i`` only (measured:
below 1e-8 of the gradient at the data) and the value not at all (``r C``
vanishes to second order).
"""

from __future__ import annotations

import numpy as np
from numpy.typing import NDArray

from geoml_math._cores import usable_cores
from geoml_math.rbf._dense import one_blas_thread

__all__ = ["CubicField"]

# Elements of one (centres x queries) slab: 2**16 float64 (512 KiB). With
# the centres as rows, 2**15 left 64 queries a row from some 500 centres on:
# measured (CPU, one thread, 1e5 queries), 333 centres with gradients:
# value 0.23 -> 0.17 s, value and gradient 0.46 -> 0.33 s from 2**15 to
# 2**16 (2**17: 2-3% more), 55 and 1,500 centres: 5-10% less; a partition's
# patch rarely fills one slab.
_SLAB_ELEMENTS = 2**16
# Added to every squared distance: above the expansion's rounding error in a
# frame of size about 1 (at most ~7e-15 there), so that none is negative and
# r >= 1e-7 can divide; it moves a distance r by at most 5e-15 / r, and puts
# 3e-7 |b| into the gradient at a centre.
_R2_FLOOR = 1e-14
# Pairs closer than this (in the frame's units) are recomputed from the
# differences in the gradient pass (see CubicField._near_centres).
_CLOSE = 1e-3
# The fewest rows a thread of CubicField.in_threads takes.
_THREAD_ROWS = 4096


class CubicField:
    """A cubic Hermite field fixed at its weights, evaluated in NumPy.

    Parameters
    ----------
    centres : (n, d) ndarray
        Value centres.
    alpha : (n,) ndarray
        Their weights.
    gradient_centres : (m, d) ndarray or None
        Gradient centres (may be the value centres themselves, ``same``).
    beta : (m, d) ndarray or None
        Their weights (of the derivative with respect to the centre).
    drift : (d + 1,) ndarray
        ``[c, g_1, ..., g_d]``: the field's ``c + g . u``.
    same : bool
        True when the gradient centres are the value centres, row for row,
        so that each carries both weights (K = n columns, not n + m).
    slab_elements : int
        About how many (row, centre) pairs one slab holds (see
        :meth:`slab_rows`).
    row_stable : bool
        Pad the last slab to the slab's rows, so that a point's answer does
        not depend on the points asked with it, to the last bit (BLAS treats
        a product's last rows apart). False where the caller's own blocking
        already decides the rounding, and many short calls would pay the
        padding (the partition's patches).
    """

    def __init__(
        self,
        centres: NDArray[np.float64],
        alpha: NDArray[np.float64],
        gradient_centres: NDArray[np.float64] | None,
        beta: NDArray[np.float64] | None,
        drift: NDArray[np.float64],
        same: bool = False,
        *,
        slab_elements: int = _SLAB_ELEMENTS,
        row_stable: bool = True,
    ) -> None:
        x = np.asarray(centres, dtype=np.float64)
        d = x.shape[1]
        a = np.asarray(alpha, dtype=np.float64)
        if gradient_centres is None or beta is None:
            z, b = x, np.zeros_like(x)
        elif same:
            z, b = x, np.asarray(beta, dtype=np.float64)
        else:
            y = np.asarray(gradient_centres, dtype=np.float64)
            z = np.vstack([x, y])
            a = np.concatenate([a, np.zeros(len(y))])
            b = np.vstack([np.zeros_like(x), np.asarray(beta, dtype=np.float64)])
        k = len(z)
        drift = np.asarray(drift, dtype=np.float64)
        # coefficients over the lifted query [u, |u|^2, 1]
        r2 = np.vstack(
            [-2.0 * z.T, np.ones(k), np.einsum("ij,ij->i", z, z) + _R2_FLOOR]
        )
        t3 = np.vstack([3.0 * b.T, np.zeros(k), -3.0 * np.einsum("ij,ij->i", z, b)])
        lin = np.concatenate([drift[1:], [0.0], drift[:1]])[:, None]
        self.d, self.k = d, k
        self._slab_elements = int(slab_elements)
        self._row_stable = bool(row_stable)
        # a slab is laid out centres x queries (each centre's terms a
        # contiguous row), so that the square root, the division and the
        # sums over centres run over long contiguous rows (measured, 55
        # centres x 576 queries: the slab's value 30% and its gradient's
        # extra passes 40% faster than queries x centres).
        # value: [r^2 ; C ; drift]; value and gradient: [r^2 ; C ; D ; drift]
        self._value_rows = np.ascontiguousarray(np.hstack([r2, a * r2 - t3, lin]).T)
        self._both_rows = np.ascontiguousarray(
            np.hstack([r2, a * r2 - t3, 3.0 * a * r2 - t3, lin]).T
        )
        # sums @ [r ; k] -> [sum 3 r b ; sum k z ; sum k]
        sums = np.zeros((d + 1, 2 * k))
        sums[:d, :k] = 3.0 * b.T
        sums[:d, k:] = z.T
        sums[d, k:] = 1.0
        self._grad_sums = sums
        self._slope = drift[1:].copy()
        self._z, self._a, self._b = z, a, b

    def slab_rows(self) -> int:
        """Queries per slab: a multiple of 64, about 2**16 / K of them.

        Every slab has exactly this many queries (the last one padded), so
        that BLAS computes each the same way wherever it falls: a point's
        answer does not depend on the others asked with it (a dask block,
        a thread's part) to the last bit.
        """
        return 64 * max(1, self._slab_elements // (64 * max(self.k, 1)))

    def __call__(
        self, u: NDArray[np.float64], need_gradient: bool = True
    ) -> tuple[NDArray[np.float64], NDArray[np.float64] | None]:
        """Value (q,) and gradient (q, d) (None without need_gradient) at u (q, d)."""
        u = np.asarray(u, dtype=np.float64)
        # a query too far for float64 gives inf or NaN, which callers check
        with np.errstate(over="ignore", invalid="ignore"):
            return self._slabs(u, need_gradient)

    def _slabs(self, u, need_gradient):
        rows = self.slab_rows()
        q = len(u)
        value = np.empty(q)
        grad = np.empty_like(u) if need_gradient else None
        for s in range(0, q, rows):
            e = min(s + rows, q)
            part = u[s:e]
            if e - s < rows and self._row_stable:  # padded to the slab's size
                part = np.zeros((rows, u.shape[1]))
                part[: e - s] = u[s:e]
            v, g = self._slab(part, need_gradient)
            value[s:e] = v[: e - s]
            if grad is not None:
                grad[s:e] = g[: e - s]
        return value, grad

    def in_threads(
        self,
        u: NDArray[np.float64],
        need_gradient: bool = True,
        n_threads: int | None = None,
    ) -> tuple[NDArray[np.float64], NDArray[np.float64] | None]:
        """:meth:`__call__` over ``n_threads`` contiguous parts of u, at once.

        The usable cores by default; parts of at least 4096 rows; BLAS held
        to one thread meanwhile (the parts are the parallelism). The split
        depends on ``len(u)`` only, so the answer does not depend on it.
        """
        u = np.asarray(u, dtype=np.float64)
        q = len(u)
        if n_threads is None:
            n_threads = usable_cores()
        parts = max(1, min(n_threads, q // _THREAD_ROWS))
        if q < _THREAD_ROWS:
            return self(u, need_gradient)
        value = np.empty(q)
        grad = np.empty_like(u) if need_gradient else None
        cuts = np.linspace(0, q, parts + 1).astype(np.int64)

        def run(s, e):
            v, g = self(u[s:e], need_gradient)
            value[s:e] = v
            if grad is not None:
                grad[s:e] = g

        with one_blas_thread():
            if parts == 1:
                run(0, q)
            else:
                from concurrent.futures import ThreadPoolExecutor

                with ThreadPoolExecutor(parts) as pool:
                    list(pool.map(run, cuts[:-1], cuts[1:]))
        return value, grad

    def _slab(self, u, need_gradient):
        q, d = u.shape
        k = self.k
        lift = np.empty((d + 2, q))  # the lifted queries as columns
        lift[:d] = u.T
        lift[d] = np.einsum("ij,ij->i", u, u)
        lift[d + 1] = 1.0
        if not need_gradient:
            rows = self._value_rows
            p = rows @ lift
            r = p[:k]
            np.sqrt(r, out=r)
            return np.einsum("ij,ij->j", r, p[k : 2 * k]) + p[-1], None
        rows = self._both_rows
        p = rows @ lift
        rk = np.empty((2 * k, q))
        r, kk = rk[:k], rk[k:]
        np.sqrt(p[:k], out=r)
        near = np.flatnonzero(r.min(axis=0) < _CLOSE)
        value = np.einsum("ij,ij->j", r, p[k : 2 * k]) + p[-1]
        np.divide(p[2 * k : 3 * k], r, out=kk)
        s = self._grad_sums @ rk
        grad = u * s[d][:, None]
        grad -= s[:d].T
        grad += self._slope
        if len(near):
            i, j = np.nonzero(r[:, near] < _CLOSE)
            self._near_centres(u, (near[j], i), rk, p, value, grad)
        return value, grad

    def _near_centres(self, u, close, rk, p, value, grad):
        """Pairs closer than ``_CLOSE``: the slab's terms replaced by exact ones.

        There the expanded distance's error (about ``sqrt(eps)`` at a
        centre) would reach the gradient through ``3 r b``; the differences
        ``u - z`` give it to rounding, and ``r = 0`` its limit.
        """
        j, i = close
        k = self.k
        delta = u[j] - self._z[i]
        r = np.sqrt(np.einsum("ij,ij->i", delta, delta))
        b = self._b[i]
        t = 3.0 * np.einsum("ij,ij->i", delta, b)
        exact_c = self._a[i] * r * r - t
        with np.errstate(divide="ignore", invalid="ignore"):
            exact_k = np.where(r > 0, (3.0 * self._a[i] * r * r - t) / r, 0.0)
        r_a, k_a = rk[i, j], rk[k + i, j]
        np.add.at(value, j, r * exact_c - r_a * p[k + i, j])
        change = (exact_k - k_a)[:, None] * delta - 3.0 * (r - r_a)[:, None] * b
        np.add.at(grad, j, change)
