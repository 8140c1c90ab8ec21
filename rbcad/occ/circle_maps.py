r"""B-spline curves that are exactly circles, and their angle: recognised by a proof, inverted by Newton's steps.

:func:`circle_map` tells whether a rational B-spline (rbcad's circles, OpenCascade's NURBS circles, any other
exact one) is a circle or an arc of one, with its centre, normal and radius, and gives its angle :math:`\alpha(t)`
from its start and the parameter :math:`t(\alpha)` at an angle — what :mod:`rbcad.occ.twins` needs to hand a circle
to OpenCascade as a native one and take it back.
"""

from __future__ import annotations

import dataclasses
import functools
import math
from dataclasses import dataclass
from typing import Any

import numpy as np
from OCP.Geom import Geom_BSplineCurve
from OCP.gp import gp_Pnt, gp_Vec

from rbcad.occ.curves import bspline_rows

__all__ = ["CircleMap", "circle_map", "located_circle_map", "recognised_circle", "ON_CIRCLE", "xyz", "cross", "placement_matrix"]

#: Relative distance (to a circle's size, :attr:`CircleMap.size`) within which a B-spline's samples lie on its
#: circle and two circles are one: rbcad's circles evaluate on their circle to a few ulps; 64 ulps leave room for
#: the frames' rounding.
ON_CIRCLE = 64 * float(np.finfo(float).eps)

_TURN = 2.0 * math.pi


def xyz(point: Any) -> np.ndarray:
    return np.array(point.Coord())


def placement_matrix(transformation: Any) -> np.ndarray:
    r"""A ``gp_Trsf`` as the 3 x 4 matrix ``[M | b]`` of :math:`p \mapsto Mp + b`."""
    return np.array([[transformation.Value(i, j) for j in range(1, 5)] for i in range(1, 4)])


def cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """The cross product of two 3-vectors (``np.cross``'s axis handling costs ten times the product here)."""
    return np.array([a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]])


@dataclass(frozen=True)
class CircleMap:
    r"""A B-spline curve that is exactly a circle (or an arc of one) and its angle :math:`\alpha(t)`.

    ``center``, ``normal``, ``x`` in the curve's own frame; ``normal`` is the one about which the curve turns
    counter-clockwise and ``x`` points at its start :math:`C(t_0)`, so :math:`\alpha(t_0) = 0` and :math:`\alpha`
    increases to the sweep (:math:`2\pi` for a closed curve).
    """

    curve: Any
    center: np.ndarray
    normal: np.ndarray
    x: np.ndarray
    radius: float
    first: float
    last: float
    sweep: float
    table_t: np.ndarray
    table_angle: np.ndarray

    @property
    def size(self) -> float:
        """:math:`R + |c|`: the magnitude of the curve's coordinates, which their rounding is relative to."""
        return self.radius + float(np.linalg.norm(self.center))

    @functools.cached_property
    def y(self) -> np.ndarray:
        r""":math:`n \times x`, the direction at a quarter turn."""
        return cross(self.normal, self.x)

    def moved(self, curve: Any, transformation: Any) -> CircleMap | None:
        """This map for ``curve`` = this curve moved by ``transformation`` (a ``gp_Trsf``, a location's); None
        for a scaling one."""
        matrix = placement_matrix(transformation)
        return self.mapped(curve, matrix[:, :3], matrix[:, 3])

    def mapped(self, curve: Any, rotation: np.ndarray, translation: np.ndarray) -> CircleMap | None:
        r"""This map for ``curve`` = this curve mapped by :math:`p \mapsto Mp + b` (``rotation`` M orthogonal, a
        mirror allowed; ``translation`` b); None where M is not orthogonal.  A mirror turns the curve the other way
        about the mapped normal, so the normal flips."""
        if np.max(np.abs(rotation @ rotation.T - np.eye(3))) > ON_CIRCLE:
            return None
        turn = float(np.sign(np.linalg.det(rotation)))
        center = rotation @ self.center + translation
        return dataclasses.replace(self, curve=curve, center=center, normal=turn * (rotation @ self.normal), x=rotation @ self.x)

    def angle(self, t: float) -> float:
        r""":math:`\alpha(t)` in :math:`[0, \text{sweep}]`: the angle of :math:`C(t) - c` from ``x`` about ``normal``."""
        if t <= self.first:
            return 0.0
        if t >= self.last:
            return self.sweep
        return self._angle_at(t, xyz(self.curve.Value(t)) - self.center)

    def _angle_at(self, t: float, d: np.ndarray) -> float:
        r""":math:`\alpha(t)` from :math:`d = C(t) - c`, the turn chosen by the table's guess."""
        if t <= self.first:
            return 0.0
        if t >= self.last:
            return self.sweep
        guess = float(np.interp(t, self.table_t, self.table_angle))
        raw = math.atan2(float(d @ self.y), float(d @ self.x))
        return raw + _TURN * round((guess - raw) / _TURN)

    def parameter(self, angle: float) -> float:
        r"""The :math:`t` at which :math:`\alpha(t)` = ``angle`` (in :math:`[0, \text{sweep}]`): Newton's steps
        :math:`t \leftarrow t - (\alpha(t) - \text{angle})/\alpha'(t)`, :math:`\alpha' = ((C - c) \times C')\cdot n /
        |C - c|^2`, from the table's guess, until a step is below 4 ulps of the range."""
        if angle <= 0.0:
            return self.first
        if angle >= self.sweep:
            return self.last
        t = float(np.interp(angle, self.table_angle, self.table_t))
        point, tangent = gp_Pnt(), gp_Vec()
        for _ in range(20):
            self.curve.D1(t, point, tangent)
            d = xyz(point) - self.center
            rate = float(cross(d, xyz(tangent)) @ self.normal) / float(d @ d)
            step = (self._angle_at(t, d) - angle) / rate
            t = min(max(t - step, self.first), self.last)
            if abs(step) <= 4 * np.finfo(float).eps * (self.last - self.first):
                break
        return t


def _samples(curve: Any) -> np.ndarray:
    """Parameters of ``curve`` (a B-spline of degree p): 2p + 1 in each knot span, ends included."""
    degree = curve.Degree()
    knots = [curve.Knot(i) for i in range(1, curve.NbKnots() + 1)]
    spans = [np.linspace(a, b, 2 * degree + 1, endpoint=False) for a, b in zip(knots[:-1], knots[1:]) if b > a]
    return np.concatenate([*spans, [knots[-1]]])


def _circumcenter(a: np.ndarray, b: np.ndarray, c: np.ndarray) -> np.ndarray:
    u, v = b - a, c - a
    w = cross(u, v)
    return a + (cross(w, u) * (v @ v) + cross(v, w) * (u @ u)) / (2.0 * (w @ w))


def circle_map(curve: Any) -> CircleMap | None:
    """:func:`recognised_circle`, remembered for each B-spline's degree, knots, weights and poles (a chain of
    operations meets the same curves again and again; the key costs a sixth of the recognition), for its moved and
    mirrored copies (a pattern's holes: :func:`_congruent_map`), and for the curve object itself (:func:`_met`)."""
    met = _met(curve)
    return None if met is None else met[1]


def located_circle_map(curve: Any, location: Any) -> CircleMap | None:
    """:func:`circle_map` of ``curve`` (an edge's stored curve) as ``location`` (a ``TopLoc_Location``) places it:
    recognised where it is stored (once for all the placements of a pattern), then moved (once for each placement of
    each curve of that degree, knots, weights and poles: the map's curve may be another of them, moved)."""
    met = _met(curve)
    if met is None or met[1] is None or location.IsIdentity():
        return None if met is None else met[1]
    known = met[0]
    transformation = location.Transformation()
    matrix = placement_matrix(transformation)
    key = (id(known), matrix.tobytes())
    if key not in _PLACED:
        if len(_PLACED) >= _CIRCLES_SIZE:
            _PLACED.clear()
        _PLACED[key] = (known, known.mapped(known.curve.Transformed(transformation), matrix[:, :3], matrix[:, 3]))
    return _PLACED[key][1]


def _known(curve: Any) -> CircleMap | None:
    """The remembered map of a curve of ``curve``'s degree, knots, weights and poles (its own curve another such
    curve), recognised if none is."""
    degree, rows, knots, periodic = bspline_rows(curve)
    key = (degree, periodic, rows.tobytes(), knots.tobytes())
    if key not in _CIRCLES:
        if len(_CIRCLES) >= _CIRCLES_SIZE:
            _forget()
        shape_key = (degree, periodic, knots.tobytes(), *_shape_of(rows))
        found = _congruent_map(_CONGRUENT.get(shape_key), curve, rows) or recognised_circle(curve)
        _CIRCLES[key] = found
        if found is not None:
            _CONGRUENT.setdefault(shape_key, (found, rows))
    return _CIRCLES[key]


def _met(curve: Any) -> tuple[CircleMap, CircleMap] | tuple[None, None] | None:
    """``(known, own)`` for a B-spline ``curve`` — :func:`_known`'s map and that map for ``curve`` itself — or None
    for any other curve; remembered for the curve object: OCP hands back one Python object for one OpenCascade curve
    while that object lives, and the memo keeps it alive, so its ``id`` names that curve alone.  A hit is checked
    against the curve's :func:`_fingerprint` (OpenCascade's algorithms and the libraries copy a curve before they
    change it; one changed in place pole by pole past its second is what the fingerprint would miss)."""
    if not isinstance(curve, Geom_BSplineCurve):
        return None
    fingerprint = _fingerprint(curve)
    met = _MET.get(id(curve))
    if met is not None and met[1] == fingerprint:
        return met[2]
    known = _known(curve)
    found: tuple[CircleMap, CircleMap] | tuple[None, None] = (
        (None, None) if known is None else (known, dataclasses.replace(known, curve=curve))
    )
    if len(_MET) >= _CIRCLES_SIZE:
        _forget()
    _MET[id(curve)] = (curve, fingerprint, found)
    return found


_CIRCLES: dict[tuple[Any, ...], CircleMap | None] = {}
_CONGRUENT: dict[tuple[Any, ...], tuple[CircleMap, np.ndarray]] = {}
_MET: dict[int, tuple[Any, tuple[Any, ...], tuple[CircleMap, CircleMap] | tuple[None, None]]] = {}
_PLACED: dict[tuple[int, bytes], tuple[CircleMap, CircleMap | None]] = {}
_CIRCLES_SIZE = 4096


def _fingerprint(curve: Any) -> tuple[Any, ...]:
    """What changes when a curve is moved, reversed or re-weighted in place, or knots are inserted into it: its poles'
    count, its first two poles and weights, its range."""
    return (
        curve.NbPoles(),
        curve.Pole(1).Coord(),
        curve.Pole(2).Coord(),
        curve.Weight(1),
        curve.Weight(2),
        curve.FirstParameter(),
        curve.LastParameter(),
    )


def _forget() -> None:
    for memo in (_CIRCLES, _CONGRUENT, _MET, _PLACED):
        memo.clear()


def _shape_of(rows: np.ndarray) -> tuple[bytes, bytes]:
    """What a B-spline's moved and mirrored copies share: its weights, and the Gram matrix of its poles relative to
    the first, rounded to 12 significant digits (a copy that rounds apart is merely recognised again)."""
    points = rows[:, :3] / rows[:, 3:4]
    relative = points - points[0]
    gram = relative @ relative.T
    scale = float(np.max(np.abs(gram))) or 1.0
    return rows[:, 3].tobytes(), np.round(gram / scale, 12).tobytes()


def _congruent_map(known: tuple[CircleMap, np.ndarray] | None, curve: Any, rows: np.ndarray) -> CircleMap | None:
    r"""``curve``'s map from a recognised curve of the same shape (``known``: its map and rows), or None.

    The orthogonal :math:`M` that best maps the known poles onto ``curve``'s (relative to the first; Procrustes:
    :math:`M = VU^T` from the SVD :math:`A^T B = U S V^T`, a mirror allowed) is accepted where every pole of ``curve``
    lies within 64 ulps of its size of the mapped known pole: with the same weights and knots the curve then lies that
    close to the mapped circle (a B-spline with positive weights stays in the hull of its poles' differences), which
    is the recognition's own tolerance."""
    if known is None:
        return None
    circle, known_rows = known
    old = known_rows[:, :3] / known_rows[:, 3:4]
    new = rows[:, :3] / rows[:, 3:4]
    a, b = old - old[0], new - new[0]
    u, _, vt = np.linalg.svd(a.T @ b)
    rotation = vt.T @ u.T
    size = circle.size + float(np.linalg.norm(new[0]))
    if np.max(np.abs(a @ rotation.T - b)) > ON_CIRCLE * size:
        return None
    return circle.mapped(curve, rotation, new[0] - rotation @ old[0])


def recognised_circle(curve: Any) -> CircleMap | None:
    r"""``curve``'s :class:`CircleMap` if it is a B-spline that is exactly a circle or an arc of one, else None.

    Exactly: :math:`w(t)^2(|C(t) - c|^2 - R^2)` and :math:`w(t)\,(C(t) - c)\cdot n` are polynomials of degree
    :math:`2p` and :math:`p` on each knot span, so they vanish identically if they vanish at :math:`2p + 1` points of
    each span — which is checked, to 64 ulps of :math:`R + |c|` (the coordinates' rounding)."""
    if not isinstance(curve, Geom_BSplineCurve):
        return None
    ts = _samples(curve)
    points = np.array([curve.Value(t).Coord() for t in ts.tolist()])
    center = _circumcenter(points[0], points[len(ts) // 3], points[(2 * len(ts)) // 3])
    offsets = points - center
    distances = np.linalg.norm(offsets, axis=1)
    radius = float(distances[0])
    size = radius + float(np.linalg.norm(center))  # the coordinates' magnitude: what rounding is relative to
    if not np.all(np.isfinite(center)) or radius <= 0.0 or np.max(np.abs(distances - radius)) > ON_CIRCLE * size:
        return None
    crossings = np.cross(offsets[0], offsets)
    normal = crossings[int(np.argmax(np.einsum("ij,ij->i", crossings, crossings)))]
    normal /= np.linalg.norm(normal) * math.copysign(1.0, float(crossings[1] @ normal))
    if np.max(np.abs(offsets @ normal)) > ON_CIRCLE * size:
        return None
    x = offsets[0] / radius
    raw = np.arctan2(offsets @ cross(normal, x), offsets @ x)
    angles = np.unwrap(raw)
    closed = bool(np.linalg.norm(points[-1] - points[0]) <= ON_CIRCLE * size)
    if closed:
        angles[-1] = _TURN
    if np.any(np.diff(angles) <= 0.0) or angles[-1] > _TURN * (1 + ON_CIRCLE):
        return None
    first, last = curve.FirstParameter(), curve.LastParameter()
    return CircleMap(curve, center, normal, x, radius, first, last, float(angles[-1]), ts, angles)
