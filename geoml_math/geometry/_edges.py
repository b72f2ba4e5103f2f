"""Placeholder: being built (see the issue tracker)."""

__all__ = ["edge_defects", "open_edges", "reversed_edges", "components"]


def edge_defects(points, triangles, precision=6):
    raise NotImplementedError("edge_defects is not built yet")


def open_edges(points, triangles, precision=6):
    raise NotImplementedError("open_edges is not built yet")


def reversed_edges(points, triangles, precision=6):
    raise NotImplementedError("reversed_edges is not built yet")


def components(points, triangles, precision=6):
    raise NotImplementedError("components is not built yet")
