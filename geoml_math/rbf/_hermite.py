"""HermiteRBF: the standalone implicit-surface interpolant."""

from __future__ import annotations

import collections
import numbers
import warnings

import numpy as np
import tensorflow as tf

from geoml_math import _dask
from geoml_math._validation import as_float, as_int, as_points, as_vector
from geoml_math._warnings import GeomlWarning
from geoml_math.rbf._system import (
    _assemble,
    _check_basis,
    _field,
    _solve_dense,
    _solve_min_norm_drift,
)

# Grids larger than this many nodes are contoured in blocks by default.
_ONE_PIECE_NODES = 2**22
_DEFAULT_CONTOUR_CHUNK = 128

__all__ = ["HermiteRBF", "Contour"]

_DT = tf.float64
#: Default memory budget of one evaluation chunk, in bytes.
DEFAULT_MEMORY_BUDGET = 256 * 2**20
# Temporaries of (rows x centres) float64 one evaluation chunk holds at once.
_TEMPORARIES = 10
#: The largest dense system matrix a fit may allocate, in bytes.
MAX_SYSTEM_BYTES = 4 * 2**30

Contour = collections.namedtuple(
    "Contour", ["points", "triangles", "normals", "closed", "name"]
)
Contour.__doc__ = """The zero level set of a HermiteRBF over a grid.

points : (v, 3) ndarray of float64, in the caller's coordinates.
triangles : (t, 3) ndarray of int64, wound so that each triangle's normal
    (right-hand rule) points toward increasing field.
normals : (v, 3) ndarray of float64, the field's unit gradient at the points.
closed : bool, True when no edge is open (a solid), else a surface.
name : str, the variable's name.
"""


class _Transform:
    """The coordinates' map into the transformed space, and its Jacobian."""

    def __init__(self, transform, d):
        self.matrix = None
        self.func = None
        if transform is None:
            self.matrix = np.eye(d)
            self.identity = True
            return
        self.identity = False
        if callable(transform):
            self.func = transform
            return
        m = np.asarray(transform)
        if m.dtype == object or not np.issubdtype(m.dtype, np.number):
            raise TypeError(
                "transform must be a (d, d) matrix or a callable, got "
                f"{type(transform).__name__}"
            )
        if m.shape != (d, d):
            raise ValueError(
                f"transform must be a ({d}, {d}) matrix for {d}-D points, got "
                f"shape {m.shape}"
            )
        m = m.astype(np.float64)
        if not np.isfinite(m).all():
            raise ValueError("transform must be finite")
        if abs(np.linalg.det(m)) <= 1e-12 * max(np.abs(m).max(), 1e-300) ** d:
            raise ValueError(
                "transform is singular: it flattens space, so distances in it "
                "cannot separate the points"
            )
        self.matrix = m
        self.inv_t = np.linalg.inv(m).T

    def forward(self, x):
        """Transformed coordinates, (n, d) ndarray."""
        if self.func is None:
            return x if self.identity else x @ self.matrix
        y = self.func(tf.constant(x, _DT))
        y = np.asarray(y.numpy() if hasattr(y, "numpy") else y, dtype=np.float64)
        if y.shape != x.shape:
            raise ValueError(
                f"transform must map (n, d) to (n, d), mapped {x.shape} to {y.shape}"
            )
        return y

    def covector_in(self, x, vectors):
        """Caller-frame gradients at x into the transformed space: J^-T v."""
        if self.func is None:
            return vectors if self.identity else vectors @ self.inv_t
        xt = tf.constant(x, _DT)
        with tf.GradientTape() as tape:
            tape.watch(xt)
            y = self.func(xt)
        jac = tape.batch_jacobian(y, xt).numpy()  # (m, d, d): J[k, i, j] = dy_i/dx_j
        jt = np.transpose(jac, (0, 2, 1))
        return np.linalg.solve(jt, vectors[:, :, None])[:, :, 0]


def _as_seed(seed):
    if isinstance(seed, np.random.Generator):
        return seed
    if seed is None or (
        isinstance(seed, numbers.Integral) and not isinstance(seed, bool)
    ):
        return np.random.default_rng(seed)
    raise TypeError(f"seed must be an int, a numpy Generator or None, got {seed!r}")


def _is_pair(normals):
    if isinstance(normals, (tuple, list)) and len(normals) == 2:
        shapes = [np.ndim(part) for part in normals]
        return shapes == [2, 2]
    return False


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
        is enough to pin the field.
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
    k : int
        Neighbours used to derive normals when none are given.
    seed : int or numpy.random.Generator, optional
        Makes the random start of the max_error selection reproducible.
    memory_budget : int, optional
        Bytes one evaluation chunk may use (default 256 MiB).

    Raises
    ------
    ValueError
        When the data cannot pin a field: all values zero with no normal;
        two copies of a point with different values (or two different
        normals); values alone at coplanar (collinear in 2-D) points, where
        the linear drift is undetermined and nothing says how the field
        leaves that plane.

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
    of the values: a unit normal in the caller's frame asks for a unit
    gradient there. An off-surface point at a working-frame displacement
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

    References
    ----------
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
        points,
        values=None,
        normals=None,
        basis="cubic",
        transform=None,
        max_error=None,
        offset=None,
        k=12,
        *,
        seed=None,
        memory_budget=DEFAULT_MEMORY_BUDGET,
    ):
        pts = as_points(points, "points", dims=(2, 3), min_rows=1)
        n, d = pts.shape
        self._d = d
        if values is None:
            vals = np.zeros(n)
        else:
            vals = as_vector(values, "values", size=n)
        self._basis = _check_basis(basis)
        k = as_int(k, "k", minimum=1)
        if max_error is not None:
            max_error = as_float(max_error, "max_error", nonnegative=True)
        self._budget = as_int(memory_budget, "memory_budget", minimum=1)
        rng = _as_seed(seed)
        self._tr = _Transform(transform, d)

        tpts = self._tr.forward(pts)
        # ---- normals, in the caller's frame first -------------------------
        owner = None  # gradient row -> point index (aligned forms), else None
        gloc = np.zeros((0, d))
        gvec_t = np.zeros((0, d))  # in the transformed frame
        derived = False
        if normals is None:
            from geoml_math.geometry import point_normals

            derived = True
            gloc = pts
            gvec_t = np.asarray(point_normals(tpts, k=k, orient="concave"), float)
            owner = np.arange(n)
        elif normals is False:
            pass
        elif _is_pair(normals):
            gloc = as_points(normals[0], "normals[0] (locations)", dims=(d,))
            vec = as_points(normals[1], "normals[1] (vectors)", dims=(d,))
            if vec.shape != gloc.shape:
                raise ValueError(
                    "normals as a pair needs locations and vectors of one shape, "
                    f"got {gloc.shape} and {vec.shape}"
                )
            gvec_t = self._tr.covector_in(gloc, vec) if len(gloc) else vec
        elif normals is True:
            raise TypeError("normals must be an array, a pair, None or False, got True")
        else:
            arr = np.asarray(normals)
            if arr.dtype == object or not np.issubdtype(arr.dtype, np.number):
                raise TypeError(
                    f"normals must hold numbers, got {type(normals).__name__}"
                )
            if arr.shape != (n, d):
                raise ValueError(
                    f"normals must be aligned with points, ({n}, {d}), or a pair "
                    f"(locations, vectors); got shape {arr.shape}"
                )
            arr = arr.astype(np.float64)
            nan = np.isnan(arr)
            part = nan.any(axis=1) & ~nan.all(axis=1)
            if part.any():
                raise ValueError(
                    f"normals row {int(np.flatnonzero(part)[0])} is partly NaN: a "
                    "row is either a vector or all NaN (no normal there)"
                )
            if not np.isfinite(arr[~nan.any(axis=1)]).all():
                raise ValueError("normals must be finite where they are not NaN")
            owner = np.flatnonzero(~nan.any(axis=1))
            gloc = pts[owner]
            gvec_t = (
                self._tr.covector_in(gloc, arr[owner]) if len(owner) else arr[owner]
            )

        # ---- working frame ----------------------------------------------------
        mean = tpts.mean(axis=0)
        scale = float(np.ptp(tpts, axis=0).max())
        if derived:
            tloc = tpts
        elif owner is not None:
            tloc = tpts[owner]
        else:
            tloc = self._tr.forward(gloc) if len(gloc) else np.zeros((0, d))
        if scale == 0.0 and len(tloc):
            scale = float(np.ptp(np.vstack([tpts, tloc]), axis=0).max())
        if scale == 0.0:
            scale = 1.0
        self._mean = mean
        self._scale = scale
        wpts = (tpts - mean) / scale
        wloc = (tloc - mean) / scale
        wgrad = gvec_t * scale  # d/dw = scale * d/dT

        self._points = pts
        self._values = vals
        self._gloc_caller = gloc
        self._wloc_all = wloc
        self._wgrad_all = wgrad
        self._owner = owner
        self._wpts = wpts

        # ---- off-surface offset ----------------------------------------------
        self._offset_w = None
        if self._basis != "cubic" and len(wloc):
            if offset is None:
                from scipy.spatial import cKDTree

                if n > 1:
                    dist, _ = cKDTree(wpts).query(wpts, k=2)
                    spacing = dist[:, 1][dist[:, 1] > 0]
                    med = float(np.median(spacing)) if spacing.size else 0.0
                else:
                    med = 0.0
                if med == 0.0:
                    med = 0.01
                self._offset_w = 0.5 * med
            else:
                self._offset_w = as_float(offset, "offset", positive=True) / scale

        # ---- the fit ---------------------------------------------------------
        self._duplicates_checked(wpts, vals)
        if max_error is None or n <= 50:
            kept = self._unique
            self._fit(kept)
            self._residuals = self._point_residuals()
        else:
            kept = self._greedy(max_error, rng)
        self._kept = kept
        self._max_residual = float(np.abs(self._residuals).max()) if n else 0.0

    # ------------------------------------------------------------------ checks
    def _duplicates_checked(self, wpts, vals):
        """Merge exact duplicate points; refuse conflicting ones.

        Copies of a point (within 1e-12 of the working frame) must carry
        equal values and, where more than one carries a normal, equal
        normals: a NaN normal row is no normal, so it is compatible with any.
        Each group of copies keeps one point, the first with a normal if any
        copy has one (so the normal is kept), else the first.
        """
        from scipy.sparse import coo_matrix
        from scipy.sparse.csgraph import connected_components
        from scipy.spatial import cKDTree

        n = len(wpts)
        unique = np.ones(n, dtype=bool)
        tol = 1e-12
        pairs = cKDTree(wpts).query_pairs(tol, output_type="ndarray")
        if len(pairs):
            vscale = max(float(np.abs(vals).max()), self._scale) * 1e-12
            i, j = pairs.min(axis=1), pairs.max(axis=1)
            conflict = np.abs(vals[i] - vals[j]) > vscale
            row = np.full(n, -1)
            if self._owner is not None and len(self._owner):
                row[self._owner] = np.arange(len(self._owner))
                gi, gj = row[i], row[j]
                has = (gi >= 0) & (gj >= 0)  # both carry a normal: compare
                diff = np.zeros(len(i), dtype=bool)
                diff[has] = (
                    np.abs(self._wgrad_all[gi[has]] - self._wgrad_all[gj[has]]).max(
                        axis=1
                    )
                    > 1e-12 * self._scale
                )
                conflict |= diff
            if conflict.any():
                a, b = int(i[conflict][0]), int(j[conflict][0])
                raise ValueError(
                    f"points {a} and {b} are duplicates (the same place) with "
                    f"different values ({vals[a]!r} and {vals[b]!r}) or normals: "
                    "no field passes through both, so the system is singular; "
                    "remove or average one of them"
                )
            graph = coo_matrix((np.ones(len(i)), (i, j)), shape=(n, n))
            _, label = connected_components(graph, directed=False)
            # one point per group: the first with a normal, else the first
            key = np.where(row >= 0, 0, 1) * n + np.arange(n)
            order = np.lexsort((key, label))
            first = np.ones(n, dtype=bool)
            first[1:] = label[order[1:]] != label[order[:-1]]
            unique[:] = False
            unique[order[first]] = True
            dropped = np.flatnonzero(~unique)
            warnings.warn(
                f"{len(dropped)} duplicate points (e.g. {int(i[0])} and "
                f"{int(j[0])}) carry equal values and compatible normals; one "
                "copy of each is kept (one with a normal where a copy has one) "
                "and the others are ignored",
                GeomlWarning,
                stacklevel=3,
            )
        self._unique = np.flatnonzero(unique)

    def _constraints(self, kept):
        """Centres, values and gradient constraints for the points kept."""
        wc = self._wpts[kept]
        vc = self._values[kept]
        if self._owner is None:
            gsel = np.arange(len(self._wloc_all))
        else:
            keep_mask = np.zeros(len(self._points), dtype=bool)
            keep_mask[kept] = True
            gsel = np.flatnonzero(keep_mask[self._owner])
        wl = self._wloc_all[gsel]
        wg = self._wgrad_all[gsel]
        if self._owner is None:
            base = np.zeros(len(gsel))
        else:
            base = self._values[self._owner[gsel]]
        return wc, vc, wl, wg, base, gsel

    def _fit(self, kept):
        wc, vc, wl, wg, base, gsel = self._constraints(kept)
        d = self._d
        if not np.any(vc) and not np.any(wg):
            raise ValueError(
                "all values are zero and there are no (non-zero) normals: the "
                "zero field fits that data, so there is no surface to find; give "
                "normals (or normals=None to derive them), or values that differ"
            )
        if self._basis == "cubic":
            centres, values = wc, vc
            gcentres = wl if len(wl) else None
            grads = wg if len(wl) else None
        else:
            gcentres = grads = None
            if len(wl):
                mag = np.linalg.norm(wg, axis=1)
                ok = mag > 0
                unit = np.zeros_like(wg)
                unit[ok] = wg[ok] / mag[ok, None]
                o = self._offset_w
                plus = wl[ok] + o * unit[ok]
                minus = wl[ok] - o * unit[ok]
                dv = o * mag[ok]
                centres = np.vstack([wc, plus, minus])
                values = np.concatenate([vc, base[ok] + dv, base[ok] - dv])
            else:
                centres, values = wc, vc
        drift_basis = None  # (d + 1, r) orthonormal columns when rank-deficient
        if gcentres is None:
            p = np.hstack([np.ones((len(centres), 1)), centres])
            _, sv, vt = np.linalg.svd(p, full_matrices=False)
            rank = int((sv > 1e-10 * max(1.0, np.abs(p).max())).sum())
            if rank < d + 1:
                shape = "collinear" if d == 2 else "coplanar"
                where = "line" if d == 2 else "plane"
                off_surface = len(centres) > len(vc)  # points from normals
                if not off_surface:
                    raise ValueError(
                        f"the centres are {shape} (drift matrix [1, x, ...] has "
                        f"rank {rank} < {d + 1}), so the linear drift is "
                        "undetermined and the system singular: with values "
                        f"alone nothing says how the field leaves that {where}; "
                        f"add points off that {where}, or normals"
                    )
                warnings.warn(
                    f"the centres and off-surface points are {shape} (drift "
                    f"matrix [1, x, ...] has rank {rank} < {d + 1}): the linear "
                    "drift across them is undetermined, so the system is "
                    "singular; falling back to least squares, the minimum-norm "
                    "solution, whose drift has no slope in the directions the "
                    "data leave open",
                    GeomlWarning,
                    stacklevel=3,
                )
                drift_basis = vt[:rank].T
        size = len(centres) + (0 if grads is None else grads.size) + d + 1
        if 8.0 * size * size > MAX_SYSTEM_BYTES:
            raise ValueError(
                f"the dense system would have {size} unknowns and need "
                f"{8.0 * size * size / 2**30:.1f} GiB (limit "
                f"{MAX_SYSTEM_BYTES / 2**30:.0f} GiB): fit fewer points or normals, "
                "or use max_error on a smaller set"
            )
        b = np.concatenate(
            [
                values,
                np.zeros(0) if grads is None else grads.reshape(-1),
                np.zeros(d + 1),
            ]
        )
        if drift_basis is None:
            x = _solve_dense(
                lambda: _assemble(centres, gcentres, self._basis),
                b,
                what="the HermiteRBF system",
            )
        else:
            x = _solve_min_norm_drift(
                lambda: _assemble(centres, gcentres, self._basis),
                b,
                drift_basis,
                what="the HermiteRBF system",
            )
        n_c = len(centres)
        self._centres = centres
        self._alpha = x[:n_c]
        self._gcentres = gcentres
        self._beta = (
            None if gcentres is None else x[n_c : n_c + gcentres.size].reshape(-1, d)
        )
        self._drift = x[-(d + 1) :]
        self._gsel = gsel
        self._same = gcentres is not None and np.array_equal(gcentres, centres)
        self._tf = (
            tf.constant(self._centres, _DT),
            tf.constant(self._alpha, _DT),
            None if gcentres is None else tf.constant(gcentres, _DT),
            None if gcentres is None else tf.constant(self._beta, _DT),
            tf.constant(self._drift, _DT),
        )
        if not np.isfinite(x).all():
            raise ValueError("the HermiteRBF system gave non-finite weights")
        self._residuals = None

    def _point_residuals(self):
        value, _ = self._eval_working(self._wpts, need_gradient=False)
        return value - self._values

    def _greedy(self, max_error, rng):
        n = len(self._points)
        pool = self._unique
        start = min(max(50, n // 10), len(pool))
        step = max(1, n // 10)
        kept = np.sort(rng.choice(pool, size=start, replace=False))
        # the random start must pin the field: add the first point that can
        vk = self._values[kept]
        has_grad = (
            self._owner is None
            and len(self._wloc_all)
            or (self._owner is not None and np.isin(kept, self._owner).any())
        )
        if not np.any(vk) and not has_grad:
            cand = np.flatnonzero(self._values != 0)
            if self._owner is not None and len(self._owner):
                cand = np.union1d(cand, self._owner)
            cand = np.intersect1d(cand, pool)
            if cand.size:
                kept = np.union1d(kept, cand[:1])
        in_pool = np.zeros(n, dtype=bool)
        in_pool[pool] = True
        while True:
            self._fit(kept)
            res = self._point_residuals()
            self._residuals = res
            over = (np.abs(res) > max_error) & in_pool
            over[kept] = False
            if not over.any():
                return kept
            idx = np.flatnonzero(over)
            worst = idx[np.argsort(-np.abs(res[idx]), kind="stable")[:step]]
            kept = np.union1d(kept, worst)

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
        rows = self._rows_per_chunk(memory_budget)
        q = len(w)
        value = np.empty(q)
        grad = np.empty((q, self._d)) if need_gradient else None
        fn = _compiled(
            self._basis,
            "same" if self._same else self._gcentres is not None,
            need_gradient,
            self._d,
        )
        for s in range(0, q, rows):
            v, g = fn(tf.constant(w[s : s + rows], _DT), *self._tf)
            value[s : s + rows] = v.numpy()
            if need_gradient:
                grad[s : s + rows] = g.numpy()
        return value, grad

    def _check_x(self, x):
        return as_points(x, "x", dims=(self._d,))

    def to_working(self, x):
        """Coordinates of the caller's frame into the fitted frame, as a tensor.

        Parameters
        ----------
        x : (q, d) array_like

        Returns
        -------
        w : (q, d) float64 tensor
            What :func:`solve_hermite` and :func:`field` take.
        """
        x = self._check_x(x)
        return tf.constant((self._tr.forward(x) - self._mean) / self._scale, _DT)

    def evaluate(self, x, *, memory_budget=None):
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
        """
        if _dask.is_dask_array(x):  # lazy dask arrays back, block by block
            return _dask.map_rbf(self, x, "evaluate", memory_budget=memory_budget)
        x = self._check_x(x)
        w = (self._tr.forward(x) - self._mean) / self._scale
        value, gw = self._eval_working(w, True, memory_budget)
        gt = gw / self._scale  # per unit of the transformed frame
        if self._tr.func is None:
            grad = gt if self._tr.identity else gt @ self._tr.matrix.T
        else:
            xt = tf.constant(x, _DT)
            with tf.GradientTape() as tape:
                tape.watch(xt)
                y = self._tr.func(xt)
            grad = tape.gradient(y, xt, output_gradients=tf.constant(gt, _DT)).numpy()
        return value, grad

    def gradient(self, x, *, memory_budget=None):
        """The field's gradient at x, (q, d), in the original coordinates."""
        if _dask.is_dask_array(x):
            return _dask.map_rbf(self, x, "gradient", memory_budget=memory_budget)
        return self.evaluate(x, memory_budget=memory_budget)[1]

    def __call__(self, x, *, memory_budget=None):
        """The field's value at x, (q,)."""
        if _dask.is_dask_array(x):
            return _dask.map_rbf(self, x, "value", memory_budget=memory_budget)
        x = self._check_x(x)
        w = (self._tr.forward(x) - self._mean) / self._scale
        return self._eval_working(w, False, memory_budget)[0]

    # ------------------------------------------------------------- properties
    @property
    def n_centres(self):
        """How many points carry the field."""
        return int(len(self._kept))

    @property
    def kept(self):
        """Indices of the points that carry the field, into the points given.

        Sorted and unique: all of them without max_error (less merged
        duplicates), the greedy choice with it.
        """
        return self._kept.copy()

    @property
    def max_residual(self):
        """The largest value residual over all points after the fit."""
        if self._residuals is None:
            self._residuals = self._point_residuals()
            self._max_residual = float(np.abs(self._residuals).max())
        return self._max_residual

    @property
    def gradient_points(self):
        """Where the gradient constraints sit, (m, d) in the caller's frame."""
        return self._gloc_caller[self._gsel].copy()

    @property
    def working_gradients(self):
        """The gradient constraints in the fitted frame, a pair of (m, d), or None."""
        if len(self._gsel) == 0:
            return None
        return self._wloc_all[self._gsel].copy(), self._wgrad_all[self._gsel].copy()

    @property
    def scale(self):
        """The factor a gradient in the fitted frame is divided by to be one in
        the caller's (transformed) frame."""
        return self._scale

    # ---------------------------------------------------------------- contour
    def contour(self, grid, name="implicit", *, chunk=None):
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
            one piece.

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
        from geoml_math.rbf._chunked import grid_axes

        ax = grid_axes(grid, self._d)
        if self._d == 3:
            n_nodes = int(np.prod([a.size for a in ax]))
            if chunk is None and n_nodes > _ONE_PIECE_NODES:
                chunk = _DEFAULT_CONTOUR_CHUNK
            if chunk is not None:
                from geoml_math.rbf._chunked import chunked_contour

                return chunked_contour(self, ax, chunk=chunk, name=name)
        mesh = np.meshgrid(*ax, indexing="ij")
        nodes = np.stack([m.reshape(-1) for m in mesh], axis=1)
        vol = self(nodes).reshape(mesh[0].shape)
        steps = [float((a[-1] - a[0]) / (a.size - 1)) for a in ax]
        origin = np.array([a[0] for a in ax])
        if self._d == 2:
            from geoml_math._lazy import require

            measure = require("skimage.measure", "HermiteRBF.contour", "tf")
            lines = measure.find_contours(vol, 0.0)
            return [origin + line * np.array(steps) for line in lines]
        from geoml_math._lazy import require
        from geoml_math.geometry import drop_degenerate_faces, split_touching_edges
        from geoml_math.rbf._chunked import weld_exact

        measure = require("skimage.measure", "HermiteRBF.contour", "tf")
        if not (vol.min() < 0.0 < vol.max()):
            empty = np.zeros((0, 3))
            return Contour(empty, np.zeros((0, 3), np.int64), empty, False, name)
        verts, faces, _, _ = measure.marching_cubes(
            vol, level=0.0, spacing=tuple(steps), allow_degenerate=True
        )
        # marching cubes repeats a vertex wherever the surface passes through
        # a grid node; merge the bitwise-equal copies, as the chunked path does
        verts, tri = weld_exact(
            np.asarray(verts, dtype=np.float64), faces.astype(np.int64), stable=True
        )
        pts = verts + origin
        # orient: normals (right-hand rule) along increasing field
        # (marching cubes winds every face alike: a sample decides for all)
        sample = tri[:: max(1, len(tri) // 1000)]
        e = np.cross(
            pts[sample[:, 1]] - pts[sample[:, 0]], pts[sample[:, 2]] - pts[sample[:, 0]]
        )
        g = self.gradient(pts[sample].mean(axis=1))
        if np.einsum("ij,ij->", e, g) < 0:
            tri = tri[:, ::-1].copy()
        pts, tri = drop_degenerate_faces(pts, tri)
        pts, tri = split_touching_edges(pts, tri)
        pts = np.asarray(pts, dtype=np.float64)
        tri = np.asarray(tri, dtype=np.int64)
        from geoml_math.geometry import open_edges

        closed = bool(open_edges(pts, tri) == 0) if len(tri) else False
        grad = self.gradient(pts) if len(pts) else np.zeros((0, 3))
        norm = np.linalg.norm(grad, axis=1, keepdims=True)
        normals = np.divide(grad, norm, out=np.zeros_like(grad), where=norm > 0)
        return Contour(pts, tri, normals, closed, name)

    def __repr__(self):
        return (
            f"HermiteRBF(n={len(self._points)}, d={self._d}, basis={self._basis!r}, "
            f"n_centres={self.n_centres})"
        )


_COMPILED = {}


def _compiled(basis, has_grad, need_gradient, d):
    """One traced evaluator per (basis, gradients?, need_gradient, d)."""
    key = (basis, has_grad, need_gradient, d)
    fn = _COMPILED.get(key)
    if fn is not None:
        return fn
    spec = [
        tf.TensorSpec([None, d], _DT),
        tf.TensorSpec([None, d], _DT),
        tf.TensorSpec([None], _DT),
    ]
    if has_grad:
        spec += [tf.TensorSpec([None, d], _DT), tf.TensorSpec([None, d], _DT)]
        spec += [tf.TensorSpec([d + 1], _DT)]

        same = has_grad == "same"

        @tf.function(input_signature=spec, reduce_retracing=True)
        def fn(u, c, a, gc, b, p):
            v, g = _field(u, c, a, c if same else gc, b, p, basis, need_gradient)
            return v, (g if need_gradient else tf.zeros([0, d], _DT))

    else:
        spec += [tf.TensorSpec([d + 1], _DT)]

        @tf.function(input_signature=spec, reduce_retracing=True)
        def fn0(u, c, a, p):
            v, g = _field(u, c, a, None, None, p, basis, need_gradient)
            return v, (g if need_gradient else tf.zeros([0, d], _DT))

        def fn(u, c, a, gc, b, p):
            return fn0(u, c, a, p)

    _COMPILED[key] = fn
    return fn
