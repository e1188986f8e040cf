"""`vimcert report --derivation X` reports X: its own title, theorems, steps and premises.

The derivations here are generated: one or two steps whose truth is known by construction
(``c x^T K x = x^T (c K) x`` holds for every c; ``x^T ((c + 1) K) x`` in its place does not),
so the oracle is the construction, not the kernel. The report of such a derivation must
name only that derivation: nothing of the shipped paper audit may leak into it.
"""

from __future__ import annotations

import json
import re
from fractions import Fraction
from pathlib import Path

import pytest
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st
from report_support import CACHE_DIR, declared_spec, pdf_text

from vimcert.errors import ReportError
from vimcert.report import ReportOptions, build_report
from vimcert.report.sections import NEEDS, SECTION_BUILDERS, applicable
from vimcert.report.sections.claim_arithmetic import arithmetic_verdict, exact_value
from vimcert.report.spec import KEYS

#: Words of the shipped paper audit that must not appear in another derivation's report.
FOREIGN = ("Park", "Choi", "park-choi", "theorem-2", "Theorem 2", "eq18", "(12)", "Fig. 3")


def _derivation(name: str, coeff: Fraction, true: bool, two_steps: bool) -> str:
    wrong = "" if true else " + 1"
    extra = (
        f'\nT.step("s2", "=", x.T * K * x * (c{wrong}), note="scalar moved to the right")'
        if two_steps
        else ""
    )
    return f'''"""A generated derivation."""
import sympy as sp
from vimcert.proof import Derivation

P = Derivation("{name}", "Generated: scaling a quadratic form")
x = P.vector("x")
K = P.matrix("K", symmetric=True, pd=True)
c = sp.Rational({coeff.numerator}, {coeff.denominator})
T = P.theorem("scaling", "c x^T K x equals x^T (c K) x")
T.start("s0", c * x.T * K * x, label="q")
T.step("s1", "=", x.T * ((c{wrong}) * K) * x, note="pull the scalar inside"){extra}
'''


def _build(tmp_path: Path, source: str, name: str) -> object:
    path = tmp_path / f"{name.replace('-', '_')}.py"
    path.write_text(source, encoding="utf-8")
    return build_report(
        ReportOptions(derivation=str(path), profile="quick", cache_dir=CACHE_DIR, workers=1)
    )


@settings(
    max_examples=3, deadline=None, suppress_health_check=[HealthCheck.function_scoped_fixture]
)
@given(
    num=st.integers(-9, 9).filter(lambda v: v != 0),
    den=st.integers(1, 7),
    true=st.booleans(),
    two=st.booleans(),
)
def test_generated_derivations_get_their_own_report(
    tmp_path: Path, num: int, den: int, true: bool, two: bool
) -> None:
    _check_own_report(tmp_path, Fraction(num, den), true, two)


@pytest.mark.parametrize("true", [True, False])
def test_a_user_derivation_report_names_only_that_derivation(tmp_path: Path, true: bool) -> None:
    _check_own_report(tmp_path, Fraction(3, 4), true, two=True)


def _check_own_report(tmp_path: Path, coeff: Fraction, true: bool, two: bool) -> None:
    name = f"user-scaling-{'true' if true else 'false'}"
    built = _build(tmp_path, _derivation(name, coeff, true, two), name)
    assert built.name == name
    assert [s.id for s in built.report.sections] == ["summary", "steps", "reproducibility"]
    assert built.report.title == "Audit of Generated: scaling a quadratic form"
    verdicts = built.json["verdicts"]
    assert verdicts["s1"] == ("verified" if true else "refuted")
    if two:
        assert verdicts["s2"] == "verified"  # an identity, whatever came before
    steps = built.report.section("steps").facts
    theorem = steps["theorem_verdicts"]["scaling"]
    assert theorem == ("proven" if true else "not proven")
    # the summary's finding is this derivation's theorem, with its computed verdict
    assert [f["id"] for f in built.json["findings"]] == ["scaling"]
    assert built.json["findings"][0]["verdict"] == theorem
    if not true:
        cex = next(s for s in steps["steps"] if s["id"] == "s1")["counterexample"]
        assert cex is not None  # re-checked by the kernel; shown in the report
        assert "Exact counterexample to s1" in built.html
    text = built.html + pdf_text(built.pdf) + json.dumps(built.json)
    for word in FOREIGN:
        assert word not in text, word
    assert "not available" not in built.html
    # the author's LaTeX label of the chain's start and the step notes are shown
    assert "pull the scalar inside" in built.html
    assert re.search(r'id="theorem-scaling"', built.html)


def test_every_section_needs_only_declared_keys_and_park_choi_declares_them_all() -> None:
    ids = {e[0] for e in SECTION_BUILDERS}
    assert set(NEEDS) <= ids
    assert {k for keys in NEEDS.values() for k in keys} <= set(KEYS)
    spec = declared_spec("park-choi-2020")
    assert [e[0] for e in applicable(frozenset(spec.entries))] == [e[0] for e in SECTION_BUILDERS]
    corrected = declared_spec("corrected-iss")
    assert [e[0] for e in applicable(frozenset(corrected.entries))] == ["steps", "corrected"]
    assert [e[0] for e in applicable(frozenset())] == ["steps"]


def test_an_unknown_report_entry_is_bad_input(tmp_path: Path) -> None:
    source = _derivation("typo", Fraction(1), True, False) + 'P.declare_report(robott="x")\n'
    with pytest.raises(ReportError, match="unknown report entry robott"):
        _build(tmp_path, source, "typo")


@given(st.fractions(max_denominator=50), st.fractions(max_denominator=50))
def test_declared_arithmetic_is_checked_exactly(a: Fraction, b: Fraction) -> None:
    expr = f"({a.numerator}/{a.denominator}) + ({b.numerator}/{b.denominator})"
    assert exact_value(expr) == a + b
    good = [["t", expr, f"{(a + b).numerator}/{(a + b).denominator}"]]
    bad = [["t", expr, f"{(a + b + 1).numerator}/{(a + b + 1).denominator}"]]
    assert arithmetic_verdict(good)[0] == "verified"
    assert arithmetic_verdict(bad)[0] == "refuted"


def test_declared_arithmetic_is_data_not_code() -> None:
    for text in ("__import__('os')", "2**10", "abs(-1)", "x + 1"):
        with pytest.raises(ReportError):
            exact_value(text)
