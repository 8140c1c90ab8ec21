"""rbcad curves and surfaces handed to splipy (issue 14, item 1): the same NURBS, evaluated by splipy; .g2 by its writer."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

splipy = pytest.importorskip("splipy", reason="splipy is an extra ([iga]); installed by scripts/test in both environments")

from rbcad.circles import arc, circle, quadratic_circle
from rbcad.circles.angular import angle_arc
from rbcad.errors import ParameterRangeError, ShapeError
from rbcad.interop.splipy import read_g2, to_splipy, write_g2
from rbcad.kernel.bezier import RationalBezier
from rbcad.kernel.surface import revolve
from tests.helpers import examples

EPS = float(np.finfo(float).eps)


def _ulps(a: np.ndarray, b: np.ndarray, scale: float) -> float:
    """The largest difference in units of the last place of ``scale`` (the curve's size)."""
    return float(np.max(np.abs(np.asarray(a, dtype=float) - np.asarray(b, dtype=float)))) / (EPS * scale)


def _params(curve: object, count: int = 257) -> np.ndarray:
    first, last = (float(v) for v in getattr(curve, "domain", (0.0, 1.0)))
    return np.linspace(first, last, count)


@pytest.mark.parametrize("degree", range(2, 13))
def test_circles_of_every_degree_evaluate_the_same_in_splipy(degree: int) -> None:
    """Rows and knots are copied unchanged, so splipy's de Boor and rbcad's evaluation differ only by rounding:
    measured <= 3 ulps of the radius; asserted 8 (two evaluation orders of a degree-12 rational sum)."""
    curve = circle(degree)
    converted = to_splipy(curve)
    assert converted.rational and converted.order(0) == degree + 1 and converted.dimension == 2
    t = _params(curve)
    assert _ulps(converted.evaluate(t), curve(t), 1.0) <= 8


def test_a_bspline_keeps_its_knots_and_a_polynomial_is_not_rational() -> None:
    spline = quadratic_circle()
    converted = to_splipy(spline)
    assert list(converted.knots(0, with_multiplicities=True)) == [float(k) for k in spline.knots]
    t = _params(spline)
    assert _ulps(converted.evaluate(t), spline(t), 1.0) <= 8
    line = RationalBezier.from_homogeneous([[0.0, 0.0, 0.0, 1.0], [3.0, 4.0, 0.0, 1.0]])
    polynomial = to_splipy(line)
    assert not polynomial.rational and polynomial.dimension == 3
    assert np.allclose(polynomial.evaluate([0.0, 0.5, 1.0]), [[0.0, 0.0, 0.0], [1.5, 2.0, 0.0], [3.0, 4.0, 0.0]], rtol=0, atol=0)


@settings(max_examples=examples(40), deadline=None)
@given(
    start=st.floats(-10.0, 10.0),
    sweep=st.floats(0.05, 2 * math.pi),
    degree=st.integers(2, 12),
)
def test_any_arc_evaluates_the_same_in_splipy(start: float, sweep: float, degree: int) -> None:
    curve = angle_arc(start, start + sweep, degree)
    t = _params(curve, 65)
    assert _ulps(to_splipy(curve).evaluate(t), curve(t), 1.0) <= 8


def test_a_revolved_surface_evaluates_the_same_in_splipy() -> None:
    """A torus patch (a quarter circle of radius 1 about (3, 0) revolved by a quarter turn): splipy's surface at a
    17 x 17 grid is rbcad's within 8 ulps of its size 4 (measured <= 2)."""
    profile = arc(math.pi / 2, 2, center=(3.0, 0.0))
    surface = revolve(profile, arc(math.pi / 2, 2))
    converted = to_splipy(surface)
    assert converted.rational and converted.order() == (3, 3)
    u = v = np.linspace(0.0, 1.0, 17)
    assert _ulps(converted.evaluate(u, v), surface(u, v), 4.0) <= 8


def test_g2_written_by_splipy_reads_back_within_a_few_ulps(tmp_path: Path) -> None:
    """Written by ``splipy.io.G2`` and read back by it: the same kinds, degrees, knots and rationality; 16 significant
    digits (the pin below) leave the points within a few ulps (measured <= 3 of the radius; asserted 16)."""
    curves = [circle(5), quadratic_circle(), angle_arc(0.3, 2.0, 8)]
    target = tmp_path / "circles.g2"
    assert write_g2(curves, target) == target
    assert not [p for p in tmp_path.iterdir() if p.name.endswith(".rbcad-tmp")]
    back = read_g2(target)
    assert len(back) == 3
    for original, read in zip(curves, back):
        assert isinstance(read, splipy.Curve) and read.rational
        assert read.order(0) == original.degree + 1
        t = _params(original)
        assert _ulps(read.evaluate(t), original(t), 1.0) <= 16


def test_trap_splipy_g2_writes_16_significant_digits(tmp_path: Path) -> None:
    """Pin: splipy's G2 writer formats with ``%.16g``, one digit short of what gives every double back: 0.1 + 0.2
    (0.30000000000000004) is written as 0.3.  A future splipy that writes 17 digits makes this fail."""
    basis = splipy.BSplineBasis(2, [0.0, 0.0, 1.0, 1.0])
    line = splipy.Curve(basis, [[0.0, 0.0], [0.1 + 0.2, 1.0]])
    target = tmp_path / "line.g2"
    with splipy.io.G2(str(target)) as writer:
        writer.write(line)
    text = target.read_text()
    assert "0.30000000000000004" not in text and "0.3 1" in text
    with splipy.io.G2(str(target)) as reader:
        (back,) = reader.read()
    assert back.controlpoints[1, 0] == 0.3 != 0.1 + 0.2


def test_trap_splipy_g2_appends_its_suffix(tmp_path: Path) -> None:
    """Pin: ``splipy.io.G2(name)`` appends ``.g2`` to a name without it, so writing to ``x.tmp`` writes ``x.tmp.g2``
    (an atomic writer's temporary file stayed empty until rbcad wrote beside it, ``write_g2``)."""
    line = splipy.Curve(splipy.BSplineBasis(2, [0.0, 0.0, 1.0, 1.0]), [[0.0, 0.0], [1.0, 1.0]])
    with splipy.io.G2(str(tmp_path / "x.tmp")) as writer:
        writer.write(line)
    assert not (tmp_path / "x.tmp").exists() and (tmp_path / "x.tmp.g2").is_file()
    write_g2([circle(5)], tmp_path / "named.tmp")  # rbcad's own writer: the name as given, nothing beside it
    assert sorted(p.name for p in tmp_path.iterdir()) == ["named.tmp", "x.tmp.g2"]


def test_bad_input_gets_one_line_errors(tmp_path: Path) -> None:
    with pytest.raises(
        ShapeError, match="to_splipy takes an rbcad curve, RationalBezierSurface, RationalBSplineSurface or RationalBSplineVolume, got str"
    ):
        to_splipy("circle")
    with pytest.raises(ShapeError, match="this one has d = 4"):
        to_splipy(RationalBezier.from_homogeneous([[0, 0, 0, 0, 1], [1, 0, 0, 0, 1]]))
    with pytest.raises(ParameterRangeError, match=r"path must name a \.g2 file"):
        read_g2(tmp_path / "model.G2")
    with pytest.raises(ParameterRangeError, match="existing"):
        read_g2(tmp_path / "missing.g2")
    with pytest.raises(ParameterRangeError, match="at least one"):
        write_g2([], tmp_path / "empty.g2")
    assert not (tmp_path / "empty.g2").exists()
