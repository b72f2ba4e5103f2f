"""The README's example runs and prints what its comments say."""

from __future__ import annotations

import contextlib
import io
import os
import re
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]


def _example():
    text = (ROOT / "README.md").read_text(encoding="utf-8")
    blocks = re.findall(r"```python\n(.*?)```", text, flags=re.S)
    assert len(blocks) == 1
    return blocks[0]


def test_readme_example_prints_what_its_comments_say(monkeypatch):
    monkeypatch.chdir(ROOT)
    out = io.StringIO()
    with contextlib.redirect_stdout(out):
        exec(compile(_example(), "README.md", "exec"), {})
    lines = out.getvalue().splitlines()
    assert lines[0] == "(0, 63)"
    assert lines[1] == "343 -> 324"
    assert lines[2] == "(0, 24)"
    assert 70.0 < float(lines[3]) < 72.0


def _readme_commands():
    readme = (ROOT / "README.md").read_text(encoding="utf-8")
    return [
        line.strip()
        for line in readme.splitlines()
        if line.startswith("    python3 -m venv")
    ]


def test_readme_gives_exactly_two_commands_one_running_the_tests():
    commands = _readme_commands()
    assert len(commands) == 2
    assert commands[1].endswith("-m pytest")


def test_ci_runs_the_readmes_test_command_as_it_stands():
    ci = (ROOT / ".ci" / "run").read_text(encoding="utf-8").splitlines()
    assert _readme_commands()[1] in [line.strip() for line in ci]
    assert os.access(ROOT / ".ci" / "run", os.R_OK)


def test_ci_also_runs_the_suite_on_the_lowest_versions_allowed():
    ci = (ROOT / ".ci" / "run").read_text(encoding="utf-8")
    assert "--resolution lowest-direct" in ci
    assert ".venv-floors/bin/python -m pytest" in ci
