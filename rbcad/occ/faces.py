"""Planar faces bounded by rbcad curves: discs and annuli (OCP 7.9 and 8.0)."""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeFace, BRepBuilderAPI_MakeWire
from OCP.BRepCheck import BRepCheck_Analyzer
from OCP.ShapeFix import ShapeFix_Face

from rbcad.analysis.measures import plane_of
from rbcad.errors import NotPlanarError, OpenCascadeError, RbcadError, ShapeError
from rbcad.kernel.curve import RationalCurve
from rbcad.occ.curves import to_topods_edge
from rbcad.occ.representation import DEFAULT_REPRESENTATION, check_representation, edge_curves

__all__ = ["closed_wire", "planar_face"]


def closed_wire(curve: RationalCurve, *, representation: str = DEFAULT_REPRESENTATION) -> Any:
    """A closed ``TopoDS_Wire`` of a closed 3-D curve: one edge, or one per Bézier span (``representation="per-span"``)."""

    if not curve.is_closed():
        raise ShapeError("a face boundary must be a closed curve; this one does not end where it starts")
    maker = BRepBuilderAPI_MakeWire()
    for piece in edge_curves(curve, representation):
        maker.Add(to_topods_edge(piece, representation="as-built"))
    if not maker.IsDone():
        raise OpenCascadeError(f"BRepBuilderAPI_MakeWire failed with error {maker.Error()}")
    return maker.Wire()


def planar_face(
    outer: RationalCurve,
    holes: Sequence[RationalCurve] = (),
    *,
    representation: str = DEFAULT_REPRESENTATION,
    hole_representation: str | None = None,
) -> Any:
    """A planar ``TopoDS_Face`` bounded by the closed curve ``outer`` with ``holes`` cut out.

    Every curve must be closed and all must lie in one plane
    (:func:`rbcad.analysis.plane_of`); hole orientation is fixed by
    ``ShapeFix_Face``.  ``representation``: see :mod:`rbcad.occ.representation`; ``hole_representation`` (default:
    the same) that of the holes — a polygon outline wants ``"per-span"`` (one edge per side: a prism of it then has
    one flat face per side, which OpenCascade measures right; one edge around the corners makes one C0 lateral face
    that ``BRepGProp`` integrates 2.8 % off, docs/opencascade.md §21) while its round holes stay one edge each.
    """

    check_representation(representation)
    hole_representation = check_representation(representation if hole_representation is None else hole_representation)
    point, normal = plane_of(outer)
    for i, hole in enumerate(holes):
        p, n = plane_of(hole)
        if abs(abs(float(n @ normal)) - 1) > 1e-12 or abs(float((p - point) @ normal)) > 1e-9 * max(1.0, float(abs(point).max())):
            raise NotPlanarError(f"holes[{i}] does not lie in the plane of the outer boundary")
    try:
        maker = BRepBuilderAPI_MakeFace(closed_wire(outer, representation=representation), True)
        for hole in holes:
            maker.Add(closed_wire(hole, representation=hole_representation))
        if not maker.IsDone():
            raise OpenCascadeError(f"BRepBuilderAPI_MakeFace failed with error {maker.Error()}")
        face = maker.Face()
        if holes:  # one closed wire is oriented by BRepLib_MakeFace itself (CheckInside); holes added are not
            fixer = ShapeFix_Face(face)
            fixer.FixOrientation()
            fixer.Perform()
            face = fixer.Face()
    except RbcadError:
        raise
    except Exception as exc:
        raise OpenCascadeError(f"could not make the face: {type(exc).__name__}: {exc}") from exc
    if not BRepCheck_Analyzer(face).IsValid():
        raise OpenCascadeError("the face is not valid (BRepCheck_Analyzer); are the holes inside the outer boundary?")
    return face
