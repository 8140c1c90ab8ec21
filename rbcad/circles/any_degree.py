r"""Circles and arcs of any degree 2..12, with stored speed-optimal parametrizations (:mod:`rbcad.circles.composition`)."""

from __future__ import annotations

import functools
from fractions import Fraction
from typing import Any

import numpy as np

from rbcad._validate import degree as valid_degree
from rbcad._validate import integer, shown
from rbcad.circles._common import check_positive, checked_angle, simplified_rows, sized
from rbcad.circles._math import Math, wants_exact
from rbcad.circles.talk import cubic_arc, quadratic_arc, quadratic_circle, quartic_circle
from rbcad.constants import MAX_DEGREE as MAX_DEGREE  # re-exported: rbcad.circles.MAX_DEGREE
from rbcad.errors import ParameterRangeError
from rbcad.kernel.bezier import RationalBezier
from rbcad.kernel.bspline import RationalBSpline

__all__ = ["MAX_DEGREE", "circle", "arc", "optimal_speed_ratio"]


def _optimal_data() -> dict[str, Any]:
    """The stored optima (``scripts/optimize_parametrizations.py``), read once."""
    global _OPTIMAL
    if _OPTIMAL is None:
        import json
        from importlib.resources import files

        _OPTIMAL = json.loads(files("rbcad.circles").joinpath("data/optimal_parametrizations.json").read_text())
    return _OPTIMAL


_OPTIMAL: dict[str, Any] | None = None
#: The stored arc optima: every whole degree of sweep from 1 to 359.
ARC_GRID_DEGREES = range(1, 360)


def optimal_speed_ratio(degree: int, sweep_degrees: int | None = None) -> float:
    """The stored speed ratio of the optimal circle (or arc of ``sweep_degrees``, a whole number 1..359) of even ``degree`` 4..12."""
    data = _optimal_data()
    stored = sorted(int(k) for k in data["circle"])
    if degree not in stored:
        raise ParameterRangeError(
            f"degree must be one of {', '.join(map(str, stored))} (optima are stored for even degrees; odd ones are elevated), got {shown(degree)}"
        )
    if sweep_degrees is None:
        return float(data["circle"][str(degree)]["speed_ratio"])
    for entry in data["arc"][str(degree)]:
        if entry["sweep_degrees"] == sweep_degrees:
            return float(entry["speed_ratio"])
    raise ParameterRangeError(f"sweep_degrees must be a whole number of degrees in 1..359 (the stored grid), got {shown(sweep_degrees)}")


#: The parameters at which :func:`arc` compares its candidates' speed ratios.
_RATIO_GRID = np.linspace(0.0, 1.0, 2001)


@functools.cache
def _arc_table(even: int) -> tuple[np.ndarray, np.ndarray]:
    """The stored arc optima of an even degree as arrays: sweeps (whole degrees) and their parameters, one row each."""
    entries = _optimal_data()["arc"][str(even)]
    grid = np.array([e["sweep_degrees"] for e in entries], dtype=float)
    table = np.array([e["params"] for e in entries])
    grid.setflags(write=False)
    table.setflags(write=False)
    return grid, table


def _exact_params(params: list[float], exact: bool) -> list[Any]:
    return [Fraction(v) for v in params] if exact else list(params)


def circle(
    degree: int,
    *,
    parametrization: str = "optimal",
    pieces: int | None = None,
    radius: Any = 1,
    center: Any = (0, 0),
    exact: bool = False,
) -> RationalBezier | RationalBSpline:
    r"""A full circle of the given degree, with positive weights wherever the degree allows.

    * ``degree`` 2 or 3: a closed spline of ``pieces`` equal arcs (default 4;
      a single quadratic or cubic cannot close a circle), :math:`C^1`.
    * ``degree`` 4: a single quartic; its weights include zeros (no quartic
      full circle has all weights positive); OpenCascade needs a knot at 1/2.
    * ``degree`` >= 5: a single span with all weights positive.

    ``parametrization="optimal"`` (the default) minimises the speed ratio
    :math:`\max|C'|/\min|C'|`: even degrees use the stored minimax optimum of
    the composition :mod:`rbcad.circles.composition` (``scripts/optimize_parametrizations.py``:
    degree 4: 1.2071068, 6: 1.0043756, 8: 1.0000538, 10: 1.0000004,
    12: 1.000000003), odd degrees the even one below, elevated.
    ``"elevated"``: the talk's construction of lowest degree elevated
    (quadratic/cubic splines; the talk's quartic and quintic otherwise).

    With ``exact=True`` the stored coefficients are taken at their binary
    values as Fractions, so the rows are exact rationals and the
    certificate is exactly zero.
    """
    n = valid_degree("degree", degree)
    if parametrization not in ("optimal", "elevated"):
        raise ParameterRangeError(f"parametrization must be 'optimal' or 'elevated', got {shown(parametrization)}")
    if n <= 3:
        integer("pieces", 4 if pieces is None else pieces, 3)
    elif pieces not in (None, 1):
        raise ParameterRangeError(f"pieces must be 1 (or omitted) for degree >= 4, got {shown(pieces)}")
    return sized(_unit_circle(n, parametrization, pieces, bool(exact)), radius, center)


@functools.lru_cache(maxsize=128)
def _unit_circle(n: int, parametrization: str, pieces: int | None, exact: bool) -> RationalBezier | RationalBSpline:
    """The unit circle of :func:`circle`, built once per argument set (curves are immutable)."""
    if n <= 3:
        spline = quadratic_circle(4 if pieces is None else pieces, exact=exact)
        if n == 3:
            spline = RationalBSpline.from_beziers([piece.elevate() for piece in spline.beziers()], spline.breakpoints()[0])
        return spline
    if parametrization == "elevated":
        base = quartic_circle(0, Fraction(1, 3)) if exact else quartic_circle()
        curve = base.elevate(n - 4)
    else:
        even = n - n % 2
        params = _optimal_data()["circle"][str(even)]["params"]
        from rbcad.circles.composition import circle_polynomials, curve_from_polynomials

        one = Fraction(1) if exact else 1.0
        nn, dd = circle_polynomials(even // 2, _exact_params(params, exact), one)
        curve = curve_from_polynomials(nn, dd, full=True).elevate(n - even)
    if n >= 5:
        check_positive(curve, f"circle(degree={n})", "this is a bug: degree >= 5 circles have positive weights")
    return curve


def arc(
    sweep: Any,
    degree: int = 2,
    *,
    parametrization: str = "optimal",
    radius: Any = 1,
    center: Any = (0, 0),
    allow_nonpositive: bool = False,
    exact: bool = False,
) -> RationalBezier:
    r"""A circular arc of angle ``sweep`` as one Bézier span of the given degree, symmetric about +x.

    * degree 2: :func:`quadratic_arc` (``sweep < pi``).
    * degree 3: :func:`cubic_arc` with ``b = 1`` (``sweep < 4*pi/3``).
    * degree 4..12: with ``parametrization="optimal"``, the composition of
      :mod:`rbcad.circles.composition` with coefficients interpolated (in the sweep)
      from the stored optima at every whole degree 1..359, checked against the
      two neighbouring optima and the best of the three kept; all weights are
      positive for every ``sweep < 2*pi``.  Odd degrees: the even one below,
      elevated.  ``"elevated"``: the quadratic (degree 2) or cubic arc elevated.

    The arc is exact for any coefficients (the composition lies on the circle
    identically); the parametrization is near-optimal between grid sweeps.
    """
    n = valid_degree("degree", degree)
    if parametrization not in ("optimal", "elevated"):
        raise ParameterRangeError(f"parametrization must be 'optimal' or 'elevated', got {shown(parametrization)}")
    m = Math(wants_exact(exact, sweep))
    value = checked_angle("sweep", sweep, 0.0, float(2 * np.pi), m)
    if not m.exact:
        return sized(_unit_arc(float(value), n, parametrization, bool(allow_nonpositive)), radius, center)
    return sized(_built_arc(sweep, value, n, parametrization, allow_nonpositive, m), radius, center)


@functools.lru_cache(maxsize=256)
def _unit_arc(sweep: float, n: int, parametrization: str, allow_nonpositive: bool) -> RationalBezier:
    """The float unit arc of :func:`arc`, built once per argument set (curves are immutable; a sketch's arcs repeat)."""
    return _built_arc(sweep, sweep, n, parametrization, allow_nonpositive, Math(False))


def _built_arc(sweep: Any, value: Any, n: int, parametrization: str, allow_nonpositive: bool, m: Math) -> RationalBezier:
    """The unit arc of :func:`arc`: ``sweep`` as given, ``value`` as checked, in ``m``'s arithmetic."""
    exact = m.exact
    if n == 2 or (parametrization == "elevated" and float(value) < np.pi and n != 3):
        return quadratic_arc(sweep, exact=exact).elevate(n - 2)
    if n == 3 or parametrization == "elevated":
        return cubic_arc(sweep, allow_nonpositive=allow_nonpositive, exact=exact).elevate(n - 3)
    even = n - n % 2
    from rbcad.circles.composition import arc_polynomials, curve_from_polynomials, speed_profile

    grid, table = _arc_table(even)
    sweep_deg = float(np.degrees(float(value)))
    candidates = [np.array([np.interp(sweep_deg, grid, table[:, j]) for j in range(table.shape[1])])]
    below = int(np.clip(np.searchsorted(grid, sweep_deg) - 1, 0, len(grid) - 1))
    candidates += [table[below], table[min(below + 1, len(grid) - 1)]]
    tan_quarter = m.sympy_tan(value / 4) if m.exact else float(np.tan(float(value) / 4))
    # the candidates' speed ratios max |C'| / min |C'| on 2001 points, all three in one evaluation
    polynomials = [arc_polynomials(even // 2, float(tan_quarter), list(params)) for params in candidates]
    with np.errstate(divide="ignore", invalid="ignore"):  # a candidate with a weight <= 0 is out anyway
        speed = speed_profile(np.stack([nn for nn, _ in polynomials], axis=1), np.stack([dd for _, dd in polynomials], axis=1), _RATIO_GRID)
    ratios = [
        float(speed[:, c].max() / speed[:, c].min()) if np.min(dd) > 0 and speed[:, c].min() > 0 else float("inf")
        for c, (_, dd) in enumerate(polynomials)
    ]
    best = candidates[ratios.index(min(ratios))]  # the first of equal ratios, as min() takes
    nn, dd = arc_polynomials(even // 2, tan_quarter, _exact_params([float(v) for v in best], m.exact))
    curve = curve_from_polynomials(nn, dd, full=False)
    if m.exact:
        curve = RationalBezier.from_homogeneous(simplified_rows(curve.homogeneous, m))
    curve = curve.elevate(n - even)
    if not allow_nonpositive:
        check_positive(curve, f"arc(sweep={sweep!r}, degree={n})", "pass allow_nonpositive=True to accept it")
    return curve
