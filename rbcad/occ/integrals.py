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
each pcurve (in the wire's direction), cut at its own knots and wherever it crosses a knot line of the surface;
the inner one is cut at the surface's :math:`u` knots.  Every piece is then smooth and gets
:data:`ORDER`-point Gauss–Legendre; the surface is evaluated in numpy from its homogeneous poles (vectorised,
:func:`rbcad.kernel.bspline.RationalBSpline` bases).  Faces on other surfaces (planes, cylinders, ...) are left to
OpenCascade's adaptive integrators face by face (``VolumePropertiesGK`` against the plane :math:`z = 0`,
``SurfaceProperties`` with eps 1e-13), exact to ~1e-15 on them (measured).
"""

from __future__ import annotations

from collections.abc import Callable, Iterable
from typing import Any

import numpy as np

from rbcad.errors import OpenCascadeError
from rbcad.occ._compat import topods_edge, topods_face

__all__ = ["integrals", "exact_volume", "exact_area", "smooth_pieces", "pcurve_knots", "ORDER"]

#: Gauss–Legendre points per smooth piece, in each direction.
ORDER = 24
_NODES, _WEIGHTS = np.polynomial.legendre.leggauss(ORDER)
_CROSSING_SAMPLES = 64
_BLOCK = 2048  # outer points per tensor evaluation (memory: spans * ORDER * _BLOCK * 4 doubles)


def _local_bases(degree: int, flat: np.ndarray, x: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    """The ``degree + 1`` B-spline basis functions that are not zero at each ``x`` (clamped knots ``flat``), their
    first derivatives, and the index of the first of them: (len(x), p + 1), (len(x), p + 1), (len(x),)
    (Cox–de Boor, the NURBS Book A2.2/A2.3, vectorised over ``x``)."""
    n = len(flat) - degree - 1
    x = np.clip(np.asarray(x, dtype=float), flat[degree], flat[n])
    span = np.clip(np.searchsorted(flat, x, side="right") - 1, degree, n - 1)  # flat[span] <= x < flat[span + 1]
    p = degree
    values = np.zeros((len(x), p + 1))
    values[:, 0] = 1.0
    left = np.zeros((len(x), p + 1))
    right = np.zeros((len(x), p + 1))
    lower = None
    for j in range(1, p + 1):
        left[:, j] = x - flat[span + 1 - j]
        right[:, j] = flat[span + j] - x
        saved = np.zeros(len(x))
        if j == p:
            lower = values[:, :p].copy()  # the degree p - 1 functions, for the derivatives
        for r in range(j):
            denominator = right[:, r + 1] + left[:, j - r]
            temp = np.divide(values[:, r], denominator, out=np.zeros(len(x)), where=denominator != 0)
            values[:, r] = saved + right[:, r + 1] * temp
            saved = left[:, j - r] * temp
        values[:, j] = saved
    derivative = np.zeros((len(x), p + 1))
    if p > 0 and lower is not None:  # N'_{i,p} = p (N_{i,p-1}/(u_{i+p}-u_i) - N_{i+1,p-1}/(u_{i+p+1}-u_{i+1}))
        for r in range(p + 1):
            i = span - p + r
            if r > 0:
                d = flat[i + p] - flat[i]
                derivative[:, r] += np.divide(p * lower[:, r - 1], d, out=np.zeros(len(x)), where=d != 0)
            if r < p:
                d = flat[i + p + 1] - flat[i + 1]
                derivative[:, r] -= np.divide(p * lower[:, r], d, out=np.zeros(len(x)), where=d != 0)
    return values, derivative, span - p


def _dense(local: tuple[np.ndarray, np.ndarray, np.ndarray], n: int) -> tuple[np.ndarray, np.ndarray]:
    """The local bases of :func:`_local_bases` as dense (len(x), n) matrices."""
    values, derivative, first = local
    rows = np.arange(len(first))[:, None]
    columns = first[:, None] + np.arange(values.shape[1])[None, :]
    basis, slope = np.zeros((len(first), n)), np.zeros((len(first), n))
    basis[rows, columns] = values
    slope[rows, columns] = derivative
    return basis, slope


class _Patch:
    """A ``Geom_BSplineSurface`` as homogeneous poles and flat knots, evaluated in numpy (placed by ``trsf``).

    Read through :func:`rbcad.occ.surfaces.bspline_surface`: a periodic surface's poles and knots (one period, its
    own flat-knot convention) are not a clamped spline's, so it is read as OpenCascade's clamped copy of itself
    (an rbcad NURBS cylinder read back from STEP is periodic in v: read directly, every basis function was zero there
    and the span-by-span volume NaN; ``tests/test_patches.py``)."""

    def __init__(self, surface: Any, trsf: Any) -> None:
        from rbcad.occ.surfaces import bspline_surface

        spline = bspline_surface(surface)  # a periodic direction clamped: its poles and knots as a clamped spline's
        self.net = np.asarray(spline.homogeneous)
        self.pu, self.pv = spline.degrees
        self.uflat, self.vflat = (np.asarray(k) for k in spline.knots)
        # the distinct knots of the domain [U_p, U_N] only: a clamped copy of a periodic surface can keep knots outside
        # it (measured: -1/3 and 4/3 .. 2 around [0, 1] at degree 8), whose Gauss nodes would be evaluated for nothing
        self.uknots = np.unique(self.uflat[self.pu : len(self.uflat) - self.pu])
        self.vknots = np.unique(self.vflat[self.pv : len(self.vflat) - self.pv])
        if trsf is None:
            self.rotation, self.translation = np.eye(3), np.zeros(3)
        else:
            self.rotation = np.array([[trsf.Value(r, c) for c in (1, 2, 3)] for r in (1, 2, 3)])
            self.translation = np.array([trsf.Value(r, 4) for r in (1, 2, 3)])

    def _placed(self, a: np.ndarray, au: np.ndarray, av: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        w = a[..., 3:4]
        point = a[..., :3] / w
        su = (au[..., :3] - point * au[..., 3:4]) / w
        sv = (av[..., :3] - point * av[..., 3:4]) / w
        normal = np.cross(su, sv) @ self.rotation.T * np.linalg.det(self.rotation)
        return point @ self.rotation.T + self.translation, normal

    def grid(self, u: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Points and normals on the tensor grid ``u x v``: arrays (len(u), len(v), 3)."""
        bu, du = _dense(_local_bases(self.pu, self.uflat, u), self.net.shape[0])
        bv, dv = _dense(_local_bases(self.pv, self.vflat, v), self.net.shape[1])
        along_v = np.tensordot(self.net, bv, axes=([1], [1]))  # (a, 4, K)
        along_dv = np.tensordot(self.net, dv, axes=([1], [1]))
        a = np.tensordot(bu, along_v, axes=([1], [0])).transpose(0, 2, 1)  # (M, K, 4)
        au = np.tensordot(du, along_v, axes=([1], [0])).transpose(0, 2, 1)
        av = np.tensordot(bu, along_dv, axes=([1], [0])).transpose(0, 2, 1)
        return self._placed(a, au, av)

    def frame(self, u: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Points and normals :math:`S_u \\times S_v` (placed) at the parameter pairs ``(u, v)``: only the
        :math:`(p_u + 1)(p_v + 1)` poles that matter at each pair are gathered."""
        bu, du, iu = _local_bases(self.pu, self.uflat, u)
        bv, dv, iv = _local_bases(self.pv, self.vflat, v)
        rows = iu[:, None, None] + np.arange(self.pu + 1)[None, :, None]
        columns = iv[:, None, None] + np.arange(self.pv + 1)[None, None, :]
        local = self.net[rows, columns]  # (P, pu + 1, pv + 1, 4)
        along_v = np.einsum("pb,pabk->pak", bv, local)
        along_dv = np.einsum("pb,pabk->pak", dv, local)
        a = np.einsum("pa,pak->pk", bu, along_v)
        au = np.einsum("pa,pak->pk", du, along_v)
        av = np.einsum("pa,pak->pk", bu, along_dv)
        return self._placed(a, au, av)


def pcurve_knots(pcurve: Any, first: float, last: float, continuity: int | None = None) -> list[float]:
    """The knots of a B-spline pcurve (a trimmed one's basis) strictly inside ``(first, last)``; with ``continuity``,
    only those where the pcurve is at most that smooth (C^k, k = degree - multiplicity)."""
    from OCP.Geom2d import Geom2d_BSplineCurve, Geom2d_TrimmedCurve

    basis = pcurve
    while isinstance(basis, Geom2d_TrimmedCurve):
        basis = basis.BasisCurve()
    if not isinstance(basis, Geom2d_BSplineCurve):
        return []
    degree = basis.Degree()
    return [
        basis.Knot(i)
        for i in range(1, basis.NbKnots() + 1)
        if first < basis.Knot(i) < last and (continuity is None or degree - basis.Multiplicity(i) <= continuity)
    ]


def _integrands(point: np.ndarray, normal: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """:math:`|S_u \\times S_v|` and :math:`z (S_u \\times S_v)_z` (last axis: coordinates)."""
    return np.linalg.norm(normal, axis=-1), point[..., 2] * normal[..., 2]


def _inner(patch: _Patch, us: np.ndarray, vs: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    r""":math:`G(u_k, v_k) = \int_{u_0}^{u_k} g(s, v_k)\,ds` for the area and the volume integrands.

    Whole knot spans below :math:`u_k` share their Gauss nodes in :math:`u` across every :math:`v_k`: one tensor
    evaluation (span nodes x outer points); the last, partial span is evaluated point by point.
    """
    knots = patch.uknots
    lo, hi = knots[:-1], knots[1:]
    half = 0.5 * (hi - lo)
    nodes = (lo[:, None] + half[:, None] * (_NODES[None, :] + 1)).ravel()
    weights = (half[:, None] * _WEIGHTS[None, :]).ravel()
    point, normal = patch.grid(nodes, vs)  # (spans * ORDER, K, 3)
    g_area, g_volume = _integrands(point, normal)
    spans = len(lo)
    full_area = (weights[:, None] * g_area).reshape(spans, ORDER, -1).sum(axis=1)  # (spans, K)
    full_volume = (weights[:, None] * g_volume).reshape(spans, ORDER, -1).sum(axis=1)
    below = hi[:, None] < us[None, :]  # spans wholly between u0 and u_k (one ending at u_k is the partial one)
    area = np.sum(np.where(below, full_area, 0.0), axis=0)
    vol = np.sum(np.where(below, full_volume, 0.0), axis=0)
    index = np.clip(np.searchsorted(hi, us, side="left"), 0, spans - 1)  # the span holding u_k
    start = np.minimum(lo[index], us)
    part = 0.5 * (us - start)
    su = start[:, None] + part[:, None] * (_NODES[None, :] + 1)  # (K, ORDER)
    sv = np.repeat(vs[:, None], ORDER, axis=1)
    point, normal = patch.frame(su.ravel(), sv.ravel())
    p_area, p_volume = _integrands(point, normal)
    area += np.sum((part[:, None] * _WEIGHTS[None, :]) * p_area.reshape(-1, ORDER), axis=1)
    vol += np.sum((part[:, None] * _WEIGHTS[None, :]) * p_volume.reshape(-1, ORDER), axis=1)
    return area, vol


def smooth_pieces(
    values: Callable[[np.ndarray], np.ndarray], first: float, last: float, u_lines: Any, v_lines: Any, knots: Iterable[float] = ()
) -> list[tuple[float, float]]:
    """``[first, last]`` cut at ``knots`` and wherever the parameter curve ``values(ts) = (N, 2)`` array of ``(u, v)``
    crosses one of the lines ``u = u_lines[i]`` or ``v = v_lines[j]`` (the knot lines of a surface): pieces on which a
    function of it is smooth.

    Crossings are found on 64 samples and refined to the last bit, all crossings at once: each bracket cut in 16
    parts per call of ``values``, 14 calls; a sample on a line is a cut.
    """
    cuts = {first, last} | {float(k) for k in knots if first < k < last}
    ts = np.linspace(first, last, _CROSSING_SAMPLES + 1)
    uv = np.asarray(values(ts), dtype=float).reshape(len(ts), 2)
    lo_list, hi_list, columns, levels, sides = [], [], [], [], []
    for column, lines in ((0, np.asarray(u_lines, dtype=float)), (1, np.asarray(v_lines, dtype=float))):
        for line in lines:
            side = np.sign(uv[:, column] - line)
            cuts |= {float(t) for t in ts[1:-1][side[1:-1] == 0]}  # a sample right on the line
            for k in np.nonzero(side[:-1] * side[1:] < 0)[0]:
                lo_list.append(ts[k])
                hi_list.append(ts[k + 1])
                columns.append(column)
                levels.append(line)
                sides.append(side[k])
    if lo_list:
        # every bracket cut in 16 at once, 14 times (16**14 > 2**53: to the last bit), in one call of values each
        lo, hi = np.array(lo_list), np.array(hi_list)
        column_index, level, start_side = np.array(columns), np.array(levels), np.array(sides)
        fractions = np.linspace(0.0, 1.0, 17)[1:-1]
        for _ in range(14):
            inner = lo[:, None] + (hi - lo)[:, None] * fractions[None, :]  # (crossings, 15)
            at = np.asarray(values(inner.ravel()), dtype=float).reshape(len(lo), len(fractions), 2)
            chosen = np.take_along_axis(at, column_index[:, None, None].repeat(len(fractions), axis=1), axis=2)[..., 0]
            same = np.sign(chosen - level[:, None]) == start_side[:, None]  # still on the start's side
            count = np.sum(np.cumprod(same, axis=1), axis=1)  # how many of the 15 lie before the crossing
            padded = np.concatenate([lo[:, None], inner, hi[:, None]], axis=1)
            rows = np.arange(len(lo))
            lo, hi = padded[rows, count], padded[rows, count + 1]
        cuts |= {float(t) for t in 0.5 * (lo + hi)}
    ordered = sorted(cuts)
    return [(a, b) for a, b in zip(ordered[:-1], ordered[1:]) if b > a]


def pcurve_values(pcurve: Any) -> Callable[[np.ndarray], np.ndarray]:
    r"""``ts -> (N, 2)`` array of a ``Geom2d_Curve``'s points :math:`(u(t), v(t))` (for :func:`smooth_pieces`, and the
    pcurve fits of :mod:`rbcad.occ.nurbs`).

    A clamped B-spline (the pcurves of STEP files and of rbcad's conversions) is evaluated in numpy from its
    homogeneous poles, :math:`\sum_i N_{i,p}(t) w_i P_i / \sum_i N_{i,p}(t) w_i` (NURBS Book A4.1, vectorised over
    ``ts``), a line as :math:`P + t D`; other curves, a periodic B-spline, and parameters beyond a B-spline's
    domain (where OpenCascade extends its end spans) point by point with ``Value``."""
    from OCP.Geom2d import Geom2d_BSplineCurve, Geom2d_Line, Geom2d_TrimmedCurve

    from rbcad._hazmat.bspline import evaluate
    from rbcad.occ.curves import bspline_rows

    def one_by_one(ts: np.ndarray) -> np.ndarray:
        return np.array([pcurve.Value(float(t)).Coord() for t in np.atleast_1d(ts)], dtype=float).reshape(-1, 2)

    basis = pcurve
    while isinstance(basis, Geom2d_TrimmedCurve):
        basis = basis.BasisCurve()
    if isinstance(basis, Geom2d_Line):
        line = basis.Lin2d()
        origin, direction = np.array(line.Location().Coord()), np.array(line.Direction().Coord())
        return lambda ts: origin[None, :] + np.atleast_1d(np.asarray(ts, dtype=float))[:, None] * direction[None, :]
    if not isinstance(basis, Geom2d_BSplineCurve) or basis.IsPeriodic():
        return one_by_one
    degree, rows, flat, _ = bspline_rows(basis)
    low, high = float(flat[degree]), float(flat[len(rows)])

    def values(ts: np.ndarray) -> np.ndarray:
        t = np.atleast_1d(np.asarray(ts, dtype=float))
        if t.size and (t.min() < low or t.max() > high):
            return one_by_one(t)
        h = evaluate(degree, flat, rows, t)
        return h[:, :2] / h[:, 2:3]

    return values


def _face_integrals(face: Any) -> tuple[float, float]:
    """``(area, volume contribution)`` of a face on a B-spline surface (see the module)."""
    from OCP.BRep import BRep_Tool
    from OCP.gp import gp_Pnt2d, gp_Vec2d
    from OCP.TopAbs import TopAbs_EDGE, TopAbs_FORWARD, TopAbs_REVERSED
    from OCP.TopExp import TopExp_Explorer
    from OCP.TopLoc import TopLoc_Location

    location = TopLoc_Location()
    surface = BRep_Tool.Surface_s(face, location)
    patch = _Patch(surface, None if location.IsIdentity() else location.Transformation())
    u0 = float(patch.uknots[0])
    forward = topods_face(face.Oriented(TopAbs_FORWARD))
    outer_u, outer_v, outer_w = [], [], []
    explorer = TopExp_Explorer(forward, TopAbs_EDGE)
    while explorer.More():
        edge = topods_edge(explorer.Current())
        explorer.Next()
        pcurve = BRep_Tool.CurveOnSurface_s(edge, forward, 0.0, 0.0)
        if pcurve is None:
            raise OpenCascadeError("a face has an edge without a pcurve; its integrals cannot be taken")
        first, last = BRep_Tool.Range_s(edge, forward)
        sign = -1.0 if edge.Orientation() == TopAbs_REVERSED else 1.0

        pieces = smooth_pieces(
            pcurve_values(pcurve), first, last, patch.uknots[1:-1], patch.vknots[1:-1], pcurve_knots(pcurve, first, last)
        )
        for a, b in pieces:
            half = 0.5 * (b - a)
            for t, weight in zip(a + half * (_NODES + 1), half * _WEIGHTS):
                point, tangent = gp_Pnt2d(), gp_Vec2d()
                pcurve.D1(float(t), point, tangent)
                if tangent.Y() != 0.0:
                    outer_u.append(point.X())
                    outer_v.append(point.Y())
                    outer_w.append(sign * weight * tangent.Y())
    if not outer_w:
        return 0.0, 0.0
    us, vs, ws = np.array(outer_u), np.array(outer_v), np.array(outer_w)
    us = np.clip(us, u0, float(patch.uknots[-1]))
    area, vol = 0.0, 0.0
    for block in range(0, len(us), _BLOCK):
        block_area, block_volume = _inner(patch, us[block : block + _BLOCK], vs[block : block + _BLOCK])
        area += float(ws[block : block + _BLOCK] @ block_area)
        vol += float(ws[block : block + _BLOCK] @ block_volume)
    orientation = -1.0 if face.Orientation() == TopAbs_REVERSED else 1.0
    return abs(area), orientation * vol


def integrals(shape: Any) -> tuple[float, float]:
    """``(area, volume)`` of every face of ``shape`` (each placed occurrence), B-spline faces span by span."""
    from OCP.BRep import BRep_Tool
    from OCP.BRepGProp import BRepGProp
    from OCP.Geom import Geom_BSplineSurface
    from OCP.gp import gp_Dir, gp_Pln, gp_Pnt
    from OCP.GProp import GProp_GProps
    from OCP.TopAbs import TopAbs_FACE
    from OCP.TopExp import TopExp_Explorer

    plane = gp_Pln(gp_Pnt(0, 0, 0), gp_Dir(0, 0, 1))
    area = vol = 0.0
    explorer = TopExp_Explorer(shape, TopAbs_FACE)
    while explorer.More():
        face = topods_face(explorer.Current())
        explorer.Next()
        if isinstance(BRep_Tool.Surface_s(face), Geom_BSplineSurface):
            a, v = _face_integrals(face)
        else:  # the volume between the face and the plane z = 0: the same field (0, 0, z) as above, so faces add up
            props, surface_props = GProp_GProps(), GProp_GProps()
            BRepGProp.VolumePropertiesGK_s(face, props, plane, 1e-13)
            BRepGProp.SurfaceProperties_s(face, surface_props, 1e-13)
            a, v = surface_props.Mass(), props.Mass()
        area += a
        vol += v
    return area, vol


def exact_volume(shape: Any) -> float:
    """The volume of ``shape`` (:func:`integrals`)."""
    return integrals(shape)[1]


def exact_area(shape: Any) -> float:
    """The area of ``shape`` (:func:`integrals`)."""
    return integrals(shape)[0]
