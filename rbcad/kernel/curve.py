r"""The one curve interface: what rational Bézier curves and B-splines share.

Both store homogeneous rows :math:`(w_i b_i, w_i)` and answer the same questions
(:attr:`~RationalCurve.domain`, :meth:`~RationalCurve.beziers`,
:meth:`~RationalCurve.bezier_intervals`, :meth:`~RationalCurve.is_closed`,
:meth:`~RationalCurve.to_bspline`, :meth:`~RationalCurve.continuity`, evaluation),
so code that takes "a curve" never asks which kind it has.
"""

from __future__ import annotations

from typing import TYPE_CHECKING, Any, TypeVar

import numpy as np

from rbcad._hazmat.exact import exact_array, is_exact, to_float_array
from rbcad._validate import as_rows, finite_float
from rbcad.errors import ParameterRangeError, ShapeError

if TYPE_CHECKING:
    from rbcad.kernel.bezier import RationalBezier
    from rbcad.kernel.bspline import JointContinuity, RationalBSpline

__all__ = ["RationalCurve", "float_domain", "projective_distance", "MAX_KERNEL_DEGREE"]

#: The largest degree the float evaluation supports: its binomial coefficients C(n, k) must be finite in
#: float64 (C(1029, 514) is the last below 1.8e308); 1000 keeps a margin.
MAX_KERNEL_DEGREE = 1000

Self = TypeVar("Self", bound="RationalCurve")


class RationalCurve:
    """Base of :class:`~rbcad.RationalBezier` and :class:`~rbcad.RationalBSpline`: the shared curve interface.

    Holds the read-only homogeneous rows :math:`(w_i b_i, w_i)` and provides
    the maps that act on them row by row.  Subclasses implement
    ``_with_rows(rows)`` (the same kind of curve, same knots, new rows),
    :attr:`degree`, :attr:`domain`, :meth:`beziers`, :meth:`bezier_intervals`,
    :meth:`to_bspline` and evaluation.
    """

    __slots__ = ("_float_rows", "_rows")

    _rows: np.ndarray
    _float_rows: np.ndarray | None

    def _store_rows(self, rows: np.ndarray) -> None:
        if not np.any(rows != 0):
            raise ShapeError("the homogeneous rows are all zero: that is no curve")
        rows.setflags(write=False)
        self._rows = rows
        self._float_rows = None if is_exact(rows) else rows

    def _with_rows(self: Self, rows: np.ndarray) -> Self:  # pragma: no cover - abstract
        raise NotImplementedError

    # ------------------------------------------------------ the interface
    @property
    def degree(self) -> int:  # pragma: no cover - abstract
        """The degree of the curve (of every Bézier piece)."""
        raise NotImplementedError

    @property
    def domain(self) -> tuple[Any, Any]:  # pragma: no cover - abstract
        """The parameter interval ``(lo, hi)``."""
        raise NotImplementedError

    def __call__(self, t: Any) -> np.ndarray:  # pragma: no cover - abstract
        """The point(s) of the curve at the parameter(s) ``t`` (vectorised)."""
        raise NotImplementedError

    def derivative(self, t: Any, order: int = 1) -> np.ndarray:  # pragma: no cover - abstract
        """The ``order``-th derivative of the rational curve at ``t``."""
        raise NotImplementedError

    def homogeneous_at(self, t: Any) -> np.ndarray:  # pragma: no cover - abstract
        r"""The homogeneous point(s) :math:`(\tilde X(t), W(t))`."""
        raise NotImplementedError

    def beziers(self) -> list[RationalBezier]:  # pragma: no cover - abstract
        """The rational Bézier pieces, one per non-empty knot span, each on [0, 1]."""
        raise NotImplementedError

    def bezier_intervals(self) -> list[tuple[Any, Any]]:  # pragma: no cover - abstract
        """The parameter interval of each Bézier piece."""
        raise NotImplementedError

    def to_bspline(self) -> RationalBSpline:  # pragma: no cover - abstract
        """The same curve as a :class:`~rbcad.RationalBSpline` (a Bézier curve: one clamped span on [0, 1])."""
        raise NotImplementedError

    def continuity(self, rtol: float = 1e-10) -> list[JointContinuity]:
        """Continuity at every interior knot and, for a closed curve, at the seam (:meth:`RationalBSpline.continuity`)."""
        return self.to_bspline().continuity(rtol)

    def is_closed(self, rtol: float = 1e-12) -> bool:
        """True when the curve ends where it starts (relative to the size of its rows; exactly, for exact rows)."""
        pieces = self.beziers()
        first, last = pieces[0].float_homogeneous[0], pieces[-1].float_homogeneous[-1]
        distance = projective_distance(first, last)
        return distance <= rtol or (self.is_exact and distance == 0)

    # ------------------------------------------------------------------ data
    @property
    def homogeneous(self) -> np.ndarray:
        """The read-only ``(N, d+1)`` array of homogeneous rows (weights last)."""
        return self._rows

    @property
    def dim(self) -> int:
        """The dimension ``d`` of the space the curve lies in."""
        return self._rows.shape[1] - 1

    @property
    def weights(self) -> np.ndarray:
        """The weights :math:`w_i` (the last homogeneous column), a copy."""
        return self._rows[:, -1].copy()

    @property
    def at_infinity(self) -> np.ndarray:
        """Boolean mask of the rows that are points at infinity (:math:`w_i = 0`)."""
        return np.array([bool(w == 0) for w in self._rows[:, -1]])

    @property
    def points(self) -> np.ndarray:
        """Euclidean control points :math:`b_i`; for rows at infinity, their direction."""
        out = self._rows[:, :-1].copy()
        for i, w in enumerate(self._rows[:, -1]):
            if w != 0:
                out[i] = out[i] / w
        return out

    @property
    def is_exact(self) -> bool:
        """True when the rows hold exact numbers (Fractions or sympy)."""
        return is_exact(self._rows)

    @property
    def float_homogeneous(self) -> np.ndarray:
        """The rows rounded to float64 (the rows themselves for a float curve)."""
        if self._float_rows is None:
            rows = to_float_array(self._rows)
            rows.setflags(write=False)
            self._float_rows = rows
        return self._float_rows

    # ------------------------------------------------------------ affine maps
    def transform(self: Self, matrix: Any) -> Self:
        r"""Apply a projective map, a ``(d'+1, d+1)`` matrix, to every row.

        An affine map :math:`x \mapsto Ax + b` is the matrix ``[[A, b], [0, 1]]``;
        points at infinity (directions) are then mapped by ``A`` alone, as they
        must be.  Exact curves stay exact under exact matrices.
        """
        m = as_rows("matrix", matrix)
        if m.shape[1] != self.dim + 1:
            raise ShapeError(f"matrix must have d+1 = {self.dim + 1} columns, got shape {m.shape}")
        if self.is_exact and is_exact(m):
            return self._with_rows(self._rows @ m.T)
        return self._with_rows(self.float_homogeneous @ to_float_array(m).T)

    def translate(self: Self, offset: Any) -> Self:
        """The curve moved by the vector ``offset`` (``d`` entries)."""
        v = self._vector("offset", offset)
        return self.transform(_affine(_identity(self.dim, is_exact(v)), v))

    def scale(self: Self, factor: Any, center: Any = None) -> Self:
        """Scale by ``factor`` (a number, or one per axis) about ``center`` (default the origin)."""
        f = as_rows("factor", np.atleast_1d(np.asarray(factor, dtype=object)), ndim=1)
        if f.shape[0] not in (1, self.dim):
            raise ShapeError(f"factor must be a number or have d = {self.dim} entries, got {f.shape[0]}")
        if any(v == 0 for v in f):
            raise ParameterRangeError(f"factor must be non-zero (a zero scale collapses the curve), got {factor}")
        linear = _identity(self.dim, is_exact(f))
        for i in range(self.dim):
            linear[i, i] = f[i % f.shape[0]]
        return self._about(linear, center)

    def rotate(self: Self, angle: float, axis: Any = None, center: Any = None) -> Self:
        """Rotate by ``angle`` radians about ``center``: in the plane (``d = 2``) or about ``axis`` (``d = 3``).

        Rotation matrices are float, so an exact curve becomes a float one.
        """
        theta = finite_float("angle", angle)
        c, s = np.cos(theta), np.sin(theta)
        if self.dim == 2:
            if axis is not None:
                raise ShapeError("axis is only for 3-D curves; a planar curve rotates about center")
            linear = np.array([[c, -s], [s, c]])
        elif self.dim == 3:
            if axis is None:
                raise ShapeError("a 3-D rotation needs axis, a non-zero 3-vector")
            k = _unit("axis", axis, 3)
            cross = np.array([[0, -k[2], k[1]], [k[2], 0, -k[0]], [-k[1], k[0], 0]])
            linear = c * np.eye(3) + s * cross + (1 - c) * np.outer(k, k)
        else:
            raise ShapeError(f"rotate is defined for d = 2 or 3, this curve has d = {self.dim}")
        return self._about(linear, center)

    def place(self: Self, center: Any = (0, 0, 0), normal: Any = (0, 0, 1), xdir: Any = (1, 0, 0)) -> Self:
        r"""Lift a planar curve into 3-D, onto the plane through ``center`` with ``normal``.

        The curve's origin goes to ``center`` (a circle about the origin gets
        that centre), its x axis to ``xdir`` (made orthogonal to ``normal``),
        its y axis to :math:`e_y = n \times e_x`:
        :math:`(x, y) \mapsto c + x\,e_x + y\,e_y`.  The same vocabulary
        (``center``, ``normal``, ``xdir``) places every rbcad curve, edge and solid.
        """
        if self.dim != 2:
            raise ShapeError(f"place lifts a planar (d = 2) curve, this one has d = {self.dim}")
        o = np.asarray(self._vector("center", center, 3), dtype=float)
        n = _unit("normal", normal, 3)
        x = _unit("xdir", xdir, 3)
        x = x - np.dot(x, n) * n
        norm = float(np.linalg.norm(x))
        if norm <= 1e-12:
            raise ParameterRangeError("xdir must not be parallel to normal")
        x = x / norm
        matrix = np.zeros((4, 3))
        matrix[:3, 0] = x
        matrix[:3, 1] = (n[1] * x[2] - n[2] * x[1], n[2] * x[0] - n[0] * x[2], n[0] * x[1] - n[1] * x[0])  # n x x
        matrix[:3, 2] = o
        matrix[3, 2] = 1.0
        return self.transform(matrix)

    def _vector(self, name: str, value: Any, dim: int | None = None) -> np.ndarray:
        dim = self.dim if dim is None else dim
        v = as_rows(name, value, ndim=1)
        if v.shape[0] != dim:
            raise ShapeError(f"{name} must have {dim} entries, got {v.shape[0]}")
        return v

    def _about(self: Self, linear: np.ndarray, center: Any) -> Self:
        exact = is_exact(linear)
        if center is None:
            return self.transform(_affine(linear, _zeros(self.dim, exact)))
        c = self._vector("center", center)
        return self.translate(-c).transform(_affine(linear, _zeros(self.dim, exact))).translate(c)


def _identity(d: int, exact: bool) -> np.ndarray:
    return exact_array(np.eye(d, dtype=int)) if exact else np.eye(d)


def _zeros(d: int, exact: bool) -> np.ndarray:
    return exact_array(np.zeros(d, dtype=int)) if exact else np.zeros(d)


def _affine(linear: np.ndarray, offset: np.ndarray) -> np.ndarray:
    d = linear.shape[0]
    exact = is_exact(linear) and is_exact(offset)
    m = _identity(d + 1, exact)
    if not exact:
        linear, offset = to_float_array(linear), to_float_array(offset)
    m[:d, :d] = linear
    m[:d, d] = offset
    return m


def _unit(name: str, vector: Any, dim: int) -> np.ndarray:
    v = as_rows(name, vector, ndim=1)
    if v.shape[0] != dim:
        raise ShapeError(f"{name} must have {dim} entries, got {v.shape[0]}")
    v = to_float_array(v)
    norm = float(np.linalg.norm(v))
    if norm == 0:
        raise ParameterRangeError(f"{name} must be a non-zero vector")
    return v / norm


def projective_distance(a: np.ndarray, b: np.ndarray) -> float:
    """How far apart two homogeneous points are: relative Euclidean distance, or for directions the angle chord."""
    a = np.asarray(a, dtype=float)
    b = np.asarray(b, dtype=float)
    if a[-1] != 0 and b[-1] != 0:
        pa, pb = a[:-1] / a[-1], b[:-1] / b[-1]
        return float(np.linalg.norm(pa - pb)) / max(float(np.linalg.norm(pa)), float(np.linalg.norm(pb)), 1.0)
    ua, ub = a / np.linalg.norm(a), b / np.linalg.norm(b)
    return min(float(np.linalg.norm(ua - ub)), float(np.linalg.norm(ua + ub)))


def float_domain(curve: Any) -> tuple[float, float]:
    """``curve.domain`` as floats, or a ShapeError for anything that is not an rbcad curve."""
    if not isinstance(curve, RationalCurve):
        raise ShapeError(f"curve must be a RationalBezier or RationalBSpline, got {type(curve).__name__}")
    lo, hi = curve.domain
    return float(lo), float(hi)
