"""geoml_math.rbf: solve_hermite, field and HermiteRBF."""

from __future__ import annotations

import numpy as np
import pytest
import tensorflow as tf

from geoml_math import geometry
from geoml_math.rbf import HermiteRBF, field, solve_hermite

pytestmark = pytest.mark.tf

BASES = ["cubic", "thin_plate", "linear"]
MINE = np.array([5.5e5, 6.0e6, 1.2e3])
RADIUS = 50.0


def fibonacci_sphere(n):
    """n unit vectors spread evenly over the sphere."""
    i = np.arange(n) + 0.5
    polar = np.arccos(1.0 - 2.0 * i / n)
    azim = np.pi * (1.0 + 5.0**0.5) * i
    return np.column_stack(
        [np.cos(azim) * np.sin(polar), np.sin(azim) * np.sin(polar), np.cos(polar)]
    )


def sphere_axes(centre, half=60.0, nodes=41):
    return [c + np.linspace(-half, half, nodes) for c in centre]


def signed_volume(points, triangles):
    p = points - points.mean(axis=0)
    a, b, c = p[triangles[:, 0]], p[triangles[:, 1]], p[triangles[:, 2]]
    return float(np.einsum("ij,ij->", a, np.cross(b, c)) / 6.0)


def read_only(a):
    a = np.array(a, dtype=float)
    a.setflags(write=False)
    return a


@pytest.fixture(scope="module")
def unit():
    return fibonacci_sphere(300)


@pytest.fixture(scope="module")
def mine_sphere(unit):
    return HermiteRBF(MINE + RADIUS * unit, normals=unit)


@pytest.fixture(scope="module")
def mine_contour(mine_sphere):
    return mine_sphere.contour(sphere_axes(MINE))


def smooth_heights(n, seed=0):
    """n scattered (x, y) locations and the heights of a smooth surface."""
    rng = np.random.default_rng(seed)
    xy = rng.uniform(0.0, 1000.0, size=(n, 2))
    z = 30.0 * np.sin(xy[:, 0] / 300.0) * np.cos(xy[:, 1] / 400.0) + 0.01 * xy[:, 0]
    return xy, z


# --------------------------------------------------------------- reproduction
@pytest.mark.parametrize("basis", BASES)
def test_field_reproduces_every_value_to_1e8_of_the_data_scale(basis):
    xy, z = smooth_heights(120)
    pts = np.column_stack([xy, z]) + MINE
    values = np.sin(xy[:, 0] / 100.0) * 40.0
    rbf = HermiteRBF(pts, values, normals=False, basis=basis)
    data_scale = max(np.abs(values).max(), rbf.scale)
    assert np.abs(rbf(pts) - values).max() <= 1e-8 * data_scale
    assert rbf.max_residual <= 1e-8 * data_scale


def test_sphere_fit_reproduces_zero_values_and_given_gradients(mine_sphere, unit):
    value, gradient = mine_sphere.evaluate(MINE + RADIUS * unit)
    assert np.abs(value).max() <= 1e-8 * mine_sphere.scale
    np.testing.assert_allclose(gradient, unit, atol=1e-8)


@pytest.mark.parametrize("basis", ["thin_plate", "linear"])
def test_off_surface_bases_point_the_gradient_along_each_normal(basis, unit):
    rbf = HermiteRBF(MINE + RADIUS * unit, normals=unit, basis=basis)
    g = rbf.gradient(MINE + RADIUS * unit)
    cos = np.einsum("ij,ij->i", g, unit) / np.linalg.norm(g, axis=1)
    assert cos.min() > 0.95


@pytest.mark.parametrize("basis", BASES)
def test_field_is_negative_behind_the_normals_and_positive_ahead(basis, unit):
    rbf = HermiteRBF(MINE + RADIUS * unit, normals=unit, basis=basis)
    ahead = rbf(MINE + 1.1 * RADIUS * unit)
    behind = rbf(MINE + 0.9 * RADIUS * unit)
    assert (ahead > 0).all() and (behind < 0).all()


# --------------------------------------------------------------- the sphere
def test_sphere_contour_at_mine_coordinates_is_closed(mine_contour):
    assert mine_contour.closed is True
    assert mine_contour.name == "implicit"


def test_sphere_contour_has_no_open_or_reversed_edges(mine_contour):
    assert tuple(
        geometry.edge_defects(mine_contour.points, mine_contour.triangles)
    ) == (
        0,
        0,
    )


def test_sphere_contour_vertices_lie_within_one_percent_of_the_radius(mine_contour):
    r = np.linalg.norm(mine_contour.points - MINE, axis=1)
    assert np.abs(r - RADIUS).max() < 0.01 * RADIUS


def test_sphere_contour_faces_along_the_given_normals(mine_contour):
    assert signed_volume(mine_contour.points, mine_contour.triangles) > 0
    radial = mine_contour.points - MINE
    radial /= np.linalg.norm(radial, axis=1, keepdims=True)
    assert np.einsum("ij,ij->i", mine_contour.normals, radial).min() > 0.99


def test_same_fit_at_the_origin_gives_the_same_surface_shifted(unit, mine_contour):
    rbf = HermiteRBF(RADIUS * unit, normals=unit)
    at_origin = rbf.contour(sphere_axes(np.zeros(3)))
    assert at_origin.triangles.shape == mine_contour.triangles.shape
    np.testing.assert_array_equal(at_origin.triangles, mine_contour.triangles)
    np.testing.assert_allclose(at_origin.points + MINE, mine_contour.points, atol=1e-6)


def test_contour_accepts_an_object_with_a_grid_attribute(mine_sphere):
    class Grid:
        grid = sphere_axes(MINE, nodes=13)

    again = mine_sphere.contour(Grid(), name="ore")
    plain = mine_sphere.contour(sphere_axes(MINE, nodes=13))
    assert again.name == "ore"
    np.testing.assert_array_equal(again.points, plain.points)


def test_contour_in_2d_gives_the_zero_contour_lines():
    angle = np.linspace(0, 2 * np.pi, 40, endpoint=False)
    ring = np.column_stack([np.cos(angle), np.sin(angle)])
    rbf = HermiteRBF(MINE[:2] + 20.0 * ring, normals=ring)
    lines = rbf.contour([c + np.linspace(-30, 30, 61) for c in MINE[:2]])
    assert len(lines) == 1
    r = np.linalg.norm(lines[0] - MINE[:2], axis=1)
    assert np.abs(r - 20.0).max() < 0.2
    np.testing.assert_array_equal(lines[0][0], lines[0][-1])


def test_contour_in_one_piece_is_welded_like_the_chunked_contour():
    # a plane through grid nodes (z = 100): marching cubes repeats each vertex
    # that sits on a node (312 vertices, 306 distinct) unless they are merged
    g = np.linspace(-10, 10, 9)
    x, y = np.meshgrid(g, g)
    plane = np.column_stack([x.ravel(), y.ravel(), 0.1 * x.ravel()]) + [7e6, 7e6, 100]
    rbf = HermiteRBF(plane, normals=(plane[:1], np.array([[0, 0, 1.0]])))
    axes = [np.linspace(7e6 - 8, 7e6 + 8, 17)] * 2 + [np.linspace(90, 110, 21)]
    whole = rbf.contour(axes)
    pieces = rbf.contour(axes, chunk=5)
    assert len(whole.points) == len(pieces.points) == 306
    assert len(np.unique(whole.points, axis=0)) == len(whole.points)
    assert len(whole.triangles) == len(pieces.triangles)
    assert geometry.open_edges(
        whole.points, whole.triangles, precision=None
    ) == geometry.open_edges(pieces.points, pieces.triangles, precision=None)
    np.testing.assert_allclose(
        np.sort(whole.points, axis=0), np.sort(pieces.points, axis=0), atol=1e-6
    )


def test_contour_refuses_an_uneven_axis(mine_sphere):
    axes = sphere_axes(MINE)
    axes[1] = np.concatenate([axes[1][:10], axes[1][11:]])
    with pytest.raises(ValueError, match="evenly spaced"):
        mine_sphere.contour(axes)


# --------------------------------------------------------------- ill-posed input
@pytest.mark.parametrize("basis", BASES)
def test_single_normal_plus_on_surface_points_pins_the_sign(basis):
    g = np.linspace(-10.0, 10.0, 5)
    x, y = np.meshgrid(g, g)
    pts = np.column_stack([x.ravel(), y.ravel(), np.zeros(x.size)]) + MINE
    normal = (MINE[None, :], np.array([[0.0, 0.0, 1.0]]))
    rbf = HermiteRBF(pts, normals=normal, basis=basis)
    assert rbf(MINE + [[3.0, -2.0, 4.0]])[0] > 0
    assert rbf(MINE + [[3.0, -2.0, -4.0]])[0] < 0


def test_all_values_zero_without_normals_raises_saying_why():
    pts = np.random.default_rng(1).normal(size=(20, 3))
    with pytest.raises(ValueError, match="all values are zero.*no surface to find"):
        HermiteRBF(pts, normals=False)


def test_duplicated_points_with_conflicting_values_raise_naming_them():
    pts = np.random.default_rng(2).normal(size=(20, 3))
    pts[7] = pts[3]
    values = np.arange(20.0)
    with pytest.raises(ValueError, match="points 3 and 7 are duplicates"):
        HermiteRBF(pts, values, normals=False)


def test_duplicated_points_with_equal_values_are_merged_with_a_warning():
    pts = np.random.default_rng(2).normal(size=(20, 3))
    pts[7] = pts[3]
    values = np.arange(20.0)
    values[7] = values[3]
    with pytest.warns(UserWarning, match="duplicate points"):
        rbf = HermiteRBF(pts, values, normals=False)
    assert 7 not in rbf.kept
    assert np.isfinite(rbf(pts)).all()
    assert rbf.max_residual < 1e-9


@pytest.mark.parametrize("basis", BASES)
def test_a_duplicate_without_a_normal_merges_with_the_copy_that_has_one(basis, unit):
    pts = MINE + RADIUS * unit
    doubled = np.vstack([pts, pts[:3]])
    # the copies at the end carry the normals, the originals NaN rows
    normals = np.vstack([unit, unit[:3]])
    normals[:3] = np.nan
    with pytest.warns(UserWarning, match="duplicate points"):
        rbf = HermiteRBF(doubled, normals=normals, basis=basis)
    np.testing.assert_array_equal(rbf.kept, np.arange(3, 303))
    np.testing.assert_array_equal(rbf.gradient_points, doubled[3:])
    assert np.abs(rbf(doubled)).max() <= 1e-8 * rbf.scale
    g = rbf.gradient(pts[:3])
    cos = np.einsum("ij,ij->i", g, unit[:3]) / np.linalg.norm(g, axis=1)
    assert cos.min() > (0.999999 if basis == "cubic" else 0.95)


@pytest.mark.parametrize("basis", BASES)
def test_a_single_point_with_a_normal_pins_a_field(basis):
    point = np.array([[1.0, 2.0, 3.0]])
    normal = np.array([[0.0, 0.6, 0.8]])
    if basis == "cubic":
        rbf = HermiteRBF(point, normals=normal, basis=basis)
    else:  # off-surface points along the normal: a line, so warn and fall back
        with pytest.warns(UserWarning, match="collinear|coplanar"):
            rbf = HermiteRBF(point, normals=normal, basis=basis)
    value, gradient = rbf.evaluate(np.vstack([point, point + 2.0 * normal]))
    assert abs(value[0]) < 1e-12
    assert value[1] > 0  # positive ahead of the normal
    unit_g = gradient / np.linalg.norm(gradient, axis=1, keepdims=True)
    np.testing.assert_allclose(unit_g, np.vstack([normal, normal]), atol=1e-9)
    np.testing.assert_allclose(gradient[0], normal[0], atol=1e-9)
    assert rbf(point - 2.0 * normal)[0] < 0


@pytest.mark.parametrize("basis", ["thin_plate", "linear"])
def test_coplanar_points_and_normals_fit_with_a_warning(basis):
    # points on a line in 3-D, normals all along z: centres and off-surface
    # points lie in the x-z plane, so the drift in y is left open
    pts = np.column_stack([np.linspace(0.0, 10.0, 6), np.zeros(6), np.zeros(6)])
    normals = np.tile([0.0, 0.0, 1.0], (6, 1))
    with pytest.warns(UserWarning, match="coplanar.*least squares"):
        rbf = HermiteRBF(pts + MINE, normals=normals, basis=basis)
    assert rbf.max_residual < 1e-9
    assert rbf(MINE + [[5.0, 0.0, 1.0]])[0] > 0
    assert rbf(MINE + [[5.0, 0.0, -1.0]])[0] < 0
    g = rbf.gradient(MINE + [[5.0, 0.0, 0.0]])
    assert abs(g[0, 1]) < 1e-9 and g[0, 2] > 0


@pytest.mark.parametrize("basis", BASES)
def test_coplanar_centres_with_a_linear_drift_raise_naming_the_cause(basis):
    xy = np.random.default_rng(3).uniform(size=(30, 2))
    pts = np.column_stack([xy, np.full(30, 5.0)])
    with pytest.raises(ValueError, match="coplanar.*drift"):
        HermiteRBF(pts, xy[:, 0], normals=False, basis=basis)


def test_collinear_centres_in_2d_raise_naming_the_cause():
    pts = np.column_stack([np.arange(10.0), 2.0 * np.arange(10.0)])
    with pytest.raises(ValueError, match="collinear"):
        HermiteRBF(pts, np.arange(10.0), normals=False)


def test_unknown_basis_lists_the_choices():
    with pytest.raises(ValueError, match="'cubic', 'thin_plate', 'linear'"):
        HermiteRBF(np.eye(3), np.arange(3.0), normals=False, basis="gaussian")


def test_misaligned_normals_raise_with_the_shape_seen():
    with pytest.raises(ValueError, match=r"got shape \(2, 3\)"):
        HermiteRBF(np.eye(3), normals=np.ones((2, 3)))


def test_a_partly_nan_normal_row_raises():
    normals = np.eye(3)
    normals[1, 0] = np.nan
    with pytest.raises(ValueError, match="row 1 is partly NaN"):
        HermiteRBF(np.eye(3), normals=normals)


def test_a_dense_system_too_large_to_hold_raises_before_allocating():
    xy, z = smooth_heights(25_000)
    # solver="auto" takes the partition there (issue 17); asked for, the
    # dense solve still refuses before allocating, and names the way out
    with pytest.raises(ValueError, match="dense system would have 25003 unknowns"):
        HermiteRBF(xy, z, normals=False, solver="dense")
    with pytest.raises(ValueError, match="solver='partition'"):
        HermiteRBF(xy, z, normals=False, solver="dense")


# --------------------------------------------------------------- normals forms
def test_aligned_normals_with_nan_rows_equal_the_same_normals_as_a_pair(unit):
    pts = RADIUS * unit[:80]
    aligned = unit[:80].copy()
    aligned[1::2] = np.nan
    a = HermiteRBF(pts, normals=aligned)
    b = HermiteRBF(pts, normals=(pts[::2], unit[:80:2]))
    probe = np.random.default_rng(4).normal(scale=40.0, size=(50, 3))
    np.testing.assert_allclose(a(probe), b(probe), atol=1e-9 * RADIUS)
    np.testing.assert_array_equal(a.gradient_points, pts[::2])


def test_working_gradients_are_the_normals_times_the_scale(mine_sphere, unit):
    locations, vectors = mine_sphere.working_gradients
    np.testing.assert_allclose(vectors / mine_sphere.scale, unit, atol=1e-12)
    np.testing.assert_allclose(
        locations, mine_sphere.to_working(MINE + RADIUS * unit).numpy(), atol=1e-12
    )
    np.testing.assert_allclose(mine_sphere.gradient_points, MINE + RADIUS * unit)


def test_values_only_has_no_gradient_points():
    xy, z = smooth_heights(30)
    rbf = HermiteRBF(xy, z, normals=False)
    assert rbf.working_gradients is None
    assert rbf.gradient_points.shape == (0, 2)


def test_derived_normals_make_the_field_positive_inside_a_convex_body(unit):
    rbf = HermiteRBF(MINE + RADIUS * unit, normals=None, k=12)
    assert rbf(MINE[None, :])[0] > 0
    assert rbf(MINE + 1.5 * RADIUS * unit[:10]).max() < 0


def test_derived_normals_contour_is_wound_inward(unit):
    rbf = HermiteRBF(MINE + RADIUS * unit, normals=None)
    surface = rbf.contour(sphere_axes(MINE, nodes=25))
    assert surface.closed
    assert signed_volume(surface.points, surface.triangles) < 0


def test_inputs_are_never_written_into(unit):
    pts = read_only(RADIUS * unit[:60])
    normals = read_only(unit[:60])
    values = read_only(np.zeros(60))
    rbf = HermiteRBF(pts, values, normals=normals)
    rbf.evaluate(pts)
    np.testing.assert_array_equal(pts, RADIUS * unit[:60])


# --------------------------------------------------------------- transform
@pytest.fixture(scope="module")
def squashed(unit):
    """A sphere of radius 100 seen in a frame squashed 4x along z."""
    m = np.diag([1.0, 1.0, 4.0])
    sphere = 100.0 * unit[::2]
    ellipsoid = sphere @ np.linalg.inv(m)
    # the ellipsoid's unit normals in the caller's frame (the class rescales
    # normals to unit length there, issue 17): their images through inv(M).T
    # are the sphere's normals, of lengths 1 / |unit @ M.T| row by row
    caller = unit[::2] @ m.T
    length = np.linalg.norm(caller, axis=1)
    fitted = HermiteRBF(ellipsoid, normals=caller / length[:, None], transform=m)
    # the reference fits those images on the sphere with the functional core,
    # which takes gradients as given (HermiteRBF would rescale them)
    c = tf.constant(sphere, tf.float64)
    g = tf.constant(unit[::2] / length[:, None], tf.float64)
    alpha, beta, drift = solve_hermite(c, tf.zeros(len(sphere), tf.float64), c, g)

    def reference(y):
        y = tf.constant(y, tf.float64)
        return field(y, c, alpha, c, beta, drift)[0].numpy()

    return m, fitted, reference


def test_an_anisotropic_transform_stretches_the_field_as_expected(squashed):
    m, fitted, reference = squashed
    probe = np.random.default_rng(5).uniform(-120, 120, size=(200, 3))
    np.testing.assert_allclose(fitted(probe), reference(probe @ m), atol=1e-8 * 100)


def test_squashed_sphere_contours_as_an_ellipsoid(squashed):
    _, fitted, _ = squashed
    axes = [np.linspace(-110, 110, 23)] * 2 + [np.linspace(-30, 30, 25)]
    surface = fitted.contour(axes)
    p = surface.points
    radius = np.sqrt(p[:, 0] ** 2 + p[:, 1] ** 2 + (4.0 * p[:, 2]) ** 2)
    assert surface.closed
    assert np.abs(radius - 100.0).max() < 2.0


def test_a_callable_transform_equals_the_same_matrix(squashed, unit):
    m, fitted, _ = squashed
    ellipsoid = 100.0 * unit[::2] @ np.linalg.inv(m)
    mt = tf.constant(m, tf.float64)
    as_callable = HermiteRBF(
        ellipsoid, normals=unit[::2] @ m.T, transform=lambda x: tf.matmul(x, mt)
    )
    probe = np.random.default_rng(6).uniform(-120, 120, size=(50, 3))
    v1, g1 = fitted.evaluate(probe)
    v2, g2 = as_callable.evaluate(probe)
    np.testing.assert_allclose(v2, v1, atol=1e-9)
    np.testing.assert_allclose(g2, g1, atol=1e-9)


def test_gradient_in_caller_coordinates_matches_finite_differences(squashed):
    _, fitted, _ = squashed
    x = np.array([[30.0, -20.0, 10.0], [5.0, 60.0, -7.0]])
    h = 1e-4
    fd = np.column_stack(
        [(fitted(x + h * e) - fitted(x - h * e)) / (2 * h) for e in np.eye(3)]
    )
    np.testing.assert_allclose(fitted.gradient(x), fd, rtol=1e-6, atol=1e-7)


# --------------------------------------------------------------- max_error
def smooth_surface_points(n, seed=7):
    """Points of a smooth sheet z = h(x, y) and its unit upward normals."""
    rng = np.random.default_rng(seed)
    xy = rng.uniform(0.0, 1000.0, size=(n, 2))
    z = 30.0 * np.sin(xy[:, 0] / 300.0) * np.cos(xy[:, 1] / 400.0)
    dzdx = 0.1 * np.cos(xy[:, 0] / 300.0) * np.cos(xy[:, 1] / 400.0)
    dzdy = -0.075 * np.sin(xy[:, 0] / 300.0) * np.sin(xy[:, 1] / 400.0)
    normals = np.column_stack([-dzdx, -dzdy, np.ones(n)])
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    return np.column_stack([xy, z]) + MINE, normals


@pytest.fixture(scope="module", params=BASES)
def thinned(request):
    pts, normals = smooth_surface_points(400)
    rbf = HermiteRBF(pts, normals=normals, basis=request.param, max_error=0.05, seed=1)
    return pts, rbf


def test_max_error_leaves_every_point_within_the_budget(thinned):
    pts, rbf = thinned
    assert np.abs(rbf(pts)).max() <= 0.05
    assert rbf.max_residual <= 0.05


def test_max_error_kept_is_sorted_unique_indices_into_the_points_given(thinned):
    pts, rbf = thinned
    kept = rbf.kept
    assert kept.dtype.kind == "i"
    assert (np.diff(kept) > 0).all()
    assert kept.min() >= 0 and kept.max() < len(pts)
    assert rbf.n_centres == len(kept) < len(pts)


def test_max_error_fit_carries_the_normals_of_the_kept_points(thinned):
    pts, rbf = thinned
    np.testing.assert_array_equal(rbf.gradient_points, pts[rbf.kept])


def test_max_error_with_a_seed_is_reproducible():
    pts, normals = smooth_surface_points(300)
    a = HermiteRBF(pts, normals=normals, max_error=0.05, seed=np.random.default_rng(9))
    b = HermiteRBF(pts, normals=normals, max_error=0.05, seed=np.random.default_rng(9))
    np.testing.assert_array_equal(a.kept, b.kept)


def test_max_error_with_fifty_points_or_fewer_keeps_them_all():
    pts, normals = smooth_surface_points(50)
    rbf = HermiteRBF(pts, normals=normals, max_error=10.0, seed=0)
    np.testing.assert_array_equal(rbf.kept, np.arange(50))


def test_max_error_on_a_smooth_surface_keeps_a_small_fraction():
    # 5e3 values of a smooth height surface in 2-D keep this test fast on a
    # shared machine; tests/benchmarks/bench_rbf.py fits 2e4 and 1e5 points.
    xy, z = smooth_heights(5_000)
    rbf = HermiteRBF(xy, z, normals=False, max_error=0.01, seed=0)
    assert np.abs(rbf(xy) - z).max() <= 0.01
    assert rbf.n_centres <= 0.2 * len(xy)


# --------------------------------------------------------------- evaluation
def test_chunked_evaluation_equals_unchunked(mine_sphere):
    probe = MINE + np.random.default_rng(8).normal(scale=40.0, size=(500, 3))
    v1, g1 = mine_sphere.evaluate(probe, memory_budget=2_500_000)
    v2, g2 = mine_sphere.evaluate(probe, memory_budget=2**30)
    np.testing.assert_allclose(v1, v2, rtol=0, atol=1e-12 * RADIUS)
    np.testing.assert_allclose(g1, g2, rtol=0, atol=1e-12)
    np.testing.assert_array_equal(mine_sphere(probe, memory_budget=2_500_000), v1)


def test_call_gives_the_value_evaluate_gives(mine_sphere):
    probe = MINE + np.random.default_rng(10).normal(scale=40.0, size=(20, 3))
    np.testing.assert_allclose(mine_sphere(probe), mine_sphere.evaluate(probe)[0])
