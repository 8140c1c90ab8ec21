"""What a STEP file's geometry is: every rational B-spline edge tested for being a circle.

Used by ``rbcad check``.  Each distinct edge entity is counted once (however
many faces share it and however many times an assembly places it: shapes are
compared without their locations); lengths are in mm whatever unit the file
uses (OpenCascade's reader converts; ``file_unit`` says what the file had).
Rational 2-D pcurves are counted from the file's entities
(:mod:`rbcad.occ.steptext`), apart from the 3-D curves.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from rbcad.analysis.recognize import classify_circle
from rbcad.constants import CHECK_TOLERANCE
from rbcad.occ._compat import topods_face
from rbcad.occ.curves import curve_of_edge, spline_of_edge
from rbcad.occ.steptext import edge_rational_curves, length_unit, rational_curve_dimensions

__all__ = ["inspect_step"]


def _unlocated(shape: Any) -> Any:
    from OCP.TopLoc import TopLoc_Location

    return shape.Located(TopLoc_Location())


def _distinct(shape: Any, kind: Any, downcast: Any) -> list[Any]:
    from OCP.TopExp import TopExp_Explorer

    from rbcad.occ._compat import IndexedMapOfShape

    seen = IndexedMapOfShape()
    out = []
    explorer = TopExp_Explorer(shape, kind)
    while explorer.More():
        bare = _unlocated(explorer.Current())
        if not seen.Contains(bare):
            seen.Add(bare)
            out.append(downcast(explorer.Current()))
        explorer.Next()
    return out


def inspect_step(path: str | Path, tol: float = CHECK_TOLERANCE) -> dict[str, Any]:
    """The check report of one STEP file as a JSON-ready dict (schema version :data:`rbcad.constants.CHECK_SCHEMA_VERSION`)."""
    from OCP.BRep import BRep_Tool
    from OCP.Geom import Geom_BSplineCurve, Geom_BSplineSurface, Geom_Circle
    from OCP.GeomConvert import GeomConvert_SurfToAnaSurf
    from OCP.TopAbs import TopAbs_EDGE, TopAbs_FACE

    from rbcad.occ._compat import topods_edge
    from rbcad.occ.step import import_step

    source = Path(path)
    shapes = import_step(source)
    curves = []
    native_circles = 0
    native_radii: set[float] = set()
    other_curves = 0
    seen_edges: list[Any] = []
    for item in shapes:
        seen_edges.extend(_distinct(item.shape, TopAbs_EDGE, topods_edge))
    unreadable: list[dict[str, Any]] = []
    for index, edge in enumerate(seen_edges):
        if BRep_Tool.Degenerated_s(edge):  # a pole or an apex: no curve, nothing to classify
            continue
        try:
            geom, _, _ = curve_of_edge(edge)
        except Exception as exc:  # no 3-D curve, or OpenCascade refused it: counted, never dropped
            unreadable.append(_problem("edge", index, exc))
            continue
        if isinstance(geom, Geom_Circle):
            native_circles += 1
            native_radii.add(float(f"{geom.Radius():.12g}"))
            continue
        if not (isinstance(geom, Geom_BSplineCurve) and geom.IsRational()):
            other_curves += 1
            continue
        try:
            spline = spline_of_edge(edge)
            assert spline is not None
            fit = classify_circle(spline, tol)
        except Exception as exc:  # a curve rbcad cannot represent or classify: counted with its reason
            unreadable.append(_problem("rational curve", index, exc))
            continue
        entry = fit.as_dict()
        entry["degree"] = spline.degree
        entry["poles"] = int(geom.NbPoles())
        curves.append(entry)
    surfaces: list[dict[str, Any]] = []
    for item in shapes:
        for face in _distinct(item.shape, TopAbs_FACE, topods_face):
            try:
                surface = BRep_Tool.Surface_s(face)
                if not isinstance(surface, Geom_BSplineSurface):
                    continue
                analytic = GeomConvert_SurfToAnaSurf(surface).ConvertToAnalytical(tol * _face_size(face))
            except Exception as exc:
                unreadable.append(_problem("face", len(surfaces), exc))
                continue
            surfaces.append({"rational": bool(surface.IsURational() or surface.IsVRational()), "status": _surface_kind(analytic)})
    text = source.read_text(errors="replace")
    pcurves = sum(1 for d in rational_curve_dimensions(text) if d == 2)
    in_file = len(edge_rational_curves(text))
    reached = len(curves) + sum(1 for p in unreadable if p["kind"] == "rational curve")
    if in_file > reached:  # OpenCascade's reader dropped edges (a weight of 0, a broken reference, ...)
        unreadable.append(
            {
                "kind": "rational curve",
                "index": None,
                "reason": f"{in_file - reached} of the file's {in_file} rational B-spline edge curves did not reach the model "
                "(OpenCascade's reader dropped them: a weight <= 0, a broken reference, ...)",
            }
        )
    summary = {
        "exact": sum(1 for c in curves if c["status"] == "exact"),
        "near": sum(1 for c in curves if c["status"] == "near"),
        "not_circle": sum(1 for c in curves if c["status"] == "not_circle"),
        "pcurves": pcurves,
        "native_circles": native_circles,
        "native_circle_radii": sorted(native_radii),
        "other_curves": other_curves,
        "bspline_surfaces": len(surfaces),
        "surfaces_exact": {k: sum(1 for s in surfaces if s["status"] == k) for k in ("cylinder", "cone", "sphere", "torus", "plane")},
        "unreadable": len(unreadable),
    }
    return {
        "file": str(source),
        "file_unit": length_unit(text),
        "length_unit": "mm",
        "tolerance": tol,
        "summary": summary,
        "curves": curves,
        "surfaces": surfaces,
        "unreadable": unreadable,
    }


def _problem(kind: str, index: int, exc: BaseException) -> dict[str, Any]:
    """One entity that could not be read or classified: what, which (its index among the file's distinct ones), why."""
    message = str(exc).strip().splitlines()[0] if str(exc).strip() else ""
    return {"kind": kind, "index": index, "reason": f"{type(exc).__name__}: {message}"[:300]}


def _face_size(face: Any) -> float:
    from rbcad.occ.measure import box_size

    return max(box_size(face), 1e-300)


def _surface_kind(analytic: Any) -> str:
    from OCP.Geom import Geom_ConicalSurface, Geom_CylindricalSurface, Geom_Plane, Geom_SphericalSurface, Geom_ToroidalSurface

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
