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
be called from Python as well as from the shell.
"""

from __future__ import annotations

import argparse
import json
import os
import sys
import time
from pathlib import Path

import numpy as np

from geoml_math._numeric import MAX_PRECISION

__all__ = ["main"]

EXIT_OK, EXIT_DEFECTS, EXIT_ERROR = 0, 1, 2
#: The --precision values accepted: the library's (``weld`` refuses others).
PRECISION_RANGE = (-MAX_PRECISION, MAX_PRECISION)

_EPILOG_CHECK = """\
what is counted (vertices are first welded: copies within half a unit of the
last of --precision decimals are one vertex):
  open edges           edges on one triangle only: the outline of a sheet, or
                       holes in a body (a defect only with --require-closed)
  reversed edges       edges two triangles walk the same way round: some
                       triangles face the wrong way
  degenerate faces     triangles with two corners on one vertex (no area)
  twinned face groups  sets of triangles on the same three vertices (a wall
                       recorded twice, a zero-thickness flap)
  touching edges       edges on exactly four triangles: two pieces touching
                       along a line
  components           pieces connected through shared vertices
  closed               no open edge anywhere (a body; else a sheet)
  single valued        one height over each (x, y): what a surface grid needs
  signed volume        positive when the triangles face outward; meaningful
                       only when closed
exit status: 0 no defect, 1 defects found, 2 error (unreadable file).
"""

_EPILOG_CLEAN = """\
steps, in order; nothing is ever added, and vertices are never moved:
  1. drop degenerate faces and twinned faces (a twin copy is kept where
     dropping it would open a hole), geoml_math.geometry.drop_degenerate_faces
  2. split touching edges: each piece meeting at an edge of four triangles
     gets its own copies of the edge's vertices, appended after the file's
     vertices (the pieces still touch in space, so a check that welds still
     sees the edge), geoml_math.geometry.split_touching_edges
  3. orient: every closed component (triangles connected through shared
     vertices once touching edges are split, with no edge on a single
     triangle) whose signed volume is negative has all its triangles flipped
     (two corners swapped), so every closed body faces outward; sheets are
     left as they are (--no-orient skips this)
  4. with --min-area / --min-triangles, drop components smaller than that
The format written is OUT's suffix (or --format). A DXF keeps each face's
layer and entity type unless --entity says otherwise: a MESH stays a MESH
with its vertices in their order, a POLYFACE a POLYFACE, a POLYMESH becomes a
POLYFACE, and faces of four or more corners are written as their triangles.
OUT is written to a temporary file beside it and then renamed, and never
over the input.
exit status: 0 written, 2 error.
"""

_EPILOG_COMPARE = """\
The symmetric Hausdorff distance is measured by sampling: each surface's
vertices and --samples random points on it (area-weighted, seeded) are
measured exactly to the other surface (libigl point_mesh_squared_distance);
the largest distance found either way is reported. It can fall short of the
true maximum by at most the sample spacing, and is exact when the farthest
point is a vertex (as for a shifted or deformed copy).
exit status: 0 within --tolerance, 1 beyond it, 2 error.
"""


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


def _num(x: float) -> str:
    """Three decimals with thousands separators: mine-grid coordinates in full."""
    if x == 0:
        return "0"
    if abs(x) >= 1e13 or abs(x) < 1e-3:
        return f"{x:.6g}"
    return f"{x:,.3f}"


def _table(entry: dict) -> str:
    r = entry["report"]
    lines = []
    what = entry["format"].upper()
    if entry.get("entities"):
        kinds = ", ".join(
            f"{c['entities']} {k}"
            + (f" ({c['faces']} faces)" if c["faces"] != c["entities"] else "")
            for k, c in entry["entities"].items()
        )
        n_layers = len(entry.get("layers", {}))
        what += f": {kinds} on {n_layers} layer{'s' * (n_layers != 1)}"
    lines.append(f"{entry['file']}  ({what})")
    lines.extend(_rows(r, entry["defects"], indent="  "))
    layers = entry.get("layers", {})
    if len(layers) > 1:
        lines.append("  per layer:")
        width = max(len(n) for n in layers)
        lines.append(
            f"    {'layer':<{width}}  {'triangles':>9}  {'open':>6}  "
            f"{'reversed':>8}  {'degen':>5}  {'twins':>5}  {'touch':>5}  "
            f"{'pieces':>6}  closed  {'area':>12}  {'volume':>12}"
        )
        for name, item in layers.items():
            q = item["report"]
            lines.append(
                f"    {name:<{width}}  {q['triangles']:>9}  {q['open_edges']:>6}  "
                f"{q['reversed_edges']:>8}  {q['degenerate_faces']:>5}  "
                f"{q['twinned_face_groups']:>5}  {q['touching_edges']:>5}  "
                f"{q['components']:>6}  {'yes' if q['closed'] else 'no':<6}  "
                f"{_num(q['area']):>12}  {_num(q['signed_volume']):>12}"
            )
    return "\n".join(lines)


def _rows(r: dict, found: list[str], indent: str) -> list[str]:
    def row(name, value, note=""):
        return f"{indent}{name:<21}{value:<16}{note}".rstrip()

    closed = r["closed"]
    box = r["bounding_box"]
    out = [
        row(
            "vertices",
            str(r["vertices"]),
            f"{r['welded_vertices']} distinct once welded",
        ),
        row("triangles", str(r["triangles"])),
        row(
            "open edges",
            str(r["open_edges"]),
            "" if r["open_edges"] == 0 else "outline of a sheet, or holes in a body",
        ),
        row(
            "reversed edges",
            str(r["reversed_edges"]),
            "" if not r["reversed_edges"] else "some triangles face the wrong way",
        ),
        row(
            "degenerate faces",
            str(r["degenerate_faces"]),
            "" if not r["degenerate_faces"] else "triangles with no area",
        ),
        row(
            "twinned face groups",
            str(r["twinned_face_groups"]),
            ""
            if not r["twinned_face_groups"]
            else f"{r['twinned_faces']} triangles lying on one another",
        ),
        row(
            "touching edges",
            str(r["touching_edges"]),
            "" if not r["touching_edges"] else "two pieces meet along a line",
        ),
        row(
            "components",
            str(r["components"]),
            f"{r['closed_components']} closed, {r['inward_components']} wound inward"
            if r["closed_components"]
            else "",
        ),
        row(
            "closed",
            "yes" if closed else "no",
            "a body: it has an inside" if closed else "a sheet (or a body with holes)",
        ),
        row(
            "single valued",
            "yes" if r["single_valued"] else "no",
            "one height over each (x, y)"
            if r["single_valued"]
            else "folds, overhangs or an underside",
        ),
        row("area", _num(r["area"]), "square units of the coordinates"),
        row(
            "signed volume",
            _num(r["signed_volume"]),
            (
                "positive: faces outward"
                if r["signed_volume"] > 0
                else "negative: faces inward"
            )
            if closed
            else "meaningless: the surface is not closed",
        ),
    ]
    if box["min"] is not None:
        lo, hi = box["min"], box["max"]
        out.append(
            row(
                "bounding box",
                "x " + f"{_num(lo[0])} .. {_num(hi[0])}",
            )
        )
        out.append(row("", f"y {_num(lo[1])} .. {_num(hi[1])}"))
        out.append(row("", f"z {_num(lo[2])} .. {_num(hi[2])}"))
        out.append(row("", f"diagonal {_num(box['diagonal'])}"))
    if found:
        out.append(f"{indent}DEFECTS: " + "; ".join(found))
        out.append(f"{indent}  (geoml-math clean IN -o OUT repairs what can be)")
    else:
        out.append(f"{indent}no defects found")
    return out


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
            print(_table(entry))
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
        _print_clean(src, out, before, after, steps, defects(after))
    return EXIT_OK


def _print_clean(src, out, before, after, steps, remaining) -> None:
    keys = [
        ("vertices", "vertices"),
        ("triangles", "triangles"),
        ("open_edges", "open edges"),
        ("reversed_edges", "reversed edges"),
        ("degenerate_faces", "degenerate faces"),
        ("twinned_face_groups", "twinned face groups"),
        ("touching_edges", "touching edges"),
        ("components", "components"),
        ("inward_components", "inward components"),
    ]
    print(f"cleaned {src} -> {out}")
    print(f"  {'':<21}{'before':>20}{'after':>20}")
    for key, label in keys:
        print(f"  {label:<21}{before[key]:>20}{after[key]:>20}")
    for key in ("area", "signed_volume"):
        label = key.replace("_", " ")
        print(f"  {label:<21}{_num(before[key]):>20}{_num(after[key]):>20}")
    print(
        "  steps: dropped {dropped_degenerate_or_twinned} degenerate or twinned "
        "triangles; copied {split_vertices} vertices to split touching edges; "
        "flipped {flipped_triangles} triangles in {flipped_components} inward "
        "components; dropped {dropped_small_triangles} triangles in "
        "{dropped_small_components} small components".format(**steps)
    )
    if remaining:
        print("  still: " + "; ".join(remaining))
        if steps["split_vertices"]:
            print("  (split pieces still touch in space; a check welds them again)")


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
        _print_compare(args, result)
    return EXIT_DEFECTS if beyond else EXIT_OK


def _print_compare(args, result) -> None:
    a, b = result["new"], result["reference"]
    print(f"new        {args.new}")
    print(f"reference  {args.reference}")
    print(f"  {'':<21}{'new':>16}{'reference':>16}")
    for key in ("vertices", "triangles", "open_edges", "reversed_edges", "components"):
        print(f"  {key.replace('_', ' '):<21}{a[key]:>16}{b[key]:>16}")
    for key in ("area", "signed_volume"):
        print(f"  {key.replace('_', ' '):<21}{_num(a[key]):>16}{_num(b[key]):>16}")
    print(
        f"  Hausdorff distance   {_num(result['hausdorff'])}"
        f"  (new->reference {_num(result['new_to_reference'])}, "
        f"reference->new {_num(result['reference_to_new'])})"
    )
    print(f"  area difference      {_num(result['area_difference'])}")
    print(f"  volume difference    {_num(result['volume_difference'])}")
    if result["beyond"]:
        print("  BEYOND TOLERANCE: " + "; ".join(result["beyond"]))
    else:
        print(f"  within tolerance {args.tolerance:g}")


# --------------------------------------------------------------------------
# main
# --------------------------------------------------------------------------


def _precision(text: str) -> int:
    """``--precision``: an integer in ``PRECISION_RANGE`` (else a usage error)."""
    try:
        value = int(text)
    except ValueError:
        raise argparse.ArgumentTypeError(
            f"precision must be an integer, got {text!r}"
        ) from None
    lo, hi = PRECISION_RANGE
    if not lo <= value <= hi:
        raise argparse.ArgumentTypeError(
            f"precision must be between {lo} and {hi} decimal places, got {value}"
        )
    return value


def _parser() -> argparse.ArgumentParser:
    parser = argparse.ArgumentParser(
        prog="geoml-math",
        description="Check, clean and compare triangulated wireframes "
        "(DXF, OBJ, PLY, STL, OFF).",
    )
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")

    def common(p):
        p.add_argument(
            "--precision",
            type=_precision,
            default=6,
            help="decimal places vertices are welded to, "
            f"{PRECISION_RANGE[0]}..{PRECISION_RANGE[1]} (default 6)",
        )
        p.add_argument(
            "-q", "--quiet", action="store_true", help="no progress bar or summary"
        )

    fmt = argparse.RawDescriptionHelpFormatter
    check = sub.add_parser(
        "check",
        help="report the defects of each file (and each DXF layer)",
        epilog=_EPILOG_CHECK,
        formatter_class=fmt,
    )
    check.add_argument("files", nargs="+", metavar="FILE")
    check.add_argument("--json", action="store_true", help="print JSON for scripts")
    check.add_argument(
        "--layer",
        action="append",
        metavar="NAME",
        help="only this DXF layer (repeatable)",
    )
    check.add_argument(
        "--require-closed",
        action="store_true",
        help="count open edges as defects (for bodies, not sheets)",
    )
    check.add_argument(
        "--plot",
        metavar="OUT.png",
        help="draw the mesh with its defects marked (format by suffix); one FILE only",
    )
    common(check)

    clean = sub.add_parser(
        "clean",
        help="repair a file and write the result to another",
        epilog=_EPILOG_CLEAN,
        formatter_class=fmt,
    )
    clean.add_argument("input", metavar="IN")
    clean.add_argument("-o", "--output", required=True, metavar="OUT")
    clean.add_argument(
        "--format",
        choices=("dxf", "obj", "ply", "stl", "off"),
        help="output format (default: OUT's suffix)",
    )
    clean.add_argument(
        "--entity",
        choices=("3dface", "mesh", "polyface"),
        help="DXF entity type written (default: the type each face was read as)",
    )
    clean.add_argument(
        "--min-area", type=float, metavar="A", help="drop components of smaller area"
    )
    clean.add_argument(
        "--min-triangles",
        type=int,
        metavar="N",
        help="drop components of fewer triangles",
    )
    clean.add_argument(
        "--no-orient",
        action="store_true",
        help="do not flip closed components wound inward",
    )
    clean.add_argument(
        "--layer",
        action="append",
        metavar="NAME",
        help="clean and write only this DXF layer (repeatable; the other "
        "layers are not written)",
    )
    common(clean)

    compare = sub.add_parser(
        "compare",
        help="how far a surface is from a reference",
        epilog=_EPILOG_COMPARE,
        formatter_class=fmt,
    )
    compare.add_argument("new", metavar="NEW")
    compare.add_argument("reference", metavar="REFERENCE")
    compare.add_argument(
        "--tolerance",
        type=float,
        required=True,
        metavar="T",
        help="largest acceptable Hausdorff distance, in coordinate units",
    )
    compare.add_argument(
        "--area-rtol", type=float, help="largest acceptable relative area difference"
    )
    compare.add_argument(
        "--volume-rtol",
        type=float,
        help="largest acceptable relative volume difference",
    )
    compare.add_argument(
        "--samples",
        type=int,
        default=20000,
        help="random points sampled on each surface besides its vertices "
        "(default 20000)",
    )
    compare.add_argument("--seed", type=int, default=0, help="sampling seed")
    compare.add_argument("--json", action="store_true", help="print JSON for scripts")
    common(compare)
    return parser


def main(argv=None) -> int:
    """Run ``geoml-math`` with ``argv`` (default ``sys.argv[1:]``).

    Returns
    -------
    status : int
        0 nothing found, 1 defects found or beyond tolerance, 2 error: a
        file that cannot be read, a bad argument, or an internal error (its
        traceback printed on stderr).
    """
    parser = _parser()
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
