r"""Areas and volumes of OpenCascade shapes that do not depend on BRepGProp's weak spots.

``BRepGProp.SurfaceProperties`` on faces bounded by rational B-spline edges
or lying on rational B-spline surfaces is off by 1e-8 .. 4e-3 depending on
``eps`` (in either direction; ``docs/opencascade.md`` §4–5, pinned by
``test_trap_brepgprop_area_of_one_multi_span_rational_edge``), so areas here are
integrated directly:

* a **planar** face: Green's theorem on its boundary,
  :math:`A = \tfrac12\oint (x\,dy - y\,dx)` in the plane's coordinates, each
  edge by Gauss–Legendre quadrature on every interval of continuity;
* any other face (on its natural bounds, as every face rbcad and
  OpenCascade's primitives make): :math:`\iint |S_u \times S_v|\,du\,dv` by
  tensor Gauss–Legendre quadrature on every continuity interval.

Volumes use ``BRepGProp.VolumePropertiesGK`` (Gauss–Kronrod), which measured
1e-15 on the same solids.
"""

from __future__ import annotations

from typing import Any

import numpy as np
from OCP.Bnd import Bnd_Box
from OCP.BRepAdaptor import BRepAdaptor_Curve, BRepAdaptor_Surface
from OCP.BRepBndLib import BRepBndLib
from OCP.BRepGProp import BRepGProp
from OCP.GeomAbs import GeomAbs_C2, GeomAbs_Plane
from OCP.gp import gp_Pnt, gp_Vec
from OCP.GProp import GProp_GProps
from OCP.TopAbs import TopAbs_EDGE, TopAbs_FACE, TopAbs_REVERSED
from OCP.TopExp import TopExp_Explorer

from rbcad.errors import OpenCascadeError
from rbcad.occ._compat import Array1OfReal, topods_edge, topods_face

__all__ = ["face_area", "area", "volume", "box_size", "faces_size", "occ_length", "occ_area", "occ_volume"]

#: Gauss–Legendre points per continuity interval (exact for polynomials of degree 63).
ORDER = 32
_NODES, _WEIGHTS = np.polynomial.legendre.leggauss(ORDER)


def _intervals(adaptor: Any, count: Any, fill: Any, first: float, last: float) -> np.ndarray:

    n = count(GeomAbs_C2)
    if n <= 1:
        return np.array([first, last])
    values = Array1OfReal(1, n + 1)
    fill(values, GeomAbs_C2)
    return np.array([values.Value(i) for i in range(1, n + 2)])


def _gauss(a: float, b: float) -> tuple[np.ndarray, np.ndarray]:
    half = (b - a) / 2
    return a + half * (_NODES + 1), half * _WEIGHTS


def _planar_area(face: Any, plane: Any) -> float:

    position = plane.Position()
    origin = np.array(position.Location().Coord())
    x_axis = np.array(position.XDirection().Coord())
    y_axis = np.array(position.YDirection().Coord())
    total = 0.0
    explorer = TopExp_Explorer(face, TopAbs_EDGE)
    while explorer.More():
        edge = topods_edge(explorer.Current())
        curve = BRepAdaptor_Curve(edge)
        first, last = curve.FirstParameter(), curve.LastParameter()
        breaks = _intervals(curve, curve.NbIntervals, curve.Intervals, first, last)
        contribution = 0.0
        point, tangent = gp_Pnt(), gp_Vec()
        for a, b in zip(breaks[:-1], breaks[1:]):
            ts, ws = _gauss(float(a), float(b))
            for t, w in zip(ts, ws):
                curve.D1(float(t), point, tangent)
                p = np.array(point.Coord()) - origin
                d = np.array(tangent.Coord())
                x, y = p @ x_axis, p @ y_axis
                contribution += w * (x * (d @ y_axis) - y * (d @ x_axis)) / 2
        total += -contribution if edge.Orientation() == TopAbs_REVERSED else contribution
        explorer.Next()
    return abs(total)


def face_area(face: Any) -> float:
    """The area of one face (model units squared), integrated as described in the module docstring."""

    surface = BRepAdaptor_Surface(face)
    if surface.GetType() == GeomAbs_Plane:
        return _planar_area(face, surface.Plane())
    u0, u1 = surface.FirstUParameter(), surface.LastUParameter()
    v0, v1 = surface.FirstVParameter(), surface.LastVParameter()
    ubreaks = _intervals(surface, surface.NbUIntervals, surface.UIntervals, u0, u1)
    vbreaks = _intervals(surface, surface.NbVIntervals, surface.VIntervals, v0, v1)
    point, du, dv = gp_Pnt(), gp_Vec(), gp_Vec()
    total = 0.0
    for ua, ub in zip(ubreaks[:-1], ubreaks[1:]):
        us, uw = _gauss(float(ua), float(ub))
        for va, vb in zip(vbreaks[:-1], vbreaks[1:]):
            vs, vw = _gauss(float(va), float(vb))
            for u, wu in zip(us, uw):
                for v, wv in zip(vs, vw):
                    surface.D1(float(u), float(v), point, du, dv)
                    total += wu * wv * du.Crossed(dv).Magnitude()
    return float(total)


def area(shape: Any) -> float:
    """The total area of every face of ``shape``."""

    total = 0.0
    explorer = TopExp_Explorer(shape, TopAbs_FACE)
    while explorer.More():
        total += face_area(topods_face(explorer.Current()))
        explorer.Next()
    return total


def volume(shape: Any, eps: float = 1e-10) -> float:
    """Volume by ``BRepGProp.VolumePropertiesGK`` (Gauss–Kronrod, adaptive to the relative error ``eps``)."""

    props = GProp_GProps()
    try:
        BRepGProp.VolumePropertiesGK_s(shape, props, eps)
    except Exception as exc:
        raise OpenCascadeError(f"volume integration failed: {type(exc).__name__}: {exc}") from exc
    return float(props.Mass())


def _brepgprop(shape: Any, kind: str) -> float:

    props = GProp_GProps()
    method = {"length": BRepGProp.LinearProperties_s, "area": BRepGProp.SurfaceProperties_s, "volume": BRepGProp.VolumeProperties_s}[kind]
    try:
        method(shape, props)
    except Exception as exc:
        raise OpenCascadeError(f"BRepGProp {kind} failed: {type(exc).__name__}: {exc}") from exc
    return float(props.Mass())


def occ_length(shape: Any) -> float:
    """OpenCascade's own length: ``BRepGProp.LinearProperties`` without eps, as build123d's ``.length`` computes it."""
    return _brepgprop(shape, "length")


def occ_area(shape: Any) -> float:
    """OpenCascade's own area: ``BRepGProp.SurfaceProperties`` without eps (build123d ``.area``, CadQuery ``.Area()``)."""
    return _brepgprop(shape, "area")


def occ_volume(shape: Any) -> float:
    """OpenCascade's own volume: ``BRepGProp.VolumeProperties`` without eps (build123d ``.volume``, CadQuery ``.Volume()``)."""
    return _brepgprop(shape, "volume")


def box_size(shape: Any) -> float:
    """The largest side of the shape's axis-aligned bounding box (0 for a shape with no geometry: its box is void)."""

    box = Bnd_Box()
    BRepBndLib.Add_s(shape, box, False)
    return _largest_side(box)


def faces_size(shape: Any) -> float:
    """The largest side of the bounding box of the shape's faces (:func:`box_size` of the whole shape when it has none).

    What a conversion's exactness is relative to: construction lines and points beside a part do not count
    (trj5_k1-ct-203.stp holds 16 free edges spanning 2,000 km around a 127 mm part, which made a pcurve 1.3e-7 mm
    off its edge "exact" at 1e-12 of the model's size, and the face invalid: its edges' tolerance is 1e-7 mm).
    """

    box = Bnd_Box()
    faces = TopExp_Explorer(shape, TopAbs_FACE)
    if not faces.More():
        return box_size(shape)
    while faces.More():
        BRepBndLib.Add_s(faces.Current(), box, False)
        faces.Next()
    return _largest_side(box)


def _largest_side(box: Any) -> float:
    if box.IsVoid():  # CornerMin would raise Standard_ConstructionError "Bnd_Box is void"
        return 0.0
    low, high = box.CornerMin(), box.CornerMax()
    return float(max(high.X() - low.X(), high.Y() - low.Y(), high.Z() - low.Z()))
