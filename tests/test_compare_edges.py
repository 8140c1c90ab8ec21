"""Every rbcad circle/arc edge against the native circle: distance, length, recognition, disc area.

Targets (issue 4): distance <= 1e-12 * max(r, |centre|), length and area <= 1e-9
relative, OpenCascade's canonical recognition finds the circle with the right
centre and radius — for every construction, radius 1e-3 to 1e4, any plane.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from pathlib import Path
from typing import Any

import numpy as np
import pytest

pytest.importorskip("OCP")

from rbcad import (
    ParameterRangeError,
    RationalBezier,
    RationalBSpline,
    ShapeError,
    circles,
)
from rbcad.circles import registry
from rbcad.occ.compare import compare_edge
from rbcad.occ.curves import to_topods_edge

UNIT: dict[str, Callable[[], RationalBezier | RationalBSpline]] = {name: c.build for name, c in registry.CONSTRUCTIONS.items()}
UNIT.update({f"circle({n})": (lambda n=n: circles.circle(n)) for n in range(2, 13)})
UNIT.update({f"arc(5.0, {n})": (lambda n=n: circles.arc(5.0, n)) for n in (4, 6, 9, 12)})
PLANES = [((0.0, 0.0, 0.0), (1, 0, 0), (0, 0, 1)), ((3.0, -2.0, 5.0), (0, 1, 1), (1, 2, -2))]


@pytest.mark.parametrize("name", UNIT)
@pytest.mark.parametrize("radius", [1e-3, 1.0, 1e4])
@pytest.mark.parametrize("plane", range(len(PLANES)))
def test_edge_equals_the_native_circle(name: str, radius: float, plane: int) -> None:
    unit_origin, xdir, normal = PLANES[plane]
    origin = tuple(v * radius for v in unit_origin)
    curve = UNIT[name]().scale(radius).place(origin, normal, xdir)
    report = compare_edge(to_topods_edge(curve), origin, normal, radius)
    size = max(radius, float(np.linalg.norm(origin)))
    assert report.max_distance <= 1e-12 * size
    assert report.max_distance_native <= 1e-12 * size
    assert report.length_rel_error <= 1e-9
    assert report.recognized
    assert report.recognized_center is not None and report.recognized_radius is not None and report.recognized_normal is not None
    assert np.linalg.norm(np.subtract(report.recognized_center, origin)) <= 1e-9 * size
    assert abs(report.recognized_radius - radius) <= 1e-9 * radius
    n = np.asarray(normal, float) / np.linalg.norm(normal)
    assert abs(abs(float(np.dot(report.recognized_normal, n))) - 1) <= 1e-12
    if report.closed:
        assert report.area_rel_error is not None and report.area_rel_error <= 1e-9 and abs(abs(report.sweep) - 2 * math.pi) <= 1e-12
    assert report.within(size)


def test_an_ellipse_is_not_recognized() -> None:
    from rbcad import RationalBezier

    ellipse = RationalBezier([[2, 0], [2, 1], [0, 1]], [1, np.sqrt(0.5), 1])
    report = compare_edge(to_topods_edge(ellipse), (0, 0, 0), (0, 0, 1), 1.0)
    assert not report.recognized and report.max_distance > 0.5 and not report.within(1.0)


def test_bad_comparisons() -> None:
    edge = to_topods_edge(circles.circle(6))
    with pytest.raises(ParameterRangeError, match="radius must be > 0"):
        compare_edge(edge, (0, 0, 0), (0, 0, 1), 0.0)
    with pytest.raises(ParameterRangeError, match="normal must be a non-zero"):
        compare_edge(edge, (0, 0, 0), (0, 0, 0), 1.0)
    with pytest.raises(ShapeError, match="center must be a 3-vector"):
        compare_edge(edge, (0, 0), (0, 0, 1), 1.0)
    with pytest.raises(ShapeError, match="OpenCascade shape"):
        compare_edge("edge", (0, 0, 0), (0, 0, 1), 1.0)


# ---------------------------------------------------------------- OCCT traps pinned
def _face_area_default(edges: list[Any]) -> float:
    from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeFace, BRepBuilderAPI_MakeWire
    from OCP.BRepGProp import BRepGProp
    from OCP.GProp import GProp_GProps

    maker = BRepBuilderAPI_MakeWire()
    for e in edges:
        maker.Add(e)
    face = BRepBuilderAPI_MakeFace(maker.Wire(), True).Face()
    props = GProp_GProps()
    BRepGProp.SurfaceProperties_s(face, props)
    return props.Mass()


def test_trap_brepgprop_area_of_one_multi_span_rational_edge() -> None:
    """docs/opencascade.md: BRepGProp's default face area on ONE 4-span rational circle edge is off by ~2e-4;
    one edge per Bézier span gives ~1e-11.  rbcad's comparisons pass eps=1e-9 instead.  If a future OCP
    measures the single edge correctly, this test fails: the pin can go."""
    spline = circles.quadratic_circle(4)
    one = abs(_face_area_default([to_topods_edge(spline)]) - math.pi) / math.pi
    split = abs(_face_area_default([to_topods_edge(p) for p in spline.beziers()]) - math.pi) / math.pi
    assert one > 1e-5
    assert split < 1e-9


def test_trap_step_reader_makes_closed_curves_periodic(tmp_path: Path) -> None:
    """OpenCascade's STEP reader returns a closed clamped B-spline as a periodic one (same curve)."""
    from rbcad.occ.curves import curve_of_edge
    from rbcad.occ.shapes import edges_of
    from rbcad.occ.step import export_step, import_step

    path = export_step(to_topods_edge(circles.quadratic_circle(4), representation="as-built"), tmp_path / "c.step")
    (edge,) = list(edges_of(import_step(path)[0].shape))
    geom, _, _ = curve_of_edge(edge)
    assert geom.IsPeriodic() and geom.NbPoles() == 8
