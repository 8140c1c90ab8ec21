"""The import graph of rbcad: no circle between its modules (module-level *and* function-level imports), and no
private name imported from another module.

A function-level import hides a circle from Python (it runs after both modules are loaded) but not from the
reader: two modules that import each other are one idea cut in two.  Every module of ``rbcad`` is parsed with
:mod:`ast`; each ``import rbcad.x`` / ``from rbcad.x import y`` (relative ones resolved; ``from pkg import mod``
points at the module ``pkg.mod``) is an edge, wherever it stands, except inside ``if TYPE_CHECKING:``: those
never run, and the kernel's base class names its subclasses there only for annotations
(``rbcad/kernel/curve.py``: ``RationalBezier``, ``RationalBSpline`` as return types).

One circle is known and left, listed in :data:`KNOWN` so that no new one hides behind it: the kernel's
``RationalBezier.to_bspline`` builds a ``RationalBSpline`` (a function-level import) while ``RationalBSpline``
cuts itself into ``RationalBezier`` pieces; the two classes are each other's inverse.
"""

from __future__ import annotations

import ast
from pathlib import Path

PACKAGE = Path(__file__).resolve().parent.parent / "rbcad"
MODULES = sorted(PACKAGE.rglob("*.py"))


def _module_name(path: Path) -> str:
    parts = list(path.relative_to(PACKAGE.parent).with_suffix("").parts)
    if parts[-1] == "__init__":
        parts.pop()
    return ".".join(parts)


NAMES = {_module_name(path): path for path in MODULES}
#: import edges known to close a circle, left out of the graph (see the module docstring).
KNOWN = {("rbcad.kernel.bezier", "rbcad.kernel.bspline")}


def _is_type_checking(node: ast.If) -> bool:
    test = node.test
    return (isinstance(test, ast.Name) and test.id == "TYPE_CHECKING") or (isinstance(test, ast.Attribute) and test.attr == "TYPE_CHECKING")


def _imports(tree: ast.AST) -> list[ast.Import | ast.ImportFrom]:
    """Every import statement in ``tree``, at any depth, except under ``if TYPE_CHECKING:``."""
    found: list[ast.Import | ast.ImportFrom] = []
    for node in ast.iter_child_nodes(tree):
        if isinstance(node, ast.If) and _is_type_checking(node):
            for child in node.orelse:
                found.extend(_imports(ast.Module(body=[child], type_ignores=[])))
            continue
        if isinstance(node, ast.Import | ast.ImportFrom):
            found.append(node)
        found.extend(_imports(node))
    return found


def _resolved(module: str, path: Path, node: ast.ImportFrom) -> str:
    """The absolute package or module a ``from ... import`` names (relative levels resolved)."""
    if node.level == 0:
        return node.module or ""
    package = module.split(".") if path.name == "__init__.py" else module.split(".")[:-1]
    base = package[: len(package) - (node.level - 1)]
    return ".".join(base + ([node.module] if node.module else []))


def _targets(module: str, path: Path, node: ast.Import | ast.ImportFrom) -> set[str]:
    """The rbcad modules one import statement loads by name (the innermost existing module of each)."""
    if isinstance(node, ast.Import):
        names = [alias.name for alias in node.names]
    else:
        source = _resolved(module, path, node)
        names = [f"{source}.{alias.name}" if f"{source}.{alias.name}" in NAMES else source for alias in node.names]
    targets = set()
    for name in names:
        while name and name not in NAMES:
            name = name.rpartition(".")[0]
        if name and name != module:
            targets.add(name)
    return targets


def import_graph() -> dict[str, set[str]]:
    graph: dict[str, set[str]] = {}
    for module, path in NAMES.items():
        tree = ast.parse(path.read_text(), str(path))
        targets = set().union(*(_targets(module, path, node) for node in _imports(tree)))
        graph[module] = {target for target in targets if (module, target) not in KNOWN}
    return graph


def find_cycle(graph: dict[str, set[str]]) -> list[str] | None:
    """One cycle of ``graph`` as the list of its modules (first repeated at the end), or ``None``."""
    state: dict[str, int] = {}  # 1: on the current path, 2: done
    path: list[str] = []

    def visit(node: str) -> list[str] | None:
        state[node] = 1
        path.append(node)
        for target in sorted(graph.get(node, ())):
            if state.get(target) == 1:
                return path[path.index(target) :] + [target]
            if target not in state and (cycle := visit(target)):
                return cycle
        path.pop()
        state[node] = 2
        return None

    for node in sorted(graph):
        if node not in state and (cycle := visit(node)):
            return cycle
    return None


def test_the_graph_sees_module_and_function_level_imports() -> None:
    graph = import_graph()
    assert len(graph) == len(MODULES) > 50
    assert "rbcad.occ.shapes" in graph["rbcad.occ.verify"]  # module level
    assert "rbcad.occ.step" in graph["rbcad.cli.convert"]  # inside a function (the command starts without OCP)


def test_the_cycle_finder_reports_a_cycle() -> None:
    assert find_cycle({"a": {"b"}, "b": {"c"}, "c": {"a"}, "d": set()}) == ["a", "b", "c", "a"]
    assert find_cycle({"a": {"b"}, "b": set()}) is None


def test_no_import_cycle_between_rbcad_modules() -> None:
    cycle = find_cycle(import_graph())
    assert cycle is None, "import cycle: " + " -> ".join(cycle or [])


def _private_imports(module: str, path: Path) -> list[str]:
    """``source.name`` for each private name (``_x``, not a module) that ``module`` imports from another rbcad module."""
    found = []
    for node in _imports(ast.parse(path.read_text(), str(path))):
        if not isinstance(node, ast.ImportFrom):
            continue
        source = _resolved(module, path, node)
        if source.split(".")[0] != "rbcad":
            continue
        for alias in node.names:
            name = alias.name
            if name.startswith("_") and not name.startswith("__") and f"{source}.{name}" not in NAMES:
                found.append(f"{source}.{name}")
    return found


def test_no_private_name_is_imported_across_modules() -> None:
    """A module's ``_name`` is its own: what another module needs is a public name (the *modules* ``_hazmat``,
    ``_compat``, ``_validate``, ... are private to the package, their functions public names of them).  Ruff's
    PLC2701 cannot say this: it exempts imports from the same top-level package."""
    offenders = {module: names for module, path in NAMES.items() if (names := _private_imports(module, path))}
    assert offenders == {}
