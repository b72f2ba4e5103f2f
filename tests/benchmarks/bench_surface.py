"""Benchmark: weld, edge_defects, components, vertex_normals against peers.

Run: ``.venv/bin/python tests/benchmarks/bench_surface.py [--sizes 1e4 1e5 1e6]
[--repeats 3] [--memory]``.

Meshes: a terrain sheet at mine-grid coordinates (x, y ~ 6e6 m, jittered off
the grid so coordinates are irregular), ``m`` triangles, given two ways:

* ``indexed``: shared vertices, as a welded mesh or an OBJ file has them;
* ``soup``: every corner its own vertex, as an STL file or pyvista.Cylinder.

``components`` welds first, so its libigl peer is ``remove_duplicate_vertices``
(at 1e-6, the same rounding) then ``vertex_components``; ``vertex_components``
alone answers ``components(precision=None)``, the indices as given (row
``components_as_indexed``: the same answer on the indexed mesh, not on the
soup, where every triangle is its own piece for both).

Every timing is the median of ``--repeats`` runs in this one process, ours
and the peers taking turns (round robin), wall-clock and CPU
(``process_time``) seconds, peers on the same arrays, each paying its own
conversions (building a Trimesh or a
PolyData, merging its vertices) inside its timer. Ratios are ours / peer:
below 1 is faster. The plain NumPy baselines are what a user would write
without the library: the edge keys of the same, already welded triangles,
``np.unique(..., return_counts=True)`` and counting (sort-and-count), and one
``np.sort`` of those ``3 m`` keys. Single process; BLAS plays no part.

``--memory`` measures the peak memory of ``edge_defects`` on 1e7 triangles
in a subprocess with tracemalloc (NumPy reports its buffers to it) and the
process's peak RSS growth.
"""

from __future__ import annotations

import argparse
import subprocess
import sys

import numpy as np
from _timing import interleaved

from geoml_math.geometry import components, edge_defects, vertex_normals, weld

MINE = np.array([6.0e6, 6.0e6, 1.0e3])


def terrain(n_triangles, seed=0):
    """An irregular terrain sheet with about ``n_triangles`` triangles."""
    side = max(2, int(round(np.sqrt(n_triangles / 2.0))) + 1)
    rng = np.random.default_rng(seed)
    x, y = np.meshgrid(np.arange(side, dtype=float), np.arange(side, dtype=float))
    x = x.ravel() + rng.uniform(-0.3, 0.3, x.size)
    y = y.ravel() + rng.uniform(-0.3, 0.3, y.size)
    z = 20 * np.sin(x / 37.0) * np.cos(y / 23.0) + rng.normal(0, 0.05, x.size)
    points = np.column_stack([x, y, z]) + MINE
    idx = np.arange(side * side).reshape(side, side)
    a, b = idx[:-1, :-1].ravel(), idx[:-1, 1:].ravel()
    c, d = idx[1:, 1:].ravel(), idx[1:, :-1].ravel()
    tri = np.concatenate([np.column_stack([a, b, c]), np.column_stack([a, c, d])])
    return points, tri.astype(np.int64)


def soup(points, triangles):
    return points[triangles.reshape(-1)].copy(), np.arange(
        triangles.size, dtype=np.int64
    ).reshape(-1, 3)


def plain_edge_keys(tri, n):
    e = np.concatenate([tri[:, [0, 1]], tri[:, [1, 2]], tri[:, [2, 0]]])
    e.sort(axis=1)
    return e[:, 0] * n + e[:, 1]


def numpy_sort_and_count(tri, n):
    """The plain NumPy answer to 'how many edges are used once'."""
    _, counts = np.unique(plain_edge_keys(tri, n), return_counts=True)
    return int((counts == 1).sum())


def peers(points, tri, welded_tri, n_welded):
    """{operation: {peer: callable}} for what the installed peers answer."""
    out = {
        "weld": {},
        "edge_defects": {},
        "components": {},
        "components_as_indexed": {},
        "vertex_normals": {},
    }
    keys = plain_edge_keys(welded_tri, n_welded)
    out["edge_defects"]["numpy sort-and-count"] = lambda: numpy_sort_and_count(
        welded_tri, n_welded
    )
    out["edge_defects"]["numpy one np.sort"] = lambda: np.sort(keys)
    out["components"]["numpy sort-and-count"] = out["edge_defects"][
        "numpy sort-and-count"
    ]
    out["components"]["numpy one np.sort"] = out["edge_defects"]["numpy one np.sort"]
    try:
        import trimesh

        def tm():
            m = trimesh.Trimesh(points, tri, process=False)
            m.merge_vertices()
            return m

        out["weld"]["trimesh merge_vertices"] = tm

        def tm_edges():
            m = tm()
            return m.is_watertight, m.is_winding_consistent

        out["edge_defects"]["trimesh watertight+winding"] = tm_edges

        def tm_components():
            m = tm()
            return trimesh.graph.connected_component_labels(
                m.face_adjacency, node_count=len(m.faces)
            )

        out["components"]["trimesh face components"] = tm_components

        def tm_normals():
            return trimesh.Trimesh(points, tri, process=False).vertex_normals

        out["vertex_normals"]["trimesh vertex_normals"] = tm_normals
    except ImportError:
        pass
    try:
        import igl

        out["weld"]["libigl remove_duplicate_vertices"] = lambda: (
            igl.remove_duplicate_vertices(points, tri, 1e-6)
        )

        def igl_components():
            _, _, _, f = igl.remove_duplicate_vertices(points, tri, 1e-6)
            return igl.vertex_components(f)[f[:, 0]]

        out["components"]["libigl vertex_components"] = igl_components

        def igl_facets():
            _, _, _, f = igl.remove_duplicate_vertices(points, tri, 1e-6)
            return igl.facet_components(f)

        out["components"]["libigl facet_components"] = igl_facets
        # The same question without welding: components(precision=None).
        out["components_as_indexed"]["libigl vertex_components"] = lambda: (
            igl.vertex_components(tri)[tri[:, 0]]
        )
        out["vertex_normals"]["libigl per_vertex_normals"] = lambda: (
            igl.per_vertex_normals(
                points, tri, igl.PER_VERTEX_NORMALS_WEIGHTING_TYPE_AREA
            )
        )
    except ImportError:
        pass
    try:
        import pyvista as pv

        def poly():
            return pv.PolyData.from_regular_faces(points, tri)

        out["weld"]["pyvista clean"] = lambda: poly().clean(tolerance=5e-7)
        out["edge_defects"]["pyvista clean+n_open_edges"] = lambda: (
            poly().clean(tolerance=5e-7).n_open_edges
        )
        out["components"]["pyvista clean+connectivity"] = lambda: (
            poly().clean(tolerance=5e-7).connectivity()
        )

        def pv_normals():
            return poly().compute_normals(
                cell_normals=False,
                split_vertices=False,
                consistent_normals=False,
                auto_orient_normals=False,
            )

        out["vertex_normals"]["pyvista compute_normals"] = pv_normals
    except ImportError:
        pass
    return out


def run(sizes, repeats, only=()):
    print(
        f"{'mesh':>8} {'m':>8} {'operation':>15} {'ours s':>9}  "
        "peer: s (ours/peer wall, cpu)"
    )
    for m in sizes:
        base_points, base_tri = terrain(m)
        for kind in ("indexed", "soup"):
            if kind == "soup":
                points, tri = soup(base_points, base_tri)
            else:
                points, tri = base_points, base_tri
            wp, wt = weld(points, tri)
            ours = {
                "weld": lambda p=points, t=tri: weld(p, t),
                "edge_defects": lambda p=points, t=tri: edge_defects(p, t),
                "components": lambda p=points, t=tri: components(p, t),
                "components_as_indexed": lambda p=points, t=tri: components(
                    p, t, precision=None
                ),
                "vertex_normals": lambda p=points, t=tri: vertex_normals(p, t),
            }
            table = peers(points, tri, wt, len(wp))
            for op, fn in ours.items():
                if only and op not in only:
                    continue
                working = {}
                cells = []
                for name, peer in table[op].items():
                    try:
                        peer()  # warm up
                    except Exception as exc:  # report, do not hide
                        cells.append(f"{name}: failed ({type(exc).__name__})")
                        continue
                    working[name] = peer
                fn()  # warm up
                # Ours and the peers round-robin, so the machine's load hits
                # all alike; CPU seconds are the steadier figure.
                wall, cpu, _ = interleaved([fn, *working.values()], repeats)
                for j, name in enumerate(working, start=1):
                    cells.append(
                        f"{name}: {wall[j]:.4f} ({wall[0] / wall[j]:.2f}, "
                        f"cpu {cpu[0] / cpu[j]:.2f})"
                    )
                print(
                    f"{kind:>8} {len(tri):>8d} {op:>15} {wall[0]:9.4f}  "
                    + "; ".join(cells),
                    flush=True,
                )


_MEMORY_CHILD = """
import resource, sys, tracemalloc
import numpy as np
sys.path.insert(0, {here!r})
from bench_surface import terrain
from geoml_math.geometry import edge_defects
p, t = terrain({m})
rss0 = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
tracemalloc.start()
out = edge_defects(p, t)
cur, peak = tracemalloc.get_traced_memory()
rss1 = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss
# ru_maxrss is in KiB on Linux
print(len(t), out, peak / 2**30, (rss1 - rss0) / 2**20, rss1 / 2**20, sep="|")
"""


def memory(m=10_000_000):
    import os

    here = os.path.dirname(os.path.abspath(__file__))
    code = _MEMORY_CHILD.format(here=here, m=m)
    res = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True
    )
    n, out, peak, growth, rss = res.stdout.strip().split("|")
    print(
        f"edge_defects on {n} triangles -> {out}: tracemalloc peak "
        f"{float(peak):.2f} GiB, peak RSS growth {float(growth):.2f} GiB "
        f"(process peak RSS {float(rss):.2f} GiB, mesh included)"
    )


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--sizes", type=float, nargs="+", default=[1e4, 1e5, 1e6])
    parser.add_argument("--repeats", type=int, default=5)
    parser.add_argument("--memory", action="store_true")
    parser.add_argument(
        "--only", nargs="+", default=(), help="operations to run (all by default)"
    )
    args = parser.parse_args()
    run([int(s) for s in args.sizes], args.repeats, args.only)
    if args.memory:
        memory()


if __name__ == "__main__":
    main()
