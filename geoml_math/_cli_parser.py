"""The ``geoml-math`` argument parser: the three commands and their options.

:func:`build_parser` builds it; each command's options are added by a
function of its own, the options every command shares by
:func:`_add_common`.  ``--precision`` is checked at parse time
(:func:`_precision`), so a value the library would refuse is a usage error.
"""

from __future__ import annotations

import argparse
import math

from geoml_math._numeric import MAX_PRECISION
from geoml_math.adapters._dxf_entities import MAX_INSERT_DEPTH, MAX_INSERTED
from geoml_math.adapters._dxf_write import VERSIONS

__all__ = [
    "PRECISION_RANGE",
    "DXF_VERSIONS",
    "MAX_JOBS",
    "MAX_INSERT_DEPTH_LIMIT",
    "MAX_INSERTED_LIMIT",
    "MAX_CROSSING_PAIRS_LIMIT",
    "build_parser",
    "crossing_budget",
    "insert_limits",
    "sliver_thresholds",
]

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
  sliver faces         three distinct corners, collinear, flat, sharp or with
                       a tiny edge (--sliver-* set what that means)
  twinned face groups  sets of triangles on the same three vertices (a wall
                       recorded twice, a zero-thickness flap)
  edges on 3 faces,    non-manifold edges by the number of triangles on them
  touching edges (4),  (4: two pieces touching along a line)
  edges on 5+ faces
  self-intersections   pairs of triangles that cross (exact predicates); the
                       search stops past --max-crossing-pairs ("at least N")
  components           pieces connected through shared vertices, each with
                       its volume, or why it has none
  closed               no open edge anywhere (a body; else a sheet)
  single valued        one height over each (x, y): what a surface grid needs
  volume               only of closed, manifold, consistently wound pieces
                       that cross nothing; else "none" and why
warnings are printed but are not defects (exit 0 on them; --strict counts
them): a triangle soup, more than half of the components single triangles
(and at least 10 of them), a surface that lost its connectivity.
--json prints the report as JSON (schema: geoml_math/schema/report-1.json).
exit status: 0 no defect, 1 defects found, 2 error (a file unreadable: it
is reported and skipped, and the others checked).
"""

_EPILOG_CLEAN = """\
steps, in order; no vertex is ever moved, and none added but split copies:
  1. drop degenerate faces and twinned faces (a twin copy is kept where
     dropping it would open a hole), geoml_math.geometry.drop_degenerate_faces
  2. split touching edges: each piece meeting at an edge of four triangles
     gets its own copies of the edge's vertices, appended after the file's
     vertices (the pieces still touch in space, so a check that welds still
     sees the edge), geoml_math.geometry.split_touching_edges
  3. orient: wind every piece consistently across its manifold edges (the
     choice with fewer flips), then every closed piece whose signed volume
     is negative has all its triangles flipped, so every closed body faces
     outward; --no-orient skips this
  4. with --min-area / --min-triangles, drop components smaller than that
  5. remove slivers: a cap by an edge flip with its neighbour across the
     long edge, a needle by collapsing its short edge; one no repair
     applies to stays
The format written is OUT's suffix (or --format). A DXF keeps each face's
layer and entity type unless --entity says otherwise: a MESH stays a MESH
with its vertices in their order, a POLYFACE a POLYFACE, a POLYMESH becomes a
POLYFACE, and faces of four or more corners are written as their triangles.
OUT is written to a temporary file beside it and then renamed, and never
over the input.
exit status: 0 written and no defect left, 1 written but defects remain
(each named, with why clean could not repair it), 2 error.
"""

_EPILOG_COMPARE = """\
Distances are measured by sampling: each surface's vertices and --samples
random points on it (area-weighted, seeded) are measured exactly to the
other surface (libigl point_mesh_squared_distance); their mean, 95th
percentile and maximum are reported both ways, the symmetric Hausdorff
distance is the larger maximum, and where on the reference it lies. The
tolerances must be finite and >= 0. A volume difference is given only
between two bodies that have a volume. A sampled maximum can fall short of
the true one by at most the sample spacing, and is exact when the farthest
point is a vertex (as for a shifted or deformed copy).
exit status: 0 within --tolerance, 1 beyond it, 2 error.
"""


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


def _tolerance(text: str) -> float:
    """A finite number >= 0 (else a usage error): ``--tolerance`` and the
    relative tolerances."""
    try:
        value = float(text)
    except ValueError:
        raise argparse.ArgumentTypeError(f"must be a number, got {text!r}") from None
    if not math.isfinite(value) or value < 0:
        raise argparse.ArgumentTypeError(f"must be finite and >= 0, got {text!r}")
    return value


def _at_most(top: float, why: str):
    """A finite number from 0 to ``top`` (``why``: what more would mean)."""

    def parse(text: str) -> float:
        value = _tolerance(text)
        if value > top:
            raise argparse.ArgumentTypeError(
                f"must be at most {top:g} ({why}), got {text!r}"
            )
        return value

    return parse


#: ``--sliver-area-ratio``: a triangle's area is at most 0.433 times its
#: longest edge squared, so 1 already makes every face a sliver.
_area_ratio = _at_most(
    1, "no triangle's area reaches 0.433 times its longest edge squared"
)

#: ``--sliver-min-angle``: every triangle has an angle of 60 degrees or less.
_angle = _at_most(60, "degrees; every triangle has an angle of 60 or less")


def _path(text: str) -> str:
    """A file name: any text but one holding a NUL byte, which no file
    system takes (else a usage error naming the argument)."""
    if "\0" in text:
        raise argparse.ArgumentTypeError(
            f"a file name cannot hold a NUL byte, got {text!r}"
        )
    return text


#: Most processes ``check --jobs`` starts (each holds its own copy of the
#: library and of the file it reads: about 100 MB and more).
MAX_JOBS = 64


def _jobs(text: str) -> int:
    """``--jobs``: 1 to :data:`MAX_JOBS` processes; 0 or ``auto``: the
    cores this process may use."""
    from geoml_math._cores import usable_cores

    if text.strip().lower() == "auto":
        return usable_cores()
    value = _whole("--jobs", 0, MAX_JOBS)(text)
    return value or usable_cores()


#: The largest ``--max-insert-depth``: each level of nesting is a level of
#: recursion in the reader, far below Python's limit at this depth.
MAX_INSERT_DEPTH_LIMIT = 100

#: The largest ``--max-inserted``: each face brought in is at least a
#: triangle (some 100 bytes with its layer and entity type): a few tens of GB.
MAX_INSERTED_LIMIT = 100_000_000


#: The largest ``--max-crossing-pairs`` and ``--list-crossing-pairs``: each
#: pair found is 16 bytes, sorted with as much again (about 1.6 GB at this
#: bound, and a minute of search); the JSON lists a pair in some 40 bytes.
MAX_CROSSING_PAIRS_LIMIT = 50_000_000


#: Most points ``compare --samples`` draws on each surface (about 40 bytes
#: each, twice: a few hundred MB at this bound).
MAX_SAMPLES = 10_000_000


def _whole(name: str, lo: int, hi: int | None = None):
    """An integer option within ``lo``..``hi`` (else a usage error)."""

    def parse(text: str) -> int:
        try:
            value = int(text)
        except ValueError:
            raise argparse.ArgumentTypeError(
                f"{name} must be a whole number, got {text!r}"
            ) from None
        if value < lo or (hi is not None and value > hi):
            top = "" if hi is None else f" and at most {hi:,}"
            raise argparse.ArgumentTypeError(
                f"{name} must be at least {lo}{top}, got {text!r}"
            )
        return value

    return parse


#: The DXF versions ``clean`` writes: write_dxf's (MESH needs R2000+).
DXF_VERSIONS = tuple(VERSIONS)


def build_parser() -> argparse.ArgumentParser:
    """The parser of ``geoml-math check | clean | compare``."""
    from geoml_math import __version__

    parser = argparse.ArgumentParser(
        prog="geoml-math",
        description="Check, clean and compare triangulated wireframes "
        "(DXF, OBJ, PLY, STL, OFF).",
    )
    parser.add_argument(
        "--version", action="version", version=f"geoml-math {__version__}"
    )
    sub = parser.add_subparsers(dest="command", required=True, metavar="COMMAND")
    _add_check(sub)
    _add_clean(sub)
    _add_compare(sub)
    return parser


def _add_common(p) -> None:
    p.add_argument(
        "--precision",
        type=_precision,
        default=6,
        help="decimal places vertices are welded to, "
        f"{PRECISION_RANGE[0]}..{PRECISION_RANGE[1]} (default 6)",
    )
    p.add_argument(
        "-q",
        "--quiet",
        action="store_true",
        help="print nothing but errors (and --json's output); the exit "
        "status tells the result",
    )


def _add_count(p, flag: str, default: int, top: int, help: str) -> None:
    """A whole-number option ``N`` from 0 to ``top`` (else a usage error)."""
    p.add_argument(
        flag, type=_whole(flag, 0, top), default=default, metavar="N", help=help
    )


def _add_reading(p) -> None:
    """The limits on what a DXF's INSERTs may expand to (read_dxf's)."""
    _add_count(
        p,
        "--max-insert-depth",
        MAX_INSERT_DEPTH,
        MAX_INSERT_DEPTH_LIMIT,
        f"follow DXF INSERTs nested at most N deep (default "
        f"{MAX_INSERT_DEPTH}; a deeper chain is an error; at most "
        f"{MAX_INSERT_DEPTH_LIMIT})",
    )
    _add_count(
        p,
        "--max-inserted",
        MAX_INSERTED,
        MAX_INSERTED_LIMIT,
        f"let DXF INSERTs bring in at most N faces (default "
        f"{MAX_INSERTED}; more is an error, so that a small file cannot "
        f"expand without bound; at most {MAX_INSERTED_LIMIT})",
    )


def _add_crossing_budget(p) -> None:
    """The crossing search's budgets (validate's)."""
    from geoml_math.validate import LISTED_CROSSING_PAIRS, MAX_CROSSING_PAIRS

    top = MAX_CROSSING_PAIRS_LIMIT
    _add_count(
        p,
        "--max-crossing-pairs",
        MAX_CROSSING_PAIRS,
        top,
        f"stop looking for crossing triangles once more than N pairs are "
        f"found (default {MAX_CROSSING_PAIRS:,}; the count is then 'at least', "
        f"and no piece gets a volume unchecked; at most {top:,})",
    )
    _add_count(
        p,
        "--list-crossing-pairs",
        LISTED_CROSSING_PAIRS,
        top,
        f"list the first N crossing pairs in the JSON (default "
        f"{LISTED_CROSSING_PAIRS:,}; self_intersections counts them all)",
    )


def _add_slivers(p) -> None:
    """What a sliver face is: the thresholds of geometry.sliver_faces."""
    p.add_argument(
        "--sliver-area-ratio",
        type=_area_ratio,
        default=1e-5,
        metavar="R",
        help="a face of area under R times its longest edge squared is a "
        "sliver (default 1e-5; 0: off; at most 1)",
    )
    p.add_argument(
        "--sliver-min-angle",
        type=_angle,
        default=1e-3,
        metavar="DEG",
        help="a face whose smallest angle is under DEG degrees is a sliver "
        "(default 1e-3; 0: off; at most 60)",
    )
    p.add_argument(
        "--sliver-min-edge",
        type=_tolerance,
        metavar="L",
        help="a face with an edge under L is a sliver (default: ten units of "
        "the last decimal welded to; 0: off)",
    )


def insert_limits(args: argparse.Namespace) -> dict:
    """The keyword arguments of read_dxf's INSERT limits from ``args``."""
    return {
        "max_insert_depth": args.max_insert_depth,
        "max_inserted": args.max_inserted,
    }


def crossing_budget(args: argparse.Namespace) -> dict:
    """The keyword arguments of validate's crossing budgets from ``args``."""
    return {
        "max_crossing_pairs": args.max_crossing_pairs,
        "listed_crossing_pairs": args.list_crossing_pairs,
    }


def sliver_thresholds(args: argparse.Namespace) -> dict:
    """The keyword arguments of sliver_faces / drop_slivers from ``args``."""
    return {
        "area_ratio": args.sliver_area_ratio,
        "min_angle": args.sliver_min_angle,
        "min_edge": args.sliver_min_edge,
    }


def _command(sub, name: str, help: str, epilog: str) -> argparse.ArgumentParser:
    """A command's parser, its epilog printed as written."""
    formatter = argparse.RawDescriptionHelpFormatter
    return sub.add_parser(name, help=help, epilog=epilog, formatter_class=formatter)


def _add_check(sub) -> None:
    check = _command(
        sub,
        "check",
        "report the defects of each file (and each DXF layer)",
        _EPILOG_CHECK,
    )
    check.add_argument("files", nargs="+", metavar="FILE", type=_path)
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
        "--strict",
        action="store_true",
        help="count warnings (a triangle soup) as defects: exit 1 on them",
    )
    check.add_argument(
        "-j",
        "--jobs",
        type=_jobs,
        default=1,
        metavar="N",
        help=f"check N files at a time, in separate processes (1 to {MAX_JOBS}; "
        "0 or auto: one per usable core; default 1); the output is the same, "
        "in the order the files were given",
    )
    check.add_argument(
        "--plot",
        type=_path,
        metavar="OUT.png",
        help="draw the mesh with its defects marked (format by suffix); one FILE only",
    )
    check.add_argument(
        "--no-intersections",
        action="store_true",
        help="do not look for crossing triangles (faster on big files; a "
        "volume is then given without that check)",
    )
    _add_crossing_budget(check)
    _add_slivers(check)
    _add_reading(check)
    _add_common(check)


def _add_clean(sub) -> None:
    clean = _command(
        sub, "clean", "repair a file and write the result to another", _EPILOG_CLEAN
    )
    clean.add_argument("input", metavar="IN", type=_path)
    clean.add_argument("-o", "--output", required=True, metavar="OUT", type=_path)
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
        "--dxf-version",
        choices=DXF_VERSIONS,
        help=(
            "DXF version written (default: the input's, when a DXF that can "
            "hold the entities written; else R2013)"
        ),
    )
    clean.add_argument(
        "--min-area",
        type=_tolerance,
        metavar="A",
        help="drop components of smaller area",
    )
    clean.add_argument(
        "--min-triangles",
        type=_whole("--min-triangles", 0),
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
    _add_slivers(clean)
    _add_reading(clean)
    _add_common(clean)


def _add_compare(sub) -> None:
    compare = _command(
        sub, "compare", "how far a surface is from a reference", _EPILOG_COMPARE
    )
    compare.add_argument("new", metavar="NEW", type=_path)
    compare.add_argument("reference", metavar="REFERENCE", type=_path)
    compare.add_argument(
        "--tolerance",
        type=_tolerance,
        required=True,
        metavar="T",
        help="largest acceptable Hausdorff distance, in coordinate units",
    )
    compare.add_argument(
        "--area-rtol",
        type=_tolerance,
        help="largest acceptable relative area difference",
    )
    compare.add_argument(
        "--volume-rtol",
        type=_tolerance,
        help="largest acceptable relative volume difference",
    )
    compare.add_argument(
        "--samples",
        type=_whole("--samples", 0, MAX_SAMPLES),
        default=20000,
        help="random points sampled on each surface besides its vertices "
        "(default 20000)",
    )
    compare.add_argument(
        "--seed", type=_whole("--seed", 0), default=0, help="sampling seed"
    )
    compare.add_argument("--json", action="store_true", help="print JSON for scripts")
    _add_reading(compare)
    _add_common(compare)
