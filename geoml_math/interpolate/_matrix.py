"""Sparse interpolation matrices: K weights and node indices per query (private).

Values on a grid are a flat vector in Fortran order: node (i, j, k) of an
(n0, n1, n2) grid is entry ``i + n0 * (j + n1 * k)``.
"""

from __future__ import annotations

import itertools
from collections.abc import Sequence

import numpy as np
import tensorflow as tf

from geoml_math._typing import ArrayLike
from geoml_math.interpolate._keys import use_xla
from geoml_math.tf._tensors import as_float64
from geoml_math.tf._tensors import no_autograph as _no_autograph

__all__ = ["InterpolationMatrix", "SeparableMatrix", "check_power"]


def check_power(power: float) -> float:
    """``power`` as a float when it is a positive whole number, else an error.

    Keys' weights are negative in the kernel's outer lobes, so a fractional
    power would be NaN there, and the zero weights of padding slots would
    become 1 under power 0.
    """
    if isinstance(power, (bool, np.bool_)) or not isinstance(
        power, (int, float, np.integer, np.floating)
    ):
        raise TypeError(f"power must be a number, got {type(power).__name__}")
    p = float(power)
    if not (np.isfinite(p) and p >= 1 and p.is_integer()):
        raise ValueError(
            f"power must be a whole number from 1 (2 squares the weights), got "
            f"{power!r}: the weights are negative in places, where a fractional "
            "power is NaN"
        )
    return p


class InterpolationMatrix:
    """A sparse interpolation matrix: K weights and node indices per query.

    Row r of the (m, full_size) matrix has ``weights[r, k]`` in column
    ``index[r, k]`` (an index may repeat with weight 0); every other entry
    is zero.

    Parameters
    ----------
    weights : (m, K) tf.Tensor, float64
        The non-zero weights of each row.
    index : (m, K) tf.Tensor, int64
        Their columns, in ``[0, full_size)``.
    full_size : int
        The number of columns: the number of grid nodes.

    Attributes
    ----------
    weights : (m, K) tf.Tensor
    index : (m, K) tf.Tensor
    full_size : int
    shape : tuple
        ``(m, full_size)``, m None when unknown while tracing.
    """

    def __init__(self, weights: tf.Tensor, index: tf.Tensor, full_size: int) -> None:
        self._weights = weights
        self._index = index
        self.full_size = int(full_size)

    @property
    def weights(self) -> tf.Tensor:
        return self._weights

    @property
    def index(self) -> tf.Tensor:
        return self._index

    @property
    def shape(self) -> tuple[int | None, int]:
        return (self.weights.shape[0], self.full_size)

    def _check_x(self, x):
        x = as_float64(x, "x")
        if x.shape.rank not in (1, 2):
            raise ValueError(
                f"x must be (full_size,) or (full_size, c), got shape {x.shape}"
            )
        if x.shape[0] is not None and x.shape[0] != self.full_size:
            raise ValueError(
                f"x must have {self.full_size} rows (one per grid node, Fortran "
                f"order), got shape {x.shape}"
            )
        return x

    @_no_autograph
    def matmul(self, x: ArrayLike | tf.Tensor, power: float = 1.0) -> tf.Tensor:
        """The product with node values: ``y[r] = sum_k w[r, k]**power x[i[r, k]]``.

        Parameters
        ----------
        x : (full_size,) or (full_size, c) array_like or tf.Tensor, float64
            Values at the grid nodes, Fortran order.
        power : int or float
            Each weight is raised to this power first (2 for the squared
            weights that propagate independent variances): a whole number
            from 1, since weights can be negative (a fractional power would
            give NaN) and padding slots hold weight 0.

        Returns
        -------
        y : (m,) or (m, c) tf.Tensor
            A NaN or inf in ``x`` reaches the rows whose stencil holds that
            node (with a non-zero weight or not: 0 * NaN is NaN), no others.
        """
        x = self._check_x(x)
        power = check_power(power)
        w = self.weights if power == 1.0 else self.weights**power
        g = tf.gather(x, self.index)
        if x.shape.rank == 1:
            return tf.reduce_sum(w * g, axis=1)
        return tf.einsum("mk,mkc->mc", w, g)

    @_no_autograph
    def outer_product(self, other: InterpolationMatrix) -> InterpolationMatrix:
        """Row-wise outer (Kronecker) product with another matrix.

        Combines a matrix over grid A with one over grid B, for the same
        queries, into the matrix over the product grid A x B with A's nodes
        fastest (Fortran order): row r gets weights ``w_a[r, i] * w_b[r, j]``
        at columns ``index_a[r, i] + full_size_a * index_b[r, j]``. This is
        how a separable interpolant is built from its 1-D factors.

        Parameters
        ----------
        other : InterpolationMatrix
            Same number of rows.

        Returns
        -------
        InterpolationMatrix
            K_a * K_b weights per row, ``full_size_a * full_size_b`` columns.
        """
        if not isinstance(other, InterpolationMatrix):
            raise TypeError(
                "other must be an InterpolationMatrix, got " + type(other).__name__
            )
        wa, wb = self.weights, other.weights
        ia, ib = self.index, other.index
        ka, kb = wa.shape[1], wb.shape[1]
        w = tf.reshape(wb[:, :, None] * wa[:, None, :], [-1, ka * kb])
        i = tf.reshape(ib[:, :, None] * self.full_size + ia[:, None, :], [-1, ka * kb])
        return InterpolationMatrix(w, i, self.full_size * other.full_size)


def _separable_apply_eager(x, ws, ids, sizes, col):
    """the sum over the 4^d stencil of ``prod(weights) * x[index]``, factored.

    ``ws`` and ``ids`` are the per-axis (m, 4) weights and node indices.
    Along axis 0 the four nodes are consecutive (grids of 4 or more nodes),
    so x is read through a table of windows ``x[j : j + 4]``: one 32-byte
    row gather per stencil line instead of four scattered element gathers.
    """
    strides = np.cumprod((1,) + tuple(sizes[:-1]))
    window = None
    if sizes[0] >= 4:
        full = int(np.prod(sizes))
        window = tf.stack([x[k : full - 3 + k] for k in range(4)], axis=1)
    w_cols = [tf.unstack(w, axis=1) for w in ws[1:]]
    o_cols = [tf.unstack(i * int(st), axis=1) for i, st in zip(ids[1:], strides[1:])]
    total = None
    for combo in itertools.product(range(4), repeat=len(ws) - 1):
        scale = None
        offset = None
        for ax, c in enumerate(combo):
            wc, oc = w_cols[ax][c], o_cols[ax][c]
            scale = wc if scale is None else scale * wc
            offset = oc if offset is None else offset + oc
        if window is not None:
            rows = ids[0][:, 0] if offset is None else ids[0][:, 0] + offset
            g = tf.gather(window, rows)
        else:
            idx = ids[0] if offset is None else ids[0] + offset[:, None]
            g = tf.gather(x, idx)
        if col:
            part = tf.einsum("mk,mkc->mc", ws[0], g)
            if scale is not None:
                part = part * scale[:, None]
        else:
            part = tf.reduce_sum(ws[0] * g, axis=1)
            if scale is not None:
                part = part * scale
        total = part if total is None else total + part
    return total


# XLA fuses the gathers and the multiply-adds into a few kernels (about 3x
# faster on CPU than op by op); one trace per grid shape and value rank.
_separable_apply_xla = tf.function(
    _separable_apply_eager, jit_compile=True, reduce_retracing=True
)


def _separable_apply(x, ws, ids, sizes):
    # the value rank is passed as a Python bool: with reduce_retracing the
    # traced x may not know its rank
    sizes = tuple(int(n) for n in sizes)
    if use_xla(ws[0]):
        return _separable_apply_xla(x, ws, ids, sizes, x.shape.rank == 2)
    return _separable_apply_eager(x, ws, ids, sizes, x.shape.rank == 2)


class SeparableMatrix(InterpolationMatrix):
    """An interpolation matrix kept as its per-axis factors.

    Holds d (m, 4) weight and index pairs instead of the (m, 4^d) product,
    so memory grows as 8 d per query rather than 4^d (1e6 queries on a
    200^3 grid: 0.2 GB instead of 1 GB). ``weights`` and ``index`` are the
    full product, built on first use.
    """

    def __init__(
        self, factors: Sequence[tuple[tf.Tensor, tf.Tensor]], sizes: Sequence[int]
    ) -> None:
        self._factors = factors
        self._sizes = tuple(sizes)
        self._full: InterpolationMatrix | None = None
        self.full_size = int(np.prod(sizes))

    def _product(self) -> InterpolationMatrix:
        if self._full is None:
            (w, i), sizes = self._factors[0], self._sizes
            mat = InterpolationMatrix(w, i, sizes[0])
            for (w, i), n in zip(self._factors[1:], sizes[1:]):
                mat = mat.outer_product(InterpolationMatrix(w, i, n))
            self._full = mat
        return self._full

    @property
    def weights(self) -> tf.Tensor:
        return self._product().weights

    @property
    def index(self) -> tf.Tensor:
        return self._product().index

    @property
    def shape(self) -> tuple[int | None, int]:
        return (self._factors[0][0].shape[0], self.full_size)

    @_no_autograph
    def matmul(self, x: ArrayLike | tf.Tensor, power: float = 1.0) -> tf.Tensor:
        x = self._check_x(x)
        power = check_power(power)
        ws = [w if power == 1.0 else w**power for w, _ in self._factors]
        ids = [i for _, i in self._factors]
        return _separable_apply(x, ws, ids, self._sizes)
