"""rbcad for CadQuery (the ``cadquery`` extra): exact ``cq.Edge``/``cq.Wire``/``cq.Face``, solids and a Workplane method.

A thin adapter over :mod:`rbcad.occ`: :mod:`rbcad.cadquery.curves`,
:mod:`rbcad.cadquery.solids`, :mod:`rbcad.cadquery.convert` (whole shapes to exact NURBS and back) and
:mod:`rbcad.cadquery.workplane` (importing this package registers ``cq.Workplane.rationalCircle``, ``toNurbs`` and
``toNative``, guards CadQuery's draft prisms against one closed B-spline edge, :mod:`rbcad.cadquery.drafts`, and
its ``clean()`` against UnifySameDomain's failure on closed B-spline faces, :mod:`rbcad.cadquery.clean`).
"""

from rbcad.cadquery import clean, convert, drafts, workplane
from rbcad.cadquery.convert import to_native, to_nurbs
from rbcad.cadquery.curves import arc_curve, arc_edge, circle_curve, circle_edge, to_edge, to_edges, to_face, to_wire
from rbcad.cadquery.solids import solid
from rbcad.occ.curves import circle_radius

workplane.register()
convert.register()
drafts.register()
clean.register()


__all__ = [
    "circle_radius",
    "to_edge",
    "to_edges",
    "to_wire",
    "to_face",
    "solid",
    "circle_edge",
    "arc_edge",
    "circle_curve",
    "arc_curve",
    "to_nurbs",
    "to_native",
]
