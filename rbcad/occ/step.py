r"""STEP files at full precision (OCP 7.9 and 8.0).

OpenCascade's STEP writer prints reals with about 12 significant digits
(``Interface_FloatWriter``'s default ``%14.12E``), so a written circle is
exact only to ~1e-12.  :func:`export_step` sends the same model through a
``StepData_StepWriter`` whose float format is ``%.16E`` (17 significant
digits, the shortest that round-trips every float64, always with a decimal
point as ISO 10303-21 requires), so poles, weights and knots re-read
bit-for-bit.  Shapes carry names (XCAF products).  Files are written to a
temporary file in the target folder and then moved into place, so an existing
file is never left half-written.
"""

from __future__ import annotations

import io as _io
import os
import re
from collections.abc import Callable, Iterable, Mapping
from dataclasses import dataclass
from functools import cached_property
from pathlib import Path
from typing import Any

from OCP.APIHeaderSection import APIHeaderSection_MakeHeader
from OCP.BRepTools import BRepTools_ReShape
from OCP.IFSelect import IFSelect_ReturnStatus
from OCP.Interface import Interface_Static
from OCP.ShapeAnalysis import ShapeAnalysis_Wire, ShapeAnalysis_WireOrder
from OCP.ShapeFix import ShapeFix_Wire
from OCP.STEPCAFControl import STEPCAFControl_Reader, STEPCAFControl_Writer
from OCP.STEPControl import STEPControl_Controller, STEPControl_StepModelType
from OCP.StepData import StepData_StepWriter
from OCP.TCollection import TCollection_ExtendedString, TCollection_HAsciiString
from OCP.TDataStd import TDataStd_Name
from OCP.TDocStd import TDocStd_Document
from OCP.TopAbs import TopAbs_EDGE, TopAbs_FACE, TopAbs_WIRE
from OCP.TopExp import TopExp_Explorer
from OCP.TopLoc import TopLoc_Location
from OCP.XCAFDoc import XCAFDoc_DocumentTool

from rbcad._files import atomic_path, atomic_write, checked_write, writable_target
from rbcad._validate import shown
from rbcad.errors import ConversionError, OpenCascadeError, ShapeError, StepError
from rbcad.occ._compat import LabelSequence, topods_face, topods_wire
from rbcad.occ.integrals import face_list
from rbcad.occ.messages import CapturedMessages
from rbcad.occ.shapes import compound, distinct, unwrap
from rbcad.occ.stephandedness import right_handed_copy, right_handed_faces
from rbcad.occ.stepseams import order_seam_loops
from rbcad.occ.steptext import entities, refuse_unreadable
from rbcad.occ.stepvertexloops import natural_bounds_as_edge_loops

__all__ = [
    "convert_step",
    "export_step",
    "import_step",
    "read_step",
    "StepRead",
    "StepShape",
    "SCHEMAS",
    "FULL_PRECISION_FORMAT",
    "loops_in_parameter_order",
    "refuse_empty",
]

#: rbcad schema names -> OpenCascade's ``write.step.schema`` values.
SCHEMAS = {"AP203": "AP203", "AP214": "AP214IS", "AP242": "AP242DIS"}
#: 17 significant digits: every float64 survives the round trip.
FULL_PRECISION_FORMAT = "%.16E"


@dataclass(frozen=True)
class StepShape:
    """One top-level shape read from a STEP file: its product name and its ``TopoDS_Shape``."""

    name: str
    shape: Any


def _named(shapes: Any) -> list[tuple[str, Any]]:
    if isinstance(shapes, Mapping):
        items = list(shapes.items())
    elif isinstance(shapes, (list, tuple)) and not hasattr(shapes, "wrapped"):
        items = [
            (s if isinstance(s, tuple) and len(s) == 2 and isinstance(s[0], str) else (f"shape-{i + 1}", s)) for i, s in enumerate(shapes)
        ]
    else:
        items = [("shape-1", shapes)]
    if not items:
        raise ShapeError("shapes is empty: nothing to write")
    out = []
    for name, shape in items:
        if not isinstance(name, str) or not name:
            raise ShapeError(f"shape names must be non-empty strings, got {shown(name)}")
        out.append((name, right_handed_copy(loops_in_parameter_order(unwrap(shape)))))
    return out


def loops_in_parameter_order(shape: Any, tolerance: float = 1e-7) -> Any:
    """``shape`` with every face's wires ordered so that each edge's pcurve starts where the previous one ends.

    OpenCascade's STEP writer (``TopoDSToStep_MakeStepWire``) writes a wire whose
    non-degenerate edges read as one seam back and forth as a ``VERTEX_LOOP`` (right for a
    complete sphere, the CAX-IF practice).  ``BRepPrimAPI_MakeRevol`` stores the wire of a
    revolved closed profile (a torus) as ``E1, E1', E2', E2`` — closed in 3-D, not in the face's
    parameter plane — which the writer takes for one seam: the torus face is written without
    its edges (Euler–Poincaré of a sphere).  Reordering by the pcurves
    (``ShapeAnalysis_WireOrder`` in 2-D) writes both seams.  The shape is the same; only the
    order of the edges in the wires changes.
    """

    reshape = BRepTools_ReShape()
    changed = False
    faces = TopExp_Explorer(shape, TopAbs_FACE)
    while faces.More():
        face = topods_face(faces.Current())
        wires = TopExp_Explorer(face, TopAbs_WIRE)
        while wires.More():
            wire = topods_wire(wires.Current())
            analysis = ShapeAnalysis_Wire(wire, face, tolerance)
            if analysis.CheckOrder(True, False):  # out of order in the parameter plane
                order = ShapeAnalysis_WireOrder(False, tolerance)
                analysis.CheckOrder(order, True, False)
                fixer = ShapeFix_Wire(wire, face, tolerance)
                if fixer.FixReorder(order):
                    reshape.Replace(wire, fixer.Wire())
                    changed = True
            wires.Next()
        faces.Next()
    return reshape.Apply(shape) if changed else shape


#: ``write.precision.mode`` 1, "Greatest": the STEP file's ``UNCERTAINTY_MEASURE_WITH_UNIT`` is the largest tolerance of
#: the shape's vertices, edges and faces (OpenCascade's default 0 writes their average).
WRITE_PRECISION_GREATEST = 1


def _set_schema(schema: str) -> None:

    if schema not in SCHEMAS:
        raise ShapeError(f"schema must be one of {', '.join(SCHEMAS)}, got {shown(schema)}")
    STEPControl_Controller.Init_s()  # before it, SetCVal silently does nothing
    if not Interface_Static.SetCVal_s("write.step.schema", SCHEMAS[schema]):
        raise OpenCascadeError(f"OpenCascade refused write.step.schema = {SCHEMAS[schema]}")
    # the file's uncertainty is its largest tolerance, not their average: the reader rebuilds every pcurve that lies
    # farther than the file's uncertainty off its edge (docs/opencascade.md §35)
    if not Interface_Static.SetIVal_s("write.precision.mode", WRITE_PRECISION_GREATEST):
        raise OpenCascadeError(f"OpenCascade refused write.precision.mode = {WRITE_PRECISION_GREATEST}")


def _loops_as_read(writer: Any, shape: Any) -> None:
    """The loops of ``writer``'s model (a ``STEPControl_Writer`` after its ``Transfer`` of ``shape``) written so that
    OpenCascade's reader gets them back: a natural bound beside a hole as an edge loop, not a vertex loop
    (docs/opencascade.md §45), then every loop with a seam started where the reader gives the seam its pcurves the right
    way round (§44)."""

    natural_bounds_as_edge_loops(writer, shape)
    order_seam_loops(writer.Model())


def _model_bytes(model: Any, protocol: Any, float_format: str, timestamp: str | None = None) -> bytes:

    if timestamp is not None:
        header = APIHeaderSection_MakeHeader(model)
        header.SetTimeStamp(TCollection_HAsciiString(timestamp))
    writer = StepData_StepWriter(model)
    writer.FloatWriter().SetFormat(float_format)  # reset=True: no range format, no zero suppression
    writer.SendModel(protocol)
    buffer = _io.BytesIO()
    if not writer.Print(buffer):
        raise OpenCascadeError("StepData_StepWriter.Print failed")
    return buffer.getvalue()


def export_step(
    shapes: Any,
    path: str | os.PathLike[str],
    schema: str = "AP214",
    *,
    full_precision: bool = True,
    timestamp: str | None = None,
    check: Any = None,
) -> Path:
    """Write shapes to a STEP file, each as a named product.

    Parameters
    ----------
    shapes : shape, list of shapes, list of ``(name, shape)`` or dict ``{name: shape}``
        build123d / CadQuery shapes or ``TopoDS_Shape`` (edges, wires, faces, solids, compounds).
    path : path
        The file to write; its folder must exist.  Written atomically.
    schema : {"AP214", "AP242", "AP203"}
    full_precision : bool
        17 significant digits (default); ``False`` gives OpenCascade's 12.
    timestamp : str, optional
        The header's time stamp (ISO 8601); a fixed one makes the file
        reproducible byte for byte (the default is the current time).
    check : callable, optional
        ``check(path)`` on the file as written, before it replaces ``path`` (:func:`rbcad._files.checked_write`).

    Returns
    -------
    pathlib.Path
        ``path``.
    """
    target = writable_target(path, StepError)
    named = _named(shapes)

    with CapturedMessages():
        _set_schema(schema)
        document = TDocStd_Document(TCollection_ExtendedString("XmlXCAF"))
        tool = XCAFDoc_DocumentTool.ShapeTool_s(document.Main())
        for name, shape in named:
            TDataStd_Name.Set_s(tool.AddShape(shape, False), TCollection_ExtendedString(name))
        writer = STEPCAFControl_Writer()
        writer.SetNameMode(True)
        if not writer.Transfer(document, STEPControl_StepModelType.STEPControl_AsIs):
            raise OpenCascadeError("the STEP transfer failed (STEPCAFControl_Writer.Transfer)")
        inner = writer.ChangeWriter()
        _loops_as_read(inner, compound([shape for _, shape in named]))
        float_format = FULL_PRECISION_FORMAT if full_precision else "%14.12E"
        data = _model_bytes(inner.Model(), inner.WS().Protocol(), float_format, timestamp)
    return checked_write(target, data, check)


@dataclass(frozen=True)
class StepRead:
    """A STEP file as read: its top-level shapes, and the file's ``#id`` of the entity each sub-shape came from."""

    shapes: list[StepShape]
    _reader: Any  # kept alive: its transfer results go with it
    _transfer: Any
    _model: Any
    _record_ids: Callable[[], list[int]] | None  # the file's record ids in file order, asked for when first needed

    @property
    def has_ids(self) -> bool:
        """True when every entity's ``#id`` is known (the records of the file and of the model agree in number)."""
        return self._ids is not None

    @cached_property
    def _ids(self) -> list[int] | None:
        """The file's record ids, when their number is the model's (else None: ids unknown, never wrong)."""
        ids = self._record_ids() if self._record_ids is not None else None
        return ids if ids is not None and len(ids) == self._model.NbEntities() else None

    @cached_property
    def _numbers(self) -> dict[Any, int]:
        """Entity -> its position in the model (pybind11 keeps one Python object per C++ entity, so identity finds it again)."""
        value = self._model.Value
        return {value(number): number for number in range(1, self._model.NbEntities() + 1)}

    def entity_id(self, shape: Any) -> int | None:
        """The ``#id`` in the file of the entity ``shape`` (an edge, face, ...) was made from, or None if unknown.

        OpenCascade's ``Interface_InterfaceModel.Number`` answers 0 for every entity through OCP
        (7.9 and 8.0; docs/opencascade.md §16, pinned in tests/test_step.py), so the entity's position in the model is
        found by identity and mapped to the id of the record at that position in the file: the reader
        numbers the records in file order.  The ids and the positions are made when first asked.
        """
        entity = self._transfer.EntityFromShapeResult(shape, -1)
        ids = self._ids if entity is not None else None
        if ids is None:
            return None
        number = self._numbers.get(entity)
        return None if number is None else ids[number - 1]


def _read_document(source: Path, *, styles: bool) -> tuple[Any, Any]:
    """``(reader, XCAF document)`` of a STEP file: product names always, colours and layers with ``styles``.

    Raises StepError for a missing, empty or non-STEP file, or one OpenCascade cannot read or transfer.
    """
    refuse_unreadable(source)

    with CapturedMessages() as messages:
        reader = STEPCAFControl_Reader()
        reader.SetNameMode(True)
        if styles:
            reader.SetColorMode(True)
            reader.SetLayerMode(True)
        status = reader.ReadFile(str(source))
    if status != IFSelect_ReturnStatus.IFSelect_RetDone:
        raise StepError(f"{source}: not a readable STEP file ({_reason(messages, status.name)})")
    with CapturedMessages() as messages:
        document = TDocStd_Document(TCollection_ExtendedString("XmlXCAF"))
        transferred = reader.Transfer(document)
    if not transferred:
        raise StepError(f"{source}: its entities could not be made into shapes ({_reason(messages, 'the transfer failed')})")
    return reader, document


def _reason(messages: CapturedMessages, otherwise: str) -> str:
    """OpenCascade's first error while reading, as rbcad words it: ``OpenCascade's reader: ...``."""
    return f"OpenCascade's reader: {messages.reason() or otherwise}"


def read_step(path: str | os.PathLike[str], record_ids: list[int] | Callable[[], list[int]] | None = None) -> StepRead:
    """Read a STEP file (lengths in mm): its top-level shapes (named by their products) and a map back to the file's ``#id``.

    ``record_ids`` are the ids of the file's DATA records in file order (:func:`rbcad.occ.steptext.entities`), or
    a function that gives them when an ``#id`` is first asked; when their number differs from the model's, ids are
    unknown (None).
    """
    source = Path(path)
    ids = record_ids if record_ids is None or callable(record_ids) else (lambda: record_ids)
    reader, document = _read_document(source, styles=False)
    tool = XCAFDoc_DocumentTool.ShapeTool_s(document.Main())
    labels = LabelSequence()
    tool.GetFreeShapes(labels)
    out = []
    for i in range(1, labels.Length() + 1):
        label = labels.Value(i)
        attribute = TDataStd_Name()
        name = attribute.Get().ToExtString() if label.FindAttribute(TDataStd_Name.GetID_s(), attribute) else f"shape-{i}"
        shape = tool.GetShape_s(label)
        out.append(StepShape(str(name), shape))
    session = reader.Reader().WS()
    return StepRead(out, reader, session.TransferReader(), session.Model(), ids)


def refuse_empty(source: Path, shape: Any) -> None:
    """A :class:`~rbcad.errors.StepError` ``PATH: no geometry in it`` when ``shape`` (what was read) has no edge:
    nothing to convert or export, which must not pass as done."""
    if not TopExp_Explorer(shape, TopAbs_EDGE).More():
        raise StepError(f"{source}: no geometry in it (OpenCascade's reader made no face or edge of its entities)")


def import_step(path: str | os.PathLike[str]) -> list[StepShape]:
    """Read the top-level shapes of a STEP file with their product names (lengths in mm)."""
    return read_step(path).shapes


def step_reals(path: str | os.PathLike[str]) -> Iterable[str]:
    """Every REAL literal of a STEP file's DATA section (for checks of the written format)."""
    text = Path(path).read_text(errors="replace")
    data = text.split("DATA;", 1)[-1]
    return re.findall(r"(?<![\w.#'])[-+]?\d+\.\d*(?:E[-+]?\d+)?(?![\w'])", data)


def _face_names(reader: Any, source: Path, faces: list[Any]) -> Any:
    """``name(k)``: face ``k`` of ``faces`` as the STEP file calls it (``face #123``), for messages."""

    def name(k: int | None) -> str:
        if k is None:
            return "the shape"
        session = reader.Reader().WS()
        model, transfer = session.Model(), session.TransferReader()
        face = faces[k]
        entity = transfer.EntityFromShapeResult(face, -1) or transfer.EntityFromShapeResult(face.Located(TopLoc_Location()), -1)
        if entity is None:
            return f"face {k} (no STEP entity)"
        ids = list(entities(source.read_text(errors="replace")))
        number = next((n for n in range(1, model.NbEntities() + 1) if model.Value(n) is entity), None)
        if number is None or len(ids) != model.NbEntities():
            return f"face {k} ({entity.DynamicType().Name()})"
        return f"face #{ids[number - 1]}"

    return name


def convert_step(
    source: str | os.PathLike[str],
    target: str | os.PathLike[str],
    transform: Any,
    schema: str = "AP214",
    *,
    timestamp: str | None = None,
    check: Any = None,
) -> Any:
    """Read a STEP file as an XCAF document, change its geometry in place with ``transform``, write it to ``target``.

    ``transform(shape)`` receives one compound of every top-level shape of the document and must replace its
    geometry in place (:func:`rbcad.occ.convert.to_nurbs.to_nurbs` and :func:`rbcad.occ.convert.to_native.to_native` with
    ``copy=False``); the document's labels point at the same sub-shapes, so product names, assembly structure,
    colours and layers are written back as they were read.  17 significant digits.  ``check(path, result)``, when
    given, is called on the file as written (a hidden temporary beside ``target``) before it replaces ``target``; if
    ``transform`` or ``check`` raises, ``target`` is left as it was.  A :class:`~rbcad.errors.ConversionError` is
    raised again naming the file and the face by its ``#id``.  Returns what ``transform`` returned.
    """

    destination = writable_target(target, StepError)
    source_path = Path(source)
    reader, document = _read_document(source_path, styles=True)  # kept alive with the document until the end

    tool = XCAFDoc_DocumentTool.ShapeTool_s(document.Main())
    labels = LabelSequence()
    tool.GetFreeShapes(labels)
    shape = compound([tool.GetShape_s(labels.Value(i)) for i in range(1, labels.Length() + 1)])
    refuse_empty(source_path, shape)
    name = _face_names(reader, source_path, face_list(shape))
    try:
        result = transform(shape)
        right_handed_faces(shape, distinct(shape, TopAbs_FACE))  # what STEP can hold (docs/opencascade.md §36)
        with CapturedMessages():
            _set_schema(schema)
            writer = STEPCAFControl_Writer()
            writer.SetNameMode(True)
            writer.SetColorMode(True)
            writer.SetLayerMode(True)
            if not writer.Transfer(document, STEPControl_StepModelType.STEPControl_AsIs):
                raise OpenCascadeError("the STEP transfer failed (STEPCAFControl_Writer.Transfer)")
            inner = writer.ChangeWriter()
            _loops_as_read(inner, shape)
            data = _model_bytes(inner.Model(), inner.WS().Protocol(), FULL_PRECISION_FORMAT, timestamp)
        if check is None:
            atomic_write(destination, data)
        else:
            with atomic_path(destination) as temporary:
                temporary.write_bytes(data)
                check(temporary, result)
    except ConversionError as exc:
        written = "the file as written and read back: "
        detail = exc.detail.removeprefix(written)
        where = (written if detail != exc.detail else "") + ("" if exc.face is None and detail != exc.detail else f"{name(exc.face)}: ")
        raise ConversionError(f"{source_path}: {where}{detail}; nothing written", exc.face, exc.detail) from exc
    return result
