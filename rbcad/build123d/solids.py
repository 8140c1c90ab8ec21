"""Solids bounded by exact circles, as build123d ``Solid`` objects (the ``build123d`` extra).

Each function takes the construction/degree choices and ``nurbs=True`` for
the all-NURBS variant (every face a ``Geom_BSplineSurface`` that rbcad builds
as an exact tensor product, :mod:`rbcad.kernel.surface`); otherwise the solid comes
from OpenCascade's own prism/revolution over rbcad curves.  The axis is z,
the base at z = 0 (spheres and tori are centred at the origin), like
build123d's primitives with ``align=(CENTER, CENTER, MIN)``.  Compare with
the native twin with :func:`rbcad.occ.compare.compare_solid`.
"""

from __future__ import annotations

from typing import Any

from build123d import Solid

from rbcad.constants import DEFAULT_DEGREE
from rbcad.occ import solids as _occ

__all__ = ["cylinder", "sphere", "torus", "cone", "washer", "elbow", "plate_with_holes"]


def cylinder(radius: float, height: float, *, degree: int = DEFAULT_DEGREE, nurbs: bool = False, **axis: Any) -> Solid:
    """A cylinder of ``radius`` and ``height`` (degree of its circles: ``degree``; all-NURBS needs >= 5).

    ``center=`` and ``normal=`` place its axis (default: from the origin along +z).
    """
    return Solid(_occ.cylinder(radius, height, degree=degree, nurbs=nurbs, **axis))


def cone(radius1: float, radius2: float, height: float, *, degree: int = DEFAULT_DEGREE, nurbs: bool = False, **axis: Any) -> Solid:
    """A (truncated) cone: ``radius1`` at the base, ``radius2`` (>= 0) at ``height`` (``center=``, ``normal=``)."""
    return Solid(_occ.cone(radius1, radius2, height, degree=degree, nurbs=nurbs, **axis))


def sphere(radius: float, *, profile_degree: int = DEFAULT_DEGREE, degree: int = DEFAULT_DEGREE, nurbs: bool = False, **axis: Any) -> Solid:
    """A sphere: a semicircle of ``profile_degree`` (default 8; 3: the talk's cubic semicircle) revolved; all-NURBS: one patch."""
    return Solid(_occ.sphere(radius, profile_degree=profile_degree, degree=degree, nurbs=nurbs, **axis))


def torus(
    major_radius: float,
    minor_radius: float,
    *,
    profile_degree: int = DEFAULT_DEGREE,
    degree: int = DEFAULT_DEGREE,
    nurbs: bool = False,
    **axis: Any,
) -> Solid:
    """A ring torus (``minor_radius < major_radius``); all-NURBS: one doubly closed patch (``center=``, ``normal=``)."""
    return Solid(_occ.torus(major_radius, minor_radius, profile_degree=profile_degree, degree=degree, nurbs=nurbs, **axis))


def washer(outer_radius: float, inner_radius: float, thickness: float, *, degree: int = DEFAULT_DEGREE) -> Solid:
    """A flat washer."""
    return Solid(_occ.washer(outer_radius, inner_radius, thickness, degree=degree))


def elbow(bend_radius: float, pipe_radius: float, angle: float = 90.0, *, wall: float | None = None, degree: int = DEFAULT_DEGREE) -> Solid:
    """A pipe elbow (torus segment of ``angle`` degrees), solid or with a ``wall``."""
    return Solid(_occ.elbow(bend_radius, pipe_radius, angle, wall=wall, degree=degree))


def plate_with_holes(length: float, width: float, thickness: float, hole_radius: float, rows: int, columns: int, **options: Any) -> Solid:
    """A plate with a grid of round holes cut by rbcad cylinders (``native=True``: by native ones)."""
    return Solid(_occ.plate_with_holes(length, width, thickness, hole_radius, rows, columns, **options))
