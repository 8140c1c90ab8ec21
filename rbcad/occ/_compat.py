"""The few OCP names that moved between OCP 7.9 and OCP 8.0, in one place.

OCP 8.0 replaced the TColgp/TColStd array classes by ``OCP.collections``
(``Array1_gp_Pnt``, ``Array1_double``, ``Array1_int``, ``Array2_gp_Pnt``,
``Array2_double``) and dropped the ``_s`` spelling of the static downcasts
(``TopoDS.Edge_s`` is ``TopoDS.Edge`` only).  Everything else in rbcad imports
these from here.  Other static methods keep their ``_s`` name in both
(``BRep_Tool.Curve_s``, ``BRepGProp.VolumePropertiesGK_s``, ``TopExp.MapShapes_s``,
checked by ``tests/test_occ_curves.py``), so rbcad calls those directly.
"""

from __future__ import annotations

from typing import Any

from OCP.TopoDS import TopoDS

try:  # OCP >= 8.0
    from OCP.collections import Array1_double as Array1OfReal
    from OCP.collections import Array1_gp_Pnt as Array1OfPnt
    from OCP.collections import Array1_gp_Pnt2d as Array1OfPnt2d
    from OCP.collections import Array1_int as Array1OfInteger
    from OCP.collections import Array2_double as Array2OfReal
    from OCP.collections import Array2_gp_Pnt as Array2OfPnt
    from OCP.collections import IndexedDataMap_TopoDS_Shape_List_TopoDS_Shape_TopTools_ShapeMapHasher as IndexedDataMapOfShapeListOfShape
    from OCP.collections import IndexedMap_TopoDS_Shape_TopTools_ShapeMapHasher as IndexedMapOfShape
    from OCP.collections import List_TopoDS_Shape as ListOfShape
    from OCP.collections import Sequence_TDF_Label as LabelSequence

    OCP_COLLECTIONS = True
except ImportError:  # OCP 7.9
    from OCP.TColgp import TColgp_Array1OfPnt as Array1OfPnt
    from OCP.TColgp import TColgp_Array1OfPnt2d as Array1OfPnt2d
    from OCP.TColgp import TColgp_Array2OfPnt as Array2OfPnt
    from OCP.TColStd import TColStd_Array1OfInteger as Array1OfInteger
    from OCP.TColStd import TColStd_Array1OfReal as Array1OfReal
    from OCP.TColStd import TColStd_Array2OfReal as Array2OfReal
    from OCP.TDF import TDF_LabelSequence as LabelSequence
    from OCP.TopTools import TopTools_IndexedDataMapOfShapeListOfShape as IndexedDataMapOfShapeListOfShape
    from OCP.TopTools import TopTools_IndexedMapOfShape as IndexedMapOfShape
    from OCP.TopTools import TopTools_ListOfShape as ListOfShape

    OCP_COLLECTIONS = False

__all__ = [
    "Array1OfPnt",
    "Array1OfPnt2d",
    "Array1OfReal",
    "Array1OfInteger",
    "Array2OfPnt",
    "Array2OfReal",
    "IndexedDataMapOfShapeListOfShape",
    "IndexedMapOfShape",
    "LabelSequence",
    "ListOfShape",
    "OCP_COLLECTIONS",
    "topods_edge",
    "topods_face",
    "topods_shell",
    "topods_solid",
    "topods_wire",
    "topods_vertex",
    "box2d_bounds",
]


def _downcast(kind: str) -> Any:
    return getattr(TopoDS, kind, None) or getattr(TopoDS, kind + "_s")


def topods_edge(shape: Any) -> Any:
    """Downcast a ``TopoDS_Shape`` to ``TopoDS_Edge``."""
    return _downcast("Edge")(shape)


def topods_face(shape: Any) -> Any:
    """Downcast a ``TopoDS_Shape`` to ``TopoDS_Face``."""
    return _downcast("Face")(shape)


def topods_shell(shape: Any) -> Any:
    """Downcast a ``TopoDS_Shape`` to ``TopoDS_Shell``."""
    return _downcast("Shell")(shape)


def topods_wire(shape: Any) -> Any:
    """Downcast a ``TopoDS_Shape`` to ``TopoDS_Wire``."""
    return _downcast("Wire")(shape)


def topods_solid(shape: Any) -> Any:
    """Downcast a ``TopoDS_Shape`` to ``TopoDS_Solid``."""
    return _downcast("Solid")(shape)


def topods_vertex(shape: Any) -> Any:
    """Downcast a ``TopoDS_Shape`` to ``TopoDS_Vertex``."""
    return _downcast("Vertex")(shape)


def box2d_bounds(box: Any) -> tuple[float, float, float, float]:
    """``(xmin, xmax, ymin, ymax)`` of a ``Bnd_Box2d`` (gap included): OCP 8.0's ``Get()`` returns a struct pybind11
    cannot convert, so its ``GetXMin`` & co. are used there; OCP 7.9 has only ``Get()``."""
    if hasattr(box, "GetXMin"):
        return float(box.GetXMin()), float(box.GetXMax()), float(box.GetYMin()), float(box.GetYMax())
    xmin, ymin, xmax, ymax = box.Get()
    return float(xmin), float(xmax), float(ymin), float(ymax)
