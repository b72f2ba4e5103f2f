"""Benchmark: inside_solid against trimesh, libigl and pyvista/VTK.

Run:  .venv/bin/python tests/benchmarks/bench_inside.py [--quick]

The body is a bumpy closed sphere of 81,920 triangles (icosphere, 6
subdivisions, radius 100 m modulated by 15 %), the queries uniform random
points in a box 30 % larger than the body: 2e3 of them (where the default
answers with its exact ray, building no Embree scene: issue 18), 1e5 and
1e6.  Each engine gets the same arrays;
peers pay their own conversions (building a trimesh.Trimesh or pyvista
PolyData) inside the timer, as inside_solid pays its validation, centring and
scene building.

Times are wall-clock and CPU (process_time, summed over threads) medians
of several runs in this process, the engines taking turns (round robin) so
that load on the shared machine hits all alike; the VTK engines run fewer
times (tens of seconds each at 1e6 points).  Ratios
are engine time / our default's time (above 1: we are faster).  Embree's
casts run on a thread per core (it releases the GIL); libigl threads itself.

The same is then done at mine-grid coordinates, the body and queries shifted
by (6e6, 6e6, 1e3) m, counting wrong answers.  The reference is libigl's
exact double-precision winding number, evaluated on every point where any two
engines disagree and on a random sample of 2,000 others (where all agree).
"uncentred embree" is our own ray caster handed the shifted coordinates
without centring, to show why inside_solid centres: float32 resolves 0.5 m
at 6e6 m, and its step past each hit must then grow with the coordinates too.
"""

from __future__ import annotations

import argparse
import sys
import time
import warnings

import numpy as np

from geoml_math.geometry import inside_solid

OFFSET = np.array([6e6, 6e6, 1e3])


def bumpy_body(subdivisions=6, radius=100.0):
    import trimesh

    m = trimesh.creation.icosphere(subdivisions=subdivisions)
    v = np.asarray(m.vertices, dtype=float)
    bump = 1.0 + 0.15 * np.sin(5 * v[:, 0]) * np.sin(5 * v[:, 1]) * np.sin(5 * v[:, 2])
    return v * (radius * bump)[:, None], np.asarray(m.faces, dtype=np.int64)


def median_time(fn, repeat):
    times, out = [], None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn()
        times.append(time.perf_counter() - t0)
    return float(np.median(times)), out


def interleaved(engines, repeats):
    """Median wall time of each engine, the runs taken in turn (round robin).

    Interleaving keeps a change in the shared machine's load from favouring
    whichever engine happened to run first.
    """
    times = {name: [] for name in engines}
    cpu = {name: [] for name in engines}
    answers = {}
    for r in range(max(repeats.values())):
        for name, fn in engines.items():
            if r < repeats[name]:
                t0, c0 = time.perf_counter(), time.process_time()
                answers[name] = fn()
                cpu[name].append(time.process_time() - c0)
                times[name].append(time.perf_counter() - t0)
    med = {name: float(np.median(t)) for name, t in times.items()}
    return med, {name: float(np.median(c)) for name, c in cpu.items()}, answers


def peers(points, triangles, queries):
    import igl
    import pyvista as pv
    import trimesh

    def trimesh_contains():
        m = trimesh.Trimesh(vertices=points, faces=triangles, process=False)
        return m.contains(queries)

    def igl_fast_winding_number():
        return np.abs(igl.fast_winding_number(points, triangles, queries)) > 0.5

    def pyvista_select_enclosed_points():
        faces = np.column_stack([np.full(len(triangles), 3), triangles]).ravel()
        surface = pv.PolyData(points, faces=faces)
        with warnings.catch_warnings():
            warnings.simplefilter("ignore")
            out = pv.PolyData(queries).select_enclosed_points(
                surface, check_surface=False
            )
        return np.asarray(out.point_data["SelectedPoints"]).astype(bool)

    return {
        "trimesh.contains": trimesh_contains,
        "igl.fast_winding_number": igl_fast_winding_number,
        "pyvista select_enclosed_points": pyvista_select_enclosed_points,
    }


def ours(points, triangles, queries):
    def run(method):
        return lambda: inside_solid((points, triangles), queries, method=method)

    from geoml_math.geometry._inside import METHODS

    engines = {
        "inside_solid (auto)": run("auto"),
        "inside_solid exact_ray": run("exact_ray"),
        "inside_solid fast_winding_number": run("fast_winding_number"),
        "inside_solid vtk": run("vtk"),
    }
    if "exact_ray" not in METHODS:  # a checkout from before issue 18
        del engines["inside_solid exact_ray"]
    return engines


def uncentred_embree(points, triangles, queries):
    from geoml_math.adapters._embree import inside_by_rays

    return inside_by_rays(points, triangles, queries)


def reference(points, triangles, queries, answers, rng, sample=2000):
    """Exact answers where engines disagree, plus a random sample."""
    import igl

    stack = np.array(list(answers.values()))
    disputed = np.flatnonzero((stack != stack[0]).any(axis=0))
    others = rng.choice(
        queries.shape[0], size=min(sample, queries.shape[0]), replace=False
    )
    rows = np.union1d(disputed, others)
    w = igl.winding_number(points, triangles, queries[rows])
    return rows, np.abs(w) > 0.5


def table(title, rows):
    print(f"\n{title}")
    print(
        f"{'engine':40s} {'median s':>10s} {'ratio':>8s} {'cpu s':>10s} "
        f"{'cpu ratio':>9s} {'wrong':>8s}"
    )
    for name, (t, ratio, c, cratio, wrong) in rows.items():
        ts = f"{t:10.4f}" if t is not None else f"{'-':>10s}"
        rs = f"{ratio:8.2f}" if ratio is not None else f"{'-':>8s}"
        cs = f"{c:10.4f}" if c is not None else f"{'-':>10s}"
        crs = f"{cratio:9.2f}" if cratio is not None else f"{'-':>9s}"
        print(f"{name:40s} {ts} {rs} {cs} {crs} {wrong:>8}")


def run(n, points, triangles, rng, repeat, slow_repeat, frame):
    lo, hi = points.min(axis=0), points.max(axis=0)
    mid, half = (lo + hi) / 2, (hi - lo) / 2 * 1.3
    queries = rng.uniform(mid - half, mid + half, size=(n, 3))
    if frame == "mine grid":
        points, queries = points + OFFSET, queries + OFFSET
    engines = {**ours(points, triangles, queries), **peers(points, triangles, queries)}
    repeats = {
        name: slow_repeat if ("vtk" in name or "pyvista" in name) else repeat
        for name in engines
    }
    times, cpu, answers = interleaved(engines, repeats)
    if frame == "mine grid":
        demo = "uncentred embree (ours, demo)"
        times[demo], answers[demo] = median_time(
            lambda: uncentred_embree(points, triangles, queries), 1
        )
        cpu[demo] = None
    rows, truth = reference(points, triangles, queries, answers, rng)
    base = times["inside_solid (auto)"]
    base_cpu = cpu["inside_solid (auto)"]
    out = {}
    for name in answers:
        wrong = int((answers[name][rows] != truth).sum())
        c = cpu[name]
        out[name] = (times[name], times[name] / base, c,
                     None if c is None else c / base_cpu, wrong)  # fmt: skip
    table(
        f"{n:.0e} points, {len(triangles)} triangles, {frame} "
        f"(ratio = time / inside_solid default; wrong of {rows.size} checked "
        "exactly: every disputed point + 2000 random)",
        out,
    )
    return out


def main(argv=None):
    parser = argparse.ArgumentParser()
    parser.add_argument("--quick", action="store_true", help="2e3 and 1e5 points")
    args = parser.parse_args(argv)
    rng = np.random.default_rng(20261213)
    points, triangles = bumpy_body()
    sizes = [2_000, 100_000] if args.quick else [2_000, 100_000, 1_000_000]
    for n in sizes:
        for frame in ("local", "mine grid"):
            repeat = 15 if n <= 2_000 else 5 if n <= 100_000 else 3
            slow = 15 if n <= 2_000 else 3 if n <= 100_000 else 1
            run(n, points, triangles, rng, repeat, slow, frame)
    return 0


if __name__ == "__main__":
    sys.exit(main())
