"""rbcad curves as CadQuery edges, wires and faces (the ``cadquery`` extra).

The same exact OpenCascade rational B-spline edges as :mod:`rbcad.build123d`,
as ``cq.Edge`` / ``cq.Wire`` / ``cq.Face`` objects, placed by centre, normal and
x direction (CadQuery's ``makeCircle`` convention).  Defaults (degree 8,
``representation="measurable"``) make CadQuery's own ``.Length()``,
``.Area()`` and ``.Volume()`` right to ~1e-15 (:mod:`rbcad.occ.representation`)::

    import cadquery as cq
    from rbcad.cadquery import circle_edge

    edge = circle_edge(10)
    solid = cq.Workplane().add(cq.Wire.assembleEdges([edge])).toPending().extrude(5)

For ``Workplane`` chains see :mod:`rbcad.cadquery.workplane` (``cq.Workplane().rationalCircle(10)``).
"""

from __future__ import annotations

import math
from typing import Any

import cadquery as cq

from rbcad import circles
from rbcad._validate import degree as valid_degree
from rbcad._validate import finite_float, model_length, shown
from rbcad.constants import DEFAULT_DEGREE
from rbcad.errors import OpenCascadeError, ParameterRangeError, ShapeError
from rbcad.kernel.curve import RationalCurve
from rbcad.occ.curves import to_topods_edge
from rbcad.occ.representation import DEFAULT_REPRESENTATION, edge_curves

__all__ = ["to_edge", "to_edges", "to_wire", "to_face", "circle_edge", "arc_edge", "circle_curve", "arc_curve"]


def _placed(curve: RationalCurve, center: Any, normal: Any, xdir: Any) -> RationalCurve:
    if curve.dim == 2:
        return curve.place(tuple(center), tuple(normal), tuple(xdir))
    if curve.dim == 3:
        return curve.translate(tuple(center)) if any(float(v) != 0 for v in center) else curve
    raise ShapeError(f"curves for CadQuery are 2-D or 3-D; this one has d = {curve.dim}")


def to_edge(
    curve: RationalCurve,
    center: Any = (0, 0, 0),
    normal: Any = (0, 0, 1),
    xdir: Any = (1, 0, 0),
    *,
    periodic: bool | None = None,
    representation: str = DEFAULT_REPRESENTATION,
) -> cq.Edge:
    """A ``cq.Edge`` on exactly ``curve``; a 2-D curve is drawn on the plane (center, normal, xdir).

    ``representation``: ``"measurable"`` (default) or ``"as-built"``, see :mod:`rbcad.occ.representation`.
    """
    return cq.Edge(to_topods_edge(_placed(curve, center, normal, xdir), periodic=periodic, representation=representation))


def to_edges(
    curve: RationalCurve,
    center: Any = (0, 0, 0),
    normal: Any = (0, 0, 1),
    xdir: Any = (1, 0, 0),
    *,
    representation: str = "per-span",
) -> list[cq.Edge]:
    """The edges of ``curve``: one per Bézier span, a closed curve of one span three (the default ``"per-span"``), or one (``"measurable"``, ``"as-built"``)."""
    placed = _placed(curve, center, normal, xdir)
    return [cq.Edge(to_topods_edge(piece, representation="as-built")) for piece in edge_curves(placed, representation)]


def to_wire(
    curve: RationalCurve,
    center: Any = (0, 0, 0),
    normal: Any = (0, 0, 1),
    xdir: Any = (1, 0, 0),
    *,
    representation: str = DEFAULT_REPRESENTATION,
) -> cq.Wire:
    """A ``cq.Wire`` of one edge (or one edge per span with ``representation="per-span"``)."""
    edges = to_edges(curve, center, normal, xdir, representation=representation)
    try:
        return cq.Wire.assembleEdges(edges)
    except Exception as exc:
        raise OpenCascadeError(f"the edges do not form a wire: {type(exc).__name__}: {exc}") from exc


def to_face(
    outer: RationalCurve,
    holes: Any = (),
    center: Any = (0, 0, 0),
    normal: Any = (0, 0, 1),
    xdir: Any = (1, 0, 0),
    *,
    representation: str = DEFAULT_REPRESENTATION,
) -> cq.Face:
    """A planar ``cq.Face`` bounded by the closed ``outer`` curve, minus ``holes``."""
    from rbcad.occ.faces import planar_face

    placed = [_placed(c, center, normal, xdir) for c in [outer, *holes]]
    return cq.Face(planar_face(placed[0], placed[1:], representation=representation))


def circle_curve(radius: float, *, degree: int = DEFAULT_DEGREE, **params: Any) -> RationalCurve:
    """The planar rbcad circle of ``radius`` about the origin, starting on +x."""
    r = model_length("radius", radius)
    return circles.circle(valid_degree("degree", degree), radius=r, **params)


def arc_curve(radius: float, angle1: float = 0.0, angle2: float = 90.0, *, degree: int = DEFAULT_DEGREE, **params: Any) -> RationalCurve:
    """The planar rbcad arc of ``radius`` about the origin, counter-clockwise from ``angle1`` to ``angle2`` degrees."""
    r = model_length("radius", radius)
    a1, a2 = finite_float("angle1", angle1), finite_float("angle2", angle2)
    size = (a2 - a1) % 360.0
    if size == 0:
        raise ParameterRangeError(
            f"angle2 - angle1 must not be a multiple of 360 degrees, got {shown(angle1)}, {angle2!r}; use circle_edge"
        )
    arc = circles.arc(math.radians(size), valid_degree("degree", degree), radius=r, **params)
    return arc.rotate(math.radians(a1 + size / 2))


def circle_edge(
    radius: float,
    center: Any = (0, 0, 0),
    normal: Any = (0, 0, 1),
    *,
    degree: int = DEFAULT_DEGREE,
    xdir: Any = (1, 0, 0),
    representation: str = DEFAULT_REPRESENTATION,
    **params: Any,
) -> cq.Edge:
    """A full circle of ``radius`` as one exact rational edge (like ``cq.Edge.makeCircle``)."""
    return to_edge(circle_curve(radius, degree=degree, **params), center, normal, xdir, representation=representation)


def arc_edge(
    radius: float,
    center: Any = (0, 0, 0),
    normal: Any = (0, 0, 1),
    angle1: float = 0.0,
    angle2: float = 90.0,
    *,
    degree: int = DEFAULT_DEGREE,
    xdir: Any = (1, 0, 0),
    representation: str = DEFAULT_REPRESENTATION,
    **params: Any,
) -> cq.Edge:
    """A counter-clockwise arc from ``angle1`` to ``angle2`` degrees (CadQuery's ``makeCircle`` angles)."""
    return to_edge(arc_curve(radius, angle1, angle2, degree=degree, **params), center, normal, xdir, representation=representation)
