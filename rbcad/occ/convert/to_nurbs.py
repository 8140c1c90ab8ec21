r"""Whole shapes to exact NURBS of one degree, topology kept: :func:`to_nurbs`.

Every 3-D curve becomes a ``Geom_BSplineCurve`` and every surface a ``Geom_BSplineSurface`` of degree ``p`` in each
direction, all weights positive: lines and planes elevated (the same parameter); circles and ellipses the arc of
:func:`rbcad.circles.angular.angle_arc` on the same parameter range, :math:`C + a\,x(t)\,X + b\,y(t)\,Y`
(:mod:`.nurbs_curves`); cylinders, cones, spheres, tori and revolutions the homogeneous tensor product of that arc
and their profile, :math:`H_{kj} = w_j\,[W_k\,c_j + X_k\,e_{1j} + Y_k\,e_{2j}]`, extrusions the basis curve times
an elevated line (:mod:`.nurbs_surfaces`); B-splines and Béziers of degree :math:`\le p` elevated exactly.  Rational
directions get the ``"measurable"`` knots (:mod:`rbcad.occ.representation`).  Each face keeps its parameter
rectangle, so isoline pcurves stay exact; the others are projected, kept or fitted (:mod:`.nurbs_pcurves`).  What
cannot be brought to degree ``p`` exactly is kept or approximated and counted in the report.  The design in full:
docs/conversion.md.
"""

from __future__ import annotations

import math
import time
from collections.abc import Callable
from dataclasses import asdict, dataclass, field
from typing import Any, NamedTuple

import numpy as np
from OCP.BRep import BRep_Builder, BRep_Tool
from OCP.BRepTools import BRepTools
from OCP.Geom import (
    Geom_BSplineCurve,
)
from OCP.ShapeBuild import ShapeBuild_Edge
from OCP.ShapeFix import ShapeFix_Edge
from OCP.TopAbs import TopAbs_EDGE, TopAbs_FACE, TopAbs_FORWARD
from OCP.TopExp import TopExp_Explorer
from OCP.TopLoc import TopLoc_Location

from rbcad._threads import one_blas_thread
from rbcad._validate import degree as valid_degree
from rbcad._validate import true_or_false
from rbcad.constants import DEFAULT_DEGREE, MAX_DEGREE
from rbcad.errors import ConversionError, OpenCascadeError, ShapeError
from rbcad.kernel.bspline import RationalBSpline
from rbcad.occ._compat import (
    IndexedMapOfShape,
    topods_edge,
    topods_face,
)
from rbcad.occ.convert.arcs import angle_of, clear_arc_caches
from rbcad.occ.convert.census import kind_counts, surface_kind
from rbcad.occ.convert.distances import curve_distance, surface_distance
from rbcad.occ.convert.nurbs_curves import convert_curve
from rbcad.occ.convert.nurbs_pcurves import (
    PcurveCensus,
    PcurveUse,
    fitted_faces,
    fitted_pcurve,
    iso_line,
    isocurve,
    keep_seam_order,
    map_pole_pcurve,
    nearest_copy,
    plane_pcurve,
    spans_the_face,
    transformation,
)
from rbcad.occ.convert.nurbs_pcurves import pcurve_census as pcurve_census_of
from rbcad.occ.convert.nurbs_surfaces import ConvertedSurface, convert_surface
from rbcad.occ.convert.pcurves import clear_fit_cache, pcurve_deviation, pcurve_gap_lengths
from rbcad.occ.convert.straight_pcurves import straight_pcurves_as_bsplines
from rbcad.occ.convert.tolerances import EXACT_TOLERANCE
from rbcad.occ.integrals import face_list
from rbcad.occ.measure import faces_size, occ_volume
from rbcad.occ.shapes import distinct, face_bounds, raise_tolerance, stored_pcurves, unwrap, working_copy
from rbcad.occ.verify import Measures, gap_slacks, measures_with
from rbcad.occ.verify import verify as verify_result

__all__ = ["to_nurbs", "NurbsResult", "NurbsReport", "FacePcurves", "MAX_NURBS_DEGREE", "clear_caches"]


#: the highest degree :func:`to_nurbs` makes (that of the stored optimal circles, :data:`rbcad.constants.MAX_DEGREE`).
MAX_NURBS_DEGREE = MAX_DEGREE


@dataclass(frozen=True)
class FacePcurves:
    """A face whose pcurves could not all be kept exact: which face (index among the distinct faces), its kind, how many
    pcurves were fitted, the fit's error (distance between the fitted and the mapped boundary, on the new surface) and
    the largest distance between those pcurves and their 3-D curves (which includes the file's own gap)."""

    face: int
    kind: str
    fitted: int
    fit_error: float
    deviation: float


@dataclass(frozen=True)
class NurbsReport:
    """What :func:`to_nurbs` did (lengths in model units, mm for shapes read from STEP).

    Attributes
    ----------
    degree : int
        The degree asked for.
    before, after : dict
        Count of each kind of curve and surface (:data:`rbcad.occ.convert.census.CURVE_KINDS`, ``SURFACE_KINDS``) over the
        distinct edges (degenerate ones left out) and faces.
    edges, faces : int
        Distinct edges (not degenerate) and faces.
    exact_edges, exact_faces : int
        Those now exact B-splines of degree ``degree``.
    kept : dict
        ``{"edges": n, "faces": n}`` left as they were: B-splines of a higher degree (no exact lowering exists).
    approximated : dict
        ``{"edges": n, "faces": n}`` converted by OpenCascade's ``GeomConvert`` without exactness (offset curves and
        surfaces, and whatever else is not a conic, an elementary surface, a revolution, an extrusion or a B-spline).
    max_distance, relative_distance : float
        The largest sampled distance from a converted curve or surface to the original (and back, for an
        approximated one), and that over ``size``.  One way is enough for an exact conversion: each point of the new
        surface lies on the old one, and the verification keeps each face's area span by span, so the new face
        covers the old one.
    pcurves, exact_pcurves : int
        Pcurves (a seam's two counted twice) and those as exact as before: within :data:`~rbcad.occ.convert.tolerances.EXACT_TOLERANCE` of the size,
        or of the gap the input had there (a file's edges can lie off their faces by its tolerance).
    pcurve_deviation, pcurve_deviation_before : float
        The largest sampled distance between a pcurve (on its surface) and its edge's 3-D curve, after and before.
    fitted_faces : list of FacePcurves
        Every face with a fitted (approximated) pcurve.
    size : float
        The model's size: the largest side of its faces' bounding box (:func:`rbcad.occ.measure.faces_size`).
    valid_before, valid_after : bool
        ``BRepCheck_Analyzer(shape).IsValid()``.
    volume_before, volume_after, area_before, area_after : float
        Volume and area integrated span by span (:mod:`rbcad.occ.integrals`: the reference, ~1e-15).
    occ_volume_before, occ_volume_after : float
        OpenCascade's own volume (``BRepGProp`` without eps: build123d's ``.volume``, CadQuery's ``.Volume()``); after:
        NaN where :func:`to_nurbs` was asked not to measure it (``measure_occ_volume=False``).
    seconds : float
        Time of the conversion: the copy, the new curves, surfaces and pcurves, the tolerances (not the measurements
        of this report).
    kept_degree : int
        The highest degree of the curves and surfaces kept (0 if none): ``degree`` at least that converts them too.
    """

    degree: int
    before: dict[str, int]
    after: dict[str, int]
    edges: int
    faces: int
    exact_edges: int
    exact_faces: int
    kept: dict[str, int]
    approximated: dict[str, int]
    max_distance: float
    relative_distance: float
    pcurves: int
    exact_pcurves: int
    pcurve_deviation: float
    pcurve_deviation_before: float
    fitted_faces: list[FacePcurves]
    size: float
    valid_before: bool
    valid_after: bool
    occ_volume_before: float
    occ_volume_after: float
    volume_before: float
    volume_after: float
    area_before: float
    area_after: float
    seconds: float = field(default=0.0)
    kept_degree: int = 0

    def as_dict(self) -> dict[str, Any]:
        """The report as a JSON-ready dict."""
        return asdict(self)


@dataclass(frozen=True)
class NurbsResult:
    """The converted shape (a ``TopoDS_Shape``), its report, and its faces' area and volume span by span (the check's)."""

    shape: Any
    report: NurbsReport
    measures: Measures | None = None


def clear_caches() -> None:
    """Forget every arc, angle table and fit matrix built so far (the benchmarks time cold runs, as in a fresh
    ``rbcad convert`` process)."""
    clear_arc_caches()
    clear_fit_cache()


def _identity(t: np.ndarray) -> np.ndarray:
    return t


@dataclass
class _NewCurve:
    """An edge's new 3-D curve: the edge and location to update, the curve, whether it keeps the old parameter."""

    edge: Any
    location: Any
    geom: Any
    same_parameter: bool
    status: str
    arc: RationalBSpline | None = None  # a converted circle's or ellipse's unit arc: its parameter map
    rows: tuple[np.ndarray, np.ndarray] | None = None  # (homogeneous rows, flat knots) of geom, when known


def _named(face: int | None, what: str, convert: Callable[..., Any], *arguments: Any) -> Any:
    """``convert(*arguments)``, whose failure names the face it was converting (its index) and what of it."""
    try:
        return convert(*arguments)
    except Exception as exc:
        detail = f"{what} cannot be converted: {type(exc).__name__}: {exc}"
        raise ConversionError(f"face {face}: {detail}" if face is not None else detail, face, detail) from exc


def _face_label(original: Any, work: Any) -> Callable[[int | None], str]:
    """How a verification failure names face ``k``: its index and its surface's kind before and after."""

    def name(k: int | None) -> str:
        if k is None:
            return "the shape"
        return f"face {k} ({surface_kind(face_list(original)[k])} -> {surface_kind(face_list(work)[k])})"

    return name


@dataclass
class _Conversion:
    """One conversion's state: the work shape's distinct edges and faces, the faces' old and new surfaces, every face's
    use of its edges (old pcurves read before anything changes), and the edges' old and new curves."""

    degree: int
    size: float
    edges: list[Any]
    faces: list[Any]
    edge_index: Any
    old_surfaces: list[tuple[Any, Any, tuple[float, float, float, float]]] = field(default_factory=list)
    new_surfaces: list[ConvertedSurface] = field(default_factory=list)
    uses: dict[int, list[PcurveUse]] = field(default_factory=dict)
    old_curves: dict[int, tuple[Any, float, float]] = field(default_factory=dict)
    new_curves: dict[int, _NewCurve] = field(default_factory=dict)
    fixer: Any = field(default_factory=ShapeFix_Edge)  # one of each for all the pcurves projected anew
    remover: Any = field(default_factory=ShapeBuild_Edge)

    @property
    def total(self) -> int:
        return len(self.edges) + len(self.faces)


def _conversion_of(work: Any, degree: int, size: float) -> _Conversion:
    edges = [topods_edge(e) for e in distinct(work, TopAbs_EDGE)]
    faces = [topods_face(f) for f in distinct(work, TopAbs_FACE)]
    edge_index = IndexedMapOfShape()
    for edge in edges:
        edge_index.Add(edge)
    return _Conversion(degree, size, edges, faces, edge_index)


def _edge_uses(c: _Conversion, j: int, face: Any) -> None:
    """Face ``j``'s use of each of its edges, with the pcurves as ``BRep_Builder`` stores them (docs/opencascade.md §22)."""
    seen: set[int] = set()
    explorer = TopExp_Explorer(face, TopAbs_EDGE)
    while explorer.More():
        edge = topods_edge(explorer.Current())
        i = c.edge_index.FindIndex(edge.Located(TopLoc_Location())) - 1
        if i not in seen:
            seen.add(i)
            seam = bool(BRep_Tool.IsClosed_s(edge, face))
            forward = topods_edge(edge.Oriented(TopAbs_FORWARD))
            first, second = stored_pcurves(edge, face)
            c.uses.setdefault(i, []).append(PcurveUse(j, forward, seam, first, second if seam else None))
        explorer.Next()


def _convert_surfaces(c: _Conversion, progress: Callable[[int, int], None] | None) -> None:
    """Every face's surface converted on its parameter box, and its uses of its edges read."""
    for j, face in enumerate(c.faces):
        location = TopLoc_Location()
        surface = BRep_Tool.Surface_s(face, location)
        bounds = face_bounds(face)
        c.old_surfaces.append((surface, location, bounds))
        c.new_surfaces.append(_named(j, surface_kind(face), convert_surface, surface, bounds, c.degree))
        _edge_uses(c, j, face)
        if progress is not None:
            progress(j + 1, c.total)


def _measure_input_gaps(c: _Conversion) -> float:
    """The input's own gaps between pcurves and 3-D curves (a measurement: its seconds are returned, not counted)."""
    measuring = time.perf_counter()
    for i, face_uses in c.uses.items():
        if not BRep_Tool.Degenerated_s(c.edges[i]):
            for use in face_uses:
                use.gap = pcurve_deviation(use.edge, c.faces[use.face])
    return time.perf_counter() - measuring


def _isocurve_edge(c: _Conversion, i: int, first: float, last: float) -> _NewCurve | None:
    """An isoline of a converted angular direction takes the new surface's isocurve (its pcurve then exact)."""
    for use in c.uses.get(i, []):
        converted = c.new_surfaces[use.face]
        line = iso_line(use.first_pcurve) if use.first_pcurve is not None else None
        if converted.status != "exact" or line is None or (converted.same_u, converted.same_v)[line[2]]:
            continue
        if not spans_the_face(line, first, last, c.old_surfaces[use.face][2]):
            continue  # the new surface's parameter map fixes only the ends of the face's range: inside it, the
            # isocurve would start and end elsewhere on the circle than the old edge (its pcurve is fitted)
        found = isocurve(converted.geom, line, first, last)
        if found is None:
            continue
        iso, iso_rows = found
        use_location = TopLoc_Location()
        BRep_Tool.Curve_s(use.edge, use_location, 0.0, 0.0)
        move = transformation(use_location.Inverted().Multiplied(c.old_surfaces[use.face][1]))
        if move is not None:
            iso.Transform(move)
        return _NewCurve(use.edge, use_location, iso, False, "exact", rows=iso_rows if move is None else None)
    return None


def _convert_curves(c: _Conversion, progress: Callable[[int, int], None] | None) -> None:
    """Every edge's 3-D curve: an isocurve of its face's new surface where it is an isoline, else converted itself."""
    for i, edge in enumerate(c.edges):
        if BRep_Tool.Degenerated_s(edge):
            continue
        first, last = BRep_Tool.Range_s(edge)
        location = TopLoc_Location()
        curve = BRep_Tool.Curve_s(edge, location, 0.0, 0.0)
        if curve is None:
            continue
        c.old_curves[i] = (curve, first, last)
        made = _isocurve_edge(c, i, first, last)
        if made is None:
            face_of_edge = c.uses[i][0].face if c.uses.get(i) else None
            converted = _named(face_of_edge, "an edge's curve", convert_curve, curve, first, last, c.degree)
            made = _NewCurve(edge, location, converted.geom, converted.same_parameter, converted.status, converted.arc, converted.rows)
        c.new_curves[i] = made
        if progress is not None:
            progress(len(c.faces) + i + 1, c.total)


def _replace_geometry(builder: Any, c: _Conversion) -> None:
    for j, face in enumerate(c.faces):
        if c.new_surfaces[j].status != "kept":
            builder.UpdateFace(face, c.new_surfaces[j].geom, c.old_surfaces[j][1], BRep_Tool.Tolerance_s(face))
    for made in c.new_curves.values():
        if made.status != "kept":
            builder.UpdateEdge(made.edge, made.geom, made.location, BRep_Tool.Tolerance_s(made.edge))


def _keep_old_pcurve(builder: Any, use: PcurveUse, face: Any, tolerance: float) -> None:
    """The old pcurve (both of a seam's), keyed to the new surface."""
    if use.seam:
        builder.UpdateEdge(use.edge, use.first_pcurve, use.second_pcurve, face, tolerance)
    else:
        builder.UpdateEdge(use.edge, use.first_pcurve, face, tolerance)


def _plane_pcurve_of(builder: Any, c: _Conversion, i: int, use: PcurveUse, face: Any, tolerance: float) -> None:
    """On a plane: the affine projection of the new 3-D curve's poles (exact)."""
    converted = c.new_surfaces[use.face]
    curve_location = TopLoc_Location()
    curve = BRep_Tool.Curve_s(use.edge, curve_location, 0.0, 0.0)
    to_plane = transformation(c.old_surfaces[use.face][1].Inverted().Multiplied(curve_location))
    if not isinstance(curve, Geom_BSplineCurve):  # a kept curve of another kind: cannot happen (all are B-splines)
        raise OpenCascadeError(f"edge {i} has no B-spline curve after conversion ({type(curve).__name__})")
    known = c.new_curves[i].rows if i in c.new_curves and c.new_curves[i].status != "kept" else None
    builder.UpdateEdge(use.edge, plane_pcurve(curve, to_plane, converted.planar, known), face, tolerance)


def _refit_pcurve(builder: Any, c: _Conversion, i: int, use: PcurveUse, face: Any, tolerance: float) -> float | None:
    """A pcurve that no longer fits: fitted to the edge on the new surface, else projected as shape healing does (a
    seam's pair ordered, a copy moved to the nearest period).  Returns the fit's error (NaN for a projection), or
    ``None`` when the old pcurve still fits."""
    converted = c.new_surfaces[use.face]
    allowed = EXACT_TOLERANCE * max(c.size, 1e-300)
    if use.first_pcurve is not None:
        deviation = pcurve_deviation(use.edge, face)
        if deviation <= allowed:
            # exact at the model's size, but maybe past the file's own tolerance (as1_motor.step: a line 1.14e-7 mm
            # off a degree-5 arc on an edge of 1e-7 mm, a 209 m model): the tolerance covers it, as a fitted one's
            if deviation > BRep_Tool.Tolerance_s(use.edge):
                raise_tolerance(use.edge, 1.5 * deviation)
            return None
    fitted = None
    if not use.seam and converted.invertible:
        made = c.new_curves.get(i)
        same = made is None or made.same_parameter or made.status == "kept"
        old_parameter = _identity if same else (angle_of(made.arc) if made is not None and made.arc is not None else None)
        old_surface, old_location, _ = c.old_surfaces[use.face]
        fitted = fitted_pcurve(use, converted, old_surface, old_location, allowed, old_parameter)
    if fitted is not None:
        builder.UpdateEdge(use.edge, fitted[0], face, tolerance)
        return fitted[1]
    c.remover.RemovePCurve(use.edge, face)
    c.fixer.FixAddPCurve(use.edge, face, use.seam)
    if use.seam:
        keep_seam_order(builder, use, face, converted, tolerance)
    else:
        nearest_copy(builder, use, face, converted, tolerance)
    return math.nan


def _rebuild_pcurve(builder: Any, c: _Conversion, i: int, use: PcurveUse, degenerate: bool) -> float | None:
    """Face ``use.face``'s pcurve of edge ``i`` on its new surface: kept where the surface and the edge's parameter
    are as they were, projected on a plane, else kept if it still fits or refitted.  Returns a fit's error or ``None``."""
    face, converted = c.faces[use.face], c.new_surfaces[use.face]
    tolerance = BRep_Tool.Tolerance_s(use.edge)
    changed = i in c.new_curves and c.new_curves[i].status != "kept" and not c.new_curves[i].same_parameter
    unchanged = (converted.same_u and converted.same_v) or converted.status == "kept"
    if unchanged and not changed and converted.planar is None:
        if converted.status != "kept" and use.first_pcurve is not None:  # the same pcurve, keyed to the new surface
            _keep_old_pcurve(builder, use, face, tolerance)
        return None  # the surface and the edge's parameter are as they were: so is the pcurve (exact or not)
    if converted.planar is not None and not degenerate and converted.status != "kept":
        _plane_pcurve_of(builder, c, i, use, face, tolerance)
        return None
    if use.first_pcurve is not None:  # the old pcurve, keyed to the new surface: kept if it still fits
        _keep_old_pcurve(builder, use, face, tolerance)
    return None if degenerate else _refit_pcurve(builder, c, i, use, face, tolerance)


def _rebuild_pcurves(builder: Any, c: _Conversion) -> dict[tuple[int, int], float]:
    """Every pcurve on its face's new surface; the fits' errors by (edge, face)."""
    fit_errors: dict[tuple[int, int], float] = {}
    for i, face_uses in c.uses.items():
        degenerate = BRep_Tool.Degenerated_s(c.edges[i])
        # UpdateEdge gives a degenerated edge's pcurve the range of its 3-D curve, and it has none: (-1e100, 1e100)
        # on an edge of a periodic surface (docs/opencascade.md §28); its own range is put back below
        ranges = [BRep_Tool.Range_s(use.edge, c.faces[use.face]) for use in face_uses] if degenerate else []
        for use in face_uses:
            error = _rebuild_pcurve(builder, c, i, use, degenerate)
            if error is not None:
                fit_errors[(i, use.face)] = error
        for use, (first, last) in zip(face_uses, ranges):
            map_pole_pcurve(builder, use, c.faces[use.face], c.new_surfaces[use.face], first, last)
            builder.Range(use.edge, c.faces[use.face], first, last)
    return fit_errors


def _largest_distance(c: _Conversion) -> float:
    """The largest sampled distance between a converted surface or curve and its original (both ways where approximated)."""
    distance = 0.0
    for j, converted in enumerate(c.new_surfaces):
        if converted.status != "kept":
            old, _, bounds = c.old_surfaces[j]
            same_parameter, both_ways = converted.same_u and converted.same_v, converted.status == "approximated"
            distance = max(distance, surface_distance(old, converted.geom, bounds, same_parameter, both_ways))
    for i, (curve, first, last) in c.old_curves.items():
        if c.new_curves[i].status != "kept":
            new = BRep_Tool.Curve_s(c.edges[i], TopLoc_Location(), 0.0, 0.0)
            distance = max(distance, curve_distance(curve, new, first, last, c.new_curves[i].status == "approximated"))
    return distance


class _Input(NamedTuple):
    """The input as measured before anything changes."""

    kinds: dict[str, int]
    measures: Measures
    occ_volume: float
    gap_lengths: np.ndarray | None  # pcurve_gap_lengths when verifying: read before ``copy=False`` changes the shape
    size: float


def _report(
    c: _Conversion, given: _Input, work: Any, after: tuple[Measures, float], pcurve_census: PcurveCensus, **more: Any
) -> NurbsReport:
    """The report of conversion ``c`` of the input ``given`` into ``work`` (measured ``after``)."""
    measured_after, occ_after = after
    before = given.measures
    statuses_e = [made.status for made in c.new_curves.values()]
    statuses_f = [s.status for s in c.new_surfaces]
    kept_degree = _kept_degree(
        [m.geom for m in c.new_curves.values() if m.status == "kept"], [f.geom for f in c.new_surfaces if f.status == "kept"]
    )
    return NurbsReport(
        degree=c.degree,
        before=given.kinds,
        after=kind_counts(work),
        edges=len(c.new_curves),
        faces=len(c.faces),
        exact_edges=statuses_e.count("exact"),
        exact_faces=statuses_f.count("exact"),
        kept={"edges": statuses_e.count("kept"), "faces": statuses_f.count("kept")},
        approximated={"edges": statuses_e.count("approximated"), "faces": statuses_f.count("approximated")},
        relative_distance=more["max_distance"] / c.size if c.size > 0 else 0.0,
        pcurves=pcurve_census.pcurves,
        exact_pcurves=pcurve_census.exact_pcurves,
        pcurve_deviation=pcurve_census.largest_deviation,
        pcurve_deviation_before=pcurve_census.gap_before,
        size=c.size,
        valid_before=before.valid,
        valid_after=measured_after.valid,
        occ_volume_before=given.occ_volume,
        occ_volume_after=occ_after,
        volume_before=before.volume,
        volume_after=measured_after.volume,
        area_before=before.area,
        area_after=measured_after.area,
        kept_degree=kept_degree,
        **more,
    )


@one_blas_thread
def to_nurbs(
    shape: Any,
    degree: int = DEFAULT_DEGREE,
    *,
    copy: bool = True,
    verify: bool = True,
    progress: Callable[[int, int], None] | None = None,
    measure_occ_volume: bool = True,
) -> NurbsResult:
    r"""Every curve and surface of ``shape`` as an exact B-spline of ``degree`` (each direction), topology kept.

    Parameters
    ----------
    shape : TopoDS_Shape or build123d / CadQuery shape
        Any shape: solid, shell, compound, an assembly read from STEP.  Not modified (unless ``copy=False``).
    degree : int
        :data:`~rbcad.constants.MIN_DEGREE` .. :data:`MAX_NURBS_DEGREE` (default 8: OpenCascade's own integrals of the result are
        right to ~1e-15, :mod:`rbcad.occ.representation`).
    copy : bool
        ``False`` replaces the geometry of ``shape`` itself (the STEP converter does so, keeping an XCAF document's
        names and colours, which point at its sub-shapes).
    verify : bool
        Check the result against the input (:func:`rbcad.occ.verify.verify`: valid if the input was, every face's
        area and volume span by span within 1e-9, no face lost) and raise if it fails; measure the distance between
        every converted curve and surface and its original (both ways, sampled), reported in
        :attr:`NurbsReport.max_distance`.  ``False`` skips both (0 is reported as the distance).
    progress : callable, optional
        Called as ``progress(done, total)`` over the faces and edges.
    measure_occ_volume : bool
        ``False`` leaves OpenCascade's own volume of the result out of the report (NaN as
        :attr:`NurbsReport.occ_volume_after`), for a caller that measures it beside other work (``rbcad convert``:
        while it writes the file and reads it back, :func:`rbcad._forked.start_call`).

    Returns
    -------
    NurbsResult
        The new shape and its :class:`NurbsReport`.

    Raises
    ------
    ParameterRangeError
        ``degree`` is not an integer in [2, 12]; ``copy``, ``verify`` or ``measure_occ_volume`` is not True or False.
    ShapeError
        ``shape`` is not an OpenCascade shape, or is null.
    OpenCascadeError
        OpenCascade refused to copy or update the shape.
    ConversionError
        ``verify`` and the result fails its check: the message names the face and what changed.
    """

    p = valid_degree("degree", degree)
    copy, verify, measure_occ_volume = (
        true_or_false(n, v) for n, v in (("copy", copy), ("verify", verify), ("measure_occ_volume", measure_occ_volume))
    )
    original = unwrap(shape)
    before = kind_counts(original)
    # the input's pcurve gaps are read before ``copy=False`` changes the shape
    measured_before, (occ_before, gaps_before) = measures_with(
        original, lambda: occ_volume(original), lambda: pcurve_gap_lengths(original) if verify else None
    )
    given = _Input(before, measured_before, occ_before, gaps_before, faces_size(original))
    started = time.perf_counter()
    work = working_copy(original) if copy else original
    c = _conversion_of(work, p, given.size)
    try:
        _convert_surfaces(c, progress)
        measuring = _measure_input_gaps(c)
        _convert_curves(c, progress)
        builder = BRep_Builder()
        _replace_geometry(builder, c)
        fit_errors = _rebuild_pcurves(builder, c)
        BRepTools.RemoveUnusedPCurves_s(work)
        straight_pcurves_as_bsplines(c.faces)  # which the STEP reader keeps where they are (§33)
        by_face = fitted_faces(fit_errors, c.uses, c.faces)
        for face in c.faces:
            BRepTools.UpdateFaceUVPoints_s(face)
        seconds = time.perf_counter() - started - measuring
        pcurve_census = pcurve_census_of(c.uses, c.edges, c.faces, c.size)
    except (OpenCascadeError, ShapeError, ConversionError):
        raise
    except Exception as exc:
        raise OpenCascadeError(f"converting the shape to NURBS failed: {type(exc).__name__}: {exc}") from exc
    measured_after, (occ_after, distance) = measures_with(
        work, lambda: occ_volume(work) if measure_occ_volume else math.nan, lambda: _largest_distance(c) if verify else 0.0
    )
    if verify:
        # the input's own pcurves off its edges: the faces' measures before are known only to that (gap_slacks)
        area_slack, volume_slack = gap_slacks(gaps_before, work, measured_before) if gaps_before is not None else (0.0, 0.0)
        label = _face_label(original, work)
        verify_result(measured_before, work, name=label, area_slack=area_slack, volume_slack=volume_slack, got=measured_after)
    faces_fitted = [
        FacePcurves(j, surface_kind(c.faces[j]), len(d), max(e for e, _ in d), max(g for _, g in d)) for j, d in sorted(by_face.items())
    ]
    report = _report(
        c, given, work, (measured_after, occ_after), pcurve_census, max_distance=distance, fitted_faces=faces_fitted, seconds=seconds
    )
    return NurbsResult(work, report, measured_after)


def _kept_degree(curves: list[Any], surfaces: list[Any]) -> int:
    """The highest degree of the B-spline curves and surfaces that were kept (0 for none)."""
    degrees = [c.Degree() for c in curves if hasattr(c, "Degree")]
    degrees += [max(f.UDegree(), f.VDegree()) for f in surfaces if hasattr(f, "UDegree")]
    return max(degrees, default=0)
