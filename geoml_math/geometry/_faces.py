"""Placeholder: being built (see the issue tracker)."""

__all__ = [
    "fan_triangulation",
    "vertex_normals",
    "area",
    "single_valued",
    "signed_volume",
    "bounding_box",
]


def fan_triangulation(faces):
    raise NotImplementedError("fan_triangulation is not built yet")


def vertex_normals(points, triangles):
    raise NotImplementedError("vertex_normals is not built yet")


def area(points, triangles):
    raise NotImplementedError("area is not built yet")


def single_valued(points, triangles, tolerance=1e-09):
    raise NotImplementedError("single_valued is not built yet")


def signed_volume(points, triangles):
    raise NotImplementedError("signed_volume is not built yet")


def bounding_box(points):
    raise NotImplementedError("bounding_box is not built yet")
