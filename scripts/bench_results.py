#!/usr/bin/env python
"""How ``--results FILE`` scales: a results file of a million lines, resumed and summarised by the command as typed.

Makes a folder of the STEP files of tests/data, checks it once with ``rbcad check DIR --results FILE`` (real lines),
then pads FILE to ``--lines`` lines with copies of those real lines under other paths (a corpus already checked),
and times, in one fresh process each, what a user runs:

* ``rbcad check DIR --results FILE`` again: every file of DIR is recorded, so this is the resume's start (FILE's
  stamps read) and the summary (the outcome of each path's latest line) -- the cost of a million lines;
* the same summary in this process (``rbcad.cli.results.tally`` + ``rbcad.cli.check.totals``) with its peak memory.

Prints a table. Run: ``.venv/bin/python scripts/bench_results.py [--lines 1000000]``.
"""

from __future__ import annotations

import argparse
import json
import resource
import shutil
import subprocess
import sys
import tempfile
import time
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
RBCAD = [sys.executable, "-m", "rbcad.cli"]


def _timed(argv: list[str]) -> tuple[float, float, str]:
    """Wall seconds, peak resident MB of the child, and its stdout."""
    before = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
    start = time.perf_counter()
    out = subprocess.run(argv, capture_output=True, text=True, check=False)
    seconds = time.perf_counter() - start
    peak = resource.getrusage(resource.RUSAGE_CHILDREN).ru_maxrss
    if out.returncode not in (0, 1):
        raise SystemExit(f"{' '.join(argv)}: exit {out.returncode}: {out.stderr}")
    return seconds, max(peak, before) / 1024, out.stdout.strip().splitlines()[-1]


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--lines", type=int, default=1_000_000, help="lines of the results file (default 1000000)")
    args = parser.parse_args()
    work = Path(tempfile.mkdtemp(prefix="rbcad-bench-results-"))
    try:
        models = work / "models"
        models.mkdir()
        for path in sorted((ROOT / "tests" / "data").rglob("*")):
            if path.suffix.lower() in (".step", ".stp"):
                (models / f"{path.parent.name}-{path.name}").symlink_to(path)
        results = work / "results.jsonl"
        first = _timed([*RBCAD, "check", str(models), "--results", str(results), "--jobs", "2"])
        real = results.read_bytes().splitlines(keepends=True)
        with open(results, "ab") as handle:
            for index in range(args.lines - len(real)):
                line = json.loads(real[index % len(real)])
                line["path"] = f"/corpus/{index // 1000:04d}/{index:07d}.step"
                handle.write((json.dumps(line) + "\n").encode())
        size_mb = results.stat().st_size / 1e6
        resumed = _timed([*RBCAD, "check", str(models), "--results", str(results)])

        from rbcad.cli.check import totals
        from rbcad.cli.results import tally

        start = time.perf_counter()
        line = totals(tally(results), 0.0)
        summary = time.perf_counter() - start
        peak = resource.getrusage(resource.RUSAGE_SELF).ru_maxrss / 1024
        print(f"results file: {args.lines} lines, {size_mb:.0f} MB (real check lines of tests/data, {len(real)} files)")
        print(f"{'what':58s} {'s':>7s} {'peak MB':>8s}")
        print(f"{'rbcad check DIR --results FILE (first run, ' + str(len(real)) + ' files, --jobs 2)':58s} {first[0]:7.1f} {first[1]:8.0f}")
        print(f"{'rbcad check DIR --results FILE (resumed: nothing to do)':58s} {resumed[0]:7.1f} {resumed[1]:8.0f}")
        print(f"{'summary in process: tally() + totals()':58s} {summary:7.1f} {peak:8.0f}")
        print(f"  {resumed[2]}")
        print(f"  {line}")
    finally:
        shutil.rmtree(work, ignore_errors=True)
    return 0


if __name__ == "__main__":
    sys.exit(main())
