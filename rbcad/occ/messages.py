"""OpenCascade's messages, routed away from the user's terminal and kept for rbcad's own one-line errors.

OpenCascade reports through one global ``Message_Messenger`` (``Message::DefaultMessenger``), whose printer writes
ANSI-coloured lines such as ``**** ERR StepFile : Undefined Parsing: Line 72: ...`` and the transfer statistics to
stdout.  Inside :class:`CapturedMessages` its printers are replaced by a ``Message_PrinterOStream`` that writes to a
temporary file (uncoloured); on leaving, the printers are put back and the file's lines are :attr:`lines`, so a
reader's failure can name OpenCascade's reason in rbcad's words while nothing of OpenCascade's own printing reaches
stdout or stderr.  The messenger is global: one capture at a time (a lock), nested captures in one thread share it.
"""

from __future__ import annotations

import os
import tempfile
import threading
from types import TracebackType
from typing import Any

from OCP.Message import Message, Message_Gravity, Message_PrinterOStream

__all__ = ["CapturedMessages"]

_LOCK = threading.RLock()


class CapturedMessages:
    """A ``with`` block in which OpenCascade prints nothing; its messages (warnings and worse) are :attr:`lines` after.

    Attributes
    ----------
    lines : list of str
        The non-empty lines OpenCascade sent while inside, in order, without colour codes (empty until the block ends).
    """

    def __init__(self) -> None:
        self.lines: list[str] = []
        self._saved: list[Any] = []
        self._printer: Any = None
        self._path = ""

    def __enter__(self) -> CapturedMessages:
        _LOCK.acquire()
        messenger = Message.DefaultMessenger_s()
        self._saved = list(messenger.Printers())
        for printer in self._saved:
            messenger.RemovePrinter(printer)
        descriptor, self._path = tempfile.mkstemp(prefix="rbcad-occ-", suffix=".log")
        os.close(descriptor)
        self._printer = Message_PrinterOStream(self._path, False, Message_Gravity.Message_Warning)
        self._printer.SetToColorize(False)
        messenger.AddPrinter(self._printer)
        return self

    def __exit__(self, kind: type[BaseException] | None, error: BaseException | None, trace: TracebackType | None) -> None:
        try:
            messenger = Message.DefaultMessenger_s()
            messenger.RemovePrinter(self._printer)
            self._printer = None  # the last handle: the printer's file is flushed and closed
            for printer in self._saved:
                messenger.AddPrinter(printer)
            with open(self._path, encoding="utf-8", errors="replace") as handle:
                self.lines = [line.strip() for line in handle if line.strip()]
            os.unlink(self._path)
        finally:
            _LOCK.release()

    def reason(self) -> str:
        """OpenCascade's first error in a few words (``Undefined Parsing: Line 72: Incorrect syntax: ...``), or ``""``."""
        for line in self.lines:
            text = line.strip("* ").removeprefix("ERR ").strip()
            if text:
                return " ".join(text.split())[:200]
        return ""
