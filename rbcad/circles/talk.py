r"""Exact circles and circular arcs as rational Bézier curves and B-splines.

Every construction of the talk *Krožnica v racionalni Bezierjevi obliki*
(Kišek & Kralj, 2019), with the slides' errors corrected (see
``docs/maths.md`` in the rbcad source), plus circles and arcs of any degree.

Each function returns a curve on the unit circle centred at the origin unless
``radius=`` and ``center=`` are given; angles are in radians.  A construction
is *exact* (rows of sympy numbers, see :mod:`rbcad.analysis.certificate`) when
``exact=True`` or when a shape parameter is a Fraction or a sympy number, for
example ``quadratic_arc(sympy.pi / 2)``; otherwise its rows are float64.

Pictures (unit circle, control polygons)::

    quadratic_arc(pi/2)         quartic_circle()            cubic_semicircle()
        P1                      P1 = (0, 1, 0): a           P2 ---- P3
       /  \                     direction (weight 0)             )
     P0    P2                                               P0 ---- P1
"""

from __future__ import annotations

import math
from fractions import Fraction
from typing import Any

import numpy as np

from rbcad._validate import finite_float, integer, positive_number, shown
from rbcad.circles._common import EPS, as_rows_in, check_positive, checked_angle, simplified_rows, sized
from rbcad.circles._math import Math, wants_exact
from rbcad.errors import ParameterRangeError
from rbcad.kernel.bezier import RationalBezier
from rbcad.kernel.bspline import RationalBSpline

__all__ = [
    "quadratic_arc",
    "quadratic_circle",
    "quartic_circle",
    "quintic_circle",
    "cubic_arc",
    "cubic_semicircle",
    "cubic_semicircle_from_tangent",
]


# --------------------------------------------------------------- quadratics
def quadratic_arc(sweep: Any, *, radius: Any = 1, center: Any = (0, 0), exact: bool = False) -> RationalBezier:
    r"""The quadratic arc of angle ``sweep``, symmetric about the +x axis.

    With :math:`\varphi` = sweep / 2:

    .. math:: \tilde P_0 = (\cos\varphi, -\sin\varphi, 1),\quad
              \tilde P_1 = (1, 0, \cos\varphi),\quad
              \tilde P_2 = (\cos\varphi, \sin\varphi, 1),

    i.e. :math:`P_1 = (1/\cos\varphi, 0)` with weight :math:`\cos\varphi`.

    Parameters
    ----------
    sweep : float
        ``0 < sweep < pi`` (the middle weight :math:`\cos\varphi` is positive).
    """
    m = Math(wants_exact(exact, sweep))
    phi = checked_angle("sweep", sweep, 0.0, float(np.pi), m) / 2
    c, s = m.cos(phi), m.sin(phi)
    if not m.exact and c <= 8 * EPS:
        raise ParameterRangeError(f"sweep must lie in (0, pi) radians, got {shown(sweep)} (cos(sweep/2) rounds to 0)")
    rows = [[c, -s, 1], [1, 0, c], [c, s, 1]]
    return sized(RationalBezier.from_homogeneous(as_rows_in(rows, m)), radius, center)


class _UnitPoints:
    r"""``(cos, sin)`` of the angles :math:`\pi j / K`, each computed once, by octant symmetry.

    With :math:`\pi j/K = q\,\pi/2 + \pi a/(2K)`, :math:`0 \le a < K`, the
    point is the first-octant point of :math:`\pi a/(2K)` (or of its
    complement :math:`\pi (K - a)/(2K)` with cos and sin swapped, when
    :math:`a > K/2`) turned ``q`` times by :math:`\pi/2`,
    :math:`(c, s) \mapsto (-s, c)`: exact rules, so a circle of ``K`` arcs
    makes at most :math:`K/2 + 1` evaluations of cos and sin (sympy when
    exact; in float, ``math`` of the reduced angle, so multiples of
    :math:`\pi/2` give exact 0 and 1 and mirror images equal magnitudes).
    """

    def __init__(self, k: int, m: Math) -> None:
        self._k = k
        self._m = m
        self._cache: dict[int, tuple[Any, Any]] = {}

    def _first_octant(self, a: int) -> tuple[Any, Any]:
        r"""``(cos, sin)`` of :math:`\pi a / (2K)`, :math:`0 \le a \le K/2`."""
        if a not in self._cache:
            m = self._m
            if a == 0:
                self._cache[a] = (m.num(1), m.num(0))
            elif 4 * a == 2 * self._k and not m.exact:  # 45 degrees: cos = sin = sqrt(1/2), correctly rounded
                self._cache[a] = (math.sqrt(0.5), math.sqrt(0.5))
            else:
                angle = m.pi * m.num(Fraction(a, 2 * self._k)) if m.exact else math.pi * a / (2 * self._k)
                self._cache[a] = (m.cos(angle), m.sin(angle))
        return self._cache[a]

    def __call__(self, j: int) -> tuple[Any, Any]:
        k = self._k
        quarter, a = divmod(2 * (j % (2 * k)), k)  # pi j/K = quarter * pi/2 + pi a/(2K)
        if 2 * a <= k:
            c, s = self._first_octant(a)
        else:
            s, c = self._first_octant(k - a)
        for _ in range(quarter):
            c, s = -s, c
        return c, s


def quadratic_circle(pieces: int = 4, *, radius: Any = 1, center: Any = (0, 0), exact: bool = False) -> RationalBSpline:
    r"""The closed quadratic spline of ``pieces`` equal arcs, starting at angle 0.

    Arc ``k`` runs from :math:`2\pi k/K` to :math:`2\pi (k+1)/K`; the knots are
    double (the homogeneous curve has corners) but, the arcs being equal and
    equally parametrized, the circle is :math:`C^1` (and :math:`G^2`) at every
    knot and at the seam.  Domain [0, 1].  Speed ratio: 4 arcs
    :math:`4 - 2\sqrt2 \approx 1.17157`, 3 arcs 4/3.

    Parameters
    ----------
    pieces : int
        ``K >= 3`` (each arc below 180 degrees, so every weight is positive).

    Notes
    -----
    Arc ``k`` has the rows :math:`(\cos\theta_k, \sin\theta_k, 1)`,
    :math:`(\cos\mu_k, \sin\mu_k, \cos(\pi/K))`,
    :math:`(\cos\theta_{k+1}, \sin\theta_{k+1}, 1)` with
    :math:`\theta_k = 2\pi k/K`, :math:`\mu_k = (2k+1)\pi/K` (§2); the spline
    is these rows, the shared ones once, on the knots
    :math:`0, 0, 0, 1/K, 1/K, \dots, (K-1)/K, (K-1)/K, 1, 1, 1` — what
    :meth:`RationalBSpline.from_beziers` makes of the arcs (the homogeneous
    curve has a corner at every joint, so no knot is removed), built
    directly.  Linear in ``K``: every angle :math:`\pi j/K` is evaluated once
    (about :math:`K/2` evaluations, by octant symmetry); 1000 arcs take about
    0.01 s in float and a few seconds with ``exact=True`` (sympy).
    """
    k = integer("pieces", pieces, 3)
    m = Math(wants_exact(exact))
    unit = _UnitPoints(k, m)
    one = m.num(1)
    weight = m.cos(m.pi / k) if m.exact else math.cos(math.pi / k)
    rows: list[list[Any]] = []
    for j in range(2 * k):
        c, s = unit(j)
        rows.append([c, s, weight if j % 2 else one])
    rows.append(rows[0])  # the seam row is the first row, exactly
    if m.exact:
        inner: list[Any] = [Fraction(i, k) for i in range(1, k)]
        ends: tuple[Any, Any] = (Fraction(0), Fraction(1))
    else:
        inner = [i / k for i in range(1, k)]
        ends = (0.0, 1.0)
    knots = [ends[0]] * 3 + [u for u in inner for _ in range(2)] + [ends[1]] * 3
    spline = RationalBSpline(2, np.array(rows, dtype=object if m.exact else float), knots)
    return sized(spline, radius, center)


# ------------------------------------------------------------ quartic family
def quartic_circle(
    x1: Any = 0.0, w2: Any = 1 / 3, orientation: int = 1, *, radius: Any = 1, center: Any = (0, 0), exact: bool = False
) -> RationalBezier:
    r"""A quartic full circle: the complete (corrected) two-parameter family.

    With :math:`\tilde P_0 = \tilde P_4 = (1, 0, 1)` and
    :math:`\alpha^2 = 3w_2/2 - \tilde x_1^2 + 1/2 > 0`:

    .. math::

        \tilde P_1 &= (\tilde x_1, \pm\alpha, \tilde x_1), \\
        \tilde P_2 &= (-(3w_2 - 4\tilde x_1^2 + 2)/3,\ \pm\tfrac43 \tilde x_1\alpha,\ w_2), \\
        \tilde P_3 &= (-\tilde x_1, \mp\alpha, -\tilde x_1).

    (The slides print :math:`\tfrac34` for :math:`\tfrac43`.)  The weights are
    :math:`(1, \tilde x_1, w_2, -\tilde x_1, 1)`: one of :math:`w_1, w_3` is
    always :math:`\le 0`, so no quartic full circle has all weights positive;
    with :math:`\tilde x_1 = 0` rows 1 and 3 are points at infinity.  The
    defaults are the talk's example (:math:`\tilde x_1 = 0, w_2 = 1/3`, speed
    ratio 2); :math:`\tilde x_1 = 0, w_2 = 1` is the best parametrized member
    (speed ratio :math:`(1+\sqrt2)/2`).

    Parameters
    ----------
    x1, w2 : float
        The family's parameters, with :math:`\alpha^2 > 0` and the
        denominator :math:`W(t)` positive on [0, 1].
    orientation : {1, -1}
        1 counter-clockwise (the upper sign), -1 clockwise.
    """
    if orientation not in (1, -1):
        raise ParameterRangeError(f"orientation must be 1 (counter-clockwise) or -1 (clockwise), got {shown(orientation)}")
    m = Math(wants_exact(exact, x1, w2))
    x = m.num(finite_float("x1", x1) if not m.exact else x1)
    w = m.num(finite_float("w2", w2) if not m.exact else w2)
    a2 = Fraction(3, 2) * w - x * x + Fraction(1, 2) if m.exact else 1.5 * w - x * x + 0.5
    if not a2 > 0:
        raise ParameterRangeError(
            f"x1 and w2 must satisfy alpha^2 = 3*w2/2 - x1^2 + 1/2 > 0, got alpha^2 = {a2} for x1 = {x1!r}, w2 = {w2!r}"
        )
    alpha = m.sqrt(a2) * orientation
    rows = [
        [1, 0, 1],
        [x, alpha, x],
        [-(3 * w - 4 * x * x + 2) / 3, Fraction(4, 3) * x * alpha if m.exact else 4.0 / 3.0 * x * alpha, w],
        [-x, -alpha, -x],
        [1, 0, 1],
    ]
    curve = RationalBezier.from_homogeneous(as_rows_in(rows, m))
    _check_denominator(curve, f"x1 = {x1!r}, w2 = {w2!r}")
    return sized(curve, radius, center)


def _check_denominator(curve: RationalBezier, what: str) -> None:
    """W(t) > 0 on [0, 1] (else the curve runs through a base point and is not one traversal)."""
    w = np.array([float(v) for v in curve.weights])
    n = w.shape[0] - 1
    t = np.linspace(0.0, 1.0, 4097)
    from rbcad._hazmat.bernstein import basis_matrix

    values = basis_matrix(n, t) @ w
    if values.min() <= 0:
        raise ParameterRangeError(
            f"{what}: the denominator W(t) reaches {values.min():.3g} <= 0 on [0, 1]; choose parameters with W > 0 "
            "(for the quartic family W(1/2) = (1 + 3*w2)/8, so w2 > -1/3 at least)"
        )


def quintic_circle(x1: Any = 0.0, w2: Any = 1.0, *, radius: Any = 1, center: Any = (0, 0), exact: bool = False) -> RationalBezier:
    r"""A quintic full circle with all weights positive: the elevated quartic.

    The weights are :math:`(1, (1+4\tilde x_1)/5, (3w_2+2\tilde x_1)/5,
    (3w_2-2\tilde x_1)/5, (1-4\tilde x_1)/5, 1)`, positive iff
    :math:`|\tilde x_1| < 1/4` and :math:`3 w_2 > 2|\tilde x_1|`.
    ``quintic_circle(0, 1/3)`` is the talk's example (weights
    1, 1/5, 1/5, 1/5, 1/5, 1; speed ratio 2); the default ``w2 = 1`` has the
    optimal speed ratio :math:`(1+\sqrt2)/2` of the family.
    """
    quartic = quartic_circle(x1, w2, exact=exact)
    quintic = quartic.elevate()
    check_positive(
        quintic,
        f"quintic_circle(x1={x1!r}, w2={w2!r})",
        "positive weights need |x1| < 1/4 and 3*w2 > 2*|x1|",
    )
    return sized(quintic, radius, center)


# ---------------------------------------------------------------- cubics
def cubic_arc(
    sweep: Any,
    b: Any = 1.0,
    *,
    radius: Any = 1,
    center: Any = (0, 0),
    allow_nonpositive: bool = False,
    exact: bool = False,
) -> RationalBezier:
    r"""A cubic circular arc of angle ``sweep``, symmetric about +x for ``b = 1``.

    Every cubic circular arc is a quadratic arc times a linear factor
    :math:`(1-t) + b\,t`, after the Möbius reparametrization
    :math:`\rho = 1/\sqrt b`.  Normalised to :math:`w_0 = w_3 = 1`, with
    :math:`c = \cos(\text{sweep}/2)`:

    .. math:: w_1 = \frac{2c}{3\sqrt b} + \frac b3,\qquad w_2 = \frac{2\sqrt b\,c}{3} + \frac1{3b}.

    Both are positive iff :math:`c > -b^{3/2}/2` and :math:`c > -1/(2b^{3/2})`;
    at ``b = 1`` that is sweep < 4*pi/3 (240 degrees; the slides' "3*pi/2" is
    wrong).

    Parameters
    ----------
    sweep : float
        ``0 < sweep < 2*pi``; with positive weights required (the default),
        below the bound above.
    b : float
        ``b > 0``.
    allow_nonpositive : bool
        Return the curve even when a weight is ``<= 0``.
    """
    m = Math(wants_exact(exact, sweep, b))
    theta = checked_angle("sweep", sweep, 0.0, float(2 * np.pi), m) / 2
    bb = m.num(positive_number("b", b))
    c, s = m.cos(theta), m.sin(theta)
    quadratic = RationalBezier.from_homogeneous(as_rows_in([[c, -s, 1], [1, 0, c], [c, s, 1]], m))
    rho = 1 / m.sqrt(bb)
    cubic = quadratic.reparametrize(rho).multiply(as_rows_in([[1], [bb]], m)[:, 0])
    if m.exact:
        cubic = RationalBezier.from_homogeneous(simplified_rows(cubic.homogeneous, m))
    if not allow_nonpositive:
        bound = "sweep < 4*pi/3 at b = 1; in general cos(sweep/2) > -min(b, 1/b)**1.5 / 2"
        check_positive(cubic, f"cubic_arc(sweep={sweep!r}, b={b!r})", f"positive weights need {bound} (or pass allow_nonpositive=True)")
    return sized(cubic, radius, center)


def cubic_semicircle(alpha: Any = 1.0, *, radius: Any = 1, center: Any = (0, 0), exact: bool = False) -> RationalBezier:
    r"""The cubic semicircle (right half, from (0, -1) to (0, 1)) of parameter :math:`\alpha > 0`.

    .. math:: P_0 = (0,-1),\ P_1 = (2\alpha^3, -1),\ P_2 = (2/\alpha^3, 1),\ P_3 = (0, 1),
              \quad w = (1, \tfrac1{3\alpha^2}, \tfrac{\alpha^2}3, 1).

    ``alpha = 1`` is the elevated quadratic semicircle (speed ratio 2).
    """
    m = Math(wants_exact(exact, alpha))
    a = m.num(positive_number("alpha", alpha))
    w1 = 1 / (3 * a * a)
    w2 = a * a / 3
    rows = [[0, -1, 1], [2 * a**3 * w1, -w1, w1], [2 / a**3 * w2, w2, w2], [0, 1, 1]]
    return sized(RationalBezier.from_homogeneous(simplified_rows(as_rows_in(rows, m), m)), radius, center)


def cubic_semicircle_from_tangent(x_minus: Any, *, radius: Any = 1, center: Any = (0, 0), exact: bool = False) -> RationalBezier:
    r"""The cubic semicircle by the ruler construction.

    Draw :math:`y = -1`, :math:`y = 1` and a tangent to the unit circle that
    meets them at :math:`x_-` and :math:`x_+`; then :math:`x_- x_+ = 1`, and
    :math:`(0,-1), (2x_-,-1), (2x_+,1), (0,1)` with weights
    :math:`(1, 1/(3x_-^{2/3}), 1/(3x_+^{2/3}), 1)` is the semicircle
    :func:`cubic_semicircle` with :math:`\alpha^3 = x_-`.

    Parameters
    ----------
    x_minus : float
        ``x_minus > 0``: where the tangent meets :math:`y = -1`.
    """
    m = Math(wants_exact(exact, x_minus))
    xm = m.num(positive_number("x_minus", x_minus))
    xp = 1 / xm
    w1 = 1 / (3 * m.root(xm * xm, 3))
    w2 = 1 / (3 * m.root(xp * xp, 3))
    rows = [[0, -1, 1], [2 * xm * w1, -w1, w1], [2 * xp * w2, w2, w2], [0, 1, 1]]
    return sized(RationalBezier.from_homogeneous(simplified_rows(as_rows_in(rows, m), m)), radius, center)
