"""The ``pure`` tier (tests/tiers.py) cannot lie: a module it calls pure imports no OpenCascade nor CAD library."""

from __future__ import annotations

import subprocess
import sys
from pathlib import Path

import pytest

from tests.tiers import IMPURE, TESTS, is_pure

pytestmark = pytest.mark.second  # the tiers of the test suite itself: the same on either OCP version

PURE = sorted(p.stem for p in TESTS.glob("test_*.py") if is_pure(p))


def test_the_pure_modules_import_no_opencascade_in_a_fresh_interpreter() -> None:
    """Every pure module imported in one fresh interpreter: none of ``IMPURE`` is then in ``sys.modules``."""
    code = (
        "import sys, importlib\n"
        f"for name in {PURE!r}: importlib.import_module('tests.' + name)\n"
        f"print(sorted(m for m in sys.modules if any(m == p or m.startswith(p + '.') for p in {IMPURE!r} if p != 'subprocess')))"
    )
    done = subprocess.run([sys.executable, "-c", code], cwd=TESTS.parent, capture_output=True, text=True, timeout=300)
    assert done.returncode == 0, done.stderr
    assert done.stdout.strip() == "[]", f"a pure module imported {done.stdout.strip()}"
    assert len(PURE) >= 10  # the kernel, circles and analysis tests at least


def test_a_module_reaching_opencascade_is_not_pure(tmp_path: Path) -> None:
    for source in [
        "from rbcad.occ.step import export_step\n",
        "def test_x():\n    from OCP.gp import gp_Pnt\n",
        "import pytest\npytest.importorskip('build123d')\n",
        "import subprocess\n",
        "from tests.helpers import ulps\nimport gmsh\n",
    ]:
        path = tmp_path / f"test_{abs(hash(source))}.py"
        path.write_text(source)
        assert not is_pure(path), source
    pure = tmp_path / "test_pure.py"
    pure.write_text('"""Not OpenCascade: OCP is named in prose only."""\nimport numpy as np\nfrom rbcad import circles\n')
    assert is_pure(pure)
