"""Shared pieces of the circle constructions: arithmetic choice, validation of angles and weights, sizing."""

from __future__ import annotations

from fractions import Fraction
from typing import Any

import numpy as np

from rbcad._validate import as_rows, finite_float, positive_number, shown
from rbcad.circles._math import Math
from rbcad.errors import NonPositiveWeightError, ParameterRangeError, ShapeError
from rbcad.kernel.bezier import RationalBezier

EPS = float(np.finfo(float).eps)


def sized(curve: Any, radius: Any = 1, center: Any = (0, 0)) -> Any:
    """A unit-circle curve scaled by ``radius`` (> 0; exact stays exact) and moved to ``center`` (a 2-vector)."""
    r = positive_number("radius", radius)
    c = as_rows("center", center, ndim=1)
    if c.shape[0] != 2:
        raise ShapeError(f"center must be a 2-vector (x, y), got {c.shape[0]} entries")
    out = curve
    if r != 1:
        out = out.scale(r)
    if any(v != 0 for v in c):
        out = out.translate(c)
    return out


def checked_angle(name: str, value: Any, low: float, high: float, m: Math, *, inclusive_high: bool = False) -> Any:
    """Validate an angle in (low, high) and return it in the construction's arithmetic."""
    number = finite_float(name, value)
    ok = low < number < high or (inclusive_high and number == high)
    if not ok:
        bracket = "]" if inclusive_high else ")"
        raise ParameterRangeError(f"{name} must lie in ({low!r}, {high!r}{bracket} radians, got {shown(value)}")
    return m.num(value)


def check_positive(curve: RationalBezier, what: str, hint: str) -> None:
    """Positive weights, with a margin of a few ulps so float rounding cannot fake positivity."""
    w = [float(v) for v in curve.weights]
    exact_min = min(curve.weights) if curve.is_exact else None
    limit = 8 * EPS * max(abs(v) for v in w)
    if (exact_min is not None and not exact_min > 0) or min(w) <= limit:
        raise NonPositiveWeightError(f"{what}: the weights would be {[round(v, 12) for v in w]}, not all > 0; {hint}")


# ---------------------------------------------------------------- helpers
def as_rows_in(rows: list[list[Any]], m: Math) -> np.ndarray:
    """``rows`` in the construction's arithmetic: exact sympy numbers (fractions as rationals) or float64."""
    if m.exact:
        import sympy

        out = np.empty((len(rows), len(rows[0])), dtype=object)
        for i, row in enumerate(rows):
            for j, v in enumerate(row):
                out[i, j] = sympy.nsimplify(v) if isinstance(v, Fraction) else sympy.sympify(v)
        return out
    return np.array(rows, dtype=float)


def simplified_rows(rows: np.ndarray, m: Math) -> np.ndarray:
    """``rows`` simplified (radicals rationalised) in exact arithmetic; float64 as they are otherwise.

    An entry with a trigonometric function (an arc of a sweep given as a number: ``tan(sweep/4)``) is a rational
    function of it, cancelled (:func:`sympy.cancel`, exact, milliseconds) rather than put through :func:`sympy.simplify`
    (seconds each: ``rbcad build arc`` took 16 s).
    """
    if not m.exact:
        return np.asarray(rows, dtype=float)
    import sympy
    from sympy.functions.elementary.trigonometric import TrigonometricFunction

    out = np.empty(rows.shape, dtype=object)
    for index, v in np.ndenumerate(rows):
        expression = sympy.sympify(v)
        if expression.has(TrigonometricFunction):  # a rational function of tan(sweep/4): cancel is exact, simplify slow
            out[index] = sympy.cancel(expression)
        else:
            out[index] = sympy.radsimp(sympy.simplify(expression))
    return out
