r"""rbcad's exact rational geometry as a nutils map, for isogeometric analysis in nutils.

nutils (the finite element library of Evalf) evaluates any function of the reference coordinates
:math:`(\xi, \eta) \in [0, 1]^2` of a topology.  :func:`nutils_geometry` writes a rational tensor-product Bézier
surface :math:`S` (:class:`~rbcad.kernel.surface.RationalBezierSurface`, homogeneous rows
:math:`(w_{ij} b_{ij}, w_{ij})`) as that function, exactly:

.. math:: x(\xi, \eta) = \frac{\sum_{ij} B_i^n(\xi) B_j^m(\eta)\, w_{ij} b_{ij}}{W(\xi, \eta)}, \qquad
          W(\xi, \eta) = \sum_{ij} B_i^n(\xi) B_j^m(\eta)\, w_{ij},

with :math:`B_i^n(t) = \binom{n}{i} t^i (1 - t)^{n - i}`: no sampling, no fit, so the domain's boundary is the
circle itself on every refinement of the topology.

The isogeometric (NURBS) space on a refined topology: insert knots into the geometry's spline space, giving
B-splines :math:`\hat N_k` of degree :math:`p \ge (n, m)` and the weight function's new coefficients
:math:`\hat w_k > 0` (:math:`W = \sum_k \hat N_k \hat w_k`).  The NURBS basis functions are
:math:`R_k = \hat N_k \hat w_k / W`, so their span is :math:`\{\hat N_k\} / W`: :func:`nurbs_basis` is nutils' own
spline basis of the topology divided by :math:`W`, which spans the same space without computing :math:`\hat w_k`.
"""

from __future__ import annotations

from math import comb
from typing import Any

import numpy as np

from rbcad._validate import shown
from rbcad.errors import ParameterRangeError, ShapeError
from rbcad.kernel.surface import RationalBezierSurface

__all__ = ["nutils_geometry", "nurbs_basis"]


def _bernstein(degree: int, t: Any) -> list[Any]:
    return [comb(degree, i) * t**i * (1 - t) ** (degree - i) for i in range(degree + 1)]


def nutils_geometry(surface: RationalBezierSurface, coordinates: Any, dims: int = 2) -> tuple[Any, Any]:
    r"""The map :math:`x(\xi, \eta)` of ``surface`` and its weight :math:`W(\xi, \eta)`, as nutils functions.

    Parameters
    ----------
    surface : RationalBezierSurface
        All weights positive (so :math:`W > 0` on the whole domain).
    coordinates : nutils.function.Array
        The topology's reference coordinates, shape ``(2,)`` in :math:`[0, 1]^2` (the ``geom`` of
        ``nutils.mesh.rectilinear([numpy.linspace(0, 1, k + 1)] * 2)``).
    dims : int
        2 for a planar domain (the surface must lie in :math:`z = 0`), 3 for a surface in space.

    Returns
    -------
    x, W : nutils.function.Array
        ``x`` of shape ``(dims,)`` and the scalar weight ``W``.

    Raises
    ------
    ShapeError
        ``surface`` is not a ``RationalBezierSurface``, or ``dims=2`` and it leaves the plane :math:`z = 0`.
    ParameterRangeError
        ``dims`` is not 2 or 3, or a weight is not positive.
    """
    if not isinstance(surface, RationalBezierSurface):
        raise ShapeError(f"surface must be a RationalBezierSurface, got {type(surface).__name__}")
    if dims not in (2, 3):
        raise ParameterRangeError(f"dims must be 2 or 3, got {shown(dims)}")
    rows = np.asarray(surface.homogeneous, dtype=float)
    if np.any(rows[..., 3] <= 0):
        raise ParameterRangeError(f"every weight of surface must be > 0 for a nutils geometry, got minimum {rows[..., 3].min()!r}")
    if dims == 2 and np.any(rows[..., 2] != 0):
        raise ShapeError("dims=2 needs a surface in the plane z = 0; pass dims=3 for a surface in space")
    n, m = surface.degrees
    bu, bv = _bernstein(n, coordinates[0]), _bernstein(m, coordinates[1])
    numerator: Any = 0
    weight: Any = 0
    for i in range(n + 1):
        for j in range(m + 1):
            numerator = numerator + (bu[i] * bv[j]) * rows[i, j, :dims]
            weight = weight + (bu[i] * bv[j]) * rows[i, j, 3]
    return numerator / weight, weight


def nurbs_basis(topology: Any, degree: int, weight: Any) -> Any:
    r"""The NURBS basis of ``degree`` on ``topology`` for the geometry of weight ``W``: nutils' spline basis / W.

    ``degree`` must be at least the geometry's degrees for the space to be isoparametric (it then contains the
    geometry's own functions :math:`B_i^n B_j^m w_{ij} / W`).
    """
    if not isinstance(degree, int | np.integer) or degree < 1:
        raise ParameterRangeError(f"degree must be an integer >= 1, got {shown(degree)}")
    return topology.basis("spline", degree=int(degree)) / weight
