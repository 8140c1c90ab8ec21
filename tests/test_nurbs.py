"""``rbcad.occ.convert.to_nurbs.to_nurbs``: whole shapes to exact NURBS of one degree, topology kept, OpenCascade's numbers right.

Tolerances: geometry (sampled distance both ways between each converted curve or surface and its original) within
1e-12 of the model's size, a few ulps of its coordinates; volumes and areas integrated span by span
(:mod:`rbcad.occ.integrals`, measured ~1e-15 against closed forms) within 1e-12; OpenCascade's own volume (``BRepGProp`` without eps, build123d's ``.volume``)
within 1e-9 from degree 5 on — degrees 2..4 are pinned separately: their whole turns are splines with joints, which
BRepGProp's single Gauss interval per face cannot integrate (``test_trap_*`` below, docs/opencascade.md §21).
"""

from __future__ import annotations

import math
from functools import cache, lru_cache
from pathlib import Path
from typing import Any

import numpy as np
import pytest

pytest.importorskip("OCP")

from rbcad.errors import ParameterRangeError, ShapeError
from rbcad.occ import solids
from rbcad.occ._compat import IndexedMapOfShape, topods_edge, topods_face
from rbcad.occ.convert import arcs, census, nurbs_surfaces, pcurves
from rbcad.occ.convert import to_native as native
from rbcad.occ.convert import to_nurbs as nurbs
from rbcad.occ.integrals import integrals
from rbcad.occ.measure import occ_area, occ_volume, volume
from rbcad.occ.shapes import distinct
from tests.helpers import SAMPLES, random_rational_pcurve

DEGREES = (2, 3, 5, 8)
SAMPLE_FILES = ("as1-oc-214.stp", "as1_pe_203.stp", "base_interface_AP214.STEP", "featuretype.STEP", "screw.step")


def _gk(shape: Any) -> float:
    """The volume integrated span by span (:mod:`rbcad.occ.integrals`, ~1e-15; OpenCascade's Gauss–Kronrod is not
    reliable on rational B-spline faces, ``test_trap_gauss_kronrod_...``)."""
    return integrals(shape)[1]


def _topology(shape: Any) -> dict[str, int]:
    from OCP.TopAbs import TopAbs_EDGE, TopAbs_FACE, TopAbs_SHELL, TopAbs_SOLID, TopAbs_VERTEX, TopAbs_WIRE
    from OCP.TopExp import TopExp

    out = {}
    for name, kind in (
        ("solids", TopAbs_SOLID),
        ("shells", TopAbs_SHELL),
        ("faces", TopAbs_FACE),
        ("wires", TopAbs_WIRE),
        ("edges", TopAbs_EDGE),
        ("vertices", TopAbs_VERTEX),
    ):
        placed = IndexedMapOfShape()
        TopExp.MapShapes_s(shape, kind, placed)
        out[name] = placed.Extent()
        out["distinct " + name] = len(distinct(shape, kind))
    return out


def _degrees(shape: Any) -> tuple[set[tuple[str, int]], set[tuple[str, int, int]]]:
    """``{(class, degree)}`` of the distinct edges' 3-D curves and ``{(class, u degree, v degree)}`` of the faces' surfaces."""
    from OCP.BRep import BRep_Tool
    from OCP.TopAbs import TopAbs_EDGE, TopAbs_FACE

    curves: set[tuple[str, int]] = set()
    for edge in map(topods_edge, distinct(shape, TopAbs_EDGE)):
        if not BRep_Tool.Degenerated_s(edge):
            curve = BRep_Tool.Curve_s(edge, 0.0, 0.0)
            curves.add((type(curve).__name__, curve.Degree() if hasattr(curve, "Degree") else -1))
    surfaces: set[tuple[str, int, int]] = set()
    for face in map(topods_face, distinct(shape, TopAbs_FACE)):
        surface = BRep_Tool.Surface_s(face)
        u, v = (surface.UDegree(), surface.VDegree()) if hasattr(surface, "UDegree") else (-1, -1)
        surfaces.add((type(surface).__name__, u, v))
    return curves, surfaces


def _min_weight(shape: Any) -> float:
    from OCP.BRep import BRep_Tool
    from OCP.TopAbs import TopAbs_EDGE, TopAbs_FACE

    smallest = math.inf
    for face in map(topods_face, distinct(shape, TopAbs_FACE)):
        s = BRep_Tool.Surface_s(face)
        smallest = min([smallest] + [s.Weight(i, j) for i in range(1, s.NbUPoles() + 1) for j in range(1, s.NbVPoles() + 1)])
    for edge in map(topods_edge, distinct(shape, TopAbs_EDGE)):
        if not BRep_Tool.Degenerated_s(edge):
            c = BRep_Tool.Curve_s(edge, 0.0, 0.0)
            smallest = min([smallest] + [c.Weight(i) for i in range(1, c.NbPoles() + 1)])
    return smallest


def _valid(shape: Any) -> bool:
    from OCP.BRepCheck import BRepCheck_Analyzer

    return bool(BRepCheck_Analyzer(shape).IsValid())


def _native_models() -> dict[str, Any]:
    """OpenCascade's own primitives and booleans: every elementary surface, seams, poles, an apex, REVERSED faces."""
    from OCP.BRepAlgoAPI import BRepAlgoAPI_Cut, BRepAlgoAPI_Fuse
    from OCP.BRepFilletAPI import BRepFilletAPI_MakeFillet
    from OCP.BRepPrimAPI import (
        BRepPrimAPI_MakeBox,
        BRepPrimAPI_MakeCone,
        BRepPrimAPI_MakeCylinder,
        BRepPrimAPI_MakeSphere,
        BRepPrimAPI_MakeTorus,
    )
    from OCP.gp import gp_Ax2, gp_Dir, gp_Pnt

    box = BRepPrimAPI_MakeBox(gp_Pnt(-10, -10, 0), 20, 20, 5).Shape()
    hole = BRepPrimAPI_MakeCylinder(gp_Ax2(gp_Pnt(0, 0, -1), gp_Dir(0, 0, 1)), 4, 10).Shape()
    plate = BRepAlgoAPI_Cut(box, hole).Shape()
    boss = BRepAlgoAPI_Fuse(box, BRepPrimAPI_MakeCylinder(gp_Ax2(gp_Pnt(0, 0, 5), gp_Dir(0, 0, 1)), 3, 4).Shape()).Shape()
    fillet = BRepFilletAPI_MakeFillet(boss)
    from OCP.BRepAdaptor import BRepAdaptor_Curve
    from OCP.GeomAbs import GeomAbs_Circle
    from OCP.TopAbs import TopAbs_EDGE
    from OCP.TopExp import TopExp_Explorer

    explorer = TopExp_Explorer(boss, TopAbs_EDGE)
    while explorer.More():
        edge = topods_edge(explorer.Current())
        curve = BRepAdaptor_Curve(edge)
        if curve.GetType() == GeomAbs_Circle and abs(curve.Circle().Location().Z() - 5) < 1e-9:
            fillet.Add(1.0, edge)
        explorer.Next()
    return {
        "box": BRepPrimAPI_MakeBox(1, 2, 3).Shape(),
        "cylinder": BRepPrimAPI_MakeCylinder(gp_Ax2(gp_Pnt(1, 2, 3), gp_Dir(1, 1, 0)), 2.5, 7).Shape(),
        "cone": BRepPrimAPI_MakeCone(3, 1, 4).Shape(),
        "apex cone": BRepPrimAPI_MakeCone(3, 0, 4).Shape(),
        "sphere": BRepPrimAPI_MakeSphere(gp_Pnt(1, -2, 0.5), 3).Shape(),
        "torus": BRepPrimAPI_MakeTorus(5, 1.5).Shape(),
        "torus quarter": BRepPrimAPI_MakeTorus(gp_Ax2(), 5, 1.5, math.pi / 2).Shape(),
        "plate with hole": plate,
        "filleted boss": fillet.Shape(),
    }


@lru_cache(maxsize=1)
def _models() -> dict[str, Any]:
    return _native_models()


MODELS = tuple(_native_models())


@cache
def _converted(name: str, degree: int) -> nurbs.NurbsResult:
    return nurbs.to_nurbs(_models()[name], degree)


# ------------------------------------------------------------------ native models x degrees


@pytest.mark.parametrize("degree", DEGREES)
@pytest.mark.parametrize("name", MODELS)
def test_every_curve_and_surface_becomes_an_exact_bspline_of_the_degree(name: str, degree: int) -> None:
    result = _converted(name, degree)
    curves, surfaces = _degrees(result.shape)
    assert curves == {("Geom_BSplineCurve", degree)}
    assert surfaces == {("Geom_BSplineSurface", degree, degree)}
    assert _min_weight(result.shape) > 0
    report = result.report
    assert report.exact_faces == report.faces and report.exact_edges == report.edges
    assert report.kept == {"edges": 0, "faces": 0} and report.approximated == {"edges": 0, "faces": 0}
    assert report.relative_distance <= 1e-12  # measured <= 1.7e-15
    assert report.exact_pcurves == report.pcurves and not report.fitted_faces


@pytest.mark.parametrize("degree", DEGREES)
@pytest.mark.parametrize("name", MODELS)
def test_topology_validity_and_exact_volume_are_kept(name: str, degree: int) -> None:
    original, result = _models()[name], _converted(name, degree)
    assert _topology(result.shape) == _topology(original)
    assert _valid(original) and _valid(result.shape) and result.report.valid_after
    assert _gk(result.shape) == pytest.approx(_gk(original), rel=1e-12)  # measured <= 5e-15


@pytest.mark.parametrize("degree", (5, 6, 8, 12))
@pytest.mark.parametrize("name", MODELS)
def test_opencascades_own_volume_and_area_are_right_from_degree_5(name: str, degree: int) -> None:
    """BRepGProp without eps — what build123d's ``part.volume`` and CadQuery's ``Volume()`` report (measured <= 4e-15)."""
    original = _models()[name]
    shape = _converted(name, degree).shape if degree in DEGREES else nurbs.to_nurbs(original, degree, verify=False).shape
    assert occ_volume(shape) == pytest.approx(_gk(original), rel=1e-9)
    assert occ_area(shape) == pytest.approx(occ_area(original), rel=1e-9)


def test_the_input_is_not_modified_and_copy_false_converts_in_place() -> None:
    shape = _native_models()["plate with hole"]
    before = _degrees(shape)
    nurbs.to_nurbs(shape, 5)
    assert _degrees(shape) == before
    result = nurbs.to_nurbs(shape, 5, copy=False)
    assert result.shape.IsSame(shape)
    assert _degrees(shape) == ({("Geom_BSplineCurve", 5)}, {("Geom_BSplineSurface", 5, 5)})


def test_the_parameters_of_edges_and_vertices_are_kept() -> None:
    """A converted circle edge runs over the same parameter range, its ends exactly where the old ones were."""
    from OCP.BRep import BRep_Tool
    from OCP.TopAbs import TopAbs_EDGE

    original = _models()["filleted boss"]
    result = _converted("filleted boss", 8).shape
    old = [topods_edge(e) for e in distinct(original, TopAbs_EDGE)]
    new = [topods_edge(e) for e in distinct(result, TopAbs_EDGE)]
    for a, b in zip(old, new):
        if BRep_Tool.Degenerated_s(a):
            continue
        assert BRep_Tool.Range_s(a) == BRep_Tool.Range_s(b)
        first, last = BRep_Tool.Range_s(a)
        for t in (first, last, 0.5 * (first + last)):
            p, q = BRep_Tool.Curve_s(a, 0.0, 0.0).Value(t), BRep_Tool.Curve_s(b, 0.0, 0.0).Value(t)
            if t in (first, last):
                assert p.Distance(q) <= 1e-14 * 20


def test_progress_is_reported_over_faces_and_edges() -> None:
    calls: list[tuple[int, int]] = []
    nurbs.to_nurbs(_models()["cylinder"], 5, progress=lambda done, total: calls.append((done, total)))
    assert calls and calls[-1][0] == calls[-1][1] == 3 + 3  # 3 faces, 3 edges (two circles and the seam)
    assert [d for d, _ in calls] == sorted(d for d, _ in calls)


# ------------------------------------------------------------------ rbcad's own solids (the gallery's)


RBCAD_SOLIDS = {
    "cylinder": lambda: solids.cylinder(2, 5),
    "nurbs-cylinder": lambda: solids.cylinder(2, 5, nurbs=True),
    "cone": lambda: solids.cone(3, 1, 4),  # a revolution of straight lines only: nothing of degree 8 in it
    "sphere": lambda: solids.sphere(3),
    "nurbs-torus": lambda: solids.torus(5, 1.5, nurbs=True),
    "washer": lambda: solids.washer(10, 4, 2),
    "elbow": lambda: solids.elbow(20, 5, 90, wall=1),
    "plate": lambda: solids.plate_with_holes(60, 40, 5, 4, 2, 3),
}


@pytest.mark.parametrize("name", RBCAD_SOLIDS)
@pytest.mark.parametrize("degree", (3, 8))
def test_rbcad_solids_convert_exactly(name: str, degree: int) -> None:
    """Prisms and revolutions over rbcad curves (surfaces of extrusion and revolution of B-splines) and all-NURBS solids."""
    shape = RBCAD_SOLIDS[name]()
    result = nurbs.to_nurbs(shape, degree)
    curves, surfaces = _degrees(result.shape)
    report = result.report
    placed = {k: v for k, v in _topology(shape).items() if not k.startswith("distinct")}
    assert report.valid_after and {k: v for k, v in _topology(result.shape).items() if not k.startswith("distinct")} == placed
    assert report.relative_distance <= 1e-12
    assert _gk(result.shape) == pytest.approx(_gk(shape), rel=1e-12)
    if degree == 8:  # rbcad's own curves are of degree 8: all of them can be degree 8
        assert curves == {("Geom_BSplineCurve", 8)} and surfaces == {("Geom_BSplineSurface", 8, 8)}
        assert occ_volume(result.shape) == pytest.approx(_gk(shape), rel=1e-9)
    elif name != "cone":  # degree-8 circles cannot be lowered: kept, and counted
        assert report.kept["edges"] + report.kept["faces"] > 0


def test_trap_brepgprop_cannot_integrate_a_c0_face() -> None:
    """A prism of a face whose outline is ONE edge, a C0 polyline B-spline (what rbcad's plate was until this issue),
    has one lateral face across the four corners: BRepGProp integrates it in one Gauss interval (docs/opencascade.md
    §21), 2.8 % off as a surface of extrusion and 0.85 % off once a B-spline (measured); the span-by-span integral
    is exact.  rbcad's plate now has one edge per side (``hole_representation``), so OpenCascade measures it right."""
    from OCP.BRepPrimAPI import BRepPrimAPI_MakePrism
    from OCP.gp import gp_Vec

    from rbcad.kernel.bspline import RationalBSpline
    from rbcad.occ.faces import planar_face

    corners = [(0.0, 0.0), (60.0, 0.0), (60.0, 40.0), (0.0, 40.0), (0.0, 0.0)]
    outline = RationalBSpline.from_beziers([solids._segment(p, q) for p, q in zip(corners, corners[1:])])
    hole = solids._circle(8, 4).translate([30, 20])
    frame = ((0, 0, 0), (0, 0, 1), (1, 0, 0))
    one_edge = BRepPrimAPI_MakePrism(planar_face(outline.place(*frame), [hole.place(*frame)]), gp_Vec(0, 0, 5)).Shape()
    exact = (60 * 40 - math.pi * 16) * 5
    assert abs(occ_volume(one_edge) / exact - 1) > 1e-3
    assert abs(occ_volume(nurbs.to_nurbs(one_edge, 8, verify=False).shape) / exact - 1) > 1e-3
    assert _gk(one_edge) == pytest.approx(exact, rel=1e-13)
    plate = RBCAD_SOLIDS["plate"]()
    assert occ_volume(plate) == pytest.approx((60 * 40 - 6 * math.pi * 16) * 5, rel=1e-12)


# ------------------------------------------------------------------ the shared STEP samples x degrees


@cache
def _sample(name: str) -> Any:
    from OCP.BRep import BRep_Builder
    from OCP.TopoDS import TopoDS_Compound

    from rbcad.occ.step import import_step

    builder, compound = BRep_Builder(), TopoDS_Compound()
    builder.MakeCompound(compound)
    for item in import_step(SAMPLES / name):
        builder.Add(compound, item.shape)
    return compound


@cache
def _sample_converted(name: str, degree: int) -> nurbs.NurbsResult:
    return nurbs.to_nurbs(_sample(name), degree)


@pytest.mark.slow
@pytest.mark.parametrize("degree", DEGREES)
@pytest.mark.parametrize("name", SAMPLE_FILES)
def test_step_samples_convert_with_topology_validity_and_volume_kept(name: str, degree: int) -> None:
    """Every sample x degree: valid, same topology, geometry within 1e-12 of the size, the same volume.

    The screw's B-spline edges lie up to 3e-4 mm off their tori in the file itself (``pcurve_deviation_before``), so
    its new pcurves are fitted to the old face boundaries (within 1e-12 of the size): its volume is kept too.
    Curves and surfaces of a degree above ``degree`` are kept (no exact lowering exists) and counted.
    """
    original = _sample(name)
    result = _sample_converted(name, degree)
    report = result.report
    assert report.valid_before and report.valid_after
    assert _topology(result.shape) == _topology(original)
    assert report.relative_distance <= 1e-12
    assert report.exact_edges + report.kept["edges"] == report.edges
    assert report.exact_faces + report.kept["faces"] == report.faces
    assert report.approximated == {"edges": 0, "faces": 0}
    assert report.volume_after == pytest.approx(report.volume_before, rel=1e-12)  # measured <= 1.4e-13 (the screw)
    assert report.area_after == pytest.approx(report.area_before, rel=1e-12)
    for face in report.fitted_faces:
        assert face.fit_error <= 1e-12 * report.size
    assert report.pcurve_deviation <= max(report.pcurve_deviation_before, 1e-12 * report.size) * (1 + 1e-6)
    if degree >= 5:
        assert report.kept == {"edges": 0, "faces": 0}


@pytest.mark.parametrize("name", SAMPLE_FILES)
def test_step_samples_opencascade_volume_is_no_worse_and_mostly_right(name: str) -> None:
    """OpenCascade's own volume at degree 8, against Gauss–Kronrod of the original.

    Measured after / before: as1 1.2e-8 / 6.1e-6 (its 28 polynomial near-circle arcs lie 2.8e-5 mm off their
    cylinders in the file), featuretype 1.1e-6 / 4.4e-4 (one freeform B-spline face of the file, its own knots), the
    screw 1.6503e-6 / 1.6500e-6 (its B-spline edges 3e-4 mm off their tori), the others ~1e-15.  The screw's is
    BRepGProp's own quadrature error on two thread faces, and it moves with the pcurves' last bits: fits that differ
    by 1e-13 gave 1.6469e-6 and 1.6503e-6 at degree 8, 1.589e-6 and 1.658e-6 at degree 5 (one face's integral
    changes by 5e-8 of itself; the span-by-span volume of both is exact to 1.5e-14).  "No worse" is therefore
    within 5 % of the input's error, not to the last digit.
    """
    report = _sample_converted(name, 8).report
    exact = report.volume_before
    before = abs(report.occ_volume_before / exact - 1)
    after = abs(report.occ_volume_after / exact - 1)
    limit = {"as1-oc-214.stp": 3e-8, "featuretype.STEP": 3e-6, "screw.step": 2e-6}.get(name, 1e-9)
    assert after <= max(limit, 1e-9)
    assert after <= 1.05 * before + 1e-12


# ------------------------------------------------------------------ round trip native -> nurbs -> native


def _analytic(shape: Any) -> list[tuple[str, tuple[float, ...]]]:
    """Each distinct face's surface kind with its parameters, and each circle's radius and centre, sorted."""
    from OCP.BRep import BRep_Tool
    from OCP.BRepAdaptor import BRepAdaptor_Curve, BRepAdaptor_Surface
    from OCP.GeomAbs import GeomAbs_Circle, GeomAbs_Cone, GeomAbs_Cylinder, GeomAbs_Sphere, GeomAbs_Torus
    from OCP.TopAbs import TopAbs_EDGE, TopAbs_FACE

    out: list[tuple[str, tuple[float, ...]]] = []
    for face in map(topods_face, distinct(shape, TopAbs_FACE)):
        surface = BRepAdaptor_Surface(face, False)
        kind = surface.GetType()
        if kind == GeomAbs_Cylinder:
            out.append(("cylinder", (surface.Cylinder().Radius(),)))
        elif kind == GeomAbs_Cone:  # its reference radius depends on where its frame sits on the axis: the apex does not
            out.append(("cone", (abs(surface.Cone().SemiAngle()), *surface.Cone().Apex().Coord())))
        elif kind == GeomAbs_Sphere:
            out.append(("sphere", (surface.Sphere().Radius(), *surface.Sphere().Location().Coord())))
        elif kind == GeomAbs_Torus:
            out.append(("torus", (surface.Torus().MajorRadius(), surface.Torus().MinorRadius())))
        else:
            out.append((census.surface_kind(face), ()))
    for edge in map(topods_edge, distinct(shape, TopAbs_EDGE)):
        if BRep_Tool.Degenerated_s(edge):
            continue
        curve = BRepAdaptor_Curve(edge)
        if curve.GetType() == GeomAbs_Circle:
            out.append(("circle", (curve.Circle().Radius(), *curve.Circle().Location().Coord())))
        else:
            out.append((census.curve_kind(edge), ()))
    return sorted((kind, tuple(round(v, 9) + 0.0 for v in values)) for kind, values in out)


@pytest.mark.parametrize("degree", (5, 8))
@pytest.mark.parametrize("name", ["cylinder", "cone", "sphere", "torus", "plate with hole", "filleted boss"])
def test_round_trip_native_nurbs_native_gives_back_the_types_and_parameters(name: str, degree: int) -> None:
    original = _models()[name]
    back = native.to_native(_converted(name, degree).shape).shape
    a, b = _analytic(original), _analytic(back)
    assert [kind for kind, _ in a] == [kind for kind, _ in b]
    for (_, p), (_, q) in zip(a, b):
        assert np.allclose(p, q, rtol=1e-9, atol=1e-9 * 20)
    assert _valid(back)
    assert _gk(back) == pytest.approx(_gk(original), rel=1e-12)


# ------------------------------------------------------------------ rbcad check finds the former circles exact


@pytest.mark.parametrize("degree", (2, 5, 8))
def test_check_after_to_nurbs_finds_every_former_circle_exact_with_its_parameters(tmp_path: Any, degree: int) -> None:
    from rbcad.occ.step import export_step
    from rbcad.occ.stepcheck import inspect_step

    original = _models()["filleted boss"]
    path = tmp_path / f"boss-{degree}.step"
    export_step(nurbs.to_nurbs(original, degree).shape, path)
    report = inspect_step(path)
    circles = sorted((round(c["radius"], 9), tuple(round(v, 9) for v in c["center"])) for c in report["curves"] if c["status"] == "exact")
    from OCP.BRepAdaptor import BRepAdaptor_Curve
    from OCP.GeomAbs import GeomAbs_Circle
    from OCP.TopAbs import TopAbs_EDGE

    expected = []
    for edge in map(topods_edge, distinct(original, TopAbs_EDGE)):
        curve = BRepAdaptor_Curve(edge)
        if curve.GetType() == GeomAbs_Circle:
            expected.append((round(curve.Circle().Radius(), 9), tuple(round(v, 9) + 0.0 for v in curve.Circle().Location().Coord())))
    assert circles == sorted(expected)
    assert report["summary"]["near"] == 0 and report["summary"]["not_circle"] == 0
    kinds: dict[str, int] = {}
    for surface in report["surfaces"]:
        kinds[surface["status"]] = kinds.get(surface["status"], 0) + 1
    assert kinds == {"plane": 7, "cylinder": 1, "torus": 1}  # every face of the boss, as it was


# ------------------------------------------------------------------ bad input


@pytest.mark.parametrize("degree", [1, 13, 2.5, "8", None, True])
def test_bad_degree_is_one_line_rbcad_error(degree: Any) -> None:
    with pytest.raises(ParameterRangeError, match="degree"):
        nurbs.to_nurbs(_models()["box"], degree)


def test_not_a_shape_is_an_rbcad_error() -> None:
    from OCP.TopoDS import TopoDS_Shape

    with pytest.raises(ShapeError):
        nurbs.to_nurbs("box", 5)
    with pytest.raises(ShapeError):
        nurbs.to_nurbs(TopoDS_Shape(), 5)


# ------------------------------------------------------------------ OpenCascade traps found here


def _cylinder_with_v_spans(degree: int, balance: bool) -> Any:
    """A native cylinder converted, with or without the v knots that match its u spans."""
    from OCP.BRepPrimAPI import BRepPrimAPI_MakeCylinder

    original = nurbs_surfaces.balanced
    try:
        if not balance:
            nurbs_surfaces.balanced = lambda converted: converted
        return nurbs.to_nurbs(BRepPrimAPI_MakeCylinder(2, 5).Shape(), degree, verify=False).shape
    finally:
        nurbs_surfaces.balanced = original


def test_trap_brepgprop_volume_counts_v_spans_for_the_u_integral() -> None:
    """BRepGProp_Gauss (volume, no eps) integrates each face along u from its first parameter in ONE interval with
    min(max(N_edge, N_v), 61) points, N_v = 2 max(4, (p_v + 1) k_v) counting the *v* spans: a degree-5 NURBS cylinder
    whose straight direction has one span gets 12 points around its circle, 2.7e-7 off (measured); with as many v
    spans as u spans, 4.5e-16.  A future OCCT that counts u spans (or splits at knots) makes the first check fail."""
    exact = math.pi * 4 * 5
    assert abs(occ_volume(_cylinder_with_v_spans(5, balance=False)) / exact - 1) > 1e-8
    assert abs(occ_volume(_cylinder_with_v_spans(5, balance=True)) / exact - 1) < 1e-13


@pytest.mark.parametrize("degree", (2, 3, 4))
def test_trap_brepgprop_cannot_integrate_a_whole_turn_of_degree_up_to_4(degree: int) -> None:
    """A whole turn of degree <= 4 is a spline of several arcs (no single span has positive weights): its speed has
    kinks at the joints, and BRepGProp's single Gauss interval of at most 61 points converges only algebraically
    there.  Measured on a NURBS torus: 5.7e-4 (degree 2), 9.6e-5 (3), 3.4e-5 (4) whatever the knots; from degree 5
    (one span) 1e-15.  Pinned so that an OCCT that splits its integrals at knots is noticed."""
    from OCP.BRepPrimAPI import BRepPrimAPI_MakeTorus

    torus = BRepPrimAPI_MakeTorus(5, 2).Shape()
    shape = nurbs.to_nurbs(torus, degree, verify=False).shape
    assert abs(occ_volume(shape) / _gk(torus) - 1) > 1e-6
    assert _gk(shape) == pytest.approx(_gk(torus), rel=1e-12)  # the geometry is exact: only the integration is off


def test_trap_seam_pcurves_read_on_a_reversed_face_come_back_swapped() -> None:
    """BRep_Tool.CurveOnSurface reverses the edge on a REVERSED face before choosing a seam's pcurve, but
    BRep_Builder.UpdateEdge(E, C1, C2, F) stores C1 for E's own orientation whatever F's: reading a hole's seam on
    its (REVERSED) face and storing the pair back swaps them — the shape turns invalid (measured before the fix: a
    build123d plate with a hole gained 2/3 pi of ``part.volume``).  rbcad reads on the FORWARD face (docs/opencascade.md
    §22)."""
    from OCP.BRep import BRep_Builder, BRep_Tool
    from OCP.TopAbs import TopAbs_EDGE, TopAbs_FACE, TopAbs_FORWARD, TopAbs_REVERSED
    from OCP.TopExp import TopExp_Explorer

    shape = nurbs.to_nurbs(_native_models()["plate with hole"], 5, verify=False).shape  # a copy we may break

    def seam_of(face: Any) -> Any:
        explorer = TopExp_Explorer(face, TopAbs_EDGE)
        while explorer.More():
            edge = topods_edge(explorer.Current())
            if BRep_Tool.IsClosed_s(edge, face):
                return topods_edge(edge.Oriented(TopAbs_FORWARD))
            explorer.Next()
        return None

    hole = next(f for f in map(topods_face, distinct(shape, TopAbs_FACE)) if f.Orientation() == TopAbs_REVERSED and seam_of(f) is not None)
    seam = seam_of(hole)
    as_read = (BRep_Tool.CurveOnSurface_s(seam, hole, 0.0, 0.0), BRep_Tool.CurveOnSurface_s(topods_edge(seam.Reversed()), hole, 0.0, 0.0))
    on_forward = topods_face(hole.Oriented(TopAbs_FORWARD))
    as_stored = (
        BRep_Tool.CurveOnSurface_s(seam, on_forward, 0.0, 0.0),
        BRep_Tool.CurveOnSurface_s(topods_edge(seam.Reversed()), on_forward, 0.0, 0.0),
    )
    assert as_read[0].Value(1.0).X() == as_stored[1].Value(1.0).X() != as_stored[0].Value(1.0).X()
    assert _valid(shape)
    BRep_Builder().UpdateEdge(seam, as_stored[0], as_stored[1], hole, BRep_Tool.Tolerance_s(seam))
    assert _valid(shape)  # read on the FORWARD face: stored back as it was
    BRep_Builder().UpdateEdge(seam, as_read[0], as_read[1], hole, BRep_Tool.Tolerance_s(seam))
    assert not _valid(shape)  # read on the REVERSED face: swapped


def test_trap_gauss_kronrod_volume_stops_short_on_a_cubic_torus() -> None:
    """``BRepGProp.VolumePropertiesGK`` on the degree-3 NURBS torus: 8.3e-10 off whatever ``Eps`` (1e-10..1e-14) and
    ``IsUseSpan``, its own error estimate ~1.6e-8 (measured); degrees 2, 4, 5, 8: ~1e-15.  The span-by-span
    integrals agree with the closed form to 1e-15 at every degree, so they, not Gauss–Kronrod, are the reference."""
    from OCP.BRepPrimAPI import BRepPrimAPI_MakeTorus

    exact = 2 * math.pi**2 * 5 * 1.5**2
    shape = nurbs.to_nurbs(BRepPrimAPI_MakeTorus(5, 1.5).Shape(), 3, verify=False).shape
    assert abs(volume(shape, eps=1e-13) / exact - 1) > 1e-10
    area, vol = integrals(shape)
    assert vol == pytest.approx(exact, rel=1e-14) and area == pytest.approx(4 * math.pi**2 * 5 * 1.5, rel=1e-14)


def _read_back(kind: str, folder: Path) -> Any:
    from rbcad.occ.step import export_step, import_step

    made = (
        solids.cylinder(1.0, 2.0, degree=6, nurbs=True)
        if kind == "cylinder"
        else solids.torus(3.0, 1.0, degree=6, profile_degree=6, nurbs=True)
    )
    (item,) = import_step(export_step({kind: made}, folder / f"{kind}.step"))
    return made, item.shape


def test_trap_step_reader_makes_closed_bspline_surfaces_periodic(tmp_path: Path) -> None:
    """Pin (docs/opencascade.md §27): rbcad's NURBS cylinder has clamped B-spline faces closed in v; written to STEP
    and read back by OpenCascade, they are periodic in v (``IsVPeriodic``), their poles and knots one period's."""
    from OCP.BRep import BRep_Tool
    from OCP.TopAbs import TopAbs_FACE

    from rbcad.occ.shapes import distinct, unwrap

    made, back = _read_back("cylinder", tmp_path)
    assert not any(BRep_Tool.Surface_s(face).IsVPeriodic() for face in distinct(unwrap(made), TopAbs_FACE))
    assert all(BRep_Tool.Surface_s(face).IsVPeriodic() for face in distinct(back, TopAbs_FACE))


def test_trap_update_edge_gives_a_degenerated_edge_an_infinite_range(tmp_path: Path) -> None:
    """Pin (docs/opencascade.md §28): on rbcad's NURBS cylinder read back from STEP, ``BRep_Builder.UpdateEdge`` of a
    degenerated edge (a disc cap's centre) with its own pcurve sets its range to (-2e100, 2e100): it has no 3-D curve
    to take the range from.  (On a ``ShapeCustom.ScaleShape`` copy the range stays.)"""
    from OCP.BRep import BRep_Builder, BRep_Tool
    from OCP.TopAbs import TopAbs_EDGE, TopAbs_FACE
    from OCP.TopExp import TopExp_Explorer

    from rbcad.occ._compat import topods_edge
    from rbcad.occ.shapes import distinct

    _, back = _read_back("cylinder", tmp_path)
    changed = []
    for face in distinct(back, TopAbs_FACE):
        explorer = TopExp_Explorer(face, TopAbs_EDGE)
        while explorer.More():
            edge = topods_edge(explorer.Current())
            explorer.Next()
            if BRep_Tool.Degenerated_s(edge):
                before = BRep_Tool.Range_s(edge, face)
                BRep_Builder().UpdateEdge(edge, BRep_Tool.CurveOnSurface_s(edge, face, 0.0, 0.0), face, BRep_Tool.Tolerance_s(edge))
                changed.append((before, BRep_Tool.Range_s(edge, face)))
    assert changed and all(before == (0.0, 1.0) and after[1] - after[0] > 1e100 for before, after in changed)


def test_convert_in_place_keeps_degenerated_edges_ranges(tmp_path: Path) -> None:
    """``rbcad convert --to nurbs`` converts the STEP document's own shape in place: a disc cap's degenerated edge keeps
    its range (§28), so OpenCascade measures the result (it raised ``PeriodicNormalization: Vparameter is too great``)."""
    from rbcad.occ.measure import occ_volume
    from rbcad.occ.step import convert_step, export_step, import_step

    source = export_step({"can": solids.cylinder(1.0, 2.0, degree=6, nurbs=True)}, tmp_path / "can.step")
    report = convert_step(source, tmp_path / "can8.step", lambda shape: nurbs.to_nurbs(shape, 8, copy=False).report)
    assert report.valid_after and report.volume_after == pytest.approx(2 * math.pi, rel=1e-14)
    (item,) = import_step(tmp_path / "can8.step")
    assert occ_volume(item.shape) == pytest.approx(2 * math.pi, rel=1e-12)


@pytest.mark.parametrize("to", ["nurbs 8", "nurbs 3", "native"])
@pytest.mark.parametrize("kind", ["cone", "sphere", "washer", "elbow"])
def test_rbcad_solids_from_step_convert_in_place(kind: str, to: str, tmp_path: Path) -> None:
    """rbcad's own solids written to STEP and converted in place (what ``rbcad convert`` does to the document's
    shape): valid, the span-by-span volume kept to 1e-14, OpenCascade's volume of the file read back within 1e-12
    of it where the faces are converted (p = 8, native) and the input's own OpenCascade error where they are kept
    (degree 6 > 3: §21, at most 3.5e-12 measured)."""
    from rbcad.occ.measure import occ_volume
    from rbcad.occ.step import convert_step, export_step, import_step

    made = {
        "cone": lambda: solids.cone(2.0, 1.0, 2.0, degree=6, nurbs=True),
        "sphere": lambda: solids.sphere(1.5, degree=6, profile_degree=6, nurbs=True),
        "washer": lambda: solids.washer(3.0, 1.0, 0.5, degree=6),
        "elbow": lambda: solids.elbow(5.0, 1.0, 90.0, degree=6),
    }[kind]()
    source = export_step({kind: made}, tmp_path / f"{kind}.step")
    reference = integrals(import_step(source)[0].shape)[1]
    if to == "native":
        report = convert_step(source, tmp_path / "out.step", lambda shape: native.to_native(shape, copy=False).report)
    else:
        report = convert_step(source, tmp_path / "out.step", lambda shape: nurbs.to_nurbs(shape, int(to.split()[1]), copy=False).report)
    assert report.valid_after
    (back,) = import_step(tmp_path / "out.step")
    assert integrals(back.shape)[1] == pytest.approx(reference, rel=1e-14)
    assert occ_volume(back.shape) == pytest.approx(reference, rel=1e-12 if to != "nurbs 3" else 4e-12)


@pytest.mark.parametrize("kind", ["cylinder", "torus"])
def test_span_by_span_integrals_of_periodic_bspline_faces(kind: str, tmp_path: Path) -> None:
    """Periodic B-spline faces (§27) are read as OpenCascade's clamped copy, so the span-by-span integrals are the
    closed forms (read as a clamped spline's, every basis function was zero and both were NaN)."""
    _, back = _read_back(kind, tmp_path)
    area, vol = integrals(back)
    if kind == "cylinder":
        assert vol == pytest.approx(2 * math.pi, rel=1e-14) and area == pytest.approx(6 * math.pi, rel=1e-14)
    else:
        assert vol == pytest.approx(6 * math.pi**2, rel=1e-14) and area == pytest.approx(12 * math.pi**2, rel=1e-14)


@pytest.mark.parametrize("name", MODELS)
def test_span_by_span_integrals_match_opencascade_on_native_faces(name: str) -> None:
    """On OpenCascade's own analytic faces (where its adaptive integrators are exact) the two agree to 1e-14."""
    shape = _models()[name]
    area, vol = integrals(shape)
    assert vol == pytest.approx(volume(shape, eps=1e-13), rel=1e-14)
    assert area == pytest.approx(occ_area(shape), rel=1e-14)


def test_trap_scale_shape_unshares_a_face_a_solid_places_twice() -> None:
    """``ShapeCustom.ScaleShape(shape, 1)`` — the copy that keeps an assembly's instanced parts shared
    (docs/opencascade.md §17) — gives a prism's two caps (one face placed twice by ``BRepPrimAPI_MakePrism``) a
    copy each: the same faces, edges and vertices by placement, one more distinct face (measured 2 -> 3).  Converted
    shapes are counted by placement for that reason (docs/opencascade.md §23)."""
    from OCP.ShapeCustom import ShapeCustom

    prism = solids.cylinder(2, 5)
    copy = ShapeCustom.ScaleShape_s(prism, 1.0)
    before, after = _topology(prism), _topology(copy)
    assert {k: v for k, v in before.items() if not k.startswith("distinct")} == {
        k: v for k, v in after.items() if not k.startswith("distinct")
    }
    assert (before["distinct faces"], after["distinct faces"]) == (2, 3)


@pytest.mark.slow
@pytest.mark.parametrize("name", SAMPLE_FILES)
def test_step_samples_back_to_native_after_nurbs(name: str) -> None:
    """Both directions on every sample: degree 8, then back; valid, the same volume, the analytic faces back."""
    original = _sample(name)
    back = native.to_native(_sample_converted(name, 8).shape)
    report = back.report
    assert report.valid_after
    # the screw's B-spline edges lie up to 3e-4 mm off their tori in the file: projected from those curves, its new
    # pcurves moved the faces' domains by 5.1e-7 of the volume; fitted to the old boundaries, 1.5e-11 (measured)
    # as1's polynomial near-circle arcs lie 2.8e-5 mm from where their faces meet: back native they become those
    # circles, the solid closes up and its volume moves 5.5e-9 (the file's own gap; measured), OpenCascade's with it
    rel = {"screw.step": 1e-10, "as1-oc-214.stp": 2e-8}.get(name, 1e-12)
    assert integrals(back.shape)[1] == pytest.approx(integrals(original)[1], rel=rel)
    if name == "as1-oc-214.stp":
        assert report.curves_from_faces == 28
        assert occ_volume(back.shape) == pytest.approx(integrals(back.shape)[1], rel=1e-12)
    before = census.kind_counts(original)
    analytic = ("plane", "cylinder", "cone", "sphere", "torus")
    # every analytic face comes back analytic (the B-spline faces of the file, as1's cylinders, become analytic too)
    assert sum(report.after[k] for k in analytic) >= sum(before[k] for k in analytic)


# ------------------------------------------------------------------ the pieces of the conversion's hot path


@pytest.mark.parametrize("degree", range(2, 13))
def test_arc_is_measurable_angle_arc_to_rounding(degree: int) -> None:
    """``_arc`` turns one unit arc per sweep into place (the arcs of a model share a few sweeps): it is
    ``measurable(angle_arc(first, last))`` to rounding — the sweep is rounded to 2**-47 rad first (sweeps that differ in
    the file's last digits share an arc), so rows and knots move by at most that, plus a few ulps — and its ends are
    ``first`` and ``last`` exactly."""
    from rbcad.circles.angular import angle_arc
    from rbcad.occ.representation import measurable

    rng = np.random.default_rng(degree)
    ranges = [(0.0, 2 * math.pi), (-math.pi, math.pi), (0.3, 1.2), (1.0, 1.0 + 1e-6), (5.0, 5.0 + 2 * math.pi)]
    ranges += [(a, a + rng.uniform(0.01, 2 * math.pi)) for a in rng.uniform(-7.0, 7.0, 6)]
    eps = float(np.finfo(float).eps)
    for first, last in ranges:
        ours, reference = arcs.arc_over(first, last, degree), measurable(angle_arc(first, last, degree))
        assert (ours.degree, len(ours.knots)) == (reference.degree, len(reference.knots))
        assert (ours.knots[0], ours.knots[-1]) == (first, last)
        scale = max(1.0, abs(first), abs(last))
        knots = np.abs(np.asarray(ours.knots, dtype=float) - np.asarray(reference.knots, dtype=float))
        rows = np.abs(np.asarray(ours.float_homogeneous) - np.asarray(reference.float_homogeneous))
        assert knots.max() <= 2**-47 + 8 * eps * scale
        assert rows.max() <= 2**-47 + 8 * eps


@pytest.mark.parametrize("degree", range(2, 13))
def test_arc_parameter_reaches_the_angle_to_the_last_bits(degree: int) -> None:
    """Newton's inversion of an arc's angle stops after a step below 1e-9 of the range (its error is then ~c s**2):
    the arc at the parameters found points at the wanted angles to ~1 ulp (measured <= 9.5e-16 rad, bound 4 ulps of
    the angles' size), monotone in the angle, ends on the ends (to 1e-13: the arc's own rounding there)."""
    eps = float(np.finfo(float).eps)
    for first, last in ((0.0, 2 * math.pi), (0.3, 1.2), (-math.pi, math.pi), (4.0, 4.0 + 1e-3)):
        arc = arcs.arc_over(first, last, degree)
        angles = np.r_[np.linspace(first, last, 2001), np.random.default_rng(degree).uniform(first, last, 2000)]
        x = arcs.arc_parameter(arc, angles)
        point = arcs._points_2d(arc, x)
        c, s = np.cos(angles), np.sin(angles)
        miss = np.arctan2(point[:, 1] * c - point[:, 0] * s, point[:, 0] * c + point[:, 1] * s)  # signed angle off
        assert np.max(np.abs(miss)) <= 4 * eps * max(1.0, abs(first), abs(last))
        assert np.all(np.diff(x[:2001]) >= 0) and max(abs(x[0] - first), abs(x[2000] - last)) <= 1e-13 * max(1.0, abs(last))


def _plane() -> Any:
    from OCP.Geom import Geom_Plane
    from OCP.gp import gp_Ax3, gp_Dir, gp_Pnt

    return Geom_Plane(gp_Ax3(gp_Pnt(0, 0, 0), gp_Dir(0, 0, 1), gp_Dir(1, 0, 0)))


def _kinked(s: np.ndarray) -> np.ndarray:
    """A parameter curve with a kink at s = 0.4: (s, sin 3s + |s - 0.4|)."""
    return np.c_[s, np.sin(3 * s) + np.abs(s - 0.4)]


def test_fit_pcurve_meets_its_tolerance_passes_through_its_breaks_and_reports_its_error() -> None:
    """Pieces between breaks are fitted one by one through their end points: the fit is the target at the ends and
    at the kink exactly (to rounding), within ``allowed`` between (checked here at 2000 other points, on a plane:
    the parameter distance is the 3-D one), and a tolerance it cannot reach gives its best fit with the true error."""
    breaks = np.array([0.0, 0.4, 1.0])
    geom, error = pcurves.fit_pcurve(_kinked, 0.0, 1.0, breaks, _plane(), 1e-12)
    kink = next(k for k in range(1, geom.NbKnots() + 1) if geom.Knot(k) == 0.4)
    assert error <= 1e-12 and geom.Degree() == 7 and geom.Multiplicity(kink) == 7  # C0 at the kink only
    assert all(geom.Multiplicity(k) == 1 for k in range(2, geom.NbKnots()) if k != kink)
    s = np.r_[breaks, np.random.default_rng(0).uniform(0.0, 1.0, 2000)]
    fitted = np.array([geom.Value(float(t)).Coord() for t in s])
    assert np.max(np.abs(fitted[:3] - _kinked(breaks))) <= 4 * np.finfo(float).eps
    assert np.max(np.linalg.norm(fitted - _kinked(s), axis=1)) <= 1.5 * error  # the error reported: measured 1.01x
    loose, loose_error = pcurves.fit_pcurve(_kinked, 0.0, 1.0, breaks, _plane(), 1e-3)
    assert loose.NbPoles() < geom.NbPoles() and 1e-12 < loose_error <= 1e-3  # one span per piece is enough for 1e-3
    best, best_error = pcurves.fit_pcurve(_kinked, 0.0, 1.0, breaks, _plane(), 1e-300)
    assert best.NbPoles() == 2 * (7 + 32) - 1 and 0 < best_error <= error  # 32 spans per piece, the best it has


def test_pcurve_values_is_opencascade_s_value() -> None:
    """Pcurves evaluated in numpy (clamped B-splines, lines) or point by point (other curves, periodic B-splines,
    parameters off a B-spline's domain, where OpenCascade extends its end spans): OpenCascade's points to ~4 ulps."""
    from OCP.Geom2d import Geom2d_Circle, Geom2d_Line, Geom2d_TrimmedCurve
    from OCP.gp import gp_Ax2d, gp_Dir2d, gp_Pnt2d

    from rbcad.occ.pcurve_pieces import pcurve_values

    spline = random_rational_pcurve(np.random.default_rng(3))
    line = Geom2d_Line(gp_Pnt2d(1.0, -2.0), gp_Dir2d(0.6, 0.8))
    curves = {
        "rational B-spline": (spline, np.linspace(0.0, 2.0, 101)),
        "off its domain": (spline, np.linspace(-0.5, 2.5, 31)),
        "trimmed B-spline": (Geom2d_TrimmedCurve(spline, 0.2, 1.5), np.linspace(0.2, 1.5, 31)),
        "line": (line, np.linspace(-4.0, 4.0, 31)),
        "circle": (Geom2d_Circle(gp_Ax2d(gp_Pnt2d(0, 0), gp_Dir2d(1, 0)), 2.0), np.linspace(0.0, 6.0, 31)),
    }
    eps = float(np.finfo(float).eps)
    for name, (curve, ts) in curves.items():
        expected = np.array([curve.Value(float(t)).Coord() for t in ts])
        assert np.max(np.abs(pcurve_values(curve)(ts) - expected)) <= 8 * eps * max(1.0, float(np.abs(expected).max())), name


def test_an_edge_past_its_periodic_curves_period_converts_over_its_own_range() -> None:
    """A periodic B-spline circle used over [5.9, 6.9] (its period [0, 2 pi]; OpenCascade's test data has such edges,
    trj4_k1_top-md-203.stp's over [0.975, 1.105] of a period [0, 1]): its clamped copy of the period alone left the
    edge's range outside the new curve, and to_nurbs refused the edge as not valid. Now it is cut over the edge's own
    range: valid, of degree 5, on the circle to 4e-15 of its radius at the same parameters."""
    from OCP.BRep import BRep_Tool
    from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeEdge
    from OCP.Geom import Geom_Circle
    from OCP.GeomConvert import GeomConvert
    from OCP.gp import gp_Ax2, gp_Dir, gp_Pnt

    from rbcad.occ.shapes import edges_of, is_valid

    circle = GeomConvert.CurveToBSplineCurve_s(Geom_Circle(gp_Ax2(gp_Pnt(0, 0, 0), gp_Dir(0, 0, 1)), 2.0))
    assert circle.IsPeriodic()
    result = nurbs.to_nurbs(BRepBuilderAPI_MakeEdge(circle, 5.9, 6.9).Edge(), 5)
    (edge,) = list(edges_of(result.shape))
    curve = BRep_Tool.Curve_s(edge, 0.0, 0.0)
    assert is_valid(result.shape) and curve.Degree() == 5 and BRep_Tool.Range_s(edge) == (5.9, 6.9)
    assert max(curve.Value(t).Distance(circle.Value(t)) for t in np.linspace(5.9, 6.9, 21)) <= 1e-15 * 2.0 * 4


def test_trap_segment_after_set_not_periodic_refuses_a_range_past_the_period() -> None:
    """docs/opencascade.md §39: a periodic B-spline circle made non-periodic (``SetNotPeriodic``) refuses ``Segment``
    over [5.9, 6.9] (past its period [0, 2 pi]: ``Geom_BSplineCurve::InsertKnots``); ``Segment`` on the periodic curve
    itself gives a clamped copy over that range, on the circle at the same parameters."""
    from OCP.Geom import Geom_Circle
    from OCP.GeomConvert import GeomConvert
    from OCP.gp import gp_Ax2, gp_Dir, gp_Pnt

    circle = GeomConvert.CurveToBSplineCurve_s(Geom_Circle(gp_Ax2(gp_Pnt(0, 0, 0), gp_Dir(0, 0, 1)), 2.0))
    unclamped = circle.Copy()
    unclamped.SetNotPeriodic()
    with pytest.raises(Exception, match="InsertKnots"):
        unclamped.Segment(5.9, 6.9)  # the trap
    cut = circle.Copy()
    cut.Segment(5.9, 6.9)
    assert not cut.IsPeriodic() and (cut.FirstParameter(), cut.LastParameter()) == (5.9, 6.9)
    assert cut.Multiplicity(1) == cut.Degree() + 1 == cut.Multiplicity(cut.NbKnots())
    assert max(cut.Value(t).Distance(circle.Value(t)) for t in np.linspace(5.9, 6.9, 21)) <= 4e-15 * 2.0


def test_a_circle_over_a_files_rounded_whole_turn_converts() -> None:
    """KiCad's Resistor_Array_SIP*.step have circles over [0, 6.28318530718], 6.6e-14 past 2 pi: the arc builder took
    that for more than a turn and the turn splitter for one, each calling the other until Python's recursion limit
    (the four models refused: "RecursionError"). Now one turn: valid, of degree 5, on the circle."""
    from OCP.BRep import BRep_Tool
    from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeEdge
    from OCP.Geom import Geom_Circle
    from OCP.gp import gp_Ax2, gp_Dir, gp_Pnt

    from rbcad.occ.shapes import edges_of, is_valid

    circle = Geom_Circle(gp_Ax2(gp_Pnt(0, 0, 0), gp_Dir(0, 0, 1)), 0.4)
    result = nurbs.to_nurbs(BRepBuilderAPI_MakeEdge(circle, 0.0, 6.28318530718).Edge(), 5)
    (edge,) = list(edges_of(result.shape))
    curve = BRep_Tool.Curve_s(edge, 0.0, 0.0)
    assert is_valid(result.shape) and curve.Degree() == 5 and result.report.exact_edges == 1
    first, last = BRep_Tool.Range_s(edge)
    points = [curve.Value(t) for t in np.linspace(first, last, 33)]
    assert max(abs(math.hypot(p.X(), p.Y()) - 0.4) for p in points) <= 8 * 2.2e-16 * 0.4


def test_a_pcurve_a_hair_past_a_periodic_surfaces_domain_keeps_the_surfaces_period() -> None:
    """bug27453_165-174_piattello.stp: a face's pcurve dips 2.3e-8 below v = 0 on a surface of period 1 in v. Taken
    for a face past the period, its clamped copy started there, ``Segment`` moved that window by a period (to [1, 2])
    and the face came out not valid. A range within 1e-6 of the period of the domain keeps the domain; one that starts
    before it keeps it too (``Segment`` would move it); one that runs past its end by more gets one period from its
    start."""
    from rbcad.occ import periodic

    assert periodic._covering((0.0, 1.0), 1.0, (-2.3e-8, 0.2549)) == (0.0, 1.0)
    assert periodic._covering((0.0, 1.0), 1.0, (-0.1, 0.2549)) == (0.0, 1.0)
    assert periodic._covering((0.0, 1.0), 1.0, (0.697, 1.0801)) == (0.697, 1.697)
    assert periodic._covering((0.0, 1.0), 0.0, (0.697, 1.0801)) == (0.0, 1.0)
    assert periodic._covering((0.0, 1.0), 1.0, (0.2, 1.5)) == (0.0, 1.0)  # longer than a period


@pytest.mark.parametrize("degree", [4, 5, 6, 8, 12])
def test_opencascade_measures_a_union_of_cylinders_converted_right(degree: int) -> None:
    """The union of two cylinders (radius 10, axes 8 apart) has faces bounded by 226-degree arcs.  Converted, each arc
    is one span from degree 4 on (:data:`rbcad.circles.angular.MAX_PIECE_SWEEP`): OpenCascade's own volume and area
    (``BRepGProp`` without eps, build123d's ``.volume``) are the native union's to 1e-13 (measured 1e-15; a few hundred
    Gauss terms of rounding allowed).  Arcs of two pieces, tangent-continuous only, left them 1.5e-5 (degree 4),
    1.1e-5 (5), 3.5e-8 (6), 2e-8 (8) and 1.2e-8 (12) off."""
    from OCP.BRepAlgoAPI import BRepAlgoAPI_Fuse
    from OCP.BRepPrimAPI import BRepPrimAPI_MakeCylinder
    from OCP.gp import gp_Ax2, gp_Dir, gp_Pnt

    def cylinder(x: float) -> Any:
        return BRepPrimAPI_MakeCylinder(gp_Ax2(gp_Pnt(x, 0, 0), gp_Dir(0, 0, 1)), 10.0, 10.0).Shape()

    union = BRepAlgoAPI_Fuse(cylinder(0.0), cylinder(8.0)).Shape()
    converted = nurbs.to_nurbs(union, degree).shape
    assert occ_volume(converted) == pytest.approx(occ_volume(union), rel=1e-13)
    assert occ_area(converted) == pytest.approx(occ_area(union), rel=1e-13)


def _faces_as_shells(solid: Any) -> Any:
    """A compound of ``solid``'s faces, each in a shell of its own (as some STEP surface models come): the faces
    still share their edges and vertices."""
    from OCP.BRep import BRep_Builder
    from OCP.TopoDS import TopoDS_Compound, TopoDS_Shell

    from rbcad.occ.integrals import face_list

    builder, out = BRep_Builder(), TopoDS_Compound()
    builder.MakeCompound(out)
    for face in face_list(solid):
        shell = TopoDS_Shell()
        builder.MakeShell(shell)
        builder.Add(shell, face)
        builder.Add(out, shell)
    return out


def test_trap_scale_shape_unshares_the_vertices_of_faces_in_shells_of_their_own() -> None:
    """``ShapeCustom.ScaleShape(shape, 1)`` (docs/opencascade.md §17, §43) of a box's six faces, each in a shell of its
    own: 8 vertices by placement become 16 (each edge its own where edges of two shells met) and the copy is not valid
    (trj5_k1-ct-203.stp: 111 -> 232, 31 faces invalid)."""
    from OCP.BRepPrimAPI import BRepPrimAPI_MakeBox
    from OCP.ShapeCustom import ShapeCustom

    from rbcad.occ.shapes import is_valid

    shells = _faces_as_shells(BRepPrimAPI_MakeBox(10.0, 20.0, 30.0).Shape())
    copy = ShapeCustom.ScaleShape_s(shells, 1.0)
    assert (_topology(shells)["vertices"], _topology(copy)["vertices"]) == (8, 16)
    assert is_valid(shells) and not is_valid(copy)


def test_faces_in_shells_of_their_own_convert_with_their_topology_both_ways() -> None:
    """The copy a conversion works on keeps such a compound's vertices shared (``working_copy`` falls back to
    ``BRepBuilderAPI_Copy`` when ``ScaleShape`` un-shares them): to NURBS and back, valid, the same topology by
    placement, the input untouched."""
    from OCP.BRepPrimAPI import BRepPrimAPI_MakeBox

    from rbcad.occ.shapes import is_valid

    shells = _faces_as_shells(BRepPrimAPI_MakeBox(10.0, 20.0, 30.0).Shape())
    before = _topology(shells)
    converted = nurbs.to_nurbs(shells, 8).shape
    back = native.to_native(converted).shape
    for shape in (converted, back):
        assert is_valid(shape)
        assert {k: v for k, v in _topology(shape).items() if not k.startswith("distinct")} == {
            k: v for k, v in before.items() if not k.startswith("distinct")
        }
    assert _topology(shells) == before


@pytest.mark.parametrize("degree", [3, 5, 8])
def test_construction_lines_far_from_a_part_leave_its_pcurves_exact(degree: int) -> None:
    """A pocketed cylinder (r 20, 40 high) beside a construction line 2e8 mm long: what counts as exact is relative to
    the faces' size (40 mm, :func:`rbcad.occ.measure.faces_size`), not to the line's, so the arcs' pcurves are fitted
    anew (3e-14 mm) where the whole model's size let the old ones pass 1.3e-7 mm off their edges and made the face
    invalid at degree 8 (trj5_k1-ct-203.stp); valid, each pcurve within 1e-12 of the faces' size of its edge."""
    from OCP.BRepAlgoAPI import BRepAlgoAPI_Cut
    from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeEdge
    from OCP.BRepPrimAPI import BRepPrimAPI_MakeBox, BRepPrimAPI_MakeCylinder
    from OCP.gp import gp_Pnt

    from rbcad.occ.integrals import face_list
    from rbcad.occ.measure import box_size, faces_size
    from rbcad.occ.shapes import compound, is_valid, pcurves_of

    pocket = BRepPrimAPI_MakeBox(gp_Pnt(17, -5, 10), gp_Pnt(23, 20 / 3, 25)).Shape()
    part = BRepAlgoAPI_Cut(BRepPrimAPI_MakeCylinder(20.0, 40.0).Shape(), pocket).Shape()
    model = compound([part, BRepBuilderAPI_MakeEdge(gp_Pnt(-1e8, 0, 0), gp_Pnt(1e8, 0, 0)).Edge()])
    assert box_size(model) == pytest.approx(2e8) and faces_size(model) == pytest.approx(40.0)
    result = nurbs.to_nurbs(model, degree)
    assert result.report.size == pytest.approx(40.0)
    assert is_valid(result.shape)
    for face in face_list(result.shape):
        for edge, _, _, _ in pcurves_of(face):
            assert pcurves.pcurve_deviation(edge, face) <= 1e-12 * 40.0


@pytest.mark.corpus
@pytest.mark.parametrize("degree", [3, 5])
def test_a_kept_face_keeps_its_boundary_where_its_circles_take_a_new_parameter(degree: int) -> None:
    """tests/data/trj5_k1_pe_kept_face.step: a degree-6 B-spline face of trj5_k1-pe-203.stp (OpenCascade's test data)
    bounded by isolines, two of them circles lying up to 5.1e-3 mm off the face (their tolerance).  Below degree 6 the
    surface is kept; the circles become rational arcs of another parameter, so the old pcurves no longer run with
    them, and they were projected from the circles instead: off the isolines, the face's area 3.2e-4 smaller
    (refused, and so was the whole file).  A kept B-spline surface's map from old to new parameters is the identity,
    so the pcurves are now fitted to the old boundary at the arcs' angles: the face's area kept (measured 1e-15), every
    pcurve on its isoline."""
    from rbcad.occ.integrals import face_list
    from rbcad.occ.shapes import compound, is_valid, pcurves_of
    from rbcad.occ.step import read_step
    from rbcad.occ.verify import measures

    path = Path(__file__).resolve().parent / "data" / "trj5_k1_pe_kept_face.step"
    shape = compound([s.shape for s in read_step(path).shapes])
    result = nurbs.to_nurbs(shape, degree)
    assert result.report.kept["faces"] == 1 and is_valid(result.shape)
    assert measures(result.shape).area == pytest.approx(measures(shape).area, rel=1e-12)

    def ends_and_middle(face: Any) -> list[tuple[float, float]]:
        points = []
        for _, pcurve, first, last in pcurves_of(face):
            for t in (first, 0.5 * (first + last), last):
                p = pcurve.Value(t)
                points.append((p.X(), p.Y()))
        return points

    (old,), (new,) = face_list(shape), face_list(result.shape)
    # each pcurve is an isoline: one of its coordinates is constant, the same as the old pcurve's
    for (u0, v0), (u1, v1) in zip(ends_and_middle(old), ends_and_middle(new)):
        assert min(abs(u1 - u0), abs(v1 - v0)) < 1e-12


@pytest.mark.corpus
def test_an_old_pcurve_exact_at_the_models_size_gets_a_tolerance_that_covers_it() -> None:
    """tests/data/as1_motor_torus_and_far_face.step: a torus face of as1_motor.step (OpenCascade's test data) and a face
    185 m away from it.  At degree 5 the face's circles take the arc's parameter; one of its isoline pcurves, kept since
    it runs within 1e-12 of the model's size of its edge (1.1e-7 mm), lay past that edge's own tolerance (1e-7 mm): the
    face invalid and the whole file refused.  The edge's tolerance now covers it, as a fitted pcurve's does: valid,
    every face's area kept (1e-12)."""
    from rbcad.occ.shapes import compound, is_valid
    from rbcad.occ.step import read_step
    from rbcad.occ.verify import measures

    path = Path(__file__).resolve().parent / "data" / "as1_motor_torus_and_far_face.step"
    shape = compound([s.shape for s in read_step(path).shapes])
    result = nurbs.to_nurbs(shape, 5)
    assert is_valid(result.shape)
    np.testing.assert_allclose(measures(result.shape).areas, measures(shape).areas, rtol=1e-12)


def test_straight_pcurves_become_degree_one_bsplines_at_the_same_parameters() -> None:
    """straight_pcurves_as_bsplines (docs/opencascade.md §33) on a holed box's faces (lines on planes, the hole's
    seam a pair of lines on its cylinder): every line but none else is now a degree-1 B-spline, each edge's pcurve the
    same point at every parameter of its range (to 2 ulps of the coordinates), a seam's two in their order; the solid
    valid, its measures unchanged.  to_nurbs leaves no line."""
    from OCP.BRepAlgoAPI import BRepAlgoAPI_Cut
    from OCP.BRepPrimAPI import BRepPrimAPI_MakeBox, BRepPrimAPI_MakeCylinder
    from OCP.Geom2d import Geom2d_BSplineCurve, Geom2d_Line
    from OCP.gp import gp_Ax2, gp_Dir, gp_Pnt

    from rbcad.occ.convert.straight_pcurves import straight_pcurves_as_bsplines
    from rbcad.occ.integrals import face_list
    from rbcad.occ.shapes import is_valid, pcurves_of, stored_pcurves
    from rbcad.occ.verify import measures

    box = BRepPrimAPI_MakeBox(gp_Pnt(-20, -20, 0), 40, 40, 10).Shape()
    shape = BRepAlgoAPI_Cut(box, BRepPrimAPI_MakeCylinder(gp_Ax2(gp_Pnt(3, 2, -1), gp_Dir(0, 0, 1)), 5, 12).Shape()).Shape()
    faces = face_list(shape)

    def samples() -> list[tuple[str, np.ndarray]]:
        found = []
        for face in faces:
            for edge, _, first, last in pcurves_of(face):  # a seam twice, each time both of its pcurves
                for pcurve in stored_pcurves(edge, face):
                    ts = np.linspace(first, last, 7)
                    found.append((type(pcurve).__name__, np.array([pcurve.Value(float(t)).Coord() for t in ts])))
        return found

    before, measured = samples(), measures(shape)
    uses = {
        (j, edge.TShape()) for j, face in enumerate(faces) for edge, pcurve, _, _ in pcurves_of(face) if isinstance(pcurve, Geom2d_Line)
    }
    assert straight_pcurves_as_bsplines(faces) == len(uses) > 0
    after = samples()
    for (old_kind, old), (new_kind, new) in zip(before, after):
        assert new_kind == ("Geom2d_BSplineCurve" if old_kind == "Geom2d_Line" else old_kind)
        np.testing.assert_allclose(new, old, rtol=0, atol=2 * np.spacing(np.max(np.abs(old)) + 1))
    assert is_valid(shape)
    np.testing.assert_allclose(measures(shape).areas, measured.areas, rtol=1e-14)
    for face in face_list(nurbs.to_nurbs(box, 5).shape):
        for _, pcurve, _, _ in pcurves_of(face):
            assert isinstance(pcurve, Geom2d_BSplineCurve) and not isinstance(pcurve, Geom2d_Line)
