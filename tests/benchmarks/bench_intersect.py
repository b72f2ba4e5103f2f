"""Benchmark: crossing_pairs (self-intersections) against libigl and MeshLib.

Run: ``.venv/bin/python tests/benchmarks/bench_intersect.py [--repeat N]
[--size 1e6] [--meshlib-python /tmp/mrvenv/bin/python]``.

The input is a terrain sheet at mine-grid coordinates (x about 5.5e5, y about
6.0e6, z about 1.2e3; a grid of 1 m cells, two triangles each, z a smooth
hill), about 1e6 triangles: once clean, once with a round patch of vertices
pushed sideways by a cell and a half and crumpled (raised and lowered half
a metre in a checkerboard), which passes through the sheet along the patch's
rim (about 900 crossing pairs).

Peers, each on the same arrays:

* libigl's ``igl.predicates.find_self_intersections`` (an AABB tree and exact
  predicates, run over the faces with ``igl::parallel_for``, so both cores
  here); it does not weld, which the sheet does not need.
* MeshLib's ``findSelfCollidingTriangles`` (the speed bar the issue sets;
  its licence rules it out as a dependency), when ``--meshlib-python`` names
  a Python that has ``meshlib`` (``python -m venv /tmp/mrvenv &&
  /tmp/mrvenv/bin/pip install meshlib``).  It runs in that interpreter, on
  the arrays saved to a temporary ``.npy`` file; its timer covers only the
  call (the mesh is built before), and it runs after the rounds of the
  other two.

Medians of ``--repeat`` rounds (geoml_math and libigl round-robin, so both
see the same load on a shared machine; MeshLib after them), wall-clock and
CPU seconds (CPU counts both cores' work for libigl and for geoml_math's
threads), and ratios to libigl.  The table also gives the number of pairs
each found (MeshLib counts touching pairs only with ``touchIsIntersection``,
left at its default False).
"""

from __future__ import annotations

import argparse
import json
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
from _timing import interleaved

from geoml_math.geometry._intersect import crossing_pairs

ORIGIN = np.array([5.5e5, 6.0e6, 1.2e3])

_MESHLIB = """
import json, sys, time
import numpy as np
import meshlib.mrmeshnumpy as mn
import meshlib.mrmeshpy as mr
points = np.load(sys.argv[1]); triangles = np.load(sys.argv[2])
mesh = mn.meshFromFacesVerts(triangles.astype(np.int32), points)
t = time.perf_counter()
found = mr.findSelfCollidingTriangles(mr.MeshPart(mesh))
print(json.dumps({"seconds": time.perf_counter() - t, "pairs": len(found)}))
"""


def sheet(size: float, crossing: bool):
    """(points, triangles) of the terrain sheet of about ``size`` triangles."""
    k = int(round(np.sqrt(size / 2))) + 1  # vertices per side
    x, y = np.meshgrid(np.arange(k, dtype=float), np.arange(k, dtype=float))
    z = 30.0 * np.exp(-((x - k / 2) ** 2 + (y - k / 3) ** 2) / (0.1 * k * k))
    points = np.column_stack([x.ravel(), y.ravel(), z.ravel()])
    if crossing:
        # A disc of radius 97 m pushed 1.5 m east, its vertices raised and
        # lowered half a metre in a checkerboard: the crumpled disc passes
        # through the sheet it now overlaps, along its rim (about 9 pairs a
        # metre of radius, whatever the size).
        patch = (np.hypot(x - k / 2, y - k / 2) < 97).ravel()
        points[patch, 0] += 1.5
        points[patch, 2] += 0.5 * (((x + y).ravel() % 2) * 2 - 1)[patch]
    i, j = np.meshgrid(np.arange(k - 1), np.arange(k - 1))
    a = (j * k + i).ravel()
    triangles = np.concatenate(
        [np.column_stack([a, a + 1, a + k + 1]), np.column_stack([a, a + k + 1, a + k])]
    )
    return points + ORIGIN, triangles.astype(np.int64)


def run(points, triangles, repeat, meshlib_python):
    """{engine: (median wall seconds, median CPU seconds or None, pairs)}."""
    import igl.predicates  # libigl 2.6.1 on

    points = np.ascontiguousarray(points)
    triangles = np.ascontiguousarray(triangles)
    engines = {
        "geoml_math crossing_pairs": lambda: len(crossing_pairs(points, triangles)),
        "libigl find_self_intersections": lambda: len(
            igl.predicates.find_self_intersections(points, triangles)[1]
        ),
    }
    wall, cpu, found = interleaved(list(engines.values()), repeat)
    out = {name: (wall[k], cpu[k], found[k]) for k, name in enumerate(engines)}
    if meshlib_python:
        with tempfile.TemporaryDirectory() as tmp:
            files = [str(Path(tmp) / "p.npy"), str(Path(tmp) / "t.npy")]
            np.save(files[0], points)
            np.save(files[1], triangles)
            runs = []
            for _ in range(repeat):
                done = subprocess.run(
                    [meshlib_python, "-c", _MESHLIB, *files],
                    capture_output=True,
                    text=True,
                    check=True,
                )
                runs.append(json.loads(done.stdout.strip().splitlines()[-1]))
        seconds = statistics.median(r["seconds"] for r in runs)
        out["MeshLib findSelfCollidingTriangles"] = (seconds, None, runs[-1]["pairs"])
    return out


def main(argv=None):
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--size", type=float, default=1e6)
    parser.add_argument("--meshlib-python", default=None)
    args = parser.parse_args(argv)
    for crossing in (False, True):
        points, triangles = sheet(args.size, crossing)
        label = "with a folded patch" if crossing else "clean"
        print(f"\n{len(triangles):,} triangles, {label} (median of {args.repeat})")
        res = run(points, triangles, args.repeat, args.meshlib_python)
        ref = res["libigl find_self_intersections"]
        head = ("wall s", "/ libigl", "CPU s", "/ libigl", "pairs")
        print(
            f"{'engine':36} "
            + " ".join(f"{h:>{w}}" for h, w in zip(head, (7, 9, 7, 9, 6)))
        )
        for name, (w, c, n) in res.items():
            cpu = f"{c:7.2f} {c / ref[1]:9.2f}" if c is not None else f"{'':7} {'':9}"
            print(f"{name:36} {w:7.2f} {w / ref[0]:9.2f} {cpu} {n:6d}")


if __name__ == "__main__":
    sys.exit(main())
