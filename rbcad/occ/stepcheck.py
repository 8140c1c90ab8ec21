"""What a STEP file's geometry is: every rational B-spline edge tested for being a circle, or else a conic.

Used by ``rbcad check``.  Each distinct edge entity is counted once (however
many faces share it and however many times an assembly places it: shapes are
compared without their locations); lengths are in mm whatever unit the file
uses (OpenCascade's reader converts; ``file_unit`` says what the file had).
Rational 2-D pcurves are counted from the file's entities
(:mod:`rbcad.occ.steptext`), apart from the 3-D curves.
"""

from __future__ import annotations

import math
from dataclasses import dataclass, field
from functools import cached_property
from pathlib import Path
from typing import Any

from OCP.BRep import BRep_Tool
from OCP.Geom import (
    Geom_BSplineCurve,
    Geom_BSplineSurface,
    Geom_Circle,
    Geom_ConicalSurface,
    Geom_CylindricalSurface,
    Geom_Plane,
    Geom_SphericalSurface,
    Geom_ToroidalSurface,
)
from OCP.TopAbs import TopAbs_EDGE, TopAbs_FACE

from rbcad.analysis.conics import ConicFit, classify_conic
from rbcad.analysis.recognize import classify_circle
from rbcad.constants import CHECK_TOLERANCE
from rbcad.occ.convert.native_surfaces import analytic_surface
from rbcad.occ.curves import curve_of_edge, spline_of_edge
from rbcad.occ.measure import box_size
from rbcad.occ.shapes import distinct
from rbcad.occ.step import read_step
from rbcad.occ.steptext import edge_curve, edge_rational_curves, entities, length_unit, rational_curve_dimensions

__all__ = ["inspect_step"]


def inspect_step(path: str | Path, tol: float = CHECK_TOLERANCE) -> dict[str, Any]:
    """The check report of one STEP file as a JSON-ready dict (schema version :data:`rbcad.constants.CHECK_SCHEMA_VERSION`).

    Every curve, surface and unreadable entity carries ``id``, the ``#id`` of its entity in the file
    (``EDGE_CURVE`` / ``ADVANCED_FACE``; ``curve``: the B-spline curve's own ``#id``), or None where
    OpenCascade's reader does not say.
    """
    source = Path(path)
    text = _FileText(source.read_text(errors="replace"))
    read = read_step(source, text.record_ids)
    found = _inspect_edges(read, text, tol)
    surfaces = _inspect_surfaces(read, tol, found.unreadable)
    in_file = edge_rational_curves(text.table) if text.rational else {}
    missing = set(in_file) - found.reached
    if missing and read.has_ids:  # was the edge rebuilt as another curve by the reader's repairs, or dropped?
        _rebuilt_by_the_reader(found, read, text, tol, missing)
    found.unreadable += _dropped_by_the_reader(in_file, missing, found.unknown)
    pcurves = sum(1 for d in rational_curve_dimensions(text.table) if d == 2) if text.rational else 0
    return {
        "file": str(source),
        "file_unit": length_unit(text.text),
        "length_unit": "mm",
        "tolerance": tol,
        "summary": _summary(found, surfaces, pcurves),
        "curves": found.curves,
        "surfaces": surfaces,
        "unreadable": found.unreadable,
    }


@dataclass
class _FileText:
    """A STEP file's text, its records (:func:`rbcad.occ.steptext.entities`) parsed when first needed: for the
    ``#id`` of a B-spline edge or face or of a failure, and for the rational curves when the file has any."""

    text: str

    @cached_property
    def table(self) -> dict[int, str]:
        return entities(self.text)

    def record_ids(self) -> list[int]:
        return list(self.table)

    @cached_property
    def rational(self) -> bool:
        """Whether the file holds a rational B-spline curve at all (else it has none to count or to miss)."""
        return "RATIONAL_B_SPLINE_CURVE" in self.text


@dataclass
class _EdgeCensus:
    """What the distinct edges are: the classified rational B-spline curves, the unreadable entities, the native
    circles and other curves, the ``#id`` of every rational curve that reached the model."""

    curves: list[dict[str, Any]] = field(default_factory=list)
    unreadable: list[dict[str, Any]] = field(default_factory=list)
    native_circles: int = 0
    native_radii: set[float] = field(default_factory=set)
    other_curves: int = 0
    reached: set[int] = field(default_factory=set)
    unknown: int = 0  # rational edges whose entity OpenCascade's reader does not name
    others: list[tuple[int, Any, Any]] = field(default_factory=list)  # (index, edge, curve) of the other edges


def _inspect_edges(read: Any, text: _FileText, tol: float) -> _EdgeCensus:
    """Every distinct edge: a rational B-spline classified (circle? conic?), a native circle or other curve counted.

    OpenCascade finds an edge's entity by a search over the whole transfer (O(entities) per edge): ids are asked
    for B-spline edges and failures only, and for the other edges only when a rational curve went missing."""
    found = _EdgeCensus()
    seen_edges: list[Any] = []
    for item in read.shapes:
        seen_edges.extend(distinct(item.shape, TopAbs_EDGE, located=True))
    for index, edge in enumerate(seen_edges):
        degenerate = BRep_Tool.Degenerated_s(edge)  # a pole or an apex: no curve, nothing to classify
        try:
            geom = None if degenerate else curve_of_edge(edge)[0]
        except Exception as exc:  # no 3-D curve, or OpenCascade refused it: counted, never dropped
            where = _where(read, text, index, edge)
            found.reached.add(where["curve"] or 0)
            found.unreadable.append(_problem("edge", where, exc))
            continue
        if not (isinstance(geom, Geom_BSplineCurve) and geom.IsRational()):
            found.others.append((index, edge, geom))
            if isinstance(geom, Geom_Circle):
                found.native_circles += 1
                found.native_radii.add(float(f"{geom.Radius():.12g}"))
            elif geom is not None:
                found.other_curves += 1
            continue
        where = _where(read, text, index, edge)
        if where["curve"] is not None:
            found.reached.add(where["curve"])
        found.unknown += where["curve"] is None
        _classify(edge, geom, where, tol, found.curves, found.unreadable)
    return found


def _inspect_surfaces(read: Any, tol: float, unreadable: list[dict[str, Any]]) -> list[dict[str, Any]]:
    """Every distinct B-spline face: is it exactly a plane, cylinder, cone, sphere or torus (within ``tol`` x its size)?"""
    surfaces: list[dict[str, Any]] = []
    for item in read.shapes:
        for index, face in enumerate(distinct(item.shape, TopAbs_FACE, located=True)):
            where = {"index": index, "id": None}
            try:
                surface = BRep_Tool.Surface_s(face)
                if not isinstance(surface, Geom_BSplineSurface):
                    continue
                where["id"] = read.entity_id(face)
                analytic = analytic_surface(surface, tol * _face_size(face))
            except Exception as exc:
                where["id"] = where["id"] if where["id"] is not None else read.entity_id(face)
                unreadable.append(_problem("face", where, exc))
                continue
            surfaces.append(
                {"id": where["id"], "rational": bool(surface.IsURational() or surface.IsVRational()), "status": _surface_kind(analytic)}
            )
    return surfaces


def _rebuilt_by_the_reader(found: _EdgeCensus, read: Any, text: _FileText, tol: float, missing: set[int]) -> None:
    """The file's rational curves that reached the model as another curve: classified after all where OpenCascade
    holds them as a polynomial B-spline (all weights equal in the file), else unreadable, naming what they became.
    Each is taken out of ``missing``."""
    for index, edge, geom in found.others:
        if not missing:
            break
        where = _where(read, text, index, edge)
        if where["curve"] in missing:
            missing.discard(where["curve"])
            if isinstance(geom, Geom_BSplineCurve):  # all weights equal in the file: OpenCascade holds it as polynomial
                found.other_curves -= 1
                _classify(edge, geom, where, tol, found.curves, found.unreadable)
                continue
            what = "a degenerate edge" if geom is None else f"a {type(geom).__name__}"
            found.unreadable.append(
                {
                    "kind": "rational curve",
                    **where,
                    "reason": f"OpenCascade's reader made this edge {what}, not the file's rational B-spline "
                    "(it rebuilds curves that do not fit their vertices or surfaces)",
                }
            )


def _dropped_by_the_reader(in_file: dict[int, Any], missing: set[int], unknown: int) -> list[dict[str, Any]]:
    """The unreadable entries of the rational curves that never reached the model: each by ``#id`` when every
    classified edge is known by its ``#id``, else only their count (when it exceeds the edges without one)."""
    if unknown == 0:  # every classified edge is known by #id: name each one OpenCascade's reader dropped
        return [
            {
                "kind": "rational curve",
                "index": None,
                "id": in_file[curve_id],
                "curve": curve_id,
                "reason": "OpenCascade's reader dropped this edge (a weight <= 0, a broken reference, ...)",
            }
            for curve_id in sorted(missing)
        ]
    if len(missing) > unknown:  # some edges came without #id: only the count of dropped ones is certain
        shown = ", ".join(f"#{i}" for i in sorted(missing)[:20]) + (", ..." if len(missing) > 20 else "")
        return [
            {
                "kind": "rational curve",
                "index": None,
                "id": None,
                "curve": None,
                "reason": f"{len(missing) - unknown} of the file's {len(in_file)} rational B-spline edge curves did not reach the model "
                f"(OpenCascade's reader dropped them: a weight <= 0, a broken reference, ...; among {shown})",
            }
        ]
    return []


def _summary(found: _EdgeCensus, surfaces: list[dict[str, Any]], pcurves: int) -> dict[str, Any]:
    curves = found.curves
    return {
        "exact": sum(1 for c in curves if c["status"] == "exact"),
        "near": sum(1 for c in curves if c["status"] == "near"),
        "not_circle": sum(1 for c in curves if c["status"] == "not_circle"),
        "conics": {k: sum(1 for c in curves if c.get("conic", {}).get("kind") == k) for k in ("ellipse", "parabola", "hyperbola")},
        "pcurves": pcurves,
        "native_circles": found.native_circles,
        "native_circle_radii": sorted(found.native_radii),
        "other_curves": found.other_curves,
        "bspline_surfaces": len(surfaces),
        "surfaces_exact": {k: sum(1 for s in surfaces if s["status"] == k) for k in ("cylinder", "cone", "sphere", "torus", "plane")},
        "unreadable": len(found.unreadable),
    }


_DOING = {"edge": "reading its 3-D curve", "rational curve": "classifying it", "face": "converting its B-spline surface to an analytic one"}


def _classify(edge: Any, geom: Any, where: dict[str, Any], tol: float, curves: list[Any], unreadable: list[Any]) -> None:
    """Classify the B-spline curve of ``edge`` (a circle? a conic?) into ``curves``, or say why not into ``unreadable``."""
    try:
        spline = spline_of_edge(edge)
        assert spline is not None
        fit = classify_circle(spline, tol)
    except Exception as exc:  # a curve rbcad cannot represent or classify: counted with its reason
        unreadable.append(_problem("rational curve", where, exc))
        return
    entry = {"id": where["id"], "curve": where["curve"], **fit.as_dict()}
    if not math.isfinite(entry["max_rel_deviation"]):  # no circle fits: null, so that the report is strict JSON
        entry["max_rel_deviation"] = None
    entry["degree"] = spline.degree
    entry["poles"] = int(geom.NbPoles())
    if fit.status == "not_circle":
        entry["conic"] = _conic(spline, tol)
    curves.append(entry)


def _where(read: Any, text: _FileText, index: int, edge: Any) -> dict[str, Any]:
    """Which edge: its index among the distinct edges, its ``EDGE_CURVE`` ``#id`` and its curve's ``#id`` (None when unknown)."""
    edge_id = read.entity_id(edge)
    return {"index": index, "id": edge_id, "curve": edge_curve(text.table, edge_id) if edge_id is not None else None}


def _problem(kind: str, where: dict[str, Any], exc: BaseException) -> dict[str, Any]:
    """One entity that could not be read or classified: what, which (``index`` among the distinct ones, ``id`` in the file), why."""
    message = str(exc).strip().splitlines()[0] if str(exc).strip() else "no message"
    reason = f"{_DOING[kind]} failed: {type(exc).__name__}: {message}"[:300]
    return {"kind": kind, "index": where["index"], "id": where["id"], "curve": where.get("curve"), "reason": reason}


def _conic(spline: Any, tol: float) -> dict[str, Any]:
    """The ``conic`` entry of a ``not_circle`` curve: :func:`rbcad.analysis.conics.classify_conic` as a dict, strict JSON.

    A failure of the classification is a ``"none"`` entry with its reason (the curve is already counted as not a circle).
    """
    try:
        conic = classify_conic(spline, tol).as_dict()
    except Exception as exc:
        message = str(exc).strip().splitlines()[0] if str(exc).strip() else "no message"
        conic = ConicFit("none", reason=f"classifying it as a conic failed: {type(exc).__name__}: {message}"[:300]).as_dict()
    for key, value in conic.items():  # every number finite: the report is strict JSON
        if not _finite(value):
            conic[key] = None
    return conic


def _finite(value: Any) -> bool:
    """No NaN or infinity anywhere in ``value`` (a number, or nested tuples and lists of them)."""
    if isinstance(value, float):
        return math.isfinite(value)
    if isinstance(value, tuple | list):
        return all(_finite(v) for v in value)
    return True


def _face_size(face: Any) -> float:
    return max(box_size(face), 1e-300)


def _surface_kind(analytic: Any) -> str:
    for cls, name in (
        (Geom_CylindricalSurface, "cylinder"),
        (Geom_ConicalSurface, "cone"),
        (Geom_SphericalSurface, "sphere"),
        (Geom_ToroidalSurface, "torus"),
        (Geom_Plane, "plane"),
    ):
        if isinstance(analytic, cls):
            return name
    return "other"
