"""Sampled distances between a curve or surface and its conversion (model units): the largest, over a grid of
parameters, of each point's distance to the other (projected), or to the point at the same parameters."""

from __future__ import annotations

from typing import Any

import numpy as np
from OCP.GeomAPI import GeomAPI_ProjectPointOnCurve
from OCP.ShapeAnalysis import ShapeAnalysis_Surface

__all__ = ["curve_distance", "surface_distance"]

_PCURVE_SAMPLES = 23  # as BRepCheck samples
_GRID = 7  # per direction, for the distance between each face and its conversion


def curve_distance(old: Any, new: Any, first: float, last: float, both_ways: bool) -> float:
    """The largest sampled distance from the ``new`` curve to the ``old`` one over [first, last] (projections), and
    from the old to the new one too when ``both_ways``."""

    worst = 0.0
    directions = ((new, old), (old, new)) if both_ways else ((new, old),)
    for t in np.linspace(first, last, _PCURVE_SAMPLES):
        for a, b in directions:
            point = a.Value(float(t))
            projector = GeomAPI_ProjectPointOnCurve(point, b)
            distance = projector.LowerDistance() if projector.NbPoints() else point.Distance(b.Value(float(t)))
            worst = max(worst, float(distance))
    return worst


def surface_distance(old: Any, new: Any, bounds: tuple[float, float, float, float], same_parameter: bool, both_ways: bool) -> float:
    """The largest sampled distance from the ``new`` surface to the ``old`` one on the rectangle ``bounds`` (and from
    the old to the new one too when ``both_ways``; the same parameters compared when ``same_parameter``).

    Each point is projected by ``ShapeAnalysis_Surface.ValueOfUV`` (precision 1e-13, from the last point's
    parameters): the same distances as ``GeomAPI_ProjectPointOnSurf`` to 3e-12 mm on featuretype.STEP, 6.6x faster.
    """

    u0, u1, v0, v1 = bounds
    worst = 0.0
    onto = {id(new): ShapeAnalysis_Surface(old), id(old): ShapeAnalysis_Surface(new)}  # a point of one onto the other
    sources = (new, old) if both_ways else (new,)
    for u in np.linspace(u0, u1, _GRID):
        for v in np.linspace(v0, v1, _GRID):
            if same_parameter:
                worst = max(worst, float(old.Value(float(u), float(v)).Distance(new.Value(float(u), float(v)))))
                continue
            for a in sources:
                projector = onto[id(a)]
                projector.ValueOfUV(a.Value(float(u), float(v)), 1e-13)
                worst = max(worst, float(projector.Gap()))
    return worst
