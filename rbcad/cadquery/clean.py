"""CadQuery's ``clean()`` on rbcad solids: exact crossings, and the faces on one surface merged.

:func:`register` (run on ``import rbcad.cadquery``) wraps ``cq.Shape.clean`` with :func:`rbcad.occ.unify.guarded_clean`
and puts :class:`rbcad.occ.unify.UnifySameDomain` in ``cadquery.occ_impl.shapes``' place of OpenCascade's unifier:
``union``, ``cut`` and ``intersect`` of rbcad cylinders then give a valid solid whose OpenCascade volume is the exact
one (docs/opencascade.md §42) and whose faces on one surface are merged, instead of raising
``Geom_RectangularTrimmedSurface::U parameters out of range`` (§40).  ``cq.Shape``'s and ``cq.Compound``'s own
``cut``, ``fuse``, ``intersect`` and ``split`` (behind ``Workplane.split``, and booleans with ``clean=False``) give
their results :func:`rbcad.occ.crossings.exact_crossings` too.
"""

from __future__ import annotations

import cadquery as cq
import cadquery.occ_impl.shapes as shapes

from rbcad.occ.crossings import with_exact_crossings
from rbcad.occ.twins import guard_booleans
from rbcad.occ.unify import guard_clean, guard_unifier

__all__ = ["register"]


def register() -> None:
    """Guard ``cq.Shape.clean``, CadQuery's unifier and its shapes' booleans (once; a second call changes nothing)."""
    guard_clean(cq.Shape)
    guard_unifier(shapes)
    guard_booleans(shapes)
    for shape_class, names in ((cq.Shape, ("cut", "fuse", "intersect", "split")), (cq.Compound, ("cut", "fuse", "intersect"))):
        for name in names:
            method = shape_class.__dict__.get(name)
            if method is not None and not getattr(method, "rbcad_exact", False):
                setattr(shape_class, name, with_exact_crossings(method))
