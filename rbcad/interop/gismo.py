r"""rbcad curves, surfaces and volumes as G+Smo geometry: its XML (``Nurbs``, ``TensorNurbs2``, ``TensorNurbs3`` in a
``MultiPatch``), read by pygismo.

G+Smo (the C++ isogeometric library; ``pygismo`` is its Python binding) keeps a NURBS as its B-spline basis, the
weights :math:`w_i` and the *Euclidean* control points :math:`P_i` (``coefs``, one row per point; for a tensor
product u runs fastest), so rbcad's homogeneous rows :math:`(w_i P_i, w_i)` are divided out (half an ulp per
coordinate).  pygismo binds no NURBS class to build or write one (``pygismo.nurbs`` has B-splines only), so the XML is
written here, as G+Smo's own ``gsXml`` reads it, every number with Python's shortest repr (17 significant digits
at most: each double comes back to the bit); :func:`read_gismo` reads it back with ``pygismo.io.gsFileData`` into a
``gsMultiPatch``, with the interfaces and boundaries of a multi-patch shape (:mod:`rbcad.kernel.multipatch`).
"""

from __future__ import annotations

import os
from pathlib import Path
from typing import Any
from xml.sax.saxutils import quoteattr

import numpy as np

from rbcad._validate import shown
from rbcad.errors import ParameterRangeError, ShapeError
from rbcad.interop._nurbs import as_bspline, as_bspline_surface, euclidean
from rbcad.kernel.bezier import RationalBezier
from rbcad.kernel.bspline import RationalBSpline
from rbcad.kernel.multipatch import MultiPatch, seams
from rbcad.kernel.surface import RationalBezierSurface, RationalBSplineSurface
from rbcad.kernel.volume import RationalBSplineVolume

__all__ = ["gismo_xml", "write_gismo", "read_gismo", "GismoPatches"]


def _numbers(values: Any) -> str:
    return " ".join(repr(float(v)) for v in np.asarray(values, dtype=float).ravel())


def _rows(points: np.ndarray) -> str:
    return "\n".join(_numbers(row) for row in points)


def _knot_basis(degree: int, knots: Any, index: int | None = None) -> str:
    attribute = "" if index is None else f' index="{index}"'
    return f'<Basis type="BSplineBasis"{attribute}><KnotVector degree="{degree}">{_numbers(knots)}</KnotVector></Basis>'


def _geometry(obj: Any, identifier: int) -> tuple[str, int]:
    """The ``<Geometry>`` element of one curve or surface, and its parametric dimension."""
    if isinstance(obj, RationalBezier | RationalBSpline):
        if obj.dim not in (2, 3):
            raise ShapeError(f"G+Smo geometry here is 2-D or 3-D; this curve has d = {obj.dim}")
        spline = as_bspline(obj)
        points, weights = euclidean(np.asarray(spline.float_homogeneous, dtype=float), "for G+Smo", "curve")
        basis = f'<Basis type="NurbsBasis">{_knot_basis(spline.degree, spline.knots)}<weights>{_numbers(weights)}</weights></Basis>'
        coefs = f'<coefs geoDim="{obj.dim}">\n{_rows(points)}\n</coefs>'
        return f'<Geometry type="Nurbs" id="{identifier}">{basis}\n{coefs}</Geometry>', 1
    if isinstance(obj, RationalBezierSurface | RationalBSplineSurface | RationalBSplineVolume):
        tensor = as_bspline_surface(obj) if isinstance(obj, RationalBezierSurface) else obj
        d = len(tensor.degrees)
        grid, weights = euclidean(np.asarray(tensor.homogeneous, dtype=float), "for G+Smo", "surface" if d == 2 else "volume")
        order = (*reversed(range(d)), d)  # u fastest
        points = grid.transpose(order).reshape(-1, 3)
        bases = "".join(_knot_basis(k, knots, index) for index, (k, knots) in enumerate(zip(tensor.degrees, tensor.knots, strict=True)))
        basis = (
            f'<Basis type="TensorNurbsBasis{d}"><Basis type="TensorBSplineBasis{d}">{bases}</Basis>'
            f"<weights>{_numbers(weights.transpose(order[:-1]))}</weights></Basis>"
        )
        coefs = f'<coefs geoDim="3">\n{_rows(points)}\n</coefs>'
        return f'<Geometry type="TensorNurbs{d}" id="{identifier}">{basis}\n{coefs}</Geometry>', d
    raise ShapeError(
        f"G+Smo export takes an rbcad curve, RationalBezierSurface, RationalBSplineSurface or RationalBSplineVolume, got {type(obj).__name__}"
    )


def gismo_xml(objects: Any, comment: str = "written by rbcad") -> str:
    """G+Smo XML of rbcad curves and surfaces (one, or a list of the same parametric dimension): each a ``Geometry``
    (ids 0, 1, ...) and one ``MultiPatch`` that lists them; of a :class:`~rbcad.kernel.multipatch.MultiPatch`
    (:func:`rbcad.occ.patches.multipatch`), its patches with their ``<interfaces>`` and ``<boundary>`` (degenerate
    sides among the boundary sides, as G+Smo's own ``computeTopology`` lists them).  Separate surfaces and volumes
    get each its own seams as interfaces (:func:`rbcad.kernel.multipatch.seams`) and its other sides as boundary.

    Raises
    ------
    ParameterRangeError
        Nothing to write, or curves and surfaces mixed (a multi-patch has one parametric dimension).
    ShapeError
        An object G+Smo cannot hold here.
    """
    topology = objects if isinstance(objects, MultiPatch) else None
    items = list(topology.surfaces) if topology else list(objects) if isinstance(objects, list | tuple) else [objects]
    if not items:
        raise ParameterRangeError("objects must hold at least one curve or surface, got none")
    made = [_geometry(item, k) for k, item in enumerate(items)]
    dimensions = {dimension for _, dimension in made}
    if len(dimensions) != 1:
        raise ParameterRangeError("objects must be all curves or all surfaces (one MultiPatch has one parametric dimension), got both")
    lines = ['<?xml version="1.0" encoding="UTF-8"?>', "<xml>", f"<!-- {comment.replace('--', '- -')} -->"]
    lines += [element for element, _ in made]
    if topology:
        interfaces, sides = list(topology.interfaces), sorted(topology.boundaries + topology.degenerate)
    else:  # separate patches: each one's own seams (a closed surface's or a solid's closing sides)
        interfaces, sides = [], []
        for k, item in enumerate(items):
            if isinstance(item, RationalBezierSurface | RationalBSplineSurface | RationalBSplineVolume):
                found, others = seams(as_bspline_surface(item) if isinstance(item, RationalBezierSurface) else item, k)
                interfaces += found
                sides += others
    joins = ""
    if interfaces:
        joins += "\n<interfaces>" + "\n".join(join.gismo() for join in interfaces) + "</interfaces>"
    if sides:
        joins += "\n<boundary>" + "\n".join(f"{patch} {side}" for patch, side in sides) + "</boundary>"
    lines.append(
        f'<MultiPatch parDim="{dimensions.pop()}" id={quoteattr(str(len(items)))}><patches type="id_range">0 {len(items) - 1}</patches>'
        f"{joins}</MultiPatch>"
    )
    lines.append("</xml>")
    return "\n".join(lines) + "\n"


def write_gismo(objects: Any, path: str | os.PathLike[str]) -> Path:
    """Write :func:`gismo_xml` to ``path``, atomically."""
    from rbcad._files import atomic_write

    return atomic_write(path, gismo_xml(objects))


class GismoPatches:
    """The patches of a ``gsMultiPatch`` that stay valid: each one keeps the multi-patch alive.

    pygismo's ``gsMultiPatch.patch(k)`` returns a reference into the multi-patch without keeping it alive, so
    ``read(...).patch(0).eval(...)`` on a temporary reads freed memory and kills the process (pinned by
    ``tests/test_interop_gismo.py::test_trap_pygismo_patch_of_a_temporary_multipatch_crashes``).  ``patches[k]``
    here is that patch (every ``gsGeometry`` method: ``eval``, ``parDim``, ``coefs``, ...) holding its multi-patch.
    """

    def __init__(self, multipatch: Any, source: Any = None) -> None:
        self.multipatch = multipatch
        self._source = source  # the gsFileData it was read from, kept alive with it

    def __len__(self) -> int:
        return int(self.multipatch.nPatches())

    def __getitem__(self, index: int) -> Any:
        if not -len(self) <= index < len(self):
            raise IndexError(f"patch index must lie in [0, {len(self)}), got {index}")
        return _Kept(self, self.multipatch.patch(index % len(self)))


class _Kept:
    """A pygismo patch and the multi-patch it lives in."""

    def __init__(self, owner: Any, patch: Any) -> None:
        self._owner = owner
        self._patch = patch

    def __getattr__(self, name: str) -> Any:
        value = getattr(self._patch, name)
        if not callable(value):
            return value
        owner = self  # `read_gismo(p)[0].eval(x)`: the bound method alone would let the multi-patch go before the call

        def call(*args: Any, **kwargs: Any) -> Any:
            _ = owner  # held by this closure as long as the method is
            return value(*args, **kwargs)

        return call


def read_gismo(path: str | os.PathLike[str]) -> GismoPatches:
    """The patches of the ``gsMultiPatch`` of a G+Smo XML file, read by pygismo's ``gsFileData``.

    Raises
    ------
    ParameterRangeError
        ``path`` is not a file, or holds no multi-patch pygismo can read.
    ShapeError
        pygismo is not installed.
    """
    try:
        import pygismo
    except ImportError as exc:
        raise ShapeError("pygismo is not installed: pip install 'rbcad[iga]'") from exc
    name = os.fspath(path)
    if not Path(name).is_file():
        raise ParameterRangeError(f"path must name an existing G+Smo XML file, got {shown(name)}")
    patches = pygismo.core.gsMultiPatch()
    source = pygismo.io.gsFileData(name)
    if not source.getAnyFirst(patches) or patches.nPatches() == 0:
        raise ParameterRangeError(f"path must name a G+Smo XML file with a MultiPatch, got {shown(name)}")
    return GismoPatches(patches, source)
