"""Solids from exact circles against native solids; validity; STEP round trips; meshes; bad input.

Targets (issue 5): distance <= 1e-12 of the size, volume and area <= 1e-9
relative, for every construction that can build the solid, radius 1e-3 to 1e4.
Native twins are OpenCascade's primitives (what build123d's Cylinder, Sphere,
Torus and Cone wrap), placed like rbcad's: axis z, base at z = 0.
"""

from __future__ import annotations

import math
import re
from collections.abc import Callable
from pathlib import Path
from typing import Any

import pytest

pytest.importorskip("OCP")

from rbcad import RbcadError
from rbcad.occ import solids
from rbcad.occ.compare import compare_solid

CASES = {
    "cylinder": (lambda s, n: solids.cylinder(2 * s, 5 * s, nurbs=n), lambda s: solids.native_primitive("cylinder", 2 * s, 5 * s)),
    "cylinder-deg9": (
        lambda s, n: solids.cylinder(2 * s, 5 * s, degree=9, nurbs=n),
        lambda s: solids.native_primitive("cylinder", 2 * s, 5 * s),
    ),
    "cone": (lambda s, n: solids.cone(3 * s, 1 * s, 4 * s, nurbs=n), lambda s: solids.native_primitive("cone", 3 * s, 1 * s, 4 * s)),
    "cone-apex": (lambda s, n: solids.cone(3 * s, 0, 4 * s, nurbs=n), lambda s: solids.native_primitive("cone", 3 * s, 0.0, 4 * s)),
    "sphere": (lambda s, n: solids.sphere(3 * s, nurbs=n), lambda s: solids.native_primitive("sphere", 3 * s)),
    "sphere-5x8": (
        lambda s, n: solids.sphere(3 * s, profile_degree=5, degree=8, nurbs=n),
        lambda s: solids.native_primitive("sphere", 3 * s),
    ),
    "torus": (lambda s, n: solids.torus(5 * s, 1.5 * s, nurbs=n), lambda s: solids.native_primitive("torus", 5 * s, 1.5 * s)),
}


@pytest.mark.parametrize("name", CASES)
@pytest.mark.parametrize("nurbs", [False, True])
@pytest.mark.parametrize("scale", [1e-3, 1.0, 1e4])
def test_solid_equals_its_native_twin(name: str, nurbs: bool, scale: float) -> None:
    ours, theirs = CASES[name]
    report = compare_solid(ours(scale, nurbs), theirs(scale), samples=10, native_samples=5)
    size = 5 * scale
    assert report.valid
    assert report.volume_rel_error <= 1e-9 and report.area_rel_error <= 1e-9
    assert report.max_distance <= 1e-12 * size and report.max_distance_native <= 1e-12 * size


def test_all_nurbs_faces_are_bspline_surfaces() -> None:
    from OCP.BRepAdaptor import BRepAdaptor_Surface
    from OCP.GeomAbs import GeomAbs_BSplineSurface
    from OCP.TopAbs import TopAbs_FACE
    from OCP.TopExp import TopExp_Explorer

    for build in (lambda: solids.cylinder(1, 2, nurbs=True), lambda: solids.sphere(1, nurbs=True), lambda: solids.torus(3, 1, nurbs=True)):
        from OCP.TopoDS import TopoDS

        face_of = getattr(TopoDS, "Face", None) or TopoDS.Face_s
        explorer = TopExp_Explorer(build(), TopAbs_FACE)
        kinds = []
        while explorer.More():
            kinds.append(BRepAdaptor_Surface(face_of(explorer.Current())).GetType())
            explorer.Next()
        assert kinds and all(k == GeomAbs_BSplineSurface for k in kinds)


@pytest.mark.slow
def test_everyday_parts_equal_their_native_versions() -> None:
    from OCP.BRepAlgoAPI import BRepAlgoAPI_Cut
    from OCP.BRepPrimAPI import BRepPrimAPI_MakeTorus
    from OCP.gp import gp_Ax2, gp_Dir, gp_Pnt

    washer = compare_solid(
        solids.washer(10, 4, 2),
        BRepAlgoAPI_Cut(solids.native_primitive("cylinder", 10.0, 2.0), solids.native_primitive("cylinder", 4.0, 2.0)).Shape(),
    )
    assert washer.within(10)
    axis = gp_Ax2(gp_Pnt(0, 0, 0), gp_Dir(0, 0, 1))
    twin = BRepAlgoAPI_Cut(
        BRepPrimAPI_MakeTorus(axis, 20, 5, math.pi / 2).Shape(), BRepPrimAPI_MakeTorus(axis, 20, 4, math.pi / 2).Shape()
    ).Shape()
    assert compare_solid(solids.elbow(20, 5, 90, wall=1), twin).within(25)
    plate = compare_solid(
        solids.plate_with_holes(100, 60, 5, 3, 3, 5), solids.plate_with_holes(100, 60, 5, 3, 3, 5, native=True), samples=6, native_samples=4
    )
    assert plate.within(100)


@pytest.mark.parametrize("name", ["cylinder", "sphere", "torus", "cone"])
@pytest.mark.parametrize("nurbs", [False, True])
def test_step_round_trip_of_solids_keeps_the_targets(name: str, nurbs: bool, tmp_path: Path) -> None:
    from rbcad.occ.step import export_step, import_step

    ours, theirs = CASES[name]
    path = export_step({name: ours(1.0, nurbs)}, tmp_path / f"{name}.step", "AP242")
    (shape,) = import_step(path)
    assert shape.name == name
    assert compare_solid(shape.shape, theirs(1.0), samples=8, native_samples=4).within(5)


@pytest.mark.slow
def test_mesh_volume_converges_and_is_watertight(tmp_path: Path) -> None:
    pytest.importorskip("trimesh")
    from rbcad.occ.mesh import export_mesh, to_trimesh

    solid = solids.cylinder(2, 5, nurbs=True)
    exact = math.pi * 4 * 5
    errors = []
    for tolerance in (1e-2, 1e-3, 1e-4):
        mesh = to_trimesh(solid, tolerance, angular_tolerance=math.pi)
        assert mesh.is_watertight
        errors.append(abs(mesh.volume - exact) / exact)
    assert errors[0] > errors[1] > errors[2] and errors[2] <= 1e-4
    sphere = to_trimesh(solids.sphere(1, nurbs=True), 1e-2)
    assert sphere.is_watertight  # the poles of the single patch are closed up
    for suffix in ("stl", "ply", "glb"):
        assert export_mesh(sphere, tmp_path / f"s.{suffix}").stat().st_size > 1000


@pytest.mark.parametrize(
    "call, message",
    [
        (lambda: solids.cylinder(0, 1), "radius must be > 0"),
        (lambda: solids.cylinder(1, -1), "height must be > 0"),
        (lambda: solids.torus(1, 2), "minor_radius must be < major_radius"),
        (lambda: solids.torus(3, 1, profile_degree=2, nurbs=True), "profile_degree >= 5"),
        (lambda: solids.sphere(1, profile_degree=2), "profile_degree must be >= 3"),
        (lambda: solids.cylinder(1, 1, degree=4, nurbs=True), "degree must lie in [5, 12]"),
        (lambda: solids.cone(1, -1, 1), "radius2 must be >= 0"),
        (lambda: solids.washer(1, 2, 1), "inner_radius must be < outer_radius"),
        (lambda: solids.elbow(5, 1, 400), "angle must lie in"),
        (lambda: solids.elbow(5, 1, 90, wall=2), "wall must be < pipe_radius"),
        (lambda: solids.plate_with_holes(10, 10, 1, 3, 2, 2), "hole_radius must be <"),
        (lambda: solids.cylinder(1, 1, normal=(0, 0, 0)), "normal must be a non-zero vector"),
        (lambda: solids.sphere(1, center=(0, 0)), "3-vectors"),
        (lambda: solids.native_primitive("cube", 1.0), "kind must be one of cylinder, cone, sphere, torus"),
    ],
)
def test_bad_input(call: Callable[[], Any], message: str) -> None:
    with pytest.raises(RbcadError, match=re.escape(message)):
        call()


def test_solids_on_any_axis() -> None:
    from OCP.BRepPrimAPI import BRepPrimAPI_MakeCylinder
    from OCP.gp import gp_Ax2, gp_Dir, gp_Pnt

    ours = solids.cylinder(2, 5, nurbs=True, center=(1, 2, 3), normal=(1, 1, 0))
    twin = BRepPrimAPI_MakeCylinder(gp_Ax2(gp_Pnt(1, 2, 3), gp_Dir(1, 1, 0)), 2, 5).Shape()
    assert compare_solid(ours, twin, samples=8, native_samples=4).within(5)


@pytest.mark.parametrize("name", ["cylinder", "cone", "cone-apex", "sphere", "torus"])
@pytest.mark.parametrize("nurbs", [False, True])
def test_opencascades_own_numbers_on_default_solids(name: str, nurbs: bool) -> None:
    """What build123d's .volume/.area and CadQuery's .Volume()/.Area() report (BRepGProp without eps) on rbcad's
    default solids (degree 8 circles and profiles) equals the native twin's to 1e-12 (measured <= 4e-16;
    the former defaults, degree 5/6 and the cubic semicircle, gave up to 2.6e-8: docs/opencascade.md §12)."""
    ours, theirs = CASES[name]
    report = compare_solid(ours(1.0, nurbs), theirs(1.0), samples=4, native_samples=3)
    assert report.occ_volume_rel_error <= 1e-12 and report.occ_area_rel_error <= 1e-12, report
