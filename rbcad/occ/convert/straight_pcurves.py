r"""Straight pcurves as degree-1 B-splines, which OpenCascade's STEP reader keeps: :func:`straight_pcurves_as_bsplines`.

The STEP reader places an edge on its pcurve by projecting the edge's ends onto it (``ShapeFix_EdgeProjAux::Init2d``).
On a ``LINE`` parallel to a parameter axis of a surface bounded in both directions (every B-spline surface) it then
"adjusts to the period": it shifts the parameters found into :math:`[0, e)`, :math:`e` the surface's extent along the
line, as if the surface were periodic there.  An edge's parameters are its 3-D curve's (an arc length from wherever
the file's author started it): where they lie outside :math:`[0, e)`, the edge is moved along the line by a multiple
of :math:`e`, off the face; the reader then drops that pcurve (its ends off the 3-D curve,
``XSAlgo_ShapeProcessor::CheckPCurve``) and makes another by projecting the 3-D curve onto the surface.  On a surface
that covers itself, a B-spline cylinder wound several times (the strip of a coil or a thread, Inductor_Wurth-HCI-1350.stp)
that projection lands on another turn, and the face is read back invalid, most of its area lost (docs/opencascade.md
§33).  A B-spline pcurve is placed on itself and never shifted, so :func:`~rbcad.occ.convert.to_nurbs.to_nurbs` gives
every straight pcurve the degree-1 B-spline of its edge's range: the same points at the same parameters
(:math:`P + tD` is affine in :math:`t`: poles :math:`P + aD`, :math:`P + bD`, knots :math:`a, b`), and, the result
being all B-splines, its pcurves too.
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

from OCP.BRep import BRep_Builder, BRep_Tool
from OCP.Geom2d import Geom2d_BSplineCurve, Geom2d_Line
from OCP.TopAbs import TopAbs_EDGE, TopAbs_FORWARD
from OCP.TopExp import TopExp_Explorer

from rbcad.occ._compat import Array1OfInteger, Array1OfPnt2d, Array1OfReal, topods_edge
from rbcad.occ.pcurve_pieces import untrimmed
from rbcad.occ.shapes import stored_pcurves

__all__ = ["segment", "straight_pcurves_as_bsplines"]


def segment(line: Any, first: float, last: float) -> Any:
    """The ``Geom2d_BSplineCurve`` of degree 1 that is ``line`` (a ``Geom2d_Line``) over ``[first, last]``."""
    poles = Array1OfPnt2d(1, 2)
    poles.SetValue(1, line.Value(first))
    poles.SetValue(2, line.Value(last))
    knots, multiplicities = Array1OfReal(1, 2), Array1OfInteger(1, 2)
    for k, knot in ((1, first), (2, last)):
        knots.SetValue(k, knot)
        multiplicities.SetValue(k, 2)
    return Geom2d_BSplineCurve(poles, knots, multiplicities, 1)


def _distinct_edges(face: Any) -> list[Any]:
    """The edges of ``face``, each once (a seam's two uses are one edge), FORWARD."""
    edges: list[Any] = []
    explorer = TopExp_Explorer(face, TopAbs_EDGE)
    while explorer.More():
        edge = topods_edge(explorer.Current())
        explorer.Next()
        if not any(edge.IsSame(other) for other in edges):
            edges.append(topods_edge(edge.Oriented(TopAbs_FORWARD)))
    return edges


def _straightened(pcurve: Any, first: float, last: float) -> Any:
    """``pcurve`` as :func:`segment` over ``[first, last]`` if it is a line, else ``pcurve`` itself."""
    line = untrimmed(pcurve) if pcurve is not None else None
    return segment(line, first, last) if isinstance(line, Geom2d_Line) else pcurve


def straight_pcurves_as_bsplines(faces: Iterable[Any]) -> int:
    """Every straight pcurve (a ``Geom2d_Line``, trimmed or not) of ``faces`` made the :func:`segment` of its edge's
    range on the face, in place; a degenerated edge's excepted (the reader places those apart, from the pole, and
    keeps a line there).  Returns how many pcurves changed, a seam's pair counted once."""
    builder = BRep_Builder()
    changed = 0
    for face in faces:
        for edge in _distinct_edges(face):
            if BRep_Tool.Degenerated_s(edge):
                continue
            first_pcurve, second_pcurve = stored_pcurves(edge, face)
            seam = bool(BRep_Tool.IsClosed_s(edge, face))
            pcurves = (first_pcurve, second_pcurve) if seam else (first_pcurve,)
            if not any(isinstance(untrimmed(p), Geom2d_Line) for p in pcurves if p is not None):
                continue
            low, high = BRep_Tool.Range_s(edge, face)
            tolerance = BRep_Tool.Tolerance_s(edge)
            if seam:
                builder.UpdateEdge(edge, _straightened(first_pcurve, low, high), _straightened(second_pcurve, low, high), face, tolerance)
            else:
                builder.UpdateEdge(edge, _straightened(first_pcurve, low, high), face, tolerance)
            builder.Range(edge, face, low, high)
            changed += 1
    return changed
