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


def random_rational_pcurve(rng: np.random.Generator) -> Any:
    """A rational cubic ``Geom2d_BSplineCurve`` over [0, 2]: 7 poles in [-3, 3]^2, weights in [0.3, 2], an inner
    knot 0.7 of multiplicity 3 (C^0 there)."""
    from OCP.Geom2d import Geom2d_BSplineCurve
    from OCP.gp import gp_Pnt2d

    from rbcad.occ._compat import Array1OfInteger, Array1OfPnt2d, Array1OfReal

    poles, weights = Array1OfPnt2d(1, 7), Array1OfReal(1, 7)
    for i in range(1, 8):
        poles.SetValue(i, gp_Pnt2d(*rng.uniform(-3.0, 3.0, 2)))
        weights.SetValue(i, float(rng.uniform(0.3, 2.0)))
    knots, mults = Array1OfReal(1, 3), Array1OfInteger(1, 3)
    for i, (k, m) in enumerate(((0.0, 4), (0.7, 3), (2.0, 4)), start=1):
        knots.SetValue(i, k)
        mults.SetValue(i, m)
    return Geom2d_BSplineCurve(poles, weights, knots, mults, 3, False)
