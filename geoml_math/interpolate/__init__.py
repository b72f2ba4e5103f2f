"""Cubic splines and cubic convolution on grids (TensorFlow, float64).

* :class:`CubicSpline`, :class:`MonotonicCubicSpline`: batched piecewise
  cubic Hermite splines over [N, B] knots, with an exact inverse.
* :class:`CubicConv1D`, :class:`CubicConv2DSeparable`,
  :class:`CubicConv3DSeparable`, :class:`CubicConv2DFull`,
  :class:`CubicConvND`: Keys' cubic convolution on regular grids.
"""

from geoml_math._lazy import require

# Without the extra, the import fails naming it, not with a bare
# "No module named 'tensorflow'".
require("tensorflow", "geoml_math.interpolate", "tf")
del require  # not a public name of this module

from geoml_math.interpolate._cubic_conv import (  # noqa: E402 (after the guard)
    CubicConv1D,
    CubicConv2DFull,
    CubicConv2DSeparable,
    CubicConv3DSeparable,
    CubicConvND,
)
from geoml_math.interpolate._spline import CubicSpline, MonotonicCubicSpline  # noqa: E402 (after the guard)

__all__ = [
    "CubicSpline",
    "MonotonicCubicSpline",
    "CubicConv1D",
    "CubicConv2DSeparable",
    "CubicConv3DSeparable",
    "CubicConv2DFull",
    "CubicConvND",
]
