r"""Booleans that OpenCascade computes exactly on rbcad geometry as it is: flat operands whose rbcad circles no other
operand reaches.

OpenCascade's booleans (``BOPAlgo_PaveFiller``) intersect every operand with every other, and what it computes on a
B-spline numerically is where they meet: a vertex where another operand's edge crosses an rbcad circle, a section
where a surface crosses an extrusion over one (docs/opencascade.md §48, which the twins of :mod:`rbcad.occ.twins`
avoid).  On flat operands — every face that an rbcad circle bounds a plane — nothing is marched, and where no other
operand's edge, vertex or face reaches an rbcad circle, no point is computed on one either: each rbcad edge goes into
the result whole, with its own curve and range (a sketch's holes inside its outline, a pattern's discs apart, rings
about one centre).  OpenCascade's own boolean is then exact and runs without the twins' round trip (copies,
recognition, write-back and ``BRepCheck``): a bore through a plate with holes 2.5 ms against 3.6 on twins, a pattern of
holes about even with them, the check included (``scripts/bench_twins.py``, benchmarks/RESULTS.md §30).

:func:`untouched_on_planes` tells when, conservatively: an rbcad circle :math:`|p - c| = R` in the plane
:math:`(p - c)\cdot n = 0` lies on the sphere :math:`|p - c| = R`, so a piece of another operand is clear of it
where its bounding box lies inside the sphere (every corner closer to :math:`c` than :math:`R - m`) or outside it
(the box farther than :math:`R + m`; a circle's box is :math:`c \pm R\sqrt{1 - n_i^2}` along each axis :math:`i`); a circle of another
operand in the same plane is clear where the two circles are apart (:math:`|c_1 - c_2| > R_1 + R_2 + m`) or nested
(:math:`|c_1 - c_2| < |R_1 - R_2| - m`), whatever arcs of them the edges are; a planar face in the same plane meets
the circle only through its edges, one in another plane :math:`(p - q)\cdot k = 0` not at all where
:math:`|(c - q)\cdot k| > R\sqrt{1 - (n\cdot k)^2} + m` (the circle's distances to the plane range over
:math:`(c - q)\cdot k \pm R\sqrt{1 - (n\cdot k)^2}`).  The margin :math:`m` is four
times the operands' largest tolerance plus the boolean's fuzzy value: what OpenCascade itself counts as touching.
"""

from __future__ import annotations

from typing import Any, NamedTuple

import numpy as np
from OCP.Bnd import Bnd_Box
from OCP.BRep import BRep_Tool
from OCP.BRepBndLib import BRepBndLib
from OCP.Geom import Geom_BezierCurve, Geom_BSplineCurve, Geom_Circle, Geom_Plane
from OCP.TopAbs import TopAbs_EDGE, TopAbs_FACE, TopAbs_VERTEX
from OCP.TopExp import TopExp_Explorer
from OCP.TopLoc import TopLoc_Location

from rbcad.occ._compat import IndexedMapOfShape, topods_edge, topods_face
from rbcad.occ.circle_maps import ON_CIRCLE, located_circle_map, placement_matrix
from rbcad.occ.shapes import has_spline_edge, placed, shape_list, shapes_of, untrimmed_curve

__all__ = ["untouched_on_planes", "edges_only", "kept_whole"]

_NAN3 = (float("nan"),) * 3
#: The eight corners of a box as choices of its high (True) or low side along x, y and z.
_CORNERS = np.array([[[bool(k & 4), bool(k & 2), bool(k & 1)]] for k in range(8)])

#: A circle: centre, normal, radius.
_Circle = tuple[tuple[float, float, float], tuple[float, float, float], float]
#: A piece of an operand: an edge, a face or a free vertex — its box (low, high; NaN for a circle, whose box is the
#: circle's own), its plane (point, normal: a planar face's, else NaN) and its circle (an edge's, else None).
_Piece = tuple[tuple[float, ...], tuple[float, ...], tuple[float, ...], tuple[float, ...], _Circle | None]


class _Described(NamedTuple):
    """An operand in its own frame: its rbcad circles, its pieces, its tolerance."""

    rbcad: list[_Circle]
    pieces: list[_Piece]
    tolerance: float


def _box(shape: Any) -> tuple[tuple[float, ...], tuple[float, ...]]:
    box = Bnd_Box()
    BRepBndLib.Add_s(shape, box, False)
    return box.CornerMin().Coord(), box.CornerMax().Coord()


def _edge_circle(edge: Any) -> tuple[_Circle | None, bool]:
    """The circle ``edge`` lies on, as placed, and whether it is an rbcad one (a B-spline that is exactly a circle)."""
    location = TopLoc_Location()
    curve = BRep_Tool.Curve_s(edge, location, 0.0, 0.0)
    if isinstance(curve, (Geom_BSplineCurve, Geom_BezierCurve)):
        found = located_circle_map(curve, location)
        if found is None:
            return None, False
        return (tuple(found.center), tuple(found.normal), found.radius), True
    circle = untrimmed_curve(curve)
    if not isinstance(circle, Geom_Circle):
        return None, False
    position = circle.Position().Transformed(location.Transformation())
    return (position.Location().Coord(), position.Direction().Coord(), circle.Radius()), False


def _described(shape: Any) -> _Described | None:
    """``shape`` in its own frame; None where a B-spline edge bounds a face that is no plane (a lateral face over an
    rbcad circle: the twins' case, told first)."""
    faces = [topods_face(f) for f in placed(shape, TopAbs_FACE)]
    surfaces = [BRep_Tool.Surface_s(face) for face in faces]  # as placed in the shape
    if any(not isinstance(surface, Geom_Plane) and has_spline_edge(face) for face, surface in zip(faces, surfaces)):
        return None
    rbcad: list[_Circle] = []
    pieces: list[_Piece] = []
    for edge in (topods_edge(e) for e in placed(shape, TopAbs_EDGE)):
        circle, ours = _edge_circle(edge)
        if circle is not None and ours:
            rbcad.append(circle)
        low, high = (_NAN3, _NAN3) if circle is not None else _box(edge)
        pieces.append((low, high, _NAN3, _NAN3, circle))
    for face, surface in zip(faces, surfaces):
        if isinstance(surface, Geom_Plane):
            position = surface.Position()
            pieces.append((_NAN3, _NAN3, position.Location().Coord(), position.Direction().Coord(), None))
        else:
            pieces.append((*_box(face), _NAN3, _NAN3, None))
    free = TopExp_Explorer(shape, TopAbs_VERTEX, TopAbs_EDGE)
    while free.More():
        pieces.append((*_box(free.Current()), _NAN3, _NAN3, None))
        free.Next()
    return _Described(rbcad, pieces, BRep_Tool.MaxTolerance_s(shape, TopAbs_VERTEX) if pieces else 0.0)


class _Placed(NamedTuple):
    """Circles of all operands as placed, as arrays (a NaN row: no circle), each row with its operand's index."""

    owner: np.ndarray
    centers: np.ndarray
    normals: np.ndarray
    radii: np.ndarray


class _Pieces(NamedTuple):
    """Pieces of all operands as placed, as arrays: boxes, planes, circles, each row with its operand's index."""

    owner: np.ndarray
    low: np.ndarray
    high: np.ndarray
    plane_points: np.ndarray
    plane_normals: np.ndarray
    circles: _Placed


def _moved(points: np.ndarray, matrices: np.ndarray) -> np.ndarray:
    return np.einsum("rij,rj->ri", matrices[:, :, :3], points) + matrices[:, :, 3]


def _turned(vectors: np.ndarray, matrices: np.ndarray) -> np.ndarray:
    return np.einsum("rij,rj->ri", matrices[:, :, :3], vectors)


def _placed_circles(owner: np.ndarray, circles: list[_Circle], matrices: np.ndarray) -> _Placed:
    if not circles:
        return _Placed(owner, np.zeros((0, 3)), np.zeros((0, 3)), np.zeros(0))
    rows = matrices[owner]
    centers = _moved(np.array([c[0] for c in circles], dtype=float), rows)
    normals = _turned(np.array([c[1] for c in circles], dtype=float), rows)
    return _Placed(owner, centers, normals, np.array([c[2] for c in circles], dtype=float))


def _placed_pieces(pieces: list[_Piece], owner: np.ndarray, matrices: np.ndarray) -> _Pieces:
    r"""The pieces as placed: a box the bounds of its moved corners, a circle's box its moved circle's
    (:math:`c \pm R\sqrt{1 - n_i^2}`), planes and circles moved."""
    rows = matrices[owner]
    circles = _placed_circles(owner, [p[4] or (_NAN3, _NAN3, float("nan")) for p in pieces], matrices)
    low, high = np.array([p[0] for p in pieces], dtype=float), np.array([p[1] for p in pieces], dtype=float)
    corners = np.einsum("rij,krj->kri", rows[:, :, :3], np.where(_CORNERS, high[None], low[None])) + rows[None, :, :, 3]
    half = circles.radii[:, None] * np.sqrt(np.maximum(0.0, 1.0 - circles.normals**2))
    is_circle = np.array([p[4] is not None for p in pieces])[:, None]
    return _Pieces(
        owner,
        np.where(is_circle, circles.centers - half, corners.min(axis=0)),
        np.where(is_circle, circles.centers + half, corners.max(axis=0)),
        _moved(np.array([p[2] for p in pieces], dtype=float), rows),
        _turned(np.array([p[3] for p in pieces], dtype=float), rows),
        circles,
    )


def _clear_by_box(mine: _Placed, pieces: _Pieces, margin: float) -> np.ndarray:
    """Circle ``i`` against piece ``j``'s box: inside or outside the sphere the circle lies on."""
    c, r = mine.centers[:, None, :], mine.radii[:, None]
    low, high = pieces.low[None], pieces.high[None]
    nearest = np.linalg.norm(np.clip(c, low, high) - c, axis=2)
    farthest = np.linalg.norm(np.maximum(np.abs(low - c), np.abs(high - c)), axis=2)
    return (farthest < r - margin) | (nearest > r + margin)


def _clear_by_plane(mine: _Placed, pieces: _Pieces, margin: float) -> np.ndarray:
    """Circle ``i`` against piece ``j``'s plane: the circle's own (its edges decide), or one it does not reach."""
    c, n, r = mine.centers[:, None, :], mine.normals[:, None, :], mine.radii[:, None]
    across = np.sum(pieces.plane_normals[None] * n, axis=2)
    height = np.abs(np.sum((c - pieces.plane_points[None]) * pieces.plane_normals[None], axis=2))
    coplanar = (np.abs(np.abs(across) - 1.0) <= ON_CIRCLE) & (height <= margin)
    return coplanar | (height > r * np.sqrt(np.maximum(0.0, 1.0 - across**2)) + margin)


def _clear_by_circle(mine: _Placed, pieces: _Pieces, margin: float) -> np.ndarray:
    """Circle ``i`` against piece ``j``'s circle in its plane: apart or nested."""
    c, n, r = mine.centers[:, None, :], mine.normals[:, None, :], mine.radii[:, None]
    other = pieces.circles
    other_c, other_n, other_r = other.centers[None], other.normals[None], other.radii[None]
    same_plane = (np.abs(np.abs(np.sum(other_n * n, axis=2)) - 1.0) <= ON_CIRCLE) & (np.abs(np.sum((other_c - c) * n, axis=2)) <= margin)
    apart = np.linalg.norm(other_c - c, axis=2)
    return same_plane & ((apart > r + other_r + margin) | (apart < np.abs(r - other_r) - margin))


def _touching(mine: _Placed, pieces: _Pieces, margin: float) -> bool:
    """Whether a piece of one operand may reach an rbcad circle of another (no test of the module's text clears it)."""
    own = mine.owner[:, None] == pieces.owner[None]
    clear = own | _clear_by_box(mine, pieces, margin) | _clear_by_plane(mine, pieces, margin) | _clear_by_circle(mine, pieces, margin)
    return not bool(np.all(clear))


def untouched_on_planes(operands: list[Any], fuzzy: float = 0.0) -> bool:
    """Whether OpenCascade's own boolean of ``operands`` (``TopoDS_Shape``; every one against every other, as
    ``BOPAlgo_PaveFiller`` intersects them) is exact as it is: at least one has an rbcad circle (a B-spline edge that
    is exactly one), every face a B-spline edge bounds is a plane, and no edge, vertex or face of one operand reaches
    an rbcad circle of another (the module's tests, margin four times the largest tolerance plus ``fuzzy``).  Each
    distinct shape is described once, in its own frame, for all its placements (a pattern's discs).  ``operands``
    may hold build123d or CadQuery shapes; anything else is a :class:`~rbcad.errors.ShapeError` naming it."""
    operands = shapes_of(operands, "operands")
    seen, described, parts = IndexedMapOfShape(), [], []
    for shape in operands:
        bare = shape.Located(TopLoc_Location())
        index = seen.FindIndex(bare)
        if index == 0:
            index = seen.Add(bare)
            described.append(_described(bare))
        if described[index - 1] is None:
            return False
        parts.append(described[index - 1])
    if not any(part.rbcad for part in parts):
        return False
    matrices = np.array([placement_matrix(shape.Location().Transformation()) for shape in operands])
    turns = matrices[:, :, :3]
    if np.max(np.abs(turns @ np.transpose(turns, (0, 2, 1)) - np.eye(3))) > ON_CIRCLE:
        return False  # a placement that scales: its circles are not the described ones
    circle_owner = np.repeat(np.arange(len(parts)), [len(part.rbcad) for part in parts])
    piece_owner = np.repeat(np.arange(len(parts)), [len(part.pieces) for part in parts])
    mine = _placed_circles(circle_owner, [c for part in parts for c in part.rbcad], matrices)
    pieces = _placed_pieces([p for part in parts for p in part.pieces], piece_owner, matrices)
    return not _touching(mine, pieces, 4.0 * max(part.tolerance for part in parts) + fuzzy)


def edges_only(operands: list[Any]) -> bool:
    """Whether no operand has a face (edges, wires and vertices: a line drawn edge by edge, build123d's
    ``BuildLine``), where OpenCascade's own boolean costs a fraction of the twins' round trip."""
    operands = shapes_of(operands, "operands")
    return not any(TopExp_Explorer(shape, TopAbs_FACE).More() for shape in operands)


def kept_whole(operation: Any, operands: list[Any]) -> bool:
    """Whether OpenCascade's boolean ``operation`` (built, its history OpenCascade's) kept every rbcad circle of
    ``operands`` whole: each such edge removed, or left with one image on the same stored curve, location and range
    (its vertices may be others: merged with an operand's at an end), so that no point was computed on it."""
    operands = shapes_of(operands, "operands")
    for edge in (topods_edge(e) for shape in operands for e in placed(shape, TopAbs_EDGE)):
        location = TopLoc_Location()
        curve = BRep_Tool.Curve_s(edge, location, 0.0, 0.0)
        if not isinstance(curve, Geom_BSplineCurve) or located_circle_map(curve, location) is None or operation.IsDeleted(edge):
            continue
        images = shape_list(operation.Modified(edge))
        if len(images) > 1:
            return False
        if images and not _same_edge_geometry(edge, topods_edge(images[0]), curve, location):
            return False
    return True


def _same_edge_geometry(edge: Any, image: Any, curve: Any, location: Any) -> bool:
    placed_at = TopLoc_Location()
    return (
        BRep_Tool.Curve_s(image, placed_at, 0.0, 0.0) is curve
        and placed_at.IsEqual(location)
        and BRep_Tool.Range_s(image) == BRep_Tool.Range_s(edge)
    )
