"""Unwrapping build123d / CadQuery shapes to OCP ``TopoDS_Shape`` and walking their edges."""

from __future__ import annotations

from collections.abc import Iterator
from typing import Any

from rbcad.errors import ShapeError

__all__ = ["unwrap", "edges_of"]


def unwrap(shape: Any) -> Any:
    """The ``TopoDS_Shape`` of a build123d or CadQuery shape (or the shape itself)."""
    from OCP.TopoDS import TopoDS_Shape

    inner = getattr(shape, "wrapped", shape)
    if not isinstance(inner, TopoDS_Shape):
        raise ShapeError(f"expected an OpenCascade shape (TopoDS_Shape, build123d or CadQuery shape), got {type(shape).__name__}")
    if inner.IsNull():
        raise ShapeError("the shape is null (empty)")
    return inner


def edges_of(shape: Any) -> Iterator[Any]:
    """Every distinct ``TopoDS_Edge`` of ``shape`` (shared edges once)."""
    from OCP.TopAbs import TopAbs_EDGE
    from OCP.TopExp import TopExp

    from rbcad.occ._compat import IndexedMapOfShape, topods_edge

    edge_map = IndexedMapOfShape()
    mapper = TopExp.MapShapes_s
    mapper(unwrap(shape), TopAbs_EDGE, edge_map)
    for i in range(1, edge_map.Extent() + 1):
        yield topods_edge(edge_map.FindKey(i))
