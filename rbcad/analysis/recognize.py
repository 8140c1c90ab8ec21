r"""Is a rational curve a circle?  Fit and measure (pure maths, no OpenCascade).

:func:`classify_circle` samples the curve densely (64 points per Bézier span),
fits the plane (SVD of the centred samples) and the circle in it (algebraic
least squares, exact for points on a circle), and measures the largest
relative deviation of the samples from that circle, in the plane and out of
it:

.. math:: \delta = \max_k \sqrt{(|p_k - c|_{\parallel} - r)^2 + h_k^2}\,/\,\min(r, d) ,

where the circle is the geometric least-squares fit (Gauss–Newton from the algebraic one) and :math:`d` the
curve's size (the largest distance between two samples): a circle or an arc of 60 degrees or more is judged
against its radius, a near-straight arc against its own size.

``exact`` when :math:`\delta \le` ``tol``, ``near`` when :math:`\delta \le`
``near_tol``, otherwise ``not_circle``; a curve whose samples lie within ``tol`` of its size of a straight line is a
line, ``not_circle`` (every huge circle fits it: on samples exactly on a line the fit ran off to a radius of 2e12).
The defaults are :data:`rbcad.constants.CHECK_TOLERANCE` (1e-9, justified there: exporters print 11–12 significant
digits) and :data:`rbcad.constants.NEAR_TOLERANCE`.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from rbcad.constants import CHECK_TOLERANCE, NEAR_TOLERANCE
from rbcad.kernel.curve import float_domain

__all__ = ["CircleFit", "classify_circle"]


@dataclass(frozen=True)
class CircleFit:
    """The verdict on one curve (lengths in the curve's units, sweep in radians)."""

    status: str  # "exact", "near" or "not_circle"
    radius: float | None
    center: tuple[float, float, float] | None
    normal: tuple[float, float, float] | None
    sweep: float | None
    max_rel_deviation: float

    def as_dict(self) -> dict[str, Any]:
        return asdict(self)


def _certified(curve: Any, center: np.ndarray, radius: float, normal: np.ndarray, tol: float, size: float) -> bool:
    r"""The check independent of the samples: the Bernstein coefficients :math:`c_k` of :math:`|\tilde X - cW|^2 - r^2W^2`
    (and :math:`n\cdot(\tilde X - cW)` in 3-D) of every Bézier piece, each against the sum of the absolute values
    of its own terms, are below ``10 * tol``.

    Judging each coefficient by its own terms (not by the largest one) is what catches extreme weights: with a
    weight of 1e300 every sample sits on one pole, the fit is perfect, and the coefficients that betray the
    curve are 1e-300 of the largest — but of the order of their own terms.  Rows are first divided by their
    largest entry (the same curve), so nothing overflows.  The fitted centre and radius are known only to
    ``delta = tol * size`` (``size``: the scale the deviation is measured against); that uncertainty is part of
    each coefficient's scale.
    """
    from rbcad._hazmat import bernstein as _bernstein

    d = curve.dim
    c = np.asarray(center, dtype=float)[:d]
    n = np.asarray(normal, dtype=float)
    for piece in curve.beziers():
        rows = np.asarray(piece.float_homogeneous, dtype=float)
        top = float(np.max(np.abs(rows)))
        if not np.isfinite(top) or top == 0:
            return False
        rows = rows / top
        w = rows[:, -1:]
        rel = rows[:, :-1] - w * c
        delta = tol * size
        terms = np.abs(rows[:, :-1]) + np.abs(w) * np.abs(c)
        loose = terms + np.abs(w) * delta  # the centre known to delta
        ww = _bernstein.product(np.abs(w), np.abs(w))[:, 0]
        scale = _bernstein.product(terms, terms).sum(axis=1) + radius * radius * ww
        # what the fit's uncertainty alone can leave in each coefficient
        slack = _bernstein.product(loose, loose).sum(axis=1) + (radius + delta) ** 2 * ww - scale
        checks = [
            (_bernstein.product(rel, rel).sum(axis=1) - radius * radius * _bernstein.product(w, w)[:, 0], 10 * tol * scale + 10 * slack)
        ]
        if d == 3:
            checks.append((rel @ n, 10 * tol * np.linalg.norm(loose, axis=1)))
        for values, allowed in checks:
            if not (np.all(np.isfinite(values)) and np.all(np.isfinite(allowed))):
                return False
            if np.any(np.abs(values) > allowed):
                return False
    return True


def _geometric_fit(local: np.ndarray, a: float, b: float, radius: float, steps: int = 4) -> tuple[float, float, float]:
    r"""The circle :math:`(a, b, r)` that minimises :math:`\sum_k (|p_k - (a, b)| - r)^2` (geometric least squares,
    Gauss–Newton from the algebraic fit, whose centre is biased on a short arc), kept only where its largest
    deviation is smaller than the algebraic fit's."""

    def worst(a: float, b: float, r: float) -> float:
        return float(np.max(np.abs(np.hypot(local[:, 0] - a, local[:, 1] - b) - r)))

    best, best_worst = (a, b, radius), worst(a, b, radius)
    for _ in range(steps):
        dx, dy = local[:, 0] - a, local[:, 1] - b
        rho = np.hypot(dx, dy)
        if not np.all(rho > 0):
            break
        jacobian = np.c_[-dx / rho, -dy / rho, -np.ones_like(rho)]
        step, *_ = np.linalg.lstsq(jacobian, -(rho - radius), rcond=None)
        a, b, radius = a + float(step[0]), b + float(step[1]), radius + float(step[2])
        if not (np.isfinite(radius) and radius > 0):
            break
        now = worst(a, b, radius)
        if now < best_worst:
            best, best_worst = (a, b, radius), now
    return best


def _diameter(points: np.ndarray) -> float:
    """The largest distance between two of ``points`` (two farthest-point passes: exact for arcs up to a half turn)."""
    far = points[int(np.argmax(np.linalg.norm(points - points[0], axis=1)))]
    return float(np.max(np.linalg.norm(points - far, axis=1)))


def classify_circle(curve: Any, tol: float = CHECK_TOLERANCE, near_tol: float = NEAR_TOLERANCE, per_span: int = 64) -> CircleFit:
    """Fit a circle to ``curve`` (2-D or 3-D RationalBezier / RationalBSpline) and classify it."""
    lo, hi = float_domain(curve)
    spans = curve.bezier_intervals()
    u = np.unique(np.concatenate([np.linspace(float(a), float(b), per_span + 1) for a, b in spans]))
    u = u[(u >= lo) & (u <= hi)]
    points = np.asarray(curve(u), dtype=float)
    if points.shape[1] == 2:
        points = np.c_[points, np.zeros(points.shape[0])]
    centroid = points.mean(axis=0)
    extent = float(np.max(np.linalg.norm(points - centroid, axis=1)))
    if not np.isfinite(extent) or extent == 0:
        return CircleFit("not_circle", None, None, None, None, math.inf)
    _, _, vt = np.linalg.svd(points - centroid, full_matrices=False)  # thin: O(N) memory in the samples
    along = (points - centroid) @ vt[0]
    off_line = float(np.max(np.linalg.norm(points - centroid - along[:, None] * vt[0], axis=1)))
    if off_line <= tol * extent:  # within the tolerance of a straight line: a line (any huge circle fits it too)
        return CircleFit("not_circle", None, None, None, None, math.inf)
    normal = np.cross(vt[0], vt[1])  # right-handed with the in-plane axes, so the angles below turn about it
    x_axis, y_axis = vt[0], vt[1]
    local = (points - centroid) @ np.c_[x_axis, y_axis]
    matrix = np.c_[2 * local, np.ones(local.shape[0])]
    rhs = (local**2).sum(axis=1)
    (a, b, c), *_ = np.linalg.lstsq(matrix, rhs, rcond=None)
    r2 = c + a * a + b * b
    if not r2 > 0:
        return CircleFit("not_circle", None, None, None, None, math.inf)
    radius = math.sqrt(r2)
    if radius > 1e6 * extent:  # a straight line fits a huge circle
        return CircleFit("not_circle", None, None, None, None, math.inf)
    a, b, radius = _geometric_fit(local, a, b, radius)
    if radius > 1e6 * extent:  # the geometric fit ran off along a nearly straight curve
        return CircleFit("not_circle", None, None, None, None, math.inf)
    center = centroid + a * x_axis + b * y_axis
    rel = points - center
    height = rel @ normal
    planar = np.linalg.norm(rel - height[:, None] * normal, axis=1)
    # judged against the radius, or the curve's own size (the largest distance between two samples) when that is
    # smaller: a near-straight arc (whose fitted radius can be anything) is not exact because its deviation is small
    # beside a huge radius; a quarter circle (size 1.41 r) is judged against its radius
    size = min(radius, _diameter(points))
    deviation = float(np.max(np.hypot(planar - radius, height)) / size)
    angles = np.unwrap(np.arctan2(rel @ y_axis, rel @ x_axis))
    closed = np.linalg.norm(points[0] - points[-1]) <= max(tol, 1e-12) * size * 10
    sweep = 2 * math.pi if closed else float(abs(angles[-1] - angles[0]))
    # orient the normal by the direction of travel (counter-clockwise about it)
    if angles[-1] < angles[0]:
        normal = -normal
    status = "exact" if deviation <= tol else ("near" if deviation <= near_tol else "not_circle")
    if status == "exact" and not _certified(curve, center, radius, normal, tol, size):
        status = "near" if deviation <= near_tol else "not_circle"
    if status == "not_circle":
        return CircleFit(status, None, None, None, None, deviation)
    clean = tuple(float(v) + 0.0 for v in normal)
    return CircleFit(status, radius, tuple(float(v) for v in center), clean, sweep, deviation)  # type: ignore[arg-type]
