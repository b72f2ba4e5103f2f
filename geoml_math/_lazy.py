"""Importing the heavy optional libraries only where they are used.

``require`` raises an ImportError naming the function that needed the module
and the pip extra that installs it.  Only ``ImportError`` is caught: a broken
install must not pass for a missing one.
"""

from __future__ import annotations

import importlib
from types import ModuleType

__all__ = ["require"]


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
