"""Sphinx configuration for geoml-math."""

import sys
from pathlib import Path

import geoml_math

sys.path.insert(0, str(Path(__file__).parent / "_ext"))

project = "geoml-math"
author = "geoml-math developers"
release = geoml_math.__version__
version = release

extensions = [
    "sphinx.ext.autodoc",
    "sphinx.ext.autosummary",
    "sphinx.ext.mathjax",
    "sphinx.ext.viewcode",
    "numpydoc",
    "tutorial_run",
]

autodoc_default_options = {"members": True, "member-order": "bysource"}
autodoc_typehints = "none"
# Summary tables on the API pages, no stub pages generated.
autosummary_generate = False
numpydoc_show_class_members = False
numpydoc_xref_param_type = False
numpydoc_validation_checks = set()

html_theme = "alabaster"
exclude_patterns = ["_build"]
nitpicky = False
