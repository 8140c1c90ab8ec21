r"""Solids bounded by exact rbcad circles (OCP only; build123d/CadQuery wrap these).

Two families:

* **sweeps**: OpenCascade's own prism and revolution of a planar face bounded
  by rbcad curves (surfaces of linear extrusion / revolution over the exact
  rational curves);
* **all-NURBS**: every face a ``Geom_BSplineSurface`` that rbcad builds as the
  homogeneous tensor product of a profile and a circle
  (:func:`rbcad.kernel.surface.revolve`), sewn into a closed shell.

Lengths in model units.  Every solid is built about the z axis with its base
(or centre) at the origin, then placed with ``center`` and ``normal`` (the axis
direction), the vocabulary of every rbcad factory.
"""

from __future__ import annotations

import math
from fractions import Fraction
from typing import Any

import numpy as np
from OCP.BRep import BRep_Builder
from OCP.BRepAlgoAPI import BRepAlgoAPI_Cut
from OCP.BRepBuilderAPI import BRepBuilderAPI_MakeSolid, BRepBuilderAPI_Sewing, BRepBuilderAPI_Transform
from OCP.BRepCheck import BRepCheck_Analyzer
from OCP.BRepPrimAPI import (
    BRepPrimAPI_MakeBox,
    BRepPrimAPI_MakeCone,
    BRepPrimAPI_MakeCylinder,
    BRepPrimAPI_MakePrism,
    BRepPrimAPI_MakeRevol,
    BRepPrimAPI_MakeSphere,
    BRepPrimAPI_MakeTorus,
)
from OCP.gp import gp_Ax1, gp_Ax2, gp_Ax3, gp_Dir, gp_Pnt, gp_Trsf, gp_Vec
from OCP.ShapeFix import ShapeFix_Solid
from OCP.TopAbs import TopAbs_FACE, TopAbs_SHELL, TopAbs_SOLID
from OCP.TopExp import TopExp_Explorer
from OCP.TopoDS import TopoDS_Shell

from rbcad import circles
from rbcad._validate import degree as valid_degree
from rbcad._validate import finite_float, integer, model_length, shown
from rbcad.constants import DEFAULT_DEGREE
from rbcad.errors import OpenCascadeError, ParameterRangeError
from rbcad.kernel.bezier import RationalBezier
from rbcad.kernel.bspline import RationalBSpline
from rbcad.kernel.surface import revolve
from rbcad.occ._compat import ListOfShape, topods_shell, topods_solid
from rbcad.occ.faces import planar_face
from rbcad.occ.measure import volume
from rbcad.occ.representation import DEFAULT_REPRESENTATION
from rbcad.occ.surfaces import surface_face

__all__ = [
    "native_primitive",
    "cylinder",
    "sphere",
    "torus",
    "cone",
    "check_solid",
    "one_solid",
    "placed",
    "washer",
    "elbow",
    "plate_with_holes",
]


def _exact(value: float) -> Fraction:
    """A size as the exact rational of its binary value: products with exact rows are then rounded once."""
    return Fraction(value)


def _circle(degree: int, radius: float = 1.0, center: tuple[float, float] = (0.0, 0.0)) -> Any:
    """The exact circle of ``degree``, rounded once to float (so 0 stays 0 and 2 stays 2 in the written file)."""
    degree = valid_degree("degree", degree)
    exact = circles.circle(degree, radius=_exact(radius), center=tuple(_exact(v) for v in center), exact=True)
    return exact.to_float()


def _exact_circle(degree: int, radius: float, center: tuple[float, float]) -> Any:
    degree = valid_degree("profile_degree", degree)
    return circles.circle(degree, radius=_exact(radius), center=tuple(_exact(v) for v in center), exact=True)


def _single_span_circle(degree: int) -> RationalBezier:
    """The exact unit circle of ``degree`` >= 5 as one Bézier span (its rows exact: revolve them, round once)."""
    degree = integer("degree", degree, 5, circles.MAX_DEGREE)
    (span,) = circles.circle(degree, exact=True).beziers()  # from degree 5 on, one span with positive weights
    return span


def _revolve_face(face: Any, angle: float = 2 * math.pi) -> Any:

    maker = BRepPrimAPI_MakeRevol(face, gp_Ax1(gp_Pnt(0, 0, 0), gp_Dir(0, 0, 1)), angle, True)
    maker.Build()
    if not maker.IsDone():
        raise OpenCascadeError("BRepPrimAPI_MakeRevol failed")
    return one_solid(maker.Shape())


def native_primitive(kind: str, *arguments: Any) -> Any:
    """OpenCascade's own primitive, the twin an rbcad solid is compared with: ``BRepPrimAPI_Make<Kind>(*arguments)``.

    ``kind`` is ``"cylinder"``, ``"cone"``, ``"sphere"`` or ``"torus"``; ``arguments`` are the maker's
    (for example ``radius, height``, or a ``gp_Ax2`` first to place it).
    """

    makers = {
        "cylinder": BRepPrimAPI_MakeCylinder,
        "cone": BRepPrimAPI_MakeCone,
        "sphere": BRepPrimAPI_MakeSphere,
        "torus": BRepPrimAPI_MakeTorus,
    }
    if kind not in makers:
        raise ParameterRangeError(f"kind must be one of {', '.join(makers)}, got {shown(kind)}")
    return makers[kind](*arguments).Shape()


def one_solid(shape: Any) -> Any:
    """The first ``TopoDS_Solid`` inside ``shape`` (an rbcad error if there is none)."""

    explorer = TopExp_Explorer(shape, TopAbs_SOLID)
    if not explorer.More():
        raise OpenCascadeError("the operation produced no solid")
    return topods_solid(explorer.Current())


def _sew(faces: list[Any], tolerance: float) -> Any:

    sewing = BRepBuilderAPI_Sewing(tolerance)
    for face in faces:
        sewing.Add(face)
    sewing.Perform()
    sewn = sewing.SewedShape()
    explorer = TopExp_Explorer(sewn, TopAbs_SHELL)
    if explorer.More():
        shell = topods_shell(explorer.Current())
    else:  # a single face sewn to itself (seams closed) stays a face: wrap it in a shell
        builder = BRep_Builder()
        shell = TopoDS_Shell()
        builder.MakeShell(shell)
        faces_found = TopExp_Explorer(sewn, TopAbs_FACE)
        if not faces_found.More():
            raise OpenCascadeError("sewing the faces gave neither a shell nor a face")
        while faces_found.More():
            builder.Add(shell, faces_found.Current())
            faces_found.Next()
        shell.Closed(True)
    maker = BRepBuilderAPI_MakeSolid(shell)
    if not maker.IsDone():
        raise OpenCascadeError("BRepBuilderAPI_MakeSolid failed")
    fixer = ShapeFix_Solid(maker.Solid())
    fixer.Perform()
    return one_solid(fixer.Solid())


def check_solid(solid: Any) -> Any:
    """``solid`` if ``BRepCheck_Analyzer`` accepts it and its volume is positive, else an rbcad error."""

    if not BRepCheck_Analyzer(solid).IsValid():
        raise OpenCascadeError("the solid is not valid (BRepCheck_Analyzer)")
    if volume(solid) <= 0:
        raise OpenCascadeError("the solid has a non-positive volume (inside out)")
    return solid


def placed(shape: Any, center: Any = (0, 0, 0), normal: Any = (0, 0, 1)) -> Any:
    """``shape`` (built about the z axis) moved so that its axis runs from ``origin`` along ``direction``.

    Raises
    ------
    ParameterRangeError
        ``direction`` is zero or not finite (a degenerate axis).
    """
    o = [finite_float("center", v) for v in center]
    d = [finite_float("normal", v) for v in normal]
    if len(o) != 3 or len(d) != 3:
        raise ParameterRangeError(f"center and normal must be 3-vectors, got {len(o)} and {len(d)} entries")
    if float(np.linalg.norm(d)) <= 1e-12 * max(1.0, float(np.linalg.norm(o))):
        raise ParameterRangeError(f"normal must be a non-zero vector (the solid's axis), got {tuple(normal)!r}")
    if o == [0.0, 0.0, 0.0] and d[0] == d[1] == 0 and d[2] > 0:
        return shape
    move = gp_Trsf()
    move.SetDisplacement(gp_Ax3(), gp_Ax3(gp_Pnt(*o), gp_Dir(*d)))
    return one_solid(BRepBuilderAPI_Transform(shape, move, True).Shape())


def _segment(a: tuple[float, float], b: tuple[float, float]) -> RationalBezier:
    """The straight segment from ``a`` to ``b``, with exact rows (the binary values of the sizes)."""
    return RationalBezier([[_exact(v) for v in a], [_exact(v) for v in b]])


def cylinder(
    radius: float, height: float, *, degree: int = DEFAULT_DEGREE, nurbs: bool = False, center: Any = (0, 0, 0), normal: Any = (0, 0, 1)
) -> Any:
    """A cylinder about z of ``radius`` and ``height`` (base at z = 0)."""
    r, h = model_length("radius", radius), model_length("height", height)
    if not nurbs:
        face = planar_face(_circle(degree, r).place((0, 0, 0), (0, 0, 1), (1, 0, 0)))
        maker = BRepPrimAPI_MakePrism(face, gp_Vec(0, 0, h))
        return placed(check_solid(one_solid(maker.Shape())), center, normal)
    circle = _single_span_circle(degree)
    faces = [
        surface_face(revolve(_segment((r, 0), (r, h)), circle)),
        surface_face(revolve(_segment((0, 0), (r, 0)), circle)),
        surface_face(revolve(_segment((r, h), (0, h)), circle)),
    ]
    return placed(check_solid(_sew(faces, 1e-7 * max(r, h))), center, normal)


def cone(
    radius1: float,
    radius2: float,
    height: float,
    *,
    degree: int = DEFAULT_DEGREE,
    nurbs: bool = False,
    center: Any = (0, 0, 0),
    normal: Any = (0, 0, 1),
) -> Any:
    """A (truncated) cone about z: radius ``radius1`` at z = 0, ``radius2`` (>= 0) at z = ``height``."""
    r1, h = model_length("radius1", radius1), model_length("height", height)
    r2 = finite_float("radius2", radius2)
    if r2 < 0:
        raise ParameterRangeError(f"radius2 must be >= 0, got {shown(radius2)}")
    if not nurbs:
        outline = (
            RationalBSpline.from_beziers(
                [_segment((0, 0), (r1, 0)), _segment((r1, 0), (r2, h)), _segment((r2, h), (0, h)), _segment((0, h), (0, 0))]
            )
            if r2 > 0
            else RationalBSpline.from_beziers([_segment((0, 0), (r1, 0)), _segment((r1, 0), (0, h)), _segment((0, h), (0, 0))])
        )
        face = planar_face(outline.place((0, 0, 0), (0, -1, 0), (1, 0, 0)), representation="per-span")
        return placed(check_solid(_revolve_face(face)), center, normal)
    circle = _single_span_circle(degree)
    faces = [surface_face(revolve(_segment((r1, 0), (r2, h)), circle)), surface_face(revolve(_segment((0, 0), (r1, 0)), circle))]
    if r2 > 0:
        faces.append(surface_face(revolve(_segment((r2, h), (0, h)), circle)))
    return placed(check_solid(_sew(faces, 1e-7 * max(r1, r2, h))), center, normal)


def sphere(
    radius: float,
    *,
    profile_degree: int = DEFAULT_DEGREE,
    degree: int = DEFAULT_DEGREE,
    nurbs: bool = False,
    center: Any = (0, 0, 0),
    normal: Any = (0, 0, 1),
) -> Any:
    """A sphere about the origin: a semicircle of ``profile_degree`` (default 8; 3: the talk's cubic semicircle) revolved about z."""
    r = model_length("radius", radius)
    profile_degree = integer("profile_degree", profile_degree, 2, circles.MAX_DEGREE)
    if profile_degree < 3:
        raise ParameterRangeError("profile_degree must be >= 3: a quadratic arc cannot span 180 degrees with positive weights")
    import sympy  # lazy: sympy takes ~0.5 s to import, and only the exact meridian of a sphere needs it

    # from (0, -r) through (r, 0) to (0, r); exact rows, so the poles on the axis are exactly 0
    meridian = circles.arc(sympy.pi, profile_degree, exact=True).scale(_exact(r))
    if not nurbs:
        outline = RationalBSpline.from_beziers([meridian, _segment((0, r), (0, -r))])
        face = planar_face(outline.place((0, 0, 0), (0, -1, 0), (1, 0, 0)), representation="per-span")
        return placed(check_solid(_revolve_face(face)), center, normal)
    circle = _single_span_circle(degree)
    return placed(check_solid(_sew([surface_face(revolve(meridian, circle))], 1e-7 * r)), center, normal)


def torus(
    major_radius: float,
    minor_radius: float,
    *,
    profile_degree: int = DEFAULT_DEGREE,
    degree: int = DEFAULT_DEGREE,
    nurbs: bool = False,
    center: Any = (0, 0, 0),
    normal: Any = (0, 0, 1),
) -> Any:
    """A ring torus about z: tube of ``minor_radius`` around the circle of ``major_radius``."""
    big, small = model_length("major_radius", major_radius), model_length("minor_radius", minor_radius)
    if small >= big:
        raise ParameterRangeError(f"minor_radius must be < major_radius for a ring torus, got {shown(small)} >= {big!r}")
    tube = _circle(profile_degree, small, (big, 0.0)) if not nurbs else _exact_circle(profile_degree, small, (big, 0.0))
    if not nurbs:
        face = planar_face(tube.place((0, 0, 0), (0, -1, 0), (1, 0, 0)))
        return placed(check_solid(_revolve_face(face)), center, normal)
    spans = tube.beziers()
    if len(spans) != 1:
        raise ParameterRangeError("an all-NURBS torus needs profile_degree >= 5 (a single-span tube circle)")
    circle = _single_span_circle(degree)
    return placed(check_solid(_sew([surface_face(revolve(spans[0], circle))], 1e-7 * big)), center, normal)


# ------------------------------------------------------------------ everyday parts
def washer(outer_radius: float, inner_radius: float, thickness: float, *, degree: int = DEFAULT_DEGREE) -> Any:
    """A flat washer: the annulus between two rbcad circles, extruded along z."""

    big, small, t = (
        model_length("outer_radius", outer_radius),
        model_length("inner_radius", inner_radius),
        model_length("thickness", thickness),
    )
    if small >= big:
        raise ParameterRangeError(f"inner_radius must be < outer_radius, got {shown(small)} >= {big!r}")
    frame = ((0, 0, 0), (0, 0, 1), (1, 0, 0))
    face = planar_face(_circle(degree, big).place(*frame), [_circle(degree, small).place(*frame)])
    return check_solid(one_solid(BRepPrimAPI_MakePrism(face, gp_Vec(0, 0, t)).Shape()))


def elbow(bend_radius: float, pipe_radius: float, angle: float = 90.0, *, wall: float | None = None, degree: int = DEFAULT_DEGREE) -> Any:
    """A pipe elbow: a torus segment of ``angle`` degrees (a tube of ``pipe_radius`` bent at ``bend_radius``).

    With ``wall`` (thickness, < ``pipe_radius``), a hollow elbow.
    """
    big, small = model_length("bend_radius", bend_radius), model_length("pipe_radius", pipe_radius)
    sweep = finite_float("angle", angle)
    if not 0 < sweep < 360:
        raise ParameterRangeError(f"angle must lie in (0, 360) degrees, got {shown(angle)}")
    if small >= big:
        raise ParameterRangeError(f"pipe_radius must be < bend_radius, got {shown(small)} >= {big!r}")
    frame = ((0, 0, 0), (0, -1, 0), (1, 0, 0))
    holes = []
    if wall is not None:
        thickness = model_length("wall", wall)
        if thickness >= small:
            raise ParameterRangeError(f"wall must be < pipe_radius, got {shown(thickness)} >= {small!r}")
        holes = [_circle(degree, small - thickness, (big, 0.0)).place(*frame)]
    face = planar_face(_circle(degree, small, (big, 0.0)).place(*frame), holes)
    return check_solid(_revolve_face(face, math.radians(sweep)))


def plate_with_holes(
    length: float,
    width: float,
    thickness: float,
    hole_radius: float,
    rows: int,
    columns: int,
    *,
    degree: int = DEFAULT_DEGREE,
    native: bool = False,
) -> Any:
    """A rectangular plate (corner at the origin) with a ``rows`` x ``columns`` grid of round holes.

    rbcad's plate is the prism of one planar face whose holes are bounded by
    rbcad circles (no boolean, so every edge stays exact; a boolean cut with
    rbcad cylinders gives approximated section curves, ~1e-9 relative).  With
    ``native=True``: a box minus OpenCascade's native cylinders (the twin to
    compare with).
    """

    a, b, t, r = (
        model_length(n, v) for n, v in (("length", length), ("width", width), ("thickness", thickness), ("hole_radius", hole_radius))
    )
    nr, nc = integer("rows", rows, 1), integer("columns", columns, 1)
    pitch_x, pitch_y = a / nc, b / nr
    if 2 * r >= min(pitch_x, pitch_y):
        raise ParameterRangeError(f"hole_radius must be < half the hole pitch ({min(pitch_x, pitch_y) / 2:.6g}), got {shown(r)}")
    centres = [(pitch_x * (j + 0.5), pitch_y * (i + 0.5)) for i in range(nr) for j in range(nc)]
    if native:
        plate = BRepPrimAPI_MakeBox(a, b, t).Shape()
        arguments, tools = ListOfShape(), ListOfShape()
        arguments.Append(plate)
        for x, y in centres:
            tools.Append(BRepPrimAPI_MakeCylinder(gp_Ax2(gp_Pnt(x, y, -t), gp_Dir(0, 0, 1)), r, 3 * t).Shape())
        cut = BRepAlgoAPI_Cut()
        cut.SetArguments(arguments)
        cut.SetTools(tools)
        cut.Build()
        if not cut.IsDone():
            raise OpenCascadeError("the boolean cut of the native holes failed")
        return check_solid(one_solid(cut.Shape()))
    corners = [(0.0, 0.0), (a, 0.0), (a, b), (0.0, b), (0.0, 0.0)]
    outline = RationalBSpline.from_beziers([_segment(p, q) for p, q in zip(corners, corners[1:])])
    frame = ((0, 0, 0), (0, 0, 1), (1, 0, 0))
    hole = _circle(degree, r)
    holes = [hole.translate([x, y]).place(*frame) for x, y in centres]
    face = planar_face(outline.place(*frame), holes, representation="per-span", hole_representation=DEFAULT_REPRESENTATION)
    return check_solid(one_solid(BRepPrimAPI_MakePrism(face, gp_Vec(0, 0, t)).Shape()))
