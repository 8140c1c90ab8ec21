"""rbcad.cadquery: exact cq.Edge / cq.Wire objects usable with cq.Workplane (tested in .venv-cadquery)."""

from __future__ import annotations

import math

import pytest

cq = pytest.importorskip("cadquery")

from rbcad import (
    ParameterRangeError,
    circles,
)
from rbcad.cadquery import arc_edge, circle_edge, to_edge, to_edges, to_wire
from rbcad.occ.compare import compare_edge


def test_circle_edge_is_exact_on_any_plane() -> None:
    edge = circle_edge(10, (1, 2, 3), (0, 1, 0), degree=6)
    assert isinstance(edge, cq.Edge) and edge.isValid() and edge.geomType() == "BSPLINE"
    assert compare_edge(edge, (1, 2, 3), (0, 1, 0), 10).within(10)


def test_workplane_extrudes_a_rational_disc() -> None:
    edge = circle_edge(5, degree=5)
    solid = cq.Workplane().add(cq.Wire.assembleEdges([edge])).toPending().extrude(3).val()
    assert isinstance(solid, cq.Solid) and solid.isValid()
    face = cq.Face.makeFromWires(cq.Wire.assembleEdges([edge]))
    assert face.isValid()


def test_arcs_and_wires() -> None:
    arc = arc_edge(4, angle1=10, angle2=250, degree=4)
    report = compare_edge(arc, (0, 0, 0), (0, 0, 1), 4)
    assert report.within(4) and report.sweep == pytest.approx(math.radians(240), abs=1e-12)
    wire = to_wire(circles.quadratic_circle(3), representation="per-span")
    assert isinstance(wire, cq.Wire) and len(wire.Edges()) == 3 and wire.IsClosed()
    assert len(to_edges(circles.quadratic_circle(5))) == 5
    assert isinstance(to_edge(circles.arc(1.0, 7), (0, 0, 1), (1, 0, 0), (0, 1, 0)), cq.Edge)


def test_bad_inputs() -> None:
    with pytest.raises(ParameterRangeError, match="radius must be > 0"):
        circle_edge(-1)
    with pytest.raises(ParameterRangeError, match="multiple of 360"):
        arc_edge(1, angle1=0, angle2=360)


def test_faces() -> None:
    from rbcad.cadquery import to_face

    ring = to_face(circles.circle(6, radius=5), [circles.circle(6, radius=1)], (0, 0, 2), (0, 1, 0))
    assert ring.isValid() and len(ring.innerWires()) == 1


def test_cadquery_solids() -> None:
    from rbcad.cadquery import solid
    from rbcad.occ.compare import compare_solid

    sphere = solid("sphere", 2.0, nurbs=True)
    assert isinstance(sphere, cq.Solid) and sphere.isValid()
    assert compare_solid(sphere, cq.Solid.makeSphere(2.0, angleDegrees1=-90), samples=8, native_samples=4).within(4)
    with pytest.raises(ParameterRangeError, match="kind must be one of"):
        solid("cube", 1.0)


# ------------------------------------------------- the Workplane plugin and CadQuery's own numbers
def test_workplane_rational_circle_extrudes_with_cadquerys_volume_right() -> None:
    import rbcad.cadquery  # noqa: F401 - registers Workplane.rationalCircle

    solid = cq.Workplane().rationalCircle(10, degree=6).extrude(3).val()
    assert solid.isValid() and abs(solid.Volume() - math.pi * 300) / (math.pi * 300) <= 1e-12
    default = cq.Workplane("XZ").rationalCircle(10).extrude(3).val()
    assert abs(default.Volume() - math.pi * 300) / (math.pi * 300) <= 1e-12
    assert abs(default.Area() - (2 * math.pi * 100 + 2 * math.pi * 10 * 3)) / default.Area() <= 1e-12


def test_workplane_rational_circle_under_push_points_and_polar_array() -> None:
    pushed = cq.Workplane().pushPoints([(0, 0), (20, 0), (0, 20)]).rationalCircle(3).extrude(2)
    assert len(pushed.vals()) == 1 and len(pushed.val().Solids()) == 3
    assert abs(pushed.val().Volume() - 3 * math.pi * 9 * 2) / (54 * math.pi) <= 1e-12
    flange = cq.Workplane().rationalCircle(50).extrude(10).faces(">Z").workplane().polarArray(35, 0, 360, 6).rationalCircle(5).cutBlind(-10)
    flange = flange.faces(">Z").workplane().rationalCircle(15).cutBlind(-10)
    twin = cq.Workplane().circle(50).extrude(10).faces(">Z").workplane().polarArray(35, 0, 360, 6).circle(5).cutBlind(-10)
    twin = twin.faces(">Z").workplane().circle(15).cutBlind(-10)
    exact = math.pi * (50**2 - 6 * 5**2 - 15**2) * 10
    ours, theirs = flange.val(), twin.val()
    assert ours.isValid() and len(ours.Faces()) == len(theirs.Faces())
    assert abs(ours.Volume() - exact) / exact <= 1e-12 and abs(theirs.Volume() - exact) / exact <= 1e-12


def test_workplane_rational_circle_for_construction_and_errors() -> None:
    for method in ("circle", "rationalCircle"):  # the same behaviour as CadQuery's own circle
        construction = getattr(cq.Workplane(), method)(5, forConstruction=True)
        assert len(construction.vals()) == 1 and construction.ctx.pendingWires == []
        assert len(getattr(cq.Workplane(), method)(5).ctx.pendingWires) == 1
    with pytest.raises(ParameterRangeError, match="radius must be > 0"):
        cq.Workplane().rationalCircle(0)
    with pytest.raises(ParameterRangeError, match="representation must be one of"):
        cq.Workplane().rationalCircle(1, representation="fast")


def test_circle_radius_selects_rational_and_native_circles() -> None:
    from rbcad.cadquery import circle_radius

    part = cq.Workplane().rationalCircle(50).extrude(10).faces(">Z").workplane().circle(15).cutBlind(-10)
    radii = sorted(round(circle_radius(e, 0.0), 12) for e in part.faces(">Z").edges().vals())
    assert radii == [15.0, 50.0]
    assert circle_radius(cq.Edge.makeLine(cq.Vector(0, 0, 0), cq.Vector(1, 0, 0))) is None


@pytest.mark.cli
def test_the_plugins_docstring_example_runs_and_gives_the_exact_volume() -> None:
    """The example in ``rbcad.cadquery.workplane``'s docstring, run as written in a fresh interpreter (it once called
    ``cutThruAll``, which ends the process: docs/opencascade.md §14): exit 0, and CadQuery's own volume of the flange
    pi (50² - 6·5²) 10 within 1e-14 (measured 1.6e-16; degree 8 "measurable", docs/opencascade.md §12)."""
    import math
    import subprocess
    import sys
    import textwrap

    from rbcad.cadquery import workplane

    doc = workplane.__doc__ or ""
    block = []
    for line in doc.split("::\n", 1)[1].splitlines()[1:]:  # the indented block after "::"
        if line.strip() and not line.startswith("    "):
            break
        block.append(line)
    example = textwrap.dedent("\n".join(block))
    code = example.replace("flange.val().Volume()", "print(repr(flange.val().Volume()))  #")
    run = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert run.returncode == 0, run.stderr[-2000:]
    exact = math.pi * (50**2 - 6 * 5**2) * 10
    assert abs(float(run.stdout.strip().splitlines()[-1]) / exact - 1) < 1e-14
