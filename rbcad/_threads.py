"""numpy's BLAS held to one thread while rbcad evaluates its many small arrays.

rbcad's integrals and fits multiply small matrices (a surface's 6 x 6 poles by a few thousand parameters) thousands
of times per model.  OpenBLAS splits each product between its threads, whose start and spin-wait cost more than the
product: measured on the 2-core machine with the other core busy, one ``tensordot`` of (48, 8) by (8, 4096) took
15.7 ms on 2 threads and 0.8 ms on one, and ``rbcad convert as1-oc-214.stp --degree 5`` 8.0-8.6 s and 5.5-6.4 s.
:func:`one_blas_thread` limits BLAS to one thread for the duration of a call (``threadpoolctl``, which restores
the caller's setting afterwards), so a user's own numpy keeps its threads.
"""

from __future__ import annotations

import functools
from collections.abc import Callable
from typing import ParamSpec, TypeVar

from threadpoolctl import threadpool_limits

__all__ = ["one_blas_thread"]

_P = ParamSpec("_P")
_R = TypeVar("_R")


def one_blas_thread(function: Callable[_P, _R]) -> Callable[_P, _R]:
    """``function`` run with numpy's BLAS limited to one thread (the previous limit restored afterwards)."""

    @functools.wraps(function)
    def limited(*args: _P.args, **kwargs: _P.kwargs) -> _R:
        with threadpool_limits(limits=1, user_api="blas"):
            return function(*args, **kwargs)

    return limited
