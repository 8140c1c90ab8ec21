"""A little reading of STEP (ISO 10303-21) text without OpenCascade: units and curve entities.

Only what ``rbcad check`` needs and OpenCascade's reader hides: the file's
length unit (the reader converts everything to mm) and the number of rational
B-spline curves whose control points are 2-D (pcurves, which the reader may
rebuild or drop).
"""

from __future__ import annotations

import re
from pathlib import Path

from rbcad.errors import StepError

__all__ = [
    "entities",
    "length_unit",
    "rational_curve_dimensions",
    "edge_rational_curves",
    "edge_curve",
    "starts_as_step",
    "ends_as_step",
    "refuse_unreadable",
]

#: One record: ``#id = body;`` ending at the first ``;`` that the next record (or ENDSEC) follows, a ``;`` inside a
#: string passed over (the body as runs without ``;``, which the engine scans in C, not one character at a time).
_ENTITY = re.compile(r"#(\d+)\s*=\s*([^;]*(?:;(?!\s*(?:#\d+\s*=|ENDSEC))[^;]*)*);\s*(?=#\d+\s*=|ENDSEC)")
_EDGE_CURVE = re.compile(r"EDGE_CURVE\s*\(\s*'[^']*'\s*,\s*#\d+\s*,\s*#\d+\s*,\s*#(\d+)")
_WRAPPED_CURVE = re.compile(r"(?:SURFACE_CURVE|SEAM_CURVE)\s*\(\s*'[^']*'\s*,\s*#(\d+)")


_COMMENTS_AND_SPACE = re.compile(rb"\A(?:\s+|/\*.*?\*/)*", re.S)


def starts_as_step(head: bytes) -> bool:
    """True when ``head`` (the file's first bytes) opens an ISO 10303-21 exchange structure.

    Part 21 treats comments (``/* ... */``) as white space and keywords case-insensitively, so both may
    come before ``ISO-10303-21;`` and it may be written in any case.
    """
    body = head[_COMMENTS_AND_SPACE.match(head).end() :]  # type: ignore[union-attr]
    return body[:12].upper() == b"ISO-10303-21"


def ends_as_step(tail: bytes) -> bool:
    """True when ``tail`` (the file's last bytes) holds the closing ``END-ISO-10303-21`` keyword, in any case."""
    return b"END-ISO-10303-21" in tail.upper()


def refuse_unreadable(source: Path) -> None:
    """Refuse, before OpenCascade sees it, what is not a complete STEP text file: a :class:`~rbcad.errors.StepError`
    naming ``source`` for a folder, a missing, unreadable or empty file, a binary one (a NUL byte in its first 4096
    bytes), one that does not start with ``ISO-10303-21`` or does not end with ``END-ISO-10303-21`` (truncated)."""
    if source.is_dir():
        raise StepError(f"{source}: is a folder, not a STEP file")
    if not source.exists():
        raise StepError(f"{source}: no such file")
    try:
        with open(source, "rb") as handle:
            head = handle.read(4096)
            handle.seek(0, 2)
            size = handle.tell()
            handle.seek(max(0, size - 4096))
            tail = handle.read()
    except OSError as exc:
        raise StepError(f"{source}: cannot be read ({exc.strerror})") from None
    if size == 0:
        raise StepError(f"{source}: the file is empty")
    if b"\0" in head:
        raise StepError(f"{source}: a binary file, not STEP (ISO 10303-21) text")
    if not starts_as_step(head):
        raise StepError(f"{source}: not a STEP file (it does not start with ISO-10303-21)")
    if not ends_as_step(tail):
        raise StepError(f"{source}: truncated (no END-ISO-10303-21 at the end)")


def entities(text: str) -> dict[int, str]:
    """``{id: body}`` of every instance in the DATA section, in file order: the body as the file writes it (white
    space and line breaks kept, strings not unescaped), from its keyword up to the record's ``;``."""
    data = text.split("DATA;", 1)[-1]
    return {int(number): body for number, body in _ENTITY.findall(data)}


def length_unit(text: str) -> str:
    """The file's length unit: INCH, FOOT, MILLIMETRE, METRE, ... or "unknown"."""
    match = re.search(r"CONVERSION_BASED_UNIT\s*\(\s*'(INCH|FOOT|YARD|MILE)'", text)
    if match:
        return match.group(1)
    prefix = re.search(r"LENGTH_UNIT\s*\(\s*\)\s*NAMED_UNIT\s*\(\s*\*\s*\)\s*SI_UNIT\s*\(\s*\.(\w+)\.\s*,\s*\.METRE\.", text) or re.search(
        r"SI_UNIT\s*\(\s*\.(\w+)\.\s*,\s*\.METRE\.\s*\)", text
    )
    if prefix:
        names = {"MILLI": "MILLIMETRE", "CENTI": "CENTIMETRE", "DECI": "DECIMETRE", "KILO": "KILOMETRE", "MICRO": "MICROMETRE"}
        return names.get(prefix.group(1), prefix.group(1) + "METRE")
    if re.search(r"SI_UNIT\s*\(\s*\$\s*,\s*\.METRE\.\s*\)", text):
        return "METRE"
    return "unknown"


def rational_curve_dimensions(text: str | dict[int, str]) -> list[int]:
    """For every rational B-spline curve entity, the dimension (2 or 3) of its control points (``text``: the file or its :func:`entities`)."""
    table = entities(text) if isinstance(text, str) else text
    dims = []
    for body in table.values():
        if "RATIONAL_B_SPLINE_CURVE" not in body:
            continue
        match = re.search(r"B_SPLINE_CURVE\s*\(\s*\d+\s*,\s*\(\s*#(\d+)", body)
        if not match:
            continue
        point = table.get(int(match.group(1)), "")
        coordinates = re.search(r"CARTESIAN_POINT\s*\(\s*'[^']*'\s*,\s*\(([^)]*)\)", point)
        if coordinates:
            dims.append(len([c for c in coordinates.group(1).split(",") if c.strip()]))
    return dims


def edge_rational_curves(text: str | dict[int, str]) -> dict[int, int]:
    """``{curve #id: EDGE_CURVE #id}`` for every rational B-spline curve that is the 3-D curve of an
    ``EDGE_CURVE`` (directly or through a ``SURFACE_CURVE`` / ``SEAM_CURVE``): what ``rbcad check`` must
    classify, one each.  ``text`` is the file's text or its :func:`entities`."""
    table = entities(text) if isinstance(text, str) else text
    found = {}
    for edge_id in (i for i, body in table.items() if body.startswith("EDGE_CURVE")):
        curve = edge_curve(table, edge_id)
        if curve is not None and "RATIONAL_B_SPLINE_CURVE" in table.get(curve, ""):
            found[curve] = edge_id
    return found


def edge_curve(table: dict[int, str], edge_id: int | None) -> int | None:
    """The ``#id`` of the 3-D curve of the ``EDGE_CURVE`` ``#edge_id`` (through a ``SURFACE_CURVE`` /
    ``SEAM_CURVE``), or None when ``edge_id`` is not an edge curve of ``table``."""
    edge = _EDGE_CURVE.match(table.get(edge_id, "") if edge_id is not None else "")
    if not edge:
        return None
    ref = int(edge.group(1))
    wrapped = _WRAPPED_CURVE.match(table.get(ref, ""))
    return int(wrapped.group(1)) if wrapped else ref
