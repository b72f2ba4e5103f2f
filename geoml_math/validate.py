"""Validation of a triangulated surface: the report ``geoml-math check`` prints.

:func:`validate` returns a :class:`SurfaceReport`, a frozen value of plain
numbers and NumPy arrays, so a script gets what the command prints without
reading its output; ``geoml-math check`` prints from it and its ``--json``
is :meth:`SurfaceReport.to_json`.  Everything is judged on one welding of the
vertices, the one :func:`geoml_math.plot.plot_defects` draws.

A *component* is a set of triangles connected through shared welded
vertices.  A component has a volume only when the number means something: it
is closed (no edge on one triangle), manifold (no edge on three or more),
consistently wound (no edge walked twice the same way) and, where the check
is available, free of crossing triangles; otherwise its volume is ``None``
and :attr:`ComponentReport.no_volume` says why, with the codes of
:data:`NO_VOLUME_REASONS`.  Areas and volumes are taken on coordinates
centred on the welded vertices each component uses, so vertices that no
triangle uses shift nothing, and mine-grid offsets cost no digits.

:func:`validate_file` reads a file and validates it whole and layer by
layer (:func:`layer_reports`, every layer in one batch).  (The module is
long because it is one public page: the report values and the functions that
fill them; the arrays behind them live in ``geometry/_defects.py`` and
``geometry/_layered.py``.)
"""

from __future__ import annotations

import os
from collections.abc import Callable, Sequence
from dataclasses import dataclass, field
from typing import Any, NamedTuple

import numpy as np
from numpy.typing import ArrayLike, NDArray

from geoml_math._loading import layer_arrays, load_surface
from geoml_math._numeric import DEFAULT_PRECISION, FLOAT, INDEX
from geoml_math._triangles import used_vertices
from geoml_math._typing import MeshLike
from geoml_math._validation import as_int
from geoml_math.adapters._convert import mesh_pair
from geoml_math.adapters._dxf_entities import MAX_INSERT_DEPTH, MAX_INSERTED
from geoml_math.geometry import bounding_box, single_valued
from geoml_math.geometry._defects import (
    PieceMeasures,
    defect_locations,
    piece_measures,
)
from geoml_math.geometry._intersect import crossing_pairs
from geoml_math.geometry._layered import (
    LayerDefects,
    layer_defects,
    layers_fit_blocks,
    select_layers,
)
from geoml_math.geometry._slivers import (
    AREA_RATIO,
    MIN_ANGLE,
    check_sliver_thresholds,
    measure_slivers,
)
from geoml_math.geometry._weld import check_precision

__all__ = [
    "SCHEMA_VERSION",
    "DEFECT_CODES",
    "NO_VOLUME_REASONS",
    "WARNING_CODES",
    "SOUP_SHARE",
    "SOUP_MIN_SINGLES",
    "MAX_CROSSING_PAIRS",
    "LISTED_CROSSING_PAIRS",
    "Defect",
    "ComponentReport",
    "SurfaceReport",
    "FileReport",
    "validate",
    "validate_file",
]

#: The version of the JSON written by :meth:`SurfaceReport.to_json` and
#: ``geoml-math --json`` (``geoml_math/schema/report-1.json``).  A field
#: added keeps the version; one renamed, removed or changed in meaning
#: raises it.
SCHEMA_VERSION = 1

#: Stable defect codes, in report order: (one, many) of what each counts.
#: ``open_edges`` is a defect only when a closed body is required.
DEFECT_CODES = {
    "open_edges": ("open edge", "open edges"),
    "reversed_edges": ("reversed edge", "reversed edges"),
    "degenerate_faces": ("degenerate face", "degenerate faces"),
    "sliver_faces": ("sliver face", "sliver faces"),
    "twinned_face_groups": ("twinned face group", "twinned face groups"),
    "edges_on_3_faces": ("edge on 3 faces", "edges on 3 faces"),
    "touching_edges": ("touching edge (on 4 faces)", "touching edges (on 4 faces)"),
    "edges_on_5_or_more_faces": (
        "edge on 5 or more faces",
        "edges on 5 or more faces",
    ),
    "self_intersections": (
        "pair of crossing triangles",
        "pairs of crossing triangles",
    ),
    "inward_components": (
        "closed component wound inward",
        "closed components wound inward",
    ),
}

#: The search for crossing triangles stops once it has found more pairs than
#: this (:func:`validate`'s ``max_crossing_pairs``): about a second on this
#: library's test machine, where 8,000 copies of one triangle, which cross
#: in 32 million pairs, would take a minute to search through and more to
#: list.  The count is then reported as a lower bound ("at least").
MAX_CROSSING_PAIRS = 100_000

#: The crossing pairs a report keeps and its JSON lists, the first in
#: ``(i, j)`` order (:func:`validate`'s ``listed_crossing_pairs``); the
#: count of them all is kept beside.
LISTED_CROSSING_PAIRS = 1_000

#: Stable warning codes: what is suspicious but not a defect (``check``
#: exits 0 on it unless ``--strict``) -> what it means.
WARNING_CODES = {
    "triangle_soup": "most components are single triangles sharing no welded "
    "vertex: a surface that lost its connectivity (copies of a vertex further "
    "apart than the weld's precision, or triangles never joined)",
}

#: A surface is a *triangle soup* (:attr:`SurfaceReport.soup`) when more
#: than this share of its components are single triangles ...
SOUP_SHARE = 0.5
#: ... and there are at least this many of them (three loose triangles
#: beside a body are a defect's business, not a soup).
SOUP_MIN_SINGLES = 10

#: (one, many) of every count :func:`counted` phrases: the defects and
#: the twinned faces (the triangles of the twinned face groups).
LABELS = {**DEFECT_CODES, "twinned_faces": ("twinned face", "twinned faces")}

#: Why a component has no volume: code -> what it means.
NO_VOLUME_REASONS = {
    "open": "it has open edges (a sheet, or a body with holes)",
    "non_manifold": "an edge of it is on three or more triangles",
    "inconsistent_winding": "its triangles are not wound consistently",
    "self_intersecting": "a triangle of it crosses another (of it, or of "
    "another component)",
    "crossing_search_stopped": "the search for crossing triangles stopped at "
    "its budget (max_crossing_pairs) before finding one in it, so it may "
    "still have some",
}


def counted(count: int, code: str, *, at_least: bool = False) -> str:
    """``count`` things of kind ``code`` (of :data:`LABELS`), as a phrase,
    the count with thousands separators; ``at_least``: it is a lower bound.

    Examples
    --------
    >>> counted(1, "open_edges"), counted(3, "open_edges")
    ('1 open edge', '3 open edges')
    >>> counted(100001, "self_intersections", at_least=True)
    'at least 100,001 pairs of crossing triangles'
    """
    return f"{'at least ' * at_least}{count:,} {LABELS[code][count != 1]}"


class Defect(NamedTuple):
    """One kind of defect found: its stable ``code``, ``count`` and message."""

    code: str
    # A field named as tuple's method (the JSON's "count"): mypy objects.
    count: int  # type: ignore[assignment]
    message: str


@dataclass(frozen=True)
class ComponentReport:
    """One component of a :class:`SurfaceReport` (triangles connected through
    shared welded vertices), numbered in order of its first triangle."""

    #: Its number, ``0 .. components - 1``.
    index: int
    #: How many triangles it has.
    triangles: int
    #: No edge on a single triangle.
    closed: bool
    #: No edge on three or more triangles.
    manifold: bool
    #: No edge walked twice the same way.
    consistently_wound: bool
    #: A triangle of it crosses another; None when not looked for, or when
    #: the search stopped at its budget before finding one in it.
    self_intersecting: bool | None
    #: Its area, in square coordinate units.
    area: float
    #: What it encloses (positive), or None where that means nothing.
    volume: float | None
    #: The signed volume (negative when wound inward), None with ``volume``.
    signed_volume: float | None
    #: The codes of :data:`NO_VOLUME_REASONS` that apply; empty with a volume.
    no_volume: tuple[str, ...]

    @property
    def outward(self) -> bool | None:
        """True when it has a volume and faces outward, None without one."""
        if self.volume is None or self.signed_volume is None:
            return None
        return self.signed_volume > 0

    def to_json(self) -> dict[str, Any]:
        """The component as JSON-ready plain values."""
        return {
            "index": self.index,
            "triangles": self.triangles,
            "closed": self.closed,
            "manifold": self.manifold,
            "consistently_wound": self.consistently_wound,
            "self_intersecting": self.self_intersecting,
            "area": self.area,
            "volume": self.volume,
            "signed_volume": self.signed_volume,
            "outward": self.outward,
            "no_volume": list(self.no_volume),
        }


@dataclass(frozen=True, eq=False)
class SurfaceReport:
    """What :func:`validate` found on one surface; every field plain.

    Counts are of welded vertices and edges (``precision``); the edge counts
    are those of :func:`geoml_math.geometry.edge_defects`.
    """

    vertices: int  #: Vertices given (used or not).
    welded_vertices: int  #: Distinct welded vertices the triangles use.
    triangles: int  #: Triangles given.
    open_edges: int  #: Undirected edges on one triangle.
    reversed_edges: int  #: Directed edges walked more than once.
    degenerate_faces: int  #: Triangles with two corners on one vertex.
    twinned_face_groups: int  #: Groups of triangles on the same 3 vertices.
    twinned_faces: int  #: Triangles in those groups.
    #: (k,) int64: the sliver faces (:func:`geoml_math.geometry.sliver_faces`:
    #: three distinct welded corners, and collinear, flat, sharp or short),
    #: ascending.
    sliver_faces: NDArray[np.int64] = field(repr=False)
    #: (k, 2) int64: pairs of triangles that cross
    #: (:func:`geoml_math.geometry.crossing_pairs`), ``i < j``, sorted: the
    #: first ``listed_crossing_pairs`` (:data:`LISTED_CROSSING_PAIRS`) of
    #: those found, all of them when there are no more (compare
    #: :attr:`self_intersections`); None when not looked for
    #: (``intersections=False``).  When the search stopped at its budget,
    #: the first of those found, not necessarily the lowest numbered.
    crossing_pairs: NDArray[np.int64] | None = field(repr=False)
    #: The number of crossing pairs found, None when not looked for; a lower
    #: bound when :attr:`crossing_search_complete` is False.
    self_intersections: int | None
    #: True: every crossing pair was found; False: the search stopped at
    #: its budget (``max_crossing_pairs``), so there are at least
    #: :attr:`self_intersections`; None when not looked for.
    crossing_search_complete: bool | None
    #: Non-manifold edges by the number of triangles on them:
    #: ``{"3": ..., "4": ..., "5+": ...}`` (on four: two pieces touching).
    edge_valence: dict[str, int] = field(repr=False)
    #: One entry per component.
    components: tuple[ComponentReport, ...] = field(repr=False)
    single_valued: bool = False  #: One height over each (x, y).
    area: float = 0.0  #: Total area.
    #: (2, 3) float64 lowest and highest corner of the used vertices, or
    #: None without triangles.
    box: NDArray[np.float64] | None = field(default=None, repr=False)
    diagonal: float = 0.0  #: Length of the box's diagonal.

    @property
    def closed(self) -> bool:
        """Some triangles, and no open edge anywhere."""
        return self.triangles > 0 and self.open_edges == 0

    @property
    def touching_edges(self) -> int:
        """Edges on exactly four triangles."""
        return self.edge_valence["4"]

    @property
    def volume(self) -> float | None:
        """The components' volumes added, None unless every one has one."""
        vols = [c.volume for c in self.components]
        known = [v for v in vols if v is not None]
        return float(sum(known)) if vols and len(known) == len(vols) else None

    @property
    def signed_volume(self) -> float | None:
        """The components' signed volumes added, None as :attr:`volume`."""
        if self.volume is None:
            return None
        return float(
            sum(c.signed_volume for c in self.components if c.signed_volume is not None)
        )

    @property
    def no_volume(self) -> tuple[str, ...]:
        """Why :attr:`volume` is None: the components' reasons, in code order
        (``"no_triangles"`` without any)."""
        if not self.components:
            return ("no_triangles",)
        found = {r for c in self.components for r in c.no_volume}
        return tuple(r for r in NO_VOLUME_REASONS if r in found)

    @property
    def inward_components(self) -> int:
        """Components with a volume whose triangles face inward."""
        return sum(c.outward is False for c in self.components)

    @property
    def single_triangle_components(self) -> int:
        """Components of one triangle (sharing no welded vertex with any
        other triangle)."""
        return sum(c.triangles == 1 for c in self.components)

    @property
    def soup(self) -> bool:
        """A triangle soup: more than :data:`SOUP_SHARE` of the components
        are single triangles, and at least :data:`SOUP_MIN_SINGLES` of them."""
        k = self.single_triangle_components
        return k >= SOUP_MIN_SINGLES and k > SOUP_SHARE * len(self.components)

    def warnings(self) -> tuple[Defect, ...]:
        """What is suspicious but not a defect, in :data:`WARNING_CODES`
        order (empty: nothing): ``triangle_soup``, counting the single
        triangles."""
        if not self.soup:
            return ()
        k, n = self.single_triangle_components, len(self.components)
        message = (
            f"a triangle soup: {k:,} of {n:,} components are single "
            "triangles, sharing no vertex once welded"
        )
        return (Defect("triangle_soup", k, message),)

    def defects(
        self, *, require_closed: bool = False, strict: bool = False
    ) -> tuple[Defect, ...]:
        """The defects found, in :data:`DEFECT_CODES` order (empty: none).

        Open edges are a defect only with ``require_closed``: a fault or a
        topographic sheet has them by nature.  A surface without triangles
        is the defect ``no_triangles``.  With ``strict``, the
        :meth:`warnings` are defects too, last.
        """
        counts = {
            "open_edges": self.open_edges if require_closed else 0,
            "reversed_edges": self.reversed_edges,
            "degenerate_faces": self.degenerate_faces,
            "sliver_faces": int(self.sliver_faces.size),
            "twinned_face_groups": self.twinned_face_groups,
            "edges_on_3_faces": self.edge_valence["3"],
            "touching_edges": self.edge_valence["4"],
            "edges_on_5_or_more_faces": self.edge_valence["5+"],
            "self_intersections": self.self_intersections or 0,
            "inward_components": self.inward_components,
        }
        at_least = {"self_intersections": self.crossing_search_complete is False}
        found = [
            Defect(k, n, counted(n, k, at_least=at_least.get(k, False)))
            for k, n in counts.items()
            if n
        ]
        if self.triangles == 0:
            found.insert(0, Defect("no_triangles", 1, "no triangles"))
        return tuple(found) + (self.warnings() if strict else ())

    def to_json(self) -> dict[str, Any]:
        """The report as JSON-ready plain values: the ``report`` of one file
        (or layer) in the schema of :data:`SCHEMA_VERSION`."""
        box = self.box
        return {
            "vertices": self.vertices,
            "welded_vertices": self.welded_vertices,
            "triangles": self.triangles,
            "open_edges": self.open_edges,
            "reversed_edges": self.reversed_edges,
            "degenerate_faces": self.degenerate_faces,
            "sliver_faces": int(self.sliver_faces.size),
            "sliver_face_ids": self.sliver_faces.tolist(),
            "twinned_face_groups": self.twinned_face_groups,
            "twinned_faces": self.twinned_faces,
            "edge_valence": dict(self.edge_valence),
            "touching_edges": self.touching_edges,
            "self_intersections": self.self_intersections,
            "crossing_search_complete": self.crossing_search_complete,
            "crossing_pairs": (
                None if self.crossing_pairs is None else self.crossing_pairs.tolist()
            ),
            "components": len(self.components),
            "single_triangle_components": self.single_triangle_components,
            "soup": self.soup,
            "closed_components": sum(c.closed for c in self.components),
            "inward_components": self.inward_components,
            "closed": self.closed,
            "single_valued": self.single_valued,
            "area": self.area,
            "volume": self.volume,
            "signed_volume": self.signed_volume,
            "no_volume": list(self.no_volume) if self.volume is None else [],
            "per_component": [c.to_json() for c in self.components],
            "bounding_box": {
                "min": None if box is None else box[0].tolist(),
                "max": None if box is None else box[1].tolist(),
                "diagonal": self.diagonal,
            },
        }


def component_reports(
    found: PieceMeasures,
    looked: bool,
    start: int = 0,
    stop: int | None = None,
    *,
    complete: bool = True,
) -> tuple[ComponentReport, ...]:
    """The :class:`ComponentReport` of each piece measured (of pieces
    ``start`` to ``stop``, numbered from 0); ``looked``: whether crossings
    were looked for; ``complete``: whether that search was (else a piece
    where none was found may still have some: no volume, and
    ``self_intersecting`` None)."""
    part = slice(start, found.sizes.size if stop is None else stop)
    flags = zip(*(f[part].tolist() for f in found[:4]))
    out = []
    for i, (flag, size, area, signed) in enumerate(
        zip(flags, found.sizes[part].tolist(), found.area[part].tolist(),
            found.signed_volume[part].tolist())
    ):  # fmt: skip
        reasons = tuple(r for r, bad in zip(NO_VOLUME_REASONS, flag) if bad)
        unknown = looked and not complete and not flag[3]
        if unknown:
            reasons += ("crossing_search_stopped",)
        vol = None if reasons else signed
        out.append(
            ComponentReport(
                index=i,
                triangles=size,
                closed=not flag[0],
                manifold=not flag[1],
                consistently_wound=not flag[2],
                self_intersecting=flag[3] if looked and not unknown else None,
                area=area,
                volume=None if vol is None else abs(vol),
                signed_volume=vol,
                no_volume=reasons,
            )
        )
    return tuple(out)


#: The phases of :func:`validate`, in order, as its ``progress`` names them.
PHASES = ("weld", "edges", "slivers", "intersections", "components")


def _phases(progress):
    """``step(phase)`` calling ``progress(phase, done, total)`` over
    :data:`PHASES` (``step(None)``: all done); a no-op without progress."""
    n = len(PHASES)
    if progress is None:
        return lambda phase: None
    return lambda p: progress(p or PHASES[-1], n if p is None else PHASES.index(p), n)


#: ``progress(stage, done, total)``: what :func:`validate` and
#: :func:`validate_file` report their progress to.
Progress = Callable[[str, int, int], object]


def check_crossing_budget(
    max_crossing_pairs: int | None, listed_crossing_pairs: int | None
) -> tuple[int | None, int | None]:
    """The two budgets of the crossing search, checked: whole numbers >= 0,
    or None (no bound)."""

    def count(value: int | None, name: str) -> int | None:
        return None if value is None else as_int(value, name, minimum=0)

    return (
        count(max_crossing_pairs, "max_crossing_pairs"),
        count(listed_crossing_pairs, "listed_crossing_pairs"),
    )


class Crossings(NamedTuple):
    """What the crossing search found, as a report keeps it."""

    #: (k, 2) int64: every pair found (what marks the components).
    found: NDArray[np.int64]
    #: The search ran to its end.
    complete: bool
    #: The first ``listed_crossing_pairs`` of ``found``.
    listed: NDArray[np.int64]


def crossings_of(
    found: NDArray[np.int64], complete: bool, listed_crossing_pairs: int | None
) -> Crossings:
    """:class:`Crossings` of the sorted pairs ``found`` (``complete``: the
    search ran to its end), with the first ``listed_crossing_pairs`` kept."""
    n = listed_crossing_pairs
    listed = found if n is None or found.shape[0] <= n else found[:n].copy()
    return Crossings(found, complete, listed)


def _crossings(pts, tri, precision, max_pairs, listed) -> Crossings:
    """:func:`crossing_pairs` under its budget: complete unless more than
    ``max_pairs`` were found (then the search may have stopped)."""
    found = crossing_pairs(pts, tri, precision=precision, max_pairs=max_pairs)
    complete = max_pairs is None or found.shape[0] <= max_pairs
    return crossings_of(found, complete, listed)


def validate(
    points: ArrayLike | MeshLike,
    triangles: ArrayLike | None = None,
    *,
    precision: int = DEFAULT_PRECISION,
    area_ratio: float = AREA_RATIO,
    min_angle: float = MIN_ANGLE,
    min_edge: float | None = None,
    intersections: bool = True,
    max_crossing_pairs: int | None = MAX_CROSSING_PAIRS,
    listed_crossing_pairs: int | None = LISTED_CROSSING_PAIRS,
    progress: Progress | None = None,
) -> SurfaceReport:
    """Validate a triangulated surface: its defects, components and volume.

    Parameters
    ----------
    points : (n, 3) array_like, or a mesh
        Vertex coordinates; or the whole surface (a Trimesh, a PolyData, a
        ``read_dxf`` result, a ``(points, triangles)`` tuple), no triangles.
    triangles : (m, 3) array_like of int, optional
        Vertex indices; left out when ``points`` is a whole mesh.
    precision : int, default 6
        Decimal places vertices are welded to, as in
        :func:`geoml_math.geometry.weld`.
    area_ratio, min_angle, min_edge : float
        What a sliver face is, as for :func:`geoml_math.geometry.sliver_faces`
        (area under ``area_ratio`` times the longest edge squared, smallest
        angle under ``min_angle`` degrees, shortest edge under ``min_edge``,
        by default ten units of the weld's last place; 0 turns a test off).
    intersections : bool, default True
        Look for crossing triangles (:func:`geoml_math.geometry.crossing_pairs`,
        exact predicates on centred coordinates; about a second per million
        triangles).  Without, ``crossing_pairs`` is None and a volume is
        given without that check.
    max_crossing_pairs : int or None, default :data:`MAX_CROSSING_PAIRS`
        The search's budget: it stops once more than this many crossing
        pairs are found (None: no bound).  The report then says
        ``crossing_search_complete=False``, its ``self_intersections`` is a
        lower bound, and a component in which none was found has no volume
        (``"crossing_search_stopped"``): it may still have some.
    listed_crossing_pairs : int or None, default :data:`LISTED_CROSSING_PAIRS`
        The crossing pairs kept in the report (and listed in its JSON): the
        first, in ``(i, j)`` order (None: all found).
        ``self_intersections`` counts them all.
    progress : callable, optional
        Called as ``progress(phase, done, total)`` as each phase of
        :data:`PHASES` begins (``done`` phases finished of ``total``), and
        once more with ``done == total`` at the end.

    Returns
    -------
    report : SurfaceReport
        Counts, one :class:`ComponentReport` per component, area, volume
        (None unless every component has one), bounding box.

    Raises
    ------
    ValueError
        If the mesh, ``precision``, a sliver threshold or a budget is invalid.
    TypeError
        If a budget is not a whole number (or None).

    Notes
    -----
    Degenerate: two corners on one welded vertex.  Twinned face groups:
    non-degenerate faces on the same three welded vertices, either
    orientation, counted once per group.  Edge valence: the number of
    triangle sides on an undirected welded edge (a degenerate triangle's
    side counts too); two on every edge of a closed manifold surface.

    Examples
    --------
    A tetrahedron, and the same with one triangle flipped:

    >>> pts = [[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]]
    >>> tet = [[0, 2, 1], [0, 1, 3], [1, 2, 3], [0, 3, 2]]
    >>> r = validate(pts, tet)
    >>> r.closed, r.open_edges, round(r.volume, 6), r.defects()
    (True, 0, 0.166667, ())
    >>> r = validate(pts, [[0, 1, 2]] + tet[1:])
    >>> r.volume, r.no_volume, [d.code for d in r.defects()]
    (None, ('inconsistent_winding',), ['reversed_edges'])
    """
    pts, tri = mesh_pair(points, triangles)
    precision = check_precision(precision)
    thresholds = check_sliver_thresholds(area_ratio, min_angle, min_edge, precision)
    budget = check_crossing_budget(max_crossing_pairs, listed_crossing_pairs)
    step = _phases(progress)
    found = defect_locations(pts, tri, precision, progress=step)
    m = tri.shape[0]
    box: NDArray[np.float64] | None = None
    diagonal, used = 0.0, np.zeros(0, dtype=INDEX)
    if m:
        used = used_vertices(found.welded, found.vertices.shape[0])
        box, diagonal = bounding_box(found.vertices[used])
        box = np.asarray(box, dtype=FLOAT)
    step("slivers")
    slivers = measure_slivers(pts, tri, found.representatives, *thresholds[:3])
    step("intersections")
    cross = _crossings(pts, tri, precision, *budget) if intersections else None
    step("components")
    comps: tuple[ComponentReport, ...] = ()
    if m:
        comps = component_reports(
            piece_measures(
                found.vertices, found.welded, found.labels, found.pieces,
                None if cross is None else cross.found, found.edges,
            ),
            cross is not None,
            complete=cross is None or cross.complete,
        )  # fmt: skip
    report = SurfaceReport(
        vertices=int(pts.shape[0]),
        welded_vertices=len(used),
        triangles=int(m),
        open_edges=int(found.open_edges.size),
        reversed_edges=int(found.reversed_half_edges.size),
        degenerate_faces=int(found.degenerate.sum()),
        twinned_face_groups=found.twin_groups,
        twinned_faces=int(found.twinned.sum()),
        sliver_faces=np.flatnonzero(slivers.sliver).astype(INDEX, copy=False),
        **_crossing_fields(cross),
        edge_valence=found.valence.counts(),
        components=comps,
        single_valued=bool(single_valued(pts, tri)),
        area=float(sum(c.area for c in comps)),
        box=box,
        diagonal=float(diagonal),
    )
    step(None)
    return report


def _crossing_fields(cross: Crossings | None) -> dict[str, Any]:
    """The :class:`SurfaceReport` fields of a crossing search (None: not
    looked for)."""
    if cross is None:
        return dict.fromkeys(
            ("crossing_pairs", "self_intersections", "crossing_search_complete")
        )
    return {
        "crossing_pairs": cross.listed,
        "self_intersections": int(cross.found.shape[0]),
        "crossing_search_complete": cross.complete,
    }


@dataclass(frozen=True, eq=False)
class FileReport:
    """What :func:`validate_file` found in one file; plain values, picklable."""

    #: The file, as given.
    file: str
    #: ``"dxf"``, ``"obj"``, ``"ply"``, ``"stl"`` or ``"off"``.
    format: str
    #: DXF: ``{type: {"entities": e, "faces": f}}`` per entity type read, in
    #: file order; None for other formats.
    entities: dict[str, dict[str, int]] | None
    #: The whole file's surface.
    report: SurfaceReport
    #: DXF: layer name -> the report of that layer alone (its triangles and
    #: the vertices they use), layers in order of their first triangle; None
    #: for other formats.
    layers: dict[str, SurfaceReport] | None


def validate_file(
    path: str | os.PathLike[str],
    *,
    layers: str | Sequence[str] | None = None,
    precision: int = DEFAULT_PRECISION,
    intersections: bool = True,
    area_ratio: float = AREA_RATIO,
    min_angle: float = MIN_ANGLE,
    min_edge: float | None = None,
    max_crossing_pairs: int | None = MAX_CROSSING_PAIRS,
    listed_crossing_pairs: int | None = LISTED_CROSSING_PAIRS,
    max_insert_depth: int = MAX_INSERT_DEPTH,
    max_inserted: int = MAX_INSERTED,
    progress: Progress | None = None,
) -> FileReport:
    """Read a surface file and validate it, and each of its layers.

    What ``geoml-math check`` does for one file, as a module-level function
    of plain arguments returning a picklable value: it can be mapped over
    many paths in processes or on a Dask cluster.

    Parameters
    ----------
    path : str or os.PathLike
        A DXF, OBJ, PLY, STL or OFF file (by its suffix).
    layers : str or sequence of str, optional
        DXF only: validate only these layers (matched ignoring case).
    precision, intersections, area_ratio, min_angle, min_edge
        As for :func:`validate`.
    max_crossing_pairs, listed_crossing_pairs : int or None
        As for :func:`validate`, for the file and for each layer.
    max_insert_depth, max_inserted : int
        DXF only: the bounds on INSERTs of
        :func:`geoml_math.adapters.read_dxf` (a deeper chain, or more
        faces brought in, is a ValueError).
    progress : callable, optional
        Called as ``progress(stage, done, total)``: the reader's stages, then
        :func:`validate`'s phases for the whole file, then ``"layers"``
        (layers done of the file's layers).

    Returns
    -------
    FileReport
        ``file``, ``format``, ``entities``, ``report`` (the whole file) and
        ``layers`` (a :class:`SurfaceReport` per layer, or None).

    Raises
    ------
    ValueError
        If an option is invalid (before the file is read), or the file cannot
        be read (the reader's message names the file).
    FileNotFoundError
        If there is no such file.

    Examples
    --------
    >>> import tempfile, pathlib
    >>> from geoml_math.adapters import write_dxf
    >>> out = pathlib.Path(tempfile.mkdtemp()) / "tri.dxf"
    >>> _ = write_dxf(out, [[0, 0, 0], [1, 0, 0], [0, 1, 0]], [[0, 1, 2]])
    >>> found = validate_file(out)
    >>> found.format, found.report.triangles, found.report.open_edges
    ('dxf', 1, 3)
    >>> list(found.layers)
    ['0']
    """
    # The options checked before a large file is read, not after.
    options = checked_options(
        dict(
            precision=precision,
            intersections=intersections,
            area_ratio=area_ratio,
            min_angle=min_angle,
            min_edge=min_edge,
            max_crossing_pairs=max_crossing_pairs,
            listed_crossing_pairs=listed_crossing_pairs,
        )
    )
    loaded = load_surface(
        path,
        layers=layers,
        progress=progress,
        max_insert_depth=max_insert_depth,
        max_inserted=max_inserted,
    )
    return file_report_of(path, loaded, options, progress)


def checked_options(options: dict[str, Any]) -> dict[str, Any]:
    """:func:`validate`'s options as :func:`validate_file` takes them (every
    one of ``precision``, ``intersections``, ``area_ratio``, ``min_angle``,
    ``min_edge``, ``max_crossing_pairs``, ``listed_crossing_pairs``),
    checked (a ValueError naming the option) and completed, for
    :func:`file_report_of`."""
    precision = check_precision(options["precision"])
    area_ratio, min_angle, min_edge, _ = check_sliver_thresholds(
        options["area_ratio"], options["min_angle"], options["min_edge"], precision
    )
    max_pairs, listed = check_crossing_budget(
        options["max_crossing_pairs"], options["listed_crossing_pairs"]
    )
    return {
        "precision": precision,
        "intersections": bool(options["intersections"]),
        "area_ratio": area_ratio,
        "min_angle": min_angle,
        "min_edge": min_edge,
        "max_crossing_pairs": max_pairs,
        "listed_crossing_pairs": listed,
    }


def file_report_of(
    path: str | os.PathLike[str],
    loaded: Any,
    options: dict[str, Any],
    progress: Progress | None = None,
) -> FileReport:
    """:func:`validate_file`'s report of a surface already read
    (``loaded``: what :func:`geoml_math._loading.load_surface` returns),
    ``options`` from :func:`checked_options`: so that ``check --plot`` draws
    the very mesh it reports on, read once."""
    report = validate(loaded.points, loaded.triangles, progress=progress, **options)
    per_layer = None
    if loaded.layers is not None and _one_layer_on_every_point(loaded):
        # That layer alone is the file: its report is the file's.
        per_layer = {str(loaded.layers[0]): report}
        if progress is not None:
            progress("layers", 1, 1)
    elif loaded.layers is not None:
        per_layer = layer_reports(
            loaded.points, loaded.triangles, loaded.layers, progress=progress, **options
        )
    return FileReport(
        file=str(path),
        format=loaded.format,
        entities=loaded.entity_counts,
        report=report,
        layers=per_layer,
    )


def _one_layer_on_every_point(loaded) -> bool:
    """One layer, whose triangles use every point: the layer is the file."""
    layers, tri = loaded.layers, loaded.triangles
    return bool(
        tri.shape[0]
        and (layers == layers[0]).all()
        and used_vertices(tri, loaded.points.shape[0]).size == loaded.points.shape[0]
    )


def layer_reports(
    points: ArrayLike | MeshLike,
    triangles: ArrayLike | None = None,
    layers: ArrayLike | None = None,
    *,
    progress: Progress | None = None,
    max_crossing_pairs: int | None = MAX_CROSSING_PAIRS,
    listed_crossing_pairs: int | None = LISTED_CROSSING_PAIRS,
    **options: Any,
) -> dict[str, SurfaceReport]:
    """A :class:`SurfaceReport` per layer of a surface, each :func:`validate`
    of the layer alone (its triangles and the points they use).

    ``points, triangles`` are the arrays or one whole mesh (as for
    :func:`validate`); ``layers`` (m,) names the layer of each triangle (by
    default a ``read_dxf`` result's own ``triangle_layers``); ``options`` are
    :func:`validate`'s, checked.  The layers go in one batch
    (:mod:`geoml_math.geometry._layered`) where their extent allows, alone
    otherwise; the dict is in order of each layer's first triangle.  Each
    layer's crossing search has the budget ``max_crossing_pairs``, as in
    :func:`validate`.
    """
    if layers is None:
        layers = getattr(points, "triangle_layers", None)
        if layers is None:
            raise TypeError(
                "layers is missing: give the layer of each triangle, or a "
                "mesh read_dxf returned (it knows its layers)"
            )
    pts, tri = mesh_pair(points, triangles)
    names, pts, tri, ps, ts = layer_arrays(pts, tri, np.asarray(layers))
    precision = check_precision(options.pop("precision", DEFAULT_PRECISION))
    area_ratio, min_angle, min_edge, _ = check_sliver_thresholds(
        options.pop("area_ratio", AREA_RATIO),
        options.pop("min_angle", MIN_ANGLE),
        options.pop("min_edge", None),
        precision,
    )
    looked = bool(options.pop("intersections", True))
    if options:
        raise TypeError(f"layer_reports got unexpected options {sorted(options)}")
    options = {
        "precision": precision,
        "area_ratio": area_ratio,
        "min_angle": min_angle,
        "min_edge": min_edge,
        "intersections": looked,
    }
    if progress is not None:
        progress("layers", 0, names.size)
    fit = layers_fit_blocks(pts, ps, options["precision"])
    reports: list[SurfaceReport | None] = [None] * names.size
    max_pairs, listed = check_crossing_budget(max_crossing_pairs, listed_crossing_pairs)
    budget: dict[str, Any] = {
        "max_crossing_pairs": max_pairs,
        "listed_crossing_pairs": listed,
    }
    for k in np.flatnonzero(~fit).tolist():  # beyond the batch's lattice: alone
        reports[k] = validate(pts[ps[k] : ps[k + 1]], tri[ts[k] : ts[k + 1]] - ps[k],
                              **options, **budget)  # fmt: skip
    if fit.any():
        found = layer_defects(
            *select_layers(pts, tri, ps, ts, fit), max_pairs=max_pairs, **options
        )
        for j, k in enumerate(np.flatnonzero(fit).tolist()):
            reports[k] = _layer_report(
                found, j, options["intersections"], max_pairs, listed
            )
    if progress is not None:
        progress("layers", names.size, names.size)
    return {str(n): r for n, r in zip(names.tolist(), reports) if r is not None}


def _layer_report(
    found: LayerDefects,
    j: int,
    looked: bool,
    max_pairs: int | None,
    listed: int | None,
) -> SurfaceReport:
    """Layer ``j``'s :class:`SurfaceReport`, as :func:`validate` builds it."""
    c = found.counts[j].tolist()
    pairs = None if not looked or found.crossing is None else found.crossing[j]
    complete = pairs is None or max_pairs is None or pairs.shape[0] <= max_pairs
    comps = component_reports(
        found.pieces,
        looked,
        found.piece_starts[j],
        found.piece_starts[j + 1],
        complete=complete,
    )
    lo, hi = np.searchsorted(found.slivers, found.tri_starts[j : j + 2])
    box = found.box[j].copy()
    return SurfaceReport(
        vertices=c[0],
        welded_vertices=c[1],
        triangles=c[2],
        open_edges=c[3],
        reversed_edges=c[4],
        degenerate_faces=c[5],
        twinned_face_groups=c[6],
        twinned_faces=c[7],
        sliver_faces=found.slivers[lo:hi] - found.tri_starts[j],
        **_crossing_fields(
            None if pairs is None else crossings_of(pairs, complete, listed)
        ),
        edge_valence={"3": c[8], "4": c[9], "5+": c[10]},
        components=comps,
        single_valued=bool(found.single_valued[j]),
        area=float(sum(x.area for x in comps)),
        box=box,
        diagonal=float(np.linalg.norm(box[1] - box[0])),
    )
