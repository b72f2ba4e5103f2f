"""Rotations and angles: the axis conventions geoML's users rely on."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st
from numpy.testing import assert_allclose
from scipy.spatial.transform import Rotation

from geoml_math.geometry import (
    angles_from_rotation_matrix,
    azimuth_from_xy,
    dip_from_vec,
    rotation_matrix,
    rotation_matrix_from_points,
    vector_product,
)

AZ = st.floats(0.0, 360.0, exclude_max=True, allow_nan=False)
DIP = st.floats(0.0, 90.0, allow_nan=False)
RAKE = st.floats(-90.0, 90.0, allow_nan=False)
ANY = st.floats(-720.0, 720.0, allow_nan=False)

#: The half-turns about a local axis: reversing two rows keeps the frame.
HALF_TURNS = [np.diag(d) for d in [(1, 1, 1), (-1, -1, 1), (-1, 1, -1), (1, -1, -1)]]


def _unit(az_deg, plunge_deg=0.0):
    """A world vector along azimuth az plunging by plunge (down positive)."""
    a, p = np.deg2rad(az_deg), np.deg2rad(plunge_deg)
    return np.array([np.sin(a) * np.cos(p), np.cos(a) * np.cos(p), -np.sin(p)])


def _circular_difference(a, b):
    return (np.asarray(a) - np.asarray(b) + 180.0) % 360.0 - 180.0


def _read_only(x):
    arr = np.array(x, dtype=float)
    arr.flags.writeable = False
    return arr


# --------------------------------------------------------------------------
# rotation_matrix: named cases
# --------------------------------------------------------------------------


def test_zero_angles_give_the_identity():
    assert_allclose(rotation_matrix(), np.eye(3), atol=1e-15)


def test_azimuth_90_points_row_1_east_and_row_0_south():
    r = rotation_matrix(90, 0, 0)
    assert_allclose(r[1], [1, 0, 0], atol=1e-15)
    assert_allclose(r[0], [0, -1, 0], atol=1e-15)
    assert_allclose(r[2], [0, 0, 1], atol=1e-15)


@pytest.mark.parametrize("azimuth", [0.0, 30.0, 90.0, 135.0, 180.0, 270.0, 359.0])
def test_row_1_points_along_the_azimuth_clockwise_from_north(azimuth):
    assert_allclose(rotation_matrix(azimuth, 0, 0)[1], _unit(azimuth), atol=1e-15)


@pytest.mark.parametrize("azimuth", [0.0, 45.0, 200.0])
def test_row_0_is_horizontal_at_azimuth_plus_90_without_rake(azimuth):
    r = rotation_matrix(azimuth, 40.0, 0.0)
    assert_allclose(r[0], _unit(azimuth + 90.0), atol=1e-15)


def test_dip_30_plunges_row_1_thirty_degrees_down():
    r = rotation_matrix(0, 30, 0)
    assert_allclose(r[1], [0, np.cos(np.pi / 6), -0.5], atol=1e-15)
    assert dip_from_vec(r[1]) == pytest.approx(30.0)


@pytest.mark.parametrize("azimuth", [10.0, 120.0, 250.0])
@pytest.mark.parametrize("dip", [-60.0, -10.0, 30.0, 75.0])
def test_dip_plunges_row_1_along_its_azimuth(azimuth, dip):
    r = rotation_matrix(azimuth, dip, 0)
    assert_allclose(r[1], _unit(azimuth, dip), atol=1e-15)
    assert azimuth_from_xy(r[1, 0], r[1, 1]) == pytest.approx(azimuth)


def test_positive_rake_tilts_row_0_downward():
    r = rotation_matrix(0, 0, 30)
    assert_allclose(r[0], [np.cos(np.pi / 6), 0, -0.5], atol=1e-15)
    assert_allclose(r[1], [0, 1, 0], atol=1e-15)


@given(az=AZ, dip=st.floats(-89.0, 89.0), rake=st.floats(-179.0, 179.0))
def test_rake_turns_row_0_about_row_1(az, dip, rake):
    flat = rotation_matrix(az, dip, 0.0)
    r = rotation_matrix(az, dip, rake)
    t = np.deg2rad(rake)
    # row 1 is the axis: untouched
    assert_allclose(r[1], flat[1], atol=1e-14)
    # a turn by +rake about row 1 that takes row 0 toward -row 2 (downward)
    assert_allclose(r[0], np.cos(t) * flat[0] - np.sin(t) * flat[2], atol=1e-14)
    if 1e-6 < rake < 179:  # (below 1e-6 degrees the tilt may round to 0)
        assert r[0, 2] < 0


@given(az=AZ, dip=st.floats(-89.9, 89.9), rake=st.floats(-89.9, 89.9))
def test_row_2_is_the_upward_normal_when_not_overturned(az, dip, rake):
    r = rotation_matrix(az, dip, rake)
    assert r[2, 2] > 0
    assert_allclose(r[2], np.cross(r[0], r[1]), atol=1e-14)


@given(az=ANY, dip=ANY, rake=ANY)
def test_rotation_matrix_is_orthonormal_and_right_handed(az, dip, rake):
    r = rotation_matrix(az, dip, rake)
    assert_allclose(r @ r.T, np.eye(3), atol=1e-14)
    assert np.linalg.det(r) == pytest.approx(1.0)


def test_local_coordinates_map_to_world_by_right_multiplication():
    r = rotation_matrix(90, 0, 0)
    # a point one unit along the local y axis lands one unit east
    assert_allclose(np.array([0.0, 1.0, 0.0]) @ r, [1, 0, 0], atol=1e-15)


def test_rotation_matrix_matches_scipy_intrinsic_zxy():
    rng = np.random.default_rng(1)
    angles = rng.uniform(-360, 360, size=(500, 3))
    ours = rotation_matrix(angles[:, 0], angles[:, 1], angles[:, 2])
    theirs = Rotation.from_euler(
        "ZXY", np.c_[-angles[:, 0], -angles[:, 1], angles[:, 2]], degrees=True
    ).as_matrix()
    assert_allclose(ours, theirs.transpose(0, 2, 1), atol=1e-14)


def test_arrays_of_angles_give_a_stack_of_matrices():
    az = np.array([0.0, 90.0, 200.0])
    stack = rotation_matrix(az, 30.0, [0.0, 10.0, -20.0])
    assert stack.shape == (3, 3, 3)
    for i, (a, k) in enumerate(zip(az, [0.0, 10.0, -20.0])):
        assert_allclose(stack[i], rotation_matrix(a, 30.0, k))


def test_angles_that_do_not_broadcast_raise():
    with pytest.raises(ValueError, match="broadcast"):
        rotation_matrix([0.0, 1.0], [0.0, 1.0, 2.0])


@pytest.mark.parametrize(
    ("kwargs", "error", "match"),
    [
        ({"azimuth": "north"}, TypeError, "azimuth"),
        ({"dip": np.nan}, ValueError, "dip must be finite"),
        ({"rake": True}, TypeError, "rake"),
        ({"rake": [1 + 2j]}, TypeError, "rake"),
    ],
)
def test_rotation_matrix_rejects_bad_angles(kwargs, error, match):
    with pytest.raises(error, match=match):
        rotation_matrix(**kwargs)


# --------------------------------------------------------------------------
# angles_from_rotation_matrix
# --------------------------------------------------------------------------


@given(az=AZ, dip=st.floats(0.0, 89.99), rake=RAKE)
def test_angles_round_trip_over_the_canonical_range(az, dip, rake):
    got = angles_from_rotation_matrix(rotation_matrix(az, dip, rake))
    assert 0.0 <= got[0] < 360.0
    assert abs(_circular_difference(got[0], az)) < 1e-7
    assert got[1] == pytest.approx(dip, abs=1e-9)
    assert got[2] == pytest.approx(rake, abs=1e-7)


@given(az=AZ, dip=DIP, rake=RAKE)
def test_angles_rebuild_the_matrix_over_the_canonical_range(az, dip, rake):
    r = rotation_matrix(az, dip, rake)
    assert_allclose(rotation_matrix(*angles_from_rotation_matrix(r)), r, atol=1e-12)


@pytest.mark.parametrize(("az", "rake"), [(30.0, 20.0), (300.0, -50.0), (0.0, 0.0)])
def test_vertical_row_1_reports_zero_rake_and_the_whole_turn_as_azimuth(az, rake):
    r = rotation_matrix(az, 90.0, rake)
    got_az, got_dip, got_rake = angles_from_rotation_matrix(r)
    assert got_dip == 90.0
    assert got_rake == 0.0
    assert abs(_circular_difference(got_az, az + rake)) < 1e-9
    assert_allclose(rotation_matrix(got_az, got_dip, got_rake), r, atol=1e-14)


def test_negative_dip_is_folded():
    got = angles_from_rotation_matrix(rotation_matrix(10.0, -30.0, 5.0))
    assert_allclose(got, (190.0, 30.0, -5.0), atol=1e-12)


def test_folding_a_negative_dip_is_a_half_turn_about_row_2():
    r = rotation_matrix(10.0, -30.0, 5.0)
    folded = rotation_matrix(*angles_from_rotation_matrix(r))
    assert_allclose(folded, np.diag([-1.0, -1.0, 1.0]) @ r, atol=1e-14)


def test_overturned_rake_is_brought_back_by_180():
    got = angles_from_rotation_matrix(rotation_matrix(40.0, 20.0, 120.0))
    assert_allclose(got, (40.0, 20.0, -60.0), atol=1e-12)


def test_any_rotation_maps_into_the_canonical_ranges_up_to_a_half_turn():
    r = Rotation.random(2000, random_state=3).as_matrix()
    az, dip, rake = angles_from_rotation_matrix(r)
    assert az.shape == dip.shape == rake.shape == (2000,)
    assert ((az >= 0) & (az < 360)).all()
    assert ((dip >= 0) & (dip <= 90)).all()
    assert ((rake >= -90) & (rake <= 90)).all()
    rebuilt = rotation_matrix(az, dip, rake)
    err = np.min([np.abs(g @ r - rebuilt).max(axis=(1, 2)) for g in HALF_TURNS], axis=0)
    assert err.max() < 1e-12


def test_a_stack_of_matrices_gives_arrays_of_angles():
    az = np.array([10.0, 100.0, 350.0])
    got = angles_from_rotation_matrix(rotation_matrix(az, [5.0, 45.0, 80.0], 0.0))
    assert_allclose(got[0], az)
    assert_allclose(got[1], [5.0, 45.0, 80.0])


@pytest.mark.parametrize("azimuth", [0.0, 45.0, 90.0, 180.0, 300.0])
def test_two_by_two_matrix_gives_the_azimuth_of_its_second_row(azimuth):
    a = np.deg2rad(azimuth)
    r2 = np.array([[np.cos(a), -np.sin(a)], [np.sin(a), np.cos(a)]])
    got = angles_from_rotation_matrix(r2)
    assert isinstance(got, float)
    assert abs(_circular_difference(got, azimuth)) < 1e-12
    # it is the 3-D matrix's upper-left block, and its second row decides
    assert_allclose(rotation_matrix(azimuth)[:2, :2], r2, atol=1e-15)


def test_angles_from_rotation_matrix_does_not_write_into_its_input():
    r = _read_only(rotation_matrix(20, 30, 40))
    angles_from_rotation_matrix(r)
    assert_allclose(r, rotation_matrix(20, 30, 40))


@pytest.mark.parametrize(
    ("matrix", "match"),
    [
        (np.eye(4), "shape"),
        (np.ones(3), "shape"),
        (2 * np.eye(3), "proper rotation"),
        (np.diag([1.0, 1.0, -1.0]), "proper rotation"),
        (np.full((3, 3), np.nan), "finite"),
    ],
)
def test_angles_from_rotation_matrix_rejects_what_is_not_a_rotation(matrix, match):
    with pytest.raises(ValueError, match=match):
        angles_from_rotation_matrix(matrix)


# --------------------------------------------------------------------------
# azimuth_from_xy and dip_from_vec
# --------------------------------------------------------------------------


@pytest.mark.parametrize(
    ("x", "y", "azimuth"),
    [(0, 1, 0.0), (1, 1, 45.0), (1, 0, 90.0), (0, -1, 180.0), (-1, 0, 270.0)],
)
def test_azimuth_from_xy_is_clockwise_from_north(x, y, azimuth):
    assert azimuth_from_xy(x, y) == pytest.approx(azimuth)


def test_azimuth_of_the_zero_vector_is_90():
    assert azimuth_from_xy(0.0, 0.0) == 90.0


@given(x=st.floats(-1e6, 1e6), y=st.floats(-1e6, 1e6))
def test_azimuth_is_wrapped_to_zero_through_360(x, y):
    az = azimuth_from_xy(x, y)
    assert 0.0 <= az < 360.0
    expected = 90.0 - np.degrees(np.arctan2(y, x))
    assert abs(_circular_difference(az, expected)) < 1e-9


def test_azimuth_just_west_of_north_is_below_360():
    assert 0.0 <= azimuth_from_xy(-1e-300, 1.0) < 360.0


def test_azimuth_from_xy_takes_arrays_and_broadcasts():
    got = azimuth_from_xy(np.array([[0.0, 1.0, 0.0]]), np.array([[1.0], [-1.0]]))
    assert got.shape == (2, 3)
    assert_allclose(got, [[0.0, 45.0, 0.0], [180.0, 135.0, 180.0]])


@pytest.mark.parametrize(
    ("vec", "dip"),
    [
        ([0, 1, 0], 0.0),
        ([0, 1, -1], 45.0),
        ([1, 0, 1], -45.0),
        ([0, 0, -2], 90.0),
        ([0, 0, 3], -90.0),
        ([0, 0, 0], 0.0),
    ],
)
def test_dip_from_vec_is_positive_downward(vec, dip):
    assert dip_from_vec(vec) == pytest.approx(dip)


def test_dip_from_vec_takes_rows():
    got = dip_from_vec(np.array([[0, 1, -1], [3, 4, 0], [0, 0, 1]], dtype=float))
    assert got.shape == (3,)
    assert_allclose(got, [45.0, 0.0, -90.0])


@given(az=AZ, dip=st.floats(-90, 90), rake=ANY)
def test_dip_from_vec_reads_the_dip_of_row_1(az, dip, rake):
    assert dip_from_vec(rotation_matrix(az, dip, rake)[1]) == pytest.approx(
        dip, abs=1e-9
    )


@pytest.mark.parametrize("shape", [(2,), (4,), (2, 2), (1, 3, 3), ()])
def test_dip_from_vec_rejects_other_shapes(shape):
    with pytest.raises(ValueError, match=r"\(3,\) or \(n, 3\)"):
        dip_from_vec(np.ones(shape))


# --------------------------------------------------------------------------
# rotation_matrix_from_points
# --------------------------------------------------------------------------


def _cloud(spread, rotation, n=400, seed=0, offset=0.0):
    rng = np.random.default_rng(seed)
    local = rng.standard_normal((n, 3)) * spread
    return local @ rotation + offset


def test_principal_axes_come_in_the_order_second_first_third():
    r_true = rotation_matrix(35.0, 25.0, 10.0)
    pts = _cloud([3.0, 10.0, 0.3], r_true)
    r = rotation_matrix_from_points(pts)
    spread = (pts - pts.mean(axis=0)) @ r.T
    var = spread.var(axis=0)
    assert var[1] > var[0] > var[2]
    for got, want in zip(r, r_true):
        assert abs(got @ want) == pytest.approx(1.0, abs=1e-3)


def test_principal_axes_match_the_eigenvectors_of_the_covariance():
    pts = _cloud([2.0, 7.0, 0.5], rotation_matrix(100.0, 60.0, -30.0), seed=4)
    _, vec = np.linalg.eigh(np.cov(pts.T))  # ascending eigenvalues
    want = vec[:, [1, 2, 0]].T
    got = rotation_matrix_from_points(pts)
    assert_allclose(np.abs(np.sum(got * want, axis=1)), 1.0, atol=1e-9)


@given(seed=st.integers(0, 2**32 - 1))
def test_principal_axes_are_signed_and_right_handed(seed):
    rng = np.random.default_rng(seed)
    pts = rng.standard_normal((30, 3)) * rng.uniform(0.1, 10.0, 3)
    r = rotation_matrix_from_points(pts)
    assert_allclose(r @ r.T, np.eye(3), atol=1e-12)
    assert np.linalg.det(r) == pytest.approx(1.0)
    biggest = r[np.arange(3), np.argmax(np.abs(r), axis=1)]
    assert biggest[0] > 0 and biggest[2] > 0
    # row 1 is positive too unless it had to flip to make the frame right-handed
    if biggest[1] < 0:
        flipped = r.copy()
        flipped[1] *= -1
        assert np.linalg.det(flipped) < 0


def test_row_1_is_negated_to_make_the_frame_right_handed():
    # most spread along z, then x, least along y: (x, z, y) is left-handed
    pts = np.array(
        [[0, 0, -5], [0, 0, 5], [-2, 0, 0], [2, 0, 0], [0, -0.5, 0], [0, 0.5, 0]],
        dtype=float,
    )
    assert_allclose(
        rotation_matrix_from_points(pts),
        [[1, 0, 0], [0, 0, -1], [0, 1, 0]],
        atol=1e-12,
    )


def test_principal_axes_do_not_move_with_mine_grid_offsets():
    r_true = rotation_matrix(35.0, 25.0, 10.0)
    near = rotation_matrix_from_points(_cloud([3.0, 10.0, 0.3], r_true))
    far = rotation_matrix_from_points(
        _cloud([3.0, 10.0, 0.3], r_true, offset=[6e5, 6e6, 1e3])
    )
    assert_allclose(far, near, atol=1e-7)


def test_rotation_matrix_from_points_needs_three_points():
    with pytest.raises(ValueError, match="at least 3 rows"):
        rotation_matrix_from_points([[0, 0, 0], [1, 0, 0]])


def test_rotation_matrix_from_points_does_not_write_into_its_input():
    pts = _read_only(_cloud([1.0, 2.0, 3.0], np.eye(3), n=20))
    before = pts.copy()
    rotation_matrix_from_points(pts)
    assert_allclose(pts, before)


# --------------------------------------------------------------------------
# vector_product
# --------------------------------------------------------------------------


def test_vector_product_of_x_and_y_is_z():
    assert_allclose(vector_product([1, 0, 0], [0, 1, 0]), [0, 0, 1])


@given(seed=st.integers(0, 2**32 - 1))
def test_vector_product_matches_numpy_cross(seed):
    rng = np.random.default_rng(seed)
    a, b = rng.standard_normal((2, 7, 3))
    assert_allclose(vector_product(a, b), np.cross(a, b), rtol=1e-12, atol=1e-14)


def test_vector_product_broadcasts_one_vector_against_rows():
    rows = np.array([[1.0, 0, 0], [0, 1, 0], [0, 0, 1]])
    assert_allclose(vector_product(rows, [0, 0, 1]), np.cross(rows, [0, 0, 1]))
    assert_allclose(vector_product([0, 0, 1], rows), np.cross([0, 0, 1], rows))


def test_vector_product_does_not_write_into_its_inputs():
    a, b = _read_only([[1, 2, 3]]), _read_only([[4, 5, 6]])
    assert_allclose(vector_product(a, b), [[-3, 6, -3]])


@pytest.mark.parametrize(
    ("a", "b", "match"),
    [
        (np.ones(2), np.ones(3), "vec1"),
        (np.ones((2, 3)), np.ones((2, 2)), "vec2"),
        (np.ones((2, 3)), np.ones((3, 3)), "same number of rows"),
    ],
)
def test_vector_product_rejects_bad_shapes(a, b, match):
    with pytest.raises(ValueError, match=match):
        vector_product(a, b)


@pytest.mark.parametrize("scale", [1.0, 1e300, 1.7e308])
def test_dip_from_vec_near_the_top_of_float64_is_the_dip_of_the_direction(scale):
    """Fuzz seed 4, geometry.dip_from_vec[68]: hypot overflowed (a
    RuntimeWarning, an error under the suite's filter) on a 1.8e308 vector."""
    vec = np.array([[1.0, 1.0, -1.0], [0.0, 1.0, -1.0], [1.0, 0.0, 0.0]]) * scale
    assert_allclose(
        dip_from_vec(vec), [np.degrees(np.arctan(1 / np.sqrt(2))), 45.0, 0.0]
    )
