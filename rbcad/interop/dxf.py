r"""rbcad curves as exact DXF ``SPLINE`` entities, written and read by ezdxf.

A DXF ``SPLINE`` holds a NURBS as its degree, the full knot vector, the Euclidean control points and their weights
(group codes 71, 40, 10/20/30, 41), so rbcad's rows :math:`(w_i P_i, w_i)` are divided out (half an ulp per
coordinate) and every weight must be positive; degrees go up to :data:`MAX_DXF_DEGREE` (10: ezdxf's limit).  The
knots are stored as rbcad has them: ``ezdxf.math.BSpline`` (``apply_construction_tool``) would rescale them to
:math:`[0, 1]` (``test_trap_ezdxf_bspline_rescales_the_knots``).  ezdxf writes every double at full precision: the file read back by
``ezdxf.readfile`` has rbcad's knots, weights and points, and its own evaluation (``construction_tool``) agrees with
rbcad's within a few ulps.  Each curve goes on a layer named after its construction.

This is the exact route.  build123d's own ``ExportDXF`` (0.13) is not: it runs every B-spline edge through
``Edge.to_splines()`` (``ShapeCustom.BSplineRestriction``: degree 3, non-rational, tolerance 1e-3) before writing,
so an rbcad circle arrives as a cubic polynomial spline 3.4e-4 mm off a radius of 10 (pinned by
``tests/test_interop_dxf.py``).  For the laser cutter's ``CIRCLE``/``ARC``, convert the shape back to native
circles first (:func:`rbcad.build123d.to_native`) and export that with ``ExportDXF``.
"""

from __future__ import annotations

import os
from collections.abc import Iterable
from pathlib import Path
from typing import Any

import numpy as np

from rbcad._validate import shown
from rbcad.errors import ParameterRangeError, ShapeError
from rbcad.interop._nurbs import as_bspline, euclidean
from rbcad.kernel.bezier import RationalBezier
from rbcad.kernel.bspline import RationalBSpline

__all__ = ["write_dxf", "DXF_VERSION", "MAX_DXF_DEGREE"]

#: the highest degree written: ezdxf's B-spline basis (its compiled ``ezdxf.acc``) takes orders up to 11
MAX_DXF_DEGREE = 10
#: the DXF version written (AutoCAD 2010: SPLINE with weights, read by every current CAD and CAM program)
DXF_VERSION = "R2010"


def _spline(curve: Any) -> tuple[int, list[float], list[tuple[float, float, float]], list[float]]:
    """``(degree, knots, control points, weights)`` of a 2-D or 3-D rbcad curve (2-D in the plane z = 0)."""
    if not isinstance(curve, RationalBezier | RationalBSpline):
        raise ShapeError(f"write_dxf takes RationalBezier or RationalBSpline curves, got {type(curve).__name__}")
    if curve.dim not in (2, 3):
        raise ShapeError(f"a DXF SPLINE is 2-D or 3-D; this curve has d = {curve.dim}")
    if curve.degree > MAX_DXF_DEGREE:
        raise ShapeError(
            f"degree must be <= {MAX_DXF_DEGREE} for a DXF SPLINE written by ezdxf (its basis takes orders up to 11), got {curve.degree}"
        )
    spline = as_bspline(curve)
    points, weights = euclidean(np.asarray(spline.float_homogeneous, dtype=float), "in a DXF SPLINE", "curve")
    if points.shape[1] == 2:
        points = np.c_[points, np.zeros(len(points))]
    return (
        spline.degree,
        [float(k) for k in spline.knots],
        [(float(p[0]), float(p[1]), float(p[2])) for p in points],
        [float(w) for w in weights],
    )


def write_dxf(objects: Iterable[tuple[str, Any]] | dict[str, Any], path: str | os.PathLike[str]) -> Path:
    """Write ``(layer name, curve)`` pairs (or ``{name: curve}``) to a DXF file as exact rational ``SPLINE``s, atomically.

    Raises
    ------
    ParameterRangeError
        Nothing to write, or an empty layer name.
    ShapeError, WriteError
        A curve a DXF SPLINE cannot hold (a weight <= 0, not 2-D / 3-D); the file cannot be written (nothing is left
        half-written).
    """
    import ezdxf
    from ezdxf.entities import Spline

    from rbcad._files import atomic_path

    pairs = list(objects.items()) if isinstance(objects, dict) else list(objects)
    if not pairs:
        raise ParameterRangeError("objects must hold at least one (layer name, curve) pair, got none")
    document = ezdxf.new(DXF_VERSION)
    space = document.modelspace()
    for name, curve in pairs:
        if not isinstance(name, str) or not name.strip():
            raise ParameterRangeError(f"a layer name must be a non-empty string, got {shown(name)}")
        degree, knots, points, weights = _spline(curve)
        if name not in document.layers:
            document.layers.add(name)
        entity = space.add_spline(dxfattribs={"layer": name})
        entity.dxf.degree = degree
        # set as they are, not through ezdxf.math.BSpline, which rescales the knots to [0, 1] (pinned)
        entity.control_points = points
        entity.knots = knots
        entity.weights = weights
        entity.dxf.flags = entity.dxf.flags | Spline.RATIONAL
    with atomic_path(path) as temporary:
        document.saveas(temporary)
    return Path(path)
