r"""Where two extrusions of one direction meet, or a plane cuts across one: the sections put exactly.

A boolean of two prisms over rbcad circles (two cylinders, a cylinder and a slot) cuts each circle where the other
crosses it.  OpenCascade finds that point with ``IntTools_EdgeEdge``, which on a rational B-spline stops up to
~1e-8 mm from it (docs/opencascade.md §42), and trims each arc there, and the section line between the two lateral
faces is a walking line approximated to 5e-6 mm.  The two arcs of a face then end up to 1e-8 mm apart.  The shape
is right (its volume integrated over closed boundaries is the exact one to 1e-16), but ``BRepGProp`` — build123d's
``.volume``, CadQuery's ``.Volume()`` — integrates each face over its boundary as it is, and over a boundary open
by a gap :math:`g` Green's theorem is off by about :math:`g` times the face's size: OpenCascade's volume of the
cut of two degree-8 rbcad cylinders (radius 10, 8 apart) is 4.7e-10 off, where native circles give 1e-14.

:func:`exact_crossings` puts each such crossing where the two curves cross.  A *section line* is an edge between
two faces on surfaces of linear extrusion :math:`S_i(u, v) = C_i(u) + v\,\hat d_i` of one direction
(:math:`\hat d_1 = \pm\hat d_2`) whose two vertices each join it to one arc on either face.  At each vertex the arcs'
3-D curves are solved for their crossing :math:`c_1(p) = c_2(q)` (Gauss–Newton from where the boolean put it, to
rounding); the vertex moves there, each arc's range ends at its parameter, and the section line becomes the exact
line :math:`X + \lambda\hat d` between the two crossings, with the iso-lines :math:`u = u_i` as its pcurves.  A
section whose crossings are not transversal, not found within the vertex's tolerance, or not one line along
:math:`\hat d` is left as the boolean made it; so is the whole shape when the result would not pass ``BRepCheck``.

A plane across such an extrusion (its normal :math:`\pm\hat d`, the basis curve in a plane across it: every prism of
a planar profile) meets it in the basis curve translated, :math:`C(u) + v_0\hat d`; OpenCascade marches and
approximates it instead, within 5e-6 mm (docs/opencascade.md §47: `split` across a degree-8 rbcad cylinder 1e-6
off in volume).  Each such *plane section* that ends where the basis curve does (a closed curve, or one span's arc)
is rebuilt as that curve, with the iso-line :math:`v = v_0` and the curve's image in the plane's coordinates as its
pcurves.  An edge whose pcurve on the lateral face is already a line (a prism's own cap edge or seam, a section made
exact) is never touched: a shape without other edges on its lateral faces is found to need nothing at once.
"""

from __future__ import annotations

import functools
import math
from collections.abc import Callable
from typing import Any, NamedTuple

import numpy as np
from OCP.BRep import BRep_Builder, BRep_Tool
from OCP.BRepBuilderAPI import BRepBuilderAPI_Copy
from OCP.Geom import (
    Geom_BezierCurve,
    Geom_BSplineCurve,
    Geom_Curve,
    Geom_Line,
    Geom_Plane,
    Geom_SurfaceOfLinearExtrusion,
)
from OCP.Geom2d import Geom2d_Line
from OCP.GeomAPI import GeomAPI
from OCP.gp import gp_Dir, gp_Dir2d, gp_Pnt, gp_Pnt2d, gp_Vec
from OCP.ShapeFix import ShapeFix_ShapeTolerance
from OCP.TopAbs import TopAbs_EDGE, TopAbs_FACE, TopAbs_FORWARD, TopAbs_VERTEX
from OCP.TopExp import TopExp, TopExp_Explorer
from OCP.TopoDS import TopoDS_Vertex

from rbcad._validate import finite_float, vector
from rbcad.errors import ShapeError
from rbcad.occ._compat import IndexedDataMapOfShapeListOfShape, IndexedMapOfShape, topods_edge, topods_face, topods_vertex
from rbcad.occ.shapes import face_surface, is_valid, shape_list, untrimmed_curve, unwrap

__all__ = [
    "exact_crossings",
    "put_exact_crossings",
    "section_lines",
    "plane_sections",
    "curve_crossing",
    "curve_parameter",
    "with_exact_crossings",
    "with_crossings_put_exactly",
]

#: Largest sine of the angle between the two extrusion directions taken as one direction.
PARALLEL = 1e-12
#: Smallest sine of the angle between two arcs at a crossing solved here (below it they are nearly tangent and the
#: crossing is ill-conditioned: left as the boolean made it).
TRANSVERSAL = 1e-6
#: Gauss–Newton steps allowed to reach a crossing from the boolean's vertex (quadratic: 3 or 4 are used).
STEPS = 30
#: What an edge whose geometry is exact is given as its tolerance (mm): OpenCascade's ``Precision::Confusion()``.
EXACT_TOLERANCE = 1e-7


class Section(NamedTuple):
    """A section line between two lateral faces of extrusions of one direction."""

    edge: Any
    faces: tuple[Any, Any]
    directions: tuple[np.ndarray, np.ndarray]


class Crossing(NamedTuple):
    """Where the two arcs at one vertex of a section line cross: the point, the parameter there of each edge at the
    vertex but the section line (the two arcs first), and the :math:`(u, v)` of the point on each lateral face."""

    vertex: Any
    point: np.ndarray
    arcs: tuple[tuple[Any, float], ...]
    uv: tuple[tuple[float, float], tuple[float, float]]


class Ancestors:
    """For each sub-shape of one kind of a shape (by ``IsSame``: orientation ignored), the distinct sub-shapes of
    another kind that contain it (``TopExp.MapShapesAndUniqueAncestors``)."""

    def __init__(self, shape: Any, kind: Any, of_kind: Any) -> None:
        self.map = IndexedDataMapOfShapeListOfShape()
        TopExp.MapShapesAndUniqueAncestors_s(shape, kind, of_kind, self.map)

    def of(self, sub_shape: Any) -> list[Any]:
        """The containers of ``sub_shape`` (none for a shape not in the map)."""
        position = self.map.FindIndex(sub_shape)
        return [] if position == 0 else shape_list(self.map.FindFromIndex(position))


def _extrusion(face: Any) -> Any | None:
    """The face's surface of linear extrusion (placed), or None for any other surface."""
    surface = face_surface(topods_face(face))
    return surface if isinstance(surface, Geom_SurfaceOfLinearExtrusion) else None


def _extrusion_direction(face: Any) -> np.ndarray | None:
    """The unit direction :math:`\\hat d` of the face's surface of linear extrusion (placed), or None for any other
    surface."""
    surface = _extrusion(face)
    return None if surface is None else _point(surface.Direction())


def _extrusion_faces(shape: Any) -> list[tuple[Any, np.ndarray]]:
    """Each distinct face of ``shape`` on a surface of linear extrusion, with its direction."""
    faces = IndexedMapOfShape()
    TopExp.MapShapes_s(shape, TopAbs_FACE, faces)
    found = []
    for position in range(1, faces.Extent() + 1):
        face = topods_face(faces.FindKey(position))
        direction = _extrusion_direction(face)
        if direction is not None:
            found.append((face, direction))
    return found


def _approximated_edges(shape: Any) -> list[tuple[Any, Any, np.ndarray]]:
    """``(edge, face, direction)`` for each edge of a lateral face of extrusion whose pcurve there is no line: what a
    boolean intersected (an exact cap edge, seam or section line is an iso-line of the face)."""
    found = []
    for face, direction in _extrusion_faces(shape):
        explorer = TopExp_Explorer(face, TopAbs_EDGE)
        while explorer.More():
            edge = topods_edge(explorer.Current())
            explorer.Next()
            if not BRep_Tool.Degenerated_s(edge) and not _on_iso_line(edge, face):
                found.append((edge, face, direction))
    return found


def section_lines(shape: Any, approximated: list[tuple[Any, Any, np.ndarray]] | None = None) -> list[Section]:
    """The edges of ``shape`` between two distinct faces on surfaces of linear extrusion of one direction, not yet
    exact (a boolean of two prisms cuts their lateral faces along such lines); ``approximated``: the shape's
    :func:`_approximated_edges`, where known."""
    shape = unwrap(shape)
    approximated = _approximated_edges(shape) if approximated is None else approximated
    on_faces: list[tuple[Any, list[tuple[Any, np.ndarray]]]] = []
    for edge, face, direction in approximated:
        members = next((found for known, found in on_faces if known.IsSame(edge)), None)
        if members is None:
            on_faces.append((edge, [(face, direction)]))
        elif not any(member.IsSame(face) for member, _ in members):
            members.append((face, direction))
    sections = []
    for edge, members in on_faces:
        if len(members) != 2:
            continue
        (first, d1), (second, d2) = members
        if _sine(d1, d2) <= PARALLEL and not _exact_line(edge) and not _closed(edge):
            sections.append(Section(edge, (first, second), (d1, d2)))
    return sections


def _closed(edge: Any) -> bool:
    """Whether the edge begins and ends at one vertex (a section line along a direction never does)."""
    return bool(TopExp.FirstVertex_s(edge).IsSame(TopExp.LastVertex_s(edge)))


def _exact_line(edge: Any) -> bool:
    """Whether the edge is a line of the exact tolerance (a section line made exact already)."""
    exact = BRep_Tool.Tolerance_s(edge) <= EXACT_TOLERANCE * (1 + 1e-9)
    return exact and isinstance(untrimmed_curve(BRep_Tool.Curve_s(edge, 0.0, 0.0)), Geom_Line)


def _sine(a: np.ndarray, b: np.ndarray) -> float:
    """|a x b| for unit vectors a, b: the sine of their angle (written out: ``np.cross`` costs 40 us a call)."""
    x, y, z = float(a[0]), float(a[1]), float(a[2])
    u, v, w = float(b[0]), float(b[1]), float(b[2])
    return math.sqrt((y * w - z * v) ** 2 + (z * u - x * w) ** 2 + (x * v - y * u) ** 2)


def _point(p: Any) -> np.ndarray:
    return np.array([p.X(), p.Y(), p.Z()])


def _value_and_tangent(curve: Any, t: float) -> tuple[np.ndarray, np.ndarray]:
    point, tangent = gp_Pnt(), gp_Vec()
    curve.D1(t, point, tangent)
    return _point(point), _point(tangent)


def _geom_curve(name: str, curve: Any) -> Any:
    """``curve`` if it is a ``Geom_Curve``, else a :class:`~rbcad.errors.ShapeError` naming ``name``."""
    if not isinstance(curve, Geom_Curve):
        raise ShapeError(f"{name} must be an OpenCascade Geom_Curve, got {type(curve).__name__}")
    return curve


def curve_crossing(first: Any, p: float, second: Any, q: float) -> tuple[float, float, np.ndarray] | None:
    r"""Where the curves ``first`` and ``second`` (``Geom_Curve``) cross near their parameters ``p`` and ``q``:
    Gauss–Newton on :math:`c_1(p) - c_2(q) = 0` (least squares in the 3-D residual), to rounding.

    Returns ``(p, q, point)`` (the point the mean of the two curves' points) once a step no longer shrinks the
    residual and it is within 64 ulps of the curves' scale there (their points' and tangents' size: a curve of
    radius 28 rounds its points to a few 1e-15 mm); None where the curves are nearly tangent there (sine of
    their angle below :data:`TRANSVERSAL`) or the residual does not get there in :data:`STEPS` steps."""
    first, second = _geom_curve("first", first), _geom_curve("second", second)
    p, q = finite_float("p", p), finite_float("q", q)
    best: tuple[float, float, float, np.ndarray] | None = None
    scale = 1.0
    for _ in range(STEPS):
        a, da = _value_and_tangent(first, p)
        b, db = _value_and_tangent(second, q)
        residual = float(np.linalg.norm(b - a))
        if best is not None and residual >= best[2]:
            break
        best = (p, q, residual, (a + b) / 2)
        scale = max(1.0, *(float(np.abs(v).max()) for v in (a, b, da, db)))
        if np.linalg.norm(np.cross(da, db)) < TRANSVERSAL * np.linalg.norm(da) * np.linalg.norm(db):
            return None
        step = np.linalg.lstsq(np.column_stack([da, -db]), b - a, rcond=None)[0]
        p, q = p + float(step[0]), q + float(step[1])
    if best is None or best[2] > 64 * np.finfo(float).eps * scale:
        return None
    return best[0], best[1], best[3]


def _arc_on(face: Any, edges: list[Any]) -> Any | None:
    """The one edge of ``edges`` that bounds ``face``, or None.  (Having a pcurve on the face's surface is not enough:
    the piece of an arc a union leaves inside the other solid keeps the lateral face's pcurve.)"""
    bounding = IndexedMapOfShape()
    TopExp.MapShapes_s(face, TopAbs_EDGE, bounding)
    found = [edge for edge in edges if bounding.Contains(edge)]
    return found[0] if len(found) == 1 else None


def curve_parameter(curve: Any, t: float, point: Any) -> float | None:
    r"""The parameter of ``point`` on ``curve`` (``Geom_Curve``) near ``t``, where the curve passes through it to
    rounding — 64 ulps of the curve's scale there, as :func:`curve_crossing` (Newton on
    :math:`c'(t)\cdot(c(t) - X) = 0` in its first-order form, until a step no longer brings it closer) — else None."""
    curve, t, point = _geom_curve("curve", curve), finite_float("t", t), vector("point", point, 3)
    best: tuple[float, float] | None = None
    scale = 1.0
    for _ in range(STEPS):
        value, tangent = _value_and_tangent(curve, t)
        distance = float(np.linalg.norm(value - point))
        if best is not None and distance >= best[1]:
            break
        best = (t, distance)
        scale = max(1.0, float(np.abs(value).max()), float(np.abs(tangent).max()))
        speed = float(tangent @ tangent)
        if speed == 0.0:
            break
        t += float(tangent @ (point - value)) / speed
    if best is None or best[1] > 64 * np.finfo(float).eps * scale:
        return None
    return best[0]


def _crossing(section: Section, vertex: Any, vertex_edges: Ancestors) -> Crossing | None:
    """The crossing at ``vertex`` of the arcs that the section line meets there, one on each of its faces; every
    other edge at the vertex (an arc's continuation left between two faces of one plane) must pass through it."""
    vertex = topods_vertex(vertex)
    edges = [topods_edge(edge) for edge in vertex_edges.of(vertex) if not edge.IsSame(section.edge)]
    arcs = [_arc_on(face, edges) for face in section.faces]
    if arcs[0] is None or arcs[1] is None or arcs[0].IsSame(arcs[1]):
        return None
    curves = [BRep_Tool.Curve_s(arc, 0.0, 0.0) for arc in arcs]
    if curves[0] is None or curves[1] is None:
        return None
    solved = curve_crossing(curves[0], BRep_Tool.Parameter_s(vertex, arcs[0]), curves[1], BRep_Tool.Parameter_s(vertex, arcs[1]))
    if solved is None:
        return None
    p, q, point = solved
    reach = 2 * max(BRep_Tool.Tolerance_s(vertex), EXACT_TOLERANCE)
    if np.linalg.norm(point - _point(BRep_Tool.Pnt_s(vertex))) > reach:
        return None
    others = _ends_through([edge for edge in edges if not edge.IsSame(arcs[0]) and not edge.IsSame(arcs[1])], vertex, point)
    if others is None:
        return None
    ends = [(arcs[0], p), (arcs[1], q), *others]
    uv = []
    for arc, t, face in zip(arcs, (p, q), section.faces, strict=True):
        at = BRep_Tool.CurveOnSurface_s(arc, face, 0.0, 0.0).Value(t)
        uv.append((at.X(), at.Y()))
    return Crossing(vertex, point, tuple(ends), (uv[0], uv[1]))


def _line_between(section: Section, start: Crossing, end: Crossing) -> tuple[Any, float, list[Any]] | None:
    r"""The exact section line from ``start`` to ``end``: a ``Geom_Line`` along :math:`\pm\hat d`, its length, and its
    pcurves on the two faces (the iso-lines :math:`u = u_i`, :math:`v = v_i + \sigma_i\lambda`); None where the two
    crossings are not on one line along :math:`\hat d` or not on one iso-line of each face."""
    chord = end.point - start.point
    length = float(np.linalg.norm(chord))
    direction = section.directions[0] * math.copysign(1.0, float(chord @ section.directions[0]))
    scale = max(1.0, float(np.abs(start.point).max()), float(np.abs(end.point).max()))
    if length == 0.0 or np.linalg.norm(chord - length * direction) > 64 * np.finfo(float).eps * scale:
        return None
    pcurves = []
    for face_index, surface_direction in enumerate(section.directions):
        (u0, v0), (u1, v1) = start.uv[face_index], end.uv[face_index]
        sign = math.copysign(1.0, float(direction @ surface_direction))
        if abs(u1 - u0) > 64 * np.finfo(float).eps * max(1.0, abs(u0)) or abs(v0 + sign * length - v1) > 64 * np.finfo(float).eps * scale:
            return None
        pcurves.append(Geom2d_Line(gp_Pnt2d(u0, v0), gp_Dir2d(0.0, sign)))
    line = Geom_Line(gp_Pnt(*start.point), gp_Dir(*direction))
    return line, length, pcurves


def _put_exactly(section: Section, start: Crossing, end: Crossing, line: Any, length: float, pcurves: list[Any]) -> None:
    """Rebuild the section line as ``line`` over ``[0, length]`` with ``pcurves``, move its vertices to the
    crossings, end each arc at its crossing, and give what is now exact :data:`EXACT_TOLERANCE`."""
    builder = BRep_Builder()
    edge = section.edge
    builder.UpdateEdge(edge, line, EXACT_TOLERANCE)
    for pcurve, face in zip(pcurves, section.faces, strict=True):
        builder.UpdateEdge(edge, pcurve, face, EXACT_TOLERANCE)
    builder.Range(edge, 0.0, length)
    builder.SameParameter(edge, True)
    builder.SameRange(edge, True)
    setter = ShapeFix_ShapeTolerance()
    setter.SetTolerance(edge, EXACT_TOLERANCE, TopAbs_EDGE)
    for crossing in (start, end):
        vertex = topods_vertex(crossing.vertex)
        for arc, parameter in crossing.arcs:
            _end_at(arc, vertex, parameter)
        builder.UpdateVertex(vertex, gp_Pnt(*crossing.point), EXACT_TOLERANCE)
        tolerance = max([EXACT_TOLERANCE] + [BRep_Tool.Tolerance_s(arc) for arc, _ in crossing.arcs])
        setter.SetTolerance(vertex, tolerance, TopAbs_VERTEX)


def _end_at(edge: Any, vertex: Any, parameter: float) -> None:
    """End ``edge``'s range at ``parameter`` on the side of ``vertex`` (its first or its last vertex)."""
    first, last = BRep_Tool.Range_s(edge)
    if TopExp.FirstVertex_s(edge).IsSame(vertex):
        BRep_Builder().Range(edge, parameter, last)
    else:
        BRep_Builder().Range(edge, first, parameter)


def _section_ends(section: Section) -> tuple[Any, Any] | None:
    first, last = TopoDS_Vertex(), TopoDS_Vertex()
    TopExp.Vertices_s(topods_edge(section.edge.Oriented(TopAbs_FORWARD)), first, last)
    if first.IsNull() or last.IsNull() or first.IsSame(last):
        return None
    return first, last


class PlaneSection(NamedTuple):
    """A closed section edge of a plane and a lateral face of extrusion whose direction is the plane's normal."""

    edge: Any
    plane: Any
    extrusion: Any
    surface: Any


def _planar_basis(surface: Any) -> bool:
    """Whether the extrusion's basis curve is a B-spline or Bézier curve in a plane across its direction (every pole
    at one height along it, to 64 ulps of the poles' scale)."""
    curve = surface.BasisCurve()
    if not isinstance(curve, (Geom_BSplineCurve, Geom_BezierCurve)):
        return False
    direction = _point(surface.Direction())
    poles = np.array([_point(curve.Pole(i)) for i in range(1, curve.NbPoles() + 1)])
    heights = poles @ direction
    return bool(np.ptp(heights) <= 64 * np.finfo(float).eps * max(1.0, float(np.abs(poles).max())))


def _plane_normal(face: Any) -> np.ndarray | None:
    """The unit normal of the face's plane (placed), or None for a face on no plane."""
    surface = face_surface(face)
    return _point(surface.Axis().Direction()) if isinstance(surface, Geom_Plane) else None


def plane_sections(shape: Any, approximated: list[tuple[Any, Any, np.ndarray]] | None = None) -> list[PlaneSection]:
    """The edges of ``shape`` between a planar face and a lateral face of extrusion over a planar B-spline (or Bézier)
    curve whose direction is the plane's normal, not yet exact: where a plane cuts a prism of an rbcad profile
    across; ``approximated``: the shape's :func:`_approximated_edges`, where known."""
    shape = unwrap(shape)
    approximated = _approximated_edges(shape) if approximated is None else approximated
    if not approximated:
        return []
    faces_of = Ancestors(shape, TopAbs_EDGE, TopAbs_FACE)
    found = []
    for edge, face, direction in approximated:
        others = [other for other in faces_of.of(edge) if not other.IsSame(face)]
        if len(others) != 1 or not _planar_basis(_extrusion(face)):
            continue
        plane = topods_face(others[0])
        normal = _plane_normal(plane)
        if normal is not None and _sine(normal, direction) <= PARALLEL:
            found.append(PlaneSection(edge, plane, face, _extrusion(face)))
    return found


def _on_iso_line(edge: Any, face: Any) -> bool:
    """Whether the edge's pcurve on the face is a line (an iso-line of an extrusion: a prism's own cap edge, or a
    section already made exact), not an approximation."""
    return isinstance(untrimmed_curve(BRep_Tool.CurveOnSurface_s(edge, face, 0.0, 0.0)), Geom2d_Line)


def _end_point(section: PlaneSection, vertex: Any, curve: Any, vertex_edges: Ancestors) -> np.ndarray | None:
    r"""Where the exact section ends at ``vertex``: on a line along :math:`\hat d` there (a section line made exact,
    the seam between two lateral faces) the line's crossing with the plane; else the exact curve's own start or end,
    where the vertex is within its tolerance (a closed curve's seam); else None."""
    direction = _point(section.surface.Direction())
    plane = face_surface(section.plane)
    normal, origin = _point(plane.Axis().Direction()), _point(plane.Location())
    for other in vertex_edges.of(vertex):
        line = untrimmed_curve(BRep_Tool.Curve_s(topods_edge(other), 0.0, 0.0))
        if other.IsSame(section.edge) or not isinstance(line, Geom_Line):
            continue
        along, through = _point(line.Position().Direction()), _point(line.Position().Location())
        if _sine(along, direction) <= PARALLEL:
            return through + float(normal @ (origin - through)) / float(normal @ along) * along
    reach = 2 * max(BRep_Tool.Tolerance_s(topods_vertex(vertex)), EXACT_TOLERANCE)
    at = _point(BRep_Tool.Pnt_s(topods_vertex(vertex)))
    ends = [_point(curve.Value(t)) for t in (curve.FirstParameter(), curve.LastParameter())]
    return next((end for end in ends if np.linalg.norm(end - at) <= reach), None)


def _parameters(section: PlaneSection, curve: Any, vertex_edges: Ancestors) -> tuple[float, float] | None:
    """The parameters on ``curve`` (the basis curve translated to the plane) where the section edge's first and last
    vertices belong, from where its pcurve on the lateral face puts them; None where one is not found exactly."""
    edge = section.edge
    first_vertex, last_vertex = TopExp.FirstVertex_s(edge), TopExp.LastVertex_s(edge)
    if first_vertex.IsSame(last_vertex):  # a closed curve: from its start to its end
        at = _end_point(section, first_vertex, curve, vertex_edges)
        return None if at is None else (curve.FirstParameter(), curve.LastParameter())
    pcurve = BRep_Tool.CurveOnSurface_s(edge, section.extrusion, 0.0, 0.0)
    old_first, old_last = BRep_Tool.Range_s(edge)
    found = []
    for vertex, t in ((first_vertex, old_first), (last_vertex, old_last)):
        point = _end_point(section, vertex, curve, vertex_edges)
        parameter = None if point is None else curve_parameter(curve, pcurve.Value(t).X(), point)
        if parameter is None:
            return None
        found.append(parameter)
    return found[0], found[1]


def _exact_curve(section: PlaneSection, vertex_edges: Ancestors) -> tuple[Any, float, float, Any, Any] | None:
    r"""The exact curve of a plane section, :math:`C(u) + v_0\hat d` with :math:`v_0` the plane's height along
    :math:`\hat d` over the basis curve's, running the way the edge runs: the 3-D curve, its range, and its pcurves on
    the extrusion (the iso-line :math:`v = v_0`) and on the plane; None where an end is not found exactly
    (:func:`_end_point`) or the edge would run across the curve's own start."""
    surface = section.surface
    basis, direction = surface.BasisCurve(), _point(surface.Direction())
    plane = face_surface(section.plane)
    height = float((_point(plane.Location()) - _point(basis.Value(basis.FirstParameter()))) @ direction)
    curve = basis.Translated(gp_Vec(*(height * direction)))
    parameters = _parameters(section, curve, vertex_edges)
    old = BRep_Tool.Curve_s(section.edge, 0.0, 0.0)
    if parameters is None or old is None:
        return None
    first, last = parameters
    closed = TopExp.FirstVertex_s(section.edge).IsSame(TopExp.LastVertex_s(section.edge))
    tangent = _value_and_tangent(old, BRep_Tool.Range_s(section.edge)[0])[1]
    along = float(tangent @ _value_and_tangent(curve, first)[1]) > 0
    if along and (closed or first < last):
        on_extrusion = Geom2d_Line(gp_Pnt2d(0.0, height), gp_Dir2d(1.0, 0.0))
    elif not along and (closed or first > last):
        curve = curve.Reversed()  # the closed curve's whole range (first, last) runs (last, first) on it
        first, last = (
            (curve.FirstParameter(), curve.LastParameter()) if closed else (curve.ReversedParameter(first), curve.ReversedParameter(last))
        )
        on_extrusion = Geom2d_Line(gp_Pnt2d(basis.FirstParameter() + basis.LastParameter(), height), gp_Dir2d(-1.0, 0.0))
    else:  # an arc across the curve's own start
        return None
    return curve, first, last, on_extrusion, GeomAPI.To2d_s(curve, plane.Pln())


def _ends_through(edges: list[Any], vertex: Any, point: np.ndarray) -> list[tuple[Any, float]] | None:
    """Each of ``edges`` (at ``vertex``) with its parameter at ``point``, or None where one does not pass through it."""
    ends = []
    for edge in edges:
        curve = BRep_Tool.Curve_s(edge, 0.0, 0.0)
        parameter = None if curve is None else curve_parameter(curve, BRep_Tool.Parameter_s(vertex, edge), point)
        if parameter is None:
            return None
        ends.append((edge, parameter))
    return ends


def _put_plane_section(section: PlaneSection, vertex_edges: Ancestors, pending: list[Any]) -> bool:
    """Rebuild the section edge as its exact curve (:func:`_exact_curve`), its vertices on it and every other edge at
    them but the ``pending`` plane sections (which end there by the same point) ended there; False (nothing changed)
    where that cannot be done exactly."""
    exact = _exact_curve(section, vertex_edges)
    if exact is None:
        return False
    curve, first, last, on_extrusion, on_plane = exact
    edge = section.edge
    vertices = [(topods_vertex(TopExp.FirstVertex_s(edge)), _point(curve.Value(first)))]
    if not TopExp.LastVertex_s(edge).IsSame(vertices[0][0]):
        vertices.append((topods_vertex(TopExp.LastVertex_s(edge)), _point(curve.Value(last))))
    moves = []
    for vertex, point in vertices:
        others = [topods_edge(other) for other in vertex_edges.of(vertex) if not any(other.IsSame(known) for known in [edge, *pending])]
        ends = _ends_through(others, vertex, point)
        if ends is None:
            return False
        moves.append((vertex, point, ends))
    builder = BRep_Builder()
    builder.UpdateEdge(edge, curve, EXACT_TOLERANCE)
    builder.UpdateEdge(edge, on_extrusion, section.extrusion, EXACT_TOLERANCE)
    builder.UpdateEdge(edge, on_plane, section.plane, EXACT_TOLERANCE)
    builder.Range(edge, first, last)
    builder.SameParameter(edge, True)
    builder.SameRange(edge, True)
    setter = ShapeFix_ShapeTolerance()
    setter.SetTolerance(edge, EXACT_TOLERANCE, TopAbs_EDGE)
    for vertex, point, ends in moves:
        for other, parameter in ends:
            _end_at(other, vertex, parameter)
        builder.UpdateVertex(vertex, gp_Pnt(*point), EXACT_TOLERANCE)
        setter.SetTolerance(vertex, max([EXACT_TOLERANCE] + [BRep_Tool.Tolerance_s(other) for other, _ in ends]), TopAbs_VERTEX)
    return True


def _exact_in_place(shape: Any) -> int:
    """Put each section line and plane section of ``shape`` exactly, changing ``shape``; how many were."""
    vertex_edges = Ancestors(shape, TopAbs_VERTEX, TopAbs_EDGE)
    done = 0
    for section in section_lines(shape):
        ends = _section_ends(section)
        if ends is None:
            continue
        start, end = (_crossing(section, vertex, vertex_edges) for vertex in ends)
        if start is None or end is None:
            continue
        rebuilt = _line_between(section, start, end)
        if rebuilt is None:
            continue
        _put_exactly(section, start, end, *rebuilt)
        done += 1
    sections = plane_sections(shape)
    pending = [section.edge for section in sections]
    return done + sum(_put_plane_section(section, vertex_edges, pending) for section in sections)


def _pending(shape: Any) -> bool:
    """Whether ``shape`` has a section line or plane section not yet exact."""
    approximated = _approximated_edges(shape)
    return bool(approximated) and (bool(section_lines(shape, approximated)) or bool(plane_sections(shape, approximated)))


def _exact_copy(shape: Any) -> Any | None:
    """A copy of ``shape`` with its sections exact, or None where none was or the copy would not be valid."""
    copy = BRepBuilderAPI_Copy(shape, False, False).Shape()
    return copy if _exact_in_place(copy) and is_valid(copy) else None


def exact_crossings(shape: Any) -> Any:
    """``shape`` with each section line between two extrusions of one direction, and the arcs it meets, put at the
    exact crossings of their curves, and each section of a plane across an extrusion made the exact curve (the
    module's text): a copy where any was, else ``shape`` itself; ``shape`` itself too where the copy would not be
    valid (``BRepCheck``).  The input is never changed.  ``shape``: a ``TopoDS_Shape`` or a build123d / CadQuery shape
    (its ``TopoDS_Shape`` is what comes back); anything else, or a null shape, is a
    :class:`~rbcad.errors.ShapeError`."""
    shape = unwrap(shape)
    if not _pending(shape):
        return shape
    copy = _exact_copy(shape)
    return shape if copy is None else copy


def put_exact_crossings(shape: Any) -> bool:
    """What :func:`exact_crossings` does, done to ``shape`` itself (its sub-shapes keep their identity, so that a
    library's history of a boolean still names them): only where the same change on a copy gives a valid shape.
    Whether anything changed.  Meant for a boolean's fresh result, whose section edges and vertices are its own.
    ``shape`` as for :func:`exact_crossings`."""
    shape = unwrap(shape)
    if not _pending(shape) or _exact_copy(shape) is None:
        return False
    return _exact_in_place(shape) > 0


def with_exact_crossings(method: Callable[..., Any]) -> Callable[..., Any]:
    """A library shape's method (CadQuery's ``Shape.cut``, ``fuse``, ``intersect``, ``split``) whose result gets
    :func:`exact_crossings`: the same class of shape, around the exact copy where there was anything to do."""

    @functools.wraps(method)
    def exact(self: Any, *args: Any, **kwargs: Any) -> Any:
        result = method(self, *args, **kwargs)
        wrapped = getattr(result, "wrapped", None)
        if wrapped is None or wrapped.IsNull():
            return result
        fixed = exact_crossings(wrapped)
        return result if fixed is wrapped else type(result)(fixed)

    exact.rbcad_exact = True  # type: ignore[attr-defined]
    return exact


def with_crossings_put_exactly(method: Callable[..., Any]) -> Callable[..., Any]:
    """A library shape's method (build123d's ``Shape.split``) whose result — a shape, or a list or tuple of them —
    gets :func:`put_exact_crossings`, in place: the library's shapes and their history stay as they are."""

    @functools.wraps(method)
    def exact(self: Any, *args: Any, **kwargs: Any) -> Any:
        result = method(self, *args, **kwargs)
        for shape in result if isinstance(result, (list, tuple)) else [result]:
            wrapped = getattr(shape, "wrapped", None)
            if wrapped is not None and not wrapped.IsNull():
                put_exact_crossings(wrapped)
        return result

    exact.rbcad_exact = True  # type: ignore[attr-defined]
    return exact
