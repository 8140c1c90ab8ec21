"""B-spline and swept faces that are exactly a plane, cylinder, cone, sphere or torus, and the native surface for each.

OpenCascade's ``GeomConvert_SurfToAnaSurf`` proposes the surface; rbcad accepts it only within ``tol`` x the face's
size (the largest side of its bounding box, model units) measured by its own samples, in the face's own parameters,
turned where its normal points the other way; :func:`analytic_surface` is also what ``rbcad check`` reports.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
from OCP.BRep import BRep_Tool
from OCP.BRepTools import BRepTools
from OCP.Geom import (
    Geom_BSplineSurface,
    Geom_ConicalSurface,
    Geom_CylindricalSurface,
    Geom_ElementarySurface,
    Geom_Plane,
    Geom_SphericalSurface,
    Geom_SweptSurface,
    Geom_ToroidalSurface,
)
from OCP.GeomAPI import GeomAPI_ProjectPointOnSurf
from OCP.GeomConvert import GeomConvert_SurfToAnaSurf
from OCP.gp import gp_Ax3, gp_Dir, gp_Pnt, gp_Vec
from OCP.TopAbs import TopAbs_EDGE
from OCP.TopExp import TopExp_Explorer

from rbcad.analysis.surface_fit import SurfaceFit, distances, fit_surface, sphere_guess
from rbcad.occ._compat import (
    topods_edge,
)
from rbcad.occ.convert.census import surface_kind
from rbcad.occ.measure import box_size

_SAMPLES_PER_SPAN = 4
__all__ = ["analytic_surface", "surface_replacement", "has_degenerate_edge", "is_singular", "is_elementary_face"]

_SURFACE_GRID = 9


def _plane_of_poles(surface: Any, allowed: float) -> Any:
    """The ``Geom_Plane`` through the poles of a B-spline surface when they all lie within ``allowed`` of one plane
    (then so does the surface: it is in their convex hull), else None."""

    poles = np.array([surface.Pole(i, j).Coord() for i in range(1, surface.NbUPoles() + 1) for j in range(1, surface.NbVPoles() + 1)])
    centre = poles.mean(axis=0)
    _, singular, vt = np.linalg.svd(poles - centre, full_matrices=False)
    if len(singular) < 3 or singular[1] <= 0:
        return None
    normal = vt[2]
    if float(np.max(np.abs((poles - centre) @ normal))) > allowed:
        return None
    return Geom_Plane(gp_Pnt(*centre), gp_Dir(*normal))


#: OpenCascade's own fit is asked within this share of the surface's size, as a first guess for rbcad's
_GUESS_TOLERANCE = 1e-4


_MAX_SAMPLES = 48


def analytic_surface(surface: Any, allowed: float, bounds: tuple[float, float, float, float] | None = None) -> Any:
    """The plane, cylinder, cone, sphere or torus a B-spline ``surface`` is within ``allowed`` (model units) of, or None.

    Planes by their coplanar poles first (``GeomConvert_SurfToAnaSurf`` misses elevated planes, docs/opencascade.md
    §24).  Then ``GeomConvert_SurfToAnaSurf.ConvertToAnalytical(allowed)``; where it finds none (it misses surfaces
    within ``allowed``, docs/opencascade.md §31), the best-fitting cylinder, cone, sphere or torus
    (:func:`rbcad.analysis.surface_fit.fit_surface`, geometric least squares on points of the surface over
    ``bounds``, its whole domain when None) from first guesses by the same call within 1e-4 of the surface's size,
    unbounded and bounded to ``bounds``, and the algebraic sphere of the points: the first fit within ``allowed`` of
    every point, in its guess's frame (its handedness kept).  Shared with ``rbcad check``.
    """

    found = _plane_of_poles(surface, allowed) if isinstance(surface, Geom_BSplineSurface) else None
    if found is not None:
        return found
    strict = GeomConvert_SurfToAnaSurf(surface).ConvertToAnalytical(allowed)
    box = bounds if bounds is not None else surface.Bounds()
    if strict is not None or not all(math.isfinite(b) for b in box):
        return strict
    points = _surface_samples(surface, box)
    loose = _GUESS_TOLERANCE * max(float(np.max(np.ptp(points, axis=0))), allowed)
    guesses = [GeomConvert_SurfToAnaSurf(surface).ConvertToAnalytical(loose)]
    guesses.append(GeomConvert_SurfToAnaSurf(surface).ConvertToAnalytical(loose, *box))
    frames = [(fit, guess) for guess in guesses if (fit := _as_fit(guess)) is not None]
    frames.append((sphere_guess(points), next((g for _, g in frames), None)))
    for guess, like in frames:
        fit = fit_surface(points, guess)
        if fit.deviation <= allowed:
            try:
                return _as_geom(fit, like)
            except Exception:  # OpenCascade refuses the fit (a cone's radius below 0): the next guess
                continue
    return None


def _surface_samples(surface: Any, bounds: tuple[float, float, float, float]) -> np.ndarray:
    """Points of ``surface`` on a grid over ``bounds``: 4 inside each knot span of a B-spline (at most 48 a direction),
    else 24 a direction."""

    u0, u1, v0, v1 = bounds
    if isinstance(surface, Geom_BSplineSurface):
        uk = [surface.UKnot(i) for i in range(1, surface.NbUKnots() + 1)]
        vk = [surface.VKnot(i) for i in range(1, surface.NbVKnots() + 1)]
        us, vs = _span_samples(uk, u0, u1), _span_samples(vk, v0, v1)
    else:
        us, vs = np.linspace(u0, u1, 24), np.linspace(v0, v1, 24)
    return np.array([surface.Value(float(u), float(v)).Coord() for u in us for v in vs])


def _span_samples(knots: list[float], low: float, high: float) -> np.ndarray:
    """Parameters inside each knot span within ``[low, high]`` and the ends (at most ``_MAX_SAMPLES``)."""
    breaks = np.unique(np.clip(np.r_[low, knots, high], low, high))
    inner = (np.arange(1, _SAMPLES_PER_SPAN + 1) / (_SAMPLES_PER_SPAN + 1))[None, :]
    values = np.unique(np.r_[breaks, (breaks[:-1, None] + np.diff(breaks)[:, None] * inner).ravel()])
    if len(values) > _MAX_SAMPLES:
        values = np.unique(np.r_[low, np.quantile(values, np.linspace(0, 1, _MAX_SAMPLES)), high])
    return values


def _as_fit(analytic: Any) -> Any:
    """An OpenCascade sphere, cylinder, cone or torus as a :class:`~rbcad.analysis.surface_fit.SurfaceFit` (else None)."""

    if not isinstance(analytic, (Geom_ConicalSurface, Geom_CylindricalSurface, Geom_SphericalSurface, Geom_ToroidalSurface)):
        return None
    frame = analytic.Position()
    origin, axis = np.array(frame.Location().Coord()), np.array(frame.Direction().Coord())
    if isinstance(analytic, Geom_SphericalSurface):
        return SurfaceFit("sphere", origin, axis, analytic.Radius())
    if isinstance(analytic, Geom_CylindricalSurface):
        return SurfaceFit("cylinder", origin, axis, analytic.Radius())
    if isinstance(analytic, Geom_ConicalSurface):
        return SurfaceFit("cone", origin, axis, analytic.RefRadius(), angle=analytic.SemiAngle())
    return SurfaceFit("torus", origin, axis, analytic.MinorRadius(), major=analytic.MajorRadius())


def _as_geom(fit: Any, like: Any) -> Any:
    """The OpenCascade surface of ``fit``, in the frame of the surface ``like`` (its x direction turned square to the
    fitted axis, its handedness kept; any frame when None)."""

    axis = np.asarray(fit.axis, dtype=float)
    hint = np.array(like.Position().XDirection().Coord()) if like is not None else np.eye(3)[int(np.argmin(np.abs(axis)))]
    xdir = hint - (hint @ axis) * axis
    if np.linalg.norm(xdir) < 1e-6:
        xdir = np.eye(3)[int(np.argmin(np.abs(axis)))] - axis * axis[int(np.argmin(np.abs(axis)))]
    frame = gp_Ax3(gp_Pnt(*fit.origin), gp_Dir(*axis), gp_Dir(*xdir))
    if like is not None and not like.Position().Direct():
        frame.YReverse()
    if fit.kind == "sphere":
        return Geom_SphericalSurface(frame, fit.radius)
    if fit.kind == "cylinder":
        return Geom_CylindricalSurface(frame, fit.radius)
    if fit.kind == "cone":
        return Geom_ConicalSurface(frame, fit.angle, fit.radius)
    return Geom_ToroidalSurface(frame, fit.major, fit.radius)


def surface_replacement(face: Any, tol: float) -> tuple[Any, float] | None:
    """``(analytic Geom_Surface with the face's normal, displacement)`` for a B-spline face, else None."""

    surface = BRep_Tool.Surface_s(face)
    if not isinstance(surface, (Geom_BSplineSurface, Geom_SweptSurface)):
        return None
    allowed = tol * max(box_size(face), 1e-300)
    analytic = analytic_surface(surface, allowed, tuple(float(b) for b in BRepTools.UVBounds_s(face)))  # type: ignore[arg-type]
    if analytic is None or not isinstance(analytic, Geom_ElementarySurface):
        return None
    u0, u1, v0, v1 = BRepTools.UVBounds_s(face)
    analytic = _in_own_parameters(analytic, surface, (u0, u1, v0, v1), allowed)
    displacement = 0.0
    point, du, dv = gp_Pnt(), gp_Vec(), gp_Vec()
    agree = 0.0
    for u in np.linspace(u0, u1, _SURFACE_GRID):
        for v in np.linspace(v0, v1, _SURFACE_GRID):
            surface.D1(float(u), float(v), point, du, dv)
            projector = GeomAPI_ProjectPointOnSurf(point, analytic)
            if projector.NbPoints() == 0:  # a spindle torus near its axis (trj5_s1-in-214.stp): rbcad's own distance
                fit = _as_fit(analytic)
                if fit is None:
                    return None
                displacement = max(displacement, float(abs(distances(fit, np.array([point.Coord()]))[0])))
                continue
            displacement = max(displacement, float(projector.LowerDistance()))
            normal = du.Crossed(dv)
            if normal.Magnitude() > 0:
                a, b = projector.LowerDistanceParameters()
                other_point, other_du, other_dv = gp_Pnt(), gp_Vec(), gp_Vec()
                analytic.D1(a, b, other_point, other_du, other_dv)
                agree += (
                    normal.Normalized().Dot(other_du.Crossed(other_dv).Normalized()) if other_du.Crossed(other_dv).Magnitude() > 0 else 0
                )
    if displacement > allowed or agree == 0:
        return None
    if agree < 0:  # the analytic surface's normal points the other way: the face would turn inside out
        analytic = _turned(analytic)
    return analytic, displacement


def _in_own_parameters(analytic: Any, surface: Any, bounds: tuple[float, float, float, float], allowed: float) -> Any:
    r"""A plane found for ``surface`` in the frame of ``surface``'s own parameters where these are a plane's,
    :math:`S(u, v) = O + u\,X + v\,Y` with :math:`X, Y` orthonormal (within ``allowed`` over ``bounds``); else
    ``analytic`` as it is.

    A face's pcurves then stay what they were: rbcad's NURBS copy of a plane keeps the plane's parameters, so the
    round trip gives the file's plane back.  In another frame, a wire that does not close in (u, v) — a KiCad switch
    (Copal_CS-4-13Nx.stp) has a 4.2e-7 mm gap — has an area that depends on where (u, v) start (there: 1.5e-7 of the
    face's area).
    """

    if not isinstance(analytic, Geom_Plane):
        return analytic
    u0, u1, v0, v1 = bounds
    middle, du, dv = gp_Pnt(), gp_Vec(), gp_Vec()
    uc, vc = 0.5 * (u0 + u1), 0.5 * (v0 + v1)
    surface.D1(uc, vc, middle, du, dv)
    x, y, centre = np.array(du.Coord()), np.array(dv.Coord()), np.array(middle.Coord())
    if abs(np.linalg.norm(x) - 1) > 1e-12 or abs(np.linalg.norm(y) - 1) > 1e-12 or abs(x @ y) > 1e-12:
        return analytic
    for u in np.linspace(u0, u1, _SURFACE_GRID):
        for v in np.linspace(v0, v1, _SURFACE_GRID):
            if np.linalg.norm(np.array(surface.Value(float(u), float(v)).Coord()) - centre - (u - uc) * x - (v - vc) * y) > allowed:
                return analytic
    origin = centre - uc * x - vc * y
    return Geom_Plane(gp_Ax3(gp_Pnt(*origin), gp_Dir(*np.cross(x, y)), gp_Dir(*x)))


def _turned(surface: Any) -> Any:
    """``surface`` with its normal turned: a plane in the right-handed frame of its x direction and the opposite
    normal (STEP's axis placement holds right-handed frames only: a left-handed plane is written turned, docs
    §36); any other surface by reversing u, a left-handed frame, which OpenCascade measures right and rbcad's STEP
    writers write right-handed with the face reversed (:mod:`rbcad.occ.stephandedness`)."""

    if isinstance(surface, Geom_Plane):
        frame = surface.Position()
        x, y = np.array(frame.XDirection().Coord()), np.array(frame.YDirection().Coord())
        return Geom_Plane(gp_Ax3(frame.Location(), gp_Dir(*(-np.cross(x, y))), frame.XDirection()))
    return surface.UReversed()


def has_degenerate_edge(face: Any) -> bool:

    explorer = TopExp_Explorer(face, TopAbs_EDGE)
    while explorer.More():
        if BRep_Tool.Degenerated_s(topods_edge(explorer.Current())):
            return True
        explorer.Next()
    return False


def is_singular(surface: Any) -> bool:
    """A sphere or a cone: surfaces with poles or an apex, where a face may have a degenerate edge."""

    return isinstance(surface, (Geom_SphericalSurface, Geom_ConicalSurface))


def is_elementary_face(face: Any) -> bool:
    return surface_kind(face) in ("plane", "cylinder", "cone", "sphere", "torus")
