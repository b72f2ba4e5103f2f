"""Point-wise queries on a dask.distributed LocalCluster against one NumPy call.

    .venv/bin/python tests/benchmarks/bench_dask.py [--inside-n 1e8]
        [--grid 512] [--chunk 2e6] [--repeat 3]

Two worker processes, one thread each, on loopback.  Sections:

* inside_solid of ``--inside-n`` points (default 1e8, drawn lazily with
  ``dask.array.random``, chunks of ``--chunk`` points) in an icosphere of
  81 920 triangles (trimesh icosphere, 6 subdivisions), counted on the
  cluster (``.sum()``), so only a number comes back.
* HermiteRBF value on a ``--grid``**3 grid (default 512**3 = 1.3e8 nodes),
  the node coordinates made lazily from a dask arange, a small model (42
  points and normals of an ellipsoid, cubic Hermite), summed on the cluster.

For each: points/s on the cluster (generation included) against the
single-process NumPy call on a 1e7 slice (median of ``--repeat``; the NumPy
call is handed ready arrays; embree itself casts on a thread per core), the
cluster on that same 1e7 slice, the overhead at 1e6 points (cluster minus
NumPy, same arrays, scattered to the cluster first), and each worker's peak
resident memory (``ru_maxrss`` read in the worker after the section; it
includes the interpreter and, for the RBF section, TensorFlow).
"""

from __future__ import annotations

import argparse
import resource
import statistics
import threading
import time

import numpy as np


def peak_rss_mb():
    return resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024.0


class MemoryWatch:
    """Largest worker memory the scheduler reports while a block runs.

    Polls ``scheduler_info()`` (the workers' heartbeat metrics) on a thread.
    """

    def __init__(self, client, every=0.2):
        self.client, self.every = client, every
        self.peak = {}
        self._stop = threading.Event()

    def _poll(self):
        while not self._stop.is_set():
            info = self.client.scheduler_info()["workers"]
            for addr, w in info.items():
                mem = w["metrics"]["memory"] / 2**20
                self.peak[addr] = max(self.peak.get(addr, 0.0), mem)
            self._stop.wait(self.every)

    def __enter__(self):
        self._thread = threading.Thread(target=self._poll, daemon=True)
        self._thread.start()
        return self

    def __exit__(self, *exc):
        self._stop.set()
        self._thread.join()

    def text(self):
        return ", ".join(f"{v:.0f}" for v in self.peak.values())


def median_time(fn, repeat):
    times = []
    for _ in range(repeat):
        t = time.perf_counter()
        fn()
        times.append(time.perf_counter() - t)
    return statistics.median(times)


def grid_nodes(da, n, chunk, lo=-1.3, hi=1.3):
    """(n**3, 3) lazy node coordinates of an n-per-axis grid, axis 0 slowest."""
    axis = np.linspace(lo, hi, n)

    def nodes(i):
        out = np.empty((len(i), 3))
        out[:, 0] = axis[i // (n * n)]
        out[:, 1] = axis[(i // n) % n]
        out[:, 2] = axis[i % n]
        return out

    idx = da.arange(n**3, chunks=chunk, dtype=np.int64)
    return idx.map_blocks(nodes, new_axis=1, chunks=(idx.chunks[0], (3,)), dtype=float)


def row(name, value, unit=""):
    print(f"  {name:<46} {value:>14} {unit}")


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("--inside-n", type=float, default=1e8)
    ap.add_argument("--grid", type=int, default=512)
    ap.add_argument("--chunk", type=float, default=2e6)
    ap.add_argument("--slice", type=float, default=1e7)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--skip-rbf", action="store_true")
    args = ap.parse_args()
    chunk = int(args.chunk)

    import dask.array as da
    import distributed
    import trimesh

    from geoml_math.geometry import inside_solid

    cluster = distributed.LocalCluster(
        n_workers=2,
        processes=True,
        threads_per_worker=1,
        host="127.0.0.1",
        dashboard_address=None,
    )
    client = distributed.Client(cluster)
    try:
        sphere = trimesh.creation.icosphere(subdivisions=6)
        mesh = (np.asarray(sphere.vertices), np.asarray(sphere.faces, dtype=np.int64))
        print(f"inside_solid, {len(mesh[1])} triangles, 2 workers x 1 thread")
        n_slice = int(args.slice)
        # made on the cluster and kept there; the same numbers fetched here
        dq = da.random.default_rng(0).uniform(
            -1.2, 1.2, size=(n_slice, 3), chunks=(chunk, 3)
        )
        dq = client.persist(dq)
        distributed.wait(dq)
        q = dq.compute()
        t_np = median_time(lambda: inside_solid(mesh, q), args.repeat)
        row(f"NumPy, {n_slice:.0e} points", f"{n_slice / t_np:.3e}", "points/s")
        expected = int(inside_solid(mesh, q).sum())
        got = int(inside_solid(mesh, dq).sum().compute())
        assert got == expected, (got, expected)
        t_dk = median_time(lambda: inside_solid(mesh, dq).sum().compute(), args.repeat)
        row(f"cluster, same {n_slice:.0e} points", f"{n_slice / t_dk:.3e}", "points/s")
        row("  ratio cluster / NumPy", f"{t_np / t_dk:.2f}", "x")

        small = q[:1_000_000]
        t_np1 = median_time(lambda: inside_solid(mesh, small), args.repeat)
        ds = client.persist(dq[:1_000_000].rechunk((chunk, 3)))
        distributed.wait(ds)
        t_dk1 = median_time(
            lambda: inside_solid(mesh, ds).compute(), max(args.repeat, 3)
        )
        row("NumPy, 1e6 points", f"{t_np1:.3f}", "s")
        row("cluster, 1e6 points (one block, result back)", f"{t_dk1:.3f}", "s")
        row("  overhead", f"{t_dk1 - t_np1:+.3f}", "s")

        dq = ds = None  # release the slices held on the workers
        n_big = int(args.inside_n)
        big = da.random.default_rng(1).uniform(
            -1.2, 1.2, size=(n_big, 3), chunks=(chunk, 3)
        )
        t = time.perf_counter()
        with MemoryWatch(client) as watch:
            count = int(inside_solid(mesh, big).sum().compute())
        t_big = time.perf_counter() - t
        row(
            f"cluster, {n_big:.0e} lazy points (1 run)",
            f"{n_big / t_big:.3e}",
            "points/s",
        )
        row("  wall", f"{t_big:.1f}", "s")
        row("  inside fraction (sphere / cube = 0.303)", f"{count / n_big:.4f}", "")
        row("  peak worker memory during the run", watch.text(), "MB")
        peaks = client.run(peak_rss_mb)
        row(
            "  peak RSS per worker, whole session",
            ", ".join(f"{v:.0f}" for v in peaks.values()),
            "MB",
        )
        row("  chunk of points", f"{chunk * 24 / 2**20:.0f}", "MB (float64 coords)")

        if args.skip_rbf:
            return
        from geoml_math.rbf import HermiteRBF

        ico = trimesh.creation.icosphere(subdivisions=1)
        pts = np.asarray(ico.vertices) * [1.0, 0.8, 0.6]
        model = HermiteRBF(pts, normals=np.asarray(ico.vertices))
        print(f"HermiteRBF value, {model!r}")
        n = args.grid
        nodes = grid_nodes(da, n, chunk)
        ds = client.persist(nodes[:n_slice])
        distributed.wait(ds)
        slice_nodes = ds.compute()
        t_np = median_time(lambda: model(slice_nodes), args.repeat)
        row(f"NumPy (TF), {n_slice:.0e} nodes", f"{n_slice / t_np:.3e}", "points/s")
        # warm the workers (TensorFlow import, tracing) before timing
        warm = model(nodes[: 2 * chunk]).sum().compute()
        assert np.isfinite(warm)
        t_dk = median_time(lambda: model(ds).sum().compute(), args.repeat)
        row(f"cluster, same {n_slice:.0e} nodes", f"{n_slice / t_dk:.3e}", "points/s")
        row("  ratio cluster / NumPy", f"{t_np / t_dk:.2f}", "x")
        small = slice_nodes[:1_000_000]
        t_np1 = median_time(lambda: model(small), args.repeat)
        d1 = client.persist(ds[:1_000_000].rechunk((chunk, 3)))
        distributed.wait(d1)
        t_dk1 = median_time(lambda: model(d1).compute(), args.repeat)
        row("NumPy (TF), 1e6 nodes", f"{t_np1:.3f}", "s")
        row("cluster, 1e6 nodes (one block, result back)", f"{t_dk1:.3f}", "s")
        row("  overhead", f"{t_dk1 - t_np1:+.3f}", "s")
        ds = d1 = None
        t = time.perf_counter()
        with MemoryWatch(client) as watch:
            total = float(model(nodes).sum().compute())
        t_big = time.perf_counter() - t
        row(
            f"cluster, {n}^3 = {n**3:.2e} lazy nodes (1 run)",
            f"{n**3 / t_big:.3e}",
            "points/s",
        )
        row("  wall", f"{t_big:.1f}", "s")
        row("  sum of the field (finite)", f"{np.isfinite(total)}", "")
        row("  peak worker memory during the run", watch.text(), "MB")
        peaks = client.run(peak_rss_mb)
        row(
            "  peak RSS per worker, whole session (with TF)",
            ", ".join(f"{v:.0f}" for v in peaks.values()),
            "MB",
        )
    finally:
        client.close()
        cluster.close()


if __name__ == "__main__":
    main()
