"""IGES at full precision (issue 14, item 2): rational B-splines written with 17 digits, read back by OpenCascade and gmsh."""

from __future__ import annotations

import math
from pathlib import Path
from typing import Any

import numpy as np
import pytest

from rbcad.analysis.recognize import classify_circle
from rbcad.circles import circle
from rbcad.errors import RbcadError, ShapeError
from rbcad.occ import solids
from rbcad.occ._compat import topods_edge, topods_face
from rbcad.occ.curves import spline_of_edge, to_topods_edge
from rbcad.occ.iges import export_iges, import_iges
from rbcad.occ.measure import occ_volume
from tests.helpers import gmsh_volumes

EPS = float(np.finfo(float).eps)
RADIUS = 2.5


def _edges(shape: Any) -> list[Any]:
    from OCP.TopAbs import TopAbs_EDGE
    from OCP.TopExp import TopExp_Explorer

    out, explorer = [], TopExp_Explorer(shape, TopAbs_EDGE)
    while explorer.More():
        out.append(topods_edge(explorer.Current()))
        explorer.Next()
    return out


def _rim() -> Any:
    return to_topods_edge(circle(5, radius=RADIUS))


def _radial_error(edge: Any) -> float:
    spline = spline_of_edge(edge)
    assert spline is not None  # a B-spline edge
    first, last = (float(v) for v in spline.domain)
    points = np.asarray(spline(np.linspace(first, last, 2001)), dtype=float)
    return float(np.max(np.abs(np.hypot(points[:, 0], points[:, 1]) - RADIUS))) / RADIUS


def test_a_quintic_circle_comes_back_to_the_bit(tmp_path: Path) -> None:
    """Entity 126 with its weights: poles, weights and knots re-read equal to the written ones, so the circle is
    exact again (``rbcad check``'s certificate) and within 8 ulps of its radius (measured 3.2 ulps, 7.1e-16)."""
    path = export_iges(_rim(), tmp_path / "rim.igs")
    assert " 126," in path.read_text() or "126," in path.read_text()
    (edge,) = _edges(import_iges(path))
    original, back = spline_of_edge(_rim()), spline_of_edge(edge)
    assert original is not None and back is not None  # B-spline edges
    assert back.degree == original.degree
    assert np.array_equal(np.asarray(back.float_homogeneous), np.asarray(original.float_homogeneous))
    assert np.array_equal(np.asarray(back.knots, dtype=float), np.asarray(original.knots, dtype=float))
    fit = classify_circle(back)
    assert fit.status == "exact" and fit.radius == pytest.approx(RADIUS, rel=1e-15)
    assert _radial_error(edge) <= 8 * EPS


def test_trap_iges_writer_prints_ten_significant_digits(tmp_path: Path) -> None:
    """Pin: ``IGESControl_Writer.Write`` prints reals with ``%11.9E`` (and ``%11.9f`` in its range): the quintic circle
    of radius 2.5 comes back 3.6e-10 of its radius off (measured here; the issue saw 1.9e-11 on another build).  ``export_iges`` prints 17 digits."""
    from OCP.IGESControl import IGESControl_Controller, IGESControl_Writer
    from OCP.IGESData import IGESData_IGESWriter

    IGESControl_Controller.Init_s()
    writer = IGESControl_Writer("MM", 0)
    writer.AddShape(_rim())
    writer.ComputeModel()
    assert IGESData_IGESWriter(writer.Model()).FloatWriter().MainFormat() == "%11.9E"
    default = tmp_path / "default.igs"
    assert writer.Write(str(default))
    (edge,) = _edges(import_iges(default))
    assert _radial_error(edge) > 1e-11
    assert export_iges(_rim(), tmp_path / "full.igs", full_precision=False).read_text() == default.read_text()


@pytest.mark.parametrize("mode", ["faces", "brep"])
@pytest.mark.parametrize("nurbs", [True, False])
def test_solids_read_back_with_the_same_volume(mode: str, nurbs: bool, tmp_path: Path) -> None:
    """rbcad's cylinder (all-NURBS, and a prism over its rational circle): faces as trimmed surfaces or the B-rep
    solid; OpenCascade's volume of what IGESControl_Reader gives back equals the original's to 1e-15 (measured 0 and
    3e-16), every B-spline surface the same within 8 ulps of the radius on a grid."""
    from OCP.BRep import BRep_Tool
    from OCP.Geom import Geom_BSplineSurface
    from OCP.TopAbs import TopAbs_FACE
    from OCP.TopExp import TopExp_Explorer

    shape = solids.cylinder(RADIUS, 3.0, nurbs=nurbs)
    back = import_iges(export_iges(shape, tmp_path / "cylinder.iges", mode=mode))
    assert occ_volume(back) == pytest.approx(occ_volume(shape), rel=1e-15)
    assert occ_volume(back) == pytest.approx(math.pi * RADIUS**2 * 3.0, rel=1e-12)

    def grids(s: Any) -> list[np.ndarray]:
        """Each B-spline face's surface on a 9 x 9 grid of its domain (a whole turn comes back periodic, one pole
        fewer: the same surface)."""
        out, explorer = [], TopExp_Explorer(s, TopAbs_FACE)
        while explorer.More():
            surface = BRep_Tool.Surface_s(topods_face(explorer.Current()))
            if isinstance(surface, Geom_BSplineSurface):
                u0, u1, v0, v1 = surface.Bounds()
                out.append(np.array([surface.Value(u, v).Coord() for u in np.linspace(u0, u1, 9) for v in np.linspace(v0, v1, 9)]))
            explorer.Next()
        return out

    before, after = grids(shape), grids(back)
    assert len(before) == len(after)
    # faces mode writes the faces in an order of its own, a reversed face's surface with u reversed: each grid is
    # matched, as a set of points, with the nearest read back (the grid is symmetric, so u -> 1 - u maps it to itself)

    def apart(a: np.ndarray, b: np.ndarray) -> float:
        return float(np.max(np.min(np.linalg.norm(a[:, None, :] - b[None, :, :], axis=2), axis=1)))

    assert all(min(apart(a, b) for b in after) <= 8 * EPS * RADIUS for a in before)  # measured <= 2 ulps


def test_gmsh_reads_the_iges_solid_with_its_volume(tmp_path: Path) -> None:
    """A second reader: gmsh (its own OpenCascade build) imports the B-rep IGES and measures pi r^2 h to 1e-12."""
    gmsh = pytest.importorskip("gmsh", reason="gmsh is the crosscheck extra of .venv")
    path = export_iges(solids.cylinder(RADIUS, 3.0, nurbs=True), tmp_path / "cylinder.igs", mode="brep")
    (measured,) = gmsh_volumes(gmsh, path)
    assert measured == pytest.approx(math.pi * RADIUS**2 * 3.0, rel=1e-12)


def test_bad_input_gets_one_line_errors(tmp_path: Path) -> None:
    with pytest.raises(ShapeError, match="mode must be one of faces, brep"):
        export_iges(_rim(), tmp_path / "a.igs", mode="wire")
    with pytest.raises(ShapeError, match="empty"):
        export_iges([], tmp_path / "a.igs")
    with pytest.raises(ShapeError):
        export_iges("rim", tmp_path / "a.igs")
    with pytest.raises(RbcadError):
        export_iges(_rim(), tmp_path / "no" / "such" / "folder" / "a.igs")
    assert not list(tmp_path.iterdir())
    with pytest.raises(ShapeError, match="existing IGES file"):
        import_iges(tmp_path / "missing.igs")
    (tmp_path / "junk.igs").write_text("not an IGES file\n")
    with pytest.raises(ShapeError, match="read no shape"):
        import_iges(tmp_path / "junk.igs")
