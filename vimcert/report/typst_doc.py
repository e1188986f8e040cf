"""The PDF writer: the document model as typst source, compiled by the ``typst`` package.

Determinism: the same report gives the same PDF bytes. The document date is ``none``, the
compile timestamp is fixed, and only the fonts bundled with typst are used (system fonts
differ between machines). Plots are written as SVG files next to the source in a
temporary directory and embedded as vector images.
"""

from __future__ import annotations

import re
import tempfile
from contextvars import ContextVar
from pathlib import Path

from vimcert.errors import ReportError
from vimcert.report.anchors import anchor_of, anchors, safe_label
from vimcert.report.model import (
    Block,
    Code,
    Display,
    Equation,
    Heading,
    Inline,
    ItemList,
    Link,
    Math,
    Paragraph,
    Plot,
    Report,
    Section,
    Strong,
    Table,
    Tex,
    Unavailable,
    Verdict,
)
from vimcert.report.tex import equation_rows, indent_rows, sympy_tex, tex_typst

__all__ = ["FIXED_TIMESTAMP", "compile_pdf", "render_typst"]

#: Compile timestamp (seconds since the epoch) so the PDF never records the build time.
FIXED_TIMESTAMP = 0

_PREAMBLE = """#set document(title: {title}, author: "vimcert", date: none)
#set page(paper: "a4", margin: (x: 2cm, y: 2cm), numbering: "1")
#set text(font: "Libertinus Serif", size: 10.5pt, lang: "en")
#set par(justify: false)
#set heading(numbering: "1.")
#show heading.where(level: 1): set text(size: 14pt, fill: rgb("#1f4e89"))
#show heading: set block(sticky: true)
#show raw: set text(font: "DejaVu Sans Mono", size: 8.5pt)
#show figure: set block(breakable: true)
#show figure.where(kind: table): set figure.caption(position: top)
#set par(leading: 0.75em)
#let verdict(word, tone) = box(
  inset: (x: 4pt, y: 1.5pt), radius: 6pt,
  fill: if tone == "good" {{ rgb("#e3f4e8") }} else if tone == "bad" {{ rgb("#fbe4e4") }} else {{ rgb("#eef0f3") }},
  text(size: 8.5pt, weight: "bold",
    fill: if tone == "good" {{ rgb("#146c2e") }} else if tone == "bad" {{ rgb("#a4161a") }} else {{ black }},
    word))
"""


#: Tables with at most this many rows are never split across pages.
_UNBROKEN_ROWS = 25


def _string(text: str) -> str:
    """A typst string literal."""
    escaped = text.replace("\\", "\\\\").replace('"', '\\"').replace("\n", " ")
    return f'"{escaped}"'


def _text(text: str) -> str:
    """Markup that shows ``text`` literally (no markup characters interpreted)."""
    return f"#{_string(text)}" if text else ""


def _tall(svg: str) -> bool:
    """Whether an SVG is taller than 0.8 of its width (matplotlib writes both in pt)."""
    match = re.search(r'<svg[^>]*\bwidth="([\d.]+)pt"[^>]*\bheight="([\d.]+)pt"', svg)
    if match is None:
        return False
    return float(match.group(2)) > 0.8 * float(match.group(1))


#: Anchors of the report being typeset (a link to anything else is plain text).
_KNOWN: ContextVar[frozenset[str]] = ContextVar("known_labels", default=frozenset())
#: Labels already attached (typst refuses a link to a label that occurs twice).
_GIVEN: ContextVar[set[str] | None] = ContextVar("given_labels", default=None)


def _label(anchor: str | None) -> str:
    """`` <label>`` the first time an anchor is attached, "" after that."""
    given = _GIVEN.get()
    if not anchor or given is None or anchor in given:
        return ""
    given.add(anchor)
    return f" <{safe_label(anchor)}>"


def _inline(part: Inline | tuple[Inline, ...]) -> str:
    if isinstance(part, Link):
        if part.target in _KNOWN.get():
            return f"#link(<{safe_label(part.target)}>)[{_text(part.text)}]"
        return _text(part.text)
    if isinstance(part, tuple):
        return "".join(_inline(p) for p in part)
    if isinstance(part, str):
        return _text(part)
    if isinstance(part, Math):
        return f"${tex_typst(sympy_tex(part.expr))}$"
    if isinstance(part, Tex):
        return f"${tex_typst(part.tex)}$"
    if isinstance(part, Code):
        return f"#raw({_string(part.text)})"
    if isinstance(part, Strong):
        return f"#strong({_string(part.text)})"
    if isinstance(part, Verdict):
        return f"#verdict({_string(part.label)}, {_string(part.tone)})"
    raise TypeError(f"unknown inline part {type(part).__name__}")


def _cell(content: Inline | tuple[Inline, ...]) -> str:
    """A table cell; a matrix is set as display math, so the row grows to hold it (inline,
    its brackets would spill over the rows above and below)."""
    if isinstance(content, Tex) and "matrix" in content.tex:
        return f"$ {tex_typst(content.tex)} $"
    return _inline(content)


def _block(block: Block, images: dict[str, str]) -> str:
    if isinstance(block, Paragraph):
        return "".join(_inline(p) for p in block.parts) + "\n"
    if isinstance(block, Heading):
        # a bookmark in the PDF outline, not a numbered entry of the table of contents
        return (
            "#heading(level: 2, numbering: none, outlined: false, bookmarked: true)"
            f"[{_text(block.text)}]{_label(anchor_of(block))}\n"
        )
    if isinstance(block, Equation):
        rows = equation_rows(block.lhs, block.relation, block.rhs, dict(block.names))
        return _display(rows, f"({block.label})", paper=False) + _label(block.label) + "\n"
    if isinstance(block, Display):
        shown = _display(block.rows, block.tag, paper=block.kind == "paper")
        return shown + _label(block.label) + "\n"
    if isinstance(block, Table):
        # the header row repeats on every page a long table continues on
        header = ", ".join(f"[#strong({_string(h)})]" for h in block.header)
        cells = [f"table.header({header})"]
        for row in block.rows:
            cells.extend(f"[{_cell(c)}]" for c in row)
        table = (
            f"#table(columns: {len(block.header)}, stroke: 0.4pt + luma(200), "
            f"inset: 4pt, align: left, {', '.join(cells)})"
        )
        if not block.caption:
            return f"{table}\n"
        figure = f"figure({table[1:]}, caption: [{_text(block.caption)}], kind: table)"
        if len(block.rows) > _UNBROKEN_ROWS:
            return f"#{figure}\n"  # long: breaks across pages, caption on the first
        # short: kept whole, so its caption (above it) never ends a page alone
        return f"#block(breakable: false, {figure})\n"
    if isinstance(block, ItemList):
        return "".join(f"- {''.join(_inline(p) for p in i.parts)}\n" for i in block.items)
    if isinstance(block, Plot):
        filename = f"{block.name}.svg"
        images[filename] = block.svg
        # A tall figure floats, so typst fills the rest of a page with text instead of
        # leaving it blank when the figure does not fit; small ones stay in place.
        placement = "placement: auto, " if _tall(block.svg) else ""
        return (
            f'#figure(image("{filename}", width: 100%), {placement}'
            f"caption: [{_text(block.caption)}]){_label(anchor_of(block))}\n"
        )
    if isinstance(block, Unavailable):
        return (
            f'#block(fill: rgb("#fff7e0"), inset: 6pt, width: 100%)[#strong({_string(block.what)}): '
            f"{_text('not available in this build (' + block.reason + ').')}]\n"
        )
    raise TypeError(f"unknown block {type(block).__name__}")


def _display(rows: tuple[tuple[str, str, str], ...], tag: str, *, paper: bool) -> str:
    """Display math, one line per row aligned at the relation, the tag unbreakable at the
    right. The rows are already short enough for the page, so typst never has to break
    inside an expression."""
    if len(rows) == 1:
        math = tex_typst(" ".join(p for p in rows[0] if p))
    else:
        lines = []
        for left, rel, right in indent_rows(rows):
            lines.append(
                f"{tex_typst(left) if left else ''} & {tex_typst(' '.join(p for p in (rel, right) if p))}"
            )
        math = " \\\n".join(lines)
    fill = 'fill: rgb("#f6f8fb"), ' if paper else ""
    tagged = f"#box(text(fill: gray)[{_text(tag)}])"
    return (
        f"#block({fill}inset: (x: 4pt, y: 2pt), width: 100%, breakable: false)"
        f"[#grid(columns: (1fr, auto), align: (center + horizon, right + horizon), "
        f"[$ {math} $], [{tagged}])]"
    )


def _section(section: Section, images: dict[str, str]) -> str:
    parts = [f"= {_text(section.title)} <{safe_label(section.id)}>\n"]
    parts.extend(_block(b, images) + "\n" for b in section.blocks)
    if section.command:
        shown = (
            f"#raw({_string(section.command)})"
            if section.command.startswith("vimcert ")
            else _text(section.command + ".")
        )
        parts.append(f"Regenerate: {shown}\n")
    return "\n".join(parts)


def render_typst(report: Report) -> tuple[str, dict[str, str]]:
    """The typst source of a report and the image files it refers to.

    Parameters
    ----------
    report
        The document model.

    Returns
    -------
    tuple[str, dict[str, str]]
        The ``main.typ`` source, and a map from image file name to SVG text.

    Examples
    --------
    >>> from vimcert.report.model import Report, Section, paragraph
    >>> source, images = render_typst(Report("T", "s", (Section("a", "A", (paragraph("x"),)),)))
    >>> "= #\\"A\\" <a>" in source and images == {}
    True
    """
    images: dict[str, str] = {}
    known = _KNOWN.set(frozenset(anchors(report)))
    given = _GIVEN.set({s.id for s in report.sections})
    try:
        body = "\n".join(_section(s, images) for s in report.sections)
    finally:
        _KNOWN.reset(known)
        _GIVEN.reset(given)
    head = _PREAMBLE.format(title=_string(report.title))
    title = (
        f'#align(center)[#text(size: 18pt, weight: "bold")[{_text(report.title)}]\\ '
        f"#text(fill: gray)[{_text(report.subtitle)}]]\n#outline(depth: 1)\n"
    )
    return head + title + body, images


def compile_pdf(report: Report) -> bytes:
    """Typeset a report to PDF bytes (deterministic for equal reports).

    Parameters
    ----------
    report
        The document model.

    Returns
    -------
    bytes
        The PDF.

    Raises
    ------
    ReportError
        When typst rejects the generated source (a vimcert bug, reported with typst's
        message rather than a backend traceback).
    """
    import typst

    source, images = render_typst(report)
    with tempfile.TemporaryDirectory(prefix="vimcert-typst-") as tmp:
        root = Path(tmp)
        for name, svg in images.items():
            (root / name).write_text(svg, encoding="utf-8")
        main = root / "main.typ"
        main.write_text(source, encoding="utf-8")
        try:
            pdf = typst.compile(
                str(main), root=str(root), timestamp=FIXED_TIMESTAMP, ignore_system_fonts=True
            )
        except Exception as exc:  # typst raises TypstError (a RuntimeError) on bad source
            raise ReportError(f"typst could not typeset the report: {exc}") from exc
    if not isinstance(pdf, bytes):
        raise ReportError("typst returned no PDF")
    return pdf
