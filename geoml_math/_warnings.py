"""The library's one warning class.

Every warning geoml-math raises is a :class:`GeomlWarning`, so a script can
silence, log or escalate the library's own warnings by category (a
``filterwarnings`` entry by module does not work: a warning raised with
``stacklevel=2`` is attributed to the caller's module, not the library's).
"""

from __future__ import annotations

import sys
import warnings
from pathlib import Path
from types import FrameType

__all__ = ["GeomlWarning", "warn_caller"]

_HERE = Path(__file__).resolve().parent
# An installed wheel holds the adapters inside the package; an editable
# install of the source tree maps them from the sibling ``adapters`` folder.
_LIBRARY = (str(_HERE) + "/", str(_HERE.parent / "adapters") + "/")


class GeomlWarning(UserWarning):
    """Legal but doubtful input, or a numerical fallback the caller should know of.

    A subclass of ``UserWarning``, so existing ``UserWarning`` filters still
    catch it.

    Examples
    --------
    >>> import warnings
    >>> from geoml_math import GeomlWarning
    >>> with warnings.catch_warnings():
    ...     warnings.simplefilter("error", GeomlWarning)  # escalate them all
    """


def warn_caller(message: str) -> None:
    """Warn with a :class:`GeomlWarning` attributed to the caller's own line.

    The first frame outside the package (``geoml_math`` and its adapters) is
    the one the warning names, however deep in the library it was raised.
    """
    level = 2
    frame: FrameType | None = sys._getframe(1)
    while frame is not None and _inside(frame.f_code.co_filename):
        level, frame = level + 1, frame.f_back
    warnings.warn(message, GeomlWarning, stacklevel=level)


def _inside(filename: str) -> bool:
    try:
        path = str(Path(filename).resolve())
    except (OSError, ValueError):
        return False
    return path.startswith(_LIBRARY)
