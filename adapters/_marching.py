"""Zero level sets of a sampled field, through scikit-image.

The one place scikit-image is spoken: :func:`marching_cubes` for surfaces
and :func:`find_contours` for lines.  Both take a field sampled on a regular
grid (node values, axis 0 first) and return grid-index or spacing-scaled
coordinates, as scikit-image does; the caller moves them to its origin.
"""

from __future__ import annotations

import numpy as np

from geoml_math._lazy import require

__all__ = ["marching_cubes", "find_contours"]


def _measure(feature: str):
    return require("skimage.measure", feature, "tf")


def marching_cubes(
    volume: np.ndarray,
    *,
    spacing: tuple[float, float, float] | None = None,
    feature: str = "marching_cubes",
) -> tuple[np.ndarray, np.ndarray]:
    """Triangles of the zero level set of a 3-D field (Lewiner's marching cubes).

    Parameters
    ----------
    volume : (n0, n1, n2) ndarray of float64
        The field at the grid nodes.
    spacing : tuple of 3 floats, optional
        The grid steps; without them, vertices are in grid-index units.
    feature : str
        What needs it, named if scikit-image is missing.

    Returns
    -------
    verts : (v, 3) ndarray of float64
    faces : (f, 3) ndarray of int64

    Raises
    ------
    RuntimeError
        scikit-image's own, when no surface crosses the grid (zero only at
        corners).
    """
    measure = _measure(feature)
    kwargs = {} if spacing is None else {"spacing": tuple(spacing)}
    verts, faces, _, _ = measure.marching_cubes(
        volume, level=0.0, allow_degenerate=True, **kwargs
    )
    return np.asarray(verts, dtype=np.float64), np.asarray(faces, dtype=np.int64)


def find_contours(
    volume: np.ndarray, *, feature: str = "find_contours"
) -> list[np.ndarray]:
    """The zero contour lines of a 2-D field, in grid-index units.

    Parameters
    ----------
    volume : (n0, n1) ndarray of float64
    feature : str
        What needs it, named if scikit-image is missing.

    Returns
    -------
    lines : list of (k, 2) ndarray of float64
    """
    return _measure(feature).find_contours(volume, 0.0)
