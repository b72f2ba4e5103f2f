"""matplotlib.tri for the sheet interpolator, built from a recipe that pickles.

matplotlib's ``LinearTriInterpolator`` does not pickle (its triangulation and
trapezoid map hold C++ objects), so a sheet travels to dask workers as the
arrays it is built from: :class:`SheetRecipe`, which builds the interpolator
on first use, once per process, and pickles without it.  This is the only
place the sheet's matplotlib objects are made; none of their private
attributes is read.  matplotlib is imported inside the functions.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, TypeAlias

import numpy as np

from geoml_math._blockwise import PerProcess

if TYPE_CHECKING:  # annotations only: matplotlib is imported where it is used
    from matplotlib.tri import LinearTriInterpolator

__all__ = ["SheetInterpolator", "SheetRecipe", "is_tri_interpolator"]

#: What :func:`~geoml_math.geometry.sheet_interpolator` returns, named for
#: annotations: a ``matplotlib.tri.LinearTriInterpolator``.
SheetInterpolator: TypeAlias = "LinearTriInterpolator"


def is_tri_interpolator(obj: object) -> bool:
    """Whether ``obj`` is a matplotlib ``TriInterpolator``."""
    from matplotlib.tri import TriInterpolator

    return isinstance(obj, TriInterpolator)


class SheetRecipe(PerProcess):
    """A sheet's ``LinearTriInterpolator`` as the arrays it is built from.

    Parameters
    ----------
    xy : (n, 2) ndarray of float64
        Vertex (x, y), as centred by the caller on ``origin``.
    triangles : (m, 3) ndarray of int
        The triangles the heights are read from.
    z : (n,) ndarray of float64
        Vertex heights.
    search_xy : (k, 2) ndarray of float64
        Vertex (x, y) of the triangulation the trapezoid map searches.
    search_triangles : (m, 3) ndarray of int
        Its triangles, one per triangle of ``triangles``.
    mask : (m,) ndarray of bool
        Triangles left out of both.
    origin : (2,) ndarray of float64
        The (x, y) the locations asked are to be shifted by; held here for
        the caller, not used in building.

    Notes
    -----
    The interpolator is built from the same arrays by the same calls
    wherever it is built, so a worker's answers are the caller's.
    ``built()`` raises matplotlib's ``RuntimeError`` when the trapezoid map
    cannot be made (triangles overlapping in plan).
    """

    def __init__(
        self,
        xy: np.ndarray,
        triangles: np.ndarray,
        z: np.ndarray,
        search_xy: np.ndarray,
        search_triangles: np.ndarray,
        mask: np.ndarray,
        origin: np.ndarray,
    ) -> None:
        super().__init__()
        self.xy = xy
        self.triangles = triangles
        self.z = z
        self.search_xy = search_xy
        self.search_triangles = search_triangles
        self.mask = mask
        self.origin = origin

    def make(self) -> LinearTriInterpolator:
        """The ``matplotlib.tri.LinearTriInterpolator``, as ``built()`` keeps it."""
        from matplotlib.tri import (
            LinearTriInterpolator,
            TrapezoidMapTriFinder,
            Triangulation,
        )

        sx, sy = self.search_xy[:, 0], self.search_xy[:, 1]
        search = Triangulation(sx, sy, self.search_triangles, mask=self.mask)
        finder = TrapezoidMapTriFinder(search)
        x, y = self.xy[:, 0], self.xy[:, 1]
        own = Triangulation(x, y, self.triangles, mask=self.mask)
        return LinearTriInterpolator(own, np.asarray(self.z), trifinder=finder)
