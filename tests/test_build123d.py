"""rbcad.build123d: exact edges in builder and algebra mode, placement, wires, errors."""

from __future__ import annotations

import math
import re

import numpy as np
import pytest

build123d = pytest.importorskip("build123d")

from build123d import BuildLine, BuildPart, BuildSketch, Locations, Mode, Plane, Pos, extrude, make_face

from rbcad import (
    ParameterRangeError,
    ShapeError,
    circles,
)
from rbcad.build123d import RationalArc, RationalCircle, to_edge, to_edges, to_wire
from rbcad.occ.compare import compare_edge
from tests.helpers import known


def test_builder_mode_circle_is_exact() -> None:
    with BuildLine() as line:
        RationalCircle(10, degree=6)
    (edge,) = known(line.line).edges()
    assert edge.geom_type.name == "BSPLINE"
    assert compare_edge(edge, (0, 0, 0), (0, 0, 1), 10).within(10)


def test_builder_mode_with_locations_and_planes() -> None:
    with BuildLine() as line, Locations((5, 0), (0, 5)):
        RationalCircle(1, degree=5)
    edges = known(line.line).edges()
    assert len(edges) == 2
    for centre in [(5, 0, 0), (0, 5, 0)]:  # (build123d's own centre of mass is off by ~4e-7 here)
        assert sum(compare_edge(e, centre, (0, 0, 1), 1).within(5) for e in edges) == 1
    with BuildLine(Plane.XZ) as vertical:
        RationalCircle(2, degree=8)
    (edge,) = known(vertical.line).edges()
    assert compare_edge(edge, (0, 0, 0), tuple(Plane.XZ.z_dir), 2).within(2)
    with BuildLine() as private:
        RationalCircle(1, mode=Mode.PRIVATE)
    assert private.line is None or len(private.line.edges()) == 0


def test_algebra_mode_and_named_constructions() -> None:
    circle = Plane.XZ * RationalCircle(3, construction="quartic-circle", x1=0.2, w2=1.0)
    assert compare_edge(circle, (0, 0, 0), (0, 1, 0), 3).within(3)
    moved = Pos(1, 2, 3) * RationalCircle(4, degree=12)
    assert compare_edge(moved, (1, 2, 3), (0, 0, 1), 4).within(4)
    arc = RationalArc((1, 2, 0), 5, 30, 200, degree=4)
    report = compare_edge(arc, (1, 2, 0), (0, 0, 1), 5)
    assert report.within(5) and abs(report.sweep - math.radians(200)) <= 1e-12
    assert np.allclose(tuple(arc.start_point()), (1 + 5 * math.cos(math.radians(30)), 2 + 2.5, 0), atol=1e-14)
    clockwise = RationalArc((0, 0, 0), 2, 90, -120, degree=3)
    assert compare_edge(clockwise, (0, 0, 0), (0, 0, 1), 2).sweep == pytest.approx(-math.radians(120), abs=1e-12)


def test_sketch_and_solid_from_a_rational_circle() -> None:
    with BuildPart() as part:
        with BuildSketch():
            with BuildLine():
                RationalCircle(3, degree=6)
            make_face()
        extrude(amount=2)
    assert known(part.part).is_valid
    assert len(known(part.part).solids()) == 1


def test_edges_wires_and_planes() -> None:
    spline = circles.quadratic_circle(4)
    assert len(to_edges(spline)) == 4
    wire = to_wire(spline, Plane.YZ, representation="per-span")
    assert wire.is_closed and len(wire.edges()) == 4
    edge = to_edge(circles.circle(6, radius=2), Plane(origin=(1, 1, 1), z_dir=(1, 1, 0)))
    assert compare_edge(edge, (1, 1, 1), (1, 1, 0), 2).within(2)
    periodic = to_edge(circles.circle(6), periodic=True)
    assert periodic.wrapped is not None


def test_bad_inputs() -> None:
    with pytest.raises(ParameterRangeError, match="radius must be > 0"):
        RationalCircle(0)
    with pytest.raises(ParameterRangeError, match="arc_size must lie in"):
        RationalArc((0, 0, 0), 1, 0, 360)
    with pytest.raises(ParameterRangeError, match="unknown construction"):
        RationalCircle(1, construction="nope")
    with pytest.raises(ParameterRangeError, match="makes an arc"):
        RationalCircle(1, construction="cubic-arc")
    with pytest.raises(ParameterRangeError, match=re.escape("degree must lie in [2, 12], got 13")):
        RationalCircle(1, degree=13)
    with pytest.raises(ShapeError, match="build123d Plane"):
        to_edge(circles.circle(6), "XY")  # type: ignore[arg-type]  # a name, not a Plane, on purpose: the error is the test


def test_disc_and_annulus_faces() -> None:
    from rbcad import NotPlanarError, RationalBezier
    from rbcad.build123d import to_face

    disc = to_face(circles.circle(6, radius=3), plane=Plane.XZ)
    assert disc.is_valid and abs(disc.normal_at().Y) == pytest.approx(1)
    ring = to_face(circles.circle(8, radius=5), [circles.circle(5, radius=2)], Plane(origin=(0, 0, 4)))
    assert ring.is_valid and len(ring.inner_wires()) == 1
    skew = RationalBezier([[0, 0, 0], [1, 0, 0], [1, 1, 0], [1, 1, 1], [0, 0, 0]])
    with pytest.raises(NotPlanarError, match="not planar"):
        to_face(skew)
    with pytest.raises(ShapeError, match="closed"):
        to_face(circles.arc(2.0, 4))


def test_build123d_solids_against_build123d_primitives() -> None:
    from build123d import Align, Cone, Cylinder, Solid, Sphere, Torus

    from rbcad.build123d import solids
    from rbcad.occ.compare import compare_solid

    base = (Align.CENTER, Align.CENTER, Align.MIN)
    pairs = [
        (solids.cylinder(2, 5, nurbs=True), Cylinder(2, 5, align=base)),
        (solids.cone(3, 1, 4), Cone(3, 1, 4, align=base)),
        (solids.sphere(3, nurbs=True), Sphere(3)),
        (solids.torus(5, 1.5, nurbs=True), Torus(5, 1.5)),
    ]
    for ours, native in pairs:
        assert isinstance(ours, Solid) and ours.is_valid
        assert compare_solid(ours, native, samples=8, native_samples=4).within(10)
    washer = solids.washer(10, 4, 2)
    assert isinstance(washer, Solid) and washer.volume == pytest.approx(math.pi * (100 - 16) * 2, rel=1e-4)


# ------------------------------------------------- OpenCascade's own numbers inside a build123d model
FLANGE_VOLUME = math.pi * (50**2 - 6 * 5**2 - 15**2) * 10


def test_flange_of_default_rational_discs_has_opencascades_volume_right() -> None:
    """The issue's bound: part.volume (BRepGProp, no eps) within 1e-12 of the exact volume, as the native twin
    (the flange of examples/build123d_parts.py: RationalDisc against build123d's Circle)."""
    import sys
    from pathlib import Path

    sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "examples"))
    import build123d_parts as parts

    part, twin = parts.flange(), parts.flange(native=True)
    assert part.is_valid and len(part.faces()) == len(twin.faces()) == 10
    assert abs(part.volume - FLANGE_VOLUME) / FLANGE_VOLUME <= 1e-12
    assert abs(part.area - twin.area) / twin.area <= 1e-12
    assert abs(part.volume - twin.volume) / twin.volume <= 1e-12


def test_flange_in_builder_line_mode_and_algebra_mode() -> None:
    from build123d import PolarLocations

    with BuildPart() as builder:
        with BuildSketch():
            with BuildLine():
                RationalCircle(50)
            make_face()
            for k in range(6):
                with BuildLine():
                    RationalCircle(5, center=(35 * math.cos(k * math.pi / 3), 35 * math.sin(k * math.pi / 3)))
                make_face(mode=Mode.SUBTRACT)
            with BuildLine():
                RationalCircle(15)
            make_face(mode=Mode.SUBTRACT)
        extrude(amount=10)
    assert len(known(builder.part).faces()) == 10
    assert abs(known(builder.part).volume - FLANGE_VOLUME) / FLANGE_VOLUME <= 1e-12

    from rbcad.build123d import RationalDisc

    sketch = RationalDisc(50) - PolarLocations(35, 6) * RationalDisc(5) - RationalDisc(15)
    part = extrude(sketch, 10)
    assert part.is_valid and abs(part.volume - FLANGE_VOLUME) / FLANGE_VOLUME <= 1e-12


def test_rational_disc_honours_locations_align_and_mode() -> None:
    from build123d import Align, GridLocations

    from rbcad.build123d import RationalDisc

    with BuildSketch() as grid, GridLocations(20, 20, 2, 2):
        RationalDisc(5, degree=6)
    assert len(grid.sketch.faces()) == 4
    assert abs(grid.sketch.area - 4 * math.pi * 25) / (100 * math.pi) <= 1e-12
    with BuildSketch() as corner:
        RationalDisc(5, align=(Align.MIN, Align.MIN))
    box = corner.sketch.bounding_box()
    assert abs(box.min.X) <= 1e-6 and abs(box.max.X - 10) <= 1e-6  # (build123d boxes carry the 1e-7 tolerance)
    with BuildSketch() as washer:
        RationalDisc(10)
        RationalDisc(4, mode=Mode.SUBTRACT)
    assert abs(washer.sketch.area - math.pi * 84) / (84 * math.pi) <= 1e-12


def test_talk_forms_stay_one_keyword_away() -> None:
    """degree=2 and the quartic are still there; OpenCascade's own volume of their one-edge prism is off
    (3e-3 and 1e-10: the pinned traps in tests/test_occ_measurable.py); representation='per-span' fixes it."""
    from rbcad.build123d import RationalDisc

    exact = math.pi * 100 * 2
    quadratic = extrude(RationalDisc(10, degree=2), 2)
    assert 1e-3 < abs(quadratic.volume - exact) / exact < 1e-2
    split = extrude(RationalDisc(10, construction="quadratic-circle", pieces=8, representation="per-span"), 2)
    assert abs(split.volume - exact) / exact <= 1e-12
    quartic = extrude(RationalDisc(10, construction="quartic-circle"), 2)
    assert quartic.is_valid and abs(quartic.volume - exact) / exact < 1e-8


def test_representation_keyword_errors() -> None:
    from rbcad.build123d import RationalDisc

    with pytest.raises(ParameterRangeError, match="representation must be one of"):
        RationalCircle(1, representation="fast")
    with pytest.raises(ParameterRangeError, match="per-span"):
        RationalCircle(1, representation="per-span")
    with pytest.raises(ParameterRangeError, match="radius must be > 0"):
        RationalDisc(-1)


def test_circle_radius_selects_rational_and_native_circles() -> None:
    """build123d's Edge.radius (and so SortBy.RADIUS) knows native circles only: on an rbcad edge it raises
    ValueError (pinned); rbcad.build123d.circle_radius works on both, as a sort_by/filter_by key."""
    from build123d import Axis, Circle, Edge, SortBy

    from rbcad.build123d import RationalDisc, circle_radius

    part = extrude(RationalDisc(50) - RationalDisc(15), 10)
    top = part.edges().group_by(Axis.Z)[-1]
    with pytest.raises(ValueError, match="could not be reduced to a circle"):
        top.sort_by(SortBy.RADIUS)
    assert [round(circle_radius(e), 12) for e in top.sort_by(lambda e: circle_radius(e, 0.0))] == [15.0, 50.0]
    assert circle_radius(Circle(7).edges()[0]) == pytest.approx(7, rel=1e-15)
    assert circle_radius(RationalArc((0, 0), 3, 0, 120).edges()[0]) == pytest.approx(3, rel=1e-12)
    assert circle_radius(Edge.make_line((0, 0), (1, 0)), "no circle") == "no circle"


def test_help_on_each_objects_constructor_lists_its_own_parameters() -> None:
    """``help(RationalDisc.__init__)`` shows rbcad's parameters, not the docstring of build123d's base class."""
    import inspect

    from rbcad.build123d import RationalArc, RationalCircle, RationalDisc

    for cls in (RationalCircle, RationalArc, RationalDisc):
        doc = inspect.getdoc(cls.__init__) or ""
        assert doc == inspect.getdoc(cls) and "radius (float)" in doc and "Compound" not in doc, cls
