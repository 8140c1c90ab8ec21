"""rbcad curves as OpenCascade Geom_BSplineCurves (OCP 7.9 in .venv-cadquery, 8.0 in .venv).

Tolerance: OpenCascade and rbcad evaluate the same poles with different
(each a few-ulp accurate) algorithms, so points agree to ~2e-15 at radius 1
(about 9 ulp); the round trip rows -> poles/weights -> rows divides and
multiplies by the weight once, 2 ulp per entry.
"""

from __future__ import annotations

import subprocess
import sys
from collections.abc import Callable, Sequence
from typing import Any

import numpy as np
import pytest

pytest.importorskip("OCP")

from rbcad import (
    RationalBezier,
    RationalBSpline,
    ShapeError,
    ZeroDenominatorError,
    circles,
)
from rbcad.circles import registry
from rbcad.occ import curves
from rbcad.occ._compat import OCP_COLLECTIONS, Array1OfInteger, Array1OfPnt, Array1OfReal

CONSTRUCTIONS: dict[str, Callable[[], RationalBezier | RationalBSpline]] = {name: c.build for name, c in registry.CONSTRUCTIONS.items()}
CONSTRUCTIONS.update({f"circle({n})": (lambda n=n: circles.circle(n)) for n in range(2, 13)})
CONSTRUCTIONS.update({f"arc(4.5, {n})": (lambda n=n: circles.arc(4.5, n)) for n in (4, 7, 12)})


def occ_points(geom: Any, u: np.ndarray) -> np.ndarray:
    return np.array([[geom.Value(x).X(), geom.Value(x).Y(), geom.Value(x).Z()] for x in u])


def domain(curve: RationalBezier | RationalBSpline) -> np.ndarray:
    lo, hi = curve.domain if isinstance(curve, RationalBSpline) else (0.0, 1.0)
    return np.linspace(float(lo), float(hi), 257)


@pytest.mark.parametrize("name", CONSTRUCTIONS)
def test_every_construction_becomes_an_equal_occ_curve(name: str) -> None:
    curve = CONSTRUCTIONS[name]()
    u = domain(curve)
    expected = np.c_[curve(u), np.zeros(u.shape[0])]
    geom = curves.to_geom(curve)
    assert np.max(np.abs(occ_points(geom, u) - expected)) <= 2e-15
    back = curves.from_geom(geom)
    assert np.max(np.abs(back(u) - expected)) <= 2e-15
    if curve.is_closed():
        periodic = curves.to_geom(curve, periodic=True)
        assert periodic.IsPeriodic() and periodic.IsClosed()
        assert np.max(np.abs(occ_points(periodic, u) - expected)) <= 2e-15
        again = curves.from_geom(periodic)
        assert again.is_periodic and np.max(np.abs(again(u) - expected)) <= 2e-15


def test_vanishing_denominator_is_an_rbcad_error() -> None:
    through_infinity = RationalBezier.from_homogeneous([[0.0, 1.0, 1.0], [1.0, 0.0, -1.0], [2.0, -1.0, 1.0]])
    with pytest.raises(ZeroDenominatorError, match="point at\\s+infinity"):
        curves.to_geom(through_infinity)


def test_negative_denominator_everywhere_is_the_same_curve() -> None:
    arc = circles.quadratic_arc(1.0)
    flipped = RationalBezier.from_homogeneous(-arc.homogeneous)
    u = np.linspace(0, 1, 33)
    assert np.max(np.abs(occ_points(curves.to_geom(flipped), u)[:, :2] - arc(u))) <= 2e-15


def test_all_equal_weights_give_the_exact_curve() -> None:
    line = RationalBezier.from_homogeneous([[0.0, 0.0, 0.0, 2.0], [2.0, 4.0, 0.0, 2.0], [6.0, 0.0, 2.0, 2.0]])
    geom = curves.to_geom(line)
    assert not geom.IsRational()  # OpenCascade drops equal weights ...
    u = np.linspace(0, 1, 17)
    assert np.max(np.abs(occ_points(geom, u) - line(u))) <= 4e-15  # ... and the curve is unchanged


def test_bad_inputs() -> None:
    with pytest.raises(ShapeError, match="d = 1"):
        curves.to_geom(RationalBezier([[0.0], [1.0]]))
    with pytest.raises(ShapeError, match="closed"):
        curves.to_geom(circles.quadratic_arc(1.0), periodic=True)
    with pytest.raises(ShapeError, match="Geom_BSplineCurve"):
        curves.from_geom(object())


def test_edges_carry_the_curve() -> None:
    edge = curves.to_topods_edge(circles.circle(6))
    geom, first, last = curves.curve_of_edge(edge)
    assert (first, last) == (0.0, 1.0)
    assert curves.from_geom(geom).degree == 6


# ------------------------------------------------------------------ OCCT traps pinned
def _raw_geom(weights: Sequence[float]) -> Any:
    from OCP.Geom import Geom_BSplineCurve
    from OCP.gp import gp_Pnt

    poles, w = Array1OfPnt(1, 3), Array1OfReal(1, 3)
    for i, (p, wi) in enumerate(zip([(1, 0, 0), (1, 1, 0), (0, 1, 0)], weights)):
        poles.SetValue(i + 1, gp_Pnt(*p))
        w.SetValue(i + 1, wi)
    knots, mults = Array1OfReal(1, 2), Array1OfInteger(1, 2)
    for i in (1, 2):
        knots.SetValue(i, float(i - 1))
        mults.SetValue(i, 3)
    return Geom_BSplineCurve(poles, w, knots, mults, 2)


def test_trap_occ_rejects_weights_at_or_below_zero() -> None:
    """docs/opencascade.md: Geom_BSplineCurve raises Standard_ConstructionError for a weight <= 0."""
    with pytest.raises(Exception) as info:
        _raw_geom([1.0, 0.0, 1.0])
    assert "Standard_ConstructionError" in type(info.value).__name__ or "Weights" in str(info.value)
    with pytest.raises(Exception):  # noqa: B017 - OCP raises Standard_Failure subclasses, not an importable type
        _raw_geom([1.0, -0.5, 1.0])


def test_trap_all_equal_weights_are_not_rational() -> None:
    assert not _raw_geom([0.5, 0.5, 0.5]).IsRational()
    assert _raw_geom([1.0, 0.5, 1.0]).IsRational()


@pytest.mark.cli
def test_trap_weights_without_argument_aborts_on_ocp_8() -> None:
    """``Geom_BSplineCurve.Weights()`` corrupts the heap in OCP 8.0 (double free at exit); 7.9 is fine.

    rbcad reads weights with ``Weight(i)``.  If a new OCP fixes this, this test fails: drop the pin.
    """
    code = (
        "from rbcad import circles\nfrom rbcad.occ.curves import to_geom\n"
        "g = to_geom(circles.circle(6), representation='as-built')\nw = g.Weights()\nprint(w.Length())\n"
    )
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True)
    assert result.stdout.strip() == "7"
    if OCP_COLLECTIONS:
        assert result.returncode != 0, "OCP 8 no longer aborts after Weights(): remove the Weight(i) workaround pin"
    else:
        assert result.returncode == 0


def test_ocp_static_names_rbcad_calls_directly_exist() -> None:
    """Pins occ/_compat.py's claim: these static methods keep their ``_s`` name in OCP 7.9 and 8.0 alike,
    so rbcad calls them directly; only the downcasts and the collections differ (handled in _compat)."""
    from OCP.BRep import BRep_Tool
    from OCP.BRepBndLib import BRepBndLib
    from OCP.BRepGProp import BRepGProp
    from OCP.Message import Message
    from OCP.TopExp import TopExp
    from OCP.XCAFDoc import XCAFDoc_ShapeTool

    from rbcad.occ import _compat

    for owner, names in [
        (BRep_Tool, ["Curve", "Range", "Surface", "Degenerated", "Triangulation"]),
        (BRepGProp, ["VolumePropertiesGK", "SurfaceProperties"]),
        (BRepBndLib, ["Add"]),
        (TopExp, ["MapShapes"]),
        (Message, ["DefaultMessenger"]),
        (XCAFDoc_ShapeTool, ["GetShape"]),
    ]:
        for name in names:
            assert hasattr(owner, name + "_s"), f"{owner.__name__}.{name}_s is gone: move it into rbcad/occ/_compat.py"
    from OCP.BRepPrimAPI import BRepPrimAPI_MakeBox

    box = BRepPrimAPI_MakeBox(1.0, 2.0, 3.0).Shape()
    from OCP.TopAbs import TopAbs_EDGE, TopAbs_FACE, TopAbs_SHELL, TopAbs_SOLID
    from OCP.TopExp import TopExp_Explorer

    for kind, downcast, name in [
        (TopAbs_EDGE, _compat.topods_edge, "TopoDS_Edge"),
        (TopAbs_FACE, _compat.topods_face, "TopoDS_Face"),
        (TopAbs_SHELL, _compat.topods_shell, "TopoDS_Shell"),
        (TopAbs_SOLID, _compat.topods_solid, "TopoDS_Solid"),
    ]:
        assert type(downcast(TopExp_Explorer(box, kind).Current())).__name__ == name


def test_an_edge_across_the_seam_of_a_periodic_spline_is_read_as_it_runs() -> None:
    """A periodic B-spline edge whose range crosses the curve's seam ((0.9, 1.15) of a period [0, 1]: OpenCascade's
    test data has (0.975, 1.105), trj4_k1_top-md-203.stp) was refused by ``spline_of_edge`` (``ParameterRangeError``:
    ``rbcad check`` listed the edge as unreadable); it is read over two turns of the curve and trimmed, its points
    OpenCascade's to 1e-14 of the radius, and a circle's arc is still an exact circle."""
    import math

    import numpy as np
    from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeEdge
    from OCP.Geom import Geom_Circle
    from OCP.GeomConvert import GeomConvert
    from OCP.gp import gp_Ax2, gp_Dir, gp_Pnt

    from rbcad.analysis.recognize import classify_circle
    from rbcad.occ.curves import spline_of_edge

    circle = Geom_Circle(gp_Ax2(gp_Pnt(1, 2, 3), gp_Dir(0, 0, 1)), 5.0)
    curve = GeomConvert.CurveToBSplineCurve_s(circle)
    curve.SetPeriodic()
    knots = [curve.Knot(i) for i in range(1, curve.NbKnots() + 1)]
    scale = 1.0 / (knots[-1] - knots[0])
    for i in range(1, curve.NbKnots() + 1):  # the period [0, 1]
        curve.SetKnot(i, (knots[i - 1] - knots[0]) * scale)
    first, last = 0.9, 1.15
    edge = BRepBuilderAPI_MakeEdge(curve, first, last).Edge()
    spline = spline_of_edge(edge)
    assert spline is not None
    lo, hi = (float(v) for v in spline.domain)
    assert (lo, hi) == pytest.approx((first, last), abs=1e-15)
    ts = np.linspace(first, last, 11)
    mine = np.asarray(spline(ts), dtype=float)
    theirs = np.array([curve.Value(float(t)).Coord() for t in ts])
    assert np.max(np.abs(mine - theirs)) <= 1e-14 * 5.0 * 10
    fit = classify_circle(spline)
    assert fit.status == "exact" and fit.radius == pytest.approx(5.0, rel=1e-12)
    start, end = (np.array(curve.Value(t).Coord()[:2]) - [1.0, 2.0] for t in (first, last))
    turned = math.atan2(start[0] * end[1] - start[1] * end[0], start @ end) % (2 * math.pi)
    assert fit.sweep == pytest.approx(turned, rel=1e-9)


def test_circle_radius_reads_moved_copies_from_its_memo_and_tells_other_curves_apart() -> None:
    """``circle_radius`` certifies a B-spline circle once per curve up to moves (its memo's key is the poles' Gram
    matrix, the weights and the knots): a translated, rotated and mirrored copy give the radius (1e-12 relative), a
    scaled copy its own radius, and the same curve with one pole moved by 1e-6 of the radius is no circle."""
    from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeEdge, BRepBuilderAPI_Transform
    from OCP.gp import gp_Ax1, gp_Ax2, gp_Dir, gp_Pnt, gp_Trsf, gp_Vec

    from rbcad.circles import circle

    edge = curves.to_topods_edge(circle(8).scale(7.0).translate((1.0, 2.0)))
    moves = []
    for make in (
        lambda t: t.SetTranslation(gp_Vec(30.0, -4.0, 5.0)),
        lambda t: t.SetRotation(gp_Ax1(gp_Pnt(3, 1, 0), gp_Dir(1, 1, 1)), 0.7),
        lambda t: t.SetMirror(gp_Ax2(gp_Pnt(0, 0, 0), gp_Dir(1, 0, 0))),
    ):
        trsf = gp_Trsf()
        make(trsf)
        moves.append(BRepBuilderAPI_Transform(edge, trsf, True).Shape())
    assert curves.circle_radius(edge) == pytest.approx(7.0, rel=1e-12)
    for moved in moves:
        assert curves.circle_radius(moved) == pytest.approx(7.0, rel=1e-12)
    scaled = curves.to_topods_edge(circle(8).scale(9.0))
    assert curves.circle_radius(scaled) == pytest.approx(9.0, rel=1e-12)
    geom, _, _ = curves.curve_of_edge(edge)
    bent = geom.Copy()
    pole = bent.Pole(4)
    bent.SetPole(4, gp_Pnt(pole.X() + 7e-6, pole.Y(), pole.Z()))
    assert curves.circle_radius(BRepBuilderAPI_MakeEdge(bent).Edge(), "none") == "none"
