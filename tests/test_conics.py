"""Conic recognition (rbcad.analysis.conics): rational quadratics are named exactly, anything else says why.

The reference values are exact: the conics are built from Fractions and sympy numbers, and for the extreme
weights the implicit conic Q = M^-T D M^-1 of the three rows is computed by sympy in exact arithmetic
(independently of the module's float code) and its parameters evaluated to 40 digits.
"""

from __future__ import annotations

import json
import math
import re
from fractions import Fraction
from typing import Any

import numpy as np
import numpy.typing as npt
import pytest
import sympy as sp
from hypothesis import given, settings
from hypothesis import strategies as st

from rbcad import RationalBezier, RationalBSpline, circles
from rbcad.analysis.conics import ConicFit, classify_conic
from rbcad.analysis.recognize import classify_circle
from rbcad.circles import registry
from rbcad.errors import ParameterRangeError, ShapeError
from tests.helpers import examples, known

HALF = sp.sqrt(2) / 2
#: x^2/4 + y^2 = 1, the quarter from (2, 0) to (0, 1)
ELLIPSE = RationalBezier([[2, 0], [2, 1], [0, 1]], [1, HALF, 1])
#: y = x^2 from (-1, 1) to (1, 1): vertex 0, axis +y, focal length 1/4
PARABOLA = RationalBezier([[-1, 1], [0, -1], [1, 1]], [Fraction(1), 1, 1])
#: x^2/4 - y^2 = 1 from the vertex (2, 0) to (10/3, 4/3): weight cosh(s/2) = 2/sqrt(3) > 1
HYPERBOLA = RationalBezier([[2, 0], [2, Fraction(1, 2)], [Fraction(10, 3), Fraction(4, 3)]], [1, 2 / sp.sqrt(3), 1])


def close(a: npt.ArrayLike | None, b: npt.ArrayLike | None, tol: float = 1e-12) -> bool:
    return np.allclose(np.asarray(a, dtype=float), np.asarray(b, dtype=float), rtol=0, atol=tol)


def parallel(a: npt.ArrayLike, b: npt.ArrayLike, tol: float = 1e-12) -> bool:
    """The same line direction (either sign)."""
    return abs(abs(float(np.dot(a, b))) - 1) <= tol


def test_quarter_ellipse_is_named_exactly() -> None:
    assert ELLIPSE.is_exact
    fit = classify_conic(ELLIPSE)
    assert fit.kind == "ellipse" and fit.reason is None
    assert close(fit.semi_axes, [2, 1]) and close(fit.center, [0, 0, 0])
    assert parallel(known(fit.axes)[0], [1, 0, 0]) and parallel(known(fit.axes)[1], [0, 1, 0])
    assert known(fit.residual) < 1e-14
    assert classify_circle(ELLIPSE).status == "not_circle"


def test_parabola_has_vertex_axis_and_focal_length() -> None:
    fit = classify_conic(PARABOLA)
    assert fit.kind == "parabola" and fit.center is None and fit.semi_axes is None
    assert close(fit.vertex, [0, 0, 0]) and close(known(fit.axes)[0], [0, 1, 0]) and fit.focal_length == pytest.approx(0.25, abs=1e-14)


def test_hyperbola_with_weight_above_one() -> None:
    fit = classify_conic(HYPERBOLA)
    assert fit.kind == "hyperbola"
    assert close(fit.semi_axes, [2, 1]) and close(fit.center, [0, 0, 0]) and parallel(known(fit.axes)[0], [1, 0, 0])


@pytest.mark.parametrize(
    "curve",
    [
        circles.quadratic_arc(np.pi / 2),
        circles.quadratic_circle(4),
        *(circles.circle(d, radius=7.5, center=(1e3, -2e3)) for d in (5, 6, 8, 12)),
    ],
    ids=["arc", "circle-4-pieces", "circle-5", "circle-6", "circle-8", "circle-12"],
)
def test_a_circle_is_the_ellipse_classify_circle_finds(curve: RationalBezier | RationalBSpline) -> None:
    """Degree 5..12 circles are rational reparametrizations of the quadratic one (not degree elevations): still conics."""
    circle = classify_circle(curve)
    fit = classify_conic(curve)
    assert circle.status == "exact" and fit.kind == "ellipse"
    r = known(circle.radius)
    assert known(fit.semi_axes)[0] == pytest.approx(r, rel=1e-12) and known(fit.semi_axes)[1] == pytest.approx(r, rel=1e-12)
    assert close(fit.center, circle.center, 1e-12 * max(r, 1e3))


@pytest.mark.parametrize("name", registry.CONSTRUCTIONS)
def test_every_named_construction_is_an_ellipse_with_equal_semi_axes(name: str) -> None:
    """Including the quartic circle with weights 1, 0, 1/3, 0, 1 (two rows at infinity)."""
    curve = registry.CONSTRUCTIONS[name].build()
    fit, circle = classify_conic(curve), classify_circle(curve)
    assert fit.kind == "ellipse" and known(fit.residual) < 1e-14
    assert fit.semi_axes == pytest.approx((circle.radius, circle.radius), rel=1e-12) and close(fit.center, circle.center)


@pytest.mark.parametrize("times", [1, 2, 3])
@pytest.mark.parametrize("curve", [ELLIPSE, PARABOLA, HYPERBOLA], ids=["ellipse", "parabola", "hyperbola"])
def test_degree_elevated_quadratics_are_recognized(curve: RationalBezier, times: int) -> None:
    elevated = curve.elevate(times)
    assert elevated.is_exact and elevated.degree == 2 + times
    assert _same(classify_conic(elevated), classify_conic(curve), 1e-12)


def test_an_affine_image_of_a_degree_8_circle_is_an_ellipse() -> None:
    """Not a degree elevation: the quadratic circle composed with a rational map, then stretched."""
    stretched = circles.circle(8).transform(np.diag([2.0, 1.0, 1.0]))
    fit = classify_conic(stretched)
    assert fit.kind == "ellipse" and close(fit.semi_axes, [2, 1]) and close(fit.center, [0, 0, 0])


def test_a_reparametrized_ellipse_with_extreme_weights_is_still_one() -> None:
    """Möbius w_i -> rho^i w_i (rho = 1e100: weights up to 1e200) is the same curve: the balance undoes it."""
    fit = classify_conic(ELLIPSE.to_float().reparametrize(1e100))
    assert fit.kind == "ellipse" and close(fit.semi_axes, [2, 1]) and close(fit.center, [0, 0, 0])


def _rotation(q: npt.ArrayLike) -> np.ndarray:
    q = np.asarray(q, dtype=float)
    w, x, y, z = q / np.linalg.norm(q)
    return np.array(
        [
            [1 - 2 * (y * y + z * z), 2 * (x * y - w * z), 2 * (x * z + w * y)],
            [2 * (x * y + w * z), 1 - 2 * (x * x + z * z), 2 * (y * z - w * x)],
            [2 * (x * z - w * y), 2 * (y * z + w * x), 1 - 2 * (x * x + y * y)],
        ]
    )


def _same(a: ConicFit, b: ConicFit, tol: float) -> bool:
    if a.kind != b.kind:
        return False
    if a.kind == "parabola":
        return (
            close(a.vertex, b.vertex, tol)
            and close(known(a.axes)[0], known(b.axes)[0], tol)
            and abs(known(a.focal_length) - known(b.focal_length)) <= tol
        )
    return close(a.center, b.center, tol) and close(a.semi_axes, b.semi_axes, tol) and parallel(known(a.axes)[0], known(b.axes)[0], tol)


@settings(max_examples=examples(60), deadline=None)
@given(
    which=st.sampled_from([ELLIPSE, PARABOLA, HYPERBOLA]),
    quaternion=st.lists(st.floats(-1, 1), min_size=4, max_size=4).filter(lambda q: np.linalg.norm(q) > 0.1),
    offset=st.lists(st.floats(-100, 100), min_size=3, max_size=3),
)
def test_placed_in_3d_the_parameters_move_with_the_curve(which: RationalBezier, quaternion: list[float], offset: list[float]) -> None:
    rotation, shift = _rotation(quaternion), np.asarray(offset)
    flat = which.to_float()
    rows = np.array(flat.homogeneous)
    points3 = np.c_[rows[:, :2] / rows[:, 2:], np.zeros(3)] @ rotation.T + shift
    placed = RationalBezier(points3, rows[:, 2])
    fit, plane = classify_conic(placed), classify_conic(flat)
    assert fit.kind == plane.kind
    if fit.kind == "parabola":
        assert close(fit.vertex, rotation @ plane.vertex + shift, 1e-10)
        assert close(known(fit.axes)[0], rotation @ known(plane.axes)[0], 1e-10) and fit.focal_length == pytest.approx(
            plane.focal_length, abs=1e-10
        )
    else:
        assert close(fit.center, rotation @ plane.center + shift, 1e-10) and close(fit.semi_axes, plane.semi_axes, 1e-10)
        assert parallel(known(fit.axes)[0], rotation @ known(plane.axes)[0], 1e-10)
    assert abs(float(np.dot(known(fit.axes)[0], known(fit.axes)[1]))) < 1e-12


def test_a_generic_rational_cubic_is_no_conic_and_says_why() -> None:
    cubic = RationalBezier([[0, 0], [1, 2], [3, -1], [4, 1]], [1, 2, Fraction(1, 2), 1])
    fit = classify_conic(cubic)
    assert fit.kind == "none" and known(fit.reason).startswith("degree 3, not a conic") and known(fit.residual) > 1e-3
    assert fit.center is None and fit.semi_axes is None and fit.vertex is None


def test_pieces_of_different_conics_are_not_one_conic() -> None:
    parabola = RationalBezier([[0, 1], [1, 1], [2, 0]], [1, 1, 1])  # starts where the quarter ellipse ends
    spline = RationalBSpline.from_beziers([ELLIPSE.to_float(), parabola])
    fit = classify_conic(spline)
    assert fit.kind == "none" and known(fit.reason).startswith("pieces of different conics")
    same = RationalBSpline.from_beziers(list(ELLIPSE.to_float().subdivide([0.25, 0.5])))
    assert classify_conic(same).kind == "ellipse"


def test_a_spline_of_a_thousand_short_arcs_is_one_ellipse_until_one_weight_moves() -> None:
    """All pieces together determine the conic (the first 0.36-degree arc alone gave the semi-axes to 1e-11 only);
    one weight moved by 1 % puts the curve 2.5e-8 of its size off the ellipse: two pieces on other ellipses."""
    ellipse = circles.quadratic_circle(1000).to_float().transform(np.diag([2.0, 1.0, 1.0]))
    fit = classify_conic(ellipse)
    assert fit.kind == "ellipse" and close(fit.semi_axes, [2, 1], 1e-14) and close(fit.center, [0, 0, 0], 1e-14)
    rows = np.array(ellipse.homogeneous)
    rows[5] *= 1.01
    moved = classify_conic(RationalBSpline(2, rows, ellipse.knots))
    assert moved.kind == "none" and known(moved.reason).startswith("pieces of different conics") and known(moved.residual) > 1e-9


def test_not_planar_and_straight_curves_say_why() -> None:
    twisted = RationalBezier([[0, 0, 0], [1, 0, 0], [1, 1, 0], [1, 1, 1]], [1, 1, 1, 1])
    assert known(classify_conic(twisted).reason).startswith("not planar")
    line = RationalBezier([[0, 0, 0], [1, 1, 1], [3, 3, 3]], [1, 2, 1])
    assert known(classify_conic(line).reason).startswith("a straight line")


def test_bad_input_is_an_rbcad_error() -> None:
    with pytest.raises(ShapeError, match="RationalBezier or RationalBSpline"):
        classify_conic([[0, 0], [1, 1]])
    with pytest.raises(ShapeError, match="2-D or 3-D"):
        classify_conic(RationalBezier([[0], [1], [3]], [1, 2, 1]))
    with pytest.raises(ParameterRangeError, match=re.escape("tol must lie in (0, 0.001) (relative), got 0.5")):
        classify_conic(ELLIPSE, tol=0.5)


def test_the_dict_is_strict_json() -> None:
    for curve in (ELLIPSE, PARABOLA, HYPERBOLA, RationalBezier([[0, 0], [1, 2], [3, -1], [4, 1]], [1, 2, 0.5, 1])):
        text = json.dumps(classify_conic(curve).as_dict(), allow_nan=False)
        assert set(json.loads(text)) == {"kind", "center", "axes", "semi_axes", "vertex", "focal_length", "residual", "reason"}


def _exact_conic(points: list[tuple[int, int]], weights: list[Any]) -> tuple[str, list[float] | None, list[float] | None]:
    """(kind, centre, semi-axes) of the rational quadratic, in exact arithmetic (sympy), evaluated to 40 digits."""
    m = sp.Matrix([[w * x, w * y, w] for (x, y), w in zip(points, weights)]).T
    d = sp.Matrix([[0, 0, -2], [0, 1, 0], [-2, 0, 0]])
    inverse = m.inv()
    q = inverse.T * d * inverse
    q2, lin, f = q[:2, :2], q[:2, 2], q[2, 2]
    disc = q2.det()
    if disc == 0:
        return "parabola", None, None
    c = -q2.inv() * lin
    g = -(f + (lin.T * c)[0])
    lams = [sp.N(v, 40) for v in q2.eigenvals(multiple=True)]
    squares = [sp.N(g, 40) / v for v in lams]
    kind = "ellipse" if disc > 0 else "hyperbola"
    if kind == "ellipse":
        semi = sorted((math.sqrt(float(s)) for s in squares), reverse=True)
    else:
        semi = [math.sqrt(float(max(squares))), math.sqrt(float(-min(squares)))]
    return kind, [float(sp.N(v, 40)) for v in c], semi


@pytest.mark.parametrize("exponent", [-300, -100, -8, -3, -1, 1, 3, 8, 100, 300])
def test_extreme_weights_never_give_a_false_conic(exponent: int) -> None:
    """A weight 10^e in the middle: the true conic (sympy, exact) or none, never another."""
    points = [(2, 0), (2, 1), (0, 1)]
    weight = sp.Integer(10) ** exponent
    fit = classify_conic(RationalBezier(points, [1.0, float(weight), 1.0]))
    kind, centre, semi = _exact_conic(points, [1, weight, 1])
    if fit.kind != "none":
        assert fit.kind == kind
        assert close(known(fit.center)[:2], centre, 1e-9 * max(1, max(map(abs, known(centre)))))
        assert close(fit.semi_axes, semi, 1e-9 * max(known(semi)))
    if abs(exponent) >= 8:  # the conic is a line pair or a segment to far below 1e-9 of the size: degenerate
        assert fit.kind == "none" and fit.reason
    cubic = RationalBezier([[2, 0], [2, 1], [1, 1.5], [0, 1]], [1, float(weight), 0.5, 1])
    assert classify_conic(cubic).kind == "none"


@settings(max_examples=examples(80), deadline=None)
@given(
    degree=st.integers(2, 5),
    row=st.integers(0, 5),
    column=st.integers(0, 2),
    relative=st.floats(1e-7, 1e-2),
    sign=st.sampled_from([-1.0, 1.0]),
)
def test_perturbed_ellipses_are_never_the_original(degree: int, row: int, column: int, relative: float, sign: float) -> None:
    """One weight or pole coordinate of the (elevated) quarter ellipse moved by more than the tolerance: a quadratic is
    then another conic, a higher degree none (or, moved by little more than the tolerance, a conic of other parameters);
    never the ellipse 2, 1 at 0 again."""
    curve = ELLIPSE.elevate(degree - 2).to_float()
    rows = np.array(curve.homogeneous)
    i = row % rows.shape[0]
    rows[i, column] += sign * relative * max(abs(rows[i, column]), 1.0)
    fit = classify_conic(RationalBezier.from_homogeneous(rows))
    assert not (fit.kind == "ellipse" and close(fit.semi_axes, [2, 1], 1e-9) and close(fit.center, [0, 0, 0], 1e-9))
    if degree > 2 and relative >= 1e-5:  # far outside the tolerance: no conic at all (closer, a conic of other parameters)
        assert fit.kind == "none" and known(fit.reason).startswith(f"degree {degree}, not a conic")
