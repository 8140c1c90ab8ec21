"""Full-precision STEP: round trips bit for bit, valid REAL literals, names, atomic writes, errors."""

from __future__ import annotations

from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import numpy.typing as npt
import pytest

pytest.importorskip("OCP")

from rbcad import RationalBezier, RationalBSpline, ShapeError, StepError, analysis, circles
from rbcad.circles import registry
from rbcad.occ.curves import curve_of_edge, from_geom, to_geom, to_topods_edge
from rbcad.occ.shapes import edges_of
from rbcad.occ.step import export_step, import_step, step_reals
from tests.helpers import DATA, SAMPLES

CURVES: dict[str, Callable[[], RationalBezier | RationalBSpline]] = {name: c.build for name, c in registry.CONSTRUCTIONS.items()}
CURVES.update({f"circle({n})": (lambda n=n: circles.circle(n, radius=7.5)) for n in (2, 5, 8, 12)})


def geom_data(geom: Any) -> tuple[np.ndarray, list[float], list[int]]:
    n = geom.NbPoles()
    poles = np.array([[*geom.Pole(i).Coord(), geom.Weight(i)] for i in range(1, n + 1)])
    knots = [geom.Knot(i) for i in range(1, geom.NbKnots() + 1)]
    mults = [geom.Multiplicity(i) for i in range(1, geom.NbKnots() + 1)]
    return poles, knots, mults


def read_back(path: Path) -> Any:
    (edge,) = list(edges_of(import_step(path)[0].shape))
    geom, _, _ = curve_of_edge(edge)
    return geom


def ulps(a: npt.ArrayLike, b: npt.ArrayLike) -> float:
    a, b = np.asarray(a, float), np.asarray(b, float)
    return float(np.max(np.abs(a - b) / np.spacing(np.maximum(np.abs(a), np.abs(b)) + 1e-300)))


@pytest.mark.parametrize("name", CURVES)
@pytest.mark.parametrize("schema", ["AP214", "AP242"])
def test_round_trip_keeps_poles_weights_knots_within_one_ulp(name: str, schema: str, tmp_path: Path) -> None:
    curve = CURVES[name]().place((1.0, -2.0, 0.5), (0, 0, 1), (1, 1, 0))
    original = to_geom(curve)
    path = export_step(to_topods_edge(curve), tmp_path / "c.step", schema)
    geom = read_back(path)
    if geom.IsPeriodic() and not original.IsPeriodic():  # the reader re-periodises closed curves (pinned)
        original = original.Copy()
        original.SetPeriodic()
    a, b = geom_data(original), geom_data(geom)
    assert a[2] == b[2]
    assert ulps(a[0], b[0]) <= 1 and ulps(a[1], b[1]) <= 1
    # the re-read curve is still an exact circle: certificate and distance
    spline = from_geom(geom)
    centre = np.array([1.0, -2.0, 0.5])
    radius = 7.5 if name.startswith("circle(") else 1.0
    cert = analysis.certificate(spline, center=centre, radius=radius, normal=(0, 0, 1))
    assert cert.is_zero and cert.relative <= 1e-15
    assert analysis.radial_error(spline.to_float(), center=centre, radius=radius, samples=2001) <= 1e-14


def test_default_writer_loses_digits_and_ours_does_not(tmp_path: Path) -> None:
    curve = circles.circle(6, radius=3)
    original = geom_data(to_geom(curve, periodic=True))
    ours = geom_data(read_back(export_step(to_topods_edge(curve, periodic=True), tmp_path / "a.step")))
    theirs = geom_data(read_back(export_step(to_topods_edge(curve, periodic=True), tmp_path / "b.step", full_precision=False)))
    assert ulps(original[0], ours[0]) == 0
    assert ulps(original[0], theirs[0]) > 50


def test_every_real_keeps_its_decimal_point_and_17_digits(tmp_path: Path) -> None:
    path = export_step(to_topods_edge(circles.circle(7, radius=1 / 3)), tmp_path / "c.step", "AP242")
    text = path.read_text()
    assert text.startswith("ISO-10303-21;") and "AP242" in text.upper()
    reals = list(step_reals(path))
    assert len(reals) > 20
    assert all("." in r for r in reals)
    mantissas = [r.split("E")[0].lstrip("-+") for r in reals if "E" in r]
    assert mantissas and all(len(m.replace(".", "")) == 17 for m in mantissas)


def test_names_survive(tmp_path: Path) -> None:
    shapes = {"rim": to_topods_edge(circles.circle(6, radius=5)), "hub": to_topods_edge(circles.circle(5, radius=1))}
    path = export_step(shapes, tmp_path / "named.step")
    assert sorted(s.name for s in import_step(path)) == ["hub", "rim"]
    path = export_step([to_topods_edge(circles.circle(6))], tmp_path / "unnamed.step")
    assert [s.name for s in import_step(path)] == ["shape-1"]


def test_writes_are_atomic_and_errors_are_clear(tmp_path: Path) -> None:
    target = tmp_path / "keep.step"
    target.write_text("precious")
    with pytest.raises(ShapeError):
        export_step("not a shape", target)
    assert target.read_text() == "precious"  # a failed export leaves the user's file alone
    with pytest.raises(StepError, match="does not exist"):
        export_step(to_topods_edge(circles.circle(6)), tmp_path / "missing" / "x.step")
    with pytest.raises(ShapeError, match="schema must be one of"):
        export_step(to_topods_edge(circles.circle(6)), tmp_path / "x.step", "AP999")
    assert sorted(p.name for p in tmp_path.iterdir()) == ["keep.step"]  # no temporary left behind
    with pytest.raises(StepError, match="no such file"):
        import_step(tmp_path / "nope.step")
    (tmp_path / "empty.step").write_bytes(b"")
    with pytest.raises(StepError, match="empty"):
        import_step(tmp_path / "empty.step")
    (tmp_path / "text.step").write_text("hello")
    with pytest.raises(StepError, match="not a STEP file"):
        import_step(tmp_path / "text.step")


# ------------------------------------------------------------ the file as strict readers see it
def _entity_counts(path: Path) -> dict[str, int]:
    import re

    text = path.read_text()
    return {
        k: len(re.findall(rf"[=,(\s]{k}\s*\(", text))
        for k in ("VERTEX_LOOP", "EDGE_LOOP", "EDGE_CURVE", "SEAM_CURVE", "VERTEX_POINT", "ADVANCED_FACE")
    }


def test_trap_step_writer_writes_a_revolved_torus_without_its_edges(tmp_path: Path) -> None:
    """OpenCascade's writer makes a VERTEX_LOOP of any wire whose edges read as one seam back and forth; the wire
    BRepPrimAPI_MakeRevol stores for a revolved closed profile (E1, E1', E2', E2) reads so, and the torus face is
    written without edges.  Pinned with OpenCascade's plain writer; rbcad's export_step reorders (next test)."""
    from OCP.IFSelect import IFSelect_ReturnStatus
    from OCP.STEPControl import STEPControl_StepModelType, STEPControl_Writer

    from rbcad.occ import solids

    writer = STEPControl_Writer()
    writer.Transfer(solids.torus(3, 1), STEPControl_StepModelType.STEPControl_AsIs)
    path = tmp_path / "plain.step"
    assert writer.Write(str(path)) == IFSelect_ReturnStatus.IFSelect_RetDone
    counts = _entity_counts(path)
    assert counts["VERTEX_LOOP"] == 1 and counts["EDGE_CURVE"] == 0, counts


@pytest.mark.parametrize("nurbs", [False, True])
def test_written_torus_has_both_seams_and_the_euler_characteristic_of_a_torus(nurbs: bool, tmp_path: Path) -> None:
    from OCP.BRepCheck import BRepCheck_Analyzer

    from rbcad.occ import solids
    from rbcad.occ.measure import volume

    solid = solids.torus(3, 1, nurbs=nurbs)
    path = export_step(solid, tmp_path / "torus.step")
    counts = _entity_counts(path)
    assert counts["EDGE_LOOP"] == 1 and counts["VERTEX_LOOP"] == 0 and counts["SEAM_CURVE"] == 2, counts
    vertices, edges, faces = counts["VERTEX_POINT"], counts["EDGE_CURVE"], counts["ADVANCED_FACE"]
    assert vertices - edges + faces == 0  # a torus (genus 1)
    again = import_step(path)[0].shape
    assert BRepCheck_Analyzer(again).IsValid()
    assert abs(volume(again) - volume(solid)) <= 1e-14 * volume(solid)


@pytest.mark.parametrize("nurbs", [False, True])
def test_written_sphere_is_bounded_as_opencascade_bounds_its_own_sphere(nurbs: bool, tmp_path: Path) -> None:
    """A complete sphere is written with one VERTEX_LOOP at a pole (the CAX-IF practice OpenCascade follows for its
    native sphere too): V - E + F = 1 - 0 + 1 = 2."""
    from OCP.BRepPrimAPI import BRepPrimAPI_MakeSphere

    from rbcad.occ import solids

    ours = _entity_counts(export_step(solids.sphere(1, nurbs=nurbs), tmp_path / "ours.step"))
    native = _entity_counts(export_step(BRepPrimAPI_MakeSphere(1.0).Shape(), tmp_path / "native.step"))
    assert ours == native and ours["VERTEX_LOOP"] == 1 and ours["EDGE_CURVE"] == 0


@pytest.mark.parametrize("kind", ["sphere", "torus", "cylinder", "cone"])
def test_written_nurbs_surfaces_hold_exact_values_exactly(kind: str, tmp_path: Path) -> None:
    """The all-NURBS faces are built from the exact constructions and rounded once: where 0, 1 or 2 is meant the
    file says 0, 1 or 2 (formerly 6.1232339957367660E-17 and 1.9999999999999998E+00)."""
    from rbcad.occ import solids

    make = {
        "sphere": lambda: solids.sphere(1, nurbs=True),
        "torus": lambda: solids.torus(2, 1, nurbs=True),
        "cylinder": lambda: solids.cylinder(1, 2, nurbs=True),
        "cone": lambda: solids.cone(2, 1, 2, nurbs=True),
    }[kind]
    reals = [float(x) for x in step_reals(export_step(make(), tmp_path / f"{kind}.step"))]
    assert not [x for x in reals if 0 < abs(x) < 1e-12]
    assert not [x for x in reals if abs(x) > 1e-12 and 0 < abs(x - round(x)) < 1e-12]


def test_trap_interface_model_number_is_zero_through_ocp() -> None:
    """``Interface_InterfaceModel.Number`` / ``IdentLabel`` answer 0 (and ``Contains`` False) for the model's own
    entities through OCP, so the #id of a read shape cannot be asked for; rbcad maps entities to their position
    by identity (pybind11 keeps one Python object per C++ entity) and positions to #ids in file order
    (docs/opencascade.md §16)."""
    from OCP.STEPControl import STEPControl_Reader

    sample = SAMPLES / "as1-oc-214.stp"
    reader = STEPControl_Reader()
    reader.ReadFile(str(sample))
    reader.TransferRoots()
    model = reader.StepModel()
    entity = model.Value(10)
    assert model.Value(10) is entity  # identity holds ...
    assert model.Number(entity) == 0 and model.IdentLabel(entity) == 0 and not model.Contains(entity)  # ... the model's lookup does not


def test_read_step_names_every_edge_by_its_file_id() -> None:
    from OCP.TopAbs import TopAbs_EDGE
    from OCP.TopExp import TopExp_Explorer

    from rbcad.occ.step import read_step
    from rbcad.occ.steptext import entities

    sample = SAMPLES / "as1-oc-214.stp"
    table = entities(sample.read_text())
    read = read_step(sample, list(table))
    assert read.has_ids
    explorer = TopExp_Explorer(read.shapes[0].shape, TopAbs_EDGE)
    ids: set[int | None] = set()
    while explorer.More():
        ids.add(read.entity_id(explorer.Current()))
        explorer.Next()
    assert None not in ids and all(table[i].startswith("EDGE_CURVE") for i in ids if i is not None)
    assert not read_step(sample, list(table)[:-1]).has_ids  # records and model disagree: ids unknown, never wrong


def test_trap_step_writer_writes_a_solid_shared_by_two_products_twice(tmp_path: Path) -> None:
    """docs/opencascade.md §38: one solid under two product names (as trj10_ap209-eb.stp's part and its analysis
    share one MANIFOLD_SOLID_BREP) is written as two copies and reads back as two solids that share nothing."""
    from OCP.BRepPrimAPI import BRepPrimAPI_MakeBox

    from rbcad.occ.step import read_step

    box = BRepPrimAPI_MakeBox(1.0, 2.0, 3.0).Shape()
    path = export_step({"part": box, "analysis": box}, tmp_path / "shared.step")
    assert path.read_text().count("MANIFOLD_SOLID_BREP") == 2  # the trap: one per product
    first, second = (s.shape for s in read_step(path).shapes)
    assert not first.IsSame(second)


def _holed(kind: str) -> Any:
    """Solids whose faces have a seam crossed by a hole (docs/opencascade.md §44): a sphere r 10 holed by a cylinder
    r 4 across its seam; a hollow sphere (r 10 and 5) holed through both walls; a box with that holed sphere as a
    cavity (a reversed face)."""
    from OCP.BRepAlgoAPI import BRepAlgoAPI_Cut
    from OCP.BRepPrimAPI import BRepPrimAPI_MakeBox, BRepPrimAPI_MakeCylinder, BRepPrimAPI_MakeSphere
    from OCP.gp import gp_Ax2, gp_Dir, gp_Pnt

    def cut(a: Any, b: Any) -> Any:
        return BRepAlgoAPI_Cut(a, b).Shape()

    def upright(x: float, r: float) -> Any:
        return BRepPrimAPI_MakeCylinder(gp_Ax2(gp_Pnt(x, 0, -20), gp_Dir(0, 0, 1)), r, 40.0).Shape()

    sphere = BRepPrimAPI_MakeSphere(10.0).Shape()
    holed = cut(sphere, upright(12.0, 4.0))
    if kind == "sphere":
        return holed
    if kind == "hollow sphere":
        return cut(cut(sphere, BRepPrimAPI_MakeSphere(5.0).Shape()), upright(4.0, 2.0))
    return cut(BRepPrimAPI_MakeBox(gp_Pnt(-15, -15, -15), 30.0, 30.0, 30.0).Shape(), holed)


def _plain_round_trip(shape: Any, path: Path) -> Any:
    """``shape`` written by OpenCascade's plain ``STEPControl_Writer`` and read back by its plain reader."""
    from OCP.IFSelect import IFSelect_ReturnStatus
    from OCP.STEPControl import STEPControl_Reader, STEPControl_StepModelType, STEPControl_Writer

    writer = STEPControl_Writer()
    writer.Transfer(shape, STEPControl_StepModelType.STEPControl_AsIs)
    assert writer.Write(str(path)) == IFSelect_ReturnStatus.IFSelect_RetDone
    reader = STEPControl_Reader()
    assert reader.ReadFile(str(path)) == IFSelect_ReturnStatus.IFSelect_RetDone
    reader.TransferRoots()
    return reader.OneShape()


def test_trap_step_reader_swaps_a_seams_pcurves_by_its_last_use(tmp_path: Path) -> None:
    """OpenCascade's reader gives a seam edge used twice the pcurve pair its last use reads (docs/opencascade.md §44):
    a hole across a sphere's seam cuts the seam in two edges, the writer lists one (forward, reversed) and the other
    (reversed, forward), one comes back swapped, and healing drops both: OpenCascade's own NURBS of the holed sphere
    is read back as the hole's cap (area 1258.9 -> 131.6), the hollow sphere loses faces even on native spheres.
    Pinned with the plain writer and reader; rbcad's export_step orders the loops (next test)."""
    from OCP.BRepBuilderAPI import BRepBuilderAPI_NurbsConvert

    from rbcad.occ.measure import occ_area

    nurbs = BRepBuilderAPI_NurbsConvert(_holed("sphere"), True).Shape()
    assert occ_area(_plain_round_trip(nurbs, tmp_path / "nurbs.step")) < 0.2 * occ_area(nurbs)
    hollow = _holed("hollow sphere")
    assert abs(occ_area(_plain_round_trip(hollow, tmp_path / "hollow.step")) - occ_area(hollow)) > 1e-3 * occ_area(hollow)


@pytest.mark.parametrize("kind", ["sphere", "hollow sphere", "cavity"])
@pytest.mark.parametrize("geometry", ["native", "OpenCascade's NURBS", "rbcad NURBS"])
def test_seams_crossed_by_a_hole_are_read_back_as_written(kind: str, geometry: str, tmp_path: Path) -> None:
    """rbcad's export_step starts each edge loop where every seam edge's last use reads as forward
    (rbcad.occ.stepseams): the file read back by OpenCascade's reader is valid, with every face's area and volume
    contribution span by span within 1e-12 of the shape's (measured ~1e-15)."""
    from OCP.BRepBuilderAPI import BRepBuilderAPI_NurbsConvert

    from rbcad.occ.convert.to_nurbs import to_nurbs
    from rbcad.occ.shapes import compound
    from rbcad.occ.step import read_step
    from rbcad.occ.verify import measures

    shape = _holed(kind)
    if geometry == "OpenCascade's NURBS":
        shape = BRepBuilderAPI_NurbsConvert(shape, True).Shape()
    elif geometry == "rbcad NURBS":
        shape = to_nurbs(shape, 8).shape
    path = export_step(shape, tmp_path / "holed.step")
    written, back = measures(shape), measures(compound([s.shape for s in read_step(path).shapes]))
    assert back.valid and len(back.areas) == len(written.areas)
    assert np.allclose(back.areas, written.areas, rtol=0, atol=1e-12 * written.area)
    assert np.allclose(back.volumes, written.volumes, rtol=0, atol=1e-12 * written.volume_scale)


def _holed_sphere_face() -> Any:
    """Face 0 of trj4_k1_geo-pe-214.stp (a sphere of radius 5.08 mm with a hole, its seam off the hole) after
    OpenCascade's ``BRepBuilderAPI_NurbsConvert``: a B-spline surface closed, not periodic, in u (tests/data)."""
    from OCP.BRep import BRep_Builder
    from OCP.BRepTools import BRepTools
    from OCP.TopoDS import TopoDS_Shape

    shape = TopoDS_Shape()
    assert BRepTools.Read_s(shape, str(DATA / "trj4_k1_geo_pe_nurbs_holed_sphere_face.brep"), BRep_Builder())
    return shape


def test_trap_step_writer_writes_a_natural_bound_beside_a_hole_as_a_vertex_loop(tmp_path: Path) -> None:
    """OpenCascade's writer writes a wire that is one seam edge each way (degenerate edges left out) as a
    VERTEX_LOOP, which its reader takes for the whole surface only when it is the face's single bound
    (docs/opencascade.md §45): beside the hole it is a point, and the face comes back as little more than the hole's
    cap, valid and without a message (275.649 -> 43.0 mm² in rbcad's integrals, OCP 7.9 and 8.0)."""
    from rbcad.occ.integrals import exact_area

    face = _holed_sphere_face()
    path = tmp_path / "plain.step"
    back = _plain_round_trip(face, path)
    assert "VERTEX_LOOP" in path.read_text()
    assert exact_area(back) < 0.2 * exact_area(face)


@pytest.mark.parametrize("geometry", ["OpenCascade's NURBS", "rbcad NURBS"])
def test_natural_bounds_beside_a_hole_are_read_back_as_written(geometry: str, tmp_path: Path) -> None:
    """rbcad's export_step writes such a bound as the edge loop of its seam (rbcad.occ.stepvertexloops): the face
    read back is valid, with both its wires and its area within 1e-12 of the shape's (measured ~1e-15)."""
    from OCP.TopAbs import TopAbs_WIRE

    from rbcad.occ.convert.to_nurbs import to_nurbs
    from rbcad.occ.integrals import exact_area
    from rbcad.occ.shapes import distinct, is_valid
    from rbcad.occ.step import read_step

    face = _holed_sphere_face()
    if geometry == "rbcad NURBS":
        face = to_nurbs(face, 8).shape
    (back,) = [s.shape for s in read_step(export_step(face, tmp_path / "holed.step")).shapes]
    assert is_valid(back) and len(distinct(back, TopAbs_WIRE)) == 2
    assert exact_area(back) == pytest.approx(exact_area(face), rel=1e-12, abs=0)


def test_trap_interface_model_replace_entity_stores_a_null_entity_through_ocp() -> None:
    """``Interface_InterfaceModel.ReplaceEntity(slot, entity)`` stores a null entity through OCP (``Value(slot)`` is
    None), and a second such call raises ("Attempt to substitute existing key"): an entity cannot be taken out of a
    model from Python, so rbcad.occ.stepvertexloops leaves the VERTEX_LOOP it replaces unreferenced in the model."""
    from OCP.StepData import StepData_StepModel
    from OCP.StepShape import StepShape_EdgeLoop, StepShape_VertexLoop

    model = StepData_StepModel()
    model.AddEntity(StepShape_VertexLoop())
    model.ReplaceEntity(1, StepShape_EdgeLoop())
    assert model.NbEntities() == 1 and model.Value(1) is None


def test_seam_loop_start_puts_each_seams_forward_use_last() -> None:
    """The start found: every seam's forward use after its reversed one going round from it, else every reversed use
    last, 0 when already so, None without a seam used both ways; other edges are passed over."""
    from rbcad.occ.stepseams import seam_loop_start

    assert seam_loop_start([None, (0, False), None, (0, True)]) == 0
    assert seam_loop_start([(0, True), None, (0, False)]) == 1  # from 1: reversed (2), ..., forward (0) last
    # the holed sphere's loop as OpenCascade writes it: seam 0 (forward, reversed), hole, seam 1 (reversed, forward)
    loop = [(0, True), (0, False), None, (1, False), (1, True), None]
    start = seam_loop_start(loop)
    assert start == 1
    turned = loop[start:] + loop[:start]
    for seam in (0, 1):
        assert max(j for j, use in enumerate(turned) if use == (seam, True)) > turned.index((seam, False))
    # every forward use last is impossible here, every reversed use last is not
    assert seam_loop_start([(2, False), (0, True), (0, False), (1, True), (1, False), (2, True)]) == 1
    # three seams interleaved so that neither start exists
    assert seam_loop_start([(0, True), (1, False), (2, True), (0, False), (1, True), (2, False)]) is None
    assert seam_loop_start([None, None]) is None
    assert seam_loop_start([(0, True), None]) is None
