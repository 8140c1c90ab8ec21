"""Faces as untrimmed NURBS patches (issue 14, item 1): the B-spline surface kernel, ``rbcad.occ.patches`` and the
patches written for splipy, G+Smo and Rhino, each read back by its own library.

Tolerances: rbcad, OpenCascade, splipy, G+Smo and openNURBS evaluate the same rows and knots by different
arithmetic (de Boor / basis recurrences), so points agree to a few ulps of the model size, not to the bit; G+Smo and
Rhino hold Euclidean points (one division each), splipy's .g2 writer 16 digits (its trap, pinned elsewhere).
Measured on these solids: splipy and .g2 5.5 ulps of the model size, G+Smo 3, Rhino 2, OpenCascade 15; the bounds
are 16 ulps (32 for OpenCascade) of a model size of 4: an error in knots, weights, order or orientation is 1e-3 or
more.
"""

from __future__ import annotations

import re
import subprocess
import sys
from pathlib import Path
from typing import Any

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from rbcad.errors import KnotVectorError, ParameterRangeError, ShapeError
from rbcad.kernel.multipatch import Interface, MultiPatch, side_points
from rbcad.kernel.surface import RationalBSplineSurface
from tests.helpers import SAMPLES

EPS = float(np.finfo(float).eps)
GRID = np.linspace(0.0, 1.0, 9)


def _random_surface(data: Any) -> RationalBSplineSurface:
    p, q = data.draw(st.integers(1, 5)), data.draw(st.integers(1, 5))
    n, m = p + 1 + data.draw(st.integers(0, 4)), q + 1 + data.draw(st.integers(0, 4))

    def knots(degree: int, count: int) -> np.ndarray:
        size = count - degree - 1
        inner = sorted(data.draw(st.lists(st.floats(0.05, 0.95), min_size=size, max_size=size, unique=True)))
        return np.r_[[0.0] * (degree + 1), inner, [1.0] * (degree + 1)]

    u, v = knots(p, n), knots(q, m)
    rng = np.random.default_rng(data.draw(st.integers(0, 2**32 - 1)))
    rows = np.empty((n, m, 4))
    rows[..., 3] = rng.uniform(0.2, 3.0, (n, m))
    rows[..., :3] = rng.uniform(-5.0, 5.0, (n, m, 3)) * rows[..., 3:]
    return RationalBSplineSurface((p, q), rows, u, v)


# -- the kernel ---------------------------------------------------------------------------------------------------------


def test_a_bezier_patch_as_a_bspline_surface_is_the_same_surface() -> None:
    sys.path.insert(0, str(Path(__file__).resolve().parent.parent / "examples"))
    import iga_poisson

    bezier = iga_poisson.quarter_annulus(5)
    spline = RationalBSplineSurface.from_bezier(bezier)
    assert spline.degrees == (1, 5) and spline.domain == ((0.0, 1.0), (0.0, 1.0))
    assert np.max(np.abs(spline(GRID, GRID) - bezier(GRID, GRID))) <= 8 * EPS * 2.0


@given(st.data())
def test_points_at_parameter_pairs_are_the_grid_s_diagonal(data: Any) -> None:
    """``points_at`` (the pcurve fits' distance checks) gathers the (p+1)(q+1) rows that matter at each pair; the
    grid evaluation uses dense bases: the same surface to a few ulps of its size (measured 4.7 on 400 random surfaces; bound 16)."""
    surface = _random_surface(data)
    t = np.r_[0.0, np.random.default_rng(data.draw(st.integers(0, 2**32 - 1))).uniform(0.0, 1.0, 60), 1.0]
    u, v = t, t[::-1]
    grid = surface(u, v)  # (len(u), len(v), 3)
    diagonal = grid[np.arange(len(u)), np.arange(len(v))]
    size = float(np.max(np.abs(diagonal)))
    assert np.max(np.abs(surface.points_at(u, v) - diagonal)) <= 16 * EPS * size


def test_points_at_rejects_pairs_of_unequal_length_and_parameters_off_the_domain() -> None:
    surface = RationalBSplineSurface((1, 1), np.ones((2, 2, 4)), [0.0, 0.0, 1.0, 1.0], [0.0, 0.0, 1.0, 1.0])
    with pytest.raises(ShapeError, match="u and v must have the same length, got 2 and 3"):
        surface.points_at([0.1, 0.2], [0.1, 0.2, 0.3])
    with pytest.raises(ParameterRangeError, match=r"v must lie in \[0.0, 1.0\]"):
        surface.points_at([0.5], [1.5])


@given(st.data())
def test_bspline_surface_evaluates_as_splipy_does(data: Any) -> None:
    """Another library's evaluation of the same rows and knots (splipy's own basis), on a grid over the domain."""
    splipy = pytest.importorskip("splipy", reason="splipy is in the [iga] extra")
    from rbcad.interop.splipy import to_splipy

    surface = _random_surface(data)
    theirs = to_splipy(surface)
    assert isinstance(theirs, splipy.Surface)
    ours = surface(GRID, GRID)
    assert np.max(np.abs(theirs(GRID, GRID) - ours)) <= 1e-12 * max(1.0, float(np.max(np.abs(ours))))


@pytest.mark.parametrize(
    ("degrees", "rows", "knots_u", "knots_v", "error", "fragment"),
    [
        ((2, 2), np.ones((3, 3, 4)), [0, 0, 0, 1, 1, 1], [0, 0, 1, 1], KnotVectorError, "knots_v must have 3 + 2 + 1 = 6 entries"),
        (
            (1, 1),
            np.ones((2, 2, 4)),
            [0, 0, 0, 0],
            [0, 0, 1, 1],
            KnotVectorError,
            "knots_u: the domain [0.0, 0.0] must have positive length",
        ),
        ((1, 1), np.ones((5, 2, 4)), [0, 0, 0.5, 0.5, 0.5, 1, 1], [0, 0, 1, 1], KnotVectorError, "wrong"),
        ((1, 1), np.ones((2, 2, 4)), [0, 0, 1, 1], [1, 0, 1, 1], KnotVectorError, "non-decreasing"),
        ((1,), np.ones((2, 2, 4)), [0, 0, 1, 1], [0, 0, 1, 1], ShapeError, "degrees must be a pair (p, q)"),
        ((1, 0), np.ones((2, 2, 4)), [0, 0, 1, 1], [0, 0, 1, 1], Exception, "degrees[1] must lie in [1, 32]"),
        ((1, 1), np.ones((2, 2, 3)), [0, 0, 1, 1], [0, 0, 1, 1], ShapeError, "shape (N, M, 4)"),
    ],
)
def test_bspline_surface_bad_input_names_the_parameter(
    degrees: Any, rows: Any, knots_u: Any, knots_v: Any, error: type[Exception], fragment: str
) -> None:
    if fragment == "wrong":  # an interior knot repeated more than the degree
        with pytest.raises(KnotVectorError, match=re.escape("knots_u: the interior knot 0.5 is repeated 3 times, more than the degree 1")):
            RationalBSplineSurface(degrees, rows, knots_u, knots_v)
        return
    with pytest.raises(error, match=re.escape(fragment)):
        RationalBSplineSurface(degrees, rows, knots_u, knots_v)


def test_side_points_sample_each_side_from_its_first_to_its_last_parameter() -> None:
    """The bilinear patch S(u, v) = (u, v, u v) on [1, 3] x [-1, 2]: its sides at 3 samples, ends exact."""
    rows = np.ones((2, 2, 4))
    for i, u in enumerate((1.0, 3.0)):
        for j, v in enumerate((-1.0, 2.0)):
            rows[i, j, :3] = u, v, u * v
    patch = RationalBSplineSurface((1, 1), rows, [1.0, 1.0, 3.0, 3.0], [-1.0, -1.0, 2.0, 2.0])
    expected = {
        1: [(1.0, v, v) for v in (-1.0, 0.5, 2.0)],
        2: [(3.0, v, 3 * v) for v in (-1.0, 0.5, 2.0)],
        3: [(u, -1.0, -u) for u in (1.0, 2.0, 3.0)],
        4: [(u, 2.0, 2 * u) for u in (1.0, 2.0, 3.0)],
    }
    for side, points in expected.items():
        np.testing.assert_allclose(side_points(patch, side, 3), points, rtol=0, atol=4 * EPS * 6)
    with pytest.raises(ParameterRangeError, match=re.escape("side must lie in [1, 4], got 5")):
        side_points(patch, 5, 3)
    with pytest.raises(ParameterRangeError, match="samples must be"):
        side_points(patch, 1, 1)
    with pytest.raises(ShapeError, match="tensor must be a RationalBSplineSurface or RationalBSplineVolume, got str"):
        side_points("patch", 1, 3)  # type: ignore[arg-type]


def test_bspline_surface_of_what_is_no_b_spline_surface_is_an_rbcad_error() -> None:
    from OCP.Geom import Geom_Plane
    from OCP.gp import gp_Ax3, gp_Dir, gp_Pnt

    from rbcad.occ.surfaces import bspline_surface

    for geom in (Geom_Plane(gp_Ax3(gp_Pnt(0, 0, 0), gp_Dir(0, 0, 1), gp_Dir(1, 0, 0))), "surface", None):
        with pytest.raises(ShapeError, match="geom must be an OpenCascade Geom_BSplineSurface, got"):
            bspline_surface(geom)


def test_interface_lines_follow_gismo_conventions() -> None:
    # east of 0 onto west of 1, same direction: normals continue (max -> min: 0), tangents keep their way (1)
    assert Interface(0, 2, 1, 1, True).gismo() == "0 2 1 1 0 1 0 1"
    # west of 2 onto south of 5, opposite ways: u normal of 2 maps to v normal of 5 (both min sides: 1), tangent flipped
    assert Interface(2, 1, 5, 3, False).gismo() == "2 1 5 3 1 0 1 0"


# -- OpenCascade faces as patches -----------------------------------------------------------------------------------------

pytest.importorskip("OCP", reason="OpenCascade (OCP) comes with build123d or CadQuery; scripts/test installs both environments")


def _solids() -> dict[str, Any]:
    from OCP.BRepPrimAPI import BRepPrimAPI_MakeBox

    from rbcad.occ import solids
    from rbcad.occ.convert.to_nurbs import to_nurbs

    return {
        "cylinder": solids.cylinder(1.0, 2.0, degree=6, nurbs=True),
        "cone": solids.cone(2.0, 1.0, 2.0, degree=6, nurbs=True),
        "sphere": solids.sphere(1.5, degree=6, profile_degree=6, nurbs=True),
        "torus": solids.torus(3.0, 1.0, degree=6, profile_degree=6, nurbs=True),
        "box": to_nurbs(BRepPrimAPI_MakeBox(1.0, 2.0, 3.0).Shape(), 3).shape,
    }


# patches, interfaces, boundary sides, degenerate sides
COUNTS = {"cylinder": (3, 5, 0, 2), "cone": (3, 5, 0, 2), "sphere": (1, 1, 0, 2), "torus": (1, 2, 0, 0), "box": (6, 12, 0, 0)}


@pytest.fixture(scope="module")
def solids() -> dict[str, Any]:
    from rbcad.occ.shapes import unwrap

    return {name: unwrap(getattr(shape, "shape", shape)) for name, shape in _solids().items()}


@pytest.mark.parametrize("name", sorted(COUNTS))
def test_solid_faces_become_joined_patches(name: str, solids: dict[str, Any]) -> None:
    """Every side in exactly one of interfaces / boundaries / degenerate; joined sides coincide point by point in
    3-D (in the stated direction); degenerate sides are points; each patch's S_u x S_v points out of the solid."""
    from OCP.BRepClass3d import BRepClass3d_SolidClassifier
    from OCP.gp import gp_Pnt
    from OCP.TopAbs import TopAbs_OUT

    from rbcad.occ.patches import multipatch

    mp = multipatch(solids[name])
    assert (len(mp.surfaces), len(mp.interfaces), len(mp.boundaries), len(mp.degenerate)) == COUNTS[name]
    sides = [(j.patch, j.side) for j in mp.interfaces] + [(j.other, j.other_side) for j in mp.interfaces]
    sides += list(mp.boundaries) + list(mp.degenerate)
    assert sorted(sides) == [(k, s) for k in range(len(mp.surfaces)) for s in (1, 2, 3, 4)]
    size = 4.0
    for join in mp.interfaces:
        a = side_points(mp.surfaces[join.patch], join.side, 33)
        b = side_points(mp.surfaces[join.other], join.other_side, 33)
        assert np.max(np.abs(a - (b if join.same_direction else b[::-1]))) <= 1e-12 * size, join
    for patch, side in mp.degenerate:
        points = side_points(mp.surfaces[patch], side, 33)
        assert np.max(np.abs(points - points[0])) <= 1e-12 * size
    for surface in mp.surfaces:
        (u0, u1), (v0, v1) = surface.domain
        u, v, h = 0.5 * (u0 + u1), 0.5 * (v0 + v1), 1e-6
        su = (surface(np.array([u + h * (u1 - u0)]), np.array([v])) - surface(np.array([u - h * (u1 - u0)]), np.array([v])))[0, 0]
        sv = (surface(np.array([u]), np.array([v + h * (v1 - v0)])) - surface(np.array([u]), np.array([v - h * (v1 - v0)])))[0, 0]
        normal = np.cross(su, sv)
        outside = surface(np.array([u]), np.array([v]))[0, 0] + 1e-3 * normal / np.linalg.norm(normal)
        classifier = BRepClass3d_SolidClassifier(solids[name], gp_Pnt(*outside), 1e-9)
        assert classifier.State() == TopAbs_OUT, name


@pytest.mark.parametrize("name", sorted(COUNTS))
def test_patches_are_the_faces_surfaces_as_opencascade_evaluates_them(name: str, solids: dict[str, Any]) -> None:
    from OCP.BRepAdaptor import BRepAdaptor_Surface
    from OCP.TopAbs import TopAbs_FACE, TopAbs_REVERSED

    from rbcad.occ.patches import multipatch
    from rbcad.occ.shapes import distinct

    mp = multipatch(solids[name])
    for face, surface in zip(distinct(solids[name], TopAbs_FACE, located=True), mp.surfaces, strict=True):
        adaptor = BRepAdaptor_Surface(face)
        (u0, u1), (v0, v1) = surface.domain
        us, vs = u0 + (u1 - u0) * GRID, v0 + (v1 - v0) * GRID
        ours = surface(us, vs)
        flip = face.Orientation() == TopAbs_REVERSED
        theirs = np.array([[list(adaptor.Value(u0 + u1 - u if flip else u, v).Coord()) for v in vs] for u in us])
        assert np.max(np.abs(ours - theirs)) <= 32 * EPS * 4.0, name


def test_faces_that_are_no_patch_are_named() -> None:
    from OCP.BRepPrimAPI import BRepPrimAPI_MakeBox

    from rbcad.occ import solids
    from rbcad.occ.convert.to_nurbs import to_nurbs
    from rbcad.occ.patches import multipatch
    from rbcad.occ.shapes import compound

    with pytest.raises(ShapeError, match="face 0 is not a B-spline surface.*to_nurbs first"):
        multipatch(BRepPrimAPI_MakeBox(1.0, 1.0, 1.0).Shape())
    plate = to_nurbs(solids.plate_with_holes(10.0, 10.0, 1.0, 1.0, 1, 1, native=True), 5).shape
    with pytest.raises(ShapeError, match=r"face \d+ is trimmed"):
        multipatch(plate)
    with pytest.raises(ShapeError, match="shape has no faces"):
        multipatch(compound([]))


# -- read back by the consumers -----------------------------------------------------------------------------------------


def test_patches_read_back_by_pygismo_with_the_topology_gismo_computes(solids: dict[str, Any], tmp_path: Path) -> None:
    """rbcad's interfaces are G+Smo's: ``computeTopology`` on the bare patches (pygismo) writes the same interface lines
    (sides, direction maps, orientations) and the same boundary; the patches evaluate as rbcad's."""
    pytest.importorskip("pygismo", reason="pygismo is in the [iga] extra")
    import pygismo

    from rbcad.interop.gismo import gismo_xml, read_gismo, write_gismo
    from rbcad.occ.patches import multipatch

    for name, shape in solids.items():
        mp = multipatch(shape)
        write_gismo(mp, tmp_path / f"{name}.xml")
        back = read_gismo(tmp_path / f"{name}.xml")
        assert len(back) == len(mp.surfaces) and len(back.multipatch.interfaces()) == len(mp.interfaces)
        assert len(back.multipatch.boundaries()) == len(mp.boundaries) + len(mp.degenerate)
        for k, surface in enumerate(mp.surfaces):
            (u0, u1), (v0, v1) = surface.domain
            uu, vv = np.meshgrid(u0 + (u1 - u0) * GRID, v0 + (v1 - v0) * GRID, indexing="ij")
            theirs = back[k].eval(np.vstack([uu.ravel(), vv.ravel()])).T.reshape(len(GRID), len(GRID), 3)
            assert np.max(np.abs(theirs - surface(u0 + (u1 - u0) * GRID, v0 + (v1 - v0) * GRID))) <= 16 * EPS * 4.0, name
        (tmp_path / f"{name}-bare.xml").write_text(gismo_xml(MultiPatch(mp.surfaces, (), (), ())))
        bare = read_gismo(tmp_path / f"{name}-bare.xml")
        assert bare.multipatch.computeTopology(1e-9, False, False)
        data = pygismo.io.gsFileData()
        data.add(bare.multipatch)
        data.save(str(tmp_path / f"{name}-gismo"))
        text = (tmp_path / f"{name}-gismo.xml").read_text()
        found = re.search(r"<interfaces>(.*?)</interfaces>", text, re.S)
        theirs_lines = sorted(line.split() for line in found.group(1).strip().splitlines()) if found else []
        assert theirs_lines == sorted(join.gismo().split() for join in mp.interfaces), name
        bound = re.search(r"<boundary>(.*?)</boundary>", text, re.S)
        theirs_sides = sorted(zip(*[iter(map(int, bound.group(1).split()))] * 2, strict=True)) if bound else []
        assert theirs_sides == sorted(mp.boundaries + mp.degenerate), name


def test_patches_read_back_by_splipy_and_rhino3dm(solids: dict[str, Any], tmp_path: Path) -> None:
    pytest.importorskip("splipy", reason="splipy is in the [iga] extra")
    pytest.importorskip("rhino3dm", reason="rhino3dm is in the [exchange] extra")
    from rbcad.interop.rhino import read_3dm, write_3dm
    from rbcad.interop.splipy import read_g2, write_g2
    from rbcad.occ.patches import multipatch

    surfaces = list(multipatch(solids["torus"]).surfaces) + list(multipatch(solids["cylinder"]).surfaces)
    write_g2(surfaces, tmp_path / "patches.g2")
    write_3dm([("torus", surfaces[0])] + [("cylinder", s) for s in surfaces[1:]], tmp_path / "patches.3dm")
    g2 = read_g2(tmp_path / "patches.g2")
    rhino = read_3dm(tmp_path / "patches.3dm")
    assert [layer for layer, _ in rhino] == ["torus", "cylinder", "cylinder", "cylinder"]
    for surface, theirs, (_, nurbs) in zip(surfaces, g2, rhino, strict=True):
        (u0, u1), (v0, v1) = surface.domain
        us, vs = u0 + (u1 - u0) * GRID, v0 + (v1 - v0) * GRID
        ours = surface(us, vs)
        assert theirs.rational and np.max(np.abs(theirs(us, vs) - ours)) <= 16 * EPS * 4.0
        points = np.array([[[q.X, q.Y, q.Z] for q in (nurbs.PointAt(float(u), float(v)) for v in vs)] for u in us])
        assert np.max(np.abs(points - ours)) <= 16 * EPS * 4.0


# -- the command ----------------------------------------------------------------------------------------------------------


def _rbcad(*args: Any, cwd: Path | None = None) -> subprocess.CompletedProcess[str]:
    return subprocess.run([sys.executable, "-m", "rbcad.cli", *map(str, args)], capture_output=True, text=True, timeout=900, cwd=cwd)


@pytest.mark.cli
def test_export_a_step_solid_as_patches_in_each_format(tmp_path: Path) -> None:
    """A native torus and sphere and rbcad's NURBS cylinder in a STEP file, exported at degree 6 as G+Smo, splipy and
    Rhino patches (a native cylinder's caps are trimmed planes: no patches, the test below)."""
    import json

    from OCP.BRepPrimAPI import BRepPrimAPI_MakeSphere, BRepPrimAPI_MakeTorus

    from rbcad.occ import solids
    from rbcad.occ.step import export_step

    parts = {"torus": BRepPrimAPI_MakeTorus(3.0, 1.0).Shape(), "ball": BRepPrimAPI_MakeSphere(1.0).Shape()}
    parts["post"] = solids.cylinder(1.0, 2.0, degree=6, nurbs=True)
    source = export_step(parts, tmp_path / "parts.step")
    reports = {}
    for suffix in (".xml", ".g2", ".3dm"):
        result = _rbcad("export", source, tmp_path / f"parts{suffix}", "--degree", 6, "--json")
        if result.returncode != 0 and "not installed" in result.stderr:
            continue
        assert result.returncode == 0, result.stderr
        reports[suffix] = json.loads(result.stdout)
        assert reports[suffix]["degree"] == 6 and reports[suffix]["shapes"] == 3
        assert (reports[suffix]["patches"], reports[suffix]["interfaces"]) == (5, 2 + 1 + 5)
    if ".xml" in reports:
        from rbcad.interop.gismo import read_gismo

        back = read_gismo(tmp_path / "parts.xml")
        assert len(back) == 5 and len(back.multipatch.interfaces()) == 8
    if ".g2" in reports:
        from rbcad.interop.splipy import read_g2

        assert [surface.order() for surface in read_g2(tmp_path / "parts.g2")][:2] == [(7, 7), (7, 7)]
    if ".3dm" in reports:
        from rbcad.interop.rhino import read_3dm

        assert sorted({layer for layer, _ in read_3dm(tmp_path / "parts.3dm")}) == ["ball", "post", "torus"]


@pytest.mark.cli
def test_a_trimmed_model_to_patches_exits_2_naming_the_face(tmp_path: Path) -> None:
    samples = SAMPLES
    for suffix in (".xml", ".g2", ".3dm"):
        result = _rbcad("export", samples / "as1-oc-214.stp", tmp_path / f"as1{suffix}", "--degree", 3)
        assert result.returncode == 2, result.stderr
        line = result.stderr.strip()
        assert "\n" not in line and "face 0 is trimmed" in line and ".step or .igs instead, which hold any model" in line
    result = _rbcad("export", samples / "screw.step", tmp_path / "screw.dxf")
    assert result.returncode == 2 and "a STEP model does not go to .dxf" in result.stderr
    assert not list(tmp_path.iterdir())
