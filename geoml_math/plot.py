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

# Modules, not names: the names of this module are its API.
import os
import pathlib
import typing

from geoml_math import _plot_defects
from geoml_math._plot_axes import (
    axis_labels,
    check_title,
    display_origin,
    equal_box,
    new_axes,
    settle,
)
from geoml_math._plot_declus import plot_cell_size_curve, plot_declustering
from geoml_math._plot_defects import plot_defects
from geoml_math._validation import as_float

if typing.TYPE_CHECKING:  # annotations only
    from matplotlib.figure import Figure

    from geoml_math.geometry import ConcaveHull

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
DEFECT_COLOURS = _plot_defects.DEFECT_COLOURS


def save_figure(
    figure: Figure,
    path: str | os.PathLike[str],
    *,
    source: str | os.PathLike[str] | None = None,
    dpi: float = 150,
) -> pathlib.Path:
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
    from matplotlib.figure import Figure

    from geoml_math.adapters._files import atomic_output

    if not isinstance(figure, Figure):
        raise TypeError(
            f"figure must be a matplotlib Figure, got {type(figure).__name__}"
        )
    path = pathlib.Path(path)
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
# concave hull
# --------------------------------------------------------------------------


def plot_hull(
    hull: ConcaveHull,
    *,
    ax: typing.Any = None,
    title: str | None = None,
    figsize: tuple[float, float] = (7.0, 6.0),
    view: tuple[float, float] = (25.0, -60.0),
) -> Figure:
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
    check_title(title)
    origin = display_origin(hull.points)
    pts = hull.points - origin
    d = pts.shape[1]
    fig, ax = new_axes(ax, three_d=d == 3, figsize=figsize)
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
        axis_labels(ax, origin)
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
        equal_box(ax, pts)
        ax.view_init(elev=float(view[0]), azim=float(view[1]))
        axis_labels(ax, origin)
        what = "boundary triangles"
    dots.set_gid("points")
    line = (
        f"length {hull.length:.4g}: {len(hull.simplices)} of {len(hull.kept)} "
        f"simplices kept, {len(hull.boundary)} {what}"
    )
    ax.set_title(line if title is None else f"{title}\n{line}", fontsize="medium")
    settle(fig)
    return fig
