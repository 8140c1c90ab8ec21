r"""Rational B-spline (NURBS) curves in homogeneous coordinates.

A degree-``p`` rational B-spline with ``N`` homogeneous rows
:math:`\tilde P_i = (w_i b_i, w_i)` and knots :math:`u_0 \le \dots \le u_{N+p}` is

.. math:: C(u) = \frac{\sum_i N_{i,p}(u)\, w_i b_i}{\sum_i N_{i,p}(u)\, w_i},
          \qquad u \in [u_p, u_N].

Knot vectors may be clamped (end knots of multiplicity ``p+1``, the curve
interpolates its end rows) or not; a *periodic* spline is stored as the
unclamped representation of one period (its last ``p`` rows repeat its first
``p``).  Each span is a rational Bézier curve (:meth:`RationalBSpline.beziers`).
"""

from __future__ import annotations

from collections.abc import Sequence
from dataclasses import dataclass
from fractions import Fraction
from typing import Any

import numpy as np

from rbcad._hazmat import bernstein as _bernstein
from rbcad._hazmat import bspline as _bspline
from rbcad._hazmat.exact import exact_array, exact_scalar, is_exact, to_float_array
from rbcad._validate import as_knots, as_parameters, as_rows, finite_float, integer
from rbcad.errors import KnotVectorError, ParameterRangeError, ShapeError, ZeroDenominatorError
from rbcad.kernel.bezier import RationalBezier
from rbcad.kernel.curve import MAX_KERNEL_DEGREE, RationalCurve, projective_distance

__all__ = ["RationalBSpline", "JointContinuity"]


@dataclass(frozen=True)
class JointContinuity:
    """How smoothly a spline's pieces join at one knot (or at the seam of a closed curve).

    Attributes
    ----------
    parameter : float
        The knot value (for the seam: the domain's start).
    multiplicity : int
        Multiplicity of the knot in the knot vector (for a clamped seam, ``p``
        from the joined ends; for a periodic seam, its periodic multiplicity).
    seam : bool
        True for the closing joint of a closed curve.
    homogeneous : int
        Largest ``k`` (up to ``p``) such that the homogeneous curve
        :math:`(\\tilde X, W)` is :math:`C^k` there; ``-1`` if the ends do not
        meet.  This bounds how far the knot multiplicity could be reduced.
    parametric : int
        Largest ``k`` (up to ``p + 1``) such that the rational curve is
        :math:`C^k` in its parameter; ``-1`` if the ends do not meet.
    geometric : int
        ``0``, ``1`` (unit tangents agree) or ``2`` (curvature vectors agree too);
        ``-1`` if the ends do not meet.
    tangent_angle : float
        Angle (radians) between the one-sided tangents.
    """

    parameter: float
    multiplicity: int
    seam: bool
    homogeneous: int
    parametric: int
    geometric: int
    tangent_angle: float


class RationalBSpline(RationalCurve):
    r"""A rational B-spline curve with homogeneous rows.

    Parameters
    ----------
    degree : int
        ``p >= 1``.
    homogeneous : array_like, shape ``(N, d+1)``
        Rows :math:`(w_i b_i, w_i)`; ``N >= p + 1``.
    knots : array_like, shape ``(N + p + 1,)``
        Non-decreasing, finite, with :math:`u_p < u_N`; interior
        multiplicities at most ``p`` (the curve is at least continuous), end
        multiplicities at most ``p + 1``.

    Examples
    --------
    >>> import numpy as np
    >>> s = np.sqrt(0.5)
    >>> rows = [[1, 0, 1], [s, s, s], [0, 1, 1], [-s, s, s], [-1, 0, 1]]
    >>> half = RationalBSpline(2, rows, [0, 0, 0, 1, 1, 2, 2, 2])
    >>> bool(np.allclose(np.hypot(*half(np.linspace(0, 2, 9)).T), 1))
    True
    """

    __slots__ = ("_degree", "_float_knots", "_knots", "_period_rows", "_pieces")

    def __init__(self, degree: int, homogeneous: Any, knots: Any) -> None:
        p = integer("degree", degree, 1, MAX_KERNEL_DEGREE)
        rows = as_rows("homogeneous", homogeneous, min_rows=p + 1)
        if rows.shape[1] < 2:
            raise ShapeError(f"homogeneous rows need d+1 >= 2 columns, got shape {rows.shape}")
        u = as_knots("knots", knots)
        self._init(p, rows, u, None)

    def _init(self, p: int, rows: np.ndarray, knots: np.ndarray, period_rows: int | None) -> None:
        n = rows.shape[0]
        if knots.shape[0] != n + p + 1:
            raise KnotVectorError(
                f"knots must have N + p + 1 = {n} + {p} + 1 = {n + p + 1} entries for {n} rows of degree {p}, got {knots.shape[0]}"
            )
        if not knots[p] < knots[n]:
            raise KnotVectorError(f"the domain [knots[{p}], knots[{n}]] = [{knots[p]}, {knots[n]}] must have positive length")
        values, counts = _bspline.distinct(knots)
        for value, count in zip(values, counts):
            inside = knots[p] < value < knots[n]
            limit = p if inside else p + 1
            if count > limit:
                where = "an interior" if inside else "an end"
                raise KnotVectorError(
                    f"knot {value} has multiplicity {count}, but {where} knot of a degree-{p} spline may have at most {limit}"
                )
        if all(w == 0 for w in rows[:, -1]):
            raise ZeroDenominatorError("every weight is zero: W(u) = 0 everywhere, so the curve has no point")
        exact = is_exact(rows) or is_exact(knots)
        if exact:
            rows, knots = exact_array(rows), exact_array(knots)
        knots.setflags(write=False)
        self._degree = p
        self._knots = knots
        self._float_knots = to_float_array(knots) if exact else knots
        self._float_knots.setflags(write=False)
        self._period_rows = period_rows
        self._pieces: tuple[np.ndarray, np.ndarray, list[np.ndarray]] | None = None
        self._store_rows(rows)

    def _with_rows(self, rows: np.ndarray) -> RationalBSpline:
        return RationalBSpline._make(self._degree, rows, self._knots, self._period_rows)

    @classmethod
    def _make(cls, p: int, rows: np.ndarray, knots: np.ndarray, period_rows: int | None = None) -> RationalBSpline:
        spline = cls.__new__(cls)
        spline._init(p, np.array(rows), np.array(knots), period_rows)
        return spline

    # ----------------------------------------------------------- builders
    @classmethod
    def periodic(cls, degree: int, homogeneous: Any, knots: Any) -> RationalBSpline:
        r"""A closed, periodic spline from the rows and knots of one period.

        Parameters
        ----------
        degree : int
            ``p >= 1``.
        homogeneous : array_like, shape ``(N, d+1)``
            The ``N >= max(p, 2)`` distinct rows (``N = p``: one closed span
            whose seam knot has multiplicity ``p``).
        knots : array_like, shape ``(N + 1,)``
            The flat knots :math:`u_0 \le \dots \le u_N` of one period
            :math:`T = u_N - u_0`; the row :math:`\tilde P_i` belongs to the
            basis function starting at :math:`u_{i}` (shifted by ``-p``
            periodically, as in the periodic extension
            :math:`u_{i+N} = u_i + T`).
        """
        p = integer("degree", degree, 1, MAX_KERNEL_DEGREE)
        rows = as_rows("homogeneous", homogeneous, min_rows=max(p, 2))
        flat = as_knots("knots", knots)
        n = rows.shape[0]
        if flat.shape[0] != n + 1:
            raise KnotVectorError(f"a periodic spline with {n} rows needs {n + 1} knots (one period), got {flat.shape[0]}")
        if not flat[0] < flat[n]:
            raise KnotVectorError("the period knots[-1] - knots[0] must be positive")
        period = flat[n] - flat[0]
        extended = [flat[i % n] + period * (i // n) for i in range(-p, n + p + 1)]
        ext_knots = np.array(extended, dtype=flat.dtype)
        ext_rows = np.concatenate([rows, rows[:p]])
        spline = cls.__new__(cls)
        spline._init(p, ext_rows, ext_knots, n)
        return spline

    @classmethod
    def from_beziers(
        cls,
        pieces: Sequence[RationalBezier],
        breakpoints: Any = None,
        *,
        periodic: bool = False,
        rtol: float = 1e-12,
    ) -> RationalBSpline:
        r"""Join a chain of rational Bézier pieces into one spline.

        Parameters
        ----------
        pieces : sequence of RationalBezier
            Consecutive pieces: each ends where the next starts (the same
            homogeneous point up to a factor, which is divided out).  Pieces of
            lower degree are elevated to the highest one.
        breakpoints : array_like, optional
            ``len(pieces) + 1`` increasing parameters; piece ``k`` runs over
            ``[breakpoints[k], breakpoints[k+1]]``.  Default ``0, 1, ..., K``.
        periodic : bool
            Return a periodic spline; the chain must close (the last piece ends
            on the first row of the first).
        rtol : float
            Relative tolerance for "the same point" and "the same derivative"
            of float pieces (exact pieces are compared exactly).  Derivative
            jumps of the homogeneous curve below ``rtol`` times their scale
            count as rounding.

        Notes
        -----
        Each interior knot starts with multiplicity ``p`` (the pieces meet) and
        is removed once for every order ``k`` up to which the *homogeneous*
        curve is :math:`C^k` there, so a multiplicity is reduced only where
        the pieces really join that smoothly; a joint of order ``p`` or more
        disappears (the pieces are one polynomial).
        """
        if len(pieces) == 0:
            raise ShapeError("pieces must hold at least one RationalBezier")
        for i, piece in enumerate(pieces):
            if not isinstance(piece, RationalBezier):
                raise ShapeError(f"pieces[{i}] must be a RationalBezier, got {type(piece).__name__}")
        dims = {piece.dim for piece in pieces}
        if len(dims) != 1:
            raise ShapeError(f"pieces must all have the same dimension, got {sorted(dims)}")
        rtol = finite_float("rtol", rtol)
        if rtol < 0:
            raise ParameterRangeError(f"rtol must be >= 0, got {rtol}")
        p = max(piece.degree for piece in pieces)
        p = max(p, 1)
        exact = all(piece.is_exact for piece in pieces)
        chain = [piece.elevate(p - piece.degree) for piece in pieces]
        rows_list = [c.homogeneous if exact else c.float_homogeneous for c in chain]
        k = len(chain)
        knots_b = _breakpoints(breakpoints, k, exact)
        scaled = [np.array(rows_list[0])]
        for i in range(1, k):
            factor = _join_factor(scaled[-1][-1], rows_list[i][0], rtol, exact, f"piece {i - 1} ends where piece {i} starts")
            scaled.append(np.array(rows_list[i]) / factor)
        if periodic:
            factor = _join_factor(scaled[-1][-1], scaled[0][0], rtol, exact, "the last piece ends where the first starts")
            if not _same(factor, 1, rtol, exact):
                raise ShapeError(
                    "periodic=True needs the closing rows to agree, but after joining the pieces the last row is "
                    f"{factor} times the first; reparametrize a piece (RationalBezier.reparametrize) to fix the scale"
                )
        orders = [
            _homogeneous_order(scaled[i], scaled[i + 1], knots_b[i + 1] - knots_b[i], knots_b[i + 2] - knots_b[i + 1], rtol, exact)
            for i in range(k - 1)
        ]
        if not periodic:
            knots, rows = _full_chain(p, scaled, knots_b)
            knots, rows = _reduce(p, knots, rows, [(p * (i + 2), orders[i]) for i in range(k - 1)])
            return cls._make(p, rows, knots)
        seam = _homogeneous_order(scaled[-1], scaled[0], knots_b[-1] - knots_b[-2], knots_b[1] - knots_b[0], rtol, exact)
        return _periodic_from_chain(cls, p, scaled, knots_b, orders + [seam])

    # ------------------------------------------------------------------ data
    @property
    def degree(self) -> int:
        """The degree ``p``."""
        return self._degree

    @property
    def knots(self) -> np.ndarray:
        """The read-only knot vector (``N + p + 1`` entries; for a periodic spline, of the unclamped form)."""
        return self._knots

    @property
    def domain(self) -> tuple[Any, Any]:
        """The parameter interval :math:`[u_p, u_N]`."""
        return self._knots[self._degree], self._knots[self._rows.shape[0]]

    @property
    def is_periodic(self) -> bool:
        """True for a spline made by :meth:`periodic` (or ``from_beziers(..., periodic=True)``)."""
        return self._period_rows is not None

    @property
    def is_clamped(self) -> bool:
        """True when both end knots have multiplicity ``p + 1``."""
        p, n = self._degree, self._rows.shape[0]
        return bool(self._knots[0] == self._knots[p] and self._knots[n] == self._knots[n + p])

    def periodic_data(self) -> tuple[np.ndarray, np.ndarray]:
        """``(rows, flat_knots)`` of one period, as given to :meth:`periodic`."""
        if self._period_rows is None:
            raise ShapeError("periodic_data() needs a periodic spline; this one is not periodic")
        n, p = self._period_rows, self._degree
        return self._rows[:n].copy(), self._knots[p : p + n + 1].copy()

    def breakpoints(self) -> tuple[np.ndarray, np.ndarray]:
        """Distinct knot values inside and at the ends of the domain, and their multiplicities."""
        lo, hi = self.domain
        values, counts = _bspline.distinct(self._knots)
        keep = [(v, c) for v, c in zip(values, counts) if lo <= v <= hi]
        return np.array([v for v, _ in keep], dtype=self._knots.dtype), np.array([c for _, c in keep])

    def to_bspline(self) -> RationalBSpline:
        """The spline itself (the shared curve interface)."""
        return self

    def to_float(self) -> RationalBSpline:
        """The same spline with float64 rows and knots."""
        return RationalBSpline._make(self._degree, self.float_homogeneous, self._float_knots, self._period_rows)

    def __repr__(self) -> str:
        kind = "exact" if self.is_exact else "float"
        form = "periodic" if self.is_periodic else ("clamped" if self.is_clamped else "unclamped")
        return f"RationalBSpline(degree={self._degree}, rows={self._rows.shape[0]}, dim={self.dim}, {form}, {kind})"

    # ------------------------------------------------------------ evaluation
    def __call__(self, u: Any) -> np.ndarray:
        """The point(s) :math:`C(u)` for ``u`` in the domain (vectorised)."""
        return self.evaluate(u)

    def evaluate(self, u: Any) -> np.ndarray:
        """Same as calling the spline."""
        return self.derivatives(u, 0)[0]

    def homogeneous_at(self, u: Any) -> np.ndarray:
        r"""The homogeneous point :math:`(\tilde X(u), W(u))`."""
        flat, scalar = self._parameters(u)
        lifted = self._lifted(flat, 0)[0].T
        return lifted[0] if scalar else lifted

    def derivative(self, u: Any, order: int = 1) -> np.ndarray:
        """The ``order``-th derivative of the rational curve (NURBS Book eq. 4.8)."""
        return self.derivatives(u, order)[order]

    def derivatives(self, u: Any, order: int) -> list[np.ndarray]:
        """``[C(u), C'(u), ..., C^(order)(u)]``.

        Evaluated span by span on the Bézier pieces (extracted once, exactly
        for exact splines, and cached): each parameter is mapped to its
        piece's [0, 1] and the piece's homogeneous derivatives are scaled by
        :math:`1/h^k`, ``h`` the span length.
        """
        order = integer("order", order, 0)
        flat, scalar = self._parameters(u)
        lifted = self._lifted(flat, order)
        w = lifted[0][-1]
        bad = np.flatnonzero(w == 0)
        if bad.size:
            raise ZeroDenominatorError(f"W(u) = 0 at u = {float(flat[bad[0]])!r}: the curve is at infinity there")
        result = _bernstein.rational_derivatives([x.T for x in lifted])
        return [r[0] for r in result] if scalar else result

    def _lifted(self, flat: np.ndarray, order: int) -> list[np.ndarray]:
        """Homogeneous derivatives 0..order at ``flat``, each shaped ``(d+1, m)``."""
        starts, lengths, pieces = self._float_pieces()
        which = np.clip(np.searchsorted(starts, flat, side="right") - 1, 0, len(pieces) - 1)
        out = [np.empty((self.dim + 1, flat.shape[0])) for _ in range(order + 1)]
        groups: list[tuple[int, Any]]
        if len(pieces) == 1:
            groups = [(0, slice(None))]
        else:
            sort = np.argsort(which, kind="stable")
            bounds = np.searchsorted(which[sort], np.arange(len(pieces) + 1))
            groups = [(k, sort[bounds[k] : bounds[k + 1]]) for k in range(len(pieces)) if bounds[k + 1] > bounds[k]]
        for k, index in groups:
            local = np.clip((flat[index] - starts[k]) / lengths[k], 0.0, 1.0)
            for j in range(order + 1):
                values = _bernstein.evaluate_columns(_bernstein.hodograph(pieces[k], j), local)
                out[j][:, index] = values / lengths[k] ** j if j else values
        return out

    def _float_pieces(self) -> tuple[np.ndarray, np.ndarray, list[np.ndarray]]:
        if self._pieces is None:
            intervals = self.bezier_intervals()
            starts = np.array([float(a) for a, _ in intervals])
            lengths = np.array([float(b) - float(a) for a, b in intervals])
            self._pieces = (starts, lengths, [piece.float_homogeneous for piece in self.beziers()])
        return self._pieces

    def _parameters(self, u: Any) -> tuple[np.ndarray, bool]:
        lo, hi = self.domain
        return as_parameters("u", u, float(lo), float(hi))

    # ------------------------------------------------------ exact operations
    def insert_knot(self, u: Any, times: int = 1) -> RationalBSpline:
        """The same curve with the knot ``u`` (inside the domain) inserted ``times`` times (Boehm).

        The resulting multiplicity may not exceed ``p``.  Exact splines stay
        exact for an exact ``u``.
        """
        times = integer("times", times, 1)
        lo, hi = self.domain
        value = exact_scalar(u) if self.is_exact else finite_float("u", u)
        if not lo < value < hi:
            raise ParameterRangeError(f"u must lie strictly inside the domain ({lo}, {hi}), got {u}")
        s = _bspline.multiplicity(self._knots, value)
        if s + times > self._degree:
            raise ParameterRangeError(
                f"times must be <= {self._degree - s}: knot {u} already has multiplicity {s} and a degree-{self._degree} spline allows at most {self._degree}"
            )
        if self.is_periodic:
            return self._periodic_insert(value, times)
        knots, rows = _bspline.insert_knot(self._degree, self._knots, self._rows, value, times)
        return RationalBSpline._make(self._degree, rows, knots)

    def _periodic_insert(self, value: Any, times: int) -> RationalBSpline:
        # Insert into every period of a three-period copy, then read the middle period back.
        p = self._degree
        rows, flat = self.periodic_data()
        n = rows.shape[0]
        period = flat[-1] - flat[0]
        knots3 = np.array([flat[i % n] + period * (i // n) for i in range(-p, 3 * n + p + 1)], dtype=flat.dtype)
        rows3 = np.concatenate([rows, rows, rows, rows[:p]])
        for shift in (0, 1, 2):
            knots3, rows3 = _bspline.insert_knot(p, knots3, rows3, value + period * shift, times)
        return _read_middle_period(p, knots3, rows3, flat[0] + period, period, n + times)

    def clamped(self) -> RationalBSpline:
        """The same curve on the same domain with clamped end knots (knot insertion at the ends)."""
        p = self._degree
        knots, rows = self._knots, self._rows
        lo, hi = self.domain
        for end in (lo, hi):
            s = _bspline.multiplicity(knots, end)
            if s < p:
                knots, rows = _bspline.insert_knot(p, knots, rows, end, p - s)
        last_start = max(i for i, k in enumerate(knots) if k == lo)
        first_end = min(i for i, k in enumerate(knots) if k == hi)
        new_rows = rows[last_start - p : first_end]
        new_knots = np.concatenate(
            [np.array([lo] * (p + 1), dtype=knots.dtype), knots[last_start + 1 : first_end], np.array([hi] * (p + 1), dtype=knots.dtype)]
        )
        return RationalBSpline._make(p, new_rows, new_knots)

    def bezier_intervals(self) -> list[tuple[Any, Any]]:
        """The parameter interval of each Bézier piece (the non-empty knot spans of the domain)."""
        values, _ = self.breakpoints()
        return list(zip(values[:-1], values[1:]))

    def beziers(self) -> list[RationalBezier]:
        """The rational Bézier pieces, one per non-empty knot span, each on [0, 1].

        Exact knot insertion to multiplicity ``p`` at every interior knot.
        """
        spline = self.clamped()
        p = spline._degree
        knots, rows = spline._knots, spline._rows
        values, counts = _bspline.distinct(knots)
        for value, count in zip(values[1:-1], counts[1:-1]):
            if count < p:
                knots, rows = _bspline.insert_knot(p, knots, rows, value, p - count)
        n_pieces = (rows.shape[0] - 1) // p
        return [RationalBezier.from_homogeneous(rows[i * p : i * p + p + 1]) for i in range(n_pieces)]

    def reversed(self) -> RationalBSpline:
        """The same curve traversed backwards on the same domain: :math:`C_{rev}(u) = C(a + b - u)`."""
        lo, hi = self.domain
        knots = (lo + hi) - self._knots[::-1]
        rows = self._rows[::-1].copy()
        if self._period_rows is not None:
            # The reversed extended rows are again of periodic form (last p rows = first p).
            n, p = self._period_rows, self._degree
            return RationalBSpline.periodic(p, rows[:n], knots[p : p + n + 1])
        return RationalBSpline._make(self._degree, rows, knots)

    # ---------------------------------------------------------- continuity
    def continuity(self, rtol: float = 1e-10) -> list[JointContinuity]:
        """Continuity at every interior knot and, for a closed curve, at the seam.

        ``rtol`` is relative to the size of the compared derivatives.
        """
        rtol = finite_float("rtol", rtol)
        pieces = self.beziers()
        intervals = [(float(a), float(b)) for a, b in self.bezier_intervals()]
        values, counts = self.breakpoints()
        report = []
        for i in range(len(pieces) - 1):
            h1 = intervals[i][1] - intervals[i][0]
            h2 = intervals[i + 1][1] - intervals[i + 1][0]
            report.append(_joint(pieces[i], pieces[i + 1], h1, h2, float(values[i + 1]), int(counts[i + 1]), False, self._degree, rtol))
        if self.is_closed():
            h1 = intervals[-1][1] - intervals[-1][0]
            h2 = intervals[0][1] - intervals[0][0]
            mult = int(counts[0]) if self.is_periodic else self._degree
            report.append(_joint(pieces[-1], pieces[0], h1, h2, float(values[0]), mult, True, self._degree, rtol))
        return report


# ---------------------------------------------------------------- helpers
def _breakpoints(breakpoints: Any, k: int, exact: bool) -> np.ndarray:
    if breakpoints is None:
        values: list[Any] = [Fraction(i) for i in range(k + 1)] if exact else [float(i) for i in range(k + 1)]
        return np.array(values, dtype=object if exact else float)
    array = as_knots("breakpoints", breakpoints)
    if array.shape[0] != k + 1:
        raise ShapeError(f"breakpoints must have len(pieces) + 1 = {k + 1} entries, got {array.shape[0]}")
    if any(b <= a for a, b in zip(array[:-1], array[1:])):
        raise KnotVectorError("breakpoints must be strictly increasing")
    if exact and not is_exact(array):
        array = exact_array(array)
    if not exact and is_exact(array):
        array = to_float_array(array)
    return array


def _same(a: Any, b: Any, rtol: float, exact: bool) -> bool:
    if exact:
        return bool(a == b)
    return abs(float(a) - float(b)) <= rtol * max(abs(float(a)), abs(float(b)), 1e-300)


def _join_factor(end: np.ndarray, start: np.ndarray, rtol: float, exact: bool, what: str) -> Any:
    """The factor ``f`` with ``start = f * end`` (same homogeneous point), or a ShapeError."""
    if exact:
        pivot = max(range(end.shape[0]), key=lambda j: abs(float(end[j])))
        factor = start[pivot] / end[pivot]
        if factor == 0 or any(start[j] != factor * end[j] for j in range(end.shape[0])):
            raise ShapeError(f"the pieces do not join: {what} is required, but {list(end)} and {list(start)} are different points")
        return factor
    e = np.asarray(end, dtype=float)
    s = np.asarray(start, dtype=float)
    factor = float(np.dot(s, e) / np.dot(e, e))
    if factor == 0 or np.linalg.norm(s - factor * e) > rtol * 4 * max(float(np.linalg.norm(s)), 1e-300):
        raise ShapeError(f"the pieces do not join: {what} is required, but {e.tolist()} and {s.tolist()} are different points")
    return factor


def _homogeneous_order(left: np.ndarray, right: np.ndarray, h1: Any, h2: Any, rtol: float, exact: bool) -> int:
    """Largest ``k <= p`` with equal homogeneous derivatives of orders 0..k across the joint."""
    p = left.shape[0] - 1
    if exact:
        left, right = exact_array(left), exact_array(right)
    order = -1
    for j in range(p + 1):
        dl = _bernstein.hodograph(left, j)[-1] / (h1**j)
        dr = _bernstein.hodograph(right, j)[0] / (h2**j)
        if exact:
            ok = all(a == b for a, b in zip(dl, dr))
        else:
            dl, dr = np.asarray(dl, dtype=float), np.asarray(dr, dtype=float)
            scale = max(np.abs(left).max(), np.abs(right).max()) * (2.0**j) * _falling(p, j) / min(float(h1), float(h2)) ** j
            ok = bool(np.max(np.abs(dl - dr)) <= rtol * scale)
        if not ok:
            break
        order = j
    return order


def _falling(p: int, j: int) -> float:
    out = 1.0
    for i in range(j):
        out *= p - i
    return out


def _full_chain(p: int, pieces: list[np.ndarray], breaks: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    rows = [pieces[0]] + [piece[1:] for piece in pieces[1:]]
    knots = [breaks[0]] * (p + 1)
    for b in breaks[1:-1]:
        knots += [b] * p
    knots += [breaks[-1]] * (p + 1)
    return np.array(knots, dtype=breaks.dtype), np.concatenate(rows)


def _reduce(p: int, knots: np.ndarray, rows: np.ndarray, joints: list[tuple[int, int]]) -> tuple[np.ndarray, np.ndarray]:
    """Remove knots at joints ``(last index of the knot at multiplicity p, homogeneous order)``.

    A joint of order ``k`` loses ``min(k, p)`` copies; joints are treated
    right to left so that the indices of the others stay valid.
    """
    for last_index, order in sorted(joints, reverse=True):
        times = min(order, p)
        if times > 0:
            knots, rows, _ = _bspline.remove_knot(p, knots, rows, last_index, times)
    return knots, rows


def _read_middle_period(p: int, knots: np.ndarray, rows: np.ndarray, start: Any, period: Any, n: int) -> RationalBSpline:
    """The periodic spline whose period starts at the knot ``start`` of a multi-period representation."""
    last_start = max(i for i, k in enumerate(knots) if k == start)
    first = last_start - p
    return RationalBSpline.periodic(p, rows[first : first + n], knots[last_start : last_start + n + 1] - period)


def _periodic_from_chain(cls: type, p: int, pieces: list[np.ndarray], breaks: np.ndarray, orders: list[int]) -> RationalBSpline:
    """Join a closed chain periodically: reduce a three-lap chain, read its middle lap."""
    k = len(pieces)
    period = breaks[-1] - breaks[0]
    laps = 3
    lap_breaks = [b + period * lap for lap in range(laps) for b in (breaks if lap == 0 else breaks[1:])]
    knots, rows = _full_chain(p, pieces * laps, np.array(lap_breaks, dtype=breaks.dtype))
    joints = [(p * (j + 1), orders[(j - 1) % k]) for j in range(1, laps * k)]
    knots, rows = _reduce(p, knots, rows, joints)
    n = sum(p - min(o, p) for o in orders)
    if n < max(p, 2):
        raise ShapeError(
            f"the closed chain reduces to {n} distinct rows, fewer than {max(p, 2)}: it cannot be a periodic spline of degree {p}"
        )
    return _read_middle_period(p, knots, rows, breaks[0] + period, period, n)


def _joint(
    left: RationalBezier, right: RationalBezier, h1: float, h2: float, u: float, mult: int, seam: bool, p: int, rtol: float
) -> JointContinuity:
    lrows, rrows = left.float_homogeneous, right.float_homogeneous
    if projective_distance(lrows[-1], rrows[0]) > 1e-12:
        return JointContinuity(u, mult, seam, -1, -1, -1, float("nan"))
    factor = float(np.dot(rrows[0], lrows[-1]) / np.dot(lrows[-1], lrows[-1]))
    homogeneous = _homogeneous_order(lrows, rrows / factor, h1, h2, rtol, False)
    top = p + 1
    dl = [d / h1**j for j, d in enumerate(left.derivatives(1.0, top))]
    dr = [d / h2**j for j, d in enumerate(right.derivatives(0.0, top))]
    size = max(float(np.linalg.norm(dl[0])), float(np.linalg.norm(dr[0])), 1.0)
    parametric = -1
    for j in range(top + 1):
        scale = max(float(np.linalg.norm(dl[j])), float(np.linalg.norm(dr[j])), size * 1e-300)
        if np.linalg.norm(dl[j] - dr[j]) <= rtol * max(scale, size if j == 0 else 0.0):
            parametric = j
        else:
            break
    tl = dl[1] / np.linalg.norm(dl[1])
    tr = dr[1] / np.linalg.norm(dr[1])
    angle = float(np.arctan2(np.linalg.norm(_cross(tl, tr)), float(np.dot(tl, tr))))
    geometric = 0
    if angle <= rtol * 10:
        geometric = 1
        kl = _curvature_vector(dl[1], dl[2])
        kr = _curvature_vector(dr[1], dr[2])
        if np.linalg.norm(kl - kr) <= rtol * 10 * max(float(np.linalg.norm(kl)), float(np.linalg.norm(kr)), 1.0 / size):
            geometric = 2
    return JointContinuity(u, mult, seam, homogeneous, parametric, geometric, angle)


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    if a.shape[0] == 2:
        return np.array([a[0] * b[1] - a[1] * b[0]])
    if a.shape[0] == 3:
        return np.cross(a, b)
    return np.array([np.sqrt(max(np.dot(a, a) * np.dot(b, b) - np.dot(a, b) ** 2, 0.0))])


def _curvature_vector(d1: np.ndarray, d2: np.ndarray) -> np.ndarray:
    speed2 = float(np.dot(d1, d1))
    tangent = d1 / np.sqrt(speed2)
    return (d2 - np.dot(d2, tangent) * tangent) / speed2
