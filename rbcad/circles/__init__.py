"""Exact circles and circular arcs: the talk's constructions (corrected) and any degree 2..12.

:mod:`rbcad.circles.talk` holds the constructions of the talk *Krožnica v racionalni
Bezierjevi obliki* (maths in ``docs/maths.md``), :mod:`rbcad.circles.any_degree`
the circles and arcs of any degree with stored speed-optimal parametrizations,
:mod:`rbcad.circles.composition` the maths behind those, and
:mod:`rbcad.circles.registry` the named constructions of the command.
"""

from rbcad.circles.any_degree import MAX_DEGREE, arc, circle, optimal_speed_ratio
from rbcad.circles.talk import (
    cubic_arc,
    cubic_semicircle,
    cubic_semicircle_from_tangent,
    quadratic_arc,
    quadratic_circle,
    quartic_circle,
    quintic_circle,
)

__all__ = [
    "quadratic_arc",
    "quadratic_circle",
    "quartic_circle",
    "quintic_circle",
    "cubic_arc",
    "cubic_semicircle",
    "cubic_semicircle_from_tangent",
    "circle",
    "arc",
    "optimal_speed_ratio",
    "MAX_DEGREE",
]
