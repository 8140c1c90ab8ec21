"""The same five parts as ``build123d_parts.py``, in CadQuery, from rbcad circles or (``native=True``) CadQuery's own.

rbcad's side uses the ``Workplane.rationalCircle`` plugin, ``rbcad.cadquery.arc_edge`` and, to pick edges by radius,
``rbcad.cadquery.circle_radius``; :func:`flange` cuts its holes with ``cutBlind``, :func:`hub_flange` with
``cutThruAll`` (which rbcad's circles survive: docs/opencascade.md §14).
"""

from __future__ import annotations

import math

import cadquery as cq

import rbcad.cadquery  # noqa: F401 - registers Workplane.rationalCircle
from rbcad.cadquery import arc_edge, circle_radius

__all__ = ["flange", "hub_flange", "slot_plate", "pulley", "bent_pipe"]


def _circle(workplane: cq.Workplane, radius: float, native: bool) -> cq.Workplane:
    return workplane.circle(radius) if native else workplane.rationalCircle(radius)


def flange(native: bool = False, fillet_radius: float = 0.0, chamfer_length: float = 0.0) -> cq.Solid:
    """Disc r 50, six bolt holes r 5 on a circle r 35, bore r 15, thickness 10 (mm)."""
    part = _circle(cq.Workplane(), 50, native).extrude(10)
    part = _circle(part.faces(">Z").workplane().polarArray(35, 0, 360, 6), 5, native).cutBlind(-10)
    part = _circle(part.faces(">Z").workplane(), 15, native).cutBlind(-10)
    if fillet_radius:
        part = (
            part.faces(">Z")
            .edges(cq.selectors.RadiusNthSelector(-1) if native else cq.selectors.LengthNthSelector(-1))
            .fillet(fillet_radius)
        )
    if chamfer_length:
        bore = [e for e in part.faces(">Z").edges().vals() if abs(e.Length() - 2 * math.pi * 15) < 1e-6]
        part = part.newObject(bore).chamfer(chamfer_length)
    return part.val()


def hub_flange(native: bool = False) -> cq.Solid:
    """A flange as a user writes it: plate r 60 x 10, hub r 30 rising 15 more, bore r 20 through, six holes r 5.5 on
    a circle r 45, a fillet r 4 where the hub meets the plate, a chamfer 1.5 on the bore's top edge (mm)."""

    def radius(edge: cq.Edge) -> float:  # 0 for an edge that is not a circle
        return (edge.radius() if edge.geomType() == "CIRCLE" else 0.0) if native else (circle_radius(edge) or 0.0)

    part = _circle(_circle(cq.Workplane(), 60, native), 20, native).extrude(10)  # two circles: a ring
    part = _circle(_circle(part.faces(">Z").workplane(), 30, native), 20, native).extrude(15)
    part = _circle(part.faces("<Z").workplane().polarArray(45, 0, 360, 6), 5.5, native).cutThruAll()
    hub = [e for e in part.edges().vals() if abs(e.Center().z - 10) < 1e-6 and abs(radius(e) - 30) < 1e-6]
    part = part.newObject(hub).fillet(4)
    bore = [e for e in part.faces(">Z").edges().vals() if abs(radius(e) - 20) < 1e-6]
    return part.newObject(bore).chamfer(1.5).val()


def slot_plate(native: bool = False) -> cq.Solid:
    """Plate 100 x 60 x 8 with a through slot: centres 40 apart, width 12."""
    plate = cq.Workplane().box(100, 60, 8)
    if native:
        return plate.faces(">Z").workplane().slot2D(52, 12).cutBlind(-8).val()
    edges = [
        arc_edge(6, (20, 0, 4), (0, 0, 1), -90, 90),
        cq.Edge.makeLine(cq.Vector(20, 6, 4), cq.Vector(-20, 6, 4)),
        arc_edge(6, (-20, 0, 4), (0, 0, 1), 90, 270),
        cq.Edge.makeLine(cq.Vector(-20, -6, 4), cq.Vector(20, -6, 4)),
    ]
    slot = cq.Solid.extrudeLinear(cq.Face.makeFromWires(cq.Wire.assembleEdges(edges)), cq.Vector(0, 0, -8))
    return plate.cut(slot).val()


def pulley(native: bool = False) -> cq.Solid:
    """A hub r 10 .. 40, width 20, with a half-circle groove r 5 in its rim, revolved about z."""
    groove = (
        cq.Edge.makeThreePointArc(cq.Vector(40, 0, 5), cq.Vector(35, 0, 10), cq.Vector(40, 0, 15))
        if native
        else arc_edge(5, (40, 0, 10), (0, -1, 0), 90, 270, xdir=(1, 0, 0))
    )
    points = [(10, 0), (40, 0), (40, 5)], [(40, 15), (40, 20), (10, 20), (10, 0)]
    edges = [cq.Edge.makeLine(cq.Vector(a[0], 0, a[1]), cq.Vector(b[0], 0, b[1])) for a, b in zip(points[0], points[0][1:])]
    edges.append(groove)
    edges += [cq.Edge.makeLine(cq.Vector(a[0], 0, a[1]), cq.Vector(b[0], 0, b[1])) for a, b in zip(points[1], points[1][1:])]
    face = cq.Face.makeFromWires(cq.Wire.assembleEdges(edges))
    return cq.Solid.revolve(face, 360, cq.Vector(0, 0, 0), cq.Vector(0, 0, 1))


def bent_pipe(native: bool = False) -> cq.Solid:
    """A pipe r 10, wall 2, bent through 90 degrees about z at bend radius 40, open at both ends."""
    section = _circle(cq.Workplane("XZ").center(40, 0), 10, native)
    elbow = section.revolve(90, (-40, 0, 0), (-40, 1, 0))
    return elbow.faces("%PLANE").shell(-2).val()
