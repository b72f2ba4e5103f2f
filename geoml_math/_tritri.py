"""Exact-sign predicates and the triangle-triangle crossing test (private).

Arrays in, arrays out, NumPy only.  Every decision is the sign of an
orientation determinant (``orient3d``, or ``orient2d`` in a coordinate
plane), so the answer is the exact answer for the float64 coordinates given:
each sign is computed in floating point and certified by Shewchuk's static
error bound [Shewchuk1997]_ (``|det| > bound``); the few rows the bound
cannot certify (points on or within rounding of a plane or line: touching,
coplanar neighbours) are recomputed exactly with Python integers, each row's
coordinates scaled by one power of two.  The bounds assume no underflow
(coordinates centred in metres never come near 1e-150).

The crossing test works on pairs of triangles that are already known to have
nonzero area (their three projected orientations, decided exactly, are not
all zero) and share ``k`` vertex indices (0 to 3), and reduces every case to
closed segment-triangle tests:

* no shared vertex: they meet iff an edge of one meets the other (in a
  plane, the boundary of one convex set meets the other unless one holds the
  other, whose boundary then meets the first);
* one shared vertex ``v``: they meet elsewhere than ``v`` iff the edge
  opposite ``v`` in one meets the other (the extreme points of the
  intersection other than ``v`` lie on those edges);
* a shared edge ``ab``: two planes through ``ab`` meet only on its line, so
  they meet elsewhere iff they are coplanar and their third corners lie on
  the same side of ``ab``;
* three shared vertices: the same triangle twice, which overlaps everywhere.
"""

from __future__ import annotations

import numpy as np

__all__ = [
    "orient2d",
    "orient3d",
    "triangle_frames",
    "pairs_cross",
    "may_cross",
]

_EPS = 2.0**-53
_O3_BOUND = (7.0 + 56.0 * _EPS) * _EPS  # Shewchuk's o3derrboundA
_O2_BOUND = (3.0 + 16.0 * _EPS) * _EPS  # Shewchuk's ccwerrboundA


# ---------------------------------------------------------------------------
# Exact fallbacks
# ---------------------------------------------------------------------------


def _integers(rows: np.ndarray) -> np.ndarray:
    """(k, c) float64 -> (k, c) object array of Python ints, each row scaled
    by one power of two (so every sign of a homogeneous polynomial of the
    row's entries is kept)."""
    mant, expo = np.frexp(rows)
    mant = (mant * 2.0**53).astype(np.int64)
    expo = expo.astype(np.int64) - 53
    shift = expo - expo.min(axis=1, keepdims=True)
    out = np.empty(rows.size, dtype=object)
    out[:] = [
        m << s
        for m, s in zip(mant.ravel().tolist(), shift.ravel().tolist(), strict=True)
    ]
    return out.reshape(rows.shape)


def _sign(x: np.ndarray) -> np.ndarray:
    return ((x > 0).astype(np.int8) - (x < 0).astype(np.int8)).astype(np.int8)


def _int_signs(det) -> np.ndarray:
    return np.array([(x > 0) - (x < 0) for x in det.tolist()], dtype=np.int8)


def _orient3d_exact(a, b, c, d) -> np.ndarray:
    q = _integers(np.concatenate([a, b, c, d], axis=1))
    ad, bd, cd = q[:, 0:3] - q[:, 9:12], q[:, 3:6] - q[:, 9:12], q[:, 6:9] - q[:, 9:12]
    det = (
        ad[:, 0] * (bd[:, 1] * cd[:, 2] - bd[:, 2] * cd[:, 1])
        + ad[:, 1] * (bd[:, 2] * cd[:, 0] - bd[:, 0] * cd[:, 2])
        + ad[:, 2] * (bd[:, 0] * cd[:, 1] - bd[:, 1] * cd[:, 0])
    )
    return _int_signs(det)


def _orient2d_exact(a, b, c) -> np.ndarray:
    q = _integers(np.concatenate([a, b, c], axis=1))
    ac, bc = q[:, 0:2] - q[:, 4:6], q[:, 2:4] - q[:, 4:6]
    return _int_signs(ac[:, 0] * bc[:, 1] - ac[:, 1] * bc[:, 0])


# ---------------------------------------------------------------------------
# Filtered predicates
# ---------------------------------------------------------------------------


def _certified(det, bound, exact) -> np.ndarray:
    """Signs of ``det`` where ``|det| > bound`` (or the bound is 0, when every
    product is exactly 0); ``exact(rows)`` for the others."""
    out = _sign(det)
    unsure = np.abs(det) <= bound
    unsure &= bound > 0
    if unsure.any():
        rows = np.flatnonzero(unsure)
        out[rows] = exact(rows)
    return out


def orient3d(a: np.ndarray, b: np.ndarray, c: np.ndarray, d: np.ndarray) -> np.ndarray:
    """(k,) int8 exact sign of ``det[a - d; b - d; c - d]`` for (k, 3) rows.

    Positive when ``d`` sees ``a, b, c`` clockwise, i.e. ``d`` lies below the
    plane of the counter-clockwise ``a, b, c`` (Shewchuk's convention).

    Examples
    --------
    >>> o, x, y, z = np.eye(4, 3, -1)[[0, 1, 2, 3]]
    >>> orient3d(x[None], y[None], z[None], o[None]).tolist()
    [1]
    """
    ad, bd, cd = a - d, b - d, c - d
    bc, cb = bd[:, 0] * cd[:, 1], cd[:, 0] * bd[:, 1]
    ca, ac = cd[:, 0] * ad[:, 1], ad[:, 0] * cd[:, 1]
    ab, ba = ad[:, 0] * bd[:, 1], bd[:, 0] * ad[:, 1]
    det = ad[:, 2] * (bc - cb) + bd[:, 2] * (ca - ac) + cd[:, 2] * (ab - ba)
    perm = (
        (np.abs(bc) + np.abs(cb)) * np.abs(ad[:, 2])
        + (np.abs(ca) + np.abs(ac)) * np.abs(bd[:, 2])
        + (np.abs(ab) + np.abs(ba)) * np.abs(cd[:, 2])
    )
    return _certified(
        det, _O3_BOUND * perm, lambda r: _orient3d_exact(a[r], b[r], c[r], d[r])
    )


def orient2d(a: np.ndarray, b: np.ndarray, c: np.ndarray) -> np.ndarray:
    """(k,) int8 exact sign of ``det[a - c; b - c]`` for (k, 2) rows:
    positive when ``a, b, c`` turn counter-clockwise.

    Examples
    --------
    >>> orient2d(np.array([[0.0, 0]]), np.array([[1.0, 0]]), np.array([[0, 1.0]]))
    array([1], dtype=int8)
    """
    left = (a[:, 0] - c[:, 0]) * (b[:, 1] - c[:, 1])
    right = (a[:, 1] - c[:, 1]) * (b[:, 0] - c[:, 0])
    bound = _O2_BOUND * (np.abs(left) + np.abs(right))
    return _certified(left - right, bound, lambda r: _orient2d_exact(a[r], b[r], c[r]))


# ---------------------------------------------------------------------------
# Triangles
# ---------------------------------------------------------------------------


def _keep(k):
    """The two coordinates kept when axis ``k`` is dropped (cyclic order, so
    the projected orientation is the sign of the normal's ``k`` component)."""
    return (k + 1) % 3, (k + 2) % 3


_FRAME_CHUNK = 1 << 14  # triangles per block of triangle_frames (in cache)


def triangle_frames(corners: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """What every pair test needs of each triangle, and which have no area.

    Parameters
    ----------
    corners : (m, 3, 3) ndarray of float64
        Each triangle's corners, centred.

    Returns
    -------
    frames : (m, 7) ndarray of float64
        The cross product ``(p1 - p0) x (p2 - p0)`` (the products of
        ``np.cross`` term for term, as ``_triangles.triangle_cross``), the
        permanents bounding its components' rounding (``|u_y v_z| +
        |u_z v_y|``, ...) and the dropped axis of the projection the
        triangle is tested in: one where its orientation is certainly not
        zero (the largest such component).
    flat : (m,) ndarray of bool
        The triangle's three projected orientations are all exactly zero: its
        corners are collinear or coincide (no area).

    Examples
    --------
    >>> c = np.array([[[0.0, 0, 0], [2, 0, 0], [0, 3, 0]],
    ...               [[0.0, 0, 0], [1, 1, 1], [2, 2, 2]]])
    >>> frames, flat = triangle_frames(c)
    >>> frames[0].tolist(), flat.tolist()
    ([0.0, 0.0, 6.0, 0.0, 0.0, 6.0, 2.0], [False, True])
    """
    m = corners.shape[0]
    frames = np.empty((m, 7))
    for s in range(0, m, _FRAME_CHUNK):
        e = min(m, s + _FRAME_CHUNK)
        c = corners[s:e]
        u = c[:, 1] - c[:, 0]
        v = c[:, 2] - c[:, 0]
        f = frames[s:e]
        for k in range(3):
            i, j = _keep(k)
            left, right = u[:, i] * v[:, j], u[:, j] * v[:, i]
            np.subtract(left, right, out=f[:, k])
            np.abs(left, out=left)
            np.abs(right, out=right)
            np.add(left, right, out=f[:, 3 + k])
        # A component within its bound is not known to be nonzero.
        size = np.abs(f[:, :3])
        size[size <= _O2_BOUND * f[:, 3:6]] = 0.0
        f[:, 6] = np.argmax(size, axis=1)
        f[:, 6][size.max(axis=1) == 0] = -1.0
    unsure = np.flatnonzero(frames[:, 6] < 0)
    flat = np.zeros(m, dtype=bool)
    if unsure.size:  # no component certified: decide them exactly
        c = corners[unsure]
        exact = np.stack(
            [
                _orient2d_exact(*(c[:, q][:, _keep(k)] for q in (1, 2, 0)))
                for k in range(3)
            ],
            axis=1,
        )
        flat[unsure] = (exact == 0).all(axis=1)
        frames[unsure, 6] = np.argmax(exact != 0, axis=1)
    return frames, flat


def _sides(a, fa, b, on) -> np.ndarray:
    """(k, 3) int8 exact side of each corner of ``b`` (k, 3, 3) from the
    plane of ``a`` (k, 3, 3): the sign of ``(q - a0) . ((a1 - a0) x (a2 - a0))``,
    with the cross product and its permanents ``fa`` (k, 7) from
    :func:`triangle_frames` (Shewchuk's orient3d bound, written by rows).
    Corners known to be on the plane (``on`` (k, 3) bool: shared) are 0."""
    out = np.empty(b.shape[:2], dtype=np.int8)
    for c in range(3):
        w = b[:, c] - a[:, 0]
        det = w[:, 0] * fa[:, 0] + w[:, 1] * fa[:, 1] + w[:, 2] * fa[:, 2]
        np.abs(w, out=w)
        bound = w[:, 0] * fa[:, 3] + w[:, 1] * fa[:, 4] + w[:, 2] * fa[:, 5]
        bound *= _O3_BOUND
        det[on[:, c]] = 0.0
        bound[on[:, c]] = 0.0
        out[:, c] = _certified(
            det,
            bound,
            lambda r, c=c: _orient3d_exact(b[r, c], a[r, 1], a[r, 2], a[r, 0]),
        )
    return out


def _projected(x, axis):
    """(k, 2) the coordinates of the (k, 3) points ``x`` kept when ``axis``
    (k,) is dropped."""
    keep = np.stack([(axis + 1) % 3, (axis + 2) % 3], axis=1)
    return np.take_along_axis(x, keep, axis=1)


def _in_plane(p, q, t, axis) -> np.ndarray:
    """Closed segment ``p q`` (k, 3) meets closed triangle ``t`` (k, 3, 3),
    all in one plane: an end inside, or a proper or touching crossing of an
    edge (a collinear overlap with an edge always shows as one of those: an
    end on the edge, or the edge's end inside the segment, where the other
    edge from that corner is crossed)."""
    c = [_projected(t[:, i], axis) for i in range(3)]
    p2, q2 = _projected(p, axis), _projected(q, axis)
    hit = np.zeros(p.shape[0], dtype=bool)
    for end in (p2, q2):
        s = [orient2d(c[i], c[(i + 1) % 3], end) for i in range(3)]
        hit |= ((s[0] >= 0) & (s[1] >= 0) & (s[2] >= 0)) | (
            (s[0] <= 0) & (s[1] <= 0) & (s[2] <= 0)
        )
    for i in range(3):
        r, s = c[i], c[(i + 1) % 3]
        o1, o2 = orient2d(p2, q2, r), orient2d(p2, q2, s)
        o3, o4 = orient2d(r, s, p2), orient2d(r, s, q2)
        hit |= (o1 * o2 <= 0) & (o3 * o4 <= 0) & ((o1 != 0) | (o2 != 0))
    return hit


def _segments_meet(p, q, sp, sq, t, axis) -> np.ndarray:
    """Closed segment ``p q`` (k, 3) meets closed triangle ``t`` (k, 3, 3),
    given the sides ``sp, sq`` of its ends from the triangle's plane, and the
    triangle's projection ``axis`` for the coplanar case."""
    out = np.zeros(p.shape[0], dtype=bool)
    coplanar = (sp == 0) & (sq == 0)
    cop = np.flatnonzero(coplanar)
    if cop.size:
        out[cop] = _in_plane(p[cop], q[cop], t[cop], axis[cop])
    cut = np.flatnonzero(~coplanar)
    if cut.size:
        pp, qq, tt = p[cut], q[cut], t[cut]
        s = [orient3d(pp, qq, tt[:, i], tt[:, (i + 1) % 3]) for i in range(3)]
        out[cut] = ((s[0] >= 0) & (s[1] >= 0) & (s[2] >= 0)) | (
            (s[0] <= 0) & (s[1] <= 0) & (s[2] <= 0)
        )
    return out


def _edges_meet(a, sa, free_a, b, axis_b) -> np.ndarray:
    """(k,) bool: an edge of ``a`` between two corners it does not share
    (``free_a`` (k, 3) bool) meets triangle ``b``; ``sa`` (k, 3) are the sides
    of ``a``'s corners from ``b``'s plane."""
    out = np.zeros(a.shape[0], dtype=bool)
    for c in range(3):
        d = (c + 1) % 3
        rows = np.flatnonzero(
            free_a[:, c] & free_a[:, d] & (sa[:, c] * sa[:, d] <= 0) & ~out
        )
        if rows.size:
            out[rows] = _segments_meet(
                a[rows, c], a[rows, d], sa[rows, c], sa[rows, d], b[rows], axis_b[rows]
            )
    return out


def _folded(a, b, axis_a, on_a, on_b, sb) -> np.ndarray:
    """Pairs sharing an edge: coplanar, third corners on one side of it."""
    rows = np.arange(a.shape[0])
    ci = np.argmin(on_a, axis=1)  # the corner of a not shared
    cj = np.argmin(on_b, axis=1)
    out = sb[rows, cj] == 0
    live = np.flatnonzero(out)
    if live.size:
        ax, r, c = axis_a[live], live, ci[live]
        pa = _projected(a[r, (c + 1) % 3], ax)
        pb = _projected(a[r, (c + 2) % 3], ax)
        side_c = orient2d(pa, pb, _projected(a[r, c], ax))
        out[live] = side_c == orient2d(pa, pb, _projected(b[r, cj[live]], ax))
    return out


def _plane_table(corners, frames, lo, hi, i):
    """(k, 8) rows of :func:`_separated` for triangles ``i``: the first
    corner, the cross product, the largest of its rounding permanents times
    the error bound, and the box's extents summed (``|dx| + |dy| + |dz|``)."""
    f = np.take(frames, i, axis=0)
    table = np.empty((i.shape[0], 8))
    table[:, 0:3] = np.take(corners, i, axis=0)[:, 0]
    table[:, 3:6] = f[:, :3]
    np.maximum(f[:, 3], f[:, 4], out=table[:, 6])
    np.maximum(table[:, 6], f[:, 5], out=table[:, 6])
    table[:, 6] *= _O3_BOUND
    table[:, 7] = 0.0
    for a in range(3):
        table[:, 7] += np.take(hi[a], i) - np.take(lo[a], i)
    table[:, 7] *= 1.0 + 2.0**-48  # covers the rounding of the extents
    return table


def _separated(corners, gi, gj, j, free):
    """The ``free`` corners of ``j`` it does not share with ``i`` lie all
    certainly on one side of the plane of ``i`` (``gi``, ``gj``: the two
    triangles' :func:`_plane_table` rows).

    The bound is looser than :func:`_sides`' (the largest permanent for
    all three components, and the corner's offset bounded by the two boxes'
    extents, which overlap), so it costs one comparison per corner; a corner
    on the plane, a shared one too, counts on neither side.
    """
    bound = gj[:, 7] + gi[:, 7]
    bound *= gi[:, 6]
    above = np.zeros(j.shape[0], dtype=np.int8)
    below = np.zeros(j.shape[0], dtype=np.int8)
    cj = np.take(corners, j, axis=0)
    for c in range(3):
        w = cj[:, c] - gi[:, 0:3]
        det = w[:, 0] * gi[:, 3]
        det += w[:, 1] * gi[:, 4]
        det += w[:, 2] * gi[:, 5]
        above += det > bound
        det += bound
        below += det < 0
    return (above == free) | (below == free)


def may_cross(
    corners: np.ndarray,
    frames: np.ndarray,
    lo: np.ndarray,
    hi: np.ndarray,
    triangles: np.ndarray,
    i: np.ndarray,
    j: np.ndarray,
) -> np.ndarray:
    """(k,) bool: a cheap certified rejection fails, so the pair needs
    :func:`pairs_cross`.

    A pair cannot cross when the corners of one that it does not share lie
    all strictly on one side of the other's plane: the first then meets that
    plane only in the shared vertices, or not at all.  ``lo, hi`` (3, m) are
    the triangles' boxes.
    """
    ti, tj = np.take(triangles, i, axis=0), np.take(triangles, j, axis=0)
    shared = np.zeros(i.shape[0], dtype=np.int8)
    for a in range(3):
        shared += (
            (ti[:, a] == tj[:, 0]) | (ti[:, a] == tj[:, 1]) | (ti[:, a] == tj[:, 2])
        )
    free = 3 - shared
    gi = _plane_table(corners, frames, lo, hi, i)
    gj = _plane_table(corners, frames, lo, hi, j)
    keep = ~_separated(corners, gi, gj, j, free)
    keep &= free > 0
    rest = np.flatnonzero(keep)
    if rest.size:
        keep[rest] = ~_separated(corners, gj[rest], gi[rest], i[rest], free[rest])
    keep |= free == 0
    return keep


def pairs_cross(
    points: np.ndarray,
    triangles: np.ndarray,
    frames: np.ndarray,
    i: np.ndarray,
    j: np.ndarray,
) -> np.ndarray:
    """(k,) bool: triangles ``i[r]`` and ``j[r]`` cross.

    Parameters
    ----------
    points : (n, 3) ndarray of float64
        Centred coordinates.
    triangles : (m, 3) ndarray of int64
        Welded triangles, none without area (see :func:`triangle_frames`).
    frames : (m, 7) ndarray of float64
        From :func:`triangle_frames`.
    i, j : (k,) ndarray of int64
        Candidate pairs, ``i != j``.

    Returns
    -------
    cross : (k,) ndarray of bool
        They meet somewhere other than the vertices or the edge they share:
        see the module docstring for the cases.
    """
    ti, tj = np.take(triangles, i, axis=0), np.take(triangles, j, axis=0)
    match = ti[:, :, None] == tj[:, None, :]
    on_a = match[:, :, 0] | match[:, :, 1] | match[:, :, 2]
    on_b = match[:, 0] | match[:, 1] | match[:, 2]
    shared = on_a.view(np.int8).sum(axis=1, dtype=np.int8)
    a, b = np.take(points, ti, axis=0), np.take(points, tj, axis=0)
    fa, fb = np.take(frames, i, axis=0), np.take(frames, j, axis=0)
    axis_a, axis_b = fa[:, 6].astype(np.int64), fb[:, 6].astype(np.int64)
    # Shared corners lie on both planes.
    sa, sb = _sides(b, fb, a, on_a), _sides(a, fa, b, on_b)
    out = shared == 3
    edge = np.flatnonzero(shared == 2)
    if edge.size:
        out[edge] = _folded(
            a[edge], b[edge], axis_a[edge], on_a[edge], on_b[edge], sb[edge]
        )
    rest = np.flatnonzero(shared < 2)
    if rest.size:
        a, b, sa, sb, m = a[rest], b[rest], sa[rest], sb[rest], match[rest]
        hit = _edges_meet(a, sa, ~m.any(2), b, axis_b[rest])
        live = np.flatnonzero(~hit)
        hit[live] = _edges_meet(
            b[live], sb[live], ~m[live].any(1), a[live], axis_a[rest][live]
        )
        out[rest] = hit
    return out
