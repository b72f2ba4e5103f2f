"""Benchmark: the repairs (drop_degenerate_faces, split_touching_edges,
orient_consistently, sliver_faces) against trimesh and libigl.

Run: ``.venv/bin/python tests/benchmarks/bench_repair.py [--repeat N]
[--parts repair orient] [--sizes 1e5 1e6] [--trimesh-winding-at 1e5]``.

The input at each size is a row of icospheres (about 1e4, 1e5 and 1e6
triangles in all) made dirty the way real meshes are: a cap of every fifth
sphere recorded again the other way round (a doubled patch several faces
wide), fins (a triangle and its reverse) hanging off edges, degenerate
slivers, and a chain of unit cubes touching along edges (0.5 % of the
triangles).

The peer is trimesh's usual cleanup, paying for its own conversion inside
the timer: ``Trimesh(points, triangles)`` (which merges vertices, trimesh's
weld) then ``update_faces(unique_faces() & nondegenerate_faces())``. trimesh
has no counterpart of split_touching_edges; the same cleanup is the yardstick,
and so is geoml_math's own ``weld`` (the floor both repairs stand on). Each
figure is the median of ``--repeat`` runs in this process, default BLAS
threads (nothing here is BLAS-bound). The table also shows what each leaves:
triangles kept and (open, reversed) edge counts after welding.

The ``orient`` part: a row of icospheres (1e5 and 1e6 triangles), every
third wound inward and 10 % of all triangles flipped at random, ten
collinear caps per sphere (a T-junction closed by a zero-area triangle).
Winding: geoml_math's ``orient_consistently`` (welds, then orients and turns
closed pieces outward) beside ``igl.bfs_orient`` (indices taken as given, no
outward step) and ``trimesh.repair.fix_winding`` (networkx, a Python loop
over faces: about 45 s at 1e5 here, so only run at the sizes given by
``--trimesh-winding-at``, once). Slivers: ``sliver_faces`` beside trimesh's
``nondegenerate_faces`` (a height test, inside the timer with the
``Trimesh`` it needs). Ratios are to igl (winding) and trimesh (slivers).
"""

from __future__ import annotations

import argparse
import time

import numpy as np
import trimesh

from geoml_math.geometry import (
    drop_degenerate_faces,
    edge_defects,
    split_touching_edges,
    weld,
)
from geoml_math.geometry._edges import count_edge_defects
from geoml_math.geometry._orient import orient_consistently
from geoml_math.geometry._slivers import sliver_faces

_CUBE = np.array([[0, 0, 0], [1, 0, 0], [1, 1, 0], [0, 1, 0],
                  [0, 0, 1], [1, 0, 1], [1, 1, 1], [0, 1, 1]], float)  # fmt: skip
_CUBE_T = np.array([[0, 2, 1], [0, 3, 2], [4, 5, 6], [4, 6, 7], [0, 1, 5],
                    [0, 5, 4], [2, 3, 7], [2, 7, 6], [1, 2, 6], [1, 6, 5],
                    [3, 0, 4], [3, 4, 7]])  # fmt: skip

# (icosphere subdivisions, number of spheres): 10 240, 102 400, 1 003 520.
SIZES = {"1e4": (3, 8), "1e5": (4, 20), "1e6": (5, 49)}


def dirty_scene(subdivisions, n_spheres, seed=0):
    """Clean spheres and touching cubes, shuffled, then the dirt, shuffled."""
    rng = np.random.default_rng(seed)
    ico = trimesh.creation.icosphere(subdivisions=subdivisions)
    v0, f0 = np.asarray(ico.vertices), np.asarray(ico.faces, dtype=np.int64)
    cap = v0[f0].mean(axis=1)[:, 2] > 0.8
    pts, clean, dirt, n = [], [], [], 0
    for s in range(n_spheres):
        pts.append(v0 + [3.0 * s, 0.0, 0.0])
        clean.append(f0 + n)
        if s % 5 == 0:  # a doubled cap, recorded the other way round
            dirt.append(f0[cap, ::-1] + n)
        n += len(v0)
    m_spheres = sum(len(t) for t in clean)
    # A chain of cubes touching along vertical edges, away from the spheres.
    for c in range(max(2, m_spheres // 2400)):
        pts.append(_CUBE + [c, c, -10.0])
        clean.append(_CUBE_T + n)
        n += 8
    # Fins (a triangle and its reverse) off edges of spheres with no cap
    # doubled, and degenerate slivers.
    n_fins = max(1, m_spheres // 2000)
    sphere = rng.choice([s for s in range(n_spheres) if s % 5], n_fins)
    faces = f0[rng.integers(0, len(f0), n_fins)] + (sphere * len(v0))[:, None]
    a, b = faces[:, 0], faces[:, 1]
    all_pts = np.concatenate(pts)
    pts.append((all_pts[a] + all_pts[b]) / 2 + [0.0, 0.0, 0.3])
    k = np.arange(n, n + n_fins)
    dirt += [np.column_stack([a, b, k]), np.column_stack([b, a, k])]
    d = faces[: max(1, n_fins // 2)]
    dirt.append(np.column_stack([d[:, 0], d[:, 0], d[:, 1]]))
    clean, dirt = np.concatenate(clean), np.concatenate(dirt)
    t = np.concatenate([clean[rng.permutation(len(clean))],
                        dirt[rng.permutation(len(dirt))]])  # fmt: skip
    return np.concatenate(pts), t.astype(np.int64)


def trimesh_cleanup(points, triangles):
    mesh = trimesh.Trimesh(points, triangles)
    mesh.update_faces(mesh.unique_faces() & mesh.nondegenerate_faces())
    return np.asarray(mesh.vertices), np.asarray(mesh.faces)


def median_time(repeat, fn, *args):
    times = []
    out = None
    for _ in range(repeat):
        t0 = time.perf_counter()
        out = fn(*args)
        times.append(time.perf_counter() - t0)
    return float(np.median(times)), out


def badly_wound_scene(subdivisions, n_spheres, seed=0):
    """Spheres, every third inward, 10 % of faces flipped, collinear caps."""
    rng = np.random.default_rng(seed)
    ico = trimesh.creation.icosphere(subdivisions=subdivisions)
    v0, f0 = np.asarray(ico.vertices), np.asarray(ico.faces, dtype=np.int64)
    pts, tri, n = [], [], 0
    for s in range(n_spheres):
        v, f = v0 + [3.0 * s, 0.0, 0.0], f0 + n
        # Ten T-junctions: split a face at the middle of an edge and close
        # the gap with the zero-area cap (u, v, w).
        pick = rng.choice(len(f), 10, replace=False)
        u, w_, x = f[pick, 0], f[pick, 1], f[pick, 2]
        k = n + len(v) + np.arange(10)
        mid = (v[u - n] + v[w_ - n]) / 2
        caps = np.column_stack([u, w_, k])
        halves = np.concatenate(
            [np.column_stack([u, k, x]), np.column_stack([k, w_, x])]
        )
        f = np.concatenate([np.delete(f, pick, axis=0), halves, caps])
        if s % 3 == 2:
            f = f[:, ::-1]
        pts += [v, mid]
        tri.append(f)
        n += len(v) + 10
    t = np.concatenate(tri)
    flip = rng.random(len(t)) < 0.1
    t[flip] = t[flip, ::-1]
    return np.concatenate(pts), np.ascontiguousarray(t)


def igl_orient(triangles):
    import igl

    return igl.bfs_orient(triangles)[0]


def trimesh_winding(points, triangles):
    mesh = trimesh.Trimesh(points, triangles)
    trimesh.repair.fix_winding(mesh)
    return np.asarray(mesh.vertices), np.asarray(mesh.faces)


def trimesh_slivers(points, triangles):
    mesh = trimesh.Trimesh(points, triangles, process=False)
    return ~mesh.nondegenerate_faces()


def orient_rows(name, repeat, trimesh_sizes):
    """Rows of the winding and sliver table at one size."""
    subdivisions, n_spheres = {"1e5": (4, 20), "1e6": (5, 49)}.get(name, SIZES[name])
    p, t = badly_wound_scene(subdivisions, n_spheres)
    rep = repeat if len(t) < 5e5 else max(3, repeat // 2 + 1)
    t_igl, it = median_time(rep, igl_orient, t)
    t_ours, (ot, flipped) = median_time(rep, orient_consistently, p, t)
    rows = [
        ("igl.bfs_orient (peer)", t_igl, t_igl, edge_defects(p, it)[1], None),
        (
            "orient_consistently",
            t_ours,
            t_igl,
            edge_defects(p, ot)[1],
            int(flipped.sum()),
        ),
    ]
    if name in trimesh_sizes:
        t_tm, (tp, tt) = median_time(1, trimesh_winding, p, t)
        rows.insert(
            1, ("trimesh fix_winding", t_tm, t_igl, edge_defects(tp, tt)[1], None)
        )
    t_tms, tm_mask = median_time(rep, trimesh_slivers, p, t)
    t_sl, mask = median_time(rep, sliver_faces, p, t)
    rows += [
        ("trimesh nondegenerate", t_tms, t_tms, int(tm_mask.sum()), None),
        ("sliver_faces", t_sl, t_tms, int(mask.sliver.sum()), None),
    ]
    for step, secs, base, found, flips in rows:
        flips_s = f"{flips:>9}" if flips is not None else f"{'':>9}"
        print(
            f"{name:>5} {len(t):>9} {step:<22} {secs:>9.4f} {secs / base:>7.2f} "
            f"{found:>9} {flips_s}"
        )


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--sizes", nargs="*", default=None)
    parser.add_argument("--parts", nargs="*", default=["repair", "orient"])
    parser.add_argument("--trimesh-winding-at", nargs="*", default=["1e5"])
    args = parser.parse_args()
    if "repair" in args.parts:
        repair_table(args.sizes or list(SIZES), args.repeat)
    if "orient" in args.parts:
        print()
        print(
            f"{'size':>5} {'m':>9} {'step':<22} {'median s':>9} {'ratio':>7} "
            f"{'rev/found':>9} {'flips':>9}"
        )
        for name in args.sizes or ["1e5", "1e6"]:
            orient_rows(name, args.repeat, args.trimesh_winding_at)
        print("winding: rev = reversed edges after (welded); ratio to igl.bfs_orient")
        print("slivers: found = faces flagged; ratio to trimesh nondegenerate_faces")


def repair_table(sizes, repeat):
    print(
        f"{'size':>5} {'m':>9} {'step':<22} {'median s':>9} {'ratio':>7} "
        f"{'kept':>9} {'open':>6} {'rev':>6}"
    )
    for name in sizes:
        p, t = dirty_scene(*SIZES[name])
        rep = repeat if len(t) < 5e5 else max(3, repeat // 2 + 1)
        t_peer, (pp, pt) = median_time(rep, trimesh_cleanup, p, t)
        t_weld, _ = median_time(rep, weld, p, t)
        t_drop, (dp, dt) = median_time(rep, drop_degenerate_faces, p, t)
        t_split, (sp, st) = median_time(rep, split_touching_edges, dp, dt)
        rows = [
            ("trimesh cleanup (peer)", t_peer, len(pt), edge_defects(pp, pt)),
            ("geoml weld (floor)", t_weld, None, None),
            ("drop_degenerate_faces", t_drop, len(dt), edge_defects(dp, dt)),
            ("split_touching_edges", t_split, len(st), count_edge_defects(st, len(sp))),
        ]
        for step, secs, kept, defects in rows:
            kept_s = f"{kept:>9}" if kept is not None else f"{'':>9}"
            def_s = f"{defects[0]:>6} {defects[1]:>6}" if defects else ""
            print(
                f"{name:>5} {len(t):>9} {step:<22} {secs:>9.4f} "
                f"{secs / t_peer:>7.2f} {kept_s} {def_s}"
            )
    print("ratio = median time / trimesh cleanup median, same inputs, same process")
    print("open/rev: welded edge counts; for split_touching_edges counted on its")
    print("own indices (no weld: the copies sit on their originals)")


if __name__ == "__main__":
    main()
