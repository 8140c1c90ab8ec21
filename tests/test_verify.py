"""Conversions checked against their input (rbcad.occ.verify), the integrals behind the check, and a real KiCad model.

Tolerances: span-by-span integrals are exact to ~1e-15 relative (Gauss–Legendre on smooth pieces); comparisons with
OpenCascade's adaptive ``VolumePropertiesGK`` / ``SurfaceProperties`` (eps 1e-13) allow 1e-12, its own accuracy on
these faces.
"""

from __future__ import annotations

import json
import math
import re
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import example, given, settings
from hypothesis import strategies as st

pytest.importorskip("OCP")

from rbcad.errors import ConversionError
from rbcad.occ.convert import to_nurbs as nurbs
from rbcad.occ.integrals import FaceIntegrals, face_list, integrals
from rbcad.occ.shapes import compound, is_valid, stored_pcurves
from rbcad.occ.step import read_step
from rbcad.occ.verify import measures, verify
from tests.helpers import SAMPLES, examples, known, random_rational_pcurve

DATA = Path(__file__).resolve().parent / "data"
EPS = float(np.finfo(float).eps)
CAPACITOR = DATA / "c_elec_4x5.3.step"


def _box_with_hole() -> Any:
    from OCP.BRepAlgoAPI import BRepAlgoAPI_Cut
    from OCP.BRepPrimAPI import BRepPrimAPI_MakeBox, BRepPrimAPI_MakeCylinder
    from OCP.gp import gp_Ax2, gp_Dir, gp_Pnt

    box = BRepPrimAPI_MakeBox(gp_Pnt(-10, -10, 0), 20, 20, 5).Shape()
    cylinder = BRepPrimAPI_MakeCylinder(gp_Ax2(gp_Pnt(0, 0, -1), gp_Dir(0, 0, 1)), 4, 10).Shape()
    return BRepAlgoAPI_Cut(box, cylinder).Shape()


def _occ_face(face: Any) -> tuple[float, float]:
    """OpenCascade's adaptive area and volume contribution (against z = 0) of a face."""
    from OCP.BRepGProp import BRepGProp
    from OCP.gp import gp_Dir, gp_Pln, gp_Pnt
    from OCP.GProp import GProp_GProps

    volume, area = GProp_GProps(), GProp_GProps()
    BRepGProp.VolumePropertiesGK_s(face, volume, gp_Pln(gp_Pnt(0, 0, 0), gp_Dir(0, 0, 1)), 1e-13)
    BRepGProp.SurfaceProperties_s(face, area, 1e-13)
    return area.Mass(), volume.Mass()


def _converted_as_typed(source: Path, target: Path, *options: str) -> Any:
    """``rbcad convert SOURCE TARGET OPTIONS`` in one fresh process: exit 0, and the file it wrote as read back."""
    run = subprocess.run(
        [sys.executable, "-m", "rbcad.cli", "convert", str(source), str(target), *options], capture_output=True, text=True, check=False
    )
    assert run.returncode == 0, run.stderr
    return compound([s.shape for s in read_step(target).shapes])


def _capacitor() -> Any:
    return compound([s.shape for s in read_step(CAPACITOR).shapes])


def test_trap_fix_add_pcurve_orders_a_seam_wrongly_on_a_reversed_face() -> None:
    """Pin (docs/opencascade.md §29): a hole's seam projected anew on its REVERSED face gets its second pcurve one period
    the wrong way, and the solid is invalid."""
    from OCP.BRep import BRep_Tool
    from OCP.BRepAdaptor import BRepAdaptor_Surface
    from OCP.GeomAbs import GeomAbs_SurfaceType
    from OCP.ShapeBuild import ShapeBuild_Edge
    from OCP.ShapeFix import ShapeFix_Edge
    from OCP.TopAbs import TopAbs_EDGE, TopAbs_FORWARD, TopAbs_REVERSED
    from OCP.TopExp import TopExp_Explorer

    from rbcad.occ._compat import topods_edge

    part = _box_with_hole()
    hole = next(f for f in face_list(part) if BRepAdaptor_Surface(f).GetType() == GeomAbs_SurfaceType.GeomAbs_Cylinder)
    assert hole.Orientation() == TopAbs_REVERSED
    explorer = TopExp_Explorer(hole, TopAbs_EDGE)
    seams = []
    while explorer.More():
        edge = topods_edge(explorer.Current())
        explorer.Next()
        if BRep_Tool.IsClosed_s(edge, hole) and edge.Orientation() == TopAbs_FORWARD:
            seams.append(edge)
    seam = seams[0]
    middle = 0.5 * sum(BRep_Tool.Range_s(seam, hole))
    first, second = stored_pcurves(seam, hole)
    step_before = second.Value(middle).X() - first.Value(middle).X()
    assert is_valid(part) and step_before == pytest.approx(-2 * math.pi)
    ShapeBuild_Edge().RemovePCurve(seam, hole)
    ShapeFix_Edge().FixAddPCurve(seam, hole, True)
    first, second = stored_pcurves(seam, hole)
    assert second.Value(middle).X() - first.Value(middle).X() == pytest.approx(2 * math.pi)  # the other way round
    assert not is_valid(part)


@pytest.mark.slow
def test_kicad_capacitor_converts_validly() -> None:
    """Its revolution face's seam is mis-ordered by FixAddPCurve (§29): before the fix, invalid and volume +1.3e-2."""
    shape = _capacitor()
    result = nurbs.to_nurbs(shape, 5)
    report = result.report
    assert report.valid_before and report.valid_after and is_valid(result.shape)
    assert report.volume_after == pytest.approx(report.volume_before, rel=1e-12)  # measured 2.7e-13
    assert report.area_after == pytest.approx(report.area_before, rel=1e-12)
    assert integrals(result.shape)[1] == pytest.approx(integrals(shape)[1], rel=1e-12)
    assert report.kept == {"edges": 4, "faces": 2} and report.kept_degree == 13


@pytest.mark.cli
def test_convert_command_on_kicad_model_as_typed(tmp_path: Path) -> None:
    """One fresh process, default options: exit 0, the file as read back valid with the input's volume; --strict exits 1
    because two faces of degree 13 were kept."""
    out = tmp_path / "c.step"
    command = [sys.executable, "-m", "rbcad.cli", "convert", str(CAPACITOR), str(out), "--to", "nurbs", "--degree", "5"]
    done = subprocess.run([*command, "--json"], capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    report = json.loads(done.stdout)
    assert report["file"]["valid"] and report["file"]["faces"] == 45
    assert report["file"]["volume"] == pytest.approx(report["volume_before"], rel=1e-9)
    assert set(report["times"]) == {"whole", "start", "convert", "verify", "read_write"}
    back = compound([s.shape for s in read_step(out).shapes])
    assert is_valid(back) and integrals(back)[1] == pytest.approx(report["volume_before"], rel=1e-9)
    strict = subprocess.run([*command, "--strict"], capture_output=True, text=True, timeout=600)
    assert strict.returncode == 1 and "2 faces and 4 edges kept at degree 13 > 5" in strict.stdout


@pytest.mark.slow
def test_convert_command_refuses_a_broken_conversion(tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: Any) -> None:
    """The seam fix switched off: the broken solid is found, the face named by its #id, exit 2, nothing written."""
    from rbcad.cli.main import main

    monkeypatch.setattr(nurbs, "keep_seam_order", lambda *args: None)
    out = tmp_path / "c.step"
    assert main(["convert", str(CAPACITOR), str(out), "--to", "nurbs", "--degree", "5"]) == 2
    error = capsys.readouterr().err.strip()
    assert len(error.splitlines()) == 1 and error.startswith(f"rbcad: error: {CAPACITOR}: face #")
    assert "nothing written" in error and not out.exists() and not list(tmp_path.iterdir())


@pytest.mark.slow
def test_to_nurbs_raises_on_a_broken_conversion(monkeypatch: pytest.MonkeyPatch) -> None:
    monkeypatch.setattr(nurbs, "keep_seam_order", lambda *args: None)
    with pytest.raises(ConversionError, match=r"face \d+ \(revolution -> bspline_surface\): not valid") as caught:
        nurbs.to_nurbs(_capacitor(), 5)
    assert caught.value.face is not None


def test_verify_names_a_face_turned_inside_out() -> None:
    part = _box_with_hole()
    faces = face_list(part)
    before = measures(compound(faces))
    assert verify(before, part).volume == pytest.approx(20 * 20 * 5 - math.pi * 16 * 5, rel=1e-14)
    top = next(k for k, area in enumerate(before.areas) if area == pytest.approx(400 - 16 * math.pi))
    flipped = compound([face.Reversed() if k == top else face for k, face in enumerate(faces)])
    with pytest.raises(ConversionError, match=f"face {top}: its volume 1748.67258771 -> -1748.67258771") as caught:
        verify(before, flipped)
    assert caught.value.face == top


def test_verify_counts_a_lost_face() -> None:
    faces = face_list(_box_with_hole())
    with pytest.raises(ConversionError, match="the shape: 6 faces, the input 7"):
        verify(measures(compound(faces)), compound(faces[1:]))


def test_verify_allows_the_slack_it_is_given() -> None:
    part = _box_with_hole()
    before = measures(part)
    from OCP.BRepBuilderAPI import BRepBuilderAPI_Transform
    from OCP.gp import gp_Trsf

    scale = gp_Trsf()
    scale.SetScaleFactor(1 + 1e-8)
    grown = BRepBuilderAPI_Transform(part, scale, True).Shape()
    with pytest.raises(ConversionError, match="area"):
        verify(before, grown)
    verify(before, grown, tolerance=1e-7)


@pytest.mark.slow
def test_revolution_face_integrals_match_gauss_kronrod() -> None:
    """§30: the capacitor's revolution face, span by span in numpy, against OpenCascade's adaptive integrators."""
    from OCP.BRepAdaptor import BRepAdaptor_Surface
    from OCP.GeomAbs import GeomAbs_SurfaceType

    faces = [f for f in face_list(_capacitor()) if BRepAdaptor_Surface(f).GetType() == GeomAbs_SurfaceType.GeomAbs_SurfaceOfRevolution]
    assert faces
    for face in faces:
        ours, theirs = FaceIntegrals()(face), _occ_face(face)
        assert ours[0] == pytest.approx(theirs[0], rel=1e-12) and ours[1] == pytest.approx(theirs[1], rel=1e-12)


def test_placed_face_integrals_equal_moved_copy() -> None:
    """A face integrated once and placed (its moments turned by the placement) equals a moved copy integrated anew."""
    from OCP.BRepBuilderAPI import BRepBuilderAPI_Transform
    from OCP.gp import gp_Ax1, gp_Dir, gp_Pnt, gp_Trsf, gp_Vec
    from OCP.TopLoc import TopLoc_Location

    from rbcad.occ._compat import topods_face

    converted = nurbs.to_nurbs(_box_with_hole(), 5).shape
    trsf = gp_Trsf()
    trsf.SetRotation(gp_Ax1(gp_Pnt(1, 2, 3), gp_Dir(1, 1, 0.5)), 0.7)
    move = gp_Trsf()
    move.SetTranslation(gp_Vec(5, -7, 11))
    trsf.PreMultiply(move)
    integrate = FaceIntegrals()
    for face in face_list(converted):
        placed = topods_face(face.Moved(TopLoc_Location(trsf)))
        copy = topods_face(BRepBuilderAPI_Transform(face, trsf, True).Shape())
        area, volume = integrate(placed)
        scale = max(abs(FaceIntegrals()(copy)[1]), area * 20)
        assert area == pytest.approx(FaceIntegrals()(copy)[0], rel=1e-13)
        assert abs(volume - FaceIntegrals()(copy)[1]) <= 1e-13 * scale


def test_export_refuses_a_trimmed_face_before_any_conversion(tmp_path: Path, monkeypatch: pytest.MonkeyPatch, capsys: Any) -> None:
    """Item 7 of issue 22: the first trimmed face is found in the input, to_nurbs is never called, and the message says
    what a command-line user can do."""
    from rbcad.cli.main import main

    def never(*args: Any, **kwargs: Any) -> Any:
        raise AssertionError("to_nurbs was called")

    monkeypatch.setattr(nurbs, "to_nurbs", never)
    out = tmp_path / "c.g2"
    assert main(["export", str(CAPACITOR), str(out), "--degree", "5"]) == 2
    error = capsys.readouterr().err.strip()
    assert len(error.splitlines()) == 1 and "is trimmed" in error and "export to .step or .igs instead" in error
    assert not out.exists()


@pytest.mark.slow
def test_export_iges_of_kicad_model_reads_back_as_the_model(tmp_path: Path, capsys: Any) -> None:
    """The IGES file as written is read back by OpenCascade and checked before it is kept; the headline counts what was
    kept (two faces of degree 13)."""
    from rbcad.cli.main import main
    from rbcad.occ.iges import import_iges

    out = tmp_path / "c.igs"
    assert main(["export", str(CAPACITOR), str(out), "--degree", "5"]) == 0
    assert (
        "43 of 45 faces and 116 of 120 edges exact B-splines of degree 5; 2 faces and 4 edges kept at degree 13" in capsys.readouterr().out
    )
    back = import_iges(out)
    assert is_valid(back) and integrals(back)[1] == pytest.approx(integrals(_capacitor())[1], rel=1e-9)


def test_measures_like_integrates_only_the_faces_that_changed(monkeypatch: pytest.MonkeyPatch) -> None:
    """A face whose boundary is the reference's takes the reference's numbers; a changed face is integrated anew."""
    from rbcad import _forked
    from rbcad.occ import verify as verify_module
    from rbcad.occ.verify import measures_like

    part = _box_with_hole()
    known = measures(part)
    faces = face_list(part)
    top = next(k for k, area in enumerate(known.areas) if area == pytest.approx(400 - 16 * math.pi))
    flipped = compound([face.Reversed() if k == top else face for k, face in enumerate(faces)])
    calls: list[Any] = []
    original = verify_module.FaceIntegrals.__call__

    def counting(self: Any, face: Any) -> tuple[float, float]:
        calls.append(face)
        return original(self, face)

    monkeypatch.setattr(verify_module.FaceIntegrals, "__call__", counting)
    monkeypatch.setattr(_forked, "_workers", 1)  # every call in this process, where it is counted
    same = measures_like(compound(faces), known, compound(faces))
    assert not calls and list(same.areas) == list(known.areas) and same.changed == ()
    changed = measures_like(compound(faces), known, flipped)
    assert len(calls) == 1 and changed.volumes[top] == pytest.approx(-known.volumes[top], rel=1e-14)
    assert changed.changed == (top,)


@pytest.mark.corpus
def test_pcurve_into_a_sphere_pole_keeps_its_longitude() -> None:
    """bug29241.stp (OpenCascade's test data): a meridian edge ends at the sphere's pole, where projection picks any
    longitude; the fitted pcurve runs straight into the pole and the converted face is valid."""
    shape = compound([s.shape for s in read_step(DATA / "bug29241.stp").shapes])
    result = nurbs.to_nurbs(shape, 5)
    assert result.report.valid_after and is_valid(result.shape)
    assert result.report.volume_after == pytest.approx(result.report.volume_before, rel=1e-9)


@pytest.mark.parametrize(
    ("keyword", "value", "fragment"),
    [
        ("tolerance", 0.0, "tolerance must lie in (0, 0.001)"),
        ("tolerance", 0.5, "tolerance must lie in"),
        ("area_slack", -1.0, "area_slack"),
        ("volume_slack", math.nan, "volume_slack"),
    ],
)
def test_verify_rejects_bad_tolerances(keyword: str, value: float, fragment: str) -> None:
    from rbcad.errors import ParameterRangeError

    part = _box_with_hole()
    with pytest.raises(ParameterRangeError, match=re.escape(fragment)):
        options: dict[str, Any] = {keyword: value}
        verify(measures(part), part, **options)


def _primitives() -> dict[str, tuple[Any, float, float]]:
    """OpenCascade's own primitives (planes, cylinders, cones, spheres, tori) with their closed-form volume and area."""
    from OCP.BRepPrimAPI import BRepPrimAPI_MakeCone, BRepPrimAPI_MakeCylinder, BRepPrimAPI_MakeSphere, BRepPrimAPI_MakeTorus
    from OCP.gp import gp_Ax2, gp_Dir, gp_Pnt

    axis = gp_Ax2(gp_Pnt(1, -2, 3), gp_Dir(0.3, -0.5, 1))
    slant = math.hypot(3.0, 1.0)
    pi = math.pi
    return {
        "cylinder": (BRepPrimAPI_MakeCylinder(axis, 2, 3).Shape(), 12 * pi, 12 * pi + 8 * pi),
        "cone": (BRepPrimAPI_MakeCone(axis, 2, 1, 3).Shape(), pi * 3 * 7 / 3, pi * 3 * slant + 5 * pi),
        "sphere": (BRepPrimAPI_MakeSphere(gp_Pnt(1, 2, -3), 1.5).Shape(), 4 / 3 * pi * 1.5**3, 4 * pi * 1.5**2),
        "torus": (BRepPrimAPI_MakeTorus(axis, 3, 1).Shape(), 2 * pi**2 * 3, 4 * pi**2 * 3),
        "box with hole": (_box_with_hole(), 2000 - 80 * pi, 2 * (400 - 16 * pi) + 4 * 100 + 40 * pi),
    }


@pytest.mark.parametrize("name", ["cylinder", "cone", "sphere", "torus", "box with hole"])
def test_elementary_faces_are_integrated_in_closed_form(name: str) -> None:
    """Planes, cylinders, cones, spheres and tori: the inner integral in closed form, the outer one Gauss-Legendre on
    smooth pieces of the pcurves; placed, and mirrored (left-handed frames), the closed-form volume and area to 1e-14
    (a few ulps of each face's terms summed over the faces)."""
    from OCP.BRepBuilderAPI import BRepBuilderAPI_Transform
    from OCP.gp import gp_Ax1, gp_Ax2, gp_Dir, gp_Pnt, gp_Trsf
    from OCP.TopLoc import TopLoc_Location

    shape, volume, area = _primitives()[name]
    turn, mirror = gp_Trsf(), gp_Trsf()
    turn.SetRotation(gp_Ax1(gp_Pnt(4, 5, 6), gp_Dir(1, -1, 2)), 1.1)
    mirror.SetMirror(gp_Ax2(gp_Pnt(0.5, 0, 0), gp_Dir(1, 0.2, 0)))
    for variant in (shape, shape.Moved(TopLoc_Location(turn)), BRepBuilderAPI_Transform(shape, mirror, True).Shape()):
        got_area, got_volume = integrals(variant)
        assert got_volume == pytest.approx(volume, rel=1e-14) and got_area == pytest.approx(area, rel=1e-14)


@pytest.mark.corpus
def test_trap_gauss_kronrod_is_1e_8_off_a_plane_face() -> None:
    """§32: a horizontal plane at z = 1.2 (a KiCad inductor's face, 71 edges): its volume contribution against z = 0 is
    exactly 1.2 x its area, which OpenCascade's own SurfaceProperties gives to 1 ulp; VolumePropertiesGK (eps 1e-13)
    is 1e-8 off it, on the plane and on its NurbsConvert copy alike; rbcad's closed form is 1.2 x the area to 4 ulps."""
    from OCP.BRepBuilderAPI import BRepBuilderAPI_NurbsConvert
    from OCP.BRepGProp import BRepGProp
    from OCP.GProp import GProp_GProps

    from rbcad.occ._compat import topods_face

    (face,) = face_list(compound([s.shape for s in read_step(DATA / "mapi_3012_face0.step").shapes]))
    props = GProp_GProps()
    BRepGProp.SurfaceProperties_s(face, props, 1e-13)
    assert props.CentreOfMass().Z() == pytest.approx(1.2, abs=1e-15)
    exact = 1.2 * props.Mass()  # the face is REVERSED with normal -z: its contribution is +z A
    for variant in (face, topods_face(BRepBuilderAPI_NurbsConvert(face, True).Shape())):
        assert abs(_occ_face(variant)[1] / exact - 1) > 5e-9  # the trap
        assert FaceIntegrals()(variant)[1] == pytest.approx(exact, rel=4 * 2.2e-16)


COIL = DATA / "hci_1350_coil_face.step"


@pytest.mark.slow
def test_a_face_winding_more_than_once_round_its_cylinder_converts_in_memory() -> None:
    """A KiCad coil's wire: a cylinder face over 21.49 rad (3.4 turns).  Its B-spline is 4 arcs of 5.37 rad joined
    end to start: valid, its area to 1e-14 (a few ulps of a sum over the face)."""
    (face,) = face_list(compound([s.shape for s in read_step(COIL).shapes]))
    before = integrals(face)
    result = nurbs.to_nurbs(face, 5)
    assert is_valid(result.shape) and result.report.exact_faces == 1
    assert integrals(result.shape)[0] == pytest.approx(before[0], rel=1e-14)


def _coil_strip(start: float) -> tuple[Any, float]:
    r"""A strip wound 3.4 times round a cylinder of radius 2.5 (a coil's wire, a thread's flank): between two helices
    of pitch 0.4, 0.25 apart along the axis, and two straight edges along the axis whose parameters run from ``start``;
    its area :math:`r \cdot 3.4 \cdot 2\pi \cdot 0.25`."""
    from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeEdge, BRepBuilderAPI_MakeFace, BRepBuilderAPI_MakeWire
    from OCP.BRepLib import BRepLib
    from OCP.Geom import Geom_CylindricalSurface
    from OCP.Geom2d import Geom2d_Line
    from OCP.gp import gp_Ax3, gp_Dir2d, gp_Pnt2d
    from OCP.ShapeFix import ShapeFix_Face

    radius, width, end = 2.5, 0.25, 3.4 * 2 * math.pi
    rise = 0.4 * end / (2 * math.pi)
    surface = Geom_CylindricalSurface(gp_Ax3(), radius)
    wire = BRepBuilderAPI_MakeWire()
    length = math.hypot(end, rise)
    for origin, direction, first, last in (
        ((0.0, 0.0), (end, rise), 0.0, length),  # the lower helix
        ((end, rise - start), (0.0, 1.0), start, start + width),  # along the axis at the far end
        ((end, rise + width), (-end, -rise), 0.0, length),  # the upper helix, back
        ((0.0, start + width), (0.0, -1.0), start, start + width),  # along the axis at the near end
    ):
        edge = BRepBuilderAPI_MakeEdge(Geom2d_Line(gp_Pnt2d(*origin), gp_Dir2d(*direction)), surface, first, last).Edge()
        BRepLib.BuildCurves3d_s(edge)
        wire.Add(edge)
    fix = ShapeFix_Face(BRepBuilderAPI_MakeFace(surface, wire.Wire(), True).Face())
    fix.Perform()
    return fix.Face(), radius * end * width


def _with_line_pcurves(face: Any) -> int:
    """``face``'s degree-1 B-spline pcurves of two poles made lines again (the same points at the same parameters), in
    place, as OpenCascade's own conversions leave them; returns how many."""
    from OCP.BRep import BRep_Builder, BRep_Tool
    from OCP.Geom2d import Geom2d_BSplineCurve, Geom2d_Line
    from OCP.gp import gp_Dir2d, gp_Pnt2d
    from OCP.TopAbs import TopAbs_EDGE
    from OCP.TopExp import TopExp_Explorer

    from rbcad.occ._compat import topods_edge

    builder, count = BRep_Builder(), 0
    explorer = TopExp_Explorer(face, TopAbs_EDGE)
    while explorer.More():
        edge = topods_edge(explorer.Current())
        explorer.Next()
        pcurve = BRep_Tool.CurveOnSurface_s(edge, face, 0.0, 0.0)
        if isinstance(pcurve, Geom2d_BSplineCurve) and pcurve.Degree() == 1 and pcurve.NbPoles() == 2:
            a, b = pcurve.Knot(1), pcurve.Knot(2)
            p, q = np.array(pcurve.Pole(1).Coord()), np.array(pcurve.Pole(2).Coord())
            direction = (q - p) / (b - a)
            first, last = BRep_Tool.Range_s(edge, face)
            builder.UpdateEdge(edge, Geom2d_Line(gp_Pnt2d(*(p - a * direction)), gp_Dir2d(*direction)), face, BRep_Tool.Tolerance_s(edge))
            builder.Range(edge, face, first, last)
            count += 1
    return count


def _straight_edge_ranges(face: Any) -> list[tuple[float, float]]:
    """The ranges OpenCascade's STEP reader gives ``face``'s edges along the axis (``ShapeFix_EdgeProjAux``, from
    their ends, as ``StepToTopoDS_TranslateEdgeLoop`` calls it)."""
    from OCP.BRep import BRep_Tool
    from OCP.ShapeFix import ShapeFix_EdgeProjAux
    from OCP.TopAbs import TopAbs_EDGE
    from OCP.TopExp import TopExp_Explorer

    from rbcad.occ._compat import topods_edge

    ranges = []
    explorer = TopExp_Explorer(face, TopAbs_EDGE)
    while explorer.More():
        edge = topods_edge(explorer.Current())
        explorer.Next()
        first, last = BRep_Tool.Range_s(edge, face)
        if last - first < 1.0:  # the two straight edges (the helices are 21.4 long)
            placed = ShapeFix_EdgeProjAux(face, edge)
            placed.Compute(1e-7)
            ranges.append((placed.FirstParam(), placed.LastParam()))
    return ranges


def _written_and_read_back(shape: Any, path: Path) -> Any:
    from rbcad.occ.step import export_step, import_step

    (back,) = face_list(compound([item.shape for item in import_step(export_step(shape, path))]))
    return back


def _largest_wire_opening(face: Any) -> float:
    """The largest distance in the parameter plane from a pcurve's end (in its wire's sense) to the nearest start of
    another."""
    from OCP.TopAbs import TopAbs_REVERSED

    from rbcad.occ.shapes import pcurves_of

    starts, stops = [], []
    for edge, pcurve, first, last in pcurves_of(face):
        ends = [np.array(pcurve.Value(t).Coord()) for t in (first, last)]
        start, stop = ends[::-1] if edge.Orientation() == TopAbs_REVERSED else ends
        starts.append(start)
        stops.append(stop)
    distances = np.linalg.norm(np.array(stops)[:, None, :] - np.array(starts)[None, :, :], axis=2)
    np.fill_diagonal(distances, np.inf)
    return float(np.max(np.min(distances, axis=1)))


def test_trap_step_reader_shifts_a_line_pcurve_on_a_bspline_face_by_the_surfaces_extent(tmp_path: Path) -> None:
    """§33: the reader places an edge on a straight pcurve along a parameter of a bounded surface by the period
    rule: the strip's straight edges, their parameters [20, 20.25] on a B-spline 1.61 long along the axis, are put at
    [0.68, 0.93] (20 - 12 x 1.61), off the face; the reader drops those pcurves and projects the edges anew, and on a
    B-spline wound 3.4 times round the cylinder (rbcad's exact one, at full precision) lands on another turn: read
    back invalid, its wire open in the parameter plane (a pcurve's end 4.0 from any other's start: no area at all; over an open boundary
    Green's theorem gives one that depends on the direction of the inner integral, 2.36 or 13.35 here, see
    :func:`rbcad.occ.shapes.wire_closure`).  Parameters from 0.5 are left in place.  Degree-1 B-splines, the same points
    at the same parameters (what to_nurbs gives), are placed at [20, 20.25] and read back right."""
    for start, broken in ((20.0, True), (0.5, False)):
        strip, area = _coil_strip(start)
        face = face_list(nurbs.to_nurbs(strip, 5).shape)[0]
        assert _straight_edge_ranges(face) == [(start, start + 0.25)] * 2
        assert _with_line_pcurves(face) == 2 and is_valid(face) and integrals(face)[0] == pytest.approx(area, rel=1e-14)
        moved = start - 12 * 1.61 if broken else start
        assert _straight_edge_ranges(face) == [pytest.approx((moved, moved + 0.25), abs=1e-12)] * 2
        back = _written_and_read_back(face, tmp_path / f"lines-{start}.step")
        if broken:  # the trap
            assert not is_valid(back) and _largest_wire_opening(back) > 1.0
        else:
            assert is_valid(back) and integrals(back)[0] == pytest.approx(area, rel=1e-14)
    back = _written_and_read_back(nurbs.to_nurbs(_coil_strip(20.0)[0], 5).shape, tmp_path / "segments.step")
    assert is_valid(back) and integrals(back)[0] == pytest.approx(area, rel=1e-14)


@pytest.mark.cli
@pytest.mark.parametrize("degree", [3, 5, 8])
def test_a_face_winding_more_than_once_round_its_cylinder_converts_and_reads_back_whole(tmp_path: Path, degree: int) -> None:
    """The KiCad coil's wire (§33), as typed: converted, written and read back valid at every degree, its area to
    1e-12 (refused before at degrees 3 and 8, the file read back invalid with its area 4.7 for 27.5)."""
    (face,) = face_list(compound([s.shape for s in read_step(COIL).shapes]))
    (back,) = face_list(_converted_as_typed(COIL, tmp_path / "coil.step", "--to", "nurbs", "--degree", str(degree)))
    assert is_valid(back) and integrals(back)[0] == pytest.approx(integrals(face)[0], rel=1e-12)


def _periodic_curve() -> Any:
    """A closed periodic cubic whose knots 0, 1/4, 1/2, 3/4, 1 have multiplicities 3, 2, 2, 3, 3 (a KiCad inductor's
    outline, Inductor_Wurth-MAPI_4020.STEP, has such curves)."""
    from OCP.Geom import Geom_BSplineCurve
    from OCP.gp import gp_Pnt

    from rbcad.occ._compat import Array1OfInteger, Array1OfPnt, Array1OfReal

    def array(kind: Any, values: list[Any]) -> Any:
        out = kind(1, len(values))
        for i, value in enumerate(values, 1):
            out.SetValue(i, value)
        return out

    poles = [gp_Pnt(math.cos(math.pi * k / 5), math.sin(math.pi * k / 5) * (1 + 0.3 * (k % 2)), 0) for k in range(10)]
    knots, mults = [0.0, 0.25, 0.5, 0.75, 1.0], [3, 2, 2, 3, 3]
    return Geom_BSplineCurve(array(Array1OfPnt, poles), array(Array1OfReal, knots), array(Array1OfInteger, mults), 3, True)


def test_trap_increase_degree_moves_a_periodic_curve() -> None:
    """§34: IncreaseDegree(5) moves that periodic cubic by 0.79 (its size 2); SetNotPeriodic leaves it unclamped
    (end multiplicities 1) and IncreaseDegree then raises.  to_nurbs elevates it on its clamped copy: the edge at the
    same parameters to 4 ulps of its size."""
    import numpy as np
    from OCP.BRep import BRep_Tool
    from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeEdge

    from rbcad.occ._compat import topods_edge

    curve, ts = _periodic_curve(), np.linspace(0.0, 1.0, 201)
    moved = curve.Copy()
    moved.IncreaseDegree(5)
    assert max(moved.Value(float(t)).Distance(curve.Value(float(t))) for t in ts) > 0.5  # the trap
    opened = curve.Copy()
    opened.SetNotPeriodic()
    assert opened.Multiplicity(1) == 1
    with pytest.raises(Exception, match="ChangeValue"):
        opened.IncreaseDegree(5)
    edge = topods_edge(nurbs.to_nurbs(BRepBuilderAPI_MakeEdge(curve).Edge(), 5).shape)
    new = BRep_Tool.Curve_s(edge, 0.0, 0.0)
    assert new.Degree() == 5
    assert max(new.Value(float(t)).Distance(curve.Value(float(t))) for t in ts) <= 4 * 2 * 2.2e-16


def test_trap_increase_degree_moves_a_periodic_surface() -> None:
    """§34, surfaces: the same cubic, periodic in u and extruded by 1 in v: IncreaseDegree(5, 5) moves it by 0.79;
    to_nurbs elevates its clamped copy (SetUNotPeriodic, then Segment over the period): the face's surface at the same
    parameters to 4 ulps of its size."""
    import numpy as np
    from OCP.BRep import BRep_Tool
    from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeFace
    from OCP.Geom import Geom_BSplineSurface
    from OCP.gp import gp_Pnt

    from rbcad.occ._compat import Array1OfInteger, Array1OfReal, Array2OfPnt

    curve = _periodic_curve()
    poles = Array2OfPnt(1, curve.NbPoles(), 1, 2)
    for i in range(1, curve.NbPoles() + 1):
        for j in (1, 2):
            p = curve.Pole(i)
            poles.SetValue(i, j, gp_Pnt(p.X(), p.Y(), j - 1.0))

    def array(kind: Any, values: list[Any]) -> Any:
        out = kind(1, len(values))
        for i, value in enumerate(values, 1):
            out.SetValue(i, value)
        return out

    uknots = [curve.Knot(i) for i in range(1, curve.NbKnots() + 1)]
    umults = [curve.Multiplicity(i) for i in range(1, curve.NbKnots() + 1)]
    surface = Geom_BSplineSurface(
        poles,
        array(Array1OfReal, uknots),
        array(Array1OfReal, [0.0, 1.0]),
        array(Array1OfInteger, umults),
        array(Array1OfInteger, [2, 2]),
        3,
        1,
        True,
        False,
    )
    grid = np.linspace(0.0, 1.0, 21)

    def moved(other: Any) -> float:
        return max(other.Value(float(u), float(v)).Distance(surface.Value(float(u), float(v))) for u in grid for v in grid)

    elevated = surface.Copy()
    elevated.IncreaseDegree(5, 5)
    assert moved(elevated) > 0.5  # the trap
    face = nurbs.to_nurbs(BRepBuilderAPI_MakeFace(surface, 1e-7).Face(), 5).shape
    (converted,) = face_list(face)
    new = BRep_Tool.Surface_s(converted)
    assert (new.UDegree(), new.VDegree()) == (5, 5) and moved(new) <= 4 * 2 * 2.2e-16


@pytest.mark.slow
def test_trap_step_reader_rebuilds_pcurves_farther_off_than_the_files_uncertainty(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """§35: the screw (its edges 2.4e-4 mm off their faces) as degree-5 NURBS, written with OpenCascade's default
    uncertainty (the average tolerance) and read back: the reader rebuilds the pcurves that lie farther off, and the
    face areas move by up to 9.7e-9 of the shape's area (OCP 8.0; OCP 7.9's reader keeps them: 4e-15); written as
    rbcad writes (the largest tolerance), they come back within 1e-12 (measured 0) on both."""
    import OCP

    screw = SAMPLES / "screw.step"
    from rbcad.occ import step

    converted = nurbs.to_nurbs(compound([s.shape for s in read_step(screw).shapes]), 5)
    expected = converted.measures
    assert expected is not None

    def moved(path: Path) -> float:
        back = measures(compound([s.shape for s in read_step(path).shapes]))
        return float(max(abs(back.areas - expected.areas)) / expected.area)

    assert moved(step.export_step({"screw": converted.shape}, tmp_path / "rbcad.step")) <= 1e-12
    monkeypatch.setattr(step, "WRITE_PRECISION_GREATEST", 0)  # OpenCascade's default, "Average"
    average = moved(step.export_step({"screw": converted.shape}, tmp_path / "average.step"))
    if int(OCP.__version__.split(".")[0]) >= 8:
        assert average > 5e-9  # the trap
    else:
        assert average <= 1e-12


@pytest.mark.corpus
def test_to_native_orders_a_seam_projected_anew_on_a_kept_surface() -> None:
    """A whole cone whose seam is a B-spline line (OpenCascade's trj2_io1-ug-214.stp, face 0): to_native makes the seam a
    line and projects both its pcurves anew on the cone it keeps; they came out swapped and the face invalid
    ("face 0 (now a cone): not valid"). Now the seams of kept surfaces are ordered as those of new ones: valid, its
    area and volume contribution as before (1e-13: the verification's own check is 1e-9)."""
    from rbcad.occ.convert import to_native as native

    (face,) = face_list(compound([s.shape for s in read_step(DATA / "trj2_io1_ug_cone_face.step").shapes]))
    before = integrals(face)
    result = native.to_native(face)
    assert result.report.curves_replaced == 1 and result.report.surfaces_replaced == 0 and is_valid(result.shape)
    after = integrals(result.shape)
    assert after[0] == pytest.approx(before[0], rel=1e-13) and after[1] == pytest.approx(before[1], rel=1e-13)


TURNED_PLANE = DATA / "trj7_c2-al-214.stp"


def test_to_native_turns_a_plane_in_a_right_handed_frame(tmp_path: Path) -> None:
    """§36: a B-spline face that is a plane with the normal opposite to the plane OpenCascade recognises: to_native
    gives it a right-handed plane of the opposite normal (a u-reversed one is left-handed, and the STEP file then held
    it turned, its volume contribution -7101.2 -> +7101.2 with exit 0); the file read back keeps the face's sign (1e-12)."""
    from OCP.BRep import BRep_Tool
    from OCP.Geom import Geom_Plane

    from rbcad.occ.convert import to_native as native
    from rbcad.occ.step import export_step, import_step

    shape = compound([s.shape for s in read_step(TURNED_PLANE).shapes])
    before = measures(shape).volume
    result = native.to_native(shape)
    (face,) = face_list(result.shape)
    plane = BRep_Tool.Surface_s(face)
    assert isinstance(plane, Geom_Plane) and plane.Position().Direct()
    back = compound([item.shape for item in import_step(export_step({"face": result.shape}, tmp_path / "plane.step"))])
    assert measures(back).volume == pytest.approx(before, rel=1e-12) and before < 0


@pytest.mark.corpus
def test_to_native_keeps_the_curves_that_left_a_kept_face_invalid(tmp_path: Path) -> None:
    """trj9_io1-tu-214.stp (OpenCascade's test data): a cylinder face keeps its surface, and the circles found for its
    edges left it not valid by BRepCheck; to_native refused the file ("face 0 (now a cylinder): not valid"). Now those
    edges keep their curves on the next attempt: valid, the other curves replaced, area and volume kept (1e-9), and so
    the file as typed (a fresh process, read back by OpenCascade)."""
    from rbcad.occ.convert import to_native as native

    source = DATA / "trj9_io1-tu-214.stp"
    shape = compound([s.shape for s in read_step(source).shapes])
    result = native.to_native(shape)
    report = result.report
    assert is_valid(result.shape) and report.valid_after and report.curves_replaced > 0
    assert report.volume_after == pytest.approx(report.volume_before, rel=1e-9)
    assert report.area_after == pytest.approx(report.area_before, rel=1e-9)
    back = _converted_as_typed(source, tmp_path / "native.step", "--to", "native")
    assert is_valid(back) and measures(back).volume == pytest.approx(report.volume_before, rel=1e-9)


@pytest.mark.corpus
def test_to_nurbs_keeps_a_projected_pcurve_on_its_copy_of_a_periodic_surface(tmp_path: Path) -> None:
    """pr1db.stp (OpenCascade's test data): four B-spline faces of period 2 in u, each over [1, 2], with an edge along
    u = 2, where the surface closes; projected anew, that edge's pcurve came back at u = 0 and the four faces were not
    valid (the file refused at degree 5). The pcurve now goes to the copy where the input's was: valid, the volume kept
    (1e-9), and so the file as typed (a fresh process, read back by OpenCascade). The file's own pcurves lie up to
    9.6e-3 mm off their edges: each face's area moves within what those gaps allow (§37; the shape's by 1.3e-8 of it),
    and OpenCascade's adaptive area moves by the same amount (to 1e-10 of it)."""
    from OCP.BRepGProp import BRepGProp
    from OCP.GProp import GProp_GProps

    from rbcad.occ.convert.pcurves import pcurve_gap_lengths
    from rbcad.occ.verify import gap_slacks

    def occ_area(of: Any) -> float:
        props = GProp_GProps()
        BRepGProp.SurfaceProperties_s(of, props, 1e-9)
        return float(props.Mass())

    source = DATA / "pr1db.stp"
    shape = compound([s.shape for s in read_step(source).shapes])
    before = measures(shape)
    area_slack, _ = gap_slacks(pcurve_gap_lengths(shape), shape, before)
    occ_before = occ_area(shape)
    result = nurbs.to_nurbs(shape, 5)
    assert all(is_valid(face) for face in face_list(result.shape)) and is_valid(result.shape)
    after = measures(result.shape)
    assert np.all(np.abs(after.areas - before.areas) <= 1e-9 * before.area + area_slack)
    assert after.volume == pytest.approx(before.volume, rel=1e-9)
    assert abs((occ_area(result.shape) - occ_before) - (after.area - before.area)) <= 1e-10 * before.area
    back = _converted_as_typed(source, tmp_path / "nurbs.step", "--to", "nurbs", "--degree", "5")
    assert is_valid(back) and measures(back).volume == pytest.approx(before.volume, rel=1e-9)


@pytest.mark.corpus
def test_to_nurbs_keeps_a_projected_pcurve_on_its_copy_of_a_kept_periodic_face(tmp_path: Path) -> None:
    """A KiCad model's revolution face (TDSON-8-1.step face 47) over u in [pi, 2 pi], kept at degree 5 (its meridian is
    of degree 6): its edge along u = 2 pi, converted, was projected onto u = 0 and the face was not valid (the model
    refused). Now valid, its area and volume kept (1e-9), and so as typed."""
    source = DATA / "tdson_8_1_revolution_face.step"
    shape = compound([s.shape for s in read_step(source).shapes])
    before = measures(shape)
    result = nurbs.to_nurbs(shape, 5)
    assert result.report.kept["faces"] == 1 and is_valid(result.shape)
    after = measures(result.shape)
    assert after.area == pytest.approx(before.area, rel=1e-9) and after.volume == pytest.approx(before.volume, rel=1e-9)
    assert is_valid(_converted_as_typed(source, tmp_path / "nurbs.step", "--to", "nurbs", "--degree", "5"))


@pytest.mark.corpus
@pytest.mark.parametrize("degree", [2, 3, 5, 8, 12])
def test_to_nurbs_maps_a_poles_pcurve_with_the_meridians_beside_it(tmp_path: Path, degree: int) -> None:
    """trj5_s1-in-214.stp face #1095 (OpenCascade's test data): a sphere face over the angles [-0.305, 4.712] from pole
    to pole, its degenerated pole edges running from u = 0. The face's new u parameters put its meridian at angle 0 at
    u = -1.03e-4 (degree 5), and the poles' pcurves kept at u = 0 left each wire open by that much in UV: not valid
    at every degree (2 to 12), the model refused. The poles' pcurves are now mapped like the meridians': valid at every
    degree, the area and volume kept (1e-9), and so as typed."""
    source = DATA / "trj5_s1_in_sphere_face.step"
    shape = compound([s.shape for s in read_step(source).shapes])
    before = measures(shape)
    result = nurbs.to_nurbs(shape, degree)
    assert result.report.exact_faces == 1 and is_valid(result.shape)
    after = measures(result.shape)
    assert after.area == pytest.approx(before.area, rel=1e-9) and after.volume == pytest.approx(before.volume, rel=1e-9)
    if degree == 5:
        assert is_valid(_converted_as_typed(source, tmp_path / "nurbs.step", "--to", "nurbs", "--degree", "5"))


@pytest.mark.corpus
@pytest.mark.parametrize("degree", [2, 3, 5, 8, 12])
def test_to_nurbs_puts_a_seam_projected_anew_on_the_inputs_copy_of_a_closed_surface(degree: int) -> None:
    """trj4_k1_geo-tu-214.stp face #611 (OpenCascade's test data): a whole turn of a torus over v in [7.33, 11.0] (past
    2 pi). Its seam, projected anew on the new surface (clamped, closed, not periodic, over u in [0, 2 pi]), came back
    at u = 2 pi and 4 pi, off the surface: not valid at degrees 2, 5 and 8, the model refused. The pair is now moved by
    the surface's range to the input's u = 0 and 2 pi: valid at every degree, area and volume kept (1e-9)."""
    shape = compound([s.shape for s in read_step(DATA / "trj4_k1_geo_torus_face.step").shapes])
    before = measures(shape)
    result = nurbs.to_nurbs(shape, degree)
    assert result.report.exact_faces == 1 and is_valid(result.shape)
    after = measures(result.shape)
    assert after.area == pytest.approx(before.area, rel=1e-9) and after.volume == pytest.approx(before.volume, rel=1e-9)


@pytest.mark.corpus
def test_a_face_past_its_periodic_surfaces_period_is_integrated_and_converted_over_its_own_parameters() -> None:
    """bug24595_281390.stp (OpenCascade's test data) face 11: a B-spline surface of period 1 in v, the face over v in
    [0.697, 1.080]. Its span-by-span area took the face's v > 1 at v = 1 (162.318 mm², 2.6 % below OpenCascade's
    166.643); to_nurbs clamped the surface to [0, 1] and the face came out not valid (the model refused). Now the area is
    OpenCascade's to 1e-5, and the converted face is valid with the same area (1e-12).  The face's pcurves, up to
    1.6e-2 mm off its edges, do not quite close, and over an open loop Green's theorem depends on where the inner
    integral starts: OpenCascade's 166.64296 (Eps 1e-12); rbcad's without closing the gaps 166.64287 with u inner,
    166.64405 with v inner (7.1e-6 apart); with the gaps closed 166.643918262656 both ways (3e-16)."""
    from OCP.BRepGProp import BRepGProp
    from OCP.GProp import GProp_GProps

    shape = compound([s.shape for s in read_step(DATA / "bug24595_periodic_face.step").shapes])
    props = GProp_GProps()
    BRepGProp.SurfaceProperties_s(shape, props, 1e-12)
    before = measures(shape)
    assert before.area == pytest.approx(props.Mass(), rel=1e-5)
    result = nurbs.to_nurbs(shape, 5)
    assert is_valid(result.shape) and measures(result.shape).area == pytest.approx(before.area, rel=1e-12)


def test_the_file_check_sees_a_face_whose_normal_the_file_turned(tmp_path: Path, monkeypatch: pytest.MonkeyPatch) -> None:
    """A turned plane keeps its boundary point for point; the file check compares the surface's normals too, so a file
    whose plane came back turned (to_native's old u-reversed plane, written right-handed) is refused: exit 2, the face
    named, nothing written."""
    from rbcad.cli.convert import convert_file
    from rbcad.occ.convert import native_surfaces as native

    monkeypatch.setattr(native, "_turned", lambda surface: surface.UReversed())
    out = tmp_path / "out.step"
    with pytest.raises(ConversionError, match=r"the file as written and read back: face #\d+: its volume -7101\.2\d* -> 7101\.2"):
        convert_file(str(TURNED_PLANE), str(out), "native", 8, 1e-9)
    assert not out.exists()


def _random_geom_surface(seed: int, pu: int, pv: int, inner_u: int, inner_v: int) -> Any:
    """A clamped rational ``Geom_BSplineSurface`` with random poles (in [-5, 5]^3), weights (0.3 .. 3) and knots."""
    from OCP.Geom import Geom_BSplineSurface
    from OCP.gp import gp_Pnt

    from rbcad.occ._compat import Array1OfInteger, Array1OfReal, Array2OfPnt, Array2OfReal

    rng = np.random.default_rng(seed)

    def knots(degree: int, inner: int) -> tuple[Any, Any, int]:
        values = np.r_[0.0, np.sort(rng.uniform(0.05, 0.95, inner)), 1.0]
        mults = [degree + 1, *rng.integers(1, degree + 1, inner).tolist(), degree + 1]
        array, counts = Array1OfReal(1, len(values)), Array1OfInteger(1, len(values))
        for k, (value, mult) in enumerate(zip(values, mults), start=1):
            array.SetValue(k, float(value))
            counts.SetValue(k, int(mult))
        return array, counts, sum(mults) - degree - 1

    (uk, um, nu), (vk, vm, nv) = knots(pu, inner_u), knots(pv, inner_v)
    poles, weights = Array2OfPnt(1, nu, 1, nv), Array2OfReal(1, nu, 1, nv)
    for i in range(1, nu + 1):
        for j in range(1, nv + 1):
            poles.SetValue(i, j, gp_Pnt(*rng.uniform(-5, 5, 3)))
            weights.SetValue(i, j, float(rng.uniform(0.3, 3.0)))
    return Geom_BSplineSurface(poles, weights, uk, vk, um, vm, pu, pv, False, False)


def _surface_arguments(degree: int, inner: int) -> dict[str, Any]:
    """Hypothesis strategies for :func:`_random_geom_surface`'s arguments: degrees up to ``degree``, up to ``inner``
    inner knots a direction."""
    return {
        "seed": st.integers(0, 2**32 - 1),
        "pu": st.integers(1, degree),
        "pv": st.integers(1, degree),
        "inner_u": st.integers(0, inner),
        "inner_v": st.integers(0, inner),
    }


@given(**_surface_arguments(12, 3))
@example(seed=99, pu=8, pv=6, inner_u=3, inner_v=3)  # the reference's parameter rounding at |S_u| ~ 8000
@settings(max_examples=examples(40), deadline=None)
def test_partial_spans_as_bezier_pieces_are_the_patch_point_by_point(seed: int, pu: int, pv: int, inner_u: int, inner_v: int) -> None:
    """The inner integral's last, partial knot span: each row's Bézier piece cut by de Casteljau and evaluated at the
    fixed Gauss nodes is the surface evaluated point by point by its B-spline basis functions (the NURBS Book's
    recurrences), by other arithmetic: the same points to 256 ulps of the net's size (5), plus what the reference's
    own parameters cost it — it evaluates at :math:`s_k + t_m (u_k - s_k)` rounded to a double (a product and a sum: up to
    two half ulps of :math:`u` off), so its point is off by :math:`|S_u|` times that (measured: seed 99, degrees 8 x 6, a span of
    width 0.005 between knots of multiplicity 8, :math:`|S_u| \approx 8000`: the reference 1855 ulps off the exact
    point at the exact parameter, de Casteljau 2) — and the same scaled normals to 1e-12 of their largest (measured on
    400 random rational patches up to degree 12, weights 0.3..3: 57 ulps and 1.3e-14 elsewhere; a wrong span,
    fraction or node is 1e-3 off or more)."""
    from OCP.gp import gp_Pnt, gp_Vec

    from rbcad.occ import integrands as integrals

    surface = _random_geom_surface(seed, pu, pv, inner_u, inner_v)
    patch = integrals.Patch(surface, None)
    assert patch.bezier_spans() is not None
    rng = np.random.default_rng(seed)
    u, v = rng.uniform(0, 1, 64), rng.uniform(0, 1, 64)
    u[:3] = [0.0, 1.0, patch.uknots[len(patch.uknots) // 2]]  # the ends and a knot: empty and whole rows
    index = np.clip(np.searchsorted(patch.uknots[1:], u, side="left"), 0, len(patch.uknots) - 2)
    start = patch.uknots[index]
    point, normal = patch.partial_rows(index, start, u, v)
    expected_point, expected_normal = integrals._partial_rows(patch, start, u, v)
    assert np.all(np.isfinite(normal))
    parameters = start[:, None] + (u - start)[:, None] * integrals._UNIT_NODES[None, :]  # the reference's, rounded
    slope = np.empty(parameters.shape)
    at, du, dv = gp_Pnt(), gp_Vec(), gp_Vec()
    for (k, m), parameter in np.ndenumerate(parameters):
        surface.D1(float(parameter), float(v[k]), at, du, dv)
        slope[k, m] = du.Magnitude()
    rounding = slope * 0.5 * np.spacing(np.abs(parameters))  # half an ulp of the reference's parameter, twice
    assert np.all(np.abs(point - expected_point).max(axis=2) <= 256 * EPS * 5 + 2 * rounding)
    assert np.max(np.abs(normal - expected_normal)) <= 1e-12 * max(np.max(np.abs(expected_normal)), 1e-300)


def test_measurements_hold_blas_to_one_thread_and_give_the_caller_back_its_own() -> None:
    """rbcad's integrals multiply thousands of small matrices, which OpenBLAS's threads make slower (rbcad/_threads.py):
    the conversions and measurements run on one BLAS thread, and the caller's setting is back afterwards."""
    from threadpoolctl import threadpool_info, threadpool_limits

    from rbcad._threads import one_blas_thread
    from rbcad.occ.convert.to_native import to_native

    def blas_threads() -> list[int]:
        return [info["num_threads"] for info in threadpool_info() if info["user_api"] == "blas"]

    seen: list[list[int]] = []
    probe = one_blas_thread(lambda: seen.append(blas_threads()))
    with threadpool_limits(limits=2, user_api="blas"):
        before = blas_threads()
        probe()
        after = blas_threads()
    assert before and seen == [[1] * len(before)] and after == before == [2] * len(before)
    for entry in (measures, integrals, nurbs.to_nurbs, to_native):
        assert hasattr(entry, "__wrapped__"), entry


@given(
    origin=st.tuples(st.floats(-3, 3), st.floats(-3, 3)),
    angle=st.floats(0, 2 * math.pi),
    first=st.floats(-2, 0),
    length=st.floats(0.1, 4),
    u_lines=st.lists(st.floats(-4, 4), max_size=5, unique=True),
    v_lines=st.lists(st.floats(-4, 4), max_size=5, unique=True),
)
@settings(max_examples=examples(60), deadline=None)
def test_a_straight_pcurve_is_cut_where_the_sampled_search_cuts_it(
    origin: tuple[float, float], angle: float, first: float, length: float, u_lines: list[float], v_lines: list[float]
) -> None:
    """A straight pcurve's pieces in closed form, :math:`t = (c - P_k)/D_k`, are those :func:`smooth_pieces` finds by
    sampling and refining to the last bit: the same number, the ends equal to the rounding of a root (pieces shorter
    than 1e-12 are the search's and may be missing from one of them).

    Tolerance: the search compares the rounded coordinate :math:`P_k + tD_k` with :math:`c`, which is off by a few
    ulps of the larger of :math:`|c|`, :math:`|P_k|` and :math:`|t|`; divided by the slope :math:`|D_k|` that is the
    uncertainty of the root in :math:`t` (8 ulps of t measured at a slope of 0.156), 4 ulps of it allowed, plus 4 ulps
    of the range."""
    from rbcad.occ import integrals, pcurve_pieces

    point, direction = np.array(origin), np.array([math.cos(angle), math.sin(angle)])
    last = first + length
    closed_form = integrals._line_pieces(point, direction, first, last, np.array(u_lines), np.array(v_lines))
    sampled = pcurve_pieces.smooth_pieces(
        lambda ts: point[None, :] + np.asarray(ts)[:, None] * direction[None, :], first, last, u_lines, v_lines
    )
    if any(b - a < 1e-12 for a, b in closed_form + sampled):
        return
    assert len(closed_form) == len(sampled)
    reach = max(abs(first), abs(last), 1.0)
    coordinates = max([abs(c) for c in (*u_lines, *v_lines, *origin)] + [1.0])
    slopes = [abs(float(direction[k])) for k, lines in ((0, u_lines), (1, v_lines)) if lines and direction[k] != 0]  # 0: never crossed
    allowed = 4 * EPS * (reach + (coordinates + reach) / min(slopes, default=1.0))
    assert np.max(np.abs(np.array(closed_form) - np.array(sampled))) <= allowed


@given(
    seed=st.integers(0, 2**32 - 1),
    u_lines=st.lists(st.floats(-4, 4), max_size=6, unique=True),
    v_lines=st.lists(st.floats(-4, 4), max_size=6, unique=True),
)
@settings(max_examples=examples(40), deadline=None)
@example(seed=1_288_358_058, u_lines=[], v_lines=[])  # the box of the poles as read back, not widened, left out the first point
def test_a_pcurve_s_pole_box_leaves_out_only_lines_it_cannot_cross(seed: int, u_lines: list[float], v_lines: list[float]) -> None:
    """:meth:`NumpyPcurve.box` holds the curve (OpenCascade's points of a random rational B-spline, weights 0.3..2,
    inside the poles' box, the convex hull property, widened by 64 ulps: the first point is the first pole, read back
    from its weighted row 1 ulp off; none for a range past the domain, where OpenCascade extends the end spans), and :func:`smooth_pieces` given it cuts the curve exactly where
    it cuts it without (the lines it leaves out are never crossed, nor sampled on): the same pieces, bit for bit."""
    from rbcad.occ.pcurve_pieces import NumpyPcurve, smooth_pieces

    rng = np.random.default_rng(seed)
    curve = NumpyPcurve(random_rational_pcurve(rng))
    box = curve.box(0.0, 2.0)
    assert box is not None and curve.box(-0.1, 2.0) is None and curve.box(0.0, 2.1) is None  # past the domain: none
    points = np.array([curve.pcurve.Value(float(t)).Coord() for t in np.linspace(0.0, 2.0, 201)])
    assert np.all((points[:, 0] >= box[0]) & (points[:, 0] <= box[1]) & (points[:, 1] >= box[2]) & (points[:, 1] <= box[3]))
    first, last = sorted(rng.uniform(0.0, 2.0, 2))
    box = curve.box(float(first), float(last))
    knots_inside = [0.7] if first < 0.7 < last else []
    assert smooth_pieces(curve.values, first, last, u_lines, v_lines, knots_inside, box) == smooth_pieces(
        curve.values, first, last, u_lines, v_lines, knots_inside
    )


def _elliptic_solids(a: float, b: float, height: float) -> dict[str, tuple[Any, float, float]]:
    """An elliptic cylinder (an extruded ellipse: ``Geom_SurfaceOfLinearExtrusion``) and a prolate spheroid (a half
    ellipse revolved about its major axis: ``Geom_SurfaceOfRevolution``), each with its closed-form volume and area
    (the ellipse's perimeter :math:`4 a E(e)` by mpmath, 30 digits)."""
    import mpmath
    from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeEdge, BRepBuilderAPI_MakeFace, BRepBuilderAPI_MakeWire
    from OCP.BRepPrimAPI import BRepPrimAPI_MakePrism, BRepPrimAPI_MakeRevol
    from OCP.GC import GC_MakeArcOfEllipse
    from OCP.gp import gp_Ax1, gp_Ax2, gp_Dir, gp_Elips, gp_Pnt, gp_Vec

    mpmath.mp.dps = 30
    e2 = 1 - (b / a) ** 2
    perimeter = float(4 * a * mpmath.ellipe(e2))
    ellipse = gp_Elips(gp_Ax2(gp_Pnt(0.5, -1, 2), gp_Dir(0, 0, 1), gp_Dir(1, 0, 0)), a, b)
    face = BRepBuilderAPI_MakeFace(BRepBuilderAPI_MakeWire(BRepBuilderAPI_MakeEdge(ellipse).Edge()).Wire()).Face()
    cylinder = BRepPrimAPI_MakePrism(face, gp_Vec(0, 0, height)).Shape()
    half = GC_MakeArcOfEllipse(ellipse, 0.0, math.pi, True).Value()
    axis = gp_Ax1(gp_Pnt(0.5, -1, 2), gp_Dir(1, 0, 0))
    rim = BRepBuilderAPI_MakeEdge(half).Edge()
    chord = BRepBuilderAPI_MakeEdge(gp_Pnt(0.5 - a, -1, 2), gp_Pnt(0.5 + a, -1, 2)).Edge()
    section = BRepBuilderAPI_MakeFace(BRepBuilderAPI_MakeWire(rim, chord).Wire()).Face()
    spheroid = BRepPrimAPI_MakeRevol(section, axis, 2 * math.pi).Shape()
    e = math.sqrt(e2)
    return {
        "elliptic cylinder": (cylinder, math.pi * a * b * height, 2 * math.pi * a * b + perimeter * height),
        "spheroid": (spheroid, 4 / 3 * math.pi * a * b * b, 2 * math.pi * b * b + 2 * math.pi * a * b * math.asin(e) / e),
    }


@pytest.mark.parametrize("ratio", [0.45, 0.1, 0.02])
@pytest.mark.parametrize("name", ["elliptic cylinder", "spheroid"])
def test_swept_ellipses_are_integrated_to_the_closed_form(name: str, ratio: float) -> None:
    """Extrusions and revolutions of an ellipse: the swept curve's range cut in quarter turns and, the more eccentric
    the ellipse, in shorter pieces (the arc-length integrand's complex zeros lie asinh(b / sqrt(a^2 - b^2)) from the
    real axis), so that 24 Gauss nodes a piece reach the closed form to 1e-14 (a whole turn in one piece was 6.8e-6
    off the area at b/a = 0.45: trj5_k1-ug-214.stp's extruded ellipse, refused at every degree)."""
    from OCP.BRep import BRep_Tool
    from OCP.Geom import Geom_SurfaceOfLinearExtrusion, Geom_SurfaceOfRevolution

    shape, volume, area = _elliptic_solids(12.7, 12.7 * ratio, 2.54)[name]
    kinds = {type(BRep_Tool.Surface_s(face)) for face in face_list(shape)}
    assert kinds & {Geom_SurfaceOfLinearExtrusion, Geom_SurfaceOfRevolution}, kinds
    got_area, got_volume = integrals(shape)
    assert got_volume == pytest.approx(volume, rel=1e-14) and got_area == pytest.approx(area, rel=1e-14)


@pytest.mark.corpus
def test_an_extruded_ellipse_of_opencascade_test_data_converts_with_its_closed_form_area() -> None:
    """trj5_k1-ug-214.stp (tests/data/README.md): refused at every degree while its elliptic cylinder (semi-axes 12.7
    and 5.715 mm, a whole turn) was integrated in one piece.  That face converted at degrees 2, 5 and 12: its area
    before and after is the closed form 4 a E(e) h to 1e-14 (measured: 2.2e-16 before, at most 1.9e-15 after).  (The
    whole file converts on OCP 8.0 at every degree; on 7.9 it is refused at most degrees, a cone face not valid in its
    shell by BRepCheck, though valid alone.)"""
    import mpmath
    from OCP.BRep import BRep_Tool
    from OCP.BRepTools import BRepTools
    from OCP.Geom import Geom_RectangularTrimmedSurface, Geom_SurfaceOfLinearExtrusion

    shape = compound([s.shape for s in read_step(DATA / "trj5_k1-ug-214.stp").shapes])
    mpmath.mp.dps = 30
    whole_turns = []
    for k, face in enumerate(face_list(shape)):
        surface = _basis(BRep_Tool.Surface_s(face))
        u0, u1, v0, v1 = BRepTools.UVBounds_s(face)
        if isinstance(surface, Geom_SurfaceOfLinearExtrusion) and u1 - u0 == pytest.approx(2 * math.pi, rel=1e-15):
            a, b = surface.BasisCurve().MajorRadius(), surface.BasisCurve().MinorRadius()
            whole_turns.append((k, float(4 * a * mpmath.ellipe(1 - (b / a) ** 2)) * (v1 - v0)))
    assert whole_turns
    for k, exact in whole_turns:
        face = face_list(shape)[k]
        assert FaceIntegrals()(face)[0] == pytest.approx(exact, rel=1e-14)
        for degree in (2, 5, 12):
            result = nurbs.to_nurbs(face, degree=degree)
            assert result.report.valid_after and result.report.area_after == pytest.approx(exact, rel=1e-14)
            converted = BRep_Tool.Surface_s(face_list(result.shape)[0])
            assert not isinstance(converted, Geom_RectangularTrimmedSurface | Geom_SurfaceOfLinearExtrusion)


def _basis(surface: Any) -> Any:
    from OCP.Geom import Geom_RectangularTrimmedSurface

    while isinstance(surface, Geom_RectangularTrimmedSurface):
        surface = surface.BasisSurface()
    return surface


@pytest.mark.parametrize("degree", [2, 3, 5, 8])
@pytest.mark.parametrize("ratio", [0.1, 0.02])
@pytest.mark.parametrize("name", ["elliptic cylinder", "spheroid"])
def test_eccentric_ellipses_converted_to_nurbs_are_integrated_to_the_closed_form(name: str, ratio: float, degree: int) -> None:
    """A rational B-spline ellipse of axis ratio b/a in a few spans has an arc-length integrand with complex zeros about
    b/a from the real axis: 24 Gauss nodes a knot span were 3.5e-6 (b/a = 0.1, degree 5) and 1.7e-4 (0.02) off the
    elliptic cylinder's area, and the exact conversion was refused.  The integrator cuts such spans in halves until
    the halves agree (integrals.refined_cuts); the converted solid's area and volume are the closed forms to 1e-14
    (measured: at most 3.8e-15, about 17 ulps, over these 16 cases)."""
    shape, volume, area = _elliptic_solids(12.7, 12.7 * ratio, 2.54)[name]
    result = nurbs.to_nurbs(shape, degree=degree)
    assert result.report.valid_after
    got_area, got_volume = integrals(result.shape)
    assert got_area == pytest.approx(area, rel=1e-14) and got_volume == pytest.approx(volume, rel=1e-14)


def test_a_slack_per_face_admits_that_face_only() -> None:
    """verify's slacks, one per face: a face's change within its own slack passes, the same change on a face without
    slack is named; the total is allowed the sum; a slack array of the wrong length is a one-line error."""
    from rbcad.errors import ParameterRangeError
    from rbcad.occ.verify import Measures

    part = _box_with_hole()
    before = measures(part)
    faces = len(before.areas)
    moved = before.areas.copy()
    moved[2] += 1e-6 * before.area
    after = Measures(moved, before.volumes, before.valid)
    slack = np.zeros(faces)
    slack[2] = 2e-6 * before.area
    assert verify(before, part, area_slack=slack, got=after) is after
    slack[2], slack[3] = 0.0, 2e-6 * before.area
    with pytest.raises(ConversionError, match="face 2: its area") as raised:
        verify(before, part, area_slack=slack, got=after)
    assert raised.value.face == 2
    with pytest.raises(ParameterRangeError, match=f"area_slack must be a finite number >= 0 or {faces} of them"):
        verify(before, part, area_slack=np.zeros(faces + 1), got=after)


@pytest.mark.corpus
def test_a_quarter_disc_whose_pcurve_lies_off_its_circle_converts_within_its_own_gap() -> None:
    """bm2_pe_t4-B.stp (tests/data/README.md): face #68, a quarter disc of r = 500 mm bounded by a cubic pcurve off its
    circle, measures 3.1e-8 above pi r^2 / 4 from that pcurve; converted, its pcurve rebuilt on the circle, it is
    pi r^2 / 4 to 1e-14.  The file was refused for that change (2.4e-9 of the shape's area); each face is now allowed
    the gap of its own pcurves times their length, before and after, and nothing else: checked against the input
    without that slack, the same result is refused naming the face."""
    from rbcad.occ.verify import measures as measured

    shape = compound([s.shape for s in read_step(DATA / "bm2_pe_t4-B.stp").shapes])
    before = measured(shape)
    result = nurbs.to_nurbs(shape, degree=5)
    assert result.report.valid_after
    quarter = math.pi * 500.0**2 / 4
    k = int(np.argmax(np.abs(known(result.measures).areas - before.areas)))  # the face that moved most
    assert before.areas[k] == pytest.approx(quarter * (1 + 3.1e-8), rel=1e-9)
    assert known(result.measures).areas[k] == pytest.approx(quarter, rel=1e-14)
    with pytest.raises(ConversionError, match=f"face {k}: its area"):
        verify(before, result.shape)


@pytest.mark.corpus
@pytest.mark.cli
@pytest.mark.parametrize("target", [["--to", "nurbs", "--degree", "5"], ["--to", "native"]])
def test_the_quarter_disc_file_converts_as_typed(tmp_path: Path, target: list[str]) -> None:
    """bm2_pe_t4-B.stp as a user types the command (a fresh process, default options), both ways: exit 0 (both were
    refused, the disc's area 2.4e-9 of the shape's off its pcurve's, in memory for nurbs and in the file read back for
    native, where OpenCascade's reader rebuilds that pcurve); the file read back valid, its volume the input's to 1e-12
    and its area within the pcurve's own 6.1e-3 mm² (2.4e-9 of the total)."""
    out = tmp_path / "out.step"
    command = [sys.executable, "-m", "rbcad.cli", "convert", str(DATA / "bm2_pe_t4-B.stp"), str(out), *target, "--json"]
    done = subprocess.run(command, capture_output=True, text=True, timeout=600)
    assert done.returncode == 0, done.stderr
    report = json.loads(done.stdout)
    assert report["file"]["valid"] and report["file"]["faces"] == 9
    assert report["file"]["volume"] == pytest.approx(report["volume_before"], rel=1e-12)
    assert report["file"]["area"] == pytest.approx(report["area_before"], rel=3e-9)
    back = compound([s.shape for s in read_step(out).shapes])
    assert is_valid(back) and integrals(back)[1] == pytest.approx(report["volume_before"], rel=1e-12)


def test_pcurve_gaps_excuse_at_most_a_millionth_of_the_shape_per_face() -> None:
    """gap_slacks: a face's slack is its pcurves' gaps times their lengths (its volume's that times max |z|), but never
    above GAP_SLACK_LIMIT of the input's area and volume scale (a file whose edges lie 3.7 mm off its faces,
    bm2_ec_exhaust-A.stp, would otherwise pass a volume 3.4e-3 off)."""
    from rbcad.occ.convert.pcurves import pcurve_gap_lengths
    from rbcad.occ.verify import GAP_SLACK_LIMIT, gap_slacks

    part = _box_with_hole()
    before = measures(part)
    gaps = pcurve_gap_lengths(part)
    assert gaps.shape == before.areas.shape and float(np.max(gaps)) < 1e-9 * before.area  # a consistent solid: ~0
    huge = np.full(len(gaps), before.area)
    area, volume = gap_slacks(huge, part, before)
    assert np.all(area == GAP_SLACK_LIMIT * before.area) and np.all(volume == GAP_SLACK_LIMIT * before.volume_scale)
    small = np.linspace(0.0, 1e-9, len(gaps)) * before.area
    area, volume = gap_slacks(small, part, before)
    assert np.array_equal(area, small) and np.all(volume >= 0)


def _dense_pcurve_distance(edge: Any, face: Any, samples: int = 2001) -> float:
    """The largest distance between ``edge``'s 3-D curve and its pcurve on ``face`` at ``samples`` parameters (Python,
    point by point: independent of BRepLib_ValidateEdge)."""
    from OCP.BRep import BRep_Tool

    curve, pcurve, surface = BRep_Tool.Curve_s(edge, 0.0, 0.0), BRep_Tool.CurveOnSurface_s(edge, face, 0.0, 0.0), BRep_Tool.Surface_s(face)
    first, last = BRep_Tool.Range_s(edge)
    worst = 0.0
    for t in np.linspace(first, last, samples):
        uv = pcurve.Value(float(t))
        worst = max(worst, surface.Value(uv.X(), uv.Y()).Distance(curve.Value(float(t))))
    return worst


@pytest.mark.corpus
def test_trap_brepcheck_samples_a_pcurve_at_23_points_only() -> None:
    """docs/opencascade.md §37: trj3_s1-md-214.stp (tests/data/README.md) face #108, a sphere (r = 60 mm) with a hole,
    whose circle of r = 19 mm has a cubic pcurve of 22 spans that meets it at BRepCheck's 23 evenly spaced points
    (2.2e-13 mm) and lies 3.2e-3 mm off between them, 3e4 times the edge's tolerance (1e-7 mm): BRepCheck_Analyzer
    calls the shape valid.  rbcad measures an input's gaps 8 times a knot span (rbcad.occ.convert.pcurves.pcurve_gap_lengths), and
    the conversion, whose pcurve follows the circle (dense: within 1e-9 mm), moves that face's area by 2e-7 of it
    (4.3e-3 mm²), within that gap times the circle's length: converted, not refused (OCP 8.0; on 7.9 the file is
    refused, another face not valid)."""
    import OCP
    from OCP.BRep import BRep_Tool
    from OCP.BRepCheck import BRepCheck_Analyzer
    from OCP.TopAbs import TopAbs_EDGE
    from OCP.TopExp import TopExp_Explorer

    from rbcad.occ._compat import topods_edge
    from rbcad.occ.convert.pcurves import pcurve_deviation, pcurve_gap_lengths
    from rbcad.occ.measure import occ_length

    shape = compound([s.shape for s in read_step(DATA / "trj3_s1-md-214.stp").shapes])
    face = face_list(shape)[3]
    edges, explorer = [], TopExp_Explorer(face, TopAbs_EDGE)
    while explorer.More():
        edges.append(topods_edge(explorer.Current()))
        explorer.Next()
    circle = edges[-1]  # the hole's whole circle
    assert BRepCheck_Analyzer(shape).IsValid() and BRep_Tool.Tolerance_s(circle) == 1e-7
    assert pcurve_deviation(circle, face) < 1e-12  # the trap: BRepCheck's 23 points
    dense = _dense_pcurve_distance(circle, face)
    assert dense > 3e-3 > 1e4 * BRep_Tool.Tolerance_s(circle)
    assert pcurve_gap_lengths(shape)[3] >= 0.9 * dense * occ_length(circle)  # rbcad's own measure sees it
    if int(OCP.__version__.split(".")[0]) < 8:  # OCP 7.9: another face comes out invalid; refused, naming it
        with pytest.raises(ConversionError, match="not valid"):
            nurbs.to_nurbs(shape, degree=5)
        return
    result = nurbs.to_nurbs(shape, degree=5)
    converted = face_list(result.shape)[3]
    converted_edges, explorer = [], TopExp_Explorer(converted, TopAbs_EDGE)
    while explorer.More():
        converted_edges.append(topods_edge(explorer.Current()))
        explorer.Next()
    assert _dense_pcurve_distance(converted_edges[-1], converted) < 1e-9
    change = abs(known(result.measures).areas[3] - measures(shape).areas[3])
    assert 1e-7 * known(result.measures).areas[3] < change < dense * occ_length(circle)


@pytest.mark.parametrize("inserted", ["u", "v"])
def test_a_face_past_its_b_spline_surfaces_domain_is_integrated_on_the_surface_continued(inserted: str) -> None:
    """A planar B-spline square (10 x 10 mm at z = 5, degree 3, one knot inserted in u or in v, so that the inner
    integral runs along either direction) whose face's pcurves run d = 1e-3 past the surface's domain on all four
    sides: the span-by-span integrals are those of the face on the surface continued past its domain, as OpenCascade
    evaluates a B-spline there, area :math:`100 (1 + 2d)^2` and volume contribution :math:`5` times that, to 1e-14
    (measured 1.4e-16).  They clamped the inner parameter to the domain and held the outer one at its end: 100.2 and
    501.0, and another value with the knot in the other direction — so an exact degree elevation (whose knots changed
    the direction) moved a corpus face's area by 1.6e-5 (trj3_s1-ct-203.stp, below)."""
    from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeFace

    from rbcad.occ.geom import surface_geom
    from rbcad.occ.integrals import face_integrals

    net = np.array([[(10.0 * i, 10.0 * j, 5.0, 1.0) for j in range(2)] for i in range(2)])
    surface = surface_geom(net, np.array([0.0, 0.0, 1.0, 1.0]), np.array([0.0, 0.0, 1.0, 1.0]), 1, 1)
    surface.IncreaseDegree(3, 3)
    if inserted == "u":
        surface.InsertUKnot(0.3, 1, 0.0, True)
    else:
        surface.InsertVKnot(0.3, 1, 0.0, True)
    d = 1e-3
    face = BRepBuilderAPI_MakeFace(surface, -d, 1 + d, -d, 1 + d, 1e-7).Face()
    area, volume = face_integrals(face)
    assert area == pytest.approx(100 * (1 + 2 * d) ** 2, rel=1e-14)
    assert volume == pytest.approx(500 * (1 + 2 * d) ** 2, rel=1e-14)


@pytest.mark.corpus
@pytest.mark.parametrize("degree", [6, 8])
def test_an_exact_degree_elevation_keeps_a_face_whose_pcurves_run_past_its_domain(degree: int) -> None:
    """tests/data/trj3_s1_ct_overshooting_face.step: a degree 5 x 6 B-spline face of trj3_s1-ct-203.stp (OpenCascade's
    test data) whose pcurves run up to 8.8e-5 past its surface's u domain.  Raised exactly to degree 6 or 8 (a v knot
    inserted to balance the spans), the integrals' inner direction changed from v to u and the span-by-span area
    moved by 1.2e-5 (refused, and so was the whole file at degrees 3, 5 and 8); now the same to 1e-13."""
    path = Path(__file__).resolve().parent / "data" / "trj3_s1_ct_overshooting_face.step"
    shape = compound([s.shape for s in read_step(path).shapes])
    result = nurbs.to_nurbs(shape, degree)
    assert result.report.exact_faces == 1
    np.testing.assert_allclose(measures(result.shape).areas, measures(shape).areas, rtol=1e-13)


def _extrusion_area_by_green(face: Any) -> float:
    r"""The area of a face on an extrusion of an ellipse by Green's theorem, independently of rbcad's integrator:
    :math:`\oint s(u)\,dv` with :math:`s` the ellipse's arc length (an incomplete elliptic integral of the second
    kind, SciPy's ``ellipeinc``) and SciPy's adaptive quadrature over
    each pcurve in the wire's order (``BRepTools_WireExplorer``), each pcurve's end joined to the next one's start
    by a straight segment of the parameter plane."""
    from OCP.BRep import BRep_Tool
    from OCP.BRepAdaptor import BRepAdaptor_Curve2d
    from OCP.BRepTools import BRepTools, BRepTools_WireExplorer
    from OCP.gp import gp_Pnt2d, gp_Vec2d
    from OCP.TopAbs import TopAbs_REVERSED
    from scipy.integrate import quad
    from scipy.special import ellipeinc

    ellipse = BRep_Tool.Surface_s(face).BasisCurve()
    a, b = ellipse.MajorRadius(), ellipse.MinorRadius()

    def arc(u: float) -> float:  # |C'(t)|^2 = a^2 (1 - m sin^2(t - pi/2)), m = 1 - b^2/a^2: an incomplete elliptic integral
        return float(a * ellipeinc(u - 0.5 * math.pi, 1.0 - (b / a) ** 2))

    total, ends = 0.0, []
    explorer = BRepTools_WireExplorer(BRepTools.OuterWire_s(face), face)
    while explorer.More():
        curve = BRepAdaptor_Curve2d(explorer.Current(), face)
        reversed_ = explorer.Current().Orientation() == TopAbs_REVERSED
        first, last = curve.FirstParameter(), curve.LastParameter()

        def along(t: float, curve: Any = curve) -> float:
            point, tangent = gp_Pnt2d(), gp_Vec2d()
            curve.D1(t, point, tangent)
            return arc(point.X()) * tangent.Y()

        total += (-1.0 if reversed_ else 1.0) * quad(along, first, last, epsabs=1e-12, epsrel=1e-12, limit=400)[0]
        p, q = curve.Value(first), curve.Value(last)
        ends.append(((q if reversed_ else p).Coord(), (p if reversed_ else q).Coord()))
        explorer.Next()
    for (_, end), (start, _) in zip(ends, ends[1:] + ends[:1]):

        def across(t: float, end: Any = end, start: Any = start) -> float:
            return arc(end[0] + t * (start[0] - end[0])) * (start[1] - end[1])

        total += quad(across, 0.0, 1.0, epsabs=1e-14)[0]
    return abs(total)


@pytest.mark.corpus
def test_a_face_whose_pcurves_end_short_of_each_other_has_one_area_whatever_its_parametrization() -> None:
    """tests/data/trj4_k1_top_md_extruded_ellipse_face.brep (face #911 of trj4_k1_top-md-203.stp): pcurves that end
    up to 4.5e-4 short of the next in v, within the edges' tolerance.  Green's theorem over the open boundary gave
    286.540 mm² on the extrusion and 286.478 on the same face as an exact B-spline of degree 3 or 5 (another origin
    of u), so the file was refused at those degrees; with each gap closed by a straight segment, the same area at
    every degree, and the one an independent quadrature gives (1e-12: SciPy's adaptive quadrature is asked for 1e-12
    of each piece)."""
    from OCP.BRep import BRep_Builder
    from OCP.BRepTools import BRepTools
    from OCP.TopoDS import TopoDS_Shape

    shape = TopoDS_Shape()
    BRepTools.Read_s(shape, str(DATA / "trj4_k1_top_md_extruded_ellipse_face.brep"), BRep_Builder())
    (face,) = face_list(shape)
    area = integrals(face)[0]
    assert area == pytest.approx(_extrusion_area_by_green(face), rel=1e-12)
    for degree in (3, 5, 8):
        result = nurbs.to_nurbs(shape, degree)
        assert result.report.exact_faces == 1
        assert integrals(result.shape)[0] == pytest.approx(area, rel=1e-12)


def _square_with_a_short_pcurve(x_direction: tuple[float, float, float], short: float) -> Any:
    """A valid 10 x 10 mm square on the plane z = 0 whose parameter axis u runs along ``x_direction``, its right edge's
    pcurve starting ``short`` mm along the edge past the corner (the edge's tolerance 2 x ``short`` covers it)."""
    from OCP.BRep import BRep_Builder, BRep_Tool
    from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeEdge, BRepBuilderAPI_MakeFace, BRepBuilderAPI_MakeWire
    from OCP.Geom import Geom_Plane
    from OCP.Geom2d import Geom2d_BSplineCurve
    from OCP.gp import gp_Ax3, gp_Dir, gp_Pnt, gp_Pnt2d
    from OCP.TopAbs import TopAbs_EDGE
    from OCP.TopExp import TopExp_Explorer

    from rbcad.occ._compat import Array1OfInteger, Array1OfPnt2d, Array1OfReal, topods_edge

    plane = Geom_Plane(gp_Ax3(gp_Pnt(0, 0, 0), gp_Dir(0, 0, 1), gp_Dir(*x_direction)))
    corners = [gp_Pnt(0, 0, 0), gp_Pnt(10, 0, 0), gp_Pnt(10, 10, 0), gp_Pnt(0, 10, 0)]
    edges = [BRepBuilderAPI_MakeEdge(corners[i], corners[(i + 1) % 4]).Edge() for i in range(4)]
    face = BRepBuilderAPI_MakeFace(plane, BRepBuilderAPI_MakeWire(*edges).Wire()).Face()
    explorer = TopExp_Explorer(face, TopAbs_EDGE)
    explorer.Next()
    right = topods_edge(explorer.Current())
    first, last = BRep_Tool.Range_s(right, face)
    pcurve = BRep_Tool.CurveOnSurface_s(right, face, 0.0, 0.0)
    a, b = pcurve.Value(first), pcurve.Value(last)
    poles = Array1OfPnt2d(1, 2)
    poles.SetValue(1, gp_Pnt2d(a.X() + short * (b.X() - a.X()) / 10, a.Y() + short * (b.Y() - a.Y()) / 10))
    poles.SetValue(2, b)
    knots, multiplicities = Array1OfReal(1, 2), Array1OfInteger(1, 2)
    for i, knot in ((1, first), (2, last)):
        knots.SetValue(i, knot)
        multiplicities.SetValue(i, 2)
    BRep_Builder().UpdateEdge(right, Geom2d_BSplineCurve(poles, knots, multiplicities, 1), face, 2 * short)
    return face


def test_trap_brepgprop_area_of_a_face_whose_pcurves_do_not_meet_depends_on_its_parametrization() -> None:
    """§46: the same valid square (100 mm²), its right pcurve starting 1e-3 mm short of the corner: BRepGProp gives
    99.99 when the plane's u runs along x (the gap, along v at u = 10, left out of the inner integral from the face's
    first u) and 100 when u runs along y (the gap along u: dv = 0); rbcad closes the gap, 100 both ways (1e-14)."""
    from OCP.BRepGProp import BRepGProp
    from OCP.GProp import GProp_GProps

    occ = []
    for x_direction in ((1.0, 0.0, 0.0), (0.0, 1.0, 0.0)):
        face = _square_with_a_short_pcurve(x_direction, 1e-3)
        assert is_valid(face)
        props = GProp_GProps()
        BRepGProp.SurfaceProperties_s(face, props, 1e-12)
        occ.append(props.Mass())
        assert integrals(face)[0] == pytest.approx(100.0, rel=1e-14)
    assert occ == [pytest.approx(100.0 - 10 * 1e-3, rel=1e-12), pytest.approx(100.0, rel=1e-12)]


def _translational_geom_surface(seed: int, pu: int, pv: int, inner_u: int, inner_v: int, along_v: bool) -> Any:
    """A clamped rational ``Geom_BSplineSurface`` of random knots whose rows of poles along :math:`v` (``along_v``)
    or :math:`u` are translates of a random rational curve (poles in [-5, 5]^3, weights 0.3 .. 3) by increasing
    random offsets along a random direction."""
    from OCP.gp import gp_Pnt

    surface = _random_geom_surface(seed, pu, pv, inner_u, inner_v)
    rng = np.random.default_rng(seed + 7)
    rows, columns = (surface.NbUPoles(), surface.NbVPoles()) if along_v else (surface.NbVPoles(), surface.NbUPoles())
    curve, weights = rng.uniform(-5, 5, (rows, 3)), rng.uniform(0.3, 3.0, rows)
    offsets = np.cumsum(np.r_[0.0, rng.uniform(0.2, 2.0, columns - 1)])
    direction = rng.normal(size=3)
    direction /= np.linalg.norm(direction)
    for i in range(rows):
        for j in range(columns):
            at = (i + 1, j + 1) if along_v else (j + 1, i + 1)
            surface.SetPole(*at, gp_Pnt(*(curve[i] + offsets[j] * direction)), float(weights[i]))
    return surface


@given(**_surface_arguments(9, 2), along_v=st.booleans(), placed=st.booleans())
@settings(max_examples=examples(30), deadline=None)
def test_a_translational_bspline_face_in_closed_form_is_the_face_span_by_span(
    seed: int, pu: int, pv: int, inner_u: int, inner_v: int, along_v: bool, placed: bool
) -> None:
    """A face on a B-spline surface whose rows of poles are translates of one rational curve (a plane's, a
    cylinder's, an extrusion's B-spline) is integrated with its inner integral along the rows in closed form
    (:class:`rbcad.occ.integrands.Translational`): its area and its 12 moments are the general span-by-span
    integral's (:class:`~rbcad.occ.integrands.Patch`, Gauss nodes in both directions, refined to the last bit) to
    1e-13 of the area and of the largest moment (measured on 300 random surfaces of degrees 1 to 9, rows along either
    parameter: 1.9e-15 and 4.7e-15; the closed form with :math:`f^2` not halved, or the curve's tangent without its
    weight's term, fails by percents), placed by a rotation and translation or not."""
    from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeFace
    from OCP.gp import gp_Ax1, gp_Dir, gp_Pnt, gp_Trsf, gp_Vec

    from rbcad.occ import integrals as module
    from rbcad.occ import integrands

    surface = _translational_geom_surface(seed, pu, pv, inner_u, inner_v, along_v)
    trsf = None
    if placed:
        trsf = gp_Trsf()
        trsf.SetRotation(gp_Ax1(gp_Pnt(1, 2, 3), gp_Dir(1, 1, 0.5)), 0.7)
        trsf.SetTranslationPart(gp_Vec(4, -5, 6))
    spline = integrands.read_spline(surface)
    closed = integrands.translational_surface(spline, trsf)
    assert closed is not None and closed.exchanged == along_v
    key = module._unplaced_key(BRepBuilderAPI_MakeFace(surface, 1e-7).Face())
    fast, general = module._face_moments(key, closed), module._face_moments(key, integrands.Patch(spline, trsf))
    assert abs(fast[0] - general[0]) <= 1e-13 * abs(general[0])
    assert np.max(np.abs(fast[1:] - general[1:])) <= 1e-13 * np.max(np.abs(general[1:]))


def test_translational_surfaces_are_those_whose_rows_are_translates_to_rounding() -> None:
    """:func:`rbcad.occ.integrands.translational_surface` takes a surface whose rows lie within
    :data:`~rbcad.occ.integrands.TRANSLATION_ULPS` ulps of translates of its first row (the rounding of poles computed
    on a plane or cylinder) and none else: a pole moved by 1e-15 mm is still one, by 1e-9 mm (~45,000 ulps of ~5 mm)
    not, nor one whose weights differ along a row; each way the face's integrals are the general span-by-span ones
    (1e-13).  Every face rbcad's ``to_nurbs`` makes of featuretype.STEP's 49 planes and 46 cylinders is one, so that
    the verification of a conversion integrates them in closed form."""
    from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeFace
    from OCP.gp import gp_Pnt

    from rbcad.occ import integrals as module
    from rbcad.occ import integrands

    for change, kept in (("none", True), ("pole 1e-15", True), ("pole 1e-9", False), ("weight", False)):
        surface = _translational_geom_surface(11, 3, 4, 1, 1, True)
        pole = np.array(surface.Pole(2, 2).Coord())
        if change.startswith("pole"):
            surface.SetPole(2, 2, gp_Pnt(*(pole + float(change.split()[1]))))
        if change == "weight":
            surface.SetWeight(2, 2, surface.Weight(2, 2) * (1 + 1e-9))
        assert (integrands.translational_surface(surface, None) is not None) == kept, change
        face = BRepBuilderAPI_MakeFace(surface, 1e-7).Face()
        general = module._face_moments(module._unplaced_key(face), integrands.Patch(surface, None))
        assert abs(FaceIntegrals()(face)[0] - general[0]) <= 1e-13 * general[0]
    shape = compound([s.shape for s in read_step(SAMPLES / "featuretype.STEP").shapes])
    converted = nurbs.to_nurbs(shape, 5).shape
    assert all(isinstance(module._patch(module._unplaced_key(face)), integrands.Translational) for face in face_list(converted))


def test_a_face_left_open_on_a_translational_bspline_is_integrated_as_a_patch(tmp_path: Path) -> None:
    """Over a wire left open (:func:`rbcad.occ.shapes.wire_closure`) Green's theorem gives no area, only a number that
    depends on the direction of the inner integral: the coil strip read back with its straight pcurves on another turn
    (§33) gives 2.36 along the angle and 13.35 along the axis.  Such a face on a B-spline whose rows are translates is
    integrated as a :class:`~rbcad.occ.integrands.Patch` (inner along its first parameter, the angle, as on the
    cylinder the conversion started from), not in closed form along the rows; the same face closed (written with
    degree-1 pcurves) is integrated in closed form, to the patch's value within 1e-13."""
    from rbcad.occ import integrals as module
    from rbcad.occ import integrands
    from rbcad.occ.shapes import wire_closure

    strip, area = _coil_strip(20.0)
    face = face_list(nurbs.to_nurbs(strip, 5).shape)[0]
    closed_back = _written_and_read_back(face, tmp_path / "segments.step")
    assert _with_line_pcurves(face) == 2
    open_back = _written_and_read_back(face, tmp_path / "lines.step")
    for back, left_open in ((open_back, True), (closed_back, False)):
        key = module._unplaced_key(back)
        assert wire_closure(key).open == left_open
        as_patch, as_rows = module._patch(key, closed=False), module._patch(key, closed=True)
        assert isinstance(as_patch, integrands.Patch) and isinstance(as_rows, integrands.Translational)
        assert isinstance(module._patch(key, closed=not left_open), integrands.Patch if left_open else integrands.Translational)
        general, along_rows = (abs(module._face_moments(key, patch)[0]) for patch in (as_patch, as_rows))
        assert integrals(back)[0] == pytest.approx(general, rel=1e-13)
        if left_open:
            assert general < 0.5 * area < along_rows
        else:
            assert along_rows == pytest.approx(area, rel=1e-13)


def test_the_new_integral_helpers_and_to_nurbs_options_refuse_what_they_cannot_take() -> None:
    """Bad input is one rbcad error naming the parameter: ``to_nurbs``'s flags must be True or False (``"no"`` is
    not taken for one), ``read_spline``/``translational_surface`` take a B-spline surface only, ``wire_closure``
    and ``wire_gaps`` a face only — never OpenCascade's TypeError."""
    from OCP.BRepPrimAPI import BRepPrimAPI_MakeBox
    from OCP.Geom import Geom_Plane
    from OCP.gp import gp_Pln

    from rbcad.errors import ParameterRangeError, ShapeError
    from rbcad.occ import integrands
    from rbcad.occ.shapes import wire_closure, wire_gaps

    box = BRepPrimAPI_MakeBox(1.0, 2.0, 3.0).Shape()
    no: Any = "no"
    for option in ("copy", "verify", "measure_occ_volume"):
        with pytest.raises(ParameterRangeError, match=rf"{option} must be True or False, got 'no'"):
            nurbs.to_nurbs(box, 5, **{option: no})
    numpy_true: Any = np.bool_(True)
    assert nurbs.to_nurbs(box, 5, verify=numpy_true).report.valid_after
    readers: tuple[Any, ...] = (integrands.read_spline, lambda s: integrands.translational_surface(s, None))
    for reader in readers:
        with pytest.raises(ShapeError, match=r"surface must be a Geom_BSplineSurface or a RationalBSplineSurface, got Geom_Plane"):
            reader(Geom_Plane(gp_Pln()))
    closures: tuple[Any, ...] = (wire_closure, wire_gaps)
    for closure in closures:
        with pytest.raises(ShapeError, match=r"face must be a face .*, got a shape of type SOLID"):
            closure(box)
        with pytest.raises(ShapeError, match=r"expected an OpenCascade shape .*, got str"):
            closure("face")
    assert wire_closure(face_list(box)[0]) == ([], False)
