"""Surfaces to exact B-splines of one degree: elementary surfaces and revolutions as tensor products of arcs and profiles, extrusions, B-splines elevated."""

from __future__ import annotations

import math
from dataclasses import dataclass
from functools import cached_property
from typing import Any

import numpy as np
from OCP.Geom import (
    Geom_BezierSurface,
    Geom_BSplineSurface,
    Geom_ConicalSurface,
    Geom_CylindricalSurface,
    Geom_OffsetSurface,
    Geom_Plane,
    Geom_RectangularTrimmedSurface,
    Geom_SphericalSurface,
    Geom_SurfaceOfLinearExtrusion,
    Geom_SurfaceOfRevolution,
    Geom_ToroidalSurface,
)
from OCP.GeomConvert import GeomConvert

from rbcad.kernel.bspline import RationalBSpline
from rbcad.kernel.surface import RationalBSplineSurface
from rbcad.occ.convert.arcs import arc_over
from rbcad.occ.convert.nurbs_curves import clamped_line, elevated, profile_rows, subdivide_spans
from rbcad.occ.geom import surface_geom
from rbcad.occ.shapes import basis_surface
from rbcad.occ.surfaces import bspline_surface

__all__ = ["ConvertedSurface", "balanced", "convert_surface"]


@dataclass
class ConvertedSurface:
    geom: Any  # Geom_BSplineSurface in the frame the old surface was stored in
    same_u: bool  # u' = u: the new surface has the old u parameter
    same_v: bool
    status: str
    planar: Any = None  # the old Geom_Plane (pcurves are projections on it)
    u_arc: RationalBSpline | None = None  # the angle_arc of a direction whose parameter changed (its map)
    v_arc: RationalBSpline | None = None

    @cached_property
    def spline(self) -> RationalBSplineSurface:
        """The new surface read back for numpy evaluation (the pcurve fits' distance checks), once per face."""

        return bspline_surface(self.geom)

    @property
    def invertible(self) -> bool:
        """Every direction is either the old parameter or an angle_arc's (so old (u, v) -> new (u, v) is known): an
        exact conversion, or a B-spline surface kept as it was (the map is the identity)."""
        if self.status == "kept":
            return isinstance(self.geom, Geom_BSplineSurface)
        return self.status == "exact" and (self.same_u or self.u_arc is not None) and (self.same_v or self.v_arc is not None)


def _revolution_net(
    circle: RationalBSpline, axial: np.ndarray, radial1: np.ndarray, radial2: np.ndarray, weights: np.ndarray
) -> np.ndarray:
    r""":math:`H_{kj} = w_j [W_k c_j + X_k e_{1j} + Y_k e_{2j}]`, weight :math:`W_k w_j` (rows ``k`` the circle's)."""
    h = np.asarray(circle.float_homogeneous, dtype=float)
    X, Y, W = h[:, 0][:, None, None], h[:, 1][:, None, None], h[:, 2][:, None, None]
    wj = weights[None, :, None]
    net = np.empty((len(h), len(weights), 4))
    net[..., :3] = wj * (W * axial[None] + X * radial1[None] + Y * radial2[None])
    net[..., 3] = W[..., 0] * weights[None, :]
    return net


def _elementary_profile(
    surface: Any, v0: float, v1: float, degree: int
) -> tuple[np.ndarray, np.ndarray, np.ndarray, RationalBSpline | None]:
    """The meridian of a cylinder, cone, sphere or torus: rows ``(radial a_j, axial b_j, w_j)``, flat knots, weights,
    and the arc of its parameter (None: a straight meridian keeps the old parameter)."""

    if isinstance(surface, (Geom_CylindricalSurface, Geom_ConicalSurface)):
        vs, flat = clamped_line(v0, v1, degree)
        radius = surface.Radius() if isinstance(surface, Geom_CylindricalSurface) else surface.RefRadius()
        if isinstance(surface, Geom_ConicalSurface):
            angle = surface.SemiAngle()
            a, b = radius + vs * math.sin(angle), vs * math.cos(angle)
        else:
            a, b = np.full(len(vs), radius), vs
        return np.c_[a, b, np.ones(len(vs))], flat, np.ones(len(vs)), None
    arc = arc_over(v0, v1, degree)
    h = np.asarray(arc.float_homogeneous, dtype=float)
    w = h[:, 2]
    x, y = h[:, 0] / w, h[:, 1] / w
    if isinstance(surface, Geom_SphericalSurface):
        r = surface.Radius()
        a, b = r * x, r * y
    else:  # torus
        a, b = surface.MajorRadius() + surface.MinorRadius() * x, surface.MinorRadius() * y
    return np.c_[a, b, w], np.asarray(arc.knots, dtype=float), w, arc


def balanced(converted: ConvertedSurface) -> ConvertedSurface:
    r"""``converted`` with single knots inserted in :math:`v` until it has as many spans as in :math:`u` (exact).

    OpenCascade's volume (``BRepGProp_Gauss``, Vinert, without eps) integrates each face along :math:`u` from its
    first parameter with :math:`\min(\max(N_{edge}, N_v), 61)` Gauss points in one interval, where
    :math:`N_v = 2\max(4, (p_v + 1)\,k_v)` counts the *v* spans: a cylinder whose straight direction has one span
    gets 12 points around its whole circle (degree 5: 2.7e-7 off).  With :math:`k_v \ge k_u` the count is that of
    the circle's ``"measurable"`` knots (docs/opencascade.md §21).
    """
    geom = converted.geom
    ku, kv = geom.NbUKnots() - 1, geom.NbVKnots() - 1
    if kv >= ku:
        return converted
    knots = [geom.VKnot(i) for i in range(1, geom.NbVKnots() + 1)]
    subdivide_spans(knots, math.ceil(ku / kv), lambda v: geom.InsertVKnot(v, 1, 0.0, True))
    return converted


def convert_surface(surface: Any, bounds: tuple[float, float, float, float], degree: int) -> ConvertedSurface:
    """The B-spline surface of ``degree`` x ``degree`` that replaces ``surface`` on its face's parameter rectangle."""

    surface = basis_surface(surface)
    if surface is None:  # a face with no surface (a STEP TRIANGULATED_FACE: a mesh): kept as it is
        return ConvertedSurface(None, True, True, "kept")
    if isinstance(surface, Geom_Plane):
        return _plane(surface, bounds, degree)
    if isinstance(surface, (Geom_CylindricalSurface, Geom_ConicalSurface, Geom_SphericalSurface, Geom_ToroidalSurface)):
        return balanced(_elementary(surface, bounds, degree))
    if isinstance(surface, Geom_SurfaceOfRevolution):
        return balanced(_revolution(surface, bounds, degree))
    if isinstance(surface, Geom_SurfaceOfLinearExtrusion):
        return balanced(_extrusion(surface, bounds, degree))
    if isinstance(surface, Geom_BSplineSurface):
        geom, status = elevated(surface, degree, bounds)
        return balanced(ConvertedSurface(geom, True, True, status))
    if isinstance(surface, Geom_BezierSurface):
        geom, status = elevated(GeomConvert.SurfaceToBSplineSurface_s(surface), degree)
        return ConvertedSurface(geom, True, True, status)
    if isinstance(surface, Geom_OffsetSurface):
        u0, u1, v0, v1 = bounds
        surface = Geom_RectangularTrimmedSurface(surface, u0, u1, v0, v1)
    geom, status = elevated(GeomConvert.SurfaceToBSplineSurface_s(surface), degree)
    return ConvertedSurface(geom, False, False, "approximated" if status == "exact" else status)


def _plane(surface: Any, bounds: tuple[float, float, float, float], degree: int) -> ConvertedSurface:
    """A plane elevated exactly: equally spaced poles over the face's rectangle, the same parameters."""
    u0, u1, v0, v1 = bounds
    pos = surface.Position()
    o, x, y = (np.array(v.Coord()) for v in (pos.Location(), pos.XDirection(), pos.YDirection()))
    us, uflat = clamped_line(u0, u1, degree)
    vs, vflat = clamped_line(v0, v1, degree)
    net = np.ones((degree + 1, degree + 1, 4))
    net[..., :3] = o + us[:, None, None] * x + vs[None, :, None] * y
    return ConvertedSurface(surface_geom(net, uflat, vflat, degree, degree), True, True, "exact", planar=surface)


def _elementary(surface: Any, bounds: tuple[float, float, float, float], degree: int) -> ConvertedSurface:
    """A cylinder, cone, sphere or torus: the arc of its angular range times its meridian."""
    u0, u1, v0, v1 = _angular(bounds, True, isinstance(surface, Geom_ToroidalSurface))
    pos = surface.Position()
    o, x, y, z = (np.array(v.Coord()) for v in (pos.Location(), pos.XDirection(), pos.YDirection(), pos.Direction()))
    circle = arc_over(u0, u1, degree)
    rows, vflat, w, v_arc = _elementary_profile(surface, v0, v1, degree)
    a, b = rows[:, 0], rows[:, 1]  # Euclidean radial and axial coordinates of the meridian's poles
    axial = o[None, :] + b[:, None] * z[None, :]
    net = _revolution_net(circle, axial, a[:, None] * x[None, :], a[:, None] * y[None, :], w)
    geom = surface_geom(net, np.asarray(circle.knots, dtype=float), vflat, degree, degree)
    return ConvertedSurface(geom, False, v_arc is None, "exact", u_arc=circle, v_arc=v_arc)


def _revolution(surface: Any, bounds: tuple[float, float, float, float], degree: int) -> ConvertedSurface:
    """A surface of revolution: the arc of its angular range times its converted basis curve."""
    u0, u1, v0, v1 = _angular(bounds, True, False)
    axis = surface.Axis()
    a0, z = np.array(axis.Location().Coord()), np.array(axis.Direction().Coord())
    rows, vflat, basis = profile_rows(surface.BasisCurve(), v0, v1, degree)
    w = rows[:, 3]
    points = rows[:, :3] / w[:, None]
    h = (points - a0) @ z
    q = points - a0 - np.outer(h, z)
    circle = arc_over(u0, u1, degree)
    net = _revolution_net(circle, a0 + np.outer(h, z), q, np.cross(z, q), w)
    pv = len(vflat) - len(rows) - 1
    geom = surface_geom(net, np.asarray(circle.knots, dtype=float), vflat, degree, pv)
    return ConvertedSurface(geom, False, basis.same_parameter, basis.status, u_arc=circle, v_arc=basis.arc)


def _extrusion(surface: Any, bounds: tuple[float, float, float, float], degree: int) -> ConvertedSurface:
    """A surface of linear extrusion: its converted basis curve times an elevated line."""
    u0, u1, v0, v1 = bounds
    d = np.array(surface.Direction().Coord())
    rows, uflat, basis = profile_rows(surface.BasisCurve(), u0, u1, degree)
    pu = len(uflat) - len(rows) - 1
    vs, vflat = clamped_line(v0, v1, degree)
    w = rows[:, 3]
    net = np.empty((len(rows), degree + 1, 4))
    net[..., :3] = rows[:, None, :3] + w[:, None, None] * vs[None, :, None] * d
    net[..., 3] = w[:, None]
    return ConvertedSurface(surface_geom(net, uflat, vflat, pu, degree), basis.same_parameter, True, basis.status, u_arc=basis.arc)


def _angular(bounds: tuple[float, float, float, float], u: bool, v: bool) -> tuple[float, float, float, float]:
    """``bounds`` with an angular direction that overshoots a whole turn by rounding brought back to exactly 2 pi."""
    u0, u1, v0, v1 = bounds
    turn = 2 * math.pi
    if u and turn < u1 - u0 <= turn * (1 + 1e-9):
        u1 = u0 + turn
    if v and turn < v1 - v0 <= turn * (1 + 1e-9):
        v1 = v0 + turn
    return u0, u1, v0, v1
