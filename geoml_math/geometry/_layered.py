"""The defects of many layers at once, each as if it stood alone.

A DXF file can hold thousands of layers of a face or two each; validating
them one at a time pays a few milliseconds of fixed cost per layer (a weld,
an edge table, the pieces, each with its sorts and its SciPy graph).  Here
every layer is welded in one pass (``_weld.weld_groups_by_block``: nothing
welds across layers, and each layer's welded vertices are numbered as its
own weld numbers them), then one edge table,
one set of pieces and one sliver measure serve them all, and the counts are
split by layer.  Each answer is bit for bit that of the layer alone: the
pieces' centres are summed over the same vertices in the same order, and
what depends on a layer's own extent (its weld lattice, the centring of the
crossing test, the single-valued test's frame) is taken per layer.  The
crossing and single-valued tests, which a single triangle always passes, run
per layer on the layers of two triangles or more.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from geoml_math._numeric import INDEX
from geoml_math._triangles import degenerate_triangles, pieces, used_vertices
from geoml_math.geometry._defects import (
    PieceMeasures,
    piece_measures,
    reversed_half_edges,
)
from geoml_math.geometry._edges import edge_table
from geoml_math.geometry._faces import single_valued
from geoml_math.geometry._intersect import crossing_pairs
from geoml_math.geometry._repair import twin_groups
from geoml_math.geometry._slivers import measure_slivers
from geoml_math.geometry._weld import layers_fit, weld_groups_by_block

__all__ = ["LayerDefects", "layers_fit_blocks", "layer_defects", "select_layers"]


class LayerDefects(NamedTuple):
    """What :func:`layer_defects` found: per layer (``L`` of them) counts,
    and the pieces and slivers of all layers, each layer's in a range."""

    #: (L, 11) int64 per layer: vertices given, welded vertices used,
    #: triangles, open edges, reversed edges, degenerate faces, twinned
    #: face groups, twinned faces, edges on 3, on 4, on 5 or more triangles.
    counts: np.ndarray
    #: (L, 2, 3) float64: the lowest and highest corner of each layer's
    #: welded vertices.
    box: np.ndarray
    #: Every layer's pieces, layer after layer, each layer's in order of
    #: its first triangle.
    pieces: PieceMeasures
    #: (L + 1,) int64: layer ``k``'s pieces are ``piece_starts[k]`` on.
    piece_starts: np.ndarray
    #: (s,) int64 ascending: the sliver faces (rows of the triangles).
    slivers: np.ndarray
    #: (L + 1,) int64: layer ``k``'s triangles start at ``tri_starts[k]``.
    tri_starts: np.ndarray
    #: Per layer, its crossing pairs ((k, 2) int64, its own triangle
    #: numbers), or None when not looked for.
    crossing: list | None
    #: (L,) bool: the layer is single valued.
    single_valued: np.ndarray


#: The columns of :attr:`LayerDefects.counts`.
COUNTS = (
    "vertices",
    "welded_vertices",
    "triangles",
    "open_edges",
    "reversed_edges",
    "degenerate_faces",
    "twinned_face_groups",
    "twinned_faces",
    "on_3",
    "on_4",
    "on_5_or_more",
)


def layers_fit_blocks(
    points: np.ndarray, point_starts: np.ndarray, precision: int
) -> np.ndarray:
    """(L,) bool: the layers (blocks of points) welded in the one pass."""
    lo = np.minimum.reduceat(points, point_starts[:-1], axis=0)
    hi = np.maximum.reduceat(points, point_starts[:-1], axis=0)
    return layers_fit(lo, hi, np.diff(point_starts), precision)


def _per_layer(layer_of: np.ndarray, n_layers: int) -> np.ndarray:
    return np.bincount(layer_of, minlength=n_layers).astype(INDEX, copy=False)


def layer_defects(
    points: np.ndarray,
    triangles: np.ndarray,
    point_starts: np.ndarray,
    tri_starts: np.ndarray,
    *,
    precision: int,
    area_ratio: float,
    min_angle: float,
    min_edge: float | None,
    intersections: bool,
    max_pairs: int | None = None,
) -> LayerDefects:
    """The defects of each layer of a surface, as if it stood alone.

    Parameters
    ----------
    points : (n, 3) ndarray of float64
        Every layer's points, layer after layer: layer ``k``'s are
        ``points[point_starts[k]:point_starts[k + 1]]``, those its triangles
        use, none empty, each layer passing :func:`layers_fit_blocks`.
    triangles : (m, 3) ndarray of int64
        Every layer's triangles, layer after layer (``tri_starts``), indexing
        ``points`` (each its own layer's).
    point_starts, tri_starts : (L + 1,) ndarray of int64
        Where each layer's points and triangles start.
    precision, area_ratio, min_angle, min_edge, intersections
        Checked, as :func:`geoml_math.validate.validate` takes them.
    max_pairs : int, optional
        Each layer's crossing search stops once more than this many pairs
        are found (:func:`crossing_pairs`'s ``max_pairs``): a layer with more
        found than that has a lower bound.

    Returns
    -------
    LayerDefects
    """
    n_layers = tri_starts.size - 1
    group, first, vertex_starts = weld_groups_by_block(points, point_starts, precision)
    welded = np.take(group, triangles)
    g = first.size
    tri_layer = np.repeat(np.arange(n_layers, dtype=INDEX), np.diff(tri_starts))
    vertex_layer = np.repeat(np.arange(n_layers, dtype=INDEX), np.diff(vertex_starts))
    table = edge_table(welded, g)
    edge_layer = vertex_layer[table.vertices[:, 0]]
    valence = np.where(
        table.vertices[:, 0] == table.vertices[:, 1], 0, table.edge_count
    )
    degenerate = degenerate_triangles(welded)
    twinned, twin_first = twin_groups(welded, degenerate, g)
    used = used_vertices(welded, g)
    used_layer = vertex_layer[used]
    counts = np.column_stack(
        [
            np.diff(point_starts),
            _per_layer(used_layer, n_layers),
            np.diff(tri_starts),
            _per_layer(edge_layer[table.edge_count == 1], n_layers),
            _per_layer(tri_layer[reversed_half_edges(table) // 3], n_layers),
            _per_layer(tri_layer[degenerate], n_layers),
            _per_layer(tri_layer[twin_first], n_layers),
            _per_layer(tri_layer[twinned], n_layers),
            _per_layer(edge_layer[valence == 3], n_layers),
            _per_layer(edge_layer[valence == 4], n_layers),
            _per_layer(edge_layer[valence >= 5], n_layers),
        ]
    ).astype(INDEX, copy=False)
    vertices = np.take(points, first, axis=0)
    corners = np.take(vertices, used, axis=0)
    used_starts = np.searchsorted(used_layer, np.arange(n_layers))
    box = np.stack(
        [
            np.minimum.reduceat(corners, used_starts, axis=0),
            np.maximum.reduceat(corners, used_starts, axis=0),
        ],
        axis=1,
    )
    slivers = measure_slivers(
        points, triangles, np.take(first, group), area_ratio, min_angle, min_edge
    )
    crossing, flat = _per_layer_tests(
        points, triangles, point_starts, tri_starts, precision, intersections, max_pairs
    )
    count, labels = pieces(welded, g)
    found = piece_measures(vertices, welded, labels, count, flat, table)
    first_tri = np.empty(count, dtype=INDEX)  # the last write wins
    first_tri[labels[::-1]] = np.arange(labels.size - 1, -1, -1, dtype=INDEX)
    piece_starts = np.searchsorted(tri_layer[first_tri], np.arange(n_layers + 1))
    return LayerDefects(
        counts=counts,
        box=box,
        pieces=found,
        piece_starts=piece_starts.astype(INDEX, copy=False),
        slivers=np.flatnonzero(slivers.sliver).astype(INDEX, copy=False),
        tri_starts=tri_starts,
        crossing=crossing,
        single_valued=_single_valued(points, triangles, point_starts, tri_starts),
    )


def _layer_slices(point_starts, tri_starts, several):
    """(k, points slice, triangle rows, offset) of the layers ``several``."""
    for k in np.flatnonzero(several):
        ps, pe = int(point_starts[k]), int(point_starts[k + 1])
        yield k, slice(ps, pe), slice(int(tri_starts[k]), int(tri_starts[k + 1])), ps


def _per_layer_tests(
    points, triangles, point_starts, tri_starts, precision, look, max_pairs
):
    """(crossing pairs per layer or None, all of them as global rows or None):
    each layer's own :func:`crossing_pairs` (none for a single triangle)."""
    if not look:
        return None, None
    n_layers = tri_starts.size - 1
    none = np.zeros((0, 2), dtype=INDEX)
    out = [none] * n_layers
    glob = [none]
    several = np.diff(tri_starts) >= 2
    for k, ps, ts, off in _layer_slices(point_starts, tri_starts, several):
        pairs = crossing_pairs(
            points[ps], triangles[ts] - off, precision=precision, max_pairs=max_pairs
        )
        out[k] = pairs
        glob.append(pairs + ts.start)
    return out, np.concatenate(glob)


def _single_valued(points, triangles, point_starts, tri_starts) -> np.ndarray:
    """(L,) bool: each layer's own :func:`single_valued` (a single triangle
    always is: its one projected area cannot be both signs)."""
    out = np.ones(tri_starts.size - 1, dtype=bool)
    several = np.diff(tri_starts) >= 2
    for k, ps, ts, off in _layer_slices(point_starts, tri_starts, several):
        out[k] = single_valued(points[ps], triangles[ts] - off)
    return out


def select_layers(
    points: np.ndarray,
    triangles: np.ndarray,
    point_starts: np.ndarray,
    tri_starts: np.ndarray,
    keep: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    """(points, triangles, point_starts, tri_starts) of the layers ``keep``
    ((L,) bool) alone, packed as the input is."""
    point_keep = np.repeat(keep, np.diff(point_starts))
    tri_keep = np.repeat(keep, np.diff(tri_starts))
    renumber = np.cumsum(point_keep, dtype=INDEX) - 1
    zero = np.zeros(1, dtype=INDEX)
    return (
        points[point_keep],
        renumber[triangles[tri_keep]],
        np.concatenate([zero, np.cumsum(np.diff(point_starts)[keep])]),
        np.concatenate([zero, np.cumsum(np.diff(tri_starts)[keep])]),
    )
