"""The isogeometric worked example (examples/iga_poisson.py) and rbcad.interop.nutils, solved by nutils itself.

Tolerances: the exact patch's arcs lie on the circles to rounding (a few ulps of radius 2); nutils' map is
rbcad's own surface evaluated by other arithmetic (Bernstein products), equal to ~10 ulps of the coordinates.
Convergence rates are slopes of log error over three refinements: optimal (p + 1 in L2, p in H1) within 0.15.
"""

from __future__ import annotations

import sys
from pathlib import Path

import numpy as np
import pytest

nutils = pytest.importorskip("nutils", reason="nutils is in the [iga] extra (scripts/test installs it)")

EXAMPLES = Path(__file__).resolve().parent.parent / "examples"
sys.path.insert(0, str(EXAMPLES))

import iga_poisson

from rbcad.errors import ParameterRangeError, ShapeError
from rbcad.interop.nutils import nurbs_basis, nutils_geometry
from rbcad.kernel.surface import RationalBezierSurface


@pytest.mark.parametrize("degree", [2, 3, 4, 5, 8])
def test_exact_patch_lies_on_the_circles(degree: int) -> None:
    deviation = iga_poisson.radial_deviation(iga_poisson.quarter_annulus(degree))
    assert deviation <= 8 * np.spacing(2.0), deviation  # rounding only: the arcs are exact


@pytest.mark.parametrize("degree", [2, 5])
def test_polynomial_patch_is_off_the_circles(degree: int) -> None:
    assert iga_poisson.radial_deviation(iga_poisson.quarter_annulus(degree, rational=False)) > 1e-6


@pytest.mark.parametrize("degree", [2, 3, 5])
def test_nutils_map_is_rbcads_surface(degree: int) -> None:
    from nutils import mesh

    surface = iga_poisson.quarter_annulus(degree)
    topology, reference = mesh.rectilinear([np.linspace(0.0, 1.0, 4)] * 2)
    x, weight = nutils_geometry(surface, reference)
    sample = topology.sample("bezier", 4)
    uv, points, w = sample.eval([reference, x, weight])
    ours = np.array([surface(np.array([a]), np.array([b]))[0, 0, :2] for a, b in uv])
    assert np.max(np.abs(points - ours)) <= 16 * np.spacing(2.0)
    assert np.all(w > 0)
    # isoparametric: the NURBS basis spans the geometry's own functions, so x is reproduced by least squares
    values = sample.eval(nurbs_basis(topology, degree, weight))
    values = values.toarray() if hasattr(values, "toarray") else np.asarray(values)
    assert values.shape[1] == (3 + degree) ** 2
    coefficients = np.linalg.lstsq(values, points, rcond=None)[0]
    assert np.max(np.abs(values @ coefficients - points)) <= 1e-12


@pytest.mark.slow
def test_exact_geometry_converges_optimally_and_polynomial_stalls() -> None:
    rows = iga_poisson.study(degrees=(2, 3), elements=(4, 8, 16))
    l2, h1 = iga_poisson.rates(rows, "l2"), iga_poisson.rates(rows, "h1")
    for p in (2, 3):
        assert l2[(p, "exact")] >= p + 1 - 0.15, l2
        assert h1[(p, "exact")] >= p - 0.15, h1
        assert abs(l2[(p, "polynomial")]) < 0.3 and abs(h1[(p, "polynomial")]) < 0.5  # stalled
        finest = {r["geometry"]: r for r in rows if r["degree"] == p and r["elements"] == 16}
        assert finest["polynomial"]["l2"] > 100 * finest["exact"]["l2"]


def test_nutils_geometry_bad_input() -> None:
    from nutils import mesh

    _, reference = mesh.rectilinear([np.linspace(0.0, 1.0, 2)] * 2)
    surface = iga_poisson.quarter_annulus(2)
    with pytest.raises(ShapeError, match="RationalBezierSurface"):
        nutils_geometry("annulus", reference)  # type: ignore[arg-type]  # not a surface, on purpose: the error is the test
    with pytest.raises(ParameterRangeError, match="dims must be 2 or 3, got 4"):
        nutils_geometry(surface, reference, dims=4)
    rows = np.array(surface.homogeneous, dtype=float)
    rows[0, 1] *= -1
    with pytest.raises(ParameterRangeError, match="weight"):
        nutils_geometry(RationalBezierSurface(rows), reference)
    lifted = np.array(surface.homogeneous, dtype=float)
    lifted[..., 2] = 1.0
    with pytest.raises(ShapeError, match="z = 0"):
        nutils_geometry(RationalBezierSurface(lifted), reference)
    with pytest.raises(ParameterRangeError, match="degree must be an integer >= 1, got 0"):
        nurbs_basis(None, 0, 1.0)
