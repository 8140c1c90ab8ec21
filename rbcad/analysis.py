r"""How good a circle is: radial error, speed ratio, weights, continuity, exactness certificate.

All functions take a :class:`~rbcad.RationalBezier` or a
:class:`~rbcad.RationalBSpline` in 2-D (or 3-D with a ``normal``).
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from ._curve import float_domain
from ._hazmat import bernstein as _bernstein
from ._hazmat.exact import exact_array, is_exact, to_float_array
from ._validate import as_rows, integer, positive_float
from .bezier import RationalBezier
from .bspline import JointContinuity, RationalBSpline
from .errors import NotPlanarError, ShapeError

__all__ = ["plane_of", "radial_error", "speed_ratio", "weight_range", "continuity", "certificate", "Certificate"]

Curve = RationalBezier | RationalBSpline




def _center(curve: Curve, center: Any) -> np.ndarray:
    c = np.zeros(curve.dim) if center is None else to_float_array(as_rows("center", center, ndim=1))
    if c.shape[0] != curve.dim:
        raise ShapeError(f"center must have {curve.dim} entries (the curve's dimension), got {c.shape[0]}")
    return c


def _refined_max(f, lo: float, hi: float, samples: int, rounds: int = 3, keep: int = 8) -> float:
    """max of the vectorised ``f`` on [lo, hi]: dense samples, then local re-sampling around the top values."""
    t = np.linspace(lo, hi, samples)
    values = f(t)
    best = float(values.max())
    step = (hi - lo) / (samples - 1)
    centres = t[np.argsort(values)[-keep:]]
    for _ in range(rounds):
        local = (centres[:, None] + np.linspace(-step, step, 201)[None, :]).ravel()
        local = np.clip(local, lo, hi)
        v = f(local)
        best = max(best, float(v.max()))
        centres = local[np.argsort(v)[-keep:]]
        step /= 100
    return best


def plane_of(curve: Curve, rtol: float = 1e-12) -> tuple[np.ndarray, np.ndarray]:
    r"""``(point, unit normal)`` of the plane a 3-D curve lies in (a 2-D curve: z = 0).

    The homogeneous rows of a curve in a plane :math:`n\cdot x = c` satisfy
    :math:`n\cdot\tilde x_i - c\,w_i = 0` for every row (points at infinity
    included), so the plane is the null space of the ``(N, 4)`` row matrix,
    found by SVD; the curve is planar when the smallest singular value is at
    most ``rtol`` times the largest.

    Raises
    ------
    NotPlanarError
        The rows span more than a plane (the message gives the deviation).
    """
    if curve.dim == 2:
        return np.zeros(3), np.array([0.0, 0.0, 1.0])
    if curve.dim != 3:
        raise ShapeError(f"plane_of needs a 2-D or 3-D curve, this one has d = {curve.dim}")
    rows = to_float_array(curve.homogeneous)
    scale = np.max(np.abs(rows), axis=0)
    scale[scale == 0] = 1.0
    _, sigma, vt = np.linalg.svd(rows / scale)
    if sigma.shape[0] < 4 or sigma[-1] <= rtol * sigma[0]:
        plane = vt[-1] / scale
        normal = plane[:3]
        length = float(np.linalg.norm(normal))
        if length == 0:
            raise NotPlanarError("the rows give no plane (degenerate curve)")
        normal = normal / length
        offset = -plane[3] / length
        return offset * normal, normal
    raise NotPlanarError(
        f"the curve is not planar: its homogeneous rows span 4 dimensions (relative singular value "
        f"{sigma[-1] / sigma[0]:.3g} > {rtol:g}); a face, a disc or a circle needs a planar curve"
    )


def radial_error(curve: Curve, center: Any = None, radius: float = 1.0, samples: int = 100_001) -> float:
    r"""Relative radial error :math:`\max_t \big|\,|C(t) - c| - r\,\big| / r`.

    Dense uniform samples (``samples`` of them), then three rounds of local
    re-sampling around the eight largest values, so a narrow peak between
    samples is not missed.  Dimensionless; for an exact construction evaluated
    in float64 it is a few ulps (about 1e-16 .. 1e-15).
    """
    samples = integer("samples", samples, 3)
    c = _center(curve, center)
    r = positive_float("radius", radius)
    lo, hi = float_domain(curve)
    return _refined_max(lambda t: np.abs(np.linalg.norm(curve(t) - c, axis=1) - r) / r, lo, hi, samples)


def speed_ratio(curve: Curve, samples: int = 100_001) -> float:
    r"""Speed ratio :math:`\max_t |C'(t)| / \min_t |C'(t)|` (1 would be arc-length).

    Both extremes are refined like :func:`radial_error`'s maximum.  For a
    spline the speed is taken on each span (at a knot with a :math:`C^0`
    homogeneous joint both one-sided values are seen by the samples).
    """
    samples = integer("samples", samples, 3)
    lo, hi = float_domain(curve)

    def speed(t: np.ndarray) -> np.ndarray:
        return np.linalg.norm(curve.derivative(t, 1), axis=1)

    top = _refined_max(speed, lo, hi, samples)
    bottom = -_refined_max(lambda t: -speed(t), lo, hi, samples)
    return top / bottom


def weight_range(curve: Curve) -> tuple[float, float]:
    """``(min, max)`` of the weights, as floats."""
    w = to_float_array(curve.weights)
    return float(w.min()), float(w.max())


def continuity(curve: Curve, rtol: float = 1e-10) -> list[JointContinuity]:
    """The continuity report at every knot and, for a closed curve, the seam (a Bézier curve has only a seam)."""
    if isinstance(curve, RationalBezier):
        return RationalBSpline.from_beziers([curve]).continuity(rtol)
    return curve.continuity(rtol)


@dataclass(frozen=True)
class Certificate:
    r"""The exactness certificate of a circle.

    Attributes
    ----------
    coefficients : list of numpy.ndarray
        For each Bézier piece, the degree-``2n`` Bernstein coefficients of
        :math:`|\tilde X - cW|^2 - r^2 W^2` (and, for a 3-D curve, followed by
        the degree-``n`` coefficients of :math:`n\cdot(\tilde X - cW)`, the
        plane condition).  The curve lies on the circle iff all are zero.
    exact : bool
        True when they were computed in exact arithmetic.
    is_zero : bool
        Exact: every coefficient simplifies to 0.  Float: ``relative <= tol``.
    max_abs : float
        Largest ``|coefficient|``.
    relative : float
        ``max_abs`` divided by the scale, the same sums with every term taken
        in absolute value (so it is a relative rounding level, ~1e-16 for an
        exact circle in float64).
    """

    coefficients: list[np.ndarray]
    exact: bool
    is_zero: bool
    max_abs: float
    relative: float


def certificate(curve: Curve, center: Any = None, radius: Any = 1, normal: Any = None, tol: float = 1e-14) -> Certificate:
    r"""Certify (or refute) that ``curve`` lies on the circle of ``center``, ``radius`` (and ``normal`` in 3-D).

    By the product formula :math:`B_i^nB_j^n = \binom ni\binom nj/\binom{2n}{i+j}B_{i+j}^{2n}`,

    .. math:: |\tilde X - cW|^2 - r^2W^2 = \sum_{k=0}^{2n} c_k B_k^{2n}(t),

    so the curve is on the circle iff every :math:`c_k = 0`; no sampling is
    involved.  Exact curves (with exact ``center`` and ``radius``) get exact
    coefficients, simplified by sympy; float curves get float coefficients,
    judged against ``tol`` relative to their scale.
    """
    exact = curve.is_exact and all(not isinstance(v, float) for v in np.ravel(np.asarray(center if center is not None else [0], dtype=object))) and not isinstance(radius, float)
    pieces = curve.beziers() if isinstance(curve, RationalBSpline) else [curve]
    d = curve.dim
    if d == 3 and normal is None:
        raise ShapeError("a 3-D curve needs normal (the circle's plane) for its certificate")
    if d not in (2, 3):
        raise ShapeError(f"certificate is defined for 2-D and 3-D curves, this one has d = {d}")
    c = np.zeros(d, dtype=object) if center is None else np.asarray(center, dtype=object)
    if c.shape != (d,):
        raise ShapeError(f"center must have {d} entries, got {c.shape}")
    coefficient_sets: list[np.ndarray] = []
    scale = 0.0
    for piece in pieces:
        rows = piece.homogeneous if exact else piece.float_homogeneous
        if exact:
            rows = exact_array(rows) if not is_exact(rows) else rows
            cc = exact_array(np.array([0 if v is None else v for v in c], dtype=object))
            r = exact_array(np.array([radius], dtype=object))[0]
        else:
            cc = to_float_array(np.array(list(c), dtype=object))
            r = float(radius)
        w = rows[:, -1:]
        rel = rows[:, :-1] - w * cc
        square = _bernstein.product(rel, rel).sum(axis=1) - (r * r) * _bernstein.product(w, w)[:, 0]
        parts = [square]
        if d == 3:
            nn = to_float_array(as_rows("normal", normal, ndim=1)) if not exact else exact_array(np.asarray(normal, dtype=object))
            parts.append(rel @ nn)
        if not exact:
            absolute = np.abs(rows)
            arel = np.abs(rows[:, :-1]) + np.abs(rows[:, -1:]) * np.abs(cc)
            scale = max(scale, float(np.max(_bernstein.product(arel, arel).sum(axis=1) + (r * r) * _bernstein.product(absolute[:, -1:], absolute[:, -1:])[:, 0])))
        coefficient_sets.append(np.concatenate(parts))
    if exact:
        import sympy

        simplified = [np.array([sympy.nsimplify(sympy.simplify(sympy.sympify(v))) for v in cs], dtype=object) for cs in coefficient_sets]
        max_abs = max(float(abs(sympy.N(v))) for cs in simplified for v in cs)
        zero = all(v == 0 for cs in simplified for v in cs)
        return Certificate(simplified, True, zero, max_abs, 0.0 if zero else float("inf"))
    max_abs = max(float(np.max(np.abs(cs))) for cs in coefficient_sets)
    relative = max_abs / scale if scale > 0 else float("inf")
    return Certificate(coefficient_sets, False, relative <= tol, max_abs, relative)
