"""rbcad for CadQuery (the ``cadquery`` extra): exact ``cq.Edge``/``cq.Wire``/``cq.Face`` and solids.

A thin adapter over :mod:`rbcad.occ`: :mod:`rbcad.cadquery.curves` and
:mod:`rbcad.cadquery.solids`.
"""

from rbcad.cadquery.curves import arc_edge, circle_edge, to_edge, to_edges, to_face, to_wire
from rbcad.cadquery.solids import solid

__all__ = ["to_edge", "to_edges", "to_wire", "to_face", "solid", "circle_edge", "arc_edge"]
