"""``rbcad check`` as library functions: one file in a child process, and batches of files and folders.

* :func:`check_file` — one STEP file, inspected by :func:`rbcad.occ.stepcheck.inspect_step` in a fresh
  child process under a wall-clock and an address-space limit. It is a plain function of plain
  arguments returning a JSON-ready dict, so any engine can run it: ``concurrent.futures`` (below), Dask
  or Ray on a cluster.
* :func:`check_targets` — the files named, with every ``*.step`` / ``*.stp`` under the folders named.
* :func:`check_batch` — many files, ``jobs`` at a time, each in its own child: a crash, hang or runaway
  in one file is that file's ``error``, never the end of the batch.

Threads (not processes) of the parent wait for the children: the work, and the GIL that OCP holds,
are in the children.  A batch under ``concurrent.futures`` directly::

    from concurrent.futures import ThreadPoolExecutor
    from rbcad.cli.check import check_file, check_targets

    with ThreadPoolExecutor(max_workers=2) as pool:
        reports = list(pool.map(lambda path: check_file(path, tol=1e-9), check_targets(["models/"])))
"""

from __future__ import annotations

import os
from collections import Counter
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from rbcad.cli.arguments import step_files
from rbcad.cli.children import MAX_JOBS, Limits, run_in_child
from rbcad.cli.engines import Engine
from rbcad.cli.wording import counted
from rbcad.constants import CHECK_MEMORY_MB, CHECK_TIMEOUT, CHECK_TOLERANCE
from rbcad.errors import RbcadError, StepError
from rbcad.occ.steptext import refuse_unreadable

__all__ = ["check_file", "check_targets", "check_batch", "CheckJob", "totals", "report_lines", "summary_table", "verdict", "MAX_JOBS"]

#: File name endings (any case) that a folder given to ``rbcad check`` is searched for.


def check_file(
    path: str | os.PathLike[str], tol: float = CHECK_TOLERANCE, timeout: float = CHECK_TIMEOUT, memory_mb: int = CHECK_MEMORY_MB
) -> dict[str, Any]:
    """Inspect one STEP file in a child process; a :class:`~rbcad.errors.StepError` for anything that is not a readable STEP file.

    Parameters
    ----------
    path : path-like
        The STEP file.
    tol : float
        Relative tolerance for "exact" (:data:`rbcad.constants.CHECK_TOLERANCE`).
    timeout : float
        Wall-clock limit of the child, in seconds (:data:`~rbcad.constants.CHECK_TIMEOUT`).
    memory_mb : int
        Address-space limit of the child, in MiB (:data:`~rbcad.constants.CHECK_MEMORY_MB`).

    Returns
    -------
    dict
        One file's entry of ``rbcad check --json`` (schema in :mod:`rbcad.cli.main`), with
        ``resources``: ``seconds`` (wall clock in the caller), ``child_seconds`` and ``peak_memory_mb``
        (the child's peak resident set).

    A file that makes OpenCascade's reader hang, grow or crash is a one-line error naming the file and
    the limit, never a hung batch (:func:`rbcad.cli.children.run_in_child`).  Safe to call from several
    threads at once.
    """
    source = Path(path)
    refuse_unreadable(source)
    try:
        return run_in_child("rbcad.occ.stepcheck:inspect_step", (str(source), float(tol)), source, Limits(float(timeout), int(memory_mb)))
    except RbcadError as exc:  # every message starts with the file: the reader's own ("cannot read '...'") is wrapped
        if str(exc).startswith(f"{source}: "):
            raise
        raise StepError(f"{source}: it could not be read or checked ({type(exc).__name__}: {exc})") from None


def check_targets(paths: Iterable[str | os.PathLike[str]]) -> list[Path]:
    """The files to check: each file named, and every ``*.step`` / ``*.stp`` (any case) under each folder named, sorted.

    A path that does not exist, or a folder without STEP files, is a :class:`~rbcad.errors.StepError`
    (a typo should not pass as an empty batch).  Files named explicitly are kept whatever their ending.
    """
    out: list[Path] = []
    for given in paths:
        path = Path(given)
        if path.is_dir():
            out.extend(step_files(path))
        elif path.exists():
            out.append(path)
        else:
            raise StepError(f"{path}: no such file or folder")
    return out


def check_batch(
    files: list[Path],
    tol: float = CHECK_TOLERANCE,
    timeout: float = CHECK_TIMEOUT,
    memory_mb: int = CHECK_MEMORY_MB,
    jobs: int = 1,
    on_result: Callable[[dict[str, Any]], None] | None = None,
    engine: Engine | None = None,
) -> list[dict[str, Any]]:
    """Check ``files``, ``jobs`` at a time, each in its own child; the reports in the order of ``files``.

    A file that cannot be checked gives ``{"file": PATH, "error": MESSAGE}`` in its place (the one-line
    message :func:`check_file` raises) and the batch goes on.  ``on_result`` is called with each report
    as soon as it is done (in the order of completion): a progress bar, JSON lines.  ``engine`` (default: here,
    ``jobs`` at a time) is where the files are done (:mod:`rbcad.cli.engines`).
    """
    return (engine or Engine("local", jobs)).ordered(files, CheckJob(tol, timeout, memory_mb), on_result)


@dataclass(frozen=True)
class CheckJob:
    """One file's check with these limits: its report, or ``{"file": PATH, "error": MESSAGE}`` (picklable: a Ray task)."""

    tol: float = CHECK_TOLERANCE
    timeout: float = CHECK_TIMEOUT
    memory_mb: int = CHECK_MEMORY_MB

    def __call__(self, path: Path) -> dict[str, Any]:
        try:
            return check_file(path, self.tol, self.timeout, self.memory_mb)
        except RbcadError as exc:
            return self.failed(path, str(exc))

    def failed(self, path: Path, message: str) -> dict[str, Any]:
        """The report of a file that could not be checked."""
        return {"file": str(path), "error": message}


def _entity(entry: dict[str, Any]) -> str:
    """`` #12 (curve #15)`` for an entry of a check report, as far as its ids are known."""
    text = "" if entry.get("id") is None else f" #{entry['id']}"
    return text + ("" if entry.get("curve") is None else f" (curve #{entry['curve']})")


def report_lines(report: dict[str, Any]) -> list[str]:
    """The text report of one file (``docs/check.md`` §2 explains it line by line)."""
    import math

    if "error" in report:
        return [f"{report['file']}", f"  error: {report['error']}"]
    s = report["summary"]
    unit = "" if report["file_unit"] in ("MILLIMETRE", "unknown") else f" (file unit {report['file_unit']}; lengths below in mm)"
    lines = [
        f"{report['file']}{unit}",
        f"  rational 3-D curves: {s['exact']} exact circles, {s['near']} near-circles, {s['not_circle']} not circles; "
        f"{s['pcurves']} rational 2-D pcurves; {s['native_circles']} native circles; {s['other_curves']} other curves",
    ]
    if s["unreadable"]:
        lines.append(f"  could not read or classify {s['unreadable']} entities:")
        lines += [f"    {problem['kind']}{_entity(problem)}: {problem['reason']}" for problem in report["unreadable"][:10]]
        if s["unreadable"] > 10:
            lines.append(f"    ... and {s['unreadable'] - 10} more (--json lists every one)")
    if s["native_circle_radii"]:
        lines.append("  native circle radii (mm): " + ", ".join(f"{r:.9g}" for r in s["native_circle_radii"]))
    if s["bspline_surfaces"]:
        exact = ", ".join(f"{n} {k}" for k, n in s["surfaces_exact"].items() if n)
        lines.append(f"  B-spline surfaces: {s['bspline_surfaces']} ({exact or 'none exact'})")
    conics = s.get("conics", {})
    if any(conics.values()):
        lines.append("  conics among the non-circles: " + ", ".join(f"{n} {k}{'s' if n != 1 else ''}" for k, n in conics.items() if n))
    for c in report["curves"]:
        if c["status"] == "not_circle":
            lines.append(_conic_line(c))
        else:
            centre = ", ".join(f"{v:.6g}" for v in c["center"])
            lines.append(
                f"    {c['status']}{_entity(c)}: radius {c['radius']:.9g} mm at ({centre}), sweep {math.degrees(c['sweep']):.6g} deg, "
                f"deviation {c['max_rel_deviation']:.1e}"
            )
    return lines


def _numbers(values: list[float], digits: int = 6, scale: float = 0.0) -> str:
    """``values`` printed to ``digits`` significant digits, those below 1e-12 of ``scale`` (or of the largest) as 0."""
    floor = 1e-12 * max([scale, *map(abs, values)])
    return ", ".join(f"{0.0 if abs(v) < floor else v:.{digits}g}" for v in values)


def _conic_line(c: dict[str, Any]) -> str:
    """The line of a ``not_circle`` curve: the conic it is (``docs/check.md`` §2), or why it is none."""
    deviation = "no circle fits" if c["max_rel_deviation"] is None else f"deviation from a circle {c['max_rel_deviation']:.2e}"
    conic = c.get("conic") or {}
    kind = conic.get("kind")
    residual = "" if conic.get("residual") is None else f", residual {conic['residual']:.1e}"
    if kind in ("ellipse", "hyperbola") and conic.get("semi_axes") and conic.get("center"):
        axis = _numbers(conic["axes"][0], 4) if conic.get("axes") else "?"
        size = max(conic["semi_axes"])
        return (
            f"    {kind}{_entity(c)}: semi-axes {_numbers(conic['semi_axes'], 9)} mm at ({_numbers(conic['center'], scale=size)}), "
            f"axis ({axis}), degree {c['degree']}{residual}"
        )
    if kind == "parabola" and conic.get("vertex") and conic.get("focal_length") is not None:
        axis = _numbers(conic["axes"][0], 4) if conic.get("axes") else "?"
        return (
            f"    parabola{_entity(c)}: focal length {conic['focal_length']:.9g} mm, "
            f"vertex ({_numbers(conic['vertex'], scale=conic['focal_length'])}), "
            f"axis ({axis}), degree {c['degree']}{residual}"
        )
    reason = conic.get("reason") or ""
    degree = "" if reason.startswith("degree ") else f"degree {c['degree']}, "
    return f"    not a circle{_entity(c)}: {degree}{reason + '; ' if reason else ''}{deviation}"


def verdict(report: dict[str, Any]) -> str:
    """``error``, ``review`` (near-circles, non-circles or unreadable entities: what ``--strict`` fails on) or ``ok``."""
    if "error" in report:
        return "error"
    s = report["summary"]
    return "review" if s["near"] + s["not_circle"] + s["unreadable"] else "ok"


def summary_table(reports: list[dict[str, Any]], seconds: float) -> list[str]:
    """One row per file (exact, near, not circle, unreadable, native circles, time, peak memory, verdict) and the totals."""
    header = ("file", "exact", "near", "not circle", "unreadable", "native circles", "s", "peak MB", "result")
    rows: list[tuple[str, ...]] = []
    for r in reports:
        if "error" in r:
            rows.append((r["file"], "", "", "", "", "", "", "", "error: " + r["error"].removeprefix(r["file"] + ": ")))
            continue
        s, used = r["summary"], r["resources"]
        counts = (s["exact"], s["near"], s["not_circle"], s["unreadable"], s["native_circles"])
        rows.append((r["file"], *map(str, counts), f"{used['seconds']:.1f}", f"{used['peak_memory_mb']:.0f}", verdict(r)))
    widths = [max(len(header[i]), *(len(row[i]) for row in rows)) for i in range(len(header) - 1)]
    lines = ["  ".join(h.ljust(w) for h, w in zip(header, widths)) + "  result"]
    lines += ["  ".join(cell.ljust(w) for cell, w in zip(row, widths)) + "  " + row[-1] for row in rows]
    lines.append(totals(Counter(verdict(r) for r in reports), seconds))
    return lines


def totals(counts: Mapping[str, int], seconds: float) -> str:
    """The summary's last line from the number of files of each :func:`verdict` (``ok``, ``review``, ``error``)."""
    return (
        f"{counted(sum(counts.values()), 'file')} in {seconds:.1f} s: {counts.get('ok', 0)} ok, {counts.get('review', 0)} to review "
        f"(near-circles, non-circles or unreadable entities), {counts.get('error', 0)} could not be checked"
    )
