"""HermiteRBF's normals are directions: rescaled to unit length, zero refused."""

from __future__ import annotations

import numpy as np
import pytest

from geoml_math.rbf import HermiteRBF
from tests.test_rbf import MINE, RADIUS, fibonacci_sphere

pytestmark = pytest.mark.tf


@pytest.fixture(scope="module")
def unit():
    return fibonacci_sphere(120)


@pytest.fixture(scope="module", params=[np.zeros(3), MINE], ids=["origin", "mine"])
def centre(request):
    return request.param


@pytest.fixture(scope="module")
def reference(unit, centre):
    """The sphere with unit normals, and probes around it."""
    probe = centre + np.random.default_rng(3).normal(scale=40.0, size=(60, 3))
    return HermiteRBF(centre + RADIUS * unit, normals=unit), probe


def factors(n, seed=0):
    return np.random.default_rng(seed).uniform(0.01, 100.0, n)


def assert_same_field(a, b, probe):
    va, ga = a.evaluate(probe)
    vb, gb = b.evaluate(probe)
    np.testing.assert_allclose(va, vb, rtol=0, atol=1e-9 * RADIUS)
    np.testing.assert_allclose(ga, gb, rtol=0, atol=1e-9)


@pytest.mark.parametrize("form", ["aligned", "pair"])
def test_normals_scaled_by_three_give_the_unit_normals_field(
    reference, unit, centre, form
):
    # a pair of length-3 vectors gave a field three times steeper
    ref, probe = reference
    pts = centre + RADIUS * unit
    normals = 3.0 * unit if form == "aligned" else (pts, 3.0 * unit)
    assert_same_field(HermiteRBF(pts, normals=normals), ref, probe)


@pytest.mark.parametrize("form", ["aligned", "pair"])
def test_random_positive_factors_per_row_change_nothing(reference, unit, centre, form):
    ref, probe = reference
    pts = centre + RADIUS * unit
    scaled = unit * factors(len(unit))[:, None]
    normals = scaled if form == "aligned" else (pts, scaled)
    assert_same_field(HermiteRBF(pts, normals=normals), ref, probe)


def test_the_gradient_at_the_data_is_the_unit_normal(unit, centre):
    pts = centre + RADIUS * unit
    rbf = HermiteRBF(pts, normals=(pts, 7.0 * unit))
    np.testing.assert_allclose(rbf.gradient(pts), unit, atol=1e-8)
    np.testing.assert_allclose(
        rbf.working_gradients[1] / rbf.scale, unit, rtol=1e-12, atol=1e-12
    )


def test_tiny_and_huge_normals_are_the_unit_ones(reference, unit, centre):
    # lengths 1e-300 and 1e300 are directions like any other (1e308 normals
    # overflowed times the extent before)
    ref, probe = reference
    pts = centre + RADIUS * unit
    for length in (1e-300, 1.7e308):
        assert_same_field(HermiteRBF(pts, normals=length * unit), ref, probe)


@pytest.mark.parametrize("basis", ["thin_plate", "linear"])
def test_off_surface_points_sit_at_offset_for_any_length(unit, basis):
    pts = RADIUS * unit
    ref = HermiteRBF(pts, normals=unit, basis=basis, offset=2.0)
    scaled = unit * factors(len(unit), seed=1)[:, None]
    probe = np.random.default_rng(4).normal(scale=40.0, size=(40, 3))
    got = HermiteRBF(pts, normals=(pts, scaled), basis=basis, offset=2.0)
    np.testing.assert_allclose(got(probe), ref(probe), atol=1e-9 * RADIUS)


def test_nan_rows_still_mean_no_normal_and_the_rest_are_rescaled(unit):
    pts = RADIUS * unit
    aligned = 5.0 * unit
    aligned[1::2] = np.nan
    a = HermiteRBF(pts, normals=aligned)
    b = HermiteRBF(pts, normals=(pts[::2], unit[::2]))
    probe = np.random.default_rng(5).normal(scale=40.0, size=(40, 3))
    np.testing.assert_allclose(a(probe), b(probe), atol=1e-9 * RADIUS)


def test_rescaling_is_in_the_callers_frame_under_a_transform(unit):
    # the field keeps the caller's units: a normal of any length asks for a
    # unit gradient in the caller's frame, whatever the transform
    m = np.diag([1.0, 1.0, 4.0])
    ellipsoid = RADIUS * unit @ np.linalg.inv(m)
    caller = unit @ m.T
    caller /= np.linalg.norm(caller, axis=1)[:, None]
    a = HermiteRBF(ellipsoid, normals=caller, transform=m)
    b = HermiteRBF(ellipsoid, normals=caller * factors(len(unit))[:, None], transform=m)
    probe = np.random.default_rng(6).normal(scale=20.0, size=(40, 3))
    assert_same_field(a, b, probe)
    np.testing.assert_allclose(np.linalg.norm(a.gradient(ellipsoid), axis=1), 1.0)


# ------------------------------------------------------------------ refused
@pytest.mark.parametrize("row", [0, 7, 119])
def test_a_zero_aligned_normal_is_refused_naming_its_row(unit, centre, row):
    normals = unit.copy()
    normals[row] = 0.0
    with pytest.raises(ValueError, match=rf"normals row {row} has zero length"):
        HermiteRBF(centre + RADIUS * unit, normals=normals)


def test_a_zero_normal_after_nan_rows_names_the_points_row(unit):
    normals = unit.copy()
    normals[:5] = np.nan
    normals[9] = -0.0
    with pytest.raises(ValueError, match=r"normals row 9 has zero length"):
        HermiteRBF(RADIUS * unit, normals=normals)


@pytest.mark.parametrize("row", [0, 4])
def test_a_zero_pair_vector_is_refused_naming_its_row(unit, centre, row):
    pts = centre + RADIUS * unit[:6]
    vectors = unit[:6].copy()
    vectors[row] = 0.0
    with pytest.raises(
        ValueError, match=rf"normals\[1\] \(vectors\) row {row} has zero length"
    ):
        HermiteRBF(centre + RADIUS * unit, normals=(pts, vectors))


@pytest.mark.parametrize("column", [0, 1, 2])
def test_a_normal_nan_in_one_component_is_refused_naming_its_row(unit, centre, column):
    normals = unit.copy()
    normals[11, column] = np.nan
    with pytest.raises(ValueError, match=r"normals row 11 is partly NaN"):
        HermiteRBF(centre + RADIUS * unit, normals=normals)


def test_a_pair_vector_with_a_nan_is_refused_naming_its_row(unit, centre):
    pts = centre + RADIUS * unit[:6]
    vectors = unit[:6].copy()
    vectors[3, 1] = np.nan
    with pytest.raises(ValueError, match=r"normals\[1\] \(vectors\).*row 3"):
        HermiteRBF(centre + RADIUS * unit, normals=(pts, vectors))


def test_an_infinite_normal_is_refused_naming_its_row(unit):
    normals = unit.copy()
    normals[2, 0] = -np.inf
    with pytest.raises(ValueError, match=r"normals must be finite.*row 2"):
        HermiteRBF(RADIUS * unit, normals=normals)


def test_a_2d_zero_normal_is_refused_too():
    ring = np.column_stack([np.cos(np.arange(12.0)), np.sin(np.arange(12.0))])
    normals = ring.copy()
    normals[3] = 0.0
    with pytest.raises(ValueError, match=r"normals row 3 has zero length"):
        HermiteRBF(MINE[:2] + 20.0 * ring, normals=normals)
