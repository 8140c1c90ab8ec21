"""The command's words for counts: ``1 shape``, ``2 shapes``, ``1 patch``, ``3 patches``."""

from __future__ import annotations

__all__ = ["counted"]


def counted(number: int, noun: str) -> str:
    """``number`` and ``noun``, plural unless ``number`` is 1 (``-es`` after s, x, ch and sh)."""
    if number == 1:
        return f"1 {noun}"
    suffix = "es" if noun.endswith(("s", "x", "ch", "sh")) else "s"
    return f"{number} {noun}{suffix}"
