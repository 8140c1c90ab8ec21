r"""Which conic is a rational curve?  Ellipses, parabolas and hyperbolas, exactly (pure maths, no OpenCascade).

A rational quadratic piece is always a conic: with homogeneous control rows :math:`R_0, R_1, R_2`
(:math:`(w_i x_i, w_i y_i, w_i)` in the curve's plane) independent, the point
:math:`X(t) = \sum_i R_i B_i^2(t)` has, in the frame of the three rows, the coordinates
:math:`\tau = M^{-1}X = (B_0^2, B_1^2, B_2^2) = ((1-t)^2,\ 2t(1-t),\ t^2)`, which satisfy

.. math:: \tau_1^2 - 4\,\tau_0\tau_2 = 0 ,
   \qquad\text{so}\qquad X^{\mathsf T} Q X = 0, \quad Q = M^{-\mathsf T} D\, M^{-1}, \quad
   D = \begin{pmatrix} 0 & 0 & -2 \\ 0 & 1 & 0 \\ -2 & 0 & 0 \end{pmatrix}

(NURBS Book §7.5 in matrix form: the conic through :math:`P_0, P_2`, tangent to :math:`P_0P_1` and
:math:`P_2P_1`, with the weights inside the rows).  The columns of :math:`M` are first scaled to unit
length, :math:`M = NS`, so :math:`Q = N^{-\mathsf T}(S^{-1}DS^{-1})N^{-1}` with the two entries of
:math:`S^{-1}DS^{-1}` formed from logarithms and divided by the larger (no overflow at any weight).

A piece of degree :math:`n > 2` is a conic when some symmetric :math:`Q \ne 0` makes every one of the
:math:`2n+1` Bernstein coefficients of :math:`X(t)^{\mathsf T}QX(t)` vanish (product formula
:math:`B_i^nB_j^n = \binom ni\binom nj/\binom{2n}{i+j}B^{2n}_{i+j}`): :math:`2n+1` linear equations in
the six entries of :math:`Q`, solved by the null vector of their SVD (each equation divided by the sum of
the absolute values of its terms).  That covers degree-elevated quadratics and every rational
reparametrization of a conic (rbcad's circles of degree 3..12, and their affine images, ellipses).

**The independent check** (like the one of :func:`rbcad.analysis.recognize.classify_circle`): whatever proposed
:math:`Q`, the curve is on it only if on every Bézier piece each coefficient :math:`c_k` of
:math:`X^{\mathsf T}QX` (with :math:`\|Q\|_F = 1`) is at most ``tol`` of
:math:`\sum_{i+j=k}\binom ni\binom nj/\binom{2n}{k}\,|R_i|^{\mathsf T}J\,|R_j|` (:math:`J` all ones: every entry of
:math:`Q` is known only to a fraction of its norm), the terms of its own rows (and, in 3-D, every row is in the
plane to ``10 * tol`` of its size).  (A residual :math:`\rho` allows a distance from the conic of a few
:math:`\rho` of the curve's size: the quarter ellipse of a 1000-piece spline with one weight moved by 1 % is
off by 2.5e-8 of its size and leaves 7.6e-9, so ``tol``, not ``10 * tol`` as for the circle's fitted centre.)
Rows are first
reparametrized by :math:`R_i \to \rho^i R_i` (Möbius, the same curve) so that the end rows have equal
norms, then divided by the largest: a piece whose rows then still span more than 1e150 cannot be judged
in float64 (the products underflow) and is no conic for this test.

**Classification** of :math:`Q = \begin{pmatrix} Q_2 & q \\ q^{\mathsf T} & F\end{pmatrix}` in a frame
where the curve's control points have half-size 1 (eigenvalues :math:`|\lambda_1| \ge |\lambda_2|` of
:math:`Q_2`, eigenvectors :math:`v_1, v_2`):

* :math:`|\lambda_2| \le \text{tol}\,|\lambda_1|` (discriminant :math:`B^2 - 4AC = -4\lambda_1\lambda_2 \approx 0`):
  a **parabola**.  With :math:`x = s v_1 + t v_2`, :math:`q_i = q\cdot v_i`:
  :math:`\lambda_1(s - s_0)^2 = -2q_2(t - t_0)`, :math:`s_0 = -q_1/\lambda_1`,
  :math:`t_0 = (q_1^2/\lambda_1 - F)/(2q_2)`; vertex :math:`s_0v_1 + t_0v_2`, axis
  :math:`-\operatorname{sign}(\lambda_1q_2)\,v_2` (the way it opens), focal length :math:`f = |q_2/(2\lambda_1)|`.
* otherwise centre :math:`c = -Q_2^{-1}q`, :math:`g = -(F + q\cdot c)`, :math:`y^{\mathsf T}Q_2\,y = g`
  for :math:`y = x - c`; along :math:`v_i` the squared semi-axis is :math:`g/\lambda_i`.  Both positive: an
  **ellipse** (``axes[0]`` the major axis); of opposite signs: a **hyperbola** (``axes[0]`` the transverse
  axis, through the vertices, ``semi_axes = [a, b]`` of :math:`u^2/a^2 - v^2/b^2 = 1`).

The circle is the ellipse with equal semi-axes; :func:`rbcad.analysis.recognize.classify_circle` stays
the authority on circles (``rbcad check`` asks for the conic only when that says ``not_circle``).  A conic
whose smallest length (semi-axis, or focal length) is below :math:`\sqrt{4\varepsilon/\text{tol}}` of the
half-size is degenerate for this test (a pair of lines or a segment within float64: its parameters are not
determined to ``tol``), and so is a straight curve.
"""

from __future__ import annotations

import math
from dataclasses import asdict, dataclass
from typing import Any

import numpy as np

from rbcad._validate import relative_tolerance
from rbcad.constants import CHECK_TOLERANCE
from rbcad.errors import ShapeError
from rbcad.kernel.curve import RationalCurve

__all__ = ["ConicFit", "classify_conic"]

Vector = tuple[float, float, float]

#: Rows (after the Möbius balance) spanning more than this ratio cannot be judged: their products underflow.
_SPAN = 1e150
_EPS = float(np.finfo(float).eps)


@dataclass(frozen=True)
class ConicFit:
    """The conic a curve lies on (lengths in the curve's units, points and directions in 3-D).

    ``kind`` is ``"ellipse"``, ``"parabola"``, ``"hyperbola"`` or ``"none"`` (then ``reason`` says why).
    Ellipse and hyperbola: ``center``, ``axes`` (unit major / transverse, then minor / conjugate) and
    ``semi_axes`` ``[a, b]``.  Parabola: ``vertex``, ``axes`` (unit axis pointing inside the parabola,
    then the tangent at the vertex) and ``focal_length``.  ``residual``: the largest Bernstein coefficient
    of the conic's equation relative to its own terms (the independent check; ``None`` when none fits).
    """

    kind: str
    center: Vector | None = None
    axes: tuple[Vector, Vector] | None = None
    semi_axes: tuple[float, float] | None = None
    vertex: Vector | None = None
    focal_length: float | None = None
    residual: float | None = None
    reason: str | None = None

    def as_dict(self) -> dict[str, Any]:
        """The fields as a dict for JSON (the tuples are written as arrays)."""
        return asdict(self)


def _none(reason: str, residual: float | None = None) -> ConicFit:
    return ConicFit("none", residual=residual if residual is not None and math.isfinite(residual) else None, reason=reason)


def _frame(curve: RationalCurve, rows: np.ndarray, tol: float) -> tuple[np.ndarray, np.ndarray, np.ndarray, np.ndarray] | str:
    r"""``(origin, u, v, normal)`` of the curve's plane (3-D), or the reason it has none.

    As :func:`rbcad.analysis.measures.plane_of`: the plane :math:`n\cdot x = d` is the null vector of the
    ``(N, 4)`` rows (SVD), the weights scaled by their largest and the three coordinates by one common
    factor, their largest (so that a coordinate that is zero up to rounding, a curve in ``z = 1e-205``, is not
    magnified into the normal).  Planar when the smallest singular value is at most ``tol`` of the largest.
    """
    if curve.dim == 2:
        return np.zeros(3), np.array([1.0, 0.0, 0.0]), np.array([0.0, 1.0, 0.0]), np.array([0.0, 0.0, 1.0])
    flat = rows.reshape(-1, 4)
    top = np.max(np.abs(flat), axis=0)
    scale = np.array([np.max(top[:3])] * 3 + [top[3]])
    scale[scale == 0] = 1.0
    padded = np.concatenate([flat / scale, np.zeros((max(0, 4 - flat.shape[0]), 4))])  # at least 4 rows: 4 right singular vectors
    _, sigma, vt = np.linalg.svd(padded, full_matrices=False)
    if sigma[-1] > tol * sigma[0]:
        return f"not planar: its homogeneous rows span 4 dimensions (relative singular value {sigma[-1] / sigma[0]:.3g} > {tol:g})"
    plane = vt[-1] / scale
    length = float(_norms(plane[:3]))
    if not length > 0:
        return "a degenerate curve (its rows give no plane)"
    plane = plane / length
    normal, origin = plane[:3], -plane[3] * plane[:3]
    # the plane condition n.(X~ - o w) = 0 on every row, against the row's size |X~| + |w| (|o| + e), e the half-size of the points
    finite = flat[:, 3] != 0
    points = flat[finite, :3] / flat[finite, 3:]
    extent = float(np.max(np.ptp(points, axis=0))) / 2 if points.shape[0] else 0.0
    height = flat[:, :3] @ normal - flat[:, 3] * float(origin @ normal)
    terms = _norms(flat[:, :3]) + np.abs(flat[:, 3]) * (float(_norms(origin)) + extent)
    if np.any(np.abs(height) > 10 * tol * terms):
        return "not planar: a control row is off the plane of the others by more than the tolerance"
    helper = np.eye(3)[int(np.argmin(np.abs(normal)))]
    u = np.cross(normal, helper)
    u /= _norms(u)
    return origin, u, np.cross(normal, u), normal


def _norms(rows: np.ndarray) -> np.ndarray:
    """Euclidean norms along the last axis without overflow or underflow (each vector divided by its largest entry first)."""
    top = np.max(np.abs(rows), axis=-1)
    safe = np.where(top > 0, top, 1.0)
    return top * np.linalg.norm(rows / safe[..., None], axis=-1)


def _balanced(rows: np.ndarray) -> np.ndarray:
    r"""Each piece reparametrized by :math:`R_i \to \rho^iR_i` with :math:`|R_0| = |R_n|`, then divided by its largest row.

    ``rows``: ``(m, n+1, 3)``; computed from logarithms of the row norms (no overflow).  Zero rows stay zero.
    """
    n = rows.shape[1] - 1
    norms = _norms(rows)
    with np.errstate(divide="ignore"):
        logs = np.log(norms)
    log_rho = (logs[:, :1] - logs[:, -1:]) / n
    level = logs + np.arange(n + 1)[None, :] * log_rho
    level -= np.max(np.where(norms > 0, level, -np.inf), axis=1, keepdims=True)
    factor = np.where(norms > 0, np.exp(level) / np.where(norms > 0, norms, 1.0), 0.0)
    return rows * factor[:, :, None]


def _log_binomials(n: int) -> np.ndarray:
    r""":math:`\log\binom ni`, ``i = 0..n``, as cumulative sums of :math:`\log((n - i + 1)/i)` (no overflow at any degree)."""
    steps = np.log(np.arange(n, 0, -1, dtype=float)) - np.log(np.arange(1, n + 1, dtype=float))
    return np.concatenate([[0.0], np.cumsum(steps)])


def _products(a: np.ndarray, b: np.ndarray) -> np.ndarray:
    r"""Bernstein coefficients of the products of ``(m, n+1)`` degree-``n`` polynomials, piece by piece: ``(m, 2n+1)``.

    :math:`c_k = \sum_{i+j=k} \binom ni\binom nj/\binom{2n}{k}\,a_ib_j`; the anti-diagonal sums of the
    ``(n+1, n+1)`` products by the skew trick (each row shifted by its index, then summed over the rows).
    """
    m, size = a.shape
    n = size - 1
    lb, lb2 = _log_binomials(n), _log_binomials(2 * n)
    i = np.arange(size)
    weights = np.exp(lb[:, None] + lb[None, :] - lb2[i[:, None] + i[None, :]])
    grid = a[:, :, None] * b[:, None, :] * weights
    padded = np.concatenate([grid, np.zeros((m, size, size))], axis=2).reshape(m, -1)[:, : size * (2 * size - 1)]
    return padded.reshape(m, size, 2 * size - 1).sum(axis=1)


#: The six entries of a symmetric 3x3 Q, as (row, column, multiplicity in X^T Q X).
_PAIRS = ((0, 0, 1.0), (0, 1, 2.0), (1, 1, 1.0), (0, 2, 2.0), (1, 2, 2.0), (2, 2, 1.0))


def _residuals(rows: np.ndarray, q: np.ndarray) -> np.ndarray:
    r"""Per piece, the largest :math:`|c_k|` over its own terms, :math:`c_k` the Bernstein coefficients of :math:`X^{\mathsf T}QX`.

    ``rows``: ``(m, n+1, 3)``, ``q`` of unit Frobenius norm; returns ``(m,)`` (``inf`` where a value is not finite).
    The terms of :math:`c_k` are :math:`\sum_{ab}|X_a||X_b|` at :math:`k` (the product formula on absolute values):
    every entry of ``q`` is known only to a fraction of its norm, so an entry that is zero up to rounding (a circle's
    off-diagonal ones) must not make a coefficient that vanishes by structure look large; each coefficient is still
    judged by its own rows, which is what catches extreme weights.
    """
    c = np.sum([f * q[a, b] * _products(rows[..., a], rows[..., b]) for a, b, f in _PAIRS], axis=0)
    s = np.sum([f * _products(np.abs(rows[..., a]), np.abs(rows[..., b])) for a, b, f in _PAIRS], axis=0)
    with np.errstate(divide="ignore", invalid="ignore"):
        ratio = np.where(s > 0, np.abs(c) / np.where(s > 0, s, 1.0), np.where(c == 0, 0.0, np.inf))
    ratio = np.where(np.isfinite(ratio), ratio, np.inf)
    return np.max(ratio, axis=1)


def _quadratic_conic(rows: np.ndarray) -> np.ndarray | None:
    r""":math:`Q = N^{-\mathsf T}(S^{-1}DS^{-1})N^{-1}` of one quadratic piece (``(3, 3)`` rows), or None if the rows are dependent."""
    norms = _norms(rows)
    if np.any(norms == 0):
        return None
    unit = (rows / norms[:, None]).T  # N: the rows as unit columns
    if abs(float(np.linalg.det(unit))) <= 64 * _EPS:
        return None
    inverse = np.linalg.inv(unit)
    la = -(math.log(norms[0]) + math.log(norms[2]))  # the tau0 tau2 entry, -2 / (s0 s2)
    lb = -2 * math.log(norms[1])  # the tau1^2 entry, 1 / s1^2
    top = max(la, lb)
    a, b = math.exp(la - top), math.exp(lb - top)
    middle = np.array([[0.0, 0.0, -2 * a], [0.0, b, 0.0], [-2 * a, 0.0, 0.0]])
    return inverse.T @ middle @ inverse


def _null_conic(rows: np.ndarray) -> np.ndarray:
    r"""The symmetric :math:`Q` whose :math:`X^{\mathsf T}QX` has the smallest Bernstein coefficients on the ``(m, n+1, 3)`` rows
    (null vector of the stacked equations, each scaled by its own terms)."""
    columns = np.stack([f * _products(rows[..., a], rows[..., b]).ravel() for a, b, f in _PAIRS], axis=1)
    scale = np.sum([f * _products(np.abs(rows[..., a]), np.abs(rows[..., b])).ravel() for a, b, f in _PAIRS], axis=0)
    keep = scale > 0
    _, _, vt = np.linalg.svd(columns[keep] / scale[keep, None], full_matrices=False)
    xx, xy, yy, xw, yw, ww = vt[-1]
    return np.array([[xx, xy, xw], [xy, yy, yw], [xw, yw, ww]])


def _candidate(rows: np.ndarray) -> np.ndarray | None:
    """The conic proposed by ``(m, n+1, 3)`` rows, normalized to unit Frobenius norm: one quadratic piece in closed
    form, otherwise the null vector of every piece's equations (a spline of short arcs: all of them, not the first
    arc alone, determine the conic)."""
    q = _quadratic_conic(rows[0]) if rows.shape[:2] == (1, 3) else _null_conic(rows)
    if q is None or not np.all(np.isfinite(q)):
        return None
    size = float(np.linalg.norm(q))
    return q / size if size > 0 else None


def _lift(point: np.ndarray, frame: tuple[np.ndarray, ...], centre: np.ndarray, size: float) -> Vector:
    origin, u, v, _ = frame
    x, y = centre + size * point
    return tuple(float(c) + 0.0 for c in origin + x * u + y * v)  # type: ignore[return-value]


def _axes(d: np.ndarray, frame: tuple[np.ndarray, ...], signed: bool) -> tuple[Vector, Vector]:
    """The in-plane direction ``d`` in 3-D (unit; its largest component positive unless ``signed``), then the unit normal × it
    (its largest component positive)."""
    _, u, v, normal = frame
    first = d[0] * u + d[1] * v
    first = first / _norms(first)
    if not signed and first[int(np.argmax(np.abs(first)))] < 0:  # the axis of an ellipse or hyperbola has no preferred sign
        first = -first
    second = np.cross(normal, first)
    if second[int(np.argmax(np.abs(second)))] < 0:  # the plane's normal has no preferred sign either
        second = -second

    def clean(x: np.ndarray) -> Vector:
        return tuple(float(c) + 0.0 for c in x)  # type: ignore[return-value]

    return clean(first), clean(second)


def _classify(q: np.ndarray, frame: tuple[np.ndarray, ...], centre: np.ndarray, size: float, tol: float, residual: float) -> ConicFit:
    """Kind and parameters of the normalized conic ``q`` (frame of half-size 1, lengths scaled back by ``size``)."""
    shortest = math.sqrt(4 * _EPS / tol)
    q2, lin, f = q[:2, :2], q[:2, 2], float(q[2, 2])
    lam, vec = np.linalg.eigh(q2)
    order = np.argsort(-np.abs(lam))
    lam, vec = lam[order], vec[:, order]
    degenerate = "a degenerate conic (a pair of lines or a segment within float64: {what} of the curve's size)"
    if abs(lam[1]) <= tol * abs(lam[0]):
        v1, v2 = vec[:, 0], vec[:, 1]
        q1, q2_ = float(lin @ v1), float(lin @ v2)
        focal = abs(q2_ / (2 * lam[0])) if q2_ != 0 else math.inf
        if not shortest <= focal < 1 / tol:
            return _none(degenerate.format(what=f"focal length not in [{shortest:.2g}, {1 / tol:.2g}]"), residual)
        s0 = -q1 / lam[0]
        t0 = (q1 * q1 / lam[0] - f) / (2 * q2_)
        axis = -math.copysign(1.0, lam[0] * q2_) * v2
        return ConicFit(
            "parabola",
            vertex=_lift(s0 * v1 + t0 * v2, frame, centre, size),
            axes=_axes(axis, frame, signed=True),
            focal_length=float(focal * size),
            residual=residual,
        )
    c = -np.linalg.solve(q2, lin)
    g = -(f + float(lin @ c))
    squares = g / lam
    if np.all(squares > 0):
        kind = "ellipse"
        order = np.argsort(-squares)
        semi = np.sqrt(squares[order])
        axis = vec[:, order[0]]
    elif np.all(squares < 0) or g == 0:
        return _none("an imaginary or degenerate conic (no real ellipse or hyperbola through the rows)", residual)
    else:
        kind = "hyperbola"
        real = int(np.argmax(squares))
        semi = np.sqrt(np.abs(np.array([squares[real], squares[1 - real]])))
        axis = vec[:, real]
    if float(np.min(semi)) < shortest:
        return _none(degenerate.format(what=f"a semi-axis below {shortest:.2g}"), residual)
    return ConicFit(
        kind,
        center=_lift(c, frame, centre, size),
        axes=_axes(axis, frame, signed=False),
        semi_axes=(float(semi[0] * size), float(semi[1] * size)),
        residual=residual,
    )


def classify_conic(curve: Any, tol: float = CHECK_TOLERANCE) -> ConicFit:
    r"""The conic a 2-D or 3-D :class:`~rbcad.RationalBezier` / :class:`~rbcad.RationalBSpline` lies on, exactly, or why none.

    Steps (formulas in the module docstring): the plane of the homogeneous rows (SVD, relative ``tol``,
    as :func:`rbcad.analysis.measures.plane_of`) and 2-D rows
    :math:`((\tilde X - ow)\cdot u,\ (\tilde X - ow)\cdot v,\ w)` in a frame where the control points
    have half-size 1; a straight curve (rows of rank 2 to ``tol``) is none; the conic (closed form for one
    quadratic piece, else the null vector of all the pieces' Bernstein equations); the independent check on
    every piece (failing it: is each piece a conic alone? then "pieces of different conics"); the kind by the
    discriminant, then centre, axes and semi-axes, or vertex, axis and focal length.

    Parameters
    ----------
    curve : RationalBezier or RationalBSpline
        In 2-D or 3-D (float or exact rows; computed in float64).
    tol : float
        Relative tolerance (:data:`rbcad.constants.CHECK_TOLERANCE`): of the plane, of the discriminant
        for a parabola, and of each Bernstein coefficient against its own terms.

    Returns
    -------
    ConicFit
        ``kind`` ``"none"`` with a ``reason`` for: not planar, a straight line, ``degree N, not a conic``,
        ``pieces of different conics``, degenerate conics, rows beyond float64's range.

    Raises
    ------
    ShapeError
        Not an rbcad curve, or not 2-D / 3-D.
    """
    if not isinstance(curve, RationalCurve):
        raise ShapeError(f"classify_conic needs a RationalBezier or RationalBSpline, got {type(curve).__name__}")
    if curve.dim not in (2, 3):
        raise ShapeError(f"classify_conic needs a 2-D or 3-D curve, this one has d = {curve.dim}")
    relative_tolerance("tol", tol, 1e-3)
    pieces = np.stack([np.asarray(p.float_homogeneous, dtype=float) for p in curve.beziers()])  # (m, n+1, d+1)
    m, size_rows, _ = pieces.shape
    n = size_rows - 1
    if not np.all(np.isfinite(pieces)):
        return _none("a control row is not finite")
    if curve.dim == 2:
        pieces = np.concatenate([pieces[..., :2], np.zeros(pieces.shape[:2] + (1,)), pieces[..., 2:]], axis=2)
    frame = _frame(curve, pieces, tol)
    if isinstance(frame, str):
        return _none(frame)
    placed = _rows_in_plane(pieces, frame, tol)
    if isinstance(placed, str):
        return _none(placed)
    rows, centre, size = placed
    return _conic_of_rows(rows, frame, centre, size, tol, (m, n))


def _rows_in_plane(pieces: np.ndarray, frame: Any, tol: float) -> tuple[np.ndarray, np.ndarray, float] | str:
    """The pieces' 2-D homogeneous rows in the plane ``frame``, centred and scaled so that the control points have
    half-size 1, with that centre and size; or the reason there is no conic (no finite point, a straight line...)."""
    origin, u, v, _ = frame
    rel = pieces[..., :3] - pieces[..., 3:] * origin
    flat = np.stack([rel @ u, rel @ v, pieces[..., 3]], axis=-1)  # (m, n+1, 3): (x w, y w, w) in the plane
    w = flat[..., 2]
    finite = np.abs(w) > 0
    if not np.any(finite):
        return "every control row is a point at infinity"
    points = flat[..., :2][finite] / w[finite][:, None]
    low, high = points.min(axis=0), points.max(axis=0)
    centre = (low + high) / 2
    size = float(np.max(high - low)) / 2
    if not (math.isfinite(size) and size > 0):
        return "a degenerate curve (all its control points coincide)"
    rows = np.stack([(flat[..., 0] - w * centre[0]) / size, (flat[..., 1] - w * centre[1]) / size, w], axis=-1)
    projective = rows.reshape(-1, 3)
    lengths = _norms(projective)
    if np.any(lengths == 0):
        return "a control row is zero (no point, not even at infinity)"
    sigma = np.linalg.svd(projective / lengths[:, None], compute_uv=False)  # each row a projective point: rank 2 = on one line
    if sigma[-1] <= tol * sigma[0]:
        return "a straight line (its control points, and directions at infinity, are collinear)"
    return rows, centre, size


def _conic_of_rows(rows: np.ndarray, frame: Any, centre: np.ndarray, size: float, tol: float, shape: tuple[int, int]) -> ConicFit:
    """The conic through every piece of ``rows`` (``m`` pieces of degree ``n``), checked on each, classified."""
    m, n = shape
    rows = _balanced(rows)
    norms = _norms(rows)
    if np.any(norms[norms > 0] < 1 / _SPAN) or np.any(norms == 0):
        return _none(f"weights of ratio beyond {_SPAN:.0e} (a zero control row, or products that underflow float64): not decidable")
    q = _candidate(rows)
    if q is None:
        return _none("a degenerate quadratic (its rows are dependent)" if (m, n) == (1, 2) else f"degree {n}, not a conic (no conic fits)")
    residual = _residuals(rows, q)
    worst = float(np.max(residual))
    if worst <= tol:
        return _classify(q, frame, centre, size, tol, worst)
    if m > 1:  # is each piece a conic of its own?
        own = [_candidate(rows[i : i + 1]) for i in range(m)]
        alone = [o is not None and float(_residuals(rows[i : i + 1], o)[0]) <= tol for i, o in enumerate(own)]
        if all(alone):
            bad = int(np.argmax(residual > tol))
            return _none(
                f"pieces of different conics (each of the {m} pieces is on a conic, not all on one: piece {bad + 1} is off)", worst
            )
        bad = alone.index(False)
        return _none(f"degree {n}, not a conic (piece {bad + 1} of {m} is on none)", worst)
    return _none(f"degree {n}, not a conic: the best conic's equation leaves {worst:.2e} of its terms", worst)
