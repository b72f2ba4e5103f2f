"""Importing and calling the heavy optional libraries only where they are used.

``require`` raises an ImportError naming the function that needed the module
and the pip extra that installs it.  Only ``ImportError`` is caught: a broken
install must not pass for a missing one.

``foreign_errors`` wraps a call into a third-party engine so that none of its
own exception types (``manifold3d.ManifoldError``, a pybind11 or VTK error
class, ...) escapes a public function: they become a ``RuntimeError`` naming
the engine, with the original chained as its cause.  Python's own exception
types pass through unchanged.
"""

from __future__ import annotations

import builtins
import contextlib
import importlib
from collections.abc import Iterator
from types import ModuleType

__all__ = ["require", "foreign_errors"]


def require(module: str, feature: str, extra: str | None = None) -> ModuleType:
    """Import ``module`` or explain how to get it.

    Parameters
    ----------
    module : str
        The importable name, e.g. ``"pyvista"``.
    feature : str
        What needs it, e.g. ``"inside_solid(method='vtk')"``.
    extra : str, optional
        The geoml-math extra that installs it, e.g. ``"vtk"``.

    Returns
    -------
    module : module
    """
    try:
        return importlib.import_module(module)
    except ImportError as exc:
        hint = (
            f"pip install 'geoml-math[{extra}]'" if extra else f"pip install {module}"
        )
        raise ImportError(
            f"{feature} needs the optional package {module!r}, which could not be "
            f"imported ({exc}); install it with: {hint}"
        ) from exc


@contextlib.contextmanager
def foreign_errors(engine: str) -> Iterator[None]:
    """Turn an exception of a type defined outside Python into RuntimeError.

    Parameters
    ----------
    engine : str
        What was called, e.g. ``"libigl's winding number"``: named in the
        message.
    """
    try:
        yield
    except Exception as exc:
        if getattr(builtins, type(exc).__name__, None) is type(exc):
            raise
        raise RuntimeError(
            f"{engine} failed with {type(exc).__module__}.{type(exc).__qualname__}: "
            f"{exc}"
        ) from exc
