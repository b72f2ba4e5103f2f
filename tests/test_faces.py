"""Face measures: fan_triangulation, vertex_normals, area, single_valued,
signed_volume, bounding_box."""

from __future__ import annotations

import numpy as np
import pytest
from _meshes import box, grid_sheet, icosphere, read_only, soup
from hypothesis import given
from hypothesis import strategies as st

from geoml_math.geometry import (
    area,
    bounding_box,
    fan_triangulation,
    signed_volume,
    single_valued,
    vertex_normals,
)

MINE = np.array([6e6, 6e6, 1e3])


def _rotation(seed):
    q, r = np.linalg.qr(np.random.default_rng(seed).standard_normal((3, 3)))
    q *= np.sign(np.diag(r))
    if np.linalg.det(q) < 0:
        q[:, 0] *= -1
    return q


# ---------------------------------------------------------------- fan


def test_triangles_come_back_as_they_are():
    t = np.array([[0, 1, 2], [2, 1, 3]])
    out = fan_triangulation(t)
    np.testing.assert_array_equal(out, t)
    assert out.dtype == np.int64 and out is not t


def test_a_quad_fans_from_its_first_corner():
    np.testing.assert_array_equal(
        fan_triangulation([[4, 5, 6, 7]]), [[4, 5, 6], [4, 6, 7]]
    )


def test_ragged_faces_fan_in_order():
    out = fan_triangulation([[0, 1, 2, 3, 4], [5, 6, 7], [8, 9, 10, 11]])
    expected = [[0, 1, 2], [0, 2, 3], [0, 3, 4], [5, 6, 7], [8, 9, 10], [8, 10, 11]]
    np.testing.assert_array_equal(out, expected)


def test_an_array_of_pentagons_fans_row_by_row():
    faces = np.arange(10).reshape(2, 5)
    out = fan_triangulation(faces)
    assert out.shape == (6, 3)
    np.testing.assert_array_equal(out[3:], [[5, 6, 7], [5, 7, 8], [5, 8, 9]])


@pytest.mark.parametrize("faces", [[], np.zeros((0, 3), int), np.zeros((0, 4), int)])
def test_no_faces_give_an_empty_0_by_3_array(faces):
    out = fan_triangulation(faces)
    assert out.shape == (0, 3) and out.dtype == np.int64


def test_fan_area_of_a_convex_polygon_is_the_polygon_area():
    angles = np.linspace(0, 2 * np.pi, 7)[:-1]
    pts = np.column_stack([np.cos(angles), np.sin(angles), np.zeros(6)])
    assert area(pts, fan_triangulation([list(range(6))])) == pytest.approx(
        1.5 * np.sqrt(3)
    )


@pytest.mark.parametrize(
    ("faces", "exc", "match"),
    [
        ([[0, 1]], ValueError, "at least 3"),
        ([[0, 1, 2, 3], [4, 5]], ValueError, r"faces\[1\] has 2"),
        (np.zeros((2, 2), int), ValueError, "at least 3"),
        ([[0, -1, 2]], ValueError, "negative"),
        ([[0, 1, 2, 3], [0, -1, 2]], ValueError, "negative"),
        ([[0.0, 1.0, 2.0]], TypeError, "integer"),
        ([[0, 1, 2, 3], [0, 1.5, 2]], TypeError, r"faces\[1\]"),
        ("012", TypeError, "faces"),
        (None, TypeError, "faces"),
        ([0, 1, 2], ValueError, "faces"),
    ],
)
def test_bad_faces_are_refused(faces, exc, match):
    with pytest.raises(exc, match=match):
        fan_triangulation(faces)


@pytest.mark.parametrize(
    ("faces", "match"),
    [
        ([[0, 1, 2], []], r"faces\[1\] has 0"),
        ([[], []], r"faces\[0\] has 0"),
        (np.zeros((2, 0), int), r"faces\[0\] has 0"),
        (np.zeros((2, 0)), r"faces\[0\] has 0"),
        ([np.zeros(0, int)], r"faces\[0\] has 0"),
    ],
    ids=["list-then-empty", "empty-lists", "int-2x0", "float-2x0", "empty-array"],
)
def test_faces_with_no_indices_are_refused_like_short_ones(faces, match):
    # Only no faces at all give (0, 3); a face of no indices is a short face.
    with pytest.raises(ValueError, match=r"at least 3 indices each.*" + match):
        fan_triangulation(faces)


@pytest.mark.parametrize(
    ("make", "expected"),
    [
        (lambda: (f for f in [[0, 1, 2]]), [[0, 1, 2]]),
        (lambda: iter([[0, 1, 2, 3], [4, 5, 6]]), [[0, 1, 2], [0, 2, 3], [4, 5, 6]]),
        (lambda: map(list, [(4, 5, 6, 7)]), [[4, 5, 6], [4, 6, 7]]),
        (lambda: (np.arange(k) for k in (3, 4)), [[0, 1, 2], [0, 1, 2], [0, 2, 3]]),
        (lambda: iter([]), np.zeros((0, 3), int)),
    ],
    ids=["generator", "iterator", "map", "arrays", "empty"],
)
def test_an_iterable_of_faces_is_read_once(make, expected):
    out = fan_triangulation(make())
    assert out.dtype == np.int64 and out.shape == np.shape(expected)
    np.testing.assert_array_equal(out, expected)


def test_a_bad_face_in_a_generator_is_still_named():
    with pytest.raises(ValueError, match=r"faces\[1\] has 2"):
        fan_triangulation(f for f in [[0, 1, 2], [3, 4]])


@pytest.mark.parametrize(
    ("faces", "face", "value"),
    [
        (np.array([[0, 1, 2, 2**63]], np.uint64), 0, 2**63),
        (np.array([[0, 1, 2], [0, 1, 2**64 - 1]], np.uint64), 1, 2**64 - 1),
        ([[0, 1, 2, 2**63]], 0, 2**63),
        ([[0, 1, 2, 3], [0, 1, 2**63]], 1, 2**63),
        ([[0, 1, 2, 3], [0, 1, 2**64]], 1, 2**64),
        ([[0, 1, 2], [-1, 1, 2**63]], 1, 2**63),
        ([np.array([0, 1, 2, 3]), np.array([0, 1, 2**63], np.uint64)], 1, 2**63),
    ],
    ids=["u64", "u64-max", "list", "ragged", "ragged-2**64", "with-negative", "arrays"],
)
def test_an_index_beyond_int64_is_too_large_not_negative(faces, face, value):
    # uint64 would wrap to a negative int64 on casting: checked before.
    with pytest.raises(
        ValueError, match=rf"too large for int64 \(first at face {face}: {value}\)"
    ):
        fan_triangulation(faces)


def test_uint64_faces_within_int64_are_fanned():
    faces = np.array([[0, 1, 2, 2**63 - 1]], np.uint64)
    np.testing.assert_array_equal(
        fan_triangulation(faces), [[0, 1, 2], [0, 2, 2**63 - 1]]
    )
    ragged = [np.array([0, 1, 2], np.uint64), np.array([3, 4, 5, 6], np.uint64)]
    np.testing.assert_array_equal(
        fan_triangulation(ragged), [[0, 1, 2], [3, 4, 5], [3, 5, 6]]
    )


# ---------------------------------------------------------------- normals


def test_box_corner_normals_point_along_the_diagonal():
    p, t = box()
    n = vertex_normals(p, t)
    # Each corner: three faces, two triangles on some, area-weighted sum is
    # not the exact diagonal, but it points out of the box into its octant.
    outward = np.sign(p - 0.5)
    assert (np.sign(n) == outward).all()
    np.testing.assert_allclose(np.linalg.norm(n, axis=1), 1.0)


def test_sphere_normals_are_radial():
    p, t = icosphere(3)
    n = vertex_normals(p, t)
    np.testing.assert_allclose(np.einsum("ij,ij->i", n, p), 1.0, atol=2e-3)


def test_an_unused_vertex_gets_the_zero_vector():
    p, t = box()
    p = np.vstack([p, [9.0, 9.0, 9.0]])
    n = vertex_normals(p, t)
    np.testing.assert_array_equal(n[-1], 0.0)


def test_normals_weight_faces_by_area():
    # A big triangle and a sliver, both meeting at vertex 0, tilted apart.
    p = np.array([[0, 0, 0], [10, 0, 0], [0, 10, 0], [0, -0.1, 0.1]], float)
    t = np.array([[0, 1, 2], [0, 3, 1]])
    n = vertex_normals(p, t)[0]
    big = np.cross(p[1] - p[0], p[2] - p[0])
    small = np.cross(p[3] - p[0], p[1] - p[0])
    expected = (big + small) / np.linalg.norm(big + small)
    np.testing.assert_allclose(n, expected)


def test_normals_match_libigl_per_vertex_normals_area_weighted():
    igl = pytest.importorskip("igl")
    p, t = icosphere(2, centre=MINE)
    ours = vertex_normals(p, t)
    theirs = igl.per_vertex_normals(p, t, igl.PER_VERTEX_NORMALS_WEIGHTING_TYPE_AREA)
    np.testing.assert_allclose(ours, theirs, atol=1e-9)


def test_normals_match_trimesh_area_weighted_mean_vertex_normals():
    trimesh = pytest.importorskip("trimesh")
    p, t = icosphere(2, centre=MINE)
    m = trimesh.Trimesh(p, t, process=False)
    # trimesh.vertex_normals weights by angle; its mean_vertex_normals with
    # area-scaled face normals is the same question as ours.
    theirs = trimesh.geometry.mean_vertex_normals(
        len(p), t, m.face_normals * m.area_faces[:, None]
    )
    np.testing.assert_allclose(vertex_normals(p, t), theirs, atol=1e-9)


def test_unwelded_corners_get_their_own_face_normal():
    p, t = soup(*box())
    n = vertex_normals(p, t)
    face = np.cross(p[t[:, 1]] - p[t[:, 0]], p[t[:, 2]] - p[t[:, 0]])
    face /= np.linalg.norm(face, axis=1)[:, None]
    np.testing.assert_allclose(n[t[:, 0]], face)


def _mine_terrain(side=130, seed=0):
    """A jittered sheet on the mine grid, over two blocks of triangles, with
    its triangles shuffled (each vertex's triangles in several blocks) and
    one unused vertex."""
    rng = np.random.default_rng(seed)
    p, t = grid_sheet(side, side, z=lambda x, y: 20 * np.sin(x / 37) * np.cos(y / 23))
    p = p + rng.uniform(-0.3, 0.3, p.shape) + MINE
    return np.vstack([p, MINE]), t[rng.permutation(len(t))]


def test_per_vertex_sums_are_the_incidence_product_bit_for_bit():
    from geoml_math import _triangles

    p, t = _mine_terrain()
    assert len(t) > 2 * max(_triangles._CROSS_CHUNK, _triangles._SUM_CHUNK)
    cross = _triangles.triangle_cross(p, t)
    sums = _triangles.vertex_cross_sums(p, t)
    np.testing.assert_array_equal(sums, _triangles._incidence_sums(cross, t, len(p)))
    # ... which is the plain per-corner accumulation, in triangle order.
    plain = np.zeros_like(sums)
    np.add.at(plain, t.reshape(-1), np.repeat(cross, 3, axis=0))
    np.testing.assert_array_equal(sums, plain)
    np.testing.assert_array_equal(sums[-1], 0.0)


def test_normals_without_scipys_kernel_are_the_same(monkeypatch):
    from geoml_math import _triangles

    p, t = _mine_terrain(40, seed=1)
    fast = vertex_normals(p, t)
    monkeypatch.setattr(_triangles, "_csc_matvecs", lambda: None)
    np.testing.assert_array_equal(vertex_normals(p, t), fast)


def test_normals_of_strided_and_fortran_inputs_are_the_same():
    p, t = _mine_terrain(40, seed=2)
    n = vertex_normals(p, t)
    np.testing.assert_array_equal(vertex_normals(np.asfortranarray(p), t), n)
    wide = np.zeros((len(p), 5))
    wide[:, 1:4] = p
    np.testing.assert_array_equal(vertex_normals(wide[:, 1:4], t), n)
    np.testing.assert_array_equal(vertex_normals(p, np.asfortranarray(t)), n)


# ---------------------------------------------------------------- area


def test_box_area_is_six():
    assert area(*box()) == pytest.approx(6.0, rel=1e-15)


def test_area_counts_a_repeated_triangle_twice():
    p, t = box()
    assert area(p, np.vstack([t, t[:1]])) == pytest.approx(6.5)


def test_area_of_no_triangles_is_zero():
    assert area(np.zeros((0, 3)), np.zeros((0, 3), int)) == 0.0


def test_area_matches_trimesh():
    trimesh = pytest.importorskip("trimesh")
    p, t = icosphere(3)
    assert area(p, t) == pytest.approx(trimesh.Trimesh(p, t, process=False).area)


# ---------------------------------------------------------------- volume


def test_a_metre_box_on_the_mine_grid_has_volume_one():
    p, t = box(MINE, MINE + 1.0)
    assert signed_volume(p, t) == pytest.approx(1.0, rel=1e-9)


def test_the_same_box_wound_inwards_has_volume_minus_one():
    p, t = box(MINE, MINE + 1.0)
    assert signed_volume(p, t[:, ::-1]) == pytest.approx(-1.0, rel=1e-9)


def test_centring_is_what_keeps_mine_grid_volume_exact():
    """Summing about the origin instead loses the answer at 6e6 m."""
    p, t = icosphere(3, radius=1.0, centre=MINE)
    a, b, c = p[t[:, 0]], p[t[:, 1]], p[t[:, 2]]
    naive = np.einsum("ij,ij->i", a, np.cross(b, c)).sum() / 6
    exact = signed_volume(p - MINE, t)
    assert signed_volume(p, t) == pytest.approx(exact, rel=1e-9)
    assert abs(naive - exact) > 1e-6 * abs(exact)


def test_volume_matches_trimesh():
    trimesh = pytest.importorskip("trimesh")
    p, t = icosphere(3, radius=2.0)
    assert signed_volume(p, t) == pytest.approx(
        trimesh.Trimesh(p, t, process=False).volume, rel=1e-12
    )


def test_volume_of_no_triangles_is_zero():
    assert signed_volume(np.zeros((0, 3)), np.zeros((0, 3), int)) == 0.0


# ---------------------------------------------------------------- single valued


def _cliff():
    """A terrain with a vertical step at x = 1 (two sheets and the wall)."""
    pts = np.array(
        [
            [0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0],
            [1, 0, 5], [2, 0, 5], [2, 1, 5], [1, 1, 5],
        ],
        float,
    )  # fmt: skip
    tri = np.array([[0, 1, 2], [0, 2, 3], [4, 5, 6], [4, 6, 7], [1, 4, 7], [1, 7, 2]])
    return pts, tri


def test_a_flat_terrain_is_single_valued():
    assert single_valued(*grid_sheet(z=lambda x, y: np.sin(x) + y))


def test_a_terrain_with_a_vertical_cliff_is_single_valued():
    assert single_valued(*_cliff())


def test_a_cliff_on_the_mine_grid_is_single_valued():
    p, t = _cliff()
    assert single_valued(p + MINE, t)


def test_a_fold_is_not_single_valued():
    p, t = grid_sheet()
    # Fold the last column of cells back over the sheet.
    p = p.copy()
    right = p[:, 0] == p[:, 0].max()
    p[right, 0] -= 1.5
    p[right, 2] += 1.0
    assert not single_valued(p, t)


def test_a_closed_body_is_not_single_valued():
    assert not single_valued(*box())


def test_a_sheet_wound_downward_is_single_valued():
    p, t = grid_sheet()
    assert single_valued(p, t[:, ::-1])


def test_slivers_within_tolerance_count_as_flat():
    p, t = grid_sheet()
    p = np.vstack([p, [[0.5, 0.5, 0], [0.5 + 1e-12, 0.5, 0], [0.5, 0.5 + 1e-12, 1]]])
    n = len(p)
    t = np.vstack([t, [[n - 3, n - 1, n - 2]]])  # turned over, but negligible
    assert single_valued(p, t)
    assert not single_valued(p, t, tolerance=0.0)


def test_no_triangles_are_single_valued():
    assert single_valued(np.zeros((0, 3)), np.zeros((0, 3), int))


@pytest.mark.parametrize("tolerance", [-1.0, np.nan])
def test_a_bad_tolerance_is_refused(tolerance):
    with pytest.raises(ValueError, match="tolerance"):
        single_valued(*box(), tolerance=tolerance)


# ---------------------------------------------------------------- bounding box


def test_bounding_box_and_diagonal():
    bbox, d = bounding_box([[0, 0, 0], [3, 4, 12], [1, 1, 1]])
    np.testing.assert_array_equal(bbox, [[0, 0, 0], [3, 4, 12]])
    assert d == 13.0 and type(d) is float


def test_bounding_box_of_2d_points_is_2_by_2():
    bbox, d = bounding_box([[0, 0], [3, 4]])
    assert bbox.shape == (2, 2) and d == 5.0


@pytest.mark.parametrize(
    ("points", "match"),
    [(np.zeros((0, 3)), "at least 1"), ([[0, 0, np.nan]], "finite"), ("x", "points")],
)
def test_bounding_box_refuses_bad_points(points, match):
    with pytest.raises((ValueError, TypeError), match=match):
        bounding_box(points)


# ---------------------------------------------------------------- invariants


@given(st.integers(0, 2**32 - 1), st.booleans())
def test_area_and_volume_survive_permutation_relabelling_motion_and_offset(
    seed, offset
):
    rng = np.random.default_rng(seed)
    p, t = icosphere(1, radius=rng.uniform(0.5, 50))
    vol, ar = signed_volume(p, t), area(p, t)
    # relabel vertices, permute triangles, rotate corners of each triangle
    perm = rng.permutation(len(p))
    inv = np.argsort(perm)
    p2 = p[perm]
    t2 = inv[t][rng.permutation(len(t))]
    t2 = np.roll(t2, rng.integers(3), axis=1)
    # rigid motion (and optionally the mine-grid offset)
    p2 = p2 @ _rotation(seed).T + rng.uniform(-100, 100, 3) + (MINE if offset else 0)
    assert signed_volume(p2, t2) == pytest.approx(vol, rel=1e-9)
    assert area(p2, t2) == pytest.approx(ar, rel=1e-9)


@given(st.integers(0, 2**32 - 1))
def test_normals_turn_with_a_rotation(seed):
    p, t = icosphere(1)
    r = _rotation(seed)
    np.testing.assert_allclose(
        vertex_normals(p @ r.T + MINE, t), vertex_normals(p, t) @ r.T, atol=1e-9
    )


# ---------------------------------------------------------------- inputs


@pytest.mark.parametrize(
    "func",
    [vertex_normals, area, single_valued, signed_volume],
    ids=lambda f: f.__name__,
)
@pytest.mark.parametrize(
    ("points", "triangles", "exc", "match"),
    [
        (np.zeros((3, 2)), [[0, 1, 2]], ValueError, "points"),
        ([[0, 0, np.nan], [1, 0, 0], [0, 1, 0]], [[0, 1, 2]], ValueError, "finite"),
        (np.eye(3), [[0, 1, 5]], ValueError, "index vertex 5"),
        (np.eye(3), [[0, -2, 1]], ValueError, "negative"),
        (np.eye(3), [[0.0, 1.0, 2.0]], TypeError, "integer"),
        (np.eye(3), [[0, 1, 2, 0]], ValueError, "triangles"),
    ],
)
def test_bad_meshes_are_refused_naming_the_argument(
    func, points, triangles, exc, match
):
    with pytest.raises(exc, match=match):
        func(points, triangles)


@pytest.mark.parametrize(
    "func",
    [vertex_normals, area, single_valued, signed_volume],
    ids=lambda f: f.__name__,
)
def test_read_only_inputs_are_left_alone(func):
    p, t = read_only(*box())
    before = p.copy(), t.copy()
    func(p, t)
    np.testing.assert_array_equal(p, before[0])
    np.testing.assert_array_equal(t, before[1])
    bounding_box(p)
    fan_triangulation(t)
    np.testing.assert_array_equal(p, before[0])


# --- a whole mesh as one argument (issue 19) ---------------------------------


@pytest.mark.parametrize("name", ["vertex_normals", "single_valued", "signed_volume"])
def test_a_trimesh_or_a_pair_gives_the_arrays_answer(name):
    import trimesh

    import geoml_math.geometry as g

    fn = getattr(g, name)
    points, triangles = icosphere(2)
    want = fn(points, triangles)
    tm = trimesh.Trimesh(points, triangles, process=False)
    for mesh in (tm, (points, triangles)):
        np.testing.assert_array_equal(fn(mesh), want)


def test_a_mesh_and_triangles_together_is_a_type_error_saying_so():
    import trimesh

    from geoml_math.geometry import single_valued

    points, triangles = grid_sheet(3, 3)
    mesh = trimesh.Trimesh(points, triangles, process=False)
    with pytest.raises(TypeError, match="pass it by keyword"):
        single_valued(mesh, 1e-6)  # the tolerance landed in triangles
    assert single_valued(mesh, tolerance=1e-6)
