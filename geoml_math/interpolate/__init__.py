"""Cubic splines and cubic convolution on grids (placeholder: being built)."""

__all__ = [
    "CubicSpline",
    "MonotonicCubicSpline",
    "CubicConv1D",
    "CubicConv2DSeparable",
    "CubicConv3DSeparable",
    "CubicConv2DFull",
    "CubicConvND",
]
