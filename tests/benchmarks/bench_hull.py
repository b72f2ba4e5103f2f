"""Benchmark: concave_hull against SciPy's Delaunay alone and alphashape.

Run: ``.venv/bin/python tests/benchmarks/bench_hull.py [--alpha-n2 N] [--alpha-n3 N]``

Inputs: points spread uniformly over a C-shaped region (a 1000 m ring
sector, 2-D; the same extruded 200 m, 3-D), local coordinates.  The hull
length is 4x the mean spacing, so the notch of the C stays open.

1. ``concave_hull`` on 1e5 2-D and 1e4 3-D points against
   ``scipy.spatial.Delaunay`` on the same points (the triangulation the hull
   is built from; target: within 1.5x).
2. The ``alphashape`` package at the same radius (``alpha = 1 / length``,
   its circumradius test) against ``concave_hull``, at the same sizes by
   default; ``--alpha-n2`` / ``--alpha-n3`` take a smaller subset, since
   alphashape is slow (a Python loop over simplices, then a shapely union in
   2-D and a trimesh build in 3-D).  Target: >= 50x faster.
3. The ceiling on (2): alphashape starts from ``scipy.spatial.Delaunay``
   too, so no hull built on SciPy's Delaunay (the triangulation
   CONVENTIONS.md pins) can beat alphashape by more than
   alphashape / Delaunay alone; that ratio is printed on the same subset.
4. 3-D only, when pyvista imports: VTK's ``vtkDelaunay3D`` with the same
   alpha (``pyvista.PolyData.delaunay_3d(alpha=length)``), as issue 18 timed
   it, and with its point-merging tolerance at 1e-9 instead of 1e-3 of the
   diagonal.  The note says whether its tetrahedra are the kept simplices
   (as vertex sets): at the default tolerance they are not (VTK's
   triangulation is not Qhull's Delaunay there), at 1e-9 they are.  Only
   the tetrahedra: VTK gives no boundary, no flat regions, no ``contains``,
   and adds the triangles, edges and vertices its alpha test keeps.
5. For scale only, when importable (neither is a dependency, and neither
   licence suits this library: Triangle forbids commercial use without the
   author's permission, CGAL's triangulations are GPL): Shewchuk's Triangle
   (``triangle`` package, 2-D) and CGAL's ``Delaunay_triangulation_3``
   (``cgal`` package, 3-D, points passed one by one as CGAL objects), each
   on the full-size points.

Times are medians of several runs in this process, the engines run
round-robin so that they share the machine's load; both wall-clock and CPU
(``process_time``) seconds are given, since on a shared machine the CPU time
is the steadier figure (every engine here runs on one thread).  The ratio
columns are time / time of ``concave_hull`` on the same points.
"""

from __future__ import annotations

import argparse
import functools
import sys

import numpy as np
from _timing import interleaved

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


def alphashape_run(points, length):
    import alphashape

    return alphashape.alphashape(points, 1.0 / length)


def triangle_run(points):
    import triangle

    return len(triangle.triangulate({"vertices": points}, "Q")["triangles"])


def cgal_run(points):
    from CGAL.CGAL_Kernel import Point_3
    from CGAL.CGAL_Triangulation_3 import Delaunay_triangulation_3

    tri = Delaunay_triangulation_3([Point_3(*map(float, p)) for p in points])
    return tri.number_of_finite_cells()


def pyvista_run(points, length, tol=None):
    import pyvista as pv

    cloud = pv.PolyData(points)
    if tol is None:
        return cloud.delaunay_3d(alpha=length)
    return cloud.delaunay_3d(alpha=length, tol=tol)


def same_tetrahedra(hull, grid):
    """How VTK's tetrahedra compare with the kept simplices, as vertex sets."""
    import pyvista as pv

    ours = {tuple(s) for s in np.sort(hull.simplices, axis=1).tolist()}
    tets = grid.cells_dict.get(pv.CellType.TETRA, np.zeros((0, 4), int))
    theirs = {tuple(s) for s in np.sort(tets, axis=1).tolist()}
    if ours == theirs:
        return f"the same {len(ours)} tetrahedra"
    return (
        f"not the same: {len(theirs - ours)} tetrahedra not kept by the "
        f"contract, {len(ours - theirs)} kept ones missing"
    )


def other_triangulator(d):
    """(name, callable) of a non-SciPy triangulator if one is importable."""
    try:
        if d == 2:
            import triangle  # noqa: F401

            return "Triangle (not a dependency)", triangle_run
        import CGAL.CGAL_Triangulation_3  # noqa: F401

        return "CGAL Delaunay_3 (not a dependency)", cgal_run
    except ImportError:
        return None


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--n2", type=int, default=100_000)
    parser.add_argument("--n3", type=int, default=10_000)
    parser.add_argument("--alpha-n2", type=int, default=100_000)
    parser.add_argument("--alpha-n3", type=int, default=10_000)
    parser.add_argument("--repeat", type=int, default=7)
    parser.add_argument("--alpha-repeat", type=int, default=3)
    args = parser.parse_args(argv)
    from scipy.spatial import Delaunay

    rows = []
    ceilings = []
    for d, n, n_alpha in ((2, args.n2, args.alpha_n2), (3, args.n3, args.alpha_n3)):
        points, length = c_shape(n, d)
        concave_hull(points[:100], length)  # warm up
        wall, cpu, (hull, _) = interleaved(
            [
                functools.partial(concave_hull, points, length),
                functools.partial(Delaunay, points),
            ],
            args.repeat,
        )
        rows.append((f"{d}-D concave_hull, n={n}", wall[0], cpu[0], 1.0, 1.0,
                     f"{hull.kept.sum()} kept"))  # fmt: skip
        rows.append((f"{d}-D scipy Delaunay alone, n={n}", wall[1], cpu[1],
                     wall[1] / wall[0], cpu[1] / cpu[0], ""))  # fmt: skip
        if d == 3:
            try:
                import pyvista  # noqa: F401
            except ImportError:
                print("pyvista not importable: its rows skipped")
            else:
                wall, cpu, (hull, _, grid, grid9) = interleaved(
                    [
                        functools.partial(concave_hull, points, length),
                        functools.partial(Delaunay, points),
                        functools.partial(pyvista_run, points, length),
                        functools.partial(pyvista_run, points, length, 1e-9),
                    ],
                    args.repeat,
                )
                for name, j, grid_j in (
                    ("concave_hull (with pyvista)", 0, None),
                    ("scipy Delaunay alone (with pyvista)", 1, None),
                    ("pyvista delaunay_3d(alpha)", 2, grid),
                    ("pyvista delaunay_3d(alpha, tol=1e-9)", 3, grid9),
                ):
                    note = "" if grid_j is None else same_tetrahedra(hull, grid_j)
                    rows.append((f"3-D {name}, n={n}", wall[j], cpu[j],
                                 wall[j] / wall[0], cpu[j] / cpu[0], note))  # fmt: skip
        other = other_triangulator(d)
        if other is not None:
            name, fn = other
            w, c, (count,) = interleaved([functools.partial(fn, points)], args.repeat)
            rows.append((f"{d}-D {name}", w[0], c[0], w[0] / wall[0], c[0] / cpu[0],
                         f"{count} simplices, scipy {len(hull.kept)}"))  # fmt: skip
        try:
            import alphashape  # noqa: F401
        except ImportError as exc:
            print(f"alphashape not importable ({exc}): peer skipped")
            continue
        sub, sub_length = c_shape(n_alpha, d, seed=1)
        wall, cpu, (small, _, shape) = interleaved(
            [
                functools.partial(concave_hull, sub, sub_length),
                functools.partial(Delaunay, sub),
                functools.partial(alphashape_run, sub, sub_length),
            ],
            args.alpha_repeat,
        )
        e = sub[small.simplices[:, 1:]] - sub[small.simplices[:, :1]]
        kept = np.linalg.det(e).sum() / (2 if d == 2 else 6)
        theirs = shape.area if d == 2 else abs(shape.volume)
        note = f"{'area' if d == 2 else 'volume'} ours {kept:.0f}, theirs {theirs:.0f}"
        rows.append((f"{d}-D concave_hull, n={n_alpha}", wall[0], cpu[0], 1.0, 1.0,
                     ""))  # fmt: skip
        rows.append((f"{d}-D alphashape, same n={n_alpha}", wall[2], cpu[2],
                     wall[2] / wall[0], cpu[2] / cpu[0], note))  # fmt: skip
        rows.append((f"{d}-D scipy Delaunay alone, n={n_alpha}", wall[1], cpu[1],
                     wall[1] / wall[0], cpu[1] / cpu[0], ""))  # fmt: skip
        ceilings.append((d, n_alpha, wall[2] / wall[1], cpu[2] / cpu[1]))

    print(f"{'case':<52} {'wall s':>8} {'cpu s':>8} {'wall x':>7} {'cpu x':>7}  note")
    for name, w, c, rw, rc, note in rows:
        print(f"{name:<52} {w:>8.4f} {c:>8.4f} {rw:>7.2f} {rc:>7.2f}  {note}")
    for d, n, rw, rc in ceilings:
        print(
            f"{d}-D ceiling on the alphashape ratio of a hull built on SciPy's "
            f"Delaunay, n={n}: alphashape / Delaunay = {rw:.1f}x wall, {rc:.1f}x cpu"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
