#!/usr/bin/env python
"""``to_nurbs`` beside OpenCascade's ``BRepBuilderAPI_NurbsConvert`` on the same models, in one run (issue 13, item 5).

For every model (the STEP files of ``../shared/step-samples/`` and native plates with 10, 100 and 1000 holes, a box
minus OpenCascade cylinders) and each converter (``NurbsConvert``; ``to_nurbs`` at degrees 2, 3, 5 and 8):

* the median wall time of the conversion (5 runs; ``to_nurbs(verify=False)``'s own ``seconds``, which holds its copy
  of the shape but not its measurements before and after; its caches of arcs and fit matrices cleared before each run),
* the size of the full-precision STEP written (``export_step``, 17 digits),
* validity (``BRepCheck_Analyzer``), and OpenCascade's own volume of the result against the span-by-span volume of
  the original (:mod:`rbcad.occ.integrals`) — what build123d's ``part.volume`` would say.

Target (issue 13): to_nurbs within 2x NurbsConvert's time, and linear in the number of faces (the plates).
Plain Python: ``.venv/bin/python scripts/bench_convert.py`` (``--quick``: one run, plates to 100 holes).
"""

from __future__ import annotations

import argparse
import statistics
import sys
import tempfile
import time
from pathlib import Path
from typing import Any

sys.path.insert(0, str(Path(__file__).resolve().parent.parent))

from rbcad.occ.convert.to_nurbs import clear_caches, to_nurbs
from rbcad.occ.integrals import integrals
from rbcad.occ.measure import occ_volume
from rbcad.occ.solids import plate_with_holes
from rbcad.occ.step import export_step, import_step

SAMPLES = Path(__file__).resolve().parent.parent.parent / "shared" / "step-samples"
DEGREES = (2, 3, 5, 8)


def _compound(shapes: list[Any]) -> Any:
    from OCP.BRep import BRep_Builder
    from OCP.TopoDS import TopoDS_Compound

    builder, compound = BRep_Builder(), TopoDS_Compound()
    builder.MakeCompound(compound)
    for shape in shapes:
        builder.Add(compound, shape)
    return compound


def _faces(shape: Any) -> int:
    from OCP.TopAbs import TopAbs_FACE
    from OCP.TopExp import TopExp

    from rbcad.occ._compat import IndexedMapOfShape

    found = IndexedMapOfShape()
    TopExp.MapShapes_s(shape, TopAbs_FACE, found)
    return int(found.Extent())


def _nurbs_convert(shape: Any) -> tuple[Any, float]:
    from OCP.BRepBuilderAPI import BRepBuilderAPI_NurbsConvert

    start = time.perf_counter()
    converter = BRepBuilderAPI_NurbsConvert(shape, True)
    result = converter.Shape()
    return result, time.perf_counter() - start


def _rbcad(shape: Any, degree: int) -> tuple[Any, float]:
    clear_caches()  # every run cold, as in a fresh `rbcad convert` process: no arcs of a previous run
    result = to_nurbs(shape, degree, verify=False)
    return result.shape, result.report.seconds


def _valid(shape: Any) -> bool:
    from OCP.BRepCheck import BRepCheck_Analyzer

    return bool(BRepCheck_Analyzer(shape).IsValid())


def _row(name: str, faces: int, label: str, convert: Any, shape: Any, exact: float, runs: int, folder: Path) -> str:
    times, result = [], None
    for _ in range(runs):
        result, seconds = convert(shape)
        times.append(seconds)
    path = folder / f"{name}-{label}.step".replace(" ", "_")
    export_step(result, path, timestamp="2026-01-01T00:00:00")
    size = path.stat().st_size / 1e6
    error = abs(occ_volume(result) / exact - 1)
    return f"| {name} | {faces} | {label} | {statistics.median(times):.3f} | {size:.2f} | {_valid(result)} | {error:.1e} |"


def main() -> None:
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("--quick", action="store_true", help="one run each, plates up to 100 holes")
    args = parser.parse_args()
    runs = 1 if args.quick else 5
    models: list[tuple[str, Any]] = []
    for path in sorted(SAMPLES.glob("*")):
        if path.suffix.lower() in (".stp", ".step"):
            models.append((path.name, _compound([item.shape for item in import_step(path)])))
    for rows, columns in ((2, 5), (10, 10), (25, 40))[: 2 if args.quick else 3]:
        holes = rows * columns
        models.append((f"plate {holes} holes", plate_with_holes(400, 250, 5, 2, rows, columns, native=True)))
    print("## 10. `rbcad convert --to nurbs` beside OpenCascade's NurbsConvert (`scripts/bench_convert.py`)")
    print()
    print(__doc__.split("\n\n", 1)[1].split("Plain Python")[0].strip())
    print()
    print("| model | faces | converter | seconds | STEP MB | valid | OCC volume error |")
    print("|---|---|---|---|---|---|---|")
    with tempfile.TemporaryDirectory() as folder:
        for name, shape in models:
            exact = integrals(shape)[1]
            faces = _faces(shape)
            print(_row(name, faces, "NurbsConvert", _nurbs_convert, shape, exact, runs, Path(folder)), flush=True)
            for degree in DEGREES:
                print(
                    _row(name, faces, f"to_nurbs p={degree}", lambda s, d=degree: _rbcad(s, d), shape, exact, runs, Path(folder)),
                    flush=True,
                )
    print()


if __name__ == "__main__":
    main()
