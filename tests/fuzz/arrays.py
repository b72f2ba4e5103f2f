"""Hypothesis strategies over the array API.

Each target is one public function (or a constructor and the method that
uses it) with a strategy that draws a *valid* call first, its arguments
built to fit one another (triangles index the points drawn, a fit's values
match its centres), and then spoils it, about half the time, in one or two
ways:

* a float array gets an extreme value: NaN, +-inf (the input is then not
  valid), or the finite extremes 1e308, the largest float, subnormals
  (5e-324, 1e-310), -0.0 (still valid: the answer must be finite, or a
  ValueError saying the input overflows);
* an argument gets the wrong shape (a column lost or added, flattened, an
  axis more, empty), the wrong dtype (complex, bool, object, strings,
  float32 and int32, the last two legitimate), the wrong type (None, a
  string, a dict, a ragged list), or a different memory layout (Fortran
  order, read-only, a list: all legitimate);
* a keyword gets an absurd value: NaN, inf, negative, zero, 1e308, 10**12,
  2**63, a bool, a string, a list.

The oracle (:mod:`tests.fuzz.core`): the call returns, with every float
finite when the input was valid, or raises ValueError / TypeError; it never
hangs, never raises another type, never writes into an argument.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any

import numpy as np
from hypothesis import strategies as st
from hypothesis.extra import numpy as hnp

from tests.fuzz.core import (
    Case,
    Outcome,
    classify_exception,
    guarded,
    non_finite,
    same,
    snapshot,
)

NAN_INF = (np.nan, np.inf, -np.inf)
FINITE_EXTREMES = (1e308, -1e308, np.finfo(float).max, 5e-324, 1e-310, 2.2e-308, -0.0)
ABSURD = (
    np.nan,
    np.inf,
    -np.inf,
    -1,
    0,
    -0.5,
    1e308,
    10**12,
    2**63,
    -(2**63),
    True,
    "3",
    None,
    [],
    [1, 2],
    {},
    1.5,
    np.float32(2.5),
    np.int64(7),
)


@dataclass
class ArrayTarget:
    """A public function under test: ``call(*args, **kwargs)``; ``finite`` False
    where the result may legitimately hold NaN (``sheet_elevation`` outside
    the sheet)."""

    name: str
    call: Any
    draw: Any  # (draw) -> (args, kwargs)
    finite: bool = True
    tf: bool = False
    group: str = "api"
    weight: float = 2.0  # fast: a few milliseconds an input
    notes: list = field(default_factory=list)


# --- valid building blocks ----------------------------------------------------

COORD = st.floats(-1e3, 1e3, allow_nan=False, allow_infinity=False, width=64)


def coords(draw, n, d=3, offset=True):
    """(n, d) float64 coordinates, sometimes at mine-grid offsets."""
    arr = draw(hnp.arrays(np.float64, (n, d), elements=COORD))
    if offset and draw(st.booleans()):
        arr = arr + draw(st.sampled_from([6e6, -4e5, 1e-3]))
    return arr


def triangles(draw, n, m):
    """(m, 3) int64 indices into n points."""
    if n == 0:
        return np.zeros((0, 3), dtype=np.int64)
    return draw(hnp.arrays(np.int64, (m, 3), elements=st.integers(0, n - 1)))


def closed_mesh(draw):
    """A closed outward tetrahedron or box, scaled and shifted."""
    if draw(st.booleans()):
        pts = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], dtype=float)
        tri = np.array([[0, 2, 1], [0, 1, 3], [0, 3, 2], [1, 2, 3]], dtype=np.int64)
    else:
        corners = [(i, j, k) for k in (0, 1) for j in (0, 1) for i in (0, 1)]
        pts = np.array(corners, dtype=float)
        tri = np.array(
            [
                [0, 2, 1], [1, 2, 3], [4, 5, 6], [5, 7, 6], [0, 1, 4], [1, 5, 4],
                [2, 6, 3], [3, 6, 7], [0, 4, 2], [2, 4, 6], [1, 3, 5], [3, 7, 5],
            ],
            dtype=np.int64,
        )  # fmt: skip
    scale = draw(st.sampled_from([1.0, 1e-3, 250.0]))
    shift = draw(st.sampled_from([0.0, 6e6, -300.0]))
    return pts * scale + shift, tri


# --- spoiling -------------------------------------------------------------------


def with_extreme(draw, arr, finite_extremes=True):
    """``arr`` with one entry replaced by an extreme value, and whether it
    stays finite."""
    if not isinstance(arr, np.ndarray) or arr.dtype.kind != "f" or arr.size == 0:
        return arr, True
    value = draw(
        st.sampled_from(NAN_INF + (FINITE_EXTREMES if finite_extremes else ()))
    )
    out = arr.copy()
    flat = out.reshape(-1)
    flat[draw(st.integers(0, flat.size - 1))] = value
    if draw(st.booleans()):  # a whole column or several entries
        flat[draw(st.integers(0, flat.size - 1))] = value
    return out, bool(np.isfinite(value))


_LEGIT = ("fortran", "readonly", "list", "float32", "int32", "strided")


def mangled(draw, value):
    """``value`` in a wrong (or legitimate but unusual) form; and whether the
    form is legitimate."""
    if isinstance(value, np.ndarray):
        how = draw(
            st.sampled_from(
                (
                    "drop_col",
                    "add_col",
                    "flatten",
                    "add_axis",
                    "empty",
                    "complex",
                    "bool",
                    "object",
                    "str",
                    "none",
                    "string",
                    "dict",
                    "ragged",
                    "scalar",
                    *_LEGIT,
                )
            )
        )
        return _mangle_array(value, how), how in _LEGIT, how
    how = "absurd"
    return draw(st.sampled_from(ABSURD)), False, how


def _mangle_array(a: np.ndarray, how: str):
    if how == "drop_col":
        return a[..., :-1] if a.ndim else a
    if how == "add_col":
        return np.concatenate([a, a[..., :1]], axis=-1) if a.ndim else a
    if how == "flatten":
        return a.reshape(-1)
    if how == "add_axis":
        return a[None]
    if how == "empty":
        return a[:0]
    if how == "complex":
        return a.astype(complex) + 1j
    if how == "bool":
        return a.astype(bool)
    if how == "object":
        return a.astype(object)
    if how == "str":
        return a.astype(str)
    if how == "none":
        return None
    if how == "string":
        return "not an array"
    if how == "dict":
        return {"points": a}
    if how == "ragged":
        rows = [list(r) for r in a.reshape(len(a), -1)[:2]] if a.ndim and a.size else []
        return rows + [[1.0]]
    if how == "scalar":
        return 3.5
    if how == "fortran":
        return np.asfortranarray(a)
    if how == "readonly":
        b = a.copy()
        b.flags.writeable = False
        return b
    if how == "list":
        return a.tolist()
    if how == "float32":
        return a.astype(np.float32) if a.dtype.kind == "f" else a
    if how == "int32":
        return a.astype(np.int32) if a.dtype.kind in "iu" else a
    if how == "strided":
        return np.repeat(a, 2, axis=0)[::2] if a.ndim else a
    raise AssertionError(how)


def spoil(draw, args: list, kwargs: dict, finite_extremes=True):
    """Spoil a valid call in place; returns (valid, description).  Without
    ``finite_extremes``, the extreme values are NaN and infinities only."""
    valid, notes = True, []
    if draw(st.integers(0, 9)) < 4:  # an extreme value in a float array
        floats = [k for k, a in enumerate(args) if _is_float_array(a)]
        if floats:
            k = draw(st.sampled_from(floats))
            args[k], finite = with_extreme(draw, args[k], finite_extremes)
            valid &= finite
            notes.append(f"extreme in arg {k}" + ("" if finite else " (non-finite)"))
    if draw(st.integers(0, 9)) < 4:  # one argument in the wrong form
        names = [("arg", k) for k in range(len(args))]
        names += [("kw", k) for k in kwargs if not k.startswith("_")]
        if names:
            where, key = draw(st.sampled_from(names))
            holder = args if where == "arg" else kwargs
            holder[key], legit, how = mangled(draw, holder[key])
            valid &= legit
            notes.append(f"{where} {key} {how}")
    return valid, "; ".join(notes) or "as drawn"


def _is_float_array(a) -> bool:
    return isinstance(a, np.ndarray) and a.dtype.kind == "f" and a.size > 0


def call_strategy(target: ArrayTarget, finite_extremes=True):
    """The strategy of one target: a :class:`~tests.fuzz.core.Case` whose
    payload is ``(args, kwargs)``."""

    @st.composite
    def cases(draw):
        args, kwargs = target.draw(draw)
        args = list(args)
        valid, describe = spoil(draw, args, kwargs, finite_extremes)
        return Case(target.name, -1, describe, valid, payload=(args, kwargs))

    return cases()


# --- the targets ------------------------------------------------------------------


def _n(draw, lo=0, hi=12):
    return draw(st.integers(lo, hi))


def _mesh_args(draw):
    n = _n(draw, 0, 10)
    return [coords(draw, n), triangles(draw, n, _n(draw, 0, 12))]


def _mesh_precision(draw):
    args = _mesh_args(draw)
    return args, {"precision": draw(st.integers(-3, 12))}


def _geometry_targets():
    import geoml_math.geometry as g

    angle = st.floats(-720, 720, allow_nan=False)
    out = [
        ArrayTarget(
            "geometry.rotation_matrix",
            g.rotation_matrix,
            lambda d: ([], {k: d(angle) for k in ("azimuth", "dip", "rake")}),
        ),
        ArrayTarget(
            "geometry.rotation_matrix_from_points",
            g.rotation_matrix_from_points,
            lambda d: ([coords(d, 3)], {}),
        ),
        ArrayTarget(
            "geometry.azimuth_from_xy",
            g.azimuth_from_xy,
            lambda d: (list(coords(d, _n(d, 1, 6), 2).T), {}),
        ),
        ArrayTarget(
            "geometry.dip_from_vec",
            g.dip_from_vec,
            lambda d: ([coords(d, _n(d, 1, 6), 3, offset=False) + 0.5], {}),
        ),
        ArrayTarget(
            "geometry.angles_from_rotation_matrix",
            g.angles_from_rotation_matrix,
            lambda d: ([g.rotation_matrix(d(angle), d(angle), d(angle))], {}),
        ),
        ArrayTarget(
            "geometry.vector_product",
            g.vector_product,
            lambda d: (lambda n: ([coords(d, n), coords(d, n)], {}))(_n(d, 1, 6)),
        ),
        ArrayTarget(
            "geometry.fan_triangulation",
            g.fan_triangulation,
            lambda d: ([_faces(d)], {}),
        ),
        ArrayTarget(
            "geometry.bounding_box", g.bounding_box, lambda d: ([coords(d, _n(d))], {})
        ),
        ArrayTarget(
            "geometry.single_valued",
            g.single_valued,
            lambda d: (_mesh_args(d), {"tolerance": d(st.floats(0, 1e-3))}),
        ),
    ]
    for name in ("vertex_normals", "area", "signed_volume"):
        out.append(ArrayTarget(f"geometry.{name}", getattr(g, name), _with_no_kw))
    for name in (
        "weld",
        "edge_defects",
        "open_edges",
        "reversed_edges",
        "components",
        "drop_degenerate_faces",
        "split_touching_edges",
    ):
        out.append(ArrayTarget(f"geometry.{name}", getattr(g, name), _mesh_precision))
    out += [
        ArrayTarget(
            "geometry.sheet_elevation",
            _sheet_elevation,
            _sheet_args,
            finite=False,  # NaN where the sheet does not reach, documented
        ),
        ArrayTarget("geometry.inside_solid", g.inside_solid, _inside_args),
        ArrayTarget("geometry.concave_hull", g.concave_hull, _hull_args),
        ArrayTarget("geometry.ConcaveHull", g.ConcaveHull, _hull_args),
        ArrayTarget(
            "geometry.declustering_weights", g.declustering_weights, _declus_args
        ),
        ArrayTarget(
            "geometry.sub_block_index", g.sub_block_index, lambda d: ([_discr(d)], {})
        ),
        ArrayTarget(
            "geometry.unit_sub_grid", g.unit_sub_grid, lambda d: ([_discr(d)], {})
        ),
        ArrayTarget(
            "geometry.trilinear_weights",
            g.trilinear_weights,
            lambda d: ([_discr(d)], {}),
        ),
        ArrayTarget("geometry.dyadic_overlaps", g.dyadic_overlaps, _dyadic_args),
        ArrayTarget(
            "geometry.dyadic_complement", g.dyadic_complement, _complement_args
        ),
        ArrayTarget("geometry.grow", g.grow, _grow_args),
        ArrayTarget("geometry.point_normals", g.point_normals, _normals_args),
    ]
    return out


def _with_no_kw(draw):
    return _mesh_args(draw), {}


def _faces(draw):
    n = _n(draw, 0, 6)
    faces = [
        draw(st.lists(st.integers(0, 20), min_size=3, max_size=7)) for _ in range(n)
    ]
    if draw(st.booleans()) and faces and all(len(f) == len(faces[0]) for f in faces):
        return np.array(faces, dtype=np.int64)
    if draw(st.integers(0, 4)) == 0:  # a short face, a negative or float index
        faces.append(draw(st.sampled_from([[1, 2], [], [0, -1, 2], [0, 1.5, 2]])))
    return faces


def _sheet_elevation(points, triangles, coordinates, precision=6):
    from geoml_math.geometry import sheet_elevation, sheet_interpolator

    return sheet_elevation(
        sheet_interpolator(points, triangles, precision=precision), coordinates
    )


def _sheet_args(draw):
    nx = _n(draw, 2, 4)
    xs, ys = np.meshgrid(np.arange(nx, dtype=float), np.arange(3, dtype=float))
    z = draw(hnp.arrays(np.float64, xs.size, elements=COORD))
    pts = np.column_stack([xs.ravel(), ys.ravel(), z])
    tri = []
    for j in range(2):
        for i in range(nx - 1):
            a = j * nx + i
            tri += [[a, a + 1, a + nx + 1], [a, a + nx + 1, a + nx]]
    q = coords(draw, _n(draw, 0, 5), 2, offset=False) / 300.0
    return [pts, np.array(tri, dtype=np.int64), q], {
        "precision": draw(st.integers(0, 8))
    }


def _inside_args(draw):
    pts, tri = closed_mesh(draw)
    q = coords(draw, _n(draw, 0, 8), offset=False) / 500 * np.ptp(pts) + pts.min()
    kwargs = {
        "method": draw(st.sampled_from(["auto", "embree", "fast_winding_number"])),
        "check": draw(st.booleans()),
    }
    if draw(st.booleans()):
        kwargs["chunk_size"] = draw(st.integers(1, 5))
    if draw(st.booleans()):
        kwargs["cross_check"] = True
    if draw(st.booleans()):  # the mesh itself spoilt, not only the queries
        return [pts, q], dict(kwargs, mesh_triangles=tri)
    return [(pts, tri), q], kwargs


def _hull_args(draw):
    d = draw(st.sampled_from([2, 3]))
    return [coords(draw, _n(draw, 3, 12), d, offset=False)], {
        "length": draw(st.floats(0.1, 1e4))
    }


def _declus_args(draw):
    n = _n(draw, 1, 12)
    d = draw(st.sampled_from([1, 2, 3]))
    kwargs = {"values": draw(hnp.arrays(np.float64, n, elements=COORD))}
    if draw(st.booleans()):
        kwargs["cell"] = draw(st.floats(0.5, 500))
    kwargs["origins"] = draw(st.integers(1, 6))
    kwargs["n_sizes"] = draw(st.integers(1, 6))
    return [coords(draw, n, d)], kwargs


def _discr(draw):
    if draw(st.booleans()):
        return draw(st.integers(1, 5))
    return np.array(draw(st.lists(st.integers(1, 4), min_size=3, max_size=3)))


def _dyadic_cells(draw):
    n = _n(draw, 0, 6)
    sizes = np.array([2 ** draw(st.integers(0, 3)) for _ in range(n)], dtype=np.int64)
    origin = np.array(
        [[draw(st.integers(0, 3)) * s for _ in range(3)] for s in sizes],
        dtype=np.int64,
    ).reshape(n, 3)
    return origin, sizes


def _dyadic_args(draw):
    origin, size = _dyadic_cells(draw)
    return [origin, size], {}


def _complement_args(draw):
    coarsest = 2 ** draw(st.integers(0, 3))
    shape = np.array([coarsest * draw(st.integers(1, 4)) for _ in range(3)])
    origin, size = _dyadic_cells(draw)
    keep = np.all(origin + size[:, None] <= shape, axis=1) & (size <= coarsest)
    return [origin[keep], size[keep], shape, coarsest], {}


def _grow_args(draw):
    n = _n(draw, 0, 10)
    corners = draw(hnp.arrays(np.int64, (n, 4), elements=st.integers(-5, 30)))
    marked = draw(hnp.arrays(np.bool_, n))
    return [corners, marked, draw(st.integers(0, 3))], {}


def _normals_args(draw):
    d = draw(st.sampled_from([2, 3]))
    kwargs = {"k": draw(st.integers(1, 8))}
    if draw(st.booleans()):
        kwargs["orient"] = np.eye(d)[0]
    return [coords(draw, _n(draw, 4, 14), d, offset=False)], kwargs


# --- TensorFlow: rbf, interpolate, tf ----------------------------------------------


def _tf_targets():
    return [
        ArrayTarget("rbf.solve_hermite", _solve_hermite, _hermite_args, tf=True),
        ArrayTarget("rbf.field", _field, _field_args, tf=True),
        ArrayTarget("rbf.HermiteRBF.evaluate", _rbf_evaluate, _rbf_args, tf=True),
        ArrayTarget("rbf.HermiteRBF.contour", _rbf_contour, _contour_args, tf=True),
        ArrayTarget(
            "interpolate.CubicSpline.interpolate", _spline, _spline_args, tf=True
        ),
        ArrayTarget("interpolate.CubicSpline.invert", _invert, _invert_args, tf=True),
        ArrayTarget("interpolate.CubicConv", _conv, _conv_args, tf=True),
        ArrayTarget("tf.pairwise_dist", _pairwise, _pairwise_args, tf=True),
        ArrayTarget(
            "tf.ensure_rank_2", _rank2, lambda d: ([coords(d, 3)], {}), tf=True
        ),
        ArrayTarget("tf.batched_dataset", _batched, _batched_args, tf=True),
    ]


def _solve_hermite(centres, values, gradient_centres=None, gradients=None, **kw):
    from geoml_math.rbf import solve_hermite

    return solve_hermite(centres, values, gradient_centres, gradients, **kw)


def _sphere(draw, n, d=3):
    rng = np.random.default_rng(draw(st.integers(0, 2**16)))
    v = rng.normal(size=(n, d))
    return v / np.linalg.norm(v, axis=1, keepdims=True)


def _hermite_args(draw):
    n = _n(draw, 4, 10)
    c = _sphere(draw, n) * draw(st.sampled_from([1.0, 100.0]))
    values = draw(hnp.arrays(np.float64, n, elements=st.floats(-2, 2)))
    if draw(st.booleans()):
        return [c, values, c[:2].copy(), c[:2].copy()], {"basis": "cubic"}
    return [c, values], {
        "basis": draw(st.sampled_from(["cubic", "thin_plate", "linear"]))
    }


def _field(u, centres, alpha, drift, **kw):
    from geoml_math.rbf import field

    return field(u, centres, alpha, None, None, drift, **kw)


def _field_args(draw):
    n = _n(draw, 2, 8)
    c = _sphere(draw, n)
    alpha = draw(hnp.arrays(np.float64, n, elements=st.floats(-2, 2)))
    drift = draw(hnp.arrays(np.float64, 4, elements=st.floats(-2, 2)))
    u = _sphere(draw, _n(draw, 1, 5)) * 0.5
    return [u, c, alpha, drift], {"basis": draw(st.sampled_from(["cubic", "linear"]))}


def _rbf_evaluate(points, x, values=None, normals=None, **kw):
    from geoml_math.rbf import HermiteRBF

    return HermiteRBF(points, values=values, normals=normals, **kw).evaluate(x)


def _rbf_args(draw):
    n = _n(draw, 5, 14)
    p = _sphere(draw, n) * draw(st.sampled_from([1.0, 50.0])) + draw(
        st.sampled_from([0.0, 6e6])
    )
    x = p[:3] * 0.9
    kwargs = {"basis": draw(st.sampled_from(["cubic", "thin_plate", "linear"]))}
    if draw(st.booleans()) and kwargs["basis"] == "cubic":
        kwargs["normals"] = _sphere(draw, n)
    else:
        kwargs["values"] = draw(hnp.arrays(np.float64, n, elements=st.floats(-1, 1)))
    if draw(st.booleans()):
        kwargs["offset"] = draw(st.sampled_from([0.05, 0.1, 1.0]))
    if draw(st.integers(0, 3)) == 0:
        kwargs["memory_budget"] = draw(st.sampled_from([1 << 16, 1 << 28]))
    return [p, x], kwargs


def _rbf_contour(points, grid, normals, chunk=None):
    from geoml_math.rbf import HermiteRBF

    return HermiteRBF(points, normals=normals).contour(grid, chunk=chunk)


def _contour_args(draw):
    n = _n(draw, 8, 14)
    p = _sphere(draw, n)
    size = _n(draw, 4, 9)
    grid = [np.linspace(-1.5, 1.5, size) for _ in range(3)]
    if draw(st.integers(0, 5)) == 0:  # past max_nodes (2**27): refused, not run
        grid[0] = np.linspace(-1.5, 1.5, 10**7)  # 4.9e8 nodes with the others
    kwargs = {"chunk": draw(st.sampled_from([None, 3, 8]))}
    return [p, grid, p.copy()], kwargs


def _spline(x, y, xnew, _monotonic=False, **kw):
    from geoml_math.interpolate import CubicSpline, MonotonicCubicSpline

    spline = MonotonicCubicSpline() if _monotonic else CubicSpline()
    return spline.interpolate(x, y, xnew, **kw)


def _knots(draw, n, monotone=False):
    x = np.cumsum(draw(hnp.arrays(np.float64, n, elements=st.floats(0.01, 10))))
    y = draw(hnp.arrays(np.float64, n, elements=st.floats(-10, 10)))
    if monotone:
        y = np.cumsum(np.abs(y) + 0.01)
    return x, y


def _spline_args(draw):
    n = _n(draw, 2, 9)
    x, y = _knots(draw, n)
    xnew = np.linspace(x[0], x[-1], _n(draw, 1, 6))
    return [x, y, xnew], {
        "_monotonic": draw(st.booleans()),
        "grad": draw(st.booleans()),
    }


def _invert(x, y, ynew, _monotonic=False, **kw):
    from geoml_math.interpolate import CubicSpline, MonotonicCubicSpline

    spline = MonotonicCubicSpline() if _monotonic else CubicSpline()
    return spline.invert(x, y, ynew, **kw)


def _invert_args(draw):
    n = _n(draw, 2, 9)
    x, y = _knots(draw, n, monotone=True)
    ynew = np.linspace(y[0], y[-1], _n(draw, 1, 6))
    return [x, y, ynew], {
        "_monotonic": draw(st.booleans()),
        "steps": draw(st.integers(1, 20)),
    }


_CONV = {
    1: ("CubicConv1D",),
    2: ("CubicConv2DSeparable", "CubicConv2DFull"),
    3: ("CubicConv3DSeparable", "CubicConvND"),
}


def _conv(grid, values, coordinates, _cls="CubicConv1D", _method="interpolate", **kw):
    import geoml_math.interpolate as interp

    interpolator = getattr(interp, _cls)(grid)
    if _method == "matrix":
        out = interpolator.make_interpolation_matrix(coordinates, **kw)
        return getattr(out, "values", None)
    if _method == "gradient":
        d = len(interpolator.grid) if hasattr(interpolator, "grid") else 1
        return interpolator.interpolate_gradient(values, coordinates, np.eye(d)[0])
    return interpolator.interpolate(values, coordinates)


def _conv_args(draw):
    d = draw(st.sampled_from([1, 2, 3]))
    sizes = [_n(draw, 3, 6) for _ in range(d)]
    grid = [
        np.linspace(0.0, s - 1.0, s) * draw(st.sampled_from([1.0, 0.5])) for s in sizes
    ]
    values = draw(
        hnp.arrays(np.float64, int(np.prod(sizes)), elements=st.floats(-5, 5))
    )
    q = np.column_stack(
        [
            g[0]
            + (g[-1] - g[0]) * draw(hnp.arrays(np.float64, 3, elements=st.floats(0, 1)))
            for g in grid
        ]
    )
    kwargs = {
        "_cls": draw(st.sampled_from(_CONV[d])),
        "_method": draw(st.sampled_from(["interpolate", "matrix", "gradient"])),
    }
    if kwargs["_method"] == "matrix":
        kwargs["derivative"] = draw(st.integers(-1, d - 1))
    return [grid if d > 1 else grid[0], values, q], kwargs


def _pairwise(a, b):
    from geoml_math.tf import pairwise_dist

    return pairwise_dist(a, b)


def _pairwise_args(draw):
    d = draw(st.sampled_from([1, 2, 3]))
    return [coords(draw, _n(draw, 1, 6), d), coords(draw, _n(draw, 1, 6), d)], {}


def _rank2(x):
    from geoml_math.tf import ensure_rank_2

    return ensure_rank_2(x)


def _batched(y, batch_size, shuffle=True):
    from geoml_math.tf import batched_dataset

    return [rows for rows, _ in batched_dataset(y, batch_size, shuffle=shuffle).take(2)]


def _batched_args(draw):
    return [coords(draw, _n(draw, 1, 8)), draw(st.integers(1, 5))], {
        "shuffle": draw(st.booleans())
    }


def targets() -> list[ArrayTarget]:
    """Every array target, NumPy ones first."""
    out = _geometry_targets() + _tf_targets()
    for t in out:
        if t.name == "geometry.inside_solid":
            t.call = _inside_call
        if t.tf:
            t.weight = 1.0  # a TensorFlow call: tens of milliseconds
    return out


def _inside_call(mesh, coordinates, mesh_triangles=None, **kw):
    from geoml_math.geometry import inside_solid

    if mesh_triangles is not None:
        mesh = (mesh, mesh_triangles)
    return inside_solid(mesh, coordinates, **kw)


def run_array_case(target: ArrayTarget, case: Case, timeout: float) -> Outcome:
    """Call ``target`` on ``case`` under the watchdog and judge the outcome."""
    args, kwargs = case.payload
    before = snapshot((args, kwargs))
    result, exc, fired = guarded(lambda: target.call(*args, **kwargs), timeout)
    if not same((args, kwargs), before):
        return Outcome("mutated", "an argument changed during the call")
    if exc is not None or fired:
        outcome = classify_exception(exc, fired)
        if outcome.kind == "foreign":
            outcome.detail += " at " + _innermost(exc)
        return outcome
    where = non_finite(result) if target.finite else None
    if where:
        return Outcome("wrong" if case.valid else "nan_out", f"returned {where}")
    return Outcome("valid")


def _innermost(exc) -> str:
    tb = exc.__traceback__
    while tb is not None and tb.tb_next is not None:
        tb = tb.tb_next
    if tb is None:
        return "?"
    return f"{tb.tb_frame.f_code.co_filename}:{tb.tb_lineno}"
