"""rbcad for build123d (the ``build123d`` extra): exact edges, wires, faces, builder/algebra objects and solids.

A thin adapter over :mod:`rbcad.occ`: :mod:`rbcad.build123d.curves` (edges,
wires, faces, ``RationalCircle``, ``RationalArc``, ``RationalDisc``) and
:mod:`rbcad.build123d.solids` (cylinders, cones, spheres, tori, everyday parts) and
:mod:`rbcad.build123d.convert` (whole shapes to exact NURBS of one degree, and back); importing it guards
build123d's draft prisms against one closed B-spline edge (:mod:`rbcad.build123d.drafts`) and its booleans' face
merging against the lateral faces of rbcad prisms (:mod:`rbcad.build123d.clean`).
"""

from rbcad.build123d import clean, drafts, solids
from rbcad.build123d.convert import to_native, to_nurbs
from rbcad.build123d.curves import RationalArc, RationalCircle, RationalDisc, arc_curve, circle_curve, to_edge, to_edges, to_face, to_wire
from rbcad.occ.curves import circle_radius

drafts.register()
clean.register()

__all__ = [
    "circle_radius",
    "to_edge",
    "to_edges",
    "to_wire",
    "to_face",
    "RationalArc",
    "RationalCircle",
    "RationalDisc",
    "circle_curve",
    "arc_curve",
    "solids",
    "to_nurbs",
    "to_native",
]
