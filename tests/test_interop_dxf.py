"""rbcad curves as exact DXF SPLINEs through ezdxf (issue 14, item 4), read back by ezdxf; and the native route."""

from __future__ import annotations

import importlib.util
from pathlib import Path

import numpy as np
import pytest

ezdxf = pytest.importorskip("ezdxf", reason="ezdxf comes with build123d and with CadQuery")

from rbcad.circles import circle, quadratic_circle
from rbcad.circles.angular import angle_arc
from rbcad.errors import ParameterRangeError, ShapeError
from rbcad.interop.dxf import write_dxf
from rbcad.kernel.bezier import RationalBezier
from rbcad.kernel.bspline import RationalBSpline

EPS = float(np.finfo(float).eps)
needs_build123d = pytest.mark.skipif(importlib.util.find_spec("build123d") is None, reason="build123d lives in .venv (OCP 8.0)")


def _curves() -> list[tuple[str, RationalBezier | RationalBSpline]]:
    named = [(f"circle of degree {p}", circle(p)) for p in range(2, 11) if p != 4]  # the quartic: a pole at infinity
    return named + [("quadratic circle", quadratic_circle()), ("arc of degree 7", angle_arc(0.5, 4.0, 7))]


def test_splines_read_back_by_ezdxf_are_rbcads_own(tmp_path: Path) -> None:
    """Degree, knots and weights as written, to the bit; control points the divided-out rows, to the bit; ezdxf's own
    evaluation within 8 ulps of the radius (measured <= 2.5); one layer per construction."""
    objects = _curves()
    target = tmp_path / "circles.dxf"
    assert write_dxf(objects, target) == target
    assert not [p for p in tmp_path.iterdir() if p.name.endswith(".rbcad-tmp")]
    document = ezdxf.readfile(target)
    entities = list(document.modelspace())
    assert [e.dxftype() for e in entities] == ["SPLINE"] * len(objects)
    assert [e.dxf.layer for e in entities] == [name for name, _ in objects]
    for (_, original), entity in zip(objects, entities):
        curve = original if isinstance(original, RationalBSpline) else RationalBSpline.from_beziers([original], [0.0, 1.0])
        rows = np.asarray(curve.float_homogeneous, dtype=float)
        assert entity.dxf.degree == curve.degree
        assert list(entity.knots) == [float(k) for k in curve.knots]
        assert np.array_equal(np.asarray(entity.weights), rows[:, -1])
        assert np.array_equal(np.asarray(entity.control_points)[:, :2], rows[:, :2] / rows[:, -1:])
        first, last = (float(v) for v in curve.domain)
        t = np.linspace(first, last, 129)
        tool = entity.construction_tool()  # ezdxf evaluates on its own [0, 1] copy of the knots (the pin below)
        points = np.array(list(tool.points((t - first) / (last - first) * tool.max_t)))[:, :2]
        assert float(np.max(np.abs(points - curve(t)))) <= 8 * EPS


def test_trap_ezdxf_bspline_rescales_the_knots() -> None:
    """Pin: ``ezdxf.math.BSpline`` (what ``Spline.apply_construction_tool`` and ``construction_tool`` use) rescales a
    knot vector to [0, 1]: an arc on [0.5, 4] gets knots 0 .. 1, so rbcad stores the entity's knots itself."""
    from ezdxf.math import BSpline

    curve = angle_arc(0.5, 4.0, 7)
    rows = np.asarray(curve.float_homogeneous, dtype=float)
    tool = BSpline(rows[:, :2] / rows[:, -1:], order=8, knots=[float(k) for k in curve.knots], weights=list(rows[:, -1]))
    assert (tool.knots()[0], tool.knots()[-1], tool.max_t) == (0.0, 1.0, 1.0)


def test_bad_input_gets_one_line_errors(tmp_path: Path) -> None:
    with pytest.raises(ShapeError, match="takes RationalBezier or RationalBSpline"):
        write_dxf([("x", "circle")], tmp_path / "a.dxf")
    with pytest.raises(ShapeError, match="weights must be > 0 in a DXF SPLINE.* one of 0"):
        write_dxf([("quartic", circle(4))], tmp_path / "a.dxf")
    with pytest.raises(ShapeError, match="this curve has d = 4"):
        write_dxf([("x", RationalBezier.from_homogeneous([[0, 0, 0, 0, 1], [1, 0, 0, 0, 1]]))], tmp_path / "a.dxf")
    with pytest.raises(ShapeError, match="degree must be <= 10 for a DXF SPLINE.*got 11"):
        write_dxf([("x", circle(11))], tmp_path / "a.dxf")
    with pytest.raises(ParameterRangeError, match="at least one"):
        write_dxf([], tmp_path / "a.dxf")
    with pytest.raises(ParameterRangeError, match="layer name"):
        write_dxf([("  ", circle(5))], tmp_path / "a.dxf")
    assert not list(tmp_path.iterdir())


@needs_build123d
def test_trap_build123d_export_dxf_approximates_rational_splines(tmp_path: Path) -> None:
    """Pin: build123d 0.13's ``ExportDXF`` runs B-spline edges through ``Edge.to_splines()`` (degree 3, non-rational,
    1e-3): rbcad's quintic circle of radius 10 arrives as a cubic polynomial SPLINE, 3.4e-4 mm off (measured)."""
    from build123d import ExportDXF, Unit

    from rbcad.build123d.curves import circle_curve, to_wire

    exporter = ExportDXF(unit=Unit.MM)
    exporter.add_shape(to_wire(circle_curve(10.0, degree=5)))
    exporter.write(tmp_path / "b3d.dxf")
    (entity,) = list(ezdxf.readfile(tmp_path / "b3d.dxf").modelspace())
    assert entity.dxftype() == "SPLINE" and entity.dxf.degree == 3 and len(entity.weights) == 0
    tool = entity.construction_tool()
    points = np.array(list(tool.points(np.linspace(0.0, tool.max_t, 4001))))
    assert 1e-5 < float(np.max(np.abs(np.hypot(points[:, 0], points[:, 1]) - 10.0))) < 1e-3


@needs_build123d
def test_after_to_native_build123d_writes_circles_and_arcs(tmp_path: Path) -> None:
    """The laser cutter's route: a plate profile with rbcad circles (a whole hole and a rounded slot end), back to
    native with ``to_native``, then ``ExportDXF``: ``CIRCLE`` and ``ARC`` entities with the radii, read by ezdxf."""
    from build123d import ExportDXF, Unit

    from rbcad.build123d import to_native
    from rbcad.build123d.curves import arc_curve, circle_curve, to_wire

    hole = to_native(to_wire(circle_curve(4.0, degree=5)))
    end = to_native(to_wire(arc_curve(6.0, 0.0, 180.0, degree=5)))
    exporter = ExportDXF(unit=Unit.MM)
    exporter.add_shape([hole, end])
    exporter.write(tmp_path / "native.dxf")
    entities = list(ezdxf.readfile(tmp_path / "native.dxf").modelspace())
    kinds = sorted(e.dxftype() for e in entities)
    assert kinds == ["ARC", "CIRCLE"]
    radii = {e.dxftype(): e.dxf.radius for e in entities}
    assert radii["CIRCLE"] == pytest.approx(4.0, rel=1e-12) and radii["ARC"] == pytest.approx(6.0, rel=1e-12)
