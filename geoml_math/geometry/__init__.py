"""Geometry: rotations, triangulated surfaces, lattices, declustering.

Arrays in, arrays out. Importing this module loads NumPy and SciPy only:
matplotlib, trimesh, libigl, embree and manifold3d are imported by the
functions that use them, and TensorFlow, VTK and scikit-image never.
"""

from geoml_math.geometry._declus import declustering_weights
from geoml_math.geometry._edges import (
    components,
    edge_defects,
    open_edges,
    reversed_edges,
)
from geoml_math.geometry._faces import (
    area,
    bounding_box,
    signed_volume,
    single_valued,
    vertex_normals,
)
from geoml_math.geometry._fans import fan_triangulation
from geoml_math.geometry._hull import ConcaveHull, concave_hull
from geoml_math.geometry._inside import inside_solid
from geoml_math.geometry._lattice import (
    dyadic_complement,
    dyadic_overlaps,
    grow,
    sub_block_index,
    trilinear_weights,
    unit_sub_grid,
)
from geoml_math.geometry._normals import point_normals
from geoml_math.geometry._repair import drop_degenerate_faces, split_touching_edges
from geoml_math.geometry._rotation import (
    angles_from_rotation_matrix,
    azimuth_from_xy,
    dip_from_vec,
    rotation_matrix,
    rotation_matrix_from_points,
    vector_product,
)
from geoml_math.geometry._sheet import sheet_elevation, sheet_interpolator
from geoml_math.geometry._weld import weld

__all__ = [
    "rotation_matrix",
    "rotation_matrix_from_points",
    "azimuth_from_xy",
    "dip_from_vec",
    "angles_from_rotation_matrix",
    "vector_product",
    "fan_triangulation",
    "vertex_normals",
    "area",
    "single_valued",
    "signed_volume",
    "bounding_box",
    "weld",
    "edge_defects",
    "open_edges",
    "reversed_edges",
    "components",
    "drop_degenerate_faces",
    "split_touching_edges",
    "sheet_interpolator",
    "sheet_elevation",
    "inside_solid",
    "ConcaveHull",
    "concave_hull",
    "declustering_weights",
    "sub_block_index",
    "unit_sub_grid",
    "trilinear_weights",
    "dyadic_overlaps",
    "dyadic_complement",
    "grow",
    "point_normals",
]
