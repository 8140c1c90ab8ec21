"""Flat operands whose rbcad circles no other operand reaches (rbcad.occ.untouched): OpenCascade's own boolean, exact.

The decision is checked case by case (nested, apart, crossing, touching, coincident circles; lines and faces across a
circle; a curved face on an rbcad circle), and as a property: whichever way a twin operation goes, the area of its
result is the native twin's to 1e-12 — a crossing let through to OpenCascade's own boolean would be ~1e-9 off
(docs/opencascade.md §42).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

pytest.importorskip("OCP")

from OCP.BRepAlgoAPI import BRepAlgoAPI_Common, BRepAlgoAPI_Cut, BRepAlgoAPI_Fuse
from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeEdge, BRepBuilderAPI_MakeFace, BRepBuilderAPI_MakePolygon
from OCP.BRepGProp import BRepGProp
from OCP.BRepPrimAPI import BRepPrimAPI_MakePrism
from OCP.gp import gp_Ax2, gp_Circ, gp_Dir, gp_Pln, gp_Pnt, gp_Vec
from OCP.GProp import GProp_GProps

from rbcad import circles
from rbcad.occ._compat import ListOfShape
from rbcad.occ.faces import planar_face
from rbcad.occ.twins import TwinCommon, TwinCut, TwinFuse
from rbcad.occ.untouched import edges_only, kept_whole, untouched_on_planes

OPERATIONS = {"cut": (TwinCut, BRepAlgoAPI_Cut), "fuse": (TwinFuse, BRepAlgoAPI_Fuse), "common": (TwinCommon, BRepAlgoAPI_Common)}


def _disc(radius: float, center: tuple[float, float] = (0.0, 0.0), native: bool = False, z: float = 0.0) -> Any:
    if native:
        circle = BRepBuilderAPI_MakeEdge(gp_Circ(gp_Ax2(gp_Pnt(*center, z), gp_Dir(0, 0, 1)), radius)).Edge()
        from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeWire

        return BRepBuilderAPI_MakeFace(BRepBuilderAPI_MakeWire(circle).Wire(), True).Face()
    curve = circles.circle(8, radius=radius).place((center[0], center[1], z), (0, 0, 1), (1, 0, 0))
    return planar_face(curve)


def _rectangle(x0: float, y0: float, x1: float, y1: float) -> Any:
    polygon = BRepBuilderAPI_MakePolygon(gp_Pnt(x0, y0, 0), gp_Pnt(x1, y0, 0), gp_Pnt(x1, y1, 0), gp_Pnt(x0, y1, 0), True)
    return BRepBuilderAPI_MakeFace(polygon.Wire(), True).Face()


def _area(shape: Any) -> float:
    properties = GProp_GProps()
    BRepGProp.SurfaceProperties_s(shape, properties)
    return properties.Mass()


def _built(kind: Any, arguments: list[Any], tools: list[Any]) -> Any:
    listed = ListOfShape(), ListOfShape()
    for shape in arguments:
        listed[0].Append(shape)
    for shape in tools:
        listed[1].Append(shape)
    operation = kind()
    operation.SetArguments(listed[0])
    operation.SetTools(listed[1])
    operation.Build()
    assert operation.IsDone()
    return operation


def test_holes_inside_an_outline_are_untouched() -> None:
    holes = [_disc(5.0, (35 * math.cos(k * math.pi / 3), 35 * math.sin(k * math.pi / 3))) for k in range(6)]
    assert untouched_on_planes([_disc(50.0), *holes])
    assert untouched_on_planes([_disc(50.0), _disc(15.0)])  # rings about one centre
    assert untouched_on_planes([_rectangle(-60, -60, 60, 60), *holes])  # lines far from every circle


def test_discs_apart_are_untouched_and_crossing_or_touching_ones_are_not() -> None:
    assert untouched_on_planes([_disc(10.0), _disc(10.0, (25.0, 0.0))])
    assert not untouched_on_planes([_disc(10.0), _disc(10.0, (15.0, 0.0))])  # crossing
    assert not untouched_on_planes([_disc(10.0), _disc(10.0, (20.0, 0.0))])  # touching outside
    assert not untouched_on_planes([_disc(10.0), _disc(5.0, (5.0, 0.0))])  # touching inside
    assert not untouched_on_planes([_disc(10.0), _disc(10.0)])  # one circle twice
    assert not untouched_on_planes([_disc(10.0), _disc(10.0, native=True)])  # on a native circle


def test_an_edge_or_a_face_across_a_circle_touches_it() -> None:
    assert not untouched_on_planes([_rectangle(-5, -20, 5, 20), _disc(10.0)])  # the sides cross the circle
    assert not untouched_on_planes([_rectangle(0, 0, 10, 10), _disc(10.0, (0.0, 0.0))])  # a corner at the centre, sides across
    upright = BRepBuilderAPI_MakeFace(gp_Pln(gp_Pnt(0, 0, 0), gp_Dir(1, 0, 0)), -20, 20, -20, 20).Face()
    assert not untouched_on_planes([_disc(10.0), upright])  # a plane through the circle, not in its plane
    aside = BRepBuilderAPI_MakeFace(gp_Pln(gp_Pnt(30, 0, 0), gp_Dir(1, 0, 0)), -20, 20, -20, 20).Face()
    assert untouched_on_planes([_disc(10.0), aside])


def _placed(shape: Any, angle: float, offset: tuple[float, float, float], scale: float = 1.0) -> Any:
    """``shape`` placed by a location (its TShape shared, as ``Pos``/``PolarLocations`` place): a turn about z, a move,
    a scale."""
    from OCP.gp import gp_Ax1, gp_Trsf
    from OCP.TopLoc import TopLoc_Location

    turn, move = gp_Trsf(), gp_Trsf()
    turn.SetRotation(gp_Ax1(gp_Pnt(0, 0, 0), gp_Dir(0, 0, 1)), angle)
    move.SetTranslation(gp_Vec(*offset))
    placement = move.Multiplied(turn)
    if scale != 1.0:
        scaling = gp_Trsf()
        scaling.SetScale(gp_Pnt(0, 0, 0), scale)
        placement = placement.Multiplied(scaling)
    return shape.Moved(TopLoc_Location(placement))


def test_one_shape_placed_many_times_is_judged_in_each_placement() -> None:
    """A pattern's discs (one shape, six locations): inside the outline untouched; one placement across the rim
    touches it; a placement that scales goes to the twins (its circles are not the described ones)."""
    hole = _disc(5.0, (30.0, 0.0))
    pattern = [_placed(hole, k * math.pi / 3, (0.0, 0.0, 0.0)) for k in range(6)]
    assert untouched_on_planes([_disc(50.0), *pattern])
    assert not untouched_on_planes([_disc(50.0), *pattern, _placed(hole, 0.0, (-30.0, 48.0, 0.0))])
    assert not untouched_on_planes([_disc(50.0), _placed(hole, 0.0, (0.0, 0.0, 0.0), scale=0.5)])


def test_what_is_not_flat_or_not_rbcad_goes_elsewhere() -> None:
    prism = BRepPrimAPI_MakePrism(_disc(10.0), gp_Vec(0, 0, 5)).Shape()  # a lateral face on an rbcad circle
    assert not untouched_on_planes([prism, _disc(2.0, (0.0, 0.0), z=10.0)])
    assert not untouched_on_planes([_disc(10.0, native=True), _disc(2.0, native=True)])  # nothing rbcad


def test_untouched_operands_run_as_they_are_and_crossing_ones_on_twins() -> None:
    """The flat untouched case is OpenCascade's own boolean (no twin run), a crossing one the twins'; both exact."""
    plate, holes = _disc(50.0), [_disc(5.0, (35 * math.cos(k * math.pi / 3), 35 * math.sin(k * math.pi / 3))) for k in range(6)]
    operation = _built(TwinCut, [plate], holes)
    assert operation._rbcad_run is None
    exact = math.pi * (50**2 - 6 * 5**2)
    assert abs(_area(operation.Shape()) - exact) < 1e-14 * exact * 64
    crossing = _built(TwinCut, [_disc(10.0)], [_disc(10.0, (15.0, 0.0))])
    assert crossing._rbcad_run is not None


@settings(max_examples=40, deadline=None)
@given(
    st.floats(2.0, 30.0),
    st.floats(1.0, 30.0),
    st.floats(0.0, 70.0),
    st.floats(0.0, 2 * math.pi),
    st.sampled_from(sorted(OPERATIONS)),
)
def test_either_way_a_flat_boolean_of_discs_is_the_native_ones(r1: float, r2: float, distance: float, angle: float, name: str) -> None:
    """Two rbcad discs nested, apart or crossing: the twin operation's area is the native discs' to 1e-12 of the
    larger disc (both results' boundary integrals round at ~1e-15 of it; OpenCascade's own crossing of two rational
    circles is ~1e-9 off, §42, so a crossing taken for untouched would fail)."""
    center = (distance * math.cos(angle), distance * math.sin(angle))
    twin, native = OPERATIONS[name]
    ours = _built(twin, [_disc(r1)], [_disc(r2, center)]).Shape()
    theirs = _built(native, [_disc(r1, native=True)], [_disc(r2, center, native=True)]).Shape()
    scale = math.pi * max(r1, r2) ** 2
    assert abs(_area(ours) - _area(theirs)) <= 1e-12 * scale


def _edge(curve: Any) -> Any:
    from rbcad.occ.curves import to_topods_edge

    return to_topods_edge(curve)


def test_edges_meeting_at_an_arcs_end_keep_opencascades_fuse_and_crossing_ones_go_to_twins() -> None:
    """Edges only (a line drawn edge by edge): an rbcad half circle and the line tangent at its end are fused by
    OpenCascade as they are — the arc one edge on its own curve and range; a line touching the arc's middle, and two
    rbcad circles crossing, are split by OpenCascade at computed points, so the fuse runs on twins, whose crossings
    lie on both circles to 64 ulps of R + |c|."""
    from OCP.BRep import BRep_Tool
    from OCP.TopAbs import TopAbs_EDGE, TopAbs_VERTEX

    from rbcad.occ._compat import topods_edge, topods_vertex
    from rbcad.occ.shapes import distinct

    half = circles.arc(math.pi, 8, radius=6.0).place((20.0, 0.0, 0.0), (0, 0, 1), (1, 0, 0))
    arc = _edge(half)  # from (20, -6) through (26, 0) to (20, 6)
    line = BRepBuilderAPI_MakeEdge(gp_Pnt(20, 6, 0), gp_Pnt(-20, 6, 0)).Edge()
    across = BRepBuilderAPI_MakeEdge(gp_Pnt(26, -10, 0), gp_Pnt(26, 10, 0)).Edge()  # tangent at the arc's middle
    assert _built(TwinFuse, [arc], [across])._rbcad_run is not None
    assert edges_only([arc, line]) and not untouched_on_planes([arc, line])
    fused = _built(TwinFuse, [arc], [line])
    assert fused._rbcad_run is None and kept_whole(fused, [arc, line])
    (curve_edge,) = [
        e
        for e in distinct(fused.Shape(), TopAbs_EDGE)
        if not isinstance(BRep_Tool.Curve_s(topods_edge(e), 0.0, 0.0), type(BRep_Tool.Curve_s(line, 0.0, 0.0)))
    ]
    assert BRep_Tool.Range_s(topods_edge(curve_edge)) == BRep_Tool.Range_s(arc)

    first = _edge(circles.circle(8, radius=10.0).place((0.0, 0.0, 0.0), (0, 0, 1), (1, 0, 0)))
    second = _edge(circles.circle(8, radius=10.0).place((12.0, 0.0, 0.0), (0, 0, 1), (1, 0, 0)))
    plain = _built(BRepAlgoAPI_Fuse, [first], [second])
    assert not kept_whole(plain, [first, second])
    crossing = _built(TwinFuse, [first], [second])
    assert crossing._rbcad_run is not None
    for vertex in distinct(crossing.Shape(), TopAbs_VERTEX):
        point = np.array(BRep_Tool.Pnt_s(topods_vertex(vertex)).Coord())
        if abs(point[1]) > 1.0:  # the two crossings at x = 6, y = +-8
            bound = 64 * np.finfo(float).eps * (10.0 + 12.0)  # 64 ulps of R + |c|, the coordinates' rounding
            assert abs(np.linalg.norm(point) - 10.0) < bound and abs(np.linalg.norm(point - [12.0, 0.0, 0.0]) - 10.0) < bound


def test_bad_operands_are_a_shape_error_naming_the_item() -> None:
    """Something that is no shape, a null shape, a shape where a list belongs: a ShapeError naming ``operands``."""
    from OCP.TopoDS import TopoDS_Shape

    from rbcad.errors import ShapeError

    disc = _disc(10.0)
    for check in (untouched_on_planes, edges_only):
        with pytest.raises(ShapeError, match=r"operands\[1\]"):
            check([disc, "disc"])
        with pytest.raises(ShapeError, match=r"operands\[0\].*null"):
            check([TopoDS_Shape(), disc])
        with pytest.raises(ShapeError, match="operands must be a list"):
            check(disc)
    with pytest.raises(ShapeError, match=r"operands\[0\]"):
        kept_whole(_built(BRepAlgoAPI_Fuse, [disc], [_disc(5.0)]), [None])
