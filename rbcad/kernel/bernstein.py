r"""The Bernstein basis as public functions.

.. math:: B_i^n(t) = \binom{n}{i} t^i (1-t)^{n-i}, \qquad
          B_i^n B_j^m = \frac{\binom{n}{i}\binom{m}{j}}{\binom{n+m}{i+j}} B_{i+j}^{n+m}.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from rbcad._hazmat import bernstein as _bernstein
from rbcad._validate import as_parameters, as_rows, integer

__all__ = ["bernstein_product", "bernstein_basis", "bernstein_elevate"]


def _coefficients(name: str, values: Any) -> np.ndarray:
    array = np.asarray(values, dtype=object) if not isinstance(values, np.ndarray) else values
    return as_rows(name, array, ndim=max(1, np.ndim(array)))


def bernstein_product(a: Any, b: Any) -> np.ndarray:
    r"""Bernstein coefficients of the product of two polynomials.

    Parameters
    ----------
    a, b : array_like, shapes ``(n+1, ...)`` and ``(m+1, ...)``
        Coefficients in the degree-``n`` and degree-``m`` Bernstein bases;
        trailing dimensions broadcast (a scalar polynomial times a vector one,
        or two vector ones multiplied coordinate by coordinate).

    Returns
    -------
    numpy.ndarray, shape ``(n+m+1, ...)``
        :math:`c_k = \sum_{i+j=k} \binom{n}{i}\binom{m}{j} / \binom{n+m}{k}\, a_i b_j`.
        Exact (``object`` dtype) when either input holds Fractions, ints in an
        object array or sympy numbers; float64 otherwise.

    Examples
    --------
    >>> from fractions import Fraction
    >>> bernstein_product([Fraction(1), Fraction(0)], [Fraction(1), Fraction(0)])  # (1-t)^2
    array([Fraction(1, 1), Fraction(0, 1), Fraction(0, 1)], dtype=object)
    """
    return _bernstein.product(_coefficients("a", a), _coefficients("b", b))


def bernstein_basis(degree: int, t: Any) -> np.ndarray:
    """The values :math:`B_i^n(t)` for ``i = 0..n`` at each ``t`` in [0, 1]; shape ``(len(t), n+1)``."""
    n = integer("degree", degree, 0)
    flat, scalar = as_parameters("t", t, 0.0, 1.0)
    values = _bernstein.basis_matrix(n, flat)
    return values[0] if scalar else values


def bernstein_elevate(coefficients: Any, times: int = 1) -> np.ndarray:
    """Coefficients of the same polynomial in the basis of degree ``n + times``."""
    times = integer("times", times, 0)
    array = _coefficients("coefficients", coefficients)
    squeeze = array.ndim == 1
    rows = array[:, None] if squeeze else array
    out = _bernstein.elevate(rows, times)
    return out[:, 0] if squeeze else out
