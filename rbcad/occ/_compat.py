"""The few OCP names that moved between OCP 7.9 and OCP 8.0, in one place.

OCP 8.0 replaced the TColgp/TColStd array classes by ``OCP.collections``
(``Array1_gp_Pnt``, ``Array1_double``, ``Array1_int``, ``Array2_gp_Pnt``,
``Array2_double``) and renamed the static downcast ``TopoDS.Edge_s`` to
``TopoDS.Edge``.  Everything else in rbcad imports these from here.
"""

from __future__ import annotations

from typing import Any

from OCP.TopoDS import TopoDS

try:  # OCP >= 8.0
    from OCP.collections import (  # type: ignore[import-not-found]
        Array1_double as Array1OfReal,
        Array1_gp_Pnt as Array1OfPnt,
        Array1_gp_Pnt2d as Array1OfPnt2d,
        Array1_int as Array1OfInteger,
        Array2_double as Array2OfReal,
        Array2_gp_Pnt as Array2OfPnt,
    )

    from OCP.collections import IndexedMap_TopoDS_Shape_TopTools_ShapeMapHasher as IndexedMapOfShape  # type: ignore
    from OCP.collections import Sequence_TDF_Label as LabelSequence  # type: ignore
    from OCP.collections import List_TopoDS_Shape as ListOfShape  # type: ignore

    OCP_COLLECTIONS = True
except ImportError:  # OCP 7.9
    from OCP.TColgp import TColgp_Array1OfPnt as Array1OfPnt  # type: ignore[no-redef]
    from OCP.TColgp import TColgp_Array1OfPnt2d as Array1OfPnt2d  # type: ignore[no-redef]
    from OCP.TColgp import TColgp_Array2OfPnt as Array2OfPnt  # type: ignore[no-redef]
    from OCP.TColStd import TColStd_Array1OfInteger as Array1OfInteger  # type: ignore[no-redef]
    from OCP.TColStd import TColStd_Array1OfReal as Array1OfReal  # type: ignore[no-redef]
    from OCP.TColStd import TColStd_Array2OfReal as Array2OfReal  # type: ignore[no-redef]
    from OCP.TopTools import TopTools_IndexedMapOfShape as IndexedMapOfShape  # type: ignore[no-redef]
    from OCP.TDF import TDF_LabelSequence as LabelSequence  # type: ignore[no-redef]
    from OCP.TopTools import TopTools_ListOfShape as ListOfShape  # type: ignore[no-redef]

    OCP_COLLECTIONS = False

__all__ = [
    "Array1OfPnt",
    "Array1OfPnt2d",
    "Array1OfReal",
    "Array1OfInteger",
    "Array2OfPnt",
    "Array2OfReal",
    "IndexedMapOfShape",
    "LabelSequence",
    "ListOfShape",
    "OCP_COLLECTIONS",
    "topods_edge",
]


def topods_edge(shape: Any) -> Any:
    """Downcast a ``TopoDS_Shape`` to ``TopoDS_Edge`` (``TopoDS.Edge`` or ``TopoDS.Edge_s``)."""
    downcast = getattr(TopoDS, "Edge", None) or TopoDS.Edge_s
    return downcast(shape)
