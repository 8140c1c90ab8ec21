"""The kernel: homogeneous rational Bézier curves and B-splines, Bernstein algebra, tensor-product surfaces and volumes.

Pure numpy (sympy or Fractions for exact rows); nothing here imports OpenCascade.
"""

from rbcad.kernel.bernstein import bernstein_basis, bernstein_elevate, bernstein_product
from rbcad.kernel.bezier import RationalBezier
from rbcad.kernel.bspline import JointContinuity, RationalBSpline
from rbcad.kernel.curve import RationalCurve
from rbcad.kernel.surface import RationalBezierSurface, RationalBSplineSurface, implicit_certificate, revolve
from rbcad.kernel.volume import RationalBSplineVolume

__all__ = [
    "RationalCurve",
    "RationalBezier",
    "RationalBSpline",
    "JointContinuity",
    "bernstein_product",
    "bernstein_basis",
    "bernstein_elevate",
    "RationalBezierSurface",
    "RationalBSplineSurface",
    "RationalBSplineVolume",
    "revolve",
    "implicit_certificate",
]
