"""Whole CadQuery shapes to exact NURBS of one degree and back to native geometry (the ``cadquery`` extra).

:func:`to_nurbs` and :func:`to_native` take a ``cq.Shape`` (returning the same kind) or a ``cq.Workplane``
(returning a Workplane whose stack holds the converted objects); importing :mod:`rbcad.cadquery` also adds the
Workplane methods ``toNurbs`` and ``toNative``::

    import cadquery as cq
    import rbcad.cadquery  # noqa: F401  (registers the methods)

    plate = cq.Workplane().box(20, 20, 5).faces(">Z").workplane().hole(8).toNurbs(degree=5)
    plate.val().Volume()   # 20 * 20 * 5 - pi * 4**2 * 5 to ~1e-15
"""

from __future__ import annotations

from typing import Any, TypeVar

import cadquery as cq

from rbcad.constants import CHECK_TOLERANCE, DEFAULT_DEGREE
from rbcad.occ.convert import to_native as _native
from rbcad.occ.convert import to_nurbs as _nurbs

__all__ = ["to_nurbs", "to_native", "register"]

T = TypeVar("T", cq.Shape, cq.Workplane)


def _each(shape: Any, convert: Any) -> Any:
    if isinstance(shape, cq.Workplane):
        return shape.newObject([_each(item, convert) if isinstance(item, cq.Shape) else item for item in shape.vals()])
    return cq.Shape.cast(convert(shape))


def to_nurbs(shape: T, degree: int = DEFAULT_DEGREE) -> T:
    """Every curve and surface an exact B-spline of ``degree`` (2..12): :func:`rbcad.occ.convert.to_nurbs.to_nurbs`.

    The result is checked against ``shape`` before it is returned (valid, each face's area and volume within 1e-9, no
    face lost); a failure raises :class:`rbcad.errors.ConversionError` naming the face."""
    result: T = _each(shape, lambda s: _nurbs.to_nurbs(s, degree).shape)
    return result


def to_native(shape: T, tol: float = CHECK_TOLERANCE) -> T:
    """Every exactly analytic B-spline back to native geometry: :func:`rbcad.occ.convert.to_native.to_native`.

    Checked like :func:`to_nurbs` (within ``max(1e-9, tol)``); a failure raises :class:`rbcad.errors.ConversionError`."""
    result: T = _each(shape, lambda s: _native.to_native(s, tol).shape)
    return result


def register() -> None:
    """Add ``toNurbs`` and ``toNative`` to ``cq.Workplane`` (done on ``import rbcad.cadquery``)."""
    cq.Workplane.toNurbs = to_nurbs
    cq.Workplane.toNative = to_native
