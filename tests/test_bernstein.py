"""The Bernstein product formula, the basis and elevation, against polynomial algebra."""

from __future__ import annotations

from collections.abc import Sequence
from fractions import Fraction
from math import comb

import numpy as np
import pytest
import sympy as sp
from hypothesis import given
from hypothesis import strategies as st

from rbcad import ShapeError, bernstein_basis, bernstein_elevate, bernstein_product

t = sp.Symbol("t")


def as_polynomial(coefficients: Sequence[Fraction | int]) -> sp.Expr:
    n = len(coefficients) - 1
    return sp.expand(sum(sp.Rational(c) * comb(n, i) * t**i * (1 - t) ** (n - i) for i, c in enumerate(coefficients)))


small_fraction = st.fractions(min_value=-5, max_value=5, max_denominator=7)


@given(st.lists(small_fraction, min_size=1, max_size=7), st.lists(small_fraction, min_size=1, max_size=7))
def test_product_formula_equals_polynomial_multiplication_exactly(a: list[Fraction], b: list[Fraction]) -> None:
    c = bernstein_product(np.array(a, dtype=object), np.array(b, dtype=object))
    assert c.dtype == object and all(isinstance(v, Fraction) for v in c)
    assert sp.expand(as_polynomial(list(c)) - as_polynomial(a) * as_polynomial(b)) == 0


@given(st.lists(st.floats(-3, 3), min_size=1, max_size=9), st.lists(st.floats(-3, 3), min_size=1, max_size=9))
def test_float_product_matches_exact_product(a: list[float], b: list[float]) -> None:
    exact = bernstein_product(np.array([Fraction(x) for x in a], dtype=object), np.array([Fraction(x) for x in b], dtype=object))
    approx = bernstein_product(a, b)
    # Each c_k is a convex-like combination of products a_i b_j: error <= a few ulp of max|a| max|b|.
    scale = max(1.0, max(map(abs, a)) * max(map(abs, b)))
    assert np.max(np.abs(approx - exact.astype(float))) <= 16 * np.spacing(scale)


def test_product_broadcasts_rows_times_scalar_polynomial() -> None:
    rows = np.array([[1.0, 0.0, 1.0], [1.0, 1.0, 1.0], [0.0, 1.0, 2.0]])
    factor = np.array([[1.0], [3.0]])
    out = bernstein_product(rows, factor)
    assert out.shape == (4, 3)
    ts = np.linspace(0, 1, 7)
    lhs = bernstein_basis(3, ts) @ out
    rhs = (bernstein_basis(2, ts) @ rows) * (bernstein_basis(1, ts) @ factor)
    assert np.allclose(lhs, rhs, rtol=0, atol=1e-14)


def test_product_with_sympy_numbers_stays_symbolic() -> None:
    a = np.array([sp.cos(sp.pi / 3), sp.Integer(1)], dtype=object)
    b = np.array([sp.sqrt(2), sp.Integer(0)], dtype=object)
    c = bernstein_product(a, b)
    assert c[0] == sp.sqrt(2) / 2 and c[2] == 0


@given(st.integers(0, 20), st.floats(0, 1))
def test_basis_is_a_partition_of_unity(n: int, x: float) -> None:
    values = bernstein_basis(n, x)
    assert values.shape == (n + 1,)
    assert np.all(values >= 0)
    assert abs(values.sum() - 1) <= (n + 2) * 2.3e-16


@given(st.lists(small_fraction, min_size=1, max_size=6), st.integers(0, 4))
def test_elevation_keeps_the_polynomial_exactly(a: list[Fraction], times: int) -> None:
    up = bernstein_elevate(np.array(a, dtype=object), times)
    assert len(up) == len(a) + times
    assert sp.expand(as_polynomial(list(up)) - as_polynomial(a)) == 0


def test_bad_inputs_raise_rbcad_errors() -> None:
    with pytest.raises(ShapeError):
        bernstein_product(np.zeros((2, 2, 2, 2))[0, 0, 0], "abc")
    with pytest.raises(Exception) as info:
        bernstein_basis(3, 1.5)
    assert "t must lie in [0.0, 1.0]" in str(info.value)


@given(st.integers(0, 8), st.integers(0, 8), st.integers(0, 2**32 - 1))
def test_float_product_is_the_double_loop_to_the_bit(n: int, m: int, seed: int) -> None:
    """Float products take all j at once for each i: each c_k gets the same terms in the same order as the double
    loop of the formula, so the same bits (also with trailing axes that broadcast)."""
    rng = np.random.default_rng(seed)
    a, b = rng.normal(size=(n + 1, 1)), rng.normal(size=(m + 1, 3))
    loop = np.zeros((n + m + 1, 3))
    for i in range(n + 1):
        for j in range(m + 1):
            loop[i + j] = loop[i + j] + (comb(n, i) * comb(m, j) / comb(n + m, i + j)) * (a[i] * b[j])
    assert np.array_equal(bernstein_product(a, b), loop)
