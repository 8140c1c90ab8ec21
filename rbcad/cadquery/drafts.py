"""CadQuery's draft prisms on rbcad profiles: ``cutThruAll``, ``cutBlind("last")`` and ``extrude(taper=...)``.

CadQuery calls ``BRepFeat_MakeDPrism`` and ``LocOpe_DPrism`` from ``cadquery.occ_impl.shapes``; on a face bounded
by one closed B-spline edge (rbcad's circles) OpenCascade ends the process there (docs/opencascade.md §14).
:func:`register` (run on ``import rbcad.cadquery``) puts :func:`rbcad.occ.evolved.guarded` constructors in their
place: the profile's closed B-spline edges are cut in three first, as OpenCascade cuts its own circles.
"""

from __future__ import annotations

import cadquery.occ_impl.shapes as shapes

from rbcad.occ.evolved import guarded

__all__ = ["register"]


def register() -> None:
    """Guard CadQuery's two draft-prism constructors (once; a second call changes nothing)."""
    if not getattr(shapes.BRepFeat_MakeDPrism, "rbcad_guarded", False):
        shapes.BRepFeat_MakeDPrism = _marked(guarded(shapes.BRepFeat_MakeDPrism, 1))
    if not getattr(shapes.LocOpe_DPrism, "rbcad_guarded", False):
        shapes.LocOpe_DPrism = _marked(guarded(shapes.LocOpe_DPrism, 0))


def _marked(call: object) -> object:
    call.rbcad_guarded = True  # type: ignore[attr-defined]
    return call
