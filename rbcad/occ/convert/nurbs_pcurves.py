"""The pcurves of :func:`~rbcad.occ.convert.to_nurbs.to_nurbs`: isolines kept exact, plane pcurves projected, the others fitted, seams ordered."""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any, NamedTuple

import numpy as np
from OCP.BRep import BRep_Tool
from OCP.Geom2d import Geom2d_Line
from OCP.gp import gp_Pnt, gp_Pnt2d, gp_Vec, gp_Vec2d
from OCP.ShapeAnalysis import ShapeAnalysis_Surface
from OCP.TopLoc import TopLoc_Location

from rbcad.occ.convert.arcs import arc_parameter
from rbcad.occ.convert.nurbs_curves import curve_rows
from rbcad.occ.convert.nurbs_surfaces import ConvertedSurface
from rbcad.occ.convert.pcurves import clean_breaks, fit_pcurve, pcurve_deviation
from rbcad.occ.convert.tolerances import EXACT_TOLERANCE
from rbcad.occ.geom import bspline_curve, curve_geom
from rbcad.occ.pcurve_pieces import pcurve_knots, pcurve_values, smooth_pieces, untrimmed
from rbcad.occ.shapes import raise_tolerance, stored_pcurves

__all__ = [
    "iso_line",
    "spans_the_face",
    "isocurve",
    "plane_pcurve",
    "transformation",
    "fitted_pcurve",
    "keep_seam_order",
    "PcurveUse",
    "nearest_copy",
    "map_pole_pcurve",
]


def iso_line(pcurve: Any) -> tuple[float, float, int, float] | None:
    """``(u0, v0, direction 0 = along u / 1 = along v, sign)`` of a pcurve that is an isoline ``P0 + s (±1, 0)`` or ``(0, ±1)``."""
    pcurve = untrimmed(pcurve)
    if not isinstance(pcurve, Geom2d_Line):
        return None
    origin, direction = pcurve.Location(), pcurve.Direction()
    du, dv = direction.X(), direction.Y()
    if abs(dv) <= 1e-15 and abs(abs(du) - 1) <= 1e-15:
        return origin.X(), origin.Y(), 0, math.copysign(1.0, du)
    if abs(du) <= 1e-15 and abs(abs(dv) - 1) <= 1e-15:
        return origin.X(), origin.Y(), 1, math.copysign(1.0, dv)
    return None


def spans_the_face(line: tuple[float, float, int, float], first: float, last: float, bounds: tuple[float, float, float, float]) -> bool:
    """Does the isoline pcurve run over the face's whole range in the direction it varies (both ends on its bounds)?"""
    u_origin, v_origin, along, sign = line
    start = u_origin if along == 0 else v_origin
    ends = sorted((start + sign * first, start + sign * last))
    lo, hi = (bounds[0], bounds[1]) if along == 0 else (bounds[2], bounds[3])
    slack = 1e-12 * max(1.0, abs(lo), abs(hi))
    return abs(ends[0] - lo) <= slack and abs(ends[1] - hi) <= slack


def isocurve(
    surface: Any, line: tuple[float, float, int, float], first: float, last: float
) -> tuple[Any, tuple[np.ndarray, np.ndarray]] | None:
    r"""The 3-D curve :math:`s \mapsto S(P_0 + s\,d)` of an isoline pcurve, as a B-spline in ``s``, with its rows and flat
    knots (None if off the surface)."""
    u_origin, v_origin, along, sign = line
    iso = surface.VIso(v_origin) if along == 0 else surface.UIso(u_origin)
    start = u_origin if along == 0 else v_origin
    rows, flat, p = curve_rows(iso)
    if sign > 0:
        knots = flat - start
    else:  # s = start - x: reversed
        knots, rows = start - flat[::-1], rows[::-1]
    slack = 1e-12 * max(1.0, abs(first), abs(last))
    if not (knots[0] <= first + slack and last - slack <= knots[-1]):
        return None
    return curve_geom(rows, knots, p), (rows, knots)


def plane_pcurve(curve: Any, to_plane: Any, plane: Any, rows_and_knots: tuple[np.ndarray, np.ndarray] | None = None) -> Any:
    """The pcurve on ``plane`` of a 3-D B-spline curve lying on it: its poles projected (exact: the map is affine).

    ``rows_and_knots``: the curve's homogeneous rows and flat knots when they are at hand (read from it otherwise)."""
    rows, flat, p = curve_rows(curve) if rows_and_knots is None else (*rows_and_knots, curve.Degree())
    w = rows[:, 3]
    points = rows[:, :3] / w[:, None]
    if to_plane is not None:
        points = np.array([gp_Pnt(*map(float, q)).Transformed(to_plane).Coord() for q in points])
    pos = plane.Position()
    o, x, y = (np.array(v.Coord()) for v in (pos.Location(), pos.XDirection(), pos.YDirection()))
    uv = np.c_[(points - o) @ x, (points - o) @ y]
    return curve_geom(np.c_[uv * w[:, None], w], flat, p)


def transformation(location: Any) -> Any:
    """The ``gp_Trsf`` of a ``TopLoc_Location``, or None for the identity."""
    return None if location.IsIdentity() else location.Transformation()


def fitted_pcurve(
    use: Any,
    converted: ConvertedSurface,
    old_surface: Any,
    old_location: Any,
    allowed: float,
    old_parameter: Callable[[np.ndarray], np.ndarray] | None,
) -> tuple[Any, float] | None:
    r"""A pcurve on the new surface for an edge whose old pcurve no longer fits: ``(Geom2d_BSplineCurve, fit error)``.

    At sample parameters :math:`s` of the edge's new 3-D curve :math:`C'`, the old surface parameters are the old
    pcurve's at the old edge parameter ``old_parameter(s)`` when it is known (the same :math:`s`, or the angle of a
    converted circle or ellipse: so the face keeps its domain even where the file's 3-D curve is off its surface),
    else those of :math:`C'(s)` found by OpenCascade's
    ``ShapeAnalysis_Surface.NextValueOfUV`` (continued from the old pcurve's start, so no seam is jumped), mapped to the new parameters by inverting the face's angle arcs
    (:func:`arc_parameter`), and fitted by least squares with a spline of degree 7 that is only C0 where the mapped
    boundary may have a kink (the 3-D curve's knots, the old pcurve's, where it crosses a joint of the face's angle
    arcs: :func:`rbcad.occ.pcurve_pieces.smooth_pieces`), each piece cut into 1, 2, ... 16 spans until, sampled, the
    fitted pcurve runs within ``allowed`` (on the new surface, in 3-D) of the mapped one.  The fit error is that distance; the pcurve's distance to the 3-D curve also
    holds the file's own gap between its edges and faces.
    """
    location = TopLoc_Location()
    curve = BRep_Tool.Curve_s(use.edge, location, 0.0, 0.0)
    if curve is None or use.first_pcurve is None:
        return None
    first, last = BRep_Tool.Range_s(use.edge)
    move = transformation(old_location.Inverted().Multiplied(location))
    _, flat, _ = curve_rows(curve)
    # the mapped boundary is smooth between the 3-D curve's knots, the old pcurve's (at their new parameters), and the
    # parameters where the old pcurve crosses a joint of the face's angle arcs (where the inverse map has a kink)
    u_lines = np.unique(np.asarray(converted.u_arc.knots, dtype=float)) if converted.u_arc is not None else np.array([])
    v_lines = np.unique(np.asarray(converted.v_arc.knots, dtype=float)) if converted.v_arc is not None else np.array([])
    inner = list(flat[(flat > first) & (flat < last)])
    old_pcurve = pcurve_values(use.first_pcurve)
    if old_parameter is not None:
        inner += _old_pcurve_breaks(use, old_parameter, old_pcurve, (first, last), (u_lines, v_lines))
    projected = _projection(use, curve, move, old_surface, first)
    if old_parameter is None and (len(u_lines) or len(v_lines)):
        # where the projected boundary crosses a joint of the face's angle arcs, the inverse map has a kink: a break
        # (a circle on a sphere's face, trj3_s1-md-214.stp: fitted 7.8e-6 mm off without them, within 1e-9 with them)
        projected_at = _in_increasing_order(projected, np.linspace(first, last, 17))
        inner += [t for a, b in smooth_pieces(projected_at, first, last, u_lines, v_lines) for t in (a, b)]
    breaks = clean_breaks(first, last, inner)

    def target(s_all: np.ndarray) -> np.ndarray:
        """The mapped old boundary at ``s_all`` (increasing, from ``first``), in the new surface's parameters."""
        # the old pcurve is the face's boundary, whatever the file's 3-D curve's gap, where its parameter is known
        old_uv = old_pcurve(old_parameter(s_all)) if old_parameter is not None else projected(s_all)
        return _new_parameters(converted, old_uv)

    return fit_pcurve(target, first, last, breaks, converted.spline, allowed)


def _in_increasing_order(values: Callable[[np.ndarray], np.ndarray], steps: np.ndarray) -> Callable[[np.ndarray], np.ndarray]:
    """``values`` at any ``t`` (in any order), evaluated with ``steps`` in increasing order from the start: a map that
    follows its previous value (an angle unwrapped onto the right turn, a projection that jumps no seam) is then
    on the right branch everywhere."""

    def at(t: np.ndarray) -> np.ndarray:
        merged = np.concatenate([steps, np.atleast_1d(np.asarray(t, dtype=float))])
        order = np.argsort(merged, kind="stable")
        found = values(merged[order])
        result = np.empty_like(found)
        result[order] = found
        return result[len(steps) :]

    return at


def _old_pcurve_breaks(
    use: Any,
    old_parameter: Callable[[np.ndarray], np.ndarray],
    old_pcurve: Callable[[np.ndarray], np.ndarray],
    span: tuple[float, float],
    lines: tuple[np.ndarray, np.ndarray],
) -> list[float]:
    """Where the mapped boundary may kink when the old parameter is known: the old pcurve's knots at their new
    parameters, and the ends of its smooth pieces between the joints ``lines`` of the face's angle arcs."""
    first, last = span
    ts = np.linspace(first, last, 257)
    olds = old_parameter(ts)
    old_at = _in_increasing_order(old_parameter, np.linspace(first, last, 17))  # an angle turns < half a turn between

    def old_uv_at(t: np.ndarray) -> np.ndarray:
        return old_pcurve(old_at(t))

    old_knots = pcurve_knots(use.first_pcurve, float(olds.min()), float(olds.max()))
    knot_params = [float(np.interp(k, olds, ts)) if olds[-1] > olds[0] else float(np.interp(k, olds[::-1], ts[::-1])) for k in old_knots]
    pieces = smooth_pieces(old_uv_at, first, last, *lines)
    return [t for a, b in pieces for t in (a, b)] + knot_params


def _projection(use: Any, curve: Any, move: Any, old_surface: Any, first: float) -> Callable[[np.ndarray], np.ndarray]:
    """The old surface's parameters of the new 3-D curve at ``s_all`` (increasing, from ``first``): each point
    projected from the previous one (``NextValueOfUV``), so that no seam is jumped."""
    analysis = ShapeAnalysis_Surface(old_surface)
    singular = max(BRep_Tool.Tolerance_s(use.edge), 1e-9)
    periods = (old_surface.UPeriod() if old_surface.IsUPeriodic() else 0.0, old_surface.VPeriod() if old_surface.IsVPeriodic() else 0.0)

    def projected(s_all: np.ndarray) -> np.ndarray:
        old_uv = np.empty((len(s_all), 2))
        previous = use.first_pcurve.Value(float(first))
        for k, t in enumerate(s_all):
            point = curve.Value(float(t))
            placed = point.Transformed(move) if move is not None else point
            found = analysis.NextValueOfUV(previous, placed, 1e-15, -1.0)
            u, v = found.X(), found.Y()
            if analysis.IsDegenerated(placed, singular):  # a pole or an apex: the boundary's is the previous value
                u, v = _off_the_pole(old_surface, u, v, previous)
            if periods[0]:  # the nearest copy to the previous point: a point on the seam has two
                u += round((previous.X() - u) / periods[0]) * periods[0]
            if periods[1]:
                v += round((previous.Y() - v) / periods[1]) * periods[1]
            previous = gp_Pnt2d(u, v)
            old_uv[k] = u, v
        return old_uv

    return projected


def _new_parameters(converted: ConvertedSurface, old_uv: np.ndarray) -> np.ndarray:
    """Old surface parameters mapped to the new surface's by inverting the face's angle arcs."""
    new_uv = old_uv.copy()
    if converted.u_arc is not None:
        new_uv[:, 0] = arc_parameter(converted.u_arc, old_uv[:, 0])
    if converted.v_arc is not None:
        new_uv[:, 1] = arc_parameter(converted.v_arc, old_uv[:, 1])
    return new_uv


def _off_the_pole(surface: Any, u: float, v: float, previous: Any) -> tuple[float, float]:
    """``(u, v)`` at a singular point of ``surface`` (a sphere's pole, a cone's apex): the parameter along which the
    surface does not move there is any value, and projection picks one (bug29241.stp: the far end of the face's u
    range); it is given the boundary's previous value, so the pcurve runs straight into the pole."""

    point, along_u, along_v = gp_Pnt(), gp_Vec(), gp_Vec()
    surface.D1(u, v, point, along_u, along_v)
    return (previous.X(), v) if along_u.Magnitude() <= along_v.Magnitude() else (u, previous.Y())


def keep_seam_order(builder: Any, use: PcurveUse, face: Any, converted: ConvertedSurface, tolerance: float) -> None:
    """Give a seam projected anew (``ShapeFix_Edge.FixAddPCurve``) its two pcurves where, and in the order, the
    input had them.

    ``FixAddPCurve`` on a seam of a REVERSED face stores the pair in the wrong order (docs/opencascade.md §29): the
    edge's FORWARD use then lies on the other side of the face's parameter range, the wire no longer closes there and
    every integral over the face changes sign (a KiCad capacitor's revolution face: volume -0.43 -> +0.43).  It may
    also put the pair a period away: a torus face over v in [7.33, 11.0] (trj4_k1_geo-tu-214.stp face #611, OpenCascade's
    test data) got its seam at u = 2 pi and 4 pi instead of 0 and 2 pi.  rbcad's new surfaces keep every parameter (an
    angle mapped by the face's arc), so the pair is moved by whole periods to the input's (:func:`_period_shift`, the
    pair's middle), then of the two orders the one whose pcurves lie nearer the old ones half way along is kept.
    """
    if use.first_pcurve is None or use.second_pcurve is None:
        return
    first, second = stored_pcurves(use.edge, face)
    if first is None or second is None:
        return
    start, end = BRep_Tool.Range_s(use.edge, face)
    middle = 0.5 * (start + end)
    old = [_old_uv(c, middle, converted) for c in (use.first_pcurve, use.second_pcurve)]
    new = [np.array(c.Value(middle).Coord()) for c in (first, second)]
    shift = _period_shift(face, 0.5 * (old[0] + old[1]) - 0.5 * (new[0] + new[1]))
    if any(shift):
        first, second = (c.Translated(gp_Vec2d(shift[0], shift[1])) for c in (first, second))
        new = [n + shift for n in new]
    kept = np.linalg.norm(new[0] - old[0]) + np.linalg.norm(new[1] - old[1])
    swapped = np.linalg.norm(new[1] - old[0]) + np.linalg.norm(new[0] - old[1])
    if swapped < kept:
        builder.UpdateEdge(use.edge, second, first, face, tolerance)
    elif any(shift):
        builder.UpdateEdge(use.edge, first, second, face, tolerance)


def _old_uv(pcurve: Any, parameter: float, converted: ConvertedSurface) -> np.ndarray:
    """The input's ``pcurve`` at ``parameter``, in the face's new parameters (its angles mapped by the face's arcs)."""
    old = np.array(pcurve.Value(parameter).Coord())
    for axis, arc in ((0, converted.u_arc), (1, converted.v_arc)):
        if arc is not None and converted.status != "kept":
            old[axis] = float(arc_parameter(arc, np.array([old[axis]]))[0])
    return old


def _period_shift(face: Any, offset: np.ndarray) -> np.ndarray:
    """The whole periods of the face's surface (now the new one, or the input's where the face kept it) nearest
    ``offset`` (a (du, dv)); 0 in a direction that is neither periodic nor closed.

    A closed surface that is not periodic (a clamped B-spline over a whole turn) has the length of its parameter range
    as its period here: ``FixAddPCurve`` treats it so, and puts a seam's second pcurve a range beyond the first, where
    the surface has no points (u = 4 pi on a surface over [0, 2 pi]: trj4_k1_geo-tu-214.stp face #611).
    """
    surface = BRep_Tool.Surface_s(face)
    u0, u1, v0, v1 = surface.Bounds()
    periods = (
        surface.UPeriod() if surface.IsUPeriodic() else (u1 - u0 if surface.IsUClosed() else 0.0),
        surface.VPeriod() if surface.IsVPeriodic() else (v1 - v0 if surface.IsVClosed() else 0.0),
    )
    return np.array([round(offset[k] / periods[k]) * periods[k] if periods[k] and math.isfinite(periods[k]) else 0.0 for k in (0, 1)])


def nearest_copy(builder: Any, use: PcurveUse, face: Any, converted: ConvertedSurface, tolerance: float) -> None:
    """Move a pcurve projected anew (``ShapeFix_Edge.FixAddPCurve``) on a periodic surface by whole periods, to the
    copy nearest where the input's pcurve was.

    An edge along the line where a periodic surface closes (not a seam of its face: the face lies on one side) projects
    onto either copy of that line; ``FixAddPCurve`` takes the one in the surface's first period, a period away from the
    rest of the wire, and the face is not valid (pr1db.stp, OpenCascade's test data: four B-spline faces of period 2
    whose edge at u = 2 came back at u = 0; TDSON-8-1.step, a KiCad model: a kept revolution face, its edge at
    u = 2 pi).  rbcad's new surfaces keep every parameter (an angle mapped by the face's
    arc), so the input's pcurve half way along, mapped, says which copy is the face's.
    """
    pcurve = stored_pcurves(use.edge, face)[0]
    if use.first_pcurve is None or pcurve is None:
        return
    start, end = BRep_Tool.Range_s(use.edge, face)
    middle = 0.5 * (start + end)
    shift = _period_shift(face, _old_uv(use.first_pcurve, middle, converted) - np.array(pcurve.Value(middle).Coord()))
    if any(shift):
        builder.UpdateEdge(use.edge, pcurve.Translated(gp_Vec2d(shift[0], shift[1])), face, tolerance)


def map_pole_pcurve(builder: Any, use: PcurveUse, face: Any, converted: ConvertedSurface, first: float, last: float) -> None:
    """Give a degenerated edge (a pole, an apex) the pcurve the face's new parameters ask for: its pcurve's two ends
    mapped by the face's angle arcs, joined by a straight pcurve over the edge's own range ``[first, last]``.

    The edge is one point in 3-D, so only its pcurve's ends matter: they must meet the pcurves of the edges beside it,
    which :func:`fitted_pcurve` maps the same way.  A sphere face over the angles [-0.305, 4.712] whose pole edge
    runs from u = 0 (trj5_s1-in-214.stp, OpenCascade's test data, face #1095): at degree 5 the meridian at angle 0 lies
    at u = -1.03e-4, and the pole's pcurve kept at u = 0 left the wire open by that much in UV (not valid).
    """
    arcs = converted.u_arc, converted.v_arc
    if converted.status == "kept" or not any(a is not None for a in arcs) or use.first_pcurve is None:
        return
    ends = np.array([use.first_pcurve.Value(first).Coord(), use.first_pcurve.Value(last).Coord()])
    mapped = ends.copy()
    for axis, arc in enumerate(arcs):
        if arc is not None:
            mapped[:, axis] = arc_parameter(arc, ends[:, axis])
    if np.array_equal(mapped, ends):
        return
    line = bspline_curve(np.c_[mapped, np.ones(2)], (first, last), (2, 2), 1)  # straight, from end to end
    builder.UpdateEdge(use.edge, line, face, BRep_Tool.Tolerance_s(use.edge))


@dataclass
class PcurveUse:
    """One face's use of an edge: the edge as the face holds it, whether it is a seam there, its old pcurve(s)."""

    face: int
    edge: Any
    seam: bool
    first_pcurve: Any
    second_pcurve: Any
    gap: float = 0.0  # the distance between this pcurve and the 3-D curve before the conversion


def fitted_faces(
    fit_errors: dict[tuple[int, int], float], uses: dict[int, list[PcurveUse]], faces: list[Any]
) -> dict[int, list[tuple[float, float]]]:
    """Every fitted pcurve measured; an edge whose fitted pcurve exceeds its tolerance gets the tolerance raised (its
    vertices too), never its 3-D curve changed (ShapeFix_Edge.FixSameParameter may re-approximate it).  Returns each
    face's (fit error, deviation) pairs."""
    by_face: dict[int, list[tuple[float, float]]] = {}
    for (i, j), error in fit_errors.items():  # part of the conversion: the tolerances must cover the new pcurves
        edge = next(use.edge for use in uses[i] if use.face == j)
        deviation = pcurve_deviation(edge, faces[j])
        if deviation > BRep_Tool.Tolerance_s(edge):
            raise_tolerance(edge, 1.5 * deviation)
        by_face.setdefault(j, []).append((deviation if math.isnan(error) else error, deviation))
    return by_face


class PcurveCensus(NamedTuple):
    """The pcurves after a conversion: how many, how many exact, the largest deviation after, the largest gap before."""

    pcurves: int
    exact_pcurves: int
    largest_deviation: float
    gap_before: float


def pcurve_census(uses: dict[int, list[PcurveUse]], edges: list[Any], faces: list[Any], size: float) -> PcurveCensus:
    """How many pcurves, how many exact (within :data:`~rbcad.occ.convert.tolerances.EXACT_TOLERANCE` or the input's own gap), the largest deviation
    after and the largest gap before (a seam's pair counts twice)."""
    pcurves = exact_pcurves = 0
    largest_deviation = gap_before = 0.0
    for i, face_uses in uses.items():
        if BRep_Tool.Degenerated_s(edges[i]):
            continue
        for use in face_uses:
            deviation = pcurve_deviation(use.edge, faces[use.face])
            count = 2 if use.seam else 1
            pcurves += count
            if deviation <= max(EXACT_TOLERANCE * size, use.gap * (1 + 1e-6) + 1e-300):
                exact_pcurves += count
            largest_deviation = max(largest_deviation, deviation)
            gap_before = max(gap_before, use.gap)
    return PcurveCensus(pcurves, exact_pcurves, largest_deviation, gap_before)
