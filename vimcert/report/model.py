"""The report's document model: sections of blocks, independent of any output format.

Section builders produce these objects from engine results; the HTML and typst writers
render them. Nothing here knows about HTML or typst, so both formats show the same content.
Equations hold SymPy expressions (never retyped text), so each writer typesets them itself.
"""

from __future__ import annotations

from dataclasses import dataclass, field
from typing import Any, Literal, TypeAlias

__all__ = [
    "Block",
    "Code",
    "Display",
    "Equation",
    "Heading",
    "Inline",
    "Item",
    "ItemList",
    "Link",
    "Math",
    "Paragraph",
    "Plot",
    "Report",
    "Section",
    "Strong",
    "Table",
    "Tex",
    "Unavailable",
    "Verdict",
    "paragraph",
    "verdict_tone",
]

Tone = Literal["good", "bad", "neutral"]


def verdict_tone(verdict: str) -> Tone:
    """Colour class of a verdict word: good (holds), bad (fails) or neutral."""
    word = verdict.lower().strip()
    if word in {
        "verified",
        "proven",
        "certified",
        "holds",
        "intact",
        "feasible",
        "symmetric",
        "inside the bound",
    }:
        return "good"
    if word in {
        "refuted",
        "inconsistent",
        "not decided",
        "not proven",
        "broken",
        "fails",
        "violated",
        "infeasible",
        "not symmetric",
        "diverges",
    }:
        return "bad"
    return "neutral"


@dataclass(frozen=True)
class Math:
    """An inline SymPy expression, typeset by each writer."""

    expr: Any


@dataclass(frozen=True)
class Tex:
    """Inline math as LaTeX of the subset :mod:`vimcert.report.tex` converts."""

    tex: str


@dataclass(frozen=True)
class Code:
    """Inline monospace text (a command, an identifier)."""

    text: str


@dataclass(frozen=True)
class Strong:
    """Inline bold text."""

    text: str


@dataclass(frozen=True)
class Verdict:
    """A computed verdict word, shown as a coloured badge.

    An unknown word (a verdict a newer engine adds) is shown as it is, in neutral colour.
    """

    text: str

    @property
    def tone(self) -> Tone:
        """good, bad or neutral."""
        return verdict_tone(self.text)

    @property
    def label(self) -> str:
        """The words shown in the badge: the kernel's own word, as ``vimcert derive`` prints it
        (the step's text and its witness table say what an ``inconsistent`` step means)."""
        return self.text


@dataclass(frozen=True)
class Link:
    """A cross-reference to an anchor of the report (a section, an equation, a step).

    Attributes
    ----------
    text
        The words shown.
    target
        The anchor id (``"eq18"``, ``"paper-18"``, ``"theorem2"``); a writer shows plain text
        when no block of the report carries that anchor.
    """

    text: str
    target: str


Inline: TypeAlias = str | Math | Tex | Code | Strong | Verdict | Link


@dataclass(frozen=True)
class Heading:
    """A sub-heading inside a section (an equation of the paper): anchored, and a PDF bookmark.

    Attributes
    ----------
    id
        Anchor id.
    text
        Heading text.
    """

    id: str
    text: str


@dataclass(frozen=True)
class Paragraph:
    """A paragraph of inline parts."""

    parts: tuple[Inline, ...]


def paragraph(*parts: Inline) -> Paragraph:
    """Build a :class:`Paragraph` from inline parts."""
    return Paragraph(tuple(parts))


@dataclass(frozen=True)
class Equation:
    """A displayed relation ``lhs relation rhs`` typeset from SymPy expressions.

    Attributes
    ----------
    label
        The equation's tag, e.g. ``"eq18"`` (used as an anchor and shown at the right).
    lhs
        Left side (SymPy), or None for a bare expression.
    relation
        ``"="``, ``"<="``, ``"<"``, ``">="``, ``">"`` or ``""``.
    rhs
        Right side (SymPy).
    names
        Display names (LaTeX) of the symbols, by symbol name (``("Kdot", "\\dot{K}")``).
    """

    label: str
    lhs: Any
    relation: str
    rhs: Any
    names: tuple[tuple[str, str], ...] = ()


@dataclass(frozen=True)
class Display:
    """A displayed equation given as LaTeX lines (the paper's printed equations).

    Attributes
    ----------
    label
        Anchor id (``"paper-18"``).
    rows
        ``(left, relation, right)`` LaTeX per line; relation and left may be empty.
    tag
        Shown at the right, e.g. ``"(18)"``.
    kind
        ``"paper"`` (as the paper prints it, set off) or ``"kernel"`` (what the kernel checked).
    """

    label: str
    rows: tuple[tuple[str, str, str], ...]
    tag: str
    kind: str = "paper"


@dataclass(frozen=True)
class Table:
    """A table of inline cells."""

    header: tuple[str, ...]
    rows: tuple[tuple[Inline | tuple[Inline, ...], ...], ...]
    caption: str = ""


@dataclass(frozen=True)
class Item:
    """One bullet: inline parts."""

    parts: tuple[Inline, ...]


@dataclass(frozen=True)
class ItemList:
    """A bulleted list."""

    items: tuple[Item, ...]


@dataclass(frozen=True)
class Plot:
    """A plot as deterministic SVG text.

    Attributes
    ----------
    name
        A file-safe identifier (used for the typst image file).
    svg
        The SVG document.
    caption
        What the plot shows.
    """

    name: str
    svg: str
    caption: str


@dataclass(frozen=True)
class Unavailable:
    """Honest placeholder when a stage cannot be imported or run in this build."""

    what: str
    reason: str


Block: TypeAlias = Paragraph | Equation | Display | Table | ItemList | Plot | Unavailable | Heading


@dataclass(frozen=True)
class Section:
    """A numbered section of the report.

    Attributes
    ----------
    id
        Stable anchor (``"summary"``, ``"steps"``...).
    title
        Heading text.
    blocks
        Content, in order.
    command
        The command that regenerates this section's evidence.
    facts
        JSON-safe computed facts, for the summary and the JSON sidecar.
    """

    id: str
    title: str
    blocks: tuple[Block, ...]
    command: str = ""
    facts: dict[str, Any] = field(default_factory=dict)


@dataclass(frozen=True)
class Report:
    """A whole report: title, subtitle, and its sections in order."""

    title: str
    subtitle: str
    sections: tuple[Section, ...]

    def section(self, section_id: str) -> Section:
        """The section with ``section_id`` (KeyError when absent)."""
        for s in self.sections:
            if s.id == section_id:
                return s
        raise KeyError(section_id)
