"""Keys' cubic convolution on regular grids, as sparse interpolation matrices.

Values on a grid are a flat vector in Fortran order: node (i, j, k) of an
(n0, n1, n2) grid is entry ``i + n0 * (j + n1 * k)``.  The kernel of one
axis is in :mod:`._keys`, the matrices it builds in :mod:`._matrix`; here
are the grids and the interpolator classes.
"""

from __future__ import annotations

from typing import Any

import numpy as np
import tensorflow as tf

from geoml_math._blockwise import check_coordinates, is_dask_array, map_points
from geoml_math._grid import mean_step, uneven_step
from geoml_math._typing import ArrayLike
from geoml_math.interpolate._keys import axis_stencil
from geoml_math.interpolate._matrix import InterpolationMatrix, SeparableMatrix
from geoml_math.tf._tensors import as_float64, finite_checked, is_eager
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


class _Interpolator:
    """Cubic convolution on a regular grid; subclasses fix the dimension."""

    _ndim: int | None = None

    def __init__(self, grid: Any) -> None:
        self._origin, self._step, self._size = _check_grid(grid, self._ndim)
        self.ndim = len(self._size)

    @property
    def shape(self) -> tuple[int, ...]:
        """Nodes per axis, ``(n0, n1, ...)``."""
        return self._size

    @property
    def full_size(self) -> int:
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
            u = tf.debugging.assert_all_finite(u, "coordinates must be finite")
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
            axis_stencil(u[:, ax], n, float(self._step[ax]), ax == derivative)
            for ax, n in enumerate(self._size)
        ]

    @_no_autograph
    def make_interpolation_matrix(
        self, coordinates: ArrayLike | tf.Tensor, derivative: int = -1
    ) -> InterpolationMatrix:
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
        return SeparableMatrix(self._stencils(coordinates, derivative), self._size)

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
    def interpolate(
        self, values: ArrayLike | tf.Tensor, coordinates: ArrayLike | tf.Tensor
    ) -> tf.Tensor:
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
            A NaN or inf node value is not refused (a grid may mark missing
            nodes so): it reaches the queries within two grid steps of that
            node along every axis, whose stencil holds it, and no others.
            For a dask array of coordinates, a lazy dask array of NumPy
            blocks (the values in the graph once; not differentiable).
        """
        if is_dask_array(coordinates):
            # the values checked at the door and put in the graph once, as
            # NumPy; the coordinates checked per block, raised when computed
            vals = values.numpy() if hasattr(values, "numpy") else np.asarray(values)
            vals = np.asarray(self._check_values(vals).numpy(), dtype=np.float64)
            lazy: Any = coordinates
            if self.ndim == 1 and lazy.ndim == 1:
                lazy = lazy[:, None]
            return map_points(
                _interpolate_block,
                check_coordinates(lazy, "coordinates", (self.ndim,)),
                (self, vals),
                dtype=np.float64,
                columns=None if vals.ndim == 1 else vals.shape[1],
                feature="cubic convolution on a dask array",
            )
        values = self._check_values(values)
        return self.make_interpolation_matrix(coordinates).matmul(values)

    @_no_autograph
    def interpolate_gradient(
        self,
        values: ArrayLike | tf.Tensor,
        coordinates: ArrayLike | tf.Tensor,
        directions: ArrayLike | tf.Tensor,
    ) -> tf.Tensor:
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
        dirs = finite_checked(dirs, "directions")
        total = None
        for ax in range(d):
            part = self.make_interpolation_matrix(coordinates, ax).matmul(values)
            w = dirs[:, ax]
            part = part * (w[:, None] if values.shape.rank == 2 else w)
            total = part if total is None else total + part
        return total


def _interpolate_block(payload, block):
    """One NumPy block of a dask array of coordinates, interpolated."""
    interp, values = payload
    return np.asarray(interp.interpolate(values, block).numpy(), dtype=np.float64)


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
    def make_interpolation_matrix(
        self, coordinates: ArrayLike | tf.Tensor, derivative: int = -1
    ) -> InterpolationMatrix:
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
    def make_interpolation_matrix(
        self, coordinates: ArrayLike | tf.Tensor, derivative: int = -1
    ) -> InterpolationMatrix:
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
        (w0, i0), n0 = stencils[0], self._size[0]
        mat = InterpolationMatrix(w0, i0, n0)
        for (w, i), n in zip(stencils[1:], self._size[1:]):
            mat = mat.outer_product(InterpolationMatrix(w, i, n))
        return mat
