"""The ``geoml-math`` command: check, clean and compare wireframes.

::

    geoml-math check FILE... [--json] [--layer NAME] [--require-closed]
    geoml-math clean IN -o OUT [--min-area A] [--min-triangles N] [--format F]
    geoml-math compare NEW REFERENCE --tolerance T [--json]

Files are DXF (3DFACE, MESH, POLYFACE, POLYMESH entities), OBJ, PLY, STL or
OFF, told apart by their suffix.  Exit status: 0 when nothing was found
(check: no defect; clean: written; compare: within tolerance), 1 when
defects were found or the surfaces differ beyond the tolerance, 2 on an
error (a file that cannot be read, a bad argument).

:func:`main` takes the argument list and returns the exit status, so it can
be called from Python as well as from the shell.  The argument parser lives
in :mod:`geoml_math._cli_parser`, the text the commands print in
:mod:`geoml_math._cli_table`.
"""

from __future__ import annotations

import json
import os
import sys
import time
from pathlib import Path

import numpy as np

from geoml_math._cli_parser import PRECISION_RANGE, build_parser  # noqa: F401 (cli's name)
from geoml_math._cli_table import check_table, print_clean, print_compare

__all__ = ["main"]

EXIT_OK, EXIT_DEFECTS, EXIT_ERROR = 0, 1, 2

# --------------------------------------------------------------------------
# Progress
# --------------------------------------------------------------------------


class _Progress:
    """A progress bar on stderr, shown only once a file takes over a second."""

    #: Files smaller than this are read in well under a second: no bar.
    MIN_BYTES = 1 << 20

    def __init__(
        self, label: str, quiet: bool, stream=None, delay: float = 1.0, size=None
    ):
        self.label = label
        self.quiet = quiet or (size is not None and size < self.MIN_BYTES)
        self.stream = stream if stream is not None else sys.stderr
        self.start = None  # the first report: imports are not the file's time
        self.delay = delay
        self.shown = False
        self.last = 0.0

    @classmethod
    def for_file(cls, path, quiet: bool) -> _Progress:
        try:
            size = Path(path).stat().st_size
        except OSError:
            size = 0
        return cls(str(path), quiet, size=size)

    def __call__(self, stage: str, done: int = 0, total: int = 0) -> None:
        if self.quiet:
            return
        now = time.perf_counter()
        if self.start is None:
            self.start = now
        if now - self.start < self.delay or (self.shown and now - self.last < 0.2):
            return
        self.last, self.shown = now, True
        frac = min(max(done / total, 0.0), 1.0) if total else 0.0
        bar = "#" * int(30 * frac)
        self.stream.write(
            f"\r{self.label}: {stage:<10} [{bar:<30}] {100 * frac:5.1f}% "
            f"{now - self.start:6.1f} s"
        )
        self.stream.flush()

    def done(self) -> None:
        if self.shown and not self.quiet:
            self.stream.write("\r" + " " * 78 + "\r")
            self.stream.flush()


# --------------------------------------------------------------------------
# Reading
# --------------------------------------------------------------------------


class _Loaded:
    """A mesh read from a file, whatever its format."""

    def __init__(self, path, fmt, points, triangles, layers, entities, counts):
        self.path = path
        self.format = fmt
        self.points = points
        self.triangles = triangles
        self.layers = layers  # (m,) str per triangle, or None
        self.entities = entities  # (m,) str per triangle, or None
        self.entity_counts = counts  # {type: {entities, faces}}, or None


def _load(path, *, layers=None, progress=None) -> _Loaded:
    from geoml_math.adapters._files import mesh_format

    path = Path(path)
    fmt = mesh_format(path)
    if fmt == "dxf":
        from geoml_math.adapters._dxf import read_dxf

        mesh = read_dxf(path, layers=layers, progress=progress)
        counts = {}
        for kind in dict.fromkeys(mesh.entity_types.tolist()):  # file order
            mine = mesh.entity_types == kind
            handles = mesh.handles[mine]
            named = np.unique(handles[handles != ""]).size
            counts[kind] = {
                "entities": int(named + (handles == "").sum()),
                "faces": int(mine.sum()),
            }
        return _Loaded(
            path,
            fmt,
            mesh.points,
            mesh.triangles,
            mesh.triangle_layers,
            mesh.triangle_entity_types,
            counts,
        )
    if layers:
        raise ValueError(f"{path}: --layer applies to DXF files only")
    from geoml_math.adapters._files import read_mesh

    points, triangles = read_mesh(path)
    return _Loaded(path, fmt, points, triangles, None, None, None)


def _layer_meshes(loaded: _Loaded):
    """(layer, points, triangles) per layer, vertices compacted, file order."""
    names, first = np.unique(loaded.layers, return_index=True)
    for name in names[np.argsort(first)]:
        tri = loaded.triangles[loaded.layers == name]
        used, local = np.unique(tri, return_inverse=True)
        yield str(name), loaded.points[used], local.reshape(-1, 3)


# --------------------------------------------------------------------------
# check
# --------------------------------------------------------------------------


def _check_one(path, args, progress) -> dict:
    from geoml_math._report import defects, surface_report

    loaded = _load(path, layers=args.layer, progress=progress)
    progress("checking", 0, 1)
    report = surface_report(loaded.points, loaded.triangles, precision=args.precision)
    entry = {
        "file": str(path),
        "format": loaded.format,
        "entities": loaded.entity_counts,
        "report": report,
        "defects": defects(report, require_closed=args.require_closed),
    }
    if loaded.layers is not None:
        entry["layers"] = {}
        for name, pts, tri in _layer_meshes(loaded):
            r = surface_report(pts, tri, precision=args.precision)
            entry["layers"][name] = {
                "report": r,
                "defects": defects(r, require_closed=args.require_closed),
            }
    if getattr(args, "plot", None):
        from geoml_math.plot import plot_defects, save_figure

        progress("drawing", 0, 1)
        figure = plot_defects(
            loaded.points,
            loaded.triangles,
            precision=args.precision,
            title=Path(path).name,
        )
        save_figure(figure, args.plot, source=path)
        entry["plot"] = str(args.plot)
    progress("checking", 1, 1)
    return entry


def _cmd_check(args) -> int:
    entries, failed = [], False
    if args.plot and len(args.files) != 1:
        print("geoml-math check: --plot takes one FILE only", file=sys.stderr)
        return EXIT_ERROR
    for path in args.files:
        progress = _Progress.for_file(path, args.quiet)
        try:
            entry = _check_one(path, args, progress)
        except (OSError, ValueError) as exc:
            progress.done()
            failed = True
            entries.append({"file": str(path), "error": str(exc)})
            if not args.json:
                print(f"{path}: ERROR: {exc}", file=sys.stderr)
            continue
        progress.done()
        entries.append(entry)
        if not args.json:
            print(check_table(entry))
            print()
    found = any(e.get("defects") for e in entries)
    if args.json:
        json.dump({"files": entries, "defects_found": found}, sys.stdout, indent=2)
        sys.stdout.write("\n")
    if failed:
        return EXIT_ERROR
    return EXIT_DEFECTS if found else EXIT_OK


# --------------------------------------------------------------------------
# clean
# --------------------------------------------------------------------------

_READ_TO_WRITE = {"3DFACE": "3dface", "MESH": "mesh", "POLYFACE": "polyface"}


def _cmd_clean(args) -> int:
    from geoml_math._report import clean_surface, defects, surface_report
    from geoml_math.adapters._files import check_not_source, mesh_format

    src, out = Path(args.input), Path(args.output)
    progress = _Progress.for_file(src, args.quiet)
    try:
        check_not_source(out, src)
        out_fmt = mesh_format(out, args.format)
        loaded = _load(src, layers=args.layer, progress=progress)
        progress("cleaning", 0, 1)
        before = surface_report(
            loaded.points, loaded.triangles, precision=args.precision
        )
        pts, tri, kept, steps = clean_surface(
            loaded.points,
            loaded.triangles,
            precision=args.precision,
            orient=not args.no_orient,
            min_area=args.min_area,
            min_triangles=args.min_triangles,
        )
        if tri.shape[0] == 0:
            raise ValueError(
                f"{src}: nothing would be left after cleaning "
                f"({steps}); nothing written"
            )
        after = surface_report(pts, tri, precision=args.precision)
        progress("writing", 0, 1)
        if out_fmt == "dxf":
            from geoml_math.adapters._dxf import write_dxf

            if args.entity:
                entity = args.entity
            elif loaded.entities is not None:
                entity = [
                    _READ_TO_WRITE.get(k, "polyface") for k in loaded.entities[kept]
                ]
            else:
                entity = "3dface"
            layers = loaded.layers[kept] if loaded.layers is not None else "0"
            write_dxf(out, pts, tri, entity=entity, layers=layers, source=src)
        else:
            from geoml_math.adapters._files import write_mesh

            write_mesh(out, pts, tri, format=out_fmt, source=src)
    except (OSError, ValueError) as exc:
        progress.done()
        print(f"geoml-math clean: ERROR: {exc}", file=sys.stderr)
        return EXIT_ERROR
    progress.done()
    if not args.quiet:
        print_clean(src, out, before, after, steps, defects(after))
    return EXIT_OK


# --------------------------------------------------------------------------
# compare
# --------------------------------------------------------------------------


def _cmd_compare(args) -> int:
    from geoml_math._report import compare_surfaces

    try:
        new = _load(args.new, progress=_Progress.for_file(args.new, args.quiet))
        ref = _load(
            args.reference, progress=_Progress.for_file(args.reference, args.quiet)
        )
        result = compare_surfaces(
            (new.points, new.triangles),
            (ref.points, ref.triangles),
            precision=args.precision,
            samples=args.samples,
            seed=args.seed,
        )
    except (OSError, ValueError) as exc:
        print(f"geoml-math compare: ERROR: {exc}", file=sys.stderr)
        return EXIT_ERROR
    beyond = []
    if result["hausdorff"] > args.tolerance:
        beyond.append(
            f"Hausdorff distance {result['hausdorff']:.6g} > tolerance "
            f"{args.tolerance:g}"
        )
    for key, limit, label in (
        ("relative_area_difference", args.area_rtol, "area"),
        ("relative_volume_difference", args.volume_rtol, "volume"),
    ):
        rel = result[key]
        if limit is not None and rel is not None and abs(rel) > limit:
            beyond.append(f"relative {label} difference {rel:.3g} > {limit:g}")
    result["new_file"], result["reference_file"] = str(args.new), str(args.reference)
    result["tolerance"] = args.tolerance
    result["within_tolerance"] = not beyond
    result["beyond"] = beyond
    if args.json:
        json.dump(result, sys.stdout, indent=2)
        sys.stdout.write("\n")
    else:
        print_compare(args, result)
    return EXIT_DEFECTS if beyond else EXIT_OK


# --------------------------------------------------------------------------
# main
# --------------------------------------------------------------------------


def main(argv=None) -> int:
    """Run ``geoml-math`` with ``argv`` (default ``sys.argv[1:]``).

    Returns
    -------
    status : int
        0 nothing found, 1 defects found or beyond tolerance, 2 error: a
        file that cannot be read, a bad argument, or an internal error (its
        traceback printed on stderr).
    """
    parser = build_parser()
    try:
        args = parser.parse_args(argv)
    except SystemExit as exc:  # --help, or a usage error (status 2)
        return int(exc.code or 0)
    handler = {"check": _cmd_check, "clean": _cmd_clean, "compare": _cmd_compare}
    try:
        return handler[args.command](args)
    except BrokenPipeError:  # e.g. ``geoml-math check big.dxf | head``
        # Python's advice: point stdout at devnull so the exit flush is quiet.
        devnull = os.open(os.devnull, os.O_WRONLY)
        os.dup2(devnull, sys.stdout.fileno())
        return EXIT_ERROR
    except Exception:
        # Readers and the library report bad input as OSError or ValueError,
        # which the commands turn into one-line messages.  Anything else is a
        # bug: its traceback is shown in full, but the status is the error
        # status, never 1, which a script would read as "defects found".
        import traceback

        traceback.print_exc(file=sys.stderr)
        print(
            f"geoml-math {args.command}: INTERNAL ERROR (a bug in geoml-math or "
            "a library it uses; the traceback above says where)",
            file=sys.stderr,
        )
        return EXIT_ERROR


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
