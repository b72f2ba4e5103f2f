"""The public API is exactly the documented one.

The spec (a copy of the contract lives in ``tests/spec``) lists every public
function, class and method with its signature. These tests fail on a public
name the spec does not have, on a spec name that is missing, and on a
signature that differs from the spec's (new parameters must be keyword-only).
``plot``, ``testing`` and ``adapters``, which the spec does not list, have
their public names pinned here, and so have the ``geoml-math`` command's
subcommands and options (read from its ``--help``); the options the README and
docs name must exist.
"""

from __future__ import annotations

import ast
import importlib
import inspect
import re
from pathlib import Path

import pytest

SPEC = Path(__file__).parent / "spec" / "geoml-math-api.txt"
SHARED_SPEC = Path(__file__).resolve().parents[2] / "shared" / "spec"

MODULES = ("geometry", "rbf", "tf", "interpolate")
TF_MODULES = {"rbf", "tf", "interpolate"}


def _parse_spec():
    """{module: {name: (kind, params or None, {method: params})}}."""
    spec = {m: {} for m in MODULES}
    current = None
    head = re.compile(r"^(class )?geoml\.math\.(\w+)\.(\w+)(\((.*)\))?\[source\]$")
    method = re.compile(r"^(\w+)\((.*)\)\[source\]$")
    for line in SPEC.read_text(encoding="utf-8").splitlines():
        line = line.strip()
        m = head.match(line)
        if m:
            kind = "class" if m.group(1) else "function"
            params = m.group(5) if m.group(4) else None
            spec[m.group(2)][m.group(3)] = (kind, params, {})
            current = spec[m.group(2)][m.group(3)] if kind == "class" else None
            continue
        m = method.match(line)
        if m and current is not None:
            current[2][m.group(1)] = m.group(2)
    return spec


def _params(text):
    """[(name, default or inspect._empty)] from a spec parameter list."""
    if not text:
        return []
    node = ast.parse(f"def f({text}): pass").body[0].args
    names = [a.arg for a in node.args]
    defaults = [ast.literal_eval(d) for d in node.defaults]
    pad = [inspect.Parameter.empty] * (len(names) - len(defaults))
    return list(zip(names, pad + defaults))


SPEC_NAMES = _parse_spec()
EMPTY = inspect.Parameter.empty


def _module(name):
    if name in TF_MODULES:
        pytest.importorskip("tensorflow")
    return importlib.import_module(f"geoml_math.{name}")


def _check_signature(obj, spec_params, label, *, skip_self=False):
    sig = inspect.signature(obj)
    params = list(sig.parameters.values())
    if skip_self and params and params[0].name == "self":
        params = params[1:]
    positional = [
        p
        for p in params
        if p.kind in (p.POSITIONAL_ONLY, p.POSITIONAL_OR_KEYWORD, p.VAR_POSITIONAL)
    ]
    want = _params(spec_params)
    got = [(p.name, p.default) for p in positional]
    if want[:2] == [("points", EMPTY), ("triangles", EMPTY)] and got[:2] == [
        ("points", EMPTY),
        ("triangles", None),
    ]:
        # Issue 19's mesh argument: ``f(mesh)`` with triangles left out takes
        # a Trimesh, a PolyData or a DxfMesh; the spec's two arrays still work.
        got[1] = ("triangles", EMPTY)
    assert got == want, f"{label}: signature {got} differs from the spec's {want}"
    for p in params:
        assert p.kind != p.VAR_POSITIONAL, f"{label} takes *{p.name}"


def test_the_vendored_spec_is_the_shared_contract():
    shared = SHARED_SPEC / "geoml-math-api.txt"
    if not shared.exists():
        pytest.skip("no shared/ folder beside the repository")
    assert shared.read_bytes() == SPEC.read_bytes()


@pytest.mark.parametrize("module", MODULES)
def test_module_all_is_exactly_the_spec_names(module):
    mod = _module(module)
    assert sorted(mod.__all__) == sorted(SPEC_NAMES[module])


@pytest.mark.parametrize("module", MODULES)
def test_module_has_no_other_public_names(module):
    mod = _module(module)
    public = {
        n
        for n, v in vars(mod).items()
        if not n.startswith("_") and not inspect.ismodule(v)
    }
    assert public <= set(SPEC_NAMES[module]) | {"annotations"}, sorted(
        public - set(SPEC_NAMES[module])
    )


@pytest.mark.parametrize(
    ("module", "name"),
    [(m, n) for m in MODULES for n in SPEC_NAMES[m]],
)
def test_spec_name_has_the_spec_signature(module, name):
    mod = _module(module)
    obj = getattr(mod, name)
    kind, params, methods = SPEC_NAMES[module][name]
    if kind == "function":
        assert inspect.isfunction(obj), f"{name} should be a function"
        _check_signature(obj, params, name)
        return
    assert inspect.isclass(obj), f"{name} should be a class"
    if params is not None:
        _check_signature(obj.__init__, params, f"{name}.__init__", skip_self=True)
    for meth, mparams in methods.items():
        _check_signature(getattr(obj, meth), mparams, f"{name}.{meth}", skip_self=True)


@pytest.mark.parametrize(
    ("module", "name"),
    [(m, n) for m in MODULES for n in SPEC_NAMES[m]],
)
def test_spec_name_has_a_numpydoc_docstring(module, name):
    obj = getattr(_module(module), name)
    doc = inspect.getdoc(obj) or ""
    assert len(doc.splitlines()) >= 3, f"{name} is not documented"
    if inspect.isfunction(obj) and inspect.signature(obj).parameters:
        assert "Parameters\n----------" in doc, f"{name} has no Parameters section"


def test_no_placeholder_is_left_in_the_package():
    root = Path(__file__).resolve().parents[1]
    offenders = [
        str(p.relative_to(root))
        for d in ("geoml_math", "adapters")
        for p in (root / d).rglob("*.py")
        if "is not built yet" in p.read_text(encoding="utf-8")
    ]
    assert offenders == []


# --------------------------------------------------------------------------
# plot, testing and adapters: no spec, so their names are pinned here
# --------------------------------------------------------------------------

#: Every public name of the modules the spec does not list.  A change here is
#: a change of the API: make it deliberately, and say so in the CHANGELOG.
OTHER_PUBLIC = {
    "plot": {
        "DEFECT_COLOURS",
        "plot_defects",
        "plot_declustering",
        "plot_cell_size_curve",
        "plot_hull",
        "save_figure",
    },
    "testing": {"assert_same_surface"},
    "adapters": {
        "DxfMesh",
        "read_dxf",
        "write_dxf",
        "read_mesh",
        "write_mesh",
        "to_arrays",
        "to_trimesh",
        "to_polydata",
    },
}
#: Names a module still leaks today (imported helpers), each removed by a step
#: of issue 13; the test fails until an entry that is gone is removed here.
KNOWN_LEAKS: dict[str, set[str]] = {
    # the plot split (plot.py onto _plot_axes, _plot_defects, _plot_declus):
    # its helpers imported as modules or under private names
    "plot": {
        "as_float",
        "axis_labels",
        "check_title",
        "display_origin",
        "equal_box",
        "new_axes",
        "settle",
    },
}


def _public_names(mod):
    return {
        n
        for n, v in vars(mod).items()
        if not n.startswith("_") and not inspect.ismodule(v) and n != "annotations"
    }


@pytest.mark.parametrize("module", sorted(OTHER_PUBLIC))
def test_module_all_is_the_pinned_public_names(module):
    mod = importlib.import_module(f"geoml_math.{module}")
    assert sorted(mod.__all__) == sorted(OTHER_PUBLIC[module])
    assert len(mod.__all__) == len(set(mod.__all__))


@pytest.mark.parametrize("module", sorted(OTHER_PUBLIC))
def test_module_shows_no_public_name_beyond_its_all(module):
    mod = importlib.import_module(f"geoml_math.{module}")
    extra = _public_names(mod) - set(mod.__all__)
    assert extra == KNOWN_LEAKS.get(module, set())


@pytest.mark.parametrize(
    ("module", "name"),
    [(m, n) for m in sorted(OTHER_PUBLIC) for n in sorted(OTHER_PUBLIC[m])],
)
def test_public_name_has_a_numpydoc_docstring(module, name):
    obj = getattr(importlib.import_module(f"geoml_math.{module}"), name)
    if not callable(obj):
        return  # a constant: documented by its ``#:`` comment in the API page
    doc = inspect.getdoc(obj) or ""
    assert len(doc.splitlines()) >= 3, f"{name} is not documented"
    if inspect.isfunction(obj) and inspect.signature(obj).parameters:
        assert "Parameters\n----------" in doc, f"{name} has no Parameters section"
    if inspect.isclass(obj):
        sections = ("Parameters\n----------", "Attributes\n----------")
        assert any(s in doc for s in sections), f"{name} has no Attributes section"


# --------------------------------------------------------------------------
# the command line
# --------------------------------------------------------------------------

#: Subcommand -> every entry of its ``--help`` options list, as printed
#: (option strings, metavar, choices).  Pinned: a change must be deliberate.
CLI_OPTIONS = {
    "check": {
        "-h, --help",
        "--json",
        "--layer NAME",
        "--require-closed",
        "--plot OUT.png",
        "--no-intersections",
        "--sliver-area-ratio R",
        "--sliver-min-angle DEG",
        "--sliver-min-edge L",
        "--precision PRECISION",
        "--max-insert-depth N",
        "--max-inserted N",
        "--max-crossing-pairs N",
        "--list-crossing-pairs N",
        "--strict",
        "-j N, --jobs N",
        "-q, --quiet",
    },
    "clean": {
        "-h, --help",
        "-o OUT, --output OUT",
        "--format {dxf,obj,ply,stl,off}",
        "--entity {3dface,mesh,polyface}",
        "--dxf-version {R12,R2000,R2004,R2007,R2010,R2013,R2018}",
        "--min-area A",
        "--min-triangles N",
        "--no-orient",
        "--layer NAME",
        "--sliver-area-ratio R",
        "--sliver-min-angle DEG",
        "--sliver-min-edge L",
        "--precision PRECISION",
        "--max-insert-depth N",
        "--max-inserted N",
        "-q, --quiet",
    },
    "compare": {
        "-h, --help",
        "--tolerance T",
        "--area-rtol AREA_RTOL",
        "--volume-rtol VOLUME_RTOL",
        "--samples SAMPLES",
        "--seed SEED",
        "--json",
        "--precision PRECISION",
        "--max-insert-depth N",
        "--max-inserted N",
        "-q, --quiet",
    },
}
#: The options of ``geoml-math`` itself, before a subcommand.
CLI_TOP_OPTIONS = {"-h, --help", "--version"}
#: Subcommand -> its positional arguments, as ``--help`` names them.
CLI_POSITIONALS = {
    "check": ["FILE"],
    "clean": ["IN"],
    "compare": ["NEW", "REFERENCE"],
}
ROOT = Path(__file__).resolve().parents[1]
#: Where the command line is documented besides its own --help.
#: (docs/fuzzing.rst is left out: its options are the fuzz runner's,
#: ``python -m tests.fuzz``, not the command's.)
CLI_DOCS = [
    ROOT / "README.md",
    *sorted(p for p in (ROOT / "docs").rglob("*.rst") if p.name != "fuzzing.rst"),
]


def _help(capsys, monkeypatch, *argv):
    from geoml_math.cli import main

    monkeypatch.setenv("COLUMNS", "100")
    assert main([*argv, "--help"]) == 0
    return capsys.readouterr().out


def _section(text, title):
    """The indented entries of a ``--help`` section, as printed."""
    lines = text.splitlines()
    start = lines.index(f"{title}:") + 1
    entries = []
    for line in lines[start:]:
        if not line.startswith("  "):
            break
        entry = re.split(r"\s{2,}", line.strip())[0]
        if not line.startswith(" " * 6) or line.lstrip().startswith("-"):
            entries.append(entry)
    return entries


def test_cli_has_the_pinned_subcommands(capsys, monkeypatch):
    text = _help(capsys, monkeypatch)
    commands = [e for e in _section(text, "positional arguments") if e != "COMMAND"]
    assert commands == sorted(CLI_OPTIONS, key=list(CLI_OPTIONS).index)


@pytest.mark.parametrize("command", sorted(CLI_OPTIONS))
def test_cli_subcommand_has_the_pinned_options(capsys, monkeypatch, command):
    text = _help(capsys, monkeypatch, command)
    assert set(_section(text, "options")) == CLI_OPTIONS[command]
    assert _section(text, "positional arguments") == CLI_POSITIONALS[command]


def _documented_options():
    """Options the README and docs give the CLI, or name in backquotes."""
    found = set()
    for path in CLI_DOCS:
        text = path.read_text(encoding="utf-8")
        found |= set(re.findall(r"`(--[a-z][\w-]*)", text))  # ``--precision``
        for line in text.splitlines():
            for marker in ("geoml-math ", "main([", "run_json("):
                for call in line.split(marker)[1:]:
                    found |= set(re.findall(r"(?<![\w-])(--?[a-z][\w-]*)", call))
    return found


def test_the_command_has_the_pinned_options(capsys, monkeypatch):
    text = _help(capsys, monkeypatch)
    assert set(_section(text, "options")) == CLI_TOP_OPTIONS


def test_options_the_docs_name_exist():
    known = {
        opt
        for entries in [*CLI_OPTIONS.values(), CLI_TOP_OPTIONS]
        for entry in entries
        for opt in re.findall(r"(?<![\w-])(--?[a-z][\w-]*)", entry)
    }
    documented = _documented_options()
    assert documented, "no command line found in the README and docs"
    assert documented <= known, sorted(documented - known)
