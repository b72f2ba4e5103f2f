"""Slivers: triangles with three distinct corners and (next to) no area.

A *degenerate* face has two corners on one welded vertex
(:func:`~geoml_math.geometry.drop_degenerate_faces` removes those). A
*sliver* has three distinct welded corners but is thin: its corners in a
line (zero area: *collinear*), or close to it. Slivers are what a careless
triangulation or a boolean operation leaves behind; their normals are set by
rounding, so an inside test, a normal or an offset computed from them is
noise, and a surface made of them reads as closed while its faces fold.

Thresholds, and why these defaults (coordinates in metres, as on a mine
grid): every default is orders of magnitude finer than any survey or model
(centimetres), so a face flagged is not a shape anyone meant, while a 1e-9 m
sliver on a 10 m face (area ratio 5e-11) is flagged by all three:

* ``area_ratio = 1e-5``: the area over the longest edge squared (0.433 for
  an equilateral triangle). Below 1e-5 the face is 0.2 mm thick on a 10 m
  edge, 2 mm on 100 m: thinner than any string-to-string triangulation of
  survey or design lines makes them.
* ``min_angle = 1e-3`` degrees: the smallest angle (1.7e-5 rad). About the
  same limit seen from a corner: a needle of that angle has an area ratio
  of about 9e-6, a cap (a corner near the opposite edge) of about 4e-6.
* ``min_edge``: ten units of the last decimal place vertices are welded to,
  ``10 ** (1 - precision)`` (1e-5 m with the default ``precision=6``). An
  edge that short has its direction set by the rounding of its ends.

Each flagged face is also called a *needle* (its shortest edge under a tenth of
its middle one: two corners close together) or a *cap* (a corner close to
the opposite, longest edge); that decides how :func:`drop_slivers` repairs
it.
"""

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np

from geoml_math._numeric import DEFAULT_PRECISION, FLOAT, INDEX
from geoml_math._triangles import degenerate_triangles, edge_keys, triangle_cross
from geoml_math._typing import ArrayLike, MeshLike
from geoml_math._validation import as_float
from geoml_math.adapters._convert import mesh_pair
from geoml_math.geometry._weld import check_precision, weld_representatives

__all__ = [
    "AREA_RATIO",
    "MIN_ANGLE",
    "Slivers",
    "sliver_faces",
    "SliverRepair",
    "drop_slivers",
]

#: Default least area over longest edge squared (see the module docstring).
AREA_RATIO = 1e-5
#: Default least smallest angle, in degrees.
MIN_ANGLE = 1e-3
# Rounding allowance of twice the area, in units of the last place of the
# largest corner coordinate times the longest edge: the error of a cross
# product of differences of coordinates each rounded once.
_AREA_ULPS = 8.0


class Slivers(NamedTuple):
    """(m,) bool masks, one per triangle; all False on a degenerate one."""

    #: Any of the reasons below.
    sliver: np.ndarray
    #: Zero area within rounding: three distinct corners in a line.
    collinear: np.ndarray
    #: Area below ``area_ratio`` times the longest edge squared.
    flat: np.ndarray
    #: Smallest angle below ``min_angle`` degrees.
    sharp: np.ndarray
    #: Shortest edge below ``min_edge``.
    short: np.ndarray
    #: A collinear, flat or sharp face whose shortest edge is under a tenth of its
    #: middle one: two corners close together.
    needle: np.ndarray
    #: A collinear, flat or sharp face that is not a needle: a corner close
    #: to the opposite (longest) edge.
    cap: np.ndarray


def check_sliver_thresholds(
    area_ratio: Any, min_angle: Any, min_edge: Any, precision: Any
) -> tuple[float, float, float, int | None]:
    """(area_ratio, min_angle, min_edge, precision) checked, ``min_edge``
    defaulted to ten units of the weld's last place; ValueError naming the
    argument otherwise."""
    if precision is not None:
        precision = check_precision(precision)
    area_ratio = as_float(area_ratio, "area_ratio", nonnegative=True)
    min_angle = as_float(min_angle, "min_angle", nonnegative=True)
    if min_angle > 60.0:
        raise ValueError(
            f"min_angle must be at most 60 degrees (every triangle has an angle "
            f"of 60 or less), got {min_angle}"
        )
    if min_edge is None:
        min_edge = 10.0 ** (1 - (DEFAULT_PRECISION if precision is None else precision))
    min_edge = as_float(min_edge, "min_edge", nonnegative=True)
    return area_ratio, min_angle, min_edge, precision


def sliver_faces(
    points: ArrayLike | MeshLike,
    triangles: ArrayLike | None = None,
    *,
    area_ratio: float = AREA_RATIO,
    min_angle: float = MIN_ANGLE,
    min_edge: float | None = None,
    precision: int | None = DEFAULT_PRECISION,
) -> Slivers:
    """Which triangles are slivers, and why.

    Parameters
    ----------
    points : (n, 3) array_like, or a mesh
        Vertex coordinates; or the whole surface (a Trimesh, a PolyData, a
        ``read_dxf`` result, a ``(points, triangles)`` tuple), no triangles.
    triangles : (m, 3) array_like of int, optional
        Vertex indices; left out when ``points`` is a whole mesh.
    area_ratio : float, default 1e-5
        A face whose area is below this times its longest edge squared is
        ``flat``. 0 turns the test off.
    min_angle : float, default 1e-3
        A face whose smallest angle (degrees) is below this is ``sharp``.
        At most 60; 0 turns the test off.
    min_edge : float, optional
        A face whose shortest edge is below this is ``short``; by default
        ``10 ** (1 - precision)``. 0 turns the test off.
    precision : int or None, default 6
        Decimal places vertices are welded to, as in :func:`weld`, to tell
        a degenerate face (two corners on one welded vertex: never a sliver)
        from a sliver. None reads the indices as given (and ``min_edge``
        defaults as for 6).

    Returns
    -------
    Slivers
        (m,) bool masks ``sliver`` (any reason), ``collinear``, ``flat``,
        ``sharp``, ``short``, ``needle`` and ``cap``.

    See Also
    --------
    drop_slivers, drop_degenerate_faces

    Notes
    -----
    Measured on the coordinates as given (not welded), in float64, each
    face from differences of its corners, so mine-grid coordinates cost no
    accuracy. ``collinear`` allows for the rounding of the coordinates:
    twice the area at most ``8 eps`` times the largest corner coordinate
    times the longest edge. The reasons overlap (a collinear face is flat
    and sharp too); ``sliver`` is their union. The module docstring says why
    the defaults are what they are.

    Examples
    --------
    A 10 m face, a 1e-9 m sliver beside it and a collinear one:

    >>> import numpy as np
    >>> pts = np.array([[0, 0, 0], [10, 0, 0], [5, 8, 0], [5, -1e-9, 0],
    ...                 [20, 0, 0]], float)
    >>> s = sliver_faces(pts, [[0, 1, 2], [0, 3, 1], [0, 1, 4]])
    >>> s.sliver.tolist(), s.collinear.tolist(), s.cap.tolist()
    ([False, True, True], [False, False, True], [False, True, True])
    """
    area_ratio, min_angle, min_edge, precision = check_sliver_thresholds(
        area_ratio, min_angle, min_edge, precision
    )
    pts, tri = mesh_pair(points, triangles)
    return measure_slivers(
        pts, tri, _representatives(pts, precision), area_ratio, min_angle, min_edge
    )


_BLOCK = 1 << 14  # triangles per block of measure_slivers


def _representatives(pts, precision):
    """weld_representatives, or the identity for ``precision=None``."""
    if precision is None:
        return np.arange(pts.shape[0], dtype=INDEX)
    return weld_representatives(pts, precision)


def measure_slivers(pts, tri, rep, area_ratio, min_angle, min_edge) -> Slivers:
    """sliver_faces on checked arguments; ``rep`` from weld_representatives.

    In cache-sized blocks of triangles. The smallest angle is the one
    opposite the shortest edge, between the other two: it is below
    ``min_angle`` when twice the area is below ``sin(min_angle)`` times the
    product of the middle and longest edges (no angle is computed).
    """
    m = tri.shape[0]
    masks = np.zeros((6, m), dtype=bool)  # collinear flat sharp short needle cap
    sin_min = np.sin(np.radians(min_angle))
    ulps = _AREA_ULPS * np.finfo(FLOAT).eps
    for s in range(0, m, _BLOCK):
        t = tri[s : s + _BLOCK]
        corner = [np.take(pts, t[:, k], axis=0) for k in range(3)]
        sq = np.empty((t.shape[0], 3))
        for k in range(3):
            d = corner[(k + 1) % 3] - corner[k]
            sq[:, k] = np.einsum("ij,ij->i", d, d)
        sq.sort(axis=1)
        short_e, mid_e, long_e = np.sqrt(sq).T
        cross = triangle_cross(pts, t)
        twice = np.sqrt(np.einsum("ij,ij->i", cross, cross))
        scale = np.abs(corner[0]).max(axis=1)
        np.maximum(scale, np.abs(corner[1]).max(axis=1), out=scale)
        np.maximum(scale, np.abs(corner[2]).max(axis=1), out=scale)
        out = masks[:, s : s + t.shape[0]]
        out[0] = twice <= ulps * scale * long_e
        out[1] = 0.5 * twice < area_ratio * sq[:, 2]
        out[2] = twice < sin_min * mid_e * long_e
        out[3] = short_e < min_edge
        thin = out[0] | out[1] | out[2]
        out[4] = thin & (short_e < 0.1 * mid_e)
        out[5] = thin & ~out[4]
    if m:
        masks &= ~degenerate_triangles(np.take(rep, tri))
    collinear, flat, sharp, short, needle, cap = masks
    return Slivers(collinear | flat | sharp | short, collinear, flat, sharp, short,
                   needle, cap)  # fmt: skip


class SliverRepair(NamedTuple):
    """What :func:`drop_slivers` returns."""

    #: (n, 3) float64: the points, untouched (the array given when float64).
    points: np.ndarray
    #: (k, 3) int64: the triangles after the repair, indexing ``points``.
    triangles: np.ndarray
    #: (k,) int64: the input triangle each output triangle lies in (for a
    #: neighbour split in two, both halves name the neighbour).
    source: np.ndarray
    #: Caps removed by splitting their neighbour across the long edge.
    split: int
    #: Short edges collapsed (needles and short faces).
    collapsed: int
    #: Input triangles no output triangle lies in: every cap removed (split
    #: away or on an open edge) and the faces a collapse leaves with no area.
    dropped: int


def drop_slivers(
    points: ArrayLike | MeshLike,
    triangles: ArrayLike | None = None,
    *,
    area_ratio: float = AREA_RATIO,
    min_angle: float = MIN_ANGLE,
    min_edge: float | None = None,
    precision: int | None = DEFAULT_PRECISION,
    passes: int = 8,
) -> SliverRepair:
    """Removes slivers without opening holes where a neighbour can take their place.

    Parameters
    ----------
    points : (n, 3) array_like, or a mesh
        Vertex coordinates; or the whole surface (a Trimesh, a PolyData, a
        ``read_dxf`` result, a ``(points, triangles)`` tuple), no triangles.
    triangles : (m, 3) array_like of int, optional
        Vertex indices, consistently wound (see :func:`orient_consistently`):
        a cap's neighbour is split only where the two walk the shared edge
        in opposite directions. Left out when ``points`` is a whole mesh.
    area_ratio, min_angle, min_edge, precision
        What a sliver is, as for :func:`sliver_faces`.
    passes : int, default 8
        At most this many rounds of repairs (each round re-measures).

    Returns
    -------
    SliverRepair
        ``points`` (untouched), ``triangles``, ``source`` (the input triangle
        each output one lies in) and the counts ``split``, ``collapsed`` and
        ``dropped``.

    See Also
    --------
    sliver_faces, drop_degenerate_faces

    Notes
    -----
    Two repairs, by the shape of the sliver (:class:`Slivers`):

    * A **cap** (a corner ``w`` close to the longest edge ``u v``, or on it:
      collinear) is removed by splitting its neighbour ``(v, u, q)`` across
      that edge: the two become ``(u, q, w)`` and ``(q, v, w)``, an edge
      flip. Nothing moves and no edge opens: the cap's two short edges now
      bound the halves of the neighbour. Where the long edge is open (no
      neighbour), the cap is dropped: the outline then runs through ``w``,
      within the cap's height of where it ran. Where the edge is on three or
      more faces, walked the same way by both, or the flip would duplicate
      an edge, the cap stays.
    * A **needle** or a face with a short edge has that edge collapsed: the
      vertex with the higher welded index takes the other's place, which
      moves it by at most the edge's length, and the faces on the edge (the
      needle and its neighbour) go. A collapse that would join two parts of
      the surface that only the edge's faces connect (the two ends have a
      common neighbour other than the faces' third corners) is not made.

    Each round repairs caps first (a face takes part in one repair per
    round, the lowest-numbered cap first), then needles, and measures
    again. Slivers left after ``passes`` rounds or that no repair applies
    to stay; :func:`sliver_faces` of the output says which. The points are
    never moved or written into; triangles keep their order, the two halves
    of a split neighbour in the rows of the cap and the neighbour.

    Examples
    --------
    A square of three triangles and a collinear cap on its diagonal: the
    cap goes, the neighbour is split, and no edge opens.

    >>> import numpy as np
    >>> from geoml_math.geometry import open_edges
    >>> pts = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0],
    ...                 [0.5, 0.5, 0]], float)
    >>> tri = np.array([[0, 1, 4], [1, 2, 4], [0, 4, 2], [0, 2, 3]])
    >>> out = drop_slivers(pts, tri)
    >>> out.triangles.tolist()
    [[0, 1, 4], [1, 2, 4], [2, 3, 4], [3, 0, 4]]
    >>> out.source.tolist()
    [0, 1, 3, 3]
    >>> out.split, open_edges(pts, tri), open_edges(pts, out.triangles)
    (1, 4, 4)
    """
    area_ratio, min_angle, min_edge, precision = check_sliver_thresholds(
        area_ratio, min_angle, min_edge, precision
    )
    pts, tri = mesh_pair(points, triangles)
    thresholds = (area_ratio, min_angle, min_edge)
    return sliver_repair(pts, tri, _representatives(pts, precision), thresholds, passes)


def sliver_repair(pts, tri, rep, thresholds, passes) -> SliverRepair:
    """:func:`drop_slivers` of checked arguments: ``rep`` as
    :func:`~geoml_math.geometry._weld.weld_representatives` gives it,
    ``thresholds`` the checked ``(area_ratio, min_angle, min_edge)``."""
    area_ratio, min_angle, min_edge = thresholds
    cur, source = tri.copy(), np.arange(tri.shape[0], dtype=INDEX)
    n_split = n_collapsed = 0
    for _ in range(int(passes)):
        s = measure_slivers(pts, cur, rep, area_ratio, min_angle, min_edge)
        if not s.sliver.any():
            break
        done, gone, cur, source = _split_caps(
            pts, cur, rep, np.flatnonzero(s.cap), source
        )
        n_split += done
        if done or gone:
            continue
        collapse = np.flatnonzero(s.sliver & ~s.cap)
        done, cur, source = _collapse(pts, cur, rep, collapse, source)
        n_collapsed += done
        if not done:
            break
    # Input triangles no output one lies in (counting: np.unique sorts).
    dropped = tri.shape[0] - np.count_nonzero(np.bincount(source, minlength=1))
    return SliverRepair(pts, cur, source, n_split, n_collapsed, int(dropped))


def _half_edge_index(welded, n):
    """Sorted undirected keys of the half-edges and the half-edges in that
    order (``3 t + k`` runs from corner k to corner k + 1 of triangle t)."""
    src = welded.reshape(-1)
    dst = np.roll(welded, -1, axis=1).reshape(-1)
    key = edge_keys(src, dst, n)
    order = np.argsort(key, kind="stable")
    return key[order], order


def _lowest_claim(faces_of, owner, m):
    """(c,) bool: candidate c (rows of ``faces_of``, -1 = none) is the
    lowest-numbered ``owner`` on every face it touches."""
    claim = np.full(m + 1, np.iinfo(INDEX).max, dtype=INDEX)
    rows = np.broadcast_to(owner[:, None], faces_of.shape)
    np.minimum.at(claim, faces_of.reshape(-1), rows.reshape(-1))
    ok = (claim[faces_of] == owner[:, None]) | (faces_of == m)
    return ok.all(axis=1)


def _split_caps(pts, cur, rep, caps, source):
    """Split the neighbour of each cap across its longest edge (an edge
    flip), or drop a cap whose longest edge is open; (number split, number
    dropped, triangles, source)."""
    if caps.size == 0:
        return 0, 0, cur, source
    m, n = cur.shape[0], rep.shape[0]
    welded = np.take(rep, cur)
    skey, sorder = _half_edge_index(welded, n)
    # The longest edge of each cap: corner k to corner k + 1.
    c = np.take(pts, cur[caps], axis=0)
    d = np.roll(c, -1, axis=1) - c
    k = np.einsum("ckx,ckx->ck", d, d).argmax(axis=1)
    rows = welded[caps]
    u = rows[np.arange(caps.size), k]
    v = rows[np.arange(caps.size), (k + 1) % 3]
    w = rows[np.arange(caps.size), (k + 2) % 3]
    key = edge_keys(u, v, n)
    lo = np.searchsorted(skey, key, side="left")
    on = np.searchsorted(skey, key, side="right") - lo
    first = sorder[lo]
    second = sorder[np.minimum(lo + 1, skey.size - 1)]
    other = np.where(first // 3 == caps, second, first)
    g, j = other // 3, other % 3
    q = welded[g, (j + 2) % 3]
    ok = (on == 2) & (g != caps) & (q != w)
    ok &= (welded[g, j] == v) & (welded[g, (j + 1) % 3] == u)  # opposite ways
    qkey = edge_keys(q, w, n)
    pos = np.minimum(np.searchsorted(skey, qkey), skey.size - 1)
    ok &= skey[pos] != qkey  # the new edge must not be there already
    ok &= _lowest_claim(np.column_stack([caps, np.where(ok, g, m)]), caps, m)
    boundary = (on == 1) & _lowest_claim(caps[:, None], caps, m)
    if not (ok.any() or boundary.any()):
        return 0, 0, cur, source
    out, src = cur.copy(), source.copy()
    f, gg, kk, jj = caps[ok], g[ok], k[ok], j[ok]
    cu, cv, cw = cur[f, kk], cur[f, (kk + 1) % 3], cur[f, (kk + 2) % 3]
    cq = cur[gg, (jj + 2) % 3]
    out[f] = np.column_stack([cu, cq, cw])
    out[gg] = np.column_stack([cq, cv, cw])
    src[f] = source[gg]
    keep = np.ones(m, dtype=bool)
    keep[caps[boundary]] = False
    return int(ok.sum()), int(boundary.sum()), out[keep], src[keep]


def _collapse(pts, cur, rep, faces, source):
    """Collapse the shortest edge of each face (the higher welded end takes
    the lower's place) where the link condition holds; the faces left with
    two corners on one vertex go. (number collapsed, triangles, source)."""
    if faces.size == 0:
        return 0, cur, source
    m, n = cur.shape[0], rep.shape[0]
    welded = np.take(rep, cur)
    c = np.take(pts, cur[faces], axis=0)
    d = np.roll(c, -1, axis=1) - c
    k = np.einsum("ckx,ckx->ck", d, d).argmin(axis=1)
    rows = welded[faces]
    a = rows[np.arange(faces.size), k]
    b = rows[np.arange(faces.size), (k + 1) % 3]
    keep_end = np.where(a < b, cur[faces, k], cur[faces, (k + 1) % 3])
    lo, hi = np.minimum(a, b), np.maximum(a, b)
    # The faces around either end: each collapse claims them all, the
    # lowest-numbered face's collapse first.
    flat = welded.reshape(-1)
    vorder = np.argsort(flat, kind="stable")
    vsorted = flat[vorder]
    ring, owner = [], []
    for end in (lo, hi):
        start = np.searchsorted(vsorted, end, side="left")
        stop = np.searchsorted(vsorted, end, side="right")
        count = stop - start
        idx = np.repeat(start - np.cumsum(count) + count, count)
        idx += np.arange(count.sum(), dtype=INDEX)
        ring.append(vorder[idx] // 3)
        owner.append(np.repeat(np.arange(faces.size, dtype=INDEX), count))
    ring_f, ring_c = np.concatenate(ring), np.concatenate(owner)
    claim = np.full(m, np.iinfo(INDEX).max, dtype=INDEX)
    np.minimum.at(claim, ring_f, faces[ring_c])
    won = np.ones(faces.size, dtype=bool)
    np.logical_and.at(won, ring_c, claim[ring_f] == faces[ring_c])
    won &= _link_condition(welded, ring_f, ring_c, lo, hi, faces.size)
    if not won.any():
        return 0, cur, source
    target = np.full(n, -1, dtype=INDEX)
    target[hi[won]] = keep_end[won]
    target[lo[won]] = keep_end[won]
    t = target[welded]
    out = np.where(t >= 0, t, cur)
    gone = degenerate_triangles(np.take(rep, out)) & ~degenerate_triangles(welded)
    return int(won.sum()), out[~gone], source[~gone]


def _link_condition(welded, ring_f, ring_c, lo, hi, count):
    """(count,) bool: the ends ``lo``, ``hi`` of each collapse have no common
    neighbour but the third corners of the faces on the edge between them
    (a collapse then keeps the surface's topology)."""
    corner = welded[ring_f]  # (r, 3) the ring faces' corners
    has_lo = (corner == lo[ring_c][:, None]).any(axis=1)
    has_hi = (corner == hi[ring_c][:, None]).any(axis=1)
    on_edge = has_lo & has_hi
    # Neighbours of each end: (collapse, vertex, which end) triples.
    c3 = np.repeat(ring_c, 3)
    v3 = corner.reshape(-1)
    side = np.repeat(np.where(has_lo, 1, 2), 3)  # a face on both counts once
    side = np.where(np.repeat(on_edge, 3), 3, side)
    mine = (v3 != lo[c3]) & (v3 != hi[c3])
    key = c3[mine] * (int(welded.max()) + 1) + v3[mine]
    uniq, inv = np.unique(key, return_inverse=True)
    sides = np.zeros(uniq.size, dtype=np.int8)
    np.bitwise_or.at(sides, inv, side[mine].astype(np.int8))
    common = sides == 3
    third = np.zeros(uniq.size, dtype=bool)
    np.logical_or.at(third, inv, np.repeat(on_edge, 3)[mine])
    bad = common & ~third
    width = int(welded.max()) + 1
    ok = np.ones(count, dtype=bool)
    ok[uniq[bad] // width] = False
    return ok
