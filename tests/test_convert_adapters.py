"""``to_nurbs``/``to_native`` for build123d and CadQuery: their own types back, their own ``volume`` right."""

from __future__ import annotations

import math

import pytest

pytest.importorskip("OCP")

EXACT = 20 * 20 * 5 - math.pi * 4**2 * 5


@pytest.mark.parametrize("degree", (3, 5, 8))
def test_build123d_part_to_nurbs_and_back(degree: int) -> None:
    build123d = pytest.importorskip("build123d", reason="build123d lives in .venv (OCP 8.0)")
    from rbcad.build123d import to_native, to_nurbs

    part = build123d.Box(20, 20, 5) - build123d.Cylinder(4, 10)
    nurbs = to_nurbs(part, degree=degree)
    assert type(nurbs) is type(part)
    assert {f.geom_type.name for f in nurbs.faces()} == {"BSPLINE"} and {e.geom_type.name for e in nurbs.edges()} == {"BSPLINE"}
    assert len(nurbs.faces()) == len(part.faces()) and len(nurbs.edges()) == len(part.edges())
    # build123d's own volume (BRepGProp): exact from degree 5; degree 3's whole turn is a spline of arcs (§21)
    assert nurbs.volume == pytest.approx(EXACT, rel=1e-12 if degree >= 5 else 1e-3)
    back = to_native(nurbs)
    assert type(back) is type(part) and {f.geom_type.name for f in back.faces()} == {"PLANE", "CYLINDER"}
    assert back.volume == pytest.approx(EXACT, rel=1e-12)


def test_build123d_solid_keeps_its_type() -> None:
    build123d = pytest.importorskip("build123d", reason="build123d lives in .venv (OCP 8.0)")
    from rbcad.build123d import to_nurbs

    solid = build123d.Solid.make_sphere(3)
    nurbs = to_nurbs(solid, 5)
    assert type(nurbs) is build123d.Solid and nurbs.volume == pytest.approx(4 / 3 * math.pi * 27, rel=1e-12)


def test_build123d_objects_come_back_as_their_topology_class() -> None:
    """A ``Box`` or ``Cylinder`` (a ``Part``), a ``Circle`` or ``RationalDisc`` (a ``Sketch``) and a ``Line`` (an
    ``Edge``) converted come back as that class — their own constructors take dimensions, and ``Box(shape)`` raised
    ``TypeError`` — with build123d's own volume, area and length kept (1e-12 relative: degree 8, §21)."""
    build123d = pytest.importorskip("build123d", reason="build123d lives in .venv (OCP 8.0)")
    from rbcad.build123d import RationalDisc, to_native, to_nurbs

    def size(shape: object) -> float:
        return float(shape.volume if shape.solids() else shape.area if shape.faces() else shape.length)  # type: ignore[attr-defined]

    objects = {
        build123d.Part: [build123d.Box(10, 20, 30), build123d.Cylinder(3, 5)],
        build123d.Sketch: [build123d.Circle(4), RationalDisc(4)],
        build123d.Edge: [build123d.Line((0, 0), (1, 2))],
    }
    for kind, shapes in objects.items():
        for shape in shapes:
            nurbs = to_nurbs(shape, 8)
            back = to_native(nurbs)
            assert type(nurbs) is kind and type(back) is kind
            assert size(nurbs) == pytest.approx(size(shape), rel=1e-12) and size(back) == pytest.approx(size(shape), rel=1e-12)


@pytest.mark.parametrize("degree", (5, 8))
def test_cadquery_workplane_to_nurbs_and_back(degree: int) -> None:
    cq = pytest.importorskip("cadquery", reason="CadQuery lives in .venv-cadquery (OCP 7.9)")
    import rbcad.cadquery  # noqa: F401  (registers toNurbs and toNative)

    plate = cq.Workplane().box(20, 20, 5).faces(">Z").workplane().hole(8)
    nurbs = plate.toNurbs(degree=degree)
    assert isinstance(nurbs, cq.Workplane)
    assert {f.geomType() for f in nurbs.faces().vals()} == {"BSPLINE"}
    assert nurbs.val().Volume() == pytest.approx(EXACT, rel=1e-12)
    back = nurbs.toNative()
    assert {f.geomType() for f in back.faces().vals()} == {"PLANE", "CYLINDER"}
    assert back.val().Volume() == pytest.approx(EXACT, rel=1e-12)


def test_cadquery_shape_keeps_its_type() -> None:
    cq = pytest.importorskip("cadquery", reason="CadQuery lives in .venv-cadquery (OCP 7.9)")
    from rbcad.cadquery import to_nurbs

    solid = cq.Solid.makeCylinder(2, 5)
    nurbs = to_nurbs(solid, 5)
    assert isinstance(nurbs, cq.Solid) and nurbs.Volume() == pytest.approx(math.pi * 4 * 5, rel=1e-12)


@pytest.mark.parametrize("native", (True, False), ids=["native-twin", "rbcad"])
@pytest.mark.parametrize("name", ("flange", "slot_plate", "pulley", "bent_pipe"))
def test_the_real_parts_convert_exactly(name: str, native: bool) -> None:
    """The parts of the fidelity issue (examples/build123d_parts.py), native twin and rbcad part, at degree 8."""
    pytest.importorskip("build123d", reason="build123d lives in .venv (OCP 8.0)")
    import sys
    from pathlib import Path

    sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "examples"))
    import build123d_parts as parts

    from rbcad.occ.convert.to_nurbs import to_nurbs
    from rbcad.occ.integrals import integrals

    part = getattr(parts, name)(native=native)
    result = to_nurbs(part, 8)
    report = result.report
    assert report.valid_after and report.relative_distance <= 1e-12
    assert report.volume_after == pytest.approx(report.volume_before, rel=1e-12)
    if name == "bent_pipe" and not native:  # its inner face is an offset surface (the shell): OpenCascade's B-spline
        assert report.kept == {"edges": 3, "faces": 1}  # of it has a degree above 8, so it is kept, and counted
    else:
        assert report.kept == {"edges": 0, "faces": 0}
    assert integrals(result.shape)[1] == pytest.approx(integrals(part.wrapped)[1], rel=1e-12)
