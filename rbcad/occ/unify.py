"""Merging the faces of a boolean's result on rbcad solids (CadQuery's and build123d's ``clean``), and exact crossings.

CadQuery's ``Shape.clean()`` — run after every ``union``, ``cut``, ``intersect`` and ``extrude`` — and build123d's
booleans merge the faces of a result that lie on one surface with ``ShapeUpgrade_UnifySameDomain(shape, True, True,
True)``.  On pieces of a face of extrusion over a closed, clamped (not periodic) B-spline — the lateral face of a
prism over one rbcad circle edge, or over OpenCascade's own NURBS circle — its ``ConcatBSplines`` step (the third
argument) approximates a periodic B-spline copy of the surface and then trims the *original* surface over the copy's
period, and raises ``Standard_ConstructionError: Geom_RectangularTrimmedSurface::U parameters out of range``
(docs/opencascade.md §40): CadQuery's union of two rbcad cylinders failed although the boolean had given a valid
solid; build123d warned "Boolean operation unable to clean" and kept the 9 faces the boolean cut.

:class:`UnifySameDomain` is the unifier that, where that step raises, builds again without it — which merges the faces
and edges that lie on one surface or curve (the union of two rbcad cylinders: 9 faces -> 5, the native twin 4: one
lateral face stays cut at its seam, which a closed non-periodic curve has and a native circle does not).
:func:`guard_unifier` puts it in a library module's place of OpenCascade's (build123d's ``shape_core``, CadQuery's
``occ_impl.shapes``); build123d's history of the result is the unifier's own, as before.  For CadQuery,
:func:`guarded_clean` also runs :func:`rbcad.occ.crossings.exact_crossings` first (the section lines of a boolean
of two prisms put where the curves cross: OpenCascade's own volume of the result then the exact one,
docs/opencascade.md §42), and gives the shape as it is where the unifier still raises that error.
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from typing import Any, TypeVar

from OCP.ShapeUpgrade import ShapeUpgrade_UnifySameDomain
from OCP.Standard import Standard_ConstructionError

from rbcad.occ.crossings import exact_crossings, put_exact_crossings

__all__ = ["UnifySameDomain", "guarded_clean", "guard_clean", "guard_unifier"]

S = TypeVar("S")


class UnifySameDomain(ShapeUpgrade_UnifySameDomain):
    """``ShapeUpgrade_UnifySameDomain`` that first puts the shape's crossings exactly, in place
    (:func:`rbcad.occ.crossings.put_exact_crossings`: a boolean's result, whose history the library keeps), and builds
    again without ``ConcatBSplines`` where that step raises ``Standard_ConstructionError`` (the module's text);
    otherwise OpenCascade's, with its arguments and history."""

    def __init__(self, shape: Any, unify_edges: bool = True, unify_faces: bool = True, concat_bsplines: bool = True) -> None:
        put_exact_crossings(shape)
        super().__init__(shape, unify_edges, unify_faces, concat_bsplines)
        self._arguments = (shape, unify_edges, unify_faces, concat_bsplines)

    def Build(self) -> None:  # OpenCascade's name, which the libraries call
        """Merge, as OpenCascade does; where ``ConcatBSplines`` raises the construction error, without it."""
        try:
            super().Build()
        except Standard_ConstructionError:
            shape, unify_edges, unify_faces, concat_bsplines = self._arguments
            if not concat_bsplines:
                raise
            self.Initialize(shape, unify_edges, unify_faces, False)
            super().Build()


def guard_unifier(module: Any) -> None:
    """Put :class:`UnifySameDomain` in ``module``'s ``ShapeUpgrade_UnifySameDomain`` (once)."""
    if module.ShapeUpgrade_UnifySameDomain is not UnifySameDomain:
        module.ShapeUpgrade_UnifySameDomain = UnifySameDomain


def guarded_clean(clean: Callable[[S], S]) -> Callable[[S], S]:
    """``clean`` (a CadQuery shape's method) run on the shape with exact crossings; the shape itself where it still
    raises ``Standard_ConstructionError`` (the module's text)."""

    @functools.wraps(clean)
    def guarded(self: S) -> S:
        wrapped = self.wrapped  # type: ignore[attr-defined]
        exact = exact_crossings(wrapped)
        shape = self if exact is wrapped else type(self)(exact)  # type: ignore[call-arg]
        try:
            return clean(shape)
        except Standard_ConstructionError:
            return shape

    guarded.rbcad_guarded = True  # type: ignore[attr-defined]
    return guarded


def guard_clean(shape_class: Any) -> None:
    """Put :func:`guarded_clean` in place of ``shape_class.clean`` (once; a second call changes nothing)."""
    if not getattr(shape_class.clean, "rbcad_guarded", False):
        shape_class.clean = guarded_clean(shape_class.clean)
