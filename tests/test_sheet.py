"""sheet_interpolator and sheet_elevation."""

from __future__ import annotations

import subprocess
import sys

import numpy as np
import pytest
from _meshes import box, grid_sheet, read_only

from geoml_math.geometry import sheet_elevation, sheet_interpolator

MINE = np.array([6e6, 6e6, 1e3])


def _plane(x, y):
    return 2.0 * x - 0.5 * y + 3.0


def _cliff():
    pts = np.array(
        [
            [0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0],
            [1, 0, 5], [2, 0, 5], [2, 1, 5], [1, 1, 5],
        ],
        float,
    )  # fmt: skip
    tri = np.array([[0, 1, 2], [0, 2, 3], [4, 5, 6], [4, 6, 7], [1, 4, 7], [1, 7, 2]])
    return pts, tri


def test_a_plane_is_reproduced_exactly_inside_the_sheet():
    p, t = grid_sheet(6, 5, z=_plane)
    f = sheet_interpolator(p, t)
    xy = np.random.default_rng(0).uniform([0, 0], [5, 4], (50, 2))
    np.testing.assert_allclose(sheet_elevation(f, xy), _plane(xy[:, 0], xy[:, 1]))


def test_locations_past_the_edge_are_nan():
    f = sheet_interpolator(*grid_sheet(z=_plane))
    z = sheet_elevation(f, [[-0.1, 1.0], [1.0, 1.0], [10.0, 10.0]])
    assert np.isnan(z[[0, 2]]).all() and np.isfinite(z[1])


def test_three_column_coordinates_read_only_the_first_two():
    f = sheet_interpolator(*grid_sheet(z=_plane))
    a = sheet_elevation(f, [[1.5, 2.5]])
    b = sheet_elevation(f, [[1.5, 2.5, -999.0]])
    np.testing.assert_array_equal(a, b)


def test_the_answer_is_float64_one_per_location():
    f = sheet_interpolator(*grid_sheet())
    z = sheet_elevation(f, np.zeros((7, 2)))
    assert z.shape == (7,) and z.dtype == np.float64


def test_a_sheet_on_the_mine_grid_keeps_its_resolution():
    p, t = grid_sheet(6, 5, z=_plane)
    f = sheet_interpolator(p + MINE, t)
    xy = np.array([[1.25, 2.75], [4.5, 0.5]])
    np.testing.assert_allclose(
        sheet_elevation(f, xy + MINE[:2]), _plane(xy[:, 0], xy[:, 1]) + MINE[2],
        atol=1e-6,
    )  # fmt: skip


def test_the_interpolator_is_matplotlibs_linear_one():
    from matplotlib.tri import LinearTriInterpolator

    assert isinstance(sheet_interpolator(*grid_sheet()), LinearTriInterpolator)


@pytest.mark.parametrize("offset", [0.0, 1.0], ids=["origin", "mine-grid"])
def test_a_vertical_cliff_steps_cleanly(offset):
    p, t = _cliff()
    shift = MINE * offset
    f = sheet_interpolator(p + shift, t)
    xy = np.array([[0.5, 0.5], [0.999, 0.5], [1.001, 0.5], [1.5, 0.5]]) + shift[:2]
    expected = np.array([0, 0, 5, 5]) + shift[2]
    np.testing.assert_allclose(sheet_elevation(f, xy), expected, atol=1e-9)


def test_matches_a_plain_matplotlib_interpolator_on_a_plain_sheet():
    from matplotlib.tri import LinearTriInterpolator, Triangulation

    p, t = grid_sheet(5, 4, z=lambda x, y: np.sin(x) * np.cos(y))
    plain = LinearTriInterpolator(Triangulation(p[:, 0], p[:, 1], t), p[:, 2])
    xy = np.random.default_rng(1).uniform(-0.5, 4.5, (40, 2))
    ours = sheet_elevation(sheet_interpolator(p, t), xy)
    theirs = np.ma.filled(plain(xy[:, 0], xy[:, 1]), np.nan)
    np.testing.assert_allclose(ours, theirs, atol=1e-12)


def test_an_empty_mesh_is_refused():
    with pytest.raises(ValueError, match="triangles is empty"):
        sheet_interpolator(np.eye(3), np.zeros((0, 3), int))


def test_a_sheet_standing_wholly_on_edge_is_refused():
    p = np.array([[0, 0, 0], [1, 0, 0], [0, 0, 1]], float)
    with pytest.raises(ValueError, match="stand vertically"):
        sheet_interpolator(p, [[0, 1, 2]])


def test_a_closed_body_that_matplotlib_cannot_search_is_refused():
    with pytest.raises(ValueError, match="not single valued"):
        sheet_interpolator(*box())


@pytest.mark.parametrize(
    ("points", "triangles", "exc", "match"),
    [
        (np.zeros((3, 2)), [[0, 1, 2]], ValueError, "points"),
        ([[0, 0, np.nan], [1, 0, 0], [0, 1, 0]], [[0, 1, 2]], ValueError, "finite"),
        (np.eye(3), [[0, 1, 3]], ValueError, "index vertex 3"),
        (np.eye(3), [[0.0, 1, 2]], TypeError, "integer"),
    ],
)
def test_bad_sheets_are_refused(points, triangles, exc, match):
    with pytest.raises(exc, match=match):
        sheet_interpolator(points, triangles)


@pytest.mark.parametrize(
    ("coordinates", "exc", "match"),
    [
        (np.zeros((3, 4)), ValueError, r"\(n, 2\) or \(n, 3\)"),
        (np.zeros(3), ValueError, "coordinates"),
        ([[0, np.nan]], ValueError, "finite"),
    ],
)
def test_bad_coordinates_are_refused(coordinates, exc, match):
    f = sheet_interpolator(*grid_sheet())
    with pytest.raises(exc, match=match):
        sheet_elevation(f, coordinates)


def test_something_other_than_an_interpolator_is_refused():
    with pytest.raises(TypeError, match="interpolator"):
        sheet_elevation(lambda x, y: x, [[0.0, 0.0]])


def test_read_only_inputs_are_left_alone():
    p, t = read_only(*grid_sheet(z=_plane))
    xy = read_only(np.array([[1.0, 1.0]]))
    before = p.copy()
    sheet_elevation(sheet_interpolator(p, t), xy)
    np.testing.assert_array_equal(p, before)


def test_importing_geometry_does_not_load_matplotlib_tri():
    code = "import sys, geoml_math.geometry; print('matplotlib.tri' in sys.modules)"
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True
    )
    assert out.stdout.strip() == "False"
