r"""The talk's claims, derived or refuted with sympy.

Each function returns sympy objects that the tests check; nothing here is
needed to *build* curves.  The circle condition of a degree-``n`` curve with
homogeneous rows :math:`(\tilde x_i, \tilde y_i, w_i)` is that every
coefficient

.. math:: c_k = \sum_{i+j=k} \frac{\binom ni\binom nj}{\binom{2n}{k}}
          (\tilde x_i\tilde x_j + \tilde y_i\tilde y_j - w_iw_j)

vanishes (``docs/maths.md`` §1).
"""

from __future__ import annotations

from typing import Any

import sympy as sp

__all__ = [
    "circle_condition",
    "quartic_family_rows",
    "quartic_family_residuals",
    "derive_quartic_family",
    "slides_quartic_residuals",
    "cubic_arc_weights",
    "cubic_positivity_limit",
    "quintic_is_elevated_quartic",
    "ruler_product",
    "ruler_equals_semicircle",
    "closed_low_degree_solutions",
    "product_formula_holds",
]


def circle_condition(rows: list[list[Any]]) -> list[sp.Expr]:
    """The ``2n+1`` coefficients :math:`c_k` of :math:`\\tilde X^2 + \\tilde Y^2 - W^2` (expanded)."""
    n = len(rows) - 1
    out = []
    for k in range(2 * n + 1):
        total = sp.Integer(0)
        for i in range(max(0, k - n), min(n, k) + 1):
            j = k - i
            xi, yi, wi = rows[i]
            xj, yj, wj = rows[j]
            total += sp.binomial(n, i) * sp.binomial(n, j) / sp.binomial(2 * n, k) * (xi * xj + yi * yj - wi * wj)
        out.append(sp.expand(total))
    return out


x1, w2 = sp.symbols("x1 w2", real=True)


def quartic_family_rows(three_quarters: bool = False) -> list[list[sp.Expr]]:
    """The corrected quartic family in ``x1``, ``w2`` (upper signs); with ``three_quarters`` the slides' misprint."""
    alpha = sp.sqrt(sp.Rational(3, 2) * w2 - x1**2 + sp.Rational(1, 2))
    factor = sp.Rational(3, 4) if three_quarters else sp.Rational(4, 3)
    return [
        [1, 0, 1],
        [x1, alpha, x1],
        [-(3 * w2 - 4 * x1**2 + 2) / 3, factor * x1 * alpha, w2],
        [-x1, -alpha, -x1],
        [1, 0, 1],
    ]


def quartic_family_residuals() -> list[sp.Expr]:
    """:math:`c_0..c_8` of the corrected family, simplified: all identically 0."""
    return [sp.simplify(c) for c in circle_condition(quartic_family_rows())]


def slides_quartic_residuals() -> list[sp.Expr]:
    """:math:`c_0..c_8` with the slides' 3/4: not all zero when ``x1 != 0``."""
    return [sp.factor(sp.simplify(c)) for c in circle_condition(quartic_family_rows(three_quarters=True))]


def derive_quartic_family() -> list[dict[sp.Symbol, sp.Expr]]:
    r"""Solve :math:`c_0 .. c_8 = 0` with :math:`\tilde P_0 = \tilde P_4 = (1, 0, 1)`.

    Unknowns :math:`\tilde x_1, \tilde y_1, w_1, \tilde x_2, \tilde y_2,
    \tilde x_3, \tilde y_3, w_3` for a given :math:`w_2`; returns sympy's
    solutions (each has :math:`w_3 = -w_1`).
    """
    X1, Y1, W1, X2, Y2, X3, Y3, W3 = sp.symbols("X1 Y1 W1 X2 Y2 X3 Y3 W3")
    rows = [[1, 0, 1], [X1, Y1, W1], [X2, Y2, w2], [X3, Y3, W3], [1, 0, 1]]
    equations = [c for c in circle_condition(rows) if c != 0]
    return sp.solve(equations, [W1, X2, Y2, X3, Y3, W3, Y1], dict=True)


def cubic_arc_weights(theta: Any, b: Any) -> tuple[sp.Expr, sp.Expr]:
    """:math:`(w_1, w_2)` of the cubic arc of half-angle ``theta`` (normalised to :math:`w_0 = w_3 = 1`)."""
    c = sp.cos(sp.sympify(theta))
    b = sp.sympify(b)
    return 2 * c / (3 * sp.sqrt(b)) + b / 3, 2 * sp.sqrt(b) * c / 3 + 1 / (3 * b)


def cubic_positivity_limit() -> sp.Expr:
    r"""The largest half-angle with positive weights at ``b = 1``: :math:`\arccos(-1/2) = 2\pi/3` (sweep 240°)."""
    theta = sp.Symbol("theta", positive=True)
    w1, _ = cubic_arc_weights(theta, 1)
    (solution,) = [s for s in sp.solve(sp.Eq(w1, 0), theta) if s.is_positive and s < sp.pi]
    return solution


def quintic_is_elevated_quartic() -> bool:
    """The talk's quintic rows equal the exact elevation of its quartic."""
    from fractions import Fraction

    from rbcad.kernel.bezier import RationalBezier

    quartic = RationalBezier.from_homogeneous([[1, 0, 1], [0, 1, 0], [-1, 0, Fraction(1, 3)], [0, -1, 0], [1, 0, 1]])
    f = Fraction(1, 5)
    talk = [[1, 0, 1], [f, 4 * f, f], [-3 * f, 2 * f, f], [-3 * f, -2 * f, f], [f, -4 * f, f], [1, 0, 1]]
    return quartic.elevate().homogeneous.tolist() == talk


def ruler_product() -> sp.Expr:
    r""":math:`x_- x_+` for the tangent :math:`x\cos\psi + y\sin\psi = 1`: simplifies to 1."""
    psi = sp.Symbol("psi", real=True)
    x_minus = (1 + sp.sin(psi)) / sp.cos(psi)
    x_plus = (1 - sp.sin(psi)) / sp.cos(psi)
    return sp.simplify(x_minus * x_plus)


def ruler_equals_semicircle() -> list[sp.Expr]:
    r"""Row differences between the ruler construction at :math:`x_- = \alpha^3` and ``cubic_semicircle(alpha)``."""
    a = sp.Symbol("alpha", positive=True)
    xm = a**3
    xp = 1 / xm
    ruler_w = [1, 1 / (3 * xm ** sp.Rational(2, 3)), 1 / (3 * xp ** sp.Rational(2, 3)), 1]
    ruler_p = [(0, -1), (2 * xm, -1), (2 * xp, 1), (0, 1)]
    semi_w = [1, 1 / (3 * a**2), a**2 / 3, 1]
    semi_p = [(0, -1), (2 * a**3, -1), (2 / a**3, 1), (0, 1)]
    diffs = []
    for (p, w), (q, v) in zip(zip(ruler_p, ruler_w), zip(semi_p, semi_w)):
        diffs += [sp.simplify(p[0] - q[0]), sp.simplify(p[1] - q[1]), sp.simplify(w - v)]
    return diffs


def closed_low_degree_solutions(n: int) -> list[dict[sp.Symbol, sp.Expr]]:
    r"""All degree-``n`` curves with :math:`\tilde P_0 = \tilde P_n = (1, 0, 1)` on the unit circle.

    For ``n = 2`` and ``n = 3`` every solution makes the homogeneous curve a
    multiple of :math:`(1, 0, 1)`, i.e. the constant point (1, 0): no single
    quadratic or cubic closes a circle.  (A different end scale
    :math:`\tilde P_n = \lambda\tilde P_0`, :math:`\lambda > 0`, is reduced to
    this one by a Möbius reparametrization; :math:`\lambda < 0` makes ``W``
    change sign, i.e. the curve passes through infinity.)
    """
    if n not in (2, 3):
        raise ValueError("n must be 2 or 3")
    symbols = sp.symbols(f"x1:{n} y1:{n} w1:{n}")
    inner = [[symbols[i], symbols[n - 1 + i], symbols[2 * (n - 1) + i]] for i in range(n - 1)]
    rows = [[1, 0, 1]] + inner + [[1, 0, 1]]
    equations = [c for c in circle_condition(rows) if c != 0]
    return sp.solve(equations, list(symbols), dict=True)


def product_formula_holds(n: int, m: int) -> bool:
    """:math:`B_i^nB_j^m = \\binom ni\\binom mj/\\binom{n+m}{i+j}B_{i+j}^{n+m}` for all ``i, j`` (symbolic in t)."""
    t = sp.Symbol("t")

    def b(k: int, deg: int) -> sp.Expr:
        return sp.binomial(deg, k) * t**k * (1 - t) ** (deg - k)

    return all(
        sp.expand(b(i, n) * b(j, m) - sp.binomial(n, i) * sp.binomial(m, j) / sp.binomial(n + m, i + j) * b(i + j, n + m)) == 0
        for i in range(n + 1)
        for j in range(m + 1)
    )
