r"""A STEP model's edge loops started where OpenCascade's reader gives every seam edge its two pcurves the right way round.

A seam edge (a ``SEAM_CURVE`` with a pcurve on each side of the surface's seam) is used twice in its face's edge
loop, once each way.  OpenCascade's reader (``StepToTopoDS_TranslateEdgeLoop``) makes one edge of it and, at each
use, stores the pair of pcurves it chose for that use with ``BRep_Builder.UpdateEdge``, which ignores the edge's
orientation: the loop's last use of the edge decides, and when that use reads as reversed (its
``ORIENTED_EDGE``, its ``EDGE_CURVE``'s sense, its ``FACE_BOUND``'s and its face's, composed) the pair is
stored swapped.  A loop whose seam edges are all swapped is one period off and shape healing moves it back; a hole
that crosses a seam cuts it in two edges, which OpenCascade's writer lists as (forward, reversed) and (reversed,
forward), so one comes back swapped and one not, and healing (``ShapeFix_Wire``'s ``FixEdgeCurves`` then
``FixNotchedEdges``) removes both: a sphere with a hole across its seam is read back as the hole's cap (1192 ->
64.7 mm², a B-spline sphere, in OCP 7.9 and 8.0), a hollow sphere holed through both walls loses its faces even on
native spheres (docs/opencascade.md §44).

:func:`order_seam_loops` starts each such loop where every seam edge's last use reads as forward (else where every
one's reads as reversed, which healing repairs).  An edge loop is cyclic (ISO 10303-42): the same loop, the same
entities, no geometry touched.
"""

from __future__ import annotations

from typing import Any

from OCP.StepGeom import StepGeom_SeamCurve
from OCP.StepShape import StepShape_EdgeCurve, StepShape_EdgeLoop, StepShape_FaceSurface

__all__ = ["order_seam_loops", "seam_loop_start"]


def order_seam_loops(model: Any) -> int:
    """Start every edge loop of the STEP ``model`` (a writer's ``StepData_StepModel``, before it is printed) with a
    seam edge in it where the reader gets its pcurves right (see the module); the number of loops started anew."""

    started = 0
    faces = model.Entities()
    faces.SelectType(StepShape_FaceSurface.get_type_descriptor_s(), True)  # and its kinds: ADVANCED_FACE, ...
    faces.Start()
    while faces.More():
        face = faces.Value()
        for k in range(1, face.NbBounds() + 1):
            bound = face.BoundsValue(k)
            loop = bound.Bound()
            if isinstance(loop, StepShape_EdgeLoop) and _start_anew(loop, bound.Orientation() == face.SameSense()):
                started += 1
        faces.Next()
    return started


def _start_anew(loop: Any, bound_forward: bool) -> bool:
    """Rotate ``loop``'s list of oriented edges to :func:`seam_loop_start` of its seam uses; whether it moved."""

    edges = [loop.EdgeListValue(j) for j in range(1, loop.NbEdgeList() + 1)]
    seams: list[Any] = []  # pybind11 gives one live entity one Python object: seams are told apart by identity
    uses: list[tuple[int, bool] | None] = []
    for oriented in edges:
        edge = oriented.EdgeElement()
        if isinstance(edge, StepShape_EdgeCurve) and isinstance(edge.EdgeGeometry(), StepGeom_SeamCurve):
            seam = next((n for n, known in enumerate(seams) if known is edge), None)
            if seam is None:
                seams.append(edge)
                seam = len(seams) - 1
            uses.append((seam, (oriented.Orientation() == edge.SameSense()) == bound_forward))
        else:
            uses.append(None)
    start = seam_loop_start(uses)
    if not start:
        return False
    array = loop.EdgeList()
    for j, oriented in enumerate(edges[start:] + edges[:start]):
        array.SetValue(array.Lower() + j, oriented)
    return True


def seam_loop_start(uses: list[tuple[int, bool] | None]) -> int | None:
    """Where a loop should start: ``uses[j]`` is ``(seam, forward)`` for the ``j``-th edge when it is a seam edge
    (which one, and whether this use reads as forward), else None.

    The first ``s`` at which, going round from ``s``, each seam used once each way has its forward use last;
    else the first at which each has its reversed use last; 0 when the loop already starts so, and None when no
    start does (or there is no such seam).
    """

    n = len(uses)
    pairs: dict[int, dict[bool, int]] = {}
    for j, use in enumerate(uses):
        if use is not None:
            pairs.setdefault(use[0], {})[use[1]] = j
    both = [(found[True], found[False]) for found in pairs.values() if len(found) == 2]
    if not both:
        return None
    for last_forward in (True, False):
        for s in range(n):
            after = [((f - s) % n > (r - s) % n) == last_forward for f, r in both]
            if all(after):
                return s
    return None
