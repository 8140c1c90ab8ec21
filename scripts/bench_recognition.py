#!/usr/bin/env python
"""Recognition of circles and analytic surfaces on real STEP files, against an independent best fit.

Issue 22, item 6: the deviation of a circle (and of a plane, cylinder, cone, sphere, torus) is measured from the
best-fitting one, relative to its radius; measured on the corpus against an independent fit, rbcad should have
no misses and no false positives.

What is measured, per STEP file (each file in a child process with a time limit, so no file can hang the run):

**Curves.**  Every distinct (by ``TShape``) non-degenerate edge whose 3-D curve is a ``Geom_BSplineCurve``, over the
edge's range (clamped to a non-periodic curve's domain, as rbcad does):

* *rbcad*: ``rbcad.occ.curves.spline_of_edge`` then ``rbcad.analysis.recognize.classify_circle`` at its default
  tolerance (1e-9): its status and ``max_rel_deviation``.
* *independent*: points evaluated by OpenCascade itself (``Geom_Curve.Value``), at least 240 parameters over the
  range, at least 8 inside every knot span (periodic knots repeated by the period).  Plane by SVD, algebraic
  circle in it, then a geometric least-squares fit of the circle in space (``scipy.optimize.least_squares`` over
  centre, normal and radius; residual the 3-D distance to the circle, out-of-plane part included), then, where
  the result matters (relative deviation between 1e-11 and 1e-6), a minimax refinement by successive linear
  programmes (``scipy.optimize.linprog``).  The deviation is the largest 3-D distance of the points to the circle
  divided by ``min(r, D)``, ``D`` the curve's size (the largest distance between two sample points): an arc of 60
  degrees or more is judged against its radius, a near-straight arc against its size (rbcad's own rule).  A curve
  whose points lie within 1e-9 D of their line, or whose fitted radius exceeds 1e6 D, is *straight* (counted apart, like rbcad which rejects it).
* *OpenCascade*: ``ShapeAnalysis_CanonicalRecognition(edge).IsCircle(1e-9 * min(r, D))`` (the same relative
  tolerance; its tolerance is absolute).

**Surfaces.**  Every distinct face whose surface is a ``Geom_BSplineSurface``, ``Geom_SurfaceOfRevolution`` or
``Geom_SurfaceOfLinearExtrusion`` (what ``to_native`` converts), over its UV bounds (``BRepTools.UVBounds_s``):

* *rbcad*: ``rbcad.occ.convert.native_surfaces.surface_replacement(face, 1e-9)`` (the recognition ``to_native`` runs;
  ``to_native`` may still keep a recognised face for topological reasons: a degenerate edge, recorded apart):
  the kind found (plane/cylinder/cone/sphere/torus or none) and its displacement divided by the face's size.
* *independent*: points evaluated by OpenCascade (``Geom_Surface.Value``) on a grid over the UV bounds (at least 3
  inside every knot span, 16 to 32 a direction), fitted by geometric least squares (``scipy.optimize.least_squares``)
  to each of the five kinds: the plane by SVD; sphere, cylinder, cone and torus from first guesses of
  ``GeomConvert_SurfToAnaSurf`` at loose tolerances and from the principal curvatures (``GeomLProp_SLProps``) and
  normals of the surface (a torus also from each sphere guess, as a torus of major radius 0), the optimisation and the final distance measurement being this script's; a minimax
  refinement by successive linear programmes where it matters.  The relative deviation of each kind is its largest
  distance divided by ``min(size, D)``: ``size`` the radius (sphere, cylinder), the minor radius (torus), the
  smallest radius of the cone over the face's points (so a face near the apex is judged against its own radius
  there), the face's size ``D`` for a plane; ``D`` the largest side of the points' bounding box.
* *OpenCascade*: ``ShapeAnalysis_CanonicalRecognition(face)``'s ``IsPlane``/``IsCylinder``/``IsCone``/``IsSphere``
  (no torus there) at the same tolerance as rbcad's (1e-9 x the face's size, absolute).

**Truth rule.**  An entity is *true* (a circle; the first kind of plane, sphere, cylinder, cone, torus) when its
independent relative deviation is at most 1e-9; *not* when it exceeds 1e-8 (for every kind); *borderline* in between
(counted apart).  A *hit* is a true entity that rbcad finds exact (for a surface: of the true kind, or of a kind whose
own independent deviation is within 1e-9); a *miss* is a true entity rbcad does not find exact; a *false positive*
is an entity rbcad finds exact whose independent deviation (of the kind rbcad found) exceeds 1e-8.

Usage: ``scripts/bench_recognition.py [--corpus DIR] [--results FILE] [--table FILE] [--limit N]``.  The results
file holds one JSON line per curve and surface and one per file; files already in it are skipped (resumable).
"""

from __future__ import annotations

import argparse
import json
import math
import os
import subprocess
import sys
import time
import warnings
from pathlib import Path
from typing import Any

import numpy as np
from scipy.optimize import least_squares, linprog
from scipy.spatial.distance import pdist

TRUE_TOL = 1e-9
NOT_TOL = 1e-8
FILE_TIMEOUT = 120.0
CURVE_MIN_SAMPLES = 240
CURVE_MAX_SAMPLES = 4000
GRID_MIN, GRID_MAX = 16, 32
MINIMAX_RANGE = (1e-11, 1e-6)
KINDS = ("plane", "sphere", "cylinder", "cone", "torus")


# ---------------------------------------------------------------- geometry helpers


def _frame(d: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Two unit vectors square to the unit vector ``d`` and to each other."""
    helper = np.eye(3)[int(np.argmin(np.abs(d)))]
    e1 = np.cross(d, helper)
    e1 /= np.linalg.norm(e1)
    return e1, np.cross(d, e1)


def _size(points: np.ndarray) -> float:
    """The largest distance between two points (exact on at most 800 of them, evenly picked)."""
    pick = points if len(points) <= 800 else points[np.linspace(0, len(points) - 1, 800).astype(int)]
    return float(np.max(pdist(pick))) if len(pick) > 1 else 0.0


def _jacobian(fun: Any, x: np.ndarray, step: float = 1e-6) -> np.ndarray:
    columns = []
    for k in range(len(x)):
        e = np.zeros_like(x)
        e[k] = step
        columns.append((fun(x + e) - fun(x - e)) / (2 * step))
    return np.column_stack(columns)


def _minimax(fun: Any, x: np.ndarray, one_sided: bool, iterations: int = 12) -> tuple[np.ndarray, float]:
    """Lower ``max |fun(x)|`` (``max fun(x)`` when ``one_sided``: distances) by successive linear programmes with a
    trust region.  Returns the best ``x`` and its largest residual."""

    def worst(y: np.ndarray) -> float:
        r = fun(y)
        return float(np.max(r) if one_sided else np.max(np.abs(r)))

    best = worst(x)
    radius = 1e-4
    n = len(x)
    for _ in range(iterations):
        r = fun(x)
        jac = _jacobian(fun, x)
        ones = -np.ones((len(r), 1))
        if one_sided:
            a_ub, b_ub = np.hstack([jac, ones]), -r
        else:
            a_ub = np.vstack([np.hstack([jac, ones]), np.hstack([-jac, ones])])
            b_ub = np.r_[-r, r]
        bounds = [(-radius, radius)] * n + [(0, None)]
        c = np.r_[np.zeros(n), 1.0]
        try:
            res = linprog(c, A_ub=a_ub, b_ub=b_ub, bounds=bounds, method="highs")
        except Exception:
            break
        if res.status != 0:
            break
        trial = x + res.x[:n]
        now = worst(trial)
        if now < best:
            gain = best - now
            x, best = trial, now
            if gain < 1e-3 * best:
                break
            radius = min(radius * 2, 1e-1)
        else:
            radius /= 8
            if radius < 1e-14:
                break
    return x, best


# ---------------------------------------------------------------- circle fit


def _circle_params(points: np.ndarray) -> dict[str, Any]:
    """Independent best circle through ``points`` (3-D): least squares, then minimax where it matters."""
    centroid = points.mean(axis=0)
    scale = float(np.max(np.linalg.norm(points - centroid, axis=1)))
    size = _size(points)
    if not (np.isfinite(scale) and scale > 0):
        return {"deviation": math.inf, "radius": None, "size": size, "straight": False}
    p = (points - centroid) / scale
    _, _, vt = np.linalg.svd(p, full_matrices=False)
    e1, e2, n0 = vt[0], vt[1], vt[2]
    line = float(np.max(np.linalg.norm(p - np.outer(p @ e1, e1), axis=1))) * scale / size
    if line <= TRUE_TOL:  # a straight segment: no circle (any huge radius fits it)
        return {"deviation": math.inf, "line_deviation": line, "radius": None, "size": size, "straight": True}
    local = p @ np.c_[e1, e2]
    m = np.c_[2 * local, np.ones(len(local))]
    (a, b, c), *_ = np.linalg.lstsq(m, (local**2).sum(axis=1), rcond=None)
    r2 = c + a * a + b * b
    if not r2 > 0 or math.sqrt(r2) > 1e6 * size / scale:
        return {"deviation": math.inf, "radius": math.sqrt(r2) * scale if r2 > 0 else None, "size": size, "straight": True}

    def unpack(x: np.ndarray) -> tuple[np.ndarray, np.ndarray, float]:
        centre = x[0] * e1 + x[1] * e2 + x[2] * n0
        normal = n0 + x[3] * e1 + x[4] * e2
        return centre, normal / np.linalg.norm(normal), x[5]

    def dist(x: np.ndarray) -> np.ndarray:
        centre, normal, radius = unpack(x)
        rel = p - centre
        h = rel @ normal
        rho = np.linalg.norm(rel - np.outer(h, normal), axis=1)
        return np.hypot(rho - radius, h)

    def signed(x: np.ndarray) -> np.ndarray:  # smooth residuals for least squares: in-plane and out-of-plane
        centre, normal, radius = unpack(x)
        rel = p - centre
        h = rel @ normal
        rho = np.linalg.norm(rel - np.outer(h, normal), axis=1)
        return np.r_[rho - radius, h]

    x0 = np.array([a, b, 0.0, 0.0, 0.0, math.sqrt(r2)])
    with warnings.catch_warnings():
        warnings.simplefilter("ignore")
        fit = least_squares(signed, x0, method="lm", xtol=1e-15, ftol=1e-15, gtol=1e-15, max_nfev=150)
    x = fit.x if np.max(dist(fit.x)) <= np.max(dist(x0)) else x0
    _, _, radius = unpack(x)
    lsq = float(np.max(dist(x)))
    judge = min(abs(radius), size / scale)
    rel_lsq = lsq / judge
    rel = rel_lsq
    if MINIMAX_RANGE[0] <= rel_lsq <= MINIMAX_RANGE[1]:
        x2, mm = _minimax(dist, x.copy(), one_sided=True)
        _, _, r_mm = unpack(x2)
        rel_mm = mm / min(abs(r_mm), size / scale)
        if rel_mm < rel:
            rel, radius = rel_mm, r_mm
    out = {"deviation": float(rel), "lsq_deviation": float(rel_lsq), "radius": float(abs(radius) * scale), "size": size}
    out["straight"] = bool(abs(radius) * scale > 1e6 * size)
    return out


def _curve_params(curve: Any, first: float, last: float) -> np.ndarray:
    knots = [curve.Knot(i) for i in range(1, curve.NbKnots() + 1)]
    if curve.IsPeriodic():
        period = knots[-1] - knots[0]
        shifts = range(math.floor((first - knots[0]) / period) - 1, math.ceil((last - knots[0]) / period) + 2)
        knots = [k + s * period for s in shifts for k in knots]
    breaks = np.unique(np.r_[first, [k for k in knots if first < k < last], last])
    spans = len(breaks) - 1
    per = max(8, math.ceil(CURVE_MIN_SAMPLES / spans))
    if per * spans > CURVE_MAX_SAMPLES:
        per = max(8, CURVE_MAX_SAMPLES // spans)
    inner = np.arange(per) / per
    return np.r_[(breaks[:-1, None] + np.diff(breaks)[:, None] * inner[None, :]).ravel(), last]


# ---------------------------------------------------------------- surface fit


def _distance(kind: str, p: np.ndarray, x: np.ndarray, e: tuple[np.ndarray, np.ndarray, np.ndarray]) -> np.ndarray:
    """Signed distances of ``p`` to the surface ``x`` (a perturbation of the frame ``e``: origin, axis, its square)."""
    origin, axis, (f1, f2) = e[0], e[1], e[2]
    if kind == "sphere":
        return np.linalg.norm(p - (origin + x[:3]), axis=1) - x[3]
    d = axis + x[3] * f1 + x[4] * f2
    d = d / np.linalg.norm(d)
    a = origin + x[0] * f1 + x[1] * f2 + x[2] * axis
    rel = p - a
    h = rel @ d
    rho = np.linalg.norm(rel - np.outer(h, d), axis=1)
    if kind == "cylinder":
        return rho - x[5]
    if kind == "cone":
        return (rho - x[5] - h * math.tan(x[6])) * math.cos(x[6])
    return np.hypot(rho - x[5], h) - x[6]  # torus: x[5] major, x[6] minor


def _judge_size(kind: str, p: np.ndarray, x: np.ndarray, e: Any, size: float) -> float:
    if kind == "sphere":
        return min(abs(x[3]), size)
    if kind == "cylinder":
        return min(abs(x[5]), size)
    if kind == "torus":
        return min(abs(x[6]), size)
    d = e[1] + x[3] * e[2][0] + x[4] * e[2][1]
    d = d / np.linalg.norm(d)
    a = e[0] + x[0] * e[2][0] + x[1] * e[2][1] + x[2] * e[1]
    h = (p - a) @ d
    radii = np.abs(x[5] + h * math.tan(x[6]))
    return min(float(np.min(radii)), size)


def _fit_kind(kind: str, p: np.ndarray, guess: dict[str, Any], size: float) -> dict[str, Any] | None:
    """Geometric least squares of ``kind`` from ``guess`` (origin, axis, radius, major, angle) in normalised coordinates."""
    origin = np.asarray(guess["origin"], dtype=float)
    axis = np.asarray(guess.get("axis", (0.0, 0.0, 1.0)), dtype=float)
    if not (np.all(np.isfinite(origin)) and np.all(np.isfinite(axis)) and np.linalg.norm(axis) > 0):
        return None
    axis = axis / np.linalg.norm(axis)
    if kind == "cone":  # the cone's reference point: where the axis passes nearest the points' centre
        t = float((p.mean(axis=0) - origin) @ axis)
        guess = dict(guess, radius=guess["radius"] + t * math.tan(guess["angle"]))
        origin = origin + t * axis
    e = (origin, axis, _frame(axis))
    x0 = {
        "sphere": [0, 0, 0, guess["radius"]],
        "cylinder": [0, 0, 0, 0, 0, guess["radius"]],
        "cone": [0, 0, 0, 0, 0, guess["radius"], guess.get("angle", 0.0)],
        "torus": [0, 0, 0, 0, 0, guess.get("major", 0.0), guess["radius"]],
    }[kind]
    x0 = np.array(x0, dtype=float)
    if not np.all(np.isfinite(x0)):
        return None

    def fun(x: np.ndarray) -> np.ndarray:
        return _distance(kind, p, x, e)

    if kind == "cylinder":
        fix = [2]  # the origin along the axis is redundant
    elif kind == "cone":
        fix = [2]  # moving along the axis is the same as changing the radius
    else:
        fix = []
    free = [k for k in range(len(x0)) if k not in fix]

    def sub(y: np.ndarray) -> np.ndarray:
        x = x0.copy()
        x[free] = y
        return fun(x)

    try:
        with warnings.catch_warnings(), np.errstate(all="ignore"):
            warnings.simplefilter("ignore")
            fit = least_squares(sub, x0[free], method="lm", xtol=1e-15, ftol=1e-15, gtol=1e-15, max_nfev=200)
    except Exception:
        return None
    x = x0.copy()
    x[free] = fit.x
    r = fun(x)
    if not np.all(np.isfinite(r)):
        return None
    lsq = float(np.max(np.abs(r)))
    judge = _judge_size(kind, p, x, e, size)
    if not judge > 0:
        return None
    rel = lsq / judge
    out = {"kind": kind, "lsq": rel}
    if MINIMAX_RANGE[0] <= rel <= MINIMAX_RANGE[1]:
        with np.errstate(all="ignore"):
            y, mm = _minimax(sub, x[free].copy(), one_sided=False)
        x2 = x0.copy()
        x2[free] = y
        judge2 = _judge_size(kind, p, x2, e, size)
        if judge2 > 0 and mm / judge2 < rel:
            rel, x, judge = mm / judge2, x2, judge2
    out["deviation"] = float(rel)
    out["scale"] = float(judge)
    return out


def _occ_guess(analytic: Any) -> tuple[str, dict[str, Any]] | None:
    from OCP.Geom import Geom_ConicalSurface, Geom_CylindricalSurface, Geom_Plane, Geom_SphericalSurface, Geom_ToroidalSurface

    if analytic is None or isinstance(analytic, Geom_Plane):
        return None
    frame = analytic.Position()
    g = {"origin": np.array(frame.Location().Coord()), "axis": np.array(frame.Direction().Coord())}
    if isinstance(analytic, Geom_SphericalSurface):
        return "sphere", dict(g, radius=analytic.Radius())
    if isinstance(analytic, Geom_CylindricalSurface):
        return "cylinder", dict(g, radius=analytic.Radius())
    if isinstance(analytic, Geom_ConicalSurface):
        return "cone", dict(g, radius=analytic.RefRadius(), angle=analytic.SemiAngle())
    if isinstance(analytic, Geom_ToroidalSurface):
        return "torus", dict(g, radius=analytic.MinorRadius(), major=analytic.MajorRadius())
    return None


def _circle_through(points: np.ndarray) -> tuple[np.ndarray, np.ndarray, float] | None:
    """(centre, normal, radius) of the algebraic circle of points that lie near a plane."""
    c = points.mean(axis=0)
    _, _, vt = np.linalg.svd(points - c, full_matrices=False)
    local = (points - c) @ vt[:2].T
    m = np.c_[2 * local, np.ones(len(local))]
    (a, b, k), *_ = np.linalg.lstsq(m, (local**2).sum(axis=1), rcond=None)
    r2 = k + a * a + b * b
    if not r2 > 0:
        return None
    return c + a * vt[0] + b * vt[1], vt[2], math.sqrt(r2)


def _geometric_guesses(p: np.ndarray, sub: np.ndarray, normals: np.ndarray, curv: np.ndarray) -> list[tuple[str, dict[str, Any]]]:
    """Simple guesses from the points ``p``, and from unit normals and principal curvatures (k1, k2) at the points
    ``sub``, in normalised units."""
    guesses: list[tuple[str, dict[str, Any]]] = []
    m = np.c_[2 * p, np.ones(len(p))]
    (a, b, c, k), *_ = np.linalg.lstsq(m, (p**2).sum(axis=1), rcond=None)
    r2 = k + a * a + b * b + c * c
    if r2 > 0:
        guesses.append(("sphere", {"origin": np.array([a, b, c]), "radius": math.sqrt(r2)}))
    good = np.all(np.isfinite(normals), axis=1)
    if good.sum() >= 3:
        _, _, vt = np.linalg.svd(normals[good], full_matrices=False)
        axis = vt[2]  # square to every normal: a cylinder's axis (a cone's roughly)
        circle = _circle_through(p - np.outer(p @ axis, axis))
        if circle is not None:
            centre, _, radius = circle
            guesses.append(("cylinder", {"origin": centre, "axis": axis, "radius": radius}))
            heights = p @ axis
            rho = np.linalg.norm(p - centre - np.outer((p - centre) @ axis, axis), axis=1)
            slope, intercept = np.polyfit(heights - heights.mean(), rho, 1) if np.ptp(heights) > 0 else (0.0, radius)
            guesses.append(
                ("cone", {"origin": centre + heights.mean() * axis, "axis": axis, "radius": intercept, "angle": math.atan(slope)})
            )
    ok = good & np.all(np.isfinite(curv), axis=1)
    if ok.sum() >= 6:  # a torus: one principal curvature constant (the tube's), the tube centres on a circle
        for col in (0, 1):
            kv = curv[ok, col]
            km = float(np.median(kv))
            if km == 0 or np.ptp(kv) > 0.2 * abs(km):
                continue
            centres = sub[ok] - normals[ok] / km
            circle = _circle_through(centres)
            if circle is not None:
                centre, axis, major = circle
                guesses.append(("torus", {"origin": centre, "axis": axis, "radius": abs(1 / km), "major": major}))
    return guesses


def _surface_grid(surface: Any, bounds: tuple[float, float, float, float]) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    from OCP.Geom import Geom_BSplineSurface
    from OCP.GeomLProp import GeomLProp_SLProps
    from OCP.gp import gp_Pnt, gp_Vec

    u0, u1, v0, v1 = bounds

    def params(knots: list[float], lo: float, hi: float) -> np.ndarray:
        breaks = np.unique(np.r_[lo, [k for k in knots if lo < k < hi], hi])
        spans = len(breaks) - 1
        per = max(3, math.ceil(GRID_MIN / spans))
        values = np.r_[(breaks[:-1, None] + np.diff(breaks)[:, None] * (np.arange(per) / per)[None, :]).ravel(), hi]
        if len(values) > GRID_MAX:
            values = np.unique(np.r_[lo, np.quantile(values, np.linspace(0, 1, GRID_MAX)), hi])
        return values

    if isinstance(surface, Geom_BSplineSurface):
        uk = [surface.UKnot(i) for i in range(1, surface.NbUKnots() + 1)]
        vk = [surface.VKnot(i) for i in range(1, surface.NbVKnots() + 1)]
    else:
        uk, vk = [], []
    us, vs = params(uk, u0, u1), params(vk, v0, v1)
    pts = np.array([surface.Value(float(u), float(v)).Coord() for u in us for v in vs])
    # normals and curvatures on a coarse sub-grid (guesses only)
    sub_u, sub_v = np.linspace(u0, u1, 7)[1:-1], np.linspace(v0, v1, 7)[1:-1]
    pn, nn, cc = [], [], []
    point, du, dv = gp_Pnt(), gp_Vec(), gp_Vec()
    for u in sub_u:
        for v in sub_v:
            surface.D1(float(u), float(v), point, du, dv)
            n = np.cross(np.array(du.Coord()), np.array(dv.Coord()))
            norm = np.linalg.norm(n)
            n = n / norm if norm > 0 else np.full(3, np.nan)
            k = (np.nan, np.nan)
            try:
                props = GeomLProp_SLProps(surface, float(u), float(v), 2, 1e-12)
                if props.IsCurvatureDefined():
                    k = (props.MaxCurvature(), props.MinCurvature())
            except Exception:
                pass
            pn.append(point.Coord())
            nn.append(n)
            cc.append(k)
    return pts, np.array(pn), np.array(nn), np.array(cc, dtype=float)


def _surface_truth(surface: Any, bounds: tuple[float, float, float, float]) -> dict[str, Any]:
    from OCP.GeomConvert import GeomConvert_SurfToAnaSurf

    points, sub, normals, curv = _surface_grid(surface, bounds)
    good = np.all(np.isfinite(points), axis=1)
    points = points[good]
    centroid = points.mean(axis=0)
    box = float(np.max(np.ptp(points, axis=0)))
    if not box > 0:
        return {"deviations": {}, "size": box}
    p = (points - centroid) / box
    size = 1.0
    deviations: dict[str, float] = {}
    _, _, vt = np.linalg.svd(p, full_matrices=False)
    deviations["plane"] = float(np.max(np.abs(p @ vt[2]))) / size
    guesses: list[tuple[str, dict[str, Any]]] = []
    for rel_tol in (1e-5, 1e-2):
        for bounded in (False, True):
            try:
                conv = GeomConvert_SurfToAnaSurf(surface)
                found = conv.ConvertToAnalytical(rel_tol * box, *bounds) if bounded else conv.ConvertToAnalytical(rel_tol * box)
            except Exception:
                found = None
            g = _occ_guess(found)
            if g is not None:
                kind, d = g
                d = dict(d, origin=(d["origin"] - centroid) / box, radius=d["radius"] / box)
                if "major" in d:
                    d["major"] /= box
                guesses.append((kind, d))
    guesses += _geometric_guesses(p, (sub - centroid) / box, normals, curv * box)
    # derived guesses: a cylinder is a cone of angle 0; a cone/cylinder guess gives the other
    extra = []
    axes = [d["axis"] for kind, d in guesses if "axis" in d] or [np.array([0.0, 0.0, 1.0])]
    for kind, d in guesses:
        if kind == "cylinder":
            extra.append(("cone", dict(d, angle=0.0)))
        if kind == "sphere":  # a sphere is a torus of major radius 0 (what a revolved arc centred on its axis gives)
            extra += [("torus", dict(d, axis=axis, major=0.0)) for axis in axes[:2]]
    guesses += extra
    tried: set[tuple[str, tuple[float, ...]]] = set()
    for kind, d in guesses:
        key = (kind, tuple(np.round(np.r_[d["origin"], d.get("axis", (0, 0, 0)), d["radius"]], 6)))
        if key in tried:
            continue
        tried.add(key)
        fit = _fit_kind(kind, p, d, size)
        if fit is not None and fit["deviation"] < deviations.get(kind, math.inf):
            deviations[kind] = fit["deviation"]
    return {"deviations": deviations, "size": box, "points": len(points)}


def _truth(deviation: float) -> str:
    if deviation <= TRUE_TOL:
        return "true"
    return "not" if deviation > NOT_TOL else "borderline"


# ---------------------------------------------------------------- one file (child process)


def _read(path: Path) -> Any:
    from OCP.IFSelect import IFSelect_RetDone
    from OCP.STEPControl import STEPControl_Reader

    reader = STEPControl_Reader()
    if reader.ReadFile(str(path)) != IFSelect_RetDone:
        raise RuntimeError("STEPControl_Reader.ReadFile failed")
    reader.TransferRoots()
    return reader.OneShape()


def _kind_name(surface: Any) -> str:
    from OCP.Geom import Geom_ConicalSurface, Geom_CylindricalSurface, Geom_Plane, Geom_SphericalSurface, Geom_ToroidalSurface

    for cls, name in (
        (Geom_Plane, "plane"),
        (Geom_CylindricalSurface, "cylinder"),
        (Geom_ConicalSurface, "cone"),
        (Geom_SphericalSurface, "sphere"),
        (Geom_ToroidalSurface, "torus"),
    ):
        if isinstance(surface, cls):
            return name
    return type(surface).__name__


def _one_file(path: Path, name: str) -> None:
    from OCP.BRep import BRep_Tool
    from OCP.BRepTools import BRepTools
    from OCP.Geom import Geom_BSplineCurve, Geom_BSplineSurface, Geom_SurfaceOfLinearExtrusion, Geom_SurfaceOfRevolution
    from OCP.gp import gp_Circ, gp_Cone, gp_Cylinder, gp_Pln, gp_Sphere
    from OCP.ShapeAnalysis import ShapeAnalysis_CanonicalRecognition
    from OCP.TopAbs import TopAbs_EDGE, TopAbs_FACE

    from rbcad.analysis.recognize import classify_circle
    from rbcad.occ._compat import topods_edge, topods_face
    from rbcad.occ.convert.native_surfaces import has_degenerate_edge, surface_replacement
    from rbcad.occ.curves import spline_of_edge
    from rbcad.occ.measure import box_size
    from rbcad.occ.shapes import distinct

    def emit(record: dict[str, Any]) -> None:
        print(json.dumps(record, default=float), flush=True)

    shape = _read(path)
    edges = [topods_edge(e) for e in distinct(shape, TopAbs_EDGE)]
    faces = [topods_face(f) for f in distinct(shape, TopAbs_FACE)]
    n_curves = n_surfaces = 0
    for index, edge in enumerate(edges):
        if BRep_Tool.Degenerated_s(edge):
            continue
        curve = BRep_Tool.Curve_s(edge, 0.0, 0.0)
        if not isinstance(curve, Geom_BSplineCurve):
            continue
        n_curves += 1
        record: dict[str, Any] = {"file": name, "entity": "curve", "index": index, "degree": curve.Degree(), "rational": curve.IsRational()}
        first, last = BRep_Tool.Range_s(edge)
        if not curve.IsPeriodic():
            first, last = max(first, curve.FirstParameter()), min(last, curve.LastParameter())
        try:
            t = time.perf_counter()
            spline = spline_of_edge(edge)
            fit = classify_circle(spline) if spline is not None else None
            record["rbcad_seconds"] = time.perf_counter() - t
            record["rbcad"] = fit.status if fit is not None else "no_spline"
            record["rbcad_deviation"] = fit.max_rel_deviation if fit is not None else None
            record["rbcad_radius"] = fit.radius if fit is not None else None
        except Exception as exc:
            record["rbcad"] = f"error: {type(exc).__name__}: {exc}"[:200]
        try:
            if not first < last:
                raise ValueError("empty range")
            t = time.perf_counter()
            us = _curve_params(curve, first, last)
            points = np.array([curve.Value(float(u)).Coord() for u in us])
            indep = _circle_params(points)
            record["indep_seconds"] = time.perf_counter() - t
            record.update({f"indep_{k}": v for k, v in indep.items()})
            record["samples"] = len(points)
            dev = indep["deviation"]
            record["truth"] = "straight" if indep.get("straight") else _truth(dev)
            if indep.get("radius") and math.isfinite(dev):
                tol = TRUE_TOL * min(indep["radius"], indep["size"])
                try:
                    record["occ"] = bool(ShapeAnalysis_CanonicalRecognition(edge).IsCircle(tol, gp_Circ()))
                except Exception as exc:
                    record["occ"] = f"error: {type(exc).__name__}"
        except Exception as exc:
            record["truth"] = "error"
            record["indep_error"] = f"{type(exc).__name__}: {exc}"[:200]
        emit(record)
    for index, face in enumerate(faces):
        surface = BRep_Tool.Surface_s(face)
        if not isinstance(surface, (Geom_BSplineSurface, Geom_SurfaceOfRevolution, Geom_SurfaceOfLinearExtrusion)):
            continue
        n_surfaces += 1
        record = {"file": name, "entity": "surface", "index": index, "type": type(surface).__name__}
        bounds = tuple(float(b) for b in BRepTools.UVBounds_s(face))
        face_size = box_size(face)
        record["face_size"] = face_size
        try:
            t = time.perf_counter()
            found = surface_replacement(face, TRUE_TOL)
            record["rbcad_seconds"] = time.perf_counter() - t
            if found is None:
                record["rbcad"] = "none"
            else:
                record["rbcad"] = _kind_name(found[0])
                record["rbcad_deviation"] = found[1] / face_size if face_size > 0 else None
                record["degenerate_edge"] = bool(has_degenerate_edge(face))
        except Exception as exc:
            record["rbcad"] = f"error: {type(exc).__name__}: {exc}"[:200]
        try:
            t = time.perf_counter()
            truth = _surface_truth(surface, bounds)  # type: ignore[arg-type]
            record["indep_seconds"] = time.perf_counter() - t
            devs = truth["deviations"]
            record["indep"] = devs
            record["indep_size"] = truth["size"]
            best = min(devs.values()) if devs else math.inf
            record["indep_deviation"] = best
            record["truth"] = _truth(best)
            record["truth_kind"] = next((k for k in KINDS if devs.get(k, math.inf) <= TRUE_TOL), None)
            record["best_kind"] = min(devs, key=devs.get) if devs else None  # type: ignore[arg-type]
        except Exception as exc:
            record["truth"] = "error"
            record["indep_error"] = f"{type(exc).__name__}: {exc}"[:200]
        try:
            recog = ShapeAnalysis_CanonicalRecognition(face)
            tol = TRUE_TOL * face_size
            occ = "none"
            for kind, test, prim in (
                ("plane", recog.IsPlane, gp_Pln),
                ("cylinder", recog.IsCylinder, gp_Cylinder),
                ("cone", recog.IsCone, gp_Cone),
                ("sphere", recog.IsSphere, gp_Sphere),
            ):
                if test(tol, prim()):
                    occ = kind
                    break
            record["occ"] = occ
        except Exception as exc:
            record["occ"] = f"error: {type(exc).__name__}"
        emit(record)
    emit(
        {
            "file": name,
            "entity": "file",
            "status": "ok",
            "curves": n_curves,
            "surfaces": n_surfaces,
            "edges": len(edges),
            "faces": len(faces),
        }
    )


# ---------------------------------------------------------------- driver and table


def _done(results: Path) -> set[str]:
    done: set[str] = set()
    if results.exists():
        for line in results.read_text().splitlines():
            try:
                row = json.loads(line)
            except json.JSONDecodeError:
                continue
            if row.get("entity") == "file":
                done.add(row["file"])
    return done


def _run_file(path: Path, name: str, results: Path) -> str:
    start = time.perf_counter()
    cmd = [sys.executable, __file__, "--one", str(path), "--name", name]
    try:
        env = dict(os.environ, OMP_NUM_THREADS="1", OPENBLAS_NUM_THREADS="1", MKL_NUM_THREADS="1")
        proc = subprocess.run(cmd, capture_output=True, text=True, timeout=FILE_TIMEOUT, env=env)
        out, status = proc.stdout, "ok" if proc.returncode == 0 else f"failed (exit {proc.returncode}): {proc.stderr.strip()[-200:]}"
    except subprocess.TimeoutExpired as exc:
        out = exc.stdout.decode() if isinstance(exc.stdout, bytes) else (exc.stdout or "")
        status = f"timeout after {FILE_TIMEOUT:.0f} s"
    lines = [line for line in out.splitlines() if line.startswith("{")]
    rows = [json.loads(line) for line in lines]
    rows = [r for r in rows if r.get("entity") != "file"] + [
        dict(next((r for r in rows if r.get("entity") == "file"), {"file": name, "entity": "file"}), status=status)
    ]
    rows[-1]["seconds"] = time.perf_counter() - start
    with results.open("a") as handle:
        for row in rows:
            handle.write(json.dumps(row, default=float) + "\n")
    return status


def _surface_hit(row: dict[str, Any]) -> bool:
    devs = row.get("indep") or {}
    kind = row.get("rbcad")
    return kind in KINDS and devs.get(kind, math.inf) <= TRUE_TOL


def _table(results: Path) -> str:
    rows = [json.loads(line) for line in results.read_text().splitlines() if line.strip()]
    files = [r for r in rows if r["entity"] == "file"]
    lines = [
        f"Files: {len(files)} ({sum(r.get('status') == 'ok' for r in files)} ok; "
        + ", ".join(sorted({r["status"] for r in files if r.get("status") != "ok"})[:5])
        + ")",
        "",
        "| entity | n | true | borderline | not | straight/error | rbcad hits | **misses** | **false positives** | rbcad near-miss (borderline, rbcad exact) | OCC hits | OCC false positives |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    misses: list[str] = []
    fps: list[str] = []
    for entity in ("curve", "surface"):
        sel = [r for r in rows if r["entity"] == entity]
        groups: list[tuple[str, list[dict[str, Any]]]] = [(entity + "s (all)", sel)]
        if entity == "surface":
            for kind in KINDS:
                groups.append((f"  true {kind}", [r for r in sel if r.get("truth_kind") == kind]))
        for label, group in groups:
            if entity == "curve":

                def exact(r: dict[str, Any]) -> bool:
                    return r.get("rbcad") == "exact"

                def occ_yes(r: dict[str, Any]) -> bool:
                    return r.get("occ") is True

                def wrong(r: dict[str, Any]) -> bool:
                    return r.get("truth") in ("not", "straight")

            else:

                def exact(r: dict[str, Any]) -> bool:
                    return r.get("rbcad") in KINDS

                def occ_yes(r: dict[str, Any]) -> bool:
                    return r.get("occ") in KINDS

                def wrong(r: dict[str, Any]) -> bool:
                    return (r.get("indep") or {}).get(r.get("rbcad"), math.inf) > NOT_TOL

            true = [r for r in group if r.get("truth") == "true"]
            border = [r for r in group if r.get("truth") == "borderline"]
            nots = [r for r in group if r.get("truth") == "not"]
            other = [r for r in group if r.get("truth") not in ("true", "borderline", "not")]
            hits = [r for r in true if exact(r) and (entity == "curve" or _surface_hit(r))]
            miss = [r for r in true if r not in hits]
            fp = [r for r in group if exact(r) and wrong(r)]
            occ_fp = [
                r
                for r in group
                if occ_yes(r)
                and (
                    r.get("truth") in ("not", "straight")
                    if entity == "curve"
                    else (r.get("indep") or {}).get(r.get("occ"), math.inf) > NOT_TOL
                )
            ]
            lines.append(
                f"| {label} | {len(group)} | {len(true)} | {len(border)} | {len(nots)} | {len(other)} | {len(hits)} | {len(miss)} | {len(fp)} "
                f"| {sum(exact(r) for r in border)} | {sum(occ_yes(r) for r in true)} | {len(occ_fp)} |"
            )
            if label.endswith("(all)"):
                for r in miss:
                    misses.append(_describe(r))
                for r in fp:
                    fps.append(_describe(r))
    lines += ["", f"### Misses ({len(misses)})", ""] + (misses[:300] or ["none"])
    if len(misses) > 300:
        lines.append(f"... and {len(misses) - 300} more")
    lines += ["", f"### False positives ({len(fps)})", ""] + (fps[:300] or ["none"])
    return "\n".join(lines) + "\n"


def _describe(r: dict[str, Any]) -> str:
    if r["entity"] == "curve":
        return (
            f"- curve {r['file']} edge #{r['index']} (degree {r.get('degree')}, {'rational' if r.get('rational') else 'polynomial'}): "
            f"rbcad {r.get('rbcad')} dev {r.get('rbcad_deviation')}, independent dev {r.get('indep_deviation')} "
            f"(r {r.get('indep_radius')}, size {r.get('indep_size')}), OCC {r.get('occ')}"
        )
    devs = r.get("indep") or {}
    shown = ", ".join(f"{k} {v:.2e}" for k, v in sorted(devs.items(), key=lambda kv: kv[1]))
    return (
        f"- surface {r['file']} face #{r['index']} ({r.get('type')}): rbcad {r.get('rbcad')} dev {r.get('rbcad_deviation')}"
        f"{' (degenerate edge)' if r.get('degenerate_edge') else ''}, independent truth {r.get('truth_kind')}: {shown}; OCC {r.get('occ')}"
    )


def main(argv: list[str] | None = None) -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--corpus", type=Path, default=Path(__file__).resolve().parents[2] / "shared" / "corpus")
    parser.add_argument("--results", type=Path, default=Path("recognition_results.jsonl"))
    parser.add_argument("--table", type=Path, default=None)
    parser.add_argument("--limit", type=int, default=None)
    parser.add_argument("--one", type=Path, help=argparse.SUPPRESS)
    parser.add_argument("--name", help=argparse.SUPPRESS)
    args = parser.parse_args(argv)
    if args.one is not None:
        _one_file(args.one, args.name or args.one.name)
        return 0
    files = sorted(p for p in args.corpus.rglob("*") if p.suffix.lower() in (".step", ".stp"))
    if args.limit is not None:
        files = files[: args.limit]
    args.results.parent.mkdir(parents=True, exist_ok=True)
    done = _done(args.results)
    start = time.perf_counter()
    for k, path in enumerate(files, 1):
        name = str(path.relative_to(args.corpus))
        if name in done:
            continue
        t = time.perf_counter()
        status = _run_file(path, name, args.results)
        print(f"[{k}/{len(files)}] {name}: {status} ({time.perf_counter() - t:.1f} s)", file=sys.stderr, flush=True)
    print(f"total {time.perf_counter() - start:.1f} s", file=sys.stderr)
    table = _table(args.results)
    if args.table is not None:
        args.table.write_text(table)
    print(table)
    return 0


if __name__ == "__main__":
    sys.exit(main())
