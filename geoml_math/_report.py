"""What ``geoml-math check``, ``clean`` and ``compare`` compute (private).

Everything here is arrays in, plain Python values out, built on the public
functions of :mod:`geoml_math.geometry`; the few counts the geometry does not
answer directly (degenerate faces, twinned face groups, touching edges,
closed pieces wound inward) are computed on the same welding, from
``weld_groups``, so every number in one report speaks of one set of welded
vertices.  :func:`defect_locations` finds every defect once; the report
counts what it finds and :func:`geoml_math.plot.plot_defects` draws it.
"""

from __future__ import annotations

from typing import NamedTuple

import numpy as np

from geoml_math import geometry as _g
from geoml_math._numeric import DEFAULT_PRECISION, FLOAT, INDEX
from geoml_math._triangles import (
    degenerate_triangles,
    pieces,
    triangle_areas,
    volume_determinants,
)
from geoml_math._validation import as_float, as_int, as_mesh
from geoml_math.adapters._distance import point_mesh_distance
from geoml_math.geometry._edges import EdgeTable, edge_table
from geoml_math.geometry._repair import twin_groups
from geoml_math.geometry._weld import weld_groups

__all__ = [
    "LABELS",
    "counted",
    "DefectLocations",
    "defect_locations",
    "surface_report",
    "defects",
    "clean_surface",
    "hausdorff",
    "compare_surfaces",
]

#: (one, many) of what each counted defect is, for messages and legends.
LABELS = {
    "open_edges": ("open edge", "open edges"),
    "reversed_edges": ("reversed edge", "reversed edges"),
    "degenerate_faces": ("degenerate face", "degenerate faces"),
    "twinned_faces": ("twinned face", "twinned faces"),
    "twinned_face_groups": ("twinned face group", "twinned face groups"),
    "touching_edges": ("touching edge", "touching edges"),
    "inward_components": (
        "closed component wound inward",
        "closed components wound inward",
    ),
}

#: Report keys whose non-zero value is a defect: (one, many) of what it counts.
DEFECT_KEYS = {
    key: LABELS[key]
    for key in (
        "reversed_edges",
        "degenerate_faces",
        "twinned_face_groups",
        "touching_edges",
        "inward_components",
    )
}


def counted(count: int, key: str) -> str:
    """``count`` defects of kind ``key`` (of :data:`LABELS`), as a phrase.

    Examples
    --------
    >>> counted(1, "open_edges"), counted(3, "open_edges")
    ('1 open edge', '3 open edges')
    """
    return f"{count} {LABELS[key][count != 1]}"


class DefectLocations(NamedTuple):
    """Where a mesh's defects are, on one welding: :func:`defect_locations`.

    With ``m`` triangles and ``g`` welded vertices; edge ids are those of
    ``edges`` (:func:`~geoml_math.geometry._edges.edge_table`).
    """

    #: (g, 3) float64: each welded vertex (the first point of its group).
    vertices: np.ndarray
    #: (m, 3) int64: the triangles on the welded vertices.
    welded: np.ndarray
    #: The edge table of ``welded``.
    edges: EdgeTable
    #: (k,) int64: ids of the undirected edges on one triangle.
    open_edges: np.ndarray
    #: (k,) int64: ids of the undirected edges on more than two triangles.
    touching_edges: np.ndarray
    #: (k,) int64: one half-edge per directed edge walked more than once
    #: the same way (its first in input order), ascending.
    reversed_half_edges: np.ndarray
    #: (m,) bool: two corners on one welded vertex.
    degenerate: np.ndarray
    #: (m,) bool: non-degenerate, on the same three welded vertices as
    #: another triangle, either orientation.
    twinned: np.ndarray
    #: The number of groups of twinned triangles.
    twin_groups: int
    #: The number of pieces (connected through shared welded vertices).
    pieces: int
    #: (m,) int64: the piece of each triangle, in order of first triangle.
    labels: np.ndarray


def _weld_indices(points: np.ndarray, triangles: np.ndarray, precision: int):
    """(welded triangles, first point of each welded vertex)."""
    group, first = weld_groups(points, precision)
    return group[triangles], first


def defect_locations(
    points: np.ndarray, triangles: np.ndarray, precision: int
) -> DefectLocations:
    """Every defect of a validated mesh, located on one welding.

    The one home of what ``geoml-math check`` counts and what
    :func:`geoml_math.plot.plot_defects` draws: pass ``as_mesh`` output and
    a checked ``precision``.

    Examples
    --------
    >>> pts = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], dtype=float)
    >>> found = defect_locations(pts, np.array([[0, 1, 2], [0, 1, 2]]), 6)
    >>> found.reversed_half_edges.tolist(), int(found.twinned.sum())
    ([0, 1, 2], 2)
    """
    welded, first = _weld_indices(points, triangles, precision)
    n = first.size
    table = edge_table(welded, n)
    # A directed edge walked more than once the same way: its first half-edge
    # in input order (one per directed edge, as edge_defects counts).
    repeated = np.flatnonzero(table.directed_count > 1)
    dkey = table.edge[repeated] * 2 + ~table.forward[repeated]
    _, first_half = np.unique(dkey, return_index=True)
    degenerate = degenerate_triangles(welded)
    twinned, twin_first = twin_groups(welded, degenerate, n)
    count, labels = pieces(welded, n)
    return DefectLocations(
        vertices=points[first],
        welded=welded,
        edges=table,
        open_edges=np.flatnonzero(table.edge_count == 1),
        touching_edges=np.flatnonzero(table.edge_count > 2),
        reversed_half_edges=repeated[np.sort(first_half)],
        degenerate=degenerate,
        twinned=twinned,
        twin_groups=int(twin_first.size),
        pieces=int(count),
        labels=np.asarray(labels, dtype=INDEX),
    )


def _used(triangles: np.ndarray, n: int) -> np.ndarray:
    """Ascending indices of the vertices the triangles use (no hashing)."""
    return np.flatnonzero(np.bincount(triangles.reshape(-1), minlength=n))


def _piece_volumes(points, triangles, labels, count) -> np.ndarray:
    """Signed volume per piece, centred on the mean of the used points."""
    if triangles.shape[0] == 0:
        return np.zeros(count, dtype=FLOAT)
    centre = points[_used(triangles, points.shape[0])].mean(axis=0)
    det = volume_determinants(points, triangles, centre)
    return np.bincount(labels, weights=det, minlength=count) / 6.0


def _piece_closed(table: EdgeTable, labels, count) -> np.ndarray:
    """Whether each piece has no edge used by a single triangle."""
    side_open = table.edge_count[table.edge] == 1
    tri_open = side_open.reshape(-1, 3).any(axis=1)
    open_per_piece = np.bincount(labels, weights=tri_open, minlength=count)
    return open_per_piece == 0


def surface_report(points, triangles, *, precision=DEFAULT_PRECISION) -> dict:
    """Every count and measure ``geoml-math check`` prints for one surface.

    Parameters
    ----------
    points : (n, 3) array_like
        Vertex coordinates.
    triangles : (m, 3) array_like of int
        Vertex indices.
    precision : int
        Decimal places vertices are welded to.

    Returns
    -------
    report : dict
        ``vertices`` (n), ``welded_vertices``, ``triangles`` (m),
        ``open_edges``, ``reversed_edges``, ``degenerate_faces``,
        ``twinned_face_groups``, ``twinned_faces``, ``touching_edges``,
        ``components``, ``closed_components``, ``inward_components``,
        ``closed``, ``single_valued``, ``area``, ``signed_volume`` and
        ``bounding_box`` (``min``, ``max``, ``diagonal``), all plain Python
        values (JSON-ready).

    Notes
    -----
    Degenerate: two corners on one welded vertex.  Twinned face groups:
    non-degenerate faces on the same three welded vertices, either
    orientation, counted once per group.  Touching edges: welded edges on
    exactly four triangles.  Components connect through shared welded
    vertices, as :func:`geoml_math.geometry.components` does; a component is
    closed when none of its edges is on a single triangle, and wound inward
    when it is closed and its signed volume is negative.

    Examples
    --------
    >>> pts = [[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]]
    >>> tet = [[0, 2, 1], [0, 1, 3], [1, 2, 3], [0, 3, 2]]
    >>> r = surface_report(pts, tet)
    >>> r["closed"], r["open_edges"], round(r["signed_volume"], 6)
    (True, 0, 0.166667)
    """
    pts, tri = as_mesh(points, triangles)
    precision = as_int(precision, "precision")
    m = tri.shape[0]
    used = _used(tri, pts.shape[0])
    if used.size:
        box, diagonal = _g.bounding_box(pts[used])
        bbox = {"min": box[0].tolist(), "max": box[1].tolist(), "diagonal": diagonal}
    else:
        bbox = {"min": None, "max": None, "diagonal": 0.0}
    # One weld for the whole report, the one plot_defects draws: the edge and
    # component counts are those of geometry.edge_defects and
    # geometry.components, asked of the welded triangles through their
    # kernels (their own welding would repeat it).
    found = defect_locations(pts, tri, precision)
    welded, n_welded = found.welded, found.vertices.shape[0]
    n_open, n_reversed = found.open_edges.size, found.reversed_half_edges.size
    n_comp, labels = found.pieces, found.labels
    if m:
        touching = int((found.edges.edge_count == 4).sum())
        closed = _piece_closed(found.edges, labels, n_comp)
        volumes = _piece_volumes(pts, tri, labels, n_comp)
        inward = int((closed & (volumes < 0)).sum())
        n_closed = int(closed.sum())
    else:
        touching = inward = n_closed = 0
    return {
        "vertices": int(pts.shape[0]),
        "welded_vertices": int(_used(welded, n_welded).size) if m else 0,
        "triangles": int(m),
        "open_edges": int(n_open),
        "reversed_edges": int(n_reversed),
        "degenerate_faces": int(found.degenerate.sum()),
        "twinned_face_groups": found.twin_groups,
        "twinned_faces": int(found.twinned.sum()),
        "touching_edges": touching,
        "components": int(n_comp),
        "closed_components": n_closed,
        "inward_components": inward,
        "closed": bool(m > 0 and n_open == 0),
        "single_valued": bool(_g.single_valued(pts, tri)),
        "area": float(_g.area(pts, tri)),
        "signed_volume": float(_g.signed_volume(pts, tri)) if m else 0.0,
        "bounding_box": bbox,
    }


def defects(report: dict, *, require_closed: bool = False) -> list[str]:
    """The defects a report shows, as short phrases (empty when clean).

    Open edges are a defect only with ``require_closed``: a fault or a
    topographic sheet has them by nature.

    Examples
    --------
    >>> defects({"reversed_edges": 3, "degenerate_faces": 0, "open_edges": 2,
    ...          "twinned_face_groups": 0, "touching_edges": 0,
    ...          "inward_components": 0, "triangles": 4})
    ['3 reversed edges']
    >>> defects({"reversed_edges": 0, "degenerate_faces": 1, "open_edges": 2,
    ...          "twinned_face_groups": 0, "touching_edges": 0,
    ...          "inward_components": 0, "triangles": 4}, require_closed=True)
    ['2 open edges', '1 degenerate face']
    """
    found = [counted(report[key], key) for key in DEFECT_KEYS if report[key]]
    if require_closed and report["open_edges"]:
        found.insert(0, counted(report["open_edges"], "open_edges"))
    if report["triangles"] == 0:
        found.insert(0, "no triangles")
    return found


def _kept_rows(original: np.ndarray, survivors: np.ndarray) -> np.ndarray:
    """Row of ``original`` each of ``survivors`` (a subsequence of it) is.

    Identical rows are matched in order; they index the same vertices and so
    came from one entity, so which copy is which matters to nobody.
    """
    if survivors.shape[0] == original.shape[0]:
        return np.arange(original.shape[0], dtype=INDEX)
    both = np.concatenate([original, survivors])
    _, key = np.unique(both, axis=0, return_inverse=True)
    key = key.reshape(-1)
    okey, skey = key[: original.shape[0]], key[original.shape[0] :]
    order = np.argsort(okey, kind="stable")
    start = np.searchsorted(okey[order], skey, side="left")
    # rank of each survivor among survivors with the same key
    sorder = np.argsort(skey, kind="stable")
    sk = skey[sorder]
    first = np.searchsorted(sk, sk, side="left")
    rank = np.empty_like(skey)
    rank[sorder] = np.arange(sk.size) - first
    count = np.searchsorted(okey[order], skey, side="right") - start
    return order[start + np.minimum(rank, count - 1)]


def _keep_vertex_order(pts, split_pts, split_tri, precision):
    """Re-express split output on the caller's vertices, copies appended."""
    group, first = weld_groups(pts, precision)
    g = first.size
    if not np.array_equal(split_pts[:g], pts[first]):
        return split_pts, split_tri  # not the documented layout: leave as is
    remap = np.concatenate(
        [first, pts.shape[0] + np.arange(split_pts.shape[0] - g, dtype=INDEX)]
    )
    return np.concatenate([pts, split_pts[g:]]), remap[split_tri]


def clean_surface(
    points,
    triangles,
    *,
    precision=DEFAULT_PRECISION,
    orient=True,
    min_area=None,
    min_triangles=None,
):
    """The repair ``geoml-math clean`` makes; never adds geometry.

    Parameters
    ----------
    points : (n, 3) array_like
        Vertex coordinates.
    triangles : (m, 3) array_like of int
        Vertex indices.
    precision : int
        Decimal places vertices are welded to.
    orient : bool
        Flip the triangles of every closed component whose signed volume is
        negative, so each closed body faces outward.
    min_area : float, optional
        Drop components of smaller area.
    min_triangles : int, optional
        Drop components of fewer triangles.

    Returns
    -------
    points : (n + k, 3) ndarray of float64
        The caller's vertices in their order, then ``k`` copies made where
        touching edges were split.
    triangles : (p, 3) ndarray of int64
        The surviving triangles, in input order.
    kept : (p,) ndarray of int64
        The input triangle each output triangle came from.
    steps : dict
        How many triangles each step dropped or flipped, and vertices copied.

    Notes
    -----
    In order: :func:`~geoml_math.geometry.drop_degenerate_faces`, then
    :func:`~geoml_math.geometry.split_touching_edges`, then, per component
    (triangles connected through shared vertices once the touching edges are
    split), orientation and the size filters.

    Examples
    --------
    >>> pts = [[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]]
    >>> inward = [[0, 1, 2], [0, 3, 1], [1, 3, 2], [0, 2, 3]]
    >>> p, t, kept, steps = clean_surface(pts, inward)
    >>> steps["flipped_triangles"], surface_report(p, t)["signed_volume"] > 0
    (4, True)
    """
    pts, tri = as_mesh(points, triangles)
    precision = as_int(precision, "precision")
    if min_area is not None:
        min_area = as_float(min_area, "min_area", nonnegative=True)
    if min_triangles is not None:
        min_triangles = as_int(min_triangles, "min_triangles", minimum=0)
    steps = {
        "dropped_degenerate_or_twinned": 0,
        "split_vertices": 0,
        "flipped_triangles": 0,
        "flipped_components": 0,
        "dropped_small_components": 0,
        "dropped_small_triangles": 0,
    }
    p1, t1 = _g.drop_degenerate_faces(pts, tri, precision)
    kept = _kept_rows(tri, t1)
    steps["dropped_degenerate_or_twinned"] = int(tri.shape[0] - t1.shape[0])

    p2, t2 = _g.split_touching_edges(p1, t1, precision)
    if p2 is p1 and t2 is t1:
        welded, first = _weld_indices(p1, t1, precision)
        n = first.size
        out_pts, out_tri = p1, t1
    else:
        welded, n = t2, p2.shape[0]  # welded vertices plus copies
        out_pts, out_tri = _keep_vertex_order(p1, p2, t2, precision)
        steps["split_vertices"] = int(out_pts.shape[0] - p1.shape[0])
    out_tri = np.array(out_tri, dtype=INDEX)

    count, labels = pieces(welded, n)
    if orient and count:
        closed = _piece_closed(edge_table(welded, n), labels, count)
        volumes = _piece_volumes(out_pts, out_tri, labels, count)
        flip_piece = closed & (volumes < 0)
        flip = flip_piece[labels]
        out_tri[flip] = out_tri[flip][:, [0, 2, 1]]
        steps["flipped_triangles"] = int(flip.sum())
        steps["flipped_components"] = int(flip_piece.sum())
    if count and (min_area is not None or min_triangles is not None):
        keep_piece = np.ones(count, dtype=bool)
        if min_area is not None:
            areas = np.bincount(
                labels, weights=triangle_areas(out_pts, out_tri), minlength=count
            )
            keep_piece &= areas >= min_area
        if min_triangles is not None:
            keep_piece &= np.bincount(labels, minlength=count) >= min_triangles
        keep = keep_piece[labels]
        steps["dropped_small_components"] = int((~keep_piece).sum())
        steps["dropped_small_triangles"] = int((~keep).sum())
        out_tri, kept = out_tri[keep], kept[keep]
    return out_pts, out_tri, kept, steps


def _surface_samples(points, triangles, count, rng) -> np.ndarray:
    """Area-weighted random points on the triangles, plus the used vertices."""
    used = points[_used(triangles, points.shape[0])]
    areas = triangle_areas(points, triangles)
    total = areas.sum()
    if count <= 0 or total <= 0:
        return used
    pick = rng.choice(triangles.shape[0], size=count, p=areas / total)
    u, v = rng.random(count), rng.random(count)
    fold = u + v > 1
    u[fold], v[fold] = 1 - u[fold], 1 - v[fold]
    a, b, c = (points[triangles[pick, k]] for k in range(3))
    return np.concatenate([used, a + u[:, None] * (b - a) + v[:, None] * (c - a)])


def hausdorff(points_a, triangles_a, points_b, triangles_b, *, samples=20000, seed=0):
    """Symmetric Hausdorff distance between two surfaces, by sampling.

    Parameters
    ----------
    points_a, points_b : (n, 3) array_like
        Vertex coordinates of each surface.
    triangles_a, triangles_b : (m, 3) array_like of int
        Their triangles.
    samples : int
        Random points drawn on each surface (area-weighted), besides its
        vertices.
    seed : int
        Seed of the sampling, so a run is repeatable.

    Returns
    -------
    distance : float
        ``max(a_to_b, b_to_a)``.
    a_to_b, b_to_a : float
        The largest distance from a sample of one surface to the other.

    Notes
    -----
    Each surface is sampled at its vertices and at ``samples`` random points;
    the distance from each sample to the other surface is exact (libigl's
    ``point_mesh_squared_distance``, an AABB tree), on coordinates centred on
    the first surface's bounding box so mine-grid offsets cost no digits.  A
    sampled maximum is a lower bound of the true one, short of it by at most
    the distance between neighbouring samples where the farthest point lies
    inside a triangle; where it lies at a vertex (the usual case for shifted
    or deformed copies) it is exact.

    Examples
    --------
    >>> pts = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], dtype=float)
    >>> round(hausdorff(pts, [[0, 1, 2]], pts + [0, 0, 0.25], [[0, 1, 2]])[0], 12)
    0.25
    """
    pa, ta = as_mesh(points_a, triangles_a, allow_empty=False)
    pb, tb = as_mesh(points_b, triangles_b, allow_empty=False)
    samples = as_int(samples, "samples", minimum=0)
    rng = np.random.default_rng(seed)
    used = pa[_used(ta, pa.shape[0])]
    lo, hi = used.min(axis=0), used.max(axis=0)
    centre = 0.5 * (lo + hi)
    pa, pb = pa - centre, pb - centre
    on_a = _surface_samples(pa, ta, samples, rng)
    ab = float(point_mesh_distance(on_a, pb, tb).max())
    on_b = _surface_samples(pb, tb, samples, rng)
    ba = float(point_mesh_distance(on_b, pa, ta).max())
    return max(ab, ba), ab, ba


def compare_surfaces(
    new, reference, *, precision=DEFAULT_PRECISION, samples=20000, seed=0
) -> dict:
    """The report of two surfaces and how far apart they are.

    Parameters
    ----------
    new, reference : tuple of ((n, 3) array_like, (m, 3) array_like of int)
        ``(points, triangles)`` of each.
    precision, samples, seed
        As in :func:`surface_report` and :func:`hausdorff`.

    Returns
    -------
    comparison : dict
        ``new`` and ``reference`` reports, ``hausdorff`` (symmetric),
        ``new_to_reference``, ``reference_to_new``, ``area_difference`` and
        ``volume_difference`` (new minus reference) and the relative ones
        (divided by the reference's magnitude; None where it is zero).
    """
    a = surface_report(*new, precision=precision)
    b = surface_report(*reference, precision=precision)
    h, ab, ba = hausdorff(*new, *reference, samples=samples, seed=seed)
    da = a["area"] - b["area"]
    dv = a["signed_volume"] - b["signed_volume"]
    return {
        "new": a,
        "reference": b,
        "hausdorff": h,
        "new_to_reference": ab,
        "reference_to_new": ba,
        "area_difference": da,
        "volume_difference": dv,
        "relative_area_difference": da / abs(b["area"]) if b["area"] else None,
        "relative_volume_difference": (
            dv / abs(b["signed_volume"]) if b["signed_volume"] else None
        ),
    }
