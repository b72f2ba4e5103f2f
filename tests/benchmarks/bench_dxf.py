"""Reading and checking a large 3DFACE DXF, and the CLI's start-up time.

    .venv/bin/python tests/benchmarks/bench_dxf.py [--faces 1000000] [--repeat 3]

Writes a sheet of about ``--faces`` triangles as 3DFACE entities (an R12
ENTITIES-only file, as mine software exports them) into a temporary
directory, then times, as medians of ``--repeat`` runs:

* ezdxf parsing (``ezdxf.read`` on the bytes, what ``read_dxf`` uses; it
  falls back to ``ezdxf.recover`` only for a broken file),
* reading the entities into arrays (the rest of ``read_dxf``),
* the geometry of ``geoml-math check`` (``surface_report``), against trimesh
  doing the same counts on the same arrays (``Trimesh(process=False)`` then
  ``merge_vertices``, ``is_watertight``, ``is_winding_consistent``,
  ``body_count``, ``area``, ``volume``; it pays its own conversion),
* the whole ``geoml-math check`` in a fresh process on the large file and
  on ``fixtures/real/shafts_small.dxf`` (start-up included), next to a bare
  ``python -c pass`` and ``import numpy``.
"""

from __future__ import annotations

import argparse
import resource
import statistics
import subprocess
import sys
import tempfile
import time
from pathlib import Path

import numpy as np

ROOT = Path(__file__).resolve().parents[2]


def write_3dface_sheet(path: Path, faces: int) -> int:
    """A wavy sheet of about ``faces`` triangles at mine-grid coordinates."""
    n = int(np.sqrt(faces / 2)) + 1
    x, y = np.meshgrid(np.arange(n, dtype=float), np.arange(n, dtype=float))
    z = 10 * np.sin(x / 17) * np.cos(y / 23)
    pts = np.column_stack([5.9e5 + x.ravel(), 6.6e6 + y.ravel(), 100 + z.ravel()])
    idx = np.arange(n * n).reshape(n, n)
    a, b = idx[:-1, :-1].ravel(), idx[:-1, 1:].ravel()
    c, d = idx[1:, 1:].ravel(), idx[1:, :-1].ravel()
    tri = np.concatenate([np.column_stack([a, b, c]), np.column_stack([a, c, d])])
    tri = tri[:faces]
    corners = pts[tri[:, [0, 1, 2, 2]]].reshape(len(tri), 12)
    template = "  0\n3DFACE\n  8\nsheet\n" + "".join(
        f" {10 + k}\n%.6f\n {20 + k}\n%.6f\n {30 + k}\n%.6f\n" for k in range(4)
    )
    with open(path, "w") as out:
        out.write("  0\nSECTION\n  2\nENTITIES\n")
        chunk = 100_000
        for s in range(0, len(corners), chunk):
            out.write(_format(corners[s : s + chunk], template))
        out.write("  0\nENDSEC\n  0\nEOF\n")
    return len(tri)


def _format(block: np.ndarray, template: str) -> str:
    return "".join(template % tuple(row) for row in block.tolist())


def _cpu() -> float:
    """CPU seconds of this process and its finished children."""
    me = resource.getrusage(resource.RUSAGE_SELF)
    kids = resource.getrusage(resource.RUSAGE_CHILDREN)
    return me.ru_utime + me.ru_stime + kids.ru_utime + kids.ru_stime


def median_time(fn, repeat: int):
    """Median wall and CPU seconds of ``repeat`` calls, and the last result.

    The machine is shared, so CPU time (which other processes do not inflate
    much) is printed beside wall time.
    """
    walls, cpus, result = [], [], None
    for _ in range(repeat):
        c, t = _cpu(), time.perf_counter()
        result = fn()
        walls.append(time.perf_counter() - t)
        cpus.append(_cpu() - c)
    return (statistics.median(walls), statistics.median(cpus)), result


def trimesh_report(points, triangles):
    import trimesh

    m = trimesh.Trimesh(points, triangles, process=False)
    m.merge_vertices()
    return (
        m.is_watertight,
        m.is_winding_consistent,
        m.body_count,
        m.area,
        m.volume,
    )


def cli_time(args, repeat):
    cmd = [str(ROOT / ".venv" / "bin" / "geoml-math"), *args]
    if not Path(cmd[0]).exists():
        cmd = [sys.executable, "-m", "geoml_math.cli", *args]
    return median_time(lambda: subprocess.run(cmd, capture_output=True), repeat)[0]


def python_time(code, repeat):
    return median_time(
        lambda: subprocess.run([sys.executable, "-c", code], capture_output=True),
        repeat,
    )[0]


def main():
    parser = argparse.ArgumentParser()
    parser.add_argument("--faces", type=int, default=1_000_000)
    parser.add_argument("--repeat", type=int, default=3)
    opts = parser.parse_args()

    import trimesh  # noqa: F401  (imported before its peer run is timed)
    from geoml_math.adapters import _dxf, _dxf_raw

    from geoml_math._report import surface_report

    with tempfile.TemporaryDirectory() as tmp:
        path = Path(tmp) / "sheet.dxf"
        t = time.perf_counter()
        m = write_3dface_sheet(path, opts.faces)
        size = path.stat().st_size
        print(
            f"wrote {m} 3DFACE ({size / 1e6:.0f} MB) in {time.perf_counter() - t:.1f} s"
        )
        content = path.read_bytes()

        t_parse, _ = median_time(
            lambda: _dxf_raw.parse_dxf(path, content, False, None), opts.repeat
        )
        t_read, mesh = median_time(lambda: _dxf.read_dxf(path), opts.repeat)
        t_geom, report = median_time(
            lambda: surface_report(mesh.points, mesh.triangles), opts.repeat
        )
        t_trimesh, _ = median_time(
            lambda: trimesh_report(mesh.points, mesh.triangles), opts.repeat
        )
        t_cli_big = cli_time(["check", "-q", str(path)], 1)
    t_cli_small = cli_time(
        ["check", "-q", str(ROOT / "fixtures" / "real" / "shafts_small.dxf")],
        max(opts.repeat, 5),
    )
    t_python = python_time("pass", 5)
    t_numpy = python_time("import numpy", 5)
    t_imports = python_time("import geoml_math.geometry, ezdxf", 5)

    total = t_read[1] + t_geom[1]
    print(f"\n{m} triangles, medians of {opts.repeat} runs (seconds: wall, CPU)")
    rows = [
        ("ezdxf parsing (ezdxf.read)", t_parse),
        (
            "entities -> arrays (rest of read_dxf)",
            (t_read[0] - t_parse[0], t_read[1] - t_parse[1]),
        ),
        ("read_dxf total", t_read),
        ("geometry: surface_report", t_geom),
        ("trimesh, same counts (peer)", t_trimesh),
        ("geoml-math check, fresh process", t_cli_big),
    ]
    for name, (wall, cpu) in rows:
        print(f"  {name:<40}{wall:>9.2f}{cpu:>9.2f}")
    share = 100 * t_geom[1] / total
    print(f"  geometry share of read + check (CPU):  {share:>8.1f} %")
    print(f"  surface_report / trimesh (CPU):        {t_geom[1] / t_trimesh[1]:>9.2f}")
    print("\nstart-up (fresh process, medians of 5; wall, CPU)")
    for name, value in [
        ("geoml-math check shafts_small.dxf", t_cli_small),
        ("python -c pass", t_python),
        ("python -c 'import numpy'", t_numpy),
        ("python -c 'import geoml_math.geometry, ezdxf'", t_imports),
    ]:
        print(f"  {name:<46}{value[0]:>7.2f}{value[1]:>7.2f}")
    peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1e6  # kB -> GB
    print(
        f"\nreport: {report['triangles']} triangles, {report['open_edges']} "
        f"open edges; peak memory of this process {peak:.1f} GB"
    )


if __name__ == "__main__":
    main()
