"""``rbcad convert``: a STEP model to exact NURBS of one degree (``--to nurbs``) or back to native geometry (``--to native``)."""

from __future__ import annotations

import dataclasses
import functools
import os
import sys
import time
from pathlib import Path
from typing import Any

from rbcad._validate import relative_tolerance, shown
from rbcad.cli.arguments import distinct_output, ranged_int
from rbcad.cli.wording import counted
from rbcad.errors import RbcadError

__all__ = ["convert_file", "check_options", "report_lines", "incomplete", "DIRECTIONS", "JOB"]

DIRECTIONS = ("nurbs", "native")
#: :func:`convert_file` by import name, for a child of its own (:mod:`rbcad.cli.folders`).
JOB = "rbcad.cli.convert:convert_file"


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


def check_options(to: str, degree: int, tol: float) -> None:
    """Refuse, before any file is read, a direction, degree or tolerance out of range (one line naming it)."""
    from rbcad.constants import MIN_DEGREE
    from rbcad.occ.convert.to_nurbs import MAX_NURBS_DEGREE
    from rbcad.occ.convert.tolerances import MAX_TOLERANCE

    if to not in DIRECTIONS:
        raise RbcadError(f"--to must be one of {', '.join(DIRECTIONS)}, got {shown(to)}")
    if to == "nurbs":
        ranged_int("--degree", degree, MIN_DEGREE, MAX_NURBS_DEGREE)
    if to == "native":
        relative_tolerance("--tol", tol, MAX_TOLERANCE)


def convert_file(source: str, target: str, to: str, degree: int, tol: float) -> dict[str, Any]:
    """Convert the STEP file ``source`` and write ``target``; the report as a JSON-ready dict.

    The conversion is checked twice before ``target`` is written (:mod:`rbcad.occ.verify`): the converted shape face
    by face against the input, and the file as written and read back against the input's area and volume.  A
    failure raises :class:`~rbcad.errors.ConversionError` naming the file and the face (its ``#id``); nothing is
    written.  A progress bar (tqdm) runs on stderr over the faces and edges when stderr is a terminal.
    """
    from rbcad._forked import Pending, start_call
    from rbcad.cli.progress import Progress
    from rbcad.occ.convert.to_native import to_native
    from rbcad.occ.convert.to_nurbs import to_nurbs
    from rbcad.occ.measure import occ_volume
    from rbcad.occ.step import convert_step
    from rbcad.occ.verify import FileCheck

    check_options(to, degree, tol)
    distinct_output(source, target)
    started = time.perf_counter()
    bar: list[Progress] = []
    timing: dict[str, float] = {}
    file_check = FileCheck()

    def progress(done: int, total: int) -> None:
        if not bar:
            bar.append(Progress(total, "entity", enabled=sys.stderr.isatty()))
        bar[0].advance(f"{done}/{total}")

    pending: list[Pending[float]] = []  # OpenCascade's own volume of a NURBS result, while the file is written and read back

    def transform(shape: Any) -> Any:
        begun = time.perf_counter()
        if to == "nurbs":
            result: Any = to_nurbs(shape, degree, copy=False, progress=progress, measure_occ_volume=False)
            pending.append(start_call(functools.partial(occ_volume, result.shape)))
        else:
            result = to_native(shape, tol, copy=False)
        timing["transform"] = time.perf_counter() - begun
        file_check.expect(shape, result.shape, result.measures)
        return result.report

    try:
        report = convert_step(source, target, transform, check=file_check)
        waited = time.perf_counter()
        if pending:
            report = dataclasses.replace(report, occ_volume_after=pending[0].result())
        waited = time.perf_counter() - waited
    finally:
        for b in bar:
            b.__exit__(None, None, None)
        for call in pending:
            call.close()
    total = time.perf_counter() - started
    whole = _process_seconds()
    convert = getattr(report, "seconds", 0.0) or 0.0
    verify = timing["transform"] - convert + file_check.seconds + waited
    seconds = {
        "whole": round(whole if whole is not None else total, 3),
        "start": round(max(0.0, (whole or total) - total), 3),
        "convert": round(convert, 3),
        "verify": round(verify, 3),
        "read_write": round(max(0.0, total - timing["transform"] - file_check.seconds - waited), 3),
    }
    out: dict[str, Any] = {"input": source, "output": target, "to": to, "seconds": seconds["whole"], "times": seconds}
    out.update(report.as_dict())
    out["seconds"] = seconds["whole"]
    out["file"] = file_check.file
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
                f"  {counted(sum(f['fitted'] for f in fitted), 'pcurve')} fitted on {counted(len(fitted), 'face')}, within {worst:.2g} mm of the exact boundary"
            )
    else:
        lines.append(
            f"{r['input']} -> {r['output']}: {counted(r['curves_replaced'], 'curve')} and {counted(r['surfaces_replaced'], 'surface')} to native geometry, "
            f"tol {r['tolerance']:g}"
        )
        lines.append(_times(r))
        met = r.get("curves_from_faces", 0)
        where = f" ({met} of them the circles their faces meet in, within their edges' tolerance)" if met else ""
        lines.append(f"  replaced: {counted(r['curves_replaced'], 'curve')}{where}, {counted(r['surfaces_replaced'], 'surface')}")
        lines.append(
            f"  largest displacement: {r['max_displacement']:.2g} mm ({r['relative_displacement']:.1e} of the size {r['size']:.6g} mm)"
        )
        lines.append(f"  largest pcurve deviation: {r['pcurve_deviation']:.2g} mm")
        bounded = r.get("edge_bounded_faces", 0)
        if bounded:
            lines.append(
                f"  {counted(bounded, 'face')} taken as {'its' if bounded == 1 else 'their'} 3-D edges bound "
                f"{'it' if bounded == 1 else 'them'}, the input's pcurves lying off them "
                f"(the input's area as its pcurves bound it: {r['pcurve_area_before']:.12g})"
            )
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
    if report.get("to") != "nurbs":
        return False
    return any(report[k]["faces"] or report[k]["edges"] for k in ("kept", "approximated"))
