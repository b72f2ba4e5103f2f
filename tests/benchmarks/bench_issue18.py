"""Benchmark: every row of issue 18 ("ahead of every peer at every size"), one run.

Run: ``.venv/bin/python tests/benchmarks/bench_issue18.py [--rows weld normals ...]``.

Each row is the benchmark script that owns it, run here one after another,
each timing ours and its peers round-robin in its own process on the same
inputs (the peers paying their own conversions inside their timers) and
printing the ratio ours / peer; below 1 is faster.  The rows, with the peer
issue 18 names:

========== ============================================== =====================
row        input                                          peer
========== ============================================== =====================
weld       1e4 soup, 1e5 indexed at mine grid, 1e5        libigl
           jittered by 1e-9, 1e6 soup (terrain and blob)  remove_duplicate_vertices,
                                                          pyvista clean
normals    vertex_normals, 1e5 triangles at mine grid     libigl per_vertex_normals
inside     inside_solid, 8.2e4-triangle body, 2e3 and     pyvista
           1e5 queries                                    select_enclosed_points
hull       concave_hull 3-D, 1e3 and 1e4 points           pyvista delaunay_3d (at
                                                          tol=1e-9 with its boundary
                                                          and contains: the same
                                                          question)
components components, 1e5 triangles                      libigl vertex_components
hermite    HermiteRBF evaluate, 333 points with normals,  a plain NumPy Hermite
           1e5 queries                                    evaluation
========== ============================================== =====================

The machine's load (``os.getloadavg``) is printed before each row: on a
shared 2-core machine, read ratios, not seconds.
"""

from __future__ import annotations

import argparse
import os
import subprocess
import sys
import time

HERE = os.path.dirname(os.path.abspath(__file__))

#: row -> (script, arguments), in issue 18's order.
ROWS = {
    "weld": ("bench_weld.py", ["--repeats", "7"]),
    "normals": (
        "bench_surface.py",
        ["--sizes", "1e5", "--repeats", "9", "--only", "vertex_normals"],
    ),
    "inside": ("bench_inside.py", ["--quick"]),
    "hull": ("bench_hull.py", ["--peers-only"]),
    "components": (
        "bench_surface.py",
        ["--sizes", "1e5", "--only", "components", "components_as_indexed"],
    ),
    "hermite": ("bench_rbf.py", ["eval_small"]),
}


def main(argv=None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rows", nargs="+", default=list(ROWS), choices=list(ROWS))
    args = parser.parse_args(argv)
    failed = []
    for row in args.rows:
        script, extra = ROWS[row]
        load = ", ".join(f"{x:.1f}" for x in os.getloadavg())
        print(f"\n=== {row}: {script} {' '.join(extra)}  (load {load})", flush=True)
        start = time.perf_counter()
        done = subprocess.run([sys.executable, os.path.join(HERE, script), *extra])
        print(f"=== {row}: {time.perf_counter() - start:.0f} s", flush=True)
        if done.returncode:
            failed.append(row)
    if failed:
        print(f"rows that failed: {', '.join(failed)}")
    return 1 if failed else 0


if __name__ == "__main__":
    sys.exit(main())
