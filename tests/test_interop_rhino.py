"""rbcad curves and surfaces as Rhino NURBS through rhino3dm (issue 14, item 3): written to .3dm, read back by rhino3dm."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

from rbcad.kernel.curve import RationalCurve

rhino3dm = pytest.importorskip("rhino3dm", reason="rhino3dm is an extra ([exchange]); installed by scripts/test in both environments")

from rbcad.circles import arc, circle, quadratic_circle
from rbcad.circles.angular import angle_arc
from rbcad.errors import ParameterRangeError, ShapeError
from rbcad.interop.rhino import read_3dm, to_rhino, write_3dm
from rbcad.kernel.bezier import RationalBezier
from rbcad.kernel.surface import revolve

EPS = float(np.finfo(float).eps)


def _curve_points(curve: object, t: np.ndarray) -> np.ndarray:
    return np.array([[p.X, p.Y, p.Z] for p in (curve.PointAt(float(x)) for x in t)])  # type: ignore[attr-defined]


def _rbcad_points(curve: RationalCurve, t: np.ndarray) -> np.ndarray:
    points = np.asarray(curve(t), dtype=float)
    return np.c_[points, np.zeros(len(points))] if points.shape[1] == 2 else points


@pytest.mark.parametrize("degree", range(2, 13))
def test_circles_of_every_degree_evaluate_the_same_in_rhino(degree: int) -> None:
    """Homogeneous poles and the knots without their two end copies: openNURBS evaluates rbcad's circle within 8 ulps
    of its radius (measured <= 3.5), with rbcad's degree and domain; z = 0 for a 2-D curve."""
    curve = circle(degree)
    converted = to_rhino(curve)
    assert converted.IsValid and converted.IsRational and converted.Degree == degree
    assert (converted.Domain.T0, converted.Domain.T1) == (0.0, 1.0)
    t = np.linspace(0.0, 1.0, 257)
    assert float(np.max(np.abs(_curve_points(converted, t) - _rbcad_points(curve, t)))) <= 8 * EPS


def test_a_bspline_and_an_arc_keep_their_knots_and_parameters() -> None:
    for curve in (quadratic_circle(), angle_arc(0.3, 5.0, 4)):
        converted = to_rhino(curve)
        first, last = (float(v) for v in curve.domain)
        assert (first, last) == (converted.Domain.T0, converted.Domain.T1)
        assert [converted.Knots[i] for i in range(len(converted.Knots))] == [float(k) for k in curve.knots[1:-1]]
        t = np.linspace(first, last, 129)
        assert float(np.max(np.abs(_curve_points(converted, t) - _rbcad_points(curve, t)))) <= 8 * EPS


def test_a_revolved_surface_evaluates_the_same_in_rhino() -> None:
    profile = arc(math.pi / 2, 2, center=(3.0, 0.0))
    surface = revolve(profile, arc(math.pi / 2, 2))
    converted = to_rhino(surface)
    assert converted.IsValid and converted.IsRational and (converted.OrderU, converted.OrderV) == (3, 3)
    u = np.linspace(0.0, 1.0, 9)
    expected = surface(u, u)
    got = np.array(
        [
            [
                [converted.PointAt(float(a), float(b)).X, converted.PointAt(float(a), float(b)).Y, converted.PointAt(float(a), float(b)).Z]
                for b in u
            ]
            for a in u
        ]
    )
    assert float(np.max(np.abs(got - expected))) <= 8 * 4 * EPS  # 8 ulps of the size 4 (measured 4.5e-16)


def test_3dm_reads_back_with_its_layers_and_the_same_points(tmp_path: Path) -> None:
    """Written by ``File3dm.Write`` and read by ``File3dm.Read``: one layer per construction, its objects named after
    it, the same degree, rationality and points to the bit (openNURBS stores doubles as they are)."""
    objects = [
        ("quintic circle", circle(5)),
        ("quadratic circle", quadratic_circle()),
        ("torus patch", revolve(arc(1.0, 2, center=(3.0, 0.0)), arc(1.0, 2))),
    ]
    target = tmp_path / "circles.3dm"
    assert write_3dm(objects, target) == target
    assert not [p for p in tmp_path.iterdir() if p.name.endswith(".rbcad-tmp")]
    back = read_3dm(target)
    assert [name for name, _ in back] == [name for name, _ in objects]
    for (_, original), (_, read) in zip(objects[:2], back[:2]):
        assert isinstance(original, RationalCurve)  # the first two are the circles
        assert isinstance(read, rhino3dm.NurbsCurve) and read.IsRational and read.Degree == original.degree
        t = np.linspace(float(original.domain[0]), float(original.domain[1]), 65)
        assert np.array_equal(_curve_points(read, t), _curve_points(to_rhino(original), t))
    assert isinstance(back[2][1], rhino3dm.NurbsSurface)


def test_bad_input_gets_one_line_errors(tmp_path: Path) -> None:
    with pytest.raises(ShapeError, match="to_rhino takes an rbcad curve, RationalBezierSurface or RationalBSplineSurface"):
        to_rhino(3.0)
    with pytest.raises(ShapeError, match="this one has d = 4"):
        to_rhino(RationalBezier.from_homogeneous([[0, 0, 0, 0, 1], [1, 0, 0, 0, 1]]))
    with pytest.raises(ParameterRangeError, match="at least one"):
        write_3dm([], tmp_path / "empty.3dm")
    with pytest.raises(ParameterRangeError, match="layer name"):
        write_3dm([("", circle(5))], tmp_path / "unnamed.3dm")
    assert not list(tmp_path.iterdir())
    with pytest.raises(ParameterRangeError, match="rhino3dm can read"):
        read_3dm(tmp_path / "missing.3dm")
    (tmp_path / "junk.3dm").write_text("not a 3dm file")
    with pytest.raises(ParameterRangeError, match="rhino3dm can read"):
        read_3dm(tmp_path / "junk.3dm")
