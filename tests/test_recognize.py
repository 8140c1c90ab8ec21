"""Circle recognition (rbcad.analysis.recognize): exact circles are 'exact', anything else never is.

"exact" needs both the sampled deviation and a check independent of the samples: the Bernstein coefficients
of |X~ - cW|^2 - r^2 W^2, each judged against its own terms (so extreme weights cannot hide a piece whose
samples all sit on one pole).
"""

from __future__ import annotations

import math

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from rbcad import RationalBezier, circles
from rbcad.analysis.recognize import classify_circle
from rbcad.circles import registry
from tests.helpers import examples


@pytest.mark.parametrize("name", registry.CONSTRUCTIONS)
def test_every_construction_is_exact(name: str) -> None:
    assert classify_circle(registry.CONSTRUCTIONS[name].build()).status == "exact"


@pytest.mark.parametrize("degree", range(2, 13))
def test_placed_circles_are_exact_with_their_radius(degree: int) -> None:
    curve = circles.circle(degree, radius=7.5, center=(1e3, -2e3)).place((0, 0, 5), (0, 1, 1), (1, 0, 0))
    fit = classify_circle(curve)
    assert fit.status == "exact" and fit.radius == pytest.approx(7.5, rel=1e-12)


@pytest.mark.parametrize("weight", [1e300, 1e100, 1e8, 1e-8, 1e-100, 1e-300])
def test_extreme_weights_are_never_exact(weight: float) -> None:
    """A weight of 1e300 puts every interior sample on one pole: the fit is perfect (deviation 5e-16) but the
    curve is no circle; it was reported 'exact' before the independent check."""
    arc = circles.quadratic_arc(np.pi / 2)
    assert classify_circle(RationalBezier(arc.points, [1, weight, 1])).status != "exact"
    cubic = circles.cubic_arc(np.pi)
    assert classify_circle(RationalBezier(cubic.points, [1, weight, 1 / 3, 1])).status != "exact"


def test_many_samples_stay_linear_in_memory() -> None:
    """A thin SVD: 10^5 samples fit in a few MB (the full one needed N x N, 24 GB for a real file)."""
    spline = circles.quadratic_circle(1000)
    fit = classify_circle(spline, per_span=100)
    assert fit.status == "exact"


@given(
    degree=st.integers(2, 12),
    row=st.integers(0, 64),
    relative=st.floats(1e-7, 1e-2),
    sign=st.sampled_from([-1.0, 1.0]),
)
def test_perturbed_circles_are_never_exact(degree: int, row: int, relative: float, sign: float) -> None:
    """Any weight of an exact circle moved by more than the tolerance (1e-9) makes it not exact."""
    from rbcad import RationalBSpline

    spline = circles.circle(degree).to_bspline().to_float()
    rows = np.array(spline.homogeneous)
    finite = np.flatnonzero(rows[:, -1] != 0)  # rows at infinity (degree 4) have no point to keep
    i = int(finite[row % finite.size])
    point = rows[i, :-1] / rows[i, -1]
    rows[i, -1] *= 1 + sign * relative  # the same control point, another weight
    rows[i, :-1] = point * rows[i, -1]
    if i in (0, rows.shape[0] - 1):  # keep the curve closed: move both end rows alike
        rows[0] = rows[-1] = rows[i]
    assert classify_circle(RationalBSpline(spline.degree, rows, spline.knots)).status != "exact"


@settings(max_examples=examples(50))
@given(st.floats(-3.0, 3.0), st.floats(-1.5, 1.5), st.floats(0.3, 6.0), st.booleans())
def test_the_normal_follows_the_direction_of_travel(yaw: float, pitch: float, sweep: float, backwards: bool) -> None:
    """The reported normal is the one the curve runs counter-clockwise about, whatever sign the SVD picks."""
    axis = np.array([math.cos(pitch) * math.cos(yaw), math.cos(pitch) * math.sin(yaw), math.sin(pitch)])
    arc = circles.arc(sweep, degree=4) if sweep < 2 * math.pi - 0.1 else circles.circle(4)
    helper = np.array([0.0, 0.0, 1.0]) if abs(axis[2]) < 0.9 else np.array([1.0, 0.0, 0.0])
    curve = arc.place((1.0, 2.0, 3.0), axis, np.cross(axis, helper))
    if backwards:
        curve = curve.reversed()
    fit = classify_circle(curve)
    assert fit.status == "exact"
    assert fit.normal is not None  # set when exact
    assert np.dot(fit.normal, axis) == pytest.approx(-1.0 if backwards else 1.0, abs=1e-9)


@settings(max_examples=examples(60), deadline=None)
@given(
    degree=st.integers(1, 7),
    axis=st.integers(0, 2),
    offset=st.floats(-50, 50, allow_nan=False),
    length=st.floats(1e-3, 1e3, allow_nan=False),
)
def test_straight_splines_are_never_circles(degree: int, axis: int, offset: float, length: float) -> None:
    """A straight B-spline is no circle: one along a coordinate axis has samples exactly on a line, where the geometric
    fit ran off to a radius of 2e12 at deviation 0 and certified "exact" (30 edges of the corpus: OpenCascade's test
    data trj2_io1-ct-203.stp, a KiCad inductor; scripts/bench_recognition.py)."""
    from rbcad import RationalBSpline

    count = degree + 2
    rows = np.zeros((count, 4))
    rows[:, :3] = [offset, -44.0, 5.68434188608e-14]
    rows[:, axis] = np.linspace(0.0, length, count)
    rows[:, 3] = 1.0
    knots = np.r_[np.zeros(degree + 1), [0.5] * (count - degree - 1), np.ones(degree + 1)]
    fit = classify_circle(RationalBSpline(degree, rows, knots))
    assert fit.status == "not_circle"
