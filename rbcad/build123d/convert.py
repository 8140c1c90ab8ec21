"""Whole build123d shapes to exact NURBS of one degree and back to native geometry (the ``build123d`` extra).

:func:`to_nurbs` and :func:`to_native` return the same kind of object they were given (``Part``, ``Solid``,
``Compound``, ``Face``, ...; a ``Box`` or ``Cylinder`` comes back as a ``Part``, a ``Circle`` or ``RationalDisc`` as a
``Sketch``), so ``part.volume`` and the rest work on the result::

    from build123d import Box, Cylinder
    from rbcad.build123d import to_nurbs

    part = Box(20, 20, 5) - Cylinder(4, 10)
    nurbs = to_nurbs(part, degree=5)   # every edge and face a B-spline of degree 5, exact
    nurbs.volume                       # 20 * 20 * 5 - pi * 4**2 * 5 to ~1e-15

The report (distances, pcurves, volumes before and after) is :func:`rbcad.occ.convert.to_nurbs.to_nurbs`'s.
"""

from __future__ import annotations

from typing import Any, TypeVar

from build123d import Shape
from build123d.topology import downcast

from rbcad.constants import CHECK_TOLERANCE, DEFAULT_DEGREE
from rbcad.occ.convert import to_native as _native
from rbcad.occ.convert import to_nurbs as _nurbs

__all__ = ["to_nurbs", "to_native"]

S = TypeVar("S", bound=Shape)


def _topology_class(shape: Shape) -> type[Shape]:
    """The build123d topology class of ``shape``: ``Part`` for a ``Box``, ``Sketch`` for a ``Circle`` or
    ``RationalDisc``, ``Edge`` for a ``Line`` (the objects' own constructors take dimensions, not shapes)."""
    return next(kind for kind in type(shape).__mro__ if kind.__module__.startswith("build123d.topology"))


def _same_kind(shape: S, converted: Any) -> S:
    result: S = _topology_class(shape)(downcast(converted))
    return result


def to_nurbs(shape: S, degree: int = DEFAULT_DEGREE) -> S:
    """``shape`` with every curve and surface an exact B-spline of ``degree`` (2..12): :func:`rbcad.occ.convert.to_nurbs.to_nurbs`.

    The result is checked against ``shape`` before it is returned (valid, each face's area and volume within 1e-9, no
    face lost); a failure raises :class:`rbcad.errors.ConversionError` naming the face."""
    return _same_kind(shape, _nurbs.to_nurbs(shape, degree).shape)


def to_native(shape: S, tol: float = CHECK_TOLERANCE) -> S:
    """``shape`` with every exactly analytic B-spline back to native geometry: :func:`rbcad.occ.convert.to_native.to_native`.

    Checked like :func:`to_nurbs` (within ``max(1e-9, tol)``); a failure raises :class:`rbcad.errors.ConversionError`."""
    return _same_kind(shape, _native.to_native(shape, tol).shape)
