#!/usr/bin/env python
"""Section 7 of benchmarks/RESULTS.md: real parts from rbcad circles beside their native twins, in build123d or CadQuery.

For the five parts of ``examples/build123d_parts.py`` (``--library cadquery``: ``examples/cadquery_parts.py``, run in
``.venv-cadquery``), median of ``--repeat`` runs, milliseconds:

* **build** — the part as a user builds it (sketch, extrude/revolve, the boolean cuts of the holes; the hub flange's
  fillet and chamfer, its edges picked by radius);
* **boolean** — one more cut on the finished part, a box through the rim (faces on rbcad curves meet a box);
* **fillet** — ``fillet`` of radius 2 on the longest top edge (the flange's rim; where the part has one);
* **STEP** — the size of the full-precision STEP file (``rbcad.occ.step.export_step``, 17 digits, both).

Each as rbcad / native and their ratio; the targets are build <= 1.5x and STEP <= 2x.  Then picking edges by radius
on the hub flange (every edge, once): the library's own radius of a native circle beside
:func:`rbcad.occ.curves.circle_radius` on the same native edges (target <= 2x) and on the rbcad part's edges, the
first pass after the part's build (each curve the build's own selection did not meet certified) and the next ones
(its memo).
"""

from __future__ import annotations

import argparse
import sys
import tempfile
from collections.abc import Callable
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "examples"))

from bench_solids import STAMP, median_time

from rbcad.occ.step import export_step

PARTS = ["flange", "hub_flange", "slot_plate", "pulley", "bent_pipe"]


def median_ms(function: Callable[[], Any], repeat: int) -> tuple[float, Any]:
    seconds, result = median_time(function, repeat)
    return 1000 * seconds, result


class _Build123d:
    """The boolean, the fillet and an edge's own radius in build123d's words."""

    name = "build123d"

    def __init__(self) -> None:
        import build123d_parts

        self.parts = build123d_parts

    def cut(self, part: Any) -> Any:
        from build123d import Box, Pos

        box = part.bounding_box()
        return part - Pos(box.max.X, 0, (box.min.Z + box.max.Z) / 2) * Box(10, 10, 4 * (box.max.Z - box.min.Z + 1))

    def fillet(self, part: Any) -> Any:
        from build123d import Axis, SortBy, fillet

        return fillet(part.edges().group_by(Axis.Z)[-1].sort_by(SortBy.LENGTH)[-1], 2.0)

    def edges(self, part: Any) -> list[Any]:
        return list(part.edges())

    def own_radius(self, edge: Any) -> float:
        from build123d import GeomType

        return edge.radius if edge.geom_type == GeomType.CIRCLE else 0.0


class _CadQuery:
    """The boolean, the fillet and an edge's own radius in CadQuery's words."""

    name = "CadQuery"

    def __init__(self) -> None:
        import cadquery_parts

        self.parts = cadquery_parts

    def cut(self, part: Any) -> Any:
        import cadquery as cq

        box = part.BoundingBox()
        return part.cut(cq.Solid.makeBox(10, 10, 4 * (box.zlen + 1), cq.Vector(box.xmax - 5, -5, box.zmin - 2 * (box.zlen + 1))))

    def fillet(self, part: Any) -> Any:
        import cadquery as cq

        top = cq.Workplane().add(part).faces(">Z").edges()
        return top.newObject([max(top.vals(), key=lambda e: e.Length())]).fillet(2.0).val()

    def edges(self, part: Any) -> list[Any]:
        return list(part.Edges())

    def own_radius(self, edge: Any) -> float:
        return edge.radius() if edge.geomType() == "CIRCLE" else 0.0


def measure(library: Any, name: str, native: bool, repeat: int, folder: Path) -> dict[str, float]:
    make = getattr(library.parts, name)
    build, part = median_ms(lambda: make(native=native), repeat)
    boolean, _ = median_ms(lambda: library.cut(part), repeat)
    try:
        fillet_ms, _ = median_ms(lambda: library.fillet(part), repeat)
    except Exception:  # the pipe's top edges are not filletable with radius 2
        fillet_ms = float("nan")
    path = export_step({name: part}, folder / f"{name}-{'native' if native else 'rbcad'}.step", timestamp=STAMP)
    return {"build": build, "boolean": boolean, "fillet": fillet_ms, "step": path.stat().st_size / 1024}


def table(library: Any, repeat: int) -> list[str]:
    section, module = ("7", "build123d_parts") if library.name == "build123d" else ("7b", "cadquery_parts")
    lines = [
        f"## {section}. Real parts beside their native twins ({library.name})",
        "",
        f"`examples/{module}.py`, built with rbcad circles (default degree 8, representation `measurable`) and",
        f"with {library.name}'s own circles; medians of {repeat} runs in ms, STEP in KiB (both written by rbcad's 17-digit",
        "writer). Ratio = rbcad / native; targets: build <= 1.5x, STEP <= 2x. The volumes agree to 1e-12 (fillets",
        "and the shell: 1e-8, OpenCascade's approximation), asserted by tests/test_parts.py.",
        "",
        "| part | build rbcad / native (ratio) | boolean (ratio) | fillet (ratio) | STEP KiB (ratio) |",
        "|---|---|---|---|---|",
    ]
    with tempfile.TemporaryDirectory() as tmp:
        folder = Path(tmp)
        for name in PARTS:
            ours, twin = measure(library, name, False, repeat, folder), measure(library, name, True, repeat, folder)

            def cell(key: str, unit: str = "", digits: int = 1) -> str:
                a, b = ours[key], twin[key]
                if a != a or b != b:  # nan: not applicable
                    return "—"
                return f"{a:.{digits}f} / {b:.{digits}f}{unit} ({a / b:.2f}x)"

            lines.append(f"| {name} | {cell('build')} | {cell('boolean')} | {cell('fillet')} | {cell('step', digits=1)} |")
    lines += [
        "",
        "Where rbcad is behind: a B-spline circle is a B_SPLINE_CURVE_WITH_KNOTS of 10 poles in STEP where a native",
        "circle is one CIRCLE entity, and its lateral faces are surfaces of linear extrusion or revolution over that",
        "curve (not CYLINDRICAL_SURFACE), which booleans and fillets intersect numerically instead of analytically.",
        "",
    ]
    return lines


def radius_table(library: Any, repeat: int) -> list[str]:
    """Picking the hub flange's edges by radius (see the module): microseconds an edge."""
    from rbcad.occ.curves import circle_radius

    native, ours = (library.edges(library.parts.hub_flange(native=flag)) for flag in (True, False))

    def per_edge(edges: list[Any], radius: Callable[[Any], float], runs: int) -> float:
        seconds, _ = median_time(lambda: [radius(edge) for edge in edges], runs)
        return 1e6 * seconds / len(edges)

    first = per_edge(ours, lambda e: circle_radius(e, 0.0), 1)  # the build picked its fillet's edges so: memo in part
    own = per_edge(native, library.own_radius, repeat)
    on_native = per_edge(native, lambda e: circle_radius(e, 0.0), repeat)
    memo = per_edge(ours, lambda e: circle_radius(e, 0.0), repeat)
    return [
        f"Picking edges by radius ({library.name}, the hub flange's {len(native)} / {len(ours)} edges, each once; µs an edge,",
        f"medians of {repeat}): the library's own radius of native circles {own:.1f}; `circle_radius` on the same native",
        f"edges {on_native:.1f} ({on_native / own:.2f}x, target <= 2x); on the rbcad part's edges {first:.0f} the first pass",
        f"after the build (whose own selection certified some curves) and {memo:.1f} after ({memo / own:.2f}x, its memo).",
        "",
    ]


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--library", choices=["build123d", "cadquery"], default="build123d")
    args = parser.parse_args()
    library = _Build123d() if args.library == "build123d" else _CadQuery()
    print("\n".join(table(library, args.repeat) + radius_table(library, args.repeat)))
    return 0


if __name__ == "__main__":
    sys.exit(main())
