"""Placeholder: being built (see the issue tracker)."""

__all__ = ["point_normals"]


def point_normals(points, k=12, orient="concave"):
    raise NotImplementedError("point_normals is not built yet")
