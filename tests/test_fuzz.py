"""The project's fuzz suite (tests/fuzz, docs/fuzzing.rst): its quick mode
finds nothing, and its oracle catches each failure class it counts.

The quick mode (a few hundred inputs, fixed seed) runs in worker processes
as ``python -m tests.fuzz --quick`` would; the long mode (5,000 inputs or
more) is run by hand.  The oracle tests feed the judges a fake target or
file that commits one failure each, so a judge that stopped seeing its
class fails here.
"""

from __future__ import annotations

import random
import re
import time

import numpy as np
import pytest

from tests.fuzz import arrays, cli, files, run
from tests.fuzz.core import FAILURES, Case, classify_exception, guarded

QUICK_SEED = 20261220


def test_the_quick_mode_finds_nothing(tmp_path, capsys):
    status = run.main(["--quick", "--seed", str(QUICK_SEED), "--out", str(tmp_path)])
    printed = capsys.readouterr().out
    total = next(line for line in printed.splitlines() if line.startswith("TOTAL"))
    counts = dict(zip(run.COLUMNS, map(int, total.split()[1 : 1 + len(run.COLUMNS)])))
    assert counts["tried"] >= 250, printed
    assert {k: counts[k] for k in FAILURES} == dict.fromkeys(FAILURES, 0), printed
    assert status == 0, printed


# --- the oracle, one failure class at a time ------------------------------------------


def _fake(call, finite=True):
    return arrays.ArrayTarget("fake", call, draw=None, finite=finite)


def _judge(call, *args, valid=True, finite=True, timeout=5.0):
    case = Case("fake", 0, "", valid, payload=(list(args), {}))
    return arrays.run_array_case(_fake(call, finite), case, timeout).kind


def test_a_call_past_its_time_limit_is_a_hang_even_if_it_catches_everything():
    def stubborn():
        try:
            time.sleep(5)
        except Exception:  # the Hang is a BaseException: not caught here
            return "swallowed"

    assert _judge(stubborn, timeout=0.2) == "hang"


def test_a_call_starved_of_cpu_is_not_a_hang_until_three_limits_pass():
    # 0.3 s asleep spends no CPU: past the 0.2 s limit on the clock only
    assert _judge(lambda: time.sleep(0.3), timeout=0.2) == "valid"


def test_a_call_burning_cpu_past_its_limit_is_a_hang():
    def burn():
        while True:
            pass

    assert _judge(burn, timeout=0.2) == "hang"


def test_value_and_type_errors_are_clean_and_others_foreign():
    def raises(exc):
        raise exc

    assert _judge(raises, ValueError("points: NaN")) == "error"
    assert _judge(raises, TypeError("points: str")) == "error"
    assert _judge(raises, KeyError("x")) == "foreign"
    assert _judge(raises, MemoryError()) == "foreign"
    assert _judge(raises, np.linalg.LinAlgError("singular")) == "foreign"


def test_writing_into_an_argument_is_a_mutation():
    def writes(a):
        a[0] = 99.0
        return a.sum()

    assert _judge(writes, np.zeros(3)) == "mutated"
    assert _judge(lambda a: a.sum(), np.array([np.nan, 1.0]), valid=False) == "nan_out"


def test_non_finite_output_from_finite_input_is_a_wrong_answer():
    assert _judge(lambda a: a + np.inf, np.ones(2)) == "wrong"
    assert _judge(lambda a: a * np.nan, np.ones(2), valid=False) == "nan_out"
    assert _judge(lambda a: a * np.nan, np.ones(2), finite=False) == "valid"


def test_a_reader_error_that_does_not_name_the_file_is_unclear(tmp_path, monkeypatch):
    path = tmp_path / "x.obj"
    path.write_bytes(b"v 0 0 0\n")
    case = Case("read", 0, "", payload={"format": "obj"}, files=[path])

    def vague(p, fmt):
        raise ValueError("cannot parse line 1")

    monkeypatch.setattr(files, "read_file", vague)
    assert files.judge_read(case, 120).kind == "unclear"

    def named(p, fmt):
        raise ValueError(f"{p}: cannot parse line 1")

    monkeypatch.setattr(files, "read_file", named)
    assert files.judge_read(case, 120).kind == "error"


def test_a_file_read_where_an_error_was_due_is_a_wrong_answer(tmp_path):
    path = tmp_path / "x.off"
    path.write_bytes(b"OFF\n3 1 0\n0 0 0\n1 0 0\n0 1 0\n3 0 1 2\n")
    case = Case(
        "read", 0, "", payload={"format": "off", "expect": "error"}, files=[path]
    )
    assert files.judge_read(case, 120).kind == "wrong"
    case.payload["expect"] = 2
    assert files.judge_read(case, 120).kind == "wrong"
    case.payload["expect"] = 1
    assert files.judge_read(case, 120).kind == "valid"


@pytest.mark.parametrize(
    ("status", "err", "verdict"),
    [
        (2, "x.stl: ERROR: x.stl: truncated at byte 84\n", None),
        (2, "Traceback (most recent call last):\n  ...\nKeyError: 'x'\n", "traceback"),
        (2, "geoml-math check: INTERNAL ERROR (a bug)\n", "traceback"),
        (0, "layer \x1b]0;pwned\x07 has 3 faces\n", "raw control"),
        (2, "", "nothing on stderr"),
        (2, "usage: geoml-math check ...\ngeoml-math check: error: bad\n", None),
        (3, "", "exit status"),
    ],
)
def test_the_command_oracle_sees_tracebacks_and_raw_control_characters(
    status, err, verdict
):
    found = cli._output_fault(status, "", err, ["check", "x.stl"])
    if verdict is None:
        assert found is None
    else:
        assert found is not None and verdict in found


def test_one_seed_and_index_make_the_same_file_again(tmp_path):
    make = files._mutated_case("dxf")
    a = make(random.Random("7/read.dxf.mutated/3"), 3, tmp_path / "a")
    b = make(random.Random("7/read.dxf.mutated/3"), 3, tmp_path / "b")
    assert a.describe == b.describe
    assert a.files[0].read_bytes() == b.files[0].read_bytes()


@pytest.fixture(autouse=True)
def _dirs(tmp_path):
    for name in ("a", "b"):
        (tmp_path / name).mkdir()


def test_the_watchdog_leaves_no_alarm_behind():
    result, exc, fired = guarded(lambda: 42, 0.05)
    time.sleep(0.1)  # an alarm left armed would fire here
    assert (result, exc, fired) == (42, None, False)
    assert classify_exception(ValueError("x"), True).kind == "hang"


def test_every_failure_class_is_a_column_of_the_table():
    table, totals = run.summary(
        [{"t": "x", "i": 0, "outcome": kind, "s": 0.1} for kind in FAILURES]
    )
    assert all(totals[kind] == 1 for kind in FAILURES)
    assert re.search(r"^TOTAL", table, re.M)
