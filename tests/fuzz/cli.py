"""The command over mutated and hostile files, and absurd option values.

``geoml_math.cli.main([...])`` runs in process (stdout and stderr caught),
and a few inputs through ``python -m geoml_math`` in a subprocess.
The oracle: exit 0 or 1 (a
result), or 2 with one line on stderr per bad file (a usage error:
argparse's usage lines, then one ``error:`` line); never an exception out of
``main``, never a traceback or ``INTERNAL ERROR``, never a raw control
character on either stream (a layer name must not drive the terminal), JSON
on stdout whenever ``check --json`` was asked and the arguments parsed; the
exit status agrees with the library (a file ``read_dxf`` / ``read_mesh``
refuses is not checked clean; a file it reads may still be refused, cleanly,
by the checks); ``clean`` leaves nothing but its output in the output's
directory, writes a file the library reads back, and never changes its
input.
"""

from __future__ import annotations

import contextlib
import io
import json
import os
import re
import subprocess
import sys
from pathlib import Path

from tests.fuzz.core import Case, Outcome, classify_exception, file_digest, guarded

ROOT = Path(__file__).resolve().parents[2]
RAW_CONTROL = re.compile(r"[\x00-\x08\x0b\x0c\x0e-\x1f\x7f-\x9f]")
NUMBERS = ("0", "1e-5", "-1", "nan", "inf", "-inf", "1e308", "abc", "1e9", "0x10", "")


def _source(rng, index, workdir: Path) -> Case:
    """An input file: mutated, hostile, or untouched."""
    from tests.fuzz import files, hostile

    roll = rng.random()
    if roll < 0.55:
        fmt = rng.choice(files.FORMATS)
        case = files._mutated_case(fmt)(rng, index, workdir)
    elif roll < 0.85:
        skip = set()
        if os.environ.get("GEOML_FUZZ_QUICK"):  # what the quick mode leaves out
            from tests.fuzz.run import QUICK_SKIP

            skip = QUICK_SKIP
        name, make = rng.choice(
            sorted(
                kv for kv in hostile.generators().items() if f"read.{kv[0]}" not in skip
            )
        )
        case = make(rng, index, workdir)
    else:
        fmt = rng.choice(files.FORMATS)
        path = workdir / f"clean{index}.{fmt}"
        path.write_bytes(rng.choice(files.bases(fmt)))
        case = Case("", index, "a valid file", payload={"format": fmt}, files=[path])
    return case


def _options(rng, table):
    args = []
    for flag, values in table:
        if rng.random() < 0.25:
            args += [flag] if values is None else [flag, rng.choice(values)]
    return args


CHECK_OPTIONS = (
    ("--json", None),
    ("-q", None),
    ("--require-closed", None),
    ("--strict", None),
    ("--no-intersections", None),
    ("--layer", ("A", "C", "nope", "\x1b[31m")),
    ("--precision", ("6", "-100", "100", "101", "-101", "nan", "3.5", "99999999999")),
    ("--sliver-area-ratio", NUMBERS),
    ("--sliver-min-angle", NUMBERS),
    ("--sliver-min-edge", NUMBERS),
    ("--max-crossing-pairs", ("0", "100", "-1", "nan", "1e9", "50000001", "2.5")),
    ("--list-crossing-pairs", ("0", "3", "-2", "abc", "99999999999")),
)
CLEAN_OPTIONS = (
    ("--min-area", NUMBERS),
    ("--min-triangles", ("0", "1", "-1", "1e9", "nan", "2.5", "99999999999999999999")),
    ("--no-orient", None),
    ("--entity", ("3dface", "mesh", "polyface", "spline")),
    ("--dxf-version", ("R12", "R2000", "R2018", "R9")),
    ("--format", ("dxf", "obj", "ply", "stl", "off", "xyz")),
    ("--layer", ("A", "B")),
    ("--precision", ("6", "-100", "nan", "1000")),
    ("-q", None),
)
COMPARE_OPTIONS = (
    ("--area-rtol", NUMBERS),
    ("--volume-rtol", NUMBERS),
    ("--samples", ("0", "100", "1e9", "-5", "10000001", "2.5")),
    ("--seed", ("0", "-1", "1.5", "18446744073709551616")),
    ("--json", None),
    ("--precision", ("6", "-3", "nan")),
)


def make_check(rng, index, workdir):
    src = _source(rng, index, workdir)
    argv = ["check", *map(str, src.files), *_options(rng, CHECK_OPTIONS)]
    return _cli_case("cli.check", index, src, argv, workdir)


def make_clean(rng, index, workdir):
    from tests.fuzz.files import FORMATS

    src = _source(rng, index, workdir)
    outdir = workdir / "out"
    outdir.mkdir()
    out = outdir / f"cleaned.{rng.choice(FORMATS)}"
    argv = ["clean", str(src.files[0]), "-o", str(out), *_options(rng, CLEAN_OPTIONS)]
    case = _cli_case("cli.clean", index, src, argv, workdir)
    case.payload["outdir"] = str(outdir)
    return case


def make_compare(rng, index, workdir):
    a = _source(rng, index, workdir)
    b = _source(rng, index + 10**6, workdir) if rng.random() < 0.5 else a
    tol = rng.choice(("0.1", "0", "-1", "nan", "inf", "1e308", "x"))
    argv = ["compare", str(a.files[0]), str(b.files[0]), "--tolerance", tol]
    argv += _options(rng, COMPARE_OPTIONS)
    case = _cli_case("cli.compare", index, a, argv, workdir)
    case.files = list(dict.fromkeys(a.files + b.files))
    return case


def make_subprocess(rng, index, workdir):
    case = (make_check if rng.random() < 0.6 else make_clean)(rng, index, workdir)
    case.target = "cli.subprocess"
    case.payload["subprocess"] = True
    return case


def _cli_case(name, index, src: Case, argv, workdir) -> Case:
    payload = {
        "argv": argv,
        "format": src.payload.get("format"),
        "expect": src.payload.get("expect"),
        "cwd": str(workdir),
    }
    return Case(
        name,
        index,
        f"{src.describe} | {' '.join(argv[:1] + argv[2:])}",
        payload=payload,
        files=list(src.files),
    )


def run_main(argv, timeout):
    """``main(argv)`` in process: (status, stdout, stderr, exception, fired)."""
    from geoml_math.cli import main

    out, err = io.StringIO(), io.StringIO()

    def call():
        with contextlib.redirect_stdout(out), contextlib.redirect_stderr(err):
            return main(argv)

    status, exc, fired = guarded(call, timeout)
    return status, out.getvalue(), err.getvalue(), exc, fired


def run_subprocess(argv, timeout, cwd):
    env = dict(os.environ, PYTHONPATH=str(ROOT), TF_CPP_MIN_LOG_LEVEL="3")
    try:
        done = subprocess.run(
            [sys.executable, "-m", "geoml_math", *argv],
            capture_output=True,
            timeout=timeout + 20,
            cwd=cwd,
            env=env,
        )
    except subprocess.TimeoutExpired:
        return None, "", "", None, True
    return (
        done.returncode,
        done.stdout.decode(errors="replace"),
        done.stderr.decode(errors="replace"),
        None,
        False,
    )


#: The command reads, checks and writes whole meshes: its inputs get this many
#: times the per-input time limit.
SLOWER = 3


def judge_cli(case: Case, timeout: float) -> Outcome:
    argv = case.payload["argv"]
    timeout *= SLOWER
    digests = {p: file_digest(p) for p in case.files}
    if case.payload.get("subprocess"):
        status, out, err, exc, fired = run_subprocess(
            argv, timeout, case.payload["cwd"]
        )
    else:
        status, out, err, exc, fired = run_main(argv, timeout)
    if any(file_digest(p) != d for p, d in digests.items()):
        return Outcome("mutated", "the command changed its input file")
    if fired or exc is not None:
        outcome = classify_exception(exc, fired)
        if outcome.kind == "hang":
            return outcome
        return Outcome("traceback", f"main raised {outcome.detail}")
    bad = _output_fault(status, out, err, argv)
    if bad:
        return Outcome("traceback", bad)
    stray = _stray(case)
    if stray:
        return Outcome("stray", stray)
    wrong = _disagrees(case, status, err)
    if wrong:
        return Outcome("wrong", wrong)
    return Outcome("valid" if status in (0, 1) else "error", f"exit {status}")


def _output_fault(status, out: str, err: str, argv) -> str | None:
    if "Traceback" in err or "Traceback" in out or "INTERNAL ERROR" in err:
        return f"exit {status}, a traceback: {err.strip().splitlines()[-1:]}"
    raw = RAW_CONTROL.search(out) or RAW_CONTROL.search(err)
    if raw:
        return f"raw control character {raw.group()!r} printed"
    if status not in (0, 1, 2):
        return f"exit status {status}"
    usage = err.startswith("usage:")
    lines = [line for line in err.splitlines() if line.strip()]
    if status == 2 and not lines:
        return "exit 2 with nothing on stderr"
    if status == 2 and not usage and argv[0] == "check":
        n_files = sum(1 for a in argv if Path(a).suffix and Path(a).exists())
        if len(lines) > max(1, n_files):
            return f"{len(lines)} lines on stderr for one error: {lines[:3]}"
    if status == 2 and not usage and argv[0] != "check" and len(lines) > 1:
        return f"{len(lines)} lines on stderr for one error: {lines[:3]}"
    if usage and "error:" not in lines[-1]:
        return f"a usage message without its error line: {lines[-1:]}"
    if "--json" in argv and argv[0] == "check" and not usage and status in (0, 1, 2):
        try:
            json.loads(out)
        except ValueError:
            return f"--json asked, stdout is not JSON: {out[:120]!r}"
    return None


def _stray(case: Case) -> str | None:
    outdir = case.payload.get("outdir")
    if not outdir:
        return None
    left = [p.name for p in Path(outdir).iterdir() if p.name != _out_name(case)]
    return f"left in the output directory: {left}" if left else None


def _out_name(case: Case) -> str:
    argv = case.payload["argv"]
    return Path(argv[argv.index("-o") + 1]).name


def _disagrees(case: Case, status, err: str) -> str | None:
    """The exit status against the library's reading of the same file."""
    from tests.fuzz.files import read_file

    argv, fmt = case.payload["argv"], case.payload.get("format")
    if status not in (0, 1, 2) or err.startswith("usage:") or fmt is None:
        return None
    expect = case.payload.get("expect")
    if argv[0] == "check" and len(case.files) == 1:
        _, exc, fired = guarded(lambda: read_file(case.files[0], fmt), 30)
        library_reads = exc is None and not fired
        if "--layer" in argv:
            return None  # a layer asked for may be absent: an error of its own
        if not library_reads and status != 2 and not fired:
            name = case.files[0].name
            return f"the library refuses {name} ({exc}), check exits {status}"
        if expect == "error" and status != 2:
            return f"check exits {status} on a file due to be an error"
    if argv[0] == "clean" and status in (0, 1):
        out = Path(argv[argv.index("-o") + 1])
        ofmt = (
            argv[argv.index("--format") + 1] if "--format" in argv else out.suffix[1:]
        )
        _, exc, _ = guarded(lambda: read_file(out, ofmt), 30)
        if exc is not None:
            return f"clean exited {status} but its output does not read back: {exc}"
    return None


def targets():
    from tests.fuzz.files import FileTarget

    return [
        FileTarget("cli.check", "cli", make_check, judge_cli, weight=3.0),
        FileTarget("cli.clean", "cli", make_clean, judge_cli, weight=2.0),
        FileTarget("cli.compare", "cli", make_compare, judge_cli, weight=1.0),
        FileTarget("cli.subprocess", "cli", make_subprocess, judge_cli, weight=0.1),
    ]
