"""``rbcad convert`` as typed: STEP in, STEP out (names and colours kept), both directions, bad input, atomic output."""

from __future__ import annotations

import json
import subprocess
import sys
from pathlib import Path
from typing import Any

import pytest

pytest.importorskip("OCP")

from tests.commands import run
from tests.helpers import DATA, SAMPLES

pytestmark = pytest.mark.cli

AS1 = SAMPLES / "as1-oc-214.stp"


def rbcad(*args: Any) -> subprocess.CompletedProcess[str]:
    return run(*args, timeout=900)  # as typed, forked from a server that loaded OpenCascade once


def assert_bad_input(result: subprocess.CompletedProcess[str], fragment: str) -> None:
    assert result.returncode == 2, result.stdout + result.stderr
    assert "Traceback" not in result.stderr + result.stdout
    lines = [line for line in result.stderr.splitlines() if line.strip()]
    assert len(lines) == 1 and fragment in lines[0], result.stderr


def _geometry(path: Path) -> tuple[set[tuple[str, int]], set[tuple[str, int, int]]]:
    from OCP.BRep import BRep_Tool
    from OCP.TopAbs import TopAbs_EDGE, TopAbs_FACE

    from rbcad.occ._compat import topods_edge, topods_face
    from rbcad.occ.shapes import distinct
    from rbcad.occ.step import import_step

    curves: set[tuple[str, int]] = set()
    surfaces: set[tuple[str, int, int]] = set()
    for item in import_step(path):
        for edge in map(topods_edge, distinct(item.shape, TopAbs_EDGE)):
            if not BRep_Tool.Degenerated_s(edge):
                c = BRep_Tool.Curve_s(edge, 0.0, 0.0)
                curves.add((type(c).__name__, c.Degree() if hasattr(c, "Degree") else -1))
        for face in map(topods_face, distinct(item.shape, TopAbs_FACE)):
            s = BRep_Tool.Surface_s(face)
            u, v = (s.UDegree(), s.VDegree()) if hasattr(s, "UDegree") else (-1, -1)
            surfaces.add((type(s).__name__, u, v))
    return curves, surfaces


def _circles(path: Path) -> list[tuple[float, ...]]:
    report = json.loads(rbcad("check", path, "--json").stdout)
    (entry,) = report["files"]
    return sorted((round(c["radius"], 9), *(round(v, 6) + 0.0 for v in c["center"])) for c in entry["curves"] if c["status"] == "exact")


@pytest.mark.parametrize("degree", (3, 5))
def test_convert_to_nurbs_writes_a_step_of_one_degree_that_check_finds_exact(tmp_path: Path, degree: int) -> None:
    out = tmp_path / "as1-nurbs.step"
    result = rbcad("convert", AS1, out, "--to", "nurbs", "--degree", degree, "--json")
    assert result.returncode == 0, result.stderr
    report = json.loads(result.stdout)
    assert report["to"] == "nurbs" and report["degree"] == degree
    assert report["valid_before"] and report["valid_after"]
    assert report["volume_after"] == pytest.approx(report["volume_before"], rel=1e-12)
    assert report["relative_distance"] <= 1e-12
    curves, surfaces = _geometry(out)  # the file as re-read
    if degree == 5:
        assert curves == {("Geom_BSplineCurve", 5)} and surfaces == {("Geom_BSplineSurface", 5, 5)}
    else:  # as1's own degree-5 near-circle arcs cannot be lowered to 3: kept, and counted
        assert report["kept"]["edges"] == 28 and ("Geom_BSplineCurve", 5) in curves and ("Geom_BSplineCurve", 3) in curves
    # the 28 rational circles of the file are still exact circles, with the same radii and centres
    assert _circles(out) == _circles(AS1) and len(_circles(AS1)) == 28


def test_convert_back_to_native_after_nurbs(tmp_path: Path) -> None:
    nurbs, native = tmp_path / "nurbs.step", tmp_path / "native.step"
    assert rbcad("convert", AS1, nurbs, "--to", "nurbs", "--degree", 8).returncode == 0
    result = rbcad("convert", nurbs, native, "--to", "native")
    assert result.returncode == 0, result.stderr
    assert "replaced:" in result.stdout and "valid (BRepCheck): True -> True" in result.stdout
    curves, surfaces = _geometry(native)
    names = {name for name, _ in curves} | {name for name, *_ in surfaces}
    assert {"Geom_Circle", "Geom_Line", "Geom_Plane", "Geom_CylindricalSurface"} <= names
    assert native.stat().st_size < nurbs.stat().st_size


def _coloured_step(path: Path) -> None:
    """A STEP with two named, coloured products: a box and a cylinder."""
    from OCP.BRepPrimAPI import BRepPrimAPI_MakeBox, BRepPrimAPI_MakeCylinder
    from OCP.gp import gp_Ax2, gp_Dir, gp_Pnt
    from OCP.Quantity import Quantity_Color, Quantity_TOC_RGB
    from OCP.STEPCAFControl import STEPCAFControl_Writer
    from OCP.STEPControl import STEPControl_StepModelType
    from OCP.TCollection import TCollection_ExtendedString
    from OCP.TDataStd import TDataStd_Name
    from OCP.TDocStd import TDocStd_Document
    from OCP.XCAFDoc import XCAFDoc_ColorType, XCAFDoc_DocumentTool

    document = TDocStd_Document(TCollection_ExtendedString("XmlXCAF"))
    shapes = XCAFDoc_DocumentTool.ShapeTool_s(document.Main())
    colours = XCAFDoc_DocumentTool.ColorTool_s(document.Main())
    for name, shape, rgb in (
        ("block", BRepPrimAPI_MakeBox(10, 20, 5).Shape(), (1.0, 0.0, 0.0)),
        ("pin", BRepPrimAPI_MakeCylinder(gp_Ax2(gp_Pnt(30, 0, 0), gp_Dir(0, 0, 1)), 3, 12).Shape(), (0.0, 0.0, 1.0)),
    ):
        label = shapes.AddShape(shape, False)
        TDataStd_Name.Set_s(label, TCollection_ExtendedString(name))
        colours.SetColor(label, Quantity_Color(*rgb, Quantity_TOC_RGB), XCAFDoc_ColorType.XCAFDoc_ColorGen)
    writer = STEPCAFControl_Writer()
    writer.SetColorMode(True)
    writer.SetNameMode(True)
    assert writer.Transfer(document, STEPControl_StepModelType.STEPControl_AsIs)
    writer.Write(str(path))


def _names_and_colours(path: Path) -> list[tuple[str, tuple[float, float, float] | None]]:
    from OCP.Quantity import Quantity_Color
    from OCP.STEPCAFControl import STEPCAFControl_Reader
    from OCP.TCollection import TCollection_ExtendedString
    from OCP.TDataStd import TDataStd_Name
    from OCP.TDocStd import TDocStd_Document
    from OCP.XCAFDoc import XCAFDoc_ColorType, XCAFDoc_DocumentTool

    from rbcad.occ._compat import LabelSequence

    reader = STEPCAFControl_Reader()
    reader.SetColorMode(True)
    reader.SetNameMode(True)
    reader.ReadFile(str(path))
    document = TDocStd_Document(TCollection_ExtendedString("XmlXCAF"))
    reader.Transfer(document)
    shapes = XCAFDoc_DocumentTool.ShapeTool_s(document.Main())
    colours = XCAFDoc_DocumentTool.ColorTool_s(document.Main())
    labels = LabelSequence()
    shapes.GetFreeShapes(labels)
    out = []
    for i in range(1, labels.Length() + 1):
        label = labels.Value(i)
        name = TDataStd_Name()
        text = name.Get().ToExtString() if label.FindAttribute(TDataStd_Name.GetID_s(), name) else ""
        colour = Quantity_Color()
        found = colours.GetColor(shapes.GetShape_s(label), XCAFDoc_ColorType.XCAFDoc_ColorGen, colour) or colours.GetColor(
            shapes.GetShape_s(label), XCAFDoc_ColorType.XCAFDoc_ColorSurf, colour
        )
        out.append((str(text), (round(colour.Red(), 3), round(colour.Green(), 3), round(colour.Blue(), 3)) if found else None))
    return sorted(out)


@pytest.mark.parametrize("direction", ("nurbs", "native"))
def test_product_names_and_colours_are_kept(tmp_path: Path, direction: str) -> None:
    source, out = tmp_path / "coloured.step", tmp_path / "out.step"
    _coloured_step(source)
    before = _names_and_colours(source)
    assert [name for name, _ in before] == ["block", "pin"] and all(colour is not None for _, colour in before)
    result = rbcad("convert", source, out, "--to", direction, "--degree", 5)
    assert result.returncode == 0, result.stderr
    assert _names_and_colours(out) == before
    if direction == "nurbs":
        assert _geometry(out) == ({("Geom_BSplineCurve", 5)}, {("Geom_BSplineSurface", 5, 5)})


def test_text_report_names_every_count_and_the_volumes(tmp_path: Path) -> None:
    source, out = tmp_path / "coloured.step", tmp_path / "out.step"
    _coloured_step(source)
    result = rbcad("convert", source, out, "--to", "nurbs", "--degree", 8)
    assert result.returncode == 0 and not result.stderr  # no progress lines when stderr is not a terminal
    text = result.stdout
    for fragment in (
        "9 of 9 faces and 15 of 15 edges exact B-splines of degree 8",
        "time ",
        "faces 9: exact 9",
        "edges 15: exact 15",
        "pcurves",
        "before: line 13, circle 2, plane 8, cylinder 1",
        "after:  bspline_curve 15, bspline_surface 9",
        "volume (span by span)",
        "OpenCascade's own",
        "True -> True",
        "the file as written and read back: valid True, 9 faces",
    ):
        assert fragment in text, text
    assert "kept at degree" not in text


@pytest.mark.parametrize(
    ("arguments", "fragment"),
    [
        (("--to", "nurbs", "--degree", "1"), "--degree must lie in [2, 12], got 1"),
        (("--to", "nurbs", "--degree", "13"), "--degree must lie in [2, 12], got 13"),
        (("--to", "native", "--tol", "0"), "--tol must lie in (0, 0.001)"),
        (("--to", "native", "--tol", "0.5"), "--tol must lie in (0, 0.001)"),
        (("--to", "sideways"), "--to must be one of nurbs, native, got 'sideways'"),
        (("--degree", "5"), "--to must be given"),
    ],
)
def test_bad_options_are_one_line_and_write_nothing(tmp_path: Path, arguments: tuple[str, ...], fragment: str) -> None:
    source, out = tmp_path / "coloured.step", tmp_path / "out.step"
    _coloured_step(source)
    assert_bad_input(rbcad("convert", source, out, *arguments), fragment)
    assert not out.exists()


def test_bad_files_are_one_line_and_leave_the_output_as_it_was(tmp_path: Path) -> None:
    out = tmp_path / "out.step"
    out.write_text("keep me")
    assert_bad_input(rbcad("convert", tmp_path / "missing.step", out, "--to", "nurbs"), "no such file")
    text = tmp_path / "notes.txt"
    text.write_text("not a model")
    assert_bad_input(rbcad("convert", text, out, "--to", "nurbs"), "not a STEP file")
    assert_bad_input(rbcad("convert", out, out, "--to", "nurbs"), "OUTPUT must differ from INPUT")
    assert out.read_text() == "keep me"
    source = tmp_path / "coloured.step"
    _coloured_step(source)
    assert_bad_input(rbcad("convert", source, tmp_path / "no" / "such" / "folder.step", "--to", "nurbs"), "folder.step")
    assert not (tmp_path / "no").exists()


def test_a_file_opencascade_cannot_parse_is_the_same_line_everywhere_and_opencascade_prints_nothing(tmp_path: Path) -> None:
    """A STEP file that opens and ends as one but breaks off in its DATA section passes rbcad's first look and
    reaches OpenCascade's parser, which refuses it.  ``check``, ``convert`` and ``export`` say so in one line naming
    the file and OpenCascade's reason; OpenCascade's own coloured ``**** ERR StepFile`` lines reach neither stdout
    nor stderr (rbcad.occ.messages routes its messenger); nothing is written."""
    cut = tmp_path / "cut.step"
    text = AS1.read_text()
    broken_off = text.index("CARTESIAN_POINT(", len(text) // 2) + len("CARTESIAN_POINT(")  # an entity left open
    cut.write_text(text[:broken_off] + "'',(1.,\nENDSEC;\nEND-ISO-10303-21;\n")
    lines = set()
    for argv in (("check", cut), ("convert", cut, tmp_path / "out.step", "--to", "nurbs"), ("export", cut, tmp_path / "out.igs")):
        result = rbcad(*argv)
        assert result.returncode == 2 and result.stdout == "", result.stdout + result.stderr
        assert "\x1b[" not in result.stderr and "****" not in result.stderr
        assert_bad_input(result, f"{cut}: not a readable STEP file (OpenCascade's reader: StepFile : Undefined Parsing: Line ")
        lines.add(result.stderr)
    assert len(lines) == 1 and sorted(p.name for p in tmp_path.iterdir()) == ["cut.step"]


def test_a_model_without_geometry_is_refused_not_converted(tmp_path: Path) -> None:
    """A STEP file whose products OpenCascade reads but that holds no face or edge (here the first eleven entities of
    a KiCad model: its contexts and products, none of its geometry): ``convert`` and ``export`` have nothing to do,
    which must not pass as done (before: ``0 of 0 faces ... exact``, exit 0 and an empty file written).  A DATA
    section with no entity at all is refused by OpenCascade's transfer, in the same form."""
    text = (DATA / "c_elec_4x5.3.step").read_text()
    first_point = text.index("CARTESIAN_POINT")
    products = text[: text.rindex("\n#", 0, first_point)]
    void = products[: products.index("\n#")]
    cases = {"products.step": (products, "no geometry in it"), "void.step": (void, "its entities could not be made into shapes")}
    for name, (head, words) in cases.items():
        (tmp_path / name).write_text(head + "\nENDSEC;\nEND-ISO-10303-21;\n")
        for argv in (
            ("convert", tmp_path / name, tmp_path / "out.step", "--to", "nurbs"),
            ("export", tmp_path / name, tmp_path / "out.step"),
        ):
            assert_bad_input(rbcad(*argv), f"{tmp_path / name}: {words}")
    assert sorted(p.name for p in tmp_path.iterdir()) == sorted(cases)


@pytest.mark.parametrize("to", ["nurbs", "native"])
def test_a_sphere_holed_across_its_seam_converts_and_reads_back_whole(tmp_path: Path, to: str) -> None:
    """A sphere (r 10) holed across its seam, converted as typed: OpenCascade's reader used to give one of the
    seam's two pieces its pcurves swapped and drop both, so the file written read back as the hole's cap and the
    command refused it ("the file as written and read back: ... its area"); rbcad's writer now starts each edge loop
    where the reader gets them right (docs/opencascade.md §44): exit 0, the file read back valid with the input's
    area and volume."""
    from OCP.BRepAlgoAPI import BRepAlgoAPI_Cut
    from OCP.BRepPrimAPI import BRepPrimAPI_MakeCylinder, BRepPrimAPI_MakeSphere
    from OCP.gp import gp_Ax2, gp_Dir, gp_Pnt

    from rbcad.occ.convert.to_nurbs import to_nurbs
    from rbcad.occ.shapes import compound
    from rbcad.occ.step import export_step, read_step
    from rbcad.occ.verify import measures

    tool = BRepPrimAPI_MakeCylinder(gp_Ax2(gp_Pnt(12, 0, -20), gp_Dir(0, 0, 1)), 4.0, 40.0).Shape()
    holed = BRepAlgoAPI_Cut(BRepPrimAPI_MakeSphere(10.0).Shape(), tool).Shape()
    source = export_step(holed if to == "nurbs" else to_nurbs(holed, 8).shape, tmp_path / "holed.step")
    out = tmp_path / "out.step"
    result = rbcad("convert", source, out, "--to", to, "--json")
    assert result.returncode == 0, result.stderr
    report = json.loads(result.stdout)
    assert report["file"]["valid"] and report["file"]["faces"] == 2
    written = measures(compound([s.shape for s in read_step(out).shapes]))
    assert written.area == pytest.approx(measures(holed).area, rel=1e-12)
    assert written.volume == pytest.approx(measures(holed).volume, rel=1e-12)


@pytest.mark.parametrize("workers", ("1", "2"))
def test_the_commands_opencascade_volume_is_that_of_the_shape_converted(tmp_path: Path, workers: str) -> None:
    """``rbcad convert --to nurbs`` measures OpenCascade's own volume of its result in a child while it writes the file
    and reads it back (:func:`rbcad._forked.start_call`), or itself on one worker: either way the number it reports is
    ``BRepGProp.VolumeProperties`` of the shape ``to_nurbs`` makes, to the bit (what build123d's ``.volume`` of it
    gives); the API measures it itself by default, and leaves it out (NaN) when asked."""
    import math
    import os

    from rbcad.occ.convert.to_nurbs import to_nurbs
    from rbcad.occ.measure import occ_volume
    from rbcad.occ.shapes import compound
    from rbcad.occ.step import read_step

    out = tmp_path / "featuretype-8.step"
    env = {**os.environ, "RBCAD_WORKERS": workers}
    result = subprocess.run(
        [str(Path(sys.executable).with_name("rbcad")), "convert", SAMPLES / "featuretype.STEP", out, "--to", "nurbs", "--json"],
        capture_output=True,
        text=True,
        env=env,
        timeout=900,
    )
    assert result.returncode == 0, result.stderr
    shape = compound([s.shape for s in read_step(SAMPLES / "featuretype.STEP").shapes])
    converted = to_nurbs(shape, 8)
    assert json.loads(result.stdout)["occ_volume_after"] == converted.report.occ_volume_after == occ_volume(converted.shape)
    assert math.isnan(to_nurbs(shape, 8, measure_occ_volume=False).report.occ_volume_after)
