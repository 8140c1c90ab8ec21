r"""rbcad curves and surfaces as splipy objects, and GoTools ``.g2`` files through splipy's own writer.

splipy (SINTEF's spline library, used by the isogeometric solver IFEM) stores a rational spline in projective
coordinates, exactly as rbcad does: a curve of degree :math:`p` is ``Curve(BSplineBasis(p + 1, knots), rows,
rational=True)`` with rows :math:`(w_i x_i, w_i y_i[, w_i z_i], w_i)`, and

.. math:: C(t) = \frac{\sum_i N_{i,p}(t)\, w_i P_i}{\sum_i N_{i,p}(t)\, w_i},

the same NURBS (the NURBS Book eq. 4.1).  So :func:`to_splipy` copies rows and knots unchanged, to the bit; a
Bézier is the B-spline with knots :math:`0^{p+1} 1^{p+1}`; a tensor-product surface
``RationalBezierSurface`` or ``RationalBSplineSurface`` (a face of an all-NURBS solid:
``rbcad.occ.patches``) becomes ``Surface(basis_u, basis_v, rows)`` with u running fastest in splipy's list of
control points; a ``RationalBSplineVolume`` (rbcad's solids as one trivariate patch) becomes ``Volume`` the same
way.  Equal weights make a non-rational splipy object (what splipy itself builds for polynomials).

:func:`write_g2` writes through ``splipy.io.G2``, atomically.  splipy's writer formats every number with
``%.16g``: 16 significant digits, one short of the 17 that give every double back (pinned by
``tests/test_interop_splipy.py::test_trap_splipy_g2_writes_16_significant_digits``), so a ``.g2`` file read back
evaluates within a few ulps of rbcad's curve, not to the bit; and it appends ``.g2`` to a file name without it
(``test_trap_splipy_g2_appends_its_suffix``), so the atomic write lets it write beside its temporary file.
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any

import numpy as np

from rbcad._validate import shown
from rbcad.errors import ParameterRangeError, ShapeError
from rbcad.interop._nurbs import as_bspline, as_bspline_surface
from rbcad.kernel.bezier import RationalBezier
from rbcad.kernel.bspline import RationalBSpline
from rbcad.kernel.surface import RationalBezierSurface, RationalBSplineSurface
from rbcad.kernel.volume import RationalBSplineVolume

__all__ = ["to_splipy", "write_g2", "read_g2"]


def _splipy() -> Any:
    try:
        import splipy
    except ImportError as exc:  # an optional extra
        raise ShapeError("splipy is not installed: pip install 'rbcad[iga]'") from exc
    return splipy


def _rational(rows: np.ndarray) -> bool:
    weights = rows[..., -1]
    return bool(np.any(weights != weights.flat[0]) or weights.flat[0] != 1)


def to_splipy(obj: Any) -> Any:
    """A ``splipy.Curve`` (from a 2-D or 3-D :class:`~rbcad.RationalBezier` / :class:`~rbcad.RationalBSpline`), a
    ``splipy.Surface`` (from a ``RationalBezierSurface`` or ``RationalBSplineSurface``) or a ``splipy.Volume`` (from a
    :class:`~rbcad.kernel.volume.RationalBSplineVolume`, :mod:`rbcad.circles.volumes`): the same rows and knots.

    Raises
    ------
    ShapeError
        ``obj`` is none of these, or splipy is not installed.
    """
    splipy = _splipy()
    if isinstance(obj, RationalBezier | RationalBSpline):
        if obj.dim not in (2, 3):
            raise ShapeError(f"splipy holds 2-D and 3-D curves; this one has d = {obj.dim}")
        spline = as_bspline(obj)
        rows = np.asarray(spline.float_homogeneous, dtype=float)
        basis = splipy.BSplineBasis(spline.degree + 1, np.asarray(spline.knots, dtype=float))
        rational = _rational(rows)
        return splipy.Curve(basis, rows if rational else rows[:, :-1] / rows[:, -1:], rational=rational)
    if isinstance(obj, RationalBezierSurface | RationalBSplineSurface | RationalBSplineVolume):
        tensor = as_bspline_surface(obj) if isinstance(obj, RationalBezierSurface) else obj
        rows = np.asarray(tensor.homogeneous, dtype=float)  # (N, M[, L], 4)
        rational = _rational(rows)
        bases = [splipy.BSplineBasis(k + 1, np.asarray(knots, dtype=float)) for k, knots in zip(tensor.degrees, tensor.knots, strict=True)]
        points = rows if rational else rows[..., :-1] / rows[..., -1:]
        flat = points.transpose(*reversed(range(len(bases))), len(bases)).reshape(-1, points.shape[-1])  # u runs fastest
        return (splipy.Surface if len(bases) == 2 else splipy.Volume)(*bases, flat, rational=rational)
    raise ShapeError(
        f"to_splipy takes an rbcad curve, RationalBezierSurface, RationalBSplineSurface or RationalBSplineVolume, got {type(obj).__name__}"
    )


def write_g2(objects: Any, path: str | os.PathLike[str]) -> Path:
    """Write rbcad curves and surfaces (one, or a list) to a GoTools ``.g2`` file with splipy's writer, atomically.

    Raises
    ------
    ParameterRangeError
        Nothing to write.
    ShapeError, WriteError
        An object splipy cannot hold; the file cannot be written (nothing is left half-written).
    """
    from rbcad._files import atomic_path

    items = list(objects) if isinstance(objects, list | tuple) else [objects]
    if not items:
        raise ParameterRangeError("objects must hold at least one curve or surface, got none")
    converted = [to_splipy(item) for item in items]
    from splipy.io import G2

    with atomic_path(path) as temporary:
        # splipy's G2 appends ".g2" to a name that lacks it (pinned): it writes beside the temporary file, then moves in
        beside = Path(str(temporary) + ".g2")
        try:
            with G2(str(beside)) as writer:
                writer.write(converted)
            os.replace(beside, temporary)
        finally:
            beside.unlink(missing_ok=True)
    return Path(path)


def read_g2(path: str | os.PathLike[str]) -> list[Any]:
    """The splipy objects of a ``.g2`` file, read by splipy's own reader (``splipy.io.G2``).

    Raises
    ------
    ParameterRangeError
        ``path`` does not end in ``.g2`` (splipy would read ``path + ".g2"`` instead) or is not a file.
    """
    _splipy()
    name = os.fspath(path)
    if not name.endswith(".g2"):
        raise ParameterRangeError(f"path must name a .g2 file (splipy reads NAME + '.g2' otherwise), got {shown(name)}")
    if not Path(name).is_file():
        raise ParameterRangeError(f"path must name an existing .g2 file, got {shown(name)}")
    from splipy.io import G2

    with G2(name) as reader:
        return list(reader.read())
