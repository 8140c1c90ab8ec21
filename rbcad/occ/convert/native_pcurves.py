"""The pcurves of the faces :func:`~rbcad.occ.convert.to_native.to_native` changed, rebuilt on their new surfaces.

Projected as OpenCascade's shape healing does, moved by whole periods to the seam, a degenerate edge's straight
between its neighbours' ends, a torus's seam pairs ordered; where the projection strays (or the file's boundary lies
off its 3-D curve), fitted to the edge's exact parameters or to the old boundary (docs/opencascade.md §25, §29).
"""

from __future__ import annotations

import itertools
import math
from typing import Any, NamedTuple

import numpy as np
from OCP.BRep import BRep_Tool
from OCP.BRepAdaptor import BRepAdaptor_Curve2d
from OCP.BRepCheck import BRepCheck_Analyzer
from OCP.Extrema import Extrema_LocateExtPC
from OCP.Geom import (
    Geom_BSplineSurface,
)
from OCP.Geom2d import Geom2d_Line
from OCP.GeomAdaptor import GeomAdaptor_Curve
from OCP.gp import gp_Dir2d, gp_Pnt, gp_Pnt2d, gp_Vec, gp_Vec2d
from OCP.Precision import Precision
from OCP.ShapeAnalysis import ShapeAnalysis_Surface
from OCP.ShapeFix import ShapeFix_Wire
from OCP.TopAbs import TopAbs_EDGE, TopAbs_FORWARD, TopAbs_WIRE
from OCP.TopExp import TopExp_Explorer
from OCP.TopLoc import TopLoc_Location

from rbcad.occ._compat import (
    topods_edge,
    topods_wire,
)
from rbcad.occ.convert.native_curves import Replacement
from rbcad.occ.convert.pcurves import clean_breaks, fit_pcurve, pcurve_deviation
from rbcad.occ.pcurve_pieces import pcurve_knots, pcurve_values, smooth_pieces
from rbcad.occ.shapes import raise_tolerance, stored_pcurves

__all__ = [
    "degenerate_links",
    "degenerate_pcurves",
    "fix_periodic_pcurves",
    "is_replaced",
    "keeps_boundary",
    "Boundary",
    "old_boundary",
    "fit_to_old_boundary",
    "fit_to_curve",
    "order_seam_pcurves",
]


def _pcurve_ends(face: Any) -> list[tuple[Any, Any, Any]]:
    """``(oriented edge, first point, last point)`` of every pcurve of ``face`` (both of a seam), in parameter order."""

    out = []
    explorer = TopExp_Explorer(face, TopAbs_EDGE)
    while explorer.More():
        edge = topods_edge(explorer.Current())
        if BRep_Tool.CurveOnSurface_s(edge, face, 0.0, 0.0) is None:  # BRepAdaptor_Curve2d would crash the process
            out.append((edge, None, None))
        else:
            curve = BRepAdaptor_Curve2d(edge, face)
            out.append((edge, curve.Value(curve.FirstParameter()), curve.Value(curve.LastParameter())))
        explorer.Next()
    return out


def degenerate_links(face: Any) -> list[tuple[Any, tuple[int, int], tuple[int, int]]]:
    """For each degenerate edge of ``face``: which pcurve end (index in :func:`_pcurve_ends`, 1 first / 2 last) its
    pcurve starts at and which it ends at, in the face's parameter plane as it is now."""

    ends = _pcurve_ends(face)
    links = []
    for k, (edge, first, last) in enumerate(ends):
        if not BRep_Tool.Degenerated_s(edge) or first is None or last is None:
            continue
        found = []
        for point in (first, last):
            matches = [
                (i, which)
                for i, entry in enumerate(ends)
                if i != k and not BRep_Tool.Degenerated_s(entry[0]) and entry[1] is not None
                for which in (1, 2)
                if entry[which].Distance(point) <= 1e-9
            ]
            found.append(matches[0] if matches else None)
        if found[0] is not None and found[1] is not None:
            links.append((edge, found[0], found[1]))
    return links


def degenerate_pcurves(builder: Any, face: Any, links: list[tuple[Any, tuple[int, int], tuple[int, int]]]) -> bool:
    """Give each degenerate edge of ``face`` (it has no 3-D curve to project) the straight pcurve between the same
    ends of its neighbours' pcurves as before (``links`` from :func:`degenerate_links` on the old surface).
    False when a degenerate edge could not be linked."""

    ends = _pcurve_ends(face)
    degenerate = sum(1 for edge, _, _ in ends if BRep_Tool.Degenerated_s(edge))
    if degenerate != len(links):
        return False
    for edge, (i, a), (k, b) in links:
        start, end = ends[i][a], ends[k][b]
        if start is None or end is None:
            return False
        length = start.Distance(end)
        if not length > 0:
            return False
        line = Geom2d_Line(gp_Pnt2d(start.X(), start.Y()), gp_Dir2d(end.X() - start.X(), end.Y() - start.Y()))
        builder.UpdateEdge(edge, line, face, BRep_Tool.Tolerance_s(edge))
        builder.Range(edge, 0.0, length)
    return True


def fix_periodic_pcurves(face: Any) -> None:
    """Shift each pcurve of ``face`` by whole periods so that its wires close in the parameter plane, and give each
    seam its two pcurves in the order of the wire (``ShapeFix_Wire.FixShifted`` and ``FixSeam``; both change pcurves
    in place, never edges or wires)."""

    explorer = TopExp_Explorer(face, TopAbs_WIRE)
    while explorer.More():
        fixer = ShapeFix_Wire(topods_wire(explorer.Current()), face, 1e-7)
        fixer.FixShifted()
        for k in range(1, fixer.NbEdges() + 1):
            fixer.FixSeam(k)
        explorer.Next()


def is_replaced(edge: Any, edge_index: Any, curve_new: dict[int, Any]) -> bool:

    return edge_index.FindIndex(edge.Located(TopLoc_Location())) - 1 in curve_new


def keeps_boundary(edge: Any, edge_index: Any, curve_new: dict[int, Replacement], gap: float, trigger: float) -> bool:
    """True when ``edge``'s new pcurve on a face with a new surface (or a face that keeps its surface, when the edge
    gets a new curve) should follow the face's old boundary: the edge
    keeps its curve, or its new curve is the old one (moved no more than ``trigger``) while the old pcurve lay farther
    from it (``gap``) than both ``trigger`` and OpenCascade's confusion distance (``Precision::Confusion``, 1e-7 mm) —
    the file's own boundary, which its tolerance was raised to cover and which the curve's projection would move.

    Copal_CS-4-13Nx.stp (a KiCad switch) converted to degree 5 and back: two ellipse edges 5.9e-4 mm from their
    pcurves on a cylinder's face of 0.088 mm² (their tolerance 5.9e-4); refitted to the ellipses, the face's area moved
    by 2.2e-3.  A pcurve within 1e-7 mm (a boolean's approximation of an ellipse on a cylinder, 6.8e-8 mm) and a curve
    that did move (a boolean's intersection, now the circle its faces meet in) take the exact curve's pcurve.
    """

    replacement = curve_new.get(edge_index.FindIndex(edge.Located(TopLoc_Location())) - 1)
    return replacement is None or (gap > max(trigger, Precision.Confusion_s()) and replacement.displacement <= trigger)


class Boundary(NamedTuple):
    """An edge's boundary on a face as it was before any change: its pcurve, the face's surface (in the face's frame),
    the edge's range, and its 3-D curve when that is replaced (its parameters then change; None when it is kept)."""

    pcurve: Any
    surface: Any
    first: float
    last: float
    curve: Any


def old_boundary(face: Any, edge: Any, replaced: bool) -> Boundary | None:
    """The :class:`Boundary` of ``edge`` on ``face``, read before any change (``replaced``: its curve will be)."""
    pcurve = stored_pcurves(edge, face)[0]
    if pcurve is None:
        return None
    first, last = BRep_Tool.Range_s(edge)
    curve = BRep_Tool.Curve_s(edge, 0.0, 0.0) if replaced else None
    return Boundary(pcurve, BRep_Tool.Surface_s(face), float(first), float(last), curve)


def _parameter_map(source: Any, span: tuple[float, float], target: Any, onto: tuple[float, float]) -> Any:
    """``f(ts)``: the parameters on ``target`` (over ``onto``) of the points ``source(ts)`` (``source`` over ``span``),
    each the local extremum (``Extrema_LocateExtPC``) nearest the parameter that maps ``span`` linearly onto ``onto``:
    two parametrizations of one curve (a B-spline edge and the ellipse that replaces it) run the same way."""

    adaptor = GeomAdaptor_Curve(target, onto[0], onto[1])
    scale = (onto[1] - onto[0]) / (span[1] - span[0])

    def parameters(ts: np.ndarray) -> np.ndarray:
        out = np.empty(len(ts))
        for k, t in enumerate(ts):
            guess = onto[0] + (float(t) - span[0]) * scale
            if math.isclose(t, span[0]) or math.isclose(t, span[1]):
                out[k] = guess  # the ends map to the ends
                continue
            found = Extrema_LocateExtPC(source.Value(float(t)), adaptor, guess, 1e-15)
            out[k] = found.Point().Parameter() if found.IsDone() else guess
        return out

    return parameters


def _at_poles(surface: Any, uv: np.ndarray) -> np.ndarray:
    """``(len(uv), 2)`` booleans: where ``surface``'s u (column 0) or v (1) derivative is below 1e-7 of its largest
    over ``uv`` — at a cone's apex or a sphere's pole, one point for every u, or as near as a fitted surface puts it
    (PRO7071.stp: 7.6e-8 mm from the file's vertex along a cone of radius 50, the derivative 1.2e-9 of the largest):
    there a projection's u is anything."""

    point, du, dv = gp_Pnt(), gp_Vec(), gp_Vec()
    speeds = np.empty((len(uv), 2))
    for k, (u, v) in enumerate(uv):
        surface.D1(float(u), float(v), point, du, dv)
        speeds[k] = du.Magnitude(), dv.Magnitude()
    return speeds <= 1e-7 * speeds.max(axis=0)


def _settled_at_poles(surface: Any, uv: np.ndarray) -> np.ndarray:
    """``uv`` (points of a pcurve on ``surface``), each point at a pole (:func:`_at_poles`) given the u (v) of the
    nearest point that is not: the pcurve runs straight into the pole.

    The projection of a cone's apex has any u (``FixAddPCurve`` gave 0): a generatrix of a half cone over u in
    [pi/2, 3 pi/2] ran from (0, 0) to (pi/2, 3) and the face's area moved by 1.5e-4 (PRO7071.stp, OpenCascade's test
    data, converted to degree 5 and back).
    """
    still = _at_poles(surface, uv)
    out = uv.copy()
    for axis in (0, 1):
        if still[:, axis].any() and not still[:, axis].all():
            moving = np.flatnonzero(~still[:, axis])
            for k in np.flatnonzero(still[:, axis]):
                out[k, axis] = uv[moving[np.argmin(np.abs(moving - k))], axis]
    return out


def _same_parameters(ts: np.ndarray) -> np.ndarray:
    """``ts`` as they are: an edge that keeps its curve keeps its parameters."""
    return np.asarray(ts, dtype=float)


def fit_to_old_boundary(builder: Any, face: Any, edge: Any, boundary: Boundary, trigger: float, allowed: float) -> None:
    """Replace the projected pcurve of an edge on a face with a new surface by one fitted to the old boundary.

    The old boundary :math:`S_{old}(c_{old}(s))` lies on the new surface within the conversion's tolerance; its
    parameters there (``ShapeAnalysis_Surface.NextValueOfUV``, continued from the projected pcurve's start so the
    same turn of a periodic surface is kept) are fitted by :func:`rbcad.occ.convert.pcurves.fit_pcurve`, C0 at the old pcurve's
    knots and where it crosses the old surface's knot lines — when the projection strays more than ``trigger`` (the
    conversion's tolerance) from that boundary.  Where the edge's curve was replaced, the old parameter :math:`s` of
    the edge's new parameter :math:`t` is that of the point of the old curve at the new one's :math:`C(t)`
    (:func:`_parameter_map`).  The fit aims at ``allowed``; it is kept when it comes within ``allowed`` of the boundary,
    or within ``trigger`` and a thousandth of the projection's stray (a clear gain, as :func:`fit_to_curve` keeps one):
    then the face's domain — and its area and volume — are the old ones to that distance, even where the file's 3-D
    curve is off the face (as1's near-circle arcs, the screw's B-spline edges, a KiCad switch's ellipses).  The
    second rule is for fits that fall just short of ``allowed``: a bilinear planar B-spline face of
    trj4_k1_geo-pe-214.stp (#2658, 831.3 mm², its edges up to 5.5e-3 mm off it) made a plane has fits within
    5.9e-11..1.4e-10 mm of the old boundary, against 4.6e-11 asked, where the projections stray 4.8e-3 mm (its area
    9.8e-6 off with them).
    """

    pcurve, old_surface = boundary.pcurve, boundary.surface
    new_surface = BRep_Tool.Surface_s(face)
    current = stored_pcurves(edge, face)[0]
    curve = BRep_Tool.Curve_s(edge, 0.0, 0.0)
    if current is None or curve is None:
        return
    first, last = (float(t) for t in BRep_Tool.Range_s(edge))
    old_span = (boundary.first, boundary.last)
    if boundary.curve is None:
        to_old = to_new = _same_parameters
    else:
        to_old = _parameter_map(curve, (first, last), boundary.curve, old_span)
        to_new = _parameter_map(boundary.curve, old_span, curve, (first, last))
    analysis = ShapeAnalysis_Surface(new_surface)
    periods = (new_surface.UPeriod() if new_surface.IsUPeriodic() else 0.0, new_surface.VPeriod() if new_surface.IsVPeriodic() else 0.0)

    def target(ts: np.ndarray) -> np.ndarray:
        previous = current.Value(float(ts[0]))
        out = np.empty((len(ts), 2))
        for k, s in enumerate(to_old(ts)):
            uv = pcurve.Value(float(s))
            found = analysis.NextValueOfUV(previous, old_surface.Value(uv.X(), uv.Y()), 1e-15, -1.0)
            u, v = found.X(), found.Y()
            if periods[0]:
                u += round((previous.X() - u) / periods[0]) * periods[0]
            if periods[1]:
                v += round((previous.Y() - v) / periods[1]) * periods[1]
            previous = gp_Pnt2d(u, v)
            out[k] = u, v
        return out

    lines: tuple[Any, Any] = (np.array([]), np.array([]))
    if isinstance(old_surface, Geom_BSplineSurface):
        lines = (
            np.array([old_surface.UKnot(i) for i in range(2, old_surface.NbUKnots())]),
            np.array([old_surface.VKnot(i) for i in range(2, old_surface.NbVKnots())]),
        )

    # C0 where the old pcurve crosses a knot line of the old surface (its parametrisation may kink there) and at the
    # old pcurve's own knots where it is at most C1; elsewhere the fit's simple knots do (fewer joints write smaller)
    pieces = smooth_pieces(pcurve_values(pcurve), *old_span, lines[0], lines[1], pcurve_knots(pcurve, *old_span, continuity=1))
    old_breaks = np.array(sorted({t for a, b in pieces for t in (a, b)}))
    breaks = clean_breaks(first, last, list(to_new(old_breaks)))
    tolerance = BRep_Tool.Tolerance_s(edge)
    ts = np.linspace(first, last, 257)  # dense: a projection can stray between BRepCheck's 23 samples
    wanted = target(ts)
    projected = max(
        float(new_surface.Value(*current.Value(float(t)).Coord()).Distance(new_surface.Value(float(u), float(v))))
        for t, (u, v) in zip(ts, wanted)
    )
    if projected <= trigger:
        return  # the projection runs along the old boundary within the conversion's tolerance: keep it (smaller)
    fitted, error = fit_pcurve(target, first, last, breaks, new_surface, allowed)
    if not error <= max(allowed, min(trigger, 1e-3 * projected)):  # neither exact nor a clear gain within tolerance
        return
    gap = max(float(curve.Value(float(t)).Distance(new_surface.Value(float(u), float(v)))) for t, (u, v) in zip(ts, wanted))
    builder.UpdateEdge(edge, fitted, face, tolerance)
    deviation = pcurve_deviation(edge, face)
    if deviation > max(tolerance, gap * (1 + 1e-6)):  # farther from the 3-D curve than the file had it: keep the projection
        builder.UpdateEdge(edge, current, face, tolerance)
    elif deviation > tolerance:  # as far as the file had it (its own gap): the tolerance must say so
        raise_tolerance(edge, 1.01 * deviation)


def fit_to_curve(builder: Any, face: Any, edge: Any, allowed: float) -> float | None:
    r"""Refit the projected pcurve of a replaced edge on a curved analytic face where it strays from the edge's curve.

    ``ShapeFix_Edge.FixAddPCurve`` (``ShapeConstruct_ProjectCurveOnSurface``) interpolates a curve that is no
    isoline (an ellipse on a cylinder: :math:`v = v_0 + k\cos(u - u_0)`, not rational in the ellipse's angle)
    through a few points only: measured 1e-6 mm between them on a cut cylinder of radius 2, so OpenCascade's volume
    of the round trip native -> nurbs -> native was 2.7e-6 off (the file's own boolean: 2.7e-10).  Here the exact
    parameters of the 3-D curve's points on the surface (``ShapeAnalysis_Surface.NextValueOfUV`` from the projected
    pcurve, so the same turn of a periodic surface is kept) are fitted by :func:`rbcad.occ.convert.pcurves.fit_pcurve` when the
    projection strays more than ``allowed`` at 257 points.  Returns the new pcurve's distance, or None if kept.
    """

    current = stored_pcurves(edge, face)[0]
    curve = BRep_Tool.Curve_s(edge, 0.0, 0.0)
    if current is None or curve is None or isinstance(current, Geom2d_Line):
        return None
    surface = BRep_Tool.Surface_s(face)
    first, last = (float(t) for t in BRep_Tool.Range_s(edge))
    analysis = ShapeAnalysis_Surface(surface)
    periods = (surface.UPeriod() if surface.IsUPeriodic() else 0.0, surface.VPeriod() if surface.IsVPeriodic() else 0.0)

    def target(ts: np.ndarray) -> np.ndarray:
        out = np.empty((len(ts), 2))
        guesses = np.array([current.Value(float(t)).Coord() for t in ts])
        at_pole = _at_poles(surface, guesses)
        order = range(len(ts))
        if at_pole[0].any():  # from the other end: beside a pole the projection's u is anything
            order = range(len(ts) - 1, -1, -1)
        previous = None
        for k in order:
            guess = gp_Pnt2d(*guesses[k]) if previous is None or not at_pole.any() else previous
            found = analysis.NextValueOfUV(guess, curve.Value(float(ts[k])), 1e-15, -1.0)
            u, v = found.X(), found.Y()
            if periods[0]:  # the turn of the projected pcurve, not the one the surface's own range starts at
                u += round((guess.X() - u) / periods[0]) * periods[0]
            if periods[1]:
                v += round((guess.Y() - v) / periods[1]) * periods[1]
            out[k] = u, v
            previous = gp_Pnt2d(u, v)
        return _settled_at_poles(surface, out) if at_pole.any() else out

    ts = np.linspace(first, last, 257)
    stray = max(float(curve.Value(float(t)).Distance(surface.Value(*current.Value(float(t)).Coord()))) for t in ts)
    if stray <= allowed:
        return None
    fitted, error = fit_pcurve(target, first, last, np.array([first, last]), surface, allowed)
    if not error <= max(allowed, 1e-3 * stray):  # not a clear gain: keep the projection
        return None
    builder.UpdateEdge(edge, fitted, face, BRep_Tool.Tolerance_s(edge))
    return error


def order_seam_pcurves(builder: Any, face: Any) -> None:
    """Give each seam of ``face`` its two pcurves in the order that makes the face valid.

    A seam projected on a new periodic surface should get its second pcurve one period away
    (``ShapeFix_Edge.FixAddPCurve``), but which of the two belongs to the edge's FORWARD use depends on where the
    new surface's own seam lies, and when the old seam lies on the new surface's seam both can come out the same
    (measured on a converted filleted boss, docs/opencascade.md §24).  When the face is invalid, the pair is swapped
    (read on the FORWARD face, §22), or the second set one period either way, and the first order that makes the
    face valid is kept.
    """
    if BRepCheck_Analyzer(face).IsValid():
        return
    options = _seam_pcurve_orders(face)  # per seam: (edge, tolerance, [its pcurve pairs to try, as it is first])
    # every combination (a torus has two seams, which may both need it: at most 5 x 5 face checks)
    combinations = itertools.product(*(range(len(pairs)) for _, _, pairs in options)) if len(options) <= 2 else iter(())
    for choice in combinations:
        if not any(choice):
            continue  # as it is: invalid
        for (edge, tolerance, pairs), k in zip(options, choice):
            builder.UpdateEdge(edge, pairs[k][0], pairs[k][1], face, tolerance)
        if BRepCheck_Analyzer(face).IsValid():
            return
    for edge, tolerance, pairs in options:
        builder.UpdateEdge(edge, pairs[0][0], pairs[0][1], face, tolerance)


def _seam_pcurve_orders(face: Any) -> list[tuple[Any, float, list[tuple[Any, Any]]]]:
    """Each FORWARD seam of ``face`` with its tolerance and the pcurve pairs to try: as it is, swapped, and (when both
    landed on the same side) the second one period either way."""
    explorer = TopExp_Explorer(face, TopAbs_EDGE)
    seams = []
    while explorer.More():
        edge = topods_edge(explorer.Current())
        if BRep_Tool.IsClosed_s(edge, face) and edge.Orientation() == TopAbs_FORWARD:
            seams.append(edge)
        explorer.Next()
    surface = BRep_Tool.Surface_s(face)
    shifts = [(surface.UPeriod(), 0.0)] if surface.IsUPeriodic() else []
    shifts += [(0.0, surface.VPeriod())] if surface.IsVPeriodic() else []
    options = []
    for edge in seams:
        first, second = stored_pcurves(edge, face)
        if first is None or second is None:
            continue
        pairs = [(first, second), (second, first)]
        for du, dv in shifts:
            for sign in (1.0, -1.0):
                moved = first.Translated(gp_Vec2d(sign * du, sign * dv))
                pairs += [(first, moved), (moved, first)]
        options.append((edge, BRep_Tool.Tolerance_s(edge), pairs))
    return options
