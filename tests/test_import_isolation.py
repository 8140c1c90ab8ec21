"""The layering rule: only ``rbcad/occ/``, the adapters (``rbcad/build123d/``, ``rbcad/cadquery/``) and the
command (``rbcad/cli/``) may import OpenCascade, build123d or CadQuery; every other module is pure maths.

Checked two ways over every module of the package, so a new module is covered without being listed:
statically (no import statement of a CAD library anywhere in a pure module, not even inside a function)
and dynamically (importing every pure module loads none of them, nor the optional heavy libraries).
"""

from __future__ import annotations

import ast
import subprocess
import sys
from pathlib import Path

import pytest

pytestmark = pytest.mark.cli

PACKAGE = Path(__file__).resolve().parent.parent / "rbcad"
CAD = {"OCP", "build123d", "cadquery"}
#: Optional libraries that a pure import must not load either (they load when a function needs them).
OPTIONAL = {"matplotlib", "trimesh", "scipy", "splipy", "rhino3dm", "pygismo", "nutils", "treelog"}
CAD_LAYERS = ("occ", "build123d", "cadquery", "cli")


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(PACKAGE.parent).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


def _is_pure(path: Path) -> bool:
    return path.relative_to(PACKAGE).parts[0] not in CAD_LAYERS


def _imported_roots(path: Path) -> set[str]:
    roots: set[str] = set()
    for node in ast.walk(ast.parse(path.read_text(), str(path))):
        if isinstance(node, ast.Import):
            roots.update(alias.name.split(".")[0] for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.level == 0 and node.module:
            roots.add(node.module.split(".")[0])
    return roots


MODULES = sorted(PACKAGE.rglob("*.py"))
PURE = [p for p in MODULES if _is_pure(p) and p.name != "__main__.py"]


def test_the_rule_covers_every_module() -> None:
    assert len(PURE) >= 20 and len(MODULES) > len(PURE)
    assert {p.relative_to(PACKAGE).parts[0] for p in MODULES} >= {"kernel", "circles", "analysis", *CAD_LAYERS}


def test_pure_modules_have_no_cad_import_statement() -> None:
    offenders = {_module_name(p): sorted(_imported_roots(p) & CAD) for p in PURE}
    assert {name: roots for name, roots in offenders.items() if roots} == {}


def test_importing_every_pure_module_loads_no_cad_or_optional_library() -> None:
    """Also the command's entry module: ``rbcad --help`` must start without OpenCascade."""
    names = [_module_name(p) for p in PURE] + ["rbcad.cli", "rbcad.cli.main", "rbcad.cli.jobs"]
    code = (
        "import importlib, sys\n"
        f"for name in {names!r}:\n"
        "    importlib.import_module(name)\n"
        f"bad = sorted(m for m in sys.modules if m.split('.')[0] in {sorted(CAD | OPTIONAL)!r})\n"
        "print(','.join(bad))\n"
    )
    out = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, check=True)
    assert out.stdout.strip() == "", f"importing the pure modules loaded: {out.stdout.strip()}"


def test_public_names() -> None:
    import rbcad

    for name in ["RationalBezier", "RationalBSpline", "RationalCurve", "bernstein_product", "RbcadError", "__version__"]:
        assert hasattr(rbcad, name)
    assert issubclass(rbcad.RbcadError, ValueError)


def test_the_layers_are_attributes_of_rbcad_imported_on_first_use() -> None:
    """``import rbcad; rbcad.circles`` works, and reaching the layers (``rbcad.occ`` too, whose modules import OCP
    only when imported themselves) loads no CAD library."""
    code = (
        "import sys, rbcad\n"
        "assert 'rbcad.circles' not in sys.modules\n"
        "assert rbcad.circles.circle(8).degree == 8 and rbcad.analysis.speed_ratio and rbcad.interop and rbcad.occ\n"
        f"loaded = set({sorted(CAD)!r}) & {{m.split('.')[0] for m in sys.modules}}\n"
        "assert not loaded, loaded\n"
        "assert 'circles' in dir(rbcad)\n"
        "try:\n    rbcad.nothing\nexcept AttributeError as exc:\n    assert \"no attribute 'nothing'\" in str(exc)\n"
    )
    result = subprocess.run([sys.executable, "-c", code], capture_output=True, text=True, timeout=300)
    assert result.returncode == 0, result.stderr
