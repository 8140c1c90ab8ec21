#!/usr/bin/env python
"""End-to-end and scale benchmarks: rbcad solids beside OpenCascade's native ones (median of 5 runs).

4. **End to end** — build + full-precision STEP export of rbcad solids
   (swept and all-NURBS) and of the native primitives, time ratios and file sizes.
5. **Scale** — a plate with N = 10, 100, 1000 circular holes: rbcad (one face
   with exact holes, extruded), rbcad cylinders cut by a boolean, and native
   cylinders cut by a boolean; build, mesh (tolerance 0.05) and STEP times, and
   STEP sizes, to show how the cost grows with N.
"""

from __future__ import annotations

import argparse
import math
import statistics
import sys
import tempfile
import time
from collections.abc import Callable
from pathlib import Path
from typing import Any

from rbcad.occ import solids
from rbcad.occ.mesh import to_trimesh
from rbcad.occ.step import export_step

STAMP = "2026-01-01T00:00:00"


def median_time(function: Callable[[], Any], repeat: int) -> tuple[float, Any]:
    times, result = [], None
    for _ in range(repeat):
        start = time.perf_counter()
        result = function()
        times.append(time.perf_counter() - start)
    return statistics.median(times), result


def end_to_end(repeat: int, folder: Path) -> list[str]:
    cases = [
        (
            "cylinder",
            lambda: solids.cylinder(2, 5),
            lambda: solids.cylinder(2, 5, nurbs=True),
            lambda: solids.native_primitive("cylinder", 2.0, 5.0),
        ),
        (
            "cone",
            lambda: solids.cone(3, 1, 4),
            lambda: solids.cone(3, 1, 4, nurbs=True),
            lambda: solids.native_primitive("cone", 3.0, 1.0, 4.0),
        ),
        ("sphere", lambda: solids.sphere(3), lambda: solids.sphere(3, nurbs=True), lambda: solids.native_primitive("sphere", 3.0)),
        (
            "torus",
            lambda: solids.torus(5, 1.5),
            lambda: solids.torus(5, 1.5, nurbs=True),
            lambda: solids.native_primitive("torus", 5.0, 1.5),
        ),
    ]
    lines = [
        "## 4. End to end (build + full-precision STEP)",
        "",
        f"Median of {repeat} runs; the time ratio is rbcad / native; STEP written with 17 significant digits for all three.",
        "",
        "| solid | native build+STEP (ms) | rbcad swept (ms) | ratio | rbcad all-NURBS (ms) | ratio | STEP size native / swept / all-NURBS (bytes) |",
        "|---|---|---|---|---|---|---|",
    ]
    for name, swept, nurbs, twin in cases:
        cells, sizes = [], []
        for index, build in enumerate((twin, swept, nurbs)):
            path = folder / f"{name}-{index}.step"

            def job(build: Callable[[], Any] = build, path: Path = path) -> Any:
                return export_step({name: build()}, path, timestamp=STAMP)

            seconds, _ = median_time(job, repeat)
            cells.append(seconds * 1e3)
            sizes.append(path.stat().st_size)
        lines.append(
            f"| {name} | {cells[0]:.1f} | {cells[1]:.1f} | {cells[1] / cells[0]:.1f}x | {cells[2]:.1f} | {cells[2] / cells[0]:.1f}x | {sizes[0]} / {sizes[1]} / {sizes[2]} |"
        )
    return lines + [""]


def _fresh(shape: Any) -> Any:
    """The shape without the triangulation a previous mesh left on it (BRepMesh caches it)."""
    from OCP.BRepTools import BRepTools

    (getattr(BRepTools, "Clean_s", None) or BRepTools.Clean)(shape)
    return shape


def rbcad_boolean_plate(n_rows: int, n_cols: int) -> Any:
    from OCP.BRepAlgoAPI import BRepAlgoAPI_Cut
    from OCP.BRepBuilderAPI import BRepBuilderAPI_Transform
    from OCP.BRepPrimAPI import BRepPrimAPI_MakeBox
    from OCP.gp import gp_Trsf, gp_Vec

    from rbcad.occ._compat import ListOfShape

    plate = BRepPrimAPI_MakeBox(10.0 * n_cols, 10.0 * n_rows, 2.0).Shape()
    template = solids.cylinder(3, 6)
    arguments, tools = ListOfShape(), ListOfShape()
    arguments.Append(plate)
    for i in range(n_rows):
        for j in range(n_cols):
            move = gp_Trsf()
            move.SetTranslation(gp_Vec(10.0 * (j + 0.5), 10.0 * (i + 0.5), -2.0))
            tools.Append(BRepBuilderAPI_Transform(template, move, True).Shape())
    cut = BRepAlgoAPI_Cut()
    cut.SetArguments(arguments)
    cut.SetTools(tools)
    cut.Build()
    return solids.one_solid(cut.Shape())


def scale(repeat: int, folder: Path, counts: list[int]) -> list[str]:
    lines = [
        "## 5. Scale: a plate with N circular holes",
        "",
        f"Median of {repeat} runs (ms). Plate 10 mm pitch, 2 mm thick, holes of radius 3. 'rbcad face': one planar face with N exact "
        "rbcad holes, extruded (no boolean); 'rbcad boolean': a box cut by N rbcad cylinders; 'native': a box cut by N native cylinders.",
        "",
        "| N | variant | build | mesh (tol 0.05) | STEP | STEP size (bytes) | build / native build |",
        "|---|---|---|---|---|---|---|",
    ]
    for n in counts:
        rows = round(math.sqrt(n))
        cols = n // rows
        variants = [
            ("native", lambda: solids.plate_with_holes(10.0 * cols, 10.0 * rows, 2.0, 3.0, rows, cols, native=True)),
            ("rbcad face", lambda: solids.plate_with_holes(10.0 * cols, 10.0 * rows, 2.0, 3.0, rows, cols)),
            ("rbcad boolean", lambda: rbcad_boolean_plate(rows, cols)),
        ]
        base = None
        for label, build in variants:
            build_s, shape = median_time(build, repeat)
            mesh_s, _ = median_time(lambda: to_trimesh(_fresh(shape), 0.05), repeat)
            path = folder / f"plate-{n}-{label.replace(' ', '-')}.step"
            step_s, _ = median_time(lambda: export_step({"plate": shape}, path, timestamp=STAMP), repeat)
            base = build_s if base is None else base
            lines.append(
                f"| {rows * cols} | {label} | {build_s * 1e3:.0f} | {mesh_s * 1e3:.0f} | {step_s * 1e3:.0f} | {path.stat().st_size} | {build_s / base:.2f} |"
            )
    return lines + [""]


def main() -> int:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5)
    parser.add_argument("--counts", default="10,100,1000")
    args = parser.parse_args()
    with tempfile.TemporaryDirectory() as name:
        folder = Path(name)
        lines = end_to_end(args.repeat, folder) + scale(args.repeat, folder, [int(c) for c in args.counts.split(",")])
    print("\n".join(lines))
    return 0


if __name__ == "__main__":
    sys.exit(main())
