r"""B-spline geometry that is exactly analytic, replaced by OpenCascade's native curves and surfaces: :func:`to_native`.

Every B-spline edge certified a circle (:func:`rbcad.analysis.recognize.classify_circle`, relative ``tol``), an
ellipse (:func:`rbcad.analysis.conics.classify_conic`) or a line (collinear poles) takes a ``Geom_Circle``,
``Geom_Ellipse`` or ``Geom_Line`` (:mod:`.native_curves`); an edge between a plane and a coaxial surface of revolution
takes the circle they meet in; every B-spline, extrusion or revolution face within ``tol`` x its size of a plane,
cylinder, cone, sphere or torus takes it (:mod:`.native_surfaces`); the pcurves of what changed are rebuilt
(:mod:`.native_pcurves`).  Topology, vertices and edge directions are kept; a face whose conversion comes out invalid
is redone kept as it was; the result is checked against the input (:func:`rbcad.occ.verify.verify`: areas and
volumes span by span within ``max(1e-9, tol)``) before it is returned.  Lengths in model units (mm from STEP).
The design in full, and what is not replaced and why: docs/conversion.md.
"""

from __future__ import annotations

import time
from collections.abc import Collection
from dataclasses import asdict, dataclass, field, replace
from typing import Any, NamedTuple

import numpy as np
from OCP.BRep import BRep_Builder, BRep_Tool
from OCP.BRepTools import BRepTools
from OCP.Geom import (
    Geom_BSplineCurve,
    Geom_Line,
)
from OCP.ShapeBuild import ShapeBuild_Edge
from OCP.ShapeFix import ShapeFix_Edge
from OCP.TopAbs import TopAbs_EDGE, TopAbs_FACE
from OCP.TopExp import TopExp_Explorer
from OCP.TopLoc import TopLoc_Location

from rbcad._threads import one_blas_thread
from rbcad._validate import relative_tolerance
from rbcad.constants import CHECK_TOLERANCE
from rbcad.errors import OpenCascadeError
from rbcad.occ._compat import (
    IndexedMapOfShape,
    topods_edge,
    topods_face,
)
from rbcad.occ.convert.census import kind_counts, surface_kind
from rbcad.occ.convert.edge_bounded import edge_bounded_measures
from rbcad.occ.convert.native_curves import Replacement, curve_replacement, intersection_circle
from rbcad.occ.convert.native_pcurves import (
    Boundary,
    degenerate_links,
    degenerate_pcurves,
    fit_to_curve,
    fit_to_old_boundary,
    fix_periodic_pcurves,
    is_replaced,
    keeps_boundary,
    old_boundary,
    order_seam_pcurves,
)
from rbcad.occ.convert.native_surfaces import has_degenerate_edge, is_elementary_face, is_singular, surface_replacement
from rbcad.occ.convert.pcurves import pcurve_deviation, pcurve_gap_lengths
from rbcad.occ.convert.tolerances import EXACT_TOLERANCE, MAX_TOLERANCE
from rbcad.occ.integrals import face_list
from rbcad.occ.measure import faces_size, occ_volume
from rbcad.occ.shapes import distinct, is_valid, raise_tolerance, unwrap, working_copy
from rbcad.occ.verify import GAP_SLACK_LIMIT, VERIFY_TOLERANCE, Measures, displacement_slack, gap_slacks, measures_with, verify

__all__ = ["to_native", "NativeResult", "NativeReport"]


@dataclass(frozen=True)
class NativeReport:
    """What :func:`to_native` did (lengths in model units, mm for shapes read from STEP).

    Attributes
    ----------
    before, after : dict
        Count of each kind in :data:`~rbcad.occ.convert.census.CURVE_KINDS` and :data:`~rbcad.occ.convert.census.SURFACE_KINDS` over the distinct edges
        (degenerate ones left out) and faces.
    curves_replaced, surfaces_replaced : int
        Distinct edges and faces whose geometry was replaced.
    curves_from_faces : int
        Of ``curves_replaced``, the B-spline edges that are no exact circle themselves (as1-oc-214.stp's polynomial
        near-circle arcs: no polynomial is a circle) but lie, within their own tolerance, on the circle in which their plane and coaxial cylinder, cone, sphere or torus
        meet, and now lie on it exactly (see :func:`~rbcad.occ.convert.native_curves.intersection_circle`).
    max_displacement : float
        The largest sampled distance from a replaced curve or surface to its replacement (0 if none).
    relative_displacement : float
        ``max_displacement`` / ``size``.
    size : float
        The model's size: the largest side of its faces' bounding box (:func:`rbcad.occ.measure.faces_size`).
    pcurve_deviation : float
        The largest sampled distance between a rebuilt pcurve (on its surface) and its edge's 3-D curve at the same
        parameter (23 points per pcurve, as ``BRepCheck`` samples).
    valid_before, valid_after : bool
        ``BRepCheck_Analyzer(shape).IsValid()``.
    occ_volume_before, occ_volume_after : float
        OpenCascade's own volume (``BRepGProp.VolumeProperties`` without eps).
    volume_before, volume_after, area_before, area_after : float
        Volume and area integrated span by span (:mod:`rbcad.occ.integrals`, ~1e-15).
    tolerance : float
        The relative tolerance ``tol`` the conversion used.
    seconds : float
        Wall-clock seconds of the conversion itself (recognition, updates, and the retries of faces left invalid),
        without the measures before and after.
    edge_bounded_faces : int
        Faces whose pcurves lay off their 3-D edges by more than the check may excuse and whose result was checked
        against the face as its edges bound it (:mod:`rbcad.occ.convert.edge_bounded`); ``area_before`` and
        ``volume_before`` count those faces so (what the result was checked against).
    pcurve_area_before : float
        The input's area with every face as its pcurves bound it (``area_before`` when ``edge_bounded_faces`` is 0).
    """

    before: dict[str, int]
    after: dict[str, int]
    curves_replaced: int
    surfaces_replaced: int
    max_displacement: float
    relative_displacement: float
    size: float
    valid_before: bool
    valid_after: bool
    occ_volume_before: float
    occ_volume_after: float
    volume_before: float
    volume_after: float
    pcurve_deviation: float = 0.0
    tolerance: float = field(default=CHECK_TOLERANCE)
    curves_from_faces: int = 0
    area_before: float = 0.0
    area_after: float = 0.0
    seconds: float = 0.0
    edge_bounded_faces: int = 0
    pcurve_area_before: float = 0.0

    def as_dict(self) -> dict[str, Any]:
        """The report as a JSON-ready dict."""
        return asdict(self)


@dataclass(frozen=True)
class NativeResult:
    """The converted shape (a ``TopoDS_Shape``; the input itself when nothing was replaced), its report, and its faces'
    area and volume span by span (the check's)."""

    shape: Any
    report: NativeReport
    measures: Measures | None = None


def _occ_volume(shape: Any) -> float:
    return occ_volume(shape)


def _face_label(faces: list[Any]) -> Any:
    """How a verification failure names face ``k``: its index and its surface's kind after the conversion."""
    return lambda k: "the shape" if k is None else f"face {k} (now a {surface_kind(faces[k])})"


def _invalid_changes(
    work: Any, faces: list[Any], surface_new: dict[int, Any], curve_new: dict[int, Any], faces_of: dict[int, set[int]]
) -> tuple[set[int], set[int]]:
    """What to undo when ``work`` came out invalid: the faces given a new surface that are not valid on their own, and
    the replaced edges of the faces that kept their surface and are not valid (their new curves made them so)."""
    if is_valid(work):
        return set(), set()
    touched = set(surface_new) | {j for i in curve_new for j in faces_of.get(i, ())}
    bad = {j for j in touched if not is_valid(faces[j])}
    kept = bad - set(surface_new)
    return bad & set(surface_new), {i for i in curve_new if faces_of.get(i, set()) & kept}


class _Input(NamedTuple):
    """The input as measured before anything changes."""

    kinds: dict[str, int]
    measures: Measures
    occ_volume: float
    gap_lengths: np.ndarray  # pcurve_gap_lengths: read before ``copy=False`` changes the shape
    size: float
    edge_bounded: dict[int, tuple[float, float]]  # faces whose gaps exceed what they may excuse, as their edges bound them


def _measured_input(original: Any) -> _Input:
    measured, (occ_volume, gap_lengths) = measures_with(original, lambda: _occ_volume(original), lambda: pcurve_gap_lengths(original))
    size = faces_size(original)
    # a face whose pcurves lie off its edges by more than GAP_SLACK_LIMIT may excuse is also measured as its 3-D edges
    # bound it (its curves on its surface within what rbcad check calls exact, each refit to a few ulps)
    sloppy = [int(k) for k in np.flatnonzero(gap_lengths > GAP_SLACK_LIMIT * measured.area)]
    bounded = edge_bounded_measures(original, sloppy, CHECK_TOLERANCE * size, EXACT_TOLERANCE * max(size, 1e-300))
    return _Input(kind_counts(original), measured, occ_volume, gap_lengths, size, bounded)


@dataclass
class _Recognised:
    """What is recognised is the same in every attempt (a copy's edges and faces come in the same order): found once."""

    curves: dict[int, Replacement | None] = field(default_factory=dict)
    surfaces: dict[int, tuple[Any, float] | None] = field(default_factory=dict)
    circles: dict[tuple[int, tuple[int, ...]], Replacement | None] = field(default_factory=dict)
    excluded: set[int] = field(default_factory=set)  # faces whose conversion came out invalid: kept next time
    kept_edges: set[int] = field(default_factory=set)  # edges of kept faces that came out invalid: curves kept next time


@dataclass
class _Plan:
    """One attempt's replacements: the distinct edges and faces of the work copy and the new geometry of each."""

    edges: list[Any]
    faces: list[Any]
    edge_index: Any
    faces_of: dict[int, set[int]]  # edge -> the faces it bounds
    curve_new: dict[int, Replacement] = field(default_factory=dict)
    surface_new: dict[int, tuple[Any, float]] = field(default_factory=dict)
    from_faces: int = 0  # curves that are the circle their faces meet in

    @property
    def displacement(self) -> float:
        return max([c.displacement for c in self.curve_new.values()] + [s[1] for s in self.surface_new.values()] + [0.0])

    def all_elementary(self, around: Collection[int]) -> bool:
        """Whether every face in ``around`` is elementary afterwards (given a new surface, or one already)."""
        return all(j in self.surface_new or is_elementary_face(self.faces[j]) for j in around)


def _distinct_parts(work: Any) -> _Plan:
    edges = [topods_edge(e) for e in distinct(work, TopAbs_EDGE)]
    faces = [topods_face(f) for f in distinct(work, TopAbs_FACE)]
    edge_index = IndexedMapOfShape()
    for edge in edges:
        edge_index.Add(edge)
    faces_of: dict[int, set[int]] = {}
    for j, face in enumerate(faces):
        explorer = TopExp_Explorer(face, TopAbs_EDGE)
        while explorer.More():
            faces_of.setdefault(edge_index.FindIndex(explorer.Current().Located(TopLoc_Location())) - 1, set()).add(j)
            explorer.Next()
    return _Plan(edges, faces, edge_index, faces_of)


def _recognise(plan: _Plan, found: _Recognised, tol: float) -> None:
    """The native curve of every edge and surface of every face that has one (not those the attempts excluded)."""
    for i, edge in enumerate(plan.edges):
        if i not in found.curves:
            found.curves[i] = curve_replacement(edge, tol)
        curve = found.curves[i] if i not in found.kept_edges else None
        if curve is not None:
            plan.curve_new[i] = curve
    for j, face in enumerate(plan.faces):
        if j not in found.surfaces:
            found.surfaces[j] = surface_replacement(face, tol)
        surface = found.surfaces[j]
        if surface is not None and j not in found.excluded:
            plan.surface_new[j] = surface


def _keep_what_would_become_approximate(plan: _Plan) -> None:
    """A face with a degenerate edge (a disc's centre, a sphere's pole, a cone's apex) keeps its surface: the new
    surface would need that edge's pcurve rebuilt without a 3-D curve to project (a plane cannot have one at all).  An
    edge changes its curve only when every face it bounds is elementary afterwards: on a kept B-spline face (or an
    extrusion or revolution of the B-spline) its exact pcurve, an isoline, would become a projected approximation,
    and OpenCascade's integrals with it."""
    for j in [j for j in plan.surface_new if has_degenerate_edge(plan.faces[j]) and not is_singular(plan.surface_new[j][0])]:
        del plan.surface_new[j]
    for i in [i for i in plan.curve_new if not plan.all_elementary(plan.faces_of.get(i, ()))]:
        del plan.curve_new[i]


def _circles_where_faces_meet(plan: _Plan, found: _Recognised, tol: float) -> None:
    """A B-spline edge left between a plane and a coaxial surface of revolution: the circle they meet in."""
    for i, edge in enumerate(plan.edges):
        around = plan.faces_of.get(i, set())
        if i in found.kept_edges or not around or not plan.all_elementary(around):
            continue
        geom = None if BRep_Tool.Degenerated_s(edge) else BRep_Tool.Curve_s(edge, 0.0, 0.0)
        if not isinstance(geom, Geom_BSplineCurve):
            continue
        # a rational circle or ellipse certified exact, and any line, stay as found; a polynomial arc that a loose
        # tol certifies still takes the circle its faces meet in, which closes the solid exactly
        if i in plan.curve_new and (geom.IsRational() or isinstance(plan.curve_new[i].curve, Geom_Line)):
            continue
        met = [plan.surface_new[j][0] if j in plan.surface_new else BRep_Tool.Surface_s(plan.faces[j]) for j in sorted(around)]
        key = (i, tuple(j for j in sorted(around) if j in plan.surface_new))
        if key not in found.circles:
            found.circles[key] = intersection_circle(edge, met, tol)
        circle = found.circles[key]
        if circle is not None:
            plan.curve_new[i] = circle
            plan.from_faces += 1


def _planned(work: Any, found: _Recognised, tol: float) -> _Plan:
    plan = _distinct_parts(work)
    _recognise(plan, found, tol)
    _keep_what_would_become_approximate(plan)
    _circles_where_faces_meet(plan, found, tol)
    return plan


class _Rebuild(NamedTuple):
    """The pcurves one attempt rebuilds: every (face, edge as the face holds it, is it a seam), read before anything
    changes, with the old pcurve's gap to its edge and the old boundary it is fitted to (or None)."""

    todo: list[tuple[Any, Any, bool]]
    seam_faces: set[int]  # faces a seam of which is projected anew (its pair may come out swapped, §29)
    links: dict[int, Any]  # degenerate_links of the new faces with a degenerate edge
    old_gaps: list[float]
    boundaries: list[Boundary | None]


def _pcurves_to_rebuild(plan: _Plan, tol: float, size: float) -> _Rebuild:
    """An edge on a face that gets a new surface, or that gets a new curve on a face that keeps its surface, has its new
    pcurve fitted to the old boundary (the old pcurve on the old surface), not projected from its 3-D curve, which a
    file may have off the face — when the edge keeps its curve, or when its new curve (the old one within the
    tolerance) lies off the face as the old did (bug32745_pmi1.stp: two B-spline edges of a cone's face, their
    pcurves 2.25e-3 mm off them within their tolerance, become lines; projected, the face's area moved by 2.6e-6)."""
    todo: list[tuple[Any, Any, bool]] = []
    seam_faces: set[int] = set()
    for j, face in enumerate(plan.faces):
        done: set[int] = set()
        explorer = TopExp_Explorer(face, TopAbs_EDGE)
        while explorer.More():
            edge = topods_edge(explorer.Current())
            i = plan.edge_index.FindIndex(edge.Located(TopLoc_Location())) - 1
            if i not in done and (j in plan.surface_new or i in plan.curve_new) and not BRep_Tool.Degenerated_s(edge):
                done.add(i)
                todo.append((face, edge, bool(BRep_Tool.IsClosed_s(edge, face))))
                if todo[-1][2]:
                    seam_faces.add(j)
            explorer.Next()
    links = {j: degenerate_links(plan.faces[j]) for j in plan.surface_new if has_degenerate_edge(plan.faces[j])}
    replaced_faces = {id(plan.faces[j]) for j in plan.surface_new}
    old_gaps = [pcurve_deviation(edge, face) for face, edge, _ in todo]
    boundaries = [
        old_boundary(face, edge, is_replaced(edge, plan.edge_index, plan.curve_new))
        if not seam
        and (id(face) in replaced_faces or is_replaced(edge, plan.edge_index, plan.curve_new))
        and keeps_boundary(edge, plan.edge_index, plan.curve_new, gap, tol * size)
        else None
        for (face, edge, seam), gap in zip(todo, old_gaps)
    ]
    return _Rebuild(todo, seam_faces, links, old_gaps, boundaries)


def _replace_geometry(builder: Any, plan: _Plan, rebuild: _Rebuild) -> None:
    """The new surfaces and curves in place, the old pcurves of replaced edges on kept faces removed (not
    FixRemovePCurve: it keeps good ones)."""
    for j, (analytic, _) in plan.surface_new.items():
        face = plan.faces[j]
        builder.UpdateFace(face, analytic, TopLoc_Location(), BRep_Tool.Tolerance_s(face))
    remover = ShapeBuild_Edge()
    for face, edge, _ in rebuild.todo:
        remover.RemovePCurve(edge, face)
    for i, replacement in plan.curve_new.items():
        edge = plan.edges[i]
        builder.UpdateEdge(edge, replacement.curve, BRep_Tool.Tolerance_s(edge))
        builder.Range(edge, replacement.first, replacement.last)


def _new_pcurves(builder: Any, fixer: Any, plan: _Plan, rebuild: _Rebuild, tol: float, size: float) -> None:
    """Projected, moved by periods to their seams, the degenerate edges' linked, the seams ordered, then fitted to
    the old boundary or to the new curve."""
    for face, edge, seam in rebuild.todo:
        fixer.FixAddPCurve(edge, face, seam)  # a seam: the second pcurve is the first moved by one period
    for j in sorted(set(plan.surface_new) | rebuild.seam_faces):  # pcurves projected on a periodic surface can land a
        fix_periodic_pcurves(plan.faces[j])  # period away from the seam's; a kept surface's seam projected anew too
        if j in rebuild.links:
            degenerate_pcurves(builder, plan.faces[j], rebuild.links[j])
        order_seam_pcurves(builder, plan.faces[j])
    for (face, edge, seam), boundary in zip(rebuild.todo, rebuild.boundaries):
        if boundary is not None:  # its domain is the old one: not refitted to the curve, off the face
            fit_to_old_boundary(builder, face, edge, boundary, tol * size, 1e-12 * max(size, 1e-300))
        elif not seam and is_replaced(edge, plan.edge_index, plan.curve_new) and surface_kind(face) != "plane":
            fit_to_curve(builder, face, edge, 1e-12 * max(size, 1e-300))
    for j in rebuild.links:  # linked again: a neighbour refitted at a cone's apex or a pole may end elsewhere now
        degenerate_pcurves(builder, plan.faces[j], rebuild.links[j])


def _settled_tolerances(fixer: Any, rebuild: _Rebuild, tol: float, size: float) -> float:
    """Each rebuilt pcurve measured against its edge; the edge's tolerance raised to the file's own gap, or
    ``FixSameParameter`` where it exceeds it otherwise.  Returns the largest deviation."""
    largest_deviation = 0.0
    for (face, edge, _), gap, boundary in zip(rebuild.todo, rebuild.old_gaps, rebuild.boundaries):
        deviation = pcurve_deviation(edge, face)
        if boundary is not None and BRep_Tool.Tolerance_s(edge) < deviation <= gap * (1 + 1e-6) + tol * size:
            raise_tolerance(edge, 1.01 * deviation)  # the file's own gap: SameParameter would move the boundary
        elif deviation > BRep_Tool.Tolerance_s(edge):
            fixer.FixSameParameter(edge)
            deviation = pcurve_deviation(edge, face)
        largest_deviation = max(largest_deviation, deviation)
    return largest_deviation


def _rebuilt(work: Any, plan: _Plan, tol: float, size: float) -> float:
    """``work`` with the plan's geometry and its pcurves rebuilt; the largest pcurve deviation."""
    rebuild = _pcurves_to_rebuild(plan, tol, size)
    builder = BRep_Builder()
    fixer = ShapeFix_Edge()
    try:
        _replace_geometry(builder, plan, rebuild)
        _new_pcurves(builder, fixer, plan, rebuild, tol, size)
        # the old pcurves stay in each edge, keyed to the replaced surfaces, until they are removed; BRepLib's
        # SameParameter would measure them against the new curves (docs/opencascade.md §18)
        BRepTools.RemoveUnusedPCurves_s(work)
        largest_deviation = _settled_tolerances(fixer, rebuild, tol, size)
        for j in plan.surface_new:
            BRepTools.UpdateFaceUVPoints_s(plan.faces[j])
    except Exception as exc:
        raise OpenCascadeError(f"updating the geometry failed: {type(exc).__name__}: {exc}") from exc
    return largest_deviation


def _unchanged(original: Any, given: _Input, tol: float, started: float) -> NativeResult:
    kinds, measured, valid = given.kinds, given.measures, given.measures.valid
    report = NativeReport(
        kinds,
        kinds,
        0,
        0,
        0.0,
        0.0,
        given.size,
        valid,
        valid,
        given.occ_volume,
        given.occ_volume,
        measured.volume,
        measured.volume,
        0.0,
        tol,
    )
    seconds = time.perf_counter() - started
    report = replace(report, area_before=measured.area, area_after=measured.area, pcurve_area_before=measured.area, seconds=seconds)
    return NativeResult(original, report, measured)


def _nearer_readings(
    given: _Input, after: Measures, gap_area: np.ndarray, gap_volume: np.ndarray
) -> tuple[Measures, np.ndarray, np.ndarray, int]:
    """The input's measures to check ``after`` against, their gap slacks, and how many faces are read as their edges
    bound them: a face measured so too (:mod:`rbcad.occ.convert.edge_bounded`) is checked against the reading its
    result's area is nearer, the edge-bounded one without the gaps' slack (it has no gap)."""

    before = given.measures
    if not given.edge_bounded or len(after.areas) != len(before.areas):
        return before, gap_area, gap_volume, 0
    areas, volumes = before.areas.copy(), before.volumes.copy()
    gap_area, gap_volume = np.array(gap_area, dtype=float), np.array(gap_volume, dtype=float)
    bounded = 0
    for k, (area, volume) in given.edge_bounded.items():
        if abs(after.areas[k] - area) < abs(after.areas[k] - areas[k]):
            areas[k], volumes[k], gap_area[k], gap_volume[k] = area, volume, 0.0, 0.0
            bounded += 1
    return Measures(areas, volumes, before.valid), gap_area, gap_volume, bounded


def _verified(work: Any, plan: _Plan, given: _Input, tol: float, largest_deviation: float, seconds: float) -> NativeResult:
    """The result checked against the input (the slacks of its displacement and of the input's pcurve gaps), reported."""
    before = given.measures
    displacement = plan.displacement
    area_slack, volume_slack = displacement_slack(displacement, work, before.area)
    gap_area, gap_volume = gap_slacks(given.gap_lengths, work, before)
    measured_after, (occ_after,) = measures_with(work, lambda: _occ_volume(work))
    reference, gap_area, gap_volume, bounded = _nearer_readings(given, measured_after, gap_area, gap_volume)
    verify(
        reference,
        work,
        tolerance=max(VERIFY_TOLERANCE, tol),
        area_slack=area_slack + gap_area,
        volume_slack=volume_slack + gap_volume,
        name=_face_label(face_list(work)),
        got=measured_after,
    )
    report = NativeReport(
        before=given.kinds,
        after=kind_counts(work),
        curves_replaced=len(plan.curve_new),
        surfaces_replaced=len(plan.surface_new),
        curves_from_faces=plan.from_faces,
        max_displacement=displacement,
        relative_displacement=displacement / given.size if given.size > 0 else 0.0,
        size=given.size,
        valid_before=before.valid,
        valid_after=measured_after.valid,
        occ_volume_before=given.occ_volume,
        occ_volume_after=occ_after,
        volume_before=reference.volume,
        volume_after=measured_after.volume,
        pcurve_deviation=largest_deviation,
        tolerance=tol,
        area_before=reference.area,
        area_after=measured_after.area,
        seconds=seconds,
        edge_bounded_faces=bounded,
        pcurve_area_before=before.area,
    )
    return NativeResult(work, report, measured_after)


@one_blas_thread
def to_native(shape: Any, tol: float = CHECK_TOLERANCE, *, copy: bool = True) -> NativeResult:
    """Replace every exactly analytic B-spline curve and surface of ``shape`` by OpenCascade's native geometry.

    Parameters
    ----------
    shape : TopoDS_Shape or build123d / CadQuery shape
        Any shape: solid, shell, compound, an assembly read from STEP.  It is not modified.
    tol : float
        Relative tolerance in (0, :data:`~rbcad.occ.convert.tolerances.MAX_TOLERANCE`): of a curve's radius or length (its certificate,
        :mod:`rbcad.analysis.recognize`), of a face's size for surfaces.  Default
        :data:`rbcad.constants.CHECK_TOLERANCE` (1e-9), what ``rbcad check`` calls exact.
    copy : bool
        ``False`` replaces the geometry of ``shape`` itself, in one attempt (the STEP converter does so, keeping an
        XCAF document's names and colours); a face whose conversion comes out invalid is then reported, not redone.

    Returns
    -------
    NativeResult
        The new ``TopoDS_Shape`` (the input itself when nothing is replaced) and the :class:`NativeReport`.

    Raises
    ------
    ShapeError
        ``shape`` is not an OpenCascade shape, or is null.
    ParameterRangeError
        ``tol`` is not in (0, 1e-3).
    OpenCascadeError
        OpenCascade refused to copy or update the shape.
    ConversionError
        The result fails its check against the input (:func:`rbcad.occ.verify.verify`: valid if the input was, every
        face's area and volume span by span within ``max(1e-9, tol)``, the volume also within the largest displacement
        times the area; no face lost): the message names the face.
    """
    original = unwrap(shape)
    tol = relative_tolerance("tol", tol, MAX_TOLERANCE)
    given = _measured_input(original)
    found = _Recognised()
    # every attempt works on a copy (an in-place one could not be undone); with copy=False the last is made again in
    # place, with what the attempts learned
    attempts, in_place = 0, False
    started = time.perf_counter()
    while True:
        work = original if in_place else working_copy(original)
        plan = _planned(work, found, tol)
        if not plan.curve_new and not plan.surface_new:
            return _unchanged(original, given, tol, started)
        largest_deviation = _rebuilt(work, plan, tol, given.size)
        if in_place:
            break
        changes = (plan.surface_new, plan.curve_new, plan.faces_of)
        bad_surfaces, bad_edges = _invalid_changes(work, plan.faces, *changes) if given.measures.valid else (set(), set())
        attempts += 1
        if (bad_surfaces <= found.excluded and bad_edges <= found.kept_edges) or attempts == 4:
            if copy:
                break
            in_place = True
        found.excluded |= bad_surfaces
        found.kept_edges |= bad_edges
    return _verified(work, plan, given, tol, largest_deviation, time.perf_counter() - started)
