"""Benchmark: concave_hull against SciPy's Delaunay alone and alphashape.

Run: ``.venv/bin/python tests/benchmarks/bench_hull.py [--alpha-n2 N] [--alpha-n3 N]``
``[--peer-sizes 1000,10000,100000] [--peers-only]``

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
4. 3-D only, when pyvista imports, the peers of issue 18 at ``--peer-sizes``
   (1e3 and 1e4 points by default), one round-robin run per size, every
   peer paying its conversions inside the timer, ratios ours / peer:

   - ``pyvista.PolyData.delaunay_3d(alpha=length)`` as issue 18 timed it.
     A different answer: at its default tolerance (1e-3 of the diagonal)
     VTK's triangulation is not Qhull's Delaunay; the note counts the
     tetrahedra that differ from the kept simplices (outside the timer).
   - The same with ``tol=1e-9``: the same tetrahedra as the kept simplices,
     but only those (no boundary, no ``contains``), so ``concave_hull``
     alone is timed against it.
   - The same question as ours: VTK's alpha tetrahedra at ``tol=1e-9``
     alone (``vtkDelaunay3D`` with its triangles, edges and vertices off),
     their boundary (``extract_surface(algorithm=None)``, pyvista's
     recommended, mapped back to input point ids) and ``contains`` for
     ``--queries`` locations (``find_containing_cell``), against
     ``concave_hull`` plus ``contains`` on the same locations.  The note
     says whether the boundaries (as vertex sets) and the answers agree:
     the few that differ (1-2 of 2000) are VTK's tolerance, locations
     inside an unkept tetrahedron within barycentric 1e-4..1e-3 of a kept
     one (millimetres here), which VTK's tetra test counts as inside it.
   - A plain SciPy peer: ``scipy.spatial.Delaunay`` on the points as given,
     circumradii in closed form, the boundary as the facets of kept
     tetrahedra met once (``np.unique``), against ``concave_hull`` alone.
     Without ``contains``: SciPy's ``find_simplex`` first computes its
     barycentric transforms with one LAPACK call per simplex, 21 s of CPU
     at 1e4 points (66k simplices) where ours takes 15 ms.
   - ``scipy.spatial.Delaunay`` alone, the floor of any hull built on the
     triangulation CONVENTIONS.md pins.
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


def vertex_sets(rows):
    """Rows of vertex indices as a set of sorted tuples."""
    return {tuple(r) for r in np.sort(rows, axis=1).tolist()}


def tetrahedra(grid):
    """The tetrahedra of a VTK grid, (k, 4) point indices."""
    import pyvista as pv

    return grid.cells_dict.get(pv.CellType.TETRA, np.zeros((0, 4), int))


def same_tetrahedra(hull, grid):
    """How VTK's tetrahedra compare with the kept simplices, as vertex sets."""
    ours, theirs = vertex_sets(hull.simplices), vertex_sets(tetrahedra(grid))
    if ours == theirs:
        return f"the same {len(ours)} tetrahedra"
    return (
        f"different answer: {len(theirs - ours)} tetrahedra not kept by the "
        f"contract, {len(ours - theirs)} kept ones missing"
    )


def ours_question(points, length, queries):
    """concave_hull's answer to the whole question: hull, boundary, contains."""
    hull = concave_hull(points, length)
    return hull.simplices, hull.boundary, hull.contains(queries)


def vtk_question(points, length, queries, tol=1e-9):
    """The same question of VTK: alpha tetrahedra alone, their boundary
    facets (as input point ids) and which queries fall in one of them."""
    import pyvista as pv
    from vtkmodules.vtkFiltersCore import vtkDelaunay3D

    alg = vtkDelaunay3D()
    alg.SetInputData(pv.PolyData(points))
    alg.SetAlpha(length)
    alg.SetTolerance(tol)
    alg.SetOffset(2.5)  # pyvista's default
    alg.AlphaTrisOff()
    alg.AlphaLinesOff()
    alg.AlphaVertsOff()
    alg.Update()
    grid = pv.wrap(alg.GetOutput())
    surface = grid.extract_surface(algorithm=None)
    if not grid.n_cells:  # VTK refuses to locate in an empty grid
        return tetrahedra(grid), np.zeros((0, 3), int), np.zeros(len(queries), bool)
    boundary = surface.point_data["vtkOriginalPointIds"][surface.regular_faces]
    return tetrahedra(grid), boundary, grid.find_containing_cell(queries) >= 0


def scipy_hull(points, length):
    """The hull, the plain SciPy way: Delaunay on the points as given,
    closed-form circumradii, the boundary as the facets met once."""
    from scipy.spatial import Delaunay

    tri = Delaunay(points)
    v = points[tri.simplices]
    a, b, c = (v[:, j] - v[:, 0] for j in (1, 2, 3))
    bc, ca, ab = np.cross(b, c), np.cross(c, a), np.cross(a, b)
    det = np.einsum("ij,ij->i", a, bc)
    u = (a * a).sum(1)[:, None] * bc + (b * b).sum(1)[:, None] * ca
    u += (c * c).sum(1)[:, None] * ab
    with np.errstate(divide="ignore", invalid="ignore"):
        kept = np.linalg.norm(u, axis=1) / (2.0 * np.abs(det)) < length
    simplices = tri.simplices[kept]
    facets = simplices[:, [[1, 2, 3], [0, 2, 3], [0, 1, 3], [0, 1, 2]]].reshape(-1, 3)
    _, where, count = np.unique(
        np.sort(facets, axis=1), axis=0, return_inverse=True, return_counts=True
    )
    return simplices, facets[count[where] == 1], None


def agreement(ours, theirs):
    """Whether a peer's (tetrahedra, boundary, inside) is ours, in words."""
    tets = vertex_sets(ours[0]) == vertex_sets(theirs[0])
    facets = vertex_sets(ours[1]) == vertex_sets(theirs[1])
    note = (
        f"tetrahedra {'same' if tets else 'DIFFER'}, boundary "
        f"{'same' if facets else 'DIFFERS'} ({len(theirs[1])} facets)"
    )
    if theirs[2] is None:
        return note
    wrong = int((ours[2] != theirs[2]).sum())
    return f"{note}, {wrong} of {len(ours[2])} contains answers differ"


def peer_rows(n, repeat, n_queries):
    """Issue 18's 3-D rows at n points: (name, wall, cpu, ours/peer wall,
    ours/peer cpu, note), one round-robin run."""
    from scipy.spatial import Delaunay

    points, length = c_shape(n, 3)
    rng = np.random.default_rng(2)
    queries = rng.uniform(points.min(axis=0), points.max(axis=0), (n_queries, 3))
    for fn in (ours_question, vtk_question):
        fn(points[:200], length, queries[:10])  # warm up
    scipy_hull(points[:200], length)
    fns = {
        "concave_hull": functools.partial(concave_hull, points, length),
        "concave_hull + contains": functools.partial(
            ours_question, points, length, queries
        ),
        "pyvista delaunay_3d(alpha)": functools.partial(pyvista_run, points, length),
        "pyvista delaunay_3d(alpha, tol=1e-9)": functools.partial(
            pyvista_run, points, length, 1e-9
        ),
        "VTK alpha tets + extract_surface + find_containing_cell": (
            functools.partial(vtk_question, points, length, queries)
        ),
        "scipy Delaunay + numpy alpha + unique facets": (
            functools.partial(scipy_hull, points, length)
        ),
        "scipy Delaunay alone": functools.partial(Delaunay, points),
    }
    wall, cpu, out = interleaved(list(fns.values()), repeat)
    res = dict(zip(fns, zip(wall, cpu, out)))
    hull, ours = res["concave_hull"][2], res["concave_hull + contains"][2]
    # Which of ours each peer is timed against: the build, or the question.
    against = {
        "pyvista delaunay_3d(alpha)": ("concave_hull", same_tetrahedra),
        "pyvista delaunay_3d(alpha, tol=1e-9)": ("concave_hull", same_tetrahedra),
        "VTK alpha tets + extract_surface + find_containing_cell": (
            "concave_hull + contains",
            None,
        ),
        "scipy Delaunay + numpy alpha + unique facets": ("concave_hull", None),
        "scipy Delaunay alone": ("concave_hull", None),
    }
    rows = []
    for name, (w, c, result) in res.items():
        if name not in against:
            note = f"{len(hull.kept)} simplices, {len(hull.simplices)} kept"
            rows.append((f"n={n} ours: {name}", w, c, None, None, note))
            continue
        mine, compare = against[name]
        if compare is not None:
            note = compare(hull, result)
        elif name == "scipy Delaunay alone":
            note = "the floor: the triangulation the contract pins"
        else:
            note = agreement(ours, result)
        w0, c0 = res[mine][:2]
        rows.append((f"n={n} {name}", w, c, w0 / w, c0 / c, f"vs {mine}; {note}"))
    return rows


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
    parser.add_argument("--peer-sizes", default="1000,10000")
    parser.add_argument("--queries", type=int, default=2000)
    parser.add_argument("--peers-only", action="store_true")
    args = parser.parse_args(argv)
    from scipy.spatial import Delaunay

    rows = []
    ceilings = []
    sizes = [int(float(n)) for n in args.peer_sizes.split(",") if n]
    cases = (
        ()
        if args.peers_only
        else ((2, args.n2, args.alpha_n2), (3, args.n3, args.alpha_n3))
    )
    for d, n, n_alpha in cases:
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

    if rows:
        print(
            f"{'case':<52} {'wall s':>8} {'cpu s':>8} {'wall x':>7} {'cpu x':>7}  note"
        )
    for name, w, c, rw, rc, note in rows:
        print(f"{name:<52} {w:>8.4f} {c:>8.4f} {rw:>7.2f} {rc:>7.2f}  {note}")
    for d, n, rw, rc in ceilings:
        print(
            f"{d}-D ceiling on the alphashape ratio of a hull built on SciPy's "
            f"Delaunay, n={n}: alphashape / Delaunay = {rw:.1f}x wall, {rc:.1f}x cpu"
        )
    try:
        import pyvista  # noqa: F401
    except ImportError:
        print("pyvista not importable: issue 18's 3-D peer rows skipped")
        return 0
    print(
        f"\n3-D peers of issue 18, {args.queries} contains queries; ratio = ours / peer"
    )
    print(f"{'case':<66} {'wall s':>8} {'cpu s':>8} {'wall r':>7} {'cpu r':>7}  note")
    for n in sizes:
        for name, w, c, rw, rc, note in peer_rows(n, args.repeat, args.queries):
            r = "" if rw is None else f"{rw:>7.2f} {rc:>7.2f}"
            print(f"{name:<66} {w:>8.4f} {c:>8.4f} {r:>15}  {note}", flush=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
