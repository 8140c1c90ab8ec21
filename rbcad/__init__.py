"""rbcad: exact circles and arcs as rational Bézier / NURBS curves.

The core (this package's top level) needs only numpy; sympy is used for exact
certificates, OpenCascade (OCP), build123d and CadQuery only by the CAD
modules, which are imported explicitly (``import rbcad.occ``).
"""

from __future__ import annotations

from .bernstein import bernstein_basis, bernstein_elevate, bernstein_product
from .bezier import RationalBezier
from .bspline import JointContinuity, RationalBSpline
from .errors import (
    KnotVectorError,
    NonFiniteError,
    NonPositiveWeightError,
    NotACircleError,
    NotPlanarError,
    OpenCascadeError,
    StepError,
    ParameterRangeError,
    RbcadError,
    ShapeError,
    ZeroDenominatorError,
)

__version__ = "0.1.0"

__all__ = [
    "RationalBezier",
    "RationalBSpline",
    "JointContinuity",
    "bernstein_product",
    "bernstein_basis",
    "bernstein_elevate",
    "RbcadError",
    "ShapeError",
    "NonFiniteError",
    "ParameterRangeError",
    "NonPositiveWeightError",
    "ZeroDenominatorError",
    "KnotVectorError",
    "NotACircleError",
    "NotPlanarError",
    "OpenCascadeError",
    "StepError",
    "__version__",
]
