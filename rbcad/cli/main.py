"""The ``rbcad`` command: a thin shell over the library (:mod:`rbcad.cli.jobs`).

Exit codes: 0 success; 1 a check failed (``selfcheck``, or ``check --strict``
with a rational curve that is not an exact circle, or an unreadable entity); 2 bad input, or a file
of a ``check`` batch that could not be checked (one line on stderr, never a traceback).

``rbcad convert INPUT OUTPUT --to nurbs --degree P`` / ``--to native [--tol T]`` converts a STEP model
(:mod:`rbcad.cli.convert`: :func:`rbcad.occ.convert.to_nurbs.to_nurbs`, :func:`rbcad.occ.convert.to_native.to_native`), ``--json`` prints
the report (the fields of :class:`rbcad.occ.convert.to_nurbs.NurbsReport` or :class:`rbcad.occ.convert.to_native.NativeReport` with
``input``, ``output``, ``to`` and ``seconds``).  With a folder as INPUT, ``convert`` (and ``export --format F``) does
every STEP file under it into OUTPUT, each in a child of its own (:mod:`rbcad.cli.folders`): ``--jsonl`` prints each
file's report (``{"input", "output", "error"}`` for one that failed, ``{"input", "output", "skipped"}`` for one up
to date) as it is done, ``--json`` one document ``{"files": [...]}``; exit 2 when any file failed.

``rbcad export INPUT OUTPUT`` writes a construction or a STEP model as exact NURBS in the format of OUTPUT's suffix
(:mod:`rbcad.cli.export`: ``.g2``, ``.xml``, ``.3dm``, ``.dxf``, ``.igs``/``.iges``, ``.step``/``.stp``).
``rbcad check --json`` prints one JSON document, schema version
:data:`rbcad.constants.CHECK_SCHEMA_VERSION` (1), explained in ``docs/check.md``::

    {"schema": "rbcad-check", "version": 1, "tolerance": REL,
     "files": [{"file": PATH, "file_unit": "INCH"|"MILLIMETRE"|..., "length_unit": "mm", "tolerance": REL,
                "summary": {"exact": N, "near": N, "not_circle": N, "conics": {"ellipse": N, "parabola": N, "hyperbola": N}, "pcurves": N,
                            "native_circles": N, "native_circle_radii": [R, ...], "other_curves": N, "bspline_surfaces": N, "unreadable": N,
                            "surfaces_exact": {"cylinder": N, "cone": N, "sphere": N, "torus": N, "plane": N}},
                "curves": [{"id": EDGE_ID|null, "curve": CURVE_ID|null, "status": "exact"|"near"|"not_circle", "radius": R|null,
                            "center": [x, y, z]|null, "normal": [x, y, z]|null, "sweep": RAD|null,
                            "max_rel_deviation": D, "degree": P, "poles": N,
                            "conic": {"kind": "ellipse"|"parabola"|"hyperbola"|"none", "center": [x, y, z]|null,
                                      "axes": [[x, y, z], [x, y, z]]|null, "semi_axes": [A, B]|null, "vertex": [x, y, z]|null,
                                      "focal_length": F|null, "residual": R|null, "reason": TEXT|null}}, ...],
                "surfaces": [{"id": FACE_ID|null, "rational": bool, "status": "cylinder"|"cone"|"sphere"|"torus"|"plane"|"other"}, ...],
                "unreadable": [{"kind": "edge"|"rational curve"|"face", "index": I|null, "id": ID|null, "curve": CURVE_ID|null,
                                "reason": TEXT}, ...]},
               ...]}

``id`` is the ``#id`` of the entity in the file (``EDGE_CURVE``, ``ADVANCED_FACE``), ``curve`` that of the
edge's B-spline curve; null where OpenCascade's reader does not say.  Lengths are in mm whatever the file's unit (``file_unit`` says which it was);
each distinct edge is counted once however many faces share it.  ``conic`` is present only for ``not_circle``
curves (:func:`rbcad.analysis.conics.classify_conic`: the ellipse, parabola or hyperbola, or ``"none"`` with the reason).
"""

from __future__ import annotations

import argparse
import errno
import json
import os
import sys
from collections import Counter
from collections.abc import Callable, Iterable, Mapping, Sequence
from pathlib import Path
from typing import Any, NoReturn

from rbcad import __version__
from rbcad._threads import one_blas_thread
from rbcad._validate import positive_float, relative_tolerance, shown
from rbcad.cli.arguments import (
    as_options,
    construction,
    direction,
    distinct_output,
    output_suffix,
    ranged_int,
    step_input,
    usage_error,
)
from rbcad.cli.children import MAX_JOBS, checked_jobs, remove_temporaries
from rbcad.cli.engines import ENGINES
from rbcad.cli.wording import counted
from rbcad.constants import (
    CHECK_MEMORY_MB,
    CHECK_SCHEMA_VERSION,
    CHECK_TIMEOUT,
    CHECK_TOLERANCE,
    CONVERT_MEMORY_MB,
    CONVERT_TIMEOUT,
    DEFAULT_DEGREE,
    MAX_DEGREE,
    MIN_DEGREE,
    MODEL_LENGTH_MAX,
    MODEL_LENGTH_MIN,
    NEAR_TOLERANCE,
    SELFCHECK_SAMPLES,
    SOLID_KINDS,
    STEP_SUFFIXES,
)
from rbcad.errors import RbcadError
from rbcad.occ.representation import DEFAULT_REPRESENTATION, ONE_EDGE_REPRESENTATIONS

__all__ = ["main", "build_parser"]

RADIUS_HELP = f"radius in mm (range [{MODEL_LENGTH_MIN:g}, {MODEL_LENGTH_MAX:g}]), default 1"
CHECK_TOL_HELP = (
    f"relative tolerance for 'exact' (default {CHECK_TOLERANCE:g}): real exporters print 11-12 significant digits, so an "
    f"exact circle read back deviates by up to ~1e-10 of its radius; {CHECK_TOLERANCE:g} keeps a factor 10 of margin. "
    f"Curves within {NEAR_TOLERANCE:g} are reported 'near', others 'not_circle'; valid range (0, {NEAR_TOLERANCE:g}). See docs/check.md."
)


class _Parser(argparse.ArgumentParser):
    """argparse that reports bad usage as one line in the words of every other refusal, and exit code 2."""

    def error(self, message: str) -> None:  # type: ignore[override]
        self.exit(2, f"rbcad: error: {usage_error(message)}\n")


def _vector(text: str) -> tuple[float, float, float]:
    try:
        values = tuple(float(p) for p in text.split(","))
    except ValueError:
        values = ()
    if len(values) != 3:
        raise argparse.ArgumentTypeError(f"must be three numbers X,Y,Z, got {shown(text)}")
    return (values[0], values[1], values[2])


def _selfcheck(args: argparse.Namespace) -> int:
    from rbcad.analysis.selfcheck import format_table, run_checks

    checks = run_checks(ranged_int("--samples", args.samples, SELFCHECK_SAMPLES[0], SELFCHECK_SAMPLES[1]))
    print(f"rbcad {__version__} kernel self-check ({args.samples} samples each; eps = 2.22e-16)")
    print(format_table(checks))
    failed = [c for c in checks if not c.ok]
    print(f"{len(checks) - len(failed)} passed, {len(failed)} failed")
    return 1 if failed else 0


def _list(args: argparse.Namespace) -> int:
    from rbcad.circles.registry import CONSTRUCTIONS

    if args.json:
        data = [
            {
                "name": c.name,
                "kind": c.kind,
                "description": c.description,
                "reference": c.reference,
                "parameters": [{"name": p.name, "type": p.type.__name__, "default": p.default, "valid": p.valid} for p in c.parameters],
            }
            for c in CONSTRUCTIONS.values()
        ]
        print(json.dumps(data, indent=1))
        return 0
    for c in CONSTRUCTIONS.values():
        print(f"{c.name}  ({c.kind}, docs/maths.md {c.reference})")
        print(f"    {c.description}")
        for p in c.parameters:
            print(f"    --param {p.name}=<{p.type.__name__}>  default {p.default!r}; valid: {p.valid}")
    return 0


def _params(name: str, items: list[str]) -> dict[str, Any]:
    """The ``--param KEY=VALUE`` items of the construction ``name``, typed, and tried: a value out of its range is
    refused here, naming ``--param KEY`` (:func:`rbcad.cli.arguments.as_options`)."""
    from rbcad.cli.jobs import parse_param

    chosen = construction("NAME", name)
    params = dict(parse_param(chosen, item) for item in items)
    with as_options({key: f"--param {key}" for key in params}):
        chosen.build(**params)
    return params


def _outputs(args: argparse.Namespace) -> None:
    """``-o`` (STEP), ``--stl`` (a mesh) and ``--png`` (a picture) of ``rbcad build``, by suffix, before any work."""
    from rbcad.occ.mesh import MESH_SUFFIXES
    from rbcad.plot import FIGURE_SUFFIXES

    output_suffix("-o/--output", args.output, STEP_SUFFIXES, "STEP")
    if args.stl is not None:
        output_suffix("--stl", args.stl, MESH_SUFFIXES, "a mesh")
    if args.png is not None:
        output_suffix("--png", args.png, FIGURE_SUFFIXES, "a picture")


def _build(args: argparse.Namespace) -> int:
    from rbcad.cli.jobs import build

    params = _params(args.name, args.param)
    _outputs(args)
    report = build(
        args.name,
        args.output,
        radius=args.radius,
        center=args.center,
        normal=direction("--normal", args.normal),
        params=params,
        solid=args.solid,
        height=args.height,
        major_radius=args.major_radius,
        stl=args.stl,
        png=args.png,
        representation=args.representation,
    )
    if args.json:
        print(json.dumps(report, indent=1, default=float))
        return 0
    edge = report["edge"]
    print(
        f"{args.name}: degree {report['degree']}, {counted(report['poles'], 'pole')}, weights {report['weight_range'][0]:.6g} .. {report['weight_range'][1]:.6g}"
    )
    print(
        f"  speed ratio {report['speed_ratio']:.7f}, radial error {report['radial_error']:.2e}, "
        f"certificate {'exact' if report['certificate']['exact'] else 'float'} {'zero' if report['certificate']['is_zero'] else 'NONZERO'}"
    )
    print(
        f"  vs native circle: distance {max(edge['max_distance'], edge['max_distance_native']):.2e}, length error {edge['length_rel_error']:.2e}, "
        f"recognized as a circle: {'yes' if edge['recognized'] else 'NO'}"
        + (f", disc area error {edge['area_rel_error']:.2e}" if edge["area_rel_error"] is not None else "")
    )
    written = report["written"]
    print(
        f"  written ({args.representation}): degree {written['degree']}, {counted(written['poles'], 'pole')}, {counted(written['spans'], 'span')}; "
        f"OpenCascade's own length error {edge['occ_length_rel_error']:.2e}"
        + (f", disc area error {edge['occ_area_rel_error']:.2e}" if edge["occ_area_rel_error"] is not None else "")
    )
    if "solid" in report:
        s = report["solid"]
        print(
            f"  solid {s['kind']}: volume error {s['volume_rel_error']:.2e}, area error {s['area_rel_error']:.2e}, "
            f"distance {max(s['max_distance'], s['max_distance_native']):.2e}, valid {s['valid']}; "
            f"OpenCascade's own volume error {s['occ_volume_rel_error']:.2e}, area error {s['occ_area_rel_error']:.2e}"
        )
    print(f"  wrote {report['step']}" + "".join(f", {report[k]}" for k in ("stl", "png") if k in report))
    return 0


def _plot(args: argparse.Namespace) -> int:
    from rbcad import plot

    params = _params(args.name, args.param)
    output_suffix("-o/--output", args.output, plot.FIGURE_SUFFIXES, "a picture")
    curve = construction("NAME", args.name).build(**params)
    figure = plot.speed_figure(curve, title=args.name) if args.speed else plot.curve_figure(curve, title=args.name)
    plot.save(figure, args.output)
    print(f"wrote {args.output}")
    return 0


def _gallery(args: argparse.Namespace) -> int:
    from rbcad.cli.jobs import gallery, gallery_jobs
    from rbcad.cli.progress import Progress

    with Progress(len(gallery_jobs()), "model") as progress:
        reports = gallery(args.out, progress.advance)
    bad = [r["label"] for r in reports if not r["edge"]["recognized"] or ("solid" in r and not r["solid"]["valid"])]
    print(f"wrote {counted(len(reports), 'model')} to {args.out} (README.md, STEP, STL, PNG)")
    if bad:
        print(f"not recognized / invalid: {', '.join(bad)}", file=sys.stderr)
        return 1
    return 0


def _check(args: argparse.Namespace) -> int:
    import time

    from rbcad.cli.check import check_batch, check_targets, report_lines, summary_table, verdict
    from rbcad.cli.progress import Progress

    relative_tolerance("--tol", args.tol, NEAR_TOLERANCE, "relative; 'near' begins there")
    timeout = positive_float("--timeout", args.timeout)
    _memory(args.memory)
    checked_jobs(args.jobs)
    engine = _engine(args)
    if args.results is not None:
        return _check_resumable(args, engine, timeout)
    files = check_targets(args.files)
    single = len(files) == 1 and not any(Path(p).is_dir() for p in args.files)
    start = time.perf_counter()
    with Progress(len(files), "file", enabled=not single) as progress:

        def done(report: dict[str, Any]) -> None:
            progress.advance(report["file"])
            if args.jsonl:
                print(json.dumps(report), flush=True)

        reports = check_batch(files, args.tol, timeout, args.memory, args.jobs, done, engine)
    failed = [r for r in reports if "error" in r]
    if single and failed:  # one file: its error is the command's error
        raise RbcadError(failed[0]["error"])
    if args.json:
        print(json.dumps({"schema": "rbcad-check", "version": CHECK_SCHEMA_VERSION, "tolerance": args.tol, "files": reports}, indent=1))
    elif not args.jsonl:
        for report in reports if single or args.details else []:
            print("\n".join(report_lines(report)))
        if not single:
            print("\n".join(summary_table(reports, time.perf_counter() - start)))
    if failed:
        print(f"rbcad: error: {len(failed)} of {len(reports)} files could not be checked (first: {failed[0]['error']})", file=sys.stderr)
        return 2
    return 1 if args.strict and any(verdict(r) == "review" for r in reports) else 0


def _check_resumable(args: argparse.Namespace, engine: Any, timeout: float) -> int:
    """``rbcad check --results FILE``: the files not yet in FILE, each appended as it is done; the totals from FILE."""
    from rbcad.cli.check import CheckJob, totals, verdict
    from rbcad.cli.results import walk

    for path in args.files:  # a typo is refused before any work, as without --results
        step_input(path)
    job = CheckJob(args.tol, timeout, args.memory)
    counts = _resumable(args, engine, walk(args.files), job, Path, "file", verdict, totals)
    return 2 if counts["error"] else 1 if args.strict and counts["review"] else 0


def _resumable(
    args: argparse.Namespace,
    engine: Any,
    items: Iterable[Any],
    one: Callable[[Any], dict[str, Any]],
    source_of: Callable[[Any], Path],
    label: str,
    outcome: Callable[[dict[str, Any]], str],
    totals: Callable[[Mapping[str, int], float], str],
) -> Counter[str]:
    """``--results`` FILE: the items it does not record done and appended (:func:`rbcad.cli.results.record_each`),
    a progress bar and ``--jsonl`` as they are done, then FILE's totals.  Returns how many files of FILE have each
    outcome."""
    import time

    from rbcad.cli.progress import Progress
    from rbcad.cli.results import record_each

    for flag in ("json", "details"):
        if getattr(args, flag, False):
            raise RbcadError(f"--{flag} must not be given with --results: FILE holds every report, read it (docs/corpora.md)")
    start = time.perf_counter()
    with Progress(None, "file") as progress:

        def done(report: dict[str, Any], path: str) -> None:
            progress.advance(str(report.get(label, path)))
            if args.jsonl:
                print(json.dumps(report), flush=True)

        before, counts = record_each(args.results, engine, items, one, source_of, outcome, done)
    if not args.jsonl:
        print(f"{args.results}: {progress.done} done now, {before} recorded before; {totals(counts, time.perf_counter() - start)}")
    if counts["error"]:
        print(f"rbcad: error: {counts['error']} files of {args.results} failed (their lines there say why)", file=sys.stderr)
    return counts


def _engine(args: argparse.Namespace) -> Any:
    """The :class:`rbcad.cli.engines.Engine` of ``--engine``, ``--jobs`` and ``--address``."""
    from rbcad.cli.engines import Engine

    return Engine(args.engine, args.jobs, args.address)


def _memory(memory_mb: int) -> int:
    return ranged_int("--memory", memory_mb, 1024, 1 << 20, "MiB; OpenCascade alone maps ~700 MiB")


def _limits(args: argparse.Namespace, doing: str, failed: str) -> Any:
    """The child's limits: ``--timeout`` and ``--memory``, or the defaults of a conversion."""
    from rbcad.cli.children import Limits

    timeout = CONVERT_TIMEOUT if args.timeout is None else positive_float("--timeout", args.timeout)
    memory = CONVERT_MEMORY_MB if args.memory is None else _memory(args.memory)
    checked_jobs(args.jobs)
    return Limits(timeout, memory, doing, failed)


def _single_target(source: str, target: str) -> str:
    """OUTPUT, or the file of INPUT's name in OUTPUT when that is a folder (as ``cp`` does)."""
    return str(Path(target) / Path(source).name) if Path(target).is_dir() else target


def _one_file(args: argparse.Namespace, job: str, options: dict[str, Any], target: str, limits: Any) -> dict[str, Any]:
    """One file: in this process, or in a child of its own when ``--timeout`` or ``--memory`` is given."""
    from rbcad.cli.folders import FileJob, run_file

    if args.timeout is None and args.memory is None:
        module, name = job.split(":")
        function = getattr(__import__(module, fromlist=[name]), name)
        report: dict[str, Any] = function(args.input, target, **options)
        return report
    return run_file(job, FileJob(Path(args.input), Path(target)), options, limits)


def _folder(
    args: argparse.Namespace, job: str, options: dict[str, Any], suffix: str | None, limits: Any, flag: Callable[[dict[str, Any]], bool]
) -> tuple[int, int]:
    """Every STEP file under INPUT to OUTPUT, each in a child of its own; a progress bar, ``--jsonl``, the table (or,
    with ``--results``, the files FILE does not record, and FILE's totals).  How many failed and how many ``flag``
    marks."""
    import time

    from rbcad.cli.folders import FolderJob, folder_jobs, lazy_folder_jobs, outcome, run_folder, summary_table, totals
    from rbcad.cli.progress import Progress

    engine = _engine(args)
    if args.results is not None:
        items = lazy_folder_jobs(args.input, args.output, suffix)
        one = FolderJob(job, options, limits, args.force)
        counts = _resumable(args, engine, items, one, lambda item: item.source, "input", lambda r: outcome(r, flag), totals)
        return counts["error"], counts["incomplete"]
    files = folder_jobs(args.input, args.output, suffix)
    start = time.perf_counter()
    with Progress(len(files), "file") as progress:

        def done(report: dict[str, Any]) -> None:
            progress.advance(report["input"])
            if args.jsonl:
                print(json.dumps(report), flush=True)

        reports = run_folder(files, job, options, limits, args.jobs, args.force, done, engine)
    if args.json:
        print(json.dumps({"files": reports}, indent=1))
    elif not args.jsonl:
        print("\n".join(summary_table(reports, time.perf_counter() - start)))
    failed = [r for r in reports if "error" in r]
    if failed:
        print(f"rbcad: error: {len(failed)} of {len(reports)} files failed (first: {failed[0]['error']})", file=sys.stderr)
    return len(failed), sum(flag(r) for r in reports if "error" not in r)


def _convert(args: argparse.Namespace) -> int:
    from rbcad.cli.convert import JOB, check_options, incomplete, report_lines

    check_options(args.to, args.degree, args.tol)
    options = {"to": args.to, "degree": args.degree, "tol": args.tol}
    limits = _limits(args, "converting it", "it could not be converted")
    target = _single_target(args.input, args.output)
    distinct_output(args.input, target)
    if step_input(args.input).is_dir():
        failed, flagged = _folder(args, JOB, options, None, limits, lambda r: "skipped" not in r and incomplete(r))
        return 2 if failed else 1 if args.strict and flagged else 0
    output_suffix("OUTPUT", target, STEP_SUFFIXES, "convert writes STEP")
    report = _one_file(args, JOB, options, target, limits)
    print(json.dumps(report, indent=1) if args.json else "\n".join(report_lines(report)))
    return 1 if args.strict and incomplete(report) else 0


def _export(args: argparse.Namespace) -> int:
    from rbcad.cli.export import FORMATS, JOB, check_folder_options

    limits = _limits(args, "exporting it", "it could not be exported")
    if args.degree is not None:
        ranged_int("--degree", args.degree, MIN_DEGREE, MAX_DEGREE)
    if Path(args.input).is_dir():
        suffix = check_folder_options(args.format, args.degree)
        failed, _ = _folder(args, JOB, {"degree": args.degree}, suffix, limits, lambda r: False)
        return 2 if failed else 0
    if args.format is not None:
        raise RbcadError(f"--format is for a folder as INPUT (a file's format is OUTPUT's suffix), got --format {args.format!r}")
    is_name = not (Path(args.input).suffix.lower() in STEP_SUFFIXES or Path(args.input).exists())
    if not is_name:
        step_input(args.input)
    output_suffix("OUTPUT", args.output, tuple(FORMATS), "its format")
    options: dict[str, Any] = {"degree": args.degree}
    if is_name:
        options |= {"params": _params(args.input, args.param), "radius": args.radius, "center": args.center}
        options["normal"] = direction("--normal", args.normal)
    report = _one_file(args, JOB, options, args.output, limits)
    if args.json:
        print(json.dumps(report, indent=1))
    else:
        print(f"{report['input']} -> {report['output']} ({report['format']}): {_exported(report)}")
    return 0


def _exported(report: dict[str, Any]) -> str:
    """What ``rbcad export`` wrote, in words."""
    if "poles" in report:
        return f"degree {report['degree']}, {counted(report['poles'], 'pole')}"
    if "patches" in report:
        return (
            f"{counted(report['shapes'], 'shape')} as {counted(report['patches'], 'patch')} of degree {report['degree']}, "
            f"{counted(report['interfaces'], 'interface')}, "
            f"{report['boundary_sides']} boundary and {report['degenerate_sides']} degenerate sides"
        )
    what = (
        f"{counted(report['shapes'], 'shape')}, {report['exact_faces']} of {report['faces']} faces and {report['exact_edges']} of "
        f"{report['edges']} edges exact B-splines of degree {report['degree']}"
    )
    if report["kept"]["faces"] or report["kept"]["edges"]:
        what += f"; {report['kept']['faces']} faces and {report['kept']['edges']} edges kept at degree {report['kept_degree']}"
    return what


def _batch_options(p: argparse.ArgumentParser, what: str) -> None:
    """``--jobs``, ``--timeout``, ``--memory``, ``--jsonl``, ``--force``: the options of a folder as INPUT."""
    p.add_argument(
        "--jobs",
        type=int,
        default=1,
        metavar="N",
        help=f"with folders: files {what} at a time, each in its own child (default 1, range [1, {MAX_JOBS}])",
    )
    p.add_argument(
        "--timeout",
        type=float,
        default=None,
        metavar="SECONDS",
        help=f"wall-clock limit of the child that does one file (default {CONVERT_TIMEOUT:g} with folders; given with one file, "
        "that file runs in a child too)",
    )
    p.add_argument(
        "--memory",
        type=int,
        default=None,
        metavar="MIB",
        help=f"address-space limit of that child in MiB (default {CONVERT_MEMORY_MB} with folders, range [1024, 1048576])",
    )
    p.add_argument("--jsonl", action="store_true", help="with folders: print one JSON line per file as each is done")
    p.add_argument("--force", action="store_true", help="with folders: redo outputs that are already there and newer than their input")
    _corpus_options(p)


def _corpus_options(p: argparse.ArgumentParser) -> None:
    """``--results``, ``--engine``, ``--address``: a corpus, resumable, here or on a Ray cluster (docs/corpora.md)."""
    p.add_argument(
        "--results",
        default=None,
        metavar="FILE.jsonl",
        help="append each file's result to FILE as it is done; a second run skips the files FILE records unchanged "
        "(resumable; the totals are read from FILE)",
    )
    p.add_argument(
        "--engine",
        choices=ENGINES,
        default="local",
        help="where the files are done: local (--jobs children here, the default) or ray (tasks on a Ray cluster; needs rbcad[cluster])",
    )
    p.add_argument(
        "--address",
        default=None,
        metavar="ADDRESS",
        help="with --engine ray: the cluster to join (auto, or HOST:PORT); default: start Ray on this machine",
    )


def _add_list(commands: Any) -> None:
    """``rbcad list``: every named construction"""
    p = commands.add_parser("list", help="every named construction with its parameters", description="List every named construction.")
    p.add_argument("--json", action="store_true", help="print JSON")
    p.set_defaults(run=_list)


def _add_build(commands: Any) -> None:
    """``rbcad build``: one construction (and solid) to STEP, compared with native"""
    p = commands.add_parser(
        "build",
        help="build one construction (and solid), write STEP, compare with native",
        description="Build a construction, write full-precision STEP and print the comparison with the native circle or solid.",
    )
    p.add_argument("name", metavar="NAME", help="a construction name (see 'rbcad list')")
    p.add_argument("-o", "--output", required=True, metavar="OUT.step", help="the STEP file to write (.step or .stp)")
    p.add_argument("--radius", type=float, default=1.0, help=RADIUS_HELP)
    p.add_argument("--center", type=_vector, default=(0.0, 0.0, 0.0), metavar="X,Y,Z", help="centre, default 0,0,0")
    p.add_argument("--normal", type=_vector, default=(0.0, 0.0, 1.0), metavar="X,Y,Z", help="plane normal, default 0,0,1")
    p.add_argument(
        "--param", action="append", default=[], metavar="KEY=VALUE", help="a construction parameter (repeatable); angles may use pi"
    )
    p.add_argument("--solid", choices=SOLID_KINDS, help="make a solid")
    p.add_argument("--height", type=float, default=1.0, help="height of extruded / cylinder / cone solids in mm, default 1")
    p.add_argument("--major-radius", type=float, default=None, help="major radius of a torus in mm (default 3 x radius)")
    p.add_argument("--stl", default=None, metavar="MESH", help="also write a mesh of the solid (.stl, .ply or .glb; needs --solid)")
    p.add_argument("--png", default=None, metavar="PICTURE", help="also write a picture of the construction (.png or .svg)")
    p.add_argument(
        "--representation",
        choices=ONE_EDGE_REPRESENTATIONS,
        default=DEFAULT_REPRESENTATION,
        help="how the curve is handed to OpenCascade (default measurable: knots added so that OpenCascade's own "
        "length/area/volume are right; as-built: the construction's own knots); see rbcad.occ.representation",
    )
    p.add_argument("--json", action="store_true", help="print the report as JSON")
    p.set_defaults(run=_build)


def _add_plot(commands: Any) -> None:
    """``rbcad plot``: a picture of a construction"""
    p = commands.add_parser(
        "plot",
        help="picture of a construction (PNG or SVG)",
        description="Draw a construction: curve, control polygon, weights, points at infinity.",
    )
    p.add_argument("name", metavar="NAME", help="a construction name (see 'rbcad list')")
    p.add_argument("-o", "--output", required=True, metavar="PICTURE", help="the picture to write (.png or .svg)")
    p.add_argument(
        "--param", action="append", default=[], metavar="KEY=VALUE", help="a construction parameter (repeatable); angles may use pi"
    )
    p.add_argument("--speed", action="store_true", help="draw the speed profile |C'(t)| instead")
    p.set_defaults(run=_plot)


def _add_gallery(commands: Any) -> None:
    """``rbcad gallery``: every construction and solid to files"""
    p = commands.add_parser(
        "gallery",
        help="every construction and solid to STEP, STL, PNG and a README",
        description="Write the gallery (deterministic files).",
    )
    p.add_argument("--out", default="exports", metavar="FOLDER", help="the folder to write (made if missing), default exports")
    p.set_defaults(run=_gallery)


def _add_check(commands: Any) -> None:
    """``rbcad check``: are the rational curves of STEP files exact circles?"""
    p = commands.add_parser(
        "check",
        help="are the rational curves of STEP files exact circles?",
        description="Check STEP files from any CAD system for exact circles and canonical B-spline surfaces. "
        "Folders are searched for *.step and *.stp (any case); each file is read in a child process of its own.",
    )
    p.add_argument("files", nargs="+", metavar="PATH", help="STEP files and folders")
    p.add_argument("--json", action="store_true", help="print one JSON document when all are done (schema in docs/check.md; version 1)")
    p.add_argument("--jsonl", action="store_true", help="print one JSON line per file as each is done (the --json file entries)")
    p.add_argument("--details", action="store_true", help="with several files, print each file's report before the summary table")
    p.add_argument(
        "--jobs",
        type=int,
        default=1,
        metavar="N",
        help=f"files checked at a time, each in its own child (default 1, range [1, {MAX_JOBS}])",
    )
    p.add_argument("--tol", type=float, default=CHECK_TOLERANCE, metavar="REL", help=CHECK_TOL_HELP)
    p.add_argument(
        "--strict", action="store_true", help="exit 1 when any rational curve is not an exact circle, or anything was unreadable"
    )
    p.add_argument(
        "--timeout",
        type=float,
        default=CHECK_TIMEOUT,
        metavar="SECONDS",
        help=f"wall-clock limit for reading one file (default {CHECK_TIMEOUT:g}); the reader runs in a child process",
    )
    p.add_argument(
        "--memory",
        type=int,
        default=CHECK_MEMORY_MB,
        metavar="MIB",
        help=f"address-space limit of that child in MiB (default {CHECK_MEMORY_MB}, range [1024, 1048576])",
    )
    _corpus_options(p)
    p.set_defaults(run=_check)


def _add_convert(commands: Any) -> None:
    """``rbcad convert``: a STEP model to exact NURBS, or back to native geometry"""
    p = commands.add_parser(
        "convert",
        help="a STEP model to exact NURBS of one degree, or back to native circles and surfaces",
        description="Convert every curve and surface of a STEP model: --to nurbs makes each an exact B-spline of --degree "
        "(lines, planes, circles, cylinders, cones, spheres, tori, revolutions, extrusions exact; topology kept); --to native "
        "replaces each B-spline that is exactly a circle, line, plane, cylinder, cone, sphere or torus by OpenCascade's native "
        "geometry. Names, assembly structure and colours are kept; 17 digits; OUTPUT is written atomically.",
    )
    p.add_argument("input", metavar="INPUT", help="the STEP file to read, or a folder: every *.step / *.stp under it")
    p.add_argument(
        "output",
        metavar="OUTPUT",
        help="the STEP file to write (not INPUT; a folder: the file of INPUT's name there), or with a folder as INPUT the "
        "folder to write (made if missing; the same relative paths)",
    )
    p.add_argument("--to", choices=("nurbs", "native"), required=True, help="nurbs: all B-splines of --degree; native: analytic geometry")
    p.add_argument(
        "--degree",
        type=int,
        default=DEFAULT_DEGREE,
        metavar="P",
        help=f"degree of every curve and surface with --to nurbs (range [{MIN_DEGREE}, {MAX_DEGREE}], default {DEFAULT_DEGREE})",
    )
    p.add_argument(
        "--tol",
        type=float,
        default=CHECK_TOLERANCE,
        metavar="REL",
        help=f"with --to native: relative tolerance for 'exact' (default {CHECK_TOLERANCE:g}, range (0, {NEAR_TOLERANCE:g}))",
    )
    p.add_argument("--json", action="store_true", help="print the report as JSON")
    p.add_argument("--strict", action="store_true", help="exit 1 when any face or edge was kept or approximated (--to nurbs)")
    _batch_options(p, "converted")
    p.set_defaults(run=_convert)


def _add_export(commands: Any) -> None:
    """``rbcad export``: exact NURBS to another format"""
    p = commands.add_parser(
        "export",
        help="exact NURBS to splipy (.g2), G+Smo (.xml), Rhino (.3dm), DXF, IGES or STEP, the format from OUTPUT's suffix",
        description="Write a construction (as in 'rbcad build') or a STEP model as exact NURBS in the format of OUTPUT's suffix: "
        ".g2 (splipy), .xml (G+Smo), .3dm (rhino3dm), .dxf (exact SPLINE, ezdxf), .igs/.iges and .step/.stp (17 digits, "
        "OpenCascade). A STEP model becomes exact NURBS of --degree: whole to .step and .igs/.iges; its faces as untrimmed "
        "patches to .g2, .xml (with the multi-patch interfaces and boundary) and .3dm (a layer per product) - a trimmed face "
        "exits 2 naming it. Written atomically.",
    )
    p.add_argument("input", metavar="INPUT", help="a construction name (see 'rbcad list'), a STEP file, or a folder of STEP files")
    p.add_argument(
        "output", metavar="OUTPUT", help="the file to write: its suffix is the format (with a folder as INPUT: the folder to write)"
    )
    p.add_argument(
        "--format", default=None, metavar="SUFFIX", help="with a folder as INPUT: the outputs' format (g2, xml, 3dm, igs, iges, step, stp)"
    )
    p.add_argument(
        "--degree",
        type=int,
        default=None,
        metavar="P",
        help=f"elevate to degree P (range [{MIN_DEGREE}, {MAX_DEGREE}]; a STEP model: default {DEFAULT_DEGREE})",
    )
    p.add_argument("--param", action="append", default=[], metavar="KEY=VALUE", help="a construction parameter (see 'rbcad list')")
    p.add_argument("--radius", type=float, default=1.0, help=RADIUS_HELP)
    p.add_argument("--center", type=_vector, default=(0.0, 0.0, 0.0), metavar="X,Y,Z", help="centre, default 0,0,0")
    p.add_argument("--normal", type=_vector, default=(0.0, 0.0, 1.0), metavar="X,Y,Z", help="plane normal, default 0,0,1")
    p.add_argument("--json", action="store_true", help="print the report as JSON")
    _batch_options(p, "exported")
    p.set_defaults(run=_export)


def _add_selfcheck(commands: Any) -> None:
    """``rbcad selfcheck``: the kernel measured on the talk's circles"""
    p = commands.add_parser(
        "selfcheck", help="measure the kernel on the talk's circles and print a table", description="Kernel self-check."
    )
    p.add_argument(
        "--samples",
        type=int,
        default=100_001,
        help=f"parameters per curve (default 100001, range [{SELFCHECK_SAMPLES[0]}, {SELFCHECK_SAMPLES[1]}])",
    )
    p.set_defaults(run=_selfcheck)


def build_parser() -> argparse.ArgumentParser:
    """The ``rbcad`` parser: one subcommand each, added by its own function."""
    parser = _Parser(prog="rbcad", description="Exact circles as rational Bézier / NURBS curves: build, plot, export, check.")
    parser.add_argument("--version", action="version", version=f"rbcad {__version__}")
    commands = parser.add_subparsers(dest="command", metavar="COMMAND", parser_class=_Parser)
    for add in (_add_list, _add_build, _add_plot, _add_gallery, _add_check, _add_convert, _add_export, _add_selfcheck):
        add(commands)
    return parser


@one_blas_thread
def main(argv: Sequence[str] | None = None) -> int:
    parser = build_parser()
    args = parser.parse_args(argv)
    if not getattr(args, "run", None):
        parser.print_help()
        return 2
    from rbcad.cli import interrupts

    try:
        with interrupts.handling():  # Ctrl-C, SIGTERM: one line, 130 / 143, nothing half-written, no child left
            return int(args.run(args))
    except KeyboardInterrupt as exc:
        return interrupts.report(exc)
    except RbcadError as exc:
        if getattr(exc, "errno", None) == errno.EPIPE:  # -o /dev/stdout | head: the reader went away
            return 0
        print(f"rbcad: error: {exc}", file=sys.stderr)
        return 2
    except BrokenPipeError:  # the reader of our output went away (e.g. | head)
        return 0
    except OSError as exc:
        print(f"rbcad: error: {exc.filename}: {exc.strerror}" if exc.filename else f"rbcad: error: {exc}", file=sys.stderr)
        return 2


def command() -> NoReturn:
    """The ``rbcad`` console script (and ``python -m rbcad.cli``): :func:`main`, its output flushed, then the process
    ends at once with its exit code (``os._exit``).

    By then every file is written and closed and every child process has ended (the fork server's folder is removed
    here: :func:`rbcad.cli.children.remove_temporaries`); what is skipped is the interpreter's
    teardown, which frees the OpenCascade objects of a converted model one by one (0.25-0.4 s of ``rbcad convert
    featuretype.STEP``, measured: a tenth of the command).  A reader that went away (``| head``) is no error.
    """
    from rbcad.cli import interrupts

    try:
        code = main()
    except KeyboardInterrupt as exc:  # before main's handler was set (the parser, the imports of a command)
        code = interrupts.report(exc)
    interrupts.ignore_signals()  # from here on a Ctrl-C cannot cut the flush into a traceback
    remove_temporaries()
    try:
        sys.stdout.flush()
        sys.stderr.flush()
    except BrokenPipeError:
        pass
    os._exit(code)


if __name__ == "__main__":  # pragma: no cover
    command()
