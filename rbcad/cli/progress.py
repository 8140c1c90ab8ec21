"""The command's progress display: a tqdm bar on a terminal, one line per item in a log."""

from __future__ import annotations

import sys
from types import TracebackType
from typing import Any

__all__ = ["Progress", "short_label"]

#: The widest label beside the bar, in characters.
LABEL_WIDTH = 40


def short_label(label: str, width: int = LABEL_WIDTH) -> str:
    """``label`` in at most ``width`` characters, never cut inside a word.

    A path keeps its file name (``…/name.step``); a name too long for that keeps its leading words, up to the last
    separator (space, ``-``, ``_``, ``.``) that fits, then ``…``.
    """
    if len(label) <= width:
        return label
    name = label.rsplit("/", 1)[-1]
    if len(name) + 2 <= width:
        return "…/" + name
    head = name[: width - 1]
    cut = max(head.rfind(c) for c in " -_.")
    return (head[:cut] if cut > 0 else head) + "…"


class Progress:
    """Progress of ``total`` items on stderr: a tqdm bar when stderr is a terminal, else ``[done/total] label`` lines.

    ``total=None``: not known up front (a folder walked as it goes): a count and a rate, ``[done] label`` lines.
    ``enabled=False`` shows nothing (one file checked: its report is the progress).
    """

    def __init__(self, total: int | None, unit: str, enabled: bool = True) -> None:
        self.total, self.done, self.enabled = total, 0, enabled
        self._bar: Any = None
        if enabled and sys.stderr.isatty():
            from tqdm import tqdm

            tqdm.monitor_interval = 0  # no monitor thread: rbcad._forked forks only a process without other threads
            self._bar = tqdm(total=total, unit=unit, file=sys.stderr, leave=False, dynamic_ncols=True)

    def advance(self, label: str) -> None:
        """One more item is done; ``label`` says which."""
        self.done += 1
        if self._bar is not None:
            self._bar.set_postfix_str(short_label(label), refresh=False)
            self._bar.update()
        elif self.enabled:
            sys.stderr.write(f"[{self.done}{'' if self.total is None else f'/{self.total}'}] {label}\n")
            sys.stderr.flush()

    def __enter__(self) -> Progress:
        return self

    def __exit__(self, kind: type[BaseException] | None, error: BaseException | None, trace: TracebackType | None) -> None:
        if self._bar is not None:
            self._bar.close()
