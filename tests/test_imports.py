"""Importing the geometry layer stays light."""

from __future__ import annotations

import subprocess
import sys

import pytest

HEAVY = ("tensorflow", "pyvista", "vtk", "skimage")


def _loaded_after(statement):
    code = (
        f"import sys; {statement}; "
        f"print(' '.join(m for m in {HEAVY!r} if m in sys.modules))"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True
    )
    return out.stdout.split()


@pytest.mark.parametrize(
    "statement",
    [
        "import geoml_math",
        "import geoml_math.geometry",
        "import geoml_math.adapters",
        "import geoml_math.testing",
        "import geoml_math.cli",
    ],
)
def test_import_loads_no_heavy_library(statement):
    assert _loaded_after(statement) == []


def test_a_missing_optional_package_names_the_extra_to_install():
    from geoml_math._lazy import require

    with pytest.raises(ImportError, match=r"pip install 'geoml-math\[vtk\]'"):
        require("no_such_module_geoml", "inside_solid(method='vtk')", "vtk")


@pytest.mark.parametrize(
    "module", ["geoml_math.tf", "geoml_math.rbf", "geoml_math.interpolate"]
)
def test_the_tf_modules_without_tensorflow_name_the_extra(module):
    # sys.modules[name] = None makes "import name" raise ImportError, as on a
    # machine where the extra was not installed.
    code = (
        "import sys; sys.modules['tensorflow'] = None\n"
        "try:\n"
        f"    import {module}\n"
        "except ImportError as exc:\n"
        "    print(type(exc).__name__, exc)\n"
    )
    out = subprocess.run(
        [sys.executable, "-c", code], capture_output=True, text=True, check=True
    ).stdout
    assert out.startswith("ImportError"), out
    assert "pip install 'geoml-math[tf]'" in out
    assert module in out
