"""rbcad: exact circles and arcs as rational Bézier / NURBS curves.

Layers (each a folder): the kernel (:mod:`rbcad.kernel`), the constructions
(:mod:`rbcad.circles`) and their measures (:mod:`rbcad.analysis`) are pure maths
(numpy, sympy); :mod:`rbcad.occ` is everything that needs OpenCascade (OCP);
:mod:`rbcad.build123d` and :mod:`rbcad.cadquery` adapt it to those libraries and
:mod:`rbcad.cli` is the ``rbcad`` command.  The maths is written up in ``docs/``.

The top level holds the kernel (:mod:`rbcad.kernel`) and every exception
(:mod:`rbcad.errors`); the other layers are reachable as attributes (``rbcad.circles``, ``rbcad.occ``, ...),
each imported on first use, so that ``import rbcad`` loads numpy only and OpenCascade comes in with the first
use of a layer that needs it.
"""

from __future__ import annotations

import importlib
from typing import Any

from rbcad import errors, kernel
from rbcad.errors import *  # noqa: F403 - the exceptions are public names of rbcad itself
from rbcad.kernel import *  # noqa: F403 - so is the kernel

__version__ = "0.1.0"

__all__ = [*kernel.__all__, *errors.__all__, "__version__"]

#: The layers ``rbcad.NAME`` reaches on first use (:func:`__getattr__`).
SUBPACKAGES = ("circles", "analysis", "interop", "constants", "plot", "occ", "build123d", "cadquery", "cli")


def __getattr__(name: str) -> Any:
    """``rbcad.circles`` and the other :data:`SUBPACKAGES`, imported when first asked for (PEP 562)."""
    if name in SUBPACKAGES:
        return importlib.import_module(f"rbcad.{name}")
    raise AttributeError(f"module 'rbcad' has no attribute {name!r}")


def __dir__() -> list[str]:
    return sorted({*globals(), *SUBPACKAGES})
