"""rbcad curves <-> OpenCascade ``Geom_BSplineCurve`` and edges (OCP 7.9 and 8.0).

OpenCascade stores a rational B-spline as Euclidean poles, positive weights,
distinct knots and multiplicities, and refuses weights <= 0
(``Standard_ConstructionError: Weights values too small``).  A curve whose
Bézier rows have zero or negative weights while its denominator stays
positive on the domain (the quartic circles) is first refined by knot
insertion (:func:`rbcad.kernel.refine.positive_weights`), which leaves the
curve unchanged.  A denominator that vanishes on the domain cannot be
represented: that is an rbcad error.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from OCP.BRep import BRep_Tool
from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeEdge
from OCP.Geom import Geom_BSplineCurve, Geom_Circle

from rbcad._hazmat.bspline import distinct
from rbcad._hazmat.exact import to_float_array
from rbcad.analysis.recognize import classify_circle
from rbcad.constants import CHECK_TOLERANCE
from rbcad.errors import OpenCascadeError, ShapeError
from rbcad.kernel.bspline import RationalBSpline
from rbcad.kernel.curve import RationalCurve, float_domain
from rbcad.kernel.refine import positive_weights, trimmed
from rbcad.occ._compat import topods_edge
from rbcad.occ.geom import bspline_curve
from rbcad.occ.representation import DEFAULT_REPRESENTATION, measurable, one_edge

__all__ = ["to_geom", "from_geom", "bspline_rows", "to_topods_edge", "curve_of_edge", "spline_of_edge", "circle_radius"]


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


def _rows_3d(rows: np.ndarray) -> np.ndarray:
    d = rows.shape[1] - 1
    if d == 3:
        return rows
    if d == 2:
        return np.c_[rows[:, :2], np.zeros(rows.shape[0]), rows[:, 2]]
    raise ShapeError(f"OpenCascade curves are 2-D (placed at z = 0) or 3-D; this curve has d = {d}")


def to_geom(curve: RationalCurve, *, periodic: bool | None = None, representation: str = DEFAULT_REPRESENTATION) -> Any:
    """An OpenCascade ``Geom_BSplineCurve`` equal to ``curve`` (a 2-D curve lies in z = 0).

    Parameters
    ----------
    curve : RationalCurve
    periodic : bool, optional
        ``True``: a periodic OpenCascade curve (the curve must be closed);
        ``False``: clamped; default: periodic exactly when ``curve`` is.
    representation : {"measurable", "as-built"}
        ``"measurable"`` (default): knots added so that OpenCascade's own
        integrators are right (:mod:`rbcad.occ.representation`);
        ``"as-built"``: the construction's own knots.

    Notes
    -----
    Weights <= 0 are removed by knot insertion when the denominator is
    positive (:func:`rbcad.kernel.refine.positive_weights`).  All-equal weights give a curve that
    OpenCascade calls non-rational; it is still the same curve.
    """
    float_domain(curve)  # an rbcad curve, or a ShapeError
    spline = curve.to_bspline()
    if periodic is None:
        periodic = spline.is_periodic
    if periodic and not spline.is_periodic:
        if not spline.is_closed():
            raise ShapeError("periodic=True needs a closed curve; this one does not end where it starts")
        values, _ = spline.breakpoints()
        spline = RationalBSpline.from_beziers(spline.to_float().beziers(), to_float_array(values), periodic=True)
    if not periodic and spline.is_periodic:
        spline = spline.clamped()
    if one_edge(representation) == "measurable":
        spline = measurable(spline)
    spline = positive_weights(spline)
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
    try:
        return bspline_curve(rows, knots, mults, spline.degree, bool(periodic))
    except Exception as exc:  # OCP raises Standard_Failure subclasses
        raise OpenCascadeError(
            f"Geom_BSplineCurve refused degree {spline.degree}, {rows.shape[0]} poles, knots {knots}, mults {mults}, "
            f"periodic={bool(periodic)}: {type(exc).__name__}: {exc}"
        ) from exc


def bspline_rows(geom: Any) -> tuple[int, np.ndarray, np.ndarray, bool]:
    """``(degree, homogeneous rows (w x, w y, w z, w), flat knots, periodic)`` of an OpenCascade ``Geom_BSplineCurve``
    (of a ``Geom2d_BSplineCurve``, a pcurve: rows ``(w u, w v, w)``).

    The flat knots of a clamped curve repeat each knot by its multiplicity; of a periodic one, they are the first
    knot then every later one by its multiplicity (:meth:`RationalBSpline.periodic`'s convention).  Weights are read
    one by one with ``Weight(i)`` (``Weights()`` has aborted the process in OCP 8.0).
    """
    try:
        degree = geom.Degree()
        count = geom.NbPoles()
        rational = geom.IsRational()
        dimension = len(geom.Pole(1).Coord())
        rows = np.empty((count, dimension + 1))
        for i in range(1, count + 1):
            w = geom.Weight(i) if rational else 1.0
            rows[i - 1, :dimension] = geom.Pole(i).Coord()
            rows[i - 1, dimension] = w
        if rational:
            rows[:, :dimension] *= rows[:, dimension : dimension + 1]
        knots = [geom.Knot(i) for i in range(1, geom.NbKnots() + 1)]
        mults = [geom.Multiplicity(i) for i in range(1, geom.NbKnots() + 1)]
        periodic = bool(geom.IsPeriodic())
    except AttributeError as exc:
        raise ShapeError(f"geom must be an OpenCascade Geom_BSplineCurve or Geom2d_BSplineCurve, got {type(geom).__name__}") from exc
    if periodic:
        return degree, rows, np.array([knots[0]] + [k for k, m in zip(knots[1:], mults[1:]) for _ in range(m)]), True
    return degree, rows, np.repeat(np.array(knots, dtype=float), mults), False


def from_geom(geom: Any) -> RationalBSpline:
    """The :class:`RationalBSpline` of an OpenCascade ``Geom_BSplineCurve`` (3-D rows, :func:`bspline_rows`)."""
    degree, rows, flat, periodic = bspline_rows(geom)
    if periodic:
        return RationalBSpline.periodic(degree, rows, list(flat))
    return RationalBSpline(degree, rows, list(flat))


def to_topods_edge(curve: RationalCurve, *, periodic: bool | None = None, representation: str = DEFAULT_REPRESENTATION) -> Any:
    """A ``TopoDS_Edge`` on :func:`to_geom`'s curve."""

    geom = to_geom(curve, periodic=periodic, representation=representation)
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

    shape = topods_edge(edge)
    curve_at = BRep_Tool.Curve_s
    range_of = BRep_Tool.Range_s
    curve = curve_at(shape, 0.0, 0.0)
    if curve is None:
        raise OpenCascadeError("the edge has no 3-D curve")
    first, last = range_of(shape)
    return curve, float(first), float(last)


def spline_of_edge(edge: Any) -> RationalBSpline | None:
    """The part of a B-spline edge's 3-D curve that the edge uses, as a :class:`RationalBSpline` (else ``None``).

    An edge's range that reaches past its curve's domain (files round it: 3.55e-15 .. 6.283185307179586 on a domain
    ending at 6.28318530717959; OpenCascade's own test data has (0.975, 1.105) on [0, 1], where OpenCascade extends
    the end span) is clamped to the domain, as ``Geom_BSplineCurve`` bounds its own parameters; None when nothing of
    the domain is left."""

    geom, first, last = curve_of_edge(edge)
    if not isinstance(geom, Geom_BSplineCurve):
        return None
    spline = from_geom(geom)
    lo, hi = (float(v) for v in spline.domain)
    if spline.is_periodic:
        period = hi - lo
        shift = math.floor((first - lo) / period) * period  # the range's first turn: lo <= first < hi
        first, last = first - shift, min(last - shift, first - shift + period)
        if last > hi:  # across the seam (trj4_k1_top-md-203.stp: (0.975, 1.105) on [0, 1])
            return trimmed(_two_turns(spline), first, last)
        return trimmed(spline, first, last) if first > lo or last < hi else spline
    first, last = max(first, lo), min(last, hi)
    if not first < last:
        return None
    return trimmed(spline, first, last) if first > lo or last < hi else spline


def _two_turns(spline: RationalBSpline) -> RationalBSpline:
    """A periodic ``spline`` on ``[lo, hi]`` as a clamped spline on ``[lo, 2 hi - lo]``: two turns, its Bézier pieces
    twice (the range of an edge that crosses the seam lies in it)."""
    pieces, intervals = spline.beziers(), spline.bezier_intervals()
    lo, hi = (float(v) for v in spline.domain)
    stops = [float(stop) for _, stop in intervals]
    return RationalBSpline.from_beziers(pieces + pieces, [lo, *stops, *(stop + hi - lo for stop in stops)])


def circle_radius(edge: Any, default: Any = None, tol: float = CHECK_TOLERANCE) -> Any:
    """The radius of an edge that is a circle or an arc — native (``Geom_Circle``) or an exact rational B-spline.

    build123d's ``Edge.radius`` / ``SortBy.RADIUS`` and CadQuery's ``RadiusNthSelector`` know native
    circles only (a B-spline edge raises there); this works for both, e.g.
    ``edges.sort_by(lambda e: circle_radius(e, 0.0))``.  Edges that are no circle (within the relative
    ``tol``, :mod:`rbcad.analysis.recognize`) give ``default``.
    """

    shape = getattr(edge, "wrapped", edge)
    geom, first, last = curve_of_edge(shape)
    if isinstance(geom, Geom_Circle):
        return float(geom.Radius())
    if not isinstance(geom, Geom_BSplineCurve):
        return default
    key = (*_congruence_key(geom, first, last), tol)
    if key not in _RADII:
        if len(_RADII) >= _RADII_SIZE:
            _RADII.clear()
        spline = spline_of_edge(shape)
        fit = classify_circle(spline, tol) if spline is not None else None
        _RADII[key] = fit.radius if fit is not None and fit.status == "exact" else None
    radius = _RADII[key]
    return default if radius is None else radius


#: :func:`circle_radius`'s memo: a B-spline edge's :func:`_congruence_key` and ``tol`` -> its radius, or None for no
#: circle.  A part's edges are mostly moved copies of a few curves (a prism's top and bottom edges, a pattern of
#: holes), and a selection reads each edge again: the certificate (about 10 ms) is paid once per curve.
_RADII: dict[tuple[Any, ...], float | None] = {}
_RADII_SIZE = 4096


def _congruence_key(geom: Any, first: float, last: float) -> tuple[Any, ...]:
    """What decides whether a B-spline edge is a circle and of which radius, the same for its moved (and mirrored)
    copies: degree, flat knots, the edge's range, the weights and the Gram matrix of the poles relative to the first
    (distances and angles), rounded to 12 significant digits — copies equal to ~1e-12 of their size, far inside the
    recognition's tolerance."""
    degree, rows, flat, periodic = bspline_rows(geom)
    weights = rows[:, 3]
    points = rows[:, :3] / weights[:, None]
    relative = points - points[0]
    gram = relative @ relative.T
    scale = float(np.max(np.abs(gram))) or 1.0
    rounded = np.round(gram / scale, 12)
    return (degree, periodic, first, last, f"{scale:.12g}", weights.tobytes(), flat.tobytes(), rounded.tobytes())
