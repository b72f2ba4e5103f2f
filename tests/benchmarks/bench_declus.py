"""Benchmark: declustering_weights against the unavoidable work and GSLIB.

Run: ``.venv/bin/python tests/benchmarks/bench_declus.py [--peer-n N]``

1. ``declustering_weights`` with the automatic cell (24 sizes x 4 origins)
   on 1e5 clustered 3-D samples, against the floor + key + bincount passes
   alone (96 of them), written plainly below.  Target: within 1.3x.
2. geostatspy's ``declus`` (a line-by-line Python port of GSLIB's declus,
   2-D only) on the x, y columns of a subset, with the same 24 sizes
   (``ncell=23`` from the sweep's smallest to its largest) and 4 offsets,
   against ``declustering_weights`` on the same 2-D subset.  Target: faster.

Times are medians of several runs in this process, run round-robin so that
the engines share the machine's load; wall-clock and CPU (``process_time``)
seconds are both given, the CPU figure being the steadier on a shared
machine (everything here runs on one thread).  The ratio columns are
time / time of ``declustering_weights`` on the same input.
"""

from __future__ import annotations

import argparse
import contextlib
import io
import sys

import numpy as np
from _timing import interleaved

from geoml_math.geometry import declustering_weights


def clustered(n, d, seed=0):
    """Sparse background plus dense ore clusters with higher values."""
    rng = np.random.default_rng(seed)
    n_bg = n // 2
    bg = rng.uniform(0.0, 1000.0, (n_bg, d))
    centres = rng.uniform(200.0, 800.0, (20, d))
    which = rng.integers(0, 20, n - n_bg)
    cl = centres[which] + rng.normal(0.0, 15.0, (n - n_bg, d))
    xyz = np.vstack([bg, cl]) + np.r_[6.0e6, 7.1e6, 400.0][:d]
    values = np.r_[rng.lognormal(0.0, 0.5, n_bg), rng.lognormal(1.0, 0.5, n - n_bg)]
    return xyz, values


def plain_passes(xyz, origins=4, n_sizes=24):
    """The unavoidable work: one floor + key + bincount per size and origin."""
    n, d = xyz.shape
    lo = xyz.min(axis=0)
    span = xyz.max(axis=0) - lo
    length = span.max()
    sizes = np.geomspace(max(length / n ** (1 / d), length * 1e-3), length, n_sizes)
    for c in sizes:
        extent = np.floor(span / c + 1).astype(np.int64) + 1
        for k in range(origins):
            idx = np.floor((xyz - lo + c * k / origins) / c).astype(np.int64)
            key = idx[:, 0]
            mult = 1
            for j in range(1, d):
                mult *= extent[j - 1]
                key = key + idx[:, j] * mult
            np.bincount(key)


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n", type=int, default=100_000)
    parser.add_argument("--peer-n", type=int, default=10_000)
    parser.add_argument("--repeat", type=int, default=7)
    parser.add_argument("--peer-repeat", type=int, default=3)
    args = parser.parse_args(argv)

    xyz, values = clustered(args.n, 3)
    declustering_weights(xyz, values)  # warm up
    wall, cpu, ((w, cell), _) = interleaved(
        [lambda: declustering_weights(xyz, values), lambda: plain_passes(xyz)],
        args.repeat,
    )
    rows = [
        (f"declustering_weights, auto cell, {args.n} x 3", wall[0], cpu[0], 1, 1),
        ("floor+key+bincount x 96 (plain)", wall[1], cpu[1],
         wall[1] / wall[0], cpu[1] / cpu[0]),
    ]  # fmt: skip
    print(
        f"chosen cell {cell:.3f}; naive mean {values.mean():.4f}, "
        f"declustered mean {w @ values / w.sum():.4f}"
    )

    try:
        import geostatspy.geostats as gs
        import pandas as pd
    except ImportError as exc:
        print(f"geostatspy not importable ({exc}): peer skipped")
        gs = None
    if gs is not None:
        # A random subset, so it draws from both populations.
        rng = np.random.default_rng(1)
        pick = rng.choice(args.n, args.peer_n, replace=False)
        xy, v = xyz[pick, :2].copy(), values[pick].copy()
        n = xy.shape[0]
        span = xy.max(axis=0) - xy.min(axis=0)
        length = span.max()
        cmin = max(length / n**0.5, length * 1e-3)

        def peer():
            df = pd.DataFrame({"X": xy[:, 0], "Y": xy[:, 1], "V": v})
            with (
                contextlib.redirect_stdout(io.StringIO()),
                contextlib.redirect_stderr(io.StringIO()),
            ):
                # iminmax=1 keeps the smallest declustered mean (the high
                # values are the clustered ones); 23 steps = 24 sizes.
                return gs.declus(df, "X", "Y", "V", 1, 4, 23, cmin, length)

        wall, cpu, ((w_ours, cell_ours), (w_gs, sizes_gs, means_gs)) = interleaved(
            [lambda: declustering_weights(xy, v), peer], args.peer_repeat
        )
        rows.append((f"declustering_weights, auto cell, {n} x 2", wall[0], cpu[0],
                     1, 1))  # fmt: skip
        rows.append((f"geostatspy declus, same {n} x 2", wall[1], cpu[1],
                     wall[1] / wall[0], cpu[1] / cpu[0]))  # fmt: skip
        best = 1 + int(np.argmin(means_gs[1:]))
        print(
            f"2-D subset: ours cell {cell_ours:.2f} declustered mean "
            f"{w_ours @ v / n:.4f}; geostatspy (linear sweep, min mean) cell "
            f"{sizes_gs[best]:.2f} mean {w_gs @ v / n:.4f}; naive {v.mean():.4f}"
        )

    print(f"{'case':<46} {'wall s':>8} {'cpu s':>8} {'wall x':>7} {'cpu x':>7}")
    for name, w_, c_, rw, rc in rows:
        print(f"{name:<46} {w_:>8.4f} {c_:>8.4f} {rw:>7.2f} {rc:>7.2f}")
    return 0


if __name__ == "__main__":
    sys.exit(main())
