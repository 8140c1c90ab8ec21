r"""Profiles for OpenCascade's draft prisms: closed B-spline edges cut in three, as OpenCascade cuts its own circles.

``BRepFill_Evolved`` — behind ``BRepFeat_MakeDPrism`` (CadQuery's ``cutThruAll``, ``cutBlind("last")``, build123d's
``extrude(until=...)`` with a taper) and ``LocOpe_DPrism`` (both libraries' ``extrude(taper=...)``) — cuts every edge of
the profile before it builds its medial axis: a closed ``Geom2d_Circle`` into three pieces, any other curve only at its
curvature extrema and inflexions, of which a circle has none.  A profile bounded by one closed B-spline edge (rbcad's
circles, OpenCascade's own NURBS circle) is a contour of one piece, and ``MAT2d_Mat2d::CreateMat`` then reads the first
item of an empty bisector list: the process ends (docs/opencascade.md §14).

:func:`with_closed_edges_cut` gives such a profile the cut OpenCascade gives a native circle: each closed B-spline or
Bézier edge becomes three edges of the same curve over the thirds of its range, or one per arc of a construction of
several (the same points, exact), so the draft's result has the native twin's topology before ``clean()``.  :func:`guarded` wraps the two OpenCascade
constructors so, and :func:`guard` puts the wrapped ones in a library's module where it calls them (the build123d and
CadQuery adapters do, on import).

A draft of angle 0 — CadQuery's ``cutThruAll()``, ``cutBlind("last")``, ``extrude("next")``, all through
``BRepFeat_MakeDPrism`` — is a straight prism along the normal of the profile's plane, which ``BRepFeat_MakePrism``
builds by sweeping the profile (``LocOpe_Prism``) where the draft prism builds a medial axis and *approximates* the
offset of every B-spline edge (``BRepFill_Evolved``): the holes' walls 1e-8 off the exact surface, their faces cut in
three, 11x the native twin's STEP file.  :func:`straight_where_untapered` makes the draft-prism constructor give
``BRepFeat_MakePrism`` there — same arguments, same ``Perform*`` methods (both are ``BRepFeat_Form``), same direction
(OCCT's ``LocOpe_DPrism`` sweeps along the plane's :math:`\hat x \times \hat y`, the face's orientation aside;
measured against it) — for a planar profile with a B-spline or Bézier edge; every other call stays the draft prism.
That prism is built on the native twins of the solid and the profile where they are rbcad's circles
(:class:`rbcad.occ.twins.TwinPrism`: OpenCascade marches a plane across an extrusion over a B-spline,
docs/opencascade.md §48), and OpenCascade's ``BRepFeat_MakePrism`` on the shapes as given elsewhere.
"""

from __future__ import annotations

from collections.abc import Callable
from typing import Any

from OCP.BRep import BRep_Builder, BRep_Tool
from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeEdge, BRepBuilderAPI_MakeFace
from OCP.BRepLib import BRepLib
from OCP.BRepTools import BRepTools, BRepTools_WireExplorer
from OCP.Geom import Geom_BezierCurve, Geom_BSplineCurve, Geom_Plane
from OCP.gp import gp_Dir
from OCP.TopAbs import TopAbs_REVERSED, TopAbs_WIRE
from OCP.TopExp import TopExp, TopExp_Explorer
from OCP.TopoDS import TopoDS_Wire

from rbcad.occ._compat import topods_wire
from rbcad.occ.shapes import face_surface, has_spline_edge
from rbcad.occ.twins import TwinPrism

__all__ = ["PIECES", "with_closed_edges_cut", "guarded", "straight_where_untapered", "guard"]

#: The pieces of a closed edge: as many as ``BRepFill_Evolved``'s ``CutEdge`` makes of a closed circle.
PIECES = 3


def _cut_edge(edge: Any) -> list[Any] | None:
    """The edges of a closed B-spline or Bézier edge between its cuts (:func:`_cuts`), in the wire's order (``edge``'s
    orientation kept); None for any other edge."""

    if BRep_Tool.Degenerated_s(edge) or not TopExp.FirstVertex_s(edge).IsSame(TopExp.LastVertex_s(edge)):
        return None
    curve = BRep_Tool.Curve_s(edge, 0.0, 0.0)
    if not isinstance(curve, (Geom_BSplineCurve, Geom_BezierCurve)):
        return None
    first, last = BRep_Tool.Range_s(edge)
    cuts = _cuts(curve, first, last)
    vertices = [TopExp.FirstVertex_s(edge)]
    vertices += [BRepBuilderAPI_MakeEdge(curve, cuts[k], cuts[k + 1]).Vertex1() for k in range(1, len(cuts) - 1)]
    vertices.append(vertices[0])
    pieces = [BRepBuilderAPI_MakeEdge(curve, vertices[k], vertices[k + 1], cuts[k], cuts[k + 1]).Edge() for k in range(len(cuts) - 1)]
    return [piece.Reversed() for piece in reversed(pieces)] if edge.Orientation() == TopAbs_REVERSED else pieces


def _cuts(curve: Any, first: float, last: float) -> list[float]:
    """Where to cut a closed curve over ``[first, last]``: at its Bézier joints (knots of full multiplicity, the
    construction's arcs: the quadratic circle's four) when there are at least two inside, else at the thirds."""

    joints: list[float] = []
    if isinstance(curve, Geom_BSplineCurve):
        joints = [
            curve.Knot(i) for i in range(1, curve.NbKnots() + 1) if first < curve.Knot(i) < last and curve.Multiplicity(i) >= curve.Degree()
        ]
    if len(joints) >= PIECES - 1:
        return [first, *joints, last]
    return [first + (last - first) * k / PIECES for k in range(PIECES + 1)]


def _cut_wire(wire: Any, face: Any) -> Any | None:
    """``wire`` of ``face`` with its closed B-spline edges cut (:func:`_cut_edge`), or None if it has none."""

    builder, out, cut = BRep_Builder(), TopoDS_Wire(), False
    builder.MakeWire(out)
    explorer = BRepTools_WireExplorer(wire, face)
    while explorer.More():
        edge = explorer.Current()
        pieces = _cut_edge(edge)
        cut = cut or pieces is not None
        for piece in pieces or [edge]:
            builder.Add(out, piece)
        explorer.Next()
    out.Orientation(wire.Orientation())
    return out if cut else None


def with_closed_edges_cut(face: Any) -> Any:
    """``face`` (a planar ``TopoDS_Face``) with every closed B-spline or Bézier edge of its wires cut in
    :data:`PIECES` edges of the same curve or more (:func:`_cuts`); ``face`` itself when it has none."""

    outer = BRepTools.OuterWire_s(face)
    wires, cut = [], False
    explorer = TopExp_Explorer(face, TopAbs_WIRE)
    while explorer.More():
        wire = topods_wire(explorer.Current())
        new = _cut_wire(wire, face)
        cut = cut or new is not None
        wires.append((wire.IsSame(outer), new if new is not None else wire))
        explorer.Next()
    if not cut:
        return face
    maker = BRepBuilderAPI_MakeFace(BRep_Tool.Surface_s(face), next(w for is_outer, w in wires if is_outer), True)
    for is_outer, wire in wires:
        if not is_outer:
            maker.Add(wire)
    result = maker.Face()
    BRepLib.BuildCurves3d_s(result)
    result.Orientation(face.Orientation())
    return result


def guarded(constructor: Callable[..., Any], face_argument: int) -> Callable[..., Any]:
    """``constructor`` (``BRepFeat_MakeDPrism``: the face is argument 1; ``LocOpe_DPrism``: 0) called with its profile
    face cut by :func:`with_closed_edges_cut`; every other argument as given."""

    def call(*args: Any) -> Any:
        args = (*args[:face_argument], with_closed_edges_cut(args[face_argument]), *args[face_argument + 1 :])
        return constructor(*args)

    call.__name__ = call.__qualname__ = getattr(constructor, "__name__", "constructor")
    call.__doc__ = f"{call.__name__}, its profile's closed B-spline edges cut in {PIECES} (rbcad.occ.evolved)."
    call.rbcad_guarded = True  # type: ignore[attr-defined]
    return call


def _plane_normal(face: Any) -> Any | None:
    r"""The normal :math:`\hat x \times \hat y` of the face's plane (``gp_Dir``), or None for a face on no plane."""
    surface = face_surface(face)
    if not isinstance(surface, Geom_Plane):
        return None
    position = surface.Pln().Position()
    return gp_Dir(position.XDirection().Crossed(position.YDirection()).XYZ())


def straight_where_untapered(constructor: Callable[..., Any]) -> Callable[..., Any]:
    """``BRepFeat_MakeDPrism(Sbase, Pbase, Skface, Angle, Fuse, Modify)`` that is ``BRepFeat_MakePrism(Sbase, Pbase,
    Skface, normal, Fuse, Modify)`` (on native twins: :class:`rbcad.occ.twins.TwinPrism`) where ``Angle`` is 0 and ``Pbase`` is planar with a B-spline or Bézier edge (the
    module's text), and ``constructor`` — the guarded draft prism — otherwise."""

    def call(*args: Any) -> Any:
        if len(args) == 6 and args[3] == 0.0:
            normal = _plane_normal(args[1])
            if normal is not None and has_spline_edge(args[1]):
                sbase, pbase, skface, _, fuse, modify = args
                return TwinPrism(sbase, pbase, skface, normal, int(fuse), modify)
        return constructor(*args)

    call.__name__ = call.__qualname__ = getattr(constructor, "__name__", "constructor")
    call.__doc__ = f"{call.__name__}: a straight prism where untapered on a B-spline profile, else {constructor.__doc__}"
    call.rbcad_guarded = True  # type: ignore[attr-defined]
    return call


def guard(module: Any) -> None:
    """Replace ``BRepFeat_MakeDPrism`` (the face is argument 1; untapered on a B-spline profile, a straight prism:
    :func:`straight_where_untapered`) and ``LocOpe_DPrism`` (argument 0) in ``module``'s namespace — a library module
    that imported them from OCP — by their :func:`guarded` forms; once: a second call, or a module without them,
    changes nothing."""
    for name, face_argument in (("BRepFeat_MakeDPrism", 1), ("LocOpe_DPrism", 0)):
        constructor = getattr(module, name, None)
        if constructor is not None and not getattr(constructor, "rbcad_guarded", False):
            wrapped = guarded(constructor, face_argument)
            setattr(module, name, straight_where_untapered(wrapped) if name == "BRepFeat_MakeDPrism" else wrapped)
