"""Placeholder: being built (see the issue tracker)."""

__all__ = [
    "rotation_matrix",
    "rotation_matrix_from_points",
    "azimuth_from_xy",
    "dip_from_vec",
    "angles_from_rotation_matrix",
    "vector_product",
]


def rotation_matrix(azimuth=0.0, dip=0.0, rake=0.0):
    raise NotImplementedError("rotation_matrix is not built yet")


def rotation_matrix_from_points(points):
    raise NotImplementedError("rotation_matrix_from_points is not built yet")


def azimuth_from_xy(x, y):
    raise NotImplementedError("azimuth_from_xy is not built yet")


def dip_from_vec(vec):
    raise NotImplementedError("dip_from_vec is not built yet")


def angles_from_rotation_matrix(rotmat):
    raise NotImplementedError("angles_from_rotation_matrix is not built yet")


def vector_product(vec1, vec2):
    raise NotImplementedError("vector_product is not built yet")
