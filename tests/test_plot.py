"""geoml_math.plot: what is drawn is what the geometry counts.

The pictures are checked through their artists (every collection carries a
gid naming the defect it marks) and through the rendered pixels: the image
is not blank, each defect colour shows inside the axes where that defect
exists, and none shows where it does not.
"""

from __future__ import annotations

import re
from collections import Counter

import numpy as np
import pytest
from _meshes import box, read_only
from hypothesis import given, settings
from hypothesis import strategies as st

from geoml_math.geometry import (
    components,
    concave_hull,
    declustering_weights,
    edge_defects,
)
from geoml_math.plot import (
    DEFECT_COLOURS,
    plot_cell_size_curve,
    plot_declustering,
    plot_defects,
    plot_hull,
    save_figure,
)

EDGE_KINDS = (
    "open_edges",
    "reversed_edges",
    "edges_on_3_faces",
    "touching_edges",
    "edges_on_5_or_more_faces",
)


# --------------------------------------------------------------------------
# meshes with known defects
# --------------------------------------------------------------------------


def cube_hole():
    p, t = box()
    return p, t[1:]


def cube_flipped():
    p, t = box()
    t[2] = t[2, ::-1]
    return p, t


def cubes_sharing_an_edge():
    """Two unit cubes meeting along the edge x = 1, y = 1."""
    p, t = box()
    q, u = box((1.0, 1.0, 0.0), (2.0, 2.0, 1.0))
    return np.vstack([p, q]), np.vstack([t, u + 8])


def cube_twinned():
    """A cube with its top triangle (4, 5, 6) recorded again, flipped."""
    p, t = box()
    return p, np.vstack([t, t[2, ::-1]])


def cube_degenerate():
    p, t = box()
    return p, np.vstack([t, [[4, 4, 5]]])


def fan_of_five():
    """Five triangles on the edge 0-1, fanned round it (a crowded edge)."""
    angle = np.linspace(0.0, 2.0 * np.pi, 5, endpoint=False)
    rim = np.column_stack([np.full(5, 0.5), np.cos(angle), np.sin(angle)])
    pts = np.vstack([[[0.0, 0.0, 0.0], [1.0, 0.0, 0.0]], rim])
    return pts, np.array([[0, 1, 2 + k] for k in range(5)])


# (open, reversed, on 3, on 4 (touching), on 5+ triangles, degenerate,
# twinned faces), by construction.
KNOWN = {
    "cube_hole": (cube_hole, (3, 0, 0, 0, 0, 0, 0)),
    "cube_flipped": (cube_flipped, (0, 3, 0, 0, 0, 0, 0)),
    # The shared edge is on four triangles, and each direction of it is
    # walked twice.
    "cubes_sharing_an_edge": (cubes_sharing_an_edge, (0, 2, 0, 1, 0, 0, 0)),
    # The flipped copy walks the top triangle's three edges against the
    # original, so each is on three triangles and walked twice the other way.
    "cube_twinned": (cube_twinned, (0, 3, 3, 0, 0, 0, 2)),
    # (4, 4, 5) walks 4-5 both ways, as the cube's (4, 5, 6) and (0, 5, 4)
    # already do: four triangles on it, each direction walked twice; 4-4 is
    # an edge on one triangle.
    "cube_degenerate": (cube_degenerate, (1, 2, 0, 1, 0, 1, 0)),
    # Edge 0-1 on five triangles, all walking it 0 -> 1 (one directed edge
    # walked five times); the ten rim edges are open.
    "fan_of_five": (fan_of_five, (10, 1, 0, 0, 1, 0, 0)),
}


def _by_gid(fig, gid):
    found = [c for c in fig.axes[0].collections if c.get_gid() == gid]
    assert len(found) == 1, f"{len(found)} collections with gid {gid!r}"
    return found[0]


def _drawn(fig):
    """(rgba image (h, w, 4) of the axes only, counts of what was drawn)."""
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    canvas = FigureCanvasAgg(fig)
    canvas.draw()
    image = np.asarray(canvas.buffer_rgba())
    box_ = fig.axes[0].get_window_extent()
    h = image.shape[0]
    rows = slice(int(h - box_.y1) + 1, int(h - box_.y0) - 1)
    cols = slice(int(box_.x0) + 1, int(box_.x1) - 1)
    counts = {k: len(_by_gid(fig, k).get_segments()) for k in EDGE_KINDS}
    counts["degenerate_faces"] = len(_by_gid(fig, "degenerate_faces").get_offsets())
    counts["sliver_faces"] = len(_by_gid(fig, "sliver_faces").get_offsets())
    counts["twinned_faces"] = len(_by_gid(fig, "twinned_faces").get_paths())
    counts["self_intersections"] = len(_by_gid(fig, "self_intersections").get_paths())
    return image[rows, cols, :3], counts


def _pixels_of(image, colour):
    from matplotlib.colors import to_rgb

    want = np.round(np.array(to_rgb(colour)) * 255)
    return int((np.abs(image.astype(int) - want).max(axis=2) <= 2).sum())


@pytest.fixture(scope="module")
def drawn():
    """Each known mesh drawn once (drawing is the slow part)."""
    out = {}
    for name, (build, _) in KNOWN.items():
        pts, tri = build()
        fig = plot_defects(pts, tri, title=name, figsize=(6.0, 4.5))
        out[name] = (pts, tri, fig, *_drawn(fig))
    return out


# --------------------------------------------------------------------------
# plot_defects
# --------------------------------------------------------------------------


@pytest.mark.parametrize("name", KNOWN)
def test_the_marks_drawn_number_the_defects_built_in(drawn, name):
    _, _, _, _, counts = drawn[name]
    kinds = (*EDGE_KINDS, "degenerate_faces", "twinned_faces")
    assert tuple(counts[k] for k in kinds) == KNOWN[name][1]


@pytest.mark.parametrize("name", KNOWN)
def test_the_open_and_reversed_marks_are_what_edge_defects_counts(drawn, name):
    pts, tri, _, _, counts = drawn[name]
    assert (counts["open_edges"], counts["reversed_edges"]) == edge_defects(pts, tri)


@pytest.mark.parametrize("name", KNOWN)
def test_the_title_carries_the_counts(drawn, name):
    _, _, fig, _, counts = drawn[name]
    title = fig.axes[0].get_title()
    assert title.startswith(name + "\n")
    assert f"{counts['open_edges']} open" in title
    assert f"{counts['reversed_edges']} reversed" in title
    valence = "/".join(
        str(counts[k])
        for k in ("edges_on_3_faces", "touching_edges", "edges_on_5_or_more_faces")
    )
    assert f"edges on 3/4/5+ faces {valence}" in title
    assert f"{counts['degenerate_faces']} degenerate" in title
    assert f"{counts['twinned_faces']} twinned faces" in title


@pytest.mark.parametrize("name", KNOWN)
def test_the_image_is_not_blank(drawn, name):
    image = drawn[name][3]
    not_white = (image < 250).any(axis=2).mean()
    assert not_white > 0.05
    packed = image.astype(np.int32) @ np.array([1 << 16, 1 << 8, 1], np.int32)
    assert len(np.unique(packed)) > 20


@pytest.mark.parametrize("name", KNOWN)
@pytest.mark.parametrize("kind", DEFECT_COLOURS)
def test_a_defect_colour_shows_in_the_axes_exactly_where_that_defect_exists(
    drawn, name, kind
):
    _, _, fig, image, counts = drawn[name]
    present = _pixels_of(image, DEFECT_COLOURS[kind])
    if kind in EDGE_KINDS:  # an edge of a degenerate face may have no length
        segs = np.asarray(_by_gid(fig, kind)._segments3d).reshape(-1, 2, 3)
        visible = np.count_nonzero(np.ptp(segs, axis=1).max(axis=1) > 0)
    else:
        visible = counts[kind]
    if visible:
        assert present >= 5
    else:
        assert present == 0


@pytest.mark.parametrize("name", KNOWN)
def test_the_edges_drawn_by_valence_are_what_validate_counts(drawn, name):
    from geoml_math.validate import validate

    pts, tri, _, _, counts = drawn[name]
    valence = validate(pts, tri).edge_valence
    assert valence == {
        "3": counts["edges_on_3_faces"],
        "4": counts["touching_edges"],
        "5+": counts["edges_on_5_or_more_faces"],
    }


def test_crossing_triangles_are_marked_and_their_pairs_counted():
    from geoml_math.geometry._intersect import crossing_pairs

    # Two triangles crossing like the links of a chain, and one far away.
    pts = np.array(
        [[0, 0, 0], [2, 0, 0], [0, 2, 0], [0.5, 0.5, -1], [0.5, 0.5, 1], [3, 3, 0],
         [9, 9, 9], [10, 9, 9], [9, 10, 9]], float
    )  # fmt: skip
    tri = np.array([[0, 1, 2], [3, 4, 5], [6, 7, 8]])
    fig = plot_defects(pts, tri, figsize=(6.0, 4.5))
    image, counts = _drawn(fig)
    assert crossing_pairs(pts, tri).tolist() == [[0, 1]]
    assert counts["self_intersections"] == 2  # the two triangles marked
    assert "1 crossing pairs" in fig.axes[0].get_title()
    assert _pixels_of(image, DEFECT_COLOURS["self_intersections"]) >= 5
    off = plot_defects(pts, tri, intersections=False)
    assert len(_by_gid(off, "self_intersections").get_paths()) == 0


def test_slivers_are_marked_where_validate_finds_them():
    from geoml_math.validate import validate

    pts = np.array([[0, 0, 0], [10, 0, 0], [5, 8, 0], [5, -1e-9, 0], [20, 0, 0]])
    tri = np.array([[0, 1, 2], [0, 3, 1], [0, 1, 4]])
    fig = plot_defects(pts, tri, figsize=(6.0, 4.5))
    image, counts = _drawn(fig)
    assert counts["sliver_faces"] == validate(pts, tri).sliver_faces.size == 2
    assert "2 slivers" in fig.axes[0].get_title()
    assert _pixels_of(image, DEFECT_COLOURS["sliver_faces"]) >= 5
    looser = plot_defects(pts, tri, area_ratio=0, min_angle=0, min_edge=0)
    assert len(_by_gid(looser, "sliver_faces").get_offsets()) == 1  # collinear
    assert (
        len(
            _by_gid(plot_defects(pts, tri, slivers=False), "sliver_faces").get_offsets()
        )
        == 0
    )


def test_a_clean_cube_shows_no_defect_colour():
    pts, tri = box()
    image, counts = _drawn(plot_defects(pts, tri, figsize=(6.0, 4.5)))
    assert sum(counts.values()) == 0
    assert all(_pixels_of(image, c) == 0 for c in DEFECT_COLOURS.values())


def test_the_legend_gives_each_kind_with_its_count(drawn):
    fig = drawn["cube_twinned"][2]
    texts = [t.get_text() for t in fig.legends[0].get_texts()]
    assert texts[:9] == [
        "0 open edges",
        "3 reversed edges",
        "3 edges on 3 faces",
        "0 touching edges (on 4 faces)",
        "0 edges on 5 or more faces",
        "0 degenerate faces",
        "0 sliver faces",
        "2 twinned faces",
        # the twins lie on one another: they overlap, so they cross
        "1 pair of crossing triangles",
    ]
    assert texts[9] == "piece 0: 13 triangles"


def test_the_pieces_are_filled_apart():
    pts, tri = box()
    q, u = box((3.0, 0.0, 0.0), (4.0, 1.0, 1.0))
    both_p, both_t = np.vstack([pts, q]), np.vstack([tri, u + 8])
    fig = plot_defects(both_p, both_t, wireframe=False)
    surface = _by_gid(fig, "surface")
    colours = surface.get_facecolor()
    _, labels = components(both_p, both_t)
    # Shading scales a piece's colour, so compare hues (colour directions).
    hue = colours[:, :3] / np.linalg.norm(colours[:, :3], axis=1, keepdims=True)
    assert np.allclose(hue[labels == 0], hue[0])
    assert np.allclose(hue[labels == 1], hue[12])
    assert not np.allclose(hue[0], hue[12])
    texts = [t.get_text() for t in fig.legends[0].get_texts()]
    assert texts[9:] == ["piece 0: 12 triangles", "piece 1: 12 triangles"]
    assert fig.axes[0].get_title().endswith("2 pieces")


def test_coarser_precision_welds_more():
    pts, tri = box()
    # Triangle 3 uses a copy of vertex 6 that sits 0.004 away: a vertex of
    # its own at 6 places, the same one at 2.
    pts = np.vstack([pts, pts[6] + 0.004])
    tri[3] = [4, 8, 7]
    # 4-8 and 8-7, and the edges 4-6 and 6-7 it no longer shares.
    fine = _by_gid(plot_defects(pts, tri, precision=6), "open_edges")
    coarse = _by_gid(plot_defects(pts, tri, precision=2), "open_edges")
    assert (len(fine._segments3d), len(coarse._segments3d)) == (4, 0)


def test_mine_grid_coordinates_draw_from_a_round_origin_named_on_the_axes():
    pts, tri = box((588210.5, 6641871.25, 33.0), (588215.5, 6641877.25, 43.0))
    fig = plot_defects(pts, tri[1:])
    ax = fig.axes[0]
    # The largest span is 10 m, so the origin is rounded to tens of metres.
    # The offset shown once, under the axis name: ticks + offset = coordinate.
    assert ax.get_xlabel() == "x\n+ 588,210 m"
    assert ax.get_ylabel() == "y\n+ 6,641,870 m"
    assert ax.get_zlabel() == "z"
    lines = _by_gid(fig, "open_edges")
    drawn3d = np.concatenate(lines._segments3d)
    assert drawn3d[:, 0].min() >= 0.5 and drawn3d[:, 0].max() <= 5.5


def test_the_inputs_are_not_written_into():
    pts, tri = read_only(*cube_twinned())
    before = pts.copy(), tri.copy()
    plot_defects(pts, tri)
    assert np.array_equal(pts, before[0]) and np.array_equal(tri, before[1])


def test_an_empty_mesh_draws_with_zero_counts():
    fig = plot_defects(np.zeros((0, 3)), np.zeros((0, 3), dtype=int))
    assert fig.axes[0].get_title().startswith("0 open")
    assert _drawn(fig)[1] == dict.fromkeys(DEFECT_COLOURS, 0)


def test_it_draws_into_the_3d_axes_given():
    from matplotlib.figure import Figure

    fig = Figure()
    ax = fig.add_subplot(projection="3d")
    assert plot_defects(*cube_hole(), ax=ax) is fig
    assert len(_by_gid(fig, "open_edges")._segments3d) == 3


@pytest.mark.parametrize(
    "kwargs, error, match",
    [
        ({"precision": "6"}, TypeError, "precision must be an integer"),
        ({"precision": 2.5}, TypeError, "precision"),
        ({"title": 3}, TypeError, "title must be a string"),
        ({"linewidth": 0}, ValueError, "linewidth must be positive"),
    ],
)
def test_bad_options_are_refused_by_name(kwargs, error, match):
    with pytest.raises(error, match=match):
        plot_defects(*cube_hole(), **kwargs)


def test_a_triangle_index_out_of_range_is_refused():
    pts, tri = box()
    tri[0, 0] = 99
    with pytest.raises(ValueError, match="99"):
        plot_defects(pts, tri)


def test_a_2d_axes_is_refused():
    from matplotlib.figure import Figure

    with pytest.raises(ValueError, match="3-D"):
        plot_defects(*cube_hole(), ax=Figure().add_subplot())


@settings(max_examples=40, deadline=None)
@given(
    st.lists(
        st.tuples(*(st.integers(0, 5),) * 3), min_size=1, max_size=14
    )  # triangles over six corners of a unit cube: every defect shows up
)
def test_the_defects_located_always_number_what_the_geometry_counts(faces):
    from geoml_math.validate import defect_locations

    pts, _ = box()
    tri = np.array(faces, dtype=np.int64)
    found = defect_locations(pts, tri, 6)
    assert (found.open_edges.size, found.reversed_half_edges.size) == edge_defects(
        pts, tri
    )
    # Touching edges, degenerate and twinned faces counted the slow way.
    sides = Counter(
        frozenset((int(a), int(b))) for t in tri for a, b in zip(t, np.roll(t, -1))
    )
    valence = found.valence
    on_more = valence.on_3 + valence.on_4 + valence.on_5_or_more
    assert on_more == sum(c > 2 for e, c in sides.items() if len(e) == 2)
    degenerate = [len(set(t.tolist())) < 3 for t in tri]
    assert found.degenerate.sum() == sum(degenerate)
    sets = Counter(frozenset(t.tolist()) for t, d in zip(tri, degenerate) if not d)
    assert found.twinned.sum() == sum(c for c in sets.values() if c > 1)


# --------------------------------------------------------------------------
# save_figure
# --------------------------------------------------------------------------


def test_save_figure_writes_a_png_and_leaves_no_temporary(tmp_path):
    fig = plot_defects(*cube_hole(), figsize=(3.0, 2.0))
    out = save_figure(fig, tmp_path / "cube.png", dpi=50)
    assert out.read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    assert [p.name for p in tmp_path.iterdir()] == ["cube.png"]


def test_save_figure_refuses_to_overwrite_the_mesh_file(tmp_path):
    src = tmp_path / "cube.png"
    src.write_bytes(b"mesh")
    with pytest.raises(ValueError, match="refusing to overwrite"):
        save_figure(plot_defects(*cube_hole()), src, source=src)
    assert src.read_bytes() == b"mesh"


def test_save_figure_refuses_a_suffix_it_cannot_write(tmp_path):
    with pytest.raises(ValueError, match="picture format"):
        save_figure(plot_defects(*cube_hole()), tmp_path / "cube.dxf")


# --------------------------------------------------------------------------
# declustering
# --------------------------------------------------------------------------


@pytest.fixture(scope="module")
def clustered():
    """Drill holes crowded over a rich zone, sparse elsewhere (fixed seed)."""
    rng = np.random.default_rng(7)
    rich = rng.normal([30.0, 30.0], 4.0, (60, 2))
    sparse = rng.uniform(0.0, 100.0, (40, 2))
    xy = np.vstack([rich, sparse])
    grade = np.r_[rng.normal(3.0, 0.3, 60), rng.normal(1.0, 0.3, 40)]
    return xy, grade


def _line(fig, gid):
    found = [ln for ln in fig.axes[0].lines if ln.get_gid() == gid]
    assert len(found) == 1
    return found[0]


def test_the_curve_marks_the_cell_declustering_weights_chooses(clustered):
    xy, grade = clustered
    fig = plot_cell_size_curve(xy, grade, origins=3, n_sizes=12)
    w, cell = declustering_weights(xy, grade, origins=3, n_sizes=12)
    chosen = _line(fig, "chosen")
    assert chosen.get_xdata()[0] == cell
    assert chosen.get_ydata()[0] == pytest.approx(w @ grade / w.sum(), rel=1e-12)


def test_the_chosen_cell_departs_most_on_the_curve(clustered):
    xy, grade = clustered
    fig = plot_cell_size_curve(xy, grade)
    sizes, means = _line(fig, "curve").get_data()
    naive = _line(fig, "naive_mean").get_ydata()[0]
    assert len(sizes) == 24
    assert naive == pytest.approx(grade.mean())
    best = int(np.argmax(np.abs(means - naive)))
    assert _line(fig, "chosen").get_xdata()[0] == pytest.approx(sizes[best])
    assert means[best] < naive  # the crowd is rich: declustering lowers the mean
    assert fig.axes[0].get_xscale() == "log"


def test_each_point_of_the_curve_is_the_mean_at_that_given_cell(clustered):
    xy, grade = clustered
    sizes, means = _line(plot_cell_size_curve(xy, grade, n_sizes=5), "curve").get_data()
    for size, mean in zip(sizes, means):
        w, _ = declustering_weights(xy, cell=float(size))
        assert mean == pytest.approx(w @ grade / w.sum(), rel=1e-12)


def test_nan_values_take_no_part_in_the_curve(clustered):
    xy, grade = clustered
    holed = grade.copy()
    holed[::7] = np.nan
    fig = plot_cell_size_curve(xy, holed)
    _, cell = declustering_weights(xy, holed)
    assert _line(fig, "chosen").get_xdata()[0] == cell
    assert np.isfinite(_line(fig, "curve").get_ydata()).all()


@pytest.mark.parametrize(
    "xy, values, match",
    [
        ([[0.0, 0.0], [0.0, 0.0]], [1.0, 2.0], "one place"),
        ([[0.0, 0.0], [1.0, 0.0]], [1.0, np.nan], "two finite values"),
        ([[0.0, 0.0], [1.0, 0.0]], [1.0], "values must be a"),
    ],
)
def test_no_curve_without_two_finite_samples_apart(xy, values, match):
    with pytest.raises(ValueError, match=match):
        plot_cell_size_curve(xy, values)


def test_the_weight_map_colours_each_sample_by_its_weight(clustered):
    xy, grade = clustered
    fig = plot_declustering(xy, grade)
    w, cell = declustering_weights(xy, grade)
    samples = _by_gid(fig, "samples")
    assert np.array_equal(samples.get_array(), w)
    assert np.array_equal(samples.get_offsets(), xy)
    assert f"cell {cell:.4g}" in fig.axes[0].get_title()
    assert f"declustered {w @ grade / w.sum():.4g}" in fig.axes[0].get_title()


def test_the_lattice_drawn_is_the_cell_from_the_minimum_corner():
    xy = np.array([[1.0, 2.0], [1.5, 2.5], [4.0, 2.2], [3.2, 6.0]])
    fig = plot_declustering(xy, cell=1.0, origins=1)
    segs = _by_gid(fig, "lattice").get_segments()
    xs = sorted({s[0, 0] for s in segs if s[0, 0] == s[1, 0]})
    ys = sorted({s[0, 1] for s in segs if s[0, 1] == s[1, 1]})
    assert xs == [1.0, 2.0, 3.0, 4.0, 5.0]
    assert ys == [2.0, 3.0, 4.0, 5.0, 6.0, 7.0]


def test_weights_given_without_a_cell_draw_no_lattice(clustered):
    xy, grade = clustered
    w = np.ones(len(xy))
    fig = plot_declustering(xy, grade, weights=w)
    assert not [c for c in fig.axes[0].collections if c.get_gid() == "lattice"]
    assert np.array_equal(_by_gid(fig, "samples").get_array(), w)


def test_3d_samples_are_mapped_in_plan_view_and_the_title_says_so(clustered):
    xy, grade = clustered
    xyz = np.column_stack([xy, np.linspace(-50, 0, len(xy))])
    fig = plot_declustering(xyz, grade)
    w, _ = declustering_weights(xyz, grade)
    assert np.array_equal(_by_gid(fig, "samples").get_offsets(), xy)
    assert np.array_equal(_by_gid(fig, "samples").get_array(), w)
    assert "plan view (x, y)" in fig.axes[0].get_title()


def test_the_weight_map_at_mine_grid_coordinates_is_drawn_from_a_round_origin(
    clustered,
):
    xy, grade = clustered
    far = xy + [588000.0, 6641000.0]
    fig = plot_declustering(far, grade)
    assert fig.axes[0].get_xlabel() == "x (east)\n+ 588,000 m"
    assert np.allclose(_by_gid(fig, "samples").get_offsets(), xy, atol=1e-8)
    assert np.array_equal(
        _by_gid(fig, "samples").get_array(), declustering_weights(xy, grade)[0]
    )


def test_the_weight_map_needs_something_to_weigh_by():
    with pytest.raises(ValueError, match="needs weights, a cell, or values"):
        plot_declustering([[0.0, 0.0], [1.0, 1.0]])


def test_weights_of_the_wrong_length_are_refused():
    with pytest.raises(ValueError, match=r"weights must be a \(2,\) array"):
        plot_declustering([[0.0, 0.0], [1.0, 1.0]], weights=[1.0])


# --------------------------------------------------------------------------
# hulls
# --------------------------------------------------------------------------


def test_a_2d_hull_draws_its_boundary_segments_over_its_points():
    u = [(x, y) for x in range(5) for y in range(5) if not (1 < x < 3 and y > 1)]
    hull = concave_hull(u, 1.0)
    fig = plot_hull(hull)
    boundary = _by_gid(fig, "boundary").get_segments()
    assert len(boundary) == len(hull.boundary)
    assert np.array_equal(np.asarray(boundary), hull.points[hull.boundary])
    assert len(_by_gid(fig, "simplices").get_paths()) == len(hull.simplices)
    assert len(_by_gid(fig, "points").get_offsets()) == len(u)


def test_a_3d_hull_draws_its_boundary_triangles():
    rng = np.random.default_rng(1)
    pts = rng.random((60, 3))
    hull = concave_hull(pts, 10.0)
    fig = plot_hull(hull)
    from matplotlib.backends.backend_agg import FigureCanvasAgg

    FigureCanvasAgg(fig).draw()  # 3-D polygons become paths when drawn
    assert fig.axes[0].name == "3d"
    assert len(_by_gid(fig, "boundary").get_paths()) == len(hull.boundary)
    assert f"{len(hull.boundary)} boundary triangles" in fig.axes[0].get_title()


def test_plot_hull_wants_a_hull():
    with pytest.raises(TypeError, match="ConcaveHull"):
        plot_hull([[0.0, 0.0], [1.0, 0.0], [0.0, 1.0]])


# --------------------------------------------------------------------------
# the module
# --------------------------------------------------------------------------


def test_importing_the_module_does_not_import_matplotlib():
    import subprocess
    import sys

    code = (
        "import sys, geoml_math.plot; "
        "print(any(m.split('.')[0] in ('matplotlib', 'mpl_toolkits') "
        "for m in sys.modules))"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True
    )
    assert out.stdout.strip() == "False"


def test_the_declustering_pictures_do_not_write_into_their_inputs(clustered):
    xy, grade = read_only(*(a.copy() for a in clustered))
    before = xy.copy(), grade.copy()
    plot_declustering(xy, grade)
    plot_cell_size_curve(xy, grade)
    assert np.array_equal(xy, before[0]) and np.array_equal(grade, before[1])


def test_no_pyplot_figure_is_left_behind(clustered):
    import matplotlib.pyplot as plt

    open_before = plt.get_fignums()
    plot_defects(*cube_hole())
    plot_declustering(*clustered)
    assert plt.get_fignums() == open_before


# --------------------------------------------------------------------------
# the docs extension that runs the tutorials
# --------------------------------------------------------------------------

DOCS = __import__("pathlib").Path(__file__).resolve().parents[1] / "docs"

_TINY = """\
Tiny
====

.. tutorial-run::

   import numpy as np
   from matplotlib.figure import Figure
   total = int(np.arange(5).sum())
   print("total is", total)
   fig = Figure()
   fig.add_subplot().plot([0, 1], [0, 1])
   show(fig, alt="a line")

The total is :tutorial-value:`total * 2` halves.

.. tutorial-run::
   :hide-code:

   print(open("fixtures/README.md").readline().strip())
"""


def _sphinx(tmp_path, text):
    """Build a one-page project with the extension; (status, html, warnings)."""
    import io

    from sphinx.application import Sphinx

    src = tmp_path / "src"
    src.mkdir()
    (src / "conf.py").write_text(
        f"import sys\nsys.path.insert(0, {str(DOCS / '_ext')!r})\n"
        f"extensions = ['tutorial_run']\n"
        f"tutorial_run_root = {str(DOCS.parent)!r}\n"
    )
    (src / "index.rst").write_text(text)
    warnings = io.StringIO()
    app = Sphinx(
        str(src), str(src), str(tmp_path / "out"), str(tmp_path / "doctrees"),
        "html", status=None, warning=warnings, freshenv=True,
    )  # fmt: skip
    app.build()
    html = (tmp_path / "out" / "index.html").read_text()
    return app.statuscode, html, warnings.getvalue()


def test_tutorial_code_runs_and_its_output_numbers_and_pictures_are_put_in(tmp_path):
    status, html, warnings = _sphinx(tmp_path, _TINY)
    assert status == 0 and not warnings, warnings
    assert "total is 10" in html
    assert "The total is 20 halves." in html
    assert "# Test fixtures" in html  # run where fixtures/ is reachable
    assert 'alt="a line"' in html
    assert list((tmp_path / "out" / "_images").glob("*.png"))


def test_tutorial_code_that_fails_is_a_build_error(tmp_path):
    _, _, warnings = _sphinx(tmp_path, _TINY.replace("np.arange(5)", "np.nope(5)"))
    assert "tutorial code failed" in warnings and "np.nope" in warnings
    assert "tutorial value 'total * 2' failed" in warnings


def test_a_stopped_crossing_search_is_drawn_as_a_lower_bound(monkeypatch):
    """Issue 16: the picture's crossing search had no budget (``check
    --plot`` of the 20**3 INSERT fan took ~49 s); past check's budget it
    stops, and the title and legend say "at least"."""
    import matplotlib.pyplot as plt

    import geoml_math.validate as validate_module

    monkeypatch.setattr(validate_module, "MAX_CROSSING_PAIRS", 5)
    pts = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], dtype=float)
    fig = plot_defects(pts, np.tile([0, 1, 2], (10, 1)))  # 45 pairs of twins
    try:
        title = fig.axes[0].get_title()
        found = re.search(r"at least ([\d,]+) crossing pairs", title)
        assert found and 5 < int(found[1].replace(",", "")) <= 45
        labels = [t.get_text() for t in fig.legends[0].get_texts()]
        assert f"at least {found[1]} pairs of crossing triangles" in labels
    finally:
        plt.close(fig)
    monkeypatch.setattr(validate_module, "MAX_CROSSING_PAIRS", 100)
    fig = plot_defects(pts, np.tile([0, 1, 2], (10, 1)))
    try:
        assert "at least" not in fig.axes[0].get_title()
        assert " 45 crossing pairs" in fig.axes[0].get_title()
    finally:
        plt.close(fig)
