"""The API reference (mkdocs.yml, docs/api/) covers every module, and its role rewriting does what it says.

The build itself (``mkdocs build --strict``: every cross-reference resolves) runs in scripts/test beside ruff and
mypy; these tests keep the reference complete as modules are added.
"""

from __future__ import annotations

import re
import sys
from pathlib import Path

import pytest

ROOT = Path(__file__).resolve().parent.parent
API = ROOT / "docs" / "api"


def documented() -> set[str]:
    """Every module or package named by a ``::: name`` directive in docs/api/."""
    return {m for page in API.glob("*.md") for m in re.findall(r"^::: ([\w.]+)", page.read_text(), flags=re.M)}


def modules() -> dict[str, bool]:
    """Every module of rbcad (name: is it a package), from the files, importing nothing: a module inside a private
    package other than the hazmat layer, and ``__main__``, left out."""
    found = {}
    for path in sorted((ROOT / "rbcad").rglob("*.py")):
        parts = list(path.relative_to(ROOT).with_suffix("").parts)
        if parts[-1] == "__init__":
            parts.pop()
        if parts[-1] == "__main__" or any(p.startswith("_") and p != "_hazmat" for p in parts[1:-1]):
            continue
        found[".".join(parts)] = path.name == "__init__.py"
    return found


@pytest.mark.parametrize("module", [m for m in modules() if m != "rbcad"])
def test_every_module_is_in_the_api_reference(module: str) -> None:
    """A new module without a ``::: module`` in docs/api fails here, naming it; a package is covered by its modules."""
    listed = documented()
    covered = module in listed or (modules()[module] and any(name.startswith(module + ".") for name in listed))
    assert covered, f"{module} is in no docs/api/*.md page (add '::: {module}')"


def test_every_directive_names_a_module() -> None:
    """No stale ``::: name``: each is a module of rbcad (griffe would fail the build less clearly)."""
    known = modules()
    for name in documented():
        assert name in known, f"docs/api names {name}, which is not a module of rbcad"


def test_roles_become_links_and_code() -> None:
    pytest.importorskip("griffe", reason="mkdocstrings (the docs extra) is in .venv")
    sys.path.insert(0, str(ROOT / "docs" / "_ext"))
    try:
        import sphinx_roles
    finally:
        sys.path.pop(0)
    text = "See :func:`rbcad.occ.step.export_step`, :class:`~rbcad.RationalBezier`, :func:`to_nurbs` and :math:`x^2`."
    out = sphinx_roles.MATH.sub(lambda m: rf"\({m.group(1)}\)", sphinx_roles.ROLE.sub(sphinx_roles.markdown, text))
    assert (
        out
        == r"See [`rbcad.occ.step.export_step`][rbcad.occ.step.export_step], [`RationalBezier`][rbcad.RationalBezier], `to_nurbs` and \(x^2\)."
    )
