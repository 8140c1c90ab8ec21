"""OpenCascade's own numbers on rbcad geometry: the representation policy (rbcad.occ.representation), measured.

What a build123d or CadQuery user reads is ``BRepGProp`` without eps (build123d ``.length/.area/.volume``,
CadQuery ``.Area()/.Volume()``).  These tests pin both the policy (default representation: OpenCascade's
numbers within 1e-12 relative of the exact ones, the issue's bound; measured <= 7.3e-14 at degree 6 and
<= 3e-16 from degree 8) and the measurements that led to it, so that an OCP release that changes
``BRepGProp`` is noticed.
"""

from __future__ import annotations

import math
import subprocess
import sys
from typing import Any

import numpy as np
import pytest

pytest.importorskip("OCP")

from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeEdge, BRepBuilderAPI_MakeFace, BRepBuilderAPI_MakeWire
from OCP.BRepPrimAPI import BRepPrimAPI_MakePrism, BRepPrimAPI_MakeRevol
from OCP.gp import gp_Ax1, gp_Ax2, gp_Dir, gp_Pnt, gp_Vec

from rbcad import ParameterRangeError, RationalBezier, RationalBSpline, circles
from rbcad.occ.curves import curve_of_edge, from_geom, to_geom, to_topods_edge
from rbcad.occ.faces import planar_face
from rbcad.occ.measure import occ_area, occ_length, occ_volume
from rbcad.occ.representation import TARGET_GAUSS_POINTS, edge_curves, gauss_points, measurable


def _rel(value: float, exact: float) -> float:
    return abs(value - exact) / abs(exact)


def _prism(face: Any, height: float) -> Any:
    return BRepPrimAPI_MakePrism(face, gp_Vec(0, 0, height)).Shape()


def _numbers(
    curve: RationalBezier | RationalBSpline, radius: float, center: tuple[float, float], representation: str = "measurable"
) -> dict[str, float]:
    """OpenCascade's own length, disc area, prism volume and area, torus volume: relative errors."""
    height, big = 2 * radius, 3 * radius
    placed = curve.scale(radius).translate(center).place()
    face = planar_face(placed, representation=representation)
    edges = [to_topods_edge(piece, representation="as-built") for piece in edge_curves(placed, representation)]
    length = sum(occ_length(e) for e in edges)
    prism = _prism(face, height)
    tube = curve.scale(radius).translate([big, 0]).place((0, 0, 0), (0, -1, 0), (1, 0, 0))
    torus = BRepPrimAPI_MakeRevol(
        planar_face(tube, representation=representation), gp_Ax1(gp_Pnt(0, 0, 0), gp_Dir(0, 0, 1)), 2 * math.pi, True
    )
    r2 = radius * radius
    return {
        "length": _rel(length, 2 * math.pi * radius),
        "disc": _rel(occ_area(face), math.pi * r2),
        "prism volume": _rel(occ_volume(prism), math.pi * r2 * height),
        "prism area": _rel(occ_area(prism), 2 * math.pi * r2 + 2 * math.pi * radius * height),
        "torus volume": _rel(occ_volume(torus.Shape()), 2 * math.pi**2 * big * r2),
    }


@pytest.mark.parametrize("degree", range(6, 13))
@pytest.mark.parametrize("radius, center", [(1.0, (0.0, 0.0)), (1e-3, (2e-3, -1e-3)), (1e3, (4e3, 1e3))])
def test_default_representation_makes_opencascade_measure_circles_right(degree: int, radius: float, center: tuple[float, float]) -> None:
    errors = _numbers(circles.circle(degree), radius, center)
    assert max(errors.values()) <= 1e-12, errors


@pytest.mark.parametrize("degree", [6, 8, 12])
@pytest.mark.parametrize("sweep", [30, 90, 180, 270, 350])
def test_default_representation_makes_opencascade_measure_arcs_right(degree: int, sweep: int) -> None:
    """A circular segment (arc + chord), extruded: OpenCascade's area and volume against the exact ones."""
    from rbcad import RationalBezier, RationalBSpline

    theta = math.radians(sweep)
    arc = circles.arc(theta, degree)
    a, b = arc(0.0), arc(1.0)
    segment = RationalBSpline.from_beziers([arc.to_bspline().to_float().beziers()[0], RationalBezier([list(b), list(a)])])
    face = planar_face(segment.place(), representation="per-span")
    exact_area = (theta - math.sin(theta)) / 2
    assert _rel(occ_area(face), exact_area) <= 1e-12
    assert _rel(occ_volume(_prism(face, 1.0)), exact_area) <= 1e-12
    assert _rel(occ_length(to_topods_edge(arc.place())), theta) <= 1e-12


def test_the_measurable_curve_is_the_same_curve() -> None:
    """Knot insertion does not move the curve: OpenCascade's points at rbcad's parameters, to a few ulps."""
    for degree in (2, 4, 6, 8, 12):
        curve = circles.circle(degree, radius=7.5, center=(1.0, -2.0))
        geom = to_geom(curve)
        u = np.linspace(0.0, 1.0, 1001)
        ours = curve(u)
        theirs = np.array([geom.Value(float(t)).Coord()[:2] for t in u])
        assert np.max(np.abs(theirs - ours)) <= 8 * np.spacing(10.0), degree
        spline = from_geom(geom)
        assert len(spline.bezier_intervals()) == len(measurable(curve).bezier_intervals()) or degree == 4


def test_measurable_uses_the_gauss_points_it_targets() -> None:
    for degree in range(2, 13):
        spline = measurable(circles.circle(degree))
        assert gauss_points(spline.degree, len(spline.bezier_intervals())) >= TARGET_GAUSS_POINTS
    assert gauss_points(8, 100) == 61 and gauss_points(1, 1) == 4


@pytest.mark.parametrize("representation", ["sometimes", "", None, 3])
def test_bad_representation_is_an_rbcad_error(representation: str | int | None) -> None:
    with pytest.raises(ParameterRangeError, match="representation must be one of 'measurable', 'as-built', 'per-span'"):
        to_geom(circles.circle(6), representation=representation)  # type: ignore[arg-type]  # None and 3 on purpose
    with pytest.raises(ParameterRangeError, match="representation"):
        planar_face(circles.circle(6).place(), representation=representation)  # type: ignore[arg-type]  # as above


def test_per_span_is_not_one_curve() -> None:
    with pytest.raises(ParameterRangeError, match="per-span"):
        to_geom(circles.circle(2), representation="per-span")


# ---------------------------------------------------------------- the measurements behind the policy
@pytest.mark.parametrize("degree", range(2, 13))
def test_per_span_is_right_at_every_degree(degree: int) -> None:
    """``representation="per-span"``: OpenCascade's own length, disc area, prism volume and area and torus volume of a
    circle within 1e-14 at every degree (measured <= 7.2e-16; a one-edge degree 4 or 5 circle leaves the prism and
    torus ~1e-10 off, the quadratic ~3e-3); a whole circle of one span (degree >= 4) is three edges."""
    curve = circles.circle(degree)
    errors = _numbers(curve, 1.0, (0.0, 0.0), "per-span")
    assert max(abs(e) for e in errors.values()) < 1e-14, errors
    spans = len(curve.beziers())
    assert len(edge_curves(curve.place(), "per-span")) == (3 if spans == 1 else spans)


def test_trap_single_knots_add_gauss_points_on_a_planar_face() -> None:
    """BRepGProp integrates a planar face with one Gauss interval per edge and 2(p+1)k points: the degree-6
    circle as built (1 span, 14 points) is 6e-10 off, with one knot more (28 points) 3e-16."""
    curve = circles.circle(6)
    as_built = _numbers(curve, 1.0, (0.0, 0.0), "as-built")
    refined = _numbers(curve, 1.0, (0.0, 0.0), "measurable")
    assert 1e-10 < as_built["disc"] < 1e-8
    assert refined["disc"] < 1e-14


def test_trap_lateral_faces_need_a_uniform_parametrization() -> None:
    """The lateral face of a prism or revolution is integrated with 18 points over the whole basis curve, whatever
    its knots: the quadratic 4-arc circle stays 3e-3 off in one edge (and OpenCascade's own degree-2 NURBS circle
    1.3e-3), degree 4/5 ~1e-10; one edge per span fixes it (8 quadratic arcs: 1e-16)."""
    for representation in ("as-built", "measurable"):
        errors = _numbers(circles.circle(2), 1.0, (0.0, 0.0), representation)
        assert 1e-3 < errors["prism volume"] < 1e-2
    assert 1e-11 < _numbers(circles.circle(5), 1.0, (0.0, 0.0))["torus volume"] < 1e-9
    per_span = _numbers(circles.quadratic_circle(8), 1.0, (0.0, 0.0), "per-span")
    assert max(per_span.values()) <= 1e-12, per_span
    from OCP.Convert import Convert_ParameterisationType
    from OCP.Geom import Geom_Circle
    from OCP.GeomConvert import GeomConvert

    own = GeomConvert.CurveToBSplineCurve_s(
        Geom_Circle(gp_Ax2(gp_Pnt(0, 0, 0), gp_Dir(0, 0, 1)), 1.0), Convert_ParameterisationType.Convert_TgtThetaOver2
    )
    face = BRepBuilderAPI_MakeFace(BRepBuilderAPI_MakeWire(BRepBuilderAPI_MakeEdge(own).Edge()).Wire(), True).Face()
    assert 1e-4 < _rel(occ_volume(_prism(face, 1.0)), math.pi) < 1e-2


def test_trap_brepgprop_with_eps_never_refines_the_lateral_face() -> None:
    """With eps, BRepGProp integrates a prism's lateral face with ~6 points over the whole circle and never refines
    that direction: no one-edge circle gets within eps=1e-9 (degree 8: 4e-6; OpenCascade's own QuasiAngular
    degree-6 circle: 4e-5).  CadQuery's Volume(tol) takes this path; rbcad's own measure (Gauss-Kronrod) does not."""
    from OCP.BRepGProp import BRepGProp
    from OCP.GProp import GProp_GProps

    from rbcad.occ.measure import volume

    solid = _prism(planar_face(circles.circle(8).place()), 1.0)
    props = GProp_GProps()
    BRepGProp.VolumeProperties_s(solid, props, 1e-9)
    assert 1e-7 < _rel(props.Mass(), math.pi) < 1e-4
    assert _rel(occ_volume(solid), math.pi) < 1e-14 and _rel(volume(solid), math.pi) < 1e-14


@pytest.mark.cli
def test_trap_dprism_thru_all_crashes_on_a_closed_bspline_edge() -> None:
    """BRepFeat_MakeDPrism.PerformThruAll (CadQuery's cutThruAll) ends the process (SIGSEGV) on a face bounded by
    one closed B-spline edge — OpenCascade's own NURBS circle as much as rbcad's; a native circle works.  rbcad's
    adapters guard the constructor (rbcad.occ.evolved: the edge cut in three first); called directly, it still dies."""
    code = (
        "import sys\n"
        "from OCP.BRepFeat import BRepFeat_MakeDPrism\n"
        "from OCP.BRepPrimAPI import BRepPrimAPI_MakeCylinder\n"
        "from OCP.TopoDS import TopoDS_Face\n"
        "from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeEdge, BRepBuilderAPI_MakeWire, BRepBuilderAPI_MakeFace\n"
        "from OCP.Geom import Geom_Circle\n"
        "from OCP.gp import gp_Ax2, gp_Pnt, gp_Dir\n"
        "from OCP.GeomConvert import GeomConvert\n"
        "circle = Geom_Circle(gp_Ax2(gp_Pnt(35, 0, 10), gp_Dir(0, 0, 1)), 5.0)\n"
        "curve = circle if sys.argv[1] == 'native' else GeomConvert.CurveToBSplineCurve_s(circle)\n"
        "face = BRepBuilderAPI_MakeFace(BRepBuilderAPI_MakeWire(BRepBuilderAPI_MakeEdge(curve).Edge()).Wire(), True).Face()\n"
        "feature = BRepFeat_MakeDPrism(BRepPrimAPI_MakeCylinder(50, 10).Shape(), face, TopoDS_Face(), 0.0, False, False)\n"
        "feature.PerformThruAll()\n"
        "print(feature.Shape().IsNull())\n"
    )
    native = subprocess.run([sys.executable, "-c", code, "native"], capture_output=True, text=True, timeout=120)
    bspline = subprocess.run([sys.executable, "-c", code, "bspline"], capture_output=True, text=True, timeout=120)
    assert native.returncode == 0 and native.stdout.strip() == "False"
    assert bspline.returncode < 0, "OpenCascade no longer crashes here: drop the warning in docs/opencascade.md"


_DPRISM_FACE = (
    "import sys\n"
    "from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeEdge, BRepBuilderAPI_MakeWire, BRepBuilderAPI_MakeFace\n"
    "from OCP.Geom import Geom_Circle\n"
    "from OCP.GeomConvert import GeomConvert\n"
    "from OCP.gp import gp_Ax2, gp_Pnt, gp_Dir\n"
    "circle = Geom_Circle(gp_Ax2(gp_Pnt(0, 0, 0), gp_Dir(0, 0, 1)), 5.0)\n"
    "curve = circle if sys.argv[1] == 'native' else GeomConvert.CurveToBSplineCurve_s(circle)\n"
    "pieces = 2 if sys.argv[1] == 'two' else 1\n"
    "first, last = curve.FirstParameter(), curve.LastParameter()\n"
    "wire = BRepBuilderAPI_MakeWire()\n"
    "for k in range(pieces):\n"
    "    step = (last - first) / pieces\n"
    "    wire.Add(BRepBuilderAPI_MakeEdge(curve, first + k * step, first + (k + 1) * step).Edge())\n"
    "face = BRepBuilderAPI_MakeFace(wire.Wire(), True).Face()\n"
)


@pytest.mark.cli
def test_trap_tapered_prism_crashes_on_a_closed_bspline_edge() -> None:
    """``LocOpe_DPrism`` — build123d's and CadQuery's ``extrude(..., taper=...)``, and through ``BRepFeat_MakeDPrism``
    CadQuery's ``cutThruAll``, ``cutBlind("last")`` — ends the process (SIGSEGV) on a face bounded by one closed
    B-spline edge, OpenCascade's own NURBS circle as much as rbcad's (OCCT 7.9.3 and 8.0).  ``BRepFill_Evolved`` cuts
    the profile's edges before its medial axis (``MAT2d_Mat2d``): ``CutEdge`` cuts a closed ``Geom2d_Circle`` in three,
    any other curve only at its curvature extrema and inflexions (``MAT2d_CutCurve``), of which a circle has none; a
    contour of one piece leaves the bisector list empty, and ``CreateMat`` reads its first item (a null pointer).  The
    same circle in two edges works, and a native circle."""
    code = _DPRISM_FACE + (
        "from OCP.LocOpe import LocOpe_DPrism\nimport math\nprint(LocOpe_DPrism(face, 10.0, math.radians(5)).Shape().IsNull())\n"
    )
    runs = {
        kind: subprocess.run([sys.executable, "-c", code, kind], capture_output=True, text=True, timeout=120)
        for kind in ("native", "two", "one")
    }
    assert runs["native"].returncode == 0 and runs["native"].stdout.strip() == "False"
    assert runs["two"].returncode == 0 and runs["two"].stdout.strip() == "False"
    assert runs["one"].returncode < 0, "OpenCascade no longer crashes here: review docs/opencascade.md §14"


def test_trap_unify_same_domain_raises_on_an_extrusion_of_a_closed_non_periodic_bspline() -> None:
    """CadQuery's ``clean()`` after ``union``/``intersect`` (``ShapeUpgrade_UnifySameDomain(s, True, True, True)``)
    raises ``Geom_RectangularTrimmedSurface::U parameters out of range`` where the boolean cut the side of a prism over
    a closed, non-periodic B-spline (rbcad's circles, OpenCascade's own made non-periodic): ``IntUnifyFaces``
    approximates the surface of extrusion (``GeomConvert_ApproxSurface``, 1e-4), makes the copy periodic, then trims
    the original, non-periodic surface over a whole period.  The boolean itself succeeds; build123d's ``clean`` catches
    the exception and warns ("unable to clean").  A native circle, or the circle in two edges, is unified."""
    from OCP.BRepAlgoAPI import BRepAlgoAPI_Fuse
    from OCP.Geom import Geom_Circle
    from OCP.GeomConvert import GeomConvert
    from OCP.ShapeUpgrade import ShapeUpgrade_UnifySameDomain
    from OCP.Standard import Standard_ConstructionError

    def prism(x: float, kind: str) -> Any:
        circle = Geom_Circle(gp_Ax2(gp_Pnt(x, 0, 0), gp_Dir(0, 0, 1)), 10.0)
        curve = circle if kind == "native" else GeomConvert.CurveToBSplineCurve_s(circle)
        if kind != "native" and curve.IsPeriodic():
            curve.SetNotPeriodic()
        pieces = 2 if kind == "two" else 1
        first, last = curve.FirstParameter(), curve.LastParameter()
        wire = BRepBuilderAPI_MakeWire()
        for k in range(pieces):
            step = (last - first) / pieces
            wire.Add(BRepBuilderAPI_MakeEdge(curve, first + k * step, first + (k + 1) * step).Edge())
        return BRepPrimAPI_MakePrism(BRepBuilderAPI_MakeFace(wire.Wire(), True).Face(), gp_Vec(0, 0, 10)).Shape()

    def unify(kind: str) -> Any:
        fused = BRepAlgoAPI_Fuse(prism(0.0, kind), prism(8.0, kind)).Shape()
        unifier = ShapeUpgrade_UnifySameDomain(fused, True, True, True)
        unifier.Build()
        return unifier.Shape()

    assert not unify("native").IsNull() and not unify("two").IsNull()
    with pytest.raises(Standard_ConstructionError, match="U parameters out of range"):
        unify("one")


def test_trap_unify_same_domain_keeps_two_coaxial_extrusions_of_a_bspline_circle_apart() -> None:
    """Two stacked prisms over the same circle, fused and unified (build123d's and CadQuery's ``clean``): native
    circles give one lateral face, B-spline circles (OpenCascade's own, like rbcad's) two.  ``IsSameDomain``
    (ShapeUpgrade_UnifySameDomain.cxx) merges faces on the same surface handle and location, on planes, on elementary
    surfaces, and on surfaces swept from a ``Geom_Circle`` or ``Geom_Line``; a surface of extrusion over a B-spline is
    none of these, so a part built of two such prisms (the hub flange's bore) keeps one face more than its twin."""
    from OCP.BRepAlgoAPI import BRepAlgoAPI_Fuse
    from OCP.Geom import Geom_Circle
    from OCP.GeomConvert import GeomConvert
    from OCP.ShapeUpgrade import ShapeUpgrade_UnifySameDomain
    from OCP.TopAbs import TopAbs_FACE
    from OCP.TopExp import TopExp_Explorer

    def prism(z: float, native: bool) -> Any:
        circle = Geom_Circle(gp_Ax2(gp_Pnt(0, 0, z), gp_Dir(0, 0, 1)), 10.0)
        curve = circle if native else GeomConvert.CurveToBSplineCurve_s(circle)
        wire = BRepBuilderAPI_MakeWire(BRepBuilderAPI_MakeEdge(curve).Edge()).Wire()
        return BRepPrimAPI_MakePrism(BRepBuilderAPI_MakeFace(wire, True).Face(), gp_Vec(0, 0, 10)).Shape()

    def faces(native: bool) -> int:
        unifier = ShapeUpgrade_UnifySameDomain(BRepAlgoAPI_Fuse(prism(0.0, native), prism(10.0, native)).Shape(), True, True, True)
        unifier.Build()
        explorer, count = TopExp_Explorer(unifier.Shape(), TopAbs_FACE), 0
        while explorer.More():
            count += 1
            explorer.Next()
        return count

    assert faces(native=True) == 3  # top, bottom, one side
    assert faces(native=False) == 4  # the side stays in two


def test_edge_curve_read_back_is_what_was_written() -> None:
    edge = to_topods_edge(circles.quartic_circle().place())
    written = from_geom(curve_of_edge(edge)[0])
    assert written.degree == 4 and np.all(written.weights > 0)


def _crossing_error(degree: int, representation: str, radius: float = 10.0, gap: float = 8.0) -> float:
    """The largest distance (mm) from the exact crossing (at x = gap / 2) of the points ``IntTools_EdgeEdge`` (the
    boolean's edge/edge intersection) finds between the edges of two rbcad circles of ``radius``, ``gap`` apart."""
    from OCP.IntTools import IntTools_EdgeEdge

    curves = edge_curves(circles.circle(degree, radius=radius), representation)
    first = [to_geom(curve) for curve in curves]
    second = [geom.Translated(gp_Vec(gap, 0, 0)) for geom in first]
    x, y = gap / 2, math.sqrt(radius**2 - gap**2 / 4)
    worst, found = 0.0, 0
    for a in first:
        for b in second:
            crossing = IntTools_EdgeEdge(BRepBuilderAPI_MakeEdge(a).Edge(), BRepBuilderAPI_MakeEdge(b).Edge())
            crossing.Perform()
            for k in range(1, crossing.CommonParts().Length() + 1):
                point = a.Value(crossing.CommonParts().Value(k).VertexParameter1())
                worst = max(worst, math.hypot(point.X() - x, abs(point.Y()) - y))
                found += 1
    assert found >= 2
    return worst


def test_trap_edge_edge_finds_the_crossing_of_two_rational_circles_up_to_1e_8_off() -> None:
    """docs/opencascade.md §42: where two rbcad circles cross, ``IntTools_EdgeEdge`` (the boolean's edge/edge
    intersection) puts the point up to ~1e-8 mm off at degrees 3, 5, 7 and from 8 on (measured 7.5e-9 .. 5.8e-8 over
    five pairs of circles, one edge or one per span, OCP 7.9 and 8.0 alike), within 3e-12 mm at degrees 2, 4 and 6:
    its projection of a point on a few-1e-8-long piece of a rational B-spline stops at Extrema's parameter
    resolution (``Resolution(Precision::Confusion())``, 1e-7 mm), not at the crossing."""
    assert _crossing_error(8, "measurable") > 1e-9  # 8.2e-9
    assert max(_crossing_error(8, "per-span", radius, gap) for radius, gap in ((10, 3), (10, 15), (2, 1.3), (5, 7))) > 1e-9  # 3.7e-9
    assert max(_crossing_error(6, "measurable", radius, gap) for radius, gap in ((10, 8), (10, 3), (10, 15), (2, 1.3), (5, 7))) < 1e-11


def test_trap_the_cut_of_two_rbcad_cylinders_is_as_far_off_as_that_crossing() -> None:
    """docs/opencascade.md §42: the cut of two prisms over degree-8 rbcad circles (radius 10, 8 apart, height 10): the
    crossing's vertices are where ``IntTools_EdgeEdge`` put them (9e-9 mm off), OpenCascade's volume 4.7e-10 off the
    exact one (both OCP versions); the second prism placed by a location instead (build123d's ``Pos(8, 0) * part``)
    gives other boxes, and 1.1e-11; degree 6, 1.1e-11."""
    from OCP.BRepAlgoAPI import BRepAlgoAPI_Cut
    from OCP.gp import gp_Trsf
    from OCP.TopLoc import TopLoc_Location

    def prism(degree: int, dx: float = 0.0) -> Any:
        return _prism(planar_face(circles.circle(degree, radius=10.0).translate([dx, 0.0])), 10.0)

    radius, gap, height = 10.0, 8.0, 10.0
    lens = 2 * radius**2 * math.acos(gap / (2 * radius)) - gap / 2 * math.sqrt(4 * radius**2 - gap**2)
    exact = height * (math.pi * radius**2 - lens)
    shift = gp_Trsf()
    shift.SetTranslation(gp_Vec(gap, 0, 0))

    def cut(first: Any, second: Any) -> float:
        return _rel(occ_volume(BRepAlgoAPI_Cut(first, second).Shape()), exact)

    assert cut(prism(8), prism(8, gap)) > 1e-10  # 4.66e-10
    assert cut(prism(8), prism(8).Moved(TopLoc_Location(shift))) < 5e-11  # 1.08e-11
    assert cut(prism(6), prism(6, gap)) < 5e-11  # 1.09e-11
