#!/usr/bin/env python
"""``rbcad convert`` as a user types it, beside OpenCascade's read + NurbsConvert + write of the same file (issue 22).

For every STEP file given (default: ``../shared/step-samples``), each command runs ``--runs`` times in a fresh
process, in turns, so that a busy moment of the machine falls on all of them alike:

* ``baseline``: ``python scripts/corpus.py --baseline FILE OUT`` (``STEPControl_Reader``, ``BRepBuilderAPI_NurbsConvert``,
  ``STEPControl_Writer``; one core, no verification);
* ``rbcad convert FILE OUT --to nurbs --degree 5`` and ``--degree 8`` and ``--to native``, with the defaults (the
  verification on, its faces integrated on the usable cores, :mod:`rbcad._forked`);
* the same ``--degree 5`` with ``RBCAD_WORKERS=1`` (every face in one process), to show what the cores give.

The table: median wall-clock seconds of the whole process and, in brackets, its CPU seconds (user + system of the
process and its children, from ``os.wait4``); the ratio of the medians to the baseline's.  Issue 22's target: the
command within 2x of the baseline.  ``.venv/bin/python scripts/bench_typed.py [FILES] [--runs N]``.
"""

from __future__ import annotations

import argparse
import os
import statistics
import subprocess
import sys
import tempfile
from pathlib import Path

ROOT = Path(__file__).resolve().parent.parent
SAMPLES = ROOT.parent / "shared" / "step-samples"
RBCAD = str(Path(sys.executable).with_name("rbcad"))


def _commands(source: Path, out: Path) -> dict[str, tuple[list[str], dict[str, str]]]:
    """Each column's command line and the environment variables it adds."""
    convert = [RBCAD, "convert", str(source), str(out)]
    return {
        "baseline": ([sys.executable, str(ROOT / "scripts" / "corpus.py"), "--baseline", str(source), str(out)], {}),
        "nurbs-5": ([*convert, "--to", "nurbs", "--degree", "5"], {}),
        "nurbs-5, 1 worker": ([*convert, "--to", "nurbs", "--degree", "5"], {"RBCAD_WORKERS": "1"}),
        "nurbs-8": ([*convert, "--to", "nurbs", "--degree", "8"], {}),
        "native": ([*convert, "--to", "native"], {}),
    }


def _timed(args: list[str], extra: dict[str, str]) -> tuple[float, float]:
    """Wall-clock and CPU seconds (user + system, children included) of one run; it must exit 0."""
    import time

    start = time.perf_counter()
    process = subprocess.Popen(args, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE, env={**os.environ, **extra})
    assert process.stderr is not None
    err = process.stderr.read()
    _, status, usage = os.wait4(process.pid, 0)
    wall = time.perf_counter() - start
    if os.waitstatus_to_exitcode(status) != 0:
        raise SystemExit(f"{' '.join(args)} failed: {err.decode(errors='replace').strip()[-300:]}")
    return wall, usage.ru_utime + usage.ru_stime


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("files", nargs="*", type=Path, help="STEP files (default: ../shared/step-samples/*)")
    parser.add_argument("--runs", type=int, default=3, help="runs of each command per file (default 3)")
    options = parser.parse_args()
    files = options.files or sorted(p for p in SAMPLES.iterdir() if p.suffix.lower() in (".stp", ".step"))
    print("## 21. `rbcad convert` as typed beside OpenCascade's read + NurbsConvert + write (`scripts/bench_typed.py`)\n")
    print(f"{len(os.sched_getaffinity(0))} usable cores, load {os.getloadavg()[0]:.2f} at the start; median of {options.runs} runs;")
    print("seconds of the whole process (its CPU seconds, children included); target: within 2x of the baseline.\n")
    with tempfile.TemporaryDirectory() as folder:
        names = list(_commands(Path("F"), Path("O")))
        print("| file | " + " | ".join(names) + " | nurbs-5 / baseline | nurbs-8 / baseline |")
        print("|---|" + "---:|" * (len(names) + 2))
        for source in files:
            times: dict[str, list[tuple[float, float]]] = {name: [] for name in names}
            for _ in range(options.runs):
                for name, (args, extra) in _commands(source, Path(folder) / "out.step").items():
                    times[name].append(_timed(args, extra))
            wall = {name: statistics.median(w for w, _ in runs) for name, runs in times.items()}
            cpu = {name: statistics.median(c for _, c in runs) for name, runs in times.items()}
            cells = [f"{wall[name]:.2f} ({cpu[name]:.2f})" for name in names]
            ratios = [f"{wall[name] / wall['baseline']:.2f}" for name in ("nurbs-5", "nurbs-8")]
            print(f"| {source.name} | " + " | ".join(cells) + " | " + " | ".join(ratios) + " |", flush=True)


if __name__ == "__main__":
    main()
