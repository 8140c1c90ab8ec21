"""build123d's draft prisms on rbcad profiles: ``extrude(taper=...)`` and tapered ``extrude(until=...)``.

build123d calls ``LocOpe_DPrism`` and ``BRepFeat_MakeDPrism`` from ``build123d.topology.three_d``; on a face bounded
by one closed B-spline edge (rbcad's circles) OpenCascade ends the process there (docs/opencascade.md §14).
:func:`register` (run on ``import rbcad.build123d``) puts :func:`rbcad.occ.evolved.guarded` constructors in their
place: the profile's closed B-spline edges are cut in three first, as OpenCascade cuts its own circles.
"""

from __future__ import annotations

import build123d.topology.three_d as three_d

from rbcad.occ.evolved import guard

__all__ = ["register"]


def register() -> None:
    """Guard build123d's two draft-prism constructors (once; a second call changes nothing)."""
    guard(three_d)
