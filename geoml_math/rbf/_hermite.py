"""HermiteRBF: the standalone implicit-surface interpolant.

The class holds a fit and answers queries; what it is made of lives beside
it: the constraints it is fitted to (normals, duplicates, off-surface
points, the ``max_error`` choice) in :mod:`~geoml_math.rbf._constraints`, the
dense NumPy / LAPACK solve in :mod:`~geoml_math.rbf._dense`, the traced
evaluation in :mod:`~geoml_math.rbf._tf_system`, the anisotropy in
:mod:`~geoml_math.rbf._transform`, and the contouring in
:mod:`~geoml_math.rbf._contour` and :mod:`~geoml_math.rbf._chunked`.
The module is long because the class's docstrings are its manual (about a
third of the lines); the code is the glue between those modules.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

import numpy as np
import tensorflow as tf
from numpy.typing import ArrayLike, NDArray

from geoml_math._blockwise import check_coordinates, is_dask_array, map_points
from geoml_math._numeric import FLOAT, frame_scale
from geoml_math._validation import as_float, as_int, as_points, as_vector
from geoml_math.rbf import _chunked
from geoml_math.rbf._basis import check_basis
from geoml_math.rbf._constraints import (
    Constraints,
    as_seed,
    greedy_selection,
    merge_duplicates,
    off_surface_offset,
)
from geoml_math.rbf._contour import (
    MAX_CONTOUR_NODES,
    Contour,
    check_node_budget,
    contour_in_one_piece,
    grid_axes,
)
from geoml_math.rbf._dense import assemble, solve_dense, solve_min_norm_drift
from geoml_math.rbf._np_field import CubicField
from geoml_math.rbf._partition import fit_partition
from geoml_math.rbf._tf_system import compiled_field, field_in_chunks
from geoml_math.rbf._transform import Transform

# Grids larger than this many nodes are contoured in blocks by default.
_ONE_PIECE_NODES = 2**22
_DEFAULT_CONTOUR_CHUNK = _chunked.DEFAULT_BLOCK_CELLS

__all__ = ["HermiteRBF"]

_DT = tf.float64
#: Default memory budget of one evaluation chunk, in bytes.
DEFAULT_MEMORY_BUDGET = 256 * 2**20
# Temporaries of (rows x centres) float64 one evaluation chunk holds at once.
_TEMPORARIES = 10
#: The largest dense system matrix a fit may allocate, in bytes.
MAX_SYSTEM_BYTES = 4 * 2**30
#: The constraints of the partition's coarse level (``fit_partition``'s
#: ``coarse``): a dense fit of about this many spread points carries the
#: body's shape away from the data, the patches fit what it leaves.
PARTITION_COARSE = 400

#: The largest dense matrix ``solver="auto"`` solves densely (1 GiB: 11,585
#: unknowns, 2,896 points with normals in 3-D); beyond it, the partition.
AUTO_DENSE_BYTES = 2**30
_SOLVERS = ("auto", "dense", "partition")


class HermiteRBF:
    """A scalar field through scattered points, with their normals as its gradient.

    The implicit surface is its zero level set. A polyharmonic radial basis
    function interpolant with a linear drift and no free parameter. The cubic
    basis takes the normals as gradient constraints (the Hermite form). The
    thin-plate and linear bases are not twice differentiable at the origin, so
    with them each normal becomes two points displaced along it, at offset and
    -offset, carrying those values (the off-surface form). Both give a field
    that is negative behind the normals and positive ahead of them, close to a
    signed distance near the surface.

    Parameters
    ----------
    points : (n, d) array_like
        The observations, d = 2 or 3, on the surface unless values says
        otherwise.
    values : (n,) array_like, optional
        One value per point; zero by default, which is a point on the surface.
    normals : (n, d) array_like, pair of (m, d) array_like, None or False
        The gradient constraints. An (n, d) array aligned with the points,
        rows of NaN where a point carries none; a pair (locations, vectors)
        of (m, d) arrays, for normals measured away from the points; None, to
        derive a unit normal for every point with
        :func:`geoml_math.geometry.point_normals` in the transformed space,
        oriented toward the surface's concavity (so the field is positive
        inside a convex body); or False, to fit values alone. A single normal
        is enough to pin the field. Normals are directions: given vectors are
        rescaled to unit length in the caller's frame (a vector of length 3
        gives the field of the unit one), so none may be zero, and a row is
        either finite or all NaN.
    basis : {"cubic", "thin_plate", "linear"}
        "cubic" (``r**3``, Hermite), "thin_plate" (``r**2 log r``) or "linear" (``r``),
        the last two through off-surface points.
    transform : (d, d) array_like or callable, optional
        Applied before distances are measured, for anisotropy: a matrix
        applied as ``x @ M``, or a callable mapping an (n, d) float64 tensor
        to an (n, d) tensor row by row. Given normals are mapped through the
        inverse transpose of its Jacobian (TensorFlow autodiff for a callable).
    max_error : float, optional
        A value budget, in the units of the field: the centres are then
        chosen greedily until every point is within it.
    offset : float, optional
        Displacement of the off-surface points (thin_plate and linear), in
        the transformed coordinates' units (the caller's without a
        transform); half the median nearest-neighbour spacing by default.
        Positive, finite and at most 1e6 times the points' extent.
    k : int
        Neighbours used to derive normals when none are given.
    seed : int or numpy.random.Generator, optional
        Makes the random start of the max_error selection reproducible.
    memory_budget : int, optional
        Bytes one evaluation chunk may use (default 256 MiB).
    solver : {"auto", "dense", "partition"}
        "dense" solves one system over every constraint (exact, its matrix
        ``8 N**2`` bytes for N unknowns, at most 4 GiB); "partition" blends
        local dense fits over an octree of overlapping patches (see Notes),
        for 1e4-1e6 points; "auto" is dense while the matrix fits in 1 GiB
        (about 2,900 points with normals in 3-D), else the partition.

    Raises
    ------
    ValueError
        When the data cannot pin a field: all values zero with no normal;
        two copies of a point with different values (or two different
        normals); values alone at coplanar (collinear in 2-D) points, where
        the linear drift is undetermined and nothing says how the field
        leaves that plane. A zero-length normal, or one NaN in only some of
        its components, naming the row. Data float64 cannot carry: a NaN or
        inf in points, values, normals or a transform (or a callable
        transform's output), naming the argument and the first bad row;
        points whose span overflows (e.g. -1e308 to 1e308); unit normals
        whose images through a transform overflow times the points' extent;
        an offset beyond 1e6 extents. Coordinates of any
        size the span allows are fine otherwise (1e-310 to 1e307 measured:
        the fit is made in a frame of extent 1 with data scaled to about 1
        by a power of two, so TensorFlow's flushing of subnormal numbers to
        zero never meets its weights).

    Warns
    -----
    GeomlWarning
        When duplicate points are merged; when the centres and off-surface
        points of the thin-plate or linear basis are coplanar (collinear in
        2-D), as with a single point and its normal, so the system is
        singular and its minimum-norm least-squares solution is used; when
        the dense solve fails otherwise and falls back to least squares.

    See Also
    --------
    solve_hermite, field : The functional core, in TensorFlow.
    geoml_math.geometry.point_normals : The derived normals.

    Notes
    -----
    The working frame is ``(transform(points) - mean) / scale``, so the fit
    does not depend on where the origin is: mine-grid coordinates (6e6 m)
    give the same surface as the origin, shifted. The field keeps the units
    of the values: a normal, rescaled to unit length in the caller's frame,
    asks for a unit gradient there. An off-surface point at a working-frame displacement
    ``o`` along a working gradient ``g`` carries ``value +- o |g|``, i.e.
    ``+- offset`` for a unit normal.

    The dense system (n + m d + d + 1 unknowns for the cubic basis) is solved
    with LAPACK's symmetric indefinite solver; if that fails, a warning is
    issued and least squares is used. With ``max_error`` and more than 50
    points, the fit starts from a random subset of ``max(50, n // 10)`` points
    and adds the ``max(1, n // 10)`` worst points over budget each round until
    none is. Kept points carry their aligned normals with them; normals given
    as a (locations, vectors) pair are always kept. For the off-surface
    bases, a pair's locations are taken as lying on the surface (value 0).
    Exact duplicate points with equal values (and equal normals where both
    copies have one) are merged with a warning; a NaN normal row is no
    normal, so a copy without one merges with a copy that has one, and the
    normal is kept.

    With the thin-plate and linear bases the drift ``[1, x, y(, z)]`` is
    pinned by the centres and off-surface points alone, which can all lie in
    one plane (a single point with its normal: a line along it). The system
    is then singular; the fit warns and takes its minimum-norm least-squares
    solution, solved on the drift terms the centres do determine, so the
    drift has no slope in the directions the data leave open: one point with
    a normal gives a field that is zero at the point and increases along the
    normal.

    ``solver="partition"`` is two levels (Ohtake et al. 2003): a dense fit
    of about 400 constraints spread over the data carries the body's shape,
    and an octree of overlapping patches of at most 1,000 constraints fits
    what it leaves, the patches fitted in parallel processes (on Dask with
    an active Client) and joined by C2 weights, so that the field and its
    gradient are continuous. It passes through the points, and is the dense
    field (1e3-2e3 points with normals on a torus at mine-grid coordinates)
    to 7e-5 of the extent at 0.05 of the extent from the data and 2e-4 at
    0.1 (the patches alone: 3e-3 and 2e-2), of the same sign
    (:mod:`geoml_math.rbf._partition`). 1e5 points with normals fit in
    about 15 s (25 s of CPU) on two cores and 1.6 GB, 1e6 in about 220 s
    of CPU and 2.5 GB. The
    cubic field is evaluated in NumPy (:mod:`geoml_math.rbf._np_field`), the
    others in TensorFlow.

    References
    ----------
    Ohtake, Y., Belyaev, A., Alexa, M., Turk, G. and Seidel, H.-P. (2003).
    Multi-level partition of unity implicits. ACM Transactions on Graphics
    22(3), 463-470.

    Carr, J. C., et al. (2001). Reconstruction and representation of 3D
    objects with radial basis functions. SIGGRAPH 2001, 67-76.

    Macedo, I., Gois, J. P. and Velho, L. (2011). Hermite radial basis
    functions implicits. Computer Graphics Forum 30(1), 27-42.

    Hillier, M. J., et al. (2014). Three-dimensional modelling of geological
    surfaces using generalized interpolation with radial basis functions.
    Mathematical Geosciences 46, 931-953.

    Examples
    --------
    A plane through three points, with one normal pinning the sign:

    >>> import numpy as np
    >>> pts = np.array([[0.0, 0, 0], [1, 0, 0], [0, 1, 0]])
    >>> normals = (np.array([[0.0, 0, 0]]), np.array([[0.0, 0, 1]]))
    >>> rbf = HermiteRBF(pts, normals=normals)
    >>> value, gradient = rbf.evaluate([[0.3, 0.3, 2.0]])
    >>> round(float(value[0]), 9), (np.round(gradient[0], 9) + 0.0).tolist()
    (2.0, [0.0, 0.0, 1.0])
    >>> rbf.kept.tolist()
    [0, 1, 2]
    """

    def __init__(
        self,
        points: ArrayLike,
        values: ArrayLike | None = None,
        normals: ArrayLike | tuple[ArrayLike, ArrayLike] | bool | None = None,
        basis: str = "cubic",
        transform: ArrayLike | Callable[[Any], Any] | None = None,
        max_error: float | None = None,
        offset: float | None = None,
        k: int = 12,
        *,
        seed: int | np.random.Generator | None = None,
        memory_budget: int = DEFAULT_MEMORY_BUDGET,
        solver: str = "auto",
    ) -> None:
        pts = as_points(points, "points", dims=(2, 3), min_rows=1)
        n, d = pts.shape
        self._d = d
        if values is None:
            vals = np.zeros(n)
        else:
            vals = as_vector(values, "values", size=n)
        self._basis = check_basis(basis)
        k = as_int(k, "k", minimum=1)
        if max_error is not None:
            max_error = as_float(max_error, "max_error", nonnegative=True)
        self._budget = as_int(memory_budget, "memory_budget", minimum=1)
        if not isinstance(solver, str) or solver not in _SOLVERS:
            listed = ", ".join(repr(x) for x in _SOLVERS)
            raise ValueError(f"solver must be one of {listed}, got {solver!r}")
        self._solver = solver
        self._pu = None
        rng = as_seed(seed)
        self._tr = Transform(transform, d)
        # the points, values and normals in the working frame
        self._data = data = Constraints(pts, vals, normals, self._tr, k)
        self._mean = data.mean
        self._scale = data.scale
        if self._basis != "cubic" and len(data.wloc):
            data.offset = off_surface_offset(offset, data.wpts, data.scale)
        data.unique = merge_duplicates(data)
        # the fit: every point kept, or the greedy choice under max_error
        if max_error is None or n <= 50:
            kept = data.unique
            self._fit(kept)
            self._residuals = self._point_residuals()
        else:
            kept, self._residuals = greedy_selection(
                data, max_error, rng, self._fit, self._point_residuals
            )
        self._kept = kept
        self._max_residual = float(np.abs(self._residuals).max()) if n else 0.0

    # --------------------------------------------------------------------- fit
    def _fit(self, kept):
        """Solve for the weights of the points kept (indices into the points)."""
        centres, values, gcentres, grads, gsel, drift_basis = self._data.system(
            kept, self._basis
        )
        d = self._d
        size = len(centres) + (0 if grads is None else grads.size) + d + 1
        partition = self._solver == "partition" or (
            self._solver == "auto" and 8.0 * size * size > AUTO_DENSE_BYTES
        )
        if not partition and 8.0 * size * size > MAX_SYSTEM_BYTES:
            raise ValueError(
                f"the dense system would have {size} unknowns and need "
                f"{8.0 * size * size / 2**30:.1f} GiB (limit "
                f"{MAX_SYSTEM_BYTES / 2**30:.0f} GiB): fit fewer points or normals, "
                "use max_error on a smaller set, or solver='partition'"
            )
        b = np.concatenate(
            [
                values,
                np.zeros(0) if grads is None else grads.reshape(-1),
                np.zeros(d + 1),
            ]
        )
        # data of size ~1, exactly (a power of two): weights of tiny or huge
        # values stay normal numbers, which TensorFlow does not flush to zero
        unit = frame_scale(float(np.abs(b).max()), 0)
        self._vscale = 1.0 / unit
        b = b * unit
        self._centres, self._gcentres, self._gsel = centres, gcentres, gsel
        self._same = gcentres is not None and np.array_equal(gcentres, centres)
        self._residuals = None
        if partition:  # local fits, each with its own drift (see Notes)
            self._pu = fit_partition(
                centres,
                b[: len(centres)],
                gcentres,
                None if grads is None else b[len(centres) : -(d + 1)].reshape(-1, d),
                self._basis,
                coarse=PARTITION_COARSE,
            )
            self._alpha = self._beta = self._drift = self._tf = self._np = None
            return
        self._pu = None
        if drift_basis is None:
            x = solve_dense(
                lambda: assemble(centres, gcentres, self._basis),
                b,
                what="the HermiteRBF system",
            )
        else:
            x = solve_min_norm_drift(
                lambda: assemble(centres, gcentres, self._basis),
                b,
                drift_basis,
                what="the HermiteRBF system",
            )
        n_c = len(centres)
        self._alpha = x[:n_c]
        self._beta = (
            None if gcentres is None else x[n_c : n_c + gcentres.size].reshape(-1, d)
        )
        self._drift = x[-(d + 1) :]
        self._np = (
            CubicField(
                centres, self._alpha, gcentres, self._beta, self._drift, self._same
            )
            if self._basis == "cubic"
            else None
        )
        self._tf = (
            tf.constant(self._centres, _DT),
            tf.constant(self._alpha, _DT),
            None if gcentres is None else tf.constant(gcentres, _DT),
            None if gcentres is None else tf.constant(self._beta, _DT),
            tf.constant(self._drift, _DT),
        )
        if not np.isfinite(x).all():
            raise ValueError(
                "the HermiteRBF system gave non-finite weights (its matrix is "
                "singular beyond what least squares repairs)"
            )

    def _point_residuals(self):
        value, _ = self._eval_working(self._data.wpts, need_gradient=False)
        return value - self._data.values

    # ------------------------------------------------------------- evaluation
    def _rows_per_chunk(self, budget=None):
        budget = (
            self._budget
            if budget is None
            else as_int(budget, "memory_budget", minimum=1)
        )
        cols = len(self._centres) + (
            0 if self._gcentres is None else len(self._gcentres)
        )
        return max(1, int(budget // (8 * _TEMPORARIES * max(cols, 1))))

    def _eval_working(self, w, need_gradient=True, memory_budget=None):
        """Value (q,) and working-frame gradient (q, d) at working points."""
        if self._pu is not None:
            value, grad = self._pu.evaluate_with_gradient(w, need_gradient)
        else:
            value, grad = self._eval_dense(w, need_gradient, memory_budget)
        value *= self._vscale
        if need_gradient:
            grad *= self._vscale
        bad = ~np.isfinite(value)
        if need_gradient:
            bad |= ~np.isfinite(grad).all(axis=1)
        if bad.any():
            row = int(np.flatnonzero(bad)[0])
            raise ValueError(
                f"x row {row} is {np.abs(w[row]).max():.3g} data extents from "
                "the data: the field overflows float64 that far out"
            )
        return value, grad

    def _eval_dense(self, w, need_gradient, memory_budget):
        """The dense fit's value and gradient: NumPy (cubic, in slabs far
        below any budget) or the traced field, ``memory_budget`` a chunk."""
        if self._np is not None:
            return self._np.in_threads(w, need_gradient)
        has_grad = "same" if self._same else self._gcentres is not None
        fn = compiled_field(self._basis, has_grad, need_gradient, self._d)
        return field_in_chunks(
            fn, w, self._tf, self._rows_per_chunk(memory_budget), need_gradient
        )

    def _working(self, x):
        """x checked, (q, d) float64, and in the working frame."""
        x = as_points(x, "x", dims=(self._d,))
        return x, (self._tr.forward(x) - self._mean) / self._scale

    def to_working(self, x: ArrayLike) -> tf.Tensor:
        """Coordinates of the caller's frame into the fitted frame, as a tensor.

        Parameters
        ----------
        x : (q, d) array_like

        Returns
        -------
        w : (q, d) float64 tensor
            What :func:`solve_hermite` and :func:`field` take.
        """
        return tf.constant(self._working(x)[1], _DT)

    def evaluate(
        self, x: ArrayLike, *, memory_budget: int | None = None
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]]:
        """The field and its gradient at x, in the original coordinates.

        Parameters
        ----------
        x : (q, d) array_like
        memory_budget : int, optional
            Bytes per evaluation chunk; the instance's by default.

        Returns
        -------
        value : (q,) ndarray
        gradient : (q, d) ndarray

        Raises
        ------
        ValueError
            For a NaN or inf in x, naming its first bad row; for a point so
            far from the data (about 1e100 extents with the cubic basis) that
            the field overflows float64 there, naming its row.
        """
        if is_dask_array(x):  # lazy dask arrays back, block by block
            return self._map_blocks(x, "evaluate", memory_budget)
        x, w = self._working(x)
        value, gw = self._eval_working(w, True, memory_budget)
        gt = gw / self._scale  # per unit of the transformed frame
        return value, self._tr.covector_out(x, gt)

    def gradient(
        self, x: ArrayLike, *, memory_budget: int | None = None
    ) -> NDArray[np.float64]:
        """The field's gradient at x, (q, d), in the original coordinates."""
        if is_dask_array(x):
            return self._map_blocks(x, "gradient", memory_budget)
        return self.evaluate(x, memory_budget=memory_budget)[1]

    def __call__(
        self, x: ArrayLike, *, memory_budget: int | None = None
    ) -> NDArray[np.float64]:
        """The field's value at x, (q,)."""
        if is_dask_array(x):
            return self._map_blocks(x, "value", memory_budget)
        _, w = self._working(x)
        return self._eval_working(w, False, memory_budget)[0]

    def _map_blocks(self, x, what, memory_budget):
        """``what`` ("value", "gradient" or "evaluate") over a dask array of x.

        Lazy float64 dask arrays, chunked along the rows as x: the model
        enters the graph once, and each block is answered by the NumPy path
        (:func:`_block`), value and gradient in one pass for "evaluate".
        """
        query = check_coordinates(x, "x", (self._d,))
        columns = {"value": None, "gradient": self._d, "evaluate": self._d + 1}[what]
        out = map_points(
            _block,
            query,
            (self, what, memory_budget),
            dtype=FLOAT,
            columns=columns,
            feature="HermiteRBF on a dask array",
        )
        return (out[:, 0], out[:, 1:]) if what == "evaluate" else out

    # ------------------------------------------------------------- properties
    @property
    def n_centres(self) -> int:
        """How many points carry the field."""
        return int(len(self._kept))

    @property
    def kept(self) -> NDArray[np.int64]:
        """Indices of the points that carry the field, into the points given.

        Sorted and unique: all of them without max_error (less merged
        duplicates), the greedy choice with it.
        """
        return self._kept.copy()

    @property
    def max_residual(self) -> float:
        """The largest value residual over all points after the fit."""
        if self._residuals is None:
            self._residuals = self._point_residuals()
            self._max_residual = float(np.abs(self._residuals).max())
        return self._max_residual

    @property
    def gradient_points(self) -> NDArray[np.float64]:
        """Where the gradient constraints sit, (m, d) in the caller's frame."""
        return self._data.gloc[self._gsel].copy()

    @property
    def working_gradients(
        self,
    ) -> tuple[NDArray[np.float64], NDArray[np.float64]] | None:
        """The gradient constraints in the fitted frame, a pair of (m, d), or None."""
        if len(self._gsel) == 0:
            return None
        return self._data.wloc[self._gsel].copy(), self._data.wgrad[self._gsel].copy()

    @property
    def scale(self) -> float:
        """The factor a gradient in the fitted frame is divided by to be one in
        the caller's (transformed) frame."""
        return self._scale

    # ---------------------------------------------------------------- contour
    def contour(
        self,
        grid: Any,
        name: str = "implicit",
        *,
        chunk: int | tuple[int, int, int] | None = None,
        max_nodes: int = MAX_CONTOUR_NODES,
    ) -> Contour | list[NDArray[np.float64]]:
        """The zero level set of the field over a grid, as a mesh.

        Parameters
        ----------
        grid : sequence of d 1-D array_like, or an object with ``.grid``
            Evenly spaced axes; the field is evaluated at their nodes.
        name : str
            The variable's name, carried on the result.
        chunk : int or (3,) ints, optional
            In 3-D, evaluate the field and run marching cubes block by block,
            ``chunk`` cells a side, blocks overlapping by one node, so the
            grid never has to fit in memory; the pieces weld into the same
            surface as one piece gives. By default grids of more than
            ``2**22`` nodes are done in blocks of 128 cells, smaller ones in
            one piece. At most 65536 blocks. With the partition solver each
            block asks only the patches whose supports reach it.
        max_nodes : int
            The work budget, in field evaluations: a grid of more nodes is a
            ValueError saying how many it has. ``2**27`` by default (a
            ``512**3`` grid; a 2-D grid, done in one piece, takes about 40
            bytes a node); pass a larger number to ask for more.

        Returns
        -------
        Contour or list of (k, 2) ndarray
            In 3-D, a named tuple ``(points, triangles, normals, closed,
            name)``: marching cubes at zero (scikit-image), its bitwise-equal
            vertices merged (it repeats one wherever the surface passes
            through a grid node), mapped to the caller's coordinates, then
            :func:`~geoml_math.geometry.drop_degenerate_faces` and
            :func:`~geoml_math.geometry.split_touching_edges`. Triangles are
            wound so that their normals point toward increasing field (along
            the given normals): a body fitted with outward normals has a
            positive signed volume, one with derived (concave) normals, whose
            field is positive inside, a negative one. ``normals`` are the
            field's unit gradients at the vertices; ``closed`` is True when no
            edge is open. In 2-D, the zero contour lines, each a (k, 2) array
            of caller coordinates (closed lines repeat their first point).
        """
        if not isinstance(name, str):
            raise TypeError(f"name must be a string, got {type(name).__name__}")
        ax = grid_axes(grid, self._d)
        n_nodes = check_node_budget(ax, max_nodes)
        if self._d == 3:
            if chunk is None and n_nodes > _ONE_PIECE_NODES:
                chunk = _DEFAULT_CONTOUR_CHUNK
            if chunk is not None:
                return _chunked.chunked_contour(
                    self, ax, chunk=chunk, name=name, max_nodes=max_nodes
                )
        return contour_in_one_piece(self, self.gradient, ax, name)

    def __repr__(self) -> str:
        return (
            f"HermiteRBF(n={len(self._data.points)}, d={self._d}, "
            f"basis={self._basis!r}, n_centres={self.n_centres})"
        )


def _block(payload, block):
    """One dask block of HermiteRBF._map_blocks: the NumPy method on it."""
    model, what, budget = payload
    if what == "value":
        return model(block, memory_budget=budget)
    value, gradient = model.evaluate(block, memory_budget=budget)
    if what == "gradient":
        return gradient
    return np.concatenate([value[:, None], gradient], axis=1)
