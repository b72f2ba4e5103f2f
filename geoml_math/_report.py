"""What ``geoml-math clean`` and ``compare`` compute (private).

Arrays in, plain Python values out, built on the public functions of
:mod:`geoml_math.geometry`; the report of one surface is
:func:`geoml_math.validate.validate`'s, whose JSON :func:`surface_report`
gives, so every number in one report speaks of one set of welded vertices.
"""

from __future__ import annotations

import numpy as np

from geoml_math._numeric import DEFAULT_PRECISION, INDEX
from geoml_math._triangles import pieces, triangle_areas, used_vertices
from geoml_math._validation import as_float, as_int, as_mesh
from geoml_math.adapters._distance import point_mesh_distance
from geoml_math.geometry._orient import orientation, orientation_of
from geoml_math.geometry._repair import kept_faces, touching_split
from geoml_math.geometry._slivers import (
    AREA_RATIO,
    MIN_ANGLE,
    check_sliver_thresholds,
    drop_slivers,
    sliver_repair,
)
from geoml_math.geometry._weld import check_precision, weld_groups
from geoml_math.validate import SurfaceReport, validate

__all__ = [
    "surface_report",
    "defects",
    "warnings",
    "clean_surface",
    "deviations",
    "compare_surfaces",
]


def surface_report(points, triangles, *, precision=DEFAULT_PRECISION) -> dict:
    """:func:`geoml_math.validate.validate`'s report as JSON-ready values.

    Examples
    --------
    >>> pts = [[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]]
    >>> tet = [[0, 2, 1], [0, 1, 3], [1, 2, 3], [0, 3, 2]]
    >>> r = surface_report(pts, tet)
    >>> r["closed"], r["open_edges"], round(r["volume"], 6)
    (True, 0, 0.166667)
    """
    return validate(points, triangles, precision=precision).to_json()


def defects(
    report: SurfaceReport, *, require_closed: bool = False, strict: bool = False
) -> list[dict]:
    """The defects of a report as JSON: ``code``, ``count``, ``message``
    (with ``strict``, its warnings too)."""
    found = report.defects(require_closed=require_closed, strict=strict)
    return [d._asdict() for d in found]


def warnings(report: SurfaceReport) -> list[dict]:
    """The warnings of a report as JSON: ``code``, ``count``, ``message``."""
    return [d._asdict() for d in report.warnings()]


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


def _sliver_options(thresholds: dict, precision: int) -> tuple:
    """(area_ratio, min_angle, min_edge) of ``clean_surface``'s keywords,
    checked as :func:`~geoml_math.geometry.drop_slivers` checks them."""
    given = {"area_ratio": AREA_RATIO, "min_angle": MIN_ANGLE, "min_edge": None}
    unknown = set(thresholds) - set(given)
    if unknown:
        raise TypeError(f"unexpected keyword argument {sorted(unknown)[0]!r}")
    given.update(thresholds)
    checked = check_sliver_thresholds(
        given["area_ratio"], given["min_angle"], given["min_edge"], precision
    )
    return checked[:3]


#: What clean_surface counts, in the order its summary gives them.
_CLEAN_STEPS = (
    "dropped_degenerate_or_twinned",
    "split_vertices",
    "flipped_triangles",
    "flipped_components",
    "dropped_small_components",
    "dropped_small_triangles",
    "split_sliver_caps",
    "collapsed_sliver_edges",
    "dropped_slivers",
)


def clean_surface(
    points,
    triangles,
    *,
    precision=DEFAULT_PRECISION,
    orient=True,
    min_area=None,
    min_triangles=None,
    slivers=True,
    **thresholds,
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
        Wind every piece consistently and turn each closed one outward
        (:func:`~geoml_math.geometry._orient.orientation`).
    min_area : float, optional
        Drop components of smaller area.
    min_triangles : int, optional
        Drop components of fewer triangles.
    slivers : bool
        Remove the sliver faces (:func:`~geoml_math.geometry.drop_slivers`):
        a cap by an edge flip with its neighbour across the long edge (or
        dropped where that edge is open), a needle by collapsing its short
        edge; a sliver no repair applies to stays.
    **thresholds
        ``area_ratio``, ``min_angle``, ``min_edge``: what a sliver is, as
        for :func:`~geoml_math.geometry.sliver_faces`.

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
    split), orientation and the size filters, then the slivers.  No vertex
    is added (but the copies of a split) or moved; a cap's neighbour split
    in two is the one new pair of triangles, on existing vertices.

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
    steps = dict.fromkeys(_CLEAN_STEPS, 0)
    # One weld of the points serves every step until a split copies some.
    welding = weld_groups(pts, check_precision(precision))
    alive = kept_faces(tri, welding) if tri.shape[0] else np.zeros(0, bool)
    p1, t1 = pts, tri[alive]
    kept = np.flatnonzero(alive)
    steps["dropped_degenerate_or_twinned"] = int(tri.shape[0] - t1.shape[0])

    split = touching_split(p1, t1, welding) if t1.shape[0] else None
    rep = None  # the welding's first points, while the points are p1
    if split is None:
        group, first = welding
        welded, n = group[t1], first.size
        out_pts, out_tri = p1, t1
        rep = np.take(first, group)
    else:
        p2, t2 = split
        welded, n = t2, p2.shape[0]  # welded vertices plus copies
        out_pts, out_tri = _keep_vertex_order(p1, p2, t2, precision)
        steps["split_vertices"] = int(out_pts.shape[0] - p1.shape[0])
    out_tri = np.array(out_tri, dtype=INDEX)

    count, labels = pieces(welded, n)
    if orient and count:
        # Consistent winding across every manifold edge, then each closed
        # piece outward; split copies weld back, and an edge on three or
        # more triangles separates pieces there, so touching bodies are
        # turned each on its own.
        if rep is None:
            turned = orientation(out_pts, out_tri, precision=precision)
        else:
            turned = orientation_of(out_pts, out_tri, np.take(rep, out_tri), True)
        out_tri = turned.triangles
        steps["flipped_triangles"] = int(turned.flipped.sum())
        steps["flipped_components"] = int(
            np.count_nonzero(np.bincount(labels[turned.flipped], minlength=1))
        )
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
    if slivers and out_tri.shape[0]:
        if rep is None:
            fixed = drop_slivers(out_pts, out_tri, precision=precision, **thresholds)
        else:
            fixed = sliver_repair(out_pts, out_tri, rep, _sliver_options(thresholds,
                                  precision), passes=8)  # fmt: skip
        out_tri, kept = fixed.triangles, kept[fixed.source]
        steps["split_sliver_caps"] = int(fixed.split)
        steps["collapsed_sliver_edges"] = int(fixed.collapsed)
        steps["dropped_slivers"] = int(fixed.dropped)
    return out_pts, out_tri, kept, steps


def _surface_samples(points, triangles, count, rng) -> np.ndarray:
    """Area-weighted random points on the triangles, plus the used vertices."""
    used = points[used_vertices(triangles, points.shape[0])]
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


def _stats(distance: np.ndarray, samples: np.ndarray, centre) -> dict:
    """Mean, 95th percentile and maximum of ``distance``, and where the
    maximum is (the sample, in the caller's coordinates)."""
    at = int(np.argmax(distance))
    return {
        "mean": float(distance.mean()),
        "p95": float(np.percentile(distance, 95)),
        "max": float(distance[at]),
        "max_at": (samples[at] + centre).tolist(),
    }


def deviations(points_a, triangles_a, points_b, triangles_b, *, samples=20000, seed=0):
    """How far each surface is from the other, by sampling, both ways.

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
    a_to_b, b_to_a : dict
        Of the distances from the samples of one surface to the other:
        ``mean``, ``p95`` (95th percentile), ``max`` and ``max_at``, the
        sample (on the first surface named) farthest from the other.

    Notes
    -----
    Each surface is sampled at its vertices and at ``samples`` random points;
    the distance from each sample to the other surface is exact (libigl's
    ``point_mesh_squared_distance``, an AABB tree), on coordinates centred on
    the first surface's bounding box so mine-grid offsets cost no digits.  A
    sampled maximum is a lower bound of the true one, short of it by at most
    the distance between neighbouring samples where the farthest point lies
    inside a triangle; where it lies at a vertex (the usual case for shifted
    or deformed copies) it is exact.  The symmetric Hausdorff distance is the
    larger ``max``.

    Examples
    --------
    >>> pts = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0]], dtype=float)
    >>> ab, ba = deviations(pts, [[0, 1, 2]], pts + [0, 0, 0.25], [[0, 1, 2]])
    >>> round(ab["max"], 12), round(ba["mean"], 12)
    (0.25, 0.25)
    """
    pa, ta = as_mesh(points_a, triangles_a, allow_empty=False)
    pb, tb = as_mesh(points_b, triangles_b, allow_empty=False)
    samples = as_int(samples, "samples", minimum=0)
    rng = np.random.default_rng(seed)
    used = pa[used_vertices(ta, pa.shape[0])]
    centre = 0.5 * (used.min(axis=0) + used.max(axis=0))
    pa, pb = pa - centre, pb - centre
    on_a = _surface_samples(pa, ta, samples, rng)
    ab = _stats(point_mesh_distance(on_a, pb, tb), on_a, centre)
    on_b = _surface_samples(pb, tb, samples, rng)
    ba = _stats(point_mesh_distance(on_b, pa, ta), on_b, centre)
    return ab, ba


def compare_surfaces(
    new, reference, *, precision=DEFAULT_PRECISION, samples=20000, seed=0
) -> dict:
    """The report of two surfaces and how far apart they are.

    Parameters
    ----------
    new, reference : tuple of ((n, 3) array_like, (m, 3) array_like of int)
        ``(points, triangles)`` of each.
    precision, samples, seed
        As in :func:`surface_report` and :func:`deviations`.

    Returns
    -------
    comparison : dict
        ``new`` and ``reference`` reports; ``hausdorff`` (symmetric),
        ``new_to_reference`` and ``reference_to_new`` (the largest distance
        each way) and ``deviation``, the statistics of :func:`deviations`
        both ways (``reference_to_new.max_at`` is where on the reference the
        reference is farthest from the new surface); ``area_difference``
        (new minus reference) and ``relative_area_difference`` (divided by
        the reference's; None where it is zero); ``volume_difference`` and
        ``relative_volume_difference`` only where both have a volume (closed,
        manifold, consistently wound), else None with ``no_volume_difference``
        saying which has none.
    """
    a = surface_report(*new, precision=precision)
    b = surface_report(*reference, precision=precision)
    ab, ba = deviations(*new, *reference, samples=samples, seed=seed)
    da = a["area"] - b["area"]
    if a["volume"] is not None and b["volume"] is not None:
        dv = a["volume"] - b["volume"]
        rel_v = dv / b["volume"] if b["volume"] else None
        why = None
    else:
        dv = rel_v = None
        why = [k for k, r in (("new", a), ("reference", b)) if r["volume"] is None]
    return {
        "new": a,
        "reference": b,
        "hausdorff": max(ab["max"], ba["max"]),
        "new_to_reference": ab["max"],
        "reference_to_new": ba["max"],
        "deviation": {"new_to_reference": ab, "reference_to_new": ba},
        "area_difference": da,
        "relative_area_difference": da / abs(b["area"]) if b["area"] else None,
        "volume_difference": dv,
        "relative_volume_difference": rel_v,
        "no_volume_difference": why,
    }
