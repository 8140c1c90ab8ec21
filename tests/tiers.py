"""Which test modules are *pure*: they exercise only rbcad's pure layers, so the OCP version cannot change them.

A test module is pure when nothing in it, nor in the ``tests`` modules it imports, can reach OpenCascade or a CAD
library: no import of ``OCP``, ``build123d``, ``cadquery``, ``gmsh``, ``rbcad.occ``, ``rbcad.build123d``,
``rbcad.cadquery`` or ``rbcad.cli`` (at module level or in a function), no string naming one of them (an
``importorskip("OCP")``, a ``-m rbcad.cli``), no ``subprocess`` (a child could import anything).  The rule is
read off the source, so it errs one way only: a module it calls pure imports none of it (``tests/test_tiers.py``
checks that in a fresh interpreter); a module it cannot prove pure runs in both environments.

``scripts/test`` runs pure modules in ``.venv`` only (the pure layers are the same code on the same pinned numpy
there), everything else in ``.venv`` and ``.venv-cadquery``.
"""

from __future__ import annotations

import ast
import functools
from pathlib import Path

TESTS = Path(__file__).resolve().parent
#: Where a test's own imports of plain names are found (``import iga_poisson`` after a ``sys.path`` insert).
LOCAL = (TESTS, TESTS.parent / "examples")

#: Module prefixes that mean OpenCascade or a CAD library (or the command, which loads them).
IMPURE = ("OCP", "build123d", "cadquery", "gmsh", "rbcad.occ", "rbcad.build123d", "rbcad.cadquery", "rbcad.cli", "subprocess")


def _docstrings(tree: ast.AST) -> set[int]:
    """The ``id`` of every docstring node in ``tree`` (prose may name OpenCascade without reaching it)."""
    found = set()
    for node in ast.walk(tree):
        if isinstance(node, ast.Module | ast.FunctionDef | ast.AsyncFunctionDef | ast.ClassDef) and node.body:
            first = node.body[0]
            if isinstance(first, ast.Expr) and isinstance(first.value, ast.Constant) and isinstance(first.value.value, str):
                found.add(id(first.value))
    return found


def _names(tree: ast.AST) -> tuple[set[str], set[str]]:
    """The modules imported anywhere in ``tree`` and its string constants but docstrings."""
    imported: set[str] = set()
    strings: set[str] = set()
    docstrings = _docstrings(tree)
    for node in ast.walk(tree):
        if isinstance(node, ast.Import):
            imported.update(alias.name for alias in node.names)
        elif isinstance(node, ast.ImportFrom) and node.module:
            base = "." * node.level + node.module
            imported.add(base)
            imported.update(f"{base}.{alias.name}" for alias in node.names)
        elif isinstance(node, ast.Constant) and isinstance(node.value, str) and id(node) not in docstrings:
            strings.add(node.value)
    return imported, strings


def _reaches(name: str) -> bool:
    return any(name == p or name.startswith(p + ".") for p in IMPURE)


@functools.cache
def is_pure(path: Path) -> bool:
    """True when the test module at ``path`` (and every ``tests.*`` module it imports) is pure, as defined above."""
    imported, strings = _names(ast.parse(path.read_text()))
    if any(_reaches(name) for name in imported):
        return False
    if any(p in text for text in strings for p in IMPURE):
        return False
    return all(is_pure(source) for source in _local_sources(imported))


def _local_sources(imported: set[str]) -> set[Path]:
    """The files of the test helpers and examples among ``imported`` (``tests.helpers``, ``.strategies``, ``iga_poisson``)."""
    found: set[Path] = set()
    for name in imported:
        parts = name.lstrip(".").split(".")
        stem = parts[1] if parts[0] == "tests" and len(parts) > 1 else parts[0]
        found.update(folder / f"{stem}.py" for folder in LOCAL if (folder / f"{stem}.py").exists())
    return found
