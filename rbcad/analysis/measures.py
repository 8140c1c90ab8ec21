r"""How good a circle is, by sampling: radial error, speed ratio, weights, continuity, its plane.

All functions take a :class:`~rbcad.RationalBezier` or a
:class:`~rbcad.RationalBSpline` in 2-D (or 3-D with a ``normal``).
"""

from __future__ import annotations

import math
from collections.abc import Callable
from typing import Any

import numpy as np

from rbcad._hazmat.exact import to_float_array
from rbcad._validate import as_rows, integer, positive_float
from rbcad.errors import NotPlanarError, ShapeError
from rbcad.kernel.bspline import JointContinuity
from rbcad.kernel.curve import RationalCurve, float_domain

__all__ = ["plane_of", "radial_error", "speed_ratio", "weight_range", "continuity"]


def _center(curve: RationalCurve, center: Any) -> np.ndarray:
    c = np.zeros(curve.dim) if center is None else to_float_array(as_rows("center", center, ndim=1))
    if c.shape[0] != curve.dim:
        raise ShapeError(f"center must have {curve.dim} entries (the curve's dimension), got {c.shape[0]}")
    return c


def _refined_max(f: Callable[[np.ndarray], np.ndarray], lo: float, hi: float, samples: int, rounds: int = 3, keep: int = 8) -> float:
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


def plane_of(curve: RationalCurve, rtol: float = 1e-12) -> tuple[np.ndarray, np.ndarray]:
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


def radial_error(curve: RationalCurve, center: Any = None, radius: float = 1.0, samples: int = 100_001) -> float:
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


def speed_ratio(curve: RationalCurve, samples: int = 100_001) -> float:
    r"""Speed ratio :math:`\max_t |C'(t)| / \min_t |C'(t)|` (1 would be arc-length).

    Both extremes are refined like :func:`radial_error`'s maximum.  For a
    spline the speed is taken on each span (at a knot with a :math:`C^0`
    homogeneous joint both one-sided values are seen by the samples).  A curve
    that stops somewhere (speed 0 there, e.g. repeated poles) has ratio ``inf``;
    a curve that never moves has none (a :class:`~rbcad.errors.ShapeError`).
    """
    samples = integer("samples", samples, 3)
    lo, hi = float_domain(curve)

    def speed(t: np.ndarray) -> np.ndarray:
        return np.linalg.norm(curve.derivative(t, 1), axis=1)

    top = _refined_max(speed, lo, hi, samples)
    if not top > 0:
        raise ShapeError("speed_ratio needs a curve that moves: its speed |C'(t)| is 0 everywhere (a constant curve)")
    bottom = -_refined_max(lambda t: -speed(t), lo, hi, samples)
    return top / bottom if bottom > 0 else math.inf


def weight_range(curve: RationalCurve) -> tuple[float, float]:
    """``(min, max)`` of the weights, as floats."""
    w = to_float_array(curve.weights)
    return float(w.min()), float(w.max())


def continuity(curve: RationalCurve, rtol: float = 1e-10) -> list[JointContinuity]:
    """The continuity report at every knot and, for a closed curve, the seam (a Bézier curve has only a seam)."""
    float_domain(curve)  # an rbcad curve, or a ShapeError
    return curve.continuity(rtol)
