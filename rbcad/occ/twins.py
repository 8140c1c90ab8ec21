r"""Booleans of rbcad solids computed on their native twins, the result handed back in rbcad's exact curves.

OpenCascade intersects a plane with a surface of linear extrusion over a rational B-spline by marching a walking
line (docs/opencascade.md §7): a plate minus six rbcad holes costs 120 ms where native circles take 10 ms, and no
B-spline representation of a circle avoids it.  The boolean's topology does not depend on how a circle is written,
so :func:`twin_boolean` computes it where OpenCascade is analytic and fast, and writes the result back in rbcad's
curves:

1. *Twins.*  In a copy of each operand every edge whose 3-D curve is an exact circle written as a B-spline
   :math:`C(t)` gets the native circle :math:`c + R(\cos\alpha\,x + \sin\alpha\,y)` through the same points
   (:class:`rbcad.occ.circle_maps.CircleMap`: :math:`x` points at :math:`C(t_0)`, :math:`y = n \times x` with :math:`n` the normal about
   which :math:`C` turns counter-clockwise, so :math:`\alpha(t)` increases from 0); each lateral face on
   :math:`S(u, v) = C(u) + v\,\hat d` with :math:`\hat d = \pm n` gets the cylinder
   :math:`c + R(\cos u\,x + \sin u\,y) + v\,\hat d` (a left-handed frame where :math:`\hat d = -n`), the same
   surface in the parameters :math:`(\alpha(u), v)`; the pcurves follow: iso-lines :math:`u = u_0` become
   :math:`\alpha = \alpha(u_0)`, a cap's line :math:`v = v_0` the line in :math:`\alpha`, a plane's pcurve the
   circle in the plane's coordinates.
2. The boolean, by OpenCascade, on the twins.
3. *Back.*  Each cylinder of the result coaxial with a registered rbcad circle of its radius (a twin's own, or
   one the boolean made: the wall of a hole a prism cut) becomes the extrusion over that circle's curve — the first
   registered whose angle and turning it shares, so coaxial cylinders of one radius become one surface — its
   iso-lines :math:`u = u_0` the lines :math:`t = t(\alpha(u_0))`; each native circle along it (an iso-line
   :math:`v = v_0`) becomes that curve translated to it, :math:`C(t) + w_0\,\hat d` (reversed where it turns the
   other way); one on planes only becomes the rbcad curve it lies on; each range is :math:`t(\alpha)` of its ends.

Every number the result holds is then rbcad's: the curves are rbcad's own (translated: one rounding of each pole),
each parameter :math:`t(\alpha)` is solved to rounding, and the topology is the twin result's (only geometry is
written back).  The result is returned only if it passes ``BRepCheck``; where anything of an operand is outside
what the twins cover (a surface of revolution, an oblique extrusion, a curve on a lateral face that is no
iso-line, an arc across a curve's start) or the way back does not apply, :func:`twin_run` returns None and the
caller runs the boolean as it is.  An operand without a B-spline edge is used as it is.
"""

from __future__ import annotations

import math
from typing import Any, NamedTuple

import numpy as np
from OCP.BRep import BRep_Builder, BRep_Tool
from OCP.BRepAlgoAPI import BRepAlgoAPI_BooleanOperation, BRepAlgoAPI_Common, BRepAlgoAPI_Cut, BRepAlgoAPI_Fuse, BRepAlgoAPI_Splitter
from OCP.BRepBuilderAPI import BRepBuilderAPI_Copy
from OCP.BRepFeat import BRepFeat_MakePrism
from OCP.BRepTools import BRepTools, BRepTools_History
from OCP.Geom import Geom_Circle, Geom_CylindricalSurface, Geom_Plane, Geom_SurfaceOfLinearExtrusion
from OCP.Geom2d import Geom2d_Line
from OCP.GeomAPI import GeomAPI
from OCP.gp import gp_Ax2, gp_Ax3, gp_Dir, gp_Dir2d, gp_Pnt, gp_Pnt2d, gp_Vec
from OCP.TopAbs import TopAbs_EDGE, TopAbs_FACE, TopAbs_FORWARD, TopAbs_VERTEX
from OCP.TopLoc import TopLoc_Location
from OCP.TopoDS import TopoDS_Shape

from rbcad.errors import ShapeError
from rbcad.occ._compat import IndexedMapOfShape, ListOfShape, topods_edge, topods_face
from rbcad.occ.circle_maps import ON_CIRCLE, CircleMap, cross, located_circle_map, xyz
from rbcad.occ.crossings import Ancestors
from rbcad.occ.curves import bspline_rows
from rbcad.occ.shapes import distinct, has_spline_edge, is_valid, placed, shape_list, shapes_of, stored_pcurves, untrimmed_curve
from rbcad.occ.untouched import edges_only, kept_whole, untouched_on_planes

__all__ = [
    "twin_run",
    "twin_boolean",
    "TwinCut",
    "TwinFuse",
    "TwinCommon",
    "TwinSplitter",
    "TWIN_OPERATIONS",
    "guard_booleans",
    "TwinPrism",
]


_TURN = 2.0 * math.pi


def _native_circle(m: CircleMap) -> Any:
    """The ``Geom_Circle`` whose angle is ``m``'s :math:`\\alpha`."""
    return Geom_Circle(gp_Ax2(gp_Pnt(*m.center), gp_Dir(*m.normal), gp_Dir(*m.x)), m.radius)


def _twin_cylinder(m: CircleMap, direction: np.ndarray) -> Any:
    """The cylinder that is the extrusion of ``m``'s curve along the unit ``direction`` (±normal) in the parameters
    :math:`(\\alpha(u), v)`, or None where ``direction`` is not along the normal."""
    along = float(direction @ m.normal)
    if abs(abs(along) - 1.0) > ON_CIRCLE:
        return None
    frame = gp_Ax3(gp_Pnt(*m.center), gp_Dir(*direction), gp_Dir(*m.x))
    if along < 0:
        frame.YReverse()
    return Geom_CylindricalSurface(frame, m.radius)


class _Cylinder(NamedTuple):
    """A twin cylinder and the extrusion it stands for: the basis curve's map and the extrusion's direction."""

    surface: Any
    basis: CircleMap
    direction: np.ndarray


class _Frame(NamedTuple):
    r"""A circular cylinder's parametrisation :math:`o + r(\cos u\,x + \sin u\,y) + v\,a` (``y`` either way)."""

    origin: np.ndarray
    axis: np.ndarray
    x: np.ndarray
    y: np.ndarray
    radius: float


def _cylinder_frame(surface: Any) -> _Frame | None:
    """The :class:`_Frame` of a ``Geom_CylindricalSurface`` or of an extrusion of a ``Geom_Circle`` along its axis."""
    if isinstance(surface, Geom_CylindricalSurface):
        p = surface.Position()
        return _Frame(xyz(p.Location()), xyz(p.Direction()), xyz(p.XDirection()), xyz(p.YDirection()), surface.Radius())
    if not isinstance(surface, Geom_SurfaceOfLinearExtrusion):
        return None
    circle = untrimmed_curve(surface.BasisCurve())
    if not isinstance(circle, Geom_Circle):
        return None
    p, axis = circle.Position(), xyz(surface.Direction())
    if abs(abs(float(axis @ xyz(p.Direction()))) - 1.0) > ON_CIRCLE:
        return None
    return _Frame(xyz(p.Location()), axis, xyz(p.XDirection()), xyz(p.YDirection()), circle.Radius())


class _Lateral(NamedTuple):
    r"""A cylinder :math:`o + r(\cos u\,x + \sin u\,y) + v\,a` as the extrusion :math:`C(t) + w\,d` of an rbcad
    circle ``source`` of its radius on its axis: :math:`\alpha = s u + \delta` (``sign``, ``turn``),
    :math:`w = s (v + h)` (``height``), :math:`d = s a`, so that the two have one normal."""

    source: CircleMap
    sign: float
    turn: float
    height: float
    axis: np.ndarray

    def angle(self, u: float) -> float:
        return self.sign * u + self.turn

    def along(self, v: float) -> float:
        return self.sign * (v + self.height)

    @property
    def direction(self) -> np.ndarray:
        return self.sign * self.axis


def _lateral(frame: _Frame, m: CircleMap) -> _Lateral | None:
    """``frame``'s cylinder in terms of ``m``, or None where ``m`` is of another radius or off its axis."""
    scale = m.size + float(np.linalg.norm(frame.origin))
    offset = frame.origin - m.center
    height = float(offset @ frame.axis)
    if (
        abs(frame.radius - m.radius) > ON_CIRCLE * scale
        or abs(abs(float(frame.axis @ m.normal)) - 1.0) > ON_CIRCLE
        or np.linalg.norm(offset - height * frame.axis) > ON_CIRCLE * scale
    ):
        return None
    sign = math.copysign(1.0, float(cross(frame.x, frame.y) @ m.normal))
    turn = math.atan2(float(frame.x @ m.y), float(frame.x @ m.x))
    if abs(turn) <= ON_CIRCLE:
        turn = 0.0
    if abs(height) <= ON_CIRCLE * scale:
        height = 0.0
    return _Lateral(m, sign, turn, height, frame.axis)


class _Circles:
    """Registered circles as arrays, for finding those of a radius on an axis or in a plane at once (a plate with a
    hundred holes: a hundred faces, each against two hundred circles)."""

    def __init__(self, maps: list[CircleMap]) -> None:
        self.maps = maps
        self.centers = np.array([m.center for m in maps]).reshape(-1, 3)
        self.normals = np.array([m.normal for m in maps]).reshape(-1, 3)
        self.radii = np.array([m.radius for m in maps])
        self.sizes = np.array([m.size for m in maps])

    def _same(self, radius: float, axis: np.ndarray, offsets: np.ndarray, scale: np.ndarray) -> np.ndarray:
        return (
            (np.abs(self.radii - radius) <= ON_CIRCLE * scale)
            & (np.abs(np.abs(self.normals @ axis) - 1.0) <= ON_CIRCLE)
            & (np.linalg.norm(offsets, axis=1) <= ON_CIRCLE * scale)
        )

    def on_axis(self, origin: np.ndarray, axis: np.ndarray, radius: float) -> list[CircleMap]:
        """The circles of ``radius`` centred on the line through ``origin`` along the unit ``axis``, in order."""
        offsets = origin - self.centers
        across = offsets - np.outer(offsets @ axis, axis)
        scale = self.sizes + float(np.linalg.norm(origin))
        return [self.maps[i] for i in np.flatnonzero(self._same(radius, axis, across, scale))]

    def at(self, center: np.ndarray, normal: np.ndarray, radius: float) -> list[CircleMap]:
        """The circles of ``radius`` centred at ``center`` in the plane across ``normal``, in order."""
        return [self.maps[i] for i in np.flatnonzero(self._same(radius, normal, self.centers - center, self.sizes))]


class _Registry:
    """The rbcad circles and extrusions of a boolean's operands, as placed (the shape's frame)."""

    def __init__(self) -> None:
        self.circles: list[CircleMap] = []
        self.cylinders: list[_Cylinder] = []
        self._edges = IndexedMapOfShape()
        self._edge_maps: list[CircleMap | None] = []
        self._faces = IndexedMapOfShape()
        self._face_cylinders: list[_Cylinder | None] = []
        self.copiers: list[Any] = []  # each operand's BRepBuilderAPI_Copy, None for one left as it is
        self._circles = _Circles([])
        self._circles_sizes = (0, 0)

    def twin_of(self, part: Any) -> Any:
        """The twin of ``part``, a sub-shape of an operand twinned so far (:class:`_Refused` where it is none)."""
        for copier in self.copiers:
            try:
                return copier.ModifiedShape(part)
            except Exception:
                continue
        raise _Refused("a face that is no operand's")

    def edge_circle(self, edge: Any) -> CircleMap | None:
        """:func:`circle_map` of ``edge``'s 3-D curve as placed (computed once for each placed edge)."""
        index = self._edges.FindIndex(edge)
        if index == 0:
            index = self._edges.Add(edge)
            location = TopLoc_Location()
            self._edge_maps.append(located_circle_map(BRep_Tool.Curve_s(edge, location, 0.0, 0.0), location))
        return self._edge_maps[index - 1]

    def face_cylinder(self, face: Any) -> _Cylinder | None:
        """The twin cylinder of ``face`` as placed, if it lies on an extrusion of an rbcad circle along its normal
        (registered once for each placed face); :class:`_Refused` for an extrusion of one across its plane."""
        index = self._faces.FindIndex(face)
        if index == 0:
            index = self._faces.Add(face)
            self._face_cylinders.append(self._twin_of(face))
        return self._face_cylinders[index - 1]

    def _twin_of(self, face: Any) -> _Cylinder | None:
        location = TopLoc_Location()
        stored = BRep_Tool.Surface_s(face, location)
        if not isinstance(stored, Geom_SurfaceOfLinearExtrusion):
            return None
        basis = located_circle_map(stored.BasisCurve(), location)
        if basis is None:
            return None
        direction = xyz(stored.Direction().Transformed(location.Transformation()))
        twin = _twin_cylinder(basis, direction)
        if twin is None:
            raise _Refused("an extrusion of an rbcad circle across its plane")
        cylinder = _Cylinder(twin, basis, direction)
        self.cylinders.append(cylinder)
        return cylinder

    def source_of(self, circle: Any) -> CircleMap | None:
        """The first registered rbcad circle that ``circle`` (a ``Geom_Circle``) lies on: same centre, radius and
        plane."""
        found = self._arrays().at(xyz(circle.Location()), xyz(circle.Axis().Direction()), circle.Radius())
        return found[0] if found else None

    def lateral_of(self, surface: Any) -> _Lateral | None:
        """``surface`` — a cylinder, or an extrusion of a native circle along its axis — as an extrusion of a
        registered rbcad circle of its radius on its axis, or None where there is none.  The first registered one
        whose angle and turning are the cylinder's comes first: coaxial cylinders of one radius (stacked prisms, a
        bore through a plate and a hub) then become extrusions of one curve, one surface that the unifier merges."""
        frame = _cylinder_frame(surface)
        if frame is None:
            return None
        first = None
        for m in self._arrays().on_axis(frame.origin, frame.axis, frame.radius):
            lateral = _lateral(frame, m)
            if lateral is not None and lateral.sign > 0 and lateral.turn == 0.0:
                return lateral
            first = first or lateral
        return first

    def _arrays(self) -> _Circles:
        """The cylinders' bases, then the circles, as :class:`_Circles` (made again when either has grown)."""
        sizes = (len(self.cylinders), len(self.circles))
        if self._circles_sizes != sizes:
            self._circles = _Circles([c.basis for c in self.cylinders] + self.circles)
            self._circles_sizes = sizes
        return self._circles


def _edges_of(face: Any) -> list[Any]:
    return [topods_edge(e) for e in placed(face, TopAbs_EDGE)]


def _stored_pcurves(edge: Any, face: Any) -> tuple[Any, Any]:
    """The pcurve of ``edge`` on ``face`` and, on a seam, the second one (:func:`rbcad.occ.shapes.stored_pcurves`)."""
    first, second = stored_pcurves(edge, face)
    return first, (second if BRep_Tool.IsClosed_s(edge, topods_face(face.Oriented(TopAbs_FORWARD))) else None)


class _Iso(NamedTuple):
    """A pcurve that is a line along u (``along_u``: v constant) or along v: its origin and its direction's sign."""

    along_u: bool
    origin: tuple[float, float]
    sign: float


def _iso(pcurve: Any) -> _Iso | None:
    line = untrimmed_curve(pcurve)
    if not isinstance(line, Geom2d_Line):
        return None
    position = line.Position()
    d, o = position.Direction(), position.Location()
    if abs(d.Y()) <= ON_CIRCLE:
        return _Iso(True, (o.X(), o.Y()), math.copysign(1.0, d.X()))
    if abs(d.X()) <= ON_CIRCLE:
        return _Iso(False, (o.X(), o.Y()), math.copysign(1.0, d.Y()))
    return None


def _line(u: float, v: float, du: float, dv: float) -> Any:
    return Geom2d_Line(gp_Pnt2d(u, v), gp_Dir2d(du, dv))


class _Changes:
    """What one pass changes — faces' surfaces, edges' curves and ranges, pcurves — planned whole, then applied."""

    def __init__(self) -> None:
        self.surfaces: list[tuple[Any, Any]] = []
        self.curves: list[tuple[Any, Any, float, float]] = []
        self.pcurves: list[tuple[Any, Any, Any, Any]] = []
        self.plane_faces: list[Any] = []
        self.converted = IndexedMapOfShape()  # the edges given a new curve, unplaced
        self.extrusions: dict[tuple[int, float], Any] = {}  # one surface for the faces on one rbcad circle's extrusion

    def apply(self, shape: Any) -> None:
        """Surfaces, then pcurves on them, then curves and ranges, then the planes' pcurves of the new curves."""
        builder = BRep_Builder()
        for face, surface in self.surfaces:
            builder.UpdateFace(face, surface, TopLoc_Location(), BRep_Tool.Tolerance_s(face))
        for edge, face, first, second in self.pcurves:
            tolerance = BRep_Tool.Tolerance_s(edge)
            if second is None:
                builder.UpdateEdge(edge, first, face, tolerance)
            else:
                builder.UpdateEdge(topods_edge(edge.Oriented(TopAbs_FORWARD)), first, second, face, tolerance)
        for edge, curve, first, last in self.curves:
            builder.UpdateEdge(edge, curve, BRep_Tool.Tolerance_s(edge))
            builder.Range(edge, first, last)
        for face in self.plane_faces:
            plane = BRep_Tool.Surface_s(face).Pln()
            for edge in _edges_of(face):
                if self.converted.Contains(edge.Located(TopLoc_Location())):
                    curve = BRep_Tool.Curve_s(edge, 0.0, 0.0)
                    builder.UpdateEdge(edge, GeomAPI.To2d_s(curve, plane), face, BRep_Tool.Tolerance_s(edge))
        for edge, _, _, _ in self.curves:
            builder.SameParameter(edge, True)
            builder.SameRange(edge, True)
        BRepTools.RemoveUnusedPCurves_s(shape)


class _Refused(Exception):
    """What the twins do not cover: the boolean runs as it is."""


def _twin_edge(edge: Any, registry: _Registry, changes: _Changes) -> None:
    m = registry.edge_circle(edge)
    if m is None:
        return
    first, last = BRep_Tool.Range_s(edge)
    _plan_curve(changes, edge, _native_circle(m), m.angle(first), m.angle(last))


def _register_circles(shape: Any, registry: _Registry) -> None:
    for edge in placed(shape, TopAbs_EDGE):
        m = registry.edge_circle(topods_edge(edge))
        if m is not None:
            registry.circles.append(m)


def _cylinder_pcurve(iso: _Iso | None, edge: Any, basis: CircleMap, registry: _Registry) -> Any:
    """An edge's pcurve on an extrusion over ``basis``, in the twin cylinder's parameters :math:`(\\alpha(u), v)`."""
    if iso is None:
        raise _Refused("a curve on a lateral face is no iso-line")
    u, v = iso.origin
    if not iso.along_u:
        return _line(basis.angle(u), v, 0.0, iso.sign)
    m = registry.edge_circle(edge)
    if m is None:
        raise _Refused("an iso-line along a lateral face is no circle")
    first, last = BRep_Tool.Range_s(edge)
    ends = [basis.angle(u + iso.sign * s) for s in (first, last)]
    own = [m.angle(s) for s in (first, last)]
    slope = (ends[1] - ends[0]) / (own[1] - own[0])
    if abs(abs(slope) - 1.0) > 1e-9:
        raise _Refused("a cap's parameter is not its lateral face's")
    slope = math.copysign(1.0, slope)
    offset = ends[0] - slope * own[0]
    middle = 0.5 * (first + last)
    if abs(basis.angle(u + iso.sign * middle) - (offset + slope * m.angle(middle))) > 1e-12:
        raise _Refused("a cap's parameter is not its lateral face's")
    return _line(offset, v, slope, 0.0)


def _twin_face(face: Any, registry: _Registry, changes: _Changes) -> None:
    surface = BRep_Tool.Surface_s(face)
    if isinstance(surface, Geom_Plane):
        changes.plane_faces.append(face)
        return
    twin = registry.face_cylinder(face) if isinstance(surface, Geom_SurfaceOfLinearExtrusion) else None
    if twin is None:
        if any(changes.converted.Contains(e.Located(TopLoc_Location())) for e in _edges_of(face)):
            raise _Refused(f"an rbcad circle bounds a {type(surface).__name__} that is no cylinder")
        return
    basis = twin.basis
    changes.surfaces.append((face, twin.surface))
    for edge in _edges_of(face):
        first, second = _stored_pcurves(edge, face)
        new_first = _cylinder_pcurve(_iso(first), edge, basis, registry)
        new_second = None if second is None else _cylinder_pcurve(_iso(second), edge, basis, registry)
        changes.pcurves.append((edge, face, new_first, new_second))


def _register_cylinders(shape: Any, registry: _Registry) -> None:
    for face in placed(shape, TopAbs_FACE):
        registry.face_cylinder(topods_face(face))


def native_twin(shape: Any, registry: _Registry) -> Any:
    """A copy of ``shape`` with native circles and cylinders where it has rbcad ones, those registered (as placed);
    :class:`_Refused` where it has rbcad geometry the twins do not cover."""
    if not has_spline_edge(shape):
        registry.copiers.append(None)  # nothing rbcad: the operand itself
        return shape
    copier = BRepBuilderAPI_Copy(shape, False, False)
    registry.copiers.append(copier)
    copy = copier.Shape()
    changes = _Changes()
    _register_circles(copy, registry)
    _register_cylinders(copy, registry)
    for edge in distinct(copy, TopAbs_EDGE, located=True):
        _twin_edge(topods_edge(edge), registry, changes)
    for face in distinct(copy, TopAbs_FACE, located=True):
        _twin_face(topods_face(face), registry, changes)
    changes.apply(copy)
    return copy


def _circle_of(edge: Any) -> Any:
    """The ``Geom_Circle`` an edge's 3-D curve is (through trims), or None."""
    curve = untrimmed_curve(BRep_Tool.Curve_s(edge, 0.0, 0.0))
    return curve if isinstance(curve, Geom_Circle) else None


def _within_sweep(ends: list[float], sweep: float) -> list[float]:
    """Two angles of one arc moved by a whole number of turns so that the lower is in [0, 2 pi); :class:`_Refused`
    where the arc then leaves [0, sweep] (it crosses the curve's start)."""
    inside = min(ends) >= -1e-12 and max(ends) <= sweep + 1e-12
    turns = 0 if inside else math.floor((min(ends) + 1e-12) / _TURN)
    moved = [a - turns * _TURN for a in ends]
    if max(moved) > sweep + 1e-12:
        raise _Refused("an arc across an rbcad curve's start")
    return [min(max(a, 0.0), sweep) for a in moved]


def _reparametrised(source: CircleMap, angles: list[float], turns_forward: bool, move: gp_Vec | None) -> tuple[Any, float, float]:
    """``source``'s curve (moved, reversed where the edge turns the other way) and the edge's range on it."""
    curve = source.curve.Translated(move) if move is not None else source.curve.Copy()
    t = [source.parameter(a) for a in angles]
    if turns_forward:
        return curve, t[0], t[1]
    flip = source.first + source.last
    return curve.Reversed(), flip - t[0], flip - t[1]


def _back_pcurve(iso: _Iso | None, edge: Any, lateral: _Lateral, changes: _Changes) -> Any:
    """An edge's pcurve on a cylinder as on its rbcad extrusion; a circle along it planned as the source translated."""
    if iso is None:
        raise _Refused("a curve on a lateral face is no iso-line")
    source = lateral.source
    u, v = iso.origin
    if not iso.along_u:
        (angle,) = _within_sweep([lateral.angle(u)], source.sweep)
        return _line(source.parameter(angle), lateral.along(v), 0.0, iso.sign * lateral.sign)
    if _circle_of(edge) is None:
        raise _Refused("an iso-line along a lateral face is no circle")
    first, last = BRep_Tool.Range_s(edge)
    angles = _within_sweep([lateral.angle(u + iso.sign * first), lateral.angle(u + iso.sign * last)], source.sweep)
    height = lateral.along(v)
    forward = iso.sign * lateral.sign > 0
    curve, t_first, t_last = _reparametrised(source, angles, forward, gp_Vec(*(height * lateral.direction)))
    _plan_curve(changes, edge, curve, t_first, t_last)
    if forward:
        return _line(0.0, height, 1.0, 0.0)
    return _line(source.first + source.last, height, -1.0, 0.0)


def _plan_curve(changes: _Changes, edge: Any, curve: Any, first: float, last: float) -> None:
    """Plan ``edge``'s new curve; an edge planned already (one circle on two lateral faces: stacked coaxial prisms;
    or placed twice) must get the same curve, in its own frame, and the same range from both."""
    index = changes.converted.FindIndex(edge.Located(TopLoc_Location()))
    if index == 0:
        changes.converted.Add(edge.Located(TopLoc_Location()))
        changes.curves.append((edge, curve, first, last))
        return
    planned_edge, planned, planned_first, planned_last = changes.curves[index - 1]
    if not planned_edge.Location().IsEqual(edge.Location()):
        curve = curve.Transformed(planned_edge.Location().Multiplied(edge.Location().Inverted()).Transformation())
    if not _same_curve(planned, curve) or max(abs(planned_first - first), abs(planned_last - last)) > 1e-12 * (abs(last - first) + 1.0):
        raise _Refused("an edge on two rbcad lateral faces that parametrise it differently")


def _same_curve(a: Any, b: Any) -> bool:
    """Two B-splines with the same knots, weights and poles (to 64 ulps of their size)."""
    _, rows_a, knots_a, _ = bspline_rows(a)
    _, rows_b, knots_b, _ = bspline_rows(b)
    if rows_a.shape != rows_b.shape or knots_a.shape != knots_b.shape:
        return False
    scale = float(np.max(np.abs(rows_a)))
    return bool(
        np.max(np.abs(rows_a - rows_b)) <= ON_CIRCLE * scale
        and np.max(np.abs(knots_a - knots_b)) <= ON_CIRCLE * (1.0 + np.max(np.abs(knots_a)))
    )


def _back_lateral(face: Any, lateral: _Lateral, changes: _Changes) -> None:
    key = (id(lateral.source), lateral.sign)
    if key not in changes.extrusions:
        changes.extrusions[key] = Geom_SurfaceOfLinearExtrusion(lateral.source.curve.Copy(), gp_Dir(*lateral.direction))
    changes.surfaces.append((face, changes.extrusions[key]))
    for edge in _edges_of(face):
        first, second = _stored_pcurves(edge, face)
        new_first = _back_pcurve(_iso(first), edge, lateral, changes)
        new_second = None if second is None else _back_pcurve(_iso(second), edge, lateral, changes)
        changes.pcurves.append((edge, face, new_first, new_second))


def _source_angles(circle: Any, source: CircleMap, first: float, last: float) -> tuple[list[float], bool]:
    """The angles on ``source`` of a native circle's points at ``first`` and ``last``, and whether it turns as
    ``source`` does."""
    frame = circle.Position()
    x, normal = xyz(frame.XDirection()), xyz(frame.Direction())
    offset = math.atan2(float(x @ source.y), float(x @ source.x))
    forward = float(normal @ source.normal) > 0
    angles = [offset + a if forward else offset - a for a in (first, last)]
    return _within_sweep(angles, source.sweep), forward


def _back_plane_circles(shape: Any, registry: _Registry, changes: _Changes, faces_of: Any) -> None:
    """Native circles on planes only (a sketch's rbcad circles): the rbcad curve each lies on."""
    for edge in (topods_edge(e) for e in distinct(shape, TopAbs_EDGE, located=True)):
        circle = _circle_of(edge)
        if circle is None or changes.converted.Contains(edge.Located(TopLoc_Location())):
            continue
        source = registry.source_of(circle)
        if source is None:
            continue
        if not all(isinstance(BRep_Tool.Surface_s(topods_face(f)), Geom_Plane) for f in faces_of(edge)):
            raise _Refused("an rbcad circle on a face that is no plane")
        angles, forward = _source_angles(circle, source, *BRep_Tool.Range_s(edge))
        curve, t_first, t_last = _reparametrised(source, angles, forward, None)
        _plan_curve(changes, edge, curve, t_first, t_last)


def rbcad_form(shape: Any, registry: _Registry) -> None:
    """``shape`` (a boolean of twins) with rbcad's curves and surfaces again, in place; :class:`_Refused` where a
    twin's circle or cylinder cannot be written back exactly."""
    changes = _Changes()
    for face in (topods_face(f) for f in distinct(shape, TopAbs_FACE, located=True)):
        surface = BRep_Tool.Surface_s(face)
        if isinstance(surface, Geom_Plane):
            changes.plane_faces.append(face)
            continue
        lateral = registry.lateral_of(surface)
        if lateral is not None:
            _back_lateral(face, lateral, changes)
    _back_plane_circles(shape, registry, changes, Ancestors(shape, TopAbs_EDGE, TopAbs_FACE).of)
    changes.apply(shape)


def _same_settings(operation: Any) -> Any:
    """A new operation of ``operation``'s kind (OpenCascade's own) with its fuzzy value, glue, non-destructive,
    inversion and parallel settings."""
    kind = next(k for k in type(operation).__mro__ if k.__module__.startswith("OCP"))
    fresh = kind()
    fresh.SetFuzzyValue(operation.FuzzyValue())
    fresh.SetNonDestructive(operation.NonDestructive())
    fresh.SetGlue(operation.Glue())
    fresh.SetCheckInverted(operation.CheckInverted())
    fresh.SetRunParallel(operation.RunParallel())
    return fresh


def _listed(shapes: list[Any]) -> Any:
    listed = ListOfShape()
    for shape in shapes:
        listed.Append(shape)
    return listed


def _written_back(result: Any, registry: _Registry) -> Any:
    """The twins' ``result`` in rbcad's curves (:func:`rbcad_form`: geometry only, the topology as it is), if it is
    valid (``BRepCheck``), else None; :class:`_Refused` from :func:`rbcad_form`."""
    rbcad_form(result, registry)
    return result if is_valid(result) else None


class _TwinRun:
    """A boolean run on twins: its result and, when asked for (build123d asks, CadQuery does not), its record from
    the operands as given (:func:`_composed_history`)."""

    def __init__(self, shape: Any, originals: list[Any], copiers: list[Any], boolean: Any) -> None:
        self.shape = shape
        self._inputs = (originals, copiers, boolean)
        self._history: Any = None

    @property
    def history(self) -> Any:
        if self._history is None:
            self._history = _composed_history(*self._inputs)
        return self._history


def _composed_history(originals: list[Any], copiers: list[Any], boolean: Any) -> Any:
    """The record from the operands as given to the result: each one's vertices, edges and faces to their twins
    (``BRepBuilderAPI_Copy``), then the twins' as the boolean recorded them."""
    after = boolean.History()
    history = BRepTools_History()
    for original, copier in zip(originals, copiers):
        for kind in (TopAbs_VERTEX, TopAbs_EDGE, TopAbs_FACE):
            for part in placed(original, kind):
                twin = part if copier is None else copier.ModifiedShape(part)
                if after.IsRemoved(twin):
                    history.Remove(part)
                    continue
                images = shape_list(after.Modified(twin))
                for image in images or ([] if copier is None else [twin]):  # an operand left as it is: untouched
                    history.AddModified(part, image)
                for made in shape_list(after.Generated(twin)):
                    history.AddGenerated(part, made)
    return history


def twin_run(arguments: list[Any], tools: list[Any], operation: Any) -> _TwinRun | None:
    """The boolean ``operation`` (a ``BRepAlgoAPI_Cut``/``Fuse``/``Common`` or ``Splitter``, whose settings are
    kept; it is not run) of ``arguments`` and ``tools`` (``TopoDS_Shape``) computed on their native twins and
    written back in rbcad's curves, with its record from the operands as given; None where the operands have no
    rbcad circle, the twins do not cover them, or the result would not be valid."""
    arguments, tools = shapes_of(arguments, "arguments"), shapes_of(tools, "tools")
    if not isinstance(operation, (BRepAlgoAPI_BooleanOperation, BRepAlgoAPI_Splitter)):
        raise ShapeError(f"operation must be a BRepAlgoAPI_Cut, _Fuse, _Common or _Splitter, got {type(operation).__name__}")
    registry = _Registry()
    try:
        twins = [native_twin(s, registry) for s in arguments], [native_twin(s, registry) for s in tools]
        if not registry.circles:
            return None
        boolean = _same_settings(operation)
        boolean.SetArguments(_listed(twins[0]))
        boolean.SetTools(_listed(twins[1]))
        boolean.Build()
        if not boolean.IsDone():
            return None
        result = _written_back(boolean.Shape(), registry)
    except _Refused:
        return None
    return None if result is None else _TwinRun(result, [*arguments, *tools], registry.copiers, boolean)


def twin_boolean(arguments: list[Any], tools: list[Any], operation: Any) -> Any:
    """:func:`twin_run`'s shape (None where it gives none)."""
    run = twin_run(arguments, tools, operation)
    return None if run is None else run.shape


class _OnTwins:
    """A boolean operation's ``Build`` run by :func:`twin_run` where it applies; its ``Shape``, ``History``,
    ``Modified``, ``Generated``, ``IsDeleted`` and ``IsDone`` are then the twins'; OpenCascade's own elsewhere, and
    where OpenCascade's boolean is exact as it is: flat operands whose rbcad circles no other operand reaches
    (:func:`rbcad.occ.untouched.untouched_on_planes`: a sketch's holes inside its outline), without the twins' round trip."""

    _rbcad_run: _TwinRun | None = None

    def SetArguments(self, shapes: Any) -> None:
        self._rbcad_arguments = shape_list(shapes)
        super().SetArguments(shapes)  # type: ignore[misc]

    def SetTools(self, shapes: Any) -> None:
        self._rbcad_tools = shape_list(shapes)
        super().SetTools(shapes)  # type: ignore[misc]

    def Build(self, *progress: Any) -> None:
        arguments, tools = getattr(self, "_rbcad_arguments", None), getattr(self, "_rbcad_tools", [])
        self._rbcad_run = None
        if arguments is None or untouched_on_planes([*arguments, *tools], self.FuzzyValue()):  # type: ignore[attr-defined]
            super().Build(*progress)  # type: ignore[misc]  # nothing to twin, or exact as it is (rbcad.occ.untouched)
            return
        operands = [*arguments, *tools]
        built = edges_only(operands)
        if built:  # OpenCascade's own first: kept if it computed no point on an rbcad circle
            super().Build(*progress)  # type: ignore[misc]
            if super().IsDone() and kept_whole(self, operands):  # type: ignore[misc]
                return
        self._rbcad_run = twin_run(arguments, tools, self)
        if self._rbcad_run is None and not built:
            super().Build(*progress)  # type: ignore[misc]

    def IsDone(self) -> bool:
        return self._rbcad_run is not None or bool(super().IsDone())  # type: ignore[misc]

    def Shape(self) -> Any:
        return self._rbcad_run.shape if self._rbcad_run is not None else super().Shape()  # type: ignore[misc]

    def History(self) -> Any:
        return self._rbcad_run.history if self._rbcad_run is not None else super().History()  # type: ignore[misc]

    def Modified(self, shape: Any) -> Any:
        return self._rbcad_run.history.Modified(shape) if self._rbcad_run is not None else super().Modified(shape)  # type: ignore[misc]

    def Generated(self, shape: Any) -> Any:
        return self._rbcad_run.history.Generated(shape) if self._rbcad_run is not None else super().Generated(shape)  # type: ignore[misc]

    def IsDeleted(self, shape: Any) -> bool:
        if self._rbcad_run is not None:
            return bool(self._rbcad_run.history.IsRemoved(shape))
        return bool(super().IsDeleted(shape))  # type: ignore[misc]


class TwinCut(_OnTwins, BRepAlgoAPI_Cut):
    """``BRepAlgoAPI_Cut`` on native twins (:class:`_OnTwins`)."""


class TwinFuse(_OnTwins, BRepAlgoAPI_Fuse):
    """``BRepAlgoAPI_Fuse`` on native twins (:class:`_OnTwins`)."""


class TwinCommon(_OnTwins, BRepAlgoAPI_Common):
    """``BRepAlgoAPI_Common`` on native twins (:class:`_OnTwins`)."""


class TwinSplitter(_OnTwins, BRepAlgoAPI_Splitter):
    """``BRepAlgoAPI_Splitter`` on native twins (:class:`_OnTwins`)."""


#: OpenCascade's boolean operations and the ones that run on twins.
TWIN_OPERATIONS = {
    "BRepAlgoAPI_Cut": TwinCut,
    "BRepAlgoAPI_Fuse": TwinFuse,
    "BRepAlgoAPI_Common": TwinCommon,
    "BRepAlgoAPI_Splitter": TwinSplitter,
}


def guard_booleans(module: Any) -> None:
    """Put the :data:`TWIN_OPERATIONS` in ``module``'s namespace (a library module that imported OpenCascade's
    booleans from OCP) in place of OpenCascade's; once: a second call, or a module without them, changes nothing."""
    for name, twin in TWIN_OPERATIONS.items():
        if getattr(module, name, None) is twin.__mro__[2]:
            setattr(module, name, twin)


class TwinPrism:
    """``BRepFeat_MakePrism(Sbase, Pbase, Skface, direction, Fuse, Modify)`` built on the native twins of ``Sbase``
    and ``Pbase`` and written back in rbcad's curves (as :func:`twin_boolean`) where that applies; OpenCascade's own
    feature on the shapes as given elsewhere.  ``Perform(height or face)``, ``PerformThruAll()``,
    ``PerformUntilEnd()``, ``Shape()`` and ``IsDone()`` as the feature has them; any other method is the feature's
    own, run on the shapes as given."""

    def __init__(self, sbase: Any, pbase: Any, skface: Any, direction: Any, fuse: int, modify: bool) -> None:
        self._arguments = (sbase, pbase, skface, direction, fuse, modify)
        self._calls: list[tuple[str, tuple[Any, ...]]] = []
        self._shape: Any = None
        self._plain: Any = None

    def Perform(self, *arguments: Any) -> None:
        self._call("Perform", arguments)

    def PerformThruAll(self) -> None:
        self._call("PerformThruAll", ())

    def PerformUntilEnd(self) -> None:
        self._call("PerformUntilEnd", ())

    def IsDone(self) -> bool:
        return self._result() is not None or bool(self._feature().IsDone())

    def Shape(self) -> Any:
        result = self._result()
        return result if result is not None else self._feature().Shape()

    def __getattr__(self, name: str) -> Any:
        return getattr(self._feature(), name)

    def _call(self, name: str, arguments: tuple[Any, ...]) -> None:
        self._calls.append((name, arguments))
        self._shape = None
        if self._plain is not None:
            getattr(self._plain, name)(*arguments)

    def _feature(self) -> Any:
        """OpenCascade's feature on the shapes as given, with the calls made so far."""
        if self._plain is None:
            self._plain = BRepFeat_MakePrism(*self._arguments)
            for name, arguments in self._calls:
                getattr(self._plain, name)(*arguments)
        return self._plain

    def _result(self) -> Any:
        """The twins' result, or None once the feature runs on the shapes as given."""
        if self._plain is None and self._shape is None:
            self._shape = self._twin_result()
            if self._shape is None:
                self._feature()
        return None if self._plain is not None else self._shape

    def _twin_result(self) -> Any:
        sbase, pbase, skface, direction, fuse, modify = self._arguments
        registry = _Registry()
        try:
            twins = native_twin(sbase, registry), native_twin(pbase, registry)
            if not registry.circles or not skface.IsNull():
                return None
            feature = BRepFeat_MakePrism(twins[0], topods_face(twins[1]), skface, direction, fuse, modify)
            for name, arguments in self._calls:
                getattr(feature, name)(*(registry.twin_of(a) if isinstance(a, TopoDS_Shape) else a for a in arguments))
            return _written_back(feature.Shape(), registry) if feature.IsDone() else None
        except _Refused:
            return None
