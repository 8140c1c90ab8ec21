"""Every construction of the talk: accuracy targets, speed ratios, weights, exactness, errors.

Radial error targets (issue 3): <= 2e-15 (about 9 ulp of 1) on 10^5 samples at
radius 1, and <= 4e-15 relative at radius 1e3 with centre (1e3, -2e3) (the
centre's magnitude adds rounding of a few ulps of 2e3 to coordinates of size 1e3).
"""

from __future__ import annotations

from collections.abc import Callable
from fractions import Fraction

import numpy as np
import pytest
import sympy as sp

from rbcad import NonPositiveWeightError, ParameterRangeError, RationalBezier, RationalBSpline, ShapeError, analysis, circles
from rbcad.circles import registry

ALL = {
    "quadratic_arc(pi/2)": lambda **k: circles.quadratic_arc(np.pi / 2, **k),
    "quadratic_arc(3.1)": lambda **k: circles.quadratic_arc(3.1, **k),
    "quadratic_circle(4)": lambda **k: circles.quadratic_circle(4, **k),
    "quadratic_circle(3)": lambda **k: circles.quadratic_circle(3, **k),
    "quadratic_circle(7)": lambda **k: circles.quadratic_circle(7, **k),
    "quartic_circle()": lambda **k: circles.quartic_circle(**k),
    "quartic_circle(0.3, 1)": lambda **k: circles.quartic_circle(0.3, 1.0, **k),
    "quartic_circle(cw)": lambda **k: circles.quartic_circle(0.0, 1.0, -1, **k),
    "quintic_circle()": lambda **k: circles.quintic_circle(**k),
    "quintic_circle(0, 1/3)": lambda **k: circles.quintic_circle(0.0, 1 / 3, **k),
    "cubic_arc(pi)": lambda **k: circles.cubic_arc(np.pi, **k),
    "cubic_arc(4pi/3 - 1e-9)": lambda **k: circles.cubic_arc(4 * np.pi / 3 - 1e-9, **k),
    "cubic_arc(2, b=2)": lambda **k: circles.cubic_arc(2.0, 2.0, **k),
    "cubic_semicircle(1.4)": lambda **k: circles.cubic_semicircle(1.4, **k),
    "cubic_semicircle_from_tangent(0.7)": lambda **k: circles.cubic_semicircle_from_tangent(0.7, **k),
}


@pytest.mark.parametrize("name", ALL)
def test_radial_error_unit_circle(name: str) -> None:
    curve = ALL[name]()
    assert analysis.radial_error(curve, samples=100_001) <= 2e-15


@pytest.mark.parametrize("name", ALL)
def test_radial_error_large_offset_circle(name: str) -> None:
    curve = ALL[name](radius=1e3, center=(1e3, -2e3))
    assert analysis.radial_error(curve, center=(1e3, -2e3), radius=1e3, samples=100_001) <= 4e-15


@pytest.mark.parametrize("name", ALL)
def test_float_certificate_is_at_rounding_level(name: str) -> None:
    cert = analysis.certificate(ALL[name]())
    assert not cert.exact and cert.is_zero and cert.relative <= 1e-15


@pytest.mark.parametrize(
    "curve, ratio, tol",
    [
        (lambda: circles.quadratic_circle(4), 4 - 2 * np.sqrt(2), 1e-6),
        (lambda: circles.quadratic_circle(3), 4 / 3, 1e-6),
        (lambda: circles.quartic_circle(), 2.0, 1e-6),
        (lambda: circles.quintic_circle(0, 1 / 3), 2.0, 1e-6),
        (lambda: circles.quartic_circle(0.0, 1.0), (1 + np.sqrt(2)) / 2, 1e-6),
        (lambda: circles.quintic_circle(), (1 + np.sqrt(2)) / 2, 1e-6),
        (lambda: circles.cubic_semicircle(1.0), 2.0, 1e-6),
    ],
)
def test_speed_ratios(curve: Callable[[], RationalBezier | RationalBSpline], ratio: float, tol: float) -> None:
    assert abs(analysis.speed_ratio(curve()) - ratio) <= tol


def test_weights_of_the_talks_examples() -> None:
    assert circles.quintic_circle(0, Fraction(1, 3)).weights.tolist() == [
        1,
        sp.Rational(1, 5),
        sp.Rational(1, 5),
        sp.Rational(1, 5),
        sp.Rational(1, 5),
        1,
    ]
    assert circles.quintic_circle().weights.tolist() == pytest.approx([1, 0.2, 0.6, 0.6, 0.2, 1], abs=1e-15)
    q = circles.quartic_circle(0.2, 1.0)
    assert q.weights.tolist() == pytest.approx([1, 0.2, 1.0, -0.2, 1])


@pytest.mark.parametrize(
    "curve",
    [
        lambda: circles.quadratic_arc(sp.pi / 2),
        lambda: circles.quadratic_arc(sp.pi * 2 / 3),
        lambda: circles.quadratic_circle(4, exact=True),
        lambda: circles.quadratic_circle(3, exact=True),
        lambda: circles.quartic_circle(0, Fraction(1, 3)),
        lambda: circles.quartic_circle(Fraction(1, 5), 1, exact=True),
        lambda: circles.quintic_circle(0, 1, exact=True),
        lambda: circles.cubic_arc(sp.pi * 2 / 3),
        lambda: circles.cubic_arc(sp.pi, sp.Integer(2)),
        lambda: circles.cubic_semicircle(sp.Integer(2)),
        lambda: circles.cubic_semicircle_from_tangent(Fraction(8)),
    ],
)
def test_exact_certificates_are_exactly_zero(curve: Callable[[], RationalBezier | RationalBSpline]) -> None:
    cert = analysis.certificate(curve())
    assert cert.exact and cert.is_zero and cert.max_abs == 0


def test_exact_certificate_with_radius_and_center() -> None:
    curve = circles.quadratic_arc(sp.pi / 3, radius=3, center=(Fraction(1, 2), -2))
    assert analysis.certificate(curve, center=(Fraction(1, 2), -2), radius=3).is_zero
    assert not analysis.certificate(curve, center=(Fraction(1, 2), -2), radius=Fraction(301, 100)).is_zero


def test_ellipse_with_the_circle_weight_gets_a_nonzero_certificate() -> None:
    from rbcad import RationalBezier

    ellipse = RationalBezier([[2, 0], [2, 1], [0, 1]], [1, np.sqrt(0.5), 1])  # x^2/4 + y^2 = 1 quarter
    cert = analysis.certificate(ellipse, radius=1)
    assert not cert.is_zero and cert.relative > 0.1
    exact = RationalBezier.from_homogeneous([[2, 0, 1], [2 * sp.sqrt(2) / 2, sp.sqrt(2) / 2, sp.sqrt(2) / 2], [0, 1, 1]])
    assert not analysis.certificate(exact, radius=1).is_zero


def test_cubic_arc_bound_240_degrees() -> None:
    assert min(circles.cubic_arc(4 * np.pi / 3 - 1e-9).weights) > 0
    with pytest.raises(NonPositiveWeightError, match="4\\*pi/3"):
        circles.cubic_arc(4 * np.pi / 3)
    with pytest.raises(NonPositiveWeightError):
        circles.cubic_arc(sp.pi * 4 / 3)  # exactly zero weights
    slides = circles.cubic_arc(3 * np.pi / 2, allow_nonpositive=True)  # the slides' "3 pi / 2" half-angle bound
    assert min(slides.weights) < 0


def test_semicircle_and_ruler_construction_agree() -> None:
    alpha = 1.3
    t = np.linspace(0, 1, 1001)
    a = circles.cubic_semicircle(alpha)
    b = circles.cubic_semicircle_from_tangent(alpha**3)
    assert np.max(np.abs(a(t) - b(t))) <= 8 * np.spacing(1.0)
    assert (
        circles.cubic_semicircle(sp.Integer(2)).homogeneous.tolist()
        == circles.cubic_semicircle_from_tangent(Fraction(8)).homogeneous.tolist()
    )


def test_quadratic_circle_continuity() -> None:
    for joint in analysis.continuity(circles.quadratic_circle(5)):
        assert joint.parametric >= 1 and joint.geometric == 2
    assert analysis.continuity(circles.quadratic_circle(4))[-1].seam


@pytest.mark.parametrize(
    "call, error, message",
    [
        (lambda: circles.quadratic_arc(np.pi), ParameterRangeError, r"sweep must lie in \(0.0, 3.14"),
        (lambda: circles.quadratic_arc(0), ParameterRangeError, "sweep must lie in"),
        (lambda: circles.quadratic_arc(np.nan), Exception, "sweep must be finite"),
        (lambda: circles.quadratic_circle(2), ParameterRangeError, "pieces must be >= 3"),
        (lambda: circles.quadratic_circle(4.0), ParameterRangeError, "pieces must be an integer"),  # type: ignore[arg-type]  # a float on purpose
        (lambda: circles.quartic_circle(2.0, 0.0), ParameterRangeError, "alpha\\^2"),
        (lambda: circles.quartic_circle(orientation=0), ParameterRangeError, "orientation must be 1"),
        (lambda: circles.quintic_circle(0.3, 1.0), NonPositiveWeightError, "\\|x1\\| < 1/4"),
        (lambda: circles.cubic_arc(1.0, b=0), ParameterRangeError, "b must be > 0"),
        (lambda: circles.cubic_arc(7.0), ParameterRangeError, "sweep must lie in"),
        (lambda: circles.cubic_semicircle(-1), ParameterRangeError, "alpha must be > 0"),
        (lambda: circles.cubic_semicircle_from_tangent(0), ParameterRangeError, "x_minus must be > 0"),
        (lambda: circles.quadratic_arc(1.0, radius=0), ParameterRangeError, "radius must be > 0"),
        (lambda: circles.quadratic_arc(1.0, radius=np.inf), Exception, "radius must be finite"),
        (lambda: circles.quadratic_arc(1.0, center=(0, 0, 0)), ShapeError, "center must be a 2-vector"),
    ],
)
def test_bad_parameters(call: Callable[[], object], error: type[Exception], message: str) -> None:
    with pytest.raises(error, match=message):
        call()


def test_registry_lists_and_builds_every_construction() -> None:
    assert set(registry.CONSTRUCTIONS) >= {
        "quadratic-arc",
        "quadratic-circle",
        "quartic-circle",
        "quintic-circle",
        "cubic-arc",
        "cubic-semicircle",
        "cubic-semicircle-ruler",
    }
    for name, construction in registry.CONSTRUCTIONS.items():
        curve = construction.build()
        assert analysis.radial_error(curve, samples=2001) <= 2e-15, name
        assert construction.description and construction.reference.startswith("§")
        for p in construction.parameters:
            assert p.valid
    with pytest.raises(ParameterRangeError, match="unknown construction 'nope'"):
        registry.get("nope")
    with pytest.raises(ParameterRangeError, match="has no parameter zz"):
        registry.build("quadratic-arc", zz=1)


def test_analysis_rejects_a_bad_radius() -> None:
    with pytest.raises(ParameterRangeError, match="radius must be > 0"):
        analysis.radial_error(circles.circle(6), radius=0)


@pytest.mark.parametrize("pieces", [3, 4, 7, 12])
@pytest.mark.parametrize("exact", [False, True])
def test_quadratic_circle_is_the_join_of_its_arcs(pieces: int, exact: bool) -> None:
    """Built directly (rows and double knots); from_beziers of the arcs gives the same rows and knots, exactly."""
    spline = circles.quadratic_circle(pieces, exact=exact)
    breaks = [Fraction(i, pieces) for i in range(pieces + 1)] if exact else [i / pieces for i in range(pieces + 1)]
    joined = type(spline).from_beziers(spline.beziers(), breaks)
    assert joined.knots.tolist() == spline.knots.tolist()
    assert joined.homogeneous.tolist() == spline.homogeneous.tolist()
    assert spline.is_exact == exact and spline.is_closed()


@pytest.mark.parametrize("pieces", [4, 8, 12, 24, 1000])
def test_float_quadratic_circle_is_symmetric_and_keeps_zeros(pieces: int) -> None:
    """Angles reduced to the first octant: multiples of 90 degrees are exact 0 and 1, mirror images equal magnitudes,
    and every value within an ulp of the exact construction rounded once."""
    rows = circles.quadratic_circle(pieces).homogeneous
    quarter = (2 * pieces) // 4
    if pieces % 4 == 0:
        assert rows[quarter].tolist() == [0.0, 1.0, 1.0] and rows[2 * quarter].tolist() == [-1.0, 0.0, 1.0]
    assert np.array_equal(np.abs(rows[1 : 2 * pieces]), np.abs(rows[2 * pieces - 1 : 0 : -1]))  # mirror in the x axis
    if pieces <= 24:
        exact = circles.quadratic_circle(pieces, exact=True).to_float().homogeneous
        assert np.max(np.abs(rows - exact)) <= np.spacing(1.0)


def test_quadratic_circle_of_1000_arcs() -> None:
    """1000 arcs: 2001 poles, 1000 Bézier spans, on the circle to 2e-15 (a few ULPs of the unit radius).  That its
    time grows linearly with the arcs is measured by ``scripts/bench_scaling.py`` (RESULTS.md section 9), not
    asserted here: a test on a shared machine must not fail because the machine is busy."""
    spline = circles.quadratic_circle(1000)
    assert spline.homogeneous.shape == (2001, 3) and len(spline.bezier_intervals()) == 1000
    assert analysis.radial_error(spline) <= 2e-15


def test_registry_bounds_of_quadratic_circle() -> None:
    construction = registry.get("quadratic-circle")
    assert f"pieces <= {registry.MAX_PIECES}" in construction.parameters[0].valid
    assert construction.build(pieces=registry.MAX_EXACT_PIECES, exact=True).is_exact
    with pytest.raises(
        ParameterRangeError,
        match=r"quadratic-circle: exact=True needs pieces <= 12 \(the exact certificate .*\), got 13; build it in float",
    ):
        construction.build(pieces=13, exact=True)
    assert not construction.build(pieces=13).is_exact
    with pytest.raises(ParameterRangeError, match=r"pieces must be <= 10000 for quadratic-circle \(.*\), got 10001"):
        construction.build(pieces=10001)
    with pytest.raises(ParameterRangeError, match="pieces must be an integer"):
        construction.build(pieces="many")
    assert circles.quadratic_circle(200, exact=True).is_exact  # the library itself has no such bound
