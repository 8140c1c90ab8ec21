"""A short numerical self-check of the kernel: each row is a measured identity.

Used by ``rbcad selfcheck`` (and so by ``scripts/demo``): it builds the talk's
curves from their homogeneous rows and measures how far the kernel's
operations move them.  Errors are in units of the float64 spacing at 1
(``eps = 2.22e-16``).
"""

from __future__ import annotations

from dataclasses import dataclass
from fractions import Fraction

import numpy as np

from rbcad._validate import integer
from rbcad.constants import SELFCHECK_SAMPLES
from rbcad.kernel.bezier import RationalBezier
from rbcad.kernel.bspline import RationalBSpline

__all__ = ["Check", "run_checks"]

EPS = float(np.finfo(float).eps)


@dataclass(frozen=True)
class Check:
    """One self-check: what was measured, the value (in eps), the allowed maximum."""

    name: str
    measured_eps: float
    limit_eps: float

    @property
    def ok(self) -> bool:
        return self.measured_eps <= self.limit_eps


def _radial(points: np.ndarray) -> float:
    return float(np.max(np.abs(np.hypot(points[:, 0], points[:, 1]) - 1.0)))


def _quadratic_circle() -> RationalBSpline:
    s = np.sqrt(0.5)
    corners = [(1, 0), (1, 1), (0, 1), (-1, 1), (-1, 0), (-1, -1), (0, -1), (1, -1), (1, 0)]
    weights = [1, s, 1, s, 1, s, 1, s, 1]
    rows = np.array([[x * w, y * w, w] for (x, y), w in zip(corners, weights)], dtype=float)
    return RationalBSpline(2, rows, [0, 0, 0, 1, 1, 2, 2, 3, 3, 4, 4, 4])


def run_checks(samples: int = 100_001) -> list[Check]:
    """Measure the kernel on the talk's circles; returns one :class:`Check` per identity.

    ``samples`` lies in [101, 2_000_001]: fewer leave no sample strictly inside the quartic's domain
    (its ends are points at infinity); the top bounds memory (the command peaks at 286 MB resident with
    2_000_001, measured; 1e11 would need terabytes).
    """
    samples = integer("samples", samples, *SELFCHECK_SAMPLES)
    t = np.linspace(0.0, 1.0, samples)
    third = Fraction(1, 3)
    quartic = RationalBezier.from_homogeneous([[1, 0, 1], [0, 1, 0], [-1, 0, third], [0, -1, 0], [1, 0, 1]])
    quintic = quartic.elevate()
    spline = _quadratic_circle()
    u = np.linspace(0.0, 4.0, samples)
    inside = t[(t > 0.02) & (t < 0.98)]  # the quartic's W vanishes nowhere inside; its rows 1, 3 are at infinity
    left, right = quintic.split(Fraction(1, 3))
    halves = np.concatenate([left(t), right(t)])
    checks = [
        Check("quadratic circle spline (4 x 90 deg): max | |C| - 1 |", _radial(spline(u)) / EPS, 4),
        Check("talk's quartic circle (points at infinity): max | |C| - 1 |", _radial(quartic(inside)) / EPS, 8),
        Check("its exact elevation = talk's quintic: max | |C| - 1 |", _radial(quintic(t)) / EPS, 8),
        Check("quintic split at 1/3 (exact), both halves: max | |C| - 1 |", _radial(halves) / EPS, 8),
        Check(
            "spline knot insertion (u = 0.5, 1.7): max |C_new - C|",
            float(np.max(np.abs(spline.insert_knot(0.5).insert_knot(1.7)(u) - spline(u)))) / EPS,
            4,
        ),
        Check(
            "spline -> Bezier pieces -> spline: max |C_new - C|",
            float(np.max(np.abs(RationalBSpline.from_beziers(spline.beziers())(u) - spline(u)))) / EPS,
            4,
        ),
        Check(
            "Mobius reparametrization rho = 3: max | |C| - 1 |",
            _radial(quintic.reparametrize(3)(t)) / EPS,
            8,
        ),
    ]
    return checks


def format_table(checks: list[Check]) -> str:
    """The checks as an aligned text table."""
    width = max(len(c.name) for c in checks)
    lines = [f"{'check':<{width}}  {'measured':>10}  {'limit':>7}  ok", "-" * (width + 27)]
    for c in checks:
        lines.append(f"{c.name:<{width}}  {c.measured_eps:>7.2f} eps  {c.limit_eps:>3.0f} eps  {'yes' if c.ok else 'NO'}")
    return "\n".join(lines)
