"""The fuzz runner: ``python -m tests.fuzz --seed S --n N [--quick | --long]``.

The targets come in groups (``api``: the NumPy functions; ``tf``: rbf,
interpolate and tf; ``files``: the readers; ``cli``: the command in process
and through ``python -m geoml_math``; ``faults``: killed writes and odd
output paths).  Each group runs in a worker process of its own, which
writes one JSON line before and one after every input to a progress file.
The parent watches that file: a worker silent on one input for longer than
the hard limit (a C call the in-process alarm cannot interrupt) is killed,
the input counted as a hang and its reproducer kept, and a new worker
resumes after it; a worker that dies (a segfault) has its input counted as
foreign.  At the end the parent prints the summary table and a reproducer
line per failure, and exits 1 if any failure class is not 0.

Inputs are numbered per target from 0.  File inputs are drawn from
``random.Random(f"{seed}/{target}/{index}")``, so one input is remade alone;
array inputs are Hypothesis examples under ``@seed``, replayed in order.
``--only NAME --index I`` runs exactly one input (printed in full).
"""

from __future__ import annotations

import argparse
import itertools
import json
import os
import pickle
import re
import resource
import shutil
import subprocess
import sys
import tempfile
import time
import traceback
from pathlib import Path

from tests.fuzz.core import FAILURES, FINE, INFO, Case, Outcome

ROOT = Path(__file__).resolve().parents[2]
GROUPS = ("api", "tf", "files", "cli", "faults")
QUICK_N, LONG_N = 300, 5000

#: Generators left out of the quick mode (still in the long mode) because
#: the class they find is not fixed yet; each named in the report.  A name
#: ending in "/extremes" keeps the target but leaves the finite extremes
#: (1e308, subnormals) out of its inputs.
QUICK_SKIP: set[str] = set()  # every class the long runs found is fixed


# --- the targets of a group ---------------------------------------------------


def group_targets(group: str):
    """The targets of ``group``, in their fixed order."""
    if group in ("api", "tf"):
        from tests.fuzz import arrays

        return [t for t in arrays.targets() if t.tf == (group == "tf")]
    if group in ("files", "cli"):
        from tests.fuzz import files

        return [t for t in files.targets() if t.group == group]
    from tests.fuzz import faults

    return faults.targets()


def all_target_names() -> dict[str, list[str]]:
    names = {}
    for group in GROUPS:
        try:
            names[group] = [t.name for t in group_targets(group)]
        except ImportError:
            names[group] = []
    return names


def plan(args) -> dict[str, dict[str, int]]:
    """``{group: {target: inputs}}``: ``--n`` shared by the weights of every
    target (selected or not, so that ``--only`` replays the same inputs)."""
    weights, chosen = {}, {}
    for group in GROUPS:
        for t in group_targets(group):
            weights[t.name] = t.weight
            if args.groups and group not in args.groups:
                continue
            if args.only and not re.search(args.only, t.name):
                continue
            if args.exclude and re.search(args.exclude, t.name):
                continue
            if args.quick and t.name in QUICK_SKIP:
                continue
            chosen.setdefault(group, []).append(t.name)
    total = sum(weights.values()) or 1.0
    return {
        g: {name: max(1, round(args.n * weights[name] / total)) for name in names}
        for g, names in chosen.items()
    }


# --- the worker: one group, in order ----------------------------------------------


class Worker:
    """Runs the inputs of one group and writes their outcomes."""

    def __init__(self, args, progress: Path):
        self.args = args
        self.progress = progress.open("a", buffering=1)
        self.out = Path(args.out)
        self.current = self.out / "_current"
        self.current.mkdir(parents=True, exist_ok=True)
        self.work = Path(tempfile.mkdtemp(prefix="geoml-fuzz-"))
        self.started = time.monotonic()

    def emit(self, **record):
        self.progress.write(json.dumps(record) + "\n")

    def keep(self, case: Case):
        """Copy the input of ``case`` where its reproducer says."""
        stem = f"{case.target}-{case.index}"
        for old in self.current.iterdir():
            old.unlink()
        try:
            with (self.current / f"{stem}.pkl").open("wb") as f:
                pickle.dump(case.payload, f)
        except Exception:
            (self.current / f"{stem}.txt").write_text(repr(case.payload)[:100000])
        for path in case.files:
            if path.is_file() and not path.is_symlink():
                shutil.copyfile(path, self.current / f"{stem}-{path.name}")

    def record(self, case: Case, outcome: Outcome):
        self.emit(
            t=case.target,
            i=case.index,
            s=round(time.monotonic() - self.started, 3),
            outcome=outcome.kind,
            detail=outcome.detail,
            describe=case.describe,
        )
        if outcome.kind in FAILURES:
            for f in self.current.iterdir():
                shutil.copyfile(f, self.out / f.name)
        if self.args.verbose:
            print(f"{case.target}[{case.index}] {outcome.kind}: {outcome.detail}")

    def run_group(self, group: str, counts: dict[str, int], resume=None):
        skip_until = None
        if resume:
            skip_until = resume
        for target in group_targets(group):
            if target.name not in counts:
                continue
            n = counts[target.name]
            first = 0
            if skip_until:
                if target.name != skip_until[0]:
                    continue
                first = skip_until[1] + 1
                skip_until = None
            last = n
            if self.args.index is not None:
                first, last = self.args.index, self.args.index + 1
            if first >= last:
                continue
            if hasattr(target, "draw"):
                self._run_hypothesis(target, first, last, n)
            else:
                for i in range(first, last):
                    self._run_index(target, i)

    def _run_index(self, target, i: int):
        import random

        rng = random.Random(f"{self.args.seed}/{target.name}/{i}")
        case_dir = self.work / f"{target.name}-{i}"
        case_dir.mkdir(parents=True, exist_ok=True)
        try:
            case = target.make(rng, i, case_dir)
            self.keep(case)
            self.started = time.monotonic()
            self.emit(t=target.name, i=i, start=True, describe=case.describe)
            outcome = target.run(case, self.args.timeout)
        except Exception:
            case = Case(target.name, i, "generator failed")
            outcome = Outcome("foreign", "FUZZER: " + traceback.format_exc(limit=3))
        self.record(case, outcome)
        shutil.rmtree(case_dir, ignore_errors=True)

    def _run_hypothesis(self, target, first: int, last: int, n: int):
        from hypothesis import HealthCheck, Phase, given, settings
        from hypothesis import seed as hseed

        from tests.fuzz.arrays import call_strategy, run_array_case

        counter = itertools.count()
        extremes = not (self.args.quick and f"{target.name}/extremes" in QUICK_SKIP)

        @settings(
            max_examples=n,
            database=None,
            phases=[Phase.generate],
            deadline=None,
            suppress_health_check=list(HealthCheck),
            print_blob=False,
        )
        @hseed(_seed_of(self.args.seed, target.name))
        @given(call_strategy(target, finite_extremes=extremes))
        def body(case):
            i = next(counter)
            if i < first or i >= last:
                return
            case.index = i
            self.keep(case)
            self.started = time.monotonic()
            self.emit(t=target.name, i=i, start=True, describe=case.describe)
            self.record(case, run_array_case(target, case, self.args.timeout))

        body()


def _seed_of(seed: int, name: str) -> int:
    import zlib

    return (seed * 1_000_003 + zlib.crc32(name.encode())) % (2**32)


def limit_memory(extra_gb: float):
    """Cap this process's address space at its current size plus ``extra_gb``:
    a size that is not refused then ends in MemoryError here, not in the
    machine's swap."""
    if extra_gb <= 0:
        return
    size = 0
    with open("/proc/self/status") as f:
        for line in f:
            if line.startswith("VmSize:"):
                size = int(line.split()[1]) * 1024
    cap = size + int(extra_gb * 2**30)
    hard = resource.getrlimit(resource.RLIMIT_AS)[1]
    if hard != resource.RLIM_INFINITY:
        cap = min(cap, hard)
    resource.setrlimit(resource.RLIMIT_AS, (cap, hard))


def worker_main(args) -> int:
    group = args.worker
    if args.quick:
        os.environ["GEOML_FUZZ_QUICK"] = "1"  # the command's sources follow QUICK_SKIP
    counts = json.loads(args.plan_json)
    if group == "tf":
        os.environ.setdefault("TF_CPP_MIN_LOG_LEVEL", "3")
        import tensorflow  # noqa: F401 - loaded before the memory cap

    group_targets(group)  # import before the cap too
    if group in ("files", "cli", "faults"):  # not on the first input's clock
        import ezdxf  # noqa: F401
        import trimesh  # noqa: F401

        import geoml_math.cli  # noqa: F401
    import warnings

    # As in the test suite (pyproject.toml): the library's RuntimeWarnings
    # (an overflow, an invalid value) are errors; its GeomlWarnings are not.
    warnings.filterwarnings("error", category=RuntimeWarning, module=r"geoml_math")
    limit_memory(args.memory_gb)
    worker = Worker(args, Path(args.progress))
    resume = None
    if args.resume:
        name, _, index = args.resume.rpartition(":")
        resume = (name, int(index))
    worker.run_group(group, counts, resume)
    shutil.rmtree(worker.work, ignore_errors=True)
    return 0


# --- the parent: workers, their supervision, the table ----------------------------


def supervise(args, group: str, counts: dict[str, int], progress: Path) -> list[dict]:
    """Run ``group`` in worker processes until every input has an outcome."""
    resume = None
    from tests.fuzz.cli import SLOWER
    from tests.fuzz.core import STARVED_LIMIT

    # past the longest in-process alarm (a command starved of CPU) by 30 s
    hard = STARVED_LIMIT * SLOWER * args.timeout + 30
    while True:
        cmd = [
            sys.executable,
            "-m",
            "tests.fuzz",
            "--worker",
            group,
            "--plan-json",
            json.dumps(counts),
            "--seed",
            str(args.seed),
            "--timeout",
            str(args.timeout),
            "--memory-gb",
            str(args.memory_gb),
            "--out",
            str(args.out),
            "--progress",
            str(progress),
        ]
        if args.index is not None:
            cmd += ["--index", str(args.index)]
        if resume:
            cmd += ["--resume", resume]
        if args.quick:
            cmd.append("--quick")
        if args.verbose:
            cmd.append("--verbose")
        env = dict(os.environ, PYTHONPATH=str(ROOT), TF_CPP_MIN_LOG_LEVEL="3")
        log = Path(args.out) / f"worker-{group}.log"
        with log.open("ab") as stderr:  # a file, not a pipe: it never fills up
            worker = subprocess.Popen(
                cmd, cwd=ROOT, env=env, stderr=None if args.verbose else stderr
            )
        stuck = None
        while worker.poll() is None:
            time.sleep(0.25)
            last = _last_record(progress)
            if last and last.get("start"):
                age = time.time() - progress.stat().st_mtime
                if age > hard:
                    stuck = last
                    worker.kill()
                    worker.wait()
                    break
        err = log.read_text(errors="replace")[-5000:] if log.exists() else ""
        last = _last_record(progress)
        if stuck is None and worker.returncode == 0:
            return
        if last is None or not last.get("start"):  # died between inputs
            print(f"fuzz worker {group} exited {worker.returncode}:\n{err[-3000:]}")
            return
        kind = "hang" if stuck else "foreign"
        detail = (
            f"killed after {hard:g} s without an answer (the alarm did not fire)"
            if stuck
            else f"the worker died (status {worker.returncode}): {err[-500:]}"
        )
        with progress.open("a") as f:
            f.write(
                json.dumps(
                    dict(
                        t=last["t"],
                        i=last["i"],
                        outcome=kind,
                        detail=detail,
                        describe=last.get("describe", ""),
                    )
                )
                + "\n"
            )
        current = Path(args.out) / "_current"
        for f in current.iterdir() if current.is_dir() else ():
            shutil.copyfile(f, Path(args.out) / f.name)
        resume = f"{last['t']}:{last['i']}"


def _last_record(progress: Path):
    try:
        with progress.open("rb") as f:
            f.seek(0, 2)
            size = f.tell()
            f.seek(max(0, size - 65536))
            lines = f.read().splitlines()
    except OSError:
        return None
    for line in reversed(lines):
        try:
            return json.loads(line)
        except ValueError:
            continue
    return None


def read_outcomes(progress: Path) -> list[dict]:
    out = []
    for line in progress.read_text().splitlines():
        try:
            rec = json.loads(line)
        except ValueError:
            continue
        if "outcome" in rec:
            out.append(rec)
    return out


COLUMNS = ("tried", *FINE, *FAILURES, *INFO)


def summary(records: list[dict]) -> tuple[str, dict]:
    """The table (text) and the totals."""
    rows: dict[str, dict[str, int]] = {}
    for rec in records:
        row = rows.setdefault(rec["t"], dict.fromkeys(COLUMNS, 0))
        row.setdefault("secs", 0.0)
        row["tried"] += 1
        row[rec["outcome"]] += 1
        row["secs"] += rec.get("s", 0.0)
    totals = dict.fromkeys(COLUMNS, 0)
    totals["secs"] = 0.0
    for row in rows.values():
        for k in (*COLUMNS, "secs"):
            totals[k] += row[k]
    width = max([len("target"), *map(len, rows)]) + 1
    head = "target".ljust(width) + "".join(f"{c:>10}" for c in COLUMNS) + "      secs"
    lines = [head, "-" * len(head)]
    for name, row in rows.items():
        lines.append(
            name.ljust(width)
            + "".join(f"{row[c]:>10}" for c in COLUMNS)
            + f"{row['secs']:>10.1f}"
        )
    lines.append("-" * len(head))
    lines.append(
        "TOTAL".ljust(width)
        + "".join(f"{totals[c]:>10}" for c in COLUMNS)
        + f"{totals['secs']:>10.1f}"
    )
    return "\n".join(lines), totals


def parse(argv=None):
    p = argparse.ArgumentParser(
        prog="python -m tests.fuzz", description=__doc__.split("\n\n")[0]
    )
    p.add_argument("--seed", type=int, default=0)
    p.add_argument(
        "--n", type=int, default=None, help="inputs in all (default: by mode)"
    )
    mode = p.add_mutually_exclusive_group()
    mode.add_argument(
        "--quick",
        action="store_true",
        help=f"{QUICK_N} inputs, known-open classes left out",
    )
    mode.add_argument(
        "--long", action="store_true", help=f"{LONG_N} inputs, every generator"
    )
    p.add_argument("--groups", nargs="*", choices=GROUPS, help="only these groups")
    p.add_argument(
        "--only", help="only targets whose name matches this regular expression"
    )
    p.add_argument(
        "--exclude", help="leave out targets matching this regular expression"
    )
    p.add_argument(
        "--index", type=int, help="run only this input of each target (with --only)"
    )
    p.add_argument(
        "--timeout", type=float, default=10.0, help="seconds per input (default 10)"
    )
    p.add_argument(
        "--memory-gb", type=float, default=6.0, help="address space a worker may add"
    )
    p.add_argument(
        "--out",
        default=str(Path(tempfile.gettempdir()) / "geoml-fuzz"),
        help="where failing inputs are written (default: $TMPDIR/geoml-fuzz)",
    )
    p.add_argument("--list", action="store_true", help="list the targets and exit")
    p.add_argument("-v", "--verbose", action="store_true")
    p.add_argument("--worker", help=argparse.SUPPRESS)
    p.add_argument("--plan-json", help=argparse.SUPPRESS)
    p.add_argument("--progress", help=argparse.SUPPRESS)
    p.add_argument("--resume", help=argparse.SUPPRESS)
    args = p.parse_args(argv)
    if args.n is None:
        args.n = LONG_N if args.long else QUICK_N
    return args


def main(argv=None) -> int:
    args = parse(argv)
    if args.worker:
        return worker_main(args)
    if args.list:
        for group, names in all_target_names().items():
            for name in names:
                print(
                    f"{group:7} {name}"
                    + ("  (not in --quick)" if name in QUICK_SKIP else "")
                )
        return 0
    out = Path(args.out).resolve()
    out.mkdir(parents=True, exist_ok=True)
    args.out = str(out)
    progress = out / f"progress-{args.seed}-{os.getpid()}.jsonl"
    progress.unlink(missing_ok=True)
    start = time.monotonic()
    for group, counts in plan(args).items():
        supervise(args, group, counts, progress)
    records = read_outcomes(progress)
    table, totals = summary(records)
    mode = "quick" if args.quick else "long" if args.long else "custom"
    print(
        f"geoml-math fuzz: seed {args.seed}, {mode} mode, {len(records)} inputs "
        f"in {time.monotonic() - start:.0f} s"
    )
    print(table)
    failed = [r for r in records if r["outcome"] in FAILURES]
    for r in failed:
        print(
            f"FAIL {r['outcome']}: {r['t']}[{r['i']}] ({r['describe']}): "
            f"{r['detail'][:400]}\n  reproduce: python -m tests.fuzz --seed {args.seed}"
            f" --only '^{re.escape(r['t'])}$'{' --quick' if args.quick else ''}"
            f" --index {r['i']} -v   (input kept in {out}/{r['t']}-{r['i']}*)"
        )
    shutil.rmtree(out / "_current", ignore_errors=True)
    return 1 if failed else 0
