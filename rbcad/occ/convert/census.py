"""The shape census: the kind of every distinct edge's curve and face's surface, and their counts."""

from __future__ import annotations

from typing import Any

from OCP.BRep import BRep_Tool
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


def curve_kind(edge: Any) -> str:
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

    shape = unwrap(shape)
    counts = dict.fromkeys(CURVE_KINDS + SURFACE_KINDS, 0)
    for edge in map(topods_edge, distinct(shape, TopAbs_EDGE)):
        if not BRep_Tool.Degenerated_s(edge):
            counts[curve_kind(edge)] += 1
    for face in map(topods_face, distinct(shape, TopAbs_FACE)):
        counts[surface_kind(face)] += 1
    return counts
