"""The architecture docs/architecture.rst describes, checked on the source.

An AST walk over ``geoml_math/`` and ``adapters/`` (installed as
``geoml_math.adapters``: ``adapters/_dxf.py`` is ``geoml_math.adapters._dxf``)
collects every import, at module level and inside functions, relative imports
resolved, ``require("x", ...)`` and ``importlib.import_module("x")`` read as
imports of ``x``.  The rules:

* no import cycle between modules;
* no upward import by the layer map (``ALLOWED``, lowest first: the floor,
  adapters, geometry / tf, interpolate, rbf, the top);
* no name with a leading underscore imported from another module;
* foreign libraries only where they belong (``FOREIGN``);
* no module over 600 lines, no function over 80 lines of code, unless a
  comment containing "long because" sits on the line before the ``def`` (for
  a module: in its docstring).

A package's ``__init__`` runs when one of its submodules is imported; that
implicit edge is not counted (every package re-exports its submodules, so it
would make every package a cycle).  The ``KNOWN_*`` lists hold the violations
the redesign (issue 13) is still removing: the tests subtract them, and fail
when an entry no longer happens, so the lists can only shrink.
"""

from __future__ import annotations

import ast
import re
from dataclasses import dataclass
from functools import cache
from pathlib import Path

ROOT = Path(__file__).resolve().parents[1]
PACKAGE = "geoml_math"
#: Source folder -> the package it installs as.
FOLDERS = {"geoml_math": "geoml_math", "adapters": "geoml_math.adapters"}

#: Layer -> the layers it may import (its own included).
ALLOWED = {
    "floor": {"floor"},
    "adapters": {"floor", "adapters"},
    "geometry": {"floor", "adapters", "geometry"},
    "tf": {"floor", "adapters", "tf"},
    "interpolate": {"floor", "adapters", "tf", "interpolate"},
    "rbf": {"floor", "adapters", "tf", "interpolate", "geometry", "rbf"},
    "top": {"floor", "adapters", "geometry", "tf", "interpolate", "rbf", "top"},
}
#: Top-level private modules that sit on top rather than on the floor.
TOP_PRIVATE = re.compile(r"^(_report|_loading|_cli_\w+|_plot_\w+|__main__)$")
TOP_PUBLIC = {"plot", "testing", "cli", "validate"}

#: Foreign library -> the layers (or top-level modules) that may import it.
#: Everything else imported (numpy, scipy, trimesh, the standard library) is
#: free everywhere.
_ADAPTERS = frozenset({"adapters"})
FOREIGN = {
    **{
        lib: _ADAPTERS
        for lib in (
            "igl",
            "embreex",
            "manifold3d",
            "ezdxf",
            "pyvista",
            "vtk",
            "vtkmodules",
            "skimage",
            "matplotlib.tri",
        )
    },
    "tensorflow": frozenset({"tf", "rbf", "interpolate"}),
    "matplotlib": frozenset({"adapters", "plot"}),
    "mpl_toolkits": frozenset({"adapters", "plot"}),
    "sklearn": frozenset(),
}

MAX_MODULE_LINES = 600
MAX_FUNCTION_LINES = 80
WAIVER = "long because"

# Today's violations, each removed by a step of issue 13 (the comment names
# it).  Remove an entry when its step lands: the test that every entry is
# still real fails until you do.
KNOWN_IMPORTS: set[str] = set()  # all fixed: keep it empty
KNOWN_SIZES: set[str] = set()  # all fixed: keep it empty


@dataclass(frozen=True)
class Import:
    importer: str
    target: str  # a module name (the project's or a foreign one)
    name: str | None  # the name taken by ``from target import name``
    line: int


@dataclass(frozen=True)
class Module:
    name: str
    path: Path
    is_package: bool

    @property
    def rel(self) -> str:
        return self.path.relative_to(ROOT).as_posix()


@cache
def modules() -> dict[str, Module]:
    found = {}
    for folder, package in FOLDERS.items():
        for path in sorted((ROOT / folder).rglob("*.py")):
            parts = list(path.relative_to(ROOT / folder).with_suffix("").parts)
            is_package = parts[-1] == "__init__"
            if is_package:
                parts = parts[:-1]
            name = ".".join([package, *parts])
            found[name] = Module(name, path, is_package)
    return found


@cache
def tree(name: str) -> ast.Module:
    path = modules()[name].path
    return ast.parse(path.read_text(encoding="utf-8"), filename=str(path))


def layer(name: str) -> str | None:
    """The layer a project module sits on, None when the map has no place."""
    parts = name.split(".")
    if parts == [PACKAGE]:
        return "top"
    head = parts[1]
    if head in ("adapters", "geometry", "tf", "interpolate", "rbf"):
        return head
    if len(parts) == 2 and (head in TOP_PUBLIC or TOP_PRIVATE.match(head)):
        return "top"
    if len(parts) == 2 and head.startswith("_"):
        return "floor"
    return None


def _base(module: Module, node: ast.ImportFrom) -> str:
    if not node.level:
        return node.module or ""
    package = module.name.split(".")
    if not module.is_package:
        package = package[:-1]
    package = package[: len(package) - (node.level - 1)]
    return ".".join(package + ([node.module] if node.module else []))


def _string_import(node: ast.Call) -> str | None:
    """``x`` of ``require("x", ...)`` or ``importlib.import_module("x")``."""
    func = node.func
    called = func.attr if isinstance(func, ast.Attribute) else getattr(func, "id", "")
    if called not in ("require", "import_module") or not node.args:
        return None
    first = node.args[0]
    if isinstance(first, ast.Constant) and isinstance(first.value, str):
        return first.value
    return None


@cache
def imports_of(name: str) -> tuple[Import, ...]:
    """Every import in a module; ``alias._x`` read off an imported project
    module counts as ``from module import _x``."""
    module, known = modules()[name], modules()
    found, bound = [], {}
    for node in ast.walk(tree(name)):
        if isinstance(node, ast.Import):
            for alias in node.names:
                found.append(Import(name, alias.name, None, node.lineno))
                if alias.asname:
                    bound[alias.asname] = alias.name
        elif isinstance(node, ast.ImportFrom):
            base = _base(module, node)
            for alias in node.names:
                sub = f"{base}.{alias.name}"
                if sub in known:
                    found.append(Import(name, sub, None, node.lineno))
                    bound[alias.asname or alias.name] = sub
                else:
                    found.append(Import(name, base, alias.name, node.lineno))
        elif isinstance(node, ast.Call) and (target := _string_import(node)):
            found.append(Import(name, target, None, node.lineno))
    for node in ast.walk(tree(name)):
        if (
            isinstance(node, ast.Attribute)
            and isinstance(node.value, ast.Name)
            and bound.get(node.value.id) in known
        ):
            found.append(Import(name, bound[node.value.id], node.attr, node.lineno))
    return tuple(found)


def internal_edges() -> dict[tuple[str, str], int]:
    """(importer, imported) -> first line, for imports between project modules."""
    edges = {}
    for name in modules():
        for imp in imports_of(name):
            if imp.target in modules() and imp.target != name:
                edges.setdefault((name, imp.target), imp.line)
    return edges


def _strongly_connected(nodes, edges):
    """Tarjan's components of the graph, as a {node: component index} map."""
    graph = {n: [] for n in nodes}
    for a, b in edges:
        graph[a].append(b)
    index, low, on_stack, stack, where = {}, {}, set(), [], {}
    counter = [0]

    def visit(v):  # recursion depth is bounded by the number of modules
        index[v] = low[v] = counter[0]
        counter[0] += 1
        stack.append(v)
        on_stack.add(v)
        for w in graph[v]:
            if w not in index:
                visit(w)
                low[v] = min(low[v], low[w])
            elif w in on_stack:
                low[v] = min(low[v], index[w])
        if low[v] == index[v]:
            while True:
                w = stack.pop()
                on_stack.discard(w)
                where[w] = v
                if w == v:
                    break

    for v in graph:
        if v not in index:
            visit(v)
    return where


def short(name: str) -> str:
    """A module's name without the package's: ``geometry._weld``."""
    return name.removeprefix(PACKAGE + ".")


def _foreign_root(target: str) -> str | None:
    for lib in sorted(FOREIGN, key=len, reverse=True):
        if target == lib or target.startswith(lib + "."):
            return lib
    return None


def _may_import(name: str, lib: str) -> bool:
    allowed = FOREIGN[lib]
    home = short(name)
    if home.startswith("_plot_"):
        home = "plot"
    return layer(name) in allowed or home in allowed


def import_violations() -> dict[str, str]:
    """Violation -> where it happens (file:line), for every import rule."""
    found = {}
    edges = internal_edges()
    component = _strongly_connected(modules(), edges)
    for (a, b), line in edges.items():
        where = f"{modules()[a].rel}:{line}"
        if component[a] == component[b]:
            found[f"cycle: {short(a)} -> {short(b)}"] = where
        la, lb = layer(a), layer(b)
        if la is not None and lb is not None and lb not in ALLOWED[la]:
            found[f"upward: {short(a)} ({la}) -> {short(b)} ({lb})"] = where
    for name, module in modules().items():
        for imp in imports_of(name):
            where = f"{module.rel}:{imp.line}"
            private = imp.name and imp.name.startswith("_")
            if private and not imp.name.startswith("__"):
                taken = f"{short(imp.target)}.{imp.name}"
                found[f"private name: {short(name)} takes {taken}"] = where
            full = imp.target if imp.name is None else f"{imp.target}.{imp.name}"
            if (lib := _foreign_root(full)) is not None:
                if not _may_import(name, lib):
                    found[f"foreign: {short(name)} imports {lib}"] = where
    return found


def _code_lines(node: ast.AST, source: list[str]) -> int:
    """Lines of code in a function: no blank, comment-only or docstring line."""
    skip = set()
    body = getattr(node, "body", [])
    if (
        body
        and isinstance(body[0], ast.Expr)
        and isinstance(body[0].value, ast.Constant)
        and isinstance(body[0].value.value, str)
    ):
        skip.update(range(body[0].lineno, body[0].end_lineno + 1))
    count = 0
    for number in range(node.lineno, node.end_lineno + 1):
        text = source[number - 1].strip()
        if number in skip or not text or text.startswith("#"):
            continue
        count += 1
    return count


def size_violations() -> dict[str, str]:
    """Violation -> where, for modules and functions over their length."""
    found = {}
    for name, module in modules().items():
        source = module.path.read_text(encoding="utf-8").splitlines()
        doc = ast.get_docstring(tree(name)) or ""
        if len(source) > MAX_MODULE_LINES and WAIVER not in doc:
            found[f"module {short(name)}"] = f"{module.rel}: {len(source)} lines"
        for node in ast.walk(tree(name)):
            if not isinstance(node, ast.FunctionDef | ast.AsyncFunctionDef):
                continue
            n = _code_lines(node, source)
            first = min([node.lineno, *(d.lineno for d in node.decorator_list)])
            before = source[first - 2].strip() if first > 1 else ""
            waived = before.startswith("#") and WAIVER in before
            if n > MAX_FUNCTION_LINES and not waived:
                where = f"{module.rel}:{node.lineno}: {n} lines of code"
                found[f"function {short(name)}.{_qualname(name, node)}"] = where
    return found


def _qualname(name: str, target: ast.AST) -> str:
    def walk(node, prefix):
        for child in ast.iter_child_nodes(node):
            if isinstance(child, ast.FunctionDef | ast.AsyncFunctionDef | ast.ClassDef):
                qual = f"{prefix}{child.name}"
                if child is target:
                    return qual
                if (hit := walk(child, qual + ".")) is not None:
                    return hit
        return None

    return walk(tree(name), "")


def _report(found: dict[str, str], keys) -> str:
    return "\n".join(f"  {k}  ({found[k]})" for k in sorted(keys))


def test_every_module_has_a_place_on_the_layer_map():
    unplaced = sorted(n for n in modules() if layer(n) is None)
    assert unplaced == [], f"add these to the layer map: {unplaced}"


def test_no_import_breaks_the_layering():
    found = import_violations()
    new = set(found) - set(KNOWN_IMPORTS)
    assert not new, "import rules broken (docs/architecture.rst):\n" + _report(
        found, new
    )


def test_every_known_import_violation_still_happens():
    gone = sorted(set(KNOWN_IMPORTS) - set(import_violations()))
    assert not gone, f"fixed: remove these from KNOWN_IMPORTS: {gone}"


def test_no_module_or_function_is_too_long():
    found = size_violations()
    new = set(found) - set(KNOWN_SIZES)
    assert not new, (
        f"over {MAX_MODULE_LINES} lines a module, {MAX_FUNCTION_LINES} lines of "
        f"code a function (split it, or say why: a '# ... {WAIVER} ...' comment "
        "on the line before the def, or in the module docstring):\n"
        + _report(found, new)
    )


def test_every_known_long_one_is_still_long():
    gone = sorted(set(KNOWN_SIZES) - set(size_violations()))
    assert not gone, f"fixed: remove these from KNOWN_SIZES: {gone}"


def test_every_module_is_named_in_the_architecture_page():
    page = (ROOT / "docs" / "architecture.rst").read_text(encoding="utf-8")
    literals = " ".join(re.findall(r"``([^`]+)``", page))
    missing = sorted(
        module.rel
        for name, module in modules().items()
        if not module.is_package
        and not re.search(rf"(?<!\w){re.escape(name.rsplit('.', 1)[1])}\b", literals)
    )
    assert not missing, f"say what these hold in docs/architecture.rst: {missing}"


def test_the_architecture_page_names_no_module_that_is_gone():
    page = (ROOT / "docs" / "architecture.rst").read_text(encoding="utf-8")
    listing = page.split("What lives where")[1].split("A dask array")[0]
    named = set(re.findall(r"``(_\w+)``", listing))
    present = {name.rsplit(".", 1)[-1] for name in modules()}
    assert named <= present, f"gone, yet on the page: {sorted(named - present)}"
