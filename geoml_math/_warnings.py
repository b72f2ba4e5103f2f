"""The library's one warning class.

Every warning geoml-math raises is a :class:`GeomlWarning`, so a script can
silence, log or escalate the library's own warnings by category (a
``filterwarnings`` entry by module does not work: a warning raised with
``stacklevel=2`` is attributed to the caller's module, not the library's).
"""

from __future__ import annotations

__all__ = ["GeomlWarning"]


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
