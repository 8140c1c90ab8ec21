"""The best-fitting sphere, cylinder, cone and torus (rbcad.analysis.surface_fit), and recognition with it
(rbcad.occ.convert.native_surfaces.analytic_surface, shared by ``rbcad check`` and ``to_native``).

Tolerances: points sampled on an exact surface (rounded once to float) are fitted to within 1e-12 of the model's
size from a first guess 1e-4 off (Gauss-Newton converges quadratically; what is left is rounding, ~10 ulps of a size
of 10); B-spline surfaces whose poles were moved by 1e-9 of their size lie within 2e-9 of it of the surface they
came from (a B-spline lies in the convex hull of its poles), which the fit must find.
"""

from __future__ import annotations

import math
from typing import Any

import numpy as np
import pytest
from hypothesis import given, settings
from hypothesis import strategies as st

from rbcad.analysis.surface_fit import SurfaceFit, distances, fit_surface, sphere_guess
from rbcad.errors import ParameterRangeError, ShapeError
from tests.helpers import examples


def _frame(tilt: float, turn: float) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    axis = np.array([math.sin(tilt) * math.cos(turn), math.sin(tilt) * math.sin(turn), math.cos(tilt)])
    x = np.cross(axis, [1.0, 0.0, 0.0] if abs(axis[0]) < 0.9 else [0.0, 1.0, 0.0])
    x /= np.linalg.norm(x)
    return axis, x, np.cross(axis, x)


def _points(kind: str, origin: np.ndarray, frame: tuple[np.ndarray, ...], a: float, b: float, seed: int) -> np.ndarray:
    """Points of the surface ``kind`` (radius ``a``; major radius or semi-angle ``b``) over part of its parameters."""
    axis, x, y = frame
    rng = np.random.default_rng(seed)
    u, v = rng.uniform(0.0, 2.5, 200), rng.uniform(-0.6, 0.8, 200)
    rho, zeta = {
        "sphere": (a * np.cos(v), a * np.sin(v)),
        "cylinder": (np.full_like(v, a), 2 * a * v),
        "cone": (a + 2 * a * v * math.sin(b), 2 * a * v * math.cos(b)),
        "torus": (b + a * np.cos(3 * v), a * np.sin(3 * v)),
    }[kind]
    return origin + rho[:, None] * (np.cos(u)[:, None] * x + np.sin(u)[:, None] * y) + zeta[:, None] * axis


@settings(max_examples=examples(40), deadline=None)
@given(
    kind=st.sampled_from(["sphere", "cylinder", "cone", "torus"]),
    tilt=st.floats(0.0, 3.0),
    turn=st.floats(0.0, 6.2),
    radius=st.floats(0.5, 5.0),
    seed=st.integers(0, 1000),
)
def test_a_guess_1e_4_off_converges_to_the_surface(kind: str, tilt: float, turn: float, radius: float, seed: int) -> None:
    origin = np.array([1.0, -2.0, 3.0])
    frame = _frame(tilt, turn)
    second = {"sphere": 0.0, "cylinder": 0.0, "cone": 0.4, "torus": 3 * radius}[kind]
    points = _points(kind, origin, frame, radius, second, seed)
    size = float(np.max(np.ptp(points, axis=0)))
    off = 1e-4 * size
    axis = frame[0] + [off / size, -off / size, 0.0]
    guess = SurfaceFit(
        kind,
        origin + off,
        axis / np.linalg.norm(axis),
        radius + off,
        major=second + off if kind == "torus" else 0.0,
        angle=second + 1e-4 if kind == "cone" else 0.0,
    )
    fit = fit_surface(points, guess)
    assert fit.deviation <= 1e-12 * size
    assert float(np.max(np.abs(distances(fit, points)))) == fit.deviation
    assert fit.axis @ frame[0] > 0  # the guess's sense kept
    if kind in ("sphere", "cylinder", "torus"):
        assert fit.radius == pytest.approx(radius, rel=1e-11)
    if kind == "torus":
        assert fit.major == pytest.approx(second, rel=1e-11)
    if kind == "cone":
        assert fit.angle == pytest.approx(second, abs=1e-11)


def test_the_algebraic_sphere_is_a_first_guess_of_its_own() -> None:
    points = _points("sphere", np.array([4.0, 5.0, 6.0]), _frame(0.3, 0.2), 2.5, 0.0, 7)
    guess = sphere_guess(points)
    assert guess.radius == pytest.approx(2.5, rel=1e-13) and guess.deviation <= 1e-13 * 5
    assert np.allclose(guess.origin, [4.0, 5.0, 6.0], atol=1e-13)


def test_points_that_are_no_such_surface_keep_their_deviation() -> None:
    """A cylinder fitted to a torus's points: the deviation says it is none (nothing is forced)."""
    points = _points("torus", np.zeros(3), _frame(0.0, 0.0), 1.0, 4.0, 3)
    fit = fit_surface(points, SurfaceFit("cylinder", np.zeros(3), np.array([0.0, 0.0, 1.0]), 4.0))
    assert fit.deviation > 0.1


@pytest.mark.parametrize(
    ("points", "kind", "error", "fragment"),
    [
        (np.zeros((5, 3)), "sphere", ShapeError, "N >= 8"),
        (np.zeros((10, 2)), "sphere", ShapeError, "(N, 3)"),
        (np.full((10, 3), np.nan), "sphere", ParameterRangeError, "finite"),
        (np.zeros((10, 3)), "ellipsoid", ParameterRangeError, "kind must be one of sphere, cylinder, cone, torus"),
    ],
)
def test_bad_input_names_the_parameter(points: Any, kind: str, error: type[Exception], fragment: str) -> None:
    with pytest.raises(error, match=__import__("re").escape(fragment)):
        fit_surface(points, SurfaceFit(kind, np.zeros(3), np.array([0.0, 0.0, 1.0]), 1.0))


def _shaken(name: str, delta: float) -> tuple[Any, float]:
    """The B-spline face of an OpenCascade primitive (NurbsConvert) with every pole moved by ``delta`` x its size."""
    pytest.importorskip("OCP")
    from OCP.BRep import BRep_Tool
    from OCP.BRepBuilderAPI import BRepBuilderAPI_NurbsConvert
    from OCP.BRepPrimAPI import BRepPrimAPI_MakeSphere, BRepPrimAPI_MakeTorus
    from OCP.gp import gp_Ax2, gp_Dir, gp_Pnt

    from rbcad.occ.integrals import face_list

    axis = gp_Ax2(gp_Pnt(1, 2, 3), gp_Dir(0.2, 0.3, 1))
    shape, size = (
        (BRepPrimAPI_MakeTorus(axis, 10, 3).Shape(), 26.0)
        if name == "torus"
        else (BRepPrimAPI_MakeSphere(gp_Pnt(1, 2, 3), 5).Shape(), 10.0)
    )
    surface = BRep_Tool.Surface_s(face_list(BRepBuilderAPI_NurbsConvert(shape, True).Shape())[0]).Copy()
    rng = np.random.default_rng(1)
    for i in range(1, surface.NbUPoles() + 1):
        for j in range(1, surface.NbVPoles() + 1):
            p, d = surface.Pole(i, j), rng.normal(size=3) * delta * size
            surface.SetPole(i, j, gp_Pnt(p.X() + d[0], p.Y() + d[1], p.Z() + d[2]), surface.Weight(i, j))
    return surface, size


@pytest.mark.parametrize("name", ["torus", "sphere"])
def test_trap_surf_to_ana_surf_misses_a_surface_its_best_fit_finds(name: str) -> None:
    """OpenCascade's GeomConvert_SurfToAnaSurf misses a torus and a sphere whose B-spline poles moved by 1e-9 of the
    size (within 2e-9 of it, the tolerance asked); rbcad's fit, from OpenCascade's guess at 1e-4, finds them, and
    the radii within 1e-8 of the shape's (docs/opencascade.md §31)."""
    from OCP.Geom import Geom_SphericalSurface, Geom_ToroidalSurface
    from OCP.GeomConvert import GeomConvert_SurfToAnaSurf

    from rbcad.occ.convert.native_surfaces import analytic_surface

    surface, size = _shaken(name, 1e-9)
    allowed = 2e-9 * size
    assert GeomConvert_SurfToAnaSurf(surface).ConvertToAnalytical(allowed) is None  # the trap
    found = analytic_surface(surface, allowed)
    if name == "torus":
        assert isinstance(found, Geom_ToroidalSurface)
        assert found.MajorRadius() == pytest.approx(10, rel=1e-8) and found.MinorRadius() == pytest.approx(3, rel=1e-8)
    else:
        assert isinstance(found, Geom_SphericalSurface) and found.Radius() == pytest.approx(5, rel=1e-8)
    assert analytic_surface(_shaken(name, 1e-5)[0], allowed) is None  # 1e-5 off: not within 2e-9, nothing is forced
