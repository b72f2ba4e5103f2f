"""Repairs of a triangulation: faces that bound nothing, edges that touch.

Both repairs judge coincidence on welded vertices (:func:`weld_groups`, the
one rule every welding function shares) and count edges by sorting packed
integer keys.  Only the sorts they need are paid for: ``np.sort`` of one key
per half-edge to find edges on four triangles, and searches into the small
set of edges that matter, rather than a full edge table (a stable argsort of
every half-edge).  Nothing loops over triangles in Python; the only Python
loop is :func:`drop_degenerate_faces`'s loop over resurrection passes.
"""

from __future__ import annotations

import numpy as np

from geoml_math._numeric import DEFAULT_PRECISION, FLOAT, INDEX
from geoml_math._triangles import (
    degenerate_triangles,
    edge_keys,
    half_edges,
    linked_components,
)
from geoml_math._typing import ArrayLike, FloatArray, IntArray, MeshLike
from geoml_math.adapters._convert import mesh_pair
from geoml_math.geometry._sorting import run_starts
from geoml_math.geometry._weld import check_precision, weld_groups

__all__ = ["drop_degenerate_faces", "split_touching_edges"]

# Third-vertex offsets closer to the edge line than this many units in the
# last place of the coordinates give no direction to sort by.
_ANGLE_ULPS = 64.0

# Most welded vertices for which a face's sorted corners pack into one int64
# key, ``(lo * n + mid) * n + hi``; beyond it the (lo, mid) pairs are ranked
# first (one more sort).
_TRIPLE_KEY_LIMIT = 1_600_000


def _lookup(table: np.ndarray, keys: np.ndarray):
    """Positions of ``keys`` in the sorted unique ``table``, and which hit."""
    pos = np.searchsorted(table, keys)
    if table.size == 0:
        return pos, np.zeros(keys.shape, dtype=bool)
    pos = np.minimum(pos, table.size - 1)
    return pos, table[pos] == keys


def twin_groups(welded: np.ndarray, degenerate: np.ndarray, n_vertices: int):
    """Groups of non-degenerate faces on the same set of three welded vertices.

    Parameters
    ----------
    welded : (m, 3) ndarray of int64
        Welded triangles.
    degenerate : (m,) ndarray of bool
        Faces to leave out of every group.
    n_vertices : int
        Number of welded vertices.

    Returns
    -------
    twin : (m,) ndarray of bool
        Whether the face is non-degenerate and has a twin.
    first : (q,) ndarray of int64
        The first input index of each group of two or more, ascending.
    """
    m = welded.shape[0]
    a, b, c = welded[:, 0], welded[:, 1], welded[:, 2]
    lo = np.minimum(np.minimum(a, b), c)
    hi = np.maximum(np.maximum(a, b), c)
    mid = a + b + c - lo - hi
    if n_vertices <= _TRIPLE_KEY_LIMIT:
        key = (lo * n_vertices + mid) * n_vertices + hi
    else:  # rank the (lo, mid) pairs first so that the key fits in 64 bits
        rank = np.unique(lo * n_vertices + mid, return_inverse=True)[1]
        key = rank.reshape(-1).astype(INDEX) * n_vertices + hi
    # A distinct negative key keeps each degenerate face on its own.
    key[degenerate] = -1 - np.flatnonzero(degenerate)
    order = np.argsort(key)
    sk = key[order]
    same = sk[1:] == sk[:-1]
    in_group = np.zeros(m, dtype=bool)
    in_group[1:] = same
    in_group[:-1] |= same
    twin = np.empty(m, dtype=bool)
    twin[order] = in_group
    if not same.any():
        return twin, np.zeros(0, dtype=INDEX)
    lead = np.empty(m, dtype=bool)  # the first of each run of equal keys
    lead[0] = True
    np.logical_not(same, out=lead[1:])
    first = np.minimum.reduceat(order, np.flatnonzero(lead))[in_group[lead]]
    return twin, np.sort(first)


def drop_degenerate_faces(
    points: ArrayLike | MeshLike,
    triangles: ArrayLike | None = None,
    precision: int = DEFAULT_PRECISION,
) -> tuple[FloatArray, IntArray]:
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
    points : (n, 3) array_like, or a mesh
        Vertex coordinates; or the whole surface (a Trimesh, a PolyData, a
        ``read_dxf`` result, a ``(points, triangles)`` tuple), no triangles.
    triangles : (m, 3) array_like of int, optional
        Vertex indices; left out when ``points`` is a whole mesh.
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
    precision = check_precision(precision)
    pts, tri = mesh_pair(points, triangles)
    if tri.shape[0] == 0:
        return pts, tri.copy()
    return pts, tri[kept_faces(tri, weld_groups(pts, precision))]


def kept_faces(tri: np.ndarray, welding) -> np.ndarray:
    """(m,) bool: the faces :func:`drop_degenerate_faces` keeps, on the
    ``welding`` ``(group, first)`` of :func:`weld_groups` of the points."""
    group, first = welding
    n_welded = first.shape[0]
    welded = group[tri]

    degenerate = degenerate_triangles(welded)
    twin, waiting = twin_groups(welded, degenerate, n_welded)
    alive = ~(degenerate | twin)
    if waiting.size == 0:
        return alive

    # Count, on the surface as it stands, only the edges of waiting faces:
    # only half-edges joining two corners of waiting faces can be among them.
    ws, wd = half_edges(welded[waiting])
    wkey = edge_keys(ws, wd, n_welded).reshape(-1, 3)
    watched = np.unique(wkey)
    mark = np.zeros(n_welded, dtype=bool)
    mark[ws] = True
    marked = mark[welded]
    marked &= np.roll(marked, -1, axis=1)
    marked &= alive[:, None]
    near = np.flatnonzero(marked)
    flat = welded.reshape(-1)
    nkey = edge_keys(flat[near], flat[near - near % 3 + (near + 1) % 3], n_welded)
    pos, hit = _lookup(watched, nkey)
    count = np.bincount(pos[hit], minlength=watched.size)
    edge_of = np.searchsorted(watched, wkey)
    while waiting.size:
        back = (count[edge_of] == 1).any(axis=1)
        if not back.any():
            break
        alive[waiting[back]] = True
        np.add.at(count, edge_of[back].reshape(-1), 1)
        waiting, edge_of = waiting[~back], edge_of[~back]
    return alive


def _edge_pairs(points, welded, hs, lo, hi, forward):
    """Pair the four triangles around each candidate edge across inside wedges.

    Parameters
    ----------
    points : (g, 3) ndarray of float64
        Welded vertex coordinates.
    welded : (m, 3) ndarray of int64
        Welded triangles.
    hs : (c, 4) ndarray of int64
        The four half-edges (``3 t + k`` runs from corner k to corner k + 1
        of triangle t) on each candidate edge.
    lo, hi : (c,) ndarray of int64
        The candidate edges' welded ends, ``lo < hi`` for a proper edge.
    forward : (3 m,) ndarray of bool
        Whether each half-edge runs from its lower to its higher end.

    Returns
    -------
    split : (s,) ndarray of int64
        Rows of ``hs``: the candidate edges that alternate and are split.
    pairs : (s, 2, 2) ndarray of int64
        For each split edge, two pairs of half-edges that stay joined.
    """
    tri = hs // 3
    slot = hs % 3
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
    tol = _ANGLE_ULPS * np.finfo(FLOAT).eps * (scale + length)
    ok &= (unorm > tol[:, None]).all(axis=1)
    x = u[:, 0] / np.where(unorm[:, 0] > 0, unorm[:, 0], 1.0)[:, None]
    y = np.cross(axis, x)
    theta = np.arctan2(np.einsum("ekc,ec->ek", u, y), np.einsum("ekc,ec->ek", u, x))
    # Sort around the edge; the third vertex breaks exact ties so that the
    # order does not depend on the triangles' order.
    order = np.lexsort((third, theta), axis=1)
    hs = np.take_along_axis(hs, order, axis=1)
    # Two triangles at one angle within rounding (coincident faces, e.g. two
    # cubes sharing a face, each with its own copy) give no order: no split.
    ts = np.take_along_axis(theta, order, axis=1)
    slack = tol[:, None] / np.where(unorm > 0, unorm, 1.0)
    slack = np.take_along_axis(slack, order, axis=1)
    gap = np.diff(np.concatenate([ts, ts[:, :1] + 2 * np.pi], axis=1), axis=1)
    ok &= (gap > slack + np.roll(slack, -1, axis=1)).all(axis=1)
    fwd = forward[hs]
    ok &= (fwd[:, 1:] != fwd[:, :-1]).all(axis=1)

    # A triangle walking lo -> hi faces toward increasing angle, so the
    # wedge from a backward triangle to the next (counter-clockwise) one
    # lies behind both: inside.  Pair across it.
    split = np.flatnonzero(ok)
    hs, fwd = hs[split], fwd[split]
    start = np.where(fwd[:, 0], 1, 0)  # position of the first backward one
    rows = np.arange(hs.shape[0])[:, None]
    pos = (start[:, None] + np.arange(4)[None, :]) % 4
    cyc = hs[rows, pos]
    pairs = np.stack([cyc[:, [0, 1]], cyc[:, [2, 3]]], axis=1)
    return split, pairs


def split_touching_edges(
    points: ArrayLike | MeshLike,
    triangles: ArrayLike | None = None,
    precision: int = DEFAULT_PRECISION,
) -> tuple[FloatArray, IntArray]:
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
    points : (n, 3) array_like, or a mesh
        Vertex coordinates; or the whole surface (a Trimesh, a PolyData, a
        ``read_dxf`` result, a ``(points, triangles)`` tuple), no triangles.
    triangles : (m, 3) array_like of int, optional
        Vertex indices, consistently wound where the pieces are; left out
        when ``points`` is a whole mesh.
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
    no direction to sort by (a third corner on the edge's line) or no order
    (two of them at one angle about it, within rounding: coincident faces,
    such as two cubes sharing a face with a copy of it each). So the answer
    never depends on the order of the triangles, but for which piece keeps
    the original vertices.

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
    precision = check_precision(precision)
    pts, tri = mesh_pair(points, triangles)
    given = (
        points if isinstance(points, np.ndarray) else pts,
        triangles if isinstance(triangles, np.ndarray) else tri,
    )
    if tri.shape[0] == 0:
        return given
    out = touching_split(pts, tri, weld_groups(pts, precision))
    return given if out is None else out


def touching_split(pts, tri, welding):
    """:func:`split_touching_edges` of checked arguments on the ``welding``
    ``(group, first)`` of their points; None when nothing is split."""
    group, first = welding
    n_welded = first.shape[0]
    wpts = pts[first]
    welded = group[tri]
    src, dst = half_edges(welded)
    key = edge_keys(src, dst, n_welded)
    candidates, hs = _edges_on_four(src, dst, key, n_welded)
    if candidates.size == 0:
        return None
    lo, hi = candidates // n_welded, candidates % n_welded
    forward = src <= dst
    rows, pairs = _edge_pairs(wpts, welded, hs, lo, hi, forward)
    if rows.size == 0:
        return None
    at = np.zeros(n_welded, dtype=bool)  # the ends of split edges
    at[lo[rows]] = True
    at[hi[rows]] = True
    link_a, link_b = _corner_links(src, dst, key, forward, candidates[rows], pairs, at)
    out = _copy_pieces(welded, wpts, src, at, link_a, link_b)
    return out


def _edges_on_four(src, dst, key, n_welded):
    """The undirected edges on exactly four half-edges, and those half-edges.

    Returns the edges' keys (``edge_keys``, ascending) and, one row per
    edge, its four half-edges (``hs``, None when there are no such edges).
    """
    sk = np.sort(key)
    starts = np.flatnonzero(run_starts(sk))
    size = np.diff(np.append(starts, sk.size))
    candidates = sk[starts[size == 4]]
    if candidates.size == 0:
        return candidates, None
    mark = np.zeros(n_welded, dtype=bool)
    mark[candidates // n_welded] = True
    near = np.flatnonzero(mark[np.minimum(src, dst)])
    pos, hit = _lookup(candidates, key[near])
    hs = near[hit]
    return candidates, hs[np.argsort(pos[hit], kind="stable")].reshape(-1, 4)


def _corner_links(src, dst, key, forward, split, pairs, at):
    """Pairs of corners (``3 t + k``) that are in one piece at the ends ``at``
    of the split edges (keys ``split``, half-edge ``pairs`` as _edge_pairs
    gives them).

    The half-edges through those ends join their corners along every shared
    edge there that is not split, across each pair of a split one, and
    along a degenerate half-edge.
    """
    h = np.flatnonzero(at[src] | at[dst])
    node_src = h
    node_dst = 3 * (h // 3) + (h % 3 + 1) % 3
    low = np.where(forward[h], node_src, node_dst)  # corner at the lower end
    high = np.where(forward[h], node_dst, node_src)
    hkey = key[h]
    _, on_split = _lookup(split, hkey)
    kept = np.flatnonzero(~on_split)
    kept = kept[np.argsort(hkey[kept], kind="stable")]
    same = hkey[kept[1:]] == hkey[kept[:-1]]
    ha = np.concatenate([kept[:-1][same], np.searchsorted(h, pairs[:, :, 0].ravel())])
    hb = np.concatenate([kept[1:][same], np.searchsorted(h, pairs[:, :, 1].ravel())])
    loop = np.flatnonzero(src[h] == dst[h])  # a degenerate half-edge
    link_a = np.concatenate([low[ha], high[ha], node_src[loop]])
    link_b = np.concatenate([low[hb], high[hb], node_dst[loop]])
    return link_a, link_b


def _copy_pieces(welded, wpts, src, at, link_a, link_b):
    """split_touching_edges' output from the corner links, or None when every
    vertex at the ends ``at`` is in one piece (nothing to copy)."""
    m, n_welded = welded.shape[0], wpts.shape[0]
    # Pieces: connected corners.  Only corners at marked vertices take part.
    corners = np.flatnonzero(at[src])
    la = np.searchsorted(corners, link_a)
    lb = np.searchsorted(corners, link_b)
    inside = (la < corners.size) & (lb < corners.size)
    inside[inside] &= (corners[la[inside]] == link_a[inside]) & (
        corners[lb[inside]] == link_b[inside]
    )
    la, lb = la[inside], lb[inside]
    n_piece, piece = linked_components(la, lb, corners.size)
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
        return None
    new_index = np.empty(n_piece, dtype=INDEX)
    new_index[order] = np.where(
        is_copy, n_welded + np.cumsum(is_copy, dtype=INDEX) - 1, sv
    )
    out_tri = welded.copy()
    out_tri.reshape(-1)[corners] = new_index[piece]
    out_pts = np.concatenate([wpts, wpts[sv[is_copy]]])
    return out_pts, out_tri
