"""circle(degree) and arc(sweep, degree): any degree, exact, positive weights, optimal speed."""

from __future__ import annotations

import json
import re
from fractions import Fraction
from importlib.resources import files

import numpy as np
import pytest
import sympy as sp
from hypothesis import given
from hypothesis import strategies as st

from rbcad import NonPositiveWeightError, ParameterRangeError, RationalBSpline, analysis, circles
from rbcad.circles import composition

DEGREES = list(range(2, 13))
DATA = json.loads(files("rbcad.circles").joinpath("data/optimal_parametrizations.json").read_text())


@pytest.mark.parametrize("degree", DEGREES)
def test_circle_of_every_degree_is_exact_and_accurate(degree: int) -> None:
    curve = circles.circle(degree)
    assert curve.degree == degree
    assert analysis.radial_error(curve) <= 2e-15
    far = circles.circle(degree, radius=1e3, center=(1e3, -2e3))
    assert analysis.radial_error(far, center=(1e3, -2e3), radius=1e3) <= 4e-15
    lo, _ = analysis.weight_range(curve)
    if degree != 4:  # every degree but 4 has all weights positive (4 cannot: docs/maths.md §3)
        assert lo > 0
    assert analysis.certificate(circles.circle(degree, exact=True)).is_zero
    if degree >= 4:
        assert not isinstance(curve, RationalBSpline)  # a single span


@pytest.mark.parametrize(
    "degree, limit", [(4, 1.207107), (5, 1.207107), (6, 1.0045), (7, 1.0045), (8, 1.0001), (10, 1.000001), (12, 1.00000001)]
)
def test_optimal_speed_ratios(degree: int, limit: float) -> None:
    ratio = analysis.speed_ratio(circles.circle(degree))
    assert ratio <= limit
    assert ratio >= 1.0


def test_optimal_quartic_is_the_x1_0_w2_1_member() -> None:
    assert abs(analysis.speed_ratio(circles.circle(4)) - (1 + np.sqrt(2)) / 2) <= 1e-6
    a = circles.circle(4)(np.linspace(0, 1, 101))
    b = circles.quartic_circle(0.0, 1.0)(np.linspace(0, 1, 101))
    assert np.max(np.abs(a - b)) <= 1e-12


def test_elevated_parametrization() -> None:
    curve = circles.circle(7, parametrization="elevated")
    assert curve.degree == 7 and abs(analysis.speed_ratio(curve) - 2.0) <= 1e-6


@pytest.mark.parametrize("degree", [4, 6, 8, 10, 12])
def test_stored_golden_data_reproduces_its_ratios(degree: int) -> None:
    """Each stored optimum, rebuilt, has the speed ratio and weights stored with it."""
    entry = DATA["circle"][str(degree)]
    n, d = composition.circle_polynomials(degree // 2, entry["params"])
    curve = composition.curve_from_polynomials(n, d, full=True)
    assert abs(analysis.speed_ratio(curve) - entry["speed_ratio"]) <= 1e-12
    assert abs(float(min(curve.weights)) - entry["weight_min"]) <= 1e-15
    for arc in DATA["arc"][str(degree)][::45]:
        n, d = composition.arc_polynomials(degree // 2, np.tan(np.radians(arc["sweep_degrees"]) / 4), arc["params"])
        a = composition.curve_from_polynomials(n, d, full=False)
        assert abs(analysis.speed_ratio(a) - arc["speed_ratio"]) <= 1e-12
        assert arc["weight_min"] > 0


@pytest.mark.parametrize("degree", DEGREES)
@pytest.mark.parametrize("sweep", [0.3, np.pi / 2, 2.0, 3.0, 4.0, 5.5, 6.1])
def test_arcs_of_every_degree(degree: int, sweep: float) -> None:
    limit = {2: np.pi, 3: 4 * np.pi / 3}.get(degree, 2 * np.pi)
    if sweep >= limit:
        with pytest.raises((ParameterRangeError, NonPositiveWeightError)):
            circles.arc(sweep, degree)
        return
    curve = circles.arc(sweep, degree)
    assert curve.degree == degree
    assert analysis.radial_error(curve, samples=20001) <= 2e-15
    assert min(curve.weights) > 0
    ends = curve(np.array([0.0, 1.0]))
    assert np.allclose(ends, [[np.cos(sweep / 2), -np.sin(sweep / 2)], [np.cos(sweep / 2), np.sin(sweep / 2)]], atol=1e-15)


@pytest.mark.parametrize("degree", [4, 6, 8])
@pytest.mark.parametrize("sweep_degrees", [90, 180, 240, 270, 350])
def test_arc_at_grid_sweeps_has_the_stored_optimal_ratio(degree: int, sweep_degrees: int) -> None:
    curve = circles.arc(np.radians(sweep_degrees), degree)
    assert analysis.speed_ratio(curve) <= circles.optimal_speed_ratio(degree, sweep_degrees) * (1 + 1e-9)


@pytest.mark.parametrize("degree", [4, 6])
def test_arc_between_grid_sweeps_is_near_the_neighbouring_optima(degree: int) -> None:
    for sweep_degrees in [45.5, 123.25, 271.7]:
        ratio = analysis.speed_ratio(circles.arc(np.radians(sweep_degrees), degree))
        upper = circles.optimal_speed_ratio(degree, int(np.ceil(sweep_degrees)))
        assert ratio <= upper * (1 + 1e-4)


def test_exact_arcs() -> None:
    curve = circles.arc(sp.pi * 2 / 3, 6)
    assert curve.is_exact and analysis.certificate(curve).is_zero
    assert analysis.certificate(circles.arc(sp.pi / 2, 2)).is_zero
    assert analysis.certificate(circles.arc(sp.pi, 3)).is_zero


@given(
    st.integers(1, 5),
    st.lists(st.fractions(min_value=-3, max_value=3, max_denominator=9), min_size=6, max_size=6),
)
def test_any_composition_is_exactly_a_circle(k: int, values: list[Fraction]) -> None:
    """(D^2 - N^2, 2ND, D^2 + N^2) lies on the circle for *every* N, D: the certificate is exactly 0."""
    count = composition.free_parameter_count(k)
    n, d = composition.arc_polynomials(k, Fraction(1, 2), values[:count])
    if all(v == 0 for v in np.concatenate([n, d])):
        return
    curve = composition.curve_from_polynomials(n, d, full=False)
    assert analysis.certificate(curve).is_zero


def test_bad_any_degree_calls() -> None:
    with pytest.raises(ParameterRangeError, match=re.escape("degree must lie in [2, 12]")):
        circles.circle(13)
    with pytest.raises(ParameterRangeError, match=re.escape("degree must lie in [2, 12]")):
        circles.arc(1.0, 1)
    with pytest.raises(ParameterRangeError, match="parametrization must be"):
        circles.circle(6, parametrization="fast")
    with pytest.raises(ParameterRangeError, match="pieces must be 1"):
        circles.circle(6, pieces=3)
    with pytest.raises(ParameterRangeError, match="sweep must lie in"):
        circles.arc(7.0, 6)


def test_stored_optima_are_compact_json() -> None:
    """The data file is stored as scripts/optimize_parametrizations.py writes it (compact_json): sorted keys,
    no whitespace; 376 KB instead of the 488 KB it took pretty-printed."""
    text = files("rbcad.circles").joinpath("data/optimal_parametrizations.json").read_text()
    assert text == json.dumps(json.loads(text), sort_keys=True, separators=(",", ":")) + "\n"
    assert len(text) < 400_000


@pytest.mark.parametrize(
    "degree, sweep, message",
    [(7, None, "degree must be one of 4, 6, 8, 10, 12"), (6, 0.5, "sweep_degrees must be a whole number"), (6, 360, "sweep_degrees")],
)
def test_optimal_speed_ratio_bad_input(degree: int, sweep: float | None, message: str) -> None:
    with pytest.raises(ParameterRangeError, match=message):
        circles.optimal_speed_ratio(degree, sweep)  # type: ignore[arg-type]  # 0.5 among them, on purpose: the error is the test


def test_speed_profile_of_several_curves_at_once_is_each_curve_s() -> None:
    """``arc`` compares its three candidates in one evaluation: each column is that curve's own speed profile."""
    ts = np.linspace(0.0, 1.0, 257)
    polynomials = [composition.arc_polynomials(3, np.tan(sweep / 4), [0.2, 0.9]) for sweep in (0.5, 2.0, 4.0)]
    stacked = composition.speed_profile(np.stack([n for n, _ in polynomials], axis=1), np.stack([d for _, d in polynomials], axis=1), ts)
    assert stacked.shape == (257, 3)
    for column, (n, d) in enumerate(polynomials):
        np.testing.assert_allclose(stacked[:, column], composition.speed_profile(n, d, ts), rtol=4e-16 * 8)
