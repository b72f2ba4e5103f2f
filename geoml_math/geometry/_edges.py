"""Edges of a triangulation: open and reversed edges, connected pieces.

Everything here is sort-and-count on integer edge keys.  A triangle
``(t0, t1, t2)`` walks three directed *half-edges*, ``(t0, t1)``,
``(t1, t2)`` and ``(t2, t0)``, stored in that order: half-edge ``3 * t + k``
runs from ``triangles[t, k]`` to ``triangles[t, (k + 1) % 3]``.  Two
half-edges lie on the same *undirected* edge when they join the same two
vertices, whichever way round.  The keys, the half-edges and the pieces are
the kernels of :mod:`geoml_math._triangles`.

:func:`edge_table` is the private workhorse the repair functions and the CLI
import; :func:`edge_defects` and friends are the public measures.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from geoml_math._numeric import DEFAULT_PRECISION, INDEX
from geoml_math._triangles import half_edge_keys, half_edges, pieces
from geoml_math._typing import ArrayLike, IntArray, MeshLike
from geoml_math.adapters._convert import mesh_pair
from geoml_math.geometry._sorting import packed_order
from geoml_math.geometry._weld import check_precision, representatives

__all__ = ["edge_defects", "open_edges", "reversed_edges", "components"]


class EdgeTable(NamedTuple):
    """The edges of a triangulation, as returned by :func:`edge_table`.

    With ``m`` triangles there are ``h = 3 * m`` half-edges; ``e`` is the
    number of distinct undirected edges.
    """

    #: (h,) int64: undirected edge id (0 .. e-1) of each half-edge.
    edge: np.ndarray
    #: (e,) int64: how many half-edges lie on each undirected edge (either
    #: direction): 1 for an open edge, 2 for a shared one, more where the
    #: surface is non-manifold.
    edge_count: np.ndarray
    #: (h,) int64: how many half-edges walk the same undirected edge in the
    #: same direction as this one, itself included (1 where the winding is
    #: consistent).
    directed_count: np.ndarray
    #: (e, 2) int64: the endpoints ``(low, high)`` of each undirected edge,
    #: ``low <= high``; rows are in ascending ``(low, high)`` order, which is
    #: the order of the edge ids.
    vertices: np.ndarray
    #: (h,) bool: True where the half-edge runs from ``low`` to ``high``
    #: (a degenerate half-edge ``(a, a)`` counts as forward).
    forward: np.ndarray


_COUNT_CHUNK = 1 << 15  # sorted keys per block of count_edge_defects


def edge_table(triangles: np.ndarray, n_vertices: int) -> EdgeTable:
    """Tabulate the directed and undirected edges of a triangulation.

    Private helper shared by the edge measures, the repairs
    (``drop_degenerate_faces``, ``split_touching_edges``) and the CLI.  It
    does not weld and does not validate: pass triangles already checked
    (``as_triangles``) and, if coincident vertices should count as one,
    already welded (``weld_groups``).

    Parameters
    ----------
    triangles : (m, 3) ndarray of int64
        Vertex indices, each in ``0 .. n_vertices - 1``.
    n_vertices : int
        The number of vertices the indices address (only used to pack edge
        keys; any value larger than the largest index works).

    Returns
    -------
    table : EdgeTable
        A named tuple with fields

        ``edge`` : (3 m,) int64
            Undirected edge id of each half-edge.  Half-edge ``3 t + k``
            runs from ``triangles[t, k]`` to ``triangles[t, (k + 1) % 3]``,
            so ``edge.reshape(m, 3)`` gives each triangle's edges in the
            order (t0, t1), (t1, t2), (t2, t0).
        ``edge_count`` : (e,) int64
            Half-edges on each undirected edge, both directions together.
        ``directed_count`` : (3 m,) int64
            Half-edges on the same undirected edge in the same direction as
            this one, itself included.
        ``vertices`` : (e, 2) int64
            ``(low, high)`` endpoints of each undirected edge, ascending;
            edge ids number these rows.
        ``forward`` : (3 m,) bool
            True where the half-edge runs from ``low`` to ``high``.

    Notes
    -----
    One stable sort of one packed int64 key per half-edge,
    ``(low * n + high) * 2 + backward``, then run-length counting; no Python
    loop. The sort is an ``np.sort`` of the keys with their position in the
    low bits (several times cheaper than ``np.argsort``) while both fit in 63
    bits, and a stable ``np.argsort`` past that. The undirected edge of a
    half-edge is ``key >> 1``, so the sort groups each edge's half-edges with
    the forward ones first. Past about 2.1e9 vertices the key would overflow
    and a lexsort is used instead.

    Derived counts: open edges are ``(edge_count == 1).sum()``; the number
    of directed edges walked more than once the same way is
    ``((directed_count > 1) / directed_count).sum()`` (each such directed
    edge counted once), or more simply ``count_edge_defects``. An edge
    shared by exactly two triangles walking it in opposite directions has
    ``edge_count == 2`` and ``directed_count == 1`` for both half-edges.

    Examples
    --------
    Two triangles sharing the edge (1, 2), consistently wound:

    >>> import numpy as np
    >>> t = edge_table(np.array([[0, 1, 2], [2, 1, 3]]), 4)
    >>> t.vertices.tolist()
    [[0, 1], [0, 2], [1, 2], [1, 3], [2, 3]]
    >>> t.edge.reshape(2, 3).tolist()
    [[0, 2, 1], [2, 3, 4]]
    >>> t.edge_count.tolist(), t.directed_count.tolist()
    ([1, 1, 2, 1, 1], [1, 1, 1, 1, 1, 1])
    """
    triangles = np.asarray(triangles, dtype=INDEX).reshape(-1, 3)
    n_half = triangles.size
    src, dst = half_edges(triangles)
    forward = src <= dst
    key = half_edge_keys(triangles, int(n_vertices))
    if key is not None:
        # Stable argsort as one np.sort of keys carrying their position.
        order, skey = packed_order(key, max(1, int(n_vertices) ** 2).bit_length() + 1)
        ukey = skey >> 1
    else:  # pragma: no cover - needs > 2.1e9 vertices
        lo = np.minimum(src, dst)
        hi = np.maximum(src, dst)
        order = np.lexsort((~forward, hi, lo))
        slo, shi, sfw = lo[order], hi[order], forward[order]
        ukey = None
    if n_half == 0:
        empty = np.zeros(0, dtype=INDEX)
        return EdgeTable(empty, empty.copy(), empty.copy(), np.zeros((0, 2), INDEX),
                         np.zeros(0, dtype=bool))  # fmt: skip
    # Run starts: a new undirected edge, a new directed edge.
    ustart = np.empty(n_half, dtype=bool)
    dstart = np.empty(n_half, dtype=bool)
    ustart[0] = dstart[0] = True
    if ukey is not None:
        np.not_equal(ukey[1:], ukey[:-1], out=ustart[1:])
        np.not_equal(skey[1:], skey[:-1], out=dstart[1:])
    else:  # pragma: no cover
        ustart[1:] = (slo[1:] != slo[:-1]) | (shi[1:] != shi[:-1])
        dstart[1:] = ustart[1:] | (sfw[1:] != sfw[:-1])
    upos = np.flatnonzero(ustart)
    edge_count = np.diff(np.append(upos, n_half)).astype(INDEX)
    dpos = np.flatnonzero(dstart)
    dlen = np.diff(np.append(dpos, n_half)).astype(INDEX)

    edge = np.empty(n_half, dtype=INDEX)
    edge[order] = np.cumsum(ustart, dtype=INDEX) - 1
    directed_count = np.empty(n_half, dtype=INDEX)
    directed_count[order] = np.repeat(dlen, dlen)
    first = order[upos]
    vertices = np.column_stack(
        [np.minimum(src[first], dst[first]), np.maximum(src[first], dst[first])]
    )
    return EdgeTable(edge, edge_count, directed_count, vertices, forward)


def count_edge_defects(triangles: np.ndarray, n_vertices: int) -> tuple[int, int]:
    """(open, reversed) counts of already welded, validated triangles.

    Cheaper than :func:`edge_table` when only the counts are wanted: one
    in-place ``np.sort`` of the packed keys (no argsort) and two boolean
    passes.  An undirected edge whose run of sorted keys has length one is
    open; a directed key repeated is a directed edge walked more than once.
    """
    n_half = triangles.size
    if n_half == 0:
        return 0, 0
    key = half_edge_keys(triangles, n_vertices)
    if key is None:  # pragma: no cover - needs > 2.1e9 vertices
        t = edge_table(triangles, n_vertices)
        first = np.unique(t.edge * 2 + ~t.forward, return_counts=True)[1]
        return int((t.edge_count == 1).sum()), int((first > 1).sum())
    key.sort()
    # In cache-sized blocks of the sorted keys (with a neighbour either side):
    # new[j] is True where key j differs from key j - 1, and at both ends.
    # A directed edge walked twice or more is a run of equal keys, counted
    # once at its start (new, then not new); an open edge is an undirected
    # key (key >> 1) differing from both neighbours.
    n_open = n_reversed = 0
    new = np.empty(_COUNT_CHUNK + 3, dtype=bool)
    for s in range(0, n_half, _COUNT_CHUNK):
        e = min(n_half, s + _COUNT_CHUNK)
        base = max(s - 1, 0)
        a = key[base : e + 1]
        size = a.shape[0]
        off, width = s - base, e - s
        for shifted in (False, True):
            if shifted:
                a = a >> 1
            new[0] = new[size] = True
            np.not_equal(a[1:], a[:-1], out=new[1:size])
            d = new[off : off + width + 1]
            if shifted:
                n_open += int(np.count_nonzero(d[:-1] & d[1:]))
            else:
                n_reversed += int(np.count_nonzero(d[:-1] > d[1:]))
    return n_open, n_reversed


def edge_defects(
    points: ArrayLike | MeshLike,
    triangles: ArrayLike | None = None,
    precision: int | None = DEFAULT_PRECISION,
) -> tuple[int, int]:
    """Both edge counts a mesh is judged on, from one welding.

    :func:`open_edges` and :func:`reversed_edges` ask two questions of the
    same welded triangulation, and every mesh is built asking both. Welding
    is the expensive half, so doing it once for the pair is worth the one
    extra function.

    Parameters
    ----------
    points : (n, 3) array_like, or a mesh
        Vertex coordinates; or the whole surface (a Trimesh, a PolyData, a
        ``read_dxf`` result, a ``(points, triangles)`` tuple), no triangles.
    triangles : (m, 3) array_like of int, optional
        Vertex indices; left out when ``points`` is a whole mesh.
    precision : int or None, default 6
        Decimal places the coordinates are welded to, as in :func:`weld`.
        None reads the indices as given, without welding: how to judge the
        output of :func:`split_touching_edges`, whose copies sit exactly on
        their originals and would weld back.

    Returns
    -------
    open_count : int
        Undirected edges belonging to a single triangle: none on a closed
        mesh.
    reversed_count : int
        Directed edges walked more than once the same way round: none where
        the winding is consistent.

    See Also
    --------
    open_edges, reversed_edges, weld

    Notes
    -----
    The vertices are welded once (:func:`weld`'s rule, so copies straddling
    a rounding boundary are one vertex), then each triangle's three directed
    edges are packed into one integer key and sorted; runs of equal keys
    give both counts. An edge shared by three triangles is neither open nor,
    if two of them walk it the same way, consistent: it counts once in
    ``reversed_count``. A degenerate edge (both ends on one welded vertex)
    is counted like any other. An empty mesh gives ``(0, 0)``.

    Examples
    --------
    A unit cube is closed and consistent; drop a face and three edges open;
    flip one instead and three edges are walked the same way twice:

    >>> import numpy as np
    >>> from geoml_math.geometry import edge_defects
    >>> pts = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0],
    ...                 [0, 0, 1], [1, 0, 1], [1, 1, 1], [0, 1, 1]], float)
    >>> tri = np.array([[0, 2, 1], [0, 3, 2], [4, 5, 6], [4, 6, 7],
    ...                 [0, 1, 5], [0, 5, 4], [2, 3, 7], [2, 7, 6],
    ...                 [1, 2, 6], [1, 6, 5], [3, 0, 4], [3, 4, 7]])
    >>> edge_defects(pts, tri)
    (0, 0)
    >>> edge_defects(pts, tri[1:])
    (3, 0)
    >>> edge_defects(pts, np.vstack([tri[:1, ::-1], tri[1:]]))
    (0, 3)
    """
    tri, n = _welded_for_counting(points, triangles, precision)
    return count_edge_defects(tri, n)


def open_edges(
    points: ArrayLike | MeshLike,
    triangles: ArrayLike | None = None,
    precision: int | None = DEFAULT_PRECISION,
) -> int:
    """How many of a surface's edges belong to a single triangle.

    None on a closed body, where every edge is shared by two faces; at least
    the outline on a sheet. It is what tells the two apart, and so which
    questions a surface can answer: a body has no elevation above a
    location, and a sheet has no inside. Vertices are welded first, so a
    mesh that is closed in space counts as closed however its corners are
    indexed.

    Parameters
    ----------
    points : (n, 3) array_like, or a mesh
        Vertex coordinates; or the whole surface (a Trimesh, a PolyData, a
        ``read_dxf`` result, a ``(points, triangles)`` tuple), no triangles.
    triangles : (m, 3) array_like of int, optional
        Vertex indices; left out when ``points`` is a whole mesh.
    precision : int or None, default 6
        Decimal places the coordinates are welded to, as in :func:`weld`.
        None reads the indices as given, without welding: how to judge the
        output of :func:`split_touching_edges`, whose copies sit exactly on
        their originals and would weld back.

    Returns
    -------
    count : int
        The number of undirected edges belonging to one triangle only.

    See Also
    --------
    edge_defects, reversed_edges

    Notes
    -----
    The first of the two counts of :func:`edge_defects`, from the same code.
    An empty mesh has none.

    Examples
    --------
    Two triangles making a square share one edge; the outline is open:

    >>> from geoml_math.geometry import open_edges
    >>> open_edges([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]],
    ...            [[0, 1, 2], [0, 2, 3]])
    4
    """
    return edge_defects(points, triangles, precision)[0]


def reversed_edges(
    points: ArrayLike | MeshLike,
    triangles: ArrayLike | None = None,
    precision: int | None = DEFAULT_PRECISION,
) -> int:
    """How many edges the triangles sharing them walk the same way round.

    None where the winding is consistent: two triangles meeting along an
    edge traverse it in opposite directions, which is what makes "outward"
    mean one thing over a whole closed surface. Any at all and some
    triangle faces the wrong way, which an inside/outside test reads as a
    hole in the body.

    Parameters
    ----------
    points : (n, 3) array_like, or a mesh
        Vertex coordinates; or the whole surface (a Trimesh, a PolyData, a
        ``read_dxf`` result, a ``(points, triangles)`` tuple), no triangles.
    triangles : (m, 3) array_like of int, optional
        Vertex indices; left out when ``points`` is a whole mesh.
    precision : int or None, default 6
        Decimal places the coordinates are welded to, as in :func:`weld`.
        None reads the indices as given, without welding: how to judge the
        output of :func:`split_touching_edges`, whose copies sit exactly on
        their originals and would weld back.

    Returns
    -------
    count : int
        The number of directed edges traversed more than once in the same
        direction.

    See Also
    --------
    edge_defects, open_edges

    Notes
    -----
    The second of the two counts of :func:`edge_defects`, from the same
    code. An empty mesh has none.

    Examples
    --------
    The square of :func:`open_edges` with its second triangle flipped walks
    the diagonal (0, 2) twice the same way:

    >>> from geoml_math.geometry import reversed_edges
    >>> reversed_edges([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]],
    ...                [[0, 1, 2], [0, 2, 3]])
    0
    >>> reversed_edges([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0]],
    ...                [[0, 1, 2], [0, 3, 2]])
    1
    """
    return edge_defects(points, triangles, precision)[1]


def components(
    points: ArrayLike | MeshLike,
    triangles: ArrayLike | None = None,
    precision: int | None = DEFAULT_PRECISION,
) -> tuple[int, IntArray]:
    """Labels the triangles by the connected piece of surface they belong to.

    A boolean operation readily answers with a surface in several pieces
    (an ore body cut in two, a shell around a cavity) and each piece is a
    body in its own right. Vertices are welded first, since pieces that
    touch only through unwelded corners are one piece in space.

    Parameters
    ----------
    points : (n, 3) array_like, or a mesh
        Vertex coordinates; or the whole surface (a Trimesh, a PolyData, a
        ``read_dxf`` result, a ``(points, triangles)`` tuple), no triangles.
    triangles : (m, 3) array_like of int, optional
        Vertex indices; left out when ``points`` is a whole mesh.
    precision : int or None, default 6
        Decimal places the coordinates are welded to, as in :func:`weld`.
        None reads the indices as given, without welding: how to judge the
        output of :func:`split_touching_edges`, whose copies sit exactly on
        their originals and would weld back.

    Returns
    -------
    count : int
        The number of pieces.
    labels : (m,) ndarray of int64
        One piece number per triangle, ``0 .. count - 1``.

    See Also
    --------
    weld, edge_defects

    Notes
    -----
    Two triangles are in one piece when a chain of triangles, each sharing
    at least one welded vertex with the next, joins them: pieces connect
    through vertices, not only through edges, so two cubes touching at a
    corner are one piece (trimesh's ``split`` and libigl's
    ``facet_components`` connect through edges and count two). A vertex no
    triangle uses is not a piece. Pieces are numbered in the order of their
    first triangle: triangle 0 is in piece 0, the first triangle not in
    piece 0 starts piece 1, and so on. An empty mesh has no pieces:
    ``(0, array([]))``.

    Examples
    --------
    Two triangles sharing only a corner are one piece; a third apart from
    them is another, and an unused vertex is none:

    >>> from geoml_math.geometry import components
    >>> pts = [[0, 0, 0], [1, 0, 0], [0, 1, 0], [-1, 0, 0], [0, -1, 0],
    ...        [5, 5, 0], [6, 5, 0], [5, 6, 0], [9, 9, 9]]
    >>> count, labels = components(pts, [[5, 6, 7], [0, 1, 2], [0, 3, 4]])
    >>> count, labels.tolist()
    (2, [0, 1, 1])
    """
    tri, n = _welded_for_counting(points, triangles, precision)
    return pieces(tri, n)


class EdgeValence(NamedTuple):
    """Non-manifold edges by the number of triangles on them.

    Edges are undirected, between welded vertices, each given by the first
    point of its two vertices (indices into the caller's points), lower
    first, rows ascending. A triangle with two corners on one welded vertex
    counts on each of its edges as often as it walks them.
    """

    #: Edges on exactly three triangles (a fin on a body, a wall inside one).
    on_3: int
    #: Edges on exactly four (touching: two bodies along an edge).
    on_4: int
    #: Edges on five or more.
    on_5_or_more: int
    #: (on_3, 2) int64.
    edges_3: np.ndarray
    #: (on_4, 2) int64.
    edges_4: np.ndarray
    #: (on_5_or_more, 2) int64.
    edges_5_or_more: np.ndarray
    #: (on_5_or_more,) int64: how many triangles each of those is on.
    valence_5_or_more: np.ndarray

    def counts(self) -> dict[str, int]:
        """The three counts as ``{"3": ..., "4": ..., "5+": ...}``."""
        return {"3": int(self.on_3), "4": int(self.on_4), "5+": int(self.on_5_or_more)}


def edge_valence_counts(
    points: ArrayLike | MeshLike,
    triangles: ArrayLike | None = None,
    *,
    precision: int | None = DEFAULT_PRECISION,
) -> EdgeValence:
    """The edges shared by more than two triangles, by how many share them.

    Parameters
    ----------
    points : (n, 3) array_like, or a mesh
        Vertex coordinates; or the whole surface (a Trimesh, a PolyData, a
        ``read_dxf`` result, a ``(points, triangles)`` tuple), no triangles.
    triangles : (m, 3) array_like of int, optional
        Vertex indices; left out when ``points`` is a whole mesh.
    precision : int or None, default 6
        Decimal places the coordinates are welded to, as in :func:`weld`;
        None reads the indices as given.

    Returns
    -------
    EdgeValence
        The counts of edges on 3, on 4 and on 5 or more triangles, each
        kind's edges as ``(k, 2)`` vertex pairs, and the valence of the
        edges on 5 or more.

    See Also
    --------
    edge_defects, split_touching_edges

    Notes
    -----
    The same welding and edge table as :func:`edge_defects`: one count per
    undirected edge of the half-edges on it. An edge from a vertex to itself
    (in a triangle with two corners on one welded vertex) is no edge and
    is not counted.

    Examples
    --------
    Two unit cubes sharing the edge x = y = 1 touch along it; a fin on the
    first one's edge (0, 1) puts three triangles there:

    >>> import numpy as np
    >>> pts = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0],
    ...                 [0, 0, 1], [1, 0, 1], [1, 1, 1], [0, 1, 1]], float)
    >>> tri = np.array([[0, 2, 1], [0, 3, 2], [4, 5, 6], [4, 6, 7],
    ...                 [0, 1, 5], [0, 5, 4], [2, 3, 7], [2, 7, 6],
    ...                 [1, 2, 6], [1, 6, 5], [3, 0, 4], [3, 4, 7]])
    >>> p = np.vstack([pts, pts + [1, 1, 0], [[0.5, -1, 0]]])
    >>> t = np.vstack([tri, tri + 8, [[0, 1, 16]]])
    >>> v = edge_valence_counts(p, t)
    >>> v.on_3, v.on_4, v.on_5_or_more, v.edges_3.tolist(), v.edges_4.tolist()
    (1, 1, 0, [[0, 1]], [[2, 6]])
    """
    tri, n = _welded_for_counting(points, triangles, precision)
    return valence_of_table(edge_table(tri, n))


def valence_of_table(table: EdgeTable) -> EdgeValence:
    """:func:`edge_valence_counts` of an :func:`edge_table` (the edges as
    its vertex pairs)."""
    count = table.edge_count
    count = np.where(table.vertices[:, 0] == table.vertices[:, 1], 0, count)
    on_3, on_4 = table.vertices[count == 3], table.vertices[count == 4]
    more = count >= 5
    on_more = table.vertices[more]
    return EdgeValence(
        len(on_3),
        len(on_4),
        len(on_more),
        on_3,
        on_4,
        on_more,
        count[more].astype(INDEX, copy=False),
    )


def _welded_for_counting(
    points: ArrayLike | MeshLike,
    triangles: ArrayLike | None,
    precision: int | None,
) -> tuple[np.ndarray, int]:
    """Validate and weld once: (welded triangles, vertex count to pack with).

    The triangles index each welded vertex by its first point, so they
    address ``n`` (not the welded count) vertices; counts do not care.
    """
    if precision is None:  # trust the caller's indices: no welding
        pts, tri = mesh_pair(points, triangles)
        return tri, pts.shape[0]
    precision = check_precision(precision)
    pts, tri = mesh_pair(points, triangles)
    if pts.shape[0] == 0:
        return tri, 0
    rep, _, _ = representatives(pts, precision)
    return (tri if rep is None else np.take(rep, tri)), pts.shape[0]
