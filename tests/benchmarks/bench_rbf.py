"""Benchmark geoml_math.rbf beside SciPy's RBFInterpolator and LAPACK.

Run: .venv/bin/python tests/benchmarks/bench_rbf.py [--quick] [fit] [eval]
[eval_small] [max_error] [contour] [solve [--busy] [--large] [--once]] (all sections by
default; --large: only 10,004 unknowns, --once: one run each, not three)

Prints medians (seconds) of several runs and ratios, all in this process on
the same inputs:

1. dense Hermite fit (n + n d unknowns) vs one LAPACK symmetric solve
   (scipy.linalg.solve, assume_a="sym") of that size and vs
   RBFInterpolator(kernel="cubic") on as many scattered values, with BLAS
   limited to one thread (threadpoolctl) and with the default;
2. evaluation of 1e6 points in chunks vs computing the kernel-matrix rows
   for those points (NumPy, the same chunks), and RBFInterpolator's call;
   2b (eval_small). issue 18's row: evaluate at 1e5 queries with 333 points
   with normals beside a plain NumPy Hermite evaluation (and the traced
   TensorFlow field the class used before), round-robin medians;
3. max_error fits on a smooth surface (2e4 points in 3-D with normals, 1e5
   height values in 2-D), each in a fresh subprocess to read its peak memory;
4. contour on a 128^3 grid: field evaluation vs marching cubes vs the rest;
5. the dense factorisations (dsysv, dgesv, _dense's policy) at 6,672 and
   10,004 unknowns with default BLAS threads and one, as ratios to SciPy's
   RBFInterpolator fit of 5,000 values in the same run; --busy keeps a
   process burning the other core meanwhile.
"""

from __future__ import annotations

import json
import os
import subprocess
import sys
import time

import numpy as np

QUICK = "--quick" in sys.argv
MINE = np.array([5.5e5, 6.0e6, 1.2e3])


CPU = {}


def median_time(fn, repeat=3):
    """Median wall time; the median process CPU time goes to CPU[last]."""
    times, cpus = [], []
    for _ in range(repeat):
        t, c = time.perf_counter(), time.process_time()
        fn()
        times.append(time.perf_counter() - t)
        cpus.append(time.process_time() - c)
    CPU["last"] = float(np.median(cpus))
    return float(np.median(times))


def timed(fn, repeat=3):
    """(wall, cpu) medians."""
    wall = median_time(fn, repeat)
    return wall, CPU["last"]


def fibonacci_sphere(n):
    i = np.arange(n) + 0.5
    polar = np.arccos(1.0 - 2.0 * i / n)
    azim = np.pi * (1.0 + 5.0**0.5) * i
    return np.column_stack(
        [np.cos(azim) * np.sin(polar), np.sin(azim) * np.sin(polar), np.cos(polar)]
    )


def smooth_sheet(n, seed=7):
    rng = np.random.default_rng(seed)
    xy = rng.uniform(0.0, 1000.0, size=(n, 2))
    z = 30.0 * np.sin(xy[:, 0] / 300.0) * np.cos(xy[:, 1] / 400.0)
    dzdx = 0.1 * np.cos(xy[:, 0] / 300.0) * np.cos(xy[:, 1] / 400.0)
    dzdy = -0.075 * np.sin(xy[:, 0] / 300.0) * np.sin(xy[:, 1] / 400.0)
    normals = np.column_stack([-dzdx, -dzdy, np.ones(n)])
    normals /= np.linalg.norm(normals, axis=1, keepdims=True)
    return np.column_stack([xy, z]) + MINE, normals


def row(name, t, ref=None, extra=""):
    """t and ref are (wall, cpu) pairs or wall seconds."""
    if isinstance(t, tuple):
        (w, c), (rw, rc) = t, ref
        print(
            f"  {name:<58s} {w:8.3f} s {w / rw:6.2f}x | cpu {c:8.3f} s {c / rc:6.2f}x"
        )
        return
    ratio = f"{t / ref:6.2f}x" if ref else "      "
    print(f"  {name:<58s} {t:8.3f} s {ratio}  {extra}")


# --------------------------------------------------------------------------
def bench_fit():
    import scipy.linalg as sla
    from scipy.interpolate import RBFInterpolator
    from threadpoolctl import threadpool_limits

    from geoml_math.rbf import HermiteRBF
    from geoml_math.rbf._dense import assemble

    n = 400 if QUICK else 1000
    u = fibonacci_sphere(n)
    pts = MINE + 50.0 * u
    HermiteRBF(pts[:50], normals=u[:50])  # trace the evaluators once
    size = n * 4 + 4
    w = (pts - pts.mean(0)) / np.ptp(pts, axis=0).max()
    a = assemble(w, w, "cubic")
    b = np.random.default_rng(0).normal(size=size)
    cloud = MINE + np.random.default_rng(1).normal(scale=50.0, size=(size - 4, 3))
    vals = np.sin(cloud[:, 0] / 20.0)
    print(f"\n1. Dense Hermite fit, n = {n} points with normals, {size} unknowns")
    for label, limit in (("BLAS 1 thread", 1), ("BLAS default threads", None)):
        with threadpool_limits(limits=limit, user_api="blas"):
            t_sysv = timed(lambda: sla.solve(a, b, assume_a="sym"))
            t_fit = timed(lambda: HermiteRBF(pts, normals=u))
            t_scipy = timed(
                lambda: RBFInterpolator(cloud, vals, kernel="cubic", degree=1)
            )
        print(f" [{label}]")
        row("LAPACK ?sysv of that size (scipy.linalg.solve sym)", t_sysv, t_sysv)
        row("HermiteRBF fit (assemble + solve + residuals)", t_fit, t_sysv)
        row(f"RBFInterpolator cubic, {size - 4} values (same size)", t_scipy, t_sysv)


# --------------------------------------------------------------------------
def kernel_rows(q, centres, budget):
    """The system-matrix rows [phi(u, x), -3 r (u - x), P(u)] of q, in chunks."""
    from scipy.spatial.distance import cdist

    n, d = centres.shape
    rows = max(1, budget // (8 * 10 * 2 * n))
    total = 0.0
    for s in range(0, len(q), rows):
        u = q[s : s + rows]
        r = cdist(u, centres)
        phi = r * r * r
        delta = u[:, None, :] - centres[None, :, :]
        grad_rows = -3.0 * r[:, :, None] * delta
        total += phi[0, 0] + grad_rows[0, 0, 0]
    return total


def bench_eval():
    from scipy.interpolate import RBFInterpolator

    from geoml_math.rbf import HermiteRBF
    from geoml_math.rbf._hermite import DEFAULT_MEMORY_BUDGET

    n = 300
    m = 200_000 if QUICK else 1_000_000
    u = fibonacci_sphere(n)
    rbf = HermiteRBF(MINE + 50.0 * u, normals=u)
    q = MINE + np.random.default_rng(2).uniform(-60, 60, size=(m, 3))
    w = rbf.to_working(MINE + 50.0 * u).numpy()
    qw = rbf.to_working(q[:1000]).numpy()  # warm up
    rbf(q[:1000])
    rbf.evaluate(q[:1000])
    budget = DEFAULT_MEMORY_BUDGET
    print(
        f"\n2. Evaluation of {m:.0e} points, Hermite fit on n = {n} "
        f"(memory budget {budget / 2**20:.0f} MiB per chunk)"
    )
    qw = rbf.to_working(q).numpy()
    t_rows = timed(lambda: kernel_rows(qw, w, budget), 3)
    t_call = timed(lambda: rbf(q), 3)
    t_eval = timed(lambda: rbf.evaluate(q), 3)
    vals = np.sin(u[:, 0])
    scipy_rbf = RBFInterpolator(MINE + 50.0 * u, vals, kernel="cubic", degree=1)
    t_scipy = timed(lambda: scipy_rbf(q[: m // 10]), 3)
    t_scipy = (10 * t_scipy[0], 10 * t_scipy[1])
    row(f"kernel-matrix rows, {n * 4} columns (NumPy, chunked)", t_rows, t_rows)
    row("HermiteRBF __call__ (value)", t_call, t_rows)
    row("HermiteRBF evaluate (value + gradient)", t_eval, t_rows)
    row(f"RBFInterpolator cubic, {n} centres, values (1e5 pts x 10)", t_scipy, t_rows)
    a = rbf.evaluate(q[:20000], memory_budget=2**20)[0]
    b = rbf.evaluate(q[:20000], memory_budget=2**31)[0]
    print(f"  chunked vs unchunked max |difference|: {np.abs(a - b).max():.2e}")


# --------------------------------------------------------------------------
def plain_hermite(q, centres, alpha, beta, drift, rows=4096):
    """A plain NumPy Hermite evaluation (same centres for values and
    gradients), written for speed: distances by cdist once, ``3 (u - x) . b``
    by one matrix product, the cubic kernel's sums as row dots and products
    with the centres (the patch kernel geoml_math used before CubicField);
    value (q,) and gradient (q, d), in chunks of rows."""
    from scipy.spatial.distance import cdist

    value = np.empty(len(q))
    grad = np.empty_like(q)
    b3 = 3.0 * beta
    lift = np.column_stack([b3, -np.einsum("ij,ij->i", centres, b3)])
    for s in range(0, len(q), rows):
        u = q[s : s + rows]
        r = cdist(u, centres)
        t3 = np.column_stack([u, np.ones(len(u))]) @ lift.T
        tmp = r * r
        tmp *= alpha
        tmp -= t3
        value[s : s + rows] = np.einsum("ij,ij->i", r, tmp) + drift[0] + u @ drift[1:]
        k = np.multiply(r, 3.0 * alpha, out=tmp)
        np.divide(t3, np.maximum(r, 1e-7), out=t3)
        k -= t3
        g = k.sum(axis=1)[:, None] * u - k @ centres - r @ b3 + drift[1:]
        grad[s : s + rows] = g
    return value, grad


def bench_eval_small():
    """Issue 18's row: HermiteRBF evaluate, 333 points with normals, 1e5
    queries, beside a plain NumPy Hermite evaluation of the same weights
    (in the working frame, no frame changes: the peer pays nothing else),
    and the traced TensorFlow field the class evaluated with before."""
    from _timing import interleaved
    from scipy.interpolate import RBFInterpolator

    from geoml_math.rbf import HermiteRBF

    n, m = 333, 10**4 if QUICK else 10**5
    u = fibonacci_sphere(n)
    rbf = HermiteRBF(MINE + 50.0 * u, normals=u)
    q = MINE + np.random.default_rng(2).uniform(-60, 60, size=(m, 3))
    qw = rbf.to_working(q).numpy()
    c, a, b, p = rbf._centres, rbf._alpha, rbf._beta, rbf._drift
    scipy_rbf = RBFInterpolator(MINE + 50.0 * u, np.sin(u[:, 0]), kernel="cubic")
    keep = rbf._np

    def traced(fn):  # the TensorFlow path, as before
        def run():
            rbf._np = None
            try:
                return fn()
            finally:
                rbf._np = keep

        return run

    fns = {
        "plain NumPy Hermite, value + gradient (peer)": lambda: plain_hermite(
            qw, c, a, b, p
        ),
        "HermiteRBF evaluate (value + gradient)": lambda: rbf.evaluate(q),
        "HermiteRBF __call__ (value)": lambda: rbf(q),
        "HermiteRBF evaluate, TensorFlow field (before)": traced(
            lambda: rbf.evaluate(q)
        ),
        f"RBFInterpolator cubic, {n} centres, values": lambda: scipy_rbf(q),
    }
    for fn in fns.values():
        fn()  # warm up (traces, thread pools)
    wall, cpu, out = interleaved(list(fns.values()), 3 if QUICK else 7)
    print(f"\n2b. Evaluate {m:.0e} queries, Hermite fit on {n} points with normals")
    for name, w, cp in zip(fns, wall, cpu):
        row(name, (w, cp), (wall[0], cpu[0]))
    ours, peer = out[1], out[0]
    unit = rbf._vscale  # the fit's data scale, a power of two
    gw = ours[1] * rbf.scale  # the peer's gradient is the working frame's
    print(
        f"  ours - peer: value {np.abs(ours[0] - unit * peer[0]).max():.1e}, "
        f"gradient {np.abs(gw - unit * peer[1]).max():.1e} (field scale ~1)"
    )


# --------------------------------------------------------------------------
_CHILD = r"""
import json, resource, sys, time
import numpy as np
sys.path.insert(0, {here!r})
from bench_rbf import smooth_sheet
from geoml_math.rbf import HermiteRBF
kind, n, budget = {kind!r}, {n}, {budget}
if kind == "sheet3d":
    pts, normals = smooth_sheet(n)
    t = time.perf_counter()
    rbf = HermiteRBF(pts, normals=normals, max_error=budget, seed=0)
    check = np.abs(rbf(pts)).max()
else:
    rng = np.random.default_rng(0)
    xy = rng.uniform(0.0, 1000.0, size=(n, 2))
    z = 30.0 * np.sin(xy[:, 0] / 300.0) * np.cos(xy[:, 1] / 400.0) + 0.01 * xy[:, 0]
    t = time.perf_counter()
    rbf = HermiteRBF(xy, z, normals=False, max_error=budget, seed=0)
    check = np.abs(rbf(xy) - z).max()
elapsed = time.perf_counter() - t
peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
print(json.dumps(dict(t=elapsed, kept=rbf.n_centres, res=float(check), peak=peak)))
"""


def bench_max_error():
    here = os.path.dirname(os.path.abspath(__file__))
    cases = [
        ("sheet3d", 5_000 if QUICK else 20_000, 0.05, "3-D sheet with normals, cubic"),
        ("heights2d", 20_000 if QUICK else 100_000, 0.01, "2-D height values, cubic"),
    ]
    print("\n3. max_error fits on a smooth surface (fresh process each, BLAS 1 thread)")
    for kind, n, budget, label in cases:
        code = _CHILD.format(here=here, kind=kind, n=n, budget=budget)
        env = dict(os.environ, OPENBLAS_NUM_THREADS="1", OMP_NUM_THREADS="1")
        out = subprocess.run(
            [sys.executable, "-c", code],
            capture_output=True,
            text=True,
            check=False,
            env=env,
        )
        line = [s for s in out.stdout.splitlines() if s.startswith("{")]
        if not line:
            print(f"  {label}: failed\n{out.stderr[-2000:]}")
            continue
        r = json.loads(line[-1])
        print(
            f"  {label}, n = {n}, max_error = {budget}: {r['t']:.1f} s, "
            f"kept {r['kept']} ({100 * r['kept'] / n:.1f} %), max residual "
            f"{r['res']:.3g}, peak RSS {r['peak']:.0f} MiB"
        )


# --------------------------------------------------------------------------
def bench_contour():
    from skimage.measure import marching_cubes

    from geoml_math.rbf import HermiteRBF

    nodes = 64 if QUICK else 128
    u = fibonacci_sphere(300)
    rbf = HermiteRBF(MINE + 50.0 * u, normals=u)
    axes = [c + np.linspace(-60, 60, nodes) for c in MINE]
    mesh = np.meshgrid(*axes, indexing="ij")
    grid_nodes = np.stack([m.reshape(-1) for m in mesh], axis=1)
    print(f"\n4. contour on a {nodes}^3 grid, Hermite fit on 300 points")
    t0 = time.perf_counter()
    vol = rbf(grid_nodes).reshape(mesh[0].shape)
    t_eval = time.perf_counter() - t0
    step = 120.0 / (nodes - 1)
    t0 = time.perf_counter()
    marching_cubes(vol, 0.0, spacing=(step,) * 3, allow_degenerate=True)
    t_mc = time.perf_counter() - t0
    t0 = time.perf_counter()
    surface = rbf.contour(axes)
    t_all = time.perf_counter() - t0
    row("field at the nodes", t_eval, t_all)
    row("marching cubes (scikit-image)", t_mc, t_all)
    row(
        "orientation, repairs, closed check, vertex normals",
        t_all - t_eval - t_mc,
        t_all,
    )
    row(
        f"contour total ({len(surface.triangles)} triangles, closed={surface.closed})",
        t_all,
        t_all,
    )


# --------------------------------------------------------------------------
def _factorizations(a, b):
    """The dense solves compared: name -> a callable solving a copy of a."""
    from scipy.linalg import lapack

    from geoml_math.rbf._dense import solve_dense

    lwork = int(lapack.dsysv_lwork(a.shape[0])[0])
    return {
        "dsysv (LDL^T, Bunch-Kaufman)": lambda: lapack.dsysv(
            a.copy(order="F"), b, lwork=lwork, overwrite_a=True
        ),
        "dgesv (LU, partial pivoting)": lambda: lapack.dgesv(
            a.copy(order="F"), b, overwrite_a=True
        ),
        "_dense.solve_dense (the policy)": lambda: solve_dense(
            lambda: a.copy(order="F"), b
        ),
    }


def bench_solve():
    """Dense factorisations quiet or with the other core busy, beside SciPy.

    With --busy a process burning one core (``while True: pass``) runs for
    the section's length, as another job on a shared machine would.
    """
    from scipy.interpolate import RBFInterpolator
    from threadpoolctl import threadpool_limits

    from geoml_math.rbf._dense import assemble

    busy = "--busy" in sys.argv
    burner = (
        subprocess.Popen([sys.executable, "-c", "while True: pass"]) if busy else None
    )
    try:
        rng = np.random.default_rng(1)
        cloud = rng.normal(size=(5000, 3))
        vals = np.sin(3.0 * cloud[:, 0])
        sizes = [1667] if QUICK else [1667, 2500]
        if "--large" in sys.argv:
            sizes = [2500]
        repeat = 1 if "--once" in sys.argv else 3
        print(
            f"\n5. Dense solves, other core {'BUSY' if busy else 'quiet'}: "
            "ratio to RBFInterpolator(cubic, degree 1) fit of 5,000 values"
        )
        for n in sizes:
            u = fibonacci_sphere(n)
            a = assemble(u, u, "cubic")
            b = rng.normal(size=a.shape[0])
            print(f" [{n} points with normals, {a.shape[0]} unknowns]")
            for label, limit in (("default threads", None), ("BLAS 1 thread", 1)):
                with threadpool_limits(limits=limit, user_api="blas"):
                    ref = timed(
                        lambda: RBFInterpolator(cloud, vals, kernel="cubic"), repeat
                    )
                    row(f"RBFInterpolator 5,000 values, {label}", ref, ref)
                    for name, fn in _factorizations(a, b).items():
                        row(f"{name}, {label}", timed(fn, repeat), ref)
            del a
    finally:
        if burner is not None:
            burner.kill()
            burner.wait()


if __name__ == "__main__":
    import threadpoolctl

    info = threadpoolctl.threadpool_info()
    print("BLAS:", [(i["internal_api"], i["num_threads"]) for i in info])
    print("cores:", os.cpu_count(), "load:", os.getloadavg())
    print("medians of 3 runs: wall seconds and ratio | process CPU seconds and ratio")
    sections = {
        "fit": bench_fit,
        "eval": bench_eval,
        "eval_small": bench_eval_small,
        "max_error": bench_max_error,
        "contour": bench_contour,
        "solve": bench_solve,
    }
    chosen = [a for a in sys.argv[1:] if a in sections] or list(sections)
    for name in chosen:
        sections[name]()
