"""Test helpers: tolerances in ulps, the STEP samples of tests/data/samples, gmsh as a second reader, optional results made known."""

from __future__ import annotations

from pathlib import Path
from typing import Any, TypeVar

import numpy as np
import numpy.typing as npt

T = TypeVar("T")

#: Five STEP files of other CAD systems (CAx-IF, OpenCascade, SolidWorks; origins and licences in its README).
DATA = Path(__file__).resolve().parent / "data"
SAMPLES = DATA / "samples"


def examples(count: int) -> int:
    """A test's own ``max_examples``, scaled like the profile's: ``count`` in ``ci``, a third in ``dev``, a sixth in ``fast``."""
    from hypothesis import settings

    return max(5, count * settings().max_examples // 60)


def ulps(a: npt.ArrayLike, b: npt.ArrayLike, scale: float) -> float:
    """``max|a - b|`` in units of the float64 spacing at ``scale``."""
    diff = np.max(np.abs(np.asarray(a, dtype=float) - np.asarray(b, dtype=float)))
    return float(diff / np.spacing(float(scale)))


def gmsh_volumes(gmsh: Any, path: Path) -> list[float]:
    """The volume of every solid of a STEP or IGES file as gmsh (its own OpenCascade build) imports and measures it."""
    gmsh.initialize(["-noenv"], readConfigFiles=False)
    try:
        gmsh.option.setNumber("General.Terminal", 0)
        gmsh.model.occ.importShapes(str(path))
        gmsh.model.occ.synchronize()
        return [gmsh.model.occ.getMass(dim, tag) for dim, tag in gmsh.model.getEntities(3)]
    finally:
        gmsh.finalize()


def known(value: T | None) -> T:
    """``value``, a field the result sets in the case the test is in (a ``None`` there fails the test)."""
    assert value is not None
    return value


def main_script() -> dict[str, Any]:
    """A child's job (rbcad.cli.children.run_in_child): the main script it ran again, its parent's, if any."""
    import sys

    return {"main_script": getattr(sys.modules["__main__"], "__file__", None)}
