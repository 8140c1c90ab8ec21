"""RationalBezier: evaluation accuracy, exact operations, derivatives, maps, errors.

Accuracy bound used throughout.  With positive weights,
:math:`\\sum_i B_i w_i |b_i| \\le W \\max_i |b_i|`, so evaluating
:math:`C = \\tilde X / W` in float64 has a forward error of at most about
``2 (n + 2)`` ulp of the coordinate scale ``max |b_i|``, whatever the
weights.  Tests allow ``4 (n + 2)`` ulp (a factor 2 for the rows' own
rounding); operations that recompute rows (elevation, splitting,
reparametrization) are compared with *exact* evaluation of the original curve.
"""

from __future__ import annotations

from collections.abc import Iterable
from fractions import Fraction

import numpy as np
import numpy.typing as npt
import pytest
import sympy as sp
from hypothesis import given
from hypothesis import strategies as st

from rbcad import (
    NonFiniteError,
    ParameterRangeError,
    RationalBezier,
    ShapeError,
    ZeroDenominatorError,
)
from tests.helpers import ulps
from tests.strategies import beziers, dyadic, scale_of


def exact_points(curve: RationalBezier, ts: Iterable[float | Fraction]) -> np.ndarray:
    return np.array([[float(v) for v in curve.evaluate_exact(Fraction(x))] for x in ts])


def bound(curve: RationalBezier) -> float:
    return 4 * (curve.degree + 2)


@given(beziers(), st.lists(dyadic, min_size=1, max_size=6))
def test_evaluation_matches_exact_evaluation(curve: RationalBezier, ts: list[float]) -> None:
    assert ulps(curve(np.array(ts)), exact_points(curve, ts), scale_of(curve)) <= bound(curve)


@given(beziers(max_degree=6), st.integers(1, 4), st.lists(dyadic, min_size=1, max_size=5))
def test_elevation_leaves_the_curve_unchanged(curve: RationalBezier, times: int, ts: list[float]) -> None:
    up = curve.elevate(times)
    assert up.degree == curve.degree + times
    assert ulps(up(np.array(ts)), exact_points(curve, ts), scale_of(curve)) <= bound(up)


@given(beziers(), st.integers(1, 63), st.lists(dyadic, min_size=1, max_size=5))
def test_split_leaves_the_curve_unchanged(curve: RationalBezier, j: int, ts: list[float]) -> None:
    s = j / 64  # dyadic: s*t and s + (1-s)*t are exact in float64
    left, right = curve.split(s)
    t = np.array(ts)
    assert ulps(left(t), exact_points(curve, s * t), scale_of(curve)) <= 2 * bound(curve)
    assert ulps(right(t), exact_points(curve, s + (1 - s) * t), scale_of(curve)) <= 2 * bound(curve)


@given(beziers(max_degree=6), st.sampled_from([0.25, 0.5, 2.0, 3.0, 7.0]), st.lists(dyadic, min_size=1, max_size=5))
def test_reparametrization_is_the_moebius_map(curve: RationalBezier, rho: float, ts: list[float]) -> None:
    new = curve.reparametrize(rho)
    mapped = [rho * Fraction(x) / (1 - Fraction(x) + rho * Fraction(x)) for x in ts]
    assert ulps(new(np.array(ts)), exact_points(curve, mapped), scale_of(curve)) <= bound(curve)


@given(beziers(), st.lists(dyadic, min_size=1, max_size=6))
def test_reversal(curve: RationalBezier, ts: list[float]) -> None:
    t = np.array(ts)
    assert ulps(curve.reversed()(t), curve(1 - t), scale_of(curve)) <= 2 * bound(curve)


def test_split_of_an_exact_curve_is_exact() -> None:
    quartic = RationalBezier.from_homogeneous([[1, 0, 1], [0, 1, 0], [-1, 0, Fraction(1, 3)], [0, -1, 0], [1, 0, 1]])
    left, right = quartic.split(Fraction(1, 3))
    assert left.is_exact and right.is_exact
    for x in [Fraction(0), Fraction(1, 7), Fraction(1, 2), Fraction(1)]:
        assert list(left.evaluate_exact(x)) == list(quartic.evaluate_exact(x / 3))
        assert list(right.evaluate_exact(x)) == list(quartic.evaluate_exact(Fraction(1, 3) + Fraction(2, 3) * x))
    pieces = quartic.subdivide([Fraction(1, 4), Fraction(1, 2)])
    assert len(pieces) == 3
    assert list(pieces[1].evaluate_exact(Fraction(1, 2))) == list(quartic.evaluate_exact(Fraction(3, 8)))


def test_elevating_the_talks_quartic_gives_its_quintic_exactly() -> None:
    third = Fraction(1, 3)
    quartic = RationalBezier.from_homogeneous([[1, 0, 1], [0, 1, 0], [-1, 0, third], [0, -1, 0], [1, 0, 1]])
    fifth = Fraction(1, 5)
    expected = [
        [1, 0, 1],
        [fifth, 4 * fifth, fifth],
        [-3 * fifth, 2 * fifth, fifth],
        [-3 * fifth, -2 * fifth, fifth],
        [fifth, -4 * fifth, fifth],
        [1, 0, 1],
    ]
    assert quartic.elevate().homogeneous.tolist() == expected


# ------------------------------------------------------------ derivatives
t_sym = sp.Symbol("t")


def exact_derivative(rows: list[list[Fraction]], order: int, x: Fraction) -> list[sp.Rational]:
    """The ``order``-th derivative at ``x`` of the rational Bézier curve of homogeneous ``rows``, exactly.

    The numerators N_k(t) = sum_i B_i(t) rows[i][k] and the weight W(t) = sum_i B_i(t) rows[i][-1] are sympy polynomials
    over the rationals; their Taylor coefficients at ``x``, n_j = N^(j)(x) / j! and w_j, give the quotient's by series
    division, c_j = (n_j - sum_{i=1..j} w_i c_{j-i}) / w_0, and the derivative is order! c_order."""
    n = len(rows) - 1
    basis = [sp.binomial(n, i) * t_sym**i * (1 - t_sym) ** (n - i) for i in range(n + 1)]
    at = sp.Rational(x)

    def taylor(column: int) -> list[sp.Rational]:
        poly = sp.Poly(sum(sp.Rational(r[column]) * b for r, b in zip(rows, basis)), t_sym)
        return [poly.diff((t_sym, j)).eval(at) / sp.factorial(j) for j in range(order + 1)]

    w = taylor(-1)
    derivative = []
    for column in range(len(rows[0]) - 1):
        c: list[sp.Rational] = []
        for j, n_j in enumerate(taylor(column)):
            c.append((n_j - sum(w[i] * c[j - i] for i in range(1, j + 1))) / w[0])
        derivative.append(sp.factorial(order) * c[order])
    return derivative


small = st.fractions(min_value=-4, max_value=4, max_denominator=5)
positive = st.fractions(min_value=Fraction(1, 2), max_value=3, max_denominator=5)


@st.composite
def exact_rows(draw: st.DrawFn) -> list[list[Fraction]]:
    n = draw(st.integers(1, 5))
    return [[draw(small) * w, draw(small) * w, w] for w in [draw(positive) for _ in range(n + 1)]]


@pytest.mark.slow
@given(exact_rows(), st.integers(1, 4), st.fractions(min_value=0, max_value=1, max_denominator=9))
def test_derivatives_match_exact_rational_arithmetic_at_rational_t(rows: list[list[Fraction]], order: int, x: Fraction) -> None:
    curve = RationalBezier.from_homogeneous(rows)
    exact = np.array([float(v) for v in exact_derivative(rows, order, x)])
    got = curve.derivative(float(x), order)
    # Derivatives: relative error ~1e-13 of the k-th derivative's size (a few ulps times
    # the amplification of the quotient rule), so compare against max(|exact|, scale).
    size = max(float(np.max(np.abs(exact))), 1.0)
    assert np.max(np.abs(got - exact)) <= 1e-12 * size


def test_derivative_beyond_the_degree_is_not_zero_for_a_rational_curve() -> None:
    arc = RationalBezier([[1, 0], [1, 1], [0, 1]], [1, np.sqrt(0.5), 1])
    assert np.linalg.norm(arc.derivative(0.3, 3)) > 0.1


# ------------------------------------------------------ points at infinity
@given(st.fractions(min_value=Fraction(1, 50), max_value=Fraction(49, 50), max_denominator=97))
def test_zero_weights_evaluate_finitely_where_w_is_not_zero(x: Fraction) -> None:
    quartic = RationalBezier.from_homogeneous([[1, 0, 1], [0, 1, 0], [-1, 0, Fraction(1, 3)], [0, -1, 0], [1, 0, 1]])
    point = quartic(float(x))
    assert np.all(np.isfinite(point))
    assert ulps(point, [float(v) for v in quartic.evaluate_exact(x)], 1.0) <= 24
    assert quartic.at_infinity.tolist() == [False, True, False, True, False]


def test_w_zero_where_a_point_is_asked_raises() -> None:
    # W(t) = (1-t)^2 - t^2 ... a line through a point at infinity at t = 1/2.
    line = RationalBezier.from_homogeneous([[0.0, 1.0], [1.0, 0.0], [2.0, -1.0]])
    assert line.denominator(0.5) == 0
    with pytest.raises(ZeroDenominatorError, match="W\\(t\\) = 0 at t = 0.5"):
        line(np.array([0.25, 0.5]))
    with pytest.raises(ZeroDenominatorError):
        line.derivative(0.5)
    with pytest.raises(ZeroDenominatorError):
        line.evaluate_exact(Fraction(1, 2))
    assert np.isfinite(line(0.25)).all()


# ---------------------------------------------------------- affine maps
def test_affine_maps_and_placement() -> None:
    arc = RationalBezier([[1, 0], [1, 1], [0, 1]], [1, np.sqrt(0.5), 1])
    ts = np.linspace(0, 1, 33)
    moved = arc.translate([2, -1]).scale(3, center=[2, -1]).rotate(np.pi / 2, center=[2, -1])
    expected = arc(ts) @ np.array([[0, 3], [-3, 0]]) + [2, -1]
    assert np.max(np.abs(moved(ts) - expected)) <= 8 * np.spacing(3.0)
    placed = arc.place(center=[1, 2, 3], normal=[1, 0, 0], xdir=[0, 1, 0])
    p = placed(ts)
    assert np.allclose(p[:, 0], 1, atol=0) and np.allclose(np.hypot(p[:, 1] - 2, p[:, 2] - 3), 1, atol=4e-16)
    space = placed.rotate(0.7, axis=[1, 0, 0], center=[1, 2, 3])
    assert np.allclose(np.hypot(space(ts)[:, 1] - 2, space(ts)[:, 2] - 3), 1, atol=1e-15)


def test_points_at_infinity_transform_as_directions() -> None:
    quartic = RationalBezier.from_homogeneous([[1, 0, 1], [0, 1, 0], [-1, 0, Fraction(1, 3)], [0, -1, 0], [1, 0, 1]])
    moved = quartic.translate([Fraction(5), Fraction(7)])
    assert moved.is_exact
    assert moved.homogeneous[1].tolist() == [0, 1, 0]  # a direction ignores translation
    assert list(moved.evaluate_exact(Fraction(1, 3))) == [v + d for v, d in zip(quartic.evaluate_exact(Fraction(1, 3)), (5, 7))]


def test_multiply_by_a_common_factor_keeps_curve_and_parametrization() -> None:
    arc = RationalBezier([[1, 0], [1, 1], [0, 1]], [1, np.sqrt(0.5), 1])
    cubic = arc.multiply([1.0, 2.0])
    assert cubic.degree == 3
    ts = np.linspace(0, 1, 17)
    assert ulps(cubic(ts), arc(ts), 1.0) <= 16
    assert not np.allclose(cubic.weights, arc.elevate().weights)


def test_points_and_weights_round_trip() -> None:
    curve = RationalBezier.from_homogeneous([[2.0, 0.0, 2.0], [0.0, 1.0, 0.0], [1.0, 1.0, 0.5]])
    again = RationalBezier(curve.points, curve.weights)
    assert np.array_equal(again.homogeneous, curve.homogeneous)
    assert curve.points.tolist() == [[1.0, 0.0], [0.0, 1.0], [2.0, 2.0]]


# ---------------------------------------------------------------- errors
@pytest.mark.parametrize(
    "points, weights, error, message",
    [
        ([[0, 0], [np.nan, 1]], None, NonFiniteError, "points must be finite"),
        ([[0, 0], [np.inf, 1]], None, NonFiniteError, "points must be finite"),
        ([0, 1, 2], None, ShapeError, "points must be 2-dimensional"),
        ([[0, 0], [1, 1]], [1, 2, 3], ShapeError, "one entry per point"),
        ([[0, 0], [1, 1]], [1, np.nan], NonFiniteError, "weights must be finite"),
        ([[0, 0], [1, 1]], [0, 0], ZeroDenominatorError, "every weight is zero"),
        ([["a", "b"]], None, ShapeError, "real numbers"),
    ],
)
def test_bad_construction(points: npt.ArrayLike, weights: npt.ArrayLike | None, error: type[Exception], message: str) -> None:
    with pytest.raises(error, match=message):
        RationalBezier(points, weights)


def test_bad_homogeneous_rows() -> None:
    with pytest.raises(ShapeError, match="d\\+1 >= 2 columns"):
        RationalBezier.from_homogeneous([[1.0], [2.0]])
    with pytest.raises(ShapeError, match="all zero"):
        RationalBezier.from_homogeneous([[0.0, 0.0], [0.0, 0.0]])
    with pytest.raises(ZeroDenominatorError, match="every weight is zero"):
        RationalBezier.from_homogeneous([[1.0, 0.0], [2.0, 0.0]])


def test_bad_parameters() -> None:
    arc = RationalBezier([[1, 0], [1, 1], [0, 1]], [1, np.sqrt(0.5), 1])
    with pytest.raises(ParameterRangeError, match=r"t must lie in \[0.0, 1.0\]"):
        arc(1.5)
    with pytest.raises(NonFiniteError):
        arc(np.nan)
    with pytest.raises(ParameterRangeError, match=r"strictly inside \(0, 1\)"):
        arc.split(1.0)
    with pytest.raises(ParameterRangeError, match="rho must be > 0"):
        arc.reparametrize(-1)
    with pytest.raises(ParameterRangeError, match="times must be >= 0"):
        arc.elevate(-1)
    with pytest.raises(ParameterRangeError, match="order must be an integer"):
        arc.derivative(0.5, 1.5)  # type: ignore[arg-type]  # not an integer, on purpose: the error is the test
    with pytest.raises(ParameterRangeError, match="strictly increasing"):
        arc.subdivide([0.5, 0.25])
    with pytest.raises(ShapeError, match="offset must have 2 entries"):
        arc.translate([1, 2, 3])
    with pytest.raises(ParameterRangeError, match="xdir must not be parallel"):
        arc.place(xdir=[0, 0, 1], normal=[0, 0, 1])
    with pytest.raises(ParameterRangeError, match="normal must be a non-zero"):
        arc.place(normal=[0, 0, 0])
    with pytest.raises(ShapeError, match="axis"):
        arc.rotate(1.0, axis=[0, 0, 1])
    with pytest.raises(ParameterRangeError, match="coefficients must not all be zero"):
        arc.multiply([0.0, 0.0])
    with pytest.raises(ParameterRangeError, match="factor must be non-zero"):
        arc.scale(0)


def test_vectorised_shapes() -> None:
    arc = RationalBezier([[1, 0, 0], [1, 1, 0], [0, 1, 0]], [1, np.sqrt(0.5), 1])
    assert arc(0.5).shape == (3,)
    assert arc(np.linspace(0, 1, 5)).shape == (5, 3)
    assert arc(np.zeros((0,))).shape == (0, 3)
    assert len(arc.derivatives(np.linspace(0, 1, 4), 2)) == 3
    assert arc.dim == 3 and arc.degree == 2 and not arc.is_exact


def test_degree_is_bounded_where_float_binomials_stay_finite() -> None:
    """C(n, k) overflows float64 beyond n = 1029: the kernel refuses degree > 1000 up front (elevate(2000) used to
    raise OverflowError at evaluation, elevate(10**6) ran for minutes)."""
    from rbcad.kernel.curve import MAX_KERNEL_DEGREE

    arc = RationalBezier([[1, 0], [1, 1], [0, 1]], [1, np.sqrt(0.5), 1])
    high = arc.elevate(MAX_KERNEL_DEGREE - 2)
    t = np.linspace(0, 1, 11)
    assert high.degree == MAX_KERNEL_DEGREE and np.max(np.abs(high(t) - arc(t))) <= 1e-13
    with pytest.raises(ParameterRangeError, match="times must be >= 0 and <= 998"):
        arc.elevate(2000)
    with pytest.raises(ParameterRangeError, match="times must be"):
        arc.elevate(10**6)
    with pytest.raises(ShapeError, match="degree must be <= 1000"):
        RationalBezier(np.zeros((1002, 2)) + [[1.0, 0.0]])
