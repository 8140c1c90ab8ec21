"""Curves to exact B-splines of one degree: lines and conics as arcs, B-splines and Béziers elevated."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from OCP.Geom import (
    Geom_BezierCurve,
    Geom_BSplineCurve,
    Geom_BSplineSurface,
    Geom_Circle,
    Geom_Ellipse,
    Geom_Hyperbola,
    Geom_Line,
    Geom_Parabola,
    Geom_TrimmedCurve,
)
from OCP.GeomConvert import GeomConvert

from rbcad.kernel.bspline import RationalBSpline
from rbcad.occ.convert.arcs import arc_over
from rbcad.occ.curves import bspline_rows, from_geom
from rbcad.occ.geom import curve_geom
from rbcad.occ.periodic import clamped_copy
from rbcad.occ.representation import TARGET_GAUSS_POINTS

__all__ = ["curve_rows", "clamped_line", "elevated", "ConvertedCurve", "subdivide_spans", "convert_curve", "profile_rows"]


def curve_rows(geom: Any) -> tuple[np.ndarray, np.ndarray, int]:
    """``(homogeneous rows, flat knots, degree)`` of a clamped ``Geom_BSplineCurve`` (read straight from OpenCascade:
    no kernel curve is built; a periodic one is unclamped by :func:`rbcad.occ.curves.from_geom`)."""

    degree, rows, flat, periodic = bspline_rows(geom)
    if periodic:
        spline = from_geom(geom)
        return np.asarray(spline.float_homogeneous, dtype=float), np.asarray(spline.knots, dtype=float), spline.degree
    return rows, flat, degree


def clamped_line(first: float, last: float, degree: int) -> tuple[np.ndarray, np.ndarray]:
    """``(t_i, flat knots)``: the parameters of the equally spaced poles of a line elevated to ``degree`` on [first, last]."""
    return np.linspace(first, last, degree + 1), np.repeat(np.array([first, last], dtype=float), degree + 1)


@dataclass
class ConvertedCurve:
    geom: Any  # Geom_BSplineCurve in the frame the old curve was stored in
    same_parameter: bool  # the new curve is the old one at the same parameter
    status: str  # "exact", "kept" (higher degree), "approximated"
    arc: RationalBSpline | None = None  # the angle_arc behind a circle or ellipse (its parameter map)
    rows: tuple[np.ndarray, np.ndarray] | None = None  # (homogeneous rows, flat knots) of geom, when built from them


def _unwrapped_curve(curve: Any) -> Any:

    while isinstance(curve, Geom_TrimmedCurve):
        curve = curve.BasisCurve()
    return curve


def _conic_rows(position: Any, a: float, b: float, arc: RationalBSpline) -> tuple[np.ndarray, np.ndarray]:
    """Rows of :math:`C + a x(t) X + b y(t) Y` over the unit ``arc`` (a circle: ``a = b``)."""
    h = np.asarray(arc.float_homogeneous, dtype=float)
    c = np.array(position.Location().Coord())
    x, y = np.array(position.XDirection().Coord()), np.array(position.YDirection().Coord())
    rows = np.empty((len(h), 4))
    rows[:, :3] = np.outer(h[:, 2], c) + a * np.outer(h[:, 0], x) + b * np.outer(h[:, 1], y)
    rows[:, 3] = h[:, 2]
    return rows, np.asarray(arc.knots, dtype=float)


def _spans_for_gauss(degree: int, spans: int) -> int:
    """How many parts to cut each span in, so that ``BRepGProp`` puts :data:`TARGET_GAUSS_POINTS` on the curve or direction."""
    return max(1, math.ceil(TARGET_GAUSS_POINTS / (2 * (degree + 1) * spans)))


def subdivide_spans(knots: list[float], parts: int, insert: Callable[[float], None]) -> None:
    for a, b in zip(knots[:-1], knots[1:]):
        for k in range(1, parts):
            insert(a + (b - a) * k / parts)


def elevated(geom: Any, degree: int, window: tuple[float, ...] | None = None) -> tuple[Any, str]:
    """A copy of a B-spline curve or surface raised to ``degree`` (each direction), or the copy and ``"kept"``.

    A rational one also gets the ``"measurable"`` knots (single knots inserted, exact) of
    :mod:`rbcad.occ.representation`.  ``window``: the parameters the edge or face uses (``(first, last)``, ``(u0, u1,
    v0, v1)``), which a periodic one's clamped copy must cover (see :func:`rbcad.occ.periodic.clamped_copy`).
    """
    copy = geom.Copy()

    if isinstance(copy, Geom_BSplineSurface):
        if copy.UDegree() > degree or copy.VDegree() > degree:
            return copy, "kept"
        if copy.IsUPeriodic() or copy.IsVPeriodic():
            copy = clamped_copy(copy, window)
        copy.IncreaseDegree(degree, degree)
        if copy.IsURational():
            knots = [copy.UKnot(i) for i in range(1, copy.NbUKnots() + 1)]
            subdivide_spans(knots, _spans_for_gauss(degree, len(knots) - 1), lambda u: copy.InsertUKnot(u, 1, 0.0, True))
        if copy.IsVRational():
            knots = [copy.VKnot(i) for i in range(1, copy.NbVKnots() + 1)]
            subdivide_spans(knots, _spans_for_gauss(degree, len(knots) - 1), lambda v: copy.InsertVKnot(v, 1, 0.0, True))
        return copy, "exact"
    if copy.Degree() > degree:
        return copy, "kept"
    if copy.IsPeriodic():
        copy = clamped_copy(copy, window)
    copy.IncreaseDegree(degree)
    if copy.IsRational():
        knots = [copy.Knot(i) for i in range(1, copy.NbKnots() + 1)]
        subdivide_spans(knots, _spans_for_gauss(degree, len(knots) - 1), lambda t: copy.InsertKnot(t, 1, 0.0, True))
    return copy, "exact"


def convert_curve(curve: Any, first: float, last: float, degree: int) -> ConvertedCurve:
    """The B-spline of ``degree`` that replaces the 3-D ``curve`` on [first, last] (same frame)."""

    basis = _unwrapped_curve(curve)
    if isinstance(basis, Geom_Line):
        ts, flat = clamped_line(first, last, degree)
        points = np.array([basis.Value(float(t)).Coord() for t in ts])
        rows = np.c_[points, np.ones(len(ts))]
        return ConvertedCurve(curve_geom(rows, flat, degree), True, "exact", rows=(rows, flat))
    if isinstance(basis, (Geom_Circle, Geom_Ellipse)):
        arc = arc_over(first, last, degree)
        a, b = (basis.Radius(), basis.Radius()) if isinstance(basis, Geom_Circle) else (basis.MajorRadius(), basis.MinorRadius())
        rows, flat = _conic_rows(basis.Position(), a, b, arc)
        return ConvertedCurve(curve_geom(rows, flat, degree), False, "exact", arc, (rows, flat))
    if isinstance(basis, Geom_BSplineCurve):
        geom, status = elevated(basis, degree, (first, last))
        return ConvertedCurve(geom, True, status)
    if isinstance(basis, Geom_BezierCurve):
        geom, status = elevated(GeomConvert.CurveToBSplineCurve_s(basis), degree)
        return ConvertedCurve(geom, True, status)
    # parabolas and hyperbolas (exact, another parameter), offset and other curves (approximated)

    converted = GeomConvert.CurveToBSplineCurve_s(Geom_TrimmedCurve(basis, first, last))
    geom, status = elevated(converted, degree)
    if status == "exact" and not isinstance(basis, (Geom_Hyperbola, Geom_Parabola)):
        status = "approximated"
    return ConvertedCurve(geom, isinstance(basis, Geom_Parabola), status)


def profile_rows(curve: Any, first: float, last: float, degree: int) -> tuple[np.ndarray, np.ndarray, ConvertedCurve]:
    """``(homogeneous 3-D rows, flat knots, conversion)`` of a converted basis curve."""
    converted = convert_curve(curve, first, last, degree)
    rows, flat, p = curve_rows(converted.geom)
    if p != degree:
        converted.status = "kept"
    return rows, flat, converted
