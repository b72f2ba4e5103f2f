"""Placeholder: being built (see the issue tracker)."""

__all__ = [
    "sub_block_index",
    "unit_sub_grid",
    "trilinear_weights",
    "dyadic_overlaps",
    "dyadic_complement",
    "grow",
]


def sub_block_index(discretization):
    raise NotImplementedError("sub_block_index is not built yet")


def unit_sub_grid(discretization):
    raise NotImplementedError("unit_sub_grid is not built yet")


def trilinear_weights(discretization):
    raise NotImplementedError("trilinear_weights is not built yet")


def dyadic_overlaps(origin, size):
    raise NotImplementedError("dyadic_overlaps is not built yet")


def dyadic_complement(origin, size, shape, coarsest):
    raise NotImplementedError("dyadic_complement is not built yet")


def grow(corners, marked, rings):
    raise NotImplementedError("grow is not built yet")
