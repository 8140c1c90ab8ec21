"""build123d's booleans on rbcad solids: the faces that lie on one surface merged where OpenCascade's unifier raises.

build123d's ``_bool_op`` and ``Shape.clean`` merge a result's faces with ``ShapeUpgrade_UnifySameDomain``; on the
lateral faces of prisms over rbcad circles its ``ConcatBSplines`` step raises (docs/opencascade.md §40) and build123d
warns "Boolean operation unable to clean", keeping every face the boolean cut.  :func:`register` (run on ``import
rbcad.build123d``) puts :class:`rbcad.occ.unify.UnifySameDomain` in ``build123d.topology.shape_core``'s place of
OpenCascade's: the same unifier, built again without that step where it raises, which first puts the boolean's
crossings and plane sections exactly, in place (:func:`rbcad.occ.crossings.put_exact_crossings`: build123d's history
of the result still names its faces); ``Shape.split`` (no unifier behind it) gets the same on its pieces.
"""

from __future__ import annotations

import build123d.topology.composite as composite
import build123d.topology.one_d as one_d
import build123d.topology.shape_core as shape_core
import build123d.topology.three_d as three_d
import build123d.topology.two_d as two_d
import build123d.topology.utils as utils

from rbcad.occ.crossings import with_crossings_put_exactly
from rbcad.occ.twins import guard_booleans
from rbcad.occ.unify import guard_unifier

__all__ = ["register"]


def register() -> None:
    """Put rbcad's unifier in build123d's ``shape_core``, exact sections in ``Shape.split`` (once; a second call
    changes nothing)."""
    guard_unifier(shape_core)
    for module in (composite, one_d, shape_core, three_d, two_d, utils):
        guard_booleans(module)
    if not getattr(shape_core.Shape.split, "rbcad_exact", False):
        shape_core.Shape.split = with_crossings_put_exactly(shape_core.Shape.split)  # type: ignore[method-assign]
