"""Exact knot-insertion refinements (rbcad.kernel.refine), without OpenCascade."""

from __future__ import annotations

from fractions import Fraction

import numpy as np
import pytest

from rbcad import ParameterRangeError, RationalBezier, RationalBSpline, ShapeError, ZeroDenominatorError, circles
from rbcad.circles import registry
from rbcad.kernel.refine import positive_weights, trimmed


@pytest.mark.parametrize("x1, w2", [(0.0, 1 / 3), (0.0, 1.0), (0.3, 1.0), (-0.5, 0.7), (0.9, 2.0)])
def test_quartic_weights_after_one_knot_match_the_formula(x1: float, w2: float) -> None:
    """docs/maths.md §3: one knot at 1/2 gives (1, (1+x1)/2, (x1+w2)/2, (w2-x1)/2, (1-x1)/2, 1)."""
    spline = positive_weights(circles.quartic_circle(x1, w2))
    expected = [1, (1 + x1) / 2, (x1 + w2) / 2, (w2 - x1) / 2, (1 - x1) / 2, 1]
    assert np.allclose(spline.weights, expected, rtol=0, atol=4e-16)
    assert list(spline.knots) == [0, 0, 0, 0, 0, 0.5, 1, 1, 1, 1, 1]


def test_positive_weights_keeps_the_curve_to_a_few_ulps() -> None:
    """Knot insertion is exact in exact arithmetic; in float each inserted row is a convex combination,
    so the curve moves by a few ulps of its size (here: unit circles, 1e-15 absolute)."""
    for name, construction in registry.CONSTRUCTIONS.items():
        curve = construction.build()
        spline = positive_weights(curve)
        assert np.all(spline.weights > 0), name
        lo, hi = (float(v) for v in curve.domain)
        u = np.linspace(lo, hi, 4001)
        assert np.max(np.abs(spline(u) - curve(u))) <= 2e-15, name


def test_positive_weights_refuses_a_denominator_that_vanishes() -> None:
    through_infinity = RationalBezier.from_homogeneous([[0.0, 1.0, 1.0], [1.0, 0.0, -1.0], [2.0, -1.0, 1.0]])
    with pytest.raises(ZeroDenominatorError, match="point at\\s+infinity"):
        positive_weights(through_infinity)


def test_positive_weights_of_an_all_negative_curve_negates_the_rows() -> None:
    arc = circles.quadratic_arc(1.0)
    negated = RationalBezier.from_homogeneous(-arc.float_homogeneous)
    spline = positive_weights(negated)
    u = np.linspace(0, 1, 101)
    assert np.all(spline.weights > 0) and np.max(np.abs(spline(u) - arc(u))) <= 1e-15


def test_trimmed_is_the_same_curve_on_the_sub_interval() -> None:
    circle = circles.quadratic_circle()
    part = trimmed(circle, 0.1, 0.6)
    assert [float(v) for v in part.domain] == [0.1, 0.6]
    u = np.linspace(0.1, 0.6, 501)
    assert np.max(np.abs(part(u) - circle(u))) <= 2e-15
    assert part.is_clamped and not part.is_closed()


def test_trimmed_exact_stays_exact() -> None:
    circle = circles.quadratic_circle(exact=True)
    part = trimmed(circle, Fraction(1, 4), Fraction(3, 4))
    assert part.is_exact and list(part.domain) == [Fraction(1, 4), Fraction(3, 4)]
    assert part.beziers()[0].homogeneous.tolist() == circle.beziers()[1].homogeneous.tolist()


def test_trimmed_of_a_periodic_spline_and_of_a_bezier() -> None:
    periodic = RationalBSpline.from_beziers(circles.quadratic_circle().beziers(), [0, 1, 2, 3, 4], periodic=True)
    part = trimmed(periodic, 0.5, 3.5)
    u = np.linspace(0.5, 3.5, 301)
    assert np.max(np.abs(part(u) - periodic(u))) <= 2e-15
    arc = circles.arc(np.pi, 6)
    half = trimmed(arc, 0.0, 0.5)
    assert np.max(np.abs(half(np.linspace(0, 0.5, 101)) - arc(np.linspace(0, 0.5, 101)))) <= 2e-15


@pytest.mark.parametrize("first, last", [(0.6, 0.1), (-0.5, 0.5), (0.2, 1.5), (0.3, 0.3)])
def test_trimmed_refuses_parameters_outside_the_domain(first: float, last: float) -> None:
    with pytest.raises(ParameterRangeError, match="first and last must satisfy"):
        trimmed(circles.quadratic_circle(), first, last)


def test_one_curve_interface() -> None:
    """A Bézier curve and a spline answer the same questions (no isinstance anywhere)."""
    arc = circles.arc(np.pi, 6)
    circle = circles.circle(3)
    for curve in (arc, circle):
        pieces, intervals = curve.beziers(), curve.bezier_intervals()
        assert len(pieces) == len(intervals)
        spline = curve.to_bspline()
        u = np.linspace(0, 1, 101)
        assert np.max(np.abs(spline(u) - curve(u))) <= 1e-15
        assert spline.to_bspline() is spline
    assert circle.is_closed() and not arc.is_closed() and circles.circle(6).is_closed()
    assert [j.seam for j in circles.circle(6).continuity()] == [True]
    with pytest.raises(ShapeError, match="single point"):
        RationalBezier([[1.0, 2.0]]).to_bspline()


def test_trimmed_at_a_knot_given_with_rounding_noise_is_trimmed_at_the_knot() -> None:
    """An edge's range read from a file lands a few ulps off the knot: no sliver span of 1e-16 is made."""
    circle = circles.quadratic_circle()
    clean = trimmed(circle, 0.25, 0.75)
    for first, last in [(0.25 + 2 * np.spacing(0.25), 0.75), (0.25 - 3 * np.spacing(0.25), 0.75 + np.spacing(0.75))]:
        noisy = trimmed(circle, first, last)
        assert noisy.knots.tolist() == clean.knots.tolist() and np.array_equal(noisy.homogeneous, clean.homogeneous)
    with pytest.raises(ParameterRangeError, match="more than the knot tolerance apart"):
        trimmed(circle, 0.25, 0.25 + 4 * np.spacing(0.25))


@pytest.mark.parametrize("gap", [6.5e-9, 1e-6, 1e-3])
def test_trimmed_just_short_of_a_knot_keeps_the_curve(gap: float) -> None:
    """A degree-11 spline C^2 at the knot 1 (multiplicity 9), trimmed from just short of that knot: the part is the
    same curve (to 1e-13 of its poles' size) and keeps the knot's multiplicity.  Joining its Bézier spans anew found
    C^11 beside the 6.5e-9 span (OpenCascade's test data, trj3_s1-ct-203.stp: an edge's range 0.999999993525653 .. 2 on
    such a curve) and put a point 1.4e18 off."""
    rng = np.random.default_rng(7)
    degree = 11
    knots = np.r_[np.zeros(degree + 1), np.ones(9), np.full(degree + 1, 2.0)]
    rows = np.c_[rng.uniform(-10, 10, (len(knots) - degree - 1, 3)), rng.uniform(0.5, 2.0, len(knots) - degree - 1)]
    rows[:, :3] *= rows[:, 3:]
    curve = RationalBSpline(degree, rows, knots)
    first = 1.0 - gap
    part = trimmed(curve, first, 2.0)
    ts = np.linspace(first, 2.0, 41)
    assert np.max(np.abs(np.asarray(part(ts), dtype=float) - np.asarray(curve(ts), dtype=float))) <= 1e-13 * 10 * 20
    assert int(np.sum(np.asarray(part.knots, dtype=float) == 1.0)) == 9
