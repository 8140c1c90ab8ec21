"""Pcurves of both conversions: fitting one to an edge on a surface, and measuring how far each lies off its edge.

:func:`fit_pcurve` fits a target boundary (new surface parameters as a function of the edge parameter) by least
squares with a degree-7 spline, C0 at the given breaks, each piece cut until the fit lies within ``allowed`` (model
units, on the surface in 3-D).  :func:`pcurve_deviation` is the largest distance between a pcurve on its surface and
its edge's 3-D curve at the same parameter (23 samples, as ``BRepCheck``); :func:`pcurve_gap_lengths` sums each face's
gaps times their edges' lengths (model units squared: an area bound).
"""

from __future__ import annotations

import math
from collections.abc import Callable, Collection
from functools import lru_cache
from typing import Any

import numpy as np
from OCP.Adaptor3d import Adaptor3d_CurveOnSurface
from OCP.BRep import BRep_Tool
from OCP.BRepLib import BRepLib_ValidateEdge
from OCP.Geom import (
    Geom_BSplineSurface,
)
from OCP.Geom2dAdaptor import Geom2dAdaptor_Curve
from OCP.GeomAdaptor import GeomAdaptor_Curve, GeomAdaptor_Surface
from OCP.TopAbs import TopAbs_EDGE
from OCP.TopExp import TopExp_Explorer
from OCP.TopLoc import TopLoc_Location

from rbcad._hazmat.bspline import dense_basis
from rbcad.kernel.surface import RationalBSplineSurface
from rbcad.occ._compat import (
    IndexedMapOfShape,
    topods_edge,
)
from rbcad.occ.geom import curve_geom
from rbcad.occ.integrals import face_list
from rbcad.occ.measure import occ_length
from rbcad.occ.surfaces import bspline_surface

__all__ = ["pcurve_deviation", "pcurve_gap_lengths", "clean_breaks", "fit_pcurve", "clear_fit_cache"]


def pcurve_deviation(edge: Any, face: Any, samples: int = 23) -> float:
    """The largest distance between ``edge``'s 3-D curve and its pcurves on ``face`` (both of a seam), at the same
    parameters: ``samples`` evenly spaced, as ``BRepCheck`` samples (``BRepLib_ValidateEdge``, OpenCascade's own
    check, in C++: 7x faster than sampling from Python, the same distances to 1e-14 mm on featuretype.STEP)."""
    curve = BRep_Tool.Curve_s(edge, 0.0, 0.0)
    if curve is None:
        return math.inf
    first, last = BRep_Tool.Range_s(edge)
    reference = GeomAdaptor_Curve(curve, first, last)
    surface = GeomAdaptor_Surface(BRep_Tool.Surface_s(face))
    worst = 0.0
    for oriented in (edge, edge.Reversed()) if BRep_Tool.IsClosed_s(edge, face) else (edge,):  # a seam has two
        pcurve = BRep_Tool.CurveOnSurface_s(topods_edge(oriented), face, 0.0, 0.0)
        if pcurve is None:
            return math.inf
        check = BRepLib_ValidateEdge(reference, Adaptor3d_CurveOnSurface(Geom2dAdaptor_Curve(pcurve, first, last), surface), True)
        check.SetControlPointsNumber(samples - 1)
        check.Process()
        if not check.IsDone():
            return math.inf
        worst = max(worst, float(check.GetMaxDistance()))
    return worst


def pcurve_gap_lengths(shape: Any, only: Collection[int] | None = None) -> np.ndarray:
    r""":math:`\sum_e g_e L_e` for every placed face of ``shape`` (``face_list`` order): each edge's pcurve distance
    from its 3-D curve (both of a seam) times its length (each distinct face measured once; with ``only``, those
    faces' indices, the others 0)."""

    known: dict[int, float] = {}
    index = IndexedMapOfShape()
    sums = []
    for number, face in enumerate(face_list(shape)):
        if only is not None and number not in only:
            sums.append(0.0)
            continue
        k = index.Add(face.Located(TopLoc_Location()))
        if k not in known:
            total = 0.0
            explorer = TopExp_Explorer(face, TopAbs_EDGE)
            while explorer.More():
                edge = topods_edge(explorer.Current())
                if not BRep_Tool.Degenerated_s(edge):
                    total += pcurve_deviation(edge, face, _gap_samples(edge, face)) * occ_length(edge)
                explorer.Next()
            known[k] = total
        sums.append(known[k])
    return np.array(sums)


def _gap_samples(edge: Any, face: Any) -> int:
    """How many points measure an input's pcurve gap: 8 a knot span of its 3-D curve and of its pcurve, at least 23
    (BRepCheck's count), at most 4097.  A pcurve that interpolates its circle at evenly spaced parameters meets it at
    BRepCheck's 23 points (trj3_s1-md-214.stp: 2.2e-13 mm there, 3.2e-3 mm between them)."""
    spans = 0
    curve = BRep_Tool.Curve_s(edge, 0.0, 0.0)
    pcurve = BRep_Tool.CurveOnSurface_s(edge, face, 0.0, 0.0)
    for geom in (curve, pcurve):
        while hasattr(geom, "BasisCurve"):  # trimmed, offset
            geom = geom.BasisCurve()
        if hasattr(geom, "NbKnots"):
            spans += geom.NbKnots() - 1
    return int(min(max(23, 8 * spans), 4097))


_FIT_DEGREE = 7


def clean_breaks(first: float, last: float, values: Any) -> np.ndarray:
    """``first``, the ``values`` strictly inside, ``last``, sorted, none closer than 1e-9 of the range to another (the
    kernel merges knots within ulps of each other)."""
    candidates = np.unique(np.clip(np.r_[first, np.asarray(values, dtype=float), last], first, last))
    gap = 1e-9 * (last - first)
    kept = [first] + [float(t) for t in candidates[1:-1] if t - first > gap and last - t > gap]
    return np.array([t for k, t in enumerate(kept) if k == 0 or t - kept[k - 1] > gap] + [last])


@lru_cache(maxsize=8)
def _piece_fit(parts: int) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
    r"""The fit of one piece, on :math:`[0, 1]` cut into ``parts`` equal spans (the same for every piece: cached).

    The spline has degree :math:`q` = :data:`_FIT_DEGREE`, simple knots at the cuts, :math:`n = q + \text{parts}`
    poles.  Its end poles are the target's end points (so consecutive pieces meet exactly, C0); the inner ones are
    the least-squares fit at 16 Chebyshev points per span: :math:`P_{inner} = A^+ (y - a_0 y_0 - a_1 y_1)` with
    :math:`A` the inner columns of the collocation matrix, :math:`a_0, a_1` its end columns (a collocation matrix at
    Chebyshev points: well conditioned, cond(A) = 36 to 62 for 1 to 32 spans, measured).

    Returns the check positions (the Chebyshev points and the spans' midpoints, increasing in (0, 1)), which of
    them are fit points, :math:`A^+`, the end columns :math:`(a_0, a_1)` at the fit points, and the spline's basis
    at the check positions.
    """

    q = _FIT_DEGREE
    count = q + parts
    knots = np.r_[np.zeros(q + 1), np.arange(1, parts) / parts, np.ones(q + 1)]
    chebyshev = 0.5 - 0.5 * np.cos(np.pi * (np.arange(2 * (q + 1)) + 0.5) / (2 * (q + 1)))  # on (0, 1), increasing
    low = np.arange(parts) / parts
    fit = (low[:, None] + chebyshev[None, :] / parts).ravel()
    check = np.sort(np.r_[fit, (np.arange(parts) + 0.5) / parts])
    is_fit = np.isin(check, fit)
    matrix = dense_basis(q, knots, count, check[is_fit])
    return check, is_fit, np.linalg.pinv(matrix[:, 1:-1]), matrix[:, [0, -1]], dense_basis(q, knots, count, check)


def _surface_points(surface: Any) -> Callable[[np.ndarray], np.ndarray]:
    """``uv (N, 2) -> points (N, 3)`` of a ``Geom_Surface`` or a :class:`RationalBSplineSurface`: a B-spline in numpy
    (:meth:`RationalBSplineSurface.points_at`; parameters clipped to its domain, where OpenCascade would extend the
    end spans instead), any other surface point by point with ``Value``."""

    if isinstance(surface, Geom_BSplineSurface):
        surface = bspline_surface(surface)
    if isinstance(surface, RationalBSplineSurface):
        spline = surface
        (u0, u1), (v0, v1) = spline.domain
        return lambda uv: spline.points_at(np.clip(uv[:, 0], u0, u1), np.clip(uv[:, 1], v0, v1))
    return lambda uv: np.array([surface.Value(float(u), float(v)).Coord() for u, v in uv], dtype=float).reshape(-1, 3)


def fit_pcurve(
    target: Callable[[np.ndarray], np.ndarray], first: float, last: float, breaks: np.ndarray, surface: Any, allowed: float
) -> tuple[Any, float]:
    r"""A ``Geom2d_BSplineCurve`` on ``[first, last]`` fitted to the parameter curve ``target(s) -> (N, 2)``.

    A spline of degree 7, only C0 at the interior ``breaks`` (where the target may have a kink): each piece between
    them is cut into 1, 2, 4, ..., 32 equal spans and fitted on its own (:func:`_piece_fit`: through the target's
    end points, least squares at 16 Chebyshev points per span), until it runs within ``allowed`` of the target on
    ``surface`` (a ``Geom_Surface`` or :class:`~rbcad.kernel.surface.RationalBSplineSurface`: the 3-D distance
    between :math:`S(\text{fit}(s))` and :math:`S(\text{target}(s))` at the fit points and the spans' midpoints).
    ``target`` is called with increasing parameters from ``first``.  Returns the best fit and that distance.
    """
    q = _FIT_DEGREE
    points = _surface_points(surface)
    starts, lengths = breaks[:-1], np.diff(breaks)
    best: tuple[np.ndarray, int, float] | None = None
    for parts in (1, 2, 4, 8, 16, 32):
        check, is_fit, inverse, ends, basis = _piece_fit(parts)
        at = starts[:, None] + lengths[:, None] * check[None, :]  # (pieces, checks)
        s_all = np.r_[np.c_[starts, at].ravel(), last]  # increasing: each piece's start, its checks; the last end
        wanted = np.asarray(target(s_all), dtype=float).reshape(len(s_all), 2)
        corners = wanted[:: len(check) + 1]  # the pieces' ends: (pieces + 1, 2)
        inside = np.delete(wanted[:-1], np.s_[:: len(check) + 1], axis=0).reshape(len(starts), len(check), 2)
        end_values = np.stack([corners[:-1], corners[1:]], axis=1)  # (pieces, 2, 2)
        residual = inside[:, is_fit] - np.einsum("fe,pec->pfc", ends, end_values)
        poles = np.concatenate([corners[:-1, None], np.einsum("if,pfc->pic", inverse, residual), corners[1:, None]], axis=1)
        fitted = np.einsum("ki,pic->pkc", basis, poles)
        distance = np.linalg.norm(points(fitted.reshape(-1, 2)) - points(inside.reshape(-1, 2)), axis=1)
        worst = float(np.max(distance, initial=0.0))
        if best is None or worst < best[2]:
            best = (poles, parts, worst)
        if worst <= allowed:
            break
    assert best is not None
    poles, best_parts, worst = best
    rows = np.concatenate([poles[0]] + [piece[1:] for piece in poles[1:]])  # a shared pole at each break
    cuts = (starts[:, None] + lengths[:, None] * (np.arange(1, best_parts) / best_parts)[None, :]).ravel()
    interior = np.sort(np.r_[cuts, np.repeat(breaks[1:-1], q)])
    knots = np.r_[[first] * (q + 1), interior, [last] * (q + 1)]
    return curve_geom(np.c_[rows, np.ones(len(rows))], knots, q), worst


def clear_fit_cache() -> None:
    """Forget every fit matrix built so far."""
    _piece_fit.cache_clear()
