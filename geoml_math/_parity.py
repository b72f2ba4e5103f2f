"""Exact crossing parity of one ray per location (private).

A location is inside a closed surface when a ray from it crosses the
surface an odd number of times.  Here every ray runs in one fixed direction,
``RAY``, tilted off the axes and the diagonals (so a lattice of locations,
or a mesh built on one, does not line its rays up with edges: a soup whose
copies of a vertex sit a nanometre apart has cracks along its edges that an
axis-aligned ray through an edge would slip through).  The points are
turned into a frame whose third axis is ``RAY`` (elementwise, so equal
points stay equal), and there a crossing is a triangle whose shadow on the
first two axes holds the location and which lies beyond it: two exact
orientation signs (``_tritri``'s ``orient2d`` and ``orient3d``, certified by
Shewchuk's error bound, exact with Python integers past it).  A location
exactly on the line of an edge's shadow, or on a vertex's, is moved by the
symbolic perturbation ``(u + e, v + e**2)`` (simulation of simplicity): the
tie goes the way the perturbed location goes, the same for every triangle
on that edge, so the perturbed ray is a generic one and its parity is exact
for the turned coordinates.  A triangle seen edge-on has no shadow: the
perturbed ray never meets it.  Only a location within the turn's rounding
(about 1e-16 of the coordinates) of the surface may go either way.

The triangles' shadow boxes are binned on a grid over the locations' box
and each location is tested against the triangles of its cell only: a few
vectorized passes over the triangles plus a handful of tests per location,
no tree to build.  That is what makes it the cheap engine for a few
thousand locations on a large body, where building Embree's scene (a Python
loop over the vertices and triangles in embreex) costs more than all the
casts.
"""

from __future__ import annotations

import numpy as np

from geoml_math._numeric import INDEX
from geoml_math._tritri import orient2d, orient3d

__all__ = ["RAY", "exact_parity", "candidate_pairs"]


def _frame(direction) -> np.ndarray:
    """(3, 3) orthonormal rows, the last one ``direction``."""
    w = np.asarray(direction, dtype=float)
    w = w / np.linalg.norm(w)
    u = np.cross(w, [1.0, 0.0, 0.0])
    u /= np.linalg.norm(u)
    return np.array([u, np.cross(w, u), w])


#: The direction every ray runs in: some 20 degrees off the vertical (a
#: steep ray crosses a flat-lying body's few layers), near no axis, diagonal
#: or simple lattice direction.
RAY = np.array([0.2214539, -0.3029813, 0.9269088]) / np.linalg.norm(
    [0.2214539, -0.3029813, 0.9269088]
)
_TURN = _frame(RAY)


def _turned(xyz: np.ndarray) -> np.ndarray:
    """``xyz`` in the frame of ``_TURN``, row by row with elementwise
    products and sums (no BLAS, whose kernels may round equal rows
    differently by their place in the array)."""
    out = np.empty(xyz.shape, dtype=np.float64)
    x, y, z = xyz[:, 0], xyz[:, 1], xyz[:, 2]
    for j in range(3):
        r = _TURN[j]
        np.multiply(x, r[0], out=out[:, j])
        out[:, j] += y * r[1]
        out[:, j] += z * r[2]
    return out


#: Triangles per grid cell aimed at: cells about the size of a triangle's
#: shadow, so a triangle spans a few cells and a location meets a few
#: triangles per layer of the surface above and below it.
_TRIANGLES_PER_CELL = 2.0

#: Most candidate pairs per location (beyond four per triangle) before
#: :func:`candidate_pairs` gives up: triangles far larger than the cells (a
#: few huge faces among many small ones) over many locations.  A closed body
#: gives a few per layer of surface above and below a location; the limit
#: bounds the pairs' memory (16 bytes each).
ENTRY_LIMIT = 32


def _cell_index(v: np.ndarray, origin: float, width: float, cells: int) -> np.ndarray:
    """Cell of each coordinate, -1 before the grid and ``cells`` past it.

    Monotone in ``v``, so a shadow's cells bracket those of every location
    in it.
    """
    i = np.floor((v - origin) / width)
    np.clip(i, -1, cells, out=i)
    return i.astype(INDEX)


def _low_high(columns: list[np.ndarray]) -> tuple[np.ndarray, np.ndarray]:
    a, b, c = columns
    return np.minimum(np.minimum(a, b), c), np.maximum(np.maximum(a, b), c)


def _grid(xy: np.ndarray, m: int) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """``(origin, widths, counts)`` of a grid over the locations' box with
    about one cell per ``_TRIANGLES_PER_CELL`` triangles."""
    # Column by column: NumPy's min(axis=0) of (k, 2) is many times slower.
    qlo = np.array([xy[:, 0].min(), xy[:, 1].min()])
    qhi = np.array([xy[:, 0].max(), xy[:, 1].max()])
    span = qhi - qlo
    cells = max(1.0, m / _TRIANGLES_PER_CELL)
    area = float(span[0] * span[1])
    if area > 0:
        side = np.sqrt(area / cells)
        counts = np.minimum(np.ceil(span / side), 4096.0)
    else:  # every location on one line (or point) of the plane
        counts = np.where(span > 0, min(cells, 2.0**20), 1.0)
    counts = np.maximum(counts, 1.0).astype(INDEX)
    widths = np.where(span > 0, span / counts, 1.0)
    return qlo, widths, counts


def candidate_pairs(
    vertex_xy: np.ndarray, triangles: np.ndarray, xy: np.ndarray
) -> tuple[np.ndarray, np.ndarray] | None:
    """``(triangle, location)`` pairs sharing a grid cell: a superset of the
    pairs whose triangle's shadow box holds the location.

    A grid over the locations' box; the cells a triangle's shadow box spans
    are counted for locations with a summed-area table, so a triangle over
    no location costs a few array operations and is dropped before any pair
    is made.

    Parameters
    ----------
    vertex_xy : (n, 2) ndarray of float64
    triangles : (m, 3) ndarray of int64
    xy : (k, 2) ndarray of float64
        The locations.

    Returns
    -------
    triangle, location : (p,) ndarray of int64, or None
        None when the triangles span so many cells that the pairs would
        pass ``ENTRY_LIMIT`` per location.
    """
    m, k = triangles.shape[0], xy.shape[0]
    if m == 0 or k == 0:
        empty = np.zeros(0, dtype=INDEX)
        return empty, empty
    origin, widths, (nx, ny) = _grid(xy, m)
    nx, ny = int(nx), int(ny)
    # Cells padded by one on each side (index -1 and n), where no location is.
    vx = _cell_index(vertex_xy[:, 0], origin[0], widths[0], nx) + 1
    vy = _cell_index(vertex_xy[:, 1], origin[1], widths[1], ny) + 1
    # Columnwise: np.min(axis=1) over rows of three is several times slower.
    corners = triangles.T
    x0, x1 = _low_high([np.take(vx, c) for c in corners])
    y0, y1 = _low_high([np.take(vy, c) for c in corners])
    qx = np.minimum(_cell_index(xy[:, 0], origin[0], widths[0], nx), nx - 1) + 1
    qy = np.minimum(_cell_index(xy[:, 1], origin[1], widths[1], ny), ny - 1) + 1
    width = nx + 2
    qcell = qy * width + qx
    in_cell = np.bincount(qcell, minlength=width * (ny + 2))
    table = np.zeros((ny + 3, width + 1), dtype=INDEX)
    np.cumsum(in_cell.reshape(ny + 2, width), axis=0, out=table[1:, 1:])
    np.cumsum(table[1:, 1:], axis=1, out=table[1:, 1:])
    flat = table.reshape(-1)
    row = width + 1
    found = (
        flat[(y1 + 1) * row + x1 + 1]
        - flat[y0 * row + x1 + 1]
        - flat[(y1 + 1) * row + x0]
        + flat[y0 * row + x0]
    )
    keep = np.flatnonzero(found)
    if int(found[keep].sum()) > ENTRY_LIMIT * k + 4 * m:
        return None
    x0, y0 = x0[keep], y0[keep]
    across = x1[keep] - x0 + 1
    per = across * (y1[keep] - y0 + 1)
    total = int(per.sum())
    # One entry per (triangle, cell its box spans), then one pair per
    # location in that cell.
    entry = np.repeat(np.arange(keep.size, dtype=INDEX), per)
    step = np.arange(total, dtype=INDEX) - np.repeat(np.cumsum(per) - per, per)
    span = across[entry]
    cell = (y0[entry] + step // span) * width + x0[entry] + step % span
    n = in_cell[cell]
    order = np.argsort(qcell, kind="stable")
    start = np.cumsum(in_cell) - in_cell
    pairs = int(n.sum())
    offset = np.arange(pairs, dtype=INDEX) - np.repeat(np.cumsum(n) - n, n)
    location = order[np.repeat(start[cell], n) + offset]
    return keep[np.repeat(entry, n)], location


def _edge_signs(a: np.ndarray, b: np.ndarray, q: np.ndarray) -> np.ndarray:
    """(p,) int8 sign of ``orient2d(a, b, q)`` with ``q`` perturbed by
    ``(e, e**2)``: where it is exactly 0, the sign of ``a_y - b_y``, then of
    ``b_x - a_x`` (0 only for an edge whose shadow is a point)."""
    s = orient2d(a, b, q)
    zero = np.flatnonzero(s == 0)
    if zero.size:
        az, bz = a[zero], b[zero]
        tie = np.sign(az[:, 1] - bz[:, 1])
        tie = np.where(tie == 0, np.sign(bz[:, 0] - az[:, 0]), tie)
        s[zero] = tie.astype(np.int8)
    return s


_PAIR_CHUNK = 1 << 16  # candidate pairs tested at a time


def exact_parity(
    points: np.ndarray, triangles: np.ndarray, queries: np.ndarray
) -> np.ndarray | None:
    """Whether a ray from each query along ``RAY`` crosses the surface an
    odd number of times (see the module docstring).

    Parameters
    ----------
    points : (n, 3) ndarray of float64
        Vertices, centred (and scaled) so that products of three
        coordinates neither overflow nor underflow.
    triangles : (m, 3) ndarray of int64
    queries : (k, 3) ndarray of float64
        In the same frame.

    Returns
    -------
    odd : (k,) ndarray of bool, or None
        None when the triangles are too unevenly sized to bin
        (:func:`candidate_pairs`): ask another engine.

    Examples
    --------
    A unit cube, a location inside it, one straight above a corner and one
    outside:

    >>> pts = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0],
    ...                 [0, 0, 1], [1, 0, 1], [1, 1, 1], [0, 1, 1]], float)
    >>> tri = np.array([[0, 2, 1], [0, 3, 2], [4, 5, 6], [4, 6, 7],
    ...                 [0, 1, 5], [0, 5, 4], [2, 3, 7], [2, 7, 6],
    ...                 [1, 2, 6], [1, 6, 5], [3, 0, 4], [3, 4, 7]])
    >>> q = np.array([[0.5, 0.5, 0.5], [1.0, 1.0, 2.0], [1.5, 0.5, 0.5]])
    >>> exact_parity(pts, tri, q).tolist()
    [True, False, False]
    """
    k = queries.shape[0]
    points, queries = _turned(points), _turned(queries)
    binned = candidate_pairs(points[:, :2], triangles, queries[:, :2])
    if binned is None:
        return None
    tri, loc = binned
    crossings = np.zeros(k, dtype=INDEX)
    for s in range(0, tri.size, _PAIR_CHUNK):
        t, i = tri[s : s + _PAIR_CHUNK], loc[s : s + _PAIR_CHUNK]
        qxy = queries[i, :2]
        at, bt, ct = (np.take(points, triangles[t, j], axis=0) for j in range(3))
        # The shadow box first: cheap, and most pairs of a cell fail it.
        lo = np.minimum(np.minimum(at[:, :2], bt[:, :2]), ct[:, :2])
        hi = np.maximum(np.maximum(at[:, :2], bt[:, :2]), ct[:, :2])
        hold = np.flatnonzero(((lo <= qxy) & (qxy <= hi)).all(axis=1))
        i, qxy = i[hold], qxy[hold]
        at, bt, ct = at[hold], bt[hold], ct[hold]
        s0 = _edge_signs(at[:, :2], bt[:, :2], qxy)
        s1 = _edge_signs(bt[:, :2], ct[:, :2], qxy)
        s2 = _edge_signs(ct[:, :2], at[:, :2], qxy)
        under = (s0 == s1) & (s1 == s2) & (s0 != 0)
        i, side = i[under], s0[under]
        # Beyond the query: orient3d > 0 puts the query below (before, along
        # the third axis) a triangle turning counter-clockwise in the shadow
        # (side +1).
        beyond = orient3d(at[under], bt[under], ct[under], queries[i]) * side > 0
        crossings += np.bincount(i[beyond], minlength=k)
    return (crossings & 1).astype(bool)
