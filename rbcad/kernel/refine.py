r"""Exact knot-insertion refinements of a curve: positive weights, and the part between two parameters.

Knot insertion (Boehm) changes the representation, never the curve.  Two
uses need it:

* :func:`positive_weights` — a B-spline whose Bézier rows have weights
  :math:`\le 0` while its denominator :math:`W(u)` stays positive on the domain
  (the quartic circles, with points at infinity) is refined at span midpoints
  until every weight is positive.  Each halving moves the B-spline weights
  towards the values of :math:`W` (the control polygon of a refined spline
  converges to the function), so the loop ends when :math:`\min W > 0`.  A
  denominator that vanishes on the domain admits no positive-weight form.
* :func:`trimmed` — the part of a curve between ``first`` and ``last`` (what an
  OpenCascade edge uses of its curve): knots inserted to full multiplicity at
  both ends, the pieces in between kept.
* :func:`subdivided` — every Bézier span cut into ``parts`` equal spans by
  single knots (the same curve, more knots: what OpenCascade's integrators need,
  :mod:`rbcad.occ.representation`).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from rbcad._hazmat.bspline import multiplicity
from rbcad._validate import integer, shown
from rbcad.errors import ParameterRangeError, ZeroDenominatorError
from rbcad.kernel.bspline import RationalBSpline
from rbcad.kernel.curve import RationalCurve, float_domain

__all__ = ["positive_weights", "trimmed", "subdivided", "MAX_REFINEMENTS"]

#: Refinement levels (each halves every span) tried before giving up on positive weights.
MAX_REFINEMENTS = 10


def _denominator_minimum(spline: RationalBSpline) -> tuple[float, float]:
    """(min W, where) over the domain, from 64 samples per span refined around the minimum."""
    lo, hi = float_domain(spline)
    pieces = max(1, len(spline.bezier_intervals()))
    u = np.linspace(lo, hi, 64 * pieces + 1)
    w = spline.homogeneous_at(u)[:, -1]
    i = int(np.argmin(w))
    local = np.linspace(u[max(i - 1, 0)], u[min(i + 1, u.shape[0] - 1)], 2001)
    wl = spline.homogeneous_at(local)[:, -1]
    j = int(np.argmin(wl))
    return float(min(w.min(), wl.min())), float(local[j] if wl[j] <= w[i] else u[i])


def _negated(spline: RationalBSpline) -> RationalBSpline:
    """The same curve with every homogeneous row negated (W -> -W)."""
    return spline.transform(-np.eye(spline.dim + 1))


def positive_weights(curve: RationalCurve) -> RationalBSpline:
    """The same curve as a float spline whose weights are all > 0 (knot insertion at span midpoints).

    Raises
    ------
    ZeroDenominatorError
        The denominator ``W`` vanishes (or changes sign) on the domain: no
        representation with positive weights exists.
    """
    float_domain(curve)  # an rbcad curve, or a ShapeError
    spline = curve.to_bspline().to_float()
    w = spline.weights
    if np.all(w > 0):
        return spline
    if np.all(w <= 0):  # the same curve with every row negated
        spline = _negated(spline)
        if np.all(spline.weights > 0):
            return spline
    low, where = _denominator_minimum(spline)
    if low <= 0:
        high = float(np.max(np.abs(spline.homogeneous_at(np.linspace(*float_domain(spline), 257))[:, -1])))
        if low < 0 and -low >= high:
            spline = _negated(spline)
        else:
            raise ZeroDenominatorError(
                f"the denominator W(u) reaches {low:.3g} <= 0 at u = {where:.6g}: the curve runs through a point at "
                "infinity there, which no B-spline with positive weights (and so no OpenCascade curve) can represent"
            )
    for _ in range(MAX_REFINEMENTS):
        if np.all(spline.weights > 0):
            return spline
        for a, b in spline.bezier_intervals():
            spline = spline.insert_knot((float(a) + float(b)) / 2)
    if np.all(spline.weights > 0):
        return spline
    raise ZeroDenominatorError(
        f"after {MAX_REFINEMENTS} halvings of every span some weight is still <= 0 (min W = {low:.3g}): "
        "the denominator is too close to zero for OpenCascade"
    )


def trimmed(curve: RationalCurve, first: Any, last: Any) -> RationalBSpline:
    """The part of ``curve`` on ``[first, last]`` (inside its domain) as a clamped spline on that interval.

    Exact for exact curves and parameters; a periodic spline is clamped first.  For a float curve an
    end within the knot tolerance of a knot (:func:`rbcad._hazmat.bspline.knot_tolerance`, rounding:
    an edge's range read from a file) is that knot, so no span shorter than rounding is cut off.
    """
    lo, hi = float_domain(curve)
    a, b = float(first), float(last)
    if not lo <= a < b <= hi:
        raise ParameterRangeError(f"first and last must satisfy {lo} <= first < last <= {hi} (the domain), got {shown(first)}, {last!r}")
    current = curve.to_bspline()
    current = current.clamped() if current.is_periodic else current
    ends = []
    for u in (first, last):
        value = current._snap(u) if lo < float(u) < hi else (current.domain[0] if float(u) == lo else current.domain[1])
        if lo < float(value) < hi:
            s = multiplicity(current.knots, value)
            if s < current.degree:
                current = current.insert_knot(value, current.degree - s)
        ends.append(value)
    if not float(ends[0]) < float(ends[1]):
        raise ParameterRangeError(
            f"first and last must be more than the knot tolerance apart, got {shown(first)}, {last!r} (both are the knot {ends[0]!r})"
        )
    return _between(current, ends[0], ends[1])


def _between(spline: RationalBSpline, a: Any, b: Any) -> RationalBSpline:
    """The part of a clamped ``spline`` on ``[a, b]``, each a knot of multiplicity at least ``p``: its rows and knots cut
    there (NURBS Book §5.3: at a knot of multiplicity ``p`` first at index ``i`` the curve passes through row
    ``i - 1``; at one of multiplicity ``p + 1``, a domain end, the rows on each side end and start there), every knot
    between kept with its multiplicity.

    Not ``from_beziers`` of the spans between: that finds the continuity at each joint anew, and beside a span
    6.5e-9 long (an edge's range just short of a knot of a degree-11 curve, trj3_s1-ct-203.stp) it found C^11 where
    the curve is C^2, and the knot removal that followed put a point 1.4e18 off."""
    p, knots, rows = spline.degree, spline.knots, spline.homogeneous
    i, j = int(np.searchsorted(knots, a, side="left")), int(np.searchsorted(knots, b, side="left"))
    if multiplicity(knots, a) > p:
        head_knots, row_start = knots[i : j + p], i
    else:
        head_knots, row_start = np.concatenate([knots[i : i + 1], knots[i : j + p]]), i - 1
    tail = knots[j + p : j + p + 1] if multiplicity(knots, b) > p else knots[j : j + 1]
    return RationalBSpline(p, rows[row_start:j], np.concatenate([head_knots, tail]))


def subdivided(curve: RationalCurve, parts: int) -> RationalBSpline:
    r"""The same curve with every Bézier span cut into ``parts`` equal spans (single knots, Boehm insertion).

    A span :math:`[a, b]` gets the knots :math:`a + j\,(b - a)/\text{parts}`,
    :math:`j = 1, \dots, \text{parts} - 1`; exact curves get exact (Fraction)
    knots and stay exact.  Periodic splines stay periodic.
    """
    parts = integer("parts", parts, 1)
    spline = curve.to_bspline()
    if parts == 1:
        return spline
    exact = spline.is_exact
    for a, b in list(spline.bezier_intervals()):
        start, step = (a, (b - a) / parts) if exact else (float(a), (float(b) - float(a)) / parts)
        for j in range(1, parts):
            spline = spline.insert_knot(start + j * step)
    return spline
