"""Overflowing input: coordinates of 1e308, 1e200, 1e155, subnormals.

Every finite coordinate is accepted at the door.  A measure whose answer
float64 cannot hold (the area of points spread over 1e200) is a ValueError
naming the argument, the spread seen and the limit; everything else comes
back finite and right, computed in units scaled by a power of two, and no
RuntimeWarning, OverflowError or LinAlgError escapes (the whole module runs
with RuntimeWarnings as errors).
"""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from _meshes import box
from hypothesis import assume, given
from hypothesis import strategies as st

from geoml_math import geometry
from geoml_math.geometry import (
    ConcaveHull,
    angles_from_rotation_matrix,
    area,
    azimuth_from_xy,
    bounding_box,
    declustering_weights,
    dip_from_vec,
    dyadic_complement,
    inside_solid,
    point_normals,
    rotation_matrix,
    rotation_matrix_from_points,
    sheet_elevation,
    sheet_interpolator,
    signed_volume,
    single_valued,
    vector_product,
    vertex_normals,
)

pytestmark = pytest.mark.filterwarnings("error::RuntimeWarning")

MINE = np.array([6e6, 6e6, 1e3])
#: Sides of a cube at which every measure is refused or exact.
SIDES = [1e308, -1e308, 1e200, 1e155, 1e120, 1e78, 1e-200, 1e-310]


def _tilted_box(side, offset=0.0):
    """A cube of the given side, tilted (no face is axis-aligned)."""
    pts, tri = box()
    rot = rotation_matrix(30.0, 20.0, 10.0)
    pts = ((pts - 0.5) @ rot + 0.5) / 2.0  # within [0, 1]
    return pts * side + offset, tri


# ------------------------------------------------- scale-free measures


@pytest.mark.parametrize("side", SIDES)
def test_normals_are_the_same_at_every_scale(side):
    pts, tri = _tilted_box(1.0)
    want = vertex_normals(pts, tri)
    got = vertex_normals(*_tilted_box(side))
    if side < 0:  # a mirror image reverses every normal's sign pattern
        want = vertex_normals(-pts, tri)
    if abs(side) < 1e-300:  # the subnormal corners are rounded themselves
        np.testing.assert_allclose(got, want, atol=1e-2)
    else:
        np.testing.assert_allclose(got, want, rtol=0, atol=1e-14)


@pytest.mark.parametrize("side", [1e308, 1e200, 1e-310])
def test_principal_axes_are_the_same_at_every_scale(side):
    rng = np.random.default_rng(3)
    pts = rng.standard_normal((50, 3)) * [3.0, 2.0, 0.5]
    pts /= np.abs(pts).max()
    want = rotation_matrix_from_points(pts)
    got = rotation_matrix_from_points(pts * side)
    np.testing.assert_allclose(got, want, atol=1e-6 if side < 1 else 1e-12)


def test_principal_axes_far_out_on_a_float64_edge():
    # Coordinates of 1e308 plus a spread of 1e292 (a few ulps): the spread
    # is still read, not swallowed by an overflowing mean.
    pts = np.array([[1e308, 0, 0], [1e308 - 4e292, 0, 0], [1e308, 1, 0]], float)
    rot = rotation_matrix_from_points(pts)
    assert np.isfinite(rot).all()
    np.testing.assert_allclose(np.abs(rot[1]), [1, 0, 0], atol=1e-12)


@pytest.mark.parametrize("side", [1e308, -1e308, 1e200, 1e-310])
def test_single_valued_at_every_scale(side):
    pts = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0], [0.5, 0.5, 1]])
    flat = [[0, 1, 2], [0, 2, 3]]
    folded = [[0, 1, 2], [2, 1, 4]]
    assert single_valued(pts * side, flat)
    assert not single_valued(pts * side, folded)


# ------------------------------------------------- area and volume


def test_area_and_volume_of_a_cube_of_side_1e100():
    pts, tri = box(hi=(1e100, 1e100, 1e100))
    assert area(pts, tri) == pytest.approx(6e200, rel=1e-14)
    assert signed_volume(pts, tri) == pytest.approx(1e300, rel=1e-14)


def test_area_whose_squares_overflowed_before():
    # Cross products of 1e78 square to 1e312: the area (1e156) fits.
    pts, tri = box(hi=(1e78, 1e78, 1e78))
    assert area(pts, tri) == pytest.approx(6e156, rel=1e-14)


@pytest.mark.parametrize("side", [1e155, 1e200, 1e308, -1e308])
def test_area_beyond_the_square_limit_is_refused(side):
    pts, tri = box(hi=(side,) * 3)
    with pytest.raises(ValueError, match=r"points spread too far.*1\.34e\+154"):
        area(pts, tri)


@pytest.mark.parametrize("side", [1e104, 1e155, 1e308])
def test_volume_beyond_the_cube_limit_is_refused(side):
    pts, tri = box(hi=(side,) * 3)
    with pytest.raises(ValueError, match=r"points spread too far.*5\.64e\+102"):
        signed_volume(pts, tri)


def test_a_volume_that_overflows_in_the_sum_is_refused():
    # Spread 5e102 passes the door (its cube fits); the volume, 1e309,
    # does not.
    pts, tri = box(hi=(1e103,) * 3)
    with pytest.raises(ValueError, match="signed volume of points overflows"):
        signed_volume(pts, tri)


def test_an_area_that_overflows_in_the_sum_is_refused():
    # One triangle of area ~1e308 listed three times.
    pts = np.array([[0, 0, 0], [1.3e154, 0, 0], [0, 1.3e154, 0]])
    with pytest.raises(ValueError, match="area of points overflows"):
        area(pts, [[0, 1, 2]] * 3)


@pytest.mark.parametrize("side", [1e-200, 1e-310])
def test_tiny_area_and_volume_round_to_zero(side):
    pts, tri = box(hi=(side,) * 3)
    assert area(pts, tri) == 0.0
    assert signed_volume(pts, tri) == 0.0


def test_a_cube_far_out_is_measured_in_its_own_frame():
    # At 1e120 (steps of 1e104) a cube of side 1e110: no product of the
    # coordinates themselves (1e240 and more) is ever taken.  Its area fits,
    # its volume (1e330) does not.
    pts, tri = box(lo=(1e120,) * 3, hi=(1e120 + 1e110,) * 3)
    side = pts[6, 0] - pts[0, 0]
    assert area(pts, tri) == pytest.approx(6 * side**2, rel=1e-12)
    with pytest.raises(ValueError, match="spread too far for their signed volume"):
        signed_volume(pts, tri)
    np.testing.assert_allclose(
        vertex_normals(pts, tri), vertex_normals(*box()), atol=1e-15
    )


def test_mine_grid_answers_are_unchanged():
    pts, tri = box(lo=MINE, hi=MINE + 1.0)
    assert signed_volume(pts, tri) == 1.0
    assert area(pts, tri) == 6.0


# ------------------------------------------------- boxes


@pytest.mark.parametrize("side", [1e308, -1e308, 1e200, 1e-310, 5e-324])
def test_a_box_is_exact_at_every_scale(side):
    pts = box(hi=(side,) * 3)[0]
    got, d = bounding_box(pts)
    np.testing.assert_array_equal(got, [pts.min(axis=0), pts.max(axis=0)])
    assert d == pytest.approx(
        abs(side) * np.sqrt(3.0), rel=1e-12 if abs(side) > 1e-300 else 1e-3
    )


def test_a_box_whose_diagonal_overflows_is_refused():
    with pytest.raises(ValueError, match=r"diagonal of points overflows.*1\.8e\+308"):
        bounding_box([[-1e308, 0, 0], [1e308, 0, 0]])


def test_a_box_far_out_has_its_own_diagonal():
    got, d = bounding_box([[1e308, 1e308], [1e308, 1e308]])
    assert got.tolist() == [[1e308, 1e308], [1e308, 1e308]] and d == 0.0


# ------------------------------------------------- vectors and matrices


def test_vector_products_that_overflow_are_refused():
    with pytest.raises(
        ValueError, match=r"vec1 and vec2 are too large.*row 1.*8\.99e\+307"
    ):
        vector_product([[1, 0, 0], [0, 1e200, 0]], [[0, 1, 0], [1e200, 0, 0]])


def test_vector_products_of_big_and_small_rows():
    out = vector_product(
        [[1e300, 0, 0], [1e-300, 0, 0]], [[0, 1e-300, 0], [0, 1e300, 0]]
    )
    np.testing.assert_array_equal(out, [[0, 0, 1.0], [0, 0, 1.0]])


@pytest.mark.parametrize("entry", [1e308, 1e155, 2.0])
def test_a_matrix_with_a_big_entry_is_not_a_rotation(entry):
    m = np.eye(3)
    m[1, 2] = entry
    with pytest.raises(ValueError, match="entry of magnitude"):
        angles_from_rotation_matrix(m)


def test_rotations_of_huge_angles_are_finite():
    rot = rotation_matrix([1e308, -1e308], 1e300, 5e-324)
    assert np.isfinite(rot).all()
    np.testing.assert_allclose(
        rot @ rot.transpose(0, 2, 1), np.broadcast_to(np.eye(3), (2, 3, 3)), atol=1e-12
    )


# ------------------------------------------------- point normals, hulls


@pytest.mark.parametrize("side", [1e308, 1e200, 1e155, 1e-200, 1e-310])
def test_point_normals_are_the_same_at_every_scale(side):
    rng = np.random.default_rng(5)
    xy = rng.uniform(-1, 1, (60, 2))
    pts = np.column_stack([xy, 0.3 * (xy**2).sum(axis=1)]) / 2.0  # a bowl
    want = point_normals(pts, k=8)
    np.testing.assert_allclose(point_normals(pts * side, k=8), want, atol=1e-9)


def test_point_normals_of_points_that_coincide_in_float64():
    # 1e308 + 1 is 1e308: the points coincide, and say so.
    with pytest.raises(ValueError, match="coincide"):
        point_normals(box()[0] + 1e308)


@pytest.mark.parametrize("side", [1e308, 1e200, 1e-310])
def test_a_hull_is_the_same_at_every_scale(side):
    rng = np.random.default_rng(6)
    pts = rng.uniform(0, 1, (40, 2))
    pts[:4] = [[0, 0], [1, 0], [1, 1], [0, 1]]
    want = ConcaveHull(pts, 0.3)
    got = ConcaveHull(pts * side, 0.3 * side)
    np.testing.assert_array_equal(got.kept, want.kept)
    np.testing.assert_array_equal(got.boundary, want.boundary)
    probe = rng.uniform(-0.5, 1.5, (200, 2))
    np.testing.assert_array_equal(got.contains(probe * side), want.contains(probe))


def test_a_hull_far_out_answers_queries_at_the_other_end():
    pts = np.array([[0, 0], [1, 0], [0, 1]], float) * 1e300 + 1.7e308 - 1e300
    hull = ConcaveHull(pts, np.inf)
    got = hull.contains([[-1.7e308, -1.7e308], [1.7e308 - 9e299, 1.7e308 - 9e299]])
    assert got.tolist() == [False, True]


# ------------------------------------------------- inside_solid


@pytest.mark.parametrize("side", [1e308, 1e200, 1e40, 1e-200, 1e-310])
@pytest.mark.parametrize("method", ["embree", "fast_winding_number", "winding_number"])
def test_inside_at_every_scale(side, method):
    pts, tri = box(lo=(-0.5,) * 3, hi=(0.5,) * 3)
    q = np.array([[0, 0, 0], [0.4, -0.3, 0.2], [0.6, 0, 0], [0, 0, -0.9]])
    got = inside_solid((pts * side, tri), q * side, method=method)
    assert got.tolist() == [True, True, False, False]


def test_inside_with_an_unused_vertex_at_the_other_end():
    pts, tri = box(lo=(1e308 - 1e300,) * 3, hi=(1e308,) * 3)
    pts = np.vstack([pts, [-1e308, -1e308, -1e308]])  # used by no triangle
    q = [[1e308 - 5e299] * 3, [-1e308] * 3, [0.0] * 3]
    for method in ("embree", "winding_number"):
        got = inside_solid((pts, tri), q, method=method)
        assert got.tolist() == [True, False, False]


def test_inside_cross_checked_at_1e308():
    pts, tri = box(lo=(-0.5,) * 3, hi=(0.5,) * 3)
    got = inside_solid((pts * 1e308, tri), [[0, 0, 0], [1e308, 0, 0]], cross_check=True)
    assert got.tolist() == [True, False]


# ------------------------------------------------- sheets


def test_a_sheet_of_heights_1e200_over_a_unit_square():
    pts = [[0, 0, 0], [1, 0, 1e200], [0, 1, 0]]
    f = sheet_interpolator(pts, [[0, 1, 2]])
    got = sheet_elevation(f, [[0.25, 0.25], [2.0, 2.0]])
    assert got[0] == pytest.approx(2.5e199) and np.isnan(got[1])


@pytest.mark.parametrize(
    ("pts", "precision"),
    [
        ([[0, 0, 0], [1e100, 0, 1e200], [0, 1e100, 0]], -90),
        ([[0, 0, 0], [1, 0, 1e308], [0, 1, 0]], 6),
    ],
)
def test_a_sheet_whose_planes_overflow_is_refused(pts, precision):
    with pytest.raises(ValueError, match=r"points spread too far.*2\.25e\+307"):
        sheet_interpolator(pts, [[0, 1, 2]], precision=precision)


# ------------------------------------------------- declustering


@pytest.mark.parametrize("k", [1000, -1000, 1023, -1060])
def test_declustering_is_the_same_at_every_scale(k):
    # A power of two scales the coordinates and the cell exactly: the same
    # cells, the same weights, up to 1e308 and down to the subnormals.
    rng = np.random.default_rng(7)
    pts = np.vstack([rng.uniform(0, 1, (30, 2)), rng.uniform(0, 0.1, (30, 2))])
    pts /= 2.0
    want, _ = declustering_weights(pts, cell=0.125)
    got, cell = declustering_weights(np.ldexp(pts, k), cell=np.ldexp(0.125, k))
    np.testing.assert_array_equal(got, want)
    vals = rng.standard_normal(60)
    want, want_cell = declustering_weights(pts, vals)
    got, got_cell = declustering_weights(np.ldexp(pts, k), vals)
    if k > -1000:  # subnormal coordinates round, and choose another size
        np.testing.assert_allclose(got, want, rtol=1e-12)
        assert got_cell == pytest.approx(np.ldexp(want_cell, k), rel=1e-12)


# ------------------------------------------------- the property

_CUBE_TRI = box()[1]


@st.composite
def _wide_points(draw):
    """Eight points of a cube's topology, on a small integer lattice scaled
    by any power of ten float64 holds, shifted by another, some rows at a
    third magnitude (mixed with ordinary values), all finite."""
    grid = np.array(
        draw(st.lists(st.integers(-3, 3), min_size=24, max_size=24)), float
    ).reshape(8, 3)
    mantissa = draw(st.floats(0.5, 1.7))
    scale = mantissa * 10.0 ** draw(st.integers(-323, 307))
    offset = draw(st.sampled_from([0.0, 1.0, -1.0])) * 10.0 ** draw(
        st.integers(-320, 308)
    )
    mixed = draw(st.lists(st.booleans(), min_size=8, max_size=8))
    other = 10.0 ** draw(st.integers(-310, 308))
    with np.errstate(over="ignore", invalid="ignore"):
        pts = grid * scale + offset
        pts[mixed] = grid[mixed] * other
    assume(np.isfinite(pts).all())
    return pts


def _hull(p, t):
    hull = ConcaveHull(p, np.inf)
    return hull.contains(np.vstack([p, -p, p * 0.5]))


#: Every public geometry function taking coordinates, called on the points
#: (and the cube's triangles).  Those of the weld family are below.
_CALLS = {
    "rotation_matrix": lambda p, t: rotation_matrix(p[:, 0], p[:, 1], p[:, 2]),
    "rotation_matrix_from_points": lambda p, t: rotation_matrix_from_points(p),
    "azimuth_from_xy": lambda p, t: azimuth_from_xy(p[:, 0], p[:, 1]),
    "dip_from_vec": lambda p, t: dip_from_vec(p),
    "angles_from_rotation_matrix": lambda p, t: angles_from_rotation_matrix(p[:3]),
    "vector_product": lambda p, t: vector_product(p[:4], p[4:]),
    "vertex_normals": vertex_normals,
    "area": area,
    "single_valued": single_valued,
    "signed_volume": signed_volume,
    "bounding_box": bounding_box,
    "sheet": lambda p, t: np.nan_to_num(
        sheet_elevation(sheet_interpolator(p, t[:2]), p[:, :2]), nan=0.0
    ),
    "inside_solid": lambda p, t: inside_solid((p, t), p, method="winding_number"),
    "inside_solid_embree": lambda p, t: inside_solid((p, t), p, method="embree"),
    "concave_hull": _hull,
    "declustering_weights": lambda p, t: declustering_weights(p, p[:, 0]),
    "declustering_weights_cell": lambda p, t: declustering_weights(
        p, cell=max(float(np.abs(p).max()), 1e-300)
    ),
    "point_normals": lambda p, t: point_normals(p, k=4),
}


def _leaves(result):
    if isinstance(result, tuple):
        for r in result:
            yield from _leaves(r)
    else:
        yield np.asarray(result)


@pytest.mark.filterwarnings("ignore::geoml_math.GeomlWarning")
@pytest.mark.parametrize("name", sorted(_CALLS))
@given(pts=_wide_points())
def test_finite_in_finite_out_or_a_clean_refusal(name, pts):
    """Finite coordinates of any magnitude give finite answers, or a
    ValueError / TypeError: never NaN or inf, never another exception type
    (RuntimeWarning is an error here)."""
    try:
        result = _CALLS[name](pts, _CUBE_TRI)
    except (ValueError, TypeError):
        return
    for leaf in _leaves(result):
        if leaf.dtype.kind == "f":
            assert np.isfinite(leaf).all(), (name, pts, result)


# ------------------------------------------------- the weld family
# Their kernels are _weld_bins.py's and _weld_order.py's: a span that
# overflows, or a last place float64 cannot hold at the coordinates, is a
# ValueError naming precision, without NumPy's overflow warnings.

_WELD_FAMILY = [
    "weld",
    "edge_defects",
    "open_edges",
    "reversed_edges",
    "components",
    "drop_degenerate_faces",
    "split_touching_edges",
]


@pytest.mark.parametrize("name", _WELD_FAMILY)
def test_the_weld_family_refuses_a_spread_of_1e308(name):
    pts, tri = box(hi=(1e308,) * 3)
    with pytest.raises(ValueError, match="too fine"):
        getattr(geometry, name)(pts, tri)


def test_weld_of_points_that_coincide_at_1e308():
    pts, tri = box(lo=(1e308,) * 3, hi=(1e308 + 1.0,) * 3)  # all one point
    # precision=6 asks for a last place float64 cannot hold there (its
    # spacing at 1e308 is ~2e292): refused, naming the way out
    with pytest.raises(ValueError, match="precision=6 is too fine .* magnitude 1e"):
        geometry.weld(pts, tri)
    welded, triangles = geometry.weld(pts, tri, precision=0)
    assert welded.shape == (1, 3) and (triangles == 0).all()


@pytest.mark.filterwarnings("ignore::geoml_math.GeomlWarning")
@pytest.mark.parametrize("name", _WELD_FAMILY)
@given(pts=_wide_points())
def test_the_weld_family_gives_finite_answers_or_refuses(name, pts):
    try:
        with warnings.catch_warnings():  # the xfails above hold those
            warnings.simplefilter("ignore", RuntimeWarning)
            result = getattr(geometry, name)(pts, _CUBE_TRI)
    except (ValueError, TypeError):
        return
    for leaf in _leaves(result):
        if leaf.dtype.kind == "f":
            assert np.isfinite(leaf).all(), (name, pts, result)


# ------------------------------------------------- integer lattices


def test_a_cell_past_the_box_whose_far_corner_wraps_int64_is_refused():
    # origin + size = 2**63 wraps to -2**63 in int64: the cell starts at the
    # box's far side, outside it.
    with pytest.raises(ValueError, match="every cell must lie inside the box"):
        dyadic_complement([[2**62, 0, 0]], [2**62], [2**62] * 3, 2**62)


def test_a_cell_filling_a_box_of_2_62():
    org, size = dyadic_complement([[0, 0, 0]], [2**62], [2**62] * 3, 2**62)
    assert org.shape == (0, 3) and size.shape == (0,)


@pytest.mark.parametrize("orient", [[1.7e308, 1.7e308, 1.7e308], [0, 0, 5e-324]])
def test_point_normals_oriented_by_a_huge_or_tiny_vector(orient):
    rng = np.random.default_rng(8)
    pts = rng.uniform(-1, 1, (30, 3)) * [1, 1, 0.1]
    want = point_normals(pts, k=5, orient=np.sign(orient))
    np.testing.assert_array_equal(point_normals(pts, k=5, orient=orient), want)


@pytest.mark.parametrize("far", [1e308, -1.7e308, 1e-320])
def test_a_vertex_no_triangle_uses_does_not_count(far):
    # An unused vertex far out (or a subnormal one beside a tiny body) sets
    # neither the frame nor the limit: the cube is measured as it is.
    side = 1e-100 if 0 < far < 1e-300 else 1.0
    pts, tri = box(hi=(side,) * 3)
    pts = np.vstack([pts, [far, far, far]])
    assert area(pts, tri) == pytest.approx(6.0 * side**2, rel=1e-15, abs=0)
    np.testing.assert_allclose(
        vertex_normals(pts, tri)[:8], vertex_normals(*box()), atol=1e-15
    )
    assert vertex_normals(pts, tri)[8].tolist() == [0.0, 0.0, 0.0]
    assert single_valued(pts, tri[:2])
    if side == 1.0:
        assert signed_volume(pts, tri) == pytest.approx(1.0, rel=1e-15)


def test_a_tiny_triangle_beside_a_large_one_keeps_its_normal():
    # Cross products of 1e-100 square to 1e-400: the normal is still found.
    pts = np.array(
        [[0, 0, 0], [1, 0, 0], [0, 1, 0]]
        + [[0, 0, 1e-99], [0, 1e-100, 1e-99], [0, 0, 1.1e-99]]
    )
    n = vertex_normals(pts, [[0, 1, 2], [3, 4, 5]])
    np.testing.assert_array_equal(n[:3], [[0, 0, 1]] * 3)
    np.testing.assert_array_equal(n[3:], [[1, 0, 0]] * 3)


@pytest.mark.parametrize("k", [1000, 1023])
def test_declustering_values_near_1e308_choose_the_same_cell(k):
    rng = np.random.default_rng(9)
    pts = np.vstack([rng.uniform(0, 1, (30, 2)), rng.uniform(0, 0.1, (30, 2))])
    vals = rng.uniform(0.5, 1.0, 60)
    want = declustering_weights(pts, vals)
    got = declustering_weights(pts, np.ldexp(vals, k))
    np.testing.assert_array_equal(got[0], want[0])
    assert got[1] == want[1]


def test_ordinary_coordinates_are_used_as_given():
    # Mine-grid coordinates (and anything within 2**-200..2**200) are not
    # copied or rescaled: every answer is bit for bit what it always was.
    from geoml_math._numeric import unit_frame

    pts = box(lo=MINE, hi=MINE + 10.0)[0]
    frame, scale, origin = unit_frame(pts)
    assert frame is pts and scale == 1.0 and not origin.any()
    assert unit_frame(pts * 1e-80)[1] == 2.0**263  # below 2**-200: a frame


def test_declustering_on_dask_of_values_near_1e308():
    da = pytest.importorskip("dask.array")
    rng = np.random.default_rng(9)
    pts = np.vstack([rng.uniform(0, 1, (30, 2)), rng.uniform(0, 0.1, (30, 2))])
    vals = np.ldexp(rng.uniform(0.5, 1.0, 60), 1023)
    want, want_cell = declustering_weights(pts, vals)
    lazy, cell = declustering_weights(da.from_array(pts, chunks=(20, 2)), vals)
    assert cell == want_cell
    np.testing.assert_allclose(lazy.compute(), want, rtol=1e-12)
