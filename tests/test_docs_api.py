"""docs/api/: one page per public module, each opening with summary tables
that name every entry of the module's ``__all__``, each documented there.

Read from the sources (``ast``), not imported, so that the check needs
neither TensorFlow nor a docs build.
"""

from __future__ import annotations

import ast
import functools
import re
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parents[1]
DOCS = ROOT / "docs"

#: Public module -> its source (a package's ``__init__.py``).
SOURCES = {
    "geoml_math": ROOT / "geoml_math" / "__init__.py",
    "geoml_math.adapters": ROOT / "adapters" / "__init__.py",
    **{
        f"geoml_math.{p.stem if p.suffix else p.name}": (
            p if p.suffix else p / "__init__.py"
        )
        for p in sorted((ROOT / "geoml_math").iterdir())
        if not p.name.startswith("_")
        and (p.suffix == ".py" or (p / "__init__.py").is_file())
    },
}
#: Public module -> its page.
PAGES = {
    name: DOCS
    / "api"
    / f"{'package' if name == 'geoml_math' else name.split('.')[1]}.rst"
    for name in SOURCES
}
#: Directives that document one object (the entries under the tables).
_OBJECT = re.compile(
    r"^\.\. (?:auto(?:function|class|data|exception|attribute|method|property)"
    r"|py:(?:function|class|data|exception|attribute|method|property))::"
    r"\s+([\w.]+)",
    re.M,
)
_ROW = re.compile(r"^   \* - :(?:py:)?\w+:`~?([\w.]+)`$", re.M)
_TABLE = re.compile(r"^\.\. autosummary::\n((?:[ \t]*\n|   .*\n)+)", re.M)


def _all(path: Path) -> list[str]:
    for node in ast.parse(path.read_text(encoding="utf-8")).body:
        if isinstance(node, ast.Assign) and any(
            isinstance(t, ast.Name) and t.id == "__all__" for t in node.targets
        ):
            return list(ast.literal_eval(node.value))
    raise AssertionError(f"{path} has no literal __all__")


def _tabled(text: str) -> list[str]:
    """Every name the page's tables list: ``autosummary`` entries, then the
    first cell of hand-made ``list-table`` rows (a cross-reference)."""
    names = []
    for block in _TABLE.findall(text):
        for line in block.splitlines():
            line = line.strip()
            if line and not line.startswith(":"):
                names.append(line)
    names += _ROW.findall(text)
    return names


def _documented(text: str) -> list[str]:
    return _OBJECT.findall(text)


@functools.cache
def _classes(folder: Path) -> dict[str, set[str]]:
    """Class name -> its method and property names, over ``folder``'s files."""
    found: dict[str, set[str]] = {}
    for path in folder.glob("*.py"):
        for node in ast.walk(ast.parse(path.read_text(encoding="utf-8"))):
            if isinstance(node, ast.ClassDef):
                found.setdefault(node.name, set()).update(
                    n.name
                    for n in node.body
                    if isinstance(n, (ast.FunctionDef, ast.AsyncFunctionDef))
                )
    return found


def test_every_public_module_has_a_page_in_the_reference():
    index = (DOCS / "api.rst").read_text(encoding="utf-8")
    assert {"geoml_math.geometry", "geoml_math.rbf", "geoml_math.validate"} <= set(
        PAGES
    )
    for name, page in PAGES.items():
        assert page.is_file(), f"{name} has no page ({page.relative_to(ROOT)})"
        assert f"api/{page.stem}\n" in index, f"{page.name} is not in api.rst's toctree"
        assert name in _tabled(index), f"{name} is not in api.rst's module table"


@pytest.mark.parametrize("module", sorted(PAGES))
def test_the_page_tables_and_documents_every_public_name(module):
    text = PAGES[module].read_text(encoding="utf-8")
    public = _all(SOURCES[module])
    tabled, documented = _tabled(text), _documented(text)
    assert f".. automodule:: {module}\n" in text
    assert f".. currentmodule:: {module}\n" in text
    assert set(public) - set(tabled) == set(), "missing from the summary tables"
    assert set(public) - set(documented) == set(), "tabled but not documented"
    # Opening with the tables: the first entry comes after the first table.
    starts = [text.find(t) for t in (".. autosummary::", ".. list-table::")]
    first_table = min(i for i in starts if i >= 0)
    assert first_table < _OBJECT.search(text).start()


@pytest.mark.parametrize("module", sorted(PAGES))
def test_the_page_names_nothing_that_is_not_public(module):
    text = PAGES[module].read_text(encoding="utf-8")
    public = set(_all(SOURCES[module]))
    for name in [*_tabled(text), *_documented(text)]:
        owner, _, member = name.partition(".")
        if name in public or name == "Contour":  # Contour: see the next test
            continue
        members = _classes(SOURCES[module].parent).get(owner, set())
        assert owner in public and member in members, name
    # Each name once under the tables (twice is Sphinx's duplicate warning).
    documented = _documented(text)
    assert len(documented) == len(set(documented))


def test_contour_is_documented_with_the_fields_it_has():
    """What ``HermiteRBF.contour`` returns, field by field, as defined."""
    source = (ROOT / "geoml_math" / "rbf" / "_contour.py").read_text(encoding="utf-8")
    (cls,) = [
        n
        for n in ast.walk(ast.parse(source))
        if isinstance(n, ast.ClassDef) and n.name == "Contour"
    ]
    fields = [
        f.target.id
        for f in cls.body
        if isinstance(f, ast.AnnAssign) and isinstance(f.target, ast.Name)
    ]
    assert fields, "Contour has no fields"
    text = PAGES["geoml_math.rbf"].read_text(encoding="utf-8")
    head = f".. py:class:: Contour({', '.join(fields)})\n"
    assert head in text
    body = text[text.index(head) :]
    assert re.findall(r"^   \.\. py:attribute:: (\w+)$", body, re.M) == fields
    assert "HermiteRBF.contour" in _tabled(text)


# --- the tutorial extension's file and shell directives ----------------------

_SHELL_PAGE = """\
Shell
=====

.. tutorial-file:: tools/count.py

   import sys
   print(len(sys.argv) - 1, "arguments")

.. tutorial-shell::
   :status: 3

   python tools/count.py a b
   geoml-math --version
   exit 3
"""


def _build(tmp_path, page):
    """One page built with docs/_ext/tutorial_run: (status, its html, warnings)."""
    import contextlib
    import io

    from sphinx.cmd.build import build_main

    src = tmp_path / "src"
    src.mkdir()
    (src / "conf.py").write_text(
        f"import sys\nsys.path.insert(0, {str(DOCS / '_ext')!r})\n"
        "extensions = ['tutorial_run']\n"
    )
    (src / "index.rst").write_text(page)
    err = io.StringIO()
    with contextlib.redirect_stderr(err), contextlib.redirect_stdout(io.StringIO()):
        status = build_main(["-q", "-E", "-b", "html", str(src), str(tmp_path / "out")])
    return status, (tmp_path / "out" / "index.html").read_text(), err.getvalue()


def test_a_tutorial_file_is_written_shown_and_run_by_a_tutorial_shell(tmp_path):
    pytest.importorskip("sphinx")
    from geoml_math import __version__

    status, html, warnings = _build(tmp_path, _SHELL_PAGE)
    assert status == 0 and not warnings, warnings
    assert "tools/count.py" in html  # the caption
    assert "2 arguments" in html
    assert __version__ in html  # geoml-math is the interpreter building the docs
    assert "(exit status 3)" in html


def test_a_tutorial_shell_exiting_otherwise_fails_the_build(tmp_path):
    pytest.importorskip("sphinx")
    _, _, warnings = _build(tmp_path, _SHELL_PAGE.replace("exit 3", "exit 4"))
    assert "tutorial shell exited 4, not 3" in warnings
