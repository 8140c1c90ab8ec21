"""CadQuery's ``clean()`` on rbcad solids: the boolean's valid result kept where UnifySameDomain cannot merge.

:func:`register` (run on ``import rbcad.cadquery``) wraps ``cq.Shape.clean`` with :func:`rbcad.occ.unify.guarded_clean`:
``union``, ``cut`` and ``intersect`` of rbcad cylinders then give the boolean's valid solid instead of raising
``Geom_RectangularTrimmedSurface::U parameters out of range`` (docs/opencascade.md §40), as build123d's ``clean()``
does.
"""

from __future__ import annotations

import cadquery as cq

from rbcad.occ.unify import guard_clean

__all__ = ["register"]


def register() -> None:
    """Guard ``cq.Shape.clean`` (once; a second call changes nothing)."""
    guard_clean(cq.Shape)
