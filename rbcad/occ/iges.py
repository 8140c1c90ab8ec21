r"""IGES files at full precision: rational B-splines (entities 126 and 128, with their weights) through OpenCascade.

``IGESControl_Writer.Write`` prints every real with its ``IGESData_IGESWriter``'s float writer, whose formats are
``%11.9E`` and, for values in its range, ``%11.9f``: ten significant digits at most.  A circle's poles, weights and
knots then come back 3.6e-10 of the radius off (measured on rbcad's quintic circle of radius 2.5; pinned by
``tests/test_iges.py::test_trap_iges_writer_prints_ten_significant_digits``).  :func:`export_iges` computes the same
model with ``IGESControl_Writer`` and prints it through its own ``IGESData_IGESWriter`` whose float format is
``%.16E`` (17 significant digits, the shortest that gives every double back; the range format and zero suppression
off), as :mod:`rbcad.occ.step` does for STEP: read back by ``IGESControl_Reader``, every number is the same to
the bit.  Files are written atomically.  IGES carries no product names; lengths are written in mm.
"""

from __future__ import annotations

import io
import os
from pathlib import Path
from typing import Any

from OCP.IFSelect import IFSelect_ReturnStatus
from OCP.IGESControl import IGESControl_Controller, IGESControl_Reader, IGESControl_Writer
from OCP.IGESData import IGESData_IGESWriter
from OCP.IGESSelect import IGESSelect_WorkLibrary

from rbcad._files import checked_write, writable_target
from rbcad._validate import shown
from rbcad.errors import OpenCascadeError, ShapeError
from rbcad.occ.messages import CapturedMessages
from rbcad.occ.shapes import unwrap

__all__ = ["export_iges", "import_iges", "FULL_PRECISION_FORMAT", "IGES_MODES"]

#: 17 significant digits, always with a decimal point and an exponent: every float64 survives the round trip.
FULL_PRECISION_FORMAT = "%.16E"
#: ``write.iges.brep.mode``: faces as trimmed surfaces (entity 144), or the B-rep entities (186 and its family).
IGES_MODES = {"faces": 0, "brep": 1}


def export_iges(shapes: Any, path: str | os.PathLike[str], *, mode: str = "faces", full_precision: bool = True, check: Any = None) -> Path:
    """Write shapes (one, or a list) to an IGES file, B-splines as rational entities 126/128 with 17 digits.

    Parameters
    ----------
    shapes : TopoDS_Shape, build123d or CadQuery shape, or a list of them
    path : path of the ``.igs`` / ``.iges`` file, written atomically.
    mode : ``"faces"`` (trimmed surfaces, what most CAM readers take) or ``"brep"`` (the solid, entity 186).
    full_precision : ``False`` gives OpenCascade's own ten significant digits.
    check : ``check(path)`` on the file as written, before it replaces ``path`` (:func:`rbcad._files.checked_write`).

    Raises
    ------
    ShapeError
        Not a shape, an empty list, or an unknown ``mode``.
    OpenCascadeError
        OpenCascade refused the shape or could not print the model.
    WriteError
        ``path`` cannot be written (nothing is left half-written).
    """

    if mode not in IGES_MODES:
        raise ShapeError(f"mode must be one of {', '.join(IGES_MODES)}, got {shown(mode)}")
    items = list(shapes) if isinstance(shapes, list | tuple) else [shapes]
    if not items:
        raise ShapeError("shapes is empty: nothing to write")
    solids = [unwrap(shape) for shape in items]
    target = writable_target(path)
    with CapturedMessages():
        IGESControl_Controller.Init_s()
        writer = IGESControl_Writer("MM", IGES_MODES[mode])
        for shape in solids:
            if not writer.AddShape(shape):
                raise OpenCascadeError(f"IGESControl_Writer refused a {shape.ShapeType()} shape")
        writer.ComputeModel()
        printer = IGESData_IGESWriter(writer.Model())
        if full_precision:
            printer.FloatWriter().SetFormat(FULL_PRECISION_FORMAT)  # reset: no range format, no zero suppression
        printer.SendModel(IGESSelect_WorkLibrary.DefineProtocol_s())
        buffer = io.BytesIO()
        if not printer.Print(buffer):
            raise OpenCascadeError("IGESData_IGESWriter.Print failed")
    return checked_write(target, buffer.getvalue(), check)


def import_iges(path: str | os.PathLike[str]) -> Any:
    """The shape of an IGES file, read by ``IGESControl_Reader`` (all roots, one shape).

    Raises
    ------
    ShapeError
        ``path`` is not a file, or OpenCascade reads no shape from it.
    """

    name = os.fspath(path)
    if not Path(name).is_file():
        raise ShapeError(f"path must name an existing IGES file, got {shown(name)}")
    with CapturedMessages():
        reader = IGESControl_Reader()
        if reader.ReadFile(name) != IFSelect_ReturnStatus.IFSelect_RetDone or reader.TransferRoots() == 0:
            raise ShapeError(f"OpenCascade read no shape from {name!r} (not an IGES file, or nothing it can transfer)")
        shape = reader.OneShape()
    if shape is None or shape.IsNull():
        raise ShapeError(f"OpenCascade read no shape from {name!r}")
    return shape
