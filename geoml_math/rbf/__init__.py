"""Parameter-free radial basis function interpolants for implicit surfaces.

An implicit surface is the zero level set of a scalar field fitted to points
on it, with value zero, and to normals, as its gradient. The field is a
polyharmonic radial basis function expansion with a linear drift: no range,
no trainable parameter, one linear solve. The Hermite form takes the normals
as gradient constraints (Macedo et al. 2011; Hillier et al. 2014); the
off-surface form of Carr et al. (2001) turns each normal into two displaced
points instead, which is what lets the thin-plate spline and the linear
basis, not twice differentiable at the origin, be used.
"""

from geoml_math._lazy import require

# Without the extra, the import fails naming it, not with a bare
# "No module named 'tensorflow'".
require("tensorflow", "geoml_math.rbf", "tf")
del require  # not a public name of this module

from geoml_math.rbf._hermite import HermiteRBF  # noqa: E402 (after the guard)
from geoml_math.rbf._tf_system import field, solve_hermite  # noqa: E402 (after the guard)

__all__ = ["solve_hermite", "field", "HermiteRBF"]
