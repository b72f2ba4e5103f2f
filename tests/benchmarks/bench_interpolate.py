"""Benchmark: geoml_math.interpolate against SciPy.

Run as ``.venv/bin/python tests/benchmarks/bench_interpolate.py [--repeat R]``.

* CubicSpline.interpolate, fit plus evaluation of 1e6 points on 1e3 knots,
  traced with tf.function, against scipy.interpolate.CubicSpline (fit plus
  evaluation) and CubicHermiteSpline (the same interpolant as ours).
* CubicConv3DSeparable.interpolate of 1e6 points on a 128**3 grid, traced,
  against scipy.ndimage.map_coordinates(order=3, prefilter=False) on the same
  points (which pays its conversion to index units inside the timer, as we
  pay ours to a Fortran-order vector).

Trace (the first call: tracing plus graph optimisation) is reported apart from
run time; run times are medians of R calls after it. Default threading for
both TensorFlow and SciPy (SciPy's kernels here are single-threaded).
"""

from __future__ import annotations

import argparse
import os
import statistics
import time

os.environ.setdefault("TF_CPP_MIN_LOG_LEVEL", "2")

import numpy as np
import scipy
import tensorflow as tf
from scipy.interpolate import CubicHermiteSpline
from scipy.interpolate import CubicSpline as SciPyCubicSpline
from scipy.ndimage import map_coordinates

from geoml_math.interpolate import CubicConv3DSeparable, CubicSpline


def median_time(fn, repeat):
    times = []
    for _ in range(repeat):
        t0 = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t0)
    return statistics.median(times)


def first_call(fn):
    t0 = time.perf_counter()
    fn()
    return time.perf_counter() - t0


def bench_spline(repeat, rng):
    n_knots, n_points = 1000, 1_000_000
    x = np.sort(rng.uniform(0.0, 100.0, n_knots))
    y = np.sin(x / 7.0) + 0.1 * rng.normal(size=n_knots)
    xnew = rng.uniform(0.0, 100.0, n_points)
    spline = CubicSpline()
    traced = tf.function(lambda a, b, c: spline.interpolate(a, b, c))
    tx, ty, txn = (tf.constant(v[:, None]) for v in (x, y, xnew))

    def ours():
        return traced(tx, ty, txn).numpy()

    trace = first_call(ours)
    slopes = spline.interpolate_d1(x, y, x).numpy()  # the same knot slopes

    def scipy_cubic():
        return SciPyCubicSpline(x, y)(xnew)

    def scipy_hermite():
        return CubicHermiteSpline(x, y, slopes)(xnew)

    got = ours()[:, 0]
    inside = (xnew >= x[0]) & (xnew <= x[-1])  # SciPy extrapolates the cubic
    err = np.abs(got - scipy_hermite())[inside].max()
    rows = [
        ("geoml CubicSpline (tf.function)", median_time(ours, repeat)),
        ("scipy CubicSpline fit+eval", median_time(scipy_cubic, repeat)),
        ("scipy CubicHermiteSpline fit+eval", median_time(scipy_hermite, repeat)),
    ]
    return "spline: 1e6 points on 1e3 knots", trace, rows, err


def bench_cubic_conv(repeat, rng):
    n, n_points = 128, 1_000_000
    axis = np.linspace(-50.0, 77.0, n)
    vol = rng.normal(size=(n, n, n))
    pts = rng.uniform(axis[0], axis[-1], (n_points, 3))
    f = CubicConv3DSeparable([axis, axis, axis])
    traced = tf.function(lambda v, p: f.interpolate(v, p))
    tp = tf.constant(pts)

    def ours():
        values = tf.constant(vol.ravel(order="F"))
        return traced(values, tp).numpy()

    trace = first_call(ours)
    step = axis[1] - axis[0]

    def scipy_map():
        idx = ((pts - axis[0]) / step).T
        return map_coordinates(vol, idx, order=3, prefilter=False, mode="nearest")

    # a different interpolant (the cubic B-spline basis applied to the raw
    # values, a smoothing approximation, not Keys): the comparison is of speed
    # on the same 64-node stencils; the RMS difference is printed for the
    # record only.
    diff = np.sqrt(np.mean((ours() - scipy_map()) ** 2))
    rows = [
        ("geoml CubicConv3DSeparable (tf.function)", median_time(ours, repeat)),
        ("scipy map_coordinates order=3", median_time(scipy_map, repeat)),
    ]
    return "cubic conv: 1e6 points on 128^3", trace, rows, diff


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5)
    args = parser.parse_args()
    rng = np.random.default_rng(0)
    print(
        f"tensorflow {tf.__version__}, scipy {scipy.__version__}, "
        f"numpy {np.__version__}, {os.cpu_count()} cpus, "
        f"median of {args.repeat}"
    )
    for bench in (bench_spline, bench_cubic_conv):
        title, trace, rows, check = bench(args.repeat, rng)
        ours = rows[0][1]
        print(f"\n{title}  (trace + first call {trace:.2f} s; check {check:.2e})")
        print(f"  {'':44s} {'median s':>10s} {'ours / peer':>12s}")
        for name, t in rows:
            ratio = "" if t is ours else f"{ours / t:12.2f}"
            print(f"  {name:44s} {t:10.4f} {ratio}")


if __name__ == "__main__":
    main()
