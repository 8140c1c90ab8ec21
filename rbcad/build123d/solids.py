"""Solids bounded by exact circles, as build123d ``Solid`` objects (the ``build123d`` extra).

The functions of :mod:`rbcad.occ.solids` — same arguments, same documentation — returning a build123d
``Solid``: ``nurbs=True`` for the all-NURBS variant (every face a ``Geom_BSplineSurface`` that rbcad builds
as an exact tensor product, :mod:`rbcad.kernel.surface`), otherwise OpenCascade's own prism/revolution over
rbcad curves.  Built about z with the base at z = 0 (spheres and tori centred at the origin, like build123d's
primitives with ``align=(CENTER, CENTER, MIN)``), then placed by ``center=`` and ``normal=``.  Compare with the
native twin with :func:`rbcad.occ.compare.compare_solid`.
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from typing import Any

from build123d import Solid

from rbcad.occ import solids as _occ

__all__ = ["cylinder", "sphere", "torus", "cone", "washer", "elbow", "plate_with_holes"]


def _as_build123d(function: Callable[..., Any]) -> Callable[..., Solid]:
    @functools.wraps(function)
    def solid(*args: Any, **options: Any) -> Solid:
        return Solid(function(*args, **options))

    return solid


cylinder = _as_build123d(_occ.cylinder)
cone = _as_build123d(_occ.cone)
sphere = _as_build123d(_occ.sphere)
torus = _as_build123d(_occ.torus)
washer = _as_build123d(_occ.washer)
elbow = _as_build123d(_occ.elbow)
plate_with_holes = _as_build123d(_occ.plate_with_holes)
