"""concave_hull / ConcaveHull: Delaunay simplices under a circumradius."""

from __future__ import annotations

import warnings

import numpy as np
import pytest
from hypothesis import assume, given
from hypothesis import strategies as st
from scipy.spatial import ConvexHull, Delaunay
from scipy.spatial.transform import Rotation

from geoml_math.geometry import ConcaveHull, concave_hull, edge_defects, open_edges
from tests._meshes import read_only


def ball(d, n_inside=300, n_shell=400, seed=0):
    """Interior points within 0.8 and an even shell at 1: no slivers, so
    every Delaunay simplex has a circumradius of about 1 or less."""
    rng = np.random.default_rng(seed)
    inner = rng.normal(size=(n_inside, d))
    inner *= (
        0.8 * rng.uniform(size=n_inside) ** (1 / d) / np.linalg.norm(inner, axis=1)
    )[:, None]
    if d == 2:
        t = np.linspace(0, 2 * np.pi, n_shell, endpoint=False)
        shell = np.c_[np.cos(t), np.sin(t)]
    else:
        i = np.arange(n_shell) + 0.5
        z = 1 - 2 * i / n_shell
        r = np.sqrt(1 - z * z)
        phi = np.pi * (1 + 5**0.5) * i
        shell = np.c_[r * np.cos(phi), r * np.sin(phi), z]
    return np.vstack([inner, shell])


def u_shape(d, spacing=0.25, seed=1):
    """A jittered U over [0, 10]^2 minus the notch [4, 6] x [3, 10]; in 3-D
    extruded over z in [0, 2]."""
    rng = np.random.default_rng(seed)
    axes = [np.arange(0, 10 + 1e-9, spacing)] * 2
    if d == 3:
        axes.append(np.arange(0, 2 + 1e-9, spacing))
    g = np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, d)
    g = g[~((g[:, 0] > 4) & (g[:, 0] < 6) & (g[:, 1] > 3))]
    return g + rng.uniform(-0.02, 0.02, g.shape)


def measure(points, simplices):
    """Sum of simplex areas (2-D) or volumes (3-D), signed."""
    d = points.shape[1]
    e = points[simplices[:, 1:]] - points[simplices[:, :1]]
    return np.linalg.det(e).sum() / (2 if d == 2 else 6)


def boundary_measure(points, boundary):
    """Area (2-D, shoelace) or volume (3-D, divergence) the facets enclose."""
    c = points.mean(axis=0)
    f = points[boundary] - c
    if points.shape[1] == 2:
        return 0.5 * np.sum(f[:, 0, 0] * f[:, 1, 1] - f[:, 1, 0] * f[:, 0, 1])
    return np.linalg.det(f).sum() / 6


def boundary_size(points, boundary):
    """Total length (2-D) or area (3-D) of the boundary facets."""
    f = points[boundary]
    if points.shape[1] == 2:
        return np.linalg.norm(f[:, 1] - f[:, 0], axis=1).sum()
    return (
        0.5
        * np.linalg.norm(np.cross(f[:, 1] - f[:, 0], f[:, 2] - f[:, 0]), axis=1).sum()
    )


def assert_closed(points, boundary):
    """Every boundary edge (3-D) or vertex (2-D) is shared: no open ends."""
    if points.shape[1] == 3:
        assert open_edges(points, boundary) == 0
    else:
        n = len(points)
        starts = np.bincount(boundary[:, 0], minlength=n)
        np.testing.assert_array_equal(starts, np.bincount(boundary[:, 1], minlength=n))


def lattice(*axes):
    """The points of a rectilinear grid, one per row."""
    return np.stack(np.meshgrid(*axes, indexing="ij"), -1).reshape(-1, len(axes))


def drill_holes():
    """25 vertical holes on a 10 m collar grid, a sample every 2 m."""
    return lattice(
        np.arange(0, 50, 10.0), np.arange(0, 50, 10.0), np.arange(0, 40, 2.0)
    )


def rotated(points, seed=0):
    q = np.linalg.qr(np.random.default_rng(seed).normal(size=(points.shape[1],) * 2))[0]
    return points @ q


MINE = np.array([7.1e6, 5.3e6, 300.0])
GRID_5 = lattice(*[np.arange(5.0)] * 3)
GRID_2D = lattice(np.arange(0, 60, 10.0), np.arange(0, 50, 10.0))


def circumradius(points, simplices):
    """Independently: solve 2 (p_i - p_0) . c = |p_i|^2 - |p_0|^2."""
    p = points[simplices]
    a = 2 * (p[:, 1:] - p[:, :1])
    b = (p[:, 1:] ** 2).sum(-1) - (p[:, :1] ** 2).sum(-1)
    centre = np.linalg.solve(a, b[..., None])[..., 0]
    return np.linalg.norm(centre - p[:, 0], axis=1)


# --- the promises -----------------------------------------------------------


@pytest.mark.parametrize("d", [2, 3])
def test_a_length_beyond_the_spread_gives_the_convex_hull(d):
    points = ball(d)
    hull = concave_hull(points, 3.0)
    convex = ConvexHull(points)
    assert hull.kept.all()
    assert measure(points, hull.simplices) == pytest.approx(convex.volume, rel=1e-10)
    assert len(hull.boundary) == len(convex.simplices)
    facets = points[hull.boundary]
    if d == 2:
        size = np.linalg.norm(facets[:, 1] - facets[:, 0], axis=1).sum()
    else:
        size = (
            0.5
            * np.linalg.norm(
                np.cross(facets[:, 1] - facets[:, 0], facets[:, 2] - facets[:, 0]),
                axis=1,
            ).sum()
        )
    assert size == pytest.approx(convex.area, rel=1e-10)
    assert sorted(map(sorted, hull.boundary.tolist())) == sorted(
        map(sorted, convex.simplices.tolist())
    )


@pytest.mark.parametrize("length", [1e6, 1e12, np.inf])
@pytest.mark.parametrize(
    "points",
    [
        drill_holes(),
        drill_holes() + MINE,
        GRID_5,
        GRID_5 + MINE,
        rotated(drill_holes()) + MINE,
        rotated(GRID_5 * 10.0) + MINE,
        GRID_2D,
        GRID_2D + MINE[:2],
        rotated(GRID_2D) + MINE[:2],
    ],
    ids=[
        "drill-holes",
        "drill-holes-mine-grid",
        "grid-5x5x5",
        "grid-5x5x5-mine-grid",
        "rotated-drill-holes-mine-grid",
        "rotated-grid-mine-grid",
        "grid-2d",
        "grid-2d-mine-grid",
        "rotated-grid-2d-mine-grid",
    ],
)
def test_gridded_data_at_a_length_beyond_the_spread_gives_the_convex_hull(
    points, length
):
    # Delaunay on a grid holds flat simplices (four coplanar corners of a
    # cell face; at rounding level once rotated to mine-grid coordinates).
    # They have no thickness, so the kept simplices either side of one meet
    # and no facet inside the body is boundary.
    hull = concave_hull(points, length)
    convex = ConvexHull(points - points.mean(axis=0))
    assert boundary_size(points, hull.boundary) == pytest.approx(convex.area, rel=1e-9)
    assert_closed(points, hull.boundary)
    assert boundary_measure(points, hull.boundary) == pytest.approx(
        convex.volume, rel=1e-9
    )
    assert measure(points, hull.simplices) == pytest.approx(convex.volume, rel=1e-9)


@pytest.mark.parametrize("offset", [0.0, MINE], ids=["local", "mine-grid"])
def test_a_notch_in_a_grid_is_left_out_and_the_boundary_is_its_surface(offset):
    # A 4 m cube of 1 m cells less the samples at x = 2, y >= 2: the cells
    # bridging the notch are 2 x 1 x 1 boxes (circumradius 1.22), the others
    # unit cubes (0.87) and, at the foot of the notch, prisms over right
    # triangles (0.87 and 1.12).  At length 1.2 the hull is the U prism:
    # volume 64 - 16, area 2 * 12 (the U's ends) + 20 * 4 (its sides).
    points = GRID_5[~((GRID_5[:, 0] == 2) & (GRID_5[:, 1] >= 2))] + offset
    hull = concave_hull(points, 1.2)
    assert_closed(points, hull.boundary)
    kept = measure(points, hull.simplices)
    assert kept == pytest.approx(48.0, rel=1e-9)
    assert boundary_measure(points, hull.boundary) == pytest.approx(kept, rel=1e-9)
    assert boundary_size(points, hull.boundary) == pytest.approx(104.0, rel=1e-9)
    probes = np.array([[2.0, 3.0, 2.0], [2.0, 1.0, 2.0], [0.5, 3.5, 0.5]]) + offset
    assert hull.contains(probes).tolist() == [False, True, True]


@given(
    seed=st.integers(0, 2**32 - 1),
    d=st.sampled_from([2, 3]),
    keep=st.floats(0.4, 1.0),
    length=st.floats(0.6, 3.0) | st.just(np.inf),
    far=st.booleans(),
)
def test_on_grid_subsets_the_boundary_is_closed_and_encloses_the_kept_simplices(
    seed, d, keep, length, far
):
    rng = np.random.default_rng(seed)
    grid = lattice(*[np.arange(5.0 if d == 3 else 7.0)] * d)
    points = grid[rng.uniform(size=len(grid)) < keep] + (MINE[:d] if far else 0.0)
    centred = points - points.mean(axis=0)
    assume(len(points) > d and np.linalg.matrix_rank(centred) == d)
    hull = concave_hull(points, length)
    assert_closed(points, hull.boundary)
    kept = measure(points, hull.simplices)
    assert boundary_measure(points, hull.boundary) == pytest.approx(kept, abs=1e-9)
    if length == np.inf:
        convex = ConvexHull(points - points.mean(axis=0))
        assert kept == pytest.approx(convex.volume, rel=1e-9)
        assert boundary_size(points, hull.boundary) == pytest.approx(
            convex.area, rel=1e-9
        )


def assert_convex_hull_surface(points, hull, rel=1e-9):
    """Closed, each directed edge walked once, and the convex hull's area
    and volume: what an infinite length promises (3-D)."""
    assert edge_defects(points, hull.boundary, precision=None) == (0, 0)
    e = hull.boundary[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2)
    assert sorted(map(tuple, e.tolist())) == sorted(map(tuple, e[:, ::-1].tolist()))
    convex = ConvexHull(points - points.mean(axis=0))
    assert boundary_size(points, hull.boundary) == pytest.approx(convex.area, rel=rel)
    assert boundary_measure(points, hull.boundary) == pytest.approx(
        convex.volume, rel=rel
    )


@pytest.mark.parametrize("seed", range(4))
def test_needles_along_a_rotated_grid_line_are_flat(seed):
    # Rotated to mine-grid coordinates, Qhull's tetrahedra on a grid include
    # "needles": four vertices along one grid line.  Every facet of one is
    # rounding noise, so its height |det E| / largest facet is noise over
    # noise and need not be small; it is flat all the same, and must not be
    # kept (radius ~1e8) and wound by the sign of the noise, which left the
    # convex hull's surface with unmatched edges.
    grid = lattice(*[np.arange(6.0)] * 3)
    matrix = Rotation.random(random_state=seed).as_matrix()
    points = grid @ matrix.T * 10.0 + np.array([7.1e6, 5.3e5, 1200.0])
    hull = concave_hull(points, np.inf)
    assert_convex_hull_surface(points, hull)
    # Every kept simplex is a piece of a 10 m cell: none is a needle.
    assert circumradius(points - points.mean(axis=0), hull.simplices).max() < 9.0


@given(
    sizes=st.tuples(*[st.integers(3, 6)] * 3),
    seed=st.integers(0, 2**32 - 1),
    scale=st.floats(0.01, 1000.0),
    offset=st.sampled_from([(0.0, 0.0, 0.0), (7.1e6, 5.3e5, 1200.0), tuple(MINE)]),
)
def test_rotated_grids_at_an_infinite_length_give_the_convex_hull(
    sizes, seed, scale, offset
):
    grid = lattice(*[np.arange(float(n)) for n in sizes])
    matrix = Rotation.random(random_state=seed).as_matrix()
    points = grid @ matrix.T * scale + np.array(offset)
    hull = concave_hull(points, np.inf)
    # The input coordinates are rounded to eps |offset|, which moves the
    # grid's faces off their planes by that over a cell of ``scale``.
    rel = 1e-9 + 16 * np.finfo(float).eps * max(offset) / scale
    assert_convex_hull_surface(points, hull, rel)


@given(seed=st.integers(0, 2**32 - 1), p=st.floats(0.3, 0.95), far=st.booleans())
def test_whatever_is_kept_beside_flat_simplices_the_boundary_stays_closed(seed, p, far):
    # Arbitrary kept masks on a grid, not only those a length gives: a side
    # of a flat face may then be part kept, part not.  The boundary must stay
    # closed, enclose the kept volume, and be no larger than the one that
    # counts every flat simplex as unkept.
    import geoml_math.geometry._hull as module

    orient = module._orient_and_circumradius
    rng = np.random.default_rng(seed)

    def random_radii(*args):
        oriented, radius, neg, flat = orient(*args)
        radius = np.where(rng.uniform(size=len(radius)) < p, 0.5, 2.0)
        radius[flat] = np.inf
        return oriented, radius, neg, flat

    points = GRID_5 + (MINE if far else 0.0)
    with pytest.MonkeyPatch.context() as patch:
        patch.setattr(module, "_orient_and_circumradius", random_radii)
        hull = concave_hull(points, 1.0)
    assert_closed(points, hull.boundary)
    kept = measure(points, hull.simplices)
    assert boundary_measure(points, hull.boundary) == pytest.approx(kept, abs=1e-9)
    nb = hull._delaunay.neighbors
    walls = hull.kept[:, None] & ~np.where(nb >= 0, hull.kept[nb], False)
    s, j = np.nonzero(walls)
    others = np.array([[k for k in range(4) if k != i] for i in range(4)])
    plain = hull._delaunay.simplices[s[:, None], others[j]]
    assert boundary_size(points, hull.boundary) <= boundary_size(points, plain) + 1e-9


@pytest.mark.parametrize(("d", "spacing", "length"), [(2, 0.25, 0.5), (3, 0.5, 0.8)])
def test_a_notch_wider_than_the_length_is_left_out(d, spacing, length):
    # The notch is 2 wide: a simplex bridging it has a circumradius >= 1.
    points = u_shape(d, spacing)
    z = [1.0] if d == 3 else []
    notch = np.array([[5.0, 6.0] + z, [5.0, 9.0] + z, [4.5, 4.0] + z])
    arms = np.array([[2.0, 6.0] + z, [8.0, 9.0] + z, [5.0, 1.5] + z])
    tight = concave_hull(points, length)
    assert not tight.contains(notch).any()
    assert tight.contains(arms).all()
    # The U's area is 100 - 14 = 86 (times 2 in 3-D): the kept region is it.
    area = 86.0 * (2.0 if d == 3 else 1.0)
    assert measure(tight.points, tight.simplices) == pytest.approx(area, rel=0.02)
    # At a length above the notch's half width the notch is bridged.
    assert concave_hull(points, 20.0).contains(notch).all()


@pytest.mark.parametrize("d", [2, 3])
def test_a_small_cloud_at_mine_grid_coordinates_keeps_all_its_points(d):
    rng = np.random.default_rng(2)
    cloud = rng.uniform(0.0, 6.0, (200, d))
    far = cloud + np.r_[6.2e6, 7.1e6, 350.0][:d]
    near_hull = concave_hull(cloud, 20.0)
    far_hull = concave_hull(far, 20.0)
    # Every sample is a vertex of a kept simplex, and the hull is the one
    # the same cloud has at the origin.
    assert len(np.unique(far_hull.simplices)) == 200
    assert sorted(map(sorted, far_hull.simplices.tolist())) == sorted(
        map(sorted, near_hull.simplices.tolist())
    )
    assert measure(far, far_hull.simplices) == pytest.approx(
        measure(cloud, near_hull.simplices), rel=1e-6
    )
    probes = rng.uniform(-1.0, 7.0, (300, d))
    np.testing.assert_array_equal(
        far_hull.contains(probes + far[0] - cloud[0]), near_hull.contains(probes)
    )


@given(
    seed=st.integers(0, 2**32 - 1),
    d=st.sampled_from([2, 3]),
    length=st.floats(0.05, 2.0),
)
def test_kept_simplices_are_those_with_circumradius_below_length(seed, d, length):
    points = np.random.default_rng(seed).uniform(0.0, 1.0, (40, d))
    hull = concave_hull(points, length)
    tri = Delaunay(points - points.mean(axis=0))
    radius = circumradius(points, tri.simplices)
    # Away from rounding at the threshold, the rule is exactly r < length.
    clear = np.abs(radius - length) > 1e-9 * length
    np.testing.assert_array_equal(hull.kept[clear], (radius < length)[clear])
    assert hull.kept.dtype == bool and hull.kept.shape == (len(tri.simplices),)


@given(
    seed=st.integers(0, 2**32 - 1),
    d=st.sampled_from([2, 3]),
    length=st.floats(0.08, 1.0),
)
def test_the_boundary_is_wound_outward_and_closed(seed, d, length):
    points = np.random.default_rng(seed).uniform(0.0, 1.0, (50, d))
    hull = concave_hull(points, length)
    # Outward winding: the facets enclose exactly the kept simplices.
    enclosed = boundary_measure(points, hull.boundary)
    assert enclosed == pytest.approx(measure(points, hull.simplices), abs=1e-12)
    # Closed: every directed edge (2-D: vertex in / out) has its reverse.
    if d == 2:
        starts = np.bincount(hull.boundary[:, 0], minlength=50)
        ends = np.bincount(hull.boundary[:, 1], minlength=50)
        np.testing.assert_array_equal(starts, ends)
    else:
        e = hull.boundary[:, [0, 1, 1, 2, 2, 0]].reshape(-1, 2)
        fwd = sorted(map(tuple, e.tolist()))
        rev = sorted(map(tuple, e[:, ::-1].tolist()))
        assert fwd == rev


@pytest.mark.parametrize("d", [2, 3])
def test_kept_simplices_are_positively_oriented(d):
    points = np.random.default_rng(5).uniform(0.0, 1.0, (80, d))
    hull = concave_hull(points, 0.3)
    e = points[hull.simplices[:, 1:]] - points[hull.simplices[:, :1]]
    assert (np.linalg.det(e) > 0).all()


@pytest.mark.parametrize("d", [2, 3])
def test_contains_means_inside_a_kept_simplex(d):
    rng = np.random.default_rng(6)
    points = rng.uniform(0.0, 1.0, (60, d))
    hull = concave_hull(points, 0.25)
    probes = rng.uniform(-0.1, 1.1, (400, d))
    # Brute force: barycentric coordinates in every kept simplex.
    p = points[hull.simplices]
    t = np.linalg.inv((p[:, 1:] - p[:, :1]).transpose(0, 2, 1))
    lam = np.einsum("sij,psj->psi", t, probes[:, None, :] - p[None, :, 0])
    lam = np.concatenate([1 - lam.sum(-1, keepdims=True), lam], axis=-1)
    inside = (lam >= -1e-12).all(-1).any(-1)
    margin = (np.abs(lam) > 1e-9).all(-1).all(-1)  # not on any facet
    np.testing.assert_array_equal(hull.contains(probes)[margin], inside[margin])


def test_the_class_and_the_function_agree():
    points = u_shape(2, spacing=0.5)
    a, b = ConcaveHull(points, 0.7), concave_hull(points, 0.7)
    assert isinstance(b, ConcaveHull)
    np.testing.assert_array_equal(a.kept, b.kept)
    np.testing.assert_array_equal(a.simplices, b.simplices)
    np.testing.assert_array_equal(a.boundary, b.boundary)
    assert b.length == 0.7 and type(b.length) is float


@pytest.mark.parametrize("d", [2, 3])
def test_attributes_have_the_documented_shapes(d):
    points = np.random.default_rng(7).uniform(0.0, 1.0, (30, d))
    hull = concave_hull(points, 0.4)
    assert hull.points.shape == (30, d) and hull.points.dtype == np.float64
    assert hull.simplices.shape == (hull.kept.sum(), d + 1)
    assert hull.boundary.shape[1] == d
    assert hull.simplices.dtype == hull.boundary.dtype == np.int64
    assert hull.contains(points[:0]).shape == (0,)


def test_nothing_kept_gives_an_empty_hull():
    hull = concave_hull([[0, 0], [1, 0], [0, 1], [1, 1]], 0.1)
    assert hull.simplices.shape == (0, 3)
    assert hull.boundary.shape == (0, 2)
    assert not hull.contains([[0.5, 0.5]]).any()


def test_inputs_are_not_modified_and_points_are_a_copy():
    points = read_only(np.random.default_rng(8).uniform(0.0, 1.0, (30, 3)))
    hull = concave_hull(points, 0.5)
    np.testing.assert_array_equal(hull.points, points)
    assert hull.points is not points and not hull.points.flags.writeable
    probes = read_only(np.full((2, 3), 0.5))
    hull.contains(probes)


# --- errors -----------------------------------------------------------------


@pytest.mark.parametrize(
    ("points", "match"),
    [
        ([[0.0, 0.0], [1.0, 0.0]], "at least 3 points, got 2"),
        ([[0.0, 0.0, 0.0], [1.0, 0.0, 0.0], [0.0, 1.0, 0.0]], "at least 4 points"),
        ([[0.0, 0.0], [1.0, 1.0], [2.0, 2.0], [5.0, 5.0]], "lie on a line"),
        (
            [[0, 0, 0], [1, 0, 0], [0, 1, 0], [1, 1, 0], [3, 2, 0]],
            "lie on a plane",
        ),
        ([[7.1e6, 6.2e6, 1.0]] * 6, "lie on a plane"),
        (np.c_[np.arange(9.0), 2.0 * np.arange(9.0)] + [6.2e6, 7.1e6], "on a line"),
        (
            np.c_[np.random.default_rng(0).uniform(0, 9, (40, 2)), np.zeros(40)]
            @ np.linalg.qr(np.random.default_rng(1).normal(size=(3, 3)))[0]
            + [6.2e6, 7.1e6, 350.0],
            "lie on a plane",
        ),
    ],
    ids=[
        "2-points",
        "3-points-3d",
        "collinear",
        "coplanar",
        "all-one-point",
        "collinear-mine-grid",
        "tilted-plane-mine-grid",
    ],
)
def test_points_that_do_not_span_their_space_raise(points, match):
    with pytest.raises(ValueError, match=f"do not span their space.*{match}"):
        concave_hull(points, 1.0)


@pytest.mark.parametrize("d", [2, 3])
@pytest.mark.parametrize("n", [0, 1])
def test_too_few_points_raise_before_any_arithmetic(d, n):
    with warnings.catch_warnings():
        warnings.simplefilter("error")
        with pytest.raises(
            ValueError,
            match=rf"points do not span.*at least {d + 1} points, got {n}.*"
            rf"\({n}, {d}\)",
        ):
            concave_hull(np.zeros((n, d)), 1.0)


@pytest.mark.parametrize("d", [2, 3])
def test_an_infinite_length_keeps_every_simplex_but_the_flat_ones(d):
    points = ball(d)
    hull = concave_hull(points, np.inf)
    assert hull.length == np.inf and "length=inf" in repr(hull)
    assert hull.kept.all()
    np.testing.assert_array_equal(hull.boundary, concave_hull(points, 3.0).boundary)
    grid = GRID_5 if d == 3 else GRID_2D
    on_grid = concave_hull(grid, float("inf"))
    e = (
        grid[on_grid._delaunay.simplices[:, 1:]]
        - grid[on_grid._delaunay.simplices[:, :1]]
    )
    np.testing.assert_array_equal(on_grid.kept, np.linalg.det(e) != 0)


def test_a_qhull_failure_is_a_value_error(monkeypatch):
    import scipy.spatial

    def fail(*args, **kwargs):
        raise scipy.spatial.QhullError("QH6214 qhull input error: made up")

    monkeypatch.setattr(scipy.spatial, "Delaunay", fail)
    with pytest.raises(ValueError, match="Qhull could not triangulate.*QH6214"):
        concave_hull(np.random.default_rng(0).uniform(size=(10, 2)), 1.0)


@pytest.mark.parametrize(
    ("points", "length", "error", "match"),
    [
        ([[0.0, 0.0, 0.0, 0.0]] * 5, 1.0, ValueError, r"\(n, 2\) or \(n, 3\)"),
        ([[0.0, 0.0], [1.0, np.nan], [0.0, 1.0]], 1.0, ValueError, "finite"),
        ([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]], 0.0, ValueError, "positive"),
        ([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]], -2.0, ValueError, "positive"),
        ([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]], -np.inf, ValueError, "positive"),
        ([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]], np.nan, ValueError, "length.*nan"),
        ([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]], "1", TypeError, "length"),
        ("points", 1.0, TypeError, "points"),
    ],
)
def test_bad_arguments_raise(points, length, error, match):
    with pytest.raises(error, match=match):
        concave_hull(points, length)


def test_contains_checks_the_dimension():
    hull = concave_hull([[0, 0], [1, 0], [0, 1]], 5.0)
    with pytest.raises(ValueError, match=r"coordinates must be a \(n, 2\) array"):
        hull.contains([[0.0, 0.0, 0.0]])
