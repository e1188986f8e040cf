"""Inequality steps: certificates are checked, counterexamples are exact and valid."""

from __future__ import annotations

from fractions import Fraction
from typing import Any

import pytest
import sympy as sp

from vimcert.proof import Derivation, audit, certificate, load_derivation, pd, psd, square
from vimcert.proof.kernel.certificate import psd_of, scalar_sign
from vimcert.proof.results import Counterexample
from vimcert.proof.scope import Scope
from vimcert.proof.verdicts import decide


@pytest.fixture(scope="module")
def park_choi():  # type: ignore[no-untyped-def]
    return audit("park-choi-2020")


def _matrix(value: object) -> sp.Matrix:
    rows = value if isinstance(value[0], list) else [[x] for x in value]  # type: ignore[index]
    return sp.Matrix([[sp.Rational(x) for x in r] for r in rows])


def _at(expr: sp.Basic, ce: Counterexample, der: Derivation) -> sp.Matrix:
    """Evaluate with SymPy's own explicit matrices (independent of the kernel's evaluator)."""
    subs: dict[sp.Basic, sp.Basic] = {}
    for name, value in ce.values.items():
        sym = der[name]
        subs[sym] = _matrix(value) if isinstance(sym, sp.MatrixSymbol) else sp.Rational(value)
    for nu, v in der.norms.items():
        vec = subs[v]
        subs[nu] = (vec.T * vec)[0, 0]
    return sp.Matrix(
        expr.xreplace({k: v for k, v in subs.items() if not isinstance(v, sp.Matrix)})
        .subs({k: v for k, v in subs.items() if isinstance(v, sp.Matrix)})
        .doit()
    )


def _check_counterexample(step_id: str, result, strict_pd: bool = True) -> None:  # type: ignore[no-untyped-def]
    der, _ = load_derivation("park-choi-2020")
    theorem, step = next((t, s) for t in der.theorems for s in t.steps if s.id == step_id)
    ce = result.step(step_id).counterexample
    assert ce is not None
    lhs = _at(theorem.reference(step).expr, ce, der)[0, 0]
    rhs = _at(step.expr, ce, der)[0, 0]
    assert str(lhs) == ce.lhs and str(rhs) == ce.rhs
    assert lhs > rhs  # the claimed lhs <= rhs fails
    for a in theorem.assumptions:
        m = _at(a.expr, ce, der)
        m = (m + m.T) / 2
        assert m.is_positive_definite if a.strict else m.is_positive_semidefinite, a.text()
    for name in ("H", "K", "D"):
        if name in ce.values:
            assert _matrix(ce.values[name]).is_positive_definite
    if "alpha" in ce.values:
        assert 0 < Fraction(ce.values["alpha"]) < 1
    # the dynamics: H x2' = -(D x2 + K x1 - d) wherever the step used them
    if theorem.id == "theorem-2" and "x2dot" in ce.values:
        g = {k: _matrix(ce.values[k]) for k in ("H", "x2dot", "D", "x2", "K", "x1", "d")}
        assert g["H"] * g["x2dot"] == -(g["D"] * g["x2"] + g["K"] * g["x1"] - g["d"])


def test_eq18_as_printed_is_refuted_with_a_valid_exact_counterexample(park_choi) -> None:  # type: ignore[no-untyped-def]
    s = park_choi.step("eq18")
    assert s.verdict == "refuted" and s.chain == "broken"
    assert "coefficient" in s.evidence  # the paper's Young-inequality hint has the wrong sign
    _check_counterexample("eq18", park_choi)


def test_eq18_with_corrected_sign_is_verified_by_certificate() -> None:
    der, _ = load_derivation("park-choi-2020")
    t2 = der.theorems[0]
    x1, x2, d, K, D = (der[k] for k in ("x1", "x2", "d", "K", "D"))
    alpha, Kdot, Hdot = der["alpha"], der["Kdot"], der["Hdot"]
    lhs = next(s for s in t2.steps if s.id == "eq17").expr
    fixed = (
        alpha / 2 * x1.T * Kdot * x1
        + (1 - alpha) / 2 * x1.T * K * x1
        + (1 - alpha) / 2 * x2.T * K * x2
        + x2.T * (Hdot / 2 - D) * x2
        + x2.T * d
    )
    good = certificate(square((1 - alpha) / 2, x1 + x2, K))
    v, evidence, _ = decide(Scope(t2), lhs, "<=", fixed, hint=good, seed="t")
    assert v == "verified" and "certificate checked" in evidence
    wrong_vector = certificate(square((1 - alpha) / 2, x1 - x2, K))
    assert decide(Scope(t2), lhs, "<=", fixed, hint=wrong_vector, seed="t")[0] != "verified"
    # without a certificate the kernel does not verify a true inequality
    assert decide(Scope(t2), lhs, "<=", fixed, seed="t")[0] == "inconclusive"


def test_chain_after_eq18_is_broken_but_valid_steps_stay_valid(park_choi) -> None:  # type: ignore[no-untyped-def]
    for sid in ("eq19", "eq21", "eq22"):
        s = park_choi.step(sid)
        assert s.verdict == "verified" and s.chain == "broken", sid
    for sid in ("eq20", "eq20c", "eq15", "eq17"):
        assert park_choi.step(sid).chain == "intact", sid
    t2 = park_choi.theorem("theorem-2")
    assert t2.verdict == "not proven" and t2.first_broken_step == "eq18"


def test_eq33_is_refuted(park_choi) -> None:  # type: ignore[no-untyped-def]
    s = park_choi.step("eq33")
    assert s.verdict == "refuted"
    _check_counterexample("eq33", park_choi)
    assert park_choi.step("case1-exact").verdict == "verified"
    assert park_choi.theorem("case-1").first_broken_step == "eq33"


def test_eq32_follows_from_eq28_with_the_rule(park_choi) -> None:  # type: ignore[no-untyped-def]
    assert park_choi.step("eq32").verdict == "verified"
    assert park_choi.step("eq31").verdict == "verified"
    der, _ = load_derivation("park-choi-2020")
    t3 = next(t for t in der.theorems if t.id == "theorem-3")
    eq28 = next(s for s in t3.steps if s.id == "eq28").expr
    x1, x2 = der["x1"], der["x2"]
    K, Kdot, alpha = der["K"], der["Kdot"], der["alpha"]
    A1 = (1 - alpha) / 2 * K - alpha / 2 * Kdot
    without_D = -x1.T * A1 * x1 - x2.T * A1 * x2  # A2 = A1 is not what the rule gives
    assert decide(Scope(t3), eq28, "=", without_D, seed="t")[0] == "refuted"


def test_rule_asymmetry_detected(park_choi) -> None:  # type: ignore[no-untyped-def]
    """The rule (26) contradicts the declaration Kdot = Kdot^T: inconsistent, with a witness."""
    s = park_choi.step("eq31-sym")
    assert s.verdict == "inconsistent" and s.counterexample is None
    assert s.witness is not None and s.witness.n >= 2 and s.witness.broken == "Kdot = Kdot^T"
    kd = [[Fraction(x) for x in r] for r in s.witness.values["Kdot"]]
    assert kd[0][1] != kd[1][0]
    # the witness satisfies the rule (26) exactly: Kdot = 2/(alpha |x2|^2) x2 d^T + Hdot/alpha
    w = s.witness.values
    a = Fraction(w["alpha"])
    x2 = [Fraction(t) for t in w["x2"]]
    d = [Fraction(t) for t in w["d"]]
    hd = [[Fraction(t) for t in r] for r in w["Hdot"]]
    nu = sum(t * t for t in x2)
    assert hd[0][1] == hd[1][0]  # Hdot keeps its own declaration
    for i in range(len(x2)):
        for j in range(len(x2)):
            assert kd[i][j] == 2 / (a * nu) * x2[i] * d[j] + hd[i][j] / a


def test_symmetric_rule_is_symmetric() -> None:
    P = Derivation("sym-rule")
    alpha = P.scalar("alpha", gt=0, lt=1)
    x2, d, u, v = P.vectors("x2 d u v")
    P.matrix("K", pd=True, derivative="Kdot")
    Kdot = P["Kdot"]
    nu = P.norm_sq(x2)
    T = P.theorem("t")
    T.dynamics(Kdot, 1 / (alpha * nu) * (x2 * d.T + d * x2.T))
    T.start("a", u.T * Kdot * v)
    assert decide(Scope(T), u.T * Kdot * v, "=", u.T * Kdot.T * v, seed="t")[0] == "verified"


def test_eq29_a1_not_guaranteed_by_rule(park_choi) -> None:  # type: ignore[no-untyped-def]
    assert park_choi.step("eq29").verdict == "refuted"


def test_corrected_chain_verified_end_to_end() -> None:
    r = audit("corrected-iss")
    assert r.ok and all(s.verdict == "verified" for s in r.steps)
    assert r.theorems[0].verdict == "proven"


def _wrong_gain() -> tuple[Any, Any, sp.Expr]:
    """corrected-iss's theorem, its ISS-bound step, and that bound with too small a gain."""
    der, _ = load_derivation("corrected-iss")
    T = der.theorems[0]
    step = next(s for s in T.steps if s.id == "iss-bound")
    c, d = der["c"], der["d"]
    x = sp.BlockMatrix([[der["e"]], [der["edot"]]])
    too_small = -(c / 2) * x.T * x + 1 / (2 * c) * d.T * d  # drops eps^2 from the gain
    return T, step, too_small


def test_corrected_bound_with_wrong_gain_fails_its_certificate() -> None:
    """The step's own certificate does not prove the bound with the wrong gain (the true
    variant, the shipped bound, is verified by :func:`test_corrected_chain_verified_end_to_end`)."""
    from vimcert.proof.kernel.certificate import check_certificate

    T, step, too_small = _wrong_gain()
    ok, why, _ = check_certificate(T.reference(step).expr, too_small, step.hint, False, Scope(T))
    assert not ok and "rejected" in why, why


@pytest.mark.slow  # the counterexample search runs to its budget before it gives up
def test_corrected_bound_with_wrong_gain_not_verified() -> None:
    T, step, too_small = _wrong_gain()
    v, evidence, _ = decide(
        Scope(T), T.reference(step).expr, "<=", too_small, hint=step.hint, seed="t"
    )
    assert v != "verified", evidence


def test_scalar_signs() -> None:
    P = Derivation("signs")
    a = P.scalar("a", gt=0, lt=1)
    e = P.scalar("e", gt=0)
    f = P.scalar("f")
    T = P.theorem("t")
    s = Scope(T)
    assert scalar_sign((1 - a) / 2, s) == "pos"
    assert scalar_sign((a - 1) / 2, s) is None
    assert scalar_sign(e / (1 + e**2), s) == "pos"
    assert scalar_sign(a - e, s) is None
    assert scalar_sign(f, s) is None
    assert scalar_sign(sp.Integer(0), s) == "nonneg"


def test_psd_rules() -> None:
    P = Derivation("psd")
    a = P.scalar("a", gt=0, lt=1)
    K = P.matrix("K", pd=True)
    S = P.matrix("S", symmetric=True)
    G = P.matrix("G")
    T = P.theorem("t")
    T.assume(psd(S - K, "S >= K"))
    s = Scope(T)
    assert psd_of((1 - a) * K, s)[0]
    assert not psd_of((a - 1) * K, s)[0]
    assert psd_of(S - K, s)[0]
    assert psd_of(-K + S, s)[0]  # matched exactly, not by its printed form
    assert not psd_of(S, s)[0]
    assert not psd_of(G, s)[0]


def test_strict_relation_needs_strict_certificate() -> None:
    P = Derivation("strict")
    x = P.vector("x", nonzero=True)
    y = P.vector("y")
    K = P.matrix("K", pd=True)
    T = P.theorem("t")
    T.start("z", sp.ZeroMatrix(1, 1))
    assert (
        decide(
            Scope(T),
            sp.ZeroMatrix(1, 1),
            "<",
            x.T * K * x,
            hint=certificate(square(1, x, K)),
            seed="t",
        )[0]
        == "verified"
    )
    v = decide(
        Scope(T), sp.ZeroMatrix(1, 1), "<", y.T * K * y, hint=certificate(square(1, y, K)), seed="t"
    )[0]
    assert v != "verified"


def test_contradictory_assumptions_rejected() -> None:
    from vimcert.errors import DerivationError

    P = Derivation("bad")
    alpha = P.scalar("alpha")
    T = P.theorem("t")
    T.assume(alpha > 0)
    with pytest.raises(DerivationError, match="contradictory"):
        T.assume(alpha < 0)
    with pytest.raises(DerivationError, match="contradictory"):
        P.scalar("beta", gt=1, lt=0)


def test_pd_assumption_used_for_inverse() -> None:
    P = Derivation("inv")
    x, d = P.vectors("x d")
    S = P.matrix("S", symmetric=True)
    T = P.theorem("t")
    T.assume(pd(S, "S > 0"))
    lhs = -x.T * S * x + x.T * d
    rhs = -x.T * S * x / 2 + d.T * S.I * d / 2
    hint = certificate(square(sp.Rational(1, 2), x - S.I * d, S))
    assert decide(Scope(T), lhs, "<=", rhs, hint=hint, seed="t")[0] == "verified"
