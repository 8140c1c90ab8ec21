r"""rbcad curves and surfaces as Rhino's ``NurbsCurve``/``NurbsSurface`` (rhino3dm, McNeel's openNURBS), and ``.3dm`` files.

openNURBS keeps rational control points homogeneous, as rbcad does: ``Point4d(w x, w y, w z, w)`` (measured: a
quarter circle set that way evaluates on the circle).  Its knot vector drops the two superfluous end knots of the
textbook vector (:math:`n + p - 1` knots for :math:`n` poles of degree :math:`p`), so rbcad's flat knots
:math:`t_0 \dots t_{n+p}` become :math:`t_1 \dots t_{n+p-1}`.  A 2-D rbcad curve lies in the plane z = 0.

:func:`write_3dm` puts every object on a layer named after its construction (``"quintic circle"``, or the name
given), writes through ``File3dm.Write`` (version 8) atomically, and :func:`read_3dm` reads with ``File3dm.Read``.
"""

from __future__ import annotations

import os
from collections.abc import Iterable
from pathlib import Path
from typing import Any

import numpy as np

from rbcad._validate import shown
from rbcad.errors import ParameterRangeError, ShapeError, WriteError
from rbcad.interop._nurbs import as_bspline, as_bspline_surface
from rbcad.kernel.bezier import RationalBezier
from rbcad.kernel.bspline import RationalBSpline
from rbcad.kernel.surface import RationalBezierSurface, RationalBSplineSurface

__all__ = ["to_rhino", "write_3dm", "read_3dm", "ARCHIVE_VERSION"]

#: the .3dm archive version written (Rhino 8)
ARCHIVE_VERSION = 8


def _rhino3dm() -> Any:
    try:
        import rhino3dm
    except ImportError as exc:  # an optional extra
        raise ShapeError("rhino3dm is not installed: pip install 'rbcad[exchange]'") from exc
    return rhino3dm


def _lifted(rows: np.ndarray) -> np.ndarray:
    """Homogeneous 3-D rows ``(w x, w y, w z, w)`` of 2-D or 3-D ones."""
    if rows.shape[-1] == 3:
        return np.concatenate([rows[..., :2], np.zeros(rows.shape[:-1] + (1,)), rows[..., 2:]], axis=-1)
    return rows


def to_rhino(obj: Any) -> Any:
    """A ``rhino3dm.NurbsCurve`` (2-D or 3-D rbcad curve) or ``rhino3dm.NurbsSurface`` (``RationalBezierSurface`` or ``RationalBSplineSurface``).

    Raises
    ------
    ShapeError
        ``obj`` is none of these (or not 2-D / 3-D), rhino3dm is not installed, or openNURBS calls the result invalid.
    """
    rhino3dm = _rhino3dm()
    if isinstance(obj, RationalBezier | RationalBSpline):
        if obj.dim not in (2, 3):
            raise ShapeError(f"a Rhino NurbsCurve holds 2-D and 3-D curves; this one has d = {obj.dim}")
        spline = as_bspline(obj)
        rows = _lifted(np.asarray(spline.float_homogeneous, dtype=float))
        knots = np.asarray(spline.knots, dtype=float)[1:-1]
        curve = rhino3dm.NurbsCurve(3, True, spline.degree + 1, len(rows))
        for i, (x, y, z, w) in enumerate(rows):
            curve.Points[i] = rhino3dm.Point4d(float(x), float(y), float(z), float(w))
        for i, k in enumerate(knots):
            curve.Knots[i] = float(k)
        result = curve
    elif isinstance(obj, RationalBezierSurface | RationalBSplineSurface):
        patch = as_bspline_surface(obj)
        rows = np.asarray(patch.homogeneous, dtype=float)
        (p, q), (count_u, count_v) = patch.degrees, rows.shape[:2]
        surface = rhino3dm.NurbsSurface.Create(3, True, p + 1, q + 1, count_u, count_v)
        for i in range(count_u):
            for j in range(count_v):
                x, y, z, w = (float(v) for v in rows[i, j])
                surface.Points[i, j] = rhino3dm.Point4d(x, y, z, w)
        for target, knots in ((surface.KnotsU, patch.knots[0]), (surface.KnotsV, patch.knots[1])):
            for i, k in enumerate(np.asarray(knots, dtype=float)[1:-1]):  # openNURBS drops the first and last knot
                target[i] = float(k)
        result = surface
    else:
        raise ShapeError(f"to_rhino takes an rbcad curve, RationalBezierSurface or RationalBSplineSurface, got {type(obj).__name__}")
    if not result.IsValid:
        raise ShapeError(f"openNURBS calls the converted {type(obj).__name__} invalid")
    return result


def write_3dm(objects: Iterable[tuple[str, Any]] | dict[str, Any], path: str | os.PathLike[str]) -> Path:
    """Write ``(layer name, curve or surface)`` pairs (or a ``{name: object}`` dict) to a ``.3dm`` file, one layer per
    name, each object named after it; atomically.

    Raises
    ------
    ParameterRangeError
        Nothing to write, or an empty layer name.
    ShapeError, WriteError
        An object Rhino cannot hold; the file cannot be written (nothing is left half-written).
    """
    from rbcad._files import atomic_path

    rhino3dm = _rhino3dm()
    pairs = list(objects.items()) if isinstance(objects, dict) else list(objects)
    if not pairs:
        raise ParameterRangeError("objects must hold at least one (layer name, curve or surface) pair, got none")
    model = rhino3dm.File3dm()
    layers: dict[str, int] = {}
    for name, obj in pairs:
        if not isinstance(name, str) or not name.strip():
            raise ParameterRangeError(f"a layer name must be a non-empty string, got {shown(name)}")
        geometry = to_rhino(obj)
        if name not in layers:
            layers[name] = model.Layers.AddLayer(name, (0, 0, 0, 255))
        attributes = rhino3dm.ObjectAttributes()
        attributes.LayerIndex = layers[name]
        attributes.Name = name
        if isinstance(geometry, rhino3dm.NurbsCurve):
            model.Objects.AddCurve(geometry, attributes)
        else:
            model.Objects.AddSurface(geometry, attributes)
    with atomic_path(path) as temporary:
        if not model.Write(str(temporary), ARCHIVE_VERSION):
            raise WriteError(f"rhino3dm could not write {os.fspath(path)!r}")
    return Path(path)


def read_3dm(path: str | os.PathLike[str]) -> list[tuple[str, Any]]:
    """``(layer name, geometry)`` of every object in a ``.3dm`` file, read by ``rhino3dm.File3dm.Read``.

    Raises
    ------
    ParameterRangeError
        ``path`` is not a file that rhino3dm can read.
    """
    rhino3dm = _rhino3dm()
    name = os.fspath(path)
    model = rhino3dm.File3dm.Read(name) if Path(name).is_file() else None
    if model is None:
        raise ParameterRangeError(f"path must name a .3dm file that rhino3dm can read, got {shown(name)}")
    layers = [model.Layers[i].Name for i in range(len(model.Layers))]
    return [(layers[item.Attributes.LayerIndex], item.Geometry) for item in model.Objects]
