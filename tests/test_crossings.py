"""rbcad.occ.crossings: the section lines of a boolean of two rbcad prisms put where the circles cross, and the
sections of planes across rbcad prisms made exact.

OpenCascade's boolean trims each circle where ``IntTools_EdgeEdge`` found the crossing, up to ~1e-8 mm off
(docs/opencascade.md §42), so the arcs of a face end up to 1e-8 mm apart and ``BRepGProp`` (build123d ``.volume``,
CadQuery ``.Volume()``) is off by about that gap times the part's size: 4.7e-10 for the cut of two degree-8 rbcad
cylinders.  After :func:`exact_crossings` OpenCascade's own volume is the closed-form one to rounding (measured
<= 1.3e-15 over degrees 4-12 and both representations; asserted 1e-14: a few hundred Gauss terms of rounding).
"""

from __future__ import annotations

import math
from typing import Any

import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

pytest.importorskip("OCP")

from OCP.BRep import BRep_Tool
from OCP.BRepAlgoAPI import BRepAlgoAPI_Common, BRepAlgoAPI_Cut, BRepAlgoAPI_Fuse
from OCP.BRepPrimAPI import BRepPrimAPI_MakeBox, BRepPrimAPI_MakePrism
from OCP.Geom import Geom_Line
from OCP.GeomAPI import GeomAPI_ProjectPointOnCurve
from OCP.gp import gp_Pnt, gp_Vec
from OCP.TopAbs import TopAbs_EDGE, TopAbs_FACE, TopAbs_VERTEX
from OCP.TopExp import TopExp

from rbcad import circles
from rbcad.occ import crossings
from rbcad.occ.crossings import (
    curve_crossing,
    curve_parameter,
    exact_crossings,
    plane_sections,
    put_exact_crossings,
    section_lines,
    with_crossings_put_exactly,
    with_exact_crossings,
)
from rbcad.occ.curves import to_geom
from rbcad.occ.faces import planar_face
from rbcad.occ.measure import occ_volume
from rbcad.occ.shapes import distinct, is_valid
from rbcad.occ.unify import UnifySameDomain
from tests.strategies import crossing_cylinders, crossing_gap_and_volume

RADIUS, GAP, HEIGHT = 10.0, 8.0, 10.0
OPERATIONS = {"fuse": BRepAlgoAPI_Fuse, "cut": BRepAlgoAPI_Cut, "common": BRepAlgoAPI_Common}


def _prism(degree: int, x: float, representation: str = "measurable", radius: float = RADIUS) -> Any:
    face = planar_face(circles.circle(degree, radius=radius).translate([x, 0.0]), representation=representation)
    return BRepPrimAPI_MakePrism(face, gp_Vec(0, 0, HEIGHT)).Shape()


def _exact_volume(operation: str) -> float:
    """The closed-form volume of the union, difference or intersection of the two cylinders."""
    lens = 2 * RADIUS**2 * math.acos(GAP / (2 * RADIUS)) - GAP / 2 * math.sqrt(4 * RADIUS**2 - GAP**2)
    disc = math.pi * RADIUS**2
    return HEIGHT * {"fuse": 2 * disc - lens, "cut": disc - lens, "common": lens}[operation]


def _boolean(operation: str, degree: int, representation: str = "measurable") -> Any:
    return OPERATIONS[operation](_prism(degree, 0.0, representation), _prism(degree, GAP, representation)).Shape()


def _shapes(shape: Any, kind: Any) -> list[Any]:
    return distinct(shape, kind, located=True)


@pytest.mark.parametrize("operation", sorted(OPERATIONS))
@pytest.mark.parametrize(
    ("degree", "representation"),
    [(4, "measurable"), (5, "measurable"), (8, "measurable"), (12, "measurable"), (3, "per-span"), (8, "per-span")],
)
def test_after_exact_crossings_opencascades_volume_of_a_boolean_of_two_rbcad_prisms_is_exact(
    operation: str, degree: int, representation: str
) -> None:
    """Valid, OpenCascade's volume within 1e-14 of the closed form (the boolean alone: up to 2e-9 off, §42); every
    crossing vertex on both circles to 1e-13 mm; the section lines exact lines of the exact tolerance."""
    boolean = _boolean(operation, degree, representation)
    exact = exact_crossings(boolean)
    assert exact is not boolean and is_valid(exact)
    assert abs(occ_volume(exact) / _exact_volume(operation) - 1) < 1e-14
    crossing_y = math.sqrt(RADIUS**2 - GAP**2 / 4)
    for vertex in _shapes(exact, TopAbs_VERTEX):
        point = BRep_Tool.Pnt_s(vertex)
        if abs(point.X() - GAP / 2) < 1e-6:
            assert math.hypot(point.X() - GAP / 2, abs(point.Y()) - crossing_y) < 1e-13
    lines = [edge for edge in _shapes(exact, TopAbs_EDGE) if isinstance(BRep_Tool.Curve_s(edge, 0.0, 0.0), Geom_Line)]
    assert lines and all(BRep_Tool.Tolerance_s(edge) <= crossings.EXACT_TOLERANCE * (1 + 1e-9) for edge in lines)


def test_the_plain_boolean_is_measured_off_where_exact_crossings_is_not() -> None:
    """What the function is for: the cut at degree 8 without it is 4.7e-10 off (pinned in test_occ_measurable, §42)."""
    boolean = _boolean("cut", 8)
    assert abs(occ_volume(boolean) / _exact_volume("cut") - 1) > 1e-10
    assert abs(occ_volume(exact_crossings(boolean)) / _exact_volume("cut") - 1) < 1e-14


def test_exact_crossings_leaves_its_input_as_it_was() -> None:
    """The input is copied, never changed: its volume and vertices the same after the call."""
    boolean = _boolean("fuse", 8)
    before = (occ_volume(boolean), [BRep_Tool.Pnt_s(v).XYZ().Coord() for v in _shapes(boolean, TopAbs_VERTEX)])
    exact_crossings(boolean)
    assert (occ_volume(boolean), [BRep_Tool.Pnt_s(v).XYZ().Coord() for v in _shapes(boolean, TopAbs_VERTEX)]) == before


def test_a_shape_without_section_lines_comes_back_itself() -> None:
    """A box, one prism, a prism with a coaxial hole (its lateral faces meet planes only): nothing to do."""
    box = BRepPrimAPI_MakeBox(1.0, 2.0, 3.0).Shape()
    ring = BRepAlgoAPI_Cut(_prism(8, 0.0), _prism(8, 0.0, radius=4.0)).Shape()
    for shape in (box, _prism(8, 0.0), ring):
        assert section_lines(shape) == [] and exact_crossings(shape) is shape


def test_a_result_that_would_not_be_valid_gives_the_input(monkeypatch: pytest.MonkeyPatch) -> None:
    """Never worse than the boolean: where the rebuilt copy fails BRepCheck, the input comes back."""
    boolean = _boolean("cut", 8)
    monkeypatch.setattr(crossings, "is_valid", lambda shape: False)
    assert exact_crossings(boolean) is boolean


def test_nearly_tangent_curves_are_not_solved() -> None:
    """Two circles touching (tangent at x = 10): the crossing is ill-conditioned, None; two crossing ones are solved."""
    first = to_geom(circles.circle(8, radius=10.0))
    touching = to_geom(circles.circle(8, radius=5.0).translate([5.0, 0.0]))
    assert curve_crossing(first, 0.0, touching, 0.0) is None
    second = to_geom(circles.circle(8, radius=10.0).translate([GAP, 0.0]))
    solved = curve_crossing(first, 0.2, second, 0.3)
    assert solved is not None
    _, _, point = solved
    assert math.hypot(point[0] - GAP / 2, abs(point[1]) - math.sqrt(RADIUS**2 - GAP**2 / 4)) < 1e-13


@settings(max_examples=40, deadline=None)
@given(
    degree=st.integers(3, 12),
    radius=st.floats(0.5, 50.0),
    other=st.floats(0.5, 50.0),
    gap_fraction=st.floats(0.05, 0.95),
    lower=st.booleans(),
    offsets=st.tuples(st.floats(-1e-6, 1e-6), st.floats(-1e-6, 1e-6)),
)
def test_curve_crossing_reaches_the_crossing_of_two_rational_circles_to_rounding(
    degree: int, radius: float, other: float, gap_fraction: float, lower: bool, offsets: tuple[float, float]
) -> None:
    """Two rbcad circles of radii r and R whose centres are between |r - R| and r + R apart cross in two points;
    started up to 1e-6 in parameter from one (a boolean's vertex is within 1e-8 mm), the solve lands on it, on both
    circles to 64 ulps of the scale (Gauss–Newton converges quadratically; each curve's evaluation rounds)."""
    gap = abs(radius - other) + gap_fraction * (radius + other - abs(radius - other))
    first = to_geom(circles.circle(degree, radius=radius))
    second = to_geom(circles.circle(degree, radius=other).translate([gap, 0.0]))
    x = (gap**2 + radius**2 - other**2) / (2 * gap)
    y = math.sqrt(max(radius**2 - x**2, 0.0)) * (-1 if lower else 1)
    starts = [
        GeomAPI_ProjectPointOnCurve(gp_Pnt(x, y, 0.0), curve).LowerDistanceParameter() + offset
        for curve, offset in zip((first, second), offsets, strict=True)
    ]
    solved = curve_crossing(first, starts[0], second, starts[1])
    scale = max(radius, other, gap)
    if solved is None:  # nearly tangent circles: the sine of the crossing angle below TRANSVERSAL
        assert abs(y) < 1e-5 * scale
        return
    _, _, point = solved
    assert math.hypot(point[0] - x, point[1] - y) < 1e-6 * scale  # that crossing, not the other
    assert abs(math.hypot(point[0], point[1]) - radius) < 64 * 2.2e-16 * scale
    assert abs(math.hypot(point[0] - gap, point[1]) - other) < 64 * 2.2e-16 * scale


def test_rbcads_unifier_merges_what_opencascades_raises_on() -> None:
    """``ShapeUpgrade_UnifySameDomain(s, True, True, True)`` raises on the fused rbcad prisms (pinned in
    test_occ_measurable, §40); rbcad's builds again without ``ConcatBSplines``: valid, 9 faces -> 5 (the native twin
    4: one lateral face stays cut at its seam), OpenCascade's volume as before."""
    exact = exact_crossings(_boolean("fuse", 8))
    unifier = UnifySameDomain(exact, True, True, True)
    unifier.AllowInternalEdges(False)
    unifier.Build()
    merged = unifier.Shape()
    assert is_valid(merged) and len(_shapes(exact, TopAbs_FACE)) == 9 and len(_shapes(merged, TopAbs_FACE)) == 5
    assert abs(occ_volume(merged) / _exact_volume("fuse") - 1) < 1e-14


def _through_plate(degree: int, representation: str) -> Any:
    """A 40 x 40 x 10 plate cut by an rbcad prism of radius 5 from z = -10 to 20: both plates' planes cross the
    prism's lateral face, where OpenCascade approximates the section (plane x extrusion)."""
    plate = BRepPrimAPI_MakeBox(gp_Pnt(-20, -20, 0), 40, 40, 10).Shape()
    face = planar_face(circles.circle(degree, radius=5.0).translate([3.0, 1.0]), representation=representation)
    from OCP.gp import gp_Trsf
    from OCP.TopLoc import TopLoc_Location

    shift = gp_Trsf()
    shift.SetTranslation(gp_Vec(0, 0, -10))
    tool = BRepPrimAPI_MakePrism(face, gp_Vec(0, 0, 30)).Shape().Moved(TopLoc_Location(shift))
    return BRepAlgoAPI_Cut(plate, tool).Shape()


@pytest.mark.parametrize(("degree", "representation"), [(5, "per-span"), (8, "measurable"), (8, "per-span"), (12, "measurable")])
def test_a_plane_through_an_rbcad_prism_gets_the_exact_section(degree: int, representation: str) -> None:
    """OpenCascade approximates where the plate's planes cut the prism (its volume 1e-7 .. 1e-6 off at degree 8);
    after :func:`exact_crossings` each section is the prism's curve translated, on the lateral face's iso-line, and
    the volume exact to 1e-14; nothing is left to do."""
    cut = _through_plate(degree, representation)
    exact_volume = 40 * 40 * 10 - math.pi * 25 * 10
    assert plane_sections(cut)
    exact = exact_crossings(cut)
    assert exact is not cut and is_valid(exact)
    assert abs(occ_volume(exact) / exact_volume - 1) < 1e-14
    assert plane_sections(exact) == [] and section_lines(exact) == []
    for edge in _shapes(exact, TopAbs_EDGE):
        curve = BRep_Tool.Curve_s(edge, 0.0, 0.0)
        if abs(BRep_Tool.Pnt_s(TopExp.FirstVertex_s(edge)).Z() - 10.0) < 1e-9 and not isinstance(curve, Geom_Line):
            first, last = BRep_Tool.Range_s(edge)
            for t in (first, (first + last) / 2, last):
                point = curve.Value(t)
                assert abs(math.hypot(point.X() - 3.0, point.Y() - 1.0) - 5.0) < 1e-13 and point.Z() == pytest.approx(10.0, abs=1e-14)


def test_put_exact_crossings_changes_the_shape_itself_and_only_where_a_copy_would_be_valid(monkeypatch: pytest.MonkeyPatch) -> None:
    """In place: the same faces (a library's history of the boolean still names them), the volume exact; nothing
    to do, or a trial copy that would not be valid: False, and the shape as it was."""
    cut = _through_plate(8, "measurable")
    faces = _shapes(cut, TopAbs_FACE)
    before = occ_volume(cut)
    monkeypatch.setattr(crossings, "is_valid", lambda shape: False)
    assert put_exact_crossings(cut) is False and occ_volume(cut) == before
    monkeypatch.undo()
    assert put_exact_crossings(cut) is True
    assert [a.IsSame(b) for a, b in zip(faces, _shapes(cut, TopAbs_FACE), strict=True)] == [True] * len(faces)
    assert abs(occ_volume(cut) / (40 * 40 * 10 - math.pi * 25 * 10) - 1) < 1e-14 < abs(before / (40 * 40 * 10 - math.pi * 25 * 10) - 1)
    assert put_exact_crossings(cut) is False


def test_the_method_wrappers_give_a_library_shape_back() -> None:
    """:func:`with_exact_crossings` wraps the exact copy in the result's class; :func:`with_crossings_put_exactly`
    changes each shape of a list in place and returns the list; a result without geometry passes through."""

    class Shape:
        def __init__(self, wrapped: Any) -> None:
            self.wrapped = wrapped

        def cut(self) -> Any:
            return Shape(_through_plate(8, "measurable"))

        def pieces(self) -> Any:
            return [Shape(_through_plate(8, "measurable")), None]

    exact = with_exact_crossings(Shape.cut)(Shape(None))
    assert isinstance(exact, Shape) and plane_sections(exact.wrapped) == []
    pieces = with_crossings_put_exactly(Shape.pieces)(Shape(None))
    assert plane_sections(pieces[0].wrapped) == [] and pieces[1] is None


@settings(max_examples=25, deadline=None)
@example(operation="fuse", degree=12, radii=(1.5, 16.0), gap_fraction=0.25, height=1.0)  # an arc's continuation rounds
@example(operation="cut", degree=6, radii=(1.0, 15.981967248472337), gap_fraction=0.25, height=1.0)  # a sliver
@given(**crossing_cylinders)
def test_any_boolean_of_two_crossing_rbcad_cylinders_measures_exactly(
    operation: str, degree: int, radii: tuple[float, float], gap_fraction: float, height: float
) -> None:
    """Two rbcad cylinders of any radii whose circles cross (centres between |r - s| and r + s apart, kept 10 % from
    either end: the crossing angle's sine above ~0.1), at any degree from 6 (the measurable representation's floor,
    ~7e-14): after :func:`exact_crossings` the shape is valid and OpenCascade's volume is the closed form's to 1e-12
    of the result's and the smaller cylinder's volumes together (measured <= 2.5e-13 over 500 random cases, per span
    too, the plain boolean up to 1.5e-9).  Not of the result's alone: the Gauss sums' rounding and the
    representation's floor scale with the faces integrated, so a sliver left of a small cylinder by a large one
    (r 1 against r 16, degree 6: 7.5e-13 absolute, 1.2e-12 of the sliver's 0.63, 2e-13 of the sum) is exact as far
    as its faces are.  The
    example: the continuation of the small circle's arc passes through the crossing to 64 ulps of that curve's
    scale (its tangent's), not of the point's."""
    r, s = radii
    gap, exact_volume = crossing_gap_and_volume(operation, radii, gap_fraction, height)

    def prism(radius: float, x: float) -> Any:
        return BRepPrimAPI_MakePrism(planar_face(circles.circle(degree, radius=radius).translate([x, 0.0])), gp_Vec(0, 0, height)).Shape()

    result = exact_crossings(OPERATIONS[operation](prism(r, 0.0), prism(s, gap)).Shape())
    assert is_valid(result)
    assert abs(occ_volume(result) - exact_volume) < 1e-12 * (exact_volume + math.pi * min(r, s) ** 2 * height)


@pytest.mark.parametrize("operation", sorted(OPERATIONS))
def test_a_plane_through_a_boolean_of_two_rbcad_prisms_gets_exact_arcs_between_its_section_lines(operation: str) -> None:
    """The boolean made exact, then cut at half height by a box: each section of the plane is an arc between two
    section lines (ending where they cross the plane, not where the circle does); after :func:`exact_crossings` the
    volume is half the boolean's to 1e-14 (OpenCascade alone: 1e-8 .. 1e-6 off)."""
    boolean = exact_crossings(_boolean(operation, 8))
    upper = BRepPrimAPI_MakeBox(gp_Pnt(-50, -50, HEIGHT / 2), 100, 100, HEIGHT).Shape()
    half = BRepAlgoAPI_Cut(boolean, upper).Shape()
    assert plane_sections(half)
    exact = exact_crossings(half)
    assert exact is not half and is_valid(exact) and plane_sections(exact) == []
    assert abs(occ_volume(exact) / (_exact_volume(operation) / 2) - 1) < 1e-14


@settings(max_examples=12, deadline=None)
@given(
    fuse=st.booleans(),
    representation=st.sampled_from(["measurable", "per-span"]),
    normal=st.sampled_from([-1.0, 1.0]),
    start=st.floats(0.0, 2 * math.pi),
    axis=st.tuples(st.floats(-1.0, 1.0), st.floats(-1.0, 1.0), st.floats(0.1, 1.0)),
    angle=st.floats(0.0, 2 * math.pi),
)
def test_a_plane_section_is_exact_in_any_placement(
    fuse: bool, representation: str, normal: float, start: float, axis: tuple[float, float, float], angle: float
) -> None:
    """A plate and an rbcad prism through it (the circle's plane normal either way, its start anywhere on the circle)
    turned together by any rotation, cut or fused: after :func:`exact_crossings` valid and OpenCascade's volume
    exact to 1e-14 (measured <= 7.2e-16 over 16 placements; OpenCascade alone 1e-9 .. 1.3e-6)."""
    from OCP.BRepBuilderAPI import BRepBuilderAPI_Transform
    from OCP.gp import gp_Ax1, gp_Dir, gp_Trsf

    plate = BRepPrimAPI_MakeBox(gp_Pnt(-20, -20, 0), 40, 40, 10).Shape()
    curve = circles.circle(8).scale(5).place((3, 1, -10), (0, 0, normal), (math.cos(start), math.sin(start), 0))
    tool = BRepPrimAPI_MakePrism(planar_face(curve, representation=representation), gp_Vec(0, 0, 30)).Shape()
    turn = gp_Trsf()
    turn.SetRotation(gp_Ax1(gp_Pnt(1, 2, 3), gp_Dir(*axis)), angle)
    plate, tool = (BRepBuilderAPI_Transform(shape, turn, True).Shape() for shape in (plate, tool))
    volume = 40 * 40 * 10 + (1 if fuse else -1) * math.pi * 25 * (20 if fuse else 10)
    exact = exact_crossings((BRepAlgoAPI_Fuse if fuse else BRepAlgoAPI_Cut)(plate, tool).Shape())
    assert is_valid(exact) and plane_sections(exact) == []
    assert abs(occ_volume(exact) / volume - 1) < 1e-14


def test_the_crossing_functions_refuse_what_they_cannot_take() -> None:
    """An rbcad error naming the parameter: no shape (or a null one), no curve, a parameter that is no finite number,
    a point that is no 3-vector; a build123d / CadQuery shape is taken for its ``TopoDS_Shape``."""
    from OCP.TopoDS import TopoDS_Shape

    from rbcad.errors import NonFiniteError, ParameterRangeError, RbcadError, ShapeError

    for call in (exact_crossings, put_exact_crossings, section_lines, plane_sections):
        with pytest.raises(ShapeError, match="expected an OpenCascade shape"):
            call("part.step")
        with pytest.raises(ShapeError, match="null"):
            call(TopoDS_Shape())
    circle = to_geom(circles.circle(8, radius=10.0))
    with pytest.raises(ShapeError, match="second must be an OpenCascade Geom_Curve, got str"):
        curve_crossing(circle, 0.2, "circle", 0.3)
    with pytest.raises(NonFiniteError, match="q must be finite, got nan"):
        curve_crossing(circle, 0.2, circle, float("nan"))
    with pytest.raises(ParameterRangeError, match="t must be a real number"):
        curve_parameter(circle, "start", [10.0, 0.0, 0.0])  # type: ignore[arg-type]
    with pytest.raises(RbcadError, match="point"):
        curve_parameter(circle, 0.0, [10.0, 0.0])

    class Wrapped:
        wrapped = _boolean("cut", 8)

    exact = exact_crossings(Wrapped())
    assert exact is not Wrapped.wrapped and abs(occ_volume(exact) / _exact_volume("cut") - 1) < 1e-14


def test_an_exact_boolean_written_to_step_reads_back_the_same(tmp_path: Any) -> None:
    """The file as written (rbcad's 17-digit writer) and read back by OpenCascade's reader: valid, the same faces, and
    OpenCascade's volume the exact one to 1e-14 for the crossings (union of two cylinders) and the plane sections (a
    plate cut by a prism through it)."""
    from rbcad.occ.step import export_step, import_step

    for name, shape, volume in (
        ("union", exact_crossings(_boolean("fuse", 8)), _exact_volume("fuse")),
        ("plate", exact_crossings(_through_plate(8, "measurable")), 40 * 40 * 10 - math.pi * 25 * 10),
    ):
        path = export_step(shape, tmp_path / f"{name}.step")
        (read,) = import_step(path)
        assert is_valid(read.shape) and len(_shapes(read.shape, TopAbs_FACE)) == len(_shapes(shape, TopAbs_FACE))
        assert abs(occ_volume(read.shape) / volume - 1) < 1e-14
