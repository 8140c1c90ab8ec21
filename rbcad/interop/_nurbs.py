"""What every interop writer needs of an rbcad curve: one B-spline form, and Euclidean points with positive weights."""

from __future__ import annotations

__all__ = ["as_bspline", "as_bspline_surface", "euclidean"]

import numpy as np

from rbcad.errors import ShapeError
from rbcad.kernel.bezier import RationalBezier
from rbcad.kernel.bspline import RationalBSpline
from rbcad.kernel.surface import RationalBezierSurface, RationalBSplineSurface


def as_bspline(curve: RationalBezier | RationalBSpline) -> RationalBSpline:
    """A Bézier as the B-spline on [0, 1] with knots 0^(p+1) 1^(p+1); a B-spline as it is."""
    return curve if isinstance(curve, RationalBSpline) else RationalBSpline.from_beziers([curve], [0.0, 1.0])


def as_bspline_surface(surface: RationalBezierSurface | RationalBSplineSurface) -> RationalBSplineSurface:
    """A Bézier patch as the B-spline surface on [0, 1]² (:meth:`RationalBSplineSurface.from_bezier`); a B-spline as it is."""
    return surface if isinstance(surface, RationalBSplineSurface) else RationalBSplineSurface.from_bezier(surface)


def euclidean(rows: np.ndarray, where: str, what: str) -> tuple[np.ndarray, np.ndarray]:
    """``(points, weights)`` of homogeneous rows (last axis ``(w P, w)``), for formats that store Euclidean points:
    every weight must be positive (``where``, e.g. "in a DXF SPLINE"; ``what``, "curve" or "surface")."""
    weights = rows[..., -1]
    if np.any(weights <= 0):
        raise ShapeError(f"weights must be > 0 {where} (it stores Euclidean control points); this {what} has one of {weights.min():.17g}")
    return rows[..., :-1] / weights[..., None], weights
