#!/usr/bin/env python
"""Section 30 of benchmarks/RESULTS.md: booleans of rbcad solids on their native twins beside OpenCascade's plain
boolean of the same solids and the native part (docs/opencascade.md §48).

For each case, median of ``--repeat`` runs in ms: the native part (OpenCascade's circles), rbcad's solids through
:func:`rbcad.occ.twins.twin_run` (what the adapters run), and OpenCascade's plain boolean of the same rbcad solids
(what ran before); then OpenCascade's own volume of each rbcad result against the native part's (relative).

Then flat operands (a sketch's faces), where the twin operations run OpenCascade's own boolean as it is when no
operand reaches another's rbcad circle (:mod:`rbcad.occ.untouched`): the native faces, the twin operation as the
adapters run it (its decision included), the boolean forced on twins, and OpenCascade's plain boolean; then
OpenCascade's own area of each rbcad result against the native one's (relative).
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
from rbcad.occ._compat import ListOfShape
from rbcad.occ.faces import planar_face
from rbcad.occ.measure import occ_area, occ_volume
from rbcad.occ.shapes import compound
from rbcad.occ.twins import TwinCommon, TwinCut, TwinFuse, twin_run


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


def _flat_holes(count: int, native: bool, radius: float = 5.0, ring: float = 35.0) -> list[Any]:
    angles = [2 * math.pi * k / count for k in range(count)]
    return [_disc(radius, (ring * math.cos(a), ring * math.sin(a)), native) for a in angles]


def _grid(native: bool) -> list[Any]:
    return [_disc(2.0, (10.0 * i - 25.0, 10.0 * j - 25.0), native) for i in range(6) for j in range(6)]


def _plate_with_holes(native: bool) -> Any:
    return BRepAlgoAPI_Cut(_disc(50.0, (0, 0), native), compound(_flat_holes(6, native))).Shape()


#: Flat cases: (arguments and tools of native or rbcad faces, the twin operation, OpenCascade's).
FLAT_CASES: dict[str, tuple[Callable[[bool], tuple[list[Any], list[Any]]], Any, Any]] = {
    "disc r 50 minus six holes r 5 (untouched)": (lambda n: ([_disc(50.0, (0, 0), n)], _flat_holes(6, n)), TwinCut, BRepAlgoAPI_Cut),
    "plate with six holes minus a bore r 15 (untouched)": (
        lambda n: ([_plate_with_holes(n)], [_disc(15.0, (0, 0), n)]),
        TwinCut,
        BRepAlgoAPI_Cut,
    ),
    "disc r 40 minus a grid of 36 holes r 2 (untouched)": (lambda n: ([_disc(40.0, (0, 0), n)], _grid(n)), TwinCut, BRepAlgoAPI_Cut),
    "disc r 50 fused with six discs r 8 across its rim": (
        lambda n: ([_disc(50.0, (0, 0), n)], _flat_holes(6, n, 8.0, 50.0)),
        TwinFuse,
        BRepAlgoAPI_Fuse,
    ),
    "two discs r 10, 8 apart: common": (lambda n: ([_disc(10.0, (0, 0), n)], [_disc(10.0, (8, 0), n)]), TwinCommon, BRepAlgoAPI_Common),
}


def _listed(shapes: list[Any]) -> Any:
    listed = ListOfShape()
    for shape in shapes:
        listed.Append(shape)
    return listed


def _run(kind: Any, arguments: list[Any], tools: list[Any]) -> Any:
    operation = kind()
    operation.SetArguments(_listed(arguments))
    operation.SetTools(_listed(tools))
    operation.Build()
    return operation


def flat_table(repeat: int) -> None:
    print("Flat operands (faces of one plane: a sketch), degree 8, `measurable`; medians of", repeat, "runs in ms; ratio =")
    print("rbcad / native. The twin operation runs OpenCascade's own boolean where no operand reaches another's rbcad")
    print("circle (`rbcad.occ.untouched`), else the twins. Area: OpenCascade's own of the rbcad result against the")
    print("native one's, relative.")
    print()
    print(
        "| case | native | twin operation (ratio, path) | twins forced (ratio) | plain boolean (ratio) | area, twin operation | area, plain |"
    )
    print("|---|---|---|---|---|---|---|")
    for name, (make, twin_kind, kind) in FLAT_CASES.items():
        native_operands, rbcad_operands = make(True), make(False)
        native_s, native_op = median_time(lambda: _run(kind, *native_operands), repeat)
        ours_s, ours = median_time(lambda: _run(twin_kind, *rbcad_operands), repeat)
        forced_s, _ = median_time(lambda: twin_run(*rbcad_operands, kind()), repeat)
        plain_s, plain = median_time(lambda: _run(kind, *rbcad_operands), repeat)
        reference = occ_area(native_op.Shape())
        path = "twins" if ours._rbcad_run is not None else "as it is"
        print(
            f"| {name} | {1000 * native_s:.1f} | {1000 * ours_s:.1f} ({ours_s / native_s:.2f}x, {path}) | "
            f"{1000 * forced_s:.1f} ({forced_s / native_s:.2f}x) | {1000 * plain_s:.1f} ({plain_s / native_s:.2f}x) | "
            f"{(occ_area(ours.Shape()) - reference) / reference:.1e} | {(occ_area(plain.Shape()) - reference) / reference:.1e} |"
        )
    print()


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
    flat_table(repeat)


if __name__ == "__main__":
    main()
