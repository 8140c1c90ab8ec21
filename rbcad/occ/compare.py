r"""rbcad edges against native OpenCascade circles and arcs.

:func:`compare_edge` measures an edge (whatever made it) against the exact
circle of a given centre, normal and radius:

* ``max_distance``: the largest distance of dense samples of the edge from the
  exact circle (computed in closed form), and ``max_distance_native``: the
  largest distance of dense samples of the native circle (or arc, of the
  same angular range) from the edge (``ShapeAnalysis_Curve.Project``);
* ``length_rel_error``: ``GCPnts_AbscissaPoint.Length`` with a tolerance
  against :math:`r\,|\text{sweep}|` (``BRepGProp.LinearProperties`` is not
  used);
* ``recognized``: OpenCascade's own canonical recognition
  (``GeomConvert_CurveToAnaCurve.ComputeCircle``, confirmed by
  ``ShapeAnalysis_CanonicalRecognition.IsCircle``) finds a circle, with
  ``recognized_center`` / ``recognized_radius`` / ``recognized_normal``;
* ``occ_length_rel_error`` (and, closed, ``occ_area_rel_error`` of the disc):
  OpenCascade's own default ``BRepGProp`` numbers, the ones build123d's
  ``.length``/``.area`` and CadQuery's ``.Area()`` report;
* for a closed edge, ``area_rel_error`` of the planar face bounded by it
  against :math:`\pi r^2`, from ``BRepGProp.SurfaceProperties`` with
  ``eps = 1e-9`` (the default call is off by up to 4e-3 on a single
  multi-span rational edge: see the pinned test).
"""

from __future__ import annotations

import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from OCP.BRep import BRep_Tool
from OCP.BRepAdaptor import BRepAdaptor_Curve, BRepAdaptor_Surface
from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeFace, BRepBuilderAPI_MakeWire
from OCP.BRepCheck import BRepCheck_Analyzer
from OCP.BRepClass import BRepClass_FaceClassifier
from OCP.BRepGProp import BRepGProp
from OCP.GCPnts import GCPnts_AbscissaPoint
from OCP.GeomConvert import GeomConvert_CurveToAnaCurve
from OCP.gp import gp_Ax2, gp_Circ, gp_Dir, gp_Pnt, gp_Pnt2d
from OCP.GProp import GProp_GProps
from OCP.ShapeAnalysis import ShapeAnalysis_CanonicalRecognition, ShapeAnalysis_Curve, ShapeAnalysis_Surface
from OCP.TopAbs import TopAbs_EDGE, TopAbs_FACE, TopAbs_IN, TopAbs_ON
from OCP.TopExp import TopExp_Explorer

from rbcad._validate import integer, positive_float, vector
from rbcad.errors import OpenCascadeError, ParameterRangeError, ShapeError
from rbcad.occ import measure as occ_measure
from rbcad.occ._compat import topods_edge, topods_face
from rbcad.occ.curves import curve_of_edge
from rbcad.occ.measure import area, box_size, volume
from rbcad.occ.shapes import edges_of, unwrap

__all__ = ["EdgeComparison", "compare_edge", "circle_frame", "SolidComparison", "compare_solid"]


@dataclass(frozen=True)
class EdgeComparison:
    """What :func:`compare_edge` measured (lengths in the model's units, angles in radians)."""

    max_distance: float
    max_distance_native: float
    length: float
    length_rel_error: float
    sweep: float
    closed: bool
    recognized: bool
    recognized_center: tuple[float, float, float] | None
    recognized_radius: float | None
    recognized_normal: tuple[float, float, float] | None
    area_rel_error: float | None
    occ_length_rel_error: float
    occ_area_rel_error: float | None

    def within(self, size: float, distance: float = 1e-12, relative: float = 1e-9) -> bool:
        """Distances <= ``distance * size``, length and disc area within ``relative``, and recognised as a circle."""
        area_ok = self.area_rel_error is None or self.area_rel_error <= relative
        return (
            self.max_distance <= distance * size
            and self.max_distance_native <= distance * size
            and self.length_rel_error <= relative
            and area_ok
            and self.recognized
        )


def circle_frame(normal: Any) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """An orthonormal ``(x, y, n)`` for the plane with ``normal`` (x chosen like OpenCascade's gp_Ax2)."""

    n = vector("normal", normal, 3)
    length = float(np.linalg.norm(n))
    if length == 0:
        raise ParameterRangeError("normal must be a non-zero vector")
    axes = gp_Ax2(gp_Pnt(0, 0, 0), gp_Dir(*(n / length)))
    x = np.array(axes.XDirection().Coord())
    y = np.array(axes.YDirection().Coord())
    return x, y, n / length


def _distance_to_circle(points: np.ndarray, center: np.ndarray, normal: np.ndarray, radius: float) -> np.ndarray:
    rel = points - center
    height = rel @ normal
    planar = rel - height[:, None] * normal
    return np.hypot(np.linalg.norm(planar, axis=1) - radius, height)


def compare_edge(edge: Any, center: Any, normal: Any, radius: float, *, samples: int = 2001) -> EdgeComparison:
    """Compare one edge with the native circle (or arc) of ``center``, ``normal``, ``radius``.

    Parameters
    ----------
    edge : TopoDS_Edge, build123d Edge or cq.Edge
        The edge to measure; if a wire or other shape with exactly one edge, that edge.
    center, normal : 3-vectors
    radius : float
        > 0, in the model's units.
    samples : int
        Parameters sampled on each curve (>= 3).
    """

    c = vector("center", center, 3)
    x_axis, y_axis, n = circle_frame(normal)
    r = positive_float("radius", radius)
    samples = integer("samples", samples, 3)
    found = list(edges_of(edge))
    if len(found) != 1:
        raise ShapeError(f"compare_edge needs exactly one edge, the shape has {len(found)}")
    shape = found[0]
    try:
        adaptor = BRepAdaptor_Curve(shape)
        first, last = adaptor.FirstParameter(), adaptor.LastParameter()
        u = np.linspace(first, last, samples)
        points = np.array([adaptor.Value(float(v)).Coord() for v in u])
        size = max(r, float(np.linalg.norm(c)))
        length = GCPnts_AbscissaPoint.Length_s(adaptor, 1e-12 * size)
    except Exception as exc:
        raise OpenCascadeError(f"could not sample the edge: {type(exc).__name__}: {exc}") from exc
    max_distance = float(np.max(_distance_to_circle(points, c, n, r)))
    # the angular range the edge covers, counter-clockwise about n
    rel = points - c
    angles = np.unwrap(np.arctan2(rel @ y_axis, rel @ x_axis))
    closed = bool(np.linalg.norm(points[0] - points[-1]) <= 1e-9 * size)
    sweep = 2 * math.pi * (1 if angles[-1] >= angles[0] else -1) if closed else float(angles[-1] - angles[0])
    native_angles = np.linspace(angles[0], angles[0] + sweep, samples)
    native = c + r * (np.cos(native_angles)[:, None] * x_axis + np.sin(native_angles)[:, None] * y_axis)
    geom, _, _ = curve_of_edge(shape)
    # ShapeAnalysis_Curve.Project searches globally, then refines; GeomAPI_ProjectPointOnCurve
    # missed the nearest point next to C0 knots (3e-5 relative on a cubic circle spline).
    projector = ShapeAnalysis_Curve()
    native_distance = 0.0
    for p in native:
        native_distance = max(native_distance, float(projector.Project(geom, gp_Pnt(*p), 1e-15 * size, gp_Pnt(), first)))
    expected_length = r * abs(sweep)
    recognized, rc, rr, rn = _recognize(shape, geom, first, last, size)
    area_error = _disc_area_error(shape, r) if closed else None
    occ_area = abs(occ_measure.occ_area(_disc(shape)) - math.pi * r * r) / (math.pi * r * r) if closed else None
    return EdgeComparison(
        max_distance=max_distance,
        max_distance_native=float(native_distance),
        length=float(length),
        length_rel_error=abs(length - expected_length) / expected_length,
        sweep=float(sweep),
        closed=closed,
        recognized=recognized,
        recognized_center=rc,
        recognized_radius=rr,
        recognized_normal=rn,
        area_rel_error=area_error,
        occ_length_rel_error=abs(occ_measure.occ_length(shape) - expected_length) / expected_length,
        occ_area_rel_error=occ_area,
    )


def _recognize(edge: Any, geom: Any, first: float, last: float, size: float) -> tuple[bool, Any, Any, Any]:

    tolerance = 1e-9 * size
    try:
        found = GeomConvert_CurveToAnaCurve.ComputeCircle_s(geom, tolerance, first, last, 0.0, 0.0, 0.0)
        circle = gp_Circ()
        confirmed = ShapeAnalysis_CanonicalRecognition(edge).IsCircle(tolerance, circle)
    except Exception as exc:
        raise OpenCascadeError(f"canonical recognition failed: {type(exc).__name__}: {exc}") from exc
    if found is None or not confirmed:
        return False, None, None, None
    circ = found.Circ()
    return True, tuple(circ.Location().Coord()), float(circ.Radius()), tuple(circ.Axis().Direction().Coord())


def _disc(edge: Any) -> Any:

    try:
        return BRepBuilderAPI_MakeFace(BRepBuilderAPI_MakeWire(edge).Wire(), True).Face()
    except Exception as exc:
        raise OpenCascadeError(f"could not make the disc face: {type(exc).__name__}: {exc}") from exc


def _disc_area_error(edge: Any, radius: float) -> float:

    props = GProp_GProps()
    BRepGProp.SurfaceProperties_s(_disc(edge), props, 1e-9)
    area = math.pi * radius * radius
    return abs(props.Mass() - area) / area


@dataclass(frozen=True)
class SolidComparison:
    """What :func:`compare_solid` measured (model units; relative errors dimensionless)."""

    volume: float
    native_volume: float
    volume_rel_error: float
    area: float
    native_area: float
    area_rel_error: float
    max_distance: float
    max_distance_native: float
    valid: bool
    occ_volume_rel_error: float
    occ_area_rel_error: float

    def within(self, size: float, distance: float = 1e-12, relative: float = 1e-9) -> bool:
        """Valid, distances <= ``distance * size`` both ways, volume and area within ``relative``."""
        return (
            self.valid
            and self.max_distance <= distance * size
            and self.max_distance_native <= distance * size
            and self.volume_rel_error <= relative
            and self.area_rel_error <= relative
        )


def _face_samples(shape: Any, per_direction: int) -> np.ndarray:
    """Points on every face of ``shape`` on a ``per_direction``² grid of its UV box, kept where inside the face."""

    points = []
    explorer = TopExp_Explorer(shape, TopAbs_FACE)
    while explorer.More():
        face = topods_face(explorer.Current())
        surface = BRepAdaptor_Surface(face)
        classifier = BRepClass_FaceClassifier()
        us = np.linspace(surface.FirstUParameter(), surface.LastUParameter(), per_direction + 2)[1:-1]
        vs = np.linspace(surface.FirstVParameter(), surface.LastVParameter(), per_direction + 2)[1:-1]
        for u in us:
            for v in vs:
                classifier.Perform(face, gp_Pnt2d(float(u), float(v)), 1e-9)
                if classifier.State() == TopAbs_IN:
                    points.append(surface.Value(float(u), float(v)).Coord())
        explorer.Next()
    return np.array(points)


def _max_distance_to(points: np.ndarray, shape: Any) -> float:
    """max over ``points`` of the distance to the boundary of ``shape``.

    For each face: ``ShapeAnalysis_Surface.ValueOfUV`` (a global search, then
    Newton) gives the nearest surface point; when it lies inside the face
    (``BRepClass_FaceClassifier``) its gap is the distance, otherwise the
    distance to the face's edges (``ShapeAnalysis_Curve.Project``) is.
    (``BRepExtrema_DistShapeShape`` returned wrong distances — a pole instead of
    the nearest point — on the single-patch NURBS sphere at radius 3e4, and on
    models smaller than its 1e-7 working tolerance.)
    """

    surface_of = BRep_Tool.Surface_s
    size = box_size(shape)
    tolerance = 1e-13 * size
    faces = []
    explorer = TopExp_Explorer(shape, TopAbs_FACE)
    while explorer.More():
        face = topods_face(explorer.Current())
        edges = []
        edge_explorer = TopExp_Explorer(face, TopAbs_EDGE)
        while edge_explorer.More():
            edge = topods_edge(edge_explorer.Current())
            if not BRep_Tool.Degenerated_s(edge):
                adaptor = BRepAdaptor_Curve(edge)
                edges.append((adaptor, adaptor.FirstParameter(), adaptor.LastParameter()))
            edge_explorer.Next()
        faces.append((face, ShapeAnalysis_Surface(surface_of(face)), edges))
        explorer.Next()
    classifier = BRepClass_FaceClassifier()
    projector = ShapeAnalysis_Curve()
    worst = 0.0
    for p in points:
        point = gp_Pnt(*p)
        best = float("inf")
        for face, analysis, edges in faces:
            uv = analysis.ValueOfUV(point, tolerance)
            classifier.Perform(face, uv, 1e-9)
            if classifier.State() in (TopAbs_IN, TopAbs_ON):
                best = min(best, float(analysis.Gap()))
            else:
                for adaptor, first, _last in edges:
                    best = min(best, float(projector.Project(adaptor, point, tolerance, gp_Pnt(), first)))
            if best <= tolerance:
                break
        worst = max(worst, best)
    return worst


def compare_solid(solid: Any, native: Any, *, samples: int = 24, native_samples: int = 8) -> SolidComparison:
    """Compare an rbcad solid with its native twin (for example build123d's ``Cylinder``).

    Volume by Gauss–Kronrod integration (``BRepGProp.VolumePropertiesGK``) and
    area by direct quadrature (:mod:`rbcad.occ.measure`), for both shapes; ``max_distance``: points on a ``samples``² grid of every face of
    ``solid`` (inside the face) to the boundary of ``native``;
    ``max_distance_native``: the same from ``native`` (``native_samples``²
    per face) to ``solid``.  ``valid``: ``BRepCheck_Analyzer`` and a positive
    volume.  ``occ_volume_rel_error`` / ``occ_area_rel_error``: OpenCascade's own
    default ``BRepGProp`` numbers of both shapes (what build123d's ``.volume``/``.area``
    and CadQuery's ``.Volume()``/``.Area()`` report), compared.
    """

    ours, theirs = unwrap(solid), unwrap(native)
    samples = integer("samples", samples, 2)
    native_samples = integer("native_samples", native_samples, 2)
    v, nv = volume(ours), volume(theirs)
    a, na = area(ours), area(theirs)

    return SolidComparison(
        volume=v,
        native_volume=nv,
        volume_rel_error=abs(v - nv) / abs(nv),
        area=a,
        native_area=na,
        area_rel_error=abs(a - na) / abs(na),
        max_distance=_max_distance_to(_face_samples(ours, samples), theirs),
        max_distance_native=_max_distance_to(_face_samples(theirs, native_samples), ours),
        valid=bool(BRepCheck_Analyzer(ours).IsValid()) and v > 0,
        occ_volume_rel_error=abs(occ_measure.occ_volume(ours) - occ_measure.occ_volume(theirs)) / abs(occ_measure.occ_volume(theirs)),
        occ_area_rel_error=abs(occ_measure.occ_area(ours) - occ_measure.occ_area(theirs)) / abs(occ_measure.occ_area(theirs)),
    )
