"""The warnings rail: every own warning is a GeomlWarning, escalated in tests."""

from __future__ import annotations

import ast
import pathlib
import warnings

import numpy as np
import pytest

import geoml_math
from geoml_math import GeomlWarning
from geoml_math.geometry import point_normals

ROOT = pathlib.Path(__file__).resolve().parents[1]


def flat_sample():
    rng = np.random.default_rng(0)
    xy = rng.uniform(0.0, 100.0, (400, 2))
    return np.c_[xy, 1e-6 * rng.normal(size=400)]


def test_the_warning_class_is_a_user_warning_importable_from_the_package():
    assert issubclass(GeomlWarning, UserWarning)
    assert geoml_math.GeomlWarning is GeomlWarning
    assert "GeomlWarning" in geoml_math.__all__


def test_an_own_warning_is_raised_as_an_error_under_the_suites_filters():
    """No pytest.warns here: the pyproject filter alone must escalate it."""
    with pytest.raises(GeomlWarning, match="read as flat"):
        point_normals(flat_sample())


def test_an_own_warning_is_only_a_warning_outside_the_suite():
    with warnings.catch_warnings(record=True) as seen:
        warnings.simplefilter("always")
        point_normals(flat_sample())
    assert [w.category for w in seen] == [GeomlWarning]
    assert seen[0].filename == __file__  # stacklevel points at the caller


def _warn_calls(path):
    tree = ast.parse(path.read_text(encoding="utf-8"), str(path))
    for node in ast.walk(tree):
        if isinstance(node, ast.Call):
            f = node.func
            name = f.attr if isinstance(f, ast.Attribute) else getattr(f, "id", "")
            if name == "warn":
                yield node


def _sources():
    for folder in ("geoml_math", "adapters"):
        yield from sorted((ROOT / folder).rglob("*.py"))


@pytest.mark.parametrize("path", list(_sources()), ids=lambda p: p.name)
def test_every_warning_the_library_raises_is_a_geoml_warning(path):
    for call in _warn_calls(path):
        category = call.args[1] if len(call.args) > 1 else None
        for kw in call.keywords:
            if kw.arg == "category":
                category = kw.value
        where = f"{path.relative_to(ROOT)}:{call.lineno}"
        assert isinstance(category, ast.Name), f"{where}: no warning class given"
        assert category.id == "GeomlWarning", f"{where}: warns {category.id}"
