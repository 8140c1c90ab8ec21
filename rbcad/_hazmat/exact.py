"""Exact scalars: Fractions and sympy numbers in numpy ``object`` arrays.

A homogeneous control array is *exact* when its dtype is ``object``; its
entries are then :class:`fractions.Fraction` (integers are promoted so that
``1/3`` never becomes a float) or sympy expressions (``sqrt(2)``,
``cos(pi/3)``, symbols).  Arithmetic on such arrays is done element-wise by
Python, so every coefficient of a product, an elevation or a split is exact.
"""

from __future__ import annotations

from fractions import Fraction
from numbers import Rational
from typing import Any

import numpy as np

__all__ = ["is_exact", "is_sympy", "demands_exact", "admits_exact", "exact_scalar", "exact_array", "ratio", "to_float_array"]


def is_sympy(value: Any) -> bool:
    """True for sympy objects, detected without importing sympy."""
    return type(value).__module__.split(".", 1)[0] == "sympy"


def demands_exact(*values: Any) -> bool:
    """True when any value (scalars, or sequences / arrays of them, searched through) is a Fraction or a sympy number.

    The one test of "did the caller ask for exact arithmetic by what they
    passed": Python ints and floats do not (``radius=2`` stays float), a
    ``Fraction(1, 3)`` or ``sympy.pi / 2`` does.
    """
    for value in values:
        if isinstance(value, (list, tuple, np.ndarray)):
            if demands_exact(*np.asarray(value, dtype=object).ravel()):
                return True
        elif isinstance(value, Fraction) or is_sympy(value):
            return True
    return False


def admits_exact(*values: Any) -> bool:
    """True when no value (searched through sequences and arrays) is a float: ints, Fractions and sympy numbers admit exact arithmetic."""
    for value in values:
        if isinstance(value, (list, tuple, np.ndarray)):
            if not admits_exact(*np.asarray(value, dtype=object).ravel()):
                return False
        elif isinstance(value, (float, np.floating)):
            return False
    return True


def is_exact(array: np.ndarray) -> bool:
    """True when ``array`` holds exact scalars (dtype ``object``)."""
    return array.dtype == object


def exact_scalar(value: Any) -> Any:
    """Promote one scalar to an exact one.

    ``int`` and ``numpy`` integers become :class:`Fraction`; a float becomes
    the Fraction of its binary value (exact, never rounded); Fractions and
    sympy objects are returned unchanged.
    """
    if isinstance(value, Fraction) or is_sympy(value):
        return value
    if isinstance(value, (bool, np.bool_)):
        raise TypeError("a boolean is not a coordinate")
    if isinstance(value, (int, np.integer)):
        return Fraction(int(value))
    if isinstance(value, Rational):
        return Fraction(int(value.numerator), int(value.denominator))
    if isinstance(value, (float, np.floating)):
        return Fraction(float(value))
    raise TypeError(f"cannot use {type(value).__name__} {value!r} as an exact number")


def exact_array(values: Any) -> np.ndarray:
    """An ``object`` array of exact scalars with the shape of ``values``."""
    array = np.array(values, dtype=object)
    flat = [exact_scalar(v) for v in array.ravel()]
    out = np.empty(array.shape, dtype=object)
    out.ravel()[:] = flat
    return out


def ratio(numerator: int, denominator: int, exact: bool) -> Any:
    """``numerator/denominator`` as a Fraction (exact) or a correctly rounded float."""
    if exact:
        return Fraction(numerator, denominator)
    return numerator / denominator


def to_float_array(array: np.ndarray) -> np.ndarray:
    """A ``float64`` copy (each exact entry rounded once by its ``__float__``)."""
    if array.dtype == object:
        return np.array([float(v) for v in array.ravel()], dtype=float).reshape(array.shape)
    return np.array(array, dtype=float)
