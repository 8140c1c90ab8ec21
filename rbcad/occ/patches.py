r"""A shape's faces as untrimmed NURBS patches with their multi-patch topology (:mod:`rbcad.kernel.multipatch`).

Isogeometric codes (G+Smo, splipy/IFEM) take a solid's boundary, or a surface, as tensor-product patches joined
side to side, with no trimming.  :func:`multipatch` reads every face of an all-NURBS shape (what ``to_nurbs``
makes; rbcad's own NURBS solids) as such a patch:

* the face's ``Geom_BSplineSurface`` in the model's frame (``BRepAdaptor_Surface.BSpline``: its location applied),
  periodic directions clamped (:func:`rbcad.occ.surfaces.bspline_surface`);
* the patch oriented like the face: a ``REVERSED`` face's u direction is reversed
  (:math:`\hat S(u, v) = S(a + b - u, v)`, knots :math:`a + b - U` reversed), so every patch's
  :math:`S_u \times S_v` points out of the solid;
* untrimmed: one wire, the face's parameter box the surface's whole domain, every edge's pcurve on one side
  (within :math:`10^{-7}` of the box: to_nurbs's pcurves are exact or fitted far closer) and every side reached;
  otherwise a :class:`~rbcad.errors.ShapeError` names the face (a plate's face with holes is no patch);
* sides joined through the shared edges: two faces on one edge make an :class:`~rbcad.kernel.multipatch.Interface`
  (one face twice: its seam), a degenerated edge a degenerate side, an edge of one face a boundary side.  A side
  must meet one other side whole (G+Smo's interfaces join whole sides).
"""

from __future__ import annotations

from typing import Any

import numpy as np
from OCP.BRep import BRep_Tool
from OCP.BRepAdaptor import BRepAdaptor_Surface
from OCP.BRepTools import BRepTools
from OCP.Geom import Geom_BezierSurface, Geom_BSplineSurface
from OCP.GeomAbs import GeomAbs_BSplineSurface
from OCP.TopAbs import TopAbs_EDGE, TopAbs_FACE, TopAbs_FORWARD, TopAbs_REVERSED, TopAbs_WIRE
from OCP.TopExp import TopExp, TopExp_Explorer

from rbcad.errors import ShapeError
from rbcad.kernel.multipatch import SIDE_NAMES, Interface, MultiPatch, side_points
from rbcad.kernel.surface import RationalBSplineSurface
from rbcad.occ._compat import IndexedMapOfShape, topods_edge, topods_face
from rbcad.occ.shapes import distinct, face_bounds, face_surface, pcurves_of, unwrap
from rbcad.occ.surfaces import bspline_surface

__all__ = ["multipatch", "refuse_trimmed"]

#: Largest distance of a side's pcurve from the parameter box, relative to the box's size.
SIDE_TOLERANCE = 1e-7


def _reversed_in_u(surface: RationalBSplineSurface) -> RationalBSplineSurface:
    knots_u, knots_v = surface.knots
    flipped = (knots_u[0] + knots_u[-1]) - knots_u[::-1]
    return RationalBSplineSurface(surface.degrees, surface.homogeneous[::-1], flipped, knots_v)


def _side(uv: np.ndarray, box: tuple[float, float, float, float], face: int) -> int:
    u0, u1, v0, v1 = box
    tol_u, tol_v = SIDE_TOLERANCE * (u1 - u0), SIDE_TOLERANCE * (v1 - v0)
    for side, (column, value, tol) in enumerate(((0, u0, tol_u), (0, u1, tol_u), (1, v0, tol_v), (1, v1, tol_v)), start=1):
        if np.all(np.abs(uv[:, column] - value) <= tol):
            return side
    raise ShapeError(
        f"face {face} is trimmed: an edge's pcurve runs inside its surface's domain, not along a side "
        "(a multi-patch holds untrimmed faces only)"
    )


def _wires(face: Any) -> int:

    wires, count = TopExp_Explorer(face, TopAbs_WIRE), 0
    while wires.More():
        count += 1
        wires.Next()
    return count


def refuse_trimmed(shape: Any) -> None:
    """Raise for the first face of ``shape`` that cannot become an untrimmed patch, before any conversion.

    :func:`rbcad.occ.convert.to_nurbs.to_nurbs` builds each new surface on its face's parameter box
    (:func:`rbcad.occ.shapes.face_bounds`) and keeps a B-spline surface's own domain, so a face converts to a patch
    exactly when it has one wire, a B-spline face's box is its surface's domain, and every edge's pcurve runs along a
    side of the box, each side reached: what :func:`multipatch` asks of the result, read from the input (a few
    milliseconds per face, no conversion).

    Raises
    ------
    ShapeError
        Naming the face (its index among the distinct placed faces) and why it is trimmed.
    """

    for k, face in enumerate(distinct(unwrap(shape), TopAbs_FACE, located=True)):
        count = _wires(face)
        if count != 1:
            raise ShapeError(f"face {k} is trimmed: it has {count} wires (a patch has one, its four sides)")
        forward = topods_face(face.Oriented(TopAbs_FORWARD))
        box = face_bounds(forward)
        surface = face_surface(forward)
        if isinstance(surface, (Geom_BSplineSurface, Geom_BezierSurface)):
            domain = surface.Bounds()
            span = (domain[1] - domain[0], domain[3] - domain[2])
            if any(abs(x - y) > SIDE_TOLERANCE * span[i // 2] for i, (x, y) in enumerate(zip(box, domain, strict=True))):
                raise ShapeError(f"face {k} is trimmed: its parameter box {box} is not its surface's domain {tuple(domain)}")
        reached: set[int] = set()
        for _, pcurve, first, last in pcurves_of(forward):
            if pcurve is None:
                raise ShapeError(f"face {k} has an edge without a pcurve: it cannot be read as a patch")
            reached.add(_side(np.array([pcurve.Value(t).Coord() for t in np.linspace(first, last, 7)]), box, k))
        if reached != {1, 2, 3, 4}:
            missing = ", ".join(SIDE_NAMES[s] for s in sorted({1, 2, 3, 4} - reached))
            raise ShapeError(f"face {k} is trimmed: no edge runs along its {missing} side")


def multipatch(shape: Any) -> MultiPatch:
    """Every face of ``shape`` as an untrimmed patch, with interfaces, boundaries and degenerate sides.

    Raises
    ------
    ShapeError
        A face is not a B-spline surface (convert with :func:`rbcad.occ.convert.to_nurbs.to_nurbs` first), is trimmed, or
        has a side shared in part with several faces; an edge is shared by more than two faces.
    """
    root = unwrap(shape)
    edges = IndexedMapOfShape()
    TopExp.MapShapes_s(root, TopAbs_EDGE, edges)
    faces = distinct(root, TopAbs_FACE, located=True)
    if not faces:
        raise ShapeError("shape has no faces: a multi-patch needs at least one")
    surfaces: list[RationalBSplineSurface] = []
    on_edge: dict[int, list[tuple[int, int]]] = {}
    degenerate: set[tuple[int, int]] = set()
    for k, face in enumerate(faces):
        surface = _untrimmed_surface(face, k)
        flip = face.Orientation() == TopAbs_REVERSED
        _read_sides(face, k, surface, flip, edges, on_edge, degenerate)
        surfaces.append(_reversed_in_u(surface) if flip else surface)
    return _joined(surfaces, on_edge, degenerate)


def _untrimmed_surface(face: Any, k: int) -> RationalBSplineSurface:
    """Face ``k``'s B-spline surface in the model's frame, or a ShapeError: not a B-spline, or trimmed (its parameter
    box is not the surface's domain, or it has more than one wire)."""
    adaptor = BRepAdaptor_Surface(face)
    if adaptor.GetType() != GeomAbs_BSplineSurface:
        raise ShapeError(f"face {k} is not a B-spline surface ({adaptor.GetType()}): convert the shape with to_nurbs first")
    surface = bspline_surface(adaptor.BSpline())
    (a, b), (c, d) = surface.domain
    box = tuple(float(x) for x in BRepTools.UVBounds_s(face))
    span = (b - a, d - c)
    if any(abs(x - y) > SIDE_TOLERANCE * span[i // 2] for i, (x, y) in enumerate(zip(box, (a, b, c, d), strict=True))):
        raise ShapeError(f"face {k} is trimmed: its parameter box {box} is not its surface's domain {(a, b, c, d)}")
    wires = TopExp_Explorer(face, TopAbs_WIRE)
    count = 0
    while wires.More():
        count += 1
        wires.Next()
    if count != 1:
        raise ShapeError(f"face {k} is trimmed: it has {count} wires (a patch has one, its four sides)")
    return surface


def _read_sides(
    face: Any,
    k: int,
    surface: RationalBSplineSurface,
    flip: bool,
    edges: Any,
    on_edge: dict[int, list[tuple[int, int]]],
    degenerate: set[tuple[int, int]],
) -> None:
    """The side of patch ``k`` each edge of ``face`` runs along (u reversed when ``flip``), into ``on_edge`` (by the
    edge's index in ``edges``) or ``degenerate``; a ShapeError when a side has no edge."""
    (a, b), (c, d) = surface.domain
    reached: set[int] = set()
    explorer = TopExp_Explorer(face, TopAbs_EDGE)
    while explorer.More():
        edge = topods_edge(explorer.Current())
        pcurve = BRep_Tool.CurveOnSurface_s(edge, face, 0.0, 0.0)
        if pcurve is None:
            raise ShapeError(f"face {k} has an edge without a pcurve: it cannot be read as a patch")
        first, last = BRep_Tool.Range_s(edge, face)
        uv = np.array([[(p := pcurve.Value(t)).X(), p.Y()] for t in np.linspace(first, last, 7)])
        side = _side(uv, (a, b, c, d), k)
        if flip and side in (1, 2):
            side = 3 - side
        reached.add(side)
        if BRep_Tool.Degenerated_s(edge):
            degenerate.add((k, side))
        else:
            entry = on_edge.setdefault(edges.FindIndex(edge), [])
            if (k, side) not in entry:
                entry.append((k, side))
        explorer.Next()
    if reached != {1, 2, 3, 4}:
        missing = ", ".join(SIDE_NAMES[s] for s in sorted({1, 2, 3, 4} - reached))
        raise ShapeError(f"face {k} is trimmed: no edge runs along its {missing} side")


def _joined(
    surfaces: list[RationalBSplineSurface], on_edge: dict[int, list[tuple[int, int]]], degenerate: set[tuple[int, int]]
) -> MultiPatch:
    partner: dict[tuple[int, int], set[tuple[int, int] | None]] = {}
    for sides in on_edge.values():
        if len(sides) > 2:
            raise ShapeError(f"an edge is shared by {len(sides)} patch sides {sides}: a multi-patch joins two at most")
        if len(sides) == 1:
            partner.setdefault(sides[0], set()).add(None)
        else:
            first, second = sides
            partner.setdefault(first, set()).add(second)
            partner.setdefault(second, set()).add(first)
    interfaces: list[Interface] = []
    boundaries: list[tuple[int, int]] = []
    for key in sorted(partner):
        others = partner[key]
        if len(others) != 1:
            raise ShapeError(
                f"patch {key[0]}'s {SIDE_NAMES[key[1]]} side meets several sides {sorted(others, key=str)}: G+Smo interfaces join whole sides"
            )
        other = next(iter(others))
        if other is None:
            if key not in degenerate:
                boundaries.append(key)
        elif key < other:
            ends, other_ends = side_points(surfaces[key[0]], key[1], 2), side_points(surfaces[other[0]], other[1], 2)
            same = np.linalg.norm(ends[0] - other_ends[0]) <= np.linalg.norm(ends[0] - other_ends[1])
            interfaces.append(Interface(key[0], key[1], other[0], other[1], bool(same)))
    return MultiPatch(tuple(surfaces), tuple(interfaces), tuple(boundaries), tuple(sorted(degenerate)))
