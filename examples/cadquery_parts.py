"""The same four parts as ``build123d_parts.py``, in CadQuery, from rbcad circles or (``native=True``) CadQuery's own.

rbcad's side uses the ``Workplane.rationalCircle`` plugin and ``rbcad.cadquery.arc_edge``; holes are cut with
``cutBlind`` (CadQuery's ``cutThruAll`` crashes OpenCascade on any closed B-spline edge: docs/opencascade.md §14).
"""

from __future__ import annotations

import math

import cadquery as cq

import rbcad.cadquery  # noqa: F401 - registers Workplane.rationalCircle
from rbcad.cadquery import arc_edge

__all__ = ["flange", "slot_plate", "pulley", "bent_pipe"]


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
