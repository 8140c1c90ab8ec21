#!/usr/bin/env python
"""The corpus run (issue 22): every STEP file of a corpus through the ``rbcad`` command, verified independently.

For each file of ``../shared/corpus`` (``--corpus``) this runs, each in one fresh process exactly as a user
types it (``.venv/bin/rbcad``, cwd a temporary folder, stdin closed, a wall-clock limit that kills the process
group, an address-space limit)::

    rbcad check FILE --json
    rbcad convert FILE OUT.step --to nurbs --degree P --json        P = 3, 5, 8
    rbcad convert FILE OUT.step --to native --json
    rbcad convert FILE A.step --to native --json                      "roundtrip": three stages,
    rbcad convert A.step B.step --to nurbs --degree 5 --json          stopping at the first that
    rbcad convert B.step C.step --to native --json                    exits non-zero

and, as the baseline, OpenCascade's own ``STEPControl_Reader`` read + ``BRepBuilderAPI_NurbsConvert(shape, True)``
+ ``STEPControl_Writer`` write of the same file in a fresh interpreter (``python scripts/corpus.py --baseline FILE
OUT``; its time includes the interpreter start and the OCP import, as the ``rbcad`` command's does).

Every output of a job that exited 0 is read back in another fresh process with plain OCP (``python
scripts/corpus.py --measure FILE``: ``STEPControl_Reader``, ``TransferRoots``, ``OneShape``, ``BRepCheck_Analyzer``,
``BRepGProp.VolumeProperties_s`` plain and adaptive, distinct faces and solids) and compared with the input read
the same way.  A job is an *invalid result reported as success* when it exited 0 and its output is missing or
unreadable, or is invalid while the input was valid, or has another number of faces or solids, or an adaptive
volume (``Eps`` :data:`ADAPTIVE_EPS`) that moved by more than :data:`VOLUME_TOLERANCE` relative from both of the
input's (its own, and its ``NurbsConvert`` copy's: OpenCascade's integrator is 1.6e-6 off a KiCad inductor's planes,
docs/opencascade.md §32); or when rbcad's
own JSON report contradicts its exit code (``valid_after`` false from a valid input, or ``volume_before`` ->
``volume_after`` beyond that tolerance: OpenCascade's reader can make a file of an invalid shape read back valid).

Outcomes: ``ok`` (exit 0), ``refused`` (exit 2 with its one-line reason), ``failed`` (any other exit code, a
signal, the timeout, or a Python traceback on stderr, whatever the exit code).

One JSON line per (file, command) is appended to ``--results`` as each job finishes (plus one ``input`` line per
file: the measurement of the input), so an interrupted run resumes where it stopped (``--fresh`` starts over);
the markdown table of every recorded job of the files selected goes to stdout (or ``--table FILE``).

Run it through ``scripts/corpus`` (which prepares ``.venv``)::

    scripts/corpus --limit 4 --jobs 1 --results /tmp/corpus-test.jsonl
    scripts/corpus --files 'c_elec*' --jobs 1
    scripts/corpus                       # the whole corpus, 2 jobs: hours
    scripts/corpus --table-only          # the table of what benchmarks/corpus.jsonl holds, nothing run
"""

from __future__ import annotations

import argparse
import contextlib
import datetime
import fnmatch
import json
import math
import os
import re
import resource
import shutil
import signal
import subprocess
import sys
import tempfile
import threading
import time
import traceback
from collections import Counter
from collections.abc import Callable, Iterable, Sequence
from concurrent.futures import Future, ThreadPoolExecutor, as_completed
from dataclasses import dataclass, field
from pathlib import Path
from typing import Any

ROOT = Path(__file__).resolve().parents[1]
DEFAULT_CORPUS = Path(__file__).resolve().parents[2] / "shared" / "corpus"
DEFAULT_RESULTS = ROOT / "benchmarks" / "corpus.jsonl"
STEP_SUFFIXES = (".step", ".stp")
#: The jobs of every file, in the order they are run and tabulated.
COMMANDS = ("check", "nurbs-3", "nurbs-5", "nurbs-8", "native", "roundtrip", "baseline")
#: The round trip's stages: (name, input, output, extra arguments).
ROUNDTRIP = (
    ("native", "FILE", "A.step", ["--to", "native"]),
    ("nurbs-5", "A.step", "B.step", ["--to", "nurbs", "--degree", "5"]),
    ("native", "B.step", "C.step", ["--to", "native"]),
)
#: Largest relative change of OpenCascade's volume still counted as "unchanged".
VOLUME_TOLERANCE = 1e-6
#: ``Eps`` of OpenCascade's adaptive volume (``BRepGProp.VolumeProperties_s(shape, props, Eps)``), the one compared
#: with VOLUME_TOLERANCE: its plain volume (no Eps) is off by up to ~1e-4 on B-spline faces (kicad/c_elec_10x7.7.step
#: as exact degree-3 NURBS: 8e-5 plain, 5e-10 adaptive), which would flag exact conversions.
ADAPTIVE_EPS = 1e-9
#: ``Eps`` of OpenCascade's Gauss–Kronrod volume (``BRepGProp.VolumePropertiesGK_s``): the third opinion on an output
#: whose adaptive volume alone moved (trj6_k1-pe-203.stp: the input's adaptive volume 9082.77 at Eps 1e-9, 9008.56 at
#: 1e-12, its Gauss–Kronrod one 8956.6995481, the converted file's 8956.6995481 to 5e-13; seconds to minutes a file).
GK_EPS = 1e-10
#: The Gauss–Kronrod measure's wall-clock limit, in job timeouts: the judge's own measure, not what a user runs
#: (kicad/Inductor_Wurth-HCI-1350.stp as exact degree-3 NURBS: 296 s by the XCAF reader, alone on the machine).
GK_TIMEOUT_FACTOR = 4.0
#: The prefix of the measurement's line on stdout (OpenCascade's reader prints there too).
MEASURE_TAG = "RBCAD-CORPUS-MEASURE "
TRACEBACK = "Traceback (most recent call last)"
MB = 1e6


# ----------------------------------------------------------------------------------------------------------------
# The two helper modes, each run as a fresh process of its own: plain OpenCascade, no rbcad.


def _read_plain(source: str, mode: str) -> Any:
    """``source`` read by ``STEPControl_Reader`` (all roots, one shape), or None after one line on stderr."""
    from OCP.IFSelect import IFSelect_ReturnStatus
    from OCP.STEPControl import STEPControl_Reader

    reader = STEPControl_Reader()
    if reader.ReadFile(source) != IFSelect_ReturnStatus.IFSelect_RetDone:
        print(f"{mode}: error: {source}: STEPControl_Reader.ReadFile failed", file=sys.stderr)
        return None
    reader.TransferRoots()
    shape = reader.OneShape()
    if shape.IsNull():
        print(f"{mode}: error: {source}: no shape transferred", file=sys.stderr)
        return None
    return shape


def _read_xcaf(source: str, mode: str) -> Any:
    """``source`` read by OpenCascade's XCAF reader, ``STEPCAFControl_Reader``: the compound of the document's free
    shapes (what rbcad and build123d's ``import_step`` read), or None after one line on stderr."""
    from OCP.BRep import BRep_Builder
    from OCP.IFSelect import IFSelect_ReturnStatus
    from OCP.STEPCAFControl import STEPCAFControl_Reader
    from OCP.TCollection import TCollection_ExtendedString
    from OCP.TDocStd import TDocStd_Document
    from OCP.TopoDS import TopoDS_Compound
    from OCP.XCAFDoc import XCAFDoc_DocumentTool

    try:  # OCP 8
        from OCP.collections import Sequence_TDF_Label as LabelSequence
    except ImportError:  # OCP 7.9
        from OCP.TDF import TDF_LabelSequence as LabelSequence

    reader = STEPCAFControl_Reader()
    document = TDocStd_Document(TCollection_ExtendedString("XmlXCAF"))
    if reader.ReadFile(source) != IFSelect_ReturnStatus.IFSelect_RetDone or not reader.Transfer(document):
        print(f"{mode}: error: {source}: STEPCAFControl_Reader could not read or transfer it", file=sys.stderr)
        return None
    tool = XCAFDoc_DocumentTool.ShapeTool_s(document.Main())
    labels = LabelSequence()
    tool.GetFreeShapes(labels)
    compound, builder = TopoDS_Compound(), BRep_Builder()
    builder.MakeCompound(compound)
    for i in range(1, labels.Length() + 1):
        builder.Add(compound, tool.GetShape_s(labels.Value(i)))
    return compound


def baseline(source: str, target: str) -> int:
    """OpenCascade's own read + ``BRepBuilderAPI_NurbsConvert(shape, True)`` + write of ``source`` to ``target``.

    Parameters
    ----------
    source, target : str
        The STEP file to read and the STEP file to write.

    Returns
    -------
    int
        0 when written, 2 (with one line on stderr) when OpenCascade could not read, convert or write.
    """
    from OCP.BRepBuilderAPI import BRepBuilderAPI_NurbsConvert
    from OCP.IFSelect import IFSelect_ReturnStatus
    from OCP.STEPControl import STEPControl_StepModelType, STEPControl_Writer

    shape = _read_plain(source, "baseline")
    if shape is None:
        return 2
    converter = BRepBuilderAPI_NurbsConvert(shape, True)
    if not converter.IsDone():
        print(f"baseline: error: {source}: BRepBuilderAPI_NurbsConvert failed", file=sys.stderr)
        return 2
    writer = STEPControl_Writer()
    if writer.Transfer(converter.Shape(), STEPControl_StepModelType.STEPControl_AsIs) != IFSelect_ReturnStatus.IFSelect_RetDone:
        print(f"baseline: error: {source}: STEPControl_Writer.Transfer failed", file=sys.stderr)
        return 2
    if writer.Write(target) != IFSelect_ReturnStatus.IFSelect_RetDone:
        print(f"baseline: error: {target}: STEPControl_Writer.Write failed", file=sys.stderr)
        return 2
    return 0


def measure(source: str, copy: bool = False, xcaf: bool = False, gk: bool = False) -> int:
    """Print one tagged JSON line: ``source`` read by plain OpenCascade, its validity, volume, faces and solids.

    Parameters
    ----------
    source : str
        The STEP file.
    copy : bool
        Also the adaptive volume of its ``BRepBuilderAPI_NurbsConvert`` copy (``volume_adaptive_nurbs``): a second
        measurement of an input, where OpenCascade's integrator is 1e-8 off a plane face with many edges and 1.6e-6
        off the KiCad inductor it bounds (docs/opencascade.md §32), its two measurements 1.6e-6 apart.
    xcaf : bool
        Read by ``STEPCAFControl_Reader`` (its free shapes) instead of ``STEPControl_Reader.OneShape()``: the second
        opinion on an output the first reading calls changed (the two read some files differently: every solid twice
        from 4 roots, or no face at all).
    gk : bool
        Also OpenCascade's Gauss–Kronrod volume (``volume_gk``, ``VolumePropertiesGK_s`` with Eps :data:`GK_EPS`):
        the third opinion on an output whose adaptive volume alone moved.

    Returns
    -------
    int
        0 with the line printed; 2 (one line on stderr) when the file does not read or holds no shape.
    """
    from OCP.BRepCheck import BRepCheck_Analyzer
    from OCP.BRepGProp import BRepGProp
    from OCP.GProp import GProp_GProps
    from OCP.TopAbs import TopAbs_ShapeEnum
    from OCP.TopExp import TopExp, TopExp_Explorer

    try:  # OCP 8
        from OCP.collections import IndexedMap_TopoDS_Shape_TopTools_ShapeMapHasher as IndexedMapOfShape
    except ImportError:  # OCP 7.9
        from OCP.TopTools import TopTools_IndexedMapOfShape as IndexedMapOfShape

    start = time.perf_counter()
    shape = (_read_xcaf if xcaf else _read_plain)(source, "measure")
    if shape is None:
        return 2

    def count(kind: Any) -> int:
        found = IndexedMapOfShape()
        TopExp.MapShapes_s(shape, kind, found)
        return int(found.Extent())

    def uses(kind: Any) -> int:
        explorer, found = TopExp_Explorer(shape, kind), 0
        while explorer.More():
            found += 1
            explorer.Next()
        return found

    props, surface = GProp_GProps(), GProp_GProps()
    BRepGProp.VolumeProperties_s(shape, props)
    BRepGProp.SurfaceProperties_s(shape, surface)
    result: dict[str, Any] = {
        "valid": bool(BRepCheck_Analyzer(shape).IsValid()),
        "volume": float(props.Mass()),
        "area": float(surface.Mass()),
        "faces": count(TopAbs_ShapeEnum.TopAbs_FACE),
        "solids": count(TopAbs_ShapeEnum.TopAbs_SOLID),
        "face_uses": uses(TopAbs_ShapeEnum.TopAbs_FACE),
        "solid_uses": uses(TopAbs_ShapeEnum.TopAbs_SOLID),
        "seconds": round(time.perf_counter() - start, 3),
    }
    print(MEASURE_TAG + json.dumps(result), flush=True)  # should the adaptive volume not finish, this much is known
    adaptive, adaptive_surface = GProp_GProps(), GProp_GProps()
    error = BRepGProp.VolumeProperties_s(shape, adaptive, ADAPTIVE_EPS)
    BRepGProp.SurfaceProperties_s(shape, adaptive_surface, ADAPTIVE_EPS)
    result.update(
        volume_adaptive=float(adaptive.Mass()),
        volume_adaptive_error=float(error),
        area_adaptive=float(adaptive_surface.Mass()),
        seconds=round(time.perf_counter() - start, 3),
    )
    print(MEASURE_TAG + json.dumps(result), flush=True)
    if copy:
        from OCP.BRepBuilderAPI import BRepBuilderAPI_NurbsConvert

        converted, other, other_surface = BRepBuilderAPI_NurbsConvert(shape, True).Shape(), GProp_GProps(), GProp_GProps()
        BRepGProp.VolumeProperties_s(converted, other, ADAPTIVE_EPS)
        BRepGProp.SurfaceProperties_s(converted, other_surface, ADAPTIVE_EPS)
        result.update(
            volume_adaptive_nurbs=float(other.Mass()),
            area_adaptive_nurbs=float(other_surface.Mass()),
            seconds=round(time.perf_counter() - start, 3),
        )
        print(MEASURE_TAG + json.dumps(result), flush=True)
    if gk:
        kronrod = GProp_GProps()
        BRepGProp.VolumePropertiesGK_s(shape, kronrod, GK_EPS)
        result.update(volume_gk=float(kronrod.Mass()), seconds=round(time.perf_counter() - start, 3))
        print(MEASURE_TAG + json.dumps(result), flush=True)
    return 0


# ----------------------------------------------------------------------------------------------------------------
# Processes: one at a time per worker thread, each in a session of its own under the limits.


@dataclass
class Finished:
    """One process as it ended.

    Attributes
    ----------
    args : list of str
        The command line.
    code : int or None
        The exit code (negative: killed by that signal); None when it ran out of time.
    seconds : float
        Wall-clock time of the whole process.
    stdout, stderr : str
        What it printed.
    """

    args: list[str]
    code: int | None
    seconds: float
    stdout: str
    stderr: str

    @property
    def has_traceback(self) -> bool:
        """Whether a Python traceback is on stderr (always a failure)."""
        return TRACEBACK in self.stderr

    @property
    def last_line(self) -> str:
        """The last non-blank line of stderr (the one-line error); for a timeout, that it was killed."""
        lines = [line.strip() for line in self.stderr.splitlines() if line.strip()]
        if self.code is None:
            return f"killed after {self.seconds:.0f} s" + (f" (last said: {lines[-1]})" if lines else "")
        if lines:
            return lines[-1]
        return f"killed by {self.outcome()[1]}, nothing on stderr" if self.code < 0 else ""

    def outcome(self) -> tuple[str, str | None]:
        """``(status, failure)``: ``ok``/``refused``/``failed`` and, when failed, what failed."""
        if self.code is None:
            return "failed", "timeout"
        if self.code < 0:
            try:
                name = signal.Signals(-self.code).name
            except ValueError:
                name = f"signal {-self.code}"
            return "failed", name
        if self.has_traceback:
            return "failed", "traceback"
        if self.code == 0:
            return "ok", None
        if self.code == 2:
            return "refused", None
        return "failed", f"exit {self.code}"


class Interrupted(Exception):
    """The run was stopped (Ctrl-C): the job's record must not be written."""


@dataclass
class Runner:
    """Starts the processes of every worker under the limits and kills them all on request.

    Attributes
    ----------
    timeout : float
        Wall-clock limit of one process, in seconds.
    memory_mib : int
        Address-space limit of one process, in MiB.
    """

    timeout: float
    memory_mib: int
    stopped: threading.Event = field(default_factory=threading.Event)
    _live: set[subprocess.Popen[str]] = field(default_factory=set)
    _lock: threading.Lock = field(default_factory=threading.Lock)

    def _limit(self) -> None:
        """In the child between fork and exec: the address-space limit (nothing here may take a lock)."""
        limit = self.memory_mib << 20
        resource.setrlimit(resource.RLIMIT_AS, (limit, limit))

    @staticmethod
    def _kill(process: subprocess.Popen[str]) -> None:
        with contextlib.suppress(ProcessLookupError, PermissionError):
            os.killpg(process.pid, signal.SIGKILL)

    def run(self, args: Sequence[str], cwd: Path, timeout: float | None = None) -> Finished:
        """Run ``args`` in ``cwd`` to its end, its time limit or the stop of the run.

        Parameters
        ----------
        args : sequence of str
            The command line (no shell).
        cwd : Path
            Its working directory.
        timeout : float, optional
            Its wall-clock limit in seconds (default :attr:`timeout`).

        Returns
        -------
        Finished
            How it ended.

        Raises
        ------
        Interrupted
            When the run was stopped before or while it ran.
        """
        if self.stopped.is_set():
            raise Interrupted
        start = time.perf_counter()
        process = subprocess.Popen(
            list(args),
            cwd=cwd,
            stdin=subprocess.DEVNULL,
            stdout=subprocess.PIPE,
            stderr=subprocess.PIPE,
            text=True,
            errors="replace",
            start_new_session=True,  # its own process group: the timeout kills its children too; Ctrl-C does not reach it
            preexec_fn=self._limit,
        )
        with self._lock:
            self._live.add(process)
        try:
            try:
                out, err = process.communicate(timeout=self.timeout if timeout is None else timeout)
                code: int | None = process.returncode
            except subprocess.TimeoutExpired:
                self._kill(process)
                out, err = process.communicate()
                code = None
            seconds = time.perf_counter() - start
            self._kill(process)  # whatever it left behind in its group
        finally:
            with self._lock:
                self._live.discard(process)
        if self.stopped.is_set():
            raise Interrupted
        return Finished(list(args), code, seconds, out, err)

    def stop(self) -> None:
        """Stop the run: kill every running process group; no new process starts."""
        self.stopped.set()
        with self._lock:
            live = list(self._live)
        for process in live:
            self._kill(process)


# ----------------------------------------------------------------------------------------------------------------
# Jobs


def _json_report(stdout: str) -> Any:
    """The JSON document a command printed on stdout, or None."""
    text = stdout.strip()
    if not text:
        return None
    try:
        return json.loads(text)
    except ValueError:
        start = text.find("\n{")  # something printed before the document
        if start >= 0:
            try:
                return json.loads(text[start + 1 :])
            except ValueError:
                return None
    return None


def _slim(report: Any) -> Any:
    """A command's report without its long lists (and the temporary paths), as kept in the results file."""
    if not isinstance(report, dict):
        return report
    if report.get("schema") == "rbcad-check":
        files = report.get("files") or [{}]
        entry = files[0]
        slim = {k: v for k, v in entry.items() if k not in ("curves", "surfaces", "unreadable", "file")}
        slim["curves"] = len(entry.get("curves", []))
        slim["surfaces"] = len(entry.get("surfaces", []))
        slim["unreadable"] = entry.get("unreadable", [])[:3]
        slim["unreadable_count"] = len(entry.get("unreadable", []))
        return slim
    slim = {k: v for k, v in report.items() if k not in ("input", "output", "fitted_faces")}
    if "fitted_faces" in report:
        slim["fitted_faces"] = len(report["fitted_faces"])
    return slim


def relative_change(before: float, after: float) -> float | None:
    """``|after - before| / |before|`` (0 when both are 0; None when only ``before`` is)."""
    if before == 0:
        return 0.0 if after == 0 else None
    return abs(after - before) / abs(before)


def judge(source: dict[str, Any] | None, output: dict[str, Any]) -> tuple[dict[str, Any], list[str]]:
    """Compare the measurement of an output with that of its input.

    Parameters
    ----------
    source : dict or None
        :func:`measure` of the input (``{"error": ...}`` when it failed; None if never measured).
    output : dict
        :func:`measure` of the output, or ``{"error": ...}``.

    Returns
    -------
    (dict, list of str)
        ``volume_change``: the relative change of OpenCascade's adaptive volume (of its plain volume where either
        measurement has no adaptive one; None when not comparable), ``volume_change_plain``: that of the plain
        volume, ``volume_measure``: ``"adaptive"`` or ``"plain"``; and why the output is not the input's solid
        (empty when it is, or when the input could not be measured: then "unverified").
    """
    if "error" in output:
        return {"volume_change": None}, [f"output unreadable: {output['error']}"]
    if source is None or "error" in source:
        return {"volume_change": None}, []
    reasons: list[str] = []
    unshared: list[str] = []
    if source["valid"] and not output["valid"]:
        reasons.append("invalid output (BRepCheck) from a valid input")
    for key in ("faces", "solids"):
        if source[key] != output[key]:
            (unshared if _unshared(key, source, output) else reasons).append(f"{key} {source[key]} -> {output[key]}")
    shared = {"unshared": unshared} if unshared else {}
    if source["solids"] == 0 and "area" in source and "area" in output:
        changes, reasons = _judge_area(source, output, reasons)
        return {**changes, **shared}, reasons
    key, change, plain = _measured_change("volume", source, output)
    if change is None:
        reasons.append(f"volume {source[key]:.6g} -> {output[key]:.6g}")
    elif change > VOLUME_TOLERANCE:
        reasons.append(f"volume changed by {change:.1e}" + ("" if key == "volume_adaptive" else " (plain volume)"))
    return {
        "volume_change": change,
        "volume_change_plain": plain,
        "volume_measure": "adaptive" if key == "volume_adaptive" else "plain",
        **shared,
    }, reasons


def volume_only(reasons: list[str]) -> bool:
    """Whether :func:`judge`'s ``reasons`` say only that the volume moved (nothing lost, nothing invalid)."""
    return all(why.startswith("volume changed by") for why in reasons)


def judged_by_third_opinion(source: dict[str, Any], adaptive_change: float | None, gk_change: float | None) -> str | None:
    """The verdict on an output whose adaptive volume alone moved by ``adaptive_change`` (relative): None when it
    stands, ``""`` when OpenCascade's Gauss–Kronrod volume moved by no more than :data:`VOLUME_TOLERANCE`, else why the
    input's measures (``source``'s adaptive and Gauss–Kronrod volumes) are too uncertain to judge the change, the
    Gauss–Kronrod one (``gk_change``) or, where the output's could not be measured, the adaptive one (:func:`unmeasurable`:
    kicad/Inductor_Wurth-HCI-1350.stp as exact degree-3 NURBS, adaptive +1.0e-6, the input's adaptive and
    Gauss–Kronrod volumes 1.2e-6 apart, rbcad's span by span 3.4e-15)."""
    if gk_change is not None and gk_change <= VOLUME_TOLERANCE:
        return ""
    return unmeasurable("volume", source, "volume_adaptive", "volume_gk", adaptive_change if gk_change is None else gk_change)


def second_reading_judges(first: list[str], second: list[str]) -> bool:
    """Whether the XCAF reading's reasons ``second`` replace the plain reading's ``first``: the plain reader got the
    input's faces or solids other than the output's (Inductor_Wurth-HCI-1350.stp: every solid twice, 574 faces for
    the 287 the XCAF reader and the output have), the XCAF reader found only a volume change, which is then judged
    as the plain reading's would be (the third opinion, of the XCAF reading)."""
    return bool(second) and volume_only(second) and not volume_only(first)


def _unshared(key: str, source: dict[str, Any], output: dict[str, Any]) -> bool:
    """Whether the output has more distinct ``key`` (``"faces"`` or ``"solids"``) than the input only because a shape
    the input uses twice at one place is written once per use (docs/opencascade.md §38: a solid shared by two
    products): both measured with their uses (``face_uses``, ``solid_uses``: every occurrence, as
    ``TopExp_Explorer`` walks them), the uses the same, the distinct ones more.  Nothing is lost then; the sharing is
    (reported as ``unshared``, not judged)."""
    used = f"{key[:-1]}_uses"
    if used not in source or used not in output:
        return False
    return bool(source[used] == output[used] and output[key] > source[key])


def _measured_change(what: str, source: dict[str, Any], output: dict[str, Any]) -> tuple[str, float | None, float | None]:
    """``(key, change, plain change)`` of ``what`` (``"volume"`` or ``"area"``) from the input to the output: the
    adaptive measure where both have it (else the plain one), and where the input was also measured as its
    NurbsConvert copy (``{what}_adaptive_nurbs``), the smaller of the two changes — the output agreeing with either."""
    plain = relative_change(source[what], output[what])
    adaptive = f"{what}_adaptive"
    key = adaptive if adaptive in source and adaptive in output else what
    change = relative_change(source[key], output[key])
    if key == adaptive and change is not None and source.get(f"{adaptive}_nurbs") is not None:
        other = relative_change(source[f"{adaptive}_nurbs"], output[key])
        change = change if other is None else min(change, other)
    return key, change, plain


def _judge_area(source: dict[str, Any], output: dict[str, Any], reasons: list[str]) -> tuple[dict[str, Any], list[str]]:
    """:func:`judge` of a model without a solid (open shells, loose faces): by the area, OpenCascade's adaptive one
    where both have it, since the "volume" OpenCascade gives an open shell depends on where the origin is (its
    field through faces that enclose nothing: trj5_k1-ec-214.stp, an open model, moved 3.8e-6 so).  As for a volume,
    the output may agree with the input's NurbsConvert copy instead (trj4_k1_top-tc-214.stp: the input's adaptive area
    1.3e-6 above rbcad's span by span, its copy's and the output's on it to 1e-11).  Where OpenCascade's
    plain and adaptive areas of the input disagree by more than the tolerance (the same file: 9.05534 and 9.05877 mm²,
    with Eps 1e-12 9.05643; rbcad's span by span 9.0551771), there is no reference: ``unverified_why`` says so."""
    key, change, plain = _measured_change("area", source, output)
    measured = "adaptive area" if key == "area_adaptive" else "plain area"
    why = unmeasurable("area", source, "area", "area_adaptive", change)
    if why is not None:
        return {"volume_change": change, "volume_change_plain": plain, "volume_measure": measured, "unverified_why": why}, reasons
    if change is None:
        reasons.append(f"area {source[key]:.6g} -> {output[key]:.6g}")
    elif change > VOLUME_TOLERANCE:
        reasons.append(f"area changed by {change:.1e}" + ("" if key == "area_adaptive" else " (plain area)"))
    return {"volume_change": change, "volume_change_plain": plain, "volume_measure": measured}, reasons


def unmeasurable(what: str, source: dict[str, Any], first: str, second: str, change: float | None) -> str | None:
    """Why a change of ``change`` cannot be judged, or None: the output moved by more than :data:`VOLUME_TOLERANCE`
    (else it is judged unchanged), OpenCascade's two measures ``first`` and ``second`` of the input (plain and
    adaptive, adaptive and Gauss–Kronrod) disagree by more than that, and the output moved by no more than twice that
    disagreement (plus the tolerance) — a reference that uncertain can neither
    pass nor fail it; a change beyond it still counts.  (trj3_s1-id-203.stp: the input's adaptive and Gauss–Kronrod
    volumes 2.7e-6 apart, its B-spline faces' integrals 4e-6 off rbcad's span by span, the native output's 4.1e-6.)"""
    if first not in source or second not in source or (change is not None and change <= VOLUME_TOLERANCE):
        return None
    spread = relative_change(source[first], source[second])
    if spread is not None and spread <= VOLUME_TOLERANCE:
        return None
    if spread is not None and change is not None and change > VOLUME_TOLERANCE + 2.0 * spread:
        return None
    shown = f"{spread:.1e}" if spread is not None else "all of it"
    names = {"area": "plain", "area_adaptive": "adaptive", "volume_adaptive": "adaptive", "volume_gk": "Gauss–Kronrod"}
    return f"OpenCascade's {names.get(first, first)} and {names.get(second, second)} {what}s of the input differ by {shown}"


def own_claims(report: Any) -> list[str]:
    """What a convert report says against its own success: an invalid result of a valid input, or a changed volume.

    Parameters
    ----------
    report : dict or None
        The JSON report of ``rbcad convert --json`` (:func:`_slim`'s), None when it printed none.

    Returns
    -------
    list of str
        Empty when the report claims a valid, unchanged solid (or there is no report).
    """
    if not isinstance(report, dict):
        return []
    reasons = []
    if report.get("valid_before") is True and report.get("valid_after") is False:
        reasons.append("rbcad's own report: valid_after false from a valid input")
    area = report.get("area_before")
    area = abs(area) if isinstance(area, float | int) else 0.0
    for what, scale in (("volume", 1e-6 * area**1.5), ("area", 0.0)):
        before, after = report.get(f"{what}_before"), report.get(f"{what}_after")
        if isinstance(before, float | int) and isinstance(after, float | int):
            # a volume relative to the cube of the area where it is smaller (walls only: rbcad's verify.volume_scale)
            unit = max(abs(before), scale)
            if (abs(after - before) / unit if unit else (0.0 if after == before else math.inf)) > VOLUME_TOLERANCE:
                reasons.append(f"rbcad's own report: {what} {before:.12g} -> {after:.12g}")
    return reasons


@dataclass
class Corpus:
    """The run's shared state: the files, the limits, the commands, the results file.

    Attributes
    ----------
    root : Path
        The corpus folder.
    runner : Runner
        Starts the processes.
    results : Path
        The JSON-lines file.
    commit : str
        rbcad's commit (with ``+dirty`` when rbcad/ has uncommitted changes).
    scratch : Path
        The run's temporary folder (one subfolder per job).
    """

    root: Path
    runner: Runner
    results: Path
    commit: str
    scratch: Path
    inputs: dict[str, dict[str, Any]] = field(default_factory=dict)
    inputs_xcaf: dict[str, dict[str, Any]] = field(default_factory=dict)
    inputs_gk: dict[str, dict[str, Any]] = field(default_factory=dict)
    inputs_xcaf_gk: dict[str, dict[str, Any]] = field(default_factory=dict)
    _input_locks: dict[str, threading.Lock] = field(default_factory=dict)
    _lock: threading.Lock = field(default_factory=threading.Lock)
    _write_lock: threading.Lock = field(default_factory=threading.Lock)

    @property
    def rbcad(self) -> str:
        """The console script beside this interpreter (``.venv/bin/rbcad``)."""
        return str(Path(sys.executable).parent / "rbcad")

    def helper(self, *args: str) -> list[str]:
        """The command line of one of this script's helper modes in a fresh interpreter."""
        return [sys.executable, str(Path(__file__).resolve()), *args]

    def write(self, record: dict[str, Any]) -> None:
        """Append one complete line to the results file (never a partial one)."""
        line = json.dumps(record, default=str) + "\n"  # NaN, should a report hold one, reads back in Python
        with self._write_lock:
            if self.runner.stopped.is_set():
                raise Interrupted
            with self.results.open("a") as out:
                out.write(line)
                out.flush()

    def measure(self, path: Path, cwd: Path, copy: bool = False, xcaf: bool = False, gk: bool = False) -> dict[str, Any]:
        """:func:`measure` of ``path`` in a fresh process under the limits (``gk``: :data:`GK_TIMEOUT_FACTOR` times the
        time), or ``{"error": one line}``."""
        options = [*(["--nurbs-copy"] if copy else []), *(["--xcaf"] if xcaf else []), *(["--gk"] if gk else [])]
        timeout = GK_TIMEOUT_FACTOR * self.runner.timeout if gk else None
        run = self.runner.run(self.helper("--measure", str(path), *options), cwd, timeout)
        status, failure = run.outcome()
        lines = [line[len(MEASURE_TAG) :] for line in run.stdout.splitlines() if line.startswith(MEASURE_TAG)]
        if not lines:
            return {"error": failure or run.last_line or f"exit {run.code}", "seconds": round(run.seconds, 3)}
        result: dict[str, Any] = json.loads(lines[-1])
        if status != "ok":  # read, checked and measured, then lost in the adaptive volume
            result["adaptive_failure"] = failure or run.last_line
        return result

    def input_of(self, name: str, xcaf: bool = False, gk: bool = False) -> dict[str, Any]:
        """The input's measurement (``xcaf``: by the XCAF reader; ``gk``: with the Gauss–Kronrod volume), made once per
        file by whichever job first needs it, and recorded (commands ``input``, ``input-xcaf``, ``input-gk`` and
        ``input-xcaf-gk``); a solid-less input recorded without its areas and its copy's (the judge's measures there) is
        measured again."""
        command = "input" + ("-xcaf" if xcaf else "") + ("-gk" if gk else "")
        with self._lock:
            lock = self._input_locks.setdefault(f"{command}:{name}", threading.Lock())
        with lock:
            known = {"input": self.inputs, "input-xcaf": self.inputs_xcaf, "input-gk": self.inputs_gk}.get(command, self.inputs_xcaf_gk)
            # a solid-less input measured before its areas were (the judge's measure there), its copy's too
            stale = command == "input" and name in known and known[name].get("solids") == 0 and "area_adaptive_nurbs" not in known[name]
            if name not in known or stale:
                work = Path(tempfile.mkdtemp(dir=self.scratch))
                try:
                    found = self.measure(self.root / name, work, copy=not (xcaf or gk), xcaf=xcaf, gk=gk)
                finally:
                    shutil.rmtree(work, ignore_errors=True)
                self.write({"file": name, "command": command, "commit": self.commit, "measure": found})
                known[name] = found
            return known[name]

    def second_opinion(self, name: str, output: Path, cwd: Path) -> tuple[dict[str, Any], dict[str, Any], list[str]]:
        """The output and its input both read by the XCAF reader and judged again: (the output's measure, the
        changes, reasons)."""
        found = self.measure(output, cwd, xcaf=True)
        return (found, *judge(self.input_of(name, xcaf=True), found))

    def third_opinion(self, name: str, output: Path, cwd: Path, xcaf: bool = False) -> tuple[float | None, str | None]:
        """The relative change of OpenCascade's Gauss–Kronrod volume from the input to the output (both read plainly,
        or both by the XCAF reader), for an output whose adaptive volume alone moved, and why it is None (either could
        not be measured)."""
        found, source = self.measure(output, cwd, xcaf=xcaf, gk=True), self.input_of(name, xcaf=xcaf, gk=True)
        for which, measured in (("output", found), ("input", source)):
            if "volume_gk" not in measured:
                return None, f"the {which}'s Gauss–Kronrod volume: {measured.get('adaptive_failure') or measured.get('error')}"
        return relative_change(source["volume_gk"], found["volume_gk"]), None

    def job(self, name: str, command: str) -> dict[str, Any]:
        """Run one command on one file, verify its output, record it; the record.

        Parameters
        ----------
        name : str
            The file, relative to the corpus.
        command : str
            One of :data:`COMMANDS`.

        Returns
        -------
        dict
            The record written to the results file.

        Raises
        ------
        Interrupted
            When the run was stopped (nothing recorded).
        """
        source = self.root / name
        work = Path(tempfile.mkdtemp(dir=self.scratch))
        try:
            record: dict[str, Any] = {
                "file": name,
                "bytes": source.stat().st_size,
                "command": command,
                "commit": self.commit,
                "when": datetime.datetime.now().isoformat(timespec="seconds"),
            }
            output: Path | None = None
            if command == "roundtrip":
                stages = []
                last: Finished | None = None
                for stage, given, made, options in ROUNDTRIP:
                    entry = str(source) if given == "FILE" else given
                    last = self.runner.run([self.rbcad, "convert", entry, made, *options, "--json"], work)
                    status, failure = last.outcome()
                    stages.append(
                        {
                            "stage": stage,
                            "args": last.args[1:],
                            "exit": last.code,
                            "status": status,
                            "failure": failure,
                            "seconds": round(last.seconds, 3),
                            "error": last.last_line if status != "ok" else None,
                            "report": _slim(_json_report(last.stdout)),
                        }
                    )
                    if status != "ok":
                        break
                    output = work / made
                assert last is not None
                status, failure = stages[-1]["status"], stages[-1]["failure"]
                record["stages"] = stages
                record["seconds"] = round(sum(s["seconds"] for s in stages), 3)
                record["exit"] = last.code
                record["traceback"] = last.has_traceback
                if status != "ok":
                    record["error"] = f"{stages[-1]['stage']} (stage {len(stages)}): {last.last_line}"
                    output = None
            else:
                if command == "check":
                    args = [self.rbcad, "check", str(source), "--json"]
                elif command == "baseline":
                    args = self.helper("--baseline", str(source), "OUT.step")
                    output = work / "OUT.step"
                elif command == "native":
                    args = [self.rbcad, "convert", str(source), "OUT.step", "--to", "native", "--json"]
                    output = work / "OUT.step"
                else:
                    degree = command.split("-")[1]
                    args = [self.rbcad, "convert", str(source), "OUT.step", "--to", "nurbs", "--degree", degree, "--json"]
                    output = work / "OUT.step"
                run = self.runner.run(args, work)
                status, failure = run.outcome()
                record["args"] = run.args[1:] if command != "baseline" else ["--baseline", str(source), "OUT.step"]
                record["exit"] = run.code
                record["seconds"] = round(run.seconds, 3)
                record["traceback"] = run.has_traceback
                if status != "ok":
                    record["error"] = run.last_line
                    output = None
                record["report"] = _slim(_json_report(run.stdout))
            record["status"], record["failure"] = status, failure
            if status == "ok" and output is not None:
                if output.exists():
                    found = self.measure(output, work)
                    changes, reasons = judge(self.input_of(name), found)
                else:
                    found, changes, reasons = {"error": "no output file"}, {"volume_change": None}, ["exit 0 but no output file written"]
                record["verify"] = found
                record.update(changes)
                xcaf = False  # which reading is judged
                if reasons and "error" not in found:  # a second reader: is it the output, or how the first one reads it?
                    record["verify_xcaf"], second_changes, second = self.second_opinion(name, output, work)
                    if not second:
                        record["plain_reader_only"], reasons = reasons, []
                    elif second_reading_judges(reasons, second):
                        record["plain_reader_only"], reasons, xcaf = reasons, second, True
                        record.update(second_changes)
                if reasons and volume_only(reasons) and record.get("volume_measure") == "adaptive":
                    gk_change, record["volume_gk_failure"] = self.third_opinion(name, output, work, xcaf)
                    record["volume_change_gk"] = gk_change
                    source = self.input_of(name, xcaf=xcaf, gk=True)
                    why = judged_by_third_opinion(source, record["volume_change"], gk_change)
                    if why is not None:
                        record["adaptive_volume_only"], reasons = reasons, []
                        if why:
                            record["unverified_why"] = why
                if "stages" in record:
                    claimed = [
                        f"{s['stage']} (stage {i}): {why}" for i, s in enumerate(record["stages"], 1) for why in own_claims(s["report"])
                    ]
                else:
                    claimed = own_claims(record.get("report"))
                record["invalid"] = reasons + claimed
                record["invalid_read_back"] = bool(reasons)
                record["invalid_own_report"] = bool(claimed)
                record["unverified"] = not reasons and ("error" in self.input_of(name) or "unverified_why" in record)
            self.write(record)
            return record
        finally:
            shutil.rmtree(work, ignore_errors=True)


# ----------------------------------------------------------------------------------------------------------------
# Files, results, the table


def corpus_files(root: Path, patterns: Sequence[str] | None, limit: int | None) -> list[str]:
    """The STEP files under ``root`` (relative, sorted), those matching a pattern, the first ``limit``.

    Parameters
    ----------
    root : Path
        The corpus folder.
    patterns : sequence of str or None
        fnmatch patterns matched on the file name or its relative path (any one suffices).
    limit : int or None
        Keep the first ``limit`` files.

    Returns
    -------
    list of str
    """
    names = sorted(str(p.relative_to(root)) for p in root.rglob("*") if p.is_file() and p.suffix.lower() in STEP_SUFFIXES)
    if patterns:
        names = [n for n in names if any(fnmatch.fnmatch(Path(n).name, p) or fnmatch.fnmatch(n, p) for p in patterns)]
    return names[:limit] if limit is not None else names


def load(results: Path) -> list[dict[str, Any]]:
    """Every complete record of the results file (a torn last line is skipped)."""
    if not results.exists():
        return []
    records = []
    with results.open() as lines:
        for line in lines:
            try:
                records.append(json.loads(line))
            except ValueError:
                continue
    return records


def git_commit() -> str:
    """``git rev-parse --short HEAD`` of the repository, ``+dirty`` when rbcad/ has uncommitted changes."""
    try:
        head = subprocess.run(["git", "rev-parse", "--short", "HEAD"], cwd=ROOT, capture_output=True, text=True, check=True).stdout.strip()
        dirty = subprocess.run(["git", "status", "--porcelain", "--", "rbcad"], cwd=ROOT, capture_output=True, text=True).stdout.strip()
    except (OSError, subprocess.CalledProcessError):
        return "unknown"
    return head + ("+dirty" if dirty else "")


def _reason(text: str) -> str:
    """A refusal's line without ``rbcad: error:``, paths, entity ids and numbers replaced, so that the same reason counts once."""
    stage = re.match(r"\S+ \(stage \d\): ", text)  # the round trip's own prefix stays as it is
    prefix, text = (stage.group(0), text[stage.end() :]) if stage else ("", text)
    text = text.removeprefix("rbcad: error: ")
    text = re.sub(r"(?<![\w.])/[^\s:'\",)]+", "FILE", text)
    text = re.sub(r"#\d+", "#N", text)
    text = re.sub(r"(?<![A-Za-z_])[-+]?\d+(\.\d+)?([eE][-+]?\d+)?", "N", text)
    return (prefix + text)[:80]


def _quantile(values: Sequence[float], q: float) -> float | None:
    if not values:
        return None
    import numpy as np

    return float(np.quantile(np.asarray(values, dtype=float), q))


def _g(value: float | None, spec: str = ".3g") -> str:
    return "-" if value is None else format(value, spec)


def table(records: Iterable[dict[str, Any]], files: Sequence[str], header: str, commands: Sequence[str] = COMMANDS) -> str:
    """The markdown tables of the records of ``files``.

    Parameters
    ----------
    records : iterable of dict
        Records of the results file (the last one of each (file, command) counts).
    files : sequence of str
        The files of the run.
    header : str
        The first line.
    commands : sequence of str
        The commands of the run (the count of jobs not yet run is over these).

    Returns
    -------
    str
    """
    wanted = set(files)
    latest: dict[tuple[str, str], dict[str, Any]] = {}
    for r in records:
        if r.get("file") in wanted:
            latest[(r["file"], r["command"])] = r
    inputs = {f: latest[(f, "input")]["measure"] for f in files if (f, "input") in latest}
    unreadable_inputs = sorted(f for f, m in inputs.items() if "error" in m)
    invalid_inputs = sorted(f for f, m in inputs.items() if "error" not in m and not m["valid"])
    commits = sorted({r.get("commit", "?") for r in latest.values()})
    base = {f: latest[(f, "baseline")] for f in files if (f, "baseline") in latest and latest[(f, "baseline")]["status"] == "ok"}

    out = [header, ""]
    out.append(
        f"Records from commit(s) {', '.join(commits) or '-'}. Inputs read by plain OpenCascade: {len(inputs)} "
        f"({len(invalid_inputs)} invalid by BRepCheck, {len(unreadable_inputs)} unreadable)."
    )
    out.append("")
    out.append(
        "| command | files run | ok (exit 0) | refused (exit 2) | failed | of which traceback / timeout / signal "
        "| **invalid reported as success** | unverified | plain reader only | adaptive volume only | median \\|ΔV\\| | max \\|ΔV\\| | max \\|ΔV\\| plain |"
    )
    out.append("|---|---:|---:|---:|---:|---|---:|---:|---:|---:|---:|---:|---:|")
    details: list[str] = []
    timing = [
        "| command | median s/file | p90 s/file | median s/MB | p90 s/MB | baseline median s/file (same files) | ratio of medians |",
        "|---|---:|---:|---:|---:|---:|---:|",
    ]
    for command in COMMANDS:
        rows = [latest[(f, command)] for f in files if (f, command) in latest]
        if not rows:
            continue
        ok = [r for r in rows if r["status"] == "ok"]
        refused = [r for r in rows if r["status"] == "refused"]
        failed = [r for r in rows if r["status"] == "failed"]
        tracebacks = sum(1 for r in rows if r.get("traceback"))
        timeouts = sum(1 for r in failed if r.get("failure") == "timeout")
        signals = sum(1 for r in failed if str(r.get("failure", "")).startswith("SIG") or str(r.get("failure", "")).startswith("signal"))
        invalid = [r for r in ok if r.get("invalid")]
        unverified = [r for r in ok if r.get("unverified")]
        plain_only = [r for r in ok if r.get("plain_reader_only")]
        adaptive_only = [r for r in ok if r.get("adaptive_volume_only")]
        unshared = [r for r in ok if r.get("unshared")]
        changes = [abs(r["volume_change"]) for r in ok if r.get("volume_change") is not None]
        plain = [abs(r["volume_change_plain"]) for r in ok if r.get("volume_change_plain") is not None]
        label = command if command != "baseline" else "baseline (OpenCascade NurbsConvert, not rbcad)"
        verified = command != "check"
        out.append(
            f"| {label} | {len(rows)} | {len(ok)} | {len(refused)} | {len(failed)} | {tracebacks} / {timeouts} / {signals} "
            f"| {_invalid_cell(invalid) if verified else 'n/a'} | {len(unverified) if verified else 'n/a'} "
            f"| {len(plain_only) if verified else 'n/a'} | {len(adaptive_only) if verified else 'n/a'} "
            f"| {_g(_quantile(changes, 0.5), '.1e')} | {_g(max(changes) if changes else None, '.1e')} "
            f"| {_g(max(plain) if plain else None, '.1e')} |"
        )
        seconds = [r["seconds"] for r in ok]
        per_mb = [r["seconds"] / (r["bytes"] / MB) for r in ok if r.get("bytes")]
        paired = [r for r in ok if r["file"] in base]
        if command != "baseline" and paired:
            mine, theirs = _quantile([r["seconds"] for r in paired], 0.5), _quantile([base[r["file"]]["seconds"] for r in paired], 0.5)
            ratio = f"{mine / theirs:.2f}" if mine is not None and theirs else "-"
            baseline_cell = _g(theirs, ".2f")
        else:
            ratio, baseline_cell = "-", "-"
        timing.append(
            f"| {command} | {_g(_quantile(seconds, 0.5), '.2f')} | {_g(_quantile(seconds, 0.9), '.2f')} "
            f"| {_g(_quantile(per_mb, 0.5), '.2f')} | {_g(_quantile(per_mb, 0.9), '.2f')} | {baseline_cell} | {ratio} |"
        )
        reasons = Counter(_reason(r.get("error") or "") for r in refused)
        if reasons:
            details.append(f"- **{command}** refused, most common reasons:")
            details += [f"  - {n} × `{text}`" for text, n in reasons.most_common(5)]
        failures = Counter(f"{r.get('failure')}: {(r.get('error') or '')[:80]}" for r in failed)
        if failures:
            details.append(f"- **{command}** failed:")
            details += [f"  - {n} × `{text}`" for text, n in failures.most_common(5)]
        if invalid:
            details.append(f"- **{command}** invalid results reported as success ({len(invalid)}):")
            details += [f"  - `{r['file']}`: {'; '.join(r['invalid'])}{_claim(r)}" for r in invalid]
        if plain_only:
            details.append(
                f"- **{command}** read otherwise by STEPControl_Reader only, the XCAF reader agreeing with the input ({len(plain_only)}):"
            )
            details += [f"  - `{r['file']}`: {'; '.join(r['plain_reader_only'])}" for r in plain_only]
        if adaptive_only:
            details.append(
                f"- **{command}** moved by OpenCascade's adaptive volume only, its Gauss–Kronrod volume agreeing with the input's ({len(adaptive_only)}):"
            )
            details += [f"  - `{r['file']}`: {'; '.join(r['adaptive_volume_only'])}; {_gauss_kronrod(r)}" for r in adaptive_only]
        if unshared:
            details.append(f"- **{command}** a shape shared by two uses written once per use, every use whole ({len(unshared)}):")
            details += [f"  - `{r['file']}`: {'; '.join(r['unshared'])}, the same uses" for r in unshared]
    out += ["", *timing, ""]
    out.append(
        "Outcomes: ok = exit 0 without a traceback; refused = exit 2 with a one-line reason; failed = any other exit, a signal, "
        "the timeout, or a Python traceback on stderr (whatever the exit code). *Invalid reported as success*: exit 0 and the "
        "output, read back in a fresh process by plain OpenCascade (STEPControl_Reader, BRepCheck_Analyzer, BRepGProp), is missing "
        f"or unreadable, invalid from a valid input, has other face or solid counts (but where a shape used twice at one place "
        "is written once per use, every use whole, the same number of uses: listed, docs/opencascade.md §38), or a volume (an area for a model without a solid, "
        "whose OpenCascade volume depends on the origin) moved by more than "
        f"{VOLUME_TOLERANCE:g} relative from both of the input's (its own and its NurbsConvert copy's: OpenCascade's integrator is 1.6e-6 off a KiCad "
        f"inductor's planes, docs/opencascade.md §32), or rbcad's own JSON report says valid_after false (valid_before true) or a volume_before -> volume_after "
        f"or area change above {VOLUME_TOLERANCE:g} (a volume relative to max(|V|, 1e-6 A^1.5)) "
        '("own report"; a file that reads back valid can still have been an invalid '
        "shape in rbcad's hands); *unverified*: exit 0 but the input itself does not read, or the output moved by no more "
        "than twice the amount by which OpenCascade's own two measures of the input disagree (plain and adaptive area, "
        "adaptive and Gauss–Kronrod volume), when they disagree by more than the tolerance: no reference to judge it by; "
        "*plain reader only*: what the "
        "plain reading called changed, while the output and the input both read by OpenCascade's XCAF reader "
        "(STEPCAFControl_Reader, its free shapes: what rbcad and build123d read) agree (the two readers read some inputs "
        "otherwise: every solid twice from 4 roots, no face at all), listed, not counted as invalid; where the XCAF reading "
        "finds only a volume change (the plain one other face or solid counts), that reading is judged, by its own "
        "volumes; *adaptive volume only*: "
        "the only reason was the adaptive volume's change, while OpenCascade's Gauss–Kronrod volume (VolumePropertiesGK_s, "
        f"Eps {GK_EPS:g}) of the output is the input's within {VOLUME_TOLERANCE:g} (the adaptive integrator stops short on some "
        "inputs: trj6_k1-pe-203.stp 1.4e-2 off at Eps 1e-9, 5.7e-3 at 1e-12), listed, not counted as invalid. "
        "ΔV: relative change of OpenCascade's adaptive volume "
        f"(BRepGProp.VolumeProperties_s with Eps {ADAPTIVE_EPS:g}) over the successes, the one compared with {VOLUME_TOLERANCE:g}; "
        "*plain*: that of its volume without Eps (build123d's .volume), off by up to ~1e-4 on B-spline faces, shown, not judged. Times: whole processes (interpreter start and imports included) "
        "over the successes; MB = 10^6 bytes of input; roundtrip = its three processes. The baseline is a fresh interpreter doing "
        "STEPControl_Reader + BRepBuilderAPI_NurbsConvert(shape, True) + STEPControl_Writer; its median and the ratio are over "
        "the files where both succeeded."
    )
    if details:
        out += ["", *details]
    if unreadable_inputs:
        out += ["", f"Inputs plain OpenCascade could not read: {', '.join(f'`{f}`' for f in unreadable_inputs)}."]
    missing = sum(1 for f in files for c in commands if (f, c) not in latest)
    if missing:
        out += ["", f"Not yet run: {missing} (file, command) jobs."]
    return "\n".join(out) + "\n"


# ----------------------------------------------------------------------------------------------------------------


def _gauss_kronrod(record: dict[str, Any]) -> str:
    """The third opinion of an output whose adaptive volume alone moved: its change, or why it has none, and why the
    record is unverified where it is."""
    change = record.get("volume_change_gk")
    said = f"Gauss–Kronrod {change:.1e}" if change is not None else f"no {record.get('volume_gk_failure')}"
    return said + (f"; unverified: {record['unverified_why']}" if "unverified_why" in record else "")


def _invalid_cell(invalid: Sequence[dict[str, Any]]) -> str:
    """``**N**`` with, when N > 0, how many the read-back and rbcad's own report found."""
    if not invalid:
        return "**0**"
    back = sum(1 for r in invalid if r.get("invalid_read_back"))
    own = sum(1 for r in invalid if r.get("invalid_own_report"))
    return f"**{len(invalid)}** (read back {back}, own report {own})"


def _claim(record: dict[str, Any]) -> str:
    """What rbcad's own report said of the result's validity and volume, for the list of invalid results."""
    report = record["stages"][-1]["report"] if "stages" in record else record.get("report")
    if not isinstance(report, dict) or "valid_after" not in report:
        return ""
    before, after = report.get("volume_before"), report.get("volume_after")
    volume = f", volume {relative_change(before, after):.1e}" if before is not None and after is not None and before else ""
    return f" (rbcad's report: valid_after {report['valid_after']}{volume})"


def _progress(done: int, total: int, record: dict[str, Any]) -> None:
    status = record["status"]
    if status == "ok" and record.get("invalid"):
        status = "INVALID REPORTED AS SUCCESS: " + "; ".join(record["invalid"])
    elif status == "ok" and record.get("volume_change") is not None:
        status = f"ok, |ΔV| {record['volume_change']:.1e}"
    elif status != "ok":
        status = f"{status} ({record.get('failure') or ''}{': ' if record.get('failure') else ''}{(record.get('error') or '')[:100]})"
    print(f"[{done}/{total}] {record['file']} {record['command']}: {status} ({record['seconds']:.1f} s)", file=sys.stderr, flush=True)


def run(corpus: Corpus, jobs: list[tuple[str, str]], workers: int, report: Callable[[int, int, dict[str, Any]], None]) -> bool:
    """Run ``jobs`` (file, command) on ``workers`` threads; False when interrupted (Ctrl-C or SIGTERM).

    Parameters
    ----------
    corpus : Corpus
        The run's state.
    jobs : list of (str, str)
        (file, command) pairs.
    workers : int
        Jobs at a time.
    report : callable
        Called with (done, total, record) as each job finishes.

    Returns
    -------
    bool
        Whether every job ran.
    """

    def terminate(signum: int, frame: Any) -> None:
        raise KeyboardInterrupt

    signal.signal(signal.SIGTERM, terminate)  # kill PID stops as cleanly as Ctrl-C
    pool = ThreadPoolExecutor(max_workers=workers)
    futures: list[Future[dict[str, Any]]] = [pool.submit(corpus.job, name, command) for name, command in jobs]
    try:
        for done, future in enumerate(as_completed(futures), 1):
            try:
                report(done, len(jobs), future.result())
            except Interrupted:
                continue
            except Exception:  # a bug of this script in one job: said, and the run goes on
                print(f"[{done}/{len(jobs)}] scripts/corpus: internal error:\n{traceback.format_exc()}", file=sys.stderr, flush=True)
    except KeyboardInterrupt:
        signal.signal(signal.SIGINT, signal.SIG_IGN)  # a second Ctrl-C (or kill) must not tear the clean-up
        signal.signal(signal.SIGTERM, signal.SIG_IGN)
        print("\ninterrupted: stopping the running processes (the results file keeps every finished job)", file=sys.stderr)
        corpus.runner.stop()
        pool.shutdown(wait=True, cancel_futures=True)
        return False
    pool.shutdown(wait=True)
    return True


def build_parser() -> argparse.ArgumentParser:
    """The command line of the script."""
    parser = argparse.ArgumentParser(
        prog="scripts/corpus",
        description="Every STEP file of the corpus through rbcad check / convert, verified by plain OpenCascade; a markdown table.",
    )
    parser.add_argument("--corpus", type=Path, default=DEFAULT_CORPUS, metavar="DIR", help=f"the corpus folder (default {DEFAULT_CORPUS})")
    parser.add_argument("--jobs", type=int, default=2, metavar="N", help="jobs at a time, each a process (default 2)")
    parser.add_argument("--timeout", type=float, default=300.0, metavar="S", help="wall-clock limit of each process (default 300)")
    parser.add_argument("--memory", type=int, default=2048, metavar="MiB", help="address-space limit of each process (default 2048)")
    parser.add_argument("--limit", type=int, default=None, metavar="N", help="only the first N files (sorted), after --files")
    parser.add_argument("--files", nargs="+", default=None, metavar="PATTERN", help="only files whose name (or relative path) matches")
    parser.add_argument(
        "--commands", nargs="+", choices=COMMANDS, default=list(COMMANDS), metavar="CMD", help=f"only these jobs ({', '.join(COMMANDS)})"
    )
    parser.add_argument(
        "--results",
        type=Path,
        default=DEFAULT_RESULTS,
        metavar="FILE.jsonl",
        help="one JSON line per job (default benchmarks/corpus.jsonl)",
    )
    parser.add_argument("--fresh", action="store_true", help="start the results file over instead of resuming it")
    parser.add_argument("--table", type=Path, default=None, metavar="FILE", help="write the markdown table there (default: stdout)")
    parser.add_argument("--table-only", action="store_true", help="run nothing: the table of what the results file holds")
    parser.add_argument("--baseline", nargs=2, metavar=("FILE", "OUT"), help=argparse.SUPPRESS)
    parser.add_argument("--measure", metavar="FILE", help=argparse.SUPPRESS)
    parser.add_argument("--nurbs-copy", action="store_true", help=argparse.SUPPRESS)
    parser.add_argument("--xcaf", action="store_true", help=argparse.SUPPRESS)
    parser.add_argument("--gk", action="store_true", help=argparse.SUPPRESS)
    return parser


def main(argv: Sequence[str] | None = None) -> int:
    """Run the corpus (or one helper mode); the exit code.

    Parameters
    ----------
    argv : sequence of str, optional
        The arguments (default ``sys.argv[1:]``).

    Returns
    -------
    int
        0 when every job ran; 1 when any invalid result was reported as success; 130 when interrupted.
    """
    args = build_parser().parse_args(argv)
    if args.baseline:
        return baseline(*args.baseline)
    if args.measure:
        return measure(args.measure, args.nurbs_copy, args.xcaf, args.gk)
    if args.jobs < 1 or args.timeout <= 0 or args.memory < 1024:
        print("scripts/corpus: error: --jobs >= 1, --timeout > 0 and --memory >= 1024 MiB", file=sys.stderr)
        return 2
    root = args.corpus.resolve()
    if not root.is_dir():
        print(f"scripts/corpus: error: {root}: no such folder", file=sys.stderr)
        return 2
    files = corpus_files(root, args.files, args.limit)
    if not files:
        print(f"scripts/corpus: error: no STEP file under {root} matches", file=sys.stderr)
        return 2
    results = args.results.resolve()
    results.parent.mkdir(parents=True, exist_ok=True)
    if args.fresh and results.exists() and not args.table_only:
        results.unlink()
    commit = git_commit()
    records = load(results)
    done = {(r["file"], r["command"]) for r in records}
    todo = [(f, c) for f in files for c in args.commands if (f, c) not in done]
    complete = True
    if not args.table_only:
        print(
            f"{len(files)} files, {len(todo)} jobs to run ({len(files) * len(args.commands) - len(todo)} already in {results}), "
            f"{args.jobs} at a time; timeout {args.timeout:g} s, memory {args.memory} MiB",
            file=sys.stderr,
        )
        scratch = Path(tempfile.mkdtemp(prefix="rbcad-corpus-"))
        corpus = Corpus(root, Runner(args.timeout, args.memory), results, commit, scratch)
        corpus.inputs.update({r["file"]: r["measure"] for r in records if r["command"] == "input"})
        corpus.inputs_xcaf.update({r["file"]: r["measure"] for r in records if r["command"] == "input-xcaf"})
        corpus.inputs_gk.update({r["file"]: r["measure"] for r in records if r["command"] == "input-gk"})
        corpus.inputs_xcaf_gk.update({r["file"]: r["measure"] for r in records if r["command"] == "input-xcaf-gk"})
        try:
            complete = run(corpus, todo, args.jobs, _progress)
        finally:
            shutil.rmtree(scratch, ignore_errors=True)
        records = load(results)
    kicad = sum(1 for f in files if f.startswith("kicad/"))
    header = (
        f"## rbcad corpus run, {datetime.date.today().isoformat()}: {len(files)} files ({kicad} kicad, {len(files) - kicad} other) "
        f"of {root}, jobs {args.jobs}, timeout {args.timeout:g} s, memory {args.memory} MiB, rbcad commit {commit}"
        + ("" if complete else " (INTERRUPTED: partial)")
    )
    text = table(records, files, header, args.commands)
    if args.table:
        args.table.write_text(text)
        print(f"wrote {args.table}", file=sys.stderr)
    else:
        sys.stdout.write(text)
    if not complete:
        return 130
    latest = {(r["file"], r["command"]): r for r in records if r.get("file") in set(files)}
    return 1 if any(r.get("invalid") for r in latest.values() if r.get("command") != "baseline") else 0


if __name__ == "__main__":
    sys.exit(main())
