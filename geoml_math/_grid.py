"""Whether a grid axis is evenly spaced: the one check (private, NumPy only).

Cubic convolution and the RBF contour grids both take axes as node
coordinates and use only their first node and step; this is where an axis
is judged close enough to even for that.
"""

from __future__ import annotations

import numpy as np

__all__ = ["STEP_TOLERANCE", "mean_step", "uneven_step"]

#: How far (as a fraction of the step) a step may differ from the mean step,
#: on top of the rounding of the coordinates themselves.
STEP_TOLERANCE = 1e-6


def mean_step(axis: np.ndarray) -> np.float64:
    """The mean step of a 1-D float axis of at least 2 nodes: span / (n - 1)."""
    return (axis[-1] - axis[0]) / (axis.size - 1)


def uneven_step(axis: np.ndarray) -> int | None:
    """The first step of a 1-D float axis that is not even, or None.

    Parameters
    ----------
    axis : (n,) ndarray of float64
        Finite node coordinates, n >= 2, with a positive :func:`mean_step`.

    Returns
    -------
    int or None
        The index ``i`` of the first step ``axis[i + 1] - axis[i]`` that is
        not positive or differs from the mean step by more than
        :data:`STEP_TOLERANCE` of it plus eight float64 roundings of the
        largest coordinate (mine-grid coordinates of 1e6 m and more round
        their steps); None when every step is even.

    Examples
    --------
    >>> uneven_step(np.array([0.0, 1.0, 2.0])) is None
    True
    >>> uneven_step(np.array([0.0, 1.0, 3.0, 4.0]))  # the mean step is 4/3
    0
    """
    steps = np.diff(axis)
    step = mean_step(axis)
    slack = STEP_TOLERANCE * step + 8 * np.finfo(np.float64).eps * np.abs(axis).max()
    bad = (np.abs(steps - step) > slack) | ~(steps > 0)
    return int(np.argmax(bad)) if bad.any() else None
