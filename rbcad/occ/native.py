r"""B-spline geometry that is exactly analytic, replaced by OpenCascade's native curves and surfaces.

:func:`to_native` takes any shape (solid, shell, compound, an assembly read from STEP) and returns a copy
in which

* every **B-spline edge** that :func:`rbcad.analysis.recognize.classify_circle` finds ``"exact"``
  (sampled fit *and* its independent Bernstein certificate, relative tolerance ``tol``) lies on a
  ``Geom_Circle`` with the fitted centre, normal and radius;
* every **rational B-spline edge** that :func:`rbcad.analysis.conics.classify_conic` finds an ellipse lies on a
  ``Geom_Ellipse`` with its centre, axes and semi-axes;
* every **B-spline edge whose poles are collinear** (within ``tol`` of its length, so the curve is on the
  segment: the convex-hull certificate) and project in order along it lies on a ``Geom_Line``;
* every **B-spline edge between a plane and a coaxial cylinder, cone, sphere or torus** (native already or
  after the conversion) that is no exact circle itself but lies within its own tolerance of the circle they meet
  in lies on that circle (:func:`_intersection_circle`: as1-oc-214.stp's 28 polynomial near-circle arcs; a
  boolean's approximated intersection curves): the faces then close up exactly;
* every **B-spline face, surface of extrusion or surface of revolution** that OpenCascade's
  ``GeomConvert_SurfToAnaSurf`` converts within ``tol`` × the face's size (it reads the basis curve of a swept
  surface) — and whose sampled distance to the converted surface is within that too (rbcad measures it
  itself) — lies on the plane, cylinder, cone, sphere or torus found.

Topology is kept: the same solids, faces, edges and vertices (the shape is copied with
``ShapeCustom.ScaleShape(shape, 1)``, which keeps the parts an assembly places several times shared —
``BRepBuilderAPI_Copy`` does not, ``docs/opencascade.md`` §17 — and its geometry is replaced in place with
``BRep_Builder``; a face a solid places twice, such as a prism's caps, gets a copy each, §23).  A new circle
starts at the edge's first vertex (its x axis points there) and turns along the edge, so the edge runs between
the same vertices in the same direction; a new ellipse runs from the first vertex's angle the same way; a new
line is parametrised by arc length from the first vertex.  The 3-D curves change their parametrisation, so the pcurves of every
replaced edge, and every pcurve on a replaced face, are rebuilt: old ones removed
(``ShapeBuild_Edge.RemovePCurve``, not ``ShapeFix_Edge.FixRemovePCurve``, which keeps good-looking ones, §19),
new ones projected as OpenCascade's own shape healing does (``ShapeFix_Edge.FixAddPCurve``:
``ShapeConstruct_ProjectCurveOnSurface``, which returns exact lines for the isoparametric boundaries of a
cylinder, cone, sphere or torus, and gives a seam its second pcurve one period away; on a plane OpenCascade
computes pcurves when asked and none is stored), pcurves shifted by whole periods until the wires close
(``ShapeFix_Wire.FixShifted``, ``FixSeam``), a degenerate edge's pcurve straight between the same ends of its
neighbours as before (§20), the orphans on the old surfaces dropped (``BRepTools.RemoveUnusedPCurves``, §18).
Every rebuilt pcurve is then measured against its 3-D curve (:attr:`NativeReport.pcurve_deviation`);
``ShapeFix_Edge.FixSameParameter`` is called only on an edge that exceeds its tolerance.  An analytic surface
whose normal points the other way than the B-spline's is reversed (``UReversed``), so every face keeps its
material side.

What is *not* replaced, so that nothing exact becomes approximate and topology stays:

* an edge whose faces are not all elementary afterwards (plane, cylinder, cone, sphere, torus): on a kept
  B-spline face, or an extrusion or revolution of the B-spline curve itself, its exact isoline pcurve would
  become a projected approximation (the disc caps of rbcad's NURBS cylinder keep their B-spline circles);
* a face with a degenerate edge whose new surface would be a plane, cylinder or torus (no singular point for
  that edge to sit on);
* a face whose conversion came out invalid (``BRepCheck_Analyzer`` on the face) when the input was valid: the
  conversion is redone with that face kept;
* polynomial B-spline arcs (no polynomial is a circle) that lie on no plane-and-revolution pair: only a loose
  ``tol`` certifies them;
* the disc caps of rbcad's cones and NURBS cylinders: a plane cannot hold their degenerate edge at the centre,
  and dropping it (and the seam that leads to it) would change the topology.

A pcurve projected on a curved face that is no isoline (an ellipse on a cylinder) is refitted to the exact
parameters of its edge where the projection strays (:func:`_fit_to_curve`, docs/opencascade.md §25); a face with
two seams (a torus) has their pcurve pairs ordered together (:func:`_order_seam_pcurves`).

OpenCascade has all the pieces (``ShapeCustom_Surface.ConvertToAnalytical``,
``GeomConvert_CurveToAnaCurve``, ``ShapeAnalysis_CanonicalRecognition``) but no whole-shape command:
``ShapeAnalysis_CanonicalRecognition`` only answers "is this face/shell/edge/wire a plane, cylinder,
..., circle" and returns the gp primitive, and ``ShapeCustom`` converts B-splines *to* analytic surfaces
nowhere (its modifications go the other way, or to revolutions).  A ``BRepTools_Modification`` written in
Python (not tried) would return handles and reals through C++ references (``NewCurve(E, C&, L&, Tol&)``),
which pybind11 callbacks cannot fill.  Curves are gated by rbcad's certificate, not by OpenCascade's
recognition.

The report (:class:`NativeReport`) gives, over the distinct edges and faces (each shared or instanced
sub-shape once), the count of each kind of curve and surface before and after, the largest displacement
(sampled distance from each replaced curve and surface to its replacement, mm, and relative to the model's
size), the validity before and after (``BRepCheck_Analyzer``) and OpenCascade's own volume before and
after (``BRepGProp.VolumeProperties``, what build123d's ``.volume`` and CadQuery's ``.Volume()`` report)
beside the volume and area integrated span by span (:mod:`rbcad.occ.integrals`), with which the result is checked
(:mod:`rbcad.occ.verify`) before it is returned.
"""

from __future__ import annotations

import itertools
import math
import time
from collections.abc import Collection
from dataclasses import asdict, dataclass, field, replace
from typing import Any, NamedTuple

import numpy as np
from OCP.Adaptor3d import Adaptor3d_CurveOnSurface
from OCP.BRep import BRep_Tool
from OCP.BRepLib import BRepLib_ValidateEdge
from OCP.Geom2dAdaptor import Geom2dAdaptor_Curve
from OCP.GeomAdaptor import GeomAdaptor_Curve, GeomAdaptor_Surface

from rbcad._threads import one_blas_thread
from rbcad._validate import relative_tolerance
from rbcad.analysis.recognize import classify_circle
from rbcad.constants import CHECK_TOLERANCE
from rbcad.errors import OpenCascadeError
from rbcad.occ._compat import IndexedMapOfShape, topods_edge, topods_face
from rbcad.occ.integrals import face_list
from rbcad.occ.shapes import distinct, is_valid, raise_tolerance, stored_pcurves, unwrap
from rbcad.occ.verify import GAP_SLACK_LIMIT, VERIFY_TOLERANCE, Measures, measures_with, verify

__all__ = [
    "to_native",
    "displacement_slack",
    "gap_slacks",
    "has_degenerate_edge",
    "pcurve_deviation",
    "surface_kind",
    "surface_replacement",
    "pcurve_gap_lengths",
    "NativeResult",
    "NativeReport",
    "kind_counts",
    "analytic_surface",
    "CURVE_KINDS",
    "SURFACE_KINDS",
    "MAX_TOLERANCE",
]

#: the largest relative tolerance :func:`to_native` accepts (above it, "exact" would mean a visible change).
MAX_TOLERANCE = 1e-3
#: the curve kinds counted in the report (``GeomAbs_CurveType``; trimmed curves by their basis).
CURVE_KINDS = ("line", "circle", "ellipse", "hyperbola", "parabola", "bezier_curve", "bspline_curve", "offset_curve", "other_curve")
#: the surface kinds counted in the report (``GeomAbs_SurfaceType``).
SURFACE_KINDS = (
    "plane",
    "cylinder",
    "cone",
    "sphere",
    "torus",
    "bezier_surface",
    "bspline_surface",
    "revolution",
    "extrusion",
    "offset_surface",
    "other_surface",
)
_SAMPLES_PER_SPAN = 32
_SURFACE_GRID = 9


@dataclass(frozen=True)
class NativeReport:
    """What :func:`to_native` did (lengths in model units, mm for shapes read from STEP).

    Attributes
    ----------
    before, after : dict
        Count of each kind in :data:`CURVE_KINDS` and :data:`SURFACE_KINDS` over the distinct edges
        (degenerate ones left out) and faces.
    curves_replaced, surfaces_replaced : int
        Distinct edges and faces whose geometry was replaced.
    curves_from_faces : int
        Of ``curves_replaced``, the B-spline edges that are no exact circle themselves (as1-oc-214.stp's polynomial
        near-circle arcs: no polynomial is a circle) but lie, within their own tolerance, on the circle in which their plane and coaxial cylinder, cone, sphere or torus
        meet, and now lie on it exactly (see :func:`_intersection_circle`).
    max_displacement : float
        The largest sampled distance from a replaced curve or surface to its replacement (0 if none).
    relative_displacement : float
        ``max_displacement`` / ``size``.
    size : float
        The model's size: the largest side of its bounding box.
    pcurve_deviation : float
        The largest sampled distance between a rebuilt pcurve (on its surface) and its edge's 3-D curve at the same
        parameter (23 points per pcurve, as ``BRepCheck`` samples).
    valid_before, valid_after : bool
        ``BRepCheck_Analyzer(shape).IsValid()``.
    occ_volume_before, occ_volume_after : float
        OpenCascade's own volume (``BRepGProp.VolumeProperties`` without eps).
    volume_before, volume_after, area_before, area_after : float
        Volume and area integrated span by span (:mod:`rbcad.occ.integrals`, ~1e-15).
    tolerance : float
        The relative tolerance ``tol`` the conversion used.
    seconds : float
        Wall-clock seconds of the conversion itself (recognition, updates, and the retries of faces left invalid),
        without the measures before and after.
    """

    before: dict[str, int]
    after: dict[str, int]
    curves_replaced: int
    surfaces_replaced: int
    max_displacement: float
    relative_displacement: float
    size: float
    valid_before: bool
    valid_after: bool
    occ_volume_before: float
    occ_volume_after: float
    volume_before: float
    volume_after: float
    pcurve_deviation: float = 0.0
    tolerance: float = field(default=CHECK_TOLERANCE)
    curves_from_faces: int = 0
    area_before: float = 0.0
    area_after: float = 0.0
    seconds: float = 0.0

    def as_dict(self) -> dict[str, Any]:
        """The report as a JSON-ready dict."""
        return asdict(self)


@dataclass(frozen=True)
class NativeResult:
    """The converted shape (a ``TopoDS_Shape``; the input itself when nothing was replaced), its report, and its faces'
    area and volume span by span (the check's)."""

    shape: Any
    report: NativeReport
    measures: Measures | None = None


def _curve_kind(edge: Any) -> str:
    from OCP.BRepAdaptor import BRepAdaptor_Curve
    from OCP.GeomAbs import GeomAbs_CurveType as T

    names = {
        T.GeomAbs_Line: "line",
        T.GeomAbs_Circle: "circle",
        T.GeomAbs_Ellipse: "ellipse",
        T.GeomAbs_Hyperbola: "hyperbola",
        T.GeomAbs_Parabola: "parabola",
        T.GeomAbs_BezierCurve: "bezier_curve",
        T.GeomAbs_BSplineCurve: "bspline_curve",
        T.GeomAbs_OffsetCurve: "offset_curve",
    }
    return names.get(BRepAdaptor_Curve(edge).GetType(), "other_curve")


def surface_kind(face: Any) -> str:
    from OCP.BRepAdaptor import BRepAdaptor_Surface
    from OCP.GeomAbs import GeomAbs_SurfaceType as T

    names = {
        T.GeomAbs_Plane: "plane",
        T.GeomAbs_Cylinder: "cylinder",
        T.GeomAbs_Cone: "cone",
        T.GeomAbs_Sphere: "sphere",
        T.GeomAbs_Torus: "torus",
        T.GeomAbs_BezierSurface: "bezier_surface",
        T.GeomAbs_BSplineSurface: "bspline_surface",
        T.GeomAbs_SurfaceOfRevolution: "revolution",
        T.GeomAbs_SurfaceOfExtrusion: "extrusion",
        T.GeomAbs_OffsetSurface: "offset_surface",
    }
    return names.get(BRepAdaptor_Surface(face, False).GetType(), "other_surface")


def kind_counts(shape: Any) -> dict[str, int]:
    """Count of each kind of :data:`CURVE_KINDS` and :data:`SURFACE_KINDS` over the distinct edges (not degenerate) and faces."""
    from OCP.TopAbs import TopAbs_EDGE, TopAbs_FACE

    shape = unwrap(shape)
    counts = dict.fromkeys(CURVE_KINDS + SURFACE_KINDS, 0)
    for edge in map(topods_edge, distinct(shape, TopAbs_EDGE)):
        if not BRep_Tool.Degenerated_s(edge):
            counts[_curve_kind(edge)] += 1
    for face in map(topods_face, distinct(shape, TopAbs_FACE)):
        counts[surface_kind(face)] += 1
    return counts


# ---------------------------------------------------------------- curves


class _Replacement(NamedTuple):
    """A native curve for an edge: the curve, the edge's new parameter range on it, and the largest sampled distance
    from the old curve to it (model units)."""

    curve: Any
    first: float
    last: float
    displacement: float


def _samples(spline: Any) -> np.ndarray:
    u = np.unique(np.concatenate([np.linspace(float(a), float(b), _SAMPLES_PER_SPAN + 1) for a, b in spline.bezier_intervals()]))
    return np.asarray(spline(u), dtype=float)


def _circle_along(points: np.ndarray, center: np.ndarray, normal: np.ndarray, radius: float, closed: bool) -> _Replacement | None:
    """The ``Geom_Circle`` (range from 0) of the circle (``center``, ``normal``, ``radius``) run along the
    sampled curve ``points``: it starts at the curve's start (its x axis points there, so parameter 0 is the first
    vertex) and turns the way the curve does; ``closed`` gives it the whole turn.  None when the curve does not turn
    monotonically about the normal (not a simple arc).  The displacement is the largest sampled distance to the circle."""
    from OCP.Geom import Geom_Circle
    from OCP.gp import gp_Ax2, gp_Dir, gp_Pnt

    start = points[0]
    x_axis = (start - center) - ((start - center) @ normal) * normal
    norm = float(np.linalg.norm(x_axis))
    if not norm > 0:
        return None
    x_axis /= norm
    rel = points - center
    height = rel @ normal
    planar = np.linalg.norm(rel - np.outer(height, normal), axis=1)
    displacement = float(np.max(np.hypot(planar - radius, height)))
    angles = np.unwrap(np.arctan2(rel @ np.cross(normal, x_axis), rel @ x_axis))
    if angles[-1] < angles[0]:
        normal = -normal
        angles = -angles
    if np.any(np.diff(angles) <= 0):  # not monotone about the normal: not a simple arc
        return None
    last = 2 * math.pi if closed else float(angles[-1])
    if not 0 < last <= 2 * math.pi * (1 + 1e-12):
        return None
    circle = Geom_Circle(gp_Ax2(gp_Pnt(*center), gp_Dir(*normal), gp_Dir(*x_axis)), radius)
    return _Replacement(circle, 0.0, min(last, 2 * math.pi), displacement)


def _native_circle(spline: Any, tol: float) -> _Replacement | None:
    """The ``Geom_Circle`` of an exact circle (:func:`rbcad.analysis.recognize.classify_circle`), else None."""
    fit = classify_circle(spline, tol)
    if fit.status != "exact" or fit.radius is None or fit.center is None or fit.normal is None:
        return None
    points = _samples(spline)
    radius = float(fit.radius)
    closed = float(np.linalg.norm(points[-1] - points[0])) <= max(tol * radius, 1e-12)
    return _circle_along(points, np.array(fit.center), np.array(fit.normal), radius, closed)


def _basis_surface(surface: Any) -> Any:
    """The surface a ``Geom_RectangularTrimmedSurface`` trims (any other surface itself)."""
    from OCP.Geom import Geom_RectangularTrimmedSurface

    while isinstance(surface, Geom_RectangularTrimmedSurface):
        surface = surface.BasisSurface()
    return surface


def _intersection_circle(edge: Any, surfaces: list[Any], tol: float) -> _Replacement | None:
    r"""The ``Geom_Circle`` of a B-spline edge between a plane and a cylinder, cone, sphere
    or torus whose axis is normal to it, where the edge's curve lies within the edge's own tolerance of the circle
    the two surfaces meet in; else None.

    A B-rep edge is wherever its faces meet, within its tolerance; its 3-D curve is one approximation of that.  When
    the faces are analytic and meet in a circle, the circle is the exact edge.  The plane :math:`n \cdot x = d`
    meets a surface of revolution about the axis :math:`(o, a)`, :math:`a \parallel n`, at the height
    :math:`h = (d - n \cdot o) / (n \cdot a)` along it, in the circle about :math:`o + h a` of radius :math:`r`
    (cylinder), :math:`r_0 + h \tan\alpha` (cone), :math:`\sqrt{R^2 - h^2}` (sphere) or
    :math:`R \pm \sqrt{r^2 - h^2}` (torus: the one nearer the curve).  as1-oc-214.stp's 28 polynomial near-circle
    arcs (5.2e-6 of their radius off, within their 2.6e-5 mm tolerance) become the circles their plane and native
    cylinder meet in, so the faces close up exactly.
    """
    from OCP.Geom import Geom_ConicalSurface, Geom_CylindricalSurface, Geom_Plane, Geom_SphericalSurface, Geom_ToroidalSurface
    from OCP.TopExp import TopExp

    from rbcad.occ.curves import spline_of_edge

    surfaces = [_basis_surface(s) for s in surfaces]  # a trimmed surface's position is its basis's (11752.stp)
    planes = [s for s in surfaces if isinstance(s, Geom_Plane)]
    turned = [s for s in surfaces if not isinstance(s, Geom_Plane)]
    if not all(isinstance(s, (Geom_CylindricalSurface, Geom_ConicalSurface, Geom_SphericalSurface, Geom_ToroidalSurface)) for s in turned):
        return None
    if not planes or not turned:
        return None
    normal = np.array(planes[0].Position().Direction().Coord())
    origin = np.array(planes[0].Location().Coord())
    for other in planes[1:]:  # coplanar faces on both sides
        if abs(abs(float(normal @ np.array(other.Position().Direction().Coord()))) - 1) > tol:
            return None
    spline = spline_of_edge(edge)
    if spline is None:
        return None
    points = _samples(spline)
    found: list[tuple[np.ndarray, float]] = []
    for surface in turned:
        axis = np.array(surface.Position().Direction().Coord())
        centre = np.array(surface.Position().Location().Coord())
        if not isinstance(surface, Geom_SphericalSurface) and float(np.linalg.norm(np.cross(axis, normal))) > tol:
            return None
        if isinstance(surface, Geom_SphericalSurface):
            axis = normal
        height = float((origin - centre) @ normal) / float(axis @ normal)
        at = centre + height * axis
        if isinstance(surface, Geom_CylindricalSurface):
            radii = [surface.Radius()]
        elif isinstance(surface, Geom_ConicalSurface):
            radii = [surface.RefRadius() + height * math.tan(surface.SemiAngle())]
        elif isinstance(surface, Geom_SphericalSurface):
            radii = [math.sqrt(max(surface.Radius() ** 2 - height**2, 0.0))]
        elif isinstance(surface, Geom_ToroidalSurface):
            half = math.sqrt(max(surface.MinorRadius() ** 2 - height**2, 0.0))
            radii = [surface.MajorRadius() + half, surface.MajorRadius() - half]
        else:
            return None
        spread = np.linalg.norm((points - at) - np.outer((points - at) @ normal, normal), axis=1)
        radius = min(radii, key=lambda r: float(np.max(np.abs(spread - r))))
        found.append((at, radius))
    at, radius = found[0]
    if not radius > 0 or any(np.linalg.norm(c - at) > tol * radius or abs(r - radius) > tol * radius for c, r in found[1:]):
        return None
    # the curve is within the edge's tolerance of the plane (height) and of the other surface (radially): then the
    # faces meet where the edge is, and the circle is the edge (at most sqrt(2) x the tolerance from the old curve).
    # 5 % over the tolerance is let through: a file sets it from BRepCheck's 23 samples, and between them the curve
    # strays a little farther (as1's two half-circles of radius 7.5: 2.856e-5 mm at 32 samples per span, tolerance 2.826e-5)
    rel = points - at
    height = np.abs(rel @ normal)
    radial = np.abs(np.linalg.norm(rel - np.outer(rel @ normal, normal), axis=1) - radius)
    allowed = min(1.05 * BRep_Tool.Tolerance_s(edge), MAX_TOLERANCE * radius)
    if float(np.max(height)) > allowed or float(np.max(radial)) > allowed:
        return None
    first_vertex, last_vertex = TopExp.FirstVertex_s(edge), TopExp.LastVertex_s(edge)
    return _circle_along(points, at, normal, radius, bool(first_vertex.IsSame(last_vertex)))


def _native_ellipse(spline: Any, tol: float) -> _Replacement | None:
    r"""The ``Geom_Ellipse`` of a rational B-spline that :func:`rbcad.analysis.conics.classify_conic` finds an
    ellipse (centre :math:`c`, unit axes :math:`X, Y`, semi-axes :math:`a \ge b`), else None.

    The edge runs over :math:`[\theta_0, \theta_0 + \Delta]` of :math:`E(\theta) = c + a\cos\theta\,X +
    b\sin\theta\,Y`, with :math:`\theta_0 = \operatorname{atan2}(y/b, x/a) \in [0, 2\pi)` at the first vertex and
    the normal :math:`X \times Y` turned so that :math:`\theta` grows along the edge (the same vertices, the same
    direction).  The displacement is the largest sampled :math:`|P - E(\theta(P))|` (an upper bound of the distance).
    """
    from OCP.Geom import Geom_Ellipse
    from OCP.gp import gp_Ax2, gp_Dir, gp_Pnt

    from rbcad.analysis.conics import classify_conic

    fit = classify_conic(spline, tol)
    if fit.kind != "ellipse" or fit.center is None or fit.axes is None or fit.semi_axes is None:
        return None
    center, major, minor = (np.array(v, dtype=float) for v in (fit.center, *fit.axes))
    a, b = (float(v) for v in fit.semi_axes)
    if not a >= b > 0:
        return None
    points = _samples(spline)
    rel = points - center
    angles = np.unwrap(np.arctan2((rel @ minor) / b, (rel @ major) / a))
    if angles[-1] < angles[0]:  # turn the other way about the normal: Y -> -Y
        minor, angles = -minor, -angles
    if np.any(np.diff(angles) <= 0):
        return None
    normal = np.cross(major, minor)
    on = np.outer(a * np.cos(angles), major) + np.outer(b * np.sin(angles), minor)
    displacement = float(np.max(np.linalg.norm(rel - on, axis=1)))
    first = float(angles[0] % (2 * math.pi))
    closed = float(np.linalg.norm(points[-1] - points[0])) <= max(tol * a, 1e-12)
    sweep = 2 * math.pi if closed else float(angles[-1] - angles[0])
    if not 0 < sweep <= 2 * math.pi * (1 + 1e-12):
        return None
    ellipse = Geom_Ellipse(gp_Ax2(gp_Pnt(*center), gp_Dir(*normal), gp_Dir(*major)), a, b)
    return _Replacement(ellipse, first, first + min(sweep, 2 * math.pi), displacement)


def _native_line(spline: Any, tol: float) -> _Replacement | None:
    """The ``Geom_Line`` (range 0 to the length) of a B-spline on a straight segment, else None."""
    from OCP.Geom import Geom_Line
    from OCP.gp import gp_Dir, gp_Pnt

    rows = np.asarray(spline.float_homogeneous, dtype=float)
    weights = rows[:, -1]
    if rows.shape[1] != 4 or np.any(weights <= 0):
        return None
    poles = rows[:, :3] / weights[:, None]
    points = _samples(spline)
    start, end = points[0], points[-1]
    length = float(np.linalg.norm(end - start))
    if not length > 0:
        return None
    direction = (end - start) / length
    along = (poles - start) @ direction
    off = float(np.max(np.linalg.norm(poles - start - np.outer(along, direction), axis=1)))
    if off > tol * length or np.any(np.diff(along) < -tol * length):  # poles off the line, or going back
        return None
    rel = points - start
    displacement = float(np.max(np.linalg.norm(rel - np.outer(rel @ direction, direction), axis=1)))
    return _Replacement(Geom_Line(gp_Pnt(*start), gp_Dir(*direction)), 0.0, length, displacement)


def _curve_replacement(edge: Any, tol: float) -> _Replacement | None:
    from OCP.Geom import Geom_BSplineCurve

    from rbcad.occ.curves import spline_of_edge

    if BRep_Tool.Degenerated_s(edge):
        return None
    geom = BRep_Tool.Curve_s(edge, 0.0, 0.0)
    if not isinstance(geom, Geom_BSplineCurve):
        return None
    spline = spline_of_edge(edge)
    if spline is None:
        return None
    found = _native_line(spline, tol)
    if found is None:  # a polynomial arc only within a loose tol: the certificate decides
        found = _native_circle(spline, tol)
    if found is None and geom.IsRational():  # no polynomial is an ellipse (classify_conic would say so, slower)
        found = _native_ellipse(spline, tol)
    return found


# ---------------------------------------------------------------- surfaces


def _plane_of_poles(surface: Any, allowed: float) -> Any:
    """The ``Geom_Plane`` through the poles of a B-spline surface when they all lie within ``allowed`` of one plane
    (then so does the surface: it is in their convex hull), else None."""
    from OCP.Geom import Geom_Plane
    from OCP.gp import gp_Dir, gp_Pnt

    poles = np.array([surface.Pole(i, j).Coord() for i in range(1, surface.NbUPoles() + 1) for j in range(1, surface.NbVPoles() + 1)])
    centre = poles.mean(axis=0)
    _, singular, vt = np.linalg.svd(poles - centre, full_matrices=False)
    if len(singular) < 3 or singular[1] <= 0:
        return None
    normal = vt[2]
    if float(np.max(np.abs((poles - centre) @ normal))) > allowed:
        return None
    return Geom_Plane(gp_Pnt(*centre), gp_Dir(*normal))


#: OpenCascade's own fit is asked within this share of the surface's size, as a first guess for rbcad's
_GUESS_TOLERANCE = 1e-4
_SAMPLES_PER_SPAN = 4
_MAX_SAMPLES = 48


def analytic_surface(surface: Any, allowed: float, bounds: tuple[float, float, float, float] | None = None) -> Any:
    """The plane, cylinder, cone, sphere or torus a B-spline ``surface`` is within ``allowed`` (model units) of, or None.

    Planes by their coplanar poles first (``GeomConvert_SurfToAnaSurf`` misses elevated planes, docs/opencascade.md
    §24).  Then ``GeomConvert_SurfToAnaSurf.ConvertToAnalytical(allowed)``; where it finds none (it misses surfaces
    within ``allowed``, docs/opencascade.md §31), the best-fitting cylinder, cone, sphere or torus
    (:func:`rbcad.analysis.surface_fit.fit_surface`, geometric least squares on points of the surface over
    ``bounds``, its whole domain when None) from first guesses by the same call within 1e-4 of the surface's size,
    unbounded and bounded to ``bounds``, and the algebraic sphere of the points: the first fit within ``allowed`` of
    every point, in its guess's frame (its handedness kept).  Shared with ``rbcad check``.
    """
    from OCP.Geom import Geom_BSplineSurface
    from OCP.GeomConvert import GeomConvert_SurfToAnaSurf

    from rbcad.analysis.surface_fit import fit_surface, sphere_guess

    found = _plane_of_poles(surface, allowed) if isinstance(surface, Geom_BSplineSurface) else None
    if found is not None:
        return found
    strict = GeomConvert_SurfToAnaSurf(surface).ConvertToAnalytical(allowed)
    box = bounds if bounds is not None else surface.Bounds()
    if strict is not None or not all(math.isfinite(b) for b in box):
        return strict
    points = _surface_samples(surface, box)
    loose = _GUESS_TOLERANCE * max(float(np.max(np.ptp(points, axis=0))), allowed)
    guesses = [GeomConvert_SurfToAnaSurf(surface).ConvertToAnalytical(loose)]
    guesses.append(GeomConvert_SurfToAnaSurf(surface).ConvertToAnalytical(loose, *box))
    frames = [(fit, guess) for guess in guesses if (fit := _as_fit(guess)) is not None]
    frames.append((sphere_guess(points), next((g for _, g in frames), None)))
    for guess, like in frames:
        fit = fit_surface(points, guess)
        if fit.deviation <= allowed:
            try:
                return _as_geom(fit, like)
            except Exception:  # OpenCascade refuses the fit (a cone's radius below 0): the next guess
                continue
    return None


def _surface_samples(surface: Any, bounds: tuple[float, float, float, float]) -> np.ndarray:
    """Points of ``surface`` on a grid over ``bounds``: 4 inside each knot span of a B-spline (at most 48 a direction),
    else 24 a direction."""
    from OCP.Geom import Geom_BSplineSurface

    u0, u1, v0, v1 = bounds
    if isinstance(surface, Geom_BSplineSurface):
        uk = [surface.UKnot(i) for i in range(1, surface.NbUKnots() + 1)]
        vk = [surface.VKnot(i) for i in range(1, surface.NbVKnots() + 1)]
        us, vs = _span_samples(uk, u0, u1), _span_samples(vk, v0, v1)
    else:
        us, vs = np.linspace(u0, u1, 24), np.linspace(v0, v1, 24)
    return np.array([surface.Value(float(u), float(v)).Coord() for u in us for v in vs])


def _span_samples(knots: list[float], low: float, high: float) -> np.ndarray:
    """Parameters inside each knot span within ``[low, high]`` and the ends (at most ``_MAX_SAMPLES``)."""
    breaks = np.unique(np.clip(np.r_[low, knots, high], low, high))
    inner = (np.arange(1, _SAMPLES_PER_SPAN + 1) / (_SAMPLES_PER_SPAN + 1))[None, :]
    values = np.unique(np.r_[breaks, (breaks[:-1, None] + np.diff(breaks)[:, None] * inner).ravel()])
    if len(values) > _MAX_SAMPLES:
        values = np.unique(np.r_[low, np.quantile(values, np.linspace(0, 1, _MAX_SAMPLES)), high])
    return values


def _as_fit(analytic: Any) -> Any:
    """An OpenCascade sphere, cylinder, cone or torus as a :class:`~rbcad.analysis.surface_fit.SurfaceFit` (else None)."""
    from OCP.Geom import Geom_ConicalSurface, Geom_CylindricalSurface, Geom_SphericalSurface, Geom_ToroidalSurface

    from rbcad.analysis.surface_fit import SurfaceFit

    if not isinstance(analytic, (Geom_ConicalSurface, Geom_CylindricalSurface, Geom_SphericalSurface, Geom_ToroidalSurface)):
        return None
    frame = analytic.Position()
    origin, axis = np.array(frame.Location().Coord()), np.array(frame.Direction().Coord())
    if isinstance(analytic, Geom_SphericalSurface):
        return SurfaceFit("sphere", origin, axis, analytic.Radius())
    if isinstance(analytic, Geom_CylindricalSurface):
        return SurfaceFit("cylinder", origin, axis, analytic.Radius())
    if isinstance(analytic, Geom_ConicalSurface):
        return SurfaceFit("cone", origin, axis, analytic.RefRadius(), angle=analytic.SemiAngle())
    return SurfaceFit("torus", origin, axis, analytic.MinorRadius(), major=analytic.MajorRadius())


def _as_geom(fit: Any, like: Any) -> Any:
    """The OpenCascade surface of ``fit``, in the frame of the surface ``like`` (its x direction turned square to the
    fitted axis, its handedness kept; any frame when None)."""
    from OCP.Geom import Geom_ConicalSurface, Geom_CylindricalSurface, Geom_SphericalSurface, Geom_ToroidalSurface
    from OCP.gp import gp_Ax3, gp_Dir, gp_Pnt

    axis = np.asarray(fit.axis, dtype=float)
    hint = np.array(like.Position().XDirection().Coord()) if like is not None else np.eye(3)[int(np.argmin(np.abs(axis)))]
    xdir = hint - (hint @ axis) * axis
    if np.linalg.norm(xdir) < 1e-6:
        xdir = np.eye(3)[int(np.argmin(np.abs(axis)))] - axis * axis[int(np.argmin(np.abs(axis)))]
    frame = gp_Ax3(gp_Pnt(*fit.origin), gp_Dir(*axis), gp_Dir(*xdir))
    if like is not None and not like.Position().Direct():
        frame.YReverse()
    if fit.kind == "sphere":
        return Geom_SphericalSurface(frame, fit.radius)
    if fit.kind == "cylinder":
        return Geom_CylindricalSurface(frame, fit.radius)
    if fit.kind == "cone":
        return Geom_ConicalSurface(frame, fit.angle, fit.radius)
    return Geom_ToroidalSurface(frame, fit.major, fit.radius)


def surface_replacement(face: Any, tol: float) -> tuple[Any, float] | None:
    """``(analytic Geom_Surface with the face's normal, displacement)`` for a B-spline face, else None."""
    from OCP.BRepTools import BRepTools
    from OCP.Geom import Geom_BSplineSurface, Geom_ElementarySurface, Geom_SweptSurface
    from OCP.GeomAPI import GeomAPI_ProjectPointOnSurf
    from OCP.gp import gp_Pnt, gp_Vec

    from rbcad.analysis.surface_fit import distances
    from rbcad.occ.measure import box_size

    surface = BRep_Tool.Surface_s(face)
    if not isinstance(surface, (Geom_BSplineSurface, Geom_SweptSurface)):
        return None
    allowed = tol * max(box_size(face), 1e-300)
    analytic = analytic_surface(surface, allowed, tuple(float(b) for b in BRepTools.UVBounds_s(face)))  # type: ignore[arg-type]
    if analytic is None or not isinstance(analytic, Geom_ElementarySurface):
        return None
    u0, u1, v0, v1 = BRepTools.UVBounds_s(face)
    analytic = _in_own_parameters(analytic, surface, (u0, u1, v0, v1), allowed)
    displacement = 0.0
    point, du, dv = gp_Pnt(), gp_Vec(), gp_Vec()
    agree = 0.0
    for u in np.linspace(u0, u1, _SURFACE_GRID):
        for v in np.linspace(v0, v1, _SURFACE_GRID):
            surface.D1(float(u), float(v), point, du, dv)
            projector = GeomAPI_ProjectPointOnSurf(point, analytic)
            if projector.NbPoints() == 0:  # a spindle torus near its axis (trj5_s1-in-214.stp): rbcad's own distance
                fit = _as_fit(analytic)
                if fit is None:
                    return None
                displacement = max(displacement, float(abs(distances(fit, np.array([point.Coord()]))[0])))
                continue
            displacement = max(displacement, float(projector.LowerDistance()))
            normal = du.Crossed(dv)
            if normal.Magnitude() > 0:
                a, b = projector.LowerDistanceParameters()
                other_point, other_du, other_dv = gp_Pnt(), gp_Vec(), gp_Vec()
                analytic.D1(a, b, other_point, other_du, other_dv)
                agree += (
                    normal.Normalized().Dot(other_du.Crossed(other_dv).Normalized()) if other_du.Crossed(other_dv).Magnitude() > 0 else 0
                )
    if displacement > allowed or agree == 0:
        return None
    if agree < 0:  # the analytic surface's normal points the other way: the face would turn inside out
        analytic = _turned(analytic)
    return analytic, displacement


def _in_own_parameters(analytic: Any, surface: Any, bounds: tuple[float, float, float, float], allowed: float) -> Any:
    r"""A plane found for ``surface`` in the frame of ``surface``'s own parameters where these are a plane's,
    :math:`S(u, v) = O + u\,X + v\,Y` with :math:`X, Y` orthonormal (within ``allowed`` over ``bounds``); else
    ``analytic`` as it is.

    A face's pcurves then stay what they were: rbcad's NURBS copy of a plane keeps the plane's parameters, so the
    round trip gives the file's plane back.  In another frame, a wire that does not close in (u, v) — a KiCad switch
    (Copal_CS-4-13Nx.stp) has a 4.2e-7 mm gap — has an area that depends on where (u, v) start (there: 1.5e-7 of the
    face's area).
    """
    from OCP.Geom import Geom_Plane
    from OCP.gp import gp_Ax3, gp_Dir, gp_Pnt, gp_Vec

    if not isinstance(analytic, Geom_Plane):
        return analytic
    u0, u1, v0, v1 = bounds
    middle, du, dv = gp_Pnt(), gp_Vec(), gp_Vec()
    uc, vc = 0.5 * (u0 + u1), 0.5 * (v0 + v1)
    surface.D1(uc, vc, middle, du, dv)
    x, y, centre = np.array(du.Coord()), np.array(dv.Coord()), np.array(middle.Coord())
    if abs(np.linalg.norm(x) - 1) > 1e-12 or abs(np.linalg.norm(y) - 1) > 1e-12 or abs(x @ y) > 1e-12:
        return analytic
    for u in np.linspace(u0, u1, _SURFACE_GRID):
        for v in np.linspace(v0, v1, _SURFACE_GRID):
            if np.linalg.norm(np.array(surface.Value(float(u), float(v)).Coord()) - centre - (u - uc) * x - (v - vc) * y) > allowed:
                return analytic
    origin = centre - uc * x - vc * y
    return Geom_Plane(gp_Ax3(gp_Pnt(*origin), gp_Dir(*np.cross(x, y)), gp_Dir(*x)))


def _turned(surface: Any) -> Any:
    """``surface`` with its normal turned: a plane in the right-handed frame of its x direction and the opposite
    normal (STEP's axis placement holds right-handed frames only: a left-handed plane is written turned, docs
    §36); any other surface by reversing u (a left-handed frame, which the file check of ``rbcad convert`` refuses)."""
    from OCP.Geom import Geom_Plane
    from OCP.gp import gp_Ax3, gp_Dir

    if isinstance(surface, Geom_Plane):
        frame = surface.Position()
        x, y = np.array(frame.XDirection().Coord()), np.array(frame.YDirection().Coord())
        return Geom_Plane(gp_Ax3(frame.Location(), gp_Dir(*(-np.cross(x, y))), frame.XDirection()))
    return surface.UReversed()


def has_degenerate_edge(face: Any) -> bool:
    from OCP.TopAbs import TopAbs_EDGE
    from OCP.TopExp import TopExp_Explorer

    explorer = TopExp_Explorer(face, TopAbs_EDGE)
    while explorer.More():
        if BRep_Tool.Degenerated_s(topods_edge(explorer.Current())):
            return True
        explorer.Next()
    return False


def _is_singular(surface: Any) -> bool:
    """A sphere or a cone: surfaces with poles or an apex, where a face may have a degenerate edge."""
    from OCP.Geom import Geom_ConicalSurface, Geom_SphericalSurface

    return isinstance(surface, (Geom_SphericalSurface, Geom_ConicalSurface))


def _pcurve_ends(face: Any) -> list[tuple[Any, Any, Any]]:
    """``(oriented edge, first point, last point)`` of every pcurve of ``face`` (both of a seam), in parameter order."""
    from OCP.BRepAdaptor import BRepAdaptor_Curve2d
    from OCP.TopAbs import TopAbs_EDGE
    from OCP.TopExp import TopExp_Explorer

    out = []
    explorer = TopExp_Explorer(face, TopAbs_EDGE)
    while explorer.More():
        edge = topods_edge(explorer.Current())
        if BRep_Tool.CurveOnSurface_s(edge, face, 0.0, 0.0) is None:  # BRepAdaptor_Curve2d would crash the process
            out.append((edge, None, None))
        else:
            curve = BRepAdaptor_Curve2d(edge, face)
            out.append((edge, curve.Value(curve.FirstParameter()), curve.Value(curve.LastParameter())))
        explorer.Next()
    return out


def _degenerate_links(face: Any) -> list[tuple[Any, tuple[int, int], tuple[int, int]]]:
    """For each degenerate edge of ``face``: which pcurve end (index in :func:`_pcurve_ends`, 1 first / 2 last) its
    pcurve starts at and which it ends at, in the face's parameter plane as it is now."""

    ends = _pcurve_ends(face)
    links = []
    for k, (edge, first, last) in enumerate(ends):
        if not BRep_Tool.Degenerated_s(edge) or first is None or last is None:
            continue
        found = []
        for point in (first, last):
            matches = [
                (i, which)
                for i, entry in enumerate(ends)
                if i != k and not BRep_Tool.Degenerated_s(entry[0]) and entry[1] is not None
                for which in (1, 2)
                if entry[which].Distance(point) <= 1e-9
            ]
            found.append(matches[0] if matches else None)
        if found[0] is not None and found[1] is not None:
            links.append((edge, found[0], found[1]))
    return links


def _degenerate_pcurves(builder: Any, face: Any, links: list[tuple[Any, tuple[int, int], tuple[int, int]]]) -> bool:
    """Give each degenerate edge of ``face`` (it has no 3-D curve to project) the straight pcurve between the same
    ends of its neighbours' pcurves as before (``links`` from :func:`_degenerate_links` on the old surface).
    False when a degenerate edge could not be linked."""
    from OCP.Geom2d import Geom2d_Line
    from OCP.gp import gp_Dir2d, gp_Pnt2d

    ends = _pcurve_ends(face)
    degenerate = sum(1 for edge, _, _ in ends if BRep_Tool.Degenerated_s(edge))
    if degenerate != len(links):
        return False
    for edge, (i, a), (k, b) in links:
        start, end = ends[i][a], ends[k][b]
        if start is None or end is None:
            return False
        length = start.Distance(end)
        if not length > 0:
            return False
        line = Geom2d_Line(gp_Pnt2d(start.X(), start.Y()), gp_Dir2d(end.X() - start.X(), end.Y() - start.Y()))
        builder.UpdateEdge(edge, line, face, BRep_Tool.Tolerance_s(edge))
        builder.Range(edge, 0.0, length)
    return True


def _is_elementary_face(face: Any) -> bool:
    return surface_kind(face) in ("plane", "cylinder", "cone", "sphere", "torus")


def pcurve_deviation(edge: Any, face: Any, samples: int = 23) -> float:
    """The largest distance between ``edge``'s 3-D curve and its pcurves on ``face`` (both of a seam), at the same
    parameters: ``samples`` evenly spaced, as ``BRepCheck`` samples (``BRepLib_ValidateEdge``, OpenCascade's own
    check, in C++: 7x faster than sampling from Python, the same distances to 1e-14 mm on featuretype.STEP)."""
    curve = BRep_Tool.Curve_s(edge, 0.0, 0.0)
    if curve is None:
        return math.inf
    first, last = BRep_Tool.Range_s(edge)
    reference = GeomAdaptor_Curve(curve, first, last)
    surface = GeomAdaptor_Surface(BRep_Tool.Surface_s(face))
    worst = 0.0
    for oriented in (edge, edge.Reversed()) if BRep_Tool.IsClosed_s(edge, face) else (edge,):  # a seam has two
        pcurve = BRep_Tool.CurveOnSurface_s(topods_edge(oriented), face, 0.0, 0.0)
        if pcurve is None:
            return math.inf
        check = BRepLib_ValidateEdge(reference, Adaptor3d_CurveOnSurface(Geom2dAdaptor_Curve(pcurve, first, last), surface), True)
        check.SetControlPointsNumber(samples - 1)
        check.Process()
        if not check.IsDone():
            return math.inf
        worst = max(worst, float(check.GetMaxDistance()))
    return worst


def pcurve_gap_lengths(shape: Any, only: Collection[int] | None = None) -> np.ndarray:
    r""":math:`\sum_e g_e L_e` for every placed face of ``shape`` (``face_list`` order): each edge's pcurve distance
    from its 3-D curve (both of a seam) times its length (each distinct face measured once; with ``only``, those
    faces' indices, the others 0)."""
    from OCP.TopAbs import TopAbs_EDGE
    from OCP.TopExp import TopExp_Explorer
    from OCP.TopLoc import TopLoc_Location

    from rbcad.occ._compat import IndexedMapOfShape, topods_edge
    from rbcad.occ.integrals import face_list
    from rbcad.occ.measure import occ_length

    known: dict[int, float] = {}
    index = IndexedMapOfShape()
    sums = []
    for number, face in enumerate(face_list(shape)):
        if only is not None and number not in only:
            sums.append(0.0)
            continue
        k = index.Add(face.Located(TopLoc_Location()))
        if k not in known:
            total = 0.0
            explorer = TopExp_Explorer(face, TopAbs_EDGE)
            while explorer.More():
                edge = topods_edge(explorer.Current())
                if not BRep_Tool.Degenerated_s(edge):
                    total += pcurve_deviation(edge, face, _gap_samples(edge, face)) * occ_length(edge)
                explorer.Next()
            known[k] = total
        sums.append(known[k])
    return np.array(sums)


def _gap_samples(edge: Any, face: Any) -> int:
    """How many points measure an input's pcurve gap: 8 a knot span of its 3-D curve and of its pcurve, at least 23
    (BRepCheck's count), at most 4097.  A pcurve that interpolates its circle at evenly spaced parameters meets it at
    BRepCheck's 23 points (trj3_s1-md-214.stp: 2.2e-13 mm there, 3.2e-3 mm between them)."""
    spans = 0
    curve = BRep_Tool.Curve_s(edge, 0.0, 0.0)
    pcurve = BRep_Tool.CurveOnSurface_s(edge, face, 0.0, 0.0)
    for geom in (curve, pcurve):
        while hasattr(geom, "BasisCurve"):  # trimmed, offset
            geom = geom.BasisCurve()
        if hasattr(geom, "NbKnots"):
            spans += geom.NbKnots() - 1
    return int(min(max(23, 8 * spans), 4097))


def gap_slacks(gap_lengths: np.ndarray, shape: Any, before: Measures) -> tuple[np.ndarray, np.ndarray]:
    r"""``verify``'s (area, volume) slacks, one per placed face of ``shape``, for an input whose pcurves lie off its
    edges by :math:`g_e` (``gap_lengths``: :func:`pcurve_gap_lengths` of the input, :math:`\sum_e g_e L_e` per face).

    A face is integrated over the domain its pcurves bound; a pcurve :math:`g` off its 3-D curve of length :math:`L`
    bounds a domain whose image differs from the 3-D curves' by a strip of area at most :math:`g L`: the input's
    measures are known only to that.  A conversion that rebuilds such a pcurve on its 3-D curve (or a reader that
    does: docs/opencascade.md §35) may move the face's area by its :math:`\sum_e g_e L_e` and its contribution
    :math:`\iint z\,n_z\,dA` by :math:`\max |z|` (over ``shape``) times that.  The conversion's own error (a
    pcurve it fits) is not allowed for: that is held to the tolerance.  Nor is a file's sloppiness beyond
    :data:`~rbcad.occ.verify.GAP_SLACK_LIMIT`: no face is allowed more than that share of ``before``'s (the input's
    :class:`~rbcad.occ.verify.Measures`) area and volume scale (bm2_ec_exhaust-A.stp, its edges up to 3.7 mm off its
    faces, would otherwise pass a volume 3.4e-3 off)."""
    from OCP.Bnd import Bnd_Box
    from OCP.BRepBndLib import BRepBndLib

    box = Bnd_Box()
    BRepBndLib.Add_s(shape, box)
    height = 0.0 if box.IsVoid() else max(abs(box.CornerMin().Z()), abs(box.CornerMax().Z()))
    area, volume = gap_lengths, gap_lengths * height
    return np.minimum(area, GAP_SLACK_LIMIT * before.area), np.minimum(volume, GAP_SLACK_LIMIT * before.volume_scale)


def _fix_periodic_pcurves(face: Any) -> None:
    """Shift each pcurve of ``face`` by whole periods so that its wires close in the parameter plane, and give each
    seam its two pcurves in the order of the wire (``ShapeFix_Wire.FixShifted`` and ``FixSeam``; both change pcurves
    in place, never edges or wires)."""
    from OCP.ShapeFix import ShapeFix_Wire
    from OCP.TopAbs import TopAbs_WIRE
    from OCP.TopExp import TopExp_Explorer

    from rbcad.occ._compat import topods_wire

    explorer = TopExp_Explorer(face, TopAbs_WIRE)
    while explorer.More():
        fixer = ShapeFix_Wire(topods_wire(explorer.Current()), face, 1e-7)
        fixer.FixShifted()
        for k in range(1, fixer.NbEdges() + 1):
            fixer.FixSeam(k)
        explorer.Next()


def _replaced(edge: Any, edge_index: Any, curve_new: dict[int, Any]) -> bool:
    from OCP.TopLoc import TopLoc_Location

    return edge_index.FindIndex(edge.Located(TopLoc_Location())) - 1 in curve_new


def _keeps_boundary(edge: Any, edge_index: Any, curve_new: dict[int, _Replacement], gap: float, trigger: float) -> bool:
    """True when ``edge``'s new pcurve on a face with a new surface should follow the face's old boundary: the edge
    keeps its curve, or its new curve is the old one (moved no more than ``trigger``) while the old pcurve lay farther
    from it (``gap``) than both ``trigger`` and OpenCascade's confusion distance (``Precision::Confusion``, 1e-7 mm) —
    the file's own boundary, which its tolerance was raised to cover and which the curve's projection would move.

    Copal_CS-4-13Nx.stp (a KiCad switch) converted to degree 5 and back: two ellipse edges 5.9e-4 mm from their
    pcurves on a cylinder's face of 0.088 mm² (their tolerance 5.9e-4); refitted to the ellipses, the face's area moved
    by 2.2e-3.  A pcurve within 1e-7 mm (a boolean's approximation of an ellipse on a cylinder, 6.8e-8 mm) and a curve
    that did move (a boolean's intersection, now the circle its faces meet in) take the exact curve's pcurve.
    """
    from OCP.Precision import Precision
    from OCP.TopLoc import TopLoc_Location

    replacement = curve_new.get(edge_index.FindIndex(edge.Located(TopLoc_Location())) - 1)
    return replacement is None or (gap > max(trigger, Precision.Confusion_s()) and replacement.displacement <= trigger)


class _Boundary(NamedTuple):
    """An edge's boundary on a face as it was before any change: its pcurve, the face's surface (in the face's frame),
    the edge's range, and its 3-D curve when that is replaced (its parameters then change; None when it is kept)."""

    pcurve: Any
    surface: Any
    first: float
    last: float
    curve: Any


def _old_boundary(face: Any, edge: Any, replaced: bool) -> _Boundary | None:
    """The :class:`_Boundary` of ``edge`` on ``face``, read before any change (``replaced``: its curve will be)."""
    pcurve = stored_pcurves(edge, face)[0]
    if pcurve is None:
        return None
    first, last = BRep_Tool.Range_s(edge)
    curve = BRep_Tool.Curve_s(edge, 0.0, 0.0) if replaced else None
    return _Boundary(pcurve, BRep_Tool.Surface_s(face), float(first), float(last), curve)


def _parameter_map(source: Any, span: tuple[float, float], target: Any, onto: tuple[float, float]) -> Any:
    """``f(ts)``: the parameters on ``target`` (over ``onto``) of the points ``source(ts)`` (``source`` over ``span``),
    each the local extremum (``Extrema_LocateExtPC``) nearest the parameter that maps ``span`` linearly onto ``onto``:
    two parametrizations of one curve (a B-spline edge and the ellipse that replaces it) run the same way."""
    from OCP.Extrema import Extrema_LocateExtPC
    from OCP.GeomAdaptor import GeomAdaptor_Curve

    adaptor = GeomAdaptor_Curve(target, onto[0], onto[1])
    scale = (onto[1] - onto[0]) / (span[1] - span[0])

    def parameters(ts: np.ndarray) -> np.ndarray:
        out = np.empty(len(ts))
        for k, t in enumerate(ts):
            guess = onto[0] + (float(t) - span[0]) * scale
            if math.isclose(t, span[0]) or math.isclose(t, span[1]):
                out[k] = guess  # the ends map to the ends
                continue
            found = Extrema_LocateExtPC(source.Value(float(t)), adaptor, guess, 1e-15)
            out[k] = found.Point().Parameter() if found.IsDone() else guess
        return out

    return parameters


def _at_poles(surface: Any, uv: np.ndarray) -> np.ndarray:
    """``(len(uv), 2)`` booleans: where ``surface``'s u (column 0) or v (1) derivative is below 1e-7 of its largest
    over ``uv`` — at a cone's apex or a sphere's pole, one point for every u, or as near as a fitted surface puts it
    (PRO7071.stp: 7.6e-8 mm from the file's vertex along a cone of radius 50, the derivative 1.2e-9 of the largest):
    there a projection's u is anything."""
    from OCP.gp import gp_Pnt, gp_Vec

    point, du, dv = gp_Pnt(), gp_Vec(), gp_Vec()
    speeds = np.empty((len(uv), 2))
    for k, (u, v) in enumerate(uv):
        surface.D1(float(u), float(v), point, du, dv)
        speeds[k] = du.Magnitude(), dv.Magnitude()
    return speeds <= 1e-7 * speeds.max(axis=0)


def _settled_at_poles(surface: Any, uv: np.ndarray) -> np.ndarray:
    """``uv`` (points of a pcurve on ``surface``), each point at a pole (:func:`_at_poles`) given the u (v) of the
    nearest point that is not: the pcurve runs straight into the pole.

    The projection of a cone's apex has any u (``FixAddPCurve`` gave 0): a generatrix of a half cone over u in
    [pi/2, 3 pi/2] ran from (0, 0) to (pi/2, 3) and the face's area moved by 1.5e-4 (PRO7071.stp, OpenCascade's test
    data, converted to degree 5 and back).
    """
    still = _at_poles(surface, uv)
    out = uv.copy()
    for axis in (0, 1):
        if still[:, axis].any() and not still[:, axis].all():
            moving = np.flatnonzero(~still[:, axis])
            for k in np.flatnonzero(still[:, axis]):
                out[k, axis] = uv[moving[np.argmin(np.abs(moving - k))], axis]
    return out


def _same_parameters(ts: np.ndarray) -> np.ndarray:
    """``ts`` as they are: an edge that keeps its curve keeps its parameters."""
    return np.asarray(ts, dtype=float)


def _fit_to_old_boundary(builder: Any, face: Any, edge: Any, boundary: _Boundary, trigger: float, allowed: float) -> None:
    """Replace the projected pcurve of an edge on a face with a new surface by one fitted to the old boundary.

    The old boundary :math:`S_{old}(c_{old}(s))` lies on the new surface within the conversion's tolerance; its
    parameters there (``ShapeAnalysis_Surface.NextValueOfUV``, continued from the projected pcurve's start so the
    same turn of a periodic surface is kept) are fitted by :func:`rbcad.occ.nurbs.fit_pcurve`, C0 at the old pcurve's
    knots and where it crosses the old surface's knot lines — when the projection strays more than ``trigger`` (the
    conversion's tolerance) from that boundary.  Where the edge's curve was replaced, the old parameter :math:`s` of
    the edge's new parameter :math:`t` is that of the point of the old curve at the new one's :math:`C(t)`
    (:func:`_parameter_map`).  The fitted pcurve is kept only when it is within ``allowed`` of the boundary: then the
    face's domain — and its area and volume — are the old ones, even where the file's 3-D curve is off the face (as1's
    near-circle arcs, the screw's B-spline edges, a KiCad switch's ellipses).
    """
    from OCP.Geom import Geom_BSplineSurface
    from OCP.gp import gp_Pnt2d
    from OCP.ShapeAnalysis import ShapeAnalysis_Surface

    from rbcad.occ.integrals import pcurve_knots, pcurve_values, smooth_pieces
    from rbcad.occ.nurbs import clean_breaks, fit_pcurve

    pcurve, old_surface = boundary.pcurve, boundary.surface
    new_surface = BRep_Tool.Surface_s(face)
    current = stored_pcurves(edge, face)[0]
    curve = BRep_Tool.Curve_s(edge, 0.0, 0.0)
    if current is None or curve is None:
        return
    first, last = (float(t) for t in BRep_Tool.Range_s(edge))
    old_span = (boundary.first, boundary.last)
    if boundary.curve is None:
        to_old = to_new = _same_parameters
    else:
        to_old = _parameter_map(curve, (first, last), boundary.curve, old_span)
        to_new = _parameter_map(boundary.curve, old_span, curve, (first, last))
    analysis = ShapeAnalysis_Surface(new_surface)
    periods = (new_surface.UPeriod() if new_surface.IsUPeriodic() else 0.0, new_surface.VPeriod() if new_surface.IsVPeriodic() else 0.0)

    def target(ts: np.ndarray) -> np.ndarray:
        previous = current.Value(float(ts[0]))
        out = np.empty((len(ts), 2))
        for k, s in enumerate(to_old(ts)):
            uv = pcurve.Value(float(s))
            found = analysis.NextValueOfUV(previous, old_surface.Value(uv.X(), uv.Y()), 1e-15, -1.0)
            u, v = found.X(), found.Y()
            if periods[0]:
                u += round((previous.X() - u) / periods[0]) * periods[0]
            if periods[1]:
                v += round((previous.Y() - v) / periods[1]) * periods[1]
            previous = gp_Pnt2d(u, v)
            out[k] = u, v
        return out

    lines: tuple[Any, Any] = (np.array([]), np.array([]))
    if isinstance(old_surface, Geom_BSplineSurface):
        lines = (
            np.array([old_surface.UKnot(i) for i in range(2, old_surface.NbUKnots())]),
            np.array([old_surface.VKnot(i) for i in range(2, old_surface.NbVKnots())]),
        )

    # C0 where the old pcurve crosses a knot line of the old surface (its parametrisation may kink there) and at the
    # old pcurve's own knots where it is at most C1; elsewhere the fit's simple knots do (fewer joints write smaller)
    pieces = smooth_pieces(pcurve_values(pcurve), *old_span, lines[0], lines[1], pcurve_knots(pcurve, *old_span, continuity=1))
    old_breaks = np.array(sorted({t for a, b in pieces for t in (a, b)}))
    breaks = clean_breaks(first, last, list(to_new(old_breaks)))
    tolerance = BRep_Tool.Tolerance_s(edge)
    ts = np.linspace(first, last, 257)  # dense: a projection can stray between BRepCheck's 23 samples
    wanted = target(ts)
    projected = max(
        float(new_surface.Value(*current.Value(float(t)).Coord()).Distance(new_surface.Value(float(u), float(v))))
        for t, (u, v) in zip(ts, wanted)
    )
    if projected <= trigger:
        return  # the projection runs along the old boundary within the conversion's tolerance: keep it (smaller)
    fitted, error = fit_pcurve(target, first, last, breaks, new_surface, allowed)
    if error > allowed:
        return
    gap = max(float(curve.Value(float(t)).Distance(new_surface.Value(float(u), float(v)))) for t, (u, v) in zip(ts, wanted))
    builder.UpdateEdge(edge, fitted, face, tolerance)
    deviation = pcurve_deviation(edge, face)
    if deviation > max(tolerance, gap * (1 + 1e-6)):  # farther from the 3-D curve than the file had it: keep the projection
        builder.UpdateEdge(edge, current, face, tolerance)
    elif deviation > tolerance:  # as far as the file had it (its own gap): the tolerance must say so
        raise_tolerance(edge, 1.01 * deviation)


def _fit_to_curve(builder: Any, face: Any, edge: Any, allowed: float) -> float | None:
    r"""Refit the projected pcurve of a replaced edge on a curved analytic face where it strays from the edge's curve.

    ``ShapeFix_Edge.FixAddPCurve`` (``ShapeConstruct_ProjectCurveOnSurface``) interpolates a curve that is no
    isoline (an ellipse on a cylinder: :math:`v = v_0 + k\cos(u - u_0)`, not rational in the ellipse's angle)
    through a few points only: measured 1e-6 mm between them on a cut cylinder of radius 2, so OpenCascade's volume
    of the round trip native -> nurbs -> native was 2.7e-6 off (the file's own boolean: 2.7e-10).  Here the exact
    parameters of the 3-D curve's points on the surface (``ShapeAnalysis_Surface.NextValueOfUV`` from the projected
    pcurve, so the same turn of a periodic surface is kept) are fitted by :func:`rbcad.occ.nurbs.fit_pcurve` when the
    projection strays more than ``allowed`` at 257 points.  Returns the new pcurve's distance, or None if kept.
    """
    from OCP.Geom2d import Geom2d_Line
    from OCP.gp import gp_Pnt2d
    from OCP.ShapeAnalysis import ShapeAnalysis_Surface

    from rbcad.occ.nurbs import fit_pcurve

    current = stored_pcurves(edge, face)[0]
    curve = BRep_Tool.Curve_s(edge, 0.0, 0.0)
    if current is None or curve is None or isinstance(current, Geom2d_Line):
        return None
    surface = BRep_Tool.Surface_s(face)
    first, last = (float(t) for t in BRep_Tool.Range_s(edge))
    analysis = ShapeAnalysis_Surface(surface)
    periods = (surface.UPeriod() if surface.IsUPeriodic() else 0.0, surface.VPeriod() if surface.IsVPeriodic() else 0.0)

    def target(ts: np.ndarray) -> np.ndarray:
        out = np.empty((len(ts), 2))
        guesses = np.array([current.Value(float(t)).Coord() for t in ts])
        at_pole = _at_poles(surface, guesses)
        order = range(len(ts))
        if at_pole[0].any():  # from the other end: beside a pole the projection's u is anything
            order = range(len(ts) - 1, -1, -1)
        previous = None
        for k in order:
            guess = gp_Pnt2d(*guesses[k]) if previous is None or not at_pole.any() else previous
            found = analysis.NextValueOfUV(guess, curve.Value(float(ts[k])), 1e-15, -1.0)
            u, v = found.X(), found.Y()
            if periods[0]:  # the turn of the projected pcurve, not the one the surface's own range starts at
                u += round((guess.X() - u) / periods[0]) * periods[0]
            if periods[1]:
                v += round((guess.Y() - v) / periods[1]) * periods[1]
            out[k] = u, v
            previous = gp_Pnt2d(u, v)
        return _settled_at_poles(surface, out) if at_pole.any() else out

    ts = np.linspace(first, last, 257)
    stray = max(float(curve.Value(float(t)).Distance(surface.Value(*current.Value(float(t)).Coord()))) for t in ts)
    if stray <= allowed:
        return None
    fitted, error = fit_pcurve(target, first, last, np.array([first, last]), surface, allowed)
    if not error <= max(allowed, 1e-3 * stray):  # not a clear gain: keep the projection
        return None
    builder.UpdateEdge(edge, fitted, face, BRep_Tool.Tolerance_s(edge))
    return error


def _order_seam_pcurves(builder: Any, face: Any) -> None:
    """Give each seam of ``face`` its two pcurves in the order that makes the face valid.

    A seam projected on a new periodic surface should get its second pcurve one period away
    (``ShapeFix_Edge.FixAddPCurve``), but which of the two belongs to the edge's FORWARD use depends on where the
    new surface's own seam lies, and when the old seam lies on the new surface's seam both can come out the same
    (measured on a converted filleted boss, docs/opencascade.md §24).  When the face is invalid, the pair is swapped
    (read on the FORWARD face, §22), or the second set one period either way, and the first order that makes the
    face valid is kept.
    """
    from OCP.BRepCheck import BRepCheck_Analyzer
    from OCP.gp import gp_Vec2d
    from OCP.TopAbs import TopAbs_EDGE, TopAbs_FORWARD
    from OCP.TopExp import TopExp_Explorer

    if BRepCheck_Analyzer(face).IsValid():
        return
    explorer = TopExp_Explorer(face, TopAbs_EDGE)
    seams = []
    while explorer.More():
        edge = topods_edge(explorer.Current())
        if BRep_Tool.IsClosed_s(edge, face) and edge.Orientation() == TopAbs_FORWARD:
            seams.append(edge)
        explorer.Next()
    surface = BRep_Tool.Surface_s(face)
    shifts = [(surface.UPeriod(), 0.0)] if surface.IsUPeriodic() else []
    shifts += [(0.0, surface.VPeriod())] if surface.IsVPeriodic() else []
    options = []  # per seam: (edge, tolerance, [its pcurve pairs to try, as it is first])
    for edge in seams:
        first, second = stored_pcurves(edge, face)
        if first is None or second is None:
            continue
        # swapped; or, when both landed on the same side, the second one period either way
        pairs = [(first, second), (second, first)]
        for du, dv in shifts:
            for sign in (1.0, -1.0):
                moved = first.Translated(gp_Vec2d(sign * du, sign * dv))
                pairs += [(first, moved), (moved, first)]
        options.append((edge, BRep_Tool.Tolerance_s(edge), pairs))
    # every combination (a torus has two seams, which may both need it: at most 5 x 5 face checks)
    combinations = itertools.product(*(range(len(pairs)) for _, _, pairs in options)) if len(options) <= 2 else iter(())
    for choice in combinations:
        if not any(choice):
            continue  # as it is: invalid
        for (edge, tolerance, pairs), k in zip(options, choice):
            builder.UpdateEdge(edge, pairs[k][0], pairs[k][1], face, tolerance)
        if BRepCheck_Analyzer(face).IsValid():
            return
    for edge, tolerance, pairs in options:
        builder.UpdateEdge(edge, pairs[0][0], pairs[0][1], face, tolerance)


# ---------------------------------------------------------------- the shape


def _occ_volume(shape: Any) -> float:
    from rbcad.occ.measure import occ_volume

    return occ_volume(shape)


def displacement_slack(displacement: float, shape: Any, area: float) -> tuple[float, float]:
    """What moving every curve and surface of ``shape`` (of area ``area``) by up to ``displacement`` may change
    (``verify``'s ``area_slack, volume_slack``): the volume by that times the area, each face's area by that times its perimeter (all edges' length, each counted on
    both of its faces).  An edge snapped onto the circle its faces meet in moves its faces' boundaries by its own
    tolerance (as1-oc-214.stp: 2.8e-5 mm, a face's area 1.7e-9 of the shape's)."""
    from rbcad.occ.measure import occ_length

    if displacement == 0.0:
        return 0.0, 0.0
    return displacement * occ_length(shape), displacement * area


def _face_label(faces: list[Any]) -> Any:
    """How a verification failure names face ``k``: its index and its surface's kind after the conversion."""
    return lambda k: "the shape" if k is None else f"face {k} (now a {surface_kind(faces[k])})"


def _invalid_changes(
    work: Any, faces: list[Any], surface_new: dict[int, Any], curve_new: dict[int, Any], faces_of: dict[int, set[int]]
) -> tuple[set[int], set[int]]:
    """What to undo when ``work`` came out invalid: the faces given a new surface that are not valid on their own, and
    the replaced edges of the faces that kept their surface and are not valid (their new curves made them so)."""
    if is_valid(work):
        return set(), set()
    touched = set(surface_new) | {j for i in curve_new for j in faces_of.get(i, ())}
    bad = {j for j in touched if not is_valid(faces[j])}
    kept = bad - set(surface_new)
    return bad & set(surface_new), {i for i in curve_new if faces_of.get(i, set()) & kept}


@one_blas_thread
def to_native(shape: Any, tol: float = CHECK_TOLERANCE, *, copy: bool = True) -> NativeResult:
    """Replace every exactly analytic B-spline curve and surface of ``shape`` by OpenCascade's native geometry.

    Parameters
    ----------
    shape : TopoDS_Shape or build123d / CadQuery shape
        Any shape: solid, shell, compound, an assembly read from STEP.  It is not modified.
    tol : float
        Relative tolerance in (0, :data:`MAX_TOLERANCE`): of a curve's radius or length (its certificate,
        :mod:`rbcad.analysis.recognize`), of a face's size for surfaces.  Default
        :data:`rbcad.constants.CHECK_TOLERANCE` (1e-9), what ``rbcad check`` calls exact.
    copy : bool
        ``False`` replaces the geometry of ``shape`` itself, in one attempt (the STEP converter does so, keeping an
        XCAF document's names and colours); a face whose conversion comes out invalid is then reported, not redone.

    Returns
    -------
    NativeResult
        The new ``TopoDS_Shape`` (the input itself when nothing is replaced) and the :class:`NativeReport`.

    Raises
    ------
    ShapeError
        ``shape`` is not an OpenCascade shape, or is null.
    ParameterRangeError
        ``tol`` is not in (0, 1e-3).
    OpenCascadeError
        OpenCascade refused to copy or update the shape.
    ConversionError
        The result fails its check against the input (:func:`rbcad.occ.verify.verify`: valid if the input was, every
        face's area and volume span by span within ``max(1e-9, tol)``, the volume also within the largest displacement
        times the area; no face lost): the message names the face.
    """
    from OCP.BRep import BRep_Builder, BRep_Tool
    from OCP.BRepTools import BRepTools
    from OCP.Geom import Geom_BSplineCurve, Geom_Line
    from OCP.ShapeBuild import ShapeBuild_Edge
    from OCP.ShapeCustom import ShapeCustom
    from OCP.ShapeFix import ShapeFix_Edge
    from OCP.TopAbs import TopAbs_EDGE, TopAbs_FACE
    from OCP.TopExp import TopExp_Explorer
    from OCP.TopLoc import TopLoc_Location

    from rbcad.occ.measure import box_size

    original = unwrap(shape)
    tol = relative_tolerance("tol", tol, MAX_TOLERANCE)
    before = kind_counts(original)
    measured_before, occ_before = measures_with(original, lambda: _occ_volume(original))
    valid_before, gk_before = measured_before.valid, measured_before.volume
    gaps_before = pcurve_gap_lengths(original)  # before ``copy=False`` changes it
    size = box_size(original)
    excluded: set[int] = set()  # faces whose conversion came out invalid: kept as they are on the next attempt
    kept_edges: set[int] = set()  # edges of kept faces that came out invalid: their curves kept on the next attempt
    # every attempt works on a copy (an in-place one could not be undone); with copy=False the last is made again in
    # place, with what the attempts learned.  What is recognised is the same in every attempt (a copy's edges and faces
    # come in the same order): found once
    curves_found: dict[int, _Replacement | None] = {}
    surfaces_found: dict[int, tuple[Any, float] | None] = {}
    circles_found: dict[tuple[int, tuple[int, ...]], _Replacement | None] = {}
    attempts, in_place = 0, False
    started = time.perf_counter()
    while True:
        try:  # not BRepBuilderAPI_Copy: it gives every placed instance of a part its own copy (docs/opencascade.md §17)
            work = original if in_place else ShapeCustom.ScaleShape_s(original, 1.0)
        except Exception as exc:
            raise OpenCascadeError(f"copying the shape (ShapeCustom.ScaleShape by 1) failed: {type(exc).__name__}: {exc}") from exc
        edges = [topods_edge(e) for e in distinct(work, TopAbs_EDGE)]
        faces = [topods_face(f) for f in distinct(work, TopAbs_FACE)]
        curve_new: dict[int, _Replacement] = {}
        edge_index = IndexedMapOfShape()
        for edge in edges:
            edge_index.Add(edge)
        for i, edge in enumerate(edges):
            if i not in curves_found:
                curves_found[i] = _curve_replacement(edge, tol)
            found = curves_found[i] if i not in kept_edges else None
            if found is not None:
                curve_new[i] = found
        surface_new: dict[int, tuple[Any, float]] = {}
        for j, face in enumerate(faces):
            if j not in surfaces_found:
                surfaces_found[j] = surface_replacement(face, tol)
            found_surface = surfaces_found[j]
            if found_surface is not None and j not in excluded:
                surface_new[j] = found_surface
        # a face with a degenerate edge (a disc's centre, a sphere's pole, a cone's apex) keeps its surface: the new
        # surface would need that edge's pcurve rebuilt without a 3-D curve to project (a plane cannot have one at all)
        for j in [j for j in surface_new if has_degenerate_edge(faces[j]) and not _is_singular(surface_new[j][0])]:
            del surface_new[j]
        # an edge changes its curve only when every face it bounds is elementary afterwards: on a kept B-spline face (or
        # an extrusion or revolution of the B-spline) its exact pcurve, an isoline, would become a projected
        # approximation, and OpenCascade's integrals with it
        faces_of: dict[int, set[int]] = {}
        for j, face in enumerate(faces):
            explorer = TopExp_Explorer(face, TopAbs_EDGE)
            while explorer.More():
                faces_of.setdefault(edge_index.FindIndex(explorer.Current().Located(TopLoc_Location())) - 1, set()).add(j)
                explorer.Next()
        for i in [i for i in curve_new if not all(j in surface_new or _is_elementary_face(faces[j]) for j in faces_of.get(i, ()))]:
            del curve_new[i]
        # a B-spline edge left between a plane and a coaxial surface of revolution: the circle they meet in
        from_faces = 0
        for i, edge in enumerate(edges):
            around = faces_of.get(i, set())
            if i in kept_edges or not around or not all(j in surface_new or _is_elementary_face(faces[j]) for j in around):
                continue
            geom = None if BRep_Tool.Degenerated_s(edge) else BRep_Tool.Curve_s(edge, 0.0, 0.0)
            if not isinstance(geom, Geom_BSplineCurve):
                continue
            # a rational circle or ellipse certified exact, and any line, stay as found; a polynomial arc that a loose
            # tol certifies still takes the circle its faces meet in, which closes the solid exactly
            if i in curve_new and (geom.IsRational() or isinstance(curve_new[i].curve, Geom_Line)):
                continue
            met = [surface_new[j][0] if j in surface_new else BRep_Tool.Surface_s(faces[j]) for j in sorted(around)]
            key = (i, tuple(j for j in sorted(around) if j in surface_new))
            if key not in circles_found:
                circles_found[key] = _intersection_circle(edge, met, tol)
            circle = circles_found[key]
            if circle is not None:
                curve_new[i] = circle
                from_faces += 1
        displacement = max([c.displacement for c in curve_new.values()] + [s[1] for s in surface_new.values()] + [0.0])
        if not curve_new and not surface_new:
            report = NativeReport(
                before, before, 0, 0, 0.0, 0.0, size, valid_before, valid_before, occ_before, occ_before, gk_before, gk_before, 0.0, tol
            )
            report = replace(
                report, area_before=measured_before.area, area_after=measured_before.area, seconds=time.perf_counter() - started
            )
            return NativeResult(original, report, measured_before)
        # every (face, edge as the face holds it, is it a seam) whose pcurve must be recomputed, read before anything changes
        todo: list[tuple[Any, Any, bool]] = []
        seam_faces: set[int] = set()  # faces a seam of which is projected anew (its pair may come out swapped, §29)
        for j, face in enumerate(faces):
            done: set[int] = set()
            explorer = TopExp_Explorer(face, TopAbs_EDGE)
            while explorer.More():
                edge = topods_edge(explorer.Current())
                i = edge_index.FindIndex(edge.Located(TopLoc_Location())) - 1
                if i not in done and (j in surface_new or i in curve_new) and not BRep_Tool.Degenerated_s(edge):
                    done.add(i)
                    todo.append((face, edge, bool(BRep_Tool.IsClosed_s(edge, face))))
                    if todo[-1][2]:
                        seam_faces.add(j)
                explorer.Next()
        links = {j: _degenerate_links(faces[j]) for j in surface_new if has_degenerate_edge(faces[j])}
        # an edge on a face that gets a new surface: its new pcurve will be fitted to the old boundary (the old pcurve
        # on the old surface), not projected from its 3-D curve, which a file may have off the face — when the edge
        # keeps its curve, or when its new curve (the old one within the tolerance) lies off the face as the old did
        replaced_faces = {id(faces[j]) for j in surface_new}
        old_gaps = [pcurve_deviation(edge, face) for face, edge, _ in todo]
        boundaries = [
            _old_boundary(face, edge, _replaced(edge, edge_index, curve_new))
            if not seam and id(face) in replaced_faces and _keeps_boundary(edge, edge_index, curve_new, gap, tol * size)
            else None
            for (face, edge, seam), gap in zip(todo, old_gaps)
        ]
        builder = BRep_Builder()
        fixer = ShapeFix_Edge()
        remover = ShapeBuild_Edge()
        try:
            for j, (analytic, _) in surface_new.items():
                face = faces[j]
                builder.UpdateFace(face, analytic, TopLoc_Location(), BRep_Tool.Tolerance_s(face))
            for face, edge, _ in todo:  # old pcurves of replaced edges on kept faces (not FixRemovePCurve: it keeps good ones)
                remover.RemovePCurve(edge, face)
            for i, replacement in curve_new.items():
                edge = edges[i]
                builder.UpdateEdge(edge, replacement.curve, BRep_Tool.Tolerance_s(edge))
                builder.Range(edge, replacement.first, replacement.last)
            for face, edge, seam in todo:
                fixer.FixAddPCurve(edge, face, seam)  # a seam: the second pcurve is the first moved by one period
            for j in sorted(set(surface_new) | seam_faces):  # pcurves projected on a periodic surface can land a period
                _fix_periodic_pcurves(faces[j])  # away from the seam's; a kept surface's seam projected anew too
                if j in links:
                    _degenerate_pcurves(builder, faces[j], links[j])
                _order_seam_pcurves(builder, faces[j])
            for (face, edge, seam), boundary in zip(todo, boundaries):
                if boundary is not None:  # its domain is the old one: not refitted to the curve, off the face
                    _fit_to_old_boundary(builder, face, edge, boundary, tol * size, 1e-12 * max(size, 1e-300))
                elif not seam and _replaced(edge, edge_index, curve_new) and surface_kind(face) != "plane":
                    _fit_to_curve(builder, face, edge, 1e-12 * max(size, 1e-300))
            for j in links:  # linked again: a neighbour refitted at a cone's apex or a pole may end elsewhere now
                _degenerate_pcurves(builder, faces[j], links[j])
            # the old pcurves stay in each edge, keyed to the replaced surfaces, until they are removed; BRepLib's
            # SameParameter would measure them against the new curves (docs/opencascade.md §18)
            BRepTools.RemoveUnusedPCurves_s(work)
            largest_deviation = 0.0
            for (face, edge, _), gap, boundary in zip(todo, old_gaps, boundaries):
                deviation = pcurve_deviation(edge, face)
                if boundary is not None and BRep_Tool.Tolerance_s(edge) < deviation <= gap * (1 + 1e-6) + tol * size:
                    raise_tolerance(edge, 1.01 * deviation)  # the file's own gap: SameParameter would move the boundary
                elif deviation > BRep_Tool.Tolerance_s(edge):
                    fixer.FixSameParameter(edge)
                    deviation = pcurve_deviation(edge, face)
                largest_deviation = max(largest_deviation, deviation)
            for j in surface_new:
                BRepTools.UpdateFaceUVPoints_s(faces[j])
        except Exception as exc:
            raise OpenCascadeError(f"updating the geometry failed: {type(exc).__name__}: {exc}") from exc
        if in_place:
            break
        bad_surfaces, bad_edges = _invalid_changes(work, faces, surface_new, curve_new, faces_of) if valid_before else (set(), set())
        attempts += 1
        if (bad_surfaces <= excluded and bad_edges <= kept_edges) or attempts == 4:
            if copy:
                break
            in_place = True
        excluded |= bad_surfaces
        kept_edges |= bad_edges
    seconds = time.perf_counter() - started
    area_slack, volume_slack = displacement_slack(displacement, work, measured_before.area)
    gap_area, gap_volume = gap_slacks(gaps_before, work, measured_before)
    measured_after, occ_after = measures_with(work, lambda: _occ_volume(work))
    verify(
        measured_before,
        work,
        tolerance=max(VERIFY_TOLERANCE, tol),
        area_slack=area_slack + gap_area,
        volume_slack=volume_slack + gap_volume,
        name=_face_label(face_list(work)),
        got=measured_after,
    )
    report = NativeReport(
        before=before,
        after=kind_counts(work),
        curves_replaced=len(curve_new),
        surfaces_replaced=len(surface_new),
        curves_from_faces=from_faces,
        max_displacement=displacement,
        relative_displacement=displacement / size if size > 0 else 0.0,
        size=size,
        valid_before=valid_before,
        valid_after=measured_after.valid,
        occ_volume_before=occ_before,
        occ_volume_after=occ_after,
        volume_before=gk_before,
        volume_after=measured_after.volume,
        pcurve_deviation=largest_deviation,
        tolerance=tol,
        area_before=measured_before.area,
        area_after=measured_after.area,
        seconds=seconds,
    )
    return NativeResult(work, report, measured_after)
