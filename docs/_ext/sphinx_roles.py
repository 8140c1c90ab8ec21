"""A griffe extension for the API reference: the docstrings' Sphinx roles as mkdocs cross-references.

rbcad's numpydoc docstrings name other objects the Sphinx way, ``:func:`rbcad.occ.step.export_step``` or
``:class:`~rbcad.RationalBezier``` (``~``: show the last name only).  mkdocstrings renders Markdown, so each
fully qualified role becomes an autorefs link ``[`export_step`][rbcad.occ.step.export_step]`` — which the strict
build fails on when its target is not in the reference, so a stale name is caught — and a role with a short name
(``:func:`to_nurbs```, meaning the module's own) becomes plain code.  ``:math:`x``` becomes ``\\(x\\)``, which
arithmatex hands to MathJax.
"""

from __future__ import annotations

import re
from typing import Any

import griffe

ROLE = re.compile(r":(?:mod|func|class|data|meth|attr|exc|obj|const):`(~?)([^`]+)`")
MATH = re.compile(r":math:`([^`]+)`")


def markdown(match: re.Match[str]) -> str:
    """The Markdown for one role: a link when the target is qualified by ``rbcad.``, else code."""
    short, target = match.group(1) == "~", match.group(2).strip()
    shown = target.rsplit(".", 1)[-1] if short else target
    if target.startswith("rbcad."):
        return f"[`{shown}`][{target}]"
    return f"`{shown}`"


class SphinxRoles(griffe.Extension):
    """Rewrites the roles of every docstring griffe loads."""

    def on_instance(self, *, obj: griffe.Object, **kwargs: Any) -> None:
        if obj.docstring is not None:
            text = ROLE.sub(markdown, obj.docstring.value)
            obj.docstring.value = MATH.sub(lambda m: rf"\({m.group(1)}\)", text)
