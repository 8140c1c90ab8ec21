"""rbcad curves and surfaces as G+Smo XML (issue 14, item 1), read back and evaluated by pygismo."""

from __future__ import annotations

import math
from pathlib import Path

import numpy as np
import pytest

pygismo = pytest.importorskip("pygismo", reason="pygismo is an extra ([iga]); installed by scripts/test in both environments")

from rbcad.circles import arc, circle, quadratic_circle
from rbcad.circles.angular import angle_arc
from rbcad.errors import ParameterRangeError, ShapeError
from rbcad.interop.gismo import gismo_xml, read_gismo, write_gismo
from rbcad.kernel.bezier import RationalBezier
from rbcad.kernel.surface import revolve

EPS = float(np.finfo(float).eps)


def test_curves_read_back_by_pygismo_evaluate_the_same(tmp_path: Path) -> None:
    """Circles of degrees 2, 3, 5..12 (the quartic has a pole at infinity, below), a quadratic B-spline circle and an
    arc: one multi-patch of ``Nurbs`` geometries;
    pygismo's evaluation is rbcad's within 8 ulps of the radius (measured <= 2.5: the weights divided out, half an
    ulp per coordinate, then G+Smo's own evaluation)."""
    curves = [circle(p) for p in range(2, 13) if p != 4] + [quadratic_circle(), angle_arc(-1.0, 2.5, 7)]
    target = tmp_path / "circles.xml"
    assert write_gismo(curves, target) == target
    patches = read_gismo(target)
    assert len(patches) == len(curves)
    for k, curve in enumerate(curves):
        first, last = (float(v) for v in getattr(curve, "domain", (0.0, 1.0)))
        t = np.linspace(first, last, 257)
        patch = patches[k]
        assert (patch.parDim(), patch.geoDim()) == (1, 2)
        assert float(np.max(np.abs(patch.eval(t[None, :]).T - curve(t)))) <= 8 * EPS


def test_a_revolved_surface_read_back_by_pygismo_evaluates_the_same(tmp_path: Path) -> None:
    surface = revolve(arc(math.pi / 2, 2, center=(3.0, 0.0)), arc(math.pi / 2, 2))
    target = tmp_path / "torus.xml"
    write_gismo(surface, target)
    patch = read_gismo(target)[0]  # the patch keeps its multi-patch alive (see the pin below)
    assert (patch.parDim(), patch.geoDim()) == (2, 3)
    u = np.linspace(0.0, 1.0, 9)
    grid_u, grid_v = np.meshgrid(u, u, indexing="ij")
    values = patch.eval(np.vstack([grid_u.ravel(), grid_v.ravel()])).T
    assert float(np.max(np.abs(values - surface(u, u).reshape(-1, 3)))) <= 8 * 4 * EPS  # measured 1.5 ulps of the size 4


@pytest.mark.cli
def test_trap_pygismo_patch_of_a_temporary_multipatch_crashes(tmp_path: Path) -> None:
    """Pin: ``gsMultiPatch.patch(k)`` keeps no reference to its multi-patch; evaluated after the multi-patch is gone it
    reads freed memory (measured: a segmentation fault).  Run in a child process; rbcad's ``read_gismo`` holds it."""
    import subprocess
    import sys

    target = tmp_path / "c.xml"
    write_gismo(circle(5), target)
    script = (
        "import gc, numpy as np, pygismo as g\n"
        f"m = g.core.gsMultiPatch(); g.io.gsFileData({str(target)!r}).getAnyFirst(m)\n"
        "p = m.patch(0); del m; gc.collect()\n"
        "for _ in range(200): p.eval(np.linspace(0, 1, 1000)[None, :])\n"
    )
    child = subprocess.run([sys.executable, "-c", script], capture_output=True, timeout=120)
    assert child.returncode != 0  # killed (SIGSEGV: -11) or aborted; a pygismo that keeps the owner alive exits 0
    import gc

    kept = read_gismo(target)[0]
    method = read_gismo(target)[0].eval  # even a method alone keeps its multi-patch
    gc.collect()
    assert kept.eval(np.array([[0.0]])).shape == (2, 1)
    assert np.allclose(method(np.array([[0.0, 0.5]])), [[1.0, -1.0], [0.0, 0.0]], rtol=0, atol=4 * EPS)
    assert read_gismo(target)[0].eval(np.array([[0.25]])).shape == (2, 1)  # chained on temporaries


def test_numbers_are_written_to_the_bit() -> None:
    """Python's shortest repr of every double: the XML holds the exact weights and knots (no 16-digit rounding)."""
    curve = angle_arc(0.1 + 0.2, 2.0, 5)
    text = gismo_xml(curve)
    assert repr(0.1 + 0.2) in text
    assert text.count("<Geometry") == 1 and '<MultiPatch parDim="1"' in text


def test_bad_input_gets_one_line_errors(tmp_path: Path) -> None:
    with pytest.raises(ShapeError, match="G\\+Smo export takes"):
        gismo_xml("circle")
    with pytest.raises(ShapeError, match="this curve has d = 4"):
        gismo_xml(RationalBezier.from_homogeneous([[0, 0, 0, 0, 1], [1, 0, 0, 0, 1]]))
    with pytest.raises(ShapeError, match="weights must be > 0 for G\\+Smo.* one of 0"):
        gismo_xml(circle(4))  # the quartic circle's middle pole is at infinity (weight 0)
    with pytest.raises(ShapeError, match="weights must be > 0 for G\\+Smo.* one of -1"):
        gismo_xml(RationalBezier.from_homogeneous([[1, 0, 1], [0, 0, -1], [0, 1, 1]]))
    with pytest.raises(ParameterRangeError, match="at least one"):
        gismo_xml([])
    with pytest.raises(ParameterRangeError, match="all curves or all surfaces"):
        gismo_xml([circle(5), revolve(arc(1.0, 2, center=(3.0, 0.0)), arc(1.0, 2))])
    with pytest.raises(ParameterRangeError, match="existing"):
        read_gismo(tmp_path / "missing.xml")
    (tmp_path / "empty.xml").write_text('<?xml version="1.0"?>\n<xml></xml>\n')
    with pytest.raises(ParameterRangeError, match="with a MultiPatch"):
        read_gismo(tmp_path / "empty.xml")
