"""rbcad curves as build123d edges, wires and builder/algebra objects (the ``build123d`` extra).

* :func:`to_edge` / :func:`to_edges` / :func:`to_wire`: exact OpenCascade
  rational B-spline edges placed on a build123d ``Plane``.
* :class:`RationalArc` and :class:`RationalCircle`: objects in the style of
  build123d's ``CenterArc`` (subclasses of ``BaseEdgeObject``), usable in
  builder mode (``with BuildLine(): RationalCircle(10)``) and algebra mode
  (``edge = RationalCircle(10)``).  Angles are in **degrees**, as everywhere
  in build123d.

Example::

    from build123d import BuildLine, BuildSketch, make_face, extrude
    from rbcad.build123d import RationalCircle

    with BuildSketch() as disc:
        with BuildLine():
            RationalCircle(10, degree=6)
        make_face()
"""

from __future__ import annotations

import math
from typing import Any

from build123d import BaseEdgeObject, Edge, Face, Mode, Plane, Vector, Wire

from rbcad import circles
from rbcad._validate import finite_float, integer, positive_float
from rbcad.errors import OpenCascadeError, ParameterRangeError, ShapeError
from rbcad.kernel.curve import RationalCurve
from rbcad.occ.curves import to_topods_edge

__all__ = ["to_edge", "to_edges", "to_wire", "to_face", "RationalArc", "RationalCircle", "circle_curve", "arc_curve"]


def _placed(curve: RationalCurve, plane: Plane) -> RationalCurve:
    if not isinstance(plane, Plane):
        raise ShapeError(f"plane must be a build123d Plane, got {type(plane).__name__}")
    if curve.dim == 2:
        o, x, z = plane.origin, plane.x_dir, plane.z_dir
        return curve.place((o.X, o.Y, o.Z), (z.X, z.Y, z.Z), (x.X, x.Y, x.Z))
    if curve.dim == 3:
        if plane == Plane.XY:
            return curve
        o, x, y, z = plane.origin, plane.x_dir, plane.y_dir, plane.z_dir
        matrix = [[x.X, y.X, z.X, o.X], [x.Y, y.Y, z.Y, o.Y], [x.Z, y.Z, z.Z, o.Z], [0, 0, 0, 1]]
        return curve.transform(matrix)
    raise ShapeError(f"curves for build123d are 2-D or 3-D; this one has d = {curve.dim}")


def to_edge(curve: RationalCurve, plane: Plane = Plane.XY, *, periodic: bool | None = None) -> Edge:
    """One build123d ``Edge`` whose curve is exactly ``curve`` (a 2-D curve is drawn on ``plane``)."""
    return Edge(to_topods_edge(_placed(curve, plane), periodic=periodic))


def to_edges(curve: RationalCurve, plane: Plane = Plane.XY) -> list[Edge]:
    """One ``Edge`` per Bézier span (each a single-span rational B-spline)."""
    return [to_edge(piece, plane) for piece in curve.beziers()]


def to_wire(curve: RationalCurve, plane: Plane = Plane.XY, *, split_spans: bool = False) -> Wire:
    """A ``Wire`` of the curve: one edge, or one edge per Bézier span with ``split_spans``."""
    edges = to_edges(curve, plane) if split_spans else [to_edge(curve, plane)]
    try:
        return Wire(edges)
    except Exception as exc:
        raise OpenCascadeError(f"the edges do not form a wire: {type(exc).__name__}: {exc}") from exc


def to_face(
    outer: RationalCurve, holes: tuple[RationalCurve, ...] | list[RationalCurve] = (), plane: Plane = Plane.XY, *, split_spans: bool = False
) -> Face:
    """A planar ``Face`` bounded by the closed ``outer`` curve, minus ``holes`` (a disc, an annulus, a plate)."""
    from rbcad.occ.faces import planar_face

    return Face(planar_face(_placed(outer, plane), [_placed(h, plane) for h in holes], split_spans=split_spans))


def circle_curve(radius: float, *, degree: int = 2, construction: str | None = None, **params: Any) -> RationalCurve:
    """The planar rbcad curve of a full circle of ``radius`` at the origin starting on +x.

    ``construction`` names a registry entry (``rbcad.circles.registry``) of kind
    "circle"; otherwise :func:`rbcad.circles.circle` of ``degree``.
    """
    from rbcad.circles import registry

    r = positive_float("radius", radius)
    if construction is None:
        return circles.circle(integer("degree", degree, 2, circles.MAX_DEGREE), radius=r, **params)
    entry = registry.get(construction)
    if entry.kind != "circle":
        raise ParameterRangeError(f"construction {construction!r} makes an arc, not a full circle; use RationalArc")
    return entry.build(radius=r, **params)


def arc_curve(radius: float, start_angle: float, arc_size: float, *, degree: int = 2, **params: Any) -> RationalCurve:
    """The planar rbcad arc of ``radius`` from ``start_angle`` over ``arc_size`` degrees (negative: clockwise)."""
    r = positive_float("radius", radius)
    size = finite_float("arc_size", arc_size)
    start = finite_float("start_angle", start_angle)
    if not 0 < abs(size) < 360:
        raise ParameterRangeError(
            f"arc_size must lie in (-360, 0) or (0, 360) degrees, got {arc_size!r}; use RationalCircle for a full circle"
        )
    arc = circles.arc(math.radians(abs(size)), integer("degree", degree, 2, circles.MAX_DEGREE), radius=r, **params)
    if size < 0:
        arc = arc.reversed()
    middle = start + size / 2
    return arc.rotate(math.radians(middle))


class RationalCircle(BaseEdgeObject):
    """Edge object: a full circle as one exact rational B-spline edge.

    Args:
        radius (float): circle radius (> 0)
        degree (int): 2..12 (2 and 3: a spline of arcs; from 5 on one span, positive weights)
        construction (str, optional): a named rbcad construction of kind "circle"
            (e.g. "quartic-circle"), instead of ``degree``
        center (VectorLike): centre, in the builder's plane (algebra mode: global)
        periodic (bool): make the OpenCascade curve periodic (default: clamped)
        mode (Mode, optional): combination mode. Defaults to Mode.ADD
        **params: construction parameters (e.g. ``parametrization="elevated"``)
    """

    def __init__(
        self,
        radius: float,
        degree: int = 2,
        construction: str | None = None,
        center: Any = (0, 0, 0),
        periodic: bool = False,
        mode: Mode = Mode.ADD,
        **params: Any,
    ) -> None:
        curve = circle_curve(radius, degree=degree, construction=construction, **params)
        self.rbcad_curve = curve
        edge = to_edge(curve, Plane(origin=Vector(center)), periodic=periodic)
        super().__init__(edge, mode=mode)


class RationalArc(BaseEdgeObject):
    """Edge object: a circular arc as one exact rational Bézier span (like ``CenterArc``).

    Args:
        center (VectorLike): centre of the arc
        radius (float): radius (> 0)
        start_angle (float): start angle from the x axis, degrees
        arc_size (float): angular size, degrees, in (-360, 360) without 0 (negative: clockwise)
        degree (int): 2..12 (2: arc_size < 180, 3: < 240, otherwise < 360)
        mode (Mode, optional): combination mode. Defaults to Mode.ADD
        **params: e.g. ``parametrization="elevated"``
    """

    def __init__(
        self,
        center: Any,
        radius: float,
        start_angle: float,
        arc_size: float,
        degree: int = 2,
        mode: Mode = Mode.ADD,
        **params: Any,
    ) -> None:
        curve = arc_curve(radius, start_angle, arc_size, degree=degree, **params)
        self.rbcad_curve = curve
        edge = to_edge(curve, Plane(origin=Vector(center)))
        super().__init__(edge, mode=mode)
