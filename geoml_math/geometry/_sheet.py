"""Placeholder: being built (see the issue tracker)."""

__all__ = ["sheet_interpolator", "sheet_elevation"]


def sheet_interpolator(points, triangles):
    raise NotImplementedError("sheet_interpolator is not built yet")


def sheet_elevation(interpolator, coordinates):
    raise NotImplementedError("sheet_elevation is not built yet")
