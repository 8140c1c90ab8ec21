"""RationalBSpline: evaluation, knot insertion, Bézier extraction, joining, periodic form, continuity."""

from __future__ import annotations

import re
from fractions import Fraction

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from rbcad import (
    KnotVectorError,
    NonFiniteError,
    ParameterRangeError,
    RationalBezier,
    RationalBSpline,
    ShapeError,
    ZeroDenominatorError,
)
from tests.helpers import ulps
from tests.strategies import coordinate, weight

S = np.sqrt(0.5)
CORNERS = [(1, 0), (1, 1), (0, 1), (-1, 1), (-1, 0), (-1, -1), (0, -1), (1, -1), (1, 0)]
CIRCLE_ROWS = np.array([[x * w, y * w, w] for (x, y), w in zip(CORNERS, [1, S, 1, S, 1, S, 1, S, 1])])
CIRCLE_KNOTS = [0, 0, 0, 1, 1, 2, 2, 3, 3, 4, 4, 4]


def circle() -> RationalBSpline:
    return RationalBSpline(2, CIRCLE_ROWS, CIRCLE_KNOTS)


@st.composite
def splines(draw: st.DrawFn) -> RationalBSpline:
    p = draw(st.integers(1, 5))
    interior = draw(st.lists(st.integers(1, 7), min_size=0, max_size=6).map(sorted))
    # cap multiplicities at p
    capped = [k for i, k in enumerate(interior) if interior[: i + 1].count(k) <= p]
    knots = [0.0] * (p + 1) + [k / 8 for k in capped] + [1.0] * (p + 1)
    n = len(knots) - p - 1
    d = draw(st.integers(1, 3))
    pts = np.array(draw(st.lists(st.lists(coordinate, min_size=d, max_size=d), min_size=n, max_size=n)))
    w = np.array(draw(st.lists(weight, min_size=n, max_size=n)))
    return RationalBSpline(p, np.c_[pts * w[:, None], w], knots)


def scale(spline: RationalBSpline) -> float:
    return max(1.0, float(np.max(np.abs(spline.points))))


grid = np.linspace(0, 1, 257)


@given(splines(), st.integers(1, 127), st.integers(1, 3))
def test_knot_insertion_leaves_the_curve_unchanged(spline: RationalBSpline, j: int, times: int) -> None:
    u = j / 128
    s = sum(1 for k in spline.knots if k == u)
    times = min(times, spline.degree - s)
    if times < 1:
        return
    new = spline.insert_knot(u, times)
    assert new.homogeneous.shape[0] == spline.homogeneous.shape[0] + times
    assert ulps(new(grid), spline(grid), scale(spline)) <= 16 * (spline.degree + 2)


@given(splines())
def test_bezier_extraction_and_rejoining(spline: RationalBSpline) -> None:
    pieces = spline.beziers()
    intervals = spline.bezier_intervals()
    assert len(pieces) == len(intervals)
    for piece, (a, b) in zip(pieces, intervals):
        local = np.linspace(0, 1, 17)
        assert ulps(piece(local), spline(a + (b - a) * local), scale(spline)) <= 16 * (spline.degree + 2)
    breaks = [intervals[0][0]] + [b for _, b in intervals]
    joined = RationalBSpline.from_beziers(pieces, breaks)
    assert ulps(joined(grid), spline(grid), scale(spline)) <= 32 * (spline.degree + 2)
    # Rejoining never needs more knots than the original; it needs fewer only when the
    # drawn rows happen to be smoother than the knots (e.g. collinear homogeneous rows).
    for value in set(joined.knots.tolist()):
        assert joined.knots.tolist().count(value) <= spline.knots.tolist().count(value)


def test_rejoining_generic_pieces_recovers_the_knot_vector() -> None:
    rng = np.random.default_rng(3)
    knots = [0, 0, 0, 0, 0.25, 0.5, 0.5, 0.75, 0.75, 0.75, 1, 1, 1, 1]
    spline = RationalBSpline(3, np.c_[rng.normal(size=(10, 3)), rng.uniform(0.5, 2, 10)], knots)
    intervals = spline.bezier_intervals()
    joined = RationalBSpline.from_beziers(spline.beziers(), [0] + [b for _, b in intervals])
    assert joined.knots.tolist() == knots
    assert ulps(joined(grid), spline(grid), scale(spline)) <= 64


def test_from_beziers_reduces_only_where_really_smooth() -> None:
    bez = RationalBezier([[0, 0], [1, 2], [3, 1], [4, 0]], [1, 2, 0.5, 1])
    left, right = bez.split(0.5)
    one = RationalBSpline.from_beziers([left, right])
    assert one.homogeneous.shape[0] == 4 and list(one.knots) == [0, 0, 0, 0, 2, 2, 2, 2]
    ts = np.linspace(0, 1, 33)
    assert ulps(one(2 * ts), bez(ts), 4.0) <= 32
    kink = RationalBezier.from_homogeneous(np.r_[left.homogeneous[-1:], [[3, 3, 1], [5, 5, 1], [6, 0, 1]]])
    kinked = RationalBSpline.from_beziers([left, kink])
    assert list(kinked.knots) == [0, 0, 0, 0, 1, 1, 1, 2, 2, 2, 2]


def test_from_beziers_exact_pieces_and_scaled_rows() -> None:
    # The same point as a row times 2: the factor is divided out.
    a = RationalBezier.from_homogeneous([[Fraction(0), Fraction(0), Fraction(1)], [Fraction(1), Fraction(1), Fraction(1)]])
    b = RationalBezier.from_homogeneous([[Fraction(2), Fraction(2), Fraction(2)], [Fraction(4), Fraction(0), Fraction(2)]])
    joined = RationalBSpline.from_beziers([a, b])
    assert joined.is_exact
    assert joined.homogeneous[2].tolist() == [2, 0, 1]


def test_from_beziers_rejects_a_gap() -> None:
    a = RationalBezier([[0, 0], [1, 1]])
    b = RationalBezier([[1, 1.001], [2, 0]])
    with pytest.raises(ShapeError, match="do not join"):
        RationalBSpline.from_beziers([a, b])
    with pytest.raises(ShapeError, match="at least one"):
        RationalBSpline.from_beziers([])
    with pytest.raises(ShapeError, match="same dimension"):
        RationalBSpline.from_beziers([a, RationalBezier([[1, 1, 0], [2, 0, 0]])])
    with pytest.raises(ShapeError, match="breakpoints must have"):
        RationalBSpline.from_beziers([a], [0, 1, 2])


def test_quadratic_circle_spline_accuracy_and_continuity() -> None:
    c = circle()
    u = np.linspace(0, 4, 40001)
    assert np.max(np.abs(np.hypot(*c(u).T) - 1)) <= 2 * np.spacing(1.0)
    report = c.continuity()
    assert [j.parameter for j in report] == [1, 2, 3, 0]
    assert report[-1].seam
    for joint in report:
        assert joint.multiplicity == 2
        assert joint.homogeneous == 0  # double knots: (X~, Y~, W) has a corner...
        assert joint.parametric == 1  # ...but the circle is C1 in its parameter
        assert joint.geometric == 2  # and curvature-continuous
    assert c.is_closed() and c.is_clamped and not c.is_periodic


def test_periodic_circle() -> None:
    arcs = circle().beziers()
    periodic = RationalBSpline.from_beziers(arcs, periodic=True)
    assert periodic.is_periodic and not periodic.is_clamped
    rows, flat = periodic.periodic_data()
    assert rows.shape == (8, 3) and list(flat) == [0, 1, 1, 2, 2, 3, 3, 4, 4]
    u = np.linspace(0, 4, 4001)
    assert ulps(periodic(u), circle()(u), 1.0) <= 4
    again = RationalBSpline.periodic(2, rows, flat)
    assert np.array_equal(again(u), periodic(u))
    inserted = periodic.insert_knot(0.3)
    assert inserted.is_periodic and inserted.periodic_data()[0].shape == (9, 3)
    assert ulps(inserted(u), periodic(u), 1.0) <= 8
    assert ulps(periodic.reversed()(u), periodic(4 - u), 1.0) <= 8
    assert ulps(periodic.clamped()(u), periodic(u), 1.0) <= 8
    assert periodic.continuity()[-1].seam


def test_periodic_reduces_a_smooth_seam() -> None:
    # A uniform periodic cubic: every knot simple, the seam as smooth as the rest.
    rng = np.random.default_rng(7)
    rows = np.c_[rng.normal(size=(6, 2)), rng.uniform(0.5, 2, 6)]
    spline = RationalBSpline.periodic(3, rows, np.arange(7.0))
    rebuilt = RationalBSpline.from_beziers(spline.beziers(), np.arange(7.0), periodic=True)
    assert np.allclose(rebuilt.periodic_data()[0], rows, rtol=0, atol=1e-13)
    assert list(rebuilt.periodic_data()[1]) == list(np.arange(7.0))
    seam = spline.continuity()[-1]
    assert seam.seam and seam.homogeneous == 2 and seam.parametric == 2


def test_exact_spline_operations_stay_exact() -> None:
    rows = [[Fraction(x * w), Fraction(y * w), Fraction(w)] for (x, y), w in zip(CORNERS[:3], [1, 1, 1])]
    s = RationalBSpline(2, rows, [0, 0, 0, 1, 1, 1])
    inserted = s.insert_knot(Fraction(1, 3))
    assert inserted.is_exact and inserted.knots[3] == Fraction(1, 3)
    assert all(piece.is_exact for piece in inserted.beziers())


def test_derivatives_against_finite_differences() -> None:
    c = circle()
    u = np.array([0.3, 1.7, 2.2, 3.9])
    h = 1e-6
    numeric = (c(u + h) - c(u - h)) / (2 * h)
    assert np.allclose(c.derivative(u, 1), numeric, atol=1e-8)
    numeric2 = (c.derivative(u + h) - c.derivative(u - h)) / (2 * h)
    assert np.allclose(c.derivative(u, 2), numeric2, atol=1e-6)


@pytest.mark.parametrize(
    "degree, rows, knots, error, message",
    [
        (2, CIRCLE_ROWS, CIRCLE_KNOTS[:-1], KnotVectorError, "N + p + 1"),
        (2, CIRCLE_ROWS, [0, 0, 0, 1, 1, 2, 2, 3, 3, 4, 4, 3.5], KnotVectorError, "non-decreasing"),
        (2, CIRCLE_ROWS, [0, 0, 0, 1, 1, 1, 2, 3, 3, 4, 4, 4], KnotVectorError, "multiplicity 3"),
        (2, CIRCLE_ROWS, [0, 0, 0, 1, 1, 2, 2, 3, 3, 4, 4, np.nan], KnotVectorError, "finite"),
        (2, CIRCLE_ROWS, [0.0] * 12, KnotVectorError, "positive length"),
        (0, CIRCLE_ROWS, CIRCLE_KNOTS, ParameterRangeError, "degree must lie in [1, 1000]"),
        (2, CIRCLE_ROWS[:2], [0, 0, 0, 1, 1], ShapeError, "at least 3 rows"),
        (2, np.where(CIRCLE_ROWS == 1, np.inf, CIRCLE_ROWS), CIRCLE_KNOTS, NonFiniteError, "finite"),
    ],
)
def test_bad_splines(degree: int, rows: np.ndarray, knots: list[float], error: type[Exception], message: str) -> None:
    with pytest.raises(error, match=re.escape(message)):
        RationalBSpline(degree, rows, knots)


def test_bad_spline_calls() -> None:
    c = circle()
    with pytest.raises(ParameterRangeError, match=r"u must lie in \[0.0, 4.0\]"):
        c(4.5)
    with pytest.raises(ParameterRangeError, match="strictly inside the domain"):
        c.insert_knot(0)
    with pytest.raises(ParameterRangeError, match="times must be <= 0"):
        c.insert_knot(1.0)
    with pytest.raises(ShapeError, match="not periodic"):
        c.periodic_data()
    line = RationalBSpline(1, [[0.0, 1.0], [1.0, -1.0]], [0, 0, 1, 1])
    with pytest.raises(ZeroDenominatorError):
        line(0.5)


@given(splines(), st.integers(0, 3))
def test_piecewise_evaluation_matches_de_boor(spline: RationalBSpline, order: int) -> None:
    """The public (span-by-span Bézier) evaluator against the NURBS Book's de Boor basis (A2.2)."""
    from rbcad._hazmat import bspline as hazmat

    lifted = hazmat.evaluate(spline.degree, spline.knots, spline.homogeneous, grid)
    assert ulps(spline.homogeneous_at(grid), lifted, float(np.max(np.abs(spline.homogeneous)))) <= 32 * (spline.degree + 2)
    p, knots, rows = spline.degree, spline.knots, spline.homogeneous
    for _ in range(order):
        if p == 0:
            return
        p, knots, rows = hazmat.derivative_rows(p, knots, rows)
    derivative = hazmat.evaluate(p, knots, rows, grid)
    w = spline.homogeneous_at(grid)[:, -1]
    assert np.all(w > 0)
    # compare homogeneous derivatives through the rational ones' numerators is overkill; check order 1 directly
    if order == 1:
        c = spline(grid)
        expected = (derivative[:, :-1] - derivative[:, -1:] * c) / w[:, None]
        size = max(1.0, float(np.max(np.abs(expected))))
        assert np.max(np.abs(spline.derivative(grid, 1) - expected)) <= 1e-12 * size


@st.composite
def periodic_splines(draw: st.DrawFn) -> RationalBSpline:
    """A periodic spline of degree 1..5 on breakpoints offset + step * i (inexact floats: the seam is not a round number)."""
    p = draw(st.integers(1, 5))
    n = draw(st.integers(max(p, 2), 12))
    offset = draw(st.sampled_from([0.0, 0.1, -3.7, 1e3 / 3]))
    step = draw(st.sampled_from([1.0, 0.3, 1 / 7]))
    flat = offset + step * np.arange(n + 1.0)
    rng = np.random.default_rng(draw(st.integers(0, 2**32 - 1)))  # generic rows: no joint smoother than its knot
    pts, w = rng.uniform(-10, 10, (n, 2)), rng.uniform(0.25, 4, n)
    return RationalBSpline.periodic(p, np.c_[pts * w[:, None], w], flat)


@given(periodic_splines())
def test_periodic_pieces_rejoin_into_the_same_periodic_spline(spline: RationalBSpline) -> None:
    """beziers() then from_beziers(periodic=True) (a three-lap chain whose seams are breakpoints[0] + k * period)."""
    values, _ = spline.breakpoints()
    pieces = spline.beziers()
    assert len(pieces) == values.shape[0] - 1
    joined = RationalBSpline.from_beziers(pieces, values, periodic=True)
    assert joined.is_periodic
    lo, hi = (float(v) for v in spline.domain)
    u = np.linspace(lo, hi, 257)
    size = float(np.max(np.abs(spline.points)))
    assert ulps(joined(u), spline(u), max(size, 1.0)) <= 64 * (spline.degree + 2)
    # generic rows: the knots come back, as the values given (every simple knot is only C^(p-1) in general)
    assert joined.periodic_data()[1].tolist() == spline.periodic_data()[1].tolist()
    assert np.allclose(joined.periodic_data()[0], spline.periodic_data()[0], rtol=0, atol=1e-12 * max(size, 1.0))
    clamped = spline.clamped()
    assert clamped.is_clamped and ulps(clamped(u), spline(u), max(size, 1.0)) <= 64 * (spline.degree + 2)


@pytest.mark.parametrize("pieces", [300, 3000])
def test_beziers_and_from_beziers_of_many_pieces_give_the_spline_back(pieces: int) -> None:
    """beziers() is one pass (NURBS Book A5.6) and from_beziers removes knots on O(p) windows; the round trip of a
    periodic cubic of ``pieces`` random rational spans gives its rows back to 1e-12 (absolute, rows of size ~1:
    knot removal solves for the poles span by span, each step a few ULPs).  That the time grows linearly with the
    pieces is measured by ``scripts/bench_scaling.py`` (RESULTS.md section 9), not asserted here."""
    rng = np.random.default_rng(5)
    rows = np.c_[rng.normal(size=(pieces, 2)), rng.uniform(0.5, 2, pieces)]
    spline = RationalBSpline.periodic(3, rows, np.arange(pieces + 1.0))
    beziers = spline.beziers()
    joined = RationalBSpline.from_beziers(beziers, np.arange(pieces + 1.0), periodic=True)
    assert len(beziers) == pieces and np.allclose(joined.periodic_data()[0], rows, rtol=0, atol=1e-12)


def test_exact_bezier_extraction_in_one_pass() -> None:
    """The decomposition on exact rows and knots: pieces equal to the ones from inserting every knot p times."""
    p = 3
    knots = [Fraction(0)] * 4 + [Fraction(1, 3), Fraction(1, 2), Fraction(1, 2), Fraction(3, 4)] + [Fraction(1)] * 4
    rows = [[Fraction(i * i), Fraction(i + 1), Fraction(i % 3 + 1)] for i in range(8)]
    spline = RationalBSpline(p, rows, knots)
    refined = spline
    for u in (Fraction(1, 3), Fraction(1, 2), Fraction(3, 4)):
        s = sum(1 for k in refined.knots if k == u)
        if s < p:
            refined = refined.insert_knot(u, p - s)
    expected = [refined.homogeneous[i * p : i * p + p + 1] for i in range(4)]
    pieces = spline.beziers()
    assert all(piece.is_exact for piece in pieces)
    assert [piece.homogeneous.tolist() for piece in pieces] == [e.tolist() for e in expected]


def test_periodic_join_whose_seam_is_no_knot() -> None:
    """A closed chain cut in the middle of a span: the seam is C^p, not a knot, so the period starts at the next knot."""
    rng = np.random.default_rng(7)
    rows = np.c_[rng.normal(size=(6, 2)), rng.uniform(0.5, 2, 6)]
    spline = RationalBSpline.periodic(3, rows, np.arange(7.0))
    pieces = spline.beziers()
    left, right = pieces[0].split(0.5)
    joined = RationalBSpline.from_beziers([right, *pieces[1:], left], [0.5, 1, 2, 3, 4, 5, 6, 6.5], periodic=True)
    assert joined.periodic_data()[1].tolist() == [1, 2, 3, 4, 5, 6, 7]
    u = np.linspace(1, 7, 101)
    assert ulps(joined(u), spline(np.mod(u, 6)), 4.0) <= 64


def _textbook_basis(p: int, knots: np.ndarray, spans: np.ndarray, t: np.ndarray) -> np.ndarray:
    """The NURBS Book's A2.2 as written, its inner loop over r in Python: the reference the vectorised one must match."""
    basis = np.zeros((len(t), p + 1))
    basis[:, 0] = 1.0
    left, right = np.empty((len(t), p + 1)), np.empty((len(t), p + 1))
    for j in range(1, p + 1):
        left[:, j] = t - knots[spans + 1 - j]
        right[:, j] = knots[spans + j] - t
        saved = np.zeros(len(t))
        for r in range(j):
            temp = basis[:, r] / (right[:, r + 1] + left[:, j - r])
            basis[:, r] = saved + right[:, r + 1] * temp
            saved = left[:, j - r] * temp
        basis[:, j] = saved
    return basis


@given(st.integers(1, 12), st.lists(st.floats(0.01, 0.99), max_size=8), st.data())
def test_vectorised_basis_functions_are_a2_2_to_the_bit(p: int, inner: list[float], data: st.DataObject) -> None:
    """One numpy step per degree instead of A2.2's loop over r: the same products and sums, so the same bits (at the
    knots too, multiple knots included)."""
    from rbcad._hazmat.bspline import basis_functions, find_spans

    inner = sorted(inner)
    repeats = [data.draw(st.integers(1, p)) for _ in inner]
    knots = np.r_[[0.0] * (p + 1), np.repeat(inner, repeats), [1.0] * (p + 1)] if inner else np.r_[[0.0] * (p + 1), [1.0] * (p + 1)]
    t = np.r_[np.linspace(0.0, 1.0, 41), inner]
    spans = find_spans(p, knots, len(knots) - p - 1, t)
    assert np.array_equal(basis_functions(p, knots, spans, t), _textbook_basis(p, knots, spans, t))
