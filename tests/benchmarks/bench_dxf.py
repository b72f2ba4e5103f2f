"""Reading and writing large mesh DXF files: ours beside ezdxf, in one run.

    .venv/bin/python tests/benchmarks/bench_dxf.py [--faces 200000 1000000]
        [--kinds 3dface mesh polyface insert] [--repeat 3] [--ezdxf-repeat 1]
        [--no-memory] [--check] [--memory-only]

For each size, writes a wavy sheet of that many triangles at mine-grid
coordinates into /tmp (3DFACE as an R12 ENTITIES-only file, as mine software
exports them; MESH and POLYFACE through ``write_dxf``, R2013, POLYFACE one
entity per band of rows since a POLYFACE holds at most 32767 vertices;
INSERT: an R2000 file whose sixth of the sheet, as 3DFACEs in a block with a
base point, is inserted six times: a rotated 2 x 2 MINSERT grid and a
scaled, tilted block of two nested INSERTs), then times, as medians (wall
and CPU seconds, round-robin on the shared machine):

* reading: ``ezdxf.readfile``; ezdxf's ``iterdxf.modelspace`` collecting the
  same coordinates (for INSERT, ``read_dxf``'s ezdxf path instead: readfile
  and the expansion through ``virtual_entities``); trimesh's DXF loading
  (``trimesh.load``) where it applies (it reads 2D paths only, so it gives
  no mesh: timed for the record on 3DFACE); ``read_dxf`` (the fast path; it
  must not have declined);
* writing the same triangles: ezdxf entity by entity then ``saveas`` (what
  ``write_dxf`` did before), and ``write_dxf``;
* the peak resident memory of a fresh process that reads the file, less
  that of one that only imports, beside the returned arrays' bytes;
* with ``--check``, ``geoml-math check`` in a fresh process on the 3DFACE file;
* with ``--memory-only``, the peak memory of reading alone (no timing), the
  files written by ``write_dxf`` (3DFACE as R12): for 1e7 faces, say.
"""

from __future__ import annotations

import argparse
import resource
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _timing import interleaved

ROOT = Path(__file__).resolve().parents[2]


def sheet(faces: int):
    """A wavy sheet of ``faces`` triangles: points, triangles, row of each."""
    n = int(np.sqrt(faces / 2)) + 2
    x, y = np.meshgrid(np.arange(n, dtype=float), np.arange(n, dtype=float))
    z = 10 * np.sin(x / 17) * np.cos(y / 23)
    pts = np.column_stack([5.9e5 + x.ravel(), 6.6e6 + y.ravel(), 100 + z.ravel()])
    pts += np.random.default_rng(0).uniform(0, 1e-3, pts.shape)  # 17 digits
    idx = np.arange(n * n).reshape(n, n)
    a, b = idx[:-1, :-1].ravel(), idx[:-1, 1:].ravel()
    c, d = idx[1:, 1:].ravel(), idx[1:, :-1].ravel()
    tri = np.stack([np.column_stack([a, b, c]), np.column_stack([a, c, d])], 1)
    tri = tri.reshape(-1, 3)[:faces]
    return pts, tri, tri[:, 0] // n


def write_3dface_r12(path: Path, pts, tri) -> None:
    """An ENTITIES-only R12 file of 3DFACEs, codes padded, "%.6f" values."""
    corners = pts[tri[:, [0, 1, 2, 2]]].reshape(len(tri), 12)
    template = "  0\n3DFACE\n  8\nsheet\n" + "".join(
        f" {10 + k}\n%.6f\n {20 + k}\n%.6f\n {30 + k}\n%.6f\n" for k in range(4)
    )
    with open(path, "w") as out:
        out.write("  0\nSECTION\n  2\nENTITIES\n")
        for s in range(0, len(corners), 100_000):
            block = corners[s : s + 100_000].tolist()
            out.write("".join(template % tuple(row) for row in block))
        out.write("  0\nENDSEC\n  0\nEOF\n")


def write_inserts(path: Path, faces: int) -> None:
    """A sixth of the sheet as 3DFACEs in block TILE (base point 5.9e5,
    6.6e6, 100), inserted six times: a 2 x 2 MINSERT grid rotated 30
    degrees, and block PAIR (TILE twice, once rotated) scaled 1.5 and
    tilted."""
    import ezdxf

    pts, tri, _ = sheet(faces // 6)
    doc = ezdxf.new("R2000")
    tile = doc.blocks.new("TILE", base_point=(5.9e5, 6.6e6, 100.0))
    for a, b, c in pts[tri].tolist():
        tile.add_3dface([a, b, c, c], dxfattribs={"layer": "sheet"})
    pair = doc.blocks.new("PAIR")
    pair.add_blockref("TILE", (0.0, 0.0, 0.0))
    pair.add_blockref("TILE", (2000.0, 0.0, 0.0), dxfattribs={"rotation": 90.0})
    msp = doc.modelspace()
    grid = msp.add_blockref("TILE", (5.9e5, 6.6e6, 0.0), dxfattribs={"rotation": 30})
    grid.grid(size=(2, 2), spacing=(1500.0, 1500.0))
    msp.add_blockref(
        "PAIR",
        (5.95e5, 6.61e6, 50.0),
        dxfattribs={"xscale": 1.5, "yscale": 1.5, "zscale": 1.5},
    ).dxf.extrusion = (0.0, 0.6, 0.8)
    doc.saveas(path)


def make_file(kind: str, faces: int, where: Path, ours: bool = False) -> Path:
    from geoml_math.adapters._dxf import write_dxf

    path = where / f"sheet_{kind}_{faces}.dxf"
    if path.exists():
        return path
    if kind == "insert":
        write_inserts(path, faces)
        return path
    pts, tri, row = sheet(faces)
    if kind == "3dface" and ours:
        write_dxf(path, pts, tri, layers="sheet", dxfversion="R12")
    elif kind == "3dface":
        write_3dface_r12(path, pts, tri)
    elif kind == "mesh":
        write_dxf(path, pts, tri, entity="mesh", layers="sheet")
    else:
        # as many rows per POLYFACE as keep its vertices under 32767
        band = row // max(1, 32767 // (int(np.sqrt(faces / 2)) + 2) - 1)
        layers = np.char.add("band", band.astype(str))
        write_dxf(path, pts, tri, entity="polyface", layers=layers)
    return path


def ezdxf_path(path: Path):
    """``read_dxf`` with its fast path declining: ezdxf reads and expands."""
    from geoml_math.adapters import _dxf

    real = _dxf.read_tags
    _dxf.read_tags = lambda *a, **k: None
    try:
        return _dxf.read_dxf(path)
    finally:
        _dxf.read_tags = real


def ezdxf_iter(path: Path) -> int:
    from ezdxf.addons import iterdxf

    n = 0
    for e in iterdxf.modelspace(path):
        kind = e.dxftype()
        if kind == "3DFACE":
            n += len([e.dxf.vtx0, e.dxf.vtx1, e.dxf.vtx2, e.dxf.vtx3])
        elif kind in ("MESH", "VERTEX"):
            n += 1
    return n


def ezdxf_write(path: Path, pts, tri, kind: str) -> None:
    """ezdxf entity by entity, then saveas: write_dxf's way until now."""
    import ezdxf

    doc = ezdxf.new("R2013")
    msp = doc.modelspace()
    if kind == "3dface":
        for a, b, c in pts[tri].tolist():
            msp.add_3dface([a, b, c, c])
    elif kind == "mesh":
        mesh = msp.add_mesh()
        with mesh.edit_data() as data:
            data.vertices = pts.tolist()
            data.faces = tri.tolist()
    else:
        for s in range(0, len(tri), 30000):
            part = tri[s : s + 30000]
            used, local = np.unique(part, return_inverse=True)
            pf = msp.add_polyface()
            pf.append_faces(pts[used][local.reshape(-1, 3)].tolist())
    doc.saveas(path)


_HWM = (
    "\nhwm = next(int(line.split()[1]) for line in open('/proc/self/status')"
    " if line.startswith('VmHWM'))"
)


def peak_memory(path: Path) -> tuple[float, float, int]:
    """Peak RSS (MB, the kernel's VmHWM: ru_maxrss survives exec) of a fresh
    process reading ``path``, of one that only imports, and the bytes of the
    arrays read_dxf returned."""
    imports = "from geoml_math.adapters._dxf import read_dxf"
    code = (
        f"{imports}\nm = read_dxf({str(path)!r})\n"
        "n = sum(a.nbytes for a in (m.points, m.triangles, m.triangle_face,"
        " m.layers, m.entity_types, m.handles, m.faces.indices, m.faces.offsets))"
        f"{_HWM}\nprint(n, hwm)"
    )
    base = f"{imports}{_HWM}\nprint(0, hwm)"
    runs = []
    for c in (code, base):
        out = subprocess.run([sys.executable, "-c", c], capture_output=True, text=True)
        nbytes, kb = out.stdout.split()
        runs.append((int(nbytes), int(kb) / 1e3))
    return runs[0][1], runs[1][1], runs[0][0]


def _row(name, wall, cpu, ref=None):
    ratio = f"{ref / cpu:8.1f}x" if ref and cpu else "        "
    print(f"  {name:<34}{wall:>9.2f}{cpu:>9.2f}{ratio}")


def _memory(path: Path, mb: float) -> None:
    peak, base, nbytes = peak_memory(path)
    print(
        f"  memory: read peak {peak:.0f} MB, imports alone {base:.0f} MB: "
        f"{peak - base:.0f} MB for {nbytes / 1e6:.0f} MB of arrays "
        f"({(peak - base) / (nbytes / 1e6):.1f}x; file {mb:.0f} MB)"
    )


def bench_size(kind, faces, where, opts):
    import ezdxf
    from geoml_math.adapters import _dxf

    path = make_file(kind, faces, where)
    mb = path.stat().st_size / 1e6
    print(f"\n{kind.upper()} {faces} faces, {mb:.0f} MB: read (wall, CPU s; vs ezdxf)")
    calls = []
    real = _dxf.read_tags

    def spy(*a, **k):
        out = real(*a, **k)
        calls.append(out is not None)
        return out

    _dxf.read_tags = spy
    try:
        (ours_w,), (ours_c,), (mesh,) = interleaved(
            [lambda: _dxf.read_dxf(path)], opts.repeat
        )
    finally:
        _dxf.read_tags = real
    assert all(calls), "the fast path declined"
    peers = [("ezdxf.readfile", lambda: ezdxf.readfile(path))]
    if kind in opts.ours_only:
        peers = []
    elif kind == "insert":
        peers.append(("read_dxf, its ezdxf path", lambda: ezdxf_path(path)))
    else:
        peers.append(("ezdxf iterdxf.modelspace", lambda: ezdxf_iter(path)))
    if kind == "3dface" and peers:
        import trimesh

        peers.append(("trimesh.load (2D paths: no mesh)", lambda: trimesh.load(path)))
    walls, cpus, _ = interleaved([fn for _, fn in peers], opts.ezdxf_repeat)
    ref = cpus[0] if peers else None
    for (name, _), w, c in zip(peers, walls, cpus):
        _row(name, w, c, ref)
    _row("read_dxf (fast path)", ours_w, ours_c, ref)
    if kind == "insert":  # no INSERT writer: read only
        if not opts.no_memory:
            _memory(path, mb)
        return {"read": (ours_c, ref), "write": (None, None)}
    pts, tri = mesh.points, mesh.triangles
    if kind == "3dface":  # write the sheet itself, not its unwelded corners
        pts, tri, _ = sheet(faces)
    out = where / "out.dxf"
    w_ez = c_ez = None
    if peers:
        (w_ez,), (c_ez,), _ = interleaved(
            [lambda: ezdxf_write(out, pts, tri, kind)], opts.ezdxf_repeat
        )
    (w_us,), (c_us,), _ = interleaved(
        [
            lambda: _dxf.write_dxf(
                out, pts, tri, entity=kind, layers=mesh.layers[mesh.triangle_face]
            )
        ],
        opts.repeat,
    )
    print("  write")
    if peers:
        _row("ezdxf entities + saveas", w_ez, c_ez, c_ez)
    _row("write_dxf", w_us, c_us, c_ez)
    result = {"read": (ours_c, ref), "write": (c_us, c_ez)}
    if not opts.no_memory:
        _memory(path, mb)
    if opts.check and kind == "3dface":
        cmd = [str(ROOT / ".venv" / "bin" / "geoml-math"), "check", "-q", str(path)]
        t = time.perf_counter()
        subprocess.run(cmd, capture_output=True)
        print(f"  geoml-math check, fresh process: {time.perf_counter() - t:.1f} s")
    return result


def memory_only(opts, where: Path) -> None:
    """Peak memory of a read beside the arrays returned, files by write_dxf."""
    for faces in opts.faces:
        for kind in opts.kinds:
            path = make_file(kind, faces, where, ours=True)
            mb = path.stat().st_size / 1e6
            peak, base, nbytes = peak_memory(path)
            print(
                f"{kind:<9}{faces:>9}: read peak {peak:.0f} MB, imports {base:.0f}"
                f" MB: {peak - base:.0f} MB for {nbytes / 1e6:.0f} MB of arrays "
                f"({(peak - base) / (nbytes / 1e6):.1f}x; file {mb:.0f} MB)",
                flush=True,
            )
            path.unlink()


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--faces", type=int, nargs="+", default=[200_000, 1_000_000])
    parser.add_argument(
        "--kinds", nargs="+", default=["3dface", "mesh", "polyface", "insert"]
    )
    parser.add_argument("--repeat", type=int, default=3)
    parser.add_argument("--ezdxf-repeat", type=int, default=1)
    parser.add_argument("--no-memory", action="store_true")
    parser.add_argument("--check", action="store_true")
    parser.add_argument("--memory-only", action="store_true")
    parser.add_argument(
        "--ours-only", nargs="*", default=[], help="kinds timed without peers"
    )
    parser.add_argument("--dir", default=None, help="where the files go (/tmp)")
    opts = parser.parse_args()
    with tempfile.TemporaryDirectory(dir=opts.dir) as tmp:
        where = Path(tmp)
        results = {}
        if opts.memory_only:
            return memory_only(opts, where)
        for faces in opts.faces:
            for kind in opts.kinds:
                results[kind, faces] = bench_size(kind, faces, where, opts)
                for p in where.glob("sheet_*"):
                    p.unlink()
        print("\nsummary (CPU seconds, ours vs ezdxf)")
        for (kind, faces), r in results.items():
            (rc, re_), (wc, we) = r["read"], r["write"]
            vs_r = f"({re_ / rc:5.1f}x)" if re_ else "(  n/a )"
            vs_w = f"({we / wc:5.1f}x)" if we else "(  n/a )"
            print(f"  {kind:<9}{faces:>9}  read {rc:6.2f} {vs_r}", end="")
            print(f"  write {wc:6.2f} {vs_w}" if wc is not None else "")
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1e6
    print(f"peak memory of this process {peak:.1f} GB")


if __name__ == "__main__":
    main()
