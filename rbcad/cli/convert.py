"""``rbcad convert``: a STEP model to exact NURBS of one degree (``--to nurbs``) or back to native geometry (``--to native``)."""

from __future__ import annotations

import sys
import time
from pathlib import Path
from typing import Any

from rbcad._validate import relative_tolerance
from rbcad.errors import RbcadError

__all__ = ["convert_file", "report_lines", "DIRECTIONS"]

DIRECTIONS = ("nurbs", "native")


def _counts(kinds: dict[str, int]) -> str:
    return ", ".join(f"{kind} {n}" for kind, n in kinds.items() if n) or "none"


def convert_file(source: str, target: str, to: str, degree: int, tol: float) -> dict[str, Any]:
    """Convert the STEP file ``source`` and write ``target``; the report as a JSON-ready dict.

    A progress bar (tqdm) runs on stderr over the faces and edges when stderr is a terminal.
    """
    from rbcad.cli.progress import Progress
    from rbcad.occ.native import MAX_TOLERANCE, to_native
    from rbcad.occ.nurbs import MAX_NURBS_DEGREE, MIN_DEGREE, to_nurbs
    from rbcad.occ.step import convert_step

    if to not in DIRECTIONS:
        raise RbcadError(f"--to must be one of {', '.join(DIRECTIONS)}, got {to!r}")
    if to == "nurbs" and not MIN_DEGREE <= degree <= MAX_NURBS_DEGREE:
        raise RbcadError(f"--degree must lie in [{MIN_DEGREE}, {MAX_NURBS_DEGREE}], got {degree!r}")
    if to == "native":
        relative_tolerance("--tol", tol, MAX_TOLERANCE)
    if Path(source).resolve() == Path(target).resolve():
        raise RbcadError(f"OUTPUT must differ from INPUT (the input is never overwritten), got {target!r} for both")
    started = time.perf_counter()
    bar: list[Progress] = []

    def progress(done: int, total: int) -> None:
        if not bar:
            bar.append(Progress(total, "entity", enabled=sys.stderr.isatty()))
        bar[0].advance(f"{done}/{total}")

    def transform(shape: Any) -> Any:
        if to == "nurbs":
            return to_nurbs(shape, degree, copy=False, progress=progress).report
        return to_native(shape, tol, copy=False).report

    try:
        report = convert_step(source, target, transform)
    finally:
        for b in bar:
            b.__exit__(None, None, None)
    out: dict[str, Any] = {"input": source, "output": target, "to": to, "seconds": round(time.perf_counter() - started, 3)}
    out.update(report.as_dict())
    return out


def report_lines(report: dict[str, Any]) -> list[str]:
    """The text report of :func:`convert_file`."""
    r = report
    lines = []

    def change(before: float, after: float) -> str:
        return f"{before:.12g} -> {after:.12g} ({(after - before) / before:+.1e})" if before else f"{before:.12g} -> {after:.12g}"

    if r["to"] == "nurbs":
        lines.append(f"{r['input']} -> {r['output']}: every curve and surface a B-spline of degree {r['degree']} ({r['seconds']:.2f} s)")
        lines.append(
            f"  faces {r['faces']}: exact {r['exact_faces']}, kept {r['kept']['faces']} (degree above {r['degree']}), "
            f"approximated {r['approximated']['faces']}"
        )
        lines.append(
            f"  edges {r['edges']}: exact {r['exact_edges']}, kept {r['kept']['edges']}, approximated {r['approximated']['edges']}"
        )
        lines.append(
            f"  largest distance to the original: {r['max_distance']:.2g} mm ({r['relative_distance']:.1e} of the size {r['size']:.6g} mm)"
        )
        fitted = r["fitted_faces"]
        lines.append(
            f"  pcurves {r['pcurves']}: {r['exact_pcurves']} as exact as before; largest distance to their 3-D curves "
            f"{r['pcurve_deviation']:.2g} mm (before: {r['pcurve_deviation_before']:.2g} mm)"
        )
        if fitted:
            worst = max(f["fit_error"] for f in fitted)
            lines.append(
                f"  {sum(f['fitted'] for f in fitted)} pcurves fitted on {len(fitted)} faces, within {worst:.2g} mm of the exact boundary"
            )
    else:
        lines.append(f"{r['input']} -> {r['output']}: exact B-splines to native geometry, tol {r['tolerance']:g} ({r['seconds']:.2f} s)")
        met = r.get("curves_from_faces", 0)
        where = f" ({met} of them the circles their faces meet in, within their edges' tolerance)" if met else ""
        lines.append(f"  replaced: {r['curves_replaced']} curves{where}, {r['surfaces_replaced']} surfaces")
        lines.append(
            f"  largest displacement: {r['max_displacement']:.2g} mm ({r['relative_displacement']:.1e} of the size {r['size']:.6g} mm)"
        )
        lines.append(f"  largest pcurve deviation: {r['pcurve_deviation']:.2g} mm")
    lines.append(f"  before: {_counts(r['before'])}")
    lines.append(f"  after:  {_counts(r['after'])}")
    exact = "span by span" if r["to"] == "nurbs" else "Gauss-Kronrod"
    lines.append(f"  volume ({exact}): {change(r['volume_before'], r['volume_after'])}")
    if "area_before" in r:
        lines.append(f"  area ({exact}): {change(r['area_before'], r['area_after'])}")
    gk_before, gk_after = r["volume_before"], r["volume_after"]
    occ = [(r["occ_volume_before"], gk_before), (r["occ_volume_after"], gk_after)]
    errors = [f"{v:.12g} ({(v - ref) / ref:+.1e} from {exact})" if ref else f"{v:.12g}" for v, ref in occ]
    lines.append(f"  volume (OpenCascade's own, as build123d .volume): {errors[0]} -> {errors[1]}")
    lines.append(f"  valid (BRepCheck): {r['valid_before']} -> {r['valid_after']}")
    return lines
