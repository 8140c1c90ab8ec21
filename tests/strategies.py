"""Hypothesis strategies for curves: positive weights, coordinates in [-10, 10]."""

from __future__ import annotations

from dataclasses import dataclass

import numpy as np
from hypothesis import strategies as st

from rbcad import RationalBezier

coordinate = st.floats(-10, 10, allow_nan=False, allow_infinity=False, width=64)
weight = st.floats(0.25, 4.0, allow_nan=False, allow_infinity=False)
#: Dyadic parameters j/1024: products with dyadic split points stay exact in float64.
dyadic = st.integers(0, 1024).map(lambda j: j / 1024)


@st.composite
def beziers(draw: st.DrawFn, min_degree: int = 1, max_degree: int = 8, dim: int | None = None) -> RationalBezier:
    n = draw(st.integers(min_degree, max_degree))
    d = draw(st.integers(1, 3)) if dim is None else dim
    points = np.array(draw(st.lists(st.lists(coordinate, min_size=d, max_size=d), min_size=n + 1, max_size=n + 1)))
    weights = np.array(draw(st.lists(weight, min_size=n + 1, max_size=n + 1)))
    return RationalBezier(points, weights)


def scale_of(curve: RationalBezier) -> float:
    """The largest |coordinate| of the control points, at least 1."""
    return max(1.0, float(np.max(np.abs(curve.points))))


#: (offset, length) of the knot vectors drawn by :func:`noisy_knots`: unit, a file's 4*pi, offset, far from 0, tiny.
KNOT_RANGES = [(0.0, 1.0), (0.0, 4 * np.pi), (-500.0, 1000.0), (1e4, 1.0), (0.0, 1e-3)]


@dataclass(frozen=True)
class NoisyKnots:
    """A clean float knot vector and the same vector as a file may hold it.

    ``clean`` lies on the grid ``offset + length * j / 64`` (so distinct knots are at least
    ``length / 64`` apart); ``noisy`` adds ``k * spacing(scale)`` to every knot with an
    independent ``|k| <= noise_ulps``, so copies of one knot differ and come out of order.
    ``noise`` is the largest ``|noisy - clean|``, ``shortest`` the shortest non-empty span of
    ``clean`` (over the whole vector).
    """

    degree: int
    clean: np.ndarray
    noisy: np.ndarray
    noise: float
    shortest: float


@st.composite
def noisy_knots(
    draw: st.DrawFn, min_degree: int = 1, max_degree: int = 25, noise_ulps: int = 64, clamped: bool | None = None
) -> NoisyKnots:
    """A valid clamped or unclamped (``clamped=None``: either) knot vector of degree ``min_degree..max_degree`` with rounding noise."""
    p = draw(st.integers(min_degree, max_degree))
    offset, length = draw(st.sampled_from(KNOT_RANGES))
    values: list[float] = list(draw(st.lists(st.integers(0, 64), min_size=2, max_size=8, unique=True).map(sorted)))
    if clamped is None:
        clamped = draw(st.booleans())
    ends = (p + 1, p + 1) if clamped else (draw(st.integers(1, p + 1)), draw(st.integers(1, p + 1)))
    inner = [draw(st.integers(1, p)) for _ in values[1:-1]]
    mults = [ends[0], *inner, ends[1]]
    while sum(mults) < 2 * p + 2 or not _has_domain(mults, p):  # too few knots for N >= p + 1 rows: clamp the ends
        mults[0], mults[-1] = p + 1, p + 1
        if sum(mults) < 2 * p + 2:
            mults[1:-1] = [p] * (len(mults) - 2)
            if sum(mults) < 2 * p + 2:
                values.insert(1, (values[0] + values[1]) / 2)
                mults.insert(1, 1)
    clean = np.array([offset + length * v / 64 for v, m in zip(values, mults) for _ in range(m)])
    scale = max(float(np.max(np.abs(clean))), float(clean[-1] - clean[0]))
    k = draw(st.integers(0, noise_ulps))
    steps = np.array(draw(st.lists(st.integers(-k, k), min_size=clean.shape[0], max_size=clean.shape[0])))
    noisy = clean + steps * np.spacing(scale)
    spans = np.diff(np.unique(clean))
    return NoisyKnots(p, clean, noisy, float(np.max(np.abs(noisy - clean))), float(spans.min()))


def _has_domain(mults: list[int], p: int) -> bool:
    """True when knots[p] < knots[N] for the knot vector with these multiplicities (N = len - p - 1)."""
    flat = [i for i, m in enumerate(mults) for _ in range(m)]
    n = len(flat) - p - 1
    return n >= p + 1 and flat[p] < flat[n]


@st.composite
def rows_for(draw: st.DrawFn, count: int, dim: int | None = None) -> np.ndarray:
    """``count`` homogeneous rows ``(w b, w)``: coordinates in [-10, 10], weights in [0.25, 4]."""
    d = draw(st.integers(2, 3)) if dim is None else dim
    points = np.array(draw(st.lists(st.lists(coordinate, min_size=d, max_size=d), min_size=count, max_size=count)))
    weights = np.array(draw(st.lists(weight, min_size=count, max_size=count)))
    return np.c_[points * weights[:, None], weights]


#: Two cylinders whose circles cross (tests/test_crossings.py, tests/test_twins.py): an operation, a degree from 6
#: (the measurable representation's floor), radii 1..20, the centres' distance as a fraction of the crossing range
#: (kept 10 % from either end: the crossing angle's sine above ~0.1) and a height.
crossing_cylinders = {
    "operation": st.sampled_from(["common", "cut", "fuse"]),
    "degree": st.integers(6, 12),
    "radii": st.tuples(st.floats(1.0, 20.0), st.floats(1.0, 20.0)),
    "gap_fraction": st.floats(0.1, 0.9),
    "height": st.floats(1.0, 30.0),
}


def crossing_gap_and_volume(operation: str, radii: tuple[float, float], gap_fraction: float, height: float) -> tuple[float, float]:
    """The centres' distance of two crossing cylinders (:data:`crossing_cylinders`) and the closed-form volume of their
    union (``fuse``), difference (``cut``) or intersection (``common``): the lens of two discs of radii r, s whose
    centres are d apart is r^2 acos((d^2 + r^2 - s^2) / 2dr) + s^2 acos((d^2 + s^2 - r^2) / 2ds) - sqrt(...)/2."""
    import math

    r, s = radii
    gap = abs(r - s) + gap_fraction * (r + s - abs(r - s))
    lens = r * r * math.acos((gap * gap + r * r - s * s) / (2 * gap * r)) + s * s * math.acos((gap * gap + s * s - r * r) / (2 * gap * s))
    lens -= 0.5 * math.sqrt((-gap + r + s) * (gap + r - s) * (gap - r + s) * (gap + r + s))
    volume = {"fuse": math.pi * (r * r + s * s) - lens, "cut": math.pi * r * r - lens, "common": lens}[operation]
    return gap, height * volume
