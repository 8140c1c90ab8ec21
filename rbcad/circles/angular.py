r"""The unit circle between two angles, parametrised over those angles: what a native circle, cylinder or torus becomes.

OpenCascade's circles and surfaces of revolution are parametrised by the angle :math:`\theta`:
:math:`(\cos\theta, \sin\theta)` on :math:`[\theta_0, \theta_1]`.  :func:`angle_arc` gives the same arc as an
exact rational B-spline *on the same interval* :math:`[\theta_0, \theta_1]`, with
:math:`C(\theta_0) = (\cos\theta_0, \sin\theta_0)` and :math:`C(\theta_1) = (\cos\theta_1, \sin\theta_1)`, so a converted
edge keeps its parameter range and its vertices' parameters.  Inside, the parameter is the nearly uniform one of
:func:`rbcad.circles.arc` (speed ratio 1.0044 at degree 6, 1.00005 at degree 8), not the angle itself (no rational
curve is parametrised by arc length).

The arc is cut into equal pieces of at most :data:`MAX_PIECE_SWEEP` for its degree (quadratics 90 degrees, so the
smallest weight is :math:`\cos 45^\circ`; cubics 120 degrees; degree >= 4: 359 degrees, the last sweep of the
stored optima), each an optimal arc of :func:`rbcad.circles.arc` turned into place; a whole turn of degree >= 5 is
one span of :func:`rbcad.circles.circle`.

From degree 4 on, an arc is therefore one span (smallest weight 0.006 at degree 4 and 359 degrees, 0.2 at degree
5, 0.68 at degree 8).  That is what OpenCascade measures right: ``BRepGProp`` integrates each edge with one Gauss rule
over its whole range, and across the joint of two pieces — tangent-continuous, its second derivative not — the
rule converges slowly: the area of a plane face bounded by a 270-degree arc of two pieces was 1.2e-7 off at degree
4, 6e-8 at 5, 2.5e-10 at 6 and 2.6e-12 at 8; one span, 1e-15 at every degree (measured on ``to_nurbs`` results,
``tests/test_nurbs.py``).
"""

from __future__ import annotations

import math

import numpy as np

from rbcad._validate import degree as valid_degree
from rbcad._validate import finite_float, shown
from rbcad.circles.any_degree import arc, circle
from rbcad.errors import ParameterRangeError
from rbcad.kernel.bezier import RationalBezier
from rbcad.kernel.bspline import RationalBSpline

__all__ = ["angle_arc", "MAX_PIECE_SWEEP", "FULL_TURN_TOLERANCE"]

#: the largest sweep (radians) of one piece, by degree (degree >= 4: the last entry).
MAX_PIECE_SWEEP = {2: math.pi / 2, 3: 2 * math.pi / 3, 4: math.radians(359)}
#: a sweep within this (relative) of 2 pi is a whole turn (the angles of a closed face or edge, as read from a file).
FULL_TURN_TOLERANCE = 1e-12


def _turned(piece: RationalBezier, angle: float) -> RationalBezier:
    """``piece`` (2-D, homogeneous rows ``(w x, w y, w)``) rotated by ``angle`` about the origin."""
    c, s = math.cos(angle), math.sin(angle)
    rows = np.asarray(piece.float_homogeneous, dtype=float)
    out = rows.copy()
    out[:, 0] = c * rows[:, 0] - s * rows[:, 1]
    out[:, 1] = s * rows[:, 0] + c * rows[:, 1]
    return RationalBezier.from_homogeneous(out)


def angle_arc(start: float, end: float, degree: int) -> RationalBSpline:
    r"""The unit circle from angle ``start`` to ``end`` (radians, ``0 < end - start <= 2 pi``) on the domain ``[start, end]``.

    Parameters
    ----------
    start, end : float
        The angles of the arc's ends; the arc turns counter-clockwise from ``start``.  A sweep within
        :data:`FULL_TURN_TOLERANCE` of :math:`2\pi` is a whole turn.
    degree : int
        2 .. :data:`rbcad.circles.MAX_DEGREE`.

    Returns
    -------
    RationalBSpline
        A 2-D float spline, all weights positive, knots at the pieces' joints
        :math:`\theta_0 + k(\theta_1 - \theta_0)/K`, ends exactly at ``start`` and ``end``.
    """
    p = valid_degree("degree", degree)
    a, b = finite_float("start", start), finite_float("end", end)
    sweep = b - a
    turn = 2 * math.pi
    if not 0 < sweep <= turn * (1 + FULL_TURN_TOLERANCE):
        raise ParameterRangeError(f"end - start must lie in (0, 2 pi] radians, got {shown(sweep)} (start {start!r}, end {end!r})")
    full = sweep >= turn * (1 - FULL_TURN_TOLERANCE)
    if full and p >= 5:
        (span,) = circle(p).beziers()
        return RationalBSpline.from_beziers([_turned(span, a)], [a, b])
    pieces = max(1, math.ceil(sweep / MAX_PIECE_SWEEP[min(p, 4)] * (1 - 1e-12)))
    step = (turn if full else sweep) / pieces
    unit = arc(step, p)  # symmetric about +x: from -step/2 to +step/2
    spans = [_turned(unit, a + (k + 0.5) * step) for k in range(pieces)]
    breaks = np.linspace(a, b, pieces + 1)
    breaks[0], breaks[-1] = a, b
    return RationalBSpline.from_beziers(spans, breaks)
