"""Five everyday parts in build123d, each built from rbcad circles and, with ``native=True``, from build123d's own.

The twins differ only in the circle objects: ``RationalDisc``/``RationalArc``/``RationalCircle`` against
``Circle``/``CenterArc``.  Used by ``tests/test_parts.py`` (validity, face counts, OpenCascade's own volumes,
STEP round trips) and ``scripts/bench_parts.py`` (build, boolean and fillet times, STEP sizes).

* :func:`flange` — builder mode: a disc with a bolt circle of six holes and a bore, extruded; optionally a
  fillet on the rim and a chamfer on the bore.
* :func:`hub_flange` — builder mode: the same with a hub, a fillet where the hub meets the plate and a chamfer on
  the bore (the edges chosen by radius: ``Edge.radius``, ``rbcad.build123d.circle_radius``).
* :func:`slot_plate` — builder mode: a plate with a through slot of two half-circle arcs and two lines.
* :func:`pulley` — algebra mode: a grooved profile (a half-circle groove) revolved about the axis.
* :func:`bent_pipe` — algebra mode: a disc revolved through 90 degrees into an elbow, shelled to a wall.
"""

from __future__ import annotations

import math

from build123d import (
    Axis,
    Box,
    BuildLine,
    BuildPart,
    BuildSketch,
    CenterArc,
    Circle,
    Edge,
    GeomType,
    Line,
    Mode,
    Plane,
    PolarLocations,
    Pos,
    SortBy,
    chamfer,
    extrude,
    fillet,
    make_face,
    offset,
    revolve,
)

from rbcad.build123d import RationalArc, RationalDisc, circle_radius

__all__ = [
    "flange",
    "hub_flange",
    "slot_plate",
    "pulley",
    "bent_pipe",
    "FLANGE_VOLUME",
    "SLOT_PLATE_VOLUME",
    "PULLEY_VOLUME",
    "BENT_PIPE_VOLUME",
]

#: Exact volumes (no fillet, no chamfer), mm^3.
FLANGE_VOLUME = math.pi * (50**2 - 6 * 5**2 - 15**2) * 10
SLOT_PLATE_VOLUME = (100 * 60 - (40 * 12 + math.pi * 6**2)) * 8
PULLEY_VOLUME = math.pi * (40**2 - 10**2) * 20 - 2 * math.pi * (40 - 4 * 5 / (3 * math.pi)) * (math.pi * 5**2 / 2)
BENT_PIPE_VOLUME = math.pi * (10**2 - 8**2) * 40 * math.pi / 2


def flange(native: bool = False, fillet_radius: float = 0.0, chamfer_length: float = 0.0):
    """Disc r 50, six bolt holes r 5 on a circle r 35, bore r 15, thickness 10 (mm)."""
    disc = Circle if native else RationalDisc
    with BuildPart() as part:
        with BuildSketch():
            disc(50)
            with PolarLocations(35, 6):
                disc(5, mode=Mode.SUBTRACT)
            disc(15, mode=Mode.SUBTRACT)
        extrude(amount=10)
        if fillet_radius:
            fillet(part.edges().group_by(Axis.Z)[-1].sort_by(SortBy.LENGTH)[-1], fillet_radius)
        if chamfer_length:
            top = part.edges().group_by(Axis.Z)[-1]
            chamfer([e for e in top if abs(e.length - 2 * math.pi * 15) < 1e-6], chamfer_length)
    return part.part


def hub_flange(native: bool = False):
    """A flange as a user writes it: plate r 60 x 10, hub r 30 rising 15 more, bore r 20 through, six holes r 5.5 on
    a circle r 45, a fillet r 4 where the hub meets the plate, a chamfer 1.5 on the bore's top edge (mm)."""
    disc = Circle if native else RationalDisc

    def radius(edge: Edge) -> float:  # 0 for an edge that is not a circle
        return (edge.radius if edge.geom_type == GeomType.CIRCLE else 0.0) if native else (circle_radius(edge, 0.0) or 0.0)

    with BuildPart() as part:
        with BuildSketch():
            disc(60)
            with PolarLocations(45, 6):
                disc(5.5, mode=Mode.SUBTRACT)
            disc(20, mode=Mode.SUBTRACT)
        extrude(amount=10)
        with BuildSketch(Plane.XY.offset(10)):
            disc(30)
            disc(20, mode=Mode.SUBTRACT)
        extrude(amount=15)
        fillet([e for e in part.edges() if abs(e.center().Z - 10) < 1e-6 and abs(radius(e) - 30) < 1e-6], 4)
        chamfer([e for e in part.edges().group_by(Axis.Z)[-1] if abs(radius(e) - 20) < 1e-6], 1.5)
    return part.part


def slot_plate(native: bool = False):
    """Plate 100 x 60 x 8 with a through slot: centres 40 apart, width 12 (two half circles r 6 and two lines)."""
    with BuildPart() as part:
        Box(100, 60, 8)
        with BuildSketch(Plane.XY.offset(4)):
            with BuildLine():
                if native:
                    CenterArc((20, 0), 6, -90, 180)
                    CenterArc((-20, 0), 6, 90, 180)
                else:
                    RationalArc((20, 0), 6, -90, 180)
                    RationalArc((-20, 0), 6, 90, 180)
                Line((20, 6), (-20, 6))
                Line((-20, -6), (20, -6))
            make_face()
        extrude(amount=-8, mode=Mode.SUBTRACT)
    return part.part


def pulley(native: bool = False):
    """A hub r 10 .. 40, width 20, with a half-circle groove r 5 in its rim, revolved about z (algebra mode)."""
    with BuildSketch(Plane.XZ) as profile:
        with BuildLine():
            Line((10, 0), (40, 0))
            Line((40, 0), (40, 5))
            (CenterArc if native else RationalArc)((40, 10), 5, 270, -180)
            Line((40, 15), (40, 20))
            Line((40, 20), (10, 20))
            Line((10, 20), (10, 0))
        make_face()
    return revolve(profile.sketch, Axis.Z)


def bent_pipe(native: bool = False):
    """A pipe r 10, wall 2, bent through 90 degrees about z at bend radius 40, open at both ends (algebra mode)."""
    disc = (Circle if native else RationalDisc)(10)
    section = Plane.XZ * Pos(40, 0) * disc
    elbow = revolve(section, Axis.Z, 90)
    ends = elbow.faces().filter_by(lambda f: f.geom_type.name == "PLANE")
    return offset(elbow, amount=-2, openings=ends)
