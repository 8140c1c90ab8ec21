#!/usr/bin/env python
"""Corpus throughput as typed: ``rbcad check DIR --results FILE`` (local engine and Ray) beside OpenCascade's bare read.

For 1 and 2 workers, on the STEP files of ``--folder`` (default ../shared/corpus), one fresh process each:

* **bare read**: a ``multiprocessing`` pool of N processes forked from one that imported OCP, each file read with
  ``STEPControl_Reader.ReadFile`` + ``TransferRoots`` (what any pipeline must pay, nothing checked);
* ``rbcad check DIR --jobs N --results FILE`` (the local engine, a bounded child per file);
* ``rbcad check DIR --engine ray --results FILE`` (Ray started by the command on N CPUs).

Runs with N = 1 are pinned to one core (``taskset -c 0``) so that neither Ray nor the forked verification uses more.
Prints files/s, MB/s, the ratio to the bare read, and the largest peak resident memory of one file's child (from
the reports). Run: ``.venv/bin/python scripts/bench_throughput.py [--folder DIR] [--workers 1 2]``.
"""

from __future__ import annotations

import argparse
import json
import multiprocessing
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
CORPUS = ROOT.parent / "shared" / "corpus"
RBCAD = [sys.executable, "-m", "rbcad.cli"]


def _read(path: str) -> int:
    from OCP.IFSelect import IFSelect_ReturnStatus
    from OCP.STEPControl import STEPControl_Reader

    reader = STEPControl_Reader()
    if reader.ReadFile(path) != IFSelect_ReturnStatus.IFSelect_RetDone:
        return 0
    return int(reader.TransferRoots())


def bare_read(files: list[str], workers: int) -> float:
    """Wall seconds of reading every file with a pool of ``workers`` processes (OCP imported before the fork)."""
    import OCP.STEPControl  # noqa: F401  (imported once, before the workers are forked)

    start = time.perf_counter()
    with multiprocessing.get_context("fork").Pool(workers) as pool:
        pool.map(_read, files, chunksize=1)
    return time.perf_counter() - start


def typed(argv: list[str], results: Path, pinned: bool) -> tuple[float, float]:
    """Wall seconds of the command as typed (one fresh process), and the largest peak MB of a file's child."""
    start = time.perf_counter()
    out = subprocess.run((["taskset", "-c", "0"] if pinned else []) + argv, capture_output=True, text=True, check=False)
    seconds = time.perf_counter() - start
    if out.returncode not in (0, 1, 2):
        raise SystemExit(f"{' '.join(argv)}: exit {out.returncode}: {out.stderr[-2000:]}")
    peaks = [json.loads(line).get("result", {}).get("resources", {}).get("peak_memory_mb", 0.0) for line in results.open()]
    return seconds, max(peaks, default=0.0)


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--folder", type=Path, default=CORPUS, help="the STEP files (default ../shared/corpus)")
    parser.add_argument("--workers", type=int, nargs="+", default=[1, 2], help="worker counts (default 1 2)")
    parser.add_argument("--no-ray", action="store_true", help="leave out the Ray rows")
    args = parser.parse_args()
    files = sorted(str(p) for p in args.folder.rglob("*") if p.suffix.lower() in (".step", ".stp") and p.is_file())
    megabytes = sum(Path(f).stat().st_size for f in files) / 1e6
    work = Path(tempfile.mkdtemp(prefix="rbcad-bench-throughput-"))
    rows = []
    try:
        for workers in args.workers:
            pinned = workers == 1
            bare = bare_read(files, workers)
            rows.append((workers, "bare read (ReadFile + TransferRoots, a pool)", bare, None, bare))
            engines = [("local", ["--jobs", str(workers)])] + ([] if args.no_ray else [("ray", ["--engine", "ray"])])
            for engine, options in engines:
                results = work / f"{engine}-{workers}.jsonl"
                seconds, peak = typed([*RBCAD, "check", str(args.folder), "--results", str(results), *options], results, pinned)
                rows.append((workers, f"rbcad check DIR --results F {' '.join(options)}", seconds, peak, bare))
    finally:
        shutil.rmtree(work, ignore_errors=True)
    print(f"{len(files)} files, {megabytes:.1f} MB ({args.folder}); N = 1 pinned to one core")
    print(f"{'N':>2s}  {'what':50s} {'s':>7s} {'files/s':>8s} {'MB/s':>6s} {'x bare':>7s} {'peak MB of a child':>19s}")
    for workers, what, seconds, peak, bare in rows:
        peak_text = "" if peak is None else f"{peak:.0f}"
        print(
            f"{workers:2d}  {what:50s} {seconds:7.1f} {len(files) / seconds:8.2f} {megabytes / seconds:6.2f} "
            f"{bare / seconds:7.2f} {peak_text:>19s}"
        )
    return 0


if __name__ == "__main__":
    sys.exit(main())
