"""rbcad: exact circles and arcs as rational Bézier / NURBS curves.

Layers (each a folder): the kernel (:mod:`rbcad.kernel`), the constructions
(:mod:`rbcad.circles`) and their measures (:mod:`rbcad.analysis`) are pure maths
(numpy, sympy); :mod:`rbcad.occ` is everything that needs OpenCascade (OCP);
:mod:`rbcad.build123d` and :mod:`rbcad.cadquery` adapt it to those libraries and
:mod:`rbcad.cli` is the ``rbcad`` command.  The maths is written up in ``docs/``.
"""

from __future__ import annotations

from rbcad.kernel.bernstein import bernstein_basis, bernstein_elevate, bernstein_product
from rbcad.kernel.bezier import RationalBezier
from rbcad.kernel.bspline import JointContinuity, RationalBSpline
from rbcad.kernel.curve import RationalCurve
from rbcad.errors import (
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
    "RationalCurve",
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
