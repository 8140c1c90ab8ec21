"""A shape's faces merged by ``ShapeUpgrade_UnifySameDomain``, or the shape as it is where OpenCascade cannot.

CadQuery's ``Shape.clean()`` — run after every ``union``, ``cut``, ``intersect`` and ``extrude`` — merges the faces
of a boolean's result that lie on one surface with ``ShapeUpgrade_UnifySameDomain``.  On pieces of a face of
extrusion over a closed, clamped (not periodic) B-spline — the lateral face of a prism over one rbcad circle edge,
or over OpenCascade's own NURBS circle — it builds a ``Geom_RectangularTrimmedSurface`` past the curve's range
and raises ``Standard_ConstructionError: Geom_RectangularTrimmedSurface::U parameters out of range``: CadQuery's
union of two rbcad cylinders failed although the boolean had given a valid solid (1e-11 of the native twin's
volume; docs/opencascade.md §40).  build123d catches the error in its own ``clean()`` and keeps the shape.

:func:`guarded_clean` does the same for CadQuery: where UnifySameDomain raises that construction error, the shape
comes back as the boolean made it — valid, exact, its faces on the closed surface left in pieces.  Any
``Standard_ConstructionError`` of the unifier is taken so (the one measured is that one); other errors propagate.
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from typing import Any, TypeVar

from OCP.Standard import Standard_ConstructionError

__all__ = ["guarded_clean", "guard_clean"]

S = TypeVar("S")


def guarded_clean(clean: Callable[[S], S]) -> Callable[[S], S]:
    """``clean`` (a shape's method) returning the shape itself where it raises ``Standard_ConstructionError``."""

    @functools.wraps(clean)
    def guarded(self: S) -> S:
        try:
            return clean(self)
        except Standard_ConstructionError:
            return self

    guarded.rbcad_guarded = True  # type: ignore[attr-defined]
    return guarded


def guard_clean(shape_class: Any) -> None:
    """Put :func:`guarded_clean` in place of ``shape_class.clean`` (once; a second call changes nothing)."""
    if not getattr(shape_class.clean, "rbcad_guarded", False):
        shape_class.clean = guarded_clean(shape_class.clean)
