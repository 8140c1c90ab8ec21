r"""How rbcad hands a curve to OpenCascade, so that OpenCascade's own numbers are right.

The curve is always the same exact curve; what rbcad chooses is its
*representation*: the knots, and whether a closed curve is one edge or one edge
per Bézier span.  The choice matters because OpenCascade's ``BRepGProp`` —
behind build123d's ``.length/.area/.volume`` and CadQuery's
``.Length()/.Area()/.Volume()`` — integrates with a fixed Gauss rule whose
order comes from the representation (OCCT ``BRepGProp_Face``,
``BRepGProp_Gauss``; measured in ``tests/test_occ_measurable.py``):

* a planar face: one Gauss interval per boundary edge, with
  :math:`N = \min(\max(4,\ 2(p+1)(k)),\ 61)` points for an edge of degree
  :math:`p` and :math:`k` knot spans — never split at the knots, so more
  *single* knots give more points on the same interval;
* the lateral face of a prism or a revolution: 18 points over the whole
  basis curve, whatever its knots — exact enough only when the curve's speed is
  nearly constant (speed ratio of the degree-6 optimal circle 1.0044:
  ~7e-14; degree 8, 1.00005: ~2e-16; the quadratic 4-arc circle: 3e-3).

Representations (the ``representation=`` keyword of every edge, wire, face and
build123d/CadQuery object):

``"measurable"`` (default)
    One edge; every Bézier span cut into equal spans (:func:`rbcad.kernel.refine.subdivided`)
    until :math:`2(p+1)k \ge` :data:`TARGET_GAUSS_POINTS` (30).  With a circle of
    degree >= 6 OpenCascade's default length, area and volume are then within
    ~1e-13 of exact (degree 8: ~3e-16).  For degree <= 5 the lateral faces stay
    off (degree 4/5: ~1e-10, degree 2/3: ~3e-3): no knots can fix an 18-point
    rule over a non-uniform parametrization.
``"as-built"``
    One edge with exactly the construction's knots.
``"per-span"``
    One edge per Bézier span, each refined as ``"measurable"``; a closed curve
    of one span (the optimal circles of degree >= 4) is cut into three equal
    spans first (or as many as ``"measurable"`` makes) — as OpenCascade's ``BRepFill_Evolved`` cuts its own closed circles,
    which it cannot do for a B-spline (docs/opencascade.md §14: one closed
    B-spline edge ends the process in ``cutThruAll`` and tapered extrusions).
    OpenCascade's numbers are right for every degree (~1e-16;
    tests/test_occ_measurable.py), but a prism over a circle of 3 edges has 3
    lateral faces, not 1.

What no representation fixes: ``BRepGProp`` *with* ``eps`` (CadQuery's
``Volume(tol)``) integrates the lateral face of a prism or revolution with
about 6 points over the whole circle and never refines that direction, so it
stays ~1e-7..4e-2 off for every one-edge B-spline circle, OpenCascade's own
NURBS circles included (pinned in ``tests/test_occ_measurable.py``).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from rbcad._validate import shown
from rbcad.errors import ParameterRangeError
from rbcad.kernel.bspline import RationalBSpline
from rbcad.kernel.curve import RationalCurve
from rbcad.kernel.refine import subdivided

__all__ = [
    "REPRESENTATIONS",
    "ONE_EDGE_REPRESENTATIONS",
    "DEFAULT_REPRESENTATION",
    "TARGET_GAUSS_POINTS",
    "gauss_points",
    "measurable",
    "edge_curves",
    "check_representation",
    "one_edge",
]

REPRESENTATIONS = ("measurable", "as-built", "per-span")
#: The representations that give one edge.
ONE_EDGE_REPRESENTATIONS = ("measurable", "as-built")
DEFAULT_REPRESENTATION = "measurable"
#: Gauss points BRepGProp should use on a boundary edge (it caps them at 61).
TARGET_GAUSS_POINTS = 30


def check_representation(representation: str) -> str:
    """``representation`` if it is one of :data:`REPRESENTATIONS`, else an rbcad error naming them."""
    if representation not in REPRESENTATIONS:
        raise ParameterRangeError(f"representation must be one of {', '.join(map(repr, REPRESENTATIONS))}, got {shown(representation)}")
    return representation


def one_edge(representation: str) -> str:
    """``representation`` if it gives one edge (``"measurable"`` or ``"as-built"``), else an rbcad error."""
    if check_representation(representation) == "per-span":
        raise ParameterRangeError("representation='per-span' makes one edge per Bézier span; one edge takes 'measurable' or 'as-built'")
    return representation


def gauss_points(degree: int, spans: int) -> int:
    """The Gauss points ``BRepGProp`` uses on a boundary edge of ``degree`` with ``spans`` knot spans."""
    return min(max(4, 2 * (degree + 1) * spans), 61)


def measurable(curve: RationalCurve) -> RationalBSpline:
    """``curve`` with its spans subdivided until ``BRepGProp`` uses :data:`TARGET_GAUSS_POINTS` points on it
    (remembered for each float curve's kind, knots and rows: a sketch makes the same circle again and again)."""
    key = _float_key(curve)
    found = _MEASURABLE.get(key) if key is not None else None
    if found is None:
        spline = curve.to_bspline()
        spans = len(spline.bezier_intervals())
        wanted = math.ceil(TARGET_GAUSS_POINTS / (2 * (spline.degree + 1)))
        found = subdivided(spline, max(1, math.ceil(wanted / spans)))
        if key is not None:
            if len(_MEASURABLE) >= 1024:
                _MEASURABLE.clear()
            _MEASURABLE[key] = found
    return found


_MEASURABLE: dict[tuple[Any, ...], RationalBSpline] = {}


def _float_key(curve: RationalCurve) -> tuple[Any, ...] | None:
    """What a float curve is: its kind, its rows and (a B-spline's) knots and periodicity; None for an exact curve."""
    if curve.is_exact:
        return None
    if isinstance(curve, RationalBSpline):
        knots = np.asarray(curve.knots)
        if knots.dtype == object:
            return None
        return ("bspline", curve.is_periodic, knots.tobytes(), curve.homogeneous.tobytes(), curve.homogeneous.shape)
    return (type(curve).__name__, curve.homogeneous.tobytes(), curve.homogeneous.shape)


def edge_curves(curve: RationalCurve, representation: str = DEFAULT_REPRESENTATION) -> list[RationalBSpline]:
    """The curves of the edges that represent ``curve`` (one, or one per Bézier span)."""
    check_representation(representation)
    if representation == "as-built":
        return [curve.to_bspline()]
    if representation == "measurable":
        return [measurable(curve)]
    pieces = curve.beziers()
    if len(pieces) == 1 and curve.is_closed():  # a whole circle of one span (degree >= 4): three spans at least
        pieces = subdivided(curve, max(3, len(measurable(curve).beziers()))).beziers()
    return [measurable(piece) for piece in pieces]
