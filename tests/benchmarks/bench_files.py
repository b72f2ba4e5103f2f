"""Benchmark: read_mesh on large OBJ, PLY, OFF and STL files against trimesh.

Run: ``.venv/bin/python tests/benchmarks/bench_files.py [--faces N] [--repeat N]
[--only TEXT]`` (``--only .stl`` times only the files whose name holds it).

Writes, into a temporary directory, a wavy sheet of about ``--faces``
triangles (default 600 000, on about 300 000 vertices) at mine-grid
coordinates, every coordinate with all 17 significant digits:

* ``plain.obj``: ``v x y z`` and ``f a b c`` lines (as ``write_mesh`` writes),
* ``blender.obj``: a comment header, ``o``/``usemtl``/``s`` lines, ``vn``
  lines and ``f a//n b//n c//n`` corners,
* ``mesh.ply`` (binary little-endian, float64) and ``ascii.ply`` (float32
  and colours per vertex, ``property list uchar int vertex_indices``),
* ``mesh.off``: ``OFF``, counts, vertex lines and ``3 a b c`` face lines,
* ``quads.obj``, ``quads.off`` and ``quads.ply`` (ASCII): the sheet's cells
  as quads with every tenth one split into two triangles, interleaved,
* ``messy.obj``: a colour on every other ``v`` line and every seventh
  face continued on a second line (``\\``), which ``read_mesh`` reads token
  by token rather than as tables,
* ``binary.stl`` (the sheet rounded to float32, as ``write_mesh`` writes it
  binary) and ``ascii.stl`` (every digit, as ``write_mesh`` writes it ASCII),
  three corners a facet, and ``cad.stl``, ASCII the way CAD exporters write
  it (``%e``: seven significant digits, upper-case keywords, CRLF),

and times, as medians of ``--repeat`` runs taken round-robin (so that both
see the same load on a shared machine), ``read_mesh`` against
``trimesh.load(path, process=False, force="mesh")`` on the same file, and
for OBJ also the line-by-line reader ``read_mesh`` falls back to.  A ratio
below 1 means read_mesh is faster.  It also checks that both give the same
vertices and, where trimesh keeps the file's order (all-triangle files),
the same triangles; for STL, which stores corners per facet, that both
give the same corners per triangle (``points[triangles]``).
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from pathlib import Path

import numpy as np
import trimesh

sys.path.insert(0, str(Path(__file__).resolve().parent))

from _timing import interleaved
from geoml_math.adapters._files import (
    read_mesh,
    write_mesh,
)
from geoml_math.adapters._obj import _obj_general


def sheet(faces: int):
    """A wavy sheet of about ``faces`` triangles, and its cells as quads."""
    n = int(np.sqrt(faces / 2)) + 1
    x, y = np.meshgrid(np.arange(n, dtype=float), np.arange(n, dtype=float))
    z = 10 * np.sin(x / 17) * np.cos(y / 23)
    rng = np.random.default_rng(0)
    jitter = rng.random((n * n, 3)) * 1e-3
    pts = np.column_stack([5.9e5 + x.ravel(), 6.6e6 + y.ravel(), 100 + z.ravel()])
    pts = pts + jitter
    idx = np.arange(n * n).reshape(n, n)
    a, b = idx[:-1, :-1].ravel(), idx[:-1, 1:].ravel()
    c, d = idx[1:, 1:].ravel(), idx[1:, :-1].ravel()
    tri = np.column_stack([a, b, c, a, c, d]).reshape(-1, 3)
    quads = np.column_stack([a, b, c, d])
    return pts, tri, quads


def _lines(prefix, rows, fmt):
    return "".join(prefix + fmt % tuple(r) + "\n" for r in rows.tolist())


def write_files(directory: Path, faces: int) -> dict[str, Path]:
    pts, tri, quads = sheet(faces)
    out = {}
    out["plain.obj"] = write_mesh(directory / "plain.obj", pts, tri)
    normals = np.tile([0.0, 0.0, 1.0], (len(pts) // 100 + 1, 1))
    nn = (tri // 100) + 1
    with open(directory / "blender.obj", "w") as f:
        f.write("# Blender v2.79 OBJ File\n# www.blender.org\nmtllib sheet.mtl\n")
        f.write("o Sheet\n")
        f.write(_lines("v ", pts, "%r %r %r"))
        f.write(_lines("vn ", normals, "%.4f %.4f %.4f"))
        f.write("usemtl rock\ns off\n")
        corners = np.column_stack([tri[:, 0] + 1, nn[:, 0], tri[:, 1] + 1, nn[:, 1],
                                   tri[:, 2] + 1, nn[:, 2]])  # fmt: skip
        f.write(_lines("f ", corners, "%d//%d %d//%d %d//%d"))
    out["blender.obj"] = directory / "blender.obj"
    out["mesh.ply"] = write_mesh(directory / "mesh.ply", pts, tri)
    colours = (np.arange(len(pts))[:, None] * [1, 7, 13]) % 256
    with open(directory / "ascii.ply", "w") as f:
        f.write(
            "ply\nformat ascii 1.0\ncomment sheet\n"
            f"element vertex {len(pts)}\nproperty float x\nproperty float y\n"
            "property float z\nproperty uchar red\nproperty uchar green\n"
            f"property uchar blue\nelement face {len(tri)}\n"
            "property list uchar int vertex_indices\nend_header\n"
        )
        f.write(_lines("", np.column_stack([pts, colours]), "%r %r %r %d %d %d"))
        f.write(_lines("3 ", tri, "%d %d %d"))
    out["ascii.ply"] = directory / "ascii.ply"
    out["mesh.off"] = write_mesh(directory / "mesh.off", pts, tri)
    # quads, every tenth split into two triangles next to each other
    split = np.arange(len(quads)) % 10 == 0
    polygons = []
    for q, s in zip(quads.tolist(), split.tolist()):
        polygons += [q[:3], [q[0], q[2], q[3]]] if s else [q]
    n_faces = len(polygons)
    faces = "".join(f"{len(p)} " + " ".join(map(str, p)) + "\n" for p in polygons)
    with open(directory / "quads.obj", "w") as f:
        f.write(_lines("v ", pts, "%r %r %r"))
        f.writelines("f " + " ".join(str(i + 1) for i in p) + "\n" for p in polygons)
    out["quads.obj"] = directory / "quads.obj"
    with open(directory / "messy.obj", "w") as f:
        f.writelines(
            f"v {x!r} {y!r} {z!r}" + (" 0.5 0.25 1.0\n" if k % 2 else "\n")
            for k, (x, y, z) in enumerate(pts.tolist())
        )
        f.writelines(
            f"f {a} {b} \\\n {c}\n" if k % 7 == 0 else f"f {a} {b} {c}\n"
            for k, (a, b, c) in enumerate((tri + 1).tolist())
        )
    out["messy.obj"] = directory / "messy.obj"
    body = _lines("", pts, "%r %r %r") + faces
    with open(directory / "quads.off", "w") as f:
        f.write(f"OFF\n{len(pts)} {n_faces} 0\n" + body)
    out["quads.off"] = directory / "quads.off"
    with open(directory / "quads.ply", "w") as f:
        f.write(
            "ply\nformat ascii 1.0\n"
            f"element vertex {len(pts)}\nproperty double x\nproperty double y\n"
            f"property double z\nelement face {n_faces}\n"
            "property list uchar int vertex_indices\nend_header\n" + body
        )
    out["quads.ply"] = directory / "quads.ply"
    single = pts.astype(np.float32).astype(np.float64)
    out["binary.stl"] = write_mesh(directory / "binary.stl", single, tri)
    out["ascii.stl"] = write_mesh(directory / "ascii.stl", pts, tri)
    assert out["binary.stl"].stat().st_size == 84 + 50 * len(tri)
    out["cad.stl"] = _cad_stl(directory / "cad.stl", pts - pts.min(axis=0), tri)
    return out


def _cad_stl(path: Path, pts, tri) -> Path:
    """An ASCII STL as CAD exporters write it: ``%e``, upper case, CRLF."""
    facet = (
        "  FACET NORMAL %e %e %e\r\n    OUTER LOOP\r\n"
        + "      VERTEX %e %e %e\r\n" * 3
        + "    ENDLOOP\r\n  ENDFACET\r\n"
    )
    normals = np.tile([0.0, 0.0, 1.0], (len(tri), 1))
    rows = np.column_stack([normals, pts[tri].reshape(-1, 9)])
    with open(path, "w", newline="") as f:
        f.write("SOLID sheet\r\n")
        f.writelines(facet % tuple(r) for r in rows.tolist())
        f.write("ENDSOLID sheet\r\n")
    return path


def trimesh_read(path: Path):
    try:
        mesh = trimesh.load(str(path), process=False, force="mesh")
    except ValueError:  # trimesh cannot read every file read_mesh reads
        return None
    return np.asarray(mesh.vertices), np.asarray(mesh.faces)


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--faces", type=int, default=600_000)
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--only", default="", help="time only names holding this")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as tmp:
        files = write_files(Path(tmp), args.faces)
        print(
            f"{'file':<12} {'MB':>6} {'faces':>8} {'read_mesh s':>11} "
            f"{'trimesh s':>9} {'ratio':>6} {'general s':>9} {'same':>5}"
        )
        for name, path in files.items():
            if args.only not in name:
                continue
            fns = [lambda p=path: read_mesh(p), lambda p=path: trimesh_read(p)]
            if name.endswith(".obj"):
                data = path.read_bytes()
                fns.append(lambda p=path, d=data: _obj_general(p, d))
            wall, _, out = interleaved(fns, args.repeat)
            (pts, tri), theirs = out[0], out[1]
            same = theirs is not None and np.array_equal(pts, theirs[0])
            if name.endswith(".stl"):  # corners per facet, however stored
                same = theirs is not None and np.array_equal(
                    pts[tri], theirs[0][theirs[1]]
                )
            elif "quads" not in name:
                same = same and np.array_equal(tri, theirs[1])
            if len(out) > 2:
                same = same and all(
                    np.array_equal(x, y) for x, y in zip(out[0], out[2])
                )
            general = f"{wall[2]:9.3f}" if len(wall) > 2 else f"{'':>9}"
            print(
                f"{name:<12} {path.stat().st_size / 1e6:6.1f} {len(tri):8d} "
                f"{wall[0]:11.3f} {wall[1]:9.3f} {wall[0] / wall[1]:6.2f} "
                f"{general} {str(same):>5}"
            )


if __name__ == "__main__":
    main()
