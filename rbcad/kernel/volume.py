r"""Rational trivariate B-spline (NURBS) volumes: the solid itself as one patch, what volumetric isogeometric
analysis meshes.

A volume of degrees :math:`(p, q, r)` has knot vectors :math:`U, V, W` and homogeneous rows
:math:`\tilde P_{ijk} = (w_{ijk} b_{ijk}, w_{ijk})` of shape ``(N, M, L, 4)``:

.. math:: V(u, v, s) = \frac{\sum_{ijk} N_{i,p}(u) N_{j,q}(v) N_{k,r}(s)\, w_{ijk} b_{ijk}}
                            {\sum_{ijk} N_{i,p}(u) N_{j,q}(v) N_{k,r}(s)\, w_{ijk}}

(the NURBS Book §4.6 in three parameters).  :mod:`rbcad.circles.volumes` builds rbcad's solids (cylinder, tube,
torus, ball) this way, exactly, from its circles; :mod:`rbcad.interop` hands them to splipy (``Volume``) and G+Smo
(``TensorNurbs3``).
"""

from __future__ import annotations

from typing import Any

import numpy as np

from rbcad._hazmat import bspline as _bspline
from rbcad._validate import as_parameters, as_rows, direction_knots, integer, shown
from rbcad.errors import ShapeError, ZeroDenominatorError

__all__ = ["RationalBSplineVolume"]


class RationalBSplineVolume:
    """A rational tensor-product B-spline volume in 3-D: ``degrees`` (p, q, r), ``knots`` (U, V, W), rows ``(N, M, L, 4)``."""

    __slots__ = ("_degrees", "_knots", "_rows")

    _rows: np.ndarray
    _degrees: tuple[int, int, int]
    _knots: tuple[np.ndarray, np.ndarray, np.ndarray]

    def __init__(self, degrees: Any, homogeneous: Any, knots_u: Any, knots_v: Any, knots_w: Any) -> None:
        try:
            raw = tuple(degrees)
        except TypeError:
            raw = ()
        if len(raw) != 3:
            raise ShapeError(f"degrees must be a triple (p, q, r), got {shown(degrees)}")
        p, q, r = (integer(f"degrees[{k}]", value, 1, 32) for k, value in enumerate(raw))
        rows = np.asarray(as_rows("homogeneous", homogeneous, ndim=4), dtype=float)
        if rows.shape[3] != 4:
            raise ShapeError(f"homogeneous must have shape (N, M, L, 4), got {rows.shape}")
        knots = tuple(
            direction_knots(name, values, degree, rows.shape[axis])
            for axis, (name, values, degree) in enumerate((("knots_u", knots_u, p), ("knots_v", knots_v, q), ("knots_w", knots_w, r)))
        )
        if np.all(rows[..., 3] == 0):
            raise ZeroDenominatorError("every weight is zero")
        rows.setflags(write=False)
        self._rows, self._degrees, self._knots = rows, (p, q, r), (knots[0], knots[1], knots[2])

    @property
    def homogeneous(self) -> np.ndarray:
        """The read-only ``(N, M, L, 4)`` rows."""
        return self._rows

    @property
    def degrees(self) -> tuple[int, int, int]:
        """``(p, q, r)``."""
        return self._degrees

    @property
    def knots(self) -> tuple[np.ndarray, np.ndarray, np.ndarray]:
        """The read-only knot vectors ``(U, V, W)``."""
        return self._knots

    @property
    def weights(self) -> np.ndarray:
        """The ``(N, M, L)`` weights."""
        return self._rows[..., 3].copy()

    @property
    def domain(self) -> tuple[tuple[float, float], tuple[float, float], tuple[float, float]]:
        """The parameter box, one ``(low, high)`` per direction."""
        box = [(float(u[d]), float(u[n])) for u, d, n in zip(self._knots, self._degrees, self._rows.shape[:3], strict=True)]
        return box[0], box[1], box[2]

    def homogeneous_at(self, u: Any, v: Any, w: Any) -> np.ndarray:
        """:math:`(\\tilde X, \\tilde Y, \\tilde Z, W)` on the grid ``u x v x w``: shape ``(len(u), len(v), len(w), 4)``."""
        bases = []
        for axis, t in enumerate((u, v, w)):
            low, high = self.domain[axis]
            flat, _ = as_parameters("uvw"[axis], t, low, high)
            bases.append(_bspline.dense_basis(self._degrees[axis], self._knots[axis], self._rows.shape[axis], np.atleast_1d(flat)))
        return np.einsum("ai,bj,ck,ijkd->abcd", bases[0], bases[1], bases[2], self._rows)

    def __call__(self, u: Any, v: Any, w: Any) -> np.ndarray:
        """Points :math:`V(u, v, s)` on the grid ``u x v x w``: shape ``(len(u), len(v), len(w), 3)``."""
        lifted = self.homogeneous_at(u, v, w)
        weight = lifted[..., 3]
        if np.any(weight == 0):
            raise ZeroDenominatorError("the weight is 0 on the requested grid: the volume is at infinity there")
        return lifted[..., :3] / weight[..., None]

    def __repr__(self) -> str:
        return f"RationalBSplineVolume(degrees={self._degrees}, rows={self._rows.shape[:3]})"
