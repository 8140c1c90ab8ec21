#!/usr/bin/env python
"""Section 30 of benchmarks/RESULTS.md: booleans of rbcad solids on their native twins beside OpenCascade's plain
boolean of the same solids and the native part (docs/opencascade.md §48).

For each case, median of ``--repeat`` runs in ms: the native part (OpenCascade's circles), rbcad's solids through
:func:`rbcad.occ.twins.twin_run` (what the adapters run), and OpenCascade's plain boolean of the same rbcad solids
(what ran before); then OpenCascade's own volume of each rbcad result against the native part's (relative).
"""

from __future__ import annotations

import argparse
import math
from collections.abc import Callable
from typing import Any

from bench_solids import median_time
from OCP.BRepAlgoAPI import BRepAlgoAPI_Common, BRepAlgoAPI_Cut, BRepAlgoAPI_Fuse
from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeEdge, BRepBuilderAPI_MakeFace, BRepBuilderAPI_MakeWire
from OCP.BRepPrimAPI import BRepPrimAPI_MakeBox, BRepPrimAPI_MakePrism
from OCP.Geom import Geom_Circle
from OCP.gp import gp_Ax2, gp_Dir, gp_Pnt, gp_Trsf, gp_Vec
from OCP.TopLoc import TopLoc_Location

from rbcad import circles
from rbcad.occ.faces import planar_face
from rbcad.occ.measure import occ_volume
from rbcad.occ.shapes import compound
from rbcad.occ.twins import twin_run


def _disc(radius: float, center: tuple[float, float], native: bool) -> Any:
    if native:
        circle = Geom_Circle(gp_Ax2(gp_Pnt(*center, 0.0), gp_Dir(0, 0, 1)), radius)
        return BRepBuilderAPI_MakeFace(BRepBuilderAPI_MakeWire(BRepBuilderAPI_MakeEdge(circle).Edge()).Wire(), True).Face()
    return planar_face(circles.circle(8, radius=radius).translate(list(center)))


def _prism(radius: float, center: tuple[float, float], native: bool, z: float = 0.0, height: float = 10.0) -> Any:
    prism = BRepPrimAPI_MakePrism(_disc(radius, center, native), gp_Vec(0, 0, height)).Shape()
    move = gp_Trsf()
    move.SetTranslation(gp_Vec(0, 0, z))
    return prism.Moved(TopLoc_Location(move))


def _holes(count: int, native: bool) -> Any:
    return compound(
        [
            _prism(5.0, (35 * math.cos(2 * math.pi * k / count), 35 * math.sin(2 * math.pi * k / count)), native, -1.0, 12.0)
            for k in range(count)
        ]
    )


CASES: dict[str, tuple[Callable[[bool], tuple[Any, Any]], Any]] = {
    "plate r 50 minus one hole r 5": (lambda n: (_prism(50.0, (0, 0), n), _holes(1, n)), BRepAlgoAPI_Cut),
    "plate r 50 minus six holes r 5": (lambda n: (_prism(50.0, (0, 0), n), _holes(6, n)), BRepAlgoAPI_Cut),
    "plate r 50 fused with six pins r 5": (lambda n: (_prism(50.0, (0, 0), n), _holes(6, n)), BRepAlgoAPI_Fuse),
    "two cylinders r 10, 8 apart: union": (lambda n: (_prism(10.0, (0, 0), n), _prism(10.0, (8, 0), n)), BRepAlgoAPI_Fuse),
    "two cylinders r 10, 8 apart: intersection": (lambda n: (_prism(10.0, (0, 0), n), _prism(10.0, (8, 0), n)), BRepAlgoAPI_Common),
    "plate r 50 minus a box through its rim": (
        lambda n: (_prism(50.0, (0, 0), n), BRepPrimAPI_MakeBox(gp_Pnt(45, -5, -5), 10, 10, 20).Shape()),
        BRepAlgoAPI_Cut,
    ),
}


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--repeat", type=int, default=5)
    repeat = parser.parse_args().repeat
    print("## 30. Booleans of rbcad solids on their native twins (`scripts/bench_twins.py`, issue 23 item 4)")
    print()
    print("Degree 8, `measurable`; medians of", repeat, "runs in ms; ratio = rbcad / native. Volume: OpenCascade's own")
    print("of the rbcad result against the native part's, relative.")
    print()
    print("| case | native | twins (ratio) | plain boolean (ratio) | volume, twins | volume, plain |")
    print("|---|---|---|---|---|---|")
    for name, (make, operation) in CASES.items():
        native_operands, rbcad_operands = make(True), make(False)
        native_s, native_shape = median_time(lambda: operation(*native_operands).Shape(), repeat)
        twin_s, run = median_time(lambda: twin_run([rbcad_operands[0]], [rbcad_operands[1]], operation()), repeat)
        plain_s, plain_shape = median_time(lambda: operation(*rbcad_operands).Shape(), repeat)
        reference = occ_volume(native_shape)
        twin_error = "refused" if run is None else f"{(occ_volume(run.shape) - reference) / reference:.1e}"
        plain_error = f"{(occ_volume(plain_shape) - reference) / reference:.1e}"
        print(
            f"| {name} | {1000 * native_s:.1f} | {1000 * twin_s:.1f} ({twin_s / native_s:.2f}x) | "
            f"{1000 * plain_s:.1f} ({plain_s / native_s:.2f}x) | {twin_error} | {plain_error} |"
        )
    print()


if __name__ == "__main__":
    main()
