"""Surfaces of revolution as exact tensor products: evaluation and implicit certificates."""

from __future__ import annotations

from fractions import Fraction

import numpy as np
import pytest

from rbcad import RationalBezier, RationalBSpline, ShapeError, circles
from rbcad.kernel.surface import RationalBezierSurface, implicit_certificate, revolve

GRID = np.linspace(0, 1, 41)


def _span(curve: RationalBezier | RationalBSpline) -> RationalBezier:
    """A full circle of degree 4 or more, which is one Bézier span (``circles.circle`` is typed for every degree)."""
    assert isinstance(curve, RationalBezier)
    return curve


def test_sphere_cylinder_cone_torus_lie_on_their_surfaces() -> None:
    circle = _span(circles.circle(5))
    sphere = revolve(circles.arc(np.pi, 3).scale(2.0), circle)
    assert sphere.degrees == (3, 5) and sphere.weights.min() > 0
    assert np.max(np.abs(np.linalg.norm(sphere(GRID, GRID), axis=2) - 2)) <= 8e-15
    cylinder = revolve(RationalBezier([[3, 0], [3, 5]]), circle)
    p = cylinder(GRID, GRID)
    assert np.max(np.abs(np.hypot(p[..., 0], p[..., 1]) - 3)) <= 1e-14
    torus = revolve(_span(circles.circle(6, radius=1.5, center=(5, 0))), circle)
    q = torus(GRID, GRID)
    assert np.max(np.abs(np.hypot(np.hypot(q[..., 0], q[..., 1]) - 5, q[..., 2]) - 1.5)) <= 2e-14
    for surface, kind, size in [
        (sphere, "sphere", {"radius": 2.0}),
        (cylinder, "cylinder", {"radius": 3.0}),
        (revolve(RationalBezier([[3, 0], [1, 4]]), circle), "cone", {"radius1": 3.0, "radius2": 1.0, "height": 4.0}),
        (torus, "torus", {"major_radius": 5.0, "minor_radius": 1.5}),
    ]:
        coefficients = implicit_certificate(surface, kind, **size)
        scale = max(1.0, *size.values()) ** (4 if kind == "torus" else 2)
        assert np.max(np.abs(coefficients)) <= 1e-13 * scale, kind
    wrong = implicit_certificate(sphere, "sphere", radius=2.001)
    assert np.max(np.abs(wrong)) > 1e-3


def test_exact_surfaces_have_exactly_zero_certificates() -> None:
    sphere = revolve(circles.cubic_semicircle(exact=True), _span(circles.circle(5, exact=True)))
    assert sphere.is_exact and all(v == 0 for v in implicit_certificate(sphere, "sphere", radius=1).ravel())
    torus = revolve(
        _span(circles.circle(5, radius=Fraction(1, 2), center=(Fraction(2), 0), exact=True)), _span(circles.circle(5, exact=True))
    )
    assert all(v == 0 for v in implicit_certificate(torus, "torus", major_radius=2, minor_radius=Fraction(1, 2)).ravel())


def test_bad_surfaces() -> None:
    with pytest.raises(ShapeError, match="shape \\(n\\+1, m\\+1, 4\\)"):
        RationalBezierSurface(np.zeros((2, 2, 3)))
    with pytest.raises(ShapeError, match="2-D curves"):
        revolve(_span(circles.circle(6)).place(), _span(circles.circle(6)))
    with pytest.raises(Exception, match="kind must be"):
        implicit_certificate(revolve(RationalBezier([[1, 0], [1, 1]]), _span(circles.circle(5))), "ellipsoid")


def test_certificate_sizes_are_checked() -> None:
    from rbcad import ParameterRangeError

    surface = revolve(RationalBezier([[1, 0], [1, 1]]), _span(circles.circle(5)))
    with pytest.raises(ParameterRangeError, match="takes the sizes radius; missing \\['radius'\\]"):
        implicit_certificate(surface, "cylinder")
    with pytest.raises(ParameterRangeError, match="unknown \\['r'\\]"):
        implicit_certificate(surface, "sphere", radius=1, r=2)
