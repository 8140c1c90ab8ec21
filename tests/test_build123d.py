"""rbcad.build123d: exact edges in builder and algebra mode, placement, wires, errors."""

from __future__ import annotations

import math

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


def test_builder_mode_circle_is_exact():
    with BuildLine() as line:
        RationalCircle(10, degree=6)
    (edge,) = line.line.edges()
    assert edge.geom_type.name == "BSPLINE"
    assert compare_edge(edge, (0, 0, 0), (0, 0, 1), 10).within(10)


def test_builder_mode_with_locations_and_planes():
    with BuildLine() as line, Locations((5, 0), (0, 5)):
        RationalCircle(1, degree=5)
    edges = line.line.edges()
    assert len(edges) == 2
    for centre in [(5, 0, 0), (0, 5, 0)]:  # (build123d's own centre of mass is off by ~4e-7 here)
        assert sum(compare_edge(e, centre, (0, 0, 1), 1).within(5) for e in edges) == 1
    with BuildLine(Plane.XZ) as vertical:
        RationalCircle(2, degree=8)
    (edge,) = vertical.line.edges()
    assert compare_edge(edge, (0, 0, 0), tuple(Plane.XZ.z_dir), 2).within(2)
    with BuildLine() as private:
        RationalCircle(1, mode=Mode.PRIVATE)
    assert private.line is None or len(private.line.edges()) == 0


def test_algebra_mode_and_named_constructions():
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


def test_sketch_and_solid_from_a_rational_circle():
    with BuildPart() as part:
        with BuildSketch():
            with BuildLine():
                RationalCircle(3, degree=6)
            make_face()
        extrude(amount=2)
    assert part.part.is_valid
    assert len(part.part.solids()) == 1


def test_edges_wires_and_planes():
    spline = circles.quadratic_circle(4)
    assert len(to_edges(spline)) == 4
    wire = to_wire(spline, Plane.YZ, split_spans=True)
    assert wire.is_closed and len(wire.edges()) == 4
    edge = to_edge(circles.circle(6, radius=2), Plane(origin=(1, 1, 1), z_dir=(1, 1, 0)))
    assert compare_edge(edge, (1, 1, 1), (1, 1, 0), 2).within(2)
    periodic = to_edge(circles.circle(6), periodic=True)
    assert periodic.wrapped is not None


def test_bad_inputs():
    with pytest.raises(ParameterRangeError, match="radius must be > 0"):
        RationalCircle(0)
    with pytest.raises(ParameterRangeError, match="arc_size must lie in"):
        RationalArc((0, 0, 0), 1, 0, 360)
    with pytest.raises(ParameterRangeError, match="unknown construction"):
        RationalCircle(1, construction="nope")
    with pytest.raises(ParameterRangeError, match="makes an arc"):
        RationalCircle(1, construction="cubic-arc")
    with pytest.raises(ParameterRangeError, match="degree must be"):
        RationalCircle(1, degree=13)
    with pytest.raises(ShapeError, match="build123d Plane"):
        to_edge(circles.circle(6), "XY")


def test_disc_and_annulus_faces():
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


def test_build123d_solids_against_build123d_primitives():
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
