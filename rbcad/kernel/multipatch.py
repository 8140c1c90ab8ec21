r"""Multi-patch topology: untrimmed NURBS patches and how their sides meet, as isogeometric codes read it.

A patch side is numbered as G+Smo numbers it (and as splipy's ``Surface.edges()`` orders them):

====  ======  =====================
side  name    where
====  ======  =====================
1     west    :math:`u = u_{min}`
2     east    :math:`u = u_{max}`
3     south   :math:`v = v_{min}`
4     north   :math:`v = v_{max}`
====  ======  =====================

An :class:`Interface` joins a whole side of one patch to a whole side of another (or of the same patch: a seam);
``same_direction`` says whether the two sides' own parameters run the same way along it.  A side on no other
patch is a *boundary*; a side that collapses to a point (a sphere's pole, a disc's centre) is *degenerate*.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

from rbcad.kernel.surface import RationalBSplineSurface

__all__ = ["Interface", "MultiPatch", "SIDE_NAMES"]

#: G+Smo's side numbers and names.
SIDE_NAMES = {1: "west", 2: "east", 3: "south", 4: "north"}


class Interface(NamedTuple):
    """Side ``side`` of patch ``patch`` is side ``other_side`` of patch ``other``."""

    patch: int
    side: int
    other: int
    other_side: int
    same_direction: bool

    def gismo(self) -> str:
        r"""G+Smo's ``<interfaces>`` line: ``p1 s1 p2 s2``, then the direction map and the orientations.

        The direction normal to side :math:`s_1` maps to the one normal to :math:`s_2` and the tangent ones to each
        other; a tangent keeps its orientation (1) when the sides run the same way; the normal entry is 1 when both
        sides are :math:`\min` sides or both :math:`\max` sides, as G+Smo's own ``computeTopology`` writes it
        (checked line by line in ``tests/test_patches.py``; G+Smo matches degrees of freedom by the tangent ones).
        """
        normal, other_normal = (self.side - 1) // 2, (self.other_side - 1) // 2
        direction_map = [0, 0]
        direction_map[normal], direction_map[1 - normal] = other_normal, 1 - other_normal
        orientation = [0, 0]
        orientation[1 - normal] = int(self.same_direction)
        orientation[normal] = int((self.side % 2) == (self.other_side % 2))
        return " ".join(str(v) for v in (self.patch, self.side, self.other, self.other_side, *direction_map, *orientation))


@dataclass(frozen=True)
class MultiPatch:
    """Untrimmed patches (``surfaces``) with their ``interfaces``, ``boundaries`` and ``degenerate`` sides.

    ``boundaries`` and ``degenerate`` hold ``(patch, side)`` pairs; every side of every patch is in exactly one of
    the three.  Built from an OpenCascade shape by :func:`rbcad.occ.patches.multipatch`.
    """

    surfaces: tuple[RationalBSplineSurface, ...]
    interfaces: tuple[Interface, ...]
    boundaries: tuple[tuple[int, int], ...]
    degenerate: tuple[tuple[int, int], ...]
