"""The steps every picture of :mod:`geoml_math.plot` shares (private).

Its axes (the caller's, checked, or a new figure's), the round origin that
keeps mine-grid ticks readable, the axis labels that name it, a 3-D box
true to the data's spans, and :func:`settle`, the last step: the title
wrapped to the width it has, tick labels thinned until none overlaps
another, axis labels pushed clear of their ticks, and the layout's margins
widened until no text falls outside the figure.  matplotlib is imported
only when a function is called.
"""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = [
    "check_title",
    "new_axes",
    "display_origin",
    "axis_labels",
    "offset_text",
    "equal_box",
    "settle",
]


def check_title(title: object) -> None:
    """Refuse a title that is neither None nor a string."""
    if title is not None and not isinstance(title, str):
        raise TypeError(f"title must be a string, got {type(title).__name__}")


def new_axes(
    ax: Any, *, three_d: bool, figsize: tuple[float, float]
) -> tuple[Any, Any]:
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


def offset_text(shift: float) -> str:
    """What to add to an axis's ticks, once, under its name.

    Examples
    --------
    >>> offset_text(588200.0), offset_text(-1500.0)
    ('+ 588,200 m', '\u2212 1,500 m')
    """
    sign = "+" if shift >= 0 else "\u2212"
    return f"{sign} {abs(shift):,.12g} m"


def axis_labels(
    ax: Any, origin: np.ndarray, names: tuple[str, ...] = ("x", "y", "z")
) -> None:
    """Name each axis; under the name, what its ticks are drawn less of.

    An axis drawn from a round origin (mine-grid coordinates) reads
    ``"x\\n+ 588,200 m"``: the ticks plus 588,200 m are the coordinates.
    """
    setters = (ax.set_xlabel, ax.set_ylabel, getattr(ax, "set_zlabel", None))
    for name, shift, setter in zip(names, origin, setters):
        if setter is not None:
            setter(name if shift == 0 else f"{name}\n{offset_text(shift)}")
    if ax.name == "3d":  # level, a two-line label's box stays compact
        for axis in (ax.xaxis, ax.yaxis, ax.zaxis):
            axis.set_rotate_label(False)


#: The shortest side of a 3-D box, as a fraction of its longest.
MIN_BOX_SIDE = 1.0 / 6.0


def equal_box(ax: Any, pts: np.ndarray) -> None:
    """Limits around the points and a box aspect true to their spans."""
    lo, hi = pts.min(axis=0), pts.max(axis=0)
    span = hi - lo
    big = float(span.max()) if span.size else 0.0
    pad = np.maximum(span, 1e-3 * big if big > 0 else 1.0)
    mid = (lo + hi) / 2
    ax.set_xlim(mid[0] - pad[0] / 2, mid[0] + pad[0] / 2)
    ax.set_ylim(mid[1] - pad[1] / 2, mid[1] + pad[1] / 2)
    ax.set_zlim(mid[2] - pad[2] / 2, mid[2] + pad[2] / 2)
    # True to the spans, but no side under a sixth of the longest: a shaft
    # 100 m deep and 3 m across would otherwise be a line with its tick
    # labels piled on one another.
    ax.set_box_aspect(tuple(np.maximum(pad / pad.max(), MIN_BOX_SIDE)))


# --------------------------------------------------------------------------
# settle: no text clipped, none over another
# --------------------------------------------------------------------------

#: Layout rounds :func:`settle` takes at most (each is one draw, surfaces hidden).
SETTLE_ROUNDS = 12

#: Pixels of clear space kept between two texts and round the figure's edge.
_GAP = 2.0


def settle(fig: Any) -> None:
    """Lay the figure's texts out so that none is clipped or overlaps another.

    Each round draws the figure without rendering (its collections hidden,
    so a large surface costs nothing) and then: wraps each axes' title at
    its ``" · "`` separators (then at spaces) to the width it has between
    the figure's left edge and its legend; halves the ticks of any axis
    whose tick labels overlap; moves an axis label off the tick labels it
    overlaps; and, for a figure with a constrained layout, widens the
    layout's margins by what falls outside the figure.  It stops when a
    round changes nothing.
    """
    hidden = [
        c for ax in fig.axes for c in ax.collections if c.get_visible()
    ]  # fmt: skip
    for c in hidden:
        # Out of the layout for good, so that hidden or shown it is the same.
        c.set_in_layout(False)
        c.set_visible(False)
    try:
        for _ in range(SETTLE_ROUNDS):
            fig.draw_without_rendering()
            renderer = fig._get_renderer()
            changed = False
            for ax in fig.axes:
                changed |= _wrap_title(fig, ax, renderer)
                for axis in _axes_of(ax):
                    changed |= _thin_ticks(axis, renderer)
                changed |= _thin_crossing(ax, renderer)
                for axis in _axes_of(ax):
                    changed |= _clear_label(ax, axis, renderer)
            changed |= _widen_margins(fig, renderer)
            if not changed:
                break
    finally:
        for c in hidden:
            c.set_visible(True)


def _axes_of(ax):
    """The x, y (and z) Axis objects of an axes."""
    return [a for a in (ax.xaxis, ax.yaxis, getattr(ax, "zaxis", None)) if a]


def drawn_tick_labels(axis: Any) -> list[Any]:
    """The tick labels the axis draws: visible, non-empty, within its view."""
    lo, hi = sorted(axis.get_view_interval())
    slack = (hi - lo) * 1e-9
    out = []
    for tick in axis.get_major_ticks():
        label = tick.label1
        if not (lo - slack <= tick.get_loc() <= hi + slack):
            continue
        if label.get_visible() and label.get_text().strip():
            out.append(label)
    return out


def _clash(a, b) -> bool:
    """Whether two display boxes come within ``_GAP`` pixels of each other."""
    return (
        a.x0 < b.x1 + _GAP
        and b.x0 < a.x1 + _GAP
        and a.y0 < b.y1 + _GAP
        and b.y0 < a.y1 + _GAP
    )


def _thin_ticks(axis, renderer) -> bool:
    """Fewer ticks on an axis whose drawn tick labels overlap."""
    from matplotlib.ticker import LogLocator, MaxNLocator

    labels = drawn_tick_labels(axis)
    if isinstance(axis.get_major_locator(), LogLocator):
        return _drop_minor_labels(axis, labels, renderer)
    boxes = [t.get_window_extent(renderer) for t in labels]
    if len(boxes) < 2:
        return False
    if not any(_clash(a, b) for i, a in enumerate(boxes) for b in boxes[i + 1 :]):
        return False
    if len(boxes) > 3:
        axis.set_major_locator(MaxNLocator(nbins=max(1, (len(boxes) - 1) // 2)))
    else:  # an axis too short for two labels (flat data): its middle tick
        _middle_tick(axis)
    return True


def _drop_minor_labels(axis, labels, renderer) -> bool:
    """Unlabel a log axis's minor ticks when its labels overlap."""
    from matplotlib.ticker import NullFormatter

    lo, hi = sorted(axis.get_view_interval())
    minor = [
        t.label1
        for t in axis.get_minor_ticks()
        if lo <= t.get_loc() <= hi and t.label1.get_visible() and t.label1.get_text()
    ]
    boxes = [t.get_window_extent(renderer) for t in labels + minor]
    if not minor or not any(
        _clash(a, b) for i, a in enumerate(boxes) for b in boxes[i + 1 :]
    ):
        return False
    axis.set_minor_formatter(NullFormatter())
    return True


def _middle_tick(axis) -> None:
    """Keep only the tick nearest the middle of the axis's view."""
    from matplotlib.ticker import FixedLocator

    locs = np.array([tick.get_loc() for tick in axis.get_major_ticks()])
    mid = float(np.mean(axis.get_view_interval()))
    axis.set_major_locator(FixedLocator([locs[np.argmin(np.abs(locs - mid))]]))


def _thin_crossing(ax, renderer) -> bool:
    """Fewer ticks on the busier of two axes whose tick labels meet (3-D)."""
    from matplotlib.ticker import MaxNLocator

    axes = _axes_of(ax)
    boxes = [
        [t.get_window_extent(renderer) for t in drawn_tick_labels(a)] for a in axes
    ]
    for i in range(len(axes)):
        for j in range(i + 1, len(axes)):
            if not any(_clash(a, b) for a in boxes[i] for b in boxes[j]):
                continue
            busy = i if len(boxes[i]) >= len(boxes[j]) else j
            if len(boxes[busy]) <= 1:  # one label each: move the later's out
                pad = axes[j].get_major_ticks()[0].get_pad()
                if pad >= 16.0:
                    continue
                axes[j].set_tick_params(pad=pad + 4.0)
                return True
            if len(boxes[busy]) > 3:
                n = max(1, (len(boxes[busy]) - 1) // 2)
                axes[busy].set_major_locator(MaxNLocator(nbins=n))
            else:
                _middle_tick(axes[busy])
            return True
    return False


def _clear_label(ax, axis, renderer) -> bool:
    """Push an axis label off the tick labels and other labels it overlaps."""
    label = axis.label
    if not (label.get_visible() and label.get_text()):
        return False
    box = label.get_window_extent(renderer)
    others = [t for a in _axes_of(ax) for t in drawn_tick_labels(a)]
    others += [a.label for a in _axes_of(ax) if a is not axis and a.label.get_text()]
    if not any(_clash(box, t.get_window_extent(renderer)) for t in others):
        return False
    start = getattr(axis, "geoml_labelpad", None)
    if start is None:
        start = axis.geoml_labelpad = axis.labelpad
    if axis.labelpad >= start + 24.0:
        return False  # give up rather than push it off the page
    axis.labelpad += 4.0
    return True


def _wrap_title(fig, ax, renderer) -> bool:
    """Re-wrap the axes' title to the width it has; True if it changed."""
    title = ax.title
    text = getattr(title, "geoml_full_text", None)
    if text is None or title.get_text() not in text["wrapped"]:
        text = {"full": title.get_text(), "wrapped": set()}
        title.geoml_full_text = text
    if not text["full"]:
        return False
    right = fig.bbox.width
    for legend in fig.legends:
        right = min(right, legend.get_window_extent(renderer).x0)
    # The width left of the legend, not the axes': they shrink as it grows.
    width = max(right - 4 * _GAP, 20.0)
    wrapped = _wrapped(text["full"], width, title, renderer)
    text["wrapped"].add(wrapped)
    if wrapped == title.get_text():
        return False
    title.set_text(wrapped)
    return True


def _wrapped(full: str, width: float, title, renderer) -> str:
    """``full``'s lines re-joined at ``" · "`` (then spaces) within ``width`` px."""
    from matplotlib.text import Text

    probe = Text(text="", fontproperties=title.get_fontproperties())
    probe.set_figure(title.get_figure())

    def fits(s):
        probe.set_text(s)
        return probe.get_window_extent(renderer).width <= width

    out = []
    for line in full.split("\n"):
        for piece in _greedy(line.split(" \u00b7 "), " \u00b7 ", fits):
            if fits(piece):
                out.append(piece)
            else:  # too wide alone: break it at spaces, a long word anywhere
                for part in _greedy(piece.split(" "), " ", fits):
                    out.extend(
                        _greedy(list(part), "", fits) if not fits(part) else [part]
                    )
    return "\n".join(out)


def _greedy(parts, sep, fits):
    """Join ``parts`` with ``sep`` into as few lines as ``fits`` allows."""
    lines = []
    for part in parts:
        if lines and fits(lines[-1] + sep + part):
            lines[-1] += sep + part
        else:
            lines.append(part)
    return lines


def _widen_margins(fig, renderer) -> bool:
    """Narrow a constrained layout's rectangle by what falls outside the figure.

    Only the sides that overflow move in, each by its overflow.
    """
    from matplotlib.layout_engine import ConstrainedLayoutEngine

    engine = fig.get_layout_engine()
    if not isinstance(engine, ConstrainedLayoutEngine):
        return False
    w, h = fig.bbox.width, fig.bbox.height
    over = np.zeros(4)  # left, bottom, right, top, in pixels
    for text in visible_texts(fig):
        b = text.get_window_extent(renderer)
        over = np.maximum(over, [-b.x0, -b.y0, b.x1 - w, b.y1 - h])
    if not (over > 0).any():
        return False
    left, bottom, width, height = engine.get()["rect"]
    move = (over + np.where(over > 0, _GAP, 0.0)) / [w, h, w, h]
    left, bottom = left + move[0], bottom + move[1]
    width, height = width - move[0] - move[2], height - move[1] - move[3]
    if min(width, height) < 0.5:
        return False  # give up rather than shrink the axes to nothing
    engine.set(rect=(left, bottom, width, height))
    return True


def visible_texts(fig: Any) -> list[Any]:
    """Every text the figure draws: titles, axis and tick labels, legends."""
    out = [t for t in (fig._suptitle, fig._supxlabel, fig._supylabel) if t]
    for ax in fig.axes:
        out += [ax.title, ax._left_title, ax._right_title]
        for axis in _axes_of(ax):
            out += [axis.label, *drawn_tick_labels(axis), axis.offsetText]
        if ax.get_legend() is not None:
            out += ax.get_legend().get_texts()
    for legend in fig.legends:
        out += legend.get_texts()
    return [t for t in out if t.get_visible() and t.get_text().strip()]
