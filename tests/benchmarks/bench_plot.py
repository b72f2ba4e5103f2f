"""How long plot_defects takes to build and to render, by mesh size.

Run: ``.venv/bin/python tests/benchmarks/bench_plot.py``. Prints medians of
five runs: building the figure (welding, edge table, components, artists)
and rendering it to PNG at 100 dpi with Agg, with and without the wireframe.
An icosphere with five triangles removed (so there are open edges to draw).
"""

from __future__ import annotations

import io
import time

import numpy as np


def _sphere(subdivisions):
    import trimesh

    m = trimesh.creation.icosphere(subdivisions=subdivisions)
    return np.asarray(m.vertices), np.asarray(m.faces)[5:]


def _median(fn, *args, repeat=5, **kwargs):
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn(*args, **kwargs)
        times.append(time.perf_counter() - t0)
    return float(np.median(times))


def main():
    from geoml_math.plot import plot_defects

    print(f"{'triangles':>10} {'wireframe':>9} {'build s':>9} {'render s':>9}")
    for sub in (3, 4, 5, 6):
        pts, tri = _sphere(sub)
        for wire in (True, False):
            build = _median(plot_defects, pts, tri, wireframe=wire)
            fig = plot_defects(pts, tri, wireframe=wire)
            render = _median(fig.savefig, io.BytesIO(), format="png", dpi=100, repeat=3)
            print(f"{len(tri):>10} {wire!s:>9} {build:>9.3f} {render:>9.3f}")


if __name__ == "__main__":
    main()
