r"""Whole shapes to exact NURBS of one degree: every edge a ``Geom_BSplineCurve``, every face a ``Geom_BSplineSurface``.

:func:`to_nurbs` takes any shape (solid, shell, compound, an assembly read from STEP) and returns a copy whose
every 3-D curve and every surface is a B-spline of degree ``p`` in every direction, all weights positive:

* **lines and planes** are elevated exactly (equally spaced poles: the parameter stays the old one);
* **circles and ellipses** become the arc of :func:`rbcad.circles.angular.angle_arc` on the *same* parameter range
  (:math:`C(\theta_0)` and :math:`C(\theta_1)` exactly where the old curve had them), mapped affinely:
  :math:`C + a\,x(t)\,X + b\,y(t)\,Y`;
* **cylinders, cones, spheres, tori and surfaces of revolution** are the homogeneous tensor product of that arc
  (in :math:`u`, over the face's own angular range) with their profile (a line, an arc, or the converted basis
  curve), :math:`H_{kj} = w_j\,[W_k\,c_j + X_k\,e_{1j} + Y_k\,e_{2j}]` for the circle's homogeneous poles
  :math:`(X_k, Y_k, W_k)` and a profile pole of weight :math:`w_j` at axial point :math:`c_j` with radial vectors
  :math:`e_{1j}, e_{2j}` (the NURBS Book §8.5, any degree); **surfaces of linear extrusion** are the basis curve
  times an elevated line;
* **B-spline and Bézier curves and surfaces** of degree :math:`\le p` are elevated exactly
  (``IncreaseDegree``: the same parameters).

Every rational direction is then given the knots of the ``"measurable"`` representation
(:mod:`rbcad.occ.representation`: single knots until :math:`2(p+1)k \ge 30`) so that OpenCascade's own
``BRepGProp`` integrates the result right.

**Parameters and pcurves.**  Each face keeps its parameter rectangle (``BRepTools.UVBounds``), so a pcurve
that is an isoline of an angular direction is the *same* ``Geom2d_Line`` on the new surface, and the edge on it
is given the new surface's isocurve as its 3-D curve (``UIso``/``VIso``, reparametrised by the old line): the
pcurve is then exact by construction.  On a plane every pcurve is the affine projection of the new 3-D curve's
poles (exact).  Every other pcurve is kept when it still fits the new curve on the new surface (sampled,
within :data:`EXACT_TOLERANCE` of the model's size) and otherwise projected as OpenCascade's shape healing does
(``ShapeFix_Edge.FixAddPCurve``), measured and reported per face: its edge's tolerance grows to cover it.

Topology is kept: the geometry of a copy (``ShapeCustom.ScaleShape(shape, 1)``, which keeps instanced parts
shared, docs/opencascade.md §17) is replaced in place with ``BRep_Builder``; solids, shells, faces, wires, edges
and vertices, their orientations and locations, stay as they were.  Nothing is approximated silently:
curves and surfaces that cannot be brought to degree ``p`` exactly (a B-spline of higher degree, an offset
surface) are kept or approximated and counted in the report.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from functools import cached_property, lru_cache
from typing import Any

import numpy as np
from OCP.BRep import BRep_Builder, BRep_Tool
from OCP.BRepTools import BRepTools
from OCP.Geom import (
    Geom_BezierCurve,
    Geom_BezierSurface,
    Geom_BSplineCurve,
    Geom_BSplineSurface,
    Geom_Circle,
    Geom_ConicalSurface,
    Geom_CylindricalSurface,
    Geom_Ellipse,
    Geom_Hyperbola,
    Geom_Line,
    Geom_OffsetSurface,
    Geom_Parabola,
    Geom_Plane,
    Geom_RectangularTrimmedSurface,
    Geom_SphericalSurface,
    Geom_SurfaceOfLinearExtrusion,
    Geom_SurfaceOfRevolution,
    Geom_ToroidalSurface,
    Geom_TrimmedCurve,
)
from OCP.Geom2d import Geom2d_BSplineCurve, Geom2d_Line, Geom2d_TrimmedCurve
from OCP.GeomAPI import GeomAPI_ProjectPointOnCurve
from OCP.GeomConvert import GeomConvert
from OCP.gp import gp_Pnt, gp_Pnt2d, gp_Vec2d
from OCP.ShapeAnalysis import ShapeAnalysis_Surface
from OCP.ShapeBuild import ShapeBuild_Edge
from OCP.ShapeCustom import ShapeCustom
from OCP.ShapeFix import ShapeFix_Edge
from OCP.TopAbs import TopAbs_EDGE, TopAbs_FACE, TopAbs_FORWARD
from OCP.TopExp import TopExp_Explorer
from OCP.TopLoc import TopLoc_Location

from rbcad._threads import one_blas_thread
from rbcad._validate import degree as valid_degree
from rbcad.circles.angular import angle_arc
from rbcad.constants import DEFAULT_DEGREE, MAX_DEGREE
from rbcad.constants import MIN_DEGREE as MIN_DEGREE
from rbcad.errors import ConversionError, OpenCascadeError, ShapeError
from rbcad.kernel.bspline import RationalBSpline
from rbcad.kernel.surface import RationalBSplineSurface
from rbcad.occ._compat import (
    Array1OfInteger,
    Array1OfPnt2d,
    Array1OfReal,
    Array2OfPnt,
    Array2OfReal,
    IndexedMapOfShape,
    topods_edge,
    topods_face,
)
from rbcad.occ.integrals import face_list
from rbcad.occ.native import gap_slacks, kind_counts, pcurve_deviation, pcurve_gap_lengths, surface_kind
from rbcad.occ.periodic import clamped_copy
from rbcad.occ.representation import TARGET_GAUSS_POINTS, measurable
from rbcad.occ.shapes import distinct, face_bounds, raise_tolerance, stored_pcurves, unwrap
from rbcad.occ.verify import Measures, measures_with
from rbcad.occ.verify import verify as verify_result

__all__ = ["to_nurbs", "face_bounds", "NurbsResult", "NurbsReport", "FacePcurves", "MIN_DEGREE", "MAX_NURBS_DEGREE", "EXACT_TOLERANCE"]

#: the highest degree :func:`to_nurbs` makes (that of the stored optimal circles, :data:`rbcad.constants.MAX_DEGREE`).
MAX_NURBS_DEGREE = MAX_DEGREE
#: a pcurve or a surface within this of the model's size (relative) is exact: a few ulps of float64 coordinates.
EXACT_TOLERANCE = 1e-12
_PCURVE_SAMPLES = 23  # as BRepCheck samples
_GRID = 7  # per direction, for the distance between each face and its conversion


# ---------------------------------------------------------------- report


@dataclass(frozen=True)
class FacePcurves:
    """A face whose pcurves could not all be kept exact: which face (index among the distinct faces), its kind, how many
    pcurves were fitted, the fit's error (distance between the fitted and the mapped boundary, on the new surface) and
    the largest distance between those pcurves and their 3-D curves (which includes the file's own gap)."""

    face: int
    kind: str
    fitted: int
    fit_error: float
    deviation: float


@dataclass(frozen=True)
class NurbsReport:
    """What :func:`to_nurbs` did (lengths in model units, mm for shapes read from STEP).

    Attributes
    ----------
    degree : int
        The degree asked for.
    before, after : dict
        Count of each kind of curve and surface (:data:`rbcad.occ.native.CURVE_KINDS`, ``SURFACE_KINDS``) over the
        distinct edges (degenerate ones left out) and faces.
    edges, faces : int
        Distinct edges (not degenerate) and faces.
    exact_edges, exact_faces : int
        Those now exact B-splines of degree ``degree``.
    kept : dict
        ``{"edges": n, "faces": n}`` left as they were: B-splines of a higher degree (no exact lowering exists).
    approximated : dict
        ``{"edges": n, "faces": n}`` converted by OpenCascade's ``GeomConvert`` without exactness (offset curves and
        surfaces, and whatever else is not a conic, an elementary surface, a revolution, an extrusion or a B-spline).
    max_distance, relative_distance : float
        The largest sampled distance from a converted curve or surface to the original (and back, for an
        approximated one), and that over ``size``.  One way is enough for an exact conversion: each point of the new
        surface lies on the old one, and the verification keeps each face's area span by span, so the new face
        covers the old one.
    pcurves, exact_pcurves : int
        Pcurves (a seam's two counted twice) and those as exact as before: within :data:`EXACT_TOLERANCE` of the size,
        or of the gap the input had there (a file's edges can lie off their faces by its tolerance).
    pcurve_deviation, pcurve_deviation_before : float
        The largest sampled distance between a pcurve (on its surface) and its edge's 3-D curve, after and before.
    fitted_faces : list of FacePcurves
        Every face with a fitted (approximated) pcurve.
    size : float
        The largest side of the bounding box.
    valid_before, valid_after : bool
        ``BRepCheck_Analyzer(shape).IsValid()``.
    volume_before, volume_after, area_before, area_after : float
        Volume and area integrated span by span (:mod:`rbcad.occ.integrals`: the reference, ~1e-15).
    occ_volume_before, occ_volume_after : float
        OpenCascade's own volume (``BRepGProp`` without eps: build123d's ``.volume``, CadQuery's ``.Volume()``).
    seconds : float
        Time of the conversion: the copy, the new curves, surfaces and pcurves, the tolerances (not the measurements
        of this report).
    kept_degree : int
        The highest degree of the curves and surfaces kept (0 if none): ``degree`` at least that converts them too.
    """

    degree: int
    before: dict[str, int]
    after: dict[str, int]
    edges: int
    faces: int
    exact_edges: int
    exact_faces: int
    kept: dict[str, int]
    approximated: dict[str, int]
    max_distance: float
    relative_distance: float
    pcurves: int
    exact_pcurves: int
    pcurve_deviation: float
    pcurve_deviation_before: float
    fitted_faces: list[FacePcurves]
    size: float
    valid_before: bool
    valid_after: bool
    occ_volume_before: float
    occ_volume_after: float
    volume_before: float
    volume_after: float
    area_before: float
    area_after: float
    seconds: float = field(default=0.0)
    kept_degree: int = 0

    def as_dict(self) -> dict[str, Any]:
        """The report as a JSON-ready dict."""
        return asdict(self)


@dataclass(frozen=True)
class NurbsResult:
    """The converted shape (a ``TopoDS_Shape``), its report, and its faces' area and volume span by span (the check's)."""

    shape: Any
    report: NurbsReport
    measures: Measures | None = None


# ---------------------------------------------------------------- numpy <-> OpenCascade


def _distinct_knots(flat: np.ndarray) -> tuple[list[float], list[int]]:
    values: list[float] = []
    mults: list[int] = []
    for k in np.asarray(flat, dtype=float):
        if values and k == values[-1]:
            mults[-1] += 1
        else:
            values.append(float(k))
            mults.append(1)
    return values, mults


def _knot_arrays(flat: np.ndarray) -> tuple[Any, Any]:
    values, mults = _distinct_knots(flat)
    knots, multiplicities = Array1OfReal(1, len(values)), Array1OfInteger(1, len(values))
    for i, (k, m) in enumerate(zip(values, mults), start=1):
        knots.SetValue(i, k)
        multiplicities.SetValue(i, m)
    return knots, multiplicities


def _curve_geom(rows: np.ndarray, flat: np.ndarray, degree: int) -> Any:
    """A clamped ``Geom_BSplineCurve`` (rows ``(w x, w y, w z, w)``) or ``Geom2d_BSplineCurve`` (rows ``(w u, w v, w)``).

    Poles go to OpenCascade as Python floats (2x faster than numpy scalars); equal weights are not passed at all
    (OpenCascade makes a curve with equal weights non-rational either way)."""

    from rbcad.occ._compat import Array1OfPnt

    rows = np.asarray(rows, dtype=float)
    w = rows[:, -1]
    if np.any(w <= 0):
        raise OpenCascadeError(f"a converted curve has a weight <= 0 ({w.min():.3g}); this is a bug")
    points = (rows[:, :-1] / w[:, None]).tolist()
    knots = _knot_arrays(flat)
    weights = None
    if np.any(w != w[0]):
        weights = Array1OfReal(1, len(rows))
        for i, weight in enumerate(w.tolist(), start=1):
            weights.SetValue(i, weight)
    if rows.shape[1] == 4:
        poles = Array1OfPnt(1, len(rows))
        for i, (x, y, z) in enumerate(points, start=1):
            poles.SetValue(i, gp_Pnt(x, y, z))
        return Geom_BSplineCurve(poles, *knots, degree) if weights is None else Geom_BSplineCurve(poles, weights, *knots, degree, False)
    poles2 = Array1OfPnt2d(1, len(rows))
    for i, (u, v) in enumerate(points, start=1):
        poles2.SetValue(i, gp_Pnt2d(u, v))
    return Geom2d_BSplineCurve(poles2, *knots, degree) if weights is None else Geom2d_BSplineCurve(poles2, weights, *knots, degree, False)


def _surface_geom(net: np.ndarray, uflat: np.ndarray, vflat: np.ndarray, pu: int, pv: int) -> Any:
    """A clamped ``Geom_BSplineSurface`` of the homogeneous net ``net[i_u, i_v] = (w x, w y, w z, w)`` (poles as
    Python floats, equal weights not passed: as :func:`_curve_geom`)."""

    w = net[..., 3]
    if np.any(w <= 0):
        raise OpenCascadeError(f"a converted surface has a weight <= 0 ({w.min():.3g}); this is a bug")
    nu, nv = w.shape
    poles = Array2OfPnt(1, nu, 1, nv)
    for i, point_row in enumerate((net[..., :3] / w[..., None]).tolist(), start=1):
        for j, (x, y, z) in enumerate(point_row, start=1):
            poles.SetValue(i, j, gp_Pnt(x, y, z))
    uk, um = _knot_arrays(uflat)
    vk, vm = _knot_arrays(vflat)
    if np.all(w == w.flat[0]):
        return Geom_BSplineSurface(poles, uk, vk, um, vm, pu, pv, False, False)
    weights = Array2OfReal(1, nu, 1, nv)
    for i, weight_row in enumerate(w.tolist(), start=1):
        for j, weight in enumerate(weight_row, start=1):
            weights.SetValue(i, j, weight)
    return Geom_BSplineSurface(poles, weights, uk, vk, um, vm, pu, pv, False, False)


def _curve_rows(geom: Any) -> tuple[np.ndarray, np.ndarray, int]:
    """``(homogeneous rows, flat knots, degree)`` of a clamped ``Geom_BSplineCurve`` (read straight from OpenCascade:
    no kernel curve is built; a periodic one is unclamped by :func:`rbcad.occ.curves.from_geom`)."""
    from rbcad.occ.curves import bspline_rows, from_geom

    degree, rows, flat, periodic = bspline_rows(geom)
    if periodic:
        spline = from_geom(geom)
        return np.asarray(spline.float_homogeneous, dtype=float), np.asarray(spline.knots, dtype=float), spline.degree
    return rows, flat, degree


def _clamped_line(first: float, last: float, degree: int) -> tuple[np.ndarray, np.ndarray]:
    """``(t_i, flat knots)``: the parameters of the equally spaced poles of a line elevated to ``degree`` on [first, last]."""
    return np.linspace(first, last, degree + 1), np.repeat(np.array([first, last], dtype=float), degree + 1)


#: Sweeps are rounded to multiples of 1/_SWEEP_GRID = 2**-46 rad (1.4e-14) before an arc is built, so that the
#: sweeps of a model's arcs that differ only by the rounding of the file's angles share one (base_interface_AP214.STEP:
#: 0.3597559910349559 and ...575, pi and pi - 1 ulp; 8 arcs for 5); the arc's end moves along its circle by at most
#: 7e-15 rad (7e-13 mm on a radius of 100 mm), less than the file's own angles are known to.
_SWEEP_GRID = float(2**46)


@lru_cache(maxsize=1024)
def _unit_arc(sweep: float, degree: int) -> RationalBSpline:
    """:func:`_arc` from angle 0 to ``sweep``: built once per sweep and degree (most of the cost of an arc is the
    choice of its optimal parametrization, :func:`rbcad.circles.arc`, which depends on the sweep alone)."""
    return measurable(angle_arc(0.0, sweep, degree))


#: How far past a whole turn a sweep is still one turn (relative): a file's 6.28318530718 for 2 pi is 6.6e-14 past it
#: (KiCad's Resistor_Array_SIP*.step). :func:`_arc` and :func:`_turns` must agree on it: with 1e-15 in one and 1e-12
#: in the other, such a sweep went from each to the other until Python's recursion limit.
_WHOLE_TURN = 1e-12


@lru_cache(maxsize=4096)
def _arc(first: float, last: float, degree: int) -> RationalBSpline:
    r"""The unit arc from angle ``first`` to ``last`` on [first, last], with measurable knots (2-D, rows ``(wx, wy, w)``).

    :func:`_unit_arc` of the sweep ``last - first``, turned by ``first`` (rows :math:`(c\,wx - s\,wy,\ s\,wx + c\,wy,\ w)`)
    with its knots moved by ``first`` and its ends set to ``first`` and ``last`` exactly: what
    ``measurable(angle_arc(first, last, degree))`` gives, to rounding (``tests/test_nurbs.py``), in half its time on
    base_interface_AP214.STEP (13 ranges, 5 sweeps: 7.8 ms instead of 14.5 at degree 8, measured).  Cached: a model's circles and surfaces of
    revolution mostly share a few angular ranges (whole turns, quarter turns), and the arc is read, never changed."""
    sweep = last - first
    if sweep > 2 * math.pi * (1 + _WHOLE_TURN):  # a face that winds round its axis more than once (a KiCad coil's wire)
        return _turns(first, last, degree)
    unit = _unit_arc(round(sweep * _SWEEP_GRID) / _SWEEP_GRID or sweep, degree)  # (a sweep below the grid as it is)
    c, s = math.cos(first), math.sin(first)
    rows = np.array(unit.float_homogeneous, dtype=float)
    rows[:, 0], rows[:, 1] = c * rows[:, 0] - s * rows[:, 1], s * rows[:, 0] + c * rows[:, 1]
    knots = np.asarray(unit.knots, dtype=float) + first
    knots[: degree + 1], knots[-(degree + 1) :] = first, last
    return RationalBSpline(unit.degree, rows, list(knots))


def _turns(first: float, last: float, degree: int) -> RationalBSpline:
    """:func:`_arc` over more than a whole turn: ``n`` equal arcs of at most a turn each, joined end to start (their end
    weights are 1: the joint is a knot of multiplicity ``degree``, the curve C0 there in homogeneous space and
    tangent-continuous in space)."""
    pieces = math.ceil((last - first) / (2 * math.pi) - _WHOLE_TURN)
    ends = [first + (last - first) * k / pieces for k in range(pieces)] + [last]
    arcs = [_arc(a, b, degree) for a, b in zip(ends[:-1], ends[1:])]
    rows = [np.asarray(arcs[0].float_homogeneous, dtype=float)]
    knots = list(np.asarray(arcs[0].knots, dtype=float)[:-1])
    for arc in arcs[1:]:
        rows.append(np.asarray(arc.float_homogeneous, dtype=float)[1:])
        knots += list(np.asarray(arc.knots, dtype=float)[degree + 1 : -1])
    knots.append(last)
    return RationalBSpline(degree, np.concatenate(rows), knots)


def clear_caches() -> None:
    """Forget every arc, angle table and fit matrix built so far (the benchmarks time cold runs, as in a fresh
    ``rbcad convert`` process)."""
    for cached in (_arc, _unit_arc, _angle_table, _piece_fit):
        cached.cache_clear()


# ---------------------------------------------------------------- curves


@dataclass
class _Curve:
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


def _subdivide(knots: list[float], parts: int, insert: Callable[[float], None]) -> None:
    for a, b in zip(knots[:-1], knots[1:]):
        for k in range(1, parts):
            insert(a + (b - a) * k / parts)


def _elevated(geom: Any, degree: int, window: tuple[float, ...] | None = None) -> tuple[Any, str]:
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
            _subdivide(knots, _spans_for_gauss(degree, len(knots) - 1), lambda u: copy.InsertUKnot(u, 1, 0.0, True))
        if copy.IsVRational():
            knots = [copy.VKnot(i) for i in range(1, copy.NbVKnots() + 1)]
            _subdivide(knots, _spans_for_gauss(degree, len(knots) - 1), lambda v: copy.InsertVKnot(v, 1, 0.0, True))
        return copy, "exact"
    if copy.Degree() > degree:
        return copy, "kept"
    if copy.IsPeriodic():
        copy = clamped_copy(copy, window)
    copy.IncreaseDegree(degree)
    if copy.IsRational():
        knots = [copy.Knot(i) for i in range(1, copy.NbKnots() + 1)]
        _subdivide(knots, _spans_for_gauss(degree, len(knots) - 1), lambda t: copy.InsertKnot(t, 1, 0.0, True))
    return copy, "exact"


def _convert_curve(curve: Any, first: float, last: float, degree: int) -> _Curve:
    """The B-spline of ``degree`` that replaces the 3-D ``curve`` on [first, last] (same frame)."""

    basis = _unwrapped_curve(curve)
    if isinstance(basis, Geom_Line):
        ts, flat = _clamped_line(first, last, degree)
        points = np.array([basis.Value(float(t)).Coord() for t in ts])
        rows = np.c_[points, np.ones(len(ts))]
        return _Curve(_curve_geom(rows, flat, degree), True, "exact", rows=(rows, flat))
    if isinstance(basis, (Geom_Circle, Geom_Ellipse)):
        arc = _arc(first, last, degree)
        a, b = (basis.Radius(), basis.Radius()) if isinstance(basis, Geom_Circle) else (basis.MajorRadius(), basis.MinorRadius())
        rows, flat = _conic_rows(basis.Position(), a, b, arc)
        return _Curve(_curve_geom(rows, flat, degree), False, "exact", arc, (rows, flat))
    if isinstance(basis, Geom_BSplineCurve):
        geom, status = _elevated(basis, degree, (first, last))
        return _Curve(geom, True, status)
    if isinstance(basis, Geom_BezierCurve):
        geom, status = _elevated(GeomConvert.CurveToBSplineCurve_s(basis), degree)
        return _Curve(geom, True, status)
    # parabolas and hyperbolas (exact, another parameter), offset and other curves (approximated)

    converted = GeomConvert.CurveToBSplineCurve_s(Geom_TrimmedCurve(basis, first, last))
    geom, status = _elevated(converted, degree)
    if status == "exact" and not isinstance(basis, (Geom_Hyperbola, Geom_Parabola)):
        status = "approximated"
    return _Curve(geom, isinstance(basis, Geom_Parabola), status)


def _profile_rows(curve: Any, first: float, last: float, degree: int) -> tuple[np.ndarray, np.ndarray, _Curve]:
    """``(homogeneous 3-D rows, flat knots, conversion)`` of a converted basis curve."""
    converted = _convert_curve(curve, first, last, degree)
    rows, flat, p = _curve_rows(converted.geom)
    if p != degree:
        converted.status = "kept"
    return rows, flat, converted


# ---------------------------------------------------------------- surfaces


@dataclass
class _Surface:
    geom: Any  # Geom_BSplineSurface in the frame the old surface was stored in
    same_u: bool  # u' = u: the new surface has the old u parameter
    same_v: bool
    status: str
    planar: Any = None  # the old Geom_Plane (pcurves are projections on it)
    u_arc: RationalBSpline | None = None  # the angle_arc of a direction whose parameter changed (its map)
    v_arc: RationalBSpline | None = None

    @cached_property
    def spline(self) -> RationalBSplineSurface:
        """The new surface read back for numpy evaluation (the pcurve fits' distance checks), once per face."""
        from rbcad.occ.surfaces import bspline_surface

        return bspline_surface(self.geom)

    @property
    def invertible(self) -> bool:
        """Every direction is either the old parameter or an angle_arc's (so old (u, v) -> new (u, v) is known)."""
        return self.status == "exact" and (self.same_u or self.u_arc is not None) and (self.same_v or self.v_arc is not None)


def _revolution_net(
    circle: RationalBSpline, axial: np.ndarray, radial1: np.ndarray, radial2: np.ndarray, weights: np.ndarray
) -> np.ndarray:
    r""":math:`H_{kj} = w_j [W_k c_j + X_k e_{1j} + Y_k e_{2j}]`, weight :math:`W_k w_j` (rows ``k`` the circle's)."""
    h = np.asarray(circle.float_homogeneous, dtype=float)
    X, Y, W = h[:, 0][:, None, None], h[:, 1][:, None, None], h[:, 2][:, None, None]
    wj = weights[None, :, None]
    net = np.empty((len(h), len(weights), 4))
    net[..., :3] = wj * (W * axial[None] + X * radial1[None] + Y * radial2[None])
    net[..., 3] = W[..., 0] * weights[None, :]
    return net


def _elementary_profile(
    surface: Any, v0: float, v1: float, degree: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray, RationalBSpline | None]:
    """The meridian of a cylinder, cone, sphere or torus: rows ``(radial a_j, axial b_j, w_j)``, flat knots, weights,
    and the arc of its parameter (None: a straight meridian keeps the old parameter)."""

    if isinstance(surface, (Geom_CylindricalSurface, Geom_ConicalSurface)):
        vs, flat = _clamped_line(v0, v1, degree)
        radius = surface.Radius() if isinstance(surface, Geom_CylindricalSurface) else surface.RefRadius()
        if isinstance(surface, Geom_ConicalSurface):
            angle = surface.SemiAngle()
            a, b = radius + vs * math.sin(angle), vs * math.cos(angle)
        else:
            a, b = np.full(len(vs), radius), vs
        return np.c_[a, b, np.ones(len(vs))], flat, np.ones(len(vs)), None
    arc = _arc(v0, v1, degree)
    h = np.asarray(arc.float_homogeneous, dtype=float)
    w = h[:, 2]
    x, y = h[:, 0] / w, h[:, 1] / w
    if isinstance(surface, Geom_SphericalSurface):
        r = surface.Radius()
        a, b = r * x, r * y
    else:  # torus
        a, b = surface.MajorRadius() + surface.MinorRadius() * x, surface.MinorRadius() * y
    return np.c_[a, b, w], np.asarray(arc.knots, dtype=float), w, arc


def _balanced(converted: _Surface) -> _Surface:
    r"""``converted`` with single knots inserted in :math:`v` until it has as many spans as in :math:`u` (exact).

    OpenCascade's volume (``BRepGProp_Gauss``, Vinert, without eps) integrates each face along :math:`u` from its
    first parameter with :math:`\min(\max(N_{edge}, N_v), 61)` Gauss points in one interval, where
    :math:`N_v = 2\max(4, (p_v + 1)\,k_v)` counts the *v* spans: a cylinder whose straight direction has one span
    gets 12 points around its whole circle (degree 5: 2.7e-7 off).  With :math:`k_v \ge k_u` the count is that of
    the circle's ``"measurable"`` knots (docs/opencascade.md §21).
    """
    geom = converted.geom
    ku, kv = geom.NbUKnots() - 1, geom.NbVKnots() - 1
    if kv >= ku:
        return converted
    knots = [geom.VKnot(i) for i in range(1, geom.NbVKnots() + 1)]
    _subdivide(knots, math.ceil(ku / kv), lambda v: geom.InsertVKnot(v, 1, 0.0, True))
    return converted


def _convert_surface(surface: Any, bounds: tuple[float, float, float, float], degree: int) -> _Surface:
    """The B-spline surface of ``degree`` x ``degree`` that replaces ``surface`` on its face's parameter rectangle."""

    while isinstance(surface, Geom_RectangularTrimmedSurface):
        surface = surface.BasisSurface()
    if surface is None:  # a face with no surface (a STEP TRIANGULATED_FACE: a mesh): kept as it is
        return _Surface(None, True, True, "kept")
    u0, u1, v0, v1 = bounds
    if isinstance(surface, Geom_Plane):
        pos = surface.Position()
        o, x, y = (np.array(v.Coord()) for v in (pos.Location(), pos.XDirection(), pos.YDirection()))
        us, uflat = _clamped_line(u0, u1, degree)
        vs, vflat = _clamped_line(v0, v1, degree)
        net = np.ones((degree + 1, degree + 1, 4))
        net[..., :3] = o + us[:, None, None] * x + vs[None, :, None] * y
        return _Surface(_surface_geom(net, uflat, vflat, degree, degree), True, True, "exact", planar=surface)
    if isinstance(surface, (Geom_CylindricalSurface, Geom_ConicalSurface, Geom_SphericalSurface, Geom_ToroidalSurface)):
        u0, u1, v0, v1 = _angular(bounds, True, isinstance(surface, Geom_ToroidalSurface))
        pos = surface.Position()
        o, x, y, z = (np.array(v.Coord()) for v in (pos.Location(), pos.XDirection(), pos.YDirection(), pos.Direction()))
        circle = _arc(u0, u1, degree)
        rows, vflat, w, v_arc = _elementary_profile(surface, v0, v1, degree)
        a, b = rows[:, 0], rows[:, 1]  # Euclidean radial and axial coordinates of the meridian's poles
        axial = o[None, :] + b[:, None] * z[None, :]
        net = _revolution_net(circle, axial, a[:, None] * x[None, :], a[:, None] * y[None, :], w)
        geom = _surface_geom(net, np.asarray(circle.knots, dtype=float), vflat, degree, degree)
        return _balanced(_Surface(geom, False, v_arc is None, "exact", u_arc=circle, v_arc=v_arc))
    if isinstance(surface, Geom_SurfaceOfRevolution):
        u0, u1, v0, v1 = _angular(bounds, True, False)
        axis = surface.Axis()
        a0, z = np.array(axis.Location().Coord()), np.array(axis.Direction().Coord())
        rows, vflat, basis = _profile_rows(surface.BasisCurve(), v0, v1, degree)
        w = rows[:, 3]
        points = rows[:, :3] / w[:, None]
        h = (points - a0) @ z
        q = points - a0 - np.outer(h, z)
        circle = _arc(u0, u1, degree)
        net = _revolution_net(circle, a0 + np.outer(h, z), q, np.cross(z, q), w)
        pv = len(vflat) - len(rows) - 1
        geom = _surface_geom(net, np.asarray(circle.knots, dtype=float), vflat, degree, pv)
        return _balanced(_Surface(geom, False, basis.same_parameter, basis.status, u_arc=circle, v_arc=basis.arc))
    if isinstance(surface, Geom_SurfaceOfLinearExtrusion):
        d = np.array(surface.Direction().Coord())
        rows, uflat, basis = _profile_rows(surface.BasisCurve(), u0, u1, degree)
        pu = len(uflat) - len(rows) - 1
        vs, vflat = _clamped_line(v0, v1, degree)
        w = rows[:, 3]
        net = np.empty((len(rows), degree + 1, 4))
        net[..., :3] = rows[:, None, :3] + w[:, None, None] * vs[None, :, None] * d
        net[..., 3] = w[:, None]
        return _balanced(_Surface(_surface_geom(net, uflat, vflat, pu, degree), basis.same_parameter, True, basis.status, u_arc=basis.arc))
    if isinstance(surface, Geom_BSplineSurface):
        geom, status = _elevated(surface, degree, bounds)
        return _balanced(_Surface(geom, True, True, status))
    if isinstance(surface, Geom_BezierSurface):
        geom, status = _elevated(GeomConvert.SurfaceToBSplineSurface_s(surface), degree)
        return _Surface(geom, True, True, status)
    if isinstance(surface, Geom_OffsetSurface):
        surface = Geom_RectangularTrimmedSurface(surface, u0, u1, v0, v1)
    geom, status = _elevated(GeomConvert.SurfaceToBSplineSurface_s(surface), degree)
    return _Surface(geom, False, False, "approximated" if status == "exact" else status)


# ---------------------------------------------------------------- pcurves


def _iso_line(pcurve: Any) -> tuple[float, float, int, float] | None:
    """``(u0, v0, direction 0 = along u / 1 = along v, sign)`` of a pcurve that is an isoline ``P0 + s (±1, 0)`` or ``(0, ±1)``."""

    while isinstance(pcurve, Geom2d_TrimmedCurve):
        pcurve = pcurve.BasisCurve()
    if not isinstance(pcurve, Geom2d_Line):
        return None
    origin, direction = pcurve.Location(), pcurve.Direction()
    du, dv = direction.X(), direction.Y()
    if abs(dv) <= 1e-15 and abs(abs(du) - 1) <= 1e-15:
        return origin.X(), origin.Y(), 0, math.copysign(1.0, du)
    if abs(du) <= 1e-15 and abs(abs(dv) - 1) <= 1e-15:
        return origin.X(), origin.Y(), 1, math.copysign(1.0, dv)
    return None


def _spans_the_face(line: tuple[float, float, int, float], first: float, last: float, bounds: tuple[float, float, float, float]) -> bool:
    """Does the isoline pcurve run over the face's whole range in the direction it varies (both ends on its bounds)?"""
    u_origin, v_origin, along, sign = line
    start = u_origin if along == 0 else v_origin
    ends = sorted((start + sign * first, start + sign * last))
    lo, hi = (bounds[0], bounds[1]) if along == 0 else (bounds[2], bounds[3])
    slack = 1e-12 * max(1.0, abs(lo), abs(hi))
    return abs(ends[0] - lo) <= slack and abs(ends[1] - hi) <= slack


def _angular(bounds: tuple[float, float, float, float], u: bool, v: bool) -> tuple[float, float, float, float]:
    """``bounds`` with an angular direction that overshoots a whole turn by rounding brought back to exactly 2 pi."""
    u0, u1, v0, v1 = bounds
    turn = 2 * math.pi
    if u and turn < u1 - u0 <= turn * (1 + 1e-9):
        u1 = u0 + turn
    if v and turn < v1 - v0 <= turn * (1 + 1e-9):
        v1 = v0 + turn
    return u0, u1, v0, v1


def _isocurve(
    surface: Any, line: tuple[float, float, int, float], first: float, last: float
) -> tuple[Any, tuple[np.ndarray, np.ndarray]] | None:
    r"""The 3-D curve :math:`s \mapsto S(P_0 + s\,d)` of an isoline pcurve, as a B-spline in ``s``, with its rows and flat
    knots (None if off the surface)."""
    u_origin, v_origin, along, sign = line
    iso = surface.VIso(v_origin) if along == 0 else surface.UIso(u_origin)
    start = u_origin if along == 0 else v_origin
    rows, flat, p = _curve_rows(iso)
    if sign > 0:
        knots = flat - start
    else:  # s = start - x: reversed
        knots, rows = start - flat[::-1], rows[::-1]
    slack = 1e-12 * max(1.0, abs(first), abs(last))
    if not (knots[0] <= first + slack and last - slack <= knots[-1]):
        return None
    return _curve_geom(rows, knots, p), (rows, knots)


def _plane_pcurve(curve: Any, to_plane: Any, plane: Any, rows_and_knots: tuple[np.ndarray, np.ndarray] | None = None) -> Any:
    """The pcurve on ``plane`` of a 3-D B-spline curve lying on it: its poles projected (exact: the map is affine).

    ``rows_and_knots``: the curve's homogeneous rows and flat knots when they are at hand (read from it otherwise)."""
    rows, flat, p = _curve_rows(curve) if rows_and_knots is None else (*rows_and_knots, curve.Degree())
    w = rows[:, 3]
    points = rows[:, :3] / w[:, None]
    if to_plane is not None:
        points = np.array([gp_Pnt(*map(float, q)).Transformed(to_plane).Coord() for q in points])
    pos = plane.Position()
    o, x, y = (np.array(v.Coord()) for v in (pos.Location(), pos.XDirection(), pos.YDirection()))
    uv = np.c_[(points - o) @ x, (points - o) @ y]
    return _curve_geom(np.c_[uv * w[:, None], w], flat, p)


def _transformation(location: Any) -> Any:
    """The ``gp_Trsf`` of a ``TopLoc_Location``, or None for the identity."""
    return None if location.IsIdentity() else location.Transformation()


@lru_cache(maxsize=4096)
def _angle_table(arc: RationalBSpline) -> tuple[np.ndarray, np.ndarray]:
    """``(x, angle)`` of ``arc`` (an :func:`angle_arc`) at 64 points per span, the angle unwrapped from ``a`` itself
    (cached with the arcs of :func:`_arc`, which are shared and never changed)."""
    a, b = (float(v) for v in arc.domain)
    grid = np.linspace(a, b, 64 * max(1, len(arc.bezier_intervals())) + 1)
    table = _points_2d(arc, grid)
    turned = a + np.unwrap(np.arctan2(table[:, 1], table[:, 0]) - a)
    return grid, turned - (turned[0] - a)


def _arc_parameter(arc: RationalBSpline, angle: np.ndarray) -> np.ndarray:
    r"""The parameters :math:`x` of ``arc`` (an :func:`angle_arc` on :math:`[a, b]`) at which it reaches ``angle``.

    The arc's angle increases with :math:`x` from :math:`a` to :math:`b`.  A first guess interpolates a table of
    the angle at 64 points per span (:func:`_angle_table`); Newton's steps :math:`x \leftarrow x - \delta/\theta'(x)`
    follow, with :math:`\delta = \operatorname{atan2}(T \times P, T \cdot P)` the signed angle from the target
    direction :math:`T` to the point :math:`P = A(x)` (no wrap at :math:`\pm\pi`) and
    :math:`\theta' = (P \times P')/|P|^2`.  Newton's error after a step :math:`s` is about :math:`c\,s^2/(b - a)`
    with :math:`c \approx 1.5` (measured on whole turns, degrees 2 to 12: steps 1.6e-5 then 6e-11 at degree 3), so
    the iteration ends after a step below :math:`10^{-9}(b - a)`: the error left is below 2e-18 of the range
    (1 or 2 steps from the table's guess at degrees 2 to 12, measured; 60 for bisection).
    """
    a, b = (float(v) for v in arc.domain)
    target = np.clip(np.asarray(angle, dtype=float), a, b)
    grid, turned = _angle_table(arc)
    x = np.interp(target, turned, grid)
    tx, ty = np.cos(target), np.sin(target)
    rows = np.asarray(arc.float_homogeneous, dtype=float)
    knots = np.asarray(arc.knots, dtype=float)
    from rbcad.occ.integrals import local_bases

    offsets = np.arange(arc.degree + 1)
    for _ in range(12):
        basis, slope, start = local_bases(arc.degree, knots, x)
        local = rows[start[:, None] + offsets]  # the degree + 1 rows that matter at each x
        h, dh = np.einsum("kj,kjc->kc", basis, local), np.einsum("kj,kjc->kc", slope, local)
        point = h[:, :2] / h[:, 2:3]
        velocity = (dh[:, :2] - point * dh[:, 2:3]) / h[:, 2:3]
        delta = np.arctan2(tx * point[:, 1] - ty * point[:, 0], tx * point[:, 0] + ty * point[:, 1])
        rate = (point[:, 0] * velocity[:, 1] - point[:, 1] * velocity[:, 0]) / np.sum(point * point, axis=1)
        step = delta / rate
        x = np.clip(x - step, a, b)
        if float(np.max(np.abs(step), initial=0.0)) <= 1e-9 * (b - a):
            break
    return x


def _points_2d(spline: RationalBSpline, x: np.ndarray) -> np.ndarray:
    """A 2-D rational spline at ``x`` (vectorised Cox–de Boor on its homogeneous rows): (len(x), 2)."""
    from rbcad._hazmat.bspline import evaluate

    rows = np.asarray(spline.float_homogeneous, dtype=float)
    h = evaluate(spline.degree, np.asarray(spline.knots, dtype=float), rows, np.asarray(x, dtype=float))
    return h[:, :2] / h[:, 2:3]


_FIT_DEGREE = 7


def _identity(t: np.ndarray) -> np.ndarray:
    return t


def _angle_of(arc: RationalBSpline) -> Callable[[np.ndarray], np.ndarray]:
    """The old parameter of a circle or ellipse converted with the unit ``arc``: the angle its point has at ``t``."""
    a, b = (float(v) for v in arc.domain)

    def angle(t: np.ndarray) -> np.ndarray:
        """At increasing ``t`` (steps below half a turn): the first angle in [a, a + 2 pi), the rest unwrapped from it."""
        point = _points_2d(arc, np.clip(t, a, b))
        raw = np.arctan2(point[:, 1], point[:, 0])
        start = float(np.mod(raw[0] - a, 2 * math.pi))
        if start > 2 * math.pi - 1e-9 and t[0] - a < math.pi:  # -1e-17 on the start: that is a, not a + 2 pi
            start -= 2 * math.pi
        return a + start + np.unwrap(raw - raw[0])

    return angle


def _fitted_pcurve(
    use: Any,
    converted: _Surface,
    old_surface: Any,
    old_location: Any,
    allowed: float,
    old_parameter: Callable[[np.ndarray], np.ndarray] | None,
) -> tuple[Any, float] | None:
    r"""A pcurve on the new surface for an edge whose old pcurve no longer fits: ``(Geom2d_BSplineCurve, fit error)``.

    At sample parameters :math:`s` of the edge's new 3-D curve :math:`C'`, the old surface parameters are the old
    pcurve's at the old edge parameter ``old_parameter(s)`` when it is known (the same :math:`s`, or the angle of a
    converted circle or ellipse: so the face keeps its domain even where the file's 3-D curve is off its surface),
    else those of :math:`C'(s)` found by OpenCascade's
    ``ShapeAnalysis_Surface.NextValueOfUV`` (continued from the old pcurve's start, so no seam is jumped), mapped to the new parameters by inverting the face's angle arcs
    (:func:`_arc_parameter`), and fitted by least squares with a spline of degree 7 that is only C0 where the mapped
    boundary may have a kink (the 3-D curve's knots, the old pcurve's, where it crosses a joint of the face's angle
    arcs: :func:`rbcad.occ.integrals.smooth_pieces`), each piece cut into 1, 2, ... 16 spans until, sampled, the
    fitted pcurve runs within ``allowed`` (on the new surface, in 3-D) of the mapped one.  The fit error is that distance; the pcurve's distance to the 3-D curve also
    holds the file's own gap between its edges and faces.
    """

    location = TopLoc_Location()
    curve = BRep_Tool.Curve_s(use.edge, location, 0.0, 0.0)
    if curve is None or use.first_pcurve is None:
        return None
    first, last = BRep_Tool.Range_s(use.edge)
    move = _transformation(old_location.Inverted().Multiplied(location))
    from rbcad.occ.integrals import pcurve_knots, pcurve_values, smooth_pieces

    _, flat, _ = _curve_rows(curve)
    # the mapped boundary is smooth between the 3-D curve's knots, the old pcurve's (at their new parameters), and the
    # parameters where the old pcurve crosses a joint of the face's angle arcs (where the inverse map has a kink)
    u_lines = np.unique(np.asarray(converted.u_arc.knots, dtype=float)) if converted.u_arc is not None else np.array([])
    v_lines = np.unique(np.asarray(converted.v_arc.knots, dtype=float)) if converted.v_arc is not None else np.array([])
    inner = list(flat[(flat > first) & (flat < last)])
    old_pcurve = pcurve_values(use.first_pcurve)
    if old_parameter is not None:
        mapped = old_parameter
        ts = np.linspace(first, last, 257)
        olds = mapped(ts)

        steps = np.linspace(first, last, 17)  # an angle turns less than half a turn between these

        def old_uv_at(t: np.ndarray) -> np.ndarray:
            # the old parameters at any t (in any order): mapped with the steps, in increasing order from the start,
            # so that an angle is unwrapped onto the right turn
            merged = np.concatenate([steps, np.atleast_1d(np.asarray(t, dtype=float))])
            order = np.argsort(merged, kind="stable")
            old = np.empty_like(merged)
            old[order] = mapped(merged[order])
            return old_pcurve(old[len(steps) :])

        old_knots = pcurve_knots(use.first_pcurve, float(olds.min()), float(olds.max()))
        knot_params = [
            float(np.interp(k, olds, ts)) if olds[-1] > olds[0] else float(np.interp(k, olds[::-1], ts[::-1])) for k in old_knots
        ]
        pieces = smooth_pieces(old_uv_at, first, last, u_lines, v_lines)
        inner += [t for a, b in pieces for t in (a, b)] + knot_params
    analysis = ShapeAnalysis_Surface(old_surface)
    singular = max(BRep_Tool.Tolerance_s(use.edge), 1e-9)
    periods = (old_surface.UPeriod() if old_surface.IsUPeriodic() else 0.0, old_surface.VPeriod() if old_surface.IsVPeriodic() else 0.0)

    def projected(s_all: np.ndarray) -> np.ndarray:
        """The old surface's parameters of the new 3-D curve at ``s_all`` (increasing, from ``first``): each point
        projected from the previous one (``NextValueOfUV``), so that no seam is jumped."""
        old_uv = np.empty((len(s_all), 2))
        previous = use.first_pcurve.Value(float(first))
        for k, t in enumerate(s_all):
            point = curve.Value(float(t))
            placed = point.Transformed(move) if move is not None else point
            found = analysis.NextValueOfUV(previous, placed, 1e-15, -1.0)
            u, v = found.X(), found.Y()
            if analysis.IsDegenerated(placed, singular):  # a pole or an apex: the boundary's is the previous value
                u, v = _off_the_pole(old_surface, u, v, previous)
            if periods[0]:  # the nearest copy to the previous point: a point on the seam has two
                u += round((previous.X() - u) / periods[0]) * periods[0]
            if periods[1]:
                v += round((previous.Y() - v) / periods[1]) * periods[1]
            previous = gp_Pnt2d(u, v)
            old_uv[k] = u, v
        return old_uv

    if old_parameter is None and (len(u_lines) or len(v_lines)):
        # where the projected boundary crosses a joint of the face's angle arcs, the inverse map has a kink: a break
        # (a circle on a sphere's face, trj3_s1-md-214.stp: fitted 7.8e-6 mm off without them, within 1e-9 with them)
        steps = np.linspace(first, last, 17)

        def projected_at(t: np.ndarray) -> np.ndarray:
            merged = np.concatenate([steps, np.atleast_1d(np.asarray(t, dtype=float))])
            order = np.argsort(merged, kind="stable")
            old_uv = np.empty((len(merged), 2))
            old_uv[order] = projected(merged[order])
            return old_uv[len(steps) :]

        inner += [t for a, b in smooth_pieces(projected_at, first, last, u_lines, v_lines) for t in (a, b)]
    breaks = clean_breaks(first, last, inner)

    def target(s_all: np.ndarray) -> np.ndarray:
        """The mapped old boundary at ``s_all`` (increasing, from ``first``), in the new surface's parameters."""
        # the old pcurve is the face's boundary, whatever the file's 3-D curve's gap, where its parameter is known
        old_uv = old_pcurve(old_parameter(s_all)) if old_parameter is not None else projected(s_all)
        new_uv = old_uv.copy()
        if converted.u_arc is not None:
            new_uv[:, 0] = _arc_parameter(converted.u_arc, old_uv[:, 0])
        if converted.v_arc is not None:
            new_uv[:, 1] = _arc_parameter(converted.v_arc, old_uv[:, 1])
        return new_uv

    return fit_pcurve(target, first, last, breaks, converted.spline, allowed)


def _off_the_pole(surface: Any, u: float, v: float, previous: Any) -> tuple[float, float]:
    """``(u, v)`` at a singular point of ``surface`` (a sphere's pole, a cone's apex): the parameter along which the
    surface does not move there is any value, and projection picks one (bug29241.stp: the far end of the face's u
    range); it is given the boundary's previous value, so the pcurve runs straight into the pole."""
    from OCP.gp import gp_Vec

    point, along_u, along_v = gp_Pnt(), gp_Vec(), gp_Vec()
    surface.D1(u, v, point, along_u, along_v)
    return (previous.X(), v) if along_u.Magnitude() <= along_v.Magnitude() else (u, previous.Y())


def clean_breaks(first: float, last: float, values: Any) -> np.ndarray:
    """``first``, the ``values`` strictly inside, ``last``, sorted, none closer than 1e-9 of the range to another (the
    kernel merges knots within ulps of each other)."""
    candidates = np.unique(np.clip(np.r_[first, np.asarray(values, dtype=float), last], first, last))
    gap = 1e-9 * (last - first)
    kept = [first] + [float(t) for t in candidates[1:-1] if t - first > gap and last - t > gap]
    return np.array([t for k, t in enumerate(kept) if k == 0 or t - kept[k - 1] > gap] + [last])


@lru_cache(maxsize=8)
def _piece_fit(parts: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    r"""The fit of one piece, on :math:`[0, 1]` cut into ``parts`` equal spans (the same for every piece: cached).

    The spline has degree :math:`q` = :data:`_FIT_DEGREE`, simple knots at the cuts, :math:`n = q + \text{parts}`
    poles.  Its end poles are the target's end points (so consecutive pieces meet exactly, C0); the inner ones are
    the least-squares fit at 16 Chebyshev points per span: :math:`P_{inner} = A^+ (y - a_0 y_0 - a_1 y_1)` with
    :math:`A` the inner columns of the collocation matrix, :math:`a_0, a_1` its end columns (a collocation matrix at
    Chebyshev points: well conditioned, cond(A) = 36 to 62 for 1 to 32 spans, measured).

    Returns the check positions (the Chebyshev points and the spans' midpoints, increasing in (0, 1)), which of
    them are fit points, :math:`A^+`, the end columns :math:`(a_0, a_1)` at the fit points, and the spline's basis
    at the check positions.
    """
    from rbcad._hazmat.bspline import dense_basis

    q = _FIT_DEGREE
    count = q + parts
    knots = np.r_[np.zeros(q + 1), np.arange(1, parts) / parts, np.ones(q + 1)]
    chebyshev = 0.5 - 0.5 * np.cos(np.pi * (np.arange(2 * (q + 1)) + 0.5) / (2 * (q + 1)))  # on (0, 1), increasing
    low = np.arange(parts) / parts
    fit = (low[:, None] + chebyshev[None, :] / parts).ravel()
    check = np.sort(np.r_[fit, (np.arange(parts) + 0.5) / parts])
    is_fit = np.isin(check, fit)
    matrix = dense_basis(q, knots, count, check[is_fit])
    return check, is_fit, np.linalg.pinv(matrix[:, 1:-1]), matrix[:, [0, -1]], dense_basis(q, knots, count, check)


def _surface_points(surface: Any) -> Callable[[np.ndarray], np.ndarray]:
    """``uv (N, 2) -> points (N, 3)`` of a ``Geom_Surface`` or a :class:`RationalBSplineSurface`: a B-spline in numpy
    (:meth:`RationalBSplineSurface.points_at`; parameters clipped to its domain, where OpenCascade would extend the
    end spans instead), any other surface point by point with ``Value``."""

    from rbcad.kernel.surface import RationalBSplineSurface
    from rbcad.occ.surfaces import bspline_surface

    if isinstance(surface, Geom_BSplineSurface):
        surface = bspline_surface(surface)
    if isinstance(surface, RationalBSplineSurface):
        spline = surface
        (u0, u1), (v0, v1) = spline.domain
        return lambda uv: spline.points_at(np.clip(uv[:, 0], u0, u1), np.clip(uv[:, 1], v0, v1))
    return lambda uv: np.array([surface.Value(float(u), float(v)).Coord() for u, v in uv], dtype=float).reshape(-1, 3)


def fit_pcurve(
    target: Callable[[np.ndarray], np.ndarray], first: float, last: float, breaks: np.ndarray, surface: Any, allowed: float
) -> tuple[Any, float]:
    r"""A ``Geom2d_BSplineCurve`` on ``[first, last]`` fitted to the parameter curve ``target(s) -> (N, 2)``.

    A spline of degree 7, only C0 at the interior ``breaks`` (where the target may have a kink): each piece between
    them is cut into 1, 2, 4, ..., 32 equal spans and fitted on its own (:func:`_piece_fit`: through the target's
    end points, least squares at 16 Chebyshev points per span), until it runs within ``allowed`` of the target on
    ``surface`` (a ``Geom_Surface`` or :class:`~rbcad.kernel.surface.RationalBSplineSurface`: the 3-D distance
    between :math:`S(\text{fit}(s))` and :math:`S(\text{target}(s))` at the fit points and the spans' midpoints).
    ``target`` is called with increasing parameters from ``first``.  Returns the best fit and that distance.
    """
    q = _FIT_DEGREE
    points = _surface_points(surface)
    starts, lengths = breaks[:-1], np.diff(breaks)
    best: tuple[np.ndarray, int, float] | None = None
    for parts in (1, 2, 4, 8, 16, 32):
        check, is_fit, inverse, ends, basis = _piece_fit(parts)
        at = starts[:, None] + lengths[:, None] * check[None, :]  # (pieces, checks)
        s_all = np.r_[np.c_[starts, at].ravel(), last]  # increasing: each piece's start, its checks; the last end
        wanted = np.asarray(target(s_all), dtype=float).reshape(len(s_all), 2)
        corners = wanted[:: len(check) + 1]  # the pieces' ends: (pieces + 1, 2)
        inside = np.delete(wanted[:-1], np.s_[:: len(check) + 1], axis=0).reshape(len(starts), len(check), 2)
        end_values = np.stack([corners[:-1], corners[1:]], axis=1)  # (pieces, 2, 2)
        residual = inside[:, is_fit] - np.einsum("fe,pec->pfc", ends, end_values)
        poles = np.concatenate([corners[:-1, None], np.einsum("if,pfc->pic", inverse, residual), corners[1:, None]], axis=1)
        fitted = np.einsum("ki,pic->pkc", basis, poles)
        distance = np.linalg.norm(points(fitted.reshape(-1, 2)) - points(inside.reshape(-1, 2)), axis=1)
        worst = float(np.max(distance, initial=0.0))
        if best is None or worst < best[2]:
            best = (poles, parts, worst)
        if worst <= allowed:
            break
    assert best is not None
    poles, best_parts, worst = best
    rows = np.concatenate([poles[0]] + [piece[1:] for piece in poles[1:]])  # a shared pole at each break
    cuts = (starts[:, None] + lengths[:, None] * (np.arange(1, best_parts) / best_parts)[None, :]).ravel()
    interior = np.sort(np.r_[cuts, np.repeat(breaks[1:-1], q)])
    knots = np.r_[[first] * (q + 1), interior, [last] * (q + 1)]
    return _curve_geom(np.c_[rows, np.ones(len(rows))], knots, q), worst


def _keep_seam_order(builder: Any, use: _Use, face: Any, converted: _Surface, tolerance: float) -> None:
    """Give a seam projected anew (``ShapeFix_Edge.FixAddPCurve``) its two pcurves where, and in the order, the
    input had them.

    ``FixAddPCurve`` on a seam of a REVERSED face stores the pair in the wrong order (docs/opencascade.md §29): the
    edge's FORWARD use then lies on the other side of the face's parameter range, the wire no longer closes there and
    every integral over the face changes sign (a KiCad capacitor's revolution face: volume -0.43 -> +0.43).  It may
    also put the pair a period away: a torus face over v in [7.33, 11.0] (trj4_k1_geo-tu-214.stp face #611, OpenCascade's
    test data) got its seam at u = 2 pi and 4 pi instead of 0 and 2 pi.  rbcad's new surfaces keep every parameter (an
    angle mapped by the face's arc), so the pair is moved by whole periods to the input's (:func:`_period_shift`, the
    pair's middle), then of the two orders the one whose pcurves lie nearer the old ones half way along is kept.
    """
    if use.first_pcurve is None or use.second_pcurve is None:
        return
    first, second = stored_pcurves(use.edge, face)
    if first is None or second is None:
        return
    start, end = BRep_Tool.Range_s(use.edge, face)
    middle = 0.5 * (start + end)
    old = [_old_uv(c, middle, converted) for c in (use.first_pcurve, use.second_pcurve)]
    new = [np.array(c.Value(middle).Coord()) for c in (first, second)]
    shift = _period_shift(face, 0.5 * (old[0] + old[1]) - 0.5 * (new[0] + new[1]))
    if any(shift):
        first, second = (c.Translated(gp_Vec2d(shift[0], shift[1])) for c in (first, second))
        new = [n + shift for n in new]
    kept = np.linalg.norm(new[0] - old[0]) + np.linalg.norm(new[1] - old[1])
    swapped = np.linalg.norm(new[1] - old[0]) + np.linalg.norm(new[0] - old[1])
    if swapped < kept:
        builder.UpdateEdge(use.edge, second, first, face, tolerance)
    elif any(shift):
        builder.UpdateEdge(use.edge, first, second, face, tolerance)


def _old_uv(pcurve: Any, parameter: float, converted: _Surface) -> np.ndarray:
    """The input's ``pcurve`` at ``parameter``, in the face's new parameters (its angles mapped by the face's arcs)."""
    old = np.array(pcurve.Value(parameter).Coord())
    for axis, arc in ((0, converted.u_arc), (1, converted.v_arc)):
        if arc is not None and converted.status != "kept":
            old[axis] = float(_arc_parameter(arc, np.array([old[axis]]))[0])
    return old


def _period_shift(face: Any, offset: np.ndarray) -> np.ndarray:
    """The whole periods of the face's surface (now the new one, or the input's where the face kept it) nearest
    ``offset`` (a (du, dv)); 0 in a direction that is neither periodic nor closed.

    A closed surface that is not periodic (a clamped B-spline over a whole turn) has the length of its parameter range
    as its period here: ``FixAddPCurve`` treats it so, and puts a seam's second pcurve a range beyond the first, where
    the surface has no points (u = 4 pi on a surface over [0, 2 pi]: trj4_k1_geo-tu-214.stp face #611).
    """
    surface = BRep_Tool.Surface_s(face)
    u0, u1, v0, v1 = surface.Bounds()
    periods = (
        surface.UPeriod() if surface.IsUPeriodic() else (u1 - u0 if surface.IsUClosed() else 0.0),
        surface.VPeriod() if surface.IsVPeriodic() else (v1 - v0 if surface.IsVClosed() else 0.0),
    )
    return np.array([round(offset[k] / periods[k]) * periods[k] if periods[k] and math.isfinite(periods[k]) else 0.0 for k in (0, 1)])


def _nearest_copy(builder: Any, use: _Use, face: Any, converted: _Surface, tolerance: float) -> None:
    """Move a pcurve projected anew (``ShapeFix_Edge.FixAddPCurve``) on a periodic surface by whole periods, to the
    copy nearest where the input's pcurve was.

    An edge along the line where a periodic surface closes (not a seam of its face: the face lies on one side) projects
    onto either copy of that line; ``FixAddPCurve`` takes the one in the surface's first period, a period away from the
    rest of the wire, and the face is not valid (pr1db.stp, OpenCascade's test data: four B-spline faces of period 2
    whose edge at u = 2 came back at u = 0; TDSON-8-1.step, a KiCad model: a kept revolution face, its edge at
    u = 2 pi).  rbcad's new surfaces keep every parameter (an angle mapped by the face's
    arc), so the input's pcurve half way along, mapped, says which copy is the face's.
    """
    pcurve = stored_pcurves(use.edge, face)[0]
    if use.first_pcurve is None or pcurve is None:
        return
    start, end = BRep_Tool.Range_s(use.edge, face)
    middle = 0.5 * (start + end)
    shift = _period_shift(face, _old_uv(use.first_pcurve, middle, converted) - np.array(pcurve.Value(middle).Coord()))
    if any(shift):
        builder.UpdateEdge(use.edge, pcurve.Translated(gp_Vec2d(shift[0], shift[1])), face, tolerance)


def _map_pole_pcurve(builder: Any, use: _Use, face: Any, converted: _Surface, first: float, last: float) -> None:
    """Give a degenerated edge (a pole, an apex) the pcurve the face's new parameters ask for: its pcurve's two ends
    mapped by the face's angle arcs, joined by a straight pcurve over the edge's own range ``[first, last]``.

    The edge is one point in 3-D, so only its pcurve's ends matter: they must meet the pcurves of the edges beside it,
    which :func:`_fitted_pcurve` maps the same way.  A sphere face over the angles [-0.305, 4.712] whose pole edge
    runs from u = 0 (trj5_s1-in-214.stp, OpenCascade's test data, face #1095): at degree 5 the meridian at angle 0 lies
    at u = -1.03e-4, and the pole's pcurve kept at u = 0 left the wire open by that much in UV (not valid).
    """
    arcs = converted.u_arc, converted.v_arc
    if converted.status == "kept" or not any(a is not None for a in arcs) or use.first_pcurve is None:
        return
    ends = np.array([use.first_pcurve.Value(first).Coord(), use.first_pcurve.Value(last).Coord()])
    mapped = ends.copy()
    for axis, arc in enumerate(arcs):
        if arc is not None:
            mapped[:, axis] = _arc_parameter(arc, ends[:, axis])
    if np.array_equal(mapped, ends):
        return
    poles = Array1OfPnt2d(1, 2)
    for k in (0, 1):
        poles.SetValue(k + 1, gp_Pnt2d(float(mapped[k, 0]), float(mapped[k, 1])))
    knots, multiplicities = Array1OfReal(1, 2), Array1OfInteger(1, 2)
    for k, knot in enumerate((first, last)):
        knots.SetValue(k + 1, knot)
        multiplicities.SetValue(k + 1, 2)
    line = Geom2d_BSplineCurve(poles, knots, multiplicities, 1)
    builder.UpdateEdge(use.edge, line, face, BRep_Tool.Tolerance_s(use.edge))


# ---------------------------------------------------------------- distances


def _curve_distance(old: Any, new: Any, first: float, last: float, both_ways: bool) -> float:
    """The largest sampled distance from the ``new`` curve to the ``old`` one over [first, last] (projections), and
    from the old to the new one too when ``both_ways``."""

    worst = 0.0
    directions = ((new, old), (old, new)) if both_ways else ((new, old),)
    for t in np.linspace(first, last, _PCURVE_SAMPLES):
        for a, b in directions:
            point = a.Value(float(t))
            projector = GeomAPI_ProjectPointOnCurve(point, b)
            distance = projector.LowerDistance() if projector.NbPoints() else point.Distance(b.Value(float(t)))
            worst = max(worst, float(distance))
    return worst


def _surface_distance(old: Any, new: Any, bounds: tuple[float, float, float, float], same_parameter: bool, both_ways: bool) -> float:
    """The largest sampled distance from the ``new`` surface to the ``old`` one on the rectangle ``bounds`` (and from
    the old to the new one too when ``both_ways``; the same parameters compared when ``same_parameter``).

    Each point is projected by ``ShapeAnalysis_Surface.ValueOfUV`` (precision 1e-13, from the last point's
    parameters): the same distances as ``GeomAPI_ProjectPointOnSurf`` to 3e-12 mm on featuretype.STEP, 6.6x faster.
    """

    u0, u1, v0, v1 = bounds
    worst = 0.0
    onto = {id(new): ShapeAnalysis_Surface(old), id(old): ShapeAnalysis_Surface(new)}  # a point of one onto the other
    sources = (new, old) if both_ways else (new,)
    for u in np.linspace(u0, u1, _GRID):
        for v in np.linspace(v0, v1, _GRID):
            if same_parameter:
                worst = max(worst, float(old.Value(float(u), float(v)).Distance(new.Value(float(u), float(v)))))
                continue
            for a in sources:
                projector = onto[id(a)]
                projector.ValueOfUV(a.Value(float(u), float(v)), 1e-13)
                worst = max(worst, float(projector.Gap()))
    return worst


# ---------------------------------------------------------------- the shape


@dataclass
class _NewCurve:
    """An edge's new 3-D curve: the edge and location to update, the curve, whether it keeps the old parameter."""

    edge: Any
    location: Any
    geom: Any
    same_parameter: bool
    status: str
    arc: RationalBSpline | None = None  # a converted circle's or ellipse's unit arc: its parameter map
    rows: tuple[np.ndarray, np.ndarray] | None = None  # (homogeneous rows, flat knots) of geom, when known


@dataclass
class _Use:
    """One face's use of an edge: the edge as the face holds it, whether it is a seam there, its old pcurve(s)."""

    face: int
    edge: Any
    seam: bool
    first_pcurve: Any
    second_pcurve: Any
    gap: float = 0.0  # the distance between this pcurve and the 3-D curve before the conversion


def _named(face: int | None, what: str, convert: Callable[..., Any], *arguments: Any) -> Any:
    """``convert(*arguments)``, whose failure names the face it was converting (its index) and what of it."""
    try:
        return convert(*arguments)
    except Exception as exc:
        detail = f"{what} cannot be converted: {type(exc).__name__}: {exc}"
        raise ConversionError(f"face {face}: {detail}" if face is not None else detail, face, detail) from exc


def _face_label(original: Any, work: Any) -> Callable[[int | None], str]:
    """How a verification failure names face ``k``: its index and its surface's kind before and after."""

    def name(k: int | None) -> str:
        if k is None:
            return "the shape"
        return f"face {k} ({surface_kind(face_list(original)[k])} -> {surface_kind(face_list(work)[k])})"

    return name


@one_blas_thread
def to_nurbs(
    shape: Any, degree: int = DEFAULT_DEGREE, *, copy: bool = True, verify: bool = True, progress: Callable[[int, int], None] | None = None
) -> NurbsResult:
    r"""Every curve and surface of ``shape`` as an exact B-spline of ``degree`` (each direction), topology kept.

    Parameters
    ----------
    shape : TopoDS_Shape or build123d / CadQuery shape
        Any shape: solid, shell, compound, an assembly read from STEP.  Not modified (unless ``copy=False``).
    degree : int
        :data:`MIN_DEGREE` .. :data:`MAX_NURBS_DEGREE` (default 8: OpenCascade's own integrals of the result are
        right to ~1e-15, :mod:`rbcad.occ.representation`).
    copy : bool
        ``False`` replaces the geometry of ``shape`` itself (the STEP converter does so, keeping an XCAF document's
        names and colours, which point at its sub-shapes).
    verify : bool
        Check the result against the input (:func:`rbcad.occ.verify.verify`: valid if the input was, every face's
        area and volume span by span within 1e-9, no face lost) and raise if it fails; measure the distance between
        every converted curve and surface and its original (both ways, sampled), reported in
        :attr:`NurbsReport.max_distance`.  ``False`` skips both (0 is reported as the distance).
    progress : callable, optional
        Called as ``progress(done, total)`` over the faces and edges.

    Returns
    -------
    NurbsResult
        The new shape and its :class:`NurbsReport`.

    Raises
    ------
    ParameterRangeError
        ``degree`` is not an integer in [2, 12].
    ShapeError
        ``shape`` is not an OpenCascade shape, or is null.
    OpenCascadeError
        OpenCascade refused to copy or update the shape.
    ConversionError
        ``verify`` and the result fails its check: the message names the face and what changed.
    """
    import time

    from rbcad.occ.measure import box_size, occ_volume

    p = valid_degree("degree", degree)
    original = unwrap(shape)
    before = kind_counts(original)
    measured_before, occ_before = measures_with(original, lambda: occ_volume(original))
    gaps_before = pcurve_gap_lengths(original) if verify else None  # before ``copy=False`` changes it
    size = box_size(original)
    started = time.perf_counter()
    if copy:
        try:  # not BRepBuilderAPI_Copy: it gives every placed instance of a part its own copy (docs/opencascade.md §17)
            work = ShapeCustom.ScaleShape_s(original, 1.0)
        except Exception as exc:
            raise OpenCascadeError(f"copying the shape (ShapeCustom.ScaleShape by 1) failed: {type(exc).__name__}: {exc}") from exc
    else:
        work = original
    edges = [topods_edge(e) for e in distinct(work, TopAbs_EDGE)]
    faces = [topods_face(f) for f in distinct(work, TopAbs_FACE)]
    total = len(edges) + len(faces)
    edge_index = IndexedMapOfShape()
    for edge in edges:
        edge_index.Add(edge)
    try:
        # ---- surfaces, and every face's use of its edges (old pcurves read before anything changes)
        old_surfaces: list[tuple[Any, Any, tuple[float, float, float, float]]] = []
        new_surfaces: list[_Surface] = []
        uses: dict[int, list[_Use]] = {}
        for j, face in enumerate(faces):
            location = TopLoc_Location()
            surface = BRep_Tool.Surface_s(face, location)
            bounds = face_bounds(face)
            old_surfaces.append((surface, location, bounds))
            new_surfaces.append(_named(j, surface_kind(face), _convert_surface, surface, bounds, p))
            seen: set[int] = set()
            explorer = TopExp_Explorer(face, TopAbs_EDGE)
            while explorer.More():
                edge = topods_edge(explorer.Current())
                i = edge_index.FindIndex(edge.Located(TopLoc_Location())) - 1
                if i not in seen:
                    seen.add(i)
                    seam = bool(BRep_Tool.IsClosed_s(edge, face))
                    forward = topods_edge(edge.Oriented(TopAbs_FORWARD))
                    first, second = stored_pcurves(edge, face)  # as BRep_Builder stores them (docs/opencascade.md §22)
                    second = second if seam else None
                    uses.setdefault(i, []).append(_Use(j, forward, seam, first, second))
                explorer.Next()
            if progress is not None:
                progress(j + 1, total)
        measuring = time.perf_counter()
        for i, face_uses in uses.items():  # the input's own gaps between pcurves and 3-D curves (a measurement)
            if not BRep_Tool.Degenerated_s(edges[i]):
                for use in face_uses:
                    use.gap = pcurve_deviation(use.edge, faces[use.face])
        measured = time.perf_counter() - measuring
        # ---- curves: an isoline of a converted angular direction takes the new surface's isocurve
        new_curves: dict[int, _NewCurve] = {}
        old_curves: dict[int, tuple[Any, float, float]] = {}
        for i, edge in enumerate(edges):
            if BRep_Tool.Degenerated_s(edge):
                continue
            first, last = BRep_Tool.Range_s(edge)
            location = TopLoc_Location()
            curve = BRep_Tool.Curve_s(edge, location, 0.0, 0.0)
            if curve is None:
                continue
            old_curves[i] = (curve, first, last)
            made = None
            for use in uses.get(i, []):
                converted = new_surfaces[use.face]
                line = _iso_line(use.first_pcurve) if use.first_pcurve is not None else None
                if converted.status != "exact" or line is None or (converted.same_u, converted.same_v)[line[2]]:
                    continue
                if not _spans_the_face(line, first, last, old_surfaces[use.face][2]):
                    continue  # the new surface's parameter map fixes only the ends of the face's range: inside it, the
                    # isocurve would start and end elsewhere on the circle than the old edge (its pcurve is fitted)
                found = _isocurve(converted.geom, line, first, last)
                if found is None:
                    continue
                iso, iso_rows = found
                use_location = TopLoc_Location()
                BRep_Tool.Curve_s(use.edge, use_location, 0.0, 0.0)
                move = _transformation(use_location.Inverted().Multiplied(old_surfaces[use.face][1]))
                if move is not None:
                    iso.Transform(move)
                made = _NewCurve(use.edge, use_location, iso, False, "exact", rows=iso_rows if move is None else None)
                break
            if made is None:
                face_of_edge = uses[i][0].face if uses.get(i) else None
                converted_curve = _named(face_of_edge, "an edge's curve", _convert_curve, curve, first, last, p)
                made = _NewCurve(
                    edge,
                    location,
                    converted_curve.geom,
                    converted_curve.same_parameter,
                    converted_curve.status,
                    converted_curve.arc,
                    converted_curve.rows,
                )
            new_curves[i] = made
            if progress is not None:
                progress(len(faces) + i + 1, total)
        # ---- replace: surfaces, curves, then every pcurve
        builder = BRep_Builder()
        for j, face in enumerate(faces):
            if new_surfaces[j].status != "kept":
                builder.UpdateFace(face, new_surfaces[j].geom, old_surfaces[j][1], BRep_Tool.Tolerance_s(face))
        for made in new_curves.values():
            if made.status != "kept":
                builder.UpdateEdge(made.edge, made.geom, made.location, BRep_Tool.Tolerance_s(made.edge))
        fixer, remover = ShapeFix_Edge(), ShapeBuild_Edge()
        fit_errors: dict[tuple[int, int], float] = {}
        for i, face_uses in uses.items():
            degenerate = BRep_Tool.Degenerated_s(edges[i])
            changed = i in new_curves and new_curves[i].status != "kept" and not new_curves[i].same_parameter
            # UpdateEdge gives a degenerated edge's pcurve the range of its 3-D curve, and it has none: (-1e100, 1e100)
            # on an edge of a periodic surface (docs/opencascade.md §28); its own range is put back below
            ranges = [BRep_Tool.Range_s(use.edge, faces[use.face]) for use in face_uses] if degenerate else []
            for use in face_uses:
                face, converted = faces[use.face], new_surfaces[use.face]
                tolerance = BRep_Tool.Tolerance_s(use.edge)
                unchanged = (converted.same_u and converted.same_v) or converted.status == "kept"
                if unchanged and not changed and converted.planar is None:
                    if converted.status != "kept" and use.first_pcurve is not None:  # the same pcurve, keyed to the new surface
                        if use.seam:
                            builder.UpdateEdge(use.edge, use.first_pcurve, use.second_pcurve, face, tolerance)
                        else:
                            builder.UpdateEdge(use.edge, use.first_pcurve, face, tolerance)
                    continue  # the surface and the edge's parameter are as they were: so is the pcurve (exact or not)
                if converted.planar is not None and not degenerate and converted.status != "kept":
                    curve_location = TopLoc_Location()
                    curve = BRep_Tool.Curve_s(use.edge, curve_location, 0.0, 0.0)
                    to_plane = _transformation(old_surfaces[use.face][1].Inverted().Multiplied(curve_location))

                    if not isinstance(curve, Geom_BSplineCurve):  # a kept curve of another kind: cannot happen (all are B-splines)
                        raise OpenCascadeError(f"edge {i} has no B-spline curve after conversion ({type(curve).__name__})")
                    known = new_curves[i].rows if i in new_curves and new_curves[i].status != "kept" else None
                    builder.UpdateEdge(use.edge, _plane_pcurve(curve, to_plane, converted.planar, known), face, tolerance)
                    continue
                if use.first_pcurve is not None:  # the old pcurve, keyed to the new surface: kept if it still fits
                    if use.seam:
                        builder.UpdateEdge(use.edge, use.first_pcurve, use.second_pcurve, face, tolerance)
                    else:
                        builder.UpdateEdge(use.edge, use.first_pcurve, face, tolerance)
                if degenerate:
                    continue
                allowed = EXACT_TOLERANCE * max(size, 1e-300)
                if use.first_pcurve is None or pcurve_deviation(use.edge, face) > allowed:
                    fitted = None
                    if not use.seam and converted.invertible:
                        made = new_curves.get(i)
                        same = made is None or made.same_parameter or made.status == "kept"
                        old_parameter = _identity if same else (_angle_of(made.arc) if made is not None and made.arc is not None else None)
                        fitted = _fitted_pcurve(
                            use, converted, old_surfaces[use.face][0], old_surfaces[use.face][1], allowed, old_parameter
                        )
                    if fitted is not None:
                        builder.UpdateEdge(use.edge, fitted[0], face, tolerance)
                        fit_errors[(i, use.face)] = fitted[1]
                    else:
                        remover.RemovePCurve(use.edge, face)
                        fixer.FixAddPCurve(use.edge, face, use.seam)
                        if use.seam:
                            _keep_seam_order(builder, use, face, converted, tolerance)
                        else:
                            _nearest_copy(builder, use, face, converted, tolerance)
                        fit_errors[(i, use.face)] = math.nan
            for use, (first, last) in zip(face_uses, ranges):
                _map_pole_pcurve(builder, use, faces[use.face], new_surfaces[use.face], first, last)
                builder.Range(use.edge, faces[use.face], first, last)
        BRepTools.RemoveUnusedPCurves_s(work)
        # ---- measure every pcurve; an edge whose fitted pcurve exceeds its tolerance gets the tolerance raised (its
        # vertices too), never its 3-D curve changed (ShapeFix_Edge.FixSameParameter may re-approximate it)
        pcurves = exact_pcurves = 0
        largest_deviation = gap_before = 0.0
        by_face: dict[int, list[tuple[float, float]]] = {}
        for (i, j), error in fit_errors.items():  # part of the conversion: the tolerances must cover the new pcurves
            edge = next(use.edge for use in uses[i] if use.face == j)
            deviation = pcurve_deviation(edge, faces[j])
            if deviation > BRep_Tool.Tolerance_s(edge):
                raise_tolerance(edge, 1.5 * deviation)
            by_face.setdefault(j, []).append((deviation if math.isnan(error) else error, deviation))
        for face in faces:
            BRepTools.UpdateFaceUVPoints_s(face)
        seconds = time.perf_counter() - started - measured
        for i, face_uses in uses.items():  # measurements
            if BRep_Tool.Degenerated_s(edges[i]):
                continue
            for use in face_uses:
                face = faces[use.face]
                deviation = pcurve_deviation(use.edge, face)
                count = 2 if use.seam else 1
                pcurves += count
                if deviation <= max(EXACT_TOLERANCE * size, use.gap * (1 + 1e-6) + 1e-300):
                    exact_pcurves += count
                largest_deviation = max(largest_deviation, deviation)
                gap_before = max(gap_before, use.gap)
    except (OpenCascadeError, ShapeError, ConversionError):
        raise
    except Exception as exc:
        raise OpenCascadeError(f"converting the shape to NURBS failed: {type(exc).__name__}: {exc}") from exc
    distance = 0.0
    if verify:
        for j, converted in enumerate(new_surfaces):
            if converted.status != "kept":
                old, _, bounds = old_surfaces[j]
                same_parameter, both_ways = converted.same_u and converted.same_v, converted.status == "approximated"
                distance = max(distance, _surface_distance(old, converted.geom, bounds, same_parameter, both_ways))
        for i, (curve, first, last) in old_curves.items():
            if new_curves[i].status != "kept":
                new = BRep_Tool.Curve_s(edges[i], TopLoc_Location(), 0.0, 0.0)
                distance = max(distance, _curve_distance(curve, new, first, last, new_curves[i].status == "approximated"))
    statuses_e = [made.status for made in new_curves.values()]
    statuses_f = [s.status for s in new_surfaces]
    measured_after, occ_after = measures_with(work, lambda: occ_volume(work))
    if verify:
        # the input's own pcurves off its edges: the faces' measures before are known only to that (gap_slacks)
        area_slack, volume_slack = gap_slacks(gaps_before, work, measured_before) if gaps_before is not None else (0.0, 0.0)
        label = _face_label(original, work)
        verify_result(measured_before, work, name=label, area_slack=area_slack, volume_slack=volume_slack, got=measured_after)
    report = NurbsReport(
        degree=p,
        before=before,
        after=kind_counts(work),
        edges=len(new_curves),
        faces=len(faces),
        exact_edges=statuses_e.count("exact"),
        exact_faces=statuses_f.count("exact"),
        kept={"edges": statuses_e.count("kept"), "faces": statuses_f.count("kept")},
        approximated={"edges": statuses_e.count("approximated"), "faces": statuses_f.count("approximated")},
        max_distance=distance,
        relative_distance=distance / size if size > 0 else 0.0,
        pcurves=pcurves,
        exact_pcurves=exact_pcurves,
        pcurve_deviation=largest_deviation,
        pcurve_deviation_before=gap_before,
        fitted_faces=[
            FacePcurves(j, surface_kind(faces[j]), len(d), max(e for e, _ in d), max(g for _, g in d)) for j, d in sorted(by_face.items())
        ],
        size=size,
        valid_before=measured_before.valid,
        valid_after=measured_after.valid,
        occ_volume_before=occ_before,
        occ_volume_after=occ_after,
        volume_before=measured_before.volume,
        volume_after=measured_after.volume,
        area_before=measured_before.area,
        area_after=measured_after.area,
        seconds=seconds,
        kept_degree=_kept_degree(
            [c.geom for c in new_curves.values() if c.status == "kept"], [f.geom for f in new_surfaces if f.status == "kept"]
        ),
    )
    return NurbsResult(work, report, measured_after)


def _kept_degree(curves: list[Any], surfaces: list[Any]) -> int:
    """The highest degree of the B-spline curves and surfaces that were kept (0 for none)."""
    degrees = [c.Degree() for c in curves if hasattr(c, "Degree")]
    degrees += [max(f.UDegree(), f.VDegree()) for f in surfaces if hasattr(f, "UDegree")]
    return max(degrees, default=0)
