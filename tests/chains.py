"""Everyday CAD chains of operations on circles, run once with native circles and once with rbcad's, in a child.

The crash corpus (``tests/test_chains.py``) runs ``python -m tests.chains LIBRARY CHAIN`` in a child process: a
segfault in OpenCascade is then a failed test, not a dead run.  The child builds the chain with the library's native
circle first, then with rbcad's circles at every degree of :data:`DEGREES` and every representation, and prints one
JSON line per case *before* it starts it (``{"start": ...}``, so a death names its case) and one with its outcome
after: ``valid``, OpenCascade's ``volume`` (or ``area`` for a chain that ends in a face), the number of ``faces``,
or the ``error`` the library raised.

Each chain is a function of one argument, ``circle``: a function that puts a circle of a radius on a workplane
(CadQuery: ``circle(workplane, radius)``) or makes a disc face (build123d: ``circle(radius)``), native or rbcad's.
"""

from __future__ import annotations

import json
import math
import sys
from collections.abc import Callable
from typing import Any

DEGREES = (2, 5, 8)
REPRESENTATIONS = ("measurable", "as-built", "per-span")


def cases() -> list[dict[str, Any]]:
    """The native case, then rbcad's circles at every degree and representation."""
    return [{"circle": "native"}] + [
        {"circle": "rbcad", "degree": degree, "representation": representation} for degree in DEGREES for representation in REPRESENTATIONS
    ]


# --------------------------------------------------------------------------------------------------- CadQuery


def cadquery_chains() -> dict[str, Callable[[Any], Any]]:
    """CadQuery 2.8 chains: ``circle(workplane, radius)`` returns the workplane with a circle on its stack."""
    import cadquery as cq

    def plate(circle: Any) -> Any:
        return circle(cq.Workplane(), 10).extrude(10)

    def other(circle: Any) -> Any:
        return circle(cq.Workplane().center(8, 0), 10).extrude(10)

    def top() -> Any:
        return cq.Workplane().rect(100, 100).extrude(10).faces(">Z").workplane()

    def arc_path(circle: Any) -> Any:
        if circle.native:
            return cq.Wire.assembleEdges([cq.Edge.makeCircle(30, angle1=0, angle2=90)])
        from rbcad.cadquery import arc_edge

        return cq.Wire.assembleEdges([arc_edge(30, angle1=0, angle2=90, degree=circle.degree)])

    def exactly(circle: Any, operation: Callable[..., Any], *parts: Any) -> Any:
        """``operation`` on the native twins of ``parts`` (``toNative``), the result exact NURBS of the circle's degree."""
        if circle.native:
            return operation(*parts)
        return operation(*[part.toNative() for part in parts]).toNurbs(circle.degree)

    def cross(circle: Any) -> Any:
        return circle(cq.Workplane("YZ").workplane(offset=-20).center(0, 5), 3).extrude(40)

    def tee(circle: Any) -> Any:
        return plate(circle).union(cross(circle))

    def tee_fillet(part: Any) -> Any:
        return part.edges("not(<X or >X or <Z or >Z)").fillet(1)

    return {
        "cutThruAll": lambda c: c(top().polarArray(35, 0, 360, 6), 5).cutThruAll(),
        "cutBlind": lambda c: c(top().polarArray(35, 0, 360, 6), 5).cutBlind(-5),
        "cutBlind-last": lambda c: c(top().polarArray(35, 0, 360, 3), 5).cutBlind("last"),
        "taper": lambda c: c(cq.Workplane(), 5).extrude(10, taper=5),
        "hole": lambda c: plate(c).faces(">Z").workplane().hole(5),
        "cboreHole": lambda c: plate(c).faces(">Z").workplane().cboreHole(5, 8, 3),
        "cskHole": lambda c: plate(c).faces(">Z").workplane().cskHole(5, 8, 82),
        "union": lambda c: plate(c).union(other(c)),
        "intersect": lambda c: plate(c).intersect(other(c)),
        "cut": lambda c: plate(c).cut(other(c)),
        "union-box": lambda c: plate(c).union(cq.Workplane().box(10, 10, 30)),
        "cut-box": lambda c: plate(c).cut(cq.Workplane().box(10, 10, 30)),
        "box-cut": lambda c: cq.Workplane().box(30, 30, 10).cut(plate(c)),
        "shell": lambda c: plate(c).faces(">Z").shell(-1),
        "split": lambda c: plate(c).faces(">Z").workplane(-5).split(keepTop=True),
        "loft-rect": lambda c: c(cq.Workplane(), 10).workplane(offset=10).rect(10, 10).loft(),
        "loft-circle": lambda c: c(c(cq.Workplane(), 10).workplane(offset=10), 5).loft(),
        "fillet": lambda c: plate(c).edges(">Z").fillet(2),
        "chamfer": lambda c: plate(c).edges(">Z").chamfer(1),
        "fillet-tee": lambda c: tee_fillet(tee(c)),
        "twistExtrude": lambda c: c(cq.Workplane().center(4, 0), 3).twistExtrude(10, 90),
        "revolve": lambda c: c(cq.Workplane("XZ").center(20, 0), 5).revolve(360, (-20, 0, 0), (-20, 1, 0)),
        "sweep-profile": lambda c: c(cq.Workplane("XZ").center(30, 0), 3).sweep(cq.Workplane().add(arc_path(c))),
        "sweep-path": lambda c: cq.Workplane("XZ").center(30, 0).rect(4, 4).sweep(cq.Workplane().add(arc_path(c))),
        "offset2D": lambda c: c(cq.Workplane(), 10).offset2D(2).extrude(5),
        "mirror": lambda c: c(cq.Workplane().center(20, 0), 5).extrude(5).mirror("YZ", union=True),
        "section": lambda c: plate(c).section(5),
        "union-exactly": lambda c: exactly(c, lambda p, q: p.union(q), plate(c), other(c)),
        "cut-exactly": lambda c: exactly(c, lambda p, q: p.cut(q), plate(c), other(c)),
        "box-cut-exactly": lambda c: exactly(c, lambda p: cq.Workplane().box(30, 30, 10).cut(p), plate(c)),
        "split-exactly": lambda c: exactly(c, lambda p: p.faces(">Z").workplane(-5).split(keepTop=True), plate(c)),
        "section-exactly": lambda c: exactly(c, lambda p: p.section(5), plate(c)),
        "shell-exactly": lambda c: exactly(c, lambda p: p.faces(">Z").shell(-1), plate(c)),
        "fillet-exactly": lambda c: exactly(c, lambda p: p.edges(">Z").fillet(2), plate(c)),
        "chamfer-exactly": lambda c: exactly(c, lambda p: p.edges(">Z").chamfer(1), plate(c)),
    }


def cadquery_circle(case: dict[str, Any]) -> Any:
    """``circle(workplane, radius)`` for ``case``: ``Workplane.circle`` or ``Workplane.rationalCircle``."""
    if case["circle"] == "native":

        def circle(workplane: Any, radius: float) -> Any:
            return workplane.circle(radius)

    else:
        import rbcad.cadquery  # noqa: F401  (registers rationalCircle)

        def circle(workplane: Any, radius: float) -> Any:
            return workplane.rationalCircle(radius, degree=case["degree"], representation=case["representation"])

    circle.native = case["circle"] == "native"  # type: ignore[attr-defined]
    circle.degree = case.get("degree", 8)  # type: ignore[attr-defined]
    return circle


def cadquery_outcome(result: Any) -> dict[str, Any]:
    """Validity, volume (or area of a face-only result) and face count of a CadQuery workplane's result."""
    shape = result.val() if len(result.vals()) == 1 else result.combine().val()
    solids = shape.Solids()
    measure = {"volume": shape.Volume()} if solids else {"area": shape.Area()}
    return {"valid": shape.isValid(), "faces": len(shape.Faces()), "solids": len(solids), **measure}


# --------------------------------------------------------------------------------------------------- build123d


def build123d_chains() -> dict[str, Callable[[Any], Any]]:
    """build123d 0.13 chains (algebra mode): ``circle(radius)`` returns a disc face in the XY plane."""
    import build123d as bd

    def plate(circle: Any) -> Any:
        return bd.extrude(circle(10), 10)

    def other(circle: Any) -> Any:
        return bd.Pos(8, 0) * plate(circle)

    def holes(circle: Any, count: int) -> Any:
        return [location * circle(5) for location in bd.PolarLocations(35, count)]

    def arc_path(circle: Any) -> Any:
        if circle.native:
            return bd.Wire([bd.CenterArc((0, 0), 30, 0, 90)])
        from rbcad.build123d import RationalArc

        return bd.Wire([RationalArc((0, 0), 30, 0, 90, degree=circle.degree)])

    def box_with_holes(circle: Any, count: int, depth: float) -> Any:
        box = bd.Box(100, 100, 10)
        faces = [(bd.Plane.XY.offset(5) * hole).faces()[0] for hole in holes(circle, count)]
        return box - bd.extrude(faces, depth, dir=(0, 0, -1))  # type: ignore[arg-type]  # extrude takes a list of faces too; its hint names one

    def cross(circle: Any) -> Any:
        return bd.Pos(-20, 0, 5) * bd.Rot(0, 90, 0) * bd.extrude(circle(3), 40)

    def tee(circle: Any) -> Any:
        return plate(circle) + cross(circle)

    def tee_fillet(part: Any) -> Any:
        between = [edge for edge in part.edges() if -19 < edge.center().X < 19 and 0.01 < edge.center().Z < 9.99]
        return bd.fillet(between, 1)

    def exactly(circle: Any, operation: Callable[..., Any], *parts: Any) -> Any:
        """``operation`` on the native twins of ``parts`` (``to_native``), the result exact NURBS of the circle's degree."""
        if circle.native:
            return operation(*parts)
        from rbcad.build123d import to_native, to_nurbs

        return to_nurbs(operation(*[to_native(part) for part in parts]), circle.degree)

    def top_edges(part: Any) -> Any:
        return part.edges().group_by(bd.Axis.Z)[-1]

    return {
        "cut-holes": lambda c: box_with_holes(c, 6, 10),
        "cut-blind": lambda c: box_with_holes(c, 6, 5),
        "taper": lambda c: bd.extrude(c(5), 10, taper=5),
        "hole": lambda c: plate(c) - bd.Pos(0, 0, 10) * bd.Cylinder(2.5, 20),
        "counterbore": lambda c: plate(c) - bd.Pos(0, 0, 5) * bd.Cylinder(2.5, 10) - bd.Pos(0, 0, 8.5) * bd.Cylinder(4, 3),
        "union": lambda c: plate(c) + other(c),
        "intersect": lambda c: plate(c) & other(c),
        "cut": lambda c: plate(c) - other(c),
        "union-box": lambda c: plate(c) + bd.Box(10, 10, 30),
        "cut-box": lambda c: plate(c) - bd.Box(10, 10, 30),
        "box-cut": lambda c: bd.Box(30, 30, 10) - plate(c),
        "shell": lambda c: bd.offset(plate(c), -1, openings=plate(c).faces().sort_by(bd.Axis.Z)[-1]),
        "split": lambda c: bd.split(plate(c), bd.Plane.XY.offset(5), keep=bd.Keep.TOP),
        "loft-rect": lambda c: bd.loft([c(10), bd.Plane.XY.offset(10) * bd.Rectangle(10, 10)]),
        "loft-circle": lambda c: bd.loft([c(10), bd.Plane.XY.offset(10) * c(5)]),
        "fillet": lambda c: bd.fillet(top_edges(plate(c)), 2),
        "chamfer": lambda c: bd.chamfer(top_edges(plate(c)), 1),
        "fillet-tee": lambda c: tee_fillet(tee(c)),
        "twist": lambda c: bd.Solid.extrude_linear_with_rotation((bd.Pos(4, 0) * c(3)).faces()[0], (0, 0, 0), (0, 0, 10), 90),
        "revolve": lambda c: bd.revolve(bd.Plane.XZ * bd.Pos(20, 0) * c(5), bd.Axis.Z),
        "sweep-profile": lambda c: bd.sweep(bd.Plane(origin=(30, 0, 0), z_dir=(0, 1, 0)) * c(3), arc_path(c)),
        "sweep-path": lambda c: bd.sweep(bd.Plane(origin=(30, 0, 0), z_dir=(0, 1, 0)) * bd.Rectangle(4, 4), arc_path(c)),
        "offset2D": lambda c: bd.extrude(bd.offset(c(10), 2), 5),
        "mirror": lambda c: bd.extrude(bd.Pos(20, 0) * c(5), 5) + bd.mirror(bd.extrude(bd.Pos(20, 0) * c(5), 5), bd.Plane.YZ),
        "section": lambda c: bd.section(plate(c), bd.Plane.XY.offset(5)),
        "union-exactly": lambda c: exactly(c, lambda p, q: p + q, plate(c), other(c)),
        "cut-exactly": lambda c: exactly(c, lambda p, q: p - q, plate(c), other(c)),
        "box-cut-exactly": lambda c: exactly(c, lambda p: bd.Box(30, 30, 10) - p, plate(c)),
        "split-exactly": lambda c: exactly(c, lambda p: bd.split(p, bd.Plane.XY.offset(5), keep=bd.Keep.TOP), plate(c)),
        "section-exactly": lambda c: exactly(c, lambda p: bd.section(p, bd.Plane.XY.offset(5)), plate(c)),
        "shell-exactly": lambda c: exactly(c, lambda p: bd.offset(p, -1, openings=p.faces().sort_by(bd.Axis.Z)[-1]), plate(c)),
        "fillet-exactly": lambda c: exactly(c, lambda p: bd.fillet(top_edges(p), 2), plate(c)),
        "chamfer-exactly": lambda c: exactly(c, lambda p: bd.chamfer(top_edges(p), 1), plate(c)),
        "loft-circle-exactly": lambda c: exactly(c, lambda p, q: bd.loft([p, bd.Plane.XY.offset(10) * q]), c(10), c(5)),
    }


def build123d_circle(case: dict[str, Any]) -> Any:
    """``circle(radius)`` for ``case``: build123d's ``Circle`` or rbcad's ``RationalDisc``."""
    import build123d as bd

    if case["circle"] == "native":

        def circle(radius: float) -> Any:
            return bd.Circle(radius)

    else:
        from rbcad.build123d import RationalDisc

        def circle(radius: float) -> Any:
            return RationalDisc(radius, degree=case["degree"], representation=case["representation"])

    circle.native = case["circle"] == "native"  # type: ignore[attr-defined]
    circle.degree = case.get("degree", 8)  # type: ignore[attr-defined]
    return circle


def build123d_outcome(result: Any) -> dict[str, Any]:
    """Validity, volume (or area of a face-only result) and face count of a build123d shape."""
    solids = result.solids()
    measure = {"volume": result.volume} if solids else {"area": result.area}
    return {"valid": result.is_valid, "faces": len(result.faces()), "solids": len(solids), **measure}


LIBRARIES: dict[str, tuple[Callable[[], dict[str, Callable[[Any], Any]]], Callable[..., Any], Callable[[Any], dict[str, Any]]]] = {
    "cadquery": (cadquery_chains, cadquery_circle, cadquery_outcome),
    "build123d": (build123d_chains, build123d_circle, build123d_outcome),
}


def run(library: str, chain: str) -> None:
    """Build ``chain`` of ``library`` for every case, printing a JSON line before and after each."""
    chains, circle_of, outcome_of = LIBRARIES[library]
    build = chains()[chain]
    for case in cases():
        print(json.dumps({"start": case}), flush=True)
        try:
            outcome = outcome_of(build(circle_of(case)))
        except Exception as error:  # the outcome of the case, reported
            outcome = {"error": f"{type(error).__name__}: {error}"[:300]}
        for key, value in outcome.items():
            if isinstance(value, float) and not math.isfinite(value):
                outcome[key] = repr(value)
        print(json.dumps({"case": case, **outcome}), flush=True)


if __name__ == "__main__":
    run(*sys.argv[1:3])
