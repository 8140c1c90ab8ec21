#!/usr/bin/env python
"""The two batch engines side by side: :meth:`rbcad.cli.engines.Engine.ordered` of the local engine (threads here) and
:func:`rbcad.cli.ray_engine.ray_batch` (Ray tasks), at the same number of CPUs.

Two tables, measured in one run:

* **overhead** — ``--items`` items (200) of a ``one`` that does nothing (the engine alone), and of a ``one`` that
  starts a bounded child for a job that does nothing (``run_in_child("builtins:dict")``: the floor of every file
  of ``rbcad check``); seconds per item at ``--cpus`` (2).  Ray is started once for these (its start, once, in its
  own row) and warmed by a first run of each, so the rows are the steady cost per item.
* **check** — ``rbcad check``'s per-file function over the STEP files of ``--folder`` (``../shared/corpus``; the
  first ``--files`` of them): wall clock and files per second of the local engine with ``--jobs N`` and of ``ray_batch`` with
  a Ray started for it (``address=None``, its start and shutdown included, as ``--engine ray`` on one machine
  would do), and whether the reports are the same file for file (timing fields aside).

Run with nothing else heavy on the machine: ``PYTHONPATH=. .venv/bin/python scripts/bench_engines.py``.
"""

from __future__ import annotations

import argparse
import logging
import os
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from rbcad.cli.arguments import step_files
from rbcad.cli.check import check_file
from rbcad.cli.children import Limits, run_in_child
from rbcad.cli.engines import Engine
from rbcad.cli.ray_engine import ray_batch
from rbcad.errors import RbcadError

ROOT = Path(__file__).resolve().parent.parent
CORPUS = ROOT.parent / "shared" / "corpus"


def nothing(item: str) -> dict[str, Any]:
    """The engine alone: a report made of the item."""
    return {"file": item}


def empty_child(item: str) -> dict[str, Any]:
    """A bounded child that does nothing: the floor of each file of a batch."""
    return {"file": item} | run_in_child("builtins:dict", (), Path(item), Limits(60.0, 2048))


def checked(path: Path) -> dict[str, Any]:
    """``rbcad check``'s per-file function: the report, or the error line."""
    try:
        return check_file(path)
    except RbcadError as exc:
        return {"file": str(path), "error": str(exc)}


def timed(run: Callable[[], Any]) -> float:
    start = time.perf_counter()
    run()
    return time.perf_counter() - start


def on_ray(items: list[Any], one: Callable[[Any], dict[str, Any]], address: str | None = None) -> list[dict[str, Any]]:
    reports: list[dict[str, Any]] = []
    ray_batch(items, one, address=address, on_result=reports.append)
    return reports


def overhead(count: int, cpus: int) -> list[tuple[str, str, str]]:
    """Rows (what, local engine, Ray) of seconds per item, and Ray's start."""
    import ray

    items = [f"item{index}" for index in range(count)]
    os.environ.setdefault("RAY_USAGE_STATS_ENABLED", "0")
    start = timed(lambda: ray.init(num_cpus=cpus, include_dashboard=False, log_to_driver=False, logging_level=logging.ERROR))
    rows = [("Ray started here (ray.init, once)", "", f"{start:.2f} s")]
    try:
        for name, one in (("one = nothing (the engine alone)", nothing), ("one = an empty bounded child (run_in_child)", empty_child)):
            Engine("local", cpus).ordered(items[:cpus], one)
            on_ray(items, one)  # warm: Ray's workers started, their fork servers too
            local = timed(lambda: Engine("local", cpus).ordered(items, one))
            remote = timed(lambda: on_ray(items, one))
            rows.append((name, f"{1e3 * local / count:.2f} ms", f"{1e3 * remote / count:.2f} ms"))
    finally:
        ray.shutdown()
    return rows


def without_timing(reports: list[dict[str, Any]]) -> dict[str, dict[str, Any]]:
    return {r["file"]: {k: v for k, v in r.items() if k != "resources"} for r in reports}


def check_rows(files: list[Path], cpus: int) -> list[tuple[str, str, str]]:
    """Rows (what, local engine, Ray) of the check of ``files``."""
    reports: dict[str, list[dict[str, Any]]] = {}
    seconds = {
        "local": timed(lambda: reports.__setitem__("local", Engine("local", cpus).ordered(files, checked))),
        "ray": timed(lambda: reports.__setitem__("ray", on_ray(files, checked))),
    }
    same = without_timing(reports["local"]) == without_timing(reports["ray"])
    errors = {engine: sum("error" in r for r in found) for engine, found in reports.items()}
    return [
        (f"rbcad check of {len(files)} files: wall clock", f"{seconds['local']:.1f} s", f"{seconds['ray']:.1f} s (Ray's start included)"),
        ("files per second", f"{len(files) / seconds['local']:.2f}", f"{len(files) / seconds['ray']:.2f}"),
        ("files that could not be checked", str(errors["local"]), str(errors["ray"])),
        ("the same reports, file for file (timing aside)", "", "yes" if same else "NO"),
    ]


def table(rows: list[tuple[str, str, str]], cpus: int) -> list[str]:
    header = ("", f"local --jobs {cpus}", f"ray_batch ({cpus} CPUs)")
    widths = [max(len(row[i]) for row in [header, *rows]) for i in range(3)]
    lines = ["| " + " | ".join(cell.ljust(w) for cell, w in zip(header, widths)) + " |"]
    lines.append("|" + "|".join("-" * (w + 2) for w in widths) + "|")
    lines += ["| " + " | ".join(cell.ljust(w) for cell, w in zip(row, widths)) + " |" for row in rows]
    return lines


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0] if __doc__ else None)
    parser.add_argument("--folder", type=Path, default=CORPUS, help="the STEP files to check (default ../shared/corpus)")
    parser.add_argument("--files", type=int, default=None, help="check only the first N files of the folder")
    parser.add_argument("--items", type=int, default=200, help="items of the overhead runs (default 200)")
    parser.add_argument("--cpus", type=int, default=2, help="jobs of the local engine, CPUs of Ray (default 2)")
    parser.add_argument("--no-check", action="store_true", help="the overhead table only")
    args = parser.parse_args()
    print(f"== overhead per item ({args.items} items, {args.cpus} CPUs)")
    print("\n".join(table(overhead(args.items, args.cpus), args.cpus)))
    if not args.no_check:
        files = step_files(args.folder)[: args.files]
        print(f"\n== rbcad check over {args.folder} ({len(files)} files, {args.cpus} CPUs)")
        print("\n".join(table(check_rows(files, args.cpus), args.cpus)))


if __name__ == "__main__":
    main()
