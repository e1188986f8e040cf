"""The report's one notation: LaTeX subset to typst and MathML, kernel-checked equivalences."""

from __future__ import annotations

import sympy as sp
from hypothesis import given, settings
from hypothesis import strategies as st
from report_support import paper_equations

from vimcert.proof import Derivation, audit, certificate, square
from vimcert.report.evidence import evidence_parts, expression_tex, value_tex
from vimcert.report.model import Tex, Verdict
from vimcert.report.tex import sympy_tex, tex_mathml, tex_typst, tex_width


def test_every_paper_equation_converts_to_both_formats() -> None:
    for eq in paper_equations():
        for row in eq.rows:
            for part in row:
                if part:
                    assert tex_typst(part), (eq.number, part)
                    assert tex_mathml(part).startswith("<math"), (eq.number, part)


def test_coefficients_print_as_one_fraction_with_a_real_minus() -> None:
    alpha = sp.Symbol("alpha")
    K = sp.MatrixSymbol("K", 2, 2)
    tex = sympy_tex((sp.Rational(1, 2) - alpha / 2) * K)
    assert tex == r"\frac{1 - \alpha}{2} K"
    assert "&#x02212;" in tex_mathml(tex)  # U+2212, not a hyphen
    assert sympy_tex(sp.ZeroMatrix(1, 1)) == "0"
    A = sp.MatrixSymbol("A", 2, 2)
    assert sympy_tex(sp.Inverse(A.T)) == r"\left(A^{T}\right)^{-1}"


def test_evidence_expressions_are_typeset_not_python() -> None:
    parts = evidence_parts("dynamics used as x2dot = -H**(-1)*(D*x2 + K*x1); done")
    tex = [p.tex for p in parts if isinstance(p, Tex)]
    assert tex == [r"\dot{x}_{2} = -H^{-1} \left(D x_{2} + K x_{1}\right)"]
    assert expression_tex("x2*d.T") == "x_{2} d^{T}"
    assert expression_tex("not python (") is None


@settings(max_examples=30, deadline=None)
@given(st.fractions(min_value=-50, max_value=50, max_denominator=20))
def test_value_tex_round_trips_rationals(q) -> None:
    tex = value_tex(str(q))
    if q.denominator == 1:
        assert tex == str(q.numerator)
    else:
        assert f"{{{abs(q.numerator)}}}{{{q.denominator}}}" in tex.replace(r"\frac", "")


def test_wider_latex_is_wider() -> None:
    assert tex_width(r"x_1^T K x_1") < tex_width(r"x_1^T K x_1 + x_2^T K x_2")


def test_an_unknown_verdict_is_shown_gracefully() -> None:
    # The badge carries the kernel's word, as `vimcert derive` prints it.
    assert Verdict("inconsistent").label == "inconsistent"
    assert Verdict("inconsistent").tone == "bad"
    assert Verdict("some-new-word").tone == "neutral"
    assert Verdict("some-new-word").label == "some-new-word"


def _key(coefficient) -> str:
    """The key identity with a chosen coefficient, decided by the kernel."""
    P = Derivation("key-variant")
    alpha = P.scalar("alpha", gt=0, lt=1)
    x1, x2 = P.vector("x1"), P.vector("x2")
    K = P.matrix("K", pd=True)
    T = P.theorem("t")
    T.start("a", (alpha - 1) / 2 * (x1.T * K * x1 + x2.T * K * x2) - (alpha - 1) * x2.T * K * x1)
    T.step("b", "=", coefficient(alpha) * (x1 - x2).T * K * (x1 - x2))
    return audit(P).step("b").verdict


def test_key_identity_true_and_false_variants() -> None:
    assert _key(lambda a: (a - 1) / 2) == "verified"
    assert _key(lambda a: (1 - a) / 2) == "refuted"


def test_key_sign_needs_the_right_certificate() -> None:
    P = Derivation("key-sign-variant")
    alpha = P.scalar("alpha", gt=0, lt=1)
    x1, x2 = P.vector("x1"), P.vector("x2")
    K = P.matrix("K", pd=True)
    T = P.theorem("t")
    T.start("a", (alpha - 1) / 2 * (x1 - x2).T * K * (x1 - x2))
    T.step("le", "<=", sp.ZeroMatrix(1, 1), hint=certificate(square((1 - alpha) / 2, x1 - x2, K)))
    T.start("c", (1 - alpha) / 2 * (x1 - x2).T * K * (x1 - x2))
    T.step("ge", "<=", sp.ZeroMatrix(1, 1))
    result = audit(P)
    assert result.step("le").verdict == "verified"
    assert result.step("ge").verdict == "refuted"


def test_the_kernels_inverse_note_is_typeset() -> None:
    text = "x; (1/2)*A + D^-1 removed by the substitution d = ((1/2)*A + D) w_d (bijective since (1/2)*A + D > 0); y"
    tex = [p.tex for p in evidence_parts(text) if isinstance(p, Tex)]
    assert tex[0] == r"\left(\frac{A}{2} + D\right)^{-1}"
    assert tex[1] == r"d = \left(\frac{A}{2} + D\right) w_{d}"
    single = evidence_parts("A^-1 removed by the substitution d = (A) w_d (bijective since A > 0)")
    assert [p.tex for p in single if isinstance(p, Tex)][:2] == ["A^{-1}", "d = A w_{d}"]
