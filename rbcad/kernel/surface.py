r"""Rational tensor-product Bézier surfaces, and surfaces of revolution built exactly from circles.

A surface of bidegree ``(n, m)`` has homogeneous control rows
:math:`\tilde P_{ij} = (w_{ij} b_{ij}, w_{ij})`, shape ``(n+1, m+1, 4)``:

.. math:: S(u, v) = \frac{\sum_{ij} B_i^n(u) B_j^m(v)\, w_{ij} b_{ij}}{\sum_{ij} B_i^n(u) B_j^m(v)\, w_{ij}}.

:func:`revolve` makes the exact surface of revolution of a profile
:math:`(\tilde\rho_i, \tilde z_i, w_i)` (distance from the z axis, height,
weight) about the z axis with a rational circle :math:`(\tilde c_j, \tilde s_j,
\omega_j)`: the rows are the homogeneous products

.. math:: \tilde P_{ij} = (\tilde\rho_i\tilde c_j,\ \tilde\rho_i\tilde s_j,\ \tilde z_i\omega_j,\ w_i\omega_j),

so the bidegree is (profile degree, circle degree) and the weights
:math:`w_i\omega_j` are positive when both curves' are.  Cylinders (a segment),
cones (a slanted segment), spheres (a semicircle) and tori (a full circle off
the axis) are all of this form.  :func:`implicit_certificate` checks the
implicit equation of the quadric or torus in exact Bernstein arithmetic.
"""

from __future__ import annotations

from typing import Any

import numpy as np

from rbcad._hazmat import bernstein as _bernstein
from rbcad._hazmat import bspline as _bspline
from rbcad._hazmat.exact import demands_exact, is_exact, to_float_array
from rbcad._validate import as_parameters, as_rows, direction_knots, integer, shown
from rbcad.errors import ParameterRangeError, ShapeError, ZeroDenominatorError
from rbcad.kernel.bezier import RationalBezier

__all__ = ["RationalBezierSurface", "RationalBSplineSurface", "revolve", "implicit_certificate"]


class RationalBezierSurface:
    """A rational tensor-product Bézier surface in 3-D, stored as homogeneous rows ``(n+1, m+1, 4)``."""

    __slots__ = ("_rows",)

    _rows: np.ndarray

    def __init__(self, homogeneous: Any) -> None:
        rows: np.ndarray = np.asarray(homogeneous, dtype=object if demands_exact(homogeneous) else float)
        if rows.ndim != 3 or rows.shape[2] != 4 or rows.shape[0] < 2 or rows.shape[1] < 2:
            raise ShapeError(f"homogeneous must have shape (n+1, m+1, 4) with n, m >= 1, got {rows.shape}")
        flat = as_rows("homogeneous", rows.reshape(-1, 4))
        rows = flat.reshape(rows.shape)
        if all(w == 0 for w in rows[..., 3].ravel()):
            raise ZeroDenominatorError("every weight is zero")
        rows.setflags(write=False)
        self._rows = rows

    @property
    def homogeneous(self) -> np.ndarray:
        """The read-only ``(n+1, m+1, 4)`` rows."""
        return self._rows

    @property
    def degrees(self) -> tuple[int, int]:
        """``(n, m)``: the degrees in u and in v."""
        shape: tuple[int, ...] = self._rows.shape
        return shape[0] - 1, shape[1] - 1

    @property
    def weights(self) -> np.ndarray:
        """The ``(n+1, m+1)`` weights."""
        return self._rows[..., 3].copy()

    @property
    def is_exact(self) -> bool:
        """True when the rows hold exact numbers."""
        return is_exact(self._rows)

    def homogeneous_at(self, u: Any, v: Any) -> np.ndarray:
        """:math:`(\\tilde X, \\tilde Y, \\tilde Z, W)` on the grid ``u x v``: shape ``(len(u), len(v), 4)``."""
        fu, _ = as_parameters("u", u, 0.0, 1.0)
        fv, _ = as_parameters("v", v, 0.0, 1.0)
        n, m = self.degrees
        rows = to_float_array(self._rows)
        bu = _bernstein.basis_matrix(n, fu)
        bv = _bernstein.basis_matrix(m, fv)
        return np.einsum("ai,ijk,bj->abk", bu, rows, bv)

    def __call__(self, u: Any, v: Any) -> np.ndarray:
        """Points :math:`S(u, v)` on the grid ``u x v``: shape ``(len(u), len(v), 3)``."""
        return _divided(self.homogeneous_at(u, v))

    def __repr__(self) -> str:
        n, m = self.degrees
        return f"RationalBezierSurface(degrees=({n}, {m}), {'exact' if self.is_exact else 'float'})"


class RationalBSplineSurface:
    r"""A rational tensor-product B-spline (NURBS) surface in 3-D: degrees :math:`(p, q)`, knot vectors
    :math:`U, V` and homogeneous rows :math:`\tilde P_{ij} = (w_{ij} b_{ij}, w_{ij})` of shape ``(N, M, 4)``:

    .. math:: S(u, v) = \frac{\sum_{ij} N_{i,p}(u) N_{j,q}(v)\, w_{ij} b_{ij}}{\sum_{ij} N_{i,p}(u) N_{j,q}(v)\, w_{ij}}

    (the NURBS Book eq. 4.15), on the domain :math:`[U_p, U_N] \times [V_q, V_M]`.  Float rows; each knot vector
    non-decreasing with ``N + p + 1`` (``M + q + 1``) entries, no interior knot more than :math:`p` (:math:`q`)
    times.  What OpenCascade's ``Geom_BSplineSurface`` holds (``rbcad.occ.surfaces.bspline_surface``) and what
    splipy, G+Smo and openNURBS take (:mod:`rbcad.interop`).
    """

    __slots__ = ("_degrees", "_knots", "_rows")

    _rows: np.ndarray
    _degrees: tuple[int, int]
    _knots: tuple[np.ndarray, np.ndarray]

    def __init__(self, degrees: Any, homogeneous: Any, knots_u: Any, knots_v: Any) -> None:
        try:
            p_raw, q_raw = degrees
        except (TypeError, ValueError):
            raise ShapeError(f"degrees must be a pair (p, q), got {shown(degrees)}") from None
        p, q = integer("degrees[0]", p_raw, 1, 32), integer("degrees[1]", q_raw, 1, 32)
        rows = np.asarray(as_rows("homogeneous", homogeneous, ndim=3), dtype=float)
        if rows.shape[2] != 4:
            raise ShapeError(f"homogeneous must have shape (N, M, 4), got {rows.shape}")
        knots = [direction_knots("knots_u", knots_u, p, rows.shape[0]), direction_knots("knots_v", knots_v, q, rows.shape[1])]
        if np.all(rows[..., 3] == 0):
            raise ZeroDenominatorError("every weight is zero")
        rows.setflags(write=False)
        self._rows, self._degrees, self._knots = rows, (p, q), (knots[0], knots[1])

    @classmethod
    def from_bezier(cls, surface: RationalBezierSurface) -> RationalBSplineSurface:
        """The same surface with knots :math:`0^{n+1} 1^{n+1}` and :math:`0^{m+1} 1^{m+1}`."""
        n, m = surface.degrees
        return cls((n, m), to_float_array(surface.homogeneous), [0.0] * (n + 1) + [1.0] * (n + 1), [0.0] * (m + 1) + [1.0] * (m + 1))

    @property
    def homogeneous(self) -> np.ndarray:
        """The read-only ``(N, M, 4)`` rows."""
        return self._rows

    @property
    def degrees(self) -> tuple[int, int]:
        """``(p, q)``: the degrees in u and in v."""
        return self._degrees

    @property
    def knots(self) -> tuple[np.ndarray, np.ndarray]:
        """The read-only knot vectors ``(U, V)``."""
        return self._knots

    @property
    def weights(self) -> np.ndarray:
        """The ``(N, M)`` weights."""
        return self._rows[..., 3].copy()

    @property
    def domain(self) -> tuple[tuple[float, float], tuple[float, float]]:
        """:math:`((U_p, U_N), (V_q, V_M))`."""
        (p, q), (u, v) = self._degrees, self._knots
        n, m = self._rows.shape[:2]
        return (float(u[p]), float(u[n])), (float(v[q]), float(v[m]))

    def _basis(self, axis: int, t: Any) -> np.ndarray:
        low, high = self.domain[axis]
        flat, _ = as_parameters("uv"[axis], t, low, high)
        return _bspline.dense_basis(self._degrees[axis], self._knots[axis], self._rows.shape[axis], np.atleast_1d(flat))

    def homogeneous_at(self, u: Any, v: Any) -> np.ndarray:
        """:math:`(\tilde X, \tilde Y, \tilde Z, W)` on the grid ``u x v``: shape ``(len(u), len(v), 4)``."""
        return np.einsum("ai,ijk,bj->abk", self._basis(0, u), self._rows, self._basis(1, v))

    def __call__(self, u: Any, v: Any) -> np.ndarray:
        """Points :math:`S(u, v)` on the grid ``u x v``: shape ``(len(u), len(v), 3)``."""
        return _divided(self.homogeneous_at(u, v))

    def points_at(self, u: Any, v: Any) -> np.ndarray:
        r"""Points :math:`S(u_k, v_k)` at the parameter pairs ``(u[k], v[k])`` (not a grid): shape ``(len(u), 3)``.

        At each pair only the :math:`(p + 1)(q + 1)` rows that matter are gathered (the NURBS Book A4.3, vectorised
        over the pairs): :math:`\sum_{a,b} N_{s-p+a,p}(u_k) N_{r-q+b,q}(v_k) \tilde P_{s-p+a,\,r-q+b}` with
        :math:`s, r` the knot spans of :math:`u_k, v_k`, divided by its weight.
        """
        (p, q), (knots_u, knots_v) = self._degrees, self._knots
        (u_low, u_high), (v_low, v_high) = self.domain
        fu, _ = as_parameters("u", u, u_low, u_high)
        fv, _ = as_parameters("v", v, v_low, v_high)
        fu, fv = np.atleast_1d(fu), np.atleast_1d(fv)
        if fu.shape != fv.shape:
            raise ShapeError(f"u and v must have the same length, got {fu.shape[0]} and {fv.shape[0]}")
        n, m = self._rows.shape[:2]
        spans_u = _bspline.find_spans(p, knots_u, n, fu)
        spans_v = _bspline.find_spans(q, knots_v, m, fv)
        basis_u = _bspline.basis_functions(p, knots_u, spans_u, fu)
        basis_v = _bspline.basis_functions(q, knots_v, spans_v, fv)
        rows = (spans_u - p)[:, None, None] + np.arange(p + 1)[None, :, None]
        columns = (spans_v - q)[:, None, None] + np.arange(q + 1)[None, None, :]
        local = np.take(self._rows.reshape(n * m, 4), (rows * m + columns).reshape(len(fu), -1), axis=0)  # (k, (p+1)(q+1), 4)
        products = (basis_u[:, :, None] * basis_v[:, None, :]).reshape(len(fu), 1, -1)
        return _divided(np.matmul(products, local)[:, 0])  # a flat take and a batched matmul: 7x faster than einsum

    def __repr__(self) -> str:
        (p, q), (n, m) = self._degrees, self._rows.shape[:2]
        return f"RationalBSplineSurface(degrees=({p}, {q}), rows=({n}, {m}))"


def _divided(lifted: np.ndarray) -> np.ndarray:
    """Points ``X~ / W`` of homogeneous grid values; a zero ``W`` is a point at infinity (an rbcad error)."""
    w = lifted[..., 3]
    if np.any(w == 0):
        raise ZeroDenominatorError("W(u, v) = 0 on the requested grid: the surface is at infinity there")
    return lifted[..., :3] / w[..., None]


def revolve(profile: RationalBezier, circle: RationalBezier) -> RationalBezierSurface:
    r"""The surface of revolution of ``profile`` (in the (ρ, z) half-plane) swept by the planar ``circle``.

    Parameters
    ----------
    profile : RationalBezier
        A 2-D curve whose first coordinate is the distance from the z axis
        (:math:`\rho \ge 0`) and whose second is the height.
    circle : RationalBezier
        A 2-D unit circle or arc about the origin (one Bézier span): its
        angle is the angle of revolution.
    """
    if profile.dim != 2 or circle.dim != 2:
        raise ShapeError(f"profile and circle must be 2-D curves, got d = {profile.dim} and d = {circle.dim}")
    p = profile.homogeneous
    c = circle.homogeneous
    exact = profile.is_exact and circle.is_exact
    if not exact:
        p, c = to_float_array(p), to_float_array(c)
    rows = np.empty((p.shape[0], c.shape[0], 4), dtype=object if exact else float)
    for i in range(p.shape[0]):
        for j in range(c.shape[0]):
            rows[i, j] = (p[i, 0] * c[j, 0], p[i, 0] * c[j, 1], p[i, 1] * c[j, 2], p[i, 2] * c[j, 2])
    return RationalBezierSurface(rows)


def _product_2d(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    """Bernstein coefficients of the product of two tensor-product polynomials (shapes (n+1, m+1))."""
    n1, m1 = a.shape[0] - 1, a.shape[1] - 1
    n2, m2 = b.shape[0] - 1, b.shape[1] - 1
    exact = is_exact(a) or is_exact(b)
    from math import comb

    from rbcad._hazmat.exact import ratio

    out = np.zeros((n1 + n2 + 1, m1 + m2 + 1), dtype=object if exact else float)
    if exact:
        out[...] = 0
    for i in range(n1 + 1):
        for k in range(n2 + 1):
            cu = ratio(comb(n1, i) * comb(n2, k), comb(n1 + n2, i + k), exact)
            for j in range(m1 + 1):
                for q in range(m2 + 1):
                    cv = ratio(comb(m1, j) * comb(m2, q), comb(m1 + m2, j + q), exact)
                    out[i + k, j + q] = out[i + k, j + q] + cu * cv * (a[i, j] * b[k, q])
    return out


def implicit_certificate(surface: RationalBezierSurface, kind: str, **size: Any) -> np.ndarray:
    r"""Bernstein coefficients of the implicit equation of ``kind`` on ``surface`` (all zero iff on it).

    ``kind`` and its sizes (the surface is about the z axis, base at z = 0):

    * ``"cylinder"``, ``radius``: :math:`\tilde X^2 + \tilde Y^2 - r^2W^2`
    * ``"sphere"``, ``radius``: :math:`\tilde X^2 + \tilde Y^2 + \tilde Z^2 - r^2W^2`
    * ``"cone"``, ``radius1``, ``radius2``, ``height``:
      :math:`h^2(\tilde X^2 + \tilde Y^2) - (r_1hW + (r_2 - r_1)\tilde Z)^2`
    * ``"torus"``, ``major_radius``, ``minor_radius``:
      :math:`(\tilde X^2 + \tilde Y^2 + \tilde Z^2 + (R^2 - r^2)W^2)^2 - 4R^2W^2(\tilde X^2 + \tilde Y^2)`

    Exact surfaces (with exact sizes) give exact coefficients.
    """
    needed = {
        "cylinder": ("radius",),
        "sphere": ("radius",),
        "cone": ("radius1", "radius2", "height"),
        "torus": ("major_radius", "minor_radius"),
    }
    if kind not in needed:
        raise ParameterRangeError(f"kind must be 'cylinder', 'sphere', 'cone' or 'torus', got {shown(kind)}")
    missing = [name for name in needed[kind] if name not in size]
    extra = sorted(set(size) - set(needed[kind]))
    if missing or extra:
        raise ParameterRangeError(
            f"a {kind} certificate takes the sizes {', '.join(needed[kind])}; missing {missing or 'none'}, unknown {extra or 'none'}"
        )
    rows = surface.homogeneous
    x, y, z, w = (rows[..., k] for k in range(4))
    if not surface.is_exact:
        x, y, z, w = (to_float_array(t) for t in (x, y, z, w))
    sq = _product_2d
    xy = sq(x, x) + sq(y, y)
    ww = sq(w, w)
    if kind == "cylinder":
        r = size["radius"]
        return xy - r * r * ww
    if kind == "sphere":
        r = size["radius"]
        return xy + sq(z, z) - r * r * ww
    if kind == "cone":
        r1, r2, h = size["radius1"], size["radius2"], size["height"]
        linear = r1 * h * w + (r2 - r1) * z
        return h * h * xy - sq(linear, linear)
    if kind == "torus":
        big, small = size["major_radius"], size["minor_radius"]
        inner = xy + sq(z, z) + (big * big - small * small) * ww
        return sq(inner, inner) - 4 * big * big * sq(ww, xy)
    raise ParameterRangeError(f"kind must be 'cylinder', 'sphere', 'cone' or 'torus', got {shown(kind)}")
