"""Differential fuzzing of the proof kernel against explicit exact evaluation.

Hypothesis generates steps over vectors, general / symmetric / PD matrices, transposes,
products, powers, inverses of PD matrices and scalar coefficients with open, closed,
half-open and unbounded ranges, with both relations (``=``, ``<=``, ``<``; inequalities
with and without a certificate). The kernel decides each step; the oracle evaluates both
sides with SymPy's explicit rational matrices (independent of the kernel's evaluator) at
every n from 1 to max(4, claimed bound + 1), at points that satisfy every declaration,
scalar endpoints included:

- a ``verified`` step that the oracle refutes fails the test;
- a counterexample that breaks a declaration, or does not violate the step, fails it.

The default run is sized to about a minute; ``-m slow`` runs many more cases. Counts of
each verdict are printed (``-s``) for the record.
"""

from __future__ import annotations

import collections
import random
from typing import Any

import pytest
import sympy as sp
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from vimcert.proof import Derivation, audit, certificate, square

N_SYM = sp.Symbol("n", integer=True, positive=True)
RANGES: list[dict[str, Any]] = [
    {"gt": 0},
    {"ge": 0},
    {"gt": 0, "lt": 1},
    {"ge": 0, "le": 1},
    {"gt": 0, "le": 1},
    {"ge": 0, "lt": 1},
    {"lt": 0},
    {},
]
COUNTS: collections.Counter[str] = collections.Counter()


def _build(draw: Any) -> tuple[Derivation, str, sp.Basic, sp.Basic, Any]:
    rng_kw = draw(st.sampled_from(RANGES))
    P = Derivation("fuzz")
    a = P.scalar("a", **rng_kw)
    x = P.vector("x", nonzero=draw(st.booleans()))
    y = P.vector("y")
    G = P.matrix("G")
    S = P.matrix("S", symmetric=True)
    Q = P.matrix("Q", pd=True)
    letters = [G, G.T, S, Q, Q.I, S.T]
    powers = [G**2, S**2, Q**2, Q.I * S, G.T**2]
    coeffs = [
        sp.Integer(1),
        sp.Integer(2),
        sp.Rational(-1, 2),
        a,
        a - sp.Rational(1, 2),
        a**2,
        1 - a,
    ]
    vecs = [x, y]

    def word() -> sp.Basic:
        u, v = draw(st.sampled_from(vecs)), draw(st.sampled_from(vecs))
        # at most three matrix factors per word (a power counts its factors), so the exact
        # checks stay at n <= 4 and a case costs milliseconds
        if draw(st.integers(0, 4)) == 0:
            mats = [draw(st.sampled_from(powers))]
        else:
            mats = draw(st.lists(st.sampled_from(letters), min_size=0, max_size=2))
        return draw(st.sampled_from(coeffs)) * sp.MatMul(u.T, *mats, v)

    def form() -> sp.Basic:
        return sp.MatAdd(*[word() for _ in range(draw(st.integers(1, 2)))])

    lhs = form()
    relation = draw(st.sampled_from(["=", "=", "<=", "<"]))
    hint = None
    kind = draw(st.sampled_from(["transpose", "mutate", "other", "square"]))
    if kind == "transpose":  # lhs rewritten term by term as its transpose (true), maybe perturbed
        rhs = sp.MatAdd(*[t.T for t in sp.MatAdd.make_args(lhs)])
        if draw(st.booleans()):
            rhs = rhs + word()
    elif kind == "mutate":  # S^T -> S (true), G^T -> G (false), Q^-1 -> Q (false)
        swap = draw(st.sampled_from([{S.T: S}, {G.T: G}, {Q.I: Q}, {G: G.T}]))
        rhs = lhs.xreplace(swap)
    elif kind == "other":
        rhs = form()
    else:  # rhs = lhs + c w^T M w, with a certificate that may or may not be valid
        c = draw(st.sampled_from(coeffs))
        w = draw(st.sampled_from([x, x - y, y]))
        M = draw(st.sampled_from([Q, S, sp.Identity(N_SYM), Q.I, S**2]))
        rhs = lhs + c * w.T * M * w
        hint = certificate(square(c, w, M))
        if relation == "=":
            relation = "<="
    if relation == "=":
        hint = None
    return P, relation, lhs, rhs, hint


# -- the independent oracle ---------------------------------------------------------------------


def _rand_matrix(rnd: random.Random, k: int, kind: str) -> sp.Matrix:
    if kind == "pd":
        B = sp.Matrix(k, k, lambda i, j: sp.Rational(rnd.randint(-3, 3), 2))
        return B * B.T + sp.Rational(rnd.randint(1, 4), 4) * sp.eye(k)
    M = sp.Matrix(k, k, lambda i, j: sp.Rational(rnd.randint(-4, 4), 2))
    return (M + M.T) / 2 if kind == "sym" else M


def _scalar_points(rng: dict[str, Any]) -> list[sp.Rational]:
    lo = rng.get("gt", rng.get("ge"))
    hi = rng.get("lt", rng.get("le"))
    pts = [sp.Rational(k, 4) for k in range(-8, 9)]
    ok = []
    for p in pts:
        if lo is not None and (p < lo or (p == lo and "gt" in rng)):
            continue
        if hi is not None and (p > hi or (p == hi and "lt" in rng)):
            continue
        ok.append(p)
    return ok


def _value(expr: sp.Basic, env: dict[sp.Basic, Any], k: int) -> sp.Rational:
    sized = expr.xreplace({N_SYM: k})
    sub = {
        sp.MatrixSymbol(s.name, *[sp.sympify(d).subs(N_SYM, k) for d in s.shape]): v
        for s, v in env.items()
        if isinstance(s, sp.MatrixSymbol)
    }
    sub.update({s: v for s, v in env.items() if not isinstance(s, sp.MatrixSymbol)})
    out = sp.Matrix(sized.xreplace(sub).doit())
    return sp.nsimplify(out[0, 0]) if not out[0, 0].is_Rational else out[0, 0]


def _oracle_violation(
    P: Derivation,
    rng_kw: dict[str, Any],
    relation: str,
    lhs: sp.Basic,
    rhs: sp.Basic,
    top: int,
    seed: int,
) -> tuple[int, dict[str, Any]] | None:
    """An explicit point (all declarations hold) where the claim fails, or None."""
    rnd = random.Random(seed)
    a, x, y, G, S, Q = (P[k] for k in ("a", "x", "y", "G", "S", "Q"))
    scal = _scalar_points(rng_kw)
    for k in range(1, top + 1):
        for _ in range(3):
            xv = sp.Matrix(k, 1, lambda i, j: sp.Rational(rnd.randint(-3, 3), 2))
            if P.objects[x].nonzero and all(t == 0 for t in xv):
                xv[0] = 1
            env = {
                a: rnd.choice(scal),
                x: xv,
                y: sp.Matrix(k, 1, lambda i, j: sp.Rational(rnd.randint(-3, 3), 2)),
                G: _rand_matrix(rnd, k, "gen"),
                S: _rand_matrix(rnd, k, "sym"),
                Q: _rand_matrix(rnd, k, "pd"),
            }
            d = _value(rhs, env, k) - _value(lhs, env, k)
            bad = d != 0 if relation == "=" else (d <= 0 if relation == "<" else d < 0)
            if bad:
                return k, env
    return None


def _check_counterexample(
    P: Derivation, rng_kw: dict[str, Any], relation: str, lhs: sp.Basic, rhs: sp.Basic, ce: Any
) -> None:
    k = ce.n
    env: dict[sp.Basic, Any] = {}
    for name, val in ce.values.items():
        s = P[name]
        if isinstance(s, sp.MatrixSymbol):
            rows = val if isinstance(val[0], list) else [[t] for t in val]
            env[s] = sp.Matrix([[sp.Rational(t) for t in r] for r in rows])
        else:
            env[s] = sp.Rational(val)
    for s, m in env.items():
        if not isinstance(s, sp.MatrixSymbol):
            assert env[s] in _scalar_points(rng_kw) or _in_range(env[s], rng_kw), (s, env[s])
            continue
        info = P.objects[s]
        if info.symmetric:
            assert m == m.T, f"{s} not symmetric in a counterexample"
        if info.definite == "pd":
            assert m.is_positive_definite, f"{s} not PD in a counterexample"
        if info.nonzero:
            assert any(t != 0 for t in m), f"{s} is zero in a counterexample"
    d = _value(rhs, env, k) - _value(lhs, env, k)
    assert (d != 0) if relation == "=" else (d <= 0 if relation == "<" else d < 0)


def _in_range(v: sp.Rational, rng: dict[str, Any]) -> bool:
    if "gt" in rng and not v > rng["gt"]:
        return False
    if "ge" in rng and not v >= rng["ge"]:
        return False
    if "lt" in rng and not v < rng["lt"]:
        return False
    return not ("le" in rng and not v <= rng["le"])


def _claimed_bound(record: dict[str, Any]) -> int:
    dims = [record.get("dimension", 0)]
    if "identity" in record:
        dims.append(record["identity"].get("dimension", 0))
    return max(int(x or 0) for x in dims)


@st.composite
def _cases(draw: Any) -> Any:
    return _build(draw), draw(st.integers(0, 2**31))


def _one(case: Any) -> None:
    (P, relation, lhs, rhs, hint), seed = case
    rng_kw = _range_of(P)
    T = P.theorem("t")
    T.start("lhs", lhs)
    T.step("rhs", relation, rhs, hint=hint)
    step = audit(P).step("rhs")
    COUNTS[f"{relation} {step.verdict}"] += 1
    if step.verdict == "verified":
        top = max(4, _claimed_bound(dict(step.record)) + 1)
        bad = _oracle_violation(P, rng_kw, relation, lhs, rhs, top, seed)
        assert bad is None, (
            f"verified but refuted at n = {bad[0]}: {lhs} {relation} {rhs}; {step.evidence}"
        )  # type: ignore[index]
    elif step.verdict == "refuted":
        assert step.counterexample is not None
        _check_counterexample(P, rng_kw, relation, lhs, rhs, step.counterexample)


def _range_of(P: Derivation) -> dict[str, Any]:
    r = P.scalars[P["a"]]
    out: dict[str, Any] = {}
    if r.lo is not None:
        out["ge" if r.lo_closed else "gt"] = sp.Rational(str(r.lo))
    if r.hi is not None:
        out["le" if r.hi_closed else "lt"] = sp.Rational(str(r.hi))
    return out


#: The default suite's slice: the same derandomised sequence's first 60 cases (~5 s);
#: the 750 of that sequence (~40 s) and 10000 random ones run with ``-m slow``.
_FAST = settings(
    max_examples=60,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)


@_FAST
@given(_cases())
def test_kernel_never_verifies_what_explicit_evaluation_refutes(case: Any) -> None:
    _one(case)


@pytest.mark.slow
@settings(_FAST, max_examples=750)
@given(_cases())
def test_kernel_never_verifies_what_explicit_evaluation_refutes_750(case: Any) -> None:
    _one(case)


@pytest.mark.slow
@settings(
    max_examples=10000,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)
@given(_cases())
def test_kernel_fuzz_many(case: Any) -> None:
    _one(case)


def teardown_module() -> None:
    print(
        "\nkernel fuzz verdict counts:", dict(sorted(COUNTS.items())), "total", sum(COUNTS.values())
    )
