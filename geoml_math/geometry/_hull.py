"""Placeholder: being built (see the issue tracker)."""

__all__ = ["ConcaveHull", "concave_hull"]


class ConcaveHull:
    def __init__(self, points, length):
        raise NotImplementedError("ConcaveHull is not built yet")


def concave_hull(points, length):
    raise NotImplementedError("concave_hull is not built yet")
