"""geoml-math: the geometry geological models are built on, arrays in, arrays out.

Submodules (imported on demand, so ``import geoml_math`` stays light):

* :mod:`geoml_math.geometry`: rotations, triangulated-surface predicates and
  repairs, lattices, declustering, concave hulls, point normals.
* :mod:`geoml_math.rbf`: parameter-free Hermite RBF implicit surfaces
  (TensorFlow).
* :mod:`geoml_math.tf`: TensorFlow helpers.
* :mod:`geoml_math.interpolate`: cubic splines and cubic convolution on grids
  (TensorFlow).
* :mod:`geoml_math.testing`: comparison helpers for tests.
* :mod:`geoml_math.adapters`: reading and writing mesh files (DXF, STL, OBJ,
  PLY, OFF) and converting to and from trimesh and pyvista.
* :mod:`geoml_math.validate`: the validation report ``geoml-math check``
  prints, as values (:func:`~geoml_math.validate.validate`,
  :func:`~geoml_math.validate.validate_file`).
* :mod:`geoml_math.plot`: pictures of a surface's defects, of concave hulls
  and of declustering.
* :mod:`geoml_math.cli`: the ``geoml-math`` command (check, clean, compare).

Every warning the library raises is a :class:`GeomlWarning` (a
``UserWarning``), importable from here.
"""

from geoml_math._warnings import GeomlWarning

__version__ = "0.1.0"

__all__ = ["GeomlWarning", "__version__"]
