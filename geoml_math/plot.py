"""Pictures: a mesh with its defects marked, declustering, concave hulls.

Every function draws with matplotlib's object API (:class:`matplotlib.figure.
Figure`, never ``pyplot``), so it works on a server with no display and does
not touch the caller's current figure; matplotlib is imported only when a
function is called. Each returns the figure (or draws into the axes given and
returns its figure); save it with ``figure.savefig(path)`` or
:func:`save_figure`, which writes atomically.

Every collection drawn carries a ``gid`` naming what it shows (listed in each
function's Notes), so a test or a notebook can find it with
``[c for c in ax.collections if c.get_gid() == "open_edges"]``.
"""

from __future__ import annotations

import numpy as np

from geoml_math._numeric import DEFAULT_PRECISION, FLOAT, INDEX
from geoml_math._validation import as_float, as_int, as_mesh, as_points

__all__ = [
    "DEFECT_COLOURS",
    "plot_defects",
    "plot_declustering",
    "plot_cell_size_curve",
    "plot_hull",
    "save_figure",
]

#: The colour of each kind of defect in :func:`plot_defects`, as ``#rrggbb``.
#: Saturated, and distinct from each other and from the pale colours the
#: components are filled with.
DEFECT_COLOURS = {
    "open_edges": "#e00000",  # red
    "reversed_edges": "#0040ff",  # blue
    "touching_edges": "#ff00ff",  # magenta
    "degenerate_faces": "#ff8000",  # orange
    "twinned_faces": "#00b000",  # green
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
    "touching_edges",
    "degenerate_faces",
    "twinned_faces",
)

# Most triangles drawn with a wireframe by default.
_WIREFRAME_TRIANGLES = 20_000

# Components listed one by one in the legend before "and k more".
_LEGEND_COMPONENTS = 6


def _phrase(count: int, key: str) -> str:
    from geoml_math._report import LABELS

    return f"{count} {LABELS[key][count != 1]}"


def _new_axes(ax, *, three_d: bool, figsize):
    """The axes to draw into: the caller's (checked) or a new figure's."""
    if ax is None:
        from matplotlib.figure import Figure

        fig = Figure(figsize=figsize, layout="constrained")
        ax = fig.add_subplot(projection="3d" if three_d else None)
        return fig, ax
    from matplotlib.axes import Axes

    if not isinstance(ax, Axes):
        raise TypeError(f"ax must be a matplotlib Axes, got {type(ax).__name__}")
    if (ax.name == "3d") != three_d:
        want = "3-D (projection='3d')" if three_d else "2-D"
        raise ValueError(f"ax must be a {want} Axes here, got a {ax.name!r} Axes")
    return ax.figure, ax


def _display_origin(pts: np.ndarray) -> np.ndarray:
    """A round origin to draw from where coordinates dwarf their spread.

    At mine-grid coordinates (6.6e6 m, a body 50 m across) the tick labels
    would all read 6.6e6; drawing ``pts - origin`` with the origin in the
    axis labels keeps them readable.  Zero on axes that need no shift.
    """
    d = pts.shape[1] if pts.ndim == 2 else 3
    if pts.size == 0:
        return np.zeros(d)
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    span = float((hi - lo).max())
    step = 10.0 ** np.ceil(np.log10(span)) if span > 0 else 1.0
    origin = np.floor(lo / step) * step
    return np.where(np.abs(lo) > 100.0 * max(span, 1e-300), origin, 0.0)


def _axis_labels(ax, origin: np.ndarray, names=("x", "y", "z")) -> None:
    setters = (ax.set_xlabel, ax.set_ylabel, getattr(ax, "set_zlabel", None))
    for name, shift, setter in zip(names, origin, setters):
        if setter is not None:
            setter(name if shift == 0 else f"{name} \u2212 {shift:.12g}")


def _equal_box(ax, pts: np.ndarray) -> None:
    """Limits around the points and a box aspect true to their spans."""
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    span = hi - lo
    big = float(span.max()) if span.size else 0.0
    pad = np.maximum(span, 1e-3 * big if big > 0 else 1.0)
    mid = (lo + hi) / 2
    ax.set_xlim(mid[0] - pad[0] / 2, mid[0] + pad[0] / 2)
    ax.set_ylim(mid[1] - pad[1] / 2, mid[1] + pad[1] / 2)
    ax.set_zlim(mid[2] - pad[2] / 2, mid[2] + pad[2] / 2)
    ax.set_box_aspect(tuple(pad / pad.max()))


# --------------------------------------------------------------------------
# defects
# --------------------------------------------------------------------------


def _mesh_defects(points: np.ndarray, triangles: np.ndarray, precision: int) -> dict:
    """Where the defects are, on one welding of the validated mesh.

    Returns the welded vertex coordinates and triangles, and per kind the
    segments (edges) or triangles (faces) that show it.
    """
    from geoml_math.geometry import components
    from geoml_math.geometry._edges import edge_table
    from geoml_math.geometry._repair import _degenerate, _twin_groups
    from geoml_math.geometry._weld import weld_groups

    group, first = weld_groups(points, precision)
    vertices = points[first]
    welded = group[triangles]
    n = first.shape[0]
    table = edge_table(welded, n)
    src = welded.reshape(-1)
    dst = np.roll(welded, -1, axis=1).reshape(-1)

    open_ids = np.flatnonzero(table.edge_count == 1)
    touching_ids = np.flatnonzero(table.edge_count > 2)
    # A directed edge walked more than once the same way: its first half-edge
    # in input order (one segment per directed edge, as edge_defects counts).
    repeated = np.flatnonzero(table.directed_count > 1)
    dkey = table.edge[repeated] * 2 + ~table.forward[repeated]
    _, first_half = np.unique(dkey, return_index=True)
    reversed_half = repeated[np.sort(first_half)]

    degenerate = _degenerate(welded)
    twin, _ = _twin_groups(welded, degenerate, n)
    count, labels = components(points, triangles, precision)

    def segments(ends):
        return vertices[ends]

    return {
        "vertices": vertices,
        "welded": welded,
        "components": (count, labels),
        "open_edges": segments(table.vertices[open_ids]),
        "reversed_edges": segments(
            np.column_stack([src[reversed_half], dst[reversed_half]])
        ),
        "touching_edges": segments(table.vertices[touching_ids]),
        "degenerate_faces": vertices[welded[degenerate]],
        "twinned_faces": vertices[welded[twin]],
        "degenerate_mask": degenerate,
    }


def plot_defects(
    points,
    triangles,
    *,
    precision=DEFAULT_PRECISION,
    title=None,
    ax=None,
    view=(25.0, -60.0),
    figsize=(8.0, 6.0),
    linewidth=2.5,
    wireframe=None,
):
    """Draw a triangulated surface with its defects marked.

    The surface is filled one pale colour per connected piece; over it, in
    saturated colours that the pieces never use, go the open edges, the
    reversed edges, the touching edges, the degenerate faces and the twinned
    faces, each with its count in the legend; the counts are also in the
    title. Defects are drawn over the surface, so they show through it.

    Parameters
    ----------
    points : (n, 3) array_like
        Vertex coordinates.
    triangles : (m, 3) array_like of int
        Vertex indices.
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
    ``touching_edges`` (magenta, ``#ff00ff``)
        Undirected edges on more than two triangles: two sheets touching
        along an edge put it on four, a flap on three. (``geoml-math check``
        reports the edges on exactly four.)
    ``degenerate_faces`` (orange, ``#ff8000``)
        Triangles with two corners on one welded vertex, which have no
        area: drawn as a marker at the centroid.
    ``twinned_faces`` (green, ``#00b000``)
        Every copy of a non-degenerate triangle whose three welded vertices
        another triangle also has, either way round, filled.

    Coordinates far from the origin for their spread (mine-grid
    coordinates) are drawn less a round origin, which the axis labels give
    (``x − 588200``), so the ticks stay readable.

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
    3 open · 0 reversed · 0 touching edges · 0 degenerate · 0 twinned faces · 1 piece
    >>> [c for c in fig.axes[0].collections if c.get_gid() == "open_edges"][0]
    <...Line3DCollection object at ...>
    """
    from matplotlib.lines import Line2D
    from matplotlib.patches import Patch
    from mpl_toolkits.mplot3d.art3d import Line3DCollection, Poly3DCollection

    from geoml_math.geometry._weld import _check_precision

    precision = _check_precision(precision)
    pts, tri = as_mesh(points, triangles)
    if title is not None and not isinstance(title, str):
        raise TypeError(f"title must be a string, got {type(title).__name__}")
    linewidth = as_float(linewidth, "linewidth", positive=True)
    found = _mesh_defects(pts, tri, precision)
    used = np.unique(found["welded"])
    origin = _display_origin(found["vertices"][used])
    for key in ("vertices", *_DRAWN):
        found[key] = found[key] - origin
    fig, ax = _new_axes(ax, three_d=True, figsize=figsize)
    ax.computed_zorder = False

    count, labels = found["components"]
    welded, vertices = found["welded"], found["vertices"]
    keep = ~found["degenerate_mask"]
    palette = np.array(
        [_hex_rgba(c) for c in _COMPONENT_COLOURS], dtype=FLOAT
    )  # (k, 4)
    faces = vertices[welded[keep]]
    face_colours = palette[labels[keep] % len(palette)]
    face_colours[:, :3] *= _lambert(faces)[:, None]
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

    twins = Poly3DCollection(
        found["twinned_faces"].reshape(-1, 3, 3),
        facecolors=DEFECT_COLOURS["twinned_faces"],
        edgecolors=DEFECT_COLOURS["twinned_faces"],
        linewidths=0.5,
        zorder=3,
    )
    twins.set_gid("twinned_faces")
    ax.add_collection3d(twins, autolim=False)
    # A touching edge is usually reversed too: drawn wider underneath, it
    # shows as a magenta rim around the blue line.
    widths = {"touching_edges": 2.2, "reversed_edges": 1.0, "open_edges": 1.0}
    for z, key in enumerate(("touching_edges", "reversed_edges", "open_edges")):
        lines = Line3DCollection(
            found[key].reshape(-1, 2, 3),
            colors=DEFECT_COLOURS[key],
            linewidths=linewidth * widths[key],
            zorder=4 + z,
        )
        lines.set_gid(key)
        ax.add_collection3d(lines, autolim=False)
    centroids = found["degenerate_faces"].reshape(-1, 3, 3).mean(axis=1)
    markers = ax.scatter(
        centroids[:, 0],
        centroids[:, 1],
        centroids[:, 2],
        s=40.0,
        c=DEFECT_COLOURS["degenerate_faces"],
        marker="o",
        depthshade=False,
        zorder=7,
    )
    markers.set_gid("degenerate_faces")

    shown = vertices[used] if used.size else np.zeros((1, 3))
    _equal_box(ax, shown)
    ax.view_init(elev=float(view[0]), azim=float(view[1]))
    _axis_labels(ax, origin)

    counts = {key: int(len(found[key])) for key in _DRAWN}
    counts["twinned_faces"] = int(found["twinned_faces"].shape[0])
    counts["degenerate_faces"] = int(found["degenerate_faces"].shape[0])
    handles = [
        Line2D(
            [], [], color=DEFECT_COLOURS[k], lw=linewidth, label=_phrase(counts[k], k)
        )
        for k in ("open_edges", "reversed_edges", "touching_edges")
    ]
    handles.append(
        Line2D(
            [], [], color=DEFECT_COLOURS["degenerate_faces"], marker="o", ls="none",
            label=_phrase(counts["degenerate_faces"], "degenerate_faces"),
        )
    )  # fmt: skip
    handles.append(
        Patch(
            color=DEFECT_COLOURS["twinned_faces"],
            label=_phrase(counts["twinned_faces"], "twinned_faces"),
        )
    )
    sizes = np.bincount(labels, minlength=count) if count else np.zeros(0, INDEX)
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

    line = (
        f"{counts['open_edges']} open · {counts['reversed_edges']} reversed · "
        f"{counts['touching_edges']} touching edges · "
        f"{counts['degenerate_faces']} degenerate · "
        f"{counts['twinned_faces']} twinned faces · "
        f"{count} piece{'s' * (count != 1)}"
    )
    ax.set_title(line if title is None else f"{title}\n{line}", fontsize="medium")
    return fig


def _lambert(faces: np.ndarray) -> np.ndarray:
    """(k,) brightness of each face under a light from the north-west above.

    Either side of a face is lit alike, so the shading says nothing about
    winding (the reversed edges do).
    """
    normal = np.cross(faces[:, 1] - faces[:, 0], faces[:, 2] - faces[:, 0])
    length = np.linalg.norm(normal, axis=1)
    light = np.array([-0.5, 0.5, 0.70710678])
    cos = np.abs(normal @ light) / np.where(length > 0, length, 1.0)
    return 0.6 + 0.4 * cos


def _hex_rgba(colour: str) -> tuple[float, float, float, float]:
    from matplotlib.colors import to_rgba

    return to_rgba(colour)


def save_figure(figure, path, *, source=None, dpi=150):
    """Write a figure to a file atomically: all of it or nothing.

    The picture goes to a temporary file beside ``path`` that is renamed over
    it once complete, so an interrupted run never leaves half an image.

    Parameters
    ----------
    figure : matplotlib.figure.Figure
        What :func:`plot_defects` and the other functions return.
    path : str or os.PathLike
        The destination; its suffix chooses the format (``.png``, ``.svg``,
        ``.pdf``, anything matplotlib writes).
    source : str or os.PathLike, optional
        A file that must not be overwritten (the mesh the picture is of).
    dpi : float
        Resolution of raster formats.

    Returns
    -------
    path : pathlib.Path
        The file written.

    Raises
    ------
    ValueError
        If ``path`` is ``source``, or its suffix is no format matplotlib
        writes.
    FileNotFoundError
        If the directory of ``path`` does not exist.
    """
    from pathlib import Path

    from matplotlib.figure import Figure

    from geoml_math.adapters._files import atomic_output

    if not isinstance(figure, Figure):
        raise TypeError(
            f"figure must be a matplotlib Figure, got {type(figure).__name__}"
        )
    path = Path(path)
    fmt = path.suffix[1:].lower()
    supported = figure.canvas.get_supported_filetypes()
    if fmt not in supported:
        raise ValueError(
            f"{path}: cannot tell the picture format from the suffix "
            f"{path.suffix!r}; use one of {', '.join('.' + s for s in supported)}"
        )
    dpi = as_float(dpi, "dpi", positive=True)
    with atomic_output(path, source=source) as tmp:
        figure.savefig(tmp, format=fmt, dpi=dpi)
    return path


# --------------------------------------------------------------------------
# declustering
# --------------------------------------------------------------------------


def _coordinates_and_values(coordinates, values, *, need_values: bool):
    from geoml_math.geometry._declus import _check_values

    coords = as_points(coordinates, "coordinates", dims=(1, 2, 3))
    if values is None:
        if need_values:
            raise ValueError("values are needed: give one per location")
        return coords, None
    return coords, _check_values(values, coords.shape[0])


def plot_declustering(
    coordinates,
    values=None,
    weights=None,
    cell=None,
    *,
    origins=4,
    n_sizes=24,
    ax=None,
    cmap="viridis",
    title=None,
    figsize=(7.0, 6.0),
    size=18.0,
):
    """Map the samples coloured by their declustering weight, with the cell.

    Crowded samples come out dark (small weights), isolated ones bright, and
    the lattice of the chosen cell is drawn under them, so one can see
    which samples shared a vote.

    Parameters
    ----------
    coordinates : (n, d) array_like
        Sample locations, ``d`` of 1, 2 or 3. In 3-D the map is the plan
        view (the first two columns), and the axis labels say so; in 1-D the
        vertical axis is the value.
    values : (n,) array_like, optional
        Sample values: used to choose the cell when neither ``weights`` nor
        ``cell`` is given, and for the means in the title.
    weights : (n,) array_like, optional
        Weights already computed; by default
        :func:`~geoml_math.geometry.declustering_weights` is called with
        ``values``, ``cell``, ``origins`` and ``n_sizes``.
    cell : float, optional
        The cell side (given to ``declustering_weights``, or the one the
        given ``weights`` were made with); without it and with ``weights``
        given, no lattice is drawn.
    origins, n_sizes : int
        Passed to ``declustering_weights``.
    ax : matplotlib.axes.Axes, optional
        2-D axes to draw into; a new figure is made when absent.
    cmap : str or matplotlib.colors.Colormap
        Colour map of the weights.
    title : str, optional
        First line of the title; the cell and the means follow.
    figsize : (2,) tuple of float
        Size in inches of a new figure.
    size : float
        Marker area, in points squared.

    Returns
    -------
    figure : matplotlib.figure.Figure

    See Also
    --------
    geoml_math.geometry.declustering_weights, plot_cell_size_curve

    Notes
    -----
    The lattice drawn is the first of the ``origins`` shifted ones: lines at
    ``x_min + j * cell`` from the samples' minimum corner, the lattice the
    weights were averaged over with shift 0. Collections by ``gid``:
    ``"samples"`` (one marker per sample, its array the weights) and
    ``"lattice"`` (the cell lines). The colour bar is the weight.

    Examples
    --------
    >>> fig = plot_declustering([[0, 0], [0.1, 0], [0, 0.1], [3, 3]],
    ...                         cell=1.0, origins=1)
    >>> samples = [c for c in fig.axes[0].collections if c.get_gid() == "samples"]
    >>> samples[0].get_array().round(2).tolist()
    [0.67, 0.67, 0.67, 2.0]
    """
    from matplotlib.collections import LineCollection

    from geoml_math.geometry import declustering_weights

    coords, vals = _coordinates_and_values(coordinates, values, need_values=False)
    n, d = coords.shape
    if title is not None and not isinstance(title, str):
        raise TypeError(f"title must be a string, got {type(title).__name__}")
    if cell is not None:
        cell = as_float(cell, "cell", positive=True)
    if weights is None:
        if cell is None and vals is None:
            raise ValueError(
                "plot_declustering needs weights, a cell, or values to choose one by"
            )
        weights, cell = declustering_weights(
            coords, vals, cell, origins=origins, n_sizes=n_sizes
        )
        if cell == 0.0:
            cell = None  # nothing to choose from: unit weights, no lattice
    else:
        weights = np.asarray(weights, dtype=FLOAT)
        if weights.shape != (n,):
            raise ValueError(
                f"weights must be a ({n},) array, one per location, got shape "
                f"{weights.shape}"
            )
    fig, ax = _new_axes(ax, three_d=False, figsize=figsize)

    origin = _display_origin(coords)
    coords = coords - origin
    if d == 1:
        if vals is None:
            raise ValueError("1-D coordinates are plotted against values: give values")
        xy = np.column_stack([coords[:, 0], vals])
        _axis_labels(ax, origin, names=("x",))
        ax.set_ylabel("value")
    else:
        xy = coords[:, :2]
        _axis_labels(ax, origin[:2], names=("x (east)", "y (north)"))
    if cell is not None:
        lo = coords.min(axis=0)
        hi = coords.max(axis=0)
        segs = []
        xs = lo[0] + cell * np.arange(int(np.floor((hi[0] - lo[0]) / cell)) + 2)
        ylo, yhi = (xy[:, 1].min(), xy[:, 1].max()) if d == 1 else (lo[1], hi[1])
        if d >= 2:
            ys = lo[1] + cell * np.arange(int(np.floor((hi[1] - lo[1]) / cell)) + 2)
            yhi = ys[-1]
            segs += [[(xs[0], y), (xs[-1], y)] for y in ys]
        segs += [[(x, ylo), (x, yhi)] for x in xs]
        grid = LineCollection(segs, colors="0.6", linewidths=0.6, zorder=1)
        grid.set_gid("lattice")
        ax.add_collection(grid)
    sc = ax.scatter(
        xy[:, 0],
        xy[:, 1],
        c=weights,
        cmap=cmap,
        s=size,
        edgecolors="k",
        linewidths=0.3,
        zorder=2,
    )
    sc.set_gid("samples")
    fig.colorbar(sc, ax=ax, label="declustering weight")
    if d >= 2:
        ax.set_aspect("equal", adjustable="datalim")
    ax.autoscale_view()

    parts = []
    if cell is not None:
        parts.append(f"cell {cell:.4g}")
    if vals is not None:
        finite = np.isfinite(vals)
        if finite.any():
            naive = float(vals[finite].mean())
            w = weights[finite]
            decl = float(w @ vals[finite] / w.sum())
            parts.append(f"naive mean {naive:.4g}, declustered {decl:.4g}")
    if d == 3:
        parts.append("plan view (x, y)")
    line = " · ".join(parts) if parts else f"{n} samples"
    ax.set_title(line if title is None else f"{title}\n{line}", fontsize="medium")
    return fig


def _cell_size_sweep(coords, vals, origins, n_sizes):
    """(sizes, declustered means, naive mean) of declustering's cell sweep.

    The sizes and lattices of ``declustering_weights``' automatic choice,
    on the finite-valued samples alone, as it makes them.
    """
    from geoml_math.geometry._declus import _Lattices

    finite = np.isfinite(vals)
    c, v = coords[finite], vals[finite]
    n, d = c.shape
    if n < 2:
        raise ValueError(f"the cell-size curve needs two finite values, got {n}")
    lo = c.min(axis=0)
    span = c.max(axis=0) - lo
    length = float(span.max())
    if not length > 0:
        raise ValueError("the samples with finite values are all in one place")
    lattices = _Lattices(np.ascontiguousarray((c - lo).T), span, origins)
    sizes = np.geomspace(max(length / n ** (1.0 / d), length * 1e-3), length, n_sizes)
    means = np.empty(sizes.size, dtype=FLOAT)
    for i, size in enumerate(sizes):
        w = lattices.weights(float(size))
        means[i] = float(w @ v) / float(w.sum())
    return sizes, means, float(v.mean())


def plot_cell_size_curve(
    coordinates,
    values,
    *,
    origins=4,
    n_sizes=24,
    ax=None,
    title=None,
    figsize=(7.0, 4.5),
):
    """The declustered mean against the cell size, the chosen size marked.

    The curve :func:`~geoml_math.geometry.declustering_weights` sweeps when
    it chooses a cell: at a tiny cell every sample is alone and the mean is
    the naive one, at a cell as large as the data all share one vote and it
    is the naive one again; in between, where the cell matches the spacing
    of the sparse samples, crowds are down-weighted most. The size whose
    declustered mean departs furthest from the naive mean is the one chosen.

    Parameters
    ----------
    coordinates : (n, d) array_like
        Sample locations, ``d`` of 1, 2 or 3.
    values : (n,) array_like
        Sample values; NaN ones take no part, as in ``declustering_weights``.
    origins, n_sizes : int
        As in ``declustering_weights``.
    ax : matplotlib.axes.Axes, optional
        2-D axes to draw into; a new figure is made when absent.
    title : str, optional
        First line of the title; the chosen cell follows.
    figsize : (2,) tuple of float
        Size in inches of a new figure.

    Returns
    -------
    figure : matplotlib.figure.Figure

    Raises
    ------
    ValueError
        If fewer than two samples have finite values, or those are all in
        one place: there is no curve.

    See Also
    --------
    geoml_math.geometry.declustering_weights, plot_declustering

    Notes
    -----
    The sizes are ``geomspace(max(L / n**(1/d), L / 1000), L, n_sizes)``
    over the finite-valued samples (``L`` their largest axis span), each
    mean averaged over the same ``origins`` lattices; the x axis is
    logarithmic. Lines by ``gid``: ``"curve"`` (sizes, means),
    ``"naive_mean"`` (horizontal), ``"chosen"`` (one point: the cell
    ``declustering_weights`` returns and its mean).

    Examples
    --------
    >>> import numpy as np
    >>> rng = np.random.default_rng(0)
    >>> xy = np.vstack([rng.random((30, 2)) * 0.1, rng.random((10, 2))])
    >>> grade = np.r_[np.full(30, 5.0), np.ones(10)]
    >>> fig = plot_cell_size_curve(xy, grade)
    >>> line = [ln for ln in fig.axes[0].lines if ln.get_gid() == "chosen"][0]
    >>> from geoml_math.geometry import declustering_weights
    >>> bool(line.get_xdata()[0] == declustering_weights(xy, grade)[1])
    True
    """
    from geoml_math.geometry import declustering_weights

    coords, vals = _coordinates_and_values(coordinates, values, need_values=True)
    origins = as_int(origins, "origins", minimum=1)
    n_sizes = as_int(n_sizes, "n_sizes", minimum=1)
    if title is not None and not isinstance(title, str):
        raise TypeError(f"title must be a string, got {type(title).__name__}")
    sizes, means, naive = _cell_size_sweep(coords, vals, origins, n_sizes)
    weights, cell = declustering_weights(coords, vals, origins=origins, n_sizes=n_sizes)
    finite = np.isfinite(vals)
    w = weights[finite]
    chosen_mean = float(w @ vals[finite] / w.sum())

    fig, ax = _new_axes(ax, three_d=False, figsize=figsize)
    (curve,) = ax.plot(
        sizes, means, "o-", color="#0040ff", ms=4, label="declustered mean"
    )
    curve.set_gid("curve")
    naive_line = ax.axhline(naive, color="0.4", ls="--", lw=1, label="naive mean")
    naive_line.set_gid("naive_mean")
    (chosen,) = ax.plot(
        [cell],
        [chosen_mean],
        "*",
        color="#e00000",
        ms=14,
        label=f"chosen cell {cell:.4g}: mean {chosen_mean:.4g}",
        zorder=3,
    )
    chosen.set_gid("chosen")
    ax.axvline(cell, color="#e00000", lw=0.8, alpha=0.6)
    ax.set_xscale("log")
    ax.set_xlabel("cell size")
    ax.set_ylabel("declustered mean")
    ax.legend(fontsize="small")
    line = f"chosen cell {cell:.4g} (declustered mean departs most from {naive:.4g})"
    ax.set_title(line if title is None else f"{title}\n{line}", fontsize="medium")
    return fig


# --------------------------------------------------------------------------
# concave hull
# --------------------------------------------------------------------------


def plot_hull(hull, *, ax=None, title=None, figsize=(7.0, 6.0), view=(25.0, -60.0)):
    """Draw a concave hull over the points it was built from.

    Parameters
    ----------
    hull : geoml_math.geometry.ConcaveHull
        From :func:`~geoml_math.geometry.concave_hull`.
    ax : matplotlib.axes.Axes, optional
        Axes to draw into (3-D for a 3-D hull); a new figure when absent.
    title : str, optional
        First line of the title; the length and counts follow.
    figsize : (2,) tuple of float
        Size in inches of a new figure.
    view : (2,) tuple of float
        Elevation and azimuth of the camera for a 3-D hull, in degrees.

    Returns
    -------
    figure : matplotlib.figure.Figure

    See Also
    --------
    geoml_math.geometry.concave_hull

    Notes
    -----
    In 2-D the kept triangles are filled pale, the boundary segments drawn
    over them and the points over those; in 3-D the boundary triangles are
    drawn translucent over the points. Collections by ``gid``: ``"points"``,
    ``"boundary"`` (one segment or triangle per boundary facet) and, in 2-D,
    ``"simplices"`` (the kept triangles).

    Examples
    --------
    >>> from geoml_math.geometry import concave_hull
    >>> fig = plot_hull(concave_hull([[0, 0], [1, 0], [1, 1], [0, 1]], 1.0))
    >>> [len(c.get_paths()) for c in fig.axes[0].collections
    ...  if c.get_gid() == "boundary"]
    [4]
    """
    from geoml_math.geometry import ConcaveHull

    if not isinstance(hull, ConcaveHull):
        raise TypeError(
            f"hull must be a ConcaveHull (from concave_hull), got {type(hull).__name__}"
        )
    if title is not None and not isinstance(title, str):
        raise TypeError(f"title must be a string, got {type(title).__name__}")
    origin = _display_origin(hull.points)
    pts = hull.points - origin
    d = pts.shape[1]
    fig, ax = _new_axes(ax, three_d=d == 3, figsize=figsize)
    if d == 2:
        from matplotlib.collections import LineCollection, PolyCollection

        fill = PolyCollection(
            pts[hull.simplices], facecolors="#a8d5f0", edgecolors="#7fb2d6",
            linewidths=0.3, zorder=1,
        )  # fmt: skip
        fill.set_gid("simplices")
        ax.add_collection(fill)
        edge = LineCollection(
            pts[hull.boundary], colors="#0040ff", linewidths=1.8, zorder=2
        )
        edge.set_gid("boundary")
        ax.add_collection(edge)
        dots = ax.scatter(pts[:, 0], pts[:, 1], s=8, c="k", zorder=3)
        ax.set_aspect("equal", adjustable="datalim")
        ax.autoscale_view()
        _axis_labels(ax, origin)
        what = "boundary segments"
    else:
        from mpl_toolkits.mplot3d.art3d import Poly3DCollection

        ax.computed_zorder = False
        dots = ax.scatter(
            pts[:, 0], pts[:, 1], pts[:, 2], s=6, c="k", depthshade=False, zorder=1
        )
        skin = Poly3DCollection(
            pts[hull.boundary], facecolors=(0.66, 0.84, 0.94, 0.35),
            edgecolors=(0.0, 0.25, 1.0, 0.6), linewidths=0.4, zorder=2,
        )  # fmt: skip
        skin.set_gid("boundary")
        ax.add_collection3d(skin, autolim=False)
        _equal_box(ax, pts)
        ax.view_init(elev=float(view[0]), azim=float(view[1]))
        _axis_labels(ax, origin)
        what = "boundary triangles"
    dots.set_gid("points")
    line = (
        f"length {hull.length:.4g}: {len(hull.simplices)} of {len(hull.kept)} "
        f"simplices kept, {len(hull.boundary)} {what}"
    )
    ax.set_title(line if title is None else f"{title}\n{line}", fontsize="medium")
    return fig
