r"""Homogeneous rows to OpenCascade: the one builder of ``Geom_BSplineCurve``, ``Geom2d_BSplineCurve`` and
``Geom_BSplineSurface``.

A row is :math:`(w x, w y, w z, w)` (a 3-D curve or a surface's net) or :math:`(w u, w v, w)` (a pcurve);
OpenCascade takes Euclidean poles :math:`P = (w x, w y, w z) / w`, the weights :math:`w` (all positive), the
distinct knots and their multiplicities.  Poles go to OpenCascade as Python floats (2x faster than numpy
scalars); weights that are all equal are not passed (OpenCascade makes such a curve or surface non-rational
either way, with the same poles).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from OCP.Geom import Geom_BSplineCurve, Geom_BSplineSurface
from OCP.Geom2d import Geom2d_BSplineCurve
from OCP.gp import gp_Pnt, gp_Pnt2d

from rbcad._hazmat.bspline import distinct
from rbcad.errors import OpenCascadeError
from rbcad.occ._compat import Array1OfInteger, Array1OfPnt, Array1OfPnt2d, Array1OfReal, Array2OfPnt, Array2OfReal

__all__ = ["knot_arrays", "bspline_curve", "curve_geom", "surface_geom"]


def knot_arrays(knots: Sequence[float], mults: Sequence[int]) -> tuple[Any, Any]:
    """OpenCascade's ``(knots, multiplicities)`` arrays of distinct knots and their multiplicities."""
    knot_array, mult_array = Array1OfReal(1, len(knots)), Array1OfInteger(1, len(knots))
    for i, (k, m) in enumerate(zip(knots, mults), start=1):
        knot_array.SetValue(i, float(k))
        mult_array.SetValue(i, int(m))
    return knot_array, mult_array


def _flat_knot_arrays(flat: np.ndarray) -> tuple[Any, Any]:
    return knot_arrays(*distinct(np.asarray(flat, dtype=float)))


def _weights(w: np.ndarray) -> Any:
    """OpenCascade's weight array (1-D or 2-D) of ``w``, or ``None`` when all weights are equal."""
    if np.all(w == w.flat[0]):
        return None
    if w.ndim == 1:
        weights = Array1OfReal(1, len(w))
        for i, weight in enumerate(w.tolist(), start=1):
            weights.SetValue(i, weight)
        return weights
    weights = Array2OfReal(1, w.shape[0], 1, w.shape[1])
    for i, weight_row in enumerate(w.tolist(), start=1):
        for j, weight in enumerate(weight_row, start=1):
            weights.SetValue(i, j, weight)
    return weights


def bspline_curve(rows: np.ndarray, knots: Sequence[float], mults: Sequence[int], degree: int, periodic: bool = False) -> Any:
    """A ``Geom_BSplineCurve`` (rows ``(w x, w y, w z, w)``) or ``Geom2d_BSplineCurve`` (rows ``(w u, w v, w)``)
    of distinct ``knots`` with multiplicities ``mults``; OpenCascade's own exception if it refuses them."""
    rows = np.asarray(rows, dtype=float)
    w = rows[:, -1]
    points = (rows[:, :-1] / w[:, None]).tolist()
    knot_array, mult_array = knot_arrays(knots, mults)
    weights = _weights(w)
    if rows.shape[1] == 4:
        poles = Array1OfPnt(1, len(rows))
        for i, (x, y, z) in enumerate(points, start=1):
            poles.SetValue(i, gp_Pnt(x, y, z))
        if weights is None:
            return Geom_BSplineCurve(poles, knot_array, mult_array, degree, periodic)
        return Geom_BSplineCurve(poles, weights, knot_array, mult_array, degree, periodic)
    poles2 = Array1OfPnt2d(1, len(rows))
    for i, (u, v) in enumerate(points, start=1):
        poles2.SetValue(i, gp_Pnt2d(u, v))
    if weights is None:
        return Geom2d_BSplineCurve(poles2, knot_array, mult_array, degree, periodic)
    return Geom2d_BSplineCurve(poles2, weights, knot_array, mult_array, degree, periodic)


def curve_geom(rows: np.ndarray, flat: np.ndarray, degree: int) -> Any:
    """A clamped :func:`bspline_curve` of the flat knot vector ``flat``; a weight <= 0 is an rbcad bug."""
    w = np.asarray(rows, dtype=float)[:, -1]
    if np.any(w <= 0):
        raise OpenCascadeError(f"a converted curve has a weight <= 0 ({w.min():.3g}); this is a bug")
    return bspline_curve(rows, *distinct(np.asarray(flat, dtype=float)), degree)


def surface_geom(net: np.ndarray, uflat: np.ndarray, vflat: np.ndarray, pu: int, pv: int) -> Any:
    """A clamped ``Geom_BSplineSurface`` of the homogeneous net ``net[i_u, i_v] = (w x, w y, w z, w)`` and the flat
    knot vectors ``uflat``, ``vflat``; a weight <= 0 is an rbcad bug."""
    net = np.asarray(net, dtype=float)
    w = net[..., 3]
    if np.any(w <= 0):
        raise OpenCascadeError(f"a converted surface has a weight <= 0 ({w.min():.3g}); this is a bug")
    nu, nv = w.shape
    poles = Array2OfPnt(1, nu, 1, nv)
    for i, point_row in enumerate((net[..., :3] / w[..., None]).tolist(), start=1):
        for j, (x, y, z) in enumerate(point_row, start=1):
            poles.SetValue(i, j, gp_Pnt(x, y, z))
    uk, um = _flat_knot_arrays(uflat)
    vk, vm = _flat_knot_arrays(vflat)
    weights = _weights(w)
    if weights is None:
        return Geom_BSplineSurface(poles, uk, vk, um, vm, pu, pv, False, False)
    return Geom_BSplineSurface(poles, weights, uk, vk, um, vm, pu, pv, False, False)
