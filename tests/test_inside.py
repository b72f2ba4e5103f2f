"""Tests for inside_solid and its engines (embree, libigl, VTK, manifold3d)."""

from __future__ import annotations

import sys

import igl
import numpy as np
import pytest
import trimesh
from geoml_math.adapters import _embree, _winding
from hypothesis import given
from hypothesis import strategies as st

from geoml_math.geometry import inside_solid
from tests._meshes import box, icosphere, read_only, soup

HAS_PYVISTA = True
try:
    import pyvista as pv
except ImportError:  # pragma: no cover - the vtk extra is optional
    HAS_PYVISTA = False

ENGINES = [
    "auto",
    "embree",
    "exact_ray",
    "fast_winding_number",
    "winding_number",
    pytest.param(
        "vtk",
        marks=[
            pytest.mark.vtk,
            pytest.mark.skipif(not HAS_PYVISTA, reason="needs pyvista"),
        ],
    ),
]
MINE = np.array([6e6, 6e6, 1e3])


def in_unit_cube(q):
    return ((q > 0) & (q < 1)).all(axis=1)


def cube_queries():
    """A lattice at quarter steps around the unit cube, off the surface."""
    g = np.arange(-1, 6) / 4.0 + 1.0 / 8.0  # never 0 or 1
    q = np.stack(np.meshgrid(g, g, g, indexing="ij"), axis=-1).reshape(-1, 3)
    return q


def inward(triangles):
    return triangles[:, ::-1].copy()


def surface_distance(points, triangles, queries):
    d2, _, _ = igl.point_mesh_squared_distance(queries, points, triangles)
    return np.sqrt(d2)


def exact(points, triangles, queries):
    return np.abs(igl.winding_number(points, triangles, queries)) > 0.5


# --- exact answers on constructed bodies -------------------------------------


@pytest.mark.parametrize("method", ENGINES)
def test_unit_cube_answers_are_exact_on_a_lattice(method):
    q = cube_queries()
    got = inside_solid(box(), q, method=method)
    np.testing.assert_array_equal(got, in_unit_cube(q))
    assert got.dtype == bool and got.shape == (q.shape[0],)


@pytest.mark.parametrize("method", ENGINES)
def test_icosphere_is_inside_below_its_inradius_and_outside_beyond_one(method):
    points, triangles = icosphere(3)
    corners = points[triangles]
    normal = np.cross(corners[:, 1] - corners[:, 0], corners[:, 2] - corners[:, 0])
    normal /= np.linalg.norm(normal, axis=1, keepdims=True)
    inradius = np.abs((normal * corners[:, 0]).sum(axis=1)).min()
    rng = np.random.default_rng(3)
    direction = rng.normal(size=(400, 3))
    direction /= np.linalg.norm(direction, axis=1, keepdims=True)
    radius = np.concatenate(
        [rng.uniform(0, inradius - 1e-3, 200), rng.uniform(1 + 1e-3, 1.5, 200)]
    )
    q = direction * radius[:, None]
    got = inside_solid((points, triangles), q, method=method)
    np.testing.assert_array_equal(got, radius < 1)


@pytest.mark.parametrize("method", ENGINES)
def test_inward_wound_body_gives_the_same_answer(method):
    points, triangles = icosphere(2)
    q = np.random.default_rng(4).uniform(-1.2, 1.2, (300, 3))
    q = q[surface_distance(points, triangles, q) > 1e-6]
    out = inside_solid((points, triangles), q, method=method)
    back = inside_solid((points, inward(triangles)), q, method=method)
    np.testing.assert_array_equal(back, out)
    np.testing.assert_array_equal(out, exact(points, triangles, q))


@pytest.mark.parametrize("method", ENGINES)
def test_mine_grid_offset_gives_the_same_answer(method):
    points, triangles = box()
    # a lattice plus points a millimetre either side of the faces
    q = cube_queries()
    near = np.array([[0.5, 0.5, 1 - 1e-3], [0.5, 0.5, 1 + 1e-3], [1e-3, 0.3, 0.7]])
    q = np.concatenate([q, near])
    want = in_unit_cube(q)
    got = inside_solid((points + MINE, triangles), q + MINE, method=method)
    np.testing.assert_array_equal(got, want)


def test_a_float32_engine_without_centring_is_wrong_at_mine_grid():
    """The comparison the centring exists for (documented, not a peer bug hunt).

    At 6e6 m float32 resolves 0.5 m, so handing libigl's fast winding number
    the raw mine-grid coordinates moves queries 0.1-0.4 m inside a 1 m cube
    onto its faces; inside_solid centres in float64 first and gets them all.
    """
    points, triangles = box()
    g = np.array([0.1, 0.2, 0.3, 0.4, 0.6, 0.7, 0.8, 0.9])
    q = np.stack(np.meshgrid(g, g, g, indexing="ij"), axis=-1).reshape(-1, 3)
    raw = _winding.inside_by_winding(points + MINE, triangles, q + MINE)
    centred = inside_solid((points + MINE, triangles), q + MINE)
    assert centred.all()
    assert (~raw).sum() > 100  # most of the 512 inside points read as outside


@pytest.mark.parametrize("method", ENGINES)
def test_a_cavity_wound_the_wrong_way_is_still_a_cavity(method):
    # Both shells wound outward (a cavity facing away from the hollow): the
    # exact winding number is 2 in the hollow, yet a ray out of it crosses
    # two shells, so every engine calls it outside (and so it does, by every
    # engine, when the cavity is wound the right way: the test above).
    outer, t_outer = icosphere(2, radius=1.0)
    inner, t_inner = icosphere(2, radius=0.5)
    points = np.concatenate([outer, inner])
    q = np.array([[0, 0, 0], [0.1, -0.2, 0.05], [0.7, 0, 0], [0, 0, 1.2]])
    want = np.array([False, False, True, False])
    for a, b in [(t_outer, t_inner), (inward(t_outer), inward(t_inner))]:
        triangles = np.concatenate([a, b + len(outer)])
        assert np.abs(igl.winding_number(points, triangles, q[:1]))[0] > 1.5
        np.testing.assert_array_equal(
            inside_solid((points, triangles), q, method=method), want
        )


@pytest.mark.parametrize("method", ENGINES)
def test_overlapping_shells_read_by_parity_in_every_engine(method):
    # Two unit cubes overlapping in a slab, both wound outward: the overlap
    # is crossed twice on the way out (parity, as VTK counts), so it reads
    # outside for every engine, and the parts covered once read inside.
    a, t = box()
    b = a + np.array([0.5, 0.0, 0.0])
    points = np.concatenate([a, b])
    triangles = np.concatenate([t, t + len(a)])
    q = np.array([[0.25, 0.5, 0.5], [0.75, 0.5, 0.5], [1.25, 0.5, 0.5], [2, 2, 2]])
    np.testing.assert_array_equal(
        inside_solid((points, triangles), q, method=method),
        [True, False, True, False],
    )


@pytest.mark.parametrize("method", ENGINES)
def test_cavity_between_nested_spheres_is_outside(method):
    outer, t_outer = icosphere(2, radius=1.0)
    inner, t_inner = icosphere(2, radius=0.5)
    points = np.concatenate([outer, inner])
    triangles = np.concatenate([t_outer, inward(t_inner) + len(outer)])
    q = np.array(
        [[0, 0, 0], [0.1, -0.2, 0.05], [0.7, 0, 0], [0, -0.75, 0.1], [0, 0, 1.2]]
    )
    want = np.array([False, False, True, True, False])
    np.testing.assert_array_equal(
        inside_solid((points, triangles), q, method=method), want
    )
    np.testing.assert_array_equal(
        inside_solid((points, inward(triangles)), q, method=method), want
    )


@pytest.mark.parametrize("method", ENGINES)
def test_two_disjoint_bodies_wound_opposite_ways_are_both_inside(method):
    a, ta = box()
    b, tb = box((3, 0, 0), (4, 2, 1))
    points = np.concatenate([a, b])
    triangles = np.concatenate([ta, inward(tb) + len(a)])
    q = np.array([[0.5, 0.5, 0.5], [3.5, 1.5, 0.5], [2, 0.5, 0.5], [3.5, 2.5, 0.5]])
    np.testing.assert_array_equal(
        inside_solid((points, triangles), q, method=method),
        [True, True, False, False],
    )


# --- rays that graze edges and vertices --------------------------------------


def two_cubes():
    """Unit cubes at the origin and at (2, 2, 2): their box holds outside points."""
    a, ta = box()
    b, tb = box((2, 2, 2), (3, 3, 3))
    return np.concatenate([a, b]), np.concatenate([ta, tb + len(a)])


def in_two_cubes(q):
    return in_unit_cube(q) | in_unit_cube(q - 2)


def grazing_targets():
    """Corners, edge midpoints, face centres (on a face diagonal), centres."""
    corners, _ = box()
    pairs = (corners[:, None] + corners[None]) / 2
    one = np.unique(np.concatenate([corners, pairs.reshape(-1, 3)]), axis=0)
    return np.concatenate([one, one + 2])


def grazing_queries(direction, distance):
    """Points whose ray along ``direction`` meets a vertex or edge exactly."""
    return grazing_targets() - distance * direction


ALL_DIRECTIONS = np.concatenate([_embree.DIRECTIONS, -_embree.DIRECTIONS])


@pytest.mark.parametrize("distance", [0.3, 0.7, 1.5, 2.5])
@pytest.mark.parametrize("which", range(6))
def test_rays_through_vertices_and_edges_give_exact_answers(which, distance):
    q = grazing_queries(ALL_DIRECTIONS[which], distance)
    np.testing.assert_array_equal(
        inside_solid(two_cubes(), q, method="embree"), in_two_cubes(q)
    )


def test_the_grazing_queries_do_cast_their_first_ray_through_the_target():
    """Guards the test above: many first rays really hit a vertex or edge."""
    points, triangles = two_cubes()
    centre = np.full(3, 1.5)
    scene = _embree.build_scene(points - centre, triangles)
    hits = outside = 0
    for direction in ALL_DIRECTIONS:
        for distance in [0.3, 0.7, 1.5, 2.5]:
            q = grazing_queries(direction, distance)
            inside_box = (np.abs(q - centre) <= 1.5).all(axis=1)
            chosen = _embree.first_directions(q - centre, scene)
            cast = inside_box & np.isclose(chosen, direction).all(axis=1)
            hits += int(cast.sum())
            outside += int((cast & ~in_two_cubes(q)).sum())
    assert hits > 30 and outside > 10


@pytest.mark.parametrize("distance", [0.3, 0.7, 1.5])
def test_single_ray_parity_would_be_wrong_there_and_is_flagged(distance):
    """The fallback is needed: one direction alone miscounts these rays."""
    points, triangles = two_cubes()
    centre = np.full(3, 1.5)
    scene = _embree.build_scene(points - centre, triangles)
    direction = _embree.DIRECTIONS[0]
    q = grazing_queries(direction, distance)
    odd, suspect = _embree.ray_parity(scene.embree, q - centre, direction, scene.step)
    wrong = odd != in_two_cubes(q)
    assert wrong.any()
    assert suspect[wrong].all()


def test_queries_on_the_lattice_of_an_axis_aligned_grid_body_are_exact():
    # A 3 x 3 x 1 box, faces split along diagonals; queries on a quarter-unit
    # lattice line up with its vertices and diagonals along the axes.
    points, triangles = box((0, 0, 0), (3, 3, 1))
    g = np.arange(-1, 8) / 2.0 - 0.25
    q = np.stack(np.meshgrid(g, g, [0.5, 0.25, 1.25]), axis=-1).reshape(-1, 3)
    want = ((q > 0) & (q < [3, 3, 1])).all(axis=1)
    np.testing.assert_array_equal(inside_solid((points, triangles), q), want)


# --- the exact ray: exact, and chosen for a few locations --------------------


@pytest.fixture(params=["tilted", "straight up"])
def turn(request, monkeypatch):
    """The exact ray's direction: its own, or +z, where rays through the
    locations below a vertex or an edge meet it exactly (the ties the
    symbolic perturbation decides)."""
    if request.param == "straight up":
        from geoml_math import _parity

        monkeypatch.setattr(_parity, "_TURN", np.eye(3))
    return request.param


def test_exact_rays_through_vertices_and_edges_give_exact_answers(turn):
    """Below and above every corner, edge midpoint and face centre of two
    cubes: straight up, each ray runs exactly through a vertex or along an
    edge (or a face's diagonal)."""
    up = np.array([0.0, 0.0, 1.0])
    q = np.concatenate(
        [grazing_targets() + d * up for d in (-2.5, -1.5, -0.7, -0.3, 0.3, 0.7)]
    )
    q = np.concatenate([q, q + [0.5, 0.0, 0.0], q + [0.0, 0.5, 0.0]])
    q = q[surface_distance(*two_cubes(), q) > 1e-9]  # on a side wall: either
    assert len(q) > 200 and in_two_cubes(q).sum() >= 20
    np.testing.assert_array_equal(
        inside_solid(two_cubes(), q, method="exact_ray"), in_two_cubes(q)
    )


@pytest.mark.parametrize("shift", [np.zeros(3), MINE], ids=["origin", "mine-grid"])
def test_exact_rays_under_every_vertex_and_edge_of_a_rotated_body(shift, turn):
    """Locations sharing x and y with a vertex or an edge's midpoint, at
    heights away from the surface: the exact winding number's answer."""
    points, triangles = icosphere(2)
    rotation, _ = np.linalg.qr(np.random.default_rng(11).normal(size=(3, 3)))
    points = points @ rotation
    sites = np.concatenate([points, points[triangles[:, :2]].mean(axis=1)])
    heights = np.linspace(-1.25, 1.25, 11)
    q = np.repeat(sites, len(heights), axis=0)
    q[:, 2] = np.tile(heights, len(sites))
    q = q[surface_distance(points, triangles, q) > 1e-6]
    want = exact(points, triangles, q)
    assert 0 < want.sum() < len(q)
    got = inside_solid((points + shift, triangles), q + shift, method="exact_ray")
    np.testing.assert_array_equal(got, want)


def test_exact_rays_on_an_unwelded_soup_give_the_welded_answer():
    points, triangles = icosphere(2)
    q = np.random.default_rng(12).uniform(-1.2, 1.2, (400, 3))
    q = np.concatenate([q, points[::3] * [1, 1, 0.5]])  # under vertices too
    q = q[surface_distance(points, triangles, q) > 1e-6]
    got = inside_solid(soup(points, triangles), q, method="exact_ray")
    np.testing.assert_array_equal(got, exact(points, triangles, q))


def test_exact_rays_on_one_location_and_on_one_line_of_locations():
    """The grid over the locations' box has no width, or none in one axis."""
    points, triangles = icosphere(3)
    line = np.zeros((41, 3))
    line[:, 2] = np.linspace(-1.2, 1.2, 41) + 0.01
    along = np.zeros((41, 3))
    along[:, 0] = np.linspace(-1.2, 1.2, 41) + 0.01
    for q in (line, along, line[20:21], np.array([[0.3, -0.2, 0.1]] * 3)):
        q = q[surface_distance(points, triangles, q) > 1e-6]
        got = inside_solid((points, triangles), q, method="exact_ray")
        np.testing.assert_array_equal(got, exact(points, triangles, q))


def test_exact_rays_decline_triangles_too_large_to_bin(monkeypatch):
    """Past the binning's entry limit the checked winding number answers."""
    from geoml_math import _parity
    from geoml_math.geometry import _inside

    asked = []
    winding = _inside._inside_by_checked_winding

    def counting(p, t, x):
        asked.append(x.shape[0])
        return winding(p, t, x)

    monkeypatch.setattr(_parity, "ENTRY_LIMIT", 0)
    monkeypatch.setattr(_inside, "_inside_by_checked_winding", counting)
    q = cube_queries()
    got = inside_solid(box(), q, method="exact_ray")
    np.testing.assert_array_equal(got, in_unit_cube(q))
    in_box = ((q >= 0) & (q <= 1)).all(axis=1)
    assert asked == [int(in_box.sum())]


def engines_built(monkeypatch):
    from geoml_math.geometry import _inside

    built = []
    engine = _inside._engine

    def counting(method, *args):
        built.append(method)
        return engine(method, *args)

    monkeypatch.setattr(_inside, "_engine", counting)
    return built


def test_auto_takes_the_exact_ray_for_a_few_locations_on_a_large_body(
    monkeypatch,
):
    points, triangles = icosphere(4)  # 5120 triangles
    few = np.random.default_rng(13).uniform(-1.2, 1.2, (1000, 3))
    many = np.random.default_rng(14).uniform(-1.2, 1.2, (6000, 3))
    built = engines_built(monkeypatch)
    got_few = inside_solid((points, triangles), few)
    got_many = inside_solid((points, triangles), many)
    assert built == ["exact_ray", "embree"]
    for q, got in ((few, got_few), (many, got_many)):
        keep = surface_distance(points, triangles, q) > 1e-6
        np.testing.assert_array_equal(got[keep], exact(points, triangles, q[keep]))


def test_auto_keeps_embree_when_embree_is_asked_for_or_reused(monkeypatch):
    from geoml_math.geometry._inside import _Body

    points, triangles = icosphere(4)
    q = np.random.default_rng(15).uniform(-1.2, 1.2, (100, 3))
    built = engines_built(monkeypatch)
    inside_solid((points, triangles), q, method="embree")
    _Body(points, triangles, "auto", 1000).inside(q)  # a payload reuses its engine
    assert built == ["embree", "embree"]


# --- engines agree with the exact winding number -----------------------------


@given(
    seed=st.integers(0, 2**32 - 1),
    method=st.sampled_from(["embree", "exact_ray", "fast_winding_number"]),
    flip=st.booleans(),
    shift=st.sampled_from([np.zeros(3), MINE]),
    scale=st.sampled_from([1.0, 250.0]),
)
def test_engines_agree_with_exact_winding_number_away_from_the_surface(
    seed, method, flip, shift, scale
):
    rng = np.random.default_rng(seed)
    points, triangles = icosphere(2)
    bump = 1 + 0.2 * np.sin(3 * points[:, 0]) * np.cos(2 * points[:, 1])
    points = points * bump[:, None]
    rotation, _ = np.linalg.qr(rng.normal(size=(3, 3)))
    points = points @ rotation * scale
    if flip:
        triangles = inward(triangles)
    q = rng.uniform(-1.3, 1.3, (200, 3)) * scale
    keep = surface_distance(points, triangles, q) > 1e-6 * scale
    q = q[keep]
    want = exact(points, triangles, q)
    got = inside_solid((points + shift, triangles), q + shift, method=method)
    np.testing.assert_array_equal(got, want)


@pytest.mark.parametrize("kind", ["pair", "trimesh", "polydata"])
def test_every_kind_of_mesh_argument_gives_the_same_answer(kind):
    points, triangles = icosphere(2)
    q = np.random.default_rng(5).uniform(-1.2, 1.2, (300, 3))
    if kind == "trimesh":
        mesh = trimesh.Trimesh(points, triangles, process=False)
    elif kind == "polydata":
        if not HAS_PYVISTA:
            pytest.skip("needs pyvista")
        faces = np.column_stack([np.full(len(triangles), 3), triangles]).ravel()
        mesh = pv.PolyData(points, faces=faces)
    else:
        mesh = (points, triangles)
    np.testing.assert_array_equal(inside_solid(mesh, q), exact(points, triangles, q))


def test_agrees_with_trimesh_contains_away_from_the_surface():
    points, triangles = icosphere(3)
    q = np.random.default_rng(6).uniform(-1.2, 1.2, (2000, 3))
    q = q[surface_distance(points, triangles, q) > 1e-6]
    peer = trimesh.Trimesh(points, triangles, process=False).contains(q)
    np.testing.assert_array_equal(inside_solid((points, triangles), q), peer)


@pytest.mark.vtk
@pytest.mark.skipif(not HAS_PYVISTA, reason="needs pyvista")
def test_agrees_with_pyvista_select_enclosed_points_away_from_the_surface():
    import warnings

    points, triangles = icosphere(3)
    q = np.random.default_rng(7).uniform(-1.2, 1.2, (2000, 3))
    q = q[surface_distance(points, triangles, q) > 1e-6]
    faces = np.column_stack([np.full(len(triangles), 3), triangles]).ravel()
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")  # pyvista deprecates this filter
        out = pv.PolyData(q).select_enclosed_points(
            pv.PolyData(points, faces=faces), tolerance=1e-6, check_surface=False
        )
    peer = np.asarray(out.point_data["SelectedPoints"]).astype(bool)
    np.testing.assert_array_equal(inside_solid((points, triangles), q), peer)


@pytest.mark.parametrize("method", ["embree", "fast_winding_number"])
def test_chunked_answer_equals_unchunked(method):
    points, triangles = icosphere(2)
    q = np.random.default_rng(8).uniform(-1.2, 1.2, (500, 3))
    whole = inside_solid((points, triangles), q, method=method)
    chunked = inside_solid((points, triangles), q, method=method, chunk_size=7)
    np.testing.assert_array_equal(chunked, whole)


@pytest.mark.parametrize("method", ENGINES)
def test_an_unused_vertex_far_away_changes_nothing(method):
    points, triangles = box()
    points = np.concatenate([points, [[1e9, -1e9, 1e9]]])
    q = cube_queries()
    np.testing.assert_array_equal(
        inside_solid((points, triangles), q, method=method), in_unit_cube(q)
    )


# --- the closed-manifold check -----------------------------------------------


@pytest.mark.parametrize(
    "mesh",
    [box(), (box()[0], inward(box()[1])), soup(*box())],
    ids=["outward", "inward", "unwelded"],
)
def test_check_accepts_closed_bodies_however_wound_or_indexed(mesh):
    q = np.array([[0.5, 0.5, 0.5], [2, 2, 2]])
    np.testing.assert_array_equal(inside_solid(mesh, q, check=True), [True, False])


def cube_with_a_flap():
    """A cube with one extra triangle hanging off its top edge."""
    points, triangles = box()
    points = np.concatenate([points, [[0.5, 0.5, 2.0]]])
    return points, np.concatenate([triangles, [[4, 5, 8]]])


def test_check_accepts_two_bodies_touching_along_a_welded_edge():
    """manifold3d pairs the four half-edges, and the inside is well defined."""
    q = np.array([[0.5, 0.5, 0.5], [1.5, 1.5, 0.5], [1.5, 0.5, 0.5]])
    np.testing.assert_array_equal(
        inside_solid(two_cubes_sharing_an_edge(), q, check=True), [True, True, False]
    )


def two_cubes_sharing_an_edge():
    """Welded along the edge x = y = 1: four triangles use it."""
    a, ta = box()
    b, tb = box((1, 1, 0), (2, 2, 1))
    index = np.arange(8) + 8
    index[0], index[4] = 2, 6  # b's (1, 1, 0) and (1, 1, 1) are a's 2 and 6
    return np.concatenate([a, b]), np.concatenate([ta, index[tb]])


@pytest.mark.parametrize(
    "mesh",
    [
        (box()[0], box()[1][1:]),
        (box()[0], np.concatenate([box()[1][:4], inward(box()[1][4:6]), box()[1][6:]])),
        cube_with_a_flap(),
    ],
    ids=["open", "one-face-pair-flipped", "flap"],
)
def test_check_refuses_a_body_that_is_not_a_closed_manifold(mesh):
    with pytest.raises(ValueError, match="mesh is not a closed manifold"):
        inside_solid(mesh, [[0.5, 0.5, 0.5]], check=True)


def jittered_soup_cube(offset, jitter, seed=0):
    """A 10 m cube as a triangle soup, each corner copy moved by up to jitter."""
    points, triangles = soup(*box((0, 0, 0), (10, 10, 10)))
    rng = np.random.default_rng(seed)
    moved = points + offset + rng.uniform(-jitter, jitter, points.shape)
    return moved, triangles


@pytest.mark.parametrize("jitter", [1e-10, 1e-9, 1e-8, 1e-7])
@pytest.mark.parametrize("offset", [0.0, 7.1e6], ids=["origin", "mine-grid"])
def test_check_agrees_with_the_edge_counts_on_a_jittered_soup(offset, jitter):
    from geoml_math.geometry import open_edges, reversed_edges

    points, triangles = jittered_soup_cube(offset, jitter)
    assert open_edges(points, triangles) == reversed_edges(points, triangles) == 0
    before = points.copy(), triangles.copy()
    q = np.array([[5, 5, 5], [5, 5, 11], [0.5, 9.5, 0.5], [-0.5, 5, 5]]) + offset
    got = inside_solid((points, triangles), q, check=True)
    np.testing.assert_array_equal(got, [True, False, True, False])
    for now, then in zip((points, triangles), before):
        np.testing.assert_array_equal(now, then)  # only the check saw the weld


@pytest.mark.parametrize("offset", [0.0, 7.1e6], ids=["origin", "mine-grid"])
def test_check_still_refuses_a_jittered_soup_missing_a_face(offset):
    from geoml_math.geometry import open_edges

    points, triangles = jittered_soup_cube(offset, 1e-8)
    open_box = (points, triangles[2:])  # the bottom face's two triangles gone
    assert open_edges(*open_box) == 4
    with pytest.raises(ValueError, match="mesh is not a closed manifold"):
        inside_solid(open_box, [[5 + offset, 5, 5]], check=True)


def test_without_check_an_open_body_is_still_answered():
    points, triangles = box()
    assert inside_solid((points, triangles[2:]), [[5, 5, 5]]).tolist() == [False]


# --- bad input ---------------------------------------------------------------


@pytest.mark.parametrize("method", ENGINES)
def test_empty_coordinates_give_an_empty_boolean_array(method):
    got = inside_solid(box(), np.zeros((0, 3)), method=method)
    assert got.shape == (0,) and got.dtype == bool


@pytest.mark.parametrize(
    ("mesh", "coordinates", "kwargs", "error", "match"),
    [
        (box(), np.zeros((4, 2)), {}, ValueError, "coordinates must be a"),
        (box(), [[0, np.nan, 0]], {}, ValueError, "coordinates must be finite"),
        (box(), [[0, np.inf, 0]], {}, ValueError, "coordinates must be finite"),
        (box(), "here", {}, TypeError, "coordinates must be array-like"),
        ((box()[0], []), [[0, 0, 0]], {}, ValueError, "mesh triangles is empty"),
        ((box()[0][:5], box()[1]), [[0, 0, 0]], {}, ValueError, "mesh triangles"),
        (
            (np.where(np.eye(8, 3) > 0, np.nan, box()[0]), box()[1]),
            [[0, 0, 0]],
            {},
            ValueError,
            "mesh points must be finite",
        ),
        ("cube.stl", [[0, 0, 0]], {}, TypeError, "mesh must be a pyvista.PolyData"),
        (
            box(),
            [[0, 0, 0]],
            {"method": "ray"},
            ValueError,
            "method must be one of 'auto', 'embree', 'fast_winding_number'",
        ),
        (box(), [[0, 0, 0]], {"check": "yes"}, TypeError, "check must be True"),
        (box(), [[0, 0, 0]], {"chunk_size": 0}, ValueError, "chunk_size"),
    ],
    ids=[
        "2d",
        "nan",
        "inf",
        "string",
        "empty-mesh",
        "index-range",
        "nan-mesh",
        "not-a-mesh",
        "method",
        "check",
        "chunk",
    ],
)
def test_bad_input_raises_naming_the_argument(mesh, coordinates, kwargs, error, match):
    with pytest.raises(error, match=match):
        inside_solid(mesh, coordinates, **kwargs)


def test_vtk_without_pyvista_names_the_extra(monkeypatch):
    monkeypatch.setitem(sys.modules, "pyvista", None)  # import now fails
    with pytest.raises(ImportError, match=r"geoml-math\[vtk\]"):
        inside_solid(box(), [[0.5, 0.5, 0.5]], method="vtk")


def test_method_is_keyword_only():
    with pytest.raises(TypeError):
        inside_solid(box(), [[0, 0, 0]], "embree")


@pytest.mark.parametrize("method", ENGINES)
def test_read_only_inputs_are_accepted_and_unmodified(method):
    points, triangles = read_only(*box())
    q = read_only(cube_queries())
    before = points.copy(), triangles.copy(), q.copy()
    inside_solid((points, triangles), q, method=method)
    for now, then in zip((points, triangles, q), before):
        np.testing.assert_array_equal(now, then)


def test_importing_the_engines_loads_none_of_their_libraries():
    import subprocess

    heavy = ("embreex", "igl", "manifold3d", "pyvista", "vtk", "trimesh")
    code = (
        "import sys, geoml_math.geometry._inside, geoml_math.adapters._convert, "
        "geoml_math.adapters._embree, geoml_math.adapters._winding, "
        "geoml_math.adapters._vtk, geoml_math.adapters._manifold; "
        f"print(' '.join(m for m in {heavy!r} if m in sys.modules))"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True
    )
    assert out.stdout.split() == []


@pytest.mark.vtk
@pytest.mark.skipif(not HAS_PYVISTA, reason="needs pyvista")
@pytest.mark.parametrize("method", ENGINES)
def test_an_unwelded_pyvista_cylinder_with_polygon_caps_is_a_closed_body(method):
    # pyvista.Cylinder: axis along x, 40-gon caps, caps and sides not welded
    cylinder = pv.Cylinder(radius=1.0, height=2.0, resolution=40)
    assert not cylinder.is_all_triangles
    q = np.array(
        [[0, 0, 0], [0.9, 0, 0], [0, 0, 0.95], [1.1, 0, 0], [0, 0, 1.05], [0, 0.8, 0.8]]
    )
    cylinder.points = cylinder.points + MINE
    got = inside_solid(cylinder, q + MINE, method=method, check=True)
    np.testing.assert_array_equal(got, [True, True, True, False, False, False])


# --- cross_check: two engines, one answer -------------------------------------

OFFSETS = [np.zeros(3), np.array([5.5e5, 6.0e6, 1.2e3])]


@pytest.mark.parametrize("offset", OFFSETS, ids=["origin", "mine-grid"])
def test_cross_check_gives_the_default_answer_on_a_closed_body(offset):
    points, triangles = icosphere(3)
    rng = np.random.default_rng(0)
    q = rng.uniform(-1.2, 1.2, (5000, 3))
    expected = inside_solid((points, triangles), q)
    got = inside_solid((points + offset, triangles), q + offset, cross_check=True)
    np.testing.assert_array_equal(got, expected)


def test_cross_check_names_how_many_and_the_first_where_the_engines_disagree():
    points, triangles = icosphere(3)
    rng = np.random.default_rng(0)
    q = rng.uniform(-1.2, 1.2, (20000, 3))
    holed = (points, triangles[5:])  # five faces gone: inside is not defined
    with pytest.raises(ValueError, match=r"disagree on \d+ of 20000 queries.*row \d+"):
        inside_solid(holed, q, cross_check=True)


def flip(engine):
    def flipped(*args, **kwargs):
        return ~engine(*args, **kwargs)

    return flipped


def test_cross_check_refuses_a_wrong_engine_away_from_the_surface(monkeypatch):
    monkeypatch.setattr(_embree, "inside_by_rays", flip(_embree.inside_by_rays))
    q = np.array([[0.5, 0.5, 0.5], [0.2, 0.3, 0.9]])  # well inside the cube
    with pytest.raises(ValueError, match="2 of 2 queries.*row 0.*embree says outside"):
        inside_solid(box(), q, cross_check=True)


def test_cross_check_lets_the_engines_differ_on_the_surface(monkeypatch):
    """On a face (distance 0) either answer is right: no error; where the two
    engines differ there, libigl's exact answer is given."""
    points, triangles = box()
    centred = points - 0.5, triangles
    on_faces = points[triangles].mean(axis=1)
    rays = ~_embree.inside_by_rays(*centred, on_faces - 0.5)
    fast = _winding.inside_by_winding(*centred, on_faces - 0.5)
    exact = _winding.inside_by_winding(*centred, on_faces - 0.5, exact=True)
    assert (rays != fast).any()  # the case is exercised
    monkeypatch.setattr(_embree, "inside_by_rays", flip(_embree.inside_by_rays))
    got = inside_solid((points, triangles), on_faces, cross_check=True)
    np.testing.assert_array_equal(got[rays != fast], exact[rays != fast])
    np.testing.assert_array_equal(got[rays == fast], rays[rays == fast])


def test_cross_check_runs_after_the_manifold_check():
    points, triangles = box()
    with pytest.raises(ValueError, match="not a closed manifold"):
        inside_solid(
            (points, triangles[1:]), [[0.5, 0.5, 0.5]], check=True, cross_check=True
        )
    got = inside_solid(
        box(), [[0.5, 0.5, 0.5], [2, 2, 2]], check=True, cross_check=True
    )
    np.testing.assert_array_equal(got, [True, False])


@pytest.mark.parametrize(
    "kwargs, error, match",
    [
        ({"cross_check": "yes"}, TypeError, "cross_check must be True or False"),
        ({"cross_check": True, "method": "vtk"}, ValueError, "leave method at 'auto'"),
    ],
)
def test_cross_check_refuses_bad_arguments(kwargs, error, match):
    with pytest.raises(error, match=match):
        inside_solid(box(), [[0.5, 0.5, 0.5]], **kwargs)


def test_cross_check_on_a_dask_array_gives_the_numpy_answer():
    da = pytest.importorskip("dask.array")
    points, triangles = icosphere(2)
    rng = np.random.default_rng(1)
    q = rng.uniform(-1.2, 1.2, (3000, 3))
    lazy = inside_solid(
        (points, triangles), da.from_array(q, chunks=700), cross_check=True
    )
    np.testing.assert_array_equal(
        lazy.compute(scheduler="threads"), inside_solid((points, triangles), q)
    )
