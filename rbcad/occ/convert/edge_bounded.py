r"""An input face measured as its 3-D edges bound it: each pcurve refitted to its own 3-D curve on the face's own surface.

A file whose pcurves lie off their 3-D curves (trj2_io1-id-203.stp: cubic pcurves that meet their circles at
``BRepCheck``'s 23 points and bulge 0.024 mm between them, the edges' tolerance 1e-7 mm) holds two faces in one: the
domain its pcurves bound, which the input's measures integrate, and the one its 3-D edges bound, which its
neighbours meet and which a conversion onto the exact curves gives.  :func:`edge_bounded_measures` integrates the
second, on the input's own surface, so that a conversion can be checked against it to the tolerance where the first
is known only to the gaps (:func:`rbcad.occ.verify.gap_slacks`, capped at
:data:`~rbcad.occ.verify.GAP_SLACK_LIMIT`).  A face is left out where its 3-D curves leave its surface (no face is
bounded by them then), where it has a degenerated edge (no 3-D curve to follow) or a seam, where its surface is
periodic (a refit could land on another period), or where a refit misses.
"""

from __future__ import annotations

from collections.abc import Sequence
from typing import Any

import numpy as np
from OCP.BRep import BRep_Builder, BRep_Tool
from OCP.ShapeAnalysis import ShapeAnalysis_Surface
from OCP.TopAbs import TopAbs_EDGE
from OCP.TopExp import TopExp_Explorer

from rbcad.occ._compat import topods_edge
from rbcad.occ.convert.pcurves import fit_pcurve
from rbcad.occ.integrals import FaceIntegrals, face_list
from rbcad.occ.shapes import stored_pcurves, working_copy

__all__ = ["edge_bounded_measures"]


def edge_bounded_measures(shape: Any, faces: Sequence[int], on_surface: float, allowed: float) -> dict[int, tuple[float, float]]:
    """``{k: (area, volume contribution)}`` of the placed faces ``faces`` of ``shape`` (``face_list`` order) bounded
    by their 3-D edges (see the module), span by span; a face is left out where one of its 3-D curves lies farther
    than ``on_surface`` from its surface or a refit misses it by more than ``allowed`` (model units).  ``shape`` is
    not changed: a copy is refitted."""

    if not faces:
        return {}
    placed = face_list(working_copy(shape))
    integrate = FaceIntegrals()
    return {k: integrate(placed[k]) for k in faces if _refitted(placed[k], on_surface, allowed)}


def _refitted(face: Any, on_surface: float, allowed: float) -> bool:
    """Every pcurve of ``face`` (of a copy) refitted in place to its 3-D curve; False where that cannot be done."""

    surface = BRep_Tool.Surface_s(face)
    if surface.IsUPeriodic() or surface.IsVPeriodic():
        return False  # a refit could land on another period: measured, a pocketed cylinder's face lost a band of it
    analysis = ShapeAnalysis_Surface(surface)
    builder = BRep_Builder()
    explorer = TopExp_Explorer(face, TopAbs_EDGE)
    while explorer.More():
        edge = topods_edge(explorer.Current())
        explorer.Next()
        curve = BRep_Tool.Curve_s(edge, 0.0, 0.0)
        if BRep_Tool.Degenerated_s(edge) or curve is None:
            return False
        if BRep_Tool.IsClosed_s(edge, face):
            return False  # a seam: on a closed surface, as above
        fitted = _along(curve, stored_pcurves(edge, face)[0], BRep_Tool.Range_s(edge), surface, analysis, on_surface, allowed)
        if fitted is None:
            return False
        builder.UpdateEdge(edge, fitted, face, BRep_Tool.Tolerance_s(edge))
    return True


def _along(curve: Any, old: Any, bounds: tuple[float, float], surface: Any, analysis: Any, on_surface: float, allowed: float) -> Any:
    """A pcurve on ``surface`` fitted to the 3-D ``curve`` over ``bounds`` (the edge's range), each point's parameters
    found from the ``old`` pcurve's (C0 at the curve's knots); None where the fit misses by more than ``allowed`` or
    a point of the curve lies farther than ``on_surface`` from the surface."""

    if old is None:
        return None
    first, last = (float(t) for t in bounds)
    knots = [curve.Knot(i) for i in range(1, curve.NbKnots() + 1)] if hasattr(curve, "NbKnots") else []
    breaks = np.unique(np.clip([first, last, *knots], first, last))
    farthest = 0.0

    def target(ts: np.ndarray) -> np.ndarray:
        nonlocal farthest
        out = np.empty((len(ts), 2))
        for k, t in enumerate(ts):
            point = curve.Value(float(t))
            found = analysis.NextValueOfUV(old.Value(float(t)), point, 1e-15, -1.0)
            farthest = max(farthest, surface.Value(found.X(), found.Y()).Distance(point))
            out[k] = found.X(), found.Y()
        return out

    pcurve, error = fit_pcurve(target, first, last, breaks, surface, allowed)
    return pcurve if error <= allowed and farthest <= on_surface else None
