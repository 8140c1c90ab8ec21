"""The talk's claims checked symbolically (rbcad.analysis.theory) — including its three corrected errors."""

import numpy as np
import pytest
import sympy as sp

from rbcad import RationalBezier
from rbcad.analysis import theory


def test_corrected_quartic_family_is_a_circle_identically() -> None:
    assert theory.quartic_family_residuals() == [0] * 9


def test_slides_three_quarters_fails_whenever_x1_is_not_zero() -> None:
    residuals = theory.slides_quartic_residuals()
    assert any(r != 0 for r in residuals)
    assert all(r.subs(theory.x1, 0) == 0 for r in residuals)
    # and numerically the misprinted curve leaves the circle by about 0.2 (x1 = 0.5, w2 = 1)
    rows = [[float(v.subs({theory.x1: 0.5, theory.w2: 1})) for v in row] for row in sp.Matrix(theory.quartic_family_rows(True)).tolist()]
    points = RationalBezier.from_homogeneous(rows)(np.linspace(0.01, 0.99, 2001))
    assert np.max(np.abs(np.hypot(*points.T) - 1)) > 0.1


@pytest.mark.slow
def test_solving_the_nine_equations_gives_w3_equal_minus_w1_for_every_full_circle() -> None:
    solutions = theory.derive_quartic_family()
    X1, W1, W3, Y1, Y3 = sp.symbols("X1 W1 W3 Y1 Y3")
    full = [s for s in solutions if s.get(Y1, Y1) != 0 and s[W3] == -s[W1].subs({}, simultaneous=True)]
    assert len(full) == 2  # the two orientations of the corrected family
    for s in full:
        assert sp.simplify(s[W3] + s[W1]) == 0
    # sympy also finds a branch with w3 = w1 (the talk omits it; docs/maths.md §8): it is an
    # out-and-back parametrization of an arc (net sweep 0), not a full circle.
    other = [s for s in solutions if s.get(Y1, 0) != 0 and sp.simplify(s[W3] - s[W1]) == 0]
    assert other
    s = other[0]
    values = {X1: 0.5, theory.w2: 1.0}
    rows = [
        [1, 0, 1],
        [0.5, float(s[Y1].subs(values)), 0.5],
        [float(s[sp.Symbol("X2")].subs(values)), float(s[sp.Symbol("Y2")].subs(values)), 1.0],
        [float(s[sp.Symbol("X3")].subs(values)), float(s[Y3].subs(values)), float(s[W3].subs(values))],
        [1, 0, 1],
    ]
    p = RationalBezier.from_homogeneous(rows)(np.linspace(0, 1, 2001))
    assert np.max(np.abs(np.hypot(*p.T) - 1)) < 1e-14
    angle = np.unwrap(np.arctan2(p[:, 1], p[:, 0]))
    assert abs(angle[-1] - angle[0]) < 1e-12 and np.ptp(angle) < np.pi  # goes out and comes back


def test_cubic_positivity_bound_is_240_degrees_not_270() -> None:
    assert theory.cubic_positivity_limit() == 2 * sp.pi / 3
    w1, w2 = theory.cubic_arc_weights(3 * sp.pi / 4, 1)  # the slides' theta = 3 pi / 2 sweep
    assert w1 < 0 and w2 < 0
    # b = 1 is the best b: the bound min(b, 1/b)^(3/2)/2 is largest there
    grid = np.linspace(0.1, 10, 9901)
    bound = np.minimum(grid**1.5, grid**-1.5) / 2  # positivity needs cos(theta) > -bound
    assert abs(grid[np.argmax(bound)] - 1) < 1e-9 and bound.max() == 0.5


def test_talks_quintic_is_its_quartic_elevated() -> None:
    assert theory.quintic_is_elevated_quartic()


def test_ruler_construction() -> None:
    assert theory.ruler_product() == 1
    assert theory.ruler_equals_semicircle() == [0] * 12


def test_no_single_quadratic_or_cubic_closes_a_circle() -> None:
    for n in (2, 3):
        for solution in theory.closed_low_degree_solutions(n):
            # every inner row is a multiple of (1, 0, 1): the curve is the constant point (1, 0)
            for name, value in solution.items():
                if str(name).startswith("y"):
                    assert value == 0
                if str(name).startswith("w"):
                    assert value == sp.Symbol("x" + str(name)[1:])


def test_product_formula() -> None:
    for n in range(4):
        for m in range(4):
            assert theory.product_formula_holds(n, m)
