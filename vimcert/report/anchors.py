"""Anchors of a report: which blocks can be linked to, each id given once.

Both writers use this: a block carries its anchor only at its first occurrence (a step shown
twice is linked to where it first appears), and a :class:`~vimcert.report.model.Link` whose
target no block carries is shown as plain text, never as a dead link.
"""

from __future__ import annotations

import re

from vimcert.report.model import Block, Display, Equation, Heading, Plot, Report

__all__ = ["anchor_of", "anchors", "safe_label"]

_LABEL = re.compile(r"[^A-Za-z0-9_.:-]")


def safe_label(anchor: str) -> str:
    """``anchor`` as a typst label and an HTML id (other characters become ``_``)."""
    text = _LABEL.sub("_", anchor)
    return text if text[:1].isalpha() else f"a{text}"


def anchor_of(block: Block) -> str | None:
    """The anchor id a block carries (None: it cannot be linked to)."""
    if isinstance(block, Equation | Display):
        return block.label or None
    if isinstance(block, Heading):
        return block.id
    if isinstance(block, Plot):
        return f"plot-{block.name}"
    return None


def anchors(report: Report) -> set[str]:
    """Every anchor of ``report``: section ids and the anchors of their blocks."""
    out = {s.id for s in report.sections}
    for section in report.sections:
        for block in section.blocks:
            found = anchor_of(block)
            if found:
                out.add(found)
    return out
