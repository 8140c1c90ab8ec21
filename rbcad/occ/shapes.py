"""Unwrapping build123d / CadQuery shapes to OCP ``TopoDS_Shape`` and walking their edges."""

from __future__ import annotations

from collections.abc import Iterator
from typing import Any, NamedTuple

import numpy as np
from OCP.Bnd import Bnd_Box2d
from OCP.BndLib import BndLib_Add2dCurve
from OCP.BRep import BRep_Builder, BRep_Tool
from OCP.BRepBuilderAPI import BRepBuilderAPI_Copy
from OCP.BRepCheck import BRepCheck_Analyzer
from OCP.BRepTools import BRepTools
from OCP.Geom import Geom_BezierCurve, Geom_BSplineCurve, Geom_RectangularTrimmedSurface, Geom_TrimmedCurve
from OCP.Geom2d import Geom2d_TrimmedCurve
from OCP.ShapeCustom import ShapeCustom
from OCP.ShapeFix import ShapeFix_ShapeTolerance
from OCP.TopAbs import TopAbs_EDGE, TopAbs_FACE, TopAbs_FORWARD, TopAbs_REVERSED, TopAbs_SHELL, TopAbs_SOLID, TopAbs_VERTEX, TopAbs_WIRE
from OCP.TopExp import TopExp, TopExp_Explorer
from OCP.TopLoc import TopLoc_Location
from OCP.TopoDS import TopoDS_Compound, TopoDS_Shape

from rbcad.errors import OpenCascadeError, ShapeError
from rbcad.occ._compat import (
    IndexedMapOfShape,
    ListOfShape,
    box2d_bounds,
    topods_edge,
    topods_face,
    topods_shell,
    topods_solid,
    topods_vertex,
    topods_wire,
)

__all__ = [
    "unwrap",
    "shapes_of",
    "unwrap_face",
    "working_copy",
    "edges_of",
    "distinct",
    "compound",
    "shape_list",
    "untrimmed_curve",
    "has_spline_edge",
    "placed",
    "stored_pcurves",
    "is_valid",
    "pcurves_of",
    "wire_gaps",
    "WireClosure",
    "wire_closure",
    "raise_tolerance",
    "face_bounds",
]


def unwrap(shape: Any) -> Any:
    """The ``TopoDS_Shape`` of a build123d or CadQuery shape (or the shape itself)."""

    inner = getattr(shape, "wrapped", shape)
    if not isinstance(inner, TopoDS_Shape):
        raise ShapeError(f"expected an OpenCascade shape (TopoDS_Shape, build123d or CadQuery shape), got {type(shape).__name__}")
    if inner.IsNull():
        raise ShapeError("the shape is null (empty)")
    return inner


def shapes_of(shapes: Any, name: str) -> list[Any]:
    """``shapes`` (a list of ``TopoDS_Shape`` or build123d / CadQuery shapes) as ``TopoDS_Shape``; a
    :class:`~rbcad.errors.ShapeError` naming ``name[i]`` for anything else (``name`` itself for no list)."""
    if isinstance(shapes, (str, bytes)) or not hasattr(shapes, "__iter__"):
        raise ShapeError(f"{name} must be a list of shapes, got {type(shapes).__name__}")
    out = []
    for i, shape in enumerate(shapes):
        try:
            out.append(unwrap(shape))
        except ShapeError as exc:
            raise ShapeError(f"{name}[{i}]: {exc}") from None
    return out


def unwrap_face(face: Any, name: str = "face") -> Any:
    """``face`` (a ``TopoDS_Face``, or a build123d / CadQuery face) as a ``TopoDS_Face``, or a
    :class:`~rbcad.errors.ShapeError` naming ``name`` and what it is."""
    inner = unwrap(face)
    if inner.ShapeType() != TopAbs_FACE:
        raise ShapeError(
            f"{name} must be a face (TopoDS_Face, build123d or CadQuery face), got a shape of type {inner.ShapeType().name.removeprefix('TopAbs_')}"
        )
    return topods_face(inner)


def working_copy(shape: Any) -> Any:
    """A copy of ``shape`` with geometry of its own, for a conversion to change; its topology is the input's.

    ``ShapeCustom.ScaleShape`` by 1 keeps an assembly's placed instances of a part shared, which
    ``BRepBuilderAPI_Copy`` copies once per instance (docs/opencascade.md §17); but on a compound whose faces come as
    shells of their own it gives edges that met in a vertex a vertex each (trj5_k1-ct-203.stp: 111 vertices ->
    232, 31 faces invalid; §43).  So the copy is ``ScaleShape``'s when it has as many vertices and edges by
    placement as ``shape``, else ``BRepBuilderAPI_Copy``'s.
    """

    try:
        copy = ShapeCustom.ScaleShape_s(shape, 1.0)
        if _placed_counts(copy) == _placed_counts(shape):
            return copy
        return BRepBuilderAPI_Copy(shape, True, False).Shape()
    except Exception as exc:
        raise OpenCascadeError(f"copying the shape failed: {type(exc).__name__}: {exc}") from exc


def _placed_counts(shape: Any) -> tuple[int, int]:
    """How many vertices and edges ``shape`` has, each placed occurrence once (``TopExp.MapShapes``)."""
    counts = []
    for kind in (TopAbs_VERTEX, TopAbs_EDGE):
        found = IndexedMapOfShape()
        TopExp.MapShapes_s(shape, kind, found)
        counts.append(found.Extent())
    return counts[0], counts[1]


def edges_of(shape: Any) -> Iterator[Any]:
    """Every distinct ``TopoDS_Edge`` of ``shape`` (shared edges once)."""

    edge_map = IndexedMapOfShape()
    mapper = TopExp.MapShapes_s
    mapper(unwrap(shape), TopAbs_EDGE, edge_map)
    for i in range(1, edge_map.Extent() + 1):
        yield topods_edge(edge_map.FindKey(i))


def distinct(shape: Any, kind: Any, *, located: bool = False) -> list[Any]:
    """Every distinct sub-shape of ``kind`` (``TopAbs_EDGE``, ``TopAbs_FACE``, ...) of ``shape``, each shared or placed
    instance once (compared without its location), downcast (``TopoDS_Edge``, ``TopoDS_Face``, ...), in the order
    ``TopExp_Explorer`` meets them.

    ``located=False`` gives each without its location: the frame its geometry is stored in, what ``BRep_Builder``
    updates in place (``to_nurbs``, ``to_native``).  ``located=True`` gives its first occurrence as placed in
    ``shape``: geometry in the model's frame (``rbcad check``).
    """

    downcasts = {
        TopAbs_EDGE: topods_edge,
        TopAbs_FACE: topods_face,
        TopAbs_WIRE: topods_wire,
        TopAbs_SHELL: topods_shell,
        TopAbs_SOLID: topods_solid,
        TopAbs_VERTEX: topods_vertex,
    }
    downcast = downcasts.get(kind, lambda s: s)
    seen = IndexedMapOfShape()
    out = []
    explorer = TopExp_Explorer(shape, kind)
    while explorer.More():
        current = explorer.Current()
        bare = current.Located(TopLoc_Location())
        if not seen.Contains(bare):
            seen.Add(bare)
            out.append(downcast(current if located else bare))
        explorer.Next()
    return out


def shape_list(listed: Any) -> list[Any]:
    """An OpenCascade list of shapes (``TopTools_ListOfShape``) as a Python list, ``listed`` unchanged.  A copy is
    emptied from the front: OCP's own iteration of the list takes 40x as long."""
    remaining, found = ListOfShape(listed), []
    while not remaining.IsEmpty():
        found.append(remaining.First())
        remaining.RemoveFirst()
    return found


def compound(shapes: Any) -> Any:
    """One ``TopoDS_Compound`` holding ``shapes`` (OCP shapes, or build123d / CadQuery ones), shared sub-shapes kept shared."""

    builder, result = BRep_Builder(), TopoDS_Compound()
    builder.MakeCompound(result)
    for shape in shapes:
        builder.Add(result, unwrap(shape))
    return result


def stored_pcurves(edge: Any, face: Any) -> tuple[Any, Any]:
    """The pcurves of ``edge`` on ``face`` as ``BRep_Builder`` stores them: ``(the FORWARD edge's, the REVERSED
    edge's)``, both read on the FORWARD face (``BRep_Tool`` swaps a seam's two pcurves on a REVERSED face:
    docs/opencascade.md §22).  On an edge that is no seam the two are the same curve; None where there is none."""

    forward = topods_face(face.Oriented(TopAbs_FORWARD))
    first = BRep_Tool.CurveOnSurface_s(topods_edge(edge.Oriented(TopAbs_FORWARD)), forward, 0.0, 0.0)
    second = BRep_Tool.CurveOnSurface_s(topods_edge(edge.Oriented(TopAbs_REVERSED)), forward, 0.0, 0.0)
    return first, second


def is_valid(shape: Any) -> bool:
    """``BRepCheck_Analyzer(shape).IsValid()``."""

    return bool(BRepCheck_Analyzer(unwrap(shape)).IsValid())


def pcurves_of(face: Any, wire: Any = None) -> Iterator[tuple[Any, Any, float, float]]:
    """``(edge, pcurve, first, last)`` for every edge of ``face`` (or of its ``wire`` only) in its own order, as
    ``face`` holds it: the pcurve (None where there is none) and the edge's range on the face."""

    explorer = TopExp_Explorer(face if wire is None else wire, TopAbs_EDGE)
    while explorer.More():
        edge = topods_edge(explorer.Current())
        explorer.Next()
        first, last = BRep_Tool.Range_s(edge, face)
        yield edge, BRep_Tool.CurveOnSurface_s(edge, face, 0.0, 0.0), first, last


#: Two pcurve ends closer than this times their size (in parameters) meet but for rounding.
_ROUNDING = 8.0 * float(np.finfo(float).eps)


def basis_surface(surface: Any) -> Any:
    """The surface a ``Geom_RectangularTrimmedSurface`` trims, through any nesting (any other surface, or None,
    itself): where a trimmed surface's kind, position and parameters are its basis's."""
    while isinstance(surface, Geom_RectangularTrimmedSurface):
        surface = surface.BasisSurface()
    return surface


def untrimmed_curve(curve: Any) -> Any:
    """The curve a ``Geom_TrimmedCurve`` or ``Geom2d_TrimmedCurve`` trims, through any nesting (any other curve, or
    None, itself): :func:`basis_surface` for curves."""
    while isinstance(curve, (Geom_TrimmedCurve, Geom2d_TrimmedCurve)):
        curve = curve.BasisCurve()
    return curve


def has_spline_edge(shape: Any) -> bool:
    """Whether ``shape`` has an edge whose 3-D curve is a B-spline or a Bézier curve (degenerated edges have none)."""
    explorer = TopExp_Explorer(shape, TopAbs_EDGE)
    while explorer.More():
        if isinstance(BRep_Tool.Curve_s(topods_edge(explorer.Current()), 0.0, 0.0), (Geom_BSplineCurve, Geom_BezierCurve)):
            return True
        explorer.Next()
    return False


def placed(shape: Any, kind: Any) -> list[Any]:
    """Every sub-shape of ``kind`` of ``shape``, each placed occurrence once (``TopExp.MapShapes``: a pattern's shared
    faces as many times as placed), not downcast; :func:`distinct` gives each shared one once."""
    found = IndexedMapOfShape()
    TopExp.MapShapes_s(shape, kind, found)
    return [found.FindKey(i) for i in range(1, found.Extent() + 1)]


def face_surface(face: Any) -> Any:
    """The face's surface as placed in the shape (``BRep_Tool.Surface``), untrimmed (:func:`basis_surface`)."""
    return basis_surface(BRep_Tool.Surface_s(face))


def wire_gaps(face: Any) -> list[tuple[tuple[float, float], tuple[float, float]]]:
    r"""The straight segments ``(end, start)`` of ``face``'s parameter plane that close each wire's pcurves where one
    ends short of the next within the file's tolerance (:func:`wire_closure`'s ``gaps``)."""
    return wire_closure(face).gaps


class WireClosure(NamedTuple):
    """How a face's wires close in its parameter plane: the segments that close them, and whether one stays open."""

    gaps: list[tuple[tuple[float, float], tuple[float, float]]]
    open: bool


def wire_closure(face: Any) -> WireClosure:
    r"""The straight segments ``(end, start)`` of ``face``'s parameter plane that close each wire's pcurves where one
    ends short of the next within the file's tolerance, and whether a wire stays open.

    Each pcurve's end (in the wire's direction) goes to the nearest start of its wire, and the segment between them is
    kept when it is no longer in space (end, middle, start on the surface) than twice the largest tolerance of the two
    edges and the vertex between them; a wire whose ends do not go one to each start, or an edge without a pcurve, is
    left open, and so is a gap longer than that (a pcurve put on another turn of a surface that winds more than once).
    Green's theorem needs a closed boundary: over an open one, :math:`\oint G\,dv` depends on where :math:`G` starts
    (the surface's first :math:`u`), by about gap x the face's width, and so changes when a conversion moves that
    start (a face of trj4_k1_top-md-203.stp with gaps of 4.5e-4 and 1.3e-4 mm in ``v``: 286.540 mm² on its
    extrusion, 286.478 on the same face as a B-spline; 286.544061021737 both, closed), or the direction of the inner
    integral.
    """
    face = unwrap_face(face)
    surface = BRep_Tool.Surface_s(face)
    gaps: list[tuple[tuple[float, float], tuple[float, float]]] = []
    left_open = False
    wires = TopExp_Explorer(face, TopAbs_WIRE)
    while wires.More():
        wire = topods_wire(wires.Current())
        wires.Next()
        ends = _pcurve_ends(face, wire)
        if ends is None:
            return WireClosure([], True)
        if not ends:
            continue
        edges = [edge for edge, _, _ in ends]
        starts, stops = (np.array([pair[k] for pair in ends], dtype=float) for k in (1, 2))
        distance = np.hypot(*(stops[:, None, :] - starts[None, :, :]).transpose(2, 0, 1))
        nearest = distance.argmin(axis=1)
        if len(set(nearest.tolist())) != len(starts):
            left_open = True
            continue
        for i, j in enumerate(nearest):
            rounding = _ROUNDING * max(1.0, *np.abs(stops[i]))  # ends that meet but for rounding
            if distance[i, j] <= rounding:
                continue
            end, start = (float(stops[i, 0]), float(stops[i, 1])), (float(starts[j, 0]), float(starts[j, 1]))
            if _length_on(surface, end, start) <= 2.0 * _joint_tolerance(edges[i], edges[j]):
                gaps.append((end, start))
            else:
                left_open = True
    return WireClosure(gaps, left_open)


def _pcurve_ends(face: Any, wire: Any) -> list[tuple[Any, tuple[float, float], tuple[float, float]]] | None:
    """``(edge, start, end)`` of each edge of ``wire`` on ``face``: its pcurve's ends in the wire's direction; None
    when an edge has no pcurve."""
    ends = []
    for edge, pcurve, first, last in pcurves_of(face, wire):
        if pcurve is None:
            return None
        points = [pcurve.Value(first), pcurve.Value(last)]
        if edge.Orientation() == TopAbs_REVERSED:
            points.reverse()
        ends.append((edge, (points[0].X(), points[0].Y()), (points[1].X(), points[1].Y())))
    return ends


def _joint_tolerance(edge: Any, following: Any) -> float:
    """The largest tolerance of ``edge``, the edge ``following`` it and the vertex where ``edge`` ends."""
    return max(BRep_Tool.Tolerance_s(edge), BRep_Tool.Tolerance_s(following), BRep_Tool.Tolerance_s(TopExp.LastVertex_s(edge, True)))


def _length_on(surface: Any, a: tuple[float, float], b: tuple[float, float]) -> float:
    """The length in space of the straight segment ``a`` -> ``b`` of ``surface``'s parameter plane, as the polygon of
    its ends and middle."""
    middle = (0.5 * (a[0] + b[0]), 0.5 * (a[1] + b[1]))
    p, m, q = (surface.Value(*uv) for uv in (a, middle, b))
    return float(p.Distance(m) + m.Distance(q))


def raise_tolerance(edge: Any, tolerance: float) -> None:
    """Raise the tolerance of ``edge`` (and of its vertices where lower) to ``tolerance`` (mm), never lower it: what a
    pcurve fitted or projected within that distance of the edge's 3-D curve needs (``ShapeFix_ShapeTolerance``)."""

    setter = ShapeFix_ShapeTolerance()
    setter.SetTolerance(edge, tolerance, TopAbs_EDGE)
    explorer = TopExp_Explorer(edge, TopAbs_VERTEX)
    while explorer.More():
        vertex = topods_vertex(explorer.Current())
        if BRep_Tool.Tolerance_s(vertex) < tolerance:
            setter.SetTolerance(vertex, tolerance, TopAbs_VERTEX)
        explorer.Next()


def face_bounds(face: Any) -> tuple[float, float, float, float]:
    """The face's parameter rectangle from its pcurves, tight (``BndLib_Add2dCurve.AddOptimal``, no gap): a B-spline
    pcurve's control polygon, which ``BRepTools.UVBounds`` boxes, can overshoot a whole turn."""

    box = Bnd_Box2d()
    forward = topods_face(face.Oriented(TopAbs_FORWARD))
    explorer = TopExp_Explorer(forward, TopAbs_EDGE)
    while explorer.More():
        edge = topods_edge(explorer.Current())
        explorer.Next()
        pcurve = BRep_Tool.CurveOnSurface_s(edge, forward, 0.0, 0.0)
        if pcurve is None:
            return tuple(float(v) for v in BRepTools.UVBounds_s(face))  # type: ignore[return-value]
        first, last = BRep_Tool.Range_s(edge)
        BndLib_Add2dCurve.AddOptimal_s(pcurve, first, last, 0.0, box)
    if box.IsVoid():
        return tuple(float(v) for v in BRepTools.UVBounds_s(face))  # type: ignore[return-value]
    box.SetGap(0.0)
    return box2d_bounds(box)
