r"""rbcad's solids as exact trivariate NURBS of one degree: cylinder, tube, torus, ball (volumetric IGA patches).

Every construction is a tensor product of rbcad's exact circles (:func:`rbcad.circles.angular.angle_arc`: positive
weights at every degree, pieces of at most 90° (degree 2), 120° (3), 180° (4) or one span (a whole turn, degree
>= 5)) with straight segments elevated exactly to the same degree :math:`p` (control points at :math:`k/p`), so each
direction has degree :math:`p` and every domain is :math:`[0, 1]`:

* :func:`annulus` (a surface; ``inner=0`` the disc): :math:`S(u, v) = \rho(u)\, C(v)`,
  :math:`\rho(u) = r_i + (r_o - r_i)u`; in homogeneous rows :math:`(\rho_k \tilde c_j, \rho_k \tilde s_j, 0, \omega_j)`.
* :func:`cylinder` and :func:`tube`: the disc or annulus extruded, :math:`V(u, v, s) = S(u, v) + s\,h\,e_z`.
* :func:`torus`: the disc of radius :math:`r` about :math:`(R, 0)` in the :math:`(\rho, z)` half-plane, revolved about
  the z axis: rows :math:`(\tilde\rho\,\tilde c_k, \tilde\rho\,\tilde s_k, \tilde z\,\omega_k, w\,\omega_k)`.
* :func:`ball`: the half-disc :math:`s\, C_{1/2}(t)` (:math:`C_{1/2}` the semicircle from the south pole to the north
  pole) revolved the same way.

Every Jacobian :math:`\det \partial V / \partial(u, v, w)` is positive inside (revolved solids take their
directions in the order profile-radial, around the axis, profile-angular), as isogeometric codes expect.

The disc's centre, the cylinder's and ball's axis and the ball's poles are degenerate (sides collapsed to a point or a
line), as in every single-patch parametrization of these solids; the tube and the torus's outer surface are not.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np

from rbcad._validate import degree as valid_degree
from rbcad._validate import positive_float, shown
from rbcad.circles.angular import angle_arc
from rbcad.errors import ParameterRangeError
from rbcad.kernel.surface import RationalBSplineSurface
from rbcad.kernel.volume import RationalBSplineVolume

__all__ = ["annulus", "cylinder", "tube", "torus", "ball"]


def _unit_arc(start: float, end: float, degree: int) -> tuple[np.ndarray, np.ndarray]:
    """Homogeneous rows ``(w x, w y, w)`` and knots on [0, 1] of the unit circle from ``start`` to ``end``."""
    arc = angle_arc(start, end, degree)
    knots = np.asarray(arc.knots, dtype=float)
    return np.asarray(arc.float_homogeneous, dtype=float), (knots - knots[0]) / (knots[-1] - knots[0])


def _segment(degree: int) -> tuple[np.ndarray, np.ndarray]:
    """The parameters :math:`k/p` of the segment [0, 1] elevated to degree p, and its knots :math:`0^{p+1} 1^{p+1}`."""
    return np.arange(degree + 1) / degree, np.r_[np.zeros(degree + 1), np.ones(degree + 1)]


def _degree(degree: Any) -> int:
    return valid_degree("degree", degree)


def annulus(inner: float, outer: float, degree: int = 2) -> RationalBSplineSurface:
    """The planar annulus (``inner = 0``: the disc) between radii ``inner`` and ``outer`` in the plane z = 0, about the
    origin; u radial (inner to outer), v angular (counter-clockwise from +x)."""
    p = _degree(degree)
    if inner != 0:
        positive_float("inner", inner)
    r_o = positive_float("outer", outer)
    if not 0 <= inner < r_o:
        raise ParameterRangeError(f"inner must lie in [0, outer) = [0, {r_o}), got {shown(inner)}")
    circle, knots_v = _unit_arc(0.0, 2 * math.pi, p)
    t, knots_u = _segment(p)
    radii = inner + (r_o - inner) * t
    rows = np.zeros((p + 1, circle.shape[0], 4))
    rows[..., :2] = radii[:, None, None] * circle[None, :, :2]
    rows[..., 3] = circle[None, :, 2]
    return RationalBSplineSurface((p, p), rows, knots_u, knots_v)


def _extruded(surface: RationalBSplineSurface, height: float) -> RationalBSplineVolume:
    p = max(surface.degrees)
    t, knots_w = _segment(p)
    base = surface.homogeneous
    rows = np.repeat(base[:, :, None, :], p + 1, axis=2).copy()
    rows[..., 2] += height * t[None, None, :] * base[:, :, None, 3]
    return RationalBSplineVolume((*surface.degrees, p), rows, *surface.knots, knots_w)


def cylinder(radius: float, height: float, degree: int = 2) -> RationalBSplineVolume:
    """The solid cylinder of ``radius`` and ``height`` on the z axis from z = 0: u radial, v angular, w axial."""
    return _extruded(annulus(0.0, radius, degree), positive_float("height", height))


def tube(inner: float, outer: float, height: float, degree: int = 2) -> RationalBSplineVolume:
    """The thick-walled tube between radii ``inner > 0`` and ``outer``, of ``height``: no degenerate side."""
    positive_float("inner", inner)
    return _extruded(annulus(inner, outer, degree), positive_float("height", height))


def _revolved(profile: np.ndarray, knots_u: np.ndarray, knots_v: np.ndarray, degree: int) -> RationalBSplineVolume:
    """Rows ``(rho~, z~, w)`` of a surface in the (rho, z) half-plane, revolved a whole turn about z; the directions
    ordered (profile u, around z, profile v) so that the Jacobian is positive (``e_rho x e_z = -e_phi``)."""
    circle, knots_w = _unit_arc(0.0, 2 * math.pi, degree)
    rows = np.empty(profile.shape[:2] + (circle.shape[0], 4))
    rows[..., 0] = profile[:, :, None, 0] * circle[None, None, :, 0]
    rows[..., 1] = profile[:, :, None, 0] * circle[None, None, :, 1]
    rows[..., 2] = profile[:, :, None, 1] * circle[None, None, :, 2]
    rows[..., 3] = profile[:, :, None, 2] * circle[None, None, :, 2]
    return RationalBSplineVolume((degree, degree, degree), rows.transpose(0, 2, 1, 3), knots_u, knots_w, knots_v)


def torus(major_radius: float, minor_radius: float, degree: int = 2) -> RationalBSplineVolume:
    """The solid torus about the z axis: u from the tube's core to its surface, v around the axis, w around the tube
    (from its outside, upwards).  ``minor_radius < major_radius``."""
    p = _degree(degree)
    big, small = positive_float("major_radius", major_radius), positive_float("minor_radius", minor_radius)
    if not small < big:
        raise ParameterRangeError(f"minor_radius must be < major_radius = {big}, got {small}")
    disc = annulus(0.0, small, p).homogeneous  # (rho - R, z) = disc point
    profile = np.stack([disc[..., 0] + big * disc[..., 3], disc[..., 1], disc[..., 3]], axis=-1)
    return _revolved(profile, *annulus(0.0, small, p).knots, p)


def ball(radius: float, degree: int = 2) -> RationalBSplineVolume:
    """The solid ball about the origin: u from the centre out, v around the z axis, w from the south pole to the north."""
    p = _degree(degree)
    r = positive_float("radius", radius)
    half, knots_v = _unit_arc(-math.pi / 2, math.pi / 2, p)
    t, knots_u = _segment(p)
    profile = np.empty((p + 1, half.shape[0], 3))
    profile[..., :2] = (r * t)[:, None, None] * half[None, :, :2]
    profile[..., 2] = half[None, :, 2]
    return _revolved(profile, knots_u, knots_v, p)
