"""rbcad.occ.evolved: a profile's closed B-spline edges cut as OpenCascade cuts its own circles (docs/opencascade.md §14)."""

from __future__ import annotations

import math
import subprocess
import sys

import pytest

pytest.importorskip("OCP")

from rbcad import circles
from rbcad.occ.evolved import PIECES, guarded, with_closed_edges_cut
from rbcad.occ.faces import planar_face
from rbcad.occ.measure import occ_area
from rbcad.occ.shapes import is_valid


def _edges(face: object) -> int:
    from OCP.TopAbs import TopAbs_EDGE
    from OCP.TopExp import TopExp_Explorer

    explorer, count = TopExp_Explorer(face, TopAbs_EDGE), 0
    while explorer.More():
        count, _ = count + 1, explorer.Next()
    return count


@pytest.mark.parametrize(("curve", "pieces"), [(circles.circle(8), PIECES), (circles.circle(5), PIECES), (circles.quadratic_circle(), 4)])
def test_a_closed_bspline_edge_is_cut_into_pieces_of_the_same_curve(curve: object, pieces: int) -> None:
    """One closed edge becomes three (or one per arc of the quadratic circle's four), the face with a hole valid, and
    OpenCascade's own area exact to 1e-14 (the same curve; measured <= 2e-16; the quadratic circle in one edge was
    5.6e-5 off, docs/opencascade.md §4)."""
    hole = curve.scale(0.25).place()  # type: ignore[attr-defined]
    face = planar_face(curve.place(), [hole])  # type: ignore[attr-defined]
    cut = with_closed_edges_cut(face)
    assert _edges(face) == 2 and _edges(cut) == 2 * pieces and is_valid(cut)
    assert abs(occ_area(cut) / (math.pi * (1 - 0.0625)) - 1) < 1e-14


def test_a_face_without_closed_bspline_edges_is_returned_as_it_is() -> None:
    from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeEdge, BRepBuilderAPI_MakeFace, BRepBuilderAPI_MakeWire
    from OCP.gp import gp_Ax2, gp_Circ, gp_Dir, gp_Pnt

    native = BRepBuilderAPI_MakeFace(
        BRepBuilderAPI_MakeWire(BRepBuilderAPI_MakeEdge(gp_Circ(gp_Ax2(gp_Pnt(0, 0, 0), gp_Dir(0, 0, 1)), 2.0)).Edge()).Wire()
    ).Face()
    assert with_closed_edges_cut(native) is native


@pytest.mark.cli
def test_a_guarded_tapered_prism_of_a_rational_disc_runs_where_the_plain_one_ends_the_process() -> None:
    """``LocOpe_DPrism`` on a face of one closed rbcad edge ends the process (the pin: tests/test_occ_measurable.py);
    :func:`guarded` cuts it first: in a child process, the draft is valid."""
    code = (
        "import sys, math\n"
        "from OCP.LocOpe import LocOpe_DPrism\n"
        "from rbcad import circles\n"
        "from rbcad.occ.evolved import guarded\n"
        "from rbcad.occ.faces import planar_face\n"
        "from rbcad.occ.shapes import is_valid\n"
        "face = planar_face(circles.circle(8).scale(5).place())\n"
        "make = guarded(LocOpe_DPrism, 0) if sys.argv[1] == 'guarded' else LocOpe_DPrism\n"
        "print(is_valid(make(face, 10.0, math.radians(5)).Shape()))\n"
    )
    guarded_run = subprocess.run([sys.executable, "-c", code, "guarded"], capture_output=True, text=True, timeout=120)
    assert guarded_run.returncode == 0 and guarded_run.stdout.strip() == "True", guarded_run.stderr[-2000:]
    plain = subprocess.run([sys.executable, "-c", code, "plain"], capture_output=True, text=True, timeout=120)
    assert plain.returncode < 0


def test_guarded_keeps_the_constructors_name() -> None:
    from OCP.LocOpe import LocOpe_DPrism

    assert guarded(LocOpe_DPrism, 0).__name__ == "LocOpe_DPrism"


def test_guard_replaces_both_constructors_once() -> None:
    """:func:`guard` puts the guarded constructors in a module's namespace; a second call keeps them as they are, and
    a module without them is left alone."""
    import types

    from OCP.BRepFeat import BRepFeat_MakeDPrism
    from OCP.LocOpe import LocOpe_DPrism

    from rbcad.occ.evolved import guard

    module = types.SimpleNamespace(BRepFeat_MakeDPrism=BRepFeat_MakeDPrism, LocOpe_DPrism=LocOpe_DPrism)
    guard(module)
    first = (module.BRepFeat_MakeDPrism, module.LocOpe_DPrism)
    assert all(getattr(c, "rbcad_guarded", False) for c in first) and first[0] is not BRepFeat_MakeDPrism
    guard(module)
    assert (module.BRepFeat_MakeDPrism, module.LocOpe_DPrism) == first
    empty = types.SimpleNamespace()
    guard(empty)
    assert vars(empty) == {}


def _disc_face(z: float, normal: float, native: bool, reversed_: bool = False) -> object:
    """A disc of radius 5 at height ``z`` whose plane's normal is ``normal`` * z: a native circle or an rbcad one."""
    from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeEdge, BRepBuilderAPI_MakeFace, BRepBuilderAPI_MakeWire
    from OCP.Geom import Geom_Circle
    from OCP.gp import gp_Ax2, gp_Dir, gp_Pnt

    from rbcad.occ._compat import topods_face

    if native:
        edge = BRepBuilderAPI_MakeEdge(Geom_Circle(gp_Ax2(gp_Pnt(0, 0, z), gp_Dir(0, 0, normal)), 5.0)).Edge()
    else:
        curve = circles.circle(8).scale(5).place((0, 0, z), (0, 0, normal), (1, 0, 0))
        from rbcad.occ.curves import to_topods_edge

        edge = to_topods_edge(curve)
    face = BRepBuilderAPI_MakeFace(BRepBuilderAPI_MakeWire(edge).Wire(), True).Face()
    return topods_face(face.Reversed()) if reversed_ else face


@pytest.mark.parametrize(("z", "normal", "reversed_"), [(10.0, 1.0, False), (10.0, -1.0, False), (10.0, 1.0, True), (0.0, 1.0, False)])
@pytest.mark.parametrize("fuse", [0, 1])
def test_an_untapered_draft_prism_of_an_rbcad_disc_is_the_straight_prism_the_native_one_is(
    z: float, normal: float, reversed_: bool, fuse: int
) -> None:
    """``BRepFeat_MakeDPrism`` at angle 0 on an rbcad disc becomes ``BRepFeat_MakePrism`` along the plane's normal:
    on a box, ``Perform(5)`` gives the volume the draft prism gives the native disc (the same direction, whatever the
    face's orientation; 1e-12: OpenCascade's own volume of each), built on the native twins and handed back with the
    wall an extrusion of the rbcad circle (no native circle or cylinder left)."""
    from OCP.BRepFeat import BRepFeat_MakeDPrism
    from OCP.BRepPrimAPI import BRepPrimAPI_MakeBox
    from OCP.Geom import Geom_BSplineCurve, Geom_SurfaceOfLinearExtrusion
    from OCP.gp import gp_Pnt
    from OCP.TopoDS import TopoDS_Face

    from rbcad.occ.evolved import straight_where_untapered
    from rbcad.occ.measure import occ_volume

    base = BRepPrimAPI_MakeBox(gp_Pnt(-20, -20, 0), 40, 40, 10).Shape()
    native = BRepFeat_MakeDPrism(base, _disc_face(z, normal, True, reversed_), TopoDS_Face(), 0.0, fuse, False)
    native.Perform(5.0)
    make = straight_where_untapered(guarded(BRepFeat_MakeDPrism, 1))
    ours = make(base, _disc_face(z, normal, False, reversed_), TopoDS_Face(), 0.0, fuse, False)
    from OCP.BRep import BRep_Tool
    from OCP.TopAbs import TopAbs_EDGE, TopAbs_FACE

    from rbcad.occ.shapes import distinct
    from rbcad.occ.twins import TwinPrism

    assert isinstance(ours, TwinPrism)
    ours.Perform(5.0)
    assert ours.IsDone() and is_valid(ours.Shape())
    assert abs(occ_volume(ours.Shape()) - occ_volume(native.Shape())) < 1e-12 * occ_volume(native.Shape())
    kinds = sorted(type(BRep_Tool.Surface_s(f)).__name__ for f in distinct(ours.Shape(), TopAbs_FACE))
    twin = sorted(
        type(BRep_Tool.Surface_s(f)).__name__.replace("CylindricalSurface", "SurfaceOfLinearExtrusion")
        for f in distinct(native.Shape(), TopAbs_FACE)
    )
    assert set(kinds) == set(twin)  # the draft prism cuts a native wall in three, the straight prism does not
    walls = [BRep_Tool.Surface_s(f) for f in distinct(ours.Shape(), TopAbs_FACE)]
    assert all(isinstance(w.BasisCurve(), Geom_BSplineCurve) for w in walls if isinstance(w, Geom_SurfaceOfLinearExtrusion))
    assert not [e for e in distinct(ours.Shape(), TopAbs_EDGE) if type(BRep_Tool.Curve_s(e, 0.0, 0.0)).__name__ == "Geom_Circle"]


def test_a_tapered_or_native_draft_prism_stays_the_draft_prism() -> None:
    """A draft angle, or a profile without a B-spline edge: the draft prism (guarded) as before."""
    from OCP.BRepFeat import BRepFeat_MakeDPrism
    from OCP.BRepPrimAPI import BRepPrimAPI_MakeBox
    from OCP.TopoDS import TopoDS_Face

    from rbcad.occ.evolved import straight_where_untapered

    base = BRepPrimAPI_MakeBox(1.0, 1.0, 1.0).Shape()
    make = straight_where_untapered(guarded(BRepFeat_MakeDPrism, 1))
    assert isinstance(make(base, _disc_face(1.0, 1.0, True), TopoDS_Face(), 0.0, 0, False), BRepFeat_MakeDPrism)
    assert isinstance(make(base, _disc_face(1.0, 1.0, False), TopoDS_Face(), math.radians(5), 0, False), BRepFeat_MakeDPrism)
