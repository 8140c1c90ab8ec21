"""rbcad solids as ``cq.Solid`` objects (the ``cadquery`` extra)."""

from __future__ import annotations

from typing import Any

import cadquery as cq

from rbcad._validate import shown
from rbcad.errors import ParameterRangeError
from rbcad.occ import solids as _solids

__all__ = ["solid"]


def solid(kind: str, *args: Any, **options: Any) -> cq.Solid:
    """An rbcad solid as a ``cq.Solid``: ``kind`` is one of cylinder, cone, sphere, torus, washer, elbow,
    plate_with_holes (the functions of :mod:`rbcad.occ.solids`, same arguments)."""
    builders = {name: getattr(_solids, name) for name in ("cylinder", "cone", "sphere", "torus", "washer", "elbow", "plate_with_holes")}
    if kind not in builders:
        raise ParameterRangeError(f"kind must be one of {', '.join(builders)}, got {shown(kind)}")
    return cq.Solid(builders[kind](*args, **options))
