"""``rbcad export INPUT OUTPUT`` as typed (issue 14, item 5): each file read back by its own library's reader."""

from __future__ import annotations

import importlib.util
import json
import subprocess
import sys
from pathlib import Path
from typing import TYPE_CHECKING, Any, cast

import numpy as np
import pytest

pytest.importorskip("OCP")

from tests.commands import run
from tests.helpers import SAMPLES

if TYPE_CHECKING:
    from ezdxf.entities import Spline

pytestmark = pytest.mark.cli

EPS = float(np.finfo(float).eps)
RADIUS = 2.5


def rbcad(*args: Any) -> subprocess.CompletedProcess[str]:
    return run(*args, timeout=900)  # as typed, forked from a server that loaded OpenCascade once


def _radial(points: np.ndarray) -> float:
    return float(np.max(np.abs(np.hypot(points[:, 0], points[:, 1]) - RADIUS))) / RADIUS


def test_every_format_from_its_suffix_reads_back_as_the_circle(tmp_path: Path) -> None:
    """The quintic circle of radius 2.5 in each format, read back by that format's own reader, on the circle within a
    few ulps of the radius (.g2: splipy's 16 digits, still <= 8 ulps; the others 17 digits)."""
    from rbcad.analysis.recognize import classify_circle
    from rbcad.occ.curves import spline_of_edge

    written = {}
    for suffix in (".g2", ".xml", ".3dm", ".dxf", ".igs", ".step"):
        target = tmp_path / f"rim{suffix}"
        result = rbcad("export", "quintic-circle", target, "--radius", RADIUS, "--json")
        if result.returncode != 0 and "not installed" in result.stderr:
            continue
        assert result.returncode == 0, result.stderr
        report = json.loads(result.stdout)
        assert (report["degree"], report["poles"]) == (5, 6) and target.is_file()
        written[suffix] = target
    t = np.linspace(0.0, 1.0, 257)
    if ".g2" in written:
        from rbcad.interop.splipy import read_g2

        (curve,) = read_g2(written[".g2"])
        assert curve.rational and _radial(curve.evaluate(t)) <= 8 * EPS
    if ".xml" in written and importlib.util.find_spec("pygismo"):
        from rbcad.interop.gismo import read_gismo

        assert _radial(read_gismo(written[".xml"])[0].eval(t[None, :]).T) <= 8 * EPS
    if ".3dm" in written:
        from rbcad.interop.rhino import read_3dm

        ((layer, geometry),) = read_3dm(written[".3dm"])
        points = np.array([[p.X, p.Y] for p in (geometry.PointAt(float(x)) for x in t)])
        assert layer == "quintic-circle" and geometry.IsRational and _radial(points) <= 8 * EPS
    import ezdxf

    (entity,) = list(ezdxf.readfile(written[".dxf"]).modelspace())
    entity = cast("Spline", entity)  # a SPLINE, as asserted next
    tool = entity.construction_tool()
    assert entity.dxftype() == "SPLINE" and entity.dxf.layer == "quintic-circle" and len(entity.weights) == 6
    assert _radial(np.array(list(tool.points(t * tool.max_t)))) <= 8 * EPS
    from rbcad.occ.iges import import_iges
    from rbcad.occ.step import import_step
    from tests.test_iges import _edges

    for shape in (import_iges(written[".igs"]), import_step(written[".step"])[0].shape):
        (edge,) = _edges(shape)
        fit = classify_circle(spline_of_edge(edge))
        assert fit.status == "exact" and fit.radius == pytest.approx(RADIUS, rel=1e-15)


def test_degree_elevates_exactly(tmp_path: Path) -> None:
    import ezdxf

    result = rbcad("export", "quintic-circle", tmp_path / "rim.dxf", "--degree", 8)
    assert result.returncode == 0, result.stderr
    assert "degree 8, 9 poles" in result.stdout
    (entity,) = list(ezdxf.readfile(tmp_path / "rim.dxf").modelspace())
    entity = cast("Spline", entity)  # the one SPLINE written
    tool = entity.construction_tool()
    assert entity.dxf.degree == 8
    points = np.array(list(tool.points(np.linspace(0.0, tool.max_t, 257))))
    assert float(np.max(np.abs(np.hypot(points[:, 0], points[:, 1]) - 1.0))) <= 8 * EPS


def test_a_step_model_goes_to_iges_as_exact_nurbs(tmp_path: Path) -> None:
    """A STEP model, every curve and surface a B-spline of degree 5, to IGES (B-rep): OpenCascade reads back one solid
    whose own volume is the original's span-by-span volume to 1e-12 (measured 3.1e-15)."""
    from rbcad.occ.convert.census import kind_counts
    from rbcad.occ.iges import import_iges
    from rbcad.occ.integrals import integrals
    from rbcad.occ.measure import occ_volume
    from rbcad.occ.step import import_step

    source = SAMPLES / "base_interface_AP214.STEP"
    result = rbcad("export", source, tmp_path / "base.igs", "--degree", 5)
    assert result.returncode == 0, result.stderr
    back = import_iges(tmp_path / "base.igs")
    counts = kind_counts(back)
    assert counts["bspline_surface"] == 30 and sum(counts.values()) == counts["bspline_surface"] + counts["bspline_curve"]
    assert occ_volume(back) == pytest.approx(integrals(import_step(source)[0].shape)[1], rel=1e-12)


@pytest.mark.parametrize(
    ("args", "fragment"),
    [
        (("quintic-circle", "rim.obj"), "OUTPUT must end in .g2, .xml, .3dm, .dxf, .igs, .iges, .step or .stp (its format), got"),
        (("quintic-circle", "rim"), "(its format), got"),
        (("nosuch", "rim.g2"), "NAME must be a construction of 'rbcad list'"),
        (("quintic-circle", "rim.dxf", "--degree", "3"), "--degree must be at least the construction's degree 5"),
        (("quintic-circle", "rim.dxf", "--degree", "13"), "--degree"),
        (("quintic-circle", "rim.dxf", "--radius", "-1"), "--radius"),
        (("quintic-circle", "rim.dxf", "--param", "nope=1"), "--param must name a parameter of quintic-circle"),
        (("quartic-circle", "rim.xml"), "weights must be > 0 for G+Smo"),
        (("circle", "rim.dxf", "--param", "degree=11"), "degree must be <= 10 for a DXF SPLINE"),
        (("missing.step", "out.igs"), "missing.step: no such file or folder"),
    ],
)
def test_bad_input_exits_2_with_one_line_and_writes_nothing(args: tuple[str, ...], fragment: str, tmp_path: Path) -> None:
    result = subprocess.run([sys.executable, "-m", "rbcad.cli", "export", *args], capture_output=True, text=True, timeout=300, cwd=tmp_path)
    assert result.returncode == 2, result.stderr
    lines = result.stderr.strip().splitlines()
    assert len(lines) == 1 and lines[0].startswith("rbcad: error: ") and fragment in lines[0], result.stderr
    assert "Traceback" not in result.stderr
    assert not list(tmp_path.iterdir())
