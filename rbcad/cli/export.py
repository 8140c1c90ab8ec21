"""``rbcad export INPUT OUTPUT``: exact NURBS to the tools that consume them, the format from OUTPUT's suffix.

INPUT is a construction name (as in ``rbcad build``: ``--param``, ``--radius``, ``--center``, ``--normal``) or a STEP
file.  A construction goes to every format: ``.g2`` (splipy's writer), ``.xml`` (G+Smo, read back by pygismo),
``.3dm`` (rhino3dm), ``.dxf`` (an exact SPLINE through ezdxf), ``.igs``/``.iges`` and ``.step``/``.stp`` (17 digits,
through OpenCascade); ``--degree P`` elevates it (exactly) to degree P.  A STEP model is first made all-NURBS of
``--degree`` (:func:`rbcad.occ.convert.to_nurbs.to_nurbs`, default 8), then goes to ``.step`` and ``.igs``/``.iges`` whole, and to
``.g2``, ``.xml`` and ``.3dm`` as untrimmed patches (:func:`rbcad.occ.patches.multipatch`: the G+Smo file with the
interfaces and boundaries; the 3dm file a layer per product); a model with trimmed faces cannot be patches (exit 2
names the face), nor can a model go to ``.dxf`` (2-D profiles).  Every file is written atomically; bad input exits
2 with one line.
"""

from __future__ import annotations

from pathlib import Path
from typing import Any

from rbcad._validate import degree as valid_degree
from rbcad._validate import shown
from rbcad.constants import DEFAULT_DEGREE
from rbcad.errors import ConversionError, ParameterRangeError, ShapeError

__all__ = ["export_file", "check_folder_options", "FORMATS", "JOB"]

#: OUTPUT's suffix -> format
FORMATS = {".g2": "g2", ".xml": "gismo", ".3dm": "3dm", ".dxf": "dxf", ".igs": "iges", ".iges": "iges", ".step": "step", ".stp": "step"}
_STEP_SUFFIXES = (".step", ".stp")
#: :func:`export_file` by import name, for a child of its own (:mod:`rbcad.cli.folders`).
JOB = "rbcad.cli.export:export_file"


#: what a command-line user can do about a trimmed face
_PATCH_FORMATS = ".g2, .xml and .3dm hold untrimmed patches only: export to .step or .igs instead, which hold any model"


def _format(output: str | Path) -> str:
    suffix = Path(output).suffix.lower()
    if suffix not in FORMATS:
        raise ParameterRangeError(
            f"OUTPUT must end in one of {', '.join(FORMATS)} (the format), got {suffix or 'no suffix'!r} in {str(output)!r}"
        )
    return FORMATS[suffix]


def check_folder_options(fmt: str | None, degree: int | None) -> str:
    """The suffix of a folder's outputs for ``--format`` (``igs`` or ``.igs``), refused before any file is read
    when it names no format a STEP model goes to, or ``--degree`` is out of range."""
    models = [suffix for suffix in FORMATS if suffix != ".dxf"]
    if fmt is None:
        raise ParameterRangeError(f"with a folder as INPUT, --format names the format of the outputs: one of {', '.join(models)}")
    suffix = "." + fmt.lower().lstrip(".")
    if suffix not in models:
        raise ParameterRangeError(f"--format must be one of {', '.join(models)} (a STEP model's formats), got {shown(fmt)}")
    if degree is not None:
        valid_degree("--degree", degree)
    return suffix


def _elevated(curve: Any, degree: int | None) -> Any:
    """``curve`` raised to ``degree`` (each Bézier piece elevated exactly), or as it is."""
    from rbcad.kernel.bezier import RationalBezier
    from rbcad.kernel.bspline import RationalBSpline

    if degree is None:
        return curve
    p = valid_degree("--degree", degree)
    if p < curve.degree:
        raise ParameterRangeError(
            f"--degree must be at least the construction's degree {curve.degree} (elevation is exact, reduction is not), got {p}"
        )
    if isinstance(curve, RationalBezier):
        return curve.elevate(p - curve.degree)
    spans = [piece.elevate(p - curve.degree) for piece in curve.beziers()]
    breaks = [float(a) for a, _ in curve.bezier_intervals()] + [float(curve.bezier_intervals()[-1][1])]
    return RationalBSpline.from_beziers(spans, breaks)


def _construction(name: str, params: dict[str, Any], radius: float, center: Any, normal: Any, degree: int | None) -> Any:
    from rbcad._validate import model_length, model_reach
    from rbcad.circles import registry
    from rbcad.occ.compare import circle_frame

    curve = _elevated(registry.get(name).build(**params), degree)
    x, _, n = circle_frame(normal)
    size = model_length("--radius", radius)
    origin = model_reach("--center", center, size)
    return curve.scale(size).place(tuple(float(v) for v in origin), tuple(float(v) for v in n), tuple(float(v) for v in x))


def export_file(
    source: str | Path,
    output: str | Path,
    *,
    degree: int | None = None,
    params: dict[str, Any] | None = None,
    radius: float = 1.0,
    center: Any = (0.0, 0.0, 0.0),
    normal: Any = (0.0, 0.0, 1.0),
) -> dict[str, Any]:
    """Write INPUT (a construction name or a STEP file) to OUTPUT in the format of its suffix; the report as a dict."""
    kind = _format(output)
    source_path = Path(source)
    if source_path.suffix.lower() in _STEP_SUFFIXES or source_path.exists():
        return _export_step(source_path, Path(output), kind, degree)
    curve = _construction(str(source), dict(params or {}), radius, center, normal, degree)
    name = str(source)
    if kind == "g2":
        from rbcad.interop.splipy import write_g2

        write_g2([curve], output)
    elif kind == "gismo":
        from rbcad.interop.gismo import write_gismo

        write_gismo(curve, output)
    elif kind == "3dm":
        from rbcad.interop.rhino import write_3dm

        write_3dm({name: curve}, output)
    elif kind == "dxf":
        from rbcad.interop.dxf import write_dxf

        write_dxf({name: curve}, output)
    else:
        from rbcad.occ.curves import to_topods_edge

        edge = to_topods_edge(curve)
        if kind == "iges":
            from rbcad.occ.iges import export_iges

            export_iges(edge, output)
        else:
            from rbcad.occ.step import export_step

            export_step({name: edge}, output)
    rows = curve.homogeneous
    return {"input": name, "output": str(output), "format": kind, "degree": int(curve.degree), "poles": int(rows.shape[0])}


def _export_step(source: Path, output: Path, kind: str, degree: int | None) -> dict[str, Any]:
    from rbcad.occ.convert.to_nurbs import to_nurbs
    from rbcad.occ.shapes import compound
    from rbcad.occ.step import import_step, refuse_empty

    if kind == "dxf":
        raise ShapeError(
            f"a STEP model does not go to .dxf (2-D profiles: export a construction, or a build123d sketch), got INPUT {str(source)!r}"
        )
    if not source.is_file():
        raise ParameterRangeError(f"INPUT must be a construction name (see 'rbcad list') or an existing STEP file, got {str(source)!r}")
    if output.resolve() == source.resolve():
        raise ParameterRangeError(f"OUTPUT must not be INPUT ({str(source)!r}): the model would be overwritten while it is read")
    shapes = import_step(source)
    whole = compound([item.shape for item in shapes])
    refuse_empty(source, whole)
    p = DEFAULT_DEGREE if degree is None else degree
    if kind in ("g2", "gismo", "3dm"):  # refused before any conversion: a trimmed face is found in the input
        from rbcad.occ.patches import refuse_trimmed

        try:
            refuse_trimmed(whole)
        except ShapeError as exc:
            raise ShapeError(f"{source.name}: {exc}; {_PATCH_FORMATS}") from None
    results = [(item.name, to_nurbs(item.shape, p)) for item in shapes]
    converted = [(name, result.shape) for name, result in results]
    report: dict[str, Any] = {"input": str(source), "output": str(output), "format": kind, "degree": p, "shapes": len(converted)}
    for key in ("faces", "edges", "exact_faces", "exact_edges"):
        report[key] = sum(getattr(result.report, key) for _, result in results)
    report["kept"] = {k: sum(result.report.kept[k] for _, result in results) for k in ("faces", "edges")}
    report["kept_degree"] = max((result.report.kept_degree for _, result in results), default=0)
    if kind in ("g2", "gismo", "3dm"):
        return report | _export_patches(source, output, kind, converted)
    from rbcad.occ.shapes import compound

    check = _read_back_check(source, compound([shape for _, shape in converted]), kind)
    if kind == "iges":
        from rbcad.occ.iges import export_iges

        export_iges([shape for _, shape in converted], output, mode="brep", check=check)
    else:
        from rbcad.occ.step import export_step

        export_step(dict(converted), output, check=check)
    return report


def _read_back_check(source: Path, converted: Any, kind: str) -> Any:
    """``check(path)``: the file as written, read back by OpenCascade's own reader, must be valid (if the conversion
    was), hold as many faces and the same area and volume span by span (:mod:`rbcad.occ.verify`, 1e-9)."""
    from rbcad.occ.iges import import_iges
    from rbcad.occ.shapes import compound
    from rbcad.occ.step import import_step
    from rbcad.occ.verify import measures, verify

    expected = measures(converted)

    def check(path: Path) -> None:
        back = import_iges(path) if kind == "iges" else compound([s.shape for s in import_step(path)])
        try:
            verify(expected, back, by_face=False)
        except ConversionError as exc:
            raise ConversionError(
                f"{source.name}: the {kind.upper()} file as written and read back: {exc.detail}; nothing written"
            ) from exc

    return check


def _export_patches(source: Path, output: Path, kind: str, converted: list[tuple[str, Any]]) -> dict[str, Any]:
    """The all-NURBS model's faces as untrimmed patches: splipy surfaces, one G+Smo multi-patch (every product, with
    the interfaces between them), Rhino surfaces on a layer per product."""
    from rbcad.occ.patches import multipatch
    from rbcad.occ.shapes import compound

    try:
        if kind == "gismo":
            parts = [("", multipatch(compound([shape for _, shape in converted])))]
        else:
            parts = [(name, multipatch(shape)) for name, shape in converted]
    except ShapeError as exc:
        raise ShapeError(f"{source.name}: {exc}; {_PATCH_FORMATS}") from None
    if kind == "gismo":
        from rbcad.interop.gismo import write_gismo

        write_gismo(parts[0][1], output)
    elif kind == "g2":
        from rbcad.interop.splipy import write_g2

        write_g2([surface for _, patches in parts for surface in patches.surfaces], output)
    else:
        from rbcad.interop.rhino import write_3dm

        write_3dm([(name, surface) for name, patches in parts for surface in patches.surfaces], output)
    return {
        "patches": sum(len(patches.surfaces) for _, patches in parts),
        "interfaces": sum(len(patches.interfaces) for _, patches in parts),
        "boundary_sides": sum(len(patches.boundaries) for _, patches in parts),
        "degenerate_sides": sum(len(patches.degenerate) for _, patches in parts),
    }
