"""Placeholder: being built (see the issue tracker)."""

__all__ = ["drop_degenerate_faces", "split_touching_edges"]


def drop_degenerate_faces(points, triangles, precision=6):
    raise NotImplementedError("drop_degenerate_faces is not built yet")


def split_touching_edges(points, triangles, precision=6):
    raise NotImplementedError("split_touching_edges is not built yet")
