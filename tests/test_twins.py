"""rbcad.occ.twins and rbcad.occ.circle_maps: booleans of rbcad solids computed on their native twins and handed back in rbcad's curves.

The twin route must give the part the plain boolean gives native circles — valid, the twin's faces, OpenCascade's
volume the twin's (asserted 1e-12 relative: both are OpenCascade's Gauss sums over the same topology, rbcad's over
its exact rational faces, measured <= 7e-16) — with no native circle or cylinder left, every circle still an exact
rational circle (each a :func:`circle_map`: on its circle to 64 ulps at 2p + 1 points a span, a proof), and must
leave alone what it does not cover (None: the caller's boolean runs as it is).
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

pytest.importorskip("OCP")

from OCP.BRep import BRep_Tool
from OCP.BRepAlgoAPI import BRepAlgoAPI_Common, BRepAlgoAPI_Cut, BRepAlgoAPI_Fuse
from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeEdge, BRepBuilderAPI_MakeFace, BRepBuilderAPI_MakeWire, BRepBuilderAPI_Transform
from OCP.BRepPrimAPI import BRepPrimAPI_MakeBox, BRepPrimAPI_MakePrism, BRepPrimAPI_MakeRevol
from OCP.Geom import Geom_BSplineCurve, Geom_Circle, Geom_Plane, Geom_SurfaceOfLinearExtrusion
from OCP.gp import gp_Ax1, gp_Ax2, gp_Dir, gp_Pnt, gp_Trsf, gp_Vec
from OCP.TopAbs import TopAbs_EDGE, TopAbs_FACE
from OCP.TopLoc import TopLoc_Location

from rbcad import circles
from rbcad.occ._compat import ListOfShape, topods_face
from rbcad.occ.circle_maps import circle_map
from rbcad.occ.curves import to_geom
from rbcad.occ.faces import planar_face
from rbcad.occ.measure import occ_volume
from rbcad.occ.shapes import compound, distinct, is_valid, placed
from rbcad.occ.twins import TwinCommon, TwinCut, TwinFuse, twin_boolean
from tests.strategies import crossing_cylinders, crossing_gap_and_volume

OPERATIONS = {"cut": BRepAlgoAPI_Cut, "fuse": BRepAlgoAPI_Fuse, "common": BRepAlgoAPI_Common}
TWINS = {"cut": TwinCut, "fuse": TwinFuse, "common": TwinCommon}


def _native_disc(radius: float, center: tuple[float, float] = (0.0, 0.0)) -> Any:
    circle = Geom_Circle(gp_Ax2(gp_Pnt(*center, 0.0), gp_Dir(0, 0, 1)), radius)
    return BRepBuilderAPI_MakeFace(BRepBuilderAPI_MakeWire(BRepBuilderAPI_MakeEdge(circle).Edge()).Wire(), True).Face()


def _disc(radius: float, degree: int, representation: str, native: bool) -> Any:
    if native:
        return _native_disc(radius)
    return planar_face(circles.circle(degree, radius=radius), representation=representation)


def _plate_and_holes(degree: int, representation: str, native: bool) -> tuple[Any, Any]:
    """A disc r 50 x 10 and six holes r 5 on a circle r 35 running through it (z -1 .. 11): one prism placed six
    times, as a pattern places it (one shape shared)."""
    plate = BRepPrimAPI_MakePrism(_disc(50.0, degree, representation, native), gp_Vec(0, 0, 10)).Shape()
    hole = BRepPrimAPI_MakePrism(_disc(5.0, degree, representation, native), gp_Vec(0, 0, 12)).Shape()
    placed = []
    for k in range(6):
        move = gp_Trsf()
        move.SetTranslation(gp_Vec(35 * math.cos(k * math.pi / 3), 35 * math.sin(k * math.pi / 3), -1.0))
        placed.append(hole.Moved(TopLoc_Location(move)))
    return plate, compound(placed)


def _kinds(shape: Any) -> tuple[set[str], set[str]]:
    edges = {type(BRep_Tool.Curve_s(e, 0.0, 0.0)).__name__ for e in distinct(shape, TopAbs_EDGE)}
    faces = {type(BRep_Tool.Surface_s(f)).__name__ for f in distinct(shape, TopAbs_FACE)}
    return edges, faces


def _assert_rbcad_circles_only(shape: Any) -> None:
    """No native circle or cylinder left; every B-spline edge an exact circle; every lateral face over one."""
    edges, faces = _kinds(shape)
    assert "Geom_Circle" not in edges and "Geom_CylindricalSurface" not in faces
    for edge in distinct(shape, TopAbs_EDGE, located=True):
        curve = BRep_Tool.Curve_s(edge, 0.0, 0.0)
        assert not isinstance(curve, Geom_BSplineCurve) or circle_map(curve) is not None
    for face in distinct(shape, TopAbs_FACE, located=True):
        surface = BRep_Tool.Surface_s(face)
        if isinstance(surface, Geom_SurfaceOfLinearExtrusion):
            assert circle_map(surface.BasisCurve()) is not None


@pytest.mark.parametrize("degree", [2, 3, 5, 8, 12])
@pytest.mark.parametrize("representation", ["measurable", "as-built"])
def test_circle_map_recognises_rbcad_circles_and_inverts_their_angle(degree: int, representation: str) -> None:
    """Centre, normal and radius to 1e-14 of the radius; t(alpha(t)) = t to 1e-14 of the range; alpha from 0 to 2 pi."""
    place = ((3.0, -2.0, 7.0), (1.0, 2.0, 2.0), (2.0, -1.0, 0.0))
    curve = to_geom(circles.circle(degree, radius=4.0).place(*place), representation=representation)
    m = circle_map(curve)
    assert m is not None
    normal = np.array(place[1]) / 3.0
    assert abs(m.radius - 4.0) < 1e-14 * 4.0
    assert np.linalg.norm(m.center - np.array(place[0])) < 1e-14 * 10
    assert abs(abs(float(m.normal @ normal)) - 1.0) < 1e-14
    assert m.angle(m.first) == 0.0 and m.angle(m.last) == m.sweep == 2 * math.pi
    ts = np.linspace(m.first, m.last, 41)
    angles = [m.angle(float(t)) for t in ts]
    assert np.all(np.diff(angles) > 0)
    assert max(abs(m.parameter(a) - t) for a, t in zip(angles, ts)) < 1e-14 * (m.last - m.first)


@settings(max_examples=40, deadline=None)
@given(st.floats(0.0, 2 * math.pi), st.sampled_from([2, 4, 7, 8, 11]))
def test_circle_map_parameter_reaches_every_angle(angle: float, degree: int) -> None:
    """The point at t(angle) lies at ``angle`` from the start, to 1e-14 rad."""
    m = circle_map(to_geom(circles.circle(degree, radius=2.5)))
    assert m is not None
    point = np.array(m.curve.Value(m.parameter(angle)).Coord()) - m.center
    reached = math.atan2(float(point @ m.y), float(point @ m.x)) % (2 * math.pi)
    assert min(abs(reached - angle), 2 * math.pi - abs(reached - angle)) < 1e-14


@pytest.mark.parametrize("mirrored", [False, True])
def test_a_moved_circle_map_is_the_map_of_the_moved_curve(mirrored: bool) -> None:
    """``CircleMap.moved`` (a pattern's placements recognised once): the centre, normal and start direction of the
    curve moved and recognised again, to 1e-14; its angles the same."""
    curve = to_geom(circles.circle(8, radius=3.0).place((1.0, 2.0, 3.0), (0.0, 0.0, 1.0), (1.0, 0.0, 0.0)))
    place = _placement(1.1, (0.3, -0.4, 0.8), (20.0, -7.0, 3.0), (1.0, 0.0, 0.0) if mirrored else None)
    moved_curve = curve.Transformed(place)
    m, again = circle_map(curve), circle_map(moved_curve)
    assert m is not None and again is not None
    moved = m.moved(moved_curve, place)
    assert moved is not None
    for a, b in ((moved.center, again.center), (moved.normal, again.normal), (moved.x, again.x)):
        assert np.linalg.norm(a - b) < 1e-14 * 30
    assert abs(moved.angle(0.3) - again.angle(0.3)) < 1e-14


@pytest.mark.parametrize("mirrored", [False, True])
def test_a_congruent_copy_is_mapped_from_the_known_circle_and_a_spoilt_one_is_not(mirrored: bool) -> None:
    """A turned, moved (and mirrored) copy of a curve already recognised gets its map from it (the cache of
    shapes): centre, normal and start direction those of recognising it afresh, to 1e-14; a copy with one pole moved
    by 1e-10 of its size is no circle."""
    from rbcad.occ.circle_maps import recognised_circle

    curve = to_geom(circles.circle(8, radius=4.0).place((2.0, 1.0, 0.5), (0.0, 0.0, 1.0), (1.0, 0.0, 0.0)))
    assert circle_map(curve) is not None
    place = _placement(0.7, (0.2, 0.9, -0.3), (-30.0, 12.0, 8.0), (0.0, 1.0, 0.0) if mirrored else None)
    copy = curve.Transformed(place)
    mapped, afresh = circle_map(copy), recognised_circle(copy)
    assert mapped is not None and afresh is not None
    for a, b in ((mapped.center, afresh.center), (mapped.normal, afresh.normal), (mapped.x, afresh.x)):
        assert np.linalg.norm(a - b) < 1e-14 * 40
    spoilt = curve.Transformed(place)
    pole = spoilt.Pole(3)
    spoilt.SetPole(3, gp_Pnt(pole.X(), pole.Y() + 4e-10, pole.Z()))
    assert circle_map(spoilt) is None


def test_a_curve_changed_in_place_after_it_was_met_is_mapped_afresh() -> None:
    """The memo for a curve object (its fingerprint): moved in place, the curve gets the moved centre; reversed in
    place (a closed circle starts where it did), the other normal; spoilt in place (its first pole), none."""
    curve = to_geom(circles.circle(8, radius=3.0))
    first = circle_map(curve)
    assert first is not None and circle_map(curve) is first  # met: the same map
    curve.Translate(gp_Vec(5.0, 0.0, 0.0))
    moved = circle_map(curve)
    assert moved is not None and np.linalg.norm(moved.center - (first.center + [5.0, 0.0, 0.0])) < 1e-14 * 10
    curve.Reverse()
    reversed_map = circle_map(curve)
    assert reversed_map is not None and np.linalg.norm(reversed_map.normal + moved.normal) < 1e-14
    pole = curve.Pole(1)
    curve.SetPole(1, gp_Pnt(pole.X(), pole.Y() + 1e-6, pole.Z()))
    assert circle_map(curve) is None


def test_circle_map_refuses_what_is_no_exact_circle() -> None:
    """A pole moved by 1e-10 of the radius, a native circle, a non-rational arc: None."""
    moved = to_geom(circles.circle(8, radius=3.0))
    pole = moved.Pole(4)
    moved.SetPole(4, gp_Pnt(pole.X() + 3e-10, pole.Y(), pole.Z()))
    assert circle_map(moved) is None
    assert circle_map(Geom_Circle(gp_Ax2(), 3.0)) is None
    assert circle_map(BRep_Tool.Curve_s(BRepBuilderAPI_MakeEdge(gp_Pnt(0, 0, 0), gp_Pnt(1, 0, 0)).Edge(), 0.0, 0.0)) is None


def _placed(shape: Any, kind: Any = TopAbs_FACE) -> list[Any]:
    """The sub-shapes of ``kind``, each placed occurrence once (a pattern's shared faces as many times as placed)."""
    return placed(shape, kind)


def _placed_faces(shape: Any) -> int:
    return len(_placed(shape))


#: (degree, representation, OpenCascade's volume of the native part matched to): 1e-12 where ``measurable`` makes
#: BRepGProp exact (docs/opencascade.md §12, §21); degree 2 and 5 in one edge keep their floors (3e-3, 4e-11: the
#: plain boolean's as well), which the twins neither add to nor remove.
CASES = [
    (2, "measurable", 5e-3),
    (5, "measurable", 1e-10),
    (8, "measurable", 1e-12),
    (8, "per-span", 1e-12),
    (3, "per-span", 1e-12),
    (12, "as-built", 1e-12),
]


@pytest.mark.parametrize("operation", sorted(OPERATIONS))
@pytest.mark.parametrize(("degree", "representation", "bound"), CASES)
def test_a_boolean_on_twins_is_the_native_part_in_rbcads_curves(operation: str, degree: int, representation: str, bound: float) -> None:
    """A plate and six holes: valid, the faces OpenCascade's boolean gives the same rbcad solids, OpenCascade's
    volume the native part's (to ``bound``), and nothing but rbcad's exact circles in it."""
    native = OPERATIONS[operation](*_plate_and_holes(degree, representation, True)).Shape()
    rbcad = _plate_and_holes(degree, representation, False)
    result = twin_boolean([rbcad[0]], [rbcad[1]], OPERATIONS[operation]())
    assert result is not None and is_valid(result)
    assert _placed_faces(result) == _placed_faces(OPERATIONS[operation](*rbcad).Shape())
    if representation != "per-span":  # which cuts each lateral face in as many as the circle has edges
        assert _placed_faces(result) == _placed_faces(native)
    assert abs(occ_volume(result) - occ_volume(native)) < bound * occ_volume(native)
    _assert_rbcad_circles_only(result)


def _cylinder(x: float, degree: int, radius: float = 10.0) -> Any:
    face = planar_face(circles.circle(degree, radius=radius).translate([x, 0.0]))
    return BRepPrimAPI_MakePrism(face, gp_Vec(0, 0, 10)).Shape()


@pytest.mark.parametrize("operation", sorted(OPERATIONS))
def test_two_crossing_rbcad_cylinders_on_twins_meet_in_exact_lines(operation: str) -> None:
    """Two cylinders r 10, 8 apart: the closed-form volume to 1e-13 (the plain boolean: up to 4.7e-10,
    docs/opencascade.md §42), the section lines straight."""
    lens = 2 * 100 * math.acos(8 / 20) - 4 * math.sqrt(400 - 64)
    disc = math.pi * 100
    exact = 10 * {"fuse": 2 * disc - lens, "cut": disc - lens, "common": lens}[operation]
    result = twin_boolean([_cylinder(0.0, 8)], [_cylinder(8.0, 8)], OPERATIONS[operation]())
    assert result is not None and is_valid(result)
    assert abs(occ_volume(result) - exact) < 1e-13 * exact
    _assert_rbcad_circles_only(result)


@settings(max_examples=40, deadline=None)
@example(operation="cut", degree=6, radii=(11.0, 1.0), gap_fraction=0.5, height=1.0)  # a large result: 2e-14 of it
@given(**crossing_cylinders)
def test_any_boolean_of_two_crossing_rbcad_cylinders_on_twins_is_exact(
    operation: str, degree: int, radii: tuple[float, float], gap_fraction: float, height: float
) -> None:
    """Two rbcad cylinders of any radii whose circles cross (as tests/test_crossings.py's plain ones): on twins,
    valid, rbcad's circles only, OpenCascade's volume the closed form's to 1e-12 of the result's and the smaller
    cylinder's volumes together (the sums' rounding scales with the faces integrated: a sliver's own faces are as
    large as the small cylinder's; measured <= 4.6e-13 of that over 400 random cases)."""
    r, s = radii
    gap, exact = crossing_gap_and_volume(operation, radii, gap_fraction, height)

    def prism(radius: float, x: float) -> Any:
        return BRepPrimAPI_MakePrism(planar_face(circles.circle(degree, radius=radius).translate([x, 0.0])), gp_Vec(0, 0, height)).Shape()

    result = twin_boolean([prism(r, 0.0)], [prism(s, gap)], OPERATIONS[operation]())
    assert result is not None and is_valid(result)
    assert abs(occ_volume(result) - exact) < 1e-12 * (exact + math.pi * min(r, s) ** 2 * height)
    _assert_rbcad_circles_only(result)


def _placement(
    angle: float, axis: tuple[float, float, float], offset: tuple[float, float, float], mirror: tuple[float, float, float] | None = None
) -> gp_Trsf:
    """A turn about ``axis`` through the origin, then a move by ``offset``; first a mirror in the plane through the
    origin across ``mirror``, if given."""
    turn, move, reflect = gp_Trsf(), gp_Trsf(), gp_Trsf()
    turn.SetRotation(gp_Ax1(gp_Pnt(0, 0, 0), gp_Dir(*axis)), angle)
    move.SetTranslation(gp_Vec(*offset))
    if mirror is not None:
        reflect.SetMirror(gp_Ax2(gp_Pnt(0, 0, 0), gp_Dir(*mirror)))
    return move.Multiplied(turn.Multiplied(reflect))


def _placed_parts(native: bool, mirrored: bool, place: TopLoc_Location) -> list[Any]:
    """The plate and its holes, mirrored in the plane x = 0 (geometry rebuilt: each circle turns the other way),
    then placed by ``place`` (a location, as ``Pos``/``Rot`` place)."""
    parts = list(_plate_and_holes(8, "measurable", native))
    if mirrored:
        mirror = gp_Trsf()
        mirror.SetMirror(gp_Ax2(gp_Pnt(0, 0, 0), gp_Dir(1, 0, 0)))
        parts = [BRepBuilderAPI_Transform(p, mirror, True).Shape() for p in parts]
    return [p.Moved(place) for p in parts]


#: Turns: none, or one whose rotation matrix's entries square without underflow (docs/opencascade.md §49: below about
#: 1e-162 rad OpenCascade's booleans of native solids lose their intersections, the reference with them).
TURNS = st.one_of(st.just(0.0), st.floats(1e-150, 2 * math.pi))


@settings(max_examples=30, deadline=None)
@given(
    TURNS,
    st.tuples(st.floats(-1, 1), st.floats(-1, 1), st.floats(0.1, 1)),
    st.booleans(),
    st.tuples(st.floats(-100, 100), st.floats(-100, 100), st.floats(-100, 100)),
    st.sampled_from(sorted(OPERATIONS)),
)
def test_twins_hold_in_any_placement(
    angle: float, axis: tuple[float, float, float], mirrored: bool, offset: tuple[float, float, float], operation: str
) -> None:
    """The plate and its holes mirrored, turned and moved together: the native part's volume to 1e-12, rbcad's
    circles only."""
    place = TopLoc_Location(_placement(angle, axis, offset))
    native = OPERATIONS[operation](*_placed_parts(True, mirrored, place)).Shape()
    plate, holes = _placed_parts(False, mirrored, place)
    result = twin_boolean([plate], [holes], OPERATIONS[operation]())
    assert result is not None and is_valid(result)
    assert abs(occ_volume(result) - occ_volume(native)) < 1e-12 * occ_volume(native)
    _assert_rbcad_circles_only(result)


def _built(operation: Any, arguments: list[Any], tools: list[Any]) -> Any:
    """``operation`` given its arguments and tools as build123d and CadQuery give them, then built."""
    listed = ListOfShape(), ListOfShape()
    for shapes, into in zip((arguments, tools), listed):
        for shape in shapes:
            into.Append(shape)
    operation.SetArguments(listed[0])
    operation.SetTools(listed[1])
    operation.Build()
    return operation


def test_what_the_twins_do_not_cover_is_left_to_the_boolean() -> None:
    """No rbcad circle; a revolved rbcad circle (a torus); an extrusion across the circle's plane: None — and the
    twin operation then is OpenCascade's own boolean, same result."""
    native = _plate_and_holes(8, "measurable", True)
    assert twin_boolean([native[0]], [native[1]], BRepAlgoAPI_Cut()) is None
    ring = BRepPrimAPI_MakeRevol(
        planar_face(circles.circle(8, radius=2.0).translate([20.0, 0.0])), gp_Ax1(gp_Pnt(0, 0, 0), gp_Dir(0, 1, 0))
    ).Shape()
    oblique = BRepPrimAPI_MakePrism(planar_face(circles.circle(8, radius=5.0)), gp_Vec(3, 0, 10)).Shape()
    plate = BRepPrimAPI_MakePrism(_native_disc(50.0), gp_Vec(0, 0, 10)).Shape()
    for tool in (ring, oblique):
        assert twin_boolean([plate], [tool], BRepAlgoAPI_Cut()) is None
        twin = _built(TwinCut(), [plate], [tool])
        assert twin.IsDone() and is_valid(twin.Shape())
        assert abs(occ_volume(twin.Shape()) - occ_volume(BRepAlgoAPI_Cut(plate, tool).Shape())) < 1e-12 * occ_volume(plate)


def test_a_twin_operation_keeps_its_settings_and_its_record_of_the_operands() -> None:
    """``TwinCut`` as ``BRepAlgoAPI_Cut`` is used (arguments, tools, a fuzzy value, ``Build``), with a native box
    among the tools (used as it is): its ``History`` and ``Modified`` name the result's faces for the operands' own
    (the plate's top face -> the result's top face; a hole's cap, outside the plate -> removed; each face of the box
    removed, or modified into faces of the result)."""
    plate, holes = _plate_and_holes(8, "measurable", False)
    box = BRepPrimAPI_MakeBox(gp_Pnt(45, -5, -5), 10, 10, 20).Shape()
    twin = TwinCut()
    twin.SetFuzzyValue(1e-6)
    _built(twin, [plate], [holes, box])
    assert twin.IsDone() and twin.FuzzyValue() == 1e-6
    result = twin.Shape()
    assert is_valid(result)
    _assert_rbcad_circles_only(result)
    native = BRepAlgoAPI_Cut(
        _plate_and_holes(8, "measurable", True)[0], compound([_plate_and_holes(8, "measurable", True)[1], box])
    ).Shape()
    assert abs(occ_volume(result) - occ_volume(native)) < 1e-12 * occ_volume(native)
    result_faces = _placed(result)
    top = next(f for f in _placed(plate) if _height(f) == 10.0)
    images = list(twin.Modified(top))
    assert len(images) == 1 and any(images[0].IsSame(f) for f in result_faces)
    cap = next(f for f in _placed(holes) if _height(f) == 11.0)
    assert twin.IsDeleted(cap) and twin.History().IsRemoved(cap)
    for face in _placed(box):
        images = list(twin.Modified(face))
        assert twin.IsDeleted(face) or (images and all(any(i.IsSame(f) for f in result_faces) for i in images))


def _height(face: Any) -> float | None:
    """The height of a face on a horizontal plane, None for any other."""
    surface = BRep_Tool.Surface_s(topods_face(face))
    if not isinstance(surface, Geom_Plane) or abs(abs(surface.Axis().Direction().Z()) - 1.0) > 1e-12:
        return None
    return round(surface.Location().Z(), 9)


def test_trap_a_plane_across_a_bspline_extrusion_is_marched_point_by_point() -> None:
    """Pins docs/opencascade.md §48: OpenCascade meets a plane across a prism over an rbcad circle by marching —
    the section is a polyline of about a thousand points (degree 1) within 2.5e-5 mm, where a native cylinder gives
    the circle itself — so a boolean of rbcad solids costs ~10x the native one, which the twins avoid."""
    from OCP.BRepAlgoAPI import BRepAlgoAPI_Section
    from OCP.gp import gp_Pln

    plane = BRepBuilderAPI_MakeFace(gp_Pln(gp_Pnt(0, 0, 4), gp_Dir(0, 0, 1)), -20, 20, -20, 20).Face()
    sections = {}
    for native in (True, False):
        prism = BRepPrimAPI_MakePrism(_disc(5.0, 8, "measurable", native), gp_Vec(0, 0, 10)).Shape()
        (edge,) = distinct(BRepAlgoAPI_Section(prism, plane).Shape(), TopAbs_EDGE)
        sections[native] = (BRep_Tool.Curve_s(edge, 0.0, 0.0), BRep_Tool.Tolerance_s(edge))
    assert isinstance(sections[True][0], Geom_Circle) and sections[True][1] <= 1e-7
    marched, tolerance = sections[False]
    assert isinstance(marched, Geom_BSplineCurve) and marched.Degree() == 1 and marched.NbPoles() > 100
    assert tolerance > 1e-6


@pytest.mark.parametrize("angle", [1e-254, 1e-200])
def test_trap_a_turn_whose_matrix_underflows_when_squared_loses_a_booleans_intersections(angle: float) -> None:
    """Pins docs/opencascade.md §49: a native box and a native cylinder through it, both placed by a turn of
    ``angle`` about (1, 1, 1) — matrix entries ~6e-255, whose squares underflow to 0 — have no common part for
    OpenCascade (native input: nothing of rbcad's), where a turn of 1e-150 rad, or none, gives the cylinder's
    31.4 mm^3 inside the box."""
    from OCP.BRepPrimAPI import BRepPrimAPI_MakeCylinder

    def common(turn: float) -> float:
        place = TopLoc_Location(_placement(turn, (1.0, 1.0, 1.0), (0.0, 0.0, 0.0)))
        box = BRepPrimAPI_MakeBox(10, 10, 10).Shape().Moved(place)
        cylinder = BRepPrimAPI_MakeCylinder(gp_Ax2(gp_Pnt(5, 5, -1), gp_Dir(0, 0, 1)), 1, 12).Shape().Moved(place)
        return occ_volume(BRepAlgoAPI_Common(box, cylinder).Shape())

    inside = math.pi * 10
    assert abs(common(0.0) - inside) < 1e-9 * inside and abs(common(1e-150) - inside) < 1e-9 * inside
    assert common(angle) == 0.0


def test_twin_run_refuses_what_is_no_shape_and_an_operation_that_is_no_boolean() -> None:
    """Bad input: a list holding no shape, a null shape, a shape where a list belongs, an operation that is no
    boolean — each a ShapeError naming the parameter (and the item)."""
    from OCP.TopoDS import TopoDS_Shape

    from rbcad.errors import ShapeError
    from rbcad.occ.twins import twin_run

    plate, holes = _plate_and_holes(8, "measurable", False)
    with pytest.raises(ShapeError, match=r"arguments\[0\]"):
        twin_run(["plate"], [holes], BRepAlgoAPI_Cut())
    with pytest.raises(ShapeError, match=r"tools\[1\].*null"):
        twin_run([plate], [holes, TopoDS_Shape()], BRepAlgoAPI_Cut())
    with pytest.raises(ShapeError, match="tools must be a list of shapes"):
        twin_run([plate], 5, BRepAlgoAPI_Cut())  # type: ignore[arg-type]
    with pytest.raises(ShapeError, match="operation must be"):
        twin_run([plate], [holes], "cut")


def test_a_boolean_on_twins_written_to_step_and_read_back_is_the_same_part(tmp_path: Any) -> None:
    """The file as written: the plate minus six holes on twins through rbcad's STEP writer and OpenCascade's reader —
    valid, the same placed faces, only rbcad's circles, OpenCascade's volume the native part's to 1e-12."""
    from rbcad.occ.step import export_step, import_step

    native = BRepAlgoAPI_Cut(*_plate_and_holes(8, "measurable", True)).Shape()
    plate, holes = _plate_and_holes(8, "measurable", False)
    result = twin_boolean([plate], [holes], BRepAlgoAPI_Cut())
    assert result is not None
    path = export_step(result, tmp_path / "plate.step")
    (read,) = import_step(path)
    back = read.shape
    assert is_valid(back) and _placed_faces(back) == _placed_faces(result)
    _assert_rbcad_circles_only(back)
    assert abs(occ_volume(back) - occ_volume(native)) < 1e-12 * occ_volume(native)
