"""rbcad curves <-> OpenCascade ``Geom_BSplineCurve`` and edges (OCP 7.9 and 8.0).

OpenCascade stores a rational B-spline as Euclidean poles, positive weights,
distinct knots and multiplicities, and refuses weights <= 0
(``Standard_ConstructionError: Weights values too small``).  A curve whose
Bézier rows have zero or negative weights while its denominator stays
positive on the domain (the quartic circles) is first refined by knot
insertion, which leaves the curve unchanged and drives the B-spline weights
towards the values of ``W`` (positive).  A denominator that vanishes on the
domain cannot be represented: that is an rbcad error.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from rbcad._hazmat.bspline import distinct
from rbcad._hazmat.exact import to_float_array
from rbcad.kernel.bezier import RationalBezier
from rbcad.kernel.bspline import RationalBSpline
from rbcad.errors import OpenCascadeError, ShapeError, ZeroDenominatorError
from rbcad.occ._compat import Array1OfInteger, Array1OfPnt, Array1OfReal, topods_edge

__all__ = ["as_spline", "positive_weights", "to_geom", "from_geom", "to_topods_edge", "curve_of_edge"]

#: Refinement levels (each halves every span) tried before giving up on positive weights.
MAX_REFINEMENTS = 10


def as_spline(curve: RationalBezier | RationalBSpline) -> RationalBSpline:
    """A :class:`RationalBSpline` of ``curve`` (a Bézier curve becomes one clamped span on [0, 1])."""
    if isinstance(curve, RationalBSpline):
        return curve
    if isinstance(curve, RationalBezier):
        n = curve.degree
        if n == 0:
            raise ShapeError("a degree-0 curve is a single point, not an edge")
        return RationalBSpline(n, curve.homogeneous, [0] * (n + 1) + [1] * (n + 1))
    raise ShapeError(f"curve must be a RationalBezier or RationalBSpline, got {type(curve).__name__}")


def _denominator_minimum(spline: RationalBSpline) -> tuple[float, float]:
    """(min W, where) over the domain, from 64 samples per span refined around the minimum."""
    lo, hi = (float(v) for v in spline.domain)
    pieces = max(1, len(spline.bezier_intervals()))
    u = np.linspace(lo, hi, 64 * pieces + 1)
    w = spline.homogeneous_at(u)[:, -1]
    i = int(np.argmin(w))
    local = np.linspace(u[max(i - 1, 0)], u[min(i + 1, u.shape[0] - 1)], 2001)
    wl = spline.homogeneous_at(local)[:, -1]
    j = int(np.argmin(wl))
    return float(min(w.min(), wl.min())), float(local[j] if wl[j] <= w[i] else u[i])


def positive_weights(curve: RationalBezier | RationalBSpline) -> RationalBSpline:
    """The same curve as a spline whose weights are all > 0 (knot insertion at span midpoints).

    Raises
    ------
    ZeroDenominatorError
        The denominator ``W`` vanishes (or changes sign) on the domain: no
        representation with positive weights exists.
    """
    spline = as_spline(curve).to_float()
    w = spline.weights
    if np.all(w > 0):
        return spline
    if np.all(w <= 0):  # the same curve with every row negated
        spline = _negated(spline)
        if np.all(spline.weights > 0):
            return spline
    low, where = _denominator_minimum(spline)
    if low <= 0:
        high = float(np.max(np.abs(spline.homogeneous_at(np.linspace(*(float(v) for v in spline.domain), 257))[:, -1])))
        if low < 0 and -low >= high:
            spline = _negated(spline)
        else:
            raise ZeroDenominatorError(
                f"the denominator W(u) reaches {low:.3g} <= 0 at u = {where:.6g}: the curve runs through a point at "
                "infinity there, which no B-spline with positive weights (and so no OpenCascade curve) can represent"
            )
    for _ in range(MAX_REFINEMENTS):
        if np.all(spline.weights > 0):
            return spline
        for a, b in spline.bezier_intervals():
            spline = spline.insert_knot((float(a) + float(b)) / 2)
    if np.all(spline.weights > 0):
        return spline
    raise ZeroDenominatorError(
        f"after {MAX_REFINEMENTS} halvings of every span some weight is still <= 0 (min W = {low:.3g}): "
        "the denominator is too close to zero for OpenCascade"
    )


def _negated(spline: RationalBSpline) -> RationalBSpline:
    """The same curve with every homogeneous row negated (W -> -W)."""
    matrix = -np.eye(spline.dim + 1)
    return spline.transform(matrix)


def _canonical_periodic(spline: RationalBSpline) -> tuple[np.ndarray, np.ndarray]:
    """Rows and flat knots of one period, windowed so that the first flat knot is not repeated."""
    rows, flat = spline.periodic_data()
    rows = to_float_array(rows)
    flat = to_float_array(flat)
    n = rows.shape[0]
    period = flat[-1] - flat[0]
    s = 1
    while s < n and flat[s] == flat[0]:
        s += 1
    if s > 1:
        shift = s - 1
        rows = np.roll(rows, -shift, axis=0)
        flat = np.array([flat[(i + shift) % n] + period * ((i + shift) // n) for i in range(n + 1)])
    return rows, flat


def _arrays(rows: np.ndarray, knots: list[float], mults: list[int]) -> tuple[Any, Any, Any, Any]:
    from OCP.gp import gp_Pnt

    poles = Array1OfPnt(1, rows.shape[0])
    weights = Array1OfReal(1, rows.shape[0])
    for i, row in enumerate(rows):
        w = float(row[-1])
        poles.SetValue(i + 1, gp_Pnt(*(float(v) / w for v in row[:3])))
        weights.SetValue(i + 1, w)
    knot_array = Array1OfReal(1, len(knots))
    mult_array = Array1OfInteger(1, len(knots))
    for i, (k, m) in enumerate(zip(knots, mults)):
        knot_array.SetValue(i + 1, k)
        mult_array.SetValue(i + 1, m)
    return poles, weights, knot_array, mult_array


def _rows_3d(rows: np.ndarray) -> np.ndarray:
    d = rows.shape[1] - 1
    if d == 3:
        return rows
    if d == 2:
        return np.c_[rows[:, :2], np.zeros(rows.shape[0]), rows[:, 2]]
    raise ShapeError(f"OpenCascade curves are 2-D (placed at z = 0) or 3-D; this curve has d = {d}")


def to_geom(curve: RationalBezier | RationalBSpline, *, periodic: bool | None = None) -> Any:
    """An OpenCascade ``Geom_BSplineCurve`` equal to ``curve`` (a 2-D curve lies in z = 0).

    Parameters
    ----------
    curve : RationalBezier or RationalBSpline
    periodic : bool, optional
        ``True``: a periodic OpenCascade curve (the curve must be closed);
        ``False``: clamped; default: periodic exactly when ``curve`` is.

    Notes
    -----
    Weights <= 0 are removed by knot insertion when the denominator is
    positive (:func:`positive_weights`).  All-equal weights give a curve that
    OpenCascade calls non-rational; it is still the same curve.
    """
    spline = as_spline(curve)
    if periodic is None:
        periodic = spline.is_periodic
    if periodic and not spline.is_periodic:
        if not spline.is_closed():
            raise ShapeError("periodic=True needs a closed curve; this one does not end where it starts")
        values, _ = spline.breakpoints()
        spline = RationalBSpline.from_beziers(spline.to_float().beziers(), to_float_array(values), periodic=True)
    if not periodic and spline.is_periodic:
        spline = spline.clamped()
    spline = positive_weights(spline)
    from OCP.Geom import Geom_BSplineCurve

    if periodic:
        rows, flat = _canonical_periodic(spline)
        knots, mults = distinct([float(v) for v in flat])
        mults[0] = mults[-1]
        if len(knots) < 2:
            raise ShapeError("a periodic curve needs at least two distinct knots")
    else:
        rows = to_float_array(spline.homogeneous)
        knots, mults = distinct([float(v) for v in to_float_array(spline.knots)])
    rows = _rows_3d(rows)
    arrays = _arrays(rows, knots, mults)
    try:
        return Geom_BSplineCurve(*arrays, spline.degree, bool(periodic))
    except Exception as exc:  # OCP raises Standard_Failure subclasses
        raise OpenCascadeError(
            f"Geom_BSplineCurve refused degree {spline.degree}, {rows.shape[0]} poles, knots {knots}, mults {mults}, "
            f"periodic={bool(periodic)}: {type(exc).__name__}: {exc}"
        ) from exc


def from_geom(geom: Any) -> RationalBSpline:
    """The :class:`RationalBSpline` of an OpenCascade ``Geom_BSplineCurve`` (3-D rows).

    Weights are read one by one with ``Weight(i)`` (``Weights()`` has aborted
    the process in OCP 8.0).
    """
    try:
        degree = geom.Degree()
        count = geom.NbPoles()
        rational = geom.IsRational()
        rows = np.empty((count, 4))
        for i in range(1, count + 1):
            p = geom.Pole(i)
            w = geom.Weight(i) if rational else 1.0
            rows[i - 1] = (p.X() * w, p.Y() * w, p.Z() * w, w)
        knots = [geom.Knot(i) for i in range(1, geom.NbKnots() + 1)]
        mults = [geom.Multiplicity(i) for i in range(1, geom.NbKnots() + 1)]
        periodic = geom.IsPeriodic()
    except AttributeError as exc:
        raise ShapeError(f"geom must be an OpenCascade Geom_BSplineCurve, got {type(geom).__name__}") from exc
    if periodic:
        flat = [knots[0]] + [k for k, m in zip(knots[1:], mults[1:]) for _ in range(m)]
        return RationalBSpline.periodic(degree, rows, flat)
    flat = [k for k, m in zip(knots, mults) for _ in range(m)]
    return RationalBSpline(degree, rows, flat)


def to_topods_edge(curve: RationalBezier | RationalBSpline, *, periodic: bool | None = None) -> Any:
    """A ``TopoDS_Edge`` on :func:`to_geom`'s curve."""
    from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeEdge

    geom = to_geom(curve, periodic=periodic)
    try:
        maker = BRepBuilderAPI_MakeEdge(geom)
        if not maker.IsDone():
            raise OpenCascadeError(f"BRepBuilderAPI_MakeEdge failed with error {maker.Error()}")
        return topods_edge(maker.Edge())
    except OpenCascadeError:
        raise
    except Exception as exc:
        raise OpenCascadeError(f"BRepBuilderAPI_MakeEdge failed: {type(exc).__name__}: {exc}") from exc


def curve_of_edge(edge: Any) -> tuple[Any, float, float]:
    """``(Geom_Curve, first, last)`` of a ``TopoDS_Edge``'s 3-D curve (OCP returns the most derived class)."""
    from OCP.BRep import BRep_Tool

    shape = topods_edge(edge)
    curve_at = getattr(BRep_Tool, "Curve_s", None) or BRep_Tool.Curve
    range_of = getattr(BRep_Tool, "Range_s", None) or BRep_Tool.Range
    curve = curve_at(shape, 0.0, 0.0)
    if curve is None:
        raise OpenCascadeError("the edge has no 3-D curve")
    first, last = range_of(shape)
    return curve, float(first), float(last)
