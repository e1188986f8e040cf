"""The built report: every section present in both formats, computed verdicts, MathML."""

from __future__ import annotations

import re

from report_support import engine_audit, pdf_text, quick_build

from vimcert.report import SECTION_IDS


def test_every_section_in_html_and_pdf() -> None:
    built = quick_build()
    assert [s.id for s in built.report.sections] == list(SECTION_IDS)
    text = pdf_text(built.pdf)
    for number, section in enumerate(built.report.sections, start=1):
        assert f'<section id="{section.id}">' in built.html
        assert f"<h2>{number}. {section.title}</h2>" in built.html
        assert f"{number}. {section.title}" in text, section.title


def test_html_is_self_contained() -> None:
    html = quick_build().html
    assert re.search(r"""(src|href)\s*=\s*["'](https?:)?//""", html) is None
    assert "<script" not in html
    assert "@import" not in html
    # Only in-document references (SVG clip paths: url(#id)) are allowed.
    assert re.search(r"url\(\s*['\"]?(?!#)", html) is None
    assert html.count("<svg") >= 1


def test_every_equation_block_has_mathml() -> None:
    built = quick_build()
    equations = [
        b for s in built.report.sections for b in s.blocks if type(b).__name__ == "Equation"
    ]
    for eq in equations:
        match = re.search(
            rf'<div class="equation[^"]*" id="{re.escape(eq.label)}"><div class="body">(.*?)</div>',
            built.html,
            re.S,
        )
        assert match is not None, eq.label
        assert match.group(1).startswith("<math") and "</math>" in match.group(1)


def test_sidecar_lists_sections_and_findings() -> None:
    built = quick_build()
    assert built.json["sections"] == list(SECTION_IDS)
    ids = [f["id"] for f in built.json["findings"]]
    assert ids == ["eq18", "eq33", "theorem-2", "theorem-3", "corrected"]
    assert built.json["profile"]["name"] == "quick"


def test_theorem2_section_matches_the_refutation_engine() -> None:
    from report_support import declared_spec

    from vimcert.refute import refute_theorem

    built = quick_build()
    facts = built.report.section("theorem2").facts
    declared = declared_spec().section("refute")
    assert declared["target"] == "park-choi-2020/theorem-2"
    engine = refute_theorem(
        declared["target"], alpha=declared["alpha"], damping=declared["damping"]
    )
    assert facts["verdict"] == engine.verdict
    assert facts["growth_factor"] == engine.growth_factor
    assert 'id="plot-theorem2-error"' in built.html
    assert engine.verdict in pdf_text(built.pdf)


def test_every_step_appears_with_the_engines_verdict() -> None:
    built = quick_build()
    engine = engine_audit()
    assert built.json["verdicts"] == {s.id: s.verdict for s in engine.steps}
    summary = built.report.section("summary")
    rows = {
        (row[0].text, row[1]): row
        for b in summary.blocks
        if type(b).__name__ == "Table"
        for row in b.rows
        if hasattr(row[0], "text")
    }
    for step in engine.steps:
        # In the HTML: the summary row (id linked to the step, kind, relation, verdict) and
        # the typeset equation.
        pattern = (
            rf'<td><a href="#{re.escape(step.id)}">{re.escape(step.id)}</a></td><td>step</td>'
            rf"<td>[^<]*</td>"
            rf'<td><span class="verdict \w+">{re.escape(step.verdict)}</span>'
        )
        assert re.search(pattern, built.html), step.id
        assert f'id="{step.id}"><div class="body"><math' in built.html, step.id
        assert rows[(step.id, "step")][3].text == step.verdict
    for thm in engine.theorems:
        assert rows[(thm.id, "theorem (proof)")][3].text == thm.verdict


def test_findings_carry_the_engines_counterexample() -> None:
    built = quick_build()
    eq18 = engine_audit().step("eq18")
    finding = next(f for f in built.json["findings"] if f["id"] == "eq18")
    assert finding["verdict"] == eq18.verdict
    assert eq18.counterexample is not None
    assert f"left side = {eq18.counterexample.lhs}" in finding["sentence"]
    assert f"right side = {eq18.counterexample.rhs}" in finding["sentence"]


def test_every_section_of_the_report_is_available() -> None:
    built = quick_build()
    missing = {
        s.id: s.facts.get("reason")
        for s in built.report.sections
        if not s.facts.get("available", True)
    }
    assert missing == {}
    assert "not available in this build" not in built.html


def test_every_numbered_equation_of_the_paper_is_typeset_with_its_number() -> None:
    from report_support import paper_equations

    built = quick_build()
    numbers = [eq.number for eq in paper_equations()]
    assert {"12", "13", "14", "26", "37"} <= set(numbers)
    assert [str(n) for n in range(14, 38)] == [n for n in numbers if 14 <= int(n) <= 37]
    for number in numbers:
        match = re.search(
            rf'<h3 id="paper-{number}">Eq\. \({number}\)</h3>.*?<div class="equation paper" '
            rf'id="paper-{number}-printed">.*?<span class="tag">\({number}\)</span>',
            built.html,
            re.S,
        )
        assert match is not None, number


def test_premises_are_shown_and_theorem3_is_blamed_on_its_own_errors() -> None:
    built = quick_build()
    for premise in ("eq20a", "eq35a", "eq37a", "eq29a", "eq31a", "case1-vdot"):
        assert f'id="{premise}"><div class="body"><math' in built.html, premise
    engine = engine_audit()
    own = [s for s in engine.theorem("theorem-3").steps if engine.step(s).verdict != "verified"]
    facts = built.report.section("steps").facts
    assert facts["own_errors"]["theorem-3"] == own
    finding = next(f for f in built.json["findings"] if f["id"] == "theorem-3")
    for step in own:
        assert step in finding["sentence"]
    assert "**" not in finding["sentence"] and ".T" not in finding["sentence"]


def test_key_identity_is_proven_by_the_kernel_next_to_the_counterexample() -> None:
    built = quick_build()
    facts = built.report.section("steps").facts
    assert facts["equivalences"]["key-identity"] == "proven"
    html = built.html
    assert html.index('id="eq18"') < html.index('id="key-square"') < html.index('id="paper-19"')
    assert "At the counterexample" in html


def test_claims_against_evidence_cover_the_papers_claims() -> None:
    built = quick_build()
    section = built.report.section("conclusions")
    table = next(b for b in section.blocks if type(b).__name__ == "Table")
    claims = " ".join(str(row[0]) for row in table.rows)
    for phrase in ("Theorem 2", "remains negative", "all the time", "Theorem 3", "(37)"):
        assert phrase in claims, phrase
    assert "bound (21)" in built.html
