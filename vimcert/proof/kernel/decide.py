"""The decision: a step's verdict from the exact checks, a chain's status, a theorem's verdict.

- ``=``: verified when the difference vanishes identically at the dimension the count
  gives (cross-checked at exact random instances of n = 2, 3); refuted by an exact
  counterexample; else inconclusive.
- ``<=``/``<``: verified only by a certificate the kernel checks, or for ``<=`` by exact
  equality; refuted by an exact counterexample; else inconclusive.
- inconsistent: the step needs dynamics that contradict a declaration at an exact
  witness, and no counterexample satisfies every declaration.
- chain: ``broken`` when the step or any premise is not verified or is broken (a premise
  from another theorem only counts when that theorem's hypotheses are among this one's).
- theorem: ``proven`` only when every step is verified with its chain intact.

Candidates come from a search outside the kernel; every one is re-checked here, exactly,
against every declaration, assumption and dynamics equation before a verdict is made.
"""

from __future__ import annotations

from collections.abc import Callable, Mapping, Sequence
from fractions import Fraction
from typing import TYPE_CHECKING, Any, Protocol

import sympy as sp
from sympy.matrices.expressions.matexpr import MatrixExpr

from vimcert.errors import DerivationError
from vimcert.proof.facts import SumOfSquares
from vimcert.proof.kernel.certificate import check_certificate
from vimcert.proof.kernel.domain import undefined_at
from vimcert.proof.kernel.evaluate import declaration_holds, fraction_value, satisfies
from vimcert.proof.kernel.verdict import Counterexample, Decision, Verdict, Witness, make

if TYPE_CHECKING:
    from vimcert.proof.kernel.declared import TheoremView
    from vimcert.proof.scope import Scope

__all__ = [
    "Candidate",
    "Search",
    "chain_status",
    "covers",
    "decide_step",
    "theorem_verdict",
    "undecidable",
]

#: Up to this dimension the symbolic expansion is tried before the counterexample search.
EXPAND_FIRST = 4

#: An instance (all values, exact), its dimension, and its printed form.
Candidate = tuple[dict[sp.Basic, Any], int, Counterexample]


class Search(Protocol):
    """What the kernel asks of the (untrusted) search."""

    def counterexample(
        self,
        lhs: MatrixExpr,
        rhs: MatrixExpr,
        violates: Callable[[Fraction], bool],
        seed: str,
        descent: int,
        dims: tuple[int, ...],
    ) -> tuple[Candidate | None, str]: ...

    def conflicts(
        self,
    ) -> list[tuple[sp.MatrixSymbol, frozenset[Any], dict[Any, Any], int, Witness]]: ...

    def instances(self, seed: str, dims: Sequence[int]) -> list[tuple[int, dict[Any, Any]]]: ...


def _dims(need: int) -> tuple[int, ...]:
    return tuple(sorted({1, 2, 3, min(max(need, 1), 8)}))


def _margin(lhs: MatrixExpr, rhs: MatrixExpr, inst: dict[Any, Any], dim: int) -> Fraction:
    return fraction_value(rhs, inst, dim)[0][0] - fraction_value(lhs, inst, dim)[0][0]


def _refutes(
    theorem: TheoremView,
    lhs: MatrixExpr,
    rhs: MatrixExpr,
    violates: Callable[[Fraction], bool],
    cand: Candidate | None,
) -> Counterexample | None:
    """The candidate's counterexample when it satisfies everything and violates the claim."""
    if cand is None:
        return None
    inst, dim, shown = cand
    try:
        ok = satisfies(theorem, inst, dim) and violates(_margin(lhs, rhs, inst, dim))
    except (KeyError, ZeroDivisionError):
        return None
    return shown if ok else None


def decide_step(
    scope: Scope,
    lhs: MatrixExpr,
    relation: str,
    rhs: MatrixExpr,
    search: Search,
    *,
    hint: SumOfSquares | None = None,
    seed: str = "",
) -> Decision:
    """Decide ``lhs RELATION rhs`` in a theorem's scope."""
    if relation not in ("=", "<=", "<"):  # anything else would be read as <=
        raise DerivationError(scope.derivation.name, f"unknown relation {relation!r}")
    d = _decide(scope, lhs, relation, rhs, search, hint, seed)
    if d.verdict == "verified":
        parts = [lhs, rhs]
        for t in hint.terms if hint is not None else ():
            parts += [t.coeff, t.w, *([t.M] if t.M is not None else [])]
            parts += [x for pair in t.psd_by for x in pair]
        for part in parts:
            where = undefined_at(part, scope)
            if where is not None:
                return Decision(
                    make("inconclusive"),
                    f"not defined for every admissible value: {where} ({d.evidence})",
                )
    if d.verdict != "inconclusive" or not scope.solved:
        return d
    used = lhs.free_symbols | rhs.free_symbols
    for var, subjects, inst, dim, w in search.conflicts():
        info = scope.derivation.objects[var]
        if not used & subjects or info.kind == "vector":
            # a vector's only declaration is nonzero: the dynamics making it zero at one
            # instance (u = -K x at x = 0) leave it satisfiable, so no inconsistency
            continue
        # re-checked here: everything else holds, the declaration of var does not
        if satisfies(scope.theorem, inst, dim, skip=var) and not declaration_holds(info, inst[var]):
            return Decision(
                make("inconsistent"),
                f"the dynamics {w.equation} contradict the declaration {w.broken}: exact "
                f"witness at n = {w.n}; no counterexample satisfies every declaration "
                f"({d.evidence})",
                {"kind": "inconsistent", "equation": w.equation, "broken": w.broken},
                witness=w,
            )
    return d


def _decide(
    scope: Scope,
    lhs: MatrixExpr,
    relation: str,
    rhs: MatrixExpr,
    search: Search,
    hint: SumOfSquares | None,
    seed: str,
) -> Decision:
    """The decision of ``lhs relation rhs`` in ``scope`` (the body of :func:`decide_step`).

    Long on purpose: a step's decision procedure (identity, certificate, counterexample,
    inconclusive), kept in one piece so that every way to "verified" is read together.
    """
    th = scope.theorem
    if relation == "=":

        def differs(m: Fraction) -> bool:
            return m != 0

        need = scope.bound([(sp.Integer(1), lhs), (sp.Integer(-1), rhs)])
        if need is not None and need > EXPAND_FIRST:
            # a large symbolic expansion: an exact counterexample, when there is one, is cheaper
            cand, _ = search.counterexample(lhs, rhs, differs, seed, 0, _dims(need))
            ce = _refutes(th, lhs, rhs, differs, cand)
            if ce is not None:
                return Decision(
                    make("refuted"),
                    "not an identity: exact counterexample, lhs != rhs (the exact check "
                    f"would need n = {need})",
                    counterexample=ce,
                )
        out = scope.difference(lhs, rhs)
        if out.zero:
            cross = _cross_check(search, lhs, rhs, seed)
            if cross is None:
                return Decision(
                    make("inconclusive"),
                    "kernel inconsistency (please report): the symbolic expansion vanishes but "
                    f"an exact instance does not ({out.evidence()})",
                )
            return Decision(
                make("verified"),
                "exact identity: " + out.evidence() + cross,
                {"kind": "identity", **out.record},
            )
        cand, tried = search.counterexample(lhs, rhs, differs, seed, 0, _dims(out.dim))
        ce = _refutes(th, lhs, rhs, differs, cand)
        why = "not an identity" if out.zero is False else "identity undecided"
        if ce is not None:
            return Decision(
                make("refuted"),
                f"{why}: exact counterexample, lhs != rhs ({out.evidence()})",
                counterexample=ce,
            )
        return Decision(make("inconclusive"), f"{why} ({out.evidence()}); {tried}")
    strict = relation == "<"
    reasons: list[str] = []
    if hint is not None:
        ok, ev, rec = check_certificate(lhs, rhs, hint, strict, scope)
        if ok:
            return Decision(make("verified"), ev, rec)
        reasons.append(ev)
    elif not strict:
        out = scope.difference(rhs, lhs)
        if out.zero:
            return Decision(
                make("verified"),
                "holds with equality: " + out.evidence(),
                {"kind": "equality", **out.record},
            )
        reasons.append("no certificate given")
    else:
        reasons.append("no certificate given")

    def violates(m: Fraction) -> bool:
        return m <= 0 if strict else m < 0

    cand, tried = search.counterexample(lhs, rhs, violates, seed, 40, (1, 2, 3))
    ce = _refutes(th, lhs, rhs, violates, cand)
    if ce is not None:
        return Decision(
            make("refuted"),
            f"exact counterexample: rhs - lhs {'<= 0' if strict else '< 0'} under the "
            f"assumptions; {reasons[0]}",
            counterexample=ce,
        )
    return Decision(make("inconclusive"), f"{'; '.join(reasons)}; {tried}")


def _cross_check(search: Search, lhs: MatrixExpr, rhs: MatrixExpr, seed: str) -> str | None:
    """Exact evaluation at random instances of n = 2, 3 (independent of the expansion);
    None when one disagrees (a kernel bug: the step is then not verified)."""
    done = []
    for dim, inst in search.instances(seed + "/cross", (2, 3)):
        try:
            if _margin(lhs, rhs, inst, dim) != 0:
                return None
        except (KeyError, ZeroDivisionError):
            continue
        done.append(str(dim))
    return f"; exact random instances at n = {', '.join(done)} agree" if done else ""


def covers(theorem: TheoremView, other: TheoremView) -> bool:
    """Whether ``theorem`` has every hypothesis of ``other`` (so ``other``'s steps hold in it).

    Hypotheses: assumptions, dynamics equations, objects held constant and scalar ranges.
    """
    if not all(a in theorem.assumptions for a in other.assumptions):
        return False
    if not all(eq in theorem.dynamics_eqs for eq in other.dynamics_eqs):
        return False
    if not other.constant <= theorem.constant:
        return False
    return all(
        theorem.range(s).meet(other.range(s)) == theorem.range(s)
        for s in theorem.derivation.scalars
    )


def chain_status(
    step_id: str,
    context: TheoremView,
    verdicts: dict[str, Verdict],
    premises: Callable[[str], list[str]],
    owner: Mapping[str, TheoremView],
    memo: dict[tuple[str, str], bool],
) -> Verdict:
    """``intact`` or ``broken`` for ``step_id`` read in theorem ``context`` (see module)."""

    def broken(sid: str) -> bool:
        key = (sid, context.id)
        if key not in memo:
            home = owner[sid]
            if home is not context and not covers(context, home):
                memo[key] = True
            elif sid not in verdicts:
                memo[key] = False  # a start
            else:
                memo[key] = verdicts[sid] != "verified" or any(broken(p) for p in premises(sid))
        return memo[key]

    return make("broken" if broken(step_id) else "intact")


def undecidable(why: str) -> Decision:
    """Inconclusive: the kernel cannot decide the step (an unsupported construct)."""
    return Decision(make("inconclusive"), f"the kernel cannot decide this step ({why})")


def theorem_verdict(chains: Sequence[Verdict], consistent: bool = True) -> Verdict:
    """``proven`` when the theorem has steps, every chain is intact and an exact instance
    shows its assumptions consistent; ``proven from assumptions not shown consistent``
    when none was found (the proof could be vacuous); ``no steps`` for a theorem with none.
    """
    if not chains:
        return make("no steps")
    if not all(c == "intact" for c in chains):
        return make("not proven")
    return make("proven" if consistent else "proven from assumptions not shown consistent")
