"""Benchmark: concave_hull against SciPy's Delaunay alone and alphashape.

Run: ``.venv/bin/python tests/benchmarks/bench_hull.py [--alpha-n2 N] [--alpha-n3 N]``

Inputs: points spread uniformly over a C-shaped region (a 1000 m ring
sector, 2-D; the same extruded 200 m, 3-D), local coordinates.  The hull
length is 4x the mean spacing, so the notch of the C stays open.

1. ``concave_hull`` on 1e5 2-D and 1e4 3-D points against
   ``scipy.spatial.Delaunay`` on the same points (the triangulation the hull
   is built from; target: within 1.5x).
2. The ``alphashape`` package at the same radius (``alpha = 1 / length``,
   its circumradius test) against ``concave_hull``, on a subset, because
   alphashape is slow (a Python loop over simplices and a shapely union in
   2-D; a trimesh build in 3-D).  Target: >= 50x faster.

Times are medians of several runs in this process; the ratio column is
time / time of ``concave_hull`` on the same points.
"""

from __future__ import annotations

import argparse
import statistics
import sys
import time

import numpy as np

from geoml_math.geometry import concave_hull


def c_shape(n, d, seed=0):
    """Uniform points in a ring sector 300..500 m, leaving a 60-degree gap."""
    rng = np.random.default_rng(seed)
    out = np.empty((0, d))
    while len(out) < n:
        p = rng.uniform(-500.0, 500.0, (2 * n, 2))
        r = np.hypot(p[:, 0], p[:, 1])
        ang = np.degrees(np.arctan2(p[:, 1], p[:, 0]))
        keep = (r > 300) & (r < 500) & (np.abs(ang) > 30)
        p = p[keep]
        if d == 3:
            p = np.c_[p, rng.uniform(0.0, 200.0, len(p))]
        out = np.vstack([out, p])
    out = out[:n]
    volume = np.pi * (500**2 - 300**2) * 300 / 360 * (200.0 if d == 3 else 1.0)
    spacing = (volume / n) ** (1 / d)
    return out, 4.0 * spacing


def median_time(fn, repeat):
    times, out = [], None
    for _ in range(repeat):
        t = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t)
    return statistics.median(times), out


def alphashape_run(points, length):
    import alphashape

    return alphashape.alphashape(points, 1.0 / length)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n2", type=int, default=100_000)
    parser.add_argument("--n3", type=int, default=10_000)
    parser.add_argument("--alpha-n2", type=int, default=5_000)
    parser.add_argument("--alpha-n3", type=int, default=2_000)
    parser.add_argument("--repeat", type=int, default=5)
    args = parser.parse_args(argv)
    from scipy.spatial import Delaunay

    rows = []
    for d, n, n_alpha in ((2, args.n2, args.alpha_n2), (3, args.n3, args.alpha_n3)):
        points, length = c_shape(n, d)
        concave_hull(points[:100], length)  # warm up
        t_ours, hull = median_time(lambda: concave_hull(points, length), args.repeat)
        t_del, _ = median_time(lambda: Delaunay(points), args.repeat)
        rows.append(
            (f"{d}-D concave_hull, n={n}", t_ours, 1.0, f"{hull.kept.sum()} kept")
        )
        rows.append((f"{d}-D scipy Delaunay alone, n={n}", t_del, t_del / t_ours, ""))
        try:
            import alphashape  # noqa: F401
        except ImportError as exc:
            print(f"alphashape not importable ({exc}): peer skipped")
            continue
        sub, sub_length = c_shape(n_alpha, d, seed=1)
        t_small, small = median_time(
            lambda: concave_hull(sub, sub_length), args.repeat
        )
        t_alpha, shape = median_time(lambda: alphashape_run(sub, sub_length), 3)
        if d == 2:
            kept_area = np.linalg.det(
                sub[small.simplices[:, 1:]] - sub[small.simplices[:, :1]]
            ).sum() / 2
            note = f"area ours {kept_area:.0f}, alphashape {shape.area:.0f}"
        else:
            kept_vol = np.linalg.det(
                sub[small.simplices[:, 1:]] - sub[small.simplices[:, :1]]
            ).sum() / 6
            note = f"volume ours {kept_vol:.0f}, alphashape {abs(shape.volume):.0f}"
        rows.append((f"{d}-D concave_hull, n={n_alpha}", t_small, 1.0, ""))
        rows.append(
            (f"{d}-D alphashape, same n={n_alpha}", t_alpha, t_alpha / t_small, note)
        )

    print(f"{'case':<40} {'median s':>9} {'ratio':>8}  note")
    for name, t, r, note in rows:
        print(f"{name:<40} {t:>9.4f} {r:>8.2f}  {note}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
