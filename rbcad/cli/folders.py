"""Whole folders for ``rbcad convert`` and ``rbcad export``: every STEP file under IN_DIR to OUT_DIR, a child per file.

* :func:`folder_jobs` — the (input, output) pairs: every ``*.step`` / ``*.stp`` (any case) under IN_DIR, and the
  same relative path under OUT_DIR (its suffix replaced by the format's for ``export``).
* :func:`run_folder` — each pair's job in a child of its own (:func:`rbcad.cli.children.run_in_child`: wall-clock
  and memory limits, a crash is that file's error), ``jobs`` at a time; an output that exists and is newer than
  its input is skipped (``force`` redoes it).  A child killed mid-write leaves nothing: its hidden temporary file
  is removed, and the output, if one was there, is untouched.
* :func:`summary_table` — one row per file and the totals (:func:`totals`, from a stream of reports).
* :func:`lazy_folder_jobs` — the pairs found as the folder is walked, for ``--results`` (:mod:`rbcad.cli.results`).

Each file's report is the single-file command's (``rbcad convert --json``, ``rbcad export --json``: ``input`` and
``output`` are the paths) with ``resources``; a file that failed is ``{"input", "output", "error"}``, one skipped
``{"input", "output", "skipped": "up to date"}``.
"""

from __future__ import annotations

import os
from collections import Counter
from collections.abc import Callable, Iterator, Mapping
from dataclasses import dataclass
from pathlib import Path
from typing import Any

from rbcad._files import remove_temporaries
from rbcad.cli.arguments import step_files
from rbcad.cli.children import Limits, run_in_child
from rbcad.cli.engines import Engine
from rbcad.cli.results import walk
from rbcad.cli.wording import counted
from rbcad.errors import RbcadError, StepError

__all__ = [
    "FileJob",
    "FolderJob",
    "folder_jobs",
    "lazy_folder_jobs",
    "run_folder",
    "run_file",
    "summary_table",
    "totals",
    "outcome",
    "is_up_to_date",
]


@dataclass(frozen=True)
class FileJob:
    """One file of a folder: read ``source``, write ``target``."""

    source: Path
    target: Path


def folder_jobs(source: str | os.PathLike[str], target: str | os.PathLike[str], suffix: str | None = None) -> list[FileJob]:
    """Every STEP file under the folder ``source`` paired with the same relative path under ``target``, sorted.

    ``suffix`` (e.g. ``".igs"``) replaces the outputs' suffix.  ``target`` may not exist yet (its parent must); it
    may not be a file, nor ``source`` itself or a folder inside it (a second run would read the outputs).
    """
    given, out = _checked_folders(source, target)
    return [_paired(path, given, out, suffix) for path in step_files(given)]


def _paired(path: Path, given: Path, out: Path, suffix: str | None) -> FileJob:
    """The input ``path`` under the folder ``given`` with its output: the same relative path under ``out``."""
    relative = path.relative_to(given)
    return FileJob(path, out / (relative.with_suffix(suffix) if suffix else relative))


def _checked_folders(source: str | os.PathLike[str], target: str | os.PathLike[str]) -> tuple[Path, Path]:
    """``(INPUT, OUTPUT)`` folders of a batch, or the one-line error: OUTPUT a file, its parent missing, inside INPUT."""
    given, out = Path(source), Path(target)
    if out.exists() and not out.is_dir():
        raise StepError(f"OUTPUT must be a folder when INPUT is one ({str(given)!r}), got the file {str(out)!r}")
    if not out.exists() and not out.parent.is_dir():
        raise StepError(f"OUTPUT {str(out)!r}: its parent folder {str(out.parent)!r} does not exist")
    inside, root = out.resolve(), given.resolve()
    if inside == root or root in inside.parents:
        raise StepError(f"OUTPUT {str(out)!r} must not be INPUT {str(given)!r} or lie inside it (a second run would read the outputs)")
    return given, out


def is_up_to_date(job: FileJob) -> bool:
    """The output exists and was written after its input was last changed."""
    try:
        return job.target.stat().st_mtime_ns > job.source.stat().st_mtime_ns
    except OSError:
        return False


def run_folder(
    files: list[FileJob],
    job: str,
    options: dict[str, Any],
    limits: Limits,
    jobs: int = 1,
    force: bool = False,
    on_result: Callable[[dict[str, Any]], None] | None = None,
    engine: Engine | None = None,
) -> list[dict[str, Any]]:
    """``job(source, target, **options)`` (``"module:function"``) for each file in a child of its own; the reports in order.

    The job returns the file's JSON-ready report and raises an :class:`~rbcad.errors.RbcadError` of one line when
    the file cannot be done (it writes nothing then).  ``on_result`` is called as each file is done; ``engine``
    (default: here, ``jobs`` at a time) is where (:mod:`rbcad.cli.engines`).
    """
    return (engine or Engine("local", jobs)).ordered(files, FolderJob(job, options, limits, force), on_result)


@dataclass(frozen=True)
class FolderJob:
    """One file of a folder: ``job`` (``"module:function"``) in a child under ``limits``; its report with ``input`` and
    ``output``, ``skipped`` when the output is up to date (unless ``force``), or its ``error`` (picklable: a Ray task)."""

    job: str
    options: dict[str, Any]
    limits: Limits
    force: bool = False

    def __call__(self, item: FileJob) -> dict[str, Any]:
        entry: dict[str, Any] = {"input": str(item.source), "output": str(item.target)}
        if not self.force and is_up_to_date(item):
            return entry | {"skipped": "up to date"}
        try:
            return entry | run_file(self.job, item, self.options, self.limits)
        except RbcadError as exc:
            return self.failed(item, str(exc))

    def failed(self, item: FileJob, message: str) -> dict[str, Any]:
        """The report of a file that could not be done (nothing written for it)."""
        return {"input": str(item.source), "output": str(item.target), "error": _naming(message, item.source)}


def run_file(job: str, item: FileJob, options: dict[str, Any], limits: Limits) -> dict[str, Any]:
    """``job(source, target, **options)`` for one file in a child of its own (its folder made first); its report.

    Raises the job's one-line :class:`~rbcad.errors.RbcadError`, or the limit or the signal that ended the child
    (whose half-written temporary file is then removed).
    """
    try:
        item.target.parent.mkdir(parents=True, exist_ok=True)
    except OSError as exc:
        raise StepError(f"{item.source}: cannot create the folder {str(item.target.parent)!r} ({exc.strerror})") from None
    remove_temporaries(item.target)  # what a run killed with SIGKILL while it wrote this file left (a resumed run)
    arguments = (str(item.source), str(item.target))
    return run_in_child(job, arguments, item.source, limits, lambda: remove_temporaries(item.target), options)


def _naming(message: str, source: Path) -> str:
    """``message`` starting with the file it is about (errors raised deep in a job may name only the entity)."""
    return message if message.startswith(str(source)) or str(source) in message else f"{source}: {message}"


def _outcome(report: dict[str, Any]) -> tuple[str, str, str]:
    """(result, what was done, volume change of the file written) of one file's report."""
    if "error" in report:
        return "error: " + report["error"].removeprefix(report["input"] + ": "), "", ""
    if "skipped" in report:
        return "skipped (" + report["skipped"] + ")", "", ""
    if report.get("to") == "native":
        done = f"{counted(report['surfaces_replaced'], 'surface')}, {counted(report['curves_replaced'], 'curve')} native"
    elif "patches" in report:
        done = f"{counted(report['patches'], 'patch')} of degree {report['degree']}"
    else:
        done = f"{report['exact_faces']}/{report['faces']} faces of degree {report['degree']}"
    before, written = report.get("volume_before"), report.get("file", {}).get("volume")
    change = f"{(written - before) / before:+.1e}" if before and written is not None else ""
    return "ok", done, change


def summary_table(reports: list[dict[str, Any]], seconds: float) -> list[str]:
    """One row per file (what was done, the volume change of the file as read back, time, peak memory, result) and the totals."""
    header = ("file", "done", "volume (file)", "s", "peak MB")
    rows: list[tuple[str, ...]] = []
    for r in reports:
        result, done, change = _outcome(r)
        used = r.get("resources", {})
        time_cell = f"{used['seconds']:.1f}" if "seconds" in used else ""
        memory_cell = f"{used['peak_memory_mb']:.0f}" if "peak_memory_mb" in used else ""
        rows.append((r["input"], done, change, time_cell, memory_cell, result))
    widths = [max(len(header[i]), *(len(row[i]) for row in rows)) for i in range(len(header))]
    lines = ["  ".join(h.ljust(w) for h, w in zip(header, widths)) + "  result"]
    lines += ["  ".join(cell.ljust(w) for cell, w in zip(row, widths)) + "  " + row[-1] for row in rows]
    lines.append(totals(Counter(outcome(r) for r in reports), seconds))
    return lines


def outcome(report: dict[str, Any], incomplete: Callable[[dict[str, Any]], bool] | None = None) -> str:
    """One file's outcome in a word: ``error``, ``skipped``, ``incomplete`` (what ``convert --strict`` fails on: a face
    or edge kept or approximated) or ``written``."""
    if "error" in report:
        return "error"
    if "skipped" in report:
        return "skipped"
    return "incomplete" if incomplete is not None and incomplete(report) else "written"


def totals(counts: Mapping[str, int], seconds: float) -> str:
    """The summary's last line from the number of files of each :func:`outcome`."""
    count, failed, skipped = sum(counts.values()), counts.get("error", 0), counts.get("skipped", 0)
    return (
        f"{counted(count, 'file')} in {seconds:.1f} s: {count - failed - skipped} written, {skipped} skipped "
        f"(up to date; --force redoes them), {failed} failed (nothing written for them)"
    )


def lazy_folder_jobs(source: str | os.PathLike[str], target: str | os.PathLike[str], suffix: str | None = None) -> Iterator[FileJob]:
    """:func:`folder_jobs` found as it goes (the folder walked lazily, for a corpus of a million files): the same
    checks of ``source`` and ``target`` first, then each STEP file under ``source`` paired with its output."""
    given, out = _checked_folders(source, target)
    for path in walk([given]):
        yield _paired(path, given, out, suffix)
