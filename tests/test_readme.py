"""The Python examples of the README and of docs/tasks.md run as written (each in a fresh folder), in the environment they need."""

from __future__ import annotations

import importlib.util
import re
from pathlib import Path

import pytest

from tests.commands import run_code

pytestmark = pytest.mark.cli

ROOT = Path(__file__).resolve().parent.parent
README = ROOT / "README.md"
PAGES = (README, ROOT / "docs" / "tasks.md")
BLOCKS = [
    pytest.param(block, id=f"{page.name}-{index}")
    for page in PAGES
    for index, block in enumerate(re.findall(r"```python\n(.*?)```", page.read_text(), flags=re.S))
]


def needs(block: str) -> list[str]:
    match = re.match(r"# needs: ([\w, ]+)\n", block)
    return [m.strip() for m in match.group(1).split(",")] if match else []


@pytest.mark.parametrize("block", BLOCKS)
def test_readme_example_runs(block: str, tmp_path: Path) -> None:
    for module in needs(block):
        if importlib.util.find_spec(module) is None:
            pytest.skip(f"needs {module}")
    # python -c BLOCK in a fresh process, forked from a server that imported what it needs once (tests.commands)
    result = run_code(block, preload=("rbcad", *needs(block)), cwd=tmp_path, timeout=300)
    assert result.returncode == 0, result.stderr
    for step in re.findall(r'"(\w+\.step)"', block):
        assert (tmp_path / step).read_text().startswith("ISO-10303-21;")


def test_readme_shows_the_two_commands_first() -> None:
    text = README.read_text()
    first_block = text.split("```")[1]
    assert "scripts/demo" in first_block and "scripts/test" in first_block


def test_the_demo_writes_only_into_an_untracked_folder() -> None:
    """``scripts/demo`` leaves ``git status`` clean on any machine: everything it writes goes to ``demo/``, which
    .gitignore lists (another CPU rounds the last digit of a radial error of a few ulps otherwise, and the committed
    exports/ and README would change)."""
    demo = (ROOT / "scripts" / "demo").read_text()
    commands = [line for line in demo.splitlines() if line.startswith(".venv/bin/")]
    assert commands and all('--out "$out"' in line for line in commands), commands
    assert "out=demo" in demo and "/demo/" in (ROOT / ".gitignore").read_text().splitlines()
    assert "README.md" not in " ".join(commands) and "--readme" not in demo
