"""The progress display of geoml-math (geoml_math._cli_progress): a tqdm bar
on a terminal's stderr naming each phase, nothing at all elsewhere."""

from __future__ import annotations

import io
import os
import subprocess
import sys

import pytest

from geoml_math import _cli_progress
from geoml_math._cli_progress import Progress, is_terminal
from geoml_math.cli import main
from tests.conftest import FIXTURES, ROOT

SHAFT = FIXTURES / "real" / "shafts_small.dxf"


class FakeTerminal(io.StringIO):
    """A text stream that says it is a terminal."""

    def isatty(self):
        return True


@pytest.fixture
def tty_stderr(monkeypatch, capsys):
    """A function replacing stderr by a fake terminal, bars drawn at once.

    Called in the test, not here: capsys puts its own stderr back in place
    when the test's call begins."""

    def replace():
        fake = FakeTerminal()
        monkeypatch.setattr(_cli_progress, "DELAY", 0.0)
        monkeypatch.setattr(sys, "stderr", fake)
        return fake

    return replace


def test_check_on_a_terminal_shows_a_tqdm_bar_naming_the_file_and_phases(tty_stderr):
    terminal = tty_stderr()
    assert main(["check", str(SHAFT)]) == 1
    drawn = terminal.getvalue()
    for phase in ("reading", "entities", "weld", "intersections", "layers"):
        assert f"shafts_small.dxf: {phase}" in drawn, phase
    assert "|" in drawn and "it/s" not in drawn  # tqdm's bar, in our units
    assert drawn.endswith("\r")  # the line cleared: the table stands alone


def test_clean_on_a_terminal_moves_through_its_phases_in_order(tty_stderr, tmp_path):
    terminal = tty_stderr()
    main(["clean", str(SHAFT), "-o", str(tmp_path / "out.dxf")])
    drawn = terminal.getvalue()
    phases = [
        "reading",
        "checking: weld",
        "checking: components",
        "repairing",
        "rechecking: weld",
        "writing",
    ]
    at = [drawn.index(f"shafts_small.dxf: {p}") for p in phases]
    assert at == sorted(at)


def test_quiet_draws_nothing_even_on_a_terminal(tty_stderr, tmp_path):
    terminal = tty_stderr()
    main(["check", "-q", str(SHAFT)])
    main(["clean", "-q", str(SHAFT), "-o", str(tmp_path / "out.dxf")])
    assert terminal.getvalue() == ""


def test_a_redirected_stderr_gets_no_bar_and_no_carriage_return(monkeypatch, capsys):
    monkeypatch.setattr(_cli_progress, "DELAY", 0.0)
    main(["check", str(SHAFT)])
    out, err = capsys.readouterr()
    assert err == "" and "\r" not in out


_RUN = (
    "import sys; from geoml_math import _cli_progress; "
    "_cli_progress.DELAY = 0.0; from geoml_math.cli import main; "
    "sys.exit(main(sys.argv[1:]))"
)


def test_a_log_file_of_a_real_run_holds_no_carriage_return(tmp_path):
    log = tmp_path / "log.txt"
    with open(log, "wb") as fh:
        done = subprocess.run(
            [sys.executable, "-c", _RUN, "check", str(SHAFT)],
            stdout=fh,
            stderr=subprocess.STDOUT,
            cwd=ROOT,
            timeout=120,
        )
    assert done.returncode == 1
    text = log.read_bytes()
    assert b"\r" not in text and b"shafts_small.dxf" in text


def _on_a_terminal(*argv) -> tuple[int, bytes]:
    """Run geoml-math with stderr on a pseudo-terminal: status, what it drew."""
    import fcntl
    import struct
    import termios

    main_fd, child_fd = os.openpty()
    # A new pseudo-terminal is 0 columns wide, where tqdm draws nothing.
    fcntl.ioctl(child_fd, termios.TIOCSWINSZ, struct.pack("HHHH", 24, 100, 0, 0))
    try:
        done = subprocess.run(
            [sys.executable, "-c", _RUN, *map(str, argv)],
            stdout=subprocess.DEVNULL,
            stderr=child_fd,
            cwd=ROOT,
            timeout=120,
        )
        os.close(child_fd)
        drawn = b""
        while True:
            try:
                chunk = os.read(main_fd, 65536)
            except OSError:  # EIO: the terminal's other end closed, all read
                break
            if not chunk:
                break
            drawn += chunk
    finally:
        os.close(main_fd)
    return done.returncode, drawn


@pytest.mark.skipif(not hasattr(os, "openpty"), reason="needs a pseudo-terminal")
def test_a_real_terminal_gets_the_bar_and_quiet_silences_it():
    status, drawn = _on_a_terminal("check", SHAFT)
    assert status == 1
    assert b"shafts_small.dxf: reading" in drawn and b"\r" in drawn
    status, drawn = _on_a_terminal("check", "-q", SHAFT)
    assert status == 1 and drawn == b""


def test_the_bar_escapes_a_file_name_holding_terminal_controls():
    stream = FakeTerminal()
    with Progress("pit\x1b]0;owned\x07.dxf", quiet=False, stream=stream, delay=0) as p:
        p("parsing", 10, 100)
    drawn = stream.getvalue()
    assert "\x1b" not in drawn and "\x07" not in drawn
    assert "pit\\x1b]0;owned\\x07.dxf: reading" in drawn


def _tqdm_version():
    import tqdm

    return tuple(int(p) for p in tqdm.__version__.split(".")[:2])


# tqdm 4.67-4.68 (the floor) overflow formatting the ETA just after a phase
# starts; the display swallows that (a bar is never worth a failed command),
# so what is drawn there differs: the drawing is pinned on current tqdm.
@pytest.mark.skipif(_tqdm_version() < (4, 70), reason="pinned on tqdm 4.70's drawing")
def test_each_phase_counts_from_zero_in_its_own_unit_with_an_eta():
    stream = FakeTerminal()
    with Progress("big.dxf", quiet=False, stream=stream, delay=0) as p:
        p("parsing", 512 * 1024, 1024 * 1024)
        p("entities", 250, 1000)
        p("weld", 3, 0)  # a phase of unknown length: a count, no ETA
    lines = stream.getvalue().split("\r")
    reading = next(x for x in lines if "reading" in x and "512k" in x)
    assert "50%" in reading and "1.00M" in reading and "<" in reading  # ETA
    entities = next(x for x in lines if "entities:" in x and "250/1000" in x)
    assert "25%" in entities
    assert any("big.dxf: weld: 3 steps" in x for x in lines)


def test_nothing_is_drawn_before_the_delay():
    stream = FakeTerminal()
    with Progress("f.dxf", quiet=False, stream=stream, delay=60) as p:
        p("parsing", 50, 100)
        p("entities", 10, 10)
    assert stream.getvalue() == ""


@pytest.mark.parametrize("quiet", [True, False])
def test_no_bar_when_quiet_or_not_a_terminal(quiet):
    stream = FakeTerminal() if quiet else io.StringIO()
    with Progress("f.dxf", quiet=quiet, stream=stream, delay=0) as p:
        p("parsing", 50, 100)
    assert stream.getvalue() == ""


def test_a_closed_or_odd_stream_is_no_terminal():
    closed = io.StringIO()
    closed.close()
    assert not is_terminal(closed)
    assert not is_terminal(object())
    assert is_terminal(FakeTerminal())
