r"""Bernstein-basis numerics for (homogeneous) Bézier curves.

Notation: a degree-``n`` Bézier "array" ``P`` has shape ``(n+1, k)``; row
``i`` multiplies :math:`B_i^n(t) = \binom{n}{i} t^i (1-t)^{n-i}`.  All
functions accept float arrays and exact ``object`` arrays unless said otherwise.
"""

from __future__ import annotations

from math import comb
from typing import Any

import numpy as np

from rbcad._hazmat.exact import is_exact, ratio

__all__ = [
    "basis_matrix",
    "evaluate",
    "evaluate_columns",
    "de_casteljau_split",
    "de_casteljau_point",
    "elevation_matrix",
    "elevate",
    "product",
    "hodograph",
    "rational_derivatives",
]

#: Parameters evaluated per block: keeps the (n+1, block) power tables in cache.
BLOCK = 1 << 13


def _power_products(n: int, t: np.ndarray) -> np.ndarray:
    """The ``(n+1, m)`` table of :math:`t^i (1-t)^{n-i}` (contiguous rows, no binomials)."""
    m = t.shape[0]
    tp = np.empty((n + 1, m))
    sp = np.empty((n + 1, m))
    tp[0] = 1.0
    sp[0] = 1.0
    s = 1.0 - t
    for i in range(1, n + 1):
        np.multiply(tp[i - 1], t, out=tp[i])
        np.multiply(sp[i - 1], s, out=sp[i])
    tp *= sp[::-1]
    return tp


def basis_matrix(n: int, t: np.ndarray) -> np.ndarray:
    r"""The ``(len(t), n+1)`` matrix of :math:`B_i^n(t_m)` in float64.

    Each entry is :math:`\binom{n}{i}\,t^i\,(1-t)^{n-i}` computed as a product of
    non-negative factors, so its relative error is at most about ``n + 2`` ulp
    for ``t`` in [0, 1]; the sum :math:`\sum_i B_i P_i` therefore has the same
    kind of error bound as de Casteljau's algorithm,
    :math:`O(n\,u)\sum_i B_i |P_i|`.
    """
    t = np.asarray(t, dtype=float)
    binom = np.array([comb(n, i) for i in range(n + 1)], dtype=float)
    return (_power_products(n, t) * binom[:, None]).T


def evaluate(rows: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Polynomial Bézier ``rows`` (float, shape ``(n+1, k)``) at the 1-D ``t``; shape ``(len(t), k)``.

    The result is the transpose of a C-contiguous ``(k, len(t))`` array (the
    binomials are folded into the rows once, then one matrix product per block).
    """
    return evaluate_columns(rows, t).T


def evaluate_columns(rows: np.ndarray, t: np.ndarray) -> np.ndarray:
    """Like :func:`evaluate` but shaped ``(k, len(t))``: one contiguous row per coordinate."""
    n = rows.shape[0] - 1
    binom = np.array([comb(n, i) for i in range(n + 1)], dtype=float)
    scaled = np.ascontiguousarray((rows * binom[:, None]).T)
    out = np.empty((rows.shape[1], t.shape[0]))
    for start in range(0, t.shape[0], BLOCK):
        block = t[start : start + BLOCK]
        np.matmul(scaled, _power_products(n, block), out=out[:, start : start + block.shape[0]])
    return out


def de_casteljau_point(rows: np.ndarray, t: Any) -> np.ndarray:
    """One point of the polynomial Bézier ``rows`` by de Casteljau (exact-friendly)."""
    level = rows.copy()
    one_minus = 1 - t
    for _ in range(rows.shape[0] - 1):
        level = one_minus * level[:-1] + t * level[1:]
    return level[0]


def de_casteljau_split(rows: np.ndarray, t: Any) -> tuple[np.ndarray, np.ndarray]:
    """Rows of the two pieces of ``rows`` over [0, t] and [t, 1] (exact-friendly)."""
    n = rows.shape[0] - 1
    left = np.empty_like(rows)
    right = np.empty_like(rows)
    level = rows.copy()
    one_minus = 1 - t
    left[0] = level[0]
    right[n] = level[n]
    for r in range(1, n + 1):
        level = one_minus * level[:-1] + t * level[1:]
        left[r] = level[0]
        right[n - r] = level[-1]
    return left, right


def elevation_matrix(n: int, times: int, exact: bool) -> np.ndarray:
    r"""The ``(n+times+1, n+1)`` matrix ``E`` with ``E @ P`` the elevated rows.

    :math:`E_{ij} = \binom{n}{j}\binom{r}{i-j} / \binom{n+r}{i}` for
    :math:`\max(0, i-r) \le j \le \min(n, i)`, ``r = times``; this is the
    one-step rule :math:`P'_i = \tfrac{i}{n+1}P_{i-1} + (1-\tfrac{i}{n+1})P_i`
    applied ``r`` times in closed form.
    """
    m = n + times
    matrix = np.zeros((m + 1, n + 1), dtype=object if exact else float)
    if exact:
        matrix[...] = 0
    # The binomials once each (not per entry): O(m n) big-integer products in all, each entry
    # still the correctly rounded (float) or exact (Fraction) value of its ratio.
    top = [comb(n, j) for j in range(n + 1)]
    inner = [comb(times, t) for t in range(times + 1)]
    bottom = [comb(m, i) for i in range(m + 1)]
    for i in range(m + 1):
        for j in range(max(0, i - times), min(n, i) + 1):
            matrix[i, j] = ratio(top[j] * inner[i - j], bottom[i], exact)
    return matrix


def elevate(rows: np.ndarray, times: int) -> np.ndarray:
    """Rows of the same polynomial curve in degree ``n + times``."""
    exact = is_exact(rows)
    matrix = elevation_matrix(rows.shape[0] - 1, times, exact)
    if exact:
        return _object_matmul(matrix, rows)
    return matrix @ rows


def product(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    r"""Bernstein coefficients of the product of two polynomials.

    ``a`` has shape ``(n+1, *s)``, ``b`` shape ``(m+1, *s2)`` with ``s`` and
    ``s2`` broadcastable; the result has shape ``(n+m+1, *broadcast)`` and

    .. math:: c_k = \sum_{i+j=k} \frac{\binom{n}{i}\binom{m}{j}}{\binom{n+m}{k}} a_i b_j,

    from :math:`B_i^n B_j^m = \binom{n}{i}\binom{m}{j}/\binom{n+m}{i+j}\,B_{i+j}^{n+m}`.
    """
    n = a.shape[0] - 1
    m = b.shape[0] - 1
    exact = is_exact(a) or is_exact(b)
    tail = np.broadcast_shapes(a.shape[1:], b.shape[1:])
    out = np.zeros((n + m + 1, *tail), dtype=object if exact else float)
    if exact:
        out[...] = 0
        for i in range(n + 1):
            for j in range(m + 1):
                coefficient = ratio(comb(n, i) * comb(m, j), comb(n + m, i + j), exact)
                out[i + j] = out[i + j] + coefficient * (a[i] * b[j])
        return out
    # floats: all j at once for each i (the same products, added to each c_k in the same order of i: the same bits)
    extra = (1,) * len(tail)
    for i in range(n + 1):
        coefficients = np.array([comb(n, i) * comb(m, j) / comb(n + m, i + j) for j in range(m + 1)]).reshape(-1, *extra)
        out[i : i + m + 1] = out[i : i + m + 1] + coefficients * (a[i] * b)
    return out


def hodograph(rows: np.ndarray, order: int = 1) -> np.ndarray:
    r"""Rows of the ``order``-th derivative of a polynomial Bézier curve.

    :math:`\frac{d^r}{dt^r} \sum P_i B_i^n = \frac{n!}{(n-r)!}\sum_i \Delta^r P_i\,B_i^{n-r}`;
    of degree ``n - r``; for ``order > n`` a single zero row (the zero polynomial).
    """
    n = rows.shape[0] - 1
    if order > n:
        return rows[:1] * 0
    diff = rows
    for _ in range(order):
        diff = diff[1:] - diff[:-1]
    factor = 1
    for i in range(order):
        factor *= n - i
    return diff * factor


def rational_derivatives(homogeneous_derivatives: list[np.ndarray]) -> list[np.ndarray]:
    r"""Derivatives of the Euclidean curve from those of its homogeneous lift.

    ``homogeneous_derivatives[k]`` has shape ``(m, d+1)``: the k-th derivative
    of :math:`(\tilde X, W)` at ``m`` parameters.  Returns ``C^{(0)} .. C^{(K)}``
    (shape ``(m, d)`` each) by the NURBS Book's eq. (4.8),

    .. math:: C^{(k)} = \Big(A^{(k)} - \sum_{i=1}^{k} \binom{k}{i} w^{(i)} C^{(k-i)}\Big) / w .
    """
    w = homogeneous_derivatives[0][..., -1:]
    result: list[np.ndarray] = []
    for k, derivative in enumerate(homogeneous_derivatives):
        value = derivative[..., :-1].copy()
        for i in range(1, k + 1):
            value -= comb(k, i) * homogeneous_derivatives[i][..., -1:] * result[k - i]
        result.append(value / w)
    return result


def _object_matmul(matrix: np.ndarray, rows: np.ndarray) -> np.ndarray:
    """``matrix @ rows`` for object arrays, skipping structural zeros."""
    out = np.empty((matrix.shape[0], *rows.shape[1:]), dtype=object)
    for i in range(matrix.shape[0]):
        acc = 0
        for j in range(matrix.shape[1]):
            coefficient = matrix[i, j]
            if coefficient != 0:
                acc = acc + coefficient * rows[j]
        out[i] = acc
    return out
