"""Regression tests for the kernel's soundness holes (issue 9), true and false side by side.

Every false case below was verified (or crashed) before its fix; each sits next to a true
variant of the same shape, which must stay verified.
"""

from __future__ import annotations

import itertools
from fractions import Fraction

import pytest
import sympy as sp

from vimcert.proof import Derivation, audit, pd
from vimcert.proof.scope import Scope
from vimcert.proof.verdicts import decide


def _gram_det(vs: list[sp.MatrixSymbol]) -> sp.MatrixExpr:
    """det of the Gram matrix of ``vs``, written with powers ((x^T y)^2) as SymPy folds them."""
    g = sp.Matrix(len(vs), len(vs), lambda i, j: sp.Symbol(f"g{min(i, j)}{max(i, j)}"))
    poly = sp.Poly(sp.expand(g.det()), *sorted(g.free_symbols, key=str))
    terms = []
    for monom, coeff in poly.terms():
        factors = []
        for gen, k in zip(poly.gens, monom):
            if k:
                i, j = int(gen.name[1]), int(gen.name[2])
                word = vs[i].T * vs[j]
                factors.append(word**k if k > 1 else word)
        terms.append(sp.MatMul(coeff, *factors))
    return sp.MatAdd(*terms)


# -- root cause 1: matrix powers count in the dimension ---------------------------------


def test_commutator_squared_scalar_at_n2_is_not_verified() -> None:
    """[A, B]^2 is a multiple of I at n = 2 (Cayley-Hamilton, trace 0), not at n = 3."""
    P = Derivation("rc1-commutator")
    x, y, u, v = P.vectors("x y u v")
    A, B = P.matrix("A"), P.matrix("B")
    C = A * B - B * A
    T = P.theorem("t")
    false_lhs, false_rhs = (x.T * C * C * y) * (u.T * v), (x.T * y) * (u.T * C * C * v)
    verdict, evidence, ce = decide(Scope(T), false_lhs, "=", false_rhs, seed="rc1")
    assert verdict == "refuted", evidence
    assert ce is not None and ce.n >= 3
    # the true variant: the square written out
    true_rhs = x.T * (A * B * A * B - A * B * B * A - B * A * A * B + B * A * B * A) * y
    verdict, evidence, _ = decide(Scope(T), x.T * C**2 * y, "=", true_rhs, seed="rc1")
    assert verdict == "verified", evidence
    assert "n = 5" in evidence


def test_gram_determinant_of_four_vectors_is_not_an_identity() -> None:
    """det Gram(x1..x4) = 0 holds for n <= 3 only; the power-folded terms need n = 4."""
    P = Derivation("rc1-gram")
    vs = P.vectors("x1 x2 x3 x4")
    T = P.theorem("t")
    zero = sp.ZeroMatrix(1, 1)
    out = Scope(T).difference(_gram_det(vs), zero)
    assert out.zero is False and out.dim == 4
    verdict, evidence, ce = decide(Scope(T), _gram_det(vs), "=", zero, seed="gram")
    assert verdict == "refuted", evidence
    assert ce is not None and ce.n == 4
    # true variant: three vectors' Gram determinant, expanded, equals itself rearranged
    three = vs[:3]
    expanded = _gram_det(three)
    by_hand = sp.MatAdd(
        *[
            sp.MatMul(
                sp.combinatorics.Permutation(list(p)).signature(),
                *[three[i].T * three[p[i]] for i in range(3)],
            )
            for p in itertools.permutations(range(3))
        ]
    )
    verdict, evidence, _ = decide(Scope(T), expanded, "=", by_hand, seed="gram3")
    assert verdict == "verified", evidence


def test_power_inside_le_step_and_psd_by_equality() -> None:
    """``<=`` closed by equality and ``psd_by`` equalities use the same sound dimension."""
    P = Derivation("rc1-le")
    x, y = P.vectors("x y")
    A, B = P.matrix("A"), P.matrix("B")
    C = A * B - B * A
    T = P.theorem("t")
    lhs = x.T * C * C * y
    assert decide(Scope(T), lhs, "<=", y.T * (C.T) ** 2 * x, seed="le")[0] == "verified"
    assert decide(Scope(T), lhs, "<=", x.T * (C.T) ** 2 * y, seed="le")[0] != "verified"
    # the matrix equalities behind psd_by and assumption matching
    S = P.matrix("S", symmetric=True)
    assert Scope(T).matrix_equal(S**2, S.T * S)
    assert not Scope(T).matrix_equal(C**2, C.T**2)


# -- root cause 4: fresh symbols cannot capture user symbols -----------------------------


@pytest.mark.parametrize("name", ["w_d", "u_", "v_"])
def test_user_vectors_named_like_old_fresh_symbols(name: str) -> None:
    P = Derivation("rc4")
    d = P.vector("d")
    z = P.vector(name)
    A = P.matrix("A", pd=True)
    T = P.theorem("t")
    # false: d^T A^-1 d = d^T z; removing A^-1 by d = A w_d made it true when z was w_d
    for rel in ("=", "<="):  # "<=" closed by equality had no random re-check at all
        verdict, evidence, _ = decide(Scope(T), d.T * A.I * d, rel, d.T * z, seed="rc4")
        assert verdict != "verified", evidence
    # true: the same shape with the real identity
    verdict, evidence, _ = decide(
        Scope(T), d.T * A.I * d + z.T * d, "=", d.T * z + d.T * A.I.T * d, seed="rc4"
    )
    assert verdict == "verified", evidence
    # matrix_equal probes u^T (X - Y) v with fresh u, v
    B = P.matrix("B")
    assert not Scope(T).matrix_equal(B + z * z.T, B.T + z * z.T)
    assert Scope(T).matrix_equal(B + z * z.T, z * z.T + B)


def test_reserved_prefix_is_rejected_in_declarations() -> None:
    from vimcert.errors import DerivationError

    P = Derivation("rc4-names")
    for bad in ("_u", "_w_x", "_v"):
        with pytest.raises(DerivationError):
            P.vector(bad)
    # an undeclared symbol smuggled into an assumption is rejected
    T = P.theorem("t")
    with pytest.raises(DerivationError):
        T.assume(pd(sp.MatrixSymbol("_u", sp.Symbol("n", integer=True, positive=True), 1)))


# -- root cause 2: strict "<" over closed scalar ranges ----------------------------------


@pytest.mark.parametrize(("bound", "expected"), [({"ge": 0}, False), ({"gt": 0}, True)])
def test_strict_step_with_closed_range(bound: dict[str, int], expected: bool) -> None:
    """``0 < h x^T x`` with ``x != 0``: true for ``h > 0``, false for ``h >= 0`` (h = 0)."""
    from vimcert.proof import certificate, square

    P = Derivation("rc2")
    h = P.scalar("h", **bound)
    x = P.vector("x", nonzero=True)
    T = P.theorem("t")
    zero = sp.ZeroMatrix(1, 1)
    cert = certificate(square(h, x))
    verdict, evidence, ce = decide(Scope(T), zero, "<", h * x.T * x, hint=cert, seed="rc2")
    assert (verdict == "verified") is expected, evidence
    if not expected:
        assert verdict == "refuted" and ce is not None and ce.values["h"] == "0"
        assert any(v != "0" for v in ce.values["x"])  # the nonzero declaration holds


def test_scalar_sign_closed_and_unbounded_ranges() -> None:
    from vimcert.proof.kernel.certificate import scalar_sign

    P = Derivation("rc2-signs")
    h = P.scalar("h", ge=0)
    b = P.scalar("b", ge=0, le=1)
    z = P.scalar("z")
    S = Scope(P.theorem("t"))
    assert scalar_sign(h, S) == "nonneg" and scalar_sign(h + 1, S) == "pos"
    assert scalar_sign(1 - b, S) == "nonneg" and scalar_sign(2 - b, S) == "pos"
    assert scalar_sign(b - 1, S) is None and scalar_sign(1 / h, S) is None
    assert scalar_sign(z**2, S) == "nonneg" and scalar_sign(z, S) is None
    assert scalar_sign(z**2 + 1, S) == "pos"


# -- root cause 5: counterexamples satisfy every declaration; inconsistent dynamics ------


def _frac(rows: object) -> list[list[Fraction]]:
    rows = rows if isinstance(rows[0], list) else [[x] for x in rows]  # type: ignore[index]
    return [[Fraction(x) for x in r] for r in rows]  # type: ignore[union-attr]


def test_pd_assumption_means_symmetric() -> None:
    """pd(M) says M is symmetric PD: a non-symmetric M with PD symmetric part is no witness."""
    P = Derivation("rc5-pd")
    x, y = P.vectors("x y")
    M = P.matrix("M")
    T = P.theorem("t")
    T.assume(pd(M))
    verdict, evidence, ce = decide(Scope(T), x.T * M * y, "=", y.T * M * x, seed="rc5")
    assert verdict != "refuted", (evidence, ce)  # true under the assumption
    # the false variant of the same shape is still refuted, with a symmetric PD M
    verdict, evidence, ce = decide(Scope(T), x.T * M * y, "=", 2 * y.T * M * x, seed="rc5")
    assert verdict == "refuted" and ce is not None, evidence
    m = _frac(ce.values["M"])
    assert all(m[i][j] == m[j][i] for i in range(ce.n) for j in range(ce.n))


def test_solved_values_keep_their_declarations() -> None:
    """A counterexample never gives a declared-symmetric derivative a non-symmetric value."""
    P = Derivation("rc5-deriv")
    x, d = P.vectors("x d")
    P.matrix("K", symmetric=True, derivative="Kdot")
    Kdot = P["Kdot"]
    T = P.theorem("t")
    T.dynamics(Kdot, x * d.T)
    verdict, evidence, ce = decide(Scope(T), x.T * Kdot * x, "<=", sp.ZeroMatrix(1, 1), seed="k")
    assert verdict == "refuted" and ce is not None, evidence
    k = _frac(ce.values["Kdot"])
    assert all(k[i][j] == k[j][i] for i in range(ce.n) for j in range(ce.n))
    # the symmetry question itself: the dynamics contradict the declaration
    u, v = P.vectors("u v")
    verdict, evidence, w = decide(Scope(T), u.T * Kdot * v, "=", u.T * Kdot.T * v, seed="k")
    assert verdict == "inconsistent" and w is not None, evidence
    assert "Kdot = Kdot^T" in evidence
    k = _frac(w.values["Kdot"])
    assert any(k[i][j] != k[j][i] for i in range(w.n) for j in range(w.n))
    # true variant: a symmetric rule is consistent and the step verified
    P2 = Derivation("rc5-deriv-ok")
    x, d, u, v = P2.vectors("x d u v")
    P2.matrix("K", symmetric=True, derivative="Kdot")
    Kdot = P2["Kdot"]
    T2 = P2.theorem("t")
    T2.dynamics(Kdot, x * d.T + d * x.T)
    verdict, evidence, _ = decide(Scope(T2), u.T * Kdot * v, "=", u.T * Kdot.T * v, seed="k")
    assert verdict == "verified", evidence


def test_nonzero_declaration_survives_simplification() -> None:
    P = Derivation("rc5-nonzero")
    x = P.vector("x", nonzero=True)
    y = P.vector("y")
    T = P.theorem("t")
    verdict, _, ce = decide(Scope(T), x.T * y, "<=", sp.ZeroMatrix(1, 1), seed="nz")
    assert verdict == "refuted" and ce is not None
    assert any(Fraction(t) != 0 for t in ce.values["x"])


def test_duplicate_dynamics_rejected() -> None:
    from vimcert.errors import DerivationError

    P = Derivation("rc5-dup")
    x = P.vector("x", derivative="xdot")
    A, B = P.matrix("A"), P.matrix("B")
    T = P.theorem("t")
    T.dynamics(P["xdot"], A * x)
    T.start("s", P["xdot"].T * x)
    Scope(T)  # one equation: fine
    T.dynamics(P["xdot"], B * x)
    with pytest.raises(DerivationError, match="two dynamics equations determine xdot"):
        Scope(T)


# -- root cause 6: the order of dynamics declarations does not matter --------------------


@pytest.mark.parametrize("order", ["xdot first", "u first"])
def test_dynamics_declaration_order(order: str) -> None:
    P = Derivation("rc6")
    x = P.vector("x", derivative="xdot")
    u = P.vector("u")
    A, B = P.matrix("A", constant=True), P.matrix("B", constant=True)
    K = P.matrix("K", constant=True)
    xdot = P["xdot"]
    T = P.theorem("t")
    eqs = [(xdot, A * x + B * u), (u, -K * x)]
    for lhs, rhs in eqs if order == "xdot first" else eqs[::-1]:
        T.dynamics(lhs, rhs)
    T.start("V", T.ddt(x.T * x))
    closed = A - B * K
    T.step("true", "=", x.T * (closed + closed.T) * x)
    T.step("false", "=", 2 * x.T * A * x, ref="V")
    r = audit(P)
    assert r.step("true").verdict == "verified", r.step("true").evidence
    assert r.step("false").verdict == "refuted"
    ce = r.step("false").counterexample
    assert ce is not None
    # the printed values satisfy both equations exactly
    val = {k: sp.Matrix(_frac(v)) for k, v in ce.values.items()}
    assert val["u"] == -val["K"] * val["x"]
    assert val["xdot"] == val["A"] * val["x"] + val["B"] * val["u"]


# -- root cause 3: chain status does not depend on the order theorems are declared --------


@pytest.mark.parametrize("premise_ok", [True, False])
def test_premise_from_a_later_declared_theorem(premise_ok: bool) -> None:
    P = Derivation("rc3")
    x = P.vector("x")
    K = P.matrix("K", pd=True)
    first = P.theorem("first")  # declared first, but its step refers to the later one
    second = P.theorem("second")
    second.start("s0", x.T * K * x)
    second.step("s1", "=", x.T * K * x if premise_ok else 2 * x.T * K * x)
    first.start("f0", x.T * K * x)
    first.step("f1", "=", x.T * (K + K) * x / 2, ref="s1" if premise_ok else "f0", uses=("s1",))
    r = audit(P)
    assert r.step("s1").verdict == ("verified" if premise_ok else "refuted")
    assert r.step("f1").verdict == "verified"
    assert r.step("f1").chain == ("intact" if premise_ok else "broken")
    assert r.theorem("first").verdict == ("proven" if premise_ok else "not proven")


@pytest.mark.parametrize("same_hypotheses", [True, False])
def test_premise_from_a_theorem_with_other_hypotheses(same_hypotheses: bool) -> None:
    """A premise proven under assumptions this theorem lacks does not carry over."""
    P = Derivation("rc3-hyp")
    x = P.vector("x")
    M = P.matrix("M", symmetric=True)
    strong = P.theorem("strong")
    strong.assume(pd(M, "M > 0"))
    strong.start("a0", sp.ZeroMatrix(1, 1))
    from vimcert.proof import certificate, square

    strong.step("a1", "<=", x.T * M * x, hint=certificate(square(1, x, M)))
    weak = P.theorem("weak")
    if same_hypotheses:
        weak.assume(pd(M, "M > 0"))
    weak.start("b0", x.T * M * x)
    weak.step("b1", "=", x.T * M.T * x, ref="a1")
    r = audit(P)
    assert r.step("a1").verdict == "verified" and r.step("b1").verdict == "verified"
    assert r.step("b1").chain == ("intact" if same_hypotheses else "broken")


# -- root cause 7: bad certificates and contradictory assumptions ------------------------


def test_certificate_shapes_must_match() -> None:
    from vimcert.errors import DerivationError
    from vimcert.proof import square

    P = Derivation("rc7")
    x = P.vector("x")
    K = P.matrix("K", pd=True)
    square(1, x, K)  # fine
    with pytest.raises(DerivationError, match="w is n x 1 but the matrix"):
        square(1, x, sp.BlockMatrix([[K, K], [K, K]]))
    with pytest.raises(DerivationError, match="must be a vector"):
        square(1, K, K)


def test_certificate_shape_mismatch_is_exit_2(tmp_path) -> None:  # type: ignore[no-untyped-def]
    from vimcert.cli import main

    body = """
import sympy as sp
from vimcert.proof import Derivation, certificate, square
P = Derivation("bad")
x, y = P.vectors("x y")
K = P.matrix("K", pd=True)
T = P.theorem("t")
T.start("a", x.T * K * x)
T.step("b", "<=", 2 * x.T * K * x, hint=certificate(square(1, x, sp.BlockMatrix([[K, K], [K, K]]))))
"""
    p = tmp_path / "bad.py"
    p.write_text(body, encoding="utf-8")
    with pytest.raises(SystemExit) as stop:
        main(["derive", str(p), "--json"])
    assert stop.value.code == 2


@pytest.mark.parametrize("contradictory", [True, False])
def test_contradictory_matrix_assumptions(contradictory: bool) -> None:
    from vimcert.errors import DerivationError

    P = Derivation("rc7-contra")
    x = P.vector("x")
    K = P.matrix("K", symmetric=True)
    T = P.theorem("t")
    T.assume(pd(K), pd(-K) if contradictory else pd(2 * K))
    T.start("a", x.T * K * x)
    T.step("b", "=", 5 * x.T * K * x)  # false; provable from a contradiction only
    if contradictory:
        with pytest.raises(DerivationError, match="contradictory assumptions"):
            audit(P)
    else:
        r = audit(P)
        assert r.step("b").verdict == "refuted"
        assert r.theorem("t").consistency.startswith("assumptions consistent")


def test_unshown_consistency_is_stated() -> None:
    """Assumptions no instance was found for are reported as not shown consistent."""
    P = Derivation("rc7-hard")
    x = P.vector("x")
    K, L = P.matrix("K", symmetric=True), P.matrix("L", symmetric=True)
    T = P.theorem("t")
    # K > 0, L > 0 and -(K + L) >= 0 together are contradictory, but not pairwise-syntactic
    from vimcert.proof import psd

    T.assume(pd(K), pd(L), psd(-K - L))
    T.start("a", x.T * K * x)
    T.step("b", "=", x.T * K.T * x)
    r = audit(P)
    # vacuous: proven only from assumptions not shown consistent, which is not ok (exit 1)
    assert r.theorem("t").verdict == "proven from assumptions not shown consistent"
    assert r.theorem("t").consistency.startswith("assumptions not shown consistent")
    assert r.step("b").verdict == "verified" and not r.ok


# -- the trusted core stays closed -------------------------------------------------------


def test_kernel_imports_nothing_from_search_printing_or_io() -> None:
    import ast
    from pathlib import Path

    import vimcert.proof.kernel as kernel

    allowed = ("vimcert.proof.kernel", "vimcert.proof.facts", "vimcert.errors")
    for path in Path(kernel.__file__).parent.glob("*.py"):
        tree = ast.parse(path.read_text(encoding="utf-8"))
        for node in tree.body:  # module level only: TYPE_CHECKING imports are nested
            if (
                isinstance(node, ast.ImportFrom)
                and node.module
                and node.module.startswith("vimcert")
            ):
                assert node.module.startswith(allowed), (path.name, node.module)
            if isinstance(node, ast.Import):
                for alias in node.names:
                    assert not alias.name.startswith("vimcert"), (path.name, alias.name)
                    assert alias.name not in ("json", "pathlib", "rich", "click"), alias.name


def test_only_the_kernel_makes_a_verdict() -> None:
    import pickle

    from vimcert.proof import Verdict

    with pytest.raises(TypeError, match="proof kernel only"):
        Verdict("verified")
    r = audit(_young())
    v = r.step("young").verdict
    assert isinstance(v, Verdict) and v == "verified"
    assert pickle.loads(pickle.dumps(v)) == "verified"  # the report cache round-trips


def _young() -> Derivation:
    from vimcert.proof import certificate, square

    P = Derivation("young")
    x, y = P.vectors("x y")
    K = P.matrix("K", pd=True)
    T = P.theorem("young")
    T.start("lhs", 2 * x.T * K * y)
    T.step("young", "<=", x.T * K * x + y.T * K * y, hint=certificate(square(1, x - y, K)))
    return P


# -- root cause 8: completeness gaps closed, true and false side by side ------------------


def test_inverse_and_powers_of_pd_are_pd() -> None:
    from vimcert.proof import certificate, square

    P = Derivation("rc8-powers")
    x = P.vector("x", nonzero=True)
    K = P.matrix("K", pd=True)
    S = P.matrix("S", symmetric=True)
    G = P.matrix("G")
    T = P.theorem("t")
    zero = sp.ZeroMatrix(1, 1)
    for M, strict_ok in ((K.I, True), (K**-2, True), (K**3, True), (S**2, False)):
        cert = certificate(square(1, x, M))
        v, ev, _ = decide(Scope(T), zero, "<=", x.T * M * x, hint=cert, seed="p")
        assert v == "verified", (M, ev)
        v, ev, _ = decide(Scope(T), zero, "<", x.T * M * x, hint=cert, seed="p")
        assert (v == "verified") is strict_ok, (M, ev)
    for M in (G**2, S**3, S.I):  # not PSD in general: never verified
        v, ev, _ = decide(
            Scope(T), zero, "<=", x.T * M * x, hint=certificate(square(1, x, M)), seed="p"
        )
        assert v != "verified", (M, ev)


@pytest.mark.parametrize("schur_assumed", [True, False])
def test_schur_complement_certificate(schur_assumed: bool) -> None:
    from vimcert.proof import certificate, psd, square

    P = Derivation("rc8-schur")
    x, y = P.vectors("x y")
    A = P.matrix("A", pd=True)
    B = P.matrix("B")
    C = P.matrix("C", symmetric=True)
    T = P.theorem("t")
    if schur_assumed:
        T.assume(psd(C - B.T * A.I * B, "Schur complement >= 0"))
    z = sp.BlockMatrix([[x], [y]])
    M = sp.BlockMatrix([[A, B], [B.T, C]])
    cert = certificate(square(1, z, M))
    v, ev, ce = decide(Scope(T), sp.ZeroMatrix(1, 1), "<=", z.T * M * z, hint=cert, seed="s")
    if schur_assumed:
        assert v == "verified", ev
    else:
        assert v == "refuted" and ce is not None, ev


def test_time_derivative_of_powers_and_algebraic_substitution() -> None:
    P = Derivation("rc8-ddt")
    x = P.vector("x", derivative="xdot")
    K = P.matrix("K", symmetric=True, derivative="Kdot")
    Kdot, xdot = P["Kdot"], P["xdot"]
    T = P.theorem("t")
    V = x.T * K * K * x
    T.start("V", T.ddt(V))
    T.step("ok", "=", 2 * x.T * K * K * xdot + x.T * (Kdot * K + K * Kdot) * x)
    T.step("also", "=", 2 * x.T * K * K * xdot + 2 * x.T * Kdot * K * x, ref="V")  # K, Kdot sym.
    T.step("wrong", "=", x.T * K * K * xdot + 2 * x.T * Kdot * K * x, ref="V")
    r = audit(P)
    assert r.step("ok").verdict == "verified", r.step("ok").evidence
    assert r.step("also").verdict == "verified", r.step("also").evidence
    assert r.step("wrong").verdict == "refuted"
    # K**-2: d/dt (x^T L^-2 x) by the product rule on its inverse factors
    L = P.matrix("L", pd=True, derivative="Ldot")
    T2 = P.theorem("t2", constant=[L])
    T2.start("W", T2.ddt(x.T * L**-2 * x))
    T2.step("W1", "=", 2 * x.T * L**-2 * xdot)
    T2.step("W2", "=", 2 * xdot.T * L.I * L.I * x + x.T * xdot, ref="W")
    r = audit(P)
    assert r.step("W1").verdict == "verified", r.step("W1").evidence
    assert r.step("W2").verdict == "refuted"
