r"""Faces on left-handed cylinders, cones, spheres and tori made right-handed: :func:`right_handed_faces`.

A face whose B-spline is recognised as a cylinder, cone, sphere or torus whose normal points against the face's
(its material on the other side) needs that surface with its normal turned.  For a plane a right-handed frame does it
(the opposite normal, :func:`rbcad.occ.convert.native_surfaces.surface_replacement`); the others' normal is fixed by
their frame's handedness (a right-handed cylinder's points outwards), so turning it takes ``UReversed``, a
*left-handed* frame.  OpenCascade measures such a face right, but STEP's axis placement holds right-handed frames
only: every writer (rbcad's, build123d's ``export_step``, CadQuery's ``exportStep``) writes it turned inside out
(docs/opencascade.md §36; trj4_k1_geo-ac-214.stp: a torus face's volume contribution read back with the other sign).

So the face is made right-handed in the way OpenCascade's own faces are: the surface :math:`S_R = ` ``UReversed``
of the left-handed one (the same points, :math:`S_R(c - u, v) = S_L(u, v)` with :math:`c` =
``UReversedParameter(0)`` = :math:`2\pi`, its normal :math:`-N_L`), every pcurve mirrored :math:`u \mapsto c - u`
(exact: an affine map), a seam's two pcurves exchanged (the mirror moves each to the other side), the face's wires
reversed (counter-clockwise again in the mirrored parameters) and the face reversed wherever it is used, so that its
material normal stays :math:`N_L`.  Everything is changed in place (the shells and compounds that hold the face
keep their order), so the names and colours of an XCAF document still point at their shapes.
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

from OCP.BRep import BRep_Builder, BRep_Tool
from OCP.Geom import Geom_ElementarySurface, Geom_Plane
from OCP.gp import gp_Ax2d, gp_Dir2d, gp_Pnt2d, gp_Trsf2d
from OCP.TopAbs import TopAbs_COMPOUND, TopAbs_COMPSOLID, TopAbs_EDGE, TopAbs_FACE, TopAbs_FORWARD, TopAbs_SHELL, TopAbs_SOLID
from OCP.TopExp import TopExp_Explorer
from OCP.TopLoc import TopLoc_Location
from OCP.TopoDS import TopoDS_Iterator

from rbcad.occ._compat import topods_edge
from rbcad.occ.shapes import stored_pcurves

__all__ = ["is_left_handed", "right_handed_faces"]

_CONTAINERS = (TopAbs_COMPOUND, TopAbs_COMPSOLID, TopAbs_SOLID, TopAbs_SHELL)  # what can hold a face


def is_left_handed(face: Any) -> bool:
    """The face's surface is a cylinder, cone, sphere or torus in a left-handed frame (which STEP cannot hold)."""
    surface = BRep_Tool.Surface_s(face)
    return isinstance(surface, Geom_ElementarySurface) and not isinstance(surface, Geom_Plane) and not surface.Position().Direct()


def _children(shape: Any) -> list[Any]:
    """The sub-shapes ``shape`` holds directly, each as ``TopoDS_Iterator`` gives it (orientation and place composed)."""
    found = []
    iterator = TopoDS_Iterator(shape)
    while iterator.More():
        found.append(iterator.Value())
        iterator.Next()
    return found


def _refill(builder: Any, shape: Any, children: list[Any], turned: Any) -> None:
    """``shape`` holding ``children`` again in their order, those for which ``turned(child)`` is true reversed."""
    shape.Free(True)
    for child in children:
        builder.Remove(shape, child)
    for child in children:
        builder.Add(shape, child.Reversed() if turned(child) else child)


def _mirror(surface: Any) -> Any:
    """The map :math:`(u, v) \\mapsto (c - u, v)` of ``surface`` 's parameters onto its ``UReversed`` copy's."""
    middle = 0.5 * surface.UReversedParameter(0.0)
    mirror = gp_Trsf2d()
    mirror.SetMirror(gp_Ax2d(gp_Pnt2d(middle, 0.0), gp_Dir2d(0.0, 1.0)))
    return mirror


def _uses(face: Any) -> list[tuple[Any, Any, Any, tuple[float, float]]]:
    """Each distinct edge of ``face`` (FORWARD), its stored pcurves (the second None unless a seam) and range on it."""
    uses: list[tuple[Any, Any, Any, tuple[float, float]]] = []
    seen: list[Any] = []
    explorer = TopExp_Explorer(face, TopAbs_EDGE)
    while explorer.More():
        edge = topods_edge(explorer.Current())
        explorer.Next()
        if any(edge.IsSame(other) for other in seen):
            continue
        seen.append(edge)
        first, second = stored_pcurves(edge, face)
        seam = bool(BRep_Tool.IsClosed_s(edge, face))
        uses.append((topods_edge(edge.Oriented(TopAbs_FORWARD)), first, second if seam else None, BRep_Tool.Range_s(edge, face)))
    return uses


def _turn(builder: Any, face: Any) -> None:
    """One face (unplaced, as ``BRep_Builder`` updates it) on its surface's ``UReversed`` copy, its pcurves mirrored
    and its wires reversed."""
    location = TopLoc_Location()
    surface = BRep_Tool.Surface_s(face, location)
    mirror = _mirror(surface)
    uses = _uses(face)
    builder.UpdateFace(face, surface.UReversed(), location, BRep_Tool.Tolerance_s(face))
    for edge, first, second, (low, high) in uses:
        tolerance = BRep_Tool.Tolerance_s(edge)
        if second is None:
            builder.UpdateEdge(edge, first.Transformed(mirror), face, tolerance)
        else:  # the mirror puts each of a seam's pcurves on the other's side
            builder.UpdateEdge(edge, second.Transformed(mirror), first.Transformed(mirror), face, tolerance)
        builder.Range(edge, face, low, high)
    _refill(builder, face, _children(face), lambda wire: True)


def right_handed_faces(shape: Any, faces: Iterable[Any]) -> int:
    """Every face of ``faces`` (distinct, unplaced faces of ``shape``) on a left-handed cylinder, cone, sphere or
    torus made right-handed, in place (see the module); returns how many."""
    builder = BRep_Builder()
    turned = [face for face in faces if is_left_handed(face)]
    for face in turned:
        _turn(builder, face)
    if not turned:
        return 0
    targets = {face.TShape() for face in turned}

    def is_target(child: Any) -> bool:
        return child.ShapeType() == TopAbs_FACE and child.TShape() in targets

    visited: set[Any] = set()
    pending = [shape]
    while pending:
        container = pending.pop()
        if container.TShape() in visited:
            continue
        visited.add(container.TShape())
        children = _children(container)
        pending += [child for child in children if child.ShapeType() in _CONTAINERS]
        if any(is_target(child) for child in children):
            _refill(builder, container, children, is_target)
    return len(turned)
