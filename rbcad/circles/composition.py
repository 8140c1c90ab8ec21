r"""Circles and arcs of any even degree as the quadratic circle composed with a rational map.

The unit circle has the proper quadratic parametrization
:math:`u \mapsto (1 - u^2, 2u) / (1 + u^2)` (angle :math:`2\arctan u`).
Composing it with a degree-``k`` rational map :math:`u = N(t)/D(t)` gives a
degree-``2k`` rational curve on the circle, *exactly*, whatever ``N`` and
``D`` are:

.. math:: (\tilde X, \tilde Y, W) = (D^2 - N^2,\ 2ND,\ D^2 + N^2),

computed from the Bernstein coefficients of ``N`` and ``D`` with the product
formula (so exact coefficients give exact rows).  The angle is
:math:`\varphi(t) = 2\arctan(N/D)` and the speed
:math:`|C'| = 2|N'D - ND'| / (N^2 + D^2)`; choosing ``N`` and ``D`` well makes
the angle nearly linear in ``t`` (speed ratio near 1).

* **Arc** of sweep :math:`\sigma < 2\pi`, symmetric about +x: ``D`` palindromic
  and positive, ``N`` anti-palindromic with :math:`N(0)/D(0) = -\tan(\sigma/4)`.
* **Full circle**: ``D`` palindromic with :math:`D(0) = D(1) = 0` (``u`` runs
  from :math:`-\infty` to :math:`+\infty`), ``N`` anti-palindromic with
  :math:`N(0) = -1`; the rows are then rotated by :math:`\pi` so the circle
  starts and ends at (1, 0).

Odd degrees come from the even degree below by elevation (a degree-``2k+1``
circle without a common factor does not exist: a proper parametrization of a
conic has degree 2).
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np

from rbcad._hazmat import bernstein as _bernstein
from rbcad._hazmat.exact import demands_exact, exact_array
from rbcad.kernel.bezier import RationalBezier

__all__ = ["arc_polynomials", "circle_polynomials", "rows_from_polynomials", "speed_profile", "free_parameter_count"]


def free_parameter_count(k: int) -> int:
    """How many free coefficients the symmetric ``(N, D)`` of degree ``k`` have (the same for arcs and full circles)."""
    return k // 2 + (k + 1) // 2 - 1


def _palindromic(first: Any, free: Sequence[Any], k: int) -> list[Any]:
    half = [first, *free]
    out = [None] * (k + 1)
    for i in range(k + 1):
        j = min(i, k - i)
        out[i] = half[j]
    return out


def _antipalindromic(first: Any, free: Sequence[Any], k: int) -> list[Any]:
    half = [first, *free]
    out = [None] * (k + 1)
    for i in range(k + 1):
        if 2 * i == k:
            out[i] = first * 0
        elif i < k - i:
            out[i] = half[i]
        else:
            out[i] = -half[k - i]
    return out


def _split(params: Sequence[Any], k: int) -> tuple[list[Any], list[Any]]:
    d_count = k // 2
    return list(params[:d_count]), list(params[d_count:])


def arc_polynomials(k: int, tan_quarter: Any, params: Sequence[Any]) -> tuple[np.ndarray, np.ndarray]:
    r"""Bernstein coefficients of ``(N, D)`` for an arc: ``D = (1, d_1, ..) `` palindromic, ``N(0) = -tan(sweep/4)``.

    ``params`` are ``d_1 .. d_{k//2}`` then ``n_1 .. n_{(k+1)//2 - 1}`` (the
    interior ``N`` coefficients are given relative to ``tan(sweep/4)``).
    """
    d_free, n_free = _split(params, k)
    one = tan_quarter * 0 + 1
    d = _palindromic(one, d_free, k)
    n = _antipalindromic(-tan_quarter, [v * tan_quarter for v in n_free], k)
    return np.array(n, dtype=object if demands_exact(tan_quarter, params) else float), np.array(
        d, dtype=object if demands_exact(tan_quarter, params) else float
    )


def circle_polynomials(k: int, params: Sequence[Any], one: Any = 1.0) -> tuple[np.ndarray, np.ndarray]:
    """Bernstein coefficients of ``(N, D)`` for a full circle: ``D(0) = D(1) = 0`` palindromic, ``N(0) = -1``."""
    d_free, n_free = _split(params, k)
    zero = one * 0
    d = _palindromic(zero, d_free, k)
    n = _antipalindromic(-one, n_free, k)
    dtype = object if demands_exact(one, params) else float
    return np.array(n, dtype=dtype), np.array(d, dtype=dtype)


def rows_from_polynomials(n: np.ndarray, d: np.ndarray, *, full: bool) -> np.ndarray:
    r"""Homogeneous rows :math:`(D^2 - N^2, 2ND, D^2 + N^2)` (rotated by :math:`\pi` for a full circle).

    The rows are normalised so that :math:`w_0 = 1`; exact inputs give exact rows.
    """
    if n.dtype == object or d.dtype == object:
        n, d = exact_array(n), exact_array(d)
    nn = _bernstein.product(n[:, None], n[:, None])[:, 0]
    dd = _bernstein.product(d[:, None], d[:, None])[:, 0]
    nd = _bernstein.product(n[:, None], d[:, None])[:, 0]
    x = dd - nn
    y = 2 * nd
    w = dd + nn
    if full:
        x = -x
        y = -y
    rows = np.stack([x, y, w], axis=1)
    return rows / rows[0, -1]


def speed_profile(n: np.ndarray, d: np.ndarray, t: np.ndarray) -> np.ndarray:
    r"""The speed :math:`|C'(t)| = 2|N'D - ND'| / (N^2 + D^2)` of the composed unit circle (float).

    ``n`` and ``d`` are Bernstein coefficients, shape ``(k+1,)`` (one curve: speeds ``(len(t),)``) or ``(k+1, c)``
    (``c`` curves of the same degree at once, one basis evaluation: speeds ``(len(t), c)``).
    """
    nf = np.asarray(n, dtype=float)
    df = np.asarray(d, dtype=float)
    basis = _bernstein.basis_matrix(nf.shape[0] - 1, t)
    nv, dv = basis @ nf, basis @ df
    k = nf.shape[0] - 1
    if k == 0:
        return np.zeros_like(nv)
    dbasis = _bernstein.basis_matrix(k - 1, t)
    dn = dbasis @ (k * np.diff(nf, axis=0))
    dd = dbasis @ (k * np.diff(df, axis=0))
    return 2 * np.abs(dn * dv - nv * dd) / (nv * nv + dv * dv)


def curve_from_polynomials(n: np.ndarray, d: np.ndarray, *, full: bool) -> RationalBezier:
    """The degree-``2k`` :class:`RationalBezier` of the composition."""
    return RationalBezier.from_homogeneous(rows_from_polynomials(n, d, full=full))
