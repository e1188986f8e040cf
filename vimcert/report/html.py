"""The HTML writer: one self-contained file, MathML for math, inline SVG for plots.

The page loads nothing: the CSS is embedded, there are no scripts, fonts or images from
anywhere else, so it reads the same offline and in a sandboxed viewer.
"""

from __future__ import annotations

import html
import re
from collections.abc import Iterable
from contextvars import ContextVar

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
from vimcert.report.tex import equation_rows, indent_rows, sympy_tex, tex_inner_mathml, tex_mathml

__all__ = ["CSS", "render_html"]

CSS = """
:root { --fg: #1d232b; --muted: #5b6673; --rule: #d5dbe1; --good: #146c2e; --bad: #a4161a;
        --good-bg: #e3f4e8; --bad-bg: #fbe4e4; --neutral-bg: #eef0f3; --accent: #1f4e89; }
* { box-sizing: border-box; }
body { margin: 0; color: var(--fg); background: #fbfbfa;
       font: 16px/1.55 Georgia, "DejaVu Serif", "Times New Roman", serif; }
main { max-width: 60rem; margin: 0 auto; padding: 2.5rem 2rem 4rem; background: #fff;
       border-left: 1px solid var(--rule); border-right: 1px solid var(--rule); }
h1 { font-size: 1.9rem; line-height: 1.2; margin: 0 0 .3rem; color: var(--accent); }
.subtitle { color: var(--muted); margin: 0 0 1.5rem; }
h2 { font-size: 1.35rem; margin: 2.6rem 0 .8rem; padding-bottom: .25rem;
     border-bottom: 2px solid var(--rule); color: var(--accent); }
nav ol { columns: 2; margin: 0 0 1rem; padding-left: 1.4rem; }
nav a, a { color: var(--accent); }
table { border-collapse: collapse; margin: 1rem 0; width: 100%; font-size: .92rem; }
caption { caption-side: top; text-align: left; color: var(--muted); padding-bottom: .3rem; }
th, td { border-bottom: 1px solid var(--rule); padding: .35rem .5rem; text-align: left;
         vertical-align: top; }
th { background: var(--neutral-bg); font-weight: 600; }
code { font: .88em/1.4 "DejaVu Sans Mono", Menlo, Consolas, monospace;
       background: var(--neutral-bg); padding: .05rem .3rem; border-radius: 3px; }
.verdict { display: inline-block; padding: .02rem .5rem; border-radius: 1rem; font: 600 .8rem/1.5
           "DejaVu Sans", Helvetica, Arial, sans-serif; background: var(--neutral-bg); }
.verdict.good { color: var(--good); background: var(--good-bg); }
.verdict.bad { color: var(--bad); background: var(--bad-bg); }
.equation { display: flex; align-items: center; gap: 1rem; margin: .8rem 0; }
.equation .body { flex: 1 1 auto; min-width: 0; overflow-x: auto; overflow-y: hidden;
                  padding: .2rem 0; }
math { font-family: "DejaVu Math TeX Gyre", "STIX Two Math", "Latin Modern Math",
       "Cambria Math", math; }
.equation math { font-size: 1.1rem; }
.equation .tag { flex: none; color: var(--muted); font-size: .9rem; white-space: nowrap; }
.equation.paper { background: #f6f8fb; border-left: 3px solid var(--accent); padding: 0 .6rem; }
mo.dot { font-size: 1.35em; font-weight: bold; }
.equation mtable.align > mtr > mtd { text-align: left; padding: .15rem 0; }
.equation mtable.align > mtr > mtd:first-child { text-align: right; }
.equation mtable:not(.align) mtd { padding: .1rem .6em; text-align: center; }
.premise { color: var(--muted); }
.table { overflow-x: auto; }
td { overflow-wrap: break-word; }
td .verdict, td code, td.num, td .n { white-space: nowrap; overflow-wrap: normal; }
h3 { font-size: 1.08rem; margin: 1.8rem 0 .4rem; color: var(--accent); }
.status { color: var(--muted); font-size: .95rem; }
li code { overflow-wrap: anywhere; }
figure { margin: 1.2rem 0; }
figure svg { width: 100%; height: auto; }
figcaption { color: var(--muted); font-size: .9rem; }
.unavailable { border-left: 4px solid #c98a00; background: #fff7e0; padding: .5rem .8rem; }
ul { padding-left: 1.3rem; }
footer { color: var(--muted); font-size: .85rem; margin-top: 3rem; }
@media (max-width: 900px) { main { padding: 1.5rem 1rem 3rem; } .equation math { font-size: 1rem; } }
"""


#: Anchors of the report being rendered (a link to anything else is plain text).
_KNOWN: ContextVar[frozenset[str]] = ContextVar("known_anchors", default=frozenset())
#: Anchors already given to a block (an id appears once in the page).
_GIVEN: ContextVar[set[str] | None] = ContextVar("given_anchors", default=None)
#: A short cell that starts with a number ("0.0132", "< 2.5 1/s", "1.2e+03x in 400 s").
_NUMERIC = re.compile(r"^[<>=~\s]*[-+]?\.?\d")
_NUMERIC_MAX = 28


def _id_attr(anchor: str | None) -> str:
    """` id="..."` the first time an anchor is given, "" after that."""
    given = _GIVEN.get()
    if not anchor or given is None or anchor in given:
        return ""
    given.add(anchor)
    return f' id="{html.escape(safe_label(anchor))}"'


def _inline(part: Inline | tuple[Inline, ...]) -> str:
    if isinstance(part, Link):
        if part.target in _KNOWN.get():
            return f'<a href="#{html.escape(safe_label(part.target))}">{html.escape(part.text)}</a>'
        return html.escape(part.text)
    if isinstance(part, tuple):
        return "".join(_inline(p) for p in part)
    if isinstance(part, str):
        return html.escape(part)
    if isinstance(part, Math):
        return tex_mathml(sympy_tex(part.expr))
    if isinstance(part, Tex):
        return tex_mathml(part.tex)
    if isinstance(part, Code):
        return f"<code>{html.escape(part.text)}</code>"
    if isinstance(part, Strong):
        return f"<strong>{html.escape(part.text)}</strong>"
    if isinstance(part, Verdict):
        return f'<span class="verdict {part.tone}">{html.escape(part.label)}</span>'
    raise TypeError(f"unknown inline part {type(part).__name__}")


def _inlines(parts: Iterable[Inline]) -> str:
    return "".join(_inline(p) for p in parts)


def _block(block: Block) -> str:
    if isinstance(block, Paragraph):
        return f"<p>{_inlines(block.parts)}</p>"
    if isinstance(block, Heading):
        return f"<h3{_id_attr(anchor_of(block))}>{html.escape(block.text)}</h3>"
    if isinstance(block, Equation):
        rows = equation_rows(block.lhs, block.relation, block.rhs, dict(block.names))
        return _display(block.label, rows, f"({block.label})", "equation")
    if isinstance(block, Display):
        css = "equation paper" if block.kind == "paper" else "equation"
        return _display(block.label, block.rows, block.tag, css)
    if isinstance(block, Table):
        caption = f"<caption>{html.escape(block.caption)}</caption>" if block.caption else ""
        head = "".join(f"<th>{html.escape(h)}</th>" for h in block.header)
        body = "".join("<tr>" + "".join(_cell(c) for c in row) + "</tr>" for row in block.rows)
        return (
            f'<div class="table"><table>{caption}<thead><tr>{head}</tr></thead>'
            f"<tbody>{body}</tbody></table></div>"
        )
    if isinstance(block, ItemList):
        items = "".join(f"<li>{_inlines(i.parts)}</li>" for i in block.items)
        return f"<ul>{items}</ul>"
    if isinstance(block, Plot):
        return (
            f"<figure{_id_attr(anchor_of(block))}>{block.svg}"
            f"<figcaption>{html.escape(block.caption)}</figcaption></figure>"
        )
    if isinstance(block, Unavailable):
        return (
            f'<p class="unavailable"><strong>{html.escape(block.what)}</strong>: not available '
            f"in this build ({html.escape(block.reason)}).</p>"
        )
    raise TypeError(f"unknown block {type(block).__name__}")


#: A number in running text of a cell (``9.443e-07``, ``-1.5``): never broken inside.
_NUMBER = re.compile(r"[-+]?\d[\d.,]*(?:e[-+]?\d+)?")


def _cell(content: Inline | tuple[Inline, ...]) -> str:
    """A table cell; no number in it is ever broken across lines."""
    if not isinstance(content, str):
        return f"<td>{_inline(content)}</td>"
    if len(content) <= _NUMERIC_MAX and _NUMERIC.match(content.strip()):
        return f'<td class="num">{_inline(content)}</td>'
    parts, last = [], 0
    for match in _NUMBER.finditer(content):
        parts.append(html.escape(content[last : match.start()]))
        parts.append(f'<span class="n">{html.escape(match.group(0))}</span>')
        last = match.end()
    parts.append(html.escape(content[last:]))
    return f"<td>{''.join(parts)}</td>"


def _display(label: str, rows: tuple[tuple[str, str, str], ...], tag: str, css: str) -> str:
    """A displayed equation: one aligned MathML table, scrolling (never clipped) when wide."""
    if len(rows) == 1:
        left, rel, right = rows[0]
        inner = tex_inner_mathml(" ".join(p for p in (left, rel, right) if p))
    else:
        cells = []
        for left, rel, right in indent_rows(rows):
            lcell = tex_inner_mathml(left) if left else ""
            rcell = tex_inner_mathml(" ".join(p for p in (rel, right) if p))
            cells.append(f"<mtr><mtd>{lcell}</mtd><mtd>{rcell}</mtd></mtr>")
        inner = (
            '<mtable class="align" columnalign="right left" columnspacing="0.3em" '
            'displaystyle="true">' + "".join(cells) + "</mtable>"
        )
    math = f'<math xmlns="http://www.w3.org/1998/Math/MathML" display="block">{inner}</math>'
    return (
        f'<div class="{css}"{_id_attr(label)}><div class="body">{math}</div>'
        f'<span class="tag">{html.escape(tag)}</span></div>'
    )


def _section(number: int, section: Section) -> str:
    body = "\n".join(_block(b) for b in section.blocks)
    command = (
        (
            f'<p class="command">Regenerate: <code>{html.escape(section.command)}</code></p>'
            if section.command.startswith("vimcert ")
            else f'<p class="command">Regenerate: {html.escape(section.command)}.</p>'
        )
        if section.command
        else ""
    )
    title = html.escape(section.title)
    return (
        f'<section id="{html.escape(section.id)}">\n<h2>{number}. {title}</h2>\n'
        f"{body}\n{command}\n</section>"
    )


def render_html(report: Report) -> str:
    """Render a report as one self-contained HTML document.

    Parameters
    ----------
    report
        The document model.

    Returns
    -------
    str
        The HTML text (UTF-8; MathML and inline SVG; no external resources).

    Examples
    --------
    >>> from vimcert.report.model import Report, Section, paragraph
    >>> page = render_html(Report("T", "s", (Section("a", "A", (paragraph("hi"),)),)))
    >>> '<section id="a">' in page and "http-equiv" not in page
    True
    """
    known = _KNOWN.set(frozenset(anchors(report)))
    given = _GIVEN.set({s.id for s in report.sections})
    try:
        return _page(report)
    finally:
        _KNOWN.reset(known)
        _GIVEN.reset(given)


def _page(report: Report) -> str:
    toc = "".join(
        f'<li><a href="#{html.escape(s.id)}">{html.escape(s.title)}</a></li>'
        for s in report.sections
    )
    sections = "\n".join(_section(i + 1, s) for i, s in enumerate(report.sections))
    return (
        "<!DOCTYPE html>\n"
        '<html lang="en">\n<head>\n<meta charset="utf-8">\n'
        '<meta name="viewport" content="width=device-width, initial-scale=1">\n'
        f"<title>{html.escape(report.title)}</title>\n<style>{CSS}</style>\n</head>\n"
        f"<body>\n<main>\n<h1>{html.escape(report.title)}</h1>\n"
        f'<p class="subtitle">{html.escape(report.subtitle)}</p>\n'
        f"<nav><ol>{toc}</ol></nav>\n{sections}\n"
        "<footer>Generated by vimcert. Every verdict and number above was computed by the "
        "engines named in its section; none was typed in.</footer>\n</main>\n</body>\n</html>\n"
    )
