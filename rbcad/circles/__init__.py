"""Exact circles and circular arcs: the talk's constructions (corrected) and any degree 2..12.

:mod:`rbcad.circles.talk` holds the constructions of the talk *Krožnica v racionalni
Bezierjevi obliki* (maths in ``docs/maths.md``), :mod:`rbcad.circles.any_degree`
the circles and arcs of any degree with stored speed-optimal parametrizations,
:mod:`rbcad.circles.composition` the maths behind those,
:mod:`rbcad.circles.angular` arcs between two angles, :mod:`rbcad.circles.volumes` rbcad's
solids as exact trivariate NURBS, and :mod:`rbcad.circles.registry` the named constructions
of the command.
"""

from rbcad.circles import any_degree, talk
from rbcad.circles.any_degree import *  # noqa: F403 - re-exported: the circles of any degree
from rbcad.circles.talk import *  # noqa: F403 - re-exported: the talk's constructions

__all__ = [*talk.__all__, *any_degree.__all__]
