"""The isogeometric worked example as typed: ``python examples/iga_poisson.py`` writes its plot and note, and refuses
bad ``--elements`` in one line, writing nothing (the study itself: tests/test_iga_poisson.py)."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

pytest.importorskip("nutils", reason="nutils is in the [iga] extra (scripts/test installs it)")

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"
#: numpy and nutils only, no OpenCascade: one environment runs it (the one with less to do, tests/conftest.py).
pytestmark = pytest.mark.second


@pytest.mark.cli
def test_example_command_writes_plot_and_note(tmp_path: Path) -> None:
    done = subprocess.run(
        [sys.executable, str(EXAMPLES / "iga_poisson.py"), "--out", str(tmp_path), "--degrees", "2", "--elements", "2", "4"],
        capture_output=True,
        text=True,
        timeout=600,
    )
    assert done.returncode == 0, done.stderr
    assert "| 2 | exact |" in done.stdout
    assert (tmp_path / "figures" / "iga-poisson.png").read_bytes()[:8] == b"\x89PNG\r\n\x1a\n"
    note = (tmp_path / "iga-poisson.md").read_text()
    assert "figures/iga-poisson.png" in note and "| 2 | polynomial |" in note


@pytest.mark.cli
@pytest.mark.parametrize("elements", [["0", "4"], ["4"], ["2", "1000"]])
def test_example_command_rejects_bad_elements_in_one_line(tmp_path: Path, elements: list[str]) -> None:
    done = subprocess.run(
        [sys.executable, str(EXAMPLES / "iga_poisson.py"), "--out", str(tmp_path), "--elements", *elements],
        capture_output=True,
        text=True,
        timeout=120,
    )
    assert done.returncode == 2
    assert "--elements" in done.stderr and "Traceback" not in done.stderr
    assert not list(tmp_path.iterdir())
