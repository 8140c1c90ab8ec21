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
:func:`rbcad.kernel.bspline.RationalBSpline` bases); surfaces of revolution and of linear extrusion likewise, from
their curve's points.  On planes, cylinders, cones, spheres and tori the inner integral is taken in closed form
(:class:`_Elementary`: every integrand is a trigonometric polynomial of degree 2 in :math:`u`), so only the outer one
is Gauss–Legendre.  Faces on any other surface (offset, Bézier, ...) are left to OpenCascade's adaptive integrators
face by face (``VolumePropertiesGK`` against the plane :math:`z = 0`, ``SurfaceProperties`` with eps 1e-13).
"""

from __future__ import annotations

import copy
import functools
import math
from collections.abc import Callable, Iterable, Sequence
from typing import Any

import numpy as np

from rbcad._forked import run_tasks
from rbcad._threads import one_blas_thread
from rbcad.errors import OpenCascadeError
from rbcad.occ._compat import topods_face
from rbcad.occ.shapes import pcurves_of

__all__ = [
    "integrals",
    "local_bases",
    "face_integrals",
    "FaceIntegrals",
    "face_list",
    "exact_volume",
    "exact_area",
    "smooth_pieces",
    "pcurve_knots",
    "pcurve_frames",
    "ORDER",
]

#: Gauss–Legendre points per smooth piece, in each direction (24 and 32 agree to 1 ulp on the samples; 16 is 1e-11 off
#: as1-oc-214.stp's own B-spline cylinders, whose spans are half turns).
ORDER = 24
_NODES, _WEIGHTS = np.polynomial.legendre.leggauss(ORDER)
_UNIT_NODES = 0.5 * (_NODES + 1.0)  # the Gauss nodes on [0, 1]
_CROSSING_SAMPLES = 64
_BLOCK = 256  # outer points per tensor evaluation (memory: spans * ORDER * _BLOCK * 13 doubles)


def local_bases(degree: int, flat: np.ndarray, x: np.ndarray, span: np.ndarray | None = None) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    r"""The ``degree + 1`` B-spline basis functions that are not zero at each ``x`` (clamped knots ``flat``), their
    first derivatives, and the index of the first of them: (len(x), p + 1), (len(x), p + 1), (len(x),).

    Values by :func:`rbcad._hazmat.bspline.basis_functions_and_lower` (the NURBS Book A2.2, vectorised); derivatives
    from the degree :math:`p - 1` functions of the same recursion, :math:`N'_{i,p} = p\,(N_{i,p-1}/(u_{i+p}-u_i) - N_{i+1,p-1}/(u_{i+p+1}-u_{i+1}))`
    (a zero-length interval's term is zero).  ``span`` (the knot span of each ``x``, found when not given) evaluates a
    span's polynomial piece up to its ends."""
    from rbcad._hazmat.bspline import basis_functions_and_lower

    p = degree
    n = len(flat) - p - 1
    x = np.clip(np.asarray(x, dtype=float), flat[p], flat[n])
    if span is None:
        span = np.clip(np.searchsorted(flat, x, side="right") - 1, p, n - 1)  # flat[span] <= x < flat[span + 1]
    values, below = basis_functions_and_lower(p, flat, span, x)
    if p == 0:
        return values, np.zeros_like(values), span
    lower = np.zeros((len(x), p + 2))
    lower[:, 1 : p + 1] = below  # N_{s-p+1 .. s, p-1}, padded by zeros
    first = span[:, None] - p + np.arange(p + 1)[None, :]
    left_width = flat[first + p] - flat[first]
    right_width = flat[first + p + 1] - flat[first + 1]
    zeros = np.zeros_like(values)
    derivative = p * (
        np.divide(lower[:, :-1], left_width, out=zeros.copy(), where=left_width != 0)
        - np.divide(lower[:, 1:], right_width, out=zeros.copy(), where=right_width != 0)
    )
    return values, derivative, span - p


def _dense(local: tuple[np.ndarray, np.ndarray, np.ndarray], n: int) -> tuple[np.ndarray, np.ndarray]:
    """The local bases of :func:`local_bases` as dense (len(x), n) matrices."""
    values, derivative, first = local
    rows = np.arange(len(first))[:, None]
    columns = first[:, None] + np.arange(values.shape[1])[None, :]
    basis, slope = np.zeros((len(first), n)), np.zeros((len(first), n))
    basis[rows, columns] = values
    slope[rows, columns] = derivative
    return basis, slope


def _cross(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """:math:`a \\times b` along the last axis (of length 3), component by component (``np.cross`` moves axes)."""
    out = np.empty(np.broadcast_shapes(a.shape, b.shape))
    np.subtract(a[..., 1] * b[..., 2], a[..., 2] * b[..., 1], out=out[..., 0])
    np.subtract(a[..., 2] * b[..., 0], a[..., 0] * b[..., 2], out=out[..., 1])
    np.subtract(a[..., 0] * b[..., 1], a[..., 1] * b[..., 0], out=out[..., 2])
    return out


def _placement(trsf: Any) -> tuple[np.ndarray, np.ndarray]:
    """The rotation matrix and translation of a ``gp_Trsf`` (None: the identity)."""
    if trsf is None:
        return np.eye(3), np.zeros(3)
    return np.array([[trsf.Value(r, c) for c in (1, 2, 3)] for r in (1, 2, 3)]), np.array([trsf.Value(r, 4) for r in (1, 2, 3)])


def _curve_points(curve: Any, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Points and first derivatives of a ``Geom_Curve`` at ``t`` (K,): (K, 3) arrays, one ``D1`` call each."""
    from OCP.gp import gp_Pnt, gp_Vec

    points, tangents = np.empty((len(t), 3)), np.empty((len(t), 3))
    point, tangent = gp_Pnt(), gp_Vec()
    for k, value in enumerate(t):
        curve.D1(float(value), point, tangent)
        points[k], tangents[k] = point.Coord(), tangent.Coord()
    return points, tangents


class _Patch:
    """A ``Geom_BSplineSurface`` as homogeneous poles and flat knots, evaluated in numpy (placed by ``trsf``).

    Read through :func:`rbcad.occ.surfaces.bspline_surface`: a periodic surface's poles and knots (one period, its
    own flat-knot convention) are not a clamped spline's, so it is read as OpenCascade's clamped copy of itself
    (an rbcad NURBS cylinder read back from STEP is periodic in v: read directly, every basis function was zero there
    and the span-by-span volume NaN; ``tests/test_patches.py``)."""

    exchanged = False  # its parameters are the face's (u, v) exchanged (see :meth:`transposed`)

    def __init__(self, surface: Any, trsf: Any) -> None:
        from rbcad.occ.surfaces import bspline_surface

        spline = bspline_surface(surface)  # a periodic direction clamped: its poles and knots as a clamped spline's
        self.net = np.asarray(spline.homogeneous)
        self.pu, self.pv = spline.degrees
        self.uflat, self.vflat = (np.asarray(k) for k in spline.knots)
        # the distinct knots of the domain [U_p, U_N] only: a clamped copy of a periodic surface can keep knots outside
        # it (measured: -1/3 and 4/3 .. 2 around [0, 1] at degree 8), whose Gauss nodes would be evaluated for nothing
        self.uspans = np.unique(self.uflat[self.pu : len(self.uflat) - self.pu])
        self.vspans = np.unique(self.vflat[self.pv : len(self.vflat) - self.pv])
        self.rotation, self.translation = _placement(trsf)
        self.placed = trsf is not None
        self._spans: np.ndarray | None = None
        # the integrals' pieces: the knot spans, cut further where 24 Gauss nodes do not reach the last bit
        self.uknots, self.vknots = self.uspans, self.vspans
        self.uknots, self.vknots = refined_cuts(self, self.uspans, 0), refined_cuts(self, self.vspans, 1)

    def transposed(self) -> _Patch:
        """The same surface with its parameters exchanged, :math:`T(a, b) = S(b, a)` (its normal is :math:`-S_u \\times S_v`)."""
        other = copy.copy(self)
        other.exchanged = True
        other.net = self.net.transpose(1, 0, 2)
        other.pu, other.pv = self.pv, self.pu
        other.uflat, other.vflat = self.vflat, self.uflat
        other.uknots, other.vknots = self.vknots, self.uknots
        other.uspans, other.vspans = self.vspans, self.uspans
        other._spans = None
        return other

    def bezier_spans(self) -> np.ndarray | None:
        """The homogeneous poles of each integration piece in :math:`u` (an interval of ``uknots``, within one knot
        span) as a Bézier piece: (pieces, p_u + 1, n_v, 4), the knot spans' (NURBS Book A5.6, along ``u``) cut by de
        Casteljau's algorithm; None when the knots are not clamped."""
        from rbcad._hazmat.bspline import decompose

        if self._spans is None:
            p, flat = self.pu, self.uflat
            clamped = bool(np.all(flat[: p + 1] == flat[0]) and np.all(flat[-p - 1 :] == flat[-1]))
            spans = decompose(p, flat, self.net) if clamped else []
            if len(spans) != len(self.uspans) - 1:
                return None
            low, high = self.uknots[:-1], self.uknots[1:]
            owner = np.clip(np.searchsorted(self.uspans, 0.5 * (low + high), side="right") - 1, 0, len(spans) - 1)
            start, end = self.uspans[owner], self.uspans[owner + 1]
            rows = np.stack([spans[k] for k in owner])  # (pieces, p + 1, n_v, 4)
            shape = rows.shape
            flat_rows = rows.reshape(shape[0], shape[1], -1)
            left = _left_piece(flat_rows, (high - start) / (end - start))  # over [start, high]
            kept = (low - start) / np.maximum(high - start, 1e-300)
            self._spans = _right_piece(left, kept).reshape(shape)  # over [low, high]
        return self._spans

    def _placed(self, a: np.ndarray, au: np.ndarray, av: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        r"""Points and normals from homogeneous values and derivatives :math:`A = (wS, w)`: :math:`S = A_{xyz}/w`,
        :math:`S_u = (A_{u,xyz} - S\,A_{u,w})/w`, and :math:`S_u \times S_v = (A_{u,xyz} - S A_{u,w}) \times (A_{v,xyz}
        - S A_{v,w}) / w^2`, placed."""
        inverse = 1.0 / a[..., 3:4]
        point = a[..., :3] * inverse
        normal = _cross(au[..., :3] - point * au[..., 3:4], av[..., :3] - point * av[..., 3:4])
        normal *= inverse * inverse
        if self.placed:
            return point @ self.rotation.T + self.translation, normal @ self.rotation.T * np.linalg.det(self.rotation)
        return point, normal

    def grid(self, u: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Points and normals on the tensor grid ``u x v``: arrays (len(u), len(v), 3)."""
        bu, du = _dense(local_bases(self.pu, self.uflat, u), self.net.shape[0])
        bv, dv = _dense(local_bases(self.pv, self.vflat, v), self.net.shape[1])
        along_v = np.tensordot(self.net, bv, axes=([1], [1]))  # (a, 4, K)
        along_dv = np.tensordot(self.net, dv, axes=([1], [1]))
        a = np.tensordot(bu, along_v, axes=([1], [0])).transpose(0, 2, 1)  # (M, K, 4)
        au = np.tensordot(du, along_v, axes=([1], [0])).transpose(0, 2, 1)
        av = np.tensordot(bu, along_dv, axes=([1], [0])).transpose(0, 2, 1)
        return self._placed(a, au, av)

    def partial_rows(self, index: np.ndarray, start: np.ndarray, u: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        r"""Points and normals of :math:`T_k(t) = S(s_k + t\,(u_k - s_k), v_k)` at the Gauss nodes :math:`t_m` of
        [0, 1] (see :func:`_partial_rows`), for ``start`` :math:`s_k` the low knot of span ``index[k]``.

        Each row's span, a Bézier piece (:meth:`bezier_spans`), summed along :math:`v` at :math:`v_k`, is cut at
        :math:`r_k = (u_k - s_k) / (h_k - s_k)` by de Casteljau's algorithm: its left part is :math:`T_k` itself,
        evaluated at the fixed nodes :math:`t_m` by one Bernstein matrix, :math:`T_k' = \sum_j p\,(L_{j+1} -
        L_j) B_{j,p-1}(t)`.  The basis functions of ``u`` are never evaluated point by point."""
        spans = self.bezier_spans()
        if spans is None:
            return _partial_rows(self, start, u, v)
        p = self.pu
        bv, dv, iv = local_bases(self.pv, self.vflat, v)
        columns = iv[:, None] + np.arange(self.pv + 1)[None, :]
        local = spans[index[:, None, None], np.arange(p + 1)[None, :, None], columns[:, None, :]]  # (K, p + 1, pv + 1, 4)
        rows = np.concatenate([np.einsum("kb,kabc->kac", bv, local), np.einsum("kb,kabc->kac", dv, local)], axis=2)
        low, high = self.uknots[index], self.uknots[index + 1]
        left = _left_piece(rows, (u - low) / (high - low))  # (K, p + 1, 8): the piece over [s_k, u_k]
        values = np.matmul(_bernstein(p), left)  # (K, M, 8)
        slopes = np.matmul(_bernstein_slopes(p), left[:, :, :4])
        return self._placed(values[..., :4], slopes, values[..., 4:])

    def row_frames(self, u: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Points and normals :math:`S_u \\times S_v` (placed) at ``(u[k, m], v[k])``: arrays (K, M, 3), where each row
        ``u[k]`` lies in one knot span (the inner integral's last, partial span).  The
        :math:`(p_u + 1)(p_v + 1)` poles that matter are gathered and summed along :math:`v` once per row."""
        rows_count, nodes = u.shape
        bv, dv, iv = local_bases(self.pv, self.vflat, v)
        middle = np.clip(u[:, nodes // 2], self.uflat[self.pu], self.uflat[len(self.uflat) - self.pu - 1])
        n = len(self.uflat) - self.pu - 1
        span = np.clip(np.searchsorted(self.uflat, middle, side="right") - 1, self.pu, n - 1)
        bu, du, iu = local_bases(self.pu, self.uflat, u.ravel(), np.repeat(span, nodes))
        first_u = iu.reshape(rows_count, nodes)[:, 0]
        rows = first_u[:, None, None] + np.arange(self.pu + 1)[None, :, None]
        columns = iv[:, None, None] + np.arange(self.pv + 1)[None, None, :]
        local = self.net[rows, columns]  # (K, pu + 1, pv + 1, 4)
        along_v = np.einsum("kb,kabc->kac", bv, local)
        along_dv = np.einsum("kb,kabc->kac", dv, local)
        bu, du = bu.reshape(rows_count, nodes, -1), du.reshape(rows_count, nodes, -1)
        a = np.matmul(bu, along_v)  # (K, M, 4)
        au = np.matmul(du, along_v)
        av = np.matmul(bu, along_dv)
        return self._placed(a, au, av)


class _Swept:
    """A surface evaluated by its ``_at(u, v, rows)`` in numpy (see :class:`_Revolved`, :class:`_Extruded`,
    :class:`_Elementary`): the inner integral's pieces ``uknots``, the outer one's cuts ``vknots``."""

    uknots: np.ndarray
    vknots: np.ndarray
    exchanged: bool

    def _at(self, u: np.ndarray, v: np.ndarray, rows: bool) -> tuple[np.ndarray, np.ndarray]:
        raise NotImplementedError

    def grid(self, u: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Points and normals on the tensor grid ``u x v`` (the patch's parameters): arrays (len(u), len(v), 3)."""
        return self._at(np.asarray(u, dtype=float), np.asarray(v, dtype=float), rows=False)

    def row_frames(self, u: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Points and normals at ``(u[k, m], v[k])`` (the patch's parameters): arrays (K, M, 3)."""
        return self._at(np.asarray(u, dtype=float), np.asarray(v, dtype=float), rows=True)

    def partial_rows(self, index: np.ndarray, start: np.ndarray, u: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """See :func:`_partial_rows`."""
        return _partial_rows(self, start, u, v)


def _partial_rows(patch: _Patch | _Swept, start: np.ndarray, u: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    r"""Points and normals of :math:`T_k(t) = S(s_k + t\,(u_k - s_k), v_k)` at the Gauss nodes :math:`t_m` of [0, 1]:
    arrays (K, M, 3), the normals :math:`T_k' \times S_v = (u_k - s_k)\,S_u \times S_v` (zero for an empty row, never
    NaN), so that :math:`\int_{s_k}^{u_k} g\,du = \sum_m \tfrac{1}{2} w_m\,g(T_k(t_m))` for every integrand, each
    linear in the normal."""
    length = u - start
    point, normal = patch.row_frames(start[:, None] + length[:, None] * _UNIT_NODES[None, :], v)
    return point, normal * length[:, None, None]


def _right_piece(rows: np.ndarray, fraction: np.ndarray) -> np.ndarray:
    """The Bézier rows of each piece ``rows[k]`` (K, p + 1, C) over [fraction[k], 1] (de Casteljau's algorithm)."""
    right = np.empty_like(rows)
    level = rows
    r = fraction[:, None, None]
    n = rows.shape[1] - 1
    right[:, n] = level[:, n]
    for j in range(1, n + 1):
        level = (1.0 - r) * level[:, :-1] + r * level[:, 1:]
        right[:, n - j] = level[:, -1]
    return right


#: The refinement of :func:`refined_cuts`: a piece is accepted when its integral along a test line and that of its
#: two halves agree to this many ulps of the largest integral along a whole line; at most this many levels.
_REFINE_ULPS = 8.0
_REFINE_DEPTH = 6


def refined_cuts(patch: _Patch | _Swept, cuts: np.ndarray, axis: int) -> np.ndarray:
    r"""``cuts`` (the ends of a direction's smooth pieces: its knot spans) cut further, in halves, until ``ORDER``
    Gauss–Legendre nodes integrate the area integrand :math:`|S_u \times S_v|` on every piece to the last bit.

    The test: along lines of the other direction (its pieces' ends and middles), a piece's 24-node integral and the sum
    of its two halves' agree to :data:`_REFINE_ULPS` ulps of the largest integral along a whole line (not of the
    piece's own: on a line through a pole the integrand is rounding noise, which no cut makes agree); otherwise both
    halves are tested in turn, at most :data:`_REFINE_DEPTH` levels (64 pieces a span).  Gauss–Legendre converges like
    :math:`\rho^{-48}` on a piece whose integrand is analytic in the Bernstein ellipse of parameter :math:`\rho`; the
    arc-length integrand of an ellipse of axis ratio :math:`b/a` has complex zeros about :math:`b/a` from the real
    axis, so a rational B-spline elliptic cylinder of degree 5 in three spans a turn, :math:`b/a = 0.1`, was 6e-6 off
    its area in whole spans (and OpenCascade's ``SurfaceProperties`` 6e-5): two to four levels here.
    """
    other = patch.vknots if axis == 0 else patch.uknots
    lines = np.unique(np.r_[other, 0.5 * (other[:-1] + other[1:])])
    pieces = [(float(a), float(b)) for a, b in zip(cuts[:-1], cuts[1:]) if b > a]
    accepted: list[float] = [float(c) for c in cuts]
    scale: float | None = None  # the largest integral along a whole line: the ulps' unit
    for _ in range(_REFINE_DEPTH):
        if not pieces:
            break
        lows, highs = np.array([a for a, _ in pieces]), np.array([b for _, b in pieces])
        mids = 0.5 * (lows + highs)
        count = len(lows)
        sums = _line_integrals(patch, np.r_[lows, lows, mids], np.r_[highs, mids, highs], lines, axis)
        whole, halves = sums[:count], sums[count : 2 * count] + sums[2 * count :]
        scale = scale if scale is not None else float(np.max(np.sum(whole, axis=0)))
        failed = np.any(np.abs(whole - halves) > _REFINE_ULPS * np.finfo(float).eps * scale, axis=1)
        accepted += [float(m) for m in mids[failed]]
        pieces = [half for k in np.nonzero(failed)[0] for half in ((lows[k], mids[k]), (mids[k], highs[k]))]
    return np.unique(accepted)


def _line_integrals(patch: _Patch | _Swept, lows: np.ndarray, highs: np.ndarray, lines: np.ndarray, axis: int) -> np.ndarray:
    r""":math:`\int |S_u \times S_v|` by ``ORDER`` Gauss nodes over each ``[lows[k], highs[k]]`` of direction ``axis``,
    along each of ``lines`` (the other direction's parameter): a (pieces, lines) array."""
    half = 0.5 * (highs - lows)
    nodes = (lows[:, None] + half[:, None] * (_NODES[None, :] + 1)).ravel()
    _, normal = patch.grid(nodes, lines) if axis == 0 else patch.grid(lines, nodes)
    g = np.sqrt(np.einsum("...i,...i->...", normal, normal))  # (nodes, lines) or (lines, nodes)
    g = g if axis == 0 else g.T
    weighted = (half[:, None] * _WEIGHTS[None, :]).ravel()[:, None] * g
    return weighted.reshape(len(lows), ORDER, len(lines)).sum(axis=1)


def _left_piece(rows: np.ndarray, fraction: np.ndarray) -> np.ndarray:
    """The Bézier rows of each piece ``rows[k]`` (K, p + 1, C) over [0, fraction[k]] (de Casteljau's algorithm):
    (K, p + 1, C)."""
    left = np.empty_like(rows)
    level = rows
    r = fraction[:, None, None]
    left[:, 0] = level[:, 0]
    for j in range(1, rows.shape[1]):
        level = (1.0 - r) * level[:, :-1] + r * level[:, 1:]
        left[:, j] = level[:, 0]
    return left


@functools.cache
def _bernstein(p: int) -> np.ndarray:
    """The (ORDER, p + 1) matrix :math:`B_{j,p}(t_m)` at the Gauss nodes of [0, 1]."""
    from rbcad._hazmat.bernstein import basis_matrix

    return basis_matrix(p, _UNIT_NODES)


@functools.cache
def _bernstein_slopes(p: int) -> np.ndarray:
    r"""The (ORDER, p + 1) matrix :math:`B'_{j,p}(t_m) = p\,(B_{j-1,p-1}(t_m) - B_{j,p-1}(t_m))`."""
    lower = np.zeros((ORDER, p + 2))
    lower[:, 1:-1] = _bernstein(p - 1)
    return p * (lower[:, :-1] - lower[:, 1:])


class _Revolved(_Swept):
    r"""A ``Geom_SurfaceOfRevolution`` evaluated in numpy (placed by ``trsf``), for the same integrals:
    :math:`S(u, v) = O + \zeta(v) Z + \cos u\,q(v) + \sin u\,(Z \times q(v))` for the revolution of the curve
    :math:`C(v)` about the axis :math:`(O, Z)`, with :math:`\zeta = (C - O)\cdot Z` and :math:`q = C - O - \zeta Z`
    (the curve's points and first derivatives from OpenCascade, one call per outer point).  ``uknots`` cut the
    angle in quarter turns, ``vknots`` the face's range at the curve's knots, so that each piece is as smooth as a
    B-spline span.  (OpenCascade's ``VolumePropertiesGK`` takes seconds on such a face: 4.6 s on a KiCad capacitor's
    one revolution face, 0.09 s here, the same area and volume to 2e-15.)
    """

    def __init__(self, surface: Any, bounds: tuple[float, float, float, float], trsf: Any) -> None:
        u0, u1, v0, v1 = bounds
        axis = surface.Axis()
        self.origin, self.z = np.array(axis.Location().Coord()), np.array(axis.Direction().Coord())
        self.curve = surface.BasisCurve()
        self.uknots = _cuts(u0, u1)
        self.vknots = _sweep_cuts(self.curve, v0, v1)
        self.rotation, self.translation = _placement(trsf)

    exchanged = False

    def meridian(self, v: np.ndarray) -> tuple[np.ndarray, ...]:
        r""":math:`(\zeta, q, Z \times q, \zeta', q', Z \times q')` at ``v`` (K,): (K,) and (K, 3) arrays."""
        points, tangents = _curve_points(self.curve, v)
        z = self.z
        relative = points - self.origin
        zeta, dzeta = relative @ z, tangents @ z
        q, dq = relative - np.outer(zeta, z), tangents - np.outer(dzeta, z)
        return zeta, q, np.cross(z, q), dzeta, dq, np.cross(z, dq)

    def _at(self, u: np.ndarray, v: np.ndarray, rows: bool) -> tuple[np.ndarray, np.ndarray]:
        """Points and normals at ``u`` (M,) x ``v`` (K,) (``rows`` False: (M, K, 3)) or ``(u[k, m], v[k])`` (True: (K, M, 3))."""
        zeta, q, qp, dzeta, dq, dqp = (m[:, None] if rows else m[None, :] for m in self.meridian(v))
        cos, sin = (np.cos(u)[..., None], np.sin(u)[..., None]) if rows else (np.cos(u)[:, None, None], np.sin(u)[:, None, None])
        point = self.origin + zeta[..., None] * self.z + cos * q + sin * qp
        normal = np.cross(cos * qp - sin * q, dzeta[..., None] * self.z + cos * dq + sin * dqp)
        normal = normal @ self.rotation.T * np.linalg.det(self.rotation)
        return point @ self.rotation.T + self.translation, normal


class _Extruded(_Swept):
    r"""A ``Geom_SurfaceOfLinearExtrusion`` :math:`S(u, v) = C(u) + v D`, evaluated in numpy with its parameters
    exchanged, :math:`T(a, b) = C(b) + a D`, so that the inner integral runs along the straight direction (one piece:
    the integrands are polynomials of degree 2 in it) and the curve is evaluated once per outer point
    (``vknots``: the face's range cut at the curve's knots).  OpenCascade's adaptive integrators are 3.4e-8 off on
    the extrusion of an rbcad circle of degree 6 (an rbcad washer read from STEP: area 9.42477764 for 3 pi).
    """

    exchanged = True

    def __init__(self, surface: Any, bounds: tuple[float, float, float, float], trsf: Any) -> None:
        u0, u1, v0, v1 = bounds
        self.curve = surface.BasisCurve()
        self.direction = np.array(surface.Direction().Coord())
        self.uknots = np.array([v0, v1])
        self.vknots = _sweep_cuts(self.curve, u0, u1)
        self.rotation, self.translation = _placement(trsf)

    def _at(self, a: np.ndarray, b: np.ndarray, rows: bool) -> tuple[np.ndarray, np.ndarray]:
        points, tangents = _curve_points(self.curve, b)
        normals = np.cross(self.direction, tangents)
        if rows:  # a (K, M), b (K,)
            point = points[:, None, :] + a[..., None] * self.direction
            normal = np.broadcast_to(normals[:, None, :], point.shape)
        else:  # a (M,), b (K,)
            point = points[None, :, :] + a[:, None, None] * self.direction
            normal = np.broadcast_to(normals[None, :, :], point.shape)
        normal = normal @ self.rotation.T * np.linalg.det(self.rotation)
        return point @ self.rotation.T + self.translation, normal


class _Elementary:
    r"""OpenCascade's plane, cylinder, cone, sphere or torus (its ``gp_Ax3`` :math:`(O; X, Y, Z)`, placed by ``trsf``),
    whose inner integral :math:`G(u, v) = \int_{u_0}^{u} g(s, v)\,ds` is taken in closed form.

    The parametrisations are those of ``ElSLib``: a plane :math:`S = O + u X + v Y`; the others
    :math:`S = O + \rho(v)(\cos u\,X + \sin u\,Y) + \zeta(v) Z` with :math:`(\rho, \zeta)` = :math:`(R, v)`
    (cylinder), :math:`(R + v \sin\alpha, v \cos\alpha)` (cone of half-angle :math:`\alpha`),
    :math:`(R \cos v, R \sin v)` (sphere), :math:`(R_1 + R_2 \cos v, R_2 \sin v)` (torus).  Then
    :math:`S = D + E \cos u + F \sin u` with :math:`D = O + \zeta Z`, :math:`E = \rho X`, :math:`F = \rho Y`, and
    :math:`S_u \times S_v = A + B \sin u + C \cos u` with :math:`A = -\rho\rho'\,X \times Y`,
    :math:`B = -\rho\zeta'\,X \times Z`, :math:`C = \rho\zeta'\,Y \times Z` (any frame, left-handed too), of
    constant length :math:`|\rho| \sqrt{\rho'^2 + \zeta'^2}`: every integrand is a trigonometric polynomial of
    degree 2 in :math:`u`, integrated exactly.  Only the outer integral along the pcurves is Gauss–Legendre, cut at
    quarter turns of an angle (``uknots``, ``vknots``).  (OpenCascade's ``VolumePropertiesGK``: 24 ms a face on
    as1-oc-214.stp's planes and cylinders, occurrence by occurrence, and 9.5e-9 off a quarter cylinder of a KiCad
    switch, Copal_CS-4-13Nx.stp face 150, whose area is :math:`0.06\pi` to 6e-15 here.)
    """

    exchanged = False

    def __init__(self, surface: Any, bounds: tuple[float, float, float, float], trsf: Any) -> None:
        from OCP.Geom import Geom_ConicalSurface, Geom_CylindricalSurface, Geom_Plane, Geom_SphericalSurface, Geom_ToroidalSurface

        u0, u1, v0, v1 = bounds
        frame = surface.Position()
        self.origin = np.array(frame.Location().Coord())
        self.x, self.y, self.z = (np.array(d.Coord()) for d in (frame.XDirection(), frame.YDirection(), frame.Direction()))
        self.plane = isinstance(surface, Geom_Plane)
        self.radius, self.angle, self.major = 0.0, 0.0, 0.0
        self.angular_v = isinstance(surface, (Geom_SphericalSurface, Geom_ToroidalSurface))
        if isinstance(surface, (Geom_CylindricalSurface, Geom_SphericalSurface)):
            self.radius = surface.Radius()
        elif isinstance(surface, Geom_ConicalSurface):
            self.radius, self.angle = surface.RefRadius(), surface.SemiAngle()
        elif isinstance(surface, Geom_ToroidalSurface):
            self.major, self.radius = surface.MajorRadius(), surface.MinorRadius()
        self.uknots = np.array([u0, u1]) if self.plane else _cuts(u0, u1)
        self.vknots = _cuts(v0, v1) if self.angular_v else np.array([v0, v1])
        self.rotation, self.translation = _placement(trsf)

    def _placed(self, vectors: np.ndarray, points: bool = False) -> np.ndarray:
        """Frame vectors (``points``: positions) in the placed shape; normals as :meth:`_Patch._placed` turns them."""
        if points:
            return vectors @ self.rotation.T + self.translation
        return vectors @ self.rotation.T

    def meridian(self, v: np.ndarray) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray]:
        r""":math:`(\rho, \zeta, \rho', \zeta')` at ``v`` (K,)."""
        if self.angular_v:
            cos, sin = np.cos(v), np.sin(v)
            return self.major + self.radius * cos, self.radius * sin, -self.radius * sin, self.radius * cos
        sin, cos = math.sin(self.angle), math.cos(self.angle)  # a cylinder: angle 0
        return self.radius + v * sin, v * cos, np.full_like(v, sin), np.full_like(v, cos)

    def inner(self, us: np.ndarray, vs: np.ndarray) -> np.ndarray:
        """:math:`G(u_k, v_k)` for each of the integrands of :func:`_weighted_moments`: (K, 13), in closed form."""
        det = np.linalg.det(self.rotation)
        u0 = float(self.uknots[0])
        length = us - u0
        if self.plane:  # S = O + u X + v Y: G = c L + a Q + b v L
            normal = self._placed(np.cross(self.x, self.y)) * det
            along = self._placed(self.origin, True) * length[:, None] + self._placed(self.x) * (0.5 * length * (us + u0))[:, None]
            along += self._placed(self.y) * (vs * length)[:, None]
            moments = (along[:, :, None] * normal[None, None, :]).reshape(len(us), 9)
            area = np.linalg.norm(normal) * length
            return np.concatenate([area[:, None], moments, length[:, None] * normal[None, :]], axis=1)
        rho, zeta, drho, dzeta = self.meridian(vs)
        z = self._placed(self.z)
        d = self._placed(self.origin, True) + zeta[:, None] * z
        e, f = rho[:, None] * self._placed(self.x), rho[:, None] * self._placed(self.y)
        xy, xz, yz = (self._placed(np.cross(p, q)) * det for p, q in ((self.x, self.y), (self.x, self.z), (self.y, self.z)))
        a, b, c = -(rho * drho)[:, None] * xy, -(rho * dzeta)[:, None] * xz, (rho * dzeta)[:, None] * yz
        sin, cos, sin0, cos0 = np.sin(us), np.cos(us), math.sin(u0), math.cos(u0)
        ones, ic, is_ = length, sin - sin0, cos0 - cos  # the integrals of 1, cos, sin from u0 to u
        mixed = 0.5 * (sin * cos - sin0 * cos0)
        icc, iss, isc = 0.5 * length + mixed, 0.5 * length - mixed, 0.5 * (sin * sin - sin0 * sin0)
        pairs = (
            (d, a, ones), (d, b, is_), (d, c, ic), (e, a, ic), (e, b, isc), (e, c, icc), (f, a, is_), (f, b, iss), (f, c, isc),
        )  # fmt: skip
        moments = sum(first[:, :, None] * second[:, None, :] * weight[:, None, None] for first, second, weight in pairs)
        normal = a * ones[:, None] + b * is_[:, None] + c * ic[:, None]
        area = np.abs(rho) * np.hypot(drho, dzeta) * length  # |X x Y| = |X x Z| = |Y x Z| = 1
        return np.concatenate([area[:, None], np.asarray(moments).reshape(len(us), 9), normal], axis=1)


def _curve_knots(curve: Any) -> list[float]:
    """The knots of a B-spline curve (a trimmed one's basis); none for other curves."""
    from OCP.Geom import Geom_BSplineCurve, Geom_TrimmedCurve

    while isinstance(curve, Geom_TrimmedCurve):
        curve = curve.BasisCurve()
    if not isinstance(curve, Geom_BSplineCurve):
        return []
    return [curve.Knot(i) for i in range(1, curve.NbKnots() + 1)]


def _sweep_cuts(curve: Any, low: float, high: float) -> np.ndarray:
    r"""The range ``[low, high]`` of a swept curve cut where Gauss–Legendre's pieces need it: at the knots of a
    B-spline, in quarter turns on a circle, and on an ellipse of semi-axes :math:`a > b` also in pieces at most
    :math:`2d` long, :math:`d = \operatorname{asinh}(b / \sqrt{a^2 - b^2})`.

    The arc-length integrand of an ellipse, :math:`\sqrt{a^2 \sin^2 t + b^2 \cos^2 t}`, has its complex zeros
    :math:`d` from the real axis; ``ORDER`` nodes on a piece of half-length :math:`h \le d` then converge as
    :math:`\rho^{-2 \cdot 24}` with :math:`\rho \ge 1 + \sqrt 2`, below an ulp.  (An extruded ellipse of
    semi-axes 12.7 and 5.715 mm over one piece of a whole turn was 6.8e-6 off its area, :math:`4 a E(e) h`, in a
    KiCad-like model of OpenCascade's test data, trj5_k1-ug-214.stp.)
    """
    from OCP.Geom import Geom_Circle, Geom_Ellipse, Geom_TrimmedCurve

    basis = curve
    while isinstance(basis, Geom_TrimmedCurve):
        basis = basis.BasisCurve()
    inner = [k for k in _curve_knots(basis) if low < k < high]
    if isinstance(basis, Geom_Circle | Geom_Ellipse):
        longest = 0.5 * math.pi
        if isinstance(basis, Geom_Ellipse) and basis.MajorRadius() > basis.MinorRadius():
            a, b = basis.MajorRadius(), basis.MinorRadius()
            longest = min(longest, 2.0 * math.asinh(b / math.sqrt(a * a - b * b)))
        pieces = max(1, math.ceil((high - low) / longest - 1e-9))
        inner += list(np.linspace(low, high, pieces + 1)[1:-1])
    return np.unique(np.r_[low, inner, high])


def _cuts(low: float, high: float) -> np.ndarray:
    """The angle range ``[low, high]`` as the ends of its pieces, at most a quarter turn each."""
    pieces = max(1, math.ceil((high - low) / (0.5 * math.pi) - 1e-9))
    return np.linspace(low, high, pieces + 1)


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


#: what each face integral holds: its area, the moments :math:`\iint x_i n_j\,dA` (row-major) and :math:`\iint n\,dA`.
_MOMENTS = 13


def _weighted_moments(point: np.ndarray, normal: np.ndarray, weight: np.ndarray) -> np.ndarray:
    r""":math:`\sum_n w_n\,(|N_n|, x_{n,i} N_{n,j}, N_n)` over every point ``n`` (``point``, ``normal``: (..., 3),
    ``weight``: their leading shape): the 13 integrands — the area's :math:`|S_u \times S_v|`, the moments
    :math:`x_i (S_u \times S_v)_j` (row-major) and :math:`S_u \times S_v` — weighted and summed, as (13,).

    The moments are one matrix product, :math:`M = (w \odot X)^T N`; no array of the 13 integrands per point is made."""
    x, n, w = point.reshape(-1, 3), np.broadcast_to(normal, point.shape).reshape(-1, 3), weight.reshape(-1)
    out = np.empty(_MOMENTS)
    out[0] = w @ np.sqrt(np.einsum("ni,ni->n", n, n))
    out[1:10] = ((x * w[:, None]).T @ n).ravel()
    out[10:] = w @ n
    return out


def _inner(patch: _Patch | _Swept | _Elementary, us: np.ndarray, vs: np.ndarray, ws: np.ndarray) -> np.ndarray:
    r""":math:`\sum_k w_k\,G(u_k, v_k)`, :math:`G(u, v) = \int_{u_0}^{u} g(s, v)\,ds`, for each of the 13 integrands of
    :func:`_weighted_moments` (the outer integral's nodes :math:`(u_k, v_k)` and weights :math:`w_k`): (13,).

    Whole knot spans below :math:`u_k` share their Gauss nodes in :math:`u` across every :math:`v_k`: one tensor
    evaluation (span nodes x outer points), each node weighted by its Gauss weight times :math:`w_k` where the span
    lies below :math:`u_k`; the last, partial span is evaluated point by point.
    """
    if isinstance(patch, _Elementary):
        return ws @ patch.inner(us, vs)
    knots = patch.uknots
    lo, hi = knots[:-1], knots[1:]
    spans = len(lo)
    below = hi[:, None] < us[None, :]  # spans wholly between u0 and u_k (one ending at u_k is the partial one)
    whole = int(np.max(np.nonzero(below.any(axis=1))[0], initial=-1)) + 1  # they are the first ones: evaluate those
    total = np.zeros(_MOMENTS)
    if whole:
        half = 0.5 * (hi[:whole] - lo[:whole])
        nodes = (lo[:whole, None] + half[:, None] * (_NODES[None, :] + 1)).ravel()
        gauss = half[:, None] * _WEIGHTS[None, :]  # (whole, ORDER)
        point, normal = patch.grid(nodes, vs)  # (whole * ORDER, K, 3)
        weight = gauss[:, :, None] * (below[:whole] * ws[None, :])[:, None, :]  # (whole, ORDER, K)
        total += _weighted_moments(point, normal, weight)
    index = np.clip(np.searchsorted(hi, us, side="left"), 0, spans - 1)  # the span holding u_k
    start = np.minimum(lo[index], us)
    point, normal = patch.partial_rows(index, start, us, vs)  # (K, ORDER, 3), normals scaled by u_k - start
    total += _weighted_moments(point, normal, ws[:, None] * (0.5 * _WEIGHTS)[None, :])
    return total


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
    pcurve fits of :mod:`rbcad.occ.convert.to_nurbs`).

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


def pcurve_frames(pcurve: Any) -> Callable[[np.ndarray], tuple[np.ndarray, np.ndarray]]:
    r"""``ts -> (points, tangents)``, (N, 2) arrays of a ``Geom2d_Curve``'s :math:`(u, v)` and :math:`(u', v')`.

    A clamped B-spline in numpy from its homogeneous poles, :math:`A = \sum_i N_{i,p} (w_i P_i, w_i)`,
    :math:`C = A_{uv} / A_w`, :math:`C' = (A'_{uv} - C A'_w) / A_w` (NURBS Book eq. 4.8), a line as
    :math:`P + t D`; other curves, a periodic B-spline and parameters beyond a B-spline's domain point by point with
    ``D1``."""
    from OCP.Geom2d import Geom2d_BSplineCurve, Geom2d_Line, Geom2d_TrimmedCurve
    from OCP.gp import gp_Pnt2d, gp_Vec2d

    from rbcad.occ.curves import bspline_rows

    def one_by_one(ts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        points, tangents = np.empty((len(ts), 2)), np.empty((len(ts), 2))
        point, tangent = gp_Pnt2d(), gp_Vec2d()
        for k, t in enumerate(ts):
            pcurve.D1(float(t), point, tangent)
            points[k], tangents[k] = point.Coord(), tangent.Coord()
        return points, tangents

    basis = pcurve
    while isinstance(basis, Geom2d_TrimmedCurve):
        basis = basis.BasisCurve()
    if isinstance(basis, Geom2d_Line):
        line = basis.Lin2d()
        origin, direction = np.array(line.Location().Coord()), np.array(line.Direction().Coord())
        return lambda ts: (origin[None, :] + np.asarray(ts, dtype=float)[:, None] * direction[None, :], np.tile(direction, (len(ts), 1)))
    if not isinstance(basis, Geom2d_BSplineCurve) or basis.IsPeriodic():
        return one_by_one
    degree, rows, flat, _ = bspline_rows(basis)
    low, high = float(flat[degree]), float(flat[len(rows)])

    def frames(ts: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        t = np.asarray(ts, dtype=float)
        if t.size and (t.min() < low or t.max() > high):
            return one_by_one(t)
        values, slopes, start = local_bases(degree, flat, t)
        local = rows[start[:, None] + np.arange(degree + 1)[None, :]]  # (N, p + 1, 3)
        a, da = np.einsum("nk,nkc->nc", values, local), np.einsum("nk,nkc->nc", slopes, local)
        point = a[:, :2] / a[:, 2:3]
        return point, (da[:, :2] - point * da[:, 2:3]) / a[:, 2:3]

    return frames


def _patch(face: Any) -> _Patch | _Swept | _Elementary | None:
    """The face's surface for numpy evaluation: a B-spline surface, a surface of revolution or of linear extrusion (a
    trimmed one's basis); None for any other surface."""
    from OCP.BRep import BRep_Tool
    from OCP.BRepTools import BRepTools
    from OCP.Geom import (
        Geom_BSplineSurface,
        Geom_ElementarySurface,
        Geom_RectangularTrimmedSurface,
        Geom_SurfaceOfLinearExtrusion,
        Geom_SurfaceOfRevolution,
    )
    from OCP.TopLoc import TopLoc_Location

    location = TopLoc_Location()
    surface = BRep_Tool.Surface_s(face, location)
    while isinstance(surface, Geom_RectangularTrimmedSurface):
        surface = surface.BasisSurface()
    trsf = None if location.IsIdentity() else location.Transformation()
    if isinstance(surface, Geom_BSplineSurface):
        return _Patch(_covering_the_face(surface, face), trsf)
    bounds = tuple(float(b) for b in BRepTools.UVBounds_s(face))
    if isinstance(surface, (Geom_SurfaceOfRevolution, Geom_SurfaceOfLinearExtrusion)):
        kind = _Revolved if isinstance(surface, Geom_SurfaceOfRevolution) else _Extruded
        return kind(surface, bounds, trsf)  # type: ignore[arg-type]
    if isinstance(surface, Geom_ElementarySurface):
        return _Elementary(surface, bounds, trsf)  # type: ignore[arg-type]
    return None


def _covering_the_face(surface: Any, face: Any) -> Any:
    """A periodic B-spline ``surface``, or where the face runs past its period (a face of period 1 over v in [0.697,
    1.080], bug24595_281390.stp), its clamped copy over the face's parameters
    (:func:`rbcad.occ.periodic.clamped_copy`): a clamped copy of the period alone put the face's v > 1 at v = 1, and its
    area 2.6 % off (162.318 for OpenCascade's 166.643 mm²)."""
    from rbcad.occ.periodic import clamped_copy
    from rbcad.occ.shapes import face_bounds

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
    from OCP.BRepGProp import BRepGProp
    from OCP.gp import gp_Dir, gp_Pln, gp_Pnt
    from OCP.GProp import GProp_GProps

    plane = gp_Pln(gp_Pnt(0, 0, 0), gp_Dir(0, 0, 1))
    props, surface_props = GProp_GProps(), GProp_GProps()
    BRepGProp.VolumePropertiesGK_s(face, props, plane, 1e-13)
    BRepGProp.SurfaceProperties_s(face, surface_props, 1e-13)
    return surface_props.Mass(), props.Mass()


def _straight(pcurve: Any, swap: bool) -> tuple[np.ndarray, np.ndarray] | None:
    """A straight pcurve's point and direction :math:`(P, D)`, :math:`(u, v) = P + t D` (their columns exchanged when
    ``swap``); None for any other pcurve."""
    from OCP.Geom2d import Geom2d_Line, Geom2d_TrimmedCurve

    while isinstance(pcurve, Geom2d_TrimmedCurve):
        pcurve = pcurve.BasisCurve()
    if not isinstance(pcurve, Geom2d_Line):
        return None
    line = pcurve.Lin2d()
    origin, direction = np.array(line.Location().Coord()), np.array(line.Direction().Coord())
    return (origin[::-1], direction[::-1]) if swap else (origin, direction)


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


def _exchanged(values: Callable[[np.ndarray], np.ndarray]) -> Callable[[np.ndarray], np.ndarray]:
    """``values`` with its two columns exchanged: a pcurve's points in a transposed patch's parameters."""
    return lambda ts: values(ts)[:, ::-1]


def _face_moments(face: Any, patch: _Patch | _Swept | _Elementary) -> np.ndarray:
    """The 13 integrals of :func:`_weighted_moments` over a FORWARD face (in the frame its surface is stored in)."""
    from OCP.TopAbs import TopAbs_REVERSED

    # the inner integral runs along the direction with fewer spans (its cost is spans x outer points): exchanging u and
    # v reflects the parameter plane, which reverses the boundary's sense, and turns the normal: the signs cancel
    if isinstance(patch, _Patch) and len(patch.vknots) < len(patch.uknots):
        patch = patch.transposed()
    swap = patch.exchanged
    u0 = float(patch.uknots[0])
    outer_u, outer_v, outer_w = [], [], []
    for edge, pcurve, first, last in pcurves_of(face):
        if pcurve is None:
            raise OpenCascadeError("a face has an edge without a pcurve; its integrals cannot be taken")
        sign = -1.0 if edge.Orientation() == TopAbs_REVERSED else 1.0
        lines = (patch.uknots[1:-1], patch.vknots[1:-1])
        straight = _straight(pcurve, swap)
        if straight is not None:  # a line crosses the knot lines where it crosses them, in closed form
            pieces = np.array(_line_pieces(*straight, first, last, *lines))
        else:
            in_patch = _exchanged(pcurve_values(pcurve)) if swap else pcurve_values(pcurve)
            pieces = np.array(smooth_pieces(in_patch, first, last, *lines, pcurve_knots(pcurve, first, last)))
        if not len(pieces):
            continue
        half = 0.5 * (pieces[:, 1] - pieces[:, 0])
        ts = (pieces[:, :1] + half[:, None] * (_NODES[None, :] + 1)).ravel()
        points, tangents = pcurve_frames(pcurve)(ts)
        if swap:
            points, tangents = points[:, ::-1], tangents[:, ::-1]
        moving = tangents[:, 1] != 0.0
        outer_u.append(points[moving, 0])
        outer_v.append(points[moving, 1])
        outer_w.append(sign * (half[:, None] * _WEIGHTS[None, :]).ravel()[moving] * tangents[moving, 1])
    total = np.zeros(_MOMENTS)
    us, vs, ws = (np.concatenate(parts) if parts else np.zeros(0) for parts in (outer_u, outer_v, outer_w))
    if not len(ws):
        return total
    us = np.clip(us, u0, float(patch.uknots[-1]))
    for block in range(0, len(us), _BLOCK):
        total += _inner(patch, us[block : block + _BLOCK], vs[block : block + _BLOCK], ws[block : block + _BLOCK])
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
        from OCP.TopAbs import TopAbs_REVERSED

        moments = self._unplaced(face)
        if moments is None:
            from OCP.BRep import BRep_Tool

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
    from OCP.TopAbs import TopAbs_FORWARD
    from OCP.TopLoc import TopLoc_Location

    return topods_face(face.Located(TopLoc_Location()).Oriented(TopAbs_FORWARD))


def _moments(key: Any) -> np.ndarray | None:
    """The area and moments of the unplaced FORWARD face ``key`` (see :class:`FaceIntegrals`); None for a surface
    integrated by OpenCascade."""
    patch = _patch(key)
    return None if patch is None else _face_moments(key, patch)


def face_integrals(face: Any) -> tuple[float, float]:
    """``(area, volume contribution)`` of one face (see the module): B-spline, revolution and extrusion faces span by
    span in numpy, planes, cylinders, cones, spheres and tori with the inner integral in closed form, others by
    OpenCascade's adaptive integrators."""
    return FaceIntegrals()(face)


def face_list(shape: Any) -> list[Any]:
    """Every face of ``shape``, each placed occurrence, in ``TopExp_Explorer`` order (that of :func:`integrals`)."""
    from OCP.TopAbs import TopAbs_FACE
    from OCP.TopExp import TopExp_Explorer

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
