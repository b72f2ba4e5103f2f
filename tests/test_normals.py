"""point_normals: PCA normals with minimum-spanning-tree sign propagation."""

from __future__ import annotations

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from geoml_math.geometry import point_normals
from geoml_math.geometry._normals import _smallest_eigenvectors_3x3
from tests._meshes import read_only

MINE = np.array([6.2e6, 7.1e6, 350.0])


def sphere(n=800, radius=10.0, centre=(0.0, 0.0, 0.0)):
    """An even (Fibonacci) sample of a sphere, in a scrambled order."""
    i = np.arange(n) + 0.5
    z = 1 - 2 * i / n
    r = np.sqrt(1 - z * z)
    phi = np.pi * (1 + 5**0.5) * i
    u = np.c_[r * np.cos(phi), r * np.sin(phi), z]
    u = u[np.random.default_rng(n).permutation(n)]
    return radius * u + np.asarray(centre, dtype=float), u


def inward_dots(normals, points, centre):
    to_centre = np.asarray(centre) - points
    to_centre /= np.linalg.norm(to_centre, axis=1)[:, None]
    return np.einsum("ij,ij->i", normals, to_centre)


# --- the promises -----------------------------------------------------------


@pytest.mark.parametrize("offset", [np.zeros(3), MINE], ids=["origin", "mine-grid"])
def test_normals_of_a_sphere_point_inward_with_concave(offset):
    points, _ = sphere(centre=offset)
    normals = point_normals(points)
    dots = inward_dots(normals, points, offset)
    assert (dots > 0).all()
    assert dots.min() > 0.99  # and they are the sphere's normals


def test_normals_are_unit_vectors():
    points, _ = sphere(500)
    normals = point_normals(points, k=8)
    assert normals.shape == (500, 3) and normals.dtype == np.float64
    np.testing.assert_allclose(np.linalg.norm(normals, axis=1), 1.0, rtol=1e-12)


@given(
    direction=st.tuples(*[st.floats(-1, 1)] * 3).filter(
        lambda v: np.linalg.norm(v) > 1e-3
    )
)
def test_a_vector_orient_makes_every_dot_product_non_negative(direction):
    points, _ = sphere(300)
    normals = point_normals(points, k=10, orient=direction)
    assert (normals @ np.asarray(direction) >= 0).all()
    np.testing.assert_allclose(np.linalg.norm(normals, axis=1), 1.0, rtol=1e-12)


def test_a_vector_orient_gives_the_same_lines_as_concave():
    points, _ = sphere(400)
    a = point_normals(points, k=10)
    b = point_normals(points, k=10, orient=[0.0, 0.0, 1.0])
    np.testing.assert_allclose(np.abs(np.einsum("ij,ij->i", a, b)), 1.0, rtol=1e-12)
    np.testing.assert_allclose(b, a * np.where(a[:, 2] < 0, -1.0, 1.0)[:, None])


def test_a_flat_sample_warns_and_still_gives_the_plane_normal():
    rng = np.random.default_rng(0)
    xy = rng.uniform(0.0, 100.0, (400, 2))
    points = np.c_[xy, 1e-6 * rng.normal(size=400)] + MINE
    with pytest.warns(UserWarning, match="1 of 1 connected piece.*read as flat"):
        normals = point_normals(points)
    # Whatever sign the root drew, it is the same everywhere.
    assert np.abs(normals[:, 2]).min() > 0.999
    assert len(np.unique(np.sign(normals[:, 2]))) == 1


def test_a_curved_sample_does_not_warn():
    import warnings

    points, _ = sphere(600)
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        point_normals(points)


@pytest.mark.parametrize("offset", [np.zeros(3), MINE], ids=["origin", "mine-grid"])
def test_points_on_a_line_raise_in_three_dimensions(offset):
    t = np.linspace(0.0, 50.0, 30)[:, None]
    points = offset + t * np.array([1.0, 2.0, -0.5])
    with pytest.raises(ValueError, match="single line in 3-D"):
        point_normals(points)


def test_two_points_raise_in_three_dimensions():
    with pytest.raises(ValueError, match="single line"):
        point_normals([[0.0, 0.0, 0.0], [1.0, 1.0, 1.0]])


def test_several_disconnected_pieces_each_get_a_consistent_sign():
    a, _ = sphere(500, radius=10.0, centre=(0.0, 0.0, 0.0))
    b, _ = sphere(700, radius=5.0, centre=(500.0, 0.0, 0.0))
    c, _ = sphere(300, radius=20.0, centre=(0.0, -900.0, 40.0))
    points = np.vstack([a, b, c]) + MINE
    normals = point_normals(points)
    centres = np.r_[
        np.tile([0.0, 0.0, 0.0], (500, 1)),
        np.tile([500.0, 0.0, 0.0], (700, 1)),
        np.tile([0.0, -900.0, 40.0], (300, 1)),
    ]
    dots = np.einsum(
        "ij,ij->i", normals, (centres + MINE - points) / np.linalg.norm(
            centres + MINE - points, axis=1)[:, None]
    )  # fmt: skip
    assert (dots > 0.98).all()


def test_an_ellipse_gets_its_inward_normals_in_two_dimensions():
    t = np.random.default_rng(1).permutation(np.linspace(0, 2 * np.pi, 400, False))
    a, b = 30.0, 10.0
    points = np.c_[a * np.cos(t), b * np.sin(t)] + MINE[:2]
    normals = point_normals(points, k=6)
    inward = -np.c_[np.cos(t) / a, np.sin(t) / b]
    inward /= np.linalg.norm(inward, axis=1)[:, None]
    dots = np.einsum("ij,ij->i", normals, inward)
    assert dots.min() > 0.99


def test_points_on_a_line_in_two_dimensions_get_its_normal_and_a_warning():
    t = np.random.default_rng(4).uniform(0.0, 100.0, 50)
    points = np.c_[t, 0.5 * t] + MINE[:2]
    with pytest.warns(UserWarning, match="read as flat"):
        normals = point_normals(points, k=5)
    line = np.array([1.0, 0.5]) / np.hypot(1.0, 0.5)
    np.testing.assert_allclose(normals @ line, 0.0, atol=1e-9)
    assert len(np.unique(np.sign(normals[:, 1]))) == 1


def test_an_open_cap_points_toward_its_centre_of_curvature():
    points, u = sphere(1200, radius=50.0)
    cap = u[:, 2] > 0.3  # an open surface: signs must travel over the tree
    normals = point_normals(points[cap] + MINE)
    assert (inward_dots(normals, points[cap], np.zeros(3)) > 0.98).all()


def test_a_two_dimensional_vector_orient_is_honoured():
    t = np.linspace(0, 2 * np.pi, 100, False)
    points = np.c_[np.cos(t), np.sin(t)]
    normals = point_normals(points, k=4, orient=[0.3, -1.0])
    assert (normals @ [0.3, -1.0] >= 0).all()


def test_moving_to_mine_grid_coordinates_changes_nothing():
    points, _ = sphere(600)
    np.testing.assert_allclose(
        point_normals(points + MINE), point_normals(points), atol=1e-6
    )


def test_permuting_the_points_permutes_the_normals():
    points, _ = sphere(600)
    order = np.random.default_rng(2).permutation(600)
    np.testing.assert_allclose(
        point_normals(points[order]), point_normals(points)[order], atol=1e-9
    )


def test_k_is_clamped_to_the_number_of_other_points():
    points = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0.1], [0.5, 0.5, 0.4]])
    normals = point_normals(points, k=50, orient=[0, 0, 1])
    assert (normals[:, 2] > 0.8).all()


def test_duplicated_points_get_the_same_normals_as_their_originals():
    points, _ = sphere(400)
    doubled = np.vstack([points, points])
    normals = point_normals(doubled, k=12)
    np.testing.assert_allclose(normals[:400], normals[400:], atol=1e-9)
    assert (inward_dots(normals, doubled, np.zeros(3)) > 0.98).all()


def test_inputs_are_not_modified():
    points, _ = sphere(300)
    ro = read_only(points)
    direction = read_only(np.array([0.0, 0.0, 1.0]))
    point_normals(ro)
    point_normals(ro, orient=direction)
    np.testing.assert_array_equal(ro, points)


@given(seed=st.integers(0, 2**32 - 1), flatness=st.sampled_from([1.0, 1e-3, 1e-8]))
def test_the_closed_form_eigenvectors_match_lapack(seed, flatness):
    rng = np.random.default_rng(seed)
    hood = rng.normal(size=(200, 13, 3)) * np.array(
        [1.0, rng.uniform(0.01, 1), flatness]
    )
    rot = np.linalg.qr(rng.normal(size=(3, 3)))[0]
    hood = hood @ rot
    hood -= hood.mean(axis=1, keepdims=True)
    cov = np.matmul(hood.transpose(0, 2, 1), hood)
    ours = _smallest_eigenvectors_3x3(cov)
    ref = np.linalg.eigh(cov)[1][:, :, 0]
    np.testing.assert_allclose(np.abs(np.einsum("ij,ij->i", ours, ref)), 1.0, atol=1e-9)


def test_the_closed_form_hands_degenerate_covariances_to_lapack():
    cov = np.array([np.zeros((3, 3)), np.eye(3), np.diag([1.0, 1.0, 2.0])])
    vec = _smallest_eigenvectors_3x3(cov)
    np.testing.assert_allclose(np.linalg.norm(vec, axis=1), 1.0)
    assert abs(vec[2, 2]) < 1e-12  # the smallest eigenvalue's plane is z = 0


def test_the_normals_match_vtk_up_to_sign():
    pytest.importorskip("vtkmodules")
    from vtkmodules.util.numpy_support import numpy_to_vtk, vtk_to_numpy
    from vtkmodules.vtkCommonCore import vtkPoints
    from vtkmodules.vtkCommonDataModel import vtkPolyData
    from vtkmodules.vtkFiltersPoints import vtkPCANormalEstimation

    points, _ = sphere(800)
    rng = np.random.default_rng(3)
    points = points + rng.normal(0.0, 0.05, points.shape)
    vpoints = vtkPoints()
    vpoints.SetData(numpy_to_vtk(points, deep=True))
    cloud = vtkPolyData()
    cloud.SetPoints(vpoints)
    f = vtkPCANormalEstimation()
    f.SetInputData(cloud)
    f.SetSampleSize(13)  # VTK's sample counts the point itself
    f.SetNormalOrientationToGraphTraversal()
    f.Update()
    theirs = vtk_to_numpy(f.GetOutput().GetPointData().GetArray("PCANormals"))
    ours = point_normals(points, k=12)
    dots = np.einsum("ij,ij->i", ours, theirs)
    np.testing.assert_allclose(np.abs(dots), 1.0, atol=1e-6)


# --- errors -----------------------------------------------------------------


@pytest.mark.parametrize(
    ("points", "kwargs", "error", "match"),
    [
        ([[0.0, 0.0, 0.0, 0.0]] * 5, {}, ValueError, r"\(n, 2\) or \(n, 3\)"),
        ([[0.0, 0.0, 0.0]], {}, ValueError, "at least 2 rows"),
        ([[1.0, 2.0, 3.0]] * 4, {}, ValueError, "all coincide"),
        ([[1.0, 2.0]] * 4, {}, ValueError, "all coincide"),
        ([[0.0, 0.0, 0.0], [1.0, np.inf, 0.0]], {}, ValueError, "finite"),
        (None, {"orient": "convex"}, ValueError, "orient must be 'concave' or a"),
        (None, {"orient": [0.0, 0.0, 0.0]}, ValueError, "non-zero"),
        (None, {"orient": [0.0, 1.0]}, ValueError, r"orient must be a \(3,\)"),
        (None, {"orient": [0.0, np.nan, 1.0]}, ValueError, "finite"),
        (None, {"k": 0}, ValueError, "k must be at least 1"),
        (None, {"k": 3.5}, TypeError, "k must be an integer"),
    ],
)
def test_bad_arguments_raise(points, kwargs, error, match):
    if points is None:
        points = sphere(50)[0]
    with pytest.raises(error, match=match):
        point_normals(points, **kwargs)
