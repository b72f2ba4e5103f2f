"""Shared test configuration."""

from __future__ import annotations

import os
from pathlib import Path

from hypothesis import HealthCheck, settings

ROOT = Path(__file__).resolve().parents[1]
FIXTURES = ROOT / "fixtures"

settings.register_profile(
    "ci",
    max_examples=40,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow],
)
settings.register_profile("dev", max_examples=25, deadline=None)
settings.load_profile(os.environ.get("HYPOTHESIS_PROFILE", "ci"))


# --- the slow tests ----------------------------------------------------------
# `pytest -m "not slow"` is the quick loop while working (under a minute on 2
# cores); CI runs everything.  Slow are: whole modules whose cost is their
# set-up (the docs build and ruff, subprocess runs, the Dask LocalCluster),
# every test using the cluster, and the few single tests measured at a second
# or more on a quiet 2-core machine (`pytest --durations=40`): XLA compiles,
# traced solves, large hypothesis searches.  Kept here, in one list, so a
# test file needs no edit to join it; names that no longer exist are reported.
SLOW_MODULES = {"test_project.py", "test_imports.py", "test_dask.py"}
SLOW_FIXTURES = {"client"}
SLOW_TESTS = {
    "test_a_reversed_triangle_is_another_surface",
    "test_renumbered_reordered_rotated_is_the_same_surface",
    "test_the_xla_kernels_for_large_batches_match_the_plain_ones",
    "test_any_mesh_round_trips_through_a_mesh_entity",
    "test_near_singular_solve_falls_back_inside_tf_function_too",
    "test_gradient_through_solve_and_field_matches_finite_differences",
    "test_invert_runs_inside_tf_function",
    "test_invert_derivative_is_the_implicit_one",
    "test_check_does_not_import_tensorflow",
    "test_importing_the_engines_loads_none_of_their_libraries",
    "test_importing_geometry_does_not_load_matplotlib_tri",
    "test_tutorial_code_runs_and_its_output_numbers_and_pictures_are_put_in",
}


def pytest_collection_modifyitems(config, items):
    import pytest

    seen = set()
    for item in items:
        name = getattr(item, "originalname", item.name)
        fixtures = set(getattr(item, "fixturenames", ()))
        if (
            item.path.name in SLOW_MODULES
            or name in SLOW_TESTS
            or fixtures & SLOW_FIXTURES
        ):
            item.add_marker(pytest.mark.slow)
        seen.add(name)
    whole_suite = not config.args or config.args == config.getini("testpaths")
    missing = SLOW_TESTS - seen
    if whole_suite and missing and not config.option.keyword:
        raise pytest.UsageError(
            "tests/conftest.py SLOW_TESTS names tests that do not exist: "
            f"{sorted(missing)}"
        )
