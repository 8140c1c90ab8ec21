r"""The exact circular arcs of :func:`~rbcad.occ.convert.to_nurbs.to_nurbs`, and the angle each reaches at a parameter.

:func:`arc_over` is the unit arc of :func:`rbcad.circles.angular.angle_arc` from angle ``first`` to ``last`` on the
parameter range [first, last] (2-D homogeneous rows :math:`(w x, w y, w)`, measurable knots), cached; a sweep past a
whole turn is joined from equal arcs of at most a turn each.  :func:`arc_parameter` inverts it (the parameter at which the arc reaches an
angle, radians), :func:`angle_of` maps parameters to angles: the parameter maps of converted circles and surfaces.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from functools import lru_cache

import numpy as np

from rbcad._hazmat.bspline import evaluate
from rbcad.circles.angular import angle_arc
from rbcad.kernel.bspline import RationalBSpline
from rbcad.occ.integrands import local_bases
from rbcad.occ.representation import measurable

__all__ = ["arc_over", "arc_parameter", "angle_of", "clear_arc_caches"]

#: Sweeps are rounded to multiples of 1/_SWEEP_GRID = 2**-46 rad (1.4e-14) before an arc is built, so that the
#: sweeps of a model's arcs that differ only by the rounding of the file's angles share one (base_interface_AP214.STEP:
#: 0.3597559910349559 and ...575, pi and pi - 1 ulp; 8 arcs for 5); the arc's end moves along its circle by at most
#: 7e-15 rad (7e-13 mm on a radius of 100 mm), less than the file's own angles are known to.
_SWEEP_GRID = float(2**46)


@lru_cache(maxsize=1024)
def _unit_arc(sweep: float, degree: int) -> RationalBSpline:
    """:func:`arc_over` from angle 0 to ``sweep``: built once per sweep and degree (most of the cost of an arc is the
    choice of its optimal parametrization, :func:`rbcad.circles.arc`, which depends on the sweep alone)."""
    return measurable(angle_arc(0.0, sweep, degree))


#: How far past a whole turn a sweep is still one turn (relative): a file's 6.28318530718 for 2 pi is 6.6e-14 past it
#: (KiCad's Resistor_Array_SIP*.step). :func:`arc_over` and :func:`_turns` must agree on it: with 1e-15 in one and 1e-12
#: in the other, such a sweep went from each to the other until Python's recursion limit.
_WHOLE_TURN = 1e-12


@lru_cache(maxsize=4096)
def arc_over(first: float, last: float, degree: int) -> RationalBSpline:
    r"""The unit arc from angle ``first`` to ``last`` on [first, last], with measurable knots (2-D, rows ``(wx, wy, w)``).

    :func:`_unit_arc` of the sweep ``last - first``, turned by ``first`` (rows :math:`(c\,wx - s\,wy,\ s\,wx + c\,wy,\ w)`)
    with its knots moved by ``first`` and its ends set to ``first`` and ``last`` exactly: what
    ``measurable(angle_arc(first, last, degree))`` gives, to rounding (``tests/test_nurbs.py``), in half its time on
    base_interface_AP214.STEP (13 ranges, 5 sweeps: 7.8 ms instead of 14.5 at degree 8, measured).  Cached: a model's circles and surfaces of
    revolution mostly share a few angular ranges (whole turns, quarter turns), and the arc is read, never changed."""
    sweep = last - first
    if sweep > 2 * math.pi * (1 + _WHOLE_TURN):  # a face that winds round its axis more than once (a KiCad coil's wire)
        return _turns(first, last, degree)
    unit = _unit_arc(round(sweep * _SWEEP_GRID) / _SWEEP_GRID or sweep, degree)  # (a sweep below the grid as it is)
    c, s = math.cos(first), math.sin(first)
    rows = np.array(unit.float_homogeneous, dtype=float)
    rows[:, 0], rows[:, 1] = c * rows[:, 0] - s * rows[:, 1], s * rows[:, 0] + c * rows[:, 1]
    knots = np.asarray(unit.knots, dtype=float) + first
    knots[: degree + 1], knots[-(degree + 1) :] = first, last
    return RationalBSpline(unit.degree, rows, list(knots))


def _turns(first: float, last: float, degree: int) -> RationalBSpline:
    """:func:`arc_over` over more than a whole turn: ``n`` equal arcs of at most a turn each, joined end to start (their end
    weights are 1: the joint is a knot of multiplicity ``degree``, the curve C0 there in homogeneous space and
    tangent-continuous in space)."""
    pieces = math.ceil((last - first) / (2 * math.pi) - _WHOLE_TURN)
    ends = [first + (last - first) * k / pieces for k in range(pieces)] + [last]
    arcs = [arc_over(a, b, degree) for a, b in zip(ends[:-1], ends[1:])]
    rows = [np.asarray(arcs[0].float_homogeneous, dtype=float)]
    knots = list(np.asarray(arcs[0].knots, dtype=float)[:-1])
    for arc in arcs[1:]:
        rows.append(np.asarray(arc.float_homogeneous, dtype=float)[1:])
        knots += list(np.asarray(arc.knots, dtype=float)[degree + 1 : -1])
    knots.append(last)
    return RationalBSpline(degree, np.concatenate(rows), knots)


@lru_cache(maxsize=4096)
def _angle_table(arc: RationalBSpline) -> tuple[np.ndarray, np.ndarray]:
    """``(x, angle)`` of ``arc`` (an :func:`angle_arc`) at 64 points per span, the angle unwrapped from ``a`` itself
    (cached with the arcs of :func:`arc_over`, which are shared and never changed)."""
    a, b = (float(v) for v in arc.domain)
    grid = np.linspace(a, b, 64 * max(1, len(arc.bezier_intervals())) + 1)
    table = _points_2d(arc, grid)
    turned = a + np.unwrap(np.arctan2(table[:, 1], table[:, 0]) - a)
    return grid, turned - (turned[0] - a)


def arc_parameter(arc: RationalBSpline, angle: np.ndarray) -> np.ndarray:
    r"""The parameters :math:`x` of ``arc`` (an :func:`angle_arc` on :math:`[a, b]`) at which it reaches ``angle``.

    The arc's angle increases with :math:`x` from :math:`a` to :math:`b`.  A first guess interpolates a table of
    the angle at 64 points per span (:func:`_angle_table`); Newton's steps :math:`x \leftarrow x - \delta/\theta'(x)`
    follow, with :math:`\delta = \operatorname{atan2}(T \times P, T \cdot P)` the signed angle from the target
    direction :math:`T` to the point :math:`P = A(x)` (no wrap at :math:`\pm\pi`) and
    :math:`\theta' = (P \times P')/|P|^2`.  Newton's error after a step :math:`s` is about :math:`c\,s^2/(b - a)`
    with :math:`c \approx 1.5` (measured on whole turns, degrees 2 to 12: steps 1.6e-5 then 6e-11 at degree 3), so
    the iteration ends after a step below :math:`10^{-9}(b - a)`: the error left is below 2e-18 of the range
    (1 or 2 steps from the table's guess at degrees 2 to 12, measured; 60 for bisection).
    """
    a, b = (float(v) for v in arc.domain)
    target = np.clip(np.asarray(angle, dtype=float), a, b)
    grid, turned = _angle_table(arc)
    x = np.interp(target, turned, grid)
    tx, ty = np.cos(target), np.sin(target)
    rows = np.asarray(arc.float_homogeneous, dtype=float)
    knots = np.asarray(arc.knots, dtype=float)

    offsets = np.arange(arc.degree + 1)
    for _ in range(12):
        basis, slope, start = local_bases(arc.degree, knots, x)
        local = rows[start[:, None] + offsets]  # the degree + 1 rows that matter at each x
        h, dh = np.einsum("kj,kjc->kc", basis, local), np.einsum("kj,kjc->kc", slope, local)
        point = h[:, :2] / h[:, 2:3]
        velocity = (dh[:, :2] - point * dh[:, 2:3]) / h[:, 2:3]
        delta = np.arctan2(tx * point[:, 1] - ty * point[:, 0], tx * point[:, 0] + ty * point[:, 1])
        rate = (point[:, 0] * velocity[:, 1] - point[:, 1] * velocity[:, 0]) / np.sum(point * point, axis=1)
        step = delta / rate
        x = np.clip(x - step, a, b)
        if float(np.max(np.abs(step), initial=0.0)) <= 1e-9 * (b - a):
            break
    return x


def _points_2d(spline: RationalBSpline, x: np.ndarray) -> np.ndarray:
    """A 2-D rational spline at ``x`` (vectorised Cox–de Boor on its homogeneous rows): (len(x), 2)."""

    rows = np.asarray(spline.float_homogeneous, dtype=float)
    h = evaluate(spline.degree, np.asarray(spline.knots, dtype=float), rows, np.asarray(x, dtype=float))
    return h[:, :2] / h[:, 2:3]


def angle_of(arc: RationalBSpline) -> Callable[[np.ndarray], np.ndarray]:
    """The old parameter of a circle or ellipse converted with the unit ``arc``: the angle its point has at ``t``."""
    a, b = (float(v) for v in arc.domain)

    def angle(t: np.ndarray) -> np.ndarray:
        """At increasing ``t`` (steps below half a turn): the first angle in [a, a + 2 pi), the rest unwrapped from it."""
        point = _points_2d(arc, np.clip(t, a, b))
        raw = np.arctan2(point[:, 1], point[:, 0])
        start = float(np.mod(raw[0] - a, 2 * math.pi))
        if start > 2 * math.pi - 1e-9 and t[0] - a < math.pi:  # -1e-17 on the start: that is a, not a + 2 pi
            start -= 2 * math.pi
        return a + start + np.unwrap(raw - raw[0])

    return angle


def clear_arc_caches() -> None:
    """Forget every arc and angle table built so far."""
    for cached in (arc_over, _unit_arc, _angle_table):
        cached.cache_clear()
