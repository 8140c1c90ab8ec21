"""The shape census: the kind of every distinct edge's curve and face's surface, and their counts."""

from __future__ import annotations

from typing import Any

from OCP.BRep import BRep_Tool
from OCP.BRepAdaptor import BRepAdaptor_Curve, BRepAdaptor_Surface
from OCP.GeomAbs import GeomAbs_CurveType, GeomAbs_SurfaceType
from OCP.TopAbs import TopAbs_EDGE, TopAbs_FACE

from rbcad.occ._compat import (
    topods_edge,
    topods_face,
)
from rbcad.occ.shapes import distinct, unwrap

__all__ = ["CURVE_KINDS", "SURFACE_KINDS", "curve_kind", "surface_kind", "kind_counts"]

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


_CURVE_NAMES = {
    GeomAbs_CurveType.GeomAbs_Line: "line",
    GeomAbs_CurveType.GeomAbs_Circle: "circle",
    GeomAbs_CurveType.GeomAbs_Ellipse: "ellipse",
    GeomAbs_CurveType.GeomAbs_Hyperbola: "hyperbola",
    GeomAbs_CurveType.GeomAbs_Parabola: "parabola",
    GeomAbs_CurveType.GeomAbs_BezierCurve: "bezier_curve",
    GeomAbs_CurveType.GeomAbs_BSplineCurve: "bspline_curve",
    GeomAbs_CurveType.GeomAbs_OffsetCurve: "offset_curve",
}
_SURFACE_NAMES = {
    GeomAbs_SurfaceType.GeomAbs_Plane: "plane",
    GeomAbs_SurfaceType.GeomAbs_Cylinder: "cylinder",
    GeomAbs_SurfaceType.GeomAbs_Cone: "cone",
    GeomAbs_SurfaceType.GeomAbs_Sphere: "sphere",
    GeomAbs_SurfaceType.GeomAbs_Torus: "torus",
    GeomAbs_SurfaceType.GeomAbs_BezierSurface: "bezier_surface",
    GeomAbs_SurfaceType.GeomAbs_BSplineSurface: "bspline_surface",
    GeomAbs_SurfaceType.GeomAbs_SurfaceOfRevolution: "revolution",
    GeomAbs_SurfaceType.GeomAbs_SurfaceOfExtrusion: "extrusion",
    GeomAbs_SurfaceType.GeomAbs_OffsetSurface: "offset_surface",
}


def curve_kind(edge: Any) -> str:
    """The kind of ``edge``'s curve, one of :data:`CURVE_KINDS` (``BRepAdaptor_Curve.GetType``: a trimmed curve by its basis)."""
    return _CURVE_NAMES.get(BRepAdaptor_Curve(edge).GetType(), "other_curve")


def surface_kind(face: Any) -> str:
    """The kind of ``face``'s surface, one of :data:`SURFACE_KINDS` (``BRepAdaptor_Surface.GetType``)."""
    return _SURFACE_NAMES.get(BRepAdaptor_Surface(face, False).GetType(), "other_surface")


def kind_counts(shape: Any) -> dict[str, int]:
    """Count of each kind of :data:`CURVE_KINDS` and :data:`SURFACE_KINDS` over the distinct edges (not degenerate) and faces."""

    shape = unwrap(shape)
    counts = dict.fromkeys(CURVE_KINDS + SURFACE_KINDS, 0)
    for edge in map(topods_edge, distinct(shape, TopAbs_EDGE)):
        if not BRep_Tool.Degenerated_s(edge):
            counts[curve_kind(edge)] += 1
    for face in map(topods_face, distinct(shape, TopAbs_FACE)):
        counts[surface_kind(face)] += 1
    return counts
