"""rbcad surfaces as OpenCascade ``Geom_BSplineSurface`` patches and faces (OCP 7.9 and 8.0)."""

from __future__ import annotations

from typing import Any

import numpy as np
from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeFace

from rbcad._hazmat.exact import to_float_array
from rbcad.errors import NonPositiveWeightError, OpenCascadeError, ShapeError
from rbcad.kernel.surface import RationalBezierSurface, RationalBSplineSurface
from rbcad.occ.geom import surface_geom

__all__ = ["to_geom_surface", "surface_face", "bspline_surface"]


def to_geom_surface(surface: RationalBezierSurface) -> Any:
    """One clamped ``Geom_BSplineSurface`` patch on [0, 1] x [0, 1] equal to ``surface``.

    Every weight must be positive (OpenCascade refuses the others).
    """
    rows = to_float_array(surface.homogeneous)
    w = rows[..., 3]
    if np.any(w <= 0):
        raise NonPositiveWeightError(f"OpenCascade surfaces need positive weights; the smallest is {w.min():.3g}")
    n, m = surface.degrees
    try:
        return surface_geom(rows, np.repeat([0.0, 1.0], n + 1), np.repeat([0.0, 1.0], m + 1), n, m)
    except Exception as exc:
        raise OpenCascadeError(f"Geom_BSplineSurface refused the patch: {type(exc).__name__}: {exc}") from exc


def surface_face(surface: RationalBezierSurface, tolerance: float = 1e-9) -> Any:
    """A ``TopoDS_Face`` on the whole patch (natural bounds; degenerate edges where a side collapses)."""

    geom = to_geom_surface(surface)
    try:
        maker = BRepBuilderAPI_MakeFace(geom, 0.0, 1.0, 0.0, 1.0, tolerance)
        if not maker.IsDone():
            raise OpenCascadeError(f"BRepBuilderAPI_MakeFace failed with error {maker.Error()}")
        return maker.Face()
    except OpenCascadeError:
        raise
    except Exception as exc:
        raise OpenCascadeError(f"could not make a face on the patch: {type(exc).__name__}: {exc}") from exc


def bspline_surface(geom: Any) -> RationalBSplineSurface:
    """The :class:`~rbcad.kernel.surface.RationalBSplineSurface` of an OpenCascade ``Geom_BSplineSurface``.

    A periodic direction is read through a copy made non-periodic (``SetUNotPeriodic``: the same surface, clamped
    knots, OpenCascade's own exact conversion); weights one by one (``Weight(i, j)``), as for curves.
    """
    try:
        if geom.IsUPeriodic() or geom.IsVPeriodic():
            geom = geom.Copy()
            if geom.IsUPeriodic():
                geom.SetUNotPeriodic()
            if geom.IsVPeriodic():
                geom.SetVNotPeriodic()
        count_u, count_v = geom.NbUPoles(), geom.NbVPoles()
        rational = geom.IsURational() or geom.IsVRational()
        rows = np.empty((count_u, count_v, 4))
        rows[:, :, :3] = [[geom.Pole(i, j).Coord() for j in range(1, count_v + 1)] for i in range(1, count_u + 1)]
        if rational:
            rows[:, :, 3] = [[geom.Weight(i, j) for j in range(1, count_v + 1)] for i in range(1, count_u + 1)]
            rows[:, :, :3] *= rows[:, :, 3:]
        else:
            rows[:, :, 3] = 1.0
        knots_u = np.repeat(
            [geom.UKnot(i) for i in range(1, geom.NbUKnots() + 1)], [geom.UMultiplicity(i) for i in range(1, geom.NbUKnots() + 1)]
        )
        knots_v = np.repeat(
            [geom.VKnot(i) for i in range(1, geom.NbVKnots() + 1)], [geom.VMultiplicity(i) for i in range(1, geom.NbVKnots() + 1)]
        )
        degrees = (geom.UDegree(), geom.VDegree())
    except AttributeError as exc:
        raise ShapeError(f"geom must be an OpenCascade Geom_BSplineSurface, got {type(geom).__name__}") from exc
    return RationalBSplineSurface(degrees, rows, knots_u, knots_v)
