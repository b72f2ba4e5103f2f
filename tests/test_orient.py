"""orient_consistently and orientation (geometry/_orient.py).

Reversed edges and volumes are judged by the library's public measures and
by independent peers: trimesh.repair.fix_winding and igl.bfs_orient on every
fixture, at the origin and at mine-grid coordinates.
"""

from __future__ import annotations

from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from geoml_math.geometry import (
    drop_degenerate_faces,
    edge_defects,
    reversed_edges,
    signed_volume,
    weld,
)
from geoml_math.geometry._orient import orient_consistently, orientation
from tests._meshes import box, grid_sheet, icosphere, load_fixture, read_only, soup

MINE = np.array([5.5e5, 6.0e6, 1.2e3])
FIXTURES = Path(__file__).resolve().parents[1] / "fixtures"
FILES = sorted(
    f
    for d in ("real", "constructed")
    for f in (FIXTURES / d).iterdir()
    if f.suffix.lower() in {".dxf", ".stl", ".obj", ".ply", ".off"}
)


def same_winding(a, b):
    """(m,) bool: row of b is a cyclic rotation of the row of a."""
    same = np.zeros(len(a), dtype=bool)
    for r in range(3):
        same |= (np.roll(a, r, axis=1) == b).all(axis=1)
    return same


def mobius(n=12):
    """An open Moebius strip of 2n triangles: no consistent winding exists."""
    s = np.linspace(0, 2 * np.pi, n, endpoint=False)
    pts = []
    for w in (-0.3, 0.3):
        pts.append(
            np.column_stack(
                [
                    (1 + w * np.cos(s / 2)) * np.cos(s),
                    (1 + w * np.cos(s / 2)) * np.sin(s),
                    w * np.sin(s / 2),
                ]
            )
        )
    p = np.vstack(pts)  # inner row 0..n-1, outer row n..2n-1
    tri = []
    for i in range(n):
        j = (i + 1) % n
        a, b = i, n + i
        if j == 0:  # the half twist: the rows swap across the seam
            c, d = n + j, j
        else:
            c, d = j, n + j
        tri += [[a, b, d], [a, d, c]]
    return p, np.array(tri, dtype=np.int64)


# --------------------------------------------------------------------------
# Constructed meshes with the defect at a known place
# --------------------------------------------------------------------------
@pytest.mark.parametrize("offset", [np.zeros(3), MINE])
@pytest.mark.parametrize("face", [0, 4, 11])
def test_a_cube_with_one_flipped_triangle_gets_that_one_back(offset, face):
    p, t = box()
    p = p + offset
    bad = t.copy()
    bad[face] = bad[face, ::-1]
    assert reversed_edges(p, bad) == 3
    out, flipped = orient_consistently(p, bad)
    assert np.flatnonzero(flipped).tolist() == [face]
    assert reversed_edges(p, out) == 0
    assert signed_volume(p, out) == pytest.approx(1.0, rel=1e-9)
    assert same_winding(t, out).all()


def test_an_inward_cube_is_turned_outward_unless_asked_not_to():
    p, t = box()
    out, flipped = orient_consistently(p, t[:, ::-1])
    assert flipped.all() and signed_volume(p, out) == pytest.approx(1.0)
    out, flipped = orient_consistently(p, t[:, ::-1], outward=False)
    assert not flipped.any() and signed_volume(p, out) == pytest.approx(-1.0)


def test_a_flipped_triangle_is_written_with_its_first_corner_kept():
    p, t = box()
    bad = t.copy()
    bad[3] = bad[3, [0, 2, 1]]
    out, _ = orient_consistently(p, bad)
    np.testing.assert_array_equal(out[3], t[3])


def test_an_open_sheet_keeps_the_winding_most_of_its_triangles_have():
    p, t = grid_sheet(6, 5)
    bad = t.copy()
    bad[:7] = bad[:7, ::-1]  # 7 of 40 flipped
    out, flipped = orient_consistently(p, bad)
    assert np.flatnonzero(flipped).tolist() == list(range(7))
    assert reversed_edges(p, out) == 0


def test_a_sheet_half_flipped_keeps_the_first_triangles_winding():
    p, t = grid_sheet(5, 2)  # 8 triangles
    bad = t.copy()
    bad[4:] = bad[4:, ::-1]
    out, flipped = orient_consistently(p, bad)
    assert flipped.sum() == 4 and not flipped[0]
    assert reversed_edges(p, out) == 0


def test_a_moebius_strip_is_reported_inconsistent_and_not_turned():
    p, t = mobius()
    o = orientation(p, t)
    assert o.consistent.tolist() == [False] and o.closed.tolist() == [False]
    assert np.isnan(o.volume).all()
    assert reversed_edges(p, o.triangles) >= 1
    assert o.flipped.sum() <= len(t) // 2


def test_two_cubes_on_one_edge_are_two_closed_pieces_each_turned_outward():
    a, ta = box()
    b, tb = box((1, 1, 0), (2, 2, 1))
    p = np.vstack([a, b])
    t = np.vstack([ta, tb[:, ::-1] + 8])
    t[2] = t[2, ::-1]
    o = orientation(p, t)
    assert o.closed.tolist() == [True, True]
    assert o.volume.tolist() == pytest.approx([1.0, 1.0])
    assert np.flatnonzero(o.flipped[:12]).tolist() == [2] and o.flipped[12:].all()
    for k in range(2):
        assert signed_volume(p, o.triangles[o.piece == k]) == pytest.approx(1.0)


def test_a_closed_piece_is_turned_on_its_own_centre_at_mine_grid_coordinates():
    # A cube 1 km off among unused vertices far away: its volume is its own.
    p, t = box()
    p = np.vstack([p + MINE, [[0.0, 0.0, 0.0]] * 3])
    o = orientation(p, t[:, ::-1])
    assert o.volume.tolist() == [1.0]


def test_degenerate_triangles_are_in_no_piece_and_never_flipped():
    p, t = box()
    t = np.vstack([t[:, ::-1], [[0, 0, 1], [2, 3, 2]]])
    o = orientation(p, t)
    assert o.piece[-2:].tolist() == [-1, -1]
    assert not o.flipped[-2:].any() and o.flipped[:12].all()
    np.testing.assert_array_equal(o.triangles[-2:], t[-2:])


def test_a_soup_of_corners_is_welded_before_edges_are_shared():
    p, t = box()
    bad = t.copy()
    bad[5] = bad[5, ::-1]
    sp, stri = soup(p, bad)
    out, flipped = orient_consistently(sp, stri)
    assert np.flatnonzero(flipped).tolist() == [5]
    assert reversed_edges(sp, out) == 0


def test_inputs_are_never_written_into():
    p, t = box()
    t = t[:, ::-1].copy()
    rp, rt = read_only(p, t)
    out, flipped = orient_consistently(rp, rt)
    assert flipped.all() and out is not rt
    np.testing.assert_array_equal(rt, t)
    out2, _ = orient_consistently(p, t)
    assert out2 is not t
    np.testing.assert_array_equal(t, rt)


def test_no_triangles_is_no_triangles():
    p, _ = box()
    out, flipped = orient_consistently(p, np.zeros((0, 3), dtype=np.int64))
    assert out.shape == (0, 3) and flipped.shape == (0,)
    o = orientation(p, np.zeros((0, 3), dtype=np.int64))
    assert o.closed.shape == (0,)


@pytest.mark.parametrize(
    ("points", "triangles", "error", "match"),
    [
        (box()[0][:, :2], box()[1], ValueError, r"points must be a \(n, 3\)"),
        (box()[0], box()[1] + 1, ValueError, "index vertex 8"),
        (box()[0], box()[1].astype(float), TypeError, "integer vertex indices"),
    ],
)
def test_bad_input_is_refused_naming_the_argument(points, triangles, error, match):
    with pytest.raises(error, match=match):
        orient_consistently(points, triangles)


def test_a_precision_that_is_not_an_integer_is_a_type_error():
    with pytest.raises(TypeError, match="precision must be an integer"):
        orient_consistently(*box(), precision=6.5)


_ICO = icosphere(1)


@settings(max_examples=15, deadline=None)
@given(st.randoms(use_true_random=False), st.booleans())
def test_the_answer_does_not_depend_on_the_order_of_the_triangles(rnd, offset):
    p, t = _ICO
    if offset:
        p = p + MINE
    flip = np.array([rnd.random() < 0.3 for _ in range(len(t))])
    bad = t.copy()
    bad[flip] = bad[flip, ::-1]
    perm = np.array(rnd.sample(range(len(t)), len(t)))
    out, flipped = orient_consistently(p, bad[perm])
    np.testing.assert_array_equal(flipped, flip[perm])
    assert same_winding(t[perm], out).all()


# --------------------------------------------------------------------------
# Every fixture, beside trimesh and libigl
# --------------------------------------------------------------------------
def peers(points, triangles):
    """(reversed edges, flips) after trimesh's fix_winding and igl's
    bfs_orient, both given the welded mesh."""
    trimesh = pytest.importorskip("trimesh")
    igl = pytest.importorskip("igl")
    wp, wt = weld(points, triangles)
    mesh = trimesh.Trimesh(wp, wt, process=False)
    trimesh.repair.fix_winding(mesh)
    out = []
    for t in (np.asarray(mesh.faces), igl.bfs_orient(wt)[0]):
        out.append((edge_defects(wp, t)[1], int((~same_winding(wt, t)).sum())))
    return out


@pytest.mark.parametrize("offset", [np.zeros(3), MINE], ids=["origin", "mine"])
@pytest.mark.parametrize("path", FILES, ids=[f.name for f in FILES])
def test_no_more_reversed_edges_or_flips_than_trimesh_and_libigl(path, offset):
    p, t = load_fixture(path)
    p = p + offset
    for prepared in ((p, t), drop_degenerate_faces(p, t)):
        pp, pt = prepared
        out, flipped = orient_consistently(pp, pt, outward=False)
        ours = (reversed_edges(pp, out), int(flipped.sum()))
        best = min(peers(pp, pt))
        assert ours <= best, (ours, best)


@pytest.mark.parametrize(
    ("name", "before", "after"),
    [("uncommon.dxf", 1, 0), ("multibody.stl", 12, 0), ("shafts_small.dxf", 24, 22)],
)
def test_the_files_the_issue_names_leave_only_what_edges_on_three_faces_force(
    name, before, after
):
    # shafts_small.dxf after dropping degenerate faces and twins has 22 edges
    # on three triangles: each is walked twice the same way whatever the
    # winding, so 22 is the least any orientation can leave.
    path = next(f for f in FILES if f.name == name)
    p, t = drop_degenerate_faces(*load_fixture(path))
    assert reversed_edges(p, t) == before
    o = orientation(p, t)
    assert reversed_edges(p, o.triangles) == after
    assert o.consistent.all()
    closed = o.closed
    assert (o.volume[closed] > 0).all()


def test_multibody_comes_out_as_closed_bodies_of_positive_volume():
    path = next(f for f in FILES if f.name == "multibody.stl")
    p, t = load_fixture(path)
    o = orientation(p, t)
    assert o.closed.all() and len(o.closed) == 2
    total = sum(signed_volume(p, o.triangles[o.piece == k]) for k in range(2))
    assert total == pytest.approx(o.volume.sum(), rel=1e-9)


def test_the_output_of_split_touching_edges_is_oriented_on_its_own_indices():
    from geoml_math.geometry import split_touching_edges

    a, ta = box()
    b, tb = box((1, 1, 0), (2, 2, 1))
    p, t = split_touching_edges(np.vstack([a, b]), np.vstack([ta, tb + 8]))
    inward = np.vstack([t[:12], t[12:, ::-1]])
    o = orientation(p, inward, precision=None)
    assert o.closed.tolist() == [True, True] and o.flipped[12:].all()
    assert edge_defects(p, o.triangles, precision=None) == (0, 0)
