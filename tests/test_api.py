"""The public API is exactly the documented one.

The spec (a copy of the contract lives in ``tests/spec``) lists every public
function, class and method with its signature. These tests fail on a public
name the spec does not have, on a spec name that is missing, and on a
signature that differs from the spec's (new parameters must be keyword-only).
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
