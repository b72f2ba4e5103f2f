"""Benchmark: weld against libigl, pyvista and trimesh, the rows of issue 18.

Run: ``.venv/bin/python tests/benchmarks/bench_weld.py [--repeats 7]
[--rows terrain-soup-1e4 blob-indexed-1e5 ...]``.

Surfaces, both at mine-grid coordinates (x, y ~ 6e6 m), ``m`` triangles:

* ``terrain``: ``bench_surface.terrain``, an open sheet, irregular points;
* ``blob``: closed marching-cubes blobs (scikit-image, three Gaussians, 260 m
  across), whose vertices sit on the sampling grid's edges: two coordinates
  of every vertex are grid values, so many points share a rounded x; the
  1e6 row is ten 1e5 blobs side by side.

each given as

* ``indexed``: shared vertices, as a welded mesh or an OBJ file has them;
* ``soup``: every corner its own vertex, as an STL file has them;
* ``jitter``: the soup with every copy moved by up to 1e-9 in each
  coordinate, so that a few hundred vertices' copies straddle a rounding
  boundary of the sixth decimal: rounding (libigl, trimesh) splits those, a
  tolerance (pyvista's clean, 5e-7) or weld's contract does not.

Each row times ``weld(points, triangles)`` and each peer (libigl's
``remove_duplicate_vertices`` at 1e-6, pyvista's ``clean`` at 5e-7 absolute,
``--trimesh`` adds ``merge_vertices``) on the same arrays,
round-robin in this one process (``_timing.interleaved``), every peer paying
its own conversions (a PolyData, a Trimesh) inside its timer. Printed per
peer: median wall and CPU seconds over ``--repeats`` runs, the ratio ours /
peer (wall and CPU: below 1 is faster), and whether the peer's welded vertex
count is weld's (``same``) or not (then it is not the same answer, and the
row's goal is the fastest peer that is).
"""

from __future__ import annotations

import argparse
import os
import sys

import numpy as np

sys.path.insert(0, os.path.dirname(os.path.abspath(__file__)))

from _timing import interleaved
from bench_surface import soup, terrain

from geoml_math.geometry import weld

ROWS = {
    f"{surface}-{kind}-{size}": (surface, kind, int(float(size)))
    for size, kind in (
        ("1e4", "soup"),
        ("1e5", "indexed"),
        ("1e5", "jitter"),
        ("1e6", "soup"),
    )
    for surface in ("terrain", "blob")
}

MINE = np.array([6.0e6, 6.0e6, 1.0e3])


def blob(m):
    """Closed marching-cubes blobs, about ``m`` triangles (ten from 1e6 on)."""
    copies = 10 if m >= 1_000_000 else 1
    from skimage.measure import marching_cubes

    n = max(8, int(round(np.sqrt(m / copies / 2.6))))
    g = np.linspace(-1.3, 1.3, n, dtype=np.float32)
    x, y, z = np.meshgrid(g, g, g, indexing="ij", sparse=True)
    f = (
        np.exp(-((x - 0.3) ** 2 + y**2 + z**2) * 3)
        + np.exp(-((x + 0.4) ** 2 + (y - 0.2) ** 2 + z**2) * 4)
        + 0.8 * np.exp(-(x**2 + (y + 0.5) ** 2 + (z - 0.3) ** 2) * 5)
    )
    v, t, _, _ = marching_cubes(f, 0.5, spacing=(260.0 / (n - 1),) * 3)
    v = v.astype(np.float64) + MINE
    points = np.concatenate([v + [300.0 * k, 0.0, 0.0] for k in range(copies)])
    tri = np.concatenate([t.astype(np.int64) + k * len(v) for k in range(copies)])
    return points, tri


def mesh(surface, kind, m, seed=0):
    """(points, triangles) of one row's mesh."""
    points, tri = terrain(m, seed) if surface == "terrain" else blob(m)
    if kind == "indexed":
        return points, tri
    points, tri = soup(points, tri)
    if kind == "jitter":
        rng = np.random.default_rng(seed + 1)
        points += rng.uniform(-1e-9, 1e-9, points.shape)
    return points, tri


def peers(points, tri, with_trimesh):
    """{name: callable returning the welded vertex count} of installed peers."""
    out = {}
    try:
        import igl

        out["libigl remove_duplicate_vertices"] = lambda: igl.remove_duplicate_vertices(
            points, tri, 1e-6
        )[0].shape[0]
    except ImportError:
        pass
    try:
        import pyvista as pv

        out["pyvista clean"] = lambda: (
            pv.PolyData.from_regular_faces(points, tri)
            .clean(tolerance=5e-7, absolute=True)
            .n_points
        )
    except ImportError:
        pass
    if not with_trimesh:
        return out
    try:
        import trimesh

        def tm():
            m = trimesh.Trimesh(points, tri, process=False)
            m.merge_vertices()
            return len(m.vertices)

        out["trimesh merge_vertices"] = tm
    except ImportError:
        pass
    return out


def run(rows, repeats, with_trimesh=False):
    print(
        f"{'row':>20} {'ours wall':>9} {'cpu':>7}  peer: wall cpu "
        "(ratio wall, cpu) answer"
    )
    for row in rows:
        points, tri = mesh(*ROWS[row])
        table = peers(points, tri, with_trimesh)
        fns = [lambda p=points, t=tri: weld(p, t)[0].shape[0], *table.values()]
        for fn in fns:
            fn()  # warm up: imports, first-touch pages
        wall, cpu, out = interleaved(fns, repeats)
        cells = []
        for i, name in enumerate(table, start=1):
            same = "same" if out[i] == out[0] else f"differs ({out[i]} vs {out[0]})"
            cells.append(
                f"{name}: {wall[i]:.4f} {cpu[i]:.4f} "
                f"({wall[0] / wall[i]:.2f}, {cpu[0] / cpu[i]:.2f}) {same}"
            )
        print(f"{row:>20} {wall[0]:9.4f} {cpu[0]:7.4f}  " + "; ".join(cells))
        sys.stdout.flush()


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--rows", nargs="+", default=list(ROWS), choices=list(ROWS))
    parser.add_argument("--repeats", type=int, default=7)
    parser.add_argument(
        "--trimesh", action="store_true", help="trimesh too (rounds; slowest)"
    )
    args = parser.parse_args()
    run(args.rows, args.repeats, args.trimesh)


if __name__ == "__main__":
    main()
