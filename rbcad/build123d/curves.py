"""rbcad curves as build123d edges, wires, faces and builder/algebra objects (the ``build123d`` extra).

* :func:`to_edge` / :func:`to_edges` / :func:`to_wire` / :func:`to_face`: exact
  OpenCascade rational B-spline edges (and planar faces) placed on a build123d ``Plane``.
* :class:`RationalCircle` and :class:`RationalArc`: edge objects in the style of
  build123d's ``CenterArc`` (``BaseEdgeObject``), for ``BuildLine`` and algebra mode.
* :class:`RationalDisc`: a sketch object like build123d's ``Circle``
  (``BaseSketchObject``): used directly in ``BuildSketch``, it honours
  ``Locations``/``PolarLocations``/``GridLocations`` and ``mode``.

Angles are in **degrees**, as everywhere in build123d.  The default degree,
:data:`rbcad.constants.DEFAULT_DEGREE` (8), and the default
``representation="measurable"`` were chosen by measurement so that build123d's
own ``.length``, ``.area`` and ``.volume`` are right to ~1e-15
(:mod:`rbcad.occ.representation`); ``degree=2`` or
``construction="quartic-circle"`` give the talk's forms.

Example::

    from build123d import BuildPart, BuildSketch, PolarLocations, Mode, extrude
    from rbcad.build123d import RationalDisc

    with BuildPart() as flange:
        with BuildSketch():
            RationalDisc(50)
            with PolarLocations(35, 6):
                RationalDisc(5, mode=Mode.SUBTRACT)
        extrude(amount=10)
    flange.part.volume   # pi * (50**2 - 6 * 5**2) * 10 to ~1e-15
"""

from __future__ import annotations

import math
from typing import Any

from build123d import Align, BaseEdgeObject, BaseSketchObject, Edge, Face, Mode, Plane, Vector, Wire

from rbcad import circles
from rbcad._validate import degree as valid_degree
from rbcad._validate import finite_float, model_length, shown
from rbcad.constants import DEFAULT_DEGREE
from rbcad.errors import OpenCascadeError, ParameterRangeError, ShapeError
from rbcad.kernel.curve import RationalCurve
from rbcad.occ.curves import to_topods_edge
from rbcad.occ.representation import DEFAULT_REPRESENTATION, edge_curves, one_edge

__all__ = ["to_edge", "to_edges", "to_wire", "to_face", "RationalArc", "RationalCircle", "RationalDisc", "circle_curve", "arc_curve"]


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


def to_edge(
    curve: RationalCurve, plane: Plane = Plane.XY, *, periodic: bool | None = None, representation: str = DEFAULT_REPRESENTATION
) -> Edge:
    """One build123d ``Edge`` whose curve is exactly ``curve`` (a 2-D curve is drawn on ``plane``).

    ``representation``: ``"measurable"`` (default) or ``"as-built"``, see :mod:`rbcad.occ.representation`.
    """
    return Edge(to_topods_edge(_placed(curve, plane), periodic=periodic, representation=representation))


def to_edges(curve: RationalCurve, plane: Plane = Plane.XY, *, representation: str = "per-span") -> list[Edge]:
    """The edges of ``curve``: one per Bézier span, a closed curve of one span three (the default ``"per-span"``), or one (``"measurable"``, ``"as-built"``)."""
    placed = _placed(curve, plane)
    return [Edge(to_topods_edge(piece, representation="as-built")) for piece in edge_curves(placed, representation)]


def to_wire(curve: RationalCurve, plane: Plane = Plane.XY, *, representation: str = DEFAULT_REPRESENTATION) -> Wire:
    """A ``Wire`` of the curve: one edge, or one edge per Bézier span with ``representation="per-span"``."""
    edges = to_edges(curve, plane, representation=representation)
    try:
        return Wire(edges)
    except Exception as exc:
        raise OpenCascadeError(f"the edges do not form a wire: {type(exc).__name__}: {exc}") from exc


def to_face(
    outer: RationalCurve,
    holes: tuple[RationalCurve, ...] | list[RationalCurve] = (),
    plane: Plane = Plane.XY,
    *,
    representation: str = DEFAULT_REPRESENTATION,
) -> Face:
    """A planar ``Face`` bounded by the closed ``outer`` curve, minus ``holes`` (a disc, an annulus, a plate)."""
    from rbcad.occ.faces import planar_face

    return Face(planar_face(_placed(outer, plane), [_placed(h, plane) for h in holes], representation=representation))


def circle_curve(radius: float, *, degree: int = DEFAULT_DEGREE, construction: str | None = None, **params: Any) -> RationalCurve:
    """The planar rbcad curve of a full circle of ``radius`` at the origin starting on +x.

    ``construction`` names a registry entry (``rbcad.circles.registry``) of kind
    "circle"; otherwise :func:`rbcad.circles.circle` of ``degree``.
    """
    from rbcad.circles import registry

    r = model_length("radius", radius)
    if construction is None:
        return circles.circle(valid_degree("degree", degree), radius=r, **params)
    entry = registry.get(construction)
    if entry.kind != "circle":
        raise ParameterRangeError(f"construction {construction!r} makes an arc, not a full circle; use RationalArc")
    return entry.build(radius=r, **params)


def arc_curve(radius: float, start_angle: float, arc_size: float, *, degree: int = DEFAULT_DEGREE, **params: Any) -> RationalCurve:
    """The planar rbcad arc of ``radius`` from ``start_angle`` over ``arc_size`` degrees (negative: clockwise)."""
    r = model_length("radius", radius)
    size = finite_float("arc_size", arc_size)
    start = finite_float("start_angle", start_angle)
    if not 0 < abs(size) < 360:
        raise ParameterRangeError(
            f"arc_size must lie in (-360, 0) or (0, 360) degrees, got {shown(arc_size)}; use RationalCircle for a full circle"
        )
    arc = circles.arc(math.radians(abs(size)), valid_degree("degree", degree), radius=r, **params)
    if size < 0:
        arc = arc.reversed()
    middle = start + size / 2
    return arc.rotate(math.radians(middle))


class RationalCircle(BaseEdgeObject):
    """Edge object: a full circle as one exact rational B-spline edge.

    Args:
        radius (float): circle radius (> 0)
        degree (int): 2..12, default 8 (2 and 3: a spline of arcs; from 5 on one span, positive weights)
        construction (str, optional): a named rbcad construction of kind "circle"
            (e.g. "quartic-circle"), instead of ``degree``
        center (VectorLike): centre, in the builder's plane (algebra mode: global)
        periodic (bool): make the OpenCascade curve periodic (default: clamped)
        representation (str): "measurable" (default: OpenCascade's own length, area and
            volume are right) or "as-built" (the construction's own knots)
        mode (Mode, optional): combination mode. Defaults to Mode.ADD
        **params: construction parameters (e.g. ``parametrization="elevated"``)
    """

    def __init__(
        self,
        radius: float,
        degree: int = DEFAULT_DEGREE,
        construction: str | None = None,
        center: Any = (0, 0, 0),
        periodic: bool = False,
        representation: str = DEFAULT_REPRESENTATION,
        mode: Mode = Mode.ADD,
        **params: Any,
    ) -> None:
        curve = circle_curve(radius, degree=degree, construction=construction, **params)
        self.rbcad_curve = curve
        edge = to_edge(curve, Plane(origin=Vector(center)), periodic=periodic, representation=one_edge(representation))
        super().__init__(edge, mode=mode)


class RationalArc(BaseEdgeObject):
    """Edge object: a circular arc as one exact rational Bézier span (like ``CenterArc``).

    Args:
        center (VectorLike): centre of the arc
        radius (float): radius (> 0)
        start_angle (float): start angle from the x axis, degrees
        arc_size (float): angular size, degrees, in (-360, 360) without 0 (negative: clockwise)
        degree (int): 2..12, default 8 (2: arc_size < 180, 3: < 240, otherwise < 360)
        representation (str): "measurable" (default) or "as-built"
        mode (Mode, optional): combination mode. Defaults to Mode.ADD
        **params: e.g. ``parametrization="elevated"``
    """

    def __init__(
        self,
        center: Any,
        radius: float,
        start_angle: float,
        arc_size: float,
        degree: int = DEFAULT_DEGREE,
        representation: str = DEFAULT_REPRESENTATION,
        mode: Mode = Mode.ADD,
        **params: Any,
    ) -> None:
        curve = arc_curve(radius, start_angle, arc_size, degree=degree, **params)
        self.rbcad_curve = curve
        edge = to_edge(curve, Plane(origin=Vector(center)), representation=one_edge(representation))
        super().__init__(edge, mode=mode)


class RationalDisc(BaseSketchObject):
    """Sketch object: a disc bounded by one exact rational circle (like build123d's ``Circle``).

    Used in ``BuildSketch`` it is placed at every active location
    (``Locations``, ``PolarLocations``, ``GridLocations``) and combined by ``mode``.

    Args:
        radius (float): circle radius (> 0)
        degree (int): 2..12, default 8
        construction (str, optional): a named rbcad construction of kind "circle", instead of ``degree``
        align (Align | tuple[Align, Align], optional): align MIN, CENTER, or MAX of object.
            Defaults to (Align.CENTER, Align.CENTER)
        representation (str): "measurable" (default), "as-built" or "per-span"
        mode (Mode, optional): combination mode. Defaults to Mode.ADD
        **params: construction parameters
    """

    def __init__(
        self,
        radius: float,
        degree: int = DEFAULT_DEGREE,
        construction: str | None = None,
        align: Align | tuple[Align, Align] | None = (Align.CENTER, Align.CENTER),
        representation: str = DEFAULT_REPRESENTATION,
        mode: Mode = Mode.ADD,
        **params: Any,
    ) -> None:
        curve = circle_curve(radius, degree=degree, construction=construction, **params)
        self.rbcad_curve = curve
        self.radius = radius
        super().__init__(to_face(curve, representation=representation), 0, align, mode)


# ``help(RationalDisc.__init__)`` would show the base class's (build123d's ``Compound``) docstring: each object's
# constructor documents its own parameters, which its class docstring lists.
for _object in (RationalCircle, RationalArc, RationalDisc):
    _object.__init__.__doc__ = _object.__doc__
