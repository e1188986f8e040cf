"""Differential fuzzing of the kernel on scalar rational functions: denominators and ranges.

Hypothesis builds claims ``lhs REL rhs`` whose coefficients are rational functions of two
scalars (one with a generated range, one unbounded), with denominators that vanish inside
the range, at its ends, or nowhere, and certificates that are right or mutated. The kernel
decides each claim; the oracle evaluates both sides with SymPy's explicit rational
matrices (independent of the kernel's evaluator and of its polynomial ring) at admissible
points (range ends, the roots of the denominators used, random rationals; PD matrices as
B B^T + I), at n = 1, 2, 3:

- ``verified``: at every admissible point both sides are defined and the relation holds;
- ``refuted``: the counterexample satisfies every declaration and violates the relation.

The default run is small (seconds); ``-m slow`` runs many more cases.
"""

from __future__ import annotations

import collections
import random
from fractions import Fraction
from typing import Any

import pytest
import sympy as sp
from hypothesis import HealthCheck, given, settings
from hypothesis import strategies as st

from vimcert.proof import Derivation, certificate, square
from vimcert.proof.scope import Scope
from vimcert.proof.verdicts import decide

N_SYM = sp.Symbol("n", integer=True, positive=True)
RANGES: list[dict[str, Any]] = [{"gt": 0}, {"ge": 0, "le": 1}, {"gt": 1}, {"lt": 0}, {}]
#: Points where the generated denominators vanish, and range ends.
SPECIAL = [Fraction(v) for v in (0, 1, -1, Fraction(1, 2), 2, -2)]
COUNTS: collections.Counter[str] = collections.Counter()


def _case(draw: Any) -> tuple[Any, ...]:
    P = Derivation("domain-fuzz")
    a = P.scalar("a", **draw(st.sampled_from(RANGES)))
    b = P.scalar("b")
    x = P.vector("x", nonzero=True)
    y = P.vector("y")
    K = P.matrix("K", pd=True)
    S = P.matrix("S", symmetric=True)
    atoms = [
        sp.Integer(1),
        sp.Rational(-1, 2),
        a,
        b,
        1 / a,
        1 / (a - 1),
        1 / (b**2 + 1),
        (a**2 - 1) / (a - 1),
        a / (1 + a),
        1 / (a - sp.Rational(1, 2)),
        (b - 1) / (b**2 + 1),
    ]

    def coeff() -> sp.Expr:
        c = draw(st.sampled_from(atoms))
        if draw(st.booleans()):
            c = (
                c * draw(st.sampled_from(atoms))
                if draw(st.booleans())
                else c + draw(st.sampled_from(atoms))
            )
        return c

    forms = [x.T * K * x, x.T * S * y, y.T * y, x.T * x, x.T * y]
    lhs = sp.MatAdd(
        *[coeff() * draw(st.sampled_from(forms)) for _ in range(draw(st.integers(1, 2)))]
    )
    relation = draw(st.sampled_from(["=", "<=", "<"]))
    hint = None
    if relation == "=":
        # an equivalent rewrite (cancelled coefficients, transposed forms), sometimes mutated
        rhs = sp.MatAdd(*[sp.MatMul(sp.cancel(c), *m) for c, m in _terms(lhs)])
        if draw(st.booleans()):
            rhs = rhs + draw(st.sampled_from(atoms)) * draw(st.sampled_from(forms))
    else:
        terms = []
        for _ in range(draw(st.integers(1, 2))):
            c = draw(st.sampled_from([sp.Integer(1), a, a**2, 1 / (1 + b**2), 1 / a, a - 1]))
            w = draw(st.sampled_from([x, y, x - y, c * y]))
            M = draw(st.sampled_from([None, K, S]))
            terms.append(square(c, w, M))
        gap = sp.MatAdd(
            *[
                t.coeff * t.w.T * (t.M if t.M is not None else sp.Identity(N_SYM)) * t.w
                for t in terms
            ]
        )
        rhs = lhs + gap
        if draw(st.booleans()):
            rhs = rhs - draw(st.sampled_from(atoms)) * draw(st.sampled_from(forms))
        hint = certificate(*terms) if draw(st.integers(0, 3)) else None
    return P, lhs, relation, rhs, hint


def _terms(expr: sp.Basic) -> list[tuple[sp.Expr, list[sp.Basic]]]:
    out = []
    for t in expr.args if isinstance(expr, sp.MatAdd) else [expr]:
        scal = (
            [f for f in t.args if not getattr(f, "is_Matrix", False)]
            if isinstance(t, sp.MatMul)
            else []
        )
        mats = (
            [f for f in t.args if getattr(f, "is_Matrix", False)]
            if isinstance(t, sp.MatMul)
            else [t]
        )
        out.append((sp.Mul(*scal), mats))
    return out


def _points(P: Derivation, T: Any, rng: random.Random, dim: int) -> list[dict[Any, Any]]:
    """Admissible points: each scalar at its special values in range, or random."""
    out = []
    for k in range(12):
        env: dict[Any, Any] = {}
        for s in P.scalars:
            r = T.range(s)
            pool = [v for v in SPECIAL if _in(v, r)] or [Fraction(rng.randint(-9, 9), 4)]
            v = (
                rng.choice(pool)
                if k % 2 == 0
                else Fraction(rng.randint(-20, 20), rng.randint(1, 7))
            )
            if not _in(v, r):
                v = rng.choice(pool) if any(_in(p, r) for p in pool) else None
            if v is None:
                break
            env[s] = sp.Rational(v.numerator, v.denominator)
        else:
            for m, info in P.objects.items():
                r, c = int(m.shape[0].subs(N_SYM, dim)), int(m.shape[1].subs(N_SYM, dim))
                B = sp.Matrix(r, c, lambda i, j: sp.Rational(rng.randint(-5, 5), rng.randint(1, 3)))
                if info.definite == "pd":
                    B = B * B.T + sp.eye(r)
                elif info.symmetric:
                    B = (B + B.T) / 2
                elif info.nonzero and all(e == 0 for e in B):
                    B[0, 0] = 1
                env[m] = sp.ImmutableMatrix(B)
            out.append(env)
    return out


def _in(v: Fraction, r: Any) -> bool:
    if r.lo is not None and (v < r.lo or (v == r.lo and not r.lo_closed)):
        return False
    return not (r.hi is not None and (v > r.hi or (v == r.hi and not r.hi_closed)))


def _value(expr: sp.Basic, env: dict[Any, Any], dim: int) -> sp.Expr | None:
    """A side explicitly (SymPy dense rationals) at ``n = dim``; None where undefined."""
    at = {N_SYM: dim}
    e = expr.xreplace(at).xreplace({k.xreplace(at): v for k, v in env.items()})
    v = sp.ImmutableMatrix(e.doit())[0, 0]
    return v if v.is_Rational else None


def _holds(rel: str, left: sp.Expr, right: sp.Expr) -> bool:
    return bool({"=": left == right, "<=": left <= right, "<": left < right}[rel])


def _check(case: tuple[Any, ...], seed: int) -> None:
    P, lhs, rel, rhs, hint = case
    T = P.theorem("t")
    verdict, evidence, ce = decide(Scope(T), lhs, rel, rhs, hint=hint, seed="dfuzz")
    COUNTS[str(verdict)] += 1
    if verdict == "verified":
        rng = random.Random(seed)
        for dim in (1, 2, 3):
            for env in _points(P, T, rng, dim):
                left, right = _value(lhs, env, dim), _value(rhs, env, dim)
                assert left is not None and right is not None, (
                    f"verified but undefined at {env}: {lhs} {rel} {rhs} ({evidence})"
                )
                assert _holds(rel, left, right), (
                    f"verified but false at {env}: {left} {rel} {right}"
                )
    elif verdict == "refuted":
        assert ce is not None
        env: dict[Any, Any] = {}
        for s, r in ((s, T.range(s)) for s in P.scalars):
            if s.name in ce.values:
                q = Fraction(ce.values[s.name])
                assert _in(q, r), f"counterexample breaks the range of {s}: {ce.text()}"
                env[s] = sp.Rational(q.numerator, q.denominator)
        for m, info in P.objects.items():
            if m.name not in ce.values:
                continue
            raw = ce.values[m.name]
            rows = (
                [[sp.Rational(v)] for v in raw]
                if info.kind == "vector"
                else [[sp.Rational(v) for v in r] for r in raw]
            )
            M = sp.ImmutableMatrix(rows)
            if info.definite == "pd":
                assert M.is_symmetric() and M.is_positive_definite, ce.text()
            elif info.symmetric:
                assert M.is_symmetric(), ce.text()
            if info.nonzero:
                assert any(v != 0 for v in M), ce.text()
            env[m] = M
        left, right = _value(lhs, env, ce.n), _value(rhs, env, ce.n)
        assert left is not None and right is not None, ce.text()
        assert not _holds(rel, left, right), f"counterexample does not violate: {ce.text()}"


@st.composite
def cases(draw: Any) -> tuple[tuple[Any, ...], int]:
    return _case(draw), draw(st.integers(0, 2**31))


@settings(
    max_examples=12,
    deadline=None,
    derandomize=True,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)
@given(cases())
def test_kernel_domain_fuzz(case: Any) -> None:
    _check(*case)


@pytest.mark.slow
@settings(
    max_examples=400,
    deadline=None,
    suppress_health_check=[HealthCheck.too_slow, HealthCheck.data_too_large],
)
@given(cases())
def test_kernel_domain_fuzz_many(case: Any) -> None:
    _check(*case)
    print(dict(COUNTS))
