r"""Faces on left-handed cylinders, cones, spheres and tori made right-handed for STEP: :func:`right_handed_faces`.

STEP's axis placement holds right-handed frames only.  A face on a cylinder, cone, sphere or torus in a left-handed
frame (``UReversed``: its normal into the surface, as :func:`rbcad.occ.convert.to_native.to_native` makes it where a
B-spline face's material lies on the other side of the recognised surface) is measured right by OpenCascade, but
OpenCascade's writer writes only the frame's axis and x direction (``GeomToStep_MakeAxis2Placement3d``) and its reader
makes them right-handed: the surface comes back with its u running the other way under the pcurves as written, and the
face may be read back turned inside out, its volume contribution with the other sign (docs/opencascade.md §36;
trj4_k1_geo-ac-214.stp's tori).  rbcad's writers
(:func:`rbcad.occ.step.export_step`, :func:`rbcad.occ.step.convert_step`) write such a face the way OpenCascade's own
inward faces are: on a right-handed surface, the face reversed.

The surface :math:`S_R = ` ``UReversed`` of the left-handed one holds the same points,
:math:`S_R(c - u, v) = S_L(u, v)` with :math:`c` = ``UReversedParameter(0)`` = :math:`2\pi`, its normal
:math:`-N_L`; every pcurve is mirrored :math:`u \mapsto c - u` (exact: an affine map), a seam's two pcurves exchanged
(the mirror moves each to the other side), the face's wires reversed (counter-clockwise again in the mirrored
parameters) and the face reversed wherever it is used, so that its material normal stays :math:`N_L`.  Everything
is changed in place (the shells and compounds that hold the face keep their order), so the names and colours of an
XCAF document still point at their shapes; :func:`right_handed_copy` leaves a user's shape as it is.

The shape in memory keeps its left-handed faces: turned right-handed there, the union of two such cylinders leaves
one face more after ``ShapeUpgrade_UnifySameDomain`` than the native twins' (tests/test_chains.py), so the turn is
made for the file only.
"""

from __future__ import annotations

from collections.abc import Iterable
from typing import Any

from OCP.BRep import BRep_Builder, BRep_Tool
from OCP.BRepBuilderAPI import BRepBuilderAPI_Copy
from OCP.Geom import Geom_ElementarySurface, Geom_Plane
from OCP.gp import gp_Ax2d, gp_Dir2d, gp_Pnt2d, gp_Trsf2d
from OCP.TopAbs import TopAbs_COMPOUND, TopAbs_COMPSOLID, TopAbs_EDGE, TopAbs_FACE, TopAbs_FORWARD, TopAbs_SHELL, TopAbs_SOLID
from OCP.TopExp import TopExp_Explorer
from OCP.TopLoc import TopLoc_Location
from OCP.TopoDS import TopoDS_Iterator

from rbcad.occ._compat import topods_edge, topods_face
from rbcad.occ.shapes import distinct, stored_pcurves, unwrap, unwrap_face

__all__ = ["is_left_handed", "right_handed_copy", "right_handed_faces"]

_CONTAINERS = (TopAbs_COMPOUND, TopAbs_COMPSOLID, TopAbs_SOLID, TopAbs_SHELL)  # what can hold a face


def is_left_handed(face: Any) -> bool:
    """The face's surface is a cylinder, cone, sphere or torus in a left-handed frame (which STEP cannot hold).

    Raises
    ------
    ShapeError
        ``face`` is not a face (``TopoDS_Face``, or a build123d / CadQuery face)."""
    surface = BRep_Tool.Surface_s(unwrap_face(face))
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
    torus made right-handed, in place (see the module), and reversed in every container of ``shape`` that holds it
    (``shape`` itself, if a face, is the caller's to reverse); returns how many.  A :class:`~rbcad.errors.ShapeError`
    where ``shape`` is no shape or one of ``faces`` no face."""
    shape = unwrap(shape)
    faces = [unwrap_face(face) for face in faces]
    builder = BRep_Builder()
    turned = [topods_face(face.Oriented(TopAbs_FORWARD)) for face in faces if is_left_handed(face)]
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


def right_handed_copy(shape: Any) -> Any:
    """``shape`` itself when none of its faces is left-handed; otherwise a copy (its geometry shared) with every such
    face made right-handed (:func:`right_handed_faces`); a ``TopoDS_Shape``.  A :class:`~rbcad.errors.ShapeError` where
    ``shape`` is no shape (``TopoDS_Shape``, or a build123d / CadQuery shape)."""
    shape = unwrap(shape)
    if not any(is_left_handed(face) for face in distinct(shape, TopAbs_FACE)):
        return shape
    copy = BRepBuilderAPI_Copy(shape, False, False).Shape()
    right_handed_faces(copy, distinct(copy, TopAbs_FACE))
    return copy.Reversed() if copy.ShapeType() == TopAbs_FACE else copy  # a face alone: no container reverses it
