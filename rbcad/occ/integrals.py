r"""Area and volume of shapes with trimmed B-spline faces, integrated span by span: the reference for exactness.

OpenCascade's integrators are not a reference for rational B-spline faces: ``BRepGProp`` without eps uses one
Gauss interval per face direction (docs/opencascade.md §21) and ``VolumePropertiesGK`` stops at ~8e-10 on a
torus of degree 3 (measured; its own error estimate stays at ~1e-8 whatever ``Eps`` and ``IsUseSpan``).  Here
every face integral is written as a boundary integral in the face's parameter plane (Green's theorem):

.. math::

   \iint_D g(u, v)\,du\,dv = \oint_{\partial D} G(u, v)\,dv, \qquad G(u, v) = \int_{u_0}^{u} g(s, v)\,ds,

with :math:`g = |S_u \times S_v|` for the area and :math:`g = z\,(S_u \times S_v)_z` for the volume (the divergence
theorem with the field :math:`(0, 0, z)`, which OpenCascade's ``VolumePropertiesGK`` with the plane :math:`z = 0` uses
too, so that faces left to it add up; lengths in model units, the shape's own placement applied).  The outer integral runs over
each pcurve (in the wire's direction), cut at its own knots and wherever it crosses a knot line of the surface,
and over the straight segments that close a wire where a pcurve ends short of the next within the file's tolerance
(:func:`rbcad.occ.shapes.wire_closure`: over an open boundary the integral would depend on :math:`u_0`);
the inner one is cut at the surface's :math:`u` knots.  Where a face's pcurves run past its B-spline surface's
domain (within a file's tolerance), the surface is continued there, each end span's polynomial as OpenCascade evaluates
it, in both directions: so the integrals do not depend on which direction is the inner one, nor change when knots are
inserted or the degree is raised.  Every piece is then smooth and gets
:data:`ORDER`-point Gauss–Legendre; the surface is evaluated in numpy from its homogeneous poles (vectorised,
:func:`rbcad.kernel.bspline.RationalBSpline` bases); surfaces of revolution and of linear extrusion likewise, from
their curve's points.  On planes, cylinders, cones, spheres and tori the inner integral is taken in closed form
(:class:`rbcad.occ.integrands.Elementary`: every integrand is a trigonometric polynomial of degree 2 in :math:`u`), so only the outer one
is Gauss–Legendre; so it is on a B-spline surface whose rows of poles are translates of one curve (a plane, cylinder or
extrusion made a B-spline, as every such face of ``to_nurbs``: :class:`rbcad.occ.integrands.Translational`, the inner
integral along the rows, :math:`\int x_i\,n_j` a polynomial of degree 2 in the offset).  Faces on any other surface (offset, Bézier, ...) are left to OpenCascade's adaptive integrators
face by face (``VolumePropertiesGK`` against the plane :math:`z = 0`, ``SurfaceProperties`` with eps 1e-13).
"""

from __future__ import annotations

import functools
from collections.abc import Callable, Iterator, Sequence
from typing import Any

import numpy as np
from OCP.BRep import BRep_Tool
from OCP.BRepGProp import BRepGProp
from OCP.BRepTools import BRepTools
from OCP.Geom import (
    Geom_BSplineSurface,
    Geom_ElementarySurface,
    Geom_SurfaceOfLinearExtrusion,
    Geom_SurfaceOfRevolution,
)
from OCP.gp import gp_Dir, gp_Pln, gp_Pnt
from OCP.GProp import GProp_GProps
from OCP.TopAbs import TopAbs_FACE, TopAbs_FORWARD, TopAbs_REVERSED
from OCP.TopExp import TopExp_Explorer
from OCP.TopLoc import TopLoc_Location

from rbcad._forked import run_tasks
from rbcad._threads import one_blas_thread
from rbcad.errors import OpenCascadeError
from rbcad.occ._compat import topods_face
from rbcad.occ.integrands import (
    GAUSS_NODES,
    GAUSS_WEIGHTS,
    Elementary,
    Extruded,
    Patch,
    Revolved,
    Swept,
    Translational,
    read_spline,
    translational_surface,
)
from rbcad.occ.pcurve_pieces import NumpyPcurve, pcurve_knots, smooth_pieces
from rbcad.occ.periodic import clamped_copy
from rbcad.occ.shapes import basis_surface, face_bounds, pcurves_of, wire_closure

__all__ = [
    "MOMENTS",
    "weighted_moments",
    "inner_moments",
    "face_integrals",
    "integrals",
    "FaceIntegrals",
    "face_list",
    "exact_volume",
    "exact_area",
]


_BLOCK = 256  # outer points per tensor evaluation (memory: spans * ORDER * _BLOCK * 13 doubles)


#: what each face integral holds: its area, the moments :math:`\iint x_i n_j\,dA` (row-major) and :math:`\iint n\,dA`.
MOMENTS = 13


def weighted_moments(point: np.ndarray, normal: np.ndarray, weight: np.ndarray) -> np.ndarray:
    r""":math:`\sum_n w_n\,(|N_n|, x_{n,i} N_{n,j}, N_n)` over every point ``n`` (``point``, ``normal``: (..., 3),
    ``weight``: their leading shape): the 13 integrands — the area's :math:`|S_u \times S_v|`, the moments
    :math:`x_i (S_u \times S_v)_j` (row-major) and :math:`S_u \times S_v` — weighted and summed, as (13,).

    The moments are one matrix product, :math:`M = (w \odot X)^T N`; no array of the 13 integrands per point is made."""
    x, n, w = point.reshape(-1, 3), np.broadcast_to(normal, point.shape).reshape(-1, 3), weight.reshape(-1)
    out = np.empty(MOMENTS)
    out[0] = w @ np.sqrt(np.einsum("ni,ni->n", n, n))
    out[1:10] = ((x * w[:, None]).T @ n).ravel()
    out[10:] = w @ n
    return out


def inner_moments(patch: Patch | Swept | Elementary | Translational, us: np.ndarray, vs: np.ndarray, ws: np.ndarray) -> np.ndarray:
    r""":math:`\sum_k w_k\,G(u_k, v_k)`, :math:`G(u, v) = \int_{u_0}^{u} g(s, v)\,ds`, for each of the 13 integrands of
    :func:`weighted_moments` (the outer integral's nodes :math:`(u_k, v_k)` and weights :math:`w_k`): (13,).

    Whole knot spans below :math:`u_k` share their Gauss nodes in :math:`u` across every :math:`v_k`: one tensor
    evaluation (span nodes x outer points), each node weighted by its Gauss weight times :math:`w_k` where the span
    lies below :math:`u_k`; the last, partial span is evaluated point by point.
    """
    if isinstance(patch, Elementary | Translational):
        return ws @ patch.inner(us, vs)
    knots = patch.uknots
    lo, hi = knots[:-1], knots[1:]
    spans = len(lo)
    # the span holding u_k (one ending at u_k included); past the domain, the end span, its polynomial continued
    index = np.clip(np.searchsorted(hi, us, side="left"), 0, spans - 1)
    below = np.arange(spans)[:, None] < index[None, :]  # spans wholly between u0 and u_k's span
    whole = int(np.max(np.nonzero(below.any(axis=1))[0], initial=-1)) + 1  # they are the first ones: evaluate those
    total = np.zeros(MOMENTS)
    if whole:
        half = 0.5 * (hi[:whole] - lo[:whole])
        nodes = (lo[:whole, None] + half[:, None] * (GAUSS_NODES[None, :] + 1)).ravel()
        gauss = half[:, None] * GAUSS_WEIGHTS[None, :]  # (whole, ORDER)
        point, normal = patch.grid(nodes, vs)  # (whole * ORDER, K, 3)
        weight = gauss[:, :, None] * (below[:whole] * ws[None, :])[:, None, :]  # (whole, ORDER, K)
        total += weighted_moments(point, normal, weight)
    start = lo[index]  # below u0, the partial span runs backwards: G(u_k) = -int_{u_k}^{u0} g
    point, normal = patch.partial_rows(index, start, us, vs)  # (K, ORDER, 3), normals scaled by u_k - start
    # a backward row's normals are scaled by a negative length, which the area's |S_u x S_v| would lose: the sign
    # goes into the weight instead (the moments, linear in the normal, are unchanged)
    sense = np.where(us < start, -1.0, 1.0)
    normal = normal * sense[:, None, None]
    total += weighted_moments(point, normal, (ws * sense)[:, None] * (0.5 * GAUSS_WEIGHTS)[None, :])
    return total


def _patch(face: Any, closed: bool = True) -> Patch | Swept | Elementary | Translational | None:
    """The face's surface for numpy evaluation: a B-spline surface (one whose rows are translates, a plane's or a
    cylinder's, as :class:`~rbcad.occ.integrands.Translational` where the face's wires are ``closed``), a surface of
    revolution or of linear extrusion (a trimmed one's basis); None for any other surface.

    Over a wire left open (:func:`rbcad.occ.shapes.wire_closure`) the integrals depend on the direction of the inner
    one, by about the opening times the face's width: such a face on a B-spline is integrated as a :class:`Patch`, the
    inner integral along its first parameter where that has no more pieces than the other (along the angle of a
    cylinder made a B-spline, as on the cylinder it was: as1_motor.step's face 91, its pcurves 0.013 mm apart, is
    2.2e-6 of its area smaller along the axis)."""

    location = TopLoc_Location()
    surface = basis_surface(BRep_Tool.Surface_s(face, location))
    trsf = None if location.IsIdentity() else location.Transformation()
    if isinstance(surface, Geom_BSplineSurface):
        spline = read_spline(_covering_the_face(surface, face))
        return (translational_surface(spline, trsf) if closed else None) or Patch(spline, trsf)
    bounds = tuple(float(b) for b in BRepTools.UVBounds_s(face))
    if isinstance(surface, (Geom_SurfaceOfRevolution, Geom_SurfaceOfLinearExtrusion)):
        kind = Revolved if isinstance(surface, Geom_SurfaceOfRevolution) else Extruded
        return kind(surface, bounds, trsf)  # type: ignore[arg-type]
    if isinstance(surface, Geom_ElementarySurface):
        return Elementary(surface, bounds, trsf)  # type: ignore[arg-type]
    return None


def _covering_the_face(surface: Any, face: Any) -> Any:
    """A periodic B-spline ``surface``, or where the face runs past its period (a face of period 1 over v in [0.697,
    1.080], bug24595_281390.stp), its clamped copy over the face's parameters
    (:func:`rbcad.occ.periodic.clamped_copy`): a clamped copy of the period alone put the face's v > 1 at v = 1, and its
    area 2.6 % off (162.318 for OpenCascade's 166.643 mm²)."""

    if not (surface.IsUPeriodic() or surface.IsVPeriodic()):
        return surface
    u0, u1, v0, v1 = surface.Bounds()
    a0, a1, b0, b1 = face_bounds(face)
    slack = 1e-12 * max(abs(u0), abs(u1), abs(v0), abs(v1), 1.0)
    if a0 >= u0 - slack and a1 <= u1 + slack and b0 >= v0 - slack and b1 <= v1 + slack:
        return surface
    return clamped_copy(surface, (a0, a1, b0, b1))


def _occ_face_integrals(face: Any) -> tuple[float, float]:
    """``(area, volume contribution)`` of a face on any other surface, by OpenCascade's adaptive integrators: the
    volume between the face and the plane :math:`z = 0` (the same field :math:`(0, 0, z)`, so that faces add up)."""

    plane = gp_Pln(gp_Pnt(0, 0, 0), gp_Dir(0, 0, 1))
    props, surface_props = GProp_GProps(), GProp_GProps()
    BRepGProp.VolumePropertiesGK_s(face, props, plane, 1e-13)
    BRepGProp.SurfaceProperties_s(face, surface_props, 1e-13)
    return surface_props.Mass(), props.Mass()


def _line_pieces(
    origin: np.ndarray, direction: np.ndarray, first: float, last: float, u_lines: np.ndarray, v_lines: np.ndarray
) -> list[tuple[float, float]]:
    """``[first, last]`` cut where the line :math:`P + t D` crosses ``u = u_lines[i]`` or ``v = v_lines[j]``:
    :math:`t = (c - P_k) / D_k` (:func:`smooth_pieces`' pieces without sampling)."""
    cuts = {first, last}
    for column, levels in ((0, u_lines), (1, v_lines)):
        if direction[column] != 0.0:
            with np.errstate(over="ignore"):  # a nearly parallel line crosses far away (inf), outside [first, last]
                crossings = (np.asarray(levels, dtype=float) - origin[column]) / direction[column]
            cuts |= {float(t) for t in crossings if first < t < last}
    ordered = sorted(cuts)
    return [(a, b) for a, b in zip(ordered[:-1], ordered[1:]) if b > a]


def _boundary_pieces(pcurve: NumpyPcurve, first: float, last: float, lines: tuple[np.ndarray, np.ndarray], swap: bool) -> np.ndarray:
    """The smooth pieces (P, 2) of a pcurve's range ``[first, last]`` between the patch's knot ``lines`` (u, v) and
    its own knots (:func:`smooth_pieces`; a line's crossings in closed form), in the patch's parameters (``swap``:
    the face's exchanged)."""
    if pcurve.line is not None:  # a line crosses the knot lines where it crosses them, in closed form
        origin, direction = pcurve.line
        straight = (origin[::-1], direction[::-1]) if swap else (origin, direction)
        return np.array(_line_pieces(*straight, first, last, *lines))
    in_patch = _exchanged(pcurve.values) if swap else pcurve.values
    box = pcurve.box(first, last)
    box = (box[2], box[3], box[0], box[1]) if swap and box is not None else box
    return np.array(smooth_pieces(in_patch, first, last, *lines, pcurve_knots(pcurve.pcurve, first, last), box))


def _exchanged(values: Callable[[np.ndarray], np.ndarray]) -> Callable[[np.ndarray], np.ndarray]:
    """``values`` with its two columns exchanged: a pcurve's points in a transposed patch's parameters."""
    return lambda ts: values(ts)[:, ::-1]


def _gap_points(
    gaps: list[tuple[tuple[float, float], tuple[float, float]]], lines: tuple[np.ndarray, np.ndarray], swap: bool
) -> Iterator[tuple[np.ndarray, np.ndarray]]:
    r"""The outer integral's points (N, 2) and weights :math:`w\,dv/dt` over the straight segments ``gaps`` that close
    a face's wires (:func:`rbcad.occ.shapes.wire_closure`), each cut at the patch's knot ``lines``, in the patch's
    parameters (``swap``: the face's exchanged)."""
    for end, start in gaps:
        origin, direction = np.array(end), np.array(start) - np.array(end)
        if swap:
            origin, direction = origin[::-1], direction[::-1]
        if direction[1] == 0.0:
            continue
        ts, weights = _gauss_nodes(np.array(_line_pieces(origin, direction, 0.0, 1.0, *lines)))
        yield origin + ts[:, None] * direction, weights * direction[1]


def _gauss_nodes(pieces: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Gauss–Legendre nodes and weights on each interval ``[a, b]`` of ``pieces`` (K, 2), flattened interval by
    interval: :math:`t = a + h (x + 1)`, weight :math:`h w`, :math:`h = (b - a) / 2`."""
    half = 0.5 * (pieces[:, 1] - pieces[:, 0])
    return (pieces[:, :1] + half[:, None] * (GAUSS_NODES[None, :] + 1)).ravel(), (half[:, None] * GAUSS_WEIGHTS[None, :]).ravel()


def _face_moments(
    face: Any, patch: Patch | Swept | Elementary | Translational, gaps: list[tuple[tuple[float, float], tuple[float, float]]] | None = None
) -> np.ndarray:
    """The 13 integrals of :func:`weighted_moments` over a FORWARD face (in the frame its surface is stored in); ``gaps``:
    the segments that close its wires (found when not given, :func:`rbcad.occ.shapes.wire_closure`)."""

    # the inner integral runs along the direction with fewer spans (its cost is spans x outer points): exchanging u and
    # v reflects the parameter plane, which reverses the boundary's sense, and turns the normal: the signs cancel
    if isinstance(patch, Patch) and len(patch.vknots) < len(patch.uknots):
        patch = patch.transposed()
    swap = patch.exchanged
    outer_u, outer_v, outer_w = [], [], []
    lines = (patch.uknots[1:-1], patch.vknots[1:-1])
    for edge, pcurve, first, last in pcurves_of(face):
        if pcurve is None:
            raise OpenCascadeError("a face has an edge without a pcurve; its integrals cannot be taken")
        sign = -1.0 if edge.Orientation() == TopAbs_REVERSED else 1.0
        evaluated = NumpyPcurve(pcurve)
        pieces = _boundary_pieces(evaluated, first, last, lines, swap)
        if not len(pieces):
            continue
        ts, weights = _gauss_nodes(pieces)
        points, tangents = evaluated.frames(ts)
        if swap:
            points, tangents = points[:, ::-1], tangents[:, ::-1]
        moving = tangents[:, 1] != 0.0
        outer_u.append(points[moving, 0])
        outer_v.append(points[moving, 1])
        outer_w.append(sign * weights[moving] * tangents[moving, 1])
    for points, weights in _gap_points(wire_closure(face).gaps if gaps is None else gaps, lines, swap):
        outer_u.append(points[:, 0])
        outer_v.append(points[:, 1])
        outer_w.append(weights)
    total = np.zeros(MOMENTS)
    us, vs, ws = (np.concatenate(parts) if parts else np.zeros(0) for parts in (outer_u, outer_v, outer_w))
    if not len(ws):
        return total
    block_size = len(us) if isinstance(patch, Elementary | Translational) else _BLOCK  # closed forms: no tensor to bound
    for block in range(0, len(us), block_size):
        total += inner_moments(patch, us[block : block + block_size], vs[block : block + block_size], ws[block : block + block_size])
    if swap:
        total[0] = -total[0]  # the area's integrand is |S_u x S_v|, which the exchange does not turn
    return total


class FaceIntegrals:
    r"""Area and volume contributions of the faces of shapes, each distinct face integrated once (see the module).

    A face placed several times (an assembly's instances) is integrated once, unplaced, as its area and the moments
    :math:`M_{ij} = \iint x_i n_j\,dA`, :math:`N = \iint n\,dA`; a placement :math:`x \mapsto R x + t` turns its
    volume contribution :math:`\iint z\,n_z\,dA` into :math:`r^T M r + t_z\,r \cdot N` with :math:`r` the third row of
    :math:`R`.  Faces on surfaces other than B-splines, revolutions, extrusions and the elementary ones go to
    OpenCascade's adaptive integrators, occurrence by occurrence.
    """

    def __init__(self) -> None:
        # by hash (OCP's TopoDS_Shape hashes but has no __eq__): the unplaced FORWARD faces and their integrals
        self._known: dict[int, list[tuple[Any, np.ndarray | None]]] = {}

    def _unplaced(self, face: Any) -> np.ndarray | None:
        key = _unplaced_key(face)
        known = self._known.setdefault(hash(key), [])
        for other, moments in known:
            if other.IsEqual(key):
                return moments
        found = _moments(key)
        known.append((key, found))
        return found

    def many(self, faces: Sequence[Any], also: Sequence[Callable[[], Any]] = ()) -> tuple[list[tuple[float, float]], list[Any]]:
        """``[self(face) for face in faces]`` and ``[task() for task in also]`` (whole-shape checks, taken first), the
        distinct faces not yet known integrated once each, all on several cores (:func:`rbcad._forked.run_tasks`)."""
        new: dict[int, list[Any]] = {}
        for face in faces:
            key = _unplaced_key(face)
            known, pending = self._known.get(hash(key), []), new.setdefault(hash(key), [])
            if not any(other.IsEqual(key) for other, _ in known) and not any(other.IsEqual(key) for other in pending):
                pending.append(key)
        keys = [key for pending in new.values() for key in pending]
        tasks: list[Callable[[], Any]] = [*also, *(functools.partial(_moments, key) for key in keys)]
        done = run_tasks(tasks)
        for key, found in zip(keys, done[len(also) :]):
            self._known.setdefault(hash(key), []).append((key, found))
        return [self(face) for face in faces], done[: len(also)]

    def __call__(self, face: Any) -> tuple[float, float]:
        """``(area, volume contribution)`` of one placed face."""

        moments = self._unplaced(face)
        if moments is None:
            if BRep_Tool.Surface_s(face) is None:  # a mesh (a STEP TRIANGULATED_FACE): no surface to integrate
                return 0.0, 0.0
            return _occ_face_integrals(face)
        location = face.Location()
        m, n = moments[1:10].reshape(3, 3), moments[10:]
        if location.IsIdentity():
            volume = float(m[2, 2])
        else:
            trsf = location.Transformation()
            row = np.array([trsf.Value(3, c) for c in (1, 2, 3)])
            volume = float(row @ m @ row + trsf.Value(3, 4) * (row @ n))
        orientation = -1.0 if face.Orientation() == TopAbs_REVERSED else 1.0
        return abs(float(moments[0])), orientation * volume


def _unplaced_key(face: Any) -> Any:
    """``face`` unplaced and FORWARD: what its integrals are known by."""

    return topods_face(face.Located(TopLoc_Location()).Oriented(TopAbs_FORWARD))


def _moments(key: Any) -> np.ndarray | None:
    """The area and moments of the unplaced FORWARD face ``key`` (see :class:`FaceIntegrals`); None for a surface
    integrated by OpenCascade."""
    closure = wire_closure(key)
    patch = _patch(key, closed=not closure.open)
    return None if patch is None else _face_moments(key, patch, closure.gaps)


def face_integrals(face: Any) -> tuple[float, float]:
    """``(area, volume contribution)`` of one face (see the module): B-spline, revolution and extrusion faces span by
    span in numpy, planes, cylinders, cones, spheres and tori with the inner integral in closed form, others by
    OpenCascade's adaptive integrators."""
    return FaceIntegrals()(face)


def face_list(shape: Any) -> list[Any]:
    """Every face of ``shape``, each placed occurrence, in ``TopExp_Explorer`` order (that of :func:`integrals`)."""

    faces = []
    explorer = TopExp_Explorer(shape, TopAbs_FACE)
    while explorer.More():
        faces.append(topods_face(explorer.Current()))
        explorer.Next()
    return faces


@one_blas_thread
def integrals(shape: Any) -> tuple[float, float]:
    """``(area, volume)`` of every face of ``shape`` (each placed occurrence): :func:`face_integrals` summed."""
    area = vol = 0.0
    integrate = FaceIntegrals()
    for face in face_list(shape):
        a, v = integrate(face)
        area += a
        vol += v
    return area, vol


def exact_volume(shape: Any) -> float:
    """The volume of ``shape`` (:func:`integrals`)."""
    return integrals(shape)[1]


def exact_area(shape: Any) -> float:
    """The area of ``shape`` (:func:`integrals`)."""
    return integrals(shape)[0]
