"""mypy over the package, as installed: geoml_math/ and adapters/ together.

The source tree maps ``adapters/`` to ``geoml_math.adapters`` (pyproject's
``package-dir``); the editable install does it with an import hook mypy never
runs, and mypy has no package-dir option of its own.  So the check runs on a
tree of symbolic links laid out as the installed package (``geoml_math/*``
beside ``geoml_math/adapters -> adapters/``), with pyproject's ``[tool.mypy]``
section, and each error is read back to the source file it is in.  The tree
and mypy's cache sit at one path per checkout under the temporary directory,
so a second run only re-checks what changed (the cache names its files by
the path it saw them at).

Each file is a test of its own: a file with errors fails by name.
"""

from __future__ import annotations

import hashlib
import importlib
import inspect
import os
import re
import subprocess
import sys
import tempfile
from pathlib import Path

import numpy as np
import pytest

pytest.importorskip("mypy")

#: mypy's verdict depends on the stubs it reads as much as on its own
#: version: on the NumPy 2.2 floor the same code gives a dozen errors that
#: NumPy 2.4's stubs do not (the floors run, 2026-12-20: ndarray shape types,
#: ``tolist()``'s union).  The code is type-checked against the stubs it was
#: last clean with; the floors run the behaviour tests.
STUBS_CHECKED = (2, 4)
OLD_STUBS = tuple(int(p) for p in np.__version__.split(".")[:2]) < STUBS_CHECKED

ROOT = Path(__file__).resolve().parents[1]
PACKAGE, ADAPTERS = ROOT / "geoml_math", ROOT / "adapters"
ERROR = re.compile(r"^(?P<path>[^:\n]+\.py):(?P<line>\d+): error: (?P<message>.*)$")
SUMMARY = re.compile(r"^(Success: no issues found|Found \d+ errors? in \d+ files?) ")

# Files whose errors another helper is fixing in this round (issue 19); strict,
# so a file that has become clean says so and leaves this list.
_FIXING = "mypy errors in a file another helper owns, fixed in this round"
OTHERS = dict.fromkeys(
    [],
    _FIXING,
)


def _sources() -> list[str]:
    found = [*PACKAGE.rglob("*.py"), *ADAPTERS.rglob("*.py")]
    return sorted(
        str(p.relative_to(ROOT)) for p in found if "__pycache__" not in p.parts
    )


def _link(link: Path, target: Path) -> None:
    """``link -> target``, replacing a stale link; safe against a second run."""
    if link.is_symlink() and os.readlink(link) == str(target):
        return
    if link.is_symlink() or link.exists():
        link.unlink()
    try:
        link.symlink_to(target)
    except FileExistsError:  # made by a concurrent run meanwhile
        pass


def _installed_layout() -> Path:
    """The link tree ``<base>/tree/geoml_math`` laid out as the installed package."""
    key = hashlib.sha1(str(ROOT).encode()).hexdigest()[:12]
    base = Path(tempfile.gettempdir()) / f"geoml-math-mypy-{os.getuid()}-{key}"
    package = base / "tree" / "geoml_math"
    package.mkdir(parents=True, exist_ok=True)
    wanted = {p.name: p for p in PACKAGE.iterdir() if p.name != "__pycache__"}
    wanted["adapters"] = ADAPTERS
    for entry in package.iterdir():
        if entry.name not in wanted:
            entry.unlink()
    for name, target in wanted.items():
        _link(package / name, target)
    return base


def _source_of(path: str, package: Path) -> str:
    """The source file (relative to the checkout) that mypy saw at ``path``."""
    rel = Path(path).relative_to(package)
    if rel.parts[0] == "adapters":
        return str(Path("adapters", *rel.parts[1:]))
    return str(Path("geoml_math", rel))


def _mypy(target: Path, cache: Path, cwd: Path, *extra: str, env=None):
    """mypy with the project's configuration on ``target``, its cache at
    ``cache`` (one path per checkout: the cache stores the paths it saw)."""
    return subprocess.run(
        [sys.executable, "-m", "mypy", "--config-file", str(ROOT / "pyproject.toml"),
         "--cache-dir", str(cache), *extra, "--no-pretty", "--no-color-output",
         str(target)],
        capture_output=True, text=True, cwd=cwd, env=env, timeout=900,
    )  # fmt: skip


@pytest.fixture(scope="module")
def mypy_errors() -> dict[str, list[str]]:
    base = _installed_layout()
    package = base / "tree" / "geoml_math"
    run = _mypy(package, base / "cache", ROOT)
    lines = run.stdout.splitlines()
    # 0 clean, 1 errors found; anything else (2) is mypy failing to run.
    assert run.returncode in (0, 1), run.stdout + run.stderr
    assert lines and SUMMARY.match(lines[-1]), run.stdout + run.stderr
    errors: dict[str, list[str]] = {}
    for line in lines:
        if m := ERROR.match(line):
            source = _source_of(m["path"], package)
            errors.setdefault(source, []).append(
                f"{source}:{m['line']}: {m['message']}"
            )
    unknown = set(errors) - set(_sources())
    assert not unknown, f"errors reported outside the sources: {sorted(unknown)}"
    return errors


def _params() -> list:
    return [
        pytest.param(
            s,
            marks=pytest.mark.xfail(strict=True, reason=OTHERS[s])
            if s in OTHERS
            else (),
        )
        for s in _sources()
    ]


@pytest.mark.skipif(
    OLD_STUBS, reason=f"NumPy {np.__version__}'s stubs: checked on 2.4 and later"
)
@pytest.mark.parametrize("source", _params())
def test_mypy_finds_no_error(source, mypy_errors):
    assert source not in mypy_errors, "\n".join(mypy_errors[source])


def test_every_source_is_checked_under_its_installed_name():
    """The link tree holds every source file where the wheel installs it."""
    package = _installed_layout() / "tree" / "geoml_math"
    seen = {
        _source_of(os.path.join(folder, name), package)
        for folder, _, names in os.walk(package, followlinks=True)
        for name in names
        if name.endswith(".py") and "__pycache__" not in folder
    }
    assert seen == set(_sources())
    assert (package / "adapters" / "_convert.py").resolve() == ADAPTERS / "_convert.py"


# --- every public callable annotated -----------------------------------------

PUBLIC_MODULES = [
    "geoml_math",
    "geoml_math.geometry",
    "geoml_math.validate",
    "geoml_math.plot",
    "geoml_math.testing",
    "geoml_math.adapters",
    "geoml_math.tf",
    "geoml_math.interpolate",
    "geoml_math.rbf",
]
#: Public names still unannotated, each annotated by another helper in this
#: round (issue 19); the test fails until an entry that is done leaves here.
UNANNOTATED: dict[str, set[str]] = {}


def _unannotated(fn) -> list[str]:
    """The parameters (and ``->``) of ``fn`` that carry no annotation."""
    params = list(inspect.signature(fn).parameters.values())
    if params and params[0].name in ("self", "cls"):
        params = params[1:]
    out = [p.name for p in params if p.annotation is inspect.Parameter.empty]
    returns = inspect.signature(fn).return_annotation
    if returns is inspect.Signature.empty and fn.__name__ != "__init__":
        out.append("->")
    return out


def _own_callables(obj):
    """``obj`` itself if a function; a class's own public methods and properties."""
    if inspect.isfunction(obj):
        yield obj.__name__, obj
    elif inspect.isclass(obj) and obj.__module__.startswith("geoml_math"):
        for name, member in inspect.getmembers(obj):
            if name.startswith("_") and name not in ("__init__", "__call__"):
                continue
            fn = member.fget if isinstance(member, property) else member
            if inspect.isfunction(fn) and fn.__module__.startswith("geoml_math"):
                yield f"{obj.__name__}.{name}", fn


@pytest.mark.parametrize("modname", PUBLIC_MODULES)
def test_every_public_callable_is_annotated(modname):
    try:
        mod = importlib.import_module(modname)
    except ImportError as exc:  # the TensorFlow modules without the extra
        pytest.skip(str(exc))
    bare, missing = set(), []
    for name in mod.__all__:
        for label, fn in _own_callables(getattr(mod, name)):
            if gaps := _unannotated(fn):
                bare.add(name)
                missing.append(f"{label}: {', '.join(gaps)}")
    known = UNANNOTATED.get(modname, set())
    assert bare - known == set(), "\n".join(missing)
    assert known - bare == set(), f"annotated now: drop {sorted(known - bare)}"


def test_the_package_says_it_is_typed():
    """PEP 561: ``py.typed`` in the package and in the wheel's package data."""
    import tomllib
    from importlib.resources import files

    assert files("geoml_math").joinpath("py.typed").is_file()
    config = tomllib.loads((ROOT / "pyproject.toml").read_text(encoding="utf-8"))
    data = config["tool"]["setuptools"]["package-data"]["geoml_math"]
    assert "py.typed" in data


USER_SCRIPT = """\
from geoml_math.adapters import read_dxf
from geoml_math.geometry import area, drop_degenerate_faces

mesh = read_dxf("wireframe.dxf")
reveal_type(mesh)
reveal_type(area(mesh))
points, triangles = drop_degenerate_faces(mesh.points, mesh.triangles)
reveal_type(triangles)
read_dxf("wireframe.dxf", layers=3)
"""


def test_a_users_script_is_checked_through_the_package(tmp_path):
    """What an editor learns: read_dxf's DxfMesh, area's float, the arrays
    back, and a wrong argument named, across geoml_math and its adapters."""
    base = _installed_layout()
    script = tmp_path / "script.py"
    script.write_text(USER_SCRIPT, encoding="utf-8")
    # the package as an installed one is: read, its own errors silent
    run = _mypy(
        script,
        base / "cache-script",
        tmp_path,
        "--follow-imports=silent",
        env={**os.environ, "MYPYPATH": str(base / "tree")},
    )
    out = run.stdout
    assert "fallback=geoml_math.adapters._dxf.DxfMesh]" in out, out  # NamedTuple
    assert re.search(r':6: note: Revealed type is "(builtins\.)?float"', out), out
    assert re.search(r':8: note: Revealed type is "numpy\.ndarray\[.*_64Bit', out), out
    assert re.search(r':9: error: .*"layers".*\[arg-type\]', out), out
    assert "Found 1 error" in out, out
