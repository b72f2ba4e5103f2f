"""``geoml-math check --jobs N``: files checked in parallel processes, the
output byte for byte what one job prints (geoml_math._cli_jobs)."""

from __future__ import annotations

import json
import os
import pickle
import signal
import subprocess
import sys
import time
from functools import partial

import pytest

from geoml_math import _cli_jobs
from geoml_math._cli_jobs import in_order
from geoml_math._cli_parser import build_parser
from geoml_math.cli import check_entry, main
from tests.conftest import FIXTURES, ROOT

REAL = FIXTURES / "real"

#: The slowest first, an unreadable one and a missing one among them: the
#: order printed is still the order given.
FILES = [
    REAL / "shafts_small.dxf",
    REAL / "104.dxf",
    FIXTURES / "broken" / "does-not-exist.stl",
    REAL / "Fault.dxf",
    REAL / "7_8ths_cube.stl",
]


def _run(capsys, *argv):
    status = main([str(a) for a in argv])
    out, err = capsys.readouterr()
    return status, out, err


@pytest.mark.parametrize("json_flag", [[], ["--json"]])
def test_jobs_print_byte_for_byte_what_one_job_prints(capsys, json_flag):
    one = _run(capsys, "check", *json_flag, *FILES)
    two = _run(capsys, "check", "--jobs", "2", *json_flag, *FILES)
    assert two == one
    assert one[0] == 2  # a file unreadable
    if json_flag:
        files = [e["file"] for e in json.loads(one[1])["files"]]
        assert files == [str(f) for f in FILES]
    else:
        assert "does-not-exist.stl: ERROR" in one[2]


def _square_slowest_first(x):
    time.sleep(0.5 if x == 0 else 0.0)
    return x * x


def _fail_on_two(x):
    if x == 2:
        raise ValueError(f"item {x}")
    return x


def test_results_come_in_the_order_given_and_progress_counts_files():
    seen = []
    out = list(
        in_order(
            _square_slowest_first,
            range(4),
            jobs=2,
            progress=lambda *a: seen.append(a),
        )
    )
    assert out == [0, 1, 4, 9]
    assert seen[0] == ("files", 0, 4)
    assert sorted(seen[1:]) == [("files", k, 4) for k in (1, 2, 3, 4)]


def test_a_workers_error_is_raised_in_its_turn():
    got = []
    with pytest.raises(ValueError, match="item 2"):
        for result in in_order(_fail_on_two, range(5), jobs=2):
            got.append(result)
    assert got == [0, 1]


def test_one_job_or_one_file_starts_no_process(monkeypatch):
    def refuse(*args, **kwargs):
        raise AssertionError("a process pool was started")

    import concurrent.futures

    monkeypatch.setattr(concurrent.futures, "ProcessPoolExecutor", refuse)
    assert list(in_order(abs, [-1, -2], jobs=1)) == [1, 2]
    assert list(in_order(abs, [-5], jobs=8)) == [5]


def test_the_work_of_one_file_is_picklable():
    args = build_parser().parse_args(["check", "--jobs", "2", "x.dxf"])
    work = pickle.loads(pickle.dumps(partial(check_entry, args=args)))
    entry = work(str(REAL / "Fault.dxf"))
    assert entry["file"] == str(REAL / "Fault.dxf") and entry["defects"] == []
    assert work("nothing.obj")["error"].startswith("nothing.obj")


def test_workers_ignore_ctrl_c_and_the_parent_stops_them():
    # The parent gets Ctrl-C as the workers would: they ignore it, so that
    # only the parent speaks (one line) and it ends them.
    before = signal.getsignal(signal.SIGINT)
    try:
        _cli_jobs._ignore_interrupts()
        assert signal.getsignal(signal.SIGINT) is signal.SIG_IGN
    finally:
        signal.signal(signal.SIGINT, before)


def _workers(pid: int) -> list[int]:
    """The pool's processes among ``pid``'s children (not the resource
    tracker multiprocessing also starts)."""
    tasks = f"/proc/{pid}/task"
    found = []
    for task in os.listdir(tasks):
        with open(f"{tasks}/{task}/children") as fh:
            found += [int(c) for c in fh.read().split()]
    workers = []
    for child in found:
        try:
            with open(f"/proc/{child}/cmdline", "rb") as fh:
                if b"resource_tracker" not in fh.read():
                    workers.append(child)
        except FileNotFoundError:
            pass
    return workers


def _gone(pid: int) -> bool:
    try:
        with open(f"/proc/{pid}/stat") as fh:
            return fh.read().rsplit(")", 1)[1].split()[0] == "Z"  # a zombie
    except FileNotFoundError:
        return True


@pytest.mark.skipif(not os.path.exists("/proc/self/task"), reason="needs /proc")
def test_ctrl_c_during_jobs_is_one_line_and_leaves_no_worker():
    # enough files that the run is still going when Ctrl-C comes, however
    # quiet the machine (40 were all checked within the second on one)
    files = [str(REAL / "shafts_small.dxf")] * 2000
    proc = subprocess.Popen(
        [sys.executable, "-m", "geoml_math", "check", "-q", "--jobs", "2", *files],
        cwd=ROOT,
        stdout=subprocess.PIPE,
        stderr=subprocess.PIPE,
        start_new_session=True,  # Ctrl-C reaches the whole group, as here
    )
    try:
        deadline = time.monotonic() + 60
        while len(_workers(proc.pid)) < 2 and time.monotonic() < deadline:
            time.sleep(0.1)
        workers = _workers(proc.pid)
        assert len(workers) >= 2
        time.sleep(1.0)  # the workers are busy with files
        assert proc.poll() is None, "the check ended before Ctrl-C"
        os.killpg(proc.pid, signal.SIGINT)
        out, err = proc.communicate(timeout=60)
    finally:
        if proc.poll() is None:
            os.killpg(proc.pid, signal.SIGKILL)
    assert proc.returncode == 130, err
    assert err.decode().strip() == "geoml-math check: stopped by Ctrl-C"
    assert all(_gone(pid) for pid in workers)


class _FakeTerminal:
    """A text stream that says it is a terminal."""

    def __init__(self):
        self.text = []

    def write(self, s):
        self.text.append(s)
        return len(s)

    def flush(self):
        pass

    def isatty(self):
        return True


def test_on_a_terminal_one_bar_counts_the_files(capsys, monkeypatch):
    from geoml_math import _cli_progress

    terminal = _FakeTerminal()
    monkeypatch.setattr(_cli_progress, "DELAY", 0.0)
    monkeypatch.setattr(sys, "stderr", terminal)
    files = [str(REAL / "Fault.dxf"), str(REAL / "104.dxf")]
    assert main(["check", "--jobs", "2", "--json", *files]) == 1
    drawn = "".join(terminal.text)
    assert "check: files" in drawn and "2/2" in drawn
    assert len(json.loads(capsys.readouterr().out)["files"]) == 2
