"""Placeholder: being built (see the issue tracker)."""

__all__ = ["inside_solid"]


def inside_solid(mesh, coordinates):
    raise NotImplementedError("inside_solid is not built yet")
