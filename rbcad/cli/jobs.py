"""The jobs behind the ``rbcad`` command, as library functions (the command only parses and prints).

* :func:`build` — one named construction (and optionally a solid from it),
  placed on a plane, written to full-precision STEP (and STL / PNG), with its
  comparison against the native circle or solid.
* :func:`gallery` — every construction and the solids it can make, to
  ``exports/`` with pictures and one comparison table (deterministic files).

``rbcad check`` has its own module, :mod:`rbcad.cli.check`.
"""

from __future__ import annotations

import math
from collections.abc import Callable
from dataclasses import dataclass
from pathlib import Path
from typing import Any

import numpy as np

from rbcad import analysis
from rbcad._files import atomic_write
from rbcad._validate import model_length, model_reach, shown
from rbcad.circles import registry
from rbcad.cli.arguments import output_folder
from rbcad.constants import MODEL_LENGTH_MIN, SOLID_KINDS
from rbcad.errors import OpenCascadeError, ParameterRangeError, RbcadError, ShapeError, StepError
from rbcad.occ.representation import DEFAULT_REPRESENTATION, one_edge

__all__ = ["parse_param", "build", "gallery", "gallery_jobs", "distance_tolerance", "SOLID_BUILDERS", "GALLERY_TIMESTAMP"]
#: Fixed STEP header time stamp of gallery files (so a second run rewrites identical bytes).
GALLERY_TIMESTAMP = "2026-01-01T00:00:00"


def parse_param(construction: registry.Construction, text: str) -> tuple[str, Any]:
    """``KEY=VALUE`` -> ``(key, typed value)`` by the construction's declared parameter types."""
    key, sep, value = text.partition("=")
    if not sep or not key:
        raise ParameterRangeError(f"--param must look like KEY=VALUE, got {shown(text)}")
    types = {p.name: p.type for p in construction.parameters}
    if key not in types:
        known = ", ".join(types) or "none"
        raise ParameterRangeError(f"--param must name a parameter of {construction.name} ({known}), got {shown(key)}")
    kind = types[key]
    try:
        if kind is int:
            return key, int(value)
        if kind is float:
            return key, float(eval_number(value))
        return key, value
    except ValueError:
        article = "an" if kind.__name__[0] in "aeiou" else "a"
        raise ParameterRangeError(f"--param {key} must be {article} {kind.__name__}, got {shown(value)}") from None


def eval_number(text: str) -> float:
    """A float from text, allowing ``pi`` expressions like ``4*pi/3`` (nothing else is evaluated)."""
    cleaned = text.strip().lower()
    if not all(c in "0123456789.+-*/e() pi" for c in cleaned):
        raise ValueError(text)
    try:
        value = eval(cleaned, {"__builtins__": {}}, {"pi": math.pi})
    except Exception:
        raise ValueError(text) from None
    return float(value)


def _frame(center: Any, normal: Any) -> tuple[tuple[float, ...], tuple[float, ...], tuple[float, ...]]:
    from rbcad.occ.compare import circle_frame

    x, _, n = circle_frame(normal)
    return tuple(float(v) for v in center), tuple(float(v) for v in x), tuple(float(v) for v in n)


def build(
    name: str,
    output: str | Path,
    *,
    radius: float = 1.0,
    center: Any = (0.0, 0.0, 0.0),
    normal: Any = (0.0, 0.0, 1.0),
    params: dict[str, Any] | None = None,
    solid: str | None = None,
    height: float = 1.0,
    major_radius: float | None = None,
    stl: str | Path | None = None,
    png: str | Path | None = None,
    timestamp: str | None = None,
    representation: str = DEFAULT_REPRESENTATION,
) -> dict[str, Any]:
    """Build one construction; write STEP (and STL, PNG); return the comparison report as a dict.

    ``representation`` (:mod:`rbcad.occ.representation`) is how the curve is handed to
    OpenCascade; the report's ``written`` says what the STEP file holds, and the ``occ_*``
    entries are OpenCascade's own numbers (what build123d and CadQuery report).
    """
    from rbcad.occ.compare import compare_edge, compare_solid
    from rbcad.occ.curves import curve_of_edge, from_geom, to_topods_edge
    from rbcad.occ.step import export_step

    construction = registry.get(name)
    params = dict(params or {})
    radius = model_length("--radius", radius)
    if solid is not None and solid not in SOLID_KINDS:
        raise ParameterRangeError(f"--solid must be one of {', '.join(SOLID_KINDS)}, got {shown(solid)}")
    if stl is not None and solid is None:
        raise ParameterRangeError("--stl needs --solid (a mesh needs a closed surface)")
    _writable_outputs(output, stl, png)
    exact = _exact(construction, params)
    curve = _rounded_once(construction, params, exact)
    _fits_the_model(construction, curve, radius, center, solid, height, major_radius)
    report: dict[str, Any] = {"construction": name, "params": params, "radius": radius, "center": list(center), "normal": list(normal)}
    report["degree"] = curve.degree
    report["poles"] = int(curve.homogeneous.shape[0])
    lo, hi = analysis.weight_range(curve)
    report["weight_range"] = [lo + 0.0, hi + 0.0]
    report["speed_ratio"] = analysis.speed_ratio(curve, samples=20001)
    report["radial_error"] = analysis.radial_error(curve, samples=20001)
    report["certificate"] = _certificate(construction, params, exact)
    origin, xdir, n = _frame(center, normal)
    placed = curve.scale(radius).place(origin, n, xdir)
    edge = to_topods_edge(placed, representation=one_edge(representation))
    written = from_geom(curve_of_edge(edge)[0])
    low, high = analysis.weight_range(written)
    report["written"] = {
        "degree": written.degree,
        "poles": int(written.homogeneous.shape[0]),
        "spans": len(written.bezier_intervals()),
        "weight_range": [low + 0.0, high + 0.0],
    }
    edge_report = compare_edge(edge, origin, n, radius)
    report["edge"] = {
        "max_distance": edge_report.max_distance,
        "max_distance_native": edge_report.max_distance_native,
        "length_rel_error": edge_report.length_rel_error,
        "area_rel_error": edge_report.area_rel_error,
        "recognized": edge_report.recognized,
        "recognized_radius": edge_report.recognized_radius,
        "sweep": edge_report.sweep,
        "occ_length_rel_error": edge_report.occ_length_rel_error,
        "occ_area_rel_error": edge_report.occ_area_rel_error,
    }
    shapes: dict[str, Any] = {name: edge}
    if solid is not None:
        shape, native = _solid(solid, construction, curve, radius, height, major_radius, origin, n, representation)
        comparison = compare_solid(shape, native, samples=10, native_samples=5)
        report["solid"] = {
            "kind": solid,
            "volume_rel_error": comparison.volume_rel_error,
            "area_rel_error": comparison.area_rel_error,
            "max_distance": comparison.max_distance,
            "max_distance_native": comparison.max_distance_native,
            "valid": comparison.valid,
            "occ_volume_rel_error": comparison.occ_volume_rel_error,
            "occ_area_rel_error": comparison.occ_area_rel_error,
        }
        shapes = {f"{name}-{solid}": shape}
    _refuse_broken(report)
    if solid is not None and stl is not None:
        from rbcad.occ.mesh import export_mesh, to_trimesh

        export_mesh(to_trimesh(shapes[f"{name}-{solid}"], 1e-3 * radius), stl)
        report["stl"] = str(stl)
    export_step(shapes, output, timestamp=timestamp)
    report["step"] = str(output)
    if png is not None:
        from rbcad import plot

        plot.save(plot.curve_figure(curve, title=name), png)
        report["png"] = str(png)
    return report


def distance_tolerance(radius: float) -> float:
    """How far (mm) the curve OpenCascade holds may lie from the circle it must be: OpenCascade's confusion
    ``1e-7`` mm, or ``1e-12`` of the radius where float64 cannot hold that (a radius of 1e7 mm: spacing 2e-9 mm)."""
    return max(1e-7, 1e-12 * radius)


def _refuse_broken(report: dict[str, Any]) -> None:
    """A :class:`~rbcad.errors.OpenCascadeError` before anything is written when the edge as OpenCascade holds it
    is not the circle (weights so far apart that its evaluation breaks down) or the solid is not valid."""
    label = f"{report['construction']}" + "".join(f" --param {k}={v}" for k, v in report["params"].items())
    edge = report["edge"]
    distance = max(edge["max_distance"], edge["max_distance_native"])
    tolerance = distance_tolerance(report["radius"])
    if not distance <= tolerance:
        low, high = report["weight_range"]
        raise OpenCascadeError(
            f"{label}: the curve as OpenCascade holds it lies {distance:.3g} mm from the circle it must be (at most "
            f"{tolerance:g} mm; its weights span {low:.3g} .. {high:.3g}); nothing written"
        )
    if "solid" in report and not report["solid"]["valid"]:
        raise OpenCascadeError(f"{label}: the {report['solid']['kind']} solid is not valid (BRepCheck_Analyzer); nothing written")


def _writable_outputs(output: str | Path, stl: str | Path | None, png: str | Path | None) -> None:
    """Every file asked for can be written (folder exists, right suffix): checked before any work, so a refused
    command writes nothing."""
    from rbcad._files import writable_target

    writable_target(output, StepError)
    if stl is not None:
        from rbcad.occ.mesh import mesh_target

        mesh_target(stl)
    if png is not None:
        from rbcad.plot import figure_target

        figure_target(png)


def _fits_the_model(
    construction: registry.Construction, curve: Any, radius: float, center: Any, solid: str | None, height: float, major: float | None
) -> None:
    """Refuse, before OpenCascade sees them, sizes it cannot represent (:func:`rbcad._validate.model_length`)."""
    lo, hi = (float(v) for v in curve.domain)
    points = np.asarray(curve(np.linspace(lo, hi, 65)), dtype=float)
    size = radius * float(np.max(np.ptp(points, axis=0)))
    if not size >= MODEL_LENGTH_MIN:
        raise ParameterRangeError(
            f"{construction.name} with --radius {radius:g} is {size:.3g} mm across; OpenCascade needs at least {MODEL_LENGTH_MIN:g} mm "
            "(a larger --radius or --param sweep)"
        )
    extent = radius
    if solid is not None:
        extent += model_length("--height", height) if solid in ("extrude", "nurbs-cylinder", "nurbs-cone") else 0.0
        extent += (
            model_length("--major-radius", major) if major is not None and "torus" in solid else 2 * radius if "torus" in solid else 0.0
        )
    model_reach("--center", center, extent)


def _exact(construction: registry.Construction, params: dict[str, Any]) -> Any:
    """The construction built exactly (sympy), or None where it has no exact form."""
    try:
        return construction.build(**params, exact=True)
    except (RbcadError, TypeError):
        return None


def _rounded_once(construction: registry.Construction, params: dict[str, Any], exact: Any) -> Any:
    """The construction built exactly and rounded once to float (0 stays 0 in the file), else built in float."""
    return exact.to_float() if exact is not None else construction.build(**params)


def _certificate(construction: registry.Construction, params: dict[str, Any], exact: Any) -> dict[str, Any]:
    cert = analysis.certificate(exact if exact is not None else construction.build(**params))
    return {"exact": exact is not None, "is_zero": cert.is_zero, "relative": cert.relative}


@dataclass(frozen=True)
class _SolidJob:
    """What a ``--solid`` builder needs: the construction's curve and the sizes and placement asked for."""

    curve: Any
    construction: registry.Construction
    radius: float
    height: float
    major_radius: float
    center: Any
    normal: Any
    representation: str


def _extrude(job: _SolidJob) -> Any:
    from OCP.BRepPrimAPI import BRepPrimAPI_MakePrism
    from OCP.gp import gp_Vec

    from rbcad.occ import solids
    from rbcad.occ.faces import planar_face

    if job.construction.kind != "circle":
        raise ShapeError(f"--solid extrude needs a full circle; {job.construction.name} is an arc")
    center, xdir, n = _frame(job.center, job.normal)
    face = planar_face(job.curve.scale(job.radius).place(center, n, xdir), representation=job.representation)
    prism = BRepPrimAPI_MakePrism(face, gp_Vec(*(np.asarray(n) * job.height)))
    return solids.check_solid(solids.one_solid(prism.Shape()))


def _revolve(job: _SolidJob) -> Any:
    from rbcad.occ import solids

    if job.construction.kind == "circle" or not _is_semicircle(job.curve):
        raise ShapeError(
            f"--solid revolve needs a semicircle (an arc of 180 degrees) to revolve about its chord; {job.construction.name} is not one"
        )
    return solids.sphere(job.radius, profile_degree=max(3, job.curve.degree), center=job.center, normal=job.normal)


def _torus(job: _SolidJob) -> Any:
    from rbcad.occ import solids

    if job.construction.kind != "circle":
        raise ShapeError(f"--solid torus needs a full circle; {job.construction.name} is an arc")
    return solids.torus(job.major_radius, job.radius, profile_degree=max(job.curve.degree, 2), center=job.center, normal=job.normal)


def _nurbs(kind: str) -> Callable[[_SolidJob], Any]:
    """The all-NURBS solid ``kind``, its circles of the construction's degree when that is a single span of degree >= 5, else 6."""

    def make(job: _SolidJob) -> Any:
        from rbcad.occ import solids

        degree = job.curve.degree if job.curve.degree >= 5 and len(job.curve.beziers()) == 1 else 6
        axis = {"center": job.center, "normal": job.normal, "degree": degree, "nurbs": True}
        if kind == "cylinder":
            return solids.cylinder(job.radius, job.height, **axis)
        if kind == "sphere":
            return solids.sphere(job.radius, **axis)
        if kind == "torus":
            return solids.torus(job.major_radius, job.radius, **axis)
        return solids.cone(job.radius, job.radius / 2, job.height, **axis)

    return make


def _native(kind: str, radius: float, height: float, major: float, center: Any, normal: Any) -> Any:
    """OpenCascade's own primitive that the rbcad solid ``kind`` is compared with."""
    from OCP.gp import gp_Ax2, gp_Dir, gp_Pnt

    from rbcad.occ.solids import native_primitive

    axis = gp_Ax2(gp_Pnt(*center), gp_Dir(*normal))
    if kind in ("extrude", "nurbs-cylinder"):
        return native_primitive("cylinder", axis, radius, height)
    if kind in ("revolve", "nurbs-sphere"):
        return native_primitive("sphere", gp_Pnt(*center), radius)
    if kind in ("torus", "nurbs-torus"):
        return native_primitive("torus", axis, major, radius)
    return native_primitive("cone", axis, radius, radius / 2, height)


#: ``--solid`` kind -> how rbcad makes it from the construction's curve.
SOLID_BUILDERS: dict[str, Callable[[_SolidJob], Any]] = {
    "extrude": _extrude,
    "revolve": _revolve,
    "torus": _torus,
    "nurbs-cylinder": _nurbs("cylinder"),
    "nurbs-sphere": _nurbs("sphere"),
    "nurbs-torus": _nurbs("torus"),
    "nurbs-cone": _nurbs("cone"),
}
assert tuple(SOLID_BUILDERS) == SOLID_KINDS


def _solid(
    kind: str,
    construction: registry.Construction,
    curve: Any,
    radius: float,
    height: float,
    major: float | None,
    center: Any,
    normal: Any,
    representation: str = DEFAULT_REPRESENTATION,
) -> tuple[Any, Any]:
    height = model_length("--height", height)
    big = 3 * radius if major is None else model_length("--major-radius", major)
    shape = SOLID_BUILDERS[kind](_SolidJob(curve, construction, radius, height, big, center, normal, representation))
    return shape, _native(kind, radius, height, big, center, normal)


def _is_semicircle(curve: Any) -> bool:
    ends = np.asarray(curve(np.array([float(v) for v in curve.domain])))
    return bool(np.linalg.norm(ends[0] + ends[1]) <= 1e-12)


def gallery_jobs() -> list[tuple[str, dict[str, Any]]]:
    """What the gallery builds: ``(construction name, build options)``, in order."""
    jobs: list[tuple[str, dict[str, Any]]] = []
    for name, construction in registry.CONSTRUCTIONS.items():
        jobs.append((name, {}))
        if construction.kind == "circle":
            jobs.append((name, {"solid": "extrude", "height": 2.0}))
            jobs.append((name, {"solid": "torus", "major_radius": 3.0}))
        elif name == "cubic-semicircle":
            jobs.append((name, {"solid": "revolve"}))
    for kind in ("nurbs-cylinder", "nurbs-sphere", "nurbs-torus", "nurbs-cone"):
        jobs.append(("circle", {"solid": kind, "height": 2.0, "major_radius": 3.0}))
    return jobs


def gallery(out: str | Path, progress: Callable[[str], None] | None = None) -> list[dict[str, Any]]:
    """Every construction (and the solids it makes) to ``out`` (made if missing): STEP, PNG, STL and ``README.md``;
    ``progress(label)`` after each."""
    folder = output_folder("--out", out)
    (folder / "figures").mkdir(exist_ok=True)
    reports = []
    for name, options in gallery_jobs():
        label = name + (f"-{options['solid']}" if "solid" in options else "")
        stl = folder / f"{label}.stl" if "solid" in options else None
        png = folder / "figures" / f"{name}.png" if "solid" not in options else None
        report = build(name, folder / f"{label}.step", stl=stl, png=png, timestamp=GALLERY_TIMESTAMP, **options)
        report["label"] = label
        reports.append(report)
        if progress:
            progress(label)
    _gallery_readme(folder, reports)
    return reports


def _gallery_readme(folder: Path, reports: list[dict[str, Any]]) -> None:
    lines = [
        "# rbcad gallery",
        "",
        "Generated by `rbcad gallery` (`scripts/demo`); every file here is rewritten identically by a second run.",
        "Each row: one construction at radius 1 (or a solid made from it), its STEP file (17 significant digits),",
        "and the comparison with OpenCascade's native circle or solid. *construction*: the curve as rbcad builds it;",
        "*written*: the same curve as the file holds it (representation `measurable`: knots added, and weights <= 0",
        "removed, by exact knot insertion). Errors are relative; each pair is rbcad's own measurement / OpenCascade's",
        "own default `BRepGProp` number (what build123d's `.length/.area/.volume` and CadQuery's `.Volume()` report).",
        "",
        "| file | construction: degree, poles, weights | written: poles, spans, weights | speed ratio | certificate | edge distance | recognized "
        "| length err | disc area err (OCC) | solid volume err | solid area err | solid distance |",
        "|---|---|---|---|---|---|---|---|---|---|---|---|",
    ]
    for r in reports:
        cert = r["certificate"]
        cert_text = ("exact 0" if cert["is_zero"] else "exact NONZERO") if cert["exact"] else f"float {cert['relative']:.1e}"
        solid = r.get("solid")
        solid_cells = (
            f"{solid['volume_rel_error']:.1e} / {solid['occ_volume_rel_error']:.1e} | {solid['area_rel_error']:.1e} / {solid['occ_area_rel_error']:.1e} | "
            f"{max(solid['max_distance'], solid['max_distance_native']):.1e}"
            if solid
            else "| |"
        )
        edge, written = r["edge"], r["written"]
        disc = "" if edge["occ_area_rel_error"] is None else f"{edge['occ_area_rel_error']:.1e}"
        lines.append(
            f"| [{r['label']}]({r['label']}.step) | {r['degree']}, {r['poles']}, {r['weight_range'][0]:.4g} .. {r['weight_range'][1]:.4g} | "
            f"{written['poles']}, {written['spans']}, {written['weight_range'][0]:.4g} .. {written['weight_range'][1]:.4g} | "
            f"{r['speed_ratio']:.7f} | {cert_text} | {max(edge['max_distance'], edge['max_distance_native']):.1e} | {'yes' if edge['recognized'] else 'NO'} | "
            f"{edge['length_rel_error']:.1e} / {edge['occ_length_rel_error']:.1e} | {disc} | {solid_cells} |"
        )
    lines += [
        "",
        "## Isogeometric analysis",
        "",
        "Poisson's equation on a quarter annulus, solved by nutils on these exact circles and on polynomial ones of the",
        "same degree: [iga-poisson.md](iga-poisson.md) (written by `examples/iga_poisson.py`, which `scripts/demo` runs",
        "after the gallery).",
    ]
    lines += ["", "## Pictures", ""]
    for r in reports:
        if "png" in r:
            lines.append(f"![{r['construction']}](figures/{r['construction']}.png)")
    atomic_write(folder / "README.md", "\n".join(lines) + "\n")
