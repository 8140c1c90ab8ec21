"""``rbcad.occ.convert.to_native.to_native``: exact B-spline geometry back to OpenCascade's native curves and surfaces."""

from __future__ import annotations

import math
from functools import lru_cache
from pathlib import Path
from typing import Any

import numpy as np
import pytest

pytest.importorskip("OCP")

from rbcad.errors import ParameterRangeError, RbcadError, ShapeError
from rbcad.occ import solids
from rbcad.occ._compat import IndexedMapOfShape, topods_edge, topods_face
from rbcad.occ.convert import census, native_curves, native_surfaces, pcurves
from rbcad.occ.convert import to_native as native
from rbcad.occ.integrals import integrals
from rbcad.occ.measure import occ_volume, volume
from rbcad.occ.shapes import distinct
from tests.helpers import DATA, SAMPLES

AS1 = SAMPLES / "as1-oc-214.stp"


@lru_cache(maxsize=1)
def _as1() -> Any:
    from rbcad.occ.step import import_step

    (item,) = import_step(AS1)
    return item.shape


@lru_cache(maxsize=1)
def _as1_native() -> native.NativeResult:
    return native.to_native(_as1())


def _topology(shape: Any) -> dict[str, int]:
    """Solids, faces, edges and vertices: every placed one (``TopExp.MapShapes``) and every distinct one."""
    from OCP.TopAbs import TopAbs_EDGE, TopAbs_FACE, TopAbs_SOLID, TopAbs_VERTEX
    from OCP.TopExp import TopExp

    out = {}
    for name, kind in (("solids", TopAbs_SOLID), ("faces", TopAbs_FACE), ("edges", TopAbs_EDGE), ("vertices", TopAbs_VERTEX)):
        placed = IndexedMapOfShape()
        TopExp.MapShapes_s(shape, kind, placed)
        out[name] = placed.Extent()
        out["distinct " + name] = len(distinct(shape, kind))
    return out


def _geometry_types(shape: Any) -> tuple[dict[str, int], dict[str, int]]:
    """Class names of the distinct edges' 3-D curves and faces' surfaces, counted straight from BRep_Tool."""
    from OCP.BRep import BRep_Tool
    from OCP.TopAbs import TopAbs_EDGE, TopAbs_FACE

    curves: dict[str, int] = {}
    for edge in map(topods_edge, distinct(shape, TopAbs_EDGE)):
        if not BRep_Tool.Degenerated_s(edge):
            name = type(BRep_Tool.Curve_s(edge, 0.0, 0.0)).__name__
            curves[name] = curves.get(name, 0) + 1
    surfaces: dict[str, int] = {}
    for face in map(topods_face, distinct(shape, TopAbs_FACE)):
        name = type(BRep_Tool.Surface_s(face)).__name__
        surfaces[name] = surfaces.get(name, 0) + 1
    return curves, surfaces


def _faces(shape: Any) -> list[Any]:
    from OCP.TopAbs import TopAbs_FACE

    return [topods_face(f) for f in distinct(shape, TopAbs_FACE)]


def _surface(face: Any) -> Any:
    from OCP.BRep import BRep_Tool

    return BRep_Tool.Surface_s(face)


def _valid(shape: Any) -> bool:
    from OCP.BRepCheck import BRepCheck_Analyzer

    return bool(BRepCheck_Analyzer(shape).IsValid())


# ------------------------------------------------------------------ as1-oc-214.stp


@pytest.mark.slow
def test_as1_rational_circles_and_bspline_cylinders_become_native() -> None:
    curves_before, surfaces_before = _geometry_types(_as1())
    result = _as1_native()
    curves, surfaces = _geometry_types(result.shape)
    assert curves_before == {"Geom_Line": 42, "Geom_BSplineCurve": 84}
    assert surfaces_before == {"Geom_Plane": 25, "Geom_BSplineSurface": 28}
    # 28 rational circles -> Geom_Circle, 28 degree-1 B-spline segments -> Geom_Line, 28 B-spline cylinders -> native;
    # the 28 polynomial degree-5 arcs (5.2e-6 of their radius off a circle: "near" for rbcad check) -> the circles in
    # which their planes and the native cylinders meet (within each edge's tolerance)
    assert curves == {"Geom_Line": 70, "Geom_Circle": 56}
    assert surfaces == {"Geom_Plane": 25, "Geom_CylindricalSurface": 28}
    report = result.report
    assert report.before["circle"] == 0 and report.after["circle"] == 56
    assert report.before["bspline_surface"] == 28 and report.after["cylinder"] == 28 and report.after["bspline_surface"] == 0
    assert (report.curves_replaced, report.surfaces_replaced, report.curves_from_faces) == (84, 28, 28)


def test_as1_topology_and_validity_are_kept() -> None:
    result = _as1_native()
    assert _topology(result.shape) == _topology(_as1())
    assert _topology(result.shape)["distinct edges"] == 126  # instances of one part still share it
    assert result.report.valid_before and result.report.valid_after and _valid(result.shape)
    # measured 2.86e-5 mm: the polynomial arcs were that far (5.2e-6 of a 5 mm radius) from where their faces meet,
    # within 1.05 x their own tolerance (2.83e-5 mm); the file's rational circles moved 7.5e-12 mm
    assert result.report.max_displacement <= 3e-5
    # measured 2.2e-10 mm (1.1e-12 of the size): the pcurves of the circles on the native cylinders, whose axes
    # (GeomConvert_SurfToAnaSurf's fit of the file's B-splines) lean 4e-11 rad from their planes' normals
    assert result.report.pcurve_deviation <= 1e-9 * result.report.size


def test_as1_opencascades_volume_is_right_after_conversion() -> None:
    """BRepGProp's own volume against the span-by-span volume (:func:`rbcad.occ.integrals.integrals`) of the same
    shape, and against Gauss–Kronrod (``measure.volume``, 1e-10 adaptive).

    Measured (OCP 8.0): before 6.1e-6 off (the B-spline cylinders), after 5.2e-13 and 2.3e-14: every edge is now a
    circle or line on its faces, so the solid is closed exactly and every integrator agrees.  The file itself is not
    closed (its polynomial arcs lay 2.8e-5 mm from where their faces meet), so its volume is only defined to ~1e-8:
    the converted solid's volume is 5.5e-9 from the file's span-by-span one and 3.3e-9 from its Gauss–Kronrod one.
    """
    from rbcad.occ.integrals import integrals

    result = _as1_native()
    report = result.report
    span_before, span_after = integrals(_as1())[1], integrals(result.shape)[1]
    assert abs(report.occ_volume_before / span_before - 1) > 1e-6
    assert report.occ_volume_after == pytest.approx(span_after, rel=1e-12)
    assert report.occ_volume_after == pytest.approx(report.volume_after, rel=1e-12)
    assert span_after == pytest.approx(span_before, rel=2e-8)  # the file's own gap, see above
    assert report.occ_volume_after == pytest.approx(occ_volume(result.shape), rel=1e-15)


@pytest.mark.slow
def test_as1_input_is_not_modified() -> None:
    shape = _as1()
    _as1_native()
    assert _geometry_types(shape) == ({"Geom_Line": 42, "Geom_BSplineCurve": 84}, {"Geom_Plane": 25, "Geom_BSplineSurface": 28})
    assert integrals(shape)[1] == pytest.approx(_as1_native().report.volume_before, rel=1e-15)
    assert volume(shape) == pytest.approx(integrals(shape)[1], rel=1e-8)  # Gauss-Kronrod: measured 8.8e-9 off


def test_as1_step_is_smaller_and_reads_back_native(tmp_path: Any) -> None:
    from rbcad.occ.step import export_step, import_step

    stamp = "2026-01-01T00:00:00"
    before = export_step(_as1(), tmp_path / "bspline.step", timestamp=stamp).stat().st_size
    after = export_step(_as1_native().shape, tmp_path / "native.step", timestamp=stamp).stat().st_size
    assert after < 0.95 * before  # measured 1 479 525 -> 1 368 480 bytes (-7.5 %, OCP 8.0)
    (back,) = import_step(tmp_path / "native.step")
    curves, surfaces = _geometry_types(back.shape)  # the writer writes every placed instance on its own
    assert curves.get("Geom_Circle", 0) >= 28 and surfaces.get("Geom_CylindricalSurface", 0) >= 28
    assert "Geom_BSplineSurface" not in surfaces


# ------------------------------------------------------------------ rbcad's NURBS solids


def _check_exact_volume(result: native.NativeResult, exact: float) -> None:
    assert result.report.valid_before and result.report.valid_after and _valid(result.shape)
    assert abs(occ_volume(result.shape) / exact - 1) <= 1e-12
    assert abs(result.report.occ_volume_after / exact - 1) <= 1e-12


def test_nurbs_cylinder_goes_back_to_a_native_cylinder() -> None:
    from OCP.Geom import Geom_CylindricalSurface

    center, normal, radius, height = np.array([1.0, 2.0, 3.0]), np.array([0.0, 1.0, 1.0]) / math.sqrt(2), 2.0, 5.0
    shape = solids.cylinder(radius, height, nurbs=True, center=tuple(center), normal=tuple(normal))
    result = native.to_native(shape)
    (cylinder,) = [s for s in map(_surface, _faces(result.shape)) if isinstance(s, Geom_CylindricalSurface)]
    assert cylinder.Radius() == pytest.approx(radius, rel=1e-9)
    axis = cylinder.Axis()
    assert abs(abs(np.dot(axis.Direction().Coord(), normal)) - 1) <= 1e-9
    offset = center - np.array(axis.Location().Coord())
    assert np.linalg.norm(offset - (offset @ normal) * normal) <= 1e-9 * radius  # the axis passes through the centre
    assert _topology(result.shape) == _topology(shape)
    # the caps are B-spline discs with a degenerate centre: kept, and with them their boundary circles
    assert result.report.after["cylinder"] == 1 and result.report.after["bspline_surface"] == 2
    _check_exact_volume(result, math.pi * radius**2 * height)


def test_nurbs_torus_goes_back_to_a_native_torus() -> None:
    from OCP.Geom import Geom_Circle, Geom_ToroidalSurface

    shape = solids.torus(5.0, 1.5, nurbs=True)
    result = native.to_native(shape)
    (torus,) = map(_surface, _faces(result.shape))
    assert isinstance(torus, Geom_ToroidalSurface)
    assert torus.MajorRadius() == pytest.approx(5.0, rel=1e-9) and torus.MinorRadius() == pytest.approx(1.5, rel=1e-9)
    assert np.allclose(torus.Axis().Location().Coord(), 0, atol=1e-9) and abs(abs(torus.Axis().Direction().Z()) - 1) <= 1e-9
    curves, _ = _geometry_types(result.shape)
    assert curves == {Geom_Circle.__name__: 2}
    assert _topology(result.shape) == _topology(shape)
    assert result.report.pcurve_deviation <= 1e-12
    _check_exact_volume(result, 2 * math.pi**2 * 5.0 * 1.5**2)


def test_nurbs_cone_goes_back_to_a_native_cone() -> None:
    from OCP.Geom import Geom_ConicalSurface

    shape = solids.cone(2.0, 1.0, 3.0, nurbs=True)
    result = native.to_native(shape)
    (cone,) = [s for s in map(_surface, _faces(result.shape)) if isinstance(s, Geom_ConicalSurface)]
    assert abs(math.tan(cone.SemiAngle())) == pytest.approx(1.0 / 3.0, rel=1e-9)
    _check_exact_volume(result, math.pi * 3.0 / 3 * (4 + 2 + 1))


def test_nurbs_sphere_goes_back_to_a_native_sphere() -> None:
    """The poles are degenerate edges: their pcurves are rebuilt between the same ends of the seam's as before."""
    from OCP.Geom import Geom_Circle, Geom_SphericalSurface

    center = (1.0, -2.0, 0.5)
    shape = solids.sphere(3.0, nurbs=True, center=center)
    result = native.to_native(shape)
    (sphere,) = map(_surface, _faces(result.shape))
    assert isinstance(sphere, Geom_SphericalSurface)
    assert sphere.Radius() == pytest.approx(3.0, rel=1e-9)
    assert np.allclose(sphere.Location().Coord(), center, rtol=0, atol=3e-9)
    assert _geometry_types(result.shape)[0] == {Geom_Circle.__name__: 1}  # the seam
    assert _topology(result.shape) == _topology(shape)
    _check_exact_volume(result, 4 / 3 * math.pi * 27)


@pytest.mark.parametrize(
    ("kind", "exact", "native_kinds"),
    [
        ("box", 6.0, {"line": 12, "plane": 6}),
        ("cylinder", 2 * math.pi, {"line": 1, "circle": 2, "plane": 2, "cylinder": 1}),
        ("cone", 7 * math.pi, {"line": 1, "circle": 2, "plane": 2, "cone": 1}),
        ("sphere", 4 / 3 * math.pi * 1.5**3, {"circle": 1, "sphere": 1}),
        ("torus", 2 * math.pi**2 * 3.0, {"circle": 2, "torus": 1}),
    ],
)
def test_nurbs_convert_round_trip_gives_back_opencascades_primitives(kind: str, exact: float, native_kinds: dict[str, int]) -> None:
    """``BRepBuilderAPI_NurbsConvert`` of OpenCascade's own primitives, and back: the native kinds again, valid, and
    OpenCascade's volume exact to 1e-12 (measured before: 8.6e-3 cylinder, 8.3e-3 cone, 4.4e-4 sphere, 2.4e-3 torus off)."""
    from OCP.BRepBuilderAPI import BRepBuilderAPI_NurbsConvert
    from OCP.BRepPrimAPI import (
        BRepPrimAPI_MakeBox,
        BRepPrimAPI_MakeCone,
        BRepPrimAPI_MakeCylinder,
        BRepPrimAPI_MakeSphere,
        BRepPrimAPI_MakeTorus,
    )

    makers = {
        "box": lambda: BRepPrimAPI_MakeBox(1.0, 2.0, 3.0),
        "cylinder": lambda: BRepPrimAPI_MakeCylinder(1.0, 2.0),
        "cone": lambda: BRepPrimAPI_MakeCone(2.0, 1.0, 3.0),
        "sphere": lambda: BRepPrimAPI_MakeSphere(1.5),
        "torus": lambda: BRepPrimAPI_MakeTorus(3.0, 1.0),
    }
    primitive = makers[kind]().Shape()
    nurbs = BRepBuilderAPI_NurbsConvert(primitive, True).Shape()
    result = native.to_native(nurbs)
    assert {k: v for k, v in result.report.after.items() if v} == native_kinds
    assert result.report.after == census.kind_counts(primitive)
    assert _topology(result.shape) == _topology(primitive)
    assert result.report.max_displacement <= 1e-12 * result.report.size
    _check_exact_volume(result, exact)


def test_boolean_result_edges_become_the_circles_its_faces_meet_in() -> None:
    """A cut of two NURBS cylinders: the cylinders and the holed caps become native, and the boolean's intersection
    curves (OpenCascade's B-spline approximations, 2.6e-7 mm off) the circles in which the caps and the hole meet.
    The solid closes up exactly: its volume, span by span and OpenCascade's own, is 32 pi to a few ulps (measured
    -2.1e-15 and 2.2e-16; before: 9.1e-10 and -2.4e-7, the boolean's own gap)."""
    from OCP.BRepAlgoAPI import BRepAlgoAPI_Cut

    from rbcad.occ.integrals import integrals

    block = solids.cylinder(3.0, 4.0, nurbs=True)
    tool = solids.cylinder(1.0, 10.0, nurbs=True, center=(0.5, 0.0, -1.0))
    shape = BRepAlgoAPI_Cut(block, tool).Shape()
    result = native.to_native(shape)
    report = result.report
    assert report.valid_before and report.valid_after
    assert _topology(result.shape) == _topology(shape)
    assert (report.after["cylinder"], report.after["plane"], report.after["bspline_surface"]) == (2, 2, 0)
    assert (report.after["circle"], report.after["bspline_curve"], report.curves_from_faces) == (4, 0, 2)
    assert 1e-7 < report.max_displacement < 1e-6  # measured 2.57e-7 mm: where the boolean had the hole's edges
    assert report.pcurve_deviation <= 1e-12 * report.size  # measured 1.8e-15 mm
    exact = 32 * math.pi
    assert abs(integrals(shape)[1] / exact - 1) > 1e-10  # the boolean's gap (measured 9.1e-10)
    assert integrals(result.shape)[1] == pytest.approx(exact, rel=2e-14)  # 20 ulps of Gauss-Legendre sums
    assert occ_volume(result.shape) == pytest.approx(exact, rel=2e-14)


def test_native_circles_run_between_the_same_vertices_in_the_same_direction() -> None:
    from OCP.BRepAdaptor import BRepAdaptor_Curve
    from OCP.TopAbs import TopAbs_EDGE

    shape = solids.torus(5.0, 1.5, nurbs=True)
    result = native.to_native(shape)
    old = [topods_edge(e) for e in distinct(shape, TopAbs_EDGE)]
    new = [topods_edge(e) for e in distinct(result.shape, TopAbs_EDGE)]
    for a, b in zip(old, new):
        ca, cb = BRepAdaptor_Curve(a), BRepAdaptor_Curve(b)
        for fa, fb in ((0.0, 0.0), (0.25, 0.25), (0.5, 0.5), (1.0, 1.0)):  # equal fractions of an arc-length circle
            ta = ca.FirstParameter() + fa * (ca.LastParameter() - ca.FirstParameter())
            tb = cb.FirstParameter() + fb * (cb.LastParameter() - cb.FirstParameter())
            if fa in (0.0, 1.0):
                assert ca.Value(ta).Distance(cb.Value(tb)) <= 1e-12
        # direction: the tangents at the start agree
        pa, va = ca.Value(ca.FirstParameter()), ca.DN(ca.FirstParameter(), 1)
        pb, vb = cb.Value(cb.FirstParameter()), cb.DN(cb.FirstParameter(), 1)
        assert pa.Distance(pb) <= 1e-12 and va.Normalized().Dot(vb.Normalized()) >= 1 - 1e-12


# ------------------------------------------------------------------ unchanged, bad input


def test_shapes_without_bsplines_come_back_unchanged() -> None:
    from OCP.BRepPrimAPI import BRepPrimAPI_MakeBox, BRepPrimAPI_MakeCylinder, BRepPrimAPI_MakeSphere, BRepPrimAPI_MakeTorus

    makers = (
        BRepPrimAPI_MakeBox(1.0, 2.0, 3.0),
        BRepPrimAPI_MakeCylinder(1.0, 2.0),
        BRepPrimAPI_MakeSphere(1.5),
        BRepPrimAPI_MakeTorus(3.0, 1.0),
    )
    for shape in (maker.Shape() for maker in makers):
        before = _geometry_types(shape)
        result = native.to_native(shape)
        assert result.shape is shape and result.report.after == result.report.before
        assert (result.report.curves_replaced, result.report.surfaces_replaced, result.report.max_displacement) == (0, 0, 0.0)
        assert _geometry_types(shape) == before


@pytest.mark.parametrize(
    ("arguments", "error", "words"),
    [
        (("not a shape",), ShapeError, "expected an OpenCascade shape"),
        ((None,), ShapeError, "expected an OpenCascade shape"),
        ((solids.cylinder(1.0, 1.0), 0.0), ParameterRangeError, "tol must lie in (0, 0.001) (relative)"),
        ((solids.cylinder(1.0, 1.0), -1e-9), ParameterRangeError, "tol must lie in (0, 0.001) (relative)"),
        ((solids.cylinder(1.0, 1.0), 1e-3), ParameterRangeError, "tol must lie in (0, 0.001) (relative)"),
        ((solids.cylinder(1.0, 1.0), float("nan")), ParameterRangeError, "tol must lie in (0, 0.001) (relative)"),
        ((solids.cylinder(1.0, 1.0), "tight"), ParameterRangeError, "tol must lie in (0, 0.001) (relative), got 'tight'"),
    ],
)
def test_bad_input_is_one_line_rbcad_error(arguments: tuple[Any, ...], error: type[RbcadError], words: str) -> None:
    with pytest.raises(error) as caught:
        native.to_native(*arguments)
    message = str(caught.value)
    assert words in message and "\n" not in message


def test_null_shape_is_an_rbcad_error() -> None:
    from OCP.TopoDS import TopoDS_Shape

    with pytest.raises(ShapeError, match="null"):
        native.to_native(TopoDS_Shape())


# ------------------------------------------------------------------ OpenCascade traps (docs/opencascade.md §17-§20)


def test_trap_brepbuilderapi_copy_gives_every_instance_its_own_copy() -> None:
    """§17: ``BRepBuilderAPI_Copy`` copies each placed instance of a part apart; ``ShapeCustom.ScaleShape(s, 1)`` keeps the sharing."""
    from OCP.BRepBuilderAPI import BRepBuilderAPI_Copy
    from OCP.ShapeCustom import ShapeCustom
    from OCP.TopAbs import TopAbs_EDGE

    shape = _as1()
    assert len(distinct(shape, TopAbs_EDGE)) == 126
    assert len(distinct(BRepBuilderAPI_Copy(shape, True, False).Shape(), TopAbs_EDGE)) == 354  # pin
    assert len(distinct(ShapeCustom.ScaleShape_s(shape, 1.0), TopAbs_EDGE)) == 126


def test_trap_replaced_surface_leaves_the_old_pcurves_in_the_edges() -> None:
    """§18: pcurves are keyed to a surface, not to a face: after ``BRep_Builder.UpdateFace`` with a new surface the
    edges keep their pcurves on the old one (and ``BRepLib``'s SameParameter measures them) until
    ``BRepTools.RemoveUnusedPCurves``."""
    from OCP.BRep import BRep_Builder, BRep_Tool
    from OCP.BRepTools import BRepTools
    from OCP.Geom import Geom_BSplineSurface
    from OCP.ShapeCustom import ShapeCustom
    from OCP.TopAbs import TopAbs_EDGE
    from OCP.TopExp import TopExp_Explorer
    from OCP.TopLoc import TopLoc_Location

    copy = ShapeCustom.ScaleShape_s(solids.cylinder(2.0, 5.0, nurbs=True), 1.0)
    face = _faces(copy)[0]
    old = _surface(face)
    assert isinstance(old, Geom_BSplineSurface)
    edge = topods_edge(TopExp_Explorer(face, TopAbs_EDGE).Current())
    assert BRep_Tool.CurveOnSurface_s(edge, old, TopLoc_Location(), 0.0, 0.0) is not None
    found = native_surfaces.surface_replacement(face, 1e-9)
    assert found is not None
    replacement, _ = found
    BRep_Builder().UpdateFace(face, replacement, TopLoc_Location(), 1e-7)
    assert BRep_Tool.CurveOnSurface_s(edge, old, TopLoc_Location(), 0.0, 0.0) is not None  # pin: still there
    BRepTools.RemoveUnusedPCurves_s(copy)
    assert BRep_Tool.CurveOnSurface_s(edge, old, TopLoc_Location(), 0.0, 0.0) is None


def test_trap_fix_remove_pcurve_keeps_a_good_pcurve() -> None:
    """§19: ``ShapeFix_Edge.FixRemovePCurve`` removes a pcurve only when it misses the vertices; ``ShapeBuild_Edge.RemovePCurve`` removes it.

    Kept, the old pcurve no longer matches a new 3-D curve with another parametrisation: millimetres off.
    """
    from OCP.BRep import BRep_Builder, BRep_Tool
    from OCP.BRepBuilderAPI import BRepBuilderAPI_Copy
    from OCP.Geom import Geom_BSplineCurve, Geom_Plane
    from OCP.ShapeBuild import ShapeBuild_Edge
    from OCP.ShapeFix import ShapeFix_Edge
    from OCP.TopAbs import TopAbs_EDGE
    from OCP.TopExp import TopExp_Explorer

    def planar_circle_edges(shape: Any) -> list[tuple[Any, Any]]:
        out = []
        for face in _faces(shape):
            if isinstance(_surface(face), Geom_Plane):
                explorer = TopExp_Explorer(face, TopAbs_EDGE)
                while explorer.More():
                    edge = topods_edge(explorer.Current())
                    curve = BRep_Tool.Curve_s(edge, 0.0, 0.0)
                    if isinstance(curve, Geom_BSplineCurve) and curve.IsRational():
                        out.append((face, edge))
                    explorer.Next()
        return out

    deviations = []
    for remove in (lambda e, f: ShapeFix_Edge().FixRemovePCurve(e, f), lambda e, f: ShapeBuild_Edge().RemovePCurve(e, f)):
        face, edge = planar_circle_edges(BRepBuilderAPI_Copy(_as1(), True, False).Shape())[0]  # the file's pcurves, stored
        found = native_curves.curve_replacement(edge, 1e-9)
        assert found is not None
        result = remove(edge, face)
        BRep_Builder().UpdateEdge(edge, found.curve, BRep_Tool.Tolerance_s(edge))
        BRep_Builder().Range(edge, found.first, found.last)
        deviations.append((result, pcurves.pcurve_deviation(edge, face)))
    (fix_result, kept), (_, removed) = deviations
    assert fix_result is False and kept > 1.0  # pin: the old pcurve is still used
    assert removed < 1e-12  # computed on the plane from the new circle


@pytest.mark.cli
def test_trap_brepadaptor_curve2d_without_pcurve_crashes_the_process() -> None:
    """§20: ``BRepAdaptor_Curve2d(edge, face)`` on an edge with no pcurve on the face is made without complaint;
    evaluating it ends the process (no exception)."""
    import subprocess
    import sys

    code = (
        "from rbcad.occ import solids\n"
        "from OCP.BRep import BRep_Builder, BRep_Tool\n"
        "from OCP.BRepAdaptor import BRepAdaptor_Curve2d\n"
        "from OCP.TopAbs import TopAbs_EDGE, TopAbs_FACE\n"
        "from OCP.TopExp import TopExp_Explorer\n"
        "from OCP.TopLoc import TopLoc_Location\n"
        "from OCP.Geom import Geom_SphericalSurface\n"
        "from OCP.gp import gp_Ax3\n"
        "from rbcad.occ._compat import topods_edge, topods_face\n"
        "shape = solids.sphere(3.0, nurbs=True)\n"
        "face = topods_face(TopExp_Explorer(shape, TopAbs_FACE).Current())\n"
        "explorer = TopExp_Explorer(face, TopAbs_EDGE)\n"
        "edge = topods_edge(explorer.Current())\n"
        "assert BRep_Tool.Degenerated_s(edge)\n"
        "BRep_Builder().UpdateFace(face, Geom_SphericalSurface(gp_Ax3(), 3.0), TopLoc_Location(), 1e-7)\n"
        "assert BRep_Tool.CurveOnSurface_s(edge, face, 0.0, 0.0) is None\n"
        "print('reached', flush=True)\n"
        "curve = BRepAdaptor_Curve2d(edge, face)\n"
        "print('made', flush=True)\n"
        "curve.Value(curve.FirstParameter())\n"
        "print('survived', flush=True)\n"
    )
    done = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=120)
    assert "made" in done.stdout
    assert "survived" not in done.stdout and done.returncode != 0  # pin: the process dies (SIGSEGV measured)


# ------------------------------------------------------------------ ellipses, swept surfaces, faces that meet in circles


def _obliquely_cut_cylinder() -> Any:
    """A native cylinder of radius 2 cut by a plane through (0, 0, 4) tilted 30 degrees about x: an ellipse edge of
    semi-axes 2 / cos 30 and 2, volume 16 pi (the plane halves the solid about its axis height 4)."""
    from OCP.BRepAlgoAPI import BRepAlgoAPI_Cut
    from OCP.BRepBuilderAPI import BRepBuilderAPI_Transform
    from OCP.BRepPrimAPI import BRepPrimAPI_MakeBox, BRepPrimAPI_MakeCylinder
    from OCP.gp import gp_Ax1, gp_Dir, gp_Pnt, gp_Trsf

    turn = gp_Trsf()
    turn.SetRotation(gp_Ax1(gp_Pnt(0, 0, 4), gp_Dir(1, 0, 0)), math.radians(30))
    box = BRepBuilderAPI_Transform(BRepPrimAPI_MakeBox(gp_Pnt(-5, -5, 4), 10, 10, 10).Shape(), turn).Shape()
    return BRepAlgoAPI_Cut(BRepPrimAPI_MakeCylinder(2.0, 6.0).Shape(), box).Shape()


@pytest.mark.parametrize("degree", [2, 3, 5, 8])
def test_ellipses_come_back_native_with_their_semi_axes(degree: int) -> None:
    """native -> nurbs (the ellipse a rational B-spline of the degree) -> native: a Geom_Ellipse again, the same
    centre, axes and semi-axes, between the same vertices; OpenCascade's volume 16 pi within 1e-12 (measured
    4e-14: the ellipse's pcurve on the cylinder fitted to its exact parameters, docs/opencascade.md §25; the
    boolean's own pcurve leaves the input at 2.7e-10)."""
    from OCP.BRep import BRep_Tool
    from OCP.Geom import Geom_Ellipse
    from OCP.TopAbs import TopAbs_EDGE

    from rbcad.occ.convert.to_nurbs import to_nurbs

    shape = _obliquely_cut_cylinder()
    nurbs = to_nurbs(shape, degree).shape
    assert census.kind_counts(nurbs)["ellipse"] == 0
    result = native.to_native(nurbs)
    report = result.report
    assert report.valid_after and _topology(result.shape) == _topology(shape)
    assert {k: v for k, v in report.after.items() if v} == {"line": 1, "circle": 1, "ellipse": 1, "plane": 2, "cylinder": 1}
    old = [topods_edge(e) for e in distinct(shape, TopAbs_EDGE)]
    new = [topods_edge(e) for e in distinct(result.shape, TopAbs_EDGE)]
    for a, b in zip(old, new):
        ca, cb = BRep_Tool.Curve_s(a, 0.0, 0.0), BRep_Tool.Curve_s(b, 0.0, 0.0)
        if isinstance(ca, Geom_Ellipse):
            assert isinstance(cb, Geom_Ellipse)
            assert cb.MajorRadius() == pytest.approx(2 / math.cos(math.radians(30)), rel=1e-13)
            assert cb.MinorRadius() == pytest.approx(2.0, rel=1e-13)
            assert cb.Location().Distance(ca.Location()) <= 1e-13
            assert abs(cb.Position().XDirection().Dot(ca.Position().XDirection())) == pytest.approx(1.0, abs=1e-13)
            for end in (0, 1):  # the same vertices, in the same direction
                ta = BRep_Tool.Range_s(a)[end]
                tb = BRep_Tool.Range_s(b)[end]
                assert ca.Value(ta).Distance(cb.Value(tb)) <= 1e-12
    assert report.pcurve_deviation <= 1e-12 * report.size  # measured 1.7e-12 mm on a size of 10
    assert occ_volume(result.shape) == pytest.approx(16 * math.pi, rel=1e-12)


def test_trap_fix_add_pcurve_interpolates_an_ellipse_on_a_cylinder_at_brepchecks_samples_only() -> None:
    """Pin: ``ShapeFix_Edge.FixAddPCurve`` gives the ellipse edge of a cut cylinder a cubic pcurve that meets the
    ellipse at BRepCheck's 23 sample parameters (measured 2.1e-15 mm) and strays 1.1e-4 mm between them; the face
    checks valid.  ``to_native`` refits such pcurves to the exact parameters (``_fit_to_curve``), docs/opencascade.md §25."""
    from OCP.BRep import BRep_Tool
    from OCP.BRepCheck import BRepCheck_Analyzer
    from OCP.Geom import Geom_CylindricalSurface, Geom_Ellipse
    from OCP.ShapeBuild import ShapeBuild_Edge
    from OCP.ShapeFix import ShapeFix_Edge
    from OCP.TopAbs import TopAbs_EDGE, TopAbs_FACE

    shape = _obliquely_cut_cylinder()
    face = next(f for f in map(topods_face, distinct(shape, TopAbs_FACE)) if isinstance(BRep_Tool.Surface_s(f), Geom_CylindricalSurface))
    edge = next(e for e in map(topods_edge, _explore(face, TopAbs_EDGE)) if isinstance(BRep_Tool.Curve_s(e, 0.0, 0.0), Geom_Ellipse))

    def stray(samples: int) -> float:
        curve, surface = BRep_Tool.Curve_s(edge, 0.0, 0.0), BRep_Tool.Surface_s(face)
        pcurve = BRep_Tool.CurveOnSurface_s(edge, face, 0.0, 0.0)
        first, last = BRep_Tool.Range_s(edge)
        return max(
            curve.Value(float(t)).Distance(surface.Value(*pcurve.Value(float(t)).Coord())) for t in np.linspace(first, last, samples)
        )

    ShapeBuild_Edge().RemovePCurve(edge, face)
    ShapeFix_Edge().FixAddPCurve(edge, face, False)
    assert stray(23) < 1e-12
    assert stray(257) > 1e-5
    assert BRepCheck_Analyzer(shape).IsValid()


def _explore(shape: Any, kind: Any) -> list[Any]:
    from OCP.TopExp import TopExp_Explorer

    out = []
    explorer = TopExp_Explorer(shape, kind)
    while explorer.More():
        out.append(explorer.Current())
        explorer.Next()
    return out


@pytest.mark.parametrize(
    ("name", "make", "exact", "after"),
    [
        ("cylinder", lambda: solids.cylinder(2.0, 3.0), 12 * math.pi, {"line": 1, "circle": 2, "plane": 2, "cylinder": 1}),
        ("sphere", lambda: solids.sphere(2.0), 32 * math.pi / 3, {"circle": 1, "sphere": 1}),
        ("torus", lambda: solids.torus(5.0, 1.0), 10 * math.pi**2, {"circle": 2, "torus": 1}),
        ("washer", lambda: solids.washer(3.0, 1.0, 1.0), 8 * math.pi, {"line": 2, "circle": 4, "plane": 2, "cylinder": 2}),
        ("elbow", lambda: solids.elbow(5.0, 1.0), 2.5 * math.pi**2, {"circle": 3, "plane": 2, "torus": 1}),
        (
            "plate",
            lambda: solids.plate_with_holes(20.0, 20.0, 2.0, 1.0, 2, 2),
            800 - 8 * math.pi,
            {"line": 16, "circle": 8, "plane": 6, "cylinder": 4},
        ),
        # the caps are revolutions of a segment from the axis: planes cannot hold their degenerate edge, so they stay
        ("cone", lambda: solids.cone(2.0, 1.0, 3.0), 7 * math.pi, {"line": 1, "circle": 2, "bspline_curve": 2, "cone": 1, "revolution": 2}),
    ],
)
def test_rbcad_prisms_and_revolutions_become_native(name: str, make: Any, exact: float, after: dict[str, int]) -> None:
    """Surfaces of extrusion and revolution over rbcad's B-spline circles and lines (``GeomConvert_SurfToAnaSurf``
    reads their basis curves) become cylinders, planes, spheres and tori, their circles ``Geom_Circle``; the same
    solid by placement (a cap placed twice gets a copy each, §23), valid, OpenCascade's volume the closed form within
    1e-13 (measured <= 6.7e-16)."""
    shape = make()
    result = native.to_native(shape)
    report = result.report
    assert report.valid_after
    assert {k: v for k, v in report.after.items() if v} == after
    placed = {k: v for k, v in _topology(shape).items() if not k.startswith("distinct")}
    assert {k: v for k, v in _topology(result.shape).items() if not k.startswith("distinct")} == placed
    assert report.max_displacement <= 1e-13 * report.size
    assert occ_volume(result.shape) == pytest.approx(exact, rel=1e-13)


@pytest.mark.slow
def test_polynomial_arcs_take_the_circle_their_faces_meet_in_at_a_loose_tol_too() -> None:
    """At tol 1e-5 the certificate passes as1's polynomial near-circle arcs (5.2e-6 of their radius off); they still
    take the circle in which their plane and native cylinder meet, not their own fitted circle, so the solid closes."""
    from rbcad.occ.integrals import integrals

    result = native.to_native(_as1(), 1e-5)
    assert result.report.curves_from_faces == 28 and result.report.after["bspline_curve"] == 0
    assert result.report.occ_volume_after == pytest.approx(integrals(result.shape)[1], rel=1e-12)


@pytest.mark.corpus
def test_a_spindle_torus_is_recognised_where_opencascade_cannot_project() -> None:
    """tests/data/trj5_s1_in_spindle_face.step: a B-spline face 1.4e-13 mm from a spindle torus (major radius 0.0632 mm,
    minor 60 mm), where GeomAPI_ProjectPointOnSurf returns no point for 9 of the 81 samples that measure the fit; such
    a sample is measured by rbcad's own distance to the torus (rbcad.analysis.surface_fit.distances) instead of
    rejecting the fit (one of 4 misses of 89 true tori in the corpus, scripts/bench_recognition.py)."""
    from OCP.Geom import Geom_ToroidalSurface

    from rbcad.occ.integrals import face_list
    from rbcad.occ.shapes import compound
    from rbcad.occ.step import read_step

    path = Path(__file__).resolve().parent / "data" / "trj5_s1_in_spindle_face.step"
    (face,) = face_list(compound([s.shape for s in read_step(path).shapes]))
    found = native_surfaces.surface_replacement(face, 1e-9)
    assert found is not None
    torus, displacement = found
    assert isinstance(torus, Geom_ToroidalSurface) and displacement < 1e-12
    assert torus.MajorRadius() == pytest.approx(0.0632006, rel=1e-6) and torus.MinorRadius() == pytest.approx(60.0, rel=1e-9)


@pytest.mark.corpus
@pytest.mark.parametrize("degree", [3, 5, 8])
def test_a_round_trip_keeps_the_files_boundary_and_planes(degree: int) -> None:
    """tests/data/copal_cs_4_13_faces.step: 5 faces of Copal_CS-4-13Nx.stp (a KiCad switch, SolidWorks): cylinder faces
    whose two ellipse edges lie 5.9e-4 mm off the face (the file's own gap, within their tolerance), and planes whose
    21-edge wire does not close in (u, v) by 4.2e-7 mm.  Converted to NURBS and back (the corpus's round trip), the
    ellipses' pcurves were refitted to the 3-D curves, moving a 0.088 mm² face's boundary (area -2.2e-3), and the
    planes came back in another frame, where the open wire's area is another (+1.5e-7 of the face): both refused.  Now
    the boundary stays the file's and a plane gets its own parameters' frame back: every face's area is kept to 1e-9
    (the verification's tolerance), and each plane is the input's, origin and axes."""
    from OCP.BRep import BRep_Tool
    from OCP.Geom import Geom_Plane

    from rbcad.occ.convert import to_nurbs as nurbs
    from rbcad.occ.shapes import compound
    from rbcad.occ.step import read_step
    from rbcad.occ.verify import measures

    path = Path(__file__).resolve().parent / "data" / "copal_cs_4_13_faces.step"
    shape = compound([s.shape for s in read_step(path).shapes])
    back = native.to_native(nurbs.to_nurbs(shape, degree).shape).shape
    assert _valid(back)
    np.testing.assert_allclose(measures(back).areas, measures(shape).areas, rtol=1e-9)
    kinds = [type(_surface(f)).__name__ for f in _faces(back)]
    assert kinds == [type(_surface(f)).__name__ for f in _faces(shape)] and "Geom_Plane" in kinds
    for old, new in zip(_faces(shape), _faces(back)):
        if isinstance(_surface(old), Geom_Plane):
            a, b = _surface(old).Position(), _surface(new).Position()
            assert a.Location().Distance(b.Location()) < 1e-12 and a.XDirection().IsEqual(b.XDirection(), 1e-14)
            assert a.Direction().IsEqual(b.Direction(), 1e-14)
            assert BRep_Tool.Tolerance_s(new) == BRep_Tool.Tolerance_s(old)


@pytest.mark.corpus
def test_a_generatrix_into_a_cones_apex_keeps_its_angle_there() -> None:
    """tests/data/pro7071_cone_face_degree5.step: a half cone of PRO7071.stp (OpenCascade's test data) as rbcad's
    degree-5 conversion wrote it, back to native (the corpus's round trip).  The cone found lies 4.7e-8 mm off the
    B-spline and its apex 7.6e-8 mm from the file's vertex, where a projection's angle is anything: the generatrix's
    pcurve ran from u = 0 at the apex to u = pi/2 beyond it (the face over u in [pi/2, 3 pi/2]), the pole's degenerate
    edge from u = 0, and the face's area moved by 1.5e-4 (refused).  Now the apex takes the generatrix's angle and the
    degenerate edge is linked again: a valid cone face, its area kept within 1e-8 (measured 1.7e-9: the fit's own
    displacement)."""
    from OCP.BRepTools import BRepTools
    from OCP.Geom import Geom_ConicalSurface

    from rbcad.occ.shapes import compound
    from rbcad.occ.step import read_step
    from rbcad.occ.verify import measures

    path = Path(__file__).resolve().parent / "data" / "pro7071_cone_face_degree5.step"
    shape = compound([s.shape for s in read_step(path).shapes])
    result = native.to_native(shape)
    (face,) = _faces(result.shape)
    assert isinstance(_surface(face), Geom_ConicalSurface) and _valid(result.shape)
    assert measures(result.shape).area == pytest.approx(measures(shape).area, rel=1e-8)
    u0, u1, _, _ = BRepTools.UVBounds_s(face)
    assert u1 - u0 == pytest.approx(math.pi, rel=1e-9)


def _file_to_native(source: Path, target: Path) -> Any:
    """``rbcad convert SOURCE TARGET --to native`` in this process: the file converted in place and written; the
    :class:`~rbcad.occ.convert.to_native.NativeResult`."""
    from rbcad.occ.step import convert_step

    kept: list[Any] = []

    def transform(shape: Any) -> Any:
        kept.append(native.to_native(shape, copy=False))
        return kept[0].report

    convert_step(source, target, transform)
    return kept[0]


def test_replaced_edges_of_a_face_that_keeps_its_surface_follow_the_files_boundary(tmp_path: Path) -> None:
    """bug32745_pmi1.stp (tests/data/README.md): two B-spline edges of a cone's face become lines while the face keeps
    its cone; their pcurves lay 2.25e-3 mm off them (within their tolerance), so projected from the lines they moved
    the face's area by 2.6e-6 of the shape's and the conversion was refused.  Now each follows the file's boundary:
    the conversion passes its own check (1e-9, face by face), the lines are there, every face's area and volume
    contribution within 1e-12 of the input's (measured <= 1.3e-16), and the file as written reads back the same."""
    from rbcad.occ.convert.census import kind_counts
    from rbcad.occ.shapes import compound
    from rbcad.occ.step import read_step
    from rbcad.occ.verify import measures

    source = DATA / "bug32745_pmi1.stp"
    before = measures(compound([s.shape for s in read_step(source).shapes]))
    result = _file_to_native(source, tmp_path / "native.step")
    assert result.report.curves_replaced == 4 and kind_counts(result.shape)["bspline_curve"] == 0
    after = result.measures
    back = measures(compound([s.shape for s in read_step(tmp_path / "native.step").shapes]))
    for got in (after, back):
        assert got.valid
        assert np.allclose(got.areas, before.areas, rtol=0, atol=1e-12 * before.area)
        assert np.allclose(got.volumes, before.volumes, rtol=0, atol=1e-12 * before.volume_scale)


def test_a_bilinear_plane_whose_edges_lie_off_it_keeps_its_boundary_when_made_a_plane() -> None:
    """Face #2658 of trj4_k1_geo-pe-214.stp (tests/data/README.md): a planar B-spline patch of degree 1 x 1 whose
    B-spline edges lie up to 5.5e-3 mm off it (their tolerance).  Made a plane, each pcurve is fitted to the old
    boundary, within 5.9e-11..1.4e-10 mm, not the 1e-12 x size asked; those fits were dropped for the projections,
    4.8e-3 mm off the boundary, and the face's area moved by 9.8e-6 (the conversion refused).  Now a fit within the
    tolerance that is a clear gain is kept: the plane's area is the patch's to 1e-12 (measured 2.4e-13)."""
    from OCP.BRep import BRep_Builder, BRep_Tool
    from OCP.BRepTools import BRepTools
    from OCP.Geom import Geom_Plane
    from OCP.TopAbs import TopAbs_FACE
    from OCP.TopoDS import TopoDS_Shape

    from rbcad.occ.integrals import exact_area
    from rbcad.occ.shapes import distinct

    patch = TopoDS_Shape()
    assert BRepTools.Read_s(patch, str(DATA / "trj4_k1_geo_pe_bilinear_plane_face.brep"), BRep_Builder())
    result = native.to_native(patch)
    (face,) = distinct(result.shape, TopAbs_FACE)
    assert isinstance(BRep_Tool.Surface_s(face), Geom_Plane)
    assert exact_area(result.shape) == pytest.approx(exact_area(patch), rel=1e-12, abs=0)


def test_a_face_whose_pcurves_bulge_off_its_circles_is_checked_as_its_edges_bound_it(tmp_path: Path) -> None:
    """trj2_io1-id-203.stp (tests/data/README.md): a plane bounded by eight circles (r 44, 18, six of 3.5) whose cubic
    pcurves bulge up to 0.024 mm off them, so that its area counts a domain 3.1e-6 of the shape's off the circles' —
    more than the gaps may excuse.  Converted, the face is bounded by the exact circles: its area is
    pi (44^2 - 18^2 - 6 3.5^2) to 1e-12 (measured 1e-16), and the check takes it against the face as its 3-D edges
    bound it (5 faces so), not against the bulges; the volume, which the bulges hardly change, is kept to 1e-12."""
    from rbcad.occ.shapes import compound
    from rbcad.occ.step import read_step
    from rbcad.occ.verify import GAP_SLACK_LIMIT, measures

    source = DATA / "trj2_io1-id-203.stp"
    before = measures(compound([s.shape for s in read_step(source).shapes]))
    annulus = math.pi * (44.0**2 - 18.0**2 - 6 * 3.5**2)
    face = int(np.argmin(np.abs(before.areas - annulus)))
    assert abs(before.areas[face] - annulus) > GAP_SLACK_LIMIT * before.area  # the bulges: beyond what gaps excuse
    result = _file_to_native(source, tmp_path / "native.step")
    after = result.measures
    report = result.report
    assert report.edge_bounded_faces == 5 and after.valid
    # the report compares like with like: the input's area as checked, and as its pcurves bound it apart
    assert report.area_before == pytest.approx(report.area_after, rel=1e-14)
    assert report.pcurve_area_before == pytest.approx(before.area, rel=1e-15)
    assert after.areas[face] == pytest.approx(annulus, rel=1e-12)
    assert after.volume == pytest.approx(before.volume, rel=1e-12)


def test_edge_bounded_measures_are_the_faces_own_where_pcurves_lie_on_their_edges() -> None:
    """Where a face's pcurves lie on its edges the face as its 3-D edges bound it is the face itself: a pocketed
    cylinder's faces (planes, a cylinder, arcs and lines), refitted, have their own area and volume contribution to
    1e-13 of the shape's.  Left out: the cylinder (periodic: a refit landing on another period lost a band of it, 2 pi
    r 25, before it was), the two caps, whose whole native circles a degree-7 fit in up to 32 spans does not reach
    within 1e-12 of the size, and a face with a degenerated edge (a sphere's pole: no 3-D curve there)."""
    from OCP.BRepAlgoAPI import BRepAlgoAPI_Cut
    from OCP.BRepPrimAPI import BRepPrimAPI_MakeBox, BRepPrimAPI_MakeCylinder, BRepPrimAPI_MakeSphere
    from OCP.gp import gp_Pnt

    from rbcad.occ.convert.edge_bounded import edge_bounded_measures
    from rbcad.occ.verify import measures

    pocket = BRepPrimAPI_MakeBox(gp_Pnt(17, -5, 10), gp_Pnt(23, 20 / 3, 25)).Shape()
    part = BRepAlgoAPI_Cut(BRepPrimAPI_MakeCylinder(20.0, 40.0).Shape(), pocket).Shape()
    own = measures(part)
    bounded = edge_bounded_measures(part, range(len(own.areas)), 1e-9 * 40, 1e-12 * 40)
    assert len(bounded) == len(own.areas) - 3 and 0 not in bounded  # face 0: the cylinder
    for k, (area, contribution) in bounded.items():
        assert abs(area - own.areas[k]) <= 1e-13 * own.area
        assert abs(contribution - own.volumes[k]) <= 1e-13 * own.volume_scale
    assert edge_bounded_measures(BRepPrimAPI_MakeSphere(10.0).Shape(), [0], 1e-8, 1e-11) == {}


def _written_by_opencascade_and_read_back(shape: Any, path: Path) -> Any:
    """``shape`` written by OpenCascade's own STEP writer (as build123d's ``export_step`` and CadQuery's ``exportStep``
    write it) and read back."""
    from OCP.STEPControl import STEPControl_AsIs, STEPControl_Writer

    writer = STEPControl_Writer()
    writer.Transfer(shape, STEPControl_AsIs)
    writer.Write(str(path))
    return _read_back(path)


def _read_back(path: Path) -> Any:
    from rbcad.occ.shapes import compound
    from rbcad.occ.step import read_step

    return compound([s.shape for s in read_step(path).shapes])


@lru_cache(maxsize=1)
def _inward_tori() -> Any:
    """``to_native`` of tests/data/trj4_k1_geo_ac_tori.step: four faces of trj4_k1_geo-ac-214.stp (OpenCascade's
    test data) on tori whose normal points into the tube, each on a u-reversed, left-handed torus."""
    return native.to_native(_read_back(DATA / "trj4_k1_geo_ac_tori.step")).shape


@pytest.mark.corpus
def test_trap_step_writes_a_left_handed_torus_turned_inside_out(tmp_path: Path) -> None:
    """docs/opencascade.md §36: OpenCascade's writer writes a frame's axis and x direction only
    (``GeomToStep_MakeAxis2Placement3d``) and the reader makes them a right-handed frame, so a left-handed torus comes
    back with its y direction turned, its u running the other way, while the pcurves are written as they are.  One face of :func:`_inward_tori` written alone so and read back has its volume contribution's sign turned
    (1e-9: the reader rebuilds its pcurves from edges ~1e-5 mm off the face); in trj4_k1_geo-ac-214.stp itself all
    four such faces came back turned (the reader's outcome depends on the faces around them: these four written
    together come back right)."""
    from OCP.TopAbs import TopAbs_FACE

    from rbcad.occ.integrals import face_integrals, face_list
    from rbcad.occ.stephandedness import is_left_handed

    face = distinct(_inward_tori(), TopAbs_FACE)[0]
    assert is_left_handed(face)
    (back,) = face_list(_written_by_opencascade_and_read_back(face, tmp_path / "left.step"))
    assert face_integrals(back)[1] == pytest.approx(-face_integrals(face)[1], rel=1e-9)
    assert occ_volume(back) < 0 < occ_volume(face)  # OpenCascade's own volume (build123d's .volume) turns with it


@pytest.mark.corpus
def test_rbcad_writes_to_natives_inward_tori_as_they_are_in_memory(tmp_path: Path) -> None:
    """The faces of :func:`_inward_tori` (left-handed in memory, where OpenCascade measures them right; turned there, a
    union of such faces unifies worse, docs/opencascade.md §36): rbcad's ``export_step`` (on a copy: the user's shape
    keeps its faces) and ``convert_step`` (``rbcad convert``) write each on a right-handed torus with its face
    reversed, and the file reads back with every face's volume contribution as in memory, each face written alone or
    all together (1e-9, as above)."""
    from OCP.Geom import Geom_ToroidalSurface
    from OCP.TopAbs import TopAbs_FACE

    from rbcad.occ.integrals import face_integrals, face_list
    from rbcad.occ.step import convert_step, export_step
    from rbcad.occ.stephandedness import is_left_handed
    from rbcad.occ.verify import measures

    result = _inward_tori()
    faces = distinct(result, TopAbs_FACE)
    assert len(faces) == 4 and all(isinstance(_surface(f), Geom_ToroidalSurface) and is_left_handed(f) for f in faces)
    for k, face in enumerate(faces):
        (back,) = face_list(_read_back(export_step(face, tmp_path / f"face-{k}.step")))
        assert face_integrals(back)[1] == pytest.approx(face_integrals(face)[1], rel=1e-9)
    after = measures(result).volumes
    written = _read_back(export_step(result, tmp_path / "rbcad.step"))
    np.testing.assert_allclose(measures(written).volumes, after, rtol=1e-9)
    assert occ_volume(written) == pytest.approx(occ_volume(result), rel=1e-9)  # OpenCascade's own too (5e-16 measured)
    assert all(is_left_handed(f) for f in distinct(result, TopAbs_FACE))
    source = DATA / "trj4_k1_geo_ac_tori.step"
    convert_step(source, tmp_path / "converted.step", lambda shape: native.to_native(shape, copy=False))
    np.testing.assert_allclose(measures(_read_back(tmp_path / "converted.step")).volumes, after, rtol=1e-9)


def test_the_handedness_functions_refuse_what_is_no_shape_or_no_face() -> None:
    """rbcad.occ.stephandedness's public functions: a ShapeError naming what was given, never OpenCascade's TypeError."""
    from OCP.BRepPrimAPI import BRepPrimAPI_MakeBox
    from OCP.TopAbs import TopAbs_FACE
    from OCP.TopoDS import TopoDS_Shape

    from rbcad.occ.stephandedness import is_left_handed, right_handed_copy, right_handed_faces

    box = BRepPrimAPI_MakeBox(1.0, 2.0, 3.0).Shape()
    with pytest.raises(ShapeError, match=r"face must be a face .*, got a shape of type SOLID"):
        is_left_handed(box)
    with pytest.raises(ShapeError, match=r"expected an OpenCascade shape .*, got str"):
        right_handed_copy("box.step")
    with pytest.raises(ShapeError, match=r"the shape is null"):
        right_handed_faces(TopoDS_Shape(), [])
    with pytest.raises(ShapeError, match=r"face must be a face .*, got a shape of type SOLID"):
        right_handed_faces(box, [box])
    assert right_handed_copy(box) is box and right_handed_faces(box, distinct(box, TopAbs_FACE)) == 0
