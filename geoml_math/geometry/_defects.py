"""Where a mesh's defects are, and what each of its pieces measures.

The arrays behind :func:`geoml_math.validate.validate`'s report (and the
marks :func:`geoml_math.plot.plot_defects` draws): one welding, one edge
table, the pieces, and per piece its flags, area and centred volume.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import NamedTuple

import numpy as np

from geoml_math._numeric import INDEX
from geoml_math._triangles import (
    degenerate_triangles,
    pieces,
    triangle_areas,
    used_vertices,
    volume_determinants,
)
from geoml_math.geometry._edges import (
    EdgeTable,
    EdgeValence,
    edge_table,
    valence_of_table,
)
from geoml_math.geometry._repair import twin_groups
from geoml_math.geometry._weld import weld_groups

__all__ = [
    "DefectLocations",
    "defect_locations",
    "reversed_half_edges",
    "PieceMeasures",
    "piece_measures",
]


class DefectLocations(NamedTuple):
    """Where a mesh's defects are, on one welding: :func:`defect_locations`.

    With ``m`` triangles and ``g`` welded vertices; edge ids are those of
    ``edges`` (:func:`~geoml_math.geometry._edges.edge_table`).
    """

    #: (g, 3) float64: each welded vertex (the first point of its group).
    vertices: np.ndarray
    #: (m, 3) int64: the triangles on the welded vertices.
    welded: np.ndarray
    #: The edge table of ``welded``.
    edges: EdgeTable
    #: (k,) int64: ids of the undirected edges on one triangle.
    open_edges: np.ndarray
    #: The edges on three, four and five or more triangles
    #: (:func:`~geoml_math.geometry._edges.edge_valence_counts`), as pairs of
    #: welded vertices (rows of ``vertices``).
    valence: EdgeValence
    #: (k,) int64: one half-edge per directed edge walked more than once
    #: the same way (its first in input order), ascending.
    reversed_half_edges: np.ndarray
    #: (m,) bool: two corners on one welded vertex.
    degenerate: np.ndarray
    #: (m,) bool: non-degenerate, on the same three welded vertices as
    #: another triangle, either orientation.
    twinned: np.ndarray
    #: The number of groups of twinned triangles.
    twin_groups: int
    #: The number of pieces (connected through shared welded vertices).
    pieces: int
    #: (m,) int64: the piece of each triangle, in order of first triangle.
    labels: np.ndarray
    #: (n,) int64: the first point of each point's welded vertex (as
    #: :func:`~geoml_math.geometry._weld.weld_representatives`).
    representatives: np.ndarray


def defect_locations(
    points: np.ndarray,
    triangles: np.ndarray,
    precision: int,
    *,
    progress: Callable[[str], object] | None = None,
) -> DefectLocations:
    """Every defect of a validated mesh, located on one welding.

    The one home of what ``geoml-math check`` counts and what
    :func:`geoml_math.plot.plot_defects` draws: pass ``as_mesh`` output and
    a checked ``precision``.  ``progress(phase)``, when given, is called
    with ``"weld"`` and ``"edges"`` as those begin.

    Examples
    --------
    >>> pts = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], dtype=float)
    >>> found = defect_locations(pts, np.array([[0, 1, 2], [0, 1, 2]]), 6)
    >>> found.reversed_half_edges.tolist(), int(found.twinned.sum())
    ([0, 1, 2], 2)
    """
    if progress is not None:
        progress("weld")
    group, first = weld_groups(points, precision)
    if progress is not None:
        progress("edges")
    welded = group[triangles]
    n = first.size
    table = edge_table(welded, n)
    degenerate = degenerate_triangles(welded)
    twinned, twin_first = twin_groups(welded, degenerate, n)
    count, labels = pieces(welded, n)
    return DefectLocations(
        vertices=points[first],
        welded=welded,
        edges=table,
        open_edges=np.flatnonzero(table.edge_count == 1),
        valence=valence_of_table(table),
        reversed_half_edges=reversed_half_edges(table),
        degenerate=degenerate,
        twinned=twinned,
        twin_groups=int(twin_first.size),
        pieces=int(count),
        labels=np.asarray(labels, dtype=INDEX),
        representatives=np.take(first, group),
    )


def reversed_half_edges(table: EdgeTable) -> np.ndarray:
    """Ascending half-edges, one per directed edge walked more than once the
    same way: its first in input order (as ``edge_defects`` counts them)."""
    repeated = np.flatnonzero(table.directed_count > 1)
    dkey = table.edge[repeated] * 2 + ~table.forward[repeated]
    _, first_half = np.unique(dkey, return_index=True)
    return repeated[np.sort(first_half)]


class PieceMeasures(NamedTuple):
    """Per piece (``c`` of them) of a welded triangulation: :func:`piece_measures`."""

    #: (c,) bool: an edge of it is on one triangle.
    open: np.ndarray
    #: (c,) bool: an edge of it is on three or more.
    crowded: np.ndarray
    #: (c,) bool: an edge of it is walked twice the same way.
    unwound: np.ndarray
    #: (c,) bool: a triangle of it is in a crossing pair.
    crossed: np.ndarray
    #: (c,) float64: the signed volume, centred (see :func:`piece_measures`).
    signed_volume: np.ndarray
    #: (c,) float64: the area.
    area: np.ndarray
    #: (c,) int64: the number of triangles.
    sizes: np.ndarray


def piece_measures(
    vertices: np.ndarray,
    triangles: np.ndarray,
    labels: np.ndarray,
    count: int,
    crossing: np.ndarray | None = None,
    table: EdgeTable | None = None,
) -> PieceMeasures:
    """The flags and measures of each piece of a triangulation.

    Parameters
    ----------
    vertices : (g, 3) ndarray of float64
        The (welded) vertices.
    triangles : (m, 3) ndarray of int64
        Triangles on them (welded, where coincident vertices should count
        as one).
    labels : (m,) ndarray of int64
        The piece of each triangle, and ``count`` pieces
        (:func:`~geoml_math._triangles.pieces`).
    count : int
        The number of pieces.
    crossing : (k, 2) ndarray of int64, optional
        Pairs of crossing triangles.
    table : EdgeTable, optional
        The :func:`~geoml_math.geometry._edges.edge_table` of ``triangles``
        when the caller has it.

    Returns
    -------
    PieceMeasures
        Per piece: ``open``, ``crowded``, ``unwound``, ``crossed``, the
        ``signed_volume`` (centred on the mean of the vertices the piece's
        triangles use, so unused vertices shift nothing and mine-grid
        offsets cost no digits; an area needs no centre), ``area`` and
        ``sizes``.
    """
    m = triangles.shape[0]
    if table is None:
        table = edge_table(triangles, vertices.shape[0])
    valence = table.edge_count[table.edge].reshape(m, 3)

    def per_piece(flags):
        return np.bincount(labels, weights=flags.any(axis=1), minlength=count) > 0

    crossed = np.zeros(count, dtype=bool)
    if crossing is not None:
        crossed[labels[crossing.reshape(-1)]] = True
    signed, areas = _centred_measures(vertices, triangles, labels, count)
    return PieceMeasures(
        open=per_piece(valence == 1),
        crowded=per_piece(valence > 2),
        unwound=per_piece((table.directed_count > 1).reshape(m, 3)),
        crossed=crossed,
        signed_volume=signed,
        area=areas,
        sizes=np.bincount(labels, minlength=count),
    )


def _centred_measures(vertices, triangles, labels, count):
    """(signed volume, area) per piece, the volume centred on the mean of
    the vertices the piece's triangles use (so unused vertices shift
    nothing; an area needs no centre, its edge vectors are differences)."""
    used = used_vertices(triangles, vertices.shape[0])
    vertex_piece = np.zeros(vertices.shape[0], dtype=INDEX)
    for k in range(3):
        vertex_piece[triangles[:, k]] = labels
    piece_of = vertex_piece[used]
    n_used = np.bincount(piece_of, minlength=count)
    centre = (
        np.column_stack(
            [
                np.bincount(piece_of, weights=vertices[used, k], minlength=count)
                for k in range(3)
            ]
        )
        / np.maximum(n_used, 1)[:, None]
    )
    # Each vertex is in one piece: centre the vertices once (the same
    # differences as centring every corner on its triangle's piece).
    centred = vertices - centre[vertex_piece]
    det = volume_determinants(centred, triangles, np.zeros(3))
    area = triangle_areas(vertices, triangles)
    return (
        np.bincount(labels, weights=det, minlength=count) / 6.0,
        np.bincount(labels, weights=area, minlength=count),
    )
