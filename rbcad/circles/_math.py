"""One set of elementary functions for float and for exact (sympy) constructions.

A construction is *exact* when asked (``exact=True``) or when any of its shape
parameters is a Fraction or a sympy number; it then computes every row with
sympy (``cos(pi/3)`` stays ``1/2``, ``sqrt(2)`` stays a surd).  Otherwise it
uses float64 numpy functions.
"""

from __future__ import annotations

import math
from typing import Any

from rbcad._hazmat.exact import demands_exact

__all__ = ["Math", "wants_exact"]


def wants_exact(exact: bool, *values: Any) -> bool:
    """``exact``, or any value a Fraction / sympy number."""
    return bool(exact) or demands_exact(*values)


class Math:
    """``cos``, ``sin``, ``sqrt``, ``cbrt``, ``pi`` and ``num`` in float or in sympy."""

    def __init__(self, exact: bool) -> None:
        self.exact = exact
        if exact:
            import sympy

            self._sp = sympy
            self.pi: Any = sympy.pi
        else:
            self.pi = math.pi

    def num(self, value: Any) -> Any:
        if not self.exact:
            return float(value)
        return self._sp.nsimplify(value) if isinstance(value, float) else self._sp.sympify(value)

    def cos(self, x: Any) -> Any:
        return self._sp.cos(x) if self.exact else math.cos(x)

    def sin(self, x: Any) -> Any:
        return self._sp.sin(x) if self.exact else math.sin(x)

    def sqrt(self, x: Any) -> Any:
        return self._sp.sqrt(x) if self.exact else math.sqrt(x)

    def root(self, x: Any, n: int) -> Any:
        return self._sp.root(x, n) if self.exact else float(x) ** (1.0 / n)

    def sympy_tan(self, x: Any) -> Any:
        return self._sp.tan(x)
