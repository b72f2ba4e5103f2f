"""Keys' cubic convolution on regular grids, as sparse interpolation matrices.

Values on a grid are a flat vector in Fortran order: node (i, j, k) of an
(n0, n1, n2) grid is entry ``i + n0 * (j + n1 * k)``.
"""

from __future__ import annotations

import itertools

import numpy as np
import tensorflow as tf

from geoml_math._grid import mean_step, uneven_step
from geoml_math.tf._tensors import as_float64, is_eager
from geoml_math.tf._tensors import no_autograph as _no_autograph

__all__ = [
    "InterpolationMatrix",
    "CubicConv1D",
    "CubicConv2DSeparable",
    "CubicConv3DSeparable",
    "CubicConv2DFull",
    "CubicConvND",
]

#: How far outside the grid (in grid steps) a query may fall and be taken as
#: on its edge: rounding of mine-grid coordinates, not extrapolation.
_EDGE_TOLERANCE = 1e-6


def _check_axis(axis, k: int) -> tuple[float, float, int]:
    name = f"grid axis {k}"
    try:
        arr = np.asarray(axis)
    except (ValueError, TypeError) as exc:
        raise ValueError(f"{name} could not be read as an array: {exc}") from None
    if arr.dtype == object or not np.issubdtype(arr.dtype, np.number):
        raise TypeError(f"{name} must hold real numbers, got dtype {arr.dtype}")
    arr = arr.astype(np.float64, copy=False)
    if arr.ndim != 1:
        raise ValueError(f"{name} must be 1-D, got shape {arr.shape}")
    if arr.size < 3:
        raise ValueError(
            f"{name} must have at least 3 nodes (Keys' boundary rule uses 3), "
            f"got {arr.size}"
        )
    if not np.isfinite(arr).all():
        raise ValueError(f"{name} must be finite")
    step = mean_step(arr)
    if not step > 0:
        raise ValueError(f"{name} must be increasing, got step {step}")
    i = uneven_step(arr)
    if i is not None:
        raise ValueError(
            f"{name} must be evenly spaced: step {i} is {arr[i + 1] - arr[i]!r}, "
            f"the mean step is {step!r}"
        )
    return float(arr[0]), float(step), int(arr.size)


def _check_grid(grid, ndim: int | None):
    """Origins, steps and sizes of a grid given as axis arrays or ``.grid``."""
    if hasattr(grid, "grid") and not isinstance(grid, np.ndarray):
        grid = grid.grid
    if isinstance(grid, (str, bytes)) or grid is None:
        raise TypeError(
            f"grid must be a sequence of 1-D axis arrays, got {type(grid).__name__}"
        )
    try:
        arr = np.asarray(grid)
        single = arr.ndim == 1 and arr.dtype != object
    except (ValueError, TypeError):  # ragged: a sequence of axes
        single = False
    axes = [grid] if single else list(grid)
    if ndim is not None and len(axes) != ndim:
        raise ValueError(f"grid must have {ndim} axes, got {len(axes)}")
    if not axes:
        raise ValueError("grid must have at least one axis")
    checked = [_check_axis(a, k) for k, a in enumerate(axes)]
    origin = np.array([c[0] for c in checked])
    step = np.array([c[1] for c in checked])
    size = tuple(c[2] for c in checked)
    return origin, step, size


#: Queries from which the kernels run fused by XLA. XLA compiles once per
#: query count (about a second), which pays off only on large batches; below
#: this, and whenever the count is unknown while tracing, plain ops run.
XLA_MIN_QUERIES = 65536


def _use_xla(t) -> bool:
    m = t.shape[0]
    return m is not None and m >= XLA_MIN_QUERIES


def _keys_weights(t, derivative: bool):
    """Keys' a = -1/2 weights (m, 4) for nodes i-1..i+2 at offset t in [0, 1]."""
    t2 = t * t
    if derivative:
        w = [
            0.5 * (-3.0 * t2 + 4.0 * t - 1.0),
            0.5 * (9.0 * t2 - 10.0 * t),
            0.5 * (-9.0 * t2 + 8.0 * t + 1.0),
            0.5 * (3.0 * t2 - 2.0 * t),
        ]
    else:
        t3 = t2 * t
        w = [
            0.5 * (-t3 + 2.0 * t2 - t),
            0.5 * (3.0 * t3 - 5.0 * t2 + 2.0),
            0.5 * (-3.0 * t3 + 4.0 * t2 + t),
            0.5 * (t3 - t2),
        ]
    return w


def _axis_stencil_eager(u, n: int, step: float, derivative: bool):
    """Weights (m, 4) and node indices (m, 4) along one axis.

    ``u`` is the position in grid steps from the first node, already inside
    [0, n - 1]. The interval is ``i = clip(floor(u), 0, n - 2)``, so the last
    node is the right end of the last interval. Keys' virtual nodes beyond
    the ends, ``f(-1) = 3 f0 - 3 f1 + f2`` and ``f(n) = 3 f(n-1) - 3 f(n-2) +
    f(n-3)``, are folded into the three real nodes they stand for, which are
    already in the stencil; the emptied slot keeps weight 0.
    """
    i = tf.clip_by_value(tf.floor(u), 0.0, float(n - 2))
    t = u - i
    w0, w1, w2, w3 = _keys_weights(t, derivative)
    first = tf.equal(i, 0.0)
    last = tf.equal(i, float(n - 2))
    zero = tf.zeros_like(t)
    w1, w2, w3, w0 = (
        tf.where(first, w1 + 3.0 * w0, w1),
        tf.where(first, w2 - 3.0 * w0, w2),
        tf.where(first, w3 + w0, w3),
        tf.where(first, zero, w0),
    )
    w2, w1, w0, w3 = (
        tf.where(last, w2 + 3.0 * w3, w2),
        tf.where(last, w1 - 3.0 * w3, w1),
        tf.where(last, w0 + w3, w0),
        tf.where(last, zero, w3),
    )
    ramp = tf.range(4, dtype=tf.int64)[None, :]
    if n >= 4:
        # slide the border stencils so the four nodes are always the window
        # start..start+3: distinct, contiguous along the axis
        first_w = [w1, w2, w3, zero]
        last_w = [zero, w0, w1, w2]
        w0, w1, w2, w3 = (
            tf.where(first, f, tf.where(last, g, w))
            for f, g, w in zip(first_w, last_w, [w0, w1, w2, w3])
        )
        start = tf.clip_by_value(tf.cast(i, tf.int64) - 1, 0, n - 4)
        index = start[:, None] + ramp
    else:  # three nodes: the emptied slot repeats a node with weight 0
        index = tf.clip_by_value(tf.cast(i, tf.int64)[:, None] - 1 + ramp, 0, n - 1)
    weights = tf.stack([w0, w1, w2, w3], axis=1)
    if derivative:
        weights = weights / step
    return weights, index


_axis_stencil_xla = tf.function(
    _axis_stencil_eager, jit_compile=True, reduce_retracing=True
)


def _axis_stencil(u, n: int, step: float, derivative: bool):
    """:func:`_axis_stencil_eager`, fused by XLA (one trace per axis setup)."""
    if _use_xla(u):
        return _axis_stencil_xla(u, int(n), float(step), bool(derivative))
    return _axis_stencil_eager(u, int(n), float(step), bool(derivative))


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

    def __init__(self, weights, index, full_size):
        self._weights = weights
        self._index = index
        self.full_size = int(full_size)

    @property
    def weights(self):
        return self._weights

    @property
    def index(self):
        return self._index

    @property
    def shape(self):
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
    def matmul(self, x, power=1.0):
        """The product with node values: ``y[r] = sum_k w[r, k]**power x[i[r, k]]``.

        Parameters
        ----------
        x : (full_size,) or (full_size, c) array_like or tf.Tensor, float64
            Values at the grid nodes, Fortran order.
        power : float
            Each weight is raised to this power first (2 for the squared
            weights that propagate independent variances). Weights can be
            negative, so a non-integer power gives NaN for those.

        Returns
        -------
        y : (m,) or (m, c) tf.Tensor
        """
        x = self._check_x(x)
        w = self.weights if power == 1.0 else self.weights**power
        g = tf.gather(x, self.index)
        if x.shape.rank == 1:
            return tf.reduce_sum(w * g, axis=1)
        return tf.einsum("mk,mkc->mc", w, g)

    @_no_autograph
    def outer_product(self, other):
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
    if _use_xla(ws[0]):
        return _separable_apply_xla(x, ws, ids, sizes, x.shape.rank == 2)
    return _separable_apply_eager(x, ws, ids, sizes, x.shape.rank == 2)


class _SeparableMatrix(InterpolationMatrix):
    """An interpolation matrix kept as its per-axis factors.

    Holds d (m, 4) weight and index pairs instead of the (m, 4^d) product,
    so memory grows as 8 d per query rather than 4^d (1e6 queries on a
    200^3 grid: 0.2 GB instead of 1 GB). ``weights`` and ``index`` are the
    full product, built on first use.
    """

    def __init__(self, factors, sizes):
        self._factors = factors
        self._sizes = tuple(sizes)
        self._full = None
        self.full_size = int(np.prod(sizes))

    def _product(self):
        if self._full is None:
            (w, i), sizes = self._factors[0], self._sizes
            mat = InterpolationMatrix(w, i, sizes[0])
            for (w, i), n in zip(self._factors[1:], sizes[1:]):
                mat = mat.outer_product(InterpolationMatrix(w, i, n))
            self._full = mat
        return self._full

    @property
    def weights(self):
        return self._product().weights

    @property
    def index(self):
        return self._product().index

    @property
    def shape(self):
        return (self._factors[0][0].shape[0], self.full_size)

    @_no_autograph
    def matmul(self, x, power=1.0):
        x = self._check_x(x)
        ws = [w if power == 1.0 else w**power for w, _ in self._factors]
        ids = [i for _, i in self._factors]
        return _separable_apply(x, ws, ids, self._sizes)


class _Interpolator:
    """Cubic convolution on a regular grid; subclasses fix the dimension."""

    _ndim: int | None = None

    def __init__(self, grid):
        self._origin, self._step, self._size = _check_grid(grid, self._ndim)
        self.ndim = len(self._size)

    @property
    def shape(self):
        """Nodes per axis, ``(n0, n1, ...)``."""
        return self._size

    @property
    def full_size(self):
        """Number of grid nodes, the length of a values vector."""
        return int(np.prod(self._size))

    def _positions(self, coordinates):
        """Coordinates (m, d) as positions in grid steps, checked inside."""
        coords = as_float64(coordinates, "coordinates")
        d = self.ndim
        if d == 1 and coords.shape.rank == 1:
            coords = coords[:, None]
        if coords.shape.rank != 2 or (
            coords.shape[1] is not None and coords.shape[1] != d
        ):
            raise ValueError(f"coordinates must be (n, {d}), got shape {coords.shape}")
        u = (coords - self._origin[None, :]) / self._step[None, :]
        top = np.array(self._size, dtype=np.float64) - 1.0
        tol = _EDGE_TOLERANCE
        if is_eager(coords):
            uv = u.numpy()
            if not np.isfinite(uv).all():
                raise ValueError("coordinates must be finite")
            out = (uv < -tol) | (uv > top + tol)
            if out.any():
                r, ax = np.argwhere(out)[0]
                lo = self._origin[ax]
                hi = lo + top[ax] * self._step[ax]
                raise ValueError(
                    f"coordinates: {int(out.any(axis=1).sum())} of {len(uv)} "
                    f"queries lie outside the grid (first: row {r}, axis {ax}, "
                    f"value {float(coords.numpy()[r, ax])!r}, grid spans "
                    f"[{float(lo)!r}, {float(hi)!r}]); cubic convolution does not "
                    "extrapolate"
                )
        else:
            checks = [
                tf.debugging.assert_greater_equal(
                    u,
                    tf.constant(-tol, tf.float64),
                    message="coordinates lie outside the grid",
                ),
                tf.debugging.assert_less_equal(
                    u,
                    tf.constant(top + tol, tf.float64),
                    message="coordinates lie outside the grid",
                ),
            ]
            with tf.control_dependencies(checks):
                u = tf.identity(u)
        return tf.clip_by_value(u, 0.0, top)

    def _check_derivative(self, derivative) -> int:
        if isinstance(derivative, (bool, np.bool_)) or not isinstance(
            derivative, (int, np.integer)
        ):
            raise TypeError(
                f"derivative must be an int, got {type(derivative).__name__}"
            )
        if not -1 <= derivative < self.ndim:
            raise ValueError(
                f"derivative must be -1 (none) or an axis in [0, {self.ndim}), "
                f"got {derivative}"
            )
        return int(derivative)

    def _stencils(self, coordinates, derivative):
        derivative = self._check_derivative(derivative)
        u = self._positions(coordinates)
        return [
            _axis_stencil(u[:, ax], n, float(self._step[ax]), ax == derivative)
            for ax, n in enumerate(self._size)
        ]

    @_no_autograph
    def make_interpolation_matrix(self, coordinates, derivative=-1):
        """Sparse matrix from grid values to values at ``coordinates``.

        Parameters
        ----------
        coordinates : (m, d) array_like or tf.Tensor, float64
            Query locations, inside the grid ((m,) also accepted in 1-D).
        derivative : int
            -1 for the value; an axis number for the partial derivative
            along that axis, per coordinate unit.

        Returns
        -------
        interp : InterpolationMatrix
            4^d weights and indices per query.

        Raises
        ------
        ValueError
            A query outside the grid (beyond a rounding slack of 1e-6 grid
            steps; inside ``tf.function`` an ``InvalidArgumentError`` at run
            time), or a bad ``derivative``.
        """
        return _SeparableMatrix(self._stencils(coordinates, derivative), self._size)

    def _check_values(self, values):
        values = as_float64(values, "values")
        if values.shape.rank not in (1, 2) or (
            values.shape[0] is not None and values.shape[0] != self.full_size
        ):
            raise ValueError(
                f"values must be ({self.full_size},) or ({self.full_size}, c), "
                f"one row per node in Fortran order, got shape {values.shape}"
            )
        return values

    @_no_autograph
    def interpolate(self, values, coordinates):
        """Interpolated values at ``coordinates``.

        Parameters
        ----------
        values : (full_size,) or (full_size, c) array_like or tf.Tensor
            Node values in Fortran order (``v.ravel(order="F")`` of an array
            shaped like the grid).
        coordinates : (m, d) array_like or tf.Tensor
            Query locations, inside the grid.

        Returns
        -------
        (m,) or (m, c) tf.Tensor
            Differentiable with respect to ``values`` and ``coordinates``.
            For a dask array of coordinates, a lazy dask array of NumPy
            blocks (the values in the graph once; not differentiable).
        """
        from geoml_math._dask import is_dask_array

        if is_dask_array(coordinates):
            from geoml_math._dask import map_interpolate

            return map_interpolate(self, values, coordinates)
        values = self._check_values(values)
        return self.make_interpolation_matrix(coordinates).matmul(values)

    @_no_autograph
    def interpolate_gradient(self, values, coordinates, directions):
        """Directional derivatives at ``coordinates``, per coordinate unit.

        Parameters
        ----------
        values : (full_size,) or (full_size, c) array_like or tf.Tensor
            Node values in Fortran order.
        coordinates : (m, d) array_like or tf.Tensor
            Query locations, inside the grid.
        directions : (m, d) or (d,) array_like or tf.Tensor
            One direction per location, or one for all. Not normalised: the
            result is ``sum_k directions[:, k] * df/dx_k``.

        Returns
        -------
        (m,) or (m, c) tf.Tensor
        """
        values = self._check_values(values)
        dirs = as_float64(directions, "directions")
        d = self.ndim
        if dirs.shape.rank == 1:
            if dirs.shape[0] != d:
                raise ValueError(
                    f"directions must be (n, {d}) or ({d},), got shape {dirs.shape}"
                )
            dirs = dirs[None, :]
        elif dirs.shape.rank != 2 or dirs.shape[1] != d:
            raise ValueError(
                f"directions must be (n, {d}) or ({d},), got shape {dirs.shape}"
            )
        total = None
        for ax in range(d):
            part = self.make_interpolation_matrix(coordinates, ax).matmul(values)
            w = dirs[:, ax]
            part = part * (w[:, None] if values.shape.rank == 2 else w)
            total = part if total is None else total + part
        return total


class CubicConv1D(_Interpolator):
    """Keys' cubic convolution on a 1-D grid.

    Parameters
    ----------
    grid : sequence of one (n0,) array, a (n0,) array, or an object with ``.grid``
        Evenly spaced, increasing node coordinates, at least 3 of them.

    Notes
    -----
    Keys (1981) with a = -1/2: third-order accurate, C1, and exact for
    quadratics everywhere, the border intervals and last node included,
    thanks to Keys' boundary extrapolation (virtual nodes ``f(-1) = 3 f0 -
    3 f1 + f2`` and likewise past the end). Queries outside the grid are a
    ValueError: cubic convolution is not extrapolated.

    References
    ----------
    R. Keys, "Cubic convolution interpolation for digital image processing",
    IEEE Trans. Acoustics, Speech and Signal Processing 29(6), 1153-1160
    (1981).

    Examples
    --------
    >>> import numpy as np
    >>> axis = np.linspace(0.0, 4.0, 5)
    >>> f = CubicConv1D([axis])
    >>> f.interpolate(axis**2, [0.5, 4.0]).numpy()
    array([ 0.25, 16.  ])
    """

    _ndim = 1


class CubicConv2DSeparable(_Interpolator):
    """Keys' cubic convolution on a 2-D grid, as a product of 1-D stencils.

    Parameters
    ----------
    grid : sequence of two 1-D arrays, or an object with ``.grid``
        Evenly spaced, increasing node coordinates per axis (at least 3).

    Notes
    -----
    The interpolant is the tensor product of :class:`CubicConv1D` along each
    axis, so it reproduces any polynomial of degree 2 in each variable
    (``x**2 * y**2`` included) exactly. Values are in Fortran order, node (i, j)
    at ``i + n0 * j``. The matrix is kept as its two factors.

    Examples
    --------
    >>> import numpy as np
    >>> axis = np.linspace(0.0, 4.0, 5)
    >>> f = CubicConv2DSeparable([axis, axis])
    >>> x, y = np.meshgrid(axis, axis, indexing="ij")
    >>> v = (x * y).ravel(order="F")
    >>> f.interpolate(v, [[0.5, 3.0]]).numpy()
    array([1.5])
    """

    _ndim = 2


class CubicConv3DSeparable(_Interpolator):
    """Keys' cubic convolution on a 3-D grid, as a product of 1-D stencils.

    Parameters
    ----------
    grid : sequence of three 1-D arrays, or an object with ``.grid``
        Evenly spaced, increasing node coordinates per axis (at least 3).

    Notes
    -----
    Values are in Fortran order, node (i, j, k) at ``i + n0 * (j + n1 * k)``.
    The matrix is kept as its three (m, 4) factors, and applied as 16
    gathers of four neighbours along axis 0, so 1e6 queries on a 200^3
    grid take 0.2 GB, not the 1 GB of 64 explicit weights and indices.

    Examples
    --------
    >>> import numpy as np
    >>> axis = np.linspace(0.0, 4.0, 5)
    >>> f = CubicConv3DSeparable([axis, axis, axis])
    >>> x, y, z = np.meshgrid(axis, axis, axis, indexing="ij")
    >>> v = (x + y * z).ravel(order="F")
    >>> f.interpolate(v, [[0.5, 2.0, 1.5]]).numpy()
    array([3.5])
    """

    _ndim = 3


class CubicConv2DFull(_Interpolator):
    """Keys' cubic convolution on a 2-D grid, built as one 16-weight stencil.

    The same interpolant as :class:`CubicConv2DSeparable`, but the matrix
    holds the 16 weights and node indices of each query explicitly, which
    is what a caller that edits or combines weights wants.

    Parameters
    ----------
    grid : sequence of two 1-D arrays, or an object with ``.grid``
        Evenly spaced, increasing node coordinates per axis (at least 3).

    Examples
    --------
    >>> import numpy as np
    >>> axis = np.linspace(0.0, 4.0, 5)
    >>> f = CubicConv2DFull([axis, axis])
    >>> f.make_interpolation_matrix([[0.5, 3.0]]).weights.shape
    TensorShape([1, 16])
    """

    _ndim = 2

    @_no_autograph
    def make_interpolation_matrix(self, coordinates, derivative=-1):
        """Sparse matrix from grid values to values at ``coordinates``.

        Parameters
        ----------
        coordinates : (m, 2) array_like or tf.Tensor, float64
            Query locations, inside the grid.
        derivative : int
            -1 for the value, 0 or 1 for the partial derivative along that
            axis, per coordinate unit.

        Returns
        -------
        interp : InterpolationMatrix
            16 weights and indices per query, node (i, j) at ``i + n0 j``.
        """
        (wx, ix), (wy, iy) = self._stencils(coordinates, derivative)
        n0 = self._size[0]
        w = tf.reshape(wy[:, :, None] * wx[:, None, :], [-1, 16])
        i = tf.reshape(iy[:, :, None] * n0 + ix[:, None, :], [-1, 16])
        return InterpolationMatrix(w, i, self.full_size)


class CubicConvND(_Interpolator):
    """Keys' cubic convolution on a grid of any number of dimensions.

    Parameters
    ----------
    grid : sequence of d 1-D arrays, or an object with ``.grid``
        Evenly spaced, increasing node coordinates per axis (at least 3).

    Notes
    -----
    The same interpolant as the separable classes in 1, 2 and 3 dimensions.
    Its matrix holds the 4^d weights and indices of each query explicitly,
    built by :meth:`InterpolationMatrix.outer_product` of the per-axis
    stencils, so memory grows as ``16 * 4**d`` bytes per query.

    Examples
    --------
    >>> import numpy as np
    >>> axis = np.linspace(0.0, 4.0, 5)
    >>> f = CubicConvND([axis] * 4)
    >>> f.make_interpolation_matrix([[0.5, 1.0, 2.0, 3.5]]).weights.shape
    TensorShape([1, 256])
    """

    @_no_autograph
    def make_interpolation_matrix(self, coordinates, derivative=-1):
        """Sparse matrix from grid values to values at ``coordinates``.

        Parameters
        ----------
        coordinates : (m, d) array_like or tf.Tensor, float64
            Query locations, inside the grid.
        derivative : int
            -1 for the value, else the axis of the partial derivative, per
            coordinate unit.

        Returns
        -------
        interp : InterpolationMatrix
            4^d weights and indices per query.
        """
        stencils = self._stencils(coordinates, derivative)
        mat = InterpolationMatrix(*stencils[0], self._size[0])
        for (w, i), n in zip(stencils[1:], self._size[1:]):
            mat = mat.outer_product(InterpolationMatrix(w, i, n))
        return mat
