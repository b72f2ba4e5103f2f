"""Welding: which vertices are one place.

The contract (CONVENTIONS.md): points within half a unit of the last decimal
place (``h = 0.5 * 10**-precision``) in every coordinate weld, even across a
rounding boundary and transitively; points more than one unit apart in some
coordinate never weld unless such a chain links them.

Rounding alone breaks the first promise (two copies 1e-9 apart either side of
a boundary round apart).  Instead the coordinates are binned on a lattice of
side ``h`` anchored at the points' minimum corner.  Two points within ``h`` in
every coordinate fall in the same or in neighbouring bins (26-neighbourhood);
any two points in neighbouring bins are less than ``2h`` = one unit apart in
every coordinate.  So uniting every occupied bin with its occupied neighbours
welds exactly what must weld and nothing that must not, with no distance
computed: one sort per axis and 13 look-ups per occupied bin.
"""

from __future__ import annotations

import numpy as np
from scipy.sparse import coo_matrix
from scipy.sparse.csgraph import connected_components

from geoml_math._numeric import DEFAULT_PRECISION, INDEX, weld_radius
from geoml_math._validation import as_int, as_mesh, as_points

__all__ = ["weld", "weld_groups"]

# Half of the 26 neighbour offsets: the other half is the same pairs reversed.
_FORWARD = np.array(
    [
        (i, j, k)
        for i in (-1, 0, 1)
        for j in (-1, 0, 1)
        for k in (-1, 0, 1)
        if (i, j, k) > (0, 0, 0)
    ],
    dtype=INDEX,
)


def _check_precision(precision) -> int:
    return as_int(precision, "precision")


def _bins(points: np.ndarray, precision: int) -> np.ndarray:
    """Integer bin coordinates (n, d) of side h from the minimum corner."""
    h = weld_radius(precision)
    lo = points.min(axis=0)
    span = points.max(axis=0) - lo
    if (span / h >= 2.0**62).any():
        raise ValueError(
            f"precision={precision} is too fine for coordinates spanning "
            f"{span.max():g}: the bins would overflow 64-bit integers; use a "
            "smaller precision"
        )
    return np.floor((points - lo) / h).astype(INDEX)


def _pack(bins: np.ndarray):
    """Ranks per axis and one int64 key per row, or None if keys overflow."""
    uniq, ranks = [], []
    for col in bins.T:
        u, r = np.unique(col, return_inverse=True)
        uniq.append(u)
        ranks.append(r.astype(INDEX))
    sizes = [len(u) for u in uniq]
    total = 1.0
    for s in sizes:
        total *= s
    if total >= 2.0**62:
        return uniq, ranks, sizes, None
    key = np.zeros(bins.shape[0], dtype=INDEX)
    mult = 1
    for r, s in zip(ranks, sizes):
        key += r * mult
        mult *= s
    return uniq, ranks, sizes, key


def weld_groups(points: np.ndarray, precision: int = DEFAULT_PRECISION):
    """Group validated points into welded vertices.

    Parameters
    ----------
    points : (n, d) ndarray of float64
        Already validated.
    precision : int
        Decimal places.

    Returns
    -------
    group : (n,) ndarray of int64
        The welded vertex of each point, numbered in the output order of
        :func:`weld` (lexicographic by the rounded value of each group's first
        point).
    first : (g,) ndarray of int64
        The input index of each welded vertex's first point.
    """
    n, d = points.shape
    if n == 0:
        return np.zeros(0, dtype=INDEX), np.zeros(0, dtype=INDEX)
    bins = _bins(points, precision)
    uniq, ranks, sizes, key = _pack(bins)
    if key is None:  # too many distinct values per axis to pack: sort rows
        cell_bins, cell_of_point = np.unique(bins, axis=0, return_inverse=True)
        cell_of_point = cell_of_point.reshape(-1).astype(INDEX)
        order_key = None
    else:
        cell_keys, cell_of_point = np.unique(key, return_inverse=True)
        cell_of_point = cell_of_point.reshape(-1).astype(INDEX)
        first_pt = np.zeros(len(cell_keys), dtype=INDEX)
        first_pt[cell_of_point[::-1]] = np.arange(n - 1, -1, -1, dtype=INDEX)
        cell_bins = bins[first_pt]
        order_key = cell_keys
    n_cells = cell_bins.shape[0]

    # Unite occupied neighbouring bins.
    rows, cols = [], []
    offsets = _FORWARD if d == 3 else np.unique(_FORWARD[:, :d], axis=0)
    offsets = offsets[(offsets != 0).any(axis=1)]
    if order_key is not None:
        for off in offsets:
            nkey = np.zeros(n_cells, dtype=INDEX)
            ok = np.ones(n_cells, dtype=bool)
            mult = 1
            for a in range(d):
                target = cell_bins[:, a] + off[a]
                pos = np.searchsorted(uniq[a], target)
                pos_c = np.minimum(pos, sizes[a] - 1)
                ok &= uniq[a][pos_c] == target
                nkey += pos_c * mult
                mult *= sizes[a]
            idx = np.searchsorted(order_key, nkey)
            idx_c = np.minimum(idx, n_cells - 1)
            ok &= order_key[idx_c] == nkey
            if ok.any():
                rows.append(np.flatnonzero(ok))
                cols.append(idx_c[ok])
    else:
        view = np.ascontiguousarray(cell_bins)
        for off in offsets:
            target = view + off
            both = np.concatenate([view, target])
            _, inv = np.unique(both, axis=0, return_inverse=True)
            inv = inv.reshape(-1)
            lookup = np.full(inv.max() + 1, -1, dtype=INDEX)
            lookup[inv[:n_cells]] = np.arange(n_cells, dtype=INDEX)
            hit = lookup[inv[n_cells:]]
            ok = hit >= 0
            if ok.any():
                rows.append(np.flatnonzero(ok))
                cols.append(hit[ok])

    if rows:
        r = np.concatenate(rows)
        c = np.concatenate(cols)
        graph = coo_matrix(
            (np.ones(len(r), dtype=np.int8), (r, c)), shape=(n_cells, n_cells)
        )
        _, comp_of_cell = connected_components(graph, directed=False)
        comp_of_point = comp_of_cell[cell_of_point].astype(INDEX)
    else:
        comp_of_point = cell_of_point

    # First input point of each component.
    n_comp = int(comp_of_point.max()) + 1
    first = np.zeros(n_comp, dtype=INDEX)
    first[comp_of_point[::-1]] = np.arange(n - 1, -1, -1, dtype=INDEX)

    # Output order: lexicographic (x, then y, then z) by the rounded value of
    # each group's first point, ties by that point's input position.
    rounded = np.round(points[first], precision)
    order = np.lexsort((first,) + tuple(rounded[:, a] for a in range(d - 1, -1, -1)))
    rank = np.empty(n_comp, dtype=INDEX)
    rank[order] = np.arange(n_comp, dtype=INDEX)
    return rank[comp_of_point], first[order]


def weld(points, triangles, precision=DEFAULT_PRECISION):
    """Merges vertices sitting at the same place, remapping the triangles.

    Whether a surface is closed is a question about its edges, and an edge is
    only shared if the triangles meeting along it say so with the same two
    indices. Plenty of meshes are closed in space while indexing every
    triangle's corners separately (``pyvista.Cylinder`` is one), and welding is
    what lets the seams be seen for what they are.

    Parameters
    ----------
    points : (n, 3) array_like
        Vertex coordinates.
    triangles : (m, 3) array_like of int
        Vertex indices.
    precision : int, default 6
        Decimal places the coordinates are matched to.

    Returns
    -------
    points : (g, 3) ndarray of float64
        The distinct vertices, ``g <= n``, sorted lexicographically by their
        rounded value. Each is one of the original points (the first in input
        order of those it stands for), never a rounded value.
    triangles : (m, 3) ndarray of int64
        The triangles, in their original order, indexing the new points.

    See Also
    --------
    drop_degenerate_faces, edge_defects

    Notes
    -----
    Points within half a unit of the last place (``0.5 * 10**-precision``) in
    every coordinate weld even where they straddle a rounding boundary, and
    transitively; points more than one unit apart in some coordinate never
    weld unless a chain of such neighbours links them. Rounding, as trimesh
    and libigl do, splits a vertex whose copies straddle a boundary.

    Points that no triangle uses are kept, and welded like the rest.

    Examples
    --------
    Two copies of a corner a nanometre apart either side of a rounding
    boundary are one vertex:

    >>> import numpy as np
    >>> from geoml_math.geometry import weld
    >>> pts = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0],
    ...                 [0.4999995 - 1e-9, 0, 0], [0.4999995 + 1e-9, 0, 0]])
    >>> p, t = weld(pts, [[0, 1, 2], [3, 1, 2], [4, 1, 2]])
    >>> len(p), t.tolist()
    (4, [[0, 3, 1], [2, 3, 1], [2, 3, 1]])
    """
    precision = _check_precision(precision)
    pts, tri = as_mesh(points, triangles)
    group, first = weld_groups(pts, precision)
    return pts[first], group[tri]


def weld_points(points, precision=DEFAULT_PRECISION):
    """Validated :func:`weld_groups` on a bare point array (private helper)."""
    precision = _check_precision(precision)
    return weld_groups(as_points(points), precision)
