r"""The integrands of a face span by span: its surface (a B-spline patch, a surface of revolution or of linear
extrusion, a plane, cylinder, cone, sphere or torus) as numpy evaluators of points and normals, cut at its knots, with
the inner (u) integrals of :mod:`rbcad.occ.integrals` (Gauss–Legendre of :data:`ORDER` points; closed forms on the
elementary surfaces)."""

from __future__ import annotations

import copy
import functools
import math
from typing import Any

import numpy as np
from OCP.Geom import (
    Geom_BSplineCurve,
    Geom_BSplineSurface,
    Geom_Circle,
    Geom_ConicalSurface,
    Geom_CylindricalSurface,
    Geom_Ellipse,
    Geom_Plane,
    Geom_SphericalSurface,
    Geom_ToroidalSurface,
    Geom_TrimmedCurve,
)
from OCP.gp import gp_Pnt, gp_Vec

from rbcad._hazmat.bernstein import basis_matrix
from rbcad._hazmat.bspline import basis_functions_and_lower, decompose
from rbcad.errors import ShapeError
from rbcad.kernel.surface import RationalBSplineSurface
from rbcad.occ.surfaces import bspline_surface

__all__ = [
    "ORDER",
    "GAUSS_NODES",
    "GAUSS_WEIGHTS",
    "TRANSLATION_ULPS",
    "local_bases",
    "rational_frames",
    "read_spline",
    "Patch",
    "Translational",
    "translational_surface",
    "refined_cuts",
    "Swept",
    "Revolved",
    "Extruded",
    "Elementary",
]

#: Gauss–Legendre points per smooth piece, in each direction (24 and 32 agree to 1 ulp on the samples; 16 is 1e-11 off
#: as1-oc-214.stp's own B-spline cylinders, whose spans are half turns).
ORDER = 24


GAUSS_NODES, GAUSS_WEIGHTS = np.polynomial.legendre.leggauss(ORDER)


_UNIT_NODES = 0.5 * (GAUSS_NODES + 1.0)  # the Gauss nodes on [0, 1]


def local_bases(
    degree: int, flat: np.ndarray, x: np.ndarray, span: np.ndarray | None = None, beyond: bool = False
) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
    r"""The ``degree + 1`` B-spline basis functions that are not zero at each ``x`` (clamped knots ``flat``), their
    first derivatives, and the index of the first of them: (len(x), p + 1), (len(x), p + 1), (len(x),).

    Values by :func:`rbcad._hazmat.bspline.basis_functions_and_lower` (the NURBS Book A2.2, vectorised); derivatives
    from the degree :math:`p - 1` functions of the same recursion, :math:`N'_{i,p} = p\,(N_{i,p-1}/(u_{i+p}-u_i) - N_{i+1,p-1}/(u_{i+p+1}-u_{i+1}))`
    (a zero-length interval's term is zero).  ``span`` (the knot span of each ``x``, found when not given) evaluates a
    span's polynomial piece up to its ends.  An ``x`` outside the domain :math:`[u_p, u_{n}]` is put on its end
    unless ``beyond``: then the end span's polynomial is evaluated there, as OpenCascade evaluates a B-spline past
    its domain."""

    p = degree
    n = len(flat) - p - 1
    x = np.asarray(x, dtype=float) if beyond else np.clip(np.asarray(x, dtype=float), flat[p], flat[n])
    if span is None:
        span = np.clip(np.searchsorted(flat, x, side="right") - 1, p, n - 1)  # flat[span] <= x < flat[span + 1]
    values, below = basis_functions_and_lower(p, flat, span, x)
    if p == 0:
        return values, np.zeros_like(values), span
    lower = np.zeros((len(x), p + 2))
    lower[:, 1 : p + 1] = below  # N_{s-p+1 .. s, p-1}, padded by zeros
    widths = flat[p:] - flat[:-p]  # u_{i+p} - u_i for every i
    width = widths[(span - p)[:, None] + np.arange(p + 2)[None, :]]  # (len(x), p + 2): the left widths, then one more
    derivative = np.zeros((len(x), p + 2))
    np.divide(lower, width, out=derivative, where=width != 0)
    derivative = p * (derivative[:, :-1] - derivative[:, 1:])
    return values, derivative, span - p


def rational_frames(degree: int, flat: np.ndarray, rows: np.ndarray, t: np.ndarray, beyond: bool = False) -> tuple[np.ndarray, np.ndarray]:
    r"""Points and first derivatives at ``t`` (K,) of the rational B-spline curve of homogeneous poles ``rows``
    (n, d + 1: :math:`(w_i P_i, w_i)`) on the clamped knots ``flat``: (K, d) arrays, from
    :math:`A = \sum_i N_{i,p}(t)\,(w_i P_i, w_i)`, :math:`C = A_{1..d} / A_w`, :math:`C' = (A'_{1..d} - C A'_w) / A_w`
    (the NURBS Book A4.1 and eq. 4.8, vectorised; ``beyond``: see :func:`local_bases`)."""
    values, slopes, first = local_bases(degree, flat, t, beyond=beyond)
    local = rows[first[:, None] + np.arange(degree + 1)[None, :]]  # (K, p + 1, d + 1)
    a, da = np.einsum("kj,kjc->kc", values, local), np.einsum("kj,kjc->kc", slopes, local)
    point = a[:, :-1] / a[:, -1:]
    return point, (da[:, :-1] - point * da[:, -1:]) / a[:, -1:]


def _dense(local: tuple[np.ndarray, np.ndarray, np.ndarray], n: int) -> tuple[np.ndarray, np.ndarray]:
    """The local bases of :func:`local_bases` as dense (len(x), n) matrices."""
    values, derivative, first = local
    rows = np.arange(len(first))[:, None]
    columns = first[:, None] + np.arange(values.shape[1])[None, :]
    basis, slope = np.zeros((len(first), n)), np.zeros((len(first), n))
    basis[rows, columns] = values
    slope[rows, columns] = derivative
    return basis, slope


def _placement(trsf: Any) -> tuple[np.ndarray, np.ndarray]:
    """The rotation matrix and translation of a ``gp_Trsf`` (None: the identity)."""
    if trsf is None:
        return np.eye(3), np.zeros(3)
    return np.array([[trsf.Value(r, c) for c in (1, 2, 3)] for r in (1, 2, 3)]), np.array([trsf.Value(r, 4) for r in (1, 2, 3)])


def _curve_points(curve: Any, t: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
    """Points and first derivatives of a ``Geom_Curve`` at ``t`` (K,): (K, 3) arrays, one ``D1`` call each."""

    points, tangents = np.empty((len(t), 3)), np.empty((len(t), 3))
    point, tangent = gp_Pnt(), gp_Vec()
    for k, value in enumerate(t):
        curve.D1(float(value), point, tangent)
        points[k], tangents[k] = point.Coord(), tangent.Coord()
    return points, tangents


class Patch:
    """A ``Geom_BSplineSurface`` as homogeneous poles and flat knots, evaluated in numpy (placed by ``trsf``).

    Read through :func:`rbcad.occ.surfaces.bspline_surface`: a periodic surface's poles and knots (one period, its
    own flat-knot convention) are not a clamped spline's, so it is read as OpenCascade's clamped copy of itself
    (an rbcad NURBS cylinder read back from STEP is periodic in v: read directly, every basis function was zero there
    and the span-by-span volume NaN; ``tests/test_patches.py``)."""

    exchanged = False  # its parameters are the face's (u, v) exchanged (see :meth:`transposed`)

    def __init__(self, surface: Any, trsf: Any) -> None:

        spline = read_spline(surface)  # a periodic direction clamped: its poles and knots as a clamped spline's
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

    def transposed(self) -> Patch:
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
        span) as a Bézier piece, column by column: (pieces, n_v, (p_u + 1) * 4), the knot spans' (NURBS Book A5.6,
        along ``u``) cut by de Casteljau's algorithm; None when the knots are not clamped."""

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
            pieces = _right_piece(left, kept).reshape(shape)  # over [low, high]
            self._spans = np.ascontiguousarray(pieces.transpose(0, 2, 1, 3)).reshape(shape[0], shape[2], -1)
        return self._spans

    def _placed(self, a: np.ndarray, au: np.ndarray, av: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        r"""Points and normals from homogeneous values and derivatives :math:`A = (wS, w)`: :math:`S = A_{xyz}/w`,
        :math:`S_u = (A_{u,xyz} - S\,A_{u,w})/w`, and :math:`S_u \times S_v = (A_{u,xyz} - S A_{u,w}) \times (A_{v,xyz}
        - S A_{v,w}) / w^2`, placed."""
        inverse = 1.0 / a[..., 3]
        x, y, z = a[..., 0] * inverse, a[..., 1] * inverse, a[..., 2] * inverse  # component by component: contiguous
        uw, vw = au[..., 3], av[..., 3]
        ux, uy, uz = au[..., 0] - x * uw, au[..., 1] - y * uw, au[..., 2] - z * uw
        vx, vy, vz = av[..., 0] - x * vw, av[..., 1] - y * vw, av[..., 2] - z * vw
        square = inverse * inverse
        point = np.stack([x, y, z], axis=-1)
        normal = np.stack([(uy * vz - uz * vy) * square, (uz * vx - ux * vz) * square, (ux * vy - uy * vx) * square], axis=-1)
        if self.placed:
            return point @ self.rotation.T + self.translation, normal @ self.rotation.T * np.linalg.det(self.rotation)
        return point, normal

    def grid(self, u: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Points and normals on the tensor grid ``u x v``: arrays (len(u), len(v), 3)."""
        bu, du = _dense(local_bases(self.pu, self.uflat, u, beyond=True), self.net.shape[0])
        bv, dv = _dense(local_bases(self.pv, self.vflat, v, beyond=True), self.net.shape[1])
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
        p, rows_count = self.pu, len(index)
        bv, dv, iv = local_bases(self.pv, self.vflat, v, beyond=True)
        columns = iv[:, None] + np.arange(self.pv + 1)[None, :]
        local = spans[index[:, None], columns]  # (K, pv + 1, (p + 1) * 4)
        summed = np.matmul(np.stack([bv, dv], axis=1), local).reshape(rows_count, 2, p + 1, 4)  # at v_k, and d/dv
        rows = summed.transpose(0, 2, 1, 3).reshape(rows_count, p + 1, 8)
        low, high = self.uknots[index], self.uknots[index + 1]
        left = _left_piece(rows, (u - low) / (high - low))  # (K, p + 1, 8): the piece over [s_k, u_k]
        across = left.transpose(0, 2, 1)  # (K, 8, p + 1): the values come out component by component, (K, 8, M)
        values = np.matmul(across, _bernstein(p).T).transpose(0, 2, 1)
        slopes = np.matmul(across[:, :4], _bernstein_slopes(p).T).transpose(0, 2, 1)
        return self._placed(values[..., :4], slopes, values[..., 4:])

    def row_frames(self, u: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """Points and normals :math:`S_u \\times S_v` (placed) at ``(u[k, m], v[k])``: arrays (K, M, 3), where each row
        ``u[k]`` lies in one knot span (the inner integral's last, partial span).  The
        :math:`(p_u + 1)(p_v + 1)` poles that matter are gathered and summed along :math:`v` once per row."""
        rows_count, nodes = u.shape
        bv, dv, iv = local_bases(self.pv, self.vflat, v, beyond=True)
        middle = np.clip(u[:, nodes // 2], self.uflat[self.pu], self.uflat[len(self.uflat) - self.pu - 1])
        n = len(self.uflat) - self.pu - 1
        span = np.clip(np.searchsorted(self.uflat, middle, side="right") - 1, self.pu, n - 1)
        bu, du, iu = local_bases(self.pu, self.uflat, u.ravel(), np.repeat(span, nodes), beyond=True)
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


class Swept:
    """A surface evaluated by its ``_at(u, v, rows)`` in numpy (see :class:`Revolved`, :class:`Extruded`,
    :class:`Elementary`): the inner integral's pieces ``uknots``, the outer one's cuts ``vknots``."""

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


def _partial_rows(patch: Patch | Swept, start: np.ndarray, u: np.ndarray, v: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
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


def refined_cuts(patch: Patch | Swept | Translational, cuts: np.ndarray, axis: int) -> np.ndarray:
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


def _line_integrals(patch: Patch | Swept | Translational, lows: np.ndarray, highs: np.ndarray, lines: np.ndarray, axis: int) -> np.ndarray:
    r""":math:`\int |S_u \times S_v|` by ``ORDER`` Gauss nodes over each ``[lows[k], highs[k]]`` of direction ``axis``,
    along each of ``lines`` (the other direction's parameter): a (pieces, lines) array."""
    half = 0.5 * (highs - lows)
    nodes = (lows[:, None] + half[:, None] * (GAUSS_NODES[None, :] + 1)).ravel()
    _, normal = patch.grid(nodes, lines) if axis == 0 else patch.grid(lines, nodes)
    g = np.sqrt(np.einsum("...i,...i->...", normal, normal))  # (nodes, lines) or (lines, nodes)
    g = g if axis == 0 else g.T
    weighted = (half[:, None] * GAUSS_WEIGHTS[None, :]).ravel()[:, None] * g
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

    return basis_matrix(p, _UNIT_NODES)


@functools.cache
def _bernstein_slopes(p: int) -> np.ndarray:
    r"""The (ORDER, p + 1) matrix :math:`B'_{j,p}(t_m) = p\,(B_{j-1,p-1}(t_m) - B_{j,p-1}(t_m))`."""
    lower = np.zeros((ORDER, p + 2))
    lower[:, 1:-1] = _bernstein(p - 1)
    return p * (lower[:, :-1] - lower[:, 1:])


class Revolved(Swept):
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


class Extruded(Swept):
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


class Elementary:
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
        """Frame vectors (``points``: positions) in the placed shape; normals as :meth:`Patch._placed` turns them."""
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
        """:math:`G(u_k, v_k)` for each of the integrands of :func:`weighted_moments`: (K, 13), in closed form."""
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


def read_spline(surface: Any) -> RationalBSplineSurface:
    """A ``Geom_BSplineSurface``'s poles and knots as rbcad's spline (:func:`rbcad.occ.surfaces.bspline_surface`, a
    periodic direction clamped); a :class:`~rbcad.kernel.surface.RationalBSplineSurface` as it is (read once, for
    :func:`translational_surface` and :class:`Patch` alike)."""
    if isinstance(surface, RationalBSplineSurface):
        return surface
    if not isinstance(surface, Geom_BSplineSurface):
        raise ShapeError(f"surface must be a Geom_BSplineSurface or a RationalBSplineSurface, got {type(surface).__name__}")
    return bspline_surface(surface)


#: How far the rows of a B-spline surface's poles may lie off translates of its first row for
#: :func:`translational_surface` to take it as :class:`Translational`, in ulps of its largest pole coordinate (the
#: rounding of poles computed on a plane, cylinder or extrusion); its weights must agree along the rows to 16 ulps.
TRANSLATION_ULPS = 64.0


class Translational:
    r"""A B-spline surface whose rows of poles along one parameter are translates of its first row:
    :math:`T(a, b) = C(b) + f(a)\,D`, with :math:`C` the rational B-spline curve of the first row, :math:`D` a unit
    vector and :math:`f` the (non-rational) B-spline function of the rows' offsets along it, increasing.  A plane, a
    cylinder or an extrusion made a B-spline (every face rbcad's ``to_nurbs`` makes of them) is one.

    :math:`T_a \times T_b = f'(a)\,K(b)` with :math:`K = D \times C'`, so the inner integral along :math:`a` is taken in
    closed form: over :math:`[a_0, a]`, with :math:`\Delta = f(a) - f(a_0)` and :math:`Q = (f(a)^2 - f(a_0)^2) / 2`,

    .. math::

       \int |T_a \times T_b|\,da = |K|\,\Delta, \qquad \int x_i\,(T_a \times T_b)_j\,da = (C_i \Delta + D_i Q)\,K_j,
       \qquad \int T_a \times T_b\,da = K \Delta,

    exact whatever :math:`f`'s knots (:math:`\int f' = \Delta`).  The curve is evaluated once per outer point, in numpy,
    and only the outer integral is Gauss–Legendre, over the curve's knot spans refined as a patch's
    (:func:`refined_cuts`).  ``exchanged``: :math:`a` is the face's :math:`v` (the rows run along it), the face's
    parameters are exchanged as for :class:`Extruded`.
    """

    def __init__(
        self,
        curve: tuple[int, np.ndarray, np.ndarray],
        shift: tuple[int, np.ndarray, np.ndarray],
        direction: np.ndarray,
        exchanged: bool,
        trsf: Any,
    ) -> None:
        self.curve_degree, self.curve_flat, self.curve_net = curve  # the first row's homogeneous poles (n, 4)
        self.shift_degree, self.shift_flat, self.offsets = shift
        self.direction, self.exchanged = direction, exchanged
        self.rotation, self.translation = _placement(trsf)
        p, q = self.curve_degree, self.shift_degree
        self.uknots = np.array([self.shift_flat[q], self.shift_flat[len(self.shift_flat) - q - 1]])  # one closed piece
        self.start_offset = float(self._shift(self.uknots[:1])[0][0])  # f(a_0)
        self.vknots = np.unique(self.curve_flat[p : len(self.curve_flat) - p])
        self.vknots = refined_cuts(self, self.vknots, 1)

    def _curve(self, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """:math:`C(b)` and :math:`C'(b)` (K, 3), unplaced; past the domain, its end spans continued."""
        return rational_frames(self.curve_degree, self.curve_flat, self.curve_net, b, beyond=True)

    def _shift(self, a: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        """:math:`f(a)` and :math:`f'(a)` (K,)."""
        q = self.shift_degree
        values, slopes, first = local_bases(q, self.shift_flat, a, beyond=True)
        local = self.offsets[first[:, None] + np.arange(q + 1)[None, :]]
        return np.sum(values * local, axis=1), np.sum(slopes * local, axis=1)

    def grid(self, a: np.ndarray, b: np.ndarray) -> tuple[np.ndarray, np.ndarray]:
        r"""Points and normals :math:`T_a \times T_b` on the tensor grid ``a x b``, placed: arrays (len(a), len(b), 3)."""
        (c, dc), (f, df) = self._curve(np.asarray(b, dtype=float)), self._shift(np.asarray(a, dtype=float))
        point = c[None, :, :] + f[:, None, None] * self.direction
        normal = df[:, None, None] * np.cross(self.direction, dc)[None, :, :]
        return point @ self.rotation.T + self.translation, normal @ self.rotation.T * np.linalg.det(self.rotation)

    def inner(self, us: np.ndarray, vs: np.ndarray) -> np.ndarray:
        """:math:`G(a_k, b_k)` for each of the integrands of the outer points ``(us, vs)`` (see the class): (K, 13)."""
        (c, dc), (f, _), f0 = self._curve(vs), self._shift(us), self.start_offset
        delta, half_squares = f - f0, 0.5 * (f * f - f0 * f0)
        k = np.cross(self.direction, dc)
        placed_c, placed_d = c @ self.rotation.T + self.translation, self.rotation @ self.direction
        placed_k = k @ self.rotation.T * np.linalg.det(self.rotation)
        moments = (placed_c * delta[:, None] + placed_d[None, :] * half_squares[:, None])[:, :, None] * placed_k[:, None, :]
        area = np.linalg.norm(k, axis=1) * delta
        return np.concatenate([area[:, None], moments.reshape(len(us), 9), placed_k * delta[:, None]], axis=1)


def translational_surface(surface: Any, trsf: Any) -> Translational | None:
    """``surface`` (a ``Geom_BSplineSurface`` or its :func:`read_spline`, placed by ``trsf``) as a
    :class:`Translational`, or None: its rows of poles along :math:`v` (tried first) or :math:`u` must be translates of
    the first row, to :data:`TRANSLATION_ULPS` ulps of its largest pole coordinate, by offsets increasing along one
    direction, with the same weights (to 16 ulps, all positive)."""

    spline = read_spline(surface)
    net = np.asarray(spline.homogeneous, dtype=float)
    weights = net[..., 3]
    if not bool(np.all(weights > 0)):
        return None
    poles = net[..., :3] / weights[..., None]
    eps = float(np.finfo(float).eps)
    allowed = TRANSLATION_ULPS * eps * max(float(np.max(np.abs(poles))), 1e-300)
    (pu, pv), (uflat, vflat) = spline.degrees, (np.asarray(k, dtype=float) for k in spline.knots)
    for exchanged in (True, False):  # rows[i, j]: i along the curve, j along the rows
        rows, w = (poles, weights) if exchanged else (poles.transpose(1, 0, 2), weights.T)
        if float(np.max(np.abs(w - w[:, :1]))) > 16 * eps * float(np.max(w)):
            continue
        moved = rows - rows[:, :1]
        length = float(np.linalg.norm(moved[0, -1]))
        if not length > 0:
            continue
        direction = moved[0, -1] / length
        offsets = moved[0] @ direction
        if not bool(np.all(np.diff(offsets) > 0)) or float(np.max(np.abs(moved - offsets[None, :, None] * direction))) > allowed:
            continue
        curve_net = np.concatenate([rows[:, 0] * w[:, :1], w[:, :1]], axis=1)
        curve, shift = ((pu, uflat), (pv, vflat)) if exchanged else ((pv, vflat), (pu, uflat))
        return Translational((*curve, curve_net), (*shift, offsets), direction, exchanged, trsf)
    return None


def _curve_knots(curve: Any) -> list[float]:
    """The knots of a B-spline curve (a trimmed one's basis); none for other curves."""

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
