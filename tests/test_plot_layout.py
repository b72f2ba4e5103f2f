"""Pictures that read: no text clipped by the figure's edge, none over another.

Every real fixture (and the constructed ones) is drawn small, with Agg, and
every text the figure draws (title, axis labels, tick labels of all three
3-D axes, legend entries) is measured with ``Text.get_window_extent`` on the
canvas's renderer: each box must lie inside the figure and no two may
overlap.  The texts are those the draw itself drew (``Text.draw`` recorded),
so ticks outside the view, which are not drawn, are not counted.
"""

from __future__ import annotations

import itertools
from pathlib import Path

import matplotlib
import numpy as np
import pytest
from matplotlib.backends.backend_agg import FigureCanvasAgg
from matplotlib.text import Text

from geoml_math._loading import load_surface
from geoml_math.geometry import concave_hull
from geoml_math.plot import (
    plot_cell_size_curve,
    plot_declustering,
    plot_defects,
    plot_hull,
)

# The layout pass (plot's settle) is measured against matplotlib 3.11's text
# extents; on 3.10, the floor, tick labels of a few fixtures still touch
# (seen in the floors run: '1000' overlaps '2000' on 3dface.dxf).  The
# pictures are drawn there all the same; docs/install.rst says so.
pytestmark = pytest.mark.skipif(
    tuple(int(p) for p in matplotlib.__version__.split(".")[:2]) < (3, 11),
    reason="the picture layout guarantee needs matplotlib 3.11",
)

ROOT = Path(__file__).resolve().parent.parent / "fixtures"
FIXTURES = sorted(
    p
    for d in ("real", "constructed")
    for p in (ROOT / d).iterdir()
    if p.suffix.lower() not in (".md", ".py")
)
SMALL = (5.0, 4.0)


def drawn_texts(fig, monkeypatch):
    """``(text, box)`` of every non-empty text the Agg draw draws."""
    seen = []
    draw = Text.draw

    def recording(self, renderer):
        draw(self, renderer)
        if self.get_visible() and self.get_text().strip():
            seen.append((self, self.get_window_extent(renderer)))

    canvas = FigureCanvasAgg(fig)
    with monkeypatch.context() as m:
        m.setattr(Text, "draw", recording)
        canvas.draw()
    renderer = canvas.get_renderer()
    assert renderer is not None
    return seen


def layout_faults(fig, monkeypatch):
    """Texts outside the figure, and pairs of texts that overlap."""
    texts = drawn_texts(fig, monkeypatch)
    w, h = fig.bbox.width, fig.bbox.height
    faults = [
        f"clipped {t.get_text()!r} at {np.round(b.extents, 1).tolist()}"
        for t, b in texts
        if b.x0 < 0 or b.y0 < 0 or b.x1 > w or b.y1 > h
    ]
    for (t1, b1), (t2, b2) in itertools.combinations(texts, 2):
        dx = min(b1.x1, b2.x1) - max(b1.x0, b2.x0)
        dy = min(b1.y1, b2.y1) - max(b1.y0, b2.y0)
        if dx > 0 and dy > 0:
            faults.append(f"{t1.get_text()!r} overlaps {t2.get_text()!r}")
    return texts, faults


@pytest.mark.parametrize("path", FIXTURES, ids=[p.name for p in FIXTURES])
def test_every_fixture_draws_with_no_text_clipped_or_overlapping(path, monkeypatch):
    surface = load_surface(path)
    fig = plot_defects(
        surface.points, surface.triangles, title=path.name, figsize=SMALL
    )
    texts, faults = layout_faults(fig, monkeypatch)
    assert not faults, faults
    # all three 3-D axes drew tick labels, and the title was drawn
    ax = fig.axes[0]
    drawn = {id(t) for t, _ in texts}
    for axis in (ax.xaxis, ax.yaxis, ax.zaxis):
        assert any(id(t) in drawn for t in axis.get_ticklabels()), axis.axis_name
    assert id(ax.title) in drawn


def topography(n=320, origin=(588_200.0, 6_641_800.0, 350.0)):
    """A 2 n**2-face sheet at mine-grid coordinates, gently rolling."""
    g = np.linspace(0.0, 8000.0, n + 1)
    x, y = np.meshgrid(g, g, indexing="ij")
    z = 40.0 * np.sin(x / 900.0) * np.cos(y / 1300.0)
    points = np.column_stack([x.ravel(), y.ravel(), z.ravel()]) + origin
    i = np.arange(n)[:, None] * (n + 1) + np.arange(n)[None, :]
    a, b, c, d = i, i + n + 1, i + n + 2, i + 1
    tri = np.concatenate(
        [np.stack([a, b, c], -1).reshape(-1, 3), np.stack([a, c, d], -1).reshape(-1, 3)]
    )
    return points, tri


@pytest.mark.slow
def test_the_204800_face_topography_at_mine_grid_reads(monkeypatch):
    points, triangles = topography()
    assert triangles.shape == (204_800, 3)
    fig = plot_defects(
        points, triangles, title="topography", figsize=SMALL,
        intersections=False, slivers=False,
    )  # fmt: skip
    _, faults = layout_faults(fig, monkeypatch)
    assert not faults, faults
    assert fig.axes[0].get_ylabel() == "y\n+ 6,640,000 m"  # x needs no shift


@pytest.mark.parametrize("figsize", [(5.0, 4.0), (8.0, 6.0), (12.0, 4.0)])
def test_the_shaft_reads_at_any_figure_size(figsize, monkeypatch):
    surface = load_surface(ROOT / "real" / "shafts_small.dxf")
    fig = plot_defects(
        surface.points, surface.triangles, title="shafts_small.dxf", figsize=figsize
    )
    _, faults = layout_faults(fig, monkeypatch)
    assert not faults, faults
    assert fig.axes[0].get_xlabel() == "x\n+ 588,200 m"


def test_a_flat_sheet_reads(monkeypatch):
    """A 3DFACE sheet at z = 0: its z axis is drawn, short, with a label."""
    surface = load_surface(ROOT / "real" / "3dface.dxf")
    assert np.ptp(surface.points[:, 2]) == 0
    fig = plot_defects(surface.points, surface.triangles, figsize=SMALL)
    texts, faults = layout_faults(fig, monkeypatch)
    assert not faults, faults
    z_labels = {id(t) for t in fig.axes[0].zaxis.get_ticklabels()}
    assert sum(id(t) in z_labels for t, _ in texts) >= 1


def test_a_long_title_is_wrapped_not_cut(monkeypatch):
    pts = np.array([[0, 0, 0], [1, 0, 0], [0, 1, 0], [0, 0, 1]], float)
    tri = np.array([[0, 2, 1], [0, 1, 3], [1, 2, 3], [0, 3, 2]])
    name = "a_rather_long_wireframe_file_name_from_the_mine_survey_office.dxf"
    fig = plot_defects(pts, tri, title=name, figsize=SMALL)
    _, faults = layout_faults(fig, monkeypatch)
    assert not faults, faults
    title = fig.axes[0].get_title()
    assert title.replace("\n", "").startswith(name)  # broken, all of it kept
    assert title.count("\n") >= 3


def test_the_other_pictures_read_at_mine_grid(monkeypatch):
    rng = np.random.default_rng(0)
    xy = rng.uniform(0, 500, (200, 2)) + [588_200.0, 6_641_800.0]
    grade = rng.lognormal(size=200)
    for fig in (
        plot_declustering(xy, grade, figsize=SMALL),
        plot_cell_size_curve(xy, grade, figsize=SMALL),
        plot_hull(concave_hull(xy, 200.0), figsize=SMALL),
    ):
        _, faults = layout_faults(fig, monkeypatch)
        assert not faults, faults
