"""Per-triangle kernels: fans, edges, areas, volumes, pieces (private).

The one home of the small passes over a triangulation's corners that the
geometry, the adapters, the CLI report and the plots all make.  Arrays in,
arrays out, NumPy and SciPy only; nothing here validates (callers pass
``(m, 3)`` int64 triangles already checked) and nothing welds (pass welded
triangles where coincident vertices should count as one).

Half-edge ``3 t + k`` of triangle ``t`` runs from corner ``k`` to corner
``(k + 1) % 3``: ``(t0, t1)``, ``(t1, t2)``, ``(t2, t0)``.
"""

from __future__ import annotations

from collections.abc import Callable

import numpy as np

from geoml_math._numeric import FLOAT, INDEX
from geoml_math._typing import ArrayLike

__all__ = [
    "fan_rows",
    "fan_faces",
    "half_edges",
    "edge_keys",
    "half_edge_keys",
    "HALF_EDGE_PACK_LIMIT",
    "degenerate_triangles",
    "triangle_cross",
    "vertex_cross_sums",
    "triangle_areas",
    "volume_determinants",
    "pieces",
    "linked_components",
    "used_vertices",
]

# ---------------------------------------------------------------------------
# Fans
# ---------------------------------------------------------------------------


def fan_rows(counts: ArrayLike) -> np.ndarray:
    """Positions of the fan triangles of faces given by their corner counts.

    Parameters
    ----------
    counts : (f,) array_like of int
        The number of corners of each face; the faces' corners lie one after
        another in one flat array.

    Returns
    -------
    rows : (t, 3) ndarray of int64
        Positions in that flat array of each triangle's corners, face by
        face: the face ``a b c d ...`` gives ``(a, b, c), (a, c, d), ...``,
        ``max(count - 2, 0)`` triangles per face (none for a face of fewer
        than three corners).

    Examples
    --------
    >>> fan_rows([4, 3]).tolist()
    [[0, 1, 2], [0, 2, 3], [4, 5, 6]]
    """
    counts = np.asarray(counts, dtype=INDEX)
    starts = np.cumsum(counts) - counts  # each face's first corner
    if counts.size and (counts == counts[0]).all():
        k = int(counts[0])
        step = np.arange(1, k - 1)
        rows = np.empty((len(counts), max(k - 2, 0), 3), dtype=INDEX)
        rows[:, :, 0] = starts[:, None]
        rows[:, :, 1] = starts[:, None] + step
        rows[:, :, 2] = starts[:, None] + step + 1
        return rows.reshape(-1, 3)
    fans = np.maximum(counts - 2, 0)
    face = np.repeat(np.arange(len(counts), dtype=INDEX), fans)
    step = np.arange(face.size, dtype=INDEX) - np.repeat(np.cumsum(fans) - fans, fans)
    step += 1
    first = starts[face]
    return np.column_stack([first, first + step, first + step + 1])


def fan_faces(counts: ArrayLike) -> np.ndarray:
    """The face each triangle of :func:`fan_rows` (same ``counts``) comes from.

    Examples
    --------
    >>> fan_faces([4, 2, 3]).tolist()
    [0, 0, 2]
    """
    counts = np.asarray(counts, dtype=INDEX)
    return np.repeat(np.arange(len(counts), dtype=INDEX), np.maximum(counts - 2, 0))


# ---------------------------------------------------------------------------
# Edges
# ---------------------------------------------------------------------------


def half_edges(triangles: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Source and destination of the ``3 m`` half-edges, in half-edge order.

    Examples
    --------
    >>> src, dst = half_edges(np.array([[0, 1, 2]]))
    >>> src.tolist(), dst.tolist()
    ([0, 1, 2], [1, 2, 0])
    """
    return triangles.reshape(-1), np.roll(triangles, -1, axis=1).reshape(-1)


#: Most vertices for which a directed half-edge key (:func:`half_edge_keys`)
#: ``(low * n + high) * 2 + backward`` fits in a signed 64-bit integer.
HALF_EDGE_PACK_LIMIT = 2_147_483_647

# Most vertices for which an undirected key ``low * n + high`` fits.
_EDGE_PACK_LIMIT = 3_000_000_000


def edge_keys(src: np.ndarray, dst: np.ndarray, n_vertices: int) -> np.ndarray:
    """One int64 key per *undirected* edge ``(src, dst)``: ``low * n + high``.

    Both directions of an edge get the same key; ``key // n`` and ``key % n``
    give back its ends, lower first.

    Raises
    ------
    ValueError
        Past 3e9 vertices, where the keys would overflow.

    Examples
    --------
    >>> edge_keys(np.array([0, 2]), np.array([2, 0]), 3).tolist()
    [2, 2]
    """
    if n_vertices > _EDGE_PACK_LIMIT:  # pragma: no cover - keys would overflow
        raise ValueError(f"{n_vertices} welded vertices are too many to pack edge keys")
    return np.minimum(src, dst) * n_vertices + np.maximum(src, dst)


_KEY_CHUNK = 1 << 13  # triangles per block of half_edge_keys


def half_edge_keys(triangles: np.ndarray, n_vertices: int) -> np.ndarray | None:
    """One int64 key per *directed* half-edge: ``(low * n + high) * 2 + backward``.

    Sorting the keys groups the half-edges by undirected edge (``key >> 1``)
    and, within it, by direction (forward, ``low`` to ``high``, first; a
    degenerate half-edge ``(a, a)`` counts as forward).  None when
    ``n_vertices`` exceeds :data:`HALF_EDGE_PACK_LIMIT`.  Built in
    cache-sized blocks of triangles.

    Examples
    --------
    >>> half_edge_keys(np.array([[0, 1, 2]]), 3).tolist()
    [2, 10, 5]
    """
    if n_vertices > HALF_EDGE_PACK_LIMIT:
        return None
    m = triangles.shape[0]
    key = np.empty(3 * m, dtype=INDEX)
    out = key.reshape(m, 3)
    n2 = 2 * n_vertices
    for s in range(0, m, _KEY_CHUNK):
        e = min(m, s + _KEY_CHUNK)
        # One contiguous row per corner: the arithmetic runs on contiguous
        # vectors, not on strided columns (faster than np.roll of the block).
        corner = triangles[s:e].T.copy()
        for j in range(3):
            src, dst = corner[j], corner[(j + 1) % 3]
            k = np.minimum(src, dst)
            backward = k != src
            k *= n2
            high = np.maximum(src, dst)
            high <<= 1
            high |= backward
            k += high
            out[s:e, j] = k
    return key


def used_vertices(triangles: np.ndarray, n_vertices: int) -> np.ndarray:
    """Ascending indices of the vertices the triangles use: ``np.unique`` of
    them by counting, not sorting.

    Examples
    --------
    >>> used_vertices(np.array([[4, 1, 2], [2, 1, 4]]), 6).tolist()
    [1, 2, 4]
    """
    return np.flatnonzero(np.bincount(triangles.reshape(-1), minlength=n_vertices))


def degenerate_triangles(triangles: np.ndarray) -> np.ndarray:
    """(m,) bool: two corners of the triangle on one vertex index.

    Examples
    --------
    >>> degenerate_triangles(np.array([[0, 1, 2], [3, 4, 3]])).tolist()
    [False, True]
    """
    a, b, c = triangles[:, 0], triangles[:, 1], triangles[:, 2]
    return (a == b) | (b == c) | (c == a)


# ---------------------------------------------------------------------------
# Areas and volumes
# ---------------------------------------------------------------------------

_CROSS_CHUNK = 1 << 14  # triangles per block of triangle_cross
# Triangles per block of vertex_cross_sums: its block's products, corners and
# sums' rows stay in cache (8k beat 16k by some 10% on the loaded 1e5 bench).
_SUM_CHUNK = 1 << 13


def triangle_cross(points: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    """(m, 3) cross products ``(p1 - p0) x (p2 - p0)``: twice the area vector.

    The differences are taken first, so mine-grid coordinates cost no
    accuracy; the products are those of ``np.cross``, term for term.
    Computed in cache-sized blocks of triangles (about twice as fast as whole
    arrays at 1e6 triangles).

    Examples
    --------
    >>> pts = np.array([[0, 0, 0], [2, 0, 0], [0, 3, 0]], float)
    >>> triangle_cross(pts, np.array([[0, 1, 2]])).tolist()
    [[0.0, 0.0, 6.0]]
    """
    rows = _point_rows(points)
    m = triangles.shape[0]
    out = np.empty((m, 3), dtype=FLOAT)
    scratch = _Scratch(min(m, _CROSS_CHUNK))
    for s in range(0, m, _CROSS_CHUNK):
        e = min(m, s + _CROSS_CHUNK)
        _cross_block(rows, triangles[s:e], out[s:e], scratch)
    return out


def vertex_cross_sums(points: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    """(n, 3) sum of :func:`triangle_cross` over each vertex's corners.

    Vertex ``i`` gets ``cross[t]`` once for every corner of triangle ``t``
    on ``i``, added in triangle order (the sums of the vertex-by-triangle
    incidence product, bit for bit); a vertex no triangle uses gets zeros.

    The triangles MUST be checked (every index in ``0 .. n - 1``): the
    blocks go straight to SciPy's compiled CSC product, which does not
    bound-check.  Each block's cross products are summed while still in
    cache, so neither the ``(m, 3)`` products nor a ``3 m`` incidence
    matrix is ever built (where SciPy lacks that kernel, they are).

    Examples
    --------
    >>> pts = np.array([[0, 0, 0], [2, 0, 0], [0, 3, 0], [9, 9, 9]], float)
    >>> vertex_cross_sums(pts, np.array([[0, 1, 2], [0, 2, 1]])).tolist()[0]
    [0.0, 0.0, 0.0]
    >>> vertex_cross_sums(pts, np.array([[0, 1, 2]]))[:, 2].tolist()
    [6.0, 6.0, 6.0, 0.0]
    """
    n, m = points.shape[0], triangles.shape[0]
    matvecs = _csc_matvecs()
    if matvecs is None:  # tests force this path too
        return _incidence_sums(triangle_cross(points, triangles), triangles, n)
    rows = _point_rows(points)
    tri = np.ascontiguousarray(triangles, dtype=INDEX)
    sums = np.zeros((n, 3), dtype=FLOAT)
    k = min(m, _SUM_CHUNK)
    # One block's incidence: column j holds its triangle's three corners.
    ones = np.ones(3 * k, dtype=FLOAT)
    starts = np.arange(0, 3 * k + 1, 3, dtype=INDEX)
    cross = np.empty((k, 3), dtype=FLOAT)
    scratch = _Scratch(k)
    flat = sums.reshape(-1)
    for s in range(0, m, _SUM_CHUNK):
        e = min(m, s + _SUM_CHUNK)
        j = e - s
        t = tri[s:e]
        _cross_block(rows, t, cross[:j], scratch)
        # sums += incidence(t) @ cross, accumulated in place.
        matvecs(
            n,
            j,
            3,
            starts[: j + 1],
            t.reshape(-1),
            ones[: 3 * j],
            cross[:j].reshape(-1),
            flat,
        )
    return sums


def _csc_matvecs() -> Callable[..., None] | None:
    """SciPy's ``csc_matvecs(n_row, n_col, n_vecs, Ap, Ai, Ax, Xx, Yx)``
    (``Yx += A @ Xx``, no checks), or None where this SciPy has none."""
    try:
        from scipy.sparse._sparsetools import csc_matvecs
    except ImportError:  # pragma: no cover - a SciPy that moved it
        return None
    return csc_matvecs


def _incidence_sums(cross: np.ndarray, triangles: np.ndarray, n: int) -> np.ndarray:
    """:func:`vertex_cross_sums` through SciPy's public sparse product."""
    from scipy.sparse import csc_matrix

    m = triangles.shape[0]
    # 32-bit indices when they fit, as SciPy would store them anyway.
    idx = np.int32 if max(n, 3 * m + 1) < 2**31 else INDEX
    incidence = csc_matrix(
        (
            np.ones(3 * m, dtype=FLOAT),
            triangles.reshape(-1).astype(idx),
            np.arange(0, 3 * m + 1, 3, dtype=idx),
        ),
        shape=(n, m),
    )
    return np.asarray(incidence @ cross, dtype=FLOAT)


def _cross_block(
    rows: np.ndarray, t: np.ndarray, out: np.ndarray, scratch: _Scratch
) -> None:
    """``out[:] = triangle_cross`` of the block ``t`` of triangles, with
    ``scratch`` the block-sized buffers (no temporaries per product)."""
    k = t.shape[0]
    corner = scratch.corner[:, :k]
    # One contiguous row of indices per corner: np.take of the points runs
    # twice as fast on contiguous indices as on the strided column t[:, j].
    np.copyto(corner, t.T)
    tmp = scratch.tmp[:k]
    p0 = _gather(rows, corner[0])
    u = _gather(rows, corner[1])
    u -= p0
    v = _gather(rows, corner[2])
    v -= p0
    np.multiply(u[:, 1], v[:, 2], out=out[:, 0])
    np.multiply(u[:, 2], v[:, 1], out=tmp)
    out[:, 0] -= tmp
    np.multiply(u[:, 2], v[:, 0], out=out[:, 1])
    np.multiply(u[:, 0], v[:, 2], out=tmp)
    out[:, 1] -= tmp
    np.multiply(u[:, 0], v[:, 1], out=out[:, 2])
    np.multiply(u[:, 1], v[:, 0], out=tmp)
    out[:, 2] -= tmp


class _Scratch:
    """Buffers for :func:`_cross_block` on blocks of up to ``k`` triangles."""

    def __init__(self, k: int) -> None:
        self.corner = np.empty((3, k), dtype=INDEX)
        self.tmp = np.empty(k, dtype=FLOAT)


def _point_rows(points: np.ndarray) -> np.ndarray:
    """(n,) one opaque 24-byte item per row of ``(n, 3)`` float64 ``points``.

    ``np.take`` of these rows copies one item per index, about twice as fast
    as ``np.take(points, index, axis=0)``; :func:`_gather` views the result
    as coordinates again.  A view when ``points`` is C-contiguous float64.
    """
    points = np.ascontiguousarray(points, dtype=FLOAT)
    return points.view(np.dtype((np.void, 3 * np.dtype(FLOAT).itemsize))).reshape(-1)


def _gather(rows: np.ndarray, index: np.ndarray) -> np.ndarray:
    """``points[index]`` as a fresh (k, 3) float64 array, from :func:`_point_rows`."""
    return np.take(rows, index).view(FLOAT).reshape(-1, 3)


def triangle_areas(points: np.ndarray, triangles: np.ndarray) -> np.ndarray:
    """(m,) float64 area of each triangle: half the length of its cross product.

    Examples
    --------
    >>> pts = np.array([[0, 0, 0], [2, 0, 0], [0, 3, 0]], float)
    >>> triangle_areas(pts, np.array([[0, 1, 2], [0, 0, 1]])).tolist()
    [3.0, 0.0]
    """
    cross = triangle_cross(points, triangles)
    return 0.5 * np.sqrt(np.einsum("ij,ij->i", cross, cross))


def volume_determinants(
    points: np.ndarray, triangles: np.ndarray, centre: np.ndarray
) -> np.ndarray:
    """(m,) ``a . (b x c)`` of each triangle's corners taken from ``centre``.

    Six times the signed volume of the tetrahedron each triangle forms with
    ``centre``; over a closed surface they add up to six times what it
    encloses, positive when the triangles face outwards.  Take ``centre``
    near the points (their mean, say): at mine-grid coordinates the
    tetrahedra on the origin are vast and cancel down to the answer within
    rounding.  ``centre`` is one ``(3,)`` point, or ``(m, 3)``: one per
    triangle (each piece of a surface on its own centre, say).

    Examples
    --------
    >>> pts = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], float)
    >>> volume_determinants(pts, np.array([[1, 2, 3]]), pts[0]).tolist()
    [1.0]
    """
    centre = np.asarray(centre, dtype=FLOAT)
    if centre.ndim == 1 and points.shape[0] <= triangles.size:  # few points
        centred = points - centre
        a, b, c = (np.take(centred, triangles[:, k], axis=0) for k in range(3))
    else:  # the same differences, taken corner by corner
        a, b, c = (np.take(points, triangles[:, k], axis=0) - centre for k in range(3))
    return np.einsum("ij,ij->i", a, np.cross(b, c))


# ---------------------------------------------------------------------------
# Pieces
# ---------------------------------------------------------------------------


def pieces(triangles: np.ndarray, n_vertices: int) -> tuple[int, np.ndarray]:
    """Triangles connected through shared vertex indices.

    Parameters
    ----------
    triangles : (m, 3) ndarray of int64
        Vertex indices, each below ``n_vertices`` (welded, where coincident
        vertices should join pieces).
    n_vertices : int
        The number of vertices the indices address.

    Returns
    -------
    count : int
        The number of pieces; a vertex no triangle uses is none.
    labels : (m,) ndarray of int64
        One piece number per triangle, ``0 .. count - 1``, in the order of
        each piece's first triangle.

    Examples
    --------
    >>> count, labels = pieces(np.array([[5, 6, 7], [0, 1, 2], [0, 3, 4]]), 9)
    >>> count, labels.tolist()
    (2, [0, 1, 1])
    """
    m = triangles.shape[0]
    if m == 0:
        return 0, np.zeros(0, dtype=INDEX)
    if m <= _FEW_TRIANGLES:
        label = _few_pieces(triangles)
    else:
        from scipy.sparse import coo_matrix
        from scipy.sparse.csgraph import connected_components

        # Vertex graph with edges (t0, t1) and (t0, t2): a triangle's corners
        # share a component, and so do triangles sharing a vertex.
        rows = np.concatenate([triangles[:, 0], triangles[:, 0]])
        cols = np.concatenate([triangles[:, 1], triangles[:, 2]])
        if n_vertices < 2**31:
            rows = rows.astype(np.int32)
            cols = cols.astype(np.int32)
        graph = coo_matrix(
            (np.ones(rows.size, dtype=np.int8), (rows, cols)),
            shape=(n_vertices, n_vertices),
        ).tocsr()
        _, vertex_label = connected_components(graph, directed=False)
        label = vertex_label[triangles[:, 0]].astype(INDEX, copy=False)
    # Number the pieces in order of their first triangle.
    count = int(label.max()) + 1
    first = np.empty(count, dtype=INDEX)
    first[label[::-1]] = np.arange(m - 1, -1, -1, dtype=INDEX)
    used = np.zeros(count, dtype=bool)
    used[label] = True
    firsts = first[used]
    ids = np.flatnonzero(used)
    rank = np.full(count, -1, dtype=INDEX)
    rank[ids[np.argsort(firsts, kind="stable")]] = np.arange(ids.size, dtype=INDEX)
    return int(ids.size), rank[label]


#: Up to this many triangles, :func:`pieces` joins them without SciPy's
#: graph (whose set-up costs more than the work).
_FEW_TRIANGLES = 256


def _few_pieces(triangles: np.ndarray) -> np.ndarray:
    """(m,) int64: a component id per triangle (any numbering), by hooking
    each triangle's corners onto their least root and jumping pointers until
    nothing moves (labels every component with its least vertex)."""
    used, local = np.unique(triangles, return_inverse=True)
    local = local.reshape(-1, 3)
    parent = np.arange(used.size, dtype=INDEX)
    while True:
        root = parent[local]
        low = root.min(axis=1)
        before = parent.copy()
        np.minimum.at(parent, root.reshape(-1), np.repeat(low, 3))
        while True:  # pointer jumping: every vertex onto its root
            up = parent[parent]
            if (up == parent).all():
                break
            parent = up
        if (parent == before).all():
            return parent[local[:, 0]]


def linked_components(a: np.ndarray, b: np.ndarray, n: int) -> tuple[int, np.ndarray]:
    """Connected components of the undirected graph on ``n`` nodes with edges
    ``(a[i], b[i])``: ``(count, label)`` as SciPy's ``connected_components``.

    Examples
    --------
    >>> count, label = linked_components(np.array([0, 3]), np.array([1, 2]), 5)
    >>> count, label.tolist()
    (3, [0, 0, 1, 1, 2])
    """
    from scipy.sparse import coo_matrix
    from scipy.sparse.csgraph import connected_components

    graph = coo_matrix((np.ones(a.size, dtype=np.int8), (a, b)), shape=(n, n))
    return connected_components(graph, directed=False)
