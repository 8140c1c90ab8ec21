"""Knot vectors as real files write them: copies of a knot equal only up to rounding, out of order,
periodic curves re-read from closed clamped ones (issue 12, item 7).

The tolerance of every comparison with the noise-free curve, and why:

* moving a knot by ``delta`` changes the B-spline basis by at most ``sum_i |dN_i| <= 2 p delta / h``
  (``h`` the shortest non-empty knot span: each of the ``p`` Cox-de Boor levels mixes neighbours
  with weights ``(u - t_i) / (t_{i+k} - t_i)``, each moved by at most ``delta / h``, twice);
* for the rational curve ``C = sum N_i w_i P_i / sum N_i w_i`` that moves ``C`` by at most
  ``sum |dN_i| w_i |P_i - C| / W <= 2 (w_max / w_min) max|P| sum |dN_i|``;
* both curves are evaluated in float64 with an error of a few ulps per degree
  (``32 (p + 2)`` ulps of ``max |row|`` in ``tests/test_bspline.py``), times the weight ratio
  for the division by ``W``: 64 (p + 2) W ulps of ``max|P|``.

So ``|C_noisy - C_clean| <= 4 p (delta / h) W max|P| + 64 (p + 2) W ulp(max|P|)`` with
``W = w_max / w_min`` (``delta <= 64`` ulps of the knot scale, ``h >= 1/64`` of it in these draws).
Without the merging, the same noisy vectors are refused (not non-decreasing) or give a clamped
form and Bézier pieces that are off by O(1) (spurious spans between copies of one knot).
"""

from __future__ import annotations

from fractions import Fraction

import numpy as np
import pytest
from hypothesis import given
from hypothesis import strategies as st

from rbcad import KnotVectorError, RationalBSpline
from rbcad._hazmat import bspline as hazmat
from tests.strategies import NoisyKnots, noisy_knots, rows_for

EPS = float(np.finfo(float).eps)


def bound(spline: RationalBSpline, delta: float, shortest: float) -> float:
    """The tolerance of the module docstring for ``spline`` (the noise-free one) and knots moved by ``delta``."""
    w = np.abs(spline.weights)
    ratio = float(w.max() / w.min())
    size = max(1.0, float(np.max(np.abs(spline.points))))
    p = spline.degree
    return 4 * p * (delta / (shortest - 2 * delta)) * ratio * size + 64 * (p + 2) * ratio * float(np.spacing(size))


def common_grid(a: RationalBSpline, b: RationalBSpline, count: int = 301) -> np.ndarray:
    """Parameters in both domains (they differ by the noise at the ends)."""
    lo = max(float(a.domain[0]), float(b.domain[0]))
    hi = min(float(a.domain[1]), float(b.domain[1]))
    return np.linspace(lo, hi, count)


def distinct(knots: np.ndarray) -> tuple[list[float], list[int]]:
    return hazmat.distinct(np.asarray(knots, dtype=float))


#: A knot vector with rounding noise and the spline on its clean and on its noisy knots.
NoisySplines = tuple[NoisyKnots, RationalBSpline, RationalBSpline]


@st.composite
def noisy_splines(draw: st.DrawFn, max_degree: int = 25) -> tuple[NoisyKnots, RationalBSpline, RationalBSpline]:
    knots = draw(noisy_knots(max_degree=max_degree))
    rows = draw(rows_for(knots.clean.shape[0] - knots.degree - 1))
    clean = RationalBSpline(knots.degree, rows, knots.clean)
    noisy = RationalBSpline(knots.degree, rows, knots.noisy)
    return knots, clean, noisy


@given(noisy_splines())
def test_noisy_knots_are_merged_into_the_noise_free_knot_vector(case: NoisySplines) -> None:
    knots, clean, noisy = case
    assert distinct(noisy.knots)[1] == distinct(clean.knots)[1]  # the same multiplicities
    assert np.max(np.abs(noisy.knots - clean.knots)) <= knots.noise  # each group takes one of its own values
    assert np.all(np.diff(noisy.knots) >= 0)
    u = common_grid(clean, noisy)
    assert np.max(np.abs(noisy(u) - clean(u))) <= bound(clean, knots.noise, knots.shortest)


@given(noisy_splines())
def test_clamped_form_and_bezier_pieces_of_noisy_knots(case: NoisySplines) -> None:
    knots, clean, noisy = case
    tol = bound(clean, knots.noise, knots.shortest)
    clamped = noisy.clamped()
    assert clamped.is_clamped and clamped.homogeneous.shape == clean.clamped().homogeneous.shape
    u = common_grid(clean, clamped)
    assert np.max(np.abs(clamped(u) - clean(u))) <= tol
    pieces, intervals = noisy.beziers(), noisy.bezier_intervals()
    assert len(pieces) == len(clean.beziers())
    assert np.max(np.abs(np.array(intervals, dtype=float) - np.array(clean.bezier_intervals(), dtype=float))) <= knots.noise
    local = np.linspace(0, 1, 17)
    for piece, (a, b) in zip(pieces, intervals):
        # A piece is the curve on its span: the float evaluation bound above without knot motion, plus
        # the rounding of the parameter a + (b - a) t itself (an ulp of |u|, times the speed).
        u = a + (b - a) * local
        speed = float(np.max(np.linalg.norm(noisy.derivative(u), axis=1)))
        slack = 2 * speed * float(np.spacing(max(abs(a), abs(b))))
        assert np.max(np.abs(piece(local) - noisy(u))) <= bound(clean, 0.0, knots.shortest) + slack


@given(noisy_splines(), st.data())
def test_knot_insertion_on_noisy_knots(case: NoisySplines, data: st.DataObject) -> None:
    knots, clean, noisy = case
    tol = bound(clean, knots.noise, knots.shortest)
    values, counts = distinct(clean.knots)
    lo, hi = (float(v) for v in clean.domain)
    inside = [(v, c) for v, c in zip(values, counts) if lo < v < hi]
    # a new knot halfway along a span
    spans = [(a, b) for a, b in zip(values[:-1], values[1:]) if lo <= a and b <= hi]
    a, b = data.draw(st.sampled_from(spans))
    u = (a + b) / 2
    times = data.draw(st.integers(1, noisy.degree))
    inserted = noisy.insert_knot(u, times)
    assert inserted.homogeneous.shape[0] == noisy.homogeneous.shape[0] + times
    grid = common_grid(clean, inserted)
    assert np.max(np.abs(inserted(grid) - clean(grid))) <= tol
    # an existing knot given with rounding noise is that knot (no span shorter than rounding)
    room = [(v, c) for v, c in inside if c < noisy.degree]
    if room:
        v, _ = data.draw(st.sampled_from(room))
        noisy_value = v + data.draw(st.integers(-64, 64)) * float(np.spacing(max(abs(lo), abs(hi), hi - lo)))
        again = noisy.insert_knot(noisy_value)
        assert distinct(again.knots)[1] == distinct(clean.insert_knot(v).knots)[1]
        assert np.max(np.abs(again(grid) - clean(grid))) <= tol


def occ_periodic(p: int, rows: np.ndarray, knots: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """What ``Geom_BSplineCurve::SetPeriodic`` makes of a closed clamped curve, as ``from_geom`` reads it.

    The end multiplicities become ``p`` (seam), the last pole (equal to the first) is dropped, and
    one period of flat knots is ``[u_p, interior knots..., u_N (p times)]``.
    """
    n = rows.shape[0]
    flat = np.r_[knots[p], knots[p + 1 : n], knots[n : n + p]]  # the seam's p copies as they were (noise and all)
    return rows[:-1], flat


@st.composite
def closed_clamped(draw: st.DrawFn, max_degree: int = 25) -> tuple[NoisyKnots, RationalBSpline]:
    knots = draw(noisy_knots(max_degree=max_degree, clamped=True).filter(lambda k: k.clean.shape[0] - 2 * k.degree - 2 >= max(k.degree, 2)))
    p = knots.degree
    rows = draw(rows_for(knots.clean.shape[0] - p - 1))
    rows[-1] = rows[0]
    return knots, RationalBSpline(p, rows, knots.clean)


@given(closed_clamped())
def test_periodic_curves_re_read_from_closed_clamped_ones(case: tuple[NoisyKnots, RationalBSpline]) -> None:
    knots, closed = case
    p = closed.degree
    assert closed.is_clamped and closed.is_closed()
    rows, flat = occ_periodic(p, closed.homogeneous, knots.clean)
    _, noisy_flat = occ_periodic(p, closed.homogeneous, knots.noisy)
    tol = bound(closed, knots.noise, knots.shortest)
    for period in (flat, noisy_flat):
        periodic = RationalBSpline.periodic(p, rows, period)
        u = common_grid(closed, periodic)
        assert np.max(np.abs(periodic(u) - closed(u))) <= tol
        clamped = periodic.clamped()
        assert clamped.homogeneous.shape == closed.homogeneous.shape
        assert np.max(np.abs(clamped(u) - closed(u))) <= tol
        assert len(periodic.beziers()) == len(closed.beziers())
        # every copy of the seam in the extension is one number, at both ends of the domain
        for end in periodic.domain:
            near = np.abs(periodic.knots - end) <= 1e-9 * max(1.0, abs(float(end)))
            assert np.all(periodic.knots[near] == end)


def degree_13_closed_curve() -> tuple[RationalBSpline, np.ndarray]:
    """The shape of the issue's curve: closed, rational, degree 13, 26 poles, period 4*pi."""
    p, n = 13, 26
    rng = np.random.default_rng(12)
    interior = np.sort(rng.uniform(0, 4 * np.pi, n - p - 1))
    knots = np.r_[[0.0] * (p + 1), interior, [4 * np.pi] * (p + 1)]
    angles = np.linspace(0, 2 * np.pi, n)
    w = rng.uniform(0.5, 2, n)
    w[-1] = w[0]
    rows = np.c_[np.cos(angles) * w, np.sin(angles) * w, np.zeros(n), w]
    return RationalBSpline(p, rows, knots), knots


def test_the_degree_13_curve_of_the_issue() -> None:
    """A noisy zero as the first knot: the extension's seam copies were 4*pi - (4*pi - 8.09e-15) = 8.88e-15
    (rounding), then 8.09e-15: not monotone, and the clamped form and pieces came out wrong (off by 1.07)."""
    closed, knots = degree_13_closed_curve()
    tol = bound(closed, 8.88e-15, float(np.diff(np.unique(knots)).min()))  # the knots moved by the noise
    rows, flat = occ_periodic(13, closed.homogeneous, knots)
    flat[0] = 8.09e-15
    periodic = RationalBSpline.periodic(13, rows, flat)
    assert np.all(np.diff(periodic.knots) >= 0)
    clamped = periodic.clamped()
    assert clamped.homogeneous.shape == (26, 4)
    u = np.linspace(1e-14, 4 * np.pi, 2001)
    assert np.max(np.abs(clamped(u) - closed(u))) <= tol
    assert np.max(np.abs(periodic(u) - closed(u))) <= tol
    assert len(periodic.beziers()) == 13
    # and with the seam's copies out of order
    out_of_order = flat.copy()
    out_of_order[-13:] += np.array([2, -1, 0, 3, -2, 1, 0, 0, -1, 2, 1, -3, 0]) * np.spacing(4 * np.pi)
    again = RationalBSpline.periodic(13, rows, out_of_order)
    assert again.clamped().homogeneous.shape == (26, 4)
    assert np.max(np.abs(again.clamped()(u) - closed(u))) <= tol


def test_the_degree_13_curve_read_back_from_opencascade() -> None:
    """OpenCascade's SetPeriodic on the closed clamped curve, with a noisy first knot, read by from_geom."""
    pytest.importorskip("OCP")
    from OCP.Geom import Geom_BSplineCurve

    from rbcad.occ._compat import Array1OfInteger, Array1OfPnt, Array1OfReal
    from rbcad.occ.curves import from_geom, to_geom

    closed, _ = degree_13_closed_curve()
    geom = to_geom(closed, periodic=False, representation="as-built")
    geom.SetPeriodic()
    assert geom.IsPeriodic() and geom.NbPoles() == 25
    values = [geom.Knot(i) for i in range(1, geom.NbKnots() + 1)]
    values[0] = 8.09e-15
    knots, mults = Array1OfReal(1, len(values)), Array1OfInteger(1, len(values))
    for i, v in enumerate(values):
        knots.SetValue(i + 1, v)
        mults.SetValue(i + 1, geom.Multiplicity(i + 1))
    poles, weights = Array1OfPnt(1, 25), Array1OfReal(1, 25)
    for i in range(1, 26):
        poles.SetValue(i, geom.Pole(i))
        weights.SetValue(i, geom.Weight(i))
    noisy = Geom_BSplineCurve(poles, weights, knots, mults, 13, True)
    tol = bound(closed, 8.09e-15, float(np.diff(values).min()))
    for g in (geom, noisy):
        spline = from_geom(g)
        assert spline.is_periodic and spline.clamped().homogeneous.shape == (26, 4)
        u = np.linspace(1e-14, 4 * np.pi, 2001)
        assert np.max(np.abs(spline.clamped()(u) - closed(u))) <= tol
        assert np.max(np.abs(spline(u) - closed(u))) <= tol


def test_knots_out_of_order_beyond_the_tolerance_are_refused() -> None:
    rows = np.c_[np.eye(4)[:, :2], np.ones(4)]
    tol = hazmat.knot_tolerance(np.array([0.0, 1.0]))
    end = RationalBSpline(1, rows[:3], [0, 0, 0.5, 1, 1 - tol / 2])  # within the tolerance: the clamped end
    assert end.is_clamped and list(end.knots) == [0, 0, 0.5, 1, 1]
    with pytest.raises(
        KnotVectorError, match=r"knots must be non-decreasing up to the rounding tolerance 1\.1\de-13, but knots\[3\] = 0\.4"
    ):
        RationalBSpline(1, rows, [0, 0, 0.5, 0.4, 1, 1])
    with pytest.raises(KnotVectorError, match=r"knots\[2\] = 0\.49999999999 lies 1e-11 below"):
        RationalBSpline(1, rows, [0, 0.5, 0.49999999999, 0.6, 1, 1])
    with pytest.raises(KnotVectorError, match="non-decreasing up to the rounding tolerance"):
        RationalBSpline.periodic(1, rows, [0, 0.5, 0.25, 0.75, 1])


@given(noisy_knots(max_degree=25), st.integers(1, 1000))
def test_a_decrease_beyond_the_tolerance_is_an_rbcad_error(knots: NoisyKnots, millions: int) -> None:
    """Move one knot below its predecessor by more than the tolerance: refused, never a numpy error."""
    p = knots.degree
    vector = knots.noisy.copy()
    i = int(np.argmax(np.diff(knots.clean) > 0)) + 1  # the first knot of the second group
    vector[i] = vector[i - 1] - 2 * hazmat.knot_tolerance(vector) * millions
    rows = np.c_[np.arange(vector.shape[0] - p - 1.0), np.ones(vector.shape[0] - p - 1)]
    with pytest.raises(KnotVectorError, match=rf"knots\[{i}\] = .* lies .* below the knot before it"):
        RationalBSpline(p, rows, vector)


def test_merging_that_overfills_a_knot_is_an_rbcad_error() -> None:
    rows = np.c_[np.arange(6.0), np.ones(6)]
    # an interior knot 0.5 twice and 0.5 + 1e-16 once: a triple knot, too many for degree 2
    with pytest.raises(KnotVectorError, match="multiplicity 3"):
        RationalBSpline(2, rows, [0, 0, 0, 0.5, 0.5, 0.5 + 1e-16, 1, 1, 1])
    with pytest.raises(KnotVectorError, match="seam knot 0.0 .* has multiplicity 3"):  # a periodic seam that merging makes too high
        RationalBSpline.periodic(2, rows[:4], [0, 1e-17, 0.5, 1, 1])


def test_a_span_shorter_than_rounding_at_a_clamped_end_is_dropped() -> None:
    """[0, 0, 0, 0, 1e-16, ...]: merged, the end has multiplicity 5 > p + 1; row 0, whose basis function
    lives on [0, 1e-16] only, is dropped with the extra knot.  The exact-knot spline keeps the 1e-16 span."""
    rng = np.random.default_rng(1)
    rows = np.c_[rng.normal(size=(6, 2)), rng.uniform(0.5, 2, 6)]
    noisy = RationalBSpline(3, rows, [0, 0, 0, 0, 1e-16, 0.5, 1, 1, 1, 1])
    assert np.array_equal(noisy.homogeneous, rows[1:]) and list(noisy.knots) == [0, 0, 0, 0, 0.5, 1, 1, 1, 1]
    exact = RationalBSpline(3, rows, [0, 0, 0, 0, Fraction(1e-16), Fraction(1, 2), 1, 1, 1, 1])
    assert exact.homogeneous.shape[0] == 6
    u = np.linspace(1e-15, 1, 101)
    assert np.max(np.abs(noisy(u) - exact(u))) <= 1e-14


def test_exact_knots_are_never_merged() -> None:
    tiny = Fraction(1, 10**30)
    rows = [[Fraction(0), Fraction(1)], [Fraction(1), Fraction(1)], [Fraction(2), Fraction(1)]]
    spline = RationalBSpline(1, rows, [0, 0, tiny, 1, 1])
    assert spline.knots[2] == tiny and spline.is_exact
    assert spline.insert_knot(2 * tiny).knots[3] == 2 * tiny
    with pytest.raises(KnotVectorError, match="non-decreasing"):
        RationalBSpline(1, rows, [0, tiny, 0, 1, 1])
    assert hazmat.knot_tolerance(np.array([Fraction(0), Fraction(1)], dtype=object)) == 0.0


def test_merge_knots_keeps_the_first_value_of_each_group_and_is_idempotent() -> None:
    t = 4 * np.pi
    knots = np.array([0.0, 8.88e-15, 8.09e-15, 1.0, 1.0 + 3e-15, 1.0 - 2e-15, t - 1e-14, t, t + 2e-15])
    tol = hazmat.knot_tolerance(knots)
    merged = hazmat.merge_knots(knots, tol)
    assert merged.tolist() == [0.0, 0.0, 0.0, 1.0, 1.0, 1.0, t - 1e-14, t - 1e-14, t - 1e-14]
    assert np.array_equal(hazmat.merge_knots(merged, tol), merged)
    clean = np.array([0.0, 0.0, 0.25, 0.5, 1.0, 1.0])
    assert np.array_equal(hazmat.merge_knots(clean, hazmat.knot_tolerance(clean)), clean)


def test_periodic_extension_writes_every_seam_copy_as_one_number() -> None:
    """flat[0] = 0.1: (0.1 + T) - T is not 0.1 in float; the extension never computes it that way."""
    flat = np.array([0.1, 0.3, 0.7, 0.7, 0.7])
    ext = hazmat.periodic_extension(flat, 3, periods=3)
    period = flat[-1] - flat[0]
    for k in range(4):
        copies = ext[np.abs(ext - (0.1 + k * period)) < 1e-12]
        assert copies.size >= 3 and np.unique(copies).size == 1
    rows = np.c_[np.cos([0, 1.5, 3, 4.5]), np.sin([0, 1.5, 3, 4.5]), np.ones(4)]
    spline = RationalBSpline.periodic(3, rows, flat)
    u = np.linspace(0.1, 0.7, 61)
    assert np.max(np.abs(spline.clamped()(u) - spline(u))) <= 1e-14
    assert np.max(np.abs(spline.insert_knot(0.2)(u) - spline(u))) <= 1e-14


def test_a_knot_algorithm_failure_is_a_per_curve_rbcad_error(monkeypatch: pytest.MonkeyPatch) -> None:
    """Should a knot vector still defeat an algorithm, the caller gets a KnotVectorError naming the spline, never numpy's
    ValueError (what the issue saw: 'could not broadcast input array from shape (14,4) into shape (26,4)')."""
    closed, _ = degree_13_closed_curve()
    rng = np.random.default_rng(13)
    periodic = RationalBSpline.periodic(13, np.c_[rng.normal(size=(26, 3)), rng.uniform(0.5, 2, 26)], np.arange(27.0))

    def broken(*args: object, **kwargs: object) -> None:
        raise ValueError("could not broadcast input array from shape (14,4) into shape (26,4)")

    monkeypatch.setattr(hazmat, "insert_knot", broken)
    with pytest.raises(
        KnotVectorError, match=r"clamped\(\) failed on this degree-13 spline with 39 rows .* ValueError: could not broadcast"
    ):
        periodic.clamped()
    with pytest.raises(KnotVectorError, match=r"insert_knot\(1.5, 1\) failed"):
        periodic.insert_knot(1.5)
    monkeypatch.setattr(hazmat, "decompose", broken)
    with pytest.raises(KnotVectorError, match=r"beziers\(\) failed"):
        closed.beziers()
