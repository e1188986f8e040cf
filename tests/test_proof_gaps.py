"""Gaps found on a held-out corpus (issue 23), each with its true and false variant.

- a theorem whose assumptions no exact instance satisfies (three PSD facts summing to a
  negative definite matrix) is not "proven": its proof may be vacuous (exit 1);
- a theorem without steps is not ok (verdict "no steps");
- a vector declared nonzero that the dynamics make zero at one instance (u = -K x at
  x = 0) is still satisfiable: no step is called inconsistent for it;
- the dimension n used as a scalar is one clear line, not SymPy's type error.
"""

from __future__ import annotations

from pathlib import Path

import pytest
from conftest import run_inproc

from vimcert.errors import DerivationError
from vimcert.proof import Derivation, audit, certificate, psd, square


def _three(contradictory: bool) -> Derivation:
    P = Derivation("three")
    x = P.vector("x")
    D = P.matrix("D", pd=True)
    A = P.matrix("A", symmetric=True)
    B = P.matrix("B", symmetric=True)
    T = P.theorem("t")
    if contradictory:  # A >= D > 0, B >= A, -B >= 0: no instance
        T.assume(psd(A - D), psd(B - A), psd(-B))
        hint = certificate(square(1, x, A - D), square(1, x, B - A), square(1, x, -B))
        claim = -x.T * D * x
    else:  # A >= D, B >= A: consistent (A = B = D)
        T.assume(psd(A - D), psd(B - A))
        hint = certificate(square(1, x, A - D), square(1, x, B - A))
        claim = x.T * B * x - x.T * D * x
    T.start("a", 0 * x.T * x)
    T.step("b", "<=", claim, hint=hint)
    return P


@pytest.mark.parametrize("contradictory", [True, False])
def test_assumptions_not_shown_consistent_are_not_proven(contradictory: bool) -> None:
    r = audit(_three(contradictory))
    assert r.step("b").verdict == "verified"  # the step follows from the assumptions
    t = r.theorem("t")
    if contradictory:
        assert t.verdict == "proven from assumptions not shown consistent"
        assert t.consistency.startswith("assumptions not shown consistent")
        assert not r.ok
    else:
        assert t.verdict == "proven" and r.ok


def test_a_theorem_without_steps_is_not_ok(
    tmp_path: Path, capsys: pytest.CaptureFixture[str]
) -> None:
    body = (
        "from vimcert.proof import Derivation\nP = Derivation('e')\nx = P.vector('x')\n"
        "T = P.theorem('t')\nT.start('a', x.T * x)\nT.step('b', '=', x.T * x)\n"
        "E = P.theorem('empty')\n"
    )
    f = tmp_path / "e.py"
    f.write_text(body)
    r = run_inproc(capsys, "derive", str(f), "--json")
    assert r.code == 1, r.stderr
    doc = r.json()
    verdicts = {t["id"]: t["verdict"] for t in doc["theorems"]}
    assert verdicts == {"t": "proven", "empty": "no steps"} and doc["ok"] is False
    f.write_text(body.replace("E = P.theorem('empty')\n", ""))  # the true variant
    assert run_inproc(capsys, "derive", str(f), "--json").code == 0


def _nonzero_input(claim_factor: int) -> Derivation:
    P = Derivation("unz")
    x = P.vector("x")
    u = P.vector("u", nonzero=True)
    K = P.matrix("K", pd=True, constant=True)
    T = P.theorem("t")
    T.dynamics(u, -K * x)
    T.start("a", u.T * u)
    T.step("b", "<=", claim_factor * u.T * u)
    return P


def test_a_satisfiable_nonzero_declaration_is_never_inconsistent() -> None:
    true = audit(_nonzero_input(2)).step("b")
    assert true.verdict in ("verified", "inconclusive"), true.evidence
    false = audit(_nonzero_input(0)).step("b")  # u^T u <= 0 with u != 0: false
    assert false.verdict != "verified"
    assert "inconsistent" not in (true.verdict, false.verdict)


def test_the_dimension_used_as_a_scalar_is_one_clear_line() -> None:
    from vimcert.proof import n

    P = Derivation("ns")
    x = P.vector("x")
    T = P.theorem("t")
    with pytest.raises(DerivationError, match="the dimension n is used as a scalar"):
        T.start("a", n * x.T * x)
    T.start("a", x.T * x)  # n as a size is fine
    T.step("b", "=", x.T * x)
    assert audit(P).ok


def _schur(strict_claim: bool) -> Derivation:
    import sympy as sp

    from vimcert.proof import n, pd

    P = Derivation("schur")
    x = P.vector("x", nonzero=True)
    A = P.matrix("A", symmetric=True)
    B = P.matrix("B")
    C = P.matrix("C", symmetric=True)
    E = P.matrix("E", symmetric=True)
    F = P.matrix("F")
    Z = sp.ZeroMatrix(n, n)
    T = P.theorem("t")
    T.assume(pd(sp.BlockMatrix([[A, B, F], [B.T, C, Z], [F.T, Z, E]])))
    # the false strict variant a < a needs C^-1 (it kept every draw outside before); the
    # true variant has no inverse (C is PD by the assumption, which the kernel does not
    # derive, so C^-1 would leave a true step inconclusive)
    side = x.T * B * C.I * B.T * x if strict_claim else x.T * B * B.T * x
    T.start("a", side)
    T.step("b", "<" if strict_claim else "<=", side)
    return P


@pytest.mark.parametrize("strict_claim", [True, False])
def test_a_schur_assumption_is_met_by_construction(strict_claim: bool) -> None:
    """Random draws (almost) never satisfy a three-block PD assumption: every batch was
    rejected, so the false strict step a < a stayed inconclusive. A draw shifted inside the
    assumption refutes it; the true variant a <= a is verified, the theorem consistent."""
    r = audit(_schur(strict_claim))
    step = r.step("b")
    assert step.verdict == ("refuted" if strict_claim else "verified"), step.evidence
    assert r.theorem("t").consistency.startswith("assumptions consistent")


def _completed_square(kind: str) -> Derivation:
    import sympy as sp

    P = Derivation("kd")
    x = P.vector("x")
    d = P.vector("d")
    K = P.matrix("K", pd=True)
    D = P.matrix("D", pd=True)
    M = K + D if kind == "sum" else K - D
    T = P.theorem("t")
    T.start("s", -x.T * M * x / 2 + x.T * d)
    T.step("e", "=", -(x - M.I * d).T * M * (x - M.I * d) / 2 + d.T * M.I * d / 2)
    T.step(
        "b", "<=", d.T * M.I * d / 2, hint=certificate(square(sp.Rational(1, 2), x - M.I * d, M))
    )
    return P


def test_the_inverse_of_a_sum_of_pd_matrices_is_eliminated() -> None:
    """(K + D)^-1 with K, D > 0: removed by d = (K + D) w like A^-1 (both steps were
    inconclusive); (K - D)^-1 is not invertible in general, and the bound is refuted."""
    r = audit(_completed_square("sum"))
    assert [r.step(s).verdict for s in ("e", "b")] == ["verified", "verified"]
    assert "removed by the substitution" in r.step("e").evidence
    r = audit(_completed_square("difference"))
    assert r.step("b").verdict == "refuted" and r.step("e").verdict != "verified"


@pytest.mark.parametrize("true", [True, False])
def test_the_time_derivative_of_an_inverse_square(true: bool) -> None:
    """d/dt x^T K^-2 x: after x = K^2 w the products must be distributed for K K^-1 to
    cancel (the step stayed inconclusive); the record replays with the independent checker.
    The false variant has K^-1 Kdot K^-1 where K^-1 Kdot K^-2 belongs."""
    from vimcert.proof.document import encode_derivation
    from vimcert.proof.replay import replay

    P = Derivation("kp")
    x = P.vector("x", derivative="xd")
    xd = P["xd"]
    K = P.matrix("K", pd=True, derivative="Kdot")
    Kdot = P["Kdot"]
    T = P.theorem("t")
    T.start("a", T.ddt(x.T * K**-2 * x))
    last = K**-2 if true else K.I
    T.step("b", "=", xd.T * K**-2 * x + x.T * K**-2 * xd - 2 * x.T * K.I * Kdot * last * x)
    r = audit(P)
    if not true:
        assert r.step("b").verdict == "refuted"
        return
    assert r.step("b").verdict == "verified", r.step("b").evidence
    out = replay(r.to_dict(), encode_derivation(P))
    assert [o.outcome for o in out] == ["replayed"], out
