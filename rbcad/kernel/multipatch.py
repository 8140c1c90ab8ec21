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

A volume's sides 5 (front, :math:`w = w_{min}`) and 6 (back, :math:`w = w_{max}`) follow.  An :class:`Interface`
joins a whole side of one patch to a whole side of another (or of the same patch: a seam); ``same_direction`` says
whether the two sides' own parameters run the same way along it (for a volume's seam: every tangent direction).
:func:`seams` finds the seams of one surface or volume patch (a cylinder's or torus's closing sides);
:func:`side_points` samples a side.  A side on no other
patch is a *boundary*; a side that collapses to a point (a sphere's pole, a disc's centre) is *degenerate*.
"""

from __future__ import annotations

from dataclasses import dataclass
from typing import NamedTuple

import numpy as np

from rbcad._validate import integer, relative_tolerance
from rbcad.errors import ShapeError
from rbcad.kernel.surface import RationalBSplineSurface
from rbcad.kernel.volume import RationalBSplineVolume

__all__ = ["Interface", "MultiPatch", "SIDE_NAMES", "seams", "side_points"]

#: G+Smo's side numbers and names.
SIDE_NAMES = {1: "west", 2: "east", 3: "south", 4: "north", 5: "front", 6: "back"}


class Interface(NamedTuple):
    """Side ``side`` of patch ``patch`` is side ``other_side`` of patch ``other``."""

    patch: int
    side: int
    other: int
    other_side: int
    same_direction: bool
    dimension: int = 2

    def gismo(self) -> str:
        r"""G+Smo's ``<interfaces>`` line: ``p1 s1 p2 s2``, then the direction map and the orientations.

        The direction normal to side :math:`s_1` maps to the one normal to :math:`s_2` and the tangent ones to each
        other; a tangent keeps its orientation (1) when the sides run the same way; the normal entry is 1 when both
        sides are :math:`\min` sides or both :math:`\max` sides, as G+Smo's own ``computeTopology`` writes it
        (checked line by line in ``tests/test_patches.py``; G+Smo matches degrees of freedom by the tangent ones).
        """
        normal, other_normal = (self.side - 1) // 2, (self.other_side - 1) // 2
        if self.dimension == 2:
            direction_map = [0, 0]
            direction_map[normal], direction_map[1 - normal] = other_normal, 1 - other_normal
        elif normal == other_normal:  # a volume's seam: the identity map
            direction_map = [0, 1, 2]
        else:
            raise ShapeError(
                f"a volume interface is written here between sides of one direction only (a seam), got sides {self.side} and {self.other_side}"
            )
        orientation = [int(self.same_direction)] * self.dimension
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


def side_points(tensor: RationalBSplineSurface | RationalBSplineVolume, side: int, samples: int) -> np.ndarray:
    """The points of a patch side on ``samples`` equally spaced parameters per tangent direction, each increasing.

    Side ``s`` (1 .. 2 x dimension, :data:`SIDE_NAMES`) lies at the low (odd ``s``) or high (even) end of parameter
    direction :math:`(s - 1) // 2`; the other directions are sampled from their domain's first to last value (the
    ends exactly).  Shape ``(samples, 3)`` on a surface, ``(samples, samples, 3)`` on a volume.  ``samples = 2``: a
    surface side's two end points.

    Raises
    ------
    ShapeError
        ``tensor`` is no B-spline surface or volume.
    ParameterRangeError
        ``side`` is not a side of it, or ``samples`` < 2.
    """
    if not isinstance(tensor, RationalBSplineSurface | RationalBSplineVolume):
        raise ShapeError(f"tensor must be a RationalBSplineSurface or RationalBSplineVolume, got {type(tensor).__name__}")
    dimension = len(tensor.degrees)
    integer("side", side, 1, 2 * dimension)
    integer("samples", samples, 2)
    axis, high = (side - 1) // 2, side % 2 == 0
    grids = [np.linspace(low, top, samples) for low, top in tensor.domain]
    grids[axis] = np.array([tensor.domain[axis][1 if high else 0]])
    points = tensor(*grids)
    return np.take(points, 0, axis=axis)


def seams(
    tensor: RationalBSplineSurface | RationalBSplineVolume, patch: int = 0, tolerance: float = 1e-12
) -> tuple[tuple[Interface, ...], tuple[tuple[int, int], ...]]:
    """The seams of one patch, and its other sides: ``(interfaces, boundary sides)``.

    Sides :math:`2d + 1` and :math:`2d + 2` are a seam when they are the same points at the same parameters, within
    ``tolerance`` of the patch's size (sampled on 17 points per tangent direction); every other side is a boundary
    side (degenerate ones included, as G+Smo's ``computeTopology`` lists them).

    Raises
    ------
    ShapeError
        ``tensor`` is no B-spline surface or volume.
    ParameterRangeError
        ``patch`` is negative, or ``tolerance`` is not in (0, 1e-3).
    """
    if not isinstance(tensor, RationalBSplineSurface | RationalBSplineVolume):
        raise ShapeError(f"tensor must be a RationalBSplineSurface or RationalBSplineVolume, got {type(tensor).__name__}")
    integer("patch", patch, 0)
    relative_tolerance("tolerance", tolerance, 1e-3)
    dimension = len(tensor.degrees)
    rows = np.asarray(tensor.homogeneous, dtype=float).reshape(-1, 4)
    size = float(np.max(np.ptp(rows[:, :3] / rows[:, 3:], axis=0))) or 1.0  # the control net's extent
    interfaces: list[Interface] = []
    boundaries: list[tuple[int, int]] = []
    for axis in range(dimension):
        low, high = side_points(tensor, 2 * axis + 1, 17), side_points(tensor, 2 * axis + 2, 17)
        if np.max(np.abs(low - high)) <= tolerance * size:
            interfaces.append(Interface(patch, 2 * axis + 1, patch, 2 * axis + 2, True, dimension))
        else:
            boundaries += [(patch, 2 * axis + 1), (patch, 2 * axis + 2)]
    return tuple(interfaces), tuple(boundaries)
