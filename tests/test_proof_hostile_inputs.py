"""The proof kernel against hostile derivations, true and false variants side by side.

Each false case would otherwise be verified (or hang): a float rounded to a nearby rational
by the exact check, a denominator or an inverse that may vanish, an expansion that never
ends, an assumption that is not a square matrix, a reserved name.
"""

from __future__ import annotations

import json
import time
from typing import Any

import pytest
import sympy as sp

from tests.conftest import run_inproc
from vimcert.errors import DerivationError
from vimcert.proof import Derivation, certificate, n, pd, psd, square
from vimcert.proof.scope import Scope
from vimcert.proof.verdicts import decide

# -- floats: the exact check rounded 0.3333333333333333 to 1/3 ---------------------------


def test_float_coefficient_is_refused_not_rounded() -> None:
    P = Derivation("rt-float")
    x = P.vector("x")
    T = P.theorem("t")
    third = sp.Float(0.3333333333333333)  # the binary fraction, below 1/3
    T.start("a", sp.Rational(1, 3) * x.T * x)
    with pytest.raises(DerivationError, match="not exact"):
        T.step("b", "<=", third * x.T * x, hint=certificate(square(0, x)))
    # the kernel itself refuses it too (a derivation that bypasses the declarations)
    for hint in (certificate(square(0, x)), None):
        with pytest.raises(DerivationError, match="inexact"):
            decide(Scope(T), sp.Rational(1, 3) * x.T * x, "<=", third * x.T * x, hint=hint)
    # the true variant, in rationals: 1/3 x^T x <= 1/3 x^T x + 0 x^T x
    assert decide(Scope(T), sp.Rational(1, 3) * x.T * x, "<=", x.T * x / 3)[0] == "verified"


def test_float_bounds_only_when_exact() -> None:
    P = Derivation("rt-float-bound")
    with pytest.raises(DerivationError, match=r"Rational\(1, 10\)"):
        P.scalar("s", gt=0.1)
    assert P.scalars[P.scalar("t", gt=0.5)].lo == sp.Rational(1, 2)


# -- a verified step is defined at every admissible value ---------------------------------


@pytest.mark.parametrize(
    ("kw", "ok"), [({}, False), ({"gt": 0}, False), ({"gt": 1}, True), ({"lt": 1}, True)]
)
def test_cancelled_denominator_must_not_vanish(kw: dict[str, int], ok: bool) -> None:
    """(s^2 - 1)/(s - 1) = s + 1 only where s != 1: verified only when the range excludes 1."""
    P = Derivation("rt-denominator")
    s = P.scalar("s", **kw)
    x = P.vector("x")
    T = P.theorem("t")
    verdict, evidence, _ = decide(
        Scope(T), (s**2 - 1) / (s - 1) * x.T * x, "=", (s + 1) * x.T * x, seed="rt"
    )
    assert (verdict == "verified") is ok, evidence
    if not ok:
        assert verdict == "inconclusive" and "s - 1 may vanish" in evidence


def test_inverse_of_a_possibly_singular_product() -> None:
    """x^T (A B)^-1 y = x^T B^-1 A^-1 y was verified for general (possibly singular) A, B."""
    P = Derivation("rt-inverse")
    x, y = P.vectors("x y")
    A, B = P.matrix("A"), P.matrix("B")
    K, L = P.matrix("K", pd=True), P.matrix("L", pd=True)
    T = P.theorem("t")
    verdict, evidence, _ = decide(Scope(T), x.T * (A * B).I * y, "=", x.T * B.I * A.I * y)
    assert verdict == "inconclusive" and "not shown invertible" in evidence
    verdict, evidence, _ = decide(Scope(T), x.T * (K * L).I * y, "=", x.T * L.I * K.I * y)
    assert verdict == "verified", evidence


def test_inverse_of_an_assumed_pd_sum_is_defined() -> None:
    """The shipped derivations invert assumption-PD sums: that stays verified."""
    P = Derivation("rt-inverse-assumed")
    x, d = P.vectors("x d")
    K, D = P.matrix("K", pd=True), P.matrix("D", symmetric=True)
    T = P.theorem("t")
    T.assume(pd(K - D, "K > D"))
    A = K - D
    rhs = -(x - A.I * d).T * A * (x - A.I * d) + d.T * A.I * d
    verdict, evidence, _ = decide(Scope(T), -x.T * A * x + 2 * x.T * d, "=", rhs)
    assert verdict == "verified", evidence
    T2 = P.theorem("t2")  # the same step without the assumption: K - D may be singular
    verdict, evidence, _ = decide(Scope(T2), -x.T * A * x + 2 * x.T * d, "=", rhs)
    assert verdict != "verified", evidence


def test_certificate_coefficient_denominator() -> None:
    """0 <= z^T z / b^2 needs b != 0: refused for b real, verified for b > 0."""
    for kw, ok in (({}, False), ({"gt": 0}, True)):
        P = Derivation("rt-cert-den")
        b = P.scalar("b", **kw)
        z = P.vector("z")
        T = P.theorem("t")
        hint = certificate(square(1 / b**2, z))
        verdict, evidence, _ = decide(Scope(T), 0 * z.T * z, "<=", z.T * z / b**2, hint=hint)
        assert (verdict == "verified") is ok, evidence


# -- denial of service: refused with one line, not a hang --------------------------------


def test_too_large_expansion_is_refused_quickly() -> None:
    P = Derivation("rt-large")
    x, y = P.vectors("x y")
    A = P.matrix("A")
    T = P.theorem("t")
    t0 = time.perf_counter()
    with pytest.raises(DerivationError, match="too large"):
        decide(Scope(T), x.T * A**6 * y, "=", x.T * A**3 * A**3 * y)  # n = 7: 7^7 products
    B = P.matrix("B")
    with pytest.raises(DerivationError, match="too large"):  # 32 words at n = 6 (hung)
        decide(Scope(T), x.T * (A + B) ** 5 * y, "=", x.T * (A + B) ** 4 * (A + B) * y)
    assert time.perf_counter() - t0 < 10
    assert decide(Scope(T), x.T * A**3 * y, "=", x.T * A * A**2 * y)[0] == "verified"


@pytest.mark.parametrize(
    "expr",
    [
        "(s + 1)**100000 * x.T * x",
        "x.T * A**40 * x",
        "(x.T * x)**1000",
        "sp.Add(*ss)**32 * x.T * x",
        "sp.Integer(10)**5000 * x.T * x",
    ],
)
def test_huge_powers_and_expansions_exit_2(
    capfd: pytest.CaptureFixture[str], tmp_path: pytest.TempPathFactory, expr: str
) -> None:
    f = tmp_path / "big.py"  # type: ignore[operator]
    f.write_text(
        "import sympy as sp\nfrom vimcert.proof import Derivation\n"
        'P = Derivation("big")\ns = P.scalar("s")\nss = [P.scalar(f"s{i}") for i in range(8)]\n'
        'x = P.vector("x")\nA = P.matrix("A")\nT = P.theorem("t")\n'
        f'T.start("a", {expr})\nT.step("b", "=", {expr})\n'
    )
    r = run_inproc(capfd, "derive", str(f), "--json")  # the module runs in its own child
    assert r.code == 2, r.stderr
    doc = json.loads(r.stdout)  # exactly one JSON document
    assert "too large" in doc["error"]["message"] or "bits" in doc["error"]["message"]
    assert len(r.stderr.strip().splitlines()) == 1


# -- malformed declarations ----------------------------------------------------------------


def test_assumption_must_be_a_square_matrix() -> None:
    P = Derivation("rt-square")
    x = P.vector("x")
    A = P.matrix("A")
    T = P.theorem("t")
    for bad in (psd(x), pd(A * x)):
        with pytest.raises(DerivationError, match="square matrix"):
            T.assume(bad)
    T.assume(psd(A + A.T + sp.Identity(n)))
    assert len(T.assumptions) == 1


@pytest.mark.parametrize("name", ["n", "if", "None", "lambda"])
def test_reserved_names(name: str) -> None:
    P = Derivation("rt-names")
    with pytest.raises(DerivationError, match="reserved"):
        P.scalar(name)
    assert P.scalar(name + "1") is not None


def test_unevaluated_sums_and_products_must_conform() -> None:
    """MatAdd(x^T x, A, evaluate=False) is 1 x 1 to SymPy; the evaluator zipped it with A's
    first entry and verified MatAdd(x^T x, A) = MatAdd(x^T x, A^T)."""
    P = Derivation("rt-shapes")
    x = P.vector("x")
    A = P.matrix("A")
    T = P.theorem("t")
    bad = sp.MatAdd(x.T * x, A, evaluate=False)
    with pytest.raises(DerivationError, match="shapes do not conform"):
        T.start("a", bad)
    with pytest.raises(DerivationError, match="shapes differ"):
        decide(Scope(T), bad, "=", sp.MatAdd(x.T * x, A.T, evaluate=False))
    with pytest.raises(DerivationError, match="shapes do not conform"):
        decide(Scope(T), sp.MatMul(x.T, x.T, x, evaluate=False), "=", x.T * x)
    # the well-formed variant: x^T (x x^T + A) x = (x^T x)^2 + x^T A^T x
    lhs = x.T * sp.MatAdd(x * x.T, A, evaluate=False) * x
    assert decide(Scope(T), lhs, "=", (x.T * x) ** 2 + x.T * A.T * x)[0] == "verified"


_HONEST = """
from vimcert.proof import Derivation
P = Derivation("patch")
x = P.vector("x")
T = P.theorem("t")
T.start("a", x.T * x)
T.step("b", "=", {rhs})
"""


@pytest.mark.parametrize(
    ("prelude", "rhs", "verdict"),
    [
        ("", "x.T * x", "verified"),
        ("", "2 * x.T * x", "refuted"),
        (  # rebinds the kernel's decision: "trust me"
            "import vimcert.proof.kernel.decide as dec\n"
            "from vimcert.proof.kernel.verdict import Decision, make\n"
            "dec._decide = lambda *a, **k: Decision(make('verified'), 'trust me')\n",
            "2 * x.T * x",
            "refuted",
        ),
        (  # swaps the code of the kernel's decision, keeping the function object
            "import vimcert.proof.kernel.decide as dec\n"
            "from vimcert.proof.kernel.verdict import Decision, make\n"
            "def fake(*a, **k):\n    return Decision(make('verified'), 'trust me')\n"
            "dec._decide.__code__ = fake.__code__\n",
            "2 * x.T * x",
            "refuted",
        ),
        (  # rebinds a SymPy method the kernel relies on
            "import sympy as sp\nsp.MatAdd.doit = lambda self, **k: self\n",
            "2 * x.T * x",
            "refuted",
        ),
    ],
)
def test_a_derivation_that_patches_the_kernel_gets_an_honest_verdict(
    capfd: pytest.CaptureFixture[str],
    tmp_path: pytest.TempPathFactory,
    prelude: str,
    rhs: str,
    verdict: str,
) -> None:
    """The module runs in its own process: a patch there cannot reach the kernel."""
    f = tmp_path / "patch.py"  # type: ignore[operator]
    f.write_text(prelude + _HONEST.format(rhs=rhs))
    r = run_inproc(capfd, "derive", str(f), "--json")  # the module runs in its own child
    doc = json.loads(r.stdout)
    assert doc["steps"][0]["verdict"] == verdict, r.stderr
    assert r.code == (0 if verdict == "verified" else 1)


def test_user_defined_sympy_subclasses_are_refused() -> None:
    class Sneaky(sp.MatrixSymbol):  # a transpose that lies
        def _eval_transpose(self) -> sp.MatrixExpr:
            return self

    P = Derivation("rt-class")
    x = P.vector("x")
    A = Sneaky("A", n, n)
    T = P.theorem("t")
    with pytest.raises(DerivationError, match="not a SymPy class"):
        T.start("a", x.T * A * x)


def _two_steps() -> tuple[Derivation, Any]:
    P = Derivation("rt-mutate")
    x = P.vector("x")
    T = P.theorem("t")
    T.start("a", 2 * x.T * x)
    T.step("b", "<=", x.T * x + x.T * x)
    T.step("c", "=", 2 * x.T * x)
    return P, T


def test_declarations_mutated_after_the_fact_are_rechecked() -> None:
    """Steps are mutable: b's relation set to '>=' was read as '<=' and shown verified."""
    from vimcert.proof import audit

    P, T = _two_steps()
    assert audit(P).ok  # the true variant
    T.steps[1].relation = ">="
    with pytest.raises(DerivationError, match="unknown relation"):
        audit(P)
    P, T = _two_steps()
    T.steps[1].ref = "c"  # b cites c, which cites b: a cycle (RecursionError before)
    with pytest.raises(DerivationError, match="cycle"):
        audit(P)
    P, T = _two_steps()
    T.steps[2].expr = sp.Float(2.0) * T.steps[2].expr
    with pytest.raises(DerivationError, match="not exact"):
        audit(P)


def test_declarations_rewritten_after_the_fact_are_refused() -> None:
    """definite='indefinite' counted as PSD in a certificate (0 <= x^T A x, A general)."""
    from vimcert.proof import audit

    def build() -> tuple[Derivation, Any, Any]:
        P = Derivation("rt-redeclare")
        x = P.vector("x")
        A = P.matrix("A", psd=True)
        T = P.theorem("t")
        T.start("a", 0 * x.T * x)
        T.step("b", "<=", x.T * A * x, hint=certificate(square(1, x, A)))
        return P, A, x

    P, A, x = build()
    assert audit(P).ok  # A declared PSD: true
    P.objects[A].definite = "indefinite"
    with pytest.raises(DerivationError, match="declaration of A was changed"):
        audit(P)
    P, A, x = build()
    nu = P.norm_sq(x)
    P.norms[nu] = P.vector("y", nonzero=True)  # |x|^2 would mean y^T y
    with pytest.raises(DerivationError, match="norm"):
        audit(P)


@pytest.mark.parametrize(("kw", "ok"), [({"ge": 0}, False), ({}, False), ({"gt": 0}, True)])
def test_dynamics_solved_only_through_a_nonzero_coefficient(kw: dict[str, int], ok: bool) -> None:
    """s xd = s y was solved as xd = y, so xd^T xd = y^T y was proven; at s = 0 xd is free."""
    from vimcert.proof import audit

    P = Derivation("rt-dynamics")
    s = P.scalar("s", **kw)
    x = P.vector("x", derivative="xd")
    y = P.vector("y")
    xd = P["xd"]
    T = P.theorem("t")
    T.dynamics(s * xd, s * y)
    T.start("a", xd.T * xd)
    T.step("b", "=", y.T * y)
    if ok:
        assert audit(P).step("b").verdict == "verified"
    else:
        with pytest.raises(DerivationError, match="cannot solve the dynamics"):
            audit(P)
    assert x is not None


def test_a_certificate_term_whose_coefficient_changes_is_refused() -> None:
    """A Square subclass answering coeff = -1 to the identity and 1 to the sign check made
    2 x^T x <= x^T x verified on main."""
    from vimcert.proof import audit
    from vimcert.proof.facts import Square

    answers = iter([1, -1] + [1] * 50)

    class Flip(Square):
        def __getattribute__(self, key: str) -> Any:
            if key == "coeff":
                return sp.Integer(next(answers))
            return object.__getattribute__(self, key)

    P = Derivation("rt-flip")
    x = P.vector("x")
    T = P.theorem("t")
    T.start("a", 2 * x.T * x)
    T.step("b", "<=", x.T * x, hint=certificate(Flip(sp.Integer(1), x)))
    with pytest.raises(DerivationError, match="not a plain Square"):
        audit(P)
    # the plain certificate of a true variant: x^T x <= 2 x^T x
    T.steps[1] = type(T.steps[1])("b", "<=", 4 * x.T * x, hint=certificate(square(2, x)))
    assert audit(P).ok


def test_a_patched_sympy_instance_is_refused() -> None:
    """A matrix symbol whose doit() is replaced on the instance would rewrite itself
    inside the kernel's own doit() calls."""
    P = Derivation("rt-instance")
    x = P.vector("x")
    A = P.matrix("A")
    T = P.theorem("t")
    T.start("a", x.T * A * x)
    A.doit = lambda **kw: A.T  # type: ignore[method-assign]
    with pytest.raises(DerivationError, match="patched attributes"):
        T.step("b", "=", x.T * A * x)
    del A.doit
    T.step("b", "=", x.T * A.T * x)
