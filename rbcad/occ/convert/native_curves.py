"""B-spline edges that are exactly a circle, an ellipse or a line, and the native curve for each.

A circle must pass :func:`rbcad.analysis.recognize.classify_circle` (sampled fit and Bernstein certificate, relative
``tol``), an ellipse :func:`rbcad.analysis.conics.classify_conic`, a line have collinear poles within ``tol`` of its
length; an edge between a plane and a coaxial surface of revolution takes the circle they meet in when it lies within
its own tolerance of it.  Each :class:`Replacement` starts at the edge's first vertex and turns its way, with the
largest sampled displacement (model units).
"""

from __future__ import annotations

import math
from typing import Any, NamedTuple

import numpy as np
from OCP.BRep import BRep_Tool
from OCP.Geom import (
    Geom_BSplineCurve,
    Geom_Circle,
    Geom_ConicalSurface,
    Geom_CylindricalSurface,
    Geom_Ellipse,
    Geom_Line,
    Geom_Plane,
    Geom_SphericalSurface,
    Geom_ToroidalSurface,
)
from OCP.gp import gp_Ax2, gp_Dir, gp_Pnt
from OCP.TopExp import TopExp

from rbcad.analysis.conics import classify_conic
from rbcad.analysis.recognize import classify_circle
from rbcad.occ.convert.tolerances import MAX_TOLERANCE
from rbcad.occ.curves import spline_of_edge
from rbcad.occ.shapes import basis_surface

#: Parameter steps per Bézier span where a curve is sampled to orient its replacement (where it starts, which way it
#: turns, whether it closes) and to test a line's or an ellipse's monotone run: the exactness itself is decided by
#: :func:`rbcad.analysis.recognize.classify_circle` and the conic fit, not by these samples.
_SAMPLES_PER_SPAN = 4
__all__ = ["Replacement", "intersection_circle", "curve_replacement"]


class Replacement(NamedTuple):
    """A native curve for an edge: the curve, the edge's new parameter range on it, and the largest sampled distance
    from the old curve to it (model units)."""

    curve: Any
    first: float
    last: float
    displacement: float


def _samples(spline: Any) -> np.ndarray:
    u = np.unique(np.concatenate([np.linspace(float(a), float(b), _SAMPLES_PER_SPAN + 1) for a, b in spline.bezier_intervals()]))
    return np.asarray(spline(u), dtype=float)


def _circle_along(points: np.ndarray, center: np.ndarray, normal: np.ndarray, radius: float, closed: bool) -> Replacement | None:
    """The ``Geom_Circle`` (range from 0) of the circle (``center``, ``normal``, ``radius``) run along the
    sampled curve ``points``: it starts at the curve's start (its x axis points there, so parameter 0 is the first
    vertex) and turns the way the curve does; ``closed`` gives it the whole turn.  None when the curve does not turn
    monotonically about the normal (not a simple arc).  The displacement is the largest sampled distance to the circle."""

    start = points[0]
    x_axis = (start - center) - ((start - center) @ normal) * normal
    norm = float(np.linalg.norm(x_axis))
    if not norm > 0:
        return None
    x_axis /= norm
    rel = points - center
    height = rel @ normal
    planar = np.linalg.norm(rel - np.outer(height, normal), axis=1)
    displacement = float(np.max(np.hypot(planar - radius, height)))
    angles = np.unwrap(np.arctan2(rel @ np.cross(normal, x_axis), rel @ x_axis))
    if angles[-1] < angles[0]:
        normal = -normal
        angles = -angles
    if np.any(np.diff(angles) <= 0):  # not monotone about the normal: not a simple arc
        return None
    last = 2 * math.pi if closed else float(angles[-1])
    if not 0 < last <= 2 * math.pi * (1 + 1e-12):
        return None
    circle = Geom_Circle(gp_Ax2(gp_Pnt(*center), gp_Dir(*normal), gp_Dir(*x_axis)), radius)
    return Replacement(circle, 0.0, min(last, 2 * math.pi), displacement)


def _native_circle(spline: Any, tol: float) -> Replacement | None:
    """The ``Geom_Circle`` of an exact circle (:func:`rbcad.analysis.recognize.classify_circle`), else None."""
    fit = classify_circle(spline, tol)
    if fit.status != "exact" or fit.radius is None or fit.center is None or fit.normal is None:
        return None
    points = _samples(spline)
    radius = float(fit.radius)
    closed = float(np.linalg.norm(points[-1] - points[0])) <= max(tol * radius, 1e-12)
    return _circle_along(points, np.array(fit.center), np.array(fit.normal), radius, closed)


def intersection_circle(edge: Any, surfaces: list[Any], tol: float) -> Replacement | None:
    r"""The ``Geom_Circle`` of a B-spline edge between a plane and a cylinder, cone, sphere
    or torus whose axis is normal to it, where the edge's curve lies within the edge's own tolerance of the circle
    the two surfaces meet in; else None.

    A B-rep edge is wherever its faces meet, within its tolerance; its 3-D curve is one approximation of that.  When
    the faces are analytic and meet in a circle, the circle is the exact edge.  The plane :math:`n \cdot x = d`
    meets a surface of revolution about the axis :math:`(o, a)`, :math:`a \parallel n`, at the height
    :math:`h = (d - n \cdot o) / (n \cdot a)` along it, in the circle about :math:`o + h a` of radius :math:`r`
    (cylinder), :math:`r_0 + h \tan\alpha` (cone), :math:`\sqrt{R^2 - h^2}` (sphere) or
    :math:`R \pm \sqrt{r^2 - h^2}` (torus: the one nearer the curve).  as1-oc-214.stp's 28 polynomial near-circle
    arcs (5.2e-6 of their radius off, within their 2.6e-5 mm tolerance) become the circles their plane and native
    cylinder meet in, so the faces close up exactly.
    """
    met = _plane_and_revolutions(surfaces, tol)
    spline = spline_of_edge(edge) if met is not None else None
    if met is None or spline is None:
        return None
    normal, origin, turned = met
    points = _samples(spline)
    found: list[tuple[np.ndarray, float]] = []
    for surface in turned:
        circle = _circle_in_plane(surface, normal, origin, points, tol)
        if circle is None:
            return None
        found.append(circle)
    at, radius = found[0]
    if not radius > 0 or any(np.linalg.norm(c - at) > tol * radius or abs(r - radius) > tol * radius for c, r in found[1:]):
        return None
    # the curve is within the edge's tolerance of the plane (height) and of the other surface (radially): then the
    # faces meet where the edge is, and the circle is the edge (at most sqrt(2) x the tolerance from the old curve).
    # 5 % over the tolerance is let through: a file sets it from BRepCheck's 23 samples, and between them the curve
    # strays a little farther (as1's two half-circles of radius 7.5: 2.856e-5 mm at 32 samples per span, tolerance 2.826e-5)
    rel = points - at
    height = np.abs(rel @ normal)
    radial = np.abs(np.linalg.norm(rel - np.outer(rel @ normal, normal), axis=1) - radius)
    allowed = min(1.05 * BRep_Tool.Tolerance_s(edge), MAX_TOLERANCE * radius)
    if float(np.max(height)) > allowed or float(np.max(radial)) > allowed:
        return None
    first_vertex, last_vertex = TopExp.FirstVertex_s(edge), TopExp.LastVertex_s(edge)
    return _circle_along(points, at, normal, radius, bool(first_vertex.IsSame(last_vertex)))


def _plane_and_revolutions(surfaces: list[Any], tol: float) -> tuple[np.ndarray, np.ndarray, list[Any]] | None:
    """``(normal, a point of the plane, the cylinders, cones, spheres and tori)`` of an edge's faces that are one
    plane (coplanar faces on both sides) and surfaces of revolution; None for any other faces."""
    surfaces = [basis_surface(s) for s in surfaces]  # a trimmed surface's position is its basis's (11752.stp)
    planes = [s for s in surfaces if isinstance(s, Geom_Plane)]
    turned = [s for s in surfaces if not isinstance(s, Geom_Plane)]
    if not all(isinstance(s, (Geom_CylindricalSurface, Geom_ConicalSurface, Geom_SphericalSurface, Geom_ToroidalSurface)) for s in turned):
        return None
    if not planes or not turned:
        return None
    normal = np.array(planes[0].Position().Direction().Coord())
    origin = np.array(planes[0].Location().Coord())
    for other in planes[1:]:  # coplanar faces on both sides
        if abs(abs(float(normal @ np.array(other.Position().Direction().Coord()))) - 1) > tol:
            return None
    return normal, origin, turned


def _circle_in_plane(
    surface: Any, normal: np.ndarray, origin: np.ndarray, points: np.ndarray, tol: float
) -> tuple[np.ndarray, float] | None:
    """``(centre, radius)`` of the circle in which the plane through ``origin`` with ``normal`` meets ``surface``
    (its axis along the normal; of a torus's two, the one nearer ``points``); None when the axis is not."""
    axis = np.array(surface.Position().Direction().Coord())
    centre = np.array(surface.Position().Location().Coord())
    if not isinstance(surface, Geom_SphericalSurface) and float(np.linalg.norm(np.cross(axis, normal))) > tol:
        return None
    if isinstance(surface, Geom_SphericalSurface):
        axis = normal
    height = float((origin - centre) @ normal) / float(axis @ normal)
    at = centre + height * axis
    if isinstance(surface, Geom_CylindricalSurface):
        radii = [surface.Radius()]
    elif isinstance(surface, Geom_ConicalSurface):
        radii = [surface.RefRadius() + height * math.tan(surface.SemiAngle())]
    elif isinstance(surface, Geom_SphericalSurface):
        radii = [math.sqrt(max(surface.Radius() ** 2 - height**2, 0.0))]
    elif isinstance(surface, Geom_ToroidalSurface):
        half = math.sqrt(max(surface.MinorRadius() ** 2 - height**2, 0.0))
        radii = [surface.MajorRadius() + half, surface.MajorRadius() - half]
    else:
        return None
    spread = np.linalg.norm((points - at) - np.outer((points - at) @ normal, normal), axis=1)
    return at, min(radii, key=lambda r: float(np.max(np.abs(spread - r))))


def _native_ellipse(spline: Any, tol: float) -> Replacement | None:
    r"""The ``Geom_Ellipse`` of a rational B-spline that :func:`rbcad.analysis.conics.classify_conic` finds an
    ellipse (centre :math:`c`, unit axes :math:`X, Y`, semi-axes :math:`a \ge b`), else None.

    The edge runs over :math:`[\theta_0, \theta_0 + \Delta]` of :math:`E(\theta) = c + a\cos\theta\,X +
    b\sin\theta\,Y`, with :math:`\theta_0 = \operatorname{atan2}(y/b, x/a) \in [0, 2\pi)` at the first vertex and
    the normal :math:`X \times Y` turned so that :math:`\theta` grows along the edge (the same vertices, the same
    direction).  The displacement is the largest sampled :math:`|P - E(\theta(P))|` (an upper bound of the distance).
    """

    fit = classify_conic(spline, tol)
    if fit.kind != "ellipse" or fit.center is None or fit.axes is None or fit.semi_axes is None:
        return None
    center, major, minor = (np.array(v, dtype=float) for v in (fit.center, *fit.axes))
    a, b = (float(v) for v in fit.semi_axes)
    if not a >= b > 0:
        return None
    points = _samples(spline)
    rel = points - center
    angles = np.unwrap(np.arctan2((rel @ minor) / b, (rel @ major) / a))
    if angles[-1] < angles[0]:  # turn the other way about the normal: Y -> -Y
        minor, angles = -minor, -angles
    if np.any(np.diff(angles) <= 0):
        return None
    normal = np.cross(major, minor)
    on = np.outer(a * np.cos(angles), major) + np.outer(b * np.sin(angles), minor)
    displacement = float(np.max(np.linalg.norm(rel - on, axis=1)))
    first = float(angles[0] % (2 * math.pi))
    closed = float(np.linalg.norm(points[-1] - points[0])) <= max(tol * a, 1e-12)
    sweep = 2 * math.pi if closed else float(angles[-1] - angles[0])
    if not 0 < sweep <= 2 * math.pi * (1 + 1e-12):
        return None
    ellipse = Geom_Ellipse(gp_Ax2(gp_Pnt(*center), gp_Dir(*normal), gp_Dir(*major)), a, b)
    return Replacement(ellipse, first, first + min(sweep, 2 * math.pi), displacement)


def _native_line(spline: Any, tol: float) -> Replacement | None:
    """The ``Geom_Line`` (range 0 to the length) of a B-spline on a straight segment, else None."""

    rows = np.asarray(spline.float_homogeneous, dtype=float)
    weights = rows[:, -1]
    if rows.shape[1] != 4 or np.any(weights <= 0):
        return None
    poles = rows[:, :3] / weights[:, None]
    points = _samples(spline)
    start, end = points[0], points[-1]
    length = float(np.linalg.norm(end - start))
    if not length > 0:
        return None
    direction = (end - start) / length
    along = (poles - start) @ direction
    off = float(np.max(np.linalg.norm(poles - start - np.outer(along, direction), axis=1)))
    if off > tol * length or np.any(np.diff(along) < -tol * length):  # poles off the line, or going back
        return None
    rel = points - start
    displacement = float(np.max(np.linalg.norm(rel - np.outer(rel @ direction, direction), axis=1)))
    return Replacement(Geom_Line(gp_Pnt(*start), gp_Dir(*direction)), 0.0, length, displacement)


def curve_replacement(edge: Any, tol: float) -> Replacement | None:

    if BRep_Tool.Degenerated_s(edge):
        return None
    geom = BRep_Tool.Curve_s(edge, 0.0, 0.0)
    if not isinstance(geom, Geom_BSplineCurve):
        return None
    spline = spline_of_edge(edge)
    if spline is None:
        return None
    found = _native_line(spline, tol)
    if found is None:  # a polynomial arc only within a loose tol: the certificate decides
        found = _native_circle(spline, tol)
    if found is None and geom.IsRational():  # no polynomial is an ellipse (classify_conic would say so, slower)
        found = _native_ellipse(spline, tol)
    return found
