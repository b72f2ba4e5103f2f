"""The steps every picture of :mod:`geoml_math.plot` shares (private).

Its axes (the caller's, checked, or a new figure's), the round origin that
keeps mine-grid ticks readable, the axis labels that name it, and a 3-D box
true to the data's spans.  matplotlib is imported only when a function is
called.
"""

from __future__ import annotations

import numpy as np

__all__ = ["check_title", "new_axes", "display_origin", "axis_labels", "equal_box"]


def check_title(title) -> None:
    """Refuse a title that is neither None nor a string."""
    if title is not None and not isinstance(title, str):
        raise TypeError(f"title must be a string, got {type(title).__name__}")


def new_axes(ax, *, three_d: bool, figsize):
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


def display_origin(pts: np.ndarray) -> np.ndarray:
    """A round origin to draw from where coordinates dwarf their spread.

    At mine-grid coordinates (6.6e6 m, a body 50 m across) the tick labels
    would all read 6.6e6; drawing ``pts - origin`` with the origin in the
    axis labels keeps them readable.  Zero on axes that need no shift.

    Examples
    --------
    >>> display_origin(np.array([[6600010.0, 5.0], [6600060.0, 9.0]])).tolist()
    [6600000.0, 0.0]
    """
    d = pts.shape[1] if pts.ndim == 2 else 3
    if pts.size == 0:
        return np.zeros(d)
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    span = float((hi - lo).max())
    step = 10.0 ** np.ceil(np.log10(span)) if span > 0 else 1.0
    origin = np.floor(lo / step) * step
    return np.where(np.abs(lo) > 100.0 * max(span, 1e-300), origin, 0.0)


def axis_labels(ax, origin: np.ndarray, names=("x", "y", "z")) -> None:
    """Name each axis, with the origin its coordinates are drawn less."""
    setters = (ax.set_xlabel, ax.set_ylabel, getattr(ax, "set_zlabel", None))
    for name, shift, setter in zip(names, origin, setters):
        if setter is not None:
            setter(name if shift == 0 else f"{name} \u2212 {shift:.12g}")


def equal_box(ax, pts: np.ndarray) -> None:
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
