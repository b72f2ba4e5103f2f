"""The declustering pictures: weights on the map, the cell-size curve (private).

Public through :mod:`geoml_math.plot`; each drawing step is a function here.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any

import numpy as np

from geoml_math._numeric import FLOAT
from geoml_math._plot_axes import (
    axis_labels,
    check_title,
    display_origin,
    new_axes,
    settle,
)
from geoml_math._typing import ArrayLike
from geoml_math._validation import as_float, as_int, as_points

if TYPE_CHECKING:  # annotations only
    from matplotlib.colors import Colormap
    from matplotlib.figure import Figure

__all__ = ["plot_declustering", "plot_cell_size_curve"]


def _coordinates_and_values(coordinates, values, *, need_values: bool):
    from geoml_math.geometry._declus import check_values

    coords = as_points(coordinates, "coordinates", dims=(1, 2, 3))
    if values is None:
        if need_values:
            raise ValueError("values are needed: give one per location")
        return coords, None
    return coords, check_values(values, coords.shape[0])


def _weights_and_cell(coords, vals, weights, cell, origins, n_sizes):
    """The weights to colour by and the cell to draw (None: no lattice)."""
    from geoml_math.geometry import declustering_weights

    n = coords.shape[0]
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
        return weights, cell
    weights = np.asarray(weights, dtype=FLOAT)
    if weights.shape != (n,):
        raise ValueError(
            f"weights must be a ({n},) array, one per location, got shape "
            f"{weights.shape}"
        )
    return weights, cell


def _draw_lattice(ax, coords, xy, cell) -> None:
    """The lines of the first lattice, from the samples' minimum corner."""
    from matplotlib.collections import LineCollection

    d = coords.shape[1]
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


def _means_line(n, d, vals, weights, cell) -> str:
    """The title's line: the cell and the naive and declustered means."""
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
    return " · ".join(parts) if parts else f"{n} samples"


def plot_declustering(
    coordinates: ArrayLike,
    values: ArrayLike | None = None,
    weights: ArrayLike | None = None,
    cell: float | None = None,
    *,
    origins: int = 4,
    n_sizes: int = 24,
    ax: Any = None,
    cmap: str | Colormap = "viridis",
    title: str | None = None,
    figsize: tuple[float, float] = (7.0, 6.0),
    size: float = 18.0,
) -> Figure:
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
    coords, vals = _coordinates_and_values(coordinates, values, need_values=False)
    n, d = coords.shape
    check_title(title)
    if cell is not None:
        cell = as_float(cell, "cell", positive=True)
    weights, cell = _weights_and_cell(coords, vals, weights, cell, origins, n_sizes)
    fig, ax = new_axes(ax, three_d=False, figsize=figsize)

    origin = display_origin(coords)
    coords = coords - origin
    if d == 1:
        if vals is None:
            raise ValueError("1-D coordinates are plotted against values: give values")
        xy = np.column_stack([coords[:, 0], vals])
        axis_labels(ax, origin, names=("x",))
        ax.set_ylabel("value")
    else:
        xy = coords[:, :2]
        axis_labels(ax, origin[:2], names=("x (east)", "y (north)"))
    if cell is not None:
        _draw_lattice(ax, coords, xy, cell)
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
    line = _means_line(n, d, vals, weights, cell)
    ax.set_title(line if title is None else f"{title}\n{line}", fontsize="medium")
    settle(fig)
    return fig


def _cell_size_sweep(coords, vals, origins, n_sizes):
    """(sizes, declustered means, naive mean) of declustering's cell sweep.

    The sweep of ``declustering_weights``' automatic choice, on the
    finite-valued samples alone, as it makes it.
    """
    from geoml_math.geometry._declus import cell_size_sweep

    finite = np.isfinite(vals)
    n = int(np.count_nonzero(finite))
    if n < 2:
        raise ValueError(f"the cell-size curve needs two finite values, got {n}")
    sizes, means = cell_size_sweep(coords, vals, origins, n_sizes)
    if sizes.size == 0:
        raise ValueError("the samples with finite values are all in one place")
    return sizes, means, float(vals[finite].mean())


def plot_cell_size_curve(
    coordinates: ArrayLike,
    values: ArrayLike,
    *,
    origins: int = 4,
    n_sizes: int = 24,
    ax: Any = None,
    title: str | None = None,
    figsize: tuple[float, float] = (7.0, 4.5),
) -> Figure:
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
    check_title(title)
    sizes, means, naive = _cell_size_sweep(coords, vals, origins, n_sizes)
    weights, cell = declustering_weights(coords, vals, origins=origins, n_sizes=n_sizes)
    finite = np.isfinite(vals)
    w = weights[finite]
    chosen_mean = float(w @ vals[finite] / w.sum())

    fig, ax = new_axes(ax, three_d=False, figsize=figsize)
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
    settle(fig)
    return fig
