"""Hypothesis strategies for curves: positive weights, coordinates in [-10, 10]."""

from __future__ import annotations

import numpy as np
from hypothesis import strategies as st

from rbcad import RationalBezier

coordinate = st.floats(-10, 10, allow_nan=False, allow_infinity=False, width=64)
weight = st.floats(0.25, 4.0, allow_nan=False, allow_infinity=False)
#: Dyadic parameters j/1024: products with dyadic split points stay exact in float64.
dyadic = st.integers(0, 1024).map(lambda j: j / 1024)


@st.composite
def beziers(draw, min_degree: int = 1, max_degree: int = 8, dim: int | None = None) -> RationalBezier:
    n = draw(st.integers(min_degree, max_degree))
    d = draw(st.integers(1, 3)) if dim is None else dim
    points = np.array(draw(st.lists(st.lists(coordinate, min_size=d, max_size=d), min_size=n + 1, max_size=n + 1)))
    weights = np.array(draw(st.lists(weight, min_size=n + 1, max_size=n + 1)))
    return RationalBezier(points, weights)


def scale_of(curve: RationalBezier) -> float:
    """The largest |coordinate| of the control points, at least 1."""
    return max(1.0, float(np.max(np.abs(curve.points))))
