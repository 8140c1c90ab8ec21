"""Named constructions: what the command and the gallery list and build.

Each entry names its builder, its parameters (type, default, valid range),
one line of maths and the section of ``docs/maths.md`` (in the rbcad source) it comes from.
"""

from __future__ import annotations

from collections.abc import Callable
from dataclasses import dataclass, field
from typing import Any

from rbcad import circles
from rbcad._validate import shown
from rbcad.constants import DEFAULT_DEGREE, MAX_DEGREE, MIN_DEGREE
from rbcad.errors import ParameterRangeError

__all__ = ["Parameter", "Construction", "CONSTRUCTIONS", "MAX_PIECES", "MAX_EXACT_PIECES", "get", "build"]

#: The most arcs ``quadratic-circle`` takes.  The construction is linear (1000 arcs: ~0.01 s,
#: :func:`rbcad.circles.quadratic_circle`) and so is the command's own analysis, but the
#: comparison with OpenCascade projects 2001 samples onto the curve at O(pieces) each: the whole
#: ``rbcad build`` takes 2-4 s for 1000 arcs (1.5 s of it starting Python and OpenCascade), ~10 s for 10000.
MAX_PIECES = 10000
#: The most arcs built with exact (sympy) rows by the registry.  Building is linear (1000 arcs:
#: ~2 s), but the exact certificate simplifies trigonometric sums per arc, 0.1-1 s each (measured:
#: at most 3 s up to 12 arcs, so at most ~5 s for the whole ``rbcad build``; 3-15 s for 13..24 arcs);
#: beyond this the command builds and certifies in float (a rounding-level certificate, not an exact 0).
MAX_EXACT_PIECES = 12


@dataclass(frozen=True)
class Parameter:
    """One parameter of a construction.

    ``maximum`` is the largest value :meth:`Construction.build` accepts (``None``: no bound beyond
    the builder's own checks); ``exact_maximum`` the largest with ``exact=True`` (the command then
    builds in float).  Both are stated in ``valid``, which ``rbcad list`` prints.
    """

    name: str
    type: type
    default: Any
    valid: str
    maximum: Any = None
    exact_maximum: Any = None
    #: Why each bound is what it is (the end of its error message).
    maximum_reason: str = ""
    exact_reason: str = ""


@dataclass(frozen=True)
class Construction:
    """A named circle or arc construction."""

    name: str
    builder: Callable[..., Any]
    kind: str  # "circle" or "arc"
    description: str
    reference: str
    parameters: tuple[Parameter, ...] = field(default=())

    def build(self, **params: Any) -> Any:
        """Build the curve; unknown parameter names are an rbcad error."""
        known = {p.name for p in self.parameters} | {"radius", "center", "exact"}
        unknown = sorted(set(params) - known)
        if unknown:
            raise ParameterRangeError(
                f"{self.name} has no parameter {', '.join(unknown)}; its parameters are "
                f"{', '.join(p.name for p in self.parameters) or '(none)'} plus radius, center, exact"
            )
        arguments = {p.name: p.default for p in self.parameters}
        arguments.update(params)
        exact = bool(params.get("exact", False))
        for p in self.parameters:
            value = arguments[p.name]
            if not isinstance(value, (int, float)) or isinstance(value, bool):
                continue  # the builder says what is wrong with it
            if p.maximum is not None and value > p.maximum:
                raise ParameterRangeError(f"{p.name} must be <= {p.maximum} for {self.name} ({p.maximum_reason}), got {shown(value)}")
            if exact and p.exact_maximum is not None and value > p.exact_maximum:
                raise ParameterRangeError(
                    f"{self.name}: exact=True needs {p.name} <= {p.exact_maximum} ({p.exact_reason}), got {shown(value)}; build it in float"
                )
        return self.builder(**arguments)


CONSTRUCTIONS: dict[str, Construction] = {
    c.name: c
    for c in [
        Construction(
            "quadratic-arc",
            circles.quadratic_arc,
            "arc",
            "P~ = (cos f, -sin f, 1), (1, 0, cos f), (cos f, sin f, 1), f = sweep/2",
            "§2",
            (Parameter("sweep", float, 1.5707963267948966, "0 < sweep < pi"),),
        ),
        Construction(
            "quadratic-circle",
            circles.quadratic_circle,
            "circle",
            "closed spline of K equal quadratic arcs, double knots, C1 and G2",
            "§2",
            (
                Parameter(
                    "pieces",
                    int,
                    4,
                    f"3 <= pieces <= {MAX_PIECES}; exact (sympy) only for pieces <= {MAX_EXACT_PIECES}",
                    maximum=MAX_PIECES,
                    exact_maximum=MAX_EXACT_PIECES,
                    maximum_reason="the comparison with OpenCascade projects every sample at O(pieces) cost",
                    exact_reason="the exact certificate simplifies trigonometric sums, 0.1-1 s per arc",
                ),
            ),
        ),
        Construction(
            "quartic-circle",
            circles.quartic_circle,
            "circle",
            "weights (1, x1, w2, -x1, 1), alpha^2 = 3 w2/2 - x1^2 + 1/2 > 0 (corrected 4/3)",
            "§3",
            (
                Parameter("x1", float, 0.0, "alpha^2 > 0 and W(t) > 0"),
                Parameter("w2", float, 1 / 3, "alpha^2 = 3*w2/2 - x1^2 + 1/2 > 0"),
                Parameter("orientation", int, 1, "1 or -1"),
            ),
        ),
        Construction(
            "quintic-circle",
            circles.quintic_circle,
            "circle",
            "elevated quartic, weights (1, (1+4x1)/5, (3w2+2x1)/5, (3w2-2x1)/5, (1-4x1)/5, 1)",
            "§4",
            (
                Parameter("x1", float, 0.0, "|x1| < 1/4"),
                Parameter("w2", float, 1.0, "3*w2 > 2*|x1|"),
            ),
        ),
        Construction(
            "cubic-arc",
            circles.cubic_arc,
            "arc",
            "quadratic arc times (1-t) + b t after rho = 1/sqrt(b); w1 = 2c/(3 sqrt b) + b/3",
            "§6",
            (
                Parameter("sweep", float, 3.141592653589793, "0 < sweep < 4*pi/3 at b = 1"),
                Parameter("b", float, 1.0, "b > 0, cos(sweep/2) > -min(b, 1/b)^1.5 / 2"),
            ),
        ),
        Construction(
            "cubic-semicircle",
            circles.cubic_semicircle,
            "arc",
            "(0,-1), (2a^3,-1), (2/a^3,1), (0,1), weights (1, 1/(3a^2), a^2/3, 1)",
            "§7",
            (Parameter("alpha", float, 1.0, "alpha > 0"),),
        ),
        Construction(
            "cubic-semicircle-ruler",
            circles.cubic_semicircle_from_tangent,
            "arc",
            "tangent meets y = -1 at x-, y = 1 at x+ = 1/x-; weights 1/(3 x-^(2/3)), 1/(3 x+^(2/3))",
            "§7",
            (Parameter("x_minus", float, 1.0, "x_minus > 0"),),
        ),
        Construction(
            "circle",
            circles.circle,
            "circle",
            "any degree 2..12: (D^2 - N^2, 2ND, D^2 + N^2) with u = N/D speed-optimal; positive weights from degree 5",
            "§5",
            (
                Parameter("degree", int, DEFAULT_DEGREE, f"{MIN_DEGREE} <= degree <= {MAX_DEGREE}"),
                Parameter("parametrization", str, "optimal", "'optimal' or 'elevated'"),
            ),
        ),
        Construction(
            "arc",
            circles.arc,
            "arc",
            "one span of any degree 2..12, symmetric about +x, speed-optimal for degree >= 4",
            "§5-6",
            (
                Parameter("sweep", float, 4.71238898038469, "0 < sweep < 2*pi (degree 2: < pi, 3: < 4*pi/3)"),
                Parameter("degree", int, DEFAULT_DEGREE, f"{MIN_DEGREE} <= degree <= {MAX_DEGREE}"),
                Parameter("parametrization", str, "optimal", "'optimal' or 'elevated'"),
            ),
        ),
    ]
}


def get(name: str) -> Construction:
    """The construction called ``name``, or an rbcad error listing the known names."""
    try:
        return CONSTRUCTIONS[name]
    except KeyError:
        raise ParameterRangeError(f"unknown construction {name!r}; known: {', '.join(CONSTRUCTIONS)}") from None


def build(name: str, **params: Any) -> Any:
    """Build the construction ``name`` with ``params``."""
    return get(name).build(**params)
