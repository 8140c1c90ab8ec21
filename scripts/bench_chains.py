"""The crash corpus as a table: every chain of ``tests/chains.py`` for the CAD library installed here, native and rbcad.

Run it with each environment's interpreter (``.venv``: build123d on OCP 8.0; ``.venv-cadquery``: CadQuery on OCP
7.9).  Each chain is one child process (``python -m tests.chains LIBRARY CHAIN``), as in ``tests/test_chains.py``;
the table gives, per chain, the native part's face count and, for rbcad's circles at each degree and representation,
OpenCascade's volume (area, for a section) relative to the native twin's and the face count, or the error.
"""

from __future__ import annotations

import argparse
import importlib.util
import json
import subprocess
import sys
import time
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parent.parent
sys.path.insert(0, str(ROOT))

from tests import chains  # the repository's tests package, beside this script

SHORT = {"measurable": "m", "as-built": "a", "per-span": "p"}


def _cell(outcome: dict[str, Any], native: dict[str, Any]) -> str:
    """``ΔV/V (faces)``, ``invalid``, or the error's type."""
    if "error" in outcome:
        return "error: " + outcome["error"].split(":")[0]
    key = "volume" if "volume" in native else "area"
    text = f"{outcome[key] / native[key] - 1:+.1e} ({outcome['faces']})"
    return text if outcome["valid"] else "invalid " + text


def _row(library: str, chain: str) -> tuple[list[str], float]:
    """The table row of one chain, and the child's seconds."""
    start = time.perf_counter()
    run = subprocess.run([sys.executable, "-m", "tests.chains", library, chain], cwd=ROOT, capture_output=True, text=True, timeout=900)
    seconds = time.perf_counter() - start
    outcomes = [json.loads(line) for line in run.stdout.splitlines() if line.startswith('{"case"')]
    if run.returncode != 0 or not outcomes:
        return [chain, f"died ({run.returncode})"] + [""] * (len(chains.cases()) - 1), seconds
    native, *cases = outcomes
    return [chain, str(native.get("faces"))] + [_cell(outcome, native) for outcome in cases], seconds


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--chains", nargs="*", help="only these chains")
    arguments = parser.parse_args()
    (library,) = [name for name in chains.LIBRARIES if importlib.util.find_spec(name) is not None]
    names = arguments.chains or list(chains.LIBRARIES[library][0]())
    heads = [f"{case['degree']}{SHORT[case['representation']]}" for case in chains.cases()[1:]]
    print(f"{library}: OpenCascade's volume of the rbcad part relative to the native twin's (faces); columns: degree and")
    print("representation (m measurable, a as-built, p per-span)\n")
    print("| chain | native faces | " + " | ".join(heads) + " |")
    print("|---|---|" + "---|" * len(heads))
    total = 0.0
    for name in names:
        row, seconds = _row(library, name)
        total += seconds
        print("| " + " | ".join(row) + " |", flush=True)
    print(f"\n{len(names)} chains, {total:.0f} s in child processes")


if __name__ == "__main__":
    main()
