"""precision=None reads a mesh's own indices, as split_touching_edges leaves them."""

from __future__ import annotations

import numpy as np
import pytest
from _meshes import box, read_only

from geoml_math.geometry import (
    components,
    edge_defects,
    open_edges,
    reversed_edges,
    signed_volume,
    split_touching_edges,
)


def _cubes_sharing_an_edge():
    """Two unit cubes meeting along the edge x = 1, y = 1 (welded)."""
    p0, t0 = box((0, 0, 0), (1, 1, 1))
    p1, t1 = box((1, 1, 0), (2, 2, 1))
    return np.vstack([p0, p1]), np.vstack([t0, t1 + len(p0)])


def test_two_cubes_sharing_an_edge_read_as_one_inconsistent_piece_when_welded():
    points, triangles = _cubes_sharing_an_edge()
    assert edge_defects(points, triangles) == (0, 2)
    assert components(points, triangles)[0] == 1


def test_after_split_touching_edges_the_cubes_are_two_clean_pieces_by_their_indices():
    points, triangles = read_only(*_cubes_sharing_an_edge())
    p, t = split_touching_edges(points, triangles)
    assert edge_defects(p, t, precision=None) == (0, 0)
    count, labels = components(p, t, precision=None)
    assert count == 2
    for piece in range(2):
        assert signed_volume(p, t[labels == piece]) == pytest.approx(1.0)
    # The copies sit on their originals, so welding reads the touch again.
    assert edge_defects(p, t) == (0, 2)


def test_precision_none_counts_a_soup_cube_as_twelve_loose_triangles():
    points, triangles = box()
    soup_points = points[triangles.reshape(-1)]
    soup_triangles = np.arange(36).reshape(12, 3)
    assert open_edges(soup_points, soup_triangles, precision=None) == 36
    assert reversed_edges(soup_points, soup_triangles, precision=None) == 0
    assert components(soup_points, soup_triangles, precision=None)[0] == 12
    assert open_edges(soup_points, soup_triangles) == 0


def test_precision_must_be_an_integer_or_none():
    points, triangles = box()
    with pytest.raises(TypeError, match="precision"):
        edge_defects(points, triangles, precision=6.5)
