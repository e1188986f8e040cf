"""The PDF: opens, has the sections, and two builds give the same bytes."""

from __future__ import annotations

import io
import re

import pytest
from report_support import engine_audit, pdf_text, quick_build, quick_cli_run

from vimcert.report.model import Paragraph, Report, Section, Table
from vimcert.report.typst_doc import compile_pdf


def test_pdf_opens_with_pypdf() -> None:
    from pypdf import PdfReader

    reader = PdfReader(io.BytesIO(quick_build().pdf))
    assert len(reader.pages) >= 2
    titles = [item.title for item in reader.outline if hasattr(item, "title")]
    assert titles[0].endswith("Summary") and titles[-1].endswith("Reproducibility")
    meta = reader.metadata
    assert meta is not None and "/CreationDate" not in meta  # no build time recorded


def test_two_builds_give_identical_pdf_bytes() -> None:
    first = quick_build()
    # A second, independent build: `vimcert report --quick` (a new context; the cached
    # sections are re-read from disk), which writes what it built.
    result, out = quick_cli_run()
    assert result.code == 0, result.stderr
    assert result.json()["cache"]["hits"] >= 1
    assert (out / "park-choi-2020.pdf").read_bytes() == first.pdf
    assert (out / "park-choi-2020.html").read_text(encoding="utf-8") == first.html


def test_pdf_text_has_the_engines_verdict_for_eq18() -> None:
    text = pdf_text(quick_build().pdf)
    verdict = engine_audit().step("eq18").verdict
    # The summary row: id, kind, relation, verdict (pypdf keeps the row on one line).
    assert re.search(rf"eq18\s+step\s+<=\s+{verdict}\b", text), text[:2000]
    # And the step's own paragraph in section 2.
    assert re.search(rf"eq18: relation <= to eq17\. Verdict\s+{verdict}", text)


@pytest.mark.parametrize("filler", range(30, 56, 4))
def test_a_short_table_keeps_its_caption_on_its_page(filler: int) -> None:
    # Lines of text push a short captioned table towards the foot of page 1, past the
    # point where only its caption would fit; caption and rows must still share a page.
    from pypdf import PdfReader

    text = tuple(Paragraph((f"Line {k} of the filler.",)) for k in range(filler))
    table = Table(("name", "value"), tuple((f"row{k}", str(k)) for k in range(6)), "Probe table")
    report = Report("t", "s", (Section("s", "S", (*text, table)),))
    pages = [p.extract_text() for p in PdfReader(io.BytesIO(compile_pdf(report))).pages]
    caption = [k for k, page in enumerate(pages) if "Probe table" in page]
    last_row = [k for k, page in enumerate(pages) if "row5" in page]
    assert caption == [k for k, page in enumerate(pages) if "row0" in page] and last_row == caption


def test_the_pdf_has_a_bookmark_per_paper_equation_and_internal_links() -> None:
    from pypdf import PdfReader
    from report_support import paper_equations

    reader = PdfReader(io.BytesIO(quick_build().pdf))

    def titles(outline: list[object]) -> list[str]:
        out: list[str] = []
        for item in outline:
            out.extend(titles(item) if isinstance(item, list) else [str(item.title)])
        return out

    marks = titles(reader.outline)
    for eq in paper_equations():
        assert f"Eq. ({eq.number})" in marks, eq.number
    links = [
        a.get_object()
        for page in reader.pages
        for a in (page.get("/Annots") or [])
        if a.get_object().get("/Subtype") == "/Link"
    ]
    assert len(links) >= len(paper_equations())  # each status line links to its step
