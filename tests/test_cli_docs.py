"""docs/cli.rst: its examples run, show what the CLI prints, and its
description of the JSON names every field of the shipped schema."""

from __future__ import annotations

import contextlib
import io
import json
import os
import re

import pytest
from schema_check import check_schema, load_schema

from tests.conftest import FIXTURES, ROOT

PAGE = ROOT / "docs" / "cli.rst"


def _blocks(text: str) -> list[str]:
    """The code of every ``tutorial-run`` directive, in page order."""
    found = []
    for match in re.finditer(
        r"^\.\. tutorial-run::\n((?:[ \t]*\n|   .*\n)+)", text, re.M
    ):
        lines = [
            line[3:]
            for line in match.group(1).splitlines()
            if not line.strip().startswith(":hide-")
        ]
        found.append("\n".join(lines).strip("\n") + "\n")
    return found


@pytest.fixture(scope="module")
def page_output(tmp_path_factory):
    """Run the page's blocks as the docs build does: one namespace, in a
    fresh directory with ``fixtures`` reachable; what each printed."""
    cwd = tmp_path_factory.mktemp("cli-page")
    (cwd / "fixtures").symlink_to(FIXTURES, target_is_directory=True)
    namespace, printed = {"__name__": "__tutorial__"}, []
    old = os.getcwd()
    os.chdir(cwd)
    try:
        for code in _blocks(PAGE.read_text(encoding="utf-8")):
            out = io.StringIO()
            with contextlib.redirect_stdout(out):
                exec(compile(code, str(PAGE), "exec"), namespace)
            printed.append(out.getvalue())
    finally:
        os.chdir(old)
    return printed


def test_the_page_has_its_examples(page_output):
    assert len(page_output) == 8


def test_the_check_example_is_the_cli_table(page_output, capsys):
    from geoml_math.cli import main

    shown = page_output[1]
    files = ("fixtures/real/shafts_small.dxf", "fixtures/real/104.dxf")
    main(["check", *(str(ROOT / f) for f in files)])
    direct = capsys.readouterr().out.replace(str(ROOT) + "/", "")
    assert shown.splitlines()[0] == "$ geoml-math check " + " ".join(files)
    assert shown.splitlines()[1:-1] == direct.rstrip().splitlines()
    assert shown.splitlines()[-1] == "(exit status 1)"


def test_the_json_examples_are_what_check_json_prints(page_output):
    flipped = json.loads(page_output[2])
    assert flipped["schema_version"] == 1
    assert flipped["report (part)"]["no_volume"] == ["inconsistent_winding"]
    assert [d["code"] for d in flipped["defects"]] == ["reversed_edges"]
    joined = json.loads(page_output[3])
    assert joined["crossing_pairs"] == [[3, 7]]


def test_the_clean_and_compare_examples_exit_as_the_page_says(page_output):
    cube, shaft = page_output[5].split("$ ")[1:]
    assert cube.rstrip().endswith("(exit status 0)") and "no defects left" in cube
    assert shaft.rstrip().endswith("(exit status 1)") and "STILL:" in shaft
    within, refused = page_output[6].split("$ ")[1:]
    assert within.rstrip().endswith("(exit status 0)")
    assert "argument --tolerance: must be finite and >= 0" in refused
    assert refused.rstrip().endswith("(exit status 2)")


def test_the_page_names_every_field_and_code_of_the_schema():
    page = PAGE.read_text(encoding="utf-8")
    named = set(re.findall(r"``([^`]+)``", page))
    schema = load_schema()
    defs = schema["$defs"]
    fields = set()
    for name in ("check", "file", "unreadable", "report", "component", "defect"):
        fields |= set(defs[name]["properties"])
    fields |= set(defs["report"]["properties"]["bounding_box"]["properties"])
    fields |= set(defs["check"]["properties"]["summary"]["properties"])
    fields |= set(defs["defect"]["properties"]["code"]["enum"])
    fields |= set(defs["no_volume"]["items"]["enum"]) - {"no_triangles"}
    missing = sorted(f for f in fields if f not in named and f not in {"3", "4", "5+"})
    assert not missing, f"docs/cli.rst does not name: {missing}"


def test_the_page_is_in_the_table_of_contents():
    index = (ROOT / "docs" / "index.rst").read_text(encoding="utf-8")
    assert re.search(r"^\s+cli$", index, re.M)


def test_the_python_example_validates_the_document_as_a_script_would(page_output):
    assert page_output[4].splitlines() == ["True 3.0 False", "['inward_components']"]
    schema = load_schema()
    doc = json.loads(page_output[2])
    assert doc["schema"] == schema["$defs"]["check"]["properties"]["schema"]["const"]
    check_schema(
        doc["summary"], schema["$defs"]["check"]["properties"]["summary"], schema
    )


def test_the_jobs_example_is_refused_at_parse_time(page_output):
    assert page_output[7].splitlines()[-2:] == [
        "geoml-math check: error: argument -j/--jobs: --jobs must be at least 0 "
        "and at most 64, got '100'",
        "(exit status 2)",
    ]


def _code_block(marker: str) -> str:
    """The one ``code-block:: python`` of the page holding ``marker``."""
    page = PAGE.read_text(encoding="utf-8")
    blocks = re.findall(
        r"^\.\. code-block:: python\n\n((?:[ \t]*\n|   .*\n)+)", page, re.M
    )
    found = [b for b in blocks if marker in b]
    assert len(found) == 1, f"{len(found)} code blocks hold {marker!r}"
    return "\n".join(line[3:] for line in found[0].splitlines()) + "\n"


def test_the_dask_example_checks_a_bag_of_paths_on_a_local_cluster(tmp_path):
    pytest.importorskip("dask.bag")
    pytest.importorskip("distributed")
    from geoml_math.validate import validate_file

    (tmp_path / "fixtures").symlink_to(FIXTURES, target_is_directory=True)
    code = _code_block("LocalCluster")
    out = io.StringIO()
    old = os.getcwd()
    os.chdir(tmp_path)
    try:
        with contextlib.redirect_stdout(out):
            exec(compile(code, str(PAGE), "exec"), {"__name__": "__main__"})
    finally:
        os.chdir(old)
    lines = out.getvalue().splitlines()
    paths = sorted((FIXTURES / "real").glob("*.dxf"))
    assert len(lines) == len(paths)
    for line, path in zip(lines, paths):
        here = validate_file(path)  # the same, in this process
        codes = [d.code for d in here.report.defects()]
        rel = f"fixtures/real/{path.name}"
        assert line == f"{rel} {here.report.triangles} {codes}"
