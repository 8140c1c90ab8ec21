"""``rbcad convert``: a STEP model to exact NURBS of one degree (``--to nurbs``) or back to native geometry (``--to native``)."""

from __future__ import annotations

import os
import sys
import time
from pathlib import Path
from typing import Any

import numpy as np

from rbcad._validate import relative_tolerance
from rbcad.errors import ConversionError, RbcadError

__all__ = ["convert_file", "report_lines", "incomplete", "DIRECTIONS"]

DIRECTIONS = ("nurbs", "native")


def _counts(kinds: dict[str, int]) -> str:
    return ", ".join(f"{kind} {n}" for kind, n in kinds.items() if n) or "none"


def _process_seconds() -> float | None:
    """Wall-clock seconds since this process started (Linux ``/proc``), or None where that cannot be read."""
    try:
        start_ticks = int(Path("/proc/self/stat").read_text().rsplit(")", 1)[1].split()[19])
        uptime = float(Path("/proc/uptime").read_text().split()[0])
    except (OSError, ValueError, IndexError):
        return None
    return max(0.0, uptime - start_ticks / os.sysconf("SC_CLK_TCK"))


def _check_written(expected: dict[str, Any]) -> Any:
    """``check(path, report)`` for :func:`rbcad.occ.step.convert_step`: the file as written, read back, must be valid
    (if the input was), hold as many faces as the converted shape and the same area and volume span by span
    (:mod:`rbcad.occ.verify`), face by face where the reader gives the faces back in their order.  OpenCascade's
    reader rebuilds a pcurve that lies off its 3-D curve (a file's edges up to their tolerance off their faces: the
    screw's 2.4e-4 mm, a KiCad switch's 8.8e-4 mm); where that moves a face by more than 1e-9 of the shape's area or
    volume the file is refused, naming the face and its edges' tolerance.  What the file holds is added to
    ``expected``."""
    from rbcad.occ.native import displacement_slack
    from rbcad.occ.shapes import compound
    from rbcad.occ.step import read_step
    from rbcad.occ.verify import VERIFY_TOLERANCE, measures_like, verify

    def check(path: Path, report: Any) -> None:
        started = time.perf_counter()
        back = compound([s.shape for s in read_step(path).shapes])
        converted = expected["measures"]
        got = measures_like(expected["shape"], converted, back)  # integrates only the faces the reader changed
        in_order = len(got.areas) == len(converted.areas) and bool(
            np.median(np.abs(got.areas - converted.areas) / np.maximum(np.abs(converted.areas), 1e-300)) <= 1e-12
        )
        tolerance = max(VERIFY_TOLERANCE, getattr(report, "tolerance", 0.0))
        area_slack, volume_slack = displacement_slack(getattr(report, "max_displacement", 0.0), back, report.area_before)
        try:
            verify(converted, back, tolerance=tolerance, area_slack=area_slack, volume_slack=volume_slack, by_face=in_order, got=got)
        except ConversionError as exc:
            detail = f"the file as written and read back: {exc.detail}"
            if exc.face is not None:
                detail += f" (OpenCascade's reader rebuilt it: its edges lie up to their tolerance {expected['tolerance'](exc.face):.2g} mm off it)"
            raise ConversionError(detail, exc.face, detail) from exc
        expected["file"] = {
            "valid": got.valid,
            "faces": len(got.areas),
            "rebuilt": len(got.changed),
            "area": got.area,
            "volume": got.volume,
        }
        expected["check_seconds"] = time.perf_counter() - started

    return check


def _edge_tolerance(faces: list[Any]) -> Any:
    """``tolerance(k)``: the largest tolerance of the edges of face ``k`` (mm)."""
    from OCP.BRep import BRep_Tool
    from OCP.TopAbs import TopAbs_EDGE
    from OCP.TopExp import TopExp_Explorer

    from rbcad.occ._compat import topods_edge

    def tolerance(k: int) -> float:
        explorer, largest = TopExp_Explorer(faces[k], TopAbs_EDGE), 0.0
        while explorer.More():
            largest = max(largest, BRep_Tool.Tolerance_s(topods_edge(explorer.Current())))
            explorer.Next()
        return largest

    return tolerance


def convert_file(source: str, target: str, to: str, degree: int, tol: float) -> dict[str, Any]:
    """Convert the STEP file ``source`` and write ``target``; the report as a JSON-ready dict.

    The conversion is checked twice before ``target`` is written (:mod:`rbcad.occ.verify`): the converted shape face
    by face against the input, and the file as written and read back against the input's area and volume.  A
    failure raises :class:`~rbcad.errors.ConversionError` naming the file and the face (its ``#id``); nothing is
    written.  A progress bar (tqdm) runs on stderr over the faces and edges when stderr is a terminal.
    """
    from rbcad.cli.progress import Progress
    from rbcad.occ.integrals import face_list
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
    extra: dict[str, Any] = {}

    def progress(done: int, total: int) -> None:
        if not bar:
            bar.append(Progress(total, "entity", enabled=sys.stderr.isatty()))
        bar[0].advance(f"{done}/{total}")

    def transform(shape: Any) -> Any:
        begun = time.perf_counter()
        result: Any = to_nurbs(shape, degree, copy=False, progress=progress) if to == "nurbs" else to_native(shape, tol, copy=False)
        extra["transform_seconds"] = time.perf_counter() - begun
        extra["measures"], extra["shape"] = result.measures, result.shape
        extra["tolerance"] = _edge_tolerance(face_list(shape))
        return result.report

    try:
        report = convert_step(source, target, transform, check=_check_written(extra))
    finally:
        for b in bar:
            b.__exit__(None, None, None)
    total = time.perf_counter() - started
    whole = _process_seconds()
    convert = getattr(report, "seconds", 0.0) or 0.0
    verify = extra["transform_seconds"] - convert + extra["check_seconds"]
    seconds = {
        "whole": round(whole if whole is not None else total, 3),
        "start": round(max(0.0, (whole or total) - total), 3),
        "convert": round(convert, 3),
        "verify": round(verify, 3),
        "read_write": round(max(0.0, total - extra["transform_seconds"] - extra["check_seconds"]), 3),
    }
    out: dict[str, Any] = {"input": source, "output": target, "to": to, "seconds": seconds["whole"], "times": seconds}
    out.update(report.as_dict())
    out["seconds"] = seconds["whole"]
    out["file"] = extra["file"]
    return out


def _headline(r: dict[str, Any]) -> str:
    """What happened, in one line: how many faces and edges are now of the degree asked, what was kept and why."""
    p = r["degree"]
    exact, faces, edges = r["exact_faces"], r["faces"], r["edges"]
    kept, approximated = r["kept"], r["approximated"]
    line = f"{r['input']} -> {r['output']}: {exact} of {faces} faces and {r['exact_edges']} of {edges} edges exact B-splines of degree {p}"
    if kept["faces"] or kept["edges"]:
        line += f"; {kept['faces']} faces and {kept['edges']} edges kept at degree {r['kept_degree']} > {p}"
        line += f" (pass --degree {r['kept_degree']} to convert them)" if r["kept_degree"] <= 12 else ""
    if approximated["faces"] or approximated["edges"]:
        line += f"; {approximated['faces']} faces and {approximated['edges']} edges approximated"
    return line


def _times(r: dict[str, Any]) -> str:
    t = r["times"]
    return (
        f"  time {t['whole']:.2f} s: start {t['start']:.2f}, read and write {t['read_write']:.2f}, convert {t['convert']:.2f}, "
        f"verify {t['verify']:.2f}"
    )


def report_lines(report: dict[str, Any]) -> list[str]:
    """The text report of :func:`convert_file`."""
    r = report
    lines = []

    def change(before: float, after: float) -> str:
        return f"{before:.12g} -> {after:.12g} ({(after - before) / before:+.1e})" if before else f"{before:.12g} -> {after:.12g}"

    if r["to"] == "nurbs":
        lines.append(_headline(r))
        lines.append(_times(r))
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
        lines.append(
            f"{r['input']} -> {r['output']}: {r['curves_replaced']} curves and {r['surfaces_replaced']} surfaces to native geometry, "
            f"tol {r['tolerance']:g}"
        )
        lines.append(_times(r))
        met = r.get("curves_from_faces", 0)
        where = f" ({met} of them the circles their faces meet in, within their edges' tolerance)" if met else ""
        lines.append(f"  replaced: {r['curves_replaced']} curves{where}, {r['surfaces_replaced']} surfaces")
        lines.append(
            f"  largest displacement: {r['max_displacement']:.2g} mm ({r['relative_displacement']:.1e} of the size {r['size']:.6g} mm)"
        )
        lines.append(f"  largest pcurve deviation: {r['pcurve_deviation']:.2g} mm")
    lines.append(f"  before: {_counts(r['before'])}")
    lines.append(f"  after:  {_counts(r['after'])}")
    exact = "span by span"
    lines.append(f"  volume ({exact}): {change(r['volume_before'], r['volume_after'])}")
    lines.append(f"  area ({exact}): {change(r['area_before'], r['area_after'])}")
    gk_before, gk_after = r["volume_before"], r["volume_after"]
    occ = [(r["occ_volume_before"], gk_before), (r["occ_volume_after"], gk_after)]
    errors = [f"{v:.12g} ({(v - ref) / ref:+.1e} from {exact})" if ref else f"{v:.12g}" for v, ref in occ]
    lines.append(f"  volume (OpenCascade's own, as build123d .volume): {errors[0]} -> {errors[1]}")
    lines.append(f"  valid (BRepCheck): {r['valid_before']} -> {r['valid_after']}")
    f = r["file"]
    lines.append(
        f"  the file as written and read back: valid {f['valid']}, {f['faces']} faces ({f['rebuilt']} rebuilt by the reader), "
        f"volume {change(r['volume_before'], f['volume'])}, "
        f"area {change(r['area_before'], f['area'])}"
    )
    return lines


def incomplete(report: dict[str, Any]) -> bool:
    """Did the conversion keep or approximate any face or edge (``--strict`` exits 1 then)?"""
    if report["to"] != "nurbs":
        return False
    return any(report[k]["faces"] or report[k]["edges"] for k in ("kept", "approximated"))
