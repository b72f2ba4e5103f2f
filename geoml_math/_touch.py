"""Pairs of triangles whose boxes only touch, settled by their corners (private).

When the bounding boxes of two triangles overlap in a single value along an
axis (one box's high face on the other's low face), the triangles can meet
only there: a point of a triangle at its box's extreme along an axis is a
mix of the corners at that extreme alone.  So a common point is a mix of
the corners of each triangle that lie on every touching face of its box
(the barycentric weights of a triangle with area are unique).  Where one
of those sets is empty, the two cannot meet; where both are single corners,
they meet at most in one point that is a corner of both (equal coordinates
are one welded vertex); where one is a single corner of both triangles,
they meet at most in that shared vertex.  Coordinates are only compared, so
this is exact.  It settles the neighbours of regular grids (terrain models,
marching cubes), whose boxes touch along the grid planes.
"""

from __future__ import annotations

import numpy as np

__all__ = ["boxes_and_faces", "touch_apart"]


_BLOCK = 1 << 14  # triangles per block of boxes_and_faces (in cache)


def boxes_and_faces(
    corners: np.ndarray,
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The triangles' boxes and the corners on each face of them.

    Parameters
    ----------
    corners : (m, 3, 3) ndarray of float64

    Returns
    -------
    lo, hi : (3, m) ndarray of float64
        The corners' least and greatest coordinates along each axis.
    faces : (m,) ndarray of int32
        Bit ``6 a + c`` says corner ``c`` lies on the high face along axis
        ``a``, bit ``6 a + 3 + c`` on the low face.

    Examples
    --------
    >>> lo, hi, faces = boxes_and_faces(np.array([[[0.0, 0, 0], [1, 0, 0], [1, 1, 0]]]))
    >>> lo[:, 0].tolist(), hi[:, 0].tolist()
    ([0.0, 0.0, 0.0], [1.0, 1.0, 0.0])
    >>> f = int(faces[0])
    >>> f & 7, (f >> 3) & 7  # along x: corners 1 and 2 high, corner 0 low
    (6, 1)
    """
    m = corners.shape[0]
    lo, hi = np.empty((3, m)), np.empty((3, m))
    faces = np.zeros(m, dtype=np.int32)
    for s in range(0, m, _BLOCK):
        e = min(m, s + _BLOCK)
        f = faces[s:e]
        for a in range(3):
            x = [np.ascontiguousarray(corners[s:e, c, a]) for c in range(3)]
            low, high = lo[a, s:e], hi[a, s:e]
            np.minimum(x[0], x[1], out=low)
            np.minimum(low, x[2], out=low)
            np.maximum(x[0], x[1], out=high)
            np.maximum(high, x[2], out=high)
            for c in range(3):
                f |= (x[c] == high).view(np.int8).astype(np.int32) << (6 * a + c)
                f |= (x[c] == low).view(np.int8).astype(np.int32) << (6 * a + 3 + c)
    return lo, hi, faces


def touch_apart(
    lo: np.ndarray,
    hi: np.ndarray,
    faces: np.ndarray,
    triangles: np.ndarray,
    i: np.ndarray,
    j: np.ndarray,
) -> np.ndarray:
    """(k,) bool: the boxes of ``i`` and ``j`` (which overlap) only touch
    where the triangles cannot meet other than in a shared vertex (module
    docstring).

    Parameters
    ----------
    lo, hi : (3, m) ndarray of float64
        Boxes.
    faces : (m,) ndarray of int32
        From :func:`boxes_and_faces`.
    triangles : (m, 3) ndarray of int64
        Welded vertex indices (equal coordinates, equal index).
    i, j : (k,) ndarray of int64
        Pairs whose boxes overlap (closed).
    """
    fi, fj = np.take(faces, i), np.take(faces, j)
    on_i = np.full(i.shape[0], 7, dtype=np.int32)
    on_j = on_i.copy()
    for a in range(3):
        touch = np.take(hi[a], i) == np.take(lo[a], j)
        on_i &= np.where(touch, fi >> (6 * a), 7)
        on_j &= np.where(touch, fj >> (6 * a + 3), 7)
        touch = np.take(lo[a], i) == np.take(hi[a], j)
        on_i &= np.where(touch, fi >> (6 * a + 3), 7)
        on_j &= np.where(touch, fj >> (6 * a), 7)
    on_i &= 7
    on_j &= 7
    one_i = (on_i & (on_i - 1)) == 0  # at most one corner
    one_j = (on_j & (on_j - 1)) == 0
    out = one_i & one_j
    out |= on_i == 0
    out |= on_j == 0
    flat = triangles.reshape(-1)
    for one, bits, t, other in ((one_i, on_i, i, j), (one_j, on_j, j, i)):
        rows = np.flatnonzero(one & ~out)
        if rows.size:
            c = np.take(bits, rows) >> 1  # the corner: bit 1, 2, 4 -> 0, 1, 2
            c -= c >> 1
            v = np.take(flat, 3 * np.take(t, rows) + c)
            o = np.take(triangles, np.take(other, rows), axis=0)
            out[rows] = (v == o[:, 0]) | (v == o[:, 1]) | (v == o[:, 2])
    return out
