"""Vertex stars that project one to one onto a coordinate plane (private).

The triangles around a vertex ``v`` (its star) can be settled together: when
a coordinate plane holds a projection of the star in which its triangles
are wedges at ``v`` going once around it (a flat, untangled umbrella), two
triangles sharing ``v`` meet only in what they share.  Every decision is a
sign already certified per triangle or a comparison of coordinates, so it is
exact.

Why it holds.  Drop axis ``k``.  A triangle whose normal has a certainly
nonzero ``k`` component projects one to one onto a triangle: at its corner
``v``, a wedge from a start ray to an end ray, counter-clockwise, under a
half turn.  Let every edge at ``v`` have exactly two triangles, their
projections on the two sides of the edge's line.  Then each neighbour of
``v`` ends one wedge and starts the next (the one across the edge), so the
wedges close up in cycles, and the number of wedges whose half-open sector
holds a fixed direction is their total number of turns.  One turn means one
cycle whose rays strictly increase in angle once around: the rays are
distinct, two wedges next to each other share exactly their edge's ray, and
two others only ``v``.  The projections of two triangles of the star then
meet only in the projection of what they share, and the projection is one
to one on each, so the triangles meet only there.  For the direction along
the first kept axis, a wedge's sector holds it iff its start lies at or
below ``v`` and its end strictly above in the second kept axis: comparisons
only.

A vertex on the boundary of the surface or on a non-manifold edge, whose
star is folded, goes around twice, or has a triangle seen edge-on (or no
certified sign) in each of the three axes, is not settled: its pairs go to
the full test.  Each vertex is tried in the projection axis of one of its
triangles first, and in the two others where that fails.
"""

from __future__ import annotations

import numpy as np

__all__ = ["flat_stars"]

_EPS = 2.0**-53
_O2_BOUND = (3.0 + 16.0 * _EPS) * _EPS  # Shewchuk's ccwerrboundA
# The axis one and two places on: _NEXT[0][k] = (k + 1) % 3, _NEXT[1][k] = (k + 2) % 3.
_NEXT = np.array([[1, 2, 0], [2, 0, 1]])


def flat_stars(
    points: np.ndarray,
    triangles: np.ndarray,
    cross: np.ndarray,
    perms: np.ndarray,
    axis: np.ndarray,
) -> np.ndarray:
    """(n,) bool: the vertex's star projects one to one (module docstring).

    Parameters
    ----------
    points : (n, 3) ndarray of float64
        Centred coordinates.
    triangles : (m, 3) ndarray of int64
        Welded triangles, every one with area (none repeats a vertex).
    cross : (m, 3) ndarray of float64
        ``(p1 - p0) x (p2 - p0)`` of each triangle, as ``triangle_cross``.
    perms : (m, 3) ndarray of float64
        The rounding permanents of its components (``|u_y v_z| + |u_z v_y|``,
        ...): a component beyond ``ccwerrboundA`` times its permanent has the
        sign computed.
    axis : (m,) ndarray of int
        A projection axis per triangle; each vertex is tried first in the
        axis of one of its triangles.

    Returns
    -------
    flat : (n,) ndarray of bool
        Two triangles sharing a vertex marked True meet only in the vertices
        they share.

    Examples
    --------
    A square of four triangles around its centre (4): only the centre has a
    closed star.

    >>> import numpy as np
    >>> p = np.array([[0, 0, 0], [2, 0, 0], [2, 2, 0], [0, 2, 0], [1, 1, 0]], float)
    >>> t = np.array([[0, 1, 4], [1, 2, 4], [2, 3, 4], [3, 0, 4]])
    >>> c = np.cross(p[t[:, 1]] - p[t[:, 0]], p[t[:, 2]] - p[t[:, 0]])
    >>> flat_stars(p, t, c, np.abs(c), np.full(4, 2)).tolist()
    [False, False, False, False, True]
    """
    n, m = points.shape[0], triangles.shape[0]
    nb = max(1, (n - 1).bit_length())
    if m == 0 or 2 * nb + 7 > 63:  # nothing, or too many vertices to pack
        return np.zeros(n, dtype=bool)
    sign = np.sign(cross).astype(np.int8)
    sign[np.abs(cross) <= _O2_BOUND * perms] = 0  # not certainly nonzero
    ends, bad = _edge_ends(triangles, sign, nb, n)
    first = np.zeros(n, dtype=np.int64)
    for c in range(3):
        first[triangles[:, c]] = axis
    star = _Star(points, triangles, sign.reshape(-1))
    tried = star.fails(first, ends, None) & ~bad
    for turn in (1, 2):  # the other two axes, where the first fails
        if not tried.any():
            break
        retry = _select(ends, tried)
        tried &= star.fails(np.take(_NEXT[turn - 1], first), retry, tried)
    return ~(bad | tried)


def _edge_ends(triangles, sign, nb, n):
    """The ends of the edges with exactly two triangles, as records
    ``(vertex, codes 1, codes 2, same)`` (both ends of each edge; the two
    triangles' sign codes, 2 bits an axis; ``same``: they run the edge the
    same way), and the vertices on any other edge.

    One sort of one key per half-edge, ``low, high, backward, codes``
    packed: the keys group each edge's half-edges and carry all the test
    needs of their triangles.
    """
    codes = np.zeros(triangles.shape[0], dtype=np.int64)
    for k in range(3):
        codes |= ((sign[:, k] > 0) | ((sign[:, k] < 0) << 1)).astype(np.int64) << 2 * k
    keys = []
    for c in range(3):
        a, b = triangles[:, c], triangles[:, (c + 1) % 3]
        low, high = np.minimum(a, b), np.maximum(a, b)
        key = low << (nb + 7)
        key |= high << 7
        key |= (low != a).astype(np.int64) << 6
        key |= codes
        keys.append(key)
    key = np.concatenate(keys)
    key.sort()
    edge = key >> 7
    new = np.ones(key.size + 1, dtype=bool)
    np.not_equal(edge[1:], edge[:-1], out=new[1:-1])
    start = np.flatnonzero(new)
    length = np.diff(start)
    two = start[:-1][length == 2]
    k1, k2 = np.take(key, two), np.take(key, two + 1)
    same = ((k1 ^ k2) & 64) == 0
    k1 &= 63
    k2 &= 63
    e = np.take(edge, two)
    ends = (
        np.concatenate([e >> nb, e & ((1 << nb) - 1)]),
        np.concatenate([k1, k1]),
        np.concatenate([k2, k2]),
        np.concatenate([same, same]),
    )
    bad = np.zeros(n, dtype=bool)
    other = edge[np.repeat(length != 2, length)]
    bad[other >> nb] = True
    bad[other & ((1 << nb) - 1)] = True
    return ends, bad


def _select(ends, vertices):
    """The edge-end records at the given vertices ((n,) bool)."""
    keep = np.flatnonzero(vertices[ends[0]])
    return tuple(np.take(x, keep) for x in ends)


class _Star:
    """The per-vertex tests of one projection axis per vertex."""

    def __init__(self, points, triangles, sign):
        self.flat_points = points.reshape(-1)
        self.triangles = triangles
        self.sign = sign
        self.n = points.shape[0]

    def fails(self, vertex_axis, ends, only):
        """(n,) bool: the star is not shown flat in ``vertex_axis`` (n,),
        from the edge-end records ``ends`` and the wedges at the vertices
        ``only`` ((n,) bool, None for all)."""
        n, sign = self.n, self.sign
        x, c1, c2, same = ends
        k2 = 2 * np.take(vertex_axis, x)
        c1, c2 = (c1 >> k2) & 3, (c2 >> k2) & 3
        # The two triangles lie on the two sides of the edge's line.
        wrong = (c1 == c2) == same
        wrong |= c1 == 0
        wrong |= c2 == 0
        bad = np.zeros(n, dtype=bool)
        bad[x[wrong]] = True
        turns = np.zeros(n, dtype=np.int64)
        every = np.arange(self.triangles.shape[0], dtype=np.int64)
        for c in range(3):
            if only is None:
                rows, tri = every, self.triangles
            else:
                rows = np.flatnonzero(only[self.triangles[:, c]])
                tri = np.take(self.triangles, rows, axis=0)
            v, u, w = tri[:, c], tri[:, (c + 1) % 3], tri[:, (c + 2) % 3]
            k = np.take(vertex_axis, v)
            ccw = np.take(sign, 3 * rows + k) > 0
            y = np.take(_NEXT[1], k)  # the second kept axis
            yv = np.take(self.flat_points, 3 * v + y)
            held = np.take(self.flat_points, 3 * np.where(ccw, u, w) + y) <= yv
            held &= np.take(self.flat_points, 3 * np.where(ccw, w, u) + y) > yv
            turns += np.bincount(v[held], minlength=n)
        bad |= turns != 1
        return bad


def star_ids(triangles, flat) -> np.ndarray:
    """(3, m) int32 (int64 past 2**31 corners): each corner's vertex where
    its star is flat, else a number of its own below zero (so two corners
    match only on a shared vertex with a flat star); see
    :func:`share_a_flat_star`."""
    small = triangles.size < 2**31 and flat.shape[0] < 2**31
    dtype = np.int32 if small else np.int64  # half the bytes to gather
    ids = np.where(
        np.take(flat, triangles),
        triangles.astype(dtype),
        -1 - np.arange(triangles.size, dtype=dtype).reshape(triangles.shape),
    )
    return np.ascontiguousarray(ids.T)


def share_a_flat_star(ids, i, j) -> np.ndarray:
    """(k,) bool: triangles ``i`` and ``j`` share a vertex whose star is flat,
    so they meet only in what they share (``ids`` from :func:`star_ids`)."""
    a = [np.take(ids[c], i) for c in range(3)]
    out = np.zeros(i.shape[0], dtype=bool)
    for c in range(3):
        b = np.take(ids[c], j)
        out |= a[0] == b
        out |= a[1] == b
        out |= a[2] == b
    return out
