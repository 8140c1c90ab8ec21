r"""Pcurves as numpy evaluators (values and frames), their knots, and their smooth pieces between the knot
lines of a surface (where the boundary integrand may kink)."""

from __future__ import annotations

from collections.abc import Callable, Iterable
from typing import Any

import numpy as np
from OCP.Geom2d import Geom2d_BSplineCurve, Geom2d_Line, Geom2d_TrimmedCurve
from OCP.gp import gp_Pnt2d, gp_Vec2d

from rbcad._hazmat.bspline import evaluate
from rbcad.occ.curves import bspline_rows
from rbcad.occ.integrands import rational_frames

__all__ = ["pcurve_knots", "smooth_pieces", "NumpyPcurve", "pcurve_values", "pcurve_frames"]

_CROSSING_SAMPLES = 64


def untrimmed(pcurve: Any) -> Any:
    """The curve under every ``Geom2d_TrimmedCurve`` around ``pcurve`` (the same points, its own parameter range)."""
    while isinstance(pcurve, Geom2d_TrimmedCurve):
        pcurve = pcurve.BasisCurve()
    return pcurve


def pcurve_knots(pcurve: Any, first: float, last: float, continuity: int | None = None) -> list[float]:
    """The knots of a B-spline pcurve (a trimmed one's basis) strictly inside ``(first, last)``; with ``continuity``,
    only those where the pcurve is at most that smooth (C^k, k = degree - multiplicity)."""

    basis = untrimmed(pcurve)
    if not isinstance(basis, Geom2d_BSplineCurve):
        return []
    degree = basis.Degree()
    return [
        basis.Knot(i)
        for i in range(1, basis.NbKnots() + 1)
        if first < basis.Knot(i) < last and (continuity is None or degree - basis.Multiplicity(i) <= continuity)
    ]


def smooth_pieces(
    values: Callable[[np.ndarray], np.ndarray],
    first: float,
    last: float,
    u_lines: Any,
    v_lines: Any,
    knots: Iterable[float] = (),
    box: tuple[float, float, float, float] | None = None,
) -> list[tuple[float, float]]:
    """``[first, last]`` cut at ``knots`` and wherever the parameter curve ``values(ts) = (N, 2)`` array of ``(u, v)``
    crosses one of the lines ``u = u_lines[i]`` or ``v = v_lines[j]`` (the knot lines of a surface): pieces on which a
    function of it is smooth.

    Crossings are found on 64 samples and refined to the last bit, all crossings at once: each bracket cut in 16
    parts per call of ``values``, 14 calls; a sample on a line is a cut.  ``box`` (:meth:`NumpyPcurve.box`: a box
    that holds the curve over the range) leaves out the lines that lie outside it, which the curve cannot cross; with no line left, the
    curve is not sampled at all.
    """
    cuts = {first, last} | {float(k) for k in knots if first < k < last}
    u_lines, v_lines = np.asarray(u_lines, dtype=float), np.asarray(v_lines, dtype=float)
    if box is not None:
        u_lines = u_lines[(u_lines >= box[0]) & (u_lines <= box[1])]
        v_lines = v_lines[(v_lines >= box[2]) & (v_lines <= box[3])]
    if not len(u_lines) and not len(v_lines):
        return _between(cuts)
    ts = np.linspace(first, last, _CROSSING_SAMPLES + 1)
    uv = np.asarray(values(ts), dtype=float).reshape(len(ts), 2)
    lo_list, hi_list, columns, levels, sides = [], [], [], [], []
    for column, lines in ((0, u_lines), (1, v_lines)):
        for line in lines:
            side = np.sign(uv[:, column] - line)
            cuts |= {float(t) for t in ts[1:-1][side[1:-1] == 0]}  # a sample right on the line
            for k in np.nonzero(side[:-1] * side[1:] < 0)[0]:
                lo_list.append(ts[k])
                hi_list.append(ts[k + 1])
                columns.append(column)
                levels.append(line)
                sides.append(side[k])
    if lo_list:
        # every bracket cut in 16 at once, 14 times (16**14 > 2**53: to the last bit), in one call of values each
        lo, hi = np.array(lo_list), np.array(hi_list)
        column_index, level, start_side = np.array(columns), np.array(levels), np.array(sides)
        fractions = np.linspace(0.0, 1.0, 17)[1:-1]
        for _ in range(14):
            inner = lo[:, None] + (hi - lo)[:, None] * fractions[None, :]  # (crossings, 15)
            at = np.asarray(values(inner.ravel()), dtype=float).reshape(len(lo), len(fractions), 2)
            chosen = np.take_along_axis(at, column_index[:, None, None].repeat(len(fractions), axis=1), axis=2)[..., 0]
            same = np.sign(chosen - level[:, None]) == start_side[:, None]  # still on the start's side
            count = np.sum(np.cumprod(same, axis=1), axis=1)  # how many of the 15 lie before the crossing
            padded = np.concatenate([lo[:, None], inner, hi[:, None]], axis=1)
            rows = np.arange(len(lo))
            lo, hi = padded[rows, count], padded[rows, count + 1]
        cuts |= {float(t) for t in 0.5 * (lo + hi)}
    return _between(cuts)


def _between(cuts: set[float]) -> list[tuple[float, float]]:
    """The pieces between consecutive ``cuts``."""
    ordered = sorted(cuts)
    return [(a, b) for a, b in zip(ordered[:-1], ordered[1:]) if b > a]


class NumpyPcurve:
    r"""A ``Geom2d_Curve`` evaluated in numpy, its poles read once: :meth:`values`, :meth:`frames` and :meth:`box`.

    A clamped B-spline (the pcurves of STEP files and of rbcad's conversions) from its homogeneous poles,
    :math:`A = \sum_i N_{i,p}(t)\,(w_i P_i, w_i)`, :math:`C = A_{uv} / A_w`, :math:`C' = (A'_{uv} - C A'_w) / A_w`
    (NURBS Book A4.1 and eq. 4.8, vectorised over the parameters), a line (and a degree-1 B-spline of two poles,
    continued past its ends as OpenCascade continues it) as :math:`P + t D`; other curves, a periodic B-spline, and
    parameters beyond a B-spline's domain (where OpenCascade extends its end spans) point by point with ``Value`` and
    ``D1``."""

    def __init__(self, pcurve: Any) -> None:
        self.pcurve = pcurve
        basis = untrimmed(pcurve)
        self.line: tuple[np.ndarray, np.ndarray] | None = None
        self.spline: tuple[int, np.ndarray, np.ndarray] | None = None
        if isinstance(basis, Geom2d_Line):
            line = basis.Lin2d()
            self.line = np.array(line.Location().Coord()), np.array(line.Direction().Coord())
        elif isinstance(basis, Geom2d_BSplineCurve) and not basis.IsPeriodic():
            degree, rows, flat, _ = bspline_rows(basis)
            self.spline = degree, rows, flat
            if degree == 1 and len(rows) == 2 and not basis.IsRational():  # a segment: the line through it
                (a, b), ends = flat[1:3], rows[:, :2]
                direction = (ends[1] - ends[0]) / (b - a)
                self.line = ends[0] - a * direction, direction

    def box(self, first: float, last: float) -> tuple[float, float, float, float] | None:
        """``(u_min, u_max, v_min, v_max)`` of a B-spline's poles, which hold the curve over ``[first, last]`` within
        its domain (the convex hull property: OpenCascade's weights are positive), widened by 64 ulps of its largest
        coordinate (the poles are read back from their weighted rows, and the curve's points are rounded); None for
        any other curve, or a range past the domain (where OpenCascade extends the end spans beyond the poles)."""
        if self.spline is None or not self._in_domain(np.array([first, last])):
            return None
        rows = self.spline[1]
        u, v = rows[:, 0] / rows[:, 2], rows[:, 1] / rows[:, 2]
        margin = 64 * float(np.finfo(float).eps) * max(1.0, float(np.max(np.abs(u))), float(np.max(np.abs(v))))
        return float(u.min()) - margin, float(u.max()) + margin, float(v.min()) - margin, float(v.max()) + margin

    def _in_domain(self, t: np.ndarray) -> bool:
        assert self.spline is not None
        degree, rows, flat = self.spline
        return not t.size or (float(flat[degree]) <= t.min() and t.max() <= float(flat[len(rows)]))

    def values(self, ts: np.ndarray) -> np.ndarray:
        """The points :math:`(u(t), v(t))` at ``ts``: an (N, 2) array."""
        t = np.atleast_1d(np.asarray(ts, dtype=float))
        if self.line is not None:
            origin, direction = self.line
            return origin[None, :] + t[:, None] * direction[None, :]
        if self.spline is None or not self._in_domain(t):
            return np.array([self.pcurve.Value(float(x)).Coord() for x in t], dtype=float).reshape(-1, 2)
        degree, rows, flat = self.spline
        h = evaluate(degree, flat, rows, t)
        return h[:, :2] / h[:, 2:3]

    def frames(self, ts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """The points :math:`(u, v)` and tangents :math:`(u', v')` at ``ts``: two (N, 2) arrays."""
        t = np.atleast_1d(np.asarray(ts, dtype=float))
        if self.line is not None:
            origin, direction = self.line
            return origin[None, :] + t[:, None] * direction[None, :], np.tile(direction, (len(t), 1))
        if self.spline is None or not self._in_domain(t):
            points, tangents = np.empty((len(t), 2)), np.empty((len(t), 2))
            point, tangent = gp_Pnt2d(), gp_Vec2d()
            for k, x in enumerate(t):
                self.pcurve.D1(float(x), point, tangent)
                points[k], tangents[k] = point.Coord(), tangent.Coord()
            return points, tangents
        degree, rows, flat = self.spline
        return rational_frames(degree, flat, rows, t)


def pcurve_values(pcurve: Any) -> Callable[[np.ndarray], np.ndarray]:
    """``ts -> (N, 2)`` array of a ``Geom2d_Curve``'s points :math:`(u(t), v(t))` (:meth:`NumpyPcurve.values`; for
    :func:`smooth_pieces`, and the pcurve fits of :mod:`rbcad.occ.convert.to_nurbs`)."""
    return NumpyPcurve(pcurve).values


def pcurve_frames(pcurve: Any) -> Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]]:
    """``ts -> (points, tangents)``, (N, 2) arrays of a ``Geom2d_Curve``'s :math:`(u, v)` and :math:`(u', v')`
    (:meth:`NumpyPcurve.frames`)."""
    return NumpyPcurve(pcurve).frames
