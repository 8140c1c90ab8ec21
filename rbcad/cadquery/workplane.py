"""``cq.Workplane.rationalCircle``: an exact rational circle in a CadQuery chain (CadQuery's plugin style).

Importing :mod:`rbcad.cadquery` adds the method to ``cq.Workplane``; like
``Workplane.circle`` it makes one closed wire at every point on the stack
(``pushPoints``, ``polarArray``, ``rarray``, vertices …), pending for
``extrude``, ``cutBlind``, ``revolve`` and the rest::

    import cadquery as cq
    import rbcad.cadquery  # noqa: F401  (registers the method)

    flange = (
        cq.Workplane().rationalCircle(50).extrude(10)
        .faces(">Z").workplane().polarArray(35, 0, 360, 6).rationalCircle(5).cutBlind(-10)
    )
    flange.val().Volume()   # pi * (50**2 - 6 * 5**2) * 10 to ~1e-15

``cutThruAll``, ``cutBlind("last")`` and ``extrude(taper=...)`` run too (``import rbcad.cadquery`` guards the
OpenCascade algorithm behind them, which ends the process on one closed B-spline edge: :mod:`rbcad.cadquery.drafts`,
docs/opencascade.md §14), but OpenCascade approximates their new edges: ``cutThruAll`` here is ~3e-9 off.
"""

from __future__ import annotations

from typing import Any, TypeVar

import cadquery as cq

from rbcad.cadquery.curves import circle_curve, to_wire
from rbcad.constants import DEFAULT_DEGREE
from rbcad.occ.representation import DEFAULT_REPRESENTATION

__all__ = ["rational_circle", "register"]

T = TypeVar("T", bound=cq.Workplane)


def rational_circle(
    self: T,
    radius: float,
    forConstruction: bool = False,
    *,
    degree: int = DEFAULT_DEGREE,
    representation: str = DEFAULT_REPRESENTATION,
    **params: Any,
) -> T:
    """Make an exact rational circle of ``radius`` for each item on the stack (as ``Workplane.circle`` does).

    ``degree`` (2..12, default 8), ``representation`` and construction ``params`` as in
    :func:`rbcad.cadquery.circle_edge`.
    """
    wire = to_wire(circle_curve(radius, degree=degree, **params), representation=representation)
    wire.forConstruction = forConstruction
    return self.eachpoint(lambda location: wire.moved(location), True)


def register() -> None:
    """Add ``rationalCircle`` to ``cq.Workplane`` (done on ``import rbcad.cadquery``)."""
    cq.Workplane.rationalCircle = rational_circle
