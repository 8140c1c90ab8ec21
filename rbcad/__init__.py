"""rbcad: exact circles and arcs as rational Bézier / NURBS curves.

Layers (each a folder): the kernel (:mod:`rbcad.kernel`), the constructions
(:mod:`rbcad.circles`) and their measures (:mod:`rbcad.analysis`) are pure maths
(numpy, sympy); :mod:`rbcad.occ` is everything that needs OpenCascade (OCP);
:mod:`rbcad.build123d` and :mod:`rbcad.cadquery` adapt it to those libraries and
:mod:`rbcad.cli` is the ``rbcad`` command.  The maths is written up in ``docs/``.

The top level holds the kernel (:mod:`rbcad.kernel`) and every exception
(:mod:`rbcad.errors`).
"""

from __future__ import annotations

from rbcad import errors, kernel
from rbcad.errors import *  # noqa: F403 - the exceptions are public names of rbcad itself
from rbcad.kernel import *  # noqa: F403 - so is the kernel

__version__ = "0.1.0"

__all__ = [*kernel.__all__, *errors.__all__, "__version__"]
