"""``geoml-math check`` and ``clean`` end to end on a large 3DFACE DXF.

    .venv/bin/python tests/benchmarks/bench_cli.py [--faces 1000000]
        [--repeat 3] [--before-repeat 1] [--no-before] [--no-after] [--profile]

Writes a wavy sheet of ``--faces`` triangles at mine-grid coordinates as a
3DFACE DXF with ``write_dxf`` (into /tmp, kept for the next run), then times
in this process, as medians of CPU seconds (and wall), round-robin:

* ``check``: ``geoml_math.cli.main(["check", "-q", FILE])`` (read, then
  validate of the file and of each layer);
* ``clean``: ``main(["clean", "-q", FILE, "-o", OUT])`` (read, validate,
  repair, validate again, write);
* the same two "before": the file read through ezdxf (``read_dxf``'s fast
  reader made to decline, as it does for a file it does not handle), and for
  ``clean`` the output also written through ezdxf entity by entity (what
  ``write_dxf`` did before its text writer), so the old ~124 s and ~149 s
  are measured again beside the new on the same load;
* the phases of ``validate`` at this size (``progress`` timestamps), and
  with ``--profile`` the top of a cProfile of ``check``.

Targets (issue 15): check at least 6x, clean at least 4x faster than before.
"""

from __future__ import annotations

import argparse
import cProfile
import io
import pstats
import sys
import tempfile
import time
from contextlib import contextmanager
from pathlib import Path
from unittest import mock

sys.path.insert(0, str(Path(__file__).resolve().parent))
from _timing import interleaved
from bench_dxf import sheet


def make_file(faces: int, where: Path) -> Path:
    from geoml_math.adapters import write_dxf

    path = where / f"bench_cli_3dface_{faces}.dxf"
    if not path.exists():
        pts, tri, _ = sheet(faces)
        write_dxf(path, pts, tri, entity="3dface", layers="sheet")
    return path


@contextmanager
def ezdxf_path():
    """read_dxf through ezdxf (its fast reader declines) and write_dxf
    through ezdxf's entities and ``saveas``, as before issue 15."""
    import geoml_math.adapters._dxf as dxf

    def ezdxf_write(path, points, triangles, *, layers="0", dxfversion="R2013",
                    **_):  # fmt: skip
        import ezdxf

        doc = ezdxf.new(dxfversion)
        msp = doc.modelspace()
        names = [layers] * len(triangles) if isinstance(layers, str) else layers
        for name, (a, b, c) in zip(names, points[triangles].tolist()):
            msp.add_3dface([a, b, c, c], dxfattribs={"layer": str(name)})
        doc.saveas(path)
        return Path(path)

    with (
        mock.patch.object(dxf, "read_tags", lambda *a, **k: None),
        mock.patch.object(dxf, "write_dxf", ezdxf_write),
    ):
        yield


def run(argv):
    from geoml_math.cli import main

    code = main(argv)
    assert code in (0, 1), (argv, code)
    return code


def phases(path: Path) -> list[tuple[str, float]]:
    """CPU seconds of each phase of validate on the file's arrays."""
    from geoml_math._loading import load_surface
    from geoml_math.validate import validate

    loaded = load_surface(path)
    marks = []
    validate(
        loaded.points,
        loaded.triangles,
        progress=lambda phase, done, total: marks.append(
            (phase, done, time.process_time())
        ),
    )
    return [(p, marks[i + 1][2] - t) for i, (p, _, t) in enumerate(marks[:-1])]


def main_(argv=None) -> None:
    ap = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    ap.add_argument("--faces", type=float, default=1e6)
    ap.add_argument("--repeat", type=int, default=3)
    ap.add_argument("--before-repeat", type=int, default=1)
    ap.add_argument("--no-before", action="store_true")
    ap.add_argument("--no-after", action="store_true")
    ap.add_argument("--profile", action="store_true")
    args = ap.parse_args(argv)
    where = Path(tempfile.gettempdir())
    path = make_file(int(args.faces), where)
    out = where / "bench_cli_clean_out.dxf"
    print(f"{path.name}: {path.stat().st_size / 1e6:.0f} MB")

    check = ["check", "-q", str(path)]
    clean = ["clean", "-q", str(path), "-o", str(out)]
    cpu = [None, None]
    if not args.no_after:
        wall, cpu, _ = interleaved(
            [lambda: run(check), lambda: run(clean)], args.repeat
        )
        print(f"check: {cpu[0]:7.2f} s CPU ({wall[0]:.2f} wall)")
        print(f"clean: {cpu[1]:7.2f} s CPU ({wall[1]:.2f} wall)", flush=True)
    if not args.no_before:
        for name, argv, target in (("check", check, 6), ("clean", clean, 4)):
            with ezdxf_path():  # each printed as soon as it is measured
                once = [lambda a=argv: run(a)]
                bwall, bcpu, _ = interleaved(once, args.before_repeat)
            ratio = f": {bcpu[0] / cpu[name == 'clean']:.1f}x" if cpu[0] else ""
            print(f"{name} before: {bcpu[0]:7.2f} s CPU ({bwall[0]:.2f} wall)"
                  f"{ratio} (target {target}x)", flush=True)  # fmt: skip
    print("validate phases (CPU s):")
    for name, seconds in phases(path):
        print(f"  {name:<14} {seconds:6.2f}")
    if args.profile:
        prof = cProfile.Profile()
        prof.runcall(run, check)
        text = io.StringIO()
        pstats.Stats(prof, stream=text).sort_stats("cumulative").print_stats(30)
        print(text.getvalue())


if __name__ == "__main__":
    main_()
