"""CadQuery's draft prisms on rbcad profiles: ``cutThruAll``, ``cutBlind("last")`` and ``extrude(taper=...)``.

CadQuery calls ``BRepFeat_MakeDPrism`` and ``LocOpe_DPrism`` from ``cadquery.occ_impl.shapes``; on a face bounded
by one closed B-spline edge (rbcad's circles) OpenCascade ends the process there (docs/opencascade.md §14).
:func:`register` (run on ``import rbcad.cadquery``) puts :func:`rbcad.occ.evolved.guarded` constructors in their
place: the profile's closed B-spline edges are cut in three first, as OpenCascade cuts its own circles.
"""

from __future__ import annotations

import cadquery.occ_impl.shapes as shapes

from rbcad.occ.evolved import guard

__all__ = ["register"]


def register() -> None:
    """Guard CadQuery's two draft-prism constructors (once; a second call changes nothing)."""
    guard(shapes)
