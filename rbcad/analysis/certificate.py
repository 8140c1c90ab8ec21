r"""The exactness certificate of a circle: Bernstein coefficients of its implicit equation, no sampling."""

from __future__ import annotations

from dataclasses import dataclass
from typing import Any

import numpy as np

from rbcad._hazmat import bernstein as _bernstein
from rbcad._hazmat.exact import admits_exact, exact_array, is_exact, to_float_array
from rbcad._validate import as_rows
from rbcad.errors import ShapeError
from rbcad.kernel.curve import RationalCurve

__all__ = ["Certificate", "certificate"]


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


def _simplified(value: Any) -> Any:
    """An exact coefficient simplified: first with every trigonometric function written through the tangent of its
    half angle and the rational function cancelled (exact, and fast: an arc of a rational sweep is an identity in
    ``tan``, which this proves zero in milliseconds), else by :func:`sympy.simplify` (seconds for trigonometric
    expressions: ``rbcad build arc`` took 16 s that way)."""
    import sympy

    expression = sympy.sympify(value)
    if sympy.cancel(expression.rewrite(sympy.tan)) == 0:
        return sympy.Integer(0)
    return sympy.nsimplify(sympy.simplify(expression))


def certificate(curve: RationalCurve, center: Any = None, radius: Any = 1, normal: Any = None, tol: float = 1e-14) -> Certificate:
    r"""Certify (or refute) that ``curve`` lies on the circle of ``center``, ``radius`` (and ``normal`` in 3-D).

    By the product formula :math:`B_i^nB_j^n = \binom ni\binom nj/\binom{2n}{i+j}B_{i+j}^{2n}`,

    .. math:: |\tilde X - cW|^2 - r^2W^2 = \sum_{k=0}^{2n} c_k B_k^{2n}(t),

    so the curve is on the circle iff every :math:`c_k = 0`; no sampling is
    involved.  Exact curves (with exact ``center`` and ``radius``) get exact
    coefficients, simplified by sympy; float curves get float coefficients,
    judged against ``tol`` relative to their scale.
    """
    exact = curve.is_exact and admits_exact(0 if center is None else center, radius)
    pieces = curve.beziers()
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
            scale = max(
                scale,
                float(
                    np.max(
                        _bernstein.product(arel, arel).sum(axis=1) + (r * r) * _bernstein.product(absolute[:, -1:], absolute[:, -1:])[:, 0]
                    )
                ),
            )
        coefficient_sets.append(np.concatenate(parts))
    if exact:
        import sympy

        simplified = [np.array([_simplified(v) for v in cs], dtype=object) for cs in coefficient_sets]
        max_abs = max(float(abs(sympy.N(v))) for cs in simplified for v in cs)
        zero = all(v == 0 for cs in simplified for v in cs)
        return Certificate(simplified, True, zero, max_abs, 0.0 if zero else float("inf"))
    max_abs = max(float(np.max(np.abs(cs))) for cs in coefficient_sets)
    relative = max_abs / scale if scale > 0 else float("inf")
    return Certificate(coefficient_sets, False, relative <= tol, max_abs, relative)
