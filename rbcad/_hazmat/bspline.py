r"""B-spline numerics (the NURBS Book's algorithms, vectorised over parameters).

A degree-``p`` spline has ``N`` homogeneous rows ``P`` (shape ``(N, k)``) and
``N + p + 1`` knots ``U``; its domain is :math:`[U_p, U_N]`.  Knots need not be
clamped.  Exact (``object``) arrays work wherever no float-only vectorisation
is involved (knot insertion and removal, derivative rows).
"""

from __future__ import annotations

from typing import Any

import numpy as np

__all__ = [
    "find_spans",
    "basis_functions",
    "evaluate",
    "derivative_rows",
    "insert_knot",
    "remove_knot",
    "multiplicity",
    "distinct",
]

BLOCK = 1 << 14


def find_spans(p: int, knots: np.ndarray, n_rows: int, t: np.ndarray) -> np.ndarray:
    """Index ``i`` with ``U_i <= t < U_{i+1}`` and ``p <= i < N`` for every ``t``.

    The right end of the domain belongs to the last non-empty span.
    """
    spans = np.searchsorted(knots, t, side="right") - 1
    at_end = spans >= n_rows
    if np.any(at_end):
        spans[at_end] = np.searchsorted(knots, t[at_end], side="left") - 1
    return np.clip(spans, p, n_rows - 1)


def basis_functions(p: int, knots: np.ndarray, spans: np.ndarray, t: np.ndarray) -> np.ndarray:
    """The ``(m, p+1)`` non-zero basis values :math:`N_{s-p+j,p}(t)` (NURBS Book A2.2)."""
    m = t.shape[0]
    basis = np.zeros((m, p + 1))
    basis[:, 0] = 1.0
    left = np.empty((m, p + 1))
    right = np.empty((m, p + 1))
    for j in range(1, p + 1):
        left[:, j] = t - knots[spans + 1 - j]
        right[:, j] = knots[spans + j] - t
        saved = np.zeros(m)
        for r in range(j):
            denominator = right[:, r + 1] + left[:, j - r]
            temp = basis[:, r] / denominator
            basis[:, r] = saved + right[:, r + 1] * temp
            saved = left[:, j - r] * temp
        basis[:, j] = saved
    return basis


def evaluate(p: int, knots: np.ndarray, rows: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Polynomial spline values at the 1-D float array ``t``; shape ``(len(t), k)``."""
    out = np.empty((t.shape[0], rows.shape[1]))
    offsets = np.arange(p + 1)
    for start in range(0, t.shape[0], BLOCK):
        block = t[start : start + BLOCK]
        spans = find_spans(p, knots, rows.shape[0], block)
        basis = basis_functions(p, knots, spans, block)
        gathered = rows[spans[:, None] - p + offsets]
        out[start : start + BLOCK] = np.einsum("mj,mjk->mk", basis, gathered)
    return out


def derivative_rows(p: int, knots: np.ndarray, rows: np.ndarray) -> tuple[int, np.ndarray, np.ndarray]:
    r"""Degree, knots and rows of the derivative spline.

    :math:`Q_i = p\,(P_{i+1}-P_i)/(U_{i+p+1}-U_{i+1})`, knots ``U[1:-1]``
    (NURBS Book eq. 3.8); a zero knot span contributes a zero row.
    """
    if p == 0:
        return 0, knots, rows * 0
    spans = knots[p + 1 : p + rows.shape[0]] - knots[1 : rows.shape[0]]
    diff = rows[1:] - rows[:-1]
    out = np.empty_like(diff)
    for i in range(diff.shape[0]):
        out[i] = diff[i] * 0 if spans[i] == 0 else diff[i] * p / spans[i]
    return p - 1, knots[1:-1], out


def distinct(knots: Any) -> tuple[list[Any], list[int]]:
    """The distinct values of a sorted knot sequence and their multiplicities."""
    values: list[Any] = []
    counts: list[int] = []
    for k in knots:
        if values and k == values[-1]:
            counts[-1] += 1
        else:
            values.append(k)
            counts.append(1)
    return values, counts


def multiplicity(knots: np.ndarray, u: Any) -> int:
    """How many knots equal ``u`` exactly."""
    return int(sum(1 for k in knots if k == u))


def insert_knot(p: int, knots: np.ndarray, rows: np.ndarray, u: Any, times: int) -> tuple[np.ndarray, np.ndarray]:
    """Boehm's knot insertion of ``u``, ``times`` times (NURBS Book A5.1).

    The curve, as a function of the parameter, is unchanged; for exact rows and
    an exact ``u`` the new rows are exact.
    """
    n_rows = rows.shape[0]
    k = int(np.searchsorted(np.asarray(knots, dtype=float), float(u), side="right")) - 1
    # The float search may be off by one for exact knots: correct it exactly.
    while k > 0 and knots[k] > u:
        k -= 1
    while k + 1 < knots.shape[0] and knots[k + 1] <= u:
        k += 1
    if k > n_rows - 1:
        # u is the right end of the domain of an unclamped spline: insert from the
        # left span, whose closed interval ends at u (Boehm's rule is continuous there).
        k = max(j for j in range(knots.shape[0]) if knots[j] < u)
    s = sum(1 for j in range(k + 1) if knots[j] == u)
    new_knots = np.concatenate([knots[: k + 1], np.array([u] * times, dtype=knots.dtype), knots[k + 1 :]])
    new_rows = np.empty((n_rows + times, rows.shape[1]), dtype=rows.dtype)
    new_rows[: k - p + 1] = rows[: k - p + 1]
    new_rows[k - s + times :] = rows[k - s :]
    temp = [rows[k - p + i].copy() for i in range(p - s + 1)]
    for j in range(1, times + 1):
        first = k - p + j
        for i in range(p - j - s + 1):
            alpha = (u - knots[first + i]) / (knots[i + k + 1] - knots[first + i])
            temp[i] = alpha * temp[i + 1] + (1 - alpha) * temp[i]
        new_rows[first] = temp[0]
        new_rows[k + times - j - s] = temp[p - j - s]
    first = k - p + times
    for i in range(first + 1, k - s):
        new_rows[i] = temp[i - first]
    return new_knots, new_rows


def remove_knot(p: int, knots: np.ndarray, rows: np.ndarray, index: int, times: int) -> tuple[np.ndarray, np.ndarray, list[np.ndarray]]:
    """Remove the knot ``u = knots[index]`` ``times`` times (NURBS Book A5.8).

    ``index`` must be the last occurrence of ``u``.  The new rows are those of
    the same curve when the homogeneous curve is smooth enough at ``u``
    (``C^(p-s+times-1)``, ``s`` the multiplicity); the returned residuals (one
    row difference per removal step, zero for an exact removal) let the
    caller verify that.
    """
    u = knots[index]
    s = multiplicity(knots, u)
    rows = rows.copy()
    n = rows.shape[0] - 1
    order = p + 1
    first = index - p
    last = index - s
    residuals: list[np.ndarray] = []
    for t in range(times):
        off = first - 1
        temp: list[Any] = [None] * (last + 2 - off)
        temp[0] = rows[off]
        temp[last + 1 - off] = rows[last + 1]
        i, j = first, last
        ii, jj = 1, last - off
        while j - i > t:
            alfi = (u - knots[i]) / (knots[i + order + t] - knots[i])
            alfj = (u - knots[j - t]) / (knots[j + order] - knots[j - t])
            temp[ii] = (rows[i] - (1 - alfi) * temp[ii - 1]) / alfi
            temp[jj] = (rows[j] - alfj * temp[jj + 1]) / (1 - alfj)
            i += 1
            ii += 1
            j -= 1
            jj -= 1
        if j - i < t:
            residuals.append(temp[ii - 1] - temp[jj + 1])
        else:
            alfi = (u - knots[i]) / (knots[i + order + t] - knots[i])
            residuals.append(rows[i] - (alfi * temp[ii + t + 1] + (1 - alfi) * temp[ii - 1]))
        i, j = first, last
        while j - i > t:
            rows[i] = temp[i - off]
            rows[j] = temp[j - off]
            i += 1
            j -= 1
        first -= 1
        last += 1
    new_knots = np.concatenate([knots[: index - times + 1], knots[index + 1 :]])
    j = (2 * index - s - p) // 2
    i = j
    for k in range(1, times):
        if k % 2 == 1:
            i += 1
        else:
            j -= 1
    new_rows = np.concatenate([rows[:j], rows[i + 1 : n + 1]])
    return new_knots, new_rows, residuals
