r"""A STEP model's natural bounds written as edge loops wherever a face has other bounds beside them.

OpenCascade's writer (``TopoDSToStep_MakeStepWire``) writes a wire whose edges, degenerate ones left out, are one
seam edge used once each way (the natural boundary of a sphere-like face: a surface closed in one direction with
poles in the other) as a ``VERTEX_LOOP``, the ISO 10303-42 way of saying "the whole surface" for a face with one
bound.  Its reader (``StepToTopoDS_TranslateFace``) reads a ``VERTEX_LOOP`` so only when it is the face's single
bound; beside a hole it becomes a wire of one vertex, and shape healing keeps the hole as the face's only boundary
and may turn it outer: a B-spline face of ``trj4_k1_geo-pe-214.stp`` (a sphere of radius 5.08 mm with a hole) is
read back as the hole's cap, 275.649 -> 48.644 mm², a valid file and no message (OCP 7.9 and 8.0; OpenCascade's
own ``BRepBuilderAPI_NurbsConvert`` and writer lose it the same way: docs/opencascade.md §45).

:func:`natural_bounds_as_edge_loops` writes each such bound as the ``EDGE_LOOP`` of its seam: the seam edge once
each way, as an ``EDGE_CURVE`` on a ``SEAM_CURVE`` with its two pcurves, on the face's vertices already written
(what the writer writes for a seam in any other wire), and takes the ``VERTEX_LOOP`` out of the model.  The reader
puts the degenerate edges back at the poles.
"""

from __future__ import annotations

import math
from typing import Any

from OCP.BRep import BRep_Tool
from OCP.Geom2d import Geom2d_BezierCurve, Geom2d_TrimmedCurve
from OCP.Geom2dConvert import Geom2dConvert
from OCP.GeomConvert import GeomConvert_Units
from OCP.GeomToStep import GeomToStep_MakeCurve
from OCP.Interface import Interface_Static
from OCP.Precision import Precision
from OCP.ShapeFix import ShapeFix_Wire
from OCP.STEPConstruct import STEPConstruct
from OCP.StepData import StepData_Factors
from OCP.StepGeom import (
    StepGeom_GeometricRepresentationContextAndParametricRepresentationContext,
    StepGeom_Pcurve,
    StepGeom_PcurveOrSurface,
    StepGeom_SeamCurve,
)
from OCP.StepRepr import StepRepr_DefinitionalRepresentation
from OCP.StepShape import StepShape_EdgeLoop, StepShape_FaceSurface, StepShape_OrientedEdge, StepShape_VertexLoop
from OCP.TCollection import TCollection_HAsciiString
from OCP.TopAbs import TopAbs_EDGE, TopAbs_FACE, TopAbs_FORWARD, TopAbs_VERTEX, TopAbs_WIRE
from OCP.TopExp import TopExp_Explorer
from OCP.TopLoc import TopLoc_Location
from OCP.TopoDSToStep import TopoDSToStep_MakeStepEdge, TopoDSToStep_Tool

from rbcad.errors import OpenCascadeError
from rbcad.occ._compat import topods_edge, topods_face, topods_wire
from rbcad.occ.shapes import distinct

try:  # OCP >= 8.0
    from OCP.collections import HArray1_StepGeom_PcurveOrSurface as PcurvesOrSurfaces
    from OCP.collections import HArray1_StepRepr_RepresentationItem as RepresentationItems
    from OCP.collections import HArray1_StepShape_OrientedEdge as OrientedEdges
except ImportError:  # OCP 7.9
    from OCP.StepGeom import StepGeom_HArray1OfPcurveOrSurface as PcurvesOrSurfaces
    from OCP.StepRepr import StepRepr_HArray1OfRepresentationItem as RepresentationItems
    from OCP.StepShape import StepShape_HArray1OfOrientedEdge as OrientedEdges

__all__ = ["natural_bounds_as_edge_loops"]


def natural_bounds_as_edge_loops(writer: Any, shape: Any) -> int:
    """Write as an ``EDGE_LOOP`` every ``VERTEX_LOOP`` that ``writer`` (a ``STEPControl_Writer`` after its
    ``Transfer`` of ``shape``, before its model is printed) wrote beside another bound of a face; the number of
    loops written anew (see the module)."""

    model = writer.Model()
    finder = writer.WS().TransferWriter().FinderProcess()
    rewritten = 0
    for face in distinct(shape, TopAbs_FACE):
        wires = distinct(face, TopAbs_WIRE)
        face_entity = _written(finder, face) if len(wires) > 1 else None
        if not isinstance(face_entity, StepShape_FaceSurface):
            continue
        for wire in wires:
            vertex_loop = _written(finder, wire)
            bound = _bound_of(face_entity, vertex_loop) if isinstance(vertex_loop, StepShape_VertexLoop) else None
            if bound is not None:
                edge_loop = _seam_edge_loop(model, finder, face, wire, face_entity.FaceGeometry())
                bound.SetBound(edge_loop)
                _replace(model, vertex_loop, edge_loop)
                rewritten += 1
    return rewritten


def _written(finder: Any, shape: Any) -> Any:
    """The STEP entity the writer made of ``shape``, or None."""

    return STEPConstruct.FindEntity_s(finder, shape, TopLoc_Location())


def _bound_of(face_entity: Any, loop: Any) -> Any:
    """The ``FACE_BOUND`` of ``face_entity`` whose loop is ``loop`` (told apart by identity), or None."""

    bounds = [face_entity.BoundsValue(k) for k in range(1, face_entity.NbBounds() + 1)]
    return next((bound for bound in bounds if bound.Bound() is loop), None)


def _seam_edge_loop(model: Any, finder: Any, face: Any, wire: Any, step_surface: Any) -> Any:
    """The ``EDGE_LOOP`` of ``wire``'s non-degenerate edges in ``face``, in the order and orientation the writer
    gives any wire (``ShapeFix_Wire.FixReorder`` of the wire taken forward), each edge once with its pcurves."""

    forward_face = topods_face(face.Oriented(TopAbs_FORWARD))
    factors = _factors(model)
    tool = TopoDSToStep_Tool(model)
    tool.SetCurrentFace(forward_face)
    tool.SetCurrentWire(wire)
    for vertex in distinct(wire, TopAbs_VERTEX):  # the vertices already written, shared with the other faces
        written = _written(finder, vertex)
        if written is not None:
            tool.Bind(vertex, written)
    reorder = ShapeFix_Wire(topods_wire(wire.Oriented(TopAbs_FORWARD)), forward_face, Precision.Confusion_s())
    reorder.FixReorder(True)
    ordered = reorder.WireData()
    uses: list[Any] = []
    made: list[tuple[Any, Any]] = []
    for k in range(1, ordered.NbEdges() + 1):
        edge = ordered.Edge(k)
        if BRep_Tool.Degenerated_s(edge):
            continue
        maker = TopoDSToStep_MakeStepEdge(edge, tool, finder, factors)
        if not maker.IsDone():
            raise OpenCascadeError("the STEP writer could not write a seam edge of a natural bound (TopoDSToStep_MakeStepEdge)")
        edge_entity = maker.Value()
        if not any(known is edge_entity for _, known in made):
            made.append((edge, edge_entity))
        use = StepShape_OrientedEdge()
        use.Init(TCollection_HAsciiString(""), edge_entity, edge.Orientation() == TopAbs_FORWARD)
        uses.append(use)
    for edge, edge_entity in made:
        _add_pcurves(edge_entity.EdgeGeometry(), edge, forward_face, step_surface, factors)
    array = OrientedEdges(1, len(uses))
    for k, use in enumerate(uses, start=1):
        array.SetValue(k, use)
    loop = StepShape_EdgeLoop()
    loop.Init(TCollection_HAsciiString(""), array)
    return loop


def _factors(model: Any) -> Any:
    """The unit factors the writer's actor uses (``STEPControl_ActorWrite``): the model's length unit over the
    session's, radians or degrees as ``step.angleunit.mode`` says."""

    factors = StepData_Factors()
    degrees = Interface_Static.IVal_s("step.angleunit.mode") > 1
    factors.InitializeFactors(model.WriteLengthUnit() / model.LocalLengthUnit(), math.pi / 180 if degrees else 1.0, 1.0)
    return factors


def _add_pcurves(curve: Any, edge: Any, face: Any, step_surface: Any, factors: Any) -> None:
    """Give the writer's ``SURFACE_CURVE`` / ``SEAM_CURVE`` ``curve`` of ``edge`` its pcurve on ``face`` at each use
    of the edge in ``face``, as ``TopoDSToStep_MakeStepFace`` does (the first in both places of a seam, the second
    in the second)."""

    surface = BRep_Tool.Surface_s(face)
    explorer = TopExp_Explorer(face, TopAbs_EDGE)
    while explorer.More():
        use = topods_edge(explorer.Current())
        if use.IsSame(edge):
            pcurve = BRep_Tool.CurveOnSurface_s(use, face, 0.0, 0.0).Copy()
            if isinstance(pcurve, (Geom2d_TrimmedCurve, Geom2d_BezierCurve)):
                pcurve = Geom2dConvert.CurveToBSplineCurve_s(pcurve)
            in_units = GeomConvert_Units.RadianToDegree_s(pcurve, surface, factors.LengthFactor(), factors.FactorRadianDegree())
            _set_pcurve(curve, _pcurve_entity(GeomToStep_MakeCurve(in_units, factors).Value(), step_surface))
        explorer.Next()


def _pcurve_entity(step_curve: Any, step_surface: Any) -> Any:
    """A ``PCURVE`` of the 2-D ``step_curve`` on ``step_surface``, in its definitional representation."""

    items = RepresentationItems(1, 1)
    items.SetValue(1, step_curve)
    context = StepGeom_GeometricRepresentationContextAndParametricRepresentationContext()
    context.Init(TCollection_HAsciiString("2D SPACE"), TCollection_HAsciiString(""), 2)
    representation = StepRepr_DefinitionalRepresentation()
    representation.Init(TCollection_HAsciiString(""), items, context)
    pcurve = StepGeom_Pcurve()
    pcurve.Init(TCollection_HAsciiString(""), step_surface, representation)
    return pcurve


def _set_pcurve(curve: Any, pcurve: Any) -> None:
    """Put ``pcurve`` in ``curve``'s associated geometry: its first in both places of a seam, a second in the
    second."""

    geometry = curve.AssociatedGeometry()
    if geometry is None:
        geometry = PcurvesOrSurfaces(1, 2)
    item = StepGeom_PcurveOrSurface()
    item.SetValue(pcurve)
    if geometry.Value(1).IsNull():
        geometry.SetValue(1, item)
        if isinstance(curve, StepGeom_SeamCurve):
            geometry.SetValue(2, item)
    else:
        geometry.SetValue(2, item)
    curve.SetAssociatedGeometry(geometry)


def _replace(model: Any, old: Any, new: Any) -> None:
    """Put ``new`` and what it refers to in ``model``, and ``old`` out of it.

    ``Interface_InterfaceModel.ReplaceEntity`` is given its slot (found by identity: ``Number`` of an entity passed
    from Python answers 0, OCP 7.9 and 8.0); it receives a null entity from Python as well, which empties the slot
    (the printer skips it), so ``new`` is added where it is not in the slot.  ``AddWithRefs`` of one argument adds
    an entity and, recursively, what it refers to that the model lacks.
    """

    model.AddWithRefs(new)
