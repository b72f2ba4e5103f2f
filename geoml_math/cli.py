"""The ``geoml-math`` command: check, clean and compare wireframes.

::

    geoml-math check FILE... [--json] [--layer NAME] [--require-closed] [--plot OUT]
                             [--jobs N]
    geoml-math clean IN -o OUT [--min-area A] [--min-triangles N] [--format F]
    geoml-math compare NEW REFERENCE --tolerance T [--json]

Files are DXF (3DFACE, MESH, POLYFACE, POLYMESH entities), OBJ, PLY, STL or
OFF, told apart by their suffix.  Exit status: 0 when nothing was found
(check: no defect; clean: written with no defect left; compare: within
tolerance), 1 when defects were found or left or the surfaces differ beyond
the tolerance, 2 on an error (a file that cannot be read, a bad argument).
``-q`` prints nothing but errors and ``--json``'s output in every command.
docs/cli.rst describes the table, the JSON (``geoml_math/schema``) and
every step.

:func:`main` takes the argument list and returns the exit status, so it can
be called from Python as well as from the shell.  The argument parser lives
in :mod:`geoml_math._cli_parser`, the text the commands print in
:mod:`geoml_math._cli_table`, the progress bar in
:mod:`geoml_math._cli_progress` and the parallel runner of ``--jobs`` in
:mod:`geoml_math._cli_jobs`; ``check`` of one file is
:func:`geoml_math.validate.validate_file`.
"""

from __future__ import annotations

import contextlib
import json
import os
import re
import sys
from pathlib import Path

import numpy as np

from geoml_math._cli_parser import (  # noqa: F401 (PRECISION_RANGE: cli's name)
    PRECISION_RANGE,
    build_parser,
    crossing_budget,
    insert_limits,
    sliver_thresholds,
)
from geoml_math._cli_progress import Progress
from geoml_math._cli_table import (
    EscapedStream,
    check_table,
    print_clean,
    print_compare,
)

__all__ = ["main"]

EXIT_OK, EXIT_DEFECTS, EXIT_ERROR = 0, 1, 2

# --------------------------------------------------------------------------
# Errors
# --------------------------------------------------------------------------

#: read_dxf's advice on its INSERT limits, and the flag that raises each here.
_LIMIT_ADVICE = re.compile(
    r"read with (max_insert_depth|max_inserted) raised, or inserts=False"
)


def error_text(exc: BaseException) -> str:
    """An error's message in the command's words: read_dxf's advice to raise
    ``max_insert_depth`` or ``max_inserted`` names the flag that does."""
    return _LIMIT_ADVICE.sub(
        lambda m: f"run with --{m.group(1).replace('_', '-')} raised", str(exc)
    )


# --------------------------------------------------------------------------
# check
# --------------------------------------------------------------------------


def envelope(command: str, **fields) -> dict:
    """The JSON every command prints: the schema, the tool, then ``fields``."""
    from geoml_math import __version__
    from geoml_math.validate import SCHEMA_VERSION

    return {
        "schema": "geoml-math-report",
        "schema_version": SCHEMA_VERSION,
        "tool": {"name": "geoml-math", "version": __version__},
        "command": command,
        **fields,
    }


def _check_one(path, args, progress) -> dict:
    """One file's JSON entry: :func:`geoml_math.validate.validate_file`'s
    report, its defects and, with ``--plot``, the picture drawn."""
    from geoml_math._report import defects, warnings
    from geoml_math.validate import validate_file

    options = {
        "precision": args.precision,
        "intersections": not args.no_intersections,
        **sliver_thresholds(args),
    }
    loaded = None
    if getattr(args, "plot", None):  # the picture needs the points: read once
        found, loaded = _report_and_mesh(path, args, options, progress)
    else:
        found = validate_file(
            path,
            layers=args.layer,
            progress=progress,
            **options,
            **crossing_budget(args),
            **insert_limits(args),
        )
    judged = {"require_closed": args.require_closed, "strict": args.strict}
    entry = {
        "file": found.file,
        "format": found.format,
        "entities": found.entities,
        "report": found.report.to_json(),
        "defects": defects(found.report, **judged),
        "warnings": warnings(found.report),
    }
    if found.layers is not None:
        entry["layers"] = {
            name: {
                "report": r.to_json(),
                "defects": defects(r, **judged),
                "warnings": warnings(r),
            }
            for name, r in found.layers.items()
        }
    if loaded is not None:
        from geoml_math.plot import plot_defects, save_figure

        progress("drawing", 0, 1)
        figure = plot_defects(
            loaded.points, loaded.triangles, title=Path(path).name, **options
        )
        save_figure(figure, args.plot, source=path)
        entry["plot"] = str(args.plot)
    return entry


def _report_and_mesh(path, args, options, progress):
    """``validate_file``'s report and the surface it read, for ``--plot``:
    the options checked before the file is read, as validate_file does."""
    from geoml_math._loading import load_surface
    from geoml_math.validate import checked_options, file_report_of

    checked = checked_options({**options, **crossing_budget(args)})
    loaded = load_surface(
        path, layers=args.layer, progress=progress, **insert_limits(args)
    )
    return file_report_of(path, loaded, checked, progress), loaded


def check_summary(entries: list[dict]) -> dict:
    """How many files were checked, had defects, could not be read, had
    warnings (a file's or a layer's)."""
    bad = [e for e in entries if "error" in e]
    found = [e for e in entries if e.get("defects")]
    warned = [
        e
        for e in entries
        if e.get("warnings")
        or any(x["warnings"] for x in (e.get("layers") or {}).values())
    ]
    return {
        "files": len(entries),
        "with_defects": len(found),
        "unreadable": len(bad),
        "with_warnings": len(warned),
    }


def summary_line(summary: dict) -> str:
    """The one line ``check`` ends with."""
    n = summary["files"]
    warned = summary.get("with_warnings", 0)
    return (
        f"{n:,} file{'s' * (n != 1)} checked: {summary['with_defects']:,} with "
        f"defects, {n - summary['with_defects'] - summary['unreadable']:,} "
        f"without, {summary['unreadable']:,} unreadable"
        + (f"; {warned:,} with warnings" if warned else "")
    )


def expand_files(names: list[str]) -> list[str]:
    """The FILE arguments, a quoted glob (``"pit/*.dxf"``) expanded here as
    the shell would have (sorted); a name that is a file is kept as given,
    and a pattern matching nothing is kept, to be reported unreadable."""
    import glob

    out = []
    for name in names:
        matches = [] if Path(name).exists() else sorted(glob.glob(name))
        out.extend(matches or [name])
    return out


def check_entry(path, args, show_progress: bool = False) -> dict:
    """The JSON entry of one file, or ``{"file", "error"}`` when it cannot
    be read; ``show_progress`` draws its bar (unless ``args.quiet``).
    Picklable (``check --jobs`` runs it in other processes)."""
    try:
        with Progress(path, quiet=args.quiet or not show_progress) as progress:
            return _check_one(path, args, progress)
    except (OSError, ValueError) as exc:
        return {"file": str(path), "error": error_text(exc)}


def _cmd_check(args) -> int:
    from functools import partial

    from geoml_math._cli_jobs import in_order

    entries = []
    args.files = expand_files(args.files)
    if args.plot and len(args.files) != 1:
        print("geoml-math check: --plot takes one FILE only", file=sys.stderr)
        return EXIT_ERROR
    parallel = args.jobs > 1 and len(args.files) > 1
    work = partial(check_entry, args=args, show_progress=not parallel)
    with Progress("check", quiet=args.quiet or not parallel) as files:
        for entry in in_order(work, args.files, jobs=args.jobs, progress=files):
            entries.append(entry)
            files.clear()  # a terminal's stdout and stderr share its lines
            if "error" in entry:
                print(f"{entry['file']}: ERROR: {entry['error']}", file=sys.stderr)
            elif not (args.json or args.quiet):
                print(check_table(entry))
                print()
            files.redraw()
    summary = check_summary(entries)
    if args.json:
        data = envelope(
            "check",
            files=entries,
            defects_found=bool(summary["with_defects"]),
            summary=summary,
        )
        json.dump(data, sys.stdout, indent=2)
        sys.stdout.write("\n")
    elif not args.quiet:
        print(summary_line(summary))
    if summary["unreadable"]:
        return EXIT_ERROR
    return EXIT_DEFECTS if summary["with_defects"] else EXIT_OK


# --------------------------------------------------------------------------
# clean
# --------------------------------------------------------------------------

_READ_TO_WRITE = {"3DFACE": "3dface", "MESH": "mesh", "POLYFACE": "polyface"}

#: Why a defect can remain after ``clean``, by defect code.
WHY_REMAINING = {
    "reversed_edges": "on edges of three or more triangles, where no winding "
    "agrees, or on a piece that cannot be wound consistently (a Moebius strip)",
    "twinned_face_groups": "a twin copy is kept where dropping it would open a hole",
    "edges_on_3_faces": "a flap or fin: clean never moves or adds geometry",
    "touching_edges": "two pieces meet along the edge: clean gives each its "
    "own copies of the edge's vertices where they alternate round it, but "
    "vertices are never moved, so they still touch and a check welds them again",
    "edges_on_5_or_more_faces": "split where pieces alternate round the edge; "
    "they still touch in space",
    "degenerate_faces": "kept where dropping it would open a hole",
    "inward_components": "--no-orient was given",
    "self_intersections": "triangles that cross: clean never moves vertices "
    "(remesh the crossing parts, or drop the piece with --min-area)",
    "sliver_faces": "no repair applies: its long edge is on three or more "
    "triangles, or a collapse would join two parts of the surface",
    "no_triangles": "nothing was left",
}


def remaining(after, *, orient: bool) -> list[dict]:
    """The defects left after cleaning, each with why it could not go."""
    from geoml_math._report import defects

    out = []
    for d in defects(after):
        why = WHY_REMAINING.get(d["code"], "not repaired by clean")
        if d["code"] == "inward_components" and orient:
            why = "a closed piece of zero volume, or one inside another"
        out.append({**d, "why": why})
    return out


def _write(out, out_fmt, args, loaded, pts, tri, kept, src) -> None:
    """Write the cleaned mesh: a DXF keeps each face's layer and entity."""
    if out_fmt != "dxf":
        from geoml_math.adapters._files import write_mesh

        write_mesh(out, pts, tri, format=out_fmt, source=src)
        return
    from geoml_math.adapters._dxf import write_dxf

    if args.entity:
        entity = args.entity
    elif loaded.entities is not None:
        entity = [_READ_TO_WRITE.get(k, "polyface") for k in loaded.entities[kept]]
    else:
        entity = "3dface"
    layers = loaded.layers[kept] if loaded.layers is not None else "0"
    version = args.dxf_version or loaded.dxf_version or "R2013"
    if not args.dxf_version and version == "AC1009" and "mesh" in np.atleast_1d(entity):
        version = "R2013"  # R12 holds no MESH: the input's version cannot be kept
    write_dxf(
        out, pts, tri, entity=entity, layers=layers, source=src, dxfversion=version
    )


def _clean(args, src: Path, out: Path, progress):
    """Read, check, repair, check again and write: the reports before and
    after and the steps' tallies."""
    from geoml_math._loading import load_surface
    from geoml_math._report import clean_surface
    from geoml_math.adapters._files import check_not_source, mesh_format
    from geoml_math.validate import validate

    check_not_source(out, src)
    out_fmt = mesh_format(out, args.format)
    loaded = load_surface(
        src, layers=args.layer, progress=progress, **insert_limits(args)
    )
    options = {"precision": args.precision, **sliver_thresholds(args)}
    before = validate(
        loaded.points, loaded.triangles, progress=progress.within("checking"), **options
    )
    progress("repairing", 0, 1)
    pts, tri, kept, steps = clean_surface(
        loaded.points,
        loaded.triangles,
        precision=args.precision,
        orient=not args.no_orient,
        min_area=args.min_area,
        min_triangles=args.min_triangles,
        **sliver_thresholds(args),
    )
    if tri.shape[0] == 0:
        raise ValueError(
            f"{src}: nothing would be left after cleaning ({steps}); nothing written"
        )
    after = validate(pts, tri, progress=progress.within("rechecking"), **options)
    progress("writing", 0, 1)
    _write(out, out_fmt, args, loaded, pts, tri, kept, src)
    return before, after, steps


def _cmd_clean(args) -> int:
    src, out = Path(args.input), Path(args.output)
    try:
        with Progress(src, quiet=args.quiet) as progress:
            before, after, steps = _clean(args, src, out, progress)
    except (OSError, ValueError) as exc:
        print(f"geoml-math clean: ERROR: {error_text(exc)}", file=sys.stderr)
        return EXIT_ERROR
    left = remaining(after, orient=not args.no_orient)
    if not args.quiet:
        print_clean(src, out, before.to_json(), after.to_json(), steps, left)
    return EXIT_DEFECTS if left else EXIT_OK


# --------------------------------------------------------------------------
# compare
# --------------------------------------------------------------------------


def _cmd_compare(args) -> int:
    from geoml_math._loading import load_surface
    from geoml_math._report import compare_surfaces

    try:
        with Progress(args.new, quiet=args.quiet) as progress:
            new = load_surface(args.new, progress=progress, **insert_limits(args))
        with Progress(args.reference, quiet=args.quiet) as progress:
            ref = load_surface(args.reference, progress=progress, **insert_limits(args))
        result = compare_surfaces(
            (new.points, new.triangles),
            (ref.points, ref.triangles),
            precision=args.precision,
            samples=args.samples,
            seed=args.seed,
        )
        if args.volume_rtol is not None and result["volume_difference"] is None:
            which = " and ".join(result["no_volume_difference"])
            raise ValueError(
                f"--volume-rtol: no volume to compare ({which} not a closed, "
                "manifold, consistently wound body)"
            )
    except (OSError, ValueError) as exc:
        print(f"geoml-math compare: ERROR: {error_text(exc)}", file=sys.stderr)
        if args.json:  # a script reading stdout still gets one document
            files = {"new_file": str(args.new), "reference_file": str(args.reference)}
            doc = envelope("compare", **files, error=error_text(exc))
            json.dump(doc, sys.stdout, indent=2)
            sys.stdout.write("\n")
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
        json.dump(envelope("compare", **result), sys.stdout, indent=2)
        sys.stdout.write("\n")
    elif not args.quiet:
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
    streams = sys.stdout, sys.stderr
    sys.stdout, sys.stderr = EscapedStream(sys.stdout), EscapedStream(sys.stderr)
    try:
        with _terminated_as_exit():
            return handler[args.command](args)
    except (KeyboardInterrupt, _Terminated) as exc:
        # Ctrl-C or SIGTERM: outputs being written are removed on the way out
        # (atomic_output's cleanup runs), and one line says so.
        signal_name = "SIGTERM" if isinstance(exc, _Terminated) else "Ctrl-C"
        print(f"geoml-math {args.command}: stopped by {signal_name}", file=sys.stderr)
        return 143 if isinstance(exc, _Terminated) else 130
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
    finally:
        sys.stdout, sys.stderr = streams


class _Terminated(BaseException):
    """SIGTERM, raised in the main thread so that cleanups run."""


@contextlib.contextmanager
def _terminated_as_exit():
    """While the command runs, SIGTERM raises :class:`_Terminated` (in the
    main thread only; elsewhere the signal keeps its handler)."""
    import signal
    import threading

    if threading.current_thread() is not threading.main_thread():
        yield
        return

    def terminate(signum, frame):
        raise _Terminated()

    before = signal.signal(signal.SIGTERM, terminate)
    try:
        yield
    finally:
        signal.signal(signal.SIGTERM, before)


if __name__ == "__main__":  # pragma: no cover
    sys.exit(main())
