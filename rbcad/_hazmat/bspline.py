r"""B-spline numerics (the NURBS Book's algorithms, vectorised over parameters).

A degree-``p`` spline has ``N`` homogeneous rows ``P`` (shape ``(N, k)``) and
``N + p + 1`` knots ``U``; its domain is :math:`[U_p, U_N]`.  Knots need not be
clamped.  Exact (``object``) arrays work wherever no float-only vectorisation
is involved (knot insertion and removal, Bézier decomposition, derivative rows).

Every algorithm here compares knots *exactly*: two knots are one knot only if
they are the same number.  Float knot vectors read from files carry rounding
noise (copies of one knot that differ in the last digits, even out of order),
so the public constructors first pass them through :func:`merge_knots`.

Costs: :func:`insert_knot` and :func:`remove_knot` touch ``O(p * times)`` rows
near the knot (plus one copy of the arrays), :func:`decompose` is one pass,
``O(N p^2)`` row operations.
"""

from __future__ import annotations

import bisect
from typing import Any

import numpy as np

__all__ = [
    "KNOT_MERGE_ULPS",
    "knot_tolerance",
    "merge_knots",
    "periodic_extension",
    "seam_value",
    "decompose",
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

#: Float knots closer than this many ulps of the knot vector's scale are one knot (:func:`knot_tolerance`).
KNOT_MERGE_ULPS = 512


def knot_tolerance(knots: np.ndarray) -> float:
    r"""The distance below which two float knots of ``knots`` are the same knot: :math:`512\,\varepsilon\,s`.

    The scale is :math:`s = \max(u_{max} - u_{min}, |u_{min}|, |u_{max}|)`:
    the span of the whole vector, or the knots' magnitude when the vector lies
    far from 0 (a knot's rounding error is relative to its own size, not to
    the span).  :math:`512\,\varepsilon \approx 1.1\cdot 10^{-13}`: the
    noise seen in real files is a few ulps (OpenCascade's periodic
    re-reading, ``T - (T - a)``), a knot printed with 15 significant digits
    is off by up to 23 ulps, one with 14 by up to 225, so two copies of one
    knot written with at least 14 digits differ by less than 512 ulps; a
    genuine knot span that short (:math:`10^{-13}` of the vector) has basis
    functions that float64 cannot evaluate anyway.  Exact (``object``)
    knots have tolerance 0: exact knots that differ are different.
    """
    if knots.dtype == object or knots.shape[0] == 0:
        return 0.0
    low, high = float(np.min(knots)), float(np.max(knots))
    scale = max(high - low, abs(low), abs(high))
    return KNOT_MERGE_ULPS * float(np.finfo(float).eps) * scale


def merge_knots(knots: np.ndarray, tol: float) -> np.ndarray:
    """``knots`` with every group of knots equal up to ``tol`` set to one value (a new array; exact knots unchanged).

    Groups are formed left to right: a knot within ``tol`` of the *first*
    knot of the current group (above or below it) joins the group and takes
    its value; the first knot more than ``tol`` above it starts the next
    group.  So copies of a knot that differ by rounding, even out of order
    (``8.88e-15, 8.09e-15``), become equal, and distinct values of the result
    differ by more than ``tol`` (merging again changes nothing).  A knot more
    than ``tol`` *below* its group's first knot is left as it is: the
    vector is not non-decreasing, and the caller reports it.
    """
    if knots.dtype == object or tol <= 0 or knots.shape[0] < 2:
        return knots.copy()
    steps = np.diff(knots)
    if not np.any((steps != 0) & (steps <= tol)):
        return knots.copy()  # clean: equal knots are equal, distinct ones far apart, none decreasing
    out = knots.copy()
    anchor = float(out[0])
    for i in range(1, out.shape[0]):
        value = float(out[i])
        if abs(value - anchor) <= tol:
            out[i] = anchor
        elif value > anchor:
            anchor = value
    return out


def seam_value(flat: np.ndarray, laps: int) -> Any:
    r"""The seam knot ``laps`` periods on, as :func:`periodic_extension` writes it.

    :math:`u_0` for ``laps = 0``, :math:`u_n` itself for ``laps = 1`` (so the
    central period of the extension is ``flat`` exactly), :math:`u_0 + kT`
    otherwise.
    """
    n = flat.shape[0] - 1
    if laps == 0:
        return flat[0]
    if laps == 1:
        return flat[n]
    return flat[0] + (flat[n] - flat[0]) * laps


def periodic_extension(flat: np.ndarray, p: int, periods: int = 1) -> np.ndarray:
    r"""The knots :math:`u_{-p}, \dots, u_{\text{periods}\cdot n + p}` of the periodic extension of one period.

    ``flat`` holds :math:`u_0 \le \dots \le u_n` with period
    :math:`T = u_n - u_0`, and :math:`u_{i + n} = u_i + T`.  A knot that is
    not the seam is :math:`u_j + kT`; every copy of the seam ``k`` periods on
    is the one number :func:`seam_value` (``flat[0]``, ``flat[n]``, then
    :math:`u_0 + kT`) wherever it occurs, so the copies cannot differ by
    rounding, as :math:`u_n - T = u_n - (u_n - u_0)` and :math:`u_0` may in
    float arithmetic.  The central period is ``flat`` itself.  Works for exact
    knots too.
    """
    n = flat.shape[0] - 1
    period = flat[n] - flat[0]
    index = np.arange(-p, periods * n + p + 1)
    which = index % n
    laps = index // n
    out = np.empty(index.shape[0], dtype=flat.dtype)
    for slot, (j, k) in enumerate(zip(which, laps)):
        j, k = int(j), int(k)
        if flat[j] == flat[0]:
            out[slot] = seam_value(flat, k)
        elif flat[j] == flat[n]:
            out[slot] = seam_value(flat, k + 1)
        else:
            out[slot] = flat[j] + period * k if k else flat[j]
    return out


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
    r"""The ``(m, p+1)`` non-zero basis values :math:`N_{s-p+j,p}(t)` (NURBS Book A2.2).

    Each degree :math:`j` is one vectorised step over all :math:`r < j` (not A2.2's inner loop): with
    :math:`T_r = N_r / (R_{r+1} + L_{j-r})`, :math:`N_r \leftarrow R_{r+1} T_r + L_{j-r+1} T_{r-1}` — the same
    products and sums as A2.2, so the same bits, in :math:`O(p)` numpy operations on contiguous rows instead of
    :math:`O(p^2)` (2x faster at degree 8 on 800 points, measured).
    """
    return basis_functions_and_lower(p, knots, spans, t)[0]


def basis_functions_and_lower(p: int, knots: np.ndarray, spans: np.ndarray, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    r"""The ``(m, p+1)`` values of :func:`basis_functions` and the ``(m, p)`` values :math:`N_{s-p+1+j,p-1}(t)` of the
    degree below (the triangle's last row but one, for derivatives; ``(m, 0)`` at degree 0), from one recursion: the
    same bits as two calls."""
    m = t.shape[0]
    basis = np.zeros((p + 1, m))  # one row per function: contiguous in the points
    basis[0] = 1.0
    below = np.zeros((0, m))
    if p == 0:
        return basis.T.copy(), below.T.copy()
    # L_j = t - U_{s+1-j} and R_j = U_{s+j} - t for j = 1 .. p, gathered at once (row 0 unused)
    steps = np.arange(1, p + 1)[:, None]
    left = np.empty((p + 1, m))
    right = np.empty((p + 1, m))
    np.subtract(t[None, :], knots[spans[None, :] + 1 - steps], out=left[1:])
    np.subtract(knots[spans[None, :] + steps], t[None, :], out=right[1:])
    for j in range(1, p + 1):
        if j == p:
            below = basis[:p].copy()
        upper, lower = right[1 : j + 1], left[j:0:-1]  # R_{r+1} and L_{j-r} for r = 0 .. j-1
        temp = basis[:j] / (upper + lower)
        saved = lower * temp
        basis[j] = saved[j - 1]
        basis[:j] = upper * temp
        basis[1:j] += saved[: j - 1]
    return basis.T.copy(), below.T.copy()


def dense_basis(p: int, knots: np.ndarray, count: int, t: np.ndarray) -> np.ndarray:
    """The dense ``(len(t), count)`` matrix :math:`N_{i,p}(t_k)` of a knot vector (one direction of a tensor product)."""
    spans = find_spans(p, knots, count, t)
    dense = np.zeros((t.shape[0], count))
    np.put_along_axis(dense, spans[:, None] - p + np.arange(p + 1), basis_functions(p, knots, spans, t), axis=1)
    return dense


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
    """The distinct values of a sorted knot sequence and their multiplicities (vectorised for float knots)."""
    array = np.asarray(knots)
    if array.dtype.kind == "f" and array.ndim == 1 and array.shape[0] > 0:
        starts = np.flatnonzero(np.r_[True, array[1:] != array[:-1]])
        counts = np.diff(np.r_[starts, array.shape[0]])
        return array[starts].tolist(), counts.tolist()
    values: list[Any] = []
    counts_list: list[int] = []
    for k in knots:
        if values and k == values[-1]:
            counts_list[-1] += 1
        else:
            values.append(k)
            counts_list.append(1)
    return values, counts_list


def multiplicity(knots: np.ndarray, u: Any) -> int:
    """How many knots of the sorted ``knots`` equal ``u`` exactly (two binary searches)."""
    return bisect.bisect_right(knots, u) - bisect.bisect_left(knots, u)


def insert_knot(p: int, knots: np.ndarray, rows: np.ndarray, u: Any, times: int) -> tuple[np.ndarray, np.ndarray]:
    """Boehm's knot insertion of ``u``, ``times`` times (NURBS Book A5.1).

    The curve, as a function of the parameter, is unchanged; for exact rows and
    an exact ``u`` the new rows are exact.
    """
    n_rows = rows.shape[0]
    # The span index: U_k <= u < U_{k+1} (a binary search, exact comparisons for exact knots).
    k = bisect.bisect_right(knots, u) - 1
    if k > n_rows - 1:
        # u is the right end of the domain of an unclamped spline: insert from the
        # left span, whose closed interval ends at u (Boehm's rule is continuous there).
        k = bisect.bisect_left(knots, u) - 1
    s = 0
    while k - s >= 0 and knots[k - s] == u:
        s += 1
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
    s = 1
    while index - s >= 0 and knots[index - s] == u:
        s += 1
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


def decompose(p: int, knots: np.ndarray, rows: np.ndarray) -> list[np.ndarray]:
    r"""The Bézier rows of every non-empty span of a *clamped* spline, in one pass (NURBS Book A5.6).

    Each interior knot of multiplicity ``s < p`` is raised to ``p`` by Boehm
    insertion done in place on the ``p + 1`` rows of the current piece:
    with :math:`\alpha_j = (U_b - U_a) / (U_{a+j} - U_a)`,
    :math:`Q_k \leftarrow \alpha\,Q_k + (1 - \alpha)\,Q_{k-1}`.  ``O(N p^2)``
    row operations in all; exact rows and knots stay exact.
    """
    m = knots.shape[0] - 1
    pieces: list[np.ndarray] = []
    current = rows[: p + 1].copy()
    following = np.empty_like(current)
    a, b = p, p + 1
    while b < m:
        i = b
        while b < m and knots[b + 1] == knots[b]:
            b += 1
        mult = b - i + 1
        if mult < p:
            numer = knots[b] - knots[a]
            alphas = [numer / (knots[a + j] - knots[a]) for j in range(mult + 1, p + 1)]
            r = p - mult
            for j in range(1, r + 1):
                save = r - j
                s = mult + j
                for k in range(p, s - 1, -1):
                    alpha = alphas[k - s]
                    current[k] = alpha * current[k] + (1 - alpha) * current[k - 1]
                if b < m:
                    following[save] = current[p]
        pieces.append(current)
        if b < m:
            current, following = following, np.empty_like(current)
            current[p - mult :] = rows[b - p + p - mult : b + 1]
            a, b = b, b + 1
    return pieces
