"""Edge measures: edge_defects, open_edges, reversed_edges, components, and
the private edge_table the repairs build on."""

from __future__ import annotations

from collections import Counter

import numpy as np
import pytest
from _meshes import box, grid_sheet, icosphere, read_only, soup
from hypothesis import given
from hypothesis import strategies as st

from geoml_math.geometry import components, edge_defects, open_edges, reversed_edges
from geoml_math.geometry._edges import (
    count_edge_defects,
    edge_table,
    edge_valence_counts,
)

MINE = np.array([6e6, 6e6, 1e3])


def _flip_first(t):
    t = t.copy()
    t[0] = t[0, ::-1]
    return t


def _two_boxes(gap=1.0):
    p1, t1 = box()
    p2, t2 = box((1 + gap, 0, 0), (2 + gap, 1, 1))
    return np.vstack([p1, p2]), np.vstack([t1, t2 + len(p1)])


def _pyvista_cylinder():
    pv = pytest.importorskip("pyvista")
    c = pv.Cylinder(resolution=24).triangulate()
    return np.asarray(c.points, float), c.faces.reshape(-1, 4)[:, 1:].astype(np.int64)


# ---------------------------------------------------------------- counts


def test_a_closed_consistent_box_has_no_defects():
    assert edge_defects(*box()) == (0, 0)


def test_removing_a_face_opens_its_three_edges():
    p, t = box()
    assert edge_defects(p, t[1:]) == (3, 0)


def test_flipping_a_face_reverses_its_three_edges():
    p, t = box()
    assert edge_defects(p, _flip_first(t)) == (0, 3)


def test_a_sheet_is_open_along_its_outline():
    # 5 x 4 vertices: 2 * (4 + 3) outline edges.
    assert edge_defects(*grid_sheet()) == (14, 0)


def test_an_unwelded_box_counts_as_closed():
    assert edge_defects(*soup(*box())) == (0, 0)


def test_a_pyvista_cylinder_counts_as_closed():
    p, t = _pyvista_cylinder()
    assert edge_defects(p, t) == (0, 0)


def test_a_pyvista_cylinder_torn_into_a_soup_counts_as_closed():
    p, t = _pyvista_cylinder()
    assert edge_defects(*soup(p, t)) == (0, 0)


def test_unwelded_without_welding_would_be_all_open():
    """The weld is what closes it: raw indices see every edge once."""
    p, t = soup(*box())
    assert count_edge_defects(t, len(p)) == (36, 0)


def test_an_edge_shared_by_three_triangles_is_not_open_but_is_reversed_once():
    p = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, -1, 0], [0, 0, 1]], float)
    # Edge (0, 1) walked 0->1 by two triangles and 1->0 by one.
    t = np.array([[0, 1, 2], [0, 1, 4], [1, 0, 3]])
    n_open, n_rev = edge_defects(p, t)
    assert n_rev == 1
    assert n_open == 6  # the other edges of the three triangles


def test_open_and_reversed_edges_are_the_two_halves_of_edge_defects():
    p, t = box()
    t = _flip_first(t[1:])
    assert (open_edges(p, t), reversed_edges(p, t)) == edge_defects(p, t)


def test_precision_decides_what_is_one_vertex():
    p, t = soup(*box())
    p = p + np.random.default_rng(0).uniform(-1e-4, 1e-4, p.shape)
    assert open_edges(p, t, precision=3) == 0
    assert open_edges(p, t, precision=6) == 36


def test_an_empty_mesh_has_no_defects():
    assert edge_defects(np.zeros((0, 3)), np.zeros((0, 3), int)) == (0, 0)
    assert edge_defects(np.eye(3), np.zeros((0, 3), int)) == (0, 0)


@pytest.mark.parametrize(
    "mesh",
    ["sphere", "open", "flipped", "cylinder", "soup", "two"],
)
def test_counts_agree_with_trimesh(mesh):
    trimesh = pytest.importorskip("trimesh")
    p, t = {
        "sphere": lambda: icosphere(2, centre=MINE),
        "open": lambda: (icosphere(2)[0], icosphere(2)[1][5:]),
        "flipped": lambda: (icosphere(2)[0], _flip_first(icosphere(2)[1])),
        "cylinder": _pyvista_cylinder,
        "soup": lambda: soup(*icosphere(1)),
        "two": _two_boxes,
    }[mesh]()
    m = trimesh.Trimesh(p, t, process=False)
    m.merge_vertices()
    n_open, n_rev = edge_defects(p, t)
    # is_watertight: every edge on exactly two faces, whatever their winding.
    assert (n_open == 0) == m.is_watertight
    assert (n_rev == 0) == m.is_winding_consistent
    # trimesh's boundary edges: edges used once
    assert n_open == int((np.bincount(m.edges_unique_inverse) == 1).sum())


def test_counts_agree_with_libigl_boundary_edges():
    igl = pytest.importorskip("igl")
    p, t = icosphere(2)
    t = t[7:]
    assert open_edges(p, t) == len(igl.boundary_facets(t)[0])


# ---------------------------------------------------------------- components


def test_two_boxes_apart_are_two_pieces():
    count, labels = components(*_two_boxes())
    assert count == 2
    np.testing.assert_array_equal(labels, [0] * 12 + [1] * 12)


def test_pieces_are_numbered_by_their_first_triangle():
    p, t = _two_boxes()
    order = np.array([12, 0, 13, 1] + list(range(2, 12)) + list(range(14, 24)))
    count, labels = components(p, t[order])
    assert count == 2
    assert labels[:4].tolist() == [0, 1, 0, 1]


def test_boxes_touching_at_a_corner_are_one_piece():
    p1, t1 = box()
    p2, t2 = box((1, 1, 1), (2, 2, 2))
    p, t = np.vstack([p1, p2]), np.vstack([t1, t2 + 8])
    assert components(p, t)[0] == 1


def test_trimesh_and_libigl_count_corner_touching_boxes_as_two():
    """Theirs connect through edges; ours through vertices, as specified."""
    trimesh = pytest.importorskip("trimesh")
    igl = pytest.importorskip("igl")
    p1, t1 = box()
    p2, t2 = box((1, 1, 1), (2, 2, 2))
    p, t = np.vstack([p1, p2]), np.vstack([t1, t2 + 8])
    m = trimesh.Trimesh(p, t)  # merges the shared corner
    assert len(m.split(only_watertight=False)) == 2
    assert igl.facet_components(np.asarray(m.faces, dtype=np.int64))[0] == 2
    assert components(p, t)[0] == 1


def test_an_unwelded_box_is_one_piece():
    count, labels = components(*soup(*box()))
    assert count == 1 and (labels == 0).all()


def test_an_unused_vertex_is_not_a_piece():
    p, t = box()
    p = np.vstack([p, [[9.0, 9, 9], [7.0, 7, 7]]])
    assert components(p, t)[0] == 1


def test_components_agree_with_libigl_vertex_components():
    igl = pytest.importorskip("igl")
    p, t = _two_boxes()
    p3, t3 = box((5, 5, 5), (6, 6, 6))
    p, t = np.vstack([p, p3]), np.vstack([t, t3 + len(p)])
    count, labels = components(p, t)
    theirs = igl.vertex_components(t)[t[:, 0]]
    assert count == len(np.unique(theirs)) == 3
    # Same partition: a one-to-one map between the two labelings.
    assert len(set(zip(labels.tolist(), theirs.tolist()))) == 3


def test_components_of_an_empty_mesh():
    count, labels = components(np.eye(3), np.zeros((0, 3), int))
    assert count == 0 and labels.shape == (0,) and labels.dtype == np.int64


# ---------------------------------------------------------------- edge_table


@given(st.integers(1, 8), st.integers(0, 12), st.integers(0, 2**32 - 1))
def test_edge_table_matches_a_plain_count(n, m, seed):
    tri = np.random.default_rng(seed).integers(0, n, (m, 3))
    table = edge_table(tri, n)
    half = [
        (a, b)
        for r in tri.tolist()
        for a, b in ((r[0], r[1]), (r[1], r[2]), (r[2], r[0]))
    ]
    und = Counter(tuple(sorted(h)) for h in half)
    directed = Counter(half)
    keys = sorted(und)
    assert table.vertices.tolist() == [list(k) for k in keys]
    assert table.edge_count.tolist() == [und[k] for k in keys]
    assert [keys[e] for e in table.edge] == [tuple(sorted(h)) for h in half]
    assert table.directed_count.tolist() == [directed[h] for h in half]
    assert table.forward.tolist() == [a <= b for a, b in half]
    assert count_edge_defects(tri, n) == (
        sum(1 for k in keys if und[k] == 1),
        sum(1 for h in directed if directed[h] > 1),
    )


# ---------------------------------------------------------------- invariants


def _rotation(seed):
    q, r = np.linalg.qr(np.random.default_rng(seed).standard_normal((3, 3)))
    return q * np.sign(np.diag(r))


@given(st.integers(0, 2**32 - 1), st.booleans(), st.integers(0, 3))
def test_counts_survive_permutation_relabelling_motion_and_offset(seed, offset, cut):
    rng = np.random.default_rng(seed)
    p, t = _two_boxes()
    t = t[cut:]  # open some edges
    if seed % 2:
        t = _flip_first(t)
    expected = edge_defects(p, t), components(p, t)[0]
    perm = rng.permutation(len(p))
    p2 = p[perm] @ _rotation(seed).T + (MINE if offset else 0)
    t2 = np.argsort(perm)[t][rng.permutation(len(t))]
    t2 = np.roll(t2, rng.integers(3), axis=1)
    assert (edge_defects(p2, t2), components(p2, t2)[0]) == expected


@given(st.integers(0, 2**32 - 1))
def test_component_labels_follow_the_triangles_when_permuted(seed):
    rng = np.random.default_rng(seed)
    p, t = _two_boxes()
    perm = rng.permutation(len(t))
    _, labels = components(p, t)
    _, permuted = components(p, t[perm])
    # Same partition, renumbered by first triangle.
    pairs = set(zip(labels[perm].tolist(), permuted.tolist()))
    assert len(pairs) == 2
    assert permuted[0] == 0


# ---------------------------------------------------------------- inputs


@pytest.mark.parametrize(
    "func",
    [edge_defects, open_edges, reversed_edges, components],
    ids=lambda f: f.__name__,
)
@pytest.mark.parametrize(
    ("points", "triangles", "exc", "match"),
    [
        (np.zeros((3, 4)), [[0, 1, 2]], ValueError, "points"),
        ([[0, 0, np.inf], [1, 0, 0], [0, 1, 0]], [[0, 1, 2]], ValueError, "finite"),
        (np.eye(3), [[0, 1, 3]], ValueError, "index vertex 3"),
        (np.eye(3), [[0, -1, 1]], ValueError, "negative"),
        (np.eye(3), [[0.5, 1, 2]], TypeError, "integer"),
        (np.eye(3), [0, 1, 2], ValueError, "triangles"),
    ],
)
def test_bad_meshes_are_refused_naming_the_argument(
    func, points, triangles, exc, match
):
    with pytest.raises(exc, match=match):
        func(points, triangles)


@pytest.mark.parametrize(
    "func",
    [edge_defects, open_edges, reversed_edges, components],
    ids=lambda f: f.__name__,
)
def test_read_only_inputs_are_left_alone(func):
    p, t = read_only(*soup(*box()))
    before = p.copy(), t.copy()
    func(p, t)
    np.testing.assert_array_equal(p, before[0])
    np.testing.assert_array_equal(t, before[1])


# ---------------------------------------------------------------- valence


def _valence_by_hand(points, triangles):
    """{edge (welded, as sorted rows of weld's output): faces on it}."""
    from geoml_math.geometry import weld

    wp, wt = weld(points, triangles)
    pairs = np.sort(
        np.column_stack([wt.reshape(-1), np.roll(wt, -1, 1).reshape(-1)]), 1
    )
    pairs = pairs[pairs[:, 0] != pairs[:, 1]]
    c = Counter(map(tuple, wp[pairs].reshape(-1, 6).tolist()))
    return c


@pytest.mark.parametrize("offset", [np.zeros(3), MINE])
def test_edges_on_three_four_and_five_triangles_are_counted_where_they_are(offset):
    a, ta = box()
    b, tb = box((1, 1, 0), (2, 2, 1))  # touching a along x = y = 1
    p = np.vstack([a, b, [[0.5, -1, 0], [0.5, -1, 1], [0.5, 0, -1]]]) + offset
    fins = [[0, 1, 16], [1, 0, 17], [0, 1, 18]]  # three fins on (0, 1): 5
    t = np.vstack([ta, tb + 8, fins, [[3, 2, 16]]])  # one on (2, 3): 3
    v = edge_valence_counts(p, t)
    assert (v.on_3, v.on_4, v.on_5_or_more) == (1, 1, 1)
    assert v.edges_3.tolist() == [[2, 3]]
    assert v.edges_4.tolist() == [[2, 6]]
    assert v.edges_5_or_more.tolist() == [[0, 1]]
    assert v.valence_5_or_more.tolist() == [5]


def test_a_closed_body_and_a_sheet_have_no_non_manifold_edge():
    for p, t in (icosphere(2), grid_sheet()):
        v = edge_valence_counts(p, t)
        assert (v.on_3, v.on_4, v.on_5_or_more) == (0, 0, 0)
        assert v.edges_3.shape == v.edges_4.shape == (0, 2)


def test_valence_welds_first_and_can_read_the_indices_as_given():
    p, t = _two_boxes(gap=0.0)
    sp, st_ = soup(p, t)
    assert edge_valence_counts(sp, st_).on_4 == 4  # the square's rim
    assert edge_valence_counts(sp, st_, precision=None).on_4 == 0


@pytest.mark.parametrize("offset", [np.zeros(3), MINE])
@pytest.mark.parametrize(
    "name", ["shafts_small.dxf", "not_convex.obj", "sheet_two_layers.dxf", "3dface.dxf"]
)
def test_real_fixtures_match_a_count_by_hand(name, offset):
    from pathlib import Path

    from geoml_math.adapters import read_dxf, read_mesh

    root = Path(__file__).resolve().parents[1] / "fixtures"
    path = next(root.rglob(name))
    if path.suffix == ".dxf":
        mesh = read_dxf(path)
        p, t = mesh.points, mesh.triangles
    else:
        p, t = read_mesh(path)
    p = p + offset
    by_hand = Counter(_valence_by_hand(p, t).values())
    v = edge_valence_counts(p, t)
    assert v.on_3 == by_hand[3] and v.on_4 == by_hand[4]
    assert v.on_5_or_more == sum(c for k, c in by_hand.items() if k >= 5)
    assert sorted(v.valence_5_or_more.tolist()) == sorted(
        k for k, c in by_hand.items() if k >= 5 for _ in range(c)
    )


@given(
    st.integers(1, 40),
    st.lists(st.lists(st.integers(0, 39), min_size=3, max_size=3), min_size=1,
             max_size=300),
)  # fmt: skip
def test_few_triangles_join_into_the_same_pieces_as_scipys_graph(n, rows):
    import geoml_math._triangles as tri_mod

    tri = np.asarray(rows, dtype=np.int64) % n
    few = tri_mod.pieces(tri, n)
    saved = tri_mod._FEW_TRIANGLES
    tri_mod._FEW_TRIANGLES = 0  # SciPy's connected_components
    try:
        graph = tri_mod.pieces(tri, n)
    finally:
        tri_mod._FEW_TRIANGLES = saved
    assert few[0] == graph[0]
    np.testing.assert_array_equal(few[1], graph[1])


def test_a_long_chain_of_few_triangles_is_one_piece():
    tri = (np.arange(250)[:, None] + np.array([0, 1, 2]))[::-1]
    count, labels = components(np.random.default_rng(0).random((252, 3)), tri, None)
    assert count == 1 and not labels.any()


# --- a whole mesh as one argument (issue 19) ---------------------------------


@pytest.mark.parametrize(
    "fn", [edge_defects, open_edges, reversed_edges, components, edge_valence_counts]
)
def test_a_trimesh_or_a_pair_gives_the_arrays_answer(fn):
    import trimesh

    points, triangles = soup(*box())  # welded by each, whatever the form
    want = fn(points, triangles)
    tm = trimesh.Trimesh(points, triangles, process=False)
    for mesh in (tm, (points, triangles)):
        got = fn(mesh)
        assert repr(got) == repr(want)


def test_plain_points_without_triangles_is_a_type_error_naming_them():
    with pytest.raises(TypeError, match="triangles is missing"):
        edge_defects(box()[0])
