"""Repairs of a triangulation: faces that bound nothing, edges that touch.

Both repairs judge coincidence on welded vertices (:func:`weld_groups`, the
one rule every welding function shares) and work on the edge table of
:mod:`geoml_math.geometry._edges`: one sort of packed half-edge keys, then
counting.  Nothing loops over triangles in Python; the only Python loop is
:func:`drop_degenerate_faces`'s loop over resurrection passes.
"""

from __future__ import annotations

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from geoml_math._numeric import DEFAULT_PRECISION, FLOAT, INDEX
from geoml_math._validation import as_mesh
from geoml_math.geometry._edges import edge_table
from geoml_math.geometry._weld import _check_precision, weld_groups

__all__ = ["drop_degenerate_faces", "split_touching_edges"]

# Third-vertex offsets closer to the edge line than this many units in the
# last place of the coordinates give no direction to sort by.
_ANGLE_ULPS = 64.0


def _degenerate(welded: np.ndarray) -> np.ndarray:
    """(m,) bool: two corners of the triangle on one welded vertex."""
    a, b, c = welded[:, 0], welded[:, 1], welded[:, 2]
    return (a == b) | (b == c) | (c == a)


def _twin_groups(welded: np.ndarray, half_edge: np.ndarray, n_vertices: int):
    """Group faces on the same set of three welded vertices.

    Parameters
    ----------
    welded : (k, 3) ndarray of int64
        Welded corners of non-degenerate faces.
    half_edge : (k, 3) ndarray of int64
        Undirected edge id of each face's half-edges (t0, t1), (t1, t2),
        (t2, t0).
    n_vertices : int
        Number of welded vertices.

    Returns
    -------
    group : (k,) ndarray of int64
        Group id of each face.
    count : (q,) ndarray of int64
        Faces in each group.
    """
    k = welded.shape[0]
    # A vertex set is its two lowest vertices (an edge) plus the highest:
    # the edge is the half-edge opposite the highest corner.
    top = np.argmax(welded, axis=1)
    rows = np.arange(k)
    low_edge = half_edge[rows, (top + 1) % 3]
    n_edges = int(half_edge.max()) + 1 if k else 0
    if n_edges * float(n_vertices) < 2.0**62:
        key = low_edge * n_vertices + welded[rows, top]
        _, group, count = np.unique(key, return_inverse=True, return_counts=True)
    else:  # pragma: no cover - needs ~1e9 vertices and edges
        rows_key = np.column_stack([low_edge, welded[rows, top]])
        _, group, count = np.unique(
            rows_key, axis=0, return_inverse=True, return_counts=True
        )
    return group.reshape(-1).astype(INDEX), count.astype(INDEX)


def drop_degenerate_faces(points, triangles, precision=DEFAULT_PRECISION):
    """Removes the faces of a triangulation that bound nothing.

    Two kinds go: a triangle whose corners are not three distinct places,
    which has no area, and a face carrying a twin, which encloses no volume
    with it. A contour of an unstructured grid emits both wherever the
    surface passes exactly through a cell corner: the level set pinches to a
    point there, and the marching cubes case that covers it writes the
    slivers out anyway.

    They matter because they are read as a winding failure. Both make an
    edge appear twice the same way round, so :func:`reversed_edges` counts
    them, and a surface that is closed and consistent everywhere it has area
    reads as neither.

    Parameters
    ----------
    points : (n, 3) array_like
        Vertex coordinates.
    triangles : (m, 3) array_like of int
        Vertex indices.
    precision : int, default 6
        Decimal places the coordinates are welded to, as in :func:`weld`.

    Returns
    -------
    points : (n, 3) ndarray of float64
        The vertices, exactly as they came: same values, same order, same
        length (the array given, when it was float64).
    triangles : (k, 3) ndarray of int64
        The faces that survived, ``k <= m``, in the order they came, still
        indexing the original vertices.

    See Also
    --------
    split_touching_edges, weld, edge_defects

    Notes
    -----
    Coincidence is judged on welded indices and reported on the caller's, so
    a vertex list is never reordered or renumbered (:func:`weld` sorts).
    Vertices left unused by a dropped face stay where they are: every
    measure that cares welds for itself.

    A face is degenerate when two of its corners weld to one vertex; three
    distinct but collinear corners stay. Faces on the same set of three
    welded vertices, either way round, are twins. How many copies of a
    twin group to keep is worked out on the surface, not predicted: every
    twin starts out dropped, and each pass gives back the first input copy
    of every waiting group that has an edge used by exactly one face of the
    surface as it stands (a boundary the mesh did not have). Passes repeat
    until one gives nothing back, so there are at most as many as groups.

    That drops a zero-thickness flap whole (its edges are its own alone or
    already carried by the surface it lies against), keeps one copy of a
    wall recorded twice, and heals a doubled patch several faces wide from
    the rim inwards: the rim comes back on the first pass, and each ring
    leaves the next one's edges half-supported for the pass after.
    Scoring each group in isolation instead would drop the middle of the
    patch and tear a hole.

    Examples
    --------
    A unit cube with its bottom recorded twice and a degenerate sliver:
    the sliver goes, one copy of the bottom stays.

    >>> import numpy as np
    >>> from geoml_math.geometry import drop_degenerate_faces
    >>> pts = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0],
    ...                 [0, 0, 1], [1, 0, 1], [1, 1, 1], [0, 1, 1]], float)
    >>> tri = np.array([[0, 2, 1], [0, 3, 2], [4, 5, 6], [4, 6, 7],
    ...                 [0, 1, 5], [0, 5, 4], [2, 3, 7], [2, 7, 6],
    ...                 [1, 2, 6], [1, 6, 5], [3, 0, 4], [3, 4, 7]])
    >>> extra = np.array([[0, 1, 2], [0, 2, 3], [4, 4, 5]])
    >>> p, t = drop_degenerate_faces(pts, np.vstack([tri, extra]))
    >>> p is pts, len(t), bool((t == tri).all())
    (True, 12, True)

    A fin, two copies of a triangle hanging off the cube's edge (0, 1),
    bounds nothing and goes whole:

    >>> pts_fin = np.vstack([pts, [[0.5, -1, 0]]])
    >>> fin = np.array([[0, 1, 8], [1, 0, 8]])
    >>> len(drop_degenerate_faces(pts_fin, np.vstack([tri, fin]))[1])
    12
    """
    precision = _check_precision(precision)
    pts, tri = as_mesh(points, triangles)
    m = tri.shape[0]
    if m == 0:
        return pts, tri.copy()
    group, first = weld_groups(pts, precision)
    n_welded = first.shape[0]
    welded = group[tri]
    table = edge_table(welded, n_welded)
    half_edge = table.edge.reshape(m, 3)

    good = np.flatnonzero(~_degenerate(welded))
    twin_of, twin_count = _twin_groups(welded[good], half_edge[good], n_welded)
    is_twin = twin_count[twin_of] > 1

    alive = np.zeros(m, dtype=bool)
    alive[good[~is_twin]] = True
    # First input copy of each twin group: ``good`` ascends, so writing in
    # reverse leaves the earliest index in each slot.
    first_copy = np.empty(twin_count.shape[0], dtype=INDEX)
    first_copy[twin_of[::-1]] = good[::-1]
    waiting = first_copy[twin_count > 1]

    count = np.bincount(half_edge[alive].reshape(-1), minlength=table.edge_count.size)
    while waiting.size:
        back = (count[half_edge[waiting]] == 1).any(axis=1)
        if not back.any():
            break
        given = waiting[back]
        alive[given] = True
        np.add.at(count, half_edge[given].reshape(-1), 1)
        waiting = waiting[~back]
    return pts, tri[alive]


def _edge_pairs(points, welded, table, candidates):
    """Pair the four triangles around each candidate edge across inside wedges.

    Parameters
    ----------
    points : (g, 3) ndarray of float64
        Welded vertex coordinates.
    welded : (m, 3) ndarray of int64
        Welded triangles.
    table : EdgeTable
        The edge table of ``welded``.
    candidates : (c,) ndarray of int64
        Edge ids shared by exactly four half-edges.

    Returns
    -------
    split : (s,) ndarray of int64
        The candidate edges that alternate and are split.
    pairs : (s, 2, 2) ndarray of int64
        For each split edge, two pairs of half-edge ids that stay joined.
    """
    is_cand = np.zeros(table.edge_count.size, dtype=bool)
    is_cand[candidates] = True
    hs = np.flatnonzero(is_cand[table.edge])
    hs = hs[np.argsort(table.edge[hs], kind="stable")].reshape(-1, 4)
    edge_id = table.edge[hs[:, 0]]
    tri = hs // 3
    slot = hs % 3
    lo, hi = table.vertices[edge_id, 0], table.vertices[edge_id, 1]
    third = welded[tri, (slot + 2) % 3]

    # Four distinct, non-degenerate triangles on a proper edge.
    st = np.sort(tri, axis=1)
    ok = (st[:, 1:] != st[:, :-1]).all(axis=1) & (lo != hi)
    ok &= ((third != lo[:, None]) & (third != hi[:, None])).all(axis=1)

    # Angle of each triangle about the edge axis, run from lo to hi.
    a = points[lo]
    axis = points[hi] - a
    length = np.linalg.norm(axis, axis=1)
    ok &= length > 0
    axis = axis / np.where(length > 0, length, 1.0)[:, None]
    d = points[third] - a[:, None, :]
    u = d - np.einsum("ekc,ec->ek", d, axis)[:, :, None] * axis[:, None, :]
    unorm = np.linalg.norm(u, axis=2)
    scale = np.maximum(np.abs(a).max(axis=1), np.abs(points[third]).max(axis=(1, 2)))
    ok &= (unorm > _ANGLE_ULPS * np.finfo(FLOAT).eps * (scale + length)[:, None]).all(
        axis=1
    )
    x = u[:, 0] / np.where(unorm[:, 0] > 0, unorm[:, 0], 1.0)[:, None]
    y = np.cross(axis, x)
    theta = np.arctan2(np.einsum("ekc,ec->ek", u, y), np.einsum("ekc,ec->ek", u, x))
    # Sort around the edge; the third vertex breaks exact ties so that the
    # order does not depend on the triangles' order.
    order = np.lexsort((third, theta), axis=1)
    hs = np.take_along_axis(hs, order, axis=1)
    fwd = table.forward[hs]
    ok &= (fwd[:, 1:] != fwd[:, :-1]).all(axis=1)

    # A triangle walking lo -> hi faces toward increasing angle, so the
    # wedge from a backward triangle to the next (counter-clockwise) one
    # lies behind both: inside.  Pair across it.
    hs, fwd, edge_id = hs[ok], fwd[ok], edge_id[ok]
    start = np.where(fwd[:, 0], 1, 0)  # position of the first backward one
    rows = np.arange(hs.shape[0])[:, None]
    pos = (start[:, None] + np.arange(4)[None, :]) % 4
    cyc = hs[rows, pos]
    pairs = np.stack([cyc[:, [0, 1]], cyc[:, [2, 3]]], axis=1)
    return edge_id, pairs


def split_touching_edges(points, triangles, precision=DEFAULT_PRECISION):
    """Splits every edge where two pieces of a surface touch.

    A surface touching itself along a line (a level set meeting its own
    closing cap edge-on, two bodies meeting along an edge) comes out welded
    as an edge four triangles share. It is neither closed nor consistently
    wound in any reading, and no repair of the winding settles it. Around
    such an edge the four triangles alternate in the direction they walk it
    and bound two wedges of inside between two of outside; each triangle is
    paired with its neighbour across an inside wedge, and each vertex of the
    edge gets a copy for every piece that meets there, so the pieces touch
    rather than share.

    Parameters
    ----------
    points : (n, 3) array_like
        Vertex coordinates.
    triangles : (m, 3) array_like of int
        Vertex indices, consistently wound where the pieces are.
    precision : int, default 6
        Decimal places the coordinates are welded to, as in :func:`weld`.

    Returns
    -------
    points : (g + c, 3) ndarray of float64
        The very array given where nothing needs splitting. Otherwise the
        ``g`` welded vertices (as :func:`weld` returns them) followed by
        ``c`` copies, in ascending order of the welded vertex they copy. A
        copy sits exactly on its original; moving the pieces apart is the
        caller's business.
    triangles : (m, 3) ndarray of int64
        The very array given where nothing needs splitting; otherwise the
        triangles, in their order, indexing the new points.

    See Also
    --------
    drop_degenerate_faces, weld, components

    Notes
    -----
    An edge shared by some other number of triangles, or by four that do
    not alternate, is left as it is, and so is an edge whose triangles give
    no direction to sort by (a third corner on the edge's line).

    The four triangles are sorted around the edge by the angle of their
    third corner. With the right-hand rule giving each triangle's outward
    side, the wedge from a triangle walking the edge backwards (high to low
    welded index) to the next one counter-clockwise is inside both: those
    two are paired. A body wound inward is read the other way round, as the
    winding says: two such cubes sharing an edge pair each triangle with the
    other cube's, the fan at each end of the edge is then one piece, and
    nothing is copied. Wind bodies outward first.

    At each vertex of a split edge the triangles meeting there fall into
    pieces: two are in one piece when they share an edge through the vertex
    that is not split, or are paired across a split one. The piece holding
    the lowest-indexed triangle keeps the welded vertex and each other
    piece gets a copy; copies of one vertex are numbered in the order of
    their pieces' lowest triangle. Vertices on no split edge are never
    copied, so bodies touching at a single vertex only stay as they are.

    Examples
    --------
    Two unit cubes sharing the edge x = y = 1: 14 welded vertices, and each
    end of the shared edge is copied once.

    >>> import numpy as np
    >>> from geoml_math.geometry import split_touching_edges
    >>> pts = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0],
    ...                 [0, 0, 1], [1, 0, 1], [1, 1, 1], [0, 1, 1]], float)
    >>> tri = np.array([[0, 2, 1], [0, 3, 2], [4, 5, 6], [4, 6, 7],
    ...                 [0, 1, 5], [0, 5, 4], [2, 3, 7], [2, 7, 6],
    ...                 [1, 2, 6], [1, 6, 5], [3, 0, 4], [3, 4, 7]])
    >>> p, t = split_touching_edges(np.vstack([pts, pts + [1, 1, 0]]),
    ...                             np.vstack([tri, tri + 8]))
    >>> p.shape, p[14:].tolist()
    ((16, 3), [[1.0, 1.0, 0.0], [1.0, 1.0, 1.0]])
    >>> len(np.intersect1d(t[:12], t[12:]))
    0

    One cube alone has nothing to split and comes back as given:

    >>> out = split_touching_edges(pts, tri)
    >>> out[0] is pts and out[1] is tri
    True
    """
    precision = _check_precision(precision)
    pts, tri = as_mesh(points, triangles)
    given = (
        points if isinstance(points, np.ndarray) else pts,
        triangles if isinstance(triangles, np.ndarray) else tri,
    )
    m = tri.shape[0]
    if m == 0:
        return given
    group, first = weld_groups(pts, precision)
    n_welded = first.shape[0]
    wpts = pts[first]
    welded = group[tri]
    table = edge_table(welded, n_welded)
    candidates = np.flatnonzero(table.edge_count == 4)
    if candidates.size == 0:
        return given
    split, pairs = _edge_pairs(wpts, welded, table, candidates)
    if split.size == 0:
        return given

    # Corners at the vertices of split edges, and the links that join them
    # into pieces: across every shared edge through such a vertex that is not
    # split, and across each pair of a split one.
    at = np.zeros(n_welded, dtype=bool)
    at[table.vertices[split].reshape(-1)] = True
    src = welded.reshape(-1)
    dst = np.roll(welded, -1, axis=1).reshape(-1)
    n_half = src.size
    h = np.flatnonzero(at[src] | at[dst])
    t3 = 3 * (h // 3)
    node_src = h
    node_dst = t3 + (h % 3 + 1) % 3
    fwd = table.forward[h]
    low_node = np.full(n_half, -1, dtype=INDEX)
    high_node = np.full(n_half, -1, dtype=INDEX)
    low_node[h] = np.where(fwd, node_src, node_dst)
    high_node[h] = np.where(fwd, node_dst, node_src)

    is_split = np.zeros(table.edge_count.size, dtype=bool)
    is_split[split] = True
    keep = h[~is_split[table.edge[h]]]
    keep = keep[np.argsort(table.edge[keep], kind="stable")]
    same = table.edge[keep[1:]] == table.edge[keep[:-1]]
    chain_a, chain_b = keep[:-1][same], keep[1:][same]
    pair_a = pairs[:, :, 0].reshape(-1)
    pair_b = pairs[:, :, 1].reshape(-1)
    ha = np.concatenate([chain_a, pair_a])
    hb = np.concatenate([chain_b, pair_b])
    loop = h[src[h] == dst[h]]  # a degenerate half-edge joins its own ends
    link_a = np.concatenate([low_node[ha], high_node[ha], loop])
    link_b = np.concatenate(
        [low_node[hb], high_node[hb], 3 * (loop // 3) + (loop % 3 + 1) % 3]
    )

    # Pieces: connected corners.  Only corners at marked vertices take part.
    corners = np.flatnonzero(at[src])
    la = np.searchsorted(corners, link_a)
    lb = np.searchsorted(corners, link_b)
    inside = (la < corners.size) & (lb < corners.size)
    inside[inside] &= (corners[la[inside]] == link_a[inside]) & (
        corners[lb[inside]] == link_b[inside]
    )
    la, lb = la[inside], lb[inside]
    k = corners.size
    graph = coo_matrix((np.ones(la.size, dtype=np.int8), (la, lb)), shape=(k, k))
    n_piece, piece = connected_components(graph, directed=False)
    vertex = src[corners]
    piece_vertex = np.empty(n_piece, dtype=INDEX)
    piece_vertex[piece] = vertex
    piece_first = np.full(n_piece, m, dtype=INDEX)
    np.minimum.at(piece_first, piece, corners // 3)

    order = np.lexsort((piece_first, piece_vertex))
    sv = piece_vertex[order]
    is_copy = np.ones(n_piece, dtype=bool)
    is_copy[0] = False
    is_copy[1:] = sv[1:] == sv[:-1]
    if not is_copy.any():
        return given
    new_index = np.empty(n_piece, dtype=INDEX)
    new_index[order] = np.where(
        is_copy, n_welded + np.cumsum(is_copy, dtype=INDEX) - 1, sv
    )
    out_tri = welded.copy()
    out_tri.reshape(-1)[corners] = new_index[piece]
    out_pts = np.concatenate([wpts, wpts[sv[is_copy]]])
    return out_pts, out_tri
