"""The tolerances of the conversions: what :func:`~rbcad.occ.convert.to_native.to_native` accepts and what
:func:`~rbcad.occ.convert.to_nurbs.to_nurbs` calls exact."""

from __future__ import annotations

__all__ = ["MAX_TOLERANCE", "EXACT_TOLERANCE"]

#: the largest relative tolerance :func:`~rbcad.occ.convert.to_native.to_native` accepts (above it, "exact" would mean a visible change).
MAX_TOLERANCE = 1e-3
#: a pcurve or a surface within this of the model's size (relative) is exact: a few ulps of float64 coordinates.
EXACT_TOLERANCE = 1e-12
