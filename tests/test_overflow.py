"""Overflowing input: coordinates of 1e308, 1e200, 1e155, subnormals.

Every finite coordinate is accepted at the door.  A measure whose answer
float64 cannot hold (the area of points spread over 1e200) is a ValueError
naming the argument, the spread seen and the limit; everything else comes
back finite and right, computed in units scaled by a power of two, and no
RuntimeWarning, OverflowError or LinAlgError escapes (the whole module runs
with RuntimeWarnings as errors).
"""

from __future__ import annotations

import numpy as np
import pytest
from _meshes import box

from geoml_math.geometry import (
    angles_from_rotation_matrix,
    area,
    bounding_box,
    rotation_matrix,
    rotation_matrix_from_points,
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
