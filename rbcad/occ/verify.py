r"""A conversion's result checked against its input, as the user gets it: valid, every face's area and volume kept, no face lost.

:func:`measures` takes, for every face of a shape (each placed occurrence, in ``TopExp_Explorer`` order), its area
and its contribution :math:`\iint_F z\,n_z\,dA` to the volume, integrated span by span
(:class:`rbcad.occ.integrals.FaceIntegrals`, ~1e-15; each distinct face once), and whether ``BRepCheck_Analyzer`` finds the shape valid.
:func:`verify` compares the measures of a result with those of its input and raises
:class:`~rbcad.errors.ConversionError` naming the face when

* the input was valid and the result is not (the first face ``BRepCheck_Analyzer`` rejects is named);
* the result has another number of faces;
* a face's area, or the total, moved by more than ``tolerance`` of the total area (plus ``area_slack``: the face's,
  or the sum for the total);
* a face's volume contribution, or the total, moved by more than ``tolerance`` of the volume scale (plus
  ``volume_slack``).  The scale is :math:`\max(|V|, 10^{-6} \sum_F |V_F|, 10^{-6} A^{3/2})`: an open shell has no
  volume of its own, the faces' contributions of a part far from :math:`z = 0` cancel to ~1e-16 of their sum, and
  those of a vertical wall are all 0.

A face turned inside out keeps its area and changes the sign of its contribution; a seam whose two pcurves are
swapped does the same (KiCad's capacitor models); a lost or doubled face changes the count or the totals.
"""

from __future__ import annotations

import functools
import time
from collections.abc import Callable
from dataclasses import dataclass
from typing import Any

import numpy as np
from OCP.Bnd import Bnd_Box
from OCP.BRep import BRep_Tool
from OCP.BRepAdaptor import BRepAdaptor_Surface
from OCP.BRepBndLib import BRepBndLib
from OCP.gp import gp_Pnt, gp_Vec
from OCP.TopAbs import TopAbs_EDGE
from OCP.TopExp import TopExp_Explorer

from rbcad._forked import run_tasks
from rbcad._threads import one_blas_thread
from rbcad._validate import relative_tolerance, shown
from rbcad.errors import ConversionError, ParameterRangeError
from rbcad.occ._compat import topods_edge
from rbcad.occ.convert.pcurves import pcurve_gap_lengths
from rbcad.occ.integrals import FaceIntegrals, face_list
from rbcad.occ.measure import faces_size, occ_length
from rbcad.occ.shapes import compound, is_valid, pcurves_of
from rbcad.occ.step import read_step

__all__ = [
    "Measures",
    "measures",
    "measures_with",
    "measures_like",
    "verify",
    "first_invalid_face",
    "edge_tolerance",
    "FileCheck",
    "VERIFY_TOLERANCE",
    "GAP_SLACK_LIMIT",
    "gap_slacks",
    "displacement_slack",
]

#: the relative change of area or volume above which a conversion fails (exact conversions: ~1e-15).
VERIFY_TOLERANCE = 1e-9
#: the most an input's own pcurve gaps may excuse in one face (:func:`rbcad.occ.verify.gap_slacks`): this share of its
#: area and of its volume scale, the corpus judge's threshold for a changed solid; a face sloppier than that is refused.
GAP_SLACK_LIMIT = 1e-6
_OPEN_SHELL_SCALE = 1e-6


@dataclass(frozen=True)
class Measures:
    """Every face's area and volume contribution (model units squared and cubed) and the shape's validity."""

    areas: np.ndarray
    volumes: np.ndarray
    valid: bool
    changed: tuple[int, ...] = ()  # by measures_like: the faces integrated anew, which differ from the reference's

    @property
    def area(self) -> float:
        """The total area."""
        return float(np.sum(self.areas))

    @property
    def volume(self) -> float:
        """The enclosed volume (the sum of the faces' contributions)."""
        return float(np.sum(self.volumes))

    @property
    def volume_scale(self) -> float:
        """:math:`\\max(|V|, 10^{-6} \\sum_F |V_F|, 10^{-6} A^{3/2})`: what a volume change is relative to (the last for
        faces whose contributions are all 0, a vertical wall: the volume of a cube of that area, times the same share)."""
        volumes = float(np.sum(np.abs(self.volumes)))
        return max(abs(self.volume), _OPEN_SHELL_SCALE * max(volumes, self.area**1.5), 1e-300)


@one_blas_thread
def measures(shape: Any) -> Measures:
    """The :class:`Measures` of ``shape`` (a ``TopoDS_Shape``), its faces integrated on several cores
    (:mod:`rbcad._forked`)."""
    return measures_with(shape)[0]


@one_blas_thread
def measures_with(shape: Any, *also: Callable[[], Any]) -> tuple[Measures, list[Any]]:
    """:func:`measures` of ``shape`` and ``[task() for task in also]`` (OpenCascade's own volume for a report, a
    conversion's own checks; their results must pickle), computed beside the faces on several cores, the tasks first."""
    faces, (valid, *extra) = FaceIntegrals().many(face_list(shape), (lambda: is_valid(shape), *also))
    values = np.array(faces, dtype=float).reshape(-1, 2)
    return Measures(values[:, 0], values[:, 1], valid), extra


def _fingerprint(face: Any) -> tuple[Any, np.ndarray, np.ndarray]:
    """The face's orientation, the 3-D points of its boundary (its surface at each edge's pcurve, 9 parameters per
    edge, in the face's own order, placed) and the surface's unit normals there (0 where it has none): a plane whose
    normal was turned keeps its boundary, not its integrals."""

    surface = BRepAdaptor_Surface(face)
    frames = []  # (point, S_u, S_v) at each boundary parameter
    point, du, dv = gp_Pnt(), gp_Vec(), gp_Vec()
    for _, pcurve, first, last in pcurves_of(face):
        if pcurve is None:
            return face.Orientation(), np.full((1, 3), np.nan), np.full((1, 3), np.nan)
        for t in np.linspace(first, last, 9):
            uv = pcurve.Value(float(t))
            surface.D1(uv.X(), uv.Y(), point, du, dv)
            frames.append((point.Coord(), du.Coord(), dv.Coord()))
    values = np.array(frames, dtype=float).reshape(-1, 3, 3)
    normals = np.cross(values[:, 1], values[:, 2])
    lengths = np.linalg.norm(normals, axis=1, keepdims=True)
    unit = np.divide(normals, lengths, out=np.zeros_like(normals), where=lengths > 0)
    return face.Orientation(), values[:, 0], unit


#: How far two unit normals of a face may differ and it still be the same face (a turned one differs by 2).
_NORMAL_TOLERANCE = 1e-6


@one_blas_thread
def measures_like(reference: Any, known: Measures, shape: Any, tolerance: float = 1e-13) -> Measures:
    """The :class:`Measures` of ``shape``, a copy of ``reference`` (whose measures are ``known``): a face whose
    boundary is the reference face's (the same orientation, its surface at its pcurves within ``tolerance`` of the
    shape's size at 9 points per edge, and the surface's normals there within 1e-6) takes the reference's numbers; every other face is integrated.  A file
    written and read back keeps most faces bit for bit: this checks it at the cost of the faces its reader changed."""

    faces, reference_faces = face_list(shape), face_list(reference)
    if len(faces) != len(reference_faces) or len(reference_faces) != len(known.areas):
        return measures(shape)
    allowed = tolerance * max(faces_size(shape), 1e-300)
    integrate = FaceIntegrals()

    def anew(k: int) -> tuple[float, float] | None:
        """Face ``k``'s integrals, or None when its boundary is the reference face's."""
        (orientation, points, normals), (old_orientation, old_points, old_normals) = (
            _fingerprint(faces[k]),
            _fingerprint(reference_faces[k]),
        )
        same = (
            orientation == old_orientation
            and points.shape == old_points.shape
            and bool(np.all(np.abs(points - old_points) <= allowed))
            and bool(np.all(np.abs(normals - old_normals) <= _NORMAL_TOLERANCE))
        )
        return None if same else integrate(faces[k])

    tasks: list[Callable[[], Any]] = [lambda: is_valid(shape), *(functools.partial(anew, k) for k in range(len(faces)))]
    valid, *found = run_tasks(tasks)
    areas, volumes = known.areas.copy(), known.volumes.copy()
    changed = tuple(k for k, values in enumerate(found) if values is not None)
    for k, values in enumerate(found):
        if values is not None:
            areas[k], volumes[k] = values
    return Measures(areas, volumes, valid, changed)


def first_invalid_face(shape: Any) -> int | None:
    """The index (``TopExp_Explorer`` order) of the first face ``BRepCheck_Analyzer`` finds invalid on its own, or None."""
    return next((k for k, face in enumerate(face_list(shape)) if not is_valid(face)), None)


def _relative(before: float, after: float, scale: float) -> str:
    return f"{before:.12g} -> {after:.12g} ({(after - before) / scale:+.1e})"


def _problem(
    before: Measures, after: Measures, shape: Any, tolerance: float, area_slack: np.ndarray, volume_slack: np.ndarray, by_face: bool
) -> tuple[int | None, str] | None:
    """``(face index or None, what is wrong)``, or None when ``after`` passes (slacks: one per face, or one for all)."""
    if before.valid and not after.valid:
        return first_invalid_face(shape), "not valid (BRepCheck_Analyzer), the input was"
    if len(after.areas) != len(before.areas):
        return None, f"{len(after.areas)} faces, the input {len(before.areas)}"
    checks = (
        ("area", before.areas, after.areas, tolerance * max(before.area, 1e-300), area_slack),
        ("volume", before.volumes, after.volumes, tolerance * before.volume_scale, volume_slack),
    )
    for what, old, new, allowed, slack in checks:
        change = np.abs(new - old)
        excess = change - (allowed + slack)
        worst = int(np.argmax(excess)) if len(change) else 0
        total_old, total_new = float(np.sum(old)), float(np.sum(new))
        scale = max(abs(total_old), 1e-300) if what == "area" else before.volume_scale
        if by_face and len(change) and excess[worst] > 0:
            return worst, f"its {what} {_relative(float(old[worst]), float(new[worst]), scale)} of the shape's {what}"
        total_slack = float(np.sum(slack)) if slack.ndim else float(slack)
        if abs(total_new - total_old) > allowed + total_slack:
            return None, f"the {what} {_relative(total_old, total_new, scale)}"
    return None


def _slack(label: str, slack: float | np.ndarray, faces: int) -> np.ndarray:
    """``slack`` as an array: one number for every face, or one per face; finite and >= 0."""
    value = np.asarray(slack, dtype=float) if isinstance(slack, int | float | np.ndarray) else None
    if value is None or value.shape not in ((), (faces,)) or not bool(np.all(np.isfinite(value) & (value >= 0))):
        given = shown(slack) if isinstance(slack, int | float) else f"an array of shape {np.shape(slack)}"
        raise ParameterRangeError(f"{label} must be a finite number >= 0 or {faces} of them (one per face), got {given}")
    return value


def verify(
    before: Measures,
    shape: Any,
    *,
    tolerance: float = VERIFY_TOLERANCE,
    area_slack: float | np.ndarray = 0.0,
    volume_slack: float | np.ndarray = 0.0,
    name: Callable[[int | None], str] | None = None,
    by_face: bool = True,
    got: Measures | None = None,
) -> Measures:
    """The :class:`Measures` of ``shape``, checked against ``before`` (those of the input); see the module.

    Parameters
    ----------
    before : Measures
        The input's.
    shape : TopoDS_Shape
        The result, with the input's faces in the same order.
    tolerance : float
        Relative change allowed (default :data:`VERIFY_TOLERANCE`).
    area_slack, volume_slack : float or ndarray
        Absolute changes allowed on top, for every face or one per face (a conversion within a tolerance: its largest
        displacement times the area; a face whose pcurves lay off their edges: that gap times the edges' length);
        the totals are allowed the sum of the faces'.
    name : callable, optional
        ``name(face index or None)`` -> how the message names it (default ``"face 12"`` / ``"the shape"``).
    by_face : bool
        ``False`` compares the totals and the number of faces only (a file read back whose faces come in another
        order).
    got : Measures, optional
        ``shape``'s, when they are at hand (else measured).

    Raises
    ------
    ConversionError
        The result fails; the message names the face and what changed.
    ParameterRangeError
        ``tolerance`` is not in (0, 1e-3), or a slack is negative or not finite.
    """
    tolerance = relative_tolerance("tolerance", tolerance, 1e-3)
    faces = len(before.areas)
    slacks = _slack("area_slack", area_slack, faces), _slack("volume_slack", volume_slack, faces)
    after = measures(shape) if got is None else got
    problem = _problem(before, after, shape, tolerance, *slacks, by_face)
    if problem is not None:
        face, reason = problem
        label = name(face) if name is not None else ("the shape" if face is None else f"face {face}")
        raise ConversionError(f"{label}: {reason}", face, reason)
    return after


def edge_tolerance(face: Any) -> float:
    """The largest tolerance of the edges of ``face`` (mm): how far its edges may lie off it."""

    explorer, largest = TopExp_Explorer(face, TopAbs_EDGE), 0.0
    while explorer.More():
        largest = max(largest, BRep_Tool.Tolerance_s(topods_edge(explorer.Current())))
        explorer.Next()
    return largest


def gap_slacks(gap_lengths: np.ndarray, shape: Any, before: Measures) -> tuple[np.ndarray, np.ndarray]:
    r"""``verify``'s (area, volume) slacks, one per placed face of ``shape``, for an input whose pcurves lie off its
    edges by :math:`g_e` (``gap_lengths``: :func:`pcurve_gap_lengths` of the input, :math:`\sum_e g_e L_e` per face).

    A face is integrated over the domain its pcurves bound; a pcurve :math:`g` off its 3-D curve of length :math:`L`
    bounds a domain whose image differs from the 3-D curves' by a strip of area at most :math:`g L`: the input's
    measures are known only to that.  A conversion that rebuilds such a pcurve on its 3-D curve (or a reader that
    does: docs/opencascade.md §35) may move the face's area by its :math:`\sum_e g_e L_e` and its contribution
    :math:`\iint z\,n_z\,dA` by :math:`\max |z|` (over ``shape``) times that.  The conversion's own error (a
    pcurve it fits) is not allowed for: that is held to the tolerance.  Nor is a file's sloppiness beyond
    :data:`~rbcad.occ.verify.GAP_SLACK_LIMIT`: no face is allowed more than that share of ``before``'s (the input's
    :class:`~rbcad.occ.verify.Measures`) area and volume scale (bm2_ec_exhaust-A.stp, its edges up to 3.7 mm off its
    faces, would otherwise pass a volume 3.4e-3 off)."""

    box = Bnd_Box()
    BRepBndLib.Add_s(shape, box)
    height = 0.0 if box.IsVoid() else max(abs(box.CornerMin().Z()), abs(box.CornerMax().Z()))
    area, volume = gap_lengths, gap_lengths * height
    return np.minimum(area, GAP_SLACK_LIMIT * before.area), np.minimum(volume, GAP_SLACK_LIMIT * before.volume_scale)


def displacement_slack(displacement: float, shape: Any, area: float) -> tuple[float, float]:
    """What moving every curve and surface of ``shape`` (of area ``area``) by up to ``displacement`` may change
    (``verify``'s ``area_slack, volume_slack``): the volume by that times the area, each face's area by that times its perimeter (all edges' length, each counted on
    both of its faces).  An edge snapped onto the circle its faces meet in moves its faces' boundaries by its own
    tolerance (as1-oc-214.stp: 2.8e-5 mm, a face's area 1.7e-9 of the shape's)."""

    if displacement == 0.0:
        return 0.0, 0.0
    return displacement * occ_length(shape), displacement * area


class FileCheck:
    """The file as written and read back, checked against the converted shape: ``check(path, report)`` for
    :func:`rbcad.occ.step.convert_step`.

    :meth:`expect` is given the conversion's input and result; the call then reads the file with OpenCascade's
    reader and requires it to be valid (if the input was), to hold as many faces, and the same area and volume span
    by span (1e-9, or the conversion's own ``report.tolerance``, and the slack of its ``max_displacement``), face by
    face where the reader gives the faces back in their order; only the faces whose boundary changed are integrated
    again (:func:`measures_like`).  OpenCascade's reader rebuilds a pcurve that lies off its 3-D curve (a file's
    edges up to their tolerance off their faces: the screw's 2.4e-4 mm, a KiCad switch's 8.8e-4 mm); where that
    moves a face by more than 1e-9 of the shape's area or volume, and by more than its pcurves' gaps allow
    (:func:`rbcad.occ.verify.gap_slacks`: those of the shape written), the file is refused, naming the face and its edges'
    tolerance.  After the call, ``file`` holds what the file holds (valid, faces, rebuilt, area, volume) and
    ``seconds`` the time it took.
    """

    def __init__(self) -> None:
        self.file: dict[str, Any] = {}
        self.seconds = 0.0
        self._input: list[Any] = []
        self._shape: Any = None
        self._measures: Measures | None = None

    def expect(self, source: Any, shape: Any, converted: Measures) -> None:
        """The conversion's input ``source``, its result ``shape`` and that result's ``converted`` measures."""
        self._input, self._shape, self._measures = face_list(source), shape, converted

    def __call__(self, path: Any, report: Any) -> None:
        started = time.perf_counter()
        converted = self._measures
        if converted is None:
            raise ConversionError("the file check was not told what to expect (FileCheck.expect)")
        back = compound([s.shape for s in read_step(path).shapes])
        got = measures_like(self._shape, converted, back)
        in_order = len(got.areas) == len(converted.areas) and bool(
            np.median(np.abs(got.areas - converted.areas) / np.maximum(np.abs(converted.areas), 1e-300)) <= 1e-12
        )
        tolerance = max(VERIFY_TOLERANCE, getattr(report, "tolerance", 0.0))
        area_slack, volume_slack = displacement_slack(getattr(report, "max_displacement", 0.0), back, report.area_before)
        if in_order and got.changed:  # a pcurve the reader rebuilt moves its face by at most the gaps (gap_slacks)
            changed = set(got.changed)
            gap_area, gap_volume = gap_slacks(pcurve_gap_lengths(self._shape, changed), back, converted)
            area_slack, volume_slack = area_slack + gap_area, volume_slack + gap_volume
        try:
            verify(converted, back, tolerance=tolerance, area_slack=area_slack, volume_slack=volume_slack, by_face=in_order, got=got)
        except ConversionError as exc:
            detail = f"the file as written and read back: {exc.detail}"
            if exc.face is not None and exc.face < len(self._input):
                tolerance_mm = edge_tolerance(self._input[exc.face])
                detail += f" (OpenCascade's reader rebuilt it: its edges lie up to their tolerance {tolerance_mm:.2g} mm off it)"
            raise ConversionError(detail, exc.face, detail) from exc
        self.file = {"valid": got.valid, "faces": len(got.areas), "rebuilt": len(got.changed), "area": got.area, "volume": got.volume}
        self.seconds = time.perf_counter() - started
