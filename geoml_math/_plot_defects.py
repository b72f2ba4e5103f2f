"""plot_defects: a mesh drawn with its defects marked (private).

Public through :mod:`geoml_math.plot`.  The defects are located by
:func:`geoml_math.validate.defect_locations`, the same welding and the same
locations ``geoml-math check`` counts; each drawing step is a function here.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from geoml_math._numeric import DEFAULT_PRECISION, FLOAT, INDEX
from geoml_math._plot_axes import (
    axis_labels,
    check_title,
    display_origin,
    equal_box,
    new_axes,
    settle,
)
from geoml_math._triangles import half_edges, triangle_cross
from geoml_math._typing import ArrayLike, MeshLike
from geoml_math._validation import as_float
from geoml_math.adapters._convert import mesh_pair
from geoml_math.geometry._slivers import AREA_RATIO, MIN_ANGLE

if TYPE_CHECKING:  # annotations only
    from matplotlib.figure import Figure

__all__ = ["DEFECT_COLOURS", "plot_defects"]

# Documented where it is public, in geoml_math.plot.
DEFECT_COLOURS = {
    "open_edges": "#e00000",  # red
    "reversed_edges": "#0040ff",  # blue
    "edges_on_3_faces": "#00c8c8",  # cyan
    "touching_edges": "#ff00ff",  # magenta
    "edges_on_5_or_more_faces": "#7a00cc",  # violet
    "degenerate_faces": "#ff8000",  # orange
    "sliver_faces": "#c8a000",  # ochre
    "twinned_faces": "#00b000",  # green
    "self_intersections": "#8b4000",  # brown
}

# Pale fills for the components, cycled (Okabe-Ito hues lightened).
_COMPONENT_COLOURS = (
    "#c9c9c9",
    "#a8d5f0",
    "#f5deb3",
    "#b8e0d2",
    "#e0c8e8",
    "#f0e68c",
    "#c7d3a8",
    "#f4c2c2",
)

# The defects drawn, in legend order.
_DRAWN = (
    "open_edges",
    "reversed_edges",
    "edges_on_3_faces",
    "touching_edges",
    "edges_on_5_or_more_faces",
    "degenerate_faces",
    "sliver_faces",
    "twinned_faces",
)

# The edge kinds, drawn in this order (each over the one before).
_EDGE_KINDS = (
    "edges_on_3_faces",
    "touching_edges",
    "edges_on_5_or_more_faces",
    "reversed_edges",
    "open_edges",
)

# Most triangles drawn with a wireframe by default.
_WIREFRAME_TRIANGLES = 20_000

# Components listed one by one in the legend before "and k more".
_LEGEND_COMPONENTS = 6


def _located(points, triangles, precision: int, intersections: bool, slivers):
    """(drawn, origin): the coordinates of every defect, less a round origin.

    ``drawn`` holds, per kind of :data:`_DRAWN`, the segments (edges) or
    triangles (faces) that show it, the welded ``vertices``, and the
    ``located`` :class:`~geoml_math.validate.DefectLocations` they come from.
    """
    from geoml_math.validate import MAX_CROSSING_PAIRS, defect_locations

    found = defect_locations(points, triangles, precision)
    pairs = np.zeros((0, 2), dtype=INDEX)
    if intersections:
        from geoml_math.geometry._intersect import crossing_pairs

        # check's budget: past it the search stops and the count is a bound
        pairs = crossing_pairs(
            points, triangles, precision=precision, max_pairs=MAX_CROSSING_PAIRS
        )
    sliver = np.zeros(triangles.shape[0], dtype=bool)
    if slivers is not None:
        from geoml_math.geometry._slivers import sliver_faces

        sliver = sliver_faces(points, triangles, precision=precision, **slivers).sliver
    vertices, welded, edges = found.vertices, found.welded, found.edges
    used = np.unique(welded)
    origin = display_origin(vertices[used])
    vertices = vertices - origin
    half = found.reversed_half_edges
    src, dst = half_edges(welded)
    drawn = {
        "located": found,
        "used": used,
        "vertices": vertices,
        "open_edges": vertices[edges.vertices[found.open_edges]],
        "reversed_edges": vertices[np.column_stack([src[half], dst[half]])],
        "edges_on_3_faces": vertices[found.valence.edges_3],
        "touching_edges": vertices[found.valence.edges_4],
        "edges_on_5_or_more_faces": vertices[found.valence.edges_5_or_more],
        "degenerate_faces": vertices[welded[found.degenerate]],
        "sliver_faces": vertices[welded[sliver]],
        "twinned_faces": vertices[welded[found.twinned]],
        "crossing_pairs": pairs,
        "crossing_search_complete": pairs.shape[0] <= MAX_CROSSING_PAIRS,
        "self_intersections": vertices[welded[np.unique(pairs)]],
    }
    return drawn, origin


def _draw_surface(ax, drawn: dict, wireframe) -> None:
    """The pieces, filled pale and shaded, and their wireframe."""
    from mpl_toolkits.mplot3d.art3d import Line3DCollection, Poly3DCollection

    found = drawn["located"]
    keep = ~found.degenerate
    palette = np.array(
        [_hex_rgba(c) for c in _COMPONENT_COLOURS], dtype=FLOAT
    )  # (k, 4)
    kept = found.welded[keep]
    faces = drawn["vertices"][kept]
    face_colours = palette[found.labels[keep] % len(palette)]
    face_colours[:, :3] *= _lambert(triangle_cross(drawn["vertices"], kept))[:, None]
    surface = Poly3DCollection(
        faces, facecolors=face_colours, edgecolors="none", zorder=1
    )
    surface.set_gid("surface")
    ax.add_collection3d(surface, autolim=False)
    if wireframe is None:
        wireframe = faces.shape[0] <= _WIREFRAME_TRIANGLES
    if wireframe:
        wire = Line3DCollection(
            faces[:, [0, 1, 2, 0]],
            colors=(0.25, 0.25, 0.25, 0.35),
            linewidths=0.3,
            zorder=2,
        )
        wire.set_gid("wireframe")
        ax.add_collection3d(wire, autolim=False)


def _draw_defects(ax, drawn: dict, linewidth: float) -> None:
    """The twinned faces, the defect edges and the degenerate markers."""
    from mpl_toolkits.mplot3d.art3d import Line3DCollection, Poly3DCollection

    twins = Poly3DCollection(
        drawn["twinned_faces"].reshape(-1, 3, 3),
        facecolors=DEFECT_COLOURS["twinned_faces"],
        edgecolors=DEFECT_COLOURS["twinned_faces"],
        linewidths=0.5,
        zorder=3,
    )
    twins.set_gid("twinned_faces")
    ax.add_collection3d(twins, autolim=False)
    # Filled at half size about their centroids, so a crossing twin still
    # shows green round it and the edges along its sides stay visible.
    faces = drawn["self_intersections"].reshape(-1, 3, 3)
    centroid = faces.mean(axis=1, keepdims=True)
    crossing = Poly3DCollection(
        centroid + 0.5 * (faces - centroid),
        facecolors=DEFECT_COLOURS["self_intersections"],
        edgecolors="none",
        zorder=3,
    )
    crossing.set_gid("self_intersections")
    ax.add_collection3d(crossing, autolim=False)
    # A touching edge is usually reversed too: drawn wider underneath, it
    # shows as a magenta rim around the blue line.
    widths = dict.fromkeys(_EDGE_KINDS, 2.2) | {
        "reversed_edges": 1.0,
        "open_edges": 1.0,
    }
    for z, key in enumerate(_EDGE_KINDS):
        lines = Line3DCollection(
            drawn[key].reshape(-1, 2, 3),
            colors=DEFECT_COLOURS[key],
            linewidths=linewidth * widths[key],
            zorder=4 + z,
        )
        lines.set_gid(key)
        ax.add_collection3d(lines, autolim=False)
    _mark_centroids(ax, drawn, "degenerate_faces", size=40.0, marker="o")
    _mark_centroids(ax, drawn, "sliver_faces", size=50.0, marker="^")


def _legend(fig, counts: dict, found, linewidth: float) -> None:
    """Each kind with its count, then the first pieces with theirs."""
    from matplotlib.artist import Artist
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch

    from geoml_math.validate import counted

    handles: list[Artist] = [
        Line2D(
            [], [], color=DEFECT_COLOURS[k], lw=linewidth, label=counted(counts[k], k)
        )
        for k in _DRAWN[:5]
    ]
    handles.append(
        Line2D(
            [], [], color=DEFECT_COLOURS["degenerate_faces"], marker="o", ls="none",
            label=counted(counts["degenerate_faces"], "degenerate_faces"),
        )
    )  # fmt: skip
    handles.append(
        Line2D(
            [], [], color=DEFECT_COLOURS["sliver_faces"], marker="^", ls="none",
            label=counted(counts["sliver_faces"], "sliver_faces"),
        )
    )  # fmt: skip
    handles.append(
        Patch(
            color=DEFECT_COLOURS["twinned_faces"],
            label=counted(counts["twinned_faces"], "twinned_faces"),
        )
    )
    handles.append(
        Patch(
            color=DEFECT_COLOURS["self_intersections"],
            label=counted(
                counts["self_intersections"],
                "self_intersections",
                at_least=not counts["crossing_search_complete"],
            ),
        )
    )
    count = found.pieces
    sizes = np.bincount(found.labels, minlength=count) if count else np.zeros(0, INDEX)
    for piece in range(min(count, _LEGEND_COMPONENTS)):
        n_tri = int(sizes[piece])
        handles.append(
            Patch(
                color=_COMPONENT_COLOURS[piece % len(_COMPONENT_COLOURS)],
                label=f"piece {piece}: {n_tri} triangle{'s' * (n_tri != 1)}",
            )
        )
    if count > _LEGEND_COMPONENTS:
        handles.append(
            Patch(color="none", label=f"... and {count - _LEGEND_COMPONENTS} more")
        )
    fig.legend(handles=handles, loc="outside right upper", fontsize="small")


def _counts_line(counts: dict, count: int) -> str:
    """The title's line of counts."""
    return (
        f"{counts['open_edges']} open · {counts['reversed_edges']} reversed edges · "
        f"edges on 3/4/5+ faces {counts['edges_on_3_faces']}/"
        f"{counts['touching_edges']}/{counts['edges_on_5_or_more_faces']}\n"
        f"{counts['degenerate_faces']} degenerate · "
        f"{counts['sliver_faces']} slivers · "
        f"{counts['twinned_faces']} twinned faces · "
        f"{'at least ' * (not counts['crossing_search_complete'])}"
        f"{counts['self_intersections']:,} crossing pairs · "
        f"{count} piece{'s' * (count != 1)}"
    )


def plot_defects(
    points: ArrayLike | MeshLike,
    triangles: ArrayLike | None = None,
    *,
    precision: int = DEFAULT_PRECISION,
    title: str | None = None,
    ax: Any = None,
    view: tuple[float, float] = (25.0, -60.0),
    figsize: tuple[float, float] = (8.0, 6.0),
    linewidth: float = 2.5,
    wireframe: bool | None = None,
    intersections: bool = True,
    slivers: bool = True,
    area_ratio: float = AREA_RATIO,
    min_angle: float = MIN_ANGLE,
    min_edge: float | None = None,
) -> Figure:
    """Draw a triangulated surface with its defects marked.

    The surface is filled one pale colour per connected piece; over it, in
    saturated colours that the pieces never use, go the open edges, the
    reversed edges, the edges on three, four (touching) and five or more
    triangles, the degenerate faces and the twinned
    faces, each with its count in the legend; the counts are also in the
    title. Defects are drawn over the surface, so they show through it.

    Parameters
    ----------
    points : (n, 3) array_like, or a mesh
        Vertex coordinates; or the whole surface (a Trimesh, a PolyData, a
        ``read_dxf`` result, a ``(points, triangles)`` tuple), no triangles.
    triangles : (m, 3) array_like of int, optional
        Vertex indices; left out when ``points`` is a whole mesh.
    precision : int, default 6
        Decimal places the coordinates are welded to, as in
        :func:`geoml_math.geometry.weld`.
    title : str, optional
        First line of the title (a file name, say); the counts follow.
    ax : mpl_toolkits.mplot3d.axes3d.Axes3D, optional
        Axes to draw into; a new figure is made when absent.
    view : (2,) tuple of float
        Elevation and azimuth of the camera, in degrees (matplotlib's
        ``view_init``).
    figsize : (2,) tuple of float
        Size in inches of a new figure.
    linewidth : float
        Width of the defect edges, in points.
    wireframe : bool, optional
        Draw the triangles' edges thinly in grey. By default only up to
        20 000 triangles, beyond which the lines fill the picture and cost
        more than the surface to draw.
    intersections : bool, default True
        Look for triangles that cross each other
        (:func:`geoml_math.geometry.crossing_pairs`) and mark them.
    slivers : bool, default True
        Mark the sliver faces (:func:`geoml_math.geometry.sliver_faces`).
    area_ratio, min_angle, min_edge : float
        What a sliver is, as for :func:`geoml_math.geometry.sliver_faces`.

    Returns
    -------
    figure : matplotlib.figure.Figure
        The figure drawn into. ``figure.savefig("mesh.png")`` writes it.

    Raises
    ------
    ValueError
        If the mesh is invalid (see :func:`geoml_math.geometry.edge_defects`)
        or ``ax`` is not a 3-D axes.

    See Also
    --------
    geoml_math.geometry.edge_defects : The open and reversed counts.
    geoml_math.geometry.components : The pieces.
    geoml_math.geometry.drop_degenerate_faces : Removes degenerate and
        twinned faces.
    geoml_math.geometry.split_touching_edges : Separates touching pieces.

    Notes
    -----
    Everything is judged on one welding of the vertices (``precision``), the
    one every function of :mod:`geoml_math.geometry` uses:

    ``open_edges`` (red, ``#e00000``)
        Undirected edges on one triangle: the ``open_count`` of
        :func:`~geoml_math.geometry.edge_defects`.
    ``reversed_edges`` (blue, ``#0040ff``)
        Directed edges walked more than once the same way, one segment per
        directed edge, so an edge doubled both ways is drawn twice: the
        ``reversed_count`` of :func:`~geoml_math.geometry.edge_defects`.
    ``edges_on_3_faces`` (cyan, ``#00c8c8``)
        Undirected edges on exactly three triangles: a flap or fin.
    ``touching_edges`` (magenta, ``#ff00ff``)
        Undirected edges on exactly four triangles: two sheets or bodies
        touching along an edge.
    ``edges_on_5_or_more_faces`` (violet, ``#7a00cc``)
        Undirected edges on five triangles or more.  The three counts are
        ``edge_valence`` of :func:`geoml_math.validate.validate`, which
        ``geoml-math check`` prints.
    ``degenerate_faces`` (orange, ``#ff8000``)
        Triangles with two corners on one welded vertex, which have no
        area: drawn as a marker at the centroid.
    ``self_intersections`` (brown, ``#8b4000``)
        Every triangle of a pair that crosses another
        (:func:`geoml_math.geometry.crossing_pairs`), filled at half its
        size about its centroid (so what lies under it shows); the legend
        and the title count the pairs, as ``geoml-math check`` does.
    ``sliver_faces`` (ochre, ``#c8a000``)
        Triangles with three distinct welded corners that are collinear,
        flat, sharp or short (:func:`~geoml_math.geometry.sliver_faces`,
        with the thresholds given): drawn as a triangle marker at the
        centroid.
    ``twinned_faces`` (green, ``#00b000``)
        Every copy of a non-degenerate triangle whose three welded vertices
        another triangle also has, either way round, filled.

    Coordinates far from the origin for their spread (mine-grid
    coordinates) are drawn less a round origin, which each axis label gives
    once under its name (``x`` over ``+ 588,200 m``), so the ticks stay
    readable.  The title is wrapped to the width it has, and ticks are
    thinned, labels moved and margins widened until no text is clipped or
    overlaps another (:func:`geoml_math._plot_axes.settle`), at any
    ``figsize`` and any extent, flat data included.

    The legend lists each kind with its count and the first pieces with
    their triangle counts. Each kind is one collection of the axes whose
    ``gid`` is its name above, holding one segment, marker or polygon per
    defect (empty when there is none); the surface is the collection with
    gid ``"surface"`` (degenerate faces left out), ``"wireframe"`` its
    edges. The colours are :data:`DEFECT_COLOURS`.

    matplotlib's 3-D axes sort polygons by depth, not per pixel, so a large
    surface (beyond about 10^5 triangles) draws slowly and may show
    occlusion artefacts; the defects, drawn on top, are always visible.

    Examples
    --------
    A unit cube without its first triangle has three open edges:

    >>> import numpy as np
    >>> pts = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0],
    ...                 [0, 0, 1], [1, 0, 1], [1, 1, 1], [0, 1, 1]], float)
    >>> tri = np.array([[0, 2, 1], [0, 3, 2], [4, 5, 6], [4, 6, 7],
    ...                 [0, 1, 5], [0, 5, 4], [2, 3, 7], [2, 7, 6],
    ...                 [1, 2, 6], [1, 6, 5], [3, 0, 4], [3, 4, 7]])
    >>> fig = plot_defects(pts, tri[1:], title="cube with a hole")
    >>> print(fig.axes[0].get_title())
    cube with a hole
    3 open · 0 reversed edges · edges on 3/4/5+ faces 0/0/0
    0 degenerate · 0 slivers · 0 twinned faces · 0 crossing pairs · 1 piece
    >>> [c for c in fig.axes[0].collections if c.get_gid() == "open_edges"][0]
    <...Line3DCollection object at ...>
    """
    from geoml_math.geometry._weld import check_precision

    precision = check_precision(precision)
    pts, tri = mesh_pair(points, triangles)
    check_title(title)
    linewidth = as_float(linewidth, "linewidth", positive=True)
    thresholds: dict[str, float | None] | None = None
    if slivers:
        thresholds = {"area_ratio": area_ratio, "min_angle": min_angle}
        thresholds["min_edge"] = min_edge
    drawn, origin = _located(pts, tri, precision, bool(intersections), thresholds)
    fig, ax = new_axes(ax, three_d=True, figsize=figsize)
    ax.computed_zorder = False
    _draw_surface(ax, drawn, wireframe)
    _draw_defects(ax, drawn, linewidth)

    used = drawn["used"]
    shown = drawn["vertices"][used] if used.size else np.zeros((1, 3))
    equal_box(ax, shown)
    ax.view_init(elev=float(view[0]), azim=float(view[1]))
    axis_labels(ax, origin)

    counts = {key: int(len(drawn[key])) for key in _DRAWN}
    counts["self_intersections"] = int(len(drawn["crossing_pairs"]))
    counts["crossing_search_complete"] = bool(drawn["crossing_search_complete"])
    found = drawn["located"]
    _legend(fig, counts, found, linewidth)
    line = _counts_line(counts, found.pieces)
    ax.set_title(line if title is None else f"{title}\n{line}", fontsize="medium")
    settle(fig)
    return fig


def _lambert(normal: np.ndarray) -> np.ndarray:
    """(k,) brightness of faces of (k, 3) normals, lit from the north-west above.

    Either side of a face is lit alike, so the shading says nothing about
    winding (the reversed edges do).
    """
    length = np.linalg.norm(normal, axis=1)
    light = np.array([-0.5, 0.5, 0.70710678])
    cos = np.abs(normal @ light) / np.where(length > 0, length, 1.0)
    return 0.6 + 0.4 * cos


def _hex_rgba(colour: str) -> tuple[float, float, float, float]:
    from matplotlib.colors import to_rgba

    return to_rgba(colour)


def _mark_centroids(ax, drawn, key, *, size, marker):
    """One marker at the centroid of each face of ``drawn[key]``, in its colour."""
    centroids = drawn[key].reshape(-1, 3, 3).mean(axis=1)
    markers = ax.scatter(
        centroids[:, 0],
        centroids[:, 1],
        centroids[:, 2],
        s=size,
        c=DEFECT_COLOURS[key],
        marker=marker,
        depthshade=False,
        zorder=7,
    )
    markers.set_gid(key)
