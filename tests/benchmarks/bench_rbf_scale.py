"""Benchmark the partition-of-unity Hermite fit at deposit scale (issue 17).

Run: .venv/bin/python tests/benchmarks/bench_rbf_scale.py [--quick] [--repeat R]
[--coarse M] [scale] [dense]   (both sections by default; --quick: 1e4 points
only; --coarse M: the partition with a coarse level of about M points,
HermiteRBF's PARTITION_COARSE by default, 0 for none)
One fit alone: bench_rbf_scale.py --child partition N [--coarse M] prints a
JSON line after the fit and after each evaluation (1e6 points: about 220 s
CPU and 1.5 GB plus 1.0 GB a worker for the fit).

1. scale: a torus of n points with normals (n = 1e4, 3e4, 1e5), each size in
   fresh subprocesses so that peak memory is the fit's own (ru_maxrss of the
   process and of its pool's children): the partition fit (n + 3n
   constraints, all cores), the evaluation of value and gradient at 1e6
   points in the box, and the values of the 128^3 grid over it; beside it,
   in the same run, SciPy's RBFInterpolator (cubic, values only: the n/3
   first points with one point each at +-1% of the extent along their
   normal, n centres) and ferreus_rbf (the same centres and values) if it is
   installed. SciPy evaluates 1e5 of the points (its neighbours search costs
   ~1e-4 s a point) and the figure is scaled to 1e6.
2. dense: the dense Hermite fit of 1,667 points with normals (6,672
   unknowns, the anchor of issue 17) with BLAS held to one thread
   (threadpoolctl) and with its default, beside SciPy's RBFInterpolator fit
   of 5,000 centres; and one patch-sized system (1,000 unknowns) both ways.

Wall seconds are medians of R runs (default 1 for scale, 3 for dense); CPU
seconds count the process and its children, the fair figure on a machine
other jobs load.
"""

from __future__ import annotations

import json
import os
import resource
import subprocess
import sys
import time

import numpy as np

from geoml_math.rbf._hermite import PARTITION_COARSE

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)
QUICK = "--quick" in sys.argv
BOX = 0.55  # the evaluation box, working frame (the torus spans [-0.5, 0.5])


def _arg(name, default):
    if name in sys.argv:
        return int(sys.argv[sys.argv.index(name) + 1])
    return default


def torus(n, seed=0, big=1.0, small=0.4):
    """n points on a torus with unit normals, in the working frame."""
    rng = np.random.default_rng(seed)
    u, v = rng.uniform(0, 2 * np.pi, (2, n))
    ring = big + small * np.cos(v)
    pts = np.column_stack([ring * np.cos(u), ring * np.sin(u), small * np.sin(v)])
    nrm = np.column_stack([np.cos(v) * np.cos(u), np.cos(v) * np.sin(u), np.sin(v)])
    scale = float(np.ptp(pts, axis=0).max())
    return (pts - pts.mean(axis=0)) / scale, nrm * scale


def carr_values(w, g):
    """n centres for a values-only fit: a third of the points and +-1% off."""
    k = len(w) // 3
    unit = g[:k] / np.linalg.norm(g[:k], axis=1, keepdims=True)
    c = np.vstack([w[:k], w[:k] + 0.01 * unit, w[:k] - 0.01 * unit])
    v = np.concatenate([np.zeros(k), np.full(k, 0.01), np.full(k, -0.01)])
    return c, v


def queries(q, seed=2):
    return np.random.default_rng(seed).uniform(-BOX, BOX, (q, 3))


def grid(n=128):
    ax = np.linspace(-BOX, BOX, n)
    return np.stack(np.meshgrid(ax, ax, ax, indexing="ij"), axis=-1).reshape(-1, 3)


def _clock():
    me = resource.getrusage(resource.RUSAGE_SELF)
    ch = resource.getrusage(resource.RUSAGE_CHILDREN)
    return time.perf_counter(), me.ru_utime + me.ru_stime + ch.ru_utime + ch.ru_stime


def _since(start):
    wall, cpu = _clock()
    return round(wall - start[0], 3), round(cpu - start[1], 3)


def _rss_gb():
    me = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
    ch = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
    return round(me / 2**20, 3), round(ch / 2**20, 3)  # ru_maxrss is in KiB


def child_partition(n):
    from geoml_math.rbf._partition import fit_partition

    w, g = torus(n)
    t = _clock()
    fit = fit_partition(w, np.zeros(n), w, g, coarse=_arg("--coarse", PARTITION_COARSE))
    out = {"fit": _since(t), "patches": fit.n_patches, "rss_fit": _rss_gb()}
    print(json.dumps(out), flush=True)  # kept if an evaluation is stopped
    x = queries(10**6)
    t = _clock()
    fit.evaluate_with_gradient(x)
    out["eval_1e6_value_gradient"] = _since(t)
    t = _clock()
    fit.evaluate(x)
    out["eval_1e6_value"] = _since(t)
    nodes = grid()
    t = _clock()
    fit.evaluate(nodes)
    out["grid_128_value"] = _since(t)
    out["rss_all"] = _rss_gb()
    return out


def child_scipy(n):
    from scipy.interpolate import RBFInterpolator

    c, v = carr_values(*torus(n))
    neighbors = None if n <= 10**4 else 50
    t = _clock()
    rbf = RBFInterpolator(c, v, kernel="cubic", neighbors=neighbors)
    out = {"fit": _since(t), "neighbors": neighbors, "rss_fit": _rss_gb()}
    q = 10**5 if neighbors else 10**6
    t = _clock()
    rbf(queries(q))
    wall, cpu = _since(t)
    out["eval_1e6_value"] = (wall * 10**6 / q, cpu * 10**6 / q)
    out["evaluated"] = q
    return out


def child_ferreus(n):
    import ferreus_rbf as fr
    from ferreus_rbf.interpolant_config import InterpolantSettings, RBFKernelType

    c, v = carr_values(*torus(n))
    t = _clock()
    settings = InterpolantSettings(RBFKernelType.Cubic)
    rbf = fr.RBFInterpolator(c, v.reshape(-1, 1), settings)
    out = {"fit": _since(t), "rss_fit": _rss_gb()}
    t = _clock()
    rbf.evaluate(queries(10**6))
    out["eval_1e6_value"] = _since(t)
    return out


def _in_child(what, n):
    cmd = [sys.executable, os.path.abspath(__file__), "--child", what, str(n)]
    cmd += ["--coarse", str(_arg("--coarse", PARTITION_COARSE))]
    res = subprocess.run(cmd, capture_output=True, text=True, timeout=3600)
    lines = [ln for ln in res.stdout.splitlines() if ln.startswith("{")]
    if res.returncode or not lines:
        return {"error": (res.stderr.strip().splitlines() or ["?"])[-1]}
    return json.loads(lines[-1])


def section_scale(repeat):
    sizes = [10**4] if QUICK else [10**4, 3 * 10**4, 10**5]
    try:
        import ferreus_rbf  # noqa: F401

        peers = ["partition", "scipy", "ferreus"]
    except ImportError:
        print("ferreus_rbf is not installed: pip install ferreus_rbf to compare")
        peers = ["partition", "scipy"]
    for n in sizes:
        runs = {p: [_in_child(p, n) for _ in range(repeat)] for p in peers}
        for p, rs in runs.items():
            good = [r for r in rs if "error" not in r]
            if not good:
                print(f"n={n:>7} {p:>9}: {rs[0]['error']}")
                continue
            med = {
                k: tuple(
                    float(v) for v in np.median([r[k] for r in good], axis=0).round(2)
                )
                if isinstance(good[0][k], list)
                else good[0][k]
                for k in good[0]
            }
            print(f"n={n:>7} {p:>9}: " + ", ".join(f"{k} {v}" for k, v in med.items()))
    print("(wall s, cpu s) pairs; rss (process GB, largest child GB)")


def section_dense(repeat):
    from _timing import interleaved
    from scipy.interpolate import RBFInterpolator
    from threadpoolctl import threadpool_limits

    from geoml_math.rbf._dense import assemble, solve_dense

    def dense(n):
        w, g = torus(n, seed=1)
        b = np.concatenate([np.zeros(n), g.reshape(-1), np.zeros(4)])
        return lambda: solve_dense(lambda: assemble(w, w, "cubic"), b)

    def one_thread(fn):
        def run():
            with threadpool_limits(1):
                return fn()

        return run

    c5, v5 = carr_values(*torus(15000, seed=3))
    c5, v5 = c5[::3], v5[::3]  # 5,000 centres
    fns = [
        one_thread(dense(1667)),
        dense(1667),
        lambda: RBFInterpolator(c5, v5, kernel="cubic"),
        one_thread(dense(249)),
        dense(249),
    ]
    names = [
        "dense 6,672 unknowns, BLAS 1 thread",
        "dense 6,672 unknowns, BLAS default",
        "SciPy RBFInterpolator fit, 5,000 centres",
        "one patch, 1,000 unknowns, BLAS 1 thread",
        "one patch, 1,000 unknowns, BLAS default",
    ]
    wall, cpu, _ = interleaved(fns, repeat)
    for name, wl, cp in zip(names, wall, cpu):
        print(f"{name:<44} {wl:8.3f} s wall {cp:8.3f} s cpu  x{wl / wall[2]:.2f} SciPy")


def main():
    if "--child" in sys.argv:
        what, n = sys.argv[sys.argv.index("--child") + 1 :][:2]
        fn = {"partition": child_partition, "scipy": child_scipy}.get(what)
        fn = fn or child_ferreus
        print(json.dumps(fn(int(n))))
        return
    picked = [s for s in ("scale", "dense") if s in sys.argv] or ["scale", "dense"]
    print(f"{os.cpu_count()} cores, load average {os.getloadavg()[0]:.1f}")
    if "dense" in picked:
        section_dense(_arg("--repeat", 3))
    if "scale" in picked:
        section_scale(_arg("--repeat", 1))


if __name__ == "__main__":
    main()
